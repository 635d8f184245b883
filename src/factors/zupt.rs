//! Zero-velocity update between two rest periods (DESIGN §5 #5, Chow eq. 9): the velocity is
//! zero at the end of rest a and at the start of rest b, so the integrated specific force in
//! frame a must cancel gravity: `r = Δv_{a,b} − f̄_a T`. Huber.
//!
//! Noise per axis (window starting at rest, closed form of DESIGN §5):
//! `σ_a² Δt T + g² σ_ω² Δt T³/3`, plus the noise of the rest mean, `σ_a² T²/n_a`, plus bias
//! instability `(σ_abi T)² + g² (σ_gbi T²/2)²`.

use super::{Linearized, RestMean, WindowNoise};
use crate::params::ModelMatrices;
use crate::strapdown::Increment;

pub struct ZuptFactor;

impl ZuptFactor {
    /// `a`: mean of rest a; `inc`: increment from the end of rest a to the start of rest b.
    pub fn linearize(
        mm: &ModelMatrices,
        a: &RestMean,
        inc: &Increment,
        noise: &WindowNoise,
    ) -> Linearized {
        let (sigma_a, sigma_w, dt) = (noise.acc, noise.gyr, noise.dt);
        let t = inc.dt_sum;
        let r = inc.vel - a.f * t;
        let j = inc.j_vel - a.j * t;
        let g2 = a.f.length_squared();
        let var = sigma_a * sigma_a * dt * t
            + g2 * sigma_w * sigma_w * dt * t.powi(3) / 3.0
            + sigma_a * sigma_a * t * t / a.n.max(1) as f64
            + (noise.acc_bias * t).powi(2)
            + g2 * (noise.gyr_bias * t * t / 2.0).powi(2);
        super::to_raw_acc_units(mm, r, j, var.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let s = seq(150);
        let err = fd_check(
            |m| {
                let a = rest_mean(m, &s, 0, 20);
                let inc = preint(m, &s, 20, 140);
                ZuptFactor::linearize(&m.matrices().unwrap(), &a, &inc, &window_noise(s.dt))
            },
            &model(5),
        );
        assert!(err < 1e-6, "{err}");
    }
}
