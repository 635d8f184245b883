//! A validated 9-DoF (or 6-DoF) recording on one time base, and resampling of asynchronous
//! per-sensor streams (as phones deliver them) onto a uniform time base.
//!
//! Units inside: seconds, m/s², rad/s, µT.

use crate::error::{Error, ErrorCode, Result};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), the default local gravity.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Plausibility limits used by [`Recording::new`].
pub mod limits {
    /// Lowest supported sampling rate (Hz).
    pub const MIN_RATE_HZ: f64 = 1.0;
    /// Highest supported sampling rate (Hz).
    pub const MAX_RATE_HZ: f64 = 4000.0;
    /// The median accelerometer magnitude must lie in this range (m/s²): catches data in g.
    pub const ACC_MEDIAN_RANGE: (f64, f64) = (4.0, 40.0);
    /// No accelerometer axis may exceed this (m/s², 50 g): phones and watches measure ±8–16 g
    /// (±32 g at most), so a reading beyond it is a corrupt value, which would wreck the
    /// calibration (one cell of 10⁶ in BROAD 05 put its orientation 82° off).
    pub const ACC_MAX: f64 = 50.0 * super::STANDARD_GRAVITY;
    /// No gyro axis may exceed this (rad/s, ≈ 2900 °/s): catches deg/s passed as rad/s (and
    /// corrupt values: phones and watches measure ±35 rad/s at most).
    pub const GYR_MAX: f64 = 50.0;
    /// At most this many samples beyond [`GYR_MAX`] are taken for corrupt values, not for a
    /// gyro in deg/s (whose every fast turn exceeds it, for many samples): the importers do
    /// not convert the unit on their evidence, and the error says which they look like.
    pub const GYR_SPIKES_MAX: usize = 2;
    /// The median gyro magnitude above this (rad/s) is implausible for human motion.
    pub const GYR_MEDIAN_MAX: f64 = 8.0;
    /// The median magnetometer magnitude must lie in this range (µT): catches Gauss, mG, nT.
    pub const MAG_MEDIAN_RANGE: (f64, f64) = (5.0, 1000.0);
    /// A median magnetometer magnitude above this (µT) is accepted with a `MAG_MAGNITUDE`
    /// warning: milligauss passed as µT lands here (the importers' unit check uses 150 too).
    pub const MAG_MEDIAN_SUSPECT_UT: f64 = 150.0;
}

/// Largest ratio of resampled samples to the samples of the longest input stream in
/// [`Recording::from_streams`].
const MAX_RESAMPLE_FACTOR: usize = 100;

crate::string_enum::string_enum! {
    /// What a [`Warning`] is about: a stable code, serialised in SCREAMING_SNAKE_CASE (the JS
    /// `WarningCode`). Codes never change meaning once released; a later version may add some,
    /// so a `match` outside this crate ends with a `_` arm.
    #[non_exhaustive]
    pub enum WarningCode {
        /// A code this library does not emit, kept as it was written: from a recording or a
        /// calibration made elsewhere or by a later version. (Compared, hashed and ordered by
        /// its string, so `Other("ONE_POSE".into()) == OnePose`; deserialising and
        /// `WarningCode::from(&str)` give the named variant.)
        other Other(String),
        /// A gap in the time stamps: an interval over ten median intervals and over 50 ms
        /// ([`is_gap`]).
        Gap => "GAP",
        /// Streams on their own time bases were resampled onto one.
        Resampled => "RESAMPLED",
        /// The magnetometer's median magnitude is far above the earth's field (milligauss given
        /// as µT, or a large hard iron).
        MagMagnitude => "MAG_MAGNITUDE",
        /// The magnetometer reads one value throughout (it is left out).
        MagConstant => "MAG_CONSTANT",
        /// The magnetometer holds one value over stretches (those take no part).
        MagStuck => "MAG_STUCK",
        /// The accelerometer or the gyro reads one value throughout.
        SensorConstant => "SENSOR_CONSTANT",
        /// Samples at a sensor's range limit (clipped).
        Saturation => "SATURATION",
        /// Sensor events without a value were dropped (the JS capture).
        EventsDropped => "EVENTS_DROPPED",
        /// No rest period was found.
        NoRest => "NO_REST",
        /// Every rest is in one pose: advice for a better recording.
        OnePose => "ONE_POSE",
        /// Sampled below about 25 Hz: the integration of walking or hand motion is inaccurate.
        LowRate => "LOW_RATE",
        /// A declared loop closure could not be used (outside the recording, not at rest, …).
        LoopClosureSkipped => "LOOP_CLOSURE_SKIPPED",
        /// The motion contradicts a declared loop closure, which is not applied.
        LoopClosureRejected => "LOOP_CLOSURE_REJECTED",
        /// The gyro bias changes between rests more than assumed.
        GyroBiasWander => "GYRO_BIAS_WANDER",
        /// The accelerometer bias changes between rests more than assumed (seen along gravity).
        AccBiasWander => "ACC_BIAS_WANDER",
        /// The calibration's uncertainty lets the integrated orientation drift far between two
        /// rests (`Summary::orientation_drift_deg`): the gyro is poorly determined.
        OrientationDrift => "ORIENTATION_DRIFT",
        /// The magnetometer's field disagrees with the gyro and accelerometer.
        MagInconsistent => "MAG_INCONSISTENT",
        /// Most relative magnetic updates disagree with the gyro (spikes, a swapped axis).
        MagRejected => "MAG_REJECTED",
        /// Magnetometer samples jump away from their neighbours and back (spikes); they are not
        /// used.
        MagSpikes => "MAG_SPIKES",
        /// The magnetometer's axes, as written, do not turn with the gyro's; another reading of
        /// them does. It is left out.
        MagAxes => "MAG_AXES",
        /// The field the heading is measured against is not the earth's (its magnitude, or the
        /// declared earth field): the heading is `local`.
        FieldNotEarth => "FIELD_NOT_EARTH",
        /// The data do not fit the sensor model (swapped axes, wrong units, a drifting bias).
        PriorConflict => "PRIOR_CONFLICT",
        /// The calibration applied did not estimate the magnetometer, which is corrected by its
        /// prior values only.
        MagNotCalibrated => "MAG_NOT_CALIBRATED",
        /// The calibration applied was made with trust warnings, which hold wherever it is used.
        CalibrationWarnings => "CALIBRATION_WARNINGS",
    }
}

/// A problem that does not stop processing but that the user should know about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Warning {
    /// What it is about (serialised as its stable code, e.g. `GAP`, `ONE_POSE`).
    pub code: WarningCode,
    /// What was found, for a person (may be reworded between releases).
    pub message: String,
    /// 0-based sample index, when it concerns one sample.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample: Option<usize>,
}

/// Validated, time-ordered IMU samples. Build with [`Recording::new`] (arrays on one time
/// base) or [`Recording::from_streams`] (one stream per sensor, each with its timestamps).
/// Deserializing one (serde) runs the same checks. The fields are public for reading; after
/// changing them, [`Recording::validate`] says whether the value is still a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RecordingFields")]
pub struct Recording {
    /// Sample times (s), strictly increasing.
    pub t: Vec<f64>,
    /// Accelerometer (specific force, m/s²): reads +g upwards at rest.
    pub acc: Vec<DVec3>,
    /// Gyroscope (rad/s).
    pub gyr: Vec<DVec3>,
    /// Magnetometer (µT), absent for a 6-DoF recording.
    pub mag: Option<Vec<DVec3>>,
    /// Non-fatal findings of validation (gaps, jitter, …).
    #[serde(default)]
    pub warnings: Vec<Warning>,
}

/// One sensor's samples with their own timestamps (s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stream {
    /// Sample times (s), strictly increasing.
    pub t: Vec<f64>,
    /// One value per time, in the sensor's SI unit (m/s², rad/s) or µT.
    pub v: Vec<DVec3>,
}

/// Whether an interval `dt` (s) between two samples is a gap, with `dt_med` the median
/// interval: longer than 10 intervals and than 50 ms. Nothing is known of the motion in it.
pub fn is_gap(dt: f64, dt_med: f64) -> bool {
    dt > 10.0 * dt_med && dt > 0.05
}

/// Median (NaN for an empty input); O(n) by selection.
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    v[mid]
}

fn check_finite(name: &str, v: &[DVec3], problems: &mut Vec<Error>) {
    let mut bad = v.iter().enumerate().filter(|(_, x)| !x.is_finite());
    if let Some((i, x)) = bad.next() {
        let axis = ["x", "y", "z"][(0..3).find(|&k| !x[k].is_finite()).unwrap_or(0)];
        let more = bad.count();
        let tail = if more > 0 {
            format!(" ({more} more samples of {name} are not finite)")
        } else {
            String::new()
        };
        problems.push(
            Error::new(
                ErrorCode::NonFinite,
                format!(
                    "{name}.{axis} is {} at sample {i}{tail}",
                    x[(0..3).find(|&k| !x[k].is_finite()).unwrap_or(0)]
                ),
            )
            .at_sample(i),
        );
    }
}

/// The structural part of the checks: at least 2 samples, equal lengths, finite values,
/// strictly increasing time (what every computation needs; corrected signals, whose values
/// need not look like a raw sensor's, are checked with this only).
fn check_structure(t: &[f64], acc: &[DVec3], gyr: &[DVec3], mag: Option<&[DVec3]>) -> Result<()> {
    let mut problems: Vec<Error> = Vec::new();
    let n = t.len();
    if n < 2 {
        return Err(Error::new(
            ErrorCode::TooFewSamples,
            format!("a recording needs at least 2 samples, got {n}"),
        ));
    }
    for (name, len) in [("acc", acc.len()), ("gyr", gyr.len())]
        .into_iter()
        .chain(mag.as_ref().map(|m| ("mag", m.len())))
    {
        if len != n {
            problems.push(Error::new(
                ErrorCode::LengthMismatch,
                format!("{name} has {len} samples but the time base has {n}"),
            ));
        }
    }
    if !problems.is_empty() {
        return Err(combine(problems));
    }
    if let Some(i) = t.iter().position(|x| !x.is_finite()) {
        problems.push(
            Error::new(
                ErrorCode::NonFinite,
                format!("time is {} at sample {i}", t[i]),
            )
            .at_sample(i),
        );
    }
    check_finite("acc", acc, &mut problems);
    check_finite("gyr", gyr, &mut problems);
    if let Some(m) = &mag {
        check_finite("mag", m, &mut problems);
    }
    if let Some(i) = (1..n).find(|&i| t[i] <= t[i - 1]) {
        let what = if t[i] == t[i - 1] {
            "repeats"
        } else {
            "goes backwards from"
        };
        problems.push(
            Error::new(
                ErrorCode::NonMonotonicTime,
                format!(
                    "time {what} {:.6} s to {:.6} s at sample {i}; timestamps must be strictly increasing",
                    t[i - 1],
                    t[i]
                ),
            )
            .at_sample(i),
        );
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(combine(problems))
    }
}

/// The first sample with an axis beyond `limit` in magnitude, and how many there are.
fn beyond(v: &[DVec3], limit: f64) -> Option<(usize, usize)> {
    let over = |w: &DVec3| w.abs().max_element() > limit;
    let first = v.iter().position(over)?;
    Some((first, v[first..].iter().filter(|w| over(w)).count()))
}

/// The axis of `v` largest in magnitude ("x", "y" or "z") and its value as written (a corrupt
/// cell is quoted as it is, not rounded to 0.1).
fn largest_axis(v: DVec3) -> (&'static str, f64) {
    let a = v.abs();
    if a.x >= a.y && a.x >= a.z {
        ("x", v.x)
    } else if a.y >= a.z {
        ("y", v.y)
    } else {
        ("z", v.z)
    }
}

/// ", and N more samples" after the first of `count`.
fn others(count: usize) -> String {
    match count {
        0 | 1 => String::new(),
        2 => " (and 1 more sample)".into(),
        n => format!(" (and {} more samples)", n - 1),
    }
}

/// The checks of [`Recording::new`]: every problem found is reported (the returned error is
/// the first one, and its message lists the others); on success, the warnings.
/// `warn`: also look for what only warns (costly ones: the spike test); `validate` needs only
/// the errors.
fn check(
    t: &[f64],
    acc: &[DVec3],
    gyr: &[DVec3],
    mag: Option<&[DVec3]>,
    warn: bool,
) -> Result<Vec<Warning>> {
    check_structure(t, acc, gyr, mag)?;
    let mut problems: Vec<Error> = Vec::new();
    let mut warnings = Vec::new();
    let dts: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let dt_med = median(dts.clone());
    let rate = 1.0 / dt_med;
    // (with a relative tolerance: 4000 Hz stamps gave a median rate of 4000.000…1 Hz, R8)
    if !(limits::MIN_RATE_HZ * (1.0 - 1e-9)..=limits::MAX_RATE_HZ * (1.0 + 1e-9)).contains(&rate) {
        problems.push(Error::new(
            ErrorCode::BadSampling,
            format!(
                "median sampling rate is {rate:.3} Hz; supported range is {}–{} Hz (are the timestamps in seconds?)",
                limits::MIN_RATE_HZ,
                limits::MAX_RATE_HZ
            ),
        ));
    }
    if let Some(i) = dts.iter().position(|&d| is_gap(d, dt_med)) {
        let count = dts.iter().filter(|&&d| is_gap(d, dt_med)).count();
        warnings.push(Warning {
            code: WarningCode::Gap,
            message: format!(
                "{count} gap(s) in the time base; the first is {:.3} s long after sample {i} (median interval {:.4} s)",
                dts[i], dt_med
            ),
            sample: Some(i),
        });
    }
    // Units: medians are robust to motion and a few spikes.
    let acc_med = median(acc.iter().map(|a| a.length()).collect());
    if !(limits::ACC_MEDIAN_RANGE.0..=limits::ACC_MEDIAN_RANGE.1).contains(&acc_med) {
        let hint = if (0.4..4.0).contains(&acc_med) {
            " — it looks like the accelerometer is in g; multiply by 9.80665"
        } else {
            ""
        };
        problems.push(Error::new(
            ErrorCode::ImplausibleUnits,
            format!(
                "median accelerometer magnitude is {acc_med:.4}, expected about 9.81 m/s^2{hint}"
            ),
        ));
    }
    // (only where the median is plausible: a unit's error is the one to give, not thousands of
    // "corrupt values")
    let acc_median_ok =
        (limits::ACC_MEDIAN_RANGE.0..=limits::ACC_MEDIAN_RANGE.1).contains(&acc_med);
    if let Some((i, count)) = beyond(acc, limits::ACC_MAX).filter(|_| acc_median_ok) {
        let (axis, v) = largest_axis(acc[i]);
        problems.push(
            Error::new(
                ErrorCode::ImplausibleUnits,
                format!(
                    "the accelerometer's {axis} axis reads {v} m/s^2 at sample {i}, beyond ±{:.0} m/s^2 (50 g, far beyond the ±8–16 g a phone or watch measures): a corrupt value{}",
                    limits::ACC_MAX,
                    others(count)
                ),
            )
            .at_sample(i),
        );
    }
    let gyr_med = median(gyr.iter().map(|w| w.length()).collect());
    if let Some((i, count)) = beyond(gyr, limits::GYR_MAX) {
        let (axis, v) = largest_axis(gyr[i]);
        let why = if count <= limits::GYR_SPIKES_MAX {
            format!(
                ": a corrupt value{} (a gyro in deg/s exceeds it at every fast turn; if it is in deg/s, say so: gyr_unit dps)",
                others(count)
            )
        } else {
            format!(" ({count} samples) — is it in deg/s?")
        };
        problems.push(
            Error::new(
                ErrorCode::ImplausibleUnits,
                format!(
                    "the gyroscope's {axis} axis reads {v} rad/s at sample {i}, beyond ±{} rad/s{why}",
                    limits::GYR_MAX
                ),
            )
            .at_sample(i),
        );
    } else if gyr_med > limits::GYR_MEDIAN_MAX {
        problems.push(Error::new(
            ErrorCode::ImplausibleUnits,
            format!("median gyroscope magnitude is {gyr_med:.2} rad/s — is it in deg/s?"),
        ));
    }
    if let Some(m) = &mag {
        let mag_med = median(m.iter().map(|v| v.length()).collect());
        if !(limits::MAG_MEDIAN_RANGE.0..=limits::MAG_MEDIAN_RANGE.1).contains(&mag_med) {
            let hint = if mag_med < 5.0 {
                " — Gauss? (1 G = 100 uT)"
            } else if mag_med < 1e4 {
                " — milligauss? (1 mG = 0.1 uT)"
            } else {
                " — nanotesla? (1 nT = 0.001 uT)"
            };
            problems.push(Error::new(
                ErrorCode::ImplausibleUnits,
                format!("median magnetometer magnitude is {mag_med:.3}, expected 5–1000 uT{hint}"),
            ));
        }
        // Earth's field is 25–65 µT; indoors the median stays well below 150 µT. Above
        // that the data are accepted (strong local fields exist) but most likely in
        // milligauss (10× µT), which the range check above cannot tell apart.
        if mag_med > limits::MAG_MEDIAN_SUSPECT_UT && mag_med <= limits::MAG_MEDIAN_RANGE.1 {
            warnings.push(Warning {
                code: WarningCode::MagMagnitude,
                message: format!(
                    "median magnetometer magnitude is {mag_med:.1} uT, far above Earth's 25–65 uT — milligauss? (1 mG = 0.1 uT)"
                ),
                sample: None,
            });
        }
        let runs = stuck_runs(m, t);
        if m.iter().all(|v| *v == m[0]) {
            warnings.push(Warning {
                code: WarningCode::MagConstant,
                message: "the magnetometer never changes; it will not be used".into(),
                sample: None,
            });
        } else if let Some(&(a, b)) = runs.first() {
            let total: usize = runs.iter().map(|(a, b)| b - a).sum();
            warnings.push(Warning {
                code: WarningCode::MagStuck,
                message: format!(
                    "the magnetometer repeats one value from {:.2} s to {:.2} s ({} samples){}: stuck or dropped out; {} samples ({:.0} % of the recording) in such stretches are not used",
                    t[a],
                    t[b - 1],
                    b - a,
                    if runs.len() > 1 {
                        format!(", and in {} more stretches", runs.len() - 1)
                    } else {
                        String::new()
                    },
                    total,
                    100.0 * total as f64 / t.len() as f64
                ),
                sample: Some(a),
            });
        }
        let spikes = if warn {
            mag_spikes(t, gyr, m)
        } else {
            Vec::new()
        };
        if let Some(&first) = spikes.first() {
            warnings.push(Warning {
                code: WarningCode::MagSpikes,
                message: format!(
                    "the magnetometer jumps away from its neighbours and back (spikes, or a strong magnet passed close by) at {} samples ({:.2} % of the recording; the first at {:.2} s, sample {first}): they are not used",
                    spikes.len(),
                    100.0 * spikes.len() as f64 / t.len() as f64,
                    t[first]
                ),
                sample: Some(first),
            });
        }
    }
    if !problems.is_empty() {
        return Err(combine(problems));
    }
    for (name, v) in [("accelerometer", &acc), ("gyroscope", &gyr)] {
        if v.iter().all(|x| *x == v[0]) {
            warnings.push(Warning {
                code: WarningCode::SensorConstant,
                message: format!("the {name} never changes (stuck sensor?)"),
                sample: None,
            });
        }
    }
    saturation_warnings(acc, gyr, &mut warnings);
    Ok(warnings)
}

/// A recording as serialized, before its checks ([`Recording`]'s serde form).
#[derive(Deserialize)]
struct RecordingFields {
    t: Vec<f64>,
    acc: Vec<DVec3>,
    gyr: Vec<DVec3>,
    mag: Option<Vec<DVec3>>,
    /// Kept as written (they may hold an importer's findings that the checks cannot repeat),
    /// with the checks' own added where their code is missing (as the wasm layer does).
    warnings: Option<Vec<Warning>>,
}

impl TryFrom<RecordingFields> for Recording {
    type Error = Error;
    fn try_from(f: RecordingFields) -> Result<Recording> {
        let mut rec = Recording::new(f.t, f.acc, f.gyr, f.mag)?;
        if let Some(mut given) = f.warnings {
            // (R10: a file written before MAG_STUCK existed loaded without it)
            for w in rec.warnings.drain(..) {
                if !given.iter().any(|g| g.code == w.code) {
                    given.push(w);
                }
            }
            rec.warnings = given;
        }
        Ok(rec)
    }
}

impl Recording {
    /// Validate and build a recording. Every problem found is reported: the returned error is
    /// the first one, and its message lists how many others there are and what they are.
    pub fn new(
        t: Vec<f64>,
        acc: Vec<DVec3>,
        gyr: Vec<DVec3>,
        mag: Option<Vec<DVec3>>,
    ) -> Result<Recording> {
        let warnings = check(&t, &acc, &gyr, mag.as_deref(), true)?;
        Ok(Recording {
            t,
            acc,
            gyr,
            mag,
            warnings,
        })
    }

    /// Check a recording as [`Recording::new`] does: lengths, finite values, strictly
    /// increasing time, sampling rate and units. Its fields are public, so a recording
    /// changed after it was built (or deserialized from JSON that `new` never saw) may no
    /// longer be valid; [`calibrate`](crate::calibrate) and [`apply`](crate::apply) call this
    /// first, so that such a value is an error that names the sample, not a panic or a
    /// result of NaNs.
    pub fn validate(&self) -> Result<()> {
        check(&self.t, &self.acc, &self.gyr, self.mag.as_deref(), false).map(|_| ())
    }

    /// The structural part of [`Recording::validate`] only (sample counts, finite values,
    /// increasing time), for signals that need not look raw: corrected ones, a baseline.
    pub fn validate_structure(&self) -> Result<()> {
        check_structure(&self.t, &self.acc, &self.gyr, self.mag.as_deref())
    }

    /// Resample asynchronous streams onto one uniform time base by linear interpolation.
    /// The base spans the interval covered by every stream; `rate_hz` defaults to the median
    /// rate of the gyroscope stream. Nothing is invented where a stream has no value:
    /// - no sample is made inside a gap ([`is_gap`]) of the accelerometer or gyroscope stream
    ///   longer than 12 intervals of the base: the base keeps the gap (the recording's `GAP`
    ///   warning), which the calibration never bridges;
    /// - a magnetometer without values for over [`MAX_MAG_HOLD_S`] on end within the other two
    ///   streams' span (outside their gaps) is left out (6-DoF), rather than interpolated over;
    ///   one that starts later or ends earlier than they do is cut to when that is at most
    ///   [`MAX_MAG_CUT_S`] and [`MAX_MAG_CUT_SHARE`] of their span (or at most
    ///   [`MAX_MAG_HOLD_S`]), and left out beyond;
    /// - what the common span leaves out of a stream (over half a second) is said.
    ///
    /// Each of these is a `RESAMPLED` warning of the result.
    pub fn from_streams(
        acc: &Stream,
        gyr: &Stream,
        mag: Option<&Stream>,
        rate_hz: Option<f64>,
    ) -> Result<Recording> {
        let streams: Vec<(&str, &Stream)> = [("acc", acc), ("gyr", gyr)]
            .into_iter()
            .chain(mag.map(|m| ("mag", m)))
            .collect();
        for (name, s) in &streams {
            if s.t.len() != s.v.len() {
                return Err(Error::new(
                    ErrorCode::LengthMismatch,
                    format!(
                        "{name} stream has {} timestamps but {} samples",
                        s.t.len(),
                        s.v.len()
                    ),
                ));
            }
            if s.t.len() < 2 {
                return Err(Error::new(
                    ErrorCode::TooFewSamples,
                    format!("{name} stream has {} samples, need at least 2", s.t.len()),
                ));
            }
            if let Some(i) = s.t.iter().position(|x| !x.is_finite()) {
                return Err(Error::new(
                    ErrorCode::NonFinite,
                    format!("{name} stream time is not finite at sample {i}"),
                )
                .at_sample(i));
            }
            // (before the interpolation spreads it to two samples of the base, neither of
            // them the stream's)
            if let Some(i) = s.v.iter().position(|v| !v.is_finite()) {
                let axis = ["x", "y", "z"][s.v[i]
                    .to_array()
                    .iter()
                    .position(|c| !c.is_finite())
                    .unwrap_or(0)];
                return Err(Error::new(
                    ErrorCode::NonFinite,
                    format!(
                        "{name} stream value {name}.{axis} is not finite at its sample {i} (t = {:.6} s)",
                        s.t[i]
                    ),
                )
                .at_sample(i));
            }
            if let Some(i) = (1..s.t.len()).find(|&i| s.t[i] <= s.t[i - 1]) {
                return Err(Error::new(
                    ErrorCode::NonMonotonicTime,
                    format!(
                        "{name} stream time is not strictly increasing at sample {i} ({:.6} s after {:.6} s)",
                        s.t[i],
                        s.t[i - 1]
                    ),
                )
                .at_sample(i));
            }
        }
        let mut notes: Vec<String> = Vec::new();
        // the span of the accelerometer and gyroscope, which the magnetometer must cover
        let (t0, t1) = span_of(&streams[..2]);
        if t1 <= t0 {
            return Err(Error::new(
                ErrorCode::BadSampling,
                format!("the sensor streams do not overlap in time ({t0:.3} s .. {t1:.3} s)"),
            ));
        }
        let rate = match rate_hz {
            Some(r) if r.is_finite() && r > 0.0 => r,
            Some(r) => {
                return Err(Error::new(
                    ErrorCode::InvalidOptions,
                    format!("resampling rate must be a positive number of Hz, got {r}"),
                ))
            }
            None => 1.0 / median(gyr.t.windows(2).map(|w| w[1] - w[0]).collect()),
        };
        // The rate and the length are checked before anything is allocated: a few samples
        // with far-apart (or wrongly scaled) timestamps must not ask for gigabytes.
        if !(limits::MIN_RATE_HZ..=limits::MAX_RATE_HZ).contains(&rate) {
            return Err(Error::new(
                ErrorCode::BadSampling,
                format!(
                    "resampling rate is {rate:.3} Hz; supported range is {}–{} Hz (are the timestamps in seconds?)",
                    limits::MIN_RATE_HZ,
                    limits::MAX_RATE_HZ
                ),
            ));
        }
        // The accelerometer's and gyroscope's gaps: no sample inside. (12 intervals: the
        // base's gap is then over 10, a GAP of the recording's own checks.)
        let mut holes: Vec<(f64, f64, &str, usize)> = Vec::new();
        for (name, s) in &streams[..2] {
            let med = median(s.t.windows(2).map(|w| w[1] - w[0]).collect());
            for (i, w) in s.t.windows(2).enumerate() {
                let d = w[1] - w[0];
                if is_gap(d, med) && d > 12.0 / rate && w[1] > t0 && w[0] < t1 {
                    holes.push((w[0], w[1], name, i));
                }
            }
        }
        if let Some(&first) = holes.first() {
            let longest = holes
                .iter()
                .fold(first, |a, &b| if b.1 - b.0 > a.1 - a.0 { b } else { a });
            let mut names: Vec<&str> = holes.iter().map(|h| h.2).collect();
            names.sort_unstable();
            names.dedup();
            let names: Vec<&str> = names.into_iter().map(sensor_word).collect();
            notes.push(format!(
                "no sample is made in the {} gap(s) of the {} stream{}, where {} no value (the longest {:.3} s in the {} stream after its sample {}): the time base has a gap there",
                holes.len(),
                names.join(" and "),
                if names.len() > 1 { "s" } else { "" },
                if names.len() > 1 { "they have" } else { "it has" },
                longest.1 - longest.0,
                sensor_word(longest.2),
                longest.3
            ));
        }
        // merged into disjoint intervals, for one pass over the base
        holes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64)> = Vec::with_capacity(holes.len());
        for h in holes {
            match merged.last_mut() {
                Some(m) if h.0 <= m.1 => m.1 = m.1.max(h.1),
                _ => merged.push((h.0, h.1)),
            }
        }
        let holes = merged;
        // The magnetometer must have values wherever the base has samples (not in its gaps);
        // a late start or an early end is cut off the others when it is small.
        let mag = mag.filter(|m| {
            let ((hold, at), cut) = without_value(m, t0, t1, &holes);
            let (what, why) = if hold > MAX_MAG_HOLD_S {
                (
                    format!("has no value for {hold:.3} s from t = {at:.3} s within"),
                    "a field would be invented there",
                )
            } else if cut > MAX_MAG_HOLD_S
                && (cut > MAX_MAG_CUT_S || cut > MAX_MAG_CUT_SHARE * (t1 - t0))
            {
                (
                    format!(
                        "covers {:.3}–{:.3} s, {cut:.3} s less than",
                        m.t[0],
                        m.t[m.t.len() - 1]
                    ),
                    "cutting them to it would lose over 5 s or 10 % of them",
                )
            } else {
                return true;
            };
            notes.push(format!(
                "the magnetometer stream {what} the {t0:.3}–{t1:.3} s the accelerometer and gyroscope streams cover: {why}, so the recording is made without the magnetometer (6-DoF); to calibrate it, cut the other streams to where it has values"
            ));
            false
        });
        let streams: Vec<(&str, &Stream)> = streams
            .into_iter()
            .filter(|(name, _)| *name != "mag" || mag.is_some())
            .collect();
        let (t0, t1) = span_of(&streams);
        for (name, s) in &streams {
            let (before, after) = (t0 - s.t[0], s.t[s.t.len() - 1] - t1);
            if before > 0.5 || after > 0.5 {
                let which = if before > 0.5 && after > 0.5 {
                    format!("first {before:.3} s and last {after:.3} s")
                } else if before > 0.5 {
                    format!("first {before:.3} s")
                } else {
                    format!("last {after:.3} s")
                };
                notes.push(format!(
                    "the {} stream's {which} are outside the {t0:.3}–{t1:.3} s every stream covers: not used",
                    sensor_word(name)
                ));
            }
        }
        // The span is a whole number of intervals more often than not (3.99 s at 100 Hz), and
        // its product with the rate may land a hair below (398.99999999999994): the last
        // sample would be lost to the floor without the tolerance.
        let n_f = ((t1 - t0) * rate + 1e-6).floor() + 1.0;
        // less the base samples strictly inside a gap (a, b): i with t0 + i/rate in (a, b)
        let inside: f64 = holes
            .iter()
            .map(|&(a, b)| {
                let first = (((a - t0) * rate).floor() + 1.0).max(0.0);
                let last = (((b - t0) * rate).ceil() - 1.0).min(n_f - 1.0);
                (last - first + 1.0).max(0.0)
            })
            .sum();
        let n_f = n_f - inside;
        let n_in = streams.iter().map(|(_, s)| s.t.len()).max().unwrap_or(0);
        // Upsampling by up to 100× (e.g. a 40 Hz stream onto 4 kHz) is allowed; more means
        // the streams are mostly gaps.
        let n_max = (n_in.saturating_mul(MAX_RESAMPLE_FACTOR)).clamp(10_000, 200_000_000);
        if !n_f.is_finite() || n_f > n_max as f64 {
            let (gap, name, at) = streams
                .iter()
                .flat_map(|(name, s)| {
                    s.t.windows(2)
                        .enumerate()
                        .map(move |(i, w)| (w[1] - w[0], *name, i))
                })
                .fold((0.0, "acc", 0), |a, b| if b.0 > a.0 { b } else { a });
            return Err(Error::new(
                ErrorCode::BadSampling,
                format!(
                    "resampling {:.3} s at {rate:.3} Hz would create {n_f:.0} samples from at most {n_in} per stream; the longest gap is {gap:.3} s in the {name} stream after its sample {at} (check the timestamps)",
                    t1 - t0
                ),
            )
            .at_sample(at));
        }
        let n_all = ((t1 - t0) * rate + 1e-6).floor() as usize + 1;
        // the base's samples but those strictly inside a gap (a, b), which are jumped over (a
        // day-long gap is not walked through)
        let mut t: Vec<f64> = Vec::with_capacity(n_f as usize);
        let at = |i: usize| t0 + i as f64 / rate;
        let mut i = 0usize;
        for &(a, b) in holes
            .iter()
            .chain(std::iter::once(&(f64::INFINITY, f64::INFINITY)))
        {
            while i < n_all && at(i) <= a {
                t.push(at(i));
                i += 1;
            }
            if b.is_finite() {
                let mut j = (((b - t0) * rate).ceil().max(0.0) as usize).clamp(i, n_all);
                // (a sample a hair before b, by rounding, is the one at b: kept)
                let b = b - 1e-6 / rate;
                while j > i && at(j - 1) >= b {
                    j -= 1;
                }
                while j < n_all && at(j) < b {
                    j += 1;
                }
                i = j;
            }
        }
        let n = t.len();
        let acc_v = interpolate(acc, &t);
        let gyr_v = interpolate(gyr, &t);
        let mag_v = mag.map(|m| interpolate(m, &t));
        let mut rec = Recording::new(t, acc_v, gyr_v, mag_v)?;
        let resampled = std::iter::once(format!(
            "streams resampled onto a uniform {rate:.3} Hz time base from {:.4} s to {:.4} s ({n} samples{})",
            rec.t[0],
            rec.t[n - 1],
            if holes.is_empty() { "" } else { ", less those in its gaps" }
        ))
        .chain(notes)
        .map(|message| Warning {
            code: WarningCode::Resampled,
            message,
            sample: None,
        });
        rec.warnings.splice(0..0, resampled);
        Ok(rec)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Always false for a validated recording (kept for clippy's `len_without_is_empty`).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
    /// Median sampling interval (s).
    pub fn median_dt(&self) -> f64 {
        median(self.t.windows(2).map(|w| w[1] - w[0]).collect())
    }
    /// Whether a magnetometer is present.
    pub fn has_mag(&self) -> bool {
        self.mag.is_some()
    }
    /// Interval after sample k (the last sample reuses the previous one).
    #[inline]
    pub fn dt(&self, k: usize) -> f64 {
        let n = self.t.len();
        if k + 1 < n {
            self.t[k + 1] - self.t[k]
        } else {
            self.t[n - 1] - self.t[n - 2]
        }
    }
}

/// Stretches (sample ranges, end exclusive) over which the magnetometer repeats one value
/// for at least [`MAG_STUCK_S`] and 20 samples: a stuck or dropped-out sensor (R8: stuck for
/// half the recording, the hard iron was fitted to the stuck value and the heading was 121°
/// off). A held slower magnetometer repeats for a few samples only; a real field with noise
/// never repeats all three axes for seconds.
pub(crate) fn stuck_runs(m: &[DVec3], t: &[f64]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut a = 0;
    for k in 1..=m.len() {
        if k == m.len() || m[k] != m[a] {
            if k - a >= 20
                && t.get(k - 1)
                    .zip(t.get(a))
                    .is_some_and(|(e, s)| e - s >= MAG_STUCK_S)
            {
                out.push((a, k));
            }
            a = k;
        }
    }
    out
}

/// A magnetometer reading is a spike when it lies at least this far (µT) from the median of its
/// window (component by component), and further than the recording's noise allows:
/// [`MAG_SPIKE_NOISE_FACTOR`] times the 90th percentile of that distance over the recording (the
/// noise, and the field's curvature in ordinary motion), or [`MAG_SPIKE_MEDIAN_FACTOR`] times its
/// median if that is less (frequent spikes raise the percentile).
pub const MAG_SPIKE_MIN_UT: f64 = 5.0;
/// See [`MAG_SPIKE_MIN_UT`].
pub const MAG_SPIKE_NOISE_FACTOR: f64 = 10.0;
/// See [`MAG_SPIKE_MIN_UT`].
pub const MAG_SPIKE_MEDIAN_FACTOR: f64 = 25.0;
/// Readings on each side of the one tested: a spike of up to this many readings is found.
const MAG_SPIKE_HALF_WINDOW: usize = 3;

/// Magnetometer spikes: readings that jump away from their neighbours and back (a phone's
/// magnetometer does so when its own electronics switch, or on a glitch). A Hampel test on the
/// distinct readings (a held, slower magnetometer repeats each one; a stretch of repeats counts
/// once): reading j is a spike when its distance from the component-wise median of the seven
/// readings around it exceeds [`MAG_SPIKE_MIN_UT`], the recording's noise, and what the turn
/// alone can bend the field by across the window, `F Θ²`, with Θ the gyro's largest rate over
/// the window times half its duration and F twice the median field read (a bound on the field's
/// own magnitude; a hard iron does not turn and moves the median with the reading). On a ramp
/// or a step the median follows the signal; a spike of up to three readings does not move it.
/// Returns the samples of every spiked reading, sorted.
///
/// Why: the relative magnetic updates that pair with a spike misfit by the spike's size; the
/// rest noise estimate and the GLRT's quarter means took the spikes in. A walk with 2 % of its
/// samples spiked by 200 µT had every relative update down-weighted (`MAG_REJECTED`) and a
/// heading 143° off.
///
/// Below 100 Hz, walking past a strong magnet can bend the field as sharply (the robustness
/// simulations' magnet, 0.3 m from the path); those samples are in a disturbed field, which the
/// GLRT leaves out anyway. At 100 Hz and above no simulation, and no BROAD recording, has one.
/// The median of seven finite values by a selection network (13 compare–exchanges; Paeth's, as
/// in N. Devillard's "Fast median search"): `mag_spikes` takes three per reading, and sorting
/// them made it 10 ms for a 10-min recording.
fn median7(p: &mut [f64; 7]) -> f64 {
    for (a, b) in [
        (0, 5),
        (0, 3),
        (1, 6),
        (2, 4),
        (0, 1),
        (3, 5),
        (2, 6),
        (2, 3),
        (3, 6),
        (4, 5),
        (1, 4),
        (1, 3),
        (3, 4),
    ] {
        // (finite values: a plain comparison, not `f64::min`'s NaN handling)
        let (lo, hi) = if p[a] <= p[b] {
            (p[a], p[b])
        } else {
            (p[b], p[a])
        };
        p[a] = lo;
        p[b] = hi;
    }
    p[3]
}

pub(crate) fn mag_spikes(t: &[f64], gyr: &[DVec3], m: &[DVec3]) -> Vec<usize> {
    let n = m.len();
    if n < 5 || t.len() != n || gyr.len() != n {
        return Vec::new();
    }
    // the distinct readings: the first sample of each stretch of repeats
    let starts: Vec<usize> = (0..n).filter(|&k| k == 0 || m[k] != m[k - 1]).collect();
    let r = starts.len();
    if r < 5 {
        return Vec::new();
    }
    let end_of = |j: usize| starts.get(j + 1).copied().unwrap_or(n);
    let h = MAG_SPIKE_HALF_WINDOW;
    let window = |j: usize| (j.saturating_sub(h), (j + h + 1).min(r));
    // component-wise median of readings a..b (at most 2h + 1 of them; the edges have fewer)
    let median3 = |a: usize, b: usize| {
        let w: Vec<DVec3> = starts[a..b].iter().map(|&k| m[k]).collect();
        let axis = |f: fn(&DVec3) -> f64| median(w.iter().map(f).collect());
        DVec3::new(axis(|v| v.x), axis(|v| v.y), axis(|v| v.z))
    };
    let d: Vec<f64> = (0..r)
        .map(|j| {
            let centre = m[starts[j]];
            let med = if j >= h && j + h < r {
                // the hot path: seven readings, a selection network per axis
                let w: [DVec3; 7] = std::array::from_fn(|i| m[starts[j + i - h]]);
                DVec3::new(
                    median7(&mut w.map(|v| v.x)),
                    median7(&mut w.map(|v| v.y)),
                    median7(&mut w.map(|v| v.z)),
                )
            } else {
                let (a, b) = window(j);
                median3(a, b)
            };
            (centre - med).length()
        })
        .collect();
    let mut sorted = d.clone();
    let mut quantile = |p: usize| {
        *sorted
            .select_nth_unstable_by((r - 1) * p / 100, f64::total_cmp)
            .1
    };
    let noise = (MAG_SPIKE_NOISE_FACTOR * quantile(90)).min(MAG_SPIKE_MEDIAN_FACTOR * quantile(50));
    let floor = MAG_SPIKE_MIN_UT.max(noise);
    // (only where a reading stands out: it is a pass over every sample)
    let mut field = None;
    let mut out = Vec::new();
    for (j, &dj) in d.iter().enumerate() {
        if dj <= floor {
            continue;
        }
        let field =
            *field.get_or_insert_with(|| 2.0 * median(m.iter().map(|v| v.length()).collect()));
        let (a, b) = window(j);
        let (s, e) = (starts[a], end_of(b - 1));
        let rate = gyr[s..e].iter().map(|w| w.length()).fold(0.0, f64::max);
        let turn = rate * 0.5 * (t[e - 1] - t[s]);
        if dj > field * turn * turn {
            out.extend(starts[j]..end_of(j));
        }
    }
    out
}

/// Shortest stretch (s) of one repeated magnetometer value taken for a stuck sensor.
pub const MAG_STUCK_S: f64 = 2.0;

/// Warn (`SATURATION`) about an axis that sits at its largest magnitude for two or more
/// consecutive samples, at least 3 samples in all: a signal clipped at the sensor's range.
/// An unclipped peak changes by far more than one LSB between samples, so exact plateaus at
/// the extreme do not happen in real motion. The smallest consumer ranges (±2 g, ±125 °/s)
/// bound the magnitudes considered (m/s², rad/s), so quantised rest noise never triggers it.
fn saturation_warnings(acc: &[DVec3], gyr: &[DVec3], warnings: &mut Vec<Warning>) {
    for (name, unit, floor, v) in [
        ("accelerometer", "m/s^2", 15.0, acc),
        ("gyroscope", "rad/s", 2.0, gyr),
    ] {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let m = v.iter().map(|x| x[k].abs()).fold(0.0, f64::max);
            if m < floor {
                continue;
            }
            let at = |i: usize| v[i][k].abs() == m;
            let mut count = 0usize;
            let mut first = None;
            for i in 0..v.len() {
                let in_run = at(i) && ((i > 0 && at(i - 1)) || (i + 1 < v.len() && at(i + 1)));
                if in_run {
                    count += 1;
                    first.get_or_insert(i);
                }
            }
            if count >= 3 {
                warnings.push(Warning {
                    code: WarningCode::Saturation,
                    message: format!(
                        "the {name} {axis} axis stays at ±{m:.4} {unit} for {count} samples (first at sample {}): clipped at the sensor's range? Those samples under-read the motion",
                        first.unwrap_or(0)
                    ),
                    sample: first,
                });
            }
        }
    }
}

fn combine(mut problems: Vec<Error>) -> Error {
    let mut first = problems.remove(0);
    if !problems.is_empty() {
        let rest: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
        first.message = format!(
            "{} (and {} more problem(s): {})",
            first.message,
            rest.len(),
            rest.join("; ")
        );
    }
    first
}

/// The longest magnetometer stretch without a value a resampled or imported recording fills by
/// interpolation (or by holding its first or last value) (s); beyond it the magnetometer is
/// left out: a field would be invented under a device that may be turning.
pub const MAX_MAG_HOLD_S: f64 = 1.0;
/// A magnetometer that starts later or ends earlier than the accelerometer and gyroscope by up to
/// this much in all (s), and up to [`MAX_MAG_CUT_SHARE`] of their span, has the others cut to it
/// by [`Recording::from_streams`]; beyond, it is left out (a sensor that starts a second late is
/// common, one that stops after 60 s of 207 is not worth 147 s of motion).
pub const MAX_MAG_CUT_S: f64 = 5.0;
/// See [`MAX_MAG_CUT_S`].
pub const MAX_MAG_CUT_SHARE: f64 = 0.1;

/// A stream's name (`acc`, `gyr`, `mag`) as a word, for messages.
fn sensor_word(name: &str) -> &str {
    match name {
        "acc" => "accelerometer",
        "gyr" => "gyroscope",
        "mag" => "magnetometer",
        other => other,
    }
}

/// The interval every stream covers: the latest first time, the earliest last.
fn span_of(streams: &[(&str, &Stream)]) -> (f64, f64) {
    let t0 = streams.iter().map(|(_, s)| s.t[0]).fold(f64::MIN, f64::max);
    let t1 = streams
        .iter()
        .map(|(_, s)| s.t[s.t.len() - 1])
        .fold(f64::MAX, f64::min);
    (t0, t1)
}

/// Where `s` has no sample in `[t0, t1]` outside `holes` (sorted, disjoint): the longest stretch
/// between two of its samples and where it starts, and the time cut off at the ends (before its
/// first sample and after its last).
fn without_value(s: &Stream, t0: f64, t1: f64, holes: &[(f64, f64)]) -> ((f64, f64), f64) {
    let (first, last) = (s.t[0], s.t[s.t.len() - 1]);
    // the length of (a, b) outside the holes
    let outside = |a: f64, b: f64| {
        let covered: f64 = holes
            .iter()
            .map(|&(ha, hb)| (hb.min(b) - ha.max(a)).max(0.0))
            .sum();
        (b - a - covered).max(0.0)
    };
    let cut = outside(t0, first.clamp(t0, t1)) + outside(last.clamp(t0, t1), t1);
    let mut best = (0.0f64, t0);
    for w in s.t.windows(2) {
        let (a, b) = (w[0].max(t0), w[1].min(t1));
        // only a stretch longer than the best can hold a longer piece
        if b - a <= best.0 {
            continue;
        }
        let mut from = a;
        for &(ha, hb) in holes.iter().filter(|h| h.1 > a && h.0 < b) {
            if ha - from > best.0 {
                best = (ha - from, from);
            }
            from = from.max(hb);
        }
        if b - from > best.0 {
            best = (b - from, from);
        }
    }
    (best, cut)
}

/// Linear interpolation of a stream at times `t` (clamped at the ends).
fn interpolate(s: &Stream, t: &[f64]) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(t.len());
    let mut j = 0usize;
    for &ti in t {
        while j + 2 < s.t.len() && s.t[j + 1] < ti {
            j += 1;
        }
        let (ta, tb) = (s.t[j], s.t[j + 1]);
        let u = ((ti - ta) / (tb - ta)).clamp(0.0, 1.0);
        out.push(s.v[j].lerp(s.v[j + 1], u));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(n: usize) -> (Vec<f64>, Vec<DVec3>, Vec<DVec3>, Vec<DVec3>) {
        let t = (0..n).map(|i| i as f64 * 0.01).collect();
        (
            t,
            vec![DVec3::new(0.0, 0.0, 9.81); n],
            vec![DVec3::new(0.001, 0.0, 0.0); n],
            vec![DVec3::new(20.0, 0.0, -40.0); n],
        )
    }

    #[test]
    fn accepts_valid() {
        let (t, a, g, m) = still(100);
        let r = Recording::new(t, a, g, Some(m)).unwrap();
        assert_eq!(r.len(), 100);
        assert!((r.median_dt() - 0.01).abs() < 1e-12);
    }

    #[test]
    fn reports_nan_with_sample_index() {
        let (t, mut a, g, m) = still(100);
        a[42].y = f64::NAN;
        let e = Recording::new(t, a, g, Some(m)).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFinite);
        assert_eq!(e.sample, Some(42));
        assert!(e.message.contains("acc.y"), "{}", e.message);
    }

    #[test]
    fn reports_every_problem() {
        let (mut t, mut a, g, m) = still(100);
        a[3].x = f64::INFINITY;
        t[50] = t[49];
        let e = Recording::new(t, a, g, Some(m)).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFinite);
        assert!(e.message.contains("1 more problem"), "{}", e.message);
        assert!(e.message.contains("sample 50"), "{}", e.message);
    }

    #[test]
    fn rejects_duplicate_time() {
        let (mut t, a, g, m) = still(100);
        t[10] = t[9];
        let e = Recording::new(t, a, g, Some(m)).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonMonotonicTime);
        assert_eq!(e.sample, Some(10));
    }

    #[test]
    fn rejects_length_mismatch_and_units() {
        let (t, a, mut g, m) = still(100);
        g.pop();
        let e = Recording::new(t.clone(), a.clone(), g, Some(m.clone())).unwrap_err();
        assert_eq!(e.code, ErrorCode::LengthMismatch);
        let a_in_g: Vec<DVec3> = a.iter().map(|v| *v / 9.81).collect();
        let e =
            Recording::new(t.clone(), a_in_g, vec![DVec3::ZERO; 100], Some(m.clone())).unwrap_err();
        assert_eq!(e.code, ErrorCode::ImplausibleUnits);
        assert!(e.message.contains("in g"));
        let mag_gauss: Vec<DVec3> = m.iter().map(|v| *v / 100.0).collect();
        let e = Recording::new(t, a, vec![DVec3::ZERO; 100], Some(mag_gauss)).unwrap_err();
        assert_eq!(e.code, ErrorCode::ImplausibleUnits);
        assert!(e.message.contains("Gauss"));
    }

    #[test]
    fn corrupt_inertial_values_are_named_apart_from_a_wrong_unit() {
        // One accelerometer cell of 10⁶ (and one of 1000: 102 g) is no phone's reading.
        let (t, mut a, g, m) = still(100);
        a[40].y = 1e6;
        a[70].x = -1000.0;
        let e = Recording::new(t.clone(), a, g.clone(), Some(m.clone())).unwrap_err();
        assert_eq!((e.code, e.sample), (ErrorCode::ImplausibleUnits, Some(40)));
        assert!(
            e.message
                .starts_with("the accelerometer's y axis reads 1000000 m/s^2 at sample 40")
                && e.message.contains("a corrupt value (and 1 more sample)"),
            "{e}"
        );
        // Within 50 g it is a reading.
        let (_, mut a, _, _) = still(100);
        a[40].y = 450.0;
        assert!(Recording::new(t.clone(), a.clone(), g.clone(), Some(m.clone())).is_ok());
        // One gyro cell beyond 50 rad/s is a corrupt value, quoted as written...
        let mut g1 = g.clone();
        g1[7].z = -60.25;
        let e = Recording::new(t.clone(), a.clone(), g1, Some(m.clone())).unwrap_err();
        assert_eq!((e.code, e.sample), (ErrorCode::ImplausibleUnits, Some(7)));
        assert!(
            e.message
                .starts_with("the gyroscope's z axis reads -60.25 rad/s at sample 7")
                && e.message.contains("a corrupt value (a gyro in deg/s"),
            "{e}"
        );
        // ...many are a gyro in deg/s.
        let g3: Vec<DVec3> = (0..100)
            .map(|i| DVec3::new(if i % 10 == 0 { 80.0 } else { 0.5 }, 0.0, 0.0))
            .collect();
        let e = Recording::new(t, a, g3, Some(m)).unwrap_err();
        assert_eq!(e.sample, Some(0));
        assert!(e.message.contains("(10 samples) — is it in deg/s?"), "{e}");
    }

    #[test]
    fn resamples_streams() {
        let acc = Stream {
            t: (0..200).map(|i| i as f64 * 0.0101).collect(),
            v: (0..200)
                .map(|i| DVec3::new(i as f64 * 0.01, 0.0, 9.81))
                .collect(),
        };
        let gyr = Stream {
            t: (0..200).map(|i| 0.003 + i as f64 * 0.01).collect(),
            v: vec![DVec3::ZERO; 200],
        };
        let r = Recording::from_streams(&acc, &gyr, None, None).unwrap();
        assert!((r.t[0] - 0.003).abs() < 1e-12);
        // acc.x = t/1.01 along the stream
        let k = 50;
        assert!((r.acc[k].x - r.t[k] / 1.01).abs() < 1e-9);
        assert_eq!(r.warnings[0].code, "RESAMPLED");
    }

    /// A still device's accelerometer, gyro and magnetometer values.
    const ACC: DVec3 = DVec3::new(0.0, 0.0, 9.81);
    const GYR: DVec3 = DVec3::new(0.001, 0.0, 0.0);
    const MAG: DVec3 = DVec3::new(20.0, 0.0, -40.0);

    /// A stream of `value` at `rate` Hz over `[a, b)` s, without the samples in `holes`.
    fn stream(value: DVec3, a: f64, b: f64, rate: f64, holes: &[(f64, f64)]) -> Stream {
        let t: Vec<f64> = (0..)
            .map(|i| a + i as f64 / rate)
            .take_while(|&t| t < b)
            .filter(|t| !holes.iter().any(|h| *t > h.0 && *t < h.1))
            .collect();
        Stream {
            v: vec![value; t.len()],
            t,
        }
    }

    fn notes(r: &Recording) -> Vec<&str> {
        r.warnings
            .iter()
            .filter(|w| w.code == WarningCode::Resampled)
            .map(|w| w.message.as_str())
            .collect()
    }

    /// A sensor app paused for 3 s (all streams), or one stream's hole: nothing is made in it —
    /// the base keeps the gap, which the recording's checks call a GAP (856 samples were
    /// interpolated over such a pause, without a word, R21).
    #[test]
    fn resampling_makes_no_sample_in_a_gap_of_a_stream() {
        let acc = stream(ACC, 0.0, 20.0, 100.0, &[]);
        let gyr = stream(GYR, 0.003, 20.0, 100.0, &[(8.0, 11.0)]);
        let mag = stream(MAG, 0.001, 20.0, 50.0, &[]);
        let r = Recording::from_streams(&acc, &gyr, Some(&mag), None).unwrap();
        assert!(r.has_mag());
        assert!(
            !r.t.iter().any(|&t| t > 8.005 && t < 10.995),
            "no sample in the hole"
        );
        assert!(r.len() > 1690 && r.len() < 1700, "{}", r.len());
        let gap = r.warnings.iter().find(|w| w.code == WarningCode::Gap);
        assert!(gap.is_some(), "{:?}", r.warnings);
        let n = notes(&r);
        assert!(
            n.iter().any(|m| m.contains(
                "no sample is made in the 1 gap(s) of the gyroscope stream, where it has no value"
            ) && m.contains("the longest 3.010 s")),
            "{n:?}"
        );
        // the app paused, every stream has the hole: the magnetometer needs no value in the
        // base's gap, and stays
        let acc_p = stream(ACC, 0.0, 20.0, 100.0, &[(8.0, 11.0)]);
        let mag_p = stream(MAG, 0.001, 20.0, 50.0, &[(8.0, 11.0)]);
        let r = Recording::from_streams(&acc_p, &gyr, Some(&mag_p), None).unwrap();
        assert!(r.has_mag(), "{:?}", notes(&r));
        assert!(!r.t.iter().any(|&t| t > 8.005 && t < 10.995));
        assert!(r.warnings.iter().any(|w| w.code == WarningCode::Gap));
        // … but not if its own hole is longer than the others' by over a second
        let mag_l = stream(MAG, 0.001, 20.0, 50.0, &[(6.5, 11.0)]);
        let r = Recording::from_streams(&acc_p, &gyr, Some(&mag_l), None).unwrap();
        assert!(!r.has_mag());
        assert!(
            notes(&r).iter().any(|m| m.contains("no value for 1.5")),
            "{:?}",
            notes(&r)
        );
        // a hole of a few intervals is interpolated, as before (not a gap)
        let whole = stream(GYR, 0.003, 20.0, 100.0, &[]);
        let whole = Recording::from_streams(&acc, &whole, Some(&mag), None).unwrap();
        let gyr = stream(GYR, 0.003, 20.0, 100.0, &[(8.0, 8.05)]);
        let r = Recording::from_streams(&acc, &gyr, Some(&mag), None).unwrap();
        assert_eq!(r.len(), whole.len());
        assert_eq!(notes(&r).len(), 1, "{:?}", notes(&r));
    }

    /// A magnetometer that stops early (or has a long hole) is left out, not the other streams
    /// cut to its span (147 s of 207 were dropped without a word, R21); a short hole in it is
    /// interpolated.
    #[test]
    fn a_magnetometer_without_values_for_over_a_second_is_left_out() {
        let acc = stream(ACC, 0.0, 30.0, 100.0, &[]);
        let gyr = stream(GYR, 0.0, 30.0, 100.0, &[]);
        for (mag, why, says) in [
            (
                stream(MAG, 0.0, 12.0, 50.0, &[]),
                "stops at 12 s",
                "covers 0.000–11.980 s, 18.010 s less than",
            ),
            (
                stream(MAG, 6.0, 30.0, 50.0, &[]),
                "starts at 6 s (over 5 s)",
                "covers 6.000–29.980 s, 6.010 s less than",
            ),
            (
                stream(MAG, 0.0, 30.0, 50.0, &[(10.0, 12.0)]),
                "a 2-s hole",
                "has no value for 2.000 s from t = 10.000 s within",
            ),
        ] {
            let r = Recording::from_streams(&acc, &gyr, Some(&mag), None).unwrap();
            assert!(!r.has_mag(), "{why}");
            assert_eq!(r.len(), 3000, "{why}");
            let n = notes(&r);
            assert!(
                n.iter().any(|m| m.starts_with(&format!(
                    "the magnetometer stream {says} the 0.000–29.990 s"
                )) && m.contains("without the magnetometer (6-DoF)")),
                "{why}: {n:?}"
            );
        }
        let r = Recording::from_streams(
            &acc,
            &gyr,
            Some(&stream(MAG, 0.0, 30.0, 50.0, &[(10.0, 10.6)])),
            None,
        )
        .unwrap();
        assert!(r.has_mag());
        assert!(r.len() >= 2998, "{}", r.len());
        // a late start of at most 5 s and 10 % of the span: the others are cut to it, and the
        // cut is said when over 0.5 s
        for start in [0.8, 2.9] {
            let mag = stream(MAG, start, 30.0, 50.0, &[]);
            let r = Recording::from_streams(&acc, &gyr, Some(&mag), None).unwrap();
            assert!(r.has_mag(), "{start}");
            assert!((r.t[0] - start).abs() < 1e-9);
            let n = notes(&r);
            assert!(
                n.iter().any(|m| m.contains(&format!(
                    "the accelerometer stream's first {start:.3} s are outside"
                ))),
                "{n:?}"
            );
        }
        // 3.5 s of 30 is over 10 %: left out
        let r = Recording::from_streams(&acc, &gyr, Some(&stream(MAG, 3.5, 30.0, 50.0, &[])), None)
            .unwrap();
        assert!(!r.has_mag());
    }

    /// An accelerometer that starts 20 s late: the gyro's first 20 s cannot be used, and that
    /// is said. A NaN in a stream is named by its own sample, not the base's.
    #[test]
    fn what_the_common_span_leaves_out_is_said_and_a_nan_is_named_in_its_stream() {
        let acc = stream(ACC, 20.0, 40.0, 100.0, &[]);
        let gyr = stream(GYR, 0.0, 40.0, 100.0, &[]);
        let r = Recording::from_streams(&acc, &gyr, None, None).unwrap();
        let n = notes(&r);
        assert!(
            n.iter().any(|m| m.contains("the gyroscope stream's first 20.000 s are outside the 20.000–39.990 s every stream covers: not used")),
            "{n:?}"
        );
        let mut acc = stream(ACC, 0.0, 5.0, 100.0, &[]);
        acc.v[123].y = f64::NAN;
        let gyr = stream(GYR, 0.003, 5.0, 100.0, &[]);
        let e = Recording::from_streams(&acc, &gyr, None, None).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFinite);
        assert_eq!(e.sample, Some(123));
        assert!(
            e.message
                .starts_with("acc stream value acc.y is not finite at its sample 123"),
            "{}",
            e.message
        );
    }

    #[test]
    fn resampling_keeps_the_last_sample_of_a_whole_span() {
        // The rate from the median interval of stamps i·0.01 s is a hair off 100 Hz, and the
        // span times it a hair below a whole number: the last sample was lost (H1).
        for n in [50usize, 400, 1001] {
            let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
            let acc = Stream {
                t: t.clone(),
                v: vec![DVec3::new(0.0, 0.0, 9.81); n],
            };
            let s = Stream {
                t,
                v: vec![DVec3::ZERO; n],
            };
            let r = Recording::from_streams(&acc, &s, None, None).unwrap();
            assert_eq!(r.len(), n);
            assert!((r.t[n - 1] - s.t[n - 1]).abs() < 1e-9);
        }
    }

    /// A field turning at up to 3 rad/s (100 Hz, 0.3 µT noise, a hard iron) has no spike; spikes
    /// of one, two and three samples are found, and one at the first sample.
    #[test]
    fn mag_spikes_are_found_and_a_turning_field_has_none() {
        let n = 2000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let rate = |k: usize| 3.0 * (k as f64 * 0.004).sin();
        let gyr: Vec<DVec3> = (0..n).map(|k| DVec3::new(0.0, 0.0, rate(k))).collect();
        let mut angle = 0.0f64;
        let mut seed = 12345u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6
        };
        let mut m: Vec<DVec3> = Vec::with_capacity(n);
        for k in 0..n {
            // the earth's field seen by a sensor turning about the vertical, plus a hard iron
            m.push(
                DVec3::new(20.0 * angle.cos(), -20.0 * angle.sin(), -45.0)
                    + DVec3::new(30.0, -10.0, 5.0)
                    + DVec3::new(noise(), noise(), noise()),
            );
            angle += rate(k) * 0.01;
        }
        assert_eq!(mag_spikes(&t, &gyr, &m), Vec::<usize>::new());
        let clean = m.clone();
        m[500] += DVec3::new(0.0, 40.0, 0.0);
        m[1200] += DVec3::new(-25.0, 0.0, 25.0);
        m[1201] += DVec3::new(-25.0, 0.0, 25.0);
        for v in &mut m[1700..1703] {
            *v += DVec3::new(0.0, 0.0, 60.0);
        }
        // and at the very start (no neighbour before it)
        m[0] += DVec3::new(30.0, 30.0, 0.0);
        assert_eq!(
            mag_spikes(&t, &gyr, &m),
            vec![0, 500, 1200, 1201, 1700, 1701, 1702]
        );
        // The same field held for 10 samples at a time (a 10-Hz magnetometer beside a 100-Hz
        // IMU) has none, and its spikes are found once, as the held stretch they are.
        let mut held: Vec<DVec3> = (0..n).map(|k| clean[k - k % 10]).collect();
        assert_eq!(mag_spikes(&t, &gyr, &held), Vec::<usize>::new());
        for v in &mut held[800..810] {
            *v += DVec3::new(0.0, -50.0, 0.0);
        }
        assert_eq!(mag_spikes(&t, &gyr, &held), (800..810).collect::<Vec<_>>());
    }

    #[test]
    fn median7_is_the_median() {
        let mut seed = 7u64;
        for _ in 0..2000 {
            let mut v = [0.0f64; 7];
            for x in &mut v {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                // few distinct values, so that ties are common
                *x = ((seed >> 33) % 9) as f64 - 4.0;
            }
            let mut sorted = v;
            sorted.sort_by(f64::total_cmp);
            assert_eq!(median7(&mut v.clone()), sorted[3], "{v:?}");
        }
    }

    /// Short fast turns (10 rad/s at 25 Hz, 0.4 rad per sample) in a still recording bend a
    /// 60-µT field by tens of µT between samples, far above the still noise: the gyro's turn
    /// bound, not the noise floor, keeps them from reading as spikes.
    #[test]
    fn fast_turns_are_not_mag_spikes() {
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.04).collect();
        let spinning = |k: usize| k % 200 >= 100 && k % 200 < 108;
        let gyr: Vec<DVec3> = (0..n)
            .map(|k| DVec3::new(0.0, 0.0, if spinning(k) { 10.0 } else { 0.0 }))
            .collect();
        let mut angle = 0.0f64;
        let mut m = Vec::with_capacity(n);
        for (k, w) in gyr.iter().enumerate() {
            let wiggle = 0.3 * ((k * 7919 % 13) as f64 / 6.0 - 1.0);
            m.push(DVec3::new(
                60.0 * angle.cos() + wiggle,
                -60.0 * angle.sin(),
                -20.0 - wiggle,
            ));
            angle += w.z * 0.04;
        }
        assert_eq!(mag_spikes(&t, &gyr, &m), Vec::<usize>::new());
        // the same readings with the gyro still are spikes
        let still = vec![DVec3::ZERO; n];
        assert!(!mag_spikes(&t, &still, &m).is_empty());
    }
}
