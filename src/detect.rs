//! Unsupervised detection (DESIGN §4): rest (quasi-static) periods and noise levels.
//!
//! Rest detector: SHOE-style (Skog et al. 2010) on sliding-window statistics. The gyro bias is
//! unknown, so the gyro is judged by its *variance* plus a loose magnitude gate; the accelerometer
//! by its variance plus a loose gate on |‖f‖ − g|. The variance thresholds adapt to the sensor:
//! they are raised to 3× the recording's quietest-window level (never above 3× the configured
//! value), so a noisier sensor than the defaults assume still has its rests found.

use crate::calibration::{NoiseLevels, Span};
use crate::options::{NoiseOptions, RestOptions};
use crate::recording::Recording;
use glam::DVec3;

/// Per-sample centred-window standard deviation (max over axes), by prefix sums: O(N).
fn window_std(v: &[DVec3], half: usize) -> Vec<f64> {
    let n = v.len();
    let mut s1 = vec![DVec3::ZERO; n + 1];
    let mut s2 = vec![DVec3::ZERO; n + 1];
    // Subtract the first sample so that the sums do not lose precision on large offsets.
    let o = v[0];
    for k in 0..n {
        let d = v[k] - o;
        s1[k + 1] = s1[k] + d;
        s2[k + 1] = s2[k] + d * d;
    }
    (0..n)
        .map(|k| {
            let a = k.saturating_sub(half);
            let b = (k + half + 1).min(n);
            let m = (b - a) as f64;
            let mean = (s1[b] - s1[a]) / m;
            let var = (s2[b] - s2[a]) / m - mean * mean;
            var.max(DVec3::ZERO).max_element().sqrt()
        })
        .collect()
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    let k = ((s.len() as f64 - 1.0) * q).round() as usize;
    s.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    s[k]
}

/// Rest periods, as sample-index spans `[start, end)` at the recording's rate.
pub fn detect_rest(rec: &Recording, opts: &RestOptions, gravity: f64) -> Vec<Span> {
    let n = rec.len();
    let dt = rec.median_dt();
    let half = ((opts.window_s / dt / 2.0).round() as usize).max(1);
    let acc_std = window_std(&rec.acc, half);
    let gyr_std = window_std(&rec.gyr, half);
    let adapt = |stds: &[f64], configured: f64| {
        let floor = quantile(stds, 0.05);
        (3.0 * floor).clamp(configured, 3.0 * configured)
    };
    let acc_max = adapt(&acc_std, opts.acc_std_max);
    let gyr_max = adapt(&gyr_std, opts.gyr_std_max);
    let still: Vec<bool> = (0..n)
        .map(|k| {
            acc_std[k] < acc_max
                && gyr_std[k] < gyr_max
                && (rec.acc[k].length() - gravity).abs() < opts.acc_magnitude_gate
                && rec.gyr[k].length() < opts.gyr_magnitude_gate
        })
        .collect();
    let min_len = (opts.min_duration_s / dt).ceil() as usize;
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        if !still[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && still[k] {
            k += 1;
        }
        // A gap in the time base inside a candidate splits it (nothing is known in a gap).
        let mut s = start;
        for j in start..k {
            if j + 1 < k && rec.t[j + 1] - rec.t[j] > 5.0 * dt {
                push_span(rec, s, j + 1, min_len, &mut out);
                s = j + 1;
            }
        }
        push_span(rec, s, k, min_len, &mut out);
    }
    out
}

fn push_span(rec: &Recording, start: usize, end: usize, min_len: usize, out: &mut Vec<Span>) {
    if end > start && end - start >= min_len.max(2) {
        out.push(Span {
            start,
            end,
            t_start: rec.t[start],
            t_end: rec.t[end - 1],
        });
    }
}

/// Pooled per-axis standard deviation about each rest period's mean.
fn pooled_std(v: &[DVec3], rests: &[Span]) -> Option<f64> {
    let (mut ss, mut dof) = (0.0, 0usize);
    for r in rests {
        let seg = &v[r.start..r.end];
        let mean = seg.iter().copied().sum::<DVec3>() / seg.len() as f64;
        ss += seg
            .iter()
            .map(|x| (*x - mean).length_squared())
            .sum::<f64>();
        dof += 3 * (seg.len() - 1);
    }
    (dof > 0).then(|| (ss / dof as f64).sqrt())
}

/// Noise levels per sample: the user's where given, else estimated from the rest periods,
/// else conservative consumer-MEMS defaults. Floors avoid zero σ on quantised or held data.
pub fn estimate_noise(rec: &Recording, rests: &[Span], given: &NoiseOptions) -> NoiseLevels {
    let est_a = pooled_std(&rec.acc, rests);
    let est_g = pooled_std(&rec.gyr, rests);
    let est_m = rec.mag.as_ref().and_then(|m| pooled_std(m, rests));
    let estimated = given.acc.is_none() || given.gyr.is_none() || given.mag.is_none();
    NoiseLevels {
        acc: given.acc.unwrap_or(est_a.unwrap_or(0.03).max(1e-3)),
        gyr: given.gyr.unwrap_or(est_g.unwrap_or(0.003).max(1e-4)),
        mag: given.mag.unwrap_or(est_m.unwrap_or(0.5).max(0.05)),
        estimated,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn finds_rest_around_motion() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let na = Normal::new(0.0, 0.02).unwrap();
        let ng = Normal::new(0.0, 0.002).unwrap();
        let n = 1500;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let mut acc = Vec::new();
        let mut gyr = Vec::new();
        for &s in &t {
            let moving = (5.0..10.0).contains(&s);
            let m = if moving { 2.0 * (6.0 * s).sin() } else { 0.0 };
            acc.push(DVec3::new(
                m + na.sample(&mut rng),
                na.sample(&mut rng),
                9.81 + na.sample(&mut rng),
            ));
            gyr.push(DVec3::new(
                0.01 + if moving { (3.0 * s).cos() } else { 0.0 },
                ng.sample(&mut rng),
                0.0,
            ));
        }
        let rec = Recording::new(t, acc, gyr, None).unwrap();
        let rests = detect_rest(&rec, &RestOptions::default(), 9.81);
        assert_eq!(rests.len(), 2, "{rests:?}");
        assert!(
            rests[0].start < 10 && (rests[0].t_end - 5.0).abs() < 0.3,
            "{rests:?}"
        );
        assert!(
            (rests[1].t_start - 10.0).abs() < 0.3 && rests[1].end == n,
            "{rests:?}"
        );
        let noise = estimate_noise(&rec, &rests, &NoiseOptions::default());
        assert!((noise.acc - 0.02).abs() < 0.004, "{noise:?}");
        // noise on one axis only: the pooled per-axis σ is σ/√3
        assert!(
            (noise.gyr - 0.002 / 3.0f64.sqrt()).abs() < 0.0003,
            "{noise:?}"
        );
    }
}
