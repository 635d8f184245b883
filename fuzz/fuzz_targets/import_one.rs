//! `import::import` on one file given as raw bytes (so real exports work as seeds): the first
//! byte picks the file name and the format (detected or forced), the rest is the file.
#![no_main]

use imu_selfcal::import::{import, Format, ImportOptions, InputFile};
use libfuzzer_sys::fuzz_target;

const NAMES: [&str; 6] = [
    "rec.csv",
    "rec.json",
    "export.zip",
    "GyroscopeUncalibrated.csv",
    "Accelerometer.csv",
    "Magnetometer.csv",
];

fuzz_target!(|data: &[u8]| {
    let Some((&sel, bytes)) = data.split_first() else {
        return;
    };
    let format = match (sel >> 4) % 5 {
        0 => None,
        1 => Some(Format::GenericCsv),
        2 => Some(Format::SensorLogger),
        3 => Some(Format::Phyphox),
        _ => Some(Format::Json),
    };
    let opts = ImportOptions {
        format,
        auto_fix: sel & 8 == 0,
        ..ImportOptions::default()
    };
    let files = [InputFile {
        name: NAMES[(sel & 7) as usize % NAMES.len()],
        bytes,
    }];
    if let Ok(imp) = import(&files, &opts) {
        let r = &imp.recording;
        assert!(r.len() >= 2 && r.t.windows(2).all(|w| w[1] > w[0]));
        assert!(r.acc.iter().chain(&r.gyr).all(|v| v.is_finite()));
    }
});
