//! Coordinate update / loop closure (DESIGN §5 #6, Chow eq. 10): the sensor is back where it
//! was at the end of rest a: `r = Δp_{a,b} − ½ f̄_a T²`. Huber.
//!
//! Noise per axis: `σ_CUPT² + σ_a² Δt T³/3 + g² σ_ω² Δt T⁵/20 + σ_a² T⁴/(4 n_a)` plus bias
//! instability `(σ_abi T²/2)² + g² (σ_gbi T³/6)²`.

use super::{Linearized, RestMean, WindowNoise};
use crate::params::ModelMatrices;
use crate::strapdown::Increment;

pub struct CuptFactor;

impl CuptFactor {
    /// `a`: mean of rest a; `inc`: increment from the end of rest a to the return time;
    /// `sigma_place`: how well the two places agree (m).
    pub fn linearize(
        mm: &ModelMatrices,
        a: &RestMean,
        inc: &Increment,
        sigma_place: f64,
        noise: &WindowNoise,
    ) -> Linearized {
        let (sigma_a, sigma_w, dt) = (noise.acc, noise.gyr, noise.dt);
        let t = inc.dt_sum;
        let r = inc.pos - a.f * (0.5 * t * t);
        let j = inc.j_pos - a.j * (0.5 * t * t);
        let g2 = a.f.length_squared();
        let var = sigma_place * sigma_place
            + sigma_a * sigma_a * dt * t.powi(3) / 3.0
            + g2 * sigma_w * sigma_w * dt * t.powi(5) / 20.0
            + sigma_a * sigma_a * t.powi(4) / (4.0 * a.n.max(1) as f64)
            + (noise.acc_bias * t * t / 2.0).powi(2)
            + g2 * (noise.gyr_bias * t.powi(3) / 6.0).powi(2);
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
                CuptFactor::linearize(&m.matrices().unwrap(), &a, &inc, 0.1, &window_noise(s.dt))
            },
            &model(6),
        );
        assert!(err < 1e-6, "{err}");
    }
}
