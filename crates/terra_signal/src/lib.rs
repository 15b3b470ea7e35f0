//! # terra_signal — proprioceptive features
//!
//! Brief overview: turns raw proprioceptive signals into the feature vectors
//! the Chapter 2 classifiers consume. It sits between the sensor log
//! (`terra_log`) and the classifiers (`terra_learn`) in the data flow and
//! does no I/O.
//!
//! * [`welch`] — Welch's power spectral density with MATLAB
//!   `pwelch(x, [], [], nfft)` semantics (eight Hamming sub-windows, 50 %
//!   overlap, segments wrapped to the FFT length, one-sided), which is what
//!   the thesis ran (Table E-1).
//! * [`vibration`] — the log-PSD vibration features of 2.1.2.1
//!   (eqs. 2-1, 2-2): 558 features from 0 to 12 kHz at 44.1 kHz.
//! * [`torque`] — the torque features of 2.2.2.2 (eqs. 2-3 to 2-7).
//!
//! ## Example
//! ```
//! use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
//! let extractor = VibrationFeatures::new(VibrationFeatureConfig::default())?;
//! // One second at 44.1 kHz of a tone on bin 46 (46 · 44100 / 2048 ≈ 990.5 Hz).
//! // (Wrapping a 9800-sample segment to 2048 points samples its fine spectrum
//! // sparsely, so an off-bin tone can peak on a sidelobe bin, as in MATLAB.)
//! let tone_hz = 46.0 * 44_100.0 / 2048.0;
//! let segment: Vec<f64> = (0..44_100)
//!     .map(|k| (2.0 * std::f64::consts::PI * tone_hz * k as f64 / 44_100.0).sin())
//!     .collect();
//! let features = extractor.features_from_segment(&segment)?;
//! assert_eq!(features.len(), 558);
//! let peak = features.iter().enumerate().fold((0, f64::MIN), |a, (i, &v)| if v > a.1 { (i, v) } else { a }).0;
//! assert_eq!(peak, 46);
//! # Ok::<(), terra_signal::SignalError>(())
//! ```
#![deny(missing_docs)]

pub mod torque;
pub mod vibration;
pub mod welch;

/// What can go wrong turning a signal into features.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SignalError {
    /// The signal is shorter than the analysis needs.
    #[error("signal has {len} samples, at least {needed} are needed: {what}")]
    TooShort {
        /// Samples given.
        len: usize,
        /// Samples needed.
        needed: usize,
        /// Which analysis.
        what: &'static str,
    },
    /// A sample is NaN or infinite.
    #[error(
        "sample {index} is not finite ({value}); drop or repair the segment before feature extraction"
    )]
    NonFinite {
        /// Index of the first bad sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
}

/// Result with [`SignalError`].
pub type Result<T, E = SignalError> = std::result::Result<T, E>;

pub(crate) fn check_finite(x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SignalError::NonFinite {
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}
