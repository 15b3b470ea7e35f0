//! The per-frame fast path of the known-class classifier (App. D):
//! a linear C-SVC with probabilities collapsed to one weight vector per
//! class pair (eq. D-14), the feature standardisation folded into those
//! weights, Platt sigmoids and the Wu–Lin–Weng coupling solved exactly.
//!
//! LIBSVM couples the pairwise probabilities `r_ij` by an iteration that
//! stops when the optimality residual is below `0.005 / k`; the iteration
//! solves `min_p ½ pᵀQp` subject to `Σ p = 1` (Wu, Lin & Weng 2004,
//! method 2), whose unique solution is `p = z / Σz` with `Q z = 1` (`Q` is
//! positive definite when every `r_ij` lies in (0, 1), which the 1e-7 clip
//! guarantees). We solve that 5x5 (in general k x k) system by Cholesky per
//! pixel: the exact optimum instead of an approximation of it, several times
//! cheaper than the iteration; the two agree to LIBSVM's tolerance (tested
//! against [`SvmModel::predict_probabilities`]).

use std::collections::HashMap;

use crate::svm::{Kernel, SvmModel};

use super::common::FeatureScaling;
use super::error::{Result, VisualError};

/// LIBSVM's clip of pairwise probabilities.
const MIN_PAIR_PROBABILITY: f64 = 1e-7;

/// A linear C-SVC with probabilities, ready for per-pixel evaluation.
#[derive(Debug, Clone)]
pub(crate) struct LinearProbabilityModel {
    /// Number of classes.
    k: usize,
    /// Input width.
    dim: usize,
    /// Class indices `(i, j)` (in the caller's label order) of each pair;
    /// a positive decision value favours `i`.
    pairs: Vec<(usize, usize)>,
    /// Weights on *unscaled* features, `n_pairs x dim`, row-major.
    w: Vec<f64>,
    /// Offsets: `decision = w·x + b`.
    b: Vec<f64>,
    /// Platt `A` per pair.
    prob_a: Vec<f64>,
    /// Platt `B` per pair.
    prob_b: Vec<f64>,
}

/// Per-thread scratch space for [`LinearProbabilityModel::probabilities`].
#[derive(Debug, Clone)]
pub(crate) struct Scratch {
    r: Vec<f64>,
    q: Vec<f64>,
}

impl LinearProbabilityModel {
    /// Collapse `svm` (trained on features scaled by `scaling`) into per-pair
    /// weights on unscaled features; classes are reordered to `labels`.
    ///
    /// # Errors
    /// A model that is not linear C-SVC with probabilities, or whose labels
    /// differ from `labels`.
    pub(crate) fn new(
        svm: &SvmModel,
        scaling: &FeatureScaling,
        labels: &[i32],
        what: &str,
    ) -> Result<Self> {
        let parts = svm.parts();
        let bad = |message: String| VisualError::InvalidParameter {
            name: "svm",
            message: format!("{what}: {message}"),
        };
        if parts.kernel != Kernel::Linear || parts.prob_a.is_empty() {
            return Err(bad("expected a linear C-SVC with probabilities".into()));
        }
        let k = parts.labels.len();
        let dim = parts.support_vectors.ncols();
        if dim != scaling.dim() {
            return Err(bad(format!(
                "model has {dim} features, scaling {}",
                scaling.dim()
            )));
        }
        let ours: HashMap<i32, usize> = labels.iter().enumerate().map(|(i, &l)| (l, i)).collect();
        if k != labels.len() {
            return Err(bad(format!(
                "model has classes {:?}, expected {labels:?}",
                parts.labels
            )));
        }
        let mut index = Vec::with_capacity(k);
        for l in &parts.labels {
            match ours.get(l) {
                Some(&i) => index.push(i),
                None => {
                    return Err(bad(format!(
                        "model has classes {:?}, expected {labels:?}",
                        parts.labels
                    )));
                }
            }
        }
        let mut start = vec![0usize; k];
        for i in 1..k {
            start[i] = start[i - 1] + parts.n_sv_per_class[i - 1];
        }
        let sv = &parts.support_vectors;
        let mut pairs = Vec::new();
        let mut w = Vec::new();
        let mut b = Vec::new();
        for i in 0..k {
            for j in i + 1..k {
                let p = pairs.len();
                // Eq. D-14: w = sum_s coef_s s, over the pair's support vectors.
                let mut wp = vec![0.0; dim];
                for s in start[i]..start[i] + parts.n_sv_per_class[i] {
                    let c = parts.sv_coef[[j - 1, s]];
                    for (d, &v) in wp.iter_mut().zip(sv.row(s).iter()) {
                        *d += c * v;
                    }
                }
                for s in start[j]..start[j] + parts.n_sv_per_class[j] {
                    let c = parts.sv_coef[[i, s]];
                    for (d, &v) in wp.iter_mut().zip(sv.row(s).iter()) {
                        *d += c * v;
                    }
                }
                // Fold (x - mean) / scale into the weights.
                let mut offset = -parts.rho[p];
                for ((d, &m), &sc) in wp.iter_mut().zip(&scaling.mean).zip(&scaling.scale) {
                    *d /= sc;
                    offset -= *d * m;
                }
                w.extend_from_slice(&wp);
                b.push(offset);
                pairs.push((index[i], index[j]));
            }
        }
        Ok(Self {
            k,
            dim,
            pairs,
            w,
            b,
            prob_a: parts.prob_a.clone(),
            prob_b: parts.prob_b.clone(),
        })
    }

    /// Number of classes.
    pub(crate) fn n_classes(&self) -> usize {
        self.k
    }

    /// Input width.
    pub(crate) fn dim(&self) -> usize {
        self.dim
    }

    /// Fresh scratch space.
    pub(crate) fn scratch(&self) -> Scratch {
        Scratch {
            r: vec![0.0; self.k * self.k],
            q: vec![0.0; self.k * self.k],
        }
    }

    /// Class probabilities of one point `x` (unscaled, `dim` values) into
    /// `out` (`k` values, caller's label order).
    #[inline]
    pub(crate) fn probabilities<T: Copy + Into<f64>>(
        &self,
        x: &[T],
        scratch: &mut Scratch,
        out: &mut [f64],
    ) {
        let k = self.k;
        let dim = self.dim;
        let r = &mut scratch.r;
        for (p, &(i, j)) in self.pairs.iter().enumerate() {
            let wp = &self.w[p * dim..(p + 1) * dim];
            let mut dec = self.b[p];
            for (&wv, &xv) in wp.iter().zip(x) {
                dec += wv * xv.into();
            }
            let rij = sigmoid(dec, self.prob_a[p], self.prob_b[p])
                .clamp(MIN_PAIR_PROBABILITY, 1.0 - MIN_PAIR_PROBABILITY);
            r[i * k + j] = rij;
            r[j * k + i] = 1.0 - rij;
        }
        if k == 2 {
            out[0] = r[1];
            out[1] = r[k];
            return;
        }
        couple(k, r, &mut scratch.q, out);
    }
}

/// LIBSVM's `sigmoid_predict`.
#[inline]
fn sigmoid(decision_value: f64, a: f64, b: f64) -> f64 {
    let f_apb = decision_value * a + b;
    let e = (-f_apb.abs()).exp();
    if f_apb >= 0.0 {
        e / (1.0 + e)
    } else {
        1.0 / (1.0 + e)
    }
}

/// Solve the Wu–Lin–Weng coupling exactly: `Q z = 1`, `p = z / Σ z`, with
/// `Q_tt = Σ_{j≠t} r_jt²`, `Q_tj = -r_jt r_tj` (LIBSVM's
/// `multiclass_probability`), by Cholesky in place in `q`.
#[inline]
fn couple(k: usize, r: &[f64], q: &mut [f64], p: &mut [f64]) {
    for t in 0..k {
        let mut diag = 0.0;
        for j in 0..k {
            if j != t {
                let rjt = r[j * k + t];
                diag += rjt * rjt;
                q[t * k + j] = -rjt * r[t * k + j];
            }
        }
        q[t * k + t] = diag;
    }
    // Cholesky: lower triangle of q becomes L.
    for j in 0..k {
        let mut d = q[j * k + j];
        for m in 0..j {
            d -= q[j * k + m] * q[j * k + m];
        }
        let ljj = d.max(f64::MIN_POSITIVE).sqrt();
        q[j * k + j] = ljj;
        let inv = 1.0 / ljj;
        for i in j + 1..k {
            let mut s = q[i * k + j];
            for m in 0..j {
                s -= q[i * k + m] * q[j * k + m];
            }
            q[i * k + j] = s * inv;
        }
    }
    // L y = 1, then Lᵀ z = y (z in p).
    for i in 0..k {
        let mut s = 1.0;
        for m in 0..i {
            s -= q[i * k + m] * p[m];
        }
        p[i] = s / q[i * k + i];
    }
    for i in (0..k).rev() {
        let mut s = p[i];
        for m in i + 1..k {
            s -= q[m * k + i] * p[m];
        }
        p[i] = s / q[i * k + i];
    }
    let total: f64 = p.iter().sum();
    if total.is_finite() && total > 0.0 {
        let inv = 1.0 / total;
        for v in p.iter_mut() {
            *v = (*v * inv).max(0.0);
        }
    } else {
        // Unreachable for r in [1e-7, 1 - 1e-7] (Q positive definite);
        // fall back to the uninformed answer rather than NaN.
        p.fill(1.0 / k as f64);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::Dataset;
    use ndarray::Array2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use terra_core::learn::Fit;

    use crate::svm::SvmParams;

    /// The collapsed model with folded scaling and exact coupling agrees with
    /// the SVM engine's LIBSVM-faithful probabilities on scaled rows.
    #[test]
    fn matches_svm_engine_probabilities() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let k = 4;
        let n = 60;
        let x = Array2::from_shape_fn((k * n, 3), |(i, j)| {
            10.0 * ((i / n) as f64 * 0.6 + j as f64 * 0.2) + rng.random_range(-8.0..8.0) + 3.0
        });
        let y: Vec<i32> = (0..k * n).map(|i| [7, 2, 9, 4][i / n]).collect();
        let scaling = FeatureScaling::fit(x.view());
        let xs = scaling.apply(x.view());
        let svm = SvmParams::c_svc(Kernel::Linear)
            .c(10.0)
            .probability(true)
            .seed(3)
            .fit(&Dataset::new(xs.clone(), y).unwrap())
            .unwrap();
        let reference = svm.predict_probabilities(xs.view()).unwrap();
        let labels = vec![2, 4, 7, 9];
        let fast = LinearProbabilityModel::new(&svm, &scaling, &labels, "test").unwrap();
        let mut scratch = fast.scratch();
        let mut out = vec![0.0; k];
        let svm_labels = svm.labels();
        let mut worst: f64 = 0.0;
        for (row, refrow) in x.outer_iter().zip(reference.outer_iter()) {
            fast.probabilities(row.as_slice().unwrap(), &mut scratch, &mut out);
            assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            for (c, &l) in svm_labels.iter().enumerate() {
                let ours = out[labels.iter().position(|&m| m == l).unwrap()];
                worst = worst.max((ours - refrow[c]).abs());
            }
        }
        // LIBSVM stops its iteration at a residual of 0.005 / k.
        assert!(worst < 5e-3, "max difference {worst}");
    }
}
