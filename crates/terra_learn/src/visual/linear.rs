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

use crate::svm::exp::{exp_nonpositive_with, madd};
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

/// Points evaluated side by side (one per SIMD lane).
pub(crate) const LANES: usize = 8;

type Lanes = [f64; LANES];

/// Per-thread scratch space of the lane kernel.
#[derive(Debug, Clone)]
pub(crate) struct Scratch {
    /// Inputs, `dim` x lanes.
    x: Vec<Lanes>,
    /// Pairwise probabilities `r[i * k + j]`.
    r: Vec<Lanes>,
    /// Coupling matrix, then its Cholesky factor.
    q: Vec<Lanes>,
    /// Class probabilities.
    p: Vec<Lanes>,
    /// Running products of clamped probabilities.
    prod: Vec<Lanes>,
    /// `A f + B` per pair and lane (pair-major).
    f: Vec<f64>,
    /// `exp(-|A f + B|)` per pair and lane.
    e: Vec<f64>,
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
        let k = self.k;
        Scratch {
            x: vec![[0.0; LANES]; self.dim],
            r: vec![[0.0; LANES]; k * k],
            q: vec![[0.0; LANES]; k * k],
            p: vec![[0.0; LANES]; k],
            prod: vec![[1.0; LANES]; k],
            f: vec![0.0; self.pairs.len() * LANES],
            e: vec![0.0; self.pairs.len() * LANES],
        }
    }

    /// Class probabilities of up to [`LANES`] points: `rows` holds them
    /// row-major (`dim` values each, unscaled); `out` receives `k` values
    /// per point (caller's label order).
    pub(crate) fn probabilities_rows(&self, rows: &[f64], scratch: &mut Scratch, out: &mut [f64]) {
        let m = rows.len() / self.dim;
        debug_assert!(m <= LANES && out.len() == m * self.k);
        for (l, row) in rows.chunks_exact(self.dim).enumerate() {
            for (d, &v) in row.iter().enumerate() {
                scratch.x[d][l] = v;
            }
        }
        for x in scratch.x.iter_mut() {
            x[m..].fill(0.0);
        }
        self.dispatch_lanes(scratch);
        for (l, o) in out.chunks_exact_mut(self.k).enumerate() {
            for (c, v) in o.iter_mut().enumerate() {
                *v = scratch.p[c][l];
            }
        }
    }

    /// Per class, `sum over pixels of ln max(p_c, floor)` for the columns
    /// `first_col..first_col + dim` of `pixels`, into `sum_log` (`k`
    /// values). Products of `block` clamped probabilities per lane cannot
    /// underflow, so logs are taken once per `block` pixels per lane.
    pub(crate) fn sum_log_probabilities<const W: usize>(
        &self,
        pixels: &[[f32; W]],
        first_col: usize,
        floor: f64,
        sum_log: &mut [f64],
        s: &mut Scratch,
    ) {
        let k = self.k;
        let block = product_block(floor);
        sum_log.fill(0.0);
        for prod in s.prod.iter_mut() {
            *prod = [1.0; LANES];
        }
        let mut batches = 0;
        for chunk in pixels.chunks(LANES) {
            let m = chunk.len();
            for (d, x) in s.x.iter_mut().enumerate() {
                for (l, px) in chunk.iter().enumerate() {
                    x[l] = f64::from(px[first_col + d]);
                }
                x[m..].fill(0.0);
            }
            self.dispatch_lanes(s);
            for c in 0..k {
                let (p, prod) = (&mut s.p[c], &mut s.prod[c]);
                // Inactive lanes contribute log 1 = 0.
                p[m..].fill(1.0);
                for l in 0..LANES {
                    prod[l] *= p[l].max(floor);
                }
            }
            batches += 1;
            if batches == block {
                flush(&mut s.prod, sum_log);
                batches = 0;
            }
        }
        flush(&mut s.prod, sum_log);
    }

    /// [`lanes`](Self::lanes) compiled for the best instruction set present.
    fn dispatch_lanes(&self, s: &mut Scratch) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: AVX-512F and FMA are present (checked just above),
                // the only requirement of `lanes_avx512`.
                #[allow(unsafe_code)]
                unsafe {
                    self.lanes_avx512(s);
                }
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: AVX2 and FMA are present (checked just above), the
                // only requirement of `lanes_avx2`.
                #[allow(unsafe_code)]
                unsafe {
                    self.lanes_avx2(s);
                }
                return;
            }
        }
        self.lanes::<false>(s);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn lanes_avx512(&self, s: &mut Scratch) {
        self.lanes::<true>(s);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn lanes_avx2(&self, s: &mut Scratch) {
        self.lanes::<true>(s);
    }

    /// Probabilities of the [`LANES`] points in `s.x` into `s.p`: decision
    /// values by the collapsed weights (eq. D-14), LIBSVM's Platt sigmoid
    /// and clip, then the exact coupling. Fixed-length lane loops are what
    /// LLVM vectorizes.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn lanes<const FMA: bool>(&self, s: &mut Scratch) {
        let k = self.k;
        let dim = self.dim;
        // Decision values, then A f + B, of every pair and lane.
        for (p, f) in s.f.chunks_exact_mut(LANES).enumerate() {
            let wp = &self.w[p * dim..(p + 1) * dim];
            let mut dec = [self.b[p]; LANES];
            for (d, &wv) in wp.iter().enumerate() {
                let x = &s.x[d];
                for l in 0..LANES {
                    dec[l] = madd::<FMA>(wv, x[l], dec[l]);
                }
            }
            let (a, b) = (self.prob_a[p], self.prob_b[p]);
            for l in 0..LANES {
                f[l] = madd::<FMA>(dec[l], a, b);
            }
        }
        // LIBSVM's sigmoid_predict, branch-free: both of its branches
        // evaluate exp(-|A f + B|). One flat loop over all pairs and lanes
        // (a loop of 8 would be unrolled before it could be vectorized).
        for (e, &f) in s.e.iter_mut().zip(s.f.iter()) {
            *e = exp_nonpositive_with::<FMA>(-f.abs());
        }
        for (p, &(i, j)) in self.pairs.iter().enumerate() {
            let f = &s.f[p * LANES..(p + 1) * LANES];
            let e = &s.e[p * LANES..(p + 1) * LANES];
            let mut rij = [0.0; LANES];
            let mut rji = [0.0; LANES];
            for l in 0..LANES {
                let num = if f[l] >= 0.0 { e[l] } else { 1.0 };
                rij[l] =
                    (num / (1.0 + e[l])).clamp(MIN_PAIR_PROBABILITY, 1.0 - MIN_PAIR_PROBABILITY);
                rji[l] = 1.0 - rij[l];
            }
            s.r[i * k + j] = rij;
            s.r[j * k + i] = rji;
        }
        if k == 2 {
            s.p[0] = s.r[1];
            s.p[1] = s.r[2];
            return;
        }
        match k {
            3 => couple_lanes::<FMA, 3>(k, &s.r, &mut s.q, &mut s.p),
            4 => couple_lanes::<FMA, 4>(k, &s.r, &mut s.q, &mut s.p),
            5 => couple_lanes::<FMA, 5>(k, &s.r, &mut s.q, &mut s.p),
            6 => couple_lanes::<FMA, 6>(k, &s.r, &mut s.q, &mut s.p),
            _ => couple_lanes::<FMA, 0>(k, &s.r, &mut s.q, &mut s.p),
        }
    }
}

/// Add `ln` of every lane's product to its class and reset the products.
fn flush(prod: &mut [Lanes], sum_log: &mut [f64]) {
    for (pr, sl) in prod.iter_mut().zip(sum_log.iter_mut()) {
        for v in pr.iter_mut() {
            *sl += v.ln();
            *v = 1.0;
        }
    }
}

/// Pixels per lane whose clamped probabilities can be multiplied without
/// underflow (`floor^block >= 1e-299`, far above the smallest normal f64).
pub(crate) fn product_block(floor: f64) -> usize {
    ((299.0 / -floor.log10()).floor() as usize).clamp(1, 64)
}

/// Solve the Wu–Lin–Weng coupling exactly for every lane: `Q z = 1`,
/// `p = z / Σ z`, with `Q_tt = Σ_{j≠t} r_jt²`, `Q_tj = -r_jt r_tj` (LIBSVM's
/// `multiclass_probability`), by Cholesky in place in `q`.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn couple_lanes<const FMA: bool, const K: usize>(
    k_runtime: usize,
    r: &[Lanes],
    q: &mut [Lanes],
    p: &mut [Lanes],
) {
    // A compile-time class count lets the loops unroll (K = 0: run time).
    let k = if K == 0 { k_runtime } else { K };
    for t in 0..k {
        let mut diag = [0.0; LANES];
        for j in 0..k {
            if j != t {
                let (rjt, rtj) = (&r[j * k + t], &r[t * k + j]);
                let mut off = [0.0; LANES];
                for l in 0..LANES {
                    diag[l] = madd::<FMA>(rjt[l], rjt[l], diag[l]);
                    off[l] = -rjt[l] * rtj[l];
                }
                q[t * k + j] = off;
            }
        }
        q[t * k + t] = diag;
    }
    // Cholesky: the lower triangle of q becomes L (diagonal stored inverted).
    for j in 0..k {
        let mut d = q[j * k + j];
        for m in 0..j {
            let ljm = q[j * k + m];
            for l in 0..LANES {
                d[l] = madd::<FMA>(-ljm[l], ljm[l], d[l]);
            }
        }
        let mut inv = [0.0; LANES];
        for l in 0..LANES {
            inv[l] = 1.0 / d[l].max(f64::MIN_POSITIVE).sqrt();
        }
        q[j * k + j] = inv;
        for i in j + 1..k {
            let mut acc = q[i * k + j];
            for m in 0..j {
                let (lim, ljm) = (q[i * k + m], q[j * k + m]);
                for l in 0..LANES {
                    acc[l] = madd::<FMA>(-lim[l], ljm[l], acc[l]);
                }
            }
            for l in 0..LANES {
                acc[l] *= inv[l];
            }
            q[i * k + j] = acc;
        }
    }
    // L y = 1, then Lᵀ z = y (z in p).
    for i in 0..k {
        let mut acc = [1.0; LANES];
        for m in 0..i {
            let (lim, pm) = (q[i * k + m], p[m]);
            for l in 0..LANES {
                acc[l] = madd::<FMA>(-lim[l], pm[l], acc[l]);
            }
        }
        let inv = q[i * k + i];
        for l in 0..LANES {
            acc[l] *= inv[l];
        }
        p[i] = acc;
    }
    for i in (0..k).rev() {
        let mut acc = p[i];
        for m in i + 1..k {
            let (lmi, pm) = (q[m * k + i], p[m]);
            for l in 0..LANES {
                acc[l] = madd::<FMA>(-lmi[l], pm[l], acc[l]);
            }
        }
        let inv = q[i * k + i];
        for l in 0..LANES {
            acc[l] *= inv[l];
        }
        p[i] = acc;
    }
    let mut total = [0.0; LANES];
    for c in 0..k {
        for l in 0..LANES {
            total[l] += p[c][l];
        }
    }
    let uniform = 1.0 / k as f64;
    let mut inv_total = [0.0; LANES];
    for l in 0..LANES {
        inv_total[l] = 1.0 / total[l];
    }
    for c in 0..k {
        for l in 0..LANES {
            // Q is positive definite for r in [1e-7, 1 - 1e-7], so total > 0;
            // the uninformed answer guards against the impossible case.
            p[c][l] = if total[l] > 0.0 && total[l].is_finite() {
                (p[c][l] * inv_total[l]).max(0.0)
            } else {
                uniform
            };
        }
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
    /// the SVM engine's LIBSVM-faithful probabilities on scaled rows, for
    /// two classes (no coupling), a compile-time class count (4) and a run
    /// time one (7).
    #[test]
    fn matches_svm_engine_probabilities() {
        for k in [2usize, 4, 7] {
            check_against_engine(k);
        }
    }

    fn check_against_engine(k: usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(5 + k as u64);
        let n = 40;
        let x = Array2::from_shape_fn((k * n, 3), |(i, j)| {
            10.0 * ((i / n) as f64 * 0.6 + j as f64 * 0.2) + rng.random_range(-8.0..8.0) + 3.0
        });
        // Labels deliberately out of order: 3k, 3k-3, ..., 3.
        let label_of = |c: usize| 3 * (k - c) as i32;
        let y: Vec<i32> = (0..k * n).map(|i| label_of(i / n)).collect();
        let scaling = FeatureScaling::fit(x.view());
        let xs = scaling.apply(x.view());
        let svm = SvmParams::c_svc(Kernel::Linear)
            .c(10.0)
            .probability(true)
            .seed(3)
            .fit(&Dataset::new(xs.clone(), y).unwrap())
            .unwrap();
        let reference = svm.predict_probabilities(xs.view()).unwrap();
        let mut labels: Vec<i32> = (0..k).map(label_of).collect();
        labels.sort_unstable();
        let fast = LinearProbabilityModel::new(&svm, &scaling, &labels, "test").unwrap();
        let mut scratch = fast.scratch();
        let svm_labels = svm.labels();
        let mut worst: f64 = 0.0;
        let xs = x.as_slice().unwrap();
        // Batches of 7 rows: partial lane batches.
        for (b, chunk) in xs.chunks(7 * 3).enumerate() {
            let m = chunk.len() / 3;
            let mut out = vec![0.0; m * k];
            fast.probabilities_rows(chunk, &mut scratch, &mut out);
            for (i, o) in out.chunks(k).enumerate() {
                assert!((o.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                let refrow = reference.row(b * 7 + i);
                for (c, &l) in svm_labels.iter().enumerate() {
                    let ours = o[labels.iter().position(|&m| m == l).unwrap()];
                    worst = worst.max((ours - refrow[c]).abs());
                }
            }
        }
        // LIBSVM stops its iteration at a residual of 0.005 / k.
        assert!(worst < 5e-3, "{k} classes: max difference {worst}");
        if k == 2 {
            // No coupling: the same Platt sigmoid up to the vectorized exp.
            assert!(worst < 1e-12, "two classes: {worst}");
        }
    }

    #[test]
    fn product_block_cannot_underflow() {
        for floor in [1e-7, 1e-3, 1e-12, 0.009] {
            let b = product_block(floor);
            assert!(b >= 1);
            assert!(floor.powi(b as i32) > 1e-300, "{floor}: {b}");
        }
    }
}
