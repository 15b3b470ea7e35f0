//! The slip-inducing behaviors of thesis 2.2.2.1 with their exact timings.
//!
//! * **Behavior 1, Incremental Slip** (20 s cycle): normal driving 11 s
//!   (all wheels 3 cm/s); 33 % slip 3 s (right-front 4.5 cm/s, others
//!   3 cm/s); 50 % slip 3 s (RF 4.5, others 2.25); 67 % slip 3 s (RF 4.5,
//!   others 1.5); repeat.
//! * **Behavior 2, Stop and Spin** (15 s cycle): normal driving 10 s; stop
//!   1 s (brake all wheels); spin 4 s (RF 3 cm/s, others braked); repeat.
//!
//! Speeds scale with `drive.speed_m_per_s` (3 cm/s in the thesis).

use terra_core::Timestamp;
use terra_log::{Behavior, BehaviorInterval, BehaviorState};

use crate::scenario::BehaviorKind;

/// What the rover's controller commands at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Behavior state.
    pub state: BehaviorState,
    /// Commanded rim speed of the right-front wheel, m/s.
    pub rf_rim_speed_m_per_s: f64,
    /// Commanded rim speed of the other three wheels, m/s (0 = braked).
    pub other_rim_speed_m_per_s: f64,
    /// Commanded right-front slip `1 - other / rf` (0 while driving or stopped, 1 spinning).
    pub commanded_slip: f64,
}

/// One state of a behavior's cycle: `(state, duration_s, rf speed factor, other speed factor)`.
type Phase = (BehaviorState, f64, f64, f64);

/// Behavior 1 (2.2.2.1).
pub const INCREMENTAL_SLIP: [Phase; 4] = [
    (BehaviorState::Drive, 11.0, 1.0, 1.0),
    (BehaviorState::Slip33, 3.0, 1.5, 1.0),
    (BehaviorState::Slip50, 3.0, 1.5, 0.75),
    (BehaviorState::Slip67, 3.0, 1.5, 0.5),
];

/// Behavior 2 (2.2.2.1).
pub const STOP_AND_SPIN: [Phase; 3] = [
    (BehaviorState::Drive, 10.0, 1.0, 1.0),
    (BehaviorState::Stop, 1.0, 0.0, 0.0),
    (BehaviorState::Spin, 4.0, 1.0, 0.0),
];

/// A behavior schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    kind: BehaviorKind,
    speed_m_per_s: f64,
}

impl Schedule {
    /// The schedule of `kind` at nominal rim speed `speed_m_per_s`.
    pub fn new(kind: BehaviorKind, speed_m_per_s: f64) -> Self {
        Schedule {
            kind,
            speed_m_per_s,
        }
    }

    fn phases(&self) -> &'static [Phase] {
        match self.kind {
            BehaviorKind::Normal => &[(BehaviorState::Drive, 1e9, 1.0, 1.0)],
            BehaviorKind::IncrementalSlip => &INCREMENTAL_SLIP,
            BehaviorKind::StopAndSpin => &STOP_AND_SPIN,
        }
    }

    /// The log's name of this behavior.
    pub fn behavior(&self) -> Behavior {
        match self.kind {
            BehaviorKind::Normal => Behavior::Normal,
            BehaviorKind::IncrementalSlip => Behavior::IncrementalSlip,
            BehaviorKind::StopAndSpin => Behavior::StopAndSpin,
        }
    }

    /// The command at `t_s` seconds after the start.
    ///
    /// ```
    /// use terra_sim::behavior::Schedule;
    /// use terra_sim::scenario::BehaviorKind;
    /// let s = Schedule::new(BehaviorKind::IncrementalSlip, 0.03);
    /// let c = s.command_at(18.0); // 67 % slip state
    /// assert!((c.commanded_slip - 2.0 / 3.0).abs() < 1e-12);
    /// assert!((c.rf_rim_speed_m_per_s - 0.045).abs() < 1e-12);
    /// ```
    pub fn command_at(&self, t_s: f64) -> Command {
        let phases = self.phases();
        let cycle: f64 = phases.iter().map(|p| p.1).sum();
        let mut tau = t_s.rem_euclid(cycle);
        for &(state, duration, rf, other) in phases {
            if tau < duration {
                return self.command(state, rf, other);
            }
            tau -= duration;
        }
        // Round-off at the cycle end: the first state.
        let (state, _, rf, other) = phases[0];
        self.command(state, rf, other)
    }

    fn command(&self, state: BehaviorState, rf: f64, other: f64) -> Command {
        let commanded_slip = if rf > 0.0 { 1.0 - other / rf } else { 0.0 };
        Command {
            state,
            rf_rim_speed_m_per_s: rf * self.speed_m_per_s,
            other_rim_speed_m_per_s: other * self.speed_m_per_s,
            commanded_slip,
        }
    }

    /// The behavior intervals covering `[0, end_s)`, for `behavior.csv`.
    pub fn intervals(&self, end: Timestamp) -> Vec<BehaviorInterval> {
        let phases = self.phases();
        let mut out = Vec::new();
        let mut start_s = 0.0;
        let end_s = end.as_secs_f64();
        'outer: loop {
            for &(state, duration, rf, other) in phases {
                let stop_s = (start_s + duration).min(end_s);
                let (a, b) = (
                    Timestamp::from_secs_f64(start_s),
                    Timestamp::from_secs_f64(stop_s),
                );
                if b > a {
                    out.push(BehaviorInterval {
                        start: a,
                        end: b,
                        behavior: self.behavior(),
                        state,
                        commanded_slip: self.command(state, rf, other).commanded_slip,
                    });
                }
                start_s += duration;
                if start_s >= end_s {
                    break 'outer;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incremental_slip_timings_match_behavior_1() {
        let s = Schedule::new(BehaviorKind::IncrementalSlip, 0.03);
        let at = |t| s.command_at(t);
        assert_eq!(at(10.99).state, BehaviorState::Drive);
        assert_eq!(at(11.01).state, BehaviorState::Slip33);
        assert_eq!(at(14.01).state, BehaviorState::Slip50);
        assert_eq!(at(17.01).state, BehaviorState::Slip67);
        assert_eq!(at(20.01).state, BehaviorState::Drive);
        assert!((at(15.0).other_rim_speed_m_per_s - 0.0225).abs() < 1e-12);
        assert!((at(15.0).commanded_slip - 0.5).abs() < 1e-12);
        assert!((at(12.0).commanded_slip - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn stop_and_spin_timings_match_behavior_2() {
        let s = Schedule::new(BehaviorKind::StopAndSpin, 0.03);
        assert_eq!(s.command_at(9.9).state, BehaviorState::Drive);
        let stop = s.command_at(10.5);
        assert_eq!(stop.state, BehaviorState::Stop);
        assert_eq!(stop.rf_rim_speed_m_per_s, 0.0);
        let spin = s.command_at(12.0);
        assert_eq!(spin.state, BehaviorState::Spin);
        assert_eq!(spin.commanded_slip, 1.0);
        assert_eq!(spin.other_rim_speed_m_per_s, 0.0);
        assert!((spin.rf_rim_speed_m_per_s - 0.03).abs() < 1e-12);
        assert_eq!(s.command_at(15.1).state, BehaviorState::Drive);
    }

    #[test]
    fn intervals_tile_the_log() {
        let s = Schedule::new(BehaviorKind::IncrementalSlip, 0.03);
        let iv = s.intervals(Timestamp::from_secs_f64(45.0));
        assert_eq!(iv.first().map(|i| i.start), Some(Timestamp::ZERO));
        assert_eq!(
            iv.last().map(|i| i.end),
            Some(Timestamp::from_secs_f64(45.0))
        );
        for w in iv.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
    }
}
