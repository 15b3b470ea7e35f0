//! Stereo frames from a sensor log, as `terra_vision` wants them.
//!
//! The log stores a stereo frame as a left 8-bit RGB image and a range
//! array of camera-frame points, both `(H, W, ...)` ndarrays
//! ([`terra_log::StereoFrame`]), and the camera as a manifest entry
//! ([`terra_log::CameraInfo`]: pinhole intrinsics and `body_from_camera`).
//! This module turns them into a [`terra_vision::RgbImage`] (channels in
//! `[0, 1]`), a [`terra_vision::patches::RangeImage`] (NaN = no range) and a
//! [`terra_vision::camera::CameraModel`] (`rover_from_camera`), checking every
//! shape against the manifest, and runs [`terra_vision::frame_appearances`]
//! on them ([`stereo_frame_appearances`]).
//!
//! Sensors only: nothing here reads ground truth; the pose passed in is the
//! learner's estimate.

use terra_core::Timestamp;
use terra_core::appearance::PatchAppearance;
use terra_core::frames::{Isometry, Pose};
use terra_log::{CameraInfo, Manifest, PoseSample, STEREO_CAMERA, StereoFrame};
use terra_vision::camera::{CameraModel, PinholeIntrinsics, WheelCylinder};
use terra_vision::patches::RangeImage;
use terra_vision::{FrameAppearances, FrameOptions, RgbImage, VisionError};
use thiserror::Error;

/// Why a logged stereo frame cannot be turned into vision inputs.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FrameError {
    /// The manifest has no camera of this name.
    #[error("manifest.json lists no camera named {name:?}; this log has no such frames")]
    NoCamera {
        /// The camera asked for.
        name: String,
    },
    /// The camera entry cannot make a camera model.
    #[error("camera {camera:?} in manifest.json: {problem}")]
    BadCamera {
        /// Camera name.
        camera: String,
        /// What is wrong.
        problem: String,
    },
    /// An array of the frame has the wrong shape.
    #[error("stereo frame {what}: shape {found:?}, expected {expected}")]
    Shape {
        /// Which array (`left image`, `range`).
        what: &'static str,
        /// Its shape.
        found: Vec<usize>,
        /// What the camera entry asks for.
        expected: String,
    },
    /// `terra_vision` refused the converted frame.
    #[error("stereo frame: {0}")]
    Vision(#[from] VisionError),
    /// The manifest lacks the rover geometry a computation needs.
    #[error("manifest.json: {what} missing; the wheel position cannot be known without it")]
    NoGeometry {
        /// What is missing.
        what: &'static str,
    },
    /// A [`BellyRegion`] whose extents are not `[min, max]` with `min < max`.
    #[error(
        "belly region {forward_m:?} m forward, {right_m:?} m right: each extent must be [min, max] with min < max"
    )]
    BadBellyRegion {
        /// The forward extent given.
        forward_m: [f64; 2],
        /// The rightward extent given.
        right_m: [f64; 2],
    },
}

/// `Result` with [`FrameError`].
pub type Result<T, E = FrameError> = std::result::Result<T, E>;

/// The left camera of a stereo frame, ready for `terra_vision`.
#[derive(Debug, Clone, PartialEq)]
pub struct VisionFrame {
    /// Left image, channels in `[0, 1]`.
    pub rgb: RgbImage,
    /// Per-pixel points in the left camera frame, metres (NaN = no range).
    pub range: RangeImage,
    /// Intrinsics and `rover_from_camera` of the left camera.
    pub camera: CameraModel,
}

/// The stereo pair's left camera entry (the reference camera of range).
///
/// # Errors
/// [`FrameError::NoCamera`] if the log has no stereo camera.
pub fn stereo_camera_info(manifest: &Manifest) -> Result<&CameraInfo> {
    manifest
        .cameras
        .iter()
        .find(|c| c.name == STEREO_CAMERA)
        .ok_or_else(|| FrameError::NoCamera {
            name: STEREO_CAMERA.to_owned(),
        })
}

/// The camera model (intrinsics, `rover_from_camera`) of a manifest camera entry.
///
/// # Errors
/// [`FrameError::BadCamera`] for invalid intrinsics, a non-finite
/// translation or a rotation quaternion that is not (close to) unit length.
pub fn camera_model(info: &CameraInfo) -> Result<CameraModel> {
    let bad = |problem: String| FrameError::BadCamera {
        camera: info.name.clone(),
        problem,
    };
    let intrinsics = PinholeIntrinsics::new(
        info.fx_px,
        info.fy_px,
        info.cx_px,
        info.cy_px,
        info.width_px,
        info.height_px,
    )
    .map_err(|e| bad(e.to_string()))?;
    let t = info.body_from_camera.translation_m;
    if !t.iter().all(|v| v.is_finite()) {
        return Err(bad(format!(
            "body_from_camera.translation_m {t:?} is not finite"
        )));
    }
    let q = info.body_from_camera.rotation_wxyz;
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(norm.is_finite() && (norm - 1.0).abs() < 1e-3) {
        return Err(bad(format!(
            "body_from_camera.rotation_wxyz {q:?} has norm {norm}, expected a unit quaternion"
        )));
    }
    Ok(CameraModel::new(
        intrinsics,
        info.body_from_camera.to_isometry(),
    ))
}

/// Convert a logged stereo frame into `terra_vision` inputs, checking both
/// arrays against the camera entry's size.
///
/// # Errors
/// [`FrameError::Shape`] if the image is not `(height_px, width_px, 3)` or
/// the range not `(height_px, width_px, 3)`; [`FrameError::BadCamera`] as
/// [`camera_model`].
pub fn vision_frame(frame: &StereoFrame, info: &CameraInfo) -> Result<VisionFrame> {
    let camera = camera_model(info)?;
    let (h, w) = (info.height_px as usize, info.width_px as usize);
    let expected = || format!("({h}, {w}, 3) as camera {:?} says", info.name);
    if frame.left_rgb.dim() != (h, w, 3) {
        return Err(FrameError::Shape {
            what: "left image",
            found: frame.left_rgb.shape().to_vec(),
            expected: expected(),
        });
    }
    if frame.points_in_camera_m.dim() != (h, w, 3) {
        return Err(FrameError::Shape {
            what: "range",
            found: frame.points_in_camera_m.shape().to_vec(),
            expected: expected(),
        });
    }
    let rgb_bytes = frame.left_rgb.as_standard_layout();
    let rgb = match rgb_bytes.as_slice() {
        Some(bytes) => RgbImage::from_rgb8(w, h, bytes)?,
        // Unreachable: a standard-layout array is contiguous.
        None => RgbImage::from_rgb8(w, h, &rgb_bytes.iter().copied().collect::<Vec<_>>())?,
    };
    // Row-major (h, w, 3): one point per three values, no per-pixel views.
    let points_std = frame.points_in_camera_m.as_standard_layout();
    let points: Vec<[f32; 3]> = points_std
        .as_slice()
        .expect("a standard-layout array is contiguous")
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let range = RangeImage::new(w, h, points)?;
    Ok(VisionFrame { rgb, range, camera })
}

/// The appearance of every patch a logged stereo frame saw, under the pose
/// estimate `world_from_rover` at the frame's `time`.
///
/// # Errors
/// As [`vision_frame`], and [`FrameError::Vision`] for options out of range.
///
/// ```
/// use ndarray::Array3;
/// use terra_core::{Timestamp, frames::Isometry};
/// use terra_log::{CameraInfo, RigidTransform, StereoFrame};
/// use terra_system::frames::stereo_frame_appearances;
/// use terra_vision::FrameOptions;
/// // A 4x2 camera looking straight down (camera axes = body axes) 1 m above the ground.
/// let info = CameraInfo {
///     name: "stereo_left".into(), folder: "stereo".into(), rate_hz: 0.66,
///     width_px: 4, height_px: 2, fx_px: 40.0, fy_px: 40.0, cx_px: 1.5, cy_px: 0.5,
///     body_from_camera: RigidTransform::from_isometry(&Isometry::identity()),
///     description: String::new(), stereo_baseline_m: None,
/// };
/// let frame = StereoFrame {
///     left_rgb: Array3::from_elem((2, 4, 3), 128),
///     points_in_camera_m: Array3::from_shape_fn((2, 4, 3), |(r, c, k)| {
///         [0.03 * c as f32 + 0.01, 0.03 * r as f32 + 0.01, 1.0][k]
///     }),
/// };
/// let seen = stereo_frame_appearances(&frame, &info, &Isometry::identity(),
///     Timestamp::from_secs_f64(1.5), &FrameOptions::default())?;
/// assert_eq!(seen.patches.len(), 1); // all 8 pixels on patch (0, 0)
/// assert_eq!(seen.patches[0].pixel_count(), 8);
/// # Ok::<(), terra_system::frames::FrameError>(())
/// ```
pub fn stereo_frame_appearances(
    frame: &StereoFrame,
    info: &CameraInfo,
    world_from_rover: &Isometry,
    time: Timestamp,
    options: &FrameOptions,
) -> Result<FrameAppearances> {
    let v = vision_frame(frame, info)?;
    Ok(terra_vision::frame_appearances(
        &v.rgb,
        &v.range,
        &v.camera.rover_from_camera,
        world_from_rover,
        time,
        options,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;
    use terra_log::RigidTransform;

    fn info(w: u32, h: u32) -> CameraInfo {
        CameraInfo {
            name: STEREO_CAMERA.to_owned(),
            folder: "stereo".to_owned(),
            rate_hz: 0.66,
            width_px: w,
            height_px: h,
            fx_px: 100.0,
            fy_px: 100.0,
            cx_px: 0.5 * (f64::from(w) - 1.0),
            cy_px: 0.5 * (f64::from(h) - 1.0),
            body_from_camera: RigidTransform::from_isometry(&CameraModel::rover_from_camera_mount(
                [0.2, 0.0, -0.9],
                0.5,
                0.0,
            )),
            description: String::new(),
            stereo_baseline_m: None,
        }
    }

    fn frame(w: usize, h: usize) -> StereoFrame {
        StereoFrame {
            left_rgb: Array3::from_shape_fn((h, w, 3), |(r, c, k)| (r * 10 + c + k) as u8),
            points_in_camera_m: Array3::from_shape_fn((h, w, 3), |(r, c, k)| {
                if r == 0 && c == 0 {
                    f32::NAN
                } else {
                    [0.01 * c as f32, 0.01 * r as f32, 2.0][k]
                }
            }),
        }
    }

    #[test]
    fn pixels_keep_row_major_order_and_scale() -> Result<()> {
        let v = vision_frame(&frame(5, 3), &info(5, 3))?;
        assert_eq!((v.rgb.width(), v.rgb.height()), (5, 3));
        // Pixel (row 2, col 4), channel 1: 2 * 10 + 4 + 1 = 25.
        assert_eq!(v.rgb.pixel(2, 4)[1], 25.0 / 255.0);
        let p = v.range.points_in_camera_m()[2 * 5 + 4];
        assert_eq!(p, [0.04, 0.02, 2.0]);
        assert!(v.range.points_in_camera_m()[0][0].is_nan());
        let expect = CameraModel::rover_from_camera_mount([0.2, 0.0, -0.9], 0.5, 0.0);
        assert!(
            v.camera
                .rover_from_camera
                .rotation
                .angle_to(&expect.rotation)
                < 1e-12
        );
        Ok(())
    }

    #[test]
    fn appearances_from_a_logged_frame() -> Result<()> {
        let seen = stereo_frame_appearances(
            &frame(5, 3),
            &info(5, 3),
            &Isometry::identity(),
            Timestamp::from_secs_f64(1.0),
            &FrameOptions::default(),
        )?;
        assert_eq!(seen.valid_pixel_count, 14);
        let total: usize = seen.patches.iter().map(|p| p.pixel_count()).sum();
        assert_eq!(total, 14);
        Ok(())
    }

    #[test]
    fn wrong_shapes_are_named() {
        let err = vision_frame(&frame(5, 3), &info(6, 3));
        assert!(
            matches!(
                err,
                Err(FrameError::Shape {
                    what: "left image",
                    ..
                })
            ),
            "{err:?}"
        );
        let mut f = frame(5, 3);
        f.points_in_camera_m = Array3::zeros((3, 5, 2));
        let err = vision_frame(&f, &info(5, 3));
        match err {
            Err(e @ FrameError::Shape { what: "range", .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("(3, 5, 3)"), "{msg}");
            }
            other => panic!("expected a range shape error, got {other:?}"),
        }
    }

    #[test]
    fn bad_camera_entries_are_errors() {
        let mut i = info(5, 3);
        i.fx_px = 0.0;
        assert!(matches!(
            camera_model(&i),
            Err(FrameError::BadCamera { .. })
        ));
        let mut i = info(5, 3);
        i.body_from_camera.rotation_wxyz = [0.0; 4];
        assert!(matches!(
            camera_model(&i),
            Err(FrameError::BadCamera { .. })
        ));
        let mut i = info(5, 3);
        i.body_from_camera.translation_m[1] = f64::NAN;
        assert!(matches!(
            camera_model(&i),
            Err(FrameError::BadCamera { .. })
        ));
        let log = terra_log::sample::rover_log(1.0);
        let mut m = log.manifest;
        m.cameras.clear();
        assert!(matches!(
            stereo_camera_info(&m),
            Err(FrameError::NoCamera { .. })
        ));
    }
}

/// The ground next to the right-front wheel as the belly camera sees it
/// (5.1.4.1's local training): a rectangle on the ground plane (one wheel
/// radius below the axle, body frame `[forward, right, down]`) around the
/// wheel's contact point, minus every pixel whose ray meets the wheel
/// first.
///
/// ```
/// use terra_system::frames::BellyRegion;
/// let region = BellyRegion::default();
/// assert!(region.check().is_ok());
/// assert!(BellyRegion { forward_m: [0.1, -0.1], ..region }.check().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BellyRegion {
    /// Forward extent relative to the contact point, m `[min, max]`.
    pub forward_m: [f64; 2],
    /// Rightward extent relative to the contact point, m `[min, max]`
    /// (negative = inboard, towards the body).
    pub right_m: [f64; 2],
}

impl Default for BellyRegion {
    /// One 20 cm patch around the contact point along the track, from
    /// 15 cm inboard to 10 cm outboard.
    fn default() -> Self {
        BellyRegion {
            forward_m: [-0.10, 0.10],
            right_m: [-0.15, 0.10],
        }
    }
}

impl BellyRegion {
    /// Both extents finite with `min < max`.
    ///
    /// # Errors
    /// [`FrameError::BadBellyRegion`] otherwise.
    pub fn check(&self) -> Result<()> {
        let ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] < r[1];
        if ok(self.forward_m) && ok(self.right_m) {
            Ok(())
        } else {
            Err(FrameError::BadBellyRegion {
                forward_m: self.forward_m,
                right_m: self.right_m,
            })
        }
    }

    /// Row-major indices of the belly pixels that show this region of flat
    /// ground and not the wheel, from the belly camera entry and the rover
    /// geometry of the manifest (sensor side: no truth).
    ///
    /// # Errors
    /// [`FrameError::NoCamera`] without a belly camera,
    /// [`FrameError::NoGeometry`] without wheelbase and track,
    /// [`FrameError::BadCamera`] for an unusable camera entry,
    /// [`FrameError::BadBellyRegion`] for a bad region.
    pub fn mask(&self, manifest: &Manifest) -> Result<Vec<u32>> {
        self.check()?;
        let info = manifest
            .cameras
            .iter()
            .find(|c| c.name == terra_log::BELLY_CAMERA)
            .ok_or_else(|| FrameError::NoCamera {
                name: terra_log::BELLY_CAMERA.to_string(),
            })?;
        let camera = camera_model(info)?;
        let contact = crate::proprio::right_front_wheel_in_rover_m(manifest).ok_or(
            FrameError::NoGeometry {
                what: "rover.wheelbase_m or rover.track_m",
            },
        )?;
        let rover = &manifest.rover;
        let wheel = WheelCylinder {
            center_in_rover_m: contact,
            radius_m: rover.wheel_radius_m + rover.grouser_height_m,
            half_width_m: rover.wheel_width_m / 2.0,
        };
        let ground_z = rover.wheel_radius_m;
        let (w, h) = (info.width_px, info.height_px);
        let mut mask = Vec::new();
        for r in 0..h {
            for c in 0..w {
                let (o, d) = camera.ray_in_rover([f64::from(c), f64::from(r)]);
                if d[2] <= 1e-9 {
                    continue; // looks up or level: no ground
                }
                let t = (ground_z - o[2]) / d[2];
                if t <= 0.0 || wheel.intersect(o, d).is_some_and(|hit| hit.t_m < t) {
                    continue;
                }
                let dx = o[0] + t * d[0] - contact[0];
                let dy = o[1] + t * d[1] - contact[1];
                if (self.forward_m[0]..=self.forward_m[1]).contains(&dx)
                    && (self.right_m[0]..=self.right_m[1]).contains(&dy)
                {
                    mask.push(r * w + c);
                }
            }
        }
        Ok(mask)
    }
}

/// What the rover made of one stereo frame: per-patch appearance with each
/// patch's pixels, placed with the pose estimate from odometry (never the
/// true pose).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFrame {
    /// Stereo frame index in the log.
    pub index: usize,
    /// Frame time.
    pub time: Timestamp,
    /// Image width, px.
    pub width: usize,
    /// Image height, px.
    pub height: usize,
    /// One entry per 20 cm patch with range, sorted by patch index.
    pub patches: Vec<PatchAppearance>,
    /// Row-major pixel indices of each patch (same order as `patches`).
    pub pixel_indices: Vec<Vec<u32>>,
    /// Pixels with range.
    pub valid_range_pixels: usize,
    /// Patches with 1-2 points (no geometry; Table E-2).
    pub patches_without_geometry: usize,
    /// Where the pose came from (`odometry` or a fallback).
    pub pose_source: &'static str,
}

/// The odometry pose at or just before `t` (the first one before the first
/// sample), and where it came from: `"odometry"`, or the start pose when
/// the log has no odometry.
pub fn odometry_pose_at(odometry: Option<&[PoseSample]>, t: Timestamp) -> (Pose, &'static str) {
    match odometry {
        Some(o) if !o.is_empty() => {
            let i = o.partition_point(|s| s.t <= t).saturating_sub(1);
            (o[i].pose, "odometry")
        }
        _ => (Pose::default(), "start pose (the log has no odometry)"),
    }
}

/// Color, texture and geometry features of every patch of one frame,
/// every pixel kept, and the pixels of each patch (for pictures and for
/// scoring against a true class image).
///
/// # Errors
/// As [`stereo_frame_appearances`]: the frame's arrays disagree with the
/// camera entry, or the camera entry is unusable.
pub fn frame_patches(
    index: usize,
    time: Timestamp,
    frame: &StereoFrame,
    camera: &CameraInfo,
    odometry: Option<&[PoseSample]>,
) -> Result<SensorFrame> {
    let (pose, pose_source) = odometry_pose_at(odometry, time);
    let seen = stereo_frame_appearances(
        frame,
        camera,
        &pose.world_from_rover(),
        time,
        &FrameOptions::default(),
    )?;
    let pixel_indices = seen
        .table
        .patches
        .iter()
        .map(|entry| seen.table.pixels_of(entry).to_vec())
        .collect();
    Ok(SensorFrame {
        index,
        time,
        width: seen.table.width,
        height: seen.table.height,
        valid_range_pixels: seen.valid_pixel_count,
        patches_without_geometry: seen.patches_without_geometry,
        patches: seen.patches,
        pixel_indices,
        pose_source,
    })
}
