//! `read_generic_csv` on arbitrary text, with or without an arbitrary column mapping; and
//! `inspect_csv` on the same text: never a panic, at least one column, at most
//! `CsvLayout::PREVIEW_ROWS` preview rows, and what it detected is a mapping the reader accepts
//! (a valid recording) or refuses with an error.
#![no_main]

use arbitrary::Arbitrary;
use imu_selfcal::import::{inspect_csv, read_generic_csv, ColumnMapping, ColumnRef, InputFile};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
enum Col {
    Index(u8),
    Name(String),
}

#[derive(Arbitrary, Debug)]
struct Mapping {
    cols: [Option<Col>; 10],
    units: [Option<String>; 4],
}

#[derive(Arbitrary, Debug)]
struct Input {
    text: String,
    mapping: Option<Mapping>,
}

fuzz_target!(|inp: Input| {
    let mapping = inp.mapping.map(|m| {
        let [t, ax, ay, az, gx, gy, gz, mx, my, mz] = m.cols.map(|c| {
            c.map(|c| match c {
                Col::Index(i) => ColumnRef::Index(i as usize),
                Col::Name(s) => ColumnRef::Name(s),
            })
        });
        let [tu, au, gu, mu] = m.units;
        ColumnMapping {
            t,
            acc_x: ax,
            acc_y: ay,
            acc_z: az,
            gyr_x: gx,
            gyr_y: gy,
            gyr_z: gz,
            mag_x: mx,
            mag_y: my,
            mag_z: mz,
            time_unit: tu,
            acc_unit: au,
            gyr_unit: gu,
            mag_unit: mu,
        }
    });
    let check = |imp: imu_selfcal::import::Imported| {
        let r = &imp.recording;
        assert!(r.len() >= 2 && r.t.windows(2).all(|w| w[1] > w[0]));
        assert!(r.acc.iter().chain(&r.gyr).all(|v| v.is_finite()));
    };
    if let Ok(imp) = read_generic_csv(&inp.text, "fuzz.csv", mapping.as_ref()) {
        check(imp);
    }
    let file = InputFile { name: "fuzz.csv", bytes: inp.text.as_bytes() };
    if let Ok(layout) = inspect_csv(&file) {
        assert!(!layout.columns.is_empty());
        assert!(layout.preview.len() <= imu_selfcal::import::CsvLayout::PREVIEW_ROWS);
        if let Ok(imp) = read_generic_csv(&inp.text, "fuzz.csv", Some(&layout.detected)) {
            check(imp);
        }
    }
});
