//! [`GmmParams`].

use super::error::GmmError;

/// How each EM run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GmmInit {
    /// Hard responsibilities from a k-means run (one replicate per init).
    #[default]
    KMeans,
    /// Means at distinct random rows, the data covariance for every component.
    RandomPoints,
}

/// Hyperparameters of a Gaussian mixture (scikit-learn's defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct GmmParams {
    pub(crate) n_components: usize,
    pub(crate) reg_covar: f64,
    pub(crate) tolerance: f64,
    pub(crate) max_iterations: usize,
    pub(crate) n_init: usize,
    pub(crate) init: GmmInit,
    pub(crate) seed: u64,
}

impl GmmParams {
    /// `n_components` full-covariance components; `reg_covar = 1e-6`,
    /// tolerance `1e-3` on the mean log-likelihood, 100 iterations, 3 inits.
    pub fn new(n_components: usize) -> Self {
        Self {
            n_components,
            reg_covar: 1e-6,
            tolerance: 1e-3,
            max_iterations: 100,
            n_init: 3,
            init: GmmInit::KMeans,
            seed: 42,
        }
    }

    /// Added to every covariance diagonal (keeps them positive definite).
    pub fn reg_covar(mut self, v: f64) -> Self {
        self.reg_covar = v;
        self
    }

    /// Stop when the mean log-likelihood improves by less than this.
    pub fn tolerance(mut self, v: f64) -> Self {
        self.tolerance = v;
        self
    }

    /// Maximum EM iterations per initialization.
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Number of initializations; the best final likelihood wins.
    pub fn n_init(mut self, n: usize) -> Self {
        self.n_init = n;
        self
    }

    /// Initialization method.
    pub fn init(mut self, init: GmmInit) -> Self {
        self.init = init;
        self
    }

    /// Seed of the initializations.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Number of components.
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    /// Validate.
    ///
    /// # Errors
    /// [`GmmError::InvalidParameter`] naming the bad value.
    pub fn check(&self) -> Result<(), GmmError> {
        if self.n_components == 0 || self.max_iterations == 0 || self.n_init == 0 {
            return Err(GmmError::InvalidParameter(
                "components, iterations and initializations must be >= 1".into(),
            ));
        }
        if !(self.reg_covar.is_finite() && self.reg_covar >= 0.0) {
            return Err(GmmError::InvalidParameter(format!(
                "reg_covar must be >= 0, got {}",
                self.reg_covar
            )));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(GmmError::InvalidParameter(format!(
                "tolerance must be > 0, got {}",
                self.tolerance
            )));
        }
        Ok(())
    }
}
