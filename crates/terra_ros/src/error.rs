//! Errors of terra_ros: each names the bag (or mapping, or log file), and
//! for message problems the topic and the message's index on it.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// What went wrong reading or writing a bag.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RosError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP container is malformed (truncated, bad CRC, bad record).
    #[error("{path}: not a readable MCAP file: {message}")]
    Mcap {
        /// The bag.
        path: PathBuf,
        /// The MCAP library's message.
        message: String,
    },
    /// A message on a mapped topic cannot be used.
    #[error("{path}: topic {topic}, message {index}: {message}")]
    Message {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Index of the message on its topic, from 0.
        index: u64,
        /// What is wrong.
        message: String,
    },
    /// A mapped topic is absent, empty, or of a type that cannot feed its stream.
    #[error("{path}: topic {topic}: {message}")]
    Topic {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// What is wrong.
        message: String,
    },
    /// The mapping file is invalid.
    #[error("{path}: {message}")]
    Mapping {
        /// The mapping file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Something else about the input is invalid.
    #[error("{what}: {message}")]
    Invalid {
        /// What (file or value).
        what: String,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing the terralearn log failed.
    #[error(transparent)]
    Log(#[from] terra_log::LogError),
}

pub(crate) fn io_err(path: &Path, source: std::io::Error) -> RosError {
    RosError::Io {
        path: path.to_owned(),
        source,
    }
}

pub(crate) fn mcap_err(path: &Path, e: mcap::McapError) -> RosError {
    RosError::Mcap {
        path: path.to_owned(),
        message: e.to_string(),
    }
}
