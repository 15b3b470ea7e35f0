//! Reading logs. Every problem with an input file becomes a [`LogError`]
//! naming that file; nothing here panics on file contents.

use std::path::Path;

use ndarray::Array2;
use serde::de::DeserializeOwned;
use terra_core::{Timestamp, frames::Pose};

use crate::channels::{ChannelStream, LABELS_HEADER, TerrainAnnotation};
use crate::manifest::{FORMAT_NAME, FORMAT_VERSION, Manifest, StreamKind};
use crate::npy::read_array2;
use crate::secs::MAX_ABS_TIME_S;
use crate::streams::{
    AbsSinkageSample, Behavior, BehaviorInterval, BehaviorState, DrawbarPullSample, EncoderSample,
    PoseSample, SensorLog, SinkageSample, TiltSample, TorqueSample,
};
use crate::vibration::VibrationReader;
use crate::write::BEHAVIOR_HEADER;
use crate::{LogError, MANIFEST_FILE, Result};

/// Read and check `manifest.json` of the log folder `dir` (format name,
/// version, keys); does not open any other file.
///
/// # Errors
/// [`LogError`] naming the file: missing, bad JSON (with the key and
/// position), wrong format name, newer version (with what to do).
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    if !dir.is_dir() {
        return Err(LogError::Missing {
            path: dir.to_owned(),
            what: "log folder".to_owned(),
        });
    }
    let path = dir.join(MANIFEST_FILE);
    if !path.exists() {
        let has_files = std::fs::read_dir(dir).is_ok_and(|mut e| e.next().is_some());
        return Err(LogError::Missing {
            path,
            what: if has_files {
                "the log's manifest: this folder is an incomplete log (writing was interrupted; \
                 the manifest is written last) or not a log at all"
                    .to_owned()
            } else {
                "the log's manifest (the folder is empty)".to_owned()
            },
        });
    }
    read_versioned_json(&path, FORMAT_NAME, FORMAT_VERSION)
}

/// Read the sensor part of the log folder `dir` and validate it
/// (see [`crate::validate_sensor_log`]). Never opens `truth/`.
///
/// # Errors
/// [`LogError`] naming the file and the problem: missing, truncated `.npy`,
/// wrong dtype or shape, bad WAV or CSV, a rule of the format broken.
///
/// # Example
/// ```
/// let err = terra_log::read_sensor_log(std::path::Path::new("no/such/log")).unwrap_err();
/// assert!(err.to_string().contains("no/such/log"));
/// ```
pub fn read_sensor_log(dir: &Path) -> Result<SensorLog> {
    read_sensor_log_with(dir, &ReadOptions::default())
}

/// Options of [`read_sensor_log_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    /// Load `vibration.wav` into [`SensorLog::vibration`] (default `true`).
    /// When `false`, the file's header is checked against its size but the
    /// samples stay in the file ([`crate::VibrationSamples::Wav`]), read in
    /// chunks by [`crate::VibrationStream::for_each_chunk`]: a traverse of any
    /// length then takes memory for its other streams only.
    pub load_vibration: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            load_vibration: true,
        }
    }
}

/// [`read_sensor_log`] with options (e.g. leave the large WAV unread).
///
/// # Errors
/// As [`read_sensor_log`].
pub fn read_sensor_log_with(dir: &Path, options: &ReadOptions) -> Result<SensorLog> {
    let manifest = read_manifest(dir)?;
    let mut log = SensorLog::new(manifest);
    // Check the sensor list before opening files, so a bad entry is reported as such.
    for info in &log.manifest.sensors {
        if info.file != info.stream.file_name() {
            return Err(LogError::invalid(
                dir.join(MANIFEST_FILE),
                format!(
                    "sensors: stream {} must be in file {:?}, not {:?}",
                    info.stream,
                    info.stream.file_name(),
                    info.file
                ),
            ));
        }
    }
    let kinds: Vec<StreamKind> = log.manifest.sensors.iter().map(|s| s.stream).collect();
    for kind in kinds {
        let path = dir.join(kind.file_name());
        if !path.is_file() {
            return Err(LogError::Missing {
                path,
                what: format!("stream {kind} listed in manifest.json"),
            });
        }
        let cols = kind.npy_columns().map_or(0, <[&str]>::len);
        match kind {
            StreamKind::Vibration if options.load_vibration => {
                log.vibration = Some(VibrationReader::open(dir, &log.manifest)?.read_all()?)
            }
            StreamKind::Vibration => {
                log.vibration = Some(VibrationReader::open(dir, &log.manifest)?.into_file_backed())
            }
            StreamKind::Behavior => log.behavior = Some(read_behavior(&path)?),
            StreamKind::Torque => {
                log.torque = Some(rows(&path, cols, |r| TorqueSample {
                    t: ts(r[0]),
                    torque_nm: r[1],
                })?)
            }
            StreamKind::WheelEncoders => {
                log.wheel_encoders = Some(rows(&path, cols, |r| EncoderSample {
                    t: ts(r[0]),
                    angle_rad: [r[1], r[2], r[3], r[4]],
                })?)
            }
            StreamKind::SinkageAbs => {
                log.sinkage_abs = Some(rows(&path, cols, |r| AbsSinkageSample {
                    t: ts(r[0]),
                    sinkage_m: (!r[1].is_nan()).then_some(r[1]),
                })?)
            }
            StreamKind::SinkageRel => {
                log.sinkage_rel = Some(rows(&path, cols, |r| SinkageSample {
                    t: ts(r[0]),
                    sinkage_m: r[1],
                })?)
            }
            StreamKind::Tilt => {
                log.tilt = Some(rows(&path, cols, |r| TiltSample {
                    t: ts(r[0]),
                    pitch_rad: r[1],
                    roll_rad: r[2],
                })?)
            }
            StreamKind::Odometry => log.odometry = Some(rows(&path, cols, pose_from_row)?),
            StreamKind::DrawbarPull => {
                log.drawbar_pull = Some(rows(&path, cols, |r| DrawbarPullSample {
                    t: ts(r[0]),
                    force_n: r[1],
                })?)
            }
            StreamKind::VibrationChannels | StreamKind::WheelTorque | StreamKind::WheelSpeed => {
                let channels = log
                    .manifest
                    .sensor(kind)
                    .map(|s| s.channels.clone())
                    .unwrap_or_default();
                if channels.is_empty() {
                    return Err(LogError::invalid(
                        dir.join(MANIFEST_FILE),
                        format!(
                            "sensors: channel stream {kind} needs a non-empty \"channels\" list"
                        ),
                    ));
                }
                let stream = read_channel_stream(&path, channels)?;
                match kind {
                    StreamKind::VibrationChannels => log.vibration_channels = Some(stream),
                    StreamKind::WheelTorque => log.wheel_torque = Some(stream),
                    _ => log.wheel_speed = Some(stream),
                }
            }
            StreamKind::TerrainLabels => log.terrain_labels = Some(read_terrain_labels(&path)?),
        }
    }
    let has_camera = |name: &str| log.manifest.cameras.iter().any(|c| c.name == name);
    if has_camera(crate::camera::STEREO_CAMERA) {
        log.stereo_frames = Some(crate::camera::read_frame_times(
            dir,
            crate::camera::STEREO_DIR,
        )?);
    }
    if has_camera(crate::camera::BELLY_CAMERA) {
        log.belly_frames = Some(crate::camera::read_frame_times(
            dir,
            crate::camera::BELLY_DIR,
        )?);
    }
    let needed = log.required_format_version();
    if log.manifest.version < needed {
        return Err(LogError::invalid(
            dir.join(MANIFEST_FILE),
            format!(
                "format version {} cannot hold its streams and cameras (they need format version {needed})",
                log.manifest.version
            ),
        ));
    }
    crate::validate::validate_sensor_log_impl(dir, &log)?;
    Ok(log)
}

/// Seconds to a time stamp. Non-finite input gives `i64::MIN`, which the
/// validator rejects as "not finite / not increasing"; callers check
/// finiteness in [`rows`] before this anyway.
pub fn ts(secs: f64) -> Timestamp {
    Timestamp::from_secs_f64(secs)
}

/// A pose from a row `[t_s, x, y, z, roll, pitch, yaw]`.
pub fn pose_from_row(r: &[f64]) -> PoseSample {
    PoseSample {
        t: ts(r[0]),
        pose: Pose::from_xyz_rpy([r[1], r[2], r[3]], [r[4], r[5], r[6]]),
    }
}

/// Read an `(N, cols)` float64 stream whose column 0 is time: time stamps
/// must be finite and within ±10^9 s (so the nanosecond conversion cannot
/// saturate).
fn read_timed_array(path: &Path, cols: usize) -> Result<Array2<f64>> {
    let a: Array2<f64> = read_array2(path, Some(cols))?;
    if let Some((k, t)) = a
        .column(0)
        .iter()
        .enumerate()
        .find(|(_, t)| !t.is_finite() || t.abs() > MAX_ABS_TIME_S)
    {
        return Err(LogError::invalid(
            path,
            format!("row {k}: time stamp t_s = {t} is not a finite time within ±1e9 s"),
        ));
    }
    Ok(a)
}

/// The rows of `a` as slices.
fn slices<'a>(path: &Path, a: &'a Array2<f64>) -> Result<Vec<&'a [f64]>> {
    // Invariant: read_array2 returns standard layout, so each row is contiguous.
    a.rows()
        .into_iter()
        .map(|row| {
            row.to_slice()
                .ok_or_else(|| LogError::invalid(path, "non-contiguous row"))
        })
        .collect()
}

/// Read an `(N, cols)` float64 stream and map rows; its time stamps
/// (column 0) must be finite and within ±10^9 s.
pub fn rows<T>(path: &Path, cols: usize, f: impl Fn(&[f64]) -> T) -> Result<Vec<T>> {
    let a = read_timed_array(path, cols)?;
    Ok(slices(path, &a)?.into_iter().map(f).collect())
}

/// Read a channel stream `(N, 1 + channels)`: time stamps checked as in
/// [`rows`], values may be NaN (no measurement).
fn read_channel_stream(path: &Path, channels: Vec<crate::Channel>) -> Result<ChannelStream> {
    let n = channels.len();
    let a = read_timed_array(path, 1 + n)?;
    let mut stream = ChannelStream::new(channels);
    stream.times.reserve(a.nrows());
    stream.values.reserve(a.nrows() * n);
    for r in slices(path, &a)? {
        stream.times.push(ts(r[0]));
        stream.values.extend_from_slice(&r[1..]);
    }
    Ok(stream)
}

/// Read `terrain_labels.csv` (`t_start_s,t_end_s,terrain`).
fn read_terrain_labels(path: &Path) -> Result<Vec<TerrainAnnotation>> {
    read_csv_rows(path, LABELS_HEADER, |row| {
        let terrain = row.field(2);
        if terrain.is_empty() {
            return Err(row.error("empty terrain name".to_owned()));
        }
        Ok(TerrainAnnotation {
            start: ts(row.time(0, "t_start_s")?),
            end: ts(row.time(1, "t_end_s")?),
            terrain: terrain.to_owned(),
        })
    })
}

/// One data line of a headed CSV file of this format (no quoting).
struct CsvRow<'a> {
    path: &'a Path,
    line: usize,
    fields: Vec<&'a str>,
}

impl CsvRow<'_> {
    fn error(&self, message: String) -> LogError {
        LogError::Csv {
            path: self.path.to_owned(),
            line: self.line,
            message,
        }
    }

    /// Field `k`, trimmed (the caller checked the field count).
    fn field(&self, k: usize) -> &str {
        self.fields.get(k).map_or("", |f| f.trim())
    }

    /// Field `k` as a finite number.
    fn number(&self, k: usize, name: &str) -> Result<f64> {
        let raw = self.fields.get(k).copied().unwrap_or("");
        let v: f64 = raw
            .trim()
            .parse()
            .map_err(|_| self.error(format!("{name} {raw:?} is not a number")))?;
        if !v.is_finite() {
            return Err(self.error(format!("{name} must be finite, got {raw}")));
        }
        Ok(v)
    }

    /// Field `k` as a time in seconds within ±1e9 s.
    fn time(&self, k: usize, name: &str) -> Result<f64> {
        let v = self.number(k, name)?;
        if v.abs() > MAX_ABS_TIME_S {
            return Err(self.error(format!("{name} {v} is beyond ±1e9 s")));
        }
        Ok(v)
    }
}

/// Read a CSV file with exactly the header `header` and as many fields per
/// line as it names, mapping each non-empty data line with `parse`.
fn read_csv_rows<T>(
    path: &Path,
    header: &str,
    mut parse: impl FnMut(&CsvRow<'_>) -> Result<T>,
) -> Result<Vec<T>> {
    let text = read_text(path)?;
    let csv_err = |line: usize, message: String| LogError::Csv {
        path: path.to_owned(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim_end_matches('\r') == header => {}
        Some((_, h)) => {
            return Err(csv_err(1, format!("header is {h:?}, expected {header:?}")));
        }
        None => {
            return Err(csv_err(
                1,
                format!("empty file, expected header {header:?}"),
            ));
        }
    }
    let n_fields = header.split(',').count();
    let mut out = Vec::new();
    for (i, line) in lines {
        let line = line.trim_end_matches('\r');
        if line.is_empty() {
            continue;
        }
        let row = CsvRow {
            path,
            line: i + 1,
            fields: line.split(',').collect(),
        };
        if row.fields.len() != n_fields {
            return Err(row.error(format!(
                "{} fields, expected {n_fields} ({header})",
                row.fields.len()
            )));
        }
        out.push(parse(&row)?);
    }
    Ok(out)
}

/// The bytes of `path`; [`LogError::Missing`] with `missing_what` when it
/// does not exist, [`LogError::Io`] for any other failure.
pub(crate) fn read_bytes(path: &Path, missing_what: &str) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => LogError::Missing {
            path: path.to_owned(),
            what: missing_what.to_owned(),
        },
        _ => LogError::io(path, e),
    })
}

fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bytes(path, "required file")?;
    String::from_utf8(bytes).map_err(|e| {
        LogError::invalid(
            path,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

fn json_error(path: &Path, text: &str, e: &serde_json::Error) -> LogError {
    let full = e.to_string();
    // The position is in the error's own fields; drop serde's repeat of it.
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let bare = full.strip_suffix(&suffix).unwrap_or(&full);
    // Only a type/value error sits at a key; syntax and EOF errors do not.
    let key = (e.classify() == serde_json::error::Category::Data)
        .then(|| json_key_near(text, e.line(), e.column()))
        .flatten();
    let message = match key {
        Some(key) if !bare.contains(&format!("`{key}`")) => format!("key {key:?}: {bare}"),
        _ => bare.to_owned(),
    };
    LogError::Json {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message,
    }
}

/// The JSON key nearest before `(line, column)` (1-based), looking back at
/// most a few lines: in our pretty-printed files that is the key whose value
/// failed to parse (or the array holding it).
fn json_key_near(text: &str, line: usize, column: usize) -> Option<String> {
    const MAX_LINES_BACK: usize = 20;
    let lines: Vec<&str> = text.lines().collect();
    let last = line.checked_sub(1)?.min(lines.len().checked_sub(1)?);
    for i in (last.saturating_sub(MAX_LINES_BACK)..=last).rev() {
        let l = lines[i];
        // On the error line, only what precedes the error position counts.
        let upto = if i + 1 == line {
            l.get(..column.min(l.len())).unwrap_or(l)
        } else {
            l
        };
        if let Some(end) = upto.rfind("\":") {
            let start = upto[..end].rfind('"')?;
            return Some(upto[start + 1..end].to_owned());
        }
    }
    None
}

/// Read and parse a JSON file (errors name the line and column).
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_text(path)?;
    serde_json::from_str(&text).map_err(|e| json_error(path, &text, &e))
}

/// Parse a manifest: check `format` and `version` first (so a newer file
/// is reported as newer, not as having unknown keys), then the full schema.
pub fn read_versioned_json<T: DeserializeOwned>(
    path: &Path,
    format: &'static str,
    supported: u32,
) -> Result<T> {
    let text = read_text(path)?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| json_error(path, &text, &e))?;
    let found = value.get("format").and_then(|v| v.as_str());
    if found != Some(format) {
        return Err(LogError::WrongFormat {
            path: path.to_owned(),
            found: found.map_or_else(|| "(no \"format\" key)".to_owned(), str::to_owned),
            expected: format,
        });
    }
    match value.get("version").and_then(serde_json::Value::as_u64) {
        Some(v) if v > u64::from(supported) => {
            return Err(LogError::NewerVersion {
                path: path.to_owned(),
                found: u32::try_from(v).unwrap_or(u32::MAX),
                supported,
            });
        }
        Some(0) | None => {
            return Err(LogError::invalid(
                path,
                "key \"version\" must be a positive integer (format version)",
            ));
        }
        Some(_) => {}
    }
    serde_json::from_str(&text).map_err(|e| json_error(path, &text, &e))
}

fn read_behavior(path: &Path) -> Result<Vec<BehaviorInterval>> {
    read_csv_rows(path, BEHAVIOR_HEADER, |row| {
        let (t0, t1) = (row.time(0, "t_start_s")?, row.time(1, "t_end_s")?);
        let behavior = Behavior::from_name(row.field(2)).ok_or_else(|| {
            row.error(format!(
                "unknown behavior {:?} (normal, incremental_slip, stop_and_spin, testbed)",
                row.fields[2]
            ))
        })?;
        let state = BehaviorState::from_name(row.field(3)).ok_or_else(|| {
            row.error(format!(
                "unknown state {:?} (drive, slip_33, slip_50, slip_67, stop, spin, run)",
                row.fields[3]
            ))
        })?;
        Ok(BehaviorInterval {
            start: ts(t0),
            end: ts(t1),
            behavior,
            state,
            commanded_slip: row.number(4, "commanded_slip")?,
        })
    })
}
