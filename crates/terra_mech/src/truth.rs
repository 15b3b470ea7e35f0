//! The simulator's "true" wheel physics, deliberately richer than the
//! estimator's Bekker model (DESIGN.md "The simulator is our field site").
//!
//! * [`SoilContact`] — Bekker/Wong-Reece stresses (eqs. 4-5 to 4-9) plus
//!   **slip-sinkage** (after Lyasko 2010: at equal load a slipping wheel
//!   digs in deeper, z_i = z_0 (1 + i) / (1 - 0.5 i); here through an
//!   effective sinkage modulus, a little below Lyasko's ratio) and **grousers** (the soil
//!   shears on the circle through the grouser tips, radius r + eta h, so
//!   thrust and torque grow). Neither exists in Ch. 4's model, so bounds
//!   computed from truth data can honestly miss, as in 4.4.1.
//! * [`RockContact`] — rigid frictional contact: no sinkage, Coulomb
//!   traction limited by `mu + mu_interlock` (grousers catching on rock
//!   asperities), mobilised with slip, rolling resistance, and optional
//!   [`StickSlip`] parameters the simulator uses for torque dynamics.

use serde::{Deserialize, Serialize};

use crate::bekker::{RearAngleRule, StressModel, check_load_and_slip, solve_equilibrium};
use crate::error::{Result, check_param};
use crate::geometry::WheelGeometry;
use crate::params::BekkerParams;
use crate::state::{ContactKind, WheelState, WheelTerrainModel};

/// True wheel-terrain physics used by the simulator (`terra_sim`).
///
/// # Example
/// ```
/// use terra_mech::{wheel_state, BekkerParams, TruthWheelModel, TORTOISE_WHEEL};
/// let sand = TruthWheelModel::soil(BekkerParams::table_4_2_centre());
/// let low = wheel_state(&sand, &TORTOISE_WHEEL, 35.0, 0.1)?;
/// let high = wheel_state(&sand, &TORTOISE_WHEEL, 35.0, 0.67)?;
/// assert!(high.sinkage_m > low.sinkage_m); // slip-sinkage
/// # Ok::<(), terra_mech::MechError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "contact", rename_all = "snake_case")]
pub enum TruthWheelModel {
    /// Deformable soil.
    Soil(SoilContact),
    /// Rigid rock.
    Rock(RockContact),
}

/// Deformable-soil truth: Bekker stresses plus slip-sinkage and grousers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SoilContact {
    /// Bekker parameters of the soil (may lie outside Table 4-2).
    pub bekker: BekkerParams,
    /// Rear contact angle rule (theta2 as a function of theta1).
    #[serde(default)]
    pub rear_angle: RearAngleRule,
    /// Strength `a >= 0` of slip-sinkage, implemented as an effective
    /// sinkage modulus `k / m(i)^n` with `m(i) = 1 + a * 1.5 |i| / (1 - 0.5 |i|)`
    /// ([`SoilContact::sinkage_multiplier`]); `a = 0` switches it off.
    /// `m(i)` at `a = 1` is Lyasko's (2010) ratio `(1 + i) / (1 - 0.5 i)`,
    /// but the sinkage itself grows less: by `m^(2n/(2n+1))` in Bekker's
    /// static approximation (about 1.4x at i = 0.3 and 1.8x at i = 0.5 for
    /// n = 1.1, against Lyasko's 1.53x and 2.0x). Values above 1 have no
    /// published support; terra_sim's built-in soils stay at or below 1.
    pub slip_sinkage_coefficient: f64,
    /// Fraction `eta` in [0, 1] of the grouser height by which the soil's
    /// shearing surface lies outside the rim (r_shear = r + eta h). 1 when
    /// soil is trapped between closely spaced grousers; 0 ignores grousers.
    pub grouser_shear_efficiency: f64,
}

/// Rigid (rock) truth: Coulomb friction, no sinkage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RockContact {
    /// Kinetic Coulomb friction coefficient mu between rim/grousers and rock.
    pub friction_coefficient: f64,
    /// Extra traction coefficient from grousers interlocking with rock
    /// asperities (applies only to a wheel with grousers).
    pub grouser_interlock_coefficient: f64,
    /// Rolling resistance coefficient (resistance / load).
    pub rolling_resistance_coefficient: f64,
    /// Slip at which traction reaches tanh(1) = 76 % of its limit
    /// (contact creep); > 0.
    pub slip_saturation: f64,
    /// Stick-slip parameters for the simulator's torque dynamics; the
    /// steady state ignores them.
    pub stick_slip: Option<StickSlip>,
}

/// Stick-slip (static/kinetic friction) parameters for rigid contact. Used
/// by the simulator's time-domain torque model, not by the steady state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StickSlip {
    /// mu_static / mu_kinetic (>= 1).
    pub static_friction_ratio: f64,
    /// Tangential contact stiffness (grouser bending plus rock) \[N/m\].
    pub tangential_stiffness_n_per_m: f64,
    /// Stribeck sliding speed below which friction rises to static \[m/s\].
    pub stribeck_speed_m_per_s: f64,
}

impl TruthWheelModel {
    /// Soil with default extra physics: Lyasko slip-sinkage (a = 1),
    /// grouser shearing at the tips (eta = 1), theta2 = -theta1.
    pub fn soil(bekker: BekkerParams) -> Self {
        TruthWheelModel::Soil(SoilContact {
            bekker,
            rear_angle: RearAngleRule::Mirror,
            slip_sinkage_coefficient: 1.0,
            grouser_shear_efficiency: 1.0,
        })
    }

    /// Textured beach rock: mu = 0.65, grouser interlock 0.25, rolling
    /// resistance 0.02, slip saturation 0.05, stick-slip with
    /// mu_s / mu_k = 1.25.
    pub fn beach_rock() -> Self {
        TruthWheelModel::Rock(RockContact {
            friction_coefficient: 0.65,
            grouser_interlock_coefficient: 0.25,
            rolling_resistance_coefficient: 0.02,
            slip_saturation: 0.05,
            stick_slip: Some(StickSlip {
                static_friction_ratio: 1.25,
                tangential_stiffness_n_per_m: 2.0e4,
                stribeck_speed_m_per_s: 0.005,
            }),
        })
    }
}

impl SoilContact {
    /// Slip-sinkage multiplier m(i) >= 1 (see
    /// [`SoilContact::slip_sinkage_coefficient`]).
    pub fn sinkage_multiplier(&self, slip: f64) -> f64 {
        let i = slip.abs().min(1.0);
        1.0 + self.slip_sinkage_coefficient * 1.5 * i / (1.0 - 0.5 * i)
    }

    fn validate(&self) -> Result<()> {
        self.bekker.validate()?;
        check_param(
            "slip_sinkage_coefficient",
            self.slip_sinkage_coefficient,
            |x| x >= 0.0,
            "a coefficient >= 0 (1 = Lyasko, 0 = off)",
        )?;
        check_param(
            "grouser_shear_efficiency",
            self.grouser_shear_efficiency,
            |x| (0.0..=1.0).contains(&x),
            "a fraction in [0, 1]",
        )?;
        Ok(())
    }

    fn stress_model(&self, wheel: &WheelGeometry, slip: f64) -> StressModel {
        let mut m = StressModel::bekker(&self.bekker, wheel, slip);
        m.k /= self.sinkage_multiplier(slip).powf(self.bekker.n);
        if wheel.has_grousers() {
            m.r_shear_m = wheel.radius_m + self.grouser_shear_efficiency * wheel.grouser_height_m;
        }
        m
    }
}

impl RockContact {
    fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("friction_coefficient", self.friction_coefficient),
            (
                "grouser_interlock_coefficient",
                self.grouser_interlock_coefficient,
            ),
            (
                "rolling_resistance_coefficient",
                self.rolling_resistance_coefficient,
            ),
        ] {
            check_param(name, v, |x| x >= 0.0, "a coefficient >= 0")?;
        }
        check_param(
            "slip_saturation",
            self.slip_saturation,
            |x| x > 0.0,
            "a positive slip (e.g. 0.05)",
        )?;
        if let Some(s) = self.stick_slip {
            check_param(
                "static_friction_ratio",
                s.static_friction_ratio,
                |x| x >= 1.0,
                "mu_static / mu_kinetic >= 1",
            )?;
        }
        Ok(())
    }

    /// Traction limit coefficient: mu plus grouser interlock (if the wheel
    /// has grousers). The tangential force never exceeds this times the load.
    pub fn traction_limit_coefficient(&self, wheel: &WheelGeometry) -> f64 {
        self.friction_coefficient
            + if wheel.has_grousers() {
                self.grouser_interlock_coefficient
            } else {
                0.0
            }
    }

    /// Peak static (sticking) tangential force before the contact breaks
    /// loose \[N\]: `static_friction_ratio` times the kinetic limit, or the
    /// kinetic limit without stick-slip.
    pub fn static_traction_limit_n(&self, wheel: &WheelGeometry, load_n: f64) -> f64 {
        let ratio = self.stick_slip.map_or(1.0, |s| s.static_friction_ratio);
        ratio * self.traction_limit_coefficient(wheel) * load_n
    }

    /// Rolling radius on rock \[m\]: the wheel rides on its grouser tips.
    pub fn rolling_radius_m(&self, wheel: &WheelGeometry) -> f64 {
        if wheel.has_grousers() {
            wheel.radius_m + wheel.grouser_height_m
        } else {
            wheel.radius_m
        }
    }
}

impl WheelTerrainModel for TruthWheelModel {
    fn wheel_state(&self, wheel: &WheelGeometry, load_n: f64, slip: f64) -> Result<WheelState> {
        wheel.validate()?;
        check_load_and_slip(load_n, slip)?;
        match self {
            TruthWheelModel::Soil(soil) => {
                soil.validate()?;
                let factor = soil.rear_angle.theta2_factor()?;
                let model = soil.stress_model(wheel, slip);
                Ok(solve_equilibrium(load_n, factor, |_| model)?.wheel_state(wheel, slip))
            }
            TruthWheelModel::Rock(rock) => {
                rock.validate()?;
                // Tangential force mobilised by sliding (creep curve), capped
                // by Coulomb friction plus grouser interlock.
                let traction_n = rock.traction_limit_coefficient(wheel)
                    * load_n
                    * (slip / rock.slip_saturation).tanh();
                let resistance_n = rock.rolling_resistance_coefficient * load_n;
                Ok(WheelState {
                    torque_nm: traction_n * rock.rolling_radius_m(wheel),
                    drawbar_pull_n: traction_n - resistance_n,
                    sinkage_m: 0.0,
                    load_n,
                    slip,
                    theta1_rad: 0.0,
                    theta2_rad: 0.0,
                    theta_m_rad: 0.0,
                    contact: ContactKind::Rigid,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bekker::BekkerModel;
    use crate::geometry::{TESTBED_WHEEL, TORTOISE_WHEEL};
    use crate::params::TABLE_4_2_BOX;
    use crate::state::wheel_state;

    fn sand() -> BekkerParams {
        BekkerParams {
            cohesion_pa: 500.0,
            ..TABLE_4_2_BOX.centre()
        }
    }

    #[test]
    fn truth_without_extras_is_the_bekker_model() -> Result<()> {
        let plain = TruthWheelModel::Soil(SoilContact {
            bekker: sand(),
            rear_angle: RearAngleRule::Mirror,
            slip_sinkage_coefficient: 0.0,
            grouser_shear_efficiency: 1.0,
        });
        // The testbed wheel has no grousers, so only slip-sinkage could differ.
        let a = wheel_state(&plain, &TESTBED_WHEEL, 40.0, 0.5)?;
        let b = wheel_state(&BekkerModel::new(sand()), &TESTBED_WHEEL, 40.0, 0.5)?;
        assert!(
            (a.torque_nm - b.torque_nm).abs() < 1e-12 && (a.sinkage_m - b.sinkage_m).abs() < 1e-15
        );
        Ok(())
    }

    #[test]
    fn slip_sinkage_and_grousers_change_the_physics() -> Result<()> {
        let truth = TruthWheelModel::soil(sand());
        let bekker = BekkerModel::new(sand());
        let mut last = 0.0;
        for slip in [0.0, 0.2, 0.5, 0.8, 1.0] {
            let t = wheel_state(&truth, &TORTOISE_WHEEL, 35.0, slip)?;
            assert!(t.sinkage_m > last, "sinkage must grow with slip");
            last = t.sinkage_m;
        }
        let t = wheel_state(&truth, &TORTOISE_WHEEL, 35.0, 0.5)?;
        let b = wheel_state(&bekker, &TORTOISE_WHEEL, 35.0, 0.5)?;
        assert!(t.sinkage_m > 1.2 * b.sinkage_m);
        assert!(t.torque_nm > b.torque_nm, "grousers shear at r + h");
        // Lyasko's factor at a = 1: (1 + i) / (1 - 0.5 i).
        if let TruthWheelModel::Soil(s) = truth {
            assert!((s.sinkage_multiplier(0.5) - 1.5 / 0.75).abs() < 1e-12);
        }
        Ok(())
    }

    #[test]
    fn rock_is_rigid_coulomb_contact() -> Result<()> {
        let rock = TruthWheelModel::beach_rock();
        let TruthWheelModel::Rock(params) = rock else {
            unreachable!()
        };
        let w = 35.0;
        let s = wheel_state(&rock, &TORTOISE_WHEEL, w, 0.5)?;
        assert_eq!(s.sinkage_m, 0.0);
        assert_eq!(s.contact, ContactKind::Rigid);
        let limit = params.traction_limit_coefficient(&TORTOISE_WHEEL);
        assert!(s.drawbar_pull_n / w <= limit);
        assert!((s.torque_nm - (s.drawbar_pull_n + 0.02 * w) * 0.11).abs() < 1e-12);
        // Free rolling: only rolling resistance; braking: negative traction.
        let free = wheel_state(&rock, &TORTOISE_WHEEL, w, 0.0)?;
        assert!((free.dp_per_w() + 0.02).abs() < 1e-12 && free.torque_nm == 0.0);
        assert!(wheel_state(&rock, &TORTOISE_WHEEL, w, -0.3)?.torque_nm < 0.0);
        // Without grousers there is no interlock.
        let smooth = wheel_state(&rock, &TESTBED_WHEEL, w, 0.5)?;
        assert!(smooth.drawbar_pull_n < s.drawbar_pull_n);
        assert!(params.static_traction_limit_n(&TORTOISE_WHEEL, w) > limit * w);
        Ok(())
    }

    #[test]
    fn invalid_truth_parameters_are_errors() {
        let mut bad = TruthWheelModel::beach_rock();
        if let TruthWheelModel::Rock(r) = &mut bad {
            r.slip_saturation = 0.0;
        }
        assert!(wheel_state(&bad, &TORTOISE_WHEEL, 30.0, 0.5).is_err());
        let mut bad = TruthWheelModel::soil(sand());
        if let TruthWheelModel::Soil(s) = &mut bad {
            s.grouser_shear_efficiency = 2.0;
        }
        assert!(wheel_state(&bad, &TORTOISE_WHEEL, 30.0, 0.5).is_err());
    }
}
