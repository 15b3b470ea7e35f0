//! The belly camera's mounting, the right-front wheel it looks at, and the
//! rover body boxes that cast shadows.

use terra_core::frames::Isometry;
use terra_vision::camera::{CameraModel, WheelCylinder, WheelSurface};

use super::render::BodyBox;
use crate::rover::RoverGeometry;

/// The belly camera: under the body's right edge, behind and inboard of
/// the right-front wheel, looking at the wheel's ground contact.
pub(crate) fn rover_from_belly(g: &RoverGeometry) -> Isometry {
    let (a, b) = (g.wheelbase_m / 2.0, g.track_m / 2.0);
    let eye = [a - 0.28, b - 0.13, -0.06];
    let target = [a + 0.02, b, 0.6 * g.wheel_radius_m];
    // Invariant: eye and target differ and the axis is not vertical.
    CameraModel::rover_from_camera_look_at(eye, target)
        .unwrap_or_else(|| CameraModel::rover_from_camera_mount(eye, 0.5, 0.3))
}

/// TORTOISE's body, mast and wheels as boxes in the body frame (80 cm long,
/// 50 cm wide, 90 cm tall, App. A), for cast shadows.
pub(crate) fn body_boxes(g: &RoverGeometry) -> Vec<BodyBox> {
    let (a, b, r) = (g.wheelbase_m / 2.0, g.track_m / 2.0, g.wheel_radius_m);
    let ww = g.wheel_width_m / 2.0;
    let top = -(0.9 - r);
    let mut boxes = vec![
        // Main body between the wheels.
        BodyBox {
            min: [-0.33, -(b - ww - 0.01), -0.30],
            max: [0.33, b - ww - 0.01, -0.06],
        },
        // Mast.
        BodyBox {
            min: [0.06, -0.03, top + 0.06],
            max: [0.14, 0.03, -0.30],
        },
        // Stereo head.
        BodyBox {
            min: [0.07, -0.15, top - 0.01],
            max: [0.16, 0.15, top + 0.06],
        },
    ];
    for (x, y) in [(a, -b), (-a, -b), (-a, b)] {
        boxes.push(BodyBox {
            min: [x - r, y - ww, -r],
            max: [x + r, y + ww, r],
        });
    }
    boxes
}

/// A wheel-ray hit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WheelHit {
    pub t_m: f64,
    pub normal_in_rover: [f64; 3],
    pub albedo: [f64; 3],
}

/// The right-front wheel: a grousered aluminium cylinder, axis along body y.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wheel {
    /// The tread's outer surface (grousers included) for ray casting.
    shape: WheelCylinder,
    /// Radius without the grousers, m (spokes and hub scale with it).
    radius_m: f64,
    grouser_count: u32,
    angle_rad: f64,
}

impl Wheel {
    pub(crate) fn right_front(g: &RoverGeometry, angle_rad: f64) -> Self {
        Wheel {
            shape: WheelCylinder {
                center_in_rover_m: g.wheel_positions_in_rover_m()[terra_log::RIGHT_FRONT],
                radius_m: g.wheel_radius_m + g.grouser_height_m,
                half_width_m: g.wheel_width_m / 2.0,
            },
            radius_m: g.wheel_radius_m,
            grouser_count: g.grouser_count.max(1),
            angle_rad,
        }
    }

    /// Nearest hit of a body-frame ray with the wheel (tread or a face),
    /// shaded: grousers on the tread, spokes and hub on the faces.
    pub(crate) fn intersect(&self, o: [f64; 3], d: [f64; 3]) -> Option<WheelHit> {
        let hit = self.shape.intersect(o, d)?;
        let [x, _, z] = hit.point_from_center_m;
        let phi = z.atan2(x) + self.angle_rad;
        let (normal_in_rover, albedo) = match hit.surface {
            WheelSurface::Tread => {
                let outer = self.shape.radius_m;
                let spacing = std::f64::consts::TAU / f64::from(self.grouser_count);
                let grouser = (phi / spacing).rem_euclid(1.0) < 0.18;
                let tone = if grouser { 0.72 } else { 0.38 };
                ([x / outer, 0.0, z / outer], [tone, tone, tone * 1.03])
            }
            face => {
                let side = if face == WheelSurface::FaceMinusY {
                    -1.0
                } else {
                    1.0
                };
                let rho = x.hypot(z);
                let spoke = (phi * 3.0).cos() > 0.7 && rho < 0.85 * self.radius_m;
                let hub = rho < 0.25 * self.radius_m;
                let tone = if hub {
                    0.25
                } else if spoke {
                    0.62
                } else {
                    0.5
                };
                ([0.0, side, 0.0], [tone, tone, tone * 1.04])
            }
        };
        Some(WheelHit {
            t_m: hit.t_m,
            normal_in_rover,
            albedo,
        })
    }
}
