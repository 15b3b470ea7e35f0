//! [`KMeansParams`].

use super::error::KMeansError;

/// What to do when a cluster becomes empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EmptyClusterPolicy {
    /// Return [`KMeansError::EmptyCluster`] (Table 2-1, Matlab's default).
    #[default]
    Error,
    /// Drop the replicate and count it; error only if all replicates fail.
    SkipReplicate,
}

/// Hyperparameters of k-means (Table 2-1).
#[derive(Debug, Clone, PartialEq)]
pub struct KMeansParams {
    pub(crate) n_clusters: usize,
    pub(crate) max_iterations: usize,
    pub(crate) replicates: usize,
    pub(crate) empty_cluster: EmptyClusterPolicy,
    pub(crate) seed: u64,
}

impl KMeansParams {
    /// `n_clusters` clusters, 100 iterations, 5 replicates (2.2.2.3), seed 42.
    pub fn new(n_clusters: usize) -> Self {
        Self {
            n_clusters,
            max_iterations: 100,
            replicates: 5,
            empty_cluster: EmptyClusterPolicy::Error,
            seed: 42,
        }
    }

    /// Maximum iterations per replicate (Table 2-1: 100).
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Number of replicates (random restarts).
    pub fn replicates(mut self, n: usize) -> Self {
        self.replicates = n;
        self
    }

    /// Empty-cluster policy.
    pub fn empty_cluster(mut self, policy: EmptyClusterPolicy) -> Self {
        self.empty_cluster = policy;
        self
    }

    /// Seed of the initial-center draws.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Validate.
    ///
    /// # Errors
    /// [`KMeansError::InvalidParameter`] for zero clusters, iterations or replicates.
    pub fn check(&self) -> Result<(), KMeansError> {
        if self.n_clusters == 0 || self.max_iterations == 0 || self.replicates == 0 {
            return Err(KMeansError::InvalidParameter(format!(
                "clusters ({}), iterations ({}) and replicates ({}) must all be >= 1",
                self.n_clusters, self.max_iterations, self.replicates
            )));
        }
        Ok(())
    }
}
