//! # terra_log — the terralearn sensor-log format (v1)
//!
//! Brief overview: a log is a folder of standard files (JSON manifest, WAV,
//! NumPy `.npy`, CSV) that any robotics or Python user can open; the full
//! specification with every field, unit and frame is `docs/log-format.md`.
//! This crate is the only one that reads or writes logs (layer 1 of
//! ARCHITECTURE.md; depends on `terra_core` only). `terra_sim` writes logs
//! through it, `terra_system` replays the sensor part.
//!
//! **Boundary:** the sensor part only. The truth part of a simulated log
//! (`truth/`: `GroundTruth`, true class images) is the crate `terra_truth`,
//! which builds on [`io`]; [`read_sensor_log`] never opens `truth/`.
//!
//! Main types:
//! * [`SensorLog`] — [`Manifest`] plus the sensor streams (typed samples
//!   such as [`TorqueSample`], [`PoseSample`], the [`VibrationStream`]).
//! * [`write_sensor_log`], [`read_sensor_log`], [`validate_sensor_log`];
//!   errors are [`LogError`], naming the file.
//! * [`VibrationReader`] with [`ReadOptions`] — stream the large WAV
//!   instead of loading it.
//! * [`sample::rover_log`] — a small synthetic log for tests.
//!
//! Writing is deterministic: the same log written twice gives identical bytes.
//!
//! ## Example
//! ```
//! use terra_core::{frames::Pose, Timestamp};
//! use terra_log::*;
//!
//! let dir = tempfile::tempdir()?;
//! let rover = RoverGeometry::tortoise();
//! let span = TimeSpan { start: Timestamp::ZERO, end: Timestamp::from_secs_f64(1.0) };
//! let mut manifest = Manifest::new(Platform::Rover, "doc", 7, rover, span);
//! manifest.sensors.push(SensorInfo::new(StreamKind::Torque, Some(PROPRIO_RATE_HZ)));
//! let mut log = SensorLog::new(manifest);
//! log.torque = Some(
//!     (0..27)
//!         .map(|k| TorqueSample { t: Timestamp::from_secs_f64(k as f64 / PROPRIO_RATE_HZ), torque_nm: 1.0 })
//!         .collect(),
//! );
//! write_sensor_log(dir.path(), &log)?;
//! let back = read_sensor_log(dir.path())?;
//! assert_eq!(back, log);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod camera;
mod channels;
mod error;
pub mod io;
mod manifest;
mod npy;
mod read;
pub mod sample;
mod secs;
mod streams;
mod validate;
mod vibration;
mod write;

pub use camera::{
    BELLY_CAMERA, STEREO_CAMERA, StereoFrame, StereoPairFrame, read_belly_frame, read_stereo_frame,
    read_stereo_pair, write_belly_frame, write_stereo_frame, write_stereo_right,
};
pub use channels::{Channel, ChannelStream, TerrainAnnotation, annotation_covering};
pub use error::{LogError, Result};
pub use manifest::{
    BELLY_CAMERA_RATE_HZ, CameraInfo, FORMAT_NAME, FORMAT_VERSION, Frames, Manifest,
    PROPRIO_RATE_HZ, Platform, RIGHT_FRONT, RigidTransform, RoverGeometry, SensorInfo, StreamKind,
    TestbedRun, TimeSpan, Units, VIBRATION_RATE_HZ, WHEEL_ORDER, wheel_positions_in_rover_m,
};
pub use read::{ReadOptions, read_manifest, read_sensor_log, read_sensor_log_with};
pub use secs::{samples_between, samples_between_by, seconds_between, secs_f64};
pub use streams::{
    AbsSinkageSample, Behavior, BehaviorInterval, BehaviorState, DrawbarPullSample, EncoderSample,
    PoseSample, SensorLog, SinkageSample, StreamSummary, TiltSample, TorqueSample,
    VibrationSamples, VibrationStream, path_length_xy_m,
};
pub use validate::{RATE_TOLERANCE, validate_sensor_log};
pub use vibration::{MAX_WAV_SAMPLES, VibrationReader, VibrationWriter};
pub use write::{
    begin_log, commit_manifest, remove_if_present, write_sensor_log, write_sensor_streams,
};

/// Name of the truth sub-folder of a log.
pub const TRUTH_DIR: &str = "truth";
/// Name of the manifest file.
pub const MANIFEST_FILE: &str = "manifest.json";
