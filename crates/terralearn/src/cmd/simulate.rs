//! `terralearn simulate` (owned by the terra_sim work): write a simulated
//! sensor log and its truth from a built-in scenario or a scenario TOML.

use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

/// Flags of `terralearn simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in scenario name (beach, testbed, mars) or a scenario TOML file.
    #[arg(long, required_unless_present = "list")]
    pub scenario: Option<String>,
    /// Random seed: the same scenario and seed write the same bytes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output log directory (default: logs/<scenario>-<seed>).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// List the built-in scenarios and exit.
    #[arg(long)]
    pub list: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Render the stereo and belly cameras (`[cameras] enabled = true`),
    /// whatever the scenario says; frames are rendered while writing.
    #[arg(long, conflicts_with = "no_cameras")]
    pub cameras: bool,
    /// Do not render cameras, whatever the scenario says.
    #[arg(long)]
    pub no_cameras: bool,
    /// Override the scenario's traverse distance, m, as `run --distance-m`
    /// does (longer: the terrain grows to fit; shorter: terrain that first
    /// appears beyond it moves to the same fraction). Any length that one
    /// vibration WAV file holds: the microphone is streamed to disk.
    #[arg(long)]
    pub distance_m: Option<f64>,
    /// Output format: a terralearn log folder, or a ROS 2 MCAP bag of the
    /// sensors (no truth; `--out` is then the `.mcap` file; opens in
    /// Foxglove, docs/ros2-mcap.md).
    #[arg(long, default_value = "log", value_parser = ["log", "mcap"])]
    pub format: String,
    /// Chunk compression of `--format mcap`: zstd, lz4 or none.
    #[arg(long, default_value = "zstd")]
    pub compression: String,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.list {
        for (name, text) in terra_sim::BUILTINS {
            let s = terra_sim::Scenario::from_toml_str(text, &format!("builtin:{name}"))
                .with_context(|| format!("built-in scenario {name}"))?;
            println!("{name:8} {}", s.description);
        }
        return Ok(());
    }
    // Invariant: clap requires --scenario unless --list.
    let name = args.scenario.context("--scenario is required")?;
    super::check_distance(args.distance_m)?;
    let mut scenario = terra_sim::Scenario::load(&name).context("loading the scenario")?;
    if let Some(d) = args.distance_m {
        scenario = scenario.shortened(d);
        scenario
            .validate(&name)
            .with_context(|| format!("--scenario {name} --distance-m {d}"))?;
    }
    if args.cameras || args.no_cameras {
        scenario.cameras.enabled = args.cameras;
    }
    let mcap = args.format == "mcap";
    let compression = super::log::parse_compression(&args.compression)?;
    let default_out = std::path::PathBuf::from("logs").join(format!(
        "{}-{}{}",
        scenario.name,
        args.seed,
        if mcap { ".mcap" } else { "" }
    ));
    let bag = mcap.then(|| args.out.clone().unwrap_or_else(|| default_out.clone()));
    // A bag is exported from a scratch log beside it, removed afterwards.
    let scratch = bag.as_ref().map(|b| {
        let mut name = b.file_name().unwrap_or_default().to_os_string();
        name.push(".partial-log");
        b.with_file_name(name)
    });
    let out = match &scratch {
        Some(s) => s.clone(),
        None => args.out.unwrap_or(default_out),
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("simulating {msg} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} seed {}", scenario.name, args.seed));
    let started = Instant::now();
    // The microphone goes straight into the log's WAV file as it is
    // synthesized, so a traverse of any length fits in memory. An older
    // log's manifest goes first: until the new one is written the folder is
    // recognizably incomplete, never a believable mix of two logs.
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    terra_log::remove_if_present(&out.join(terra_log::MANIFEST_FILE))
        .with_context(|| format!("clearing the old log in {}", out.display()))?;
    let wav = out.join(terra_log::StreamKind::Vibration.file_name());
    let sim = terra_sim::simulate_to(
        &scenario,
        args.seed,
        terra_sim::VibrationTarget::Wav(&wav),
        &|f| {
            bar.set_position((f * 1000.0) as u64);
        },
    )
    .with_context(|| format!("simulating scenario {name}"))?;
    bar.set_message("writing (rendering camera frames)");
    sim.write_with_progress(&out, &|done, total| {
        bar.set_position((1000 * done / total.max(1)) as u64);
    })
    .with_context(|| format!("writing the log to {}", out.display()))?;
    bar.finish_and_clear();
    if let (Some(bag), Some(scratch)) = (&bag, &scratch) {
        if let Some(parent) = bag.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        super::log::export(scratch, bag, compression)?;
        std::fs::remove_dir_all(scratch)
            .with_context(|| format!("removing {}", scratch.display()))?;
    } else {
        println!(
            "wrote {} ({:.1} s wall)",
            out.display(),
            started.elapsed().as_secs_f64()
        );
    }
    println!("{}", sim.summary);
    Ok(())
}
