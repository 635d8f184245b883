//! Accuracy report (DESIGN §8): raw signals, the trivial baseline and the calibration, scored
//! against the simulation truth (three scenarios × seeds 1–5) and the optical reference of the
//! three BROAD recordings. Prints one table per recording and writes `bench/accuracy.json`.
//!
//! For the simulations a fourth method, `true_calibration` (column "true cal."), applies the
//! simulation's true 42 parameters to its recording: the floor any calibration could reach,
//! what is left being sensor noise (and, for position, its integration). The row
//! "integrated-acc position @ 10 s" is the other floor: the position error of the accelerometer
//! alone, integrated with the reference orientation (a perfect gyro). The row below it removes the
//! one constant accelerometer bias that minimises that figure, fitted to the reference (an
//! oracle): what no calibration with a constant accelerometer bias can beat, even with a perfect
//! gyro; on the calibrated column, how much of the error a better bias alone could remove.
//!
//! Run: `cargo run --release --bin bench_accuracy`. The BROAD files are looked for in
//! `$IMU_SELFCAL_BROAD_DIR`, else `<crate>/../shared/data/broad`; without them that part is
//! skipped with a note. Everything runs locally; nothing is sent anywhere.
//!
//! Choices: the simulation passes its own local gravity, its `returns_to_start` flag and its
//! place's earth field (`earth_field`) to the calibration (a user would declare all three, the
//! last from a geomagnetic model); the BROAD recordings (TU Berlin) use the local gravity of
//! Berlin, [`BROAD_GRAVITY`], for the baseline, the calibration and the scoring, and declare no
//! earth field.
//!
//! An extra section runs each scenario again with three extra rest poses before it
//! (`SimConfig::extra_rest_poses`: the device put down on other faces for 5 s each, 28 s in
//! all) and scores only the scenario part (from `Truth::scenario_start_s`). It is not one of
//! DESIGN §9's scenarios: it measures what the `ONE_POSE` advice is worth.
//!
//! The fused-orientation rows compare the calibrated navigation with the reference as BROAD
//! does, without aligning headings. BROAD's reference is in a magnetic-north ENU frame (its own
//! example code starts the filters from the magnetometer), and `Reference::from_truth` turns
//! the simulation's truth into one, so an `absolute` heading is comparable. A `local` heading
//! (phone_check: the desk's field is deflected) is referred to the local field's direction:
//! its fused heading error is that deflection. The heading modes are printed under each table
//! and stored in the JSON.

use imu_selfcal::calibration::{apply, Calibration};
use imu_selfcal::metrics::{
    evaluate, fused_orientation_rmse, improvement_pct, trivial_baseline, Metrics,
    OrientationErrors, Reference, VELOCITY_HALF_WINDOW_S, WINDOW_S, WINDOW_STEP_S,
};
use imu_selfcal::{calibrate, import, sim, CalibrationOptions, Recording, N_PARAMS};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Local gravity in Berlin (m/s²): the WGS-84 normal gravity at 52.5° N, about 35 m above sea
/// level (`geomag::normal_gravity`, whose test checks this value). Using standard gravity
/// instead would leave 0.006 m/s² of vertical error, 0.3 m of position after 10 s.
const BROAD_GRAVITY: f64 = 9.8128;
const SEEDS: std::ops::RangeInclusive<u64> = 1..=5;
/// Methods, in column order; `true_calibration` only for simulations (empty for BROAD).
const METHODS: [&str; 4] = ["raw", "trivial", "calibrated", "true_calibration"];
/// Index of `true_calibration` in [`METHODS`].
const TRUE_CAL: usize = 3;

/// The outcome of one method on one recording.
#[derive(Default, Clone)]
struct Outcome {
    metrics: Option<Metrics>,
    fused: Option<OrientationErrors>,
    time_ms: Option<f64>,
    /// Wall time of `evaluate` (ms), measured on the raw signals.
    eval_ms: Option<f64>,
    /// The calibrated navigation's heading mode (`absolute` / `local` / `relative`): the fused heading
    /// error is only meaningful when it matches the reference's heading frame.
    heading: Option<String>,
    error: Option<String>,
}

/// Score raw, baseline and calibrated signals of one recording, and, given the simulation's
/// truth, the recording corrected with the true parameters (else that outcome stays empty).
fn run_methods(
    rec: &Recording,
    reference: &Reference,
    gravity: f64,
    opts: &CalibrationOptions,
    truth: Option<&sim::Truth>,
) -> [Outcome; 4] {
    let score = |signals: &Recording| match evaluate(signals, reference, gravity) {
        Ok(m) => Outcome {
            metrics: Some(m),
            ..Outcome::default()
        },
        Err(e) => Outcome {
            error: Some(e.to_string()),
            ..Outcome::default()
        },
    };
    let started = Instant::now();
    let mut raw = score(rec);
    // Cost of one `evaluate` (all metrics of one method), reported in the JSON.
    raw.eval_ms = Some(started.elapsed().as_secs_f64() * 1e3);
    let baseline = trivial_baseline(rec, gravity);
    let mut trivial = score(&baseline);
    if let Some(w) = baseline
        .warnings
        .iter()
        .find(|w| w.code == imu_selfcal::WarningCode::NoRest)
    {
        trivial.error = Some(format!("{}: {}", w.code, w.message));
    }
    let started = Instant::now();
    let result = calibrate(rec, opts);
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    let calibrated = match result {
        Ok(res) => {
            let mut o = score(&res.corrected);
            o.time_ms = Some(elapsed_ms);
            o.heading = Some(res.navigation.heading.to_string());
            match fused_orientation_rmse(&res.navigation.q, reference) {
                Ok(f) => o.fused = Some(f),
                Err(e) => {
                    let msg = format!("fused orientation: {e}");
                    o.error = Some(match o.error {
                        Some(prev) => format!("{prev}; {msg}"),
                        None => msg,
                    });
                }
            }
            o
        }
        Err(e) => Outcome {
            error: Some(e.to_string()),
            ..Outcome::default()
        },
    };
    let true_cal = truth.map_or_else(Outcome::default, |truth| {
        let cal = true_calibration(truth, rec.has_mag(), gravity);
        match apply(rec, &cal) {
            Ok(corrected) => score(&corrected),
            Err(e) => Outcome {
                error: Some(e.to_string()),
                ..Outcome::default()
            },
        }
    });
    [raw, trivial, calibrated, true_cal]
}

/// The simulation's true parameters as a [`Calibration`] (the hard iron in µT, as in the
/// truth); sigmas and priors are zero, nothing is flagged estimated: only `apply` reads it.
fn true_calibration(truth: &sim::Truth, has_mag: bool, gravity: f64) -> Calibration {
    let mag_reference_ut = if has_mag {
        truth.earth_field.length()
    } else {
        0.0
    };
    Calibration::new(
        truth.model,
        [0.0; N_PARAMS],
        [0.0; N_PARAMS],
        [false; N_PARAMS],
        gravity,
        mag_reference_ut,
        truth.noise,
    )
}

/// One row of a table: a label and how to read the figure from an outcome.
struct Row {
    label: &'static str,
    get: fn(&Outcome) -> Option<f64>,
    sim_only: bool,
    /// Improvement % is meaningful (an error figure with a raw value).
    improves: bool,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn rows() -> Vec<Row> {
    vec![
        Row {
            label: "acceleration RMSE (m/s²)",
            get: |o| o.metrics.and_then(|m| m.acc_rmse_mps2).and_then(finite),
            sim_only: true,
            improves: true,
        },
        Row {
            label: "angular-rate RMSE (deg/s)",
            get: |o| o.metrics.and_then(|m| m.gyr_rmse_dps).and_then(finite),
            sim_only: true,
            improves: true,
        },
        Row {
            label: "orientation RMSE (deg)",
            get: |o| o.metrics.and_then(|m| finite(m.orientation_rmse_deg)),
            sim_only: false,
            improves: true,
        },
        Row {
            label: "velocity @ 10 s (m/s)",
            get: |o| o.metrics.and_then(|m| finite(m.velocity_10s_mps)),
            sim_only: false,
            improves: true,
        },
        Row {
            label: "position @ 10 s (m)",
            get: |o| o.metrics.and_then(|m| finite(m.position_10s_m)),
            sim_only: false,
            improves: true,
        },
        Row {
            label: "integrated acceleration @ 10 s (m/s)",
            get: |o| o.metrics.and_then(|m| finite(m.integrated_acc_10s_mps)),
            sim_only: false,
            improves: true,
        },
        Row {
            label: "integrated-acc position @ 10 s (m)",
            get: |o| {
                o.metrics
                    .and_then(|m| finite(m.integrated_acc_position_10s_m))
            },
            sim_only: false,
            improves: true,
        },
        Row {
            label: "  … with the best constant bias (oracle, m)",
            get: |o| {
                o.metrics
                    .and_then(|m| finite(m.integrated_acc_position_10s_best_bias_m))
            },
            sim_only: false,
            improves: true,
        },
        Row {
            label: "10-s windows scored",
            get: |o| o.metrics.map(|m| m.windows as f64),
            sim_only: false,
            improves: false,
        },
        Row {
            label: "fused orientation total (deg)",
            get: |o| o.fused.map(|f| f.total_deg),
            sim_only: false,
            improves: false,
        },
        Row {
            label: "fused orientation heading (deg)",
            get: |o| o.fused.map(|f| f.heading_deg),
            sim_only: false,
            improves: false,
        },
        Row {
            label: "fused orientation inclination (deg)",
            get: |o| o.fused.map(|f| f.inclination_deg),
            sim_only: false,
            improves: false,
        },
        Row {
            label: "calibration time (ms, native release)",
            get: |o| o.time_ms,
            sim_only: false,
            improves: false,
        },
    ]
}

/// Four significant figures, or "—".
fn fmt(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(x) if x.abs() >= 1000.0 => format!("{x:.0}"),
        Some(x) if x.abs() >= 100.0 => format!("{x:.1}"),
        Some(x) if x.abs() >= 10.0 => format!("{x:.2}"),
        Some(x) if x.abs() >= 1.0 => format!("{x:.3}"),
        Some(x) => format!("{x:.4}"),
    }
}

fn mean(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = values.flatten().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Print one block: `cases[i][method]` are averaged over `i` (one case for a BROAD file).
/// The improvement % is calibrated vs raw; "true cal." is "—" where there is no truth.
fn print_block(title: &str, cases: &[[Outcome; 4]], sim: bool) {
    const W0: usize = 38;
    const W: usize = 11;
    println!("\n{title}");
    println!(
        "{:<W0$} {:>W$} {:>W$} {:>W$} {:>W$} {:>W$}",
        "metric", "raw", "trivial", "calibrated", "true cal.", "improv. %"
    );
    println!("{}", "-".repeat(W0 + 5 * (W + 1)));
    for row in rows() {
        if row.sim_only && !sim {
            continue;
        }
        let col = |m: usize| mean(cases.iter().map(|c| (row.get)(&c[m])));
        let (raw, triv, cal, truth) = (col(0), col(1), col(2), col(TRUE_CAL));
        let imp = match (row.improves, raw, cal) {
            (true, Some(b), Some(a)) => finite(improvement_pct(b, a)),
            _ => None,
        };
        let imp = match imp {
            Some(x) => format!("{x:.1}"),
            None => "—".into(),
        };
        println!(
            "{:<W0$} {:>W$} {:>W$} {:>W$} {:>W$} {:>W$}",
            row.label,
            fmt(raw),
            fmt(triv),
            fmt(cal),
            fmt(truth),
            imp
        );
    }
    let mut modes: std::collections::BTreeMap<&str, usize> = Default::default();
    for c in cases {
        if let Some(h) = c[2].heading.as_deref() {
            *modes.entry(h).or_default() += 1;
        }
    }
    if !modes.is_empty() {
        let list: Vec<String> = modes.iter().map(|(h, k)| format!("{h} × {k}")).collect();
        println!("  calibrated navigation heading: {}", list.join(", "));
    }
    if let Some(ms) = mean(cases.iter().map(|c| c[0].eval_ms)) {
        println!("  evaluate (all metrics of one method): {ms:.1} ms");
    }
    for (m, name) in METHODS.iter().enumerate() {
        let failed: Vec<&str> = cases.iter().filter_map(|c| c[m].error.as_deref()).collect();
        if let Some(first) = failed.first() {
            println!(
                "  note: {name} had {} problem(s) in {} case(s); first: {first}",
                failed.len(),
                cases.len()
            );
        }
    }
}

fn metrics_json(o: &Outcome) -> Value {
    let m = o.metrics;
    json!({
        "acc_rmse_mps2": m.and_then(|m| m.acc_rmse_mps2),
        "gyr_rmse_dps": m.and_then(|m| m.gyr_rmse_dps),
        "orientation_rmse_deg": m.map(|m| m.orientation_rmse_deg),
        "velocity_10s_mps": m.map(|m| m.velocity_10s_mps),
        "position_10s_m": m.map(|m| m.position_10s_m),
        "integrated_acc_10s_mps": m.map(|m| m.integrated_acc_10s_mps),
        "integrated_acc_position_10s_m": m.map(|m| m.integrated_acc_position_10s_m),
        "integrated_acc_position_10s_best_bias_m": m.map(|m| m.integrated_acc_position_10s_best_bias_m),
        "best_constant_acc_bias_mps2": m.and_then(|m| m.best_constant_acc_bias_mps2).map(|b| [b.x, b.y, b.z]),
        "windows": m.map(|m| m.windows),
        "fused_orientation": o.fused.map(|f| json!({
            "total_deg": f.total_deg,
            "heading_deg": f.heading_deg,
            "inclination_deg": f.inclination_deg,
        })),
        "calibration_time_ms": o.time_ms,
        "evaluate_time_ms": o.eval_ms,
        "navigation_heading": o.heading,
        "error": o.error,
    })
}

fn merge(mut a: Value, b: Value) -> Value {
    if let (Some(a), Value::Object(b)) = (a.as_object_mut(), b) {
        a.extend(b);
    }
    a
}

fn broad_dir() -> PathBuf {
    match std::env::var_os("IMU_SELFCAL_BROAD_DIR").filter(|d| !d.is_empty()) {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/broad"),
    }
}

/// Load a BROAD trial: `<stem>.imu.csv` through the generic CSV importer, `<stem>.ref.csv`.
fn load_broad(dir: &Path, stem: &str) -> Result<(Recording, Reference), String> {
    let imu_name = format!("{stem}.imu.csv");
    let ref_name = format!("{stem}.ref.csv");
    let read =
        |name: &str| std::fs::read_to_string(dir.join(name)).map_err(|e| format!("{name}: {e}"));
    let imported =
        import::read_generic_csv(&read(&imu_name)?, &imu_name, None).map_err(|e| e.to_string())?;
    let reference = Reference::from_csv(&read(&ref_name)?, &ref_name).map_err(|e| e.to_string())?;
    Ok((imported.recording, reference))
}

/// What a user would declare for a simulated recording: its local gravity, its return to the
/// start, and its place's earth field (see the module docs).
fn sim_options(truth: &sim::Truth) -> CalibrationOptions {
    CalibrationOptions {
        gravity: truth.gravity,
        returns_to_start: truth.returns_to_start,
        earth_field: Some(imu_selfcal::options::EarthField::from_enu(
            truth.earth_field,
        )),
        ..CalibrationOptions::default()
    }
}

/// The samples of `rec` from `k0` on (warnings dropped).
fn tail_recording(rec: &Recording, k0: usize) -> Result<Recording, String> {
    Recording::new(
        rec.t[k0..].to_vec(),
        rec.acc[k0..].to_vec(),
        rec.gyr[k0..].to_vec(),
        rec.mag.as_ref().map(|m| m[k0..].to_vec()),
    )
    .map_err(|e| e.to_string())
}

/// The reference from sample `k0` on.
fn tail_reference(r: &Reference, k0: usize) -> Reference {
    let tail = |v: &Option<Vec<glam::DVec3>>| v.as_ref().map(|v| v[k0..].to_vec());
    Reference {
        t: r.t[k0..].to_vec(),
        q: r.q[k0..].to_vec(),
        p: r.p[k0..].to_vec(),
        v: tail(&r.v),
        movement: r.movement[k0..].to_vec(),
        specific_force: tail(&r.specific_force),
        angular_rate: tail(&r.angular_rate),
        score_all_samples: r.score_all_samples,
    }
}

/// Orientation raw / calibrated (deg), position @ 10 s raw / calibrated (m), fused total (deg).
type PosedFigures = (f64, f64, f64, f64, f64);

/// Each scenario with three extra rest poses before it, scored on the scenario part only.
fn extra_poses_section(results: &mut Vec<Value>) {
    const POSES: usize = 3;
    println!(
        "
with {POSES} extra rest poses before the scenario (not DESIGN §9's scenarios; the device rests 5 s on {POSES} other faces first; scored on the scenario part only), mean over seeds {}–{}",
        SEEDS.start(),
        SEEDS.end()
    );
    println!(
        "{:<12} {:>24} {:>27} {:>13} {:>10}",
        "scenario",
        "orientation raw → cal.",
        "position @ 10 s raw → cal.",
        "fused total",
        "ONE_POSE"
    );
    for scenario in sim::Scenario::ALL {
        let mut rows: Vec<PosedFigures> = Vec::new();
        let mut advised = 0usize;
        for seed in SEEDS {
            let cfg = sim::SimConfig {
                extra_rest_poses: POSES,
                ..sim::SimConfig::new(scenario, seed)
            };
            let run = || -> Result<(PosedFigures, bool), String> {
                let s = sim::simulate(&cfg).map_err(|e| e.to_string())?;
                let res =
                    calibrate(&s.recording, &sim_options(&s.truth)).map_err(|e| e.to_string())?;
                let k0 = s
                    .truth
                    .t
                    .iter()
                    .position(|&t| t >= s.truth.scenario_start_s)
                    .unwrap_or(0);
                let reference = tail_reference(&Reference::from_truth(&s.truth), k0);
                let g = s.truth.gravity;
                let raw = evaluate(&tail_recording(&s.recording, k0)?, &reference, g)
                    .map_err(|e| e.to_string())?;
                let cal = evaluate(&tail_recording(&res.corrected, k0)?, &reference, g)
                    .map_err(|e| e.to_string())?;
                let fused = fused_orientation_rmse(&res.navigation.q[k0..], &reference)
                    .map_err(|e| e.to_string())?;
                let one_pose = res
                    .summary
                    .warnings
                    .iter()
                    .any(|w| w.code == imu_selfcal::WarningCode::OnePose);
                Ok((
                    (
                        raw.orientation_rmse_deg,
                        cal.orientation_rmse_deg,
                        raw.position_10s_m,
                        cal.position_10s_m,
                        fused.total_deg,
                    ),
                    one_pose,
                ))
            };
            match run() {
                Ok((r, one_pose)) => {
                    results.push(json!({
                        "recording": format!("{}/seed{seed}/extra_rest_poses{POSES}", scenario.name()),
                        "kind": "simulation_extra_rest_poses",
                        "scenario": scenario.name(),
                        "seed": seed,
                        "extra_rest_poses": POSES,
                        "orientation_rmse_deg": {"raw": r.0, "calibrated": r.1},
                        "position_10s_m": {"raw": r.2, "calibrated": r.3},
                        "fused_orientation_total_deg": r.4,
                        "one_pose_warning": one_pose,
                    }));
                    advised += usize::from(one_pose);
                    rows.push(r);
                }
                Err(e) => println!("{} seed {seed}: {e}", scenario.name()),
            }
        }
        if rows.is_empty() {
            continue;
        }
        let m = |f: fn(&PosedFigures) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
        let (o0, o1, p0, p1, fu) = (m(|r| r.0), m(|r| r.1), m(|r| r.2), m(|r| r.3), m(|r| r.4));
        println!(
            "{:<12} {:>24} {:>27} {:>12.2}° {:>7} of {}",
            scenario.name(),
            format!("{o0:.2}° → {o1:.3}° ({:.1} %)", improvement_pct(o0, o1)),
            format!("{p0:.2} → {p1:.3} m ({:.1} %)", improvement_pct(p0, p1)),
            fu,
            advised,
            rows.len()
        );
    }
}

fn main() {
    let mut results: Vec<Value> = Vec::new();
    let mut means: Vec<Value> = Vec::new();
    println!(
        "imu-selfcal accuracy report (DESIGN §8): windows of {WINDOW_S} s every {WINDOW_STEP_S} s; \
         improvement % = calibrated vs raw; — = not available"
    );

    for scenario in sim::Scenario::ALL {
        let mut cases: Vec<[Outcome; 4]> = Vec::new();
        for seed in SEEDS {
            let cfg = sim::SimConfig::new(scenario, seed);
            let s = match sim::simulate(&cfg) {
                Ok(s) => s,
                Err(e) => {
                    println!("\n{} seed {seed}: simulation failed: {e}", scenario.name());
                    continue;
                }
            };
            let reference = Reference::from_truth(&s.truth);
            let gravity = s.truth.gravity;
            let opts = sim_options(&s.truth);
            let outcomes = run_methods(&s.recording, &reference, gravity, &opts, Some(&s.truth));
            for (m, o) in outcomes.iter().enumerate() {
                results.push(merge(
                    json!({
                        "recording": format!("{}/seed{seed}", scenario.name()),
                        "kind": "simulation",
                        "scenario": scenario.name(),
                        "seed": seed,
                        "method": METHODS[m],
                        "gravity_mps2": gravity,
                        "samples": s.recording.t.len(),
                    }),
                    metrics_json(o),
                ));
            }
            cases.push(outcomes);
        }
        if cases.is_empty() {
            continue;
        }
        for (m, name) in METHODS.iter().enumerate() {
            let avg = |f: fn(&Metrics) -> Option<f64>| {
                mean(
                    cases
                        .iter()
                        .map(|c| c[m].metrics.as_ref().and_then(f).and_then(finite)),
                )
            };
            let fused = |f: fn(&OrientationErrors) -> f64| {
                mean(cases.iter().map(|c| c[m].fused.as_ref().map(f)))
            };
            means.push(json!({
                "recording": scenario.name(),
                "kind": "simulation_mean",
                "scenario": scenario.name(),
                "method": name,
                "seeds_scored": cases.iter().filter(|c| c[m].metrics.is_some()).count(),
                "acc_rmse_mps2": avg(|m| m.acc_rmse_mps2),
                "gyr_rmse_dps": avg(|m| m.gyr_rmse_dps),
                "orientation_rmse_deg": avg(|m| Some(m.orientation_rmse_deg)),
                "velocity_10s_mps": avg(|m| Some(m.velocity_10s_mps)),
                "position_10s_m": avg(|m| Some(m.position_10s_m)),
                "integrated_acc_10s_mps": avg(|m| Some(m.integrated_acc_10s_mps)),
                "integrated_acc_position_10s_m": avg(|m| Some(m.integrated_acc_position_10s_m)),
                "integrated_acc_position_10s_best_bias_m": avg(|m| Some(m.integrated_acc_position_10s_best_bias_m)),
                "fused_orientation": {
                    "total_deg": fused(|f| f.total_deg),
                    "heading_deg": fused(|f| f.heading_deg),
                    "inclination_deg": fused(|f| f.inclination_deg),
                },
                "calibration_time_ms": mean(cases.iter().map(|c| c[m].time_ms)),
            }));
        }
        print_block(
            &format!(
                "{} (simulation, mean over seeds {}–{}, {} run)",
                scenario.name(),
                SEEDS.start(),
                SEEDS.end(),
                cases.len()
            ),
            &cases,
            true,
        );
    }

    extra_poses_section(&mut results);

    let dir = broad_dir();
    let mut stems: Vec<String> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    name.strip_suffix(".imu.csv").map(str::to_string)
                })
                .filter(|stem| dir.join(format!("{stem}.ref.csv")).is_file())
                .collect()
        })
        .unwrap_or_default();
    stems.sort();
    if stems.is_empty() {
        println!(
            "\nnote: no BROAD recordings (*.imu.csv + *.ref.csv) in {}; skipped (set IMU_SELFCAL_BROAD_DIR)",
            dir.display()
        );
    }
    for stem in &stems {
        let (rec, reference) = match load_broad(&dir, stem) {
            Ok(x) => x,
            Err(e) => {
                println!("\n{stem}: could not be loaded: {e}");
                results.push(json!({
                    "recording": stem, "kind": "broad", "file": format!("{stem}.imu.csv"),
                    "method": "raw", "error": e,
                }));
                continue;
            }
        };
        let opts = CalibrationOptions {
            gravity: BROAD_GRAVITY,
            ..CalibrationOptions::default()
        };
        let outcomes = run_methods(&rec, &reference, BROAD_GRAVITY, &opts, None);
        // No truth for BROAD: the `true_calibration` method is left out of the JSON.
        for (m, o) in outcomes.iter().enumerate().take(TRUE_CAL) {
            results.push(merge(
                json!({
                    "recording": stem,
                    "kind": "broad",
                    "file": format!("{stem}.imu.csv"),
                    "reference_file": format!("{stem}.ref.csv"),
                    "method": METHODS[m],
                    "gravity_mps2": BROAD_GRAVITY,
                    "samples": rec.t.len(),
                }),
                metrics_json(o),
            ));
        }
        print_block(
            &format!("{stem} (BROAD, {} samples)", rec.t.len()),
            std::slice::from_ref(&outcomes),
            false,
        );
    }

    let report = json!({
        "generated_by": "cargo run --release --bin bench_accuracy",
        "conventions": {
            "window_s": WINDOW_S,
            "window_step_s": WINDOW_STEP_S,
            "reference_velocity": format!(
                "simulation: truth; BROAD: central difference of the reference position over ±{VELOCITY_HALF_WINDOW_S} s"
            ),
            "scored_samples": "simulation: all samples; BROAD: movement samples with a valid reference",
            "vector_rmse": "sqrt(mean of the squared norm of the 3-D error)",
            "fused_orientation": "from the calibrated navigation output; BROAD's metric on movement samples",
            "true_calibration": "simulation only: the recording corrected with the simulation's true parameters (calibration::apply)",
            "integrated_acc_position_10s_m": "position error after 10 s integrating the accelerometer rotated with the reference orientation (a perfect gyro)",
            "integrated_acc_position_10s_best_bias_m": "the same after removing the constant accelerometer bias (sensor frame) that minimises it, fitted to the reference (an oracle: the floor of a constant-bias accelerometer model with a perfect gyro)",
            "broad_gravity_mps2": BROAD_GRAVITY,
        },
        "results": results,
        "simulation_means": means,
    });
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("bench/accuracy.json");
    let text =
        serde_json::to_string_pretty(&report).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
    if let Err(e) = std::fs::create_dir_all(out.parent().unwrap_or(Path::new(".")))
        .and_then(|_| std::fs::write(&out, text + "\n"))
    {
        eprintln!("could not write {}: {e}", out.display());
        std::process::exit(1);
    }
    println!("\nwrote {}", out.display());
}
