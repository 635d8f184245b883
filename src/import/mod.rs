//! File importers (generic CSV, Sensor Logger, phyphox, JSON; zips of them) and exporters.
//!
//! [`import`] takes one or more files (in any order, zips expanded), detects the format from the
//! content (or takes [`ImportOptions::format`]), converts units to SI (s, m/s², rad/s, µT),
//! runs the physics checks of [`checks`](self::check_gyro_consistency) with their automatic
//! fixes, and returns a validated [`Recording`] plus a human-readable `report` of every detection
//! and fix. Formats are described with examples in `src/import/README.md`.

mod checks;
mod csv;
mod export;
mod generic;
mod json;
mod phone;

pub use checks::check_gyro_consistency;
pub use export::{
    to_calibrated_csv, to_generic_csv, trajectory_csv, trajectory_csv_with_unix_time,
    trajectory_geojson, trajectory_geojson_with_unix_time, GeoOrigin,
};
pub use generic::{read_generic_csv, CsvLayout};

use crate::error::{Error, ErrorCode, Result};
use crate::recording::{Recording, Stream};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The supported input formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// One CSV with a time column and accelerometer/gyroscope (/magnetometer) columns.
    GenericCsv,
    /// The Sensor Logger app's CSV export (one file per sensor, or its zip).
    SensorLogger,
    /// phyphox's CSV export (one file per sensor, or its zip).
    Phyphox,
    /// JSON arrays (one time base, or one stream per sensor).
    Json,
}

impl Format {
    /// Parse a format name: `generic_csv` (`csv`), `sensor_logger`, `phyphox`, `json`.
    pub fn from_name(s: &str) -> Result<Format> {
        let k: String = s
            .trim()
            .chars()
            .filter(|c| c.is_alphanumeric())
            .flat_map(|c| c.to_lowercase())
            .collect();
        match k.as_str() {
            "genericcsv" | "csv" | "generic" => Ok(Format::GenericCsv),
            "sensorlogger" => Ok(Format::SensorLogger),
            "phyphox" => Ok(Format::Phyphox),
            "json" => Ok(Format::Json),
            _ => Err(Error::new(
                ErrorCode::InvalidOptions,
                format!(
                    "unknown format '{s}'; expected generic_csv, sensor_logger, phyphox or json"
                ),
            )),
        }
    }
    /// The format's name as accepted by [`Format::from_name`] and used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Format::GenericCsv => "generic_csv",
            Format::SensorLogger => "sensor_logger",
            Format::Phyphox => "phyphox",
            Format::Json => "json",
        }
    }
}

/// A column chosen by its header name (case-insensitive) or its 0-based index.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColumnRef {
    /// The column's 0-based index (a number in JSON).
    Index(usize),
    /// The column's header name, case-insensitive (a string in JSON).
    Name(String),
}

/// Explicit column choice and units for the generic CSV reader; every field is optional and
/// overrides what the header detection found. Units: time `s`|`ms`|`us`|`ns`, acc
/// `mps2`|`g`, gyr `radps`|`dps`, mag `uT`|`mT`|`nT`|`G`|`mG` (other common spellings such as
/// `m/s^2` or `deg/s` are accepted too).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct ColumnMapping {
    /// The time column.
    pub t: Option<ColumnRef>,
    /// The accelerometer's x column (sensor frame).
    pub acc_x: Option<ColumnRef>,
    /// The accelerometer's y column.
    pub acc_y: Option<ColumnRef>,
    /// The accelerometer's z column.
    pub acc_z: Option<ColumnRef>,
    /// The gyroscope's x column (sensor frame).
    pub gyr_x: Option<ColumnRef>,
    /// The gyroscope's y column.
    pub gyr_y: Option<ColumnRef>,
    /// The gyroscope's z column.
    pub gyr_z: Option<ColumnRef>,
    /// The magnetometer's x column (sensor frame); no magnetometer column: 6-DoF.
    pub mag_x: Option<ColumnRef>,
    /// The magnetometer's y column.
    pub mag_y: Option<ColumnRef>,
    /// The magnetometer's z column.
    pub mag_z: Option<ColumnRef>,
    /// Unit of the time column, e.g. `s`, `ms`, `us`, `ns`.
    pub time_unit: Option<String>,
    /// Unit of the accelerometer columns, e.g. `mps2` (m/s²), `g`.
    pub acc_unit: Option<String>,
    /// Unit of the gyroscope columns, e.g. `radps` (rad/s), `dps` (°/s).
    pub gyr_unit: Option<String>,
    /// Unit of the magnetometer columns, e.g. `uT`, `mT`, `nT`, `G`, `mG`.
    pub mag_unit: Option<String>,
}

/// Options of [`import`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct ImportOptions {
    /// `None`: detect from the content.
    pub format: Option<Format>,
    /// Column override for the generic CSV format.
    #[serde(deserialize_with = "crate::json_input::object::option")]
    pub mapping: Option<ColumnMapping>,
    /// Resample onto a uniform time base at this rate (Hz). Phone formats with separate
    /// streams are always resampled, by default at the gyroscope's median rate.
    pub resample_hz: Option<f64>,
    /// Fix what the physics checks find (units, gyro scale/axes, quantised time stamps), each
    /// with a report line.
    pub auto_fix: bool,
    /// Drop, with a report line, the rows whose time, accelerometer or gyroscope cells are
    /// empty or not finite (`nan`, `inf`), and rows with too few fields. Off by default: such a
    /// row is an error naming its file, line and column (and this option). An accelerometer
    /// or gyroscope empty as a whole on a row is no incomplete row: that sensor gave no
    /// sample then (a table of sensors at their own rates, `src/import/README.md`); only
    /// partly filled sensors and rows with nothing but a time are dropped.
    pub drop_incomplete_rows: bool,
    /// Negate the accelerometer (its three axes), with a report line: for data that give the
    /// acceleration rather than the specific force — Core Motion's convention on iOS, −1 g
    /// along up at rest — which would otherwise calibrate to a mirrored trajectory (and a
    /// field that points up: a negative inclination). Sensor Logger's and SensorLog's iOS
    /// files are negated already (their metadata or columns say iOS); this is for others.
    pub negate_acc: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            format: None,
            mapping: None,
            resample_hz: None,
            auto_fix: true,
            drop_incomplete_rows: false,
            negate_acc: false,
        }
    }
}

/// One input file: its name (used for detection and in messages) and its bytes.
#[derive(Debug, Clone, Copy)]
pub struct InputFile<'a> {
    /// The file's name (its extension helps the detection; messages name the file by it).
    pub name: &'a str,
    /// Its content: UTF-8 (with or without BOM) or UTF-16 with BOM text, or a zip archive.
    pub bytes: &'a [u8],
}

/// The result of an import.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Imported {
    /// The validated recording, in s, m/s², rad/s and µT (accelerometer +g up at rest).
    pub recording: Recording,
    /// The format that was read (detected, or [`ImportOptions::format`]).
    pub format: Format,
    /// What was detected and fixed, as sentences for the user.
    pub report: Vec<String>,
    /// `android` or `ios` when the file says so.
    pub platform: Option<String>,
    /// The time (s) subtracted from the file's time stamps, so that a file's time is
    /// `recording.t + time_origin_s`: set when the stamps were absolute (epoch) times and the
    /// recording was shifted to start near 0 s; `None` when `recording.t` are the file's own
    /// times. Seconds since the Unix epoch when [`Imported::time_origin_unix`].
    pub time_origin_s: Option<f64>,
    /// `time_origin_s` is a Unix time (it lies between the years 2000 and 2100; Sensor Logger's
    /// `time` always is). False for other absolute clocks (e.g. time since boot).
    pub time_origin_unix: bool,
}

impl Imported {
    /// The Unix time (s) of `recording.t = 0`, when the file's stamps were Unix times: for
    /// lining the trajectory up with GPS or video ([`trajectory_csv_with_unix_time`]).
    pub fn unix_time_origin_s(&self) -> Option<f64> {
        self.time_origin_s.filter(|_| self.time_origin_unix)
    }
}

/// A decoded text file (name, text). Names inside zips are `archive.zip/inner/path`.
/// The text borrows the caller's bytes when they are UTF-8 already (a plain CSV or JSON file),
/// so that the import holds one copy of a large file, not two; UTF-16 files and zip entries own
/// theirs.
pub(crate) struct TextFile<'a> {
    pub name: String,
    pub text: Cow<'a, str>,
}

impl TextFile<'_> {
    /// File name without folders, lower case, without `.csv`/`.json`/`.txt`.
    pub(crate) fn stem(&self) -> String {
        let base = self.name.rsplit(['/', '\\']).next().unwrap_or(&self.name);
        let lower = base.to_lowercase();
        for ext in [".csv", ".json", ".txt", ".tsv"] {
            if let Some(s) = lower.strip_suffix(ext) {
                return s.to_string();
            }
        }
        lower
    }
}

/// Signals as read from a file, in SI units but not yet checked or validated.
pub(crate) struct Raw {
    pub acc: Stream,
    pub gyr: Stream,
    pub mag: Option<Stream>,
    /// All streams share `acc.t` (one table): no resampling needed.
    pub shared_time: bool,
    /// Where the accelerometer came from, e.g. "file Accelerometer.csv".
    pub acc_what: String,
    /// What to use instead when the accelerometer is gravity-free.
    pub acc_instead: String,
    /// The file and the 1-based line of each sample, to locate validation errors.
    pub file: Option<String>,
    pub lines: Option<Vec<u32>>,
    /// What [`align_times`] subtracted (s), if anything.
    pub time_origin_s: Option<f64>,
}

/// Unit checks and fixes, validation (or resampling), gyro consistency check.
pub(crate) fn finish(
    mut raw: Raw,
    format: Format,
    platform: Option<String>,
    opts: &ImportOptions,
    mut report: Vec<String>,
) -> Result<Imported> {
    let locate = |e: Error, file: &Option<String>, lines: &Option<Vec<u32>>| -> Error {
        let mut e = e;
        if e.file.is_none() {
            if let Some(f) = file {
                e = e.in_file(f.clone());
            }
        }
        if let (Some(s), Some(lines)) = (e.sample, lines) {
            if let Some(&l) = lines.get(s) {
                e = e.at_line(l as usize);
            }
        }
        e
    };
    if opts.negate_acc {
        raw.acc.v.iter_mut().for_each(|a| *a = -*a);
        report.push("The accelerometer was negated (negate_acc).".into());
    }
    checks::fix_units(
        &mut raw.acc.v,
        &mut raw.gyr.v,
        raw.mag.as_mut().map(|m| m.v.as_mut_slice()),
        opts.auto_fix,
        &checks::AccSource {
            what: &raw.acc_what,
            instead: &raw.acc_instead,
        },
        &mut report,
    )
    .map_err(|e| locate(e, &raw.file, &None))?;
    let Raw {
        mut acc,
        gyr,
        mag,
        shared_time,
        file,
        lines,
        mut time_origin_s,
        ..
    } = raw;
    let mut uneven = false;
    let mut rec = if shared_time && opts.resample_hz.is_none() {
        let what = file.as_deref().unwrap_or("the recording");
        uneven = regularize_times(
            &mut acc.t,
            &mut time_origin_s,
            what,
            opts.auto_fix,
            &mut report,
        );
        Recording::new(acc.t, acc.v, gyr.v, mag.map(|m| m.v))
            .map_err(|e| locate(e, &file, &lines))?
    } else {
        Recording::from_streams(&acc, &gyr, mag.as_ref(), opts.resample_hz)
            .map_err(|e| locate(e, &file, &None))?
    };
    if let Some(f) = checks::gyro_finding(&rec) {
        if !f.apply {
            report.push(format!(
                "{} Not clear enough to correct: the gyroscope is left as it is; check its axes and unit (a calibration of data that do not fit warns PRIOR_CONFLICT).",
                f.message
            ));
        } else if opts.auto_fix {
            rec.gyr.iter_mut().for_each(|w| *w = f.matrix * *w);
            report.push(format!(
                "{} The gyroscope was corrected accordingly.",
                f.message
            ));
        } else {
            report.push(format!("{} (auto_fix is off: not corrected)", f.message));
        }
    }
    // With uneven stamps the median interval says little: the rate is the span's.
    let span_rate = (rec.len() as f64 - 1.0) / rec.duration();
    let rate = if uneven && (span_rate * rec.median_dt() - 1.0).abs() > 1e-3 {
        format!(
            "{:.2} Hz over the whole span, {:.2} Hz from the median interval",
            span_rate,
            1.0 / rec.median_dt()
        )
    } else {
        format!("{:.2} Hz", 1.0 / rec.median_dt())
    };
    let time_origin_unix = time_origin_s.is_some_and(is_unix_time);
    report.push(format!(
        "Imported {} samples over {:.3} s ({rate}){}.",
        rec.len(),
        rec.duration(),
        if rec.has_mag() {
            " with magnetometer"
        } else {
            " without magnetometer (6-DoF)"
        }
    ));
    Ok(Imported {
        recording: rec,
        format,
        report,
        platform,
        time_origin_s,
        time_origin_unix,
    })
}

/// Unix times (s) from 2000-01-01 to 2100-01-01: an absolute stamp in this range is taken as
/// Unix time (a clock since boot would need 30 years of uptime to get there).
fn is_unix_time(t: f64) -> bool {
    (946_684_800.0..4_102_444_800.0).contains(&t)
}

/// A Unix time (s) as ISO 8601 UTC with milliseconds, `2023-11-14T22:13:20.000Z`.
pub(crate) fn iso_utc(t: f64) -> String {
    let ms = (t * 1e3).round() as i64;
    let (days, ms_of_day) = (ms.div_euclid(86_400_000), ms.rem_euclid(86_400_000));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let (h, mi, s, milli) = (
        ms_of_day / 3_600_000,
        ms_of_day / 60_000 % 60,
        ms_of_day / 1000 % 60,
        ms_of_day % 1000,
    );
    format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{s:02}.{milli:03}Z")
}

/// Uneven time stamps of one table (see `src/import/README.md`, "Time stamps"). Stamps
/// quantised to a clock tick (integer milliseconds at 285.7 Hz: intervals of 3 and 4 ms) or
/// jittered around a steady rate are replaced, with `auto_fix`, by the least-squares uniform
/// time base `a + b·i` of the whole span: they deviate from it by less than their own
/// quantum, and every later step (gyro integration, windows, the rate) assumes the sensor's
/// steady clock. Stamps with gaps or rate changes are kept and reported. Returns whether the
/// stamps were uneven (before any fix).
fn regularize_times(
    t: &mut [f64],
    time_origin_s: &mut Option<f64>,
    what: &str,
    auto_fix: bool,
    report: &mut Vec<String>,
) -> bool {
    let n = t.len();
    if n < 3 {
        return false;
    }
    let (mut dmin, mut dmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for w in t.windows(2) {
        let d = w[1] - w[0];
        dmin = dmin.min(d);
        dmax = dmax.max(d);
    }
    let mean = (t[n - 1] - t[0]) / (n - 1) as f64;
    // Not increasing: left to the validation, which names the line.
    if dmin.is_nan() || dmin <= 0.0 || !mean.is_finite() {
        return false;
    }
    let spread = dmax - dmin;
    // Stamps written with a few decimals differ by a rounding step: still even.
    if spread <= 1e-3 * mean {
        return false;
    }
    let (a, b) = uniform_fit(t);
    let max_dev = t
        .iter()
        .enumerate()
        .map(|(i, &ti)| (ti - (a + b * i as f64)).abs())
        .fold(0.0, f64::max);
    let ms = |x: f64| fmt_sig(x * 1e3, 4);
    let head = format!(
        "{what}: the time stamps are uneven (intervals {} to {} ms, {} ms on average over the span)",
        ms(dmin),
        ms(dmax),
        ms(mean)
    );
    // A step in the stamps (the clock slipped by a few ms) is no jitter: quantisation and
    // jitter average out over 64 stamps, a slip leaves the mean residual of the stamps after it
    // off the line. (One slip of 4 ms at 100 Hz passed the bounds below and was smoothed away.)
    let slipped = {
        let res: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &ti)| ti - (a + b * i as f64))
            .collect();
        let chunk = (n / 8).clamp(2, 64);
        res.chunks(chunk)
            .filter(|c| c.len() == chunk)
            .any(|c| (c.iter().sum::<f64>() / chunk as f64).abs() > 0.25 * spread)
    };
    // Quantised or jittered around one rate: every stamp within 3/4 of the interval spread
    // of the uniform base, and the spread less than half an interval (a missing sample makes
    // an interval twice as long, a gap or a rate change moves stamps far from the line).
    if spread <= 0.5 * mean && max_dev <= 0.75 * spread && !slipped {
        if auto_fix {
            write_uniform_base(t, a, b, time_origin_s);
            report.push(format!(
                "{head}, but every stamp lies within {} ms of a uniform time base (quantised or jittered stamps): replaced by that time base, {:.3} Hz.",
                ms(max_dev),
                1.0 / b
            ));
        } else {
            report.push(format!(
                "{head}; every stamp lies within {} ms of a uniform time base at {:.3} Hz (auto_fix is off: the stamps are used as they are).",
                ms(max_dev),
                1.0 / b
            ));
        }
    } else {
        report.push(format!(
            "{head}, up to {} ms from a uniform time base (gaps, a slip or a changing rate): used as they are.",
            ms(max_dev)
        ));
    }
    true
}

/// Combine per-stream times read from CSVs onto one clock, in seconds: each entry is
/// (integer base subtracted while reading, offsets, factor to s). Epoch-like times (> 1e5 s)
/// are shifted so that the earliest stream starts at 0, and the shift (s) is returned; small
/// times are kept as they are (`None`).
pub(crate) fn align_times(
    parts: Vec<(i64, Vec<f64>, f64)>,
    report: &mut Vec<String>,
) -> (Vec<Vec<f64>>, Option<f64>) {
    let origin = parts.iter().map(|p| p.0).min().unwrap_or(0);
    // In the file's unit, relative to the smallest integer base: exact for integer stamps.
    let raw: Vec<(Vec<f64>, f64)> = parts
        .into_iter()
        .map(|(base, off, k)| {
            let b = base.wrapping_sub(origin) as f64;
            (off.into_iter().map(|o| b + o).collect(), k)
        })
        .collect();
    let start = raw
        .iter()
        .filter_map(|(t, k)| t.first().map(|x| x * k))
        .fold(f64::INFINITY, f64::min);
    let origin_s = raw.first().map_or(0.0, |(_, k)| origin as f64 * k);
    // Integer bases are only used for 16+ digit timestamps, which are always epoch-like.
    if origin == 0 && (start + origin_s).abs() <= 1e5 || !start.is_finite() {
        let out = raw
            .into_iter()
            .map(|(t, k)| t.into_iter().map(|x| x * k).collect())
            .collect();
        return (out, None);
    }
    let same_unit = raw.windows(2).all(|w| w[0].1 == w[1].1);
    let out: Vec<Vec<f64>> = if same_unit {
        // Subtract the first stamp in the file's unit, then scale: `1700000000004 ms` becomes
        // exactly 0.004 s, not 1700000000.004 − 1700000000 with the error of a 1.7e9 in f64.
        let first = raw
            .iter()
            .filter_map(|(t, _)| t.first().copied())
            .fold(f64::INFINITY, f64::min);
        let k = raw.first().map_or(1.0, |r| r.1);
        raw.into_iter()
            .map(|(t, _)| t.into_iter().map(|x| (x - first) * k).collect())
            .collect()
    } else {
        raw.into_iter()
            .map(|(t, k)| t.into_iter().map(|x| x * k - start).collect())
            .collect()
    };
    let shift = origin_s + start;
    let when = if is_unix_time(shift) {
        format!("Unix time {shift:.3} s, {}", iso_utc(shift))
    } else {
        format!("{shift:.3} s, not a Unix time (a clock since boot?)")
    };
    report.push(format!(
        "Timestamps are absolute (epoch) times: shifted so that the recording starts at 0 s; the shift ({when}) is kept as the time origin (time_origin_s)."
    ));
    (out, Some(shift))
}

/// Why the repeated stamps of one table are only their quantisation (see
/// `src/import/README.md`, "Uneven time stamps"): what [`explain_repeats`] measured, in the
/// stamps' own unit.
#[derive(Debug, Clone)]
pub(crate) struct Quantised {
    /// The quantum: the smallest step between stamps (1 for integer milliseconds).
    pub q: f64,
    /// The interval of the least-squares uniform time base (0.625 ms at 1.6 kHz).
    pub b: f64,
    /// The median nonzero interval of the stamps themselves (the rate they seem to say).
    pub median_step: f64,
    /// Largest distance of a stamp from the uniform base.
    pub max_dev: f64,
    /// Largest number of equal stamps in a row, and the most the quantum allows.
    pub max_run: usize,
    pub allowed_run: usize,
    /// Stamps equal to the one before, and the index of the first.
    pub repeats: usize,
    pub first_repeat: usize,
}

/// The least-squares line `t ≈ a + b·i` through `(i, t_i)`, centred for accuracy.
fn uniform_fit(t: &[f64]) -> (f64, f64) {
    let n = t.len();
    let ic = (n as f64 - 1.0) / 2.0;
    let tc = t.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &ti) in t.iter().enumerate() {
        let di = i as f64 - ic;
        sxy += di * (ti - tc);
        sxx += di * di;
    }
    let b = sxy / sxx;
    (tc - b * ic, b)
}

/// Stamps that repeat only because they are quantised more coarsely than the sampling
/// interval (a 1.6 kHz sensor logged with integer milliseconds: 0, 0, 1, 1, 2, 3, 3, …).
/// They are explained when all of these hold, else `None`:
/// - they never go back, and at least one repeats;
/// - every step is 0 or one quantum `q` (the smallest step): an interval shorter than the
///   quantum crosses at most one tick, so a 2-tick step after a repeat (a duplicated stamp
///   in a file at one tick per sample) is no quantisation;
/// - no more equal stamps in a row than fit in one quantum, ⌊q/b⌋ + 1;
/// - every stamp within `q` of the least-squares uniform base and the stamps' distances
///   from it spread over at most 1.25 `q` (quantisation spreads them over `q`; a clock that
///   slipped or paused moves the stamps after it off the band).
///
/// `t` in the file's unit, its stamps finite.
pub(crate) fn quantised_repeats(t: &[f64]) -> Option<Quantised> {
    check_quantised(t).ok()
}

/// Where stamps that look quantised (they never go back, some repeat, and 9 of 10 of their
/// nonzero steps are one quantum) stop being explained by it: the index of the stamp, why,
/// and the quantum.
pub(crate) struct QuantisationBreak {
    pub index: usize,
    pub why: String,
    /// The quantum, in the stamps' unit.
    pub q: f64,
}

/// [`quantised_repeats`], or why not: `Err(None)` when the stamps do not look quantised at
/// all, `Err(Some(break))` when they do up to a point (R6: such files were refused at their
/// first, harmless repeat).
fn check_quantised(t: &[f64]) -> std::result::Result<Quantised, Option<QuantisationBreak>> {
    let n = t.len();
    if n < 8 || t.iter().any(|x| !x.is_finite()) {
        return Err(None);
    }
    let t0 = t[0];
    let rel: Vec<f64> = t.iter().map(|&x| x - t0).collect();
    let steps: Vec<f64> = rel.windows(2).map(|w| w[1] - w[0]).collect();
    if steps.iter().any(|&d| d < 0.0) {
        return Err(None);
    }
    let repeats = steps.iter().filter(|&&d| d == 0.0).count();
    let Some(first_repeat) = steps.iter().position(|&d| d == 0.0).map(|i| i + 1) else {
        return Err(None);
    };
    let q = steps
        .iter()
        .copied()
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !q.is_finite() {
        return Err(None);
    }
    // Stamps read from decimals (0.1 ms) or large epoch values are not exact in binary.
    let scale = rel.iter().fold(0.0f64, |m, x| m.max(x.abs())) + t0.abs();
    let tol = 0.02 * q + 8.0 * f64::EPSILON * scale;
    let positive = steps.iter().filter(|&&d| d > 0.0).count();
    let one_quantum = steps
        .iter()
        .filter(|&&d| d > 0.0 && (d - q).abs() <= tol)
        .count();
    if 10 * one_quantum < 9 * positive {
        return Err(None);
    }
    let broken = |index: usize, why: String| Err(Some(QuantisationBreak { index, why, q }));
    if let Some(j) = steps.iter().position(|&d| d != 0.0 && (d - q).abs() > tol) {
        return broken(
            j + 1,
            format!(
                "the stamps step by {} quanta at once",
                fmt_sig(steps[j] / q, 3)
            ),
        );
    }
    let (a, b) = uniform_fit(&rel);
    if !(b > 0.0 && b.is_finite()) {
        return Err(None);
    }
    let allowed_run = ((q / b).floor() as usize).saturating_add(1);
    let mut max_run = 1usize;
    let mut run = 1usize;
    for (j, &d) in steps.iter().enumerate() {
        run = if d == 0.0 { run + 1 } else { 1 };
        if run > allowed_run {
            return broken(
                j + 1,
                format!("{run} equal stamps follow each other, more than the {allowed_run} a quantum holds at this rate"),
            );
        }
        max_run = max_run.max(run);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut first_off: Option<usize> = None;
    for (i, &x) in rel.iter().enumerate() {
        let r = x - (a + b * i as f64);
        lo = lo.min(r);
        hi = hi.max(r);
        if first_off.is_none() && (r.abs() > q + tol || hi - lo > 1.25 * q + tol) {
            first_off = Some(i);
        }
    }
    let max_dev = lo.abs().max(hi.abs());
    if let Some(i) = first_off {
        return broken(
            i,
            "the stamps have left the band a uniform clock's quantised stamps keep to (fitted over the whole file, so the cause — a lost or inserted sample, a clock that slipped or paused — may lie before)".to_string(),
        );
    }
    let mut sorted: Vec<f64> = steps.into_iter().filter(|&d| d > 0.0).collect();
    let mid = sorted.len() / 2;
    sorted.select_nth_unstable_by(mid, |x, y| x.total_cmp(y));
    Ok(Quantised {
        q,
        b,
        median_step: sorted[mid],
        max_dev,
        max_run,
        allowed_run,
        repeats,
        first_repeat,
    })
}

/// The rows kept once the rows repeating the row before exactly (time and values, as
/// [`drop_repeated_rows`] drops them) are left out.
fn rows_not_repeated(t: &[f64], values: &[&[f64]]) -> Vec<usize> {
    let same = |a: f64, b: f64| a == b || a.is_nan() && b.is_nan();
    let mut keep: Vec<usize> = Vec::with_capacity(t.len());
    for i in 0..t.len() {
        if let Some(&last) = keep.last() {
            let exact = t.get(i) == t.get(last)
                && values
                    .iter()
                    .all(|c| matches!((c.get(i), c.get(last)), (Some(&x), Some(&y)) if same(x, y)));
            if exact {
                continue;
            }
        }
        keep.push(i);
    }
    keep
}

/// For stamps that repeat, never go back and look quantised, but are not explained by it
/// ([`check_quantised`]): the row (index into `t`) where the explanation breaks, and why.
pub(crate) fn quantisation_break(t: &[f64], values: &[&[f64]]) -> Option<(usize, String, f64)> {
    if t.windows(2).all(|w| w[1] > w[0]) || t.windows(2).any(|w| w[1] < w[0]) {
        return None;
    }
    let keep = rows_not_repeated(t, values);
    let kept: Vec<f64> = keep.iter().filter_map(|&i| t.get(i).copied()).collect();
    // Quantised stamps repeat often (a third of them at 1.6 kHz in integer ms); a file with a
    // repeat or two is one whose duplicated stamp is the error to name.
    let repeats = kept.windows(2).filter(|w| w[1] == w[0]).count();
    if repeats < 3 || 100 * repeats < kept.len() {
        return None;
    }
    match check_quantised(&kept) {
        Err(Some(b)) => Some((keep.get(b.index).copied()?, b.why, b.q)),
        _ => None,
    }
}

/// For one table whose stamps repeat but never go back: the rows kept once the rows
/// repeating the row before exactly (time and values, as [`drop_repeated_rows`] drops them)
/// are left out, how many were left out, and the quantisation that explains the remaining
/// repeats ([`quantised_repeats`]). `None` when the stamps increase strictly (the common
/// case, untouched), go back, or repeat in a way quantisation does not explain: those are
/// left to [`drop_repeated_rows`] and its errors.
pub(crate) fn explain_repeats(t: &[f64], values: &[&[f64]]) -> Option<(Vec<usize>, Quantised)> {
    if t.windows(2).all(|w| w[1] > w[0]) || t.windows(2).any(|w| w[1] < w[0]) {
        return None;
    }
    let keep = rows_not_repeated(t, values);
    let kept: Vec<f64> = keep.iter().filter_map(|&i| t.get(i).copied()).collect();
    let qz = quantised_repeats(&kept)?;
    Some((keep, qz))
}

/// The first stamp that goes back (index `j`, `t[j] < t[j−1]`) when the repeats before it
/// are explained by quantisation ([`quantised_repeats`]): that step is the error to name.
pub(crate) fn step_back_after_quantised(t: &[f64]) -> Option<(usize, Quantised)> {
    let j = t.windows(2).position(|w| w[1] < w[0])? + 1;
    let qz = quantised_repeats(t.get(..j)?)?;
    Some((j, qz))
}

/// Put the stamps `t` (s) of rows whose repeats [`explain_repeats`] explained on their
/// least-squares uniform base; with an epoch origin the intercept goes into the origin, so t
/// starts at 0 (as in [`regularize_times`]). Returns the base's interval (s).
pub(crate) fn put_on_uniform_base(t: &mut [f64], time_origin_s: &mut Option<f64>) -> f64 {
    if t.len() < 2 {
        return f64::NAN;
    }
    let (a, b) = uniform_fit(t);
    write_uniform_base(t, a, b, time_origin_s);
    b
}

/// `t_i = a + b·i`; with an epoch origin the intercept goes into the origin instead, so t
/// starts at 0.
fn write_uniform_base(t: &mut [f64], a: f64, b: f64, time_origin_s: &mut Option<f64>) {
    let a = match time_origin_s {
        Some(o) => {
            *o += a;
            0.0
        }
        None => a,
    };
    t.iter_mut()
        .enumerate()
        .for_each(|(i, ti)| *ti = a + b * i as f64);
}

/// Drop rows that repeat the row before exactly (same time stamp, same values; phone exports
/// do this now and then), with a report line. A time stamp that repeats with other values, or
/// goes back, is an error naming the file and its line (found here, where lines are known).
/// `t` in the file's unit (`k_t` converts to s); `values` one slice per column, NaN equal to
/// NaN; `lines` the 1-based line of each row; `one_table`: the rows are the recording's
/// samples (the error then names the sample too). Returns the indices of the rows kept.
pub(crate) fn drop_repeated_rows(
    file: &str,
    t: &[f64],
    values: &[&[f64]],
    lines: &[u32],
    k_t: f64,
    one_table: bool,
    report: &mut Vec<String>,
) -> Result<Vec<usize>> {
    let line_of = |i: usize| lines.get(i).copied().unwrap_or(0) as usize;
    let same = |a: f64, b: f64| a == b || a.is_nan() && b.is_nan();
    let mut keep: Vec<usize> = Vec::with_capacity(t.len());
    let mut dropped: Vec<usize> = Vec::new();
    for i in 0..t.len() {
        if let Some(&last) = keep.last() {
            let (tp, ti) = (t[last], t[i]);
            if ti == tp && values.iter().all(|c| same(c[i], c[last])) {
                dropped.push(i);
                continue;
            }
            // (Stamps are parsed finite: no NaN here.)
            if ti <= tp {
                let message = if ti == tp {
                    format!(
                        "the time stamp repeats that of line {} with other values",
                        line_of(last)
                    )
                } else {
                    format!(
                        "the time stamp goes back {} s from line {}",
                        fmt_sig((tp - ti) * k_t, 6),
                        line_of(last)
                    )
                };
                let e = Error::new(ErrorCode::NonMonotonicTime, message)
                    .in_file(file)
                    .at_line(line_of(i));
                return Err(if one_table {
                    e.at_sample(keep.len())
                } else {
                    e
                });
            }
        }
        keep.push(i);
    }
    if let Some(&first) = dropped.first() {
        report.push(format!(
            "{file}: {} repeated row(s) (same time stamp and values as the row before) dropped; the first at line {}.",
            dropped.len(),
            line_of(first)
        ));
    }
    Ok(keep)
}

/// Names for a message: the first [`NAME_LIST_MAX`] (each cut to 40 characters), then how many
/// more. A file with thousands of columns must not make a message thousands of lines long.
pub(crate) fn name_list<S: AsRef<str>>(names: &[S]) -> String {
    let cut = |s: &str| -> String {
        if s.chars().count() > 40 {
            format!("{}…", s.chars().take(39).collect::<String>())
        } else {
            s.to_string()
        }
    };
    let mut out: Vec<String> = names
        .iter()
        .take(NAME_LIST_MAX)
        .map(|s| cut(s.as_ref()))
        .collect();
    if names.len() > NAME_LIST_MAX {
        out.push(format!("… and {} more", names.len() - NAME_LIST_MAX));
    }
    out.join(", ")
}

/// At most this many names are listed in one message (see [`name_list`]).
pub(crate) const NAME_LIST_MAX: usize = 20;

/// `x` with `digits` significant digits, without trailing zeros (`0.0034999999999998366` →
/// `0.0035`): a difference of time stamps is seldom exact in binary.
pub(crate) fn fmt_sig(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Infer a time unit from the median interval when the file does not say: the unit whose
/// sampling rate is closest to 100 Hz (log scale) among s, ms, µs, ns.
pub(crate) fn infer_time_factor(offsets: &[f64], what: &str, report: &mut Vec<String>) -> f64 {
    let mut d: Vec<f64> = offsets
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if d.is_empty() {
        return 1.0;
    }
    let mid = d.len() / 2;
    d.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let dt = d[mid];
    let (k, name) = [(1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")]
        .into_iter()
        .min_by(|a, b| {
            let da = (1.0 / (dt * a.0)).log10() - 2.0;
            let db = (1.0 / (dt * b.0)).log10() - 2.0;
            da.abs().total_cmp(&db.abs())
        })
        .unwrap_or((1.0, "s"));
    report.push(format!(
        "{what}: the time unit is not given; {name} assumed from the median interval ({} {name} = {:.2} Hz).",
        fmt_sig(dt, 4),
        1.0 / (dt * k)
    ));
    k
}

/// Decode bytes as text: UTF-8 (BOM allowed) or UTF-16 with a BOM. Binary data is an error.
fn decode<'a>(name: &str, bytes: &'a [u8]) -> Result<Cow<'a, str>> {
    let utf16 = |be: bool| -> Result<Cow<'a, str>> {
        let units: Vec<u16> = bytes[2..]
            .chunks_exact(2)
            .map(|c| {
                if be {
                    u16::from_be_bytes([c[0], c[1]])
                } else {
                    u16::from_le_bytes([c[0], c[1]])
                }
            })
            .collect();
        String::from_utf16(&units)
            .map(|t| whitespace_separated(classic_mac_line_ends(Cow::Owned(t))))
            .map_err(|_| Error::new(ErrorCode::UnknownFormat, "invalid UTF-16 text").in_file(name))
    };
    if bytes.starts_with(&[0xFF, 0xFE]) {
        return utf16(false);
    }
    if bytes.starts_with(&[0xFE, 0xFF]) {
        return utf16(true);
    }
    // (a compressed file is data too, but its remedy is known)
    if bytes.starts_with(&[0x1F, 0x8B]) {
        return Err(Error::new(
            ErrorCode::UnknownFormat,
            "this is gzip-compressed data: decompress it first (gunzip, or your archive tool); CSV, JSON and zip are read",
        )
        .in_file(name));
    }
    let binary = |at: usize| {
        Error::new(
            ErrorCode::UnknownFormat,
            format!(
                "not a text file (binary data at byte {at}); expected CSV, JSON or a zip of them"
            ),
        )
        .in_file(name)
    };
    let text = std::str::from_utf8(bytes).map_err(|e| binary(e.valid_up_to()))?;
    if let Some(at) = text.bytes().position(|b| b == 0) {
        return Err(binary(at));
    }
    Ok(whitespace_separated(classic_mac_line_ends(Cow::Borrowed(
        text,
    ))))
}

/// Values separated by spaces (a serial logger's `Serial.print(ax); Serial.print(' ')`, a
/// MATLAB `dlmwrite`): read as a comma-separated table, runs of spaces and tabs making one
/// separator — when no line of the first 50 holds a comma, semicolon, tab or bar, and at least
/// two of them (and most) split into the same number (4 or more) of fields; only the lines of
/// that number of fields are converted. Line numbers and field numbers are unchanged. They
/// were "could not recognise the format" (R21).
fn whitespace_separated(text: Cow<'_, str>) -> Cow<'_, str> {
    let sample: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with(['#', '%']) && !l.starts_with("//"))
        .take(50)
        .collect();
    if sample.len() < 2 || sample.iter().any(|l| l.contains([',', ';', '\t', '|'])) {
        return text;
    }
    let fields = |l: &str| l.split_whitespace().count();
    let last = fields(sample[sample.len() - 1]);
    let same = sample.iter().filter(|l| fields(l) == last).count();
    if last < 4 || same < 2 || 2 * same < sample.len() {
        return text;
    }
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let (body, end) = match line.strip_suffix('\n') {
            Some(b) => (b.strip_suffix('\r').unwrap_or(b), &line[b.len()..]),
            None => (line, ""),
        };
        let body_trimmed = body.trim();
        // (a line of another count — a banner, a header whose names hold spaces — is left as it
        // is: without a separator it is skipped as text before the table)
        if body_trimmed.starts_with(['#', '%'])
            || body_trimmed.starts_with("//")
            || fields(body) != last
        {
            out.push_str(body);
        } else {
            for (i, f) in body.split_whitespace().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(f);
            }
        }
        out.push_str(end);
    }
    Cow::Owned(out)
}

/// Text whose lines end in CR alone (classic Mac OS; Excel's "CSV (Macintosh)") read with a
/// line per CR, as written: it was one line, and then "missing column" (R21). Line numbers
/// are unchanged.
fn classic_mac_line_ends(text: Cow<'_, str>) -> Cow<'_, str> {
    if !text.contains('\n') && text.contains('\r') {
        Cow::Owned(text.replace('\r', "\n"))
    } else {
        text
    }
}

fn is_zip(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06")
}

/// Largest total size of the files extracted from zips (guards against zip bombs).
const MAX_UNZIPPED: u64 = 1 << 30;

fn expand_zip(
    name: &str,
    bytes: &[u8],
    depth: usize,
    out: &mut Vec<TextFile<'_>>,
    report: &mut Vec<String>,
    total: &mut u64,
) -> Result<()> {
    use std::io::Read;
    let zip_err = |msg: String| Error::new(ErrorCode::Parse, msg).in_file(name);
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| zip_err(format!("cannot read the zip archive: {e}")))?;
    // Spreadsheets are zips too: said as what they are (the message listed their parts, R21).
    let names: Vec<String> = archive.file_names().map(str::to_string).collect();
    let has = |f: &str| names.iter().any(|n| n == f);
    let opendocument = has("content.xml") && has("mimetype");
    let spreadsheet = opendocument && {
        let mut kind = String::new();
        archive
            .by_name("mimetype")
            .ok()
            .and_then(|mut m| m.by_ref().take(200).read_to_string(&mut kind).ok());
        kind.contains("spreadsheet")
    };
    let sheet = if has("xl/workbook.xml") {
        Some("an Excel workbook (.xlsx)")
    } else if spreadsheet {
        Some("an OpenDocument spreadsheet (.ods)")
    } else if opendocument {
        Some("an OpenDocument document")
    } else if has("Index/Document.iwa") {
        Some("an Apple iWork document (Numbers, Pages or Keynote)")
    } else {
        None
    };
    if let Some(what) = sheet {
        return Err(Error::new(
            ErrorCode::UnknownFormat,
            format!("this is {what}, which is not read: export or save it as CSV (one file per sheet; phyphox: export \"CSV (comma, decimal point)\") and import that"),
        )
        .in_file(name));
    }
    for i in 0..archive.len() {
        let mut entry = archive
            .by_index(i)
            .map_err(|e| zip_err(format!("cannot read entry {i} of the zip archive: {e}")))?;
        if entry.is_dir() {
            continue;
        }
        let inner = entry.name().to_string();
        let base = inner.rsplit('/').next().unwrap_or(&inner);
        if inner.starts_with("__MACOSX/") || base.starts_with("._") || base == ".DS_Store" {
            continue;
        }
        let size = entry.size();
        *total = total.saturating_add(size);
        if *total > MAX_UNZIPPED {
            return Err(zip_err(format!(
                "the zip archive expands to more than {} MiB",
                MAX_UNZIPPED >> 20
            )));
        }
        let mut data = Vec::with_capacity(size.min(1 << 28) as usize);
        entry
            .by_ref()
            .take(MAX_UNZIPPED)
            .read_to_end(&mut data)
            .map_err(|e| zip_err(format!("cannot decompress '{inner}': {e}")))?;
        let full = format!("{name}/{inner}");
        if is_zip(&data) {
            if depth < 2 {
                expand_zip(&full, &data, depth + 1, out, report, total)?;
            }
            continue;
        }
        // A UTF-8 entry becomes its text without a copy (decode has checked it).
        let decoded = decode(&full, &data).map(|text| match text {
            Cow::Owned(s) => Some(s),
            Cow::Borrowed(_) => None,
        });
        let text = match decoded {
            Ok(Some(s)) => Ok(s),
            Ok(None) => String::from_utf8(data).map_err(|_| ()),
            Err(_) => Err(()),
        };
        match text {
            Ok(text) => out.push(TextFile {
                name: full,
                text: Cow::Owned(text),
            }),
            Err(()) => report.push(format!("Skipped '{full}' in the zip: not a text file.")),
        }
    }
    Ok(())
}

/// Header fields of a text's first non-comment line, lower case (for detection).
fn header_fields(text: &str) -> Vec<String> {
    match csv::Csv::parse(text, "") {
        Ok(c) => c.header.iter().map(|h| h.to_lowercase()).collect(),
        Err(_) => Vec::new(),
    }
}

fn looks_json(text: &str) -> bool {
    text.trim_start_matches('\u{feff}')
        .trim_start()
        .starts_with('{')
}

/// File names (lower case, no extension) of Sensor Logger's per-sensor CSVs.
const SENSOR_LOGGER_FILES: &[&str] = &[
    "accelerometer",
    "accelerometeruncalibrated",
    "totalacceleration",
    "gravity",
    "gyroscope",
    "gyroscopeuncalibrated",
    "magnetometer",
    "magnetometeruncalibrated",
    "orientation",
    "metadata",
];

/// A header (lower case) of phyphox's: `Time (s)` and a sensor's `… x (unit)` column.
pub(crate) fn is_phyphox_header(h: &[String]) -> bool {
    let has_time = h.iter().any(|x| x == "time (s)");
    let sensor = h.iter().any(|x| {
        x.starts_with("acceleration x")
            || x.starts_with("linear acceleration x")
            || x.starts_with("gyroscope x")
            || x.starts_with("magnetic field x")
    });
    has_time && sensor
}

fn detect(files: &[TextFile]) -> Result<Format> {
    if files.iter().all(|f| looks_json(&f.text)) {
        return Ok(Format::Json);
    }
    let mut any_csv = false;
    let mut phyphox = false;
    for f in files.iter().filter(|f| !looks_json(&f.text)) {
        let h = header_fields(&f.text);
        if h.len() >= 2 {
            any_csv = true;
        }
        // Sensor Logger writes one file per sensor with the columns `time,seconds_elapsed`
        // and `x,y,z` (or other per-sensor columns under a known file name). A single table
        // with every sensor's columns and a `seconds_elapsed` time column is a generic CSV.
        let has = |name: &str| h.iter().any(|x| x == name);
        let xyz = has("x") && has("y") && has("z");
        let sl_name = SENSOR_LOGGER_FILES.contains(&f.stem().as_str());
        if xyz && (has("seconds_elapsed") || sl_name && has("time"))
            || sl_name && has("seconds_elapsed") && has("time")
        {
            return Ok(Format::SensorLogger);
        }
        phyphox |= is_phyphox_header(&h);
    }
    if phyphox {
        return Ok(Format::Phyphox);
    }
    if any_csv {
        return Ok(Format::GenericCsv);
    }
    let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
    Err(Error::new(
        ErrorCode::UnknownFormat,
        format!(
            "could not recognise the format of {}: expected a CSV with a header, a JSON object, a Sensor Logger or phyphox export",
            names.join(", ")
        ),
    ))
}

/// The layout of one CSV file for the generic reader (columns, what the header detection
/// found, the first rows): to choose its columns by hand when the names say nothing
/// (`MISSING_COLUMN`). Errors: a zip or binary data (`UNKNOWN_FORMAT`), an empty file (`PARSE`),
/// a table with a time column per sensor (phyphox's combined export; `UNKNOWN_FORMAT`: a
/// mapping has one time column for all sensors, and the message says a phyphox table is read
/// as it is, without one).
pub fn inspect_csv(file: &InputFile) -> Result<CsvLayout> {
    if is_zip(file.bytes) {
        return Err(Error::new(
            ErrorCode::UnknownFormat,
            "this is a zip archive; its columns can be chosen in one of its CSV files",
        )
        .in_file(file.name));
    }
    if file.bytes.is_empty() {
        return Err(Error::new(ErrorCode::Parse, "the file is empty").in_file(file.name));
    }
    let text = decode(file.name, file.bytes)?;
    if looks_json(&text) {
        return Err(Error::new(
            ErrorCode::UnknownFormat,
            "this is JSON, not a CSV: it has no columns to choose",
        )
        .in_file(file.name));
    }
    generic::layout(&text, file.name)
}

/// Import a recording from one or more files (zips are expanded). The format is detected from
/// the content unless `opts.format` is set. The order of `files` does not matter.
pub fn import(files: &[InputFile], opts: &ImportOptions) -> Result<Imported> {
    if files.is_empty() {
        return Err(Error::new(ErrorCode::InvalidOptions, "no file given"));
    }
    let mut report = Vec::new();
    let mut texts = Vec::new();
    let mut total = 0u64;
    let mut sorted: Vec<&InputFile> = files.iter().collect();
    sorted.sort_by(|a, b| a.name.cmp(b.name).then(a.bytes.cmp(b.bytes)));
    for f in sorted {
        if f.bytes.is_empty() {
            return Err(Error::new(ErrorCode::Parse, "the file is empty").in_file(f.name));
        }
        if is_zip(f.bytes) {
            expand_zip(f.name, f.bytes, 0, &mut texts, &mut report, &mut total)?;
        } else {
            texts.push(TextFile {
                name: f.name.to_string(),
                text: decode(f.name, f.bytes)?,
            });
        }
    }
    texts.sort_by(|a, b| a.name.cmp(&b.name));
    if texts.is_empty() {
        return Err(Error::new(
            ErrorCode::UnknownFormat,
            "no text file found in the input (empty zip?)",
        ));
    }
    let format = match opts.format {
        Some(f) => {
            report.push(format!("Format {} (as requested).", f.name()));
            f
        }
        None => {
            let f = detect(&texts)?;
            report.push(format!("Detected format: {}.", f.name()));
            f
        }
    };
    match format {
        Format::GenericCsv => generic::import_generic(&texts, opts, report),
        Format::SensorLogger => phone::sensor_logger(&texts, opts, report),
        Format::Phyphox => phone::phyphox(&texts, opts, report),
        Format::Json => json::import_json(&texts, opts, report),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_utf8_file_is_read_in_place_and_utf16_is_converted() {
        // A large CSV must not be held twice during the import (the wasm memory it takes
        // never shrinks): its text is the caller's bytes.
        let bytes = b"t,ax\n0,1\n";
        let text = decode("a.csv", bytes).expect("utf-8");
        assert!(matches!(text, Cow::Borrowed(_)));
        assert_eq!(text.as_ptr(), bytes.as_ptr());
        let utf16: Vec<u8> = [0xFF, 0xFE]
            .into_iter()
            .chain("t,ax\n".encode_utf16().flat_map(u16::to_le_bytes))
            .collect();
        let text = decode("b.csv", &utf16).expect("utf-16");
        assert!(matches!(text, Cow::Owned(_)));
        assert_eq!(text, "t,ax\n");
        let e = decode("c.csv", b"t\0x").unwrap_err();
        assert_eq!(e.code, ErrorCode::UnknownFormat);
    }
}
