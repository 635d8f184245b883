//! Physics checks on imported signals, and the automatic fixes (`ImportOptions::auto_fix`).
//!
//! What is checked, and why it can be decided from the data:
//!
//! - **Accelerometer unit.** At rest an accelerometer reads the magnitude of gravity. The
//!   "rest magnitude" is the median magnitude of the quietest 20 % of short windows (32 samples);
//!   ≈ 1 means g (→ × 9.80665), ≈ 1000 means milli-g, ≈ 96 means m/s² labelled g (the label's
//!   × 9.80665 was one too many: → / 9.80665).
//! - **Gravity-free accelerometer** (Android "linear acceleration", iOS "user acceleration"):
//!   a rest magnitude below 0.5 (in any unit) is impossible for a real accelerometer; this is
//!   an error (never fixed), whose message names the file to use instead.
//! - **Accelerometer sign.** A sign flip of all three axes cannot be seen in the data: gravity
//!   "up" versus "down" is a convention, and flipping all axes of the accelerometer leaves the
//!   relation between its direction change and the gyro unchanged (`d(−u)/dt = −ω × (−u)`).
//!   So the sign comes from the platform: iOS (Core Motion) reports acceleration with the
//!   opposite sign to Android and to this crate (+g up at rest); the phone-app readers negate
//!   it when the metadata says iOS.
//! - **Gyroscope unit.** An axis above 50 rad/s (on more than two samples: fewer are corrupt
//!   values, which the validation names) or a median magnitude above 8 rad/s is deg/s
//!   labelled rad/s (→ × π/180). Subtler cases, and axis order or sign mismatches, are found by
//!   [`check_gyro_consistency`].
//! - **Magnetometer unit.** The geomagnetic field is 25–65 µT; the median magnitude tells
//!   Gauss (0.15–1.5), milli-tesla (0.005–0.15), milli-Gauss (150–1500), nano-tesla
//!   (5 000–150 000) and tesla (< 0.001).

use crate::error::{Error, ErrorCode, Result};
use crate::recording::{median, Recording, STANDARD_GRAVITY};
use glam::{DMat3, DQuat, DVec3};
use std::f64::consts::PI;

/// Median magnitude of the quietest windows: the magnitude an accelerometer reads at rest.
pub(crate) fn rest_magnitude(v: &[DVec3]) -> f64 {
    const W: usize = 32;
    if v.len() < 2 * W {
        return median(v.iter().map(|x| x.length()).collect());
    }
    let mut stats: Vec<(f64, f64)> = v
        .chunks_exact(W)
        .map(|c| {
            let m: Vec<f64> = c.iter().map(|x| x.length()).collect();
            let mean = m.iter().sum::<f64>() / W as f64;
            let var = m.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / W as f64;
            (var, mean)
        })
        .collect();
    stats.sort_by(|a, b| a.0.total_cmp(&b.0));
    let keep = (stats.len() / 5).max(1);
    median(stats[..keep].iter().map(|s| s.1).collect())
}

/// What the caller knows about where the accelerometer came from, for error messages.
pub(crate) struct AccSource<'a> {
    /// e.g. "file Accelerometer.csv".
    pub what: &'a str,
    /// What to use instead when it turns out gravity-free.
    pub instead: &'a str,
}

/// Unit checks and fixes on SI-converted values (see the module docs). Errors only for a
/// gravity-free accelerometer; everything else is left to [`Recording::new`]'s validation
/// when `auto_fix` is false.
pub(crate) fn fix_units(
    acc: &mut [DVec3],
    gyr: &mut [DVec3],
    mag: Option<&mut [DVec3]>,
    auto_fix: bool,
    src: &AccSource,
    report: &mut Vec<String>,
) -> Result<()> {
    let rest = rest_magnitude(acc);
    let med = median(acc.iter().map(|a| a.length()).collect());
    if rest < 0.5 && med < 3.0 {
        return Err(Error::new(
            ErrorCode::ImplausibleUnits,
            format!(
                "the accelerometer in {} has gravity removed (it reads {rest:.3} at rest, a real accelerometer reads 9.81 m/s^2): self-calibration needs the raw accelerometer; {}",
                src.what, src.instead
            ),
        ));
    }
    let scale = if (0.75..1.3).contains(&rest) {
        Some((STANDARD_GRAVITY, "g"))
    } else if (750.0..1300.0).contains(&rest) {
        Some((STANDARD_GRAVITY * 1e-3, "milli-g"))
    } else if (0.75 * STANDARD_GRAVITY * STANDARD_GRAVITY
        ..1.3 * STANDARD_GRAVITY * STANDARD_GRAVITY)
        .contains(&rest)
    {
        // 9.81 × g at rest: m/s² labelled g, multiplied by 9.81 once too often (no unit
        // gives that magnitude)
        Some((
            1.0 / STANDARD_GRAVITY,
            "m/s^2 labelled g (converted from g once too often)",
        ))
    } else {
        None
    };
    if let Some((k, unit)) = scale {
        if auto_fix {
            acc.iter_mut().for_each(|a| *a *= k);
            report.push(format!(
                "The accelerometer reads {rest:.4} at rest, so it is in {unit}: multiplied by {} to get m/s^2.",
                super::fmt_sig(k, 6)
            ));
        } else {
            report.push(format!(
                "The accelerometer reads {rest:.4} at rest: it looks like {unit} (auto_fix is off, not converted)."
            ));
        }
    }
    // A few samples beyond the limit are corrupt values, not a unit: a gyro in deg/s exceeds
    // it at every fast turn (the validation then names the first of them).
    use crate::recording::limits::{GYR_MAX, GYR_MEDIAN_MAX, GYR_SPIKES_MAX};
    let over = gyr
        .iter()
        .filter(|w| w.abs().max_element() > GYR_MAX)
        .count();
    let gmax = gyr
        .iter()
        .map(|w| w.abs().max_element())
        .fold(0.0, f64::max);
    let gmed = median(gyr.iter().map(|w| w.length()).collect());
    if over > GYR_SPIKES_MAX || gmed > GYR_MEDIAN_MAX {
        if auto_fix {
            gyr.iter_mut().for_each(|w| *w *= PI / 180.0);
            report.push(format!(
                "The gyroscope reaches {gmax:.1} (median {gmed:.2}), impossible in rad/s for a hand-held device: it is in deg/s, converted to rad/s."
            ));
        } else {
            report.push(format!(
                "The gyroscope reaches {gmax:.1}: it looks like deg/s (auto_fix is off, not converted)."
            ));
        }
    }
    if let Some(mag) = mag {
        let mmed = median(mag.iter().map(|m| m.length()).collect());
        let fix = if mmed > 0.0 && mmed < 1e-3 {
            Some((1e6, "tesla"))
        } else if (0.005..0.15).contains(&mmed) {
            Some((1e3, "millitesla"))
        } else if (0.15..1.5).contains(&mmed) {
            Some((100.0, "Gauss"))
        } else if (150.0..1500.0).contains(&mmed) {
            Some((0.1, "milligauss"))
        } else if (5e3..1.5e5).contains(&mmed) {
            Some((1e-3, "nanotesla"))
        } else {
            None
        };
        if let Some((k, unit)) = fix {
            if auto_fix {
                mag.iter_mut().for_each(|m| *m *= k);
                report.push(format!(
                    "The magnetometer's median magnitude is {mmed:.4}, far from the Earth's 25-65 uT: it is in {unit}, multiplied by {k} to get uT."
                ));
            } else {
                report.push(format!(
                    "The magnetometer's median magnitude is {mmed:.4}: it looks like {unit} (auto_fix is off, not converted)."
                ));
            }
        }
    }
    Ok(())
}

/// Negate the accelerometer for the iOS sign convention (see the module docs).
pub(crate) fn apply_platform_sign(
    acc: &mut [DVec3],
    platform: Option<&str>,
    report: &mut Vec<String>,
) {
    if platform.is_some_and(|p| p.eq_ignore_ascii_case("ios")) {
        acc.iter_mut().for_each(|a| *a = -*a);
        report.push(
            "iOS reports acceleration with the opposite sign (-1 g up at rest): the accelerometer was negated to read +g up."
                .into(),
        );
    }
}

/// A correction the gyro consistency check found: `ω_fixed = matrix · ω`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GyroFinding {
    pub matrix: DMat3,
    /// Clear enough to correct (with `auto_fix`); else only reported.
    pub apply: bool,
    pub message: String,
    /// Median angle (deg) between the observed and predicted gravity direction, before/after.
    pub before_deg: f64,
    pub after_deg: f64,
}

/// The 48 signed permutation matrices ([`crate::params::signed_permutations`]), with their
/// descriptions.
fn signed_permutations() -> Vec<(DMat3, String)> {
    let axes = ["x", "y", "z"];
    crate::params::signed_permutations()
        .into_iter()
        .map(|r| {
            // Row i of the matrix picks input axis p_i with sign s_i: fixed_i = s_i ω_{p_i}.
            let mut cols = [DVec3::ZERO; 3];
            for (i, &(p, s)) in r.iter().enumerate() {
                cols[p][i] = s;
            }
            let desc: Vec<String> = r
                .iter()
                .map(|&(p, s)| format!("{}{}", if s < 0.0 { "-" } else { "" }, axes[p]))
                .collect();
            (
                DMat3::from_cols(cols[0], cols[1], cols[2]),
                format!("({})", desc.join(", ")),
            )
        })
        .collect()
}

/// Windows used by the consistency check: (start, end) sample indices.
fn windows(rec: &Recording) -> (Vec<(usize, usize)>, usize) {
    let n = rec.len();
    let dt = rec.median_dt();
    let w = ((0.5 / dt).round() as usize).max(5);
    let a = ((0.05 / dt).round() as usize).clamp(1, w / 3);
    let g_ref = rest_magnitude(&rec.acc);
    let mean = |i0: usize, i1: usize| -> DVec3 {
        rec.acc[i0..i1].iter().copied().sum::<DVec3>() / (i1 - i0) as f64
    };
    let mut out = Vec::new();
    let mut k = 0;
    while k + w < n {
        let m0 = mean(k, k + a);
        let m1 = mean(k + w - a, k + w);
        // Only windows whose ends are near-static, in a window of quasi-static motion (the
        // magnitude within 5 % of g throughout): linear acceleration tilts the apparent
        // gravity direction. A walk's steps and an arm's swing pass through |f| = g at the ends
        // of many windows, and there a wrong axis order fitted the accelerometer better by
        // chance (a correct torso-walk gyro was "corrected" to (−z, −x, y): 6.6° → 3.8°).
        // (on means over `a` samples, ~50 ms, so that sensor noise does not count)
        let quasi_static = || {
            (k..k + w - a)
                .step_by(a)
                .all(|j| (mean(j, j + a).length() - g_ref).abs() < 0.05 * g_ref)
        };
        if (m0.length() - g_ref).abs() < 0.1 * g_ref
            && (m1.length() - g_ref).abs() < 0.1 * g_ref
            && quasi_static()
        {
            out.push((k, k + w));
        }
        k += w;
    }
    // Bound the cost: at most 240 windows, evenly chosen.
    const MAX_WINDOWS: usize = 240;
    if out.len() > MAX_WINDOWS {
        let step = out.len() as f64 / MAX_WINDOWS as f64;
        out = (0..MAX_WINDOWS)
            .map(|i| out[(i as f64 * step) as usize])
            .collect();
    }
    (out, a)
}

/// Compare, over windows of about 0.5 s, how the gravity direction seen by the accelerometer
/// turned with how the integrated gyroscope says it turned. Tries the gyro as given, scaled by
/// π/180 or 180/π (a deg/s ↔ rad/s mix-up), and with each of the 48 axis orders and signs.
/// Returns the best correction when it explains the accelerometer clearly better than the gyro
/// as given (see the tiers in the body and src/import/README.md; `GyroFinding::apply` says
/// whether it is clear enough to correct), else `None` (also when the recording has too few
/// near-static windows or too little rotation to decide). Rotation about gravity does not move
/// the gravity direction: an axis the device only turned about while it was vertical cannot
/// be checked.
pub(crate) fn gyro_finding(rec: &Recording) -> Option<GyroFinding> {
    let (wins, a) = windows(rec);
    if wins.len() < 5 {
        return None;
    }
    let dirs: Vec<(DVec3, DVec3)> = wins
        .iter()
        .map(|&(i0, i1)| {
            let m0: DVec3 = rec.acc[i0..i0 + a].iter().copied().sum::<DVec3>();
            let m1: DVec3 = rec.acc[i1 - a..i1].iter().copied().sum::<DVec3>();
            (m0.normalize_or_zero(), m1.normalize_or_zero())
        })
        .collect();
    // The gyro's bias first: the median rate over the windows where gravity did not turn
    // (under 0.5°). A raw gyro's few °/s of bias alone disagree with the accelerometer on
    // every quiet window, and a gyro shrunk by π/180 or with the bias moved onto the vertical
    // axis then fitted better: a correct gyro with 5 °/s of bias was "corrected" (BROAD 14).
    let still: Vec<usize> = (0..wins.len())
        .filter(|&i| dirs[i].0.angle_between(dirs[i].1) < 0.5f64.to_radians())
        .collect();
    let bias = if still.len() >= 3 {
        let axis = |c: usize| {
            median(
                still
                    .iter()
                    .map(|&i| {
                        let (i0, i1) = wins[i];
                        rec.gyr[i0..i1].iter().map(|w| w[c]).sum::<f64>() / (i1 - i0) as f64
                    })
                    .collect(),
            )
        };
        DVec3::new(axis(0), axis(1), axis(2))
    } else {
        DVec3::ZERO
    };
    // Only windows where gravity really turned (over 3°) carry information on the axes: at
    // rest every candidate fits, and a gyro that "says" it turned may be its bias speaking.
    // Scores are medians over these windows only.
    // The gyro too must say that the device turned (over 2°, its bias removed; an axis order
    // or sign changes no magnitude, so this favours no candidate): in a translation the
    // accelerometer's direction turns by a few degrees with the acceleration alone, and a wrong
    // axis order fitted 13 such windows of BROAD 14 twice as well by chance (8.4° → 4.2°).
    let gyro_turn = |(i0, i1): (usize, usize)| -> f64 {
        (i0..i1)
            .map(|k| (rec.gyr[k] - bias).length() * (rec.t[k + 1] - rec.t[k]))
            .sum()
    };
    let keep: Vec<usize> = (0..wins.len())
        .filter(|&i| {
            dirs[i].0.angle_between(dirs[i].1) > 3f64.to_radians()
                && gyro_turn(wins[i]) > 2f64.to_radians()
        })
        .collect();
    // A gyro 57× too small (rad/s labelled deg/s) never turns 2°: that gate would hide it.
    let small = || gyro_in_rad_read_as_deg(rec, &wins, &dirs, a, bias);
    if keep.len() < 5 {
        return small();
    }
    let wins: Vec<(usize, usize)> = keep.iter().map(|&i| wins[i]).collect();
    let dirs: Vec<(DVec3, DVec3)> = keep.iter().map(|&i| dirs[i]).collect();
    let observed: Vec<f64> = dirs.iter().map(|(u0, u1)| u0.angle_between(*u1)).collect();
    let informative = observed.iter().filter(|&&x| x > 2f64.to_radians()).count();
    let errors = |m: DMat3| window_errors(rec, &wins, &dirs, a, bias, m);
    let e_ident = errors(DMat3::IDENTITY);
    let ident = median(e_ident.clone());
    if !ident.is_finite() || ident < 2f64.to_radians() {
        return None;
    }
    // Every unit (as given, π/180, 180/π) with every axis order and sign: 144 candidates. The
    // unit cannot be chosen first: with wrong axes, a gyro scaled towards zero ("no rotation")
    // can fit better than the gyro as given, and the axis search then starts from the wrong unit.
    let mut best: Option<(f64, DMat3, String, Vec<f64>)> = None;
    for (scale, sname) in [
        (1.0, ""),
        (PI / 180.0, "deg/s read as rad/s"),
        (180.0 / PI, "rad/s read as deg/s"),
    ] {
        for (p, pname) in signed_permutations() {
            let m = p * scale;
            let e = errors(m);
            let s = median(e.clone());
            // Earlier candidates (the gyro as given, then sign-only changes) win ties.
            if best.as_ref().map_or(true, |b| s < b.0 * 0.999) {
                let mut what = Vec::new();
                if !sname.is_empty() {
                    what.push(format!("unit {sname} (scale {scale:.6})"));
                }
                if p != DMat3::IDENTITY {
                    what.push(format!("axes taken as {pname}"));
                }
                best = Some((s, m, what.join(", "), e));
            }
        }
    }
    let (s, m, what, e_best) = best?;
    // The share of windows the correction explains better than the gyro as given: a wrong
    // candidate that wins on the median by chance does not win window after window.
    let wins_better =
        e_best.iter().zip(&e_ident).filter(|(b, i)| b < i).count() as f64 / e_ident.len() as f64;
    // Two tiers, both only for a candidate that fits well in absolute terms (≤ 3° per window)
    // over at least 10 windows (fewer only for a near-perfect fit, ≤ 1°: slow motion with a
    // deg/s gyro read as rad/s, 124° → 0.0° over 9 windows). Reported when it cuts the
    // disagreement by a quarter and by 1° and explains 60 % of the windows better; corrected
    // (with auto_fix) only when it halves it and explains 70 % better. Measured on BROAD trial
    // 05 (285.7 Hz, 55 windows): x/y swapped 15.6° → 2.7° (corrected); z negated 4.7° → 2.7°
    // (reported). Wrongly correcting a correct gyro is the worse error — a wrong one left alone
    // is still flagged by the calibration (`PRIOR_CONFLICT`) — and it happened: on a swinging
    // wrist, a walk or a translation the accelerometer's direction is not gravity's, and among
    // 144 candidates one fits that better by chance (143° → 18° over 6 windows of a wrist walk;
    // 6.6° → 3.8° on a torso walk; 8.4° → 3.8° over 10 windows of BROAD 14 at 95 Hz): with
    // all three gates no segment of BROAD 14 is reported any more.
    let enough = wins.len() >= 10 || s <= 1f64.to_radians();
    let reported = s <= 0.75 * ident
        && ident - s >= 1f64.to_radians()
        && wins_better >= 0.6
        && s <= 3f64.to_radians()
        && enough;
    let apply = reported && s <= 0.5 * ident && wins_better >= 0.7;
    if m == DMat3::IDENTITY || !reported || (informative < 3 && what.contains("axes")) {
        return small();
    }
    Some(GyroFinding {
        matrix: m,
        apply,
        message: format!(
            "The accelerometer's gravity direction does not turn the way the integrated gyroscope says (median disagreement {:.1} deg per 0.5 s over {} windows); it does with the gyroscope corrected by {} (disagreement {:.1} deg).",
            ident.to_degrees(),
            wins.len(),
            what,
            s.to_degrees()
        ),
        before_deg: ident.to_degrees(),
        after_deg: s.to_degrees(),
    })
}

/// Per window of `wins`, the disagreement (rad) between the observed end direction of gravity
/// (`dirs`: start and end, each averaged over `a` samples) and the one predicted by integrating
/// the gyroscope corrected by `m` (its `bias` removed first).
fn window_errors(
    rec: &Recording,
    wins: &[(usize, usize)],
    dirs: &[(DVec3, DVec3)],
    a: usize,
    bias: DVec3,
    m: DMat3,
) -> Vec<f64> {
    wins.iter()
        .zip(dirs)
        .map(|(&(i0, i1), &(u0, u1))| {
            // The gravity direction is averaged over `a` samples at each end: integrate
            // between the centres of the two averaging blocks.
            let c0 = i0 + a / 2;
            let c1 = i1 - a + a / 2;
            // First-order quaternion steps (no trigonometry): the angle error is
            // |φ|³/12 per step, 1e-4 relative at 0.1 rad per sample; normalised once.
            let mut q = DQuat::IDENTITY;
            for k in c0..c1 {
                let h = m * (rec.gyr[k] - bias) * (0.5 * (rec.t[k + 1] - rec.t[k]));
                q *= DQuat::from_xyzw(h.x, h.y, h.z, 1.0);
            }
            let q = q.normalize();
            // u1 = ΔRᵀ u0 with ΔR the rotation from the end frame to the start frame.
            let pred = q.inverse() * u0;
            pred.angle_between(u1)
        })
        .collect()
}

/// A gyro in rad/s labelled deg/s reads 57× too little, so it never "says" the device turned
/// and [`gyro_finding`]'s windows leave it out. Here the windows are those where gravity turned
/// (over 3°) whatever the gyro says, and the one candidate is × 180/π with the axes as given:
/// in a translation, where the accelerometer's direction turns without a rotation, a gyro ×57
/// fits worse, not better, so only a gyro that really was too small passes. The same gates as
/// for a correction there: ≤ 3° per window over at least 10 windows, half the disagreement, and
/// 70 % of the windows better. Measured on the BROAD recordings with their gyro labelled
/// deg/s: 05 found and corrected (10.9° → 2.7° over 55 windows); 14 (a translation) and 31
/// (stationary) turn too little to tell, and their calibration then warns `PRIOR_CONFLICT`.
/// As labelled, none of the three is reported.
fn gyro_in_rad_read_as_deg(
    rec: &Recording,
    wins: &[(usize, usize)],
    dirs: &[(DVec3, DVec3)],
    a: usize,
    bias: DVec3,
) -> Option<GyroFinding> {
    let turned: Vec<usize> = (0..wins.len())
        .filter(|&i| dirs[i].0.angle_between(dirs[i].1) > 3f64.to_radians())
        .collect();
    if turned.len() < 10 {
        return None;
    }
    let w: Vec<(usize, usize)> = turned.iter().map(|&i| wins[i]).collect();
    let d: Vec<(DVec3, DVec3)> = turned.iter().map(|&i| dirs[i]).collect();
    let scale = 180.0 / PI;
    let e_ident = window_errors(rec, &w, &d, a, bias, DMat3::IDENTITY);
    // the bias was taken in the gyro's own (too small) unit: scaled with it
    let e_up = window_errors(
        rec,
        &w,
        &d,
        a,
        bias,
        DMat3::from_diagonal(DVec3::splat(scale)),
    );
    let (ident, s) = (median(e_ident.clone()), median(e_up.clone()));
    let better = e_up.iter().zip(&e_ident).filter(|(u, i)| u < i).count() as f64 / w.len() as f64;
    let found = ident.is_finite()
        && s <= 3f64.to_radians()
        && s <= 0.5 * ident
        && ident - s >= 1f64.to_radians()
        && better >= 0.7;
    found.then(|| GyroFinding {
        matrix: DMat3::from_diagonal(DVec3::splat(scale)),
        apply: true,
        message: format!(
            "The accelerometer's gravity direction turns while the gyroscope says it hardly does (median disagreement {:.1} deg per 0.5 s over {} windows); it agrees with the gyroscope corrected by unit rad/s read as deg/s (scale {scale:.6}) (disagreement {:.1} deg).",
            ident.to_degrees(),
            w.len(),
            s.to_degrees()
        ),
        before_deg: ident.to_degrees(),
        after_deg: s.to_degrees(),
    })
}

/// Check that the gravity direction seen by the accelerometer rotates as the integrated
/// gyroscope says, over windows of about 0.5 s. Detects a wrong gyro unit (ratio ≈ 57.3) and
/// axis order or sign mismatches between gyro and accelerometer. `None` when consistent or
/// when the recording cannot tell (too little near-static tilting); otherwise a sentence
/// saying what is wrong and which correction fits.
pub fn check_gyro_consistency(rec: &Recording) -> Option<String> {
    gyro_finding(rec).map(|f| f.message)
}
