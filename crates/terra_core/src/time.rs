//! Time stamps.

use serde::{Deserialize, Serialize};

/// Time since the start of a sensor log, in integer nanoseconds.
///
/// Integer nanoseconds keep event ordering exact (no float round-off when a
/// 44.1 kHz sample clock and a 26.7 Hz torque clock are merged).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
#[serde(transparent)]
pub struct Timestamp(pub i64);

impl Timestamp {
    /// The start of the log.
    pub const ZERO: Timestamp = Timestamp(0);

    /// From seconds; rounds to the nearest nanosecond.
    ///
    /// ```
    /// # use terra_core::Timestamp;
    /// assert_eq!(Timestamp::from_secs_f64(0.25), Timestamp(250_000_000));
    /// ```
    pub fn from_secs_f64(secs: f64) -> Self {
        Timestamp((secs * 1e9).round() as i64)
    }

    /// In seconds.
    pub fn as_secs_f64(self) -> f64 {
        // Divide (not multiply by 1e-9) so whole seconds convert exactly.
        self.0 as f64 / 1e9
    }

    /// In nanoseconds.
    pub fn as_nanos(self) -> i64 {
        self.0
    }
}

impl std::fmt::Display for Timestamp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.6} s", self.as_secs_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_round_trip() {
        for s in [0.0, 1e-9, 0.037_453_183, 333.0, -2.5] {
            let t = Timestamp::from_secs_f64(s);
            assert!((t.as_secs_f64() - s).abs() <= 1e-9);
        }
    }
}
