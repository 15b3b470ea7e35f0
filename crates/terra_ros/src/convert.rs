//! Frames and angles between terralearn and ROS (REP 103).
//!
//! terralearn's world and body frames are x forward, y right, z down
//! (`terra_core::frames`); ROS's `odom` and `base_link` are x forward,
//! y left, z up. The two differ by a half turn about x: positions map as
//! `(x, -y, -z)`, roll keeps its sign, pitch and yaw change theirs. Camera
//! optical frames are the same in both (x right, y down, z forward).
//!
//! Orientations travel as quaternions in ROS. [`quaternion_exact`] picks,
//! among the quaternions within three units in the last place of the
//! nearest one, the first whose conversion back by [`rpy_from_quaternion`]
//! gives the original angles bit for bit. About four poses in five have
//! one; the others come back within an ulp or two, which is why terralearn's
//! own bags also carry the exact angles (`/terralearn/odometry_angles`).

use terra_core::frames::Pose;

/// `0 - x`: negation that keeps `+0.0` positive (a zero angle stays `+0.0`
/// through both directions of the conversion).
fn flip(x: f64) -> f64 {
    0.0 - x
}

/// ROS position of a terralearn (x forward, y right, z down) position.
pub fn ros_from_frd(p: [f64; 3]) -> [f64; 3] {
    [p[0], flip(p[1]), flip(p[2])]
}

/// terralearn position of a ROS (x forward, y left, z up) position.
pub fn frd_from_ros(p: [f64; 3]) -> [f64; 3] {
    [p[0], flip(p[1]), flip(p[2])]
}

/// Quaternion `[x, y, z, w]` of Z-Y-X Tait–Bryan angles (ROS's `setRPY`).
pub fn quaternion_from_rpy(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll * 0.5).sin_cos();
    let (sp, cp) = (pitch * 0.5).sin_cos();
    let (sy, cy) = (yaw * 0.5).sin_cos();
    [
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ]
}

/// Z-Y-X Tait–Bryan angles `(roll, pitch, yaw)` of a quaternion
/// `[x, y, z, w]` (normalized first; pitch clamped at ±90°).
pub fn rpy_from_quaternion(q: [f64; 4]) -> (f64, f64, f64) {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    // Unit within rounding: used as is (normalizing would only add rounding).
    let [x, y, z, w] = if (n - 1.0).abs() < 1e-12 {
        q
    } else if n > 0.0 && n.is_finite() {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        [0.0, 0.0, 0.0, 1.0]
    };
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

fn same_bits(a: (f64, f64, f64), b: (f64, f64, f64)) -> bool {
    a.0.to_bits() == b.0.to_bits()
        && a.1.to_bits() == b.1.to_bits()
        && a.2.to_bits() == b.2.to_bits()
}

fn nudge(x: f64, ulps: i64) -> f64 {
    if ulps == 0 || !x.is_finite() {
        return x;
    }
    let mut v = x;
    for _ in 0..ulps.unsigned_abs() {
        v = if ulps > 0 { v.next_up() } else { v.next_down() };
    }
    v
}

/// The quaternion of `(roll, pitch, yaw)` that [`rpy_from_quaternion`] turns
/// back into exactly these angles, and whether one was found (if not, the
/// plain [`quaternion_from_rpy`], off by an ulp or so).
pub fn quaternion_exact(roll: f64, pitch: f64, yaw: f64) -> ([f64; 4], bool) {
    let q = quaternion_from_rpy(roll, pitch, yaw);
    let want = (roll, pitch, yaw);
    if same_bits(rpy_from_quaternion(q), want) {
        return (q, true);
    }
    const STEPS: [i64; 7] = [0, 1, -1, 2, -2, 3, -3];
    for a in STEPS {
        for b in STEPS {
            for c in STEPS {
                for d in STEPS {
                    let cand = [
                        nudge(q[0], a),
                        nudge(q[1], b),
                        nudge(q[2], c),
                        nudge(q[3], d),
                    ];
                    if same_bits(rpy_from_quaternion(cand), want) {
                        return (cand, true);
                    }
                }
            }
        }
    }
    (q, false)
}

/// A terralearn `world_from_rover` pose as a ROS `odom_from_base_link`
/// position and quaternion, and whether the quaternion is exact (see
/// [`quaternion_exact`]).
pub fn ros_pose(pose: &Pose) -> ([f64; 3], [f64; 4], bool) {
    let (q, exact) = quaternion_exact(pose.roll_rad, flip(pose.pitch_rad), flip(pose.yaw_rad));
    (ros_from_frd(pose.position_m), q, exact)
}

/// The terralearn pose of a ROS `odom_from_base_link` position and
/// quaternion.
pub fn frd_pose(position: [f64; 3], q_xyzw: [f64; 4]) -> Pose {
    let (roll, pitch, yaw) = rpy_from_quaternion(q_xyzw);
    Pose {
        position_m: frd_from_ros(position),
        roll_rad: roll,
        pitch_rad: flip(pitch),
        yaw_rad: flip(yaw),
    }
}

/// A body-frame rigid transform's rotation `[w, x, y, z]` (terralearn, FRD
/// body) as the `[x, y, z, w]` rotation of the same camera in ROS's
/// `base_link` (FLU): conjugation by the half turn about x.
pub fn ros_rotation_of_frd(wxyz: [f64; 4]) -> [f64; 4] {
    [wxyz[1], flip(wxyz[2]), flip(wxyz[3]), wxyz[0]]
}

/// Inverse of [`ros_rotation_of_frd`].
pub fn frd_rotation_of_ros(xyzw: [f64; 4]) -> [f64; 4] {
    [xyzw[3], xyzw[0], flip(xyzw[1]), flip(xyzw[2])]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trip_is_exact_for_typical_rover_angles() {
        let mut misses = 0;
        let mut k = 0u64;
        for i in 0..2000 {
            // A deterministic spread of angles: small tilts, any heading.
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = |s: u32| ((k >> s) & 0xffff) as f64 / 65535.0 - 0.5;
            let (r, p, y) = (u(0) * 0.6, u(16) * 0.6, u(32) * 6.2 + f64::from(i) * 1e-9);
            let (q, exact) = quaternion_exact(r, p, y);
            let back = rpy_from_quaternion(q);
            if exact {
                assert!(same_bits(back, (r, p, y)));
            } else {
                misses += 1;
                assert!((back.0 - r).abs() < 1e-14 && (back.2 - y).abs() < 1e-14);
            }
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-14);
        }
        // Measured: about one pose in five has no exact quaternion nearby.
        assert!(misses < 600, "{misses} of 2000 poses not exact");
    }

    #[test]
    fn frames_and_zero_signs() {
        let pose = Pose {
            position_m: [1.0, 2.0, 0.5],
            roll_rad: 0.1,
            pitch_rad: 0.0,
            yaw_rad: 0.3,
        };
        let (p, q, _) = ros_pose(&pose);
        assert_eq!(p, [1.0, -2.0, -0.5]);
        let back = frd_pose(p, q);
        assert_eq!(back.position_m, pose.position_m);
        assert!(back.pitch_rad.abs() < 1e-15);
        // Positive yaw turns right in terralearn: left-hand in ROS, so the
        // ROS yaw is negative.
        let (_, _, yaw_ros) = rpy_from_quaternion(q);
        assert!(yaw_ros < 0.0);
        let r = [0.5, 0.5, -0.5, 0.5];
        assert_eq!(frd_rotation_of_ros(ros_rotation_of_frd(r)), r);
    }
}
