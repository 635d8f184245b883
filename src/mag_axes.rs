//! Do the magnetometer's axes turn with the gyro's? (the `MAG_AXES` check)
//!
//! A magnetometer written with two axes swapped, or one axis with the wrong sign, is a common
//! fault of logging apps and hand-made CSV files. The adjustment cannot repair it: its soft-iron
//! block is a correction near the identity, not a permutation. Left in, such a magnetometer
//! either pulls the other blocks far off (`PRIOR_CONFLICT`), or its updates are down-weighted
//! until it is as good as unused: R8 found walks with swapped or inverted axes whose heading
//! was 41–72° off with no warning.
//!
//! The check asks the gyro. Over a span in which the device turns by `ΔR` (the gyro's
//! rotation from the span's start to its end), a homogeneous field seen by a magnetometer with
//! hard iron `o` obeys `m₂ − o = ΔR⁻¹ (m₁ − o)`, that is `m₂ − ΔR⁻¹ m₁ = (I − ΔR⁻¹) o`, linear
//! in `o`. For each of the 48 ways to read the three axes (the signed permutations `P`: the
//! axes in another order, each with either sign; 47 are tried, below), the field `P m` is
//! fitted with its own `o` by least squares, and the fit is scored by
//! `|residual|² / |m₂ − m₁|²` over the spans: small
//! when the axes turn as the gyro says (soft iron and noise only), of order 1 when they do not.
//! The scores are summarised by their median, then by their lower quartile ([`STATISTICS`]),
//! so that the spans in a disturbed field or with a stuck magnetometer do not decide.
//!
//! A reading and its negation cannot be told apart: `−m` obeys the same relation with `−o`.
//! So a magnetometer with all three axes inverted is not found, and both readings of a pair
//! are named (R12: naming the one with fewer signs flipped named the wrong one for a board
//! turned 180°, whose fix flips two signs; applied, it gave −m, a heading 180° off that no
//! warning catches).
//!
//! A held magnetometer (slower than the gyro, its values repeated) is retimed first, as the
//! adjustment does (`solver::held_field_retimed`): the lag of a held value reads as a turn
//! (R12: held for 10 samples, swapped axes were found on 4 of 20 walks, retimed on all).
//!
//! The verdict is given only when the axes as written fit badly and another reading fits well
//! ([`GIVEN_SCORE_MIN`], [`BEST_SCORE_MAX`], [`BEST_MARGIN`], [`MIN_SPANS`]). A device that
//! turns about one axis only cannot tell some readings apart (a turn about z commutes with a
//! rotation of the x–y plane): those tie with the axes as written, and nothing is said.

use crate::calibration::Span;
use crate::params::AxisReading;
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
/// At least this many spans, or no verdict. This bound is what keeps the phone from false
/// flags: picked up from a desk and put back, it has 14–18 spans, and with a dipole near its
/// path a wrong reading can fit ten times better than its right axes (R12: seed 33 with the
/// strong dipole, 0.741 as written against 0.073; with 10, seed 1 with it was flagged). So the
/// phone gets no verdict.
const MIN_SPANS: usize = 20;
/// The axes as written fit badly: their score (one of [`STATISTICS`] of the squared residual
/// over the squared change) is above 0.1, a residual of a third of the field's change …
const GIVEN_SCORE_MIN: f64 = 0.1;
/// … and another reading fits well: its score (the same statistic) is at most 0.1 …
const BEST_SCORE_MAX: f64 = 0.1;
/// … and its score is this many times lower.
///
/// Measured (`survey_of_all_readings`): with their axes right, the 15 simulations (three
/// scenarios, seeds 1–5) have medians of 0.009–0.28 and lower quartiles of 0.004–0.17, and are
/// never flagged. The floor is not noise: with the true calibration applied the medians are
/// still 0.003–0.31, the field of the simulator's dipoles changing along the path while the
/// device turns. A margin of 5 flagged one of them (the phone, seed 5, with 20° spans of at
/// most 1 s), so it is 10. Over 675 simulations with their axes right (seeds 1–50; plain, strong
/// dipole, 285.7 Hz, extra rest poses; seeds 1–5 also 10 min long, 25 Hz, a 3-°/s gyro bias;
/// seeds 1–10 with the magnetometer held for 10 samples) and the three BROAD recordings: no
/// flag.
const BEST_MARGIN: f64 = 10.0;

/// How the spans' scores are summarised, each tested in turn: the median, and the lower
/// quartile, which speaks when most turns are in a field that changes along the path (the
/// simulated torso walks past dipoles: with the median alone, swapped axes were found on 8–10
/// of 20; with the quartile too, on 16–18) (quantile, name).
const STATISTICS: [(f64, &str); 2] = [(0.5, "median"), (0.25, "lower quartile")];

/// The outcome of the check when it speaks.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxesVerdict {
    /// The reading that fits best: row `i` is the sensor axis (0, 1, 2) and sign that make the
    /// `i`-th axis of the gyro's frame. Its negation fits as well (module docs).
    pub fits: AxisReading,
    /// The summary of the spans' scores that spoke: `median` or `lower quartile`.
    pub statistic: &'static str,
    /// Score of the axes as written (squared residual over squared change, so summarised).
    pub given: f64,
    /// Score of the best reading.
    pub best: f64,
    /// Spans compared.
    pub spans: usize,
}

impl AxesVerdict {
    /// The best reading and its negation written out, e.g. `(x, y, z) ← (y, x, −z) or
    /// (−y, −x, z)`: the one with fewer signs flipped first.
    pub fn reading(&self) -> String {
        let axis = ["x", "y", "z"];
        let text = |f: &AxisReading| {
            let parts: Vec<String> = f
                .iter()
                .map(|&(j, s)| format!("{}{}", if s < 0.0 { "−" } else { "" }, axis[j]))
                .collect();
            format!("({})", parts.join(", "))
        };
        let negated = self.fits.map(|(j, sign)| (j, -sign));
        let flips = |f: &AxisReading| f.iter().filter(|(_, sign)| *sign < 0.0).count();
        let (a, b) = if flips(&negated) < flips(&self.fits) {
            (negated, self.fits)
        } else {
            (self.fits, negated)
        };
        format!(
            "(x, y, z) ← {} or {} (the gyro cannot tell which: they differ in the sign of all three)",
            text(&a),
            text(&b)
        )
    }
}

/// One span: the fields at its ends and the gyro's rotation between them.
struct TurnSpan {
    m1: DVec3,
    m2: DVec3,
    /// `ΔR⁻¹` as a matrix: it turns the field at the start into the field at the end.
    r_inv: DMat3,
}

/// The signed permutations ([`crate::params::signed_permutations`]), the identity first,
/// without its negation `(−x, −y, −z)`, which always fits as well as the identity (module
/// docs): 47.
fn readings() -> Vec<AxisReading> {
    let negated_identity = [(0, -1.0), (1, -1.0), (2, -1.0)];
    crate::params::signed_permutations()
        .into_iter()
        .filter(|r| *r != negated_identity)
        .collect()
}

fn read(v: DVec3, fits: &AxisReading) -> DVec3 {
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
    // Each sample's rotation, once (the spans overlap, eight deep at most), and the turn test
    // as |w| ≤ cos(turn / 2) on the accumulated quaternion.
    let steps: Vec<DQuat> = (0..n)
        .map(|k| match k {
            0 => DQuat::IDENTITY,
            _ => quat_exp((rec.gyr[k] - gyro_bias) * (rec.t[k] - rec.t[k - 1])),
        })
        .collect();
    let cos_half_turn = (0.5 * turn).cos();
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
            q *= steps[k];
            if q.w.abs() <= cos_half_turn {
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

/// Scores of one reading: the hard iron fitted by least squares, then the squared residual
/// over the squared change of the field of each span, summarised by its median and by its
/// lower quartile ([`STATISTICS`]).
fn score(spans: &[TurnSpan], fits: &AxisReading) -> [f64; 2] {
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
    let mut ratios: Vec<f64> = spans
        .iter()
        .map(|s| {
            let (m1, m2) = (read(s.m1, fits), read(s.m2, fits));
            let r = m2 - s.r_inv * m1 - (DMat3::IDENTITY - s.r_inv) * o;
            r.length_squared() / (s.m2 - s.m1).length_squared()
        })
        .collect();
    STATISTICS.map(|(q, _)| crate::detect::quantile_in_place(&mut ratios, q))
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
    let retimed = crate::solver::held_field_retimed(mag);
    let spans = turn_spans(rec, retimed.as_deref().unwrap_or(mag), bias);
    if spans.len() < MIN_SPANS {
        return None;
    }
    let all = readings();
    let scores: Vec<[f64; 2]> = all.iter().map(|f| score(&spans, f)).collect();
    (0..STATISTICS.len()).find_map(|i| {
        let given = scores[0][i];
        let (best_fits, best) = all[1..]
            .iter()
            .zip(&scores[1..])
            .map(|(f, s)| (*f, s[i]))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        if given <= GIVEN_SCORE_MIN || best > BEST_SCORE_MAX || best * BEST_MARGIN >= given {
            return None;
        }
        Some(AxesVerdict {
            fits: best_fits,
            statistic: STATISTICS[i].1,
            given,
            best,
            spans: spans.len(),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_47_distinct_readings_the_identity_first_and_not_its_negation() {
        let all = readings();
        assert_eq!(all.len(), 47);
        assert_eq!(all[0], [(0, 1.0), (1, 1.0), (2, 1.0)]);
        let v = DVec3::new(1.0, 2.0, 3.0);
        let mut seen: Vec<[f64; 3]> = all.iter().map(|f| read(v, f).to_array()).collect();
        assert!(!seen.contains(&[-1.0, -2.0, -3.0]));
        seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
        seen.dedup();
        assert_eq!(seen.len(), 47);
    }

    /// A magnetometer held for 10 samples (10 Hz beside a 100-Hz gyro), with x and y swapped:
    /// found once its held values are retimed (R12: 4 of 20 walks found without).
    #[test]
    fn a_held_magnetometer_is_retimed_before_the_check() {
        use crate::sim::{simulate, Scenario, SimConfig};
        let s = simulate(&SimConfig::new(Scenario::WristWalk, 1)).unwrap();
        let rests = crate::detect::detect_rest(&s.recording, &Default::default(), 9.81);
        let mut held = s.recording.clone();
        let m = held.mag.as_mut().unwrap();
        for k in 0..m.len() {
            m[k] = m[k - k % 10];
        }
        assert_eq!(check_mag_axes(&held, &rests), None, "the right axes, held");
        for v in held.mag.iter_mut().flatten() {
            *v = DVec3::new(v.y, v.x, v.z);
        }
        let verdict = check_mag_axes(&held, &rests).expect("x and y swapped, held");
        assert_eq!(verdict.fits, [(1, 1.0), (0, 1.0), (2, 1.0)]);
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
        assert!(given[0] < 1e-12, "the axes as written: {given:?}");
        let swapped = score(&spans, &[(1, 1.0), (0, 1.0), (2, 1.0)]);
        assert!(swapped[1] > 0.5, "{swapped:?}");
    }

    #[test]
    fn the_reading_is_written_as_the_sensor_axes_that_make_each_gyro_axis() {
        let v = AxesVerdict {
            fits: [(1, 1.0), (0, 1.0), (2, -1.0)],
            statistic: "median",
            given: 1.0,
            best: 0.0,
            spans: 20,
        };
        assert_eq!(
            v.reading(),
            "(x, y, z) ← (y, x, −z) or (−y, −x, z) (the gyro cannot tell which: they differ in the sign of all three)"
        );
        // the one with fewer signs flipped first, whichever was found
        let two = AxesVerdict {
            fits: [(0, -1.0), (1, -1.0), (2, 1.0)],
            ..v.clone()
        };
        assert!(two
            .reading()
            .starts_with("(x, y, z) ← (x, y, −z) or (−x, −y, z) "));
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
    fn written_as(rec: &Recording, fits: &AxisReading) -> Recording {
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
    /// applied, whether the check flags it, and how many of the 46 wrong ways to write its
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
                    "{scenario:?} {seed}: {} spans, score {:.4?} (true calibration {:.4?}), flagged {}; wrong readings flagged {wrong} of 46",
                    spans(rec).len(),
                    score(&spans(rec), &all[0]),
                    score(&spans(&true_cal), &all[0]),
                    check_mag_axes(rec, &rests).is_some(),
                );
            }
        }
    }
}
