//! The generic CSV format: one table, a time column, three accelerometer and three gyroscope
//! columns, optionally three magnetometer columns, recognised by their header names and units.

use super::csv::{classify, unit_factor, variant, Csv, Quantity, ReadSpec, Role, Variant};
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
    /// The file's name, as given in [`InputFile::name`](super::InputFile::name).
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
    /// Most data rows in [`CsvLayout::preview`].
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
        let d = detect_columns(&csv.header, file);
        if let Some(found) = per_sensor_times(&csv.header, &d.cols) {
            // A mapping (and the generic reader) has one time column for every sensor.
            let lower: Vec<String> = csv.header.iter().map(|h| h.to_lowercase()).collect();
            let msg = if super::is_phyphox_header(&lower) {
                format!(
                    "this is a phyphox export with a time column per sensor ({}): it is read as phyphox, each sensor at its own time column, as it is; no column mapping is needed (a mapping has one time column for every sensor and cannot describe this table)",
                    per_sensor_times_text(&csv.header, &found)
                )
            } else {
                format!(
                    "the table has a time column per sensor ({}); a column mapping has one time column for every sensor and cannot describe it: split it into one table per sensor or write one time column for all",
                    per_sensor_times_text(&csv.header, &found)
                )
            };
            return Err(Error::new(ErrorCode::UnknownFormat, msg)
                .in_file(file)
                .at_line(csv.header_line));
        }
        for slot in 0..10 {
            let Some(i) = d.cols[slot] else { continue };
            *mapping_refs_mut(&mut detected)[slot] = Some(ColumnRef::Index(i));
            let u = mapping_unit_mut(&mut detected, slot_quantity(slot));
            if u.is_none() {
                *u = d.units[slot].clone();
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

/// The time columns of a table holding a time column per sensor (phyphox's combined export,
/// `"Time (s)",acc x,y,z,"Time (s)",gyr x,y,z,…`): for each sensor of `cols` (accelerometer,
/// gyroscope, magnetometer; all three axes mapped), the nearest time column before its first
/// column (a column the header calls a time, or `cols[0]`). `Some` when the sensors have two or
/// more different ones: one time column cannot read that table (a sensor would get another
/// sensor's times).
fn per_sensor_times(header: &[String], cols: &[Option<usize>; 10]) -> Option<Vec<(usize, usize)>> {
    let times: Vec<usize> = (0..header.len())
        .filter(|&i| classify(&header[i]).0 == Some(Role::Time) || cols[0] == Some(i))
        .collect();
    let mut found: Vec<(usize, usize)> = Vec::new();
    for g in 0..3 {
        let axes = &cols[1 + 3 * g..4 + 3 * g];
        let Some(first) = axes.iter().map(|c| c.unwrap_or(usize::MAX)).min() else {
            continue;
        };
        if first == usize::MAX || axes.iter().any(Option::is_none) {
            continue;
        }
        if let Some(&t) = times.iter().rev().find(|&&t| t < first) {
            found.push((g, t));
        }
    }
    let distinct = found
        .iter()
        .map(|&(_, t)| t)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    (distinct > 1).then_some(found)
}

/// The time columns of [`per_sensor_times`] in words: `'Time (s)' (column 1) for the
/// accelerometer, …`.
fn per_sensor_times_text(header: &[String], found: &[(usize, usize)]) -> String {
    const SENSORS: [&str; 3] = ["accelerometer", "gyroscope", "magnetometer"];
    let each: Vec<String> = found
        .iter()
        .map(|&(g, t)| {
            format!(
                "'{}' (column {}) for the {}",
                super::name_list(&header[t..=t]),
                t + 1,
                SENSORS[g]
            )
        })
        .collect();
    each.join(", ")
}

/// What the header detection assigns: the column of each slot, the unit read from its name,
/// whether gravity-free acceleration columns were seen, and sentences on the choices made.
struct Detected {
    cols: [Option<usize>; 10],
    units: [Option<String>; 10],
    lin_acc: bool,
    notes: Vec<String>,
}

/// Assign the header's columns to the slots by their names. Among several columns of one
/// sensor the qualifier decides, for the three axes together: uncalibrated (`gyro_uncal_x`,
/// what self-calibration needs) before unqualified before device-calibrated or filtered;
/// `bias`, `offset`, `accuracy`, … columns are never the signal. Columns are not chosen by
/// position: a bias column before the signal's must not be taken for it.
fn detect_columns(header: &[String], file: &str) -> Detected {
    let mut d = Detected {
        cols: [None; 10],
        units: Default::default(),
        lin_acc: false,
        notes: Vec::new(),
    };
    let mut cands: [Vec<(Variant, usize, Option<String>)>; 10] = Default::default();
    let mut aux: [Vec<usize>; 3] = Default::default();
    // Physics Toolbox Sensor Suite: beside its g-force columns (gFx…, with gravity), `ax,ay,az`
    // are the linear acceleration (gravity removed); they were taken for the accelerometer
    // and the file refused as one without gravity (R21).
    let gforce = header.iter().any(|h| super::csv::is_gforce(h));
    for (i, h) in header.iter().enumerate() {
        let (mut role, unit) = classify(h);
        if let Some(Role::Acc(a)) = role {
            if gforce && matches!(super::csv::split_unit(h).0.as_str(), "ax" | "ay" | "az") {
                role = Some(Role::LinAcc(a));
            }
        }
        let slot = match role {
            Some(Role::Time) => 0,
            Some(Role::Acc(a)) => 1 + a,
            Some(Role::Gyr(a)) => 4 + a,
            Some(Role::Mag(a)) => 7 + a,
            Some(Role::LinAcc(_)) => {
                d.lin_acc = true;
                continue;
            }
            None => continue,
        };
        let v = if slot == 0 {
            Variant::Plain
        } else {
            variant(h)
        };
        if v == Variant::Auxiliary {
            aux[(slot - 1) / 3].push(i);
            continue;
        }
        cands[slot].push((v, i, unit));
    }
    const SENSORS: [&str; 3] = ["accelerometer", "gyroscope", "magnetometer"];
    let vname = |v: Variant| match v {
        Variant::Uncalibrated => "uncalibrated",
        Variant::Plain => "unqualified",
        Variant::Processed => "device-calibrated or filtered",
        Variant::Auxiliary => "auxiliary",
    };
    let names = |idx: &[usize]| -> String {
        let n: Vec<&str> = idx.iter().map(|&i| header[i].as_str()).collect();
        super::name_list(&n)
    };
    // The time: the first time-like column.
    if let Some((_, i, u)) = cands[0].first() {
        d.cols[0] = Some(*i);
        d.units[0] = u.clone();
        for (_, j, _) in &cands[0][1..] {
            d.notes.push(format!(
                "{file}: column '{}' also looks like t; using '{}'.",
                header[*j], header[*i]
            ));
        }
    }
    for (g, sensor) in SENSORS.iter().enumerate() {
        let slots = [1 + 3 * g, 2 + 3 * g, 3 + 3 * g];
        let best_of = |s: usize, v: Option<Variant>| {
            cands[s]
                .iter()
                .filter(|c| v.map_or(true, |v| c.0 == v))
                .min_by_key(|c| c.0)
        };
        // The best qualifier that gives all three axes, else the best per axis.
        let common = [Variant::Uncalibrated, Variant::Plain, Variant::Processed]
            .into_iter()
            .find(|&v| slots.iter().all(|&s| best_of(s, Some(v)).is_some()));
        let mut used = Vec::new();
        let mut ignored = Vec::new();
        let mut kinds = Vec::new();
        for &s in &slots {
            let Some((v, i, u)) = best_of(s, common).or_else(|| best_of(s, None)) else {
                continue;
            };
            d.cols[s] = Some(*i);
            d.units[s] = u.clone();
            used.push(*i);
            kinds.push(*v);
            for (w, j, _) in &cands[s] {
                if j == i {
                    continue;
                }
                if w == v {
                    d.notes.push(format!(
                        "{file}: column '{}' also looks like {}; using '{}'.",
                        header[*j], SLOTS[s], header[*i]
                    ));
                } else {
                    ignored.push((*j, *w));
                }
            }
        }
        if !ignored.is_empty() {
            let iv: Vec<usize> = ignored.iter().map(|x| x.0).collect();
            let kind_list = |mut v: Vec<Variant>| -> String {
                v.sort();
                v.dedup();
                v.into_iter().map(vname).collect::<Vec<_>>().join("/")
            };
            let ikinds = kind_list(ignored.iter().map(|x| x.1).collect());
            let ukinds = kind_list(kinds.clone());
            let why = if kinds.iter().all(|&v| v == Variant::Uncalibrated) {
                " (self-calibration needs the raw signal, not the device's corrected one)"
            } else {
                ""
            };
            d.notes.push(format!(
                "{file}: {sensor}: using the {} columns {}; ignored the {} columns {}{why}.",
                ukinds,
                names(&used),
                ikinds,
                names(&iv)
            ));
        }
        if !aux[g].is_empty() {
            d.notes.push(format!(
                "{file}: {} not used as the {sensor}: bias, offset, accuracy and similar columns are not the signal.",
                names(&aux[g])
            ));
        }
    }
    d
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
        let d = detect_columns(&csv.header, file);
        cols = d.cols;
        units = d.units;
        lin_acc = d.lin_acc;
        report.extend(d.notes);
    }
    if let Some(m) = mapping {
        let refs = mapping_refs(m);
        for (slot, r) in refs.iter().enumerate() {
            if let Some(r) = r {
                let i = resolve(&csv, r, slot)?;
                // The mapping's column is no longer what the header detection took it for.
                for (other, c) in cols.iter_mut().enumerate() {
                    if *c == Some(i) && refs[other].is_none() {
                        *c = None;
                    }
                }
                cols[slot] = Some(i);
                units[slot] = if csv.headerless {
                    None
                } else {
                    classify(&csv.header[i]).1
                };
            }
        }
    }
    // One column read as two quantities is a wrong mapping (a hand-written template, or the
    // page's column chooser), never a recording: its two signals would be the same numbers.
    for a in 0..10 {
        for b in a + 1..10 {
            if let (Some(i), Some(j)) = (cols[a], cols[b]) {
                if i == j {
                    let name = if csv.headerless {
                        format!("column {}", i + 1)
                    } else {
                        format!(
                            "column {} '{}'",
                            i + 1,
                            super::name_list(&csv.header[i..=i])
                        )
                    };
                    return Err(Error::new(
                        ErrorCode::InvalidOptions,
                        format!(
                            "{} and {} are both mapped to {name}: each quantity needs a column of its own",
                            SLOTS[a], SLOTS[b]
                        ),
                    )
                    .in_file(file)
                    .at_line(csv.header_line));
                }
            }
        }
    }
    let missing: Vec<&str> = (0..7)
        .filter(|&s| cols[s].is_none())
        .map(|s| SLOTS[s])
        .collect();
    if !missing.is_empty() {
        let n = csv.header.len();
        let unrecognised = n < 7 && cols.iter().all(Option::is_none);
        let mut msg = if unrecognised {
            // No mapping can help: the file is not a table of an IMU's samples (a note, a
            // reference, markup split at its commas), so no column chooser is offered for it.
            format!(
                "the file has {n} column{} ({}), and a recording needs at least seven: the time, the accelerometer's x, y, z and the gyroscope's x, y, z",
                if n == 1 { "" } else { "s" },
                super::name_list(&csv.header)
            )
        } else if lin_acc && (1..4).all(|s| cols[s].is_none()) {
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
        if n < 7 && !unrecognised {
            // (no advice to name them: there is no column left to name)
            msg = format!(
                "missing column(s) {} (header: {}): the file has {n} columns, and a recording needs at least seven",
                missing.join(", "),
                super::name_list(&csv.header)
            );
        }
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
    if !csv.headerless {
        if let Some(found) = per_sensor_times(&csv.header, &cols) {
            let t = cols[0].unwrap_or(0);
            let lower: Vec<String> = csv.header.iter().map(|h| h.to_lowercase()).collect();
            let way_out = if super::is_phyphox_header(&lower) {
                "this is a phyphox export: import it without a format or mapping (it is detected as phyphox), or with format phyphox, which reads each sensor at its own time column"
            } else {
                "split it into one table per sensor, or write one time column for all sensors"
            };
            let chosen = opts.mapping.is_some() || opts.format == Some(Format::GenericCsv);
            return Err(Error::new(
                if chosen {
                    ErrorCode::InvalidOptions
                } else {
                    ErrorCode::UnknownFormat
                },
                format!(
                    "the table has a time column per sensor ({}), and a generic CSV is read at one time column for every sensor (t: column {} '{}'), which would give the other sensors its times; {way_out}",
                    per_sensor_times_text(&csv.header, &found),
                    t + 1,
                    super::name_list(&csv.header[t..=t])
                ),
            )
            .in_file(file)
            .at_line(csv.header_line));
        }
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
    // What was really detected: the separator, and whether decimal commas occur.
    let sep_name = match csv.sep {
        b'\t' => "tab".to_string(),
        b => format!("'{}'", b as char),
    };
    let mag_from = (nslots == 10).then_some(7);
    let spec = ReadSpec {
        optional_from: mag_from,
        // A table where each row holds only the sensors that gave a sample then.
        sparse: Some((1, 7)),
        sparse_names: &["accelerometer", "gyroscope"],
        drop_incomplete: opts.drop_incomplete_rows,
        padded_end: false,
    };
    let columns = csv.read_columns_with(&idx, Some(0), spec, &mut report)?;
    if csv.sep != b',' {
        let commas = columns.decimal_commas;
        report.push(format!(
            "{file}: separator {sep_name}, {}.",
            if commas > 0 {
                format!("decimal commas ({commas} cells) read as decimal points")
            } else {
                "decimal points".to_string()
            }
        ));
    }
    let mut data = columns.data;
    let mut lines = columns.lines;
    let nan_lines = columns.nan_lines;
    // Repeated rows (same time and values) dropped; a repeated or decreasing time stamp with
    // other values is an error naming the line.
    let mut toff_raw = data.first().cloned().unwrap_or_default();
    let k_t = match time_factor {
        Some(k) => k,
        None => infer_time_factor(&toff_raw, file, &mut report),
    };
    let filled = |c: usize| data.get(c).is_some_and(|v| v.iter().all(|x| !x.is_nan()));
    if !(filled(1) && filled(4)) {
        if let Some(holes) = rows_missing_a_sensor(&data, &toff_raw, k_t) {
            // A sensor that skips a sample where a row holds the other one: a row that lost
            // it, not a sensor at its own rate (R6: one row without its gyroscope had the
            // whole recording resampled, and a 2-s hole was interpolated across).
            let (i, slot, kind) = holes[0];
            let line = lines.get(i).copied().unwrap_or(0) as usize;
            let name = if slot == 1 {
                "accelerometer"
            } else {
                "gyroscope"
            };
            if !opts.drop_incomplete_rows {
                let col = cols[slot].unwrap_or(0) + 1;
                // Written `nan` on a row where the sensor has a sample at its own rate: a
                // value that is not a number, not an absent sample (R11: the message said
                // "empty" of a single-rate table's `nan` row).
                let sensor_bit = 1u8 << ((slot - 1) / 3);
                let written_nan = nan_lines
                    .binary_search_by_key(&(line as u32), |e| e.0)
                    .is_ok_and(|i| nan_lines[i].1 & sensor_bit != 0);
                if kind == Hole::Skipped && written_nan {
                    let header = csv.header.get(col - 1).map(String::as_str).unwrap_or("?");
                    return Err(Error::new(
                        ErrorCode::NonFinite,
                        format!(
                            "'nan' in column {col} ('{header}') is not a finite number: the {name} has a sample at its own rate on the rows around, so it is no absent sample; fill or delete that line, or import with the option drop_incomplete_rows (which drops such rows)"
                        ),
                    )
                    .in_file(file)
                    .at_line(line)
                    .at_column(col));
                }
                let same = holes.iter().filter(|h| h.1 == slot && h.2 == kind).count();
                let what = match kind {
                    Hole::Skipped => format!(
                        "the {name} cells of line {line} are empty where the {name} has a sample at its own rate on the rows around: {same} such row(s)"
                    ),
                    Hole::BeforeFirst => format!(
                        "the {name} starts late: its cells are empty from line {line}, {same} row(s) before its first sample"
                    ),
                    Hole::AfterLast => format!(
                        "the {name} stops early: its cells are empty from line {line}, {same} row(s) after its last sample"
                    ),
                };
                return Err(Error::new(
                    ErrorCode::Parse,
                    format!(
                        "{what}; fill those cells or cut the file to where both sensors are, or import with the option drop_incomplete_rows (which drops those rows)"
                    ),
                )
                .in_file(file)
                .at_line(line)
                .at_column(col));
            }
            let drop: std::collections::HashSet<usize> = holes.iter().map(|h| h.0).collect();
            for c in data.iter_mut() {
                let mut k = 0usize;
                c.retain(|_| {
                    k += 1;
                    !drop.contains(&(k - 1))
                });
            }
            let mut k = 0usize;
            lines.retain(|_| {
                k += 1;
                !drop.contains(&(k - 1))
            });
            report.push(format!(
                "{file}: {} row(s) without their accelerometer or gyroscope dropped (drop_incomplete_rows; the first is line {line}, without its {name}).",
                drop.len()
            ));
            toff_raw = data.first().cloned().unwrap_or_default();
        }
    }
    // Rows without the accelerometer or the gyroscope: each sensor's own samples (below).
    // A table with both on every row goes on as it always did.
    let filled = |c: usize| data.get(c).is_some_and(|v| v.iter().all(|x| !x.is_nan()));
    if !(filled(1) && filled(4)) {
        let table = SparseTable {
            file,
            header: &csv.header,
            cols: &cols,
            data,
            lines,
            time_base: columns.time_base,
            k_t,
            factors,
            with_mag: nslots == 10,
        };
        return read_sparse_table(table, opts, report);
    }
    // Stamps that repeat only by their quantisation (1.6 kHz in integer ms) are put on a
    // uniform base below, once they are in seconds.
    let mut quantised: Option<super::Quantised> = None;
    {
        let vals: Vec<&[f64]> = data[1..].iter().map(|c| c.as_slice()).collect();
        let keep = match super::explain_repeats(&toff_raw, &vals) {
            Some((keep, qz)) => {
                let line_of = |k: usize| {
                    keep.get(k)
                        .and_then(|&i| lines.get(i))
                        .copied()
                        .unwrap_or(0) as usize
                };
                let (line, prev) = (line_of(qz.first_repeat), line_of(qz.first_repeat - 1));
                if !opts.auto_fix {
                    return Err(Error::new(
                        ErrorCode::NonMonotonicTime,
                        format!(
                            "the time stamp repeats that of line {prev}, as stamps quantised to {} ms repeat at {:.2} Hz; import with auto_fix on to put them on their uniform time base",
                            super::fmt_sig(qz.q * k_t * 1e3, 4),
                            1.0 / (qz.b * k_t)
                        ),
                    )
                    .in_file(file)
                    .at_line(line)
                    .at_sample(qz.first_repeat));
                }
                // `keep` is increasing: the first row left out is where it leaves 0, 1, 2, ….
                let first_out = (keep.len() < lines.len()).then(|| {
                    keep.iter()
                        .enumerate()
                        .find(|(j, &i)| i != *j)
                        .map_or(keep.len(), |(j, _)| j)
                });
                if let Some(first) = first_out {
                    report.push(format!(
                        "{file}: {} repeated row(s) (same time stamp and values as the row before) dropped; the first at line {}.",
                        lines.len() - keep.len(),
                        lines.get(first).copied().unwrap_or(0)
                    ));
                }
                quantised = Some(qz);
                keep
            }
            None => {
                // Repeats explained by quantisation up to a step back: the step back is the
                // error to name, not the first (harmless) repeat.
                if let Some((j, qz)) = super::step_back_after_quantised(&toff_raw) {
                    let line_of = |i: usize| lines.get(i).copied().unwrap_or(0) as usize;
                    let back = toff_raw
                        .get(j - 1)
                        .zip(toff_raw.get(j))
                        .map_or(0.0, |(a, b)| a - b);
                    return Err(Error::new(
                        ErrorCode::NonMonotonicTime,
                        format!(
                            "the time stamp goes back {} s from line {} (the repeated stamps before it are those of stamps quantised to {} ms, a step back is not)",
                            super::fmt_sig(back * k_t, 6),
                            line_of(j - 1),
                            super::fmt_sig(qz.q * k_t * 1e3, 4)
                        ),
                    )
                    .in_file(file)
                    .at_line(line_of(j))
                    .at_sample(j));
                }
                // Stamps quantised up to a point: that point is the error to name (R6: a
                // slip at 90 % of a 1.6-kHz file was named at its first repeat, line 3).
                if let Some((i, why, q)) = super::quantisation_break(&toff_raw, &vals) {
                    let line = lines.get(i).copied().unwrap_or(0) as usize;
                    return Err(Error::new(
                        ErrorCode::NonMonotonicTime,
                        format!(
                            "the time stamps repeat as stamps quantised to {} ms do, up to line {line}, where {why}: the repeats there are not explained by the quantisation; check the time stamps around that line",
                            super::fmt_sig(q * k_t * 1e3, 4)
                        ),
                    )
                    .in_file(file)
                    .at_line(line)
                    .at_sample(i));
                }
                super::drop_repeated_rows(file, &toff_raw, &vals, &lines, k_t, true, &mut report)?
            }
        };
        if keep.len() != lines.len() {
            for c in data.iter_mut() {
                *c = keep.iter().map(|&i| c[i]).collect();
            }
            lines = keep.iter().map(|&i| lines[i]).collect();
        }
    }
    let n = lines.len();
    let mut data = data.into_iter();
    let toff = data.next().unwrap_or_default();
    let (mut times, mut time_origin_s) =
        align_times(vec![(columns.time_base, toff, k_t)], &mut report);
    let mut t = times.pop().unwrap_or_default();
    if let Some(qz) = &quantised {
        let b = super::put_on_uniform_base(&mut t, &mut time_origin_s);
        let ms = |x: f64| super::fmt_sig(x * k_t * 1e3, 4);
        report.push(format!(
            "{file}: the time stamps repeat ({} equal to the one before, at most {} in a row) only as stamps quantised to {} ms do: every step is 0 or {} ms, at most {} equal stamps fit in one quantum at this rate, and every stamp lies within {} ms of the least-squares uniform time base; put on that time base: {:.2} Hz from the stamps' median nonzero interval, {:.3} Hz on the uniform base.",
            qz.repeats,
            qz.max_run,
            ms(qz.q),
            ms(qz.q),
            qz.allowed_run,
            ms(qz.max_dev),
            1.0 / (qz.median_step * k_t),
            1.0 / b
        ));
    }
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
    let mag = if nslots == 10 {
        let mag_cols: Vec<usize> = (7..10).filter_map(|s| cols[s]).collect();
        fill_sparse(
            vec3(7),
            &t,
            &Sparse {
                file,
                header: &csv.header,
                cols: &mag_cols,
                lines: &lines,
                tolerate_partial: opts.drop_incomplete_rows,
            },
            &mut report,
        )?
    } else {
        None
    };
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
        lines: Some(lines),
        time_origin_s,
    };
    let mut raw = raw;
    let platform = ios_app_sign(&csv.header, &mut raw.acc.v, &mut report);
    finish(raw, Format::GenericCsv, platform, opts, report)
}

/// SensorLog (iOS), whose columns say so (`accelerometerAccelerationX(G)`), writes Core Motion's
/// acceleration, of the opposite sign (−1 g up at rest): negated as Sensor Logger's iOS files
/// are ("ios"). A trajectory was mirrored without a word (R21).
fn ios_app_sign(header: &[String], acc: &mut [DVec3], report: &mut Vec<String>) -> Option<String> {
    let sensorlog = header.iter().any(|h| {
        h.to_ascii_lowercase()
            .starts_with("accelerometeracceleration")
    });
    sensorlog.then(|| {
        report.push("SensorLog columns (accelerometerAcceleration…): recorded on iOS.".into());
        super::checks::apply_platform_sign(acc, Some("ios"), report);
        "ios".to_string()
    })
}

/// The rows (index, slot 1 = accelerometer or 4 = gyroscope, how) that hold the other sensor
/// where a sensor at a regular rate should have had a sample, on one of its own ticks (within
/// a fifth of its interval): inside an interval of its own stream over 1.75 × its median (a
/// lost sample makes it 2 ×), or before its first or after its last sample. A sensor at an
/// irregular pattern (3 rows of 7) has no such rows. In a table at two rates the other
/// sensor's rows between the ticks never held it and do not count, and a pause of the whole
/// table is no such row (the merge refuses it with its own message). `None` when there is none.
fn rows_missing_a_sensor(
    data: &[Vec<f64>],
    toff: &[f64],
    k_t: f64,
) -> Option<Vec<(usize, usize, Hole)>> {
    let n = toff.len();
    let present = |c: usize, i: usize| {
        data.get(c)
            .and_then(|v| v.get(i))
            .is_some_and(|x| !x.is_nan())
    };
    // Gaps of the whole table (every sensor paused): no sensor skipped a sample there; the
    // merge refuses them with their own message.
    let base: Vec<f64> = (0..n)
        .filter(|&i| present(1, i) || present(4, i))
        .filter_map(|i| toff.get(i).copied())
        .collect();
    let base_med = crate::recording::median(
        base.windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&d| d > 0.0)
            .collect(),
    );
    let gaps: Vec<(f64, f64)> = base
        .windows(2)
        .filter(|w| crate::recording::is_gap((w[1] - w[0]) * k_t, base_med * k_t))
        .map(|w| (w[0], w[1]))
        .collect();
    let has_gap = |lo: f64, hi: f64| {
        let g = gaps.partition_point(|&(a, _)| a < lo);
        gaps.get(g).is_some_and(|&(_, b)| b <= hi)
    };
    let mut holes: Vec<(usize, usize, Hole)> = Vec::new();
    for (slot, other) in [(1usize, 4usize), (4, 1)] {
        let ts: Vec<f64> = (0..n)
            .filter(|&i| present(slot, i))
            .filter_map(|i| toff.get(i).copied())
            .collect();
        let steps: Vec<f64> = ts
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&d| d > 0.0)
            .collect();
        let med = crate::recording::median(steps.clone());
        // Regular: 9 of 10 of its own intervals within 1.25 × the median. Only a regular
        // sensor has ticks to miss (an irregular pattern, 3 rows of 7, or stamps quantised
        // as 1, 1, 1, 2 ms, ends a row or two off the other sensor by its nature, R6's C6,
        // and has no lost sample to find: the merge takes it as it is).
        let mut sorted = steps;
        sorted.sort_unstable_by(f64::total_cmp);
        let regular = sorted
            .get(sorted.len() * 9 / 10)
            .is_some_and(|&p90| p90 <= 1.25 * med);
        let (Some(&first), Some(&last)) = (ts.first(), ts.last()) else {
            continue;
        };
        // Its own stamps repeat (quantised more coarsely than its interval): no tick to tell
        // a lost sample by; the repeats get their own error later.
        if ts.windows(2).any(|w| w[1] == w[0]) {
            continue;
        }
        if !(med.is_finite() && med > 0.0) {
            continue;
        }
        for i in (0..n).filter(|&i| !present(slot, i) && present(other, i)) {
            let t = toff.get(i).copied().unwrap_or(f64::NAN);
            let p = ts.partition_point(|&x| x < t);
            // On one of the sensor's own ticks (a fifth of its interval either way), counted
            // from its nearest sample: in a table at two rates the other sensor's rows between
            // the ticks never held it (R7).
            let on_tick = |d: f64| {
                let k = (d / med).round();
                k >= 1.0 && (d - k * med).abs() <= 0.2 * med
            };
            let kind = if p == 0 {
                (regular && on_tick(first - t) && !has_gap(t, first)).then_some(Hole::BeforeFirst)
            } else if p == ts.len() {
                (regular && on_tick(t - last) && !has_gap(last, t)).then_some(Hole::AfterLast)
            } else {
                (regular
                    && ts[p] - ts[p - 1] > 1.75 * med
                    && !has_gap(ts[p - 1], ts[p])
                    && on_tick(t - ts[p - 1]))
                .then_some(Hole::Skipped)
            };
            if let Some(kind) = kind {
                holes.push((i, slot, kind));
            }
        }
    }
    holes.sort_unstable_by_key(|h| (h.0, h.1));
    (!holes.is_empty()).then_some(holes)
}

/// How a row lacks a sensor ([`rows_missing_a_sensor`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hole {
    /// On one of its ticks, inside its span: a lost sample.
    Skipped,
    /// Before its first sample: it started late.
    BeforeFirst,
    /// After its last sample: it stopped early.
    AfterLast,
}

/// A magnetometer read with empty (NaN) cells where a row has none: every row filled → as
/// it is; no row filled → `None` (6-DoF); some rows filled (a slower sensor written on every
/// n-th row) → linearly interpolated in time between the filled rows, the sensor's own
/// sample times, and held before the first and after the last. Rows with only some axes
/// filled are an error (naming line and column), or with `tolerate_partial`
/// (`drop_incomplete_rows`) count as not filled. Each case but the first is a report line.
fn fill_sparse(
    v: Vec<DVec3>,
    t: &[f64],
    at: &Sparse,
    report: &mut Vec<String>,
) -> Result<Option<Vec<DVec3>>> {
    let n = v.len();
    let file = at.file;
    let names = super::name_list(
        &at.cols
            .iter()
            .filter_map(|&c| at.header.get(c))
            .collect::<Vec<_>>(),
    );
    let filled: Vec<usize> = (0..n).filter(|&i| v[i].is_finite()).collect();
    if filled.len() == n {
        return Ok(Some(v));
    }
    let empty_axes = |m: &DVec3| m.to_array().iter().filter(|x| x.is_nan()).count();
    let partial = v.iter().filter(|m| (1..3).contains(&empty_axes(m))).count();
    if partial > 0 && !at.tolerate_partial {
        let i = v
            .iter()
            .position(|m| (1..3).contains(&empty_axes(m)))
            .unwrap_or(0);
        let axis = v[i].to_array().iter().position(|x| x.is_nan()).unwrap_or(0);
        let col = at.cols.get(axis).copied().unwrap_or(0);
        let line = at.lines.get(i).copied().unwrap_or(0) as usize;
        return Err(Error::new(
            ErrorCode::Parse,
            format!(
                "the magnetometer cells of line {line} are only partly filled: column {} ('{}') has no value; fill or delete that line, or import with the option drop_incomplete_rows (such rows then count as without magnetometer value)",
                col + 1,
                at.header.get(col).map(String::as_str).unwrap_or("?")
            ),
        )
        .in_file(file)
        .at_line(line)
        .at_column(col + 1));
    }
    if filled.is_empty() {
        report.push(format!(
            "{file}: the magnetometer columns ({names}) are empty on every row: imported without magnetometer (6-DoF)."
        ));
        return Ok(None);
    }
    // Two samples of the magnetometer at one stamp with other values: interpolating between
    // them would invent a field (R6: 10.3 and 99 µT at one stamp gave 77, 55, 33 µT after it).
    // The same values twice are one sample.
    let mut kept: Vec<usize> = Vec::with_capacity(filled.len());
    for &i in &filled {
        if let Some(&j) = kept.last() {
            if t[i] <= t[j] {
                if v[i] == v[j] {
                    continue;
                }
                let line = |k: usize| at.lines.get(k).copied().unwrap_or(0) as usize;
                return Err(Error::new(
                    ErrorCode::NonMonotonicTime,
                    format!(
                        "the magnetometer sample of line {} has the time stamp of the one of line {} with other values ({names}): two fields at one time; delete one of the lines",
                        line(i),
                        line(j)
                    ),
                )
                .in_file(file)
                .at_line(line(i)));
            }
        }
        kept.push(i);
    }
    let filled = kept;
    let (first, last) = (filled[0], filled[filled.len() - 1]);
    // The longest stretch without a value, the ends included (they would be held): beyond
    // MAX_MAG_HOLD_S a field would be invented under a device that may be turning, so the
    // magnetometer is left out instead (a field filled on the first 5 s of 40 was held for 35 s).
    let longest = filled
        .windows(2)
        .map(|w| t[w[1]] - t[w[0]])
        .chain([t[first] - t[0], t[n - 1] - t[last]])
        .fold(0.0f64, f64::max);
    if longest > MAX_MAG_HOLD_S {
        report.push(format!(
            "{file}: the magnetometer ({names}) is filled on {} of {n} rows (t = {}–{} s), with {} s without a value: a field would be invented there, so it is imported without magnetometer (6-DoF). Fill its cells, or cut the recording to where it is filled.",
            filled.len(),
            super::fmt_sig(t[first], 6),
            super::fmt_sig(t[last], 6),
            super::fmt_sig(longest, 4)
        ));
        return Ok(None);
    }
    let mut out = v;
    for i in 0..first {
        out[i] = out[first];
    }
    for i in last + 1..n {
        out[i] = out[last];
    }
    let mut steps: Vec<usize> = Vec::with_capacity(filled.len());
    for w in filled.windows(2) {
        let (a, b) = (w[0], w[1]);
        steps.push(b - a);
        let (ta, tb) = (t[a], t[b]);
        let (va, vb) = (out[a], out[b]);
        for i in a + 1..b {
            let f = if tb > ta {
                (t[i] - ta) / (tb - ta)
            } else {
                0.0
            };
            out[i] = va + (vb - va) * f;
        }
    }
    steps.sort_unstable();
    let step = steps.get(steps.len() / 2).copied().unwrap_or(1);
    let rate = if last > first {
        (filled.len() - 1) as f64 / (t[last] - t[first])
    } else {
        f64::NAN
    };
    let partial_note = if partial > 0 {
        format!(" ({partial} row(s) with only some axes filled were treated as empty)")
    } else {
        String::new()
    };
    report.push(format!(
        "{file}: the magnetometer ({names}) is filled on {} of {n} rows (every {step} rows, {rate:.1} Hz){partial_note}: interpolated linearly between its filled rows onto the other sensors' time stamps, held before the first and after the last (longest stretch without a value {} s).",
        filled.len(),
        super::fmt_sig(longest, 4)
    ));
    Ok(Some(out))
}

// The longest stretch (s) over which `fill_sparse` interpolates or holds a magnetometer (a
// phone's slowest magnetometer logs at ~10 Hz): the one of `Recording::from_streams`.
use crate::recording::MAX_MAG_HOLD_S;

/// Where the magnetometer of [`fill_sparse`] was read: for its messages.
struct Sparse<'a> {
    file: &'a str,
    header: &'a [String],
    /// 0-based columns of mag x, y, z.
    cols: &'a [usize],
    lines: &'a [u32],
    tolerate_partial: bool,
}

/// A table read with empty accelerometer or gyroscope cells on some rows (each row holding
/// only the sensors that gave a sample at its time), for [`read_sparse_table`].
struct SparseTable<'a> {
    file: &'a str,
    header: &'a [String],
    /// The column of each slot (t, acc xyz, gyr xyz, mag xyz).
    cols: &'a [Option<usize>; 10],
    /// One vector per slot read (7 or 10), in file units, NaN where a sensor is absent.
    data: Vec<Vec<f64>>,
    lines: Vec<u32>,
    time_base: i64,
    k_t: f64,
    factors: [f64; 10],
    with_mag: bool,
}

/// A table whose rows hold only the sensors that gave a sample at that time (accelerometer
/// at 100 Hz and gyroscope at 200 Hz on one clock, or rows alternating between them): each
/// sensor's filled rows are its samples. When the accelerometer and the gyroscope are filled
/// on the same rows and only magnetometer rows lack them, those rows are magnetometer samples
/// and the accelerometer/gyroscope rows stay the recording's (nothing resampled). Otherwise
/// each sensor's stream is merged onto one uniform time base by [`Recording::from_streams`]
/// (at the gyroscope's median rate, or `resample_hz`), as the Sensor Logger streams are.
/// The magnetometer keeps the rules of [`fill_sparse`] (partly filled rows, over 1 s without
/// a value → 6-DoF). The stamps must not go back; a sensor's stamp repeating with other
/// values is an error naming the line.
///
/// [`Recording::from_streams`]: crate::recording::Recording::from_streams
fn read_sparse_table(
    table: SparseTable,
    opts: &ImportOptions,
    mut report: Vec<String>,
) -> Result<Imported> {
    let SparseTable {
        file,
        header,
        cols,
        data,
        lines,
        time_base,
        k_t,
        factors,
        with_mag,
    } = table;
    let n = lines.len();
    let col = |s: usize| data.get(s).map(Vec::as_slice).unwrap_or(&[]);
    let at = |s: usize, i: usize| col(s).get(i).copied().unwrap_or(f64::NAN);
    let line_of = |i: usize| lines.get(i).copied().unwrap_or(0) as usize;
    let toff = col(0).to_vec();
    if let Some(i) = toff.windows(2).position(|w| w[1] < w[0]).map(|i| i + 1) {
        return Err(Error::new(
            ErrorCode::NonMonotonicTime,
            format!(
                "the time stamp goes back {} s from line {}",
                super::fmt_sig((at(0, i - 1) - at(0, i)) * k_t, 6),
                line_of(i - 1)
            ),
        )
        .in_file(file)
        .at_line(line_of(i)));
    }
    let rows_of = |s: usize| -> Vec<usize> { (0..n).filter(|&i| !at(s, i).is_nan()).collect() };
    let (acc_rows, gyr_rows) = (rows_of(1), rows_of(4));
    let (mut times, time_origin_s) = align_times(vec![(time_base, toff.clone(), k_t)], &mut report);
    let t = times.pop().unwrap_or_default();
    let vec3 = |s: usize, i: usize| {
        DVec3::new(
            at(s, i) * factors[s],
            at(s + 1, i) * factors[s + 1],
            at(s + 2, i) * factors[s + 2],
        )
    };
    // A sensor's own samples: its rows, those repeating the row before exactly dropped; a
    // stamp repeating with other values is an error.
    let own = |rows: &[usize], slots: &[usize], report: &mut Vec<String>| -> Result<Vec<usize>> {
        let ts: Vec<f64> = rows.iter().map(|&i| at(0, i)).collect();
        let vals: Vec<Vec<f64>> = slots
            .iter()
            .flat_map(|&s| (s..s + 3).map(|c| rows.iter().map(|&i| at(c, i)).collect()))
            .collect();
        let vals: Vec<&[f64]> = vals.iter().map(Vec::as_slice).collect();
        let ls: Vec<u32> = rows
            .iter()
            .map(|&i| lines.get(i).copied().unwrap_or(0))
            .collect();
        let keep = super::drop_repeated_rows(file, &ts, &vals, &ls, k_t, false, report)?;
        Ok(keep.iter().filter_map(|&k| rows.get(k).copied()).collect())
    };
    let rate_of = |rows: &[usize]| match (rows.first(), rows.last()) {
        (Some(&a), Some(&b)) if rows.len() > 1 => {
            let span = t.get(b).copied().unwrap_or(0.0) - t.get(a).copied().unwrap_or(0.0);
            (rows.len() - 1) as f64 / span
        }
        _ => f64::NAN,
    };
    for (rows, name) in [(&acc_rows, "accelerometer"), (&gyr_rows, "gyroscope")] {
        if rows.len() < 2 {
            return Err(Error::new(
                ErrorCode::TooFewSamples,
                format!(
                    "the {name} is filled on {} of the {n} rows; a recording needs at least 2 of its samples",
                    rows.len()
                ),
            )
            .in_file(file));
        }
    }
    // The magnetometer on every row (interpolated between its filled rows and held at the
    // ends, as for any table), or None (6-DoF).
    let mag_all = if with_mag {
        let mag_cols: Vec<usize> = (7..10).filter_map(|s| cols[s]).collect();
        fill_sparse(
            (0..n).map(|i| vec3(7, i)).collect(),
            &t,
            &Sparse {
                file,
                header,
                cols: &mag_cols,
                lines: &lines,
                tolerate_partial: opts.drop_incomplete_rows,
            },
            &mut report,
        )?
    } else {
        None
    };
    let (raw_acc, raw_gyr, raw_mag, shared_time, raw_lines);
    if acc_rows == gyr_rows {
        // Only magnetometer rows lack the other two: the accelerometer/gyroscope rows are the
        // recording, the magnetometer is interpolated onto them from all its samples.
        let rows = own(&acc_rows, &[1, 4], &mut report)?;
        let mag_only = n - acc_rows.len();
        report.push(format!(
            "{file}: {mag_only} of {n} rows hold only the magnetometer (their accelerometer and gyroscope cells are empty): they are magnetometer samples; the {} accelerometer/gyroscope rows ({:.2} Hz) are the recording{}.",
            rows.len(),
            rate_of(&rows),
            if mag_all.is_some() {
                ", the magnetometer interpolated onto their time stamps"
            } else {
                ""
            }
        ));
        let ts: Vec<f64> = rows.iter().filter_map(|&i| t.get(i).copied()).collect();
        raw_acc = Stream {
            t: ts.clone(),
            v: rows.iter().map(|&i| vec3(1, i)).collect(),
        };
        raw_gyr = Stream {
            t: ts.clone(),
            v: rows.iter().map(|&i| vec3(4, i)).collect(),
        };
        raw_mag = mag_all.map(|m| Stream {
            t: ts,
            v: rows.iter().filter_map(|&i| m.get(i).copied()).collect(),
        });
        shared_time = true;
        raw_lines = Some(
            rows.iter()
                .map(|&i| lines.get(i).copied().unwrap_or(0))
                .collect(),
        );
    } else {
        let acc_own = own(&acc_rows, &[1], &mut report)?;
        let gyr_own = own(&gyr_rows, &[4], &mut report)?;
        let stream = |rows: &[usize], s: usize| Stream {
            t: rows.iter().filter_map(|&i| t.get(i).copied()).collect(),
            v: rows.iter().map(|&i| vec3(s, i)).collect(),
        };
        raw_acc = stream(&acc_own, 1);
        raw_gyr = stream(&gyr_own, 4);
        // A stretch without one sensor's samples (a 2-s hole in a gyroscope, R6; the whole table
        // paused) is no longer filled by the merge: `from_streams` makes no sample in it, and the
        // recording keeps the gap (a GAP warning), as a table at one rate does.
        // The magnetometer as a stream over the table's distinct stamps: its own samples and,
        // between them, points on the line joining them (so the merge interpolates the same),
        // held from the table's first to its last stamp.
        raw_mag = mag_all.map(|m| {
            let mut s = Stream {
                t: Vec::with_capacity(n),
                v: Vec::with_capacity(n),
            };
            for (&ti, &v) in t.iter().zip(&m) {
                if s.t.last().map_or(true, |&last| ti > last) {
                    s.t.push(ti);
                    s.v.push(v);
                }
            }
            s
        });
        let gdt: Vec<f64> = raw_gyr.t.windows(2).map(|w| w[1] - w[0]).collect();
        let base = match opts.resample_hz {
            Some(r) => format!("{r:.3} Hz (resample_hz)"),
            None => format!(
                "{:.3} Hz (the gyroscope's median rate)",
                1.0 / crate::recording::median(gdt)
            ),
        };
        report.push(format!(
            "{file}: each row holds only some sensors: the accelerometer is filled on {} of {n} rows ({:.2} Hz), the gyroscope on {} ({:.2} Hz){}; each sensor's own samples are merged by linear interpolation onto one uniform time base at {base}, over the time they all cover.",
            acc_own.len(),
            rate_of(&acc_own),
            gyr_own.len(),
            rate_of(&gyr_own),
            if raw_mag.is_some() {
                format!(
                    ", the magnetometer on {}",
                    (0..n).filter(|&i| vec3(7, i).is_finite()).count()
                )
            } else {
                String::new()
            },
        ));
        shared_time = false;
        raw_lines = None;
    }
    let raw = Raw {
        acc: raw_acc,
        gyr: raw_gyr,
        mag: raw_mag,
        shared_time,
        acc_what: format!("file {file}"),
        acc_instead: "export the raw accelerometer (including gravity) instead".into(),
        file: Some(file.to_string()),
        lines: raw_lines,
        time_origin_s,
    };
    let mut raw = raw;
    let platform = ios_app_sign(header, &mut raw.acc.v, &mut report);
    finish(raw, Format::GenericCsv, platform, opts, report)
}
