//! `read_generic_csv` on arbitrary text, with or without an arbitrary column mapping.
#![no_main]

use arbitrary::Arbitrary;
use imu_selfcal::import::{read_generic_csv, ColumnMapping, ColumnRef};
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
    if let Ok(imp) = read_generic_csv(&inp.text, "fuzz.csv", mapping.as_ref()) {
        let r = &imp.recording;
        assert!(r.len() >= 2 && r.t.windows(2).all(|w| w[1] > w[0]));
        assert!(r.acc.iter().chain(&r.gyr).all(|v| v.is_finite()));
    }
});
