//! Wheel geometry.

use serde::{Deserialize, Serialize};

use crate::error::{MechError, Result, check_finite, check_param};

/// A rigid wheel: rim radius, width and grousers.
///
/// The rim radius `radius_m` is the `r` of eqs. 4-2 to 4-9 and the width
/// `width_m` is `b`. Grousers are used only by [`crate::TruthWheelModel`]
/// (the estimator's Bekker model of Ch. 4 ignores them, as the thesis did).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelGeometry {
    /// Rim radius r \[m\].
    pub radius_m: f64,
    /// Wheel width b \[m\].
    pub width_m: f64,
    /// Number of grousers around the rim (0 for a smooth wheel).
    pub grouser_count: u32,
    /// Radial grouser height \[m\] (0 for a smooth wheel).
    pub grouser_height_m: f64,
}

/// TORTOISE's wheel (App. A, Table A-1): 20 cm diameter, 5.1 cm wide,
/// 20 stainless-steel grousers 1.0 cm high.
pub const TORTOISE_WHEEL: WheelGeometry = WheelGeometry {
    radius_m: 0.10,
    width_m: 0.051,
    grouser_count: 20,
    grouser_height_m: 0.010,
};

/// The FSRL testbed's black plastic wheel (4.3.1, Table C-1): 20 cm
/// diameter, 4.8 cm wide, sand bonded to the rim (no grousers).
pub const TESTBED_WHEEL: WheelGeometry = WheelGeometry {
    radius_m: 0.10,
    width_m: 0.048,
    grouser_count: 0,
    grouser_height_m: 0.0,
};

impl WheelGeometry {
    /// Check that the radius and width are positive and the grouser height
    /// is in `[0, radius)`.
    ///
    /// # Errors
    /// [`MechError::InvalidParameter`] or [`MechError::NonFinite`] naming
    /// the bad field.
    pub fn validate(&self) -> Result<()> {
        let radius_m = check_param(
            "radius_m",
            self.radius_m,
            |x| x > 0.0,
            "a positive wheel radius in metres",
        )?;
        check_param(
            "width_m",
            self.width_m,
            |x| x > 0.0,
            "a positive wheel width in metres",
        )?;
        check_param(
            "grouser_height_m",
            self.grouser_height_m,
            |x| (0.0..radius_m).contains(&x),
            "a grouser height in [0, radius_m)",
        )?;
        Ok(())
    }

    /// True when the wheel has grousers of non-zero height.
    pub fn has_grousers(&self) -> bool {
        self.grouser_count > 0 && self.grouser_height_m > 0.0
    }

    /// Rim-to-rim spacing between neighbouring grousers \[m\] (infinite for
    /// a wheel without grousers).
    pub fn grouser_spacing_m(&self) -> f64 {
        if self.grouser_count == 0 {
            f64::INFINITY
        } else {
            2.0 * std::f64::consts::PI * self.radius_m / f64::from(self.grouser_count)
        }
    }

    /// Wheel sinkage \[m\] for front contact angle `theta1_rad` (eq. 4-14
    /// inverted: z = r (1 - cos theta1)).
    pub fn sinkage_from_theta1(&self, theta1_rad: f64) -> f64 {
        self.radius_m * (1.0 - theta1_rad.cos())
    }

    /// Front contact angle theta1 \[rad\] from absolute sinkage (eqs. 4-14,
    /// 4-19: theta1 = acos(1 - z / r)).
    ///
    /// # Errors
    /// [`MechError::SinkageOutOfRange`] unless `0 <= sinkage_m < radius_m`.
    pub fn theta1_from_sinkage(&self, sinkage_m: f64) -> Result<f64> {
        check_finite("sinkage_m", sinkage_m)?;
        if !(0.0..self.radius_m).contains(&sinkage_m) {
            return Err(MechError::SinkageOutOfRange {
                sinkage_m,
                radius_m: self.radius_m,
            });
        }
        Ok((1.0 - sinkage_m / self.radius_m).acos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinkage_theta1_round_trip() -> Result<()> {
        let z = 0.0123;
        let t1 = TORTOISE_WHEEL.theta1_from_sinkage(z)?;
        assert!((TORTOISE_WHEEL.sinkage_from_theta1(t1) - z).abs() < 1e-15);
        assert!(TORTOISE_WHEEL.theta1_from_sinkage(0.2).is_err());
        assert!(TORTOISE_WHEEL.theta1_from_sinkage(-1e-3).is_err());
        assert!(TORTOISE_WHEEL.theta1_from_sinkage(f64::NAN).is_err());
        Ok(())
    }

    #[test]
    fn constants_are_valid() -> Result<()> {
        TORTOISE_WHEEL.validate()?;
        TESTBED_WHEEL.validate()?;
        assert!((TORTOISE_WHEEL.grouser_spacing_m() - 0.0314159).abs() < 1e-6);
        Ok(())
    }
}
