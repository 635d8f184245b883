//! Rest detection on uncalibrated consumer sensors (DESIGN §4, review R8): a gyro bias of
//! several °/s or an accelerometer offset / scale error of about 1 m/s² at rest must not hide
//! the rests, while motion — walking, a steady turn — is still not taken for rest.

use glam::DVec3;
use imu_selfcal::detect::detect_rest;
use imu_selfcal::metrics::{evaluate, Reference};
use imu_selfcal::options::RestOptions;
use imu_selfcal::sim::{simulate, Scenario, SimConfig, Simulation};
use imu_selfcal::WarningCode;
use imu_selfcal::{calibrate, CalibrationOptions, Recording};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn sim(sc: Scenario, seed: u64) -> Simulation {
    simulate(&SimConfig::new(sc, seed)).unwrap()
}

/// The recording with its signals changed sample by sample.
fn map(rec: &Recording, acc: impl Fn(DVec3) -> DVec3, gyr: impl Fn(DVec3) -> DVec3) -> Recording {
    Recording::new(
        rec.t.clone(),
        rec.acc.iter().map(|&f| acc(f)).collect(),
        rec.gyr.iter().map(|&w| gyr(w)).collect(),
        rec.mag.clone(),
    )
    .unwrap()
}

/// The detected rests match the simulation's: as many, each overlapping its true rest by at
/// least 80 % of the true rest's length.
fn assert_rests_found(rec: &Recording, s: &Simulation, what: &str) {
    let found = detect_rest(rec, &RestOptions::default(), s.truth.gravity);
    assert_eq!(
        found.len(),
        s.truth.rest.len(),
        "{what}: found {found:?}, true {:?}",
        s.truth.rest
    );
    for (f, &(a, b)) in found.iter().zip(&s.truth.rest) {
        let overlap = f.end.min(b).saturating_sub(f.start.max(a));
        assert!(
            overlap as f64 >= 0.8 * (b - a) as f64,
            "{what}: found {f:?}, true {a}..{b}"
        );
    }
}

#[test]
fn rests_found_with_a_large_gyro_bias() {
    for sc in [
        Scenario::TorsoWalk,
        Scenario::PhoneCheck,
        Scenario::WristWalk,
    ] {
        for b in [5.0, 8.0] {
            let s = sim(sc, 2);
            // 8.7 and 13.9 °/s in norm: beyond the absolute gate of 0.15 rad/s (8.6 °/s).
            let bias = DVec3::new(b, -b, b) * DEG;
            let rec = map(&s.recording, |f| f, |w| w + bias);
            assert_rests_found(&rec, &s, &format!("{} gyro bias {b} °/s", sc.name()));
        }
    }
}

#[test]
fn rests_found_with_an_accelerometer_offset_or_scale_error() {
    for sc in [Scenario::TorsoWalk, Scenario::PhoneCheck] {
        let s = sim(sc, 3);
        let up = s.recording.acc[..400]
            .iter()
            .copied()
            .sum::<DVec3>()
            .normalize();
        let offset = map(&s.recording, |f| f + 1.1 * up, |w| w);
        assert_rests_found(&offset, &s, &format!("{} 1.1 m/s² along g", sc.name()));
        let scaled = map(&s.recording, |f| 1.1 * f, |w| w);
        assert_rests_found(&scaled, &s, &format!("{} 10 % scale", sc.name()));
    }
}

#[test]
fn calibration_with_a_large_gyro_bias_uses_the_rests() {
    let s = sim(Scenario::TorsoWalk, 2);
    let bias = DVec3::new(5.0, -5.0, 5.0) * DEG;
    let rec = map(&s.recording, |f| f, |w| w + bias);
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let r = calibrate(&rec, &opts).unwrap();
    assert_eq!(r.summary.rest_periods, 2);
    assert!(
        r.summary
            .warnings
            .iter()
            .all(|w| w.code != WarningCode::NoRest),
        "{:?}",
        r.summary.warnings
    );
    let reference = Reference::from_truth(&s.truth);
    let raw = evaluate(&rec, &reference, s.truth.gravity).unwrap();
    let cal = evaluate(&r.corrected, &reference, s.truth.gravity).unwrap();
    // Before: 0 rests, and the calibrated orientation error stayed the raw one (106°).
    assert!(raw.orientation_rmse_deg > 50.0, "{raw:?}");
    assert!(cal.orientation_rmse_deg < 2.0, "{cal:?}");
}

#[test]
fn a_recording_that_never_rests_has_no_rest() {
    let s = sim(Scenario::TorsoWalk, 6);
    let n = s.recording.len();
    let (a, b) = (520, n - 520);
    let cut = |r: &Recording| {
        Recording::new(
            r.t[a..b].to_vec(),
            r.acc[a..b].to_vec(),
            r.gyr[a..b].to_vec(),
            r.mag.as_ref().map(|m| m[a..b].to_vec()),
        )
        .unwrap()
    };
    let walk = cut(&s.recording);
    let bias = DVec3::new(5.0, -5.0, 5.0) * DEG;
    let biased = map(&walk, |f| 1.1 * f, |w| w + bias);
    for rec in [&walk, &biased] {
        let found = detect_rest(rec, &RestOptions::default(), s.truth.gravity);
        assert!(found.is_empty(), "{found:?}");
    }
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let r = calibrate(&biased, &opts).unwrap();
    assert!(
        r.summary
            .warnings
            .iter()
            .any(|w| w.code == WarningCode::NoRest),
        "{:?}",
        r.summary.warnings
    );
}

/// Level device at 100 Hz: rest `r0` s, a steady turn about the vertical at `rate` rad/s for
/// `turn` s, rest `r1` s; gyro bias `bias`; a 20 µT horizontal, 40 µT down field if `mag`.
fn rest_turn_rest(r0: f64, turn: f64, r1: f64, rate: f64, bias: DVec3, mag: bool) -> Recording {
    let mut rng = StdRng::seed_from_u64(7);
    let (na, ng, nm) = (
        Normal::new(0.0, 0.02).unwrap(),
        Normal::new(0.0, 0.002).unwrap(),
        Normal::new(0.0, 0.4).unwrap(),
    );
    let n = ((r0 + turn + r1) * 100.0) as usize;
    let (mut t, mut acc, mut gyr, mut field) = (vec![], vec![], vec![], vec![]);
    let mut yaw = 0.0;
    for k in 0..n {
        let s = k as f64 * 0.01;
        let w = if s >= r0 && s < r0 + turn { rate } else { 0.0 };
        yaw += w * 0.01;
        let mut noise = |d: &Normal<f64>| {
            DVec3::new(d.sample(&mut rng), d.sample(&mut rng), d.sample(&mut rng))
        };
        t.push(s);
        acc.push(DVec3::new(0.0, 0.0, 9.81) + noise(&na));
        gyr.push(DVec3::new(0.0, 0.0, w) + bias + noise(&ng));
        // The field in the sensor frame turns by −yaw as the device turns by yaw.
        field.push(DVec3::new(20.0 * yaw.cos(), -20.0 * yaw.sin(), -40.0) + noise(&nm));
    }
    Recording::new(t, acc, gyr, mag.then_some(field)).unwrap()
}

#[test]
fn a_steady_turn_is_not_rest() {
    let bias = DVec3::new(5.0, -5.0, 5.0) * DEG;
    for mag in [true, false] {
        // Rests longer than the turn: the quiet level is the rests' even without a magnetometer.
        let rec = rest_turn_rest(3.0, 2.0, 3.0, 0.3, bias, mag);
        let found = detect_rest(&rec, &RestOptions::default(), 9.81);
        assert_eq!(found.len(), 2, "mag {mag}: {found:?}");
        assert!(found[0].t_end < 3.2 && found[1].t_start > 4.8, "{found:?}");
    }
    // A turn longer than the rests: the magnetometer tells the turn from the rests.
    let rec = rest_turn_rest(2.0, 6.0, 2.0, 0.3, bias, true);
    let found = detect_rest(&rec, &RestOptions::default(), 9.81);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].t_end < 2.2 && found[1].t_start > 7.8, "{found:?}");
    // A turn longer than the rests without a magnetometer, no bias: one stretch does not make
    // a quiet level beyond the gate, so the rests keep theirs (R10: the turn was taken for the
    // rest in their place, and the gyro bias came out as 0.28 rad/s).
    for rate in [0.3, 0.45] {
        let rec = rest_turn_rest(2.0, 6.0, 2.0, rate, DVec3::ZERO, false);
        let found = detect_rest(&rec, &RestOptions::default(), 9.81);
        assert_eq!(found.len(), 2, "{rate} rad/s: {found:?}");
        assert!(found[0].t_end < 2.2 && found[1].t_start > 7.8, "{found:?}");
    }
    // A turn faster than any bias, all along, is motion: the gates fall back to 0 and g.
    let rec = rest_turn_rest(0.0, 8.0, 0.0, 0.6, DVec3::ZERO, false);
    let found = detect_rest(&rec, &RestOptions::default(), 9.81);
    assert!(found.is_empty(), "{found:?}");
}

/// The simulation's two rests are found, and each holds at most `max_moving` samples where the
/// simulated sensor moves, with a true angular rate below 0.005 °/s on average over the rest
/// (what the rest's mean gyro takes for bias).
fn assert_two_rests_with_little_motion(s: &Simulation, max_moving: usize, what: &str) {
    let tr = &s.truth;
    let rests = detect_rest(&s.recording, &RestOptions::default(), tr.gravity);
    assert_eq!(rests.len(), 2, "{what}: {rests:?}");
    for r in &rests {
        let moving = (r.start..r.end)
            .filter(|&k| tr.angular_rate[k] != DVec3::ZERO || tr.v[k] != DVec3::ZERO)
            .count();
        let mean_dps = (tr.angular_rate[r.start..r.end]
            .iter()
            .copied()
            .sum::<DVec3>()
            / (r.end - r.start) as f64)
            .length()
            / DEG;
        assert!(
            moving <= max_moving && mean_dps < 0.005,
            "{what}: {moving} moving samples, {mean_dps:.4} °/s"
        );
    }
}

/// A long walk that rests only at its ends: the thresholds' noise floor came from the quietest
/// 5 % of the recording, which there is walking, so they rose to 3× the configured ones and the
/// rests reached 0.4 s into the walk (37 moving samples at each end of a 10-min walk, 0.05 °/s
/// on the rests' mean gyro; a 30-min walk then got GYRO_BIAS_WANDER and MAG_INCONSISTENT, and
/// its magnetometer was left uncalibrated).
#[test]
fn the_rests_of_a_long_walk_do_not_reach_into_the_walk() {
    let mut cfg = SimConfig::new(Scenario::TorsoWalk, 12);
    cfg.duration_s = Some(600.0);
    let s = simulate(&cfg).unwrap();
    // (the 60-s walks of the bench: 8–17 moving samples, below 0.004 °/s)
    assert_two_rests_with_little_motion(&s, 20, "10-min walk");
}

/// At a high rate the onset of a smooth motion passes the window variance test for longer
/// (285.7 Hz, BROAD's rate: up to 105 samples, 0.03 °/s on the rest's mean gyro, which read as a
/// bias change between rests, GYRO_BIAS_WANDER, in 3 of 30 simulations of a constant bias). The
/// rests' ends are cut where the gyro's mean departs from the rest's level.
#[test]
fn a_motion_onset_is_cut_from_the_rest() {
    for seed in [1, 3] {
        let mut cfg = SimConfig::new(Scenario::TorsoWalk, seed);
        cfg.rate_hz = 285.714;
        let s = simulate(&cfg).unwrap();
        assert_two_rests_with_little_motion(&s, 50, &format!("seed {seed}"));
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            ..Default::default()
        };
        let r = calibrate(&s.recording, &opts).unwrap();
        assert!(
            !r.summary
                .warnings
                .iter()
                .any(|w| w.code == WarningCode::GyroBiasWander),
            "seed {seed}: {:?}",
            r.summary.warnings
        );
    }
}

/// R11: one second of a gyro repeating its last value set the noise floor to 0, so a gyro
/// noisier than the configured threshold lost all its rests (`NO_REST`). Windows without any
/// variance are no noise level.
#[test]
fn a_held_gyro_stretch_does_not_set_the_noise_floor() {
    for seed in 1..=3 {
        let s = sim(Scenario::TorsoWalk, seed);
        let mut rng = StdRng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.016).unwrap();
        let mut noisy = map(&s.recording, |f| f, |w| w);
        for w in noisy.gyr.iter_mut() {
            *w += DVec3::new(
                noise.sample(&mut rng),
                noise.sample(&mut rng),
                noise.sample(&mut rng),
            );
        }
        let n = noisy.len();
        let held = noisy.gyr[n / 2];
        noisy.gyr[n / 2..n / 2 + 100].fill(held);
        assert_rests_found(&noisy, &s, &format!("seed {seed}, 1 s held"));
    }
}
