//! Relative magnetic update (DESIGN §5 #3, Chow eq. 6): the field, constant in the navigation
//! frame over a short span T, seen at t and t+T must agree after rotating by the gyro:
//! `r = m_t − ΔR_{t,t+T} m_{t+T}`. Tukey (after a Huber warm-up).
//!
//! With `ΔR(X+δ) ≈ ΔR Exp(J_θ δ)`: `∂r = ∂m_t − ΔR ∂m_{t+T} + ΔR [m_{t+T}]× J_θ`.
//! Noise per axis: `2σ_m² + ‖m‖² σ_ω² T Δt` (two magnetometer samples plus the gyro's angle
//! random walk over the span, acting on a vector of length ‖m‖).
//!
//! The residual is expressed in raw magnetometer units, where the noise is: `r' = D_m r`
//! (`∂r' = D_m ∂r + (∂D_m) r`). In corrected units a soft iron that shrinks the field, or a
//! hard iron that makes it nearly constant, would shrink every residual and its apparent
//! noise — degenerate minima of the implicit adjustment. In raw units the common scale of
//! `D_m` (not observable from directions alone) leaves the residual unchanged and is held by
//! its prior.

use super::{na, skew_na, Linearized};
use crate::params::{idx, Jac3, INERTIAL, N_PARAMS};
use crate::strapdown::Preintegration;
use glam::{DMat3, DVec3};

pub struct RelMagFactor;

impl RelMagFactor {
    /// `m_t`, `m_tt` and Jacobians: corrected field at both ends; `inc`: the rotation increment
    /// from t to t+T with its Jacobian; `sigma_m`: noise of one raw field sample (same unit),
    /// `sigma_w`: gyro noise per sample (rad/s); `dt`: the sampling interval.
    #[allow(clippy::too_many_arguments)] // the inputs of the residual, one per symbol of the equation
    pub fn linearize(
        d_m: &DMat3,
        m_t: DVec3,
        jm_t: &Jac3,
        m_tt: DVec3,
        jm_tt: &Jac3,
        inc: &Preintegration,
        sigma_m: f64,
        sigma_w: f64,
        dt: f64,
    ) -> Linearized {
        let r = m_t - inc.rot * m_tt;
        let (r_raw, sigma) =
            Self::residual(d_m, m_t, m_tt, &inc.rot, inc.dt_sum, sigma_m, sigma_w, dt);
        // In raw units (D r), column blocks computed apart: the field depends only on the
        // magnetometer blocks, the rotation only on the inertial ones (params::INERTIAL).
        const C: usize = INERTIAL;
        const M: usize = N_PARAMS - INERTIAL;
        let rot = na(inc.rot);
        let d = na(*d_m);
        let mut j = Jac3::zeros();
        j.fixed_columns_mut::<C>(0)
            .copy_from(&((d * rot * skew_na(m_tt)) * inc.j_rot.fixed_columns::<C>(0)));
        j.fixed_columns_mut::<M>(C)
            .copy_from(&(d * (jm_t.fixed_columns::<M>(C) - rot * jm_tt.fixed_columns::<M>(C))));
        // ∂(D r)/∂d_ij = e_i r_j
        for i in 0..3 {
            for k in 0..3 {
                j[(i, idx::D_M + 3 * i + k)] += r[k];
            }
        }
        Linearized {
            dim: 3,
            r: r_raw,
            j,
            sigma,
        }
    }

    /// Residual (raw units) and σ only, for cost evaluations: `span` is the elapsed time T.
    #[allow(clippy::too_many_arguments)]
    pub fn residual(
        d_m: &DMat3,
        m_t: DVec3,
        m_tt: DVec3,
        rot: &DMat3,
        span: f64,
        sigma_m: f64,
        sigma_w: f64,
        dt: f64,
    ) -> (DVec3, f64) {
        let r = m_t - *rot * m_tt;
        let var = 2.0 * sigma_m * sigma_m + m_tt.length_squared() * sigma_w * sigma_w * span * dt;
        (*d_m * r, var.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let s = seq(40);
        let err = fd_check(
            |m| {
                let ([_, _, m0], [_, _, j0]) = corrected(m, &s, 5);
                let ([_, _, m1], [_, _, j1]) = corrected(m, &s, 15);
                let inc = preint(m, &s, 5, 15);
                RelMagFactor::linearize(
                    &m.matrices().unwrap().d_m,
                    m0,
                    &j0,
                    m1,
                    &j1,
                    &inc,
                    0.01,
                    0.002,
                    s.dt,
                )
            },
            &model(3),
        );
        assert!(err < 1e-6, "{err}");
    }
}
