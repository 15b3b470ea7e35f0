//! The known-class visual terrain classifier of 3.1.2.2: one linear C-SVC
//! with probabilities per sensing mode, per-patch likelihoods as geometric
//! means over the patch's pixels (eqs. 3-29, 3-30), modes fused by naive
//! Bayes (eq. 3-28).

use ndarray::{Array2, ArrayView2};
use rayon::prelude::*;
use terra_core::appearance::{FULL_DIM, PatchAppearance};
use terra_core::learn::{Fit, argmax};

use crate::Dataset;
use crate::svm::{Kernel, SvmModel, SvmParams};

use super::common::{
    FeatureScaling, Mode, ModeSet, at_least, check_patches, check_rows, derive_seed,
    distinct_geometry, gather, mode_columns, positive, rng_for, subsample,
};
use super::error::{Result, VisualError};
use super::linear::{LANES, LinearProbabilityModel, Scratch};

/// Fewest training rows per class and mode.
pub const MIN_ROWS_PER_CLASS: usize = 5;

/// Probabilities are clamped to at least this before logs are taken
/// (LIBSVM's own pairwise clip).
pub const DEFAULT_PROBABILITY_FLOOR: f64 = 1e-7;

/// Hyperparameters of the known-class classifier (3.1.2.2).
///
/// # Example
/// ```
/// use terra_learn::visual::{ModeSet, VisualClassifierParams};
/// let params = VisualClassifierParams { modes: ModeSet::COLOR_ONLY, ..VisualClassifierParams::thesis() };
/// assert_eq!(params.c, 10.0);
/// assert_eq!(params.per_class, 400);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct VisualClassifierParams {
    /// Linear C-SVC cost (thesis: 10, by cross-validation).
    pub c: f64,
    /// Sensing modes to train (one SVM each).
    pub modes: ModeSet,
    /// At most this many training rows per class per mode, drawn at random
    /// (seeded) when more are given (thesis: 400).
    pub per_class: usize,
    /// Seed of the subsampling and of the SVMs' probability cross-validation.
    pub seed: u64,
    /// Standardise every mode's columns on its training rows (see
    /// [`FeatureScaling`]); the scaling is folded into the SVM weights, so
    /// prediction pays nothing for it.
    pub standardize: bool,
    /// Geometry training rows: keep one row per distinct geometry vector per
    /// class. A 17-element row repeats its patch's geometry on every pixel,
    /// so without this a near patch with 2000 pixels would outweigh 100 far
    /// ones; with it, the geometry SVM is trained on patches, as the thesis
    /// describes ("each patch had only a single geometry feature vector").
    pub distinct_geometry: bool,
    /// Clamp of per-pixel probabilities before the logs of eq. 3-29.
    pub probability_floor: f64,
}

impl Default for VisualClassifierParams {
    fn default() -> Self {
        Self::thesis()
    }
}

impl VisualClassifierParams {
    /// The thesis's settings: linear C-SVC, C = 10, probabilities, 400
    /// vectors per class per mode, color + texture + geometry; our additions:
    /// standardised features, distinct geometry rows, seed 0.
    pub fn thesis() -> Self {
        Self {
            c: 10.0,
            modes: ModeSet::ALL,
            per_class: 400,
            seed: 0,
            standardize: true,
            distinct_geometry: true,
            probability_floor: DEFAULT_PROBABILITY_FLOOR,
        }
    }

    /// Validate the hyperparameters.
    ///
    /// # Errors
    /// [`VisualError::InvalidParameter`] naming the bad one.
    pub fn check(&self) -> Result<()> {
        positive("c", self.c)?;
        at_least("per_class", self.per_class, MIN_ROWS_PER_CLASS)?;
        if self.modes.is_empty() {
            return Err(VisualError::InvalidParameter {
                name: "modes",
                message: "no sensing mode selected".into(),
            });
        }
        if !(self.probability_floor > 0.0 && self.probability_floor < 0.01) {
            return Err(VisualError::InvalidParameter {
                name: "probability_floor",
                message: format!("must be in (0, 0.01), got {}", self.probability_floor),
            });
        }
        Ok(())
    }

    /// Train on 17-element rows (`terra_core::appearance` layout; only the
    /// columns of the selected modes are read and must be finite) with one
    /// class label per row.
    ///
    /// # Errors
    /// Bad parameters, wrong column count, non-finite features, label count
    /// mismatch, a single class, fewer than [`MIN_ROWS_PER_CLASS`] rows (for
    /// geometry: distinct geometry vectors) of a class, or an SVM failure.
    pub fn fit(&self, rows: ArrayView2<'_, f64>, labels: &[i32]) -> Result<VisualClassifier> {
        let (classes, data) = self.rows_training_data(rows, labels)?;
        self.train(classes, data)
    }

    /// Choose `C` by `folds`-fold cross-validation (the thesis's "C
    /// optimized by cross-validation", 3.1.2.2): for every mode, the
    /// training rows [`fit`](Self::fit) would use (subsampled, standardised)
    /// are cross-validated per pixel row with every value of `c_values`
    /// (same folds for every value); the best `C` has the highest accuracy
    /// averaged over the modes (ties: the earlier value).
    ///
    /// # Errors
    /// As [`fit`](Self::fit), empty or non-positive `c_values`, `folds < 2`
    /// or more folds than rows of a mode.
    pub fn tune_c(
        &self,
        rows: ArrayView2<'_, f64>,
        labels: &[i32],
        c_values: &[f64],
        folds: usize,
    ) -> Result<CTuning> {
        if c_values.is_empty() {
            return Err(VisualError::InvalidParameter {
                name: "c_values",
                message: "need at least one value of C".into(),
            });
        }
        for &c in c_values {
            positive("c_values", c)?;
        }
        at_least("folds", folds, 2)?;
        let (_, data) = self.rows_training_data(rows, labels)?;
        let mut accuracy = Vec::with_capacity(data.len());
        for (mode, mut x, y) in data {
            let scaling = FeatureScaling::fit_or_identity(x.view(), self.standardize);
            scaling.apply_in_place(&mut x);
            let what = format!("cross-validating the {} SVM", mode.name());
            let dataset = Dataset::new(x, y).map_err(|e| VisualError::Svm {
                context: what.clone(),
                source: e.into(),
            })?;
            let per_c = c_values
                .par_iter()
                .map(|&c| {
                    crate::svm::cross_validate(
                        &SvmParams::c_svc(Kernel::Linear).c(c),
                        &dataset,
                        folds,
                        derive_seed(self.seed, 0x4356 + mode.index() as u64),
                    )
                    .map(|cv| cv.accuracy)
                    .map_err(VisualError::svm(what.clone()))
                })
                .collect::<Result<Vec<f64>>>()?;
            accuracy.push((mode, per_c));
        }
        let mean =
            |i: usize| accuracy.iter().map(|(_, a)| a[i]).sum::<f64>() / accuracy.len() as f64;
        let best = argmax((0..c_values.len()).map(mean)).map_or(0, |b| b.0);
        Ok(CTuning {
            c_values: c_values.to_vec(),
            accuracy,
            best_c: c_values[best],
        })
    }

    /// Validated, subsampled per-mode training rows from 17-element rows.
    #[allow(clippy::type_complexity)]
    fn rows_training_data(
        &self,
        rows: ArrayView2<'_, f64>,
        labels: &[i32],
    ) -> Result<(Vec<i32>, Vec<(Mode, Array2<f64>, Vec<i32>)>)> {
        self.check()?;
        let cols: Vec<_> = self.modes.modes().map(Mode::columns).collect();
        check_rows("training rows", rows, FULL_DIM, &cols)?;
        if labels.len() != rows.nrows() {
            return Err(VisualError::LengthMismatch {
                input: "training rows".into(),
                rows: rows.nrows(),
                labels: labels.len(),
            });
        }
        let classes = distinct_classes(labels)?;
        let by_class: Vec<Vec<usize>> = classes
            .iter()
            .map(|&c| (0..labels.len()).filter(|&i| labels[i] == c).collect())
            .collect();
        let data: Vec<(Mode, Array2<f64>, Vec<i32>)> = self
            .modes
            .modes()
            .map(|mode| {
                let mut picked = Vec::new();
                let mut y = Vec::new();
                for (ci, (&class, members)) in classes.iter().zip(&by_class).enumerate() {
                    let members = if mode == Mode::Geometry && self.distinct_geometry {
                        distinct_geometry(rows, members)
                    } else {
                        members.clone()
                    };
                    let chosen = self.pick(mode, ci, class, &members)?;
                    y.extend(std::iter::repeat_n(class, chosen.len()));
                    picked.extend(chosen);
                }
                Ok((mode, gather(rows, &picked, mode.columns()), y))
            })
            .collect::<Result<_>>()?;
        Ok((classes, data))
    }

    /// Train on whole patches with one class label per patch: color and
    /// texture rows from every pixel, one geometry row per patch that has
    /// geometry (patches without are skipped for that mode only).
    ///
    /// # Errors
    /// As [`fit`](Self::fit); a non-finite patch is
    /// [`VisualError::InvalidPatch`].
    pub fn fit_patches(
        &self,
        patches: &[PatchAppearance],
        labels: &[i32],
    ) -> Result<VisualClassifier> {
        self.check()?;
        check_patches(patches)?;
        if labels.len() != patches.len() {
            return Err(VisualError::LengthMismatch {
                input: "training patches".into(),
                rows: patches.len(),
                labels: labels.len(),
            });
        }
        let classes = distinct_classes(labels)?;
        let data: Vec<(Mode, Array2<f64>, Vec<i32>)> = self
            .modes
            .modes()
            .map(|mode| {
                let cols = mode.columns();
                let mut x: Vec<f64> = Vec::new();
                let mut y = Vec::new();
                for (ci, &class) in classes.iter().enumerate() {
                    // (patch, pixel) of every training row of this class.
                    let mut members: Vec<(usize, usize)> = Vec::new();
                    for (pi, (p, &l)) in patches.iter().zip(labels).enumerate() {
                        if l != class {
                            continue;
                        }
                        match mode {
                            Mode::Geometry => {
                                if p.geometry.is_some() {
                                    members.push((pi, 0));
                                }
                            }
                            _ => members.extend((0..p.pixels.len()).map(|k| (pi, k))),
                        }
                    }
                    let chosen = self.pick(mode, ci, class, &members)?;
                    for (pi, k) in chosen {
                        let p = &patches[pi];
                        match (mode, p.geometry) {
                            (Mode::Geometry, Some(g)) => x.extend_from_slice(&g),
                            _ => x.extend(p.pixels[k][cols.clone()].iter().map(|&v| f64::from(v))),
                        }
                        y.push(class);
                    }
                }
                let n = y.len();
                let x = Array2::from_shape_vec((n, mode.dim()), x).map_err(|e| {
                    VisualError::InvalidParameter {
                        name: "patches",
                        message: format!("internal shape error: {e}"),
                    }
                })?;
                Ok((mode, x, y))
            })
            .collect::<Result<_>>()?;
        self.train(classes, data)
    }

    /// At most `per_class` of `members` (seeded per mode and class).
    fn pick<T: Copy>(&self, mode: Mode, ci: usize, class: i32, members: &[T]) -> Result<Vec<T>> {
        if members.len() < MIN_ROWS_PER_CLASS {
            return Err(VisualError::TooFewRows {
                input: format!(
                    "{} training rows of class {class}{}",
                    mode.name(),
                    if mode == Mode::Geometry && self.distinct_geometry {
                        " (distinct geometry vectors)"
                    } else {
                        ""
                    }
                ),
                got: members.len(),
                needed: MIN_ROWS_PER_CLASS,
            });
        }
        let mut rng = rng_for(self.seed, (mode.index() as u64) << 32 | ci as u64);
        Ok(subsample(members, self.per_class, &mut rng))
    }

    fn train(
        &self,
        classes: Vec<i32>,
        data: Vec<(Mode, Array2<f64>, Vec<i32>)>,
    ) -> Result<VisualClassifier> {
        let trained: Vec<ModeModel> = data
            .into_par_iter()
            .map(|(mode, mut x, y)| {
                let scaling = FeatureScaling::fit_or_identity(x.view(), self.standardize);
                scaling.apply_in_place(&mut x);
                let n = y.len();
                let what = format!("training the {} SVM", mode.name());
                let dataset = Dataset::new(x, y).map_err(|e| VisualError::Svm {
                    context: what.clone(),
                    source: e.into(),
                })?;
                let svm = SvmParams::c_svc(Kernel::Linear)
                    .c(self.c)
                    .probability(true)
                    .seed(derive_seed(self.seed, 0x5356_4d00 + mode.index() as u64))
                    .fit(&dataset)
                    .map_err(VisualError::svm(what.clone()))?;
                let fast = LinearProbabilityModel::new(&svm, &scaling, &classes, &what)?;
                Ok(ModeModel {
                    scaling,
                    svm,
                    fast,
                    training_rows: n,
                })
            })
            .collect::<Result<_>>()?;
        let mut models: [Option<ModeModel>; 3] = [None, None, None];
        for (mode, model) in self.modes.modes().zip(trained) {
            models[mode.index()] = Some(model);
        }
        Ok(VisualClassifier {
            labels: classes,
            models,
            params: self.clone(),
        })
    }
}

/// Result of [`VisualClassifierParams::tune_c`].
#[derive(Debug, Clone, PartialEq)]
pub struct CTuning {
    /// The candidate values, as given.
    pub c_values: Vec<f64>,
    /// Per trained mode, the cross-validated pixel accuracy (in [0, 1]) of
    /// each candidate.
    pub accuracy: Vec<(Mode, Vec<f64>)>,
    /// The candidate with the best accuracy averaged over modes.
    pub best_c: f64,
}

/// Sorted distinct labels; at least two.
fn distinct_classes(labels: &[i32]) -> Result<Vec<i32>> {
    let mut classes = labels.to_vec();
    classes.sort_unstable();
    classes.dedup();
    match classes.len() {
        0 => Err(VisualError::TooFewRows {
            input: "training rows".into(),
            got: 0,
            needed: 2 * MIN_ROWS_PER_CLASS,
        }),
        1 => Err(VisualError::SingleClass { label: classes[0] }),
        _ => Ok(classes),
    }
}

/// One trained sensing mode.
#[derive(Debug, Clone)]
struct ModeModel {
    scaling: FeatureScaling,
    svm: SvmModel,
    fast: LinearProbabilityModel,
    training_rows: usize,
}

/// A trained known-class classifier: one linear SVM per sensing mode.
///
/// Made by [`VisualClassifierParams::fit`] or
/// [`VisualClassifierParams::fit_patches`].
#[derive(Debug, Clone)]
pub struct VisualClassifier {
    labels: Vec<i32>,
    models: [Option<ModeModel>; 3],
    params: VisualClassifierParams,
}

/// What the known-class classifier says of one patch.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchClassification {
    /// Class labels, ascending (the order of every per-class vector here).
    pub labels: Vec<i32>,
    /// Naive-Bayes fused posterior over the known classes (eq. 3-28,
    /// normalised): sums to 1. Uniform when no mode could be used.
    pub posterior: Vec<f64>,
    /// The most likely class (the lowest label on ties).
    pub best: i32,
    /// Its posterior (experiments sweep a threshold on it: below it the
    /// patch is "unclassified").
    pub best_posterior: f64,
    /// Modes that contributed: trained modes the patch has data for
    /// (geometry needs `PatchAppearance::geometry`, color and texture at
    /// least one pixel). Empty when nothing could be used.
    pub modes_used: ModeSet,
    /// Per mode (indexed by [`Mode::index`]), the log of the per-patch class
    /// likelihood: for color and texture the mean log pixel probability
    /// (the log of the geometric mean, eqs. 3-29, 3-30), for geometry the
    /// log probability of the patch's vector. `None` where the mode was not
    /// used.
    pub mode_log_likelihood: [Option<Vec<f64>>; 3],
}

impl PatchClassification {
    fn fuse(
        labels: &[i32],
        mode_log_likelihood: [Option<Vec<f64>>; 3],
        use_modes: ModeSet,
    ) -> Self {
        let k = labels.len();
        let mut log_post = vec![0.0; k];
        let mut modes_used = ModeSet::NONE;
        for mode in use_modes.modes() {
            if let Some(ll) = &mode_log_likelihood[mode.index()] {
                modes_used = modes_used.with(mode);
                for (a, &b) in log_post.iter_mut().zip(ll) {
                    *a += b;
                }
            }
        }
        let max = log_post.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut posterior: Vec<f64> = log_post.iter().map(|&v| (v - max).exp()).collect();
        let total: f64 = posterior.iter().sum();
        for p in &mut posterior {
            *p /= total;
        }
        let best = argmax(posterior.iter().copied()).map_or(0, |b| b.0);
        Self {
            labels: labels.to_vec(),
            best: labels[best],
            best_posterior: posterior[best],
            posterior,
            modes_used,
            mode_log_likelihood,
        }
    }

    /// The same patch fused over `modes` only (those of them that were
    /// used): e.g. `ModeSet::COLOR_ONLY` for the color row of Table 3-1
    /// from one all-modes classifier.
    pub fn restricted_to(&self, modes: ModeSet) -> PatchClassification {
        let mut kept: [Option<Vec<f64>>; 3] = [None, None, None];
        for mode in modes.modes() {
            kept[mode.index()] = self.mode_log_likelihood[mode.index()].clone();
        }
        Self::fuse(&self.labels, kept, modes)
    }

    /// Posterior of class `label` (`None` if unknown to the classifier).
    pub fn posterior_of(&self, label: i32) -> Option<f64> {
        self.labels
            .iter()
            .position(|&l| l == label)
            .map(|i| self.posterior[i])
    }
}

impl VisualClassifier {
    /// Class labels, ascending.
    pub fn labels(&self) -> &[i32] {
        &self.labels
    }

    /// The parameters it was trained with.
    pub fn params(&self) -> &VisualClassifierParams {
        &self.params
    }

    /// The modes it was trained on.
    pub fn modes(&self) -> ModeSet {
        self.params.modes
    }

    /// The SVM of `mode` (trained on standardised features, see
    /// [`scaling`](Self::scaling)).
    pub fn svm(&self, mode: Mode) -> Option<&SvmModel> {
        self.models[mode.index()].as_ref().map(|m| &m.svm)
    }

    /// The feature scaling of `mode`.
    pub fn scaling(&self, mode: Mode) -> Option<&FeatureScaling> {
        self.models[mode.index()].as_ref().map(|m| &m.scaling)
    }

    /// Training rows used for `mode` (after subsampling).
    pub fn training_rows(&self, mode: Mode) -> Option<usize> {
        self.models[mode.index()].as_ref().map(|m| m.training_rows)
    }

    /// Classify one patch.
    ///
    /// # Errors
    /// [`VisualError::InvalidPatch`] for a non-finite patch.
    pub fn classify_patch(&self, patch: &PatchAppearance) -> Result<PatchClassification> {
        check_patches(std::slice::from_ref(patch))?;
        let mut scratch = self.scratch();
        Ok(self.classify_checked(patch, &mut scratch))
    }

    /// Classify many patches (one frame), in parallel: the App. D fast path
    /// (per-pair weight vectors with the standardisation folded in, 8 pixels
    /// per SIMD lane batch, vectorized `exp`, exact coupling, logs taken once
    /// per block of pixels). Same results as
    /// [`classify_patch`](Self::classify_patch) on each.
    ///
    /// # Errors
    /// [`VisualError::InvalidPatch`] naming the first non-finite patch.
    pub fn classify_patches(
        &self,
        patches: &[PatchAppearance],
    ) -> Result<Vec<PatchClassification>> {
        check_patches(patches)?;
        Ok(patches
            .par_iter()
            .with_min_len(8)
            .map_init(|| self.scratch(), |s, p| self.classify_checked(p, s))
            .collect())
    }

    /// Per-pixel class probabilities of `mode` for `rows` (`mode.dim()`
    /// columns, or 17-element rows of which the mode's columns are read),
    /// `n x labels().len()` in [`labels`](Self::labels) order.
    ///
    /// # Errors
    /// [`VisualError::ModeNotTrained`], wrong column count, non-finite values.
    pub fn pixel_probabilities(
        &self,
        mode: Mode,
        rows: ArrayView2<'_, f64>,
    ) -> Result<Array2<f64>> {
        let model = self.models[mode.index()]
            .as_ref()
            .ok_or(VisualError::ModeNotTrained { mode })?;
        let x = mode_columns("rows", mode, rows)?;
        let k = self.labels.len();
        let mut out = Array2::zeros((x.nrows(), k));
        let (Some(xs), Some(os)) = (x.as_slice(), out.as_slice_mut()) else {
            // Unreachable: both arrays are freshly allocated in standard layout.
            return Err(VisualError::InvalidParameter {
                name: "rows",
                message: "internal layout error".into(),
            });
        };
        let dim = mode.dim();
        os.par_chunks_mut(k * LANES)
            .zip(xs.par_chunks(dim * LANES))
            .with_min_len(32)
            .for_each_init(
                || model.fast.scratch(),
                |s, (o, xr)| model.fast.probabilities_rows(xr, s, o),
            );
        Ok(out)
    }

    fn scratch(&self) -> ClassifyScratch {
        let k = self.labels.len();
        ClassifyScratch {
            per_mode: std::array::from_fn(|i| self.models[i].as_ref().map(|m| m.fast.scratch())),
            p: vec![0.0; k],
        }
    }

    fn classify_checked(
        &self,
        patch: &PatchAppearance,
        s: &mut ClassifyScratch,
    ) -> PatchClassification {
        let k = self.labels.len();
        let floor = self.params.probability_floor;
        let mut lls: [Option<Vec<f64>>; 3] = [None, None, None];
        for mode in self.params.modes.modes() {
            let (Some(model), Some(scratch)) = (
                self.models[mode.index()].as_ref(),
                s.per_mode[mode.index()].as_mut(),
            ) else {
                continue;
            };
            debug_assert_eq!(model.fast.n_classes(), k);
            match mode {
                Mode::Geometry => {
                    if let Some(g) = patch.geometry {
                        model.fast.probabilities_rows(&g, scratch, &mut s.p);
                        lls[mode.index()] = Some(s.p.iter().map(|&p| p.max(floor).ln()).collect());
                    }
                }
                Mode::Color | Mode::Texture => {
                    if patch.pixels.is_empty() {
                        continue;
                    }
                    debug_assert_eq!(model.fast.dim(), mode.dim());
                    // Eq. 3-29 in log space: the mean of log p over pixels.
                    let mut sum_log = vec![0.0; k];
                    model.fast.sum_log_probabilities(
                        &patch.pixels,
                        mode.columns().start,
                        floor,
                        &mut sum_log,
                        scratch,
                    );
                    let inv_n = 1.0 / patch.pixels.len() as f64;
                    for v in &mut sum_log {
                        *v *= inv_n;
                    }
                    lls[mode.index()] = Some(sum_log);
                }
            }
        }
        PatchClassification::fuse(&self.labels, lls, self.params.modes)
    }
}

/// Scratch space of one classifying thread.
struct ClassifyScratch {
    per_mode: [Option<Scratch>; 3],
    p: Vec<f64>,
}
