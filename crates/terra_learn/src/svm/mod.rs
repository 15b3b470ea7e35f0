//! Support vector machines: LIBSVM underneath for training, our own engine
//! for fast batch prediction (thesis App. D; 2.1.2.2, 3.1.2.2, 3.2.2.2).
//!
//! * [`SvmParams`] — hyperparameters (C-SVC or one-class, [`Kernel`],
//!   class weights, probabilities, seed); [`Fit::fit`](terra_core::learn::Fit::fit)
//!   on a [`Dataset`](crate::Dataset) trains with `libsvm-rs` (see
//!   [`train`](self#training-and-determinism)).
//! * [`SvmModel`] — the fitted model: [`SvmModel::decision_values`],
//!   [`SvmModel::predict_labels`], [`SvmModel::predict_probabilities`],
//!   computed by the batch engine of the `predict` module.
//! * [`cross_validate`], [`grid_search`] — model selection;
//!   [`nested_grouped_cv`] — nested cross-validation by recording, every
//!   choice made on the training recordings of its fold.
//! * [`read_data`], [`write_data`], [`read_model`], [`write_model`] — LIBSVM
//!   text formats.
//!
//! # Training and determinism
//! The SMO solves are `libsvm-rs`'s (a faithful port of LIBSVM 3.x: our
//! trained models match LIBSVM's to ~1e-13, see the agreement tests). Its
//! probability cross-validation shuffles folds with a process-global,
//! never-reseeded RNG; we never let it run: the final model is trained with
//! probabilities off, and the 5-fold Platt cross-validation is ours (the
//! same algorithm as LIBSVM's `svm_binary_svc_probability`), with folds from
//! a `ChaCha8Rng` seeded by [`SvmParams::seed`] (stream = class-pair index).
//! Same data, same parameters, same seed ⇒ the same model, whatever ran
//! before, on any number of threads. Pairs and folds train in parallel.
//!
//! C-SVC on narrow data runs `libsvm-rs`'s SMO `Solver` on our own dense
//! Q matrix (private `dense` module: kernel columns four at a time, dot
//! products summed in LIBSVM's order), with LIBSVM's sub-problem set-up and
//! model assembly; one-class SVMs use `libsvm-rs`'s `svm_train` directly.
//! Wide data (≥ 32 features, ≤ 4000 samples) is handed to `libsvm-rs` as a
//! precomputed Gram matrix computed with one GEMM, which turns each of the
//! solver's kernel evaluations into a lookup (7x faster than sparse kernel
//! evaluations on 558 features); the fitted model stores the original
//! feature rows of its support vectors as usual.
//!
//! # Prediction
//! The engine (private `predict` and `rbf` modules) works on dense rows in
//! parallel blocks: RBF by a fused register-tiled kernel (dot products,
//! vectorized `exp`, coefficient sums without storing the kernel matrix;
//! compiled for baseline x86-64, AVX2+FMA and AVX-512 and picked at run
//! time), linear by `w` per class pair (eq. D-14), polynomial by monomial
//! weights (eq. D-18) when `(n+d)!/(n!d!) < n_sv * n`, sigmoid by a GEMM
//! kernel block. Labels (one-vs-one votes, ties to the lower class index)
//! follow LIBSVM's `svm_predict_values`; probabilities (Platt sigmoids
//! clipped to [1e-7, 1-1e-7], Wu–Lin–Weng coupling) follow
//! `svm_predict_probability` step by step, 8 points per SIMD lane, with
//! reciprocals instead of repeated divisions and the vectorized `exp`
//! (differences from LIBSVM: rounding only, measured ≤ 1.1e-14).
//!
//! The novelty detectors' pixel votes (`visual`) use a single-precision
//! variant of the fused RBF kernel for one-decision-value models (private
//! `rbf32` module: AVX2+FMA intrinsics or a portable loop, picked at run
//! time; decision values within ~1e-6 of the coefficients' sum of the
//! `f64` engine's), which is what a frame's novelty costs.
//!
//! # Agreement with LIBSVM
//! Tested against models, decision values and probabilities of the real
//! LIBSVM (Python `libsvm-official` 3.37, fixtures in `tests/fixtures`):
//! labels identical except exact ties, decision values within 1e-9
//! relative (measured: ≤ 3e-13), probabilities within 1e-9 (measured:
//! ≤ 1.1e-14).

mod coupling;
mod dense;
mod error;
pub(crate) mod exp;
mod format;
mod model;
mod nested;
mod params;
mod parts;
mod predict;
mod rbf;
pub(crate) mod rbf32;
mod select;
mod train;

pub use error::{Result, SvmError};
pub use format::{MAX_FEATURE_INDEX, SparseData, read_data, read_model, write_data, write_model};
pub use model::SvmModel;
pub use nested::{Candidate, FoldChoice, NestedOutcome, NestedSearch, nested_grouped_cv};
pub use params::{DEFAULT_SEED, Kernel, SvmKind, SvmParams};
pub use parts::ModelParts;
pub use select::{
    CrossValidation, GridCell, GridSearch, cross_validate, cross_validate_with_folds, grid_search,
    grid_search_with_folds, grouped_folds, stratified_folds,
};
pub use train::{libsvm_rs_decision_values, to_libsvm_rs};
