//! Torque features (thesis 2.2.2.2, eqs. 2-3 to 2-7).
//!
//! For each high-slip state of a slip cycle (the 67 % state of Incremental
//! Slip, the spin state of Stop and Spin), the wheel torque sampled at
//! 26.7 Hz over the state's **second half** (after the transient) is
//! summarised by its mean, standard deviation (n − 1 normalisation, eq. 2-4),
//! maximum, minimum and range.
//!
//! The printed index bounds of eqs. 2-3 to 2-6 differ by one sample between
//! the mean and the extrema; here every statistic uses the same samples: those
//! with time stamp `t >= (t0 + t1) / 2` and `t <= t1`.

use crate::{Result, SignalError, check_finite};

/// Number of torque features.
pub const TORQUE_FEATURE_COUNT: usize = 5;

/// Minimum samples in a half state for a standard deviation.
pub const MIN_SAMPLES: usize = 2;

/// The five torque features of one slip cycle, N m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueFeatures {
    /// Mean torque (eq. 2-3), N m.
    pub mean_nm: f64,
    /// Sample standard deviation (eq. 2-4), N m.
    pub std_nm: f64,
    /// Maximum (eq. 2-5), N m.
    pub max_nm: f64,
    /// Minimum (eq. 2-6), N m.
    pub min_nm: f64,
    /// Range, max − min (eq. 2-7), N m.
    pub range_nm: f64,
}

impl TorqueFeatures {
    /// As a feature vector `[mean, std, max, min, range]`.
    pub fn to_array(&self) -> [f64; TORQUE_FEATURE_COUNT] {
        [
            self.mean_nm,
            self.std_nm,
            self.max_nm,
            self.min_nm,
            self.range_nm,
        ]
    }
}

/// Features of the samples `torque_nm` taken at `times_s` inside the state
/// interval `[t0_s, t1_s]`: only the second half of the interval is used.
///
/// # Errors
/// [`SignalError::TooShort`] when fewer than [`MIN_SAMPLES`] samples fall in
/// the second half (a dropped or too-short state), [`SignalError::NonFinite`]
/// for NaN/inf torque, [`SignalError::InvalidConfig`] for mismatched lengths
/// or an empty interval.
///
/// # Example
/// ```
/// use terra_signal::torque::features_from_state;
/// let t: Vec<f64> = (0..27).map(|k| k as f64 / 26.7).collect();
/// let tau: Vec<f64> = t.iter().map(|&s| if s < 0.5 { 0.0 } else { 2.0 + (s * 40.0).sin() * 0.1 }).collect();
/// let f = features_from_state(&t, &tau, 0.0, 1.0)?;
/// assert!((f.mean_nm - 2.0).abs() < 0.1 && f.range_nm <= 0.2);
/// # Ok::<(), terra_signal::SignalError>(())
/// ```
pub fn features_from_state(
    times_s: &[f64],
    torque_nm: &[f64],
    t0_s: f64,
    t1_s: f64,
) -> Result<TorqueFeatures> {
    if times_s.len() != torque_nm.len() {
        return Err(SignalError::InvalidConfig(format!(
            "{} time stamps but {} torque samples",
            times_s.len(),
            torque_nm.len()
        )));
    }
    if t1_s.partial_cmp(&t0_s) != Some(std::cmp::Ordering::Greater) {
        return Err(SignalError::InvalidConfig(format!(
            "empty state interval [{t0_s}, {t1_s}] s"
        )));
    }
    let mid_s = 0.5 * (t0_s + t1_s);
    let half: Vec<f64> = times_s
        .iter()
        .zip(torque_nm)
        .filter(|(t, _)| **t >= mid_s && **t <= t1_s)
        .map(|(_, v)| *v)
        .collect();
    features_from_samples(&half)
}

/// Features of samples already restricted to the second half of a state.
///
/// # Errors
/// As [`features_from_state`].
pub fn features_from_samples(torque_nm: &[f64]) -> Result<TorqueFeatures> {
    if torque_nm.len() < MIN_SAMPLES {
        return Err(SignalError::TooShort {
            len: torque_nm.len(),
            needed: MIN_SAMPLES,
            what: "torque half-state",
        });
    }
    check_finite(torque_nm)?;
    let n = torque_nm.len() as f64;
    let mean_nm = torque_nm.iter().sum::<f64>() / n;
    let var = torque_nm.iter().map(|v| (v - mean_nm).powi(2)).sum::<f64>() / (n - 1.0);
    let max_nm = torque_nm.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min_nm = torque_nm.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(TorqueFeatures {
        mean_nm,
        std_nm: var.sqrt(),
        max_nm,
        min_nm,
        range_nm: max_nm - min_nm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uses_only_the_second_half() -> Result<()> {
        let t: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
        let tau: Vec<f64> = t.iter().map(|&s| if s < 1.0 { 100.0 } else { s }).collect();
        let f = features_from_state(&t, &tau, 0.0, 2.0)?;
        assert!((f.min_nm - 1.0).abs() < 1e-12 && (f.max_nm - 2.0).abs() < 1e-12);
        assert!((f.mean_nm - 1.5).abs() < 1e-12);
        // Sample std of 1.0, 1.1, ..., 2.0 (11 points, step 0.1).
        let expected = (0..11).map(|k| (k as f64 * 0.1 - 0.5).powi(2)).sum::<f64>() / 10.0;
        assert!((f.std_nm - expected.sqrt()).abs() < 1e-12);
        assert!((f.range_nm - 1.0).abs() < 1e-12);
        Ok(())
    }

    #[test]
    fn bad_input_is_reported() {
        assert!(matches!(
            features_from_samples(&[1.0]),
            Err(SignalError::TooShort { .. })
        ));
        assert!(matches!(
            features_from_samples(&[1.0, f64::INFINITY]),
            Err(SignalError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            features_from_state(&[0.0], &[], 0.0, 1.0),
            Err(SignalError::InvalidConfig(_))
        ));
        assert!(matches!(
            features_from_state(&[0.0], &[1.0], 1.0, 1.0),
            Err(SignalError::InvalidConfig(_))
        ));
    }
}
