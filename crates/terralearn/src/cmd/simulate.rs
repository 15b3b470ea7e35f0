//! `terralearn simulate` (owned by the terra_sim work).

/// Flags of `terralearn simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in scenario name (beach, testbed, mars) or a scenario TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output log directory.
    #[arg(long)]
    pub out: std::path::PathBuf,
}

/// Run the subcommand.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("simulate: not built yet")
}
