//! `terralearn run` — the main job: the terrain learning system for novel
//! environments (thesis 5.2, learner (b): classes A–E from the BAS lower
//! bound of DP/W at the 67 % Incremental Slip stage, two-stage visual
//! classifier with novelty, conservative DP/W at 80 %).
//!
//! By default it simulates the built-in `mars` scenario with seed 1 in
//! memory (stereo frames rendered on demand, ahead of the learner) and
//! writes into `results/run/<scenario>-<seed>/`: plan-view and 3-D map
//! images every `--every` frames and at the moments of Figs. 5-12 to 5-14,
//! the final map (images, `.npy` layers + JSON), `summary.md` +
//! `summary.json` and, because a simulation has truth, how right the map
//! was over distance travelled. `--log DIR` replays a recorded log instead
//! (evaluated when the log has a `truth/` folder).
//!
//! `--faults SHARE|FILE.toml` (with `--fault KIND=SHARE` and
//! `--fault-seed N`) injects seeded faults into what the learner reads —
//! dropped stereo frames, blank range, torque gaps, odometry jumps,
//! duplicated and out-of-order timestamps — and the summary counts them
//! beside what the learner did; `--fault-sweep 0,0.1,...` runs the
//! scenario at each share and reports how the map degrades
//! (docs/faults.md).
//!
//! The command is thin: the work is `terra_run` (it never goes through the
//! experiments crate); the learner inside it sees sensors only.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use terra_run::Reclassify;
use terra_run::{RunInput, RunOptions};

/// Flags of `terralearn run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in scenario name (mars, beach) or a scenario TOML file,
    /// simulated in memory; with --seeds a comma-separated list
    /// (`mars,beach`).
    #[arg(long, default_value = "mars", conflicts_with = "log")]
    pub scenario: String,
    /// Run N seeds (from --seed) of every scenario and report the final
    /// map's scores with 95 % confidence intervals (seeds.md, seeds.json,
    /// seeds.png; no map images). Default output folder:
    /// results/run/seeds-<scenarios>.
    #[arg(long, conflicts_with = "log")]
    pub seeds: Option<usize>,
    /// After every retrain, re-classify the remembered view of every
    /// mapped patch (`memory`, default) or keep the classification of the
    /// latest frame that saw a patch (`latest-frame`, the thesis).
    #[arg(long, value_enum, default_value_t = ReclassifyArg::Memory)]
    pub reclassify: ReclassifyArg,
    /// Simulation seed: the same scenario and seed give the same results.
    #[arg(long, default_value_t = 1, conflicts_with = "log")]
    pub seed: u64,
    /// Replay a recorded sensor log folder instead of simulating (written
    /// by `terralearn simulate --cameras`); evaluated when it has `truth/`.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Also write the learner's output over time as a ROS 2 MCAP bag: the
    /// map as `foxglove_msgs/Grid` and the rover path at every snapshot
    /// (docs/ros2-mcap.md; open it in Foxglove).
    #[arg(long, conflicts_with = "seeds")]
    pub mcap_out: Option<PathBuf>,
    /// Override the scenario's traverse distance, m (terrain that first
    /// appears beyond it, like mars's drift, moves to the same fraction of
    /// the shorter traverse).
    #[arg(long, conflicts_with = "log")]
    pub distance_m: Option<f64>,
    /// Output folder (default: results/run/<scenario>-<seed>, or
    /// results/run/<log folder name> with --log). An earlier run's folder
    /// is overwritten; any other non-empty folder is refused.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write map images every N stereo frames (besides the frames nearest
    /// to the moments of Figs. 5-12 to 5-14 and the last frame); 0 = only
    /// those.
    #[arg(long, default_value_t = 10)]
    pub every: usize,
    /// Use one stereo pair in N (frame indices that are multiples of N);
    /// the others are neither rendered nor read. The thesis computed range
    /// for one pair in five in its 5.1 experiments (5.1.3.3, footnote 29). `--every` counts the
    /// pairs used.
    #[arg(long, default_value_t = RunOptions::default().range_every as u32, value_parser = clap::value_parser!(u32).range(1..))]
    pub range_every: u32,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Inject seeded faults into what the learner reads (never the truth):
    /// a share for every kind (`0.2` or `20%`), or a TOML file of shares
    /// and shapes (docs/faults.md). Kinds: stereo_drop, blank_range,
    /// torque_gap, odometry_jump, duplicate_timestamp, out_of_order.
    #[arg(long, value_name = "SHARE|FILE.toml")]
    pub faults: Option<String>,
    /// Set one kind's share, after --faults (repeatable), e.g.
    /// `--fault stereo_drop=0.3 --fault out_of_order=0`.
    #[arg(long = "fault", value_name = "KIND=SHARE")]
    pub fault: Vec<String>,
    /// Seed of the fault draws (wins over a fault file's `seed`, which
    /// wins over --seed, the default).
    #[arg(long)]
    pub fault_seed: Option<u64>,
    /// Run the scenario at each of these fault shares (every kind at that
    /// share, comma-separated, e.g. `0,0.1,0.2,0.3,0.4,0.5`) and write how
    /// the final map's safety and informativeness degrade (faults.md,
    /// faults.json, faults.png); with --seeds N, N seeds per share.
    /// Default output folder: results/run/faults-<scenario>.
    #[arg(long, value_name = "SHARES", conflicts_with_all = ["log", "faults", "fault"])]
    pub fault_sweep: Option<String>,
}

/// The fault spec of `--faults`, `--fault` and `--fault-seed`, if any.
fn fault_spec(args: &Args) -> anyhow::Result<Option<terra_run::faults::FaultSpec>> {
    if args.faults.is_none() && args.fault.is_empty() {
        return Ok(None);
    }
    let seed = args.fault_seed.unwrap_or(args.seed);
    let mut spec = match &args.faults {
        Some(a) => terra_run::faults::FaultSpec::from_arg(a, seed)?,
        None => terra_run::faults::FaultSpec {
            seed,
            ..Default::default()
        },
    };
    if args.faults.is_none() || args.fault_seed.is_some() {
        spec.seed = seed;
    }
    for a in &args.fault {
        spec.apply_assignment(a)?;
    }
    spec.validate("--fault")?;
    Ok(Some(spec))
}

/// `--fault-sweep SHARES`.
fn run_fault_sweep(args: &Args, shares: &str, started: Instant) -> anyhow::Result<()> {
    check_distance(args.distance_m)?;
    let shares = shares
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .with_context(|| format!("--fault-sweep: {s:?} is not a share"))
        })
        .collect::<anyhow::Result<Vec<f64>>>()?;
    let scenario = load_scenario(&args.scenario, args.distance_m)?;
    let count = args.seeds.unwrap_or(1);
    if count == 0 || count > terra_run::seeds::MAX_SEEDS {
        bail!("--seeds {count}: give 1 to {}", terra_run::seeds::MAX_SEEDS);
    }
    let seeds: Vec<u64> = (0..count as u64)
        .map(|i| {
            args.seed
                .checked_add(i)
                .context("--seed: seeds overflow u64")
        })
        .collect::<anyhow::Result<_>>()?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("results")
            .join("run")
            .join(format!("faults-{}", scenario.name))
    });
    let input = terra_run::fault_sweep::SweepInput {
        scenario,
        seeds,
        shares,
    };
    let options = RunOptions {
        show_progress: !args.quiet,
        reclassify: args.reclassify.into(),
        range_every: args.range_every as usize,
        ..RunOptions::default()
    };
    let summary = terra_run::fault_sweep::run_fault_sweep(&input, &options, &out)
        .with_context(|| format!("terralearn run --fault-sweep into {}", out.display()))?;
    println!("{}", terra_run::fault_sweep::sweep_table(&summary));
    println!(
        "wrote {} ({} files: faults.md, faults.json, faults.png; {:.1} s wall)",
        out.display(),
        summary.files_written,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `--reclassify`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReclassifyArg {
    /// Re-classify the memory after every retrain.
    Memory,
    /// The thesis: a cell keeps the latest frame's classification.
    LatestFrame,
}

impl From<ReclassifyArg> for Reclassify {
    fn from(a: ReclassifyArg) -> Self {
        match a {
            ReclassifyArg::Memory => Reclassify::Memory,
            ReclassifyArg::LatestFrame => Reclassify::LatestFrame,
        }
    }
}

/// A scenario by name or file, shortened and with cameras on.
fn load_scenario(name: &str, distance_m: Option<f64>) -> anyhow::Result<terra_sim::Scenario> {
    let mut scenario =
        terra_sim::Scenario::load(name).with_context(|| format!("--scenario {name}"))?;
    if let Some(d) = distance_m {
        scenario = scenario.shortened(d);
    }
    // The learner needs the stereo pair (5.2); the belly camera is
    // not rendered (5.2 uses the logged sinkage, not belly images).
    scenario.cameras.enabled = true;
    scenario
        .validate(name)
        .with_context(|| format!("--scenario {name}"))?;
    Ok(scenario)
}

use super::check_distance;

/// `--seeds N`.
fn run_seeds(args: &Args, count: usize, started: Instant) -> anyhow::Result<()> {
    check_distance(args.distance_m)?;
    let names: Vec<&str> = args
        .scenario
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if names.is_empty() {
        bail!("--scenario {:?}: no scenario named", args.scenario);
    }
    let scenarios = names
        .iter()
        .map(|n| load_scenario(n, args.distance_m))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let input = terra_run::seeds::SeedsInput::new(scenarios, args.seed, count)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let tag: Vec<String> = input.scenarios.iter().map(|s| s.name.clone()).collect();
        PathBuf::from("results")
            .join("run")
            .join(format!("seeds-{}", tag.join("-")))
    });
    let options = RunOptions {
        show_progress: !args.quiet,
        reclassify: args.reclassify.into(),
        faults: fault_spec(args)?,
        range_every: args.range_every as usize,
        ..RunOptions::default()
    };
    let summary = terra_run::seeds::run_seeds(&input, &options, &out)
        .with_context(|| format!("terralearn run --seeds into {}", out.display()))?;
    println!("{}", terra_run::seeds::seeds_markdown(&summary));
    println!(
        "wrote {} ({} files: seeds.md, seeds.json, seeds.png; {:.1} s wall)",
        out.display(),
        summary.files_written,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    if let Some(shares) = &args.fault_sweep {
        return run_fault_sweep(&args, shares, started);
    }
    if let Some(n) = args.seeds {
        return run_seeds(&args, n, started);
    }
    let (input, default_name) = match &args.log {
        Some(dir) => {
            if !dir.is_dir() {
                bail!(
                    "--log {}: no such folder (give a log folder written by `terralearn simulate --cameras`)",
                    dir.display()
                );
            }
            let name = dir
                .file_name()
                .map_or_else(|| "log".to_string(), |n| n.to_string_lossy().into_owned());
            (RunInput::Log { dir: dir.clone() }, name)
        }
        None => {
            check_distance(args.distance_m)?;
            let scenario = load_scenario(&args.scenario, args.distance_m)?;
            let name = format!("{}-{}", scenario.name, args.seed);
            (
                RunInput::Simulation {
                    scenario: Box::new(scenario),
                    seed: args.seed,
                },
                name,
            )
        }
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join("run").join(default_name));
    let options = RunOptions {
        every: args.every,
        show_progress: !args.quiet,
        reclassify: args.reclassify.into(),
        faults: fault_spec(&args)?,
        range_every: args.range_every as usize,
        ..RunOptions::default()
    };
    let summary = terra_run::run_to_folder_with(&input, &options, &out, args.mcap_out.as_deref())
        .with_context(|| format!("terralearn run into {}", out.display()))?;
    if let Some(p) = &args.mcap_out {
        println!("wrote {} (map grids and rover path over time)", p.display());
    }
    println!("{}", terra_run::summary_brief(&summary));
    println!("{}", terra_run::timing_brief(&summary.outcome.timing));
    println!(
        "wrote {} ({} files; summary.md, map images under frames/ and final/; {:.1} s wall)",
        out.display(),
        summary.files_written,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
