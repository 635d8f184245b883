// Every public item says what it is, with units (a crate user reads the docs, not the source).
#![warn(missing_docs)]
//! # imu-selfcal
//!
//! Robust batch self-calibration of the 42 systematic-error parameters of a 9-DoF IMU
//! (accelerometer, gyroscope, magnetometer) from an ordinary recording, and reconstruction of
//! its orientation and trajectory, after J. C. K. Chow, "Statistical sensor fusion of a 9-DoF
//! MEMS IMU for indoor navigation", ISPRS Archives XLII-2/W7, 2017.
//!
//! The crate is plain Rust; the crate `imu-selfcal-wasm` (`wasm/` in the repository) is a thin
//! wasm-bindgen layer over it (the npm package).
//!
//! # Conventions
//!
//! SI units everywhere (s, m, m/s, m/s², rad/s), the magnetic field in µT. The navigation frame
//! is ENU (x east, y north, z up); an accelerometer at rest reads +g upwards. Orientations are
//! Hamilton quaternions `q_ns` ([`glam::DQuat`]) that map sensor vectors into the navigation
//! frame. Note the component order when a quaternion is serialized: glam's serde writes
//! `[x, y, z, w]`, while the JS API and the CSV exports write `w, x, y, z`.
//!
//! # Calibrate, save, apply
//!
//! ```
//! use imu_selfcal::{apply, calibrate, sim, Calibration, CalibrationOptions};
//!
//! fn main() -> Result<(), imu_selfcal::Error> {
//!     // A short simulated recording (phone picked up from a desk, 5 s of motion between two
//!     // 5 s rests). A real one comes from `import::import` (below) or `Recording::new`.
//!     let mut cfg = sim::SimConfig::new(sim::Scenario::PhoneCheck, 1);
//!     cfg.duration_s = Some(5.0);
//!     let recording = sim::simulate(&cfg)?.recording;
//!
//!     // (calibrate_with_progress takes a callback; returning false cancels: CANCELLED)
//!     let result = calibrate(&recording, &CalibrationOptions::default())?;
//!
//!     // What the solver did, and what the user must know (e.g. PRIOR_CONFLICT, ONE_POSE).
//!     let summary = &result.summary;
//!     println!("{} after {} iterations", summary.termination, summary.iterations);
//!     for w in &summary.warnings {
//!         println!("warning {}: {}", w.code, w.message);
//!     }
//!
//!     // The 42 parameters: value and 1σ in `unit`, and whether the motion made them observable.
//!     for p in &result.calibration.parameters {
//!         println!("{:8} {:+.5} ± {:.5} {} observable: {}", p.name, p.value, p.sigma, p.unit, p.observable);
//!     }
//!     assert_eq!(result.calibration.parameters.len(), imu_selfcal::N_PARAMS);
//!
//!     // The navigation, one entry per input sample: time (s), orientation q_ns, position (m, ENU).
//!     let nav = &result.navigation;
//!     let last = nav.t.len() - 1;
//!     println!("t = {:.2} s: q = {:?}, p = {:?} m", nav.t[last], nav.q[last], nav.p[last]);
//!     assert_eq!(nav.p.len(), recording.len());
//!
//!     // Save the calibration and correct another recording of the same sensor with it.
//!     let json = result.calibration.to_json();
//!     let calibration = Calibration::from_json(&json)?;
//!     let other = sim::simulate(&sim::SimConfig { seed: 2, ..cfg })?.recording;
//!     let corrected = apply(&other, &calibration)?;
//!     assert_eq!(corrected.len(), other.len());
//!     Ok(())
//! }
//! ```
//!
//! # Import a file
//!
//! [`import::import`] reads any supported format (generic CSV, Sensor Logger, phyphox, JSON,
//! zips of them) from bytes, converts units to SI and µT (here from the column names'
//! suffixes), and says what it detected and fixed in `report`:
//!
//! ```
//! use imu_selfcal::import::{import, ImportOptions, InputFile};
//!
//! let csv = "t_ms,acc_x_g,acc_y_g,acc_z_g,gyr_x_dps,gyr_y_dps,gyr_z_dps,mag_x_uT,mag_y_uT,mag_z_uT
//! 0,0.01,0.00,1.00,0.1,-0.2,0.0,20.1,5.0,-40.2
//! 10,0.01,0.01,1.00,0.2,-0.1,0.1,20.0,5.1,-40.1
//! 20,0.00,0.01,0.99,0.1,-0.2,0.0,20.2,5.0,-40.0
//! ";
//! // `bytes` would usually be `std::fs::read(path)?`.
//! let file = InputFile { name: "recording.csv", bytes: csv.as_bytes() };
//! let imported = import(&[file], &ImportOptions::default())?;
//! let rec = &imported.recording;
//! assert_eq!(rec.len(), 3);
//! assert!((rec.t[1] - 0.01).abs() < 1e-12); // s
//! assert!((rec.acc[0].z - 9.80665).abs() < 1e-9); // m/s²
//! for line in &imported.report {
//!     println!("{line}");
//! }
//! # Ok::<(), imu_selfcal::Error>(())
//! ```
//!
//! # Errors
//!
//! Every failure is an [`Error`] with a stable [`ErrorCode`] (the same codes as the JS
//! `Error.code`), a message, and where it is known the file, line, column and sample index:
//!
//! ```
//! use imu_selfcal::import::{import, ImportOptions, InputFile};
//! use imu_selfcal::ErrorCode;
//!
//! let csv = "t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,0,9.8,0,0,0\n0.01,0,0,nine,0,0,0\n";
//! let file = InputFile { name: "bad.csv", bytes: csv.as_bytes() };
//! match import(&[file], &ImportOptions::default()) {
//!     Ok(_) => panic!("a cell that is not a number is an error"),
//!     Err(e) => match e.code {
//!         ErrorCode::Parse => {
//!             // PARSE: bad.csv, line 3, column 4: cannot read 'nine' in column 4 ('acc_z') as a number
//!             println!("{e}");
//!             assert_eq!((e.file.as_deref(), e.line, e.column), (Some("bad.csv"), Some(3), Some(4)));
//!         }
//!         other => panic!("unexpected {} ({})", other.as_str(), e.message),
//!     },
//! }
//! ```
//!
//! [`Recording::validate`] is run by [`calibrate`] and [`apply`]: a [`Recording`] whose public
//! fields were changed after [`Recording::new`] is an error naming the sample, not a panic.

pub mod calibration;
pub mod detect;
pub(crate) mod drift;
pub mod error;
pub(crate) mod factors;
pub mod geomag;
pub mod import;
pub mod json_input;
pub(crate) mod mag_axes;
pub mod metrics;
pub(crate) mod navigate;
pub mod options;
pub mod params;
pub mod recording;
pub(crate) mod robust;
pub mod sim;
pub(crate) mod solver;
pub mod strapdown;
mod string_enum;

/// The version of this crate (and of the npm package built from it).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub use calibration::{
    apply, apply_in_place, calibrate, calibrate_owned, calibrate_owned_with_progress,
    calibrate_with_progress, Calibration, CalibrationResult, CalibrationSource, Heading,
    Navigation, ParameterReport, Progress, Stage, Summary, Termination, TRUST_WARNINGS,
};
pub use error::{Error, ErrorCode, Result};
/// The vector and quaternion types of the public API ([`glam::DVec3`], [`glam::DQuat`]),
/// re-exported so that a user's glam is the same version as the crate's.
pub use glam;
/// The options and the types their fields take, so that filling them needs no `options::` path.
pub use options::{
    CalibrationOptions, EarthField, EstimateBlocks, GlrtOptions, InstabilityOptions, LoopClosure,
    NoiseOptions, PriorSigmas, RestOptions,
};
pub use params::{SensorModel, N_PARAMS};
pub use recording::{Recording, Stream, Warning, WarningCode};
