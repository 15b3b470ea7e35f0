//! The novel-terrain detector of 3.2.2: a two-class RBF SVM separating
//! known terrain from the unlabeled "world" on the 17-element concatenated
//! feature, patches decided by a majority vote of their pixels (eq. 3-39).

use ndarray::{Array2, ArrayView2, concatenate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use terra_core::appearance::{FULL_DIM, PatchAppearance};
use terra_core::learn::Fit;

use crate::Dataset;
use crate::svm::rbf32::RbfF32;
use crate::svm::{Kernel, SvmModel, SvmParams};

use super::common::{
    FeatureScaling, at_least, check_patches, check_rows, derive_seed, patch_seed, positive,
    rng_for, subsample, vote_statistic,
};
use super::error::{Result, VisualError};

/// Fewest known (and world) training rows of a novelty detector.
pub const MIN_NOVELTY_ROWS: usize = 5;

/// What a novelty detector says of one patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoveltyScore {
    /// Share of the voting pixels judged novel, in [0, 1]; the patch is
    /// novel by the majority vote of eq. 3-39 when `p_novel > 0.5`. This is
    /// the `P(Novel)` of eq. 5-2.
    pub p_novel: f64,
    /// Higher = more novel, for ROC sweeps. For the SVM detectors it is
    /// minus the entry at 0-based rank `⌊n/2⌋` of the voting pixels' sorted
    /// decision values ("known" side positive): thresholding it at `t` is
    /// exactly the majority vote with the pixels' decision threshold moved
    /// to `-t`, so `score > 0` ⇔ novel by strict majority at the SVM's own
    /// threshold. For the mixture: minus the fused log density.
    pub score: f64,
    /// Pixels that voted (at most the detector's `vote_pixels`).
    pub pixels_used: usize,
}

/// Anything that scores patches for novelty (the two-class detector and the
/// baselines of 3.2.2.3).
pub trait NoveltyScorer: Send + Sync {
    /// Novelty of one patch.
    ///
    /// `None` when the patch cannot be scored (e.g. no geometry, no pixels):
    /// callers must treat it as Unknown.
    ///
    /// # Errors
    /// [`VisualError::InvalidPatch`] for a non-finite patch.
    fn patch_novelty(&self, patch: &PatchAppearance) -> Result<Option<NoveltyScore>> {
        Ok(self
            .patch_novelties(std::slice::from_ref(patch))?
            .pop()
            .flatten())
    }

    /// Novelty of many patches (one frame), batched; the same results as
    /// [`patch_novelty`](Self::patch_novelty) on each (which calls this on
    /// a batch of one).
    ///
    /// # Errors
    /// [`VisualError::InvalidPatch`] naming the first non-finite patch.
    fn patch_novelties(&self, patches: &[PatchAppearance]) -> Result<Vec<Option<NoveltyScore>>>;
}

/// Hyperparameters of the two-class novelty detector (3.2.2.2).
///
/// # Example
/// ```
/// use terra_learn::visual::NoveltyParams;
/// let p = NoveltyParams::thesis();
/// assert_eq!((p.c, p.gamma, p.world_cost_ratio), (1.0, 1.0, 0.05));
/// assert_eq!((p.max_known, p.max_world), (400, 2000));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct NoveltyParams {
    /// C-SVC cost of the known class `c_A` (thesis: 1).
    pub c: f64,
    /// RBF `gamma` on standardised features (thesis: 1).
    pub gamma: f64,
    /// `c_W / c_A`: the world class's cost relative to the known class
    /// (LIBSVM class weight of the world; thesis: 0.05).
    pub world_cost_ratio: f64,
    /// At most this many known rows (seeded subsample; thesis: 400).
    pub max_known: usize,
    /// At most this many world rows (seeded subsample; thesis: 2000).
    pub max_world: usize,
    /// At most this many pixels of a patch vote (seeded subsample per patch,
    /// our fast path beside eq. 3-39, which votes over every pixel).
    pub vote_pixels: usize,
    /// Seed of the training subsamples and of the vote subsamples.
    pub seed: u64,
    /// Standardise the 17 columns on the known + world training rows to
    /// zero mean and unit total variance (variance 1/17 each,
    /// [`FeatureScaling::fit_unit_total_variance`]), the scale `gamma = 1`
    /// presumes.
    pub standardize: bool,
}

/// Default pixels voting per patch.
pub const DEFAULT_VOTE_PIXELS: usize = 32;

impl Default for NoveltyParams {
    fn default() -> Self {
        Self::thesis()
    }
}

impl NoveltyParams {
    /// RBF C-SVC, C = 1, gamma = 1, c_W / c_A = 0.05, 400 known and 2000
    /// world rows (3.2.2.2); 32 voting pixels per patch, standardised
    /// features, seed 0.
    pub fn thesis() -> Self {
        Self {
            c: 1.0,
            gamma: 1.0,
            world_cost_ratio: 0.05,
            max_known: 400,
            max_world: 2000,
            vote_pixels: DEFAULT_VOTE_PIXELS,
            seed: 0,
            standardize: true,
        }
    }

    /// Validate.
    ///
    /// # Errors
    /// [`VisualError::InvalidParameter`] naming the bad value.
    pub fn check(&self) -> Result<()> {
        positive("c", self.c)?;
        positive("gamma", self.gamma)?;
        positive("world_cost_ratio", self.world_cost_ratio)?;
        at_least("max_known", self.max_known, MIN_NOVELTY_ROWS)?;
        at_least("max_world", self.max_world, MIN_NOVELTY_ROWS)?;
        at_least("vote_pixels", self.vote_pixels, 1)
    }

    /// The SVM's training set as [`fit`](Self::fit) builds it: the seeded
    /// subsamples of known (label +1, first) and world rows (label -1),
    /// standardised by the returned scaling (for cross-checks against
    /// LIBSVM: `svm-train -c C -g gamma -w-1 world_cost_ratio`).
    ///
    /// # Errors
    /// As [`fit`](Self::fit), before any training.
    pub fn training_set(
        &self,
        known: ArrayView2<'_, f64>,
        world: ArrayView2<'_, f64>,
    ) -> Result<(Dataset, FeatureScaling)> {
        self.check()?;
        let known = training_rows("known rows", known, self.max_known, self.seed, 1)?;
        let world = training_rows("world rows", world, self.max_world, self.seed, 2)?;
        let mut x = concatenate![ndarray::Axis(0), known, world];
        let scaling = FeatureScaling::fit_total_or_identity(x.view(), self.standardize);
        scaling.apply_in_place(&mut x);
        let y: Vec<i32> = (0..x.nrows())
            .map(|i| if i < known.nrows() { KNOWN } else { WORLD })
            .collect();
        let data = Dataset::new(x, y).map_err(|e| VisualError::Svm {
            context: "the novelty detector's training set (known vs world)".into(),
            source: e.into(),
        })?;
        Ok((data, scaling))
    }

    /// Train on known rows (labelled terrain of any known class) and world
    /// rows (unlabeled pixels of the surroundings), both 17-element rows.
    ///
    /// # Errors
    /// Bad parameters, wrong column count, non-finite values, fewer than
    /// [`MIN_NOVELTY_ROWS`] known or world rows, or an SVM failure.
    pub fn fit(
        &self,
        known: ArrayView2<'_, f64>,
        world: ArrayView2<'_, f64>,
    ) -> Result<NoveltyDetector> {
        let (data, scaling) = self.training_set(known, world)?;
        let what = "training the novelty detector (known vs world)";
        let svm = SvmParams::c_svc(Kernel::Rbf { gamma: self.gamma })
            .c(self.c)
            .class_weight(WORLD, self.world_cost_ratio)
            .seed(derive_seed(self.seed, 3))
            .fit(&data)
            .map_err(VisualError::svm(what))?;
        let known_sign = if svm.labels().first() == Some(&KNOWN) {
            1.0
        } else {
            -1.0
        };
        Ok(NoveltyDetector {
            voter: SvmVoter::new(svm, scaling, known_sign, self.vote_pixels, self.seed),
            params: self.clone(),
        })
    }
}

/// Label of known terrain in the two-class SVM.
const KNOWN: i32 = 1;
/// Label of the world.
const WORLD: i32 = -1;

/// Check 17-column finite rows, at least [`MIN_NOVELTY_ROWS`], and take a
/// seeded subsample of at most `max`.
pub(crate) fn training_rows(
    input: &str,
    rows: ArrayView2<'_, f64>,
    max: usize,
    seed: u64,
    tag: u64,
) -> Result<Array2<f64>> {
    check_rows(input, rows, FULL_DIM, std::slice::from_ref(&(0..FULL_DIM)))?;
    if rows.nrows() < MIN_NOVELTY_ROWS {
        return Err(VisualError::TooFewRows {
            input: input.into(),
            got: rows.nrows(),
            needed: MIN_NOVELTY_ROWS,
        });
    }
    let all: Vec<usize> = (0..rows.nrows()).collect();
    let picked = subsample(&all, max, &mut rng_for(seed, tag));
    Ok(rows.select(ndarray::Axis(0), &picked))
}

/// The two-class (known vs world) novelty detector.
#[derive(Debug, Clone)]
pub struct NoveltyDetector {
    voter: SvmVoter,
    params: NoveltyParams,
}

impl NoveltyDetector {
    /// The parameters it was trained with.
    pub fn params(&self) -> &NoveltyParams {
        &self.params
    }

    /// The SVM (on standardised features; known = +1, world = -1).
    pub fn svm(&self) -> &SvmModel {
        &self.voter.svm
    }

    /// The feature scaling.
    pub fn scaling(&self) -> &FeatureScaling {
        &self.voter.scaling
    }

    /// Per-row "knownness" of 17-element rows: the SVM decision value with
    /// the known side positive (a pixel is novel where it is < 0), computed
    /// as the votes are, in single precision (within about
    /// `1e-6 * sum |coef|` of the `f64` [`SvmModel::decision_values`]).
    ///
    /// # Errors
    /// Wrong column count or non-finite values.
    pub fn pixel_decision_values(&self, rows: ArrayView2<'_, f64>) -> Result<Vec<f64>> {
        check_rows("rows", rows, FULL_DIM, std::slice::from_ref(&(0..FULL_DIM)))?;
        self.voter.knownness(rows.to_owned())
    }
}

impl NoveltyScorer for NoveltyDetector {
    fn patch_novelties(&self, patches: &[PatchAppearance]) -> Result<Vec<Option<NoveltyScore>>> {
        self.voter.patch_novelties(patches)
    }
}

/// An SVM on 17-element rows whose decision values vote per patch (shared
/// by the two-class detector and the one-class baseline).
#[derive(Debug, Clone)]
pub(crate) struct SvmVoter {
    pub(crate) svm: SvmModel,
    pub(crate) scaling: FeatureScaling,
    /// +1 when a positive decision value means "known".
    pub(crate) known_sign: f64,
    pub(crate) vote_pixels: usize,
    pub(crate) seed: u64,
    /// The RBF decision function in single precision (the `rbf32` module):
    /// pixel votes are the per-frame cost, and twice the SIMD lanes halve
    /// it. `None` for other kernels (the `f64` engine then votes).
    fast: Option<RbfF32>,
}

impl SvmVoter {
    pub(crate) fn new(
        svm: SvmModel,
        scaling: FeatureScaling,
        known_sign: f64,
        vote_pixels: usize,
        seed: u64,
    ) -> Self {
        let parts = svm.parts();
        let fast = match parts.kernel {
            Kernel::Rbf { gamma } if parts.rho.len() == 1 && parts.sv_coef.nrows() == 1 => {
                let coef: Vec<f64> = parts.sv_coef.row(0).to_vec();
                Some(RbfF32::new(
                    parts.support_vectors.view(),
                    &coef,
                    gamma,
                    parts.rho[0],
                ))
            }
            _ => None,
        };
        Self {
            svm,
            scaling,
            known_sign,
            vote_pixels,
            seed,
            fast,
        }
    }

    /// Knownness of unscaled 17-element rows.
    fn knownness(&self, mut x: Array2<f64>) -> Result<Vec<f64>> {
        self.scaling.apply_in_place(&mut x);
        if let Some(fast) = self.fast.as_ref().filter(|f| f.n_features() == x.ncols()) {
            let x = x.as_standard_layout();
            let rows = x.as_slice().expect("standard-layout rows are contiguous");
            return Ok(fast
                .decision_values(rows)
                .into_iter()
                .map(|d| self.known_sign * d)
                .collect());
        }
        let dec = self
            .svm
            .decision_values(x.view())
            .map_err(VisualError::svm("novelty decision values"))?;
        Ok(dec.column(0).iter().map(|&d| self.known_sign * d).collect())
    }

    pub(crate) fn patch_novelties(
        &self,
        patches: &[PatchAppearance],
    ) -> Result<Vec<Option<NoveltyScore>>> {
        check_patches(patches)?;
        let (x, spans) = voting_rows(patches, self.vote_pixels, self.seed)?;
        if x.nrows() == 0 {
            return Ok(vec![None; patches.len()]);
        }
        let known = self.knownness(x)?;
        Ok(spans
            .into_iter()
            .map(|span| {
                span.map(|(start, end)| {
                    let mut d = known[start..end].to_vec();
                    let novel = d.iter().filter(|&&v| v < 0.0).count();
                    NoveltyScore {
                        p_novel: novel as f64 / d.len() as f64,
                        score: -vote_statistic(&mut d),
                        pixels_used: d.len(),
                    }
                })
            })
            .collect())
    }
}

/// Indices of the pixels of `patch` that vote: all when there are at most
/// `vote_pixels`, else a seeded subsample depending on the patch only.
pub(crate) fn voting_pixels(patch: &PatchAppearance, vote_pixels: usize, seed: u64) -> Vec<usize> {
    let all: Vec<usize> = (0..patch.pixels.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(patch_seed(seed, patch));
    subsample(&all, vote_pixels, &mut rng)
}

/// `[start, end)` of a patch's rows in a batch, `None` when it cannot be scored.
pub(crate) type PatchSpan = Option<(usize, usize)>;

/// The 17-element rows of the voting pixels of every patch that has
/// geometry and pixels, and each patch's `[start, end)` in them (`None`:
/// cannot be scored).
pub(crate) fn voting_rows(
    patches: &[PatchAppearance],
    vote_pixels: usize,
    seed: u64,
) -> Result<(Array2<f64>, Vec<PatchSpan>)> {
    let mut spans = Vec::with_capacity(patches.len());
    let mut data: Vec<f64> = Vec::new();
    let mut n = 0;
    for patch in patches {
        let Some(g) = patch.geometry.filter(|_| !patch.pixels.is_empty()) else {
            spans.push(None);
            continue;
        };
        let start = n;
        for i in voting_pixels(patch, vote_pixels, seed) {
            data.extend(patch.pixels[i].iter().map(|&v| f64::from(v)));
            data.extend_from_slice(&g);
            n += 1;
        }
        spans.push(Some((start, n)));
    }
    // Every row above pushes exactly FULL_DIM values, so this cannot fail.
    let x =
        Array2::from_shape_vec((n, FULL_DIM), data).map_err(|e| VisualError::InvalidParameter {
            name: "patches",
            message: format!("internal shape error: {e}"),
        })?;
    Ok((x, spans))
}
