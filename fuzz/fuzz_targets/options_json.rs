//! `CalibrationOptions::from_json` on arbitrary text: never a panic; every error is
//! `INVALID_OPTIONS` and names the option; accepted options are valid and survive a JSON
//! round trip unchanged.
#![no_main]

use imu_selfcal::options::CalibrationOptions;
use imu_selfcal::ErrorCode;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    match CalibrationOptions::from_json(text) {
        Ok(o) => {
            assert!(o.validate().is_ok());
            let json = serde_json::to_string(&o).expect("options serialise");
            match CalibrationOptions::from_json(&json) {
                Ok(back) => assert_eq!(back, o),
                Err(e) => panic!("round trip failed: {e}"),
            }
        }
        Err(e) => {
            assert_eq!(e.code, ErrorCode::InvalidOptions, "{}", e.message);
            // "options.<path>: …" (reading) or "option `<name>` …" (range checks)
            assert!(e.message.starts_with("option"), "{}", e.message);
        }
    }
});
