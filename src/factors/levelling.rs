//! Levelling between two rest periods (DESIGN §5 #4): the gravity direction seen at rest a
//! and at rest b must agree after rotating by the gyro between them:
//! `r = ĝ_a × (ΔR_{a,b} ĝ_b)`, `ĝ = f̄/‖f̄‖`. Huber.
//!
//! Noise per axis: the accelerometer noise of both means (σ_a²/(n g²) each) plus the gyro's
//! angle random walk over the window (σ_ω² Δt T), plus the bias instability (σ_bi T)².

use super::{na, skew_na, unit_with_jacobian, Linearized, RestMean, WindowNoise};
use crate::params::jac3_rows;
use crate::strapdown::Increment;

pub struct LevellingFactor;

impl LevellingFactor {
    /// `a`, `b`: rest means; `inc`: increment from the end of rest a to the start of rest b.
    pub fn linearize(
        a: &RestMean,
        b: &RestMean,
        inc: &Increment,
        noise: &WindowNoise,
    ) -> Linearized {
        let (sigma_a, sigma_w, dt) = (noise.acc, noise.gyr, noise.dt);
        let (ga, jga) = unit_with_jacobian(a);
        let (gb, jgb) = unit_with_jacobian(b);
        let rgb = inc.rot * gb;
        let r = ga.cross(rgb);
        let rot = na(inc.rot);
        // ∂(ga × rgb) = −[rgb]× ∂ga + [ga]× ∂rgb,  ∂rgb = ΔR ∂gb − [rgb]× J_θ
        let d_rgb = rot * jgb - skew_na(rgb) * inc.j_rot;
        let j = -skew_na(rgb) * jga + skew_na(ga) * d_rgb;
        let g2 = a.f.length_squared().max(1e-9);
        let var = sigma_a * sigma_a / g2 * (1.0 / a.n.max(1) as f64 + 1.0 / b.n.max(1) as f64)
            + sigma_w * sigma_w * dt * inc.dt_sum
            + (noise.gyr_bias * inc.dt_sum).powi(2);
        Linearized {
            dim: 3,
            r,
            j: jac3_rows(&j),
            sigma: var.sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let s = seq(120);
        let err = fd_check(
            |m| {
                let a = rest_mean(m, &s, 0, 20);
                let b = rest_mean(m, &s, 90, 110);
                let inc = preint(m, &s, 20, 90);
                LevellingFactor::linearize(&a, &b, &inc, &window_noise(s.dt))
            },
            &model(4),
        );
        assert!(err < 1e-6, "{err}");
    }
}
