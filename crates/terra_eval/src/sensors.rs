//! **The sensor path**: everything here reads only `terra_log::SensorLog`
//! (what a real rover would have measured). Features come from here.

use terra_core::Timestamp;
use terra_log::{BehaviorInterval, BehaviorState, SensorLog, StreamKind};
use terra_signal::torque::{TorqueFeatures, features_from_samples, features_from_state};
use terra_signal::vibration::VibrationFeatures;

/// Why a segment or slip cycle has no features (never a NaN feature).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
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
/// `extractor`'s length from the start of the recording (a trailing partial
/// segment is dropped) and compute each segment's features in parallel.
///
/// Returns `None` when the log has no vibration stream.
pub fn vibration_segments(
    log: &SensorLog,
    extractor: &VibrationFeatures,
    segment_len: usize,
) -> Option<Vec<VibrationSegment>> {
    use rayon::prelude::*;
    let v = log.vibration.as_ref()?;
    let scale = v.full_scale / f64::from(i16::MAX);
    let segments = v
        .samples
        .par_chunks_exact(segment_len)
        .enumerate()
        .map(|(k, chunk)| {
            let start = v.time_of(k * segment_len);
            let end = v.time_of((k + 1) * segment_len);
            let features = if chunk.iter().all(|&s| s == 0) {
                Err(Unusable::Silent)
            } else {
                let x: Vec<f64> = chunk.iter().map(|&s| f64::from(s) * scale).collect();
                extractor
                    .features_from_segment(&x)
                    .map_err(|e| Unusable::Signal(e.to_string()))
            };
            VibrationSegment {
                start,
                end,
                features,
            }
        })
        .collect();
    Some(segments)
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

/// The 20 cm patches under the right-front wheel during `[from, to)`, as
/// the rover itself knows them: its (drifting) odometry pose, and the
/// wheel's contact point half a wheelbase ahead and half a track to the
/// right of the body origin (manifest geometry). Sorted, without repeats;
/// empty when the log has no odometry or geometry.
pub fn wheel_patches(
    log: &SensorLog,
    from: Timestamp,
    to: Timestamp,
) -> Vec<terra_core::grid::PatchIndex> {
    let (Some(odo), Some(wheelbase_m), Some(track_m)) = (
        log.odometry.as_deref(),
        log.manifest.rover.wheelbase_m,
        log.manifest.rover.track_m,
    ) else {
        return Vec::new();
    };
    let lo = odo.partition_point(|s| s.t < from);
    let hi = odo.partition_point(|s| s.t < to).max(lo);
    let mut patches: Vec<_> = odo[lo..hi]
        .iter()
        .map(|s| {
            let p = s
                .pose
                .point_in_world([0.5 * wheelbase_m, 0.5 * track_m, 0.0]);
            terra_core::grid::PatchIndex::from_position_m(p[0], p[1])
        })
        .collect();
    patches.sort_unstable();
    patches.dedup();
    patches
}
