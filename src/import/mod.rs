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
    to_calibrated_csv, to_generic_csv, trajectory_csv, trajectory_geojson, GeoOrigin,
};
pub use generic::{read_generic_csv, CsvLayout};

use crate::error::{Error, ErrorCode, Result};
use crate::recording::{Recording, Stream};
use serde::{Deserialize, Serialize};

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
    Index(usize),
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
    pub t: Option<ColumnRef>,
    pub acc_x: Option<ColumnRef>,
    pub acc_y: Option<ColumnRef>,
    pub acc_z: Option<ColumnRef>,
    pub gyr_x: Option<ColumnRef>,
    pub gyr_y: Option<ColumnRef>,
    pub gyr_z: Option<ColumnRef>,
    pub mag_x: Option<ColumnRef>,
    pub mag_y: Option<ColumnRef>,
    pub mag_z: Option<ColumnRef>,
    pub time_unit: Option<String>,
    pub acc_unit: Option<String>,
    pub gyr_unit: Option<String>,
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
    pub mapping: Option<ColumnMapping>,
    /// Resample onto a uniform time base at this rate (Hz). Phone formats with separate
    /// streams are always resampled, by default at the gyroscope's median rate.
    pub resample_hz: Option<f64>,
    /// Fix what the physics checks find (units, gyro scale/axes), each with a report line.
    pub auto_fix: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            format: None,
            mapping: None,
            resample_hz: None,
            auto_fix: true,
        }
    }
}

/// One input file: its name (used for detection and in messages) and its bytes.
#[derive(Debug, Clone, Copy)]
pub struct InputFile<'a> {
    pub name: &'a str,
    pub bytes: &'a [u8],
}

/// The result of an import.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Imported {
    pub recording: Recording,
    pub format: Format,
    /// What was detected and fixed, as sentences for the user.
    pub report: Vec<String>,
    /// `android` or `ios` when the file says so.
    pub platform: Option<String>,
}

/// A decoded text file (name, text). Names inside zips are `archive.zip/inner/path`.
pub(crate) struct TextFile {
    pub name: String,
    pub text: String,
}

impl TextFile {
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
        acc,
        gyr,
        mag,
        shared_time,
        file,
        lines,
        ..
    } = raw;
    let mut rec = if shared_time && opts.resample_hz.is_none() {
        Recording::new(acc.t, acc.v, gyr.v, mag.map(|m| m.v))
            .map_err(|e| locate(e, &file, &lines))?
    } else {
        Recording::from_streams(&acc, &gyr, mag.as_ref(), opts.resample_hz)
            .map_err(|e| locate(e, &file, &None))?
    };
    if let Some(f) = checks::gyro_finding(&rec) {
        if opts.auto_fix {
            rec.gyr.iter_mut().for_each(|w| *w = f.matrix * *w);
            report.push(format!(
                "{} The gyroscope was corrected accordingly.",
                f.message
            ));
        } else {
            report.push(format!("{} (auto_fix is off: not corrected)", f.message));
        }
    }
    report.push(format!(
        "Imported {} samples over {:.3} s ({:.2} Hz){}.",
        rec.len(),
        rec.duration(),
        1.0 / rec.median_dt(),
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
    })
}

/// Combine per-stream times read from CSVs onto one clock, in seconds: each entry is
/// (integer base subtracted while reading, offsets, factor to s). Epoch-like times (> 1e5 s)
/// are shifted so that the earliest stream starts at 0; small times are kept as they are.
pub(crate) fn align_times(
    parts: Vec<(i64, Vec<f64>, f64)>,
    report: &mut Vec<String>,
) -> Vec<Vec<f64>> {
    let origin = parts.iter().map(|p| p.0).min().unwrap_or(0);
    let mut out: Vec<Vec<f64>> = parts
        .into_iter()
        .map(|(base, off, k)| {
            // The integer difference is exact; only then is it converted to f64.
            let b = base.wrapping_sub(origin) as f64;
            off.into_iter().map(|o| (b + o) * k).collect()
        })
        .collect();
    let start = out
        .iter()
        .filter_map(|t| t.first().copied())
        .fold(f64::INFINITY, f64::min);
    // Integer bases are only used for 16+ digit timestamps, which are always epoch-like.
    if origin != 0 || start.abs() > 1e5 {
        let shift = if start.is_finite() { start } else { 0.0 };
        for t in out.iter_mut() {
            t.iter_mut().for_each(|x| *x -= shift);
        }
        report.push(
            "Timestamps are absolute (epoch) times: shifted so that the recording starts at 0 s."
                .into(),
        );
    }
    out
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
fn decode(name: &str, bytes: &[u8]) -> Result<String> {
    let utf16 = |be: bool| -> Result<String> {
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
            .map_err(|_| Error::new(ErrorCode::UnknownFormat, "invalid UTF-16 text").in_file(name))
    };
    if bytes.starts_with(&[0xFF, 0xFE]) {
        return utf16(false);
    }
    if bytes.starts_with(&[0xFE, 0xFF]) {
        return utf16(true);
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
    Ok(text.to_string())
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
    out: &mut Vec<TextFile>,
    report: &mut Vec<String>,
    total: &mut u64,
) -> Result<()> {
    use std::io::Read;
    let zip_err = |msg: String| Error::new(ErrorCode::Parse, msg).in_file(name);
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| zip_err(format!("cannot read the zip archive: {e}")))?;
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
        match decode(&full, &data) {
            Ok(text) => out.push(TextFile { name: full, text }),
            Err(_) => report.push(format!("Skipped '{full}' in the zip: not a text file.")),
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
        if h.iter().any(|x| x == "seconds_elapsed") {
            return Ok(Format::SensorLogger);
        }
        let has_time = h.iter().any(|x| x == "time (s)");
        let sensor = h.iter().any(|x| {
            x.starts_with("acceleration x")
                || x.starts_with("linear acceleration x")
                || x.starts_with("gyroscope x")
                || x.starts_with("magnetic field x")
        });
        phyphox |= has_time && sensor;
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
/// (`MISSING_COLUMN`). Errors: a zip or binary data (`UNKNOWN_FORMAT`), an empty file (`PARSE`).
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
