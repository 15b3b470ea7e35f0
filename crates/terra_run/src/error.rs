//! The error type of `terra_run`.

use std::path::PathBuf;

/// What can go wrong running the learner over a traverse.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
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
    /// A log could not be read.
    #[error("reading the simulated log {path}: {source}")]
    Log {
        /// Log folder.
        path: PathBuf,
        /// The reader's error (names the file).
        source: terra_log::LogError,
    },
    /// A log lacks a stream the run needs.
    #[error(
        "log {log}: {what} is missing; simulate a traverse scenario (it writes every stream and truth/)"
    )]
    Missing {
        /// Log name.
        log: String,
        /// What is missing.
        what: &'static str,
    },
    /// The learner could not be built (bad configuration).
    #[error("{what}: {message}")]
    Learn {
        /// Which step.
        what: String,
        /// The learner's message.
        message: String,
    },
    /// A value is out of range (options, map layers, poses).
    #[error("invalid configuration: {0}")]
    Config(String),
    /// Reading or writing a file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// File or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A map folder (`map.json` and its `.npy` layers) could not be read.
    #[error("map data: {0}")]
    MapData(terra_log::LogError),
    /// Drawing a figure or writing a report file failed.
    #[error(transparent)]
    Report(#[from] terra_report::ReportError),
}

/// Result with [`RunError`].
pub type Result<T, E = RunError> = std::result::Result<T, E>;

impl RunError {
    pub(crate) fn learn(what: impl Into<String>, err: impl std::fmt::Display) -> Self {
        RunError::Learn {
            what: what.into(),
            message: err.to_string(),
        }
    }
}
