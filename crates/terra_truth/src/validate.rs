//! The rules of the truth part.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use terra_core::{TerrainClass, Timestamp};
use terra_log::io::{check_finite, check_times, pose_values};
use terra_log::{LogError, Result, TRUTH_DIR, TimeSpan};

use crate::types::{GridGeometry, GroundTruth, NO_CLASS_CODE, files};

/// Check every rule of the truth part; `dir` is the log folder.
///
/// # Errors
/// [`LogError::Invalid`] naming the truth file and the rule broken.
pub fn validate_ground_truth(dir: &Path, truth: &GroundTruth) -> Result<()> {
    let tdir = dir.join(TRUTH_DIR);
    let p = |name: &str| -> PathBuf { tdir.join(name) };
    let manifest = dir.join(terra_log::MANIFEST_FILE);
    if let Some(poses) = &truth.poses {
        let times: Vec<Timestamp> = poses.iter().map(|s| s.t).collect();
        let span = TimeSpan {
            start: Timestamp(i64::MIN),
            end: Timestamp(i64::MAX),
        };
        check_times(&p(files::POSES), &manifest, &times, span, None)?;
        check_finite(
            &p(files::POSES),
            pose_values(poses.iter().map(|s| &s.pose)),
            "pose value",
        )?;
    }
    if let Some(h) = &truth.height_field {
        check_geometry(&p(files::HEIGHT_FIELD), &h.geometry, h.height_m.dim())?;
        if h.height_m.iter().any(|v| v.is_infinite()) {
            return Err(LogError::invalid(
                p(files::HEIGHT_FIELD),
                "infinite height (use NaN for no terrain)",
            ));
        }
    }
    if let Some(c) = &truth.class_raster {
        check_geometry(&p(files::CLASS_RASTER), &c.geometry, c.codes.dim())?;
        if let Some(bad) = c
            .codes
            .iter()
            .find(|&&v| v != NO_CLASS_CODE && TerrainClass::from_code(v).is_none())
        {
            return Err(LogError::invalid(
                p(files::CLASS_RASTER),
                format!(
                    "unknown class code {bad} (known: 0..={} and 255 = none)",
                    TerrainClass::ALL.len() - 1
                ),
            ));
        }
    }
    if let Some(patches) = &truth.patches {
        for (k, w) in patches.windows(2).enumerate() {
            if w[1].patch <= w[0].patch {
                return Err(LogError::invalid(
                    p(files::PATCHES),
                    format!(
                        "element {}: patches must be sorted by (forward, right) and unique",
                        k + 1
                    ),
                ));
            }
        }
    }
    if let Some(w) = &truth.wheel_state {
        let times: Vec<Timestamp> = w.iter().map(|s| s.t).collect();
        let span = TimeSpan {
            start: Timestamp(i64::MIN),
            end: Timestamp(i64::MAX),
        };
        check_times(&p(files::WHEEL_STATE), &manifest, &times, span, None)?;
        let values = w
            .iter()
            .flat_map(|s| [s.slip, s.load_n, s.sinkage_m, s.drawbar_pull_n, s.torque_nm]);
        check_finite(&p(files::WHEEL_STATE), values, "wheel state value")?;
    }
    if let Some(runs) = &truth.runs {
        let mut ids = BTreeSet::new();
        for r in runs {
            if !ids.insert(r.run_id) {
                return Err(LogError::invalid(
                    p(files::RUNS),
                    format!("run_id {} appears twice", r.run_id),
                ));
            }
        }
    }
    Ok(())
}

fn check_geometry(path: &Path, g: &GridGeometry, dim: (usize, usize)) -> Result<()> {
    let resolution_ok = g.resolution_m.is_finite() && g.resolution_m > 0.0;
    if !(resolution_ok && g.origin_m.iter().all(|v| v.is_finite())) {
        return Err(LogError::invalid(
            path,
            "geometry needs a finite origin_m and positive resolution_m",
        ));
    }
    if (g.rows, g.cols) != dim {
        return Err(LogError::Shape {
            path: path.to_owned(),
            found: vec![dim.0, dim.1],
            expected: format!(
                "({}, {}) from the geometry in truth/manifest.json",
                g.rows, g.cols
            ),
        });
    }
    Ok(())
}
