//! Experiment `borealtc`: the Chapter 2 vibration classifier (2.1.2, Fig.
//! 2-4) on a real robot's recordings.
//!
//! * Data: any folder laid out like BorealTC (LaRocque et al., IROS 2024;
//!   CC0) — one sub-folder per terrain, runs as `imu_XX.csv` / `pro_XX.csv`
//!   pairs — imported with a mapping (`examples/mappings/borealtc.toml` by
//!   default) through `terra_import`: terrains come from the folder names
//!   (sensor-side hand labels), rates from the time columns. Runs the import
//!   cannot use (e.g. a missing IMU file) are reported and skipped.
//! * Windows: consecutive non-overlapping windows of [`BorealTcConfig::window_s`]
//!   of the vibration stream, never across a recorder gap (a step longer
//!   than [`terra_import::GAP_FACTOR`] median steps) or a missing value, and
//!   only where one annotation covers the whole window.
//! * Features — the thesis's algorithm, on real sensors: the log-PSD
//!   vibration features of 2.1.2.1 per channel (each channel's mean
//!   removed, `nfft` the next power of two of the window, 0 to Nyquist),
//!   concatenated; with motor channels also the torque statistics of 2.2.2.2
//!   (mean, std, max, min, range) of each motor-current and wheel-speed
//!   channel over the same window. Features are standardized with the
//!   training fold's mean and standard deviation.
//! * Channel sets compared ([`ChannelSet`]): vertical acceleration only,
//!   all IMU axes, IMU + motor current and wheel speed.
//! * Classifier: RBF C-SVC with probabilities (as 2.1.2.2); C and gamma by
//!   grid search on the **training folds only**, with run-grouped inner
//!   folds.
//! * Scoring: **run-grouped** k-fold cross-validation (no run in both a
//!   training and a test fold), runs dealt to folds per terrain; per-fold
//!   accuracy with a 95 % t interval, per-class %TP, balanced accuracy, the
//!   pooled confusion matrix and the per-class ROC of Fig. 2-4 (the
//!   "unclassified below a threshold" sweep).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ndarray::Array2;
use serde::Serialize;
use terra_core::learn::argmax;
use terra_import::{ImportedRun, Mapping, import_runs};
use terra_learn::metrics::{
    ConfusionMatrix, RocCurve, mean_confidence_interval, roc_one_vs_rest, roc_unclassified_sweep,
};
use terra_learn::svm::{Candidate, NestedOutcome, NestedSearch, grouped_folds, nested_grouped_cv};
use terra_log::SensorLog;
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
pub use terra_system::windows::{ChannelSet, RunSummary};
use terra_system::windows::{LabelledWindows, WindowError};

use crate::error::{EvalError, Result};
use crate::vibration::RocXY;
use terra_report::output::OutputDir;
use terra_report::plot::{Axes, RocSeries, Series, confusion_matrix, draw_class_roc, line_chart};
use terra_report::table::ThesisTable;

/// Experiment name (CLI and default output folder).
pub const NAME: &str = "borealtc";

/// Where the data set is looked for by default (relative to the project root).
pub const DEFAULT_DATA_DIR: &str = "../shared/data/borealtc";

/// The BorealTC import mapping shipped with terralearn, used when no
/// `--mapping` is given.
pub const DEFAULT_MAPPING: &str = include_str!("../../../examples/mappings/borealtc.toml");

/// Where to get the data when it is absent.
pub const DATA_HINT: &str = "BorealTC (CC0) is in the repository norlab-ulaval/BorealTC, folder data/borealtc \
     (git clone https://github.com/norlab-ulaval/BorealTC); pass its path with --data DIR";

/// The three channel sets of the issue: vertical acceleration
/// (`accel_z`), all IMU channels, IMU + motor current and wheel speed.
pub fn standard_channel_sets() -> Vec<ChannelSet> {
    vec![
        ChannelSet {
            name: "accel_z".into(),
            vibration: Some(vec!["accel_z".into()]),
            motor: false,
        },
        ChannelSet {
            name: "imu".into(),
            vibration: None,
            motor: false,
        },
        ChannelSet {
            name: "imu+motor".into(),
            vibration: None,
            motor: true,
        },
    ]
}

/// How the FFT length of the vibration features follows the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NfftRule {
    /// The next power of two of the window ([`VibrationFeatureConfig::for_sensor`]):
    /// the finest bin spacing, bins correlated over the Welch resolution.
    Segment,
    /// The next power of two of the Welch sub-window (`2/9` of the window,
    /// MATLAB's eight-segment default): bins about as wide as the
    /// resolution, four to eight times fewer features.
    Subwindow,
}

impl NfftRule {
    /// The FFT length for a window of `segment_len` samples.
    pub fn nfft(self, segment_len: usize) -> usize {
        match self {
            NfftRule::Segment => segment_len.max(2).next_power_of_two(),
            NfftRule::Subwindow => (segment_len * 2 / 9).max(2).next_power_of_two(),
        }
    }
}

/// How the features are scaled after standardization (each feature to
/// zero mean and unit variance on the training fold).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BlockWeighting {
    /// Every feature counts the same (the thesis: one feature vector).
    PerFeature,
    /// The motor block (20 statistics) is scaled so its total variance
    /// equals the vibration block's (hundreds of PSD bins), so the RBF
    /// distance hears both sensors alike.
    EqualBlocks,
}

/// Settings of the experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BorealTcConfig {
    /// The data folder (one sub-folder per terrain).
    pub data_dir: PathBuf,
    /// Import mapping file; `None` = [`DEFAULT_MAPPING`].
    pub mapping: Option<PathBuf>,
    /// Window length, s.
    pub window_s: f64,
    /// Outer (scoring) folds, run-grouped.
    pub folds: usize,
    /// Inner (grid-search) folds, run-grouped, inside the training folds.
    pub inner_folds: usize,
    /// C values of the grid search.
    pub grid_c: Vec<f64>,
    /// Gamma values of the grid search, as multiples of `1 / n_features`
    /// (features are standardized, so `1 / n` is LIBSVM's default scale).
    pub grid_gamma_per_feature: Vec<f64>,
    /// FFT lengths tried, chosen per fold with C and gamma on the training
    /// runs only.
    pub nfft_rules: Vec<NfftRule>,
    /// How the motor block is weighted against the vibration block (sets
    /// with motor channels), chosen per fold like nfft.
    pub block_weightings: Vec<BlockWeighting>,
    /// Seed of the fold assignment and the SVM probability folds.
    pub seed: u64,
    /// Channel sets compared.
    pub channel_sets: Vec<ChannelSet>,
    /// Draw progress bars on stderr.
    #[serde(skip)]
    pub progress: bool,
}

impl Default for BorealTcConfig {
    fn default() -> Self {
        BorealTcConfig {
            data_dir: PathBuf::from(DEFAULT_DATA_DIR),
            mapping: None,
            window_s: 2.0,
            folds: 5,
            inner_folds: 3,
            grid_c: vec![1.0, 10.0, 100.0],
            grid_gamma_per_feature: vec![0.25, 1.0, 4.0],
            nfft_rules: vec![NfftRule::Segment, NfftRule::Subwindow],
            // EqualBlocks as a second candidate was never chosen by the
            // inner folds on BorealTC (and left the outer scores unchanged);
            // give it in `block_weightings` to try it on other data.
            block_weightings: vec![BlockWeighting::PerFeature],
            seed: 1,
            channel_sets: standard_channel_sets(),
            progress: true,
        }
    }
}

impl BorealTcConfig {
    /// A seconds-long configuration for tests (e.g. on the committed
    /// excerpt): 1 s windows, 2 outer and 2 inner folds, a 2 x 1 grid.
    pub fn tiny(data_dir: &Path) -> Self {
        BorealTcConfig {
            data_dir: data_dir.to_owned(),
            window_s: 1.0,
            folds: 2,
            inner_folds: 2,
            grid_c: vec![1.0, 10.0],
            grid_gamma_per_feature: vec![1.0],
            nfft_rules: vec![NfftRule::Segment],
            block_weightings: vec![BlockWeighting::PerFeature],
            progress: false,
            ..BorealTcConfig::default()
        }
    }

    fn check(&self) -> Result<()> {
        let bad = |m: String| Err(EvalError::Config(m));
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return bad(format!("window_s must be positive, got {}", self.window_s));
        }
        if self.folds < 2 || self.inner_folds < 2 {
            return bad("folds and inner_folds must be at least 2".into());
        }
        if self.grid_c.is_empty() || self.grid_gamma_per_feature.is_empty() {
            return bad("the grid needs at least one C and one gamma".into());
        }
        if self
            .grid_c
            .iter()
            .chain(&self.grid_gamma_per_feature)
            .any(|v| !(v.is_finite() && *v > 0.0))
        {
            return bad("grid values must be positive".into());
        }
        if self.channel_sets.is_empty() {
            return bad("at least one channel set is needed".into());
        }
        if self.nfft_rules.is_empty() || self.block_weightings.is_empty() {
            return bad("at least one nfft rule and one block weighting are needed".into());
        }
        Ok(())
    }
}

/// Per terrain: runs, windows, time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TerrainSummary {
    /// Terrain name.
    pub terrain: String,
    /// Runs with at least one window.
    pub runs: usize,
    /// Windows.
    pub windows: usize,
    /// Recorded time in windows, s.
    pub windowed_s: f64,
}

/// Results of one class for one channel set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassResult {
    /// Terrain.
    pub class: String,
    /// Test windows of this class (pooled over folds).
    pub n: usize,
    /// Pooled %TP (recall), fraction.
    pub tp_rate: f64,
    /// Mean over folds holding the class, with its 95 % t interval
    /// (`None` for fewer than two such folds).
    pub tp_rate_ci: Option<[f64; 3]>,
    /// Area under the one-vs-rest ROC of this class's probability (the
    /// Fig. 2-4 sweep below ends before (1, 1), so its area is not a score).
    pub auc: Option<f64>,
    /// The Fig. 2-4 ROC ("unclassified below a threshold" sweep).
    pub roc: Vec<RocXY>,
}

/// Results of one channel set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetResult {
    /// The channel set.
    pub set: ChannelSet,
    /// Features per window with the first nfft rule.
    pub n_features: usize,
    /// Accuracy per outer fold.
    pub fold_accuracy: Vec<f64>,
    /// Mean fold accuracy and its 95 % t interval `[mean, lower, upper]`.
    pub mean_accuracy: [f64; 3],
    /// Pooled accuracy (all test windows).
    pub pooled_accuracy: f64,
    /// Mean of the per-class pooled %TP (balanced accuracy).
    pub balanced_accuracy: f64,
    /// `(C, gamma)` chosen on each fold's training runs.
    pub chosen: Vec<(f64, f64)>,
    /// FFT length chosen on each fold's training runs.
    pub chosen_nfft: Vec<usize>,
    /// Block weighting chosen on each fold's training runs.
    pub chosen_weighting: Vec<BlockWeighting>,
    /// Features per window for each nfft rule of the config.
    pub n_features_per_rule: Vec<usize>,
    /// Inner cross-validated accuracy of each chosen cell.
    pub chosen_inner_accuracy: Vec<f64>,
    /// Pooled confusion counts `[true][predicted]`, class order of the report.
    pub confusion: Vec<Vec<usize>>,
    /// Per class.
    pub per_class: Vec<ClassResult>,
    /// Windows left unclassified below a probability threshold (2.1.4):
    /// `(fraction classified, accuracy of the classified)` as the
    /// threshold on the most probable class's probability rises.
    pub coverage: Vec<(f64, f64)>,
}

/// Published numbers to set beside ours, with their protocol.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PublishedResult {
    /// Model.
    pub model: &'static str,
    /// Accuracy, fraction.
    pub accuracy: f64,
    /// Where it was found.
    pub source: &'static str,
}

/// BorealTC's published accuracies on BorealTC (5 classes), read from the
/// authors' repository norlab-ulaval/BorealTC (`metrics/husky/*.dat`, the
/// project page's table). Their protocol differs from ours: see
/// [`PUBLISHED_PROTOCOL`].
pub const PUBLISHED: [PublishedResult; 3] = [
    PublishedResult {
        model: "CNN (multi-channel spectrogram)",
        accuracy: 0.9396,
        source: "norlab-ulaval/BorealTC metrics/husky/CNN-1700-hamming.dat",
    },
    PublishedResult {
        model: "Mamba",
        accuracy: 0.9368,
        source: "norlab-ulaval/BorealTC metrics/husky/mamba-1700-optim2.dat",
    },
    PublishedResult {
        model: "SVM (4 moments per channel, polynomial kernel; repository baseline)",
        accuracy: 0.7804,
        source: "norlab-ulaval/BorealTC metrics/husky/SVM-1700-raw.dat",
    },
];

/// How the published numbers were obtained (from the authors' code).
pub const PUBLISHED_PROTOCOL: &str = "BorealTC's numbers: 5-fold StratifiedKFold over 5 s partitions of the runs, \
     **not grouped by run** (windows of the same run are in training and test folds); 1.7 s windows \
     overlapping inside each partition with a per-class stride so every class has about the same number \
     of windows (test folds oversampled too); accuracy pooled over folds; IMU (6 axes, 100 Hz) + motor \
     current and wheel speed (6.5 Hz); MIXED excluded. Ours: folds by run (no run in training and test), \
     non-overlapping windows at the natural class distribution, mean of fold accuracies with a t interval.";

/// The report (also written as JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BorealTcReport {
    /// Settings.
    pub config: BorealTcConfig,
    /// Class order of every table.
    pub classes: Vec<String>,
    /// Vibration rate found in the data, Hz.
    pub vibration_rate_hz: f64,
    /// Samples per window.
    pub window_samples: usize,
    /// Per run.
    pub runs: Vec<RunSummary>,
    /// Per terrain.
    pub terrains: Vec<TerrainSummary>,
    /// Runs the import skipped, with the reason.
    pub skipped_runs: Vec<String>,
    /// Per channel set.
    pub sets: Vec<SetResult>,
    /// Published numbers.
    pub published: Vec<PublishedResult>,
    /// Their protocol.
    pub published_protocol: &'static str,
    /// Problems worth knowing (skipped runs, classes missing from folds).
    pub warnings: Vec<String>,
}

/// The imported runs and their windows.
struct Data {
    runs: Vec<ImportedRun>,
    cut: LabelledWindows,
    skipped: Vec<String>,
    warnings: Vec<String>,
}

impl Data {
    /// `(name, log)` of every imported run, as [`LabelledWindows`] takes them.
    fn logs(&self) -> Vec<(&str, &SensorLog)> {
        self.runs
            .iter()
            .map(|r| (r.files.name.as_str(), &r.log))
            .collect()
    }
}

fn load(config: &BorealTcConfig) -> Result<Data> {
    if !config.data_dir.is_dir() {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: format!(
                "data folder {} not found. {DATA_HINT}",
                config.data_dir.display()
            ),
        });
    }
    let mapping = match &config.mapping {
        Some(p) => Mapping::from_file(p),
        None => Mapping::from_toml(
            DEFAULT_MAPPING,
            Path::new("examples/mappings/borealtc.toml"),
        ),
    }
    .map_err(|e| EvalError::learn("reading the import mapping", e))?;
    let outcome = import_runs(&mapping, std::slice::from_ref(&config.data_dir))
        .map_err(|e| EvalError::learn("importing the recordings", e))?;
    let mut skipped: Vec<String> = outcome
        .skipped
        .iter()
        .map(|s| format!("{}: {}", s.files.name, s.reason))
        .collect();
    let runs = outcome.runs;
    let logs: Vec<(&str, &SensorLog)> = runs
        .iter()
        .map(|r| (r.files.name.as_str(), &r.log))
        .collect();
    let any_motor = config.channel_sets.iter().any(|s| s.motor);
    let cut =
        match LabelledWindows::cut(&logs, config.window_s, terra_import::GAP_FACTOR, any_motor) {
            Ok(cut) => cut,
            Err(WindowError::NoVibration { skipped: s }) => {
                skipped.extend(s);
                return Err(EvalError::NoData {
                    experiment: NAME,
                    reason: format!(
                        "no run with a vibration stream in {} ({} skipped: {})",
                        config.data_dir.display(),
                        skipped.len(),
                        skipped.join("; ")
                    ),
                });
            }
            Err(e) => return Err(EvalError::Config(e.to_string())),
        };
    skipped.extend(cut.skipped.iter().cloned());
    let mut warnings = Vec::new();
    if !skipped.is_empty() {
        warnings.push(format!(
            "{} run(s) skipped: {}",
            skipped.len(),
            skipped.join("; ")
        ));
    }
    Ok(Data {
        runs,
        cut,
        skipped,
        warnings,
    })
}

/// Fraction classified and accuracy of the classified as the threshold on
/// the top probability sweeps the observed values (highest first), thinned
/// to at most about 200 points.
fn coverage_curve(probabilities: ndarray::ArrayView2<'_, f64>, labels: &[i32]) -> Vec<(f64, f64)> {
    let mut top: Vec<(f64, bool)> = probabilities
        .outer_iter()
        .zip(labels)
        .map(|(row, &y)| {
            let (best, p) = argmax(row.iter().copied()).unwrap_or((0, f64::NAN));
            (p, best as i32 == y)
        })
        .collect();
    top.sort_by(|a, b| b.0.total_cmp(&a.0));
    let n = top.len();
    let step = n.div_ceil(200).max(1);
    let mut out = Vec::new();
    let mut correct = 0usize;
    for (k, &(_, ok)) in top.iter().enumerate() {
        correct += usize::from(ok);
        if (k + 1) % step == 0 || k + 1 == n {
            out.push(((k + 1) as f64 / n as f64, correct as f64 / (k + 1) as f64));
        }
    }
    out
}

/// How long reading a data set and computing its features takes
/// ([`time_import_and_features`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedReport {
    /// Runs imported.
    pub runs: usize,
    /// Seconds of recording in those runs.
    pub recorded_s: f64,
    /// Windows cut.
    pub windows: usize,
    /// Wall time of import + windowing, s.
    pub import_s: f64,
    /// Per channel set: name, features per window, wall time of its features, s.
    pub features: Vec<(String, usize, f64)>,
}

/// Import the data set of `config`, cut its windows and compute the
/// features of every channel set (first nfft rule), timing each step: the
/// speed check of issue 12 (`cargo run --release -p terra_eval --example
/// borealtc_speed`).
///
/// # Errors
/// As [`run`].
pub fn time_import_and_features(config: &BorealTcConfig) -> Result<SpeedReport> {
    config.check()?;
    let started = std::time::Instant::now();
    let data = load(config)?;
    let import_s = started.elapsed().as_secs_f64();
    let rule = config.nfft_rules[0];
    let mut c = VibrationFeatureConfig::for_sensor(data.cut.rate_hz, config.window_s);
    c.segment_len = data.cut.segment_len;
    c.nfft = rule.nfft(data.cut.segment_len);
    let vib = VibrationFeatures::new(c)
        .map_err(|e| EvalError::learn("planning the vibration features", e))?;
    let mut features = Vec::new();
    for set in &config.channel_sets {
        let t = std::time::Instant::now();
        let x = feature_matrix(&data, set, &vib)?;
        features.push((set.name.clone(), x.ncols(), t.elapsed().as_secs_f64()));
    }
    Ok(SpeedReport {
        runs: data.cut.used.len(),
        recorded_s: data.cut.summaries.iter().map(|r| r.duration_s).sum(),
        windows: data.cut.windows.len(),
        import_s,
        features,
    })
}

/// The feature matrix of every window for channel set `set`.
fn feature_matrix(data: &Data, set: &ChannelSet, vib: &VibrationFeatures) -> Result<Array2<f64>> {
    data.cut
        .feature_matrix(&data.logs(), set, vib)
        .map_err(|e| EvalError::Config(e.to_string()))
}

/// Run the experiment on the data folder of `config`.
///
/// # Errors
/// [`EvalError::NoData`] when the folder is missing (with where to get the
/// data) or holds no usable run; configuration and learning errors.
pub fn run(config: &BorealTcConfig) -> Result<BorealTcReport> {
    config.check()?;
    let data = load(config)?;
    let mut warnings = data.warnings.clone();
    let k = data.cut.classes.len();
    if k < 2 {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: format!(
                "need at least two annotated terrains, found {:?}",
                data.cut.classes
            ),
        });
    }
    let extractors: Vec<VibrationFeatures> = config
        .nfft_rules
        .iter()
        .map(|rule| {
            let mut c = VibrationFeatureConfig::for_sensor(data.cut.rate_hz, config.window_s);
            c.segment_len = data.cut.segment_len;
            c.nfft = rule.nfft(data.cut.segment_len);
            VibrationFeatures::new(c)
        })
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| EvalError::learn("planning the vibration features", e))?;
    let labels: Vec<i32> = data.cut.windows.iter().map(|w| w.class as i32).collect();
    let groups: Vec<usize> = data.cut.windows.iter().map(|w| w.run).collect();
    let outer = grouped_folds(&groups, &labels, config.folds, config.seed)
        .map_err(|e| EvalError::learn("assigning runs to folds", e))?;
    for (c, name) in data.cut.classes.iter().enumerate() {
        let runs: std::collections::BTreeSet<usize> = data
            .cut
            .windows
            .iter()
            .filter(|w| w.class == c)
            .map(|w| w.run)
            .collect();
        if runs.len() < config.folds {
            warnings.push(format!(
                "terrain {name} has {} run(s) with windows, fewer than {} folds: some test folds lack it",
                runs.len(),
                config.folds
            ));
        }
        if runs.len() < 2 {
            warnings.push(format!(
                "terrain {name} has one run: when it is tested, no training run has it"
            ));
        }
    }

    let total = (config.channel_sets.len() * config.folds) as u64;
    let bar = terra_report::progress::bar(total, "borealtc folds", config.progress);
    let mut sets = Vec::new();
    for set in &config.channel_sets {
        let matrices: Vec<Array2<f64>> = extractors
            .iter()
            .map(|vib| feature_matrix(&data, set, vib))
            .collect::<Result<_>>()?;
        let dims: Vec<usize> = matrices.iter().map(Array2::ncols).collect();
        // Candidates: every nfft rule with every block weighting (only
        // per-feature without a motor block). `weights[j]` scales feature j.
        let mut variants: Vec<(usize, BlockWeighting, Vec<f64>)> = Vec::new();
        for (r, x) in matrices.iter().enumerate() {
            let n_vib = data
                .cut
                .vibration_channel_count(&data.logs(), set)
                .ok_or_else(|| EvalError::Config("no run with a vibration stream".into()))?
                * extractors[r].feature_count();
            let n_motor = x.ncols().saturating_sub(n_vib);
            for &bw in &config.block_weightings {
                let w = match bw {
                    BlockWeighting::PerFeature => 1.0,
                    BlockWeighting::EqualBlocks if n_motor > 0 => {
                        (n_vib as f64 / n_motor as f64).sqrt()
                    }
                    BlockWeighting::EqualBlocks => continue,
                };
                let weights = (0..x.ncols())
                    .map(|j| if j < n_vib { 1.0 } else { w })
                    .collect();
                variants.push((r, bw, weights));
            }
        }
        let candidates: Vec<Candidate<'_>> = variants
            .iter()
            .map(|(r, _, weights)| Candidate {
                x: matrices[*r].view(),
                weights,
            })
            .collect();
        let class_ids: Vec<i32> = (0..k as i32).collect();
        let search = NestedSearch {
            c_values: &config.grid_c,
            gamma_per_feature: &config.grid_gamma_per_feature,
            inner_folds: config.inner_folds,
            seed: config.seed,
        };
        let nested = nested_grouped_cv(
            &candidates,
            &labels,
            &groups,
            &outer,
            config.folds,
            &class_ids,
            &search,
            |_| bar.inc(1),
        )
        .map_err(|e| EvalError::learn("nested cross-validation", e))?;
        let NestedOutcome {
            predicted,
            probabilities,
            choices,
        } = nested;
        let mut fold_accuracy = Vec::new();
        let mut per_fold_tp: Vec<Vec<f64>> = vec![Vec::new(); k];
        // Labels and predictions are class indices 0..k.
        let confusion_of = |rows: &mut dyn Iterator<Item = usize>| {
            ConfusionMatrix::from_pairs(
                k,
                rows.map(|i| (labels[i] as usize, usize::try_from(predicted[i]).ok())),
            )
        };
        for f in 0..config.folds {
            let fold = confusion_of(&mut (0..labels.len()).filter(|&i| outer[i] == f));
            fold_accuracy.push(fold.accuracy().unwrap_or(0.0));
            for (c, tp) in per_fold_tp.iter_mut().enumerate() {
                tp.extend(fold.recall(c));
            }
        }
        let chosen = choices.iter().map(|c| (c.cell.c, c.cell.gamma)).collect();
        let chosen_inner = choices.iter().map(|c| c.cell.accuracy).collect();
        let chosen_nfft = choices
            .iter()
            .map(|c| extractors[variants[c.candidate].0].config().nfft)
            .collect();
        let chosen_weighting = choices.iter().map(|c| variants[c.candidate].1).collect();
        let confusion = confusion_of(&mut (0..labels.len()));
        let rocs = roc_unclassified_sweep(probabilities.view(), &labels, &class_ids).ok();
        let one_vs_rest = roc_one_vs_rest(probabilities.view(), &labels, &class_ids).ok();
        let per_class: Vec<ClassResult> = (0..k)
            .map(|c| {
                let curve: Option<&RocCurve> = rocs.as_ref().map(|r| &r[c]);
                ClassResult {
                    class: data.cut.classes[c].clone(),
                    n: confusion.positives(c),
                    tp_rate: confusion.recall(c).unwrap_or(0.0),
                    tp_rate_ci: mean_confidence_interval(&per_fold_tp[c], 0.95)
                        .ok()
                        .map(|ci| [ci.estimate, ci.lower, ci.upper]),
                    auc: one_vs_rest.as_ref().map(|r| r[c].auc()),
                    roc: curve
                        .map(|r| r.points.iter().map(RocXY::from).collect())
                        .unwrap_or_default(),
                }
            })
            .collect();
        let ci = mean_confidence_interval(&fold_accuracy, 0.95)
            .map(|ci| [ci.estimate, ci.lower, ci.upper])
            .unwrap_or([f64::NAN; 3]);
        let coverage = coverage_curve(probabilities.view(), &labels);
        sets.push(SetResult {
            coverage,
            set: set.clone(),
            n_features: dims[0],
            n_features_per_rule: dims,
            chosen_nfft,
            chosen_weighting,
            fold_accuracy,
            mean_accuracy: ci,
            pooled_accuracy: confusion.accuracy().unwrap_or(0.0),
            balanced_accuracy: confusion.balanced_accuracy().unwrap_or(0.0),
            chosen,
            chosen_inner_accuracy: chosen_inner,
            confusion: confusion.decided_rows(),
            per_class,
        });
    }
    bar.finish_and_clear();

    let mut terrains: Vec<TerrainSummary> = data
        .cut
        .classes
        .iter()
        .map(|c| TerrainSummary {
            terrain: c.clone(),
            runs: 0,
            windows: 0,
            windowed_s: 0.0,
        })
        .collect();
    let mut runs_of: BTreeMap<usize, std::collections::BTreeSet<usize>> = BTreeMap::new();
    for w in &data.cut.windows {
        terrains[w.class].windows += 1;
        terrains[w.class].windowed_s += config.window_s;
        runs_of.entry(w.class).or_default().insert(w.run);
    }
    for (c, r) in runs_of {
        terrains[c].runs = r.len();
    }
    Ok(BorealTcReport {
        config: config.clone(),
        classes: data.cut.classes.clone(),
        vibration_rate_hz: data.cut.rate_hz,
        window_samples: data.cut.segment_len,
        runs: data.cut.summaries,
        terrains,
        skipped_runs: data.skipped,
        sets,
        published: PUBLISHED.to_vec(),
        published_protocol: PUBLISHED_PROTOCOL,
        warnings,
    })
}

/// Write the report: `borealtc.json`, `borealtc.md`, and per channel set
/// `confusion_<set>.png` and `fig2-4_roc_<set>.png`.
///
/// # Errors
/// Writing or drawing failed.
pub fn write(report: &BorealTcReport, out: &mut OutputDir) -> Result<()> {
    out.write_json("borealtc.json", report)?;
    out.write_text("borealtc.md", &markdown(report))?;
    let classes: Vec<&str> = report.classes.iter().map(String::as_str).collect();
    for set in &report.sets {
        let tag = set.set.name.replace('+', "_");
        confusion_matrix(
            &out.file(&format!("confusion_{tag}.png")),
            &format!(
                "BorealTC, {}: run-grouped {}-fold CV, accuracy {:.1} %",
                set.set.name,
                report.config.folds,
                100.0 * set.mean_accuracy[0]
            ),
            &classes,
            &set.confusion,
        )?;
        let roc: Vec<RocSeries> = set
            .per_class
            .iter()
            .filter(|c| !c.roc.is_empty())
            .map(|c| RocSeries {
                class: c.class.clone(),
                points: c.roc.iter().map(|p| (p.fp, p.tp)).collect(),
            })
            .collect();
        draw_class_roc(
            &out.file(&format!("fig2-4_roc_{tag}.png")),
            &format!(
                "Fig. 2-4 on BorealTC ({}): per-class ROC, unclassified below a threshold",
                set.set.name
            ),
            &roc,
            &classes,
            true,
        )?;
    }
    let series: Vec<Series> = report
        .sets
        .iter()
        .enumerate()
        .map(|(i, set)| Series {
            name: format!(
                "{} ({:.1} % at 100 %)",
                set.set.name,
                100.0 * set.pooled_accuracy
            ),
            color: 2 + i,
            points: set
                .coverage
                .iter()
                .map(|&(f, a)| (100.0 * f, 100.0 * a))
                .collect(),
            is_secondary: false,
        })
        .collect();
    line_chart(
        &out.file("fig2-4_classified_vs_accuracy.png"),
        &Axes {
            title: "BorealTC: windows classified vs accuracy of the classified (threshold sweep)"
                .into(),
            x_desc: "% of windows classified".into(),
            y_desc: "% of classified windows correct".into(),
            x: (0.0, 100.0),
            y: (50.0, 100.0),
        },
        &series,
        false,
    )?;
    Ok(())
}

/// `mean [lower, upper]` in %, the interval clipped to [0, 100] (a t
/// interval of a proportion can overshoot).
fn ci_text(ci: Option<[f64; 3]>) -> String {
    ci.map_or_else(
        || "-".to_owned(),
        |[m, lo, hi]| {
            let p = |v: f64| (100.0 * v).clamp(0.0, 100.0);
            format!("{:.1} [{:.1}, {:.1}]", 100.0 * m, p(lo), p(hi))
        },
    )
}

/// The report as markdown: data, channel sets compared, per-class %TP of
/// each set, the published numbers with the protocol differences.
pub fn markdown(r: &BorealTcReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Chapter 2 vibration classifier on BorealTC (real robot data)\n"
    );
    let _ = writeln!(
        s,
        "Data: `{}` — {} runs used, {} skipped; vibration at {:.1} Hz, {:.2} s windows ({} samples, non-overlapping, never across a gap); run-grouped {}-fold cross-validation (no run in both training and test), C and gamma chosen by a {}-fold run-grouped grid search on the training folds only.\n",
        r.config.data_dir.display(),
        r.runs.iter().filter(|x| x.windows > 0).count(),
        r.skipped_runs.len(),
        r.vibration_rate_hz,
        r.config.window_s,
        r.window_samples,
        r.config.folds,
        r.config.inner_folds
    );
    let mut terrains = ThesisTable::new(&["terrain", "runs", "windows", "time in windows (s)"]);
    terrains.align_right(1..4);
    for t in &r.terrains {
        terrains.row([
            t.terrain.clone(),
            t.runs.to_string(),
            t.windows.to_string(),
            format!("{:.0}", t.windowed_s),
        ]);
    }
    s.push_str(&terrains.markdown());
    let _ = writeln!(s, "\n## Channel sets\n");
    let mut sets = ThesisTable::new(&[
        "channels",
        "features (per nfft rule)",
        "accuracy, mean of folds [95 % CI] (%)",
        "pooled (%)",
        "balanced (%)",
        "(nfft[, eq = equal blocks], C, gamma) chosen per fold",
    ]);
    sets.align_right(1..5);
    for set in &r.sets {
        let chosen: Vec<String> = set
            .chosen
            .iter()
            .zip(&set.chosen_nfft)
            .zip(&set.chosen_weighting)
            .map(|(((c, g), n), w)| {
                let w = match w {
                    BlockWeighting::PerFeature => "",
                    BlockWeighting::EqualBlocks => ", eq",
                };
                format!("({n}{w}, {c}, {g:.2e})")
            })
            .collect();
        let dims: Vec<String> = set
            .n_features_per_rule
            .iter()
            .map(usize::to_string)
            .collect();
        sets.row([
            set.set.name.clone(),
            dims.join(" / "),
            ci_text(Some(set.mean_accuracy)),
            format!("{:.1}", 100.0 * set.pooled_accuracy),
            format!("{:.1}", 100.0 * set.balanced_accuracy),
            chosen.join(" "),
        ]);
    }
    s.push_str(&sets.markdown());
    let _ = writeln!(
        s,
        "\nLeaving the least confident windows unclassified (2.1.4; thesis: 50 % classified at 92 % on its vibration data):"
    );
    for set in &r.sets {
        if let Some(&(f, a)) = set.coverage.iter().find(|p| p.0 >= 0.5) {
            let _ = writeln!(
                s,
                "* {}: {:.1} % of the windows classified, {:.1} % of them correctly",
                set.set.name,
                100.0 * f,
                100.0 * a
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Per-class %TP (pooled; mean of folds [95 % CI]) and one-vs-rest ROC area of P(class)\n"
    );
    let mut header = vec!["terrain".to_owned(), "windows".to_owned()];
    for set in &r.sets {
        header.push(format!("{} %TP", set.set.name));
        header.push(format!("{} AUC", set.set.name));
    }
    let mut per_class = ThesisTable::new(&header);
    per_class.align_right(1..header.len());
    for (c, class) in r.classes.iter().enumerate() {
        let n = r.sets.first().map_or(0, |x| x.per_class[c].n);
        let mut cells = vec![class.clone(), n.to_string()];
        for set in &r.sets {
            let pc = &set.per_class[c];
            cells.push(format!(
                "{:.1} ({})",
                100.0 * pc.tp_rate,
                ci_text(pc.tp_rate_ci)
            ));
            cells.push(pc.auc.map_or_else(|| "-".to_owned(), |a| format!("{a:.3}")));
        }
        per_class.row(cells);
    }
    s.push_str(&per_class.markdown());
    let _ = writeln!(
        s,
        "\n## Published results on BorealTC (different protocol)\n"
    );
    let mut published = ThesisTable::new(&["model", "accuracy (%)", "source"]);
    published.align_right([1]);
    for p in &r.published {
        published.row([
            p.model.to_string(),
            format!("{:.2}", 100.0 * p.accuracy),
            p.source.to_string(),
        ]);
    }
    s.push_str(&published.markdown());
    let _ = writeln!(s, "\n{}\n", r.published_protocol);
    if !r.warnings.is_empty() {
        let _ = writeln!(s, "## Warnings\n");
        for w in &r.warnings {
            let _ = writeln!(s, "* {w}");
        }
    }
    s
}
