//! Unsupervised detection (DESIGN §4): rest (quasi-static) periods and noise levels.
//!
//! Rest detector: SHOE-style (Skog et al. 2010) on sliding-window statistics. The gyro bias is
//! unknown, so the gyro is judged by its *variance* plus a loose magnitude gate; the accelerometer
//! by its variance plus a loose gate on its magnitude. The variance thresholds adapt to the
//! sensor: they are raised to 3× the level of the recording's quietest windows (one rest's worth,
//! at most 5 % of the recording; never above 3× the configured value), so a noisier sensor than
//! the defaults assume still has its rests found.
//!
//! The magnitude gates reject what the variance test cannot see: a slow steady turn (constant
//! ω, so no gyro variance) and a steady acceleration. They are measured from the recording's own
//! quiet level, not from 0 and g, because an uncalibrated consumer sensor reads up to 5–20 °/s
//! per axis and ±1 m/s² (or a few % of scale) at rest — exactly what the calibration is for;
//! gated against 0 and g such a sensor had no rest at all. The quiet level is the gyro reading
//! that most samples passing the variance test share, tried at the quietest windows (lowest
//! normalised variance, the magnetometer's included), and the median |f| of those samples: in a
//! recording that rests at all they are rest samples, whose gyro reading is the bias and whose
//! |f| is the sensor's gravity reading. A quiet level no sensor would show at rest
//! (|ω| above [`MAX_QUIET_GYRO`], |f| outside [`QUIET_ACC_RANGE`]) is motion, and the gates fall
//! back to 0 and g. A recording that never rests is still rejected by the variance test.
//! A quiet level beyond the absolute gate (`gyr_magnitude_gate`, 0.15 rad/s) must be shared by
//! two separate stretches: a bias is the same at every rest, while a steady turn that
//! outnumbers the rests is one stretch (without a magnetometer to rank it behind them, it was
//! taken for rest in their place). Limitation: two separate steady turns at the same rate, or a
//! sensor that rests only once with a bias beyond the gate, are not told apart; turns slower
//! than the gate are taken for rest, as they always were.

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

/// Per sample: whether its centred window (±`half`) holds one value only, repeated (a logger
/// holding its last reading). Exact, unlike a standard deviation from prefix sums.
fn held_windows(v: &[DVec3], half: usize) -> Vec<bool> {
    let n = v.len();
    // length of the run of equal values ending at each sample
    let mut run = vec![1usize; n];
    for k in 1..n {
        if v[k] == v[k - 1] {
            run[k] = run[k - 1] + 1;
        }
    }
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(half), (k + half).min(n - 1));
            run[b] > b - a
        })
        .collect()
}

fn quantile(v: &[f64], q: f64) -> f64 {
    quantile_in_place(&mut v.to_vec(), q)
}

/// [`quantile`] of values that may be reordered (no copy).
pub(crate) fn quantile_in_place(s: &mut [f64], q: f64) -> f64 {
    let k = ((s.len() as f64 - 1.0) * q).round() as usize;
    s.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    s[k]
}

/// Largest gyro reading at rest that is taken for a bias (rad/s, norm; 28.6 °/s, about 16.5 °/s
/// on each axis): beyond consumer MEMS zero-rate offsets, so a quiet level above it is a turn.
pub const MAX_QUIET_GYRO: f64 = 0.5;

/// Accelerometer magnitudes at rest that are taken for a sensor's gravity reading (m/s²): g with
/// a ±30 % scale or a few m/s² of offset; outside it the quiet level is an acceleration.
pub const QUIET_ACC_RANGE: (f64, f64) = (7.0, 13.0);

/// Smallest magnetometer standard deviation the quietness ranking divides by (µT).
const MAG_STD_FLOOR: f64 = 0.05;

/// Most candidate gyro levels [`quiet_level`] tries.
const MAX_CANDIDATES: usize = 64;

/// The recording's quiet level: the gyro reading (rad/s) and the accelerometer magnitude (m/s²)
/// at rest. `score` is the variance ratio `max(acc_std/acc_max, gyr_std/gyr_max)` (below 1
/// passes the variance test), `rank` that and the magnetometer's. The candidates are the gyro
/// readings of the quietest samples (the `count` lowest of `rank` that pass the variance test);
/// the level is the candidate that the most samples passing the variance test share within
/// `radius` (rad/s) — the bias is common to every rest, while slow motions that pass the test
/// differ from one another — refined as the medians over those samples. The quietest windows
/// alone cluster in one or two stretches, which may be a steady turn as well as a rest.
/// `None` when no sample passes the variance test (then nothing is at rest anyway).
fn quiet_level(
    rec: &Recording,
    score: &[f64],
    rank: &[f64],
    count: usize,
    radius: f64,
) -> Option<(DVec3, f64)> {
    let n = rank.len();
    if n == 0 {
        return None;
    }
    let cut = quantile(rank, (count.clamp(1, n) - 1) as f64 / (n - 1).max(1) as f64);
    let passing: Vec<usize> = (0..n).filter(|&k| score[k] < 1.0).collect();
    let quietest: Vec<usize> = passing
        .iter()
        .copied()
        .filter(|&k| rank[k] <= cut)
        .collect();
    let stride = quietest.len().div_ceil(MAX_CANDIDATES).max(1);
    let support = |c: DVec3| {
        passing
            .iter()
            .filter(|&&k| (rec.gyr[k] - c).length() < radius)
            .count()
    };
    // Ties keep the earlier candidate.
    let (best, _) = quietest
        .iter()
        .step_by(stride)
        .map(|&k| (rec.gyr[k], support(rec.gyr[k])))
        .fold(None, |acc: Option<(DVec3, usize)>, x| match acc {
            Some(a) if a.1 >= x.1 => Some(a),
            _ => Some(x),
        })?;
    let near: Vec<usize> = passing
        .iter()
        .copied()
        .filter(|&k| (rec.gyr[k] - best).length() < radius)
        .collect();
    // Empty only for a radius that is not positive (detect_rest called with unchecked options).
    if near.is_empty() {
        return None;
    }
    let median =
        |f: &dyn Fn(usize) -> f64| quantile(&near.iter().map(|&k| f(k)).collect::<Vec<_>>(), 0.5);
    let gyr = DVec3::new(
        median(&|k| rec.gyr[k].x),
        median(&|k| rec.gyr[k].y),
        median(&|k| rec.gyr[k].z),
    );
    Some((gyr, median(&|k| rec.acc[k].length())))
}

/// Rest periods, as sample-index spans `[start, end)` at the recording's rate.
///
/// A sample is at rest when both windows' standard deviations pass the (adapted) variance
/// thresholds, its gyro reading lies within `gyr_magnitude_gate` of the quiet level's (of 0 when
/// that level is implausible, see the module docs), and its |f| lies within `acc_magnitude_gate`
/// of `gravity` or of the quiet level's |f|. Both references for the accelerometer: with
/// per-axis biases and scale factors |f| at rest depends on the pose, so a rest in another pose
/// than the quietest one may read nearer g than the quiet level.
/// A recording whose public fields were edited into an invalid one (lengths that differ, a
/// non-finite value: [`Recording::validate_structure`]) has no rest.
pub fn detect_rest(rec: &Recording, opts: &RestOptions, gravity: f64) -> Vec<Span> {
    let n = rec.len();
    if n == 0 || rec.validate_structure().is_err() {
        return Vec::new();
    }
    let dt = rec.median_dt();
    let half = ((opts.window_s / dt / 2.0).round() as usize).max(1);
    let acc_std = window_std(&rec.acc, half);
    let gyr_std = window_std(&rec.gyr, half);
    let min_len = (opts.min_duration_s / dt).ceil() as usize;
    // The noise floor is the level of the quietest rest's worth of windows (at most the quietest
    // 5 %): in a long recording that rests only at its ends the quietest 5 % are motion, and the
    // thresholds rose to 3× the configured ones (a 30-min walk: rests reached 0.4 s into the
    // walk, whose turns then read as a bias change between rests and as MAG_INCONSISTENT).
    // Windows without any variance (a logger repeating its last value), and those that overlap
    // them, are no noise level: one second of them set the floor to 0 and a gyro noisier than
    // the configured threshold lost every rest (R11).
    let adapt = |stds: &[f64], v: &[DVec3], configured: f64| {
        let held = held_windows(v, half);
        let mut dead_before = vec![0usize; stds.len() + 1];
        for (k, h) in held.iter().enumerate() {
            dead_before[k + 1] = dead_before[k] + usize::from(*h);
        }
        let reach = 2 * half;
        let mut live: Vec<f64> = (0..stds.len())
            .filter(|&k| {
                dead_before[(k + reach + 1).min(stds.len())] == dead_before[k.saturating_sub(reach)]
            })
            .map(|k| stds[k])
            .collect();
        if live.is_empty() {
            return configured;
        }
        let q = (min_len.max(2) as f64 / live.len() as f64).min(0.05);
        (3.0 * quantile_in_place(&mut live, q)).clamp(configured, 3.0 * configured)
    };
    let acc_max = adapt(&acc_std, &rec.acc, opts.acc_std_max);
    let gyr_max = adapt(&gyr_std, &rec.gyr, opts.gyr_std_max);
    // Variance ratio: below 1 passes the variance test.
    let score: Vec<f64> = (0..n)
        .map(|k| (acc_std[k] / acc_max).max(gyr_std[k] / gyr_max))
        .collect();
    // The quietest 5 % of the samples, but at least one rest's worth.
    let count = ((0.05 * n as f64).ceil() as usize).max(min_len).max(2);
    // The quietest samples are ranked with the magnetometer as well, when there is one: a slow
    // steady turn about the vertical leaves the gyro and accelerometer without variance but
    // turns the field in the sensor frame, so it ranks behind a rest (whose field is constant
    // even near steel). Over twice the window, where a 0.15 rad/s turn moves a 20 µT horizontal
    // field by 1.5 µT. Ranking only: the rest test itself ignores the magnetometer, whose
    // disturbances (a magnet passing a device at rest) must not break a rest.
    let rank = match &rec.mag {
        Some(m) => {
            let mag_std = window_std(m, 2 * half);
            // Floor: a held or quantised magnetometer may show no variance at all.
            let mag_max = (3.0 * quantile(&mag_std, 0.05)).max(MAG_STD_FLOOR);
            (0..n).map(|k| score[k].max(mag_std[k] / mag_max)).collect()
        }
        None => score.clone(),
    };
    let quiet = quiet_level(rec, &score, &rank, count, opts.gyr_magnitude_gate);
    // A quiet level beyond the absolute gate is taken only when it is shared by two separate
    // stretches of at least a rest's length (a bias is the same at every rest); one stretch
    // may be a steady turn, which without a magnetometer outranked the real rests, taken as
    // rest in their place (R10: a 6-s turn at 0.3 rad/s between two 2-s rests).
    let gyr_ref = quiet
        .map(|(w, _)| w)
        .filter(|w| w.length() <= MAX_QUIET_GYRO)
        .filter(|w| {
            w.length() < opts.gyr_magnitude_gate
                || stretches_sharing(rec, &score, *w, opts.gyr_magnitude_gate, min_len) >= 2
        })
        .unwrap_or(DVec3::ZERO);
    let acc_ref = quiet
        .map(|(_, f)| f)
        .filter(|f| (QUIET_ACC_RANGE.0..=QUIET_ACC_RANGE.1).contains(f))
        .unwrap_or(gravity);
    let still: Vec<bool> = (0..n)
        .map(|k| {
            let f = rec.acc[k].length();
            score[k] < 1.0
                && ((f - gravity).abs() < opts.acc_magnitude_gate
                    || (f - acc_ref).abs() < opts.acc_magnitude_gate)
                && (rec.gyr[k] - gyr_ref).length() < opts.gyr_magnitude_gate
        })
        .collect();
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
                push_span(rec, s, j + 1, min_len, dt, &mut out);
                s = j + 1;
            }
        }
        push_span(rec, s, k, min_len, dt, &mut out);
    }
    out
}

/// How many separate stretches of at least `min_len` samples pass the variance test
/// (`score` < 1) with a gyro reading within `radius` (rad/s) of `level`.
fn stretches_sharing(
    rec: &Recording,
    score: &[f64],
    level: DVec3,
    radius: f64,
    min_len: usize,
) -> usize {
    let mut count = 0;
    let mut run = 0;
    for (k, s) in score.iter().enumerate() {
        if *s < 1.0 && (rec.gyr[k] - level).length() < radius {
            run += 1;
        } else {
            count += usize::from(run >= min_len.max(2));
            run = 0;
        }
    }
    count + usize::from(run >= min_len.max(2))
}

/// Largest statistic of [`trim_onsets`]' test that a rest's edge keeps: a χ²(3) of the mean
/// gyro change, at its worst over the cut points. χ²(3) exceeds 40 with p ≈ 1e-8 at one point,
/// but the block variance is estimated from a few tens of blocks and correlated noise
/// correlates neighbouring blocks. At 30, 2 of 40 rests of low-pass-filtered noise lost up to
/// 0.5 s; at 40, none of 400 rests of white noise and 11 of 400 filtered (the unit test).
const ONSET_CHI2: f64 = 40.0;

/// Length of the blocks [`trim_onsets`] averages (s): their means are nearly independent even
/// for a gyro low-pass filtered inside the sensor, which a per-sample test would take for motion.
const ONSET_BLOCK_S: f64 = 0.05;

/// How far from each end of a rest [`trim_onsets`] looks for a motion's onset (s), and the length
/// of the stretch inside that gives the rest's level (s). Both short: a real gyro's bias drifts
/// over a rest of tens of seconds (BROAD), which a level over the whole rest would take for
/// motion at its ends.
const ONSET_HORIZON_S: f64 = 0.5;
const ONSET_REFERENCE_S: f64 = 1.5;

/// The onset and the end of a smooth motion pass the window variance test for a few tenths of
/// a second (the torso simulation at 285.7 Hz: up to 105 samples, which moved the rest's mean
/// gyro by up to 0.03 °/s — a bias change between rests that was not there). Each end of the
/// span `[start, end)` is cut where the gyro's mean departs from the rest's level next to it:
/// over blocks of [`ONSET_BLOCK_S`] walked inwards from the end, up to [`ONSET_HORIZON_S`], the
/// sum of the block means' offsets from the level, per axis over its variance times the block
/// count, is a χ²(3) under rest; at the block where it is largest, if above [`ONSET_CHI2`], the
/// span is cut, and the test repeats from the new end. The level is the median of the
/// [`ONSET_REFERENCE_S`] inside the horizon, the block variance the larger of the scatter of its
/// block means, its sample variance over the block size and the quantisation step's (the
/// smallest change between samples of the span). At most [`ONSET_HORIZON_S`] goes from each
/// end in all. A span too short for a horizon and a reference on each side is kept as it is.
/// Returns the trimmed `[start, end)`.
fn trim_onsets(gyr: &[DVec3], start: usize, end: usize, dt: f64) -> (usize, usize) {
    let blk = ((ONSET_BLOCK_S / dt).round() as usize).max(1);
    let horizon = ((ONSET_HORIZON_S / dt).round() as usize / blk).max(1); // blocks
    let reference = ((ONSET_REFERENCE_S / dt).round() as usize / blk).max(8); // blocks
    if end - start < 2 * (horizon + reference) * blk {
        return (start, end);
    }
    let mean = |a: usize| gyr[a..a + blk].iter().copied().sum::<DVec3>() / blk as f64;
    let axis_median =
        |v: &[DVec3], f: fn(&DVec3) -> f64| quantile(&v.iter().map(f).collect::<Vec<_>>(), 0.5);
    // the smallest step between two samples of the span, per axis (its quantisation step)
    let lsb = gyr[start..end]
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(DVec3::splat(f64::INFINITY), |m, d| {
            DVec3::select(d.cmpgt(DVec3::ZERO), m.min(d), m)
        });
    let lsb = DVec3::select(lsb.cmplt(DVec3::splat(f64::INFINITY)), lsb, DVec3::ZERO);
    // Blocks cut from one end, at most `max_blocks`: `first(i)` is the first sample of the
    // i-th block from that end (i = 0 at the end). The level and the block variance come from
    // the blocks horizon..horizon + reference.
    let cut_from = |first: &dyn Fn(usize) -> usize, max_blocks: usize| -> usize {
        let refs: Vec<DVec3> = (horizon..horizon + reference)
            .map(|i| mean(first(i)))
            .collect();
        let level = DVec3::new(
            axis_median(&refs, |w| w.x),
            axis_median(&refs, |w| w.y),
            axis_median(&refs, |w| w.z),
        );
        let sq: Vec<DVec3> = refs.iter().map(|m| (*m - level) * (*m - level)).collect();
        // median of χ²(1) is 0.4549
        let var_blocks = DVec3::new(
            axis_median(&sq, |w| w.x),
            axis_median(&sq, |w| w.y),
            axis_median(&sq, |w| w.z),
        ) / 0.4549;
        // The block scatter is a rough estimate (tens of blocks), too low at times; the sample
        // variance over the block size is a precise one, too low for correlated noise. The
        // larger of the two (and of the quantisation's, below).
        let (lo, hi) = (first(horizon + reference - 1), first(horizon) + blk);
        let var_samples = gyr[lo.min(hi - blk)..hi.max(lo + blk)]
            .iter()
            .map(|w| (*w - level) * (*w - level))
            .sum::<DVec3>()
            / (reference * blk) as f64
            / blk as f64;
        // A quantised gyro at rest may not change at all on an axis: its variance is at least
        // that of the rounding (LSB²/12 per sample), or one LSB at the end reads as motion.
        let var = var_blocks
            .max(var_samples)
            .max(lsb * lsb / (12.0 * blk as f64));
        let inv_var = DVec3::ONE / var.max(DVec3::splat(1e-18));
        let mut sum = DVec3::ZERO;
        let mut best = (0.0, 0usize);
        for i in 0..max_blocks {
            sum += mean(first(i)) - level;
            let stat = (sum * sum * inv_var).element_sum() / (i + 1) as f64;
            if stat > best.0 {
                best = (stat, i + 1);
            }
        }
        if best.0 > ONSET_CHI2 {
            best.1
        } else {
            0
        }
    };
    // At most one horizon from each end in all: each repeat scans what is left of it (R11: the
    // repeats had reached 0.95 s).
    let (mut a, mut b) = (start, end);
    let (mut cut_a, mut cut_b) = (0, 0);
    while cut_b < horizon {
        let cut = cut_from(&|i| b - (i + 1) * blk, horizon - cut_b);
        if cut == 0 {
            break;
        }
        cut_b += cut;
        b -= cut * blk;
    }
    while cut_a < horizon {
        let cut = cut_from(&|i| a + i * blk, horizon - cut_a);
        if cut == 0 {
            break;
        }
        cut_a += cut;
        a += cut * blk;
    }
    (a, b)
}

fn push_span(
    rec: &Recording,
    start: usize,
    end: usize,
    min_len: usize,
    dt: f64,
    out: &mut Vec<Span>,
) {
    let (start, end) = if end > start {
        trim_onsets(&rec.gyr, start, end, dt)
    } else {
        (start, end)
    };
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
    pooled_std_without(v, rests, &[])
}

/// [`pooled_std`] leaving out the samples `skip` (sorted indices).
fn pooled_std_without(v: &[DVec3], rests: &[Span], skip: &[usize]) -> Option<f64> {
    let (mut ss, mut dof) = (0.0, 0usize);
    for r in rests {
        let kept = || {
            (r.start..r.end)
                .filter(|k| skip.binary_search(k).is_err())
                .map(|k| v[k])
        };
        let count = kept().count();
        if count < 2 {
            continue;
        }
        let mean = kept().sum::<DVec3>() / count as f64;
        ss += kept().map(|x| (x - mean).length_squared()).sum::<f64>();
        dof += 3 * (count - 1);
    }
    (dof > 0).then(|| (ss / dof as f64).sqrt())
}

/// Noise levels per sample: the user's where given, else estimated from the rest periods,
/// else conservative consumer-MEMS defaults. Floors avoid zero σ on quantised or held data.
pub fn estimate_noise(rec: &Recording, rests: &[Span], given: &NoiseOptions) -> NoiseLevels {
    let spikes = rec
        .mag
        .as_deref()
        .map(|m| crate::recording::mag_spikes(&rec.t, &rec.gyr, m))
        .unwrap_or_default();
    estimate_noise_without_spikes(rec, rests, given, &spikes)
}

/// [`estimate_noise`] with the magnetometer's spikes (`recording::mag_spikes`) already found.
pub(crate) fn estimate_noise_without_spikes(
    rec: &Recording,
    rests: &[Span],
    given: &NoiseOptions,
    mag_spikes: &[usize],
) -> NoiseLevels {
    let est_a = pooled_std(&rec.acc, rests);
    let est_g = pooled_std(&rec.gyr, rests);
    // (without its spikes, which are not noise: 2 % of samples 200 µT off made it 28 µT)
    let est_m = rec
        .mag
        .as_ref()
        .and_then(|m| pooled_std_without(m, rests, mag_spikes));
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

    /// A rest without motion keeps its ends: always for white gyro noise, nearly always for
    /// noise low-pass filtered inside the sensor (first order, 10 Hz at 285.7 Hz: neighbouring
    /// samples correlate, which a per-sample test would take for motion). A motion's onset
    /// (0.02 rad/s², 0.37 s) is cut: it adds less than half as much to the rest's mean gyro.
    #[test]
    fn onset_trimming_cuts_a_ramp_and_keeps_pure_noise() {
        let dt = 1.0 / 285.714;
        let n = 3000;
        let mut cut = [0, 0]; // rests with a cut: white, filtered
        for seed in 0..400u64 {
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            let nz = Normal::new(0.0, 0.003).unwrap();
            let white: Vec<DVec3> = (0..n)
                .map(|_| {
                    DVec3::new(
                        nz.sample(&mut rng),
                        nz.sample(&mut rng),
                        nz.sample(&mut rng),
                    )
                })
                .collect();
            let alpha = 1.0 - (-2.0 * std::f64::consts::PI * 10.0 * dt).exp();
            let mut y = DVec3::ZERO;
            let filtered: Vec<DVec3> = white
                .iter()
                .map(|w| {
                    y += alpha * (*w * 3.0 - y);
                    y
                })
                .collect();
            for (i, g) in [&white, &filtered].iter().enumerate() {
                let (a, b) = trim_onsets(g, 0, n, dt);
                cut[i] += usize::from(a + (n - b) > 0);
            }
            // the last 0.3 s turn up at 0.02 rad/s²
            let mut ramp = white.clone();
            for (k, w) in ramp.iter_mut().enumerate().skip(n - 105) {
                w.z += 0.02 * (k + 105 - n) as f64 * dt;
            }
            let (a, b) = trim_onsets(&ramp, 0, n, dt);
            // what the ramp adds to the rest's mean gyro, trimmed and not
            let added = |a: usize, b: usize| {
                (a..b).map(|k| (ramp[k] - white[k]).z).sum::<f64>() / (b - a) as f64
            };
            assert!(
                added(a, b) < 0.5 * added(0, n),
                "seed {seed}: {} samples cut, {:.2e} of {:.2e} rad/s left",
                n - b,
                added(a, b),
                added(0, n)
            );
        }
        // Filtered noise: 11 of 400 rests lose up to 0.5 s (neighbouring blocks still correlate
        // a little); a lost half second of rest costs little, a motion kept in it biases the rest.
        assert!(
            cut[0] == 0 && cut[1] <= 20,
            "rests without motion cut: {cut:?} of 400"
        );
    }

    /// R11: the cut stops at one horizon (0.5 s) from each end in all, also when the first cut
    /// is short and a second one follows; and on a quantised gyro one sample 1 LSB off at the
    /// end is no motion.
    #[test]
    fn onset_trimming_stays_within_its_horizon_and_knows_the_quantisation() {
        let dt = 0.01;
        let n = 1000;
        let mut gyr = vec![DVec3::ZERO; n];
        gyr[n - 42].x += 0.01;
        gyr[n - 93].x += 0.001;
        let (a, b) = trim_onsets(&gyr, 0, n, dt);
        assert!(a == 0 && n - b <= 50, "({a}, {b})");
        let lsb = 0.001065;
        let mut quantised = vec![DVec3::new(3.0 * lsb, -2.0 * lsb, lsb); n];
        quantised[n - 20].x += lsb;
        assert_eq!(trim_onsets(&quantised, 0, n, dt), (0, n));
    }
}
