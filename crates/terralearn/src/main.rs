//! `terralearn` — the command-line program.
//!
//! A thin layer: each subcommand lives in `cmd/<name>.rs`, parses its flags
//! with clap, calls the library crates and reports with `anyhow` errors that
//! name the input and the problem. See README.md for the commands.

// The flags' doc comments are clap's `--help` text, written in the usual
// command-line notation (`results/<name>`, `[options]`, units as `[m]`),
// not rustdoc markdown; rustdoc of this binary is not published.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;

/// Self-supervised terrain learning for planetary rovers (Brooks 2009).
#[derive(Debug, Parser)]
#[command(name = "terralearn", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job: the terrain learning system of thesis 5.2 on the
    /// built-in `mars` scenario (or --scenario, --log), writing the terrain
    /// property map over time and how right it was.
    Run(cmd::run::Args),
    /// Write a simulated sensor log (and its truth) from a scenario.
    Simulate(cmd::simulate::Args),
    /// Import real robot recordings (CSV + a TOML mapping) as sensor logs.
    #[command(subcommand)]
    Import(cmd::import::ImportCommand),
    /// Inspect sensor logs.
    #[command(subcommand)]
    Log(cmd::log::LogCommand),
    /// Proprioceptive features on plain files (.npy, WAV).
    #[command(subcommand)]
    Features(cmd::features::FeaturesCommand),
    /// LIBSVM-compatible SVM training and prediction.
    #[command(subcommand)]
    Svm(cmd::svm::SvmCommand),
    /// Regenerate a thesis table or figure on simulated data (ours beside the thesis's).
    #[command(subcommand)]
    Experiment(cmd::experiment::ExperimentCommand),
    /// Terramechanics: DP/W bounds from wheel torque and sinkage (Ch. 4).
    #[command(subcommand)]
    Mech(cmd::mech::MechCommand),
    /// Show one stereo frame of a log: image, valid-range mask, 20 cm patch grid.
    View(cmd::view::Args),
    /// Match a rectified stereo pair (semi-global matching): disparity,
    /// optional range and preview PNG.
    Stereo(cmd::stereo::Args),
}

/// Exit quietly (status 141, as a shell reports SIGPIPE) when whoever reads
/// our standard output goes away (`terralearn log info DIR | head`):
/// `println!` panics on a broken pipe, and a panic message there would only
/// confuse. Every other panic keeps the default report.
fn quiet_on_broken_pipe() {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default_hook(info);
    }));
}

fn main() -> ExitCode {
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => cmd::run::run(args),
        Command::Simulate(args) => cmd::simulate::run(args),
        Command::Import(command) => cmd::import::run(command),
        Command::Log(command) => cmd::log::run(command),
        Command::Features(command) => cmd::features::run(command),
        Command::Svm(command) => cmd::svm::run(command),
        Command::Experiment(command) => cmd::experiment::run(command),
        Command::Mech(command) => cmd::mech::run(command),
        Command::View(args) => cmd::view::run(args),
        Command::Stereo(args) => cmd::stereo::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
