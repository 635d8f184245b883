//! The trivial baseline: mean rest gyro removed, accelerometer scaled to g at rest.

use glam::DVec3;
use imu_selfcal::detect::detect_rest;
use imu_selfcal::metrics::trivial_baseline;
use imu_selfcal::options::RestOptions;
use imu_selfcal::Recording;
use imu_selfcal::WarningCode;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

const G: f64 = 9.80665;

/// 100 Hz: rest 4 s, 4 s of shaking (translation only), rest 4 s. The accelerometer reads
/// `scale · f` with noise; the gyro reads `bias` plus `rate(t)` plus noise.
fn synthetic(
    bias: DVec3,
    scale: f64,
    gyr_noise: f64,
    rate: impl Fn(f64) -> DVec3,
    seed: u64,
) -> Recording {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let acc_noise = Normal::new(0.0, 0.01).unwrap();
    let n = 1200;
    let up = DVec3::new(0.3, -0.2, 1.0).normalize() * G;
    let mut t = Vec::new();
    let mut acc = Vec::new();
    let mut gyr = Vec::new();
    for k in 0..n {
        let s = k as f64 * 0.01;
        let moving = (4.0..8.0).contains(&s);
        let shake = if moving {
            DVec3::new(
                3.0 * (9.0 * s).sin(),
                2.0 * (7.0 * s).cos(),
                1.5 * (5.0 * s).sin(),
            )
        } else {
            DVec3::ZERO
        };
        let f = up + shake;
        let noise = DVec3::new(
            acc_noise.sample(&mut rng),
            acc_noise.sample(&mut rng),
            acc_noise.sample(&mut rng),
        );
        t.push(s);
        acc.push(f * scale + noise);
        let wn = DVec3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        ) * gyr_noise;
        gyr.push(bias + rate(s) + wn);
    }
    Recording::new(t, acc, gyr, None).unwrap()
}

#[test]
fn removes_a_constant_gyro_bias_exactly() {
    let bias = DVec3::new(0.02, -0.015, 0.01);
    let rec = synthetic(bias, 1.02, 0.0, |_| DVec3::ZERO, 1);
    assert!(
        detect_rest(&rec, &RestOptions::default(), G).len() >= 2,
        "the synthetic rests must be found"
    );
    let out = trivial_baseline(&rec, G);
    for w in &out.gyr {
        assert!(w.length() < 1e-15, "residual gyro {w:?}");
    }
    assert!(out.warnings.iter().all(|w| w.code != WarningCode::NoRest));
    // the accelerometer is scaled back to g at rest (noise of the 800 rest samples only)
    let rest_mean = out.acc[50..350].iter().copied().sum::<DVec3>() / 300.0;
    assert!(
        (rest_mean.length() - G).abs() < 5e-3,
        "{}",
        rest_mean.length()
    );
    // one factor for all samples: directions unchanged
    let k = 600;
    assert!(out.acc[k].normalize().dot(rec.acc[k].normalize()) > 1.0 - 1e-12);
}

#[test]
fn bias_is_estimated_from_rests_only() {
    // A rotation during the motion must not leak into the bias; noisy gyro.
    let bias = DVec3::new(-0.01, 0.005, 0.02);
    let rate = |s: f64| {
        if (4.5..7.5).contains(&s) {
            DVec3::new(
                0.0,
                0.0,
                1.5 * ((s - 4.5) * std::f64::consts::PI / 3.0).sin(),
            )
        } else {
            DVec3::ZERO
        }
    };
    let rec = synthetic(bias, 0.98, 0.003, rate, 2);
    let out = trivial_baseline(&rec, G);
    let rest_mean = out.gyr[..350].iter().copied().sum::<DVec3>() / 350.0;
    assert!(rest_mean.length() < 3e-4, "{rest_mean:?}");
    let k = 600; // t = 6 s
    let expect = rate(6.0);
    assert!(
        (out.gyr[k] - expect).length() < 0.006 + 3e-4,
        "{:?}",
        out.gyr[k]
    );
}

#[test]
fn without_rest_the_input_is_unchanged_with_a_warning() {
    let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
    let acc: Vec<DVec3> = t
        .iter()
        .map(|&s| DVec3::new(4.0 * (6.0 * s).sin(), 3.0 * (8.0 * s).cos(), G))
        .collect();
    let gyr: Vec<DVec3> = t
        .iter()
        .map(|&s| DVec3::new((3.0 * s).sin(), 0.5, (2.0 * s).cos()))
        .collect();
    let rec = Recording::new(t, acc, gyr, None).unwrap();
    let out = trivial_baseline(&rec, G);
    assert_eq!(out.acc, rec.acc);
    assert_eq!(out.gyr, rec.gyr);
    assert!(out.warnings.iter().any(|w| w.code == WarningCode::NoRest));
}
