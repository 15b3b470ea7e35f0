//! Writing logs. The bytes written depend only on the log's contents: JSON
//! comes from structs and `BTreeMap`s (fixed key order), floats are printed
//! in shortest round-trip form, and no wall-clock time is recorded.

use std::path::Path;

use ndarray::Array2;
use serde::Serialize;
use terra_core::frames::Pose;

use crate::manifest::{FORMAT_NAME, FORMAT_VERSION, StreamKind};
use crate::npy::{rows_to_array, write_array2};
use crate::secs::secs_f64;
use crate::streams::{PoseSample, SensorLog, VibrationStream};
use crate::{LogError, MANIFEST_FILE, Result, validate_sensor_log};

/// The header line of `behavior.csv`.
pub(crate) const BEHAVIOR_HEADER: &str = "t_start_s,t_end_s,behavior,state,commanded_slip";

/// Remove a file if it exists.
pub fn remove_if_present(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(LogError::io(path, e)),
        _ => Ok(()),
    }
}

/// Write only the sensor part into `dir` (validated first).
///
/// # Errors
/// [`LogError`] naming the file: the log is invalid (nothing written) or
/// a file cannot be written.
pub fn write_sensor_log(dir: &Path, log: &SensorLog) -> Result<()> {
    validate_sensor_log(dir, log)?;
    let version = log.required_format_version();
    if log.manifest.format != FORMAT_NAME || log.manifest.version > FORMAT_VERSION {
        return Err(LogError::invalid(
            dir.join(MANIFEST_FILE),
            format!("this crate writes only {FORMAT_NAME} versions up to {FORMAT_VERSION}"),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| LogError::io(dir, e))?;
    // The oldest version that holds the log: thesis-only logs stay v1.
    let mut manifest = log.manifest.clone();
    manifest.version = version;
    write_json(&dir.join(MANIFEST_FILE), &manifest)?;
    for kind in StreamKind::ALL {
        if !log.has_stream(kind) {
            remove_if_present(&dir.join(kind.file_name()))?;
        }
    }
    let path = |kind: StreamKind| dir.join(kind.file_name());
    let t = crate::secs::secs_f64;

    if let Some(v) = &log.vibration {
        write_wav(&path(StreamKind::Vibration), v)?;
    }
    if let Some(s) = &log.torque {
        let rows = s.iter().map(|s| vec![t(s.t), s.torque_nm]);
        write_array2(&path(StreamKind::Torque), &rows_to_array(rows, 2))?;
    }
    if let Some(s) = &log.wheel_encoders {
        let rows = s.iter().map(|s| {
            let a = s.angle_rad;
            vec![t(s.t), a[0], a[1], a[2], a[3]]
        });
        write_array2(&path(StreamKind::WheelEncoders), &rows_to_array(rows, 5))?;
    }
    if let Some(b) = &log.behavior {
        let mut text = String::with_capacity(64 * (b.len() + 1));
        text.push_str(BEHAVIOR_HEADER);
        text.push('\n');
        for r in b {
            text.push_str(&format!(
                "{},{},{},{},{}\n",
                t(r.start),
                t(r.end),
                r.behavior.name(),
                r.state.name(),
                r.commanded_slip
            ));
        }
        let p = path(StreamKind::Behavior);
        std::fs::write(&p, text).map_err(|e| LogError::io(&p, e))?;
    }
    if let Some(s) = &log.sinkage_abs {
        let rows = s
            .iter()
            .map(|s| vec![t(s.t), s.sinkage_m.unwrap_or(f64::NAN)]);
        write_array2(&path(StreamKind::SinkageAbs), &rows_to_array(rows, 2))?;
    }
    if let Some(s) = &log.sinkage_rel {
        let rows = s.iter().map(|s| vec![t(s.t), s.sinkage_m]);
        write_array2(&path(StreamKind::SinkageRel), &rows_to_array(rows, 2))?;
    }
    if let Some(s) = &log.tilt {
        let rows = s.iter().map(|s| vec![t(s.t), s.pitch_rad, s.roll_rad]);
        write_array2(&path(StreamKind::Tilt), &rows_to_array(rows, 3))?;
    }
    if let Some(s) = &log.odometry {
        write_array2(&path(StreamKind::Odometry), &poses_to_array(s))?;
    }
    if let Some(s) = &log.drawbar_pull {
        let rows = s.iter().map(|s| vec![t(s.t), s.force_n]);
        write_array2(&path(StreamKind::DrawbarPull), &rows_to_array(rows, 2))?;
    }
    for kind in [
        StreamKind::VibrationChannels,
        StreamKind::WheelTorque,
        StreamKind::WheelSpeed,
    ] {
        if let Some(c) = log.channel_stream(kind) {
            let n = c.channel_count();
            let rows = (0..c.len()).map(|k| {
                let mut r = Vec::with_capacity(1 + n);
                r.push(t(c.times[k]));
                r.extend_from_slice(&c.values[k * n..(k + 1) * n]);
                r
            });
            write_array2(&path(kind), &rows_to_array(rows, 1 + n))?;
        }
    }
    if let Some(labels) = &log.terrain_labels {
        let mut text = String::with_capacity(48 * (labels.len() + 1));
        text.push_str(crate::channels::LABELS_HEADER);
        text.push('\n');
        for a in labels {
            text.push_str(&format!("{},{},{}\n", t(a.start), t(a.end), a.terrain));
        }
        let p = path(StreamKind::TerrainLabels);
        std::fs::write(&p, text).map_err(|e| LogError::io(&p, e))?;
    }
    if let Some(times) = &log.stereo_frames {
        crate::camera::write_frame_times(dir, crate::camera::STEREO_DIR, times)?;
    }
    if let Some(times) = &log.belly_frames {
        crate::camera::write_frame_times(dir, crate::camera::BELLY_DIR, times)?;
    }
    Ok(())
}

/// Poses as `(N, 7)` rows `[t_s, x, y, z, roll, pitch, yaw]`.
pub fn poses_to_array(poses: &[PoseSample]) -> Array2<f64> {
    let rows = poses.iter().map(|s| {
        let Pose {
            position_m: p,
            roll_rad,
            pitch_rad,
            yaw_rad,
        } = s.pose;
        vec![
            secs_f64(s.t),
            p[0],
            p[1],
            p[2],
            roll_rad,
            pitch_rad,
            yaw_rad,
        ]
    });
    rows_to_array(rows, 7)
}

/// Pretty JSON (two-space indent) with a trailing newline.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| {
        LogError::invalid(
            path,
            format!("cannot encode as JSON: {e} (NaN or infinite value?)"),
        )
    })?;
    text.push('\n');
    std::fs::write(path, text).map_err(|e| LogError::io(path, e))
}

fn write_wav(path: &Path, v: &VibrationStream) -> Result<()> {
    if let crate::VibrationSamples::Wav { path: source, .. } = &v.samples {
        // Already the log's own file (a simulation that streamed it here).
        let same = match (std::fs::canonicalize(source), std::fs::canonicalize(path)) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if same {
            return Ok(());
        }
    }
    let mut w = crate::VibrationWriter::create(path, v.sample_rate_hz)?;
    v.for_each_chunk(1 << 16, |_, chunk| w.write(chunk))?;
    w.finish().map(|_| ())
}
