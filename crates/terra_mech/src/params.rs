//! Bekker soil parameters (Table 4-1) and their plausible box (Table 4-2).

use serde::{Deserialize, Serialize};

use crate::error::{MechError, Result, check_finite};

/// Bekker / Wong-Reece soil parameters of Table 4-1, in SI units.
///
/// `k_pa_per_m_n` is the lumped sinkage modulus `k_c / b + k_phi` of
/// eq. 4-5 (Table 4-2 footnote 20: the two cannot be separated with one
/// wheel width). Unit Pa/m^n, so 1000 kPa/m^n is `1.0e6`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BekkerParams {
    /// Lumped sinkage modulus k_c/b + k_phi \[Pa/m^n\] (eq. 4-5).
    pub k_pa_per_m_n: f64,
    /// Sinkage exponent n \[-\] (eq. 4-5).
    pub n: f64,
    /// Wheel slip coefficient c_1 \[-\] (eq. 4-7).
    pub c1: f64,
    /// Wheel slip coefficient c_2 \[-\] (eq. 4-7).
    pub c2: f64,
    /// Soil cohesion c \[Pa\] (eq. 4-8).
    pub cohesion_pa: f64,
    /// Angle of internal friction phi \[rad\] (eq. 4-8).
    pub friction_angle_rad: f64,
    /// Shear deformation modulus K \[m\] (eq. 4-8).
    pub shear_modulus_m: f64,
}

impl BekkerParams {
    /// Check every field is finite and physically meaningful (k > 0,
    /// n > 0, c >= 0, 0 <= phi < pi/2, K > 0). Does *not* require the
    /// Table 4-2 box; see [`BekkerBox::contains`].
    ///
    /// # Errors
    /// [`MechError::InvalidParameter`] / [`MechError::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("k_pa_per_m_n", self.k_pa_per_m_n),
            ("n", self.n),
            ("c1", self.c1),
            ("c2", self.c2),
            ("cohesion_pa", self.cohesion_pa),
            ("friction_angle_rad", self.friction_angle_rad),
            ("shear_modulus_m", self.shear_modulus_m),
        ];
        for (name, value) in fields {
            check_finite(name, value)?;
        }
        let bad = |name, value, expected| {
            Err(MechError::InvalidParameter {
                name,
                value,
                expected,
            })
        };
        if self.k_pa_per_m_n <= 0.0 {
            return bad(
                "k_pa_per_m_n",
                self.k_pa_per_m_n,
                "a positive modulus in Pa/m^n",
            );
        }
        if self.n <= 0.0 {
            return bad("n", self.n, "a positive sinkage exponent");
        }
        if self.cohesion_pa < 0.0 {
            return bad("cohesion_pa", self.cohesion_pa, "a cohesion >= 0 Pa");
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&self.friction_angle_rad) {
            return bad(
                "friction_angle_rad",
                self.friction_angle_rad,
                "an angle in [0, pi/2) radians (degrees must be converted)",
            );
        }
        if self.shear_modulus_m <= 0.0 {
            return bad(
                "shear_modulus_m",
                self.shear_modulus_m,
                "a positive shear modulus K in metres",
            );
        }
        if self.c1 < 0.0 || self.c2 < 0.0 {
            return bad("c1", self.c1.min(self.c2), "slip coefficients c1, c2 >= 0");
        }
        Ok(())
    }

    /// The centre of the Table 4-2 box, a handy mid-range soil.
    pub fn table_4_2_centre() -> Self {
        TABLE_4_2_BOX.centre()
    }
}

/// A box (lower and upper corner) in Bekker parameter space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BekkerBox {
    /// Lower corner.
    pub lower: BekkerParams,
    /// Upper corner.
    pub upper: BekkerParams,
}

/// Table 4-2: ranges of the Bekker parameters assumed by the bounds
/// (k = k_c/b + k_phi for b = 0.051 m). SI: 1000-3000 kPa/m^n, c in
/// 0-42 kPa, phi in 15-43 deg, K in 0.01-0.04 m.
pub const TABLE_4_2_BOX: BekkerBox = BekkerBox {
    lower: BekkerParams {
        k_pa_per_m_n: 1.0e6,
        n: 0.578,
        c1: 0.18,
        c2: 0.32,
        cohesion_pa: 0.0,
        friction_angle_rad: 15.0 * std::f64::consts::PI / 180.0,
        shear_modulus_m: 0.01,
    },
    upper: BekkerParams {
        k_pa_per_m_n: 3.0e6,
        n: 1.2,
        c1: 0.43,
        c2: 0.41,
        cohesion_pa: 42.0e3,
        friction_angle_rad: 43.0 * std::f64::consts::PI / 180.0,
        shear_modulus_m: 0.04,
    },
};

impl BekkerBox {
    /// Parameters as an array in the fixed order
    /// `[k, n, c1, c2, c, phi, K]`.
    pub(crate) fn to_array(p: &BekkerParams) -> [f64; 7] {
        [
            p.k_pa_per_m_n,
            p.n,
            p.c1,
            p.c2,
            p.cohesion_pa,
            p.friction_angle_rad,
            p.shear_modulus_m,
        ]
    }

    /// Inverse of [`BekkerBox::to_array`].
    pub(crate) fn from_array(a: [f64; 7]) -> BekkerParams {
        BekkerParams {
            k_pa_per_m_n: a[0],
            n: a[1],
            c1: a[2],
            c2: a[3],
            cohesion_pa: a[4],
            friction_angle_rad: a[5],
            shear_modulus_m: a[6],
        }
    }

    /// The box centre.
    pub fn centre(&self) -> BekkerParams {
        self.lerp(&[0.5; 7])
    }

    /// Point at fractions `t` (each in [0, 1]) along every axis, order
    /// `[k, n, c1, c2, c, phi, K]`. The friction axis is interpolated
    /// linearly in tan(phi), the variable the thesis optimizes over
    /// (Tables 4-3, 4-4).
    pub fn lerp(&self, t: &[f64; 7]) -> BekkerParams {
        let lo = Self::to_array(&self.lower);
        let hi = Self::to_array(&self.upper);
        let mut out = [0.0; 7];
        for i in 0..7 {
            out[i] = if i == 5 {
                let (tl, th) = (lo[5].tan(), hi[5].tan());
                (tl + t[5] * (th - tl)).atan()
            } else {
                lo[i] + t[i] * (hi[i] - lo[i])
            };
        }
        Self::from_array(out)
    }

    /// True when every parameter lies in the box (inclusive, with a
    /// relative slack of 1e-9 for round-off).
    pub fn contains(&self, p: &BekkerParams) -> bool {
        let lo = Self::to_array(&self.lower);
        let hi = Self::to_array(&self.upper);
        let x = Self::to_array(p);
        (0..7).all(|i| {
            let slack = 1e-9 * (hi[i] - lo[i]).abs().max(1e-300);
            x[i] >= lo[i] - slack && x[i] <= hi[i] + slack
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_box_is_valid_and_contains_centre() -> Result<()> {
        TABLE_4_2_BOX.lower.validate()?;
        TABLE_4_2_BOX.upper.validate()?;
        let c = TABLE_4_2_BOX.centre();
        c.validate()?;
        assert!(TABLE_4_2_BOX.contains(&c));
        let mut out = c;
        out.cohesion_pa = 50e3;
        assert!(!TABLE_4_2_BOX.contains(&out));
        Ok(())
    }
}
