//! The novelty-detection baselines of 3.2.2.3: a one-class SVM on the
//! 17-element feature (3.2.2.3.1) and a mixture of Gaussians per sensing
//! mode fused by naive Bayes (3.2.2.3.2, eqs. 3-40 to 3-42).

use ndarray::{Array2, ArrayView2, Axis};
use terra_core::appearance::{FULL_DIM, PatchAppearance};
use terra_core::learn::Fit;

use crate::Dataset;
use crate::mixture::{GaussianMixture, GmmParams, select_n_components};
use crate::svm::{Kernel, SvmModel, SvmParams};

use super::common::{
    FeatureScaling, Mode, at_least, check_patches, derive_seed, distinct_geometry, gather, positive,
};
use super::error::{Result, VisualError};
use super::novelty::{
    DEFAULT_VOTE_PIXELS, MIN_NOVELTY_ROWS, NoveltyScore, NoveltyScorer, SvmVoter, training_rows,
    voting_rows,
};

/// Hyperparameters of the one-class SVM baseline (3.2.2.3.1).
///
/// # Example
/// ```
/// use terra_learn::visual::OneClassParams;
/// let p = OneClassParams::thesis();
/// assert_eq!((p.nu, p.gamma), (0.2, 1.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct OneClassParams {
    /// `nu` in (0, 1] (thesis: 0.2).
    pub nu: f64,
    /// RBF `gamma` on standardised features (thesis: 1).
    pub gamma: f64,
    /// At most this many known rows (thesis: 400).
    pub max_known: usize,
    /// Pixels voting per patch (as [`NoveltyParams::vote_pixels`](super::NoveltyParams::vote_pixels)).
    pub vote_pixels: usize,
    /// Seed of the subsamples.
    pub seed: u64,
    /// Standardise the 17 columns on the known training rows to unit total
    /// variance ([`FeatureScaling::fit_unit_total_variance`]).
    pub standardize: bool,
}

impl Default for OneClassParams {
    fn default() -> Self {
        Self::thesis()
    }
}

impl OneClassParams {
    /// `nu = 0.2`, `gamma = 1`, 400 known rows, 32 voting pixels, seed 0.
    pub fn thesis() -> Self {
        Self {
            nu: 0.2,
            gamma: 1.0,
            max_known: 400,
            vote_pixels: DEFAULT_VOTE_PIXELS,
            seed: 0,
            standardize: true,
        }
    }

    /// Train on known 17-element rows (no world data).
    ///
    /// # Errors
    /// Bad parameters (`nu` outside (0, 1], ...), wrong column count,
    /// non-finite values, fewer than [`MIN_NOVELTY_ROWS`] rows, SVM failure.
    pub fn fit(&self, known: ArrayView2<'_, f64>) -> Result<OneClassBaseline> {
        positive("gamma", self.gamma)?;
        if !(self.nu.is_finite() && self.nu > 0.0 && self.nu <= 1.0) {
            return Err(VisualError::InvalidParameter {
                name: "nu",
                message: format!("must be in (0, 1], got {}", self.nu),
            });
        }
        at_least("max_known", self.max_known, MIN_NOVELTY_ROWS)?;
        at_least("vote_pixels", self.vote_pixels, 1)?;
        let mut x = training_rows("known rows", known, self.max_known, self.seed, 1)?;
        let scaling = FeatureScaling::fit_total_or_identity(x.view(), self.standardize);
        scaling.apply_in_place(&mut x);
        let n = x.nrows();
        let what = "training the one-class SVM baseline";
        let data = Dataset::new(x, vec![1; n]).map_err(|e| VisualError::Svm {
            context: what.into(),
            source: e.into(),
        })?;
        let svm = SvmParams::one_class(Kernel::Rbf { gamma: self.gamma })
            .nu(self.nu)
            .seed(derive_seed(self.seed, 3))
            .fit(&data)
            .map_err(VisualError::svm(what))?;
        Ok(OneClassBaseline {
            voter: SvmVoter::new(svm, scaling, 1.0, self.vote_pixels, self.seed),
            params: self.clone(),
        })
    }
}

/// The one-class SVM baseline: inliers are known, outliers novel; patches
/// by majority vote of their pixels.
#[derive(Debug, Clone)]
pub struct OneClassBaseline {
    voter: SvmVoter,
    params: OneClassParams,
}

impl OneClassBaseline {
    /// The parameters it was trained with.
    pub fn params(&self) -> &OneClassParams {
        &self.params
    }

    /// The one-class SVM (on standardised features).
    pub fn svm(&self) -> &SvmModel {
        &self.voter.svm
    }
}

impl NoveltyScorer for OneClassBaseline {
    fn patch_novelties(&self, patches: &[PatchAppearance]) -> Result<Vec<Option<NoveltyScore>>> {
        self.voter.patch_novelties(patches)
    }
}

/// Hyperparameters of the mixture-of-Gaussians baseline (3.2.2.3.2).
///
/// # Example
/// ```
/// use terra_learn::visual::MixtureBaselineParams;
/// let p = MixtureBaselineParams::thesis();
/// assert_eq!(p.max_known, 400);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MixtureBaselineParams {
    /// Candidate component counts are `1..=max_components`, chosen per mode
    /// by cross-validated held-out likelihood.
    pub max_components: usize,
    /// Cross-validation folds.
    pub folds: usize,
    /// At most this many known rows per mode (thesis: 400). Geometry rows
    /// are distinct geometry vectors (one per patch).
    pub max_known: usize,
    /// Pixels evaluated per patch (seeded subsample, as the SVM detectors'
    /// vote; the thesis's geometric means of eqs. 3-40 and 3-41 run over
    /// every pixel).
    pub vote_pixels: usize,
    /// Added to every covariance diagonal (on standardised features).
    pub reg_covar: f64,
    /// `p_novel` counts a pixel as novel when its fused log density is below
    /// this quantile of the fused log densities of the known training rows
    /// (the ROC sweep uses [`NoveltyScore::score`] instead).
    pub novel_quantile: f64,
    /// Seed of subsamples, cross-validation folds and EM initialisations.
    pub seed: u64,
    /// Standardise each mode's columns on its training rows.
    pub standardize: bool,
}

impl Default for MixtureBaselineParams {
    fn default() -> Self {
        Self::thesis()
    }
}

impl MixtureBaselineParams {
    /// Up to 5 components chosen by 5-fold CV, 400 known rows per mode, 32
    /// evaluated pixels, `reg_covar = 1e-3`, `p_novel` at the 5 % quantile,
    /// seed 0.
    pub fn thesis() -> Self {
        Self {
            max_components: 5,
            folds: 5,
            max_known: 400,
            vote_pixels: DEFAULT_VOTE_PIXELS,
            reg_covar: 1e-3,
            novel_quantile: 0.05,
            seed: 0,
            standardize: true,
        }
    }

    /// Fit one mixture per mode to known 17-element rows.
    ///
    /// # Errors
    /// Bad parameters, wrong column count, non-finite values, fewer rows (or
    /// distinct geometry vectors) than `max(folds, 5)`, or no component
    /// count that fits.
    pub fn fit(&self, known: ArrayView2<'_, f64>) -> Result<MixtureBaseline> {
        at_least("max_components", self.max_components, 1)?;
        at_least("folds", self.folds, 2)?;
        at_least("max_known", self.max_known, MIN_NOVELTY_ROWS)?;
        at_least("vote_pixels", self.vote_pixels, 1)?;
        if !(self.reg_covar.is_finite() && self.reg_covar >= 0.0) {
            return Err(VisualError::InvalidParameter {
                name: "reg_covar",
                message: format!("must be finite and >= 0, got {}", self.reg_covar),
            });
        }
        if !(self.novel_quantile > 0.0 && self.novel_quantile < 1.0) {
            return Err(VisualError::InvalidParameter {
                name: "novel_quantile",
                message: format!("must be in (0, 1), got {}", self.novel_quantile),
            });
        }
        // All known rows (checked), then per mode a subsample.
        let all = training_rows("known rows", known, usize::MAX, self.seed, 0)?;
        let needed = self.folds.max(MIN_NOVELTY_ROWS);
        let mut models = Vec::with_capacity(3);
        for mode in Mode::ALL {
            let indices: Vec<usize> = (0..all.nrows()).collect();
            let indices = if mode == Mode::Geometry {
                distinct_geometry(all.view(), &indices)
            } else {
                indices
            };
            if indices.len() < needed {
                return Err(VisualError::TooFewRows {
                    input: format!(
                        "known {} rows{}",
                        mode.name(),
                        if mode == Mode::Geometry {
                            " (distinct geometry vectors)"
                        } else {
                            ""
                        }
                    ),
                    got: indices.len(),
                    needed,
                });
            }
            let mut rng = super::common::rng_for(self.seed, 10 + mode.index() as u64);
            let picked = super::common::subsample(&indices, self.max_known, &mut rng);
            let mut x = gather(all.view(), &picked, mode.columns());
            let scaling = FeatureScaling::fit_or_identity(x.view(), self.standardize);
            scaling.apply_in_place(&mut x);
            let candidates: Vec<usize> = (1..=self.max_components).collect();
            let seed = derive_seed(self.seed, 20 + mode.index() as u64);
            let selection = select_n_components(
                &GmmParams::new(1).reg_covar(self.reg_covar).seed(seed),
                x.view(),
                &candidates,
                self.folds,
                seed,
            )
            .map_err(VisualError::mixture(format!(
                "fitting the {} mixture of the known terrain",
                mode.name()
            )))?;
            models.push(ModeMixture {
                scaling,
                gmm: selection.model,
                components: selection.best,
            });
        }
        let mut baseline = MixtureBaseline {
            models,
            threshold_log_density: f64::NEG_INFINITY,
            params: self.clone(),
        };
        // Threshold for p_novel: a quantile of the known rows' fused
        // per-pixel log densities.
        let sample: Vec<usize> = super::common::subsample(
            &(0..all.nrows()).collect::<Vec<_>>(),
            self.max_known,
            &mut super::common::rng_for(self.seed, 30),
        );
        let rows = all.select(Axis(0), &sample);
        let geometry = gather(
            rows.view(),
            &(0..rows.nrows()).collect::<Vec<_>>(),
            Mode::Geometry.columns(),
        );
        let mut fused: Vec<f64> = baseline
            .pixel_log_density(rows.view(), Mode::Color)?
            .iter()
            .zip(
                baseline
                    .pixel_log_density(rows.view(), Mode::Texture)?
                    .iter(),
            )
            .zip(baseline.log_density(Mode::Geometry, geometry)?.iter())
            .map(|((a, b), c)| a + b + c)
            .collect();
        fused.sort_unstable_by(f64::total_cmp);
        let q = ((fused.len() as f64 * self.novel_quantile).floor() as usize).min(fused.len() - 1);
        baseline.threshold_log_density = fused[q];
        Ok(baseline)
    }
}

/// One mode's mixture.
#[derive(Debug, Clone)]
struct ModeMixture {
    scaling: FeatureScaling,
    gmm: GaussianMixture,
    components: usize,
}

/// The mixture-of-Gaussians baseline: one mixture per sensing mode of the
/// known terrain; a patch's log density is the sum over modes (eq. 3-42) of
/// the mean pixel log density (the log of the geometric means of eqs. 3-40,
/// 3-41; geometry: the patch's one vector), and its novelty score minus
/// that. Densities are of the standardised features (a constant shift per
/// mode, irrelevant to thresholds).
#[derive(Debug, Clone)]
pub struct MixtureBaseline {
    models: Vec<ModeMixture>,
    threshold_log_density: f64,
    params: MixtureBaselineParams,
}

impl MixtureBaseline {
    /// The parameters it was fitted with.
    pub fn params(&self) -> &MixtureBaselineParams {
        &self.params
    }

    /// Number of Gaussian components chosen for `mode` by cross-validation.
    pub fn components(&self, mode: Mode) -> usize {
        self.models[mode.index()].components
    }

    /// The fitted mixture of `mode` (on standardised features).
    pub fn mixture(&self, mode: Mode) -> &GaussianMixture {
        &self.models[mode.index()].gmm
    }

    /// The fused per-pixel log density below which `p_novel` counts a
    /// pixel as novel.
    pub fn threshold_log_density(&self) -> f64 {
        self.threshold_log_density
    }

    fn log_density(&self, mode: Mode, mut x: Array2<f64>) -> Result<Vec<f64>> {
        let m = &self.models[mode.index()];
        m.scaling.apply_in_place(&mut x);
        Ok(m.gmm
            .log_density(x.view())
            .map_err(VisualError::mixture(format!(
                "{} mixture density",
                mode.name()
            )))?
            .to_vec())
    }

    fn pixel_log_density(&self, rows: ArrayView2<'_, f64>, mode: Mode) -> Result<Vec<f64>> {
        let all: Vec<usize> = (0..rows.nrows()).collect();
        self.log_density(mode, gather(rows, &all, mode.columns()))
    }
}

impl NoveltyScorer for MixtureBaseline {
    fn patch_novelties(&self, patches: &[PatchAppearance]) -> Result<Vec<Option<NoveltyScore>>> {
        check_patches(patches)?;
        let (x, spans) = voting_rows(patches, self.params.vote_pixels, self.params.seed)?;
        if x.nrows() == 0 {
            return Ok(vec![None; patches.len()]);
        }
        let color = self.pixel_log_density(x.view(), Mode::Color)?;
        let texture = self.pixel_log_density(x.view(), Mode::Texture)?;
        // One geometry row per scored patch.
        let starts: Vec<usize> = spans.iter().flatten().map(|&(s, _)| s).collect();
        let geometry = self.log_density(
            Mode::Geometry,
            gather(x.view(), &starts, Mode::Geometry.columns()),
        )?;
        let mut g = geometry.into_iter();
        let mut out = Vec::with_capacity(patches.len());
        for span in spans {
            let Some((start, end)) = span else {
                out.push(None);
                continue;
            };
            let Some(geometry_ld) = g.next() else {
                out.push(None);
                continue;
            };
            let n = (end - start) as f64;
            let mean_color: f64 = color[start..end].iter().sum::<f64>() / n;
            let mean_texture: f64 = texture[start..end].iter().sum::<f64>() / n;
            let novel = (start..end)
                .filter(|&i| color[i] + texture[i] + geometry_ld < self.threshold_log_density)
                .count();
            out.push(Some(NoveltyScore {
                p_novel: novel as f64 / n,
                score: -(mean_color + mean_texture + geometry_ld),
                pixels_used: end - start,
            }));
        }
        Ok(out)
    }
}

/// Compile-time check that the row width matches the layout this module assumes.
const _: () = assert!(FULL_DIM == 17);
