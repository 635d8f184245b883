//! Bad-input corpus (issue 6, item 3): every case either fails with a precise error (its
//! `ErrorCode`, and a message/location naming where) or succeeds with a warning and a result
//! that is still sensible (calibration finite, one navigation entry per sample). Each case runs
//! in its own thread under a time budget, so a panic or a hang is reported as such instead of
//! taking the table down. `cargo test --test hardening -- --nocapture` prints the outcome table.
//!
//! The 500 MB file is an `#[ignore]`d test (`large_file_500mb`), run by hand.

use glam::{DQuat, DVec3};
use imu_selfcal::import::{import, read_generic_csv, to_generic_csv, ImportOptions, InputFile};
use imu_selfcal::sim::{simulate, Scenario, SimConfig};
use imu_selfcal::WarningCode;
use imu_selfcal::{
    apply, calibrate, Calibration, CalibrationOptions, CalibrationResult, Error, ErrorCode,
    Recording, Stream,
};
use std::f64::consts::PI;
use std::sync::mpsc;
use std::time::{Duration, Instant};

#[path = "common/broad.rs"]
mod broad;

const G: f64 = 9.80665;

/// What a case produced: an error code, or "ok" plus the warnings/report keywords seen.
struct Outcome {
    code: String,
    detail: String,
}

type CaseResult = std::result::Result<Outcome, String>;

fn ok(code: &str, detail: impl Into<String>) -> CaseResult {
    Ok(Outcome {
        code: code.to_string(),
        detail: detail.into(),
    })
}

/// Check an error: its code, and that its rendered form (message + location) contains
/// every `needle` (e.g. "line 5", "sample 42", "column 3", the file name).
fn expect_err<T>(r: imu_selfcal::Result<T>, code: ErrorCode, needles: &[&str]) -> CaseResult {
    match r {
        Ok(_) => Err(format!("expected {} but it succeeded", code.as_str())),
        Err(e) => check_err(&e, code, needles),
    }
}

fn check_err(e: &Error, code: ErrorCode, needles: &[&str]) -> CaseResult {
    let text = e.to_string();
    if e.code != code {
        return Err(format!("expected {} got {text}", code.as_str()));
    }
    for n in needles {
        if !text.contains(n) {
            return Err(format!("error does not mention '{n}': {text}"));
        }
    }
    ok(code.as_str(), truncate(&text, 110))
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(n).collect::<String>())
    }
}

/// A short simulated recording (5 s rest, `motion_s` of motion, 5 s rest).
fn sim_with(scenario: Scenario, seed: u64, motion_s: f64, rate: f64, mag: bool) -> Recording {
    let mut cfg = SimConfig::new(scenario, seed);
    cfg.duration_s = Some(motion_s);
    cfg.rate_hz = rate;
    cfg.with_mag = mag;
    simulate(&cfg)
        .expect("valid simulator configuration")
        .recording
}

fn phone(seed: u64) -> Recording {
    sim_with(Scenario::PhoneCheck, seed, 10.0, 100.0, true)
}

type Parts = (Vec<f64>, Vec<DVec3>, Vec<DVec3>, Option<Vec<DVec3>>);

fn parts(r: &Recording) -> Parts {
    (r.t.clone(), r.acc.clone(), r.gyr.clone(), r.mag.clone())
}

/// Calibrate and check that the result is sensible: one navigation entry per sample, every
/// parameter, σ and navigation value finite. Returns the result for further checks.
fn calibrate_sensibly(rec: &Recording) -> std::result::Result<CalibrationResult, String> {
    let r = calibrate(rec, &CalibrationOptions::default())
        .map_err(|e| format!("calibrate failed: {e}"))?;
    let n = rec.len();
    let nav = &r.navigation;
    if nav.t.len() != n || nav.q.len() != n || nav.p.len() != n || nav.v.len() != n {
        return Err(format!(
            "navigation has {} / {} entries for {n} samples",
            nav.q.len(),
            nav.p.len()
        ));
    }
    if r.corrected.len() != n {
        return Err(format!(
            "corrected has {} samples for {n}",
            r.corrected.len()
        ));
    }
    if let Some(i) = r.calibration.model.x.iter().position(|v| !v.is_finite()) {
        return Err(format!("parameter {i} is not finite"));
    }
    if let Some(i) = r.calibration.sigma.iter().position(|v| !v.is_finite()) {
        return Err(format!("sigma {i} is not finite"));
    }
    let finite_nav = nav
        .q
        .iter()
        .all(|q| q.is_finite() && (q.length() - 1.0).abs() < 1e-6)
        && nav.p.iter().all(|p| p.is_finite())
        && nav.v.iter().all(|v| v.is_finite());
    if !finite_nav {
        return Err("navigation has non-finite or non-unit values".into());
    }
    Ok(r)
}

/// "ok" outcome of a calibration, with the warnings the input and solver reported.
fn calibrated(rec: &Recording, need_warning: Option<&str>) -> CaseResult {
    let r = calibrate_sensibly(rec)?;
    let mut codes: Vec<String> = rec.warnings.iter().map(|w| w.code.to_string()).collect();
    codes.extend(r.summary.warnings.iter().map(|w| w.code.to_string()));
    codes.dedup();
    if let Some(w) = need_warning {
        if !codes.iter().any(|c| c == w) {
            return Err(format!("expected warning {w}, got {codes:?}"));
        }
    }
    let code = if codes.is_empty() {
        "ok".to_string()
    } else {
        format!("ok+{}", codes.join(","))
    };
    ok(
        &code,
        format!(
            "{} samples, {} iters, {}, rests {}, max|p| {:.2} m",
            rec.len(),
            r.summary.iterations,
            r.summary.termination,
            r.summary.rest_periods,
            r.navigation
                .p
                .iter()
                .map(|p| p.length())
                .fold(0.0, f64::max)
        ),
    )
}

fn file<'a>(name: &'a str, bytes: &'a [u8]) -> InputFile<'a> {
    InputFile { name, bytes }
}

/// The recording as generic CSV text (lines: header = line 1, sample k = line k + 2).
fn csv_of(rec: &Recording) -> String {
    to_generic_csv(rec)
}

/// Replace data row `k` (0-based sample) field `col` (0-based) of a CSV with `value`.
fn set_cell(text: &str, k: usize, col: usize, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut f: Vec<String> = lines[k + 1].split(',').map(str::to_string).collect();
    f[col] = value.to_string();
    lines[k + 1] = f.join(",");
    lines.join("\n") + "\n"
}

/// Keep only the CSV columns `cols` (by index), in that order.
fn select_columns(text: &str, cols: &[usize]) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let f: Vec<&str> = line.split(',').collect();
        let row: Vec<&str> = cols.iter().map(|&c| f[c]).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Compare an imported recording with the one it was written from.
fn same_samples(a: &Recording, b: &Recording, tol: f64) -> std::result::Result<(), String> {
    if a.len() != b.len() {
        return Err(format!("{} samples instead of {}", a.len(), b.len()));
    }
    for k in 0..a.len() {
        let d = (a.acc[k] - b.acc[k]).abs().max_element()
            + (a.gyr[k] - b.gyr[k]).abs().max_element()
            + (a.t[k] - b.t[k]).abs();
        if d > tol {
            return Err(format!("sample {k} differs by {d}"));
        }
    }
    Ok(())
}

/// A pure rotation about a fixed point at the sensor origin: rest 3 s, 20 s of smooth
/// rotation about all axes, rest 3 s; exact specific force R^T(0,0,g), no noise.
fn pure_rotation(rate: f64) -> Recording {
    pure_rotation_amp(rate, 1.5)
}

/// [`pure_rotation`] with a peak rate per axis of `amp` (rad/s).
fn pure_rotation_amp(rate: f64, amp: f64) -> Recording {
    let n = (26.0 * rate) as usize;
    let dt = 1.0 / rate;
    let earth = DVec3::new(0.0, 20.0, -40.0);
    let mut q = DQuat::from_rotation_x(0.2);
    let (mut t, mut acc, mut gyr, mut mag) = (vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let tk = k as f64 * dt;
        let env = if (3.0..23.0).contains(&tk) {
            (PI * (tk - 3.0) / 20.0).sin().powi(2)
        } else {
            0.0
        };
        let w = amp
            * env
            * DVec3::new(
                (1.3 * tk + 0.2).sin(),
                (0.7 * tk + 1.0).sin(),
                (0.9 * tk).cos(),
            );
        let inv = q.inverse();
        t.push(tk);
        acc.push(inv * DVec3::new(0.0, 0.0, G));
        gyr.push(w);
        mag.push(inv * earth);
        q = (q * DQuat::from_scaled_axis(w * dt)).normalize();
    }
    Recording::new(t, acc, gyr, Some(mag)).expect("valid pure rotation")
}

/// One corpus entry: its name and the case, which returns its outcome or why it is wrong.
type Case = (&'static str, fn() -> CaseResult);

/// The corpus.
fn corpus() -> Vec<Case> {
    vec![
        // ------------------------------------------------ values
        ("nan_acc_sample", || {
            let (t, mut a, g, m) = parts(&phone(1));
            a[42].y = f64::NAN;
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::NonFinite,
                &["sample 42", "acc.y"],
            )
        }),
        ("inf_gyr_sample", || {
            let (t, a, mut g, m) = parts(&phone(1));
            g[7].z = f64::NEG_INFINITY;
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::NonFinite,
                &["sample 7", "gyr.z"],
            )
        }),
        ("nan_time_sample", || {
            let (mut t, a, g, m) = parts(&phone(1));
            t[3] = f64::NAN;
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::NonFinite,
                &["sample 3"],
            )
        }),
        ("nan_cell_csv", || {
            let text = set_cell(&csv_of(&phone(1)), 10, 5, "NaN");
            expect_err(
                read_generic_csv(&text, "nan.csv", None),
                ErrorCode::NonFinite,
                &["nan.csv", "line 12", "column 6"],
            )
        }),
        ("inf_cell_csv", || {
            let text = set_cell(&csv_of(&phone(1)), 20, 2, "inf");
            expect_err(
                read_generic_csv(&text, "inf.csv", None),
                ErrorCode::NonFinite,
                &["inf.csv", "line 22", "column 3"],
            )
        }),
        ("overflow_number_csv", || {
            // 1e400 parses to +inf in Rust: must be NON_FINITE, not an infinite sample.
            let text = set_cell(&csv_of(&phone(1)), 5, 1, "1e400");
            expect_err(
                read_generic_csv(&text, "big.csv", None),
                ErrorCode::NonFinite,
                &["big.csv", "line 7"],
            )
        }),
        ("null_in_json", || {
            let j = r#"{"t":[0,0.01,0.02],"acc":[[0,0,9.8],[0,null,9.8],[0,0,9.8]],"gyr":[[0,0,0],[0,0,0],[0,0,0]]}"#;
            expect_err(
                import(&[file("n.json", j.as_bytes())], &ImportOptions::default()),
                ErrorCode::NonFinite,
                &["n.json", "acc[1][1]"],
            )
        }),
        // ------------------------------------------------ time base
        ("time_backwards", || {
            let (mut t, a, g, m) = parts(&phone(1));
            t[100] = t[98];
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::NonMonotonicTime,
                &["sample 100", "backwards"],
            )
        }),
        ("time_duplicated", || {
            let (mut t, a, g, m) = parts(&phone(1));
            t[50] = t[49];
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::NonMonotonicTime,
                &["sample 50", "repeats"],
            )
        }),
        ("time_duplicated_csv", || {
            let text = csv_of(&phone(1));
            let t9 = text.lines().nth(10).unwrap().split(',').next().unwrap();
            let text = set_cell(&text, 10, 0, t9);
            expect_err(
                read_generic_csv(&text, "dup.csv", None),
                ErrorCode::NonMonotonicTime,
                &["dup.csv", "line 12", "sample 10"],
            )
        }),
        ("time_spike_forward", || {
            // One timestamp jumps 1000 s ahead and the next comes back: not monotonic.
            let (mut t, a, g, m) = parts(&phone(1));
            t[300] += 1000.0;
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::NonMonotonicTime,
                &["sample 301"],
            )
        }),
        ("time_jump_2s_gap", || {
            // The clock jumps 2 s forward once and continues: a gap, warned about.
            let (mut t, a, g, m) = parts(&phone(1));
            t.iter_mut().skip(800).for_each(|x| *x += 2.0);
            let rec = Recording::new(t, a, g, m).map_err(|e| e.to_string())?;
            calibrated(&rec, Some("GAP"))
        }),
        ("gaps_dropped_samples", || {
            // 30 % of the samples dropped at random (BLE-style loss): irregular but usable.
            let r = phone(2);
            let mut seed = 7u64;
            let keep: Vec<usize> = (0..r.len())
                .filter(|_| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                    (seed >> 33) % 10 >= 3
                })
                .collect();
            let pick = |v: &Vec<DVec3>| keep.iter().map(|&k| v[k]).collect::<Vec<_>>();
            let rec = Recording::new(
                keep.iter().map(|&k| r.t[k]).collect(),
                pick(&r.acc),
                pick(&r.gyr),
                r.mag.as_ref().map(pick),
            )
            .map_err(|e| e.to_string())?;
            calibrated(&rec, None)
        }),
        ("timestamps_ms_as_s", || {
            // Time in ms passed as s: 0.1 Hz after the x1000 — rejected with a hint.
            let (t, a, g, m) = parts(&phone(1));
            let t: Vec<f64> = t.iter().map(|x| x * 1000.0).collect();
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::BadSampling,
                &["Hz", "seconds"],
            )
        }),
        ("streams_far_apart_timestamps", || {
            // Three samples per stream, 1 ms apart then one a day later: resampling at the
            // median rate (1 kHz) would need 86 million samples (~8 GB) if the day were
            // filled. It is a gap of both streams: nothing is made in it (nor walked through).
            let st = |v: f64| Stream {
                t: vec![0.0, 0.001, 0.002, 86_400.0],
                v: vec![DVec3::new(0.0, 0.0, v); 4],
            };
            let t0 = Instant::now();
            let r = Recording::from_streams(&st(G), &st(0.0), None, None)
                .map_err(|e| e.to_string())
                .and_then(|r| {
                    let gap = r.warnings.iter().any(|w| w.code == WarningCode::Gap);
                    if r.len() == 4 && gap {
                        ok("ok", "4 samples and a GAP")
                    } else {
                        Err(format!("{} samples, warnings {:?}", r.len(), r.warnings))
                    }
                });
            // … but a day of 1-Hz streams asked at 4 kHz is refused up front
            let day = |v: f64| Stream {
                t: (0..=86_400).map(f64::from).collect(),
                v: vec![DVec3::new(0.0, 0.0, v); 86_401],
            };
            let r = r.and(expect_err(
                Recording::from_streams(&day(G), &day(0.0), None, Some(4000.0)),
                ErrorCode::BadSampling,
                &["would create 345600001 samples from at most 86401 per stream"],
            ));
            if t0.elapsed() > Duration::from_millis(200) {
                return Err(format!(
                    "took {:?}: allocated before checking",
                    t0.elapsed()
                ));
            }
            r
        }),
        ("resample_rate_out_of_range", || {
            let st = |v: f64| Stream {
                t: (0..100).map(|i| i as f64 * 0.01).collect(),
                v: vec![DVec3::new(0.0, 0.0, v); 100],
            };
            expect_err(
                Recording::from_streams(&st(G), &st(0.0), None, Some(1e7)),
                ErrorCode::BadSampling,
                &["10000000.000 Hz"],
            )
        }),
        // ------------------------------------------------ lengths and sizes
        ("length_mismatch_gyr", || {
            let (t, a, mut g, m) = parts(&phone(1));
            g.truncate(g.len() - 3);
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::LengthMismatch,
                &["gyr"],
            )
        }),
        ("length_mismatch_json", || {
            let j = r#"{"t":[0,0.01,0.02],"acc":[[0,0,9.8],[0,0,9.8]],"gyr":[[0,0,0],[0,0,0],[0,0,0]]}"#;
            expect_err(
                import(&[file("l.json", j.as_bytes())], &ImportOptions::default()),
                ErrorCode::LengthMismatch,
                &["acc"],
            )
        }),
        ("short_row_csv", || {
            // A row in the middle with a missing field: PARSE at its line.
            let text = csv_of(&phone(1));
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            let cut = lines[31].rfind(',').unwrap();
            lines[31].truncate(cut);
            expect_err(
                read_generic_csv(&(lines.join("\n") + "\n"), "short.csv", None),
                ErrorCode::Parse,
                &["short.csv", "line 32"],
            )
        }),
        ("empty_recording", || {
            expect_err(
                Recording::new(vec![], vec![], vec![], None),
                ErrorCode::TooFewSamples,
                &["got 0"],
            )
        }),
        ("one_sample", || {
            expect_err(
                Recording::new(
                    vec![0.0],
                    vec![DVec3::new(0.0, 0.0, G)],
                    vec![DVec3::ZERO],
                    None,
                ),
                ErrorCode::TooFewSamples,
                &["got 1"],
            )
        }),
        ("one_sample_csv", || {
            let text = csv_of(&phone(1));
            let two: String = text.lines().take(2).map(|l| format!("{l}\n")).collect();
            expect_err(
                read_generic_csv(&two, "one.csv", None),
                ErrorCode::TooFewSamples,
                &["one.csv"],
            )
        }),
        ("empty_file", || {
            expect_err(
                import(&[file("empty.csv", b"")], &ImportOptions::default()),
                ErrorCode::Parse,
                &["empty.csv", "empty"],
            )
        }),
        ("header_only_csv", || {
            let text = csv_of(&phone(1));
            let header = format!("{}\n", text.lines().next().unwrap());
            expect_err(
                read_generic_csv(&header, "h.csv", None),
                ErrorCode::TooFewSamples,
                &["h.csv"],
            )
        }),
        ("gzip_file", || {
            // gzip (magic 1f 8b): its remedy is known, not "binary data at byte 1"
            expect_err(
                import(
                    &[file("rec.csv.gz", b"\x1f\x8b\x08\x00\x00\x00\x00\x00")],
                    &ImportOptions::default(),
                ),
                ErrorCode::UnknownFormat,
                &["rec.csv.gz", "gzip-compressed", "decompress it first"],
            )
        }),
        ("csv_as_calibration", || {
            let e = Calibration::from_json(&csv_of(&phone(1))).unwrap_err();
            if (e.line, e.column) != (Some(1), Some(1)) {
                return Err(format!("at {:?}:{:?}", e.line, e.column));
            }
            check_err(
                &e,
                ErrorCode::InvalidCalibration,
                &[
                    "not a calibration",
                    "starts with \"t_s,acc_x_mps2,",
                    "(a CSV recording?)",
                ],
            )
        }),
        ("too_short_to_calibrate", || {
            // 28 samples at 400 Hz, 7 at the solver's 100 Hz: what is short and what is
            // needed, in seconds, not "only 7 samples after block averaging"
            let r = phone(1);
            let rec = Recording::new(
                (0..28).map(|i| i as f64 / 400.0).collect(),
                r.acc[..28].to_vec(),
                r.gyr[..28].to_vec(),
                r.mag.as_ref().map(|m| m[..28].to_vec()),
            )
            .map_err(|e| e.to_string())?;
            expect_err(
                calibrate(&rec, &CalibrationOptions::default()),
                ErrorCode::TooFewSamples,
                &[
                    "the recording is too short to calibrate: 0.07 s, 7 samples at the solver's 100 Hz",
                    "tens of seconds",
                ],
            )
        }),
        ("two_samples_calibrate", || {
            // Valid as a recording; far too short to calibrate: a clean error, not a panic.
            let r = phone(1);
            let rec = Recording::new(
                r.t[..2].to_vec(),
                r.acc[..2].to_vec(),
                r.gyr[..2].to_vec(),
                r.mag.as_ref().map(|m| m[..2].to_vec()),
            )
            .map_err(|e| e.to_string())?;
            match calibrate(&rec, &CalibrationOptions::default()) {
                Err(e) => ok(e.code.as_str(), truncate(&e.to_string(), 110)),
                Ok(_) => calibrated(&rec, None),
            }
        }),
        // ------------------------------------------------ rates
        ("rate_1hz", || {
            // 1 Hz for 5+60+5 s: too coarse for the walk; an error or a sensible result.
            let rec = sim_with(Scenario::TorsoWalk, 3, 60.0, 1.0, true);
            match calibrate(&rec, &CalibrationOptions::default()) {
                Err(e) => ok(e.code.as_str(), truncate(&e.to_string(), 110)),
                Ok(r) => {
                    assert!(
                        r.summary
                            .warnings
                            .iter()
                            .any(|w| w.code == WarningCode::LowRate),
                        "{:?}",
                        r.summary.warnings
                    );
                    calibrated(&rec, None)
                }
            }
        }),
        ("rate_10hz", || {
            calibrated(&sim_with(Scenario::PhoneCheck, 3, 10.0, 10.0, true), None)
        }),
        ("rate_2000hz", || {
            calibrated(&sim_with(Scenario::PhoneCheck, 3, 10.0, 2000.0, true), None)
        }),
        ("rate_0_5hz", || {
            let (t, a, g, m) = parts(&sim_with(Scenario::PhoneCheck, 3, 10.0, 1.0, true));
            let t: Vec<f64> = t.iter().map(|x| x * 2.0).collect();
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::BadSampling,
                &["0.500 Hz"],
            )
        }),
        ("rate_8khz", || {
            let (t, a, g, m) = parts(&phone(3));
            let t: Vec<f64> = t.iter().map(|x| x / 80.0).collect();
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::BadSampling,
                &["8000"],
            )
        }),
        // ------------------------------------------------ units
        ("dps_as_radps_validate", || {
            let (t, a, g, m) = parts(&sim_with(Scenario::WristWalk, 4, 10.0, 100.0, true));
            let g: Vec<DVec3> = g.iter().map(|w| *w * 180.0 / PI).collect();
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::ImplausibleUnits,
                &["deg/s"],
            )
        }),
        ("dps_as_radps_import_fixed", || {
            let r = sim_with(Scenario::WristWalk, 4, 10.0, 100.0, true);
            let mut bad = r.clone();
            bad.gyr.iter_mut().for_each(|w| *w *= 180.0 / PI);
            let imp = read_generic_csv(&to_generic_csv(&bad), "dps.csv", None)
                .map_err(|e| e.to_string())?;
            if !imp.report.iter().any(|s| s.contains("deg/s")) {
                return Err(format!("no deg/s report: {:?}", imp.report));
            }
            same_samples(&imp.recording, &r, 1e-9)?;
            ok(
                "ok+fixed",
                "gyro scaled by pi/180, samples match the original",
            )
        }),
        ("milligauss_as_ut", || {
            // 10x the field is still inside the accepted 5–1000 uT: a warning, and the
            // importer rescales it.
            let r = phone(5);
            let mut bad = r.clone();
            bad.mag.iter_mut().flatten().for_each(|m| *m *= 10.0);
            let rec = Recording::new(
                bad.t.clone(),
                bad.acc.clone(),
                bad.gyr.clone(),
                bad.mag.clone(),
            )
            .map_err(|e| e.to_string())?;
            if !rec
                .warnings
                .iter()
                .any(|w| w.code == WarningCode::MagMagnitude && w.message.contains("milligauss"))
            {
                return Err(format!("no MAG_MAGNITUDE warning: {:?}", rec.warnings));
            }
            let imp = read_generic_csv(&to_generic_csv(&bad), "mg.csv", None)
                .map_err(|e| e.to_string())?;
            let m = imp.recording.mag.as_ref().ok_or("mag lost")?;
            let m0 = r.mag.as_ref().ok_or("no mag")?;
            let d = (m[100] - m0[100]).length();
            if d > 1e-6 {
                return Err(format!("mag not rescaled: {} vs {}", m[100], m0[100]));
            }
            ok(
                "ok+MAG_MAGNITUDE / import fixed",
                "Recording::new warns, import rescales mG -> uT",
            )
        }),
        ("gauss_as_ut", || {
            let r = phone(5);
            let mut bad = r.clone();
            bad.mag.iter_mut().flatten().for_each(|m| *m /= 100.0);
            expect_err(
                Recording::new(
                    bad.t.clone(),
                    bad.acc.clone(),
                    bad.gyr.clone(),
                    bad.mag.clone(),
                ),
                ErrorCode::ImplausibleUnits,
                &["Gauss"],
            )?;
            let imp = read_generic_csv(&to_generic_csv(&bad), "g.csv", None)
                .map_err(|e| e.to_string())?;
            let d = (imp.recording.mag.as_ref().ok_or("mag lost")?[100]
                - r.mag.as_ref().unwrap()[100])
                .length();
            if d > 1e-6 {
                return Err(format!("mag not rescaled by {d}"));
            }
            ok(
                "IMPLAUSIBLE_UNITS/ok+fixed",
                "Recording::new rejects, import rescales G -> uT",
            )
        }),
        ("acc_in_g_validate", || {
            let (t, a, g, m) = parts(&phone(5));
            let a: Vec<DVec3> = a.iter().map(|v| *v / G).collect();
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::ImplausibleUnits,
                &["in g"],
            )
        }),
        // ------------------------------------------------ sensor faults
        ("gyro_stuck_constant", || {
            let (t, a, g, m) = parts(&phone(6));
            let g = vec![g[0]; g.len()];
            let rec = Recording::new(t, a, g, m).map_err(|e| e.to_string())?;
            calibrated(&rec, Some("SENSOR_CONSTANT"))
        }),
        ("acc_stuck_constant", || {
            let (t, a, g, m) = parts(&phone(6));
            let a = vec![a[0]; a.len()];
            let rec = Recording::new(t, a, g, m).map_err(|e| e.to_string())?;
            calibrated(&rec, Some("SENSOR_CONSTANT"))
        }),
        ("mag_stuck_constant", || {
            let (t, a, g, m) = parts(&phone(6));
            let m = m.map(|m| vec![m[0]; m.len()]);
            let rec = Recording::new(t, a, g, m).map_err(|e| e.to_string())?;
            calibrated(&rec, Some("MAG_CONSTANT"))
        }),
        ("all_zero_mag", || {
            // A magnetometer that reads exactly 0: not a field at all.
            let (t, a, g, m) = parts(&phone(6));
            let m = m.map(|m| vec![DVec3::ZERO; m.len()]);
            expect_err(
                Recording::new(t, a, g, m),
                ErrorCode::ImplausibleUnits,
                &["magnetometer"],
            )
        }),
        ("saturated_gyro_250dps", || {
            // Fast rotation (up to ~6 rad/s) read by a ±250 °/s gyro: clipped plateaus.
            let r = pure_rotation_amp(100.0, 5.0);
            let gmax = 250.0 * PI / 180.0;
            let clipped = r
                .gyr
                .iter()
                .filter(|v| v.abs().max_element() > gmax)
                .count();
            if clipped == 0 {
                return Err("the motion does not reach the gyro range".into());
            }
            let g: Vec<DVec3> = r
                .gyr
                .iter()
                .map(|v| v.clamp(DVec3::splat(-gmax), DVec3::splat(gmax)))
                .collect();
            let rec = Recording::new(r.t.clone(), r.acc.clone(), g, r.mag.clone())
                .map_err(|e| e.to_string())?;
            let mut o = calibrated(&rec, Some("SATURATION"))?;
            o.detail = format!("{clipped} samples clipped; {}", o.detail);
            Ok(o)
        }),
        ("saturated_acc_2g", || {
            // A phone walk with impacts (3 g spikes, as when it is put down hard) read by a
            // ±2 g accelerometer.
            let (t, mut a, g, m) = parts(&sim_with(Scenario::WristWalk, 8, 30.0, 100.0, true));
            for k in (700..3200).step_by(97) {
                for j in 0..3 {
                    a[k + j] += DVec3::new(1.5 * G, -2.0 * G, 3.0 * G);
                }
            }
            let amax = 2.0 * G;
            let clipped = a.iter().filter(|v| v.abs().max_element() > amax).count();
            let a: Vec<DVec3> = a
                .iter()
                .map(|v| v.clamp(DVec3::splat(-amax), DVec3::splat(amax)))
                .collect();
            let rec = Recording::new(t, a, g, m).map_err(|e| e.to_string())?;
            let mut o = calibrated(&rec, Some("SATURATION"))?;
            o.detail = format!("{clipped} samples clipped; {}", o.detail);
            Ok(o)
        }),
        ("no_rest_period", || {
            // The walk without its two rests: nothing anchors the biases.
            let r = sim_with(Scenario::TorsoWalk, 9, 40.0, 100.0, true);
            let (a, b) = (600, r.len() - 600);
            let rec = Recording::new(
                r.t[a..b].to_vec(),
                r.acc[a..b].to_vec(),
                r.gyr[a..b].to_vec(),
                r.mag.as_ref().map(|m| m[a..b].to_vec()),
            )
            .map_err(|e| e.to_string())?;
            match calibrate(&rec, &CalibrationOptions::default()) {
                Err(e) => ok(e.code.as_str(), truncate(&e.to_string(), 110)),
                Ok(_) => calibrated(&rec, None),
            }
        }),
        ("pure_rotation", || {
            let rec = pure_rotation(100.0);
            let o = calibrated(&rec, None)?;
            Ok(o)
        }),
        ("six_dof_only", || {
            let rec = sim_with(Scenario::PhoneCheck, 10, 10.0, 100.0, false);
            let r = calibrate_sensibly(&rec)?;
            if r.navigation.heading != "relative" {
                return Err(format!("6-DoF heading is {}", r.navigation.heading));
            }
            calibrated(&rec, None)
        }),
        ("six_dof_csv", || {
            let rec = sim_with(Scenario::PhoneCheck, 10, 10.0, 100.0, false);
            let text = csv_of(&rec);
            let imp = read_generic_csv(&text, "6dof.csv", None).map_err(|e| e.to_string())?;
            if imp.recording.has_mag() {
                return Err("6-DoF CSV grew a magnetometer".into());
            }
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "7-column CSV imported as 6-DoF, bit-identical")
        }),
        // ------------------------------------------------ files
        ("truncated_csv_mid_line", || {
            let rec = phone(11);
            let text = csv_of(&rec);
            let cut = &text[..text.len() - 25];
            let imp = read_generic_csv(cut, "cut.csv", None).map_err(|e| e.to_string())?;
            if imp.recording.len() != rec.len() - 1
                || !imp.report.iter().any(|s| s.contains("dropped"))
            {
                return Err(format!(
                    "{} samples, report {:?}",
                    imp.recording.len(),
                    imp.report
                ));
            }
            ok(
                "ok+dropped_last_line",
                "last partial line dropped and reported",
            )
        }),
        ("truncated_json", || {
            let j = r#"{"t":[0,0.01,0.02],"acc":[[0,0,9.8],[0,0,9.8],[0,0,9."#;
            expect_err(
                import(&[file("cut.json", j.as_bytes())], &ImportOptions::default()),
                ErrorCode::Parse,
                &["cut.json", "line 1"],
            )
        }),
        ("truncated_zip", || {
            let rec = phone(11);
            let text = csv_of(&rec);
            let mut buf = std::io::Cursor::new(Vec::new());
            {
                use std::io::Write;
                let mut z = zip::ZipWriter::new(&mut buf);
                z.start_file("rec.csv", zip::write::SimpleFileOptions::default())
                    .unwrap();
                z.write_all(text.as_bytes()).unwrap();
                z.finish().unwrap();
            }
            let bytes = buf.into_inner();
            let cut = &bytes[..bytes.len() / 2];
            expect_err(
                import(&[file("rec.zip", cut)], &ImportOptions::default()),
                ErrorCode::Parse,
                &["rec.zip", "zip"],
            )
        }),
        ("binary_random", || {
            let blob: Vec<u8> = (0..8192u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
                .collect();
            expect_err(
                import(&[file("blob.bin", &blob)], &ImportOptions::default()),
                ErrorCode::UnknownFormat,
                &["blob.bin", "binary"],
            )
        }),
        ("binary_png_header", || {
            let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec();
            png.extend([0u8; 100]);
            expect_err(
                import(&[file("x.png", &png)], &ImportOptions::default()),
                ErrorCode::UnknownFormat,
                &["x.png", "byte 0"],
            )
        }),
        ("nul_bytes_in_text", || {
            let mut t = csv_of(&phone(1)).into_bytes();
            t[500] = 0;
            expect_err(
                import(&[file("nul.csv", &t)], &ImportOptions::default()),
                ErrorCode::UnknownFormat,
                &["nul.csv", "byte 500"],
            )
        }),
        ("large_file_50mb", || {
            let (text, n) = large_csv(50 << 20);
            let t0 = Instant::now();
            let imp = read_generic_csv(&text, "large.csv", None).map_err(|e| e.to_string())?;
            let secs = t0.elapsed().as_secs_f64();
            if imp.recording.len() != n {
                return Err(format!("{} samples instead of {n}", imp.recording.len()));
            }
            ok(
                "ok",
                format!(
                    "{:.0} MB, {n} samples imported in {secs:.2} s ({:.0} MB/s)",
                    text.len() as f64 / 1e6,
                    text.len() as f64 / 1e6 / secs
                ),
            )
        }),
        // ------------------------------------------------ CSV layouts and dialects
        ("csv_extra_columns", || {
            let rec = phone(12);
            let text = csv_of(&rec);
            let mut out = String::new();
            for (i, l) in text.lines().enumerate() {
                if i == 0 {
                    out.push_str(&format!("index,{l},temperature_C,label\n"));
                } else {
                    out.push_str(&format!("{i},{l},21.5,walk\n"));
                }
            }
            let imp = read_generic_csv(&out, "extra.csv", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "extra columns ignored, samples identical")
        }),
        ("csv_missing_gyr_z", || {
            let text = select_columns(&csv_of(&phone(12)), &[0, 1, 2, 3, 4, 5, 7, 8, 9]);
            expect_err(
                read_generic_csv(&text, "nogz.csv", None),
                ErrorCode::MissingColumn,
                &["nogz.csv", "gyr"],
            )
        }),
        ("csv_missing_time", || {
            let text = select_columns(&csv_of(&phone(12)), &[1, 2, 3, 4, 5, 6]);
            expect_err(
                read_generic_csv(&text, "not.csv", None),
                ErrorCode::MissingColumn,
                &["not.csv", "column(s) t "],
            )
        }),
        ("csv_reordered_columns", || {
            let rec = phone(12);
            let text = select_columns(&csv_of(&rec), &[9, 4, 1, 0, 6, 3, 7, 5, 2, 8]);
            let imp = read_generic_csv(&text, "order.csv", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "columns matched by name, samples identical")
        }),
        ("csv_bom", || {
            let rec = phone(12);
            let text = format!("\u{feff}{}", csv_of(&rec));
            let imp = read_generic_csv(&text, "bom.csv", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            let imp2 = import(
                &[file("bom.csv", text.as_bytes())],
                &ImportOptions::default(),
            )
            .map_err(|e| e.to_string())?;
            same_samples(&imp2.recording, &rec, 0.0)?;
            ok("ok", "BOM skipped (text and bytes)")
        }),
        ("csv_utf16_bom", || {
            let rec = phone(12);
            let mut bytes = vec![0xFF, 0xFE];
            for u in csv_of(&rec).encode_utf16() {
                bytes.extend_from_slice(&u.to_le_bytes());
            }
            let imp = import(&[file("u16.csv", &bytes)], &ImportOptions::default())
                .map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "UTF-16LE decoded")
        }),
        ("csv_crlf", || {
            let rec = phone(12);
            let text = csv_of(&rec).replace('\n', "\r\n");
            let imp = read_generic_csv(&text, "crlf.csv", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "CRLF read")
        }),
        ("csv_semicolon_decimal_comma", || {
            let rec = phone(12);
            let text = csv_of(&rec).replace(',', ";").replace('.', ",");
            let imp = read_generic_csv(&text, "de.csv", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "';' separator with decimal commas read")
        }),
        ("csv_comma_decimal_comma", || {
            // Decimal commas with a comma separator are ambiguous: every row has too many
            // fields. Must be an error at the first data line, not silently wrong numbers.
            let rec = phone(12);
            let text = csv_of(&rec);
            let mut out = String::new();
            for (i, l) in text.lines().enumerate() {
                if i == 0 {
                    out.push_str(l);
                } else {
                    out.push_str(&l.replace('.', ","));
                }
                out.push('\n');
            }
            expect_err(
                read_generic_csv(&out, "amb.csv", None),
                ErrorCode::Parse,
                &["amb.csv", "line 2"],
            )
        }),
        ("csv_garbage_cell", || {
            let text = set_cell(&csv_of(&phone(1)), 40, 4, "0.0x1");
            expect_err(
                read_generic_csv(&text, "g.csv", None),
                ErrorCode::Parse,
                &["g.csv", "line 42", "column 5"],
            )
        }),
        ("csv_no_header_numbers_only", || {
            let rec = phone(12);
            let text = csv_of(&rec);
            let body: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
            let imp = read_generic_csv(&body, "nohdr.csv", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "headerless 10-column rows read as t,acc,gyr,mag")
        }),
        ("csv_banner_lines_then_rows", || {
            // a serial logger's text before its rows: skipped, the rows read as without it
            let rec = phone(12);
            let text = csv_of(&rec);
            let body: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
            let banner = format!("MPU9250 init OK\nCalibrating... done\n\n{body}");
            let imp = read_generic_csv(&banner, "serial.txt", None).map_err(|e| e.to_string())?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "text lines before headerless rows skipped")
        }),
        ("space_separated_rows", || {
            // values separated by runs of spaces, with a header too: read as columns
            let rec = phone(12);
            let text = csv_of(&rec).replace(',', "   ");
            let read = |t: &str| {
                import(&[file("log.txt", t.as_bytes())], &ImportOptions::default())
                    .map_err(|e| e.to_string())
            };
            let imp = read(&text)?;
            same_samples(&imp.recording, &rec, 0.0)?;
            let body: String = text.lines().skip(1).map(|l| format!(" {l}\n")).collect();
            let imp = read(&body)?;
            same_samples(&imp.recording, &rec, 0.0)?;
            // … after a logger's banner, with or without the header (R21: the banner was
            // converted too and taken for the header)
            let imp = read(&format!("MPU9250 init OK\nready\n{text}"))?;
            same_samples(&imp.recording, &rec, 0.0)?;
            let imp = read(&format!("MPU9250 init OK\nready\n{body}"))?;
            same_samples(&imp.recording, &rec, 0.0)?;
            ok("ok", "space-separated rows read as columns")
        }),
        ("unknown_text_format", || {
            expect_err(
                import(
                    &[file("notes.txt", b"hello world\nthis is not a recording\n")],
                    &ImportOptions::default(),
                ),
                ErrorCode::UnknownFormat,
                &["notes.txt"],
            )
        }),
    ]
}

/// A generic CSV of about `bytes` bytes: a simulated phone recording repeated with a
/// continuing clock. Returns the text and its number of samples.
fn large_csv(bytes: usize) -> (String, usize) {
    let r = phone(13);
    let block = csv_of(&r);
    let mut lines = block.lines();
    let header = lines.next().unwrap_or_default();
    let rows: Vec<&str> = lines.collect();
    let dt = 0.01;
    let mut out = String::with_capacity(bytes + block.len());
    out.push_str(header);
    out.push('\n');
    let mut n = 0usize;
    while out.len() < bytes {
        for (k, row) in rows.iter().enumerate() {
            let rest = row.split_once(',').map(|x| x.1).unwrap_or("");
            let t = (n as f64) * dt;
            out.push_str(&format!("{t:.4},{rest}\n"));
            n += 1;
            if k % 64 == 0 && out.len() >= bytes {
                break;
            }
        }
    }
    (out, n)
}

/// Run `f` in its own thread; a panic or running past `budget` is an error.
fn run_guarded(f: fn() -> CaseResult, budget: Duration) -> (CaseResult, Duration) {
    let (tx, rx) = mpsc::channel();
    let t0 = Instant::now();
    let h = std::thread::spawn(move || {
        let r = f();
        let _ = tx.send(r);
    });
    match rx.recv_timeout(budget) {
        Ok(r) => {
            let _ = h.join();
            (r, t0.elapsed())
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let msg = match h.join() {
                Err(p) => p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default(),
                Ok(()) => String::new(),
            };
            (Err(format!("PANIC: {msg}")), t0.elapsed())
        }
        Err(mpsc::RecvTimeoutError::Timeout) => (
            Err(format!("HANG: no result within {budget:?}")),
            t0.elapsed(),
        ),
    }
}

#[test]
fn bad_input_corpus() {
    let budget = Duration::from_secs(120);
    let cases = corpus();
    let mut failures = Vec::new();
    println!("\n| # | case | outcome | time | detail |\n|---|---|---|---|---|");
    for (i, (name, f)) in cases.iter().enumerate() {
        let (r, took) = run_guarded(*f, budget);
        match r {
            Ok(o) => println!(
                "| {} | {name} | {} | {:.2} s | {} |",
                i + 1,
                o.code,
                took.as_secs_f64(),
                o.detail.replace('|', "/")
            ),
            Err(e) => {
                println!(
                    "| {} | {name} | **FAIL** | {:.2} s | {} |",
                    i + 1,
                    took.as_secs_f64(),
                    e.replace('|', "/")
                );
                failures.push(format!("{name}: {e}"));
            }
        }
    }
    println!("{} cases, {} failed", cases.len(), failures.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Peak resident memory of this process (kB), from /proc (Linux only).
fn peak_rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The 500 MB file, by hand: `cargo test --release --test hardening large_file_500mb --
/// --ignored --nocapture`. Prints generation and import times and the peak memory.
#[test]
#[ignore = "generates and imports a 500 MB CSV (minutes, several GB of memory): run by hand"]
fn large_file_500mb() {
    let t0 = Instant::now();
    let (text, n) = large_csv(500 << 20);
    let gen_s = t0.elapsed().as_secs_f64();
    let before = peak_rss_kb().unwrap_or(0);
    let t1 = Instant::now();
    let imp = import(
        &[file("large.csv", text.as_bytes())],
        &ImportOptions::default(),
    )
    .unwrap();
    let import_s = t1.elapsed().as_secs_f64();
    assert_eq!(imp.recording.len(), n);
    println!(
        "500 MB: {} bytes, {n} samples; generated in {gen_s:.1} s, imported in {import_s:.1} s \
         ({:.0} MB/s); peak RSS {} MB (text alone {} MB; before import {} MB)",
        text.len(),
        text.len() as f64 / 1e6 / import_s,
        peak_rss_kb().unwrap_or(0) / 1024,
        text.len() >> 20,
        before / 1024
    );
}

/// Seed for the `calibration_json` fuzz target (a real calibration), written by hand with
/// `cargo test --test hardening write_fuzz_seeds -- --ignored`.
#[test]
#[ignore = "writes fuzz/corpus seed files; run by hand before fuzzing"]
fn write_fuzz_seeds() {
    let r = calibrate_sensibly(&phone(1)).unwrap();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/corpus/calibration_json");
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(format!("{dir}/seed.json"), r.calibration.to_json()).unwrap();
    // import_one: first byte = name/format selector (0: rec.csv, detected), then the file.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/corpus/import_one");
    std::fs::create_dir_all(dir).unwrap();
    let small = sim_with(Scenario::PhoneCheck, 2, 2.0, 10.0, true);
    let csv = to_generic_csv(&small);
    let json = serde_json::to_string(&small).unwrap();
    let sl: String = std::iter::once("time,seconds_elapsed,z,y,x\n".to_string())
        .chain(small.t.iter().zip(&small.gyr).map(|(t, g)| {
            format!(
                "{},{t},{},{},{}\n",
                1_700_000_000_000_000_000i64 + (t * 1e9) as i64,
                g.z,
                g.y,
                g.x
            )
        }))
        .collect();
    for (name, sel, body) in [
        ("csv", 0u8, csv.as_bytes()),
        ("json", 1u8, json.as_bytes()),
        ("sensor_logger_gyro", 3u8, sl.as_bytes()),
        (
            "csv_crlf_semicolon",
            0u8,
            &csv.replace(',', ";")
                .replace('.', ",")
                .replace('\n', "\r\n")
                .into_bytes()[..],
        ),
    ] {
        let mut bytes = vec![sel];
        bytes.extend_from_slice(body);
        std::fs::write(format!("{dir}/{name}"), bytes).unwrap();
    }
}

/// The new warnings (`SATURATION`, `MAG_MAGNITUDE`) do not fire on real, unclipped data in µT
/// (the BROAD recordings next to the crate; skipped when absent) nor on clean simulations.
#[test]
fn no_false_saturation_or_magnitude_warnings() {
    let dir = broad::broad_dir("05_undisturbed_slow_rotation_with_breaks_B.imu.csv");
    let mut checked = 0;
    for entry in dir.iter().flat_map(std::fs::read_dir).flatten().flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if !name.ends_with(".imu.csv") {
            continue;
        }
        let text = std::fs::read_to_string(entry.path()).unwrap();
        let rec = read_generic_csv(&text, &name, None).unwrap().recording;
        let codes: Vec<&WarningCode> = rec.warnings.iter().map(|w| &w.code).collect();
        println!("{name}: warnings {codes:?}");
        assert!(
            !codes.contains(&&WarningCode::Saturation)
                && !codes.contains(&&WarningCode::MagMagnitude),
            "{name}: {:?}",
            rec.warnings
        );
        checked += 1;
    }
    for scenario in Scenario::ALL {
        let rec = sim_with(scenario, 40, 30.0, 100.0, true);
        assert!(
            rec.warnings.is_empty(),
            "{}: {:?}",
            scenario.name(),
            rec.warnings
        );
    }
    println!("{checked} BROAD files and 3 simulations without false warnings");
}

/// Data that do not fit the model (the gyro's x and y columns swapped, the user's own mistake in
/// a column mapping) are calibrated by bending the parameters far from any consumer IMU's: the
/// `PRIOR_CONFLICT` warning says so, names the worst and is not given for the same recording
/// with its axes right.
#[test]
fn swapped_gyro_axes_give_a_prior_conflict_warning() {
    let opts = CalibrationOptions::default();
    let conflict = |rec: &Recording| {
        let r = calibrate(rec, &opts).expect("calibrates");
        r.summary
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::PriorConflict)
            .map(|w| w.message.clone())
    };
    let rec = sim_with(Scenario::WristWalk, 2, 20.0, 100.0, true);
    assert_eq!(conflict(&rec), None);
    let mut swapped = rec.clone();
    for w in swapped.gyr.iter_mut() {
        *w = DVec3::new(w.y, w.x, w.z);
    }
    let msg = conflict(&swapped).expect("swapped gyro axes are flagged");
    assert!(
        msg.starts_with("the data do not fit the sensor model: "),
        "{msg}"
    );
    assert!(msg.contains("prior σ") && msg.contains("axes"), "{msg}");
    // and says which option to widen for a sensor whose errors really are that large
    let first = msg["the data do not fit the sensor model: the estimate of ".len()..]
        .split(' ')
        .next()
        .unwrap_or("");
    assert!(
        msg.contains(&format!("widen options.prior_sigma.{first}")),
        "{msg}"
    );
    eprintln!("{msg}");
}

/// A calibration saved with a warning that qualifies it (here `PRIOR_CONFLICT`) keeps it in its
/// JSON, and `apply` repeats it on every recording it corrects: saved without it, the flagged
/// calibration was applied to the next recording as if it were sound.
#[test]
fn a_flagged_calibration_carries_its_warning_to_apply() {
    let rec = sim_with(Scenario::WristWalk, 2, 20.0, 100.0, true);
    let mut swapped = rec.clone();
    for w in swapped.gyr.iter_mut() {
        *w = DVec3::new(w.y, w.x, w.z);
    }
    let opts = CalibrationOptions::default();
    let bad = calibrate(&swapped, &opts).expect("calibrates");
    let json = serde_json::to_string(&bad.calibration).expect("serialises");
    let saved = Calibration::from_json(&json).expect("reads back");
    // saved again by an editor that writes a byte-order mark (Notepad): the same calibration
    let marked = Calibration::from_json(&format!("\u{feff}{json}")).expect("reads back");
    assert_eq!(serde_json::to_string(&marked).unwrap(), json);
    assert!(saved
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::PriorConflict));
    let source = saved.source.expect("the source recording is described");
    assert_eq!(source.samples, swapped.len());
    assert!((source.rate_hz - 100.0).abs() < 0.1 && source.magnetometer);
    let applied = apply(&rec, &saved).expect("applies");
    let w = applied
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::CalibrationWarnings)
        .expect("apply repeats the calibration's warnings");
    assert!(
        w.message
            .contains("PRIOR_CONFLICT (the data do not fit the sensor model"),
        "{}",
        w.message
    );
    // a sound calibration is applied without it
    let good = calibrate(&rec, &opts).expect("calibrates");
    assert!(!good
        .calibration
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::PriorConflict));
    let applied = apply(&rec, &good.calibration).expect("applies");
    let repeated: Vec<&str> = good
        .calibration
        .warnings
        .iter()
        .map(|w| w.code.as_str())
        .collect();
    let again = applied
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::CalibrationWarnings);
    assert_eq!(again.is_some(), !repeated.is_empty(), "{repeated:?}");
}

/// `Recording`'s fields are public: a value edited into an invalid one (or deserialized from
/// JSON) is an error naming what is wrong, from every entry point; it used to panic (index out
/// of bounds) or calibrate into NaN positions without a word (R9).
#[test]
fn an_edited_or_deserialized_invalid_recording_is_an_error_not_a_panic() {
    let rec = sim_with(Scenario::PhoneCheck, 1, 10.0, 100.0, true);
    let opts = CalibrationOptions::default();
    let cal = calibrate(&rec, &opts).expect("calibrates").calibration;
    let mut short = rec.clone();
    short.acc.truncate(rec.len() - 1);
    let mut nan = rec.clone();
    nan.acc[10].y = f64::NAN;
    let mut back = rec.clone();
    back.t.swap(20, 21);
    let mut mag_short = rec.clone();
    if let Some(m) = mag_short.mag.as_mut() {
        m.truncate(100);
    }
    for (what, bad, code, needle) in [
        ("acc shorter", &short, ErrorCode::LengthMismatch, "acc has"),
        ("NaN", &nan, ErrorCode::NonFinite, "sample 10"),
        ("time back", &back, ErrorCode::NonMonotonicTime, "sample 21"),
        (
            "mag shorter",
            &mag_short,
            ErrorCode::LengthMismatch,
            "mag has 100",
        ),
    ] {
        let e = calibrate(bad, &opts).expect_err(what);
        assert_eq!(e.code, code, "{what}: {e}");
        assert!(e.to_string().contains(needle), "{what}: {e}");
        let e = imu_selfcal::calibrate_owned(bad.clone(), &opts).expect_err(what);
        assert_eq!(e.code, code, "{what}: {e}");
        assert_eq!(apply(bad, &cal).expect_err(what).code, code, "{what}");
        let mut copy = bad.clone();
        let e = imu_selfcal::apply_in_place(&mut copy, &cal).expect_err(what);
        assert_eq!(e.code, code, "{what}");
        // (Debug text: a NaN sample is not equal to itself)
        assert!(
            format!("{copy:?}") == format!("{bad:?}"),
            "{what}: left as it was"
        );
        assert_eq!(bad.validate().expect_err(what).code, code, "{what}");
    }
    // serde runs the checks of `Recording::new`; a valid one round-trips with its warnings
    let json = serde_json::to_string(&rec).expect("serialises");
    let back: Recording = serde_json::from_str(&json).expect("reads back");
    assert_eq!(back, rec);
    let e = serde_json::from_str::<Recording>(
        r#"{"t":[0,0.01,0.02],"acc":[[0,0,9.8]],"gyr":[[0,0,0],[0,0,0],[0,0,0]],"mag":null}"#,
    )
    .expect_err("lengths differ");
    assert!(e.to_string().contains("acc has 1 samples"), "{e}");
    // an empty value says its duration, not an overflow
    let empty = Recording {
        t: vec![],
        acc: vec![],
        gyr: vec![],
        mag: None,
        warnings: vec![],
    };
    assert_eq!(empty.duration(), 0.0);
    assert_eq!(
        empty.validate().expect_err("empty").code,
        ErrorCode::TooFewSamples
    );
}

/// `apply_in_place` is `apply` without the copy: the same signals and the same warnings
/// (it dropped `MAG_NOT_CALIBRATED` and `CALIBRATION_WARNINGS`, R9).
#[test]
fn apply_in_place_gives_what_apply_gives() {
    let six = sim_with(Scenario::WristWalk, 3, 20.0, 100.0, false);
    let opts = CalibrationOptions::default();
    let cal = calibrate(&six, &opts).expect("calibrates").calibration;
    let nine = sim_with(Scenario::WristWalk, 4, 20.0, 100.0, true);
    let copied = apply(&nine, &cal).expect("applies");
    let mut in_place = nine.clone();
    imu_selfcal::apply_in_place(&mut in_place, &cal).expect("applies");
    assert_eq!(in_place, copied);
    assert!(in_place
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::MagNotCalibrated));
}

/// A calibration file of another format version is said to be one (it used to be reported for
/// the first field this version lacks: "missing field `model`").
#[test]
fn a_calibration_of_another_version_is_named_as_such() {
    let e = Calibration::from_json(r#"{"version": 2, "parameters": []}"#).unwrap_err();
    assert_eq!(e.code, ErrorCode::InvalidCalibration);
    assert!(
        e.message
            .contains("calibration version 2 is not supported (expected 1)"),
        "{}",
        e.message
    );
    let e = Calibration::from_json(r#"{"version": "1.0"}"#).unwrap_err();
    assert!(
        e.message.contains("version \"1.0\" is not supported"),
        "{}",
        e.message
    );
}

/// The `ONE_POSE` advice: given when every rest is in one pose (a walk that starts and ends
/// standing), and not when the device rested in two poses.
#[test]
fn one_pose_advice_only_when_every_rest_is_in_one_pose() {
    let opts = CalibrationOptions::default();
    let advice = |rec: &Recording| {
        let r = calibrate(rec, &opts).expect("calibrates");
        r.summary
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::OnePose)
            .map(|w| w.message.clone())
    };
    // A torso walk: both rests standing, in the same pose.
    let walk = sim_with(Scenario::TorsoWalk, 1, 10.0, 100.0, true);
    let msg = advice(&walk).expect("a walk that starts and ends standing gets the advice");
    assert!(
        msg.starts_with("the 2 rest period(s) are all in one pose (gravity within "),
        "{msg}"
    );
    assert!(msg.contains("two or three other faces"), "{msg}");
    // It says what this recording left open: the bias σ across gravity and its position error
    // after 10 s (½σt²), and names only real parameters.
    let sigma: f64 = msg
        .split("known to ±")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .expect("the message gives the bias σ across gravity");
    assert!(sigma > 0.0 && sigma < 0.3, "{msg}");
    assert!(
        msg.contains(&format!(
            "about {:.1} m of position after 10 s",
            50.0 * sigma
        )),
        "{msg}"
    );
    if let Some(list) = msg
        .split("near their priors (σ over 90 % of the prior): ")
        .nth(1)
    {
        let names = imu_selfcal::params::param_names();
        for name in list.split(". ").next().unwrap_or("").split(", ") {
            assert!(names.iter().any(|n| n == name), "{name:?} in {msg}");
        }
    }
    // With the accelerometer bias held at its prior there is no σ to give (the covariance has a
    // placeholder there): the advice says nothing about it.
    let held = CalibrationOptions {
        estimate: imu_selfcal::options::EstimateBlocks {
            b_a: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let r = calibrate(&walk, &held).expect("calibrates");
    let msg = &r
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::OnePose)
        .expect("advice")
        .message;
    assert!(
        !msg.contains("known to ±") && msg.contains("two or three other faces"),
        "{msg}"
    );
    // A rotation that ends in another pose: the two rests see gravity far apart.
    let turned = pure_rotation(100.0);
    let g = |k: usize| turned.acc[k].normalize();
    let apart = g(0).angle_between(g(turned.len() - 1)).to_degrees();
    assert!(
        apart > 45.0,
        "the fixture's rests are only {apart:.1}° apart"
    );
    assert_eq!(advice(&turned), None);
}

/// `full` with the samples in `cut` (s) left out: a gap in its time stamps.
fn with_gap(full: &Recording, cut: std::ops::Range<f64>) -> Recording {
    let keep: Vec<usize> = (0..full.len())
        .filter(|&k| !cut.contains(&full.t[k]))
        .collect();
    let pick = |v: &[DVec3]| keep.iter().map(|&k| v[k]).collect::<Vec<_>>();
    Recording::new(
        keep.iter().map(|&k| full.t[k]).collect(),
        pick(&full.acc),
        pick(&full.gyr),
        full.mag.as_deref().map(pick),
    )
    .expect("a recording with a gap is valid")
}

/// A gap in the time stamps (the recording paused for 5 s in the middle of a walk): no
/// constraint crosses it and the trajectory is joined across it. Integrated through the gap
/// with one sample's rate, the walk used to end 1.1 km from where it started.
#[test]
fn a_gap_is_neither_integrated_through_nor_constrained_across() {
    let mut cfg = SimConfig::new(Scenario::TorsoWalk, 1);
    cfg.extra_rest_poses = 3;
    let full = simulate(&cfg)
        .expect("valid simulator configuration")
        .recording;
    let gap = with_gap(&full, 40.0..45.0);
    let opts = CalibrationOptions::default();
    let a = calibrate(&full, &opts).expect("calibrates");
    let b = calibrate(&gap, &opts).expect("calibrates with a gap");
    let w = b
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::Gap)
        .expect("GAP warning");
    assert!(
        w.message
            .contains("the positions after a gap carry its unknown displacement"),
        "{}",
        w.message
    );
    let end = |r: &imu_selfcal::CalibrationResult| *r.navigation.p.last().unwrap();
    // without the gap the walk returns to within metres of its start; 5 s of walking at
    // ~1.2 m/s are missing from the one with the gap
    eprintln!("end without gap {:?}, with gap {:?}", end(&a), end(&b));
    assert!(end(&b).length() < end(&a).length() + 10.0, "{:?}", end(&b));
    // the calibration itself is that of the rest of the data
    for i in 9..12 {
        let (x, y) = (a.calibration.model.x[i], b.calibration.model.x[i]);
        assert!((x - y).abs() < 2e-3, "gyro bias {i}: {x} vs {y}");
    }
}

/// A short gap at a high rate (70 ms at 285.7 Hz: a phone's sensor batch lost) is a gap for
/// the calibration too. The solver averages blocks of three samples, and on those averages the
/// gap was shorter than ten intervals: the recording warned of it, but every constraint crossed it.
#[test]
fn a_short_gap_at_a_high_rate_is_not_crossed_by_the_constraints() {
    let mut cfg = SimConfig::new(Scenario::TorsoWalk, 2);
    cfg.rate_hz = 285.714;
    cfg.duration_s = Some(30.0);
    let full = simulate(&cfg)
        .expect("valid simulator configuration")
        .recording;
    let gap = with_gap(&full, 20.0..20.07);
    let r = calibrate(&gap, &CalibrationOptions::default()).expect("calibrates with a gap");
    let w = r
        .summary
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::Gap)
        .expect("GAP warning");
    assert!(
        w.message.contains("no constraint crosses one"),
        "the solver did not see the gap: {}",
        w.message
    );
}

/// A calibration holds each value twice (`model.x` and `parameters[].value`) and a σ per
/// parameter; `from_json` accepted `sigma: []` (a later `sigma[i]` panicked) and an edit of
/// one copy only (the other was applied without a word). A prior set from Rust is checked by
/// `validate` (it failed as a singular adjustment, R9).
#[test]
fn a_calibration_whose_parts_disagree_is_refused() {
    let rec = sim_with(Scenario::PhoneCheck, 1, 10.0, 100.0, true);
    let cal = calibrate(&rec, &CalibrationOptions::default())
        .expect("calibrates")
        .calibration;
    let json: serde_json::Value = serde_json::from_str(&cal.to_json()).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = json.clone();
        f(&mut v);
        Calibration::from_json(&v.to_string())
    };
    assert!(edit(&|_| {}).is_ok());
    let e = edit(&|v| v["sigma"] = serde_json::json!([])).unwrap_err();
    assert_eq!(e.code, ErrorCode::InvalidCalibration);
    assert!(e.message.contains("sigma holds 0 values"), "{e}");
    let e = edit(&|v| v["parameters"][9]["value"] = serde_json::json!(1.0)).unwrap_err();
    assert!(
        e.message.contains("parameters[9]") && e.message.contains("model.x[9]"),
        "{e}"
    );
    let e =
        edit(&|v| v["parameters"] = serde_json::json!([v["parameters"][0].clone()])).unwrap_err();
    assert!(e.message.contains("holds 1 reports"), "{e}");
    // reports left out (a hand-made calibration) are fine
    assert!(edit(&|v| v["parameters"] = serde_json::json!([])).is_ok());
    // a prior from Rust
    let mut prior = cal.clone();
    prior.model.x[3] = f64::NAN;
    let opts = CalibrationOptions {
        prior: Some(Box::new(prior)),
        ..Default::default()
    };
    let e = opts.validate().unwrap_err();
    assert_eq!(e.code, ErrorCode::InvalidOptions);
    assert!(
        e.message.contains("`prior`") && e.message.contains("not finite"),
        "{e}"
    );
    assert_eq!(
        calibrate(&rec, &opts).unwrap_err().code,
        ErrorCode::InvalidOptions
    );
}

/// 4000 Hz is the highest supported rate, and stamps at exactly 4000 Hz are accepted (their
/// median interval rounds to a rate a hair above it: "4000.000 Hz; supported range is
/// 1–4000 Hz", R8).
#[test]
fn the_highest_supported_rate_is_accepted() {
    let n = 400;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / 4000.0).collect();
    let acc = vec![DVec3::new(0.0, 0.0, 9.81); n];
    let gyr: Vec<DVec3> = (0..n)
        .map(|k| DVec3::splat(1e-3 * (k % 7) as f64))
        .collect();
    assert!(Recording::new(t.clone(), acc.clone(), gyr.clone(), None).is_ok());
    let t: Vec<f64> = (0..n).map(|k| k as f64 / 4001.0).collect();
    let e = Recording::new(t, acc, gyr, None).unwrap_err();
    assert_eq!(e.code, ErrorCode::BadSampling);
}

/// R10's follow-ups: a recording deserialized with its `warnings` keeps them and gains the
/// checks' own (a file written before `MAG_STUCK` existed loaded without it); `detect_rest`
/// on an edited, invalid recording finds no rest instead of panicking; `apply` refuses a
/// calibration built in Rust with a non-finite value.
#[test]
fn r10_follow_ups() {
    let rec = sim_with(Scenario::PhoneCheck, 1, 10.0, 100.0, true);
    let mut m = rec.mag.clone().unwrap();
    let from = m.len() / 2;
    let held = m[from];
    m[from..].iter_mut().for_each(|v| *v = held);
    let stuck = Recording::new(rec.t.clone(), rec.acc.clone(), rec.gyr.clone(), Some(m)).unwrap();
    assert!(stuck
        .warnings
        .iter()
        .any(|w| w.code == WarningCode::MagStuck));
    let mut json: serde_json::Value = serde_json::to_value(&stuck).unwrap();
    json["warnings"] = serde_json::json!([{"code": "IMPORTED", "message": "kept"}]);
    let back: Recording = serde_json::from_value(json).unwrap();
    let codes: Vec<&str> = back.warnings.iter().map(|w| w.code.as_str()).collect();
    assert!(
        codes.contains(&"IMPORTED") && codes.contains(&"MAG_STUCK"),
        "{codes:?}"
    );
    let mut short = rec.clone();
    short.acc.truncate(10);
    let found = imu_selfcal::detect::detect_rest(&short, &Default::default(), 9.81);
    assert!(found.is_empty());
    let mut cal = calibrate(&rec, &CalibrationOptions::default())
        .unwrap()
        .calibration;
    cal.model.x[4] = f64::NAN;
    assert_eq!(
        apply(&rec, &cal).unwrap_err().code,
        ErrorCode::InvalidCalibration
    );
}

/// The first `n` samples of a 9-DoF phone check (seed 1), as a new recording.
fn phone_head(n: usize) -> Recording {
    let s = simulate(&SimConfig::new(Scenario::PhoneCheck, 1)).unwrap();
    let r = s.recording;
    Recording::new(
        r.t[..n].to_vec(),
        r.acc[..n].to_vec(),
        r.gyr[..n].to_vec(),
        r.mag.map(|m| m[..n].to_vec()),
    )
    .unwrap()
}

/// A relative magnetic span the recording cannot hold is an error naming it and the figures:
/// as the only span it left none and `calibrate` panicked (index out of bounds, robust or
/// not); beside a shorter one it was dropped without a word.
#[test]
fn a_magnetic_span_longer_than_the_recording_is_an_error_not_a_panic() {
    let rec = phone_head(400); // 3.99 s at 100 Hz
    for (spans, robust, at) in [
        (vec![5.0], true, "mag_spans_s[0]` = 5 s"),
        (vec![5.0], false, "mag_spans_s[0]` = 5 s"),
        (vec![0.01, 5.0], true, "mag_spans_s[1]` = 5 s"),
        (vec![3.996], true, "mag_spans_s[0]` = 3.996 s"),
    ] {
        let o = CalibrationOptions {
            mag_spans_s: spans.clone(),
            robust,
            ..Default::default()
        };
        let r = std::panic::catch_unwind(|| calibrate(&rec, &o));
        let r = r.unwrap_or_else(|_| panic!("{spans:?} (robust {robust}) panicked"));
        let e = r.expect_err("a span longer than the recording");
        assert_eq!(e.code, ErrorCode::InvalidOptions, "{e}");
        assert!(
            e.message.contains(at)
                && e.message
                    .contains("is not shorter than the recording (3.990 s)"),
            "{e}"
        );
    }
    // the longest span it holds is used; without the magnetometer the spans do not matter
    let o = CalibrationOptions {
        mag_spans_s: vec![3.99],
        ..Default::default()
    };
    assert!(calibrate(&rec, &o).is_ok());
    let o = CalibrationOptions {
        mag_spans_s: vec![5.0],
        use_magnetometer: false,
        ..Default::default()
    };
    assert!(calibrate(&rec, &o).is_ok());
}

/// With the magnetometer switched off, `calibrate`'s corrected recording passes the raw field
/// through: it says so as `apply` does (`MAG_NOT_CALIBRATED`), instead of a CSV labelled
/// calibrated holding the raw field. A calibrated magnetometer gets no such warning.
#[test]
fn an_uncalibrated_magnetometer_in_the_corrected_recording_is_named() {
    let rec = phone(1);
    let not_calibrated = |r: &Recording| {
        r.warnings
            .iter()
            .filter(|w| w.code == WarningCode::MagNotCalibrated)
            .count()
    };
    let off = CalibrationOptions {
        use_magnetometer: false,
        ..Default::default()
    };
    let r = calibrate(&rec, &off).expect("calibrates");
    assert_eq!(r.corrected.mag, rec.mag, "passed through");
    assert_eq!(not_calibrated(&r.corrected), 1);
    // the same warning as apply's, and calibrate_owned's the same as calibrate's
    let applied = apply(&rec, &r.calibration).unwrap();
    assert_eq!(
        r.corrected
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::MagNotCalibrated),
        applied
            .warnings
            .iter()
            .find(|w| w.code == WarningCode::MagNotCalibrated)
    );
    let owned = imu_selfcal::calibrate_owned(rec.clone(), &off).unwrap();
    assert_eq!(owned.corrected, r.corrected);
    let on = calibrate(&rec, &CalibrationOptions::default()).unwrap();
    assert_eq!(not_calibrated(&on.corrected), 0);
    // without a magnetometer there is nothing to warn about
    let six = sim_with(Scenario::PhoneCheck, 1, 10.0, 100.0, false);
    assert_eq!(not_calibrated(&calibrate(&six, &off).unwrap().corrected), 0);
}

/// `Calibration::from_json` refuses fields it does not know (a misspelt one was dropped), and
/// values no calibration has: a gravity or field magnitude below zero, negative noise, a bias
/// of 1e300 (applied as ±1e300). What the crate writes reads back unchanged.
#[test]
fn a_calibration_file_with_unknown_fields_or_impossible_values_is_refused() {
    let r = calibrate(&phone(1), &CalibrationOptions::default()).unwrap();
    let text = r.calibration.to_json();
    assert_eq!(Calibration::from_json(&text).unwrap(), r.calibration);
    // a 6-DoF one too (no field magnitude), and one without the optional fields
    let six = calibrate(
        &sim_with(Scenario::PhoneCheck, 1, 10.0, 100.0, false),
        &CalibrationOptions::default(),
    )
    .unwrap()
    .calibration;
    assert_eq!(Calibration::from_json(&six.to_json()).unwrap(), six);
    let base: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut old = base.clone();
    old.as_object_mut().unwrap().remove("warnings");
    old.as_object_mut().unwrap().remove("source");
    Calibration::from_json(&old.to_string()).unwrap();

    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = base.clone();
        f(&mut v);
        Calibration::from_json(&serde_json::to_string_pretty(&v).unwrap())
    };
    for (f, needles) in [
        (
            &(|v: &mut serde_json::Value| v["warning"] = serde_json::json!([]))
                as &dyn Fn(&mut serde_json::Value),
            &["unknown field `warning`"][..],
        ),
        (
            &|v| v["noise"]["accel"] = 0.1.into(),
            &["unknown field `accel`"],
        ),
        (&|v| v["source"]["hz"] = 100.into(), &["unknown field `hz`"]),
        (
            &|v| v["parameters"][0]["note"] = "x".into(),
            &["unknown field `note`"],
        ),
        (
            &|v| v["gravity"] = (-9.81).into(),
            &["gravity is -9.81", "9.7–9.9"],
        ),
        (
            &|v| v["mag_reference_ut"] = (-48.0).into(),
            &["mag_reference_ut is -48"],
        ),
        (
            &|v| v["noise"]["gyr"] = (-0.002).into(),
            &["noise.gyr is -0.002"],
        ),
        (&|v| v["noise"]["mag"] = (-1.0).into(), &["noise.mag is -1"]),
        (
            &|v| {
                v["model"]["x"][0] = 1e300.into();
                v["parameters"][0]["value"] = 1e300.into();
            },
            &["model.x[0] (b_a.x) is 1e300 m/s²: beyond ±100 m/s²"],
        ),
        (
            &|v| {
                v["model"]["x"][39] = (-2e5).into();
                v["parameters"][39]["value"] = (-2e5).into();
            },
            &["(o_m.x) is -2e5 µT: beyond ±10000 µT"],
        ),
    ] {
        let e = edit(f).expect_err(needles[0]);
        assert_eq!(e.code, ErrorCode::InvalidCalibration, "{e}");
        for n in needles {
            assert!(e.message.contains(n), "{n}: {e}");
        }
    }
}

/// Every type a user names to fill the options is at the crate root beside them.
#[test]
fn the_options_types_are_at_the_crate_root() {
    let o = CalibrationOptions {
        loop_closures: vec![imu_selfcal::LoopClosure {
            t_a: 1.0,
            t_b: 9.0,
            sigma_m: None,
        }],
        earth_field: Some(imu_selfcal::EarthField::new(49.0, 65.0)),
        glrt: imu_selfcal::GlrtOptions::default(),
        noise: imu_selfcal::NoiseOptions::default(),
        instability: imu_selfcal::InstabilityOptions::default(),
        rest: imu_selfcal::RestOptions::default(),
        prior_sigma: imu_selfcal::PriorSigmas::default(),
        estimate: imu_selfcal::EstimateBlocks::default(),
        ..Default::default()
    };
    o.validate().unwrap();
    let e: Error = std::io::Error::other("disk gone").into();
    assert_eq!((e.code, e.message.as_str()), (ErrorCode::Io, "disk gone"));
}
