//! Time-ordered events: what the learner is fed, whether it replays a log
//! or runs on a robot (DESIGN.md principle 2, "online first").
//!
//! A log becomes one list of [`Event`]s ([`events_from_log`]): odometry
//! poses, proprioceptive outcomes (labels or skips, at the end of their
//! segment or cycle) and stereo frame times. Pixels are large, so a frame
//! event carries only its index; the learner's driver fetches the pixels
//! from a [`FrameSource`] — [`LogFrames`] reads them from a log folder, a
//! simulator can render them in memory.
//!
//! **Invariant:** everything here reads the sensor part of a log only.

use ndarray::Array3;
use std::path::{Path, PathBuf};

use terra_core::Timestamp;
use terra_log::{LogError, Manifest, PoseSample, SensorLog, StereoFrame};
use terra_vision::stereo::{
    StereoCalibration, StereoMatcher, StereoParams, default_params_for_width, range_from_rgb_pair,
};

use crate::proprio::{ProprioError, ProprioLabeler, ProprioOutcome};

/// One thing that happened, in the order a rover would learn of it.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A new pose estimate (odometry + tilt; it drifts).
    Odometry(PoseSample),
    /// The proprioceptive classifier finished a segment or slip cycle.
    Proprio(ProprioOutcome),
    /// A stereo pair was captured; its pixels come from a [`FrameSource`].
    StereoFrame {
        /// Frame index (row of `stereo/frames.npy`).
        index: usize,
        /// Capture time.
        time: Timestamp,
    },
}

impl Event {
    /// When the event happened.
    pub fn time(&self) -> Timestamp {
        match self {
            Event::Odometry(p) => p.t,
            Event::Proprio(o) => o.time(),
            Event::StereoFrame { time, .. } => *time,
        }
    }

    /// Order among events at the same instant: poses first (so a frame or
    /// label at that instant sees them), then labels, then frames.
    fn rank(&self) -> u8 {
        match self {
            Event::Odometry(_) => 0,
            Event::Proprio(_) => 1,
            Event::StereoFrame { .. } => 2,
        }
    }
}

/// Sort events by time; ties keep poses before labels before frames, and
/// otherwise their input order (stable).
pub fn sort_events(events: &mut [Event]) {
    events.sort_by_key(|e| (e.time(), e.rank()));
}

/// The events of a log: every odometry pose, every outcome of `labeler`
/// (none when `labeler` is `None`), every stereo frame time; time-ordered.
///
/// # Errors
/// [`ProprioError`] when the labeler cannot run on the log (missing
/// streams). A log without odometry or stereo frames simply has no such
/// events; the learner reports what that costs.
pub fn events_from_log(
    log: &SensorLog,
    labeler: Option<&ProprioLabeler>,
) -> Result<Vec<Event>, ProprioError> {
    let frames = log.stereo_frames.iter().flatten().copied().enumerate();
    events_with_frames(log, labeler, frames)
}

/// [`events_from_log`] with the stereo frames given as `(index, time)`
/// pairs instead of the log's list (e.g. the frames
/// [`crate::repair::repair_log`] kept).
///
/// # Errors
/// As [`events_from_log`].
pub fn events_with_frames(
    log: &SensorLog,
    labeler: Option<&ProprioLabeler>,
    frames: impl IntoIterator<Item = (usize, Timestamp)>,
) -> Result<Vec<Event>, ProprioError> {
    let mut events: Vec<Event> = Vec::new();
    if let Some(odo) = &log.odometry {
        events.extend(odo.iter().copied().map(Event::Odometry));
    }
    events.extend(events_but_odometry(log, labeler, frames)?);
    sort_events(&mut events);
    Ok(events)
}

/// The proprioceptive outcomes and frame events of [`events_with_frames`],
/// unsorted, without the odometry.
pub(crate) fn events_but_odometry(
    log: &SensorLog,
    labeler: Option<&ProprioLabeler>,
    frames: impl IntoIterator<Item = (usize, Timestamp)>,
) -> Result<Vec<Event>, ProprioError> {
    let mut events: Vec<Event> = Vec::new();
    if let Some(l) = labeler {
        events.extend(l.label_log(log)?.into_iter().map(Event::Proprio));
    }
    events.extend(
        frames
            .into_iter()
            .map(|(index, time)| Event::StereoFrame { index, time }),
    );
    Ok(events)
}

/// A log's events with its odometry held once ([`Learner::repaired_log_events`](crate::learner::Learner::repaired_log_events)):
/// the pose samples stay one `Vec<PoseSample>` (taken out of the log) and
/// only the few other events — proprioceptive outcomes and stereo frame
/// times — are stored as [`Event`]s; [`LogEvents::iter`] merges the two in
/// the order of [`sort_events`]. Over a long traverse the poses are nearly
/// all of the events (26.7 Hz against a label every few seconds), and each
/// would otherwise be held twice: in the log's list and as an [`Event`] of
/// about 80 B (about 85 MB over 1 km).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LogEvents {
    odometry: Vec<PoseSample>,
    others: Vec<Event>,
}

impl LogEvents {
    /// The events of `odometry` (non-decreasing in time, as a repaired log's
    /// is) and `others` (no odometry among them; put in [`sort_events`]
    /// order here).
    ///
    /// # Errors
    /// Names the first pose sample earlier than the one before it, or an
    /// odometry event among `others`: the merge would not be time-ordered.
    pub fn new(odometry: Vec<PoseSample>, mut others: Vec<Event>) -> Result<Self, String> {
        if let Some(i) = (1..odometry.len()).find(|&i| odometry[i].t < odometry[i - 1].t) {
            return Err(format!(
                "odometry sample {i} is earlier than sample {}: put the stream in time order first",
                i - 1
            ));
        }
        if others.iter().any(|e| matches!(e, Event::Odometry(_))) {
            return Err("odometry events go in the pose list, not among the others".into());
        }
        sort_events(&mut others);
        Ok(LogEvents { odometry, others })
    }

    /// The pose estimate (odometry) samples, in time order.
    pub fn odometry(&self) -> &[PoseSample] {
        &self.odometry
    }

    /// Number of events.
    pub fn len(&self) -> usize {
        self.odometry.len() + self.others.len()
    }

    /// Whether there are no events.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every event in time order; at one instant poses come before labels
    /// before frames, as [`sort_events`] puts them.
    pub fn iter(&self) -> impl Iterator<Item = Event> + '_ {
        let mut cursor = EventCursor::default();
        std::iter::from_fn(move || self.next_event(&mut cursor))
    }

    /// The event at `cursor`, moving it on (`None` at the end): a driver
    /// that feeds the events a few at a time (the Python `Learner.step`)
    /// keeps only the cursor.
    pub fn next_event(&self, cursor: &mut EventCursor) -> Option<Event> {
        let pose = self.odometry.get(cursor.poses);
        let other = self.others.get(cursor.others);
        match (pose, other) {
            // A pose ranks first at equal times.
            (Some(p), Some(o)) if p.t > o.time() => {
                cursor.others += 1;
                Some(o.clone())
            }
            (Some(p), _) => {
                cursor.poses += 1;
                Some(Event::Odometry(*p))
            }
            (None, Some(o)) => {
                cursor.others += 1;
                Some(o.clone())
            }
            (None, None) => None,
        }
    }
}

/// A position in [`LogEvents`] ([`LogEvents::next_event`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventCursor {
    poses: usize,
    others: usize,
}

impl EventCursor {
    /// Events taken so far.
    pub fn taken(&self) -> usize {
        self.poses + self.others
    }
}

/// What kind of failure a frame fetch had.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameFetchErrorKind {
    /// The frame's files are absent (a dropped frame).
    Missing,
    /// The files exist but cannot be read as a frame (corrupt, wrong size).
    Invalid,
}

/// A stereo frame that could not be fetched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("stereo frame {index}: {message}")]
pub struct FrameFetchError {
    /// Frame index.
    pub index: usize,
    /// Missing or invalid.
    pub kind: FrameFetchErrorKind,
    /// What went wrong, naming the file.
    pub message: String,
}

/// Where the learner's driver gets a stereo frame's pixels.
pub trait FrameSource {
    /// The pixels of stereo frame `index`.
    ///
    /// # Errors
    /// [`FrameFetchError`] for a dropped (missing) or unreadable frame; the
    /// learner reports it and goes on.
    fn frame(&mut self, index: usize) -> Result<StereoFrame, FrameFetchError>;
}

/// Stereo frames read from a log folder (`terra_log::read_stereo_pair`).
/// A frame logged as a pair without range (format v3, what a real stereo
/// rig records) gets its range by matching the pair with
/// `terra_vision::stereo` (`StereoParams` defaults, the disparity range
/// narrowed below the image width when needed), from the stereo camera's
/// intrinsics and `stereo_baseline_m`.
#[derive(Debug, Clone)]
pub struct LogFrames {
    dir: PathBuf,
    manifest: Manifest,
    params: StereoParams,
    matcher: Option<StereoMatcher>,
    matched: usize,
}

impl LogFrames {
    /// Frames of the log in `dir`, whose manifest is `manifest`.
    pub fn new(dir: &Path, manifest: &Manifest) -> Self {
        let width = manifest
            .cameras
            .iter()
            .find(|c| c.name == terra_log::STEREO_CAMERA)
            .map_or(0, |c| c.width_px as usize);
        LogFrames {
            dir: dir.to_owned(),
            manifest: manifest.clone(),
            params: default_params_for_width(width),
            matcher: None,
            matched: 0,
        }
    }

    /// The same with these matcher parameters for pairs without range.
    pub fn with_matcher(mut self, params: StereoParams) -> Self {
        self.params = params;
        self.matcher = None;
        self
    }

    /// Frames whose range came from matching their pair so far.
    pub fn matched_frames(&self) -> usize {
        self.matched
    }

    /// Range of a pair without one, `(h, w, 3)` in the left camera frame.
    fn match_range(
        &mut self,
        left_rgb: &Array3<u8>,
        right_rgb: &Array3<u8>,
    ) -> Result<Array3<f32>, String> {
        let info = self
            .manifest
            .cameras
            .iter()
            .find(|c| c.name == terra_log::STEREO_CAMERA)
            .ok_or("the manifest has no stereo camera")?;
        let baseline_m = info
            .stereo_baseline_m
            .ok_or("a right image but no stereo_baseline_m in the manifest")?;
        let calibration = StereoCalibration {
            fx_px: info.fx_px,
            fy_px: info.fy_px,
            cx_px: info.cx_px,
            cy_px: info.cy_px,
            baseline_m,
        };
        let (h, w, _) = left_rgb.dim();
        let matcher = match self.matcher.take() {
            Some(m) => m,
            None => StereoMatcher::new(self.params.clone()).map_err(|e| format!("matcher: {e}"))?,
        };
        let matcher = self.matcher.insert(matcher);
        let bytes = |rgb: &Array3<u8>| rgb.iter().copied().collect::<Vec<u8>>();
        let points = range_from_rgb_pair(
            matcher,
            &bytes(left_rgb),
            &bytes(right_rgb),
            w,
            h,
            &calibration,
            f64::INFINITY,
        )
        .map_err(|e| format!("matching the pair: {e}"))?;
        let flat: Vec<f32> = points.iter().flatten().copied().collect();
        Array3::from_shape_vec((h, w, 3), flat).map_err(|e| format!("range shape: {e}"))
    }
}

impl FrameSource for LogFrames {
    fn frame(&mut self, index: usize) -> Result<StereoFrame, FrameFetchError> {
        let pair = terra_log::read_stereo_pair(&self.dir, &self.manifest, index).map_err(|e| {
            let kind = match e {
                LogError::Missing { .. } => FrameFetchErrorKind::Missing,
                _ => FrameFetchErrorKind::Invalid,
            };
            FrameFetchError {
                index,
                kind,
                message: e.to_string(),
            }
        })?;
        let points_in_camera_m = match (pair.points_in_camera_m, &pair.right_rgb) {
            (Some(points), _) => points,
            (None, Some(right)) => {
                let points =
                    self.match_range(&pair.left_rgb, right)
                        .map_err(|message| FrameFetchError {
                            index,
                            kind: FrameFetchErrorKind::Invalid,
                            message: format!(
                                "{}: {message}",
                                terra_log::camera::stereo_right_path(&self.dir, index).display()
                            ),
                        })?;
                self.matched += 1;
                points
            }
            // read_stereo_pair returns a range whenever there is no right image.
            (None, None) => {
                return Err(FrameFetchError {
                    index,
                    kind: FrameFetchErrorKind::Missing,
                    message: "neither range nor a right image".to_owned(),
                });
            }
        };
        Ok(StereoFrame {
            left_rgb: pair.left_rgb,
            points_in_camera_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_log_events_are_time_ordered() -> Result<(), ProprioError> {
        let log = terra_log::sample::rover_log(3.0);
        let events = events_from_log(&log, None)?;
        assert_eq!(
            events.len(),
            log.odometry.as_ref().map_or(0, Vec::len)
                + log.stereo_frames.as_ref().map_or(0, Vec::len)
        );
        assert!(events.windows(2).all(|w| w[0].time() <= w[1].time()));
        Ok(())
    }

    #[test]
    fn missing_frame_is_a_dropped_frame() {
        let log = terra_log::sample::rover_log(1.0);
        let dir = std::env::temp_dir().join("terra_system_no_such_log_dir");
        let mut frames = LogFrames::new(&dir, &log.manifest);
        match frames.frame(3) {
            Err(e) => assert_eq!(e.index, 3),
            Ok(_) => panic!("a frame from a folder that does not exist"),
        }
    }
}
