//! Zero angular rate at rest (DESIGN §5 #2, Chow eq. 5): ω = 0 (Earth rate is below MEMS noise).
//!
//! Expressed in raw units, where the noise is: `r = S N R ω = y_ω − b_ω − G_ω a`. (In corrected
//! units a gyro scale factor that shrinks ω would shrink the apparent noise.) The gyro scale,
//! non-orthogonality and misalignment do not enter: at rest they are not observable.

use super::{na, Linearized};
use crate::params::{idx, jac3_rows, Jac3, ModelMatrices};
use glam::DVec3;

pub struct ZeroRateFactor;

impl ZeroRateFactor {
    /// `y_w`: raw gyro sample at rest; `a`, `ja`: the corrected accelerometer of the same sample
    /// and its Jacobian; σ_ω per axis (raw).
    pub fn linearize(
        mm: &ModelMatrices,
        y_w: DVec3,
        a: DVec3,
        ja: &Jac3,
        sigma_w: f64,
    ) -> Linearized {
        let r = y_w - mm.b_g - mm.g_g * a;
        let mut j = Jac3::zeros();
        let jga = -(na(mm.g_g) * ja.columns(0, 9));
        j.columns_mut(0, 9).copy_from(&jga);
        for i in 0..3 {
            j[(i, idx::B_G + i)] = -1.0;
            for k in 0..3 {
                j[(i, idx::G_G + 3 * i + k)] = -a[k];
            }
        }
        Linearized {
            dim: 3,
            r,
            j: jac3_rows(&j),
            sigma: sigma_w,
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
                let ([a, _, _], (ja, _, _)) = corrected(m, &s, 5);
                ZeroRateFactor::linearize(&m.matrices().unwrap(), s.yw[5], a, &ja, 0.002)
            },
            &model(2),
        );
        assert!(err < 1e-7, "{err}");
    }
}
