//! The crate's error type.

/// What can go wrong while loading a scenario or simulating it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The scenario file is not valid TOML, or a key has the wrong type or
    /// is unknown. `key` is the dotted path of the offending key when it can
    /// be located (`sensors.torque.range_nm`), else `"?"`.
    #[error("scenario {file}: key `{key}`: {message}")]
    ScenarioSyntax {
        /// The scenario file (path or `builtin:NAME`).
        file: String,
        /// Dotted key path, as far as it can be located.
        key: String,
        /// What the TOML parser said, with line and column.
        message: String,
    },
    /// A key parsed but its value is out of range or inconsistent.
    #[error("scenario {file}: key `{key}` = {value}: expected {expected}")]
    ScenarioValue {
        /// The scenario file (path or `builtin:NAME`).
        file: String,
        /// Dotted key path (`terrain.resolution_m`).
        key: String,
        /// The offending value as written.
        value: String,
        /// What was expected (`a number in (0, 0.02] metres`).
        expected: String,
    },
    /// The scenario name is neither a built-in nor a readable file.
    #[error("scenario `{name}`: not a built-in ({builtins}) and not a readable file: {source}")]
    UnknownScenario {
        /// What the user passed.
        name: String,
        /// The built-in names, comma separated.
        builtins: String,
        /// Why the file could not be read.
        source: std::io::Error,
    },
    /// The wheel-terrain model failed (e.g. no equilibrium sinkage for the
    /// given load): the soil parameters of the named class are implausible.
    #[error("wheel-terrain model for class {class}: {message}; check its [class.soil] parameters")]
    WheelModel {
        /// The terrain class.
        class: String,
        /// What the model said.
        message: String,
    },
    /// Writing the sensor log failed.
    #[error("writing the sensor log: {0}")]
    Log(String),
}

/// Result with [`SimError`].
pub type Result<T, E = SimError> = std::result::Result<T, E>;
