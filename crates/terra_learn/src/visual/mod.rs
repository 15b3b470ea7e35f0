//! Visual terrain classification and novel-terrain detection (Ch. 3): the
//! two-stage exteroceptive classifier of Fig. 3-1 on
//! [`PatchAppearance`](terra_core::appearance::PatchAppearance)s.
//!
//! * [`VisualClassifierParams`] → [`VisualClassifier`] (3.1.2.2): one linear
//!   C-SVC with probabilities per sensing [`Mode`] (color, texture,
//!   geometry), at most 400 training vectors per class per mode; a patch's
//!   likelihood per mode is the geometric mean of its pixels'
//!   probabilities (eqs. 3-29, 3-30, in log space, probabilities clamped at
//!   1e-7), modes fused by naive Bayes (eq. 3-28) and normalised into a
//!   [`PatchClassification`]. A patch without geometry is fused from the
//!   modes it has (`modes_used`).
//! * [`NoveltyParams`] → [`NoveltyDetector`] (3.2.2.2): two-class RBF SVM,
//!   400 known vs 2000 world pixels on the 17-element feature, C = 1,
//!   gamma = 1, c_W / c_A = 0.05; a patch is novel by majority vote of its
//!   pixels (eq. 3-39).
//! * Baselines (3.2.2.3): [`OneClassParams`] → [`OneClassBaseline`]
//!   (nu = 0.2, gamma = 1) and [`MixtureBaselineParams`] →
//!   [`MixtureBaseline`] (one mixture per mode, components by
//!   cross-validation, naive-Bayes fusion of eqs. 3-40 to 3-42). All three
//!   detectors implement [`NoveltyScorer`].
//! * [`two_stage`] and [`two_stage_probabilities`] (5.2.2.3, eqs. 5-1,
//!   5-2): `[P(class)..., P(Unknown)]` for the learner and the map.
//!
//! # Choices beyond the thesis
//! * **Standardisation.** The thesis's `gamma = 1` and `C = 10` presume
//!   comparably scaled features; every learner standardises its columns on
//!   its training rows ([`FeatureScaling`], stored in the model; switch off
//!   with `standardize: false`): the linear classifier and the mixtures to
//!   unit variance per column (for the classifier the scaling is folded into
//!   the weights), the two RBF detectors to unit *total* variance (1/17 per
//!   column, [`FeatureScaling::fit_unit_total_variance`]: with per-column
//!   unit variance `gamma = 1` is a 17 times narrower kernel that memorises
//!   the training rows).
//! * **Geometry rows.** 17-element rows repeat the patch's geometry on every
//!   pixel; the classifier (and the mixture baseline) trains geometry on
//!   distinct geometry vectors, i.e. per patch
//!   ([`VisualClassifierParams::distinct_geometry`]).
//! * **Fast paths (App. D).** The classifier evaluates every pixel with one
//!   weight vector per class pair (eq. D-14) and solves the Wu–Lin–Weng
//!   coupling exactly (a k x k Cholesky solve instead of LIBSVM's
//!   iteration; same optimum, agreement within LIBSVM's stopping
//!   tolerance). The RBF novelty detectors do not evaluate every pixel: a
//!   patch votes with a seeded subsample of at most `vote_pixels` (32)
//!   pixels, the same pixels for a patch alone or in any batch (seeded by
//!   the patch index and frame time). Speed in BENCHMARKS.md.
//! * **Scores for ROC sweeps.** [`NoveltyScore::score`] of the SVM
//!   detectors is minus the sorted pixel decision values' entry at 0-based
//!   rank `⌊n/2⌋` (decision values with "known" positive), so a threshold
//!   on it is exactly the majority vote with a moved pixel threshold; the
//!   mixture's is minus the fused log density.
//! * **P(Novel).** Eq. 5-2 needs a probability from the detector; we use
//!   the share of voting pixels judged novel ([`NoveltyScore::p_novel`]; for
//!   the mixture, pixels whose fused log density is below the 5 % quantile
//!   of the known training rows').
//!
//! # Example
//! ```
//! use ndarray::Array2;
//! use terra_core::Timestamp;
//! use terra_core::appearance::PatchAppearance;
//! use terra_core::grid::PatchIndex;
//! use terra_learn::visual::{ModeSet, NoveltyParams, NoveltyScorer, VisualClassifierParams,
//!     two_stage_probabilities};
//!
//! // Two known terrains, each a small cloud of 17-element rows.
//! let row = |class: usize, i: usize| -> [f64; 17] {
//!     std::array::from_fn(|j| class as f64 + 0.05 * (((i * 7 + j * 3) % 11) as f64 - 5.0) / 5.0)
//! };
//! let mut rows = Array2::zeros((60, 17));
//! let mut labels = Vec::new();
//! for i in 0..60 {
//!     rows.row_mut(i).assign(&ndarray::arr1(&row(i % 2, i)));
//!     labels.push(i as i32 % 2);
//! }
//! let classifier = VisualClassifierParams { per_class: 30, ..VisualClassifierParams::thesis() }
//!     .fit(rows.view(), &labels)?;
//! // The world: the known terrains and a third one at 3.
//! let mut world = Array2::zeros((90, 17));
//! for i in 0..90 {
//!     world.row_mut(i).assign(&ndarray::arr1(&row(i % 3 + (i % 3 == 2) as usize, i)));
//! }
//! let detector = NoveltyParams::thesis().fit(rows.view(), world.view())?;
//!
//! let patch = |class: usize| PatchAppearance {
//!     patch: PatchIndex { forward: 1, right: 0 },
//!     time: Timestamp::from_secs_f64(0.0),
//!     pixels: (0..20).map(|i| std::array::from_fn(|j| row(class, i)[j] as f32)).collect(),
//!     geometry: Some(std::array::from_fn(|j| row(class, 0)[13 + j])),
//!     mean_range_m: 3.0,
//! };
//! let known = classifier.classify_patch(&patch(1))?;
//! assert_eq!(known.best, 1);
//! assert_eq!(known.modes_used, ModeSet::ALL);
//! let novelty = detector.patch_novelty(&patch(1))?;
//! let p = two_stage_probabilities(&known, novelty.as_ref())?;
//! assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
//! assert!(detector.patch_novelty(&patch(3))?.is_some_and(|n| n.p_novel > 0.5));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod baselines;
mod classifier;
mod common;
mod error;
mod fusion;
mod linear;
mod novelty;

pub use baselines::{MixtureBaseline, MixtureBaselineParams, OneClassBaseline, OneClassParams};
pub use classifier::{
    CTuning, DEFAULT_PROBABILITY_FLOOR, MIN_ROWS_PER_CLASS, PatchClassification, VisualClassifier,
    VisualClassifierParams,
};
pub use common::{FeatureScaling, Mode, ModeSet};
pub use error::{Result, VisualError};
pub use fusion::{two_stage, two_stage_probabilities};
pub use novelty::{
    DEFAULT_VOTE_PIXELS, MIN_NOVELTY_ROWS, NoveltyDetector, NoveltyParams, NoveltyScore,
    NoveltyScorer,
};
