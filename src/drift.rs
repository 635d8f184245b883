//! How far the calibration's own uncertainty lets the orientation drift between rests.
//!
//! The parameters' covariance says how well each one is known, but not what that is worth in
//! degrees: a gyro bias known to 0.2 °/s that a g-sensitivity cancels at the rests costs
//! nothing at rest and 25° over 5 min with the device held in another pose (the long phone
//! check, seed 16). So the gyro's uncertainty is propagated through the recording's own motion.
//! Over each stretch between two rests (and before the first and after the last), the rotation
//! from the stretch's start with its Jacobian w.r.t. the inertial parameters, in the left form
//! of `strapdown.rs`:
//!
//! ```text
//! J_θ(k+1) = J_θ(k) + ΔR_{k+1} J_r(ω Δt_k) Δt_k ∂ω/∂X,   σ²(k) = tr(J_θ(k) P J_θ(k)ᵀ)
//! ```
//!
//! with ω the rate of sample k + 1 (it covers `(t_k, t_{k+1}]`), `Δt_k = t_{k+1} − t_k`, and `P`
//! the inertial parameters' covariance. `σ` is the RMS of the rotation angle's error
//! from the stretch's start: what integrating this calibration's gyro alone leaves, before any
//! levelling or magnetic heading corrects it.

use crate::calibration::Span;
use crate::params::{
    exp_and_right_jacobian_so3, InertialRows, Jac3, JacInertial, SensorModel, INERTIAL,
};
use crate::recording::Recording;
use crate::strapdown::add_rotation_step;
use glam::DMat3;
use nalgebra::SMatrix;

/// The inertial parameters' covariance (X order, the first [`INERTIAL`] parameters).
pub type InertialCovariance = SMatrix<f64, INERTIAL, INERTIAL>;

/// Above this drift σ (deg, 1σ), `ORIENTATION_DRIFT` says so. The sound calibrations of the
/// simulations leave 1.7–3.9° over their 20-s scenarios and 2.4–9.0° over 5-min ones; the long
/// phone checks whose gyro is 14–18° off leave 26–65°.
pub const WARN_DEG: f64 = 10.0;

/// Samples between two evaluations of σ inside a stretch (and always at its end).
const EVERY: usize = 25;

/// The largest drift σ over the recording's stretches of motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    /// 1σ of the orientation error from the stretch's start (deg).
    pub sigma_deg: f64,
    /// Where the stretch starts (s) …
    pub t_start: f64,
    /// … and where σ is largest in it (s).
    pub t_at: f64,
}

/// The stretches of motion outside the rests (sorted, disjoint spans at the input rate), as
/// `(first, last)` samples: from a rest's last sample (or the recording's first) to the next
/// rest's first (or the recording's last), with at least one sample of motion between.
fn stretches(n: usize, rests: &[Span]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    // the first sample of motion, and the sample the stretch starts from
    let (mut a, mut from) = (0usize, 0usize);
    for r in rests {
        let (s, e) = (r.start.min(n), r.end.min(n));
        if s > a {
            out.push((from, s.min(n - 1)));
        }
        if e > a {
            a = e;
            from = e.saturating_sub(1);
        }
    }
    if n > a {
        out.push((from, n - 1));
    }
    out.retain(|(f, l)| l > f);
    out
}

/// `tr(J P Jᵀ)` over the inertial columns of `j`.
fn trace_jpj(j: &InertialRows, p: &InertialCovariance) -> f64 {
    let ji = JacInertial::from_fn(|r, c| j[r][c]);
    let jp = ji * p;
    jp.component_mul(&ji).sum()
}

/// The largest orientation drift σ the calibration `model` with inertial covariance `p` leaves
/// over the stretches of `rec` between its `rests`; `None` when there is no stretch of motion
/// or the model is singular.
pub fn orientation_drift(
    rec: &Recording,
    rests: &[Span],
    model: &SensorModel,
    p: &InertialCovariance,
) -> Option<Drift> {
    let mm = model.matrices()?;
    let n = rec.t.len();
    // Reused across samples: the corrections write the same columns every time.
    let (mut ja, mut jw) = (Jac3::zeros(), [[0.0; INERTIAL]; 3]);
    let mut best: Option<Drift> = None;
    for (a, b) in stretches(n, rests) {
        let mut rot = DMat3::IDENTITY;
        let mut j: InertialRows = [[0.0; INERTIAL]; 3];
        for k in a..b {
            // sample k + 1 covers (t_k, t_{k+1}] (the strapdown's convention)
            let dt = rec.t[k + 1] - rec.t[k];
            let f = mm.correct_acc_jac(rec.acc[k + 1], &mut ja);
            let w = mm.correct_gyr_jac(rec.gyr[k + 1], f, &ja, &mut jw);
            let (exp_phi, jr) = exp_and_right_jacobian_so3(w * dt);
            rot *= exp_phi;
            let m = rot * jr * dt;
            add_rotation_step(&mut j, &m, &jw);
            if (k + 1 - a) % EVERY == 0 || k + 1 == b {
                let s = trace_jpj(&j, p).max(0.0).sqrt().to_degrees();
                if s.is_finite() && best.map_or(true, |d| s > d.sigma_deg) {
                    best = Some(Drift {
                        sigma_deg: s,
                        t_start: rec.t[a],
                        t_at: rec.t[k + 1],
                    });
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::idx;
    use glam::DVec3;

    fn span(start: usize, end: usize) -> Span {
        Span {
            start,
            end,
            t_start: start as f64,
            t_end: end as f64,
        }
    }

    #[test]
    fn stretches_lie_between_the_rests() {
        assert_eq!(stretches(10, &[]), vec![(0, 9)]);
        assert_eq!(stretches(10, &[span(0, 3), span(6, 10)]), vec![(2, 6)]);
        assert_eq!(stretches(10, &[span(2, 4)]), vec![(0, 2), (3, 9)]);
        assert_eq!(stretches(10, &[span(0, 4), span(5, 10)]), vec![(3, 5)]);
        // rests that touch leave no stretch between them; one over the whole recording none
        assert_eq!(stretches(10, &[span(0, 4), span(4, 10)]), Vec::<_>::new());
        assert_eq!(stretches(10, &[span(0, 10)]), Vec::<_>::new());
    }

    /// A still device with only the gyro bias uncertain (σ per axis): the angle's error is the
    /// bias error times the time, so σ = √3·σ_b·T.
    #[test]
    fn a_bias_uncertainty_drifts_with_time() {
        let n = 1001;
        let dt = 0.01;
        let rec = Recording::new(
            (0..n).map(|k| k as f64 * dt).collect(),
            vec![DVec3::new(0.0, 0.0, 9.81); n],
            vec![DVec3::ZERO; n],
            None,
        )
        .unwrap();
        let mut p = InertialCovariance::zeros();
        let sb = 0.001;
        for i in 0..3 {
            p[(idx::B_G + i, idx::B_G + i)] = sb * sb;
        }
        // σ = √3 σ_b T for the stretch (t_start, t_at) of length T
        let check = |d: Drift, stretch: (f64, f64)| {
            let expect = (3f64.sqrt() * sb * (stretch.1 - stretch.0)).to_degrees();
            assert!(
                (d.sigma_deg - expect).abs() < 1e-6 * expect,
                "{} {expect}",
                d.sigma_deg
            );
            assert_eq!((d.t_start, d.t_at), stretch);
        };
        check(
            orientation_drift(&rec, &[], &SensorModel::default(), &p).unwrap(),
            (0.0, 10.0),
        );
        // rests at both ends leave the stretch between them, from 2.49 s to 7.5 s
        check(
            orientation_drift(
                &rec,
                &[span(0, 250), span(750, n)],
                &SensorModel::default(),
                &p,
            )
            .unwrap(),
            (2.49, 7.5),
        );
        // a bias fully correlated with the g-sensitivity along gravity and cancelled by it
        // (b + G·g known, each alone not) does not drift in the pose it was found in
        let gz = 9.81;
        let mut p = InertialCovariance::zeros();
        let (b, g) = (idx::B_G, idx::G_G + 2); // b_g.x and G_g.xz
        let sg = sb / gz;
        p[(b, b)] = sb * sb;
        p[(g, g)] = sg * sg;
        p[(b, g)] = -sb * sg;
        p[(g, b)] = -sb * sg;
        let d = orientation_drift(&rec, &[], &SensorModel::default(), &p).unwrap();
        assert!(d.sigma_deg < 1e-6, "{}", d.sigma_deg);
    }
}
