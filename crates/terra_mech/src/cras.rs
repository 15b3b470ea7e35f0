//! CRAS — contact-region model with absolute sinkage (4.2.4.1): closed-form
//! DP/W bounds over *all* non-negative stress distributions that reproduce
//! the measured load and torque.
//!
//! # The closed forms, and a correction
//!
//! With `q = T / (r W)`, the contact-region problems (4-10, 4-11) are linear
//! programs with two equality rows, so their optima put the stresses on at
//! most two Dirac atoms (Fig. 4-7). Working through the atom pairs gives
//!
//! * lower bound (normal stress at theta1, shear at theta2):
//!   `(q cos(theta1 - theta2) - sin theta1) / cos theta1` — the first term of eq. 4-12;
//! * upper bound (normal and shear stress both at theta2):
//!   `(q - sin theta2) / cos theta2` — the second term of eq. 4-13.
//!
//! The *other* terms printed in eqs. 4-12 and 4-13 place the shear (resp.
//! both stresses) at theta1 and the normal stress at theta2. Such a
//! distribution carries the load only if `q sin theta1 <= 1`; then those
//! terms are never the optimum, and when `q sin theta1 > 1` (a torque high
//! against the load, possible for cohesive soils in the Table 4-2 box) they
//! are infeasible and eq. 4-12 can fall below, and eq. 4-13 rise above, the
//! true optimum. We therefore use the two terms above. With the thesis's
//! assumption theta2 = -theta1 they reduce exactly to the printed eqs. 4-15
//! and 4-16, which need no correction. `tests/cras_lp.rs` checks all of
//! this against a simplex solution of the discretized linear programs.

use serde::{Deserialize, Serialize};

use crate::error::{MechError, Result, check_finite, check_param};
use crate::geometry::WheelGeometry;

/// A single-slip measurement with absolute sinkage (4.2.2): what CRAS and
/// BAS take.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AbsoluteSinkageMeasurement {
    /// Measured wheel torque T \[N m\] (>= 0 for a driven, slipping wheel).
    pub torque_nm: f64,
    /// Vertical load W \[N\] (> 0).
    pub load_n: f64,
    /// Absolute sinkage z_abs \[m\], in [0, r).
    pub sinkage_m: f64,
    /// Slip ratio i at which torque and sinkage were measured (eq. 4-1).
    pub slip: f64,
}

impl AbsoluteSinkageMeasurement {
    /// Validate and return theta1 from the sinkage (eq. 4-14).
    ///
    /// # Errors
    /// NaN, non-positive load, negative torque, sinkage outside [0, r).
    pub fn theta1_rad(&self, wheel: &WheelGeometry) -> Result<f64> {
        wheel.validate()?;
        check_finite("torque_nm", self.torque_nm)?;
        check_finite("load_n", self.load_n)?;
        check_finite("slip", self.slip)?;
        if self.load_n <= 0.0 {
            return Err(MechError::NonPositiveLoad {
                load_n: self.load_n,
            });
        }
        if self.torque_nm < 0.0 {
            return Err(MechError::NegativeTorque {
                torque_nm: self.torque_nm,
            });
        }
        wheel.theta1_from_sinkage(self.sinkage_m)
    }
}

/// A closed interval of DP/W values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DpwInterval {
    /// Lower bound on DP/W.
    pub lower: f64,
    /// Upper bound on DP/W.
    pub upper: f64,
}

impl DpwInterval {
    /// True when `value` lies in `[lower - tol, upper + tol]`.
    pub fn contains(&self, value: f64, tol: f64) -> bool {
        value >= self.lower - tol && value <= self.upper + tol
    }
}

/// CRAS bounds with theta2 = -theta1 (eqs. 4-14 to 4-16).
///
/// # Errors
/// See [`AbsoluteSinkageMeasurement::theta1_rad`].
///
/// # Example
/// ```
/// use terra_mech::cras::{cras_bounds, AbsoluteSinkageMeasurement};
/// use terra_mech::TORTOISE_WHEEL;
/// let m = AbsoluteSinkageMeasurement { torque_nm: 1.5, load_n: 35.0, sinkage_m: 0.01, slip: 0.5 };
/// let b = cras_bounds(&m, &TORTOISE_WHEEL)?;
/// assert!(b.lower < b.upper);
/// # Ok::<(), terra_mech::MechError>(())
/// ```
pub fn cras_bounds(m: &AbsoluteSinkageMeasurement, wheel: &WheelGeometry) -> Result<DpwInterval> {
    let theta1 = m.theta1_rad(wheel)?;
    let q = m.torque_nm / (wheel.radius_m * m.load_n);
    let (s, c) = theta1.sin_cos();
    Ok(DpwInterval {
        lower: (q * (2.0 * theta1).cos() - s) / c, // eq. 4-15
        upper: (q + s) / c,                        // eq. 4-16
    })
}

/// CRAS bounds for a general rear angle theta2 in [-theta1, 0]: eqs. 4-12
/// and 4-13 as corrected in the [module docs](self).
///
/// `torque_per_radius_load` is `q = T / (r W)`.
///
/// # Errors
/// NaN inputs, `q < 0`, or angles outside `0 <= theta1 < pi/2`,
/// `-theta1 <= theta2 <= 0`.
pub fn cras_bounds_general(
    torque_per_radius_load: f64,
    theta1_rad: f64,
    theta2_rad: f64,
) -> Result<DpwInterval> {
    let q = check_param(
        "T/(rW)",
        torque_per_radius_load,
        |x| x >= 0.0,
        "a non-negative torque ratio (driving wheel)",
    )?;
    check_finite("theta1_rad", theta1_rad)?;
    check_finite("theta2_rad", theta2_rad)?;
    if !(0.0..std::f64::consts::FRAC_PI_2).contains(&theta1_rad)
        || !(-theta1_rad..=0.0).contains(&theta2_rad)
    {
        return Err(MechError::InvalidParameter {
            name: "theta1_rad/theta2_rad",
            value: theta1_rad,
            expected: "0 <= theta1 < pi/2 and -theta1 <= theta2 <= 0",
        });
    }
    Ok(DpwInterval {
        lower: (q * (theta1_rad - theta2_rad).cos() - theta1_rad.sin()) / theta1_rad.cos(),
        upper: (q - theta2_rad.sin()) / theta2_rad.cos(),
    })
}

/// Eqs. 4-12 and 4-13 exactly as printed (min/max over both terms), kept
/// to document the correction; use [`cras_bounds_general`].
pub fn cras_bounds_as_printed(q: f64, theta1_rad: f64, theta2_rad: f64) -> DpwInterval {
    let (t1, t2) = (theta1_rad, theta2_rad);
    let d = (t1 - t2).cos();
    DpwInterval {
        lower: ((q * d - t1.sin()) / t1.cos()).min((q * d - t2.sin()) / t2.cos()),
        upper: ((q - t1.sin()) / t1.cos()).max((q - t2.sin()) / t2.cos()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TORTOISE_WHEEL;

    #[test]
    fn mirror_case_equals_general_case() -> Result<()> {
        let m = AbsoluteSinkageMeasurement {
            torque_nm: 2.0,
            load_n: 30.0,
            sinkage_m: 0.02,
            slip: 0.5,
        };
        let t1 = m.theta1_rad(&TORTOISE_WHEEL)?;
        let a = cras_bounds(&m, &TORTOISE_WHEEL)?;
        let b = cras_bounds_general(2.0 / (0.1 * 30.0), t1, -t1)?;
        assert!((a.lower - b.lower).abs() < 1e-12 && (a.upper - b.upper).abs() < 1e-12);
        Ok(())
    }

    #[test]
    fn bad_measurements_are_errors() {
        let ok = AbsoluteSinkageMeasurement {
            torque_nm: 1.0,
            load_n: 30.0,
            sinkage_m: 0.01,
            slip: 0.5,
        };
        for bad in [
            AbsoluteSinkageMeasurement { load_n: 0.0, ..ok },
            AbsoluteSinkageMeasurement {
                load_n: f64::NAN,
                ..ok
            },
            AbsoluteSinkageMeasurement {
                torque_nm: -1.0,
                ..ok
            },
            AbsoluteSinkageMeasurement {
                sinkage_m: 0.15,
                ..ok
            },
        ] {
            assert!(cras_bounds(&bad, &TORTOISE_WHEEL).is_err(), "{bad:?}");
        }
    }
}
