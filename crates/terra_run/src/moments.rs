//! When to take map pictures and how far the rover has driven: the
//! moments of Figs. 5-12 to 5-14 ([`THESIS_MOMENTS`]), which frames get
//! map images ([`snapshot_frames`]), distance travelled by odometry
//! ([`OdometryDistance`]).

use std::collections::BTreeSet;

use serde::Serialize;
use terra_core::Timestamp;
use terra_log::PoseSample;

/// One still frame of the thesis's 5.2 run (Figs. 5-12 to 5-14).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisMoment {
    /// Figure number.
    pub figure: &'static str,
    /// Time since the start of the traverse, s.
    pub time_s: f64,
    /// Distance travelled the thesis reports at that time, m.
    pub distance_m: f64,
}

/// The moments of Figs. 5-12, 5-13 and 5-14 (5.2.4).
pub const THESIS_MOMENTS: [ThesisMoment; 3] = [
    ThesisMoment {
        figure: "5-12",
        time_s: 5.0,
        distance_m: 0.13,
    },
    ThesisMoment {
        figure: "5-13",
        time_s: 129.0,
        distance_m: 3.4,
    },
    ThesisMoment {
        figure: "5-14",
        time_s: 226.5,
        distance_m: 6.02,
    },
];

/// Index of the frame whose time is nearest `time_s` (seconds since the
/// first frame time `start`); `None` without frames. Ties go to the earlier frame.
pub fn nearest_frame(times: &[Timestamp], start: Timestamp, time_s: f64) -> Option<usize> {
    times
        .iter()
        .enumerate()
        .map(|(k, t)| (k, (t.as_secs_f64() - start.as_secs_f64() - time_s).abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// The frame standing for each moment: the frame nearest to it, if that
/// lies within one mean frame period (a traverse shorter than a moment has
/// no frame for it).
pub fn moment_frames(
    times: &[Timestamp],
    start: Timestamp,
    moments_s: &[f64],
) -> Vec<(f64, usize)> {
    // The mean frame period (0.66 Hz in the thesis, 1.5 s).
    let period_s = match (times.first(), times.last()) {
        (Some(a), Some(b)) if times.len() > 1 => {
            (b.as_secs_f64() - a.as_secs_f64()) / (times.len() - 1) as f64
        }
        _ => f64::INFINITY,
    };
    moments_s
        .iter()
        .filter_map(|&m| {
            let k = nearest_frame(times, start, m)?;
            let dt = (times[k].as_secs_f64() - start.as_secs_f64() - m).abs();
            (dt <= period_s).then_some((m, k))
        })
        .collect()
}

/// The frames of `times` a learner using every `range_every`-th pair
/// fetches (`terra_system::learner::LearnerConfig::range_every`): their
/// indices into `times` and their times.
pub fn used_frames(times: &[Timestamp], range_every: usize) -> (Vec<usize>, Vec<Timestamp>) {
    times
        .iter()
        .enumerate()
        .filter(|&(k, _)| terra_system::learner::frame_is_used(k, range_every))
        .map(|(k, t)| (k, *t))
        .unzip()
}

/// The frames that get map images: every `every`-th frame (none when
/// `every == 0`), the frames nearest to `moments_s` (seconds since `start`)
/// that lie within one frame period of them, and the last frame.
pub fn snapshot_frames(
    times: &[Timestamp],
    start: Timestamp,
    every: usize,
    moments_s: &[f64],
) -> BTreeSet<usize> {
    let mut out = BTreeSet::new();
    if times.is_empty() {
        return out;
    }
    if every > 0 {
        out.extend((0..times.len()).step_by(every));
    }
    out.extend(
        moment_frames(times, start, moments_s)
            .into_iter()
            .map(|(_, k)| k),
    );
    out.insert(times.len() - 1);
    out
}

/// Distance travelled along a pose series, as a function of time:
/// the cumulative horizontal path length, m.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryDistance {
    times: Vec<Timestamp>,
    cumulative_m: Vec<f64>,
}

impl OdometryDistance {
    /// From poses (odometry or, on the evaluation side, true poses);
    /// samples out of time order or with non-finite positions are skipped.
    pub fn new(poses: &[PoseSample]) -> Self {
        let mut times = Vec::with_capacity(poses.len());
        let mut cumulative_m = Vec::with_capacity(poses.len());
        let mut last: Option<(Timestamp, [f64; 3])> = None;
        let mut total = 0.0;
        for p in poses {
            let pos = p.pose.position_m;
            if !pos.iter().all(|v| v.is_finite()) {
                continue;
            }
            if let Some((t0, p0)) = last {
                if p.t < t0 {
                    continue;
                }
                total += (pos[0] - p0[0]).hypot(pos[1] - p0[1]);
            }
            last = Some((p.t, pos));
            times.push(p.t);
            cumulative_m.push(total);
        }
        OdometryDistance {
            times,
            cumulative_m,
        }
    }

    /// Distance travelled up to time `t`, m (0 before the first pose).
    pub fn at(&self, t: Timestamp) -> f64 {
        let n = self.times.partition_point(|x| *x <= t);
        if n == 0 {
            0.0
        } else {
            self.cumulative_m[n - 1]
        }
    }

    /// Total distance, m.
    pub fn total_m(&self) -> f64 {
        self.cumulative_m.last().copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terra_core::frames::Pose;

    fn ts(s: f64) -> Timestamp {
        Timestamp::from_secs_f64(s)
    }

    #[test]
    fn snapshots_take_every_nth_the_thesis_moments_and_the_last_frame() {
        let times: Vec<Timestamp> = (0..200).map(|k| ts(1.5 * k as f64)).collect();
        let s = snapshot_frames(&times, ts(0.0), 50, &[5.0, 129.0, 226.5, 1000.0]);
        // 5.0 s -> frame 3 (4.5 s); 129 s -> 86; 226.5 s -> 151; 1000 s is past the end.
        let want: BTreeSet<usize> = [0, 3, 50, 86, 100, 150, 151, 199].into_iter().collect();
        assert_eq!(s, want);
        assert!(snapshot_frames(&[], ts(0.0), 10, &[5.0]).is_empty());
        assert_eq!(nearest_frame(&times, ts(0.0), -3.0), Some(0));
    }

    #[test]
    fn distance_is_cumulative_path_length_and_skips_bad_samples() {
        let pose = |t: f64, x: f64, y: f64| PoseSample {
            t: ts(t),
            pose: Pose {
                position_m: [x, y, 0.0],
                ..Pose::default()
            },
        };
        let d = OdometryDistance::new(&[
            pose(0.0, 0.0, 0.0),
            pose(1.0, 3.0, 4.0),
            pose(2.0, f64::NAN, 0.0),
            pose(3.0, 3.0, 5.0),
        ]);
        assert_eq!(d.at(ts(-1.0)), 0.0);
        assert!((d.at(ts(1.5)) - 5.0).abs() < 1e-12);
        assert!((d.total_m() - 6.0).abs() < 1e-12);
    }
}
