//! Gaussian mixture models by EM with full covariances (Bilmes 1998), the
//! distribution-model novelty baseline of 3.2.2.3.2: fit the known class,
//! threshold the log-density of new points.
//!
//! Written here rather than taken from `linfa-clustering`, which would pull a
//! second `ndarray` version into the tree (see ARCHITECTURE.md).
//!
//! * [`GmmParams`] — components, covariance regularization (added to every
//!   covariance diagonal), tolerance, iterations, initializations
//!   ([`GmmInit::KMeans`] or [`GmmInit::RandomPoints`]), seed.
//! * [`GaussianMixture`] — weights, means, covariances;
//!   [`GaussianMixture::log_density`], [`GaussianMixture::responsibilities`].
//! * [`select_n_components`] — number of components by k-fold
//!   cross-validated held-out log-likelihood.
//!
//! # Example
//! ```
//! use ndarray::array;
//! use terra_core::learn::Fit;
//! use terra_learn::mixture::GmmParams;
//! let x = array![[0.0, 0.1], [0.2, -0.1], [-0.1, 0.0], [5.0, 5.1], [5.2, 4.9], [4.9, 5.0]];
//! let gmm = GmmParams::new(2).seed(3).fit(&x.view())?;
//! let ld = gmm.log_density(array![[0.0, 0.0], [20.0, 20.0]].view())?;
//! assert!(ld[0] > ld[1]);
//! # Ok::<(), terra_learn::mixture::GmmError>(())
//! ```

mod error;
mod model;
mod params;

pub use error::GmmError;
pub use model::{ComponentSelection, GaussianMixture, select_n_components};
pub use params::{GmmInit, GmmParams};
