//! Every tunable of the calibration in one documented, serialisable struct (VQF style).
//! Each field has its unit and meaning; `CalibrationOptions::default()` is what the product
//! uses. In JSON every field is optional (missing fields take their default).

use crate::error::{Error, ErrorCode, Result};
use crate::recording::STANDARD_GRAVITY;
use serde::{Deserialize, Serialize};

/// White-noise standard deviations per sample. `None` = estimate from the rest periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct NoiseOptions {
    /// Accelerometer noise per sample (m/s²; 1e-7–10: from a navigation-grade accelerometer's
    /// 1e-5 m/s²/√Hz at 1 Hz to a consumer one's 0.01 m/s²/√Hz at 4 kHz, with margin).
    pub acc: Option<f64>,
    /// Gyroscope noise per sample (rad/s; 1e-8–1: from a navigation-grade gyro's 1e-7
    /// rad/s/√Hz at 1 Hz to a consumer one's 0.01 rad/s/√Hz at 4 kHz, with margin; a
    /// tactical-grade 1e-5 rad/s/√Hz at 100 Hz is 7e-5).
    pub gyr: Option<f64>,
    /// Magnetometer noise per sample (µT; 1e-5–100: from 10 pT to twice the earth's field).
    pub mag: Option<f64>,
}

/// The earth's magnetic field where the recording was made, as a geomagnetic model gives it
/// ([`crate::geomag::field_at`] for the place and date): it lets the navigation
/// tell magnetic north from a field that is locally constant but deflected (a desk next to a
/// computer, a steel-framed room). The field the heading is measured against — that of a quiet,
/// undisturbed rest — must match it in magnitude and inclination; if no rest does, the heading
/// is reported as `local` (consistent, but its zero is not magnetic north) with a warning.
/// The intensity and inclination must be given (a default would be a silent guess of the place);
/// the tolerances have defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarthField {
    /// Total intensity F (µT; the earth's lies between about 22 and 67 µT).
    pub magnitude_ut: f64,
    /// Inclination I (deg, positive when the field points below the horizon: the northern
    /// hemisphere).
    pub inclination_deg: f64,
    /// How far the calibrated field's magnitude may differ, relative (0–1, default 0.2).
    /// Generous by default: the magnetometer's common scale factor is not observable from
    /// rotations and stays at its prior.
    #[serde(default = "EarthField::default_magnitude_tolerance")]
    pub magnitude_tolerance: f64,
    /// How far its inclination may differ (deg; 0–90, default 2).
    #[serde(default = "EarthField::default_inclination_tolerance_deg")]
    pub inclination_tolerance_deg: f64,
}

impl EarthField {
    /// Intensity (µT) and inclination (deg), with the default tolerances.
    pub fn new(magnitude_ut: f64, inclination_deg: f64) -> EarthField {
        EarthField {
            magnitude_ut,
            inclination_deg,
            magnitude_tolerance: Self::default_magnitude_tolerance(),
            inclination_tolerance_deg: Self::default_inclination_tolerance_deg(),
        }
    }

    /// From the field as a vector in ENU (µT; x east, y north, z up), with the default
    /// tolerances.
    pub fn from_enu(field: glam::DVec3) -> EarthField {
        let horizontal = (field.x * field.x + field.y * field.y).sqrt();
        EarthField::new(field.length(), (-field.z).atan2(horizontal).to_degrees())
    }

    fn default_magnitude_tolerance() -> f64 {
        0.2
    }

    fn default_inclination_tolerance_deg() -> f64 {
        2.0
    }
}

/// Slowly varying sensor errors that white noise does not describe (in-run bias instability).
/// They matter for the long-window factors (levelling, ZUPT, CUPT): over 30 s a gyro bias
/// wander of 5e-5 rad/s tilts the frame by 0.09° and adds 0.2 m/s to a ZUPT residual, far more
/// than white noise does, and a window factor that is too confident pulls every parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct InstabilityOptions {
    /// Gyro bias instability (rad/s, 1σ over the window). Raised to the change the rests show
    /// when that is larger (`GYRO_BIAS_WANDER` when significant).
    pub gyr_bias: f64,
    /// Accelerometer bias instability (m/s², 1σ over the window). Raised to the change the
    /// rests show along gravity when that is larger (`ACC_BIAS_WANDER` when significant).
    pub acc_bias: f64,
}

impl Default for InstabilityOptions {
    fn default() -> Self {
        InstabilityOptions {
            gyr_bias: 5e-5,
            acc_bias: 2e-3,
        }
    }
}

/// Rest (quasi-static) period detector, SHOE-style (Skog et al. 2010) on variances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct RestOptions {
    /// Sliding window length (s; up to 10, default 0.25).
    pub window_s: f64,
    /// Minimum duration of a rest period (s; up to 3600, default 0.5).
    pub min_duration_s: f64,
    /// Largest accelerometer standard deviation inside a window at rest, per axis (m/s²).
    pub acc_std_max: f64,
    /// Largest gyroscope standard deviation inside a window at rest, per axis (rad/s).
    pub gyr_std_max: f64,
    /// Loose gate on the accelerometer magnitude at rest: |‖f‖ − g| below this (m/s²).
    pub acc_magnitude_gate: f64,
    /// Loose gate on the gyro magnitude at rest (rad/s); generous, the bias is unknown.
    pub gyr_magnitude_gate: f64,
}

impl Default for RestOptions {
    fn default() -> Self {
        RestOptions {
            window_s: 0.25,
            min_duration_s: 0.5,
            acc_std_max: 0.06,
            gyr_std_max: 0.012,
            acc_magnitude_gate: 1.0,
            gyr_magnitude_gate: 0.15,
        }
    }
}

/// Prior standard deviations per parameter block (the L2 regularisation, DESIGN §5 #7). The
/// defaults are the error ranges of consumer MEMS (DESIGN §9) — what is known about the device
/// class before the recording says more. They are always these σ: a previous calibration given
/// as `CalibrationOptions::prior` sets the prior mean only, not its σ (to trust it more,
/// lower these).
/// Units as the blocks: m/s², 1, rad, rad/s, 1, rad, rad/s per m/s², rad, 1, µT.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct PriorSigmas {
    /// Accelerometer bias (m/s², up to 10). Default 0.2.
    pub b_a: f64,
    /// Accelerometer scale factors (1 = 100 %, up to 1). Default 0.02.
    pub s_a: f64,
    /// Accelerometer non-orthogonality (rad, up to 1). Default 0.01.
    pub n_a: f64,
    /// Gyro bias (rad/s, up to 1). Default 0.02 (1.15 °/s).
    pub b_g: f64,
    /// Gyro scale factors (1, up to 1). Default 0.02.
    pub s_g: f64,
    /// Gyro non-orthogonality (rad, up to 1). Default 0.01.
    pub n_g: f64,
    /// Gyro g-sensitivity (rad/s per m/s², up to 0.05). Default 0.0005.
    #[serde(rename = "G_g")]
    pub g_g: f64,
    /// Gyro-to-accelerometer misalignment (rad, up to 1). Default 0.01.
    pub r_g: f64,
    /// Soft iron and magnetometer misalignment (1, up to 1). Default 0.1.
    #[serde(rename = "D_m")]
    pub d_m: f64,
    /// Hard iron (µT, up to 1000). Default 50.
    pub o_m: f64,
}

impl Default for PriorSigmas {
    fn default() -> Self {
        PriorSigmas {
            b_a: 0.2,
            s_a: 0.02,
            n_a: 0.01,
            b_g: 0.02,
            s_g: 0.02,
            n_g: 0.01,
            g_g: 0.0005,
            r_g: 0.01,
            d_m: 0.1,
            o_m: 50.0,
        }
    }
}

impl PriorSigmas {
    /// Sigma of one block by its name (as in [`crate::params::BLOCKS`]); `None` for a name
    /// that is no block's.
    pub fn of_block(&self, name: &str) -> Option<f64> {
        Some(match name {
            "b_a" => self.b_a,
            "s_a" => self.s_a,
            "n_a" => self.n_a,
            "b_g" => self.b_g,
            "s_g" => self.s_g,
            "n_g" => self.n_g,
            "G_g" => self.g_g,
            "r_g" => self.r_g,
            "D_m" => self.d_m,
            "o_m" => self.o_m,
            _ => return None,
        })
    }
}

/// Which blocks are estimated; a block not estimated stays at its prior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct EstimateBlocks {
    /// Accelerometer bias.
    pub b_a: bool,
    /// Accelerometer scale factors.
    pub s_a: bool,
    /// Accelerometer non-orthogonality.
    pub n_a: bool,
    /// Gyro bias.
    pub b_g: bool,
    /// Gyro scale factors.
    pub s_g: bool,
    /// Gyro non-orthogonality.
    pub n_g: bool,
    /// Gyro g-sensitivity.
    #[serde(rename = "G_g")]
    pub g_g: bool,
    /// Gyro-to-accelerometer misalignment.
    pub r_g: bool,
    /// Soft iron and magnetometer misalignment.
    #[serde(rename = "D_m")]
    pub d_m: bool,
    /// Hard iron.
    pub o_m: bool,
}

impl Default for EstimateBlocks {
    fn default() -> Self {
        EstimateBlocks {
            b_a: true,
            s_a: true,
            n_a: true,
            b_g: true,
            s_g: true,
            n_g: true,
            g_g: true,
            r_g: true,
            d_m: true,
            o_m: true,
        }
    }
}

impl EstimateBlocks {
    /// Whether the block of this name (as in [`crate::params::BLOCKS`]) is estimated; `None`
    /// for a name that is no block's.
    pub fn of_block(&self, name: &str) -> Option<bool> {
        Some(match name {
            "b_a" => self.b_a,
            "s_a" => self.s_a,
            "n_a" => self.n_a,
            "b_g" => self.b_g,
            "s_g" => self.s_g,
            "n_g" => self.n_g,
            "G_g" => self.g_g,
            "r_g" => self.r_g,
            "D_m" => self.d_m,
            "o_m" => self.o_m,
            _ => return None,
        })
    }
}

/// A user-declared coordinate update (CUPT, DESIGN §5 #6): the sensor was at the same place at
/// `t_a` (inside or at the end of a rest period) and at `t_b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopClosure {
    /// Time (s) of the first visit; it should lie in a rest period.
    pub t_a: f64,
    /// Time (s) of the return.
    pub t_b: f64,
    /// How well the two places agree (m, 1σ per axis). Default: `cupt_sigma_m`.
    #[serde(default)]
    pub sigma_m: Option<f64>,
}

impl LoopClosure {
    /// Whether both times lie within a recording's time stamps `t` (give or take half a
    /// sample): a closure outside it would be clamped to its first or last sample.
    pub fn within(&self, t: &[f64]) -> bool {
        match (t.first(), t.last()) {
            (Some(&t0), Some(&t1)) => {
                let half = if t.len() > 1 {
                    0.5 * (t1 - t0) / (t.len() - 1) as f64
                } else {
                    0.0
                };
                self.t_a >= t0 - half && self.t_b <= t1 + half
            }
            _ => false,
        }
    }
}

/// GLRT for gradual magnetic disturbances (DESIGN §6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct GlrtOptions {
    /// Sliding window (s).
    pub window_s: f64,
    /// False-alarm probability of the χ² test per window.
    pub p_value: f64,
    /// Maximum number of re-adjustment rounds.
    pub max_rounds: usize,
    /// Largest change (deg) of the dip — the angle between field and gravity — across a window
    /// while the sensor is quasi-static. In a locally homogeneous field the dip is constant
    /// whatever the motion; a field that turns as the sensor moves through it (a magnet, a
    /// steel cabinet) changes it, even when the gyro could be bent to explain the rotation.
    pub dip_tolerance_deg: f64,
    /// Largest relative change of the field magnitude across a window (means of its first and
    /// last quarter). In a homogeneous field the magnitude is constant whatever the motion; a
    /// field that turns with the motion — which a bent gyro could follow — changes it too.
    pub magnitude_tolerance: f64,
}

impl Default for GlrtOptions {
    fn default() -> Self {
        GlrtOptions {
            window_s: 1.0,
            p_value: 0.001,
            max_rounds: 3,
            dip_tolerance_deg: 2.0,
            magnitude_tolerance: 0.04,
        }
    }
}

/// All options of [`crate::calibrate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[serde(deny_unknown_fields)]
pub struct CalibrationOptions {
    /// Local gravity (m/s²).
    pub gravity: f64,
    /// Noise levels; missing ones are estimated from the rest periods.
    #[serde(deserialize_with = "crate::json_input::object::one")]
    pub noise: NoiseOptions,
    /// Bias instability, for the noise of the long-window factors.
    #[serde(deserialize_with = "crate::json_input::object::one")]
    pub instability: InstabilityOptions,
    /// Rest detector.
    #[serde(deserialize_with = "crate::json_input::object::one")]
    pub rest: RestOptions,
    /// Spans of the relative magnetic updates (s). Default: 0.01 s and 0.1 s ("100 Hz and 10 Hz").
    /// Each from 0.00025 s (one sample at the highest supported rate, 4 kHz) to 10 s. The
    /// adjustment rounds each to a whole number of its sample intervals, at least one: at
    /// 40 Hz both 0.01 s and 0.02 s are one interval (0.025 s), and spans that round alike
    /// count once. A span not shorter than the recording is an error of `calibrate`. At least
    /// one span is needed while the magnetometer is used; with `use_magnetometer: false` the
    /// list may be empty.
    pub mag_spans_s: Vec<f64>,
    /// How much the field's direction may differ between the places of two consecutive rest
    /// periods (rad): the noise floor of the rest-to-rest magnetic factor, which compares the
    /// field's direction at the two rests through the gyro's rotation between them (the
    /// heading counterpart of levelling). The factor widens itself by the difference it sees in
    /// the field's dip, and leaves out rests whose fields differ by more than 10 % in magnitude
    /// or 0.1 rad in dip (put down somewhere else).
    pub rest_mag_tolerance: f64,
    /// Use the magnetometer at all (false = 6-DoF calibration).
    pub use_magnetometer: bool,
    /// Robust weights (Huber/Tukey) and GLRT; false = plain least squares (for comparisons).
    pub robust: bool,
    /// Huber threshold (standardised residual; 0.1 up to `tukey_c`, default 1.345).
    pub huber_k: f64,
    /// Tukey threshold (standardised residual; 2–100, default 4.685: below 2 it rejects a
    /// good share of residuals that are plain noise).
    pub tukey_c: f64,
    /// The Huber warm-up before Tukey (DESIGN §6): at most this many Gauss–Newton/LM
    /// iterations of the magnetometer stage, which fits the magnetometer's blocks alone under
    /// Huber (plain least squares with `robust: false`) with the gyro held at the rests'
    /// calibration; the full adjustment then puts the magnetometer under Tukey. 1–1000, and at
    /// most `max_iterations` are run.
    pub huber_warmup_iterations: usize,
    /// Maximum Gauss–Newton/LM iterations per GLRT round.
    pub max_iterations: usize,
    /// Stop when the relative cost change falls below this.
    pub cost_tolerance: f64,
    /// Stop, too, when the cost (Σ ρ(u) over the standardised residuals u; ½ Σ u² without
    /// robust losses) falls by less than this and the quadratic model predicted a decrease
    /// below this as well. A damped or clipped LM step `s` has a predicted decrease of at least
    /// `½ sᵀHs` (H: the stage's normal matrix), so in that last step no parameter moved by more
    /// than `√(2 · this)` of its σ under H: 0.045 σ at the default 1e-3. It decides where the
    /// cost is small: the rest factors alone (the first stage), 6-DoF recordings, and the
    /// inertial-only reference stage (costs of 1–5). There the relative tolerance asks for far
    /// more: the 60-min walk's inertial-only stage took six iterations, the last three moving
    /// it by at most 0.015, 0.009 and 0.005 σ. 0 = the relative tolerance alone.
    pub absolute_cost_tolerance: f64,
    /// Stop when the largest step, in prior sigmas, falls below this.
    pub step_tolerance: f64,
    /// An LM trial that the quadratic model predicts to converge (cost decrease below
    /// `cost_tolerance` of the cost, or below `absolute_cost_tolerance`) keeps the normal
    /// matrix of the pass before it and accumulates the gradient only, which halves its cost;
    /// its covariance is then one small step old.
    /// false = accumulate the normal matrix in every pass.
    pub reuse_normal_matrix: bool,
    /// GLRT settings.
    #[serde(deserialize_with = "crate::json_input::object::one")]
    pub glrt: GlrtOptions,
    /// Prior standard deviations.
    #[serde(deserialize_with = "crate::json_input::object::one")]
    pub prior_sigma: PriorSigmas,
    /// Prior mean: a previous calibration, else zero. Read as the calibration object or as its
    /// JSON text (what `calibrationJson` / `calibration.json` hold), checked as
    /// [`crate::Calibration::from_json`] checks it. Only its values are taken: the prior σ
    /// stay `prior_sigma`'s (its posterior σ are not used).
    #[serde(deserialize_with = "calibration_object_or_text")]
    pub prior: Option<Box<crate::calibration::Calibration>>,
    /// Blocks to estimate.
    #[serde(deserialize_with = "crate::json_input::object::one")]
    pub estimate: EstimateBlocks,
    /// User-declared loop closures.
    #[serde(deserialize_with = "crate::json_input::object::list")]
    pub loop_closures: Vec<LoopClosure>,
    /// The recording ends where it started (adds a loop closure from the first to the last rest).
    pub returns_to_start: bool,
    /// Default σ of a loop closure (m, per axis).
    pub cupt_sigma_m: f64,
    /// Block-average faster recordings to about this rate for the adjustment (Hz); 0 = never,
    /// else 20–4000 Hz.
    pub solver_rate_hz: f64,
    /// The earth's field at the place of the recording, to check that the magnetic heading
    /// is referred to magnetic north (`None`: not checked; the heading is referred to the field
    /// of the first undisturbed rest, which is magnetic north only if that field is the earth's).
    #[serde(deserialize_with = "crate::json_input::object::option")]
    pub earth_field: Option<EarthField>,
}

/// The largest prior σ of each block (name as in [`crate::params::BLOCKS`], unit): errors no
/// IMU has (a 1-g bias, 100 % scale, a 57°/s gyro bias, 1000 µT of hard iron).
pub(crate) const PRIOR_SIGMA_MAX: [(&str, f64, &str); 10] = [
    ("b_a", 10.0, "m/s²"),
    ("s_a", 1.0, ""),
    ("n_a", 1.0, "rad"),
    ("b_g", 1.0, "rad/s"),
    ("s_g", 1.0, ""),
    ("n_g", 1.0, "rad"),
    ("G_g", 0.05, "rad/s per m/s²"),
    ("r_g", 1.0, "rad"),
    ("D_m", 1.0, ""),
    ("o_m", 1000.0, "µT"),
];

/// A number for a message: in exponent notation when very small or large (`1e-300`, not 300
/// zeros).
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The noise levels `NoiseOptions` accepts (per sample; m/s², rad/s, µT): see its fields.
const NOISE_ACC_RANGE: (f64, f64) = (1e-7, 10.0);
const NOISE_GYR_RANGE: (f64, f64) = (1e-8, 1.0);
const NOISE_MAG_RANGE: (f64, f64) = (1e-5, 100.0);

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            gravity: STANDARD_GRAVITY,
            noise: NoiseOptions::default(),
            instability: InstabilityOptions::default(),
            rest: RestOptions::default(),
            mag_spans_s: vec![0.01, 0.1],
            rest_mag_tolerance: 0.01,
            use_magnetometer: true,
            robust: true,
            huber_k: 1.345,
            tukey_c: 4.685,
            huber_warmup_iterations: 15,
            max_iterations: 30,
            cost_tolerance: 1e-5,
            absolute_cost_tolerance: 1e-3,
            step_tolerance: 1e-4,
            reuse_normal_matrix: true,
            glrt: GlrtOptions::default(),
            prior_sigma: PriorSigmas::default(),
            prior: None,
            estimate: EstimateBlocks::default(),
            loop_closures: Vec::new(),
            returns_to_start: false,
            cupt_sigma_m: 0.10,
            solver_rate_hz: 100.0,
            earth_field: None,
        }
    }
}

impl CalibrationOptions {
    /// Read options from JSON text (a partial object: missing fields take their defaults) and
    /// check them (`INVALID_OPTIONS`). An unknown or misspelt field is an error, not ignored.
    /// Errors of the JSON itself (syntax, an unknown field, a wrong type, a document that is
    /// not an object) name the field by its path and give the line and column; the range
    /// checks of [`CalibrationOptions::validate`], run on the values read, name the field but
    /// have no line or column.
    pub fn from_json(text: &str) -> Result<CalibrationOptions> {
        let o: CalibrationOptions = crate::json_input::parse(
            text,
            "options",
            crate::error::ErrorCode::InvalidOptions,
            crate::json_input::Source::Text,
        )?;
        o.validate()?;
        Ok(o)
    }

    /// Check ranges; the error names the offending field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, why: String| {
            Err(Error::new(
                ErrorCode::InvalidOptions,
                format!("option `{field}` {why}"),
            ))
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(pos(self.gravity) && (9.7..=9.9).contains(&self.gravity)) {
            return bad(
                "gravity",
                format!(
                    "must be the local gravity in m/s^2 (9.7–9.9), got {}",
                    self.gravity
                ),
            );
        }
        for (name, v) in [
            ("noise.acc", self.noise.acc),
            ("noise.gyr", self.noise.gyr),
            ("noise.mag", self.noise.mag),
        ] {
            if let Some(v) = v {
                if !pos(v) {
                    return bad(name, format!("must be a positive number, got {v}"));
                }
            }
        }
        // Per sample, beyond any sensor's (the fields' docs): 1e-300 or 1e9 gave weights of
        // 1e600 or nothing at all.
        for (name, v, (lo, hi), unit) in [
            ("noise.acc", self.noise.acc, NOISE_ACC_RANGE, "m/s²"),
            ("noise.gyr", self.noise.gyr, NOISE_GYR_RANGE, "rad/s"),
            ("noise.mag", self.noise.mag, NOISE_MAG_RANGE, "µT"),
        ] {
            if let Some(v) = v.filter(|v| !(lo..=hi).contains(v)) {
                return bad(
                    name,
                    format!(
                        "must be a noise level per sample from {} to {} {unit}, got {}",
                        num(lo),
                        num(hi),
                        num(v)
                    ),
                );
            }
        }
        if self.mag_spans_s.is_empty() && self.use_magnetometer {
            // The magnetometer's noise and its GLRT are those of the first span.
            return bad(
                "mag_spans_s",
                "must hold at least one span in seconds while the magnetometer is used (default [0.01, 0.1]); to calibrate without the magnetometer, set use_magnetometer: false".to_string(),
            );
        }
        let shortest = 1.0 / crate::recording::limits::MAX_RATE_HZ;
        for (i, &s) in self.mag_spans_s.iter().enumerate() {
            if !(s.is_finite() && (shortest..=10.0).contains(&s)) {
                return bad(
                    &format!("mag_spans_s[{i}]"),
                    format!(
                        "must be a span from {shortest} s (one sample at the highest supported rate, {} Hz) to 10 s, got {}",
                        crate::recording::limits::MAX_RATE_HZ,
                        num(s)
                    ),
                );
            }
        }
        for (name, v) in [
            ("rest.window_s", self.rest.window_s),
            ("rest.min_duration_s", self.rest.min_duration_s),
            ("rest.acc_std_max", self.rest.acc_std_max),
            ("rest.gyr_std_max", self.rest.gyr_std_max),
            ("rest.acc_magnitude_gate", self.rest.acc_magnitude_gate),
            ("rest.gyr_magnitude_gate", self.rest.gyr_magnitude_gate),
            ("huber_k", self.huber_k),
            ("tukey_c", self.tukey_c),
            ("cupt_sigma_m", self.cupt_sigma_m),
            ("rest_mag_tolerance", self.rest_mag_tolerance),
            ("instability.gyr_bias", self.instability.gyr_bias),
            ("instability.acc_bias", self.instability.acc_bias),
            ("glrt.window_s", self.glrt.window_s),
            ("glrt.dip_tolerance_deg", self.glrt.dip_tolerance_deg),
            ("glrt.magnitude_tolerance", self.glrt.magnitude_tolerance),
            ("cost_tolerance", self.cost_tolerance),
            ("step_tolerance", self.step_tolerance),
        ] {
            if !pos(v) {
                return bad(name, format!("must be a positive number, got {v}"));
            }
        }
        for (name, v, most, unit) in [
            ("rest.window_s", self.rest.window_s, 10.0, " s"),
            (
                "rest.min_duration_s",
                self.rest.min_duration_s,
                3600.0,
                " s",
            ),
        ] {
            if v > most {
                return bad(
                    name,
                    format!(
                        "must be a positive number up to {most}{unit}, got {}",
                        num(v)
                    ),
                );
            }
        }
        if !(2.0..=100.0).contains(&self.tukey_c) {
            return bad(
                "tukey_c",
                format!(
                    "must be a standardised residual from 2 to 100 (default 4.685), got {}",
                    num(self.tukey_c)
                ),
            );
        }
        if !(0.1..=self.tukey_c).contains(&self.huber_k) {
            return bad(
                "huber_k",
                format!(
                    "must be a standardised residual from 0.1 up to tukey_c ({}), got {}",
                    self.tukey_c,
                    num(self.huber_k)
                ),
            );
        }
        if !(self.glrt.p_value > 0.0 && self.glrt.p_value < 0.5) {
            return bad(
                "glrt.p_value",
                format!("must lie in (0, 0.5), got {}", self.glrt.p_value),
            );
        }
        if let Some(e) = &self.earth_field {
            if !(e.magnitude_ut.is_finite() && (15.0..=80.0).contains(&e.magnitude_ut)) {
                return bad(
                    "earth_field.magnitude_ut",
                    format!(
                        "must be the earth's field intensity in µT (15–80), got {}",
                        e.magnitude_ut
                    ),
                );
            }
            if !(e.inclination_deg.is_finite() && e.inclination_deg.abs() <= 90.0) {
                return bad(
                    "earth_field.inclination_deg",
                    format!(
                        "must be an angle from -90 to 90 deg, got {}",
                        e.inclination_deg
                    ),
                );
            }
            for (name, v) in [
                ("earth_field.magnitude_tolerance", e.magnitude_tolerance),
                (
                    "earth_field.inclination_tolerance_deg",
                    e.inclination_tolerance_deg,
                ),
            ] {
                if !pos(v) {
                    return bad(name, format!("must be a positive number, got {v}"));
                }
            }
            for (name, v, most, unit) in [
                (
                    "earth_field.magnitude_tolerance",
                    e.magnitude_tolerance,
                    1.0,
                    "",
                ),
                (
                    "earth_field.inclination_tolerance_deg",
                    e.inclination_tolerance_deg,
                    90.0,
                    " deg",
                ),
            ] {
                if v > most {
                    return bad(
                        name,
                        format!(
                            "must be a positive number up to {most}{unit}, got {}",
                            num(v)
                        ),
                    );
                }
            }
        }
        let a = self.absolute_cost_tolerance;
        if !(a.is_finite() && a >= 0.0) {
            return bad(
                "absolute_cost_tolerance",
                format!("must be a number ≥ 0 (0 = off), got {a}"),
            );
        }
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return bad(
                "max_iterations",
                format!("must be 1–1000, got {}", self.max_iterations),
            );
        }
        if self.huber_warmup_iterations == 0 || self.huber_warmup_iterations > 1000 {
            return bad(
                "huber_warmup_iterations",
                format!("must be 1–1000, got {}", self.huber_warmup_iterations),
            );
        }
        // 0 switches the block averaging off; below 20 Hz the strapdown between blocks no
        // longer follows hand or body motion (R8: 1 Hz was accepted and gave an 87° heading,
        // 0.001 Hz failed as "only 0 samples after block averaging").
        let r = self.solver_rate_hz;
        if !(r.is_finite() && (r == 0.0 || (20.0..=4000.0).contains(&r))) {
            return bad(
                "solver_rate_hz",
                format!("must be 0 (no block averaging) or 20–4000 Hz, got {r}"),
            );
        }
        // The upper bounds are errors no IMU has (a 1-g bias, 100 % scale, a 57°/s gyro bias,
        // 1000 µT of hard iron): a prior wider than that leaves the normal equations
        // numerically singular, with negative variances (R8: 1e6 gave σ = 0 on 12 parameters).
        for &(block, most, unit) in PRIOR_SIGMA_MAX.iter() {
            let name = format!("prior_sigma.{block}");
            let v = self.prior_sigma.of_block(block).unwrap_or(f64::NAN);
            if !(pos(v) && v <= most) {
                let unit = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                return bad(
                    &name,
                    format!("must be a positive number up to {most}{unit}, got {v}"),
                );
            }
        }
        // A prior set from Rust skips `from_json`'s checks: a NaN or singular one failed as
        // "the model matrices became singular during the adjustment" (R9).
        if let Some(p) = &self.prior {
            if let Err(e) = p.check_model() {
                return bad(
                    "prior",
                    format!("is not a usable calibration: {}", e.message),
                );
            }
        }
        for (i, lc) in self.loop_closures.iter().enumerate() {
            if !(lc.t_a.is_finite() && lc.t_b.is_finite() && lc.t_b > lc.t_a) {
                return bad(
                    &format!("loop_closures[{i}]"),
                    format!("needs finite t_a < t_b, got {} and {}", lc.t_a, lc.t_b),
                );
            }
            if let Some(s) = lc.sigma_m {
                if !pos(s) {
                    return bad(
                        &format!("loop_closures[{i}].sigma_m"),
                        format!("must be positive, got {s}"),
                    );
                }
            }
        }
        Ok(())
    }
}

/// `prior`: a calibration object, its JSON text, or null.
fn calibration_object_or_text<'de, D>(
    d: D,
) -> std::result::Result<Option<Box<crate::calibration::Calibration>>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    use serde::de::Error as _;
    let text = match serde_json::Value::deserialize(d)? {
        serde_json::Value::Null => return Ok(None),
        // A file name is the likely mistake (R5: `"prior": "x.selfcal/calibration.json"`):
        // this library reads no files, so say what it takes instead.
        serde_json::Value::String(s) if !s.trim_start().starts_with('{') => {
            return Err(D::Error::custom(format!(
                "expected a calibration (its object or its JSON text), got the string {:?}: a file \
                 name is not read here; give the file's content (the CLI: `calibrate --prior FILE`)",
                s.chars().take(60).collect::<String>()
            )));
        }
        serde_json::Value::String(s) => s,
        v @ serde_json::Value::Object(_) => v.to_string(),
        other => {
            let kind = match other {
                serde_json::Value::Bool(_) => "a boolean",
                serde_json::Value::Number(_) => "a number",
                _ => "an array",
            };
            return Err(D::Error::custom(format!(
                "expected a calibration (its object or its JSON text), got {kind}"
            )));
        }
    };
    // Its own line and column would point into text the user may not have written as such:
    // the message says what is wrong.
    crate::calibration::Calibration::from_json(&text)
        .map(|c| Some(Box::new(c)))
        .map_err(|e| D::Error::custom(format!("not a usable calibration: {}", e.message)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priors_wider_than_any_imu_and_useless_solver_rates_are_refused() {
        // (R8: prior σ 1e6 gave σ = 0 on 12 parameters; solver_rate_hz 1 an 87° heading)
        let mut o = CalibrationOptions::default();
        o.prior_sigma.b_a = 1e6;
        let e = o.validate().unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidOptions);
        assert!(
            e.message.contains("prior_sigma.b_a") && e.message.contains("up to 10 m/s²"),
            "{e}"
        );
        o.prior_sigma.b_a = 10.0;
        assert!(o.validate().is_ok());
        for (rate, ok) in [
            (0.0, true),
            (20.0, true),
            (100.0, true),
            (1.0, false),
            (0.001, false),
            (5000.0, false),
        ] {
            let o = CalibrationOptions {
                solver_rate_hz: rate,
                ..Default::default()
            };
            assert_eq!(o.validate().is_ok(), ok, "{rate}");
        }
        let p = PriorSigmas::default();
        for b in crate::params::BLOCKS.iter() {
            assert!(p.of_block(b.name).is_some(), "{}", b.name);
            assert!(
                EstimateBlocks::default().of_block(b.name).is_some(),
                "{}",
                b.name
            );
        }
        assert_eq!(p.of_block("b_A"), None);
    }

    #[test]
    fn defaults_validate_and_roundtrip_json() {
        let o = CalibrationOptions::default();
        o.validate().unwrap();
        let s = serde_json::to_string(&o).unwrap();
        let back: CalibrationOptions = serde_json::from_str(&s).unwrap();
        assert_eq!(o, back);
        // partial JSON takes defaults for the rest
        let p: CalibrationOptions =
            serde_json::from_str(r#"{"gravity": 9.81, "rest": {"min_duration_s": 1.0}}"#).unwrap();
        assert_eq!(p.gravity, 9.81);
        assert_eq!(p.rest.min_duration_s, 1.0);
        assert_eq!(p.rest.window_s, RestOptions::default().window_s);
        // A number with more digits than a double holds reads to the nearest double, so that
        // options written back read the same (serde_json's fast float parsing was one ulp off
        // here; found by the options_json fuzz target).
        let o = CalibrationOptions::from_json(r#"{"gravity": 9.8882888888888888888888}"#).unwrap();
        assert_eq!(o.gravity, 9.888288888888889);
        let again = CalibrationOptions::from_json(&serde_json::to_string(&o).unwrap()).unwrap();
        assert_eq!(again, o);
    }

    #[test]
    fn invalid_options_name_the_field() {
        let o = CalibrationOptions {
            gravity: 98.0,
            ..Default::default()
        };
        let e = o.validate().unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidOptions);
        assert!(e.message.contains("gravity"));
        let mut o = CalibrationOptions::default();
        o.noise.gyr = Some(-1.0);
        assert!(o.validate().unwrap_err().message.contains("noise.gyr"));
        // No magnetic span: the solver indexed the first one and panicked.
        let o = CalibrationOptions {
            mag_spans_s: vec![],
            ..Default::default()
        };
        let e = o.validate().unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidOptions);
        assert!(
            e.message.contains("mag_spans_s") && e.message.contains("use_magnetometer"),
            "{e}"
        );
    }

    #[test]
    fn values_no_sensor_or_robust_loss_has_are_refused_with_their_range() {
        let refused = |f: &dyn Fn(&mut CalibrationOptions), field: &str, range: &str| {
            let mut o = CalibrationOptions::default();
            f(&mut o);
            let e = o.validate().expect_err(field);
            assert_eq!(e.code, ErrorCode::InvalidOptions);
            assert!(
                e.message.contains(&format!("`{field}`")) && e.message.contains(range),
                "{field}: {e}"
            );
        };
        refused(
            &|o| o.huber_k = 10.0,
            "huber_k",
            "up to tukey_c (4.685), got 10",
        );
        refused(
            &|o| {
                o.huber_k = 10.0;
                o.tukey_c = 0.1;
            },
            "tukey_c",
            "from 2 to 100 (default 4.685), got 0.1",
        );
        refused(
            &|o| o.tukey_c = 1e-9,
            "tukey_c",
            "from 2 to 100 (default 4.685), got 1e-9",
        );
        refused(&|o| o.huber_k = 1e-9, "huber_k", "from 0.1");
        refused(
            &|o| o.noise.acc = Some(1e9),
            "noise.acc",
            "from 1e-7 to 10 m/s², got 1e9",
        );
        refused(
            &|o| o.noise.gyr = Some(1e-300),
            "noise.gyr",
            "from 1e-8 to 1 rad/s, got 1e-300",
        );
        refused(&|o| o.noise.mag = Some(1e3), "noise.mag", "to 100 µT");
        refused(
            &|o| o.rest.window_s = 1e6,
            "rest.window_s",
            "up to 10 s, got 1e6",
        );
        refused(
            &|o| o.rest.min_duration_s = 1e6,
            "rest.min_duration_s",
            "up to 3600 s",
        );
        refused(
            &|o| {
                o.earth_field = Some(EarthField {
                    magnitude_tolerance: 1e9,
                    ..EarthField::new(49.0, 65.0)
                })
            },
            "earth_field.magnitude_tolerance",
            "up to 1, got 1e9",
        );
        refused(
            &|o| {
                o.earth_field = Some(EarthField {
                    inclination_tolerance_deg: 1e9,
                    ..EarthField::new(49.0, 65.0)
                })
            },
            "earth_field.inclination_tolerance_deg",
            "up to 90 deg",
        );
        refused(
            &|o| o.mag_spans_s = vec![0.01, 1e-9],
            "mag_spans_s[1]",
            "from 0.00025 s (one sample at the highest supported rate, 4000 Hz) to 10 s, got 1e-9",
        );
        refused(
            &|o| o.mag_spans_s = vec![11.0],
            "mag_spans_s[0]",
            "to 10 s, got 11",
        );
        // what a real sensor has is accepted: a tactical-grade gyro (1e-5 rad/s/√Hz) at 1 Hz
        // and a cheap one (0.01) at 4 kHz, the bounds themselves, Huber = Tukey
        let fine: [fn(&mut CalibrationOptions); 7] = [
            |o| o.noise.gyr = Some(7e-6),
            |o| o.noise.gyr = Some(0.45),
            |o| o.noise.acc = Some(1e-5),
            |o| o.noise.mag = Some(0.001),
            |o| o.rest.window_s = 10.0,
            |o| o.huber_k = o.tukey_c,
            |o| o.mag_spans_s = vec![0.00025, 10.0],
        ];
        for f in fine {
            let mut o = CalibrationOptions::default();
            f(&mut o);
            o.validate().unwrap();
        }
    }

    #[test]
    fn no_magnetic_span_is_fine_without_the_magnetometer() {
        // it was refused with the advice to set use_magnetometer: false, which was set
        let o = CalibrationOptions::from_json(r#"{"mag_spans_s": [], "use_magnetometer": false}"#)
            .unwrap();
        assert!(o.mag_spans_s.is_empty());
        let e = CalibrationOptions::from_json(r#"{"mag_spans_s": []}"#).unwrap_err();
        assert!(
            e.message.contains("while the magnetometer is used")
                && e.message.contains("set use_magnetometer: false"),
            "{e}"
        );
        // and calibrate runs with it (the solver has no span to index)
        let mut cfg = crate::sim::SimConfig::new(crate::sim::Scenario::PhoneCheck, 1);
        cfg.duration_s = Some(5.0);
        let rec = crate::sim::simulate(&cfg).unwrap().recording;
        let r = crate::calibrate(&rec, &o).unwrap();
        assert!(r.calibration.parameters[crate::params::INERTIAL..]
            .iter()
            .all(|p| !p.estimated));
    }

    #[test]
    fn the_prior_is_a_calibration_object_or_its_json_text() {
        use crate::calibration::{Calibration, NoiseLevels};
        let mut model = crate::params::SensorModel::default();
        model.x[0] = 0.05;
        let cal = Calibration::new(
            model,
            [0.01; crate::N_PARAMS],
            [0.02; crate::N_PARAMS],
            [true; crate::N_PARAMS],
            9.81,
            48.0,
            NoiseLevels {
                acc: 0.02,
                gyr: 0.002,
                mag: 0.3,
                estimated: true,
            },
        );
        let text = cal.to_json();
        // the text, as `calibrationJson` and calibration.json hold it
        let as_text = serde_json::json!({ "prior": text }).to_string();
        let o = CalibrationOptions::from_json(&as_text).unwrap();
        assert_eq!(o.prior.as_ref().unwrap().model.x[0], 0.05);
        // the object
        let as_object = format!(r#"{{"prior": {text}}}"#);
        let o2 = CalibrationOptions::from_json(&as_object).unwrap();
        assert_eq!(o2.prior, o.prior);
        // null: no prior
        assert_eq!(
            CalibrationOptions::from_json(r#"{"prior": null}"#)
                .unwrap()
                .prior,
            None
        );
        // neither: said so, briefly (the old message repeated the whole text)
        for (json, want) in [
            (r#"{"prior": 3}"#, "got a number"),
            (
                r#"{"prior": "{\"version\": 1"}"#,
                "not a usable calibration",
            ),
            (
                r#"{"prior": "w.selfcal/calibration.json"}"#,
                "got the string \"w.selfcal/calibration.json\": a file name is not read here",
            ),
        ] {
            let e = CalibrationOptions::from_json(json).unwrap_err();
            assert_eq!(e.code, ErrorCode::InvalidOptions);
            assert!(
                e.message.contains("prior") && e.message.contains(want),
                "{e}"
            );
            assert!(e.message.len() < 300, "{e}");
        }
    }

    #[test]
    fn a_declared_earth_field_is_checked_and_read_from_json() {
        // nT instead of µT, a tesla fraction, an inclination beyond the pole
        for (json, field) in [
            (
                r#"{"earth_field": {"magnitude_ut": 48500, "inclination_deg": 68}}"#,
                "earth_field.magnitude_ut",
            ),
            (
                r#"{"earth_field": {"magnitude_ut": 4.85e-5, "inclination_deg": 68}}"#,
                "earth_field.magnitude_ut",
            ),
            (
                r#"{"earth_field": {"magnitude_ut": 48.5, "inclination_deg": 120}}"#,
                "earth_field.inclination_deg",
            ),
            (
                r#"{"earth_field": {"magnitude_ut": 48.5, "inclination_deg": 68, "inclination_tolerance_deg": 0}}"#,
                "earth_field.inclination_tolerance_deg",
            ),
        ] {
            let o: CalibrationOptions = serde_json::from_str(json).unwrap();
            let e = o.validate().unwrap_err();
            assert!(e.message.contains(field), "{json}: {}", e.message);
        }
        // the intensity and the inclination have no default: a guess of the place would be silent
        let e = serde_json::from_str::<CalibrationOptions>(
            r#"{"earth_field": {"magnitude_ut": 48.5}}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("inclination_deg"), "{e}");
        let o: CalibrationOptions = serde_json::from_str(
            r#"{"earth_field": {"magnitude_ut": 49.6, "inclination_deg": 68.2}}"#,
        )
        .unwrap();
        o.validate().unwrap();
        let e = o.earth_field.unwrap();
        assert_eq!(
            (
                e.magnitude_ut,
                e.inclination_deg,
                e.inclination_tolerance_deg
            ),
            (49.6, 68.2, 2.0)
        );
        // from an ENU vector: 20 µT north, 40 µT down
        let e = EarthField::from_enu(glam::DVec3::new(0.0, 20.0, -40.0));
        assert!(
            (e.magnitude_ut - 44.721).abs() < 1e-3 && (e.inclination_deg - 63.435).abs() < 1e-3
        );
    }
}
