//! The wasm-bindgen layer: typed arrays and plain objects in, typed arrays and plain objects
//! out. It holds no state and no logic of its own beyond converting between JS values and the
//! crate's types (units, axis layouts, DeviceMotion conventions); everything else is plain Rust.
//!
//! # Data passed across the boundary
//!
//! A *recording* crosses the boundary as a plain object (no wasm-side handle, so nothing to
//! free, and it can be posted to a Web Worker as is):
//!
//! ```text
//! { t: Float64Array (s), acc: Float64Array (3n, interleaved x,y,z, m/s²),
//!   gyr: Float64Array (3n, rad/s), mag: Float64Array (3n, µT) | null, warnings: [...] }
//! ```
//!
//! Inputs accept `Float64Array`, `Float32Array` (any typed array) or arrays of numbers, each
//! sensor either interleaved (`[x0,y0,z0,x1,…]`) or per axis (`{x, y, z}` or `[x, y, z]`).
//!
//! # Errors
//!
//! Every entry point returns a JS `Error` with a stable `code` property (the
//! [`imu_selfcal::ErrorCode`] string, e.g. `"NON_FINITE"`), a message naming the problem and where
//! it is, and `file` / `line` / `column` / `sample` properties when known. Every entry point
//! runs inside `catch_unwind`; a panic becomes an `Error` with code `"INTERNAL"`. (On
//! `wasm32-unknown-unknown` the standard library is built with `panic=abort`, so a panic traps
//! instead of unwinding; the panic hook records the message, [`take_panic_message`] hands it
//! to the JS façade, which turns the trap into the same `INTERNAL` error.)
//!
//! # DeviceMotionEvent conventions ([`recording_from_device_motion`])
//!
//! - `accelerationIncludingGravity` (m/s²): the W3C specification's convention is that a device
//!   lying flat, screen up, reads `z ≈ +9.81` — the same as this crate's (specific force, +g
//!   up at rest), so it is used as is. Some browsers (older iOS Safari) report the opposite
//!   sign; pass `accelerationSign: -1` for them.
//! - `rotationRate` (deg/s): `alpha` is the rate about the device z axis, `beta` about x,
//!   `gamma` about y, so `gyr = (beta, gamma, alpha)·π/180` rad/s. Pass
//!   `rotationRateUnit: "rad/s"` for the few old browsers that reported rad/s.
//! - Time: `timeStamp` (ms) when it is strictly increasing, otherwise the running sum of
//!   `interval` (ms; the spec's interval between events).

use glam::{DQuat, DVec3};
use imu_selfcal::calibration::{Calibration, CalibrationResult, Heading, Navigation, Progress};
use imu_selfcal::error::{Error, ErrorCode};
use imu_selfcal::options::CalibrationOptions;
use imu_selfcal::recording::{Recording, Stream, Warning};
use js_sys::{Array, Float32Array, Float64Array, Function, Object, Reflect, Uint8Array};
use serde::Serialize;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

type JsResult<T> = std::result::Result<T, JsValue>;

static HOOK: Once = Once::new();
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Install the panic hook: log to the console (console_error_panic_hook) and remember the
/// message so that the façade can report it in an `INTERNAL` error.
fn install_hook() {
    HOOK.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            if let Ok(mut slot) = LAST_PANIC.lock() {
                *slot = Some(info.to_string());
            }
            console_error_panic_hook::hook(info);
        }));
    });
}

#[wasm_bindgen(start)]
fn start() {
    install_hook();
}

/// The message of the last Rust panic (if any), cleared by reading it.
#[wasm_bindgen(js_name = takePanicMessage)]
pub fn take_panic_message() -> Option<String> {
    LAST_PANIC.lock().ok().and_then(|mut s| s.take())
}

/// Convert a crate error into a JS `Error` with `code`, `file`, `line`, `column`, `sample`.
fn js_error(e: &Error) -> JsValue {
    let full = e.to_string();
    // Display is "CODE: location: message"; the code is a property of its own.
    let prefix = format!("{}: ", e.code.as_str());
    let msg = full.strip_prefix(&prefix).unwrap_or(&full);
    let err = js_sys::Error::new(msg);
    err.set_name("ImuSelfcalError");
    let o: &JsValue = err.as_ref();
    let _ = Reflect::set(o, &"code".into(), &e.code.as_str().into());
    if let Some(f) = &e.file {
        let _ = Reflect::set(o, &"file".into(), &f.into());
    }
    for (k, v) in [("line", e.line), ("column", e.column), ("sample", e.sample)] {
        if let Some(v) = v {
            let _ = Reflect::set(o, &k.into(), &(v as f64).into());
        }
    }
    err.into()
}

fn err(code: ErrorCode, msg: impl Into<String>) -> JsValue {
    js_error(&Error::new(code, msg))
}

fn opt_err(msg: impl Into<String>) -> JsValue {
    err(ErrorCode::InvalidOptions, msg)
}

/// Run an entry point with the panic hook installed and panics caught.
fn guard<T>(f: impl FnOnce() -> JsResult<T>) -> JsResult<T> {
    install_hook();
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(err(
                ErrorCode::Internal,
                format!("internal error (a bug in imu-selfcal, please report it): {what}"),
            ))
        }
    }
}

fn to_js<T: Serialize + ?Sized>(v: &T) -> JsResult<JsValue> {
    // json_compatible: maps become plain objects, NaN/None become null.
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| err(ErrorCode::Internal, format!("serialising a result: {e}")))
}

fn get(o: &JsValue, key: &str) -> JsValue {
    if o.is_object() {
        Reflect::get(o, &key.into()).unwrap_or(JsValue::UNDEFINED)
    } else {
        JsValue::UNDEFINED
    }
}

fn present(v: &JsValue) -> bool {
    !(v.is_undefined() || v.is_null())
}

/// Reject a key of the plain object `o` that is not in `allowed`: a misspelt one (`gyro` for
/// `gyr`, `duration_s` for `duration`) would otherwise be skipped and its default used in
/// silence. `what` names the object in the message. Undefined and null pass (the defaults);
/// anything else that is not a plain object (a number, a string, an array, a function) is an
/// error saying what was expected.
fn check_keys(o: &JsValue, allowed: &[&str], what: &str) -> JsResult<()> {
    if !present(o) {
        return Ok(());
    }
    // `simulate('torso_walk', 5)` read nothing from the 5 and ran the defaults.
    if !o.is_object() || is_array_like(o) || o.is_function() {
        let kind = if o.is_function() {
            "a function".to_string()
        } else if is_array_like(o) {
            "an array".to_string()
        } else {
            format!("a {}", o.js_typeof().as_string().unwrap_or_default())
        };
        return Err(opt_err(format!(
            "{what} must be an object {{{}}}, got {kind}",
            allowed.join(", ")
        )));
    }
    for key in Object::keys(o.unchecked_ref::<Object>()).iter() {
        let key = key.as_string().unwrap_or_default();
        if !allowed.contains(&key.as_str()) {
            return Err(opt_err(imu_selfcal::json_input::unknown_field(
                what, &key, allowed,
            )));
        }
    }
    Ok(())
}

fn set(o: &Object, key: &str, v: impl Into<JsValue>) {
    let _ = Reflect::set(o, &key.into(), &v.into());
}

fn opt_f64(o: &JsValue, key: &str) -> JsResult<Option<f64>> {
    let v = get(o, key);
    if !present(&v) {
        return Ok(None);
    }
    v.as_f64()
        .map(Some)
        .ok_or_else(|| opt_err(format!("`{key}` must be a number")))
}

/// `gravity` of `what`'s options (m/s², default standard gravity), in the range calibration
/// options accept: a metric scored with another planet's gravity is a silent wrong answer.
fn opt_gravity(o: &JsValue, what: &str) -> JsResult<f64> {
    let g = opt_f64(o, "gravity")?.unwrap_or(imu_selfcal::recording::STANDARD_GRAVITY);
    if !(9.7..=9.9).contains(&g) {
        return Err(opt_err(format!(
            "{what} options: `gravity` must be the local gravity in m/s^2 (9.7–9.9), got {g}"
        )));
    }
    Ok(g)
}

fn opt_str(o: &JsValue, key: &str) -> JsResult<Option<String>> {
    let v = get(o, key);
    if !present(&v) {
        return Ok(None);
    }
    v.as_string()
        .map(Some)
        .ok_or_else(|| opt_err(format!("`{key}` must be a string")))
}

fn is_array_like(v: &JsValue) -> bool {
    Array::is_array(v)
        || v.is_instance_of::<Float64Array>()
        || v.is_instance_of::<Float32Array>()
        || ArrayBufferViewCheck::is_typed_array(v)
}

/// Helper to recognise any typed array (Int16Array from a raw sensor dump, …).
struct ArrayBufferViewCheck;
impl ArrayBufferViewCheck {
    fn is_typed_array(v: &JsValue) -> bool {
        v.is_object() && js_sys::ArrayBuffer::is_view(v) && !v.is_instance_of::<js_sys::DataView>()
    }
}

/// Numbers from a typed array or an array of numbers.
fn numbers(v: &JsValue, what: &str) -> JsResult<Vec<f64>> {
    if v.is_instance_of::<Float64Array>() {
        return Ok(v.unchecked_ref::<Float64Array>().to_vec());
    }
    if ArrayBufferViewCheck::is_typed_array(v) {
        // Float32Array, Int16Array, …: widen through a Float64Array copy.
        return Ok(Float64Array::new(v).to_vec());
    }
    if Array::is_array(v) {
        let a: &Array = v.unchecked_ref();
        let mut out = Vec::with_capacity(a.length() as usize);
        for (i, x) in a.iter().enumerate() {
            match x.as_f64() {
                Some(f) => out.push(f),
                None if x.is_null() => out.push(f64::NAN),
                None => {
                    return Err(js_error(
                        &Error::new(
                            ErrorCode::InvalidOptions,
                            format!("`{what}[{i}]` is not a number"),
                        )
                        .at_sample(i),
                    ))
                }
            }
        }
        return Ok(out);
    }
    Err(opt_err(format!(
        "`{what}` must be a Float64Array, Float32Array or an array of numbers"
    )))
}

/// A sensor's vectors: interleaved `[x0,y0,z0,…]`, or per axis `{x,y,z}` / `[x,y,z]`.
fn vectors(v: &JsValue, what: &str) -> JsResult<Vec<DVec3>> {
    let per_axis: Option<[JsValue; 3]> = if Array::is_array(v) {
        let a: &Array = v.unchecked_ref();
        if a.length() == 3 && is_array_like(&a.get(0)) {
            Some([a.get(0), a.get(1), a.get(2)])
        } else {
            None
        }
    } else if !is_array_like(v) && v.is_object() && present(&get(v, "x")) {
        Some([get(v, "x"), get(v, "y"), get(v, "z")])
    } else {
        None
    };
    if let Some([x, y, z]) = per_axis {
        let x = numbers(&x, &format!("{what}.x"))?;
        let y = numbers(&y, &format!("{what}.y"))?;
        let z = numbers(&z, &format!("{what}.z"))?;
        if x.len() != y.len() || x.len() != z.len() {
            return Err(err(
                ErrorCode::LengthMismatch,
                format!(
                    "`{what}` axes have different lengths: x {}, y {}, z {}",
                    x.len(),
                    y.len(),
                    z.len()
                ),
            ));
        }
        return Ok((0..x.len()).map(|i| DVec3::new(x[i], y[i], z[i])).collect());
    }
    if !present(v) {
        return Err(err(
            ErrorCode::MissingColumn,
            format!("`{what}` is missing"),
        ));
    }
    let flat = numbers(v, what)?;
    if flat.len() % 3 != 0 {
        return Err(err(
            ErrorCode::LengthMismatch,
            format!(
                "`{what}` holds {} numbers, not a multiple of 3 (interleaved x,y,z)",
                flat.len()
            ),
        ));
    }
    Ok(flat
        .chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect())
}

fn f64_array(v: &[f64]) -> Float64Array {
    Float64Array::from(v)
}

fn flat3(v: &[DVec3]) -> Float64Array {
    let mut out = Vec::with_capacity(v.len() * 3);
    for x in v {
        out.extend_from_slice(&[x.x, x.y, x.z]);
    }
    Float64Array::from(&out[..])
}

/// Unit factors to SI (s, m/s², rad/s, µT).
fn time_factor(unit: Option<String>) -> JsResult<f64> {
    Ok(match unit.as_deref().unwrap_or("s") {
        "s" => 1.0,
        "ms" => 1e-3,
        "us" | "µs" => 1e-6,
        "ns" => 1e-9,
        u => return Err(opt_err(format!("unknown time unit `{u}` (s, ms, us, ns)"))),
    })
}
fn acc_factor(unit: Option<String>) -> JsResult<f64> {
    Ok(match unit.as_deref().unwrap_or("m/s^2") {
        "m/s^2" | "m/s2" | "mps2" | "m/s²" => 1.0,
        "g" => imu_selfcal::recording::STANDARD_GRAVITY,
        u => {
            return Err(opt_err(format!(
                "unknown accelerometer unit `{u}` (m/s^2, g)"
            )))
        }
    })
}
fn gyr_factor(unit: Option<String>) -> JsResult<f64> {
    Ok(match unit.as_deref().unwrap_or("rad/s") {
        "rad/s" | "radps" => 1.0,
        "deg/s" | "dps" | "°/s" => std::f64::consts::PI / 180.0,
        u => {
            return Err(opt_err(format!(
                "unknown gyroscope unit `{u}` (rad/s, deg/s)"
            )))
        }
    })
}
fn mag_factor(unit: Option<String>) -> JsResult<f64> {
    Ok(match unit.as_deref().unwrap_or("uT") {
        "uT" | "µT" => 1.0,
        "mT" => 1e3,
        "nT" => 1e-3,
        "mG" => 0.1,
        "G" | "gauss" => 100.0,
        "T" => 1e6,
        u => {
            return Err(opt_err(format!(
                "unknown magnetometer unit `{u}` (uT, mT, nT, T, G, mG)"
            )))
        }
    })
}

fn scaled(v: Vec<DVec3>, k: f64) -> Vec<DVec3> {
    if k == 1.0 {
        v
    } else {
        v.into_iter().map(|x| x * k).collect()
    }
}

/// A recording as the plain object described in the module docs.
fn recording_to_js(r: &Recording) -> JsResult<JsValue> {
    let o = Object::new();
    set(&o, "t", f64_array(&r.t));
    set(&o, "acc", flat3(&r.acc));
    set(&o, "gyr", flat3(&r.gyr));
    match &r.mag {
        Some(m) => set(&o, "mag", flat3(m)),
        None => set(&o, "mag", JsValue::NULL),
    }
    set(&o, "warnings", to_js(&r.warnings)?);
    Ok(o.into())
}

/// Read back a recording object (validated again: it may come from anywhere).
fn recording_from_js(v: &JsValue) -> JsResult<Recording> {
    if !v.is_object() {
        return Err(opt_err(
            "expected a recording object {t, acc, gyr, mag?} (see Recording.fromArrays)",
        ));
    }
    let t = numbers(&get(v, "t"), "t")?;
    let acc = vectors(&get(v, "acc"), "acc")?;
    let gyr = vectors(&get(v, "gyr"), "gyr")?;
    let m = get(v, "mag");
    let mag = if present(&m) {
        Some(vectors(&m, "mag")?)
    } else {
        None
    };
    let mut rec = Recording::new(t, acc, gyr, mag).map_err(|e| js_error(&e))?;
    // Keep the warnings found when the recording was first built (resampling, import report).
    let w = get(v, "warnings");
    if present(&w) {
        if let Ok(ws) = serde_wasm_bindgen::from_value::<Vec<Warning>>(w) {
            let fresh = std::mem::take(&mut rec.warnings);
            rec.warnings = ws;
            for f in fresh {
                if !rec.warnings.iter().any(|x| x.code == f.code) {
                    rec.warnings.push(f);
                }
            }
        }
    }
    Ok(rec)
}

/// Build a recording from arrays on one time base.
///
/// `input`: `{t, acc, gyr, mag?}`; `units` (optional): `{time: "s"|"ms"|"us"|"ns",
/// acc: "m/s^2"|"g", gyr: "rad/s"|"deg/s", mag: "uT"|"nT"|"mG"|"G"}`.
#[wasm_bindgen(js_name = recordingFromArrays)]
pub fn recording_from_arrays(input: JsValue, units: JsValue) -> JsResult<JsValue> {
    guard(|| {
        if !input.is_object() {
            return Err(opt_err("expected an object {t, acc, gyr, mag?}"));
        }
        // `warnings`: a Recording passed back in keeps its shape.
        check_keys(&input, &["t", "acc", "gyr", "mag", "warnings"], "input")?;
        check_keys(&units, &["time", "acc", "gyr", "mag"], "units")?;
        let kt = time_factor(opt_str(&units, "time")?)?;
        let ka = acc_factor(opt_str(&units, "acc")?)?;
        let kg = gyr_factor(opt_str(&units, "gyr")?)?;
        let km = mag_factor(opt_str(&units, "mag")?)?;
        let t: Vec<f64> = numbers(&get(&input, "t"), "t")?
            .into_iter()
            .map(|x| x * kt)
            .collect();
        let acc = scaled(vectors(&get(&input, "acc"), "acc")?, ka);
        let gyr = scaled(vectors(&get(&input, "gyr"), "gyr")?, kg);
        let m = get(&input, "mag");
        let mag = if present(&m) {
            Some(scaled(vectors(&m, "mag")?, km))
        } else {
            None
        };
        let rec = Recording::new(t, acc, gyr, mag).map_err(|e| js_error(&e))?;
        recording_to_js(&rec)
    })
}

fn stream_from_js(v: &JsValue, name: &str, kt: f64, kv: f64) -> JsResult<Stream> {
    if !v.is_object() {
        return Err(err(
            ErrorCode::MissingColumn,
            format!("the `{name}` stream {{t, values}} is missing"),
        ));
    }
    check_keys(
        v,
        &["t", "values", "x", "y", "z", "timeUnit"],
        &format!("input.{name}"),
    )?;
    let kt = match opt_str(v, "timeUnit")? {
        Some(u) => time_factor(Some(u))?,
        None => kt,
    };
    let t: Vec<f64> = numbers(&get(v, "t"), &format!("{name}.t"))?
        .into_iter()
        .map(|x| x * kt)
        .collect();
    let vals = get(v, "values");
    let vals = if present(&vals) { vals } else { v.clone() };
    let values = scaled(vectors(&vals, &format!("{name}.values"))?, kv);
    Ok(Stream { t, v: values })
}

/// Build a recording from one stream per sensor, each with its own timestamps, resampled onto
/// a uniform time base (linear interpolation over the common interval).
///
/// `input`: `{acc: {t, values | x,y,z}, gyr: {...}, mag?: {...}, rateHz?, timeUnit?, units?}`
/// where `values` is interleaved or per axis, `timeUnit` is "s" (default), "ms", "us", "ns"
/// (the Generic Sensor API's `timestamp` is in ms), `units` as in [`recording_from_arrays`].
#[wasm_bindgen(js_name = recordingFromStreams)]
pub fn recording_from_streams(input: JsValue) -> JsResult<JsValue> {
    guard(|| {
        if !input.is_object() {
            return Err(opt_err("expected an object {acc, gyr, mag?, rateHz?}"));
        }
        let units = get(&input, "units");
        check_keys(
            &input,
            &["acc", "gyr", "mag", "rateHz", "timeUnit", "units"],
            "input",
        )?;
        // The time unit is the input's `timeUnit`, not a member of `units`.
        check_keys(&units, &["acc", "gyr", "mag"], "input.units")?;
        let kt = time_factor(opt_str(&input, "timeUnit")?)?;
        let ka = acc_factor(opt_str(&units, "acc")?)?;
        let kg = gyr_factor(opt_str(&units, "gyr")?)?;
        let km = mag_factor(opt_str(&units, "mag")?)?;
        let acc = stream_from_js(&get(&input, "acc"), "acc", kt, ka)?;
        let gyr = stream_from_js(&get(&input, "gyr"), "gyr", kt, kg)?;
        let m = get(&input, "mag");
        let mag = if present(&m) {
            Some(stream_from_js(&m, "mag", kt, km)?)
        } else {
            None
        };
        let rate = opt_f64(&input, "rateHz")?;
        let rec =
            Recording::from_streams(&acc, &gyr, mag.as_ref(), rate).map_err(|e| js_error(&e))?;
        recording_to_js(&rec)
    })
}

/// Build a recording from `DeviceMotionEvent`s (see the module docs for the conventions).
///
/// `input`: `{timeStamp: ms[], interval?: ms[], acc: interleaved accelerationIncludingGravity
/// (m/s²), rotationRate: interleaved [alpha, beta, gamma] (deg/s), accelerationSign?: 1 | -1,
/// rotationRateUnit?: "deg/s" | "rad/s", mag?: {t (ms), values (µT)}, rateHz?}`.
/// A magnetometer stream (Generic Sensor `Magnetometer`) may be added; the result is
/// resampled onto a uniform base when the events are irregular or a magnetometer is given.
#[wasm_bindgen(js_name = recordingFromDeviceMotion)]
pub fn recording_from_device_motion(input: JsValue) -> JsResult<JsValue> {
    guard(|| {
        if !input.is_object() {
            return Err(opt_err(
                "expected an object {timeStamp, interval, acc, rotationRate}",
            ));
        }
        check_keys(
            &input,
            &[
                "timeStamp",
                "interval",
                "acc",
                "rotationRate",
                "accelerationSign",
                "rotationRateUnit",
                "rateHz",
                "mag",
            ],
            "input",
        )?;
        let acc = vectors(&get(&input, "acc"), "acc")?;
        let rot = vectors(&get(&input, "rotationRate"), "rotationRate")?;
        let n = acc.len();
        if rot.len() != n {
            return Err(err(
                ErrorCode::LengthMismatch,
                format!(
                    "{n} accelerationIncludingGravity samples but {} rotationRate samples",
                    rot.len()
                ),
            ));
        }
        let sign = opt_f64(&input, "accelerationSign")?.unwrap_or(1.0);
        if sign != 1.0 && sign != -1.0 {
            return Err(opt_err(format!(
                "`accelerationSign` must be 1 or -1, got {sign}"
            )));
        }
        let kg = match opt_str(&input, "rotationRateUnit")?.as_deref() {
            None | Some("deg/s") => std::f64::consts::PI / 180.0,
            Some("rad/s") => 1.0,
            Some(u) => {
                return Err(opt_err(format!(
                    "unknown rotationRateUnit `{u}` (deg/s, rad/s)"
                )))
            }
        };
        let ts = get(&input, "timeStamp");
        let stamps = if present(&ts) {
            numbers(&ts, "timeStamp")?
        } else {
            Vec::new()
        };
        let iv = get(&input, "interval");
        let intervals = if present(&iv) {
            numbers(&iv, "interval")?
        } else {
            Vec::new()
        };
        let increasing = |v: &[f64]| {
            v.len() == n && v.windows(2).all(|w| w[1] > w[0]) && v.iter().all(|x| x.is_finite())
        };
        let t: Vec<f64> = if increasing(&stamps) {
            stamps.iter().map(|x| (x - stamps[0]) * 1e-3).collect()
        } else if intervals.len() == n {
            // interval[k] is the time since the previous event (ms).
            let mut acc_t = 0.0;
            let mut out = Vec::with_capacity(n);
            for (k, dt) in intervals.iter().enumerate() {
                if k > 0 {
                    if !(dt.is_finite() && *dt > 0.0) {
                        return Err(js_error(
                            &Error::new(
                                ErrorCode::NonMonotonicTime,
                                format!("event {k}: interval is {dt} ms, must be positive"),
                            )
                            .at_sample(k),
                        ));
                    }
                    acc_t += dt * 1e-3;
                }
                out.push(acc_t);
            }
            out
        } else if stamps.len() == n {
            // Report the first bad timestamp through the normal validation.
            stamps.iter().map(|x| x * 1e-3).collect()
        } else {
            return Err(err(
                ErrorCode::LengthMismatch,
                format!(
                    "{n} events but {} timeStamp and {} interval values",
                    stamps.len(),
                    intervals.len()
                ),
            ));
        };
        // Axes: alpha about z, beta about x, gamma about y.
        let gyr: Vec<DVec3> = rot.iter().map(|r| DVec3::new(r.y, r.z, r.x) * kg).collect();
        let acc: Vec<DVec3> = acc.into_iter().map(|a| a * sign).collect();
        let m = get(&input, "mag");
        let rate = opt_f64(&input, "rateHz")?;
        let rec = if present(&m) {
            let t0_ms = stamps.first().copied().unwrap_or(0.0);
            let mut mag = stream_from_js(&m, "mag", 1e-3, 1.0)?;
            // Same time origin as the events' timeStamp.
            mag.t.iter_mut().for_each(|x| *x -= t0_ms * 1e-3);
            let a = Stream {
                t: t.clone(),
                v: acc,
            };
            let g = Stream { t, v: gyr };
            Recording::from_streams(&a, &g, Some(&mag), rate)
        } else if let Some(r) = rate {
            let a = Stream {
                t: t.clone(),
                v: acc,
            };
            let g = Stream { t, v: gyr };
            Recording::from_streams(&a, &g, None, Some(r))
        } else {
            Recording::new(t, acc, gyr, None)
        }
        .map_err(|e| js_error(&e))?;
        recording_to_js(&rec)
    })
}

/// Validate a recording object (as produced by the constructors) and return a summary
/// `{samples, duration, rateHz, hasMag, warnings}`.
#[wasm_bindgen(js_name = describeRecording)]
pub fn describe_recording(rec: JsValue) -> JsResult<JsValue> {
    guard(|| {
        let r = recording_from_js(&rec)?;
        let o = Object::new();
        set(&o, "samples", r.len() as f64);
        set(&o, "duration", r.duration());
        set(&o, "rateHz", 1.0 / r.median_dt());
        set(&o, "hasMag", r.has_mag());
        set(&o, "warnings", to_js(&r.warnings)?);
        Ok(o.into())
    })
}

/// A plain JS object read into a serde type through JSON text, so that serde reports the field
/// path and unknown values plainly; `what` names the argument in the message.
fn from_js_json<T: serde::de::DeserializeOwned>(v: &JsValue, what: &str) -> JsResult<T> {
    let text = js_sys::JSON::stringify(v)
        .map_err(|_| opt_err(format!("{what} cannot be converted to JSON")))?
        .as_string()
        .unwrap_or_default();
    // The text is made here, so its line and column would mean nothing to the caller: the
    // error names the field by its path instead (and rejects unknown fields, see json_input).
    imu_selfcal::json_input::parse(
        &text,
        what,
        ErrorCode::InvalidOptions,
        imu_selfcal::json_input::Source::Value,
    )
    .map_err(|e| js_error(&e))
}

fn options_from_js(v: &JsValue) -> JsResult<CalibrationOptions> {
    let opts: CalibrationOptions = if present(v) {
        if !v.is_object() {
            return Err(opt_err("options must be an object"));
        }
        from_js_json(v, "options")?
    } else {
        CalibrationOptions::default()
    };
    opts.validate().map_err(|e| js_error(&e))?;
    Ok(opts)
}

/// The default calibration options (every field, as a plain object).
#[wasm_bindgen(js_name = defaultOptions)]
pub fn default_options() -> JsResult<JsValue> {
    guard(|| to_js(&CalibrationOptions::default()))
}

/// The earth's field at a place and date from the World Magnetic Model, computed here, and the
/// normal gravity there: `place = {lat_deg, lon_deg, height_m?, date: 'YYYY-MM-DD'}` →
/// `{magnitude_ut, inclination_deg, declination_deg, …_sigma…, normal_gravity_mps2}` (see
/// `geomag::ModelField`).
#[wasm_bindgen(js_name = earthFieldAt)]
pub fn earth_field_at(place: JsValue) -> JsResult<JsValue> {
    guard(|| {
        if !place.is_object() {
            return Err(opt_err(
                "expected a place {lat_deg, lon_deg, height_m?, date: 'YYYY-MM-DD'}",
            ));
        }
        let p: imu_selfcal::geomag::Place = from_js_json(&place, "place")?;
        to_js(&imu_selfcal::geomag::field_at(&p).map_err(|e| js_error(&e))?)
    })
}

/// Options from the text of an options file (JSON): errors give the line and column in that
/// text (`CalibrationOptions::from_json`), which `validateOptions` of a parsed object cannot.
/// Returns the full set that would be used.
#[wasm_bindgen(js_name = parseOptions)]
pub fn parse_options(text: &str) -> JsResult<JsValue> {
    guard(|| to_js(&CalibrationOptions::from_json(text).map_err(|e| js_error(&e))?))
}

/// Check options (a partial object; missing fields take their defaults) and return the full
/// set that would be used.
#[wasm_bindgen(js_name = validateOptions)]
pub fn validate_options(options: JsValue) -> JsResult<JsValue> {
    guard(|| to_js(&options_from_js(&options)?))
}

fn navigation_to_js(nav: &Navigation) -> JsResult<JsValue> {
    let o = Object::new();
    set(&o, "t", f64_array(&nav.t));
    let mut q = Vec::with_capacity(nav.q.len() * 4);
    for x in &nav.q {
        q.extend_from_slice(&[x.w, x.x, x.y, x.z]);
    }
    set(&o, "q", Float64Array::from(&q[..]));
    set(&o, "p", flat3(&nav.p));
    set(&o, "v", flat3(&nav.v));
    let rest: Vec<u8> = nav.rest.iter().map(|&b| b as u8).collect();
    set(&o, "rest", Uint8Array::from(&rest[..]));
    set(&o, "magWeight", f64_array(&nav.mag_weight));
    set(&o, "heading", nav.heading.as_str());
    set(&o, "headingReference", to_js(&nav.heading_reference)?);
    Ok(o.into())
}

fn navigation_from_js(v: &JsValue) -> JsResult<Navigation> {
    if !v.is_object() {
        return Err(opt_err(
            "expected a trajectory object {t, q, p, v, rest, magWeight}",
        ));
    }
    let t = numbers(&get(v, "t"), "trajectory.t")?;
    let n = t.len();
    let qf = numbers(&get(v, "q"), "trajectory.q")?;
    let p = vectors(&get(v, "p"), "trajectory.p")?;
    let vel = vectors(&get(v, "v"), "trajectory.v")?;
    let rest = numbers(&get(v, "rest"), "trajectory.rest")?;
    let mw = numbers(&get(v, "magWeight"), "trajectory.magWeight")?;
    for (what, len) in [
        ("q (4 per sample)", qf.len() / 4),
        ("p", p.len()),
        ("v", vel.len()),
        ("rest", rest.len()),
        ("magWeight", mw.len()),
    ] {
        if len != n || (what.starts_with('q') && qf.len() % 4 != 0) {
            return Err(err(
                ErrorCode::LengthMismatch,
                format!("trajectory.{what} has {len} entries but trajectory.t has {n}"),
            ));
        }
    }
    let q = qf
        .chunks_exact(4)
        .map(|c| DQuat::from_xyzw(c[1], c[2], c[3], c[0]))
        .collect();
    Ok(Navigation {
        t,
        q,
        v: vel,
        p,
        rest: rest.iter().map(|&x| x != 0.0).collect(),
        mag_weight: mw,
        heading: match opt_str(v, "heading")? {
            None => Heading::Relative,
            Some(h) => Heading::from_str_opt(&h).ok_or_else(|| {
                opt_err(format!(
                    "trajectory.heading is `{h}`: it must be one of {}",
                    Heading::names()
                ))
            })?,
        },
        heading_reference: {
            let h = get(v, "headingReference");
            if present(&h) {
                Some(
                    serde_wasm_bindgen::from_value(h)
                        .map_err(|e| opt_err(format!("trajectory.headingReference: {e}")))?,
                )
            } else {
                None
            }
        },
    })
}

fn result_to_js(r: &CalibrationResult) -> JsResult<JsValue> {
    let o = Object::new();
    set(&o, "calibration", to_js(&r.calibration)?);
    set(&o, "calibrationJson", r.calibration.to_json());
    set(&o, "parameters", to_js(&r.calibration.parameters)?);
    set(&o, "summary", to_js(&r.summary)?);
    set(&o, "corrected", recording_to_js(&r.corrected)?);
    set(&o, "trajectory", navigation_to_js(&r.navigation)?);
    set(&o, "restPeriods", to_js(&r.rest_periods)?);
    set(&o, "disturbedSpans", to_js(&r.disturbed_spans)?);
    Ok(o.into())
}

/// Calibrate a recording. `options`: a (partial) [`CalibrationOptions`] object;
/// `on_progress({stage, iteration, cost, fraction})` is called now and then, returning
/// `false` cancels (error code `CANCELLED`); an exception thrown by it cancels and is rethrown.
#[wasm_bindgen]
pub fn calibrate(
    rec: JsValue,
    options: JsValue,
    on_progress: Option<Function>,
) -> JsResult<JsValue> {
    guard(|| {
        let r = recording_from_js(&rec)?;
        let opts = options_from_js(&options)?;
        let mut thrown: Option<JsValue> = None;
        let mut cb = |p: Progress| -> bool {
            let Some(f) = &on_progress else { return true };
            let o = Object::new();
            set(&o, "stage", p.stage.as_str());
            set(&o, "iteration", p.iteration as f64);
            set(&o, "cost", p.cost);
            set(&o, "fraction", p.fraction);
            match f.call1(&JsValue::NULL, &o) {
                // Only an explicit `false` cancels; `undefined` continues.
                Ok(v) => v.as_bool() != Some(false),
                Err(e) => {
                    thrown = Some(e);
                    false
                }
            }
        };
        // `r` is wasm's own copy of the input: consumed, it becomes the corrected signals
        let result = imu_selfcal::calibrate_owned_with_progress(r, &opts, &mut cb);
        if let Some(e) = thrown {
            return Err(e);
        }
        result_to_js(&result.map_err(|e| js_error(&e))?)
    })
}

/// A calibration from its JSON text (errors with line and column) or from an object (the text is
/// made here, so no line and column: the message says what is wrong).
fn calibration_from_js(v: &JsValue) -> JsResult<Calibration> {
    if let Some(text) = v.as_string() {
        return Calibration::from_json(&text).map_err(|e| js_error(&e));
    }
    if !v.is_object() || is_array_like(v) {
        return Err(err(
            ErrorCode::InvalidCalibration,
            "expected a calibration: its JSON text or its object (result.calibration)",
        ));
    }
    let text = js_sys::JSON::stringify(v)
        .ok()
        .and_then(|t| t.as_string())
        .unwrap_or_default();
    Calibration::from_json(&text).map_err(|mut e| {
        e.line = None;
        e.column = None;
        if e.message.contains("invalid type: null") {
            e.message
                .push_str(" (a NaN, an Infinity or undefined in JavaScript becomes null)");
        }
        js_error(&e)
    })
}

/// Apply a saved calibration (its JSON text or its object) to a recording: returns the
/// corrected recording.
#[wasm_bindgen]
pub fn apply(calibration: JsValue, rec: JsValue) -> JsResult<JsValue> {
    guard(|| {
        let cal = calibration_from_js(&calibration)?;
        let r = recording_from_js(&rec)?;
        let out = imu_selfcal::apply(&r, &cal).map_err(|e| js_error(&e))?;
        recording_to_js(&out)
    })
}

/// Parse and check a calibration JSON; returns it as a plain object.
#[wasm_bindgen(js_name = parseCalibration)]
pub fn parse_calibration(calibration_json: &str) -> JsResult<JsValue> {
    guard(|| {
        let cal = Calibration::from_json(calibration_json).map_err(|e| js_error(&e))?;
        to_js(&cal)
    })
}

/// Names of the simulated scenarios.
#[wasm_bindgen]
pub fn scenarios() -> JsResult<JsValue> {
    guard(|| {
        let names: Vec<&str> = imu_selfcal::sim::Scenario::ALL
            .iter()
            .map(|s| s.name())
            .collect();
        to_js(&names)
    })
}

/// Run the simulator. `options`: `{seed?, duration? (s, the motion part between the two 5 s
/// rests), rate? (Hz), withMag?, gravity? (m/s²), strongDipole?, errors?, noise?}`. Returns `{recording, refCsv, truth: {parameters: [{name, block,
/// unit, value}], model}}`.
#[wasm_bindgen]
pub fn simulate(scenario: &str, options: JsValue) -> JsResult<JsValue> {
    guard(|| {
        let sc = imu_selfcal::sim::Scenario::from_name(scenario).map_err(|e| js_error(&e))?;
        check_keys(
            &options,
            &[
                "seed",
                "duration",
                "rate",
                "withMag",
                "gravity",
                "strongDipole",
                "errors",
                "noise",
                "extraRestPoses",
            ],
            "simulate options",
        )?;
        let seed = opt_f64(&options, "seed")?.unwrap_or(1.0);
        if !(seed.is_finite() && seed >= 0.0 && seed.fract() == 0.0 && seed <= 9.007e15) {
            return Err(opt_err(format!(
                "`seed` must be a non-negative integer, got {seed}"
            )));
        }
        let mut cfg = imu_selfcal::sim::SimConfig::new(sc, seed as u64);
        // Ranges are checked by the simulator itself (SimConfig::validate), naming the field.
        if let Some(d) = opt_f64(&options, "duration")? {
            cfg.duration_s = Some(d);
        }
        if let Some(r) = opt_f64(&options, "rate")? {
            cfg.rate_hz = r;
        }
        if let Some(g) = opt_f64(&options, "gravity")? {
            cfg.gravity = g;
        }
        if let Some(k) = opt_f64(&options, "extraRestPoses")? {
            if !(k.fract() == 0.0
                && (0.0..=imu_selfcal::sim::MAX_EXTRA_REST_POSES as f64).contains(&k))
            {
                return Err(opt_err(format!(
                    "`extraRestPoses` must be a whole number from 0 to {}, got {k}",
                    imu_selfcal::sim::MAX_EXTRA_REST_POSES
                )));
            }
            cfg.extra_rest_poses = k as usize;
        }
        for (key, field) in [
            ("withMag", &mut cfg.with_mag),
            ("strongDipole", &mut cfg.strong_dipole),
            ("errors", &mut cfg.errors),
            ("noise", &mut cfg.noise),
        ] {
            let v = get(&options, key);
            if present(&v) {
                *field = v
                    .as_bool()
                    .ok_or_else(|| opt_err(format!("`{key}` must be a boolean")))?;
            }
        }
        cfg.validate().map_err(|e| js_error(&e))?;
        let sim = imu_selfcal::sim::simulate(&cfg).map_err(|e| js_error(&e))?;
        let o = Object::new();
        set(&o, "scenario", sc.name());
        set(&o, "recording", recording_to_js(&sim.recording)?);
        set(&o, "refCsv", sim.truth.to_ref_csv());
        let truth = Object::new();
        set(
            &truth,
            "parameters",
            to_js(&truth_parameters(&sim.truth.model))?,
        );
        set(&truth, "model", to_js(&sim.truth.model)?);
        set(&truth, "specificForce", flat3(&sim.truth.specific_force));
        set(&truth, "angularRate", flat3(&sim.truth.angular_rate));
        set(&truth, "velocity", flat3(&sim.truth.v));
        set(&truth, "scenarioStartS", sim.truth.scenario_start_s);
        // what a geomagnetic model would give for the simulated place (for `earth_field`)
        set(
            &truth,
            "earthField",
            to_js(&imu_selfcal::options::EarthField::from_enu(
                sim.truth.earth_field,
            ))?,
        );
        set(&o, "truth", truth);
        Ok(o.into())
    })
}

/// The true parameters with their names, blocks and units (for `<stem>.truth.json`).
#[derive(Serialize)]
struct NamedParameter {
    name: String,
    block: &'static str,
    unit: &'static str,
    value: f64,
}

fn truth_parameters(model: &imu_selfcal::params::SensorModel) -> Vec<NamedParameter> {
    let names = imu_selfcal::params::param_names();
    (0..imu_selfcal::params::N_PARAMS)
        .map(|i| {
            let b = imu_selfcal::params::block_of(i);
            NamedParameter {
                name: names.get(i).cloned().unwrap_or_default(),
                block: b.name,
                unit: b.unit,
                value: model.x[i],
            }
        })
        .collect()
}

/// The 42 parameters' names, blocks, units and meanings, in X order.
#[wasm_bindgen(js_name = parameterInfo)]
pub fn parameter_info() -> JsResult<JsValue> {
    guard(|| {
        #[derive(Serialize)]
        struct Info {
            name: String,
            block: &'static str,
            unit: &'static str,
            meaning: &'static str,
        }
        let names = imu_selfcal::params::param_names();
        let v: Vec<Info> = (0..imu_selfcal::params::N_PARAMS)
            .map(|i| {
                let b = imu_selfcal::params::block_of(i);
                Info {
                    name: names.get(i).cloned().unwrap_or_default(),
                    block: b.name,
                    unit: b.unit,
                    meaning: b.meaning,
                }
            })
            .collect();
        to_js(&v)
    })
}

/// One `{name, bytes}` file: its name (default `file<i>`) and its bytes (Uint8Array,
/// ArrayBuffer or string); `what` names it in the message.
fn input_file(f: &JsValue, what: &str, i: usize) -> JsResult<(String, Vec<u8>)> {
    let name = opt_str(f, "name")?.unwrap_or_else(|| format!("file{i}"));
    let b = get(f, "bytes");
    let bytes = if b.is_instance_of::<Uint8Array>() {
        b.unchecked_ref::<Uint8Array>().to_vec()
    } else if b.is_instance_of::<js_sys::ArrayBuffer>() {
        Uint8Array::new(&b).to_vec()
    } else if let Some(s) = b.as_string() {
        s.into_bytes()
    } else {
        return Err(opt_err(format!(
            "{what}.bytes must be a Uint8Array, an ArrayBuffer or a string"
        )));
    };
    Ok((name, bytes))
}

/// The layout of one CSV file for the generic reader (`{name, bytes}`): its columns, what the
/// header detection found (a column mapping by index), the first rows. For choosing the
/// columns by hand after a `MISSING_COLUMN`; pass the chosen mapping as
/// `importFiles(files, {format: "generic_csv", mapping})`.
#[wasm_bindgen(js_name = inspectCsv)]
pub fn inspect_csv(file: JsValue) -> JsResult<JsValue> {
    guard(|| {
        if !file.is_object() {
            return Err(opt_err("expected a file {name, bytes}"));
        }
        let (name, bytes) = input_file(&file, "file", 0)?;
        let layout = imu_selfcal::import::inspect_csv(&imu_selfcal::import::InputFile {
            name: &name,
            bytes: &bytes,
        })
        .map_err(|e| js_error(&e))?;
        to_js(&layout)
    })
}

/// Import recordings from files. `files`: `[{name, bytes: Uint8Array}]` (several for a
/// Sensor Logger export, or one zip); `options`: an `ImportOptions` object (format, column
/// mapping, …). Returns `{recording, format, report, platform, timeOriginS, timeOriginUnix}`:
/// `timeOriginS` (number or null) is what was subtracted from absolute (epoch) time stamps,
/// file time = `recording.t + timeOriginS`; `timeOriginUnix` says it is a Unix time (s).
#[wasm_bindgen(js_name = importFiles)]
pub fn import_files(files: JsValue, options: JsValue) -> JsResult<JsValue> {
    guard(|| {
        if !Array::is_array(&files) {
            return Err(opt_err("files must be an array of {name, bytes}"));
        }
        let arr: &Array = files.unchecked_ref();
        let mut owned: Vec<(String, Vec<u8>)> = Vec::with_capacity(arr.length() as usize);
        for (i, f) in arr.iter().enumerate() {
            owned.push(input_file(&f, &format!("files[{i}]"), i)?);
        }
        let inputs: Vec<imu_selfcal::import::InputFile> = owned
            .iter()
            .map(|(name, bytes)| imu_selfcal::import::InputFile { name, bytes })
            .collect();
        let mut opts: imu_selfcal::import::ImportOptions = Default::default();
        if present(&options) {
            if !options.is_object() {
                return Err(opt_err("import options must be an object"));
            }
            // The format by name first, for a message that lists the known names.
            let format = opt_str(&options, "format")?;
            let copy = Object::assign(&Object::new(), options.unchecked_ref());
            let _ = Reflect::delete_property(&copy, &"format".into());
            opts = from_js_json(&copy, "import options")?;
            if let Some(f) = format {
                opts.format =
                    Some(imu_selfcal::import::Format::from_name(&f).map_err(|e| js_error(&e))?);
            }
        }
        let imp = imu_selfcal::import::import(&inputs, &opts).map_err(|e| js_error(&e))?;
        let o = Object::new();
        set(&o, "recording", recording_to_js(&imp.recording)?);
        set(&o, "format", imp.format.name());
        set(&o, "report", to_js(&imp.report)?);
        set(&o, "platform", to_js(&imp.platform)?);
        set(&o, "timeOriginS", to_js(&imp.time_origin_s)?);
        set(&o, "timeOriginUnix", imp.time_origin_unix);
        Ok(o.into())
    })
}

/// The recording in the generic CSV format (`t_s,acc_x_mps2,…`; mag columns when present).
#[wasm_bindgen(js_name = toGenericCsv)]
pub fn to_generic_csv(rec: JsValue) -> JsResult<String> {
    guard(|| {
        Ok(imu_selfcal::import::to_generic_csv(&recording_from_js(
            &rec,
        )?))
    })
}

/// Calibrated signals as generic CSV with fixed decimals (`import::to_calibrated_csv`).
#[wasm_bindgen(js_name = toCalibratedCsv)]
pub fn to_calibrated_csv(rec: JsValue) -> JsResult<String> {
    guard(|| {
        Ok(imu_selfcal::import::to_calibrated_csv(&recording_from_js(
            &rec,
        )?))
    })
}

/// [`to_calibrated_csv`] of some consecutive rows of a recording, header included, for writing a
/// long recording in pieces (a 60-min one was one 106-MB string, in wasm and again in JS, and
/// a Buffer of it to write). `rec`: `{t, acc, gyr, mag?}` of those rows only (views of the
/// recording's arrays). Not validated again as a recording: a piece of a valid one may fail the
/// checks made on the whole (median rate, median magnitudes) on its own; only the lengths are
/// checked. Concatenating the pieces without their headers gives the bytes of
/// `toCalibratedCsv` of the whole.
#[wasm_bindgen(js_name = calibratedCsvRows)]
pub fn calibrated_csv_rows(rec: JsValue) -> JsResult<String> {
    guard(|| {
        if !rec.is_object() {
            return Err(opt_err(
                "expected the rows of a recording {t, acc, gyr, mag?}",
            ));
        }
        let t = numbers(&get(&rec, "t"), "t")?;
        let acc = vectors(&get(&rec, "acc"), "acc")?;
        let gyr = vectors(&get(&rec, "gyr"), "gyr")?;
        let m = get(&rec, "mag");
        let mag = if present(&m) {
            Some(vectors(&m, "mag")?)
        } else {
            None
        };
        // the exporter writes one row per time stamp and indexes the sensors by it
        for (name, len) in [("acc", acc.len()), ("gyr", gyr.len())]
            .into_iter()
            .chain(mag.as_ref().map(|m| ("mag", m.len())))
        {
            if len != t.len() {
                return Err(err(
                    ErrorCode::LengthMismatch,
                    format!("`{name}` has {len} samples but `t` has {}", t.len()),
                ));
            }
        }
        let rows = Recording {
            t,
            acc,
            gyr,
            mag,
            warnings: Vec::new(),
        };
        Ok(imu_selfcal::import::to_calibrated_csv(&rows))
    })
}

/// The Unix time (s) of `t = 0` a trajectory object may carry as `timeOriginUnixS` (an
/// import's `timeOriginS` when its `timeOriginUnix`): absent or null → `None`.
fn unix_origin_of(trajectory: &JsValue) -> JsResult<Option<f64>> {
    match opt_f64(trajectory, "timeOriginUnixS")? {
        Some(t) if !t.is_finite() => Err(opt_err(
            "trajectory.timeOriginUnixS must be a finite number (s since the Unix epoch) or null",
        )),
        t => Ok(t),
    }
}

/// The trajectory as CSV (`t_s,qw,qx,qy,qz,pos_x_m,…,rest,mag_weight`), plus a last column
/// `t_unix_s` when the trajectory object carries `timeOriginUnixS` (Unix time of t = 0).
#[wasm_bindgen(js_name = toTrajectoryCsv)]
pub fn to_trajectory_csv(trajectory: JsValue) -> JsResult<String> {
    guard(|| {
        let nav = navigation_from_js(&trajectory)?;
        let t0 = unix_origin_of(&trajectory)?;
        Ok(imu_selfcal::import::trajectory_csv_with_unix_time(&nav, t0))
    })
}

/// The trajectory as GeoJSON; `origin`: `{lat_deg, lon_deg, heading_deg}` (see
/// [`imu_selfcal::import::GeoOrigin`]) or null for local coordinates. With `timeOriginUnixS` on the
/// trajectory object the features carry absolute times (`t_start_unix_s`, `start_utc`, …).
#[wasm_bindgen(js_name = toGeoJson)]
pub fn to_geojson(trajectory: JsValue, origin: JsValue) -> JsResult<String> {
    guard(|| {
        let nav = navigation_from_js(&trajectory)?;
        let t0 = unix_origin_of(&trajectory)?;
        let origin: Option<imu_selfcal::import::GeoOrigin> = if present(&origin) {
            Some(from_js_json(&origin, "origin")?)
        } else {
            None
        };
        imu_selfcal::import::trajectory_geojson_with_unix_time(&nav, origin.as_ref(), t0)
            .map_err(|e| js_error(&e))
    })
}

/// Score signals against a reference CSV (BROAD `*.ref.csv` or a simulation's `refCsv`).
/// `options`: `{name?, gravity? (m/s²), truth?}`; `truth` is the `truth` object of
/// [`simulate`]: its true specific force, angular rate and velocity are then used too (the
/// simulation's scoring: accelerometer/gyroscope RMSE, every sample scored). `trajectory`: a
/// calibration's `trajectory` (or `{q}`, 4 numbers w, x, y, z per reference sample): its
/// orientation is scored too, as BROAD scores a filter (`fused_total_deg`, `fused_heading_deg`,
/// `fused_inclination_deg`). `reference_note` (when present): the reference and the signals
/// span different times, so it may be another recording's.
/// Returns the metrics of DESIGN §8 (null where not available).
#[wasm_bindgen]
pub fn evaluate(rec: JsValue, reference_csv: &str, options: JsValue) -> JsResult<JsValue> {
    guard(|| {
        check_keys(
            &options,
            &["name", "gravity", "truth", "trajectory"],
            "evaluate options",
        )?;
        let r = recording_from_js(&rec)?;
        let name = opt_str(&options, "name")?.unwrap_or_else(|| "reference.csv".into());
        let mut reference = imu_selfcal::metrics::Reference::from_csv(reference_csv, &name)
            .map_err(|e| js_error(&e))?;
        let truth = get(&options, "truth");
        if present(&truth) {
            let sf = vectors(&get(&truth, "specificForce"), "truth.specificForce")?;
            let ar = vectors(&get(&truth, "angularRate"), "truth.angularRate")?;
            let v = vectors(&get(&truth, "velocity"), "truth.velocity")?;
            let n = reference.t.len();
            if sf.len() != n || ar.len() != n || v.len() != n {
                return Err(err(
                    ErrorCode::LengthMismatch,
                    format!(
                        "the truth signals have {}/{}/{} samples but the reference has {n}",
                        sf.len(),
                        ar.len(),
                        v.len()
                    ),
                ));
            }
            reference.specific_force = Some(sf);
            reference.angular_rate = Some(ar);
            reference.v = Some(v);
            reference.score_all_samples = true;
        }
        let g = opt_gravity(&options, "evaluate")?;
        let m = imu_selfcal::metrics::evaluate(&r, &reference, g).map_err(|e| js_error(&e))?;
        let out = to_js(&m)?;
        if let Some(note) = imu_selfcal::metrics::span_mismatch(&reference, &r.t) {
            set(out.unchecked_ref::<Object>(), "reference_note", note);
        }
        // The navigation's own orientation (a calibration's `trajectory`, or `{q}`), scored as
        // BROAD scores a filter: on the reference's movement samples, headings not aligned.
        let trajectory = get(&options, "trajectory");
        if present(&trajectory) {
            let qf = numbers(&get(&trajectory, "q"), "trajectory.q")?;
            // on the signals' time base, as `evaluate` scores them
            let aligned =
                imu_selfcal::metrics::on_time_base(&reference, &r.t).map_err(|e| js_error(&e))?;
            let reference = aligned.as_ref().unwrap_or(&reference);
            let n = reference.t.len();
            if qf.len() != 4 * n {
                return Err(err(
                    ErrorCode::LengthMismatch,
                    format!(
                        "trajectory.q has {} numbers; the signals scored have {n} samples, so 4 × {n} = {} were expected (w, x, y, z per sample)",
                        qf.len(),
                        4 * n
                    ),
                ));
            }
            let q: Vec<DQuat> = qf
                .chunks_exact(4)
                .map(|c| DQuat::from_xyzw(c[1], c[2], c[3], c[0]))
                .collect();
            let e = imu_selfcal::metrics::fused_orientation_rmse(&q, reference)
                .map_err(|e| js_error(&e))?;
            set(
                out.unchecked_ref::<Object>(),
                "fused_total_deg",
                e.total_deg,
            );
            set(
                out.unchecked_ref::<Object>(),
                "fused_heading_deg",
                e.heading_deg,
            );
            set(
                out.unchecked_ref::<Object>(),
                "fused_inclination_deg",
                e.inclination_deg,
            );
        }
        Ok(out)
    })
}

/// The trivial calibration baseline (rest gyro mean removed, accelerometer scaled to g).
/// `options`: `{gravity?}` (m/s², default standard gravity); another key is an error.
#[wasm_bindgen(js_name = trivialBaseline)]
pub fn trivial_baseline(rec: JsValue, options: JsValue) -> JsResult<JsValue> {
    guard(|| {
        check_keys(&options, &["gravity"], "trivialBaseline options")?;
        let r = recording_from_js(&rec)?;
        let g = opt_gravity(&options, "trivialBaseline")?;
        recording_to_js(&imu_selfcal::metrics::trivial_baseline(&r, g))
    })
}

/// The version of imu-selfcal (the core crate's).
#[wasm_bindgen]
pub fn version() -> String {
    imu_selfcal::VERSION.to_string()
}

/// Every error code the library can return, in declaration order.
#[wasm_bindgen(js_name = errorCodes)]
pub fn error_codes() -> Array {
    ErrorCode::ALL
        .iter()
        .map(|c| JsValue::from_str(c.as_str()))
        .collect()
}

/// Panics on purpose inside Rust: lets tests check that a panic reaches JS as an `Error`
/// with code `INTERNAL` and leaves the library usable. Not for production use.
#[wasm_bindgen(js_name = debugPanic)]
pub fn debug_panic(message: &str) -> JsResult<JsValue> {
    guard(|| {
        let v: Vec<u8> = Vec::new();
        // An out-of-bounds index: the kind of bug catch_unwind is there for.
        let i = message.len() + 1;
        let x = v[i];
        Ok(JsValue::from(x))
    })
}
