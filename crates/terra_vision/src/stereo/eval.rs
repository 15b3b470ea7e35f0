//! Disparity scores against ground truth, as in the Middlebury benchmark
//! (Scharstein et al., "High-resolution stereo datasets with subpixel-accurate
//! ground truth", GCPR 2014).

use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError};

/// How a disparity image compares with ground truth. Pixels whose truth is
/// not finite (NaN or ±inf: unknown) are left out of every score but
/// [`Self::density`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DisparityScores {
    /// Pixels in the image.
    pub pixels: usize,
    /// Pixels with known (finite) truth.
    pub known: usize,
    /// Known pixels with a (finite) predicted disparity.
    pub known_predicted: usize,
    /// Share of known pixels whose error exceeds 1 px, **invalid
    /// predictions counted as bad**.
    pub bad1: f64,
    /// As [`Self::bad1`] with 2 px.
    pub bad2: f64,
    /// Share of known, predicted pixels whose error exceeds 1 px.
    pub bad1_valid: f64,
    /// Share of known, predicted pixels whose error exceeds 2 px.
    pub bad2_valid: f64,
    /// Mean absolute error over known, predicted pixels, px.
    pub mae_px: f64,
    /// Share of all pixels with a predicted disparity.
    pub density: f64,
}

impl DisparityScores {
    /// Scores of `predicted` (NaN = no disparity) against `truth`, both
    /// row-major and of one size.
    ///
    /// # Errors
    /// [`VisionError::SizeMismatch`] when the lengths differ,
    /// [`VisionError::EmptyImage`] when they are empty.
    pub fn new(predicted: &[f32], truth: &[f32]) -> Result<Self> {
        if predicted.len() != truth.len() {
            return Err(VisionError::SizeMismatch {
                width: truth.len(),
                height: 1,
                expected: truth.len(),
                actual: predicted.len(),
            });
        }
        if truth.is_empty() {
            return Err(VisionError::EmptyImage {
                width: 0,
                height: 0,
            });
        }
        let (mut known, mut known_predicted, mut predicted_count) = (0usize, 0usize, 0usize);
        let (mut over1, mut over2, mut abs_sum) = (0usize, 0usize, 0.0f64);
        for (&p, &t) in predicted.iter().zip(truth) {
            let have = p.is_finite();
            predicted_count += usize::from(have);
            if !t.is_finite() {
                continue;
            }
            known += 1;
            if !have {
                continue;
            }
            known_predicted += 1;
            let e = f64::from((p - t).abs());
            abs_sum += e;
            over1 += usize::from(e > 1.0);
            over2 += usize::from(e > 2.0);
        }
        let share = |n: usize, of: usize| {
            if of == 0 {
                f64::NAN
            } else {
                n as f64 / of as f64
            }
        };
        let missing = known - known_predicted;
        Ok(DisparityScores {
            pixels: truth.len(),
            known,
            known_predicted,
            bad1: share(over1 + missing, known),
            bad2: share(over2 + missing, known),
            bad1_valid: share(over1, known_predicted),
            bad2_valid: share(over2, known_predicted),
            mae_px: if known_predicted == 0 {
                f64::NAN
            } else {
                abs_sum / known_predicted as f64
            },
            density: share(predicted_count, truth.len()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_count_invalid_as_bad_and_skip_unknown_truth() {
        let truth = [1.0, 2.0, 3.0, 4.0, f32::INFINITY];
        let pred = [1.5, 3.5, 7.0, f32::NAN, 9.0];
        let s = DisparityScores::new(&pred, &truth).expect("scores");
        assert_eq!((s.known, s.known_predicted), (4, 3));
        assert!((s.bad1 - 3.0 / 4.0).abs() < 1e-12);
        assert!((s.bad2 - 2.0 / 4.0).abs() < 1e-12);
        assert!((s.bad1_valid - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.bad2_valid - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.mae_px - 6.0 / 3.0).abs() < 1e-12);
        assert!((s.density - 4.0 / 5.0).abs() < 1e-12);
        assert!(DisparityScores::new(&pred[..2], &truth).is_err());
        assert!(DisparityScores::new(&[], &[]).is_err());
    }
}
