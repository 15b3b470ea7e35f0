//! TORTOISE (App. A): geometry, static wheel loads and how its four wheels
//! sit on the height field.
//!
//! TORTOISE is 80 cm long and 50 cm wide with four 20 cm diameter, 5.1 cm
//! wide wheels carrying 20 grousers of 1 cm (Table A-1), so the wheelbase
//! is 0.60 m and the track (wheel centres) 0.449 m. The two wheels of a side
//! share a strut pair whose shoulder is joined to the body by a
//! differential: **the body pitches midway between the two sides** (3.1.3.1)
//! and sits at the mean height of the four axles. The thesis gives no mass;
//! we assume **12 kg** (117.7 N), i.e. **29.4 N per wheel** on level
//! ground with the centre of mass at the wheelbase centre. On slopes the
//! load shifts with the centre-of-mass height (0.15 m above the axles).

use terra_core::frames::Pose;

use crate::scenario::Scenario;
use crate::world::World;

/// Standard gravity, m/s^2.
pub const GRAVITY_M_PER_S2: f64 = 9.80665;

/// Index of each wheel in per-wheel arrays (the log's FL, FR, RL, RR order).
pub const FL: usize = 0;
/// Front right: the instrumented wheel.
pub const FR: usize = 1;
/// Rear left.
pub const RL: usize = 2;
/// Rear right.
pub const RR: usize = 3;

/// Samples along the wheel footprint when finding the rim's contact with the ground.
const CONTACT_SAMPLES: usize = 21;

/// Rover geometry derived from the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoverGeometry {
    /// Wheel rim radius, m.
    pub wheel_radius_m: f64,
    /// Wheel width, m.
    pub wheel_width_m: f64,
    /// Grousers per wheel.
    pub grouser_count: u32,
    /// Grouser height, m.
    pub grouser_height_m: f64,
    /// Front-to-rear axle distance, m.
    pub wheelbase_m: f64,
    /// Left-to-right wheel-centre distance, m.
    pub track_m: f64,
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Centre of mass ahead of the wheelbase centre, m.
    pub com_forward_m: f64,
    /// Centre of mass above the axles, m.
    pub com_height_m: f64,
    /// Wheel gear ratio.
    pub gear_ratio: f64,
}

impl RoverGeometry {
    /// From a scenario's `[rover]` table.
    pub fn from_scenario(s: &Scenario) -> Self {
        RoverGeometry {
            wheel_radius_m: s.rover.wheel_diameter_m / 2.0,
            wheel_width_m: s.rover.wheel_width_m,
            grouser_count: s.rover.grouser_count,
            grouser_height_m: s.rover.grouser_height_m,
            wheelbase_m: s.rover_wheelbase_m(),
            track_m: s.rover_track_m(),
            mass_kg: s.rover.mass_kg,
            com_forward_m: s.rover.com_forward_m,
            com_height_m: s.rover.com_height_m,
            gear_ratio: s.rover.gear_ratio,
        }
    }

    /// The `terra_mech` wheel.
    pub fn wheel(&self) -> terra_mech::WheelGeometry {
        terra_mech::WheelGeometry {
            radius_m: self.wheel_radius_m,
            width_m: self.wheel_width_m,
            grouser_count: self.grouser_count,
            grouser_height_m: self.grouser_height_m,
        }
    }

    /// Wheel-centre positions in the body frame `[forward, right, down]`,
    /// m, FL FR RL RR ([`terra_log::wheel_positions_in_rover_m`]).
    pub fn wheel_positions_in_rover_m(&self) -> [[f64; 3]; 4] {
        terra_log::wheel_positions_in_rover_m(self.wheelbase_m, self.track_m)
    }

    /// Static load per wheel on level ground, N, FL FR RL RR.
    pub fn static_wheel_loads_n(&self) -> [f64; 4] {
        self.wheel_loads_n(0.0, 0.0)
    }

    /// Wheel loads at body pitch and roll (rad), N: the differential splits
    /// the weight evenly between the sides at level roll; each side's strut
    /// pair splits it front/rear by the centre-of-mass position; the
    /// centre-of-mass height transfers load downhill.
    pub fn wheel_loads_n(&self, pitch_rad: f64, roll_rad: f64) -> [f64; 4] {
        let weight = self.mass_kg * GRAVITY_M_PER_S2 * pitch_rad.cos() * roll_rad.cos();
        let front = (0.5
            + (self.com_forward_m - self.com_height_m * pitch_rad.tan()) / self.wheelbase_m)
            .clamp(0.05, 0.95);
        let right = (0.5 + self.com_height_m * roll_rad.tan() / self.track_m).clamp(0.05, 0.95);
        [
            weight * front * (1.0 - right),
            weight * front * right,
            weight * (1.0 - front) * (1.0 - right),
            weight * (1.0 - front) * right,
        ]
    }
}

/// Where one wheel sits on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelContact {
    /// Axle height, m (positive up).
    pub axle_height_m: f64,
    /// Angle of the contact point ahead of the axle's vertical, rad
    /// (positive = contact in front: climbing a step).
    pub contact_angle_rad: f64,
    /// Undisturbed surface height under the axle, m.
    pub surface_height_m: f64,
}

/// Rim contact of a wheel centred over `(x, y)` heading `yaw`, sunk `sinkage_m`
/// into the surface: the rim is lowered onto the height profile along the
/// heading (a rigid wheel climbs onto a step before its axle is over it).
pub fn wheel_contact(
    world: &World,
    x_m: f64,
    y_m: f64,
    yaw_rad: f64,
    radius_m: f64,
    sinkage_m: f64,
) -> WheelContact {
    let (c, s) = (yaw_rad.cos(), yaw_rad.sin());
    let mut best = f64::NEG_INFINITY;
    let mut best_u = 0.0;
    for k in 0..CONTACT_SAMPLES {
        let u = radius_m * (2.0 * k as f64 / (CONTACT_SAMPLES - 1) as f64 - 1.0) * 0.95;
        let h = world.height_at(x_m + u * c, y_m + u * s) + (radius_m * radius_m - u * u).sqrt();
        if h > best {
            best = h;
            best_u = u;
        }
    }
    let surface = world.height_at(x_m, y_m);
    WheelContact {
        axle_height_m: best - sinkage_m,
        contact_angle_rad: (best_u / radius_m).clamp(-1.0, 1.0).asin(),
        surface_height_m: surface,
    }
}

/// Body pose from the four axle heights (FL FR RL RR) with TORTOISE's
/// differential: each side's pitch from its two axles, the body pitch their
/// mean, roll from the left/right mean heights, height the mean of all four.
pub fn body_pose(
    geom: &RoverGeometry,
    x_m: f64,
    y_m: f64,
    yaw_rad: f64,
    axle_heights_m: [f64; 4],
) -> (Pose, [f64; 2]) {
    let h = axle_heights_m;
    let pitch_left = ((h[FL] - h[RL]) / geom.wheelbase_m).atan();
    let pitch_right = ((h[FR] - h[RR]) / geom.wheelbase_m).atan();
    let pitch = 0.5 * (pitch_left + pitch_right);
    let roll = (((h[FL] + h[RL]) - (h[FR] + h[RR])) / 2.0 / geom.track_m).atan();
    let height = h.iter().sum::<f64>() / 4.0;
    (
        Pose::from_xyz_rpy([x_m, y_m, -height], [roll, pitch, yaw_rad]),
        [pitch_left, pitch_right],
    )
}

/// World `(x, y)` of each wheel centre's ground point for a body at `(x, y, yaw)`.
pub fn wheel_ground_points(
    geom: &RoverGeometry,
    x_m: f64,
    y_m: f64,
    yaw_rad: f64,
) -> [[f64; 2]; 4] {
    let (c, s) = (yaw_rad.cos(), yaw_rad.sin());
    geom.wheel_positions_in_rover_m()
        .map(|[f, r, _]| [x_m + f * c - r * s, y_m + f * s + r * c])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tortoise_loads_and_geometry() -> crate::Result<()> {
        let s = Scenario::builtin("beach")?;
        let g = RoverGeometry::from_scenario(&s);
        assert!((g.wheelbase_m - 0.60).abs() < 1e-12 && (g.track_m - 0.449).abs() < 1e-12);
        let loads = g.static_wheel_loads_n();
        for l in loads {
            assert!((l - 12.0 * GRAVITY_M_PER_S2 / 4.0).abs() < 1e-9);
        }
        // Nose up: load moves to the rear wheels.
        let up = g.wheel_loads_n(0.2, 0.0);
        assert!(up[RR] > up[FR]);
        // Right side down: load moves to the right wheels.
        let right = g.wheel_loads_n(0.0, 0.2);
        assert!(right[FR] > right[FL]);
        Ok(())
    }

    #[test]
    fn pose_signs_follow_terra_core() -> crate::Result<()> {
        let s = Scenario::builtin("beach")?;
        let g = RoverGeometry::from_scenario(&s);
        // Front axles higher: nose up = positive pitch.
        let (p, _) = body_pose(&g, 0.0, 0.0, 0.0, [0.11, 0.11, 0.10, 0.10]);
        assert!(p.pitch_rad > 0.0);
        // Right axles lower: positive roll.
        let (p, _) = body_pose(&g, 0.0, 0.0, 0.0, [0.11, 0.10, 0.11, 0.10]);
        assert!(p.roll_rad > 0.0);
        Ok(())
    }
}
