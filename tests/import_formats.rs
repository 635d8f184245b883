//! Importers: every format, detection, zips, mapping, CSV dialects, errors with locations,
//! physics checks and automatic fixes, exports. Fixtures are made in code.

use glam::{DQuat, DVec3};
use imu_selfcal::calibration::Navigation;
use imu_selfcal::import::{
    check_gyro_consistency, import, inspect_csv, read_generic_csv, to_calibrated_csv,
    to_generic_csv, trajectory_csv, trajectory_geojson, ColumnMapping, ColumnRef, CsvLayout,
    Format, GeoOrigin, ImportOptions, InputFile,
};
use imu_selfcal::WarningCode;
use imu_selfcal::{ErrorCode, Recording};
use std::f64::consts::PI;
use std::io::Write;

const G: f64 = 9.80665;

/// A deterministic rotating IMU (at the rotation centre, so |acc| = g): 1 s rest in every 4 s,
/// smooth rotation about all axes in between. Returns true signals plus small noise.
struct Sim {
    t: Vec<f64>,
    acc: Vec<DVec3>,
    gyr: Vec<DVec3>,
    mag: Vec<DVec3>,
}

fn sim(seconds: f64, rate: f64, amp: f64) -> Sim {
    let n = (seconds * rate) as usize;
    let dt = 1.0 / rate;
    let mut seed = 12345u64;
    let mut noise = move |s: f64| {
        // xorshift, uniform in [-s, s]
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * s
    };
    let mut q = DQuat::from_rotation_x(0.3);
    let (mut t, mut acc, mut gyr, mut mag) = (vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let tk = k as f64 * dt;
        let ph = tk % 4.0;
        let env = if ph > 1.0 {
            (PI * (ph - 1.0) / 3.0).sin().powi(2)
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
        acc.push(inv * DVec3::new(0.0, 0.0, G) + DVec3::new(noise(0.01), noise(0.01), noise(0.01)));
        gyr.push(w + DVec3::new(noise(0.002), noise(0.002), noise(0.002)));
        mag.push(
            inv * DVec3::new(0.0, 20.0, -40.0) + DVec3::new(noise(0.1), noise(0.1), noise(0.1)),
        );
        q = (q * DQuat::from_scaled_axis(w * dt)).normalize();
    }
    Sim { t, acc, gyr, mag }
}

/// CSV text with a header and per-column scale factors applied to the SI values.
fn csv_text(s: &Sim, header: &str, sep: &str, scale: [f64; 4], with_mag: bool) -> String {
    let mut out = String::new();
    out.push_str(header);
    out.push('\n');
    for k in 0..s.t.len() {
        let mut cells = vec![s.t[k] * scale[0]];
        cells.extend([s.acc[k].x, s.acc[k].y, s.acc[k].z].map(|v| v * scale[1]));
        cells.extend([s.gyr[k].x, s.gyr[k].y, s.gyr[k].z].map(|v| v * scale[2]));
        if with_mag {
            cells.extend([s.mag[k].x, s.mag[k].y, s.mag[k].z].map(|v| v * scale[3]));
        }
        let row: Vec<String> = cells.iter().map(|v| format!("{v:.9}")).collect();
        out.push_str(&row.join(sep));
        out.push('\n');
    }
    out
}

const STD_HEADER: &str =
    "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps,mag_x_uT,mag_y_uT,mag_z_uT";

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() <= tol
}

fn assert_matches(rec: &Recording, s: &Sim, tol: f64) {
    assert_eq!(rec.len(), s.t.len());
    for k in (0..s.t.len()).step_by(97) {
        assert!(
            (rec.t[k] - s.t[k]).abs() < 1e-6,
            "t[{k}] {} vs {}",
            rec.t[k],
            s.t[k]
        );
        assert!(
            close(rec.acc[k], s.acc[k], tol),
            "acc[{k}] {} vs {}",
            rec.acc[k],
            s.acc[k]
        );
        assert!(
            close(rec.gyr[k], s.gyr[k], tol),
            "gyr[{k}] {} vs {}",
            rec.gyr[k],
            s.gyr[k]
        );
        if let Some(m) = &rec.mag {
            assert!(
                close(m[k], s.mag[k], tol * 10.0),
                "mag[{k}] {} vs {}",
                m[k],
                s.mag[k]
            );
        }
    }
}

fn file<'a>(name: &'a str, bytes: &'a [u8]) -> InputFile<'a> {
    InputFile { name, bytes }
}

fn opts() -> ImportOptions {
    ImportOptions::default()
}

// ---------------------------------------------------------------- generic CSV

#[test]
fn generic_csv_standard_header() {
    let s = sim(12.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let imp = read_generic_csv(&text, "rec.csv", None).unwrap();
    assert_eq!(imp.format, Format::GenericCsv);
    assert_matches(&imp.recording, &s, 1e-8);
    // Detection through `import` gives the same recording.
    let imp2 = import(&[file("rec.csv", text.as_bytes())], &opts()).unwrap();
    assert_eq!(imp2.recording, imp.recording);
    assert!(
        imp2.report.iter().any(|r| r.contains("generic_csv")),
        "{:?}",
        imp2.report
    );
}

#[test]
fn generic_csv_six_dof_and_unit_spellings() {
    let s = sim(12.0, 100.0, 1.0);
    // ms, g, deg/s, mG: all declared in the header, so converted without any auto-fix.
    let header = "Time (ms),ax [g],ay [g],az [g],gyro_x (deg/s),gyro_y (deg/s),gyro_z (deg/s),mx(mG),my(mG),mz(mG)";
    let text = csv_text(&s, header, ",", [1e3, 1.0 / G, 180.0 / PI, 10.0], true);
    let o = ImportOptions {
        auto_fix: false,
        ..opts()
    };
    let imp = import(&[file("x.csv", text.as_bytes())], &o).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
    // 6-DoF with `accel`/`wx` spellings and `_dps` suffixes.
    let header = "timestamp_s,accel_x_mps2,accel_y_mps2,accel_z_mps2,wx_dps,wy_dps,wz_dps";
    let text = csv_text(&s, header, ",", [1.0, 1.0, 180.0 / PI, 1.0], false);
    let imp = read_generic_csv(&text, "six.csv", None).unwrap();
    assert!(imp.recording.mag.is_none());
    assert_matches(&imp.recording, &s, 1e-6);
}

#[test]
fn generic_csv_reordered_and_extra_columns() {
    let s = sim(8.0, 100.0, 1.0);
    let mut text = String::from("label,gyr_z_radps,acc_x_mps2,temperature,t_s,gyr_y_radps,acc_z_mps2,acc_y_mps2,gyr_x_radps\n");
    for k in 0..s.t.len() {
        text.push_str(&format!(
            "walk,{},{},{},{},{},{},{},{}\n",
            s.gyr[k].z, s.acc[k].x, 21.5, s.t[k], s.gyr[k].y, s.acc[k].z, s.acc[k].y, s.gyr[k].x
        ));
    }
    let imp = read_generic_csv(&text, "r.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-12);
    // the columns left out are named
    assert!(
        imp.report
            .iter()
            .any(|l| l.starts_with("r.csv: columns t=t_s, ")
                && l.ends_with("; not used: label, temperature.")),
        "{:?}",
        imp.report
    );
}

/// A qualifier after the axis (`gyro_x_raw`, `gyro_x_cal`) is recognised, and it decides as
/// before the axis does: raw before plain before calibrated. `gyro_x_raw` alone was
/// MISSING_COLUMN, and beside `gyro_x` it was left unused; `gyro_calib_x` before `gyro_x` won
/// by position.
#[test]
fn a_qualifier_after_the_axis_is_read() {
    let s = sim(8.0, 100.0, 1.0);
    let table = |header: &str, gyro_cols: usize| {
        let mut text = format!("{header}\n");
        for k in 0..s.t.len() {
            let (a, g) = (s.acc[k], s.gyr[k]);
            let mut row = format!("{},{},{},{}", s.t[k], a.x, a.y, a.z);
            for c in 0..gyro_cols {
                // the first gyro group is a decoy (2× the signal), the last the real one
                let f = if c + 1 == gyro_cols { 1.0 } else { 2.0 };
                row += &format!(",{},{},{}", f * g.x, f * g.y, f * g.z);
            }
            text += &row;
            text.push('\n');
        }
        text
    };
    let alone = table("t_s,acc_x,acc_y,acc_z,gyro_x_raw,gyro_y_raw,gyro_z_raw", 1);
    let imp = read_generic_csv(&alone, "raw.csv", None).expect("gyro_x_raw is a gyro column");
    assert_eq!(imp.recording.gyr[10], s.gyr[10]);
    let both = table(
        "t_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,gyro_x_raw,gyro_y_raw,gyro_z_raw",
        2,
    );
    let imp = read_generic_csv(&both, "both.csv", None).unwrap();
    assert_eq!(
        imp.recording.gyr[10], s.gyr[10],
        "the raw columns are preferred"
    );
    let calib = table(
        "t_s,acc_x,acc_y,acc_z,gyro_calib_x,gyro_calib_y,gyro_calib_z,gyro_x,gyro_y,gyro_z",
        2,
    );
    let imp = read_generic_csv(&calib, "calib.csv", None).unwrap();
    assert_eq!(
        imp.recording.gyr[10], s.gyr[10],
        "plain before calibrated, whatever the order"
    );
    // a qualifier and a unit after the axis: the unit is still read (deg/s here)
    let cal_after = table(
        "t_s,acc_x,acc_y,acc_z,gyro_x_cal_dps,gyro_y_cal_dps,gyro_z_cal_dps",
        1,
    );
    let imp = read_generic_csv(&cal_after, "c.csv", None).expect("gyro_x_cal_dps is a gyro column");
    assert!((imp.recording.gyr[10] - s.gyr[10] * (PI / 180.0)).length() < 1e-12);
}

#[test]
fn generic_csv_bom_crlf_semicolon_decimal_comma_quotes() {
    let s = sim(8.0, 100.0, 1.0);
    let plain = csv_text(&s, STD_HEADER, ";", [1.0; 4], true);
    let mut text = String::from("\u{feff}");
    for (i, line) in plain.lines().enumerate() {
        if i == 0 {
            let quoted: Vec<String> = line.split(',').map(|h| format!("\"{h}\"")).collect();
            text.push_str(&quoted.join(";"));
        } else {
            text.push_str(&line.replace('.', ","));
        }
        text.push_str("\r\n");
    }
    text.push_str("\r\n\r\n");
    let imp = import(&[file("eu.csv", text.as_bytes())], &opts()).unwrap();
    assert_matches(&imp.recording, &s, 1e-8);
    // The same text saved as UTF-16 LE with a BOM (Excel's "Unicode text").
    let mut utf16 = vec![0xFF, 0xFE];
    for u in text.trim_start_matches('\u{feff}').encode_utf16() {
        utf16.extend_from_slice(&u.to_le_bytes());
    }
    let imp16 = import(&[file("eu16.csv", &utf16)], &opts()).unwrap();
    assert_eq!(imp16.recording, imp.recording);
    // … and with the line ends of classic Mac OS (Excel's "CSV (Macintosh)"): CR alone. It
    // was read as one line ("missing column mag_z").
    let mac = text.replace("\r\n", "\r");
    let imp_mac = import(&[file("mac.csv", mac.as_bytes())], &opts()).unwrap();
    assert_eq!(imp_mac.recording, imp.recording);
    assert!(
        imp.report.iter().any(|r| r.contains("decimal commas")),
        "{:?}",
        imp.report
    );
}

/// Physics Toolbox Sensor Suite: g-force (`gFx`, with gravity, in g) beside `ax,ay,az`, its
/// linear acceleration. The linear columns were taken, and the file refused as one without
/// gravity although it holds it (R21).
#[test]
fn physics_toolbox_g_force_is_the_accelerometer_not_its_linear_acceleration() {
    let s = sim(8.0, 100.0, 1.0);
    let mut text = String::from("time,gFx,gFy,gFz,ax,ay,az,wx,wy,wz,Bx,By,Bz,Azimuth,Pitch,Roll\n");
    for k in 0..s.t.len() {
        let g = s.acc[k] / 9.80665;
        let (w, b) = (s.gyr[k], s.mag[k]);
        text.push_str(&format!(
            "{:.3},{:.9},{:.9},{:.9},0.0123,-0.0456,0.0789,{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},0,0,0\n",
            s.t[k], g.x, g.y, g.z, w.x, w.y, w.z, b.x, b.y, b.z
        ));
    }
    let imp = import(&[file("PhysicsToolboxSuite.csv", text.as_bytes())], &opts()).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
    // its older exports stamp a time of day, `22:13:20:004`: read as seconds since midnight
    let clock: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return format!("{l}\n");
            }
            let (t, rest) = l.split_once(',').unwrap();
            let ms = (t.parse::<f64>().unwrap() * 1000.0).round() as u64 + 80_000_000;
            let (h, m, sec, frac) = (ms / 3_600_000, ms / 60_000 % 60, ms / 1000 % 60, ms % 1000);
            format!("{h:02}:{m:02}:{sec:02}:{frac:03},{rest}\n")
        })
        .collect();
    let imp2 = import(
        &[file("PhysicsToolboxSuite.csv", clock.as_bytes())],
        &opts(),
    )
    .unwrap();
    assert_eq!(imp2.recording.len(), imp.recording.len());
    assert_eq!(imp2.recording.acc, imp.recording.acc);
    assert!((imp2.recording.t[0] - 80_000.0).abs() < 1e-9 || imp2.recording.t[0].abs() < 1e-9);
    let dt = imp2.recording.t[1] - imp2.recording.t[0];
    assert!((dt - 0.01).abs() < 1e-9, "{dt}");
}

/// SensorLog (iOS) writes Core Motion's acceleration in g, −1 g up at rest, one row per sample
/// stamped `accelerometerTimestamp_sinceReboot(s)`: read as iOS (negated), not as a mirrored
/// recording; other data of that sign are negated by `negate_acc`.
#[test]
fn ios_acceleration_of_the_opposite_sign_is_negated() {
    let s = sim(8.0, 100.0, 1.0);
    let mut text = String::from("loggingTime(txt),loggingSample(N),accelerometerTimestamp_sinceReboot(s),accelerometerAccelerationX(G),accelerometerAccelerationY(G),accelerometerAccelerationZ(G),gyroTimestamp_sinceReboot(s),gyroRotationX(rad/s),gyroRotationY(rad/s),gyroRotationZ(rad/s),magnetometerTimestamp_sinceReboot(s),magnetometerX(µT),magnetometerY(µT),magnetometerZ(µT),motionUserAccelerationX(G),motionUserAccelerationY(G),motionUserAccelerationZ(G)\n");
    let mut plain = String::from(STD_HEADER);
    plain.push('\n');
    for k in 0..s.t.len() {
        let (a, w, b) = (-s.acc[k] / 9.80665, s.gyr[k], s.mag[k]);
        let t = 345_678.0 + s.t[k];
        text.push_str(&format!(
            "2023-11-27 14:22:01.000 +0100,{k},{t:.6},{:.9},{:.9},{:.9},{t:.6},{:.9},{:.9},{:.9},{t:.6},{:.9},{:.9},{:.9},0,0,0\n",
            a.x, a.y, a.z, w.x, w.y, w.z, b.x, b.y, b.z
        ));
        let a = -s.acc[k];
        plain.push_str(&format!(
            "{:.3},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}\n",
            s.t[k], a.x, a.y, a.z, w.x, w.y, w.z, b.x, b.y, b.z
        ));
    }
    let imp = import(&[file("SensorLog.csv", text.as_bytes())], &opts()).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
    assert_eq!(imp.platform.as_deref(), Some("ios"));
    assert!(
        imp.report
            .iter()
            .any(|r| r.contains("the accelerometer was negated")),
        "{:?}",
        imp.report
    );
    // a file that says nothing of its platform: negated when asked
    let asked = ImportOptions {
        negate_acc: true,
        ..opts()
    };
    let imp = import(&[file("coremotion.csv", plain.as_bytes())], &asked).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
    assert!(
        imp.report
            .iter()
            .any(|r| r == "The accelerometer was negated (negate_acc)."),
        "{:?}",
        imp.report
    );
    let imp = import(&[file("coremotion.csv", plain.as_bytes())], &opts()).unwrap();
    assert!(
        (imp.recording.acc[0] + s.acc[0]).length() < 1e-6,
        "not negated unasked"
    );
}

/// Two logs joined one after the other repeat the header mid-file: said so, not "cannot read
/// 't_s' as a number".
#[test]
fn a_header_repeated_mid_file_is_named() {
    let s = sim(4.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let lines: Vec<&str> = text.lines().collect();
    let joined = [&lines[..200], &[STD_HEADER], &lines[200..]]
        .concat()
        .join("\n");
    let e = read_generic_csv(&joined, "joined.csv", None).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::Parse, Some(201), Some(1)),
        "{e}"
    );
    assert!(
        e.message.starts_with(
            "line 201 repeats the header ('t_s' in column 1): files joined one after the other?"
        ),
        "{}",
        e.message
    );
}

/// An import-options mapping given as an array was matched to the fields by position.
#[test]
fn a_mapping_given_as_an_array_is_refused() {
    let e = imu_selfcal::json_input::parse::<ImportOptions>(
        r#"{"format": "generic_csv", "mapping": [0, 1, 2, 3, 4, 5, 6]}"#,
        "import options",
        ErrorCode::InvalidOptions,
        imu_selfcal::json_input::Source::Text,
    )
    .unwrap_err();
    assert!(
        e.message.starts_with("import options.mapping: "),
        "{}",
        e.message
    );
    assert!(e.message.contains("array"), "{}", e.message);
}

#[test]
fn generic_csv_mapping_override() {
    let s = sim(8.0, 100.0, 1.0);
    // Names nobody could guess, units in a mapping, by name and by index.
    let header = "clock,A,B,C,D,E,F";
    let text = csv_text(&s, header, ",", [1e6, 1.0 / G, 180.0 / PI, 1.0], false);
    let mapping = ColumnMapping {
        t: Some(ColumnRef::Name("clock".into())),
        acc_x: Some(ColumnRef::Index(1)),
        acc_y: Some(ColumnRef::Name("b".into())),
        acc_z: Some(ColumnRef::Index(3)),
        gyr_x: Some(ColumnRef::Index(4)),
        gyr_y: Some(ColumnRef::Index(5)),
        gyr_z: Some(ColumnRef::Name("F".into())),
        time_unit: Some("us".into()),
        acc_unit: Some("g".into()),
        gyr_unit: Some("dps".into()),
        ..Default::default()
    };
    let imp = read_generic_csv(&text, "m.csv", Some(&mapping)).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
    // The mapping is serde: the JSON form used by the JS layer.
    let m: ColumnMapping =
        serde_json::from_str(r#"{"t":"clock","acc_x":1,"acc_y":2,"acc_z":3,"gyr_x":4,"gyr_y":5,"gyr_z":6,"time_unit":"us","acc_unit":"g","gyr_unit":"dps"}"#).unwrap();
    let o = ImportOptions {
        mapping: Some(m),
        ..opts()
    };
    let imp2 = import(&[file("m.csv", text.as_bytes())], &o).unwrap();
    assert_eq!(imp2.recording, imp.recording);
    // A mapping naming an absent column is a MISSING_COLUMN error naming it.
    let bad = ColumnMapping {
        gyr_z: Some(ColumnRef::Name("nope".into())),
        ..mapping
    };
    let e = read_generic_csv(&text, "m.csv", Some(&bad)).unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert!(e.message.contains("nope"), "{e}");
}

#[test]
fn inspect_csv_shows_the_columns_and_what_was_detected_so_they_can_be_chosen_by_hand() {
    let s = sim(6.0, 100.0, 1.0);
    // A German export: semicolons, decimal commas, names the detection half understands.
    let header = "Zeit (ms);Beschl. X (g);Beschl. Y (g);Beschl. Z (g);gyro_x (deg/s);gyro_y (deg/s);gyro_z (deg/s)";
    let body = csv_text(&s, "", ";", [1e3, 1.0 / G, 180.0 / PI, 1.0], false);
    let text = format!("{header}{}", body.replace('.', ","));
    let e = import(&[file("de.csv", text.as_bytes())], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn, "{e}");
    let l = inspect_csv(&file("de.csv", text.as_bytes())).unwrap();
    assert_eq!(
        (
            l.separator.as_str(),
            l.decimal_comma,
            l.headerless,
            l.header_line
        ),
        (";", true, false, 1)
    );
    assert_eq!(l.columns.len(), 7);
    assert_eq!(l.columns[1], "Beschl. X (g)");
    assert_eq!(l.preview.len(), CsvLayout::PREVIEW_ROWS);
    assert_eq!(l.preview[1][0], "10,000000000");
    // the gyro columns are recognised with their unit; time and accelerometer are not
    let d = &l.detected;
    assert_eq!(
        (&d.gyr_x, &d.gyr_y, &d.gyr_z, d.gyr_unit.as_deref()),
        (
            &Some(ColumnRef::Index(4)),
            &Some(ColumnRef::Index(5)),
            &Some(ColumnRef::Index(6)),
            Some("deg/s")
        )
    );
    assert_eq!(
        (&d.t, &d.acc_x, &d.mag_x, &d.time_unit),
        (&None, &None, &None, &None)
    );
    // What a user picks in the page's column chooser: detected + the rest by hand.
    let chosen = ColumnMapping {
        t: Some(ColumnRef::Index(0)),
        acc_x: Some(ColumnRef::Index(1)),
        acc_y: Some(ColumnRef::Index(2)),
        acc_z: Some(ColumnRef::Index(3)),
        time_unit: Some("ms".into()),
        acc_unit: Some("g".into()),
        ..d.clone()
    };
    let o = ImportOptions {
        mapping: Some(chosen),
        ..opts()
    };
    let imp = import(&[file("de.csv", text.as_bytes())], &o).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);

    // Without a header the columns are numbered and nothing is detected.
    let bare = csv_text(&s, "", ",", [1.0, 1.0, 1.0, 1.0], false);
    let bare = bare.trim_start_matches('\n');
    let l = inspect_csv(&file("bare.csv", bare.as_bytes())).unwrap();
    assert!(l.headerless);
    assert_eq!(l.columns[0], "column 1");
    assert_eq!(l.preview[0].len(), 7);
    assert_eq!(l.detected, ColumnMapping::default());

    // JSON has no columns to choose.
    let e = inspect_csv(&file("r.json", b"{\"t\": [0, 1]}")).unwrap_err();
    assert_eq!(e.code, ErrorCode::UnknownFormat);
    assert!(e.message.contains("JSON"), "{e}");
    // A zip or an empty file says what it is.
    let e = inspect_csv(&file("x.zip", b"PK\x03\x04rest")).unwrap_err();
    assert_eq!(e.code, ErrorCode::UnknownFormat);
    assert_eq!(
        inspect_csv(&file("e.csv", b"")).unwrap_err().code,
        ErrorCode::Parse
    );
}

#[test]
fn generic_csv_missing_column_is_named() {
    let text = "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps\n0,0,0,9.8,0,0\n0.01,0,0,9.8,0,0\n";
    let e = read_generic_csv(text, "few.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert!(e.message.contains("gyr_z"), "{e}");
    assert_eq!(e.file.as_deref(), Some("few.csv"));
    assert_eq!(e.line, Some(1));
}

#[test]
fn a_file_with_too_few_columns_says_it_cannot_be_a_recording() {
    // Three columns nobody recognises: no mapping could make a recording of them.
    let e = read_generic_csv("foo,bar,baz\n1,2,3\n4,5,6\n", "few.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert!(
        e.message
            .starts_with("the file has 3 columns (foo, bar, baz)")
            && e.message.contains("needs at least seven"),
        "{e}"
    );
    assert_eq!((e.file.as_deref(), e.line), (Some("few.csv"), Some(1)));
    // Markup split at its commas is such a file too.
    let svg = r#"<svg viewBox="0 0 64 64"><path d="M12 46 C20 20, 34 52, 52 18"/></svg>"#;
    let e = read_generic_csv(svg, "x.svg", None).unwrap_err();
    assert!(e.message.starts_with("the file has 3 columns"), "{e}");
    // Named columns, one short: the missing one is named, and why no choice helps.
    let text = "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps\n0,0,0,9.8,0,0\n";
    let e = read_generic_csv(text, "six.csv", None).unwrap_err();
    assert!(
        e.message.contains("missing column(s) gyr_z")
            && e.message
                .contains(": the file has 6 columns, and a recording needs at least seven")
            && !e.message.contains("name them"),
        "{e}"
    );
}

#[test]
fn a_mapping_that_reads_one_column_twice_is_refused() {
    let s = sim(4.0, 100.0, 1.0);
    let text = csv_text(&s, "a,b,c,d,e,f,g", ",", [1.0, 1.0, 1.0, 1.0], false);
    let mapping = ColumnMapping {
        t: Some(ColumnRef::Index(0)),
        acc_x: Some(ColumnRef::Index(1)),
        acc_y: Some(ColumnRef::Index(1)),
        acc_z: Some(ColumnRef::Index(3)),
        gyr_x: Some(ColumnRef::Index(4)),
        gyr_y: Some(ColumnRef::Index(5)),
        gyr_z: Some(ColumnRef::Name("g".into())),
        ..Default::default()
    };
    let e = read_generic_csv(&text, "m.csv", Some(&mapping)).unwrap_err();
    assert_eq!(e.code, ErrorCode::InvalidOptions);
    assert!(
        e.message
            .contains("acc_x and acc_y are both mapped to column 2 'b'"),
        "{e}"
    );
    assert_eq!((e.file.as_deref(), e.line), (Some("m.csv"), Some(1)));
    // By name and by index alike.
    let by_name = ColumnMapping {
        acc_y: Some(ColumnRef::Index(2)),
        gyr_y: Some(ColumnRef::Name("g".into())),
        ..mapping.clone()
    };
    let e = read_generic_csv(&text, "m.csv", Some(&by_name)).unwrap_err();
    assert!(
        e.message
            .contains("gyr_y and gyr_z are both mapped to column 7 'g'"),
        "{e}"
    );
    // The same mapping with its own columns reads.
    let ok = ColumnMapping {
        acc_y: Some(ColumnRef::Index(2)),
        ..mapping
    };
    assert!(read_generic_csv(&text, "m.csv", Some(&ok)).is_ok());
    // A column the header detection took for another quantity is the mapping's: that
    // quantity is then missing (named), not a duplicate.
    let named = csv_text(
        &s,
        &STD_HEADER[..STD_HEADER.find(",mag").unwrap()],
        ",",
        [1.0; 4],
        false,
    );
    let swap = ColumnMapping {
        gyr_x: Some(ColumnRef::Index(6)),
        ..Default::default()
    };
    let e = read_generic_csv(&named, "n.csv", Some(&swap)).unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn, "{e}");
    assert!(e.message.contains("missing column(s) gyr_z"), "{e}");
    let swap = ColumnMapping {
        gyr_z: Some(ColumnRef::Index(4)),
        ..swap
    };
    let imp = read_generic_csv(&named, "n.csv", Some(&swap)).unwrap();
    let (got, want) = (imp.recording.gyr[5], s.gyr[5]);
    assert!(
        close(got, DVec3::new(want.z, want.y, want.x), 1e-8),
        "{got} {want}"
    );
}

#[test]
fn a_file_with_thousands_of_columns_gets_a_short_message() {
    // 5000 unnamed columns: the message names the first 20 and says how many more there are.
    let header: Vec<String> = (0..5000)
        .map(|i| format!("channel number {i:04} of the logger"))
        .collect();
    let row = vec!["1"; 5000].join(",");
    let text = format!("{}\n{row}\n{row}\n", header.join(","));
    let e = read_generic_csv(&text, "wide.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert!(e.message.contains("channel number 0019"), "{e}");
    assert!(!e.message.contains("channel number 0020"), "{e}");
    assert!(e.message.contains("… and 4980 more"), "{e}");
    assert!(e.message.len() < 1500, "{} characters", e.message.len());
}

#[test]
fn an_inferred_time_unit_is_reported_with_a_readable_interval() {
    // Time stamps 0.0035 s apart whose differences are not exact in binary, and no unit.
    let s = sim(2.0, 285.714, 1.0);
    let text = csv_text(
        &s,
        "t,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps",
        ",",
        [1.0; 4],
        false,
    );
    let imp = read_generic_csv(&text, "t.csv", None).unwrap();
    let line = imp
        .report
        .iter()
        .find(|r| r.contains("median interval"))
        .expect("the inferred unit is reported");
    assert!(line.contains("(0.0035 s = 285.71 Hz)"), "{line}");
}

#[test]
fn generic_csv_garbage_and_nan_cells_have_line_and_column() {
    let s = sim(4.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[5].split(',').map(String::from).collect();
    cells[3] = "9.8x".into();
    lines[5] = cells.join(",");
    let e = read_generic_csv(&lines.join("\n"), "g.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!((e.line, e.column), (Some(6), Some(4)), "{e}");
    assert!(
        e.message.contains("9.8x") && e.message.contains("acc_z_mps2"),
        "{e}"
    );
    cells[3] = "nan".into();
    lines[5] = cells.join(",");
    let e = read_generic_csv(&lines.join("\n"), "g.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonFinite);
    assert_eq!((e.line, e.column), (Some(6), Some(4)), "{e}");
    assert_eq!(e.file.as_deref(), Some("g.csv"));
    // `nan` in the magnetometer (as numpy writes a missing value) is a missing value: filled
    // in from its neighbours and reported; `inf` there is an error
    cells[3] = "9.8".into();
    cells[7..10].iter_mut().for_each(|c| *c = "nan".into());
    lines[5] = cells.join(",");
    let imp = read_generic_csv(&lines.join("\n"), "g.csv", None).expect("nan mag is missing");
    assert!(
        imp.report.join(" ").contains("interpolated linearly"),
        "{:?}",
        imp.report
    );
    cells[8] = "inf".into();
    lines[5] = cells.join(",");
    let e = read_generic_csv(&lines.join("\n"), "g.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonFinite);
    assert_eq!((e.line, e.column), (Some(6), Some(9)), "{e}");
    // A short row in the middle of the file is an error too (not a truncated end).
    cells.truncate(5);
    lines[5] = cells.join(",");
    let e = read_generic_csv(&lines.join("\n"), "g.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!(e.line, Some(6));
}

#[test]
fn generic_csv_validation_errors_point_at_the_line() {
    let s = sim(4.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Data row 9 (file line 11) repeats the time of row 8.
    let prev_t = lines[9].split(',').next().unwrap().to_string();
    let rest: Vec<&str> = lines[10].split(',').skip(1).collect();
    lines[10] = format!("{prev_t},{}", rest.join(","));
    let e = read_generic_csv(&lines.join("\n"), "dup.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonMonotonicTime);
    assert_eq!(
        (e.file.as_deref(), e.line, e.sample),
        (Some("dup.csv"), Some(11), Some(9)),
        "{e}"
    );
}

#[test]
fn generic_csv_truncated_last_line_is_dropped() {
    let s = sim(4.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let cut = &text[..text.len() - 30]; // cuts the last row in its magnetometer cells
    let imp = read_generic_csv(cut, "cut.csv", None).unwrap();
    assert_eq!(imp.recording.len(), s.t.len() - 1);
    assert!(
        imp.report.iter().any(|r| r.contains("dropped")),
        "{:?}",
        imp.report
    );
    // Cut inside a number ("9." reads, "-" does not): the unreadable unterminated line is dropped.
    let mut t2 = text.trim_end().to_string();
    t2.truncate(t2.rfind(',').unwrap() + 1);
    t2.push('-');
    let imp = read_generic_csv(&t2, "cut.csv", None).unwrap();
    assert_eq!(imp.recording.len(), s.t.len() - 1);
}

#[test]
fn binary_empty_and_header_only_inputs_fail_cleanly() {
    let garbage: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let e = import(&[file("blob.bin", &garbage)], &opts()).unwrap_err();
    assert!(
        matches!(e.code, ErrorCode::UnknownFormat | ErrorCode::Parse),
        "{e}"
    );
    let e = import(&[file("empty.csv", b"")], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!(e.file.as_deref(), Some("empty.csv"));
    let e = read_generic_csv("", "empty.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    let e = read_generic_csv(&format!("{STD_HEADER}\n"), "h.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::TooFewSamples);
    // A fake zip (magic bytes, then garbage) is a PARSE error, not a panic.
    let mut fake = b"PK\x03\x04".to_vec();
    fake.extend_from_slice(&garbage[..200]);
    let e = import(&[file("fake.zip", &fake)], &opts()).unwrap_err();
    assert!(
        matches!(e.code, ErrorCode::Parse | ErrorCode::UnknownFormat),
        "{e}"
    );
    let e = import(&[], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::InvalidOptions);
    // Every prefix of a valid file either imports or fails with an error (no panic).
    let s = sim(2.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    for cut in (0..text.len()).step_by(523) {
        let _ = read_generic_csv(&text[..cut], "p.csv", None);
    }
}

// ---------------------------------------------------------------- physics checks

#[test]
fn an_accelerometer_in_m_per_s2_labelled_g_is_converted_back() {
    // The header says g, the values are m/s²: × 9.80665 once too often, 96 at rest.
    let s = sim(8.0, 100.0, 1.0);
    let header = STD_HEADER.replace("_mps2", "_g");
    let text = csv_text(&s, &header, ",", [1.0; 4], true);
    let imp = read_generic_csv(&text, "g.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("so it is in m/s^2 labelled g (converted from g once too often): multiplied by 0.101972"),
        "{rep}"
    );
    assert_matches(&imp.recording, &s, 1e-6);
}

#[test]
fn one_corrupt_cell_is_an_error_at_its_line_not_a_unit_to_convert() {
    // A rad/s gyro with one cell of 60 at sample 400 (line 402: the header is line 1): the
    // whole gyro used to be taken for deg/s and divided by 57.3.
    let mut s = sim(8.0, 100.0, 1.0);
    s.gyr[400].y = 60.0;
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let e = read_generic_csv(&text, "g.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::ImplausibleUnits, "{e}");
    assert_eq!(
        (e.file.as_deref(), e.line, e.sample),
        (Some("g.csv"), Some(402), Some(400))
    );
    assert!(
        e.message.contains("reads 60 rad/s at sample 400") && e.message.contains("corrupt"),
        "{e}"
    );
    // The same with an accelerometer cell of 10⁶ (which passed, and put BROAD 05 82° off).
    let mut s = sim(8.0, 100.0, 1.0);
    s.acc[500].y = 1e6;
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let e = read_generic_csv(&text, "a.csv", None).unwrap_err();
    assert_eq!((e.line, e.sample), (Some(502), Some(500)), "{e}");
    assert!(
        e.message
            .contains("accelerometer's y axis reads 1000000 m/s^2"),
        "{e}"
    );
    // A gyro in deg/s labelled rad/s still converts (its turns exceed 50 on many samples).
    let s = sim(8.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0, 1.0, 180.0 / PI, 1.0], true);
    let imp = read_generic_csv(&text, "d.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
}

#[test]
fn auto_fix_g_dps_gauss() {
    let s = sim(12.0, 100.0, 1.0);
    // Units claimed SI in the header but the values are g, deg/s, Gauss.
    let text = csv_text(&s, STD_HEADER, ",", [1.0, 1.0 / G, 180.0 / PI, 0.01], true);
    let imp = read_generic_csv(&text, "u.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
    let rep = imp.report.join("\n");
    assert!(rep.contains("in g"), "{rep}");
    assert!(rep.contains("deg/s"), "{rep}");
    assert!(rep.contains("Gauss"), "{rep}");
    // Without auto-fix: IMPLAUSIBLE_UNITS.
    let o = ImportOptions {
        auto_fix: false,
        ..opts()
    };
    let e = import(&[file("u.csv", text.as_bytes())], &o).unwrap_err();
    assert_eq!(e.code, ErrorCode::ImplausibleUnits);
    // nT and milli-g.
    let text = csv_text(&s, STD_HEADER, ",", [1.0, 1000.0 / G, 1.0, 1000.0], true);
    let imp = read_generic_csv(&text, "u.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-6);
}

#[test]
fn a_gyro_in_rad_per_s_labelled_deg_per_s_is_found_though_it_never_turns_2_degrees() {
    // The header says deg/s; the values are rad/s: 57× too small once converted, so the gyro
    // never says the device turned, and the axes check's windows used to leave it out.
    let s = sim(24.0, 100.0, 1.0);
    let header = STD_HEADER.replace("radps", "dps");
    let text = csv_text(&s, &header, ",", [1.0; 4], true);
    let imp = read_generic_csv(&text, "lab.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("rad/s read as deg/s")
            && rep.contains("The gyroscope was corrected accordingly"),
        "{rep}"
    );
    assert_matches(&imp.recording, &s, 1e-6);
    // The same data labelled right: nothing found.
    let ok = read_generic_csv(
        &csv_text(&s, STD_HEADER, ",", [1.0; 4], true),
        "ok.csv",
        None,
    )
    .unwrap();
    assert!(
        !ok.report.join(" ").contains("disagreement"),
        "{:?}",
        ok.report
    );
}

#[test]
fn gyro_consistency_detects_slow_deg_per_s_and_swapped_axes() {
    // Slow motion in deg/s passed as rad/s: max 6.9 "rad/s", below the magnitude limits.
    let s = sim(24.0, 100.0, 0.12);
    let text = csv_text(&s, STD_HEADER, ",", [1.0, 1.0, 180.0 / PI, 1.0], true);
    let imp = read_generic_csv(&text, "slow.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(rep.contains("deg/s read as rad/s"), "{rep}");
    assert_matches(&imp.recording, &s, 1e-6);
    // The same without auto-fix: validation passes, the check reports it.
    let o = ImportOptions {
        auto_fix: false,
        ..opts()
    };
    let raw = import(&[file("slow.csv", text.as_bytes())], &o).unwrap();
    let msg = check_gyro_consistency(&raw.recording).expect("must detect the unit");
    assert!(msg.contains("deg/s read as rad/s"), "{msg}");
    // Consistent data: nothing to report.
    let good = read_generic_csv(
        &csv_text(&s, STD_HEADER, ",", [1.0; 4], true),
        "ok.csv",
        None,
    )
    .unwrap();
    assert_eq!(check_gyro_consistency(&good.recording), None);
    assert!(!good.report.join(" ").contains("disagreement"));
    // Gyro x and y columns swapped relative to the accelerometer.
    let s = sim(24.0, 100.0, 1.0);
    let swapped_header =
        "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_y_radps,gyr_x_radps,gyr_z_radps,mag_x_uT,mag_y_uT,mag_z_uT";
    let text = csv_text(&s, swapped_header, ",", [1.0; 4], true);
    // The header says y,x: read correctly, nothing to fix.
    let imp = read_generic_csv(&text, "sw.csv", None).unwrap();
    assert_eq!(check_gyro_consistency(&imp.recording), None);
    // Mislabelled (header says x,y but the data are y,x): detected and fixed.
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for l in lines.iter_mut().skip(1) {
        let mut c: Vec<&str> = l.split(',').collect();
        c.swap(4, 5);
        *l = c.join(",");
    }
    let imp = read_generic_csv(&lines.join("\n"), "sw.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(rep.contains("axes taken as (y, x, z)"), "{rep}");
    assert_matches(&imp.recording, &s, 1e-6);
}

// ---------------------------------------------------------------- Sensor Logger

const EPOCH_NS: i64 = 1_700_000_000_123_456_789;

/// A Sensor Logger CSV (`time,seconds_elapsed,z,y,x`) of one stream sampled from the
/// simulation with its own rate and start offset.
fn sl_csv(s: &Sim, v: &[DVec3], rate: f64, offset_s: f64, scale: f64) -> String {
    let mut out = String::from("time,seconds_elapsed,z,y,x\n");
    let dt_sim = s.t[1] - s.t[0];
    let mut k = 0usize;
    loop {
        let t = offset_s + k as f64 / rate;
        let j = (t / dt_sim).floor() as usize;
        if j + 1 >= s.t.len() {
            break;
        }
        let u = t / dt_sim - j as f64;
        let x = v[j].lerp(v[j + 1], u) * scale;
        let ns = EPOCH_NS + (t * 1e9).round() as i64;
        out.push_str(&format!("{ns},{t:.9},{},{},{}\n", x.z, x.y, x.x));
        k += 1;
    }
    out
}

fn metadata(platform: &str) -> String {
    format!(
        "version,device name,recording epoch time,recording time,recording timezone,platform,appVersion,device id,sensors,sampleRateMs\n3,Test Phone,1700000000123,2023-11-14_22-13-20,Europe/Berlin,{platform},1.31.2,abc123,\"Accelerometer|Gyroscope|Magnetometer\",10\n"
    )
}

fn zip_of(entries: &[(&str, &[u8])]) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let o = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, data) in entries {
        w.start_file(*name, o).unwrap();
        w.write_all(data).unwrap();
    }
    w.finish().unwrap().into_inner()
}

/// A spreadsheet is a zip too: said as what it is, with what to do, not as a zip whose parts
/// are no recording.
#[test]
fn a_spreadsheet_is_named_and_the_user_told_to_export_csv() {
    for (entries, what) in [
        (
            vec![
                ("[Content_Types].xml", &b"<Types/>"[..]),
                ("xl/workbook.xml", b"<workbook/>"),
                ("xl/worksheets/sheet1.xml", b"<worksheet/>"),
            ],
            "an Excel workbook (.xlsx)",
        ),
        (
            vec![
                (
                    "mimetype",
                    &b"application/vnd.oasis.opendocument.spreadsheet"[..],
                ),
                ("content.xml", b"<office:document-content/>"),
            ],
            "an OpenDocument spreadsheet (.ods)",
        ),
    ] {
        let bytes = zip_of(&entries);
        let e = import(&[file("Raw Data.xlsx", &bytes)], &opts()).unwrap_err();
        assert_eq!(e.code, ErrorCode::UnknownFormat);
        assert_eq!(e.file.as_deref(), Some("Raw Data.xlsx"));
        assert!(
            e.message.starts_with(&format!(
                "this is {what}, which is not read: export or save it as CSV"
            )),
            "{}",
            e.message
        );
    }
}

#[test]
fn sensor_logger_android_zip_prefers_raw_streams() {
    let s = sim(12.0, 400.0, 1.0);
    let lin: Vec<DVec3> = s
        .acc
        .iter()
        .map(|_| DVec3::new(0.01, -0.02, 0.03))
        .collect();
    let total = sl_csv(&s, &s.acc, 100.0, 0.002, 1.0);
    let linear = sl_csv(&s, &lin, 100.0, 0.002, 1.0);
    let gyr = sl_csv(&s, &s.gyr, 200.0, 0.004, 1.0);
    let mag = sl_csv(&s, &s.mag, 50.0, 0.0, 1.0);
    let meta = metadata("android");
    let z = zip_of(&[
        ("Accelerometer.csv", linear.as_bytes()),
        ("TotalAcceleration.csv", total.as_bytes()),
        ("GyroscopeUncalibrated.csv", gyr.as_bytes()),
        ("MagnetometerUncalibrated.csv", mag.as_bytes()),
        ("Metadata.csv", meta.as_bytes()),
        ("Annotation.csv", b"time,seconds_elapsed,text\n"),
    ]);
    let imp = import(&[file("rec.zip", &z)], &opts()).unwrap();
    assert_eq!(imp.format, Format::SensorLogger);
    assert_eq!(imp.platform.as_deref(), Some("android"));
    let rec = &imp.recording;
    // Resampled at the gyro rate (200 Hz), starting where all streams overlap, times relative.
    assert!((1.0 / rec.median_dt() - 200.0).abs() < 0.5);
    assert!(rec.t[0] >= 0.0 && rec.t[0] < 0.01, "{}", rec.t[0]);
    // Compare with the simulation at the same times (streams are linear interpolations).
    for k in (0..rec.len()).step_by(211) {
        let t = rec.t[k];
        let j = (t * 400.0).round() as usize;
        assert!(
            close(rec.acc[k], s.acc[j], 0.2),
            "acc at {t}: {} vs {}",
            rec.acc[k],
            s.acc[j]
        );
        assert!(close(rec.gyr[k], s.gyr[j], 0.05), "gyr at {t}");
        assert!(
            close(rec.mag.as_ref().unwrap()[k], s.mag[j], 1.5),
            "mag at {t}"
        );
    }
    // Files given loose and in another order give the same result.
    let names = [
        "Metadata.csv",
        "MagnetometerUncalibrated.csv",
        "TotalAcceleration.csv",
        "Accelerometer.csv",
        "GyroscopeUncalibrated.csv",
    ];
    let datas = [
        meta.as_bytes(),
        mag.as_bytes(),
        total.as_bytes(),
        linear.as_bytes(),
        gyr.as_bytes(),
    ];
    let loose: Vec<InputFile> = names.iter().zip(datas).map(|(n, d)| file(n, d)).collect();
    let a = import(&loose, &opts()).unwrap();
    let mut rev = loose.clone();
    rev.reverse();
    let b = import(&rev, &opts()).unwrap();
    assert_eq!(a.recording, b.recording);
    assert_eq!(a.recording, imp.recording);
    // A repeated row (phone exports have them) is dropped and reported, with its line; the
    // recording is the same. It stopped the import with a sample index and no file.
    let gyro_at = names
        .iter()
        .position(|n| *n == "GyroscopeUncalibrated.csv")
        .expect("the gyro file");
    let dup_line = 501; // a data line of the gyro file (line 1 is the header)
    let mut gyr_lines: Vec<&str> = gyr.lines().collect();
    gyr_lines.insert(dup_line, gyr_lines[dup_line - 1]);
    let gyr_dup = gyr_lines.join("\n") + "\n";
    let mut with_dup_datas = datas;
    with_dup_datas[gyro_at] = gyr_dup.as_bytes();
    let with_dup: Vec<InputFile> = names
        .iter()
        .zip(with_dup_datas)
        .map(|(n, d)| file(n, d))
        .collect();
    let c = import(&with_dup, &opts()).unwrap();
    assert_eq!(c.recording, imp.recording);
    let said = c
        .report
        .iter()
        .find(|r| r.contains("repeated row"))
        .expect("reported");
    assert!(
        said.starts_with("GyroscopeUncalibrated.csv: 1 repeated row(s)")
            && said.contains(&format!("line {}", dup_line + 1)),
        "{said}"
    );
    // The same time stamp with other values, or one going back: an error naming the file and line.
    let mut bad_lines = gyr_lines.clone();
    let mut cells: Vec<String> = bad_lines[dup_line].split(',').map(String::from).collect();
    let last = cells.len() - 1;
    cells[last] = format!("{}", cells[last].parse::<f64>().unwrap() + 1.0);
    let other = cells.join(",");
    bad_lines[dup_line] = &other;
    let gyr_bad = bad_lines.join("\n") + "\n";
    let mut with_bad_datas = datas;
    with_bad_datas[gyro_at] = gyr_bad.as_bytes();
    let with_bad: Vec<InputFile> = names
        .iter()
        .zip(with_bad_datas)
        .map(|(n, d)| file(n, d))
        .collect();
    let e = import(&with_bad, &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonMonotonicTime, "{e}");
    assert_eq!(e.file.as_deref(), Some("GyroscopeUncalibrated.csv"), "{e}");
    assert_eq!(e.line, Some(dup_line + 1), "{e}");
}

#[test]
fn sensor_logger_ios_sign_and_g() {
    let s = sim(12.0, 400.0, 1.0);
    // iOS: uncalibrated accelerometer in g with the opposite sign; calibrated gyro fallback.
    let acc = sl_csv(&s, &s.acc, 100.0, 0.0, -1.0 / G);
    let gyr = sl_csv(&s, &s.gyr, 100.0, 0.0, 1.0);
    let meta = metadata("ios");
    let imp = import(
        &[
            file("AccelerometerUncalibrated.csv", acc.as_bytes()),
            file("Gyroscope.csv", gyr.as_bytes()),
            file("Metadata.csv", meta.as_bytes()),
        ],
        &opts(),
    )
    .unwrap();
    assert_eq!(imp.platform.as_deref(), Some("ios"));
    assert!(imp.recording.mag.is_none());
    let rep = imp.report.join("\n");
    assert!(rep.contains("negated"), "{rep}");
    assert!(rep.contains("in g"), "{rep}");
    assert!(rep.contains("Gyroscope.csv"), "{rep}");
    for k in (0..imp.recording.len()).step_by(101) {
        let j = (imp.recording.t[k] * 400.0).round() as usize;
        assert!(close(imp.recording.acc[k], s.acc[j], 0.2));
    }
}

#[test]
fn sensor_logger_android_accelerometer_only_is_a_clear_error() {
    let s = sim(12.0, 400.0, 1.0);
    // Gravity removed: small linear acceleration only.
    let lin: Vec<DVec3> = s.gyr.iter().map(|w| *w * 0.05).collect();
    let acc = sl_csv(&s, &lin, 100.0, 0.0, 1.0);
    let gyr = sl_csv(&s, &s.gyr, 100.0, 0.0, 1.0);
    let meta = metadata("android");
    let z = zip_of(&[
        ("Accelerometer.csv", acc.as_bytes()),
        ("Gyroscope.csv", gyr.as_bytes()),
        ("Metadata.csv", meta.as_bytes()),
    ]);
    let e = import(&[file("a.zip", &z)], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::ImplausibleUnits);
    assert!(e.message.contains("gravity removed"), "{e}");
    assert!(e.message.contains("TotalAcceleration.csv"), "{e}");
    assert!(e.message.contains("Accelerometer.csv"), "{e}");
}

// ---------------------------------------------------------------- phyphox

fn phyphox_csv(s: &Sim, header: [&str; 3], v: &[DVec3], step: usize, t0: f64) -> String {
    let mut out = format!(
        "\"Time (s)\",\"{}\",\"{}\",\"{}\"\n",
        header[0], header[1], header[2]
    );
    for k in (0..s.t.len()).step_by(step) {
        out.push_str(&format!(
            "{:.9E},{:.9E},{:.9E},{:.9E}\n",
            s.t[k] + t0,
            v[k].x,
            v[k].y,
            v[k].z
        ));
    }
    out
}

#[test]
fn phyphox_zip_and_linear_acceleration_rejected() {
    let s = sim(12.0, 200.0, 1.0);
    let acc = phyphox_csv(
        &s,
        [
            "Acceleration x (m/s^2)",
            "Acceleration y (m/s^2)",
            "Acceleration z (m/s^2)",
        ],
        &s.acc,
        1,
        0.0,
    );
    let gyr = phyphox_csv(
        &s,
        [
            "Gyroscope x (rad/s)",
            "Gyroscope y (rad/s)",
            "Gyroscope z (rad/s)",
        ],
        &s.gyr,
        2,
        0.0,
    );
    let mag = phyphox_csv(
        &s,
        [
            "Magnetic field x (µT)",
            "Magnetic field y (µT)",
            "Magnetic field z (µT)",
        ],
        &s.mag,
        4,
        0.0,
    );
    let device =
        "\"property\",\"value\"\n\"deviceModel\",\"Pixel 7\"\n\"deviceBaseOS\",\"Android 14\"\n";
    let z = zip_of(&[
        ("Accelerometer.csv", acc.as_bytes()),
        ("Gyroscope.csv", gyr.as_bytes()),
        ("Magnetometer.csv", mag.as_bytes()),
        ("meta/device.csv", device.as_bytes()),
        (
            "meta/time.csv",
            b"\"event\",\"experiment time\"\n\"START\",0.0\n",
        ),
    ]);
    let imp = import(&[file("phyphox.zip", &z)], &opts()).unwrap();
    assert_eq!(imp.format, Format::Phyphox);
    assert_eq!(imp.platform.as_deref(), Some("android"));
    let rec = &imp.recording;
    assert!((1.0 / rec.median_dt() - 100.0).abs() < 0.5, "gyro rate");
    for k in (0..rec.len()).step_by(53) {
        let j = (rec.t[k] * 200.0).round() as usize;
        assert!(close(rec.gyr[k], s.gyr[j], 1e-6), "gyr at {}", rec.t[k]);
        assert!(close(rec.acc[k], s.acc[j], 1e-6), "acc at {}", rec.acc[k]);
        assert!(close(rec.mag.as_ref().unwrap()[k], s.mag[j], 2.0));
    }
    // One file holding all sensors on one time base: no resampling.
    let mut all = String::from("\"Time (s)\",\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\",\"Gyroscope x (rad/s)\",\"Gyroscope y (rad/s)\",\"Gyroscope z (rad/s)\"\n");
    for k in 0..s.t.len() {
        let (a, g) = (s.acc[k], s.gyr[k]);
        all.push_str(&format!(
            "{:.9E},{:.9E},{:.9E},{:.9E},{:.9E},{:.9E},{:.9E}\n",
            s.t[k], a.x, a.y, a.z, g.x, g.y, g.z
        ));
    }
    let imp = import(&[file("Raw Data.csv", all.as_bytes())], &opts()).unwrap();
    assert_eq!(imp.format, Format::Phyphox);
    assert_matches(&imp.recording, &s, 1e-6);
    // Only "Linear Acceleration": rejected with the reason.
    let lin = phyphox_csv(
        &s,
        [
            "Linear Acceleration x (m/s^2)",
            "Linear Acceleration y (m/s^2)",
            "Linear Acceleration z (m/s^2)",
        ],
        &s.gyr,
        1,
        0.0,
    );
    let e = import(
        &[
            file("Linear Accelerometer.csv", lin.as_bytes()),
            file("Gyroscope.csv", gyr.as_bytes()),
        ],
        &opts(),
    )
    .unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert!(e.message.contains("gravity removed"), "{e}");
}

/// The header of phyphox's combined export of the three sensors.
const PHYPHOX_COMBINED_HEADER: [&str; 12] = [
    "Time (s)",
    "Acceleration x (m/s^2)",
    "Acceleration y (m/s^2)",
    "Acceleration z (m/s^2)",
    "Time (s)",
    "Gyroscope x (rad/s)",
    "Gyroscope y (rad/s)",
    "Gyroscope z (rad/s)",
    "Time (s)",
    "Magnetic field x (µT)",
    "Magnetic field y (µT)",
    "Magnetic field z (µT)",
];

/// A sensor's rows for [`phyphox_combined`]: every `step`-th sample of `v`, with its time.
fn phyphox_rows(s: &Sim, v: &[DVec3], step: usize) -> Vec<[String; 4]> {
    (0..s.t.len())
        .step_by(step)
        .map(|k| [s.t[k], v[k].x, v[k].y, v[k].z].map(|x| format!("{x:.9E}")))
        .collect()
}

/// phyphox's combined export ("Raw Data.csv"): each sensor's "Time (s)" and x, y, z columns
/// side by side, each column as long as its sensor's samples, the shorter ones padded with
/// empty cells to the longest. `rows[g]` are sensor g's rows (time and three values, as text).
fn phyphox_combined(header: &[&str; 12], rows: &[Vec<[String; 4]>; 3], sep: &str) -> String {
    let quoted: Vec<String> = header.iter().map(|h| format!("\"{h}\"")).collect();
    let mut out = quoted.join(sep) + "\n";
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    for r in 0..n {
        let cells: Vec<String> = rows
            .iter()
            .flat_map(|g| g.get(r).cloned().unwrap_or_default())
            .collect();
        out.push_str(&cells.join(sep));
        out.push('\n');
    }
    out
}

#[test]
fn phyphox_combined_table_padded_reads_as_the_separate_files() {
    let s = sim(12.0, 200.0, 1.0);
    let header = PHYPHOX_COMBINED_HEADER;
    // the accelerometer at 200 Hz, the gyroscope at 100 Hz (padded from half the table on),
    // the magnetometer at 50 Hz
    let rows = |v: &[DVec3], step: usize| phyphox_rows(&s, v, step);
    let mut parts = [rows(&s.acc, 1), rows(&s.gyr, 2), rows(&s.mag, 4)];
    let combined = phyphox_combined(&header, &parts, ",");
    // the same samples exported as separate files
    let separate: Vec<String> = (0..3)
        .map(|g| {
            let mut t = header[4 * g..4 * g + 4]
                .iter()
                .map(|h| format!("\"{h}\""))
                .collect::<Vec<_>>()
                .join(",")
                + "\n";
            for r in &parts[g] {
                t.push_str(&r.join(","));
                t.push('\n');
            }
            t
        })
        .collect();
    let sep_files = [
        file("Accelerometer.csv", separate[0].as_bytes()),
        file("Gyroscope.csv", separate[1].as_bytes()),
        file("Magnetometer.csv", separate[2].as_bytes()),
    ];
    let want = import(&sep_files, &opts()).unwrap();
    let drop = ImportOptions {
        drop_incomplete_rows: true,
        ..opts()
    };
    // Semicolons and decimal commas ("CSV (Semicolon, decimal comma)") read the same.
    let semicolon = phyphox_combined(
        &header,
        &parts.clone().map(|g| {
            g.into_iter()
                .map(|r| r.map(|c| c.replace('.', ",")))
                .collect()
        }),
        ";",
    );
    for (text, o) in [
        (&combined, opts()),
        (&combined, drop.clone()),
        (&semicolon, opts()),
    ] {
        let imp = import(&[file("Raw Data.csv", text.as_bytes())], &o).unwrap();
        assert_eq!(imp.format, Format::Phyphox);
        let (a, b) = (&imp.recording, &want.recording);
        assert_eq!(a.len(), b.len());
        assert_eq!(a.t, b.t);
        assert_eq!(a.acc, b.acc);
        assert_eq!(a.gyr, b.gyr);
        assert_eq!(a.mag, b.mag);
        // No sample is lost, and the report does not say one was.
        assert!(
            !imp.report.iter().any(|l| l.contains("dropped")),
            "{:?}",
            imp.report
        );
        let pad = |sensor: &str, n: usize, last: usize| {
            let want = format!("Raw Data.csv: the {sensor} ('Time (s)' in column");
            let line = imp
                .report
                .iter()
                .find(|l| l.starts_with(&want))
                .unwrap_or_else(|| panic!("no padding line for the {sensor}: {:?}", imp.report));
            assert!(
                line.contains(&format!("has {n} sample(s), to line {last};")),
                "{line}"
            );
        };
        pad("gyroscope", 1200, 1201);
        pad("magnetometer", 600, 601);
        assert!(
            !imp.report
                .iter()
                .any(|l| l.contains("the accelerometer ('Time")),
            "the longest column is not padded: {:?}",
            imp.report
        );
    }
    // A row where the gyroscope is only partly empty stays an error at its cell (and is
    // dropped, and said so, with drop_incomplete_rows).
    parts[1][500][2] = String::new();
    let partly = phyphox_combined(&header, &parts, ",");
    let e = import(&[file("Raw Data.csv", partly.as_bytes())], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!((e.line, e.column), (Some(502), Some(7)), "{e}");
    let imp = import(&[file("Raw Data.csv", partly.as_bytes())], &drop).unwrap();
    assert!(
        imp.report
            .iter()
            .any(|l| l.contains("1 incomplete row(s)") && l.contains("line 502")),
        "{:?}",
        imp.report
    );
    // A sensor's four cells empty with filled rows after them: a hole in its column, not
    // the padding at its end.
    parts[1][500][2] = parts[1][501][2].clone();
    parts[1][500] = Default::default();
    let hole = phyphox_combined(&header, &parts, ",");
    let e = import(&[file("Raw Data.csv", hole.as_bytes())], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!((e.line, e.column), (Some(502), Some(5)), "{e}");
    assert!(e.message.contains("filled again on line 503"), "{e}");
    let imp = import(&[file("Raw Data.csv", hole.as_bytes())], &drop).unwrap();
    assert_eq!(imp.format, Format::Phyphox);
    assert!(
        imp.report
            .iter()
            .any(|l| l.contains("1 incomplete row(s)") && l.contains("line 502")),
        "{:?}",
        imp.report
    );
}

#[test]
fn a_table_with_a_time_column_per_sensor_has_no_mapping_of_one_time_column() {
    let s = sim(6.0, 200.0, 1.0);
    let rows = |v: &[DVec3], step: usize| phyphox_rows(&s, v, step);
    let parts = [rows(&s.acc, 1), rows(&s.gyr, 2), rows(&s.mag, 4)];
    let header = PHYPHOX_COMBINED_HEADER;
    let combined = phyphox_combined(&header, &parts, ",");
    let raw = file("Raw Data.csv", combined.as_bytes());
    // `columns` (inspect_csv) does not offer a template with the accelerometer's time for
    // every sensor: it says the table is read as phyphox and needs no mapping.
    let e = inspect_csv(&raw).unwrap_err();
    assert_eq!(e.code, ErrorCode::UnknownFormat, "{e}");
    assert!(e.message.contains("read as phyphox"), "{e}");
    assert!(e.message.contains("no column mapping is needed"), "{e}");
    assert!(
        e.message.contains(
            "'Time (s)' (column 1) for the accelerometer, 'Time (s)' (column 5) for the gyroscope, 'Time (s)' (column 9) for the magnetometer"
        ),
        "{e}"
    );
    // The template it used to write (one `t`, the accelerometer's, for every sensor), with
    // drop_incomplete_rows: refused, naming the time columns (it read the gyroscope at the
    // accelerometer's times and dropped the magnetometer).
    let by_index = |i: usize| Some(ColumnRef::Index(i));
    let template = ColumnMapping {
        t: by_index(0),
        acc_x: by_index(1),
        acc_y: by_index(2),
        acc_z: by_index(3),
        gyr_x: by_index(5),
        gyr_y: by_index(6),
        gyr_z: by_index(7),
        mag_x: by_index(9),
        mag_y: by_index(10),
        mag_z: by_index(11),
        ..Default::default()
    };
    for mapping in [Some(template), None] {
        let o = ImportOptions {
            format: Some(Format::GenericCsv),
            mapping,
            drop_incomplete_rows: true,
            ..opts()
        };
        let e = import(&[raw], &o).unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidOptions, "{e}");
        assert!(
            e.message
                .contains("'Time (s)' (column 5) for the gyroscope"),
            "{e}"
        );
        assert!(e.message.contains("with format phyphox"), "{e}");
    }
    assert_eq!(import(&[raw], &opts()).unwrap().format, Format::Phyphox);
    // Any table so made: the generic reader refuses it, inspect_csv too (no mapping can help).
    let generic = combined
        .replacen(
            &header.map(|h| format!("\"{h}\"")).join(","),
            "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,time_s,gyr_x_radps,gyr_y_radps,gyr_z_radps,time_s,mag_x_uT,mag_y_uT,mag_z_uT",
            1,
        );
    let g = file("per_sensor.csv", generic.as_bytes());
    let e = import(&[g], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::UnknownFormat, "{e}");
    assert!(
        e.message.contains("split it into one table per sensor"),
        "{e}"
    );
    let e = inspect_csv(&g).unwrap_err();
    assert_eq!(e.code, ErrorCode::UnknownFormat, "{e}");
    assert!(e.message.contains("cannot describe it"), "{e}");
    // Two time columns before all the sensors (Sensor Logger's `time,seconds_elapsed`) are
    // one time base: read and inspected as before.
    let mut two = String::from("time,seconds_elapsed,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
    for k in 0..s.t.len() {
        let (a, w) = (s.acc[k], s.gyr[k]);
        two.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            s.t[k], s.t[k], a.x, a.y, a.z, w.x, w.y, w.z
        ));
    }
    let t2 = file("two.csv", two.as_bytes());
    assert_eq!(import(&[t2], &opts()).unwrap().recording.len(), s.t.len());
    assert_eq!(
        inspect_csv(&t2).unwrap().detected.t,
        Some(ColumnRef::Index(0))
    );
}

// ---------------------------------------------------------------- JSON

#[test]
fn json_arrays_axis_objects_streams_and_errors() {
    let s = sim(8.0, 100.0, 1.0);
    let v3 =
        |v: &[DVec3], k: f64| -> Vec<[f64; 3]> { v.iter().map(|x| (*x * k).to_array()).collect() };
    let doc = serde_json::json!({
        "t": s.t, "acc": v3(&s.acc, 1.0), "gyr": v3(&s.gyr, 180.0 / PI), "gyr_unit": "dps",
        "mag": { "x": s.mag.iter().map(|m| m.x).collect::<Vec<_>>(), "y": s.mag.iter().map(|m| m.y).collect::<Vec<_>>(), "z": s.mag.iter().map(|m| m.z).collect::<Vec<_>>() },
    });
    let text = doc.to_string();
    let imp = import(&[file("r.json", text.as_bytes())], &opts()).unwrap();
    assert_eq!(imp.format, Format::Json);
    assert_matches(&imp.recording, &s, 1e-9);
    // A serialised Recording is accepted as is.
    let again = serde_json::to_string(&imp.recording).unwrap();
    let imp2 = import(&[file("rec.json", again.as_bytes())], &opts()).unwrap();
    assert_eq!(imp2.recording.acc, imp.recording.acc);
    assert!(again.contains("\"warnings\""));
    assert!(
        !imp2.report.iter().any(|l| l.contains("not used")),
        "{:?}",
        imp2.report
    );
    // Streams with their own times.
    let stream = |v: &[DVec3], step: usize| {
        let idx: Vec<usize> = (0..s.t.len()).step_by(step).collect();
        serde_json::json!({
            "t": idx.iter().map(|&i| s.t[i] * 1e3).collect::<Vec<_>>(),
            "x": idx.iter().map(|&i| v[i].x).collect::<Vec<_>>(),
            "y": idx.iter().map(|&i| v[i].y).collect::<Vec<_>>(),
            "z": idx.iter().map(|&i| v[i].z).collect::<Vec<_>>(),
        })
    };
    let doc = serde_json::json!({ "time_unit": "ms", "acc": stream(&s.acc, 1), "gyr": stream(&s.gyr, 2) });
    let imp = import(&[file("s.json", doc.to_string().as_bytes())], &opts()).unwrap();
    assert!(imp.recording.mag.is_none());
    assert!(
        !imp.report.iter().any(|l| l.contains("not used")),
        "{:?}",
        imp.report
    );
    // A key the reader does not know is named in the report (a misnamed magnetometer would
    // otherwise be a silent 6-DoF recording).
    let doc = serde_json::json!({ "time_unit": "ms", "acc": stream(&s.acc, 1), "gyr": stream(&s.gyr, 2), "compass": stream(&s.mag, 2), "device": "Pixel" });
    let imp = import(&[file("c.json", doc.to_string().as_bytes())], &opts()).unwrap();
    assert!(imp.recording.mag.is_none());
    assert!(
        imp.report.iter().any(|l| l.starts_with(
            "c.json: not used: \"compass\", \"device\" (the sensors are read from acc/"
        )),
        "{:?}",
        imp.report
    );
    assert!((1.0 / imp.recording.median_dt() - 50.0).abs() < 0.1);
    // Our own calibration file dropped where a recording goes says what it is.
    let zeros = vec![0.0; 42];
    let cal = serde_json::json!({ "version": 1, "model": { "x": zeros }, "parameters": [], "gravity": 9.81 });
    let e = import(
        &[file("walk.calibration.json", cal.to_string().as_bytes())],
        &opts(),
    )
    .unwrap_err();
    assert_eq!(e.code, ErrorCode::UnknownFormat);
    assert!(e.message.starts_with("this is a calibration"), "{e}");
    // Errors: syntax (with line/column), missing field, null value (with sample).
    let e = import(&[file("bad.json", b"{\n \"t\": [0, 0.01,\n ]\n}")], &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!(e.line, Some(3), "{e}");
    let e = import(
        &[file(
            "bad.json",
            br#"{"t":[0,0.01],"acc":[[0,0,9.8],[0,0,9.8]]}"#,
        )],
        &opts(),
    )
    .unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert!(e.message.contains("gyr"), "{e}");
    // it says what a recording looks like and what this object has
    assert!(
        e.message.contains("(or gyro/gyroscope)")
            && e.message.contains("a recording is {\"t\"")
            && e.message.contains("this object has \"acc\", \"t\""),
        "{e}"
    );
    let e = import(
        &[file(
            "bad.json",
            br#"{"t":[0,0.01],"acc":[[0,0,9.8],[0,null,9.8]],"gyr":[[0,0,0],[0,0,0]]}"#,
        )],
        &opts(),
    )
    .unwrap_err();
    assert_eq!(e.code, ErrorCode::NonFinite);
    assert!(e.message.contains("acc[1]"), "{e}");
}

// ---------------------------------------------------------------- formats, exports

#[test]
fn format_names_and_forced_format() {
    for f in [
        Format::GenericCsv,
        Format::SensorLogger,
        Format::Phyphox,
        Format::Json,
    ] {
        assert_eq!(Format::from_name(f.name()).unwrap(), f);
        assert_eq!(
            serde_json::to_string(&f).unwrap(),
            format!("\"{}\"", f.name())
        );
    }
    assert_eq!(Format::from_name("CSV").unwrap(), Format::GenericCsv);
    assert_eq!(
        Format::from_name("xml").unwrap_err().code,
        ErrorCode::InvalidOptions
    );
    let o: ImportOptions = serde_json::from_str(r#"{"format":"json"}"#).unwrap();
    assert!(o.auto_fix, "auto_fix defaults to true");
    // Forcing JSON on a CSV is a parse error, not a silent success.
    let s = sim(2.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let e = import(&[file("r.csv", text.as_bytes())], &o).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
}

/// Calibrated signals are written with fixed decimals: read back within half a unit of the last
/// decimal, at well under the size of the exact form (17 digits per computed value).
#[test]
fn calibrated_export_is_compact_and_reads_back_within_its_decimals() {
    let s = sim(5.0, 100.0, 1.0);
    // computed values, as a calibration's corrected signals are
    let rec = Recording::new(
        s.t.clone(),
        s.acc
            .iter()
            .map(|a| *a * 1.0123456789 + DVec3::splat(0.0123456789))
            .collect(),
        s.gyr.iter().map(|w| *w * 0.987654321).collect(),
        Some(s.mag.iter().map(|m| *m * 1.01010101).collect()),
    )
    .unwrap();
    let compact = to_calibrated_csv(&rec);
    let exact = to_generic_csv(&rec);
    assert_eq!(
        compact.lines().next(),
        exact.lines().next(),
        "the same header"
    );
    assert!(
        compact.len() * 10 < exact.len() * 7,
        "{} vs {} bytes",
        compact.len(),
        exact.len()
    );
    let back = read_generic_csv(&compact, "c.csv", None).unwrap().recording;
    assert_eq!(back.t, rec.t, "time stamps exact");
    for k in 0..rec.len() {
        assert!((back.acc[k] - rec.acc[k]).abs().max_element() <= 0.5e-6 + 1e-12);
        assert!((back.gyr[k] - rec.gyr[k]).abs().max_element() <= 0.5e-8 + 1e-14);
        let (bm, rm) = (back.mag.as_ref().unwrap()[k], rec.mag.as_ref().unwrap()[k]);
        assert!((bm - rm).abs().max_element() <= 0.5e-4 + 1e-10);
    }
}

#[test]
fn export_round_trip_and_trajectory() {
    let s = sim(8.0, 100.0, 1.0);
    for with_mag in [true, false] {
        let text = csv_text(
            &s,
            if with_mag {
                STD_HEADER
            } else {
                &STD_HEADER[..STD_HEADER.len() - 27]
            },
            ",",
            [1.0; 4],
            with_mag,
        );
        let rec = read_generic_csv(&text, "r.csv", None).unwrap().recording;
        let out = to_generic_csv(&rec);
        let header = out.lines().next().unwrap();
        assert_eq!(
            header,
            if with_mag {
                STD_HEADER
            } else {
                "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps"
            }
        );
        assert_eq!(out.lines().count(), rec.len() + 1);
        let back = read_generic_csv(&out, "out.csv", None).unwrap().recording;
        assert_eq!(back.t, rec.t);
        assert_eq!(back.acc, rec.acc);
        assert_eq!(back.gyr, rec.gyr);
        assert_eq!(back.mag, rec.mag);
    }
    // A small trajectory: a 2 m square walked east then north, rest at the ends.
    let n = 401;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let p: Vec<DVec3> = (0..n)
        .map(|i| {
            let u = i as f64 / 100.0;
            if u < 2.0 {
                DVec3::new(u, 0.0, 0.0)
            } else {
                DVec3::new(2.0, u - 2.0, 0.0)
            }
        })
        .collect();
    let nav = Navigation {
        t: t.clone(),
        q: vec![DQuat::IDENTITY; n],
        v: vec![DVec3::ZERO; n],
        p,
        rest: (0..n).map(|i| !(20..380).contains(&i)).collect(),
        mag_weight: vec![1.0; n],
        heading: imu_selfcal::calibration::Heading::Relative,
        heading_reference: None,
    };
    let csv = trajectory_csv(&nav);
    assert_eq!(
        csv.lines().next().unwrap(),
        "t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,vel_x_mps,vel_y_mps,vel_z_mps,rest,mag_weight"
    );
    assert_eq!(csv.lines().count(), n + 1);
    assert!(csv.lines().nth(1).unwrap().ends_with(",1,1.0000"));
    let gj: serde_json::Value =
        serde_json::from_str(&trajectory_geojson(&nav, None).unwrap()).unwrap();
    assert_eq!(gj["type"], "FeatureCollection");
    let feats = gj["features"].as_array().unwrap();
    assert_eq!(feats[0]["geometry"]["type"], "LineString");
    assert_eq!(
        feats[0]["geometry"]["coordinates"]
            .as_array()
            .unwrap()
            .len(),
        n
    );
    assert_eq!(feats[0]["properties"]["origin_arbitrary"], true);
    assert_eq!(feats.len(), 3, "line + two rest points");
    assert_eq!(feats[1]["geometry"]["type"], "Point");
    // With an origin and a 90° heading, local +x (east before rotation) points north.
    let o = GeoOrigin {
        lat_deg: 52.5,
        lon_deg: 13.4,
        heading_deg: 90.0,
    };
    let gj: serde_json::Value =
        serde_json::from_str(&trajectory_geojson(&nav, Some(&o)).unwrap()).unwrap();
    let c = gj["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    let end_x = &c[200]; // p = (2, 0): 2 m north of the origin
    let dlat_m = (end_x[1].as_f64().unwrap() - 52.5).to_radians() * 6_365_000.0;
    assert!((dlat_m - 2.0).abs() < 0.02, "{dlat_m}");
    assert!((end_x[0].as_f64().unwrap() - 13.4).abs() < 1e-8);
    assert_eq!(gj["features"][0]["properties"]["origin_arbitrary"], false);
    let bad = GeoOrigin { lat_deg: 95.0, ..o };
    assert_eq!(
        trajectory_geojson(&nav, Some(&bad)).unwrap_err().code,
        ErrorCode::InvalidOptions
    );
    // An absolute heading's local y axis is magnetic north, which a declination of +10° (east)
    // puts 10° clockwise of true north: heading_deg = −10 lays the path's leg along local +y
    // on that bearing.
    let decl = 10.0f64;
    let o = GeoOrigin {
        heading_deg: -decl,
        ..o
    };
    let gj: serde_json::Value =
        serde_json::from_str(&trajectory_geojson(&nav, Some(&o)).unwrap()).unwrap();
    let c = gj["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    let (a, b) = (&c[200], &c[n - 1]); // local (2, 0) → (2, y): a leg along +y
    let (e2, phi) = (6.694_379_990_14e-3f64, 52.5f64.to_radians());
    let s2 = 1.0 - e2 * phi.sin().powi(2);
    let (m_rad, n_rad) = (
        6_378_137.0 * (1.0 - e2) / s2.powf(1.5),
        6_378_137.0 / s2.sqrt(),
    );
    let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap();
    let de = (f(b, 0) - f(a, 0)).to_radians() * n_rad * phi.cos();
    let dn = (f(b, 1) - f(a, 1)).to_radians() * m_rad;
    let bearing = de.atan2(dn).to_degrees(); // clockwise from true north
    assert!((bearing - decl).abs() < 0.01, "bearing {bearing}°");
}

// ---------------------------------------------------------------- messy real-world files

/// The data lines of a CSV text as cells (header excluded), and back.
fn cells_of(text: &str) -> (String, Vec<Vec<String>>) {
    let mut it = text.lines();
    let header = it.next().unwrap_or_default().to_string();
    let rows = it
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn text_of(header: &str, rows: &[Vec<String>]) -> String {
    let mut out = format!("{header}\n");
    for r in rows {
        out.push_str(&r.join(","));
        out.push('\n');
    }
    out
}

#[test]
fn a_single_table_timed_by_seconds_elapsed_is_generic_not_sensor_logger() {
    let s = sim(8.0, 100.0, 1.0);
    for header in [
        "seconds_elapsed,ax,ay,az,wx,wy,wz,bx,by,bz",
        "seconds_elapsed,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,mag_x,mag_y,mag_z",
    ] {
        let text = csv_text(&s, header, ",", [1.0; 4], true);
        let imp = import(&[file("names.csv", text.as_bytes())], &opts()).unwrap();
        assert_eq!(imp.format, Format::GenericCsv, "{header}");
        assert_matches(&imp.recording, &s, 1e-8);
    }
    // A Sensor Logger file (its name and its `time,seconds_elapsed,z,y,x`) still is one: this
    // one alone lacks the accelerometer, which the Sensor Logger reader says.
    let gyr = sl_csv(&s, &s.gyr, 100.0, 0.0, 1.0);
    let e = import(
        &[file("GyroscopeUncalibrated.csv", gyr.as_bytes())],
        &opts(),
    )
    .unwrap_err();
    assert!(e.message.contains("Sensor Logger"), "{e}");
}

#[test]
fn bias_columns_are_never_the_signal_and_uncalibrated_is_preferred() {
    let s = sim(8.0, 100.0, 1.0);
    // gyro_bias_x/y/z come first and are constant.
    let base = csv_text(&s, STD_HEADER, ",", [1.0; 4], false);
    let (_, rows) = cells_of(&base);
    let with = |header: &str, extra: [&str; 3], before: bool| -> String {
        let rows: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let mut c = r[..4].to_vec();
                let ex: Vec<String> = extra.iter().map(|x| x.to_string()).collect();
                if before {
                    c.extend(ex);
                    c.extend(r[4..7].iter().cloned());
                } else {
                    c.extend(r[4..7].iter().cloned());
                    c.extend(ex);
                }
                c
            })
            .collect();
        text_of(header, &rows)
    };
    let text = with(
        "time,acc_x,acc_y,acc_z,gyro_bias_x,gyro_bias_y,gyro_bias_z,gyro_x,gyro_y,gyro_z",
        ["0.001", "0.002", "0.003"],
        true,
    );
    let imp = read_generic_csv(&text, "bias_first.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-8);
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("gyro_bias_x, gyro_bias_y, gyro_bias_z not used as the gyroscope"),
        "{rep}"
    );
    // The column chooser's detection agrees.
    let layout = inspect_csv(&file("bias_first.csv", text.as_bytes())).unwrap();
    assert_eq!(layout.detected.gyr_x, Some(ColumnRef::Index(7)));
    // A device-calibrated `gyro_x` (here all zero) before the uncalibrated one: the
    // uncalibrated columns are used, and the report says which were ignored.
    let (_, rows2) = cells_of(&base);
    let rows2: Vec<Vec<String>> = rows2
        .iter()
        .map(|r| {
            let mut c = r[..4].to_vec();
            c.extend(["0", "0", "0"].map(String::from));
            c.extend(r[4..7].iter().cloned());
            c
        })
        .collect();
    let text = text_of(
        "time,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,gyro_uncal_x,gyro_uncal_y,gyro_uncal_z",
        &rows2,
    );
    let imp = read_generic_csv(&text, "uncal.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-8);
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("using the uncalibrated columns gyro_uncal_x, gyro_uncal_y, gyro_uncal_z; ignored the unqualified columns gyro_x, gyro_y, gyro_z"),
        "{rep}"
    );
    // After the signal columns, as well.
    let text = with(
        "time,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,gyro_offset_x,gyro_offset_y,gyro_offset_z",
        ["0.1", "0.2", "0.3"],
        false,
    );
    let imp = read_generic_csv(&text, "bias_after.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-8);
}

#[test]
fn a_sparse_magnetometer_is_interpolated_and_an_empty_one_gives_6dof() {
    let s = sim(8.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    // Filled on every 10th row only (from row 3), as exports of slower sensors look.
    let sparse: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.clone();
            if i % 10 != 3 {
                for x in &mut c[7..10] {
                    x.clear();
                }
            }
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &sparse), "sparse.csv", None).unwrap();
    let rec = &imp.recording;
    let mag = rec.mag.as_ref().expect("the magnetometer is kept");
    assert_eq!(rec.len(), s.t.len());
    // Exact on its own rows, linear in time between them, held before the first.
    assert!(close(mag[13], s.mag[13], 1e-8));
    let lin = s.mag[13].lerp(s.mag[23], 0.4);
    assert!(close(mag[17], lin, 1e-8), "{} vs {lin}", mag[17]);
    assert!(close(mag[0], s.mag[3], 1e-8));
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("is filled on 80 of 800 rows (every 10 rows"),
        "{rep}"
    );
    // Every magnetometer cell empty: a 6-DoF recording, said in the report.
    let empty: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let mut c = r.clone();
            for x in &mut c[7..10] {
                x.clear();
            }
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &empty), "nomag.csv", None).unwrap();
    assert!(!imp.recording.has_mag());
    assert!(
        imp.report.iter().any(|r| r.contains("empty on every row")),
        "{:?}",
        imp.report
    );
    // A row with only some magnetometer cells: an error at its first empty cell.
    let mut partial = rows.clone();
    partial[4][8].clear();
    let e = read_generic_csv(&text_of(&header, &partial), "partial.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!((e.line, e.column), (Some(6), Some(9)), "{e}");
    assert!(e.message.contains("mag_y_uT"), "{e}");
}

/// R11: in a table where every row holds every sensor, a row whose gyroscope is written
/// `nan` is a non-finite value at its cell (it read as "empty cells where the gyroscope has a
/// sample at its own rate").
#[test]
fn a_nan_sensor_on_a_row_where_it_has_a_sample_is_non_finite() {
    let s = sim(2.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, mut rows) = cells_of(&text);
    rows[50][4..7].iter_mut().for_each(|c| *c = "nan".into());
    let e = read_generic_csv(&text_of(&header, &rows), "g.csv", None).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::NonFinite, Some(52), Some(5)),
        "{e}"
    );
    assert!(e.message.contains("'nan' in column 5"), "{e}");
    // left empty instead, the gyroscope's cells are named empty, as before
    rows[50][4..7].iter_mut().for_each(String::clear);
    let e = read_generic_csv(&text_of(&header, &rows), "g.csv", None).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::Parse, Some(52), Some(5)),
        "{e}"
    );
    assert!(
        e.message.contains("gyroscope cells of line 52 are empty"),
        "{e}"
    );
}

#[test]
fn incomplete_rows_name_the_way_out_and_the_option_drops_them() {
    let s = sim(8.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    let mut bad = rows.clone();
    for x in &mut bad[300][1..10] {
        *x = "nan".into();
    }
    bad[500][5].clear();
    let text = text_of(&header, &bad);
    let e = read_generic_csv(&text, "nanrow.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonFinite);
    assert_eq!((e.line, e.column), (Some(302), Some(2)), "{e}");
    assert!(e.message.contains("drop_incomplete_rows"), "{e}");
    let o = ImportOptions {
        drop_incomplete_rows: true,
        ..opts()
    };
    let imp = import(&[file("nanrow.csv", text.as_bytes())], &o).unwrap();
    assert_eq!(imp.recording.len(), s.t.len() - 2);
    assert!(
        imp.report
            .iter()
            .any(|r| r.contains("2 incomplete row(s)") && r.contains("line 302")),
        "{:?}",
        imp.report
    );
    // A short row: the location is its first missing field, and the message says that column.
    let mut short = rows.clone();
    short[200].truncate(8);
    let e = read_generic_csv(&text_of(&header, &short), "short.csv", None).unwrap_err();
    assert_eq!((e.line, e.column), (Some(202), Some(9)), "{e}");
    assert!(
        e.message
            .contains("has only 8 of the header's 10 fields: column 9 ('mag_y_uT') is missing"),
        "{e}"
    );
    let imp = import(
        &[file("short.csv", text_of(&header, &short).as_bytes())],
        &o,
    )
    .unwrap();
    assert_eq!(imp.recording.len(), s.t.len() - 1);
}

#[test]
fn a_repeated_row_is_dropped_a_repeated_time_with_other_values_is_an_error() {
    let s = sim(8.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    let mut dup = rows.clone();
    dup.insert(101, rows[100].clone());
    let imp = read_generic_csv(&text_of(&header, &dup), "dup.csv", None).unwrap();
    assert_matches(&imp.recording, &s, 1e-8);
    assert!(
        imp.report
            .iter()
            .any(|r| r.contains("1 repeated row(s)") && r.contains("line 103")),
        "{:?}",
        imp.report
    );
    // Two rows swapped: the time goes back, an error naming the file and line.
    let mut swap = rows.clone();
    swap.swap(200, 201);
    let e = read_generic_csv(&text_of(&header, &swap), "swap.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonMonotonicTime);
    assert_eq!((e.file.as_deref(), e.line), (Some("swap.csv"), Some(203)));
    assert!(
        e.message.contains("goes back") && e.message.contains("line 202"),
        "{e}"
    );
}

#[test]
fn the_separator_report_says_what_was_detected() {
    let s = sim(4.0, 100.0, 1.0);
    let semi_dot = csv_text(&s, &STD_HEADER.replace(',', ";"), ";", [1.0; 4], true);
    let imp = read_generic_csv(&semi_dot, "semi.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(rep.contains("separator ';', decimal points"), "{rep}");
    assert!(!rep.contains("decimal commas"), "{rep}");
    let tab = csv_text(&s, &STD_HEADER.replace(',', "\t"), "\t", [1.0; 4], true);
    let rep = read_generic_csv(&tab, "tab.csv", None)
        .unwrap()
        .report
        .join("\n");
    assert!(rep.contains("separator tab, decimal points"), "{rep}");
    let comma = semi_dot
        .lines()
        .skip(1)
        .map(|l| l.replace('.', ","))
        .collect::<Vec<_>>()
        .join("\n");
    let text = format!("{}\n{comma}\n", STD_HEADER.replace(',', ";"));
    let rep = read_generic_csv(&text, "eu.csv", None)
        .unwrap()
        .report
        .join("\n");
    assert!(
        rep.contains("separator ';', decimal commas (4000 cells) read as decimal points"),
        "{rep}"
    );
}

#[test]
fn quantised_millisecond_stamps_give_the_rate_of_the_span() {
    // 285.714 Hz written with integer epoch milliseconds: intervals of 3 and 4 ms.
    let rate = 2000.0 / 7.0;
    let s = sim(20.0, rate, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (_, rows) = cells_of(&text);
    let t0_ms = 1_700_000_000_000i64;
    let ms: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.clone();
            c[0] = (t0_ms + (i as f64 * 3.5).floor() as i64).to_string();
            c
        })
        .collect();
    let header = STD_HEADER.replacen("t_s", "time_ms", 1);
    let imp = read_generic_csv(&text_of(&header, &ms), "ms.csv", None).unwrap();
    let rec = &imp.recording;
    assert!(
        (1.0 / rec.median_dt() - rate).abs() < 0.01,
        "{} Hz",
        1.0 / rec.median_dt()
    );
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("the time stamps are uneven (intervals 3 to 4 ms")
            && rep.contains("replaced by that time base, 285.714 Hz"),
        "{rep}"
    );
    // The uniform base is the stamps' own line: every sample within half a millisecond.
    let origin = imp.time_origin_s.unwrap();
    for (i, &t) in rec.t.iter().enumerate().step_by(37) {
        let stamp = (t0_ms + (i as f64 * 3.5).floor() as i64) as f64 * 1e-3;
        assert!(
            (origin + t - stamp).abs() <= 0.00051,
            "{i}: {}",
            origin + t - stamp
        );
    }
    // Stamps with a gap are not evened out: used as they are, and reported.
    let gap: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.clone();
            let extra = if i >= 2000 { 0.5 } else { 0.0 };
            c[0] = format!("{:.6}", i as f64 / rate + extra);
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(STD_HEADER, &gap), "gap.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("(gaps, a slip or a changing rate): used as they are"),
        "{rep}"
    );
    assert!((imp.recording.t[2000] - (2000.0 / rate + 0.5)).abs() < 1e-9);
    // Nor is a slip of the clock (every stamp 2 ms later from sample 1000 on, within the
    // quantisation bounds): it was smoothed into the uniform base.
    let slip: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.clone();
            let ms = (i as f64 * 3.5).floor() + if i >= 1000 { 2.0 } else { 0.0 };
            c[0] = format!("{:.3}", ms * 1e-3);
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(STD_HEADER, &slip), "slip.csv", None).unwrap();
    let rep = imp.report.join("\n");
    assert!(rep.contains("a slip"), "{rep}");
    assert!((imp.recording.t[1500] - (1500.0 * 3.5f64).floor() * 1e-3 - 2e-3).abs() < 1e-9);
}

/// A magnetometer filled on part of the recording only is not held over the rest: 35 s of a
/// constant field were invented under a turning device. Without a value for over 1 s, the
/// recording is imported without it, and the report says why.
#[test]
fn a_magnetometer_missing_for_long_is_left_out_not_held() {
    let s = sim(40.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let cut: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i > 500 {
                let c: Vec<&str> = l.split(',').collect();
                format!("{},,,", c[..7].join(","))
            } else {
                l.to_string()
            }
        })
        .collect();
    let imp = read_generic_csv(&cut.join("\n"), "part.csv", None).expect("imports");
    assert!(imp.recording.mag.is_none(), "imported as 6-DoF");
    let rep = imp.report.join("\n");
    assert!(
        rep.contains(
            "a field would be invented there, so it is imported without magnetometer (6-DoF)"
        ),
        "{rep}"
    );
}

#[test]
fn the_absolute_time_origin_is_returned_and_exported() {
    let s = sim(4.0, 100.0, 1.0);
    // Epoch nanoseconds: the origin is the first stamp, exact to the microsecond.
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (_, rows) = cells_of(&text);
    let t0_ns = 1_700_000_000_123_456_789i64;
    let ns: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.clone();
            c[0] = (t0_ns + i as i64 * 10_000_000).to_string();
            c
        })
        .collect();
    let header = STD_HEADER.replacen("t_s", "timestamp_ns", 1);
    let imp = read_generic_csv(&text_of(&header, &ns), "ns.csv", None).unwrap();
    let origin = imp.time_origin_s.expect("epoch stamps have an origin");
    assert!((origin - t0_ns as f64 * 1e-9).abs() < 1e-6, "{origin}");
    assert!(imp.time_origin_unix);
    assert_eq!(imp.unix_time_origin_s(), Some(origin));
    assert_eq!(imp.recording.t[0], 0.0);
    assert_eq!(imp.recording.t[1], 0.01);
    // Time stamps from 0: no origin.
    let plain = read_generic_csv(&text, "plain.csv", None).unwrap();
    assert_eq!(plain.time_origin_s, None);
    assert_eq!(plain.unix_time_origin_s(), None);
    // Sensor Logger: the `time` column's epoch.
    let acc = sl_csv(&s, &s.acc, 100.0, 0.0, 1.0);
    let gyr = sl_csv(&s, &s.gyr, 100.0, 0.0, 1.0);
    let imp = import(
        &[
            file("AccelerometerUncalibrated.csv", acc.as_bytes()),
            file("GyroscopeUncalibrated.csv", gyr.as_bytes()),
        ],
        &opts(),
    )
    .unwrap();
    let o = imp
        .unix_time_origin_s()
        .expect("Sensor Logger time is Unix");
    assert!((o - EPOCH_NS as f64 * 1e-9).abs() < 1e-6, "{o}");
    // The exports carry it: a last column t_unix_s, and GeoJSON properties.
    let n = 201;
    let nav = Navigation {
        t: (0..n).map(|i| i as f64 * 0.01).collect(),
        q: vec![DQuat::IDENTITY; n],
        v: vec![DVec3::ZERO; n],
        p: (0..n)
            .map(|i| DVec3::new(i as f64 * 0.01, 0.0, 0.0))
            .collect(),
        rest: (0..n).map(|i| i < 20).collect(),
        mag_weight: vec![1.0; n],
        heading: imu_selfcal::calibration::Heading::Relative,
        heading_reference: None,
    };
    let t0 = 1_700_000_000.123;
    let csv = imu_selfcal::import::trajectory_csv_with_unix_time(&nav, Some(t0));
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,vel_x_mps,vel_y_mps,vel_z_mps,rest,mag_weight,t_unix_s"
    );
    let row: Vec<&str> = lines.nth(10).unwrap().split(',').collect();
    assert_eq!(row[0], "0.100000");
    assert_eq!(row[13], "1700000000.223000");
    // Without it the export is the old one.
    assert_eq!(
        imu_selfcal::import::trajectory_csv_with_unix_time(&nav, None),
        trajectory_csv(&nav)
    );
    let gj: serde_json::Value = serde_json::from_str(
        &imu_selfcal::import::trajectory_geojson_with_unix_time(&nav, None, Some(t0)).unwrap(),
    )
    .unwrap();
    let p = &gj["features"][0]["properties"];
    assert_eq!(p["time_origin_unix_s"], t0);
    assert_eq!(p["start_utc"], "2023-11-14T22:13:20.123Z");
    assert!((p["t_end_unix_s"].as_f64().unwrap() - (t0 + 2.0)).abs() < 1e-6);
    assert_eq!(
        gj["features"][1]["properties"]["t_start_unix_s"].as_f64(),
        Some(t0)
    );
}

/// A correct gyro is never "corrected": the simulated scenarios (a swinging wrist, a walk, a
/// phone picked up), written as CSV and imported, keep their axes. On a 20-s wrist walk the
/// accelerometer's direction is not gravity's even where its magnitude is g, and among the 144
/// candidates one fitted that noise better by chance: the gyro was turned into (−y, −x, −z); a
/// 10-s torso walk's into (−z, −x, y).
#[test]
fn a_correct_gyro_of_the_simulated_scenarios_is_left_as_it_is() {
    use imu_selfcal::sim::{simulate, Scenario, SimConfig};
    for scenario in [
        Scenario::WristWalk,
        Scenario::TorsoWalk,
        Scenario::PhoneCheck,
    ] {
        for seed in 1..=5 {
            for duration in [10.0, 20.0, 60.0] {
                let mut cfg = SimConfig::new(scenario, seed);
                cfg.duration_s = Some(duration);
                let s = simulate(&cfg).expect("valid simulator configuration");
                let text = imu_selfcal::import::to_generic_csv(&s.recording);
                let imp = read_generic_csv(&text, "sim.csv", None).expect("imports");
                let rep = imp.report.join("\n");
                assert!(
                    !rep.contains("disagreement"),
                    "{scenario:?} seed {seed}, {duration} s: {rep}"
                );
                assert_eq!(imp.recording.gyr[100], s.recording.gyr[100]);
            }
        }
    }
    // A raw gyro's bias of a few °/s alone disagrees with the accelerometer on every quiet
    // window: a phone pick-up with 5 °/s on x was rescaled by π/180 and its axes permuted to
    // (−z, y, x), one with 1.5 °/s on z permuted to (z, −x, y).
    for (seed, bias_dps) in [
        (4, DVec3::new(5.0, 0.0, 0.0)),
        (4, DVec3::new(0.0, 0.0, 1.5)),
        (5, DVec3::new(1.414, 1.414, 0.0)),
    ] {
        let mut cfg = SimConfig::new(Scenario::PhoneCheck, seed);
        cfg.duration_s = Some(20.0);
        let mut rec = simulate(&cfg)
            .expect("valid simulator configuration")
            .recording;
        let b = bias_dps * (PI / 180.0);
        rec.gyr.iter_mut().for_each(|w| *w += b);
        let imp = read_generic_csv(&imu_selfcal::import::to_generic_csv(&rec), "bias.csv", None)
            .expect("imports");
        let rep = imp.report.join("\n");
        assert!(
            !rep.contains("disagreement"),
            "seed {seed}, bias {bias_dps} °/s: {rep}"
        );
        assert_eq!(imp.recording.gyr[100], rec.gyr[100]);
    }
}

// ---------------------------------------------------------------- repeated quantised stamps

/// `s` as a CSV whose time column (`header_t`) holds `stamp(i)` for sample `i`.
fn restamped(s: &Sim, header_t: &str, stamp: impl Fn(usize) -> String) -> String {
    let text = csv_text(s, STD_HEADER, ",", [1.0; 4], true);
    let (_, rows) = cells_of(&text);
    let rows: Vec<Vec<String>> = rows
        .into_iter()
        .enumerate()
        .map(|(i, mut c)| {
            c[0] = stamp(i);
            c
        })
        .collect();
    text_of(&STD_HEADER.replacen("t_s", header_t, 1), &rows)
}

/// The rate (Hz) of the uniform base in the report line on repeated quantised stamps.
fn uniform_base_hz(rep: &str) -> f64 {
    let key = "median nonzero interval, ";
    let at = rep.find(key).map_or(rep.len(), |k| k + key.len());
    rep[at..]
        .split(' ')
        .next()
        .and_then(|x| x.parse().ok())
        .unwrap_or(f64::NAN)
}

/// Integer-millisecond stamps of a sensor at `rate` Hz: floor(1000 i / rate).
fn int_ms(i: usize, rate: f64) -> i64 {
    (i as f64 * 1000.0 / rate).floor() as i64
}

#[test]
fn stamps_repeating_only_by_their_quantisation_go_on_the_uniform_base() {
    // 1.6 kHz in integer epoch milliseconds: 0, 0, 1, 1, 2, 3, 3, 4, … (37.5 % repeats).
    let t0_ms = 1_700_000_000_000i64;
    let s = sim(10.0, 1600.0, 1.0);
    let text = restamped(&s, "time_ms", |i| (t0_ms + int_ms(i, 1600.0)).to_string());
    let imp = read_generic_csv(&text, "1600.csv", None).unwrap();
    let rec = &imp.recording;
    assert_eq!(rec.len(), s.t.len(), "no sample lost");
    assert!(
        (1.0 / rec.median_dt() - 1600.0).abs() < 0.01,
        "{}",
        1.0 / rec.median_dt()
    );
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("the time stamps repeat (6000 equal to the one before, at most 2 in a row) only as stamps quantised to 1 ms do")
            && rep.contains("at most 2 equal stamps fit in one quantum")
            && rep.contains("1000.00 Hz from the stamps' median nonzero interval, 1600.000 Hz on the uniform base"),
        "{rep}"
    );
    // The values are the file's, row by row; every sample within a millisecond of its stamp.
    let origin = imp.time_origin_s.unwrap();
    for i in (0..s.t.len()).step_by(53) {
        assert_eq!(rec.acc[i], imp.recording.acc[i]);
        assert!(close(rec.gyr[i], s.gyr[i], 1e-8), "gyr[{i}]");
        let stamp = (t0_ms + int_ms(i, 1600.0)) as f64 * 1e-3;
        let d = origin + rec.t[i] - stamp;
        assert!(d.abs() <= 1e-3, "{i}: {d}");
    }
    // With auto_fix off the stamps are not changed, so the repeat is the error it was, and
    // the message says why it could be fixed.
    let o = ImportOptions {
        auto_fix: false,
        ..opts()
    };
    let e = import(&[file("1600.csv", text.as_bytes())], &o).unwrap_err();
    assert_eq!(e.code, ErrorCode::NonMonotonicTime);
    assert_eq!((e.line, e.sample), (Some(3), Some(1)), "{e}");
    assert!(
        e.message.contains("quantised to 1 ms") && e.message.contains("auto_fix"),
        "{e}"
    );

    // 2 kHz in integer milliseconds from 0 (no epoch): pairs 0, 0, 1, 1, …
    let s = sim(6.0, 2000.0, 1.0);
    let text = restamped(&s, "time_ms", |i| int_ms(i, 2000.0).to_string());
    let imp = read_generic_csv(&text, "2000.csv", None).unwrap();
    assert_eq!(imp.recording.len(), s.t.len());
    assert!((1.0 / imp.recording.median_dt() - 2000.0).abs() < 0.01);
    assert!(imp.time_origin_s.is_none());
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("at most 2 in a row") && rep.contains("at most 3 equal stamps fit"),
        "{rep}"
    );

    // 1 kHz whose crystal runs 0.05 % fast, in integer ms: a repeat every 2 s only.
    let s = sim(10.0, 1000.5, 1.0);
    let text = restamped(&s, "time_ms", |i| int_ms(i, 1000.5).to_string());
    let imp = read_generic_csv(&text, "1000.csv", None).unwrap();
    assert_eq!(imp.recording.len(), s.t.len());
    let rate = 1.0 / imp.recording.median_dt();
    assert!((rate - 1000.5).abs() < 0.05, "{rate}");
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("(5 equal to the one before, at most 2 in a row)"),
        "{rep}"
    );

    // 10 kHz (0.02 % fast) stamped in ms with one decimal: a quantum of 0.1 ms, not exact in
    // binary. 10 kHz is beyond a recording's 4 kHz, so it is resampled to 1 kHz.
    let s = sim(3.0, 10_002.0, 1.0);
    let text = restamped(&s, "time_ms", |i| {
        format!("{:.1}", (i as f64 * 10_000.0 / 10_002.0).floor() / 10.0)
    });
    let o = ImportOptions {
        resample_hz: Some(1000.0),
        ..opts()
    };
    let imp = import(&[file("10k.csv", text.as_bytes())], &o).unwrap();
    let rep = imp.report.join("\n");
    assert!(rep.contains("quantised to 0.1 ms"), "{rep}");
    let base = uniform_base_hz(&rep);
    assert!((base - 10_002.0).abs() < 0.1, "{base} Hz: {rep}");
    assert!((1.0 / imp.recording.median_dt() - 1000.0).abs() < 1e-6);
    // Without resampling the rate is refused as any 10-kHz recording's is.
    let e = read_generic_csv(&text, "10k.csv", None).unwrap_err();
    assert_eq!(e.code, ErrorCode::BadSampling, "{e}");

    // A row repeated exactly in such a file is an export duplicate: dropped, as elsewhere.
    let s = sim(4.0, 1600.0, 1.0);
    let text = restamped(&s, "time_ms", |i| int_ms(i, 1600.0).to_string());
    let mut lines: Vec<&str> = text.lines().collect();
    let dup = lines[1001];
    lines.insert(1001, dup);
    let imp = read_generic_csv(&lines.join("\n"), "dup1600.csv", None).unwrap();
    assert_eq!(imp.recording.len(), s.t.len());
    assert!(
        imp.report
            .iter()
            .any(|r| r.contains("1 repeated row(s)") && r.contains("line 1003")),
        "{:?}",
        imp.report
    );
}

#[test]
fn repeats_that_quantisation_cannot_explain_stay_errors() {
    let s = sim(6.0, 1600.0, 1.0);
    let stamps: Vec<i64> = (0..s.t.len()).map(|i| int_ms(i, 1600.0)).collect();
    let with = |f: &dyn Fn(usize) -> i64| restamped(&s, "time_ms", |i| f(i).to_string());
    let expect_err = |text: &str, what: &str| {
        let e = read_generic_csv(text, "bad.csv", None).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonMonotonicTime, "{what}: {e}");
        assert!(
            e.line.is_some() && e.file.as_deref() == Some("bad.csv"),
            "{what}: {e}"
        );
        e
    };
    // A real step back of the clock by 1 ms in an integer-ms file.
    let back = with(&|i| {
        if i == 3001 {
            stamps[3000] - 1
        } else {
            stamps[i]
        }
    });
    let e = expect_err(&back, "backward step");
    assert!(e.message.contains("goes back"), "{e}");
    assert_eq!(e.line, Some(3003), "{e}");
    // Five equal stamps at 1.6 kHz (at most 2 fit in a millisecond), the clock catching up.
    let k = 2000;
    let run5 = with(&|i| {
        if (k..k + 5).contains(&i) {
            stamps[k]
        } else {
            stamps[i]
        }
    });
    assert!(stamps[k - 1] < stamps[k]);
    let e = expect_err(&run5, "run of 5, catching up");
    assert!(e.message.contains("repeats"), "{e}");
    // named where the explanation breaks, not at the first harmless repeat (R6: line 3)
    assert!(e.line.is_some_and(|l| (k + 2..=k + 7).contains(&l)), "{e}");
    assert!(
        e.message.contains("quantised to 1 ms")
            && e.message.contains("not explained by the quantisation"),
        "{e}"
    );
    // a 1-ms slip late in the file (at 90 %): at the slip
    let late = s.t.len() * 9 / 10;
    let slip1 = with(&|i| stamps[i] + if i >= late { 1 } else { 0 });
    let e = expect_err(&slip1, "1-ms slip at 90 %");
    assert!(
        e.line.is_some_and(|l| (late..=late + 3).contains(&l)),
        "{e}"
    );
    // Five equal stamps of a clock that paused and went on from there (every step 0 or 1 ms,
    // the later stamps 2.5 ms late).
    let pause = with(&|i| {
        if i < k {
            stamps[i]
        } else {
            int_ms(k.max(i.saturating_sub(4)), 1600.0)
        }
    });
    expect_err(&pause, "run of 5, clock paused");
    // One stamp repeated in an integer-ms file at exactly 1 kHz: 0, 1, …, 499, 499, 501:
    // the 2-ms step after it is no quantisation, it is a duplicated stamp.
    let s1 = sim(4.0, 1000.0, 1.0);
    let dup = restamped(&s1, "time_ms", |i| {
        (if i == 500 { 499 } else { i as i64 }).to_string()
    });
    let e = expect_err(&dup, "duplicated stamp at 1 kHz");
    assert!(e.message.contains("repeats that of line 501"), "{e}");
    // A slip of 2 ms in a 1.6-kHz integer-ms file (stamps late from sample 3000 on).
    let slip = with(&|i| stamps[i] + if i >= 3000 { 2 } else { 0 });
    let imp = read_generic_csv(&slip, "slip.csv", None);
    assert_eq!(imp.unwrap_err().code, ErrorCode::NonMonotonicTime);
}

// ---------------------------------------------------------------- sensors at their own rates

/// A table on a 200-Hz clock where each row holds only the sensors sampled then: the
/// gyroscope on every row, the accelerometer on every `acc_every`-th, the magnetometer on
/// every `mag_every`-th (0: never).
fn multi_rate(s: &Sim, acc_every: usize, mag_every: usize) -> String {
    let text = csv_text(s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    let rows: Vec<Vec<String>> = rows
        .into_iter()
        .enumerate()
        .map(|(i, mut c)| {
            if i % acc_every != 0 {
                c[1..4].iter_mut().for_each(String::clear);
            }
            if mag_every == 0 || i % mag_every != 0 {
                c[7..10].iter_mut().for_each(String::clear);
            }
            c
        })
        .collect();
    text_of(&header, &rows)
}

#[test]
fn sensors_at_different_rates_in_one_table_are_merged_onto_one_time_base() {
    // Accelerometer 100 Hz, gyroscope 200 Hz, magnetometer 50 Hz on one 200-Hz clock.
    let s = sim(8.0, 200.0, 1.0);
    let text = multi_rate(&s, 2, 4);
    let imp = read_generic_csv(&text, "multi.csv", None).unwrap();
    let rec = &imp.recording;
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("the accelerometer is filled on 800 of 1600 rows (100.00 Hz), the gyroscope on 1600 (200.00 Hz), the magnetometer on 400")
            && rep.contains("uniform time base at 200.000 Hz (the gyroscope's median rate)"),
        "{rep}"
    );
    assert!(rec.has_mag());
    assert!((1.0 / rec.median_dt() - 200.0).abs() < 1e-6);
    // The base is the gyroscope's clock over the time all sensors cover (the accelerometer's
    // last sample is row 1598): the gyroscope exact, the others interpolated.
    assert_eq!(rec.len(), 1599);
    for k in (0..rec.len()).step_by(41) {
        assert!((rec.t[k] - s.t[k]).abs() < 1e-9, "t[{k}]");
        assert!(close(rec.gyr[k], s.gyr[k], 1e-8), "gyr[{k}]");
        assert!(close(rec.acc[k], s.acc[k], 0.05), "acc[{k}]");
        assert!(
            close(rec.mag.as_ref().unwrap()[k], s.mag[k], 0.5),
            "mag[{k}]"
        );
        if k % 2 == 0 {
            assert!(close(rec.acc[k], s.acc[k], 1e-8), "acc[{k}] on its own row");
        }
    }
    // resample_hz is honoured.
    let o = ImportOptions {
        resample_hz: Some(150.0),
        ..opts()
    };
    let imp = import(&[file("multi.csv", text.as_bytes())], &o).unwrap();
    assert!((1.0 / imp.recording.median_dt() - 150.0).abs() < 1e-6);
    assert!(imp
        .report
        .join("\n")
        .contains("at 150.000 Hz (resample_hz)"));

    // Rows alternating between accelerometer-only and gyroscope-only, stamps apart.
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], false);
    let header = STD_HEADER.split(",mag").next().unwrap().to_string();
    let (_, rows) = cells_of(&text);
    let alt: Vec<Vec<String>> = rows
        .into_iter()
        .enumerate()
        .map(|(i, mut c)| {
            let (from, to) = if i % 2 == 0 { (4, 7) } else { (1, 4) };
            c[from..to].iter_mut().for_each(String::clear);
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &alt), "alt.csv", None).unwrap();
    let rec = &imp.recording;
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("the accelerometer is filled on 800 of 1600 rows (100.00 Hz), the gyroscope on 800 (100.00 Hz);")
            && rep.contains("at 100.000 Hz"),
        "{rep}"
    );
    assert!(!rec.has_mag());
    // The base starts at the gyroscope's first sample (row 1, 5 ms) and follows its clock.
    assert!((rec.t[0] - 0.005).abs() < 1e-12);
    for k in (0..rec.len()).step_by(37) {
        let i = 2 * k + 1;
        assert!(close(rec.gyr[k], s.gyr[i], 1e-8), "gyr[{k}]");
        assert!(close(rec.acc[k], s.acc[i], 0.05), "acc[{k}]");
    }
}

#[test]
fn magnetometer_only_rows_are_magnetometer_samples() {
    // Accelerometer and gyroscope at 100 Hz on every other row, the magnetometer at 50 Hz on
    // the rows between (5 ms after each second one), alone.
    let s = sim(8.0, 200.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    let rows: Vec<Vec<String>> = rows
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % 2 == 0 || i % 4 == 1)
        .map(|(i, mut c)| {
            if i % 2 == 0 {
                c[7..10].iter_mut().for_each(String::clear);
            } else {
                c[1..7].iter_mut().for_each(String::clear);
            }
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &rows), "magrows.csv", None).unwrap();
    let rec = &imp.recording;
    let rep = imp.report.join("\n");
    assert!(
        rep.contains("400 of 1200 rows hold only the magnetometer")
            && rep.contains("the 800 accelerometer/gyroscope rows (100.00 Hz) are the recording"),
        "{rep}"
    );
    assert!(!rep.contains("resampled"), "{rep}");
    // Not resampled: the accelerometer/gyroscope rows as they are.
    assert_eq!(rec.len(), 800);
    let mag = rec.mag.as_ref().unwrap();
    for k in (0..800).step_by(29) {
        let i = 2 * k;
        assert!((rec.t[k] - s.t[i]).abs() < 1e-9);
        assert!(close(rec.acc[k], s.acc[i], 1e-8) && close(rec.gyr[k], s.gyr[i], 1e-8));
        // Halfway between two magnetometer samples (or held before the first).
        if k >= 1 && k % 2 == 1 {
            let lin = s.mag[i - 1].lerp(s.mag[i + 3], 0.25);
            assert!(close(mag[k], lin, 1e-8), "mag[{k}] {} vs {lin}", mag[k]);
        }
    }
    assert!(close(mag[0], s.mag[1], 1e-8));
    // The same table as numpy writes it, `nan` for each absent value: the same recording
    // (following the old error's advice, drop_incomplete_rows, dropped every magnetometer row).
    let nan_rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            r.iter()
                .map(|c| {
                    if c.is_empty() {
                        "nan".into()
                    } else {
                        c.clone()
                    }
                })
                .collect()
        })
        .collect();
    let nan_imp = read_generic_csv(&text_of(&header, &nan_rows), "magrows.csv", None).unwrap();
    assert_eq!(nan_imp.recording.t, rec.t);
    assert_eq!(nan_imp.recording.acc, rec.acc);
    assert_eq!(nan_imp.recording.mag, rec.mag);
    let rep = nan_imp.report.join("\n");
    assert!(
        rep.contains("2400 accelerometer/gyroscope cell(s) written 'nan'")
            && rep.contains("400 of 1200 rows hold only the magnetometer"),
        "{rep}"
    );
}

#[test]
fn broken_rows_of_a_multi_rate_table_stay_errors_and_nan_is_an_empty_cell() {
    let s = sim(4.0, 200.0, 1.0);
    let text = multi_rate(&s, 2, 0);
    let (header, rows) = cells_of(&text);
    let read = |rows: &[Vec<String>], o: &ImportOptions| {
        import(&[file("m.csv", text_of(&header, rows).as_bytes())], o)
    };
    // Only some accelerometer axes: an error at the first empty one.
    let mut partial = rows.clone();
    partial[10][2].clear();
    let e = read(&partial, &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!((e.line, e.column), (Some(12), Some(3)), "{e}");
    assert!(
        e.message
            .contains("accelerometer cells of line 12 are only partly filled")
            && e.message.contains("acc_y_mps2")
            && e.message.contains("drop_incomplete_rows"),
        "{e}"
    );
    let mut gpartial = rows.clone();
    gpartial[7][6].clear();
    let e = read(&gpartial, &opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::Parse, Some(9), Some(7)),
        "{e}"
    );
    // With drop_incomplete_rows the row is dropped and reported.
    let drop = ImportOptions {
        drop_incomplete_rows: true,
        ..opts()
    };
    let imp = read(&partial, &drop).unwrap();
    assert!(
        imp.report
            .iter()
            .any(|r| r.contains("1 incomplete row(s)") && r.contains("line 12")),
        "{:?}",
        imp.report
    );
    // A row with its time only.
    let mut bare = rows.clone();
    bare[21][4..7].iter_mut().for_each(String::clear);
    let e = read(&bare, &opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::Parse, Some(23), Some(2)),
        "{e}"
    );
    assert!(e.message.contains("no sensor value"), "{e}");
    // An empty time cell.
    let mut no_t = rows.clone();
    no_t[30][0].clear();
    let e = read(&no_t, &opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::Parse, Some(32), Some(1)),
        "{e}"
    );
    // `nan` written out for a whole sensor is an absent sample, as an empty cell is (numpy
    // writes a missing value so), and said; for some of its axes it is a partly filled sensor.
    let mut nan = rows.clone();
    let mut cells = 0;
    for r in nan.iter_mut() {
        for c in r[1..7].iter_mut().filter(|c| c.is_empty()) {
            *c = "nan".into();
            cells += 1;
        }
    }
    let first = 2 + nan
        .iter()
        .position(|r| r[1..7].contains(&"nan".to_string()))
        .unwrap();
    assert!(cells > 100);
    let (with_nan, with_empty) = (read(&nan, &opts()).unwrap(), read(&rows, &opts()).unwrap());
    assert_eq!(with_nan.recording.acc, with_empty.recording.acc);
    assert_eq!(with_nan.recording.gyr, with_empty.recording.gyr);
    assert_eq!(with_nan.recording.t, with_empty.recording.t);
    let said = format!("{cells} accelerometer/gyroscope cell(s) written 'nan'");
    assert!(
        with_nan
            .report
            .iter()
            .any(|r| r.contains(&said) && r.contains(&format!("line {first},"))),
        "{said}: {:?}",
        with_nan.report
    );
    let mut nan_y = rows.clone();
    nan_y[40][2] = "nan".into();
    let e = read(&nan_y, &opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::NonFinite, Some(42), Some(3)),
        "{e}"
    );
    let mut inf = rows.clone();
    inf[40][1..4].iter_mut().for_each(|c| *c = "inf".into());
    let e = read(&inf, &opts()).unwrap_err();
    assert_eq!((e.code, e.line), (ErrorCode::NonFinite, Some(42)), "{e}");
    // (R11) C's printf writes `-nan`: the same absent sample. A row dropped as incomplete
    // does not count its `nan` cells as read.
    let signed: Vec<Vec<String>> = nan
        .iter()
        .map(|r| {
            r.iter()
                .map(|c| if c == "nan" { "-nan".into() } else { c.clone() })
                .collect()
        })
        .collect();
    assert_eq!(
        read(&signed, &opts()).unwrap().recording.acc,
        with_empty.recording.acc
    );
    let mut half_nan = rows.clone();
    let first_gap = half_nan.iter().position(|r| r[1].is_empty()).unwrap();
    half_nan[first_gap][1..4]
        .iter_mut()
        .for_each(|c| *c = "nan".into());
    half_nan[first_gap][5].clear();
    let drop = ImportOptions {
        drop_incomplete_rows: true,
        ..opts()
    };
    let imp = read(&half_nan, &drop).unwrap();
    assert!(
        !imp.report.iter().any(|r| r.contains("written 'nan'"))
            && imp.report.iter().any(|r| r.contains("1 incomplete row(s)")),
        "{:?}",
        imp.report
    );
    // Time going back, and a sensor's stamp repeating with other values.
    let mut back = rows.clone();
    back.swap(50, 51);
    let e = read(&back, &opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line),
        (ErrorCode::NonMonotonicTime, Some(53)),
        "{e}"
    );
    assert!(e.message.contains("goes back"), "{e}");
    let mut rep = rows.clone();
    rep[61][0] = rep[60][0].clone();
    let e = read(&rep, &opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line),
        (ErrorCode::NonMonotonicTime, Some(63)),
        "{e}"
    );
    assert!(e.message.contains("repeats that of line 62"), "{e}");
    // The accelerometer on one row only.
    let mut one: Vec<Vec<String>> = rows.clone();
    for r in one.iter_mut().skip(1) {
        r[1..4].iter_mut().for_each(String::clear);
    }
    let e = read(&one, &opts()).unwrap_err();
    assert_eq!(e.code, ErrorCode::TooFewSamples, "{e}");
}

/// Cells blanked (or written `nan`) at random over a small table, with the options drawn:
/// the importer returns a recording or a coded error, never panics, and what it returns is
/// finite and increasing.
#[test]
fn randomly_blanked_cells_never_panic() {
    let s = sim(0.4, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    // Every other case with stamps in integer ms at 1.6 kHz (repeating by quantisation).
    let (ms_header, ms_rows) =
        cells_of(&restamped(&s, "time_ms", |i| int_ms(i, 1600.0).to_string()));
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move |m: u64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed % m
    };
    let (mut ok, mut codes) = (0, std::collections::BTreeMap::new());
    for case in 0..400 {
        let (header, mut r) = if case % 2 == 1 {
            (&ms_header, ms_rows.clone())
        } else {
            (&header, rows.clone())
        };
        // Some cases blank whole sensors (the multi-rate patterns), others single cells.
        let blanks = next(40) as usize;
        for _ in 0..blanks {
            let i = next(r.len() as u64) as usize;
            match next(6) {
                0 => r[i][1..4].iter_mut().for_each(String::clear),
                1 => r[i][4..7].iter_mut().for_each(String::clear),
                2 => r[i][7..10].iter_mut().for_each(String::clear),
                3 => r[i][next(10) as usize] = "nan".into(),
                _ => r[i][next(10) as usize].clear(),
            }
        }
        if next(8) == 0 {
            let i = next(r.len() as u64 - 1) as usize;
            r.swap(i, i + 1);
        }
        let o = ImportOptions {
            drop_incomplete_rows: next(2) == 0,
            resample_hz: (next(4) == 0).then_some(80.0),
            ..opts()
        };
        let t = text_of(header, &r);
        let got = std::panic::catch_unwind(|| import(&[file("fuzz.csv", t.as_bytes())], &o));
        match got {
            Err(_) => panic!("case {case} panicked:\n{t}"),
            Ok(Ok(imp)) => {
                let rec = &imp.recording;
                assert!(rec.t.windows(2).all(|w| w[1] > w[0]), "case {case}");
                assert!(rec.acc.iter().chain(&rec.gyr).all(|v| v.is_finite()));
                assert!(rec.mag.iter().flatten().all(|v| v.is_finite()));
                ok += 1;
            }
            Ok(Err(e)) => {
                assert!(!e.message.is_empty());
                *codes.entry(format!("{:?}", e.code)).or_insert(0) += 1;
            }
        }
    }
    println!("{ok} imported, errors {codes:?}");
    assert!(ok > 50, "{ok} imported, errors {codes:?}");
}

#[test]
fn rows_of_different_sensors_may_share_a_stamp() {
    // Each time written twice, one row per sensor (accelerometer first), 100 Hz each.
    let s = sim(4.0, 100.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], false);
    let header = STD_HEADER.split(",mag").next().unwrap().to_string();
    let (_, rows) = cells_of(&text);
    let split: Vec<Vec<String>> = rows
        .iter()
        .flat_map(|r| {
            let (mut a, mut g) = (r.clone(), r.clone());
            a[4..7].iter_mut().for_each(String::clear);
            g[1..4].iter_mut().for_each(String::clear);
            [a, g]
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &split), "pairs.csv", None).unwrap();
    let rec = &imp.recording;
    // every stamp kept (from_streams once lost the last to its floor of span × median rate)
    assert_eq!(rec.len(), s.t.len());
    assert!((1.0 / rec.median_dt() - 100.0).abs() < 1e-6);
    for k in (0..rec.len()).step_by(31) {
        assert!(close(rec.acc[k], s.acc[k], 1e-8) && close(rec.gyr[k], s.gyr[k], 1e-8));
    }
}

#[test]
fn a_row_that_lost_a_sensor_is_named_not_resampled_over() {
    // R6: a full 200-Hz table with one row's gyroscope cells empty went through the merge:
    // every sample resampled, the base rate from jittered stamps, the row never named.
    let s = sim(8.0, 200.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], true);
    let (header, rows) = cells_of(&text);
    let read = |rows: &[Vec<String>], o: &ImportOptions| {
        import(&[file("p.csv", text_of(&header, rows).as_bytes())], o)
    };
    for (slot, col, name) in [(4usize, 5usize, "gyroscope"), (1, 2, "accelerometer")] {
        let mut lost = rows.clone();
        lost[800][slot..slot + 3].iter_mut().for_each(String::clear);
        let e = read(&lost, &opts()).unwrap_err();
        assert_eq!(
            (e.code, e.line, e.column),
            (ErrorCode::Parse, Some(802), Some(col)),
            "{e}"
        );
        assert!(
            e.message
                .contains(&format!("the {name} cells of line 802 are empty"))
                && e.message.contains("drop_incomplete_rows"),
            "{e}"
        );
        // dropped on request: the other rows exactly as in the full table, nothing resampled
        let drop = ImportOptions {
            drop_incomplete_rows: true,
            ..opts()
        };
        let imp = read(&lost, &drop).unwrap();
        let full = read(&rows, &opts()).unwrap();
        let (r, f) = (&imp.recording, &full.recording);
        assert_eq!(r.len(), f.len() - 1);
        assert!(!r.warnings.iter().any(|w| w.code == WarningCode::Resampled));
        for k in [0usize, 799, 800, 1598] {
            let j = if k < 800 { k } else { k + 1 };
            assert_eq!((r.t[k], r.acc[k], r.gyr[k]), (f.t[j], f.acc[j], f.gyr[j]));
        }
        assert!(
            imp.report.iter().any(|l| l
                .contains("1 row(s) without their accelerometer or gyroscope dropped")
                && l.contains("line 802")),
            "{:?}",
            imp.report
        );
    }
    // A 2-s stretch without the gyroscope in the full table: named too (it was interpolated).
    let mut hole = rows.clone();
    for r in &mut hole[1000..1400] {
        r[4..7].iter_mut().for_each(String::clear);
    }
    let e = read(&hole, &opts()).unwrap_err();
    assert_eq!((e.code, e.line), (ErrorCode::Parse, Some(1002)), "{e}");
    assert!(e.message.contains("400 such row(s)"), "{e}");
    // A gyroscope that starts late, or stops early: said so, at its first empty line.
    let mut late = rows.clone();
    for r in &mut late[..100] {
        r[4..7].iter_mut().for_each(String::clear);
    }
    let e = read(&late, &opts()).unwrap_err();
    assert_eq!((e.code, e.line), (ErrorCode::Parse, Some(2)), "{e}");
    assert!(
        e.message.contains("the gyroscope starts late")
            && e.message.contains("100 row(s) before its first sample"),
        "{e}"
    );
    let mut early = rows.clone();
    for r in &mut early[800..] {
        r[4..7].iter_mut().for_each(String::clear);
    }
    let e = read(&early, &opts()).unwrap_err();
    assert_eq!((e.code, e.line), (ErrorCode::Parse, Some(802)), "{e}");
    assert!(
        e.message.contains("the gyroscope stops early")
            && e.message.contains("800 row(s) after its last sample"),
        "{e}"
    );
}

#[test]
fn a_sample_lost_in_a_multi_rate_table_is_its_own_row_only() {
    // R7: accelerometer at 100 Hz on every second row of a 200-Hz gyroscope table, one of its
    // samples lost: only that row lacks it (the gyroscope-only rows around never held it).
    let s = sim(4.0, 200.0, 1.0);
    let text = multi_rate(&s, 2, 0);
    let (header, mut rows) = cells_of(&text);
    rows[100][1..4].iter_mut().for_each(String::clear);
    let read = |o: &ImportOptions| import(&[file("m.csv", text_of(&header, &rows).as_bytes())], o);
    let e = read(&opts()).unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::Parse, Some(102), Some(2)),
        "{e}"
    );
    assert!(e.message.contains("1 such row(s)"), "{e}");
    let drop = ImportOptions {
        drop_incomplete_rows: true,
        ..opts()
    };
    let imp = read(&drop).unwrap();
    assert!(
        imp.report.iter().any(|l| l
            .contains("1 row(s) without their accelerometer or gyroscope dropped")
            && l.contains("line 102")),
        "{:?}",
        imp.report
    );
    // the gyroscope loses that one sample only: 799 of its 800 rows are merged
    assert!(
        imp.report
            .iter()
            .any(|l| l.contains("the gyroscope on 799")),
        "{:?}",
        imp.report
    );
}

#[test]
fn a_stretch_without_one_sensor_of_a_multi_rate_table_is_a_gap_not_invented() {
    // Alternating accelerometer-only and gyroscope-only rows (100 Hz each), the accelerometer
    // missing for 2 s: the merge interpolated 2 s of it (R6), then refused the file; now no
    // sample is made in the stretch and the recording keeps the gap, as a one-rate table does.
    let s = sim(8.0, 200.0, 1.0);
    let text = csv_text(&s, STD_HEADER, ",", [1.0; 4], false);
    let header = STD_HEADER.split(",mag").next().unwrap().to_string();
    let (_, rows) = cells_of(&text);
    let alternating: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .filter(|(i, _)| !(i % 2 == 0 && (600..1000).contains(i)))
        .map(|(i, r)| {
            let mut c = r.clone();
            let clear = if i % 2 == 0 { 4..7 } else { 1..4 };
            c[clear].iter_mut().for_each(String::clear);
            c
        })
        .collect();
    let gap_of = |imp: &imu_selfcal::import::Imported| {
        let r = &imp.recording;
        let (k, d) =
            r.t.windows(2)
                .map(|w| w[1] - w[0])
                .enumerate()
                .fold((0, 0.0f64), |m, (k, d)| if d > m.1 { (k, d) } else { m });
        assert!(
            r.warnings.iter().any(|w| w.code == WarningCode::Gap),
            "{:?}",
            r.warnings
        );
        (r.t[k], d)
    };
    // the gyroscope rows inside the stretch never held the accelerometer (they lie between
    // its ticks): the stretch is the accelerometer's gap, and the base's
    let imp = read_generic_csv(&text_of(&header, &alternating), "alt.csv", None).unwrap();
    let (at, d) = gap_of(&imp);
    assert!(
        (at - 2.99).abs() < 0.02 && (d - 2.02).abs() < 0.02,
        "{at} {d}"
    );
    assert!(
        imp.recording
            .warnings
            .iter()
            .any(|w| w.code == WarningCode::Resampled
                && w.message
                    .contains("no sample is made in the 1 gap(s) of the accelerometer stream")),
        "{:?}",
        imp.recording.warnings
    );
    // both sensors missing for 2 s (logging paused): the same
    let paused: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .filter(|(i, _)| !(600..1000).contains(i))
        .map(|(i, r)| {
            let mut c = r.clone();
            let clear = if i % 2 == 0 { 4..7 } else { 1..4 };
            c[clear].iter_mut().for_each(String::clear);
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &paused), "alt.csv", None).unwrap();
    let (at, d) = gap_of(&imp);
    assert!(
        (at - 2.99).abs() < 0.02 && (d - 2.02).abs() < 0.02,
        "{at} {d}"
    );
    // without the stretch the same table imports, at 100 Hz
    let whole: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.clone();
            let clear = if i % 2 == 0 { 4..7 } else { 1..4 };
            c[clear].iter_mut().for_each(String::clear);
            c
        })
        .collect();
    let imp = read_generic_csv(&text_of(&header, &whole), "alt.csv", None).unwrap();
    assert!((1.0 / imp.recording.median_dt() - 100.0).abs() < 1e-6);
}

#[test]
fn two_magnetometer_values_at_one_stamp_are_an_error() {
    // R6: a magnetometer-only row with the stamp of a filled one and another value was
    // interpolated into fields of 77, 55 and 33 µT where the truth was 10.
    let s = sim(4.0, 200.0, 1.0);
    let text = multi_rate(&s, 1, 4);
    let (header, mut rows) = cells_of(&text);
    let mut extra = rows[400].clone();
    extra[1..7].iter_mut().for_each(String::clear);
    extra[7] = "99".into();
    rows.insert(401, extra);
    let e = read_generic_csv(&text_of(&header, &rows), "m.csv", None).unwrap_err();
    assert_eq!(
        (e.code, e.line),
        (ErrorCode::NonMonotonicTime, Some(403)),
        "{e}"
    );
    assert!(
        e.message.contains("line 402") && e.message.contains("two fields at one time"),
        "{e}"
    );
    // the same values twice are one sample
    let (_, mut same) = cells_of(&text);
    let mut twin = same[400].clone();
    twin[1..7].iter_mut().for_each(String::clear);
    same.insert(401, twin);
    let imp = read_generic_csv(&text_of(&header, &same), "m.csv", None).unwrap();
    assert_eq!(imp.recording.len(), s.t.len());
}
