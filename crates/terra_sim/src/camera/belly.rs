//! The belly camera's mounting, the right-front wheel it looks at, and the
//! rover body boxes that cast shadows.

use terra_core::frames::Isometry;
use terra_vision::camera::CameraModel;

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
    center: [f64; 3],
    radius_m: f64,
    half_width_m: f64,
    grouser_count: u32,
    grouser_m: f64,
    angle_rad: f64,
}

impl Wheel {
    pub(crate) fn right_front(g: &RoverGeometry, angle_rad: f64) -> Self {
        Wheel {
            center: [g.wheelbase_m / 2.0, g.track_m / 2.0, 0.0],
            radius_m: g.wheel_radius_m,
            half_width_m: g.wheel_width_m / 2.0,
            grouser_count: g.grouser_count.max(1),
            grouser_m: g.grouser_height_m,
            angle_rad,
        }
    }

    /// Nearest hit of a body-frame ray with the wheel (tread or inner face).
    pub(crate) fn intersect(&self, o: [f64; 3], d: [f64; 3]) -> Option<WheelHit> {
        let rel = [
            o[0] - self.center[0],
            o[1] - self.center[1],
            o[2] - self.center[2],
        ];
        let outer = self.radius_m + self.grouser_m;
        let mut best: Option<WheelHit> = None;
        // Tread: |(x, z)| = outer, |y| <= half width.
        let a = d[0] * d[0] + d[2] * d[2];
        if a > 1e-12 {
            let bq = 2.0 * (rel[0] * d[0] + rel[2] * d[2]);
            let cq = rel[0] * rel[0] + rel[2] * rel[2] - outer * outer;
            let disc = bq * bq - 4.0 * a * cq;
            if disc >= 0.0 {
                let t = (-bq - disc.sqrt()) / (2.0 * a);
                let y = rel[1] + t * d[1];
                if t > 1e-6 && y.abs() <= self.half_width_m {
                    let x = rel[0] + t * d[0];
                    let z = rel[2] + t * d[2];
                    let phi = z.atan2(x) + self.angle_rad;
                    let spacing = std::f64::consts::TAU / f64::from(self.grouser_count);
                    let frac = (phi / spacing).rem_euclid(1.0);
                    let grouser = frac < 0.18;
                    let tone = if grouser { 0.72 } else { 0.38 };
                    best = Some(WheelHit {
                        t_m: t,
                        normal_in_rover: [x / outer, 0.0, z / outer],
                        albedo: [tone, tone, tone * 1.03],
                    });
                }
            }
        }
        // Inner and outer faces: y = -+half width, disk of radius `outer`.
        if d[1].abs() > 1e-12 {
            for side in [-1.0, 1.0] {
                let t = (side * self.half_width_m - rel[1]) / d[1];
                if t <= 1e-6 || best.is_some_and(|b| b.t_m <= t) {
                    continue;
                }
                let x = rel[0] + t * d[0];
                let z = rel[2] + t * d[2];
                let rho = x.hypot(z);
                if rho <= outer {
                    let phi = z.atan2(x) + self.angle_rad;
                    let spoke = (phi * 3.0).cos() > 0.7 && rho < 0.85 * self.radius_m;
                    let hub = rho < 0.25 * self.radius_m;
                    let tone = if hub {
                        0.25
                    } else if spoke {
                        0.62
                    } else {
                        0.5
                    };
                    best = Some(WheelHit {
                        t_m: t,
                        normal_in_rover: [0.0, side, 0.0],
                        albedo: [tone, tone, tone * 1.04],
                    });
                }
            }
        }
        best
    }
}
