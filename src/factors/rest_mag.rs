//! Rest-to-rest magnetic factor: the field seen at two rest periods must agree after rotating by
//! the gyro between them, `r = m̄_a − ΔR_{a,b} m̄_b` — the relative magnetic update of DESIGN §5
//! #3 with the span of a whole window, and the heading counterpart of levelling (gravity fixes
//! the tilt a gyro accumulated between two rests, the field its heading). Huber.
//!
//! It only holds where the device came back to the same field. The field's magnitude and dip
//! (its angle to gravity) do not depend on the orientation, so they are compared first: rests
//! whose fields differ by more than 10 % in either are not compared at all, and otherwise the
//! differences seen widen the factor (the direction about gravity, which cannot be checked, is
//! assumed to differ as much).
//!
//! Noise per axis: the two means (`σ_m²/n`), the place tolerance and the gyro bias instability
//! over the window acting on the field vector, plus the angle random walk that
//! [`RelMagFactor`] adds. Residual in raw magnetometer units, as [`RelMagFactor`]'s.

use super::{Linearized, RelMagFactor, RestMean, WindowNoise};
use crate::params::{JacInertial, JacMag, INERTIAL};
use crate::strapdown::Preintegration;
use glam::DMat3;

/// Rests whose fields differ by more than this (relative magnitude, or dip in rad) are taken to
/// be in different places: no factor.
pub const SAME_FIELD_GATE: f64 = 0.1;

pub struct RestMagFactor;

impl RestMagFactor {
    /// `m_a`, `m_b`: mean corrected field (normalised units) over the undisturbed samples of
    /// rests a and b, with their Jacobians; `f_a`, `f_b`: the rests' accelerometer means (for
    /// the dip); `inc`: increment from the end of rest a to the start of rest b; `sigma_m`:
    /// noise of one field sample; `tolerance`: how much the field may differ between the two
    /// places (relative); `with_inertial`: whether the rotation's Jacobian is needed. `None`
    /// when either rest has no undisturbed sample or the fields are not the same.
    #[allow(clippy::too_many_arguments)] // the inputs of the residual and of its gate
    #[inline(never)] // kept out of the solver's hot pass
    pub fn linearize(
        d_m: &DMat3,
        m_a: &RestMean,
        m_b: &RestMean,
        f_a: &RestMean,
        f_b: &RestMean,
        inc: &Preintegration,
        sigma_m: f64,
        tolerance: f64,
        with_inertial: bool,
        noise: &WindowNoise,
    ) -> Option<Linearized> {
        if m_a.n == 0 || m_b.n == 0 {
            return None;
        }
        let (na, nb) = (m_a.f.length(), m_b.f.length());
        let d_mag = (na - nb).abs() / na.max(1e-12);
        let d_dip = (m_a.f.angle_between(f_a.f) - m_b.f.angle_between(f_b.f)).abs();
        if d_mag > SAME_FIELD_GATE || d_dip > SAME_FIELD_GATE {
            return None;
        }
        let place2 = tolerance * tolerance + 2.0 * (d_mag * d_mag + d_dip * d_dip);
        let drift = na * noise.gyr_bias * inc.dt_sum;
        // RelMagFactor counts its σ twice (two samples): halve what is per pair, not per sample
        let sigma_eff =
            (sigma_m * sigma_m / m_a.n.min(m_b.n) as f64 + 0.5 * (place2 + drift * drift)).sqrt();
        let j_rot = JacInertial::from_column_slice(&inc.j_rot.as_slice()[..3 * INERTIAL]);
        let jma = JacMag::from_column_slice(&m_a.j.as_slice()[3 * INERTIAL..]);
        let jmb = JacMag::from_column_slice(&m_b.j.as_slice()[3 * INERTIAL..]);
        Some(RelMagFactor::linearize(
            d_m,
            m_a.f,
            &jma,
            m_b.f,
            &jmb,
            &inc.rot,
            with_inertial.then_some(&j_rot),
            inc.dt_sum,
            sigma_eff,
            noise.gyr,
            noise.dt,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    fn mag_mean(m: &crate::params::SensorModel, s: &Seq, a: usize, b: usize) -> RestMean {
        let mm = m.matrices().unwrap();
        let mut out = RestMean::new();
        let mut j = crate::params::Jac3::zeros();
        for k in a..b {
            let v = mm.correct_mag_jac(s.ym[k], &mut j);
            out.add(v, &j);
        }
        out.finish();
        out
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let s = seq(150);
        let err = fd_check(
            |m| {
                let mm = m.matrices().unwrap();
                RestMagFactor::linearize(
                    &mm.d_m,
                    // the same samples at both ends: the gate must pass
                    &mag_mean(m, &s, 0, 20),
                    &mag_mean(m, &s, 0, 20),
                    &rest_mean(m, &s, 0, 20),
                    &rest_mean(m, &s, 0, 20),
                    &preint(m, &s, 20, 140),
                    0.01,
                    0.01,
                    true,
                    &window_noise(s.dt),
                )
                .expect("same field at both ends")
            },
            &model(5),
        );
        assert!(err < 1e-6, "{err}");
    }

    #[test]
    fn a_rest_in_another_field_is_not_compared() {
        let s = seq(150);
        let m = model(5);
        let mm = m.matrices().unwrap();
        let a = mag_mean(&m, &s, 0, 20);
        let mut b = mag_mean(&m, &s, 0, 20);
        let (fa, fb) = (rest_mean(&m, &s, 0, 20), rest_mean(&m, &s, 0, 20));
        let inc = preint(&m, &s, 20, 140);
        let lin = |b: &RestMean| {
            RestMagFactor::linearize(
                &mm.d_m,
                &a,
                b,
                &fa,
                &fb,
                &inc,
                0.01,
                0.01,
                true,
                &window_noise(s.dt),
            )
        };
        let near = lin(&b).expect("same field").sigma;
        b.f *= 1.05; // 5 % stronger: compared, but less trusted
        assert!(lin(&b).expect("within the gate").sigma > 3.0 * near);
        b.f *= 1.1; // 15 % stronger: another place
        assert!(lin(&b).is_none());
    }
}
