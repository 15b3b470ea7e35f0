//! k-means clustering exactly as thesis Table 2-1 (Matlab `kmeans` with
//! replicates, 2.2.2.3), used to cluster torque features of high-slip
//! states into terrain classes.
//!
//! Per replicate: `k` initial centers drawn from the feature vectors
//! (distinct rows, seeded `ChaCha8Rng`); up to 100 iterations of
//! assign-to-nearest (L2) → stop if no assignment changed → recompute means.
//! An empty cluster ends the replicate with an error, as in Table 2-1; with
//! [`EmptyClusterPolicy::SkipReplicate`] that replicate is dropped instead
//! and counted in [`KMeans::skipped_replicates`]. The replicate with the
//! lowest within-cluster sum of squares wins.
//!
//! # Example
//! ```
//! use ndarray::array;
//! use terra_core::learn::{Fit, Predict};
//! use terra_learn::kmeans::KMeansParams;
//! let x = array![[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [5.1, 5.0]];
//! let model = KMeansParams::new(2).replicates(5).seed(1).fit(&x.view())?;
//! let a = model.predict(x.view())?;
//! assert_eq!(a[0], a[1]);
//! assert_ne!(a[0], a[2]);
//! # Ok::<(), terra_learn::kmeans::KMeansError>(())
//! ```

mod error;
mod model;
mod params;

pub use error::KMeansError;
pub use model::KMeans;
pub use params::{EmptyClusterPolicy, KMeansParams};
