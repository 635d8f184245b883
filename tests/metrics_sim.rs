//! Metrics on simulations: perfect signals score ≈ 0, errors score what they should.

use imu_selfcal::metrics::{evaluate, fused_orientation_rmse, trivial_baseline, Reference};
use imu_selfcal::sim::{simulate, Scenario, SimConfig};

fn perfect(scenario: Scenario, seed: u64) -> imu_selfcal::sim::Simulation {
    let mut cfg = SimConfig::new(scenario, seed);
    cfg.errors = false;
    cfg.noise = false;
    simulate(&cfg).unwrap()
}

#[test]
fn perfect_signals_score_about_zero_on_every_scenario() {
    for scenario in Scenario::ALL {
        let s = perfect(scenario, 3);
        let r = Reference::from_truth(&s.truth);
        assert!(r.movement.iter().any(|&m| m) && r.movement.iter().any(|&m| !m));
        let m = evaluate(&s.recording, &r, s.truth.gravity).unwrap();
        let name = scenario.name();
        assert!(m.acc_rmse_mps2.unwrap() < 1e-9, "{name} {m:?}");
        assert!(m.gyr_rmse_dps.unwrap() < 1e-9, "{name} {m:?}");
        assert!(m.orientation_rmse_deg < 0.01, "{name} {m:?}");
        assert!(m.velocity_10s_mps < 0.005, "{name} {m:?}");
        assert!(m.position_10s_m < 0.01, "{name} {m:?}");
        assert!(m.integrated_acc_10s_mps < 0.005, "{name} {m:?}");
        assert!(m.integrated_acc_position_10s_m < 0.01, "{name} {m:?}");
        let expected_windows = ((s.truth.t.last().unwrap() - 10.0) / 5.0).floor() as usize + 1;
        assert!(
            m.windows + 1 >= expected_windows && m.windows <= expected_windows,
            "{name}: {} windows, expected {expected_windows}",
            m.windows
        );
        // the reference is in magnetic ENU: the true orientation rotated by the declination
        // scores zero on BROAD's fused metric, the geographic one scores the declination
        let e = s.truth.earth_field;
        let decl = e.x.atan2(e.y);
        let q_mag: Vec<_> = s
            .truth
            .q
            .iter()
            .map(|q| glam::DQuat::from_rotation_z(decl) * *q)
            .collect();
        let f = fused_orientation_rmse(&q_mag, &r).unwrap();
        assert!(
            f.total_deg < 1e-6 && f.heading_deg < 1e-6 && f.inclination_deg < 1e-6,
            "{f:?}"
        );
        let f = fused_orientation_rmse(&s.truth.q, &r).unwrap();
        assert!(
            (f.heading_deg - decl.to_degrees().abs()).abs() < 1e-6 && f.inclination_deg < 1e-6,
            "{f:?} decl {}",
            decl.to_degrees()
        );
    }
}

#[test]
fn a_gyro_bias_shows_up_as_linear_orientation_drift() {
    let s = perfect(Scenario::TorsoWalk, 1);
    let r = Reference::from_truth(&s.truth);
    // 0.5 °/s about the sensor axis that is vertical at the start (the torso stays nearly
    // upright, so this is a heading drift that the turns do not modulate)
    let b = 0.5f64.to_radians();
    let up = s.truth.specific_force[0].normalize();
    let mut rec = s.recording.clone();
    rec.gyr.iter_mut().for_each(|w| *w += up * b);
    let m = evaluate(&rec, &r, s.truth.gravity).unwrap();
    assert!((m.gyr_rmse_dps.unwrap() - 0.5).abs() < 1e-9);
    // Error angle ≈ b·t; the RMSE of a linear growth over [0, T] is b·T/√3.
    let t_end = s.truth.t.last().unwrap() - s.truth.t[0];
    let expect = 0.5 * t_end / 3f64.sqrt();
    assert!(
        (m.orientation_rmse_deg - expect).abs() < 0.1 * expect,
        "{} vs {expect}",
        m.orientation_rmse_deg
    );
    // the trivial baseline removes the bias (rests are exact in the simulation)
    let fixed = trivial_baseline(&rec, s.truth.gravity);
    let m2 = evaluate(&fixed, &r, s.truth.gravity).unwrap();
    assert!(m2.orientation_rmse_deg < 0.05, "{m2:?}");
    assert!(m2.gyr_rmse_dps.unwrap() < 0.01, "{m2:?}");
}

#[test]
fn raw_simulated_errors_are_large_and_the_baseline_helps_the_orientation() {
    let s = simulate(&SimConfig::new(Scenario::WristWalk, 2)).unwrap();
    let r = Reference::from_truth(&s.truth);
    let g = s.truth.gravity;
    let raw = evaluate(&s.recording, &r, g).unwrap();
    let triv = evaluate(&trivial_baseline(&s.recording, g), &r, g).unwrap();
    // DESIGN §9: b_ω ≥ 0.2 °/s and b_a ≥ 0.05 m/s²
    assert!(raw.gyr_rmse_dps.unwrap() > 0.2, "{raw:?}");
    assert!(raw.acc_rmse_mps2.unwrap() > 0.05, "{raw:?}");
    assert!(raw.orientation_rmse_deg > 1.0, "{raw:?}");
    assert!(
        triv.orientation_rmse_deg < raw.orientation_rmse_deg,
        "{triv:?} vs {raw:?}"
    );
}

#[test]
fn evaluate_is_fast() {
    // 60 000 samples (10 min at 100 Hz): linear passes only.
    let mut cfg = SimConfig::new(Scenario::TorsoWalk, 4);
    cfg.duration_s = Some(590.0);
    let s = simulate(&cfg).unwrap();
    let r = Reference::from_truth(&s.truth);
    let t0 = std::time::Instant::now();
    let m = evaluate(&s.recording, &r, s.truth.gravity).unwrap();
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    eprintln!("evaluate on {} samples: {ms:.1} ms", s.recording.t.len());
    assert!(m.windows > 100);
    // generous: the test profile is opt-level 2 and the machine is shared
    assert!(ms < 500.0, "{ms} ms");
}

#[test]
fn a_recording_on_a_shorter_time_base_is_scored_against_the_interpolated_reference() {
    let mut cfg = SimConfig::new(Scenario::TorsoWalk, 3);
    cfg.errors = false;
    cfg.noise = false;
    let s = simulate(&cfg).unwrap();
    let r = Reference::from_truth(&s.truth);
    let rec = &s.recording;
    let (a, b) = (3, rec.len() - 2);
    let sub = imu_selfcal::Recording::new(
        rec.t[a..b].to_vec(),
        rec.acc[a..b].to_vec(),
        rec.gyr[a..b].to_vec(),
        rec.mag.as_ref().map(|m| m[a..b].to_vec()),
    )
    .unwrap();
    let m = evaluate(&sub, &r, s.truth.gravity).unwrap();
    assert!(
        m.orientation_rmse_deg < 0.01 && m.position_10s_m < 0.01,
        "{m:?}"
    );
    // a recording that runs past the reference is scored where the reference covers it (the
    // same signals 1 s later: the error-free recording still scores as error-free there)
    let late_t: Vec<f64> = rec.t.iter().map(|x| x + 1.0).collect();
    // (sample k now holds what was sample k + 100, 1 s later at 100 Hz; the last second, past
    // the reference, repeats the last sample)
    let step = (1.0 / (rec.t[1] - rec.t[0])).round() as usize;
    let shifted = |v: &[glam::DVec3]| -> Vec<glam::DVec3> {
        (0..v.len())
            .map(|k| v[(k + step).min(v.len() - 1)])
            .collect()
    };
    let late = imu_selfcal::Recording::new(
        late_t.clone(),
        shifted(&rec.acc),
        shifted(&rec.gyr),
        rec.mag.as_deref().map(shifted),
    )
    .unwrap();
    let m = evaluate(&late, &r, s.truth.gravity).expect("the common part is scored");
    assert!(m.windows > 0 && m.position_10s_m < 0.05, "{m:?}");
    // the signal RMSE too is taken where the reference is known
    assert!(m.acc_rmse_mps2.is_some_and(|e| e < 0.05), "{m:?}");
    // a recording with no time in common with the reference is refused, saying so
    let t: Vec<f64> = rec.t.iter().map(|x| x + 1000.0).collect();
    let apart =
        imu_selfcal::Recording::new(t, rec.acc.clone(), rec.gyr.clone(), rec.mag.clone()).unwrap();
    let e = evaluate(&apart, &r, s.truth.gravity).unwrap_err();
    assert_eq!(e.code, imu_selfcal::ErrorCode::LengthMismatch);
    assert!(e.message.contains("no time in common"), "{}", e.message);
}
