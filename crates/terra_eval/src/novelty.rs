//! Experiment `novelty`: thesis 3.2.3-3.2.4, Table 3-2, Figs. 3-6 and 3-7.
//!
//! * Data: the six simulated beach data sets of [`crate::visual_data`]
//!   (same seeds as `visual-classifier`).
//! * Novel class: rock, and separately beach grass, is removed from the
//!   known classes (footnote 16). Data sets whose test frames hold no
//!   pure patch of the novel class are skipped for it (and listed).
//! * Known data (3.2.3.3): the pixels of pure patches of the remaining
//!   classes in the first [`NoveltyConfig::known_frames`] labelled frames.
//!   World data: every pixel of the first [`DataSetConfig::world_frames`]
//!   frames with range (one every [`DataSetConfig::world_frame_spacing`]),
//!   no labels. Both pools are thinned to at most
//!   [`NoveltyConfig::pool_rows`] evenly spaced rows (memory) before each
//!   detector draws its own seeded subsample (400 known, 2000 world).
//! * Detectors: the two-class known-vs-world RBF SVM (C = 1, γ = 1,
//!   c_W/c_A = 0.05), the one-class SVM (ν = 0.2, γ = 1) and the mixture of
//!   Gaussians per mode fused by naive Bayes (3.2.2.3), all from
//!   `terra_learn::visual` with their thesis parameters.
//! * Test: the pure patches of the later labelled frames; positives are the
//!   novel class's patches. Each detector's patch score sweeps a ROC (%True
//!   Novel vs %False Novel); a patch the detector cannot score (no geometry)
//!   is called novel at every threshold and counted.
//! * Table 3-2: at the point maximising %TN − %FN, and P(A) (area under the
//!   ROC), mean and standard deviation with 95 % CIs over the (data set,
//!   novel class) cases.
//! * Figs. 3-6, 3-7: ROC of each detector over all data sets pooled, rock
//!   novel and grass novel.
//! * A picture: one test frame with rock novel, patches tinted by each
//!   detector's own decision (majority vote, eq. 3-39), beside the truth.

use std::fmt::Write as _;

use ndarray::Array2;
use serde::Serialize;
use terra_core::TerrainClass;
use terra_core::appearance::{FULL_DIM, PatchAppearance};
use terra_learn::metrics::RocCurve;
use terra_learn::visual::{
    MixtureBaselineParams, NoveltyParams, NoveltyScore, NoveltyScorer, OneClassParams,
};

use crate::error::{EvalError, Result};
use crate::visual_data::{
    CLASSES, DataSet, DataSetConfig, DataSetSpec, FrameRecord, class_index, class_legend,
    pure_frame_patches, simulate_data_set, thesis_data_sets, tint_true_classes,
};
use terra_report::output::{OutputDir, pct, pct_opt};
use terra_report::plot::image_panels;
use terra_report::plot::{Axes, Series, line_chart};
use terra_report::progress::bar;
use terra_report::stats::MeanStd;
use terra_report::table::{Stat, ThesisTable, thesis_text};
use terra_report::tint::{UNKNOWN_RGB, tint_patches};

/// Experiment name (CLI and default output folder).
pub const NAME: &str = "novelty";

crate::experiment::experiment! {
    /// The experiment: Table 3-2, Figs. 3-6 and 3-7 (two-class SVM vs one-class SVM vs mixture of Gaussians novelty detection).
    Novelty(NoveltyConfig => NoveltyReport), "Table 3-2, Figs. 3-6, 3-7",
    |c, o| {
        o.apply_to_data_sets(&mut c.data, &mut c.first_seed);
    }
}

/// The detectors, in table order (as the thesis's Table 3-2).
pub const DETECTORS: [&str; 3] = [
    "one-class SVM",
    "MoG distribution modeling",
    "two-class SVM",
];

/// Tint of patches called novel in the pictures.
const NOVEL_RGB: [u8; 3] = [220, 40, 40];
/// Tint of patches called known.
const KNOWN_RGB: [u8; 3] = [40, 200, 220];

/// Settings of the novelty experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoveltyConfig {
    /// How data sets are made.
    pub data: DataSetConfig,
    /// Seed of the first data set.
    pub first_seed: u64,
    /// How many of the six data sets to use (1-6).
    pub data_sets: usize,
    /// Labelled frames that give the known data (thesis: 3).
    pub known_frames: usize,
    /// Classes removed from the known classes, one case each (thesis: rock, beach grass).
    pub novel_classes: Vec<TerrainClass>,
    /// Known and world pixel pools are thinned to at most this many evenly
    /// spaced rows before the detectors subsample.
    pub pool_rows: usize,
    /// Pixels voting per patch (`vote_pixels` of all three detectors;
    /// eq. 3-39 votes over every pixel).
    pub vote_pixels: usize,
    /// Seed of the detectors.
    pub detector_seed: u64,
    /// Also score the two-class detector with every pixel voting (eq. 3-39
    /// exactly), to show the `vote_pixels` subsample changes nothing beyond
    /// the confidence interval.
    pub full_vote_check: bool,
    /// Also train the two-class detector on a patch-balanced world sample
    /// (at most the same number of pixels from every world patch) instead of
    /// the thesis's pixel sample, in which near patches (thousands of
    /// pixels) outweigh far ones: a diagnostic of why it does or does not
    /// beat the baselines.
    pub balanced_world_check: bool,
    /// Draw progress bars on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for NoveltyConfig {
    fn default() -> Self {
        NoveltyConfig {
            data: DataSetConfig::default(),
            first_seed: 301,
            data_sets: 6,
            known_frames: 3,
            novel_classes: vec![TerrainClass::Rock, TerrainClass::BeachGrass],
            pool_rows: 40_000,
            vote_pixels: terra_learn::visual::DEFAULT_VOTE_PIXELS,
            detector_seed: 11,
            full_vote_check: true,
            balanced_world_check: true,
            show_progress: false,
        }
    }
}

impl NoveltyConfig {
    /// Seconds: two data sets of 1.2 m, 320x240 frames, two known frames.
    pub fn tiny() -> Self {
        NoveltyConfig {
            data: DataSetConfig::tiny(),
            data_sets: 2,
            known_frames: 2,
            pool_rows: 5_000,
            full_vote_check: false,
            balanced_world_check: false,
            ..Self::default()
        }
    }

    fn check(&self) -> Result<()> {
        if !(1..=6).contains(&self.data_sets) {
            return Err(EvalError::Config(format!(
                "data_sets must be 1-6, got {}",
                self.data_sets
            )));
        }
        if self.known_frames == 0 || self.pool_rows < 10 || self.vote_pixels == 0 {
            return Err(EvalError::Config(
                "known_frames and vote_pixels must be positive, pool_rows at least 10".into(),
            ));
        }
        if self.novel_classes.is_empty()
            || self.novel_classes.iter().any(|c| class_index(*c).is_none())
        {
            return Err(EvalError::Config(
                "novel_classes must name beach classes (sand, beach_grass, rock)".into(),
            ));
        }
        Ok(())
    }
}

/// One detector on one (data set, novel class) case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectorScore {
    /// Detector name.
    pub detector: String,
    /// %True Novel at the max-difference point (fraction).
    pub true_novel: Option<f64>,
    /// %False Novel there.
    pub false_novel: Option<f64>,
    /// Area under the ROC, P(A).
    pub auc: Option<f64>,
    /// %TN and %FN of the detector's own decision (majority vote,
    /// `p_novel > 0.5`).
    pub own_true_novel: Option<f64>,
    /// See `own_true_novel`.
    pub own_false_novel: Option<f64>,
    /// Test patches it could not score (called novel).
    pub unscored: usize,
    /// P(A) over the patches it could score only (a diagnostic of what the
    /// "unscored = novel" rule costs).
    pub auc_scored_only: Option<f64>,
    /// Why the detector was not trained, if it was not.
    pub error: Option<String>,
}

/// One (data set, novel class) case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoveltyCase {
    /// Data set name.
    pub data_set: String,
    /// The class removed from the known classes.
    pub novel_class: String,
    /// Known training rows in the pool (pixels of known pure patches).
    pub known_pool_pixels: usize,
    /// World rows in the pool.
    pub world_pool_pixels: usize,
    /// Test patches of the novel class.
    pub novel_patches: usize,
    /// Test patches of known classes.
    pub known_patches: usize,
    /// Per detector, in [`DETECTORS`] order.
    pub detectors: Vec<DetectorScore>,
    /// The two-class detector with every pixel voting
    /// ([`NoveltyConfig::full_vote_check`]).
    pub two_class_every_pixel: Option<DetectorScore>,
    /// The two-class detector trained on a patch-balanced world sample
    /// ([`NoveltyConfig::balanced_world_check`]).
    pub two_class_balanced_world: Option<DetectorScore>,
    /// Truth diagnostic over the labelled world frames: share of the pure
    /// patches' pixels that are of the novel class (what a pixel sample of
    /// the world holds) ...
    pub world_novel_pixel_share: Option<f64>,
    /// ... and share of the pure patches that are.
    pub world_novel_patch_share: Option<f64>,
}

/// One data set's frames and the cases run on it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSetEntry {
    /// The data set.
    pub spec: DataSetSpec,
    /// Its frames and patch counts.
    pub summary: crate::visual_data::DataSetSummary,
    /// Frames whose pure patches gave the known data.
    pub known_frames: Vec<usize>,
    /// Frames tested.
    pub test_frames: Vec<usize>,
    /// Pure test patches per class.
    pub test_patches_per_class: Vec<usize>,
}

/// Table 3-2 for one detector.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectorRow {
    /// Detector.
    pub detector: String,
    /// Which cases (`all`, or a novel class).
    pub cases: String,
    /// %TN at the max-difference point over cases.
    pub true_novel: MeanStd,
    /// %FN there.
    pub false_novel: MeanStd,
    /// P(A).
    pub auc: MeanStd,
}

/// A pooled ROC curve of Fig. 3-6 or 3-7.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledRoc {
    /// Novel class.
    pub novel_class: String,
    /// Detector.
    pub detector: String,
    /// P(A) of the pooled curve.
    pub auc: f64,
    /// `(%FN, %TN)` fractions, origin first (thinned to ~400 points).
    pub points: Vec<(f64, f64)>,
}

/// Thesis Table 3-2: per detector (one-class, MoG, two-class)
/// `[value, lower, upper]` fractions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThesisTable32 {
    /// Mean %True Novel.
    pub mean_tn: [[f64; 3]; 3],
    /// St. dev. of %True Novel.
    pub std_tn: [[f64; 3]; 3],
    /// Mean %False Novel.
    pub mean_fn: [[f64; 3]; 3],
    /// St. dev. of %False Novel.
    pub std_fn: [[f64; 3]; 3],
    /// Mean P(A).
    pub mean_auc: [[f64; 3]; 3],
    /// St. dev. of P(A).
    pub std_auc: [[f64; 3]; 3],
    /// Pooled rock-novel ROC (3.2.4 text): `[%TN, %FN, P(A)]` per detector.
    pub rock_pooled: [[f64; 3]; 3],
}

// Rows as printed (Table 3-2, then the pooled rock ROC of the 3.2.4 text);
// columns: one-class SVM, mixture of Gaussians, two-class SVM, each
// [value, lower, upper] (`rock_pooled`: [%TN, %FN, P(A)]).
#[rustfmt::skip]
const THESIS: ThesisTable32 = ThesisTable32 {
    mean_tn:     [[0.910, 0.831, 0.989], [0.851, 0.729, 0.974], [0.887, 0.800, 0.974]],
    std_tn:      [[0.110, 0.076, 0.202], [0.171, 0.118, 0.313], [0.122, 0.084, 0.223]],
    mean_fn:     [[0.351, 0.115, 0.587], [0.202, 0.098, 0.305], [0.152, 0.068, 0.236]],
    std_fn:      [[0.330, 0.227, 0.602], [0.145, 0.100, 0.264], [0.117, 0.080, 0.213]],
    mean_auc:    [[0.739, 0.559, 0.920], [0.836, 0.715, 0.957], [0.871, 0.775, 0.968]],
    std_auc:     [[0.253, 0.174, 0.461], [0.169, 0.116, 0.309], [0.135, 0.093, 0.247]],
    rock_pooled: [[0.56, 0.15, 0.783], [0.87, 0.22, 0.912], [0.95, 0.11, 0.966]],
};

/// Everything the experiment found (`novelty.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoveltyReport {
    /// Settings.
    pub config: NoveltyConfig,
    /// Class names in the order of every per-class list.
    pub classes: Vec<String>,
    /// Per data set.
    pub data_sets: Vec<DataSetEntry>,
    /// Per (data set, novel class).
    pub cases: Vec<NoveltyCase>,
    /// Data sets skipped for a novel class (no such patch in the test frames).
    pub skipped: Vec<String>,
    /// Table 3-2 over all cases, then per novel class.
    pub table: Vec<DetectorRow>,
    /// Figs. 3-6 and 3-7.
    pub pooled: Vec<PooledRoc>,
    /// The thesis's Table 3-2.
    pub thesis: ThesisTable32,
    /// Partial failures.
    pub warnings: Vec<String>,
}

/// 17-element rows of `patches` (those with geometry), thinned to at most
/// `max` evenly spaced rows.
fn pool(patches: &[&PatchAppearance], max: usize) -> Array2<f64> {
    let total: usize = patches
        .iter()
        .filter(|p| p.geometry.is_some())
        .map(|p| p.pixel_count())
        .sum();
    let stride = total.div_ceil(max.max(1)).max(1);
    let mut data = Vec::with_capacity((total / stride + 1) * FULL_DIM);
    let mut k = 0usize;
    for p in patches {
        if let Some(rows) = p.feature_rows() {
            for row in rows {
                if k.is_multiple_of(stride) {
                    data.extend_from_slice(&row);
                }
                k += 1;
            }
        }
    }
    let n = data.len() / FULL_DIM;
    // Invariant: `data` holds whole rows.
    Array2::from_shape_vec((n, FULL_DIM), data).unwrap_or_else(|_| Array2::zeros((0, FULL_DIM)))
}

/// 17-element rows with at most `ceil(max / patches)` evenly spaced pixels
/// from every patch with geometry (each patch weighs about the same).
fn pool_per_patch(patches: &[&PatchAppearance], max: usize) -> Array2<f64> {
    let n = patches.iter().filter(|p| p.geometry.is_some()).count();
    let per = max.div_ceil(n.max(1)).max(1);
    let mut data = Vec::new();
    for p in patches {
        if let Some(rows) = p.feature_rows() {
            let stride = p.pixel_count().div_ceil(per).max(1);
            for row in rows.step_by(stride) {
                data.extend_from_slice(&row);
            }
        }
    }
    let n = data.len() / FULL_DIM;
    // Invariant: `data` holds whole rows.
    Array2::from_shape_vec((n, FULL_DIM), data).unwrap_or_else(|_| Array2::zeros((0, FULL_DIM)))
}

/// Share of pure patches (and of their pixels) of class `c` in labelled frames.
fn class_shares(frames: &[&FrameRecord], c: usize) -> (Option<f64>, Option<f64>) {
    let (mut px, mut px_c, mut n, mut n_c) = (0usize, 0usize, 0usize, 0usize);
    for (p, k, _) in pure_frame_patches(frames) {
        px += p.pixel_count();
        n += 1;
        if k == c {
            px_c += p.pixel_count();
            n_c += 1;
        }
    }
    (
        (px > 0).then(|| px_c as f64 / px as f64),
        (n > 0).then(|| n_c as f64 / n as f64),
    )
}

/// Pure patches (with class index) of labelled frames, and where they came from.
type Scorers = Vec<std::result::Result<Box<dyn NoveltyScorer>, String>>;

fn train_detectors(config: &NoveltyConfig, known: &Array2<f64>, world: &Array2<f64>) -> Scorers {
    let seed = config.detector_seed;
    let one = OneClassParams {
        vote_pixels: config.vote_pixels,
        seed,
        ..OneClassParams::thesis()
    };
    let mog = MixtureBaselineParams {
        vote_pixels: config.vote_pixels,
        seed,
        ..MixtureBaselineParams::thesis()
    };
    let two = NoveltyParams {
        vote_pixels: config.vote_pixels,
        seed,
        ..NoveltyParams::thesis()
    };
    let (a, (b, c)) = rayon::join(
        || {
            one.fit(known.view())
                .map(|m| Box::new(m) as Box<dyn NoveltyScorer>)
                .map_err(|e| e.to_string())
        },
        || {
            rayon::join(
                || {
                    mog.fit(known.view())
                        .map(|m| Box::new(m) as Box<dyn NoveltyScorer>)
                        .map_err(|e| e.to_string())
                },
                || {
                    two.fit(known.view(), world.view())
                        .map(|m| Box::new(m) as Box<dyn NoveltyScorer>)
                        .map_err(|e| e.to_string())
                },
            )
        },
    );
    vec![a, b, c]
}

/// ROC scores: the detector's score, `f64::MAX` (novel at every threshold)
/// for unscored patches.
fn roc_scores(scores: &[Option<NoveltyScore>]) -> Vec<f64> {
    scores
        .iter()
        .map(|s| s.map_or(f64::MAX, |s| s.score.clamp(-1e300, 1e300)))
        .collect()
}

fn detector_score(name: &str, scores: &[Option<NoveltyScore>], is_novel: &[bool]) -> DetectorScore {
    let roc = RocCurve::from_scores(&roc_scores(scores), is_novel).ok();
    let best = roc.as_ref().map(RocCurve::best_operating_point);
    let n_novel = is_novel.iter().filter(|&&b| b).count();
    let n_known = is_novel.len() - n_novel;
    let called: Vec<bool> = scores
        .iter()
        .map(|s| s.is_none_or(|s| s.p_novel > 0.5))
        .collect();
    let tn = called
        .iter()
        .zip(is_novel)
        .filter(|(c, n)| **c && **n)
        .count();
    let fnv = called
        .iter()
        .zip(is_novel)
        .filter(|(c, n)| **c && !**n)
        .count();
    DetectorScore {
        detector: name.to_string(),
        true_novel: best.map(|b| b.true_positive_rate),
        false_novel: best.map(|b| b.false_positive_rate),
        auc: roc.as_ref().map(RocCurve::auc),
        own_true_novel: (n_novel > 0).then(|| tn as f64 / n_novel as f64),
        own_false_novel: (n_known > 0).then(|| fnv as f64 / n_known as f64),
        unscored: scores.iter().filter(|s| s.is_none()).count(),
        auc_scored_only: {
            let (sc, tr): (Vec<f64>, Vec<bool>) = scores
                .iter()
                .zip(is_novel)
                .filter_map(|(s, &n)| s.map(|s| (s.score.clamp(-1e300, 1e300), n)))
                .unzip();
            RocCurve::from_scores(&sc, &tr).ok().map(|r| r.auc())
        },
        error: None,
    }
}

/// The picture data: one test frame and each detector's decision per patch.
struct Picture {
    data_set: String,
    frame: FrameRecord,
    /// Per detector: per patch of the frame, `Some(novel?)` or `None` (unscored).
    decisions: Vec<Vec<Option<bool>>>,
}

/// Pooled scores per (novel class, detector): scores and truth.
type Pool = Vec<Vec<(Vec<f64>, Vec<bool>)>>;

#[allow(clippy::too_many_arguments)]
fn run_case(
    config: &NoveltyConfig,
    data: &DataSet,
    novel_i: usize,
    novel: TerrainClass,
    known_frames: &[&FrameRecord],
    test_frames: &[&FrameRecord],
    world: &Array2<f64>,
    world_balanced: Option<&Array2<f64>>,
    pooled: &mut Pool,
    warnings: &mut Vec<String>,
    picture: &mut Option<Picture>,
) -> Option<NoveltyCase> {
    let nc = class_index(novel)?;
    let name = &data.spec.name;
    let known_patches: Vec<&PatchAppearance> = pure_frame_patches(known_frames)
        .into_iter()
        .filter(|(_, c, _)| *c != nc)
        .map(|(p, _, _)| p)
        .collect();
    let known = pool(&known_patches, config.pool_rows);
    let tests = pure_frame_patches(test_frames);
    let test_patches: Vec<PatchAppearance> = tests.iter().map(|(p, _, _)| (*p).clone()).collect();
    let is_novel: Vec<bool> = tests.iter().map(|(_, c, _)| *c == nc).collect();
    let n_novel = is_novel.iter().filter(|&&b| b).count();
    let scorers = train_detectors(config, &known, world);
    let mut detectors = Vec::new();
    let mut frame_decisions = Vec::new();
    for (d, (scorer, dname)) in scorers.iter().zip(DETECTORS).enumerate() {
        let scored = scorer
            .as_ref()
            .map_err(Clone::clone)
            .and_then(|s| s.patch_novelties(&test_patches).map_err(|e| e.to_string()));
        match scored {
            Ok(scores) => {
                let s = detector_score(dname, &scores, &is_novel);
                pooled[novel_i][d].0.extend(roc_scores(&scores));
                pooled[novel_i][d].1.extend(is_novel.iter().copied());
                detectors.push(s);
                frame_decisions.push(Some(scores));
            }
            Err(e) => {
                warnings.push(format!("{name}, {} novel: {dname}: {e}", novel.name()));
                detectors.push(DetectorScore {
                    detector: dname.to_string(),
                    true_novel: None,
                    false_novel: None,
                    auc: None,
                    own_true_novel: None,
                    own_false_novel: None,
                    unscored: test_patches.len(),
                    auc_scored_only: None,
                    error: Some(e),
                });
                frame_decisions.push(None);
            }
        }
    }
    let two_class_every_pixel = config.full_vote_check.then(|| {
        let name = "two-class SVM, every pixel votes";
        let params = NoveltyParams {
            vote_pixels: usize::MAX,
            seed: config.detector_seed,
            ..NoveltyParams::thesis()
        };
        match params
            .fit(known.view(), world.view())
            .and_then(|m| m.patch_novelties(&test_patches))
        {
            Ok(scores) => detector_score(name, &scores, &is_novel),
            Err(e) => DetectorScore {
                detector: name.to_string(),
                true_novel: None,
                false_novel: None,
                auc: None,
                own_true_novel: None,
                own_false_novel: None,
                unscored: test_patches.len(),
                auc_scored_only: None,
                error: Some(e.to_string()),
            },
        }
    });
    let two_class_balanced_world = world_balanced.map(|wb| {
        let name = "two-class SVM, patch-balanced world";
        let params = NoveltyParams {
            vote_pixels: config.vote_pixels,
            seed: config.detector_seed,
            ..NoveltyParams::thesis()
        };
        match params
            .fit(known.view(), wb.view())
            .and_then(|m| m.patch_novelties(&test_patches))
        {
            Ok(scores) => detector_score(name, &scores, &is_novel),
            Err(e) => DetectorScore {
                detector: name.to_string(),
                true_novel: None,
                false_novel: None,
                auc: None,
                own_true_novel: None,
                own_false_novel: None,
                unscored: test_patches.len(),
                auc_scored_only: None,
                error: Some(e.to_string()),
            },
        }
    });
    let labelled_world: Vec<&FrameRecord> = data.world().filter(|f| f.is_labelled()).collect();
    let (world_novel_pixel_share, world_novel_patch_share) = class_shares(&labelled_world, nc);
    // The picture: the first data set with rock novel, middle test frame;
    // every patch of the frame (pure or not) is scored for it.
    if picture.is_none() && novel == TerrainClass::Rock && !test_frames.is_empty() {
        let frame = test_frames[test_frames.len() / 2];
        let decisions = scorers
            .iter()
            .map(|s| match s {
                Ok(s) => s
                    .patch_novelties(&frame.sensor.patches)
                    .map(|v| v.iter().map(|x| x.map(|x| x.p_novel > 0.5)).collect())
                    .unwrap_or_else(|_| vec![None; frame.sensor.patches.len()]),
                Err(_) => vec![None; frame.sensor.patches.len()],
            })
            .collect();
        *picture = Some(Picture {
            data_set: name.clone(),
            frame: frame.clone(),
            decisions,
        });
    }
    Some(NoveltyCase {
        data_set: name.clone(),
        novel_class: novel.name().to_string(),
        known_pool_pixels: known.nrows(),
        world_pool_pixels: world.nrows(),
        novel_patches: n_novel,
        known_patches: is_novel.len() - n_novel,
        detectors,
        two_class_every_pixel,
        two_class_balanced_world,
        world_novel_pixel_share,
        world_novel_patch_share,
    })
}

fn rows_for(cases: &[&NoveltyCase], label: &str) -> Vec<DetectorRow> {
    DETECTORS
        .iter()
        .enumerate()
        .map(|(d, name)| {
            let get = |f: fn(&DetectorScore) -> Option<f64>| -> Vec<f64> {
                cases
                    .iter()
                    .filter_map(|c| c.detectors.get(d).and_then(f))
                    .collect()
            };
            DetectorRow {
                detector: name.to_string(),
                cases: label.to_string(),
                true_novel: MeanStd::of(&get(|s| s.true_novel)),
                false_novel: MeanStd::of(&get(|s| s.false_novel)),
                auc: MeanStd::of(&get(|s| s.auc)),
            }
        })
        .collect()
}

/// Run the experiment; write `novelty.json`, `novelty.md` and the figures into `out`.
///
/// # Errors
/// Bad configuration, simulation errors, no case scored, I/O errors.
pub fn run(config: &NoveltyConfig, out: &mut OutputDir) -> Result<NoveltyReport> {
    config.check()?;
    let specs: Vec<DataSetSpec> = thesis_data_sets(config.first_seed)
        .into_iter()
        .take(config.data_sets)
        .collect();
    let progress = bar(
        specs.len() as u64,
        "novelty data sets",
        config.show_progress,
    );
    let mut warnings = Vec::new();
    let mut cases = Vec::new();
    let mut skipped = Vec::new();
    let mut entries = Vec::new();
    let mut picture = None;
    let mut pooled: Pool =
        vec![vec![(Vec::new(), Vec::new()); DETECTORS.len()]; config.novel_classes.len()];
    for spec in &specs {
        let data = simulate_data_set(spec, &config.data, NAME, config.show_progress)?;
        warnings.extend(data.warnings.iter().cloned());
        let labelled: Vec<&FrameRecord> = data.labelled().collect();
        let n_known = config.known_frames.min(labelled.len().saturating_sub(1));
        let (known_frames, test_frames) = labelled.split_at(n_known);
        let world_patches: Vec<&PatchAppearance> =
            data.world().flat_map(|f| f.sensor.patches.iter()).collect();
        let world = pool(&world_patches, config.pool_rows);
        let world_balanced = config
            .balanced_world_check
            .then(|| pool_per_patch(&world_patches, config.pool_rows));
        let mut test_per_class = vec![0; CLASSES.len()];
        for (_, c, _) in pure_frame_patches(test_frames) {
            test_per_class[c] += 1;
        }
        for (ni, &novel) in config.novel_classes.iter().enumerate() {
            let Some(nc) = class_index(novel) else {
                continue;
            };
            if test_per_class[nc] == 0 {
                skipped.push(format!(
                    "{}: no pure {} patch in the test frames ({} novel not tested)",
                    spec.name,
                    novel.name(),
                    novel.name()
                ));
                continue;
            }
            if let Some(case) = run_case(
                config,
                &data,
                ni,
                novel,
                known_frames,
                test_frames,
                &world,
                world_balanced.as_ref(),
                &mut pooled,
                &mut warnings,
                &mut picture,
            ) {
                cases.push(case);
            }
        }
        entries.push(DataSetEntry {
            spec: spec.clone(),
            summary: data.summary.clone(),
            known_frames: known_frames.iter().map(|f| f.sensor.index).collect(),
            test_frames: test_frames.iter().map(|f| f.sensor.index).collect(),
            test_patches_per_class: test_per_class,
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    if cases.is_empty() {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: "no data set has test patches of a novel class; drive longer traverses (--distance-m)".into(),
        });
    }
    let all: Vec<&NoveltyCase> = cases.iter().collect();
    let mut table = rows_for(&all, "all");
    if config.full_vote_check {
        let get = |f: fn(&DetectorScore) -> Option<f64>| -> Vec<f64> {
            cases
                .iter()
                .filter_map(|c| c.two_class_every_pixel.as_ref().and_then(f))
                .collect()
        };
        table.push(DetectorRow {
            detector: "two-class SVM, every pixel votes".into(),
            cases: "all (every pixel votes)".into(),
            true_novel: MeanStd::of(&get(|s| s.true_novel)),
            false_novel: MeanStd::of(&get(|s| s.false_novel)),
            auc: MeanStd::of(&get(|s| s.auc)),
        });
    }
    if config.balanced_world_check {
        for novel in std::iter::once(None).chain(config.novel_classes.iter().map(Some)) {
            let these: Vec<&DetectorScore> = cases
                .iter()
                .filter(|c| novel.is_none_or(|n| c.novel_class == n.name()))
                .filter_map(|c| c.two_class_balanced_world.as_ref())
                .collect();
            let get = |f: fn(&DetectorScore) -> Option<f64>| -> Vec<f64> {
                these.iter().filter_map(|s| f(s)).collect()
            };
            table.push(DetectorRow {
                detector: "two-class SVM, patch-balanced world".into(),
                cases: format!(
                    "{} (patch-balanced world)",
                    novel.map_or("all", |n| n.name())
                ),
                true_novel: MeanStd::of(&get(|s| s.true_novel)),
                false_novel: MeanStd::of(&get(|s| s.false_novel)),
                auc: MeanStd::of(&get(|s| s.auc)),
            });
        }
    }
    for novel in &config.novel_classes {
        let these: Vec<&NoveltyCase> = cases
            .iter()
            .filter(|c| c.novel_class == novel.name())
            .collect();
        table.extend(rows_for(&these, novel.name()));
    }
    let mut pooled_rocs = Vec::new();
    for (ni, novel) in config.novel_classes.iter().enumerate() {
        for (d, name) in DETECTORS.iter().enumerate() {
            let (scores, truth) = &pooled[ni][d];
            if let Ok(roc) = RocCurve::from_scores(scores, truth) {
                let points = roc.thinned(400);
                pooled_rocs.push(PooledRoc {
                    novel_class: novel.name().to_string(),
                    detector: name.to_string(),
                    auc: roc.auc(),
                    points,
                });
            }
        }
    }
    for (novel, fig) in [
        (TerrainClass::Rock, "fig3-6_novelty_roc_rock.png"),
        (TerrainClass::BeachGrass, "fig3-7_novelty_roc_grass.png"),
    ] {
        let curves: Vec<&PooledRoc> = pooled_rocs
            .iter()
            .filter(|r| r.novel_class == novel.name())
            .collect();
        if !curves.is_empty() {
            draw_roc(&out.file(fig), novel, &curves)?;
        }
    }
    if let Some(p) = &picture {
        draw_picture(out, p)?;
    }
    let report = NoveltyReport {
        config: config.clone(),
        classes: CLASSES.iter().map(|c| c.name().to_string()).collect(),
        data_sets: entries,
        cases,
        skipped,
        table,
        pooled: pooled_rocs,
        thesis: THESIS,
        warnings,
    };
    out.write_json("novelty.json", &report)?;
    out.write_text("novelty.md", &markdown(&report))?;
    Ok(report)
}

fn draw_roc(path: &std::path::Path, novel: TerrainClass, curves: &[&PooledRoc]) -> Result<()> {
    let fig = if novel == TerrainClass::Rock {
        "3-6"
    } else {
        "3-7"
    };
    let series: Vec<Series> = curves
        .iter()
        .map(|r| Series {
            name: format!("{} (P(A) {:.1} %)", r.detector, 100.0 * r.auc),
            color: DETECTORS
                .iter()
                .position(|d| *d == r.detector)
                .map_or(5, |i| i + 3),
            points: terra_report::plot::percent(&r.points),
            is_secondary: false,
        })
        .collect();
    Ok(line_chart(
        path,
        &Axes {
            title: format!(
                "Fig. {fig}: novelty detection ROC, {} novel, all data sets",
                novel.name()
            ),
            x_desc: "% false novel (known terrain called novel)".into(),
            y_desc: "% true novel".into(),
            x: (0.0, 100.0),
            y: (0.0, 100.0),
        },
        &series,
        true,
    )?)
}

fn draw_picture(out: &mut OutputDir, p: &Picture) -> Result<()> {
    let f = &p.frame;
    let Some(tc) = &f.true_class else {
        return Ok(());
    };
    let mut panels = vec![(
        "true class per pixel (simulator)".to_string(),
        tint_true_classes(&f.left_rgb, tc),
    )];
    for (d, name) in DETECTORS.iter().enumerate() {
        let paint: Vec<(&[u32], [u8; 3])> = f
            .sensor
            .pixel_indices
            .iter()
            .zip(&p.decisions[d])
            .map(|(px, dec)| {
                let c = match dec {
                    Some(true) => NOVEL_RGB,
                    Some(false) => KNOWN_RGB,
                    None => UNKNOWN_RGB,
                };
                (px.as_slice(), c)
            })
            .collect();
        panels.push((name.to_string(), tint_patches(&f.left_rgb, &paint)));
    }
    let mut legend = class_legend("cannot be scored (no geometry)");
    legend.push(("called novel".into(), NOVEL_RGB));
    legend.push(("called known".into(), KNOWN_RGB));
    Ok(image_panels(
        &out.file("novelty_frame.png"),
        &format!(
            "Data set {}, test frame {}, rock novel (known: sand, beach grass): each detector's majority vote per patch",
            p.data_set, f.sensor.index
        ),
        &panels,
        &legend,
    )?)
}

/// The markdown report: Table 3-2 beside the thesis's.
pub fn markdown(r: &NoveltyReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Novel terrain detection (thesis 3.2.4, Table 3-2)\n");
    let _ = writeln!(
        s,
        "{} simulated beach data sets of {} m; known data from the first {} labelled frames, world data from the first {} frames with range (every {}th); rock and, separately, beach grass removed from the known classes; {} cases (data set × novel class). Detectors with the thesis's parameters, {} pixels voting per patch. %True Novel and %False Novel at the point maximising their difference, P(A) = area under the ROC; mean [95 % CI] over cases (thesis: over its data sets, rock and grass novel).\n",
        r.data_sets.len(),
        r.config.data.distance_m,
        r.config.known_frames,
        r.config.data.world_frames,
        r.config.data.world_frame_spacing,
        r.cases.len(),
        r.config.vote_pixels
    );
    let _ = writeln!(
        s,
        "Simulated appearance: `cameras.appearance.color_overlap` = {} (see visual-classifier). A test patch a detector cannot score (no geometry: 1-2 range points) is called novel at every threshold.\n",
        r.config.data.color_overlap
    );
    let all: Vec<&DetectorRow> = r.table.iter().filter(|t| t.cases == "all").collect();
    let every_pixel = r.table.iter().find(|t| t.cases.contains("every pixel"));
    type Pick = fn(&DetectorRow) -> &MeanStd;
    let rows: [(&str, [[f64; 3]; 3], Pick, Stat); 6] = [
        (
            "Mean % True Novel",
            r.thesis.mean_tn,
            |d| &d.true_novel,
            Stat::Mean,
        ),
        (
            "St. Dev. of % True Novel",
            r.thesis.std_tn,
            |d| &d.true_novel,
            Stat::Std,
        ),
        (
            "Mean % False Novel",
            r.thesis.mean_fn,
            |d| &d.false_novel,
            Stat::Mean,
        ),
        (
            "St. Dev. of % False Novel",
            r.thesis.std_fn,
            |d| &d.false_novel,
            Stat::Std,
        ),
        ("Mean P(A)", r.thesis.mean_auc, |d| &d.auc, Stat::Mean),
        ("St. Dev. P(A)", r.thesis.std_auc, |d| &d.auc, Stat::Std),
    ];
    let mut table = ThesisTable::new(&[
        "",
        "One-Class SVM, thesis",
        "ours",
        "MoG, thesis",
        "ours",
        "Two-Class SVM, thesis",
        "ours",
    ]);
    for (label, thesis, pick, stat) in rows {
        let mut cells = vec![label.to_string()];
        for (d, t) in thesis.iter().enumerate() {
            cells.push(thesis_text(*t, 100.0));
            cells.push(
                all.get(d)
                    .map_or("—".into(), |row| stat.text(pick(row), 100.0)),
            );
        }
        table.row(cells);
    }
    s.push_str(&table.markdown());
    if let Some(e) = every_pixel {
        let _ = writeln!(
            s,
            "\nTwo-class SVM with every pixel voting (eq. 3-39 exactly; above: {} pixels per patch): %True Novel {}, %False Novel {}, P(A) {}.",
            r.config.vote_pixels,
            e.true_novel.mean_text(100.0),
            e.false_novel.mean_text(100.0),
            e.auc.mean_text(100.0)
        );
    }
    for b in r
        .table
        .iter()
        .filter(|t| t.cases.contains("patch-balanced"))
    {
        let _ = writeln!(
            s,
            "\nDiagnostic — two-class SVM trained on a patch-balanced world sample, {}: %True Novel {}, %False Novel {}, P(A) {}.",
            b.cases,
            b.true_novel.mean_text(100.0),
            b.false_novel.mean_text(100.0),
            b.auc.mean_text(100.0)
        );
    }
    let own: Vec<String> = DETECTORS
        .iter()
        .enumerate()
        .map(|(d, name)| {
            let get = |f: fn(&DetectorScore) -> Option<f64>| -> Vec<f64> {
                r.cases
                    .iter()
                    .filter_map(|c| c.detectors.get(d).and_then(f))
                    .collect()
            };
            format!(
                "{name} %TN {}, %FN {}",
                MeanStd::of(&get(|x| x.own_true_novel)).mean_text(100.0),
                MeanStd::of(&get(|x| x.own_false_novel)).mean_text(100.0)
            )
        })
        .collect();
    let scored_only: Vec<String> = DETECTORS
        .iter()
        .enumerate()
        .map(|(d, name)| {
            let v: Vec<f64> = r
                .cases
                .iter()
                .filter_map(|c| c.detectors.get(d).and_then(|x| x.auc_scored_only))
                .collect();
            format!("{name} {}", MeanStd::of(&v).mean_text(100.0))
        })
        .collect();
    let _ = writeln!(
        s,
        "\nP(A) over the patches each detector could score (unscored ones left out instead of called novel): {}.",
        scored_only.join("; ")
    );
    let _ = writeln!(
        s,
        "\nAt each detector's own threshold (majority vote of eq. 3-39 at the SVM's zero, MoG at its 5 % training quantile) instead of the best ROC point: {}.",
        own.join("; ")
    );
    let _ = writeln!(s, "\n## By novel class (mean [95 % CI])\n");
    let _ = writeln!(
        s,
        "| novel class | detector | cases | % True Novel | % False Novel | P(A) |\n|---|---|---|---|---|---|"
    );
    for t in r
        .table
        .iter()
        .filter(|t| t.cases != "all" && !t.cases.contains('('))
    {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            t.cases,
            t.detector,
            t.auc.n,
            t.true_novel.mean_text(100.0),
            t.false_novel.mean_text(100.0),
            t.auc.mean_text(100.0)
        );
    }
    let _ = writeln!(s, "\n## Pooled ROC (Figs. 3-6, 3-7)\n");
    let _ = writeln!(
        s,
        "| novel class | detector | P(A), ours | thesis (rock novel): %TN / %FN at best point, P(A) |\n|---|---|---|---|"
    );
    for p in &r.pooled {
        let thesis = if p.novel_class == TerrainClass::Rock.name() {
            DETECTORS
                .iter()
                .position(|d| *d == p.detector)
                .map_or("—".into(), |d| {
                    let t = r.thesis.rock_pooled[d];
                    format!("{} / {}, {}", pct(t[0]), pct(t[1]), pct(t[2]))
                })
        } else {
            "similar to rock (3.2.4)".into()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            p.novel_class,
            p.detector,
            pct(p.auc),
            thesis
        );
    }
    let _ = writeln!(s, "\n## Per case (ours)\n");
    let _ = writeln!(
        s,
        "| data set | novel | test patches novel / known | known pool px | novel share of world px / patches (labelled world frames) | {} |\n|---|---|---|---|---|---|---|---|",
        DETECTORS
            .iter()
            .map(|d| format!("{d}: %TN / %FN, P(A) [unscored]"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    for c in &r.cases {
        let cells: Vec<String> = c
            .detectors
            .iter()
            .map(|d| match (d.true_novel, d.false_novel, d.auc) {
                (Some(t), Some(f), Some(a)) => {
                    format!("{} / {}, {} [{}]", pct(t), pct(f), pct(a), d.unscored)
                }
                _ => d.error.clone().unwrap_or_else(|| "—".into()),
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} / {} | {} | {} / {} | {} |",
            c.data_set,
            c.novel_class,
            c.novel_patches,
            c.known_patches,
            c.known_pool_pixels,
            pct_opt(c.world_novel_pixel_share),
            pct_opt(c.world_novel_patch_share),
            cells.join(" | ")
        );
    }
    if !r.skipped.is_empty() {
        let _ = writeln!(s, "\nSkipped: {}.", r.skipped.join("; "));
    }
    let _ = writeln!(
        s,
        "\nFigures: `fig3-6_novelty_roc_rock.png`, `fig3-7_novelty_roc_grass.png` (all data sets pooled), `novelty_frame.png` (one test frame, each detector's vote per patch). Data: `novelty.json`."
    );
    s.push_str(&terra_report::table::warnings_section(
        &r.warnings,
        30,
        "novelty.json",
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_config_is_an_error() {
        let mut c = NoveltyConfig::tiny();
        c.novel_classes = vec![TerrainClass::Bedrock];
        assert!(c.check().is_err());
        let mut c = NoveltyConfig::tiny();
        c.vote_pixels = 0;
        assert!(c.check().is_err());
    }

    #[test]
    fn unscored_patches_are_novel_at_every_threshold() {
        let scores = vec![
            Some(NoveltyScore {
                p_novel: 0.0,
                score: -1.0,
                pixels_used: 4,
            }),
            None,
            Some(NoveltyScore {
                p_novel: 1.0,
                score: 2.0,
                pixels_used: 4,
            }),
        ];
        let s = detector_score("x", &scores, &[false, true, true]);
        assert_eq!(s.unscored, 1);
        assert_eq!(s.auc, Some(1.0));
        assert_eq!(s.own_true_novel, Some(1.0));
        assert_eq!(s.own_false_novel, Some(0.0));
    }

    #[test]
    fn pool_thins_evenly() {
        let p = PatchAppearance {
            patch: terra_core::grid::PatchIndex {
                forward: 0,
                right: 0,
            },
            time: terra_core::Timestamp::ZERO,
            pixels: vec![[0.5; 13]; 100],
            geometry: Some([0.0; 4]),
            mean_range_m: 2.0,
        };
        let no_geometry = PatchAppearance {
            geometry: None,
            ..p.clone()
        };
        assert_eq!(pool(&[&p, &no_geometry], 10).nrows(), 10);
        assert_eq!(pool(&[&p], 1000).nrows(), 100);
        // Patch-balanced: a 100-pixel and a 4-pixel patch give 5 and 4 rows.
        let small = PatchAppearance {
            pixels: vec![[0.1; 13]; 4],
            ..p.clone()
        };
        assert_eq!(pool_per_patch(&[&p, &small], 10).nrows(), 5 + 4);
    }
}
