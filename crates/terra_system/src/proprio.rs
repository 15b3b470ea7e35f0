//! The proprioceptive side of the learner (thesis 5.1.2.2, 5.2.2.2): cut
//! the sensor log into segments, compute their features, and turn each into
//! a terrain label for the patch under the right-front wheel — or an
//! explicit statement of why there is none.
//!
//! * **Segmentation** (sensor path only): 1 s vibration segments
//!   ([`vibration_segments`]), high-slip states of the slip behaviors
//!   ([`slip_cycles`]), windows of normal driving ([`driving_windows`]) and
//!   the wheel's patches from the (drifting) odometry ([`wheel_patches`]).
//!   `terra_eval::sensors` re-exports these for the Ch. 2 experiments.
//! * **Labelers**:
//!   - [`VibrationLabeler`] (5.1): the 558 log-PSD features of each 1 s
//!     segment (2.1.2.1) go through an a-priori trained vibration SVM with
//!     probabilities; the segment gets the most probable class (or none
//!     below [`VibrationLabeler::min_probability`]). Agreement across the
//!     segments on one patch (5.1.2.2) is the learner's job
//!     (`terra_map::PatchLabels`), since it needs the pose estimate.
//!   - [`TractionLabeler`] (5.2): steady torque and sinkage at the 67 %
//!     Incremental Slip stage → BAS DP/W bounds (4.2.4.3) → the
//!     [`TractionClass`] of the lower bound (Table 5-3). No matching
//!     terrain gives no label, and says so.
//!
//! A label's time is the **end** of its segment or cycle: the moment a
//! rover would know it. Its patch is found later by the learner from the
//! pose estimate over `[start, end)`.
//!
//! **Invariant:** reads only `terra_log::SensorLog`, never ground truth.

use serde::{Deserialize, Serialize};
use terra_core::grid::PatchIndex;
use terra_core::{TerrainClass, Timestamp, TractionClass};
use terra_log::{BehaviorInterval, BehaviorState, SensorLog, StreamKind};
use terra_mech::{BoundsConfig, BoundsOutcome, WheelGeometry, bas_bounds};
use terra_signal::torque::{TorqueFeatures, features_from_samples, features_from_state};
use terra_signal::vibration::VibrationFeatures;

use crate::mech_measure::{CycleOutcome, MissingData, slip_state_measurements};

/// Why a segment or slip cycle has no features (never a NaN feature).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unusable {
    /// Every sample is zero: the microphone recorded nothing.
    Silent,
    /// Feature extraction refused the samples (too short, NaN/inf).
    Signal(String),
}

/// One 1 s vibration segment and its features.
#[derive(Debug, Clone)]
pub struct VibrationSegment {
    /// Start of the segment.
    pub start: Timestamp,
    /// End of the segment (exclusive).
    pub end: Timestamp,
    /// The 558 log-PSD features (2.1.2.1), or why there are none.
    pub features: Result<Vec<f64>, Unusable>,
}

/// Cut the contact-microphone stream into consecutive segments of
/// `segment_len` samples from the start of the recording (a trailing
/// partial segment is dropped) and compute each segment's features in
/// parallel. A stream left in its WAV file is read a batch of segments at
/// a time, so memory holds features, not the recording.
///
/// Returns `Ok(None)` when the log has no vibration stream.
///
/// # Errors
/// [`terra_log::LogError`] naming the WAV file when it cannot be read.
pub fn vibration_segments(
    log: &SensorLog,
    extractor: &VibrationFeatures,
    segment_len: usize,
) -> Result<Option<Vec<VibrationSegment>>, terra_log::LogError> {
    use rayon::prelude::*;
    /// Segments read and featurized together.
    const BATCH_SEGMENTS: usize = 64;
    let Some(v) = log.vibration.as_ref() else {
        return Ok(None);
    };
    if segment_len == 0 {
        return Ok(Some(Vec::new()));
    }
    let scale = v.full_scale / f64::from(i16::MAX);
    let mut segments = Vec::with_capacity(v.samples.len() / segment_len);
    v.for_each_chunk(segment_len * BATCH_SEGMENTS, |first, batch| {
        let k0 = first / segment_len;
        let features: Vec<VibrationSegment> = batch
            .par_chunks_exact(segment_len)
            .enumerate()
            .map(|(j, chunk)| {
                let k = k0 + j;
                let features = if chunk.iter().all(|&s| s == 0) {
                    Err(Unusable::Silent)
                } else {
                    let x: Vec<f64> = chunk.iter().map(|&s| f64::from(s) * scale).collect();
                    extractor
                        .features_from_segment(&x)
                        .map_err(|e| Unusable::Signal(e.to_string()))
                };
                VibrationSegment {
                    start: v.time_of(k * segment_len),
                    end: v.time_of((k + 1) * segment_len),
                    features,
                }
            })
            .collect();
        segments.extend(features);
        Ok::<(), terra_log::LogError>(())
    })?;
    Ok(Some(segments))
}

/// One torque window: a high-slip state (2.2.2.2) or a window of normal driving.
#[derive(Debug, Clone)]
pub struct TorqueWindow {
    /// Start of the state (or window).
    pub start: Timestamp,
    /// End of the state (or window).
    pub end: Timestamp,
    /// The interval whose samples the features use (the second half of a
    /// high-slip state; the whole window for normal driving).
    pub used_from: Timestamp,
    /// Features, or why there are none (too few samples, NaN).
    pub features: Result<TorqueFeatures, Unusable>,
}

fn torque_series(log: &SensorLog) -> Option<(Vec<f64>, Vec<f64>)> {
    let torque = log.torque.as_ref()?;
    Some((
        torque.iter().map(|s| s.t.as_secs_f64()).collect(),
        torque.iter().map(|s| s.torque_nm).collect(),
    ))
}

/// Features of every high-slip state of the commanded behavior: the 67 %
/// state of Incremental Slip, the spin state of Stop and Spin (2.2.2.1).
/// An empty list means the traverse has no slip cycles.
///
/// Returns `None` when the log lacks the torque or behavior stream.
pub fn slip_cycles(log: &SensorLog) -> Option<Vec<TorqueWindow>> {
    if !log.has_stream(StreamKind::Torque) || !log.has_stream(StreamKind::Behavior) {
        return None;
    }
    let (t_s, tau) = torque_series(log)?;
    let states = log.behavior.as_ref()?;
    let high: Vec<&BehaviorInterval> = states
        .iter()
        .filter(|b| matches!(b.state, BehaviorState::Slip67 | BehaviorState::Spin))
        .collect();
    Some(
        high.into_iter()
            .map(|b| {
                let (t0, t1) = (b.start.as_secs_f64(), b.end.as_secs_f64());
                TorqueWindow {
                    start: b.start,
                    end: b.end,
                    used_from: Timestamp::from_secs_f64(0.5 * (t0 + t1)),
                    features: features_from_state(&t_s, &tau, t0, t1)
                        .map_err(|e| Unusable::Signal(e.to_string())),
                }
            })
            .collect(),
    )
}

/// Windows of `window_s` seconds of normal driving (state `drive`),
/// skipping the first `settle_s` of each drive state (the transient after a
/// slip state), for Fig. 2-6.
///
/// Returns `None` when the log lacks the torque or behavior stream.
pub fn driving_windows(log: &SensorLog, window_s: f64, settle_s: f64) -> Option<Vec<TorqueWindow>> {
    let (t_s, tau) = torque_series(log)?;
    let states = log.behavior.as_ref()?;
    let mut out = Vec::new();
    if window_s.is_nan() || window_s <= 0.0 {
        return Some(out);
    }
    for b in states.iter().filter(|b| b.state == BehaviorState::Drive) {
        let mut w0 = b.start.as_secs_f64() + settle_s;
        let end = b.end.as_secs_f64();
        while w0 + window_s <= end {
            let w1 = w0 + window_s;
            let samples: Vec<f64> = t_s
                .iter()
                .zip(&tau)
                .filter(|(t, _)| **t >= w0 && **t < w1)
                .map(|(_, v)| *v)
                .collect();
            out.push(TorqueWindow {
                start: Timestamp::from_secs_f64(w0),
                end: Timestamp::from_secs_f64(w1),
                used_from: Timestamp::from_secs_f64(w0),
                features: features_from_samples(&samples)
                    .map_err(|e| Unusable::Signal(e.to_string())),
            });
            w0 = w1;
        }
    }
    Some(out)
}

/// Position of the right-front wheel in the rover body frame,
/// `[forward, right, down]` m ([`terra_log::wheel_positions_in_rover_m`]).
/// `None` without the geometry.
pub fn right_front_wheel_in_rover_m(log_manifest: &terra_log::Manifest) -> Option<[f64; 3]> {
    log_manifest.rover.wheel_in_rover_m(terra_log::RIGHT_FRONT)
}

/// The 20 cm patches under the right-front wheel during `[from, to)`, as
/// the rover itself knows them: its (drifting) odometry pose, and the
/// wheel's contact point half a wheelbase ahead and half a track to the
/// right of the body origin (manifest geometry). Sorted, without repeats;
/// empty when the log has no odometry or geometry.
pub fn wheel_patches(log: &SensorLog, from: Timestamp, to: Timestamp) -> Vec<PatchIndex> {
    match (
        log.odometry.as_deref(),
        right_front_wheel_in_rover_m(&log.manifest),
    ) {
        (Some(odo), Some(wheel_in_rover_m)) => patches_under(odo, wheel_in_rover_m, from, to),
        _ => Vec::new(),
    }
}

/// The one rule for the patches under a wheel: the patch of the wheel's
/// contact point `wheel_in_rover_m` at every pose sample of `poses`
/// (sorted by time) in `[from, to)`, sorted, without repeats.
pub fn patches_under(
    poses: &[terra_log::PoseSample],
    wheel_in_rover_m: [f64; 3],
    from: Timestamp,
    to: Timestamp,
) -> Vec<PatchIndex> {
    let mut patches: Vec<_> = poses[terra_log::samples_between_by(poses, |s| s.t, from, to)]
        .iter()
        .map(|s| {
            let p = s.pose.point_in_world(wheel_in_rover_m);
            PatchIndex::from_position_m(p[0], p[1])
        })
        .collect();
    patches.sort_unstable();
    patches.dedup();
    patches
}

/// What the proprioceptive classifier says a patch is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", content = "class", rename_all = "snake_case")]
pub enum ProprioClass {
    /// A material class from a supervised vibration classifier (5.1).
    Material(TerrainClass),
    /// A mechanical class from the DP/W lower bound (5.2, Table 5-3).
    Traction(TractionClass),
}

impl ProprioClass {
    /// The integer label the visual classifiers train on: the
    /// [`TerrainClass::code`] of a material class, the
    /// [`TractionClass::index`] (A = 0 ... E = 4) of a traction class.
    pub fn label(self) -> i32 {
        match self {
            ProprioClass::Material(c) => i32::from(c.code()),
            ProprioClass::Traction(c) => c.index() as i32,
        }
    }

    /// Short name: the material's snake_case name, or the traction letter.
    pub fn name(self) -> String {
        match self {
            ProprioClass::Material(c) => c.name().to_owned(),
            ProprioClass::Traction(c) => format!("{c:?}"),
        }
    }
}

/// One proprioceptive label: a segment (or slip cycle) of the right-front
/// wheel classified as `class`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProprioLabel {
    /// Start of the wheel interval the label describes.
    pub start: Timestamp,
    /// End of the interval; the label's time (when the rover knows it).
    pub end: Timestamp,
    /// The class.
    pub class: ProprioClass,
    /// The vibration classifier's probability of `class` (5.1); `None`
    /// for traction labels.
    pub probability: Option<f64>,
    /// BAS `(lower, upper)` DP/W bounds of the cycle (5.2); `None` for
    /// vibration labels.
    pub dpw_bounds: Option<(f64, f64)>,
}

/// Why a segment or cycle gave no label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum SkipReason {
    /// The vibration segment is digitally silent (a gap in the recording).
    SilentVibration,
    /// Feature extraction refused the samples.
    Signal {
        /// The extractor's message.
        message: String,
    },
    /// The vibration classifier's best probability is below the labeler's
    /// threshold (the segment is left unclassified).
    BelowConfidence {
        /// The best class probability.
        probability: f64,
    },
    /// The vibration classifier failed on the features.
    Classifier {
        /// The classifier's message.
        message: String,
    },
    /// The classifier predicted a label outside the configured classes.
    UnknownLabel {
        /// The label.
        label: i32,
    },
    /// The slip cycle has no torque or no sinkage in its steady window
    /// (a proprioceptive data gap, or the belly camera could not see the
    /// wheel-terrain interface).
    NoMeasurement {
        /// Which data was missing.
        missing: MissingData,
    },
    /// No terrain in the Bekker model's parameter box reproduces the
    /// measurement (4.4.1): there is no bound, hence no class.
    NoMatchingTerrain {
        /// How far the best attempt was from reproducing the measurement.
        best_residual: f64,
    },
    /// The bound estimator refused the measurement (e.g. sinkage beyond
    /// the wheel radius).
    BoundsRejected {
        /// The estimator's message.
        message: String,
    },
}

impl SkipReason {
    /// A stable snake_case key for counting reasons in reports.
    pub fn key(&self) -> &'static str {
        match self {
            SkipReason::SilentVibration => "silent_vibration",
            SkipReason::Signal { .. } => "signal",
            SkipReason::BelowConfidence { .. } => "below_confidence",
            SkipReason::Classifier { .. } => "classifier",
            SkipReason::UnknownLabel { .. } => "unknown_label",
            SkipReason::NoMeasurement { .. } => "no_measurement",
            SkipReason::NoMatchingTerrain { .. } => "no_matching_terrain",
            SkipReason::BoundsRejected { .. } => "bounds_rejected",
        }
    }
}

/// A segment or cycle that gave no label, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProprioSkip {
    /// Start of the interval.
    pub start: Timestamp,
    /// End of the interval (the time the rover knows there is no label).
    pub end: Timestamp,
    /// Why.
    pub reason: SkipReason,
}

/// What the proprioceptive classifier concluded about one segment or cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum ProprioOutcome {
    /// A label.
    Label(ProprioLabel),
    /// No label, with the reason.
    Skipped(ProprioSkip),
}

impl ProprioOutcome {
    /// The time the outcome becomes known (end of the interval).
    pub fn time(&self) -> Timestamp {
        match self {
            ProprioOutcome::Label(l) => l.end,
            ProprioOutcome::Skipped(s) => s.end,
        }
    }
}

/// Errors that keep a labeler from running on a log at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProprioError {
    /// A stream the labeler needs is not in the log.
    #[error("the sensor log has no {stream} stream, which the {labeler} labeler needs")]
    MissingStream {
        /// Stream name.
        stream: &'static str,
        /// Which labeler.
        labeler: &'static str,
    },
    /// The vibration SVM cannot label segments.
    #[error("vibration classifier: {0}")]
    Model(String),
    /// The slip measurements could not be made.
    #[error("slip measurements: {0}")]
    Measure(#[from] crate::mech_measure::MeasureError),
    /// A stream could not be read from the log's files.
    #[error("reading the log: {0}")]
    Read(String),
    /// The vibration feature extractor could not be planned for the log's rate.
    #[error("vibration features for this log: {0}")]
    Features(String),
}

/// The 5.1 labeler: a supervised vibration SVM trained beforehand on
/// human-labelled vibration data (2.1).
#[derive(Debug, Clone)]
pub struct VibrationLabeler {
    /// The vibration SVM (C-SVC with a probability model; labels are
    /// [`TerrainClass::code`]s, as `terra_eval`'s vibration experiment writes).
    pub model: terra_learn::svm::SvmModel,
    /// The classes the model knows, in any order.
    pub classes: Vec<TerrainClass>,
    /// Segments whose best class probability is below this stay
    /// unclassified (0 = always take the most probable class).
    pub min_probability: f64,
}

impl VibrationLabeler {
    /// A labeler over `model` with `classes` and no confidence threshold.
    ///
    /// # Errors
    /// [`ProprioError::Model`] when the model has no probability model or
    /// a class the model does not know is listed.
    pub fn new(
        model: terra_learn::svm::SvmModel,
        classes: Vec<TerrainClass>,
    ) -> Result<Self, ProprioError> {
        if !model.has_probability() {
            return Err(ProprioError::Model(
                "the SVM has no probability model; train it with probability estimates".into(),
            ));
        }
        let labels = model.labels();
        if let Some(c) = classes
            .iter()
            .find(|c| !labels.contains(&i32::from(c.code())))
        {
            return Err(ProprioError::Model(format!(
                "class {c} (label {}) is not one of the model's labels {labels:?}",
                c.code()
            )));
        }
        Ok(VibrationLabeler {
            model,
            classes,
            min_probability: 0.0,
        })
    }

    /// Label every 1 s segment of the log's vibration stream, in time order.
    ///
    /// # Errors
    /// [`ProprioError::MissingStream`] without a vibration stream,
    /// [`ProprioError::Read`] when a WAV-backed stream cannot be read,
    /// [`ProprioError::Features`] when features cannot be planned for the
    /// log's sample rate.
    pub fn label_log(&self, log: &SensorLog) -> Result<Vec<ProprioOutcome>, ProprioError> {
        let v = log.vibration.as_ref().ok_or(ProprioError::MissingStream {
            stream: "vibration",
            labeler: "vibration",
        })?;
        let rate = f64::from(v.sample_rate_hz);
        let config = terra_signal::vibration::VibrationFeatureConfig {
            sample_rate_hz: rate,
            segment_len: v.sample_rate_hz as usize,
            ..Default::default()
        };
        let extractor =
            VibrationFeatures::new(config).map_err(|e| ProprioError::Features(e.to_string()))?;
        let segments = vibration_segments(log, &extractor, v.sample_rate_hz as usize)
            .map_err(|e| ProprioError::Read(e.to_string()))?
            .unwrap_or_default();
        Ok(segments.iter().map(|s| self.label_segment(s)).collect())
    }

    /// Label one segment.
    pub fn label_segment(&self, segment: &VibrationSegment) -> ProprioOutcome {
        let skip = |reason| {
            ProprioOutcome::Skipped(ProprioSkip {
                start: segment.start,
                end: segment.end,
                reason,
            })
        };
        let features = match &segment.features {
            Ok(f) => f,
            Err(Unusable::Silent) => return skip(SkipReason::SilentVibration),
            Err(Unusable::Signal(m)) => {
                return skip(SkipReason::Signal { message: m.clone() });
            }
        };
        let x = ndarray::ArrayView2::from_shape((1, features.len()), features);
        let x = match x {
            Ok(x) => x,
            Err(e) => {
                return skip(SkipReason::Classifier {
                    message: e.to_string(),
                });
            }
        };
        let (labels, prob) = match self.model.predict_labels_and_probabilities(x) {
            Ok(r) => r,
            Err(e) => {
                return skip(SkipReason::Classifier {
                    message: e.to_string(),
                });
            }
        };
        let Some(&label) = labels.first() else {
            return skip(SkipReason::Classifier {
                message: "no prediction".into(),
            });
        };
        let model_labels = self.model.labels();
        let probability = model_labels
            .iter()
            .position(|&l| l == label)
            .and_then(|k| prob.get((0, k)).copied())
            .unwrap_or(0.0);
        if probability < self.min_probability {
            return skip(SkipReason::BelowConfidence { probability });
        }
        let class = u8::try_from(label)
            .ok()
            .and_then(TerrainClass::from_code)
            .filter(|c| self.classes.contains(c));
        match class {
            Some(c) => ProprioOutcome::Label(ProprioLabel {
                start: segment.start,
                end: segment.end,
                class: ProprioClass::Material(c),
                probability: Some(probability),
                dpw_bounds: None,
            }),
            None => skip(SkipReason::UnknownLabel { label }),
        }
    }
}

/// The 5.2 labeler: BAS DP/W bounds from the 67 % Incremental Slip stage
/// (5.2.2.2), classes A-E from the lower bound (Table 5-3).
#[derive(Debug, Clone, Default)]
pub struct TractionLabeler {
    /// BAS optimizer settings (seeded).
    pub bounds: BoundsConfig,
}

impl TractionLabeler {
    /// The estimator's wheel for a log: the manifest's radius and width,
    /// no grousers (the Bekker model of Ch. 4 has none, as in the thesis).
    pub fn wheel(log: &SensorLog) -> WheelGeometry {
        let rover = &log.manifest.rover;
        WheelGeometry {
            radius_m: rover.wheel_radius_m,
            width_m: rover.wheel_width_m,
            grouser_count: 0,
            grouser_height_m: 0.0,
        }
    }

    /// Label every `slip_67` cycle of the log, in time order (slow: one BAS
    /// optimization per cycle, about 0.1 s in release builds).
    ///
    /// # Errors
    /// [`ProprioError::Measure`] when the log lacks behavior, torque or
    /// sinkage streams or the static wheel load.
    pub fn label_log(&self, log: &SensorLog) -> Result<Vec<ProprioOutcome>, ProprioError> {
        let wheel = Self::wheel(log);
        let cycles = slip_state_measurements(log, BehaviorState::Slip67)?;
        Ok(cycles.iter().map(|c| self.label_cycle(c, &wheel)).collect())
    }

    /// Label one slip cycle's steady-state measurement (what a live rover
    /// calls at the end of each 67 % slip state). `wheel` is the
    /// estimator's wheel ([`TractionLabeler::wheel`]).
    pub fn label_cycle(
        &self,
        cycle: &crate::mech_measure::SlipCycleMeasurement,
        wheel: &WheelGeometry,
    ) -> ProprioOutcome {
        let skip = |reason| {
            ProprioOutcome::Skipped(ProprioSkip {
                start: cycle.start,
                end: cycle.end,
                reason,
            })
        };
        match cycle.outcome {
            CycleOutcome::NoMeasurement { reason } => {
                skip(SkipReason::NoMeasurement { missing: reason })
            }
            CycleOutcome::Measured(m) => match bas_bounds(&m, wheel, &self.bounds) {
                Ok(BoundsOutcome::Bounded(b)) => ProprioOutcome::Label(ProprioLabel {
                    start: cycle.start,
                    end: cycle.end,
                    class: ProprioClass::Traction(TractionClass::from_dpw_lower_bound(
                        b.lower.dp_per_w,
                    )),
                    probability: None,
                    dpw_bounds: Some((b.lower.dp_per_w, b.upper.dp_per_w)),
                }),
                Ok(BoundsOutcome::NoMatchingTerrain(n)) => skip(SkipReason::NoMatchingTerrain {
                    best_residual: n.best_residual,
                }),
                Err(e) => skip(SkipReason::BoundsRejected {
                    message: e.to_string(),
                }),
            },
        }
    }
}

/// Either proprioceptive labeler.
#[derive(Debug, Clone)]
pub enum ProprioLabeler {
    /// Vibration-supervised (5.1).
    Vibration(Box<VibrationLabeler>),
    /// Traction classes from DP/W bounds (5.2).
    Traction(TractionLabeler),
}

impl ProprioLabeler {
    /// Label the whole log, in time order of the outcome times.
    ///
    /// # Errors
    /// As [`VibrationLabeler::label_log`] / [`TractionLabeler::label_log`].
    pub fn label_log(&self, log: &SensorLog) -> Result<Vec<ProprioOutcome>, ProprioError> {
        let mut out = match self {
            ProprioLabeler::Vibration(v) => v.label_log(log)?,
            ProprioLabeler::Traction(t) => t.label_log(log)?,
        };
        out.sort_by_key(ProprioOutcome::time);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_of_classes() {
        assert_eq!(ProprioClass::Traction(TractionClass::A).label(), 0);
        assert_eq!(ProprioClass::Traction(TractionClass::E).label(), 4);
        assert_eq!(
            ProprioClass::Material(TerrainClass::Rock).label(),
            i32::from(TerrainClass::Rock.code())
        );
        assert_eq!(ProprioClass::Traction(TractionClass::C).name(), "C");
    }

    #[test]
    fn traction_labeler_needs_slip_streams() {
        // The synthetic sample log has no absolute sinkage: a clear error.
        let log = terra_log::sample::rover_log(5.0);
        let r = TractionLabeler::default().label_log(&log);
        match r {
            Err(e) => assert!(e.to_string().contains("stream") || e.to_string().contains("load")),
            Ok(v) => assert!(v.is_empty()),
        }
    }

    #[test]
    fn cycles_without_a_usable_measurement_are_skipped_with_the_reason() {
        use crate::mech_measure::SlipCycleMeasurement;
        let labeler = TractionLabeler::default();
        let wheel = terra_mech::TORTOISE_WHEEL;
        let mut cycle = SlipCycleMeasurement {
            start: Timestamp::from_secs_f64(18.5),
            end: Timestamp::from_secs_f64(20.0),
            state: BehaviorState::Slip67,
            commanded_slip: 2.0 / 3.0,
            wheel_position_m: None,
            torque_samples: 0,
            sinkage_samples: 3,
            sinkage_gaps: 0,
            outcome: CycleOutcome::NoMeasurement {
                reason: MissingData::NoTorque,
            },
        };
        match labeler.label_cycle(&cycle, &wheel) {
            ProprioOutcome::Skipped(s) => {
                assert_eq!(s.end, cycle.end);
                assert_eq!(s.reason.key(), "no_measurement");
            }
            other => panic!("expected a skip, got {other:?}"),
        }
        // A sinkage reading above the surface: the estimator refuses it.
        cycle.outcome = CycleOutcome::Measured(terra_mech::AbsoluteSinkageMeasurement {
            torque_nm: 1.0,
            load_n: 30.0,
            sinkage_m: -0.01,
            slip: 2.0 / 3.0,
        });
        match labeler.label_cycle(&cycle, &wheel) {
            ProprioOutcome::Skipped(s) => assert_eq!(s.reason.key(), "bounds_rejected"),
            other => panic!("expected a skip, got {other:?}"),
        }
    }

    #[test]
    fn patches_under_the_wheel_take_from_and_leave_to_out() {
        use terra_core::frames::Pose;
        // One pose a second, 0.3 m apart along x: patches 0, 1, 3, 4 (x = 0, 0.3, 0.6, 0.9).
        let poses: Vec<terra_log::PoseSample> = (0..4)
            .map(|k| terra_log::PoseSample {
                t: Timestamp::from_secs_f64(f64::from(k)),
                pose: Pose::from_xyz_rpy([0.3 * f64::from(k), 0.0, 0.0], [0.0; 3]),
            })
            .collect();
        let ts = Timestamp::from_secs_f64;
        let forward = |v: Vec<PatchIndex>| v.iter().map(|p| p.forward).collect::<Vec<_>>();
        assert_eq!(
            forward(patches_under(&poses, [0.05, 0.05, 0.0], ts(1.0), ts(3.0))),
            vec![1, 3]
        );
        assert!(patches_under(&poses, [0.0; 3], ts(3.5), ts(9.0)).is_empty());
        assert!(patches_under(&poses, [0.0; 3], ts(2.0), ts(1.0)).is_empty());
    }

    #[test]
    fn wheel_patches_empty_without_odometry() {
        let mut log = terra_log::sample::rover_log(5.0);
        log.odometry = None;
        assert!(
            wheel_patches(
                &log,
                Timestamp::from_secs_f64(0.0),
                Timestamp::from_secs_f64(5.0)
            )
            .is_empty()
        );
    }
}
