//! A small, allocation-light CSV reader shared by every CSV-based format, and the header
//! vocabulary of the generic CSV format (column names and unit spellings).
//!
//! What it handles: UTF-8 BOM, CRLF or LF line ends, `,` `;` `\t` `|` separators (detected on the
//! header line), decimal commas when the separator is not `,`, quoted fields (quotes inside a
//! field doubled, no line breaks inside quotes), blank lines, a truncated last line (dropped
//! with a report line). Numeric cells are parsed straight from the input slice: only cells with
//! a decimal comma are copied, into a stack buffer.

use crate::error::{Error, ErrorCode, Result};

/// Physical quantity of a column, used to interpret unit spellings (`g` is gravity for the
/// accelerometer but Gauss for the magnetometer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Quantity {
    Time,
    Acc,
    Gyr,
    Mag,
}

impl Quantity {
    pub(crate) fn si_name(self) -> &'static str {
        match self {
            Quantity::Time => "s",
            Quantity::Acc => "m/s^2",
            Quantity::Gyr => "rad/s",
            Quantity::Mag => "uT",
        }
    }
}

/// Standard gravity (m/s²) used to convert g to m/s².
const G0: f64 = crate::recording::STANDARD_GRAVITY;

/// Normalise a unit spelling: lower case, no spaces, `µ`/`μ` → `u`, `²` → `2`, `°` → `deg`,
/// `^` and `*` removed.
fn normalize_unit(u: &str) -> String {
    let mut s = String::with_capacity(u.len());
    for c in u.trim().chars() {
        match c {
            'µ' | 'μ' => s.push('u'),
            '²' => s.push('2'),
            '°' => s.push_str("deg"),
            '^' | '*' | ' ' | '"' | '\'' => {}
            c => s.extend(c.to_lowercase()),
        }
    }
    s
}

/// Factor converting a value in unit `unit` of quantity `q` to the crate's internal unit
/// (s, m/s², rad/s, µT). `None` if the spelling is unknown.
pub(crate) fn unit_factor(q: Quantity, unit: &str) -> Option<f64> {
    let u = normalize_unit(unit);
    let u = u.as_str();
    let f = match q {
        Quantity::Time => match u {
            "s" | "sec" | "secs" | "second" | "seconds" => 1.0,
            "ms" | "msec" | "millis" | "millisecond" | "milliseconds" => 1e-3,
            "us" | "usec" | "micros" | "microsecond" | "microseconds" => 1e-6,
            "ns" | "nsec" | "nanos" | "nanosecond" | "nanoseconds" => 1e-9,
            _ => return None,
        },
        Quantity::Acc => match u {
            "m/s2" | "mps2" | "ms2" | "m/s/s" | "ms-2" | "m/sec2" | "m.s-2" | "m/s²" => 1.0,
            "g" | "g0" | "gee" => G0,
            "mg" | "millig" => G0 * 1e-3,
            _ => return None,
        },
        Quantity::Gyr => match u {
            "rad/s" | "radps" | "rads" | "rps" | "rad/sec" | "rads-1" | "rad.s-1" => 1.0,
            "deg/s" | "dps" | "degps" | "degs" | "deg/sec" | "degs-1" | "deg.s-1" => {
                std::f64::consts::PI / 180.0
            }
            _ => return None,
        },
        Quantity::Mag => match u {
            "ut" | "microtesla" => 1.0,
            "mt" | "millitesla" => 1e3,
            "nt" | "nanotesla" => 1e-3,
            "t" | "tesla" => 1e6,
            "g" | "gauss" | "gs" => 100.0,
            "mg" | "mgauss" | "milligauss" => 0.1,
            _ => return None,
        },
    };
    Some(f)
}

/// Whether `token` is a unit spelling of any quantity (used to split `acc_x_mps2`).
fn is_unit_token(token: &str) -> bool {
    [Quantity::Time, Quantity::Acc, Quantity::Gyr, Quantity::Mag]
        .iter()
        .any(|&q| unit_factor(q, token).is_some())
}

/// What a column holds, as recognised from its header name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    Time,
    /// Accelerometer axis (0 = x) including gravity.
    Acc(usize),
    /// Gravity-free ("linear", "user") acceleration axis: not usable for calibration.
    LinAcc(usize),
    Gyr(usize),
    Mag(usize),
}

/// Split a header name into its base (letters and digits only, lower case) and its unit:
/// `acc_x_mps2` → (`accx`, `mps2`), `Acceleration x (m/s^2)` → (`accelerationx`, `m/s^2`),
/// `gyro_x[deg/s]` → (`gyrox`, `deg/s`).
pub(crate) fn split_unit(name: &str) -> (String, Option<String>) {
    let name = name.trim().trim_start_matches('\u{feff}');
    let (base, unit) = if let Some(open) = name.rfind(['(', '[', '{']) {
        let close = name[open..].find([')', ']', '}']).map(|c| open + c);
        let inner = match close {
            Some(c) => &name[open + 1..c],
            None => &name[open + 1..],
        };
        (name[..open].to_string(), Some(inner.trim().to_string()))
    } else {
        let tokens: Vec<&str> = name
            .split(['_', ' ', '.', '-'])
            .filter(|t| !t.is_empty())
            .collect();
        match tokens.split_last() {
            Some((last, rest)) if !rest.is_empty() && is_unit_token(last) => {
                // `acc_x_mps2`: strip the unit token. Recompose the rest of the name from the
                // original text so that e.g. `ms-2` stays one token.
                (rest.join("_"), Some(last.to_string()))
            }
            _ => {
                // `ms-2` is split by '-': retry with '-' kept.
                let t2: Vec<&str> = name.split(['_', ' ']).filter(|t| !t.is_empty()).collect();
                match t2.split_last() {
                    Some((last, rest)) if !rest.is_empty() && is_unit_token(last) => {
                        (rest.join("_"), Some(last.to_string()))
                    }
                    _ => (name.to_string(), None),
                }
            }
        }
    };
    let base: String = base
        .chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(|c| c.to_lowercase())
        .collect();
    (base, unit.filter(|u| !u.is_empty()))
}

/// Recognise a header name. Returns the role and the unit spelling found in the name.
pub(crate) fn classify(name: &str) -> (Option<Role>, Option<String>) {
    let (base, unit) = split_unit(name);
    const TIME: &[&str] = &[
        "t",
        "time",
        "times",
        "timestamp",
        "timestamps",
        "ts",
        "sec",
        "secs",
        "seconds",
        "secondselapsed",
        "elapsed",
        "elapsedtime",
        "timeelapsed",
        "timesec",
        "timestampns",
        "sensortimestamp",
        // SensorLog (iOS): one row per sample of all sensors, stamped by the accelerometer's
        "accelerometertimestampsincereboot",
    ];
    if TIME.contains(&base.as_str()) {
        return (Some(Role::Time), unit);
    }
    // A qualifier after the axis (`gyro_x_raw`, `acc_x_uncal`, `gyro_x_cal`) is read without it
    // here; [`variant`] still reads it to choose among the columns of an axis.
    let base = if matches!(base.chars().last(), Some('x' | 'y' | 'z')) {
        base
    } else {
        UNCALIBRATED
            .iter()
            .chain(PROCESSED)
            .filter_map(|q| base.strip_suffix(q))
            .find(|b| b.len() >= 2 && matches!(b.chars().last(), Some('x' | 'y' | 'z')))
            .map_or(base.clone(), str::to_string)
    };
    let axis = match base.chars().last() {
        Some('x') => 0,
        Some('y') => 1,
        Some('z') => 2,
        _ => return (None, unit),
    };
    let prefix = &base[..base.len() - 1];
    // g-force (Physics Toolbox Sensor Suite's `gFx`): the accelerometer with gravity, in g
    if is_gforce_prefix(prefix) {
        return (Some(Role::Acc(axis)), unit.or_else(|| Some("g".into())));
    }
    let role = if (prefix.contains("linear") || prefix.contains("user") || prefix == "la")
        && prefix.contains("acc")
        || prefix == "linacc"
        || prefix == "la"
    {
        Some(Role::LinAcc(axis))
    } else if prefix == "a"
        || prefix.starts_with("acc")
        || prefix == "totalacc"
        || prefix == "totalacceleration"
        || prefix == "rawacc"
        || prefix == "f"
        || prefix == "specificforce"
    {
        Some(Role::Acc(axis))
    } else if prefix == "g"
        || prefix == "w"
        || prefix == "omega"
        || prefix.starts_with("gyr")
        || prefix.starts_with("angularvel")
        || prefix.starts_with("angvel")
        || prefix.starts_with("rotationrate")
        || prefix == "rate"
        || prefix == "rawgyr"
    {
        Some(Role::Gyr(axis))
    } else if prefix == "m"
        || prefix == "b"
        || prefix == "h"
        || prefix.starts_with("mag")
        || prefix == "field"
        || prefix == "rawmag"
        || prefix == "compass"
    {
        Some(Role::Mag(axis))
    } else {
        None
    };
    (role, unit)
}

fn is_gforce_prefix(prefix: &str) -> bool {
    matches!(prefix, "gf" | "gforce")
}

/// Whether a header name is a g-force column (`gFx`, `g-Force Y`): Physics Toolbox Sensor
/// Suite writes them beside `ax,ay,az`, which there are the linear acceleration (gravity
/// removed).
pub(crate) fn is_gforce(name: &str) -> bool {
    let (base, _) = split_unit(name);
    matches!(base.chars().last(), Some('x' | 'y' | 'z'))
        && is_gforce_prefix(&base[..base.len() - 1])
}

/// Qualifiers of an uncalibrated stream ([`Variant::Uncalibrated`]), before or after the axis.
const UNCALIBRATED: &[&str] = &["uncalibrated", "uncal", "raw"];
/// Qualifiers of a device-processed stream ([`Variant::Processed`]), before or after the axis.
const PROCESSED: &[&str] = &[
    "calibrated",
    "calib",
    "cal",
    "corrected",
    "compensated",
    "filtered",
    "fused",
    "smoothed",
];

/// What the words of a signal column's name say about it, to choose among several columns of
/// the same axis (`gyro_x`, `gyro_uncal_x`, `gyro_bias_x`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Variant {
    /// `uncal`, `uncalibrated`, `raw`: what self-calibration needs (preferred).
    Uncalibrated,
    /// No qualifier.
    Plain,
    /// `calibrated`, `calib`, `cal`, `corrected`, `compensated`, `filtered`, `fused`, `smoothed`: already
    /// processed by the device (used only when nothing else is there).
    Processed,
    /// `bias`, `offset`, `accuracy`, `std`, `noise`, … : not the signal at all, never used.
    Auxiliary,
}

/// The [`Variant`] of a column name (case-insensitive, separators ignored).
pub(crate) fn variant(name: &str) -> Variant {
    let (base, _) = split_unit(name);
    const AUX: &[&str] = &[
        "bias",
        "offset",
        "accuracy",
        "std",
        "sigma",
        "stdev",
        "variance",
        "var",
        "noise",
        "drift",
        "error",
        "err",
        "cov",
        "uncertainty",
        "temp",
        "status",
        "quality",
        "scale",
        "misalign",
        "count",
    ];
    // Word-wise on the original name where it has separators (`gyro_cal_x`), else on the
    // letters of its base (`gyroBiasX`, lower-cased).
    let words: Vec<String> = name
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(|w| w.to_lowercase())
        .collect();
    let has_word = |list: &[&str]| words.iter().any(|w| list.contains(&w.as_str()));
    let contains = |list: &[&str]| {
        list.iter()
            .filter(|k| k.len() >= 4)
            .any(|k| base.contains(k))
    };
    if has_word(AUX) || contains(AUX) {
        Variant::Auxiliary
    } else if base.contains("uncal") || has_word(&["raw"]) || base.starts_with("raw") {
        Variant::Uncalibrated
    } else if has_word(PROCESSED) || contains(PROCESSED) {
        Variant::Processed
    } else {
        Variant::Plain
    }
}

/// Why a numeric cell could not be read.
#[derive(Debug)]
enum NumErr {
    Empty,
    NonFinite,
    Bad,
}

/// Parse one numeric cell without allocating. With `decimal_comma`, `,` is read as `.`.
#[inline]
fn parse_num(cell: &str, decimal_comma: bool) -> std::result::Result<f64, NumErr> {
    let cell = cell.trim();
    if cell.is_empty() {
        return Err(NumErr::Empty);
    }
    let v = if decimal_comma && cell.as_bytes().contains(&b',') {
        let mut buf = [0u8; 64];
        let b = cell.as_bytes();
        if b.len() > buf.len() {
            return Err(NumErr::Bad);
        }
        for (o, &c) in buf.iter_mut().zip(b) {
            *o = if c == b',' { b'.' } else { c };
        }
        // Only ASCII bytes were replaced by ASCII bytes: still valid UTF-8.
        let s = std::str::from_utf8(&buf[..b.len()]).map_err(|_| NumErr::Bad)?;
        s.parse::<f64>().map_err(|_| NumErr::Bad)?
    } else {
        cell.parse::<f64>().map_err(|_| NumErr::Bad)?
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(NumErr::NonFinite)
    }
}

/// Split one line into fields (slices of `line`), reusing `out`. Quoted fields lose their
/// enclosing quotes; doubled quotes inside are left as they are (only header names need them
/// unescaped, see [`unquote`]).
#[inline]
fn split_fields<'b>(line: &'b str, sep: u8, out: &mut Vec<&'b str>) {
    out.clear();
    let bytes = line.as_bytes();
    if !bytes.contains(&b'"') {
        // Fast path: no quotes anywhere on the line.
        let mut start = 0;
        for (i, &c) in bytes.iter().enumerate() {
            if c == sep {
                out.push(&line[start..i]);
                start = i + 1;
            }
        }
        out.push(&line[start..]);
        return;
    }
    let mut i = 0;
    let n = bytes.len();
    loop {
        // Skip spaces before a quote.
        let mut j = i;
        while j < n && bytes[j] == b' ' {
            j += 1;
        }
        if j < n && bytes[j] == b'"' {
            let start = j + 1;
            let mut k = start;
            let mut end = n;
            while k < n {
                if bytes[k] == b'"' {
                    if k + 1 < n && bytes[k + 1] == b'"' {
                        k += 2;
                        continue;
                    }
                    end = k;
                    break;
                }
                k += 1;
            }
            out.push(&line[start..end]);
            // Move past the closing quote to the next separator.
            let mut m = (end + 1).min(n);
            while m < n && bytes[m] != sep {
                m += 1;
            }
            if m >= n {
                return;
            }
            i = m + 1;
        } else {
            let mut m = i;
            while m < n && bytes[m] != sep {
                m += 1;
            }
            out.push(&line[i..m]);
            if m >= n {
                return;
            }
            i = m + 1;
        }
    }
}

/// Undo doubled quotes in a quoted header field.
fn unquote(s: &str) -> String {
    s.replace("\"\"", "\"").trim().to_string()
}

/// A CSV file split into its header and its body (not yet parsed).
pub(crate) struct Csv<'a> {
    pub file: String,
    pub sep: u8,
    /// Whether `,` inside numeric cells is a decimal separator (separator is not `,`).
    pub decimal_comma: bool,
    pub header: Vec<String>,
    /// 1-based line number of the header.
    pub header_line: usize,
    /// Whether the first line was data, not names (the "header" then holds the first row).
    pub headerless: bool,
    body: &'a str,
    /// 1-based line number of the first body line.
    body_line: usize,
}

/// Numeric columns read from a CSV body.
pub(crate) struct Columns {
    /// One vector per requested column, in the requested order.
    pub data: Vec<Vec<f64>>,
    /// For the time column read as integers (epoch ns…): the first row's integer value, which
    /// was subtracted from every row so that the offsets are exact in f64. 0 otherwise.
    pub time_base: i64,
    /// 1-based file line of each row (to turn a sample index into a line number).
    pub lines: Vec<u32>,
    /// How many cells held a decimal comma (only counted when decimal commas are read).
    pub decimal_commas: usize,
    /// The rows (line, ascending) whose `sparse` sensors were written `nan` and read as absent,
    /// with those sensors (bit i: the i-th sensor of `sparse`): if the table shows that sensor
    /// has a sample there, the error names the `nan`.
    pub nan_lines: Vec<(u32, u8)>,
    /// With [`ReadSpec::padded_end`]: the first line of the padding (every requested cell
    /// empty from there to the end of the file) and how many lines it has.
    pub padding: Option<(usize, usize)>,
}

/// `nan`, in any case, signed as C's printf writes it (`-nan`), spaces around.
fn is_nan_word(cell: &str) -> bool {
    cell.trim()
        .trim_start_matches(['+', '-'])
        .eq_ignore_ascii_case("nan")
}

/// How [`Csv::read_columns_with`] treats missing values.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ReadSpec {
    /// Positions in `cols` from this one on may be empty: an empty cell is read as NaN (a
    /// sensor filled only on some rows, or on none), and so is `nan` written out; `inf` is an
    /// error.
    pub optional_from: Option<usize>,
    /// Positions `from..to` in `cols` hold whole sensors, three axes each (the accelerometer
    /// and the gyroscope of a table where each row holds the sensors that gave a sample):
    /// a sensor whose three cells are all empty on a row is read as NaN (absent); one with
    /// only some empty is an error at its first empty cell, and so is a row with no sensor
    /// value at all (only its time). `nan` (or `-nan`) written out is an empty cell (numpy
    /// writes a missing value so; following the old error's advice, drop_incomplete_rows,
    /// dropped every magnetometer row of such a table), said in the report, when the sensor's
    /// three cells are all `nan` or empty; beside a value, or on a row of nothing but `nan`, it
    /// is `NON_FINITE`, and so is `inf`. Such rows are dropped with `drop_incomplete`.
    pub sparse: Option<(usize, usize)>,
    /// The names of the sensors of `sparse`, in order, for messages.
    pub sparse_names: &'static [&'static str],
    /// Drop the rows with an empty or non-finite required cell or with too few fields
    /// (`ImportOptions::drop_incomplete_rows`), with a report line.
    pub drop_incomplete: bool,
    /// The columns are one sensor's in a table holding several sensors, each with its own
    /// time column (phyphox's combined export): a sensor with fewer samples has its cells
    /// empty on the last lines. Lines where every requested cell is empty (or missing), from
    /// one on to the end of the file, are no sample of it ([`Columns::padding`]), not
    /// incomplete rows; such a line followed by a filled one is a hole in the column, an error
    /// at its first line (dropped with `drop_incomplete`).
    pub padded_end: bool,
}

/// The way out named in the message of an empty, non-finite or missing cell.
const INCOMPLETE_HINT: &str =
    "fill or delete that line, or import with the option drop_incomplete_rows (such rows are then dropped and reported)";

fn parse_err(file: &str, line: usize, col: usize, msg: String) -> Error {
    Error::new(ErrorCode::Parse, msg)
        .in_file(file)
        .at_line(line)
        .at_column(col)
}

/// `NON_FINITE` for a required cell (`nan`, `inf`) at 1-based column `col` named `name`.
fn non_finite_err(file: &str, line: usize, col: usize, cell: &str, name: &str) -> Error {
    let shown: String = cell.trim().chars().take(40).collect();
    Error::new(
        ErrorCode::NonFinite,
        format!("'{shown}' in column {col} ('{name}') is not a finite number; {INCOMPLETE_HINT}"),
    )
    .in_file(file)
    .at_line(line)
    .at_column(col)
}

impl<'a> Csv<'a> {
    /// Split `text` into header and body. Leading blank lines, comment lines (`#`, `%`, `//`)
    /// and text lines without a separator before lines with one are skipped.
    pub(crate) fn parse(text: &'a str, file: &str) -> Result<Csv<'a>> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut pos = 0usize;
        let mut line_no = 0usize;
        loop {
            if pos >= text.len() {
                return Err(Error::new(
                    ErrorCode::Parse,
                    "the file is empty (no header line)".to_string(),
                )
                .in_file(file));
            }
            let end = text[pos..]
                .find('\n')
                .map(|e| pos + e)
                .unwrap_or(text.len());
            line_no += 1;
            let line = text[pos..end].trim_end_matches('\r');
            let trimmed = line.trim();
            let next = (end + 1).min(text.len());
            if trimmed.is_empty()
                || trimmed.starts_with('#')
                || trimmed.starts_with('%')
                || trimmed.starts_with("//")
            {
                pos = next;
                continue;
            }
            // A text line before the table (a serial logger's "MPU9250 init OK"): no separator
            // in it, and one in a line within the next 50. Skipped as a comment (R21: "could
            // not recognise the format").
            let has_sep = |l: &str| l.contains([',', ';', '\t', '|']);
            if !has_sep(line) && text[next..].lines().take(50).any(has_sep) {
                pos = next;
                continue;
            }
            let sep = detect_sep(line);
            let mut fields = Vec::new();
            split_fields(line, sep, &mut fields);
            let header: Vec<String> = fields.iter().map(|f| unquote(f)).collect();
            let headerless = header.iter().all(|h| parse_num(h, sep != b',').is_ok());
            let (body, body_line) = if headerless {
                (&text[pos..], line_no)
            } else {
                (&text[next..], line_no + 1)
            };
            return Ok(Csv {
                file: file.to_string(),
                sep,
                decimal_comma: sep != b',',
                header,
                header_line: line_no,
                headerless,
                body,
                body_line,
            });
        }
    }

    /// Index of the column whose header equals `name` (case-insensitive, trimmed).
    pub(crate) fn find(&self, name: &str) -> Option<usize> {
        let name = name.trim();
        self.header
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name))
    }

    /// The first `max` non-blank body rows as text fields (for metadata files).
    pub(crate) fn text_rows(&self, max: usize) -> Vec<Vec<String>> {
        let mut out = Vec::new();
        let mut fields = Vec::new();
        for line in self.body.lines() {
            if out.len() >= max {
                break;
            }
            if line.trim().is_empty() {
                continue;
            }
            split_fields(line.trim_end_matches('\r'), self.sep, &mut fields);
            out.push(fields.iter().map(|f| unquote(f)).collect());
        }
        out
    }

    /// Read the numeric columns `cols` (0-based field indices). `time` is the position in
    /// `cols` of the time column, whose large integers (epoch ns) are read exactly.
    /// A last line with too few fields, or an unreadable last line without a line end, is
    /// dropped with a sentence in `report` (a recording cut off while writing).
    /// `spec` says which columns may be empty and whether incomplete rows are dropped.
    pub(crate) fn read_columns_with(
        &self,
        cols: &[usize],
        time: Option<usize>,
        spec: ReadSpec,
        report: &mut Vec<String>,
    ) -> Result<Columns> {
        let optional = |k: usize| spec.optional_from.is_some_and(|o| k >= o);
        let sparse = |k: usize| spec.sparse.is_some_and(|(a, b)| (a..b).contains(&k));
        let mut dropped: Vec<usize> = Vec::new();
        // how many `nan` cells of `sparse` sensors were read as absent, and on which rows
        let mut nan_absent = 0usize;
        let mut nan_lines: Vec<(u32, u8)> = Vec::new();
        let mut decimal_commas = 0usize;
        let file = self.file.as_str();
        let need = cols.iter().copied().max().map(|m| m + 1).unwrap_or(0);
        // Rough row count for the allocation: the body length over the first line's length.
        let est = self
            .body
            .find('\n')
            .map(|l| self.body.len() / (l + 1).max(8) + 2)
            .unwrap_or(2);
        let mut data: Vec<Vec<f64>> = cols.iter().map(|_| Vec::with_capacity(est)).collect();
        let mut lines: Vec<u32> = Vec::with_capacity(est);
        let mut fields: Vec<&str> = Vec::with_capacity(need.max(16));
        let mut time_base: Option<i64> = None;
        // `padded_end`: the lines with every requested cell empty since the last filled one
        let mut pad_lines: Vec<usize> = Vec::new();
        let body = self.body;
        let mut pos = 0usize;
        let mut line_no = self.body_line - 1;
        while pos < body.len() {
            let (end, terminated) = match body[pos..].find('\n') {
                Some(e) => (pos + e, true),
                None => (body.len(), false),
            };
            line_no += 1;
            let line = body[pos..end].trim_end_matches('\r');
            pos = end + 1;
            if line.trim().is_empty() {
                continue;
            }
            let is_last = pos >= body.len() || body[pos.min(body.len())..].trim().is_empty();
            split_fields(line, self.sep, &mut fields);
            if spec.padded_end {
                let blank = cols
                    .iter()
                    .all(|&c| fields.get(c).map_or(true, |f| f.trim().is_empty()));
                if blank {
                    pad_lines.push(line_no);
                    continue;
                }
                if let Some(&first) = pad_lines.first() {
                    // Empty lines with filled ones after them: a hole, not the padding.
                    if !spec.drop_incomplete {
                        let names: Vec<&str> = cols
                            .iter()
                            .map(|&c| self.header.get(c).map(String::as_str).unwrap_or("?"))
                            .collect();
                        let nums: Vec<String> = cols.iter().map(|&c| (c + 1).to_string()).collect();
                        return Err(parse_err(
                            file,
                            first,
                            cols[0] + 1,
                            format!(
                                "columns {} ({}) are empty on line {first}{} but filled again on line {line_no}: a sensor's columns in a table of several sensors may end early (empty to the end of the file), not pause; {INCOMPLETE_HINT}",
                                nums.join(", "),
                                super::name_list(&names),
                                if pad_lines.len() > 1 {
                                    format!(" to {}", pad_lines[pad_lines.len() - 1])
                                } else {
                                    String::new()
                                }
                            ),
                        ));
                    }
                    dropped.append(&mut pad_lines);
                }
            }
            if fields.len() < need {
                if is_last {
                    report.push(format!(
                        "{file}: the last line ({line_no}) has only {} of {} fields (file cut off while writing?); it was dropped",
                        fields.len(),
                        self.header.len()
                    ));
                    break;
                }
                if spec.drop_incomplete {
                    dropped.push(line_no);
                    continue;
                }
                // The location is the first missing field, and the message says so.
                let first_missing = fields.len() + 1;
                let name = |c: usize| self.header.get(c - 1).map(String::as_str).unwrap_or("?");
                let upto = if need > first_missing {
                    format!(
                        " (columns {first_missing} to {need} are used, up to '{}')",
                        name(need)
                    )
                } else {
                    String::new()
                };
                return Err(parse_err(
                    file,
                    line_no,
                    first_missing,
                    format!(
                        "line {line_no} has only {} of the header's {} fields: column {first_missing} ('{}') is missing{upto}; {INCOMPLETE_HINT}",
                        fields.len(),
                        self.header.len(),
                        name(first_missing)
                    ),
                ));
            }
            // More non-empty fields than the header names: the columns would be misread
            // silently (typically decimal commas with ',' as the separator: "0,01" is two cells).
            if !self.headerless
                && fields.len() > self.header.len()
                && fields[self.header.len()..]
                    .iter()
                    .any(|f| !f.trim().is_empty())
            {
                let hint = if self.sep == b',' {
                    " — decimal commas with ',' as the separator? Use ';' between fields or '.' for decimals"
                } else {
                    ""
                };
                return Err(parse_err(
                    file,
                    line_no,
                    self.header.len() + 1,
                    format!(
                        "line {line_no} has {} fields but the header (line {}) names {}{hint}",
                        fields.len(),
                        self.header_line,
                        self.header.len()
                    ),
                ));
            }
            // Parse this row's cells first, so a truncated last row leaves no partial row.
            let mut row = [0f64; 16];
            let mut row_vec: Vec<f64> = Vec::new();
            let use_vec = cols.len() > row.len();
            if use_vec {
                row_vec.resize(cols.len(), 0.0);
            }
            // Some(None): the row is incomplete and dropped; Some(Some(e)): an error.
            let mut failed: Option<Option<Error>> = None;
            // positions of `sparse` cells written `nan` on this row (bit k)
            let mut nan_cells = 0u64;
            // `nan` cells of this row read as absent, and their sensors (counted once the row
            // is kept)
            let mut row_nan_absent = (0usize, 0u8);
            for (k, &c) in cols.iter().enumerate() {
                let cell = fields[c];
                let parsed = if time == Some(k) {
                    parse_time_cell(cell, self.decimal_comma, &mut time_base)
                } else {
                    parse_num(cell, self.decimal_comma)
                };
                match parsed {
                    Ok(v) => {
                        if self.decimal_comma && cell.as_bytes().contains(&b',') {
                            decimal_commas += 1;
                        }
                        if use_vec {
                            row_vec[k] = v;
                        } else {
                            row[k] = v;
                        }
                    }
                    // (`nan` written out in an optional column, as numpy writes a missing
                    // value, is an empty cell too; `inf` stays an error)
                    Err(NumErr::Empty) if optional(k) || sparse(k) => {
                        if use_vec {
                            row_vec[k] = f64::NAN;
                        } else {
                            row[k] = f64::NAN;
                        }
                    }
                    Err(NumErr::NonFinite)
                        if (optional(k) || (sparse(k) && k < 64)) && is_nan_word(cell) =>
                    {
                        if sparse(k) {
                            nan_cells |= 1 << k;
                        }
                        if use_vec {
                            row_vec[k] = f64::NAN;
                        } else {
                            row[k] = f64::NAN;
                        }
                    }
                    Err(e) => {
                        if spec.drop_incomplete && matches!(e, NumErr::Empty | NumErr::NonFinite) {
                            failed = Some(None);
                            break;
                        }
                        let name = self.header.get(c).map(String::as_str).unwrap_or("?");
                        let shown: String = cell.trim().chars().take(40).collect();
                        let err = match e {
                            NumErr::Empty => parse_err(
                                file,
                                line_no,
                                c + 1,
                                format!(
                                    "empty cell in column {} ('{name}'); {INCOMPLETE_HINT}",
                                    c + 1
                                ),
                            ),
                            NumErr::NonFinite => non_finite_err(file, line_no, c + 1, cell, name),
                            // the header again: files joined one after the other (R21)
                            NumErr::Bad if unquote(cell).trim().eq_ignore_ascii_case(name.trim()) => parse_err(
                                file,
                                line_no,
                                c + 1,
                                format!(
                                    "line {line_no} repeats the header ('{shown}' in column {}): files joined one after the other? Delete that line (and check that the time goes on after it), or import the files separately",
                                    c + 1
                                ),
                            ),
                            NumErr::Bad => parse_err(
                                file,
                                line_no,
                                c + 1,
                                format!(
                                    "cannot read '{shown}' in column {} ('{name}') as a number",
                                    c + 1
                                ),
                            ),
                        };
                        failed = Some(Some(err));
                        break;
                    }
                }
            }
            // A sparse sensor written `nan` on all its axes is absent on this row, as if its
            // cells were empty; on some of them it is a non-finite value.
            if let (None, Some((from, to)), true) = (&failed, spec.sparse, nan_cells != 0) {
                let is_nan = |k: usize| if use_vec { row_vec[k] } else { row[k] }.is_nan();
                // A row without any value but `nan`s (only a magnetometer's make a
                // magnetometer row) is a row of non-finite values, not an empty one.
                let no_value =
                    (0..cols.len()).all(|k| k == time.unwrap_or(usize::MAX) || is_nan(k));
                for g in (from..to).step_by(3) {
                    let in_group = nan_cells & (0b111u64 << g);
                    if in_group == 0 {
                        continue;
                    }
                    if !no_value && (g..(g + 3).min(to)).all(is_nan) {
                        row_nan_absent.0 += in_group.count_ones() as usize;
                        row_nan_absent.1 |= 1 << ((g - from) / 3).min(7);
                        continue;
                    }
                    if spec.drop_incomplete {
                        failed = Some(None);
                        break;
                    }
                    let k = in_group.trailing_zeros() as usize;
                    let c = cols[k];
                    let name = self.header.get(c).map(String::as_str).unwrap_or("?");
                    failed = Some(Some(non_finite_err(file, line_no, c + 1, fields[c], name)));
                    break;
                }
            }
            if failed.is_none() {
                if let Some((from, to)) = spec.sparse {
                    let val = |k: usize| {
                        if use_vec {
                            row_vec.get(k).copied()
                        } else {
                            row.get(k).copied()
                        }
                        .unwrap_or(f64::NAN)
                    };
                    failed = self.check_sparse_row(&SparseRow {
                        cols,
                        from,
                        to,
                        names: spec.sparse_names,
                        line_no,
                        drop: spec.drop_incomplete,
                        val: &val,
                        optional_filled: (0..cols.len()).any(|k| optional(k) && !val(k).is_nan()),
                    });
                }
            }
            if let Some(err) = failed {
                let Some(err) = err else {
                    // An incomplete row, dropped (`drop_incomplete`).
                    dropped.push(line_no);
                    continue;
                };
                if is_last && !terminated {
                    report.push(format!(
                        "{file}: the last line ({line_no}) could not be read and has no line end (file cut off while writing?); it was dropped"
                    ));
                    break;
                }
                return Err(err);
            }
            for (k, d) in data.iter_mut().enumerate() {
                d.push(if use_vec { row_vec[k] } else { row[k] });
            }
            lines.push(line_no.min(u32::MAX as usize) as u32);
            if row_nan_absent.0 > 0 {
                nan_absent += row_nan_absent.0;
                nan_lines.push((line_no.min(u32::MAX as usize) as u32, row_nan_absent.1));
            }
        }
        if let Some(&(first, _)) = nan_lines.first() {
            report.push(format!(
                "{file}: {nan_absent} accelerometer/gyroscope cell(s) written 'nan' (as numpy writes a missing value), the first on line {first}, were read as empty: that sensor has no sample on those rows."
            ));
        }
        if let Some(&first) = dropped.first() {
            report.push(format!(
                "{file}: {} incomplete row(s) (an empty or non-finite time, accelerometer or gyroscope cell, or too few fields) dropped (drop_incomplete_rows); the first at line {first}.",
                dropped.len()
            ));
        }
        Ok(Columns {
            data,
            time_base: time_base.unwrap_or(0),
            lines,
            decimal_commas,
            nan_lines,
            padding: pad_lines.first().map(|&first| (first, pad_lines.len())),
        })
    }
}

/// One row's cells as [`Csv::check_sparse_row`] needs them.
struct SparseRow<'r> {
    cols: &'r [usize],
    from: usize,
    to: usize,
    names: &'static [&'static str],
    line_no: usize,
    drop: bool,
    /// The value read at a position of `cols` (NaN: empty).
    val: &'r dyn Fn(usize) -> f64,
    /// Some optional (magnetometer) cell holds a value.
    optional_filled: bool,
}

impl Csv<'_> {
    /// The sensors of [`ReadSpec::sparse`] on one row: `None` when each is filled or empty as
    /// a whole and the row holds some sensor value; else `Some(None)` (drop the row) with
    /// `drop`, or `Some(Some(error))` at the first empty cell of the partly filled sensor, or
    /// of the row without any sensor value.
    fn check_sparse_row(&self, r: &SparseRow) -> Option<Option<Error>> {
        let file = self.file.as_str();
        let cell_err = |k: usize, msg: String| {
            let c = r.cols.get(k).copied().unwrap_or(0);
            let name = self.header.get(c).map(String::as_str).unwrap_or("?");
            parse_err(
                file,
                r.line_no,
                c + 1,
                format!(
                    "{msg}: column {} ('{name}') is empty; {INCOMPLETE_HINT}",
                    c + 1
                ),
            )
        };
        let mut any = r.optional_filled;
        let mut g = r.from;
        while g + 3 <= r.to {
            // (No allocation: this runs on every row of every table.)
            let mut empty = (g..g + 3).filter(|&k| (r.val)(k).is_nan());
            let first_empty = empty.next();
            match first_empty.map_or(0, |_| 1 + empty.count()) {
                0 => any = true,
                3 => {}
                _ => {
                    if r.drop {
                        return Some(None);
                    }
                    let sensor = r.names.get((g - r.from) / 3).copied().unwrap_or("sensor");
                    let msg = format!(
                        "the {sensor} cells of line {} are only partly filled",
                        r.line_no
                    );
                    return Some(Some(cell_err(first_empty.unwrap_or(g), msg)));
                }
            }
            g += 3;
        }
        if any {
            return None;
        }
        if r.drop {
            return Some(None);
        }
        Some(Some(cell_err(
            r.from,
            format!("line {} has no sensor value, only its time", r.line_no),
        )))
    }
}

/// Time cells: integers of 16 digits or more (epoch nanoseconds) lose precision in f64, so they
/// are read as i64 and stored relative to the first such value.
#[inline]
fn parse_time_cell(
    cell: &str,
    decimal_comma: bool,
    base: &mut Option<i64>,
) -> std::result::Result<f64, NumErr> {
    let c = cell.trim();
    let digits = c.strip_prefix('-').unwrap_or(c);
    if digits.len() >= 16 && digits.bytes().all(|b| b.is_ascii_digit()) {
        if let Ok(v) = c.parse::<i64>() {
            let b = *base.get_or_insert(v);
            return Ok(v.wrapping_sub(b) as f64);
        }
    }
    let v = match parse_num(c, decimal_comma) {
        Ok(v) => v,
        // a time of day (Physics Toolbox Sensor Suite's `22:13:20:004`): seconds since
        // midnight (tried only where the cell is no number: not on every row of a file)
        Err(NumErr::Bad) if c.contains(':') => {
            return parse_clock(c, decimal_comma).ok_or(NumErr::Bad)
        }
        Err(e) => return Err(e),
    };
    Ok(match base {
        Some(b) => v - *b as f64,
        None => v,
    })
}

/// `hh:mm:ss`, `hh:mm:ss.sss` or `hh:mm:ss:sss` (the last part: the second's fraction) in
/// seconds since midnight.
fn parse_clock(c: &str, decimal_comma: bool) -> Option<f64> {
    let parts: Vec<&str> = c.split(':').collect();
    if !(3..=4).contains(&parts.len()) {
        return None;
    }
    let whole = |p: &str, max: u32| {
        (!p.is_empty() && p.len() <= 2 && p.bytes().all(|b| b.is_ascii_digit()))
            .then(|| p.parse::<u32>().ok())
            .flatten()
            .filter(|&v| v < max)
    };
    let (h, m) = (whole(parts[0], 24)?, whole(parts[1], 60)?);
    let mut sec = parts[2].to_string();
    if let Some(frac) = parts.get(3) {
        if frac.is_empty() || !frac.bytes().all(|b| b.is_ascii_digit()) || sec.contains(['.', ','])
        {
            return None;
        }
        sec = format!("{sec}.{frac}");
    } else if decimal_comma {
        sec = sec.replace(',', ".");
    }
    let (int, _) = sec.split_once('.').unwrap_or((&sec, ""));
    whole(int, 61)?;
    let s: f64 = sec.parse().ok().filter(|v: &f64| v.is_finite())?;
    Some(f64::from(h) * 3600.0 + f64::from(m) * 60.0 + s)
}

/// Pick the separator that occurs most often outside quotes on the header line.
fn detect_sep(line: &str) -> u8 {
    let mut counts = [0usize; 4];
    let cands = [b',', b';', b'\t', b'|'];
    let mut in_q = false;
    for &c in line.as_bytes() {
        if c == b'"' {
            in_q = !in_q;
        } else if !in_q {
            if let Some(k) = cands.iter().position(|&s| s == c) {
                counts[k] += 1;
            }
        }
    }
    let mut best = 0;
    for k in 1..4 {
        if counts[k] > counts[best] {
            best = k;
        }
    }
    cands[best]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_units() {
        assert_eq!(
            split_unit("acc_x_mps2"),
            ("accx".into(), Some("mps2".into()))
        );
        assert_eq!(
            split_unit("Acceleration x (m/s^2)"),
            ("accelerationx".into(), Some("m/s^2".into()))
        );
        assert_eq!(
            split_unit("gyro_x[deg/s]"),
            ("gyrox".into(), Some("deg/s".into()))
        );
        assert_eq!(split_unit("t_s"), ("t".into(), Some("s".into())));
        assert_eq!(split_unit("ax"), ("ax".into(), None));
        assert_eq!(
            split_unit("acc_z_ms-2"),
            ("accz".into(), Some("ms-2".into()))
        );
        assert_eq!(
            classify("Magnetic field x (µT)"),
            (Some(Role::Mag(0)), Some("µT".into()))
        );
        assert_eq!(classify("wz").0, Some(Role::Gyr(2)));
        assert_eq!(
            classify("Linear Acceleration y (m/s^2)").0,
            Some(Role::LinAcc(1))
        );
        assert_eq!(
            classify("timestamp_ns"),
            (Some(Role::Time), Some("ns".into()))
        );
        assert_eq!(classify("label").0, None);
        assert_eq!(classify("gFx"), (Some(Role::Acc(0)), Some("g".into())));
        assert_eq!(classify("g-Force Z").0, Some(Role::Acc(2)));
        assert!(is_gforce("gFy") && !is_gforce("ax") && !is_gforce("gx"));
    }

    #[test]
    fn a_time_of_day_is_seconds_since_midnight() {
        let mut base = None;
        for (cell, v) in [
            ("22:13:20:004", 80000.004),
            ("22:13:20.5", 80000.5),
            ("00:00:07", 7.0),
            ("9:05:01:25", 32701.25),
        ] {
            let got = parse_time_cell(cell, false, &mut base).unwrap();
            assert!((got - v).abs() < 1e-9, "{cell}: {got}");
        }
        assert!((parse_time_cell("22:13:20,5", true, &mut base).unwrap() - 80000.5).abs() < 1e-9);
        for bad in [
            "22:13",
            "25:00:00",
            "22:61:00",
            "22:13:20.5:1",
            "a:b:c",
            "22:13:20:",
            "1:2:3:4:5",
        ] {
            assert!(parse_time_cell(bad, false, &mut base).is_err(), "{bad}");
        }
        assert_eq!(variant("gyro_bias_x"), Variant::Auxiliary);
        assert_eq!(variant("gyroBiasX"), Variant::Auxiliary);
        assert_eq!(variant("accuracy_x"), Variant::Auxiliary);
        assert_eq!(variant("gyro_uncal_x"), Variant::Uncalibrated);
        assert_eq!(variant("GyroscopeUncalibrated x"), Variant::Uncalibrated);
        assert_eq!(variant("raw_acc_x"), Variant::Uncalibrated);
        assert_eq!(variant("gyro_cal_x"), Variant::Processed);
        assert_eq!(variant("acc_x_mps2"), Variant::Plain);
        assert_eq!(variant("timestamp"), Variant::Plain);
        assert_eq!(variant("mag_x_uT"), Variant::Plain);
        assert!((unit_factor(Quantity::Gyr, "°/s").unwrap() - 0.017453292519943295).abs() < 1e-15);
        assert_eq!(unit_factor(Quantity::Mag, "G"), Some(100.0));
        assert_eq!(unit_factor(Quantity::Acc, "G"), Some(G0));
    }

    #[test]
    fn splits_quoted_fields() {
        let mut out = Vec::new();
        split_fields(r#""Time (s)","Acc ""x""",3"#, b',', &mut out);
        assert_eq!(out, vec!["Time (s)", r#"Acc ""x"""#, "3"]);
        split_fields("1;2,5;;", b';', &mut out);
        assert_eq!(out, vec!["1", "2,5", "", ""]);
    }

    #[test]
    fn reads_decimal_commas() {
        assert!(matches!(parse_num("2,5", true), Ok(v) if v == 2.5));
        assert!(matches!(parse_num("nan", false), Err(NumErr::NonFinite)));
        assert!(matches!(parse_num("1.2.3", false), Err(NumErr::Bad)));
    }
}
