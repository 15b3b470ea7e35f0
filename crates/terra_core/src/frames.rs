//! Frames and poses.
//!
//! The inertial (world) frame is the one of thesis 3.1.2.1.3: origin at the
//! rover's start position, axes `[forward, right, down]` (x along the
//! initial heading, y to the right, z down), in metres. The rover body frame
//! has the same convention attached to the rover: origin at the centre of the
//! wheelbase at axle height, x forward, y right, z down.
//!
//! A transform is named `b_from_a`: it maps coordinates in frame `a` into
//! frame `b`, so `point_in_world = world_from_rover * point_in_rover`.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid transform between two frames (rotation then translation), metres.
pub type Isometry = Isometry3<f64>;

/// Pose of the rover body in the world frame.
///
/// Angles are Z-Y-X (yaw, then pitch, then roll) Tait-Bryan angles, radians:
/// positive pitch raises the nose, positive roll lowers the right side
/// (rotation about +x of a `[forward, right, down]` frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position of the body origin in the world frame, metres `[forward, right, down]`.
    pub position_m: [f64; 3],
    /// Roll about body x, radians.
    pub roll_rad: f64,
    /// Pitch about body y, radians.
    pub pitch_rad: f64,
    /// Yaw (heading) about world z (down), radians; positive turns right.
    pub yaw_rad: f64,
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            position_m: [0.0; 3],
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
        }
    }
}

impl Pose {
    /// A pose from a position and `[roll, pitch, yaw]` angles in radians.
    ///
    /// ```
    /// # use terra_core::frames::Pose;
    /// let p = Pose::from_xyz_rpy([1.0, 2.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
    /// let ahead = p.world_from_rover() * nalgebra::Point3::new(1.0, 0.0, 0.0);
    /// assert!((ahead.x - 1.0).abs() < 1e-12 && (ahead.y - 3.0).abs() < 1e-12);
    /// ```
    pub fn from_xyz_rpy(position_m: [f64; 3], rpy_rad: [f64; 3]) -> Self {
        Pose {
            position_m,
            roll_rad: rpy_rad[0],
            pitch_rad: rpy_rad[1],
            yaw_rad: rpy_rad[2],
        }
    }

    /// The transform from rover body coordinates to world coordinates.
    pub fn world_from_rover(&self) -> Isometry {
        // In a [forward, right, down] frame a positive rotation about +y moves
        // points ahead of the rover to negative z, i.e. up: nose up.
        let rotation =
            UnitQuaternion::from_euler_angles(self.roll_rad, self.pitch_rad, self.yaw_rad);
        Isometry::from_parts(
            Translation3::new(self.position_m[0], self.position_m[1], self.position_m[2]),
            rotation,
        )
    }

    /// The inverse transform, world to rover body.
    pub fn rover_from_world(&self) -> Isometry {
        self.world_from_rover().inverse()
    }

    /// Express a body-frame point in the world frame.
    pub fn point_in_world(&self, point_in_rover: [f64; 3]) -> [f64; 3] {
        let p = self.world_from_rover() * Point3::from(Vector3::from(point_in_rover));
        [p.x, p.y, p.z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nose_up_pitch_raises_points_ahead() {
        // Raising the nose moves a point ahead of the rover upward, i.e. to negative z (down axis).
        let p = Pose::from_xyz_rpy([0.0; 3], [0.0, 0.1, 0.0]);
        let ahead = p.point_in_world([1.0, 0.0, 0.0]);
        assert!(ahead[2] < 0.0, "{ahead:?}");
    }

    #[test]
    fn positive_roll_lowers_right_side() {
        let p = Pose::from_xyz_rpy([0.0; 3], [0.1, 0.0, 0.0]);
        let right = p.point_in_world([0.0, 1.0, 0.0]);
        assert!(right[2] > 0.0, "{right:?}");
    }

    #[test]
    fn inverse_round_trip() {
        let p = Pose::from_xyz_rpy([1.0, -2.0, 0.3], [0.05, -0.2, 1.0]);
        let q = p.rover_from_world() * (p.world_from_rover() * Point3::new(0.3, 0.4, 0.5));
        assert!((q - Point3::new(0.3, 0.4, 0.5)).norm() < 1e-12);
    }
}
