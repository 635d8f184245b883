//! Phone-app exports: Sensor Logger (one CSV per sensor, `time` in ns since the epoch,
//! `seconds_elapsed`, then `z,y,x`) and phyphox (`"Time (s)","Acceleration x (m/s^2)",…`).

use super::checks::apply_platform_sign;
use super::csv::{classify, unit_factor, Csv, Quantity, ReadSpec, Role};
use super::{align_times, finish, Format, ImportOptions, Imported, Raw, TextFile};
use crate::error::{Error, ErrorCode, Result};
use crate::recording::Stream;
use glam::DVec3;

/// One sensor stream read from a CSV: integer time base, time offsets, factor to seconds,
/// values in SI units.
struct Part {
    base: i64,
    t: Vec<f64>,
    k_t: f64,
    v: Vec<DVec3>,
}

fn read_part(
    csv: &Csv,
    cols: [usize; 4],
    k_t: f64,
    k_v: f64,
    spec: ReadSpec,
    sensor: Option<&str>,
    report: &mut Vec<String>,
) -> Result<Part> {
    let c = csv.read_columns_with(&cols, Some(0), spec, report)?;
    if let (Some((first, n)), Some(sensor)) = (c.padding, sensor) {
        // (phyphox pads a sensor with fewer samples in a combined table: no sample lost)
        let time = csv.header.get(cols[0]).map(String::as_str).unwrap_or("?");
        report.push(format!(
            "{}: the {sensor} ('{time}' in column {} and the 3 columns after it) has {} sample(s){}; its cells on the {n} line(s) from line {first} to the end are empty, the padding of a table of several sensors to its longest one (no sample lost).",
            csv.file,
            cols[0] + 1,
            c.lines.len(),
            match c.lines.last() {
                Some(l) => format!(", to line {l}"),
                None => String::new(),
            },
        ));
    }
    let lines = c.lines;
    let mut d = c.data.into_iter();
    let t_in = d.next().unwrap_or_default();
    let x = d.next().unwrap_or_default();
    let y = d.next().unwrap_or_default();
    let z = d.next().unwrap_or_default();
    // Phone exports repeat a row now and then (same time stamp, same values): dropped and
    // reported. A time stamp that goes back is an error naming the file and its line here,
    // where they are known (after the streams are merged only a sample index would be).
    let keep =
        super::drop_repeated_rows(&csv.file, &t_in, &[&x, &y, &z], &lines, k_t, false, report)?;
    let t: Vec<f64> = keep.iter().map(|&i| t_in[i]).collect();
    let v: Vec<DVec3> = keep
        .iter()
        .map(|&i| DVec3::new(x[i], y[i], z[i]) * k_v)
        .collect();
    Ok(Part {
        base: c.time_base,
        t,
        k_t,
        v,
    })
}

fn streams_from_parts(parts: Vec<Part>, report: &mut Vec<String>) -> (Vec<Stream>, Option<f64>) {
    let mut vs = Vec::with_capacity(parts.len());
    let mut times = Vec::with_capacity(parts.len());
    for p in parts {
        times.push((p.base, p.t, p.k_t));
        vs.push(p.v);
    }
    let (ts, origin) = align_times(times, report);
    let streams = ts
        .into_iter()
        .zip(vs)
        .map(|(t, v)| Stream { t, v })
        .collect();
    (streams, origin)
}

fn missing(msg: String) -> Error {
    Error::new(ErrorCode::MissingColumn, msg)
}

/// Sensor Logger export: prefer the raw streams (`AccelerometerUncalibrated`/`TotalAcceleration`,
/// `GyroscopeUncalibrated`, `MagnetometerUncalibrated`); `Metadata.csv` gives the platform.
pub(crate) fn sensor_logger(
    files: &[TextFile],
    opts: &ImportOptions,
    mut report: Vec<String>,
) -> Result<Imported> {
    let find = |stem: &str| files.iter().find(|f| f.stem() == stem);
    let platform = find("metadata").and_then(|f| {
        let csv = Csv::parse(&f.text, &f.name).ok()?;
        let col = csv.find("platform")?;
        let row = csv.text_rows(1).into_iter().next()?;
        let p = row.get(col)?.trim().to_lowercase();
        (!p.is_empty()).then_some(p)
    });
    match &platform {
        Some(p) => report.push(format!("Sensor Logger metadata: platform {p}.")),
        None => report.push(
            "Sensor Logger: no Metadata.csv with a platform; Android sign conventions assumed."
                .into(),
        ),
    }
    let acc_file = ["accelerometeruncalibrated", "totalacceleration", "accelerometer"]
        .iter()
        .find_map(|s| find(s))
        .ok_or_else(|| {
            missing(
                "the Sensor Logger export has no accelerometer file (AccelerometerUncalibrated.csv, TotalAcceleration.csv or Accelerometer.csv)"
                    .into(),
            )
        })?;
    let gyr_file = ["gyroscopeuncalibrated", "gyroscope"]
        .iter()
        .find_map(|s| find(s))
        .ok_or_else(|| {
            missing(
                "the Sensor Logger export has no gyroscope file (GyroscopeUncalibrated.csv or Gyroscope.csv)"
                    .into(),
            )
        })?;
    let mag_file = ["magnetometeruncalibrated", "magnetometer"]
        .iter()
        .find_map(|s| find(s));
    let base_name = |f: &TextFile| f.name.rsplit('/').next().unwrap_or(&f.name).to_string();
    report.push(format!(
        "Sensor Logger streams: accelerometer {}, gyroscope {}, magnetometer {}.",
        base_name(acc_file),
        base_name(gyr_file),
        mag_file
            .map(base_name)
            .unwrap_or_else(|| "none (6-DoF)".into())
    ));
    if gyr_file.stem() == "gyroscope" {
        report.push("GyroscopeUncalibrated.csv not found: using Gyroscope.csv, which the OS has already bias-corrected (enable the uncalibrated gyroscope in Sensor Logger for a full calibration).".into());
    }
    if mag_file.is_some_and(|f| f.stem() == "magnetometer") {
        report.push("MagnetometerUncalibrated.csv not found: using Magnetometer.csv, which the OS has already hard-iron corrected.".into());
    }
    let chosen: Vec<(&TextFile, Quantity)> = [(acc_file, Quantity::Acc), (gyr_file, Quantity::Gyr)]
        .into_iter()
        .chain(mag_file.map(|m| (m, Quantity::Mag)))
        .collect();
    let csvs: Vec<Csv> = chosen
        .iter()
        .map(|(f, _)| Csv::parse(&f.text, &f.name))
        .collect::<Result<_>>()?;
    // `time` (ns since the epoch) is exact and shared by all streams; `seconds_elapsed` is the
    // fallback when a file lacks it.
    let use_ns = csvs.iter().all(|c| c.find("time").is_some());
    let spec = ReadSpec {
        optional_from: None,
        drop_incomplete: opts.drop_incomplete_rows,
        ..ReadSpec::default()
    };
    let mut parts = Vec::new();
    for ((f, _), csv) in chosen.iter().zip(&csvs) {
        let col = |name: &str| {
            csv.find(name).ok_or_else(|| {
                missing(format!(
                    "column '{name}' not found (header: {})",
                    super::name_list(&csv.header)
                ))
                .in_file(f.name.clone())
                .at_line(csv.header_line)
            })
        };
        let (tc, k_t) = if use_ns {
            (col("time")?, 1e-9)
        } else {
            (col("seconds_elapsed")?, 1.0)
        };
        let cols = [tc, col("x")?, col("y")?, col("z")?];
        parts.push(read_part(csv, cols, k_t, 1.0, spec, None, &mut report)?);
    }
    let (streams, time_origin_s) = streams_from_parts(parts, &mut report);
    let mut streams = streams.into_iter();
    let mut acc = streams.next().unwrap_or(Stream {
        t: vec![],
        v: vec![],
    });
    let gyr = streams.next().unwrap_or(Stream {
        t: vec![],
        v: vec![],
    });
    let mag = streams.next();
    apply_platform_sign(&mut acc.v, platform.as_deref(), &mut report);
    let raw = Raw {
        acc,
        gyr,
        mag,
        shared_time: false,
        acc_what: format!("file {}", base_name(acc_file)),
        acc_instead: "enable \"TotalAcceleration\" or the uncalibrated accelerometer in Sensor Logger and import TotalAcceleration.csv or AccelerometerUncalibrated.csv instead (Accelerometer.csv has gravity removed)".into(),
        file: None,
        lines: None,
        time_origin_s,
    };
    finish(raw, Format::SensorLogger, platform, opts, report)
}

/// A sensor's three columns found in a phyphox file.
struct Found {
    file: usize,
    time: usize,
    cols: [usize; 3],
    factor: f64,
    /// The file holds several time columns, one per sensor (phyphox's combined export): the
    /// sensor's columns may end early, padded with empty cells.
    padded: bool,
}

/// phyphox CSV export: one or several files, each with a `Time (s)` column and sensor
/// columns; `meta/device.csv` may name the platform.
pub(crate) fn phyphox(
    files: &[TextFile],
    opts: &ImportOptions,
    mut report: Vec<String>,
) -> Result<Imported> {
    let is_meta = |f: &TextFile| f.name.contains("meta/") || f.name.starts_with("meta");
    let platform = files.iter().filter(|f| is_meta(f)).find_map(|f| {
        let t = f.text.to_lowercase();
        if t.contains("iphone") || t.contains("ipad") || t.contains("ios") {
            Some("ios".to_string())
        } else if t.contains("android") {
            Some("android".to_string())
        } else {
            None
        }
    });
    if let Some(p) = &platform {
        report.push(format!(
            "phyphox metadata: platform {p} (phyphox reports acceleration with the same sign on every platform; not negated)."
        ));
    }
    let data: Vec<&TextFile> = files.iter().filter(|f| !is_meta(f)).collect();
    let csvs: Vec<Option<Csv>> = data
        .iter()
        .map(|f| Csv::parse(&f.text, &f.name).ok())
        .collect();
    // [acc, linear acc, gyr, mag]
    let mut found: [Option<Found>; 4] = [None, None, None, None];
    for (fi, csv) in csvs.iter().enumerate() {
        let Some(csv) = csv else { continue };
        let roles: Vec<(Option<Role>, Option<String>)> =
            csv.header.iter().map(|h| classify(h)).collect();
        let times: Vec<usize> = (0..roles.len())
            .filter(|&i| roles[i].0 == Some(Role::Time))
            .collect();
        for (kind, q) in [
            (0usize, Quantity::Acc),
            (1, Quantity::Acc),
            (2, Quantity::Gyr),
            (3, Quantity::Mag),
        ] {
            let want = |a: usize| match kind {
                0 => Role::Acc(a),
                1 => Role::LinAcc(a),
                2 => Role::Gyr(a),
                _ => Role::Mag(a),
            };
            let idx: Vec<Option<usize>> = (0..3)
                .map(|a| roles.iter().position(|r| r.0 == Some(want(a))))
                .collect();
            let (Some(x), Some(y), Some(z)) = (idx[0], idx[1], idx[2]) else {
                continue;
            };
            // The sensor's time column: the nearest one before its columns (files that hold
            // several sensors repeat "Time (s)" per sensor), else the first.
            let Some(time) = times
                .iter()
                .rev()
                .find(|&&t| t < x)
                .or(times.first())
                .copied()
            else {
                return Err(missing(format!(
                    "no 'Time (s)' column (header: {})",
                    super::name_list(&csv.header)
                ))
                .in_file(csv.file.clone())
                .at_line(csv.header_line));
            };
            let factor = match roles[x].1.as_deref() {
                Some(u) => unit_factor(q, u).unwrap_or_else(|| {
                    report.push(format!(
                        "{}: unit '{u}' not recognised; {} assumed.",
                        csv.file,
                        q.si_name()
                    ));
                    1.0
                }),
                None => 1.0,
            };
            if let Some(prev) = &found[kind] {
                report.push(format!(
                    "{} also holds {}; using {}.",
                    csv.file,
                    [
                        "acceleration",
                        "linear acceleration",
                        "gyroscope",
                        "magnetic field"
                    ][kind],
                    data[prev.file].name
                ));
                continue;
            }
            found[kind] = Some(Found {
                file: fi,
                time,
                cols: [x, y, z],
                factor,
                padded: times.len() > 1,
            });
        }
    }
    let [acc, lin, gyr, mag] = found;
    let acc = match (acc, lin) {
        (Some(a), _) => a,
        (None, Some(l)) => {
            return Err(missing(
                "this phyphox export holds only \"Linear Acceleration\", which has gravity removed; self-calibration needs the raw accelerometer: record with phyphox's \"Acceleration (with g)\" sensor and export that".into(),
            )
            .in_file(data[l.file].name.clone()))
        }
        (None, None) => {
            return Err(missing(
                "no phyphox file with acceleration columns (\"Acceleration x (m/s^2)\" …) found".into(),
            ))
        }
    };
    let gyr = gyr.ok_or_else(|| {
        missing("no phyphox file with gyroscope columns (\"Gyroscope x (rad/s)\" …) found".into())
    })?;
    let shared = mag
        .as_ref()
        .map_or(true, |m| m.file == acc.file && m.time == acc.time)
        && gyr.file == acc.file
        && gyr.time == acc.time;
    let sensors: Vec<&Found> = [Some(&acc), Some(&gyr), mag.as_ref()]
        .into_iter()
        .flatten()
        .collect();
    let spec = ReadSpec {
        optional_from: None,
        drop_incomplete: opts.drop_incomplete_rows,
        ..ReadSpec::default()
    };
    let mut parts = Vec::new();
    for (s, sensor) in sensors
        .iter()
        .zip(["accelerometer", "gyroscope", "magnetometer"])
    {
        let Some(csv) = &csvs[s.file] else { continue };
        parts.push(read_part(
            csv,
            [s.time, s.cols[0], s.cols[1], s.cols[2]],
            1.0,
            s.factor,
            ReadSpec {
                padded_end: s.padded,
                ..spec
            },
            Some(sensor),
            &mut report,
        )?);
    }
    report.push(format!(
        "phyphox files: acceleration {}, gyroscope {}, magnetic field {}.",
        data[acc.file].name,
        data[gyr.file].name,
        mag.as_ref()
            .map(|m| data[m.file].name.as_str())
            .unwrap_or("none (6-DoF)")
    ));
    let (streams, time_origin_s) = streams_from_parts(parts, &mut report);
    let mut streams = streams.into_iter();
    let acc_s = streams.next().unwrap_or(Stream {
        t: vec![],
        v: vec![],
    });
    let gyr_s = streams.next().unwrap_or(Stream {
        t: vec![],
        v: vec![],
    });
    let mag_s = streams.next();
    let raw = Raw {
        acc: acc_s,
        gyr: gyr_s,
        mag: mag_s,
        shared_time: shared,
        acc_what: format!("file {}", data[acc.file].name),
        acc_instead: "record with phyphox's \"Acceleration (with g)\" sensor and export that"
            .into(),
        file: if shared {
            Some(data[acc.file].name.clone())
        } else {
            None
        },
        lines: None,
        time_origin_s,
    };
    finish(raw, Format::Phyphox, platform, opts, report)
}
