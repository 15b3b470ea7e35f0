//! Sample streams put back in time order before the learner reads them
//! (issue 16): duplicated and out-of-order timestamps.
//!
//! A stream is a list of samples **in arrival order**, each with its
//! timestamp. A live rover sees the same: a sample stamped earlier than one
//! it already has arrived late (a queue, a bus retry), and two samples
//! with one stamp are a clock stall or a sample delivered twice. The rule
//! is a **bounded reorder window** of `window_s` seconds
//! ([`DEFAULT_REORDER_WINDOW_S`], [`crate::learner::LearnerConfig::reorder_window_s`]):
//!
//! * a sample stamped no more than `window_s` before the newest sample that
//!   arrived before it is **put back in place** (counted in
//!   [`StreamRepair::reordered`]); a live learner would hold samples that
//!   long before using them;
//! * a sample stamped more than `window_s` before that newest sample is
//!   **dropped as late** ([`StreamRepair::late_dropped`]): its moment has
//!   passed;
//! * of the samples sharing one timestamp, the first to arrive is kept and
//!   the others are **dropped as duplicates**
//!   ([`StreamRepair::duplicates_dropped`]).
//!
//! The result is strictly increasing in time, which every reader of the
//! streams (`terra_log::samples_between_by`, the slip-cycle windows, the
//! pose history) assumes. A log in order is left exactly as it was.
//!
//! Stereo frames keep their index (it names their pixels), so
//! [`repair_log`] does not change `stereo_frames` but returns the frames
//! kept, in time order, for the learner's events.
//!
//! **Invariant:** sensors only; the repair of the same stream is the same.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use terra_core::Timestamp;
use terra_log::SensorLog;

/// The learner's default reorder window, s: a late sample within a second
/// of the newest is put back in place (the learner waits that long), a
/// later one is dropped.
pub const DEFAULT_REORDER_WINDOW_S: f64 = 1.0;

/// What repairing one stream did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamRepair {
    /// Samples in the stream as it arrived.
    pub samples: usize,
    /// Samples that arrived after a later-stamped one and were put back
    /// in time order (within the window).
    pub reordered: usize,
    /// Samples dropped because an earlier arrival had the same timestamp.
    pub duplicates_dropped: usize,
    /// Samples dropped because they arrived more than the window after a
    /// later-stamped one.
    pub late_dropped: usize,
}

impl StreamRepair {
    /// Whether anything was changed.
    pub fn changed(&self) -> bool {
        self.reordered + self.duplicates_dropped + self.late_dropped > 0
    }

    /// Samples kept.
    pub fn kept(&self) -> usize {
        self.samples - self.duplicates_dropped - self.late_dropped
    }
}

/// The window in whole nanoseconds (non-finite or negative: 0).
fn window_ns(window_s: f64) -> i64 {
    if window_s.is_finite() && window_s > 0.0 {
        // Saturating float-to-int conversion: a huge window is "forever".
        (window_s * 1e9) as i64
    } else {
        0
    }
}

/// Which samples of a stream in arrival order survive, and in what order:
/// indices into `times`, strictly increasing in time, plus the counts.
pub fn repair_order_indices(times: &[Timestamp], window_s: f64) -> (Vec<usize>, StreamRepair) {
    let w = window_ns(window_s);
    let mut repair = StreamRepair {
        samples: times.len(),
        ..StreamRepair::default()
    };
    let mut kept: Vec<usize> = Vec::with_capacity(times.len());
    let mut newest: Option<Timestamp> = None;
    for (i, &t) in times.iter().enumerate() {
        match newest {
            Some(n) if t.0 < n.0.saturating_sub(w) => {
                repair.late_dropped += 1;
                continue;
            }
            Some(n) if t < n => repair.reordered += 1,
            _ => {}
        }
        kept.push(i);
        newest = Some(newest.map_or(t, |n| n.max(t)));
    }
    // Stable: among equal timestamps the first arrival comes first.
    kept.sort_by_key(|&i| times[i]);
    let before = kept.len();
    kept.dedup_by_key(|i| times[*i]);
    repair.duplicates_dropped = before - kept.len();
    // A duplicate that also arrived late was counted as reordered; it is
    // a duplicate, not a sample put back.
    if repair.duplicates_dropped > 0 {
        let mut newest: Option<Timestamp> = None;
        let keep: std::collections::BTreeSet<usize> = kept.iter().copied().collect();
        repair.reordered = 0;
        for (i, &t) in times.iter().enumerate() {
            if !keep.contains(&i) {
                continue;
            }
            if newest.is_some_and(|n| t < n) {
                repair.reordered += 1;
            }
            newest = Some(newest.map_or(t, |n| n.max(t)));
        }
    }
    (kept, repair)
}

/// Repair `samples` (in arrival order) in place by the rule of the module
/// docs; `time` gives a sample's timestamp.
pub fn repair_order<T>(
    samples: &mut Vec<T>,
    time: impl Fn(&T) -> Timestamp,
    window_s: f64,
) -> StreamRepair {
    let times: Vec<Timestamp> = samples.iter().map(&time).collect();
    let (order, repair) = repair_order_indices(&times, window_s);
    if !repair.changed() {
        return repair;
    }
    let mut slots: Vec<Option<T>> = std::mem::take(samples).into_iter().map(Some).collect();
    *samples = order.iter().filter_map(|&i| slots[i].take()).collect();
    repair
}

/// A log's streams after [`repair_log`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogRepair {
    /// Per stream (`odometry`, `torque`, `sinkage_abs`, `stereo_frames`):
    /// what was done; streams the log lacks are absent.
    pub streams: BTreeMap<String, StreamRepair>,
    /// The stereo frames kept, `(index, time)` in time order.
    pub stereo_frames: Vec<(usize, Timestamp)>,
}

/// Repair the streams the learner reads: odometry, torque and belly
/// sinkage in place, stereo frame times into [`LogRepair::stereo_frames`]
/// (the log's list is left as it is: a frame's index names its pixels).
pub fn repair_log(log: &mut SensorLog, window_s: f64) -> LogRepair {
    let mut out = LogRepair::default();
    if let Some(s) = log.odometry.as_mut() {
        out.streams
            .insert("odometry".into(), repair_order(s, |p| p.t, window_s));
    }
    if let Some(s) = log.torque.as_mut() {
        out.streams
            .insert("torque".into(), repair_order(s, |p| p.t, window_s));
    }
    if let Some(s) = log.sinkage_abs.as_mut() {
        out.streams
            .insert("sinkage_abs".into(), repair_order(s, |p| p.t, window_s));
    }
    if let Some(times) = &log.stereo_frames {
        let (order, repair) = repair_order_indices(times, window_s);
        out.stereo_frames = order.into_iter().map(|k| (k, times[k])).collect();
        out.streams.insert("stereo_frames".into(), repair);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ts(v: &[f64]) -> Vec<Timestamp> {
        v.iter().map(|&s| Timestamp::from_secs_f64(s)).collect()
    }

    #[test]
    fn in_order_is_untouched() {
        let t = ts(&[0.0, 0.1, 0.2, 0.3]);
        let (order, r) = repair_order_indices(&t, 1.0);
        assert_eq!(order, vec![0, 1, 2, 3]);
        assert!(!r.changed());
        assert_eq!(r.kept(), 4);
    }

    #[test]
    fn late_within_window_is_put_back_and_beyond_is_dropped() {
        // 0.05 arrives after 0.3 (0.25 s late): back in place. 0.1 arrives
        // after 2.0 (1.9 s late, window 1 s): dropped.
        let t = ts(&[0.0, 0.2, 0.3, 0.05, 1.0, 2.0, 0.1, 2.1]);
        let (order, r) = repair_order_indices(&t, 1.0);
        assert_eq!(order, vec![0, 3, 1, 2, 4, 5, 7]);
        assert_eq!(r.reordered, 1);
        assert_eq!(r.late_dropped, 1);
        assert_eq!(r.duplicates_dropped, 0);
        let kept: Vec<Timestamp> = order.iter().map(|&i| t[i]).collect();
        assert!(kept.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn duplicates_keep_the_first_arrival() {
        let mut v: Vec<(Timestamp, u8)> = ts(&[0.0, 0.1, 0.1, 0.2, 0.1])
            .into_iter()
            .zip([1, 2, 3, 4, 5])
            .collect();
        let r = repair_order(&mut v, |s| s.0, 1.0);
        assert_eq!(v.iter().map(|s| s.1).collect::<Vec<_>>(), vec![1, 2, 4]);
        assert_eq!(r.duplicates_dropped, 2);
        assert_eq!(r.reordered, 0, "{r:?}");
        assert_eq!(r.kept(), 3);
    }

    #[test]
    fn a_zero_window_drops_every_late_sample() {
        let t = ts(&[0.0, 0.2, 0.1, 0.3]);
        let (order, r) = repair_order_indices(&t, 0.0);
        assert_eq!(order, vec![0, 1, 3]);
        assert_eq!(r.late_dropped, 1);
        let (_, r) = repair_order_indices(&t, f64::NAN);
        assert_eq!(r.late_dropped, 1);
    }
}
