//! The error type of `terra_eval`.

use std::path::PathBuf;

/// What can go wrong running an experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The simulator refused the scenario or failed.
    #[error("simulating scenario {scenario} with seed {seed}: {message}")]
    Simulation {
        /// Scenario name.
        scenario: String,
        /// Seed.
        seed: u64,
        /// The simulator's message.
        message: String,
    },
    /// A simulated log could not be read back.
    #[error("reading the simulated log {path}: {source}")]
    Log {
        /// Log folder.
        path: PathBuf,
        /// The reader's error (names the file).
        source: terra_log::LogError,
    },
    /// A log lacks a stream or truth part the experiment needs.
    #[error(
        "log {log}: {what} is missing; simulate a traverse scenario (it writes every stream and truth/)"
    )]
    Missing {
        /// Log name.
        log: String,
        /// What is missing.
        what: &'static str,
    },
    /// A learner failed (bad data or parameters).
    #[error("{what}: {message}")]
    Learn {
        /// Which step.
        what: String,
        /// The learner's message.
        message: String,
    },
    /// Too little usable data for the experiment.
    #[error("experiment {experiment} has no usable data: {reason}")]
    NoData {
        /// Experiment name.
        experiment: &'static str,
        /// Why, and what to change.
        reason: String,
    },
    /// A configuration value is out of range.
    #[error("invalid experiment configuration: {0}")]
    Config(String),
    /// Writing an output file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The learner's run over a traverse failed (`terra_run`).
    #[error(transparent)]
    Run(#[from] terra_run::RunError),
    /// Drawing a figure or writing a report file failed (`terra_report`).
    #[error(transparent)]
    Report(#[from] terra_report::ReportError),
}

/// Result with [`EvalError`].
pub type Result<T, E = EvalError> = std::result::Result<T, E>;

impl EvalError {
    pub(crate) fn learn(what: impl Into<String>, err: impl std::fmt::Display) -> Self {
        EvalError::Learn {
            what: what.into(),
            message: err.to_string(),
        }
    }
}
