//! `terralearn mech bounds ...`: DP/W bounds from measured torque and
//! sinkage (`terra_mech`, thesis 4.2.4), for one measurement typed on the
//! command line.

use anyhow::{Context, bail};
use serde::Serialize;
use terra_mech::{
    AbsoluteSinkageMeasurement, BoundOptimum, BoundsConfig, BoundsOutcome, DpwInterval,
    RelativeSinkageMeasurement, SlipMeasurement, TORTOISE_WHEEL, WheelGeometry, bas_bounds,
    brs_bounds, cras_bounds,
};

/// `terralearn mech ...`
#[derive(Debug, clap::Subcommand)]
pub enum MechCommand {
    /// Lower and upper bounds on DP/W from torque and sinkage (CRAS, BAS: one
    /// slip and absolute sinkage; BRS: two slips and the relative sinkage).
    Bounds(BoundsArgs),
}

/// Which estimator (4.2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Contact-region model, absolute sinkage (4.2.4.1, closed form).
    Cras,
    /// Bekker model, absolute sinkage (4.2.4.3, multistart SLSQP).
    Bas,
    /// Bekker model, relative sinkage between two slips (4.2.4.2).
    Brs,
}

/// Flags of `mech bounds`. SI units throughout.
#[derive(Debug, Clone, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct BoundsArgs {
    /// Estimator.
    #[arg(long, value_enum)]
    pub model: Model,
    /// CRAS/BAS: wheel torque T [N m].
    #[arg(long)]
    pub torque: Option<f64>,
    /// Vertical wheel load W [N] (CRAS/BAS; for BRS the default of both
    /// --load1 and --load2).
    #[arg(long)]
    pub load: Option<f64>,
    /// CRAS/BAS: absolute sinkage z [m].
    #[arg(long)]
    pub sinkage: Option<f64>,
    /// CRAS/BAS: slip ratio i (eq. 4-1).
    #[arg(long)]
    pub slip: Option<f64>,
    /// BRS: first (lower) slip ratio.
    #[arg(long)]
    pub slip1: Option<f64>,
    /// BRS: torque at the first slip [N m].
    #[arg(long)]
    pub torque1: Option<f64>,
    /// BRS: load at the first slip [N] (default --load).
    #[arg(long)]
    pub load1: Option<f64>,
    /// BRS: second slip ratio (DP/W is bounded at this slip).
    #[arg(long)]
    pub slip2: Option<f64>,
    /// BRS: torque at the second slip [N m].
    #[arg(long)]
    pub torque2: Option<f64>,
    /// BRS: load at the second slip [N] (default --load).
    #[arg(long)]
    pub load2: Option<f64>,
    /// BRS: relative sinkage z(second) - z(first) [m].
    #[arg(long)]
    pub relative_sinkage: Option<f64>,
    /// Wheel radius r [m] (default TORTOISE, 0.1 m).
    #[arg(long, default_value_t = TORTOISE_WHEEL.radius_m)]
    pub radius: f64,
    /// Wheel width b [m] (default TORTOISE, 0.051 m).
    #[arg(long, default_value_t = TORTOISE_WHEEL.width_m)]
    pub width: f64,
    /// BAS/BRS: random starts (>= 10).
    #[arg(long, default_value_t = BoundsConfig::default().starts)]
    pub starts: usize,
    /// BAS/BRS: seed of the random starts.
    #[arg(long, default_value_t = BoundsConfig::default().seed)]
    pub seed: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The `--json` object.
#[derive(Debug, Clone, Serialize)]
struct BoundsReport {
    model: Model,
    /// Some terrain in the model matches the measurements.
    feasible: bool,
    /// Lower DP/W bound (null when infeasible).
    lower: Option<f64>,
    /// Upper DP/W bound (null when infeasible).
    upper: Option<f64>,
    /// BAS/BRS: parameters and contact angles at the lower-bound optimum.
    lower_optimum: Option<BoundOptimum>,
    /// BAS/BRS: parameters and contact angles at the upper-bound optimum.
    upper_optimum: Option<BoundOptimum>,
    /// CRAS: contact angles of the closed form (theta2 = -theta1) [rad].
    cras_theta1_rad: Option<f64>,
    /// BAS/BRS: random starts whose projection reproduced the measurement.
    feasible_starts: Option<usize>,
    /// BAS/BRS: random starts tried.
    starts: Option<usize>,
    /// Infeasible only: smallest scaled residual any start reached.
    best_residual: Option<f64>,
    wheel_radius_m: f64,
    wheel_width_m: f64,
    /// The measurement as given (SI).
    measurement: serde_json::Value,
}

fn need(value: Option<f64>, flag: &str, model: &str) -> anyhow::Result<f64> {
    value.with_context(|| format!("--model {model} needs {flag}"))
}

/// Run the subcommand.
pub fn run(command: MechCommand) -> anyhow::Result<()> {
    match command {
        MechCommand::Bounds(args) => bounds(&args),
    }
}

fn bounds(a: &BoundsArgs) -> anyhow::Result<()> {
    let wheel = WheelGeometry {
        radius_m: a.radius,
        width_m: a.width,
        // The estimators ignore grousers (as the thesis did).
        grouser_count: 0,
        grouser_height_m: 0.0,
    };
    wheel
        .validate()
        .context("bad wheel geometry (--radius, --width)")?;
    let config = BoundsConfig {
        starts: a.starts,
        seed: a.seed,
        ..BoundsConfig::default()
    };
    let report = match a.model {
        Model::Cras | Model::Bas => {
            let name = if a.model == Model::Cras {
                "cras"
            } else {
                "bas"
            };
            for (v, flag) in [
                (a.slip1, "--slip1"),
                (a.slip2, "--slip2"),
                (a.torque1, "--torque1"),
                (a.torque2, "--torque2"),
                (a.relative_sinkage, "--relative-sinkage"),
            ] {
                if v.is_some() {
                    bail!(
                        "{flag} is for --model brs; --model {name} takes --torque, --load, --sinkage, --slip"
                    );
                }
            }
            let m = AbsoluteSinkageMeasurement {
                torque_nm: need(a.torque, "--torque T [N m]", name)?,
                load_n: need(a.load, "--load W [N]", name)?,
                sinkage_m: need(a.sinkage, "--sinkage Z [m]", name)?,
                slip: need(a.slip, "--slip I", name)?,
            };
            let measurement = serde_json::to_value(m)?;
            if a.model == Model::Cras {
                let b: DpwInterval = cras_bounds(&m, &wheel).context("invalid CRAS measurement")?;
                BoundsReport {
                    model: a.model,
                    feasible: true,
                    lower: Some(b.lower),
                    upper: Some(b.upper),
                    lower_optimum: None,
                    upper_optimum: None,
                    cras_theta1_rad: Some(m.theta1_rad(&wheel)?),
                    feasible_starts: None,
                    starts: None,
                    best_residual: None,
                    wheel_radius_m: wheel.radius_m,
                    wheel_width_m: wheel.width_m,
                    measurement,
                }
            } else {
                let outcome = bas_bounds(&m, &wheel, &config).context("invalid BAS measurement")?;
                from_outcome(a.model, &outcome, &wheel, measurement)
            }
        }
        Model::Brs => {
            if a.torque.is_some() || a.sinkage.is_some() || a.slip.is_some() {
                bail!(
                    "--model brs takes --slip1/--torque1/--load1, --slip2/--torque2/--load2 and \
                     --relative-sinkage (not --torque, --sinkage, --slip)"
                );
            }
            let m = RelativeSinkageMeasurement {
                first: SlipMeasurement {
                    slip: need(a.slip1, "--slip1", "brs")?,
                    torque_nm: need(a.torque1, "--torque1 [N m]", "brs")?,
                    load_n: need(a.load1.or(a.load), "--load1 (or --load) [N]", "brs")?,
                },
                second: SlipMeasurement {
                    slip: need(a.slip2, "--slip2", "brs")?,
                    torque_nm: need(a.torque2, "--torque2 [N m]", "brs")?,
                    load_n: need(a.load2.or(a.load), "--load2 (or --load) [N]", "brs")?,
                },
                relative_sinkage_m: need(a.relative_sinkage, "--relative-sinkage [m]", "brs")?,
            };
            let measurement = serde_json::to_value(m)?;
            let outcome = brs_bounds(&m, &wheel, &config).context("invalid BRS measurement")?;
            from_outcome(a.model, &outcome, &wheel, measurement)
        }
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_text(&report);
    }
    Ok(())
}

fn from_outcome(
    model: Model,
    outcome: &BoundsOutcome,
    wheel: &WheelGeometry,
    measurement: serde_json::Value,
) -> BoundsReport {
    let s = outcome.summary();
    let (lo, hi, fs, st, best) = match outcome {
        BoundsOutcome::Bounded(b) => (
            Some(b.lower),
            Some(b.upper),
            Some(b.feasible_starts),
            Some(b.starts),
            None,
        ),
        BoundsOutcome::NoMatchingTerrain(n) => {
            (None, None, None, Some(n.attempts), Some(n.best_residual))
        }
    };
    BoundsReport {
        model,
        feasible: s.feasible,
        lower: s.lower,
        upper: s.upper,
        lower_optimum: lo,
        upper_optimum: hi,
        cras_theta1_rad: None,
        feasible_starts: fs,
        starts: st,
        best_residual: best,
        wheel_radius_m: wheel.radius_m,
        wheel_width_m: wheel.width_m,
        measurement,
    }
}

fn print_text(r: &BoundsReport) {
    let name = match r.model {
        Model::Cras => "CRAS (contact-region model, absolute sinkage)",
        Model::Bas => "BAS (Bekker model, absolute sinkage)",
        Model::Brs => "BRS (Bekker model, relative sinkage)",
    };
    println!(
        "{name}, wheel r = {} m, b = {} m",
        r.wheel_radius_m, r.wheel_width_m
    );
    match (r.lower, r.upper) {
        (Some(lo), Some(hi)) => {
            println!("  DP/W lower bound: {lo:.4}");
            println!("  DP/W upper bound: {hi:.4}");
            if let (Some(f), Some(s)) = (r.feasible_starts, r.starts) {
                println!("  {f} of {s} random starts reproduced the measurement");
            }
        }
        _ => {
            println!(
                "  infeasible: no terrain in the model's parameter box (Table 4-2) reproduces \
                 these measurements, so there is no bound"
            );
            if let Some(b) = r.best_residual {
                println!("  (closest any start came: scaled residual {b:.3e})");
            }
        }
    }
}
