//! End-to-end calibration on simulated recordings: what is asserted here holds today; the
//! stricter targets of the calibration issue are tracked by `npm run bench:accuracy`.

use imu_selfcal::metrics::{evaluate, Reference};
use imu_selfcal::params::idx;
use imu_selfcal::sim::{simulate, Scenario, SimConfig};
use imu_selfcal::WarningCode;
use imu_selfcal::{calibrate, calibrate_with_progress, CalibrationOptions, ErrorCode, Stage};

#[test]
fn torso_walk_calibration_beats_raw_and_finds_the_gyro_bias() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 1)).unwrap();
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let mut stages = Vec::new();
    let r = calibrate_with_progress(&s.recording, &opts, &mut |p| {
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
    assert!(stages.contains(&Stage::Solve) && stages.last() == Some(&Stage::Done));
}

#[test]
fn six_dof_leaves_the_magnetometer_blocks_at_their_prior() {
    let mut cfg = SimConfig::new(Scenario::PhoneCheck, 2);
    cfg.with_mag = false;
    let s = simulate(&cfg).unwrap();
    let r = calibrate(&s.recording, &CalibrationOptions::default()).unwrap();
    for p in &r.calibration.parameters[idx::D_M..] {
        assert!(
            !p.estimated && !p.observable && p.value == 0.0,
            "{}",
            p.name
        );
    }
    assert_eq!(r.navigation.heading, "relative");
    // Applied to a 9-DoF recording, this calibration passes the magnetometer through
    // uncorrected, and says so (it passed silently); a 9-DoF calibration does not warn.
    let nine = simulate(&SimConfig::new(Scenario::PhoneCheck, 2)).unwrap();
    let applied = imu_selfcal::calibration::apply(&nine.recording, &r.calibration).unwrap();
    assert_eq!(applied.mag, nine.recording.mag, "passed through");
    assert!(applied
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::MagNotCalibrated));
    let r9 = calibrate_with_progress(&nine.recording, &CalibrationOptions::default(), &mut |_| {
        true
    })
    .unwrap();
    let applied9 = imu_selfcal::calibration::apply(&nine.recording, &r9.calibration).unwrap();
    assert!(!applied9
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::MagNotCalibrated));
}

#[test]
fn cancelling_from_the_progress_callback_stops_with_cancelled() {
    let s = simulate(&SimConfig::new(Scenario::WristWalk, 3)).unwrap();
    let e = calibrate_with_progress(&s.recording, &CalibrationOptions::default(), &mut |p| {
        p.stage != "solve"
    })
    .unwrap_err();
    assert_eq!(e.code, ErrorCode::Cancelled);
}

/// The progress fraction never goes back, never leaps by more than 0.2 and ends at 1 (each
/// solver round restarts its count, and the GLRT rounds of a strong dipole made it go back), on
/// every scenario.
#[test]
fn progress_only_goes_forward() {
    // 9-DoF with a strong dipole (GLRT rounds), and 6-DoF (no GLRT stage at all)
    for (scenario, with_mag) in Scenario::ALL
        .into_iter()
        .map(|s| (s, true))
        .chain([(Scenario::TorsoWalk, false)])
    {
        let mut cfg = SimConfig::new(scenario, 2);
        cfg.strong_dipole = true;
        cfg.with_mag = with_mag;
        let s = simulate(&cfg).unwrap();
        let mut seen: Vec<(String, f64)> = Vec::new();
        calibrate_with_progress(&s.recording, &CalibrationOptions::default(), &mut |p| {
            seen.push((p.stage.to_string(), p.fraction));
            true
        })
        .unwrap();
        for w in seen.windows(2) {
            assert!(
                w[1].1 >= w[0].1,
                "{}: {:?} after {:?}",
                scenario.name(),
                w[1],
                w[0]
            );
            // and without a leap (a stage that converged early jumped 0.42 → 0.75; now at most
            // 0.15 with a magnetometer, 0.16 without)
            assert!(
                w[1].1 - w[0].1 <= 0.2,
                "{}: {:?} after {:?}",
                scenario.name(),
                w[1],
                w[0]
            );
        }
        let leap = seen.windows(2).map(|w| w[1].1 - w[0].1).fold(0.0, f64::max);
        eprintln!(
            "{} (mag {with_mag}): largest step {leap:.3}",
            scenario.name()
        );
        assert_eq!(seen.last().map(|p| p.1), Some(1.0), "{}", scenario.name());
    }
}

/// DESIGN §9 scenarios, 5 seeds each: the parameters flagged observable lie within 3σ of the
/// truth in at least 95 % of cases (the covariance is honest).
#[test]
fn observable_parameters_are_within_three_sigma() {
    let (mut inside, mut total) = (0usize, 0usize);
    for scenario in Scenario::ALL {
        for seed in 1..=5 {
            let s = simulate(&SimConfig::new(scenario, seed)).unwrap();
            let opts = CalibrationOptions {
                gravity: s.truth.gravity,
                returns_to_start: s.truth.returns_to_start,
                ..Default::default()
            };
            let r = calibrate(&s.recording, &opts).unwrap();
            // Data that fit the model: no parameter is called implausible, the simulation's
            // constant biases do not read as wandering, and the gyro is well determined.
            let conflict = r.summary.warnings.iter().find(|w| {
                [
                    WarningCode::PriorConflict,
                    WarningCode::AccBiasWander,
                    WarningCode::OrientationDrift,
                    WarningCode::GyroBiasWander,
                    WarningCode::MagSpikes,
                ]
                .contains(&w.code)
            });
            assert!(
                conflict.is_none(),
                "{} seed {seed}: {conflict:?}",
                scenario.name()
            );
            for (i, p) in r.calibration.parameters.iter().enumerate() {
                if p.observable {
                    total += 1;
                    if ((p.value - s.truth.model.x[i]) / p.sigma).abs() <= 3.0 {
                        inside += 1;
                    }
                }
            }
        }
    }
    let share = inside as f64 / total as f64;
    eprintln!(
        "within 3σ: {inside} of {total} observable parameters ({:.1} %)",
        100.0 * share
    );
    assert!(total > 300, "only {total} observable parameters");
    assert!(share >= 0.95, "{share}");
}

/// A strong dipole on the path: the robust adjustment (Huber/Tukey + GLRT) is at least as good
/// as the magnetometer switched off, and far better than plain least squares (walks; see the
/// README for phone_check, where it is not yet).
#[test]
fn robust_weights_survive_a_strong_dipole() {
    for scenario in [
        Scenario::TorsoWalk,
        Scenario::PhoneCheck,
        Scenario::WristWalk,
    ] {
        let mut mean = [0.0; 3];
        for seed in 1..=5 {
            let mut cfg = SimConfig::new(scenario, seed);
            cfg.strong_dipole = true;
            let s = simulate(&cfg).unwrap();
            let reference = Reference::from_truth(&s.truth);
            for (mode, m) in mean.iter_mut().enumerate() {
                let opts = CalibrationOptions {
                    gravity: s.truth.gravity,
                    use_magnetometer: mode != 1,
                    robust: mode != 2,
                    ..Default::default()
                };
                let r = calibrate(&s.recording, &opts).unwrap();
                *m += evaluate(&r.corrected, &reference, s.truth.gravity)
                    .unwrap()
                    .orientation_rmse_deg
                    / 5.0;
            }
        }
        eprintln!(
            "{}: orientation RMSE robust {:.2}°, magnetometer off {:.2}°, not robust {:.2}°",
            scenario.name(),
            mean[0],
            mean[1],
            mean[2]
        );
        assert!(mean[0] <= mean[1], "{}: {mean:?}", scenario.name());
        assert!(mean[0] * 5.0 < mean[2], "{}: {mean:?}", scenario.name());
    }
}

/// The rest-to-rest magnetic factor: a walk that ends where it started sees the same field at
/// both rests, which fixes the heading the gyro accumulated in between; put down in another
/// field (here 15 % stronger, as next to a magnet) the two rests are not compared at all.
#[test]
fn the_field_of_two_rests_levels_the_heading_where_it_is_the_same_field() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 3)).unwrap();
    let reference = Reference::from_truth(&s.truth);
    let run = |rec: &imu_selfcal::Recording, tolerance: f64| {
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            rest_mag_tolerance: tolerance,
            ..Default::default()
        };
        let r = calibrate(rec, &opts).unwrap();
        let m = evaluate(&r.corrected, &reference, s.truth.gravity).unwrap();
        let n = r.summary.factor_counts.get("rest_mag").copied();
        (m.orientation_rmse_deg, n, r.rest_periods)
    };
    let (with, n_with, rests) = run(&s.recording, 0.01);
    assert_eq!(n_with, Some(1));
    assert_eq!(rests.len(), 2);
    // the same walk, the last rest in a 15 % stronger field: no rest-to-rest factor
    let mut moved = s.recording.clone();
    let last = rests[1].start;
    if let Some(m) = moved.mag.as_mut() {
        m[last..].iter_mut().for_each(|v| *v *= 1.15);
    }
    let (without, n_without, _) = run(&moved, 0.01);
    eprintln!(
        "torso_walk seed 3: orientation RMSE {with:.2}° with the rest-to-rest field, {without:.2}° with the last rest in another field"
    );
    assert_eq!(n_without, None);
    assert!(with < 0.5 * without, "{with:.2}° vs {without:.2}°");
}

/// Held in front of a screen next to a strong dipole, the phone wanders through a field that
/// turns by several degrees a second; the gyro can be bent to follow its direction, but its
/// magnitude changes too, which the GLRT's magnitude test sees without any gyro.
#[test]
fn the_magnitude_test_catches_a_field_that_turns_with_the_motion() {
    let mut cfg = SimConfig::new(Scenario::PhoneCheck, 2);
    cfg.strong_dipole = true;
    let s = simulate(&cfg).unwrap();
    let reference = Reference::from_truth(&s.truth);
    let run = |magnitude_tolerance: f64| {
        let mut opts = CalibrationOptions {
            gravity: s.truth.gravity,
            ..Default::default()
        };
        opts.glrt.magnitude_tolerance = magnitude_tolerance;
        let r = calibrate(&s.recording, &opts).unwrap();
        let m = evaluate(&r.corrected, &reference, s.truth.gravity).unwrap();
        let flagged: f64 = r.disturbed_spans.iter().map(|d| d.t_end - d.t_start).sum();
        (m.orientation_rmse_deg, flagged)
    };
    let (off, flagged_off) = run(10.0); // a 1000 % tolerance: the test never fires
    let (on, flagged_on) = run(CalibrationOptions::default().glrt.magnitude_tolerance);
    eprintln!(
        "phone_check seed 2, strong dipole: orientation RMSE {on:.2}° with the magnitude test ({flagged_on:.1} s flagged), {off:.2}° without ({flagged_off:.1} s)"
    );
    assert!(flagged_on > flagged_off + 5.0);
    assert!(on < 0.3 * off, "{on:.2}° vs {off:.2}°");
}

/// A device lying still in a homogeneous field: the GLRT's tests must not call its field
/// disturbed. The magnetometer noise (0.8 µT on 44 µT, as BROAD's) makes one sample's dip
/// uncertain by ~1°; compared sample to sample, the dip test used to fire in 7 % of the windows.
#[test]
fn a_still_device_in_a_homogeneous_field_is_not_flagged_disturbed() {
    use glam::DVec3;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let (rate, secs) = (100.0, 40.0);
    let n = (rate * secs) as usize;
    let g = 9.81;
    let f = DVec3::new(0.1, -0.2, g).normalize() * g;
    let m = DVec3::new(3.0, 15.0, -41.0);
    let (na, nw, nm) = (
        Normal::new(0.0, 0.02).unwrap(),
        Normal::new(0.0, 0.002).unwrap(),
        Normal::new(0.0, 0.8).unwrap(),
    );
    let mut v3 =
        |d: &Normal<f64>| DVec3::new(d.sample(&mut rng), d.sample(&mut rng), d.sample(&mut rng));
    let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
    let acc: Vec<DVec3> = (0..n).map(|_| f + v3(&na)).collect();
    let gyr: Vec<DVec3> = (0..n)
        .map(|_| DVec3::new(0.004, -0.002, 0.003) + v3(&nw))
        .collect();
    let mag: Vec<DVec3> = (0..n).map(|_| m + v3(&nm)).collect();
    let rec = imu_selfcal::Recording::new(t, acc, gyr, Some(mag)).unwrap();
    let opts = CalibrationOptions {
        gravity: g,
        ..Default::default()
    };
    let r = calibrate(&rec, &opts).unwrap();
    let flagged: f64 = r.disturbed_spans.iter().map(|d| d.t_end - d.t_start).sum();
    // the dip test alone (the χ² test's false alarms, p = 0.001 per window, taken out)
    let mut dip_only = opts.clone();
    dip_only.glrt.p_value = 1e-12;
    dip_only.glrt.magnitude_tolerance = 10.0;
    let r = calibrate(&rec, &dip_only).unwrap();
    let by_dip: f64 = r.disturbed_spans.iter().map(|d| d.t_end - d.t_start).sum();
    eprintln!(
        "still device: {flagged:.1} s of {secs} s flagged disturbed, {by_dip:.1} s by the dip test"
    );
    assert_eq!(by_dip, 0.0);
    // at most the χ² test's own false alarms: a couple of 1-s windows
    assert!(flagged <= 2.0, "{flagged:.1} s flagged");
}

#[test]
fn chord_steps_reach_the_solution_of_full_gauss_newton_steps() {
    // The default options let a trial predicted to converge keep the normal matrix (gradient
    // only); `reuse_normal_matrix = false` accumulates it in every pass. Both must reach the
    // same calibration, well inside its uncertainty, and the default must reuse some.
    for (scenario, seed) in [(Scenario::TorsoWalk, 1), (Scenario::PhoneCheck, 2)] {
        let s = simulate(&SimConfig::new(scenario, seed)).unwrap();
        let base = CalibrationOptions {
            gravity: s.truth.gravity,
            returns_to_start: s.truth.returns_to_start,
            ..Default::default()
        };
        let full = CalibrationOptions {
            reuse_normal_matrix: false,
            ..base.clone()
        };
        let a = calibrate(&s.recording, &base).unwrap();
        let b = calibrate(&s.recording, &full).unwrap();
        assert_eq!(b.summary.gradient_only_passes, 0);
        assert!(
            a.summary.gradient_only_passes > 0,
            "{scenario:?}: no pass reused the normal matrix"
        );
        let mut worst = 0.0f64;
        for (pa, pb) in a
            .calibration
            .parameters
            .iter()
            .zip(&b.calibration.parameters)
        {
            if pb.observable {
                worst = worst.max((pa.value - pb.value).abs() / pb.sigma);
                // the covariance comes from a normal matrix at most one small step old
                assert!(
                    (pa.sigma / pb.sigma - 1.0).abs() < 0.05,
                    "{scenario:?} {}: σ {} vs {}",
                    pa.name,
                    pa.sigma,
                    pb.sigma
                );
            }
        }
        eprintln!(
            "{scenario:?}: largest difference {worst:.2e}σ; passes {} ({} gradient only) vs {}",
            a.summary.passes, a.summary.gradient_only_passes, b.summary.passes
        );
        assert!(
            worst < 0.1,
            "{scenario:?}: parameters differ by {worst:.3}σ"
        );
    }
}

#[test]
fn a_cost_decrease_no_figure_can_show_ends_the_adjustment() {
    // Without the magnetometer the cost is small (rests and windows: about 1), and the relative
    // tolerance (1e-5 of it) asks for decreases of 1e-5. The absolute tolerance (default 1e-3: a
    // last step, as predicted, of at most 0.045 σ) stops sooner; 0 switches it off. The wrist
    // walk, seed 2, took 7 iterations and 17 passes with it off, 5 and 8 with it on.
    let s = simulate(&SimConfig::new(Scenario::WristWalk, 2)).unwrap();
    let on = CalibrationOptions {
        gravity: s.truth.gravity,
        returns_to_start: s.truth.returns_to_start,
        use_magnetometer: false,
        ..Default::default()
    };
    let off = CalibrationOptions {
        absolute_cost_tolerance: 0.0,
        ..on.clone()
    };
    let a = calibrate(&s.recording, &on).unwrap();
    let b = calibrate(&s.recording, &off).unwrap();
    assert!(
        a.summary.iterations < b.summary.iterations && a.summary.passes < b.summary.passes,
        "iterations {} vs {}, passes {} vs {}",
        a.summary.iterations,
        b.summary.iterations,
        a.summary.passes,
        b.summary.passes
    );
    let worst = a
        .calibration
        .parameters
        .iter()
        .zip(&b.calibration.parameters)
        .filter(|(_, pb)| pb.observable)
        .map(|(pa, pb)| (pa.value - pb.value).abs() / pb.sigma)
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "parameters differ by {worst:.3}σ");
    // and it is reported as convergence
    assert_eq!(a.summary.termination.as_str(), "converged (cost)");
}

/// A `minutes`-long walk calibrated with the default stop and with one a million times tighter
/// (relative 1e-12, absolute 1e-9): the largest difference of an observable parameter (in its
/// σ), the RMS error of the observable parameters against the truth (in σ) with each stop, and
/// the passes each took.
fn default_stop_against_a_tight_one(
    scenario: Scenario,
    minutes: f64,
    seed: u64,
) -> (f64, f64, f64, usize, usize) {
    let cfg = SimConfig {
        duration_s: Some(minutes * 60.0 - 2.0 * imu_selfcal::sim::REST_S),
        ..SimConfig::new(scenario, seed)
    };
    let s = simulate(&cfg).unwrap();
    let loose = CalibrationOptions {
        gravity: s.truth.gravity,
        returns_to_start: s.truth.returns_to_start,
        ..Default::default()
    };
    let tight = CalibrationOptions {
        cost_tolerance: 1e-12,
        absolute_cost_tolerance: 1e-9,
        max_iterations: 100,
        ..loose.clone()
    };
    let a = calibrate(&s.recording, &loose).unwrap();
    let b = calibrate(&s.recording, &tight).unwrap();
    let truth = s.truth.model.x;
    let (mut worst, mut za, mut zb, mut n) = (0.0f64, 0.0, 0.0, 0.0);
    for (i, p) in a.calibration.parameters.iter().enumerate() {
        if p.observable {
            let (xa, xb) = (a.calibration.model.x[i], b.calibration.model.x[i]);
            worst = worst.max((xa - xb).abs() / p.sigma);
            za += ((xa - truth[i]) / p.sigma).powi(2);
            zb += ((xb - truth[i]) / p.sigma).powi(2);
            n += 1.0;
        }
    }
    let (rms_a, rms_b) = ((za / n).sqrt(), (zb / n).sqrt());
    eprintln!(
        "{scenario:?} {minutes} min, seed {seed}: largest difference {worst:.4} σ; RMS error \
         against the truth {rms_a:.4} σ (default stop) / {rms_b:.4} σ (tight); passes {} / {}",
        a.summary.passes, b.summary.passes
    );
    (worst, rms_a, rms_b, a.summary.passes, b.summary.passes)
}

/// Where the cost is large (the magnetic factors of a long recording, 6·10⁴ on a 10-min walk),
/// the relative stop (1e-5 of it) decides, and its bound allows a last step of up to
/// √(2·1e-5·cost) ≈ 1.1 σ. What it costs in fact, against a stop a million times tighter: every
/// observable parameter ends within a tenth of its σ of where the tight stop ends (measured:
/// 0.008, 0.015 and 0.049 σ), as accurate against the truth, in fewer passes (22 against 38–53).
#[test]
fn the_relative_stop_ends_near_the_minimum_of_a_long_recording() {
    for (scenario, seed) in [
        (Scenario::TorsoWalk, 1u64),
        (Scenario::WristWalk, 1),
        (Scenario::WristWalk, 2),
    ] {
        let (worst, rms_a, rms_b, passes_a, passes_b) =
            default_stop_against_a_tight_one(scenario, 10.0, seed);
        assert!(worst < 0.1, "{scenario:?} seed {seed}: {worst:.3} σ");
        assert!((rms_a - rms_b).abs() < 0.05, "{rms_a:.3} σ vs {rms_b:.3} σ");
        assert!(passes_a < passes_b, "passes {passes_a} vs {passes_b}");
    }
}

/// The same on a 30-min walk (by hand, about 10 s in release: `cargo test --release --test
/// calibration_sim the_relative_stop -- --ignored --nocapture`; measured 0.023 σ, 22 passes
/// against 44).
#[test]
#[ignore]
fn the_relative_stop_ends_near_the_minimum_of_a_30_min_walk() {
    let (worst, rms_a, rms_b, passes_a, passes_b) =
        default_stop_against_a_tight_one(Scenario::TorsoWalk, 30.0, 1);
    assert!(worst < 0.1, "{worst:.3} σ");
    assert!((rms_a - rms_b).abs() < 0.05, "{rms_a:.3} σ vs {rms_b:.3} σ");
    assert!(passes_a < passes_b, "passes {passes_a} vs {passes_b}");
}

#[test]
fn any_subset_of_blocks_can_be_estimated_even_none() {
    // A stage whose blocks are all held (the magnetometer stage when only the gyro bias is
    // estimated; every stage when nothing is) has no free parameter at all.
    use imu_selfcal::options::EstimateBlocks;
    let s = simulate(&SimConfig::new(Scenario::PhoneCheck, 1)).unwrap();
    let none = EstimateBlocks {
        b_a: false,
        s_a: false,
        n_a: false,
        b_g: false,
        s_g: false,
        n_g: false,
        g_g: false,
        r_g: false,
        d_m: false,
        o_m: false,
    };
    for (label, estimate) in [
        ("nothing", none),
        ("the gyro bias", EstimateBlocks { b_g: true, ..none }),
        (
            "the magnetometer",
            EstimateBlocks {
                d_m: true,
                o_m: true,
                ..none
            },
        ),
    ] {
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            estimate,
            ..Default::default()
        };
        let r =
            calibrate(&s.recording, &opts).unwrap_or_else(|e| panic!("estimating {label}: {e:?}"));
        for (i, p) in r.calibration.parameters.iter().enumerate() {
            let held = match label {
                "nothing" => true,
                "the gyro bias" => !(idx::B_G..idx::B_G + 3).contains(&i),
                _ => i < idx::D_M,
            };
            if held {
                assert_eq!(p.value, 0.0, "estimating {label}: {} moved", p.name);
                assert!(
                    !p.observable,
                    "estimating {label}: {} flagged observable",
                    p.name
                );
            }
        }
        assert_eq!(r.navigation.q.len(), s.recording.len());
    }
}

/// With the earth's field declared (as a geomagnetic model gives it), the heading of a phone
/// that rests beside a computer is reported as `local`, with a warning, while a walk whose
/// rests see the earth's field keeps an absolute heading. Without the declaration both are
/// called absolute (the phone's is 41° off on this seed: its rest field's direction is
/// deflected while its magnitude is the earth's to 1 %).
#[test]
fn a_declared_earth_field_tells_a_deflected_rest_field_from_magnetic_north() {
    use imu_selfcal::options::EarthField;
    let run = |scenario, seed, declare: bool| {
        let s = simulate(&SimConfig::new(scenario, seed)).unwrap();
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            returns_to_start: s.truth.returns_to_start,
            earth_field: declare.then(|| EarthField::from_enu(s.truth.earth_field)),
            ..Default::default()
        };
        calibrate(&s.recording, &opts).unwrap()
    };
    let warned = |r: &imu_selfcal::CalibrationResult| {
        r.summary
            .warnings
            .iter()
            .any(|w| w.code == WarningCode::FieldNotEarth)
    };
    let phone = run(Scenario::PhoneCheck, 2, true);
    let reference = phone.navigation.heading_reference.unwrap();
    eprintln!("phone_check 2: {reference:?}");
    assert_eq!(phone.navigation.heading, "local");
    assert_eq!(reference.is_earth_field, Some(false));
    assert!(warned(&phone));
    let unchecked = run(Scenario::PhoneCheck, 2, false);
    assert_eq!(unchecked.navigation.heading, "absolute");
    assert_eq!(
        unchecked
            .navigation
            .heading_reference
            .unwrap()
            .is_earth_field,
        None
    );
    assert!(!warned(&unchecked));
    let walk = run(Scenario::TorsoWalk, 1, true);
    eprintln!("torso_walk 1: {:?}", walk.navigation.heading_reference);
    assert_eq!(walk.navigation.heading, "absolute");
    assert_eq!(
        walk.navigation.heading_reference.unwrap().is_earth_field,
        Some(true)
    );
    assert!(!warned(&walk));
    // The same walk with the accelerometer's sign inverted (−g at rest): the field's
    // inclination comes out reversed, and the warning says what that suggests.
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 1)).unwrap();
    let mut flipped = s.recording.clone();
    flipped.acc.iter_mut().for_each(|f| *f = -*f);
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        returns_to_start: s.truth.returns_to_start,
        earth_field: Some(EarthField::from_enu(s.truth.earth_field)),
        ..Default::default()
    };
    let r = calibrate(&flipped, &opts).unwrap();
    let w = r
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::FieldNotEarth);
    let msg = &w
        .expect("an inverted accelerometer does not see the earth field")
        .message;
    assert!(
        msg.contains("accelerometer's sign may be inverted"),
        "{msg}"
    );
    assert!(!walk
        .summary
        .warnings
        .iter()
        .any(|w| w.message.contains("sign may be inverted")));
}

/// A declared loop closure outside the recording's time is skipped with a warning that says
/// why (it was clamped to the first or last sample and used); one inside it becomes a CUPT.
#[test]
fn a_loop_closure_outside_the_recording_is_skipped_and_said() {
    use imu_selfcal::options::LoopClosure;
    let s = simulate(&SimConfig::new(Scenario::PhoneCheck, 1)).unwrap();
    let t_end = *s.recording.t.last().unwrap();
    let run = |t_a: f64, t_b: f64| {
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            loop_closures: vec![LoopClosure {
                t_a,
                t_b,
                sigma_m: None,
            }],
            ..Default::default()
        };
        calibrate(&s.recording, &opts).unwrap()
    };
    let skipped = |r: &imu_selfcal::CalibrationResult| {
        r.summary
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::LoopClosureSkipped)
            .map(|w| w.message.clone())
    };
    let cupts = |r: &imu_selfcal::CalibrationResult| {
        r.summary.factor_counts.get("cupt").copied().unwrap_or(0)
    };
    // from the first rest to the last one: used
    let inside = run(2.0, t_end - 2.0);
    assert_eq!(skipped(&inside), None);
    assert_eq!(cupts(&inside), 1);
    // past the end, and before the start: skipped, with the recording's span
    for (t_a, t_b) in [(2.0, t_end + 100.0), (-5.0, t_end - 2.0)] {
        let r = run(t_a, t_b);
        let msg = skipped(&r).expect("a closure outside the recording is skipped");
        assert!(
            msg.contains(&format!("the recording runs from 0.000 s to {t_end:.3} s")),
            "{msg}"
        );
        assert_eq!(cupts(&r), 0, "{msg}");
    }
}

/// Above the solver rate the adjustment works on block means; the field of a block must be
/// the one at the time of its rotation state (the block's first sample). A plain block mean,
/// (B − 1)/2 samples late, put the gyro's g-sensitivity at −6σ to −9σ on wrist walks at 200
/// to 500 Hz, a PRIOR_CONFLICT at 285.7 Hz and a 110° heading (MAG_INCONSISTENT) at 500 Hz
/// (R8). Every observable parameter now lies within 4σ, and the heading within a few degrees.
/// `r0` with another magnetometer, checked (and warned about) as a new recording.
fn with_field(r0: &imu_selfcal::Recording, m: Vec<glam::DVec3>) -> imu_selfcal::Recording {
    imu_selfcal::Recording::new(r0.t.clone(), r0.acc.clone(), r0.gyr.clone(), Some(m)).unwrap()
}

#[test]
fn block_means_keep_the_field_in_step_with_the_gyro() {
    for (rate, seed) in [(285.714, 7u64), (400.0, 6), (500.0, 7)] {
        let mut cfg = SimConfig::new(Scenario::WristWalk, seed);
        cfg.rate_hz = rate;
        let s = simulate(&cfg).unwrap();
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            ..Default::default()
        };
        let r = calibrate(&s.recording, &opts).unwrap();
        let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
        assert!(
            !codes.contains(&&WarningCode::PriorConflict)
                && !codes.contains(&&WarningCode::MagInconsistent),
            "{rate} Hz: {codes:?}"
        );
        for (i, p) in r.calibration.parameters.iter().enumerate() {
            if p.observable {
                let z = (p.value - s.truth.model.x[i]) / p.sigma;
                assert!(z.abs() < 4.0, "{rate} Hz: {} at {z:.1}σ", p.name);
            }
        }
        let reference = Reference::from_truth(&s.truth);
        let fused =
            imu_selfcal::metrics::fused_orientation_rmse(&r.navigation.q, &reference).unwrap();
        assert!(fused.heading_deg < 3.0, "{rate} Hz: heading {fused:?}");
    }
}

/// A magnetometer that disagrees with the gyro everywhere (here a field that turns slowly
/// about the sensor's z axis, 0.3 rad/s, as no earth field does) has nearly all its relative
/// updates rejected by the GLRT and the robust weights; R8 found this (there with swapped axes,
/// now `MAG_AXES`) passing without a word while the heading was 72° off. It is `MAG_REJECTED`:
/// the magnetometer is not calibrated and gives no heading. The same recording with its field
/// right is not, and keeps its heading even when its own warnings (as read from a JSON file)
/// already name a `MAG_REJECTED`.
#[test]
fn a_magnetometer_the_robust_weights_reject_is_named() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 7)).unwrap();
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let codes = |r: &imu_selfcal::CalibrationResult| -> Vec<WarningCode> {
        r.summary.warnings.iter().map(|w| w.code.clone()).collect()
    };
    let mut right = s.recording.clone();
    right.warnings.push(imu_selfcal::Warning {
        code: WarningCode::MagRejected,
        message: "from an earlier run".into(),
        sample: None,
    });
    let r = calibrate(&right, &opts).unwrap();
    assert_eq!(
        codes(&r)
            .iter()
            .filter(|c| **c == WarningCode::MagRejected)
            .count(),
        1,
        "{:?}",
        codes(&r)
    );
    assert_eq!(r.navigation.heading, imu_selfcal::Heading::Absolute);
    assert!(r.calibration.parameters[idx::D_M].estimated);
    let mut turning = s.recording.clone();
    for (m, t) in turning.mag.as_mut().unwrap().iter_mut().zip(&s.recording.t) {
        *m = glam::DQuat::from_rotation_z(0.3 * t) * *m;
    }
    let r = calibrate(&turning, &opts).unwrap();
    let got = codes(&r);
    assert!(got.contains(&WarningCode::MagRejected), "{got:?}");
    // no reading of its axes fits either: it is not said to be swapped
    assert!(!got.contains(&WarningCode::MagAxes), "{got:?}");
    assert_eq!(r.navigation.heading, imu_selfcal::Heading::Relative);
    assert!(r.calibration.parameters[idx::D_M..]
        .iter()
        .all(|p| !p.estimated));
}

/// A magnetometer written with two axes swapped, or with wrong signs, is named (`MAG_AXES`,
/// with the two readings that fit: the gyro cannot tell a reading from its negation) and left
/// out before it bends the other blocks; its data are kept as they are. R8: the swapped walk's
/// heading was 72° off with no warning, and the inverted ones got `PRIOR_CONFLICT` and
/// `FIELD_NOT_EARTH` with the soft iron at −1. R12: a board turned 180° (two signs flipped)
/// was told the one-sign fix, which gives −m.
#[test]
fn a_magnetometer_with_swapped_or_inverted_axes_is_named_and_left_out() {
    type Fault = (&'static str, fn(glam::DVec3) -> glam::DVec3, &'static str);
    let faults: [Fault; 4] = [
        (
            "x and y swapped",
            |m| glam::DVec3::new(m.y, m.x, m.z),
            "(x, y, z) ← (y, x, z) or (−y, −x, −z)",
        ),
        (
            "z inverted",
            |m| glam::DVec3::new(m.x, m.y, -m.z),
            "(x, y, z) ← (x, y, −z) or (−x, −y, z)",
        ),
        (
            "turned 180° about z",
            |m| glam::DVec3::new(-m.x, -m.y, m.z),
            "(x, y, z) ← (x, y, −z) or (−x, −y, z)",
        ),
        (
            "axes cycled",
            |m| glam::DVec3::new(m.y, m.z, m.x),
            "(x, y, z) ← (z, x, y) or (−z, −x, −y)",
        ),
    ];
    for (scenario, seed) in [(Scenario::WristWalk, 1), (Scenario::TorsoWalk, 1)] {
        let s = simulate(&SimConfig::new(scenario, seed)).unwrap();
        let opts = CalibrationOptions {
            gravity: s.truth.gravity,
            ..Default::default()
        };
        let right = calibrate(&s.recording, &opts).unwrap();
        assert!(
            right
                .summary
                .warnings
                .iter()
                .all(|w| w.code != WarningCode::MagAxes),
            "{scenario:?} with its axes right: {:?}",
            right.summary.warnings
        );
        assert_eq!(right.navigation.heading, "absolute");
        for (what, fault, reading) in faults {
            let mut rec = s.recording.clone();
            for m in rec.mag.as_mut().unwrap().iter_mut() {
                *m = fault(*m);
            }
            let r = calibrate(&rec, &opts).unwrap();
            let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
            let w = r
                .summary
                .warnings
                .iter()
                .find(|w| w.code == WarningCode::MagAxes);
            let w = w.unwrap_or_else(|| panic!("{scenario:?}, {what}: {codes:?}"));
            assert!(
                w.message.contains(reading),
                "{scenario:?}, {what}: {}",
                w.message
            );
            // left out: no magnetic heading, the blocks not estimated, nothing bent
            assert_eq!(r.navigation.heading, "relative", "{scenario:?}, {what}");
            assert!(!r.calibration.source.as_ref().unwrap().magnetometer);
            assert!(
                !codes.contains(&&WarningCode::PriorConflict)
                    && !codes.contains(&&WarningCode::MagRejected),
                "{scenario:?}, {what}: {codes:?}"
            );
            assert_eq!(
                r.corrected.mag, rec.mag,
                "{scenario:?}, {what}: the data are kept"
            );
            // the inertial calibration is the 6-DoF one
            let six = calibrate(
                &rec,
                &CalibrationOptions {
                    use_magnetometer: false,
                    ..opts.clone()
                },
            )
            .unwrap();
            assert_eq!(
                r.calibration.model, six.calibration.model,
                "{scenario:?}, {what}"
            );
        }
    }
}

/// `GYRO_BIAS_WANDER` is a trust warning (saved with the calibration, repeated by `apply`): it
/// must mean a wander the noise cannot explain. The simulator's gyro bias is constant, yet the
/// point estimate alone fired on torso 4, phone 1 and wrist 4 of seeds 1–5 (R8: 9 of 30); a
/// bias that drifts by 0.5 °/s over the recording is still named.
#[test]
fn gyro_bias_wander_only_when_the_noise_cannot_explain_it() {
    let wander = |rec: &imu_selfcal::Recording, gravity: f64| -> bool {
        let opts = CalibrationOptions {
            gravity,
            ..Default::default()
        };
        calibrate(rec, &opts)
            .unwrap()
            .summary
            .warnings
            .iter()
            .any(|w| w.code == WarningCode::GyroBiasWander)
    };
    for scenario in [
        Scenario::TorsoWalk,
        Scenario::PhoneCheck,
        Scenario::WristWalk,
    ] {
        for seed in 1..=5 {
            let s = simulate(&SimConfig::new(scenario, seed)).unwrap();
            assert!(
                !wander(&s.recording, s.truth.gravity),
                "{} seed {seed}",
                scenario.name()
            );
        }
    }
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 1)).unwrap();
    let mut drifting = s.recording.clone();
    let span = drifting.duration();
    for (w, t) in drifting.gyr.iter_mut().zip(&s.recording.t) {
        w.x += 0.5f64.to_radians() * t / span;
    }
    assert!(wander(&drifting, s.truth.gravity));
}

/// A magnetometer stuck at one value for the second half of the walk: the hard iron was
/// fitted to the stuck value and the heading was 121° off, with a `FIELD_NOT_EARTH` that
/// called the heading consistent (R8). The stuck stretch is now named (`MAG_STUCK`) and left
/// out, and the heading holds.
#[test]
fn a_stuck_magnetometer_is_named_and_left_out() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 7)).unwrap();
    let r0 = &s.recording;
    let half = r0.len() / 2;
    let mut m = r0.mag.clone().unwrap();
    let held = m[half];
    m[half..].iter_mut().for_each(|v| *v = held);
    let rec = with_field(r0, m);
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let r = calibrate(&rec, &opts).unwrap();
    let w = r
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::MagStuck)
        .expect("named");
    assert_eq!(w.sample, Some(half));
    let reference = Reference::from_truth(&s.truth);
    let fused = imu_selfcal::metrics::fused_orientation_rmse(&r.navigation.q, &reference).unwrap();
    assert!(fused.heading_deg < 3.0, "{fused:?}");
    // The stuck stretch is left out by design: it does not count as updates the robust
    // weights rejected (R10: stuck for 90 %, MAG_REJECTED said the axes might be swapped).
    let mut m = r0.mag.clone().unwrap();
    let from = r0.len() / 10;
    let held = m[from];
    m[from..].iter_mut().for_each(|v| *v = held);
    let rec = with_field(r0, m);
    let r = calibrate(&rec, &opts).unwrap();
    let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
    assert!(
        codes.contains(&&WarningCode::MagStuck) && !codes.contains(&&WarningCode::MagRejected),
        "{codes:?}"
    );
}

/// A declared loop closure between places 5.8 m apart (4.9 s and 12 s into the walk) is far
/// beyond its noise: it is named (`LOOP_CLOSURE_REJECTED`) and the trajectory is not pulled
/// onto it (it was closed there without a word, R8). A true return to the start is applied.
#[test]
fn a_loop_closure_the_motion_contradicts_is_named_and_not_applied() {
    use imu_selfcal::options::LoopClosure;
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 10)).unwrap();
    let base = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let wrong = CalibrationOptions {
        loop_closures: vec![LoopClosure {
            t_a: 4.9,
            t_b: 12.0,
            sigma_m: None,
        }],
        ..base.clone()
    };
    let r = calibrate(&s.recording, &wrong).unwrap();
    assert!(r
        .summary
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::LoopClosureRejected && w.message.contains("12.000 s")));
    // not applied: the navigation does not bring 12 s back to 4.9 s
    let (ka, kb) = (490, 1200);
    let gap = (r.navigation.p[kb] - r.navigation.p[ka]).length();
    assert!(gap > 2.0, "{gap}");
    let home = CalibrationOptions {
        returns_to_start: true,
        ..base
    };
    let r = calibrate(&s.recording, &home).unwrap();
    assert!(!r
        .summary
        .warnings
        .iter()
        .any(|w| w.code.as_str().starts_with("LOOP_")));
    let n = r.navigation.p.len();
    assert!((r.navigation.p[n - 1] - r.navigation.p[0]).length() < 0.5);
}

/// A strong hard iron raises the raw field as milligauss would; once the calibration has
/// removed it, `MAG_MAGNITUDE` says so instead of leaving only the unit hint (R8).
#[test]
fn a_hard_iron_calibrated_away_is_not_left_as_a_unit_doubt() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 3)).unwrap();
    let r0 = &s.recording;
    let m: Vec<glam::DVec3> = r0
        .mag
        .as_ref()
        .unwrap()
        .iter()
        .map(|v| *v + glam::DVec3::new(120.0, 90.0, 40.0))
        .collect();
    let rec = with_field(r0, m);
    assert!(rec
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::MagMagnitude));
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let r = calibrate(&rec, &opts).unwrap();
    let w = r
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::MagMagnitude)
        .expect("kept");
    assert!(
        w.message.contains("it was the sensor's hard iron"),
        "{}",
        w.message
    );
}

/// A 30-min walk that rests only at its ends. Its rests reached 0.4 s into the walk (the rest
/// detector's thresholds came from the quietest 5 % of the recording, which was walking): the
/// walk's turns read as a gyro bias change between the rests (GYRO_BIAS_WANDER, 0.07 °/s) and as
/// a magnetometer that disagrees with the gyro (MAG_INCONSISTENT), so the magnetometer was left
/// uncalibrated and the fused heading was 22° off. Now: no warning but ONE_POSE, heading ≈ 1°.
#[test]
fn a_long_walk_keeps_its_magnetometer_calibrated() {
    let mut cfg = SimConfig::new(Scenario::TorsoWalk, 12);
    cfg.duration_s = Some(1800.0);
    let s = simulate(&cfg).unwrap();
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        ..Default::default()
    };
    let r = calibrate(&s.recording, &opts).unwrap();
    let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
    assert!(
        !codes.contains(&&WarningCode::MagInconsistent)
            && !codes.contains(&&WarningCode::GyroBiasWander),
        "{codes:?}"
    );
    assert!(r.calibration.parameters[idx::O_M].observable);
    let reference = Reference::from_truth(&s.truth);
    let fused = imu_selfcal::metrics::fused_orientation_rmse(&r.navigation.q, &reference).unwrap();
    assert!(fused.heading_deg < 3.0, "{fused:?}");
}

/// The false-flag scan of `MAG_AXES` quoted in src/mag_axes.rs and the README (about 3 min in
/// release: `cargo test --release --test calibration_sim mag_axes_scan -- --ignored
/// --nocapture`): no simulation with its axes right is flagged, and the detections of four
/// faults are printed.
#[test]
#[ignore]
fn mag_axes_scan_no_false_flags_and_the_detections() {
    use glam::DVec3;
    let flagged = |rec: &imu_selfcal::Recording, gravity: f64| {
        calibrate(
            rec,
            &CalibrationOptions {
                gravity,
                ..Default::default()
            },
        )
        .unwrap()
        .summary
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::MagAxes)
    };
    type Fault = fn(DVec3) -> DVec3;
    let faults: [Fault; 4] = [
        |m| DVec3::new(m.y, m.x, m.z),
        |m| DVec3::new(m.x, m.y, -m.z),
        |m| DVec3::new(-m.y, m.x, m.z),
        |m| DVec3::new(m.y, m.z, m.x),
    ];
    // (variant, seeds): 0 plain, 1 strong dipole, 2 at 285.7 Hz, 3 extra rest poses, 4 ten
    // minutes, 5 a 3-°/s gyro bias, 6 at 25 Hz, 7 the magnetometer held for 10 samples
    let plan: [(u8, std::ops::RangeInclusive<u64>); 8] = [
        (0, 1..=50),
        (1, 1..=50),
        (2, 1..=50),
        (3, 1..=50),
        (4, 1..=5),
        (5, 1..=5),
        (6, 1..=5),
        (7, 1..=10),
    ];
    let (mut runs, mut false_flags) = (0, Vec::new());
    for scenario in Scenario::ALL {
        let (mut caught, mut tried) = ([0; 4], 0);
        for (variant, seeds) in plan.iter().cloned() {
            for seed in seeds {
                let mut cfg = SimConfig::new(scenario, seed);
                match variant {
                    1 => cfg.strong_dipole = true,
                    2 => cfg.rate_hz = 285.714,
                    3 => cfg.extra_rest_poses = 3,
                    4 => cfg.duration_s = Some(600.0),
                    6 => cfg.rate_hz = 25.0,
                    _ => {}
                }
                let mut s = simulate(&cfg).unwrap();
                if variant == 5 {
                    for g in s.recording.gyr.iter_mut() {
                        *g += DVec3::new(0.03, -0.05, 0.04);
                    }
                }
                if variant == 7 {
                    let m = s.recording.mag.as_mut().unwrap();
                    for k in 0..m.len() {
                        m[k] = m[k - k % 10];
                    }
                }
                runs += 1;
                if flagged(&s.recording, s.truth.gravity) {
                    false_flags.push(format!("{scenario:?} seed {seed} variant {variant}"));
                }
                if !(variant <= 1 && seed <= 10) {
                    continue;
                }
                tried += 1;
                for (i, fault) in faults.iter().enumerate() {
                    let mut rec = s.recording.clone();
                    for m in rec.mag.as_mut().unwrap().iter_mut() {
                        *m = fault(*m);
                    }
                    caught[i] += usize::from(flagged(&rec, s.truth.gravity));
                }
            }
        }
        println!(
            "{scenario:?}: x/y swapped, z inverted, axes turned 90°, axes cycled found on {caught:?} of {tried}"
        );
    }
    println!("right axes flagged: {} of {runs}", false_flags.len());
    assert!(false_flags.is_empty(), "{false_flags:?}");
}

/// `huber_warmup_iterations` bounds the magnetometer's Huber stage (it was an option that did
/// nothing: the warm-up it once bounded had become that stage). The default is 15 (the limit
/// that stage had), and 0 or more than 1000 is refused with the option's name.
#[test]
fn huber_warmup_iterations_bounds_the_magnetometers_huber_stage() {
    let s = simulate(&SimConfig::new(Scenario::TorsoWalk, 1)).unwrap();
    let run = |n: Option<usize>| {
        let mut opts = CalibrationOptions {
            gravity: s.truth.gravity,
            returns_to_start: s.truth.returns_to_start,
            ..Default::default()
        };
        if let Some(n) = n {
            opts.huber_warmup_iterations = n;
        }
        calibrate(&s.recording, &opts)
    };
    let default = run(None).unwrap();
    let fifteen = run(Some(15)).unwrap();
    let one = run(Some(1)).unwrap();
    assert_eq!(default.calibration.model, fifteen.calibration.model);
    assert_eq!(default.summary.iterations, fifteen.summary.iterations);
    assert_ne!(one.calibration.model, default.calibration.model);
    assert_ne!(one.summary.iterations, default.summary.iterations);
    for bad in [0, 1001] {
        let e = run(Some(bad)).unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidOptions);
        assert!(
            e.message.contains("huber_warmup_iterations"),
            "{}",
            e.message
        );
    }
}

/// A simulation's recording calibrated with the simulation's gravity and loop closure (default
/// options otherwise), and its metrics against the truth.
fn calibrate_scored(
    s: &imu_selfcal::sim::Simulation,
) -> (
    imu_selfcal::CalibrationResult,
    imu_selfcal::metrics::Metrics,
) {
    let opts = CalibrationOptions {
        gravity: s.truth.gravity,
        returns_to_start: s.truth.returns_to_start,
        ..Default::default()
    };
    let r = calibrate(&s.recording, &opts).unwrap();
    let m = evaluate(
        &r.corrected,
        &Reference::from_truth(&s.truth),
        s.truth.gravity,
    )
    .unwrap();
    (r, m)
}

/// A 5-min phone check (two rests on the desk, five minutes in the hand between them),
/// calibrated as [`calibrate_scored`] does, and its metrics.
fn long_phone_check(
    seed: u64,
) -> (
    imu_selfcal::CalibrationResult,
    imu_selfcal::metrics::Metrics,
) {
    let mut cfg = SimConfig::new(Scenario::PhoneCheck, seed);
    cfg.duration_s = Some(300.0);
    calibrate_scored(&simulate(&cfg).unwrap())
}

/// The magnetometer's consistency test compares the gyro found with it and without it. On
/// 5-min phone checks (two rests on the desk, five minutes in the hand between them) the
/// inertial-only solve can stop in a local minimum: these three seeds failed the test against
/// it and fell back on it, with orientation errors of 92°, 81° and 95° over the recording. The
/// inertial solve is now re-run from the full solution when that fits its factors better.
#[test]
fn a_local_minimum_of_the_inertial_solve_is_not_the_consistency_tests_reference() {
    for seed in [4u64, 9, 13] {
        let (r, m) = long_phone_check(seed);
        let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
        eprintln!(
            "seed {seed}: orientation {:.2}° {codes:?}",
            m.orientation_rmse_deg
        );
        assert!(
            m.orientation_rmse_deg < 5.0,
            "seed {seed}: {:.1}° {codes:?}",
            m.orientation_rmse_deg
        );
    }
}

/// A 5-min phone check whose two rests are in one pose: the gyro bias and its g-sensitivity
/// along gravity cancel at the rests, and seed 16's are each off (within 2.4σ), so the
/// orientation drifts while the phone is held up, 14° of error with no warning but `ONE_POSE`.
/// Its covariance carried through the motion says so (`ORIENTATION_DRIFT`); seed 1's, whose
/// calibration is sound, does not. Either way the stated drift bounds the actual error.
#[test]
fn a_poorly_determined_gyro_says_how_far_the_orientation_may_drift() {
    for (seed, warns) in [(16u64, true), (1, false)] {
        let (r, m) = long_phone_check(seed);
        let drift = r.summary.orientation_drift_deg.unwrap();
        let warned = r
            .summary
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::OrientationDrift);
        eprintln!(
            "seed {seed}: orientation {:.2}°, drift ±{drift:.1}° {:?}",
            m.orientation_rmse_deg,
            warned.map(|w| &w.message)
        );
        assert_eq!(warned.is_some(), warns, "seed {seed}: drift {drift:.1}°");
        assert!(
            m.orientation_rmse_deg < 3.0 * drift,
            "seed {seed}: {:.1}° against ±{drift:.1}°",
            m.orientation_rmse_deg
        );
        if let Some(w) = warned {
            assert!(
                w.message.contains(&format!("±{drift:.0}°")),
                "{}",
                w.message
            );
        }
    }
}

/// Long phone check seed 5 passes so close to the desk's magnets that the GLRT excludes 84 % of
/// its samples, and the robust weights down-weight enough of the rest to pass 85 %
/// (`MAG_REJECTED`). The updates left are those that fit whatever gyro the solver found: fitted
/// to them, its g-sensitivity came out 7σ off, with a stated drift of ±3.4° and an actual error
/// of 102°. A magnetometer rejected so says nothing on the gyro now: the inertial-only solution
/// is kept, and its drift, ±75°, says how little the two rests in one pose determine. Nor does it
/// give the heading.
#[test]
fn a_magnetometer_rejected_almost_everywhere_says_nothing_on_the_gyro() {
    let (r, m) = long_phone_check(5);
    let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
    let drift = r.summary.orientation_drift_deg.unwrap();
    eprintln!(
        "seed 5: orientation {:.2}°, drift ±{drift:.1}° {codes:?}",
        m.orientation_rmse_deg
    );
    assert!(codes.contains(&&WarningCode::MagRejected), "{codes:?}");
    assert!(codes.contains(&&WarningCode::OrientationDrift), "{codes:?}");
    // the stated drift is of the error's order (it was ±3.4° against 102°)
    assert!(
        drift > 0.5 * m.orientation_rmse_deg,
        "{:.1}° against ±{drift:.1}°",
        m.orientation_rmse_deg
    );
    // the magnetometer keeps its prior and is reported as not estimated
    for p in &r.calibration.parameters[idx::D_M..] {
        assert!(!p.estimated, "{} estimated", p.name);
    }
    let w = r
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::MagRejected)
        .unwrap();
    assert!(
        w.message.contains("inertial sensors alone"),
        "{}",
        w.message
    );
    // and it gives no heading
    assert_eq!(r.navigation.heading, imu_selfcal::Heading::Relative);
    assert!(r.navigation.heading_reference.is_none());
}

/// A warming accelerometer: its bias drifts by (1, −0.5, 0.3) × 0.002 m/s² per second, 0.16 m/s²
/// over the walk. The constant-bias model cannot follow it, and the zero-velocity factors between
/// the rests bent the gyro to absorb it: 11.6° and 6.0° of orientation error, 87 and 38 m of
/// position after 10 s. The change between the rests (along gravity) now widens them.
#[test]
fn a_drifting_accelerometer_bias_widens_the_window_factors() {
    for (scenario, seed) in [(Scenario::WristWalk, 1u64), (Scenario::TorsoWalk, 3)] {
        let mut s = simulate(&SimConfig::new(scenario, seed)).unwrap();
        let t0 = s.recording.t[0];
        let drift = glam::DVec3::new(1.0, -0.5, 0.3) * 0.002;
        for (a, t) in s.recording.acc.iter_mut().zip(&s.recording.t) {
            *a += drift * (t - t0);
        }
        let (r, m) = calibrate_scored(&s);
        let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
        let name = scenario.name();
        eprintln!(
            "{name} seed {seed}: orientation {:.2}°, position {:.1} m, {codes:?}",
            m.orientation_rmse_deg, m.position_10s_m
        );
        assert!(
            codes.contains(&&WarningCode::AccBiasWander),
            "{name}: {codes:?}"
        );
        assert!(
            m.orientation_rmse_deg < 2.0,
            "{name}: {:.1}°",
            m.orientation_rmse_deg
        );
        assert!(m.position_10s_m < 10.0, "{name}: {:.1} m", m.position_10s_m);
    }
}

/// Spikes on the magnetometer: every 50th sample (2 %) 200 µT off. The relative updates that pair
/// with them pulled the magnetometer's calibration along in its Huber stage, the rest noise
/// estimate took them in and the GLRT failed every window: every relative update ended
/// down-weighted (`MAG_REJECTED`) and the fused heading was 143° off. The spikes are now found
/// before the adjustment and left out (`MAG_SPIKES`). With one sample in ten spiked, no rest was
/// quiet enough for the heading reference (46°) until the samples left out stopped counting.
#[test]
fn magnetometer_spikes_are_left_out() {
    let s0 = simulate(&SimConfig::new(Scenario::TorsoWalk, 1)).unwrap();
    for every in [50, 10] {
        let mut m = s0.recording.mag.clone().unwrap();
        let mut spiked = Vec::new();
        for k in (37..m.len()).step_by(every) {
            m[k] += glam::DVec3::new(200.0, -120.0, 80.0);
            spiked.push(k);
        }
        let rec = imu_selfcal::Recording::new(
            s0.recording.t.clone(),
            s0.recording.acc.clone(),
            s0.recording.gyr.clone(),
            Some(m),
        )
        .unwrap();
        let w = rec
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::MagSpikes)
            .expect("MAG_SPIKES");
        assert_eq!(w.sample, Some(spiked[0]), "{}", w.message);
        assert!(
            w.message.contains(&format!(" {} samples", spiked.len())),
            "{}",
            w.message
        );
        let opts = CalibrationOptions {
            gravity: s0.truth.gravity,
            returns_to_start: s0.truth.returns_to_start,
            ..Default::default()
        };
        let r = calibrate(&rec, &opts).unwrap();
        let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
        let reference = Reference::from_truth(&s0.truth);
        let fused =
            imu_selfcal::metrics::fused_orientation_rmse(&r.navigation.q, &reference).unwrap();
        eprintln!("one in {every}: fused {:.2}° {codes:?}", fused.total_deg);
        assert!(
            !codes.contains(&&WarningCode::MagRejected),
            "{every}: {codes:?}"
        );
        assert!(
            fused.total_deg < 3.0,
            "{every}: fused {:.1}°",
            fused.total_deg
        );
    }
}

/// Rests in several poses with the accelerometer's scale and non-orthogonality held (only its
/// biases estimated, as when a prior calibration is kept): the model cannot fit every pose, and
/// `‖f̄‖ − g` differs between poses by 0.1–0.2 m/s². That is not a drift: the change is only
/// measured between rests in the same pose (R14 found `ACC_BIAS_WANDER` on 9 of 9 such
/// recordings, with the window factors widened and the orientation worse).
#[test]
fn rests_in_other_poses_are_no_accelerometer_bias_change() {
    for seed in [1u64, 2, 3] {
        let mut cfg = SimConfig::new(Scenario::TorsoWalk, seed);
        cfg.extra_rest_poses = 4;
        let s = simulate(&cfg).unwrap();
        let mut opts = CalibrationOptions {
            gravity: s.truth.gravity,
            ..Default::default()
        };
        opts.estimate.s_a = false;
        opts.estimate.n_a = false;
        let r = calibrate(&s.recording, &opts).unwrap();
        let codes: Vec<&WarningCode> = r.summary.warnings.iter().map(|w| &w.code).collect();
        assert!(
            !codes.contains(&&WarningCode::AccBiasWander),
            "seed {seed}: {codes:?}"
        );
    }
}
