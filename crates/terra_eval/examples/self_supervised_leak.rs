//! Tables 5-1 and 5-2 with the remote memory as it was before issue 14:
//! every range frame stored, the hand-labelled test frames included (the
//! leak), to compare with `terralearn experiment self-supervised`.
//!
//! `cargo run --release -p terra_eval --example self_supervised_leak -- [--tiny] [OUT_DIR]`
//! (default `results/self-supervised-leak`). Prints the markdown report.

use std::path::PathBuf;

use terra_eval::experiment::Experiment;
use terra_eval::self_supervised::{SelfSupervised, SelfSupervisedConfig};
use terra_report::output::OutputDir;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let tiny = args.iter().any(|a| a == "--tiny");
    let out = args.iter().find(|a| !a.starts_with("--")).map_or_else(
        || PathBuf::from("results/self-supervised-leak"),
        PathBuf::from,
    );
    let config = SelfSupervisedConfig {
        test_exclusion_s: None,
        show_progress: true,
        ..if tiny {
            SelfSupervisedConfig::tiny()
        } else {
            SelfSupervisedConfig::default()
        }
    };
    let mut dir = OutputDir::create(&out)?;
    let report = SelfSupervised::run(&config, &mut dir)?;
    println!("{}", SelfSupervised::markdown(&report));
    Ok(())
}
