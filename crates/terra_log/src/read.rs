//! Reading logs.

use std::path::Path;

use crate::{GroundTruth, LogError, Manifest, Result, SensorLog};

/// Read and validate `manifest.json` of the log folder `dir`.
///
/// # Errors
/// [`LogError`] naming the file: missing, bad JSON (with the key), wrong
/// format name, newer version.
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    Err(LogError::invalid(dir, "not implemented yet"))
}

/// Read the sensor part of the log folder `dir` and validate it.
/// Never opens `truth/`.
///
/// # Errors
/// [`LogError`] naming the file and the problem.
pub fn read_sensor_log(dir: &Path) -> Result<SensorLog> {
    Err(LogError::invalid(dir, "not implemented yet"))
}

/// Read the truth part (`dir/truth/`). **For `terra_eval` only**: the
/// learning pipeline must never call this. `Ok(None)` when the log has no
/// `truth/` folder.
///
/// # Errors
/// [`LogError`] naming the file and the problem.
pub fn read_ground_truth(dir: &Path) -> Result<Option<GroundTruth>> {
    Err(LogError::invalid(dir, "not implemented yet"))
}
