//! Pinhole camera model: intrinsics, `rover_from_camera` extrinsics,
//! projection, unprojection and pixel rays; and the wheel a camera may see
//! ([`WheelCylinder`]: ray–cylinder intersection).
//!
//! # Frames and pixel conventions
//!
//! * **Camera frame** (`*_in_camera`): origin at the optical centre, metres;
//!   **x right**, **y down**, **z forward along the optical axis** (the usual
//!   computer-vision convention, as in OpenCV and Appendix A's Videre SVS).
//!   A point is in front of the camera when `z > 0`.
//! * **Rover body frame** (`*_in_rover`): terra_core's `[forward, right, down]`
//!   body frame (3.1.2.1.3). `rover_from_camera` maps camera coordinates into
//!   it: `point_in_rover = rover_from_camera * point_in_camera`.
//! * **Pixels** `[u, v]`: `u` along image columns (right), `v` along rows
//!   (down), in pixels. The centre of pixel `(column i, row j)` is at
//!   `[i as f64, j as f64]` (OpenCV convention), so the image covers
//!   `u ∈ [-0.5, width - 0.5)`, `v ∈ [-0.5, height - 0.5)`.
//!
//! Lens distortion is not modelled: the simulator renders ideal rectified
//! images, as the Videre pair delivers after its on-board rectification.
//!
//! ```
//! use terra_vision::camera::{CameraModel, PinholeIntrinsics};
//! # fn main() -> Result<(), terra_vision::camera::CameraError> {
//! let intrinsics = PinholeIntrinsics::new(500.0, 500.0, 319.5, 239.5, 640, 480)?;
//! // A mast camera 0.9 m above the axle, pitched 20° down.
//! let rover_from_camera =
//!     CameraModel::rover_from_camera_mount([0.2, 0.0, -0.9], 20f64.to_radians(), 0.0);
//! let camera = CameraModel::new(intrinsics, rover_from_camera);
//! let ground_ahead_in_rover = [5.0, 0.0, 0.1];
//! let pixel = camera.project_rover(ground_ahead_in_rover).expect("in front");
//! assert!(camera.intrinsics.contains(pixel));
//! # Ok(()) }
//! ```

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use terra_core::frames::Isometry;

/// Why a camera model could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CameraError {
    /// A focal length was not finite and positive.
    #[error("focal length {name} = {value} px must be finite and > 0")]
    BadFocalLength {
        /// `fx_px` or `fy_px`.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The principal point was not finite.
    #[error("principal point ({cx_px}, {cy_px}) px must be finite")]
    BadPrincipalPoint {
        /// Column of the principal point.
        cx_px: f64,
        /// Row of the principal point.
        cy_px: f64,
    },
    /// Width or height was zero.
    #[error("image size {width_px}x{height_px} px must be at least 1x1")]
    EmptyImage {
        /// Image width.
        width_px: u32,
        /// Image height.
        height_px: u32,
    },
    /// A field of view outside (0, π).
    #[error("horizontal field of view {hfov_rad} rad must be in (0, pi)")]
    BadFieldOfView {
        /// The offending value.
        hfov_rad: f64,
    },
}

/// Pinhole intrinsics of a rectified camera, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PinholeIntrinsics {
    /// Focal length along columns, pixels.
    pub fx_px: f64,
    /// Focal length along rows, pixels.
    pub fy_px: f64,
    /// Principal point column, pixels (pixel-centre convention, module docs).
    pub cx_px: f64,
    /// Principal point row, pixels.
    pub cy_px: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
}

impl PinholeIntrinsics {
    /// Validated intrinsics.
    ///
    /// # Errors
    /// [`CameraError`] if a focal length is not finite and positive, the
    /// principal point is not finite, or the image is empty.
    pub fn new(
        fx_px: f64,
        fy_px: f64,
        cx_px: f64,
        cy_px: f64,
        width_px: u32,
        height_px: u32,
    ) -> Result<Self, CameraError> {
        for (name, value) in [("fx_px", fx_px), ("fy_px", fy_px)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(CameraError::BadFocalLength { name, value });
            }
        }
        if !(cx_px.is_finite() && cy_px.is_finite()) {
            return Err(CameraError::BadPrincipalPoint { cx_px, cy_px });
        }
        if width_px == 0 || height_px == 0 {
            return Err(CameraError::EmptyImage {
                width_px,
                height_px,
            });
        }
        Ok(PinholeIntrinsics {
            fx_px,
            fy_px,
            cx_px,
            cy_px,
            width_px,
            height_px,
        })
    }

    /// Square-pixel intrinsics with the principal point at the image centre
    /// and the given horizontal field of view (radians).
    ///
    /// # Errors
    /// [`CameraError`] for an empty image or a field of view outside (0, π).
    ///
    /// ```
    /// # use terra_vision::camera::PinholeIntrinsics;
    /// let k = PinholeIntrinsics::from_horizontal_fov(640, 480, 60f64.to_radians()).unwrap();
    /// assert!((k.fx_px - 320.0 / 30f64.to_radians().tan()).abs() < 1e-9);
    /// ```
    pub fn from_horizontal_fov(
        width_px: u32,
        height_px: u32,
        hfov_rad: f64,
    ) -> Result<Self, CameraError> {
        if !(hfov_rad.is_finite() && hfov_rad > 0.0 && hfov_rad < std::f64::consts::PI) {
            return Err(CameraError::BadFieldOfView { hfov_rad });
        }
        let f_px = 0.5 * f64::from(width_px) / (0.5 * hfov_rad).tan();
        Self::new(
            f_px,
            f_px,
            0.5 * (f64::from(width_px) - 1.0),
            0.5 * (f64::from(height_px) - 1.0),
            width_px,
            height_px,
        )
    }

    /// The same camera at a different resolution (scale factor per axis
    /// `new_width / width`, `new_height / height`), e.g. a half-size image.
    ///
    /// # Errors
    /// [`CameraError::EmptyImage`] if a new size is zero.
    pub fn resized(&self, width_px: u32, height_px: u32) -> Result<Self, CameraError> {
        let sx = f64::from(width_px) / f64::from(self.width_px);
        let sy = f64::from(height_px) / f64::from(self.height_px);
        Self::new(
            self.fx_px * sx,
            self.fy_px * sy,
            (self.cx_px + 0.5) * sx - 0.5,
            (self.cy_px + 0.5) * sy - 0.5,
            width_px,
            height_px,
        )
    }

    /// Project a camera-frame point (metres) to a pixel `[u, v]`; `None` when
    /// the point is not in front of the camera (`z <= 0` or not finite). The
    /// pixel may lie outside the image: check with [`Self::contains`].
    pub fn project(&self, point_in_camera: [f64; 3]) -> Option<[f64; 2]> {
        let [x, y, z] = point_in_camera;
        if !(z > 0.0 && z.is_finite()) {
            return None;
        }
        let u = self.fx_px * x / z + self.cx_px;
        let v = self.fy_px * y / z + self.cy_px;
        (u.is_finite() && v.is_finite()).then_some([u, v])
    }

    /// The camera-frame point at pixel `[u, v]` whose **depth** (z, metres
    /// along the optical axis, not range along the ray) is `depth_m`.
    pub fn unproject(&self, pixel: [f64; 2], depth_m: f64) -> [f64; 3] {
        let [x, y, z] = self.ray_direction_unnormalized(pixel);
        [x * depth_m, y * depth_m, z * depth_m]
    }

    /// Ray direction through pixel `[u, v]` in the camera frame, scaled so
    /// that `z = 1`.
    pub fn ray_direction_unnormalized(&self, pixel: [f64; 2]) -> [f64; 3] {
        [
            (pixel[0] - self.cx_px) / self.fx_px,
            (pixel[1] - self.cy_px) / self.fy_px,
            1.0,
        ]
    }

    /// Unit ray direction through pixel `[u, v]` in the camera frame.
    pub fn ray_in_camera(&self, pixel: [f64; 2]) -> [f64; 3] {
        let [x, y, z] = self.ray_direction_unnormalized(pixel);
        let norm = (x * x + y * y + z * z).sqrt();
        [x / norm, y / norm, z / norm]
    }

    /// Whether a pixel position lies inside the image.
    pub fn contains(&self, pixel: [f64; 2]) -> bool {
        pixel[0] >= -0.5
            && pixel[0] < f64::from(self.width_px) - 0.5
            && pixel[1] >= -0.5
            && pixel[1] < f64::from(self.height_px) - 0.5
    }

    /// The integer pixel `(column, row)` containing a pixel position, or
    /// `None` outside the image.
    pub fn pixel_index(&self, pixel: [f64; 2]) -> Option<(u32, u32)> {
        if !self.contains(pixel) {
            return None;
        }
        // In range by `contains`: 0 <= round(u) < width.
        Some((
            (pixel[0] + 0.5).floor() as u32,
            (pixel[1] + 0.5).floor() as u32,
        ))
    }
}

/// A calibrated camera: intrinsics plus where it sits on the rover.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Pinhole intrinsics.
    pub intrinsics: PinholeIntrinsics,
    /// Camera frame → rover body frame (module docs for both frames).
    pub rover_from_camera: Isometry,
}

impl CameraModel {
    /// A camera from its intrinsics and extrinsics.
    pub fn new(intrinsics: PinholeIntrinsics, rover_from_camera: Isometry) -> Self {
        CameraModel {
            intrinsics,
            rover_from_camera,
        }
    }

    /// Rover body → camera transform (inverse of `rover_from_camera`).
    pub fn camera_from_rover(&self) -> Isometry {
        self.rover_from_camera.inverse()
    }

    /// The `rover_from_camera` transform of a camera at `position_in_rover_m`
    /// looking along the rover's forward axis, rotated right by `yaw_rad`
    /// (about the body's down axis) and then tilted down by `pitch_down_rad`,
    /// with image rows parallel to the ground (no roll).
    pub fn rover_from_camera_mount(
        position_in_rover_m: [f64; 3],
        pitch_down_rad: f64,
        yaw_rad: f64,
    ) -> Isometry {
        // Camera axes in body coordinates before tilt: x_c = right (+y_r),
        // y_c = down (+z_r), z_c = forward (+x_r). These are the columns.
        let base = Rotation3::from_matrix_unchecked(Matrix3::new(
            0.0, 0.0, 1.0, //
            1.0, 0.0, 0.0, //
            0.0, 1.0, 0.0,
        ));
        // In a [forward, right, down] frame a positive rotation about +y
        // raises the forward axis (terra_core::frames), so pitch down is
        // negative about +y; yaw right is positive about +z (down).
        let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad);
        let pitch = Rotation3::from_axis_angle(&Vector3::y_axis(), -pitch_down_rad);
        let rotation = yaw * pitch * base;
        Isometry::from_parts(
            Translation3::from(Vector3::from(position_in_rover_m)),
            UnitQuaternion::from_rotation_matrix(&rotation),
        )
    }

    /// The `rover_from_camera` transform of a camera at `eye_in_rover_m`
    /// whose optical axis points at `target_in_rover_m`, with image rows
    /// level (camera x has no body-down component) and image "down" towards
    /// body down. Returns `None` if eye and target coincide or the axis is
    /// (anti)parallel to the body's down axis (roll is then undefined).
    pub fn rover_from_camera_look_at(
        eye_in_rover_m: [f64; 3],
        target_in_rover_m: [f64; 3],
    ) -> Option<Isometry> {
        let eye = Vector3::from(eye_in_rover_m);
        let z_c = (Vector3::from(target_in_rover_m) - eye).try_normalize(1e-12)?;
        let down = Vector3::z();
        // x_c = down × z_c points right when looking forward.
        let x_c = down.cross(&z_c).try_normalize(1e-9)?;
        let y_c = z_c.cross(&x_c);
        let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x_c, y_c, z_c]));
        Some(Isometry::from_parts(
            Translation3::from(eye),
            UnitQuaternion::from_rotation_matrix(&rotation),
        ))
    }

    /// Project a rover-frame point to a pixel (see [`PinholeIntrinsics::project`]).
    pub fn project_rover(&self, point_in_rover: [f64; 3]) -> Option<[f64; 2]> {
        let p = self.camera_from_rover() * Point3::from(Vector3::from(point_in_rover));
        self.intrinsics.project([p.x, p.y, p.z])
    }

    /// Express a camera-frame point in the rover frame.
    pub fn point_in_rover(&self, point_in_camera: [f64; 3]) -> [f64; 3] {
        let p = self.rover_from_camera * Point3::from(Vector3::from(point_in_camera));
        [p.x, p.y, p.z]
    }

    /// The ray through a pixel in the rover frame: `(origin_m, unit direction)`.
    pub fn ray_in_rover(&self, pixel: [f64; 2]) -> ([f64; 3], [f64; 3]) {
        let d =
            self.rover_from_camera.rotation * Vector3::from(self.intrinsics.ray_in_camera(pixel));
        let o = self.rover_from_camera.translation.vector;
        ([o.x, o.y, o.z], [d.x, d.y, d.z])
    }

    /// The ray through a pixel in the world frame given `world_from_rover`:
    /// `(origin_m, unit direction)`.
    pub fn ray_in_world(
        &self,
        world_from_rover: &Isometry,
        pixel: [f64; 2],
    ) -> ([f64; 3], [f64; 3]) {
        let world_from_camera = world_from_rover * self.rover_from_camera;
        let d = world_from_camera.rotation * Vector3::from(self.intrinsics.ray_in_camera(pixel));
        let o = world_from_camera.translation.vector;
        ([o.x, o.y, o.z], [d.x, d.y, d.z])
    }
}

/// A wheel seen by a camera on the rover: a closed cylinder with its axis
/// along the rover's y axis (body frame `[forward, right, down]`), for
/// casting pixel rays ([`CameraModel::ray_in_rover`]) at it: which pixels
/// of the belly camera show the wheel, and where the renderer shades it.
///
/// ```
/// use terra_vision::camera::{WheelCylinder, WheelSurface};
/// let wheel = WheelCylinder { center_in_rover_m: [0.3, 0.22, 0.0], radius_m: 0.11, half_width_m: 0.025 };
/// let hit = wheel.intersect([0.0, 0.22, 0.0], [1.0, 0.0, 0.0]).expect("straight at the tread");
/// assert!((hit.t_m - 0.19).abs() < 1e-12 && hit.surface == WheelSurface::Tread);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelCylinder {
    /// The axle's centre in the rover frame, m.
    pub center_in_rover_m: [f64; 3],
    /// Radius of the tread (grousers included where they block rays), m.
    pub radius_m: f64,
    /// Half the wheel's width, m.
    pub half_width_m: f64,
}

/// Which surface of a [`WheelCylinder`] a ray met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelSurface {
    /// The curved tread.
    Tread,
    /// The flat face at `y = center - half width` (inboard on the right side).
    FaceMinusY,
    /// The flat face at `y = center + half width`.
    FacePlusY,
}

/// Where a ray met a [`WheelCylinder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelHit {
    /// Distance along the (unit) ray, m.
    pub t_m: f64,
    /// The surface met.
    pub surface: WheelSurface,
    /// The hit point relative to the axle centre, rover axes, m.
    pub point_from_center_m: [f64; 3],
}

impl WheelCylinder {
    /// Where the unit ray `origin + t dir` (rover frame) first enters the
    /// wheel through the tread or a face, farther than 1 µm; `None` when
    /// it passes by. A ray that starts inside the wheel (a shadow ray from
    /// terrain the wheel has sunk into) meets only a face it crosses, not
    /// the tread it leaves through.
    pub fn intersect(
        &self,
        origin_in_rover_m: [f64; 3],
        dir_in_rover: [f64; 3],
    ) -> Option<WheelHit> {
        let (o, d, c) = (origin_in_rover_m, dir_in_rover, self.center_in_rover_m);
        let rel = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
        let at = |t: f64| [rel[0] + t * d[0], rel[1] + t * d[1], rel[2] + t * d[2]];
        let rr = self.radius_m * self.radius_m;
        let mut best: Option<WheelHit> = None;
        let mut take = |t: f64, surface: WheelSurface| {
            if t > 1e-6 && best.is_none_or(|b| t < b.t_m) {
                best = Some(WheelHit {
                    t_m: t,
                    surface,
                    point_from_center_m: at(t),
                });
            }
        };
        // Tread: x^2 + z^2 = r^2 with |y| <= half width.
        let a = d[0] * d[0] + d[2] * d[2];
        if a > 1e-12 {
            let b = 2.0 * (rel[0] * d[0] + rel[2] * d[2]);
            let cq = rel[0] * rel[0] + rel[2] * rel[2] - rr;
            let disc = b * b - 4.0 * a * cq;
            if disc >= 0.0 {
                // The entering root only: a ray leaving the wheel from inside is
                // not a hit (see above).
                let t = (-b - disc.sqrt()) / (2.0 * a);
                if at(t)[1].abs() <= self.half_width_m {
                    take(t, WheelSurface::Tread);
                }
            }
        }
        // Faces: y = -+ half width, inside the disk of radius r.
        if d[1].abs() > 1e-12 {
            for (side, surface) in [
                (-1.0, WheelSurface::FaceMinusY),
                (1.0, WheelSurface::FacePlusY),
            ] {
                let t = (side * self.half_width_m - rel[1]) / d[1];
                let p = at(t);
                if p[0].hypot(p[2]) <= self.radius_m {
                    take(t, surface);
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_cylinder_blocks_rays_through_it() {
        let w = WheelCylinder {
            center_in_rover_m: [0.3, 0.22, 0.0],
            radius_m: 0.11,
            half_width_m: 0.025,
        };
        // From the side, straight at the hub: hits the inner face.
        let hit = w.intersect([0.3, 0.0, 0.0], [0.0, 1.0, 0.0]).expect("hit");
        assert!((hit.t_m - (0.22 - 0.025)).abs() < 1e-9);
        assert_eq!(hit.surface, WheelSurface::FaceMinusY);
        // From behind at axle height: hits the tread.
        let hit = w.intersect([0.0, 0.22, 0.0], [1.0, 0.0, 0.0]).expect("hit");
        assert!((hit.t_m - (0.3 - 0.11)).abs() < 1e-9);
        assert!((hit.point_from_center_m[0] + 0.11).abs() < 1e-9);
        // Passing beside the wheel, or pointing away: no hit.
        assert!(w.intersect([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]).is_none());
        assert!(w.intersect([0.0, 0.22, 0.0], [-1.0, 0.0, 0.0]).is_none());
        // Through the tread at a slant that enters by a face: the face is nearer.
        let d = [0.6f64, 0.8, 0.0];
        let hit = w
            .intersect([0.3 - 0.6 * 0.3, 0.22 - 0.8 * 0.3, 0.0], d)
            .expect("hit");
        assert_eq!(hit.surface, WheelSurface::FaceMinusY);
        // From inside (terrain the wheel sank into) out through the tread:
        // no hit; out through a face: that face.
        assert!(w.intersect([0.3, 0.22, 0.1], [0.0, 0.0, 1.0]).is_none());
        let hit = w
            .intersect([0.3, 0.22, 0.1], [0.0, 1.0, 0.0])
            .expect("face");
        assert_eq!(hit.surface, WheelSurface::FacePlusY);
    }

    fn camera() -> CameraModel {
        let k = PinholeIntrinsics::new(520.0, 510.0, 318.2, 241.7, 640, 480).expect("valid");
        CameraModel::new(
            k,
            CameraModel::rover_from_camera_mount([0.3, 0.1, -0.9], 0.4, 0.05),
        )
    }

    #[test]
    fn project_unproject_round_trip() {
        let cam = camera();
        let k = cam.intrinsics;
        for &(u, v, z) in &[(0.0, 0.0, 1.0), (320.4, 100.2, 7.5), (639.0, 479.0, 0.3)] {
            let p = k.unproject([u, v], z);
            let back = k.project(p).expect("in front");
            assert!((back[0] - u).abs() < 1e-9 && (back[1] - v).abs() < 1e-9);
            assert!((p[2] - z).abs() < 1e-12);
        }
        // Through the rover frame too.
        let p_in_cam = k.unproject([100.0, 300.0], 4.0);
        let p_in_rover = cam.point_in_rover(p_in_cam);
        let back = cam.project_rover(p_in_rover).expect("in front");
        assert!((back[0] - 100.0).abs() < 1e-9 && (back[1] - 300.0).abs() < 1e-9);
    }

    #[test]
    fn behind_camera_does_not_project() {
        let k = camera().intrinsics;
        assert!(k.project([0.0, 0.0, -1.0]).is_none());
        assert!(k.project([1.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn mount_axes_follow_convention() {
        // No tilt: optical axis is body forward, camera x is body right, y body down.
        let iso = CameraModel::rover_from_camera_mount([0.0; 3], 0.0, 0.0);
        let z = iso.rotation * Vector3::z();
        let x = iso.rotation * Vector3::x();
        let y = iso.rotation * Vector3::y();
        assert!((z - Vector3::x()).norm() < 1e-12);
        assert!((x - Vector3::y()).norm() < 1e-12);
        assert!((y - Vector3::z()).norm() < 1e-12);
        // Tilted down: the optical axis gains a positive (down) component.
        let iso = CameraModel::rover_from_camera_mount([0.0; 3], 0.3, 0.0);
        let z = iso.rotation * Vector3::z();
        assert!((z.z - 0.3f64.sin()).abs() < 1e-12 && z.x > 0.0);
    }

    #[test]
    fn look_at_matches_mount() {
        let a = CameraModel::rover_from_camera_mount([0.0, 0.0, -1.0], 0.5, 0.0);
        let b = CameraModel::rover_from_camera_look_at(
            [0.0, 0.0, -1.0],
            [0.5f64.cos(), 0.0, -1.0 + 0.5f64.sin()],
        )
        .expect("well defined");
        assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
        assert!(CameraModel::rover_from_camera_look_at([0.0; 3], [0.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn principal_ray_is_optical_axis() {
        let cam = camera();
        let k = cam.intrinsics;
        let r = k.ray_in_camera([k.cx_px, k.cy_px]);
        assert!((r[2] - 1.0).abs() < 1e-12);
        let (_, d) = cam.ray_in_rover([k.cx_px, k.cy_px]);
        let axis = cam.rover_from_camera.rotation * Vector3::z();
        assert!((Vector3::from(d) - axis).norm() < 1e-12);
    }

    #[test]
    fn bad_intrinsics_are_errors() {
        assert!(PinholeIntrinsics::new(0.0, 1.0, 0.0, 0.0, 1, 1).is_err());
        assert!(PinholeIntrinsics::new(1.0, f64::NAN, 0.0, 0.0, 1, 1).is_err());
        assert!(PinholeIntrinsics::new(1.0, 1.0, 0.0, 0.0, 0, 1).is_err());
        assert!(PinholeIntrinsics::from_horizontal_fov(640, 480, 4.0).is_err());
    }

    #[test]
    fn resized_keeps_rays() {
        let k = PinholeIntrinsics::from_horizontal_fov(640, 480, 1.0).expect("valid");
        let h = k.resized(320, 240).expect("valid");
        // Pixel corner (-0.5, -0.5) maps to the same ray.
        let a = k.ray_in_camera([-0.5, -0.5]);
        let b = h.ray_in_camera([-0.5, -0.5]);
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        assert_eq!(h.pixel_index([319.4, 239.4]), Some((319, 239)));
        assert_eq!(h.pixel_index([319.6, 0.0]), None);
    }
}
