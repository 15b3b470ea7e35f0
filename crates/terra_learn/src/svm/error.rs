//! [`SvmError`]: everything that can go wrong training, predicting with, or
//! reading an SVM.

use crate::data::DatasetError;

/// Errors of the SVM module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SvmError {
    /// A hyperparameter is out of range (e.g. `C <= 0`, `gamma <= 0`).
    #[error("invalid SVM parameter: {0}")]
    InvalidParameter(String),
    /// The training data has no rows.
    #[error("the training data is empty: an SVM needs at least one sample (two classes for C-SVC)")]
    EmptyData,
    /// C-SVC was given data of a single class.
    #[error(
        "the training data holds only class {label}: C-SVC needs at least two classes; \
         use a one-class SVM for novelty detection from one class"
    )]
    SingleClass {
        /// The only label present.
        label: i32,
    },
    /// The data set itself was malformed (NaN, ragged).
    #[error(transparent)]
    Data(#[from] DatasetError),
    /// The input to prediction has the wrong number of columns.
    #[error(
        "the model expects {expected} features per row but the input has {got}: \
         use the same feature pipeline as for training"
    )]
    DimensionMismatch {
        /// Features the model was trained on.
        expected: usize,
        /// Features in the input.
        got: usize,
    },
    /// Probability estimates were asked of a model trained without them.
    #[error(
        "the model has no probability estimates: train it with probability(true) (LIBSVM -b 1)"
    )]
    NoProbabilityModel,
    /// A LIBSVM data or model file is malformed.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// A model is internally inconsistent (e.g. built from a broken file).
    #[error("invalid SVM model: {0}")]
    InvalidModel(String),
    /// Training produced non-finite coefficients (usually absurd C or gamma).
    #[error(
        "training produced a non-finite model ({0}); reduce C or gamma, or rescale the features"
    )]
    NonFiniteModel(String),
    /// A step of one fold of a cross-validation failed.
    #[error("{step} of fold {fold}: {source}")]
    InFold {
        /// Fold index.
        fold: usize,
        /// What failed (e.g. "grid search").
        step: &'static str,
        /// Why.
        source: Box<SvmError>,
    },
    /// Reading or writing a file failed.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
}

/// Result with [`SvmError`] as the default error.
pub type Result<T, E = SvmError> = std::result::Result<T, E>;
