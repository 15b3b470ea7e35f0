//! Evaluation metrics of the thesis tables: ROC curves and P(A) (2.1.4,
//! 3.2.4), the operating point maximizing %TP − %FP and its
//! %TP/(%TP + %FP) (Tables 3-1, 5-1), the maximum classification accuracy
//! of a clustering (2.2.4, Table 2-2), the combined ROC over all classes
//! and its best point (5.1.4.1, Tables 5-1 and 5-2), the threshold sweep on
//! the decided class's posterior behind it and behind the classified-vs-
//! confidence curve (2.1.4), and 95 % confidence intervals of a mean
//! (Student t) and of a standard deviation (chi-square); the confusion
//! matrix with an "undecided" column and the rates read from it.
//!
//! # Example
//! ```
//! use terra_learn::metrics::{RocCurve, mean_confidence_interval};
//! let roc = RocCurve::from_scores(&[0.9, 0.8, 0.3, 0.1], &[true, false, true, false])?;
//! assert_eq!(roc.auc(), 0.75);
//! let ci = mean_confidence_interval(&[1.0, 2.0, 3.0], 0.95)?;
//! assert!(ci.lower < 2.0 && ci.upper > 2.0);
//! # Ok::<(), terra_learn::metrics::MetricsError>(())
//! ```

mod ci;
mod clustering;
mod confusion;
mod roc;
mod sweep;

pub use ci::{ConfidenceInterval, mean_confidence_interval, std_dev_confidence_interval};
pub use clustering::{ClusteringAccuracy, best_permutation_accuracy, max_clustering_accuracy};
pub use confusion::ConfusionMatrix;
pub use roc::{RocCurve, RocPoint, roc_one_vs_rest, roc_unclassified_sweep};
pub use sweep::{Decision, OperatingPoint, SweepStep, best_point, combined_roc, posterior_sweep};

/// Errors of the metrics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// Inputs of different lengths.
    #[error("{0} and {1} values: inputs must have one entry per sample")]
    LengthMismatch(usize, usize),
    /// Not enough samples.
    #[error("need at least {needed} samples, got {got}")]
    TooFewSamples {
        /// Minimum.
        needed: usize,
        /// Given.
        got: usize,
    },
    /// A ROC curve needs both positives and negatives.
    #[error(
        "a ROC curve needs positive and negative samples ({positives} positives, {negatives} negatives)"
    )]
    OneSided {
        /// Positives.
        positives: usize,
        /// Negatives.
        negatives: usize,
    },
    /// NaN (or otherwise unusable) value.
    #[error("value {value} at index {index} is not usable: {reason}")]
    BadValue {
        /// Index.
        index: usize,
        /// Value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// Confidence level outside (0, 1).
    #[error("confidence level must be in (0, 1), got {0}")]
    BadLevel(f64),
}
