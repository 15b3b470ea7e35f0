//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in `terra_mech`. Each message says what to
/// change.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MechError {
    /// An input was NaN or infinite.
    #[error("{name} is not finite ({value}); pass a finite number")]
    NonFinite {
        /// Which input.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The vertical load must be positive.
    #[error("wheel load {load_n} N is not positive; pass the vertical load on the wheel (> 0 N)")]
    NonPositiveLoad {
        /// The offending load \[N\].
        load_n: f64,
    },
    /// Slip ratio outside the modelled range.
    #[error(
        "slip ratio {slip} is outside [-1, 1] (eq. 4-1: i = 1 - v/(omega r)); \
         slip > 1 means the wheel turns against its travel and is not modelled"
    )]
    SlipOutOfRange {
        /// The offending slip ratio.
        slip: f64,
    },
    /// A model parameter is outside its physical domain.
    #[error("parameter {name} = {value} is invalid: {expected}")]
    InvalidParameter {
        /// Parameter name (as in the struct field).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What a valid value looks like.
        expected: &'static str,
    },
    /// The soil cannot carry the load with sinkage up to the wheel radius.
    #[error(
        "no equilibrium sinkage: the soil carries at most {max_load_n:.3} N before the wheel \
         sinks to its axle (theta1 = pi/2), but the load is {load_n:.3} N; reduce the load, \
         use a wider wheel, or a stiffer soil (larger k or c)"
    )]
    LoadExceedsBearingCapacity {
        /// Requested load \[N\].
        load_n: f64,
        /// Largest load the soil supports for theta1 in (0, pi/2] \[N\].
        max_load_n: f64,
    },
    /// Sinkage must lie in [0, r).
    #[error(
        "sinkage {sinkage_m} m is outside [0, wheel radius {radius_m} m); check the sinkage sensor"
    )]
    SinkageOutOfRange {
        /// The offending sinkage \[m\].
        sinkage_m: f64,
        /// Wheel radius \[m\].
        radius_m: f64,
    },
    /// A torque measurement with the wrong sign for driving.
    #[error(
        "torque {torque_nm} N m is negative; the bounds assume a driving (slipping, i > 0) wheel with T >= 0"
    )]
    NegativeTorque {
        /// The offending torque \[N m\].
        torque_nm: f64,
    },
    /// The numerical optimizer failed in a way that is not "infeasible".
    #[error("optimizer failure: {reason}")]
    Optimizer {
        /// What the optimizer reported.
        reason: String,
    },
}

/// `Result` with [`MechError`] as the default error.
pub type Result<T, E = MechError> = std::result::Result<T, E>;

/// `value` if it is finite and `valid` holds for it: `Err(NonFinite)` when
/// it is not finite, `Err(InvalidParameter)` naming `expected` when
/// `valid` fails.
pub(crate) fn check_param(
    name: &'static str,
    value: f64,
    valid: impl FnOnce(f64) -> bool,
    expected: &'static str,
) -> Result<f64> {
    check_finite(name, value)?;
    if valid(value) {
        Ok(value)
    } else {
        Err(MechError::InvalidParameter {
            name,
            value,
            expected,
        })
    }
}

/// Return `Err(NonFinite)` unless `value` is finite.
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MechError::NonFinite { name, value })
    }
}
