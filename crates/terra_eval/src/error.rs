//! The error type of `terra_eval`.

/// What can go wrong running an experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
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
    /// Simulating or reading a traverse, a learner, or a file failed: the
    /// errors the experiments share with the main job (`terra_run`).
    #[error(transparent)]
    Run(#[from] terra_run::RunError),
    /// Drawing a figure or writing a report file failed (`terra_report`).
    #[error(transparent)]
    Report(#[from] terra_report::ReportError),
}

/// Result with [`EvalError`].
pub type Result<T, E = EvalError> = std::result::Result<T, E>;

impl EvalError {
    /// A learner failed at step `what` ([`terra_run::RunError::Learn`]).
    pub(crate) fn learn(what: impl Into<String>, err: impl std::fmt::Display) -> Self {
        EvalError::Run(terra_run::RunError::Learn {
            what: what.into(),
            message: err.to_string(),
        })
    }
}
