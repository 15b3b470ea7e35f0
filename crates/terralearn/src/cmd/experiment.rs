//! `terralearn experiment NAME|all`: regenerate a thesis table or figure on
//! simulated data and print ours beside the thesis's (`terra_eval`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use terra_eval::experiment::{ALL, Entry, Overrides, find};
use terra_report::index::{IndexEntry, write_index};
use terra_report::output::OutputDir;

/// Flags shared by every experiment.
#[derive(Debug, Clone, clap::Args)]
pub struct Common {
    /// Output folder (default: results/<experiment>; for `all`, one
    /// sub-folder per experiment under this folder, default results/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Tiny data sets (short traverses, small grid): seconds instead of
    /// minutes, for smoke tests. Results are not comparable to the thesis.
    #[arg(long)]
    pub tiny: bool,
    /// Override the distance of each traverse, m.
    #[arg(long)]
    pub distance_m: Option<f64>,
    /// Override the seed of the first traverse.
    #[arg(long)]
    pub seed: Option<u64>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Stereo range of the Chapter 3 and 5.1 data sets (visual-classifier,
    /// novelty, self-supervised): `matched` (render the right image and
    /// match the pair, as the built-in beach does; the default) or `model`
    /// (the range error model; about half the time).
    #[arg(long, value_parser = ["model", "matched"])]
    pub stereo_range: Option<String>,
}

/// `terralearn experiment ...`
#[derive(Debug, clap::Subcommand)]
pub enum ExperimentCommand {
    /// Fig. 2-4 (vibration classifier ROC, fraction classified vs. confidence) and Fig. 2-5 (PCA).
    Vibration(Common),
    /// Table 2-2 (k-means on torque features under induced slip) and Figs. 2-6, 2-7.
    TorqueClustering(Common),
    /// Table 4-5, Figs. 4-12 to 4-15 (CRAS, BRS, BAS DP/W bounds on the simulated testbed).
    MechTestbed(Common),
    /// Fig. 4-16 (BAS DP/W bounds along simulated beach traverses, with the true DP/W).
    MechBeach(Common),
    /// Table 3-1 and Fig. 3-5 (visual terrain classifier on six simulated beach data sets).
    VisualClassifier(Common),
    /// Table 3-2, Figs. 3-6 and 3-7 (two-class SVM vs one-class SVM vs mixture of Gaussians novelty detection).
    Novelty(Common),
    /// Tables 5-1, 5-2 and Figs. 5-8 to 5-10 (self-supervised local and remote training vs manual supervision).
    SelfSupervised(Common),
    /// Figs. 5-12 to 5-14 (the 5.2 terrain learning system on a simulated 10 m beach traverse) and the accuracy of its DP/W map against truth.
    LearningSystem(Common),
    /// Fig. 2-4 on real data: the Chapter 2 vibration SVM on BorealTC-layout
    /// recordings (one folder per terrain, imu_*.csv / pro_*.csv runs),
    /// run-grouped cross-validation, channel sets compared. Not part of `all`
    /// (it needs the data set).
    Borealtc(BorealtcArgs),
    /// Every simulated experiment above, and index.md listing their tables and figures.
    All(Common),
}

/// Flags of `terralearn experiment borealtc`.
#[derive(Debug, Clone, clap::Args)]
pub struct BorealtcArgs {
    /// Data folder with one sub-folder per terrain (default ../shared/data/borealtc).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Import mapping (default: the shipped examples/mappings/borealtc.toml).
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// Window length, s (default 2).
    #[arg(long)]
    pub window_s: Option<f64>,
    /// Output folder (default results/borealtc).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// 1 s windows, 2 folds, a 2 x 1 grid: seconds, for smoke tests.
    #[arg(long)]
    pub tiny: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

fn run_borealtc(a: &BorealtcArgs) -> anyhow::Result<()> {
    use terra_eval::borealtc;
    let started = Instant::now();
    let data = a
        .data
        .clone()
        .unwrap_or_else(|| PathBuf::from(borealtc::DEFAULT_DATA_DIR));
    if !data.is_dir() {
        anyhow::bail!(
            "experiment borealtc: data folder {} not found. {}",
            data.display(),
            borealtc::DATA_HINT
        );
    }
    let mut cfg = if a.tiny {
        borealtc::BorealTcConfig::tiny(&data)
    } else {
        borealtc::BorealTcConfig {
            data_dir: data,
            ..borealtc::BorealTcConfig::default()
        }
    };
    cfg.mapping = a.mapping.clone();
    if let Some(w) = a.window_s {
        cfg.window_s = w;
    }
    cfg.progress = !a.quiet;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| OutputDir::default_path(borealtc::NAME));
    let mut out = open(&dir)?;
    let report = borealtc::run(&cfg).context("experiment borealtc (Fig. 2-4 on real data)")?;
    borealtc::write(&report, &mut out).context("writing the borealtc report")?;
    println!("{}", borealtc::markdown(&report));
    report_written(&out, started);
    Ok(())
}

impl ExperimentCommand {
    /// The experiment this subcommand runs (`None`: all of them) and its
    /// flags; `Err` for `borealtc`, which has flags of its own.
    fn parts(&self) -> Result<(Option<&'static str>, &Common), &BorealtcArgs> {
        use terra_eval::experiment::Experiment as E;
        use terra_eval::{learning_system as ls, mech, novelty, self_supervised as ss};
        use terra_eval::{torque, vibration, visual_classifier as vc};
        Ok(match self {
            ExperimentCommand::Borealtc(a) => return Err(a),
            ExperimentCommand::Vibration(c) => (Some(vibration::Vibration::NAME), c),
            ExperimentCommand::TorqueClustering(c) => (Some(torque::TorqueClustering::NAME), c),
            ExperimentCommand::MechTestbed(c) => (Some(mech::testbed::MechTestbed::NAME), c),
            ExperimentCommand::MechBeach(c) => (Some(mech::beach::MechBeach::NAME), c),
            ExperimentCommand::VisualClassifier(c) => {
                (Some(vc::VisualClassifierExperiment::NAME), c)
            }
            ExperimentCommand::Novelty(c) => (Some(novelty::Novelty::NAME), c),
            ExperimentCommand::SelfSupervised(c) => (Some(ss::SelfSupervised::NAME), c),
            ExperimentCommand::LearningSystem(c) => (Some(ls::LearningSystem::NAME), c),
            ExperimentCommand::All(c) => (None, c),
        })
    }
}

fn overrides(c: &Common) -> Overrides {
    Overrides {
        distance_m: c.distance_m,
        seed: c.seed,
        show_progress: !c.quiet,
        stereo_range: c.stereo_range.as_deref().map(|r| match r {
            "matched" => terra_sim::RangeSource::Matched,
            _ => terra_sim::RangeSource::Model,
        }),
    }
}

fn open(dir: &std::path::Path) -> anyhow::Result<OutputDir> {
    OutputDir::create(dir).with_context(|| format!("creating the output folder {}", dir.display()))
}

fn report_written(out: &OutputDir, started: Instant) {
    println!(
        "wrote {} ({} files, {:.1} s)",
        out.path().display(),
        out.written().len(),
        started.elapsed().as_secs_f64()
    );
}

/// Run one experiment into `dir`, print its report and what it wrote.
fn run_one(entry: &Entry, c: &Common, dir: PathBuf) -> anyhow::Result<()> {
    let started = Instant::now();
    let mut out = open(&dir)?;
    let markdown = entry
        .run(c.tiny, &overrides(c), &mut out)
        .with_context(|| format!("experiment {} ({})", entry.name, entry.regenerates))?;
    println!("{markdown}");
    report_written(&out, started);
    Ok(())
}

/// Run the subcommand.
pub fn run(command: ExperimentCommand) -> anyhow::Result<()> {
    let (name, c) = match command.parts() {
        Ok(parts) => parts,
        Err(args) => return run_borealtc(args),
    };
    if let Some(name) = name {
        let entry = find(name).with_context(|| format!("unknown experiment {name}"))?;
        let dir = c
            .out
            .clone()
            .unwrap_or_else(|| OutputDir::default_path(entry.name));
        return run_one(entry, c, dir);
    }
    let root = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(terra_report::output::DEFAULT_RESULTS_DIR));
    // Run every experiment even if one fails, so the index shows what was
    // regenerated; report the failures at the end.
    let mut failed = Vec::new();
    for entry in &ALL {
        if let Err(e) = run_one(entry, c, root.join(entry.name)) {
            eprintln!("error: {e:#}");
            failed.push(entry.name);
        }
    }
    let entries: Vec<IndexEntry> = ALL
        .iter()
        .map(|e| IndexEntry::new(e.name, e.regenerates))
        .collect();
    let index = write_index(&root, &entries)
        .with_context(|| format!("writing the index in {}", root.display()))?;
    println!("index of every table and figure: {}", index.display());
    if failed.is_empty() {
        Ok(())
    } else {
        anyhow::bail!("experiments failed: {}", failed.join(", "))
    }
}
