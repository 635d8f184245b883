//! One error type for the whole crate: a stable machine-readable [`ErrorCode`], a human message,
//! and where the problem is (file, line, column, sample index) when that is known.
//!
//! The JS layer maps `code` to `Error.code`; codes are part of the public API and never change
//! meaning once released.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Stable error codes (serialised in SCREAMING_SNAKE_CASE, e.g. `NON_FINITE`).
///
/// Non-exhaustive: a later version may add codes (never change one's meaning), so a `match`
/// outside this crate ends with a `_` arm.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ErrorCode {
    /// The recording has no samples, or fewer than the operation needs.
    TooFewSamples,
    /// Arrays that must have one entry per sample have different lengths.
    LengthMismatch,
    /// A NaN or infinite value.
    NonFinite,
    /// Timestamps are not strictly increasing (duplicate or going backwards).
    NonMonotonicTime,
    /// A sampling interval is implausible (gap, or a rate outside the supported range).
    BadSampling,
    /// Values whose magnitude does not fit the declared unit (e.g. deg/s given as rad/s).
    ImplausibleUnits,
    /// A file could not be parsed (syntax: quoting, number format, truncated line…).
    Parse,
    /// A file's columns could not be mapped to the sensor axes.
    MissingColumn,
    /// The file format could not be recognised.
    UnknownFormat,
    /// Options are inconsistent or out of range.
    InvalidOptions,
    /// A calibration (parameters JSON) is malformed or does not fit this recording.
    InvalidCalibration,
    /// The solver could not produce a result (e.g. singular normal equations).
    SolverFailure,
    /// Input/output failure (reading a file).
    Io,
    /// The operation was cancelled by the caller.
    Cancelled,
    /// A bug: an invariant inside the library did not hold (a caught panic in the wasm layer).
    Internal,
}

impl ErrorCode {
    /// Every code, in declaration order.
    pub const ALL: [ErrorCode; 15] = [
        ErrorCode::TooFewSamples,
        ErrorCode::LengthMismatch,
        ErrorCode::NonFinite,
        ErrorCode::NonMonotonicTime,
        ErrorCode::BadSampling,
        ErrorCode::ImplausibleUnits,
        ErrorCode::Parse,
        ErrorCode::MissingColumn,
        ErrorCode::UnknownFormat,
        ErrorCode::InvalidOptions,
        ErrorCode::InvalidCalibration,
        ErrorCode::SolverFailure,
        ErrorCode::Io,
        ErrorCode::Cancelled,
        ErrorCode::Internal,
    ];

    /// The code as it appears in JSON and in JS (`Error.code`).
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::TooFewSamples => "TOO_FEW_SAMPLES",
            ErrorCode::LengthMismatch => "LENGTH_MISMATCH",
            ErrorCode::NonFinite => "NON_FINITE",
            ErrorCode::NonMonotonicTime => "NON_MONOTONIC_TIME",
            ErrorCode::BadSampling => "BAD_SAMPLING",
            ErrorCode::ImplausibleUnits => "IMPLAUSIBLE_UNITS",
            ErrorCode::Parse => "PARSE",
            ErrorCode::MissingColumn => "MISSING_COLUMN",
            ErrorCode::UnknownFormat => "UNKNOWN_FORMAT",
            ErrorCode::InvalidOptions => "INVALID_OPTIONS",
            ErrorCode::InvalidCalibration => "INVALID_CALIBRATION",
            ErrorCode::SolverFailure => "SOLVER_FAILURE",
            ErrorCode::Io => "IO",
            ErrorCode::Cancelled => "CANCELLED",
            ErrorCode::Internal => "INTERNAL",
        }
    }
}

/// An error with its code, message and location.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Error {
    /// What kind of problem it is (stable; match on this, not on the message).
    pub code: ErrorCode,
    /// What is wrong and where, for a person (not stable: it may be reworded).
    pub message: String,
    /// File name, when the error comes from reading a file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// 1-based line number in that file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// 1-based column number (CSV field index) in that line.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    /// 0-based sample index in the recording.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample: Option<usize>,
}

impl Error {
    /// An error with no location.
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Error {
            code,
            message: message.into(),
            file: None,
            line: None,
            column: None,
            sample: None,
        }
    }
    /// With the 0-based sample index it concerns.
    pub fn at_sample(mut self, index: usize) -> Self {
        self.sample = Some(index);
        self
    }
    /// With the name of the file it comes from.
    pub fn in_file(mut self, file: impl Into<String>) -> Self {
        self.file = Some(file.into());
        self
    }
    /// With the 1-based line in that file.
    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }
    /// With the 1-based column (CSV field) in that line.
    pub fn at_column(mut self, column: usize) -> Self {
        self.column = Some(column);
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.code.as_str())?;
        let mut loc = Vec::new();
        if let Some(file) = &self.file {
            loc.push(file.clone());
        }
        if let Some(l) = self.line {
            loc.push(format!("line {l}"));
        }
        if let Some(c) = self.column {
            loc.push(format!("column {c}"));
        }
        if let Some(s) = self.sample {
            loc.push(format!("sample {s}"));
        }
        if !loc.is_empty() {
            write!(f, "{}: ", loc.join(", "))?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for Error {}

/// An I/O failure (reading a file) as an [`Error`] with code `IO` and the I/O error's message,
/// so that `?` works on both in one function:
///
/// ```
/// fn options(path: &str) -> imu_selfcal::Result<imu_selfcal::CalibrationOptions> {
///     imu_selfcal::CalibrationOptions::from_json(&std::fs::read_to_string(path)?)
/// }
/// let e = options("/no/such/options.json").unwrap_err();
/// assert_eq!(e.code, imu_selfcal::ErrorCode::Io);
/// ```
impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::new(ErrorCode::Io, e.to_string())
    }
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_io_error_is_an_io_error() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Error::from(io);
        assert_eq!(
            (e.code, e.message.as_str()),
            (ErrorCode::Io, "no such file")
        );
        let read = || -> Result<String> { Ok(std::fs::read_to_string("/no/such/file")?) };
        assert_eq!(read().unwrap_err().code, ErrorCode::Io);
    }

    #[test]
    fn codes_are_distinct_and_match_serde() {
        let names: std::collections::HashSet<_> =
            ErrorCode::ALL.iter().map(|c| c.as_str()).collect();
        assert_eq!(names.len(), ErrorCode::ALL.len());
        for c in ErrorCode::ALL {
            assert_eq!(
                serde_json::to_string(&c).unwrap(),
                format!("\"{}\"", c.as_str())
            );
        }
    }
}
