//! End-to-end calibration on simulated recordings: what is asserted here holds today; the
//! stricter targets of the calibration issue are tracked by `npm run bench:accuracy`.

use imu_selfcal::metrics::{evaluate, Reference};
use imu_selfcal::params::idx;
use imu_selfcal::sim::{simulate, Scenario, SimConfig};
use imu_selfcal::{calibrate, CalibrationOptions, ErrorCode};

#[test]
fn torso_walk_calibration_beats_raw_and_finds_the_gyro_bias() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 1)).unwrap();
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let mut stages = Vec::new();
    let r = calibrate(&s.recording, &opts, &mut |p| {
        stages.push(p.stage);
        true
    })
    .unwrap();
    let reference = Reference::from_truth(&s.truth);
    let raw = evaluate(&s.recording, &reference, s.truth.gravity).unwrap();
    let cal = evaluate(&r.corrected, &reference, s.truth.gravity).unwrap();
    eprintln!(
        "orientation RMSE raw {:.3}° calibrated {:.3}°",
        raw.orientation_rmse_deg, cal.orientation_rmse_deg
    );
    assert!(cal.orientation_rmse_deg < 0.2 * raw.orientation_rmse_deg);
    assert!(cal.acc_rmse_mps2.unwrap() < raw.acc_rmse_mps2.unwrap());
    // the gyro bias is observed at the two rests: within 3σ of the truth
    for i in idx::B_G..idx::B_G + 3 {
        let p = &r.calibration.parameters[i];
        let z = (p.value - s.truth.model.x[i]) / p.sigma;
        assert!(p.observable && z.abs() < 3.0, "{} off by {z:.2}σ", p.name);
    }
    assert_eq!(r.summary.rest_periods, 2);
    assert_eq!(r.navigation.q.len(), s.recording.len());
    assert!(stages.contains(&"solve") && stages.last() == Some(&"done"));
}

#[test]
fn six_dof_leaves_the_magnetometer_blocks_at_their_prior() {
    let mut cfg = SimConfig::new(Scenario::PhoneCheck, 2);
    cfg.with_mag = false;
    let s = simulate(&cfg).unwrap();
    let r = calibrate(&s.recording, &CalibrationOptions::default(), &mut |_| true).unwrap();
    for p in &r.calibration.parameters[idx::D_M..] {
        assert!(
            !p.estimated && !p.observable && p.value == 0.0,
            "{}",
            p.name
        );
    }
    assert_eq!(r.navigation.heading, "relative");
}

#[test]
fn cancelling_from_the_progress_callback_stops_with_cancelled() {
    let s = simulate(&SimConfig::new(Scenario::WristWalk, 3)).unwrap();
    let e = calibrate(&s.recording, &CalibrationOptions::default(), &mut |p| {
        p.stage != "solve"
    })
    .unwrap_err();
    assert_eq!(e.code, ErrorCode::Cancelled);
}
