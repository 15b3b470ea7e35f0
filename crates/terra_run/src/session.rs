//! One run of the 5.2 learner over a traverse: sensor events in, map
//! snapshots and (with truth) map scores out.
//!
//! [`prepare`] splits the input into the **sensor side** (the `SensorLog`
//! and a frame source: rendered ahead for a simulation, read from disk for
//! a log) and the **truth side** ([`TruthSide`]: `GroundTruth`, its
//! per-patch index and the true class images), which only this module's
//! evaluation code reads. [`drive`] feeds the learner every event in time
//! order, calls back at snapshot frames with the map, and scores the map
//! against the truth every few frames.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use ndarray::Array2;
use serde::Serialize;
use terra_core::{TerrainClass, Timestamp};
use terra_log::{PoseSample, SensorLog, StereoFrame};
use terra_map::TerrainMap;
use terra_sim::Scenario;
use terra_system::events::{Event, FrameFetchError, FrameFetchErrorKind, FrameSource, LogFrames};
use terra_system::learner::{
    FrameOutcome, Learner, LearnerConfig, LearnerReport, Reclassify, frame_is_used,
};
use terra_system::proprio::{ProprioLabel, ProprioOutcome};
use terra_truth::GroundTruth;

use crate::error::{Result, RunError};
use crate::faults::{FaultHandling, FaultOutcome, FaultSpec, FaultyFrames, InjectedFaults};
use crate::map_eval::{
    Alignment, FirstTouches, MapEvalConfig, MapScore, MapScoreSeries, TruthIndex, evaluate_map,
};
use crate::moments::{
    OdometryDistance, THESIS_MOMENTS, ThesisMoment, moment_frames, snapshot_frames, used_frames,
};
use crate::source::{RenderAhead, TruthImages};

/// What to run the learner on.
#[derive(Debug, Clone)]
pub enum RunInput {
    /// Simulate a scenario in memory (stereo frames rendered on demand;
    /// the belly camera is not rendered: 5.2 uses the logged sinkage).
    Simulation {
        /// The scenario (its `[cameras]` are switched on).
        scenario: Box<Scenario>,
        /// Simulation seed (also the learner's seed).
        seed: u64,
    },
    /// A recorded sensor log folder (evaluated when it has `truth/`).
    Log {
        /// The log folder.
        dir: PathBuf,
    },
}

/// The thesis's 5.1 experiments used one stereo pair in five: range was computed for
/// every fifth pair of the 1.5 s stereo stream (5.1.3.3, footnote
/// 29), a pair every 7.5 s or 22.5 cm at 3 cm/s. The default of
/// [`RunOptions::range_every`].
pub const THESIS_RANGE_EVERY: usize = 5;

/// Options of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Map images every this many stereo frames (0: only the moments and
    /// the last frame).
    pub every: usize,
    /// Moments (s since the log start) that also get map images: by
    /// default those of Figs. 5-12 to 5-14.
    pub moments_s: Vec<f64>,
    /// Score the map against truth every this many frames (and at every
    /// snapshot); at least 1.
    pub eval_every: usize,
    /// Draw a progress bar on stderr.
    pub show_progress: bool,
    /// Whether the learner re-classifies its memory after each retrain
    /// (default) or keeps the thesis's latest-frame classification.
    pub reclassify: Reclassify,
    /// Where a simulation's scratch folder (its vibration WAV) goes: inside
    /// the run's output folder, so a killed run leaves it there for the
    /// next run over that folder to clear; `None`: the system's temp folder.
    pub scratch_dir: Option<std::path::PathBuf>,
    /// Faults injected into the sensor side ([`crate::faults`]); `None`
    /// or a spec with every share 0: none.
    pub faults: Option<FaultSpec>,
    /// The learner uses one stereo pair in this many
    /// ([`LearnerConfig::range_every`]; default [`THESIS_RANGE_EVERY`]);
    /// the others are neither rendered nor read. `every` and the moments
    /// pick among the pairs used.
    pub range_every: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            every: 10,
            moments_s: THESIS_MOMENTS.iter().map(|m| m.time_s).collect(),
            eval_every: 5,
            show_progress: false,
            reclassify: Reclassify::Memory,
            scratch_dir: None,
            faults: None,
            range_every: THESIS_RANGE_EVERY,
        }
    }
}

/// The frames of `times` that get map images: [`snapshot_frames`] among
/// the frames the learner uses (`options.range_every`).
fn used_snapshot_frames(
    times: &[Timestamp],
    start: Timestamp,
    options: &RunOptions,
) -> BTreeSet<usize> {
    let (used, used_times) = used_frames(times, options.range_every);
    snapshot_frames(&used_times, start, options.every, &options.moments_s)
        .into_iter()
        .map(|p| used[p])
        .collect()
}

/// What the run was fed, for the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputInfo {
    /// `simulation` or `log`.
    pub kind: String,
    /// Scenario name (simulation, or the log manifest's scenario).
    pub scenario: String,
    /// Seed (simulation, or the log manifest's seed).
    pub seed: u64,
    /// The log folder, for `log`.
    pub log_dir: Option<String>,
    /// Where the stereo frames came from.
    pub frames: String,
    /// Where the truth came from, if any.
    pub truth: Option<String>,
}

/// The truth of the traverse. **Truth:** read by evaluation code only.
pub struct TruthSide {
    /// What the scoring reads of the simulator's truth as it goes: the
    /// true poses. The per-patch truth, the true wheel state and the
    /// rasters are summarized into `index` and `first_touches` when the
    /// side is made ([`TruthSide::new`]) and released (the wheel state
    /// alone grows by 1.5 kB per second of traverse).
    pub ground: GroundTruth,
    /// Per-patch true class and DP/W at 67 % slip (the 5.2 classes).
    pub index: Option<TruthIndex>,
    /// Why the map cannot be scored, when `index` is `None`.
    pub index_problem: Option<String>,
    /// When each true class first came under the right-front wheel
    /// (`None` without the true wheel state: scoring then fails, naming it).
    pub first_touches: Option<FirstTouches>,
    /// True class images of frames.
    pub images: TruthImageSource,
}

impl TruthSide {
    /// The truth side of `ground`, keeping of it only what scoring reads
    /// as the traverse goes (see [`TruthSide::ground`]).
    pub fn new(mut ground: GroundTruth, images: TruthImageSource) -> Self {
        let (index, index_problem) =
            match TruthIndex::from_ground_truth(&ground, terra_truth::TRUTH_SLIPS[2]) {
                Ok(i) => (Some(i), None),
                Err(e) => (None, Some(e.to_string())),
            };
        let first_touches = FirstTouches::from_ground_truth(&ground).ok();
        ground.patches = None;
        ground.wheel_state = None;
        ground.height_field = None;
        ground.class_raster = None;
        TruthSide {
            ground,
            index,
            index_problem,
            first_touches,
            images,
        }
    }
}

/// Where true class images come from.
pub enum TruthImageSource {
    /// Kept by the render-ahead source (simulation).
    Rendered(TruthImages),
    /// `truth/` of a log folder (every 20th frame).
    Log(PathBuf),
}

impl TruthImageSource {
    /// The true class image of frame `k`, if there is one.
    fn get(&self, k: usize) -> Option<Array2<u8>> {
        match self {
            TruthImageSource::Rendered(t) => t.take(k),
            TruthImageSource::Log(dir) => terra_truth::read_true_class_image(dir, k).ok().flatten(),
        }
    }
}

/// The input, split into its sensor side and its truth side.
pub struct Prepared {
    /// What the run was fed.
    pub info: InputInfo,
    /// The sensor log (frame times, odometry, proprioception).
    pub log: SensorLog,
    /// Sensor frames for the learner.
    pub frames: Box<dyn FrameSource>,
    /// Stereo frames that get map images.
    pub snapshots: BTreeSet<usize>,
    /// The truth, when there is one.
    pub truth: Option<TruthSide>,
    /// Wall time spent simulating, s (0 for a log).
    pub simulate_s: f64,
    /// The faults injected into `log` and `frames`, if any.
    pub faults: Option<(FaultSpec, InjectedFaults)>,
    /// The scratch folder of a simulation (its vibration WAV), removed
    /// when this is dropped.
    pub scratch: Option<tempfile::TempDir>,
}

/// Inject `options.faults` (when any share is above 0) into the sensor
/// side: `log` in place, frames through a plan.
fn inject_faults(
    options: &RunOptions,
    log: &mut SensorLog,
) -> Option<(FaultSpec, crate::faults::FaultPlan, InjectedFaults)> {
    let spec = options.faults.as_ref().filter(|f| f.is_active())?;
    let (plan, counts) = crate::faults::inject(spec, log, options.range_every);
    Some((spec.clone(), plan, counts))
}

/// `frames` with the injected faults' plan applied, and what to report.
fn with_fault_plan(
    frames: Box<dyn FrameSource>,
    faults: Option<(FaultSpec, crate::faults::FaultPlan, InjectedFaults)>,
) -> (Box<dyn FrameSource>, Option<(FaultSpec, InjectedFaults)>) {
    match faults {
        None => (frames, None),
        Some((spec, plan, counts)) => (
            Box::new(FaultyFrames::new(frames, plan)),
            Some((spec, counts)),
        ),
    }
}

struct SimFrames(RenderAhead);

impl FrameSource for SimFrames {
    fn frame(&mut self, index: usize) -> std::result::Result<StereoFrame, FrameFetchError> {
        self.0.frame(index).map_err(|e| FrameFetchError {
            index,
            kind: FrameFetchErrorKind::Missing,
            message: e.to_string(),
        })
    }
}

/// Wall time of a run's parts, s (not in `summary.json`: the same
/// inputs must give the same bytes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timing {
    /// Simulating the traverse (without rendering), s.
    pub simulate_s: f64,
    /// Waiting for stereo frames (rendering not hidden behind the learner, or reading), s.
    pub frame_wait_s: f64,
    /// The learner's own work on events (frames: features, classification, map; retraining), s.
    pub learner_s: f64,
    /// Of `learner_s`, re-classifying the memory after retrains, s.
    pub reclassify_s: f64,
    /// Scoring the map against truth, s.
    pub scoring_s: f64,
    /// Snapshot images (and the final map data), s.
    pub snapshots_s: f64,
    /// Stereo frames processed.
    pub frames: usize,
}

/// A frame source that measures how long the learner waits for frames.
struct TimedFrames<'a> {
    inner: &'a mut dyn FrameSource,
    wait_s: f64,
}

impl FrameSource for TimedFrames<'_> {
    fn frame(&mut self, index: usize) -> std::result::Result<StereoFrame, FrameFetchError> {
        let t0 = Instant::now();
        let r = self.inner.frame(index);
        self.wait_s += t0.elapsed().as_secs_f64();
        r
    }
}

/// Split `input` into the sensor side and the truth side; a simulation is
/// simulated here (cameras on, belly frames never rendered).
///
/// # Errors
/// [`RunError::Simulation`], [`RunError::Log`] (naming the file),
/// [`RunError::Missing`] when the log has no stereo frames.
pub fn prepare(input: &RunInput, options: &RunOptions) -> Result<Prepared> {
    let start = Timestamp::ZERO;
    match input {
        RunInput::Simulation { scenario, seed } => {
            let mut scenario = scenario.as_ref().clone();
            scenario.cameras.enabled = true;
            let sim_error = |message: String| RunError::Simulation {
                scenario: scenario.name.clone(),
                seed: *seed,
                message,
            };
            let t0 = Instant::now();
            // The microphone signal goes to a scratch WAV file as it is
            // synthesized (88 kB per second of traverse would otherwise stay
            // in memory); the learner reads it back a batch of 1 s segments
            // at a time.
            let mut builder = tempfile::Builder::new();
            builder.prefix(".scratch-");
            let scratch = match &options.scratch_dir {
                Some(dir) => builder.tempdir_in(dir),
                None => builder.tempdir(),
            }
            .map_err(|e| sim_error(format!("creating a scratch folder: {e}")))?;
            let wav = scratch
                .path()
                .join(terra_log::StreamKind::Vibration.file_name());
            let sim = terra_sim::simulate_to(
                &scenario,
                *seed,
                terra_sim::VibrationTarget::Wav(&wav),
                &|_| {},
            )
            .map_err(|e| sim_error(e.to_string()))?;
            let simulate_s = t0.elapsed().as_secs_f64();
            let cameras = sim
                .cameras
                .clone()
                .ok_or_else(|| sim_error("the scenario rendered no camera frames".into()))?;
            let times = sim.log.stereo_frames.clone().unwrap_or_default();
            let snapshots = used_snapshot_frames(&times, start, options);
            let keep: BTreeSet<usize> = snapshots.clone();
            let mut log = sim.log;
            let faults = inject_faults(options, &mut log);
            // Render in the order the learner will ask: after the reorder
            // window, without the frames a fault drops.
            let uses = |k: &usize| frame_is_used(*k, options.range_every);
            let schedule: Vec<usize> = match &faults {
                None => (0..cameras.stereo.len()).filter(uses).collect(),
                Some((_, plan, _)) => {
                    let faulty = log.stereo_frames.as_deref().unwrap_or_default();
                    let window = LearnerConfig::traction().reorder_window_s;
                    terra_system::repair::repair_order_indices(faulty, window)
                        .0
                        .into_iter()
                        .filter(|&k| uses(&k) && plan.frame(k) != crate::faults::FrameFault::Drop)
                        .collect()
                }
            };
            let (ahead, truth_images) = RenderAhead::start(
                Arc::clone(&cameras),
                schedule,
                Arc::new(move |k| keep.contains(&k)),
            );
            let (frames, faults) = with_fault_plan(Box::new(SimFrames(ahead)), faults);
            Ok(Prepared {
                info: InputInfo {
                    kind: "simulation".into(),
                    scenario: scenario.name.clone(),
                    seed: *seed,
                    log_dir: None,
                    frames: format!(
                        "rendered in memory ({} x {} px), {} ahead of the learner",
                        scenario.cameras.stereo_width_px,
                        scenario.cameras.stereo_height_px,
                        RenderAhead::DEPTH
                    ),
                    truth: Some("the simulation's truth (in memory)".into()),
                },
                log,
                frames,
                snapshots,
                truth: Some(TruthSide::new(
                    sim.truth,
                    TruthImageSource::Rendered(truth_images),
                )),
                simulate_s,
                faults,
                scratch: Some(scratch),
            })
        }
        RunInput::Log { dir } => {
            let log_error = |source| RunError::Log {
                path: dir.clone(),
                source,
            };
            // The microphone stays in its WAV file (read a batch of
            // segments at a time), so a log of any length fits in memory.
            let read = terra_log::ReadOptions {
                load_vibration: false,
            };
            let mut log = terra_log::read_sensor_log_with(dir, &read).map_err(log_error)?;
            let times = log.stereo_frames.clone().ok_or_else(|| RunError::Missing {
                log: dir.display().to_string(),
                what: "stereo frames (stereo/frames.npy; simulate with --cameras)",
            })?;
            let snapshots = used_snapshot_frames(&times, start, options);
            // The truth path: a separate reader, kept on this side.
            let truth = terra_truth::read_ground_truth(dir).map_err(log_error)?;
            let truth =
                truth.map(|ground| TruthSide::new(ground, TruthImageSource::Log(dir.clone())));
            let faults = inject_faults(options, &mut log);
            let (frames, faults) =
                with_fault_plan(Box::new(LogFrames::new(dir, &log.manifest)), faults);
            Ok(Prepared {
                info: InputInfo {
                    kind: "log".into(),
                    scenario: log.manifest.scenario.clone(),
                    seed: log.manifest.seed,
                    log_dir: Some(dir.display().to_string()),
                    frames: format!("read from {}", dir.join("stereo").display()),
                    truth: truth
                        .as_ref()
                        .map(|_| format!("{}", dir.join("truth").display())),
                },
                frames,
                log,
                snapshots,
                truth,
                simulate_s: 0.0,
                faults,
                scratch: None,
            })
        }
    }
}

/// What a snapshot callback is shown.
pub struct SnapshotView<'a> {
    /// Stereo frame index.
    pub frame: usize,
    /// Frame time since the log start, s.
    pub time_s: f64,
    /// Distance travelled by odometry, m.
    pub distance_m: f64,
    /// The thesis figure this frame stands for, if any.
    pub moment: Option<ThesisMoment>,
    /// The map after this frame.
    pub map: &'a TerrainMap,
    /// The rover's estimated path so far, `[forward, right]` m.
    pub rover_path_m: &'a [[f64; 2]],
    /// `true` for the final map (after the last frame and label).
    pub is_final: bool,
    /// The proprioceptive labels that arrived since the previous snapshot,
    /// in time order, each with the rover's estimated `[forward, right]`
    /// position (m) when it arrived.
    pub new_labels: &'a [(ProprioLabel, [f64; 2])],
}

/// One map snapshot in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SnapshotRecord {
    /// Stereo frame index.
    pub frame: usize,
    /// Frame time, s.
    pub time_s: f64,
    /// Distance travelled by odometry, m.
    pub distance_m: f64,
    /// True distance travelled (truth), m.
    pub true_distance_m: Option<f64>,
    /// The thesis figure this frame stands for.
    pub thesis: Option<ThesisMoment>,
    /// Map cells at that time.
    pub map_cells: usize,
    /// Cells with a class prediction.
    pub predicted_cells: usize,
    /// Predicted cells shown as Unknown.
    pub unknown_cells: usize,
    /// Cells the wheel touched (labelled).
    pub touched_cells: usize,
    /// Share of each true material among the frame's ground pixels (truth;
    /// empty when no true class image).
    pub true_classes_in_view: Vec<(String, f64)>,
    /// Files written for this snapshot.
    pub files: Vec<String>,
    /// The map score at that frame (truth).
    pub score: Option<MapScore>,
}

/// Everything a run measured.
#[derive(Debug, Clone, Serialize)]
pub struct DriveOutcome {
    /// Stereo frames in the log.
    pub frames_total: usize,
    /// The learner used every this-many-th of them ([`RunOptions::range_every`]).
    pub range_every: usize,
    /// Stereo frames the learner used.
    pub frames_used: usize,
    /// Frames by outcome (`mapped`, `dropped`, `no_pose`, ...).
    pub frames_by_outcome: BTreeMap<String, usize>,
    /// Log duration (last odometry or frame time), s.
    pub duration_s: f64,
    /// Distance travelled by odometry, m.
    pub distance_m: f64,
    /// True distance travelled, m (truth).
    pub true_distance_m: Option<f64>,
    /// Proprioceptive labels by class name.
    pub labels_by_class: BTreeMap<String, usize>,
    /// Cells the wheel touched, by class letter (final map).
    pub touched_by_class: BTreeMap<String, usize>,
    /// How the map treats patches out of view after a retrain.
    pub reclassify: Reclassify,
    /// The learner's own report (what it did and skipped).
    pub learner: LearnerReport,
    /// Map snapshots.
    pub snapshots: Vec<SnapshotRecord>,
    /// Map scores over the traverse (truth), one point per scored frame.
    pub series: MapScoreSeries,
    /// The same, with cells carried to the true frame through the poses
    /// (registration drift removed).
    pub series_pose_corrected: MapScoreSeries,
    /// Score of the final map (truth).
    pub final_score: Option<MapScore>,
    /// Score of the final map, pose-corrected (truth).
    pub final_score_pose_corrected: Option<MapScore>,
    /// Why the map was not scored, when it was not.
    pub evaluation_note: Option<String>,
    /// Faults injected and what the learner did about them (a run with
    /// `--faults`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultOutcome>,
    /// Wall time of the parts (not serialized).
    #[serde(skip)]
    pub timing: Timing,
}

fn outcome_key(o: &FrameOutcome) -> &'static str {
    match o {
        FrameOutcome::Mapped => "mapped",
        FrameOutcome::Dropped {
            kind: FrameFetchErrorKind::Missing,
            ..
        } => "dropped (missing)",
        FrameOutcome::Dropped {
            kind: FrameFetchErrorKind::Invalid,
            ..
        } => "dropped (unreadable)",
        FrameOutcome::NoPose => "no pose estimate",
        FrameOutcome::NoValidRange => "no valid range",
        FrameOutcome::Invalid { .. } => "invalid arrays",
    }
}

/// Share of each true material among a true class image's ground pixels.
fn class_shares(image: &Array2<u8>) -> Vec<(String, f64)> {
    let mut counts: BTreeMap<u8, usize> = BTreeMap::new();
    for &c in image {
        if c != terra_truth::NO_CLASS_CODE {
            *counts.entry(c).or_default() += 1;
        }
    }
    let total: usize = counts.values().sum();
    counts
        .into_iter()
        .map(|(c, n)| {
            let name =
                TerrainClass::from_code(c).map_or_else(|| format!("code {c}"), |t| t.name().into());
            (name, n as f64 / total.max(1) as f64)
        })
        .collect()
}

fn map_counts(map: &TerrainMap) -> (usize, usize, usize) {
    let unknown = map.legend().unknown_code();
    let mut predicted = 0;
    let mut unknown_cells = 0;
    let mut touched = 0;
    for (_, c) in map.cells() {
        if let Some(p) = &c.prediction {
            predicted += 1;
            if p.fused.code == unknown {
                unknown_cells += 1;
            }
        }
        if c.is_touched() {
            touched += 1;
        }
    }
    (predicted, unknown_cells, touched)
}

/// The evaluation side of the loop. **Truth.**
struct Scorer<'a> {
    truth: &'a TruthSide,
    index: &'a TruthIndex,
    odometry: &'a [PoseSample],
    true_poses: Option<&'a [PoseSample]>,
}

impl Scorer<'_> {
    /// The true classes not driven over by `t` ([`novel_classes_at`]
    /// from the summarized truth).
    fn novel_classes_at(&self, t: Timestamp) -> Result<BTreeSet<TerrainClass>> {
        let touches = self.truth.first_touches.as_ref().ok_or(RunError::Missing {
            log: "truth".into(),
            what: FirstTouches::NEEDS,
        })?;
        let driven = touches.driven_until(t);
        Ok(self.index.classes().difference(&driven).copied().collect())
    }

    fn score(&self, map: &TerrainMap, t: Timestamp) -> Result<(MapScore, Option<MapScore>)> {
        let config = MapEvalConfig {
            novel_classes: self.novel_classes_at(t)?,
            ..MapEvalConfig::default()
        };
        let as_mapped = evaluate_map(map, self.index, Alignment::AsMapped, &config)?;
        let corrected = match self.true_poses {
            Some(truth) if !self.odometry.is_empty() && !truth.is_empty() => Some(evaluate_map(
                map,
                self.index,
                Alignment::PoseCorrected {
                    estimated: self.odometry,
                    truth,
                },
                &config,
            )?),
            _ => None,
        };
        Ok((as_mapped, corrected))
    }
}

/// Feed the learner every event of `prepared` in time order; call
/// `on_snapshot` at snapshot frames and once more for the final map;
/// score the map against truth every `options.eval_every` frames.
///
/// # Errors
/// [`RunError::Learn`] when the learner cannot be built for the log;
/// what `on_snapshot` returns; [`RunError::Config`] from the evaluation.
pub fn drive(
    mut prepared: Prepared,
    options: &RunOptions,
    on_snapshot: &mut dyn FnMut(&SnapshotView<'_>) -> Result<Vec<String>>,
) -> Result<DriveOutcome> {
    let config = LearnerConfig::traction()
        .with_seed(prepared.info.seed)
        .with_reclassify(options.reclassify)
        .with_range_every(options.range_every);
    let mut learner = Learner::new(config, &prepared.log.manifest)
        .map_err(|e| RunError::learn("building the 5.2 learner for this log", e))?;
    // Streams back in time order (a no-op on a log in order). The events
    // hold what the learner needs of the 26.7 Hz streams, the odometry
    // once (moved out of the log, merged with the labels and frames as the
    // learner reads them); of the log only the frame times are read from
    // here on. The rest goes now (half a kB per sample: 0.5 GB over 1 km).
    let events = learner
        .repaired_log_events(&mut prepared.log)
        .map_err(|e| RunError::learn("reading the proprioceptive events of the log", e))?;
    let stereo_times = {
        let empty = SensorLog::new(prepared.log.manifest.clone());
        let log = std::mem::replace(&mut prepared.log, empty);
        log.stereo_frames.unwrap_or_default()
    };
    // Without this the freed streams stay in the resident set to the end.
    crate::memory::release_freed_memory();
    let odometry: &[PoseSample] = events.odometry();
    let distance = OdometryDistance::new(odometry);
    let (used, used_times) = used_frames(&stereo_times, options.range_every);
    let frames_total = stereo_times.len();
    let frames_used = used.len();
    let moments: Vec<(f64, usize)> =
        moment_frames(&used_times, Timestamp::ZERO, &options.moments_s)
            .into_iter()
            .map(|(m, p)| (m, used[p]))
            .collect();

    // Truth side.
    let true_poses = prepared
        .truth
        .as_ref()
        .and_then(|t| t.ground.poses.as_deref());
    let true_distance = true_poses.map(OdometryDistance::new);
    let mut evaluation_note = match &prepared.truth {
        None => Some("the input has no truth: the map is not scored".to_string()),
        Some(t) => t.index_problem.clone(),
    };
    let scorer = prepared.truth.as_ref().and_then(|truth| {
        truth.index.as_ref().map(|index| Scorer {
            truth,
            index,
            odometry,
            true_poses,
        })
    });

    let bar = terra_report::progress::bar(
        frames_used as u64,
        "learning (stereo frames)",
        options.show_progress,
    );
    let eval_every = options.eval_every.max(1);
    let mut frames_by_outcome: BTreeMap<String, usize> = BTreeMap::new();
    let mut labels_by_class: BTreeMap<String, usize> = BTreeMap::new();
    let mut path: Vec<[f64; 2]> = Vec::new();
    let mut new_labels: Vec<(ProprioLabel, [f64; 2])> = Vec::new();
    let mut snapshots = Vec::new();
    let mut series = MapScoreSeries::default();
    let mut series_pc = MapScoreSeries::default();
    let mut last_time = Timestamp::ZERO;
    let mut timing = Timing {
        simulate_s: prepared.simulate_s,
        ..Timing::default()
    };
    for event in events.iter() {
        last_time = last_time.max(event.time());
        match &event {
            Event::Odometry(p) => {
                let [x, y, _] = p.pose.position_m;
                if x.is_finite() && y.is_finite() {
                    path.push([x, y]);
                }
            }
            Event::Proprio(ProprioOutcome::Label(l)) => {
                *labels_by_class.entry(l.class.name()).or_default() += 1;
                new_labels.push((*l, path.last().copied().unwrap_or([0.0, 0.0])));
            }
            _ => {}
        }
        let t0 = Instant::now();
        let mut timed = TimedFrames {
            inner: prepared.frames.as_mut(),
            wait_s: 0.0,
        };
        let report = learner.on_event(&event, &mut timed);
        timing.frame_wait_s += timed.wait_s;
        timing.learner_s += t0.elapsed().as_secs_f64() - timed.wait_s;
        let Some(report) = report else {
            continue;
        };
        timing.frames += 1;
        bar.inc(1);
        *frames_by_outcome
            .entry(outcome_key(&report.outcome).to_string())
            .or_default() += 1;
        let Event::StereoFrame { index: k, time } = event else {
            continue;
        };
        let is_snapshot = prepared.snapshots.contains(&k);
        let d = distance.at(time);
        let mut score = None;
        if let Some(s) = &scorer
            && (k % eval_every == 0 || is_snapshot)
        {
            let t0 = Instant::now();
            let scored = s.score(learner.map(), time);
            timing.scoring_s += t0.elapsed().as_secs_f64();
            match scored {
                Ok((a, pc)) => {
                    series.push(time.as_secs_f64(), d, a.clone());
                    if let Some(pc) = pc {
                        series_pc.push(time.as_secs_f64(), d, pc);
                    }
                    score = Some(a);
                }
                Err(e) => {
                    evaluation_note.get_or_insert_with(|| format!("scoring failed: {e}"));
                }
            }
        }
        if is_snapshot {
            let moment = moments
                .iter()
                .find(|(_, j)| *j == k)
                .and_then(|(m, _)| THESIS_MOMENTS.iter().copied().find(|t| t.time_s == *m));
            let view = SnapshotView {
                frame: k,
                time_s: time.as_secs_f64(),
                distance_m: d,
                moment,
                map: learner.map(),
                rover_path_m: &path,
                is_final: false,
                new_labels: &new_labels,
            };
            let t0 = Instant::now();
            let files = on_snapshot(&view)?;
            new_labels.clear();
            timing.snapshots_s += t0.elapsed().as_secs_f64();
            let (predicted_cells, unknown_cells, touched_cells) = map_counts(learner.map());
            let in_view = prepared
                .truth
                .as_ref()
                .and_then(|t| t.images.get(k))
                .map(|img| class_shares(&img))
                .unwrap_or_default();
            snapshots.push(SnapshotRecord {
                frame: k,
                time_s: time.as_secs_f64(),
                distance_m: d,
                true_distance_m: true_distance.as_ref().map(|t| t.at(time)),
                thesis: moment,
                map_cells: learner.map().len(),
                predicted_cells,
                unknown_cells,
                touched_cells,
                true_classes_in_view: in_view,
                files,
                score,
            });
        }
    }
    bar.finish_and_clear();
    timing.reclassify_s = learner.reclassify_wall_s();
    // End of the traverse: patches still under the wheel are committed.
    learner.flush_labels(last_time);
    let final_view = SnapshotView {
        frame: frames_total.saturating_sub(1),
        time_s: last_time.as_secs_f64(),
        distance_m: distance.total_m(),
        moment: None,
        map: learner.map(),
        rover_path_m: &path,
        is_final: true,
        new_labels: &new_labels,
    };
    let t0 = Instant::now();
    on_snapshot(&final_view)?;
    timing.snapshots_s += t0.elapsed().as_secs_f64();
    let (final_score, final_score_pose_corrected) = match &scorer {
        Some(s) => match s.score(learner.map(), last_time) {
            Ok((a, pc)) => (Some(a), pc),
            Err(e) => {
                evaluation_note.get_or_insert_with(|| format!("scoring failed: {e}"));
                (None, None)
            }
        },
        None => (None, None),
    };
    let legend = learner.map().legend().letters();
    let mut touched_by_class: BTreeMap<String, usize> = BTreeMap::new();
    for (_, c) in learner.map().cells() {
        if let Some(p) = &c.proprio {
            let letter = legend
                .get(usize::from(p.class_code))
                .map_or_else(|| format!("code {}", p.class_code), |l| l.to_string());
            *touched_by_class.entry(letter).or_default() += 1;
        }
    }
    Ok(DriveOutcome {
        frames_total,
        range_every: options.range_every,
        frames_used,
        frames_by_outcome,
        duration_s: last_time.as_secs_f64(),
        distance_m: distance.total_m(),
        true_distance_m: true_distance.as_ref().map(OdometryDistance::total_m),
        labels_by_class,
        touched_by_class,
        reclassify: options.reclassify,
        learner: learner.report().clone(),
        snapshots,
        series,
        series_pose_corrected: series_pc,
        final_score,
        final_score_pose_corrected,
        evaluation_note,
        faults: prepared.faults.map(|(spec, injected)| FaultOutcome {
            spec,
            injected,
            handled: FaultHandling::from_report(learner.report()),
        }),
        timing,
    })
}

/// `[forward, right]` path helper for callers drawing their own figures.
pub fn path_of(poses: &[PoseSample]) -> Vec<[f64; 2]> {
    poses
        .iter()
        .map(|p| [p.pose.position_m[0], p.pose.position_m[1]])
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect()
}

/// Name of a log folder for output paths.
pub fn log_name(dir: &Path) -> String {
    dir.file_name()
        .map_or_else(|| "log".to_string(), |n| n.to_string_lossy().into_owned())
}
