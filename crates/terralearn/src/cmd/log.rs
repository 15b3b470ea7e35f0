//! `terralearn log ...` (owned by the terra_log work).
//!
//! `terralearn log info DIR [--json]` summarizes a sensor log: each stream
//! with its sample count, nominal and measured rate and duration; the total
//! duration; distance driven (odometry, and truth when present); behavior
//! state counts; when truth exists, the true terrain class proportions
//! along the driven path; and each camera stream: frame count, nominal and
//! measured rate, image size, intrinsics, mounting, stereo frames with no
//! valid range (every range file is read), and how many stereo frames have
//! a truth class image (files counted, never read).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use terra_log::{SensorLog, StreamKind, path_length_xy_m, seconds_between, secs_f64};
use terra_truth::GroundTruth;

/// Subcommands of `terralearn log`.
#[derive(Debug, clap::Subcommand)]
pub enum LogCommand {
    /// Summarize what a sensor log holds (or list an MCAP bag's topics,
    /// types and rates).
    Info {
        /// Log directory, or a `.mcap` bag.
        dir: PathBuf,
        /// Print machine-readable JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Write a log as a ROS 2 MCAP bag (docs/ros2-mcap.md; opens in Foxglove).
    Export {
        /// Log directory.
        dir: PathBuf,
        /// The bag to write.
        #[arg(long)]
        out: PathBuf,
        /// Chunk compression: zstd, lz4 or none.
        #[arg(long, default_value = "zstd")]
        compression: String,
    },
}

/// `--compression` of `log export` and `simulate --format mcap`.
pub fn parse_compression(name: &str) -> anyhow::Result<terra_ros::Compression> {
    terra_ros::Compression::from_name(name)
        .with_context(|| format!("--compression {name:?}: expected zstd, lz4 or none"))
}

/// Export a log to a bag and print what was written.
pub fn export(
    dir: &std::path::Path,
    out: &std::path::Path,
    compression: terra_ros::Compression,
) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let report = terra_ros::export_log(dir, out, compression)
        .with_context(|| format!("exporting {} to {}", dir.display(), out.display()))?;
    let n: u64 = report.messages.values().sum();
    println!(
        "wrote {} ({:.1} MB, {n} messages on {} topics) in {:.1} s",
        out.display(),
        report.bytes as f64 / 1e6,
        report.messages.len(),
        started.elapsed().as_secs_f64()
    );
    if !report.not_exported.is_empty() {
        println!(
            "note: not exported (no ROS counterpart here): {}",
            report.not_exported.join(", ")
        );
    }
    Ok(())
}

/// Run the subcommand.
pub fn run(command: LogCommand) -> anyhow::Result<()> {
    match command {
        LogCommand::Export {
            dir,
            out,
            compression,
        } => export(&dir, &out, parse_compression(&compression)?),
        LogCommand::Info { dir, json }
            if dir.is_file() && dir.extension().is_some_and(|e| e == "mcap") =>
        {
            let summary = terra_ros::summarize(&dir)?;
            if json {
                let topics: Vec<serde_json::Value> = summary
                    .topics
                    .iter()
                    .map(|(t, s)| {
                        serde_json::json!({
                            "topic": t, "type": s.channel.schema_name, "encoding": s.channel.message_encoding,
                            "messages": s.count, "rate_hz": s.rate_hz(), "bytes": s.bytes,
                            "first_s": s.first_ns as f64 * 1e-9, "last_s": s.last_ns as f64 * 1e-9,
                        })
                    })
                    .collect();
                let v = serde_json::json!({"bag": dir, "bytes": summary.file_bytes, "topics": topics,
                    "metadata": summary.metadata.keys().collect::<Vec<_>>()});
                println!(
                    "{}",
                    serde_json::to_string_pretty(&v).context("encoding JSON")?
                );
            } else {
                print!("{summary}");
            }
            Ok(())
        }
        LogCommand::Info { dir, json } => {
            let info = log_info(&dir)?;
            if json {
                let text = serde_json::to_string_pretty(&info).context("encoding JSON")?;
                println!("{text}");
            } else {
                print!("{}", render_text(&info));
            }
            Ok(())
        }
    }
}

/// Everything `log info` reports (also its `--json` schema).
#[derive(Debug, Serialize)]
struct LogInfo {
    dir: PathBuf,
    format: String,
    version: u32,
    platform: String,
    scenario: String,
    seed: u64,
    rover: String,
    start_s: f64,
    end_s: f64,
    duration_s: f64,
    streams: Vec<StreamInfo>,
    distance_odometry_m: Option<f64>,
    distance_truth_m: Option<f64>,
    /// `"behavior/state"` → count and total time.
    behavior: BTreeMap<String, StateInfo>,
    testbed_runs: usize,
    has_truth: bool,
    /// Class name → fraction of the driven distance (right-front wheel
    /// contact point on the true class raster), or of time under the wheel
    /// (truth wheel state) when the log has no raster.
    truth_class_fraction: Option<BTreeMap<String, f64>>,
    /// How `truth_class_fraction` was measured.
    truth_class_basis: Option<String>,
    /// Camera streams (stereo left, belly), in manifest order.
    cameras: Vec<CameraStreamInfo>,
    /// Terrain annotations (format v2 `terrain_labels`): terrain → count
    /// of intervals and total time. Hand labels, not truth.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    terrain_labels: BTreeMap<String, StateInfo>,
}

/// One camera stream of a log.
#[derive(Debug, Serialize)]
struct CameraStreamInfo {
    camera: String,
    folder: String,
    frames: usize,
    nominal_rate_hz: f64,
    measured_rate_hz: Option<f64>,
    first_s: Option<f64>,
    last_s: Option<f64>,
    width_px: u32,
    height_px: u32,
    fx_px: f64,
    fy_px: f64,
    cx_px: f64,
    cy_px: f64,
    /// Camera position in the body frame `[forward, right, down]`, m.
    body_from_camera_translation_m: [f64; 3],
    /// Stereo only: frames whose range array has no finite point.
    frames_without_range: Option<usize>,
    /// Stereo only: mean over readable frames of the fraction of pixels with range.
    mean_valid_range_fraction: Option<f64>,
    /// Frames whose files could not be read (missing, wrong size, corrupt).
    frames_unreadable: usize,
    /// The first such error, if any.
    first_unreadable: Option<String>,
    /// Stereo only, when the log has a truth folder: class images present
    /// (`truth/stereo/NNNNNN_class.npy`, counted, not read).
    truth_class_images: Option<usize>,
}

#[derive(Debug, Serialize)]
struct StreamInfo {
    stream: String,
    file: String,
    samples: usize,
    nominal_rate_hz: Option<f64>,
    measured_rate_hz: Option<f64>,
    first_s: Option<f64>,
    last_s: Option<f64>,
    duration_s: f64,
    /// Absolute sinkage only: frames with a measurement.
    measured_samples: Option<usize>,
    /// Channel streams only (format v2): `"name [unit]"` per column.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    channels: Vec<String>,
}

#[derive(Debug, Default, Serialize)]
struct StateInfo {
    count: usize,
    total_s: f64,
}

/// Count and total time of named intervals (behavior states, annotations).
fn interval_totals(
    intervals: impl Iterator<Item = (String, terra_core::Timestamp, terra_core::Timestamp)>,
) -> BTreeMap<String, StateInfo> {
    let mut out: BTreeMap<String, StateInfo> = BTreeMap::new();
    for (name, start, end) in intervals {
        let e = out.entry(name).or_default();
        e.count += 1;
        e.total_s += seconds_between(start, end);
    }
    out
}

/// Print named interval totals under a heading.
fn write_interval_totals(out: &mut String, heading: &str, totals: &BTreeMap<String, StateInfo>) {
    use std::fmt::Write;
    if totals.is_empty() {
        return;
    }
    let _ = writeln!(out, "{heading}");
    for (name, s) in totals {
        let _ = writeln!(out, "  {:<32} {:>6} {:>10.1} s", name, s.count, s.total_s);
    }
}

fn log_info(dir: &Path) -> anyhow::Result<LogInfo> {
    // The microphone WAV stays in its file (its header is checked): a log
    // of any length opens in the memory of its other streams.
    let read = terra_log::ReadOptions {
        load_vibration: false,
    };
    let log = terra_log::read_sensor_log_with(dir, &read)
        .with_context(|| format!("reading sensor log {}", dir.display()))?;
    let truth = terra_truth::read_ground_truth(dir)
        .with_context(|| format!("reading the truth part of {}", dir.display()))?;
    let m = &log.manifest;

    let streams = m
        .sensors
        .iter()
        .filter_map(|info| {
            let s = log.stream_summary(info.stream)?;
            let measured_samples = (info.stream == StreamKind::SinkageAbs).then(|| {
                log.sinkage_abs
                    .as_ref()
                    .map_or(0, |v| v.iter().filter(|s| s.sinkage_m.is_some()).count())
            });
            Some(StreamInfo {
                stream: info.stream.name().to_owned(),
                file: info.file.clone(),
                samples: s.count,
                nominal_rate_hz: info.rate_hz,
                // Channel streams may have recorder gaps: their rate is the
                // one the format checks, from the median interval.
                measured_rate_hz: match log.channel_stream(info.stream) {
                    _ if info.stream.is_event_stream() => None,
                    Some(c) => c.median_interval_s().map(|d| 1.0 / d),
                    None => s.measured_rate_hz(),
                },
                first_s: s.first.map(secs_f64),
                last_s: s.last.map(secs_f64),
                duration_s: s.duration_s(),
                measured_samples,
                channels: info
                    .channels
                    .iter()
                    .map(|c| format!("{} [{}]", c.name, c.unit))
                    .collect(),
            })
        })
        .collect();
    let terrain_labels = interval_totals(
        log.terrain_labels
            .iter()
            .flatten()
            .map(|a| (a.terrain.clone(), a.start, a.end)),
    );

    let behavior = interval_totals(
        log.behavior
            .iter()
            .flatten()
            .map(|b| (format!("{}/{}", b.behavior, b.state), b.start, b.end)),
    );

    let (truth_class_fraction, truth_class_basis) = truth
        .as_ref()
        .and_then(|t| class_fractions(&log, t))
        .unzip();

    Ok(LogInfo {
        dir: dir.to_owned(),
        format: m.format.clone(),
        version: m.version,
        platform: format!("{:?}", m.platform).to_lowercase(),
        scenario: m.scenario.clone(),
        seed: m.seed,
        rover: m.rover.name.clone(),
        start_s: secs_f64(m.time_span.start),
        end_s: secs_f64(m.time_span.end),
        duration_s: m.time_span.duration_s(),
        streams,
        distance_odometry_m: log.odometry.as_deref().map(path_length_xy_m),
        distance_truth_m: truth
            .as_ref()
            .and_then(|t| t.poses.as_deref())
            .map(path_length_xy_m),
        behavior,
        testbed_runs: m.runs.len(),
        has_truth: truth.is_some(),
        truth_class_fraction,
        truth_class_basis,
        cameras: camera_streams(dir, &log),
        terrain_labels,
    })
}

/// Summarize every camera of the manifest. The stereo range files are read
/// (to count frames without valid range); truth class images are only counted.
fn camera_streams(dir: &Path, log: &SensorLog) -> Vec<CameraStreamInfo> {
    use terra_log::{BELLY_CAMERA, STEREO_CAMERA};
    let m = &log.manifest;
    m.cameras
        .iter()
        .map(|c| {
            let is_stereo = c.name == STEREO_CAMERA;
            let times = if is_stereo {
                log.stereo_frames.as_deref()
            } else if c.name == BELLY_CAMERA {
                log.belly_frames.as_deref()
            } else {
                None
            }
            .unwrap_or(&[]);
            let (first, last) = (times.first().copied(), times.last().copied());
            let measured_rate_hz = match (first, last) {
                (Some(a), Some(b)) if times.len() > 1 && b > a => {
                    Some((times.len() - 1) as f64 / seconds_between(a, b))
                }
                _ => None,
            };
            let mut frames_unreadable = 0;
            let mut first_unreadable = None;
            let mut note = |e: terra_log::LogError| {
                frames_unreadable += 1;
                first_unreadable.get_or_insert_with(|| e.to_string());
            };
            let (mut frames_without_range, mut mean_valid_range_fraction) = (None, None);
            if is_stereo {
                let (mut without, mut fraction_sum, mut read) = (0usize, 0.0f64, 0usize);
                for k in 0..times.len() {
                    match terra_log::read_stereo_frame(dir, m, k) {
                        Ok(f) => {
                            let pixels = f.points_in_camera_m.len() / 3;
                            let valid = f
                                .points_in_camera_m
                                .outer_iter()
                                .flat_map(|row| {
                                    row.outer_iter()
                                        .map(|p| p.iter().all(|v| v.is_finite()))
                                        .collect::<Vec<_>>()
                                })
                                .filter(|&v| v)
                                .count();
                            if valid == 0 {
                                without += 1;
                            }
                            fraction_sum += valid as f64 / pixels.max(1) as f64;
                            read += 1;
                        }
                        Err(e) => note(e),
                    }
                }
                frames_without_range = Some(without);
                mean_valid_range_fraction = (read > 0).then(|| fraction_sum / read as f64);
            } else {
                for k in 0..times.len() {
                    if let Err(e) = terra_log::read_belly_frame(dir, m, k) {
                        note(e);
                    }
                }
            }
            let truth_stereo = dir
                .join(terra_log::TRUTH_DIR)
                .join(terra_log::camera::STEREO_DIR);
            let truth_class_images =
                (is_stereo && dir.join(terra_log::TRUTH_DIR).is_dir()).then(|| {
                    std::fs::read_dir(&truth_stereo).map_or(0, |entries| {
                        entries
                            .flatten()
                            .filter(|e| e.file_name().to_string_lossy().ends_with("_class.npy"))
                            .count()
                    })
                });
            CameraStreamInfo {
                camera: c.name.clone(),
                folder: c.folder.clone(),
                frames: times.len(),
                nominal_rate_hz: c.rate_hz,
                measured_rate_hz,
                first_s: first.map(secs_f64),
                last_s: last.map(secs_f64),
                width_px: c.width_px,
                height_px: c.height_px,
                fx_px: c.fx_px,
                fy_px: c.fy_px,
                cx_px: c.cx_px,
                cy_px: c.cy_px,
                body_from_camera_translation_m: c.body_from_camera.translation_m,
                frames_without_range,
                mean_valid_range_fraction,
                frames_unreadable,
                first_unreadable,
                truth_class_images,
            }
        })
        .collect()
}

/// True class proportions along the driven path.
///
/// Preferred: the class raster under the right-front wheel's contact point
/// along the true poses, weighted by distance moved (so stops and spins do
/// not count). Fallback: the truth wheel-state class, weighted by time.
fn class_fractions(
    log: &SensorLog,
    truth: &GroundTruth,
) -> Option<(BTreeMap<String, f64>, String)> {
    const NONE: &str = "none";
    let mut weight: BTreeMap<String, f64> = BTreeMap::new();
    let basis;
    if let (Some(raster), Some(poses)) = (&truth.class_raster, &truth.poses) {
        let g = &log.manifest.rover;
        // Right-front contact point in the body frame [forward, right, down].
        let contact_in_rover = [
            g.wheelbase_m.unwrap_or(0.0) / 2.0,
            g.track_m.unwrap_or(0.0) / 2.0,
            g.wheel_radius_m,
        ];
        let points: Vec<[f64; 3]> = poses
            .iter()
            .map(|p| p.pose.point_in_world(contact_in_rover))
            .collect();
        for w in points.windows(2) {
            let step_m = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            let class = raster.class_at(w[1][0], w[1][1]).map_or(NONE, |c| c.name());
            *weight.entry(class.to_owned()).or_default() += step_m;
        }
        basis = "distance of the right-front wheel over the true class raster".to_owned();
    } else if let Some(states) = &truth.wheel_state {
        for w in states.windows(2) {
            let dt_s = seconds_between(w[0].t, w[1].t);
            let class = w[0].class.map_or(NONE, |c| c.name());
            *weight.entry(class.to_owned()).or_default() += dt_s;
        }
        basis = "time under the right-front wheel (truth wheel state)".to_owned();
    } else {
        return None;
    }
    weight.retain(|_, w| *w > 0.0);
    let total: f64 = weight.values().sum();
    if total <= 0.0 {
        return None;
    }
    Some((
        weight.into_iter().map(|(k, v)| (k, v / total)).collect(),
        basis,
    ))
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

fn render_text(info: &LogInfo) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    // Writing to a String cannot fail; the results are ignored below for that reason.
    let _ = writeln!(out, "log        {}", info.dir.display());
    let _ = writeln!(
        out,
        "format     {} v{}   platform {}   scenario {}   seed {}   rover {}",
        info.format, info.version, info.platform, info.scenario, info.seed, info.rover
    );
    let _ = writeln!(
        out,
        "time span  {:.3} .. {:.3} s  (duration {:.3} s)",
        info.start_s, info.end_s, info.duration_s
    );
    let _ = writeln!(out);
    let w = info
        .streams
        .iter()
        .map(|s| s.stream.len())
        .max()
        .unwrap_or(0)
        .max(15);
    let fw = info
        .streams
        .iter()
        .map(|s| s.file.len())
        .max()
        .unwrap_or(0)
        .max(19);
    let _ = writeln!(
        out,
        "{:<w$} {:<fw$} {:>10} {:>12} {:>13} {:>12}",
        "stream", "file", "samples", "nominal Hz", "measured Hz", "duration s"
    );
    for s in &info.streams {
        let samples = match s.measured_samples {
            Some(m) => format!("{m}/{}", s.samples),
            None => s.samples.to_string(),
        };
        let _ = writeln!(
            out,
            "{:<w$} {:<fw$} {:>10} {:>12} {:>13} {:>12.3}",
            s.stream,
            s.file,
            samples,
            fmt_opt(s.nominal_rate_hz, 1),
            fmt_opt(s.measured_rate_hz, 3),
            s.duration_s
        );
        if !s.channels.is_empty() {
            let _ = writeln!(out, "  channels: {}", s.channels.join(", "));
        }
    }
    write_interval_totals(
        &mut out,
        "terrain annotations (hand labels: intervals, total time)",
        &info.terrain_labels,
    );
    if info.streams.iter().any(|s| s.measured_samples.is_some()) {
        let _ = writeln!(
            out,
            "(sinkage_abs samples: frames with a measurement / camera frames)"
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "distance   odometry {} m   truth {} m",
        fmt_opt(info.distance_odometry_m, 3),
        fmt_opt(info.distance_truth_m, 3)
    );
    write_interval_totals(
        &mut out,
        "behavior   (intervals, total time)",
        &info.behavior,
    );
    if info.testbed_runs > 0 {
        let _ = writeln!(out, "testbed    {} runs", info.testbed_runs);
    }
    if info.cameras.is_empty() {
        let _ = writeln!(out, "cameras    none");
    } else {
        let _ = writeln!(
            out,
            "{:<12} {:>7} {:>11} {:>12} {:>9}  {:>7} {:>7} {:>7} {:>7}  body_from_camera m",
            "camera",
            "frames",
            "nominal Hz",
            "measured Hz",
            "size px",
            "fx px",
            "fy px",
            "cx px",
            "cy px",
        );
        for c in &info.cameras {
            let t = c.body_from_camera_translation_m;
            let _ = writeln!(
                out,
                "{:<12} {:>7} {:>11.2} {:>12} {:>9}  {:>7.1} {:>7.1} {:>7.1} {:>7.1}  [{:.3}, {:.3}, {:.3}]",
                c.camera,
                c.frames,
                c.nominal_rate_hz,
                fmt_opt(c.measured_rate_hz, 3),
                format!("{}x{}", c.width_px, c.height_px),
                c.fx_px,
                c.fy_px,
                c.cx_px,
                c.cy_px,
                t[0],
                t[1],
                t[2]
            );
            if let Some(without) = c.frames_without_range {
                let _ = writeln!(
                    out,
                    "  range: {without} of {} frames without valid range; mean {} % of pixels with range",
                    c.frames,
                    fmt_opt(c.mean_valid_range_fraction.map(|f| 100.0 * f), 1)
                );
            }
            if let Some(n) = c.truth_class_images {
                let _ = writeln!(out, "  truth: {n} frames with a class image");
            }
            if c.frames_unreadable > 0 {
                let _ = writeln!(
                    out,
                    "  UNREADABLE: {} frames; first: {}",
                    c.frames_unreadable,
                    c.first_unreadable.as_deref().unwrap_or("-")
                );
            }
        }
    }
    match (&info.truth_class_fraction, &info.truth_class_basis) {
        (Some(fractions), Some(basis)) => {
            let _ = writeln!(
                out,
                "truth      class proportions along the path ({basis}):"
            );
            for (class, f) in fractions {
                let _ = writeln!(out, "  {:<16} {:>6.1} %", class, 100.0 * f);
            }
        }
        _ if info.has_truth => {
            let _ = writeln!(out, "truth      present (no class raster or wheel state)");
        }
        _ => {
            let _ = writeln!(out, "truth      none");
        }
    }
    out
}
