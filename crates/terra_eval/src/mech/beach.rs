//! `mech-beach`: Fig. 4-16 (4.3.2, 4.4.2) on simulated beach traverses.
//!
//! For every Incremental Slip cycle, `terra_system::mech_measure` takes the
//! median torque and absolute sinkage of the second half of the 50 % slip
//! state from the **sensor** log (load: the static right-front load), and
//! BAS bounds DP/W. The thesis had no drawbar-pull measurement on the beach
//! and judged the bounds by consistency with the terrain classes; our
//! simulator knows the true DP/W, so we also report how often it falls
//! outside the bounds. Truth (class under the wheel, true DP/W) is read
//! only for scoring and for the figure's background.

use serde::Serialize;
use terra_core::{TerrainClass, Timestamp, TractionClass};
use terra_log::BehaviorState;
use terra_mech::{BoundsConfig, WheelGeometry, bas_bounds};
use terra_sim::Scenario;
use terra_sim::scenario::BehaviorKind;
use terra_system::mech_measure::{
    CycleOutcome, SlipCycleMeasurement, median, slip_state_measurements,
};
use terra_truth::WheelStateSample;

use super::{BoundResult, Placement, mean, num};
use crate::data::{simulate_traverse, with_drive};
use crate::error::{EvalError, Result};
use terra_report::bounds::{Band, TrackFigure, bounds_along_track};
use terra_report::output::{OutputDir, pct, pct_opt};
use terra_report::progress;
use terra_run::RunError;
use terra_truth::label::{TruthLabel, label_over};

/// Experiment name (output folder, CLI subcommand).
pub const NAME: &str = "mech-beach";

crate::experiment::experiment! {
    /// The experiment: Fig. 4-16 (BAS DP/W bounds along simulated beach traverses, with the true DP/W).
    MechBeach(MechBeachConfig => MechBeachReport), "Fig. 4-16",
    |c, o| {
        c.distance_m = o.distance_m.or(c.distance_m);
        o.set_seed(&mut c.first_seed);
    }
}

/// Settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechBeachConfig {
    /// Scenario (built-in name or TOML file); must drive Incremental Slip.
    pub scenario: String,
    /// Number of traverses (seeds `first_seed ..`).
    pub traverses: usize,
    /// Seed of the first traverse.
    pub first_seed: u64,
    /// Distance per traverse, m (`None`: the scenario's; the thesis drove 11 m).
    pub distance_m: Option<f64>,
    /// Slip state measured (`slip_50` for Ch. 4, `slip_67` for Ch. 5).
    pub state: BehaviorState,
    /// BAS optimizer settings.
    pub bounds: BoundsConfig,
    /// Draw a progress bar on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for MechBeachConfig {
    fn default() -> Self {
        MechBeachConfig {
            scenario: "beach".to_string(),
            traverses: 3,
            first_seed: 1,
            distance_m: None,
            state: BehaviorState::Slip50,
            bounds: BoundsConfig::default(),
            show_progress: true,
        }
    }
}

impl MechBeachConfig {
    /// One short traverse (seconds, for tests).
    pub fn tiny() -> Self {
        MechBeachConfig {
            traverses: 1,
            distance_m: Some(2.0),
            ..Self::default()
        }
    }
}

/// One slip cycle: measurement, BAS bounds, truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleResult {
    /// Log name.
    pub traverse: String,
    /// What the sensor log gave (window, position, medians or "no measurement").
    pub measurement: SlipCycleMeasurement,
    /// BAS bounds.
    pub bas: BoundResult,
    /// Table 5-3 class of the BAS lower bound.
    pub traction_class: Option<TractionClass>,
    /// True class under the right-front wheel over the window (`None`:
    /// mixed or unclassed).
    pub true_class: Option<TerrainClass>,
    /// True DP/W over the window (median of DP/W in the truth wheel state).
    pub true_dp_per_w: Option<f64>,
    /// Where the true DP/W lies relative to the bounds.
    pub placement: Option<Placement>,
}

/// Scores over a set of cycles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// Class name, or `all`.
    pub class: String,
    /// Cycles.
    pub cycles: usize,
    /// Cycles without a measurement (no sinkage in the window, ...).
    pub no_measurement: usize,
    /// Measured cycles for which BAS found no matching terrain.
    pub no_matching_terrain: usize,
    /// Cycles with bounds and truth.
    pub bounded: usize,
    /// Of those, true DP/W below the lower bound (optimistic: dangerous).
    pub below_lower: usize,
    /// Of those, true DP/W above the upper bound (pessimistic: safe).
    pub above_upper: usize,
    /// (below + above) / bounded.
    pub fraction_outside: Option<f64>,
    /// Mean lower bound.
    pub mean_lower: Option<f64>,
    /// Mean upper bound.
    pub mean_upper: Option<f64>,
    /// Mean true DP/W of the bounded cycles.
    pub mean_true: Option<f64>,
}

/// Everything the experiment computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechBeachReport {
    /// Settings.
    pub config: MechBeachConfig,
    /// Every cycle of every traverse.
    pub cycles: Vec<CycleResult>,
    /// All cycles, then per true class (sand, rock, beach grass, mixed).
    pub scores: Vec<Score>,
}

fn true_dp_per_w(wheel: &[WheelStateSample], from: Timestamp, to: Timestamp) -> Option<f64> {
    let mut v: Vec<f64> = wheel[terra_log::samples_between_by(wheel, |s| s.t, from, to)]
        .iter()
        .filter(|s| s.load_n > 0.0)
        .map(|s| s.drawbar_pull_n / s.load_n)
        .collect();
    median(&mut v)
}

fn score(class: &str, cycles: &[&CycleResult]) -> Score {
    let bounded: Vec<&&CycleResult> = cycles.iter().filter(|c| c.placement.is_some()).collect();
    let count = |p: Placement| bounded.iter().filter(|c| c.placement == Some(p)).count();
    let (below, above) = (count(Placement::BelowLower), count(Placement::AboveUpper));
    Score {
        class: class.to_string(),
        cycles: cycles.len(),
        no_measurement: cycles
            .iter()
            .filter(|c| c.measurement.outcome.measurement().is_none())
            .count(),
        no_matching_terrain: cycles
            .iter()
            .filter(|c| c.measurement.outcome.measurement().is_some() && c.bas.lower.is_none())
            .count(),
        bounded: bounded.len(),
        below_lower: below,
        above_upper: above,
        fraction_outside: (!bounded.is_empty())
            .then(|| (below + above) as f64 / bounded.len() as f64),
        mean_lower: mean(
            &bounded
                .iter()
                .filter_map(|c| c.bas.lower)
                .collect::<Vec<_>>(),
        ),
        mean_upper: mean(
            &bounded
                .iter()
                .filter_map(|c| c.bas.upper)
                .collect::<Vec<_>>(),
        ),
        mean_true: mean(
            &bounded
                .iter()
                .filter_map(|c| c.true_dp_per_w)
                .collect::<Vec<_>>(),
        ),
    }
}

/// Run the experiment: simulate, measure, bound, score, write JSON,
/// markdown and Fig. 4-16 (first traverse) into `out`.
///
/// # Errors
/// Simulation, log, configuration or output errors; no slip cycles.
pub fn run(config: &MechBeachConfig, out: &mut OutputDir) -> Result<MechBeachReport> {
    if config.traverses == 0 {
        return Err(EvalError::Config(
            "mech-beach needs at least one traverse".into(),
        ));
    }
    let mut scenario =
        Scenario::load(&config.scenario).map_err(|e| EvalError::Config(e.to_string()))?;
    // Chapter 4 needs no images: skip rendering the cameras (minutes per traverse).
    scenario.cameras.enabled = false;
    if let Some(d) = config.distance_m {
        let name = scenario.name.clone();
        scenario = with_drive(scenario, &name, BehaviorKind::IncrementalSlip, d)?;
    }
    let work = tempfile::tempdir().map_err(|source| RunError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    let bar = progress::bar(
        config.traverses as u64,
        "beach traverses",
        config.show_progress,
    );
    let mut cycles = Vec::new();
    for i in 0..config.traverses {
        let t = simulate_traverse(&scenario, config.first_seed + i as u64, work.path())?;
        let rover = &t.sensors.manifest.rover;
        let wheel = WheelGeometry {
            radius_m: rover.wheel_radius_m,
            width_m: rover.wheel_width_m,
            // The estimator's Bekker model has no grousers (as in the thesis).
            grouser_count: 0,
            grouser_height_m: 0.0,
        };
        // The sensor path.
        let measured = slip_state_measurements(&t.sensors, config.state)
            .map_err(|e| EvalError::learn(format!("slip measurements of {}", t.name), e))?;
        // The truth path.
        let wheel_truth = t.truth.wheel_state.as_deref().unwrap_or_default();
        for m in measured {
            let bas = match m.outcome {
                CycleOutcome::Measured(a) => {
                    BoundResult::from_outcome(bas_bounds(&a, &wheel, &config.bounds))
                }
                CycleOutcome::NoMeasurement { reason } => {
                    BoundResult::rejected(&format!("no measurement: {reason:?}"))
                }
            };
            let true_class = match label_over(wheel_truth, m.start, m.end) {
                TruthLabel::Pure(c) => Some(c),
                _ => None,
            };
            let truth = true_dp_per_w(wheel_truth, m.start, m.end);
            let placement = truth.and_then(|v| bas.position_of(v));
            cycles.push(CycleResult {
                traverse: t.name.clone(),
                measurement: m,
                traction_class: bas.lower.map(TractionClass::from_dpw_lower_bound),
                bas,
                true_class,
                true_dp_per_w: truth,
                placement,
            });
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if cycles.is_empty() {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: format!(
                "no {} states in the traverses; use an Incremental Slip scenario or a longer distance",
                config.state
            ),
        });
    }
    let all: Vec<&CycleResult> = cycles.iter().collect();
    let mut scores = vec![score("all", &all)];
    for class in [
        TerrainClass::Sand,
        TerrainClass::Rock,
        TerrainClass::BeachGrass,
    ] {
        let of: Vec<&CycleResult> = cycles
            .iter()
            .filter(|c| c.true_class == Some(class))
            .collect();
        scores.push(score(class.name(), &of));
    }
    let mixed: Vec<&CycleResult> = cycles.iter().filter(|c| c.true_class.is_none()).collect();
    scores.push(score("mixed/unclassed", &mixed));
    let report = MechBeachReport {
        config: config.clone(),
        cycles,
        scores,
    };
    out.write_json(&format!("{NAME}.json"), &report)?;
    out.write_text(&format!("{NAME}.md"), &markdown(&report))?;
    figure(&report, out)?;
    Ok(report)
}

fn class_color(c: Option<TerrainClass>) -> terra_report::plot::RGBColor {
    match c {
        Some(TerrainClass::Sand) => terra_report::plot::color(0),
        Some(TerrainClass::BeachGrass) => terra_report::plot::color(1),
        Some(TerrainClass::Rock) => terra_report::plot::color(2),
        _ => terra_report::plot::color(5),
    }
}

fn figure(r: &MechBeachReport, out: &mut OutputDir) -> Result<()> {
    let Some(first) = r.cycles.first().map(|c| c.traverse.clone()) else {
        return Ok(());
    };
    let cyc: Vec<(&CycleResult, f64)> = r
        .cycles
        .iter()
        .filter(|c| c.traverse == first)
        .filter_map(|c| Some((c, c.measurement.wheel_position_m?[0])))
        .collect();
    let mut bands = Vec::new();
    for (k, (c, x)) in cyc.iter().enumerate() {
        let left = if k > 0 {
            0.5 * (cyc[k - 1].1 + x)
        } else {
            x - 0.25
        };
        let right = if k + 1 < cyc.len() {
            0.5 * (cyc[k + 1].1 + x)
        } else {
            x + 0.25
        };
        bands.push(Band {
            x0: left,
            x1: right,
            color: class_color(c.true_class),
        });
    }
    let classes: Vec<(String, terra_report::plot::RGBColor)> = [
        Some(TerrainClass::Sand),
        Some(TerrainClass::Rock),
        Some(TerrainClass::BeachGrass),
        None,
    ]
    .into_iter()
    .filter(|c| cyc.iter().any(|(x, _)| x.true_class == *c))
    .map(|c| {
        (
            c.map_or("mixed".to_string(), |c| c.name().to_string()),
            class_color(c),
        )
    })
    .collect();
    let bounds: Vec<(f64, f64, f64)> = cyc
        .iter()
        .filter_map(|(c, x)| Some((*x, c.bas.lower?, c.bas.upper?)))
        .collect();
    let truth: Vec<(f64, f64)> = cyc
        .iter()
        .filter_map(|(c, x)| Some((*x, c.true_dp_per_w?)))
        .collect();
    let unbounded: Vec<f64> = cyc
        .iter()
        .filter(|(c, _)| c.bas.lower.is_none())
        .map(|(_, x)| *x)
        .collect();
    let title = format!(
        "Fig. 4-16: BAS bounds along simulated beach traverse {first} ({} state, second half)",
        r.config.state
    );
    let path = out.file("fig4-16_bas_beach.png");
    Ok(bounds_along_track(
        &path,
        &TrackFigure {
            title: &title,
            bands: &bands,
            classes: &classes,
            bounds: &bounds,
            truth: &truth,
            unbounded: &unbounded,
        },
    )?)
}

/// The markdown report.
pub fn markdown(r: &MechBeachReport) -> String {
    let mut s = String::new();
    let traverses = r.config.traverses;
    s.push_str(&format!(
        "## Fig. 4-16: BAS bounds on simulated beach traverses ({traverses} traverse(s), {} state, second half)\n\n",
        r.config.state
    ));
    s.push_str("| true class | cycles | no measurement | no matching terrain | bounded | truth below lower | truth above upper | fraction outside | mean lower | mean upper | mean true DP/W |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for sc in &r.scores {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            sc.class,
            sc.cycles,
            sc.no_measurement,
            sc.no_matching_terrain,
            sc.bounded,
            sc.below_lower,
            sc.above_upper,
            pct_opt(sc.fraction_outside),
            num(sc.mean_lower),
            num(sc.mean_upper),
            num(sc.mean_true),
        ));
    }
    if let Some(all) = r.scores.first() {
        s.push_str(&format!(
            "\nTrue DP/W outside the BAS bounds at {} of the {} bounded positions ({}).\n",
            all.below_lower + all.above_upper,
            all.bounded,
            all.fraction_outside.map_or("—".to_string(), pct)
        ));
    }
    s.push_str(
        "\nThesis (4.4.2, one 11 m traverse, no drawbar-pull measurement): bounds lowest on \
         beach grass, highest on rock, sand in between; consistency with the classes was the \
         only check. Here the simulator's true DP/W (median over the window, true load) is \
         compared with BAS bounds computed from the measured torque, the measured absolute \
         sinkage and the static wheel load. The truth physics adds grousers and slip-sinkage, \
         and beach grass lies outside the Table 4-2 box, so misses are expected there.\n",
    );
    s
}
