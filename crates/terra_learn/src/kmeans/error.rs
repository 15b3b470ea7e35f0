//! [`KMeansError`].

use crate::data::DatasetError;

/// Errors of k-means.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KMeansError {
    /// Bad hyperparameters.
    #[error("invalid k-means parameter: {0}")]
    InvalidParameter(String),
    /// Fewer rows than clusters.
    #[error(
        "{n_samples} feature vectors cannot form {n_clusters} clusters: lower the number of clusters"
    )]
    TooFewSamples {
        /// Rows given.
        n_samples: usize,
        /// Clusters asked for.
        n_clusters: usize,
    },
    /// A cluster lost all its members (Table 2-1: "exit with an error").
    #[error(
        "cluster {cluster} became empty in iteration {iteration} of replicate {replicate}: \
         use fewer clusters, or EmptyClusterPolicy::SkipReplicate"
    )]
    EmptyCluster {
        /// Replicate (0-based).
        replicate: usize,
        /// Iteration (1-based).
        iteration: usize,
        /// Cluster index.
        cluster: usize,
    },
    /// Every replicate hit an empty cluster under `SkipReplicate`.
    #[error("all {0} replicates produced an empty cluster: use fewer clusters")]
    AllReplicatesFailed(usize),
    /// Non-finite features or wrong width.
    #[error(transparent)]
    Data(#[from] DatasetError),
    /// Input width differs from the fitted centers.
    #[error("the model has {expected} features but the input has {got}")]
    DimensionMismatch {
        /// Fitted width.
        expected: usize,
        /// Input width.
        got: usize,
    },
}
