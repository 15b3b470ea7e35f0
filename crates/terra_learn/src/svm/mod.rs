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
//! * [`cross_validate`], [`grid_search`] — model selection.
//! * [`read_data`], [`write_data`], [`read_model`], [`write_model`] — LIBSVM
//!   text formats.
//!
//! # Training and determinism
//! The SMO solves are `libsvm-rs`'s (a faithful port of LIBSVM 3.x). Its
//! probability cross-validation shuffles folds with a process-global,
//! never-reseeded RNG; we never let it run: the final model is trained with
//! probabilities off, and the 5-fold Platt cross-validation is ours, with
//! folds from a `ChaCha8Rng` seeded by [`SvmParams::seed`]. Same data, same
//! parameters, same seed ⇒ the same model, whatever ran before.
//!
//! # Agreement with LIBSVM
//! Tested against models, decision values and probabilities of the real
//! LIBSVM (Python `libsvm-official` 3.37, fixtures in `tests/fixtures`):
//! labels identical except exact ties, decision values within 1e-9
//! relative.

mod error;
mod exp;
mod format;
mod model;
mod params;
mod predict;
mod rbf;
mod select;
mod train;

pub use error::{Result, SvmError};
pub use format::{MAX_FEATURE_INDEX, SparseData, read_data, read_model, write_data, write_model};
pub use model::{ModelParts, SvmModel};
pub use params::{DEFAULT_SEED, Kernel, SvmKind, SvmParams};
pub use select::{
    CrossValidation, GridCell, GridSearch, cross_validate, grid_search, stratified_folds,
};
pub use train::{libsvm_rs_decision_values, to_libsvm_rs};
