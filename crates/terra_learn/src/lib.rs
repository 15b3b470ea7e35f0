//! # terra_learn — the learning core of terralearn
//!
//! Brief overview: every classifier and clusterer of the thesis lives here,
//! independent of sensors and files. `terra_system` trains them online on
//! features from `terra_signal` (vibration, torque) and `terra_vision`
//! (color, texture, geometry), and `terra_eval` scores them with the metrics
//! below. Layer 1 of the workspace: depends on `terra_core` only, does no
//! file I/O (the LIBSVM text formats read from `Read` and write to `Write`).
//!
//! * [`svm`] — SVMs (App. D): training on `libsvm-rs` (C-SVC one-vs-one,
//!   one-class, class weights, LIBSVM probabilities, deterministic seeds),
//!   a fast batch prediction engine (blocked RBF, linear `w` (D-14),
//!   polynomial monomials (D-18)), cross-validation and grid search, LIBSVM
//!   data and model files.
//! * [`kmeans`] — k-means exactly as Table 2-1, with replicates (2.2.2.3).
//! * [`mixture`] — Gaussian mixtures by EM with full covariances, the
//!   distribution-model novelty baseline (3.2.2.3.2).
//! * [`metrics`] — ROC curves, P(A), best operating point, %TP/(%TP+%FP),
//!   maximum clustering accuracy (2.2.4), confidence intervals.
//! * [`visual`] — the visual terrain classifier (linear SVM per sensing
//!   mode, geometric means over a patch's pixels, naive-Bayes fusion,
//!   3.1.2.2), the novel-terrain detector (known vs world RBF SVM, majority
//!   vote, 3.2.2.2), its one-class SVM and mixture-of-Gaussians baselines
//!   (3.2.2.3), and the two-stage probabilities of eqs. 5-1, 5-2; on
//!   `terra_core::appearance::PatchAppearance`.
//! * [`Dataset`] — validated dense rows with integer labels.
//!
//! ## Example
//! ```
//! use ndarray::array;
//! use terra_core::learn::{DecisionFunction, Fit};
//! use terra_learn::svm::{Kernel, SvmParams};
//! use terra_learn::{Dataset, metrics::RocCurve};
//!
//! // Known terrain (+1) vs the world (-1), cW/cA = 0.05 (3.2.2.2.2).
//! let x = array![[0.0, 0.1], [0.2, 0.0], [0.1, 0.3], [1.0, 1.1], [0.9, 0.8], [1.2, 1.0]];
//! let data = Dataset::new(x.clone(), vec![1, 1, 1, -1, -1, -1])?;
//! let model = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 })
//!     .c(10.0)
//!     .class_weight(-1, 0.05)
//!     .seed(7)
//!     .fit(&data)?;
//! let scores = model.decision_function(x.view())?; // + means "known"
//! let truth: Vec<bool> = data.labels().iter().map(|&l| l == 1).collect();
//! let roc = RocCurve::from_scores(&scores.column(0).to_vec(), &truth)?;
//! assert!(roc.auc() > 0.99);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod data;
pub mod kmeans;
pub mod metrics;
pub mod mixture;
pub mod svm;
pub mod visual;

pub use data::{Dataset, DatasetError, Standardizer, check_finite};
