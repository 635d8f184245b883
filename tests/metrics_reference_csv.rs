//! The BROAD reference reader: missing values, header check, errors with line and column.

use imu_selfcal::metrics::Reference;
use imu_selfcal::ErrorCode;

#[path = "common/broad.rs"]
mod broad;

const HEADER: &str = "t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement";

#[test]
fn reads_rows_with_missing_values() {
    let text = format!(
        "{HEADER}\n\
         0.000000,nan,nan,nan,nan,0.094553,-0.562043,1.223622,0.000000\n\
         0.003500,0.5,0.5,0.5,0.5,nan,nan,nan,1.000000\r\n\
         0.007000,1.0,0.0,0.0,0.001,0.1,0.2,0.3,1\n\
         0.010500,0.0,0.0,0.0,1.0,0.1,NaN,0.3,0\n\n"
    );
    let r = Reference::from_csv(&text, "x.ref.csv").unwrap();
    assert_eq!(r.len(), 4);
    assert_eq!(r.t, vec![0.0, 0.0035, 0.007, 0.0105]);
    assert!(!r.q[0].is_finite());
    assert!(r.p[0].is_finite() && (r.p[0].y + 0.562043).abs() < 1e-12);
    assert!((r.q[1].w - 0.5).abs() < 1e-12 && (r.q[1].z - 0.5).abs() < 1e-12);
    assert!(!r.p[1].x.is_finite() && !r.p[1].z.is_finite());
    // normalised
    assert!((r.q[2].length() - 1.0).abs() < 1e-12);
    // one missing position component makes the whole position missing
    assert!(!r.p[3].is_finite() && !r.p[3].x.is_finite());
    assert!((r.q[3].z - 1.0).abs() < 1e-12);
    assert_eq!(r.movement, vec![false, true, true, false]);
    assert!(r.v.is_none() && r.specific_force.is_none() && r.angular_rate.is_none());
    assert!(!r.score_all_samples);
}

#[test]
fn columns_are_found_by_name() {
    let text = "movement,extra,t_s,pos_x_m,pos_y_m,pos_z_m,qx,qy,qz,qw\n\
                1,7,0.0,1,2,3,0,0,0,1\n\
                0,7,0.01,4,5,6,1,0,0,0\n";
    let r = Reference::from_csv(text, "y.csv").unwrap();
    assert_eq!(r.movement, vec![true, false]);
    assert!((r.p[1].z - 6.0).abs() < 1e-12);
    assert!((r.q[0].w - 1.0).abs() < 1e-12 && (r.q[1].x - 1.0).abs() < 1e-12);
}

#[test]
fn bad_cell_names_line_and_column() {
    let text = format!("{HEADER}\n0.0,1,0,0,0,0,0,0,1\n0.01,1,0,0,0,0,0.x5,0,1\n");
    let e = Reference::from_csv(&text, "bad.ref.csv").unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!(e.line, Some(3));
    assert_eq!(e.column, Some(7));
    assert_eq!(e.file.as_deref(), Some("bad.ref.csv"));
    assert!(e.message.contains("pos_y_m"), "{}", e.message);
    let shown = e.to_string();
    assert!(
        shown.contains("line 3") && shown.contains("column 7"),
        "{shown}"
    );
}

#[test]
fn short_row_is_a_parse_error() {
    let text = format!("{HEADER}\n0.0,1,0,0,0,0,0,0,1\n0.01,1,0,0\n");
    let e = Reference::from_csv(&text, "r.csv").unwrap_err();
    assert_eq!(e.code, ErrorCode::Parse);
    assert_eq!(e.line, Some(3));
    assert_eq!(e.column, Some(5));
}

#[test]
fn header_is_checked() {
    let text = "t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,movement\n0,1,0,0,0,0,0,1\n0.1,1,0,0,0,0,0,1\n";
    let e = Reference::from_csv(text, "h.csv").unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    assert_eq!(e.line, Some(1));
    assert!(e.message.contains("pos_z_m"), "{}", e.message);
    // data without a header: `0` is not a column name
    let e = Reference::from_csv("0,1,0,0,0,0,0,0,1\n", "n.csv").unwrap_err();
    assert_eq!(e.code, ErrorCode::MissingColumn);
    let e = Reference::from_csv("", "empty.csv").unwrap_err();
    assert_eq!(e.code, ErrorCode::TooFewSamples);
    let dup = format!("{HEADER},qw\n");
    assert_eq!(
        Reference::from_csv(&dup, "d.csv").unwrap_err().column,
        Some(10)
    );
}

#[test]
fn values_are_validated() {
    let rows = |r: &str| format!("{HEADER}\n0.0,1,0,0,0,0,0,0,1\n{r}\n");
    let e = Reference::from_csv(&rows("0.0,1,0,0,0,0,0,0,1"), "a").unwrap_err();
    assert_eq!(
        (e.code, e.line, e.column),
        (ErrorCode::NonMonotonicTime, Some(3), Some(1))
    );
    let e = Reference::from_csv(&rows("nan,1,0,0,0,0,0,0,1"), "a").unwrap_err();
    assert_eq!((e.code, e.line), (ErrorCode::NonFinite, Some(3)));
    let e = Reference::from_csv(&rows("0.1,2,0,0,0,0,0,0,1"), "a").unwrap_err();
    assert_eq!((e.code, e.column), (ErrorCode::ImplausibleUnits, Some(2)));
    let e = Reference::from_csv(&rows("0.1,1,0,0,0,0,0,0,0.5"), "a").unwrap_err();
    assert_eq!((e.code, e.column), (ErrorCode::Parse, Some(9)));
    let e = Reference::from_csv(&rows("0.1,1,0,0,0,inf,0,0,1"), "a").unwrap_err();
    assert_eq!((e.code, e.column), (ErrorCode::Parse, Some(6)));
    let one = format!("{HEADER}\n0.0,1,0,0,0,0,0,0,1\n");
    assert_eq!(
        Reference::from_csv(&one, "a").unwrap_err().code,
        ErrorCode::TooFewSamples
    );
}

#[test]
fn reads_the_broad_files_when_present() {
    let name = "05_undisturbed_slow_rotation_with_breaks_B.ref.csv";
    let Some(dir) = broad::broad_dir(name) else {
        return;
    };
    let text = std::fs::read_to_string(dir.join(name)).unwrap();
    let r = Reference::from_csv(&text, "05.ref.csv").unwrap();
    assert_eq!(r.len(), 59212);
    assert_eq!(r.q.iter().filter(|q| !q.is_finite()).count(), 2009);
    assert_eq!(r.movement.iter().filter(|&&m| m).count(), 29132);
}
