//! [`GmmError`].

use crate::data::DatasetError;
use crate::kmeans::KMeansError;

/// Errors of Gaussian mixture fitting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GmmError {
    /// Bad hyperparameters.
    #[error("invalid Gaussian mixture parameter: {0}")]
    InvalidParameter(String),
    /// Fewer rows than components.
    #[error(
        "{n_samples} rows cannot fit {n_components} components: decrease the number of components"
    )]
    TooFewSamples {
        /// Rows given.
        n_samples: usize,
        /// Components asked for.
        n_components: usize,
    },
    /// A covariance lost positive definiteness.
    #[error(
        "covariance of component {component} is not positive definite: \
         decrease the number of components, or increase reg_covar"
    )]
    NotPositiveDefinite {
        /// Component index.
        component: usize,
    },
    /// A component's responsibilities vanished.
    #[error("component {component} has no support: decrease the number of components")]
    EmptyComponent {
        /// Component index.
        component: usize,
    },
    /// Non-finite data.
    #[error(transparent)]
    Data(#[from] DatasetError),
    /// The k-means initialization failed.
    #[error("k-means initialization failed: {0}")]
    Init(#[from] KMeansError),
    /// Input width differs from the model.
    #[error("the model has {expected} features but the input has {got}")]
    DimensionMismatch {
        /// Fitted width.
        expected: usize,
        /// Input width.
        got: usize,
    },
}
