//! A dense C-SVC trainer on `libsvm-rs`'s SMO solver.
//!
//! `libsvm-rs`'s own kernel walks sparse index lists for every kernel value;
//! for our dense feature rows that bookkeeping and the serial dependency
//! chain of one dot product at a time dominate training. This module hands
//! the same `Solver` a Q matrix over dense rows that computes kernel columns
//! four at a time (independent dependency chains), each dot product summed
//! in index order exactly as LIBSVM does, so the kernel values — and so the
//! solver path and the model — are LIBSVM's. The sub-problem set-up and
//! model assembly follow LIBSVM's `svm_train_one` / `svm_train` for C-SVC.

use libsvm_rs::cache::{Cache, Qfloat};
use libsvm_rs::qmatrix::QMatrix;
use libsvm_rs::solver::{Solver, SolverVariant};
use ndarray::{Array2, ArrayView2};

use super::exp::exp_nonpositive_with;
use super::params::Kernel;

/// Dense rows, row-major, swappable as the solver shrinks.
struct DenseSvcQ {
    n: usize,
    x: Vec<f64>,
    sq: Vec<f64>,
    y: Vec<i8>,
    qd: Vec<f64>,
    cache: Cache,
    kernel: Kernel,
}

#[inline(always)]
fn kernel_value(kernel: Kernel, dot: f64, sq_i: f64, sq_j: f64) -> f64 {
    match kernel {
        Kernel::Linear => dot,
        Kernel::Polynomial {
            degree,
            gamma,
            coef0,
        } => libsvm_rs::kernel::powi(gamma * dot + coef0, degree as i32),
        Kernel::Rbf { gamma } => (-gamma * (sq_i + sq_j - 2.0 * dot)).exp(),
        Kernel::Sigmoid { gamma, coef0 } => (gamma * dot + coef0).tanh(),
    }
}

/// `x_a · x_b` summed in index order (as LIBSVM's sparse `dot`).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for (u, v) in a.iter().zip(b) {
        s += u * v;
    }
    s
}

impl DenseSvcQ {
    fn new(x: Vec<f64>, n: usize, y: Vec<i8>, kernel: Kernel, cache_mb: f64) -> Self {
        let l = y.len();
        let sq: Vec<f64> = (0..l)
            .map(|i| dot(&x[i * n..(i + 1) * n], &x[i * n..(i + 1) * n]))
            .collect();
        let qd = (0..l)
            .map(|i| kernel_value(kernel, sq[i], sq[i], sq[i]))
            .collect();
        let cache = Cache::new(l, (cache_mb * 1_048_576.0) as usize);
        Self {
            n,
            x,
            sq,
            y,
            qd,
            cache,
            kernel,
        }
    }
}

impl QMatrix for DenseSvcQ {
    fn get_q(&mut self, i: usize, len: usize) -> &[Qfloat] {
        let Self {
            n,
            x,
            sq,
            y,
            cache,
            kernel,
            ..
        } = self;
        let n = *n;
        let (data, start) = cache.get_data(i, len);
        if start < len {
            let xi = &x[i * n..(i + 1) * n];
            let yi = f64::from(y[i]);
            let mut j = start;
            // Four columns at a time: four independent sums, each in index order.
            while j + 4 <= len {
                let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
                let (r0, r1, r2, r3) = (
                    &x[j * n..(j + 1) * n],
                    &x[(j + 1) * n..(j + 2) * n],
                    &x[(j + 2) * n..(j + 3) * n],
                    &x[(j + 3) * n..(j + 4) * n],
                );
                for f in 0..n {
                    let v = xi[f];
                    s0 += v * r0[f];
                    s1 += v * r1[f];
                    s2 += v * r2[f];
                    s3 += v * r3[f];
                }
                if let Kernel::Rbf { gamma } = *kernel {
                    // Vectorized exp (within a few ulp of libm; Q is stored
                    // as f32, so the kernel values round the same).
                    for (c, s) in [s0, s1, s2, s3].into_iter().enumerate() {
                        let jj = j + c;
                        let arg = (-gamma * (sq[i] + sq[jj] - 2.0 * s)).min(0.0);
                        data[jj] =
                            (yi * f64::from(y[jj]) * exp_nonpositive_with::<false>(arg)) as Qfloat;
                    }
                } else {
                    for (c, s) in [s0, s1, s2, s3].into_iter().enumerate() {
                        let jj = j + c;
                        data[jj] = (yi * f64::from(y[jj]) * kernel_value(*kernel, s, sq[i], sq[jj]))
                            as Qfloat;
                    }
                }
                j += 4;
            }
            for jj in j..len {
                let s = dot(xi, &x[jj * n..(jj + 1) * n]);
                data[jj] =
                    (yi * f64::from(y[jj]) * kernel_value(*kernel, s, sq[i], sq[jj])) as Qfloat;
            }
        }
        &data[..len]
    }

    fn get_qd(&self) -> &[f64] {
        &self.qd
    }

    fn swap_index(&mut self, i: usize, j: usize) {
        self.cache.swap_index(i, j);
        let n = self.n;
        for f in 0..n {
            self.x.swap(i * n + f, j * n + f);
        }
        self.sq.swap(i, j);
        self.y.swap(i, j);
        self.qd.swap(i, j);
    }
}

/// Solution of one binary sub-problem.
pub(crate) struct Binary {
    /// `y_i alpha_i` per training row (sub-problem order).
    pub(crate) coef: Vec<f64>,
    pub(crate) rho: f64,
}

/// LIBSVM's `solve_c_svc`: rows `x` (`l x n`, row-major), labels ±1.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_binary(
    x: Vec<f64>,
    n: usize,
    y: Vec<i8>,
    kernel: Kernel,
    cp: f64,
    cn: f64,
    eps: f64,
    shrinking: bool,
    cache_mb: f64,
) -> Binary {
    let l = y.len();
    let p = vec![-1.0; l];
    let mut alpha = vec![0.0; l];
    let q = Box::new(DenseSvcQ::new(x, n, y.clone(), kernel, cache_mb));
    let si = Solver::solve(
        SolverVariant::Standard,
        l,
        q,
        &p,
        &y,
        &mut alpha,
        cp,
        cn,
        eps,
        shrinking,
    );
    let coef = alpha
        .iter()
        .zip(&y)
        .map(|(a, &yi)| a * f64::from(yi))
        .collect();
    Binary { coef, rho: si.rho }
}

/// Decision value of a binary solution at `z` (training rows `x`), as
/// LIBSVM's `svm_predict_values` (its RBF sums squared differences).
pub(crate) fn binary_decision(b: &Binary, x: &[f64], n: usize, kernel: Kernel, z: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (k, &c) in b.coef.iter().enumerate() {
        if c != 0.0 {
            let xk = &x[k * n..(k + 1) * n];
            let kv = match kernel {
                Kernel::Rbf { gamma } => {
                    let mut d2 = 0.0;
                    for (u, v) in xk.iter().zip(z) {
                        let d = u - v;
                        d2 += d * d;
                    }
                    (-gamma * d2).exp()
                }
                _ => kernel_value(kernel, dot(xk, z), 0.0, 0.0),
            };
            sum += c * kv;
        }
    }
    sum - b.rho
}

/// The parts LIBSVM's `svm_train` assembles for C-SVC.
pub(crate) struct Multiclass {
    pub(crate) support_vectors: Array2<f64>,
    pub(crate) sv_coef: Array2<f64>,
    pub(crate) n_sv_per_class: Vec<usize>,
    pub(crate) rho: Vec<f64>,
}

/// One-vs-one C-SVC exactly as LIBSVM's `svm_train` (classification part):
/// `class_order` in LIBSVM order, `weighted_c` per class.
#[allow(clippy::too_many_arguments)]
pub(crate) fn train_multiclass(
    x: ArrayView2<'_, f64>,
    labels: &[i32],
    class_order: &[i32],
    weighted_c: &[f64],
    kernel: Kernel,
    eps: f64,
    shrinking: bool,
    cache_mb: f64,
) -> Multiclass {
    let n = x.ncols();
    let k = class_order.len();
    // Group rows by class, stable (LIBSVM's perm).
    let mut grouped: Vec<usize> = Vec::with_capacity(labels.len());
    let mut start = vec![0usize; k];
    let mut count = vec![0usize; k];
    for (c, &class) in class_order.iter().enumerate() {
        start[c] = grouped.len();
        for (i, &l) in labels.iter().enumerate() {
            if l == class {
                grouped.push(i);
            }
        }
        count[c] = grouped.len() - start[c];
    }
    let row = |g: usize| x.row(grouped[g]);
    let pairs = super::parts::class_pairs(k);
    use rayon::prelude::*;
    let solutions: Vec<Binary> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let mut xs = Vec::with_capacity((count[i] + count[j]) * n);
            let mut ys = Vec::with_capacity(count[i] + count[j]);
            for g in start[i]..start[i] + count[i] {
                xs.extend(row(g).iter());
                ys.push(1i8);
            }
            for g in start[j]..start[j] + count[j] {
                xs.extend(row(g).iter());
                ys.push(-1i8);
            }
            solve_binary(
                xs,
                n,
                ys,
                kernel,
                weighted_c[i],
                weighted_c[j],
                eps,
                shrinking,
                cache_mb,
            )
        })
        .collect();
    let l = grouped.len();
    let mut nonzero = vec![false; l];
    for (&(i, j), s) in pairs.iter().zip(&solutions) {
        for (o, c) in s.coef[..count[i]].iter().enumerate() {
            if c.abs() > 0.0 {
                nonzero[start[i] + o] = true;
            }
        }
        for (o, c) in s.coef[count[i]..].iter().enumerate() {
            if c.abs() > 0.0 {
                nonzero[start[j] + o] = true;
            }
        }
    }
    let n_sv_per_class: Vec<usize> = (0..k)
        .map(|c| {
            nonzero[start[c]..start[c] + count[c]]
                .iter()
                .filter(|&&z| z)
                .count()
        })
        .collect();
    let total: usize = n_sv_per_class.iter().sum();
    let mut support_vectors = Array2::zeros((total, n));
    let mut r = 0;
    for (g, &is_sv) in nonzero.iter().enumerate() {
        if is_sv {
            support_vectors.row_mut(r).assign(&row(g));
            r += 1;
        }
    }
    let mut nz_start = vec![0usize; k];
    for c in 1..k {
        nz_start[c] = nz_start[c - 1] + n_sv_per_class[c - 1];
    }
    let mut sv_coef = Array2::zeros((k - 1, total));
    for (&(i, j), s) in pairs.iter().zip(&solutions) {
        let mut q = nz_start[i];
        for o in 0..count[i] {
            if nonzero[start[i] + o] {
                sv_coef[[j - 1, q]] = s.coef[o];
                q += 1;
            }
        }
        let mut q = nz_start[j];
        for o in 0..count[j] {
            if nonzero[start[j] + o] {
                sv_coef[[i, q]] = s.coef[count[i] + o];
                q += 1;
            }
        }
    }
    Multiclass {
        support_vectors,
        sv_coef,
        n_sv_per_class,
        rho: solutions.iter().map(|s| s.rho).collect(),
    }
}
