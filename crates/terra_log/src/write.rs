//! Writing logs (deterministic bytes).

use std::path::Path;

use crate::{GroundTruth, LogError, Result, SensorLog};

/// Write a complete log: the sensor part into `dir` and, if given, the truth
/// part into `dir/truth/`. Creates `dir` if needed; validates first and
/// writes nothing if the log is invalid.
///
/// # Errors
/// [`LogError::Invalid`] if the log breaks a rule of the format (see
/// [`crate::validate_sensor_log`]); [`LogError::Io`] naming the file.
pub fn write_log(dir: &Path, log: &SensorLog, truth: Option<&GroundTruth>) -> Result<()> {
    write_sensor_log(dir, log)?;
    if let Some(truth) = truth {
        write_ground_truth(dir, truth)?;
    }
    Ok(())
}

/// Write only the sensor part into `dir`.
///
/// # Errors
/// As [`write_log`].
pub fn write_sensor_log(dir: &Path, _log: &SensorLog) -> Result<()> {
    Err(LogError::invalid(dir, "not implemented yet"))
}

/// Write only the truth part into `dir/truth/`.
///
/// # Errors
/// As [`write_log`].
pub fn write_ground_truth(dir: &Path, _truth: &GroundTruth) -> Result<()> {
    Err(LogError::invalid(dir, "not implemented yet"))
}
