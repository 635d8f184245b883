//! JSON input: one time base
//! `{"t": [...], "acc": [[x,y,z],...] | {"x":[],"y":[],"z":[]}, "gyr": ..., "mag": ...}`
//! or one stream per sensor `{"acc": {"t": [...], "x": [...], "y": [...], "z": [...]}, ...}`
//! (a stream may also be `{"t": [...], "v": [[x,y,z],...]}`, the crate's `Stream`). Optional unit
//! fields: `t_unit`/`time_unit`, `acc_unit`, `gyr_unit`, `mag_unit` (spellings as in CSV headers).

use super::csv::{unit_factor, Quantity};
use super::{finish, Format, ImportOptions, Imported, Raw, TextFile};
use crate::error::{Error, ErrorCode, Result};
use crate::recording::Stream;
use glam::DVec3;
use serde_json::{Map, Value};

const ACC_KEYS: &[&str] = &["acc", "accel", "accelerometer", "acceleration"];
const GYR_KEYS: &[&str] = &["gyr", "gyro", "gyroscope"];
const MAG_KEYS: &[&str] = &["mag", "magnetometer", "magnetic_field"];
const T_KEYS: &[&str] = &["t", "time", "timestamp", "t_s"];
const T_UNIT_KEYS: &[&str] = &["t_unit", "time_unit"];
const ACC_UNIT_KEYS: &[&str] = &["acc_unit"];
const GYR_UNIT_KEYS: &[&str] = &["gyr_unit", "gyro_unit"];
const MAG_UNIT_KEYS: &[&str] = &["mag_unit"];

fn get<'a>(obj: &'a Map<String, Value>, keys: &[&str]) -> Option<(&'a str, &'a Value)> {
    keys.iter()
        .find_map(|k| obj.get_key_value(*k))
        .map(|(k, v)| (k.as_str(), v))
        .filter(|(_, v)| !v.is_null())
}

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, code: ErrorCode, msg: String) -> Error {
        Error::new(code, msg).in_file(self.file)
    }

    fn number(&self, v: &Value, path: &str, i: usize) -> Result<f64> {
        match v {
            Value::Number(n) => n
                .as_f64()
                .ok_or_else(|| self.err(ErrorCode::Parse, format!("{path}[{i}] is not a number"))),
            Value::Null => Err(self
                .err(
                    ErrorCode::NonFinite,
                    format!("{path}[{i}] is null (NaN or missing value)"),
                )
                .at_sample(i)),
            other => Err(self
                .err(
                    ErrorCode::Parse,
                    format!("{path}[{i}] is {other}, expected a number"),
                )
                .at_sample(i)),
        }
    }

    fn numbers(&self, v: &Value, path: &str) -> Result<Vec<f64>> {
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                ErrorCode::Parse,
                format!("{path} must be an array of numbers"),
            )
        })?;
        arr.iter()
            .enumerate()
            .map(|(i, x)| self.number(x, path, i))
            .collect()
    }

    /// `[[x,y,z],...]` or `{"x":[],"y":[],"z":[]}`.
    fn vectors(&self, v: &Value, path: &str) -> Result<Vec<DVec3>> {
        match v {
            Value::Array(rows) => rows
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let a = r.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                        self.err(
                            ErrorCode::Parse,
                            format!("{path}[{i}] must be an array [x, y, z]"),
                        )
                        .at_sample(i)
                    })?;
                    let p = format!("{path}[{i}]");
                    Ok(DVec3::new(
                        self.number(&a[0], &p, 0)?,
                        self.number(&a[1], &p, 1)?,
                        self.number(&a[2], &p, 2)?,
                    ))
                })
                .collect(),
            Value::Object(o) => {
                let axis = |k: &str| -> Result<Vec<f64>> {
                    let v = o.get(k).ok_or_else(|| {
                        self.err(ErrorCode::MissingColumn, format!("{path}.{k} is missing"))
                    })?;
                    self.numbers(v, &format!("{path}.{k}"))
                };
                let (x, y, z) = (axis("x")?, axis("y")?, axis("z")?);
                if x.len() != y.len() || x.len() != z.len() {
                    return Err(self.err(
                        ErrorCode::LengthMismatch,
                        format!(
                            "{path}.x, .y, .z have {}, {}, {} values",
                            x.len(),
                            y.len(),
                            z.len()
                        ),
                    ));
                }
                Ok((0..x.len()).map(|i| DVec3::new(x[i], y[i], z[i])).collect())
            }
            _ => Err(self.err(
                ErrorCode::Parse,
                format!("{path} must be [[x,y,z],...] or {{\"x\":[...],\"y\":[...],\"z\":[...]}}"),
            )),
        }
    }

    fn unit(&self, obj: &Map<String, Value>, keys: &[&str], q: Quantity) -> Result<f64> {
        match keys.iter().find_map(|k| obj.get(*k)) {
            None | Some(Value::Null) => Ok(1.0),
            Some(Value::String(u)) => unit_factor(q, u).ok_or_else(|| {
                self.err(
                    ErrorCode::InvalidOptions,
                    format!("unknown unit '{u}' in {}", keys[0]),
                )
            }),
            Some(other) => Err(self.err(
                ErrorCode::Parse,
                format!("{} must be a string, got {other}", keys[0]),
            )),
        }
    }
}

pub(crate) fn import_json(
    files: &[TextFile],
    opts: &ImportOptions,
    report: Vec<String>,
) -> Result<Imported> {
    if files.len() != 1 {
        let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
        return Err(Error::new(
            ErrorCode::InvalidOptions,
            format!("the JSON format takes one file, got {}", names.join(", ")),
        ));
    }
    read_json(&files[0].text, &files[0].name, opts, report)
}

pub(crate) fn read_json(
    text: &str,
    file: &str,
    opts: &ImportOptions,
    mut report: Vec<String>,
) -> Result<Imported> {
    let cx = Ctx { file };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let root: Value = serde_json::from_str(text).map_err(|e| {
        Error::new(ErrorCode::Parse, format!("invalid JSON: {e}"))
            .in_file(file)
            .at_line(e.line().max(1))
            .at_column(e.column().max(1))
    })?;
    let obj = root
        .as_object()
        .ok_or_else(|| cx.err(ErrorCode::Parse, "the JSON must be an object".into()))?;
    // Our own calibration file (the page's "Parameters JSON"), dropped where a recording goes.
    if obj.contains_key("parameters") && obj.contains_key("model") && obj.contains_key("version") {
        return Err(cx.err(
            ErrorCode::UnknownFormat,
            "this is a calibration (parameters JSON), not a recording: apply it to a recording (CLI `imu-selfcal apply`, JS `apply`) or pass it as `options.prior`".into(),
        ));
    }
    let k_t = cx.unit(obj, T_UNIT_KEYS, Quantity::Time)?;
    let k_a = cx.unit(obj, ACC_UNIT_KEYS, Quantity::Acc)?;
    let k_g = cx.unit(obj, GYR_UNIT_KEYS, Quantity::Gyr)?;
    let k_m = cx.unit(obj, MAG_UNIT_KEYS, Quantity::Mag)?;
    // What a recording looks like, for the message when a sensor is missing.
    let shape = |key: &str| {
        let keys: Vec<String> = obj.keys().take(8).map(|k| format!("\"{k}\"")).collect();
        format!(
            "no \"{key}\" field (or {}); a recording is {{\"t\": [s…], \"acc\": [[x,y,z]…], \"gyr\": [[x,y,z]…], \"mag\"?: […]}} or per-sensor streams {{\"acc\": {{\"t\": […], \"x\": […], …}}, …}} (src/import/README.md); this object has {}",
            if key == "acc" { ACC_KEYS } else { GYR_KEYS }[1..].join("/"),
            if keys.is_empty() { "no keys".to_string() } else { keys.join(", ") }
        )
    };
    let (_, acc_v) =
        get(obj, ACC_KEYS).ok_or_else(|| cx.err(ErrorCode::MissingColumn, shape("acc")))?;
    let (_, gyr_v) =
        get(obj, GYR_KEYS).ok_or_else(|| cx.err(ErrorCode::MissingColumn, shape("gyr")))?;
    let mag_v = get(obj, MAG_KEYS).map(|(_, v)| v);
    let shared_t = get(obj, T_KEYS);
    // A stream object carries its own time: {"t": [...], ...}.
    let is_stream = |v: &Value| {
        v.as_object()
            .is_some_and(|o| T_KEYS.iter().any(|k| o.contains_key(*k)))
    };
    let (acc, gyr, mag, shared) = if let Some((tk, tv)) = shared_t.filter(|_| !is_stream(acc_v)) {
        let t: Vec<f64> = cx.numbers(tv, tk)?.into_iter().map(|x| x * k_t).collect();
        let a = cx.vectors(acc_v, "acc")?;
        let g = cx.vectors(gyr_v, "gyr")?;
        let m = mag_v.map(|v| cx.vectors(v, "mag")).transpose()?;
        for (name, len) in [("acc", a.len()), ("gyr", g.len())]
            .into_iter()
            .chain(m.as_ref().map(|m| ("mag", m.len())))
        {
            if len != t.len() {
                return Err(cx.err(
                    ErrorCode::LengthMismatch,
                    format!("{name} has {len} samples but {tk} has {}", t.len()),
                ));
            }
        }
        (
            Stream { t: t.clone(), v: a },
            Stream { t: t.clone(), v: g },
            m.map(|v| Stream { t, v }),
            true,
        )
    } else {
        let stream = |v: &Value, name: &str| -> Result<Stream> {
            let o = v.as_object().ok_or_else(|| {
                cx.err(
                    ErrorCode::Parse,
                    format!("{name} must be an object with \"t\" and \"x\",\"y\",\"z\" (or \"v\")"),
                )
            })?;
            let (tk, tv) = get(o, T_KEYS).ok_or_else(|| {
                cx.err(
                    ErrorCode::MissingColumn,
                    format!("no time: neither a top-level \"t\" nor {name}.t"),
                )
            })?;
            let t: Vec<f64> = cx
                .numbers(tv, &format!("{name}.{tk}"))?
                .into_iter()
                .map(|x| x * k_t)
                .collect();
            let v = match o.get("v") {
                Some(v) => cx.vectors(v, &format!("{name}.v"))?,
                None => cx.vectors(v, name)?,
            };
            if v.len() != t.len() {
                return Err(cx.err(
                    ErrorCode::LengthMismatch,
                    format!("{name} has {} samples but {} timestamps", v.len(), t.len()),
                ));
            }
            Ok(Stream { t, v })
        };
        (
            stream(acc_v, "acc")?,
            stream(gyr_v, "gyr")?,
            mag_v.map(|v| stream(v, "mag")).transpose()?,
            false,
        )
    };
    let scale = |mut s: Stream, k: f64| {
        if k != 1.0 {
            s.v.iter_mut().for_each(|x| *x *= k);
        }
        s
    };
    if !shared {
        report.push("JSON streams with their own timestamps: resampled onto one time base.".into());
    }
    // Keys this reader does not know are skipped; name them, so that a misnamed sensor
    // (`"compass"` for the magnetometer) is not silently a 6-DoF recording.
    // (`warnings` of a serialised Recording: validation finds them again.)
    let known = |k: &str| {
        k == "warnings"
            || [
                ACC_KEYS,
                GYR_KEYS,
                MAG_KEYS,
                T_KEYS,
                T_UNIT_KEYS,
                ACC_UNIT_KEYS,
                GYR_UNIT_KEYS,
                MAG_UNIT_KEYS,
            ]
            .iter()
            .any(|ks| ks.contains(&k))
    };
    let unused: Vec<&str> = obj
        .keys()
        .map(|k| k.as_str())
        .filter(|k| !known(k))
        .collect();
    if !unused.is_empty() {
        report.push(format!(
            "{file}: not used: {} (the sensors are read from {}, {} and {}).",
            unused
                .iter()
                .map(|k| format!("\"{k}\""))
                .collect::<Vec<_>>()
                .join(", "),
            ACC_KEYS.join("/"),
            GYR_KEYS.join("/"),
            MAG_KEYS.join("/"),
        ));
    }
    let raw = Raw {
        acc: scale(acc, k_a),
        gyr: scale(gyr, k_g),
        mag: mag.map(|m| scale(m, k_m)),
        shared_time: shared,
        acc_what: format!("file {file}"),
        acc_instead: "export the raw accelerometer (including gravity) instead".into(),
        file: Some(file.to_string()),
        lines: None,
        time_origin_s: None,
    };
    finish(raw, Format::Json, None, opts, report)
}
