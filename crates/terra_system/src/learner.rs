//! The online self-supervised terrain learner (thesis Fig. 5-11; 5.1.2,
//! 5.2.2).
//!
//! A [`Learner`] is fed time-ordered events ([`crate::events::Event`]) —
//! poses, proprioceptive labels, stereo frames — and keeps a
//! [`TerrainMap`]. One stereo frame ([`Learner::on_stereo_frame`]) is, top
//! to bottom:
//!
//! 1. the pose estimate at frame time (latest odometry sample);
//! 2. `terra_vision::frame_appearances`: per-pixel color + texture, pixels
//!    to 20 cm patches, patch geometry → one `PatchAppearance` per patch;
//! 3. the first [`LearnerConfig::world_frames`] frames with range give the
//!    novelty detector's unlabeled "world" pixels (3.2.3: 2000 pixels from
//!    the first ten frames, a seeded uniform reservoir sample);
//! 4. if labels arrived since the last frame, retrain the visual
//!    classifiers from the training buffer (lazily: once per frame, not
//!    per label);
//! 5. classify every patch: the known-class classifier's naive-Bayes
//!    posterior `P(class | known)` and, with novelty on, the detector's
//!    `P(novel)`: `P(class) = P(class | known) P(known)`, `P(Unknown) =
//!    P(novel)` (eqs. 5-1, 5-2);
//! 6. update the map (topography, geometry, probabilities; conservative
//!    DP/W at 80 %, 5.2.2.5);
//! 7. store the appearances in the remote-training memory (5.1.2.4.2; one
//!    view per range bin, so a patch trains on how it looked near and far);
//! 8. with [`Reclassify::Memory`] (beyond the thesis; the 5.2 default), if
//!    the classifiers were retrained in step 4: re-classify the remembered
//!    view ([`AppearanceMemory::recall`], thinned to
//!    [`LearnerConfig::reclassify_pixels_per_patch`] pixels) of every
//!    mapped patch this frame did not see, so cells behind and beside the
//!    rover get today's knowledge instead of the verdict of the frame that
//!    last saw them (`TerrainMap::reclassify`; the frame's own view of a
//!    patch wins over a re-classified older one, whatever the order).
//!    [`Reclassify::LatestFrame`] is the thesis: a cell keeps the
//!    classification of the latest frame that saw it.
//!
//! A proprioceptive label ([`Learner::on_proprio`]) is mapped to the
//! patches under the right-front wheel during its interval by the pose
//! estimate, observed in `terra_map::PatchLabels` (5.1.2.2: a patch whose
//! segments disagree gives no training data), and — once the wheel has
//! left the patch — the patch's stored appearance is recalled and added to
//! the training buffer by footnote 27's rule.
//!
//! Before any label, every patch is *Unknown*. With one known class the
//! known-class stage is trivial (`P(class | known) = 1`).
//!
//! **Faults are reported, never fatal**: dropped frames, frames with no
//! valid range, frames or labels without a pose, odometry jumps (an
//! implausible pose step), proprioceptive gaps and `NoMatchingTerrain`,
//! labels for patches the cameras never saw, failed retrains — all land
//! in [`LearnerReport`]; duplicated and out-of-order timestamps are put
//! back in order or dropped by [`Learner::events_from_repaired_log`]
//! ([`crate::repair`], counted in [`LearnerReport::stream_repairs`]).
//!
//! **Invariant:** sensors only. Nothing here reads ground truth.

use std::collections::BTreeMap;

use ndarray::Array2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use terra_core::appearance::{FULL_DIM, PatchAppearance};
use terra_core::grid::PatchIndex;
use terra_core::{TerrainClass, TerrainPrediction, Timestamp, TractionClass};
use terra_learn::svm::SvmModel;
use terra_learn::visual::{
    ModeSet, NoveltyDetector, NoveltyParams, NoveltyScorer, VisualClassifier,
    VisualClassifierParams,
};
use terra_log::{CameraInfo, Manifest, PoseSample, StereoFrame};
use terra_map::{
    AppearanceMemory, ClassLegend, DpwBounds, FrameObservation, MemoryConfig, PatchLabels,
    PatchTopography, ProprioCell, Reclassification, TerrainMap, TrainingBuffer,
    TrainingBufferConfig,
};
use terra_vision::FrameOptions;

use crate::events::{Event, FrameFetchError, FrameFetchErrorKind, FrameSource, LogEvents};
use crate::proprio::{
    ProprioClass, ProprioError, ProprioLabel, ProprioLabeler, ProprioOutcome, TractionLabeler,
    VibrationLabeler,
};

/// Errors that stop the learner from being built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnerError {
    /// A configuration value is out of range.
    #[error("learner configuration: {0}")]
    Config(String),
    /// The log's manifest has no usable stereo camera.
    #[error("stereo camera: {0}")]
    Camera(#[from] crate::frames::FrameError),
    /// The map or memory refused the configuration.
    #[error("terrain map: {0}")]
    Map(#[from] terra_map::MapError),
    /// The proprioceptive labeler cannot run on the log.
    #[error("proprioceptive labels: {0}")]
    Proprio(#[from] ProprioError),
}

/// `Result` with [`LearnerError`].
pub type Result<T, E = LearnerError> = std::result::Result<T, E>;

/// Which instantiation of the learner (5.1 or 5.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LearnerKind {
    /// 5.1: vibration-supervised, known material classes, no novelty stage,
    /// most probable class in the map.
    VibrationSupervised,
    /// 5.2: traction classes A-E from the BAS lower bound, two-stage
    /// classifier with novelty, conservative DP/W.
    Traction,
}

/// What the map shows of patches out of view after a retrain (step 8 of
/// the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reclassify {
    /// The thesis: a cell keeps the classification of the latest frame
    /// that saw it.
    LatestFrame,
    /// After every retrain, the remembered view of every mapped patch is
    /// classified again with the new classifiers.
    Memory,
}

impl Reclassify {
    /// `latest_frame` or `memory`.
    pub fn name(self) -> &'static str {
        match self {
            Reclassify::LatestFrame => "latest_frame",
            Reclassify::Memory => "memory",
        }
    }
}

/// Everything the learner is configured with (hyperparameters only).
#[derive(Debug, Clone)]
pub struct LearnerConfig {
    /// 5.1 or 5.2.
    pub kind: LearnerKind,
    /// The proprioceptive labeler (used by [`Learner::events_from_log`]).
    pub labeler: ProprioLabeler,
    /// The known classes, in map-legend order.
    pub classes: Vec<ProprioClass>,
    /// Use the novelty detector (5.2: yes; 5.1: no, 5.1.2.3).
    pub use_novelty: bool,
    /// Known-class visual classifier (3.1.2.2).
    pub visual: VisualClassifierParams,
    /// Novelty detector (3.2.2.2).
    pub novelty: NoveltyParams,
    /// Training buffer (footnote 27).
    pub buffer: TrainingBufferConfig,
    /// Remote-training memory.
    pub memory: MemoryConfig,
    /// Per-frame vision options (range limit, pixel cap per patch).
    pub frame: FrameOptions,
    /// Frames with range whose pixels make the novelty detector's world
    /// data (3.2.3: the first ten).
    pub world_frames: usize,
    /// World pixels kept (3.2.3: 2000).
    pub world_pixels: usize,
    /// Confidence of the conservative DP/W (5.2.2.5: 0.8).
    pub confidence: f64,
    /// A pose step longer than `jump_tolerance_m + max_speed_m_per_s * dt`
    /// is an odometry jump.
    pub max_speed_m_per_s: f64,
    /// See [`LearnerConfig::max_speed_m_per_s`], m.
    pub jump_tolerance_m: f64,
    /// A heading step larger than `jump_tolerance_rad + max_yaw_rate_rad_per_s * dt`
    /// is an odometry jump too.
    pub max_yaw_rate_rad_per_s: f64,
    /// See [`LearnerConfig::max_yaw_rate_rad_per_s`], rad.
    pub jump_tolerance_rad: f64,
    /// A frame or label whose newest pose is older than this has no pose, s.
    pub max_pose_age_s: f64,
    /// A pending labelled patch is committed to training once no label has
    /// touched it for this long, s.
    pub settle_s: f64,
    /// Poses older than this before the newest are forgotten, s.
    pub pose_history_s: f64,
    /// Reorder window of [`Learner::events_from_repaired_log`], s: a
    /// sample stamped up to this long before the newest one already
    /// received is put back in time order, an older one is dropped as
    /// late, a repeated timestamp is dropped as a duplicate
    /// ([`crate::repair`]).
    pub reorder_window_s: f64,
    /// Re-classify remembered views after a retrain (5.2 default:
    /// [`Reclassify::Memory`]; 5.1 and the thesis: [`Reclassify::LatestFrame`]).
    pub reclassify: Reclassify,
    /// Pixels (an even, deterministic subsample) of a remembered view
    /// classified again by [`Reclassify::Memory`]: the known-class
    /// posterior is a mean over pixels, so a subsample estimates it, and
    /// the cost stays a fraction of a frame's.
    pub reclassify_pixels_per_patch: usize,
    /// Retrain the visual classifiers once, since their last training, the
    /// feature sets of some class have changed (added or discarded) by at
    /// least this share of the sets that class had then, or a class is new.
    /// Footnote 27 lets a full class (400 sets) take only `400 / patches`
    /// sets of a new patch, so late in a long traverse one label changes
    /// a per cent or two of a class; retraining every SVM for that would
    /// dominate the run. 0: retrain on every change. The thesis trained
    /// offline and does not say; 0.1 leaves the first dozens of labels of a
    /// class, each a large change, retraining as they arrive.
    pub retrain_min_change: f64,
    /// Patches farther than this from the rover (by its own pose
    /// estimate), m, leave the remote-training memory: their map cells keep
    /// their last verdict, and neither memory nor re-classification grows
    /// with the distance driven. Far beyond the stereo range (8 m) and the
    /// wheel's reach, so a patch is still remembered when the wheel that
    /// saw it coming touches it. `f64::INFINITY`: never.
    pub memory_radius_m: f64,
    /// The learner uses the stereo pairs whose frame index is a multiple of
    /// this (1: every pair). The thesis computed range for every fifth pair
    /// of its 1.5 s stereo stream (5.1.3.3, footnote 29, for the 5.1 experiments: to cut the
    /// computation, and the repeated training and testing on one patch seen
    /// from nearly the same place), so its learner saw a pair every 7.5 s,
    /// 22.5 cm of travel at 3 cm/s. The others are never fetched.
    pub range_every: usize,
    /// Seed of every random choice (world sample, buffer, classifiers).
    pub seed: u64,
}

/// Whether a learner using one stereo pair in `range_every`
/// ([`LearnerConfig::range_every`]) uses frame `index`: the multiples of
/// `range_every` (0 counts as 1). The one rule for everything that plans
/// around the learner (rendering ahead, fault counts, map-image moments).
pub fn frame_is_used(index: usize, range_every: usize) -> bool {
    index.is_multiple_of(range_every.max(1))
}

impl LearnerConfig {
    /// Settings shared by both instantiations.
    fn base(kind: LearnerKind, labeler: ProprioLabeler, classes: Vec<ProprioClass>) -> Self {
        LearnerConfig {
            kind,
            labeler,
            classes,
            use_novelty: kind == LearnerKind::Traction,
            visual: VisualClassifierParams::thesis(),
            novelty: NoveltyParams::thesis(),
            buffer: TrainingBufferConfig::default(),
            memory: MemoryConfig::default(),
            frame: FrameOptions {
                max_pixels_per_patch: None,
                // App. A: 20 cm cells are resolvable to about 8 m.
                max_range_m: Some(8.0),
                seed: 0,
            },
            world_frames: 10,
            world_pixels: 2000,
            confidence: terra_map::THESIS_CONFIDENCE,
            max_speed_m_per_s: 0.5,
            jump_tolerance_m: 0.05,
            max_yaw_rate_rad_per_s: 0.5,
            jump_tolerance_rad: 0.1,
            max_pose_age_s: 1.0,
            settle_s: 3.0,
            pose_history_s: 120.0,
            reorder_window_s: crate::repair::DEFAULT_REORDER_WINDOW_S,
            reclassify: match kind {
                LearnerKind::Traction => Reclassify::Memory,
                LearnerKind::VibrationSupervised => Reclassify::LatestFrame,
            },
            reclassify_pixels_per_patch: 64,
            retrain_min_change: 0.1,
            memory_radius_m: 30.0,
            range_every: 1,
            seed: 0,
        }
    }

    /// The same configuration using every `range_every`-th stereo pair
    /// ([`LearnerConfig::range_every`]).
    pub fn with_range_every(mut self, range_every: usize) -> Self {
        self.range_every = range_every;
        self
    }

    /// Whether the learner uses stereo frame `index`
    /// ([`LearnerConfig::range_every`]).
    pub fn uses_frame(&self, index: usize) -> bool {
        frame_is_used(index, self.range_every)
    }

    /// The same configuration with `reclassify`.
    pub fn with_reclassify(mut self, reclassify: Reclassify) -> Self {
        self.reclassify = reclassify;
        self
    }

    /// The 5.1 learner: labels from an a-priori trained vibration SVM over
    /// `classes`, no novelty stage.
    ///
    /// # Errors
    /// [`LearnerError::Proprio`] when the model has no probability model
    /// or does not know a class.
    pub fn vibration_supervised(model: SvmModel, classes: Vec<TerrainClass>) -> Result<Self> {
        let known = classes.iter().map(|&c| ProprioClass::Material(c)).collect();
        let labeler = VibrationLabeler::new(model, classes)?;
        Ok(Self::base(
            LearnerKind::VibrationSupervised,
            ProprioLabeler::Vibration(Box::new(labeler)),
            known,
        ))
    }

    /// The 5.2 learner: traction classes A-E from the BAS lower bound at the
    /// 67 % Incremental Slip stage, two-stage classifier with novelty,
    /// conservative DP/W at 80 %.
    pub fn traction() -> Self {
        Self::base(
            LearnerKind::Traction,
            ProprioLabeler::Traction(TractionLabeler::default()),
            TractionClass::ALL
                .iter()
                .map(|&c| ProprioClass::Traction(c))
                .collect(),
        )
    }

    /// The same configuration with every seed derived from `seed`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self.visual.seed = seed;
        self.novelty.seed = seed.wrapping_add(1);
        self.buffer.seed = seed.wrapping_add(2);
        self.frame.seed = seed.wrapping_add(3);
        self
    }

    fn check(&self) -> Result<()> {
        let bad = |m: String| Err(LearnerError::Config(m));
        if self.classes.is_empty() {
            return bad("no known classes".into());
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad(format!("confidence {} must be in (0, 1)", self.confidence));
        }
        for (name, v) in [
            ("max_speed_m_per_s", self.max_speed_m_per_s),
            ("jump_tolerance_m", self.jump_tolerance_m),
            ("max_yaw_rate_rad_per_s", self.max_yaw_rate_rad_per_s),
            ("jump_tolerance_rad", self.jump_tolerance_rad),
            ("max_pose_age_s", self.max_pose_age_s),
            ("settle_s", self.settle_s),
            ("pose_history_s", self.pose_history_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} = {v} must be finite and positive"));
            }
        }
        let non_negative = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(format!("{name} = {v} must be finite and not negative"))
            }
        };
        non_negative("reorder_window_s", self.reorder_window_s)?;
        if self.range_every == 0 {
            return bad("range_every must be at least 1 (1: every stereo pair)".into());
        }
        non_negative("retrain_min_change", self.retrain_min_change)?;
        if self.reclassify_pixels_per_patch == 0 {
            return bad("reclassify_pixels_per_patch must be at least 1".into());
        }
        if self.use_novelty && self.world_pixels < terra_learn::visual::MIN_NOVELTY_ROWS {
            return bad(format!(
                "world_pixels = {} is below the novelty detector's minimum {}",
                self.world_pixels,
                terra_learn::visual::MIN_NOVELTY_ROWS
            ));
        }
        self.frame
            .validate()
            .map_err(|e| LearnerError::Config(e.to_string()))?;
        Ok(())
    }

    fn legend(&self) -> Result<ClassLegend> {
        match self.kind {
            LearnerKind::Traction => Ok(ClassLegend::traction(self.confidence)?),
            LearnerKind::VibrationSupervised => {
                let names: Vec<String> = self.classes.iter().map(|c| c.name()).collect();
                let letters = class_letters(&names);
                let pairs: Vec<(&str, char)> = names
                    .iter()
                    .map(String::as_str)
                    .zip(letters.iter().copied())
                    .collect();
                Ok(ClassLegend::named(&pairs)?)
            }
        }
    }
}

/// One distinct plan-view letter per class name: the first letter of a
/// word not taken yet (and not `U`, reserved for *Unknown*), else a digit.
fn class_letters(names: &[String]) -> Vec<char> {
    let mut taken: Vec<char> = vec!['U'];
    names
        .iter()
        .map(|n| {
            let candidates = n
                .split('_')
                .filter_map(|w| w.chars().next())
                .chain(n.chars())
                .map(|c| c.to_ascii_uppercase())
                .filter(char::is_ascii_alphabetic);
            let letter = candidates
                .chain('0'..='9')
                .find(|c| !taken.contains(c))
                .unwrap_or('?');
            taken.push(letter);
            letter
        })
        .collect()
}

/// An implausible step of the pose estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdometryJump {
    /// Time of the pose after the step, s.
    pub time_s: f64,
    /// Horizontal length of the step, m.
    pub step_m: f64,
    /// Heading change of the step (wrapped to [-pi, pi]), rad.
    pub yaw_step_rad: f64,
    /// Time since the previous pose, s.
    pub dt_s: f64,
}

/// What happened to one stereo frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum FrameOutcome {
    /// Classified and mapped.
    Mapped,
    /// The frame's pixels could not be fetched (dropped or unreadable).
    Dropped {
        /// Missing or invalid.
        kind: FrameFetchErrorKind,
        /// The message, naming the file.
        message: String,
    },
    /// No pose estimate at frame time.
    NoPose,
    /// No pixel of the frame has valid range: nothing to map.
    NoValidRange,
    /// The frame's arrays do not fit the camera model, or vision refused them.
    Invalid {
        /// What was wrong.
        message: String,
    },
}

/// Per-frame summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameReport {
    /// Frame time, s.
    pub time_s: f64,
    /// What happened.
    pub outcome: FrameOutcome,
    /// Patches seen in the frame.
    pub patches: usize,
    /// Pixels with valid range.
    pub valid_pixels: usize,
    /// Patches whose most probable entry is *Unknown* (or with no guarantee).
    pub unknown_patches: usize,
    /// Whether the classifiers were retrained before this frame.
    pub retrained: bool,
    /// Known classes the known-class classifier had for this frame.
    pub known_classes: usize,
    /// Whether a novelty detector was used.
    pub has_novelty_detector: bool,
    /// Map cells after the update.
    pub map_cells: usize,
    /// Observations the map rejected (with reasons in the learner report).
    pub map_rejected: usize,
}

impl FrameReport {
    fn skipped(time: Timestamp, outcome: FrameOutcome) -> Self {
        FrameReport {
            time_s: time.as_secs_f64(),
            outcome,
            patches: 0,
            valid_pixels: 0,
            unknown_patches: 0,
            retrained: false,
            known_classes: 0,
            has_novelty_detector: false,
            map_cells: 0,
            map_rejected: 0,
        }
    }
}

/// Most detail notes kept in [`LearnerReport::notes`] (counts are exact).
pub const MAX_NOTES: usize = 200;

/// Counts (and reasons) of everything the learner did and skipped.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnerReport {
    /// Stereo frames offered.
    pub frames_offered: usize,
    /// Frames classified and mapped.
    pub frames_mapped: usize,
    /// Frames whose files were missing.
    pub frames_dropped: usize,
    /// Frames whose files or arrays were unusable.
    pub frames_invalid: usize,
    /// Frames with no valid range.
    pub frames_without_range: usize,
    /// Frames with no pose estimate.
    pub frames_without_pose: usize,
    /// Odometry samples accepted.
    pub poses: usize,
    /// Odometry samples rejected (non-finite, or earlier than the last).
    pub poses_rejected: usize,
    /// Implausible pose steps (the pose is kept: it is the rover's belief).
    pub odometry_jumps: Vec<OdometryJump>,
    /// Proprioceptive labels received.
    pub labels: usize,
    /// Segments or cycles without a label, by reason
    /// (`terra_system::proprio::SkipReason::key`).
    pub proprio_skipped: BTreeMap<String, usize>,
    /// Labels with no pose estimate over their interval.
    pub labels_without_pose: usize,
    /// Labels whose interval spans an odometry jump (patch unreliable).
    pub labels_across_jump: usize,
    /// Patches with an agreed label committed to training.
    pub patches_labelled: usize,
    /// Patches labelled again after their first commit (the wheel came
    /// back): the map's wheel label is updated, the buffer is not.
    pub patches_relabelled: usize,
    /// Patches whose segments disagreed (no training data, 5.1.2.2).
    pub patches_disagreed: usize,
    /// Labelled patches the cameras never saw (nothing to recall).
    pub labels_for_unseen_patches: usize,
    /// Labelled patches none of whose recalled views has geometry (no
    /// 17-element rows).
    pub labels_without_geometry: usize,
    /// Feature sets added to the training buffer.
    pub training_sets_added: usize,
    /// Retrains of the visual classifiers.
    pub retrains: usize,
    /// Frames at which the training data had changed, but by less than
    /// [`LearnerConfig::retrain_min_change`], so the classifiers were kept.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub retrains_deferred: usize,
    /// Retrains that failed (the previous classifiers stay in use).
    pub retrain_failures: usize,
    /// Retrains whose known-class classifier had to leave out geometry
    /// (too few distinct patch geometries per class).
    pub retrains_without_geometry: usize,
    /// Map observations rejected.
    pub map_rejected: usize,
    /// Appearances the memory rejected (non-finite).
    pub memory_rejected: usize,
    /// World pixels collected for the novelty detector.
    pub world_pixels: usize,
    /// Passes of [`Reclassify::Memory`] (one per retrain).
    #[serde(default)]
    pub reclassify_passes: usize,
    /// Remembered views re-classified into the map over all passes.
    #[serde(default)]
    pub patches_reclassified: usize,
    /// Patches forgotten by the memory because the rover left them more
    /// than [`LearnerConfig::memory_radius_m`] behind (omitted when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub patches_retired: usize,
    /// Streams whose samples arrived out of time order or with repeated
    /// timestamps, and what [`Learner::events_from_repaired_log`] did
    /// about it (streams in order are not listed).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub stream_repairs: BTreeMap<String, crate::repair::StreamRepair>,
    /// The first [`MAX_NOTES`] details, `"t=12.3 s: ..."`.
    pub notes: Vec<String>,
}

impl LearnerReport {
    fn note(&mut self, time: Timestamp, message: impl std::fmt::Display) {
        if self.notes.len() < MAX_NOTES {
            self.notes
                .push(format!("t={:.2} s: {message}", time.as_secs_f64()));
        }
    }
}

/// The known-class stage as trained now.
#[derive(Debug, Clone)]
enum KnownStage {
    /// No label yet: every patch is Unknown.
    Untrained,
    /// One class: `P(class | known) = 1`.
    Single(i32),
    /// The SVM classifier.
    Svm(Box<VisualClassifier>),
}

/// A labelled patch waiting for the wheel to leave it.
#[derive(Debug, Clone, Copy)]
struct Pending {
    last_touch: Timestamp,
    dpw_bounds: Option<(f64, f64)>,
}

/// The online learner (see the module docs).
#[derive(Debug)]
pub struct Learner {
    config: LearnerConfig,
    camera: CameraInfo,
    wheel_in_rover_m: [f64; 3],
    legend: ClassLegend,
    /// Visual label of each legend class, in legend order.
    class_labels: Vec<i32>,
    poses: Vec<PoseSample>,
    jump_times: Vec<Timestamp>,
    patch_labels: PatchLabels<i32>,
    pending: BTreeMap<PatchIndex, Pending>,
    committed: std::collections::BTreeSet<PatchIndex>,
    memory: AppearanceMemory,
    buffer: TrainingBuffer<i32>,
    trained_revision: Option<u64>,
    /// Feature sets per class now, and when the classifiers were last
    /// trained; sets added or discarded per class since then
    /// ([`LearnerConfig::retrain_min_change`]).
    class_sets: BTreeMap<i32, usize>,
    trained_class_sets: BTreeMap<i32, usize>,
    changed_since_training: BTreeMap<i32, usize>,
    known: KnownStage,
    novelty: Option<NoveltyDetector>,
    world: Vec<[f64; FULL_DIM]>,
    world_seen: usize,
    world_frames_seen: usize,
    world_rng: ChaCha8Rng,
    map: TerrainMap,
    report: LearnerReport,
    /// Wall time of re-classification passes, s (not in the report, whose
    /// bytes must not depend on the machine).
    reclassify_wall_s: f64,
}

impl Learner {
    /// A learner for the log (or rover) described by `manifest`: its stereo
    /// camera model and right-front wheel position.
    ///
    /// # Errors
    /// [`LearnerError::Config`] for bad settings, [`LearnerError::Camera`]
    /// when the manifest has no usable stereo camera.
    pub fn new(config: LearnerConfig, manifest: &Manifest) -> Result<Self> {
        config.check()?;
        let camera = crate::frames::stereo_camera_info(manifest)?.clone();
        crate::frames::camera_model(&camera)?;
        // Without the rover's geometry in the manifest: TORTOISE's (Table A-1).
        let wheel_in_rover_m = crate::proprio::right_front_wheel_in_rover_m(manifest)
            .or_else(|| {
                terra_log::RoverGeometry::tortoise().wheel_in_rover_m(terra_log::RIGHT_FRONT)
            })
            .unwrap_or_default();
        let legend = config.legend()?;
        let class_labels = config.classes.iter().map(|c| c.label()).collect();
        let memory = AppearanceMemory::new(config.memory)?;
        let buffer = TrainingBuffer::new(config.buffer)?;
        let map = TerrainMap::new(legend.clone());
        let world_rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x05ee_d0f3_011d);
        Ok(Learner {
            camera,
            wheel_in_rover_m,
            legend,
            class_labels,
            poses: Vec::new(),
            jump_times: Vec::new(),
            patch_labels: PatchLabels::new(),
            pending: BTreeMap::new(),
            committed: std::collections::BTreeSet::new(),
            memory,
            buffer,
            trained_revision: None,
            class_sets: BTreeMap::new(),
            trained_class_sets: BTreeMap::new(),
            changed_since_training: BTreeMap::new(),
            known: KnownStage::Untrained,
            novelty: None,
            world: Vec::new(),
            world_seen: 0,
            world_frames_seen: 0,
            world_rng,
            map,
            report: LearnerReport::default(),
            reclassify_wall_s: 0.0,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LearnerConfig {
        &self.config
    }

    /// The terrain property map so far.
    pub fn map(&self) -> &TerrainMap {
        &self.map
    }

    /// Counts and reasons of everything done and skipped so far.
    pub fn report(&self) -> &LearnerReport {
        &self.report
    }

    /// Wall time spent re-classifying remembered views so far, s
    /// ([`Reclassify::Memory`]).
    pub fn reclassify_wall_s(&self) -> f64 {
        self.reclassify_wall_s
    }

    /// The remote-training memory.
    pub fn memory(&self) -> &AppearanceMemory {
        &self.memory
    }

    /// The training buffer.
    pub fn training_buffer(&self) -> &TrainingBuffer<i32> {
        &self.buffer
    }

    /// The latest pose estimate.
    pub fn pose(&self) -> Option<&PoseSample> {
        self.poses.last()
    }

    /// The events of `log` under this learner's proprioceptive labeler.
    ///
    /// # Errors
    /// [`LearnerError::Proprio`] when the labeler cannot run on the log.
    pub fn events_from_log(&self, log: &terra_log::SensorLog) -> Result<Vec<Event>> {
        let frames = log.stereo_frames.iter().flatten().copied().enumerate();
        Ok(crate::events::events_with_frames(
            log,
            Some(&self.config.labeler),
            frames.filter(|&(k, _)| self.config.uses_frame(k)),
        )?)
    }

    /// The events of `log` after putting its streams back in time order
    /// ([`crate::repair::repair_log`] with
    /// [`LearnerConfig::reorder_window_s`]: late samples within the window
    /// re-sorted, later ones and repeated timestamps dropped). `log`'s
    /// odometry, torque and sinkage are repaired in place; what was done
    /// is in [`LearnerReport::stream_repairs`] and the notes. A log in
    /// order gives the same events as [`Learner::events_from_log`].
    ///
    /// # Errors
    /// [`LearnerError::Proprio`] when the labeler cannot run on the log.
    pub fn events_from_repaired_log(
        &mut self,
        log: &mut terra_log::SensorLog,
    ) -> Result<Vec<Event>> {
        let frames = self.repair_for_replay(log);
        Ok(crate::events::events_with_frames(
            log,
            Some(&self.config.labeler),
            frames,
        )?)
    }

    /// [`Learner::events_from_repaired_log`] with the odometry moved out of
    /// `log` into the result instead of copied into one [`Event`] per
    /// sample ([`LogEvents`]): the same events, in the same order, in about
    /// a third of the memory. `log.odometry` is `None` afterwards.
    ///
    /// # Errors
    /// [`LearnerError::Proprio`] when the labeler cannot run on the log.
    pub fn repaired_log_events(&mut self, log: &mut terra_log::SensorLog) -> Result<LogEvents> {
        let frames = self.repair_for_replay(log);
        let others = crate::events::events_but_odometry(log, Some(&self.config.labeler), frames)?;
        let odometry = log.odometry.take().unwrap_or_default();
        // Repair leaves the odometry strictly increasing, so this cannot
        // fail; if it did, the error says why.
        LogEvents::new(odometry, others).map_err(LearnerError::Config)
    }

    /// Puts `log`'s streams back in time order ([`crate::repair::repair_log`]),
    /// notes what was done, and returns the stereo frames to replay.
    fn repair_for_replay(&mut self, log: &mut terra_log::SensorLog) -> Vec<(usize, Timestamp)> {
        let repair = crate::repair::repair_log(log, self.config.reorder_window_s);
        for (name, r) in &repair.streams {
            if !r.changed() {
                continue;
            }
            self.report.note(
                Timestamp::ZERO,
                format!(
                    "{name}: {} samples put back in time order, {} dropped as duplicates, {} dropped as later than the {} s reorder window",
                    r.reordered, r.duplicates_dropped, r.late_dropped, self.config.reorder_window_s
                ),
            );
            self.report.stream_repairs.insert(name.clone(), *r);
        }
        repair
            .stereo_frames
            .into_iter()
            .filter(|&(k, _)| self.config.uses_frame(k))
            .collect()
    }

    /// Feed one event; stereo frames fetch their pixels from `frames`.
    /// Returns the frame report for frame events.
    pub fn on_event(&mut self, event: &Event, frames: &mut dyn FrameSource) -> Option<FrameReport> {
        match event {
            Event::Odometry(p) => {
                self.on_odometry(*p);
                None
            }
            Event::Proprio(o) => {
                self.on_proprio(o);
                None
            }
            Event::StereoFrame { index, time } => Some(match frames.frame(*index) {
                Ok(f) => self.on_stereo_frame(*time, &f),
                Err(e) => self.on_dropped_frame(*time, &e),
            }),
        }
    }

    /// A new pose estimate. A non-finite or out-of-order sample is
    /// rejected; an implausible step is accepted and reported as a jump.
    pub fn on_odometry(&mut self, sample: PoseSample) {
        let p = &sample.pose;
        let finite = p.position_m.iter().all(|v| v.is_finite())
            && p.roll_rad.is_finite()
            && p.pitch_rad.is_finite()
            && p.yaw_rad.is_finite();
        if !finite {
            self.report.poses_rejected += 1;
            self.report
                .note(sample.t, "non-finite odometry pose rejected");
            return;
        }
        if let Some(last) = self.poses.last() {
            if sample.t < last.t {
                self.report.poses_rejected += 1;
                self.report.note(
                    sample.t,
                    "odometry sample earlier than the previous one rejected",
                );
                return;
            }
            let dt_s = terra_log::seconds_between(last.t, sample.t);
            let dx = sample.pose.position_m[0] - last.pose.position_m[0];
            let dy = sample.pose.position_m[1] - last.pose.position_m[1];
            let step_m = dx.hypot(dy);
            let yaw_step_rad = wrap_angle_rad(sample.pose.yaw_rad - last.pose.yaw_rad);
            let c = &self.config;
            let is_jump = step_m > c.jump_tolerance_m + c.max_speed_m_per_s * dt_s
                || yaw_step_rad.abs() > c.jump_tolerance_rad + c.max_yaw_rate_rad_per_s * dt_s;
            if is_jump {
                let jump = OdometryJump {
                    time_s: sample.t.as_secs_f64(),
                    step_m,
                    yaw_step_rad,
                    dt_s,
                };
                self.report.note(
                    sample.t,
                    format!(
                        "odometry jump of {step_m:.3} m and {yaw_step_rad:.3} rad in {dt_s:.3} s \
                         (implausible step)"
                    ),
                );
                self.report.odometry_jumps.push(jump);
                self.jump_times.push(sample.t);
            }
        }
        self.poses.push(sample);
        self.report.poses += 1;
        // Forget old poses (amortized: only when the history doubles).
        let horizon = sample.t.as_secs_f64() - self.config.pose_history_s;
        if self.poses.len() > 1024 && self.poses[self.poses.len() / 2].t.as_secs_f64() < horizon {
            let keep_from = self.poses.partition_point(|s| s.t.as_secs_f64() < horizon);
            self.poses.drain(..keep_from);
        }
    }

    /// The pose estimate at `time`: the latest sample at or before it, if
    /// not older than [`LearnerConfig::max_pose_age_s`].
    fn pose_at(&self, time: Timestamp) -> Option<&PoseSample> {
        let k = self.poses.partition_point(|s| s.t <= time);
        let s = self.poses.get(k.checked_sub(1)?)?;
        (terra_log::seconds_between(s.t, time) <= self.config.max_pose_age_s).then_some(s)
    }

    /// The patches under the right-front wheel during `[start, end)` by
    /// the pose estimate ([`crate::proprio::patches_under`]); a label
    /// shorter than the pose interval takes the pose at its end. `None`
    /// without a pose.
    fn wheel_patches(&self, start: Timestamp, end: Timestamp) -> Option<Vec<PatchIndex>> {
        let patches = crate::proprio::patches_under(&self.poses, self.wheel_in_rover_m, start, end);
        if !patches.is_empty() {
            return Some(patches);
        }
        let s = self.pose_at(end)?;
        let p = s.pose.point_in_world(self.wheel_in_rover_m);
        Some(vec![PatchIndex::from_position_m(p[0], p[1])])
    }

    /// A proprioceptive outcome: a label, or a segment/cycle without one.
    pub fn on_proprio(&mut self, outcome: &ProprioOutcome) {
        match outcome {
            ProprioOutcome::Skipped(s) => {
                *self
                    .report
                    .proprio_skipped
                    .entry(s.reason.key().to_owned())
                    .or_default() += 1;
                self.report
                    .note(s.end, format!("no proprioceptive label: {:?}", s.reason));
            }
            ProprioOutcome::Label(l) => self.on_label(l),
        }
    }

    /// A proprioceptive label (see the module docs).
    pub fn on_label(&mut self, label: &ProprioLabel) {
        self.report.labels += 1;
        let Some(class_index) = self.config.classes.iter().position(|c| *c == label.class) else {
            *self
                .report
                .proprio_skipped
                .entry("class_not_configured".to_owned())
                .or_default() += 1;
            self.report.note(
                label.end,
                format!("label {} is not a configured class", label.class.name()),
            );
            return;
        };
        let visual_label = self.class_labels[class_index];
        if self
            .jump_times
            .iter()
            .any(|&t| t >= label.start && t <= label.end)
        {
            self.report.labels_across_jump += 1;
            self.report.note(
                label.end,
                "label skipped: its interval spans an odometry jump",
            );
            return;
        }
        let Some(patches) = self.wheel_patches(label.start, label.end) else {
            self.report.labels_without_pose += 1;
            self.report.note(
                label.end,
                "label skipped: no pose estimate over its interval",
            );
            return;
        };
        // The wheel has left the pending patches this label does not touch.
        let left: Vec<PatchIndex> = self
            .pending
            .iter()
            .filter(|(p, pend)| !patches.contains(p) && pend.last_touch < label.start)
            .map(|(p, _)| *p)
            .collect();
        for p in left {
            self.commit_patch(p, label.end);
        }
        self.patch_labels
            .observe_segment(patches.iter().copied(), visual_label);
        for p in patches {
            let e = self.pending.entry(p).or_insert(Pending {
                last_touch: label.end,
                dpw_bounds: None,
            });
            e.last_touch = label.end;
            if label.dpw_bounds.is_some() {
                e.dpw_bounds = label.dpw_bounds;
            }
        }
    }

    /// Commit pending patches no label touched for `settle_s` before `now`.
    fn commit_settled(&mut self, now: Timestamp) {
        let settled: Vec<PatchIndex> = self
            .pending
            .iter()
            .filter(|(_, pend)| {
                terra_log::seconds_between(pend.last_touch, now) >= self.config.settle_s
            })
            .map(|(p, _)| *p)
            .collect();
        for p in settled {
            self.commit_patch(p, now);
        }
    }

    /// Every pending patch is committed now (end of a traverse).
    pub fn flush_labels(&mut self, now: Timestamp) {
        let all: Vec<PatchIndex> = self.pending.keys().copied().collect();
        for p in all {
            self.commit_patch(p, now);
        }
    }

    /// The wheel has left `patch`: record its agreed label in the map and
    /// send its recalled appearance to the training buffer.
    fn commit_patch(&mut self, patch: PatchIndex, now: Timestamp) {
        let Some(pend) = self.pending.remove(&patch) else {
            return;
        };
        let Some(label) = self.patch_labels.label(patch) else {
            self.report.patches_disagreed += 1;
            self.report.note(
                now,
                format!("patch {patch:?}: proprioceptive segments disagree, no training data"),
            );
            return;
        };
        let Some(class_index) = self.class_labels.iter().position(|&l| l == label) else {
            return;
        };
        let is_first_commit = self.committed.insert(patch);
        if is_first_commit {
            self.report.patches_labelled += 1;
        } else {
            self.report.patches_relabelled += 1;
        }
        let proprio = ProprioCell {
            // Invariant: fewer than 255 classes (ClassLegend checks).
            class_code: class_index as u8,
            dpw_bounds: pend
                .dpw_bounds
                .map(|(lower, upper)| DpwBounds { lower, upper }),
            time: pend.last_touch,
        };
        if let Err(e) = self.map.set_proprio(patch, proprio) {
            self.report.map_rejected += 1;
            self.report
                .note(now, format!("map refused the wheel's label: {e}"));
        }
        if !is_first_commit {
            // Its appearance is in the buffer already: adding it again
            // would count one patch twice (footnote 27 spreads the sets
            // over patches).
            return;
        }
        // Every stored view (one per range bin, 5.1.2.4.2): the classifiers
        // are tested on patches at all ranges, so they train on all ranges.
        let views = self.memory.recall_all(patch);
        if views.is_empty() {
            self.report.labels_for_unseen_patches += 1;
            self.report.note(
                now,
                format!(
                    "patch {patch:?} labelled but never seen by the cameras: nothing to train on"
                ),
            );
            return;
        }
        // One patch, one footnote-27 addition: the sensed feature sets are
        // the rows of all its views.
        let rows: Vec<[f64; FULL_DIM]> = views
            .iter()
            .filter_map(|v| v.feature_rows())
            .flatten()
            .collect();
        if rows.is_empty() {
            self.report.labels_without_geometry += 1;
        }
        match self.buffer.add_patch(label, patch, &rows) {
            Ok(r) => {
                self.report.training_sets_added += r.added;
                self.class_sets.insert(label, r.class_count);
                *self.changed_since_training.entry(label).or_default() += r.added + r.discarded;
            }
            Err(e) => {
                self.report.memory_rejected += 1;
                self.report
                    .note(now, format!("training buffer refused patch {patch:?}: {e}"));
            }
        }
    }

    /// A frame whose pixels could not be fetched.
    pub fn on_dropped_frame(&mut self, time: Timestamp, error: &FrameFetchError) -> FrameReport {
        self.report.frames_offered += 1;
        match error.kind {
            FrameFetchErrorKind::Missing => self.report.frames_dropped += 1,
            FrameFetchErrorKind::Invalid => self.report.frames_invalid += 1,
        }
        self.report.note(time, format!("frame skipped: {error}"));
        FrameReport::skipped(
            time,
            FrameOutcome::Dropped {
                kind: error.kind,
                message: error.to_string(),
            },
        )
    }

    /// One stereo frame (see the module docs for the steps). Faults give a
    /// report with the reason, never an error.
    pub fn on_stereo_frame(&mut self, time: Timestamp, frame: &StereoFrame) -> FrameReport {
        self.report.frames_offered += 1;
        self.commit_settled(time);
        // 1. Pose estimate at frame time.
        let Some(pose) = self.pose_at(time).copied() else {
            self.report.frames_without_pose += 1;
            self.report
                .note(time, "frame skipped: no pose estimate at frame time");
            return FrameReport::skipped(time, FrameOutcome::NoPose);
        };
        let world_from_rover = pose.pose.world_from_rover();
        // 2. Vision: appearances per patch.
        let vf = match crate::frames::vision_frame(frame, &self.camera) {
            Ok(v) => v,
            Err(e) => return self.invalid_frame(time, e.to_string()),
        };
        let fa = match terra_vision::frame_appearances(
            &vf.rgb,
            &vf.range,
            &vf.camera.rover_from_camera,
            &world_from_rover,
            time,
            &self.config.frame,
        ) {
            Ok(f) => f,
            Err(e) => return self.invalid_frame(time, e.to_string()),
        };
        if fa.is_empty() {
            self.report.frames_without_range += 1;
            self.report
                .note(time, "frame skipped: no pixel has valid range");
            return FrameReport::skipped(time, FrameOutcome::NoValidRange);
        }
        // 3. World pixels for the novelty detector (first frames with range).
        if self.config.use_novelty && self.world_frames_seen < self.config.world_frames {
            self.world_frames_seen += 1;
            self.sample_world(&fa.patches);
            // More world data: the detector is retrained with it.
            if self.trained_revision.is_some() {
                self.trained_revision = None;
            }
        }
        // 4. Retrain lazily.
        let retrained = self.retrain_if_needed(time);
        // 5. Classify.
        let probabilities = self.classify(time, &fa.patches);
        // 6. Map update.
        let world_from_camera = world_from_rover * vf.camera.rover_from_camera;
        let points = vf.range.points_in_camera_m();
        let unknown_code = self.legend.unknown_code();
        let mut unknown_patches = 0;
        let observations: Vec<FrameObservation> = fa
            .table
            .patches
            .iter()
            .zip(&fa.patches)
            .zip(probabilities)
            .map(|((entry, appearance), p)| {
                let heights: Vec<f64> = fa
                    .table
                    .pixels_of(entry)
                    .iter()
                    .filter_map(|&k| points.get(k as usize))
                    .map(|q| {
                        let w = world_from_camera
                            * nalgebra::Point3::new(
                                f64::from(q[0]),
                                f64::from(q[1]),
                                f64::from(q[2]),
                            );
                        -w.z
                    })
                    .collect();
                if let Ok(f) = self.legend.fuse(&p)
                    && f.code == unknown_code
                {
                    unknown_patches += 1;
                }
                FrameObservation {
                    patch: appearance.patch,
                    topography: PatchTopography::from_heights(appearance.patch, &heights).ok(),
                    geometry: appearance.geometry,
                    probabilities: Some(p),
                }
            })
            .collect();
        let update = self.map.update_from_frame(time, &observations);
        self.report.map_rejected += update.rejected.len();
        for e in update.rejected.iter().take(3) {
            self.report
                .note(time, format!("map rejected an observation: {e}"));
        }
        // 7. Remote-training memory (patches left far behind retire).
        if let Some(pose) = self.poses.last() {
            let p = pose.pose.position_m;
            self.report.patches_retired += self
                .memory
                .retire_beyond([p[0], p[1]], self.config.memory_radius_m);
        }
        let patches = fa.patches.len();
        let in_frame: std::collections::BTreeSet<PatchIndex> =
            fa.patches.iter().map(|a| a.patch).collect();
        let stored = self.memory.store_frame(fa.patches);
        self.report.memory_rejected += stored.rejected.len();
        self.report.frames_mapped += 1;
        // 8. New classifiers: what is remembered is classified again.
        if retrained && self.config.reclassify == Reclassify::Memory {
            self.reclassify_memory(time, &in_frame);
        }
        FrameReport {
            time_s: time.as_secs_f64(),
            outcome: FrameOutcome::Mapped,
            patches,
            valid_pixels: fa.valid_pixel_count,
            unknown_patches,
            retrained,
            known_classes: match &self.known {
                KnownStage::Untrained => 0,
                KnownStage::Single(_) => 1,
                KnownStage::Svm(c) => c.labels().len(),
            },
            has_novelty_detector: self.novelty.is_some(),
            map_cells: self.map.len(),
            map_rejected: update.rejected.len(),
        }
    }

    fn invalid_frame(&mut self, time: Timestamp, message: String) -> FrameReport {
        self.report.frames_invalid += 1;
        self.report.note(time, format!("frame skipped: {message}"));
        FrameReport::skipped(time, FrameOutcome::Invalid { message })
    }

    /// Retrain the visual classifiers now from the current training buffer
    /// and world pixels, even if nothing changed (the per-frame path
    /// retrains only when the buffer changed). Returns whether there was
    /// anything to train on. Failures are reported, never fatal.
    pub fn retrain_now(&mut self, time: Timestamp) -> bool {
        self.trained_revision = None;
        self.retrain_if_needed(time)
    }

    /// Whether the training data changed enough since the last training
    /// to train again ([`LearnerConfig::retrain_min_change`]).
    fn changed_enough(&self) -> bool {
        let share = self.config.retrain_min_change;
        self.changed_since_training.iter().any(|(class, &changed)| {
            changed > 0
                && match self.trained_class_sets.get(class) {
                    None | Some(0) => true,
                    Some(&then) => changed as f64 >= share * then as f64,
                }
        })
    }

    /// Step 8: classify the remembered view of every patch in memory but
    /// `skip` (the patches this frame saw) and put the answers in the map
    /// at `time`.
    fn reclassify_memory(
        &mut self,
        time: Timestamp,
        skip: &std::collections::BTreeSet<PatchIndex>,
    ) {
        /// Views classified at once (bounds the transient copies).
        const CHUNK: usize = 512;
        let t0 = std::time::Instant::now();
        let cap = self.config.reclassify_pixels_per_patch;
        let patches: Vec<PatchIndex> = self
            .memory
            .patches()
            .filter(|p| !skip.contains(p))
            .collect();
        for chunk in patches.chunks(CHUNK) {
            let views: Vec<PatchAppearance> = chunk
                .iter()
                .filter_map(|&p| self.memory.recall(p))
                .map(|v| thinned(v, cap))
                .collect();
            let probabilities = self.classify(time, &views);
            let items: Vec<Reclassification> = views
                .iter()
                .zip(probabilities)
                .map(|(v, p)| Reclassification {
                    patch: v.patch,
                    seen: v.time,
                    probabilities: p,
                })
                .collect();
            let update = self.map.reclassify(time, &items);
            self.report.patches_reclassified += update.applied;
            self.report.map_rejected += update.rejected.len();
            for e in update.rejected.iter().take(3) {
                self.report
                    .note(time, format!("map rejected a re-classification: {e}"));
            }
        }
        self.report.reclassify_passes += 1;
        self.reclassify_wall_s += t0.elapsed().as_secs_f64();
    }

    /// Uniform reservoir sample (Algorithm R, seeded) of the 17-element
    /// rows of this frame's patches into the world data.
    fn sample_world(&mut self, patches: &[PatchAppearance]) {
        let cap = self.config.world_pixels;
        for a in patches {
            let Some(rows) = a.feature_rows() else {
                continue;
            };
            for row in rows {
                self.world_seen += 1;
                if self.world.len() < cap {
                    self.world.push(row);
                } else {
                    let j = self.world_rng.random_range(0..self.world_seen);
                    if j < cap {
                        self.world[j] = row;
                    }
                }
            }
        }
        self.report.world_pixels = self.world.len();
    }

    /// Retrain the known-class classifier (and the novelty detector) if
    /// the training buffer changed since the last training. Returns
    /// whether anything was retrained.
    fn retrain_if_needed(&mut self, time: Timestamp) -> bool {
        let revision = self.buffer.revision();
        if self.trained_revision == Some(revision) {
            return false;
        }
        if self.trained_revision.is_some() && !self.changed_enough() {
            self.report.retrains_deferred += 1;
            return false;
        }
        self.trained_revision = Some(revision);
        self.trained_class_sets = self.class_sets.clone();
        self.changed_since_training.clear();
        let set = self.buffer.training_set();
        if set.is_empty() {
            return false;
        }
        self.report.retrains += 1;
        let rows = Array2::from_shape_fn((set.rows.len(), FULL_DIM), |(i, j)| set.rows[i][j]);
        // Known-class stage, on the classes with enough feature sets to
        // train an SVM (a class that just arrived with a patch of a few
        // pixels waits; the novelty stage still sees its rows as known).
        let mut classes = set.labels.clone();
        classes.sort_unstable();
        classes.dedup();
        let (trainable, waiting): (Vec<i32>, Vec<i32>) = classes.iter().partition(|&&c| {
            set.labels.iter().filter(|&&l| l == c).count()
                >= terra_learn::visual::MIN_ROWS_PER_CLASS
        });
        if !waiting.is_empty() {
            self.report.note(
                time,
                format!(
                    "classes {waiting:?} have fewer than {} feature sets: left out of the known-class classifier for now",
                    terra_learn::visual::MIN_ROWS_PER_CLASS
                ),
            );
        }
        let keep: Vec<usize> = (0..set.labels.len())
            .filter(|&i| trainable.contains(&set.labels[i]))
            .collect();
        let known_rows = rows.select(ndarray::Axis(0), &keep);
        let known_labels: Vec<i32> = keep.iter().map(|&i| set.labels[i]).collect();
        // Novelty stage: known = buffer rows, world = first frames' pixels.
        // Its SMO is serial, so it trains beside the known-class stage.
        let novelty = self.config.novelty.clone();
        let world = self.config.use_novelty.then(|| {
            Array2::from_shape_fn((self.world.len(), FULL_DIM), |(i, j)| self.world[i][j])
        });
        let ((), fitted) = rayon::join(
            || {
                self.known = match trainable.as_slice() {
                    [] => std::mem::replace(&mut self.known, KnownStage::Untrained),
                    [only] => KnownStage::Single(*only),
                    _ => match self.fit_known(known_rows.view(), &known_labels) {
                        Ok(c) => KnownStage::Svm(Box::new(c)),
                        Err(e) => {
                            self.report.retrain_failures += 1;
                            self.report
                                .note(time, format!("known-class classifier not retrained: {e}"));
                            std::mem::replace(&mut self.known, KnownStage::Untrained)
                        }
                    },
                };
            },
            || world.map(|w| novelty.fit(rows.view(), w.view())),
        );
        if let Some(fitted) = fitted {
            match fitted {
                Ok(d) => self.novelty = Some(d),
                Err(e) => {
                    self.report.retrain_failures += 1;
                    self.report
                        .note(time, format!("novelty detector not retrained: {e}"));
                }
            }
        }
        true
    }

    /// Fit the known-class classifier on all configured modes; with too
    /// few distinct patch geometries, without geometry.
    fn fit_known(
        &mut self,
        rows: ndarray::ArrayView2<'_, f64>,
        labels: &[i32],
    ) -> std::result::Result<VisualClassifier, terra_learn::visual::VisualError> {
        match self.config.visual.fit(rows, labels) {
            Ok(c) => Ok(c),
            Err(e) if self.config.visual.modes.geometry => {
                let mut p = self.config.visual.clone();
                p.modes = p.modes.without(terra_learn::visual::Mode::Geometry);
                if p.modes == ModeSet::NONE {
                    return Err(e);
                }
                let c = p.fit(rows, labels)?;
                self.report.retrains_without_geometry += 1;
                Ok(c)
            }
            Err(e) => Err(e),
        }
    }

    /// `[P(class 0..k), P(Unknown)]` in legend order for each patch.
    fn classify(&mut self, time: Timestamp, patches: &[PatchAppearance]) -> Vec<TerrainPrediction> {
        let k = self.class_labels.len();
        let unknown = |_: &PatchAppearance| TerrainPrediction::unknown(k);
        // P(class | known) per patch, in legend order.
        let known: Vec<Option<Vec<f64>>> = match &self.known {
            KnownStage::Untrained => return patches.iter().map(unknown).collect(),
            KnownStage::Single(label) => {
                let mut p = vec![0.0; k];
                if let Some(i) = self.class_labels.iter().position(|l| l == label) {
                    p[i] = 1.0;
                }
                vec![Some(p); patches.len()]
            }
            KnownStage::Svm(c) => match c.classify_patches(patches) {
                Ok(cls) => cls
                    .iter()
                    .map(|pc| {
                        Some(
                            self.class_labels
                                .iter()
                                .map(|&l| pc.posterior_of(l).unwrap_or(0.0))
                                .collect(),
                        )
                    })
                    .collect(),
                Err(e) => {
                    self.report
                        .note(time, format!("classification failed: {e}"));
                    return patches.iter().map(unknown).collect();
                }
            },
        };
        // P(novel) per patch (None: unscorable, hence Unknown).
        let novel: Vec<Option<f64>> = if self.config.use_novelty {
            match &self.novelty {
                None => vec![None; patches.len()],
                Some(d) => match d.patch_novelties(patches) {
                    Ok(v) => v.iter().map(|s| s.map(|s| s.p_novel)).collect(),
                    Err(e) => {
                        self.report
                            .note(time, format!("novelty detection failed: {e}"));
                        vec![None; patches.len()]
                    }
                },
            }
        } else {
            vec![Some(0.0); patches.len()]
        };
        let mut out = Vec::with_capacity(patches.len());
        for ((pk, pn), a) in known.into_iter().zip(novel).zip(patches) {
            out.push(match (pk, pn) {
                (Some(pk), Some(p_novel)) => terra_learn::visual::two_stage(&pk, p_novel)
                    .unwrap_or_else(|e| {
                        self.report
                            .note(time, format!("patch {:?} left Unknown: {e}", a.patch));
                        unknown(a)
                    }),
                _ => unknown(a),
            });
        }
        out
    }

    /// Replay a whole event list, fetching frames from `frames`; calls
    /// `progress(done, total)` after each event. Pending labels are
    /// committed at the end.
    pub fn replay(
        &mut self,
        events: &[Event],
        frames: &mut dyn FrameSource,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Vec<FrameReport> {
        let mut reports = Vec::new();
        for (i, e) in events.iter().enumerate() {
            if let Some(r) = self.on_event(e, frames) {
                reports.push(r);
            }
            progress(i + 1, events.len());
        }
        if let Some(last) = events.last() {
            self.flush_labels(last.time());
        }
        reports
    }
}

/// A copy of `view` with at most `cap` of its pixels, spread evenly over
/// the stored order (deterministic).
fn thinned(view: &PatchAppearance, cap: usize) -> PatchAppearance {
    let n = view.pixels.len();
    let pixels = if n <= cap {
        view.pixels.clone()
    } else {
        (0..cap).map(|i| view.pixels[i * n / cap]).collect()
    };
    PatchAppearance {
        patch: view.patch,
        time: view.time,
        pixels,
        geometry: view.geometry,
        mean_range_m: view.mean_range_m,
    }
}

/// `angle` wrapped to `[-pi, pi]`.
fn wrap_angle_rad(angle: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let a = angle.rem_euclid(tau);
    if a > std::f64::consts::PI { a - tau } else { a }
}

/// Whether a count is zero (serde: omit zero counts).
fn is_zero(n: &usize) -> bool {
    *n == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The learner can move to a worker thread (a live rover's pipeline).
    #[test]
    fn autotraits() {
        fn check<T: Send + Sync>() {}
        check::<Learner>();
        check::<LearnerReport>();
        check::<FrameReport>();
        check::<crate::events::Event>();
        check::<LearnerConfig>();
    }

    #[test]
    fn angles_wrap() {
        assert!((wrap_angle_rad(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-0.1) + 0.1).abs() < 1e-12);
        assert!((wrap_angle_rad(std::f64::consts::TAU + 0.2) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn letters_are_distinct_and_never_u() {
        let names: Vec<String> = ["sand", "beach_grass", "rock", "rippled_sand", "u"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let l = class_letters(&names);
        assert_eq!(&l[..3], &['S', 'B', 'R']);
        let mut d = l.clone();
        d.sort_unstable();
        d.dedup();
        assert_eq!(d.len(), l.len());
        assert!(!l.contains(&'U'));
    }

    #[test]
    fn manifest_without_camera_is_an_error() {
        let log = terra_log::sample::rover_log(1.0);
        let mut m = log.manifest.clone();
        m.cameras.clear();
        assert!(matches!(
            Learner::new(LearnerConfig::traction(), &m),
            Err(LearnerError::Camera(_))
        ));
    }
}
