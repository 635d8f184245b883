//! The public calibration API: [`calibrate`] a recording, [`apply`] a saved [`Calibration`]
//! to another one. Results are plain serialisable structs.

use crate::error::{Error, ErrorCode, Result};
use crate::options::CalibrationOptions;
use crate::params::{block_of, param_names, SensorModel, N_PARAMS};
use crate::recording::{Recording, Warning, WarningCode};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Format version of [`Calibration`] JSON.
pub const CALIBRATION_VERSION: u32 = 1;

/// One of the 42 parameters as reported to the user.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterReport {
    /// e.g. `b_g.z`.
    pub name: String,
    /// Block name, e.g. `b_g`.
    pub block: String,
    /// Unit of value and sigma.
    pub unit: String,
    /// Estimated value (in `unit`); equals `Calibration::model.x` at this index.
    pub value: f64,
    /// Posterior standard deviation (1σ).
    pub sigma: f64,
    /// Prior standard deviation.
    pub prior_sigma: f64,
    /// The motion excited this parameter (posterior σ / prior σ ≤ 0.9).
    pub observable: bool,
    /// The parameter was part of the adjustment (false: held at its prior).
    pub estimated: bool,
}

/// Noise levels (per sample) that the adjustment used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseLevels {
    /// m/s²
    pub acc: f64,
    /// rad/s
    pub gyr: f64,
    /// µT
    pub mag: f64,
    /// One flag for the three levels, not one per level: true when at least one of them was
    /// not given in `CalibrationOptions::noise` (it was then estimated from the rest periods,
    /// or without them taken from a consumer-MEMS default), false when all three were given.
    /// Which ones were given, the options say.
    pub estimated: bool,
}

/// A saved calibration: everything needed to correct another recording of the same sensor,
/// or to serve as the prior of a new adjustment.
///
/// Its JSON ([`Calibration::from_json`]) refuses fields it does not know, as the options do: a
/// misspelt one (`"warning"`) would otherwise be dropped without a word.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Format version of the saved calibration ([`CALIBRATION_VERSION`]).
    pub version: u32,
    /// The 42 parameters in X order; the hard iron in µT.
    pub model: SensorModel,
    /// Posterior standard deviation (1σ, the square root of the covariance diagonal) of each
    /// parameter, in the units of `model`; the prior σ for a parameter that was not estimated.
    pub sigma: Vec<f64>,
    /// Per-parameter report (names, units, 1σ, observability).
    pub parameters: Vec<ParameterReport>,
    /// Local gravity the calibration assumed (m/s²).
    pub gravity: f64,
    /// Field magnitude used to normalise the magnetometer (µT); 0 when 6-DoF.
    pub mag_reference_ut: f64,
    /// The noise levels the adjustment used (per sample, at the input rate).
    pub noise: NoiseLevels,
    /// The warnings of the adjustment that say how far this calibration can be trusted
    /// ([`TRUST_WARNINGS`]: e.g. `PRIOR_CONFLICT`, `ONE_POSE`), kept with it so that [`apply`]
    /// repeats them wherever the calibration is used. Absent from files written before them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<Warning>,
    /// The recording it was made from (absent from files written before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<CalibrationSource>,
}

/// What a calibration was made from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSource {
    /// Samples of the recording.
    pub samples: usize,
    /// Its duration (s).
    pub duration_s: f64,
    /// Its median sampling rate (Hz).
    pub rate_hz: f64,
    /// Rest periods found in it.
    pub rest_periods: usize,
    /// Whether it had a magnetometer that the adjustment took in (its result may still leave
    /// it out: `MAG_INCONSISTENT`, `MAG_REJECTED`; the parameters say what was estimated).
    pub magnetometer: bool,
}

/// Codes of the adjustment's warnings that qualify the calibration itself (not only the
/// recording it came from): a calibration saved with one of them carries it ([`Calibration::warnings`]).
pub const TRUST_WARNINGS: &[WarningCode] = &[
    WarningCode::PriorConflict,
    WarningCode::OnePose,
    WarningCode::MagInconsistent,
    WarningCode::MagRejected,
    WarningCode::MagAxes,
    WarningCode::GyroBiasWander,
    WarningCode::AccBiasWander,
    WarningCode::OrientationDrift,
    WarningCode::NoRest,
    WarningCode::LowRate,
    WarningCode::Saturation,
    WarningCode::SensorConstant,
];

impl Calibration {
    /// Build the per-parameter reports from values, sigmas and flags.
    pub fn new(
        model: SensorModel,
        sigma: [f64; N_PARAMS],
        prior_sigma: [f64; N_PARAMS],
        estimated: [bool; N_PARAMS],
        gravity: f64,
        mag_reference_ut: f64,
        noise: NoiseLevels,
    ) -> Calibration {
        let names = param_names();
        let parameters = (0..N_PARAMS)
            .map(|i| {
                let b = block_of(i);
                ParameterReport {
                    name: names[i].clone(),
                    block: b.name.to_string(),
                    unit: b.unit.to_string(),
                    value: model.x[i],
                    sigma: sigma[i],
                    prior_sigma: prior_sigma[i],
                    observable: estimated[i] && sigma[i] <= 0.9 * prior_sigma[i],
                    estimated: estimated[i],
                }
            })
            .collect();
        Calibration {
            version: CALIBRATION_VERSION,
            model,
            sigma: sigma.to_vec(),
            parameters,
            gravity,
            mag_reference_ut,
            noise,
            warnings: Vec::new(),
            source: None,
        }
    }

    /// Parse and check a calibration JSON.
    pub fn from_json(text: &str) -> Result<Calibration> {
        // A byte-order mark (an editor's on Windows) is not part of the JSON
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        // Not JSON at all (a recording given in the calibration's place): said so, not as
        // serde's "expected ident".
        let start = text.trim_start_matches(['\u{feff}', ' ', '\t', '\r', '\n']);
        if !start.is_empty() && !start.starts_with('{') {
            let skipped = &text[..text.len() - start.len()];
            let head: String = start
                .chars()
                .take(30)
                .take_while(|c| *c != '\n' && *c != '\r')
                .collect();
            return Err(Error::new(
                ErrorCode::InvalidCalibration,
                format!(
                    "not a calibration: a calibration is the JSON object (calibration.json) that calibrate writes, and this starts with \"{head}\"{}",
                    if head.contains(',') || head.contains(';') { " (a CSV recording?)" } else { "" }
                ),
            )
            .at_line(1 + skipped.matches('\n').count())
            .at_column(1 + skipped.rsplit('\n').next().map_or(0, |l| l.chars().count())));
        }
        // The version first: a file of another version is said to be one, not reported for
        // the first field this version lacks.
        #[derive(Deserialize)]
        struct Version {
            version: Option<serde_json::Value>,
        }
        if let Ok(Version { version: Some(v) }) = serde_json::from_str::<Version>(text) {
            if v.as_u64() != Some(u64::from(CALIBRATION_VERSION)) {
                return Err(Error::new(
                    ErrorCode::InvalidCalibration,
                    format!(
                        "calibration version {v} is not supported (expected {CALIBRATION_VERSION}): it was written by another release of imu-selfcal"
                    ),
                ));
            }
        }
        let c: Calibration = serde_json::from_str(text).map_err(|e| {
            // serde_json ends its message with " at line L column C": they are reported apart
            let text = e.to_string();
            let reason = text
                .rfind(" at line ")
                .map_or(text.as_str(), |i| &text[..i]);
            Error::new(
                ErrorCode::InvalidCalibration,
                format!("calibration JSON: {reason}"),
            )
            .at_line(e.line())
            .at_column(e.column())
        })?;
        c.check_consistent()?;
        Ok(c)
    }

    /// What applying the calibration needs: finite values in `model.x` and invertible model
    /// matrices. Run by [`apply`] and on `options.prior` by
    /// [`CalibrationOptions::validate`](crate::CalibrationOptions::validate) (a value built or
    /// edited in Rust: `model` is what is applied, the reports only describe it).
    pub fn check_model(&self) -> Result<()> {
        self.checked_matrices().map(drop)
    }

    /// The model's matrices, after the checks of [`Calibration::check_model`].
    pub(crate) fn checked_matrices(&self) -> Result<crate::params::ModelMatrices> {
        if let Some(i) = self.model.x.iter().position(|v| !v.is_finite()) {
            return Err(Error::new(
                ErrorCode::InvalidCalibration,
                format!("parameter {} is not finite", param_names()[i]),
            ));
        }
        self.model.matrices().ok_or_else(|| {
            Error::new(
                ErrorCode::InvalidCalibration,
                "a model matrix (scale, non-orthogonality or soft iron) is singular",
            )
        })
    }

    /// The checks of [`Calibration::from_json`] beyond the JSON's shape: those of
    /// [`Calibration::check_model`], parameter values within ten times the largest prior σ
    /// the options accept (errors no sensor has: a bias of 1e300 was applied as ±1e300), 42
    /// finite σ, a gravity the options accept (9.7–9.9 m/s²), a field magnitude and noise
    /// levels that are finite numbers ≥ 0, and per-parameter reports (when present) that
    /// agree with the model they report on — the file holds each value twice, and one edited
    /// without the other was applied silently from `model.x` (R9).
    pub fn check_consistent(&self) -> Result<()> {
        self.check_model()?;
        let bad = |msg: String| Err(Error::new(ErrorCode::InvalidCalibration, msg));
        let names = param_names();
        for (i, &x) in self.model.x.iter().enumerate() {
            let b = block_of(i);
            let Some(&(_, most, unit)) = crate::options::PRIOR_SIGMA_MAX
                .iter()
                .find(|(name, _, _)| *name == b.name)
            else {
                continue;
            };
            let most = 10.0 * most;
            if x.abs() > most {
                let unit = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                return bad(format!(
                    "model.x[{i}] ({}) is {x:e}{unit}: beyond ±{most}{unit}, an error no sensor has",
                    names[i]
                ));
            }
        }
        if !(self.gravity.is_finite() && (9.7..=9.9).contains(&self.gravity)) {
            return bad(format!(
                "gravity is {}, expected the local gravity in m/s² (9.7–9.9)",
                self.gravity
            ));
        }
        for (name, v, unit) in [
            (
                "mag_reference_ut",
                self.mag_reference_ut,
                "µT; 0 without a magnetometer",
            ),
            ("noise.acc", self.noise.acc, "m/s²"),
            ("noise.gyr", self.noise.gyr, "rad/s"),
            ("noise.mag", self.noise.mag, "µT"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} is {v}, expected a number ≥ 0 ({unit})"));
            }
        }
        if self.sigma.len() != N_PARAMS {
            return bad(format!(
                "sigma holds {} values, expected one per parameter ({N_PARAMS})",
                self.sigma.len()
            ));
        }
        if let Some(i) = self
            .sigma
            .iter()
            .position(|v| !(v.is_finite() && *v >= 0.0))
        {
            return bad(format!(
                "sigma of {} is {}, expected a non-negative number",
                names[i], self.sigma[i]
            ));
        }
        // (a hand-made calibration may leave the reports out: `parameters: []`)
        if !self.parameters.is_empty() {
            if self.parameters.len() != N_PARAMS {
                return bad(format!(
                    "parameters holds {} reports, expected {N_PARAMS} (or none)",
                    self.parameters.len()
                ));
            }
            for (i, p) in self.parameters.iter().enumerate() {
                let x = self.model.x[i];
                if p.name != names[i] {
                    return bad(format!(
                        "parameters[{i}] is named '{}', expected '{}' (the order of model.x)",
                        p.name, names[i]
                    ));
                }
                if (p.value - x).abs() > 1e-9 * x.abs().max(1.0) {
                    return bad(format!(
                        "parameters[{i}] ({}) has the value {}, but model.x[{i}] (the value applied) is {x}: the file was edited in one place only; edit model.x, or both",
                        p.name, p.value
                    ));
                }
            }
        }
        Ok(())
    }

    /// The calibration as pretty-printed JSON (what [`Calibration::from_json`] reads).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("calibration serialises")
    }
}

/// A span of samples (indices at the input rate, end exclusive): a rest period found by the
/// detector (`rest_periods`), or a span where the magnetometer takes no part
/// (`disturbed_spans`: judged disturbed by the GLRT, stuck or spiked).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Span {
    /// First sample (index into the input recording).
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
    /// Time of the first sample (s).
    pub t_start: f64,
    /// Time of the last sample (s).
    pub t_end: f64,
}

/// What the solver did (in the spirit of Ceres' `Solver::Summary`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Gauss–Newton/LM iterations over all stages.
    pub iterations: usize,
    /// Streaming passes over the recording (each O(N)): cost evaluations and linearisations.
    #[serde(default)]
    pub passes: usize,
    /// Of those, the linearisations that kept the previous normal matrix and computed the
    /// gradient only (`CalibrationOptions::reuse_normal_matrix`).
    #[serde(default)]
    pub gradient_only_passes: usize,
    /// The robust cost (Σ ρ of the standardised residuals, dimensionless) at the start of
    /// the adjustment, with the first stage's constraints and weights.
    pub initial_cost: f64,
    /// The robust cost at the solution, with the final constraints and weights: the stages
    /// add constraints and the GLRT removes disturbed spans, so it may exceed `initial_cost`.
    pub final_cost: f64,
    /// Why the solver stopped (its last stage).
    pub termination: Termination,
    /// Wall time of the adjustment (ms), when a clock is available.
    pub time_ms: f64,
    /// Samples of the input.
    pub samples: usize,
    /// Samples the adjustment used (block means above `solver_rate_hz`).
    pub solver_samples: usize,
    /// Number of constraints of each type.
    pub factor_counts: BTreeMap<String, usize>,
    /// Share of each constraint type with a robust weight below 0.5 at the end.
    pub downweighted_fraction: BTreeMap<String, f64>,
    /// Rest periods found.
    pub rest_periods: usize,
    /// Spans the GLRT judged magnetically disturbed, and those where the magnetometer was
    /// stuck (`MAG_STUCK`) or spiked (`MAG_SPIKES`): the magnetometer takes no part there.
    pub disturbed_spans: usize,
    /// GLRT rounds run (each re-adjusts without the spans it found).
    pub glrt_rounds: usize,
    /// How far the calibration's uncertainty lets the integrated orientation drift (deg, 1σ):
    /// the largest over the stretches of motion between rests, from the parameters' covariance
    /// carried through the recording's motion (`ORIENTATION_DRIFT` above 10°). `None` when
    /// there is no motion.
    #[serde(default)]
    pub orientation_drift_deg: Option<f64>,
    /// Non-fatal findings: the recording's own (input validation) and the calibration's —
    /// `NO_REST`, `ONE_POSE` (every rest in one pose: advice for a better recording),
    /// `LOW_RATE`, `LOOP_CLOSURE_SKIPPED`, `LOOP_CLOSURE_REJECTED` (the motion contradicts a
    /// declared closure, which is not applied), `GYRO_BIAS_WANDER`, `ACC_BIAS_WANDER`,
    /// `ORIENTATION_DRIFT` (the gyro is poorly determined: see `orientation_drift_deg`),
    /// `MAG_INCONSISTENT`,
    /// `MAG_REJECTED` (most magnetic updates disagree with the gyro: spikes, a swapped axis;
    /// the gyro is calibrated without the magnetometer, which gives no heading),
    /// `MAG_AXES` (the magnetometer's axes, as written, do not turn with the gyro's and another
    /// reading of them does: it is left out), `FIELD_NOT_EARTH`, `PRIOR_CONFLICT` (the data do
    /// not fit the sensor model: swapped axes, wrong units; the calibration is not to be
    /// trusted).
    pub warnings: Vec<Warning>,
}

/// The navigation solution, one entry per input sample (DESIGN §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Navigation {
    /// Sample times (s), the input's.
    pub t: Vec<f64>,
    /// Orientation of the sensor frame w.r.t. ENU (`q_ns`, sensor → navigation, Hamilton).
    /// Serialized by glam as `[x, y, z, w]`; the JS API and the CSVs write `w, x, y, z`.
    pub q: Vec<DQuat>,
    /// Velocity (m/s, ENU).
    pub v: Vec<DVec3>,
    /// Position (m, ENU, from the start).
    pub p: Vec<DVec3>,
    /// Whether the sample lies in a rest period.
    pub rest: Vec<bool>,
    /// Magnetometer weight in [0, 1]: the robust (Tukey) weight of the sample's shortest
    /// relative magnetic update, 0 where disturbed or absent. In a homogeneous field noise alone
    /// keeps it near 1 − 6/c² + 15/c⁴ (0.76 at the default `tukey_c`), not at 1; without robust
    /// weights it is 1.
    pub mag_weight: Vec<f64>,
    /// What the heading is referred to:
    /// - `absolute`: magnetic north, taken as the direction of the field at `heading_reference`
    ///   (checked against the declared earth field when `options.earth_field` is given);
    /// - `local`: that field is not the earth's (it differs from the declared earth field, or
    ///   its magnitude is outside any earth field's): the heading is consistent over the
    ///   recording but its zero is the local field's direction, not magnetic north;
    /// - `relative`: no magnetometer heading (none, left out as `MAG_AXES`, or rejected as
    ///   `MAG_REJECTED`); the heading at the start is 0.
    pub heading: Heading,
    /// The field the magnetic heading is measured against (`None` without a magnetometer
    /// heading: `heading` is `relative`).
    pub heading_reference: Option<HeadingReference>,
}

/// The field the magnetic heading is measured against: the calibrated field of the first quiet
/// rest period (one whose field samples the adjustment kept, ≥ 80 %; the first second of data
/// when there is none), or with a declared earth field the first quiet rest whose field matches
/// it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadingReference {
    /// Where it was measured: from (s) …
    pub t_start: f64,
    /// … to (s).
    pub t_end: f64,
    /// Its magnitude (µT, calibrated).
    pub magnitude_ut: f64,
    /// Its inclination (deg, positive below the horizon).
    pub inclination_deg: f64,
    /// `Some(true)`: it matches the declared earth field; `Some(false)`: it does not, or its
    /// magnitude is outside any earth field's (20–70 µT); `None`: not checked (no earth field
    /// declared).
    pub is_earth_field: Option<bool>,
}

/// Everything [`calibrate`] returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationResult {
    /// The 42 parameters with their σ (save it with [`Calibration::to_json`]).
    pub calibration: Calibration,
    /// What the adjustment did, and its warnings.
    pub summary: Summary,
    /// The corrected recording (same samples as the input). Its warnings are the input's,
    /// and `MAG_NOT_CALIBRATED` when it has a magnetometer that the adjustment did not
    /// estimate (`use_magnetometer: false`, `MAG_INCONSISTENT`, `MAG_REJECTED`, `MAG_AXES`, a
    /// constant field): that field is corrected by its prior values only, as [`apply`] says.
    pub corrected: Recording,
    /// Orientation, velocity and position per input sample (JS: `trajectory`).
    pub navigation: Navigation,
    /// The rest periods found.
    pub rest_periods: Vec<Span>,
    /// The spans the GLRT judged magnetically disturbed, and those where the magnetometer was
    /// stuck (`MAG_STUCK`) or spiked (`MAG_SPIKES`): the magnetometer takes no part there.
    pub disturbed_spans: Vec<Span>,
}

crate::string_enum::string_enum! {
    /// Why the solver stopped ([`Summary::termination`]; serialised as the string shown).
    #[non_exhaustive]
    pub enum Termination {
        /// A step decreased the robust cost by less than `CalibrationOptions::cost_tolerance`
        /// of it, or (as the quadratic model predicted) by less than
        /// `CalibrationOptions::absolute_cost_tolerance`.
        ConvergedCost => "converged (cost)",
        /// No parameter moved by more than `CalibrationOptions::step_tolerance` prior σ.
        ConvergedStep => "converged (step)",
        /// No damped step decreased the cost.
        ConvergedNoDecrease => "converged (no decrease)",
        /// `CalibrationOptions::max_iterations` ran out.
        MaxIterations => "max iterations",
    }
}

crate::string_enum::string_enum! {
    /// What the heading is referred to ([`Navigation::heading`]; serialised in lower case).
    #[non_exhaustive]
    pub enum Heading {
        /// Magnetic north, taken as the direction of the field at `heading_reference`.
        Absolute => "absolute",
        /// The local field's direction: consistent over the recording, but not magnetic north.
        Local => "local",
        /// No magnetometer heading (none, left out, or rejected): the heading at the start is 0.
        Relative => "relative",
    }
}

/// An empty navigation has no magnetometer.
impl Default for Heading {
    fn default() -> Self {
        Heading::Relative
    }
}

crate::string_enum::string_enum! {
    /// A stage of the calibration as [`Progress`] reports it (serialised in lower case).
    #[non_exhaustive]
    pub enum Stage {
        /// Rest periods and noise levels.
        Detect => "detect",
        /// The adjustment (its stages: rests, magnetometer, inertial, everything), the
        /// re-adjustment after each GLRT round, and, when the magnetometer's consistency test
        /// fails, the inertial-only solve run again from the full solution (so `Solve` may
        /// follow `Glrt`; `fraction` never goes back).
        Solve => "solve",
        /// A GLRT round found new magnetically disturbed spans (`iteration` is the round); the
        /// re-adjustment without them reports `Solve`.
        Glrt => "glrt",
        /// The navigation solution.
        Navigate => "navigate",
        /// Finished.
        Done => "done",
    }
}

/// Progress report passed to the callback of [`calibrate_with_progress`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Progress {
    /// Where the calibration is.
    pub stage: Stage,
    /// Iteration within the stage.
    pub iteration: usize,
    /// The stage's current robust cost (dimensionless).
    pub cost: f64,
    /// Rough overall completion in [0, 1].
    pub fraction: f64,
}

/// Correct a recording with a calibration (out-of-sample use). A magnetometer the calibration
/// did not estimate (made without one, or with it off) is passed through uncorrected, with a
/// `MAG_NOT_CALIBRATED` warning on the result: it would otherwise pass as calibrated. The
/// warnings the calibration was saved with are repeated as `CALIBRATION_WARNINGS`.
/// The recording is checked first ([`Recording::validate`]).
pub fn apply(rec: &Recording, cal: &Calibration) -> Result<Recording> {
    rec.validate()?;
    let mut out = rec.clone();
    correct_in_place(&mut out, cal)?;
    push_apply_warnings(&mut out, cal);
    Ok(out)
}

/// [`apply`] in place: the raw signals of `rec` are replaced by the corrected ones (no copy),
/// with the same warnings. On an error `rec` is left as it was.
pub fn apply_in_place(rec: &mut Recording, cal: &Calibration) -> Result<()> {
    rec.validate()?;
    correct_in_place(rec, cal)?;
    push_apply_warnings(rec, cal);
    Ok(())
}

/// The warnings of [`apply`]: `MAG_NOT_CALIBRATED` and `CALIBRATION_WARNINGS`.
fn push_apply_warnings(out: &mut Recording, cal: &Calibration) {
    push_mag_not_calibrated(out, cal);
    if let Some(w) = made_with_warnings(cal) {
        out.warnings.push(w);
    }
}

/// `MAG_NOT_CALIBRATED` on a recording with a magnetometer corrected by a calibration that did
/// not estimate it: its field would otherwise pass as calibrated. [`apply`]'s, and that of
/// [`calibrate`]'s corrected recording (made with `use_magnetometer: false`, or with the field
/// found inconsistent, rejected or constant).
pub(crate) fn push_mag_not_calibrated(out: &mut Recording, cal: &Calibration) {
    // (a hand-made calibration without the per-parameter reports says nothing: no warning)
    let mag_not_estimated = cal
        .parameters
        .get(crate::params::INERTIAL..)
        .is_some_and(|ps| !ps.is_empty() && ps.iter().all(|p| !p.estimated));
    if out.mag.is_some() && mag_not_estimated {
        out.warnings.push(crate::recording::Warning {
            code: WarningCode::MagNotCalibrated,
            message: "this calibration did not estimate the magnetometer (it was made without one, with it switched off, or found its field inconsistent or rejected it): the magnetometer's samples are corrected by its prior values only, which are no calibration unless options.prior gave one".into(),
            sample: None,
        });
    }
}

/// `CALIBRATION_WARNINGS`: the warnings the calibration was saved with, repeated where it is
/// applied (a calibration flagged `PRIOR_CONFLICT` when it was made is no better on the next
/// recording). Each message is cut to its first sentence.
fn made_with_warnings(cal: &Calibration) -> Option<Warning> {
    if cal.warnings.is_empty() {
        return None;
    }
    let list: Vec<String> = cal
        .warnings
        .iter()
        .map(|w| {
            let first = w.message.split(". ").next().unwrap_or(&w.message);
            // a long first sentence is cut at a word, and says so
            let first = if first.chars().count() > 200 {
                let head: String = first.chars().take(200).collect();
                let cut = head.rfind(' ').unwrap_or(head.len());
                format!("{}…", head[..cut].trim_end_matches([',', ';', ':']))
            } else {
                first.to_string()
            };
            format!("{} ({first})", w.code)
        })
        .collect();
    Some(Warning {
        code: WarningCode::CalibrationWarnings,
        message: format!(
            "the calibration applied was made with {} warning(s), which hold for it wherever it is used: {}",
            list.len(),
            list.join("; ")
        ),
        sample: None,
    })
}

/// The corrected signals in place of the raw ones, nothing else (the calibration's own
/// recording: its warnings are the summary's, not repeated on it; [`calibrate`] adds
/// `MAG_NOT_CALIBRATED` when the magnetometer was not estimated).
pub(crate) fn correct_in_place(rec: &mut Recording, cal: &Calibration) -> Result<()> {
    let mm = cal.checked_matrices()?;
    for (a, w) in rec.acc.iter_mut().zip(rec.gyr.iter_mut()) {
        *a = mm.correct_acc(*a);
        *w = mm.correct_gyr(*w, *a);
    }
    if let Some(m) = rec.mag.as_mut() {
        m.iter_mut().for_each(|y| *y = mm.correct_mag(*y));
    }
    Ok(())
}

/// Calibrate a recording: detection, robust adjustment of the 42 parameters, navigation.
/// [`calibrate_with_progress`] reports progress and can be cancelled.
pub fn calibrate(rec: &Recording, opts: &CalibrationOptions) -> Result<CalibrationResult> {
    calibrate_with_progress(rec, opts, &mut |_| true)
}

/// [`calibrate`] with a progress callback: `progress` is called now and then, with a fraction
/// that never goes back; returning `false` cancels (error code `CANCELLED`).
pub fn calibrate_with_progress(
    rec: &Recording,
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<CalibrationResult> {
    crate::solver::run(rec, opts, &mut monotonic(progress))
}

/// The progress callback with a fraction that never goes back: each solver round counts its
/// own iterations against the iteration limit, so a round that stops early would be followed
/// by a lower figure.
fn monotonic(progress: &mut dyn FnMut(Progress) -> bool) -> impl FnMut(Progress) -> bool + '_ {
    let mut done = 0.0f64;
    move |mut p: Progress| {
        p.fraction = p.fraction.max(done);
        done = p.fraction;
        progress(p)
    }
}

/// [`calibrate`] consuming the recording: its raw signals are overwritten by the corrected
/// ones (`CalibrationResult::corrected`), which saves a copy of the signals (80 bytes per
/// 9-DoF sample) at the peak. Same results.
pub fn calibrate_owned(rec: Recording, opts: &CalibrationOptions) -> Result<CalibrationResult> {
    calibrate_owned_with_progress(rec, opts, &mut |_| true)
}

/// [`calibrate_owned`] with a progress callback, as [`calibrate_with_progress`].
pub fn calibrate_owned_with_progress(
    rec: Recording,
    opts: &CalibrationOptions,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<CalibrationResult> {
    crate::solver::run_owned(rec, opts, &mut monotonic(progress))
}
