//! One small type per constraint of DESIGN §5 (GTSAM/Ceres style): each knows its residual,
//! its Jacobian with respect to the 42 parameters and its (propagated) noise. They are pure
//! functions of already-evaluated quantities (corrected signals with their Jacobians, window
//! increments from [`crate::strapdown`]), so the solver decides how to stream the data and the
//! factors know nothing about it. Robust losses are applied by the solver ([`crate::robust`]).

pub mod cupt;
pub mod gravity;
pub mod levelling;
pub mod rel_mag;
pub mod rest_mag;
pub mod zero_rate;
pub mod zupt;

pub use cupt::CuptFactor;
pub use gravity::GravityFactor;
pub use levelling::LevellingFactor;
pub use rel_mag::RelMagFactor;
pub use rest_mag::RestMagFactor;
pub use zero_rate::ZeroRateFactor;
pub use zupt::ZuptFactor;

use crate::params::{jac3_rows, Jac3, JacRows};
use glam::{DMat3, DVec3};

/// Window-factor noise inputs: white noise per sample and bias instability.
#[derive(Debug, Clone, Copy)]
pub struct WindowNoise {
    /// Accelerometer white noise per sample (m/s²).
    pub acc: f64,
    /// Gyro white noise per sample (rad/s).
    pub gyr: f64,
    /// Accelerometer bias instability (m/s²).
    pub acc_bias: f64,
    /// Gyro bias instability (rad/s).
    pub gyr_bias: f64,
    /// Sampling interval (s).
    pub dt: f64,
}

/// A linearised factor: residual r (first `dim` entries used), Jacobian ∂r/∂X (by rows, the
/// form the solver accumulates; rows beyond `dim` zero), and an isotropic per-axis standard
/// deviation σ (all noise models here are isotropic per axis).
#[derive(Debug, Clone)]
pub struct Linearized {
    pub dim: usize,
    pub r: DVec3,
    pub j: JacRows,
    pub sigma: f64,
}

impl Linearized {
    /// A three-row factor with a zero residual and Jacobian (σ = 1): a buffer to linearise into.
    pub fn zeroed3() -> Self {
        Linearized {
            dim: 3,
            r: DVec3::ZERO,
            j: [[0.0; crate::params::N_PARAMS]; 3],
            sigma: 1.0,
        }
    }

    /// Standardised residual norm u = ‖r‖/σ (the Mahalanobis norm for isotropic noise).
    pub fn u(&self) -> f64 {
        self.r.length() / self.sigma
    }
}

/// The kinds of factor, for summaries and weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FactorKind {
    Gravity,
    ZeroRate,
    RelMag,
    Levelling,
    Zupt,
    Cupt,
    RestMag,
}

impl FactorKind {
    pub fn name(self) -> &'static str {
        match self {
            FactorKind::Gravity => "gravity",
            FactorKind::ZeroRate => "zero_rate",
            FactorKind::RelMag => "rel_mag",
            FactorKind::Levelling => "levelling",
            FactorKind::Zupt => "zupt",
            FactorKind::Cupt => "cupt",
            FactorKind::RestMag => "rest_mag",
        }
    }
}

/// Mean corrected accelerometer over a rest period, with its Jacobian and sample count.
#[derive(Debug, Clone)]
pub struct RestMean {
    pub f: DVec3,
    pub j: Jac3,
    pub n: usize,
}

impl RestMean {
    pub fn new() -> Self {
        RestMean {
            f: DVec3::ZERO,
            j: Jac3::zeros(),
            n: 0,
        }
    }
    pub fn add(&mut self, f: DVec3, j: &Jac3) {
        self.f += f;
        for (a, b) in self.j.as_mut_slice().iter_mut().zip(j.as_slice()) {
            *a += b;
        }
        self.n += 1;
    }
    /// Turn the running sums into means.
    pub fn finish(&mut self) {
        if self.n > 0 {
            self.f /= self.n as f64;
            self.j /= self.n as f64;
        }
    }
}

impl Default for RestMean {
    fn default() -> Self {
        Self::new()
    }
}

/// Express an accelerometer-driven residual (m/s, m) in raw sensor units: `r' = M_a r`,
/// `∂r' = M_a ∂r + (∂M_a) r` (treating the residual, which lives in the sensor frame at the
/// window start, as the forward model would scale it). In corrected units an accelerometer
/// scale factor that shrinks every reading would shrink the residual and its apparent noise.
pub(crate) fn to_raw_acc_units(
    mm: &crate::params::ModelMatrices,
    r: DVec3,
    j: Jac3,
    sigma: f64,
) -> Linearized {
    let mut dm = Jac3::zeros();
    mm.acc_gain_derivative(r, &mut dm);
    Linearized {
        dim: 3,
        r: mm.m_a * r,
        j: jac3_rows(&(na(mm.m_a) * j + dm)),
        sigma,
    }
}

/// `[v]×` as an nalgebra matrix.
pub(crate) fn skew_na(v: DVec3) -> nalgebra::Matrix3<f64> {
    crate::params::to_na3(crate::params::skew(v))
}

pub(crate) fn na(m: DMat3) -> nalgebra::Matrix3<f64> {
    crate::params::to_na3(m)
}

/// The unit vector of a mean (accelerometer or field) and its Jacobian:
/// `∂û = (I − û ûᵀ) ∂m / ‖m‖`.
pub(crate) fn unit_with_jacobian(m: &RestMean) -> (DVec3, Jac3) {
    let n = m.f.length().max(1e-12);
    let u = m.f / n;
    let p = nalgebra::Matrix3::identity()
        - crate::params::to_na(u) * crate::params::to_na(u).transpose();
    (u, p * m.j / n)
}

#[cfg(test)]
pub(crate) mod testutil {
    //! A small synthetic recording and a finite-difference checker shared by the factor tests.
    use crate::params::{InertialRows, Jac3, SensorModel, INERTIAL, N_PARAMS};
    use crate::strapdown::{Increment, Preintegration};
    use glam::DVec3;
    use rand::{Rng, SeedableRng};

    pub struct Seq {
        pub ya: Vec<DVec3>,
        pub yw: Vec<DVec3>,
        pub ym: Vec<DVec3>,
        pub dt: f64,
    }

    pub fn seq(n: usize) -> Seq {
        let dt = 0.01;
        Seq {
            ya: (0..n)
                .map(|k| {
                    let s = k as f64 * dt;
                    DVec3::new(s.sin(), 0.5 * (2.0 * s).cos(), 9.7 + 0.3 * (3.0 * s).sin())
                })
                .collect(),
            yw: (0..n)
                .map(|k| {
                    let s = k as f64 * dt;
                    DVec3::new(0.6 * s.cos(), 0.4, -0.7 * (1.3 * s).sin())
                })
                .collect(),
            ym: (0..n)
                .map(|k| {
                    let s = k as f64 * dt;
                    DVec3::new(0.3 + 0.1 * s.sin(), -0.5, 0.8 * s.cos())
                })
                .collect(),
            dt,
        }
    }

    pub fn model(seed: u64) -> SensorModel {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut m = SensorModel::default();
        for v in m.x.iter_mut() {
            *v = rng.gen_range(-0.02..0.02);
        }
        m
    }

    /// Corrected (a, ω, m) with Jacobians at sample k (ω's as its inertial rows).
    pub fn corrected(
        m: &SensorModel,
        s: &Seq,
        k: usize,
    ) -> ([DVec3; 3], (Jac3, InertialRows, Jac3)) {
        let mm = m.matrices().unwrap();
        let mut ja = Jac3::zeros();
        let mut jw = [[0.0; INERTIAL]; 3];
        let mut jm = Jac3::zeros();
        let a = mm.correct_acc_jac(s.ya[k], &mut ja);
        let w = mm.correct_gyr_jac(s.yw[k], a, &ja, &mut jw);
        let mg = mm.correct_mag_jac(s.ym[k], &mut jm);
        ([a, w, mg], (ja, jw, jm))
    }

    /// The increment over samples [a, b).
    pub fn preint(m: &SensorModel, s: &Seq, a: usize, b: usize) -> Increment {
        let mut p = Preintegration::new();
        for k in a..b {
            let ([acc, w, _], (ja, jw, _)) = corrected(m, s, k);
            p.step_with_jacobians(w, &jw, acc, &ja, s.dt);
        }
        p.increment()
    }

    /// Mean of the corrected accelerometer over samples [a, b).
    pub fn rest_mean(m: &SensorModel, s: &Seq, a: usize, b: usize) -> super::RestMean {
        let mut r = super::RestMean::new();
        for k in a..b {
            let ([acc, _, _], (ja, _, _)) = corrected(m, s, k);
            r.add(acc, &ja);
        }
        r.finish();
        r
    }

    /// Window noise used by the factor tests.
    pub fn window_noise(dt: f64) -> super::WindowNoise {
        super::WindowNoise {
            acc: 0.02,
            gyr: 0.002,
            acc_bias: 1e-3,
            gyr_bias: 1e-4,
            dt,
        }
    }

    /// Largest error of an analytic Jacobian vs central differences, relative to its largest entry.
    pub fn fd_check(f: impl Fn(&SensorModel) -> super::Linearized, m: &SensorModel) -> f64 {
        let base = f(m);
        let h = 1e-6;
        let scale = base
            .j
            .iter()
            .flatten()
            .fold(1e-12f64, |m, v| m.max(v.abs()));
        let mut worst: f64 = 0.0;
        for k in 0..N_PARAMS {
            let mut p = *m;
            p.x[k] += h;
            let mut q = *m;
            q.x[k] -= h;
            let d = (f(&p).r - f(&q).r) / (2.0 * h);
            for r in 0..base.dim {
                worst = worst.max((d[r] - base.j[r][k]).abs() / scale);
            }
        }
        worst
    }
}
