//! Training on `libsvm-rs`, made deterministic.
//!
//! The binary SMO solves are LIBSVM's own (the `libsvm-rs` port): the final
//! model is `libsvm_rs::train::svm_train` with probabilities **off**, which
//! draws no random numbers. LIBSVM's probability estimates (-b 1) need
//! 5-fold cross-validated decision values per class pair, and LIBSVM (and
//! `libsvm-rs`, which replicates glibc's `rand()` in a process-global,
//! never-reseeded state) shuffles those folds with a global RNG, so the
//! result would depend on everything trained before in the process. We do
//! that cross-validation ourselves: the same algorithm as LIBSVM's
//! `svm_binary_svc_probability` (Fisher–Yates shuffle, 5 contiguous folds,
//! sub-models with `C = 1` and weights `(C_i, C_j)`, sign-corrected
//! decision values, `sigmoid_train`), but the shuffle comes from a
//! `ChaCha8Rng` seeded with [`SvmParams::seed`] and stream = pair index.
//! The folds and pairs are independent, so they run in parallel (rayon)
//! and the result does not depend on thread count or call order.

use libsvm_rs::{KernelType, SvmNode, SvmParameter, SvmProblem, SvmType};
use ndarray::{Array2, ArrayView1, ArrayView2};
use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use terra_core::learn::Fit;

use super::dense;
use super::error::{Result, SvmError};
use super::model::SvmModel;
use super::params::{Kernel, SvmKind, SvmParams};
use super::parts::ModelParts;
use super::parts::class_pairs;
use crate::data::Dataset;

/// Wide data (at least this many features) is trained on a precomputed
/// Gram matrix: LIBSVM's sparse kernel evaluations cost O(features) each,
/// a lookup costs O(1), and we compute the whole matrix with one GEMM.
const GRAM_MIN_FEATURES: usize = 32;
/// ... as long as the Gram rows (16 bytes per entry in libsvm-rs nodes) fit
/// comfortably in memory: 4000² entries = 256 MB.
const GRAM_MAX_SAMPLES: usize = 4000;

/// Number of probability cross-validation folds (LIBSVM's fixed 5).
const PROBABILITY_FOLDS: usize = 5;

impl Fit<Dataset> for SvmParams {
    type Model = SvmModel;
    type Error = SvmError;

    /// Train (LIBSVM `svm_train`).
    ///
    /// # Errors
    /// Invalid parameters, empty data, a single class for C-SVC, a class
    /// weight naming an absent class, or a non-finite solution.
    fn fit(&self, data: &Dataset) -> Result<SvmModel> {
        train(self, data, true)
    }
}

/// Train; `strict_weights` rejects weights of absent classes (off inside
/// cross-validation folds, where a rare class may be missing).
pub(crate) fn train(params: &SvmParams, data: &Dataset, strict_weights: bool) -> Result<SvmModel> {
    let use_gram = data.n_features() >= GRAM_MIN_FEATURES && data.n_samples() <= GRAM_MAX_SAMPLES;
    train_with(params, data, strict_weights, use_gram)
}

/// [`train`] with an explicit choice of the precomputed-Gram path.
pub(crate) fn train_with(
    params: &SvmParams,
    data: &Dataset,
    strict_weights: bool,
    use_gram: bool,
) -> Result<SvmModel> {
    params.check()?;
    if data.n_samples() == 0 {
        return Err(SvmError::EmptyData);
    }
    libsvm_rs::set_quiet(true);
    let classes = data.classes_in_order_of_appearance();
    if params.kind == SvmKind::CSvc && classes.len() < 2 {
        return Err(SvmError::SingleClass { label: classes[0] });
    }
    let weights: Vec<(i32, f64)> = if params.kind == SvmKind::CSvc {
        let mut kept = Vec::new();
        for &(label, w) in &params.class_weights {
            if classes.contains(&label) {
                kept.push((label, w));
            } else if strict_weights {
                return Err(SvmError::InvalidParameter(format!(
                    "class weight given for label {label}, which is not in the training data (labels: {classes:?})"
                )));
            }
        }
        kept
    } else {
        Vec::new()
    };
    if params.kind == SvmKind::CSvc && !use_gram {
        let class_order = classes_in_libsvm_order(&classes);
        let weighted_c: Vec<f64> = class_order
            .iter()
            .map(|&label| {
                weights
                    .iter()
                    .filter(|(l, _)| *l == label)
                    .fold(params.c, |c, (_, w)| c * w)
            })
            .collect();
        return train_dense(params, data, &class_order, &weighted_c);
    }
    let x = data.features();
    let instances: Vec<Vec<SvmNode>> = if use_gram {
        gram_instances(x, params.kernel)
    } else {
        x.outer_iter().map(sparse_row).collect()
    };
    let labels: Vec<f64> = data.labels().iter().map(|&l| f64::from(l)).collect();
    let mut param = libsvm_parameter(params, weights);
    if use_gram {
        param.kernel_type = KernelType::Precomputed;
    }
    param.probability = params.probability && params.kind == SvmKind::OneClass;
    let problem = SvmProblem { labels, instances };
    libsvm_rs::check_parameter(&problem, &param)
        .map_err(|e| SvmError::InvalidParameter(e.to_string()))?;

    let class_order = classes_in_libsvm_order(&classes);
    let (model, platt) = if params.kind == SvmKind::CSvc && params.probability {
        rayon::join(
            || libsvm_rs::train::svm_train(&problem, &param),
            || platt_parameters(&problem, &param, &class_order, params.seed),
        )
    } else {
        (libsvm_rs::train::svm_train(&problem, &param), Vec::new())
    };
    if params.kind == SvmKind::CSvc && model.label != class_order {
        return Err(SvmError::InvalidModel(format!(
            "libsvm-rs ordered the classes {:?}, expected {class_order:?} (a bug in terra_learn)",
            model.label
        )));
    }
    let mut parts = parts_from_libsvm(&model, data.n_features(), params.kernel, params.kind)?;
    if use_gram {
        // Support vectors of a precomputed-kernel model are Gram rows: take
        // the feature rows they stand for (sv_indices are 1-based).
        for (r, &i) in model.sv_indices.iter().enumerate() {
            parts.support_vectors.row_mut(r).assign(&x.row(i - 1));
        }
    }
    if !platt.is_empty() {
        parts.prob_a = platt.iter().map(|p| p.0).collect();
        parts.prob_b = platt.iter().map(|p| p.1).collect();
    }
    SvmModel::from_parts(parts)
}

/// C-SVC on dense rows (the `dense` module), with our Platt cross-validation.
fn train_dense(
    params: &SvmParams,
    data: &Dataset,
    class_order: &[i32],
    weighted_c: &[f64],
) -> Result<SvmModel> {
    let x = data.features();
    let labels = data.labels();
    let fit = || {
        dense::train_multiclass(
            x,
            labels,
            class_order,
            weighted_c,
            params.kernel,
            params.tolerance,
            params.shrinking,
            params.cache_size_mb,
        )
    };
    let (mc, platt) = if params.probability {
        rayon::join(fit, || {
            platt_dense(x, labels, class_order, weighted_c, params)
        })
    } else {
        (fit(), Vec::new())
    };
    SvmModel::from_parts(ModelParts {
        kind: SvmKind::CSvc,
        kernel: params.kernel,
        labels: class_order.to_vec(),
        n_sv_per_class: mc.n_sv_per_class,
        support_vectors: mc.support_vectors,
        sv_coef: mc.sv_coef,
        rho: mc.rho,
        prob_a: platt.iter().map(|p| p.0).collect(),
        prob_b: platt.iter().map(|p| p.1).collect(),
        prob_density_marks: Vec::new(),
    })
}

/// [`platt_parameters`] for the dense trainer: the same seeded folds, the
/// same sub-problems in LIBSVM's order (positives, then negatives).
fn platt_dense(
    x: ArrayView2<'_, f64>,
    labels: &[i32],
    class_order: &[i32],
    weighted_c: &[f64],
    params: &SvmParams,
) -> Vec<(f64, f64)> {
    let n = x.ncols();
    class_pairs(class_order.len())
        .par_iter()
        .enumerate()
        .map(|(p, &(i, j))| {
            let mut rows: Vec<usize> = Vec::new();
            let mut y: Vec<f64> = Vec::new();
            for &(class, sign) in &[(class_order[i], 1.0), (class_order[j], -1.0)] {
                for (r, &l) in labels.iter().enumerate() {
                    if l == class {
                        rows.push(r);
                        y.push(sign);
                    }
                }
            }
            let l = rows.len();
            let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
            rng.set_stream(p as u64);
            let (perm, folds) = probability_folds(l, &mut rng);
            let (cp, cn) = (weighted_c[i], weighted_c[j]);
            let fold_values: Vec<Vec<f64>> = folds
                .par_iter()
                .map(|&(begin, end)| {
                    let train: Vec<usize> =
                        perm[..begin].iter().chain(&perm[end..]).copied().collect();
                    // LIBSVM groups the fold problem: +1 rows first, then -1, stably.
                    let ordered: Vec<usize> = train
                        .iter()
                        .copied()
                        .filter(|&k| y[k] > 0.0)
                        .chain(train.iter().copied().filter(|&k| y[k] <= 0.0))
                        .collect();
                    let p_count = train.iter().filter(|&&k| y[k] > 0.0).count();
                    let n_count = train.len() - p_count;
                    if p_count == 0 && n_count == 0 {
                        vec![0.0; end - begin]
                    } else if n_count == 0 {
                        vec![1.0; end - begin]
                    } else if p_count == 0 {
                        vec![-1.0; end - begin]
                    } else {
                        let mut xs = Vec::with_capacity(ordered.len() * n);
                        let mut ys = Vec::with_capacity(ordered.len());
                        for &k in &ordered {
                            xs.extend(x.row(rows[k]).iter());
                            ys.push(if y[k] > 0.0 { 1i8 } else { -1i8 });
                        }
                        let b = dense::solve_binary(
                            xs.clone(),
                            n,
                            ys,
                            params.kernel,
                            cp,
                            cn,
                            params.tolerance,
                            params.shrinking,
                            params.cache_size_mb,
                        );
                        perm[begin..end]
                            .iter()
                            .map(|&k| {
                                let z: Vec<f64> = x.row(rows[k]).to_vec();
                                dense::binary_decision(&b, &xs, n, params.kernel, &z)
                            })
                            .collect()
                    }
                })
                .collect();
            let mut dec = vec![0.0; l];
            for (&(begin, end), values) in folds.iter().zip(fold_values) {
                for (&k, v) in perm[begin..end].iter().zip(values) {
                    dec[k] = v;
                }
            }
            libsvm_rs::probability::sigmoid_train(&dec, &y)
        })
        .collect()
}

/// LIBSVM's class order: first appearance, except that binary `{-1, +1}`
/// data with `-1` first is swapped to `[+1, -1]` (LIBSVM >= 3.2x).
fn classes_in_libsvm_order(classes: &[i32]) -> Vec<i32> {
    if classes == [-1, 1] {
        vec![1, -1]
    } else {
        classes.to_vec()
    }
}

/// A dense row as LIBSVM nodes (1-based indices, zeros omitted as in
/// LIBSVM's sparse files; this does not change any kernel value).
pub(crate) fn sparse_row(row: ArrayView1<'_, f64>) -> Vec<SvmNode> {
    row.iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, &value)| SvmNode {
            index: i as i32 + 1,
            value,
        })
        .collect()
}

fn libsvm_parameter(params: &SvmParams, weight: Vec<(i32, f64)>) -> SvmParameter {
    let (kernel_type, degree, gamma, coef0) = match params.kernel {
        Kernel::Linear => (KernelType::Linear, 3, 0.0, 0.0),
        Kernel::Polynomial {
            degree,
            gamma,
            coef0,
        } => (KernelType::Polynomial, degree as i32, gamma, coef0),
        Kernel::Rbf { gamma } => (KernelType::Rbf, 3, gamma, 0.0),
        Kernel::Sigmoid { gamma, coef0 } => (KernelType::Sigmoid, 3, gamma, coef0),
    };
    SvmParameter {
        svm_type: match params.kind {
            SvmKind::CSvc => SvmType::CSvc,
            SvmKind::OneClass => SvmType::OneClass,
        },
        kernel_type,
        degree,
        // Linear kernels ignore gamma; a nonzero value keeps libsvm-rs
        // from substituting 1/n_features (it never matters for linear).
        gamma: if gamma > 0.0 { gamma } else { 1.0 },
        coef0,
        cache_size: params.cache_size_mb,
        eps: params.tolerance,
        c: params.c,
        weight,
        nu: params.nu,
        p: 0.1,
        shrinking: params.shrinking,
        probability: false,
    }
}

/// Platt `(A, B)` for every class pair `(i, j)`, `i < j`, in LIBSVM order.
fn platt_parameters(
    problem: &SvmProblem,
    param: &SvmParameter,
    class_order: &[i32],
    seed: u64,
) -> Vec<(f64, f64)> {
    let weighted_c: Vec<f64> = class_order
        .iter()
        .map(|&label| {
            param
                .weight
                .iter()
                .filter(|(l, _)| *l == label)
                .fold(param.c, |c, (_, w)| c * w)
        })
        .collect();
    class_pairs(class_order.len())
        .par_iter()
        .enumerate()
        .map(|(p, &(i, j))| {
            // Sub-problem: class i as +1, class j as -1, in data order
            // (LIBSVM groups classes stably).
            let mut sub_x = Vec::new();
            let mut sub_y = Vec::new();
            for &target in &[(class_order[i], 1.0), (class_order[j], -1.0)] {
                for (y, inst) in problem.labels.iter().zip(&problem.instances) {
                    if *y == f64::from(target.0) {
                        sub_x.push(inst.clone());
                        sub_y.push(target.1);
                    }
                }
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(p as u64);
            binary_probability(
                &sub_x,
                &sub_y,
                param,
                weighted_c[i],
                weighted_c[j],
                &mut rng,
            )
        })
        .collect()
}

/// The seeded shuffle of `l` rows and its [`PROBABILITY_FOLDS`] contiguous
/// `(begin, end)` folds of the shuffled order (LIBSVM's
/// `svm_binary_svc_probability` fold layout).
fn probability_folds(l: usize, rng: &mut ChaCha8Rng) -> (Vec<usize>, Vec<(usize, usize)>) {
    let mut perm: Vec<usize> = (0..l).collect();
    for i in 0..l {
        let j = rng.random_range(i..l);
        perm.swap(i, j);
    }
    let folds = (0..PROBABILITY_FOLDS)
        .map(|f| (f * l / PROBABILITY_FOLDS, (f + 1) * l / PROBABILITY_FOLDS))
        .collect();
    (perm, folds)
}

/// LIBSVM's `svm_binary_svc_probability` with our own seeded shuffle.
fn binary_probability(
    x: &[Vec<SvmNode>],
    y: &[f64],
    param: &SvmParameter,
    cp: f64,
    cn: f64,
    rng: &mut ChaCha8Rng,
) -> (f64, f64) {
    let l = y.len();
    let (perm, folds) = probability_folds(l, rng);
    let fold_values: Vec<Vec<f64>> = folds
        .par_iter()
        .map(|&(begin, end)| {
            let mut tx = Vec::with_capacity(l - (end - begin));
            let mut ty = Vec::with_capacity(l - (end - begin));
            for &k in perm[..begin].iter().chain(&perm[end..]) {
                tx.push(x[k].clone());
                ty.push(y[k]);
            }
            let p_count = ty.iter().filter(|v| **v > 0.0).count();
            let n_count = ty.len() - p_count;
            if p_count == 0 && n_count == 0 {
                vec![0.0; end - begin]
            } else if n_count == 0 {
                vec![1.0; end - begin]
            } else if p_count == 0 {
                vec![-1.0; end - begin]
            } else {
                let mut sub = param.clone();
                sub.probability = false;
                sub.c = 1.0;
                sub.weight = vec![(1, cp), (-1, cn)];
                let model = libsvm_rs::train::svm_train(
                    &SvmProblem {
                        labels: ty,
                        instances: tx,
                    },
                    &sub,
                );
                perm[begin..end]
                    .iter()
                    .map(|&k| {
                        let mut dv = [0.0];
                        libsvm_rs::predict::predict_values(&model, &x[k], &mut dv);
                        dv[0] * f64::from(model.label[0])
                    })
                    .collect()
            }
        })
        .collect();
    let mut dec = vec![0.0; l];
    for (&(begin, end), values) in folds.iter().zip(fold_values) {
        for (&k, v) in perm[begin..end].iter().zip(values) {
            dec[k] = v;
        }
    }
    libsvm_rs::probability::sigmoid_train(&dec, y)
}

/// Precomputed-kernel rows in LIBSVM's layout: `0:serial` (1-based), then
/// `j:K(x_i, x_j)` for every training sample `j` (no entry skipped: LIBSVM
/// looks kernel values up by position).
fn gram_instances(x: ArrayView2<'_, f64>, kernel: Kernel) -> Vec<Vec<SvmNode>> {
    let g = x.dot(&x.t());
    let sq: Vec<f64> = (0..x.nrows()).map(|i| g[[i, i]]).collect();
    (0..x.nrows())
        .into_par_iter()
        .map(|i| {
            let mut row = Vec::with_capacity(x.nrows() + 1);
            row.push(SvmNode {
                index: 0,
                value: (i + 1) as f64,
            });
            for (j, &dot) in g.row(i).iter().enumerate() {
                let value = match kernel {
                    Kernel::Linear => dot,
                    Kernel::Polynomial {
                        degree,
                        gamma,
                        coef0,
                    } => (gamma * dot + coef0).powi(degree as i32),
                    Kernel::Rbf { gamma } => (-gamma * (sq[i] + sq[j] - 2.0 * dot)).exp(),
                    Kernel::Sigmoid { gamma, coef0 } => (gamma * dot + coef0).tanh(),
                };
                row.push(SvmNode {
                    index: j as i32 + 1,
                    value,
                });
            }
            row
        })
        .collect()
}

/// Convert a `libsvm-rs` model to our dense parts.
pub(crate) fn parts_from_libsvm(
    model: &libsvm_rs::SvmModel,
    n_features: usize,
    kernel: Kernel,
    kind: SvmKind,
) -> Result<ModelParts> {
    let n_sv = model.sv.len();
    let mut sv = Array2::zeros((n_sv, n_features));
    let precomputed = model.param.kernel_type == KernelType::Precomputed;
    for (r, nodes) in model.sv.iter().enumerate().filter(|_| !precomputed) {
        for node in nodes {
            let c = node.index as usize - 1;
            if c >= n_features {
                return Err(SvmError::InvalidModel(format!(
                    "support vector feature index {} beyond {n_features} features",
                    node.index
                )));
            }
            sv[[r, c]] = node.value;
        }
    }
    let rows = model.sv_coef.len();
    let mut coef = Array2::zeros((rows, n_sv));
    for (r, row) in model.sv_coef.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            coef[[r, c]] = v;
        }
    }
    let (labels, n_sv_per_class) = match kind {
        SvmKind::CSvc => (model.label.clone(), model.n_sv.clone()),
        SvmKind::OneClass => (Vec::new(), Vec::new()),
    };
    Ok(ModelParts {
        kind,
        kernel,
        labels,
        n_sv_per_class,
        support_vectors: sv,
        sv_coef: coef,
        rho: model.rho.clone(),
        prob_a: model.prob_a.clone(),
        prob_b: model.prob_b.clone(),
        prob_density_marks: model.prob_density_marks.clone(),
    })
}

/// Decision values of a `libsvm-rs` model on dense rows, one row at a time
/// (the naive baseline of the benchmarks and tests).
pub fn libsvm_rs_decision_values(
    model: &libsvm_rs::SvmModel,
    x: ArrayView2<'_, f64>,
) -> Array2<f64> {
    let n_dec = model.rho.len();
    let mut out = Array2::zeros((x.nrows(), n_dec));
    let mut buf = vec![0.0; n_dec];
    for (row, mut o) in x.outer_iter().zip(out.outer_iter_mut()) {
        libsvm_rs::predict::predict_values(model, &sparse_row(row), &mut buf);
        o.assign(&ArrayView1::from(&buf[..]));
    }
    out
}

/// Our model as a `libsvm-rs` model (for the reference baseline).
pub fn to_libsvm_rs(model: &SvmModel) -> libsvm_rs::SvmModel {
    let parts = model.parts();
    let params = match parts.kind {
        SvmKind::CSvc => SvmParams::c_svc(parts.kernel),
        SvmKind::OneClass => SvmParams::one_class(parts.kernel),
    };
    let param = libsvm_parameter(&params, Vec::new());
    libsvm_rs::SvmModel {
        param,
        nr_class: model.n_classes(),
        sv: parts.support_vectors.outer_iter().map(sparse_row).collect(),
        sv_coef: parts.sv_coef.outer_iter().map(|r| r.to_vec()).collect(),
        rho: parts.rho.clone(),
        prob_a: parts.prob_a.clone(),
        prob_b: parts.prob_b.clone(),
        prob_density_marks: parts.prob_density_marks.clone(),
        sv_indices: Vec::new(),
        label: parts.labels.clone(),
        n_sv: parts.n_sv_per_class.clone(),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The largest `|a - b|` over two equally shaped arrays.
    fn max_abs_difference(a: &ndarray::Array2<f64>, b: &ndarray::Array2<f64>) -> f64 {
        a.iter()
            .zip(b.iter())
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn gram_path_reproduces_the_sparse_path() -> Result<()> {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 90;
        let x = Array2::from_shape_fn((n, 40), |(i, _)| {
            rng.random_range(-1.0..1.0) + (i % 3) as f64 * 0.3
        });
        let y: Vec<i32> = (0..n).map(|i| (i % 3) as i32).collect();
        let data = Dataset::new(x, y)?;
        for kernel in [
            Kernel::Rbf { gamma: 0.05 },
            Kernel::Linear,
            Kernel::Polynomial {
                degree: 2,
                gamma: 0.1,
                coef0: 1.0,
            },
        ] {
            let params = SvmParams::c_svc(kernel).c(2.0).probability(true).seed(3);
            let sparse = train_with(&params, &data, true, false)?;
            let gram = train_with(&params, &data, true, true)?;
            assert_eq!(
                sparse.parts().n_sv_per_class,
                gram.parts().n_sv_per_class,
                "{kernel:?}"
            );
            let worst = max_abs_difference(
                &sparse.decision_values(data.features())?,
                &gram.decision_values(data.features())?,
            );
            assert!(
                worst < 1e-6,
                "{kernel:?}: decision values differ by {worst}"
            );
            let worst = max_abs_difference(
                &sparse.predict_probabilities(data.features())?,
                &gram.predict_probabilities(data.features())?,
            );
            assert!(worst < 1e-6, "{kernel:?}: probabilities differ by {worst}");
        }
        let one = SvmParams::one_class(Kernel::Rbf { gamma: 0.05 }).nu(0.2);
        let a = train_with(&one, &data, true, false)?.decision_values(data.features())?;
        let b = train_with(&one, &data, true, true)?.decision_values(data.features())?;
        assert!(a.iter().zip(b.iter()).all(|(p, q)| (p - q).abs() < 1e-6));
        Ok(())
    }
}
