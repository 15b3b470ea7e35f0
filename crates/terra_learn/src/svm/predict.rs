//! Our batch prediction engine (App. D): dense rows, row blocks in parallel
//! (rayon), kernel blocks through a matrix product (`matrixmultiply` via
//! ndarray, runtime AVX2/FMA) and a vectorized `exp`.
//!
//! * **RBF**: `K = exp(-gamma (|x|² + |s|² - 2 x·s))` for a block of rows
//!   against all support vectors: one GEMM for `x·s`, one vectorized pass
//!   for the exponentials (compiled twice, baseline and AVX2+FMA, chosen at
//!   run time), one GEMM with the pair-coefficient matrix.
//! * **Linear**: the coefficients collapse to `w = sum_i y_i alpha_i x_i`
//!   per class pair (eq. D-14): one small GEMM.
//! * **Polynomial**: expanded into monomial weights (eq. D-18) when the
//!   number of monomials `(n+d)!/(n!d!)` is below `n_sv * n`; otherwise like
//!   RBF with `(gamma x·s + r)^d`.
//! * **Sigmoid**: like RBF with `tanh(gamma x·s + r)`.
//!
//! Decision values then give labels (one-vs-one vote, ties to the lower
//! class index as in LIBSVM) or probabilities (Platt sigmoid per pair,
//! clipped to [1e-7, 1 - 1e-7], Wu–Lin–Weng pairwise coupling in the
//! `coupling` module), as LIBSVM's `svm_predict_values` /
//! `svm_predict_probability` do.

use ndarray::linalg::general_mat_mul;
use ndarray::{Array2, ArrayView2, ArrayViewMut2, s};
use rayon::prelude::*;

use super::coupling::{BatchCoupling, LANES as COUPLING_LANES};
#[cfg(test)]
use super::coupling::{MIN_PAIR_PROBABILITY, sigmoid_predict};
use super::params::{Kernel, SvmKind};
use super::parts::ModelParts;
use super::rbf::RbfTables;

/// Rows per parallel work item: the kernel block is `ROW_BLOCK x n_sv`
/// doubles (1.2 MB for 2400 support vectors, so it stays in L2/L3).
const ROW_BLOCK: usize = 64;

/// How decision values are computed.
#[derive(Debug, Clone)]
enum Path {
    /// `dec = x · w - rho`, `w` is `n_features x n_pairs` (eq. D-14).
    Linear { w: Array2<f64> },
    /// `dec = sum_m w[m] * monomial_m(x) - rho` (eq. D-18, D-19).
    Monomial {
        monomials: Monomials,
        w: Array2<f64>,
    },
    /// Fused RBF tiles (the `rbf` module).
    Rbf(RbfTables),
    /// Kernel block against every support vector.
    Kernel,
}

/// The monomials of degree <= d in n variables, in a tree order: monomial
/// `m > 0` is `monomial[parent[m]] * x[var[m]]`, with `var` non-decreasing
/// along each chain so every monomial appears once.
#[derive(Debug, Clone)]
struct Monomials {
    parent: Vec<usize>,
    var: Vec<usize>,
    /// Total degree of each monomial.
    degree: Vec<u32>,
}

impl Monomials {
    fn new(n: usize, d: u32) -> Self {
        let mut parent = vec![0];
        let mut var = vec![0];
        let mut degree = vec![0];
        // Breadth-first by degree: extend each monomial by variables >= its last one.
        let mut frontier: Vec<(usize, usize)> = vec![(0, 0)]; // (index, min var)
        for deg in 1..=d {
            let mut next = Vec::new();
            for &(idx, min_var) in &frontier {
                for v in min_var..n {
                    parent.push(idx);
                    var.push(v);
                    degree.push(deg);
                    next.push((parent.len() - 1, v));
                }
            }
            frontier = next;
        }
        Self {
            parent,
            var,
            degree,
        }
    }

    fn len(&self) -> usize {
        self.parent.len()
    }

    fn eval(&self, x: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        for m in 1..self.parent.len() {
            out[m] = out[self.parent[m]] * x[self.var[m]];
        }
    }

    /// Multinomial `d! / (a_0! a_1! ... a_n!)` with `a_0 = d - degree`, per monomial.
    fn multinomials(&self, d: u32) -> Vec<f64> {
        let fact = |k: u32| (1..=k).fold(1.0f64, |acc, i| acc * f64::from(i));
        (0..self.len())
            .map(|m| {
                // Count variable multiplicities along the chain.
                let mut counts: Vec<(usize, u32)> = Vec::new();
                let mut node = m;
                while node != 0 {
                    let v = self.var[node];
                    match counts.iter_mut().find(|(var, _)| *var == v) {
                        Some(entry) => entry.1 += 1,
                        None => counts.push((v, 1)),
                    }
                    node = self.parent[node];
                }
                let a0 = d - self.degree[m];
                let mut value = fact(d) / fact(a0);
                for &(_, c) in &counts {
                    value /= fact(c);
                }
                value
            })
            .collect()
    }
}

/// Number of monomials of degree <= d in n variables, `(n+d)! / (n! d!)`,
/// saturating (it only decides whether the expansion pays off).
fn monomial_count(n: usize, d: u32) -> usize {
    let mut count: u128 = 1;
    for i in 1..=u128::from(d) {
        count = count * (n as u128 + i) / i;
        if count > usize::MAX as u128 {
            return usize::MAX;
        }
    }
    count as usize
}

/// Precomputed prediction state of a model.
#[derive(Debug, Clone)]
pub(crate) struct Engine {
    /// `(i, j)` class indices of each decision value.
    pairs: Vec<(usize, usize)>,
    /// Coefficient of support vector `s` in pair `p`: `n_sv x n_pairs`.
    pair_coef: Array2<f64>,
    path: Path,
}

impl Engine {
    pub(crate) fn new(parts: &ModelParts) -> Self {
        let n_sv = parts.support_vectors.nrows();
        let (pairs, pair_coef) = match parts.kind {
            SvmKind::OneClass => {
                let mut coef = Array2::zeros((n_sv, 1));
                coef.column_mut(0).assign(&parts.sv_coef.row(0));
                (vec![(0, 1)], coef)
            }
            SvmKind::CSvc => {
                let k = parts.labels.len();
                let mut start = vec![0usize; k];
                for i in 1..k {
                    start[i] = start[i - 1] + parts.n_sv_per_class[i - 1];
                }
                let mut pairs = Vec::new();
                let mut coef = Array2::zeros((n_sv, k * (k - 1) / 2));
                for i in 0..k {
                    for j in i + 1..k {
                        let p = pairs.len();
                        for s in start[i]..start[i] + parts.n_sv_per_class[i] {
                            coef[[s, p]] = parts.sv_coef[[j - 1, s]];
                        }
                        for s in start[j]..start[j] + parts.n_sv_per_class[j] {
                            coef[[s, p]] = parts.sv_coef[[i, s]];
                        }
                        pairs.push((i, j));
                    }
                }
                (pairs, coef)
            }
        };
        let sv = &parts.support_vectors;
        let n = sv.ncols();
        let path = match parts.kernel {
            Kernel::Linear => Path::Linear {
                w: sv.t().dot(&pair_coef),
            },
            Kernel::Polynomial {
                degree,
                gamma,
                coef0,
            } if monomial_count(n, degree) < n_sv.saturating_mul(n) => {
                let monomials = Monomials::new(n, degree);
                let n_mon = monomials.len();
                // Per support vector, monomial values of (gamma * s); weights
                // w[m, p] = multinomial * r^{a0} * sum_s coef[s, p] * mono_m(gamma s).
                let mut mono_sv = Array2::zeros((n_sv, n_mon));
                let mut scaled = vec![0.0; n];
                for (srow, mut out) in sv.outer_iter().zip(mono_sv.outer_iter_mut()) {
                    for (dst, &v) in scaled.iter_mut().zip(srow.iter()) {
                        *dst = gamma * v;
                    }
                    let out = out
                        .as_slice_mut()
                        .expect("row of a standard-layout array is contiguous");
                    monomials.eval(&scaled, out);
                }
                let mut w = mono_sv.t().dot(&pair_coef);
                let multinomials = monomials.multinomials(degree);
                for (m, mut row) in w.outer_iter_mut().enumerate() {
                    let a0 = degree - monomials.degree[m];
                    let factor = multinomials[m] * coef0.powi(a0 as i32);
                    row.mapv_inplace(|v| v * factor);
                }
                Path::Monomial { monomials, w }
            }
            Kernel::Rbf { gamma } => Path::Rbf(RbfTables::new(sv.view(), &pair_coef, gamma)),
            _ => Path::Kernel,
        };
        Self {
            pairs,
            pair_coef,
            path,
        }
    }

    /// Decision values for rows already checked for width and finiteness.
    pub(crate) fn decision_values(
        &self,
        parts: &ModelParts,
        x: ArrayView2<'_, f64>,
    ) -> Array2<f64> {
        let n_rows = x.nrows();
        let n_pairs = self.pairs.len();
        let x = x.as_standard_layout();
        let x = x.view();
        let mut out = Array2::<f64>::zeros((n_rows, n_pairs));
        if n_rows == 0 {
            return out;
        }
        let n_sv = parts.support_vectors.nrows();
        let rho = &parts.rho;
        let sv = parts.support_vectors.view();
        // Invariant: `out` is freshly allocated in standard layout.
        let out_slice = out.as_slice_mut().expect("fresh array is contiguous");
        match &self.path {
            Path::Linear { w } => {
                out_slice
                    .par_chunks_mut(ROW_BLOCK * n_pairs)
                    .enumerate()
                    .for_each(|(b, chunk)| {
                        let r0 = b * ROW_BLOCK;
                        let rows = chunk.len() / n_pairs;
                        let xb = x.slice(s![r0..r0 + rows, ..]);
                        let mut o = ArrayViewMut2::from_shape((rows, n_pairs), chunk)
                            .expect("chunk length is rows * n_pairs");
                        general_mat_mul(1.0, &xb, w, 0.0, &mut o);
                        subtract_rho(&mut o, rho);
                    });
            }
            Path::Monomial { monomials, w } => {
                let n_mon = monomials.len();
                out_slice
                    .par_chunks_mut(ROW_BLOCK * n_pairs)
                    .enumerate()
                    .for_each_init(
                        || vec![0.0; ROW_BLOCK * n_mon],
                        |buf, (b, chunk)| {
                            let r0 = b * ROW_BLOCK;
                            let rows = chunk.len() / n_pairs;
                            for (i, xrow) in x.slice(s![r0..r0 + rows, ..]).outer_iter().enumerate()
                            {
                                let xrow =
                                    xrow.as_slice().expect("standard-layout row is contiguous");
                                monomials.eval(xrow, &mut buf[i * n_mon..(i + 1) * n_mon]);
                            }
                            let mono = ArrayView2::from_shape((rows, n_mon), &buf[..rows * n_mon])
                                .expect("buffer holds rows * n_mon values");
                            let mut o = ArrayViewMut2::from_shape((rows, n_pairs), chunk)
                                .expect("chunk length is rows * n_pairs");
                            general_mat_mul(1.0, &mono, w, 0.0, &mut o);
                            subtract_rho(&mut o, rho);
                        },
                    );
            }
            Path::Rbf(tables) => {
                let n_features = x.ncols();
                // Invariant: `x` is in standard layout (as_standard_layout above).
                let x_slice = x.as_slice().expect("standard-layout input is contiguous");
                out_slice
                    .par_chunks_mut(ROW_BLOCK * n_pairs)
                    .enumerate()
                    .for_each(|(b, chunk)| {
                        let r0 = b * ROW_BLOCK;
                        let rows = chunk.len() / n_pairs;
                        tables.sums(&x_slice[r0 * n_features..(r0 + rows) * n_features], chunk);
                        for row in chunk.chunks_mut(n_pairs) {
                            for (v, r) in row.iter_mut().zip(rho) {
                                *v -= r;
                            }
                        }
                    });
            }
            Path::Kernel => {
                let kernel = parts.kernel;
                out_slice
                    .par_chunks_mut(ROW_BLOCK * n_pairs)
                    .enumerate()
                    .for_each_init(
                        || vec![0.0; ROW_BLOCK * n_sv],
                        |buf, (b, chunk)| {
                            let r0 = b * ROW_BLOCK;
                            let rows = chunk.len() / n_pairs;
                            let xb = x.slice(s![r0..r0 + rows, ..]);
                            let mut g =
                                ArrayViewMut2::from_shape((rows, n_sv), &mut buf[..rows * n_sv])
                                    .expect("buffer holds rows * n_sv values");
                            general_mat_mul(1.0, &xb, &sv.t(), 0.0, &mut g);
                            match kernel {
                                Kernel::Polynomial {
                                    degree,
                                    gamma,
                                    coef0,
                                } => {
                                    for v in buf[..rows * n_sv].iter_mut() {
                                        *v = powi_u32(gamma * *v + coef0, degree);
                                    }
                                }
                                Kernel::Sigmoid { gamma, coef0 } => {
                                    for v in buf[..rows * n_sv].iter_mut() {
                                        *v = (gamma * *v + coef0).tanh();
                                    }
                                }
                                // Linear and RBF models take Path::Linear / Path::Rbf.
                                Kernel::Linear | Kernel::Rbf { .. } => {}
                            }
                            let kb = ArrayView2::from_shape((rows, n_sv), &buf[..rows * n_sv])
                                .expect("buffer holds rows * n_sv values");
                            let mut o = ArrayViewMut2::from_shape((rows, n_pairs), chunk)
                                .expect("chunk length is rows * n_pairs");
                            general_mat_mul(1.0, &kb, &self.pair_coef, 0.0, &mut o);
                            subtract_rho(&mut o, rho);
                        },
                    );
            }
        }
        out
    }

    /// One-vs-one votes (C-SVC) or signs (one-class), as LIBSVM.
    pub(crate) fn labels_from_decision_values(
        &self,
        parts: &ModelParts,
        dec: ArrayView2<'_, f64>,
    ) -> Vec<i32> {
        match parts.kind {
            SvmKind::OneClass => dec
                .column(0)
                .iter()
                .map(|&v| if v > 0.0 { 1 } else { -1 })
                .collect(),
            SvmKind::CSvc => {
                let k = parts.labels.len();
                let rows: Vec<_> = dec.outer_iter().collect();
                rows.par_iter()
                    .with_min_len(1024)
                    .map_init(
                        || vec![0usize; k],
                        |votes, row| {
                            votes.iter_mut().for_each(|v| *v = 0);
                            for (&(i, j), &d) in self.pairs.iter().zip(row.iter()) {
                                if d > 0.0 {
                                    votes[i] += 1;
                                } else {
                                    votes[j] += 1;
                                }
                            }
                            let mut best = 0;
                            for c in 1..k {
                                if votes[c] > votes[best] {
                                    best = c;
                                }
                            }
                            parts.labels[best]
                        },
                    )
                    .collect()
            }
        }
    }

    /// Probabilities (`n_rows x n_classes`) from decision values.
    pub(crate) fn probabilities_from_decision_values(
        &self,
        parts: &ModelParts,
        dec: ArrayView2<'_, f64>,
    ) -> Array2<f64> {
        let n_rows = dec.nrows();
        match parts.kind {
            SvmKind::OneClass => {
                let mut out = Array2::zeros((n_rows, 2));
                for (mut o, &d) in out.outer_iter_mut().zip(dec.column(0).iter()) {
                    let p = one_class_probability(&parts.prob_density_marks, d);
                    o[0] = p;
                    o[1] = 1.0 - p;
                }
                out
            }
            SvmKind::CSvc => {
                let k = parts.labels.len();
                let mut out = Array2::<f64>::zeros((n_rows, k));
                let dec = dec.as_standard_layout();
                let n_pairs = self.pairs.len();
                let dec_slice = dec.as_slice().expect("standard layout is contiguous");
                let out_slice = out.as_slice_mut().expect("fresh array is contiguous");
                out_slice
                    .par_chunks_mut(k * ROW_BLOCK)
                    .zip(dec_slice.par_chunks(n_pairs * ROW_BLOCK))
                    .for_each_init(
                        || BatchCoupling::new(k),
                        |scratch, (o, d)| {
                            for (ob, db) in o
                                .chunks_mut(k * COUPLING_LANES)
                                .zip(d.chunks(n_pairs * COUPLING_LANES))
                            {
                                scratch.probabilities(
                                    &self.pairs,
                                    db,
                                    &parts.prob_a,
                                    &parts.prob_b,
                                    ob,
                                );
                            }
                        },
                    );
                out
            }
        }
    }
}

fn subtract_rho(o: &mut ArrayViewMut2<'_, f64>, rho: &[f64]) {
    for mut row in o.outer_iter_mut() {
        for (v, r) in row.iter_mut().zip(rho) {
            *v -= r;
        }
    }
}

fn powi_u32(base: f64, exponent: u32) -> f64 {
    // Same square-and-multiply as LIBSVM's `powi`.
    let mut tmp = base;
    let mut ret = 1.0;
    let mut t = exponent;
    while t > 0 {
        if t % 2 == 1 {
            ret *= tmp;
        }
        tmp *= tmp;
        t /= 2;
    }
    ret
}

/// LIBSVM's `predict_one_class_probability`.
fn one_class_probability(marks: &[f64], dec_value: f64) -> f64 {
    let n = marks.len();
    if n == 0 {
        return 0.5;
    }
    if dec_value < marks[0] {
        return 0.001;
    }
    if dec_value > marks[n - 1] {
        return 0.999;
    }
    for (i, &mark) in marks.iter().enumerate().skip(1) {
        if dec_value < mark {
            return i as f64 / n as f64;
        }
    }
    0.999
}

/// Scratch space for Wu–Lin–Weng pairwise coupling (LIBSVM's
/// `multiclass_probability`, same operation order), one point at a time:
/// the reference for the batched `coupling` module.
#[cfg(test)]
struct Coupling {
    k: usize,
    r: Vec<f64>,
    q: Vec<f64>,
    qp: Vec<f64>,
}

#[cfg(test)]
impl Coupling {
    fn new(k: usize) -> Self {
        Self {
            k,
            r: vec![0.0; k * k],
            q: vec![0.0; k * k],
            qp: vec![0.0; k],
        }
    }

    // Index loops mirror LIBSVM's multiclass_probability line by line, so
    // that the floating-point operations happen in the same order.
    #[allow(clippy::needless_range_loop)]
    fn probabilities(
        &mut self,
        pairs: &[(usize, usize)],
        dec: &[f64],
        a: &[f64],
        b: &[f64],
        p: &mut [f64],
    ) {
        let k = self.k;
        for (idx, &(i, j)) in pairs.iter().enumerate() {
            let pr = sigmoid_predict(dec[idx], a[idx], b[idx])
                .clamp(MIN_PAIR_PROBABILITY, 1.0 - MIN_PAIR_PROBABILITY);
            self.r[i * k + j] = pr;
            self.r[j * k + i] = 1.0 - pr;
        }
        if k == 2 {
            p[0] = self.r[1];
            p[1] = self.r[k];
            return;
        }
        let r = &self.r;
        let q = &mut self.q;
        let qp = &mut self.qp;
        let max_iter = 100.max(k);
        let eps = 0.005 / k as f64;
        for t in 0..k {
            p[t] = 1.0 / k as f64;
            q[t * k + t] = 0.0;
            for j in 0..t {
                q[t * k + t] += r[j * k + t] * r[j * k + t];
                q[t * k + j] = q[j * k + t];
            }
            for j in t + 1..k {
                q[t * k + t] += r[j * k + t] * r[j * k + t];
                q[t * k + j] = -r[j * k + t] * r[t * k + j];
            }
        }
        for _ in 0..max_iter {
            let mut pqp = 0.0;
            for t in 0..k {
                qp[t] = 0.0;
                for j in 0..k {
                    qp[t] += q[t * k + j] * p[j];
                }
                pqp += p[t] * qp[t];
            }
            let mut max_error = 0.0f64;
            for t in 0..k {
                let error = (qp[t] - pqp).abs();
                if error > max_error {
                    max_error = error;
                }
            }
            if max_error < eps {
                break;
            }
            for t in 0..k {
                let diff = (-qp[t] + pqp) / q[t * k + t];
                p[t] += diff;
                pqp = (pqp + diff * (diff * q[t * k + t] + 2.0 * qp[t]))
                    / (1.0 + diff)
                    / (1.0 + diff);
                for j in 0..k {
                    qp[j] = (qp[j] + diff * q[t * k + j]) / (1.0 + diff);
                    p[j] /= 1.0 + diff;
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;

    #[test]
    fn monomial_count_matches_enumeration() {
        for n in 1..6 {
            for d in 1..5 {
                assert_eq!(
                    Monomials::new(n, d).len(),
                    monomial_count(n, d),
                    "n={n} d={d}"
                );
            }
        }
        assert_eq!(monomial_count(5, 3), 56); // the App. D example
    }

    #[test]
    fn multinomial_expansion_reproduces_the_kernel() {
        // (g x·s + r)^d == sum_m multinomial * r^a0 * mono(g s) * mono(x)
        let (n, d, g, r) = (3usize, 3u32, 0.7f64, 0.4f64);
        let x = [0.3, -1.2, 0.5];
        let sv = [1.1, 0.2, -0.4];
        let mono = Monomials::new(n, d);
        let mult = mono.multinomials(d);
        let mut mx = vec![0.0; mono.len()];
        let mut ms = vec![0.0; mono.len()];
        mono.eval(&x, &mut mx);
        let gs: Vec<f64> = sv.iter().map(|v| g * v).collect();
        mono.eval(&gs, &mut ms);
        let expanded: f64 = (0..mono.len())
            .map(|m| mult[m] * r.powi((d - mono.degree[m]) as i32) * ms[m] * mx[m])
            .sum();
        let dot: f64 = x.iter().zip(&sv).map(|(a, b)| a * b).sum();
        let direct = (g * dot + r).powi(d as i32);
        assert!((expanded - direct).abs() < 1e-12 * direct.abs().max(1.0));
    }

    #[test]
    fn batched_coupling_matches_one_point_at_a_time() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for k in [2usize, 3, 4, 6] {
            let pairs = crate::svm::parts::class_pairs(k);
            let np = pairs.len();
            let a: Vec<f64> = (0..np).map(|_| rng.random_range(-4.0..-0.5)).collect();
            let b: Vec<f64> = (0..np).map(|_| rng.random_range(-0.5..0.5)).collect();
            for rows in [1usize, 5, 8] {
                let dec: Vec<f64> = (0..rows * np)
                    .map(|_| rng.random_range(-3.0..3.0))
                    .collect();
                let mut batched = vec![0.0; rows * k];
                super::BatchCoupling::new(k).probabilities(&pairs, &dec, &a, &b, &mut batched);
                let mut single = Coupling::new(k);
                for row in 0..rows {
                    let mut p = vec![0.0; k];
                    single.probabilities(&pairs, &dec[row * np..(row + 1) * np], &a, &b, &mut p);
                    for t in 0..k {
                        let d = (p[t] - batched[row * k + t]).abs();
                        assert!(
                            d < 1e-12,
                            "k={k} row={row}: {} vs {}",
                            p[t],
                            batched[row * k + t]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn powi_matches_std() {
        for e in 0..8 {
            assert!((powi_u32(1.3, e) - 1.3f64.powi(e as i32)).abs() < 1e-12);
        }
    }
}
