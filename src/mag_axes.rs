//! Do the magnetometer's axes turn with the gyro's? (the `MAG_AXES` check)
//!
//! A magnetometer written with two axes swapped, or one axis with the wrong sign, is a common
//! fault of logging apps and hand-made CSV files. The adjustment cannot repair it: its soft-iron
//! block is a correction near the identity, not a permutation. Left in, such a magnetometer
//! either pulls the other blocks far off (`PRIOR_CONFLICT`), or its updates are down-weighted
//! until it is as good as unused, and in one case (R8: the phone with swapped x and y) the
//! heading came out 170° off with no warning at all.
//!
//! The check asks the gyro. Over a span in which the device turns by `ΔR` (the gyro's
//! rotation from the span's start to its end), a homogeneous field seen by a magnetometer with
//! hard iron `o` obeys `m₂ − o = ΔR⁻¹ (m₁ − o)`, that is `m₂ − ΔR⁻¹ m₁ = (I − ΔR⁻¹) o`, linear
//! in `o`. For each of the 48 ways to read the three axes (the signed permutations `P`: the
//! axes in another order, each with either sign), the field `P m` is fitted with its own `o`
//! by least squares, and the fit is scored by the median over the spans of
//! `|residual|² / |m₂ − m₁|²`: small when the axes turn as the gyro says (soft iron and noise
//! only), of order 1 when they do not. A median, so that the spans in a disturbed field or
//! with a stuck magnetometer do not decide.
//!
//! A reading and its negation cannot be told apart: `−m` obeys the same relation with `−o`.
//! So a magnetometer with all three axes inverted is not found, and of a pair the one with
//! fewer signs flipped is named.
//!
//! The verdict is given only when the axes as written fit badly and another reading fits well
//! ([`GIVEN_SCORE_MIN`], [`BEST_SCORE_MAX`], [`BEST_MARGIN`]). A device that turns about one axis only cannot
//! tell some readings apart (a turn about z commutes with a rotation of the x–y plane): those
//! tie with the axes as written, and nothing is said.

use crate::calibration::Span;
use crate::recording::{is_gap, Recording};
use crate::strapdown::quat_exp;
use glam::{DMat3, DQuat, DVec3};

/// A span ends when the gyro has turned by this much since its start (deg): the field then
/// changes by up to `2 sin(15°)` of itself (≈ 23 µT in a 45-µT field), well above a
/// magnetometer's noise.
const TURN_DEG: f64 = 30.0;
/// … or, if it has not, after this long (s), and it is not used.
const MAX_SPAN_S: f64 = 2.0;
/// A span starts every this long (s).
const STRIDE_S: f64 = 0.25;
/// At least this many spans, or no verdict. The simulated phone, picked up from a desk and put
/// back, has 14–18: with 10, a strong dipole near its path (a computer) made one of them fit a
/// wrong reading (residual 19 % against 98 % as written), so the phone gets no verdict.
const MIN_SPANS: usize = 20;
/// The axes as written fit badly: their median residual is above a third of the field's change
/// (squared: 0.1) …
const GIVEN_SCORE_MIN: f64 = 0.1;
/// … and another reading fits well: its median residual is at most a third of the change …
const BEST_SCORE_MAX: f64 = 0.1;
/// … and its score is this many times lower.
///
/// Measured (`survey_of_all_readings`): with their axes right, the 15 simulations (three
/// scenarios, seeds 1–5) score 0.009–0.28 and are never flagged. The floor is not noise: with
/// the true calibration applied they still score 0.003–0.31, the field of the simulator's
/// dipoles changing along the path while the device turns. A margin of 5 flagged one of them
/// (the phone, seed 5, with 20° spans of at most 1 s), so it is 10.
const BEST_MARGIN: f64 = 10.0;

/// The outcome of the check when it speaks.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxesVerdict {
    /// The reading that fits best: row `i` is the sensor axis (0, 1, 2) and sign that make the
    /// `i`-th axis of the gyro's frame.
    pub fits: [(usize, f64); 3],
    /// Score of the axes as written (median squared residual over squared change).
    pub given: f64,
    /// Score of the best reading.
    pub best: f64,
    /// Spans compared.
    pub spans: usize,
}

impl AxesVerdict {
    /// The best reading written out, e.g. `(x, y, z) ← (y, x, −z)`.
    pub fn reading(&self) -> String {
        let axis = ["x", "y", "z"];
        let parts: Vec<String> = self
            .fits
            .iter()
            .map(|&(j, s)| format!("{}{}", if s < 0.0 { "−" } else { "" }, axis[j]))
            .collect();
        format!("(x, y, z) ← ({})", parts.join(", "))
    }
}

/// One span: the fields at its ends and the gyro's rotation between them.
struct TurnSpan {
    m1: DVec3,
    m2: DVec3,
    /// `ΔR⁻¹` as a matrix: it turns the field at the start into the field at the end.
    r_inv: DMat3,
}

/// The 48 signed permutations, the identity first.
fn readings() -> Vec<[(usize, f64); 3]> {
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut out = Vec::with_capacity(48);
    for p in PERMS {
        for signs in 0..8u8 {
            let s = |b: u8| if signs & (1 << b) != 0 { -1.0 } else { 1.0 };
            out.push([(p[0], s(0)), (p[1], s(1)), (p[2], s(2))]);
        }
    }
    out
}

fn read(v: DVec3, fits: &[(usize, f64); 3]) -> DVec3 {
    let a = v.to_array();
    DVec3::new(
        fits[0].1 * a[fits[0].0],
        fits[1].1 * a[fits[1].0],
        fits[2].1 * a[fits[2].0],
    )
}

/// The spans where the device turns by [`TURN_DEG`] within [`MAX_SPAN_S`], one starting every
/// [`STRIDE_S`] (they overlap: a phone picked up from a desk turns a few times only). The
/// magnetometer's sample `k` belongs to the state at the start of its interval, `t_{k−1}` (as
/// in the navigation), so the rotation between the fields of samples `a` and `b` is that of
/// the gyro samples `a … b−1`. The gyro is corrected by `gyro_bias` only: its other errors (a
/// percent of scale) are small beside a wrong axis.
fn turn_spans(rec: &Recording, mag: &[DVec3], gyro_bias: DVec3) -> Vec<TurnSpan> {
    let n = rec.len();
    let dt_med = rec.median_dt();
    let stride = ((STRIDE_S / dt_med).round() as usize).max(1);
    let turn = TURN_DEG.to_radians();
    // The turn over a span is at most the sum of |ω| dt over it: a running sum over the next
    // MAX_SPAN_S skips the starts that cannot reach TURN_DEG (the rests) without integrating.
    let bound_of = |k: usize| (rec.gyr[k] - gyro_bias).length() * (rec.t[k] - rec.t[k - 1]);
    let (mut end, mut bound, mut prev) = (1usize, 0.0f64, 1usize);
    let mut spans = Vec::new();
    for a in (1..n).step_by(stride) {
        for k in prev..a.min(end) {
            bound -= bound_of(k);
        }
        prev = a;
        if end < a {
            (end, bound) = (a, 0.0);
        }
        while end < n - 1 && rec.t[end] - rec.t[a - 1] <= MAX_SPAN_S {
            bound += bound_of(end);
            end += 1;
        }
        // (a gap's interval makes the bound large: the scan then stops at the gap)
        if bound < turn * (1.0 - 1e-9) {
            continue;
        }
        let mut q = DQuat::IDENTITY;
        for k in a..n - 1 {
            // sample k covers (t_{k−1}, t_k]; nothing is known of a turn across a gap
            let dt = rec.t[k] - rec.t[k - 1];
            if is_gap(dt, dt_med) || rec.t[k] - rec.t[a - 1] > MAX_SPAN_S {
                break;
            }
            q *= quat_exp((rec.gyr[k] - gyro_bias) * dt);
            if 2.0 * q.w.abs().min(1.0).acos() >= turn {
                // the rotation of samples a … k carries the field of sample a to that of k + 1;
                // a stuck magnetometer did not see the turn and says nothing of its axes
                let (m1, m2) = (mag[a], mag[k + 1]);
                if m1 != m2 {
                    spans.push(TurnSpan {
                        m1,
                        m2,
                        r_inv: DMat3::from_quat(q.inverse()),
                    });
                }
                break;
            }
        }
    }
    spans
}

/// Score of one reading: the hard iron fitted by least squares, then the median over the
/// spans of the squared residual over the squared change of the field.
fn score(spans: &[TurnSpan], fits: &[(usize, f64); 3]) -> f64 {
    let mut ata = DMat3::ZERO;
    let mut atb = DVec3::ZERO;
    for s in spans {
        let (m1, m2) = (read(s.m1, fits), read(s.m2, fits));
        let a = DMat3::IDENTITY - s.r_inv;
        ata += a.transpose() * a;
        atb += a.transpose() * (m2 - s.r_inv * m1);
    }
    // Turns about one axis only leave the hard iron along it undetermined: a small ridge
    // keeps the solve defined (that component does not enter the residuals then).
    let ridge = 1e-9 * (ata.x_axis.x + ata.y_axis.y + ata.z_axis.z).max(1e-30);
    let ata = ata + DMat3::from_diagonal(DVec3::splat(ridge));
    let o = if ata.determinant().abs() > 0.0 {
        ata.inverse() * atb
    } else {
        DVec3::ZERO
    };
    let ratios: Vec<f64> = spans
        .iter()
        .map(|s| {
            let (m1, m2) = (read(s.m1, fits), read(s.m2, fits));
            let r = m2 - s.r_inv * m1 - (DMat3::IDENTITY - s.r_inv) * o;
            r.length_squared() / (s.m2 - s.m1).length_squared()
        })
        .collect();
    crate::recording::median(ratios)
}

/// The check: `Some` when the axes as written do not turn with the gyro and another reading
/// does (module docs). `rests` give the gyro's bias (the mean rate over them; none: zero).
pub(crate) fn check_mag_axes(rec: &Recording, rests: &[Span]) -> Option<AxesVerdict> {
    let mag = rec.mag.as_deref()?;
    let (sum, count) = rests
        .iter()
        .flat_map(|r| &rec.gyr[r.start..r.end])
        .fold((DVec3::ZERO, 0usize), |(s, c), w| (s + *w, c + 1));
    let bias = if count > 0 {
        sum / count as f64
    } else {
        DVec3::ZERO
    };
    let spans = turn_spans(rec, mag, bias);
    if spans.len() < MIN_SPANS {
        return None;
    }
    let all = readings();
    let given = score(&spans, &all[0]);
    if given <= GIVEN_SCORE_MIN {
        return None;
    }
    let (best_fits, best) = all[1..]
        .iter()
        .map(|f| (*f, score(&spans, f)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    // A reading and its negation fit alike (the relation is linear in the field): name the
    // one with fewer signs flipped, the likelier fault.
    let negated = best_fits.map(|(j, sign)| (j, -sign));
    let flips = |f: &[(usize, f64); 3]| f.iter().filter(|(_, sign)| *sign < 0.0).count();
    let fits = if flips(&negated) < flips(&best_fits) {
        negated
    } else {
        best_fits
    };
    (best <= BEST_SCORE_MAX && best * BEST_MARGIN < given).then_some(AxesVerdict {
        fits,
        given,
        best,
        spans: spans.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_48_distinct_readings_and_the_identity_is_first() {
        let all = readings();
        assert_eq!(all.len(), 48);
        assert_eq!(all[0], [(0, 1.0), (1, 1.0), (2, 1.0)]);
        let v = DVec3::new(1.0, 2.0, 3.0);
        let mut seen: Vec<[f64; 3]> = all.iter().map(|f| read(v, f).to_array()).collect();
        seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
        seen.dedup();
        assert_eq!(seen.len(), 48);
    }

    /// A turn at 90 °/s about z, with a 0.5-s gap in the time stamps (shorter than a span)
    /// across which the device turned by 37° (not the 45° its rate would say), then on; hard iron
    /// (10, −20, 5) µT; no noise. No span may cross the gap, so the axes as written fit
    /// exactly, and x and y swapped do not.
    #[test]
    fn no_span_crosses_a_gap() {
        let rate = 100.0;
        let field_n = DVec3::new(0.0, 20.0, -40.0);
        let o = DVec3::new(10.0, -20.0, 5.0);
        let w = 90f64.to_radians();
        let (mut t, mut angle) = (Vec::new(), Vec::new());
        for k in 0..1000 {
            let tk = k as f64 / rate + if k >= 500 { 0.5 } else { 0.0 };
            t.push(tk);
            // the heading at t_k: 90 °/s, plus 37° instead of 45° over the gap
            let a = w * (tk - if k >= 500 { 0.5 } else { 0.0 })
                + if k >= 500 { 37f64.to_radians() } else { 0.0 };
            angle.push(a);
        }
        let n = t.len();
        let gyr = vec![DVec3::new(0.0, 0.0, w); n];
        // the field of sample k is the one at t_{k−1} (the navigation's pairing)
        let mag: Vec<DVec3> = (0..n)
            .map(|k| DQuat::from_rotation_z(angle[k.saturating_sub(1)]).inverse() * field_n + o)
            .collect();
        let rec = Recording::new(t, vec![DVec3::new(0.0, 0.0, 9.81); n], gyr, Some(mag)).unwrap();
        let spans = turn_spans(&rec, rec.mag.as_deref().unwrap(), DVec3::ZERO);
        assert!(spans.len() >= 30, "{} spans", spans.len());
        let all = readings();
        let given = score(&spans, &all[0]);
        assert!(given < 1e-12, "the axes as written: {given:e}");
        let swapped = [(1, 1.0), (0, 1.0), (2, 1.0)];
        assert!(score(&spans, &swapped) > 0.5, "{}", score(&spans, &swapped));
    }

    #[test]
    fn the_reading_is_written_as_the_sensor_axes_that_make_each_gyro_axis() {
        let v = AxesVerdict {
            fits: [(1, 1.0), (0, 1.0), (2, -1.0)],
            given: 1.0,
            best: 0.0,
            spans: 20,
        };
        assert_eq!(v.reading(), "(x, y, z) ← (y, x, −z)");
        // and `read` applies it so
        assert_eq!(
            read(DVec3::new(1.0, 2.0, 3.0), &v.fits),
            DVec3::new(2.0, 1.0, -3.0)
        );
    }
}

#[cfg(test)]
mod survey {
    use super::*;
    use crate::sim::{simulate, Scenario, SimConfig};

    /// The magnetometer of `rec` written so that reading it with `fits` gives it back.
    fn written_as(rec: &Recording, fits: &[(usize, f64); 3]) -> Recording {
        let mut out = rec.clone();
        for m in out.mag.iter_mut().flatten() {
            let mut v = [0.0; 3];
            for (i, &(j, sign)) in fits.iter().enumerate() {
                v[j] = sign * m.to_array()[i];
            }
            *m = DVec3::from_array(v);
        }
        out
    }

    /// A probe, not a test (`cargo test --release --lib survey -- --ignored --nocapture`):
    /// for each simulation, the score of its axes as written and with the true calibration
    /// applied, whether the check flags it, and how many of the 47 wrong ways to write its
    /// axes it flags.
    #[test]
    #[ignore]
    fn survey_of_all_readings() {
        let all = readings();
        for scenario in Scenario::ALL {
            for seed in 1..=5 {
                let s = simulate(&SimConfig::new(scenario, seed)).unwrap();
                let rec = &s.recording;
                let rests = crate::detect::detect_rest(rec, &Default::default(), s.truth.gravity);
                let spans = |r: &Recording| turn_spans(r, r.mag.as_deref().unwrap(), DVec3::ZERO);
                let mut true_cal = rec.clone();
                let m = s.truth.model.matrices().unwrap();
                for k in 0..rec.len() {
                    let a = m.correct_acc(rec.acc[k]);
                    true_cal.gyr[k] = m.correct_gyr(rec.gyr[k], a);
                }
                for v in true_cal.mag.iter_mut().flatten() {
                    *v = m.correct_mag(*v);
                }
                let wrong = all[1..]
                    .iter()
                    .filter(|f| check_mag_axes(&written_as(rec, f), &rests).is_some())
                    .count();
                println!(
                    "{scenario:?} {seed}: {} spans, score {:.4} (true calibration {:.4}), flagged {}; wrong readings flagged {wrong} of 47",
                    spans(rec).len(),
                    score(&spans(rec), &all[0]),
                    score(&spans(&true_cal), &all[0]),
                    check_mag_axes(rec, &rests).is_some(),
                );
            }
        }
    }
}
