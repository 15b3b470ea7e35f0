//! `terralearn log ...` (owned by the terra_log work).

/// Subcommands of `terralearn log`.
#[derive(Debug, clap::Subcommand)]
pub enum LogCommand {
    /// Summarize what a sensor log holds.
    Info {
        /// Log directory.
        dir: std::path::PathBuf,
    },
}

/// Run the subcommand.
pub fn run(_command: LogCommand) -> anyhow::Result<()> {
    anyhow::bail!("log: not built yet")
}
