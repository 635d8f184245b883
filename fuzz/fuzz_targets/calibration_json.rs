//! `Calibration::from_json` on arbitrary text; an accepted calibration is applied to a small
//! recording and must survive a JSON round trip.
#![no_main]

use glam::DVec3;
use imu_selfcal::{apply, Calibration, Recording};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    if let Ok(c) = Calibration::from_json(text) {
        let back = Calibration::from_json(&c.to_json());
        assert!(back.is_ok(), "round trip failed: {:?}", back.err());
        let n = 8;
        let rec = Recording::new(
            (0..n).map(|i| i as f64 * 0.01).collect(),
            vec![DVec3::new(0.1, 0.2, 9.8); n],
            vec![DVec3::new(0.01, -0.02, 0.03); n],
            Some(vec![DVec3::new(20.0, 1.0, -40.0); n]),
        )
        .expect("valid fixture");
        if let Ok(out) = apply(&rec, &c) {
            assert_eq!(out.len(), n);
        }
    }
});
