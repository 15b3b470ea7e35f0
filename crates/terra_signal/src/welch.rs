//! Welch's power spectral density with MATLAB `pwelch` semantics.
//!
//! The thesis computed vibration spectra with `pwelch(x, [], [], 2048)`
//! (Table E-1). With the window and overlap left empty MATLAB:
//!
//! 1. splits `x` (length `M`) into eight segments with 50 % overlap:
//!    segment length `L = fix(M / 4.5)`, overlap `fix(L / 2)`, number of
//!    segments `fix((M - overlap) / (L - overlap))` (9800 samples each for a
//!    44100-sample second);
//! 2. multiplies each by a symmetric Hamming window of length `L`;
//! 3. when `nfft < L`, *wraps* the windowed segment to `nfft` samples by
//!    summing consecutive blocks of `nfft` (zero-padding the last block);
//! 4. averages `|FFT|² / U` over segments, `U = Σ w²`;
//! 5. keeps the one-sided spectrum `0..=nfft/2` (interior bins doubled) and,
//!    with no sampling rate given, divides by `2π` (power per rad/sample).
//!
//! [`WelchConfig::matlab_default`] reproduces exactly that.

use realfft::{RealFftPlanner, RealToComplex};
use std::sync::Arc;

use crate::{Result, SignalError, check_finite};

/// How the PSD is scaled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PsdScaling {
    /// Power per radian per sample, MATLAB's default when no rate is given (divide by 2π).
    PerRadianPerSample,
    /// Power per hertz for the given sampling rate.
    PerHz {
        /// Sampling rate, Hz.
        sample_rate_hz: f64,
    },
}

/// Segmenting and FFT parameters of Welch's method.
#[derive(Debug, Clone, PartialEq)]
pub struct WelchConfig {
    /// FFT length (even).
    pub nfft: usize,
    /// Segment length `L`; `None` = MATLAB's eight-segment default `fix(M / 4.5)`.
    pub segment_len: Option<usize>,
    /// Overlap in samples; `None` = 50 % (`fix(L / 2)`).
    pub overlap: Option<usize>,
    /// Output scaling.
    pub scaling: PsdScaling,
}

impl WelchConfig {
    /// `pwelch(x, [], [], nfft)`.
    pub fn matlab_default(nfft: usize) -> Self {
        WelchConfig {
            nfft,
            segment_len: None,
            overlap: None,
            scaling: PsdScaling::PerRadianPerSample,
        }
    }
}

/// A one-sided power spectral density.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// `nfft / 2 + 1` bins from DC to Nyquist.
    pub power: Vec<f64>,
    /// Number of segments averaged.
    pub segment_count: usize,
    /// Segment length used.
    pub segment_len: usize,
}

/// A Welch estimator with a fixed configuration and input length; reuses
/// its FFT plan and window across calls (cheap to share between threads).
#[derive(Clone)]
pub struct Welch {
    nfft: usize,
    segment_len: usize,
    step: usize,
    segment_count: usize,
    window: Vec<f64>,
    window_power: f64,
    scale: f64,
    fft: Arc<dyn RealToComplex<f64>>,
}

impl std::fmt::Debug for Welch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Welch")
            .field("nfft", &self.nfft)
            .field("segment_len", &self.segment_len)
            .field("step", &self.step)
            .field("segment_count", &self.segment_count)
            .finish()
    }
}

/// Symmetric Hamming window, MATLAB `hamming(len)`: `0.54 − 0.46 cos(2πn/(len−1))`.
pub fn hamming(len: usize) -> Vec<f64> {
    if len == 1 {
        return vec![1.0];
    }
    let denom = (len - 1) as f64;
    (0..len)
        .map(|n| 0.54 - 0.46 * (2.0 * std::f64::consts::PI * n as f64 / denom).cos())
        .collect()
}

impl Welch {
    /// Plan Welch's method for signals of `input_len` samples.
    ///
    /// # Errors
    /// [`SignalError::InvalidConfig`] for an odd or zero `nfft`, an overlap
    /// not smaller than the segment, or a non-positive sampling rate;
    /// [`SignalError::TooShort`] when the input cannot hold one segment.
    pub fn new(config: &WelchConfig, input_len: usize) -> Result<Self> {
        if config.nfft < 2 || !config.nfft.is_multiple_of(2) {
            return Err(SignalError::InvalidConfig(format!(
                "nfft must be even and >= 2, got {}",
                config.nfft
            )));
        }
        let segment_len = config.segment_len.unwrap_or(input_len * 2 / 9); // fix(M / 4.5)
        if segment_len == 0 || segment_len > input_len {
            return Err(SignalError::TooShort {
                len: input_len,
                needed: segment_len.max(5),
                what: "Welch segment",
            });
        }
        let overlap = config.overlap.unwrap_or(segment_len / 2);
        if overlap >= segment_len {
            return Err(SignalError::InvalidConfig(format!(
                "overlap {overlap} must be smaller than the segment length {segment_len}"
            )));
        }
        let step = segment_len - overlap;
        let segment_count = (input_len - overlap) / step;
        let scale = match config.scaling {
            PsdScaling::PerRadianPerSample => 1.0 / (2.0 * std::f64::consts::PI),
            PsdScaling::PerHz { sample_rate_hz }
                if sample_rate_hz > 0.0 && sample_rate_hz.is_finite() =>
            {
                1.0 / sample_rate_hz
            }
            PsdScaling::PerHz { sample_rate_hz } => {
                return Err(SignalError::InvalidConfig(format!(
                    "sample rate must be positive, got {sample_rate_hz}"
                )));
            }
        };
        let window = hamming(segment_len);
        let window_power = window.iter().map(|w| w * w).sum();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(config.nfft);
        Ok(Welch {
            nfft: config.nfft,
            segment_len,
            step,
            segment_count,
            window,
            window_power,
            scale,
            fft,
        })
    }

    /// Number of one-sided bins, `nfft / 2 + 1`.
    pub fn bin_count(&self) -> usize {
        self.nfft / 2 + 1
    }

    /// Input length this plan expects at least.
    pub fn min_input_len(&self) -> usize {
        self.segment_len
    }

    /// The PSD of `x`.
    ///
    /// # Errors
    /// [`SignalError::NonFinite`] for NaN/inf samples, [`SignalError::TooShort`]
    /// when `x` is shorter than the planned segmentation needs.
    pub fn psd(&self, x: &[f64]) -> Result<Psd> {
        let needed = self.step * (self.segment_count.saturating_sub(1)) + self.segment_len;
        if x.len() < needed {
            return Err(SignalError::TooShort {
                len: x.len(),
                needed,
                what: "Welch PSD with this plan",
            });
        }
        check_finite(x)?;
        let mut wrapped = vec![0.0; self.nfft];
        let mut spectrum = self.fft.make_output_vec();
        let mut scratch = self.fft.make_scratch_vec();
        let mut acc = vec![0.0; self.bin_count()];
        for s in 0..self.segment_count {
            let segment = &x[s * self.step..s * self.step + self.segment_len];
            wrapped.iter_mut().for_each(|v| *v = 0.0);
            for (k, (xv, wv)) in segment.iter().zip(&self.window).enumerate() {
                wrapped[k % self.nfft] += xv * wv;
            }
            // Invariant: buffer lengths come from this plan's own make_* calls.
            self.fft
                .process_with_scratch(&mut wrapped, &mut spectrum, &mut scratch)
                .map_err(|e| SignalError::InvalidConfig(format!("FFT failed: {e}")))?;
            for (a, c) in acc.iter_mut().zip(&spectrum) {
                *a += c.norm_sqr();
            }
        }
        let last = acc.len() - 1;
        let norm = self.scale / (self.window_power * self.segment_count as f64);
        for (k, a) in acc.iter_mut().enumerate() {
            let one_sided = if k == 0 || k == last { 1.0 } else { 2.0 };
            *a *= one_sided * norm;
        }
        Ok(Psd {
            power: acc,
            segment_count: self.segment_count,
            segment_len: self.segment_len,
        })
    }
}

/// One-shot convenience: plan and run Welch's method on `x`.
///
/// # Errors
/// As [`Welch::new`] and [`Welch::psd`].
///
/// # Example
/// ```
/// use terra_signal::welch::{welch_psd, WelchConfig};
/// let x: Vec<f64> = (0..44_100).map(|k| ((k * 7919) % 101) as f64 / 50.0 - 1.0).collect();
/// let psd = welch_psd(&x, &WelchConfig::matlab_default(2048))?;
/// assert_eq!((psd.power.len(), psd.segment_count, psd.segment_len), (1025, 8, 9800));
/// # Ok::<(), terra_signal::SignalError>(())
/// ```
pub fn welch_psd(x: &[f64], config: &WelchConfig) -> Result<Psd> {
    Welch::new(config, x.len())?.psd(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Direct O(n²) DFT of the MATLAB algorithm, as an independent reference.
    fn reference_psd(x: &[f64], nfft: usize) -> Vec<f64> {
        let m = x.len();
        let l = m * 2 / 9;
        let ov = l / 2;
        let k = (m - ov) / (l - ov);
        let w = hamming(l);
        let u: f64 = w.iter().map(|v| v * v).sum();
        let mut out = vec![0.0; nfft / 2 + 1];
        for s in 0..k {
            let mut wrapped = vec![0.0; nfft];
            for i in 0..l {
                wrapped[i % nfft] += x[s * (l - ov) + i] * w[i];
            }
            for (f, o) in out.iter_mut().enumerate() {
                let (mut re, mut im) = (0.0, 0.0);
                for (n, v) in wrapped.iter().enumerate() {
                    let a = -2.0 * std::f64::consts::PI * (f * n) as f64 / nfft as f64;
                    re += v * a.cos();
                    im += v * a.sin();
                }
                *o += re * re + im * im;
            }
        }
        let last = out.len() - 1;
        for (f, o) in out.iter_mut().enumerate() {
            let c = if f == 0 || f == last { 1.0 } else { 2.0 };
            *o *= c / (u * k as f64 * 2.0 * std::f64::consts::PI);
        }
        out
    }

    #[test]
    fn matches_direct_dft_reference() -> Result<()> {
        let x: Vec<f64> = (0..900)
            .map(|n| ((n as f64) * 0.37).sin() + 0.3 * ((n * 31 % 17) as f64 - 8.0))
            .collect();
        let psd = welch_psd(&x, &WelchConfig::matlab_default(64))?;
        let reference = reference_psd(&x, 64);
        assert_eq!(psd.segment_count, 8);
        assert_eq!(psd.segment_len, 200);
        for (a, b) in psd.power.iter().zip(&reference) {
            assert!((a - b).abs() <= 1e-10 * b.abs().max(1e-12), "{a} vs {b}");
        }
        Ok(())
    }

    #[test]
    fn matlab_default_segmentation_for_one_second() -> Result<()> {
        let w = Welch::new(&WelchConfig::matlab_default(2048), 44_100)?;
        assert_eq!((w.segment_len, w.step, w.segment_count), (9800, 4900, 8));
        Ok(())
    }

    #[test]
    fn bad_inputs_are_errors() {
        let cfg = WelchConfig::matlab_default(2048);
        assert!(matches!(
            welch_psd(&[1.0; 3], &cfg),
            Err(SignalError::TooShort { .. })
        ));
        let mut x = vec![0.5; 44_100];
        x[17] = f64::NAN;
        assert!(matches!(
            welch_psd(&x, &cfg),
            Err(SignalError::NonFinite { index: 17, .. })
        ));
        assert!(matches!(
            welch_psd(&x, &WelchConfig::matlab_default(2047)),
            Err(SignalError::InvalidConfig(_))
        ));
        let bad_overlap = WelchConfig {
            overlap: Some(9800),
            ..cfg
        };
        assert!(matches!(
            welch_psd(&[0.0; 44_100], &bad_overlap),
            Err(SignalError::InvalidConfig(_))
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// Parseval: the integral of the PSD over [0, π] equals the mean energy
        /// of the wrapped windowed segments divided by the window power.
        #[test]
        fn parseval_holds(seed in 0u64..1000, len in 300usize..3000) {
            let x: Vec<f64> = (0..len).map(|n| (((n as u64 + 1) * (seed + 7919)) % 997) as f64 / 498.5 - 1.0).collect();
            let nfft = 64;
            let psd = welch_psd(&x, &WelchConfig::matlab_default(nfft)).expect("valid input");
            // The one-sided sum (interior doubled) equals the two-sided sum for real input.
            let full: f64 = psd.power.iter().sum::<f64>() * 2.0 * std::f64::consts::PI / nfft as f64;
            let l = psd.segment_len;
            let step = l - l / 2;
            let w = hamming(l);
            let u: f64 = w.iter().map(|v| v * v).sum();
            let mut energy = 0.0;
            for s in 0..psd.segment_count {
                let mut wrapped = vec![0.0; nfft];
                for i in 0..l { wrapped[i % nfft] += x[s * step + i] * w[i]; }
                energy += wrapped.iter().map(|v| v * v).sum::<f64>();
            }
            let expected = energy / (u * psd.segment_count as f64);
            prop_assert!((full - expected).abs() <= 1e-9 * expected.max(1e-12), "{} vs {}", full, expected);
        }
    }
}
