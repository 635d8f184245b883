//! Gravity magnitude at rest (DESIGN §5 #1, Chow eq. 4): ‖a‖ − g = 0. Huber.

use super::Linearized;
use crate::params::Jac3;
use glam::DVec3;

pub struct GravityFactor;

impl GravityFactor {
    /// `a`, `ja`: corrected accelerometer of a rest sample and its Jacobian; σ_a per axis.
    pub fn linearize(a: DVec3, ja: &Jac3, gravity: f64, sigma_a: f64) -> Linearized {
        let norm = a.length().max(1e-9);
        let u = a / norm;
        let row = ja.row(0) * u.x + ja.row(1) * u.y + ja.row(2) * u.z;
        let mut j = Jac3::zeros();
        j.row_mut(0).copy_from(&row);
        Linearized { dim: 1, r: DVec3::new(norm - gravity, 0.0, 0.0), j, sigma: sigma_a }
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
                let ([a, _, _], [ja, _, _]) = corrected(m, &s, 3);
                GravityFactor::linearize(a, &ja, 9.81, 0.02)
            },
            &model(1),
        );
        assert!(err < 1e-7, "{err}");
    }
}
