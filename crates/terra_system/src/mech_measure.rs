//! Measurements for mechanical terrain characterization (thesis 4.3,
//! 5.2.2.2): steady-state wheel torque and sinkage extracted from the
//! sensor part of a log, in the form `terra_mech`'s bound estimators take.
//!
//! * Rover (Incremental Slip, 4.3.2 / 5.2.2.2): one measurement per slip
//!   cycle from the **second half** of the chosen slip state (`slip_50` for
//!   Ch. 4, `slip_67` for Ch. 5), so sinkage and torque have settled:
//!   [`slip_state_measurements`].
//! * Testbed (4.3.1): runs grouped by terrain and load, each group split
//!   into its two commanded slips, and the **median** steady-state torque,
//!   sinkage and drawbar pull of each slip level: [`testbed_cases`]; the
//!   relative sinkage for BRS is the high-slip minus the low-slip sinkage.
//!
//! Dropped data is explicit: a belly-camera frame without a measurement is
//! a NaN row in `sinkage_abs` (read as `None`); a window with no sinkage or
//! no torque gives [`CycleOutcome::NoMeasurement`] with the reason, never
//! a number.
//!
//! **Invariant:** reads only `terra_log::SensorLog`, never `GroundTruth`.

use serde::{Deserialize, Serialize};
use terra_core::{TerrainClass, Timestamp};
use terra_log::{BehaviorState, RIGHT_FRONT, SensorLog};
use terra_mech::{AbsoluteSinkageMeasurement, RelativeSinkageMeasurement, SlipMeasurement};
use thiserror::Error;

/// Fraction of a slip state skipped before the steady-state window: the
/// thesis used the second half of the 3 s state (4.3.2).
pub const ROVER_SETTLE_FRACTION: f64 = 0.5;

/// Fraction of a testbed run skipped as the start-up transient (the wheel
/// sinks in and torque rises over the first few centimetres of the bin).
pub const TESTBED_SETTLE_FRACTION: f64 = 0.25;

/// What keeps a log from yielding measurements at all.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MeasureError {
    /// A stream the extraction needs is not in the log.
    #[error(
        "the sensor log has no {stream} stream, which {purpose} needs; record it or use a log that has it"
    )]
    MissingStream {
        /// Stream name as in the manifest.
        stream: &'static str,
        /// What it is needed for.
        purpose: &'static str,
    },
    /// The rover's static right-front wheel load is not in the manifest.
    #[error(
        "the manifest gives no static right-front wheel load (rover.static_wheel_load_n); \
         the bounds need the vertical load W"
    )]
    MissingWheelLoad,
    /// The state asked for is not a slip state with a fixed commanded slip.
    #[error("{state} is not an Incremental Slip state (slip_33, slip_50, slip_67)")]
    NotASlipState {
        /// The offending state.
        state: BehaviorState,
    },
}

/// `Result` with [`MeasureError`].
pub type Result<T, E = MeasureError> = std::result::Result<T, E>;

/// Why a window gave no measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissingData {
    /// No torque sample in the window.
    NoTorque,
    /// Every belly-camera frame in the window lacks a sinkage measurement
    /// (or there is none).
    NoSinkage,
}

/// A measurement, or an explicit statement that the data was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum CycleOutcome {
    /// Steady-state torque, load, sinkage and slip.
    Measured(AbsoluteSinkageMeasurement),
    /// No measurement could be made.
    NoMeasurement {
        /// Why.
        reason: MissingData,
    },
}

impl CycleOutcome {
    /// The measurement, if any.
    pub fn measurement(&self) -> Option<&AbsoluteSinkageMeasurement> {
        match self {
            CycleOutcome::Measured(m) => Some(m),
            CycleOutcome::NoMeasurement { .. } => None,
        }
    }
}

/// One slip cycle's steady-state window and what was measured in it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlipCycleMeasurement {
    /// Start of the steady-state window (second half of the state), ns.
    pub start: Timestamp,
    /// End of the window (end of the state).
    pub end: Timestamp,
    /// The slip state measured.
    pub state: BehaviorState,
    /// Commanded right-front slip of the state.
    pub commanded_slip: f64,
    /// The rover's own estimate (odometry) of the right-front wheel's
    /// position in the world frame at the middle of the window, `[x, y]` m;
    /// `None` without odometry.
    pub wheel_position_m: Option<[f64; 2]>,
    /// Torque samples in the window.
    pub torque_samples: usize,
    /// Belly-camera frames in the window with a sinkage measurement.
    pub sinkage_samples: usize,
    /// Belly-camera frames in the window without one (NaN rows).
    pub sinkage_gaps: usize,
    /// The measurement (medians over the window), or why there is none.
    pub outcome: CycleOutcome,
}

/// Median of finite values; `None` if there are none.
pub fn median(values: &mut [f64]) -> Option<f64> {
    let mut n = 0;
    for i in 0..values.len() {
        if values[i].is_finite() {
            values.swap(n, i);
            n += 1;
        }
    }
    let v = &mut values[..n];
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let h = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[h]
    } else {
        0.5 * (v[h - 1] + v[h])
    })
}

fn in_window<T>(
    samples: &[T],
    t: impl Fn(&T) -> Timestamp,
    from: Timestamp,
    to: Timestamp,
) -> &[T] {
    &samples[terra_log::samples_between_by(samples, t, from, to)]
}

fn lerp_time(from: Timestamp, to: Timestamp, fraction: f64) -> Timestamp {
    let a = from.as_secs_f64();
    Timestamp::from_secs_f64(a + fraction * (to.as_secs_f64() - a))
}

/// Window statistics: (median torque, torque count, median sinkage,
/// sinkage count, gap count).
fn window_stats(
    log: &SensorLog,
    from: Timestamp,
    to: Timestamp,
) -> (Option<f64>, usize, Option<f64>, usize, usize) {
    let torque = log.torque.as_deref().unwrap_or_default();
    let mut tq: Vec<f64> = in_window(torque, |s| s.t, from, to)
        .iter()
        .map(|s| s.torque_nm)
        .collect();
    let sinkage = log.sinkage_abs.as_deref().unwrap_or_default();
    let rows = in_window(sinkage, |s| s.t, from, to);
    let mut z: Vec<f64> = rows.iter().filter_map(|s| s.sinkage_m).collect();
    let gaps = rows.len() - z.len();
    let (nt, nz) = (tq.len(), z.len());
    (median(&mut tq), nt, median(&mut z), nz, gaps)
}

/// Steady-state measurements of every `state` interval of an Incremental
/// Slip log (4.3.2: `Slip50`; 5.2.2.2: `Slip67`), in time order. The load
/// is the rover's static right-front wheel load (the rover has no load
/// sensor; the thesis did the same).
///
/// # Errors
/// [`MeasureError`] when the log lacks `behavior`, `torque` or
/// `sinkage_abs`, or the static load; a window without data is a
/// [`CycleOutcome::NoMeasurement`], not an error.
///
/// # Example
/// ```
/// use terra_log::BehaviorState;
/// use terra_system::mech_measure::{slip_state_measurements, MeasureError};
/// let log = terra_log::sample::rover_log(30.0);
/// // The synthetic sample log has no Incremental Slip behavior stream
/// // with sinkage, so either no cycles or a clear error:
/// match slip_state_measurements(&log, BehaviorState::Slip50) {
///     Ok(cycles) => assert!(cycles.iter().all(|c| c.commanded_slip == 0.5)),
///     Err(e) => println!("{e}"),
/// }
/// # Ok::<(), MeasureError>(())
/// ```
pub fn slip_state_measurements(
    log: &SensorLog,
    state: BehaviorState,
) -> Result<Vec<SlipCycleMeasurement>> {
    if !matches!(
        state,
        BehaviorState::Slip33 | BehaviorState::Slip50 | BehaviorState::Slip67
    ) {
        return Err(MeasureError::NotASlipState { state });
    }
    let purpose = "steady-state slip measurement";
    let behavior = log.behavior.as_deref().ok_or(MeasureError::MissingStream {
        stream: "behavior",
        purpose,
    })?;
    need_torque_and_sinkage(log, purpose)?;
    let rover = &log.manifest.rover;
    let load_n = rover
        .static_wheel_load_n
        .map(|w| w[RIGHT_FRONT])
        .filter(|w| w.is_finite() && *w > 0.0)
        .ok_or(MeasureError::MissingWheelLoad)?;
    let offset = rover.wheel_in_rover_m(RIGHT_FRONT).unwrap_or([0.0; 3]);
    let odometry = log.odometry.as_deref();
    let mut out = Vec::new();
    for interval in behavior.iter().filter(|b| b.state == state) {
        let start = lerp_time(interval.start, interval.end, ROVER_SETTLE_FRACTION);
        let end = interval.end;
        let (torque, nt, sinkage, nz, gaps) = window_stats(log, start, end);
        let mid = lerp_time(start, end, 0.5);
        let wheel_position_m = odometry.and_then(|o| {
            let k = o
                .partition_point(|s| s.t < mid)
                .min(o.len().checked_sub(1)?);
            let p = o[k].pose.point_in_world(offset);
            Some([p[0], p[1]])
        });
        let outcome = match (torque, sinkage) {
            (None, _) => CycleOutcome::NoMeasurement {
                reason: MissingData::NoTorque,
            },
            (_, None) => CycleOutcome::NoMeasurement {
                reason: MissingData::NoSinkage,
            },
            (Some(torque_nm), Some(sinkage_m)) => {
                CycleOutcome::Measured(AbsoluteSinkageMeasurement {
                    torque_nm,
                    load_n,
                    sinkage_m,
                    slip: interval.commanded_slip,
                })
            }
        };
        out.push(SlipCycleMeasurement {
            start,
            end,
            state,
            commanded_slip: interval.commanded_slip,
            wheel_position_m,
            torque_samples: nt,
            sinkage_samples: nz,
            sinkage_gaps: gaps,
            outcome,
        });
    }
    Ok(out)
}

/// The runs of one terrain/load/slip level and their pooled medians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunGroup {
    /// Run ids in the group (run table order).
    pub run_ids: Vec<u32>,
    /// Median commanded slip of the runs.
    pub commanded_slip: f64,
    /// Median steady-state torque \[N m\] (`None`: no samples).
    pub torque_nm: Option<f64>,
    /// Median steady-state absolute sinkage \[m\] (`None`: no measurement).
    pub sinkage_m: Option<f64>,
    /// Median steady-state drawbar pull from the testbed's force sensor
    /// \[N\] (`None`: no stream or no samples).
    pub drawbar_pull_n: Option<f64>,
}

/// One terrain/load combination of the testbed (4.3.1) at two slips.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestbedCase {
    /// Terrain in the bin.
    pub terrain: TerrainClass,
    /// Vertical load \[N\].
    pub load_n: f64,
    /// The lower commanded slip's runs.
    pub low: RunGroup,
    /// The higher commanded slip's runs.
    pub high: RunGroup,
}

impl TestbedCase {
    /// `terrain@load`, e.g. `modeling_clay 53.2 N`.
    pub fn label(&self) -> String {
        format!("{} {:.1} N", self.terrain.name(), self.load_n)
    }

    /// Relative sinkage z(high) - z(low) \[m\] (4.3.1).
    pub fn relative_sinkage_m(&self) -> Option<f64> {
        Some(self.high.sinkage_m? - self.low.sinkage_m?)
    }

    /// The high-slip measurement for CRAS and BAS.
    ///
    /// # Errors
    /// [`MissingData`] when torque or sinkage is absent.
    pub fn absolute_high(&self) -> std::result::Result<AbsoluteSinkageMeasurement, MissingData> {
        Ok(AbsoluteSinkageMeasurement {
            torque_nm: self.high.torque_nm.ok_or(MissingData::NoTorque)?,
            load_n: self.load_n,
            sinkage_m: self.high.sinkage_m.ok_or(MissingData::NoSinkage)?,
            slip: self.high.commanded_slip,
        })
    }

    /// The two-slip measurement for BRS (DP/W bounded at the high slip).
    ///
    /// # Errors
    /// [`MissingData`] when a torque or sinkage is absent.
    pub fn relative(&self) -> std::result::Result<RelativeSinkageMeasurement, MissingData> {
        let slip = |g: &RunGroup| -> std::result::Result<SlipMeasurement, MissingData> {
            Ok(SlipMeasurement {
                slip: g.commanded_slip,
                torque_nm: g.torque_nm.ok_or(MissingData::NoTorque)?,
                load_n: self.load_n,
            })
        };
        Ok(RelativeSinkageMeasurement {
            first: slip(&self.low)?,
            second: slip(&self.high)?,
            relative_sinkage_m: self.relative_sinkage_m().ok_or(MissingData::NoSinkage)?,
        })
    }

    /// Measured DP/W at the high slip (force sensor / load).
    pub fn measured_dp_per_w(&self) -> Option<f64> {
        Some(self.high.drawbar_pull_n? / self.load_n)
    }
}

/// The torque and absolute sinkage streams every measurement reads.
fn need_torque_and_sinkage(log: &SensorLog, purpose: &'static str) -> Result<()> {
    for (stream, present) in [
        ("torque", log.torque.is_some()),
        ("sinkage_abs", log.sinkage_abs.is_some()),
    ] {
        if !present {
            return Err(MeasureError::MissingStream { stream, purpose });
        }
    }
    Ok(())
}

/// The testbed's terrain/load combinations at two slips each, with median
/// steady-state torque, sinkage and drawbar pull (4.3.1), in run-table
/// order of first appearance. A combination run at a single commanded slip
/// is left out (it has no low/high pair).
///
/// # Errors
/// [`MeasureError::MissingStream`] without `torque` or `sinkage_abs`.
pub fn testbed_cases(log: &SensorLog) -> Result<Vec<TestbedCase>> {
    let purpose = "testbed measurement";
    need_torque_and_sinkage(log, purpose)?;
    let runs = &log.manifest.runs;
    let mut keys: Vec<(TerrainClass, f64)> = Vec::new();
    for r in runs {
        if !keys.contains(&(r.terrain, r.vertical_load_n)) {
            keys.push((r.terrain, r.vertical_load_n));
        }
    }
    let mut cases = Vec::new();
    for (terrain, load_n) in keys {
        let mut group: Vec<&terra_log::TestbedRun> = runs
            .iter()
            .filter(|r| r.terrain == terrain && r.vertical_load_n == load_n)
            .collect();
        group.sort_by(|a, b| a.commanded_slip.total_cmp(&b.commanded_slip));
        if group.len() < 2 {
            continue;
        }
        // Split the sorted slips at their largest gap: the two slip levels.
        let split = (1..group.len())
            .max_by(|&i, &j| {
                let gi = group[i].commanded_slip - group[i - 1].commanded_slip;
                let gj = group[j].commanded_slip - group[j - 1].commanded_slip;
                gi.total_cmp(&gj)
            })
            .unwrap_or(1); // Invariant: group.len() >= 2, so the range is non-empty.
        let (low, high) = group.split_at(split);
        cases.push(TestbedCase {
            terrain,
            load_n,
            low: run_group(log, low),
            high: run_group(log, high),
        });
    }
    Ok(cases)
}

fn run_group(log: &SensorLog, runs: &[&terra_log::TestbedRun]) -> RunGroup {
    let (mut tq, mut z, mut dp, mut slips) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let torque = log.torque.as_deref().unwrap_or_default();
    let sinkage = log.sinkage_abs.as_deref().unwrap_or_default();
    let pull = log.drawbar_pull.as_deref().unwrap_or_default();
    let mut ids: Vec<u32> = Vec::new();
    for r in runs {
        ids.push(r.run_id);
        slips.push(r.commanded_slip);
        let from = lerp_time(r.start, r.end, TESTBED_SETTLE_FRACTION);
        tq.extend(
            in_window(torque, |s| s.t, from, r.end)
                .iter()
                .map(|s| s.torque_nm),
        );
        z.extend(
            in_window(sinkage, |s| s.t, from, r.end)
                .iter()
                .filter_map(|s| s.sinkage_m),
        );
        dp.extend(
            in_window(pull, |s| s.t, from, r.end)
                .iter()
                .map(|s| s.force_n),
        );
    }
    ids.sort_unstable();
    RunGroup {
        run_ids: ids,
        commanded_slip: median(&mut slips).unwrap_or(f64::NAN),
        torque_nm: median(&mut tq),
        sinkage_m: median(&mut z),
        drawbar_pull_n: median(&mut dp),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_skips_non_finite() {
        assert_eq!(median(&mut [3.0, f64::NAN, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&mut [f64::NAN]), None);
        assert_eq!(median(&mut []), None);
    }

    #[test]
    fn drive_is_not_a_slip_state() {
        let log = terra_log::sample::rover_log(5.0);
        assert!(matches!(
            slip_state_measurements(&log, BehaviorState::Drive),
            Err(MeasureError::NotASlipState { .. })
        ));
    }
}
