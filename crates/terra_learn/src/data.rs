//! [`Dataset`]: dense `f64` feature rows with integer class labels.
//!
//! The one input type of the supervised learners. It is validated once, at
//! construction (finite features, one label per row), so learners never see
//! a NaN feature or a ragged batch.

use ndarray::{Array2, ArrayView2, Axis};

/// Why a [`Dataset`] (or a feature matrix) was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// The number of labels differs from the number of feature rows.
    #[error("{labels} labels for {rows} feature rows: give exactly one label per row")]
    LengthMismatch {
        /// Number of labels.
        labels: usize,
        /// Number of rows.
        rows: usize,
    },
    /// A feature is NaN or infinite.
    #[error(
        "feature {column} of row {row} is {value}: remove or impute non-finite features before learning"
    )]
    NonFinite {
        /// Row index (0-based).
        row: usize,
        /// Column index (0-based).
        column: usize,
        /// The offending value.
        value: f64,
    },
}

/// Per-feature standardization fitted on some rows (a training fold) and
/// applied to any rows: `(x - mean) / sd`, with `sd` 1 for a constant
/// feature so it passes through centred.
///
/// # Example
/// ```
/// use ndarray::array;
/// use terra_learn::Standardizer;
/// let x = array![[1.0, 5.0], [3.0, 5.0], [100.0, 0.0]];
/// let s = Standardizer::fit(x.view(), &[0, 1]); // rows 0 and 1 only
/// assert_eq!(s.mean, vec![2.0, 5.0]);
/// assert_eq!(s.apply(x.view(), &[1]), array![[1.0, 0.0]]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Standardizer {
    /// Mean of each feature over the fitted rows.
    pub mean: Vec<f64>,
    /// Divisor of each feature: its population standard deviation over the
    /// fitted rows (1 where it is below 1e-12), divided by its weight.
    pub sd: Vec<f64>,
}

impl Standardizer {
    /// Mean and population standard deviation of each column of `x` over
    /// `rows` (indices into `x`).
    pub fn fit(x: ArrayView2<'_, f64>, rows: &[usize]) -> Self {
        let d = x.ncols();
        let n = rows.len().max(1) as f64;
        let mut mean = vec![0.0; d];
        for &r in rows {
            for (m, v) in mean.iter_mut().zip(x.row(r)) {
                *m += v / n;
            }
        }
        let mut sd = vec![0.0; d];
        for &r in rows {
            for ((s, v), m) in sd.iter_mut().zip(x.row(r)).zip(&mean) {
                *s += (v - m).powi(2) / n;
            }
        }
        for s in &mut sd {
            *s = if *s > 1e-24 { s.sqrt() } else { 1.0 };
        }
        Standardizer { mean, sd }
    }

    /// [`Standardizer::fit`], then feature `j` scaled by `weights[j]` after
    /// standardization (features past the end of `weights` keep weight 1).
    pub fn fit_weighted(x: ArrayView2<'_, f64>, rows: &[usize], weights: &[f64]) -> Self {
        let mut s = Self::fit(x, rows);
        for (sd, w) in s.sd.iter_mut().zip(weights) {
            *sd /= w;
        }
        s
    }

    /// The standardized `rows` of `x`, in the order given (`x` with the
    /// fitted column count; columns beyond it are left 0).
    ///
    /// # Panics
    /// If an index of `rows` is not a row of `x`.
    pub fn apply(&self, x: ArrayView2<'_, f64>, rows: &[usize]) -> Array2<f64> {
        let d = x.ncols().min(self.mean.len());
        let mut out = Array2::zeros((rows.len(), x.ncols()));
        for (i, &r) in rows.iter().enumerate() {
            for j in 0..d {
                out[[i, j]] = (x[[r, j]] - self.mean[j]) / self.sd[j];
            }
        }
        out
    }
}

/// Dense feature rows (`n_samples x n_features`, `f64`) with one integer
/// class label per row.
///
/// # Example
/// ```
/// use ndarray::array;
/// use terra_learn::Dataset;
/// let data = Dataset::new(array![[0.0, 1.0], [1.0, 0.0]], vec![1, -1])?;
/// assert_eq!(data.n_samples(), 2);
/// assert_eq!(data.n_features(), 2);
/// # Ok::<(), terra_learn::DatasetError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    features: Array2<f64>,
    labels: Vec<i32>,
}

impl Dataset {
    /// A data set from a feature matrix and its labels.
    ///
    /// # Errors
    /// [`DatasetError::LengthMismatch`] when `labels.len() != features.nrows()`,
    /// [`DatasetError::NonFinite`] when a feature is NaN or infinite.
    pub fn new(features: Array2<f64>, labels: Vec<i32>) -> Result<Self, DatasetError> {
        if labels.len() != features.nrows() {
            return Err(DatasetError::LengthMismatch {
                labels: labels.len(),
                rows: features.nrows(),
            });
        }
        check_finite(features.view())?;
        Ok(Self { features, labels })
    }

    /// The feature matrix, one row per sample.
    pub fn features(&self) -> ArrayView2<'_, f64> {
        self.features.view()
    }

    /// The class labels, one per row.
    pub fn labels(&self) -> &[i32] {
        &self.labels
    }

    /// Number of rows.
    pub fn n_samples(&self) -> usize {
        self.features.nrows()
    }

    /// Number of feature columns.
    pub fn n_features(&self) -> usize {
        self.features.ncols()
    }

    /// Distinct labels in order of first appearance.
    pub fn classes_in_order_of_appearance(&self) -> Vec<i32> {
        let mut classes = Vec::new();
        for &label in &self.labels {
            if !classes.contains(&label) {
                classes.push(label);
            }
        }
        classes
    }

    /// The rows at `indices` (in that order), as a new data set.
    ///
    /// # Panics
    /// If an index is out of range (a bug in the caller).
    pub fn select(&self, indices: &[usize]) -> Dataset {
        Dataset {
            features: self.features.select(Axis(0), indices),
            labels: indices.iter().map(|&i| self.labels[i]).collect(),
        }
    }

    /// Split into the feature matrix and the labels.
    pub fn into_parts(self) -> (Array2<f64>, Vec<i32>) {
        (self.features, self.labels)
    }
}

/// Check that every entry of `x` is finite.
///
/// # Errors
/// [`DatasetError::NonFinite`] naming the first bad entry.
pub fn check_finite(x: ArrayView2<'_, f64>) -> Result<(), DatasetError> {
    for (row, values) in x.outer_iter().enumerate() {
        for (column, &value) in values.iter().enumerate() {
            if !value.is_finite() {
                return Err(DatasetError::NonFinite { row, column, value });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn rejects_nan_and_length_mismatch() {
        let err = Dataset::new(array![[0.0, f64::NAN]], vec![1]).unwrap_err();
        assert!(matches!(
            err,
            DatasetError::NonFinite {
                row: 0,
                column: 1,
                ..
            }
        ));
        let err = Dataset::new(array![[0.0, 1.0]], vec![1, 2]).unwrap_err();
        assert!(matches!(
            err,
            DatasetError::LengthMismatch { labels: 2, rows: 1 }
        ));
    }

    #[test]
    fn select_and_classes() -> Result<(), DatasetError> {
        let data = Dataset::new(array![[0.0], [1.0], [2.0]], vec![3, 1, 3])?;
        assert_eq!(data.classes_in_order_of_appearance(), vec![3, 1]);
        let sub = data.select(&[2, 1]);
        assert_eq!(sub.labels(), &[3, 1]);
        assert_eq!(sub.features()[[0, 0]], 2.0);
        Ok(())
    }
}
