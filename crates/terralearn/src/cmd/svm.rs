//! `terralearn svm train|predict` (owned by the terra_learn work).

/// Subcommands of `terralearn svm`.
#[derive(Debug, clap::Subcommand)]
pub enum SvmCommand {
    /// Train a model (LIBSVM svm-train flags).
    Train,
    /// Predict with a model (LIBSVM svm-predict flags).
    Predict,
}

/// Run the subcommand.
pub fn run(_command: SvmCommand) -> anyhow::Result<()> {
    anyhow::bail!("svm: not built yet")
}
