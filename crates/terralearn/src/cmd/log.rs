//! `terralearn log ...` (owned by the terra_log work).
//!
//! `terralearn log info DIR [--json]` summarizes a sensor log: each stream
//! with its sample count, nominal and measured rate and duration; the total
//! duration; distance driven (odometry, and truth when present); behavior
//! state counts; and, when truth exists, the true terrain class proportions
//! along the driven path.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use terra_log::{GroundTruth, SensorLog, StreamKind, path_length_xy_m, seconds_between, secs_f64};

/// Subcommands of `terralearn log`.
#[derive(Debug, clap::Subcommand)]
pub enum LogCommand {
    /// Summarize what a sensor log holds.
    Info {
        /// Log directory.
        dir: PathBuf,
        /// Print machine-readable JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Run the subcommand.
pub fn run(command: LogCommand) -> anyhow::Result<()> {
    match command {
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
}

#[derive(Debug, Default, Serialize)]
struct StateInfo {
    count: usize,
    total_s: f64,
}

fn log_info(dir: &Path) -> anyhow::Result<LogInfo> {
    let log = terra_log::read_sensor_log(dir)
        .with_context(|| format!("reading sensor log {}", dir.display()))?;
    let truth = terra_log::read_ground_truth(dir)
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
                measured_rate_hz: if info.stream == StreamKind::Behavior {
                    None
                } else {
                    s.measured_rate_hz()
                },
                first_s: s.first.map(secs_f64),
                last_s: s.last.map(secs_f64),
                duration_s: s.duration_s(),
                measured_samples,
            })
        })
        .collect();

    let mut behavior: BTreeMap<String, StateInfo> = BTreeMap::new();
    for b in log.behavior.iter().flatten() {
        let e = behavior
            .entry(format!("{}/{}", b.behavior, b.state))
            .or_default();
        e.count += 1;
        e.total_s += seconds_between(b.start, b.end);
    }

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
    })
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
    let _ = writeln!(
        out,
        "{:<15} {:<19} {:>10} {:>12} {:>13} {:>12}",
        "stream", "file", "samples", "nominal Hz", "measured Hz", "duration s"
    );
    for s in &info.streams {
        let samples = match s.measured_samples {
            Some(m) => format!("{m}/{}", s.samples),
            None => s.samples.to_string(),
        };
        let _ = writeln!(
            out,
            "{:<15} {:<19} {:>10} {:>12} {:>13} {:>12.3}",
            s.stream,
            s.file,
            samples,
            fmt_opt(s.nominal_rate_hz, 1),
            fmt_opt(s.measured_rate_hz, 3),
            s.duration_s
        );
    }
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
    if !info.behavior.is_empty() {
        let _ = writeln!(out, "behavior   (intervals, total time)");
        for (state, s) in &info.behavior {
            let _ = writeln!(out, "  {:<32} {:>6} {:>10.1} s", state, s.count, s.total_s);
        }
    }
    if info.testbed_runs > 0 {
        let _ = writeln!(out, "testbed    {} runs", info.testbed_runs);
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
