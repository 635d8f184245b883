//! Evaluation metrics of DESIGN §8 (the paper's Tables 1–3), the trivial calibration baseline,
//! and BROAD's fused-orientation error metric.
//!
//! A [`Reference`] holds the ground truth on the time base of the recording: the simulation truth
//! ([`Reference::from_truth`]) or an optical reference read from a BROAD `*.ref.csv` file
//! ([`Reference::from_csv`]). [`evaluate`] scores a set of (raw, baseline or calibrated) signals
//! against it; every metric is computed in one or two linear passes.
//!
//! Choices made where DESIGN §8 is silent (also stated on each item):
//! - RMSE of a vector quantity uses the norm of the 3-D error: `sqrt(mean ‖e‖²)`.
//! - Scored samples: the simulation scores every sample; BROAD scores the samples flagged
//!   `movement` whose reference is valid (the benchmark's own convention), see
//!   [`Reference::score_all_samples`].
//! - Windows of 10 s start every 5 s from the first sample with a valid reference orientation;
//!   a window counts when the reference orientation, position and velocity are valid at its
//!   start and end and the reference orientation is valid on every sample inside it (the
//!   integrated-acceleration metric rotates the accelerometer with it).
//! - Without a reference velocity (BROAD), it is the smoothing central difference of the
//!   reference position over ±[`VELOCITY_HALF_WINDOW_S`]: `v_k = (p_{k+N} − p_{k−N}) / (t_{k+N} − t_{k−N})`.

use crate::error::{Error, ErrorCode, Result};
use crate::recording::{Recording, Warning, WarningCode};
use crate::strapdown::{
    gravity_enu, integrate_navigation, integrate_orientation, midpoint_force, quat_log,
};
use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Length of a velocity/position window (s).
pub const WINDOW_S: f64 = 10.0;
/// A new window starts every this many seconds (s).
pub const WINDOW_STEP_S: f64 = 5.0;
/// Half-width (s) of the central difference that derives a reference velocity from positions.
/// 0.05 s: at BROAD's 285.7 Hz that is ±14 samples, which averages the optical position noise
/// (≈0.1 mm → ≈1.5 mm/s velocity noise) while the smoothing bias on human motion stays below
/// a few mm/s.
pub const VELOCITY_HALF_WINDOW_S: f64 = 0.05;

/// Header of a BROAD reference file (`*.ref.csv`).
pub const REFERENCE_CSV_COLUMNS: [&str; 9] = [
    "t_s", "qw", "qx", "qy", "qz", "pos_x_m", "pos_y_m", "pos_z_m", "movement",
];

/// Ground truth on the time base of a recording (one entry per sample).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Orientation `q_ns` (sensor → ENU); all components NaN where the reference is missing.
    pub q: Vec<DQuat>,
    /// Position (m, ENU); NaN where missing.
    pub p: Vec<DVec3>,
    /// Velocity (m/s, ENU) when the reference has one; otherwise [`evaluate`] derives it from
    /// `p` (see [`velocity_from_positions`]).
    pub v: Option<Vec<DVec3>>,
    /// Samples during motion (BROAD's `movement` flag; in a simulation: not at rest).
    pub movement: Vec<bool>,
    /// True specific force in the sensor frame (m/s²), simulation only.
    pub specific_force: Option<Vec<DVec3>>,
    /// True angular rate in the sensor frame (rad/s), simulation only.
    pub angular_rate: Option<Vec<DVec3>>,
    /// Score every sample with a valid reference in [`evaluate`]'s orientation RMSE (simulation);
    /// false: only the `movement` samples (BROAD's convention).
    pub score_all_samples: bool,
}

/// Is every component of a quaternion finite?
fn q_valid(q: &DQuat) -> bool {
    q.is_finite()
}

impl Reference {
    /// Reference from a simulation's truth; `movement` = not inside a rest period.
    pub fn from_truth(truth: &crate::sim::Truth) -> Reference {
        let n = truth.t.len();
        let mut movement = vec![true; n];
        for &(a, b) in &truth.rest {
            let (a, b) = (a.min(n), b.min(n));
            if a < b {
                movement[a..b].iter_mut().for_each(|m| *m = false);
            }
        }
        // Express the truth in *magnetic* ENU (y = magnetic north), the frame in which the
        // navigation reports an absolute heading; a constant rotation about the vertical changes
        // none of the window metrics, only the fused heading comparison, which would otherwise
        // carry the simulated declination.
        let e = truth.earth_field;
        let decl = e.x.atan2(e.y); // east of north
        let rz = glam::DQuat::from_rotation_z(decl);
        Reference {
            t: truth.t.clone(),
            q: truth.q.iter().map(|q| (rz * *q).normalize()).collect(),
            p: truth.p.iter().map(|p| rz * *p).collect(),
            v: Some(truth.v.iter().map(|v| rz * *v).collect()),
            movement,
            specific_force: Some(truth.specific_force.clone()),
            angular_rate: Some(truth.angular_rate.clone()),
            score_all_samples: true,
        }
    }

    /// The reference at the times `t`: positions, velocities and signals interpolated linearly,
    /// orientations by slerp, `movement` from the nearer sample. A missing (NaN) neighbour makes
    /// the value missing, and so does a time outside the reference's span (give or take half a
    /// sample): a reference that covers only part of a recording scores that part.
    ///
    /// Errors: `TOO_FEW_SAMPLES` (a reference of fewer than 2 samples), `LENGTH_MISMATCH` (no
    /// time of `t` lies within the reference's span).
    pub fn resampled_to(&self, t: &[f64]) -> Result<Reference> {
        let n = self.t.len();
        if n < 2 {
            return Err(Error::new(
                ErrorCode::TooFewSamples,
                "the reference has fewer than 2 samples",
            ));
        }
        let half = 0.5 * (self.t[n - 1] - self.t[0]) / (n - 1) as f64;
        let inside = |x: f64| x >= self.t[0] - half && x <= self.t[n - 1] + half;
        if !t.iter().any(|&x| inside(x)) {
            let span = |v: &[f64]| match (v.first(), v.last()) {
                (Some(a), Some(b)) => format!("{a:.3} s to {b:.3} s"),
                _ => "no time".to_string(),
            };
            return Err(Error::new(
                ErrorCode::LengthMismatch,
                format!(
                    "the reference ({}) and the recording ({}) have no time in common: it is not this recording's reference",
                    span(&self.t),
                    span(t)
                ),
            ));
        }
        // (j, u, inside): interpolate between samples j and j + 1 at u
        let mut j = 0usize;
        let mut at = Vec::with_capacity(t.len());
        for &x in t {
            while j + 2 < n && self.t[j + 1] < x {
                j += 1;
            }
            let u = ((x - self.t[j]) / (self.t[j + 1] - self.t[j])).clamp(0.0, 1.0);
            at.push((j, u, inside(x)));
        }
        let missing = DVec3::splat(f64::NAN);
        let lerp = |v: &[DVec3]| -> Vec<DVec3> {
            at.iter()
                .map(|&(j, u, ok)| if ok { v[j].lerp(v[j + 1], u) } else { missing })
                .collect()
        };
        Ok(Reference {
            t: t.to_vec(),
            q: at
                .iter()
                .map(|&(j, u, ok)| {
                    let (a, b) = (self.q[j], self.q[j + 1]);
                    if ok && a.is_finite() && b.is_finite() {
                        a.slerp(b, u)
                    } else {
                        DQuat::from_xyzw(f64::NAN, f64::NAN, f64::NAN, f64::NAN)
                    }
                })
                .collect(),
            p: lerp(&self.p),
            v: self.v.as_deref().map(lerp),
            movement: at
                .iter()
                .map(|&(j, u, ok)| ok && self.movement[if u < 0.5 { j } else { j + 1 }])
                .collect(),
            specific_force: self.specific_force.as_deref().map(lerp),
            angular_rate: self.angular_rate.as_deref().map(lerp),
            score_all_samples: self.score_all_samples,
        })
    }

    /// Parse a BROAD reference file (`t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement`).
    ///
    /// The columns are found by name (any order; unknown extra columns are ignored). `nan` (any
    /// case) marks a missing value: a quaternion or position with any missing component is
    /// missing as a whole, a missing `movement` counts as not scored. Quaternions are normalised;
    /// a norm outside 0.9–1.1 is an error. Errors carry the file name, the 1-based line and the
    /// 1-based column.
    pub fn from_csv(text: &str, file_name: &str) -> Result<Reference> {
        let err = |code: ErrorCode, msg: String, line: usize, col: Option<usize>| {
            let e = Error::new(code, msg).in_file(file_name).at_line(line);
            match col {
                Some(c) => e.at_column(c),
                None => e,
            }
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty());
        let (hline, header) = lines.next().ok_or_else(|| {
            Error::new(ErrorCode::TooFewSamples, "the reference file is empty").in_file(file_name)
        })?;
        let names: Vec<String> = header
            .split(',')
            .map(|s| s.trim().trim_matches('"').to_ascii_lowercase())
            .collect();
        let mut idx = [0usize; 9];
        for (k, want) in REFERENCE_CSV_COLUMNS.iter().enumerate() {
            let found: Vec<usize> = names
                .iter()
                .enumerate()
                .filter(|(_, n)| n == want)
                .map(|(i, _)| i)
                .collect();
            match found.as_slice() {
                [i] => idx[k] = *i,
                [] => {
                    return Err(err(
                        ErrorCode::MissingColumn,
                        format!(
                            "reference header has no column `{want}` (expected {})",
                            REFERENCE_CSV_COLUMNS.join(",")
                        ),
                        hline,
                        None,
                    ))
                }
                [_, second, ..] => {
                    return Err(err(
                        ErrorCode::Parse,
                        format!("reference header names column `{want}` twice"),
                        hline,
                        Some(second + 1),
                    ))
                }
            }
        }
        let ncols = names.len();
        let mut t = Vec::new();
        let mut q = Vec::new();
        let mut p = Vec::new();
        let mut movement = Vec::new();
        let nan3 = DVec3::splat(f64::NAN);
        let nanq = DQuat::from_xyzw(f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        let mut cells: Vec<&str> = Vec::with_capacity(ncols);
        let mut vals = [0.0f64; 9];
        for (line, l) in lines {
            cells.clear();
            cells.extend(l.split(','));
            if cells.len() != ncols {
                return Err(err(
                    ErrorCode::Parse,
                    format!("{} fields, the header has {ncols}", cells.len()),
                    line,
                    Some(cells.len().min(ncols) + 1),
                ));
            }
            for k in 0..9 {
                let c = idx[k];
                let s = cells[c].trim();
                vals[k] = if s.eq_ignore_ascii_case("nan") {
                    f64::NAN
                } else {
                    match s.parse::<f64>() {
                        Ok(v) if v.is_finite() => v,
                        _ => {
                            return Err(err(
                                ErrorCode::Parse,
                                format!(
                                    "`{s}` in column `{}` is not a number",
                                    REFERENCE_CSV_COLUMNS[k]
                                ),
                                line,
                                Some(c + 1),
                            ))
                        }
                    }
                };
            }
            let ti = vals[0];
            if !ti.is_finite() {
                return Err(err(
                    ErrorCode::NonFinite,
                    "the time t_s is missing (nan)".into(),
                    line,
                    Some(idx[0] + 1),
                ));
            }
            if let Some(&prev) = t.last() {
                if ti <= prev {
                    return Err(err(
                        ErrorCode::NonMonotonicTime,
                        format!("time {ti} s does not follow {prev} s; it must increase"),
                        line,
                        Some(idx[0] + 1),
                    ));
                }
            }
            let qi = DQuat::from_xyzw(vals[2], vals[3], vals[4], vals[1]);
            let qi = if q_valid(&qi) {
                let norm = qi.length();
                if !(0.9..=1.1).contains(&norm) {
                    return Err(err(
                        ErrorCode::ImplausibleUnits,
                        format!("quaternion norm is {norm:.4}, expected 1"),
                        line,
                        Some(idx[1] + 1),
                    ));
                }
                qi / norm
            } else {
                nanq
            };
            let pi = DVec3::new(vals[5], vals[6], vals[7]);
            let m = vals[8];
            if m.is_finite() && m != 0.0 && m != 1.0 {
                return Err(err(
                    ErrorCode::Parse,
                    format!("movement is {m}, expected 0 or 1"),
                    line,
                    Some(idx[8] + 1),
                ));
            }
            t.push(ti);
            q.push(qi);
            p.push(if pi.is_finite() { pi } else { nan3 });
            movement.push(m == 1.0);
        }
        if t.len() < 2 {
            return Err(Error::new(
                ErrorCode::TooFewSamples,
                format!(
                    "the reference file has {} data rows, at least 2 are needed",
                    t.len()
                ),
            )
            .in_file(file_name));
        }
        Ok(Reference {
            t,
            q,
            p,
            v: None,
            movement,
            specific_force: None,
            angular_rate: None,
            score_all_samples: false,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when the reference has no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Velocity (m/s) by the smoothing central difference of positions over ±`half_window_s`
/// (at least ±1 sample, one-sided nowhere: NaN within the half window of either end and where a
/// position it needs is missing).
pub fn velocity_from_positions(t: &[f64], p: &[DVec3], half_window_s: f64) -> Vec<DVec3> {
    let n = t.len().min(p.len());
    let mut v = vec![DVec3::splat(f64::NAN); n];
    if n < 3 {
        return v;
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let h = ((half_window_s / dt).round() as usize).max(1);
    for k in h..n.saturating_sub(h) {
        let (a, b) = (p[k - h], p[k + h]);
        if a.is_finite() && b.is_finite() {
            v[k] = (b - a) / (t[k + h] - t[k - h]);
        }
    }
    v
}

/// The figures of DESIGN §8 for one set of signals (serialised as JSON; NaN becomes `null`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Accelerometer vs true specific force, `sqrt(mean ‖e‖²)` over all samples (m/s²);
    /// simulation only.
    pub acc_rmse_mps2: Option<f64>,
    /// Gyroscope vs true angular rate, `sqrt(mean ‖e‖²)` over all samples (deg/s);
    /// simulation only.
    pub gyr_rmse_dps: Option<f64>,
    /// Gyro-only strapdown over the whole recording vs the reference orientation (deg).
    pub orientation_rmse_deg: f64,
    /// Velocity error after 10 s of free strapdown, RMSE over windows (m/s); NaN without windows.
    pub velocity_10s_mps: f64,
    /// Position error after 10 s of free strapdown, RMSE over windows (m); NaN without windows.
    pub position_10s_m: f64,
    /// Velocity error after 10 s of integrating the accelerometer rotated with the reference
    /// orientation, RMSE over windows (m/s); isolates the accelerometer errors.
    pub integrated_acc_10s_mps: f64,
    /// Position error after 10 s of integrating the accelerometer rotated with the reference
    /// orientation (from the reference position and velocity, the strapdown's discretisation),
    /// RMSE over the same windows (m); NaN without windows. It isolates the accelerometer's
    /// share of [`Metrics::position_10s_m`]: what the position would be with a perfect gyro.
    pub integrated_acc_position_10s_m: f64,
    /// The same figure after removing the one constant accelerometer bias (sensor frame) that
    /// minimises it, fitted to the reference (an oracle): the floor of any calibration whose
    /// accelerometer errors are a constant bias, with a perfect gyro (m); NaN without windows.
    pub integrated_acc_position_10s_best_bias_m: f64,
    /// That oracle bias (m/s², subtracted from the accelerometer); None without windows.
    pub best_constant_acc_bias_mps2: Option<DVec3>,
    /// Number of 10-s windows scored.
    pub windows: usize,
}

/// Rotation angle (rad) between two unit quaternions: `2·acos(|⟨q1, q2⟩|)`.
#[inline]
pub fn angle_between(q1: DQuat, q2: DQuat) -> f64 {
    2.0 * q1.dot(q2).abs().min(1.0).acos()
}

fn rmse_vec(a: &[DVec3], b: &[DVec3]) -> f64 {
    // over the samples where the reference `b` is known (outside a shorter reference's span
    // it is missing)
    let (s, n) = a
        .iter()
        .zip(b)
        .filter(|(_, y)| y.is_finite())
        .fold((0.0, 0usize), |(s, n), (x, y)| {
            (s + (*x - *y).length_squared(), n + 1)
        });
    if n == 0 {
        return f64::NAN;
    }
    (s / n as f64).sqrt()
}

fn check_lengths(what: &str, len: usize, n: usize) -> Result<()> {
    if len != n {
        return Err(Error::new(
            ErrorCode::LengthMismatch,
            format!("{what} has {len} samples but the reference has {n}"),
        ));
    }
    Ok(())
}

/// Score `signals` (raw, baseline or calibrated; the same samples as the reference) against
/// `reference` with local gravity `gravity` (m/s²). See the module docs for the conventions.
///
/// Errors: `LENGTH_MISMATCH` when the sample counts or times differ (by more than half a
/// sample interval), `TOO_FEW_SAMPLES` when the reference orientation is never valid.
pub fn evaluate(signals: &Recording, reference: &Reference, gravity: f64) -> Result<Metrics> {
    signals.validate_structure()?;
    match on_time_base(reference, &signals.t)? {
        Some(r) => evaluate_same_base(signals, &r, gravity),
        None => evaluate_same_base(signals, reference, gravity),
    }
}

/// A note when the reference and the signals it scores do not span the same time (by more
/// than 1 s and 2 %): a reference for another recording still lies around the recording's
/// times and is scored without an error, but its figures mean nothing.
pub fn span_mismatch(reference: &Reference, t: &[f64]) -> Option<String> {
    let (r0, r1) = (*reference.t.first()?, *reference.t.last()?);
    let (s0, s1) = (*t.first()?, *t.last()?);
    let (lr, ls) = (r1 - r0, s1 - s0);
    let off = (r0 - s0).abs().max((r1 - s1).abs());
    (off > 1.0 && off > 0.02 * lr.max(ls)).then(|| {
        format!(
            "the reference spans {lr:.1} s ({r0:.1}–{r1:.1} s) and the recording {ls:.1} s ({s0:.1}–{s1:.1} s): only the common part is scored; if this is not the recording's own reference, the figures mean nothing"
        )
    })
}

/// The reference on the time base `t` of the signals it scores: `None` when it is already on it
/// (same count, times within half a sample), else interpolated there
/// ([`Reference::resampled_to`]): a phone export resampled onto its own grid.
pub fn on_time_base(reference: &Reference, t: &[f64]) -> Result<Option<Reference>> {
    let n = reference.t.len();
    if n >= 2 && reference.q.len() == n && reference.p.len() == n && reference.movement.len() == n {
        let half = 0.5 * (reference.t[n - 1] - reference.t[0]) / (n - 1) as f64;
        let same = t.len() == n
            && t.iter()
                .zip(&reference.t)
                .all(|(a, b)| (a - b).abs() <= half);
        if !same {
            return reference.resampled_to(t).map(Some);
        }
    }
    Ok(None)
}

fn evaluate_same_base(signals: &Recording, reference: &Reference, gravity: f64) -> Result<Metrics> {
    let n = reference.t.len();
    check_lengths("the recording", signals.t.len(), n)?;
    check_lengths("the reference orientation", reference.q.len(), n)?;
    check_lengths("the reference position", reference.p.len(), n)?;
    check_lengths("the reference movement flag", reference.movement.len(), n)?;
    check_lengths("the accelerometer", signals.acc.len(), n)?;
    check_lengths("the gyroscope", signals.gyr.len(), n)?;
    if let Some(v) = &reference.v {
        check_lengths("the reference velocity", v.len(), n)?;
    }
    if n < 2 {
        return Err(Error::new(
            ErrorCode::TooFewSamples,
            format!("evaluation needs at least 2 samples, got {n}"),
        ));
    }
    let half_dt = 0.5 * (reference.t[n - 1] - reference.t[0]) / (n - 1) as f64;
    if let Some(i) = (0..n).find(|&i| (signals.t[i] - reference.t[i]).abs() > half_dt) {
        return Err(Error::new(
            ErrorCode::LengthMismatch,
            format!(
                "the recording's time {:.6} s differs from the reference's {:.6} s at sample {i}",
                signals.t[i], reference.t[i]
            ),
        )
        .at_sample(i));
    }
    if !gravity.is_finite() || gravity <= 0.0 {
        return Err(Error::new(
            ErrorCode::InvalidOptions,
            format!("gravity must be a positive number of m/s^2, got {gravity}"),
        ));
    }

    let acc_rmse_mps2 = match &reference.specific_force {
        Some(f) => {
            check_lengths("the reference specific force", f.len(), n)?;
            Some(rmse_vec(&signals.acc, f))
        }
        None => None,
    };
    let gyr_rmse_dps = match &reference.angular_rate {
        Some(w) => {
            check_lengths("the reference angular rate", w.len(), n)?;
            Some(rmse_vec(&signals.gyr, w).to_degrees())
        }
        None => None,
    };

    // Orientation: gyro-only strapdown from the first valid reference orientation to the end.
    let k0 = reference.q.iter().position(q_valid).ok_or_else(|| {
        Error::new(
            ErrorCode::TooFewSamples,
            "the reference orientation is missing on every sample",
        )
    })?;
    let q_sd = integrate_orientation(reference.q[k0], &reference.t[k0..], &signals.gyr[k0..]);
    let mut sum = 0.0;
    let mut count = 0usize;
    for (j, qs) in q_sd.iter().enumerate() {
        let k = k0 + j;
        if q_valid(&reference.q[k]) && (reference.score_all_samples || reference.movement[k]) {
            sum += angle_between(*qs, reference.q[k]).powi(2);
            count += 1;
        }
    }
    let orientation_rmse_deg = if count > 0 {
        (sum / count as f64).sqrt().to_degrees()
    } else {
        f64::NAN
    };

    // Windows of 10 s.
    let derived;
    let v_ref: &[DVec3] = match &reference.v {
        Some(v) => v,
        None => {
            derived = velocity_from_positions(&reference.t, &reference.p, VELOCITY_HALF_WINDOW_S);
            &derived
        }
    };
    // Prefix count of samples with a missing reference orientation: O(1) window check.
    let mut q_missing = Vec::with_capacity(n + 1);
    q_missing.push(0usize);
    for q in &reference.q {
        let last = q_missing.last().copied().unwrap_or(0);
        q_missing.push(last + usize::from(!q_valid(q)));
    }
    let gn = gravity_enu(gravity);
    let (mut sv, mut sp, mut sa, mut sap) = (0.0, 0.0, 0.0, 0.0);
    // The oracle bias: each window's end-position error is affine in a constant bias b
    // subtracted from the accelerometer, e(b) = e(0) − A b; Σ AᵀA and Σ Aᵀe(0) give the best b.
    let (mut ata, mut ate) = (DMat3::ZERO, DVec3::ZERO);
    let mut windows = 0usize;
    let t = &reference.t;
    // Window j starts at the first sample at or after t[k0] + 5 j s (within half a sample) and
    // ends at the first sample at or after its start + 10 s.
    for j in 0.. {
        let t_start = t[k0] + j as f64 * WINDOW_STEP_S;
        let start = t.partition_point(|&x| x < t_start - half_dt);
        let end = t.partition_point(|&x| x < t[start.min(n - 1)] + WINDOW_S - half_dt);
        if end >= n {
            break;
        }
        let ok = q_missing[end + 1] == q_missing[start]
            && reference.p[start].is_finite()
            && reference.p[end].is_finite()
            && v_ref[start].is_finite()
            && v_ref[end].is_finite();
        if !ok {
            continue;
        }
        let nav = integrate_navigation(
            reference.q[start],
            v_ref[start],
            reference.p[start],
            &t[start..=end],
            &signals.gyr[start..=end],
            &signals.acc[start..=end],
            gravity,
        );
        if let (Some(ve), Some(pe)) = (nav.v.last(), nav.p.last()) {
            sv += (*ve - v_ref[end]).length_squared();
            sp += (*pe - reference.p[end]).length_squared();
        }
        // Accelerometer rotated with the reference orientation (as the strapdown does: the
        // force at the interval's midpoint, turned by the reference's own rotation over the
        // interval, and the same `v dt + a dt²/2` step as `integrate_navigation`, so with a
        // perfect gyro both figures coincide).
        let (mut va, mut pa) = (v_ref[start], reference.p[start]);
        let mut sens = DMat3::ZERO;
        for k in start + 1..=end {
            // sample k over (t_{k−1}, t_k]
            let dt = t[k] - t[k - 1];
            let (qa, qb) = (reference.q[k - 1], reference.q[k]);
            let w_ref = if q_valid(&qb) {
                quat_log(qa.conjugate() * qb) / dt
            } else {
                DVec3::ZERO
            };
            let a = qa * midpoint_force(w_ref, signals.acc[k], dt) + gn;
            pa += va * dt + a * (0.5 * dt * dt);
            va += a * dt;
            // ∂p_end/∂(−b) of this sample: its force turned as above, weighted by the time it
            // acts on the position (½Δt² now, Δt·(t_end − t_k) through the velocity)
            let turn =
                DMat3::from_quat(qa) * (DMat3::IDENTITY + crate::params::skew(w_ref) * (0.5 * dt));
            sens += turn * (0.5 * dt * dt + dt * (t[end] - t[k]));
        }
        sa += (va - v_ref[end]).length_squared();
        let e = pa - reference.p[end];
        sap += e.length_squared();
        ata += sens.transpose() * sens;
        ate += sens.transpose() * e;
        windows += 1;
    }
    let w = windows as f64;
    let rms = |s: f64| {
        if windows > 0 {
            (s / w).sqrt()
        } else {
            f64::NAN
        }
    };
    let (velocity_10s_mps, position_10s_m) = (rms(sv), rms(sp));
    let (integrated_acc_10s_mps, integrated_acc_position_10s_m) = (rms(sa), rms(sap));
    // Σ|e − A b|² = Σ|e|² − 2 bᵀΣAᵀe + bᵀ(ΣAᵀA) b at b = (ΣAᵀA)⁻¹ ΣAᵀe
    let best_bias = (windows > 0 && ata.determinant().abs() > 0.0).then(|| ata.inverse() * ate);
    let integrated_acc_position_10s_best_bias_m = match best_bias {
        Some(b) => rms((sap - 2.0 * b.dot(ate) + b.dot(ata * b)).max(0.0)),
        None => f64::NAN,
    };
    Ok(Metrics {
        acc_rmse_mps2,
        gyr_rmse_dps,
        orientation_rmse_deg,
        velocity_10s_mps,
        position_10s_m,
        integrated_acc_10s_mps,
        integrated_acc_position_10s_m,
        integrated_acc_position_10s_best_bias_m,
        best_constant_acc_bias_mps2: best_bias,
        windows,
    })
}

/// Improvement (%) of `after` over `before`: `(before − after) / before × 100`. NaN when
/// `before` is zero or either value is not finite (the improvement is undefined).
pub fn improvement_pct(before: f64, after: f64) -> f64 {
    if !before.is_finite() || !after.is_finite() || before == 0.0 {
        return f64::NAN;
    }
    (before - after) / before * 100.0
}

/// Errors of a fused orientation estimate (RMSE over the scored samples, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrientationErrors {
    /// Total rotation angle of the error.
    pub total_deg: f64,
    /// Heading (rotation about the vertical) part.
    pub heading_deg: f64,
    /// Inclination (tilt) part.
    pub inclination_deg: f64,
}

/// BROAD's orientation error metric for a fused estimate `q_est` (`q_ns`, one per sample): the
/// error quaternion in the navigation frame `q_e = q_est ⊗ q_ref⁻¹` splits into a heading error
/// `2·|atan2(q_e.z, q_e.w)|` (in [0, 180°]) and an inclination error
/// `2·acos(sqrt(q_e.w² + q_e.z²))`; the total is `2·acos(|q_e.w|)`. RMSE of each over the
/// `movement` samples with a valid reference (always BROAD's convention, also for a simulation).
///
/// Errors: `LENGTH_MISMATCH`, `NON_FINITE` (an estimate is not finite on a scored sample),
/// `TOO_FEW_SAMPLES` (no scored sample).
pub fn fused_orientation_rmse(q_est: &[DQuat], reference: &Reference) -> Result<OrientationErrors> {
    let n = reference.q.len();
    check_lengths("the orientation estimate", q_est.len(), n)?;
    check_lengths("the reference movement flag", reference.movement.len(), n)?;
    let (mut st, mut sh, mut si) = (0.0, 0.0, 0.0);
    let mut count = 0usize;
    for (k, ((&qe, &qr), &moving)) in q_est
        .iter()
        .zip(&reference.q)
        .zip(&reference.movement)
        .enumerate()
    {
        if !moving || !q_valid(&qr) {
            continue;
        }
        if !q_valid(&qe) || qe.length_squared() == 0.0 {
            return Err(Error::new(
                ErrorCode::NonFinite,
                format!("the orientation estimate is not a finite unit quaternion at sample {k}"),
            )
            .at_sample(k));
        }
        let mut e = qe.normalize() * qr.conjugate();
        // q and −q are the same rotation: take w ≥ 0 so that atan2 stays within ±90°.
        if e.w < 0.0 {
            e = -e;
        }
        let heading = 2.0 * e.z.atan2(e.w).abs();
        let incl = 2.0 * (e.w * e.w + e.z * e.z).sqrt().min(1.0).acos();
        let total = 2.0 * e.w.min(1.0).acos();
        st += total * total;
        sh += heading * heading;
        si += incl * incl;
        count += 1;
    }
    if count == 0 {
        return Err(Error::new(
            ErrorCode::TooFewSamples,
            "no movement sample with a valid reference orientation to score",
        ));
    }
    let c = count as f64;
    Ok(OrientationErrors {
        total_deg: (st / c).sqrt().to_degrees(),
        heading_deg: (sh / c).sqrt().to_degrees(),
        inclination_deg: (si / c).sqrt().to_degrees(),
    })
}

/// The trivial calibration anyone could do (the baseline the product must beat): subtract the
/// mean gyro of the rest periods, and scale the accelerometer by one factor so that its
/// magnitude at rest is `gravity` (m/s²). Rest periods come from [`crate::detect::detect_rest`]
/// with the default [`crate::options::RestOptions`].
///
/// The rest magnitude is the length of each rest period's mean specific force (averaging
/// first removes the noise's upward bias of `E‖f‖`), weighted by the period's sample count.
/// Without a rest period the input is returned unchanged with a `NO_REST` warning.
pub fn trivial_baseline(rec: &Recording, gravity: f64) -> Recording {
    let rests = crate::detect::detect_rest(rec, &crate::options::RestOptions::default(), gravity);
    let n = rec.t.len().min(rec.acc.len()).min(rec.gyr.len());
    let mut gyr_sum = DVec3::ZERO;
    let mut mag_sum = 0.0;
    let mut count = 0usize;
    for s in &rests {
        let (a, b) = (s.start.min(n), s.end.min(n));
        if a >= b {
            continue;
        }
        let len = b - a;
        gyr_sum += rec.gyr[a..b].iter().copied().sum::<DVec3>();
        let f_mean = rec.acc[a..b].iter().copied().sum::<DVec3>() / len as f64;
        mag_sum += f_mean.length() * len as f64;
        count += len;
    }
    let mut out = rec.clone();
    if count == 0 || mag_sum <= 0.0 || !gravity.is_finite() || gravity <= 0.0 {
        out.warnings.push(Warning {
            code: WarningCode::NoRest,
            message: "no rest period found: the trivial baseline leaves the signals unchanged"
                .into(),
            sample: None,
        });
        return out;
    }
    let bias = gyr_sum / count as f64;
    let scale = gravity / (mag_sum / count as f64);
    out.gyr.iter_mut().for_each(|w| *w -= bias);
    out.acc.iter_mut().for_each(|f| *f *= scale);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strapdown::{force_for_midpoint, quat_exp};

    const G: f64 = 9.80665;

    /// A stationary-position recording rotating at constant rate `w` (rad/s, sensor frame)
    /// from `q0`, sampled at `rate` Hz for `secs` s, with perfect signals; and its reference.
    fn rotating(w: DVec3, q0: DQuat, rate: f64, secs: f64) -> (Recording, Reference) {
        let n = (secs * rate).round() as usize + 1;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let q: Vec<DQuat> = t.iter().map(|&s| q0 * quat_exp(w * s)).collect();
        // at rest in space: the force of each interval's middle is gravity's reaction (sample k
        // covers the interval that ends at t_k, and starts at orientation q_{k−1})
        let dt = 1.0 / rate;
        let acc: Vec<DVec3> = (0..n)
            .map(|k| {
                let qa = q0 * quat_exp(w * (k as f64 - 1.0) / rate);
                force_for_midpoint(w, qa.conjugate() * DVec3::new(0.0, 0.0, G), dt)
            })
            .collect();
        let gyr = vec![w; n];
        let rec = Recording::new(t.clone(), acc, gyr, None).unwrap();
        let r = Reference {
            t,
            q,
            p: vec![DVec3::new(1.0, 2.0, 3.0); n],
            v: Some(vec![DVec3::ZERO; n]),
            movement: vec![true; n],
            specific_force: Some(rec.acc.clone()),
            angular_rate: Some(rec.gyr.clone()),
            score_all_samples: true,
        };
        (rec, r)
    }

    #[test]
    fn perfect_signals_score_zero_and_windows_are_counted() {
        let q0 = DQuat::from_rotation_x(0.3) * DQuat::from_rotation_y(-0.2);
        let (rec, r) = rotating(DVec3::new(0.1, -0.2, 0.4), q0, 100.0, 60.0);
        let m = evaluate(&rec, &r, G).unwrap();
        assert!(m.acc_rmse_mps2.unwrap() < 1e-12);
        assert!(m.gyr_rmse_dps.unwrap() < 1e-12);
        assert!(m.orientation_rmse_deg < 1e-6, "{}", m.orientation_rmse_deg);
        assert!(m.velocity_10s_mps < 1e-9, "{}", m.velocity_10s_mps);
        assert!(m.position_10s_m < 1e-9);
        assert!(m.integrated_acc_10s_mps < 1e-9);
        assert!(m.integrated_acc_position_10s_m < 1e-9);
        // starts at 0, 5, …, 50 s: 11 windows end within the 60 s
        assert_eq!(m.windows, 11);
    }

    #[test]
    fn gyro_bias_error_grows_linearly() {
        // Constant rate about z with a bias along the same axis: the error angle is |b| t.
        let w = DVec3::new(0.0, 0.0, 0.5);
        let b = DVec3::new(0.0, 0.0, 0.01);
        let rate = 100.0;
        let (mut rec, r) = rotating(w, DQuat::IDENTITY, rate, 30.0);
        rec.gyr.iter_mut().for_each(|g| *g += b);
        let m = evaluate(&rec, &r, G).unwrap();
        let n = rec.len();
        let expect = ((0..n)
            .map(|k| (0.01 * k as f64 / rate).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt()
            .to_degrees();
        assert!(
            (m.orientation_rmse_deg - expect).abs() < 1e-6 * expect,
            "{} vs {expect}",
            m.orientation_rmse_deg
        );
        // ≈ |b| T / √3 for a linear growth
        assert!((expect - 0.01f64.to_degrees() * 30.0 / 3f64.sqrt()).abs() < 0.01);
        assert!((m.gyr_rmse_dps.unwrap() - 0.01f64.to_degrees()).abs() < 1e-9);
        // the heading error does not tilt: no gravity leak, velocity stays exact
        assert!(m.velocity_10s_mps < 1e-9);
    }

    #[test]
    fn tilt_bias_leaks_gravity_into_velocity() {
        // Stationary, a bias about x: the attitude tilts by b t and gravity leaks horizontally:
        // after 10 s, |Δv| = g ∫ sin(b t) dt ≈ g b T² / 2.
        let b = 0.002;
        let (mut rec, r) = rotating(DVec3::ZERO, DQuat::IDENTITY, 100.0, 20.0);
        rec.gyr.iter_mut().for_each(|g| g.x += b);
        let m = evaluate(&rec, &r, G).unwrap();
        let expect = G * b * 100.0 / 2.0;
        assert!(
            (m.velocity_10s_mps - expect).abs() < 0.02 * expect,
            "{} vs {expect}",
            m.velocity_10s_mps
        );
        assert!(
            m.integrated_acc_10s_mps < 1e-9,
            "reference attitude: no leak"
        );
    }

    #[test]
    fn accelerometer_bias_gives_half_b_t_squared_of_position() {
        // Static, tilted so that the sensor's x axis stays horizontal (a rotation about x):
        // a bias b along x integrates to ½ b T² = 0.5 m after T = 10 s, with the reference
        // orientation; the velocity to b T = 0.1 m/s.
        let b = 0.01;
        let q0 = DQuat::from_rotation_x(0.4);
        let (mut rec, r) = rotating(DVec3::ZERO, q0, 100.0, 30.0);
        rec.acc.iter_mut().for_each(|f| f.x += b);
        let m = evaluate(&rec, &r, G).unwrap();
        assert_eq!(m.windows, 5);
        let expect = 0.5 * b * WINDOW_S * WINDOW_S;
        assert!(
            (m.integrated_acc_position_10s_m - expect).abs() < 0.02 * expect,
            "{} vs {expect}",
            m.integrated_acc_position_10s_m
        );
        assert!((m.integrated_acc_10s_mps - b * WINDOW_S).abs() < 0.02 * b * WINDOW_S);
        // the gyro is perfect: the free strapdown's position error is the same figure
        assert!((m.position_10s_m - m.integrated_acc_position_10s_m).abs() < 1e-9);
        // a gyro bias does not enter it (the reference orientation is used)
        rec.gyr.iter_mut().for_each(|g| g.y += 0.002);
        let m2 = evaluate(&rec, &r, G).unwrap();
        assert!(m2.position_10s_m > 2.0 * m.position_10s_m);
        assert!((m2.integrated_acc_position_10s_m - m.integrated_acc_position_10s_m).abs() < 1e-12);
        // shorter than a window: no figure
        let (rec, r) = rotating(DVec3::ZERO, q0, 100.0, 8.0);
        let m = evaluate(&rec, &r, G).unwrap();
        assert_eq!(m.windows, 0);
        assert!(m.integrated_acc_position_10s_m.is_nan() && m.position_10s_m.is_nan());
    }

    #[test]
    fn the_oracle_bias_is_the_constant_accelerometer_bias() {
        // Turning in place, so that every axis of a body-frame bias shows in the windows.
        let q0 = DQuat::from_rotation_x(0.3);
        let (mut rec, r) = rotating(DVec3::new(0.05, -0.1, 0.2), q0, 100.0, 60.0);
        let b = DVec3::new(0.03, -0.02, 0.05);
        rec.acc.iter_mut().for_each(|f| *f += b);
        let m = evaluate(&rec, &r, G).unwrap();
        assert!(m.integrated_acc_position_10s_m > 1.0);
        assert!(m.integrated_acc_position_10s_best_bias_m < 1e-6);
        let fit = m.best_constant_acc_bias_mps2.unwrap();
        assert!((fit - b).length() < 1e-8, "{fit:?}");
        // a scale error is no constant bias: the floor is above zero, below the figure itself
        rec.acc.iter_mut().for_each(|f| *f *= 1.002);
        let m = evaluate(&rec, &r, G).unwrap();
        let floor = m.integrated_acc_position_10s_best_bias_m;
        assert!(
            floor > 1e-3 && floor < m.integrated_acc_position_10s_m,
            "{floor}"
        );
        // without windows there is no oracle
        let (rec, r) = rotating(DVec3::ZERO, q0, 100.0, 8.0);
        let m = evaluate(&rec, &r, G).unwrap();
        assert!(m.best_constant_acc_bias_mps2.is_none());
        assert!(m.integrated_acc_position_10s_best_bias_m.is_nan());
    }

    #[test]
    fn only_movement_samples_are_scored_when_asked() {
        let b = DVec3::new(0.0, 0.0, 0.02);
        let (mut rec, mut r) = rotating(DVec3::ZERO, DQuat::IDENTITY, 50.0, 20.0);
        rec.gyr.iter_mut().for_each(|g| *g += b);
        r.score_all_samples = false;
        // score only the first second: the error there is tiny
        r.movement
            .iter_mut()
            .enumerate()
            .for_each(|(k, m)| *m = k <= 50);
        let m = evaluate(&rec, &r, G).unwrap();
        assert!(
            m.orientation_rmse_deg < 0.02f64.to_degrees(),
            "{}",
            m.orientation_rmse_deg
        );
        r.score_all_samples = true;
        let m2 = evaluate(&rec, &r, G).unwrap();
        assert!(m2.orientation_rmse_deg > 5.0 * m.orientation_rmse_deg);
    }

    #[test]
    fn missing_reference_is_skipped() {
        let (rec, mut r) = rotating(DVec3::new(0.0, 0.1, 0.0), DQuat::IDENTITY, 100.0, 40.0);
        let nanq = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
        // missing orientation at the start: the strapdown starts at the first valid sample
        for k in 0..300 {
            r.q[k] = nanq;
        }
        // a gap inside the window starting at t = 3 s (+5 s steps from the first valid sample)
        r.q[1500] = nanq;
        r.p[3800] = DVec3::splat(f64::NAN);
        let m = evaluate(&rec, &r, G).unwrap();
        assert!(m.orientation_rmse_deg < 1e-6);
        // starts 3, 8, …, 28 s (6 windows fit in 40 s); the gap at 15 s drops 8 s and 13 s,
        // the missing position at 38 s drops the window 28–38 s
        assert_eq!(m.windows, 3);
        assert!(m.position_10s_m < 1e-9);
        // no reference velocity: derived from the (constant) positions
        r.v = None;
        let m = evaluate(&rec, &r, G).unwrap();
        assert!(m.velocity_10s_mps < 1e-9);
    }

    #[test]
    fn mismatched_lengths_are_an_error() {
        let (rec, mut r) = rotating(DVec3::ZERO, DQuat::IDENTITY, 100.0, 5.0);
        r.t.pop();
        r.q.pop();
        r.p.pop();
        r.movement.pop();
        // one sample short: the recording's last sample has no reference and is not scored
        assert!(evaluate(&rec, &r, G).is_ok());
        // no time in common
        let (rec, mut r) = rotating(DVec3::ZERO, DQuat::IDENTITY, 100.0, 5.0);
        r.t.iter_mut().for_each(|t| *t += 30.0);
        assert_eq!(
            evaluate(&rec, &r, G).unwrap_err().code,
            ErrorCode::LengthMismatch
        );
        // the fused metric still wants one estimate per reference sample
        let (_, r) = rotating(DVec3::ZERO, DQuat::IDENTITY, 100.0, 5.0);
        assert_eq!(
            fused_orientation_rmse(&r.q[1..], &r).unwrap_err().code,
            ErrorCode::LengthMismatch
        );
    }

    #[test]
    fn velocity_from_positions_differentiates_exactly_on_lines() {
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let p: Vec<DVec3> = t.iter().map(|&s| DVec3::new(2.0 * s, -s, 0.5)).collect();
        let v = velocity_from_positions(&t, &p, 0.05);
        assert!(!v[4].is_finite() && !v[195].is_finite());
        for x in &v[5..195] {
            assert!((*x - DVec3::new(2.0, -1.0, 0.0)).length() < 1e-9);
        }
    }

    #[test]
    fn fused_errors_split_heading_and_inclination() {
        let (_, mut r) = rotating(DVec3::new(0.2, 0.1, 0.3), DQuat::IDENTITY, 10.0, 10.0);
        // a heading error of 10° in the navigation frame
        let yaw = DQuat::from_rotation_z(10f64.to_radians());
        let q: Vec<DQuat> = r.q.iter().map(|q| yaw * *q).collect();
        let e = fused_orientation_rmse(&q, &r).unwrap();
        assert!((e.heading_deg - 10.0).abs() < 1e-9);
        assert!(e.inclination_deg < 1e-6);
        assert!((e.total_deg - 10.0).abs() < 1e-9);
        // a tilt of 4°, with the sign of the quaternion flipped (same rotation)
        let tilt = DQuat::from_rotation_x(4f64.to_radians());
        let q: Vec<DQuat> = r.q.iter().map(|q| -(tilt * *q)).collect();
        let e = fused_orientation_rmse(&q, &r).unwrap();
        assert!(e.heading_deg < 1e-6);
        assert!((e.inclination_deg - 4.0).abs() < 1e-9);
        // heading error near 180° stays in [0, 180]
        let yaw = DQuat::from_rotation_z(179f64.to_radians());
        let q: Vec<DQuat> = r.q.iter().map(|q| yaw * *q).collect();
        let e = fused_orientation_rmse(&q, &r).unwrap();
        assert!((e.heading_deg - 179.0).abs() < 1e-9);
        // no scored sample
        r.movement.iter_mut().for_each(|m| *m = false);
        assert_eq!(
            fused_orientation_rmse(&q, &r).unwrap_err().code,
            ErrorCode::TooFewSamples
        );
    }

    #[test]
    fn a_reference_of_another_span_is_noted() {
        let (_, r) = rotating(DVec3::new(0.2, 0.1, 0.3), DQuat::IDENTITY, 100.0, 10.0);
        // the same span: nothing to say
        assert_eq!(span_mismatch(&r, &r.t), None);
        // 0.5 s shorter at the end: within 1 s
        let n = r.t.len();
        assert_eq!(span_mismatch(&r, &r.t[..n - 50]), None);
        // 3 s shorter: noted, with both spans
        let note = span_mismatch(&r, &r.t[..n - 300]).expect("noted");
        assert!(
            note.contains("the reference spans 10.0 s") && note.contains("the recording 7.0 s"),
            "{note}"
        );
    }

    /// A reference that covers only part of the recording scores that part (it was an error,
    /// while a longer reference was scored on the common part); one with no time in common is
    /// an error saying so.
    #[test]
    fn a_reference_shorter_than_the_recording_scores_the_overlap() {
        let (_, r) = rotating(DVec3::new(0.2, 0.1, 0.3), DQuat::IDENTITY, 100.0, 10.0);
        let n = r.t.len();
        let short = Reference {
            t: r.t[..n / 2].to_vec(),
            q: r.q[..n / 2].to_vec(),
            p: r.p[..n / 2].to_vec(),
            v: None,
            movement: r.movement[..n / 2].to_vec(),
            specific_force: None,
            angular_rate: None,
            score_all_samples: r.score_all_samples,
        };
        let at = short.resampled_to(&r.t).expect("the overlap is scored");
        assert_eq!(at.t.len(), n);
        assert!(at.q[n / 4].is_finite() && at.movement[n / 4] == r.movement[n / 4]);
        assert!(at.q[n - 1].is_nan() && at.p[n - 1].is_nan() && !at.movement[n - 1]);
        let later: Vec<f64> = r.t.iter().map(|t| t + 100.0).collect();
        let e = short.resampled_to(&later).unwrap_err();
        assert_eq!(e.code, ErrorCode::LengthMismatch);
        assert!(
            e.message.contains("have no time in common"),
            "{}",
            e.message
        );
    }

    #[test]
    fn improvement_is_relative_to_before() {
        assert!((improvement_pct(2.0, 0.5) - 75.0).abs() < 1e-12);
        assert!((improvement_pct(1.0, 1.5) + 50.0).abs() < 1e-12);
        assert!(improvement_pct(0.0, 1.0).is_nan());
        assert!(improvement_pct(f64::NAN, 1.0).is_nan());
    }
}
