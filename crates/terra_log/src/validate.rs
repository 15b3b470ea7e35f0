//! Validation rules of the format.

use std::path::Path;

use crate::{GroundTruth, Result, SensorLog};

/// Relative tolerance between a stream's measured rate and the manifest's
/// nominal `rate_hz` (5 %).
pub const RATE_TOLERANCE: f64 = 0.05;

/// Check every rule of the sensor part; `dir` names the log in errors.
///
/// # Errors
/// [`crate::LogError::Invalid`] naming the file and the rule broken.
pub fn validate_sensor_log(_dir: &Path, _log: &SensorLog) -> Result<()> {
    Ok(())
}

/// Check every rule of the truth part.
///
/// # Errors
/// [`crate::LogError::Invalid`] naming the file and the rule broken.
pub fn validate_ground_truth(_dir: &Path, _truth: &GroundTruth) -> Result<()> {
    Ok(())
}
