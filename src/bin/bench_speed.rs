//! Native half of the speed benchmark (`npm run bench`, orchestrated by `bench/speed.mjs`).
//!
//! Subcommands (all output is one JSON object on stdout, so the orchestrator can parse it):
//!
//! - `gen --minutes M --seed S --out FILE`: simulate a walking (TorsoWalk) recording of exactly
//!   `M` minutes at 100 Hz, 9-DoF (the motion part is `M·60 − 2·REST_S` s between the two
//!   rests, so there are `M·6000 + 1` samples) and write it to `FILE` in the bench's binary
//!   format (below). The wasm side reads the same file, so both sides calibrate bit-identical
//!   samples.
//! - `run --input FILE --reps N [--floor-reps K] [--trace]`: calibrate the recording `N` times in this
//!   process with the default options and report, per run, the wall time of `calibrate()`,
//!   the solver's iterations and `summary.time_ms`, and the peak heap of the run; then time `K`
//!   passes of the floor (one read of every acc/gyr/mag component, summed), and report the
//!   process' `VmHWM`. `--trace` prints each stage's iterations with their times on stderr.
//!
//! Memory: a counting global allocator ([`Counting`]) keeps the bytes currently allocated and
//! their peak; before each run the peak is reset to the current level, so `peak_heap_bytes`
//! is the most heap the calibration held *above what was live before it* (the input recording
//! is live before and is not counted; the returned result, which is freed after the run, is);
//! `result_heap_bytes` is the part of it still held by the returned result.
//! `VmHWM` (peak resident set of the whole process, from `/proc/self/status`) is reported once,
//! at the end, for comparison; it includes the input, the allocator's slack and the binary.
//!
//! Binary format (little endian): `b"IMUSPD01"`, `u64` sample count `n`, `u64` has-mag flag
//! (0/1), then `t[n]`, `acc[3n]`, `gyr[3n]`, `mag[3n]` (if present) as `f64`, vectors
//! interleaved `x, y, z`. Units: s, m/s², rad/s, µT.
//!
//! Everything runs locally; nothing is sent anywhere.

use glam::DVec3;
use imu_selfcal::sim::{self, Scenario, SimConfig};
use imu_selfcal::{calibrate_with_progress, CalibrationOptions, Error, ErrorCode, Recording};
use serde_json::{json, Value};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// File magic of the bench's binary recording format.
const MAGIC: &[u8; 8] = b"IMUSPD01";
/// Sampling rate of the benchmark recordings (Hz).
const RATE_HZ: f64 = 100.0;

/// The system allocator with a count of the bytes in use and their peak (bytes).
struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn note_alloc(size: usize) {
    let now = CURRENT.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded unchanged to `System`; the counters are only statistics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            note_alloc(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            note_alloc(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
            note_alloc(new_size);
        }
        p
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn bad_args(msg: impl Into<String>) -> Error {
    Error::new(ErrorCode::InvalidOptions, msg)
}

/// The value following `--name` in `args`, if any.
fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn arg_num(args: &[String], name: &str, default: Option<f64>) -> Result<f64, Error> {
    match arg(args, name) {
        Some(s) => s
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| bad_args(format!("{name} must be a positive number, got '{s}'"))),
        None => default.ok_or_else(|| bad_args(format!("{name} is required"))),
    }
}

/// Simulate the benchmark recording of `minutes` minutes (walking, 100 Hz, 9-DoF).
fn simulate(minutes: f64, seed: u64) -> Result<Recording, Error> {
    let motion_s = minutes * 60.0 - 2.0 * sim::REST_S;
    let cfg = SimConfig {
        duration_s: Some(motion_s),
        rate_hz: RATE_HZ,
        ..SimConfig::new(Scenario::TorsoWalk, seed)
    };
    cfg.validate()?;
    Ok(sim::simulate(&cfg)?.recording)
}

fn push_f64s(out: &mut Vec<u8>, xs: impl Iterator<Item = f64>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn flat(v: &[DVec3]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flat_map(|p| [p.x, p.y, p.z])
}

/// Serialise a recording in the bench's binary format.
fn encode(rec: &Recording) -> Vec<u8> {
    let n = rec.len();
    let per = if rec.has_mag() { 10 } else { 7 };
    let mut out = Vec::with_capacity(24 + 8 * per * n);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(n as u64).to_le_bytes());
    out.extend_from_slice(&(rec.has_mag() as u64).to_le_bytes());
    push_f64s(&mut out, rec.t.iter().copied());
    push_f64s(&mut out, flat(&rec.acc));
    push_f64s(&mut out, flat(&rec.gyr));
    if let Some(m) = &rec.mag {
        push_f64s(&mut out, flat(m));
    }
    out
}

/// Parse the bench's binary format; errors name the file and what is wrong.
fn decode(bytes: &[u8], file: &str) -> Result<Recording, Error> {
    let fail = |msg: String| Error::new(ErrorCode::Parse, format!("{file}: {msg}"));
    if bytes.len() < 24 || &bytes[..8] != MAGIC {
        return Err(Error::new(
            ErrorCode::UnknownFormat,
            format!("{file}: not a bench recording (magic IMUSPD01 missing)"),
        ));
    }
    let word = |i: usize| -> u64 {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[i..i + 8]);
        u64::from_le_bytes(b)
    };
    let n = usize::try_from(word(8)).map_err(|_| fail("sample count overflows".into()))?;
    let has_mag = word(16) == 1;
    let per = if has_mag { 10 } else { 7 };
    let need = n
        .checked_mul(8 * per)
        .and_then(|b| b.checked_add(24))
        .ok_or_else(|| fail(format!("sample count {n} overflows")))?;
    if bytes.len() != need {
        return Err(fail(format!(
            "{} bytes, expected {need} for {n} samples",
            bytes.len()
        )));
    }
    let mut vals = bytes[24..].chunks_exact(8).map(|c| {
        let mut b = [0u8; 8];
        b.copy_from_slice(c);
        f64::from_le_bytes(b)
    });
    let t: Vec<f64> = vals.by_ref().take(n).collect();
    let mut vecs = |count: usize| -> Vec<DVec3> {
        (0..count)
            .map(|_| {
                let x = vals.next().unwrap_or(f64::NAN);
                let y = vals.next().unwrap_or(f64::NAN);
                let z = vals.next().unwrap_or(f64::NAN);
                DVec3::new(x, y, z)
            })
            .collect()
    };
    let acc = vecs(n);
    let gyr = vecs(n);
    let mag = has_mag.then(|| vecs(n));
    Recording::new(t, acc, gyr, mag)
}

/// The floor any method pays: read every acc/gyr/mag component once (one serial sum, the
/// same loop as the wasm side's floor module).
fn floor_pass(rec: &Recording) -> f64 {
    let mut s = 0.0;
    // One plain loop per sensor (a chained iterator adds a branch per element).
    for sensor in [Some(&rec.acc), Some(&rec.gyr), rec.mag.as_ref()]
        .into_iter()
        .flatten()
    {
        for v in sensor {
            s += v.x;
            s += v.y;
            s += v.z;
        }
    }
    s
}

/// CPU time this thread has run (ms), from `/proc/thread-self/schedstat` (ns resolution); on a
/// shared machine it separates the work done from the time spent waiting for a core.
fn thread_cpu_ms() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-6)
}

/// `VmHWM` (peak resident set) of this process in bytes, if /proc is available.
fn vm_hwm_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    match xs.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => xs[n / 2],
        n => 0.5 * (xs[n / 2 - 1] + xs[n / 2]),
    }
}

fn cmd_gen(args: &[String]) -> Result<Value, Error> {
    let minutes = arg_num(args, "--minutes", None)?;
    let seed = arg_num(args, "--seed", Some(1.0))? as u64;
    let out = arg(args, "--out").ok_or_else(|| bad_args("--out FILE is required"))?;
    let t0 = Instant::now();
    let rec = simulate(minutes, seed)?;
    let sim_ms = t0.elapsed().as_secs_f64() * 1e3;
    let bytes = encode(&rec);
    std::fs::write(out, &bytes)
        .map_err(|e| Error::new(ErrorCode::Io, format!("writing {out}: {e}")))?;
    Ok(json!({
        "file": out, "minutes": minutes, "seed": seed, "samples": rec.len(),
        "duration_s": rec.duration(), "bytes": bytes.len(), "simulate_ms": sim_ms,
    }))
}

fn cmd_run(args: &[String]) -> Result<Value, Error> {
    let input = arg(args, "--input").ok_or_else(|| bad_args("--input FILE is required"))?;
    let reps = arg_num(args, "--reps", Some(3.0))? as usize;
    let floor_reps = arg_num(args, "--floor-reps", Some(21.0))? as usize;
    let trace = args.iter().any(|a| a == "--trace");
    let bytes = std::fs::read(Path::new(input))
        .map_err(|e| Error::new(ErrorCode::Io, format!("reading {input}: {e}")))?;
    let rec = decode(&bytes, input)?;
    drop(bytes);
    let opts = CalibrationOptions::default();
    let mut runs = Vec::new();
    for _ in 0..reps.max(1) {
        let live_before = CURRENT.load(Ordering::Relaxed);
        PEAK.store(live_before, Ordering::Relaxed);
        let c0 = thread_cpu_ms();
        let t0 = Instant::now();
        // `--trace`: each progress event (stage, iteration, cost) with its time, on stderr
        let mut last = None;
        let result = calibrate_with_progress(black_box(&rec), &opts, &mut |p| {
            if trace {
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                if last != Some((p.stage, p.iteration)) {
                    eprintln!(
                        "{ms:9.1} ms  {:?} {} cost {:.6e}",
                        p.stage, p.iteration, p.cost
                    );
                }
                last = Some((p.stage, p.iteration));
            }
            true
        })?;
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        let cpu_ms = thread_cpu_ms().zip(c0).map(|(b, a)| b - a);
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(live_before);
        // What the returned result holds (corrected recording, navigation, …); the rest of
        // the peak is working memory freed before `calibrate` returned.
        let result_bytes = CURRENT.load(Ordering::Relaxed).saturating_sub(live_before);
        let s = &result.summary;
        runs.push(json!({
            "wall_ms": wall_ms, "cpu_ms": cpu_ms, "iterations": s.iterations, "solver_time_ms": s.time_ms,
            "solver_samples": s.solver_samples, "termination": s.termination,
            "final_cost": s.final_cost, "passes": s.passes,
            "gradient_only_passes": s.gradient_only_passes, "peak_heap_bytes": peak, "result_heap_bytes": result_bytes,
        }));
        drop(black_box(result));
    }
    let mut floor_ms = Vec::new();
    let mut sink = 0.0;
    for _ in 0..floor_reps.max(1) {
        let t0 = Instant::now();
        sink += floor_pass(black_box(&rec));
        floor_ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    Ok(json!({
        "file": input, "samples": rec.len(), "has_mag": rec.has_mag(),
        "input_bytes": (rec.t.len() * 8) + 24 * (rec.acc.len() + rec.gyr.len()
            + rec.mag.as_ref().map_or(0, Vec::len)),
        "runs": runs,
        "floor": { "median_ms": median(floor_ms.clone()), "reps": floor_ms.len(),
                   "values_read": 3 * (rec.acc.len() + rec.gyr.len()
                       + rec.mag.as_ref().map_or(0, Vec::len)),
                   "checksum": black_box(sink) / floor_ms.len() as f64 },
        "vm_hwm_bytes": vm_hwm_bytes(),
    }))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = match args.first().map(String::as_str) {
        Some("gen") => cmd_gen(&args[1..]),
        Some("run") => cmd_run(&args[1..]),
        _ => Err(bad_args(
            "usage: bench_speed gen --minutes M [--seed S] --out FILE | \
             bench_speed run --input FILE [--reps N] [--floor-reps K]",
        )),
    };
    match out {
        Ok(v) => println!("{v}"),
        Err(e) => {
            eprintln!("bench_speed: {e}");
            std::process::exit(2);
        }
    }
}
