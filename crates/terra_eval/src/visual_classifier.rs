//! Experiment `visual-classifier`: thesis 3.1.3-3.1.4, Table 3-1, Fig. 3-5.
//!
//! * Data: the six simulated beach data sets of [`crate::visual_data`]
//!   (10 m, two or three terrains, overcast to low sun), every 20th stereo
//!   frame labelled by the simulator's true class image.
//! * Training (3.1.3.3): the first [`VisualClassifierConfig::train_frames`]
//!   labelled frames of a data set; every pure patch of a beach class gives
//!   its pixels (color, texture) and its geometry vector; at most 400 rows
//!   per class per mode (`VisualClassifierParams::thesis`). A separate
//!   classifier per data set, as in the thesis.
//! * Test: the pure patches of the remaining labelled frames (mixed patches,
//!   majority below 75 %, are not scored and are counted).
//! * Classifier: one linear C-SVC with probabilities per mode, per-patch
//!   geometric means, naive-Bayes fusion (3.1.2.2), with the thesis's C = 10
//!   and with C re-tuned by leave-one-training-frame-out cross-validation
//!   over [`VisualClassifierConfig::c_grid`]; single-mode rows fuse only
//!   that mode (`PatchClassification::restricted_to`).
//! * Table 3-1: with no patch left unclassified, per data set
//!   %TP = correctly labelled / scored patches and %FP = wrongly labelled /
//!   scored patches (the thesis's two rows sum to 100 %, so this is how it
//!   pooled them), and %TP/(%TP + %FP); mean and standard deviation over
//!   data sets with 95 % confidence intervals. Per-class one-vs-rest rates
//!   are reported beside it.
//! * Fig. 3-5: per-class ROC of a representative data set (the one with the
//!   median fused %TP), sweeping the "unclassified" threshold on the fused
//!   posterior of the most likely class.
//! * A picture: one test frame of that data set, patches tinted by the
//!   predicted class beside the true class image.

use std::fmt::Write as _;

use serde::Serialize;
use terra_core::appearance::PatchAppearance;
use terra_learn::metrics::{ConfusionMatrix, RocCurve};
use terra_learn::visual::{
    MIN_ROWS_PER_CLASS, ModeSet, PatchClassification, VisualClassifier, VisualClassifierParams,
};

use crate::error::{EvalError, Result};
use crate::visual_data::{
    CLASSES, DataSet, DataSetConfig, DataSetSpec, DataSetSummary, FrameRecord, class_legend,
    pure_frame_patches, simulate_data_set, split_train_test, thesis_data_sets, tint_true_classes,
};
use terra_report::output::{OutputDir, pct, pct_opt};
use terra_report::plot::image_panels;
use terra_report::plot::{RocSeries, draw_class_roc};
use terra_report::progress::bar;
use terra_report::stats::MeanStd;
use terra_report::table::{RATE_ROWS, RateColumn, ThesisRates, ThesisTable};
use terra_report::tint::{UNKNOWN_RGB, class_rgb, tint_patches};

/// Experiment name (CLI and default output folder).
pub const NAME: &str = "visual-classifier";

crate::experiment::experiment! {
    /// The experiment: Table 3-1 and Fig. 3-5 (visual terrain classifier on six simulated beach data sets).
    VisualClassifierExperiment(VisualClassifierConfig => VisualClassifierReport), "Table 3-1, Fig. 3-5",
    |c, o| {
        o.apply_to_data_sets(&mut c.data, &mut c.first_seed);
    }
}

/// The mode sets of the table: fused, then each mode alone.
const MODE_SETS: [(&str, ModeSet); 4] = [
    ("color + texture + geometry", ModeSet::ALL),
    ("color only", ModeSet::COLOR_ONLY),
    ("texture only", ModeSet::TEXTURE_ONLY),
    ("geometry only", ModeSet::GEOMETRY_ONLY),
];

/// Settings of the visual-classifier experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VisualClassifierConfig {
    /// How data sets are made.
    pub data: DataSetConfig,
    /// Seed of the first data set.
    pub first_seed: u64,
    /// How many of the six data sets to use (1-6).
    pub data_sets: usize,
    /// Labelled frames that train (thesis: "the first two or three").
    pub train_frames: usize,
    /// The thesis's linear-SVM cost.
    pub thesis_c: f64,
    /// Costs tried by cross-validation.
    pub c_grid: Vec<f64>,
    /// Seed of the classifiers' subsampling and probability CV.
    pub classifier_seed: u64,
    /// Draw progress bars on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for VisualClassifierConfig {
    fn default() -> Self {
        VisualClassifierConfig {
            data: DataSetConfig::default(),
            first_seed: 301,
            data_sets: 6,
            train_frames: 3,
            thesis_c: 10.0,
            c_grid: vec![0.01, 0.1, 1.0, 10.0, 100.0],
            classifier_seed: 7,
            show_progress: false,
        }
    }
}

impl VisualClassifierConfig {
    /// Seconds: two data sets of 1.2 m with 320x240 frames, two training frames.
    pub fn tiny() -> Self {
        VisualClassifierConfig {
            data: DataSetConfig::tiny(),
            data_sets: 2,
            train_frames: 2,
            c_grid: vec![1.0, 10.0],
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
        if self.train_frames == 0 {
            return Err(EvalError::Config("train_frames must be at least 1".into()));
        }
        if !(self.thesis_c > 0.0 && self.thesis_c.is_finite())
            || self.c_grid.iter().any(|c| !(*c > 0.0 && c.is_finite()))
        {
            return Err(EvalError::Config(
                "the SVM costs (thesis_c, c_grid) must be positive".into(),
            ));
        }
        Ok(())
    }
}

/// One class's one-vs-rest rates at the ROC end point (nothing unclassified).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassScore {
    /// Class name.
    pub class: String,
    /// Test patches of this class.
    pub patches: usize,
    /// Share of them labelled this class.
    pub true_positive_rate: Option<f64>,
    /// Share of the other classes' patches labelled this class.
    pub false_positive_rate: Option<f64>,
    /// Area under this class's ROC (the part that exists).
    pub auc: Option<f64>,
}

/// Scores of one mode set on one data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeScore {
    /// Which modes were fused.
    pub modes: String,
    /// Pure test patches.
    pub scored_patches: usize,
    /// Of them, patches the modes had no data for (e.g. geometry only and
    /// fewer than 3 range points): never labelled.
    pub unusable_patches: usize,
    /// Correctly labelled / scored patches (%TP of Table 3-1).
    pub true_positive: f64,
    /// Wrongly labelled / scored patches (%FP of Table 3-1).
    pub false_positive: f64,
    /// `%TP / (%TP + %FP)`.
    pub tp_over_tp_plus_fp: Option<f64>,
    /// Per class, one-vs-rest.
    pub per_class: Vec<ClassScore>,
    /// Counts `[true class][predicted class]`, last column = not labelled.
    pub confusion: Vec<Vec<usize>>,
}

/// One data set's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSetResult {
    /// The data set.
    pub spec: DataSetSpec,
    /// Its frames and patch counts.
    pub summary: DataSetSummary,
    /// Frames that trained.
    pub train_frames: Vec<usize>,
    /// Frames that tested.
    pub test_frames: Vec<usize>,
    /// Pure training patches per class.
    pub training_patches_per_class: Vec<usize>,
    /// Pure test patches per class.
    pub test_patches_per_class: Vec<usize>,
    /// Classes the classifier knows.
    pub classes_trained: Vec<String>,
    /// Mean held-out patch accuracy per `c_grid` entry (`None`: not run).
    pub cv_accuracy: Vec<Option<f64>>,
    /// The cost chosen by cross-validation.
    pub tuned_c: Option<f64>,
    /// Scores with the thesis's C, per mode set.
    pub thesis_c: Vec<ModeScore>,
    /// Scores with the tuned C, per mode set.
    pub tuned: Vec<ModeScore>,
}

/// One row group of Table 3-1 (one mode set and C).
pub type TableColumn = RateColumn;

/// The thesis's Table 3-1: `[value, lower, upper]` fractions.
pub type ThesisTable31 = ThesisRates;

const THESIS: ThesisTable31 = ThesisTable31 {
    mean_tp: [0.951, 0.931, 0.971],
    std_tp: [0.019, 0.012, 0.047],
    mean_fp: [0.049, 0.029, 0.069],
    std_fp: [0.019, 0.012, 0.047],
    mean_ratio: [0.95, 0.93, 0.97],
    std_ratio: [0.02, 0.01, 0.05],
};

/// Everything the experiment found (`visual-classifier.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VisualClassifierReport {
    /// Settings.
    pub config: VisualClassifierConfig,
    /// Class names in the order of every per-class list.
    pub classes: Vec<String>,
    /// Per data set.
    pub data_sets: Vec<DataSetResult>,
    /// Table 3-1 columns: thesis C per mode set, then the tuned C fused.
    pub table: Vec<TableColumn>,
    /// The data set of Fig. 3-5 and the picture.
    pub representative: Option<String>,
    /// Fig. 3-5 curves.
    pub roc: Vec<RocSeries>,
    /// The thesis's Table 3-1.
    pub thesis: ThesisTable31,
    /// Partial failures.
    pub warnings: Vec<String>,
}

/// Pure patches of labelled frames with their class index.
fn pure_patches<'a>(
    frames: &[&'a FrameRecord],
) -> (Vec<&'a PatchAppearance>, Vec<usize>, Vec<(usize, usize)>) {
    let mut out = (Vec::new(), Vec::new(), Vec::new());
    for (p, c, origin) in pure_frame_patches(frames) {
        out.0.push(p);
        out.1.push(c);
        out.2.push(origin);
    }
    out
}

fn per_class_counts(classes: &[usize]) -> Vec<usize> {
    let mut n = vec![0; CLASSES.len()];
    for &c in classes {
        n[c] += 1;
    }
    n
}

/// Train on pure patches, dropping classes too thin to train (fewer than
/// `MIN_ROWS_PER_CLASS` patches with geometry) with a warning.
fn fit(
    params: &VisualClassifierParams,
    patches: &[&PatchAppearance],
    classes: &[usize],
    what: &str,
    warnings: &mut Vec<String>,
) -> Option<VisualClassifier> {
    let mut usable = [false; CLASSES.len()];
    for (c, ok) in usable.iter_mut().enumerate() {
        let with_geometry = patches
            .iter()
            .zip(classes)
            .filter(|(p, k)| **k == c && p.geometry.is_some())
            .count();
        *ok = with_geometry >= MIN_ROWS_PER_CLASS;
        let present = classes.contains(&c);
        if present && !*ok {
            warnings.push(format!(
                "{what}: class {} has {with_geometry} training patches with geometry (< {MIN_ROWS_PER_CLASS}); left out of training",
                CLASSES[c].name()
            ));
        }
    }
    let (p, l): (Vec<PatchAppearance>, Vec<i32>) = patches
        .iter()
        .zip(classes)
        .filter(|(_, c)| usable[**c])
        .map(|(p, &c)| ((*p).clone(), c as i32))
        .unzip();
    match params.fit_patches(&p, &l) {
        Ok(m) => Some(m),
        Err(e) => {
            warnings.push(format!("{what}: classifier not trained: {e}"));
            None
        }
    }
}

fn classify(
    model: &VisualClassifier,
    patches: &[&PatchAppearance],
    what: &str,
    warnings: &mut Vec<String>,
) -> Option<Vec<PatchClassification>> {
    let owned: Vec<PatchAppearance> = patches.iter().map(|p| (*p).clone()).collect();
    match model.classify_patches(&owned) {
        Ok(v) => Some(v),
        Err(e) => {
            warnings.push(format!("{what}: classification failed: {e}"));
            None
        }
    }
}

/// `(predicted class index or None, posterior of it)` under `modes`.
fn decide(c: &PatchClassification, modes: ModeSet) -> (Option<usize>, f64) {
    let r = c.restricted_to(modes);
    if r.modes_used.is_empty() {
        return (None, f64::NEG_INFINITY);
    }
    (usize::try_from(r.best).ok(), r.best_posterior)
}

fn score(
    classified: &[PatchClassification],
    truth: &[usize],
    name: &str,
    modes: ModeSet,
) -> ModeScore {
    let k = CLASSES.len();
    let decisions: Vec<(Option<usize>, f64)> =
        classified.iter().map(|c| decide(c, modes)).collect();
    let confusion =
        ConfusionMatrix::from_pairs(k, decisions.iter().zip(truth).map(|(&(p, _), &t)| (t, p)));
    let n = truth.len();
    let (correct, unusable) = (confusion.correct(), confusion.undecided());
    let wrong = n - correct - unusable;
    let frac = |x: usize| if n > 0 { x as f64 / n as f64 } else { 0.0 };
    let per_class = (0..k)
        .map(|c| {
            let positives = confusion.positives(c);
            let negatives = n - positives;
            let fp = confusion.false_positives(c);
            let scores: Vec<f64> = decisions
                .iter()
                .map(|&(p, s)| if p == Some(c) { s } else { f64::NEG_INFINITY })
                .collect();
            let is_pos: Vec<bool> = truth.iter().map(|&t| t == c).collect();
            ClassScore {
                class: CLASSES[c].name().to_string(),
                patches: positives,
                true_positive_rate: confusion.recall(c),
                false_positive_rate: (negatives > 0).then(|| fp as f64 / negatives as f64),
                auc: RocCurve::from_scores(&scores, &is_pos)
                    .ok()
                    .map(|r| r.auc()),
            }
        })
        .collect();
    let (tp, fp) = (frac(correct), frac(wrong));
    ModeScore {
        modes: name.to_string(),
        scored_patches: n,
        unusable_patches: unusable,
        true_positive: tp,
        false_positive: fp,
        tp_over_tp_plus_fp: (tp + fp > 0.0).then(|| tp / (tp + fp)),
        per_class,
        confusion: confusion.rows_with_undecided(),
    }
}

fn roc_series(classified: &[PatchClassification], truth: &[usize]) -> Vec<RocSeries> {
    let decisions: Vec<(Option<usize>, f64)> =
        classified.iter().map(|c| decide(c, ModeSet::ALL)).collect();
    (0..CLASSES.len())
        .filter_map(|c| {
            let scores: Vec<f64> = decisions
                .iter()
                .map(|&(p, s)| if p == Some(c) { s } else { f64::NEG_INFINITY })
                .collect();
            let is_pos: Vec<bool> = truth.iter().map(|&t| t == c).collect();
            let roc = RocCurve::from_scores(&scores, &is_pos).ok()?;
            Some(RocSeries {
                class: CLASSES[c].name().to_string(),
                points: roc.thinned(400),
            })
        })
        .collect()
}

/// Mean held-out accuracy of each C, leaving one training frame out.
fn tune_c(
    config: &VisualClassifierConfig,
    train: &[&FrameRecord],
    name: &str,
    warnings: &mut Vec<String>,
) -> Vec<Option<f64>> {
    if train.len() < 2 {
        warnings.push(format!(
            "{name}: one training frame: C not tuned by cross-validation"
        ));
        return vec![None; config.c_grid.len()];
    }
    config
        .c_grid
        .iter()
        .map(|&c| {
            let params = VisualClassifierParams {
                c,
                seed: config.classifier_seed,
                ..VisualClassifierParams::thesis()
            };
            let mut accs = Vec::new();
            for held in 0..train.len() {
                let rest: Vec<&FrameRecord> = train
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| i != held)
                    .map(|(_, f)| *f)
                    .collect();
                let (p, l, _) = pure_patches(&rest);
                let (tp, tl, _) = pure_patches(&[train[held]]);
                let mut quiet = Vec::new();
                let Some(model) = fit(&params, &p, &l, name, &mut quiet) else {
                    continue;
                };
                let Some(cl) = classify(&model, &tp, name, &mut quiet) else {
                    continue;
                };
                let s = score(&cl, &tl, "cv", ModeSet::ALL);
                if s.scored_patches > 0 {
                    accs.push(s.true_positive);
                }
            }
            (!accs.is_empty()).then(|| accs.iter().sum::<f64>() / accs.len() as f64)
        })
        .collect()
}

struct Evaluated {
    result: DataSetResult,
    /// Fused thesis-C classifications of the test patches, and their truth.
    test_classified: Option<Vec<PatchClassification>>,
    test_truth: Vec<usize>,
    /// The middle test frame (for the picture) and its position among the test frames.
    picture: Option<(usize, FrameRecord)>,
    /// `(test frame position, patch index)` of each scored test patch.
    test_origin: Vec<(usize, usize)>,
}

fn evaluate(
    config: &VisualClassifierConfig,
    data: &DataSet,
    warnings: &mut Vec<String>,
) -> Evaluated {
    let name = data.spec.name.as_str();
    let labelled: Vec<&FrameRecord> = data.labelled().collect();
    let (train, test) = split_train_test(
        &labelled,
        config.train_frames,
        |n| format!("{name}: {} labelled frames: {n} train", labelled.len()),
        warnings,
    );
    let (train_p, train_c, _) = pure_patches(train);
    let (test_p, test_c, test_origin) = pure_patches(test);
    let cv_accuracy = tune_c(config, train, name, warnings);
    let tuned_c = cv_accuracy
        .iter()
        .zip(&config.c_grid)
        .filter_map(|(a, &c)| a.map(|a| (a, c)))
        .fold(None, |best: Option<(f64, f64)>, (a, c)| match best {
            Some((ba, _)) if ba >= a => best,
            _ => Some((a, c)),
        })
        .map(|(_, c)| c);
    let run = |c: f64, warnings: &mut Vec<String>| -> Option<Vec<PatchClassification>> {
        let params = VisualClassifierParams {
            c,
            seed: config.classifier_seed,
            ..VisualClassifierParams::thesis()
        };
        let what = format!("{name} (C = {c})");
        let model = fit(&params, &train_p, &train_c, &what, warnings)?;
        classify(&model, &test_p, &what, warnings)
    };
    let thesis_classified = run(config.thesis_c, warnings);
    let tuned_classified = match tuned_c {
        Some(c) if c == config.thesis_c => thesis_classified.clone(),
        Some(c) => run(c, warnings),
        None => None,
    };
    let scores = |cl: &Option<Vec<PatchClassification>>| -> Vec<ModeScore> {
        cl.as_ref().map_or_else(Vec::new, |cl| {
            MODE_SETS
                .iter()
                .map(|&(n, m)| score(cl, &test_c, n, m))
                .collect()
        })
    };
    let classes_trained = {
        let mut quiet = Vec::new();
        let params = VisualClassifierParams {
            c: config.thesis_c,
            seed: config.classifier_seed,
            ..VisualClassifierParams::thesis()
        };
        fit(&params, &train_p, &train_c, name, &mut quiet)
            .map(|m| crate::visual_data::trained_class_names(&m))
            .unwrap_or_default()
    };
    if test_p.is_empty() {
        warnings.push(format!("{name}: no pure test patch; data set not scored"));
    }
    Evaluated {
        result: DataSetResult {
            spec: data.spec.clone(),
            summary: data.summary.clone(),
            train_frames: train.iter().map(|f| f.sensor.index).collect(),
            test_frames: test.iter().map(|f| f.sensor.index).collect(),
            training_patches_per_class: per_class_counts(&train_c),
            test_patches_per_class: per_class_counts(&test_c),
            classes_trained,
            cv_accuracy,
            tuned_c,
            thesis_c: scores(&thesis_classified),
            tuned: scores(&tuned_classified),
        },
        test_classified: thesis_classified,
        test_truth: test_c,
        picture: (!test.is_empty()).then(|| (test.len() / 2, test[test.len() / 2].clone())),
        test_origin,
    }
}

fn column(name: &str, scores: Vec<&ModeScore>) -> TableColumn {
    let tp: Vec<f64> = scores.iter().map(|s| s.true_positive).collect();
    let fp: Vec<f64> = scores.iter().map(|s| s.false_positive).collect();
    let ratio: Vec<f64> = scores.iter().filter_map(|s| s.tp_over_tp_plus_fp).collect();
    TableColumn {
        name: name.to_string(),
        true_positive: MeanStd::of(&tp),
        false_positive: MeanStd::of(&fp),
        tp_over_tp_plus_fp: MeanStd::of(&ratio),
    }
}

/// Run the experiment; write `visual-classifier.json`, `visual-classifier.md`
/// and the figures into `out`.
///
/// # Errors
/// Bad configuration, simulation errors, no data set scored, I/O errors.
pub fn run(config: &VisualClassifierConfig, out: &mut OutputDir) -> Result<VisualClassifierReport> {
    config.check()?;
    let specs: Vec<DataSetSpec> = thesis_data_sets(config.first_seed)
        .into_iter()
        .take(config.data_sets)
        .collect();
    let progress = bar(specs.len() as u64, "visual data sets", config.show_progress);
    let mut warnings = Vec::new();
    let mut evaluated = Vec::new();
    for spec in &specs {
        let data = simulate_data_set(spec, &config.data, NAME, config.show_progress)?;
        warnings.extend(data.warnings.iter().cloned());
        let e = evaluate(config, &data, &mut warnings);
        // Only the picture frame is kept (in `e`); the data set is dropped here.
        evaluated.push(e);
        progress.inc(1);
    }
    progress.finish_and_clear();
    if evaluated.iter().all(|e| e.result.thesis_c.is_empty()) {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason:
                "no data set could be trained and tested; drive longer traverses (--distance-m)"
                    .into(),
        });
    }
    let mut table: Vec<TableColumn> = MODE_SETS
        .iter()
        .enumerate()
        .map(|(m, &(n, _))| {
            column(
                &format!("{n}, C = {}", config.thesis_c),
                evaluated
                    .iter()
                    .filter_map(|e| e.result.thesis_c.get(m))
                    .collect(),
            )
        })
        .collect();
    table.push(column(
        &format!("{}, C tuned by CV", MODE_SETS[0].0),
        evaluated
            .iter()
            .filter_map(|e| e.result.tuned.first())
            .collect(),
    ));
    // Representative data set: median fused %TP among those with every
    // class in the test frames (else among all scored).
    let mut candidates: Vec<(usize, f64)> = evaluated
        .iter()
        .enumerate()
        .filter(|(_, e)| e.result.test_patches_per_class.iter().all(|&n| n > 0))
        .filter_map(|(i, e)| e.result.thesis_c.first().map(|s| (i, s.true_positive)))
        .collect();
    if candidates.is_empty() {
        candidates = evaluated
            .iter()
            .enumerate()
            .filter_map(|(i, e)| e.result.thesis_c.first().map(|s| (i, s.true_positive)))
            .collect();
    }
    candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
    let rep = candidates.get(candidates.len() / 2).map(|&(i, _)| i);
    let mut roc = Vec::new();
    if let Some(i) = rep {
        let e = &evaluated[i];
        if let Some(cl) = &e.test_classified {
            roc = roc_series(cl, &e.test_truth);
            draw_roc(
                &out.file("fig3-5_visual_roc.png"),
                &e.result.spec.name,
                &roc,
            )?;
            draw_picture(out, e, config.thesis_c)?;
        }
    }
    let report = VisualClassifierReport {
        config: config.clone(),
        classes: CLASSES.iter().map(|c| c.name().to_string()).collect(),
        representative: rep.map(|i| evaluated[i].result.spec.name.clone()),
        data_sets: evaluated.into_iter().map(|e| e.result).collect(),
        table,
        roc,
        thesis: THESIS,
        warnings,
    };
    out.write_json("visual-classifier.json", &report)?;
    out.write_text("visual-classifier.md", &markdown(&report))?;
    Ok(report)
}

fn draw_roc(path: &std::path::Path, data_set: &str, roc: &[RocSeries]) -> Result<()> {
    Ok(draw_class_roc(
        path,
        &format!("Fig. 3-5: visual classifier ROC, data set {data_set}"),
        roc,
        &CLASSES.map(|c| c.name()),
        false,
    )?)
}

fn draw_picture(out: &mut OutputDir, e: &Evaluated, c: f64) -> Result<()> {
    let (Some(cl), Some((frame_pos, frame))) = (&e.test_classified, &e.picture) else {
        return Ok(());
    };
    let frame_pos = *frame_pos;
    let spec = &e.result.spec;
    // Predictions for every patch of the frame (pure or not): classify the
    // frame's patches; pure ones are the scored ones.
    let by_patch: std::collections::HashMap<usize, Option<usize>> = e
        .test_origin
        .iter()
        .zip(cl)
        .filter(|((fi, _), _)| *fi == frame_pos)
        .map(|((_, pi), c)| (*pi, decide(c, ModeSet::ALL).0))
        .collect();
    let paint: Vec<(&[u32], [u8; 3])> = frame
        .sensor
        .pixel_indices
        .iter()
        .enumerate()
        .filter_map(|(pi, px)| {
            by_patch
                .get(&pi)
                .map(|c| (px.as_slice(), c.map_or(UNKNOWN_RGB, class_rgb)))
        })
        .collect();
    let predicted = tint_patches(&frame.left_rgb, &paint);
    let Some(tc) = &frame.true_class else {
        return Ok(());
    };
    let truth = tint_true_classes(&frame.left_rgb, tc);
    Ok(image_panels(
        &out.file("visual_classifier_frame.png"),
        &format!(
            "Data set {} ({}), test frame {}: predicted vs true class",
            spec.name, spec.lighting_label, frame.sensor.index
        ),
        &[
            (
                format!("predicted per pure patch (fused, C = {c})"),
                predicted,
            ),
            ("true class per pixel (simulator)".to_string(), truth),
            ("left image".to_string(), frame.left_rgb.clone()),
        ],
        &class_legend("not labelled (no usable mode)"),
    )?)
}

/// The markdown report: Table 3-1 beside the thesis's.
pub fn markdown(r: &VisualClassifierReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Visual terrain classifier (thesis 3.1.4, Table 3-1)\n");
    let _ = writeln!(
        s,
        "{} simulated beach data sets of {} m ({}x{} px frames, a true class image every {} frames); the first {} labelled frames train (at most 400 rows per class per mode), the rest test. Patches scored when one class covers ≥ {:.0} % of their pixels. %TP = correctly labelled / scored patches, %FP = wrongly labelled / scored patches, nothing left unclassified; mean [95 % CI] over data sets.\n",
        r.data_sets.len(),
        r.config.data.distance_m,
        r.config.data.image_width_px,
        r.config.data.image_height_px,
        r.config.data.label_every,
        r.config.train_frames,
        100.0 * r.config.data.pure_patch_fraction
    );
    let _ = writeln!(
        s,
        "Simulated appearance: `cameras.appearance.color_overlap` = {} (with the built-in 0, colour alone labelled 99.9 % of patches correctly: too easy; thesis colour only 96.6 %, Table 5-1).\n",
        r.config.data.color_overlap
    );
    let mut header = vec!["".to_string(), "thesis (fused, C = 10)".to_string()];
    header.extend(r.table.iter().map(|c| format!("ours: {}", c.name)));
    let mut table = ThesisTable::new(&header);
    for row in RATE_ROWS {
        let mut cells = vec![row.label.to_string(), row.thesis_text(&r.thesis)];
        cells.extend(r.table.iter().map(|c| row.ours_text(c)));
        table.row(cells);
    }
    s.push_str(&table.markdown());
    let _ = writeln!(s, "\n## Per data set (thesis C = {})\n", r.config.thesis_c);
    let _ = writeln!(
        s,
        "| data set | lighting | test patches (sand / grass / rock) | fused %TP | color %TP | texture %TP | geometry %TP | tuned C | fused %TP, tuned C | per class %TP / %FP (fused) |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for d in &r.data_sets {
        let tp = |v: &[ModeScore], m: usize| v.get(m).map_or("—".into(), |x| pct(x.true_positive));
        let per_class = d.thesis_c.first().map_or("—".into(), |x| {
            x.per_class
                .iter()
                .filter(|c| c.patches > 0)
                .map(|c| {
                    format!(
                        "{} {} / {}",
                        c.class,
                        pct_opt(c.true_positive_rate),
                        pct_opt(c.false_positive_rate)
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            d.spec.name,
            d.spec.lighting_label,
            d.test_patches_per_class
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" / "),
            tp(&d.thesis_c, 0),
            tp(&d.thesis_c, 1),
            tp(&d.thesis_c, 2),
            tp(&d.thesis_c, 3),
            d.tuned_c.map_or("—".into(), |c| c.to_string()),
            tp(&d.tuned, 0),
            per_class
        );
    }
    let _ = writeln!(
        s,
        "\nCross-validation (leave one training frame out) tried C in {:?}. Mixed patches (not scored) per data set: {}.",
        r.config.c_grid,
        r.data_sets
            .iter()
            .map(|d| format!("{} {}", d.spec.name, d.summary.mixed_patches))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(rep) = &r.representative {
        let _ = writeln!(
            s,
            "\nFig. 3-5 (`fig3-5_visual_roc.png`): per-class ROC of data set {rep} (median fused %TP), sweeping the unclassified threshold; `visual_classifier_frame.png`: one of its test frames, predicted vs true class."
        );
    }
    s.push_str(&terra_report::table::warnings_section(
        &r.warnings,
        30,
        "visual-classifier.json",
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use terra_core::TerrainClass;

    #[test]
    fn bad_config_is_an_error() {
        let mut c = VisualClassifierConfig::tiny();
        c.data_sets = 0;
        assert!(c.check().is_err());
        let mut c = VisualClassifierConfig::tiny();
        c.c_grid = vec![0.0];
        assert!(c.check().is_err());
    }

    #[test]
    fn thesis_rows_sum_to_one() {
        assert!((THESIS.mean_tp[0] + THESIS.mean_fp[0] - 1.0).abs() < 1e-9);
        assert!(TerrainClass::Sand.name() == CLASSES[0].name());
    }
}
