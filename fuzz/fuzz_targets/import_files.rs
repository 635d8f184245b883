//! `import::import` on arbitrary files: names drawn from the ones the phone formats look for
//! (or arbitrary), arbitrary bytes, format forced or detected, resampling and auto-fix toggled.
//! Any outcome is fine except a panic, a hang or unbounded memory.
#![no_main]

use arbitrary::Arbitrary;
use imu_selfcal::import::{import, Format, ImportOptions, InputFile};
use libfuzzer_sys::fuzz_target;

const NAMES: [&str; 14] = [
    "rec.csv",
    "rec.json",
    "export.zip",
    "Accelerometer.csv",
    "AccelerometerUncalibrated.csv",
    "TotalAcceleration.csv",
    "Gyroscope.csv",
    "GyroscopeUncalibrated.csv",
    "Magnetometer.csv",
    "MagnetometerUncalibrated.csv",
    "Metadata.csv",
    "meta/device.csv",
    "Raw Data.csv",
    "x.imu.csv",
];

#[derive(Arbitrary, Debug)]
struct File {
    name: u8,
    custom_name: Option<String>,
    bytes: Vec<u8>,
}

#[derive(Arbitrary, Debug)]
struct Input {
    files: Vec<File>,
    format: u8,
    resample: Option<u8>,
    auto_fix: bool,
    drop_incomplete_rows: bool,
    negate_acc: bool,
}

fuzz_target!(|inp: Input| {
    if inp.files.len() > 5 {
        return;
    }
    let names: Vec<String> = inp
        .files
        .iter()
        .map(|f| {
            f.custom_name
                .clone()
                .unwrap_or_else(|| NAMES[f.name as usize % NAMES.len()].to_string())
        })
        .collect();
    let files: Vec<InputFile> = inp
        .files
        .iter()
        .zip(&names)
        .map(|(f, n)| InputFile {
            name: n,
            bytes: &f.bytes,
        })
        .collect();
    let format = match inp.format % 5 {
        0 => None,
        1 => Some(Format::GenericCsv),
        2 => Some(Format::SensorLogger),
        3 => Some(Format::Phyphox),
        _ => Some(Format::Json),
    };
    let opts = ImportOptions {
        format,
        mapping: None,
        // 1..=256 Hz: the resampled length stays bounded by the time span of the input.
        resample_hz: inp.resample.map(|r| r as f64 + 1.0),
        auto_fix: inp.auto_fix,
        drop_incomplete_rows: inp.drop_incomplete_rows,
        negate_acc: inp.negate_acc,
    };
    if let Ok(imp) = import(&files, &opts) {
        let r = &imp.recording;
        assert!(r.len() >= 2);
        assert!(r.t.windows(2).all(|w| w[1] > w[0]));
        assert!(r.acc.iter().chain(&r.gyr).all(|v| v.is_finite()));
        // a magnetometer, when kept, is finite too (sparse cells are filled or it is left out)
        assert!(r.mag.as_ref().map_or(true, |m| m.iter().all(|v| v.is_finite())));
    }
});
