//! Rest-to-rest magnetic factor: the field's direction seen at two rest periods must agree
//! after rotating by the gyro between them, `r = û_a − ΔR_{a,b} û_b` with `û = m̄/‖m̄‖` — the
//! relative magnetic update of DESIGN §5 #3 with the span of a whole window, and the heading
//! counterpart of levelling (gravity fixes the tilt a gyro accumulated between two rests, the
//! field its heading). Huber.
//!
//! It only holds where the device came back to the same field. The field's magnitude and dip
//! (its angle to gravity) do not depend on the orientation, so they are compared first: rests
//! whose fields differ by more than 10 % in magnitude or 0.1 rad in dip are not compared at
//! all. Only directions enter the residual (a magnitude difference says nothing about the
//! rotation); the dip difference widens it, and the azimuth difference, which cannot be
//! checked, is assumed to be as large.
//!
//! With `ΔR(X+δ) ≈ ΔR Exp(J_θ δ)` and `∂û = (I − û ûᵀ) ∂m / ‖m‖`:
//! `∂r = P_a ∂m_a/‖m_a‖ − ΔR P_b ∂m_b/‖m_b‖ + ΔR [û_b]× J_θ`.
//! Noise per axis (rad): the two means (`σ_m²/(‖m‖² n)` each), the gyro's angle random walk
//! and bias instability over the window, the place tolerance and the dip difference (twice).
//! Unit vectors are unchanged by the common scale of `D_m`, so the degenerate minimum that
//! makes [`super::RelMagFactor`] work in raw units cannot arise here.

use super::{na, skew_na, unit_with_jacobian, Linearized, RestMean, WindowNoise};
use crate::params::jac3_rows;
use crate::strapdown::Increment;

/// Rests whose fields differ by more than this (relative magnitude, or dip in rad) are taken to
/// be in different places: no factor.
pub const SAME_FIELD_GATE: f64 = 0.1;

pub struct RestMagFactor;

impl RestMagFactor {
    /// `m_a`, `m_b`: mean corrected field over the undisturbed samples of rests a and b, with
    /// their Jacobians; `f_a`, `f_b`: the rests' accelerometer means (for the dip); `inc`:
    /// increment from the end of rest a to the start of rest b; `sigma_m`: noise of one field
    /// sample (units of `m`); `tolerance`: how much the field's direction may differ between
    /// the two places (rad); `with_inertial`: whether the rotation's Jacobian is needed. `None`
    /// when either rest has no undisturbed sample or the fields are not the same.
    #[allow(clippy::too_many_arguments)] // the inputs of the residual and of its gate
    #[inline(never)] // kept out of the solver's hot pass
    pub fn linearize(
        m_a: &RestMean,
        m_b: &RestMean,
        f_a: &RestMean,
        f_b: &RestMean,
        inc: &Increment,
        sigma_m: f64,
        tolerance: f64,
        with_inertial: bool,
        noise: &WindowNoise,
    ) -> Option<Linearized> {
        if m_a.n == 0 || m_b.n == 0 {
            return None;
        }
        let (len_a, len_b) = (m_a.f.length(), m_b.f.length());
        if len_a <= 0.0 || len_b <= 0.0 {
            return None;
        }
        let d_mag = (len_a - len_b).abs() / len_a;
        let d_dip = (m_a.f.angle_between(f_a.f) - m_b.f.angle_between(f_b.f)).abs();
        if d_mag > SAME_FIELD_GATE || d_dip > SAME_FIELD_GATE {
            return None;
        }
        let (ua, jua) = unit_with_jacobian(m_a);
        let (ub, jub) = unit_with_jacobian(m_b);
        let r = ua - inc.rot * ub;
        let rot = na(inc.rot);
        let mut j = jua - rot * jub;
        if with_inertial {
            // ∂(ΔR ub) = ΔR ∂ub − [ΔR ub]× J_θ
            j += skew_na(inc.rot * ub) * inc.j_rot;
        }
        let t = inc.dt_sum;
        let var = sigma_m
            * sigma_m
            * (1.0 / (len_a * len_a * m_a.n as f64) + 1.0 / (len_b * len_b * m_b.n as f64))
            + noise.gyr * noise.gyr * noise.dt * t
            + (noise.gyr_bias * t).powi(2)
            + tolerance * tolerance
            + 2.0 * d_dip * d_dip;
        Some(Linearized {
            dim: 3,
            r,
            j: jac3_rows(&j),
            sigma: var.sqrt(),
        })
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
                RestMagFactor::linearize(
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
        let a = mag_mean(&m, &s, 0, 20);
        let mut b = mag_mean(&m, &s, 0, 20);
        let (fa, fb) = (rest_mean(&m, &s, 0, 20), rest_mean(&m, &s, 0, 20));
        let inc = preint(&m, &s, 20, 140);
        let lin = |b: &RestMean| {
            RestMagFactor::linearize(&a, b, &fa, &fb, &inc, 0.01, 0.01, true, &window_noise(s.dt))
        };
        let near = lin(&b).expect("same field");
        // 5 % stronger: compared, and the magnitude is not a rotation (same residual)
        b.f *= 1.05;
        let stronger = lin(&b).expect("within the gate");
        assert!((stronger.r - near.r).length() < 1e-12);
        // tilted towards gravity by 0.05 rad: compared, but less trusted
        let axis = b.f.cross(fb.f).normalize();
        b.f = glam::DQuat::from_axis_angle(axis, 0.05) * b.f;
        assert!(lin(&b).expect("within the gate").sigma > 3.0 * near.sigma);
        b.f *= 1.1; // 15 % stronger than a: another place
        assert!(lin(&b).is_none());
    }
}
