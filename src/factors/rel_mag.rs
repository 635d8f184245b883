//! Relative magnetic update (DESIGN §5 #3, Chow eq. 6): the field, constant in the navigation
//! frame over a short span T, seen at t and t+T must agree after rotating by the gyro:
//! `r = m_t − ΔR_{t,t+T} m_{t+T}`. Tukey (after a Huber warm-up).
//!
//! With `ΔR(X+δ) ≈ Exp(J_θ δ) ΔR` (perturbed in frame t): `∂r = ∂m_t − ΔR ∂m_{t+T} +
//! [ΔR m_{t+T}]× J_θ`. The solver has `J_θ = R_oᵀ J_o` with `J_o` in the frame o of its
//! origin (the difference of two running Jacobians, `strapdown::relative`) and `R_o` the
//! rotation from frame t to o; it passes `(R_o, J_o)`, and `[ΔR m]× R_oᵀ = R_oᵀ [R_o ΔR m]×`
//! turns the three-by-three product once per factor instead of once per column.
//! Noise per axis: `2σ_m² + ‖m‖² σ_ω² T Δt` (two magnetometer samples plus the gyro's angle
//! random walk over the span, acting on a vector of length ‖m‖).
//!
//! The residual is expressed in raw magnetometer units, where the noise is: `r' = D_m r`
//! (`∂r' = D_m ∂r + (∂D_m) r`). In corrected units a soft iron that shrinks the field, or a
//! hard iron that makes it nearly constant, would shrink every residual and its apparent
//! noise — degenerate minima of the implicit adjustment. In raw units the common scale of
//! `D_m` (not observable from directions alone) leaves the residual unchanged and is held by
//! its prior.

use super::Linearized;
use crate::params::{idx, skew, InertialRows, INERTIAL};
use glam::{DMat3, DVec3};

pub struct RelMagFactor;

impl RelMagFactor {
    /// `d_m`, `d_m_inv`: the soft iron `D_m` and its inverse; `m_t`, `m_tt`: corrected field
    /// at both ends; `rot`: the rotation from t+T to t; `j_rot = (R_o, J_o)`: its
    /// (inertial-column) Jacobian as perturbed in a frame o, `ΔR(X+δ) ≈ R_oᵀ Exp(J_o δ) R_o ΔR`,
    /// with `R_o` the rotation from frame t to o (`None` when no inertial parameter is
    /// estimated); `span` the elapsed time T; `sigma_m`: noise of one raw field sample (same
    /// unit), `sigma_w`: gyro noise per sample (rad/s); `dt`: the sampling interval.
    ///
    /// Writes into `out`, which the solver's hot loop reuses (no 1-KB Jacobian zeroed and copied
    /// per factor); every entry of `out.j` is written.
    #[allow(clippy::too_many_arguments)] // the inputs of the residual, one per symbol of the equation
    pub fn linearize(
        out: &mut Linearized,
        d_m: &DMat3,
        d_m_inv: &DMat3,
        m_t: DVec3,
        m_tt: DVec3,
        rot: &DMat3,
        j_rot: Option<(&DMat3, &InertialRows)>,
        span: f64,
        sigma_m: f64,
        sigma_w: f64,
        dt: f64,
    ) {
        let (r_raw, sigma) = Self::residual(d_m, m_t, m_tt, rot, span, sigma_m, sigma_w, dt);
        let rm = *rot * m_tt;
        let j = &mut out.j;
        if let Some((r_o, j_o)) = j_rot {
            // D [ΔR m_tt]× R_oᵀ = D R_oᵀ [R_o ΔR m_tt]×
            let a = *d_m * r_o.transpose() * skew(*r_o * rm);
            let [j0, j1, j2] = j_o;
            for (r, row) in j.iter_mut().enumerate() {
                let (a0, a1, a2) = (a.x_axis[r], a.y_axis[r], a.z_axis[r]);
                for (c, v) in row[..INERTIAL].iter_mut().enumerate() {
                    *v = a0 * j0[c] + a1 * j1[c] + a2 * j2[c];
                }
            }
        } else {
            // no inertial parameter is free: the inertial columns are zero
            for row in j.iter_mut() {
                row[..INERTIAL].fill(0.0);
            }
        }
        // The magnetometer columns in closed form. With m = D⁻¹ (y − o): ∂m/∂d_ij = −D⁻¹ e_i m_j
        // and ∂m/∂o = −D⁻¹, so in raw units, ∂(D r) = D (∂m_t − ΔR ∂m_tt) + (∂D) r, with
        // P = D ΔR D⁻¹ and r = m_t − ΔR m_tt:
        //   ∂(D r)/∂d_ij = −e_i m_t,j + P e_i m_tt,j + e_i r_j = P e_i m_tt,j − e_i (ΔR m_tt)_j
        //   ∂(D r)/∂o_c  = P e_c − e_c
        let p = *d_m * *rot * *d_m_inv;
        for i in 0..3 {
            let p_i = p.col(i);
            for k in 0..3 {
                let c = idx::D_M + 3 * i + k;
                j[0][c] = p_i.x * m_tt[k];
                j[1][c] = p_i.y * m_tt[k];
                j[2][c] = p_i.z * m_tt[k];
                j[i][c] -= rm[k];
            }
            let c = idx::O_M + i;
            j[0][c] = p_i.x;
            j[1][c] = p_i.y;
            j[2][c] = p_i.z;
            j[i][c] -= 1.0;
        }
        out.dim = 3;
        out.r = r_raw;
        out.sigma = sigma;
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
                let ([_, _, m0], _) = corrected(m, &s, 5);
                let ([_, _, m1], _) = corrected(m, &s, 15);
                let inc = preint(m, &s, 5, 15);
                let mut out = Linearized::zeroed3();
                let mm = m.matrices().unwrap();
                RelMagFactor::linearize(
                    &mut out,
                    &mm.d_m,
                    &mm.d_m_inv,
                    m0,
                    m1,
                    &inc.rot,
                    Some((&DMat3::IDENTITY, &crate::params::jac3_rows(&inc.j_rot))),
                    inc.dt_sum,
                    0.01,
                    0.002,
                    s.dt,
                );
                out
            },
            &model(3),
        );
        assert!(err < 1e-6, "{err}");
    }
}
