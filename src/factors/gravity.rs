//! Gravity magnitude at rest (DESIGN §5 #1, Chow eq. 4): ‖a‖ − g = 0. Huber.
//!
//! The noise is in the raw sample, so the residual is expressed in raw units along the
//! measured direction: `r = ‖M û‖ (‖a‖ − g)` with `M = S_a N_a`, `û = a/‖a‖` — the distance
//! between the raw sample and the raw reading a gravity of magnitude g would give. In corrected
//! units a scale factor that shrinks `a` would also shrink the apparent noise (a degenerate
//! minimum of an implicit adjustment); in raw units it cannot.

use super::{na, Linearized};
use crate::params::{idx, jac3_rows, to_na, Jac3, ModelMatrices};
use glam::DVec3;

pub struct GravityFactor;

impl GravityFactor {
    /// `a`, `ja`: corrected accelerometer of a rest sample and its Jacobian; σ_a per axis (raw).
    pub fn linearize(
        mm: &ModelMatrices,
        a: DVec3,
        ja: &Jac3,
        gravity: f64,
        sigma_a: f64,
    ) -> Linearized {
        let norm = a.length().max(1e-9);
        let u = a / norm;
        let d_norm = to_na(u).transpose() * ja; // ∂‖a‖
        let mu = mm.m_a * u;
        let gain = mu.length();
        // ∂(M û) = (∂M) û + M ∂û, with (∂M/∂θ) a = −M ∂a/∂θ for θ in s_a, n_a and
        // ∂û = (I − ûûᵀ) ∂a/‖a‖.
        let mut j_sn = *ja;
        j_sn.columns_mut(idx::B_A, 3).fill(0.0);
        let p = nalgebra::Matrix3::identity() - to_na(u) * to_na(u).transpose();
        let d_mu = na(mm.m_a) * (p * ja - j_sn) / norm;
        let d_gain = to_na(mu / gain).transpose() * d_mu;
        let res = norm - gravity;
        let row = d_norm * gain + d_gain * res;
        let mut j = Jac3::zeros();
        j.row_mut(0).copy_from(&row);
        Linearized {
            dim: 1,
            r: DVec3::new(gain * res, 0.0, 0.0),
            j: jac3_rows(&j),
            sigma: sigma_a,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let s = seq(10);
        let err = fd_check(
            |m| {
                let ([a, _, _], (ja, _, _)) = corrected(m, &s, 3);
                GravityFactor::linearize(&m.matrices().unwrap(), a, &ja, 9.81, 0.02)
            },
            &model(1),
        );
        assert!(err < 1e-7, "{err}");
    }
}
