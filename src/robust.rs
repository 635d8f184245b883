//! Robust losses for IRLS, on standardised residuals `u = r/σ` (a Mahalanobis norm for
//! 3-vectors). Separate from the factors, as in Ceres' `LossFunction`.

use serde::{Deserialize, Serialize};

/// A robust loss ρ(u) with its IRLS weight w(u) = ρ'(u)/u.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Loss {
    /// Plain least squares.
    Trivial,
    /// Huber with threshold k (1.345 gives 95 % efficiency under Gaussian noise for a 1-D
    /// residual; on the norm of a 3-D one, as the window factors use it, 92.6 %).
    Huber(f64),
    /// Tukey's biweight with threshold c (4.685 gives 95 % efficiency for a 1-D residual; on
    /// the norm of a 3-D one, as the relative magnetic updates use it, 90.6 %, and the mean
    /// weight of pure noise is 1 − 6/c² + 15/c⁴ = 0.76); redescending. (c = 5.5, 95 % in 3-D,
    /// was measured and not adopted: the simulations' gyro orientation moved by −0.012 to
    /// +0.021°, and BROAD's fused orientation got worse on all three, by 0.006–0.028°.)
    Tukey(f64),
}

impl Loss {
    /// ρ(u), with ρ(u) = u²/2 near zero.
    pub fn rho(self, u: f64) -> f64 {
        let a = u.abs();
        match self {
            Loss::Trivial => 0.5 * u * u,
            Loss::Huber(k) => {
                if a <= k {
                    0.5 * u * u
                } else {
                    k * a - 0.5 * k * k
                }
            }
            Loss::Tukey(c) => {
                let c2 = c * c / 6.0;
                if a < c {
                    let z = 1.0 - (u / c).powi(2);
                    c2 * (1.0 - z * z * z)
                } else {
                    c2
                }
            }
        }
    }

    /// IRLS weight w(u) = ρ'(u)/u ∈ [0, 1].
    pub fn weight(self, u: f64) -> f64 {
        let a = u.abs();
        match self {
            Loss::Trivial => 1.0,
            Loss::Huber(k) => {
                if a <= k {
                    1.0
                } else {
                    k / a
                }
            }
            Loss::Tukey(c) => {
                if a < c {
                    let z = 1.0 - (u / c).powi(2);
                    z * z
                } else {
                    0.0
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_derivative_over_u() {
        for loss in [Loss::Trivial, Loss::Huber(1.345), Loss::Tukey(4.685)] {
            for &u in &[0.3, 1.0, 2.0, 4.0, 6.0] {
                let h = 1e-6;
                let d = (loss.rho(u + h) - loss.rho(u - h)) / (2.0 * h);
                assert!((d / u - loss.weight(u)).abs() < 1e-6, "{loss:?} at {u}");
            }
        }
        assert_eq!(Loss::Tukey(4.685).weight(5.0), 0.0);
        assert!((Loss::Huber(1.345).weight(2.69) - 0.5).abs() < 1e-12);
    }
}
