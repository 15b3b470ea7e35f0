//! What the remote classifier says of one patch (5.2.2.3): a
//! [`TerrainPrediction`], the class probabilities over a legend's classes
//! with *Unknown* last, checked once where it is made and carried as it is
//! from the classifier through the learner into the map.

/// How far a prediction's probabilities may sum away from 1 (rounding of
/// the classifier's posteriors and of eqs. 5-1/5-2).
pub const PROBABILITY_SUM_TOLERANCE: f64 = 1e-6;

/// Why a vector is not a probability vector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PredictionError {
    /// No entries at all.
    #[error("no probabilities given")]
    Empty,
    /// NaN or infinite.
    #[error("probability {index} is {value} (must be finite)")]
    NonFinite {
        /// Entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Below zero.
    #[error("probability {index} is {value} (must be >= 0)")]
    Negative {
        /// Entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The entries do not sum to 1.
    #[error("probabilities sum to {sum} (must sum to 1 within {PROBABILITY_SUM_TOLERANCE})")]
    Sum {
        /// Their sum.
        sum: f64,
    },
}

/// Check that `p` is a probability vector: non-empty, finite, non-negative,
/// summing to 1 within [`PROBABILITY_SUM_TOLERANCE`].
///
/// # Errors
/// The first rule `p` breaks.
pub fn check_probabilities(p: &[f64]) -> Result<(), PredictionError> {
    if p.is_empty() {
        return Err(PredictionError::Empty);
    }
    for (index, &value) in p.iter().enumerate() {
        if !value.is_finite() {
            return Err(PredictionError::NonFinite { index, value });
        }
        if value < 0.0 {
            return Err(PredictionError::Negative { index, value });
        }
    }
    let sum: f64 = p.iter().sum();
    if (sum - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        return Err(PredictionError::Sum { sum });
    }
    Ok(())
}

/// `[P(class 0), …, P(class k−1), P(Unknown)]` for one patch, in the order
/// of a legend's classes: always a probability vector (see
/// [`check_probabilities`]). It reads as the slice of its probabilities.
///
/// ```
/// use terra_core::prediction::TerrainPrediction;
/// let p = TerrainPrediction::new(vec![0.5, 0.25, 0.25])?;
/// assert_eq!((p.class_count(), p.p_unknown()), (2, 0.25));
/// assert_eq!(p[0], 0.5);
/// assert!(TerrainPrediction::new(vec![0.5, 0.6]).is_err());
/// assert_eq!(TerrainPrediction::unknown(2).p_unknown(), 1.0);
/// # Ok::<(), terra_core::prediction::PredictionError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainPrediction(Vec<f64>);

impl TerrainPrediction {
    /// A prediction from its probabilities, *Unknown* last.
    ///
    /// # Errors
    /// As [`check_probabilities`].
    pub fn new(probabilities: Vec<f64>) -> Result<Self, PredictionError> {
        check_probabilities(&probabilities)?;
        Ok(TerrainPrediction(probabilities))
    }

    /// Entirely *Unknown* over `classes` known classes.
    pub fn unknown(classes: usize) -> Self {
        let mut p = vec![0.0; classes + 1];
        p[classes] = 1.0;
        TerrainPrediction(p)
    }

    /// The probabilities, *Unknown* last.
    pub fn probabilities(&self) -> &[f64] {
        &self.0
    }

    /// Known classes (one less than the entries).
    pub fn class_count(&self) -> usize {
        self.0.len() - 1
    }

    /// `P(Unknown)`.
    pub fn p_unknown(&self) -> f64 {
        // Invariant: never empty (checked).
        self.0.last().copied().unwrap_or(1.0)
    }

    /// The probabilities as a vector.
    pub fn into_vec(self) -> Vec<f64> {
        self.0
    }
}

impl std::ops::Deref for TerrainPrediction {
    type Target = [f64];

    fn deref(&self) -> &[f64] {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_is_checked() {
        assert_eq!(check_probabilities(&[]), Err(PredictionError::Empty));
        assert!(matches!(
            check_probabilities(&[0.5, f64::NAN, 0.5]),
            Err(PredictionError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            check_probabilities(&[1.5, -0.5]),
            Err(PredictionError::Negative { index: 1, .. })
        ));
        assert!(matches!(
            check_probabilities(&[0.5, 0.4999]),
            Err(PredictionError::Sum { .. })
        ));
        assert!(check_probabilities(&[0.5, 0.5 + 1e-9]).is_ok());
        assert_eq!(TerrainPrediction::unknown(0).probabilities(), &[1.0][..]);
    }
}
