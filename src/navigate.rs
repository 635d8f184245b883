//! Navigation with the calibrated signals (DESIGN §7).
//!
//! Orientation: strapdown of the corrected gyro, smoothed by a two-filter smoother (a forward
//! and a backward error-state Kalman filter on the 3-D attitude error, fused by their
//! covariances). Measurements: the accelerometer's gravity direction (tight at rest, loose in
//! motion, scaled by how far ‖f‖ is from g and how fast the sensor turns), and the magnetic
//! heading where the field was judged homogeneous by the adjustment *and* its magnitude and dip
//! match the reference field, so a locally constant but deflected field does not pull the
//! heading. The reference is the field of the first quiet rest, or with a declared earth field
//! (`options.earth_field`) the first quiet rest whose field is the earth's; the output says
//! which (`Navigation::heading_reference`) and whether the heading is magnetic north.
//!
//! Position: strapdown with the local gravity, zero velocity at every rest period, the
//! velocity drift between two rests removed linearly, and loop closures applied as a linear
//! position correction over their span.

use crate::calibration::{Heading, HeadingReference, Navigation, Span};
use crate::error::Result;
use crate::options::{CalibrationOptions, EarthField};
use crate::recording::Recording;
use crate::strapdown::{gravity_enu, midpoint_force, quat_exp};
use glam::{DMat3, DQuat, DVec3};

/// Attitude error-state Kalman filter (3 states: rotation error in the navigation frame).
#[derive(Clone, Copy)]
struct AttFilter {
    q: DQuat,
    p: DMat3,
}

/// Tunables of the orientation smoother (rad, per sample unless stated).
struct AttNoise {
    /// Gyro noise per sample (rad/s).
    gyr: f64,
    /// Gravity direction σ at rest (rad).
    acc_rest: f64,
    /// Gravity direction σ in motion (rad), before inflation.
    acc_move: f64,
    /// Magnetic heading σ (rad).
    mag: f64,
}

fn axis_angle_between_h(a: DVec3, b: DVec3) -> f64 {
    // signed angle about +z from the horizontal part of a to that of b
    (a.x * b.y - a.y * b.x).atan2(a.x * b.x + a.y * b.y)
}

impl AttFilter {
    fn predict(&mut self, w: DVec3, dt: f64, sign: f64, noise: &AttNoise) {
        // q_{k+1} = q_k Exp(ω dt) (forward) or q_{k-1} = q_k Exp(−ω dt) (backward)
        self.q = (self.q * quat_exp(w * (sign * dt))).normalize();
        let qn = noise.gyr * noise.gyr * dt * dt + 1e-12;
        self.p += DMat3::from_diagonal(DVec3::splat(qn));
    }

    /// Generic update with measurement z = H δθ + n, n ~ N(0, σ² I), H 3×3 (rows may be zero).
    fn update(&mut self, h: DMat3, z: DVec3, sigma: f64) {
        let s = h * self.p * h.transpose() + DMat3::from_diagonal(DVec3::splat(sigma * sigma));
        if s.determinant().abs() < 1e-30 {
            return;
        }
        let k = self.p * h.transpose() * s.inverse();
        let dx = k * z;
        self.q = (quat_exp(dx) * self.q).normalize();
        self.p = (DMat3::IDENTITY - k * h) * self.p;
        self.p = (self.p + self.p.transpose()) * 0.5;
    }

    fn update_gravity(&mut self, f: DVec3, sigma: f64) {
        let v = (self.q * f).normalize_or_zero();
        if v == DVec3::ZERO {
            return;
        }
        // Exp(δθ) v = ẑ  ⇒  −[v]× δθ = ẑ − v
        let h = -crate::params::skew(v);
        self.update(h, DVec3::Z - v, sigma);
    }

    /// Scalar update of the heading (the z component of the error): H = [0 0 1], z = δψ.
    fn update_heading(&mut self, m: DVec3, m_ref: DVec3, sigma: f64) {
        let v = self.q * m;
        let dpsi = axis_angle_between_h(v, m_ref);
        let pz = self.p.z_axis; // P H ᵀ (P is symmetric)
        let s = pz.z + sigma * sigma;
        if s <= 0.0 {
            return;
        }
        let k = pz / s;
        self.q = (quat_exp(k * dpsi) * self.q).normalize();
        // P ← (I − K H) P = P − K (H P) = P − K pzᵀ
        self.p -= DMat3::from_cols(k * pz.x, k * pz.y, k * pz.z);
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

/// Initial attitude from a mean specific force (roll, pitch) and optionally a field (yaw):
/// the rotation that maps `f` to +z and the horizontal field to +y (north).
pub fn initial_attitude(f: DVec3, m: Option<DVec3>) -> DQuat {
    let up = f.normalize();
    let q_tilt = DQuat::from_rotation_arc(up, DVec3::Z);
    match m {
        Some(m) => {
            let mn = q_tilt * m;
            let yaw = (mn.x).atan2(mn.y); // rotate the horizontal field onto +y
            (DQuat::from_rotation_z(yaw) * q_tilt).normalize()
        }
        None => q_tilt,
    }
}

/// Navigation output for a corrected recording.
pub fn navigate(
    rec: &Recording,
    rests: &[Span],
    mag_weight: Vec<f64>,
    opts: &CalibrationOptions,
    use_mag: bool,
    rejected_closures: &[Option<usize>],
    mag_left_out: &[bool],
) -> Result<Navigation> {
    let n = rec.len();
    // Samples whose field the calibration left out (`MAG_STUCK`, `MAG_SPIKES`; empty: none).
    let left_out = |k: usize| mag_left_out.get(k).copied().unwrap_or(false);
    // The mean field over s..e without them (the plain mean if all are).
    let field_mean = |m: &[DVec3], s: usize, e: usize| {
        let (sum, count) = (s..e)
            .filter(|&k| !left_out(k))
            .fold((DVec3::ZERO, 0usize), |(a, c), k| (a + m[k], c + 1));
        if count > 0 {
            sum / count as f64
        } else {
            m[s..e].iter().copied().sum::<DVec3>() / (e - s) as f64
        }
    };
    let g = opts.gravity;
    let mut rest = vec![false; n];
    for r in rests {
        rest[r.start..r.end].iter_mut().for_each(|x| *x = true);
    }
    let mean =
        |v: &[DVec3], s: usize, e: usize| v[s..e].iter().copied().sum::<DVec3>() / (e - s) as f64;
    let (s0, e0) = rests
        .first()
        .map(|r| (r.start, r.end))
        .unwrap_or((0, n.min(10)));
    let f0 = mean(&rec.acc, s0, e0);
    // Reference field: the mean field of the first quiet rest (with a declared earth field, the
    // first quiet rest whose field is the earth's; without a quiet rest, the first second).
    let mag = rec.mag.as_ref().filter(|_| use_mag);
    let mut reference = None;
    if let Some(m) = mag {
        let field_at = |s: usize, e: usize| ReferenceField {
            m: field_mean(m, s, e),
            f: mean(&rec.acc, s, e),
            span: (rec.t[s], rec.t[e - 1]),
        };
        // A rest is quiet when the adjustment kept (weight > 0) at least 80 % of its field
        // samples; its field is the mean of those. (A mean weight would not do: Tukey's weight
        // of pure noise averages about 0.75.) Samples left out by design (stuck, spiked) do not
        // count, nor those paired with one in the shortest-span update (their weight is 0 too):
        // with one spike in 14 samples no rest was quiet any more.
        let quiet: Vec<ReferenceField> = rests
            .iter()
            .filter_map(|r| {
                let eligible = (r.start..r.end)
                    .filter(|&k| !left_out(k) && !left_out(k + 1))
                    .count();
                let kept: Vec<usize> = (r.start..r.end).filter(|&k| mag_weight[k] > 0.0).collect();
                let (&first, &last) = (kept.first()?, kept.last()?);
                (kept.len() * 5 >= eligible * 4).then(|| ReferenceField {
                    m: kept.iter().map(|&k| m[k]).sum::<DVec3>() / kept.len() as f64,
                    f: kept.iter().map(|&k| rec.acc[k]).sum::<DVec3>() / kept.len() as f64,
                    span: (rec.t[first], rec.t[last]),
                })
            })
            .collect();
        reference = match &opts.earth_field {
            Some(earth) => quiet.iter().find(|c| c.matches(earth)).or(quiet.first()),
            None => quiet.first(),
        }
        .copied()
        // No undisturbed rest: the first second of data.
        .or_else(|| Some(field_at(0, n.min((1.0 / rec.median_dt()) as usize + 1))));
    }
    // Reference field in ENU (horizontal part points north).
    let m_ref_n = reference.map(|r| initial_attitude(r.f, Some(r.m)) * r.m);
    let heading_reference = reference.map(|r| r.describe(opts.earth_field.as_ref()));
    let heading = match &heading_reference {
        None => Heading::Relative,
        Some(h) if h.is_earth_field == Some(false) => Heading::Local,
        Some(_) => Heading::Absolute,
    };
    let q0 = match (m_ref_n, mag) {
        (Some(mrn), Some(m)) => {
            // yaw at the start from the start's field, compared with the reference field
            let m0 = field_mean(m, s0, e0);
            let tilt = initial_attitude(f0, None);
            let v = tilt * m0;
            let yaw = axis_angle_between_h(v, mrn);
            (DQuat::from_rotation_z(yaw) * tilt).normalize()
        }
        _ => initial_attitude(f0, None),
    };
    let dt_med = rec.median_dt();
    let noise = AttNoise {
        gyr: opts.noise.gyr.unwrap_or(0.003).max(1e-4) * 3.0,
        acc_rest: 0.003,
        acc_move: 0.03,
        mag: 0.05,
    };
    let mag_ok = |k: usize| -> Option<(DVec3, DVec3)> {
        let (m, mrn) = (mag?, m_ref_n?);
        if mag_weight[k] < 0.5 {
            return None;
        }
        let mk = m[k];
        let (nm, nr) = (mk.length(), mrn.length());
        if (nm - nr).abs() > 0.05 * nr {
            return None;
        }
        // dip: the angle between field and gravity must match the reference's
        let dip = (mk.dot(rec.acc[k]) / (nm * rec.acc[k].length()).max(1e-9))
            .clamp(-1.0, 1.0)
            .acos();
        // both angles against the specific force, which points up (+z) at rest
        let dip_ref = (mrn.z / nr).clamp(-1.0, 1.0).acos();
        if (dip - dip_ref).abs() > 3f64.to_radians() {
            return None;
        }
        Some((mk, mrn))
    };
    let acc_sigma = |k: usize| -> f64 {
        if rest[k] {
            noise.acc_rest
        } else {
            let f = rec.acc[k];
            let dev = (f.length() - g).abs() / g;
            let turn = rec.gyr[k].length();
            noise.acc_move * (1.0 + 30.0 * dev + 2.0 * turn)
        }
    };
    let every = ((0.01 / dt_med).round() as usize).max(1); // measurement updates at ≤ 100 Hz

    // Forward filter. Its orientations are kept in the output vector (the backward pass fuses
    // them in place) and its covariances compactly (symmetric, f32: they only weigh the fusion).
    let mut q_out: Vec<DQuat> = Vec::with_capacity(n);
    let mut p_fw: Vec<[f32; 6]> = Vec::with_capacity(n);
    let pack = |p: &DMat3| {
        [
            p.x_axis.x, p.y_axis.x, p.z_axis.x, p.y_axis.y, p.z_axis.y, p.z_axis.z,
        ]
        .map(|v| v as f32)
    };
    let unpack = |p: &[f32; 6]| {
        let v = p.map(f64::from);
        DMat3::from_cols(
            DVec3::new(v[0], v[1], v[2]),
            DVec3::new(v[1], v[3], v[4]),
            DVec3::new(v[2], v[4], v[5]),
        )
    };
    let mut f = AttFilter {
        q: q0,
        p: DMat3::from_diagonal(DVec3::new(
            1e-4,
            1e-4,
            if m_ref_n.is_some() { 0.05 } else { 1e-6 },
        )),
    };
    // Sample k covers (t_{k−1}, t_k] (`strapdown`'s time stamps): its measurements act on the
    // state at the interval's start (the magnetometer's field is the one there, the
    // accelerometer's force turned to the interval's middle), then its rate carries the state to
    // t_k. Sample 0's interval is taken as long as the next one.
    //
    // Across a gap in the time stamps (`recording::is_gap`) nothing is known of the motion: the
    // sample after it is integrated over one median interval (the trajectory is joined across
    // the gap, not extrapolated through it with one sample's rate: a 5-s gap in a walk put the
    // end 1.1 km off, tests/hardening.rs), and the attitude's covariance is widened by 1 rad/s of unknown rotation
    // over the gap (at most 1 rad²), so the measurements after it set the orientation again.
    let raw_interval = |k: usize| -> f64 {
        match k {
            0 if n > 1 => rec.t[1] - rec.t[0],
            0 => 0.0,
            _ => rec.t[k] - rec.t[k - 1],
        }
    };
    let interval = |k: usize| -> f64 {
        let dt = raw_interval(k);
        if crate::recording::is_gap(dt, dt_med) {
            dt_med
        } else {
            dt
        }
    };
    let gap_variance = |k: usize| -> f64 {
        let dt = raw_interval(k);
        if crate::recording::is_gap(dt, dt_med) {
            (dt * dt).min(1.0)
        } else {
            0.0
        }
    };
    let measure = |f: &mut AttFilter, k: usize| {
        if k % every == 0 {
            let fm = midpoint_force(rec.gyr[k], rec.acc[k], interval(k));
            f.update_gravity(fm, acc_sigma(k));
            if let Some((m, mrn)) = mag_ok(k) {
                f.update_heading(m, mrn, noise.mag);
            }
        }
    };
    for k in 0..n {
        measure(&mut f, k);
        f.predict(rec.gyr[k], interval(k), 1.0, &noise);
        f.p += DMat3::from_diagonal(DVec3::splat(gap_variance(k)));
        q_out.push(f.q);
        p_fw.push(pack(&f.p));
    }
    // Backward filter, started from the forward end state with a wide covariance. At t_k it
    // holds the measurements of samples k+1 … n−1, the forward filter those of 0 … k: sample
    // k+1's rate carries it back to t_k, where (as forward) sample k+1's measurements act.
    let mut b = AttFilter {
        q: q_out[n - 1],
        p: DMat3::from_diagonal(DVec3::splat(1.0)),
    };
    for k in (0..n).rev() {
        if k + 1 < n {
            b.predict(rec.gyr[k + 1], interval(k + 1), -1.0, &noise);
            b.p += DMat3::from_diagonal(DVec3::splat(gap_variance(k + 1)));
            measure(&mut b, k + 1);
        }
        let pf = unpack(&p_fw[k]);
        let pb = b.p;
        let qf = q_out[k];
        let d = crate::strapdown::quat_log(b.q * qf.inverse()); // backward − forward, nav frame
        let s = pf + pb;
        let delta = if s.determinant().abs() > 1e-30 {
            pf * s.inverse() * d
        } else {
            DVec3::ZERO
        };
        q_out[k] = (quat_exp(delta) * qf).normalize();
    }

    // Velocity and position.
    let gn = gravity_enu(g);
    let mut v = vec![DVec3::ZERO; n];
    let mut p = vec![DVec3::ZERO; n];
    // the specific force of sample k (over (t_{k−1}, t_k]) in the navigation frame, with gravity
    let accel = |k: usize| -> DVec3 {
        q_out[k - 1] * midpoint_force(rec.gyr[k], rec.acc[k], interval(k)) + gn
    };
    for k in 0..n.saturating_sub(1) {
        let dt = interval(k + 1);
        let a = accel(k + 1);
        v[k + 1] = if rest[k + 1] {
            DVec3::ZERO
        } else {
            v[k] + a * dt
        };
    }
    // Remove the velocity drift between rests: at the start of a rest the velocity is zero.
    let mut seg_start = 0usize;
    for k in 1..n {
        let is_seg_end = rest[k] && !rest[k - 1];
        if is_seg_end && k > seg_start + 1 {
            // velocity just before the rest (integrated) should be 0
            let v_end = v[k - 1] + accel(k) * interval(k);
            let (ta, tb) = (rec.t[seg_start], rec.t[k]);
            for (vj, tj) in v[seg_start..k].iter_mut().zip(&rec.t[seg_start..k]) {
                *vj -= v_end * ((tj - ta) / (tb - ta));
            }
        }
        if rest[k - 1] && !rest[k] {
            seg_start = k - 1;
        }
    }
    for k in 0..n.saturating_sub(1) {
        let dt = interval(k + 1);
        p[k + 1] = p[k] + (v[k] + v[k + 1]) * (0.5 * dt);
    }
    // Loop closures: the position error at t_b is removed linearly over [t_a, t_b].
    // (the adjustment warns about a closure outside the recording, LOOP_CLOSURE_SKIPPED)
    // (a closure the adjustment found contradicted by the motion is left out:
    // LOOP_CLOSURE_REJECTED; `None` is the closure of `returns_to_start`)
    let mut closures: Vec<(f64, f64)> = opts
        .loop_closures
        .iter()
        .enumerate()
        .filter(|(i, l)| l.within(&rec.t) && !rejected_closures.contains(&Some(*i)))
        .map(|(_, l)| (l.t_a, l.t_b))
        .collect();
    if opts.returns_to_start && rests.len() >= 2 && !rejected_closures.contains(&None) {
        closures.push((rests[0].t_end, rests[rests.len() - 1].t_start));
    }
    for (ta, tb) in closures {
        let ka = rec.t.partition_point(|&x| x < ta).min(n - 1);
        let kb = rec.t.partition_point(|&x| x < tb).min(n - 1);
        if kb <= ka {
            continue;
        }
        let e = p[kb] - p[ka];
        let (ta, tb) = (rec.t[ka], rec.t[kb]);
        for (j, pj) in p.iter_mut().enumerate().skip(ka + 1) {
            let s = ((rec.t[j] - ta) / (tb - ta)).min(1.0);
            *pj -= e * s;
        }
    }
    Ok(Navigation {
        t: rec.t.clone(),
        q: q_out,
        v,
        p,
        rest,
        mag_weight,
        heading,
        heading_reference,
    })
}

/// The field the magnetic heading is measured against, in the sensor frame, with the specific
/// force at the same place (which points up).
#[derive(Clone, Copy)]
struct ReferenceField {
    m: DVec3,
    f: DVec3,
    span: (f64, f64),
}

/// Earth's fields lie between about 22 and 67 µT: a field outside these bounds (with margin for
/// the magnetometer's scale factor, which rotations do not reveal) is not the earth's.
pub(crate) const EARTH_FIELD_RANGE_UT: (f64, f64) = (20.0, 70.0);

impl ReferenceField {
    /// Inclination (deg, positive below the horizon): the field makes 90° + I with *up*.
    fn inclination_deg(&self) -> f64 {
        self.m.angle_between(self.f).to_degrees() - 90.0
    }

    fn matches(&self, earth: &EarthField) -> bool {
        let magnitude = self.m.length();
        (magnitude - earth.magnitude_ut).abs() <= earth.magnitude_tolerance * earth.magnitude_ut
            && (self.inclination_deg() - earth.inclination_deg).abs()
                <= earth.inclination_tolerance_deg
    }

    fn describe(&self, earth: Option<&EarthField>) -> HeadingReference {
        let magnitude = self.m.length();
        let plausible = (EARTH_FIELD_RANGE_UT.0..=EARTH_FIELD_RANGE_UT.1).contains(&magnitude);
        HeadingReference {
            t_start: self.span.0,
            t_end: self.span.1,
            magnitude_ut: magnitude,
            inclination_deg: self.inclination_deg(),
            is_earth_field: match earth {
                Some(e) => Some(self.matches(e)),
                None if !plausible => Some(false),
                None => None,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rest periods [0, first_end) and [second_start, n) of a recording sampled at `rate` Hz
    /// from t = 0.
    fn two_rests(first_end: usize, second_start: usize, n: usize, rate: f64) -> [Span; 2] {
        let t = |k: usize| k as f64 / rate;
        [
            Span {
                start: 0,
                end: first_end,
                t_start: 0.0,
                t_end: t(first_end - 1),
            },
            Span {
                start: second_start,
                end: n,
                t_start: t(second_start),
                t_end: t(n - 1),
            },
        ]
    }

    #[test]
    fn initial_attitude_levels_and_points_north() {
        // sensor rotated 90° about z: its x axis points north; field has a north and down part
        let q_true = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let f = q_true.inverse() * DVec3::new(0.0, 0.0, 9.81);
        let m = q_true.inverse() * DVec3::new(0.0, 20.0, -40.0);
        let q = initial_attitude(f, Some(m));
        assert!(
            q.angle_between(q_true) < 1e-9,
            "{}",
            q.angle_between(q_true)
        );
    }

    #[test]
    fn magnetic_heading_corrects_a_gyro_that_under_reports_a_turn_by_2_percent() {
        // rest 2 s, a 90° turn about the vertical in 2 s, rest 2 s; the gyro reports 98 %
        // of the turn, the (homogeneous) field is exact: the heading must follow the field.
        let rate = 100.0;
        let n = 601;
        let turn = |t: f64| -> f64 {
            let s = ((t - 2.0) / 2.0).clamp(0.0, 1.0);
            std::f64::consts::FRAC_PI_2 * (s * s * (3.0 - 2.0 * s))
        };
        let field_n = DVec3::new(0.0, 20.0, -40.0);
        let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let q: Vec<DQuat> = t
            .iter()
            .map(|&tk| DQuat::from_rotation_z(turn(tk)))
            .collect();
        let acc: Vec<DVec3> = q
            .iter()
            .map(|qk| qk.inverse() * DVec3::new(0.0, 0.0, 9.81))
            .collect();
        let mag: Vec<DVec3> = q.iter().map(|qk| qk.inverse() * field_n).collect();
        // sample k covers the interval that ends at t_k
        let gyr: Vec<DVec3> = (0..n)
            .map(|k: usize| {
                let k0 = k.saturating_sub(1);
                DVec3::new(0.0, 0.0, 0.98 * (turn(t[k]) - turn(t[k0])) * rate)
            })
            .collect();
        let rec = Recording::new(t, acc, gyr, Some(mag)).unwrap();
        let rests = two_rests(200, 401, n, 100.0);
        let opts = CalibrationOptions {
            gravity: 9.81,
            ..Default::default()
        };
        let nav = navigate(&rec, &rests, vec![1.0; n], &opts, true, &[], &[]).unwrap();
        // in the middle of the last rest (both passes of the smoother have seen the field)
        let k = 500;
        let err = nav.q[k].angle_between(q[k]).to_degrees();
        assert_eq!(nav.heading, "absolute");
        // without the magnetometer the gyro's 1.8° stays
        let nav6 = navigate(&rec, &rests, vec![1.0; n], &opts, false, &[], &[]).unwrap();
        let err6 = nav6.q[k].angle_between(q[k]).to_degrees();
        assert!(err6 > 1.6, "{err6}");
        // the smoother trusts the calibrated gyro (white noise only), so 2 s of field pull the
        // heading more than half-way back, not all the way
        assert!(
            err < 0.5 * err6,
            "heading error in the last rest {err:.2}° with the field, {err6:.2}° without"
        );
    }

    #[test]
    fn a_declared_earth_field_picks_the_rest_that_sees_it_and_flags_one_that_none_does() {
        // A still, level device facing north; the field at the first rest is deflected (a
        // computer on the desk: 45° east of north, shallower), at the second it is the earth's.
        let (rate, n) = (100.0, 600usize);
        let earth = DVec3::new(0.0, 20.0, -40.0); // 44.7 µT, inclination 63.4°
        let desk = DVec3::new(15.0, 15.0, -25.0); // 32.8 µT, inclination 49.7°
        let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let mag: Vec<DVec3> = (0..n)
            .map(|k| desk.lerp(earth, ((k as f64 - 200.0) / 200.0).clamp(0.0, 1.0)))
            .collect();
        let rec = Recording::new(
            t,
            vec![DVec3::new(0.0, 0.0, 9.81); n],
            vec![DVec3::ZERO; n],
            Some(mag),
        )
        .unwrap();
        let rests = two_rests(200, 400, n, rate);
        let heading_err = |nav: &Navigation, k: usize| nav.q[k].angle_between(DQuat::IDENTITY);
        let run = |earth_field: Option<EarthField>| {
            let opts = CalibrationOptions {
                gravity: 9.81,
                earth_field,
                ..Default::default()
            };
            navigate(&rec, &rests, vec![1.0; n], &opts, true, &[], &[]).unwrap()
        };
        // Not declared: the first rest's field is taken for north, unchecked.
        let nav = run(None);
        let r = nav.heading_reference.unwrap();
        assert_eq!(
            (nav.heading, r.t_start, r.is_earth_field),
            (Heading::Absolute, 0.0, None)
        );
        assert!((r.inclination_deg - 49.69).abs() < 0.01, "{r:?}");
        assert!((heading_err(&nav, 500).to_degrees() - 45.0).abs() < 1.0);
        // Declared: the second rest is the reference, and the heading is north there (to the
        // few tenths of a degree that the fading edge of the deflection, inside the heading
        // update's gates, pulls it).
        let declared = EarthField::new(45.5, 62.5);
        let nav = run(Some(declared));
        let r = nav.heading_reference.unwrap();
        assert_eq!(
            (nav.heading, r.t_start, r.is_earth_field),
            (Heading::Absolute, 4.0, Some(true))
        );
        assert!((r.magnitude_ut - 44.72).abs() < 0.01, "{r:?}");
        let err = heading_err(&nav, 500).to_degrees();
        assert!(err < 1.0, "{err}");
        // Declared, but seen by no rest (a different place): a local heading, the first rest.
        let elsewhere = EarthField::new(45.5, 70.0);
        let nav = run(Some(elsewhere));
        let r = nav.heading_reference.unwrap();
        assert_eq!(
            (nav.heading, r.t_start, r.is_earth_field),
            (Heading::Local, 0.0, Some(false))
        );
        // Without a magnetometer there is no reference.
        let opts = CalibrationOptions {
            gravity: 9.81,
            ..Default::default()
        };
        let nav = navigate(&rec, &rests, vec![1.0; n], &opts, false, &[], &[]).unwrap();
        assert_eq!(
            (nav.heading, nav.heading_reference),
            (Heading::Relative, None)
        );
    }

    #[test]
    fn states_are_at_the_time_stamps_of_samples_that_cover_the_interval_before() {
        // rest 1 s, a 180° turn about the vertical in 2 s (peak 1.57 rad/s), rest 1 s; exact
        // signals, each sample the mean over the interval that ends at its stamp. The state at
        // a stamp must be the true one there: pairing a sample with the interval after its
        // stamp instead would be one sample (0.9° at the peak rate) early.
        let rate = 100.0;
        let n: usize = 401;
        let turn = |t: f64| -> f64 {
            let s = ((t - 1.0) / 2.0).clamp(0.0, 1.0);
            std::f64::consts::PI * (s * s * (3.0 - 2.0 * s))
        };
        let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let q: Vec<DQuat> = t.iter().map(|&s| DQuat::from_rotation_z(turn(s))).collect();
        let acc: Vec<DVec3> = vec![DVec3::new(0.0, 0.0, 9.81); n];
        let gyr: Vec<DVec3> = (0..n)
            .map(|k| DVec3::new(0.0, 0.0, (turn(t[k]) - turn(t[k.saturating_sub(1)])) * rate))
            .collect();
        // the field of sample k is the one at its interval's start (as the simulator's)
        let field_n = DVec3::new(0.0, 20.0, -40.0);
        let mag: Vec<DVec3> = (0..n)
            .map(|k| q[k.saturating_sub(1)].inverse() * field_n)
            .collect();
        let rec = Recording::new(t, acc, gyr, Some(mag)).unwrap();
        let rests = two_rests(100, 301, n, 100.0);
        let opts = CalibrationOptions {
            gravity: 9.81,
            ..Default::default()
        };
        let nav = navigate(&rec, &rests, vec![1.0; n], &opts, false, &[], &[]).unwrap();
        let worst = (0..n)
            .map(|k| nav.q[k].angle_between(q[k]).to_degrees())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "worst orientation error {worst:.3e}°");
        // with the magnetic heading too: both passes of the smoother pair each field sample
        // with the state it belongs to
        let nav = navigate(&rec, &rests, vec![1.0; n], &opts, true, &[], &[]).unwrap();
        assert_eq!(nav.heading, "absolute");
        let worst = (0..n)
            .map(|k| nav.q[k].angle_between(q[k]).to_degrees())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-4,
            "with the field: worst orientation error {worst:.3e}°"
        );
        // and the strapdown of the metrics agrees
        let qs = crate::strapdown::integrate_orientation(q[0], &rec.t, &rec.gyr);
        let worst = (0..n)
            .map(|k| qs[k].angle_between(q[k]).to_degrees())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-4,
            "strapdown: worst orientation error {worst:.3e}°"
        );
    }
}
