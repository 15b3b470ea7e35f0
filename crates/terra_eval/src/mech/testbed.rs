//! `mech-testbed`: Table 4-5 and Figs. 4-12 to 4-15 (4.3.1, 4.4.1) on the
//! simulated FSRL wheel-terrain testbed.
//!
//! The simulator's testbed scenario runs twelve terrain/load combinations
//! of five terrains, each at least twice at a low and a high slip.
//! `terra_system::mech_measure::testbed_cases` turns the **sensor** log
//! into median steady-state torque, sinkage and drawbar pull per
//! combination and slip (as the thesis did). CRAS and BAS bound DP/W from
//! the high-slip torque and absolute sinkage; BRS from both slips' torques
//! and the relative sinkage. The measured DP/W (force sensor / load) is the
//! reference, as in the thesis; the truth part only adds, for the report,
//! whether each terrain's true parameters lie in the Table 4-2 box.

use serde::Serialize;
use terra_core::TerrainClass;
use terra_mech::{
    BekkerParams, BoundsConfig, TABLE_4_2_BOX, WheelGeometry, bas_bounds, brs_bounds, cras_bounds,
};
use terra_sim::Scenario;
use terra_system::mech_measure::{TestbedCase, testbed_cases};
use terra_truth::SoilParameters;

use super::{BoundResult, Placement, mean, num};
use crate::data::simulate_traverse;
use crate::error::{EvalError, Result};
use terra_report::bounds::{EstimatorBounds, bounds_by_case};
use terra_report::output::OutputDir;
use terra_report::progress;
use terra_run::RunError;

/// Experiment name (output folder, CLI subcommand).
pub const NAME: &str = "mech-testbed";

crate::experiment::experiment! {
    /// The experiment: Table 4-5, Figs. 4-12 to 4-15 (CRAS, BRS, BAS DP/W bounds on the simulated testbed; no traverse distance).
    MechTestbed(MechTestbedConfig => MechTestbedReport), "Table 4-5, Figs. 4-12 to 4-15",
    |c, o| {
        o.set_seed(&mut c.seed);
    }
}

/// Table 4-5 as printed: (estimator, lower-bound margin, upper-bound margin).
pub const THESIS_TABLE_4_5: [(&str, f64, f64); 3] = [
    ("CRAS", 0.53, 0.84),
    ("BRS", 0.43, 0.10),
    ("BAS", 0.21, 0.23),
];

/// Cases outside their bounds (or infeasible) in the thesis (4.4.1).
pub const THESIS_OUTSIDE: [(&str, &str); 3] = [
    ("CRAS", "none"),
    (
        "BRS",
        "clay 53.2 N above the upper bound; bentonite 21.4 N: no matching parameters",
    ),
    (
        "BAS",
        "clay 53.2 N above the upper bound; orange sand 53.2 N and bentonite 21.4 N below \
         the lower bound (bentonite by 0.87); without bentonite both margins 0.15",
    ),
];

/// Settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechTestbedConfig {
    /// Scenario (built-in name or TOML file).
    pub scenario: String,
    /// Simulation seed.
    pub seed: u64,
    /// Use only the first this many terrain/load combinations (tiny runs).
    pub max_combos: Option<usize>,
    /// BAS/BRS optimizer settings (starts, seed, box).
    pub bounds: BoundsConfig,
    /// Draw a progress bar on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for MechTestbedConfig {
    fn default() -> Self {
        MechTestbedConfig {
            scenario: "testbed".to_string(),
            seed: 1,
            max_combos: None,
            bounds: BoundsConfig::default(),
            show_progress: true,
        }
    }
}

impl MechTestbedConfig {
    /// Three combinations only (seconds, for tests).
    pub fn tiny() -> Self {
        MechTestbedConfig {
            max_combos: Some(3),
            ..Self::default()
        }
    }
}

/// One terrain/load combination's measurements and bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// e.g. `modeling_clay 53.2 N`.
    pub label: String,
    /// Terrain.
    pub terrain: TerrainClass,
    /// Vertical load \[N\].
    pub load_n: f64,
    /// The medians the bounds were computed from (sensor log).
    pub measurement: TestbedCase,
    /// Measured DP/W at the high slip (force sensor), the reference.
    pub measured_dp_per_w: Option<f64>,
    /// True mean DP/W of the high-slip runs (simulator truth).
    pub true_dp_per_w: Option<f64>,
    /// Whether the terrain's true Bekker parameters lie in the Table 4-2
    /// box (truth; the estimators assume they do).
    pub true_params_in_table_4_2_box: Option<bool>,
    /// CRAS bounds (high slip).
    pub cras: BoundResult,
    /// BRS bounds (both slips, at the high slip).
    pub brs: BoundResult,
    /// BAS bounds (high slip).
    pub bas: BoundResult,
}

/// One estimator's Table 4-5 row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginRow {
    /// CRAS, BRS or BAS.
    pub estimator: String,
    /// Cases with bounds.
    pub bounded_cases: usize,
    /// Cases in total.
    pub cases: usize,
    /// Mean |measured - lower| over bounded cases.
    pub lower_margin: Option<f64>,
    /// Mean |upper - measured| over bounded cases.
    pub upper_margin: Option<f64>,
    /// The thesis's lower-bound margin (Table 4-5).
    pub thesis_lower_margin: f64,
    /// The thesis's upper-bound margin (Table 4-5).
    pub thesis_upper_margin: f64,
    /// Cases whose measured DP/W lies outside the bounds.
    pub outside: Vec<(String, Placement)>,
    /// Cases without bounds (no matching terrain, or rejected input).
    pub unbounded: Vec<String>,
    /// Margins without the bentonite case (the thesis gives 0.15 / 0.15
    /// for BAS).
    pub lower_margin_without_bentonite: Option<f64>,
    /// See `lower_margin_without_bentonite`.
    pub upper_margin_without_bentonite: Option<f64>,
}

/// Everything the experiment computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechTestbedReport {
    /// Settings.
    pub config: MechTestbedConfig,
    /// Simulated log name.
    pub log: String,
    /// Wheel used by the estimators (from the log's manifest).
    pub wheel: WheelGeometry,
    /// Per case.
    pub cases: Vec<CaseResult>,
    /// Table 4-5, ours beside the thesis's.
    pub table_4_5: Vec<MarginRow>,
}

fn bekker_of(soil: &SoilParameters, width_m: f64) -> Option<BekkerParams> {
    Some(BekkerParams {
        k_pa_per_m_n: soil.k_c / width_m + soil.k_phi,
        n: soil.sinkage_exponent,
        c1: *soil.extra.get("c1")?,
        c2: *soil.extra.get("c2")?,
        cohesion_pa: soil.cohesion_pa,
        friction_angle_rad: soil.friction_angle_rad,
        shear_modulus_m: soil.shear_modulus_m,
    })
}

fn margin_row(
    name: &str,
    thesis: (f64, f64),
    cases: &[CaseResult],
    pick: impl Fn(&CaseResult) -> &BoundResult,
) -> MarginRow {
    let margins = |skip_bentonite: bool| {
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for c in cases {
            if skip_bentonite && c.terrain == TerrainClass::Bentonite {
                continue;
            }
            let b = pick(c);
            if let (Some(l), Some(u), Some(m)) = (b.lower, b.upper, c.measured_dp_per_w) {
                lo.push((m - l).abs());
                hi.push((u - m).abs());
            }
        }
        (mean(&lo), mean(&hi), lo.len())
    };
    let (lower_margin, upper_margin, bounded) = margins(false);
    let (lo_nb, hi_nb, _) = margins(true);
    let outside = cases
        .iter()
        .filter_map(|c| {
            let p = pick(c).position_of(c.measured_dp_per_w?)?;
            (p != Placement::Inside).then(|| (c.label.clone(), p))
        })
        .collect();
    let unbounded = cases
        .iter()
        .filter(|c| pick(c).lower.is_none())
        .map(|c| c.label.clone())
        .collect();
    MarginRow {
        estimator: name.to_string(),
        bounded_cases: bounded,
        cases: cases.len(),
        lower_margin,
        upper_margin,
        thesis_lower_margin: thesis.0,
        thesis_upper_margin: thesis.1,
        outside,
        unbounded,
        lower_margin_without_bentonite: lo_nb,
        upper_margin_without_bentonite: hi_nb,
    }
}

/// Run the experiment: simulate, measure, bound, score, write JSON,
/// markdown and Figs. 4-12 to 4-15 into `out`.
///
/// # Errors
/// Simulation, log, configuration or output errors; no usable cases.
pub fn run(config: &MechTestbedConfig, out: &mut OutputDir) -> Result<MechTestbedReport> {
    let mut scenario =
        Scenario::load(&config.scenario).map_err(|e| EvalError::Config(e.to_string()))?;
    // Chapter 4 needs no images: skip rendering the cameras (minutes per traverse).
    scenario.cameras.enabled = false;
    if let (Some(max), Some(tb)) = (config.max_combos, scenario.testbed.as_mut()) {
        tb.combos.truncate(max.max(1));
    }
    let work = tempfile::tempdir().map_err(|source| RunError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    let traverse = simulate_traverse(&scenario, config.seed, work.path())?;
    let log = &traverse.sensors;
    let rover = &log.manifest.rover;
    let wheel = WheelGeometry {
        radius_m: rover.wheel_radius_m,
        width_m: rover.wheel_width_m,
        // The estimators' Bekker model has no grousers (as in the thesis).
        grouser_count: 0,
        grouser_height_m: 0.0,
    };
    // The sensor path: measurements only from the sensor log.
    let measured = testbed_cases(log).map_err(|e| EvalError::learn("testbed measurements", e))?;
    if measured.is_empty() {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: "the testbed log has no terrain/load combination run at two slips".into(),
        });
    }
    let bar = progress::bar(
        measured.len() as u64,
        "testbed bounds",
        config.show_progress,
    );
    let truth_runs = traverse.truth.runs.as_deref().unwrap_or_default();
    let mut cases = Vec::new();
    for m in measured {
        let cras = match m.absolute_high() {
            Ok(a) => BoundResult::from_interval(cras_bounds(&a, &wheel)),
            Err(e) => BoundResult::rejected(&format!("{e:?}")),
        };
        let bas = match m.absolute_high() {
            Ok(a) => BoundResult::from_outcome(bas_bounds(&a, &wheel, &config.bounds)),
            Err(e) => BoundResult::rejected(&format!("{e:?}")),
        };
        let brs = match m.relative() {
            Ok(r) => BoundResult::from_outcome(brs_bounds(&r, &wheel, &config.bounds)),
            Err(e) => BoundResult::rejected(&format!("{e:?}")),
        };
        // The truth path: only for the report's context columns.
        let high_truth: Vec<&terra_truth::TestbedRunTruth> = truth_runs
            .iter()
            .filter(|t| m.high.run_ids.contains(&t.run_id))
            .collect();
        let true_dp_per_w = mean(&high_truth.iter().map(|t| t.dpw).collect::<Vec<_>>());
        let in_box = high_truth
            .first()
            .and_then(|t| bekker_of(&t.soil, wheel.width_m))
            .map(|p| TABLE_4_2_BOX.contains(&p));
        cases.push(CaseResult {
            label: m.label(),
            terrain: m.terrain,
            load_n: m.load_n,
            measured_dp_per_w: m.measured_dp_per_w(),
            true_dp_per_w,
            true_params_in_table_4_2_box: in_box,
            measurement: m,
            cras,
            brs,
            bas,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    let picks: [fn(&CaseResult) -> &BoundResult; 3] = [|c| &c.cras, |c| &c.brs, |c| &c.bas];
    let table_4_5 = THESIS_TABLE_4_5
        .iter()
        .zip(picks)
        .map(|(&(name, lo, hi), pick)| margin_row(name, (lo, hi), &cases, pick))
        .collect();
    let report = MechTestbedReport {
        config: config.clone(),
        log: traverse.name.clone(),
        wheel,
        cases,
        table_4_5,
    };
    out.write_json(&format!("{NAME}.json"), &report)?;
    out.write_text(&format!("{NAME}.md"), &markdown(&report))?;
    figures(&report, out)?;
    Ok(report)
}

fn short_label(c: &CaseResult) -> String {
    let t = match c.terrain {
        TerrainClass::Bentonite => "bent.",
        TerrainClass::ModelingClay => "clay",
        TerrainClass::OrangeSand => "sand",
        TerrainClass::DryTopsoil => "dry",
        TerrainClass::WetTopsoil => "wet",
        other => other.name(),
    };
    format!("{t} {:.1}", c.load_n)
}

fn figures(r: &MechTestbedReport, out: &mut OutputDir) -> Result<()> {
    let labels: Vec<String> = r.cases.iter().map(short_label).collect();
    let measured: Vec<Option<f64>> = r.cases.iter().map(|c| c.measured_dp_per_w).collect();
    let est =
        |name: &str, color: usize, pick: &dyn Fn(&CaseResult) -> &BoundResult| EstimatorBounds {
            name: name.to_string(),
            color,
            bounds: r
                .cases
                .iter()
                .map(|c| (pick(c).lower, pick(c).upper))
                .collect(),
        };
    let cras = est("CRAS", 2, &|c| &c.cras);
    let brs = est("BRS", 0, &|c| &c.brs);
    let bas = est("BAS", 3, &|c| &c.bas);
    let figs: [(&str, &str, Vec<&EstimatorBounds>); 4] = [
        (
            "fig4-12_cras.png",
            "Fig. 4-12: contact-region model, absolute sinkage (CRAS), simulated testbed (DP/W clipped to [-1.5, 2.6])",
            vec![&cras],
        ),
        (
            "fig4-13_brs.png",
            "Fig. 4-13: Bekker model, relative sinkage (BRS), simulated testbed",
            vec![&brs],
        ),
        (
            "fig4-14_bas.png",
            "Fig. 4-14: Bekker model, absolute sinkage (BAS), simulated testbed",
            vec![&bas],
        ),
        (
            "fig4-15_all.png",
            "Fig. 4-15: all approaches (CRAS, BRS, BAS), simulated testbed (DP/W clipped to [-1.5, 2.6])",
            vec![&cras, &brs, &bas],
        ),
    ];
    for (file, title, ests) in figs {
        let owned: Vec<EstimatorBounds> = ests
            .into_iter()
            .map(|e| EstimatorBounds {
                name: e.name.clone(),
                color: e.color,
                bounds: e.bounds.clone(),
            })
            .collect();
        let path = out.file(file);
        bounds_by_case(&path, title, &labels, &owned, &measured)?;
    }
    Ok(())
}

fn placement_text(p: Placement) -> &'static str {
    match p {
        Placement::Inside => "inside",
        Placement::BelowLower => "below the lower bound",
        Placement::AboveUpper => "above the upper bound",
    }
}

/// The markdown report: Table 4-5 ours beside the thesis's, the cases, notes.
pub fn markdown(r: &MechTestbedReport) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "## Table 4-5: average margin between measured DP/W and bound (simulated testbed, log {})\n\n",
        r.log
    ));
    s.push_str("| approach | lower, ours | lower, thesis | upper, ours | upper, thesis | cases bounded |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for row in &r.table_4_5 {
        s.push_str(&format!(
            "| {} | {} | {:.2} | {} | {:.2} | {} of {} |\n",
            row.estimator,
            num(row.lower_margin),
            row.thesis_lower_margin,
            num(row.upper_margin),
            row.thesis_upper_margin,
            row.bounded_cases,
            row.cases
        ));
    }
    s.push_str("\nCases outside their bounds (measured DP/W) or without bounds:\n\n");
    s.push_str("| approach | ours | thesis |\n|---|---|---|\n");
    for (row, (_, thesis)) in r.table_4_5.iter().zip(THESIS_OUTSIDE) {
        let mut parts: Vec<String> = row
            .outside
            .iter()
            .map(|(l, p)| format!("{l} {}", placement_text(*p)))
            .collect();
        parts.extend(row.unbounded.iter().map(|l| format!("{l}: no bound")));
        if parts.is_empty() {
            parts.push("none".into());
        }
        s.push_str(&format!(
            "| {} | {} | {thesis} |\n",
            row.estimator,
            parts.join("; ")
        ));
    }
    if let Some(bas) = r.table_4_5.iter().find(|row| row.estimator == "BAS") {
        s.push_str(&format!(
            "\nBAS without bentonite: lower margin {}, upper margin {} (thesis: 0.15 and 0.15).\n",
            num(bas.lower_margin_without_bentonite),
            num(bas.upper_margin_without_bentonite)
        ));
    }
    s.push_str("\n### Cases (high slip; DP/W)\n\n");
    s.push_str("| case | slips low/high | T [N m] | z [m] | z_rel [m] | measured | true | params in box | CRAS | BRS | BAS |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    let b = |x: &BoundResult| match (x.lower, x.upper) {
        (Some(l), Some(u)) => format!("[{l:.2}, {u:.2}]"),
        _ if x.error.is_some() => "rejected".to_string(),
        _ => "no match".to_string(),
    };
    for c in &r.cases {
        let m = &c.measurement;
        s.push_str(&format!(
            "| {} | {:.2}/{:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.label,
            m.low.commanded_slip,
            m.high.commanded_slip,
            m.high.torque_nm.map_or("—".into(), |v| format!("{v:.3}")),
            m.high.sinkage_m.map_or("—".into(), |v| format!("{v:.4}")),
            m.relative_sinkage_m()
                .map_or("—".into(), |v| format!("{v:.4}")),
            num(c.measured_dp_per_w),
            num(c.true_dp_per_w),
            c.true_params_in_table_4_2_box
                .map_or("—", |v| if v { "yes" } else { "no" }),
            b(&c.cras),
            b(&c.brs),
            b(&c.bas),
        ));
    }
    s.push_str(
        "\nMargins are the mean absolute difference between the measured DP/W (testbed force \
         sensor / load, median of the steady-state samples of the high-slip runs) and each \
         bound, over the cases that have bounds (thesis footnote 22). Medians of torque and \
         sinkage per terrain/load/slip as in 4.3.1; z_rel = z(high slip) - z(low slip). \
         The simulator's wheel-terrain physics is richer than the estimators' Bekker model \
         (slip-sinkage, per-run scatter) and some testbed terrains lie outside the \
         Table 4-2 box (modeling clay always; a run's scatter can push a terrain's K or n \
         past the box's edge), so bounds can miss, as in the thesis. The testbed soils \
         sink as published soils do (Wong 2008 Table 2.3; docs/chapter4.md).\n",
    );
    s
}
