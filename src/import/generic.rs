//! The generic CSV format: one table, a time column, three accelerometer and three gyroscope
//! columns, optionally three magnetometer columns, recognised by their header names and units.

use super::csv::{classify, unit_factor, Csv, Quantity, Role};
use super::{align_times, finish, infer_time_factor, ColumnMapping, ColumnRef, Format};
use super::{ImportOptions, Imported, Raw, TextFile};
use crate::error::{Error, ErrorCode, Result};
use crate::recording::Stream;
use glam::DVec3;
use serde::Serialize;

/// Slot names in the order t, acc xyz, gyr xyz, mag xyz.
const SLOTS: [&str; 10] = [
    "t", "acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z", "mag_x", "mag_y", "mag_z",
];

fn slot_quantity(slot: usize) -> Quantity {
    match slot {
        0 => Quantity::Time,
        1..=3 => Quantity::Acc,
        4..=6 => Quantity::Gyr,
        _ => Quantity::Mag,
    }
}

fn mapping_refs(m: &ColumnMapping) -> [&Option<ColumnRef>; 10] {
    [
        &m.t, &m.acc_x, &m.acc_y, &m.acc_z, &m.gyr_x, &m.gyr_y, &m.gyr_z, &m.mag_x, &m.mag_y,
        &m.mag_z,
    ]
}

fn mapping_unit(m: &ColumnMapping, q: Quantity) -> &Option<String> {
    match q {
        Quantity::Time => &m.time_unit,
        Quantity::Acc => &m.acc_unit,
        Quantity::Gyr => &m.gyr_unit,
        Quantity::Mag => &m.mag_unit,
    }
}

/// Read a generic CSV (see `src/import/README.md`) with the default options (auto-fix on, no
/// resampling). `mapping` overrides the header detection column by column.
pub fn read_generic_csv(
    text: &str,
    file_name: &str,
    mapping: Option<&ColumnMapping>,
) -> Result<Imported> {
    let opts = ImportOptions {
        mapping: mapping.cloned(),
        ..ImportOptions::default()
    };
    read_with(text, file_name, &opts, Vec::new())
}

/// The generic reader over the files of an import: the one file that holds a recording.
pub(crate) fn import_generic(
    files: &[TextFile],
    opts: &ImportOptions,
    report: Vec<String>,
) -> Result<Imported> {
    if files.len() == 1 {
        return read_with(&files[0].text, &files[0].name, opts, report);
    }
    // Several files (e.g. a BROAD `.imu.csv` with its `.ref.csv`): use the one whose columns
    // map; the others are named in the report.
    let mut ok: Vec<(usize, Imported)> = Vec::new();
    let mut first_err: Option<Error> = None;
    for (i, f) in files.iter().enumerate() {
        match read_with(&f.text, &f.name, opts, report.clone()) {
            Ok(imp) => ok.push((i, imp)),
            Err(e)
                if e.code == ErrorCode::MissingColumn
                    || e.code == ErrorCode::Parse && e.line.is_none() =>
            {
                first_err.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    match ok.len() {
        1 => {
            let (i, mut imp) = ok.remove(0);
            let others: Vec<&str> = files
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, f)| f.name.as_str())
                .collect();
            imp.report.insert(
                report.len(),
                format!(
                    "Using {}; ignored {} (no accelerometer/gyroscope columns).",
                    files[i].name,
                    others.join(", ")
                ),
            );
            Ok(imp)
        }
        0 => Err(first_err
            .unwrap_or_else(|| Error::new(ErrorCode::MissingColumn, "no file holds a recording"))),
        _ => {
            let names: Vec<&str> = ok.iter().map(|(i, _)| files[*i].name.as_str()).collect();
            Err(Error::new(
                ErrorCode::InvalidOptions,
                format!(
                    "several files hold a complete recording ({}); import them one at a time",
                    names.join(", ")
                ),
            ))
        }
    }
}

/// What a CSV file looks like to the generic reader, for choosing its columns by hand (the
/// page's column chooser, after a `MISSING_COLUMN`): its columns, what the header detection made
/// of them, and the first rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CsvLayout {
    pub file: String,
    /// The field separator, as detected on the header line (`,` `;` tab `|`).
    pub separator: String,
    /// Whether `,` inside numbers is read as the decimal separator (the separator is not `,`).
    pub decimal_comma: bool,
    /// 1-based line of the header (of the first data line when there is no header).
    pub header_line: usize,
    /// The file has no header line: the columns are named `column 1`, `column 2`, … and are
    /// mapped by their 0-based index.
    pub headerless: bool,
    /// Column names in file order.
    pub columns: Vec<String>,
    /// What the header detection assigned: 0-based column indices and the units read from
    /// the names (`None` where nothing matched). A valid `ImportOptions::mapping` as it is.
    pub detected: ColumnMapping,
    /// Up to [`CsvLayout::PREVIEW_ROWS`] first data rows, as text.
    pub preview: Vec<Vec<String>>,
}

impl CsvLayout {
    pub const PREVIEW_ROWS: usize = 5;
}

/// The layout of one CSV text (see [`CsvLayout`]).
pub(crate) fn layout(text: &str, file: &str) -> Result<CsvLayout> {
    let csv = Csv::parse(text, file)?;
    let mut detected = ColumnMapping::default();
    let columns: Vec<String> = if csv.headerless {
        (1..=csv.header.len())
            .map(|k| format!("column {k}"))
            .collect()
    } else {
        csv.header.clone()
    };
    if !csv.headerless {
        for (i, h) in csv.header.iter().enumerate() {
            let (role, unit) = classify(h);
            let (slot, q) = match role {
                Some(Role::Time) => (0, Quantity::Time),
                Some(Role::Acc(a)) => (1 + a, Quantity::Acc),
                Some(Role::Gyr(a)) => (4 + a, Quantity::Gyr),
                Some(Role::Mag(a)) => (7 + a, Quantity::Mag),
                _ => continue,
            };
            let refs = mapping_refs_mut(&mut detected);
            if refs[slot].is_none() {
                *refs[slot] = Some(ColumnRef::Index(i));
                let u = mapping_unit_mut(&mut detected, q);
                if u.is_none() {
                    *u = unit;
                }
            }
        }
    }
    let mut preview = csv.text_rows(CsvLayout::PREVIEW_ROWS);
    if csv.headerless {
        preview.insert(0, csv.header.clone());
        preview.truncate(CsvLayout::PREVIEW_ROWS);
    }
    let separator = match csv.sep {
        b'\t' => "\t".to_string(),
        b => (b as char).to_string(),
    };
    Ok(CsvLayout {
        file: file.to_string(),
        separator,
        decimal_comma: csv.decimal_comma,
        header_line: csv.header_line,
        headerless: csv.headerless,
        columns,
        detected,
        preview,
    })
}

fn mapping_refs_mut(m: &mut ColumnMapping) -> [&mut Option<ColumnRef>; 10] {
    [
        &mut m.t,
        &mut m.acc_x,
        &mut m.acc_y,
        &mut m.acc_z,
        &mut m.gyr_x,
        &mut m.gyr_y,
        &mut m.gyr_z,
        &mut m.mag_x,
        &mut m.mag_y,
        &mut m.mag_z,
    ]
}

fn mapping_unit_mut(m: &mut ColumnMapping, q: Quantity) -> &mut Option<String> {
    match q {
        Quantity::Time => &mut m.time_unit,
        Quantity::Acc => &mut m.acc_unit,
        Quantity::Gyr => &mut m.gyr_unit,
        Quantity::Mag => &mut m.mag_unit,
    }
}

fn resolve(csv: &Csv, r: &ColumnRef, slot: usize) -> Result<usize> {
    match r {
        ColumnRef::Index(i) if *i < csv.header.len() => Ok(*i),
        ColumnRef::Index(i) => Err(Error::new(
            ErrorCode::MissingColumn,
            format!(
                "the mapping puts {} in column index {i}, but the file has {} columns",
                SLOTS[slot],
                csv.header.len()
            ),
        )
        .in_file(csv.file.clone())
        .at_line(csv.header_line)),
        ColumnRef::Name(n) => csv.find(n).ok_or_else(|| {
            Error::new(
                ErrorCode::MissingColumn,
                format!(
                    "the mapping names column '{n}' for {}, but the header has: {}",
                    SLOTS[slot],
                    super::name_list(&csv.header)
                ),
            )
            .in_file(csv.file.clone())
            .at_line(csv.header_line)
        }),
    }
}

fn read_with(
    text: &str,
    file: &str,
    opts: &ImportOptions,
    mut report: Vec<String>,
) -> Result<Imported> {
    let csv = Csv::parse(text, file)?;
    let mapping = opts.mapping.as_ref();
    let mut cols: [Option<usize>; 10] = [None; 10];
    let mut units: [Option<String>; 10] = Default::default();
    let mut lin_acc = false;
    if csv.headerless {
        let n = csv.header.len();
        let explicit = mapping.is_some_and(|m| mapping_refs(m)[..7].iter().all(|r| r.is_some()));
        if !explicit {
            if n != 7 && n != 10 {
                return Err(Error::new(
                    ErrorCode::MissingColumn,
                    format!(
                        "the first line holds numbers, not column names, and has {n} columns; give a column mapping (or a header t_s,acc_x_mps2,...)"
                    ),
                )
                .in_file(file)
                .at_line(csv.header_line));
            }
            for (k, c) in cols.iter_mut().enumerate().take(n) {
                *c = Some(k);
            }
            report.push(format!(
                "{file}: no header line; columns taken as t, acc xyz, gyr xyz{} in SI units.",
                if n == 10 { ", mag xyz" } else { "" }
            ));
        }
    } else {
        for (i, h) in csv.header.iter().enumerate() {
            let (role, unit) = classify(h);
            let slot = match role {
                Some(Role::Time) => 0,
                Some(Role::Acc(a)) => 1 + a,
                Some(Role::Gyr(a)) => 4 + a,
                Some(Role::Mag(a)) => 7 + a,
                Some(Role::LinAcc(_)) => {
                    lin_acc = true;
                    continue;
                }
                None => continue,
            };
            match cols[slot] {
                None => {
                    cols[slot] = Some(i);
                    units[slot] = unit;
                }
                Some(j) => report.push(format!(
                    "{file}: column '{h}' also looks like {}; using '{}'.",
                    SLOTS[slot], csv.header[j]
                )),
            }
        }
    }
    if let Some(m) = mapping {
        for (slot, r) in mapping_refs(m).iter().enumerate() {
            if let Some(r) = r {
                let i = resolve(&csv, r, slot)?;
                cols[slot] = Some(i);
                units[slot] = if csv.headerless {
                    None
                } else {
                    classify(&csv.header[i]).1
                };
            }
        }
    }
    let missing: Vec<&str> = (0..7)
        .filter(|&s| cols[s].is_none())
        .map(|s| SLOTS[s])
        .collect();
    if !missing.is_empty() {
        let msg = if lin_acc && (1..4).all(|s| cols[s].is_none()) {
            format!(
                "the file has only gravity-free (linear) acceleration columns; self-calibration needs the raw accelerometer (with gravity). Missing: {}",
                missing.join(", ")
            )
        } else {
            format!(
                "missing column(s) {} (header: {}); name them e.g. t_s, acc_x_mps2, gyr_x_radps, or give a column mapping",
                missing.join(", "),
                super::name_list(&csv.header)
            )
        };
        return Err(Error::new(ErrorCode::MissingColumn, msg)
            .in_file(file)
            .at_line(csv.header_line));
    }
    let mag_count = (7..10).filter(|&s| cols[s].is_some()).count();
    if mag_count != 0 && mag_count != 3 {
        let missing: Vec<&str> = (7..10)
            .filter(|&s| cols[s].is_none())
            .map(|s| SLOTS[s])
            .collect();
        return Err(Error::new(
            ErrorCode::MissingColumn,
            format!(
                "magnetometer columns are incomplete: missing {}",
                missing.join(", ")
            ),
        )
        .in_file(file)
        .at_line(csv.header_line));
    }
    let nslots = if mag_count == 3 { 10 } else { 7 };
    // Unit factors per column: mapping > header > default.
    let mut factors = [1.0f64; 10];
    let mut time_factor: Option<f64> = None;
    for (slot, factor) in factors.iter_mut().enumerate().take(nslots) {
        let q = slot_quantity(slot);
        let from_map = mapping.and_then(|m| mapping_unit(m, q).as_ref());
        let f = if let Some(u) = from_map {
            Some(unit_factor(q, u).ok_or_else(|| {
                Error::new(
                    ErrorCode::InvalidOptions,
                    format!(
                        "unknown unit '{u}' for {} in the column mapping",
                        SLOTS[slot]
                    ),
                )
            })?)
        } else if let Some(u) = &units[slot] {
            let f = unit_factor(q, u);
            if f.is_none() {
                report.push(format!(
                    "{file}: unit '{u}' of column {} is not recognised; {} assumed.",
                    SLOTS[slot],
                    q.si_name()
                ));
            }
            f
        } else {
            None
        };
        if slot == 0 {
            time_factor = f;
        } else {
            *factor = f.unwrap_or(1.0);
        }
    }
    for (q, range, name) in [
        (Quantity::Acc, 1..4, "accelerometer"),
        (Quantity::Gyr, 4..7, "gyroscope"),
        (Quantity::Mag, 7..10, "magnetometer"),
    ] {
        if range.start < nslots
            && mapping.and_then(|m| mapping_unit(m, q).as_ref()).is_none()
            && range.clone().all(|s| units[s].is_none())
        {
            report.push(format!(
                "{file}: no unit given for the {name}; {} assumed.",
                q.si_name()
            ));
        }
    }
    let idx: Vec<usize> = (0..nslots).filter_map(|s| cols[s]).collect();
    let names: Vec<String> = (0..nslots)
        .map(|s| {
            let c = cols[s].unwrap_or(0);
            format!(
                "{}={}",
                SLOTS[s],
                csv.header.get(c).map(String::as_str).unwrap_or("?")
            )
        })
        .collect();
    if !csv.headerless {
        // The columns left out, named: a magnetometer whose names were not recognised shows
        // here rather than as a silent 6-DoF recording.
        let unused: Vec<&str> = (0..csv.header.len())
            .filter(|i| !idx.contains(i))
            .map(|i| csv.header[i].as_str())
            .collect();
        let unused = if unused.is_empty() {
            String::new()
        } else {
            format!("; not used: {}", super::name_list(&unused))
        };
        report.push(format!("{file}: columns {}{unused}.", names.join(", ")));
    }
    if csv.sep != b',' {
        report.push(format!(
            "{file}: separator '{}' with decimal commas accepted.",
            if csv.sep == b'\t' {
                "\\t".to_string()
            } else {
                (csv.sep as char).to_string()
            }
        ));
    }
    let columns = csv.read_columns(&idx, Some(0), &mut report)?;
    let n = columns.lines.len();
    let mut data = columns.data.into_iter();
    let toff = data.next().unwrap_or_default();
    let k_t = match time_factor {
        Some(k) => k,
        None => infer_time_factor(&toff, file, &mut report),
    };
    let t = align_times(vec![(columns.time_base, toff, k_t)], &mut report)
        .pop()
        .unwrap_or_default();
    let mut vec3 = |slot0: usize| -> Vec<DVec3> {
        let x = data.next().unwrap_or_default();
        let y = data.next().unwrap_or_default();
        let z = data.next().unwrap_or_default();
        let (fx, fy, fz) = (factors[slot0], factors[slot0 + 1], factors[slot0 + 2]);
        (0..n)
            .map(|i| DVec3::new(x[i] * fx, y[i] * fy, z[i] * fz))
            .collect()
    };
    let acc = vec3(1);
    let gyr = vec3(4);
    let mag = if nslots == 10 { Some(vec3(7)) } else { None };
    let raw = Raw {
        acc: Stream {
            t: t.clone(),
            v: acc,
        },
        gyr: Stream {
            t: t.clone(),
            v: gyr,
        },
        mag: mag.map(|v| Stream { t, v }),
        shared_time: true,
        acc_what: format!("file {file}"),
        acc_instead: "export the raw accelerometer (including gravity) instead".into(),
        file: Some(file.to_string()),
        lines: Some(columns.lines),
    };
    finish(raw, Format::GenericCsv, None, opts, report)
}
