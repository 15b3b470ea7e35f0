//! The parts of a fitted SVM as LIBSVM stores them: the data both the
//! model (`model.rs`) and the prediction engine (`predict.rs`) are built
//! from, in a file of its own so neither depends on the other's file.

use ndarray::Array2;

use super::params::{Kernel, SvmKind};

/// The one-against-one class pairs `(i, j)`, `i < j`, of `k` classes in
/// LIBSVM's order (pair index `p` counts them in this order).
pub(crate) fn class_pairs(k: usize) -> Vec<(usize, usize)> {
    (0..k)
        .flat_map(|i| (i + 1..k).map(move |j| (i, j)))
        .collect()
}

/// The parts of a fitted SVM, exactly as a LIBSVM model file holds them.
///
/// Support vectors are grouped by class in [`labels`](Self::labels) order
/// (`n_sv_per_class[0]` rows of class `labels[0]` first, ...). For class
/// pair `(i, j)`, `i < j` (pair index `p` counts the pairs in that order),
/// the decision value is
/// `sum_{s in i} sv_coef[j-1][s] K(s, x) + sum_{s in j} sv_coef[i][s] K(s, x) - rho[p]`,
/// and a positive value votes for class `labels[i]` (eq. D-3).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelParts {
    /// Formulation.
    pub kind: SvmKind,
    /// Kernel.
    pub kernel: Kernel,
    /// Class labels in LIBSVM order (empty for one-class).
    pub labels: Vec<i32>,
    /// Support vectors per class (empty for one-class).
    pub n_sv_per_class: Vec<usize>,
    /// Support vectors, one dense row each (`n_sv x n_features`).
    pub support_vectors: Array2<f64>,
    /// Coefficients `y_i alpha_i`, `(n_classes - 1) x n_sv` (one row for one-class).
    pub sv_coef: Array2<f64>,
    /// Offsets, one per class pair (one for one-class).
    pub rho: Vec<f64>,
    /// Platt sigmoid `A` per class pair (empty without probabilities).
    pub prob_a: Vec<f64>,
    /// Platt sigmoid `B` per class pair (empty without probabilities).
    pub prob_b: Vec<f64>,
    /// One-class probability density marks (empty without probabilities).
    pub prob_density_marks: Vec<f64>,
}
