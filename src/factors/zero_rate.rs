//! Zero angular rate at rest (DESIGN §5 #2, Chow eq. 5): ω = 0 (Earth rate is below MEMS noise).

use super::Linearized;
use crate::params::Jac3;
use glam::DVec3;

pub struct ZeroRateFactor;

impl ZeroRateFactor {
    /// `w`, `jw`: corrected gyro of a rest sample and its Jacobian; σ_ω per axis.
    pub fn linearize(w: DVec3, jw: &Jac3, sigma_w: f64) -> Linearized {
        Linearized { dim: 3, r: w, j: *jw, sigma: sigma_w }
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
                let ([_, w, _], [_, jw, _]) = corrected(m, &s, 5);
                ZeroRateFactor::linearize(w, &jw, 0.002)
            },
            &model(2),
        );
        assert!(err < 1e-7, "{err}");
    }
}
