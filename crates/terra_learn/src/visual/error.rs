//! [`VisualError`]: what can go wrong training or running the visual
//! classifiers and novelty detectors.

use crate::mixture::GmmError;
use crate::svm::SvmError;

use super::Mode;

/// Errors of the visual terrain classifier and the novel-terrain detectors.
///
/// Every variant names the input (`input`: e.g. `"training rows"`,
/// `"world rows"`, `"patch 17 (forward 3, right -1)"`) and the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VisualError {
    /// A hyperparameter is out of range.
    #[error("invalid visual-learner parameter `{name}`: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// What is wrong and the allowed range.
        message: String,
    },
    /// A feature matrix has the wrong number of columns.
    #[error("{input}: expected {expected} feature columns, got {got}")]
    WrongColumns {
        /// Which input.
        input: String,
        /// Columns expected.
        expected: usize,
        /// Columns given.
        got: usize,
    },
    /// A feature is NaN or infinite.
    #[error(
        "{input}: feature {column} of row {row} is {value}; remove or impute non-finite features"
    )]
    NonFinite {
        /// Which input.
        input: String,
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        column: usize,
        /// The value.
        value: f64,
    },
    /// Labels and rows differ in number.
    #[error("{input}: {labels} labels for {rows} rows; give exactly one label per row")]
    LengthMismatch {
        /// Which input.
        input: String,
        /// Rows given.
        rows: usize,
        /// Labels given.
        labels: usize,
    },
    /// Only one terrain class in the training data.
    #[error(
        "the training data holds only class {label}: the known-class classifier needs at least \
         two classes (with one known class, every known patch is that class)"
    )]
    SingleClass {
        /// The only label.
        label: i32,
    },
    /// Not enough rows to train.
    #[error("{input}: {got} rows, at least {needed} needed")]
    TooFewRows {
        /// Which input (e.g. `"color rows of class 3"`).
        input: String,
        /// Rows given.
        got: usize,
        /// Rows needed.
        needed: usize,
    },
    /// A sensing mode was asked of a classifier that was not trained on it.
    #[error(
        "the classifier was not trained on the {mode:?} mode (see VisualClassifierParams::modes)"
    )]
    ModeNotTrained {
        /// The mode.
        mode: Mode,
    },
    /// A patch holds a NaN or infinite number.
    #[error("{input}: holds a non-finite feature, geometry or range (PatchAppearance::is_valid)")]
    InvalidPatch {
        /// Which patch.
        input: String,
    },
    /// An SVM failed to train or predict.
    #[error("{context}: {source}")]
    Svm {
        /// What was being done.
        context: String,
        /// The SVM error.
        #[source]
        source: SvmError,
    },
    /// A Gaussian mixture failed to fit or evaluate.
    #[error("{context}: {source}")]
    Mixture {
        /// What was being done.
        context: String,
        /// The mixture error.
        #[source]
        source: GmmError,
    },
}

/// Result with [`VisualError`] as the default error.
pub type Result<T, E = VisualError> = std::result::Result<T, E>;

impl VisualError {
    pub(crate) fn svm(context: impl Into<String>) -> impl FnOnce(SvmError) -> VisualError {
        let context = context.into();
        move |source| VisualError::Svm { context, source }
    }

    pub(crate) fn mixture(context: impl Into<String>) -> impl FnOnce(GmmError) -> VisualError {
        let context = context.into();
        move |source| VisualError::Mixture { context, source }
    }
}
