//! What the experiment reports: per data set and classifier results,
//! Tables 5-1 and 5-2 (ours beside the thesis's), the markdown.

use terra_report::table::{RATE_ROWS, RateColumn, ThesisRates, ThesisTable};

use super::*;

/// One classifier on one data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassifierScore {
    /// Which classifier.
    pub classifier: String,
    /// Classes it was trained on (empty: not trained).
    pub classes_trained: Vec<String>,
    /// Training features per class per sensing mode actually available
    /// (before the `per_class` cap): patches (remote, manual) or belly
    /// frames (local).
    pub training_instances_per_class: Vec<usize>,
    /// The combined-ROC point maximizing `%TP − %FP`.
    pub best: Option<OperatingPoint>,
    /// `%TP/(%TP + %FP)` at `best`.
    pub best_tp_over_tp_plus_fp: Option<f64>,
    /// The end point (nothing unclassified).
    pub end: Option<OperatingPoint>,
    /// Area under each class's one-vs-rest ROC (the part that exists).
    pub per_class_auc: Vec<Option<f64>>,
}

/// How the vibration classifier labelled one data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VibrationSummary {
    /// Hand-labelled segments per class it was trained on (other data sets).
    pub training_segments_per_class: Vec<usize>,
    /// 1 s segments of this data set.
    pub segments: usize,
    /// Segments it labelled, per predicted class.
    pub labelled_per_class: Vec<usize>,
    /// Segments left without a label, with the reasons.
    pub skipped: usize,
    /// Evaluation: share of labelled segments with a pure truth class whose
    /// label is right.
    pub accuracy: Option<f64>,
    /// Evaluation: `[true class][label]` counts on segments with a pure truth class.
    pub confusion: Vec<Vec<usize>>,
}

/// What remote training found in its memory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RemoteSummary {
    /// Range frames offered to the memory.
    pub frames_stored: usize,
    /// Range frames kept out of the memory because they lie within
    /// `test_exclusion_s` of a test frame (the leak of issue 14).
    pub frames_excluded_near_test: usize,
    /// Patches in memory at the end.
    pub patches_in_memory: usize,
    /// Patches a labelled segment was mapped to.
    pub patches_labelled: usize,
    /// Of them, patches whose segments disagreed (no training data).
    pub patches_disagreed: usize,
    /// Agreed patches the cameras never saw (nothing to recall).
    pub patches_never_seen: usize,
    /// Agreed, recalled patches per label class.
    pub training_patches_per_class: Vec<usize>,
    /// Evaluation: share of the training patches whose label is the
    /// dominant true class of the patch their view was registered to
    /// (vibration errors and registration errors together; the view's
    /// patch index is taken as the true patch).
    pub training_label_accuracy: Option<f64>,
    /// Sensing modes trained (all, or color + texture when a class has too
    /// few patches with geometry).
    pub modes: String,
}

/// What local training found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalSummary {
    /// Belly pixels showing the ground next to the wheel.
    pub mask_pixels: usize,
    /// Belly frames rendered (inside a labelled segment).
    pub frames_used: usize,
    /// Belly frames per label class.
    pub frames_per_class: Vec<usize>,
    /// Colour rows per label class (before the `per_class` cap).
    pub rows_per_class: Vec<usize>,
}

/// One data set's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSetResult {
    /// The data set.
    pub spec: DataSetSpec,
    /// Stereo frames in the traverse.
    pub stereo_frames: usize,
    /// Distance driven (truth), m.
    pub distance_m: f64,
    /// Final odometry position error (truth), m.
    pub odometry_error_m: f64,
    /// Hand-labelled frames that trained the manual classifiers.
    pub train_frames: Vec<usize>,
    /// Hand-labelled frames that tested every classifier.
    pub test_frames: Vec<usize>,
    /// Pure test patches per class.
    pub test_patches_per_class: Vec<usize>,
    /// The vibration labels.
    pub vibration: VibrationSummary,
    /// Remote training.
    pub remote: RemoteSummary,
    /// Local training.
    pub local: LocalSummary,
    /// Scores in the order local, manual, manual color, remote, manual prior.
    pub scores: Vec<ClassifierScore>,
    /// Wall time of this data set (render, train, test), s; not written to
    /// the JSON or markdown, so the same config gives the same bytes.
    #[serde(skip)]
    pub seconds: f64,
}

/// One column of Tables 5-1 / 5-2: rates at the best point, over data sets.
pub type TableColumn = RateColumn;

/// A thesis column: its title and `[value, lower, upper]` fractions per row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisColumn {
    /// Column title.
    pub name: &'static str,
    /// Its numbers (written inline in the JSON).
    #[serde(flatten)]
    pub rates: ThesisRates,
}

/// Table 5-1 of the thesis: local, manual, manual (color only).
pub const THESIS_TABLE_5_1: [ThesisColumn; 3] = [
    ThesisColumn {
        name: "local training (color only)",
        rates: ThesisRates {
            mean_tp: [0.427, 0.0, 0.924],
            std_tp: [0.474, 0.269, 1.0],
            mean_fp: [0.073, 0.0, 0.189],
            std_fp: [0.073, 0.041, 0.272],
            mean_ratio: [0.76, 0.30, 1.0],
            std_ratio: [0.29, 0.16, 1.0],
        },
    },
    ThesisColumn {
        name: "manually supervised",
        rates: ThesisRates {
            mean_tp: [0.942, 0.911, 0.973],
            std_tp: [0.029, 0.018, 0.072],
            mean_fp: [0.047, 0.015, 0.080],
            std_fp: [0.031, 0.019, 0.076],
            mean_ratio: [0.96, 0.94, 0.98],
            std_ratio: [0.02, 0.01, 0.04],
        },
    },
    ThesisColumn {
        name: "manually supervised (color only)",
        rates: ThesisRates {
            mean_tp: [0.966, 0.952, 0.979],
            std_tp: [0.013, 0.008, 0.031],
            mean_fp: [0.033, 0.019, 0.048],
            std_fp: [0.014, 0.009, 0.034],
            mean_ratio: [0.97, 0.95, 0.98],
            std_ratio: [0.01, 0.01, 0.03],
        },
    },
];

/// Table 5-2 of the thesis: remote, manual, manual (prior data set). The
/// thesis's manual column here has a different %FP (3.8 %) than in Table
/// 5-1 (4.7 %); both are copied as printed.
pub const THESIS_TABLE_5_2: [ThesisColumn; 3] = [
    ThesisColumn {
        name: "remote training",
        rates: ThesisRates {
            mean_tp: [0.947, 0.910, 0.983],
            std_tp: [0.035, 0.022, 0.085],
            mean_fp: [0.053, 0.015, 0.091],
            std_fp: [0.036, 0.022, 0.088],
            mean_ratio: [0.95, 0.92, 0.99],
            std_ratio: [0.03, 0.02, 0.08],
        },
    },
    ThesisColumn {
        name: "manually supervised",
        rates: ThesisRates {
            mean_tp: [0.942, 0.911, 0.973],
            std_tp: [0.029, 0.018, 0.072],
            mean_fp: [0.038, 0.020, 0.055],
            std_fp: [0.017, 0.010, 0.041],
            mean_ratio: [0.96, 0.94, 0.98],
            std_ratio: [0.02, 0.01, 0.04],
        },
    },
    ThesisColumn {
        name: "manually supervised (prior data set)",
        rates: ThesisRates {
            mean_tp: [0.691, 0.297, 1.0],
            std_tp: [0.376, 0.234, 0.921],
            mean_fp: [0.113, 0.0, 0.246],
            std_fp: [0.126, 0.079, 0.310],
            mean_ratio: [0.85, 0.66, 1.0],
            std_ratio: [0.16, 0.09, 0.45],
        },
    },
];

/// One per-class ROC curve of Figs. 5-8 to 5-10 (the type of Fig. 3-5).
pub use terra_report::plot::RocSeries;

/// The curves of one figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureRoc {
    /// Figure number and classifier.
    pub figure: String,
    /// Per-class curves.
    pub curves: Vec<RocSeries>,
}

/// Everything the experiment found (`self-supervised.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfSupervisedReport {
    /// Settings.
    pub config: SelfSupervisedConfig,
    /// Class names in the order of every per-class list.
    pub classes: Vec<String>,
    /// Per data set.
    pub data_sets: Vec<DataSetResult>,
    /// Table 5-1: local (color only), manual, manual (color only).
    pub table_5_1: Vec<TableColumn>,
    /// Table 5-2: remote, manual, manual (prior data set).
    pub table_5_2: Vec<TableColumn>,
    /// The thesis's Table 5-1.
    pub thesis_table_5_1: Vec<ThesisColumn>,
    /// The thesis's Table 5-2.
    pub thesis_table_5_2: Vec<ThesisColumn>,
    /// The data set of Figs. 5-8 to 5-10.
    pub representative: Option<String>,
    /// Figs. 5-8 (local), 5-9 (manual), 5-10 (remote).
    pub figures: Vec<FigureRoc>,
    /// Wall time of the whole experiment, s (not written, as `seconds`).
    #[serde(skip)]
    pub wall_time_s: f64,
    /// Partial failures (classes left out, frames dropped, ...).
    pub warnings: Vec<String>,
}

pub(super) fn table(s: &mut String, title: &str, ours: &[TableColumn], thesis: &[ThesisColumn]) {
    let _ = writeln!(s, "## {title}\n");
    let mut header = vec![String::new()];
    for t in thesis {
        header.push(format!("{} — thesis", t.name));
        header.push("ours".to_string());
    }
    let mut table = ThesisTable::new(&header);
    for row in RATE_ROWS {
        let mut cells = vec![row.label.to_string()];
        for (o, t) in ours.iter().zip(thesis) {
            cells.push(row.thesis_text(&t.rates));
            cells.push(row.ours_text(o));
        }
        table.row(cells);
    }
    s.push_str(&table.markdown());
    let n: Vec<String> = ours
        .iter()
        .map(|c| format!("{} {}", c.name, c.true_positive.n))
        .collect();
    let _ = writeln!(s, "\nData sets scored: {}.\n", n.join(", "));
}

/// The markdown report: Tables 5-1 and 5-2 beside the thesis's.
pub fn markdown(r: &SelfSupervisedReport) -> String {
    let mut s = String::new();
    let c = &r.config;
    let _ = writeln!(
        s,
        "# Self-supervised visual classification (thesis 5.1.3-5.1.4, Tables 5-1, 5-2, Figs. 5-8 to 5-10)\n"
    );
    let _ = writeln!(
        s,
        "{} simulated beach data sets of {} m ({}x{} px stereo frames at 0.66 Hz, range for every {}th frame, a hand-labelled frame every {} frames; belly camera {}x{} px at 2 Hz, every {} frame(s) used). Vibration classifier per data set: RBF C-SVC (C = {}, γ = {}) on the hand-labelled 1 s segments of the *other* data sets. Every visual classifier is trained once at the end of the traverse with at most {} features per sensing mode per class (linear SVM, C = {}); manual ones on the first {} hand-labelled frames; all are tested on the pure patches (≥ {:.0} % one class) of the remaining hand-labelled frames.\n",
        r.data_sets.len(),
        c.data.distance_m,
        c.data.image_width_px,
        c.data.image_height_px,
        c.range_every,
        c.data.label_every,
        c.belly_width_px,
        c.belly_height_px,
        c.belly_every,
        c.vibration_c,
        c.vibration_gamma,
        c.per_class,
        c.visual_c,
        c.train_frames,
        100.0 * c.data.pure_patch_fraction
    );
    let excluded: usize = r
        .data_sets
        .iter()
        .map(|d| d.remote.frames_excluded_near_test)
        .sum();
    let stored: usize = r.data_sets.iter().map(|d| d.remote.frames_stored).sum();
    let _ = writeln!(
        s,
        "Remote memory: {}; {stored} range frames stored, {excluded} kept out over all data sets.\n",
        match c.test_exclusion_s {
            Some(w) => format!(
                "range frames within {w} s of a hand-labelled test frame (the test frame included) are kept out, so no remote classifier trains on views from the frames it is tested on"
            ),
            None => "every range frame is stored, test frames included (the leak of issue 14)"
                .to_string(),
        }
    );
    let _ = writeln!(
        s,
        "Metric: the combined ROC of all classes (sweeping the posterior threshold below which a patch is left unclassified; %TP = correctly labelled / test patches, %FP = wrongly labelled / test patches); per data set the point maximizing %TP − %FP; mean and standard deviation over data sets, 95 % confidence intervals in brackets (Student t, chi-square). The prior-data-set classifier of data set 1 is the last data set's.\n"
    );
    table(
        &mut s,
        "Table 5-1: local training vs manual supervision",
        &r.table_5_1,
        &r.thesis_table_5_1,
    );
    table(
        &mut s,
        "Table 5-2: remote training vs manual supervision",
        &r.table_5_2,
        &r.thesis_table_5_2,
    );
    let _ = writeln!(s, "## Per data set (best point: %TP / %FP)\n");
    let _ = writeln!(
        s,
        "| data set | lighting | test patches (sand / grass / rock) | vibration label accuracy | local | manual | manual color | remote | manual prior |\n|---|---|---|---|---|---|---|---|---|"
    );
    for d in &r.data_sets {
        let _ = write!(
            s,
            "| {} | {} | {} | {} |",
            d.spec.name,
            d.spec.lighting_label,
            join(&d.test_patches_per_class),
            d.vibration.accuracy.map_or("—".into(), pct)
        );
        for sc in &d.scores {
            let text = sc.best.map_or("—".into(), |b| {
                format!("{} / {}", pct(b.true_positive), pct(b.false_positive))
            });
            let _ = write!(s, " {text} |");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\n## Training data per data set\n");
    let _ = writeln!(
        s,
        "| data set | vibration labels (sand / grass / rock) | remote: labelled / disagreed / never seen patches | remote training patches (label accuracy; modes) | local: belly frames | local rows | manual training patches |\n|---|---|---|---|---|---|---|"
    );
    for d in &r.data_sets {
        let _ = writeln!(
            s,
            "| {} | {} | {} / {} / {} | {} ({}; {}) | {} | {} | {} |",
            d.spec.name,
            join(&d.vibration.labelled_per_class),
            d.remote.patches_labelled,
            d.remote.patches_disagreed,
            d.remote.patches_never_seen,
            join(&d.remote.training_patches_per_class),
            d.remote.training_label_accuracy.map_or("—".into(), pct),
            d.remote.modes,
            join(&d.local.frames_per_class),
            join(&d.local.rows_per_class),
            d.scores
                .get(1)
                .map_or("—".into(), |x| join(&x.training_instances_per_class)),
        );
    }
    if let Some(rep) = &r.representative {
        let _ = writeln!(
            s,
            "\nFigs. 5-8, 5-9, 5-10 (`fig5-8_local_roc.png`, `fig5-9_manual_roc.png`, `fig5-10_remote_roc.png`): per-class ROC curves of data set {rep} (all classes in its test frames, median manual %TP). `belly_training_pixels.png`: one of its belly frames with the local training pixels tinted."
        );
    }
    s.push_str(&terra_report::table::warnings_section(
        &r.warnings,
        30,
        "self-supervised.json",
    ));
    s
}

pub(super) fn join(v: &[usize]) -> String {
    v.iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(" / ")
}
