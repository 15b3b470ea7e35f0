//! Writing the truth part, and a whole log with its truth.

use std::path::Path;

use terra_core::TerrainClass;
use terra_log::io::{poses_to_array, remove_if_present, rows_to_array, write_array2, write_json};
use terra_log::{
    LogError, Result, SensorLog, TRUTH_DIR, begin_log, commit_manifest, secs_f64,
    validate_sensor_log, write_sensor_streams,
};

use crate::types::{
    GroundTruth, NO_CLASS_CODE, TRUTH_FORMAT_NAME, TRUTH_FORMAT_VERSION, TruthManifest, files,
};
use crate::validate_ground_truth;

/// Write a complete log: the sensor part into `dir` and, if given, the truth
/// part into `dir/truth/`. Creates `dir` if needed. Validates first and
/// writes nothing if the log is invalid. Overwriting an older log is safe:
/// files the format defines but this log lacks (a stream it does not have,
/// a stale `truth/` when `truth` is `None`) are removed, so the folder holds
/// exactly this log. Other files are left alone.
///
/// # Errors
/// [`LogError::Invalid`] if the log breaks a rule of the format (see
/// [`terra_log::validate_sensor_log`]); [`LogError::Io`] naming the file.
///
/// Safe to interrupt: the manifest is removed first and written last, after
/// the truth, so an interrupted write leaves a folder that reads as
/// incomplete.
pub fn write_log(dir: &Path, log: &SensorLog, truth: Option<&GroundTruth>) -> Result<()> {
    write_log_with(dir, log, truth, || Ok(()))
}

/// [`write_log`] that also runs `more` (e.g. writing camera frames) after
/// the sensor files and the truth and before the manifest, the log's
/// commit point, so the manifest still comes last.
///
/// # Errors
/// As [`write_log`], and whatever `more` returns.
pub fn write_log_with(
    dir: &Path,
    log: &SensorLog,
    truth: Option<&GroundTruth>,
    more: impl FnOnce() -> Result<()>,
) -> Result<()> {
    validate_sensor_log(dir, log)?;
    if let Some(truth) = truth {
        validate_ground_truth(dir, truth)?;
    }
    begin_log(dir, log)?;
    write_sensor_streams(dir, log)?;
    match truth {
        Some(truth) => write_ground_truth(dir, truth)?,
        None => remove_truth(dir)?,
    }
    more()?;
    commit_manifest(dir, log)
}

/// Remove the truth files the format defines, and `truth/` if then empty.
fn remove_truth(dir: &Path) -> Result<()> {
    let tdir = dir.join(TRUTH_DIR);
    if !tdir.is_dir() {
        return Ok(());
    }
    for name in files::ALL {
        remove_if_present(&tdir.join(name))?;
    }
    // Fails harmlessly when the user keeps other files there.
    let _ = std::fs::remove_dir(&tdir);
    Ok(())
}

/// Write only the truth part into `dir/truth/` (validated first).
///
/// # Errors
/// As [`write_log`].
pub fn write_ground_truth(dir: &Path, truth: &GroundTruth) -> Result<()> {
    validate_ground_truth(dir, truth)?;
    let tdir = dir.join(TRUTH_DIR);
    std::fs::create_dir_all(&tdir).map_err(|e| LogError::io(&tdir, e))?;
    let mut listed = Vec::new();
    if let Some(p) = &truth.poses {
        write_array2(&tdir.join(files::POSES), &poses_to_array(p))?;
        listed.push(files::POSES);
    }
    if let Some(h) = &truth.height_field {
        write_array2(&tdir.join(files::HEIGHT_FIELD), &h.height_m)?;
        listed.push(files::HEIGHT_FIELD);
    }
    if let Some(c) = &truth.class_raster {
        write_array2(&tdir.join(files::CLASS_RASTER), &c.codes)?;
        listed.push(files::CLASS_RASTER);
    }
    if let Some(p) = &truth.patches {
        write_json(&tdir.join(files::PATCHES), p)?;
        listed.push(files::PATCHES);
    }
    if let Some(w) = &truth.wheel_state {
        let rows = w.iter().map(|s| {
            let code = s.class.map_or(NO_CLASS_CODE, TerrainClass::code);
            vec![
                secs_f64(s.t),
                s.slip,
                s.load_n,
                s.sinkage_m,
                s.drawbar_pull_n,
                s.torque_nm,
                f64::from(code),
            ]
        });
        write_array2(&tdir.join(files::WHEEL_STATE), &rows_to_array(rows, 7))?;
        listed.push(files::WHEEL_STATE);
    }
    if let Some(r) = &truth.runs {
        write_json(&tdir.join(files::RUNS), r)?;
        listed.push(files::RUNS);
    }
    for name in files::ALL {
        if name != files::MANIFEST && !listed.contains(&name) {
            remove_if_present(&tdir.join(name))?;
        }
    }
    listed.sort_unstable();
    let manifest = TruthManifest {
        format: TRUTH_FORMAT_NAME.to_owned(),
        version: TRUTH_FORMAT_VERSION,
        files: listed.into_iter().map(str::to_owned).collect(),
        height_field: truth.height_field.as_ref().map(|h| h.geometry),
        class_raster: truth.class_raster.as_ref().map(|c| c.geometry),
        class_codes: TerrainClass::ALL
            .iter()
            .map(|c| (c.code(), c.name().to_owned()))
            .collect(),
        notes: truth.notes.clone(),
    };
    write_json(&tdir.join(files::MANIFEST), &manifest)
}
