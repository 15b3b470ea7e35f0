//! A synthetic 640x480 frame for the feature benchmarks and the
//! `frame_cost` example: hash-noise colour and the mast camera's range over
//! gently undulating ground.

use terra_core::frames::Isometry;
use terra_vision::camera::{CameraModel, PinholeIntrinsics};
use terra_vision::patches::RangeImage;
use terra_vision::{Image, RgbImage};

pub const WIDTH: usize = 640;
pub const HEIGHT: usize = 480;
/// Stereo range drops out beyond this distance (Appendix A).
pub const MAX_RANGE_M: f64 = 8.0;

/// A textured, colored synthetic frame (deterministic hash noise).
pub fn frame_rgb() -> RgbImage {
    let noise = |r: usize, c: usize, k: u64| {
        let x = ((r * WIDTH + c) as u64)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(k.wrapping_mul(0xD1B5_4A32_D192_ED03));
        ((x >> 40) as f32) / (1u64 << 24) as f32
    };
    // Invariant: non-empty size.
    Image::from_fn(WIDTH, HEIGHT, |r, c| {
        [
            0.6 * noise(r, c, 1) + 0.2,
            0.5 * noise(r, c, 2) + 0.2,
            0.4 * noise(r, c, 3),
        ]
    })
    .expect("non-empty")
}

/// The mast camera over gently undulating ground: range by ray casting onto the
/// ground plane 0.1 m below the axle, NaN beyond 8 m or above the horizon.
pub fn frame_range() -> (RangeImage, Isometry) {
    // Invariant: valid constants.
    let intrinsics = PinholeIntrinsics::from_horizontal_fov(WIDTH as u32, HEIGHT as u32, 0.9)
        .expect("valid intrinsics");
    let rover_from_camera =
        CameraModel::rover_from_camera_mount([0.2, 0.0, -0.8], 25f64.to_radians(), 0.0);
    let camera = CameraModel::new(intrinsics, rover_from_camera);
    let mut points = Vec::with_capacity(WIDTH * HEIGHT);
    for r in 0..HEIGHT {
        for c in 0..WIDTH {
            let (o, d) = camera.ray_in_rover([c as f64, r as f64]);
            let ground_z = 0.1;
            let t = if d[2] > 1e-6 {
                (ground_z - o[2]) / d[2]
            } else {
                f64::INFINITY
            };
            if t.is_finite() && t < MAX_RANGE_M {
                let ray = intrinsics.ray_in_camera([c as f64, r as f64]);
                let bump = 0.01 * ((c as f64 * 0.37).sin() + (r as f64 * 0.23).cos());
                let t = t + bump;
                points.push([
                    (ray[0] * t) as f32,
                    (ray[1] * t) as f32,
                    (ray[2] * t) as f32,
                ]);
            } else {
                points.push([f32::NAN; 3]);
            }
        }
    }
    // Invariant: WIDTH * HEIGHT points pushed.
    (
        RangeImage::new(WIDTH, HEIGHT, points).expect("full frame"),
        rover_from_camera,
    )
}
