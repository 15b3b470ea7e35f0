//! Pixels to terrain patches (thesis 1.4.2, 3.1.2.1.3, 5.1.2.4.2).
//!
//! Each valid range pixel (a 3-D point in the camera frame) is carried into
//! the inertial frame with `world_from_camera = world_from_rover *
//! rover_from_camera` (the rover pose is the drifting *estimate*, not truth)
//! and assigned to the 20 cm patch under it ([`PatchIndex`]). The frame's
//! [`PatchTable`] lists every patch that received at least one point, sorted
//! by patch index, with the pixels it holds (indices into the frame, so the
//! color and texture images need not be copied), its geometry features, its
//! point count and its mean range from the camera.
//!
//! Explicit outcomes instead of silent numbers: a patch with 1 or 2 points
//! has [`PatchGeometry::TooFewPoints`]; a frame with no valid range gives an
//! empty table ([`PatchTable::is_empty`]); patches with 0 points do not
//! appear (no pixel names them).

use std::ops::Range;

use nalgebra::Vector3;
use rayon::prelude::*;
use terra_core::frames::Isometry;
use terra_core::grid::{PATCH_SIZE_M, PatchIndex};

use crate::color::COLOR_FEATURE_COUNT;
use crate::error::{Result, VisionError};
use crate::geometry::{GeometryFeatures, MIN_POINTS_FOR_GEOMETRY, geometry_from_points};
use crate::image::{ColorImage, TextureImage};
use crate::texture::TEXTURE_FEATURE_COUNT;

/// Color + texture features per pixel, as stored for a patch.
pub const PIXEL_FEATURE_COUNT: usize = COLOR_FEATURE_COUNT + TEXTURE_FEATURE_COUNT;

/// Pixels per rayon task for the per-pixel transform.
const PIXELS_PER_TASK: usize = 8192;
/// Dense counting-sort grids larger than this many cells per valid point fall back to sorting.
const MAX_GRID_CELLS_PER_POINT: usize = 4;
/// Dense grids up to this many cells are always allowed.
const MIN_GRID_CELLS: usize = 1 << 16;

/// Per-pixel 3-D points of one stereo frame in the camera frame, metres; NaN marks no range.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeImage {
    width: usize,
    height: usize,
    points_in_camera_m: Vec<[f32; 3]>,
}

impl RangeImage {
    /// A range image from row-major points (camera frame: x right, y down, z forward, metres).
    ///
    /// A pixel is valid when all three coordinates are finite.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] or [`VisionError::SizeMismatch`].
    pub fn new(width: usize, height: usize, points_in_camera_m: Vec<[f32; 3]>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        if points_in_camera_m.len() != width * height {
            return Err(VisionError::SizeMismatch {
                width,
                height,
                expected: width * height,
                actual: points_in_camera_m.len(),
            });
        }
        Ok(RangeImage {
            width,
            height,
            points_in_camera_m,
        })
    }

    /// Width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row-major points, camera frame, metres (NaN = no range).
    pub fn points_in_camera_m(&self) -> &[[f32; 3]] {
        &self.points_in_camera_m
    }
}

/// Geometry outcome of one patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PatchGeometry {
    /// Features from [`MIN_POINTS_FOR_GEOMETRY`] or more points.
    Features(GeometryFeatures),
    /// 1 or 2 points: no plane can be fitted.
    TooFewPoints {
        /// Points in the patch.
        point_count: usize,
    },
}

impl PatchGeometry {
    /// The features, if there were enough points.
    pub fn features(&self) -> Option<&GeometryFeatures> {
        match self {
            PatchGeometry::Features(f) => Some(f),
            PatchGeometry::TooFewPoints { .. } => None,
        }
    }
}

/// One patch seen in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchEntry {
    /// The 20 cm inertial patch.
    pub index: PatchIndex,
    /// Range of [`PatchTable::pixel_indices`] holding this patch's pixels (ascending).
    pub pixels: Range<usize>,
    /// Number of range points (= pixels) in the patch, at least 1.
    pub point_count: usize,
    /// Mean Euclidean distance of the patch's points from the camera, metres.
    pub mean_range_m: f64,
    /// Geometry features (eqs. 3-22 to 3-27) of the patch's points in the world frame.
    pub geometry: PatchGeometry,
}

/// The patches of one frame, sorted by [`PatchIndex`].
#[derive(Debug, Clone, PartialEq)]
pub struct PatchTable {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Patches with at least one point, sorted by index.
    pub patches: Vec<PatchEntry>,
    /// Row-major pixel indices (`row * width + col`) grouped by patch; see [`PatchEntry::pixels`].
    pub pixel_indices: Vec<u32>,
    /// Pixels with a finite range point.
    pub valid_pixel_count: usize,
}

impl PatchTable {
    /// Whether the frame had no valid range (no patches).
    pub fn is_empty(&self) -> bool {
        self.patches.is_empty()
    }

    /// The pixel indices of one patch.
    pub fn pixels_of(&self, entry: &PatchEntry) -> &[u32] {
        &self.pixel_indices[entry.pixels.clone()]
    }

    /// Copy out the color + texture features (`[4 color, 9 texture]`) of a patch's pixels.
    ///
    /// # Errors
    /// [`VisionError::FrameSizeMismatch`] if the images are not the frame's size.
    pub fn pixel_features(
        &self,
        entry: &PatchEntry,
        color: &ColorImage,
        texture: &TextureImage,
    ) -> Result<Vec<[f32; PIXEL_FEATURE_COUNT]>> {
        for (what, w, h) in [
            ("color features vs. range", color.width(), color.height()),
            (
                "texture features vs. range",
                texture.width(),
                texture.height(),
            ),
        ] {
            if (w, h) != (self.width, self.height) {
                return Err(VisionError::FrameSizeMismatch {
                    what,
                    width_a: w,
                    height_a: h,
                    width_b: self.width,
                    height_b: self.height,
                });
            }
        }
        Ok(self
            .pixels_of(entry)
            .iter()
            .map(|&k| {
                let c = color.data()[k as usize];
                let t = texture.data()[k as usize];
                let mut out = [0.0f32; PIXEL_FEATURE_COUNT];
                out[..COLOR_FEATURE_COUNT].copy_from_slice(&c);
                out[COLOR_FEATURE_COUNT..].copy_from_slice(&t);
                out
            })
            .collect())
    }
}

/// Assign every valid range pixel to its patch and compute per-patch geometry.
///
/// `rover_from_camera` is the camera's mounting (e.g.
/// `CameraModel::rover_from_camera`), `world_from_rover` the pose estimate
/// (`Pose::world_from_rover()`).
///
/// ```
/// # use terra_vision::patches::{patches_from_range, RangeImage, PatchGeometry};
/// # use terra_core::frames::{Isometry, Pose};
/// // A camera looking straight down from 1 m, seeing 3 points on flat ground.
/// let rover_from_camera = Isometry::identity(); // camera axes = rover axes, for brevity
/// let points = vec![[0.05, 0.05, 1.0], [0.1, 0.05, 1.0], [0.05, 0.1, 1.0], [f32::NAN; 3]];
/// let range = RangeImage::new(2, 2, points)?;
/// let table = patches_from_range(&range, &rover_from_camera, &Pose::default().world_from_rover());
/// assert_eq!(table.patches.len(), 1);
/// assert_eq!(table.valid_pixel_count, 3);
/// assert!(matches!(table.patches[0].geometry, PatchGeometry::Features(_)));
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn patches_from_range(
    range: &RangeImage,
    rover_from_camera: &Isometry,
    world_from_rover: &Isometry,
) -> PatchTable {
    let world_from_camera = world_from_rover * rover_from_camera;
    let points = range.points_in_camera_m();
    // A plain 3x3 matrix: applying the isometry's quaternion per point costs twice as much.
    let rotation = world_from_camera.rotation.to_rotation_matrix().into_inner();
    let translation = world_from_camera.translation.vector;
    let to_world = |p: &[f32; 3]| {
        let w = rotation * Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
            + translation;
        [w.x, w.y, w.z]
    };
    // Pass 1 (parallel): the patch of every pixel; invalid pixels get `None`.
    // World points are not kept (that array would cost more in page faults
    // than recomputing the transform for the grouped points below).
    let mut patch_of: Vec<Option<PatchIndex>> = vec![None; points.len()];
    patch_of
        .par_chunks_mut(PIXELS_PER_TASK)
        .zip(points.par_chunks(PIXELS_PER_TASK))
        .for_each(|(patch, src)| {
            for (q, p) in patch.iter_mut().zip(src) {
                if p.iter().all(|v| v.is_finite()) {
                    let w = to_world(p);
                    *q = Some(patch_index_of(w[0], w[1]));
                }
            }
        });
    let valid_pixel_count = patch_of.iter().filter(|w| w.is_some()).count();
    let (groups, pixel_indices) = group_by_patch(&patch_of, valid_pixel_count);
    // Points in grouped order, so each patch reads one contiguous slice.
    let grouped_world: Vec<[f64; 3]> = pixel_indices
        .par_iter()
        .map(|&k| to_world(&points[k as usize]))
        .collect();
    let camera_t = world_from_camera.translation.vector;
    let camera_m = [camera_t.x, camera_t.y, camera_t.z];
    let patches: Vec<PatchEntry> = groups
        .par_iter()
        .map(|(index, pixels)| {
            // Distance from the camera: isometries preserve it, so measure in the world frame.
            let range_sum_m: f64 = grouped_world[pixels.clone()]
                .iter()
                .map(|p| {
                    let d = [p[0] - camera_m[0], p[1] - camera_m[1], p[2] - camera_m[2]];
                    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
                })
                .sum();
            let point_count = pixels.len();
            let geometry = if point_count < MIN_POINTS_FOR_GEOMETRY {
                PatchGeometry::TooFewPoints { point_count }
            } else {
                match geometry_from_points(&grouped_world[pixels.clone()]) {
                    Ok(f) => PatchGeometry::Features(f),
                    // Unreachable in practice (points are finite, count checked),
                    // but reported rather than trusted.
                    Err(_) => PatchGeometry::TooFewPoints { point_count },
                }
            };
            PatchEntry {
                index: *index,
                pixels: pixels.clone(),
                point_count,
                mean_range_m: range_sum_m / point_count as f64,
                geometry,
            }
        })
        .collect();
    PatchTable {
        width: range.width(),
        height: range.height(),
        patches,
        pixel_indices,
        valid_pixel_count,
    }
}

/// Same result as [`PatchIndex::from_position_m`] (floor, saturating at the
/// i32 range), without the libm `floor` call that costs 5 % of a frame on
/// targets lacking SSE4.1.
fn patch_index_of(x_m: f64, y_m: f64) -> PatchIndex {
    let cell = |v_m: f64| {
        let t = v_m / PATCH_SIZE_M;
        // Truncation toward zero, corrected down for negative non-integers = floor.
        let i = t as i64;
        // `t as i64` saturates (NaN cannot occur: callers pass finite points),
        // so far points beyond the i64 range must not wrap when corrected.
        let floor = if (i as f64) > t {
            i.saturating_sub(1)
        } else {
            i
        };
        floor.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
    };
    PatchIndex {
        forward: cell(x_m),
        right: cell(y_m),
    }
}

/// Group valid pixels by patch: sorted `(patch, range into pixel list)` and the pixel list.
///
/// Counting sort over the bounding box of the frame's patches (a few
/// thousand cells for a stereo frame); falls back to a comparison sort when
/// outlying points make the box too large. Pixels stay in ascending order
/// within each patch either way.
fn group_by_patch(
    patch_of: &[Option<PatchIndex>],
    valid_pixel_count: usize,
) -> (Vec<(PatchIndex, Range<usize>)>, Vec<u32>) {
    if valid_pixel_count == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut lo = (i32::MAX, i32::MAX);
    let mut hi = (i32::MIN, i32::MIN);
    for p in patch_of.iter().flatten() {
        lo = (lo.0.min(p.forward), lo.1.min(p.right));
        hi = (hi.0.max(p.forward), hi.1.max(p.right));
    }
    let rows = (i64::from(hi.0) - i64::from(lo.0) + 1) as u64;
    let cols = (i64::from(hi.1) - i64::from(lo.1) + 1) as u64;
    let cells = rows.saturating_mul(cols);
    let limit = (valid_pixel_count * MAX_GRID_CELLS_PER_POINT).max(MIN_GRID_CELLS) as u64;
    if cells <= limit {
        let cols = cols as usize;
        let cell_of =
            |p: &PatchIndex| (p.forward - lo.0) as usize * cols + (p.right - lo.1) as usize;
        let mut counts = vec![0u32; cells as usize + 1];
        for p in patch_of.iter().flatten() {
            counts[cell_of(p) + 1] += 1;
        }
        let mut groups = Vec::new();
        for c in 0..cells as usize {
            let start = counts[c] as usize;
            counts[c + 1] += counts[c];
            let end = counts[c + 1] as usize;
            if end > start {
                let index = PatchIndex {
                    forward: lo.0 + (c / cols) as i32,
                    right: lo.1 + (c % cols) as i32,
                };
                groups.push((index, start..end));
            }
        }
        let mut next = counts;
        let mut pixels = vec![0u32; valid_pixel_count];
        for (k, w) in patch_of.iter().enumerate() {
            if let Some(p) = w {
                let slot = &mut next[cell_of(p)];
                pixels[*slot as usize] = k as u32;
                *slot += 1;
            }
        }
        (groups, pixels)
    } else {
        let mut keyed: Vec<(PatchIndex, u32)> = patch_of
            .iter()
            .enumerate()
            .filter_map(|(k, w)| w.map(|p| (p, k as u32)))
            .collect();
        keyed.par_sort_unstable();
        let mut groups: Vec<(PatchIndex, Range<usize>)> = Vec::new();
        for (k, (p, _)) in keyed.iter().enumerate() {
            match groups.last_mut() {
                Some((q, r)) if q == p => r.end = k + 1,
                _ => groups.push((*p, k..k + 1)),
            }
        }
        (groups, keyed.into_iter().map(|(_, k)| k).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::PointSpread;
    use approx::assert_abs_diff_eq;
    use terra_core::frames::Pose;

    /// Points on the plane `z_world = height(x, y)`, seen from a camera at the world origin
    /// with camera axes equal to world axes (identity transforms).
    fn range_of(points: Vec<[f32; 3]>, width: usize) -> RangeImage {
        let height = points.len() / width;
        // Invariant: the callers pass width * height points.
        RangeImage::new(width, height, points).expect("consistent test image")
    }

    proptest::proptest! {
        #[test]
        fn fast_patch_index_matches_terra_core(x in -1.0e4f64..1.0e4, y in -1.0e4f64..1.0e4, k in -50i32..50) {
            proptest::prop_assert_eq!(patch_index_of(x, y), PatchIndex::from_position_m(x, y));
            // Exact patch boundaries.
            let b = f64::from(k) * PATCH_SIZE_M;
            proptest::prop_assert_eq!(patch_index_of(b, -b), PatchIndex::from_position_m(b, -b));
        }
    }

    #[test]
    fn far_points_saturate_like_terra_core() {
        for v in [
            1.0e12,
            -1.0e12,
            4.0e8,
            -4.0e8,
            1.0e30,
            -1.0e30,
            f64::MAX,
            -f64::MAX,
        ] {
            assert_eq!(patch_index_of(v, -v), PatchIndex::from_position_m(v, -v));
        }
    }

    /// Range of a mast camera over ground flat in the rover frame (0.1 m below the axle).
    fn mast_camera_over_flat_ground() -> (RangeImage, Isometry) {
        use crate::camera::{CameraModel, PinholeIntrinsics};
        // Invariant: valid constants.
        let intrinsics =
            PinholeIntrinsics::from_horizontal_fov(160, 120, 0.9).expect("valid intrinsics");
        let rover_from_camera =
            CameraModel::rover_from_camera_mount([0.2, 0.0, -0.8], 25f64.to_radians(), 0.0);
        let camera = CameraModel::new(intrinsics, rover_from_camera);
        let mut points = Vec::new();
        for r in 0..120 {
            for c in 0..160 {
                let (o, d) = camera.ray_in_rover([f64::from(c), f64::from(r)]);
                let t = (0.1 - o[2]) / d[2];
                let ray = intrinsics.ray_in_camera([f64::from(c), f64::from(r)]);
                if d[2] > 1e-6 && t < 8.0 {
                    points.push(ray.map(|v| (v * t) as f32));
                } else {
                    points.push([f32::NAN; 3]);
                }
            }
        }
        (range_of(points, 160), rover_from_camera)
    }

    #[test]
    fn flat_ground_through_the_camera_model_and_a_pitched_pose() -> Result<()> {
        let (range, rover_from_camera) = mast_camera_over_flat_ground();
        for pitch_rad in [0.0, 0.1] {
            let pose = Pose::from_xyz_rpy([2.0, -1.0, 0.0], [0.0, pitch_rad, 0.3]);
            let t = patches_from_range(&range, &rover_from_camera, &pose.world_from_rover());
            assert!(t.patches.len() > 20, "{}", t.patches.len());
            assert_eq!(t.pixel_indices.len(), t.valid_pixel_count);
            let total: usize = t.patches.iter().map(|p| p.point_count).sum();
            assert_eq!(total, t.valid_pixel_count);
            for p in &t.patches {
                assert!(
                    p.mean_range_m > 0.8 && p.mean_range_m < 8.0,
                    "{}",
                    p.mean_range_m
                );
                if let Some(g) = p.geometry.features()
                    && g.spread != PointSpread::Line
                    && g.point_count >= 10
                {
                    // Ground flat in the rover frame tilts with the rover's pitch.
                    assert!((g.slope_rad - pitch_rad).abs() < 2e-3, "{g:?}");
                    assert!(g.plane_residual_m2 < 1e-8, "{g:?}");
                }
            }
        }
        Ok(())
    }

    #[test]
    fn no_valid_range_gives_empty_table() -> Result<()> {
        let range = RangeImage::new(4, 3, vec![[f32::NAN, 0.0, 1.0]; 12])?;
        let t = patches_from_range(&range, &Isometry::identity(), &Isometry::identity());
        assert!(t.is_empty());
        assert_eq!(t.valid_pixel_count, 0);
        assert!(t.pixel_indices.is_empty());
        Ok(())
    }

    #[test]
    fn pixels_go_to_their_patches_with_explicit_small_patches() -> Result<()> {
        // Patch (0,0): 4 points on a flat plane; patch (1,0): 2 points; patch (0,-1): 1 point.
        let pts = vec![
            [0.01, 0.01, 0.5],
            [0.15, 0.01, 0.5],
            [0.01, 0.15, 0.5],
            [0.15, 0.15, 0.5],
            [0.25, 0.05, 0.5],
            [0.3, 0.05, 0.5],
            [0.05, -0.1, 0.5],
            [f32::NAN; 3],
        ];
        let t = patches_from_range(
            &range_of(pts, 4),
            &Isometry::identity(),
            &Isometry::identity(),
        );
        assert_eq!(t.valid_pixel_count, 7);
        let idx: Vec<_> = t
            .patches
            .iter()
            .map(|p| (p.index.forward, p.index.right))
            .collect();
        assert_eq!(idx, vec![(0, -1), (0, 0), (1, 0)]);
        assert_eq!(t.pixels_of(&t.patches[1]), &[0, 1, 2, 3]);
        assert_eq!(
            t.patches[0].geometry,
            PatchGeometry::TooFewPoints { point_count: 1 }
        );
        assert_eq!(
            t.patches[2].geometry,
            PatchGeometry::TooFewPoints { point_count: 2 }
        );
        let g = t.patches[1]
            .geometry
            .features()
            .copied()
            .ok_or(VisionError::TooFewPoints { count: 0, min: 3 })?;
        assert_abs_diff_eq!(g.slope_rad, 0.0, epsilon = 1e-6);
        let r = (0.01f64.powi(2) * 2.0 + 0.25f64).sqrt();
        assert!(t.patches[1].mean_range_m > r - 1e-6);
        Ok(())
    }

    #[test]
    fn pose_moves_points_between_patches() -> Result<()> {
        let pts = vec![[0.05f32, 0.05, 0.3]; 3];
        let pose = Pose::from_xyz_rpy([1.0, -0.4, 0.0], [0.0, 0.0, 0.0]).world_from_rover();
        let t = patches_from_range(&range_of(pts, 3), &Isometry::identity(), &pose);
        assert_eq!(t.patches.len(), 1);
        assert_eq!(
            t.patches[0].index,
            PatchIndex {
                forward: 5,
                right: -2
            }
        );
        assert_abs_diff_eq!(
            t.patches[0].mean_range_m,
            (0.05f64.powi(2) * 2.0 + 0.09).sqrt(),
            epsilon = 1e-6
        );
        Ok(())
    }

    #[test]
    fn outliers_take_the_sorting_path_and_agree() -> Result<()> {
        let mut pts: Vec<[f32; 3]> = (0..40)
            .map(|k| [0.07 * k as f32, 0.03 * (k % 5) as f32, 1.0])
            .collect();
        pts.push([1.0e5, -1.0e5, 1.0]);
        pts.push([1.0e5, -1.0e5, 1.1]);
        pts.push([1.0e5, -1.0e5, 1.2]);
        let width = pts.len();
        let t = patches_from_range(
            &range_of(pts, width),
            &Isometry::identity(),
            &Isometry::identity(),
        );
        assert_eq!(t.valid_pixel_count, 43);
        assert_eq!(t.pixel_indices.len(), 43);
        assert!(t.patches.windows(2).all(|w| w[0].index < w[1].index));
        let last = t
            .patches
            .iter()
            .find(|p| p.index.forward == 500_000)
            .map(|p| p.point_count);
        assert_eq!(last, Some(3));
        Ok(())
    }

    #[test]
    fn pixel_features_concatenate_color_and_texture() -> Result<()> {
        let pts = vec![[0.05f32, 0.05, 0.3]; 4];
        let t = patches_from_range(
            &range_of(pts, 2),
            &Isometry::identity(),
            &Isometry::identity(),
        );
        let color = ColorImage::new(2, 2, (0..4).map(|k| [k as f32; 4]).collect())?;
        let texture = TextureImage::new(2, 2, (0..4).map(|k| [10.0 + k as f32; 9]).collect())?;
        let f = t.pixel_features(&t.patches[0], &color, &texture)?;
        assert_eq!(f.len(), 4);
        assert_eq!(f[3][0], 3.0);
        assert_eq!(f[3][4], 13.0);
        let small = ColorImage::new(1, 1, vec![[0.0; 4]])?;
        assert!(t.pixel_features(&t.patches[0], &small, &texture).is_err());
        Ok(())
    }
}
