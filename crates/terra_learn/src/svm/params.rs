//! [`SvmParams`]: SVM hyperparameters (a validating builder).

use super::error::{Result, SvmError};

/// SVM formulation (LIBSVM `-s`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SvmKind {
    /// C-support vector classification, one-vs-one for several classes
    /// (LIBSVM `-s 0`; eq. D-1 to D-3).
    CSvc,
    /// One-class SVM (Schölkopf et al.), novelty detection from one class
    /// (LIBSVM `-s 2`; thesis 3.2.2.3.1).
    OneClass,
}

/// Kernel function (Table D-1; LIBSVM `-t`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    /// `K(x, y) = x·y` (D-7).
    Linear,
    /// `K(x, y) = (gamma x·y + coef0)^degree` (D-8).
    Polynomial {
        /// Degree `d >= 1`.
        degree: u32,
        /// `gamma > 0`.
        gamma: f64,
        /// `r` (any finite value).
        coef0: f64,
    },
    /// `K(x, y) = exp(-gamma |x - y|²)` (D-9).
    Rbf {
        /// `gamma > 0`.
        gamma: f64,
    },
    /// `K(x, y) = tanh(gamma x·y + coef0)` (D-10).
    Sigmoid {
        /// `gamma > 0`.
        gamma: f64,
        /// `r` (any finite value).
        coef0: f64,
    },
}

impl Kernel {
    /// The kernel's `gamma` (0 for linear, which has none).
    pub fn gamma(&self) -> f64 {
        match *self {
            Kernel::Linear => 0.0,
            Kernel::Polynomial { gamma, .. }
            | Kernel::Rbf { gamma }
            | Kernel::Sigmoid { gamma, .. } => gamma,
        }
    }

    /// The same kernel with another `gamma` (no-op for linear).
    pub fn with_gamma(self, new_gamma: f64) -> Kernel {
        match self {
            Kernel::Linear => Kernel::Linear,
            Kernel::Polynomial { degree, coef0, .. } => Kernel::Polynomial {
                degree,
                gamma: new_gamma,
                coef0,
            },
            Kernel::Rbf { .. } => Kernel::Rbf { gamma: new_gamma },
            Kernel::Sigmoid { coef0, .. } => Kernel::Sigmoid {
                gamma: new_gamma,
                coef0,
            },
        }
    }

    /// Check the kernel parameters.
    ///
    /// # Errors
    /// [`SvmError::InvalidParameter`] for `gamma <= 0`, non-finite values or
    /// `degree == 0`.
    pub fn check(&self) -> Result<()> {
        let gamma_ok = |gamma: f64| {
            if gamma.is_finite() && gamma > 0.0 {
                Ok(())
            } else {
                Err(SvmError::InvalidParameter(format!(
                    "kernel gamma must be finite and > 0, got {gamma} (LIBSVM's default is 1/number of features)"
                )))
            }
        };
        let coef0_ok = |coef0: f64| {
            if coef0.is_finite() {
                Ok(())
            } else {
                Err(SvmError::InvalidParameter(format!(
                    "kernel coef0 must be finite, got {coef0}"
                )))
            }
        };
        match *self {
            Kernel::Linear => Ok(()),
            Kernel::Polynomial {
                degree,
                gamma,
                coef0,
            } => {
                if degree == 0 {
                    return Err(SvmError::InvalidParameter(
                        "polynomial degree must be >= 1 (degree 0 is a constant kernel)".into(),
                    ));
                }
                gamma_ok(gamma)?;
                coef0_ok(coef0)
            }
            Kernel::Rbf { gamma } => gamma_ok(gamma),
            Kernel::Sigmoid { gamma, coef0 } => {
                gamma_ok(gamma)?;
                coef0_ok(coef0)
            }
        }
    }
}

/// Default seed of the probability cross-validation (linfa's convention).
pub const DEFAULT_SEED: u64 = 42;

/// SVM hyperparameters. Build with [`SvmParams::c_svc`] or
/// [`SvmParams::one_class`], adjust with the builder methods, then call
/// [`Fit::fit`](terra_core::learn::Fit::fit).
///
/// Defaults follow LIBSVM's `svm-train`: `C = 1`, `nu = 0.5`,
/// tolerance `1e-3`, 100 MB kernel cache, shrinking on, no probabilities.
///
/// # Example
/// ```
/// use terra_learn::svm::{Kernel, SvmParams};
/// // The novelty detector of 3.2.2.2.2: known (+1) vs world (-1), cW/cA = 0.05.
/// let params = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 })
///     .c(1.0)
///     .class_weight(-1, 0.05)
///     .seed(7);
/// params.check()?;
/// # Ok::<(), terra_learn::svm::SvmError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SvmParams {
    pub(crate) kind: SvmKind,
    pub(crate) kernel: Kernel,
    pub(crate) c: f64,
    pub(crate) nu: f64,
    pub(crate) tolerance: f64,
    pub(crate) cache_size_mb: f64,
    pub(crate) shrinking: bool,
    pub(crate) probability: bool,
    pub(crate) class_weights: Vec<(i32, f64)>,
    pub(crate) seed: u64,
}

impl SvmParams {
    fn new(kind: SvmKind, kernel: Kernel) -> Self {
        Self {
            kind,
            kernel,
            c: 1.0,
            nu: 0.5,
            tolerance: 1e-3,
            cache_size_mb: 100.0,
            shrinking: true,
            probability: false,
            class_weights: Vec::new(),
            seed: DEFAULT_SEED,
        }
    }

    /// C-SVC with `kernel` (LIBSVM `-s 0`).
    pub fn c_svc(kernel: Kernel) -> Self {
        Self::new(SvmKind::CSvc, kernel)
    }

    /// One-class SVM with `kernel` (LIBSVM `-s 2`); labels are ignored in training.
    pub fn one_class(kernel: Kernel) -> Self {
        Self::new(SvmKind::OneClass, kernel)
    }

    /// Cost `C > 0` (LIBSVM `-c`; C-SVC only).
    pub fn c(mut self, c: f64) -> Self {
        self.c = c;
        self
    }

    /// `nu` in (0, 1] (LIBSVM `-n`; one-class only).
    pub fn nu(mut self, nu: f64) -> Self {
        self.nu = nu;
        self
    }

    /// Replace the kernel (LIBSVM `-t`, `-g`, `-d`, `-r`).
    pub fn kernel(mut self, kernel: Kernel) -> Self {
        self.kernel = kernel;
        self
    }

    /// Stopping tolerance of the solver (LIBSVM `-e`, default `1e-3`).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Kernel cache in MB (LIBSVM `-m`, default 100).
    pub fn cache_size_mb(mut self, cache_size_mb: f64) -> Self {
        self.cache_size_mb = cache_size_mb;
        self
    }

    /// Shrinking heuristics (LIBSVM `-h`, default on).
    pub fn shrinking(mut self, shrinking: bool) -> Self {
        self.shrinking = shrinking;
        self
    }

    /// Train probability estimates (LIBSVM `-b 1`).
    pub fn probability(mut self, probability: bool) -> Self {
        self.probability = probability;
        self
    }

    /// Multiply `C` by `weight` for class `label` (LIBSVM `-wi`); a later
    /// call for the same label replaces the earlier weight.
    pub fn class_weight(mut self, label: i32, weight: f64) -> Self {
        self.class_weights.retain(|&(l, _)| l != label);
        self.class_weights.push((label, weight));
        self
    }

    /// Seed of the cross-validation fold shuffle behind probability
    /// estimates (the only random choice in training).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The formulation.
    pub fn kind(&self) -> SvmKind {
        self.kind
    }

    /// The kernel.
    pub fn kernel_function(&self) -> Kernel {
        self.kernel
    }

    /// Cost `C`.
    pub fn cost(&self) -> f64 {
        self.c
    }

    /// Whether probability estimates are trained.
    pub fn has_probability(&self) -> bool {
        self.probability
    }

    /// Class weights `(label, weight)`.
    pub fn class_weights(&self) -> &[(i32, f64)] {
        &self.class_weights
    }

    /// Seed of the probability cross-validation.
    pub fn rng_seed(&self) -> u64 {
        self.seed
    }

    /// Validate every hyperparameter.
    ///
    /// # Errors
    /// [`SvmError::InvalidParameter`] naming the bad value.
    pub fn check(&self) -> Result<()> {
        self.kernel.check()?;
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SvmError::InvalidParameter(format!(
                    "{name} must be finite and > 0, got {v}"
                )))
            }
        };
        match self.kind {
            SvmKind::CSvc => positive("C", self.c)?,
            SvmKind::OneClass => {
                if !(self.nu.is_finite() && self.nu > 0.0 && self.nu <= 1.0) {
                    return Err(SvmError::InvalidParameter(format!(
                        "nu must be in (0, 1], got {}",
                        self.nu
                    )));
                }
            }
        }
        positive("tolerance (-e)", self.tolerance)?;
        positive("cache size (-m)", self.cache_size_mb)?;
        for &(label, weight) in &self.class_weights {
            if !(weight.is_finite() && weight > 0.0) {
                return Err(SvmError::InvalidParameter(format!(
                    "weight of class {label} must be finite and > 0, got {weight}"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_values() {
        assert!(
            SvmParams::c_svc(Kernel::Rbf { gamma: 0.0 })
                .check()
                .is_err()
        );
        assert!(
            SvmParams::c_svc(Kernel::Rbf { gamma: -1.0 })
                .check()
                .is_err()
        );
        assert!(SvmParams::c_svc(Kernel::Linear).c(0.0).check().is_err());
        assert!(
            SvmParams::c_svc(Kernel::Linear)
                .c(f64::NAN)
                .check()
                .is_err()
        );
        assert!(
            SvmParams::one_class(Kernel::Linear)
                .nu(1.5)
                .check()
                .is_err()
        );
        assert!(
            SvmParams::c_svc(Kernel::Linear)
                .class_weight(1, -2.0)
                .check()
                .is_err()
        );
        assert!(
            SvmParams::c_svc(Kernel::Polynomial {
                degree: 0,
                gamma: 1.0,
                coef0: 0.0
            })
            .check()
            .is_err()
        );
        assert!(
            SvmParams::c_svc(Kernel::Rbf { gamma: 0.5 })
                .c(10.0)
                .check()
                .is_ok()
        );
    }

    #[test]
    fn class_weight_replaces() {
        let p = SvmParams::c_svc(Kernel::Linear)
            .class_weight(1, 2.0)
            .class_weight(1, 3.0);
        assert_eq!(p.class_weights(), &[(1, 3.0)]);
    }
}
