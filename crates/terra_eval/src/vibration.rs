//! Experiment `vibration`: thesis 2.1.4, Fig. 2-4 and Fig. 2-5.
//!
//! * Data: [`VibrationConfig::traverses`] simulated beach traverses (normal
//!   driving at 3 cm/s, at least 15 m, different seeds), cut into 1 s
//!   segments from the start of each recording.
//! * Features (sensor path): 558 log-PSD features per segment
//!   (`terra_signal::vibration`). Silent or bad segments get no features
//!   and are counted, never scored.
//! * Labels (truth path): the true class under the right-front wheel.
//!   **Segments straddling a class boundary are dropped** (not labelled),
//!   as the thesis's human labellers left unclear terrain unlabelled.
//! * Classifier: RBF C-SVC with probabilities, with the thesis's C = 100,
//!   gamma = 5e-5, and re-tuned by a 5-fold grid search on a separate
//!   traverse that is never used for testing ("optimized by
//!   cross-validation over a set of vibration data not used for testing").
//! * Scoring: leave-one-data-set-out — each traverse is classified by an
//!   SVM trained on the others; held-out probabilities are pooled.
//!   Per-class ROC of the "leave unclassified below a threshold" sweep
//!   (Fig. 2-4), and the fraction of segments classified vs. the
//!   confidence of their labels (thesis: 50 % classified at 92 %).
//! * Fig. 2-5: the labelled segments on their first four principal
//!   components.

use std::path::Path;

use ndarray::{Array2, ArrayView2};
use rayon::prelude::*;
use serde::Serialize;
use terra_core::TerrainClass;
use terra_core::grid::PatchIndex;
use terra_core::learn::{Fit, argmax};
use terra_learn::Dataset;
use terra_learn::metrics::{RocPoint, posterior_sweep, roc_one_vs_rest, roc_unclassified_sweep};
use terra_learn::svm::{Kernel, SvmParams, grid_search};
use terra_map::PatchLabels;
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
use terra_sim::Scenario;
use terra_sim::scenario::BehaviorKind;

use crate::data::{Traverse, simulate_traverse, with_drive};
use crate::error::{EvalError, Result};
use crate::sensors;
use terra_report::output::{OutputDir, pct, pct_opt};
use terra_report::pca::Pca;
use terra_report::plot::{Axes, ScatterPanel, Series, line_chart, scatter_panels};
use terra_report::progress::bar;
use terra_report::table::ThesisTable;
use terra_run::RunError;
use terra_truth::label as truth;

/// Experiment name (CLI and default output folder).
pub const NAME: &str = "vibration";

crate::experiment::experiment! {
    /// The experiment: Fig. 2-4 (vibration classifier ROC, fraction classified vs. confidence) and Fig. 2-5 (PCA).
    Vibration(VibrationConfig => VibrationReport), "Fig. 2-4, Fig. 2-5",
    |c, o| {
        if o.set_distance(&mut c.distance_m) {
            c.tuning_distance_m = c.tuning_distance_m.min(c.distance_m);
        }
        o.set_seed(&mut c.first_seed);
    }
}

/// The thesis's SVM parameters (2.1.2.2).
pub const THESIS_C: f64 = 100.0;
/// The thesis's RBF gamma (2.1.2.2).
pub const THESIS_GAMMA: f64 = 5e-5;

/// Settings of the vibration experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VibrationConfig {
    /// Base scenario (a traverse scenario with sand, grass and rock).
    pub scenario: String,
    /// Data sets for leave-one-out (thesis: 3).
    pub traverses: usize,
    /// Distance of each traverse, m (thesis: at least 15).
    pub distance_m: f64,
    /// Seed of the first traverse; traverse `i` uses `first_seed + i`.
    pub first_seed: u64,
    /// Seed of the separate tuning traverse.
    pub tuning_seed: u64,
    /// Distance of the tuning traverse, m.
    pub tuning_distance_m: f64,
    /// C values of the grid search.
    pub grid_c: Vec<f64>,
    /// Gamma values of the grid search.
    pub grid_gamma: Vec<f64>,
    /// Folds of the grid search's cross-validation.
    pub grid_folds: usize,
    /// Seed of the SVM probability folds and the grid-search folds.
    pub svm_seed: u64,
    /// Draw progress bars on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for VibrationConfig {
    fn default() -> Self {
        VibrationConfig {
            scenario: "beach".into(),
            traverses: 3,
            distance_m: 15.0,
            first_seed: 1,
            tuning_seed: 1001,
            tuning_distance_m: 10.0,
            grid_c: vec![1.0, 10.0, 100.0, 1000.0],
            grid_gamma: vec![5e-6, 5e-5, 5e-4, 5e-3, 5e-2],
            grid_folds: 5,
            svm_seed: 42,
            show_progress: false,
        }
    }
}

impl VibrationConfig {
    /// A tiny version for tests: three 1.5 m traverses, a 2 x 2 grid.
    pub fn tiny() -> Self {
        VibrationConfig {
            distance_m: 1.5,
            tuning_distance_m: 1.5,
            grid_c: vec![10.0, 100.0],
            grid_gamma: vec![5e-5, 5e-4],
            grid_folds: 3,
            ..Self::default()
        }
    }
}

/// Segment counts of one traverse.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraverseSegments {
    /// Log name.
    pub name: String,
    /// Seed.
    pub seed: u64,
    /// 1 s segments in the recording.
    pub segments: usize,
    /// Labelled segments per class, in [`VibrationReport::classes`] order.
    pub labelled_per_class: Vec<usize>,
    /// Segments dropped because the wheel crossed a class boundary.
    pub dropped_mixed: usize,
    /// Segments dropped without a truth class (off the raster, no samples).
    pub dropped_unclassed: usize,
    /// Segments without features (silent, NaN, too short).
    pub unusable: usize,
}

/// One point of the ROC curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RocXY {
    /// False positive fraction.
    pub fp: f64,
    /// True positive fraction.
    pub tp: f64,
}

impl From<&RocPoint> for RocXY {
    fn from(p: &RocPoint) -> Self {
        RocXY {
            fp: p.false_positive_rate,
            tp: p.true_positive_rate,
        }
    }
}

/// Per-class ROC summary (Fig. 2-4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassRoc {
    /// Class name.
    pub class: String,
    /// Held-out segments of this class.
    pub positives: usize,
    /// Area under the one-vs-rest ROC with P(class) as the score (the
    /// full curve; the "unclassified" sweep of Fig. 2-4 ends early, so its
    /// area would not compare across classes).
    pub auc: f64,
    /// %TP/100 with nothing unclassified (the curve's end point).
    pub tp_at_end: f64,
    /// %FP/100 at the end point.
    pub fp_at_end: f64,
    /// Highest %TP/100 with %FP <= 1 %.
    pub tp_at_fp_1pct: f64,
    /// Highest %TP/100 with %FP <= 3 %.
    pub tp_at_fp_3pct: f64,
    /// Highest %TP/100 with %FP <= 5 %.
    pub tp_at_fp_5pct: f64,
    /// The curve (at most about 200 points).
    pub curve: Vec<RocXY>,
}

/// One point of the "fraction classified vs. confidence" curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CoveragePoint {
    /// Probability threshold: segments whose top class probability is at
    /// least this are classified.
    pub threshold: f64,
    /// Fraction of held-out segments classified.
    pub classified: f64,
    /// Fraction of classified segments whose label is right.
    pub confidence: f64,
}

/// Leave-one-data-set-out results of one `(C, gamma)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassifierRun {
    /// `thesis` or `retuned`.
    pub name: String,
    /// Cost C.
    pub c: f64,
    /// RBF gamma.
    pub gamma: f64,
    /// Held-out segments scored.
    pub scored: usize,
    /// Accuracy with every segment classified (most probable class).
    pub accuracy_all_classified: f64,
    /// Confidence when the most confident 50 % are classified (thesis: 92 %).
    pub confidence_at_half_classified: Option<f64>,
    /// Largest fraction classified with confidence >= 92 %.
    pub classified_at_92pct_confidence: Option<f64>,
    /// Per-class ROC.
    pub per_class: Vec<ClassRoc>,
    /// Classified-vs-confidence curve (at most about 200 points).
    pub coverage: Vec<CoveragePoint>,
    /// Patch labels by agreement of the segments' predictions (5.1.2.2).
    pub patch_labels: PatchLabelSummary,
    /// Traverses whose fold could not be trained (and why).
    pub failed_folds: Vec<String>,
}

/// What the 5.1.2.2 agreement rule does to the held-out predictions: every
/// segment's predicted class is observed on the patches under the
/// right-front wheel (from odometry, so registration drifts); a patch is
/// labelled only if all its segments agree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PatchLabelSummary {
    /// Patches observed.
    pub patches: usize,
    /// Patches with an agreed label.
    pub agreed: usize,
    /// Patches whose segments disagree (no label).
    pub disagreed: usize,
    /// Segments observed on agreed patches.
    pub segments_on_agreed: usize,
    /// Fraction of those segments whose true class equals the patch label
    /// (the accuracy of the training labels the visual classifier would get).
    pub accuracy_on_agreed: Option<f64>,
    /// Accuracy of all held-out segments, for comparison.
    pub accuracy_all_segments: f64,
}

/// The grid search on the tuning traverse.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tuning {
    /// Tuning log name.
    pub traverse: String,
    /// Labelled segments used.
    pub segments: usize,
    /// Every cell: `[C, gamma, cross-validated accuracy]`.
    pub cells: Vec<[f64; 3]>,
    /// Best C.
    pub best_c: f64,
    /// Best gamma.
    pub best_gamma: f64,
    /// Its cross-validated accuracy.
    pub best_accuracy: f64,
}

/// PCA summary (Fig. 2-5).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PcaSummary {
    /// Fraction of the total variance on each of the first four components.
    pub explained: Vec<f64>,
    /// Per class: mean coordinates on the four components.
    pub class_means: Vec<(String, Vec<f64>)>,
    /// Share of each component's variance explained by the class
    /// (between-class / total variance, eta squared).
    pub class_eta2: Vec<f64>,
    /// Share of each component's variance explained by the traverse the
    /// segment came from (differences between data sets).
    pub traverse_eta2: Vec<f64>,
}

/// Between-group share of the variance of each column of `coords`.
fn eta_squared(coords: ArrayView2<'_, f64>, group: &[usize]) -> Vec<f64> {
    let n = coords.nrows();
    let groups = group.iter().max().map_or(0, |m| m + 1);
    (0..coords.ncols())
        .map(|j| {
            let col = coords.column(j);
            let mean = col.sum() / n.max(1) as f64;
            let total: f64 = col.iter().map(|v| (v - mean).powi(2)).sum();
            let mut sums = vec![0.0; groups];
            let mut counts = vec![0usize; groups];
            for (v, &g) in col.iter().zip(group) {
                sums[g] += v;
                counts[g] += 1;
            }
            let between: f64 = (0..groups)
                .filter(|&g| counts[g] > 0)
                .map(|g| counts[g] as f64 * (sums[g] / counts[g] as f64 - mean).powi(2))
                .sum();
            if total > 0.0 { between / total } else { 0.0 }
        })
        .collect()
}

/// The thesis's numbers (2.1.3.3, 2.1.4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThesisVibration {
    /// Labelled segments: sand, beach grass, rock.
    pub segments_sand_grass_rock: [usize; 3],
    /// Confidence at 50 % classified.
    pub confidence_at_half_classified: f64,
    /// End-point %TP of rock and beach grass.
    pub tp_at_end_rock_grass: [f64; 2],
    /// %TP >= 50 % reached before these %FP: rock, grass, sand.
    pub fp_at_50pct_tp_rock_grass_sand: [f64; 3],
}

/// Everything the experiment found (written as `vibration.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VibrationReport {
    /// Settings.
    pub config: VibrationConfig,
    /// Class names, in the order of every per-class list.
    pub classes: Vec<String>,
    /// Per traverse segment counts.
    pub traverses: Vec<TraverseSegments>,
    /// Grid search (if it ran).
    pub tuning: Option<Tuning>,
    /// Thesis parameters, then re-tuned.
    pub runs: Vec<ClassifierRun>,
    /// Fig. 2-5.
    pub pca: Option<PcaSummary>,
    /// The thesis's numbers, for the table.
    pub thesis: ThesisVibration,
    /// Partial failures (bad segments, skipped steps).
    pub warnings: Vec<String>,
}

const THESIS: ThesisVibration = ThesisVibration {
    segments_sand_grass_rock: [1289, 209, 95],
    confidence_at_half_classified: 0.92,
    tp_at_end_rock_grass: [0.54, 0.57],
    fp_at_50pct_tp_rock_grass_sand: [0.01, 0.03, 0.05],
};

/// Labelled features of one traverse.
struct Labelled {
    features: Vec<Vec<f64>>,
    labels: Vec<i32>,
    /// Patches under the right-front wheel per segment, from odometry (sensor path).
    patches: Vec<Vec<PatchIndex>>,
}

fn class_label(c: TerrainClass) -> i32 {
    i32::from(c.code())
}

/// Features (sensor path) joined with labels (truth path) of one traverse.
fn labelled_segments(
    t: &Traverse,
    extractor: &VibrationFeatures,
    segment_len: usize,
    classes: &[TerrainClass],
    warnings: &mut Vec<String>,
) -> Result<(Labelled, TraverseSegments)> {
    // Sensor path: features from the microphone only.
    let segments = sensors::vibration_segments(&t.sensors, extractor, segment_len)
        .map_err(|e| EvalError::learn(format!("vibration of {}", t.name), e))?
        .ok_or(RunError::Missing {
            log: t.name.clone(),
            what: "the vibration stream",
        })?;
    // Truth path: the class under the right-front wheel.
    let wheel = t.truth.wheel_state.as_deref().ok_or(RunError::Missing {
        log: t.name.clone(),
        what: "truth/wheel_state.npy",
    })?;
    let mut out = Labelled {
        features: Vec::new(),
        labels: Vec::new(),
        patches: Vec::new(),
    };
    let mut counts = TraverseSegments {
        name: t.name.clone(),
        seed: t.seed,
        segments: segments.len(),
        labelled_per_class: vec![0; classes.len()],
        dropped_mixed: 0,
        dropped_unclassed: 0,
        unusable: 0,
    };
    for s in segments {
        let features = match s.features {
            Ok(f) => f,
            Err(why) => {
                counts.unusable += 1;
                if counts.unusable <= 3 {
                    warnings.push(format!(
                        "{}: segment at {:.0} s has no features: {why:?}",
                        t.name,
                        s.start.as_secs_f64()
                    ));
                }
                continue;
            }
        };
        match truth::label_over(wheel, s.start, s.end) {
            truth::TruthLabel::Pure(c) => match classes.iter().position(|&k| k == c) {
                Some(i) => {
                    counts.labelled_per_class[i] += 1;
                    out.features.push(features);
                    out.labels.push(class_label(c));
                    out.patches
                        .push(sensors::wheel_patches(&t.sensors, s.start, s.end));
                }
                None => counts.dropped_unclassed += 1,
            },
            truth::TruthLabel::Mixed => counts.dropped_mixed += 1,
            truth::TruthLabel::Unclassed | truth::TruthLabel::NoSamples => {
                counts.dropped_unclassed += 1;
            }
        }
    }
    Ok((out, counts))
}

fn to_array(rows: &[Vec<f64>], d: usize) -> Array2<f64> {
    let mut x = Array2::zeros((rows.len(), d));
    for (i, r) in rows.iter().enumerate() {
        for (j, v) in r.iter().enumerate() {
            x[[i, j]] = *v;
        }
    }
    x
}

fn dataset(parts: &[&Labelled], d: usize) -> Result<Dataset> {
    let rows: Vec<Vec<f64>> = parts
        .iter()
        .flat_map(|p| p.features.iter().cloned())
        .collect();
    let labels: Vec<i32> = parts
        .iter()
        .flat_map(|p| p.labels.iter().copied())
        .collect();
    Dataset::new(to_array(&rows, d), labels)
        .map_err(|e| EvalError::learn("building the data set", e))
}

fn thin<T: Copy>(v: &[T], max: usize) -> Vec<T> {
    if v.len() <= max {
        return v.to_vec();
    }
    let step = v.len().div_ceil(max);
    let mut out: Vec<T> = v.iter().step_by(step).copied().collect();
    if let Some(&last) = v.last() {
        out.push(last);
    }
    out
}

/// Coverage curve from (top probability, correct?) pairs.
fn coverage(top: &[(f64, bool)]) -> Vec<CoveragePoint> {
    let n = top.len() as f64;
    posterior_sweep(top)
        .into_iter()
        .map(|s| CoveragePoint {
            threshold: s.threshold,
            classified: s.labelled as f64 / n,
            confidence: s.correct as f64 / s.labelled as f64,
        })
        .collect()
}

/// The data and settings shared by every leave-one-out run.
struct LooSetup<'a> {
    data: &'a [Labelled],
    names: &'a [String],
    classes: &'a [TerrainClass],
    d: usize,
    seed: u64,
    show_progress: bool,
}

/// Held-out fold: its index, probabilities in `classes` order, true labels.
type FoldOutcome = std::result::Result<(usize, Array2<f64>, Vec<i32>), String>;

/// Leave-one-data-set-out with one `(C, gamma)`.
fn run_classifier(name: &str, c: f64, gamma: f64, setup: &LooSetup<'_>) -> Result<ClassifierRun> {
    let LooSetup {
        data,
        names: traverse_names,
        classes,
        d,
        seed,
        show_progress,
    } = *setup;
    let progress = bar(
        data.len() as u64,
        &format!("LOO folds ({name})"),
        show_progress,
    );
    let folds: Vec<FoldOutcome> = (0..data.len())
        .into_par_iter()
        .map(|held_out| {
            let train: Vec<&Labelled> = data
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != held_out)
                .map(|(_, l)| l)
                .collect();
            let result = (|| {
                let train = dataset(&train, d).map_err(|e| e.to_string())?;
                let test = &data[held_out];
                if test.labels.is_empty() {
                    return Err("no labelled segments to test".to_string());
                }
                let model = SvmParams::c_svc(Kernel::Rbf { gamma })
                    .c(c)
                    .probability(true)
                    .seed(seed)
                    .fit(&train)
                    .map_err(|e| e.to_string())?;
                let x = to_array(&test.features, d);
                // Columns in `classes` order; a class absent from training
                // has probability 0.
                let class_labels: Vec<i32> = classes.iter().map(|&c| class_label(c)).collect();
                let p = model
                    .predict_probabilities_for(x.view(), &class_labels)
                    .map_err(|e| e.to_string())?;
                Ok((held_out, p, test.labels.clone()))
            })();
            progress.inc(1);
            result.map_err(|e| format!("{}: {e}", traverse_names[held_out]))
        })
        .collect();
    progress.finish_and_clear();
    let mut failed_folds = Vec::new();
    let mut probs: Vec<Array2<f64>> = Vec::new();
    let mut labels: Vec<i32> = Vec::new();
    let mut agreement = PatchAgreement::default();
    for f in folds {
        match f {
            Ok((held_out, p, l)) => {
                agreement.add(&data[held_out], &p, classes);
                probs.push(p);
                labels.extend(l);
            }
            Err(e) => failed_folds.push(e),
        }
    }
    let n = labels.len();
    let mut all = Array2::zeros((n, classes.len()));
    let mut row = 0;
    for p in &probs {
        for r in p.outer_iter() {
            all.row_mut(row).assign(&r);
            row += 1;
        }
    }
    let mut run = score(name, c, gamma, all.view(), &labels, classes, failed_folds)?;
    run.patch_labels = agreement.summary(run.accuracy_all_classified);
    Ok(run)
}

/// Patch-label agreement over the held-out traverses (each traverse has its
/// own world frame, so patches are keyed by traverse too).
#[derive(Default)]
struct PatchAgreement {
    per_traverse: Vec<TraverseAgreement>,
}

/// One held-out traverse: predicted labels by patch, and each segment's
/// patches with its true label.
struct TraverseAgreement {
    labels: PatchLabels<i32>,
    truth: Vec<(Vec<PatchIndex>, i32)>,
}

impl PatchAgreement {
    fn add(&mut self, data: &Labelled, prob: &Array2<f64>, classes: &[TerrainClass]) {
        let mut labels = PatchLabels::new();
        let mut truth = Vec::new();
        for (i, row) in prob.outer_iter().enumerate() {
            let best = argmax(row.iter().copied()).map_or(0, |b| b.0);
            let predicted = class_label(classes[best]);
            labels.observe_segment(data.patches[i].iter().copied(), predicted);
            truth.push((data.patches[i].clone(), data.labels[i]));
        }
        self.per_traverse.push(TraverseAgreement { labels, truth });
    }

    fn summary(&self, accuracy_all_segments: f64) -> PatchLabelSummary {
        let (mut patches, mut agreed, mut disagreed, mut on_agreed, mut correct) = (0, 0, 0, 0, 0);
        for TraverseAgreement { labels, truth } in &self.per_traverse {
            patches += labels.observed_patch_count();
            disagreed += labels.disagreed_patch_count();
            agreed += labels.labelled().count();
            for (ps, y) in truth {
                for p in ps {
                    if let Some(l) = labels.label(*p) {
                        on_agreed += 1;
                        if l == *y {
                            correct += 1;
                        }
                    }
                }
            }
        }
        PatchLabelSummary {
            patches,
            agreed,
            disagreed,
            segments_on_agreed: on_agreed,
            accuracy_on_agreed: (on_agreed > 0).then(|| correct as f64 / on_agreed as f64),
            accuracy_all_segments,
        }
    }
}

fn score(
    name: &str,
    c: f64,
    gamma: f64,
    prob: ArrayView2<'_, f64>,
    labels: &[i32],
    classes: &[TerrainClass],
    failed_folds: Vec<String>,
) -> Result<ClassifierRun> {
    let class_labels: Vec<i32> = classes.iter().map(|&k| class_label(k)).collect();
    let top: Vec<(f64, bool)> = prob
        .outer_iter()
        .zip(labels)
        .map(|(row, &y)| {
            let (best, p) = argmax(row.iter().copied()).unwrap_or((0, f64::NAN));
            (p, class_labels[best] == y)
        })
        .collect();
    let cov = coverage(&top);
    let half = (labels.len().div_ceil(2)) as f64 / labels.len().max(1) as f64;
    let confidence_at_half_classified = cov
        .iter()
        .find(|p| p.classified + 1e-12 >= half)
        .map(|p| p.confidence);
    let classified_at_92pct_confidence = cov
        .iter()
        .filter(|p| p.confidence >= 0.92)
        .map(|p| p.classified)
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))));
    let mut per_class = Vec::new();
    // ROC per class needs positives and negatives; a class missing from
    // the held-out data is reported without a curve.
    let sweep = roc_unclassified_sweep(prob, labels, &class_labels)
        .and_then(|c| Ok((c, roc_one_vs_rest(prob, labels, &class_labels)?)));
    match sweep {
        Ok((curves, full)) => {
            for (k, roc) in curves.iter().enumerate() {
                let end = roc.end_point();
                let pts: Vec<RocXY> = roc.points.iter().map(RocXY::from).collect();
                per_class.push(ClassRoc {
                    class: classes[k].name().to_string(),
                    positives: roc.n_positive,
                    auc: full[k].auc(),
                    tp_at_end: end.true_positive_rate,
                    fp_at_end: end.false_positive_rate,
                    tp_at_fp_1pct: roc.tp_rate_at_fp(0.01),
                    tp_at_fp_3pct: roc.tp_rate_at_fp(0.03),
                    tp_at_fp_5pct: roc.tp_rate_at_fp(0.05),
                    curve: thin(&pts, 200),
                });
            }
        }
        Err(e) => {
            return Err(EvalError::NoData {
                experiment: NAME,
                reason: format!(
                    "per-class ROC needs every class among the held-out segments ({e}); drive longer traverses (--distance-m)"
                ),
            });
        }
    }
    let correct = top.iter().filter(|t| t.1).count();
    Ok(ClassifierRun {
        name: name.to_string(),
        c,
        gamma,
        scored: labels.len(),
        accuracy_all_classified: correct as f64 / labels.len().max(1) as f64,
        confidence_at_half_classified,
        classified_at_92pct_confidence,
        per_class,
        coverage: thin(&cov, 200),
        patch_labels: PatchLabelSummary {
            patches: 0,
            agreed: 0,
            disagreed: 0,
            segments_on_agreed: 0,
            accuracy_on_agreed: None,
            accuracy_all_segments: correct as f64 / labels.len().max(1) as f64,
        },
        failed_folds,
    })
}

/// Run the experiment: simulate, extract, classify, score; write
/// `vibration.json`, `vibration.md` and the PNG figures into `out`.
///
/// # Errors
/// Simulation or log errors, too little labelled data (e.g. a class absent
/// from every traverse), learner errors, I/O errors.
pub fn run(config: &VibrationConfig, out: &mut OutputDir) -> Result<VibrationReport> {
    if config.traverses < 2 {
        return Err(EvalError::Config(
            "leave-one-data-set-out needs at least 2 traverses".into(),
        ));
    }
    let base = Scenario::load(&config.scenario).map_err(|e| EvalError::Config(e.to_string()))?;
    let scenario = with_drive(
        base.clone(),
        &format!("{}_vibration", base.name),
        BehaviorKind::Normal,
        config.distance_m,
    )?;
    let tuning_scenario = with_drive(
        base.clone(),
        &format!("{}_vibration_tuning", base.name),
        BehaviorKind::Normal,
        config.tuning_distance_m,
    )?;
    let work = tempfile::tempdir().map_err(|source| RunError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    let classes = vec![
        TerrainClass::Sand,
        TerrainClass::BeachGrass,
        TerrainClass::Rock,
    ];
    let fcfg = VibrationFeatureConfig::default();
    let segment_len = fcfg.segment_len;
    let extractor =
        VibrationFeatures::new(fcfg).map_err(|e| EvalError::learn("vibration features", e))?;
    let d = extractor.feature_count();
    let mut warnings = Vec::new();

    // 1. Data sets (simulate one at a time: each log is about 50 MB).
    let progress = bar(
        config.traverses as u64 + 1,
        "simulating traverses",
        config.show_progress,
    );
    let mut data = Vec::new();
    let mut counts = Vec::new();
    for i in 0..config.traverses {
        let t = simulate_traverse(&scenario, config.first_seed + i as u64, work.path())?;
        let (l, c) = labelled_segments(&t, &extractor, segment_len, &classes, &mut warnings)?;
        data.push(l);
        counts.push(c);
        progress.inc(1);
    }
    let tuning_traverse = simulate_traverse(&tuning_scenario, config.tuning_seed, work.path())?;
    let (tuning_data, _) = labelled_segments(
        &tuning_traverse,
        &extractor,
        segment_len,
        &classes,
        &mut warnings,
    )?;
    progress.finish_and_clear();
    let names: Vec<String> = counts.iter().map(|c| c.name.clone()).collect();

    // 2. Re-tune (C, gamma) on the separate traverse.
    let tuning = {
        let ds = dataset(&[&tuning_data], d)?;
        let n_classes = {
            let mut l = ds.labels().to_vec();
            l.sort_unstable();
            l.dedup();
            l.len()
        };
        if n_classes < 2 || ds.n_samples() < config.grid_folds {
            warnings.push(format!(
                "tuning traverse {} has {} labelled segments of {n_classes} classes: grid search skipped",
                tuning_traverse.name,
                ds.n_samples()
            ));
            None
        } else {
            let gs = grid_search(
                &SvmParams::c_svc(Kernel::Rbf {
                    gamma: THESIS_GAMMA,
                })
                .seed(config.svm_seed),
                &ds,
                &config.grid_c,
                &config.grid_gamma,
                config.grid_folds,
                config.svm_seed,
            )
            .map_err(|e| EvalError::learn("grid search on the tuning traverse", e))?;
            Some(Tuning {
                traverse: tuning_traverse.name.clone(),
                segments: ds.n_samples(),
                cells: gs
                    .cells
                    .iter()
                    .map(|c| [c.c, c.gamma, c.accuracy])
                    .collect(),
                best_c: gs.best.c,
                best_gamma: gs.best.gamma,
                best_accuracy: gs.best.accuracy,
            })
        }
    };
    drop(tuning_traverse);

    // 3. Leave-one-data-set-out with both parameter sets.
    let setup = LooSetup {
        data: &data,
        names: &names,
        classes: &classes,
        d,
        seed: config.svm_seed,
        show_progress: config.show_progress,
    };
    let mut runs = vec![run_classifier("thesis", THESIS_C, THESIS_GAMMA, &setup)?];
    if let Some(t) = &tuning {
        runs.push(run_classifier("retuned", t.best_c, t.best_gamma, &setup)?);
    }

    // 4. PCA of all labelled segments (Fig. 2-5).
    let all_refs: Vec<&Labelled> = data.iter().collect();
    let all = dataset(&all_refs, d)?;
    let origin: Vec<usize> = data
        .iter()
        .enumerate()
        .flat_map(|(i, l)| std::iter::repeat_n(i, l.labels.len()))
        .collect();
    let class_of_row: Vec<usize> = all
        .labels()
        .iter()
        .map(|&y| {
            classes
                .iter()
                .position(|&k| class_label(k) == y)
                .unwrap_or(0)
        })
        .collect();
    let (pca_summary, coords) = match Pca::fit(all.features(), 4.min(d)) {
        Ok(p) => {
            let coords = p.transform(all.features());
            let class_means = classes
                .iter()
                .map(|&k| {
                    let rows: Vec<usize> = (0..all.n_samples())
                        .filter(|&i| all.labels()[i] == class_label(k))
                        .collect();
                    let m = (0..coords.ncols())
                        .map(|j| {
                            rows.iter().map(|&i| coords[[i, j]]).sum::<f64>()
                                / rows.len().max(1) as f64
                        })
                        .collect();
                    (k.name().to_string(), m)
                })
                .collect();
            (
                Some(PcaSummary {
                    explained: p.variances.iter().map(|v| v / p.total_variance).collect(),
                    class_means,
                    class_eta2: eta_squared(coords.view(), &class_of_row),
                    traverse_eta2: eta_squared(coords.view(), &origin),
                }),
                Some(coords),
            )
        }
        Err(e) => {
            warnings.push(format!("PCA skipped: {e}"));
            (None, None)
        }
    };

    let report = VibrationReport {
        config: config.clone(),
        classes: classes.iter().map(|c| c.name().to_string()).collect(),
        traverses: counts,
        tuning,
        runs,
        pca: pca_summary,
        thesis: THESIS,
        warnings,
    };

    // 5. Outputs.
    out.write_json("vibration.json", &report)?;
    out.write_text("vibration.md", &markdown(&report))?;
    draw_roc(&report, &out.file("fig2-4_roc.png"))?;
    draw_coverage(&report, &out.file("fig2-4_classified_vs_confidence.png"))?;
    if let Some(coords) = coords {
        let class_groups: Vec<(String, usize)> = classes
            .iter()
            .map(|k| (k.name().to_string(), class_color(k.name())))
            .collect();
        draw_pca(
            &report,
            coords.view(),
            &class_of_row,
            &class_groups,
            "Fig. 2-5: vibration segments on the first four principal components",
            &out.file("fig2-5_pca.png"),
        )?;
        let traverse_groups: Vec<(String, usize)> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), 3 + i))
            .collect();
        draw_pca(
            &report,
            coords.view(),
            &origin,
            &traverse_groups,
            "The same components, coloured by traverse (data-set differences)",
            &out.file("fig2-5_pca_by_traverse.png"),
        )?;
    }
    Ok(report)
}

fn class_color(name: &str) -> usize {
    match name {
        "sand" => 0,
        "beach_grass" => 1,
        "rock" => 2,
        _ => 5,
    }
}

fn draw_roc(r: &VibrationReport, path: &Path) -> Result<()> {
    let mut series = Vec::new();
    for run in &r.runs {
        for c in &run.per_class {
            series.push(Series {
                name: format!("{} ({}, C={}, γ={:e})", c.class, run.name, run.c, run.gamma),
                color: class_color(&c.class),
                points: c
                    .curve
                    .iter()
                    .map(|p| (100.0 * p.fp, 100.0 * p.tp))
                    .collect(),
                is_secondary: run.name != "thesis",
            });
        }
    }
    Ok(line_chart(
        path,
        &Axes {
            title: "Fig. 2-4: vibration classifier ROC (leave-one-traverse-out)".into(),
            x_desc: "false positives, %".into(),
            y_desc: "true positives, %".into(),
            x: (0.0, 100.0),
            y: (0.0, 100.0),
        },
        &series,
        true,
    )?)
}

fn draw_coverage(r: &VibrationReport, path: &Path) -> Result<()> {
    let series: Vec<Series> = r
        .runs
        .iter()
        .enumerate()
        .map(|(i, run)| Series {
            name: format!("{} (C={}, γ={:e})", run.name, run.c, run.gamma),
            color: 3 + i,
            points: run
                .coverage
                .iter()
                .map(|p| (100.0 * p.classified, 100.0 * p.confidence))
                .collect(),
            is_secondary: false,
        })
        .chain(std::iter::once(Series {
            name: "thesis: 50 % at 92 %".into(),
            color: 5,
            points: vec![
                (48.0, 92.0),
                (52.0, 92.0),
                (50.0, 92.0),
                (50.0, 90.0),
                (50.0, 94.0),
            ],
            is_secondary: false,
        }))
        .collect();
    Ok(line_chart(
        path,
        &Axes {
            title: "Fraction of segments classified vs. confidence of the label".into(),
            x_desc: "segments classified, %".into(),
            y_desc: "labels correct among classified, %".into(),
            x: (0.0, 100.0),
            y: (50.0, 100.0),
        },
        &series,
        false,
    )?)
}

fn draw_pca(
    r: &VibrationReport,
    coords: ArrayView2<'_, f64>,
    group_of_row: &[usize],
    groups: &[(String, usize)],
    title: &str,
    path: &Path,
) -> Result<()> {
    let explained = r
        .pca
        .as_ref()
        .map(|p| p.explained.clone())
        .unwrap_or_default();
    let axis = |j: usize| {
        format!(
            "PC{} ({:.0} % of variance)",
            j + 1,
            100.0 * explained.get(j).copied().unwrap_or(0.0)
        )
    };
    let panel = |a: usize, b: usize| ScatterPanel {
        axes: Axes {
            title: format!("PC{} vs PC{}", a + 1, b + 1),
            x_desc: axis(a),
            y_desc: axis(b),
            x: (0.0, 0.0),
            y: (0.0, 0.0),
        },
        groups: groups
            .iter()
            .enumerate()
            .map(|(g, (name, color))| {
                let pts = (0..group_of_row.len())
                    .filter(|&i| group_of_row[i] == g)
                    .map(|i| (coords[[i, a]], coords[[i, b]]))
                    .collect();
                (name.clone(), *color, pts)
            })
            .collect(),
    };
    let mut panels = vec![panel(0, 1)];
    if coords.ncols() >= 4 {
        panels.push(panel(2, 3));
    }
    Ok(scatter_panels(path, title, &panels)?)
}

/// The markdown report: ours beside the thesis's.
pub fn markdown(r: &VibrationReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Vibration-based terrain classification (thesis 2.1.4, Fig. 2-4, Fig. 2-5)\n"
    );
    let total: Vec<usize> = (0..r.classes.len())
        .map(|k| r.traverses.iter().map(|t| t.labelled_per_class[k]).sum())
        .collect();
    let _ = writeln!(
        s,
        "{} simulated `{}` traverses of {} m (normal driving, 3 cm/s), seeds {}..{}; 1 s segments, 558 log-PSD features; labels = true class under the right-front wheel, segments crossing a class boundary dropped; leave-one-traverse-out.\n",
        r.config.traverses,
        r.config.scenario,
        r.config.distance_m,
        r.config.first_seed,
        r.config.first_seed + r.config.traverses as u64 - 1
    );
    let _ = writeln!(s, "| data | thesis | ours |\n|---|---|---|");
    let th = r.thesis.segments_sand_grass_rock;
    let _ = writeln!(
        s,
        "| labelled segments (sand / grass / rock) | {} ({} / {} / {}) | {} ({}) |",
        th.iter().sum::<usize>(),
        th[0],
        th[1],
        th[2],
        total.iter().sum::<usize>(),
        total
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(" / ")
    );
    let dropped: usize = r.traverses.iter().map(|t| t.dropped_mixed).sum();
    let unusable: usize = r.traverses.iter().map(|t| t.unusable).sum();
    let _ = writeln!(
        s,
        "| segments dropped (boundary / no features) | — | {dropped} / {unusable} |\n"
    );
    let by_class =
        |run: &ClassifierRun, name: &str| run.per_class.iter().find(|c| c.class == name).cloned();
    type Cell<'r> = Box<dyn Fn(&ClassifierRun) -> String + 'r>;
    let tp_at = |class: &'static str, f: fn(&ClassRoc) -> f64| -> Cell<'_> {
        Box::new(move |run| pct_opt(by_class(run, class).map(|c| f(&c))))
    };
    let mut rows: Vec<(String, String, Cell<'_>)> = vec![
        (
            "confidence with 50 % classified".into(),
            pct(r.thesis.confidence_at_half_classified),
            Box::new(|run| pct_opt(run.confidence_at_half_classified)),
        ),
        (
            "classified at ≥ 92 % confidence".into(),
            "50 %".into(),
            Box::new(|run| pct_opt(run.classified_at_92pct_confidence)),
        ),
        (
            "accuracy, all classified".into(),
            "—".into(),
            Box::new(|run| pct(run.accuracy_all_classified)),
        ),
        (
            "rock: %TP at %FP ≤ 1 %".into(),
            "> 50 %".into(),
            tp_at("rock", |c| c.tp_at_fp_1pct),
        ),
        (
            "beach grass: %TP at %FP ≤ 3 %".into(),
            "≈ 50 %".into(),
            tp_at("beach_grass", |c| c.tp_at_fp_3pct),
        ),
        (
            "sand: %TP at %FP ≤ 5 %".into(),
            "≈ 50 %".into(),
            tp_at("sand", |c| c.tp_at_fp_5pct),
        ),
        (
            "rock: %TP, nothing unclassified".into(),
            pct(r.thesis.tp_at_end_rock_grass[0]),
            tp_at("rock", |c| c.tp_at_end),
        ),
        (
            "beach grass: %TP, nothing unclassified".into(),
            pct(r.thesis.tp_at_end_rock_grass[1]),
            tp_at("beach_grass", |c| c.tp_at_end),
        ),
        (
            "sand: %TP, nothing unclassified".into(),
            "—".into(),
            tp_at("sand", |c| c.tp_at_end),
        ),
        (
            "5.1.2.2: patches labelled by agreement (agreed / observed)".into(),
            "—".into(),
            Box::new(|run| format!("{} / {}", run.patch_labels.agreed, run.patch_labels.patches)),
        ),
        (
            "5.1.2.2: accuracy of segments on agreed patches".into(),
            "—".into(),
            Box::new(|run| pct_opt(run.patch_labels.accuracy_on_agreed)),
        ),
    ];
    for class in &r.classes {
        rows.push((
            format!("{class}: AUC, one-vs-rest on P(class)"),
            "—".into(),
            Box::new(move |run| {
                by_class(run, class).map_or("—".into(), |c| format!("{:.3}", c.auc))
            }),
        ));
    }
    let mut header = vec!["result".to_string(), "thesis".to_string()];
    header.extend(
        r.runs
            .iter()
            .map(|run| format!("ours, {} (C={}, γ={:e})", run.name, run.c, run.gamma)),
    );
    let mut table = ThesisTable::new(&header);
    for (name, thesis, ours) in &rows {
        table.row(
            [name.clone(), thesis.clone()]
                .into_iter()
                .chain(r.runs.iter().map(ours)),
        );
    }
    s.push_str(&table.markdown());
    if let Some(t) = &r.tuning {
        let _ = writeln!(
            s,
            "\nRe-tuning: {}-fold grid search on the separate traverse `{}` ({} labelled segments): best C = {}, γ = {:e} ({} cross-validated accuracy); the thesis's C = 100, γ = 5e-5 scored {} there.",
            r.config.grid_folds,
            t.traverse,
            t.segments,
            t.best_c,
            t.best_gamma,
            pct(t.best_accuracy),
            t.cells
                .iter()
                .find(|c| c[0] == THESIS_C && c[1] == THESIS_GAMMA)
                .map_or("— (not in the grid)".to_string(), |c| pct(c[2]))
        );
    }
    if let Some(p) = &r.pca {
        let pcts = |v: &[f64]| v.iter().map(|x| pct(*x)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            s,
            "\nFig. 2-5 PCA: the first four components explain {} of the feature variance; the class explains {} of each component's variance, the traverse (data set) {}.",
            pcts(&p.explained),
            pcts(&p.class_eta2),
            pcts(&p.traverse_eta2)
        );
    }
    let failed: Vec<&String> = r
        .runs
        .iter()
        .flat_map(|run| run.failed_folds.iter())
        .collect();
    if !failed.is_empty() || !r.warnings.is_empty() {
        let _ = writeln!(s, "\n## Warnings\n");
        for w in failed.into_iter().chain(r.warnings.iter()) {
            let _ = writeln!(s, "* {w}");
        }
    }
    let _ = writeln!(
        s,
        "\nFigures: `fig2-4_roc.png`, `fig2-4_classified_vs_confidence.png`, `fig2-5_pca.png`, `fig2-5_pca_by_traverse.png`. Data: `vibration.json`."
    );
    s
}
