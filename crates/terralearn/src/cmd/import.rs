//! `terralearn import csv --mapping MAPPING.toml --out LOG_DIR FILES_OR_FOLDERS…`
//!
//! Turns a robot's CSV recordings into terralearn logs (format v2) as the
//! mapping describes them (docs/import.md). One run becomes the log
//! `LOG_DIR`; several runs become `LOG_DIR/<folder>_<run>/`. Runs with a
//! problem (a required file missing, malformed CSV, time going backwards)
//! are reported and skipped; the command fails only when no run could be
//! imported. Gaps and missing values are reported per run.

use std::path::PathBuf;

use anyhow::{Context, bail};
use terra_import::{ImportOutcome, Mapping, import_runs};

/// Subcommands of `terralearn import`.
#[derive(Debug, clap::Subcommand)]
pub enum ImportCommand {
    /// Import CSV recordings with a TOML mapping.
    Csv(CsvArgs),
    /// Import a ROS 2 MCAP bag with a TOML mapping (docs/ros2-mcap.md).
    Mcap(McapArgs),
}

/// Flags of `terralearn import mcap`.
#[derive(Debug, clap::Args)]
pub struct McapArgs {
    /// The bag (`.mcap`, rosbag2's default storage).
    pub bag: PathBuf,
    /// The mapping file: which topic is which stream, joints, camera
    /// mounting, rover (docs/ros2-mcap.md). Default: the topics terralearn
    /// itself writes (`simulate --format mcap`, `log export`).
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// Output log folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Only list the bag's topics, types and rates.
    #[arg(long)]
    pub dry_run: bool,
}

/// Flags of `terralearn import csv`.
#[derive(Debug, clap::Args)]
pub struct CsvArgs {
    /// The mapping file (e.g. examples/mappings/borealtc.toml).
    #[arg(long)]
    pub mapping: PathBuf,
    /// Output log folder (one run) or folder of logs (several runs).
    #[arg(long)]
    pub out: PathBuf,
    /// Print what would be imported without writing anything.
    #[arg(long)]
    pub dry_run: bool,
    /// CSV files, folders of runs, or a data folder with one sub-folder per terrain.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
}

/// Run the subcommand.
pub fn run(command: ImportCommand) -> anyhow::Result<()> {
    match command {
        ImportCommand::Csv(args) => csv(args),
        ImportCommand::Mcap(args) => mcap(args),
    }
}

fn mcap(args: McapArgs) -> anyhow::Result<()> {
    let mapping = match &args.mapping {
        Some(p) => terra_ros::McapMapping::from_file(p)?,
        None => terra_ros::McapMapping::terralearn(),
    };
    let started = std::time::Instant::now();
    if args.dry_run {
        print!("{}", terra_ros::summarize(&args.bag)?);
        return Ok(());
    }
    let report = terra_ros::import_bag(&args.bag, &mapping, &args.out)?;
    print!("{report}");
    let secs = started.elapsed().as_secs_f64();
    let mb = std::fs::metadata(&args.bag).map_or(0.0, |m| m.len() as f64 / 1e6);
    println!(
        "imported {} ({mb:.1} MB) in {secs:.2} s ({:.0} MB/s)",
        args.bag.display(),
        mb / secs.max(1e-9)
    );
    Ok(())
}

fn csv(args: CsvArgs) -> anyhow::Result<()> {
    let mapping = Mapping::from_file(&args.mapping)?;
    let started = std::time::Instant::now();
    let outcome = import_runs(&mapping, &args.inputs)?;
    print!("{}", report(&outcome));
    if outcome.runs.is_empty() {
        bail!(
            "no run could be imported ({} skipped; see above)",
            outcome.skipped.len()
        );
    }
    if args.dry_run {
        return Ok(());
    }
    let single = outcome.runs.len() == 1;
    for run in &outcome.runs {
        let dir = if single {
            args.out.clone()
        } else {
            args.out.join(&run.files.name)
        };
        terra_truth::write_log(&dir, &run.log, None)
            .with_context(|| format!("writing log {}", dir.display()))?;
    }
    println!(
        "wrote {} log{} to {} in {:.2} s{}",
        outcome.runs.len(),
        if single { "" } else { "s" },
        args.out.display(),
        started.elapsed().as_secs_f64(),
        if outcome.skipped.is_empty() {
            String::new()
        } else {
            format!("; {} run(s) skipped", outcome.skipped.len())
        }
    );
    Ok(())
}

/// The per-run report: streams with rows, rate, gaps and missing values;
/// skipped runs with the reason.
fn report(outcome: &ImportOutcome) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<22} {:<20} {:>8} {:>9} {:>5} {:>12} {:>6}  terrain",
        "run", "stream", "rows", "rate Hz", "gaps", "longest s", "NaN"
    );
    for r in &outcome.runs {
        let terrain = r
            .log
            .terrain_labels
            .as_ref()
            .map(|l| {
                l.iter()
                    .map(|a| a.terrain.as_str())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .unwrap_or_else(|| "-".to_owned());
        for (k, s) in r.streams.iter().enumerate() {
            let _ = writeln!(
                out,
                "{:<22} {:<20} {:>8} {:>9.3} {:>5} {:>12.3} {:>6}  {}",
                if k == 0 { r.files.name.as_str() } else { "" },
                s.kind.name(),
                s.rows,
                s.rate_hz,
                s.gaps,
                s.longest_step_s,
                s.nan_values,
                if k == 0 { terrain.as_str() } else { "" }
            );
        }
    }
    for s in &outcome.skipped {
        let _ = writeln!(out, "SKIPPED {}: {}", s.files.name, s.reason);
    }
    out
}
