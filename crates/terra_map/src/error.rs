//! The error type of terra_map.

use terra_core::grid::PatchIndex;

/// Everything that can go wrong in terra_map. Each variant says what was
/// wrong with which input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// A probability vector is not a probability vector.
    #[error("invalid class probabilities: {0}")]
    InvalidProbabilities(String),
    /// A fusion confidence outside `(0, 1]`.
    #[error(
        "invalid fusion confidence {0}: must satisfy 0 < confidence <= 1 (the thesis uses 0.8)"
    )]
    InvalidConfidence(f64),
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// Feature values that are not finite.
    #[error("patch {patch:?}: feature set {row} has a non-finite value; drop it upstream")]
    NonFiniteFeatures {
        /// The patch the features came from.
        patch: PatchIndex,
        /// Index of the offending feature set (row).
        row: usize,
    },
    /// A patch appearance with a non-finite number (see `PatchAppearance::is_valid`).
    #[error("patch {0:?}: appearance has a non-finite value (pixel feature, geometry or range)")]
    InvalidAppearance(PatchIndex),
    /// A class index outside the map's class legend.
    #[error("class index {index} is outside the map's {count} classes")]
    UnknownClass {
        /// The index given.
        index: usize,
        /// Number of classes in the legend.
        count: usize,
    },
    /// A probability vector of the wrong length for the map's legend.
    #[error(
        "patch {patch:?}: {got} class probabilities given, the map's legend needs {expected} (classes, then P(Unknown))"
    )]
    ProbabilityLength {
        /// The patch.
        patch: PatchIndex,
        /// Length given.
        got: usize,
        /// Length the legend needs.
        expected: usize,
    },
    /// A topography summary with non-finite or inconsistent values.
    #[error("patch {patch:?}: invalid topography: {reason}")]
    InvalidTopography {
        /// The patch.
        patch: PatchIndex,
        /// What is wrong.
        reason: String,
    },
    /// Non-finite or inverted DP/W bounds.
    #[error("patch {patch:?}: invalid DP/W bounds: {reason}")]
    InvalidDpwBounds {
        /// The patch.
        patch: PatchIndex,
        /// What is wrong.
        reason: String,
    },
}

/// `Result` with [`MapError`].
pub type Result<T, E = MapError> = std::result::Result<T, E>;

impl From<terra_core::prediction::PredictionError> for MapError {
    fn from(e: terra_core::prediction::PredictionError) -> Self {
        MapError::InvalidProbabilities(e.to_string())
    }
}
