//! Experiment `torque-clustering`: thesis 2.2.4, Table 2-2, Figs. 2-6, 2-7.
//!
//! * Data: [`TorqueConfig::incremental_traverses`] beach traverses with
//!   Behavior 1 (Incremental Slip) and [`TorqueConfig::stop_and_spin_traverses`]
//!   with Behavior 2 (Stop and Spin), different seeds (thesis: 7 and 9).
//! * Features (sensor path): the five torque features of eqs. 2-3 to 2-7
//!   over the second half of every high-slip state (67 % slip, or spin),
//!   from the commanded behavior intervals and the torque stream.
//! * Clustering: k-means (Table 2-1) with 2-5 clusters and five replicates
//!   on all cycles of one traverse (labelled or not), raw features in N m.
//! * Labels (truth path): the class under the right-front wheel during the
//!   half-state; cycles whose wheel crossed a class boundary are not
//!   labelled ("cycles in which the terrain ... is unclear were not
//!   labeled", 2.2.3.3) but are still clustered, as in the thesis.
//! * Score: maximum classification accuracy (each cluster takes its
//!   majority class) over labelled cycles, per traverse; mean and 95 %
//!   Student-t CI over traverses; baseline = share of the most common class.
//! * Figs. 2-6, 2-7: torque statistics during normal driving (2 s windows)
//!   and under induced slip, by true class.

use std::path::Path;

use ndarray::Array2;
use serde::Serialize;
use terra_core::TerrainClass;
use terra_core::learn::Fit;
use terra_learn::kmeans::{EmptyClusterPolicy, KMeansParams};
use terra_learn::metrics::{max_clustering_accuracy, mean_confidence_interval};
use terra_sim::Scenario;
use terra_sim::scenario::BehaviorKind;

use crate::data::{simulate_traverse, with_drive};
use crate::error::{EvalError, Result};
use crate::sensors;
use terra_report::output::{OutputDir, pct, pct_opt};
use terra_report::plot::{Axes, ScatterPanel, scatter_panels};
use terra_report::progress::bar;
use terra_run::RunError;
use terra_truth::label as truth;

/// Experiment name (CLI and default output folder).
pub const NAME: &str = "torque-clustering";

crate::experiment::experiment! {
    /// The experiment: Table 2-2 (k-means on torque features under induced slip) and Figs. 2-6, 2-7.
    TorqueClustering(TorqueConfig => TorqueReport), "Table 2-2, Figs. 2-6, 2-7",
    |c, o| {
        o.set_distance(&mut c.distance_m);
        o.set_seed(&mut c.first_seed);
    }
}

/// Window of normal-driving torque statistics for Fig. 2-6, s.
pub const DRIVING_WINDOW_S: f64 = 2.0;
/// Time skipped at the start of each drive state (slip transient), s.
pub const DRIVING_SETTLE_S: f64 = 2.0;

/// Settings of the torque-clustering experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueConfig {
    /// Base scenario.
    pub scenario: String,
    /// Incremental Slip traverses (thesis: 7).
    pub incremental_traverses: usize,
    /// Stop and Spin traverses (thesis: 9).
    pub stop_and_spin_traverses: usize,
    /// Distance of each traverse, m.
    pub distance_m: f64,
    /// Seed of the first Incremental Slip traverse; Stop and Spin traverses
    /// start at `first_seed + 100`.
    pub first_seed: u64,
    /// Cluster counts (thesis: 2-5).
    pub clusters: Vec<usize>,
    /// k-means replicates (thesis: 5).
    pub replicates: usize,
    /// k-means seed.
    pub kmeans_seed: u64,
    /// Draw progress bars on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for TorqueConfig {
    fn default() -> Self {
        TorqueConfig {
            scenario: "beach".into(),
            incremental_traverses: 7,
            stop_and_spin_traverses: 9,
            distance_m: 10.0,
            first_seed: 1,
            clusters: vec![2, 3, 4, 5],
            replicates: 5,
            kmeans_seed: 42,
            show_progress: false,
        }
    }
}

impl TorqueConfig {
    /// A tiny version for tests: two short traverses per behavior.
    pub fn tiny() -> Self {
        TorqueConfig {
            incremental_traverses: 2,
            stop_and_spin_traverses: 2,
            distance_m: 1.2,
            ..Self::default()
        }
    }
}

/// Clustering of one traverse.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraverseClustering {
    /// Log name.
    pub name: String,
    /// Seed.
    pub seed: u64,
    /// High-slip states found.
    pub cycles: usize,
    /// Cycles with features (the rest: too few samples, NaN).
    pub usable_cycles: usize,
    /// Labelled cycles per class (sand, beach grass, rock).
    pub labelled_per_class: Vec<usize>,
    /// Cycles on a class boundary (clustered, not scored).
    pub unlabelled: usize,
    /// Share of the most common class among labelled cycles.
    pub baseline: Option<f64>,
    /// Maximum classification accuracy per cluster count (`None`: skipped).
    pub accuracy: Vec<Option<f64>>,
}

/// One row of Table 2-2 for one behavior.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClusterRow {
    /// Number of clusters.
    pub k: usize,
    /// Traverses scored.
    pub traverses: usize,
    /// Mean maximum classification accuracy.
    pub mean: Option<f64>,
    /// 95 % CI of the mean, lower bound.
    pub ci_lower: Option<f64>,
    /// 95 % CI of the mean, upper bound (not capped; the table caps at 100 %).
    pub ci_upper: Option<f64>,
    /// Traverses clustered with 100 % accuracy.
    pub perfect_traverses: usize,
}

/// One behavior's column of Table 2-2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BehaviorResult {
    /// `incremental_slip` or `stop_and_spin`.
    pub behavior: String,
    /// Per traverse.
    pub traverses: Vec<TraverseClustering>,
    /// Labelled cycles per class over all traverses (sand, grass, rock).
    pub labelled_per_class: Vec<usize>,
    /// Mean of the per-traverse baselines.
    pub baseline_mean: Option<f64>,
    /// Share of the most common class over all labelled cycles.
    pub baseline_pooled: Option<f64>,
    /// Rows for each cluster count.
    pub rows: Vec<ClusterRow>,
}

/// Thesis Table 2-2 and 2.2.3.3.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThesisTorque {
    /// Baselines: Incremental Slip, Stop and Spin.
    pub baseline: [f64; 2],
    /// Labelled cycles (sand, grass, rock): Incremental Slip.
    pub incremental_cycles: [usize; 3],
    /// Labelled cycles (sand, grass, rock): Stop and Spin.
    pub stop_and_spin_cycles: [usize; 3],
    /// `[k, mean, lower, upper]` for Incremental Slip.
    pub incremental: [[f64; 4]; 4],
    /// `[k, mean, lower, upper]` for Stop and Spin.
    pub stop_and_spin: [[f64; 4]; 4],
}

const THESIS: ThesisTorque = ThesisTorque {
    baseline: [0.800, 0.874],
    incremental_cycles: [55, 13, 5],
    stop_and_spin_cycles: [164, 12, 11],
    incremental: [
        [2.0, 0.838, 0.789, 0.888],
        [3.0, 0.865, 0.815, 0.914],
        [4.0, 0.874, 0.808, 0.941],
        [5.0, 0.882, 0.818, 0.945],
    ],
    stop_and_spin: [
        [2.0, 0.941, 0.892, 0.991],
        [3.0, 0.977, 0.948, 1.0],
        [4.0, 0.993, 0.983, 1.0],
        [5.0, 0.989, 0.977, 1.0],
    ],
};

/// Everything the experiment found (`torque-clustering.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueReport {
    /// Settings.
    pub config: TorqueConfig,
    /// Class names in the order of every per-class list.
    pub classes: Vec<String>,
    /// Incremental Slip, then Stop and Spin.
    pub behaviors: Vec<BehaviorResult>,
    /// The thesis's numbers.
    pub thesis: ThesisTorque,
    /// Partial failures.
    pub warnings: Vec<String>,
}

const CLASSES: [TerrainClass; 3] = [
    TerrainClass::Sand,
    TerrainClass::BeachGrass,
    TerrainClass::Rock,
];

/// Torque feature points by class, for the scatter figures.
type ClassPoints = Vec<Vec<[f64; 5]>>;

fn class_index(c: TerrainClass) -> Option<usize> {
    CLASSES.iter().position(|&k| k == c)
}

struct BehaviorData {
    result: BehaviorResult,
    slip_points: ClassPoints,
    driving_points: ClassPoints,
}

fn run_behavior(
    config: &TorqueConfig,
    base: &Scenario,
    behavior: BehaviorKind,
    count: usize,
    first_seed: u64,
    work: &Path,
    warnings: &mut Vec<String>,
) -> Result<BehaviorData> {
    let label = match behavior {
        BehaviorKind::IncrementalSlip => "incremental_slip",
        BehaviorKind::StopAndSpin => "stop_and_spin",
        BehaviorKind::Normal => "normal",
    };
    let scenario = with_drive(
        base.clone(),
        &format!("{}_{label}", base.name),
        behavior,
        config.distance_m,
    )?;
    let progress = bar(
        count as u64,
        &format!("{label} traverses"),
        config.show_progress,
    );
    let mut traverses = Vec::new();
    let mut slip_points: ClassPoints = vec![Vec::new(); CLASSES.len()];
    let mut driving_points: ClassPoints = vec![Vec::new(); CLASSES.len()];
    for i in 0..count {
        let t = simulate_traverse(&scenario, first_seed + i as u64, work)?;
        // Sensor path: torque features of the high-slip states and of normal driving.
        let cycles = sensors::slip_cycles(&t.sensors).ok_or(RunError::Missing {
            log: t.name.clone(),
            what: "the torque or behavior stream",
        })?;
        let driving = sensors::driving_windows(&t.sensors, DRIVING_WINDOW_S, DRIVING_SETTLE_S)
            .unwrap_or_default();
        // Truth path: class under the wheel over the interval each feature uses.
        let wheel = t.truth.wheel_state.as_deref().ok_or(RunError::Missing {
            log: t.name.clone(),
            what: "truth/wheel_state.npy",
        })?;
        let class_of = |w: &sensors::TorqueWindow| {
            truth::label_over(wheel, w.used_from, w.end)
                .class()
                .and_then(class_index)
        };
        for w in &driving {
            if let (Ok(f), Some(c)) = (&w.features, class_of(w)) {
                driving_points[c].push(f.to_array());
            }
        }
        let mut rows: Vec<[f64; 5]> = Vec::new();
        let mut classes: Vec<Option<usize>> = Vec::new();
        for w in &cycles {
            match &w.features {
                Ok(f) => {
                    rows.push(f.to_array());
                    classes.push(class_of(w));
                }
                Err(why) => warnings.push(format!(
                    "{}: slip state at {:.1} s has no features: {why:?}",
                    t.name,
                    w.start.as_secs_f64()
                )),
            }
        }
        let mut labelled_per_class = vec![0; CLASSES.len()];
        for (r, c) in rows.iter().zip(&classes) {
            if let Some(c) = c {
                labelled_per_class[*c] += 1;
                slip_points[*c].push(*r);
            }
        }
        let n_labelled: usize = labelled_per_class.iter().sum();
        let baseline = (n_labelled > 0)
            .then(|| *labelled_per_class.iter().max().unwrap_or(&0) as f64 / n_labelled as f64);
        if cycles.is_empty() {
            warnings.push(format!("{}: no slip cycles; traverse not scored", t.name));
        }
        let x = Array2::from_shape_fn((rows.len(), 5), |(i, j)| rows[i][j]);
        let accuracy = config
            .clusters
            .iter()
            .map(|&k| {
                if rows.len() < k || n_labelled == 0 {
                    if !rows.is_empty() {
                        warnings.push(format!(
                            "{}: {} usable cycles ({n_labelled} labelled): k = {k} skipped",
                            t.name,
                            rows.len()
                        ));
                    }
                    return None;
                }
                let model = KMeansParams::new(k)
                    .replicates(config.replicates)
                    .empty_cluster(EmptyClusterPolicy::SkipReplicate)
                    .seed(config.kmeans_seed)
                    .fit(&x.view());
                match model {
                    Ok(m) => {
                        let (cl, cs): (Vec<usize>, Vec<usize>) = m
                            .assignments()
                            .iter()
                            .zip(&classes)
                            .filter_map(|(&a, c)| c.map(|c| (a, c)))
                            .unzip();
                        max_clustering_accuracy(&cl, &cs).ok().map(|a| a.accuracy)
                    }
                    Err(e) => {
                        warnings.push(format!("{}: k-means with k = {k} failed: {e}", t.name));
                        None
                    }
                }
            })
            .collect();
        traverses.push(TraverseClustering {
            name: t.name.clone(),
            seed: t.seed,
            cycles: cycles.len(),
            usable_cycles: rows.len(),
            unlabelled: rows.len() - n_labelled,
            labelled_per_class,
            baseline,
            accuracy,
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    let labelled_per_class: Vec<usize> = (0..CLASSES.len())
        .map(|c| traverses.iter().map(|t| t.labelled_per_class[c]).sum())
        .collect();
    let total: usize = labelled_per_class.iter().sum();
    let baselines: Vec<f64> = traverses.iter().filter_map(|t| t.baseline).collect();
    let rows = config
        .clusters
        .iter()
        .enumerate()
        .map(|(j, &k)| {
            let acc: Vec<f64> = traverses.iter().filter_map(|t| t.accuracy[j]).collect();
            let ci = mean_confidence_interval(&acc, 0.95).ok();
            ClusterRow {
                k,
                traverses: acc.len(),
                mean: (!acc.is_empty()).then(|| acc.iter().sum::<f64>() / acc.len() as f64),
                ci_lower: ci.map(|c| c.lower),
                ci_upper: ci.map(|c| c.upper),
                perfect_traverses: acc.iter().filter(|&&a| a >= 1.0).count(),
            }
        })
        .collect();
    Ok(BehaviorData {
        result: BehaviorResult {
            behavior: label.to_string(),
            traverses,
            baseline_mean: (!baselines.is_empty())
                .then(|| baselines.iter().sum::<f64>() / baselines.len() as f64),
            baseline_pooled: (total > 0)
                .then(|| *labelled_per_class.iter().max().unwrap_or(&0) as f64 / total as f64),
            labelled_per_class,
            rows,
        },
        slip_points,
        driving_points,
    })
}

/// Run the experiment; write `torque-clustering.json`, `torque-clustering.md`
/// and the figures into `out`.
///
/// # Errors
/// Simulation or log errors, no usable slip cycle at all, I/O errors.
pub fn run(config: &TorqueConfig, out: &mut OutputDir) -> Result<TorqueReport> {
    if config.clusters.contains(&0) || config.replicates == 0 {
        return Err(EvalError::Config(
            "cluster counts and replicates must be positive".into(),
        ));
    }
    let base = Scenario::load(&config.scenario).map_err(|e| EvalError::Config(e.to_string()))?;
    let work = tempfile::tempdir().map_err(|source| RunError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    let mut warnings = Vec::new();
    let inc = run_behavior(
        config,
        &base,
        BehaviorKind::IncrementalSlip,
        config.incremental_traverses,
        config.first_seed,
        work.path(),
        &mut warnings,
    )?;
    let sas = run_behavior(
        config,
        &base,
        BehaviorKind::StopAndSpin,
        config.stop_and_spin_traverses,
        config.first_seed + 100,
        work.path(),
        &mut warnings,
    )?;
    if inc
        .result
        .traverses
        .iter()
        .chain(&sas.result.traverses)
        .all(|t| t.usable_cycles == 0)
    {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: "no traverse has a usable slip cycle; drive longer traverses (--distance-m)"
                .into(),
        });
    }
    let report = TorqueReport {
        config: config.clone(),
        classes: CLASSES.iter().map(|c| c.name().to_string()).collect(),
        behaviors: vec![inc.result.clone(), sas.result.clone()],
        thesis: THESIS,
        warnings,
    };
    out.write_json("torque-clustering.json", &report)?;
    out.write_text("torque-clustering.md", &markdown(&report))?;
    let mut driving = inc.driving_points.clone();
    for (c, pts) in sas.driving_points.iter().enumerate() {
        driving[c].extend(pts.iter().copied());
    }
    draw(
        &out.file("fig2-6_torque_driving.png"),
        "Fig. 2-6: torque statistics during normal driving (2 s windows)",
        &[
            ("mean vs std", &driving, 0, 1),
            ("max vs min", &driving, 2, 3),
        ],
    )?;
    draw(
        &out.file("fig2-7_torque_slip.png"),
        "Fig. 2-7: torque features under induced slip (second half of the high-slip state)",
        &[
            ("Incremental Slip (67 % state)", &inc.slip_points, 0, 1),
            ("Stop and Spin (spin state)", &sas.slip_points, 0, 1),
            ("Stop and Spin: max vs min", &sas.slip_points, 2, 3),
        ],
    )?;
    Ok(report)
}

const FEATURE_NAMES: [&str; 5] = [
    "mean torque, N m",
    "std. dev. of torque, N m",
    "max torque, N m",
    "min torque, N m",
    "max - min torque, N m",
];

fn draw(path: &Path, title: &str, panels: &[(&str, &ClassPoints, usize, usize)]) -> Result<()> {
    let panels: Vec<ScatterPanel> = panels
        .iter()
        .map(|&(name, points, a, b)| ScatterPanel {
            axes: Axes {
                title: name.to_string(),
                x_desc: FEATURE_NAMES[a].to_string(),
                y_desc: FEATURE_NAMES[b].to_string(),
                x: (0.0, 0.0),
                y: (0.0, 0.0),
            },
            groups: CLASSES
                .iter()
                .enumerate()
                .map(|(c, k)| {
                    (
                        k.name().to_string(),
                        c,
                        points[c].iter().map(|f| (f[a], f[b])).collect(),
                    )
                })
                .collect(),
        })
        .collect();
    Ok(scatter_panels(path, title, &panels)?)
}

fn ci_text(mean: Option<f64>, lo: Option<f64>, hi: Option<f64>) -> String {
    match (mean, lo, hi) {
        (Some(m), Some(l), Some(h)) => format!("{} [{} – {}]", pct(m), pct(l), pct(h.min(1.0))),
        (Some(m), _, _) => format!("{} [—]", pct(m)),
        _ => "—".into(),
    }
}

/// The markdown report: Table 2-2, ours beside the thesis's.
pub fn markdown(r: &TorqueReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Proprioceptive terrain clustering (thesis 2.2.4, Table 2-2)\n"
    );
    let _ = writeln!(
        s,
        "Simulated `{}` traverses of {} m; k-means (Table 2-1, {} replicates) on the five torque features of the second half of each high-slip state; maximum classification accuracy over labelled cycles, mean [95 % CI of the mean, capped at 100 %] over traverses.\n",
        r.config.scenario, r.config.distance_m, r.config.replicates
    );
    let (inc, sas) = (&r.behaviors[0], &r.behaviors[1]);
    let cycles = |b: &BehaviorResult| {
        format!(
            "{} traverses, {} cycles ({})",
            b.traverses.len(),
            b.traverses.iter().map(|t| t.usable_cycles).sum::<usize>(),
            b.labelled_per_class
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" / ")
        )
    };
    let tc = |v: [usize; 3]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let _ = writeln!(
        s,
        "| | Incremental Slip, thesis | Incremental Slip, ours | Stop and Spin, thesis | Stop and Spin, ours |\n|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| data (labelled sand / grass / rock) | 7 traverses, 101 cycles ({}) | {} | 9 traverses, 237 cycles ({}) | {} |",
        tc(r.thesis.incremental_cycles),
        cycles(inc),
        tc(r.thesis.stop_and_spin_cycles),
        cycles(sas)
    );
    let _ = writeln!(
        s,
        "| baseline (most common class) | {} | {} (pooled {}) | {} | {} (pooled {}) |",
        pct(r.thesis.baseline[0]),
        pct_opt(inc.baseline_mean),
        pct_opt(inc.baseline_pooled),
        pct(r.thesis.baseline[1]),
        pct_opt(sas.baseline_mean),
        pct_opt(sas.baseline_pooled)
    );
    for (j, k) in r.config.clusters.iter().enumerate() {
        let thesis_row = |t: &[[f64; 4]; 4]| {
            t.iter()
                .find(|row| row[0] as usize == *k)
                .map_or("—".into(), |row| {
                    ci_text(Some(row[1]), Some(row[2]), Some(row[3]))
                })
        };
        let ours = |b: &BehaviorResult| {
            let row = &b.rows[j];
            format!(
                "{} ({}/{} at 100 %)",
                ci_text(row.mean, row.ci_lower, row.ci_upper),
                row.perfect_traverses,
                row.traverses
            )
        };
        let _ = writeln!(
            s,
            "| {k} clusters | {} | {} | {} | {} |",
            thesis_row(&r.thesis.incremental),
            ours(inc),
            thesis_row(&r.thesis.stop_and_spin),
            ours(sas)
        );
    }
    s.push_str(&terra_report::table::warnings_section(
        &r.warnings,
        30,
        "torque-clustering.json",
    ));
    let _ = writeln!(
        s,
        "\nFigures: `fig2-6_torque_driving.png`, `fig2-7_torque_slip.png`. Data: `torque-clustering.json`."
    );
    s
}
