//! (in progress)
use crate::calibration::{CalibrationResult, Progress};
use crate::error::{Error, ErrorCode, Result};
use crate::options::CalibrationOptions;
use crate::recording::Recording;

pub fn run(
    _rec: &Recording,
    _opts: &CalibrationOptions,
    _progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<CalibrationResult> {
    Err(Error::new(ErrorCode::SolverFailure, "in progress"))
}
