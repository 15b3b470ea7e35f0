//! Patch geometry features (thesis 3.1.2.1.3, eqs. 3-22 to 3-27, Table E-2).
//!
//! Points are in the inertial `[forward, right, down]` frame, metres. The
//! features are `[slope, plane-fit residual, height variance, height range]`
//! = `[φ, σ⊥², σz², r_z]`.
//!
//! # Choices
//! * Covariance normalized by `1/n` as eq. 3-22 (Table E-2's MATLAB `cov`
//!   uses `1/(n-1)`; the features differ by the factor `n/(n-1)`).
//! * The rank of the covariance decides the branch of Table E-2. An
//!   eigenvalue counts as zero below [`RANK_TOLERANCE`] times the largest
//!   (MATLAB's `rank` uses about `7e-16`; we are looser so that points on an
//!   exact plane still read as a plane after rounding).
//! * Table E-2 leaves two cases undefined (its code divides 0 by 0); we
//!   define them: all points coincident → slope 0 (the up vector is in the
//!   null space), a vertical line → slope π/2 (every plane containing it is
//!   vertical). Fewer than [`MIN_POINTS_FOR_GEOMETRY`] points is an error.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Result, VisionError};

/// Fewest points for which geometry features are computed.
pub const MIN_POINTS_FOR_GEOMETRY: usize = 3;
/// Number of geometry features per patch.
pub const GEOMETRY_FEATURE_COUNT: usize = 4;
/// Eigenvalues of the covariance below this fraction of the largest count as zero.
pub const RANK_TOLERANCE: f64 = 1e-10;
/// Below this norm the projected normal of a line is taken as zero (vertical line).
const MIN_NORMAL_NORM: f64 = 1e-9;

/// How the points are spread, i.e. which branch of Table E-2 was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PointSpread {
    /// Covariance of rank 3: a real least-squares plane fit.
    Volume,
    /// Rank 2: the points lie on a plane; residual 0.
    Plane,
    /// Rank 1: the points lie on a line; the normal is the vertical projected
    /// perpendicular to the line, residual 0.
    Line,
    /// Rank 0: all points coincide; slope 0, all features 0.
    Point,
}

/// Geometry features of one patch (eqs. 3-24 to 3-27).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryFeatures {
    /// Angle between the least-squares plane and the horizontal, radians, in `[0, π/2]` (eq. 3-24).
    pub slope_rad: f64,
    /// Mean squared distance from that plane along its normal, m² (eq. 3-25).
    pub plane_residual_m2: f64,
    /// Variance of the heights, m² (eq. 3-26).
    pub height_variance_m2: f64,
    /// Highest minus lowest point, m (eq. 3-27).
    pub height_range_m: f64,
    /// Which branch of Table E-2 produced the features.
    pub spread: PointSpread,
    /// Number of points used.
    pub point_count: usize,
}

impl GeometryFeatures {
    /// The feature vector `[φ, σ⊥², σz², r_z]` (rad, m², m², m).
    pub fn to_array(&self) -> [f64; GEOMETRY_FEATURE_COUNT] {
        [
            self.slope_rad,
            self.plane_residual_m2,
            self.height_variance_m2,
            self.height_range_m,
        ]
    }
}

/// Geometry features of the points of one patch (eqs. 3-22 to 3-27, Table E-2).
///
/// ```
/// # use terra_vision::geometry::{geometry_from_points, PointSpread};
/// // Four points on a plane rising 1 m per 1 m forward (z is down): slope 45 degrees.
/// let points = [[0.0, 0.0, 0.0], [0.1, 0.0, -0.1], [0.0, 0.1, 0.0], [0.1, 0.1, -0.1]];
/// let g = geometry_from_points(&points)?;
/// assert!((g.slope_rad - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
/// assert_eq!(g.spread, PointSpread::Plane);
/// assert_eq!(g.plane_residual_m2, 0.0);
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
///
/// # Errors
/// [`VisionError::TooFewPoints`] below [`MIN_POINTS_FOR_GEOMETRY`] points,
/// [`VisionError::NonFinitePoint`] if a coordinate is NaN or infinite.
pub fn geometry_from_points(points_in_world_m: &[[f64; 3]]) -> Result<GeometryFeatures> {
    geometry_from_iter(points_in_world_m.iter().copied())
}

/// As [`geometry_from_points`], over any re-iterable sequence of points (no copy).
///
/// # Errors
/// As [`geometry_from_points`].
pub fn geometry_from_iter<I>(points_in_world_m: I) -> Result<GeometryFeatures>
where
    I: Iterator<Item = [f64; 3]> + Clone,
{
    let mut points = points_in_world_m.peekable();
    let Some(&origin) = points.peek() else {
        return Err(VisionError::TooFewPoints {
            count: 0,
            min: MIN_POINTS_FOR_GEOMETRY,
        });
    };
    // Accumulate about the first point: coordinates inside a patch are then
    // small, so the one-pass covariance loses no precision worth having.
    let mut n = 0usize;
    let mut sum = Vector3::<f64>::zeros();
    let mut sum_sq = Matrix3::<f64>::zeros();
    let mut z_min = f64::INFINITY;
    let mut z_max = f64::NEG_INFINITY;
    for (index, p) in points.enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(VisionError::NonFinitePoint { index });
        }
        let d = Vector3::new(p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]);
        sum += d;
        sum_sq += d * d.transpose();
        z_min = z_min.min(p[2]);
        z_max = z_max.max(p[2]);
        n += 1;
    }
    if n < MIN_POINTS_FOR_GEOMETRY {
        return Err(VisionError::TooFewPoints {
            count: n,
            min: MIN_POINTS_FOR_GEOMETRY,
        });
    }
    let inv_n = 1.0 / n as f64;
    let mean = sum * inv_n;
    let mut cov = sum_sq * inv_n - mean * mean.transpose();
    // Round-off can make the one-pass diagonal slightly negative; variances are >= 0.
    for k in 0..3 {
        cov[(k, k)] = cov[(k, k)].max(0.0);
    }
    Ok(features_from_covariance(&cov, z_max - z_min, n))
}

fn features_from_covariance(cov: &Matrix3<f64>, height_range_m: f64, n: usize) -> GeometryFeatures {
    let up = Vector3::new(0.0, 0.0, 1.0);
    let eigen = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let [small, middle, large] = order;
    let largest = eigen.eigenvalues[large].max(0.0);
    let tolerance = largest * RANK_TOLERANCE;
    let rank = if largest <= 0.0 {
        0
    } else {
        order
            .iter()
            .filter(|&&k| eigen.eigenvalues[k] > tolerance)
            .count()
    };
    let (normal, residual, spread) = match rank {
        3 => (
            eigen.eigenvectors.column(small).into_owned(),
            eigen.eigenvalues[small].max(0.0),
            PointSpread::Volume,
        ),
        2 => (
            eigen.eigenvectors.column(small).into_owned(),
            0.0,
            PointSpread::Plane,
        ),
        1 => {
            // Null space spanned by the two small eigenvectors; project up into it.
            let a = eigen.eigenvectors.column(small).into_owned();
            let b = eigen.eigenvectors.column(middle).into_owned();
            let projected = a * a.dot(&up) + b * b.dot(&up);
            (projected, 0.0, PointSpread::Line)
        }
        _ => (up, 0.0, PointSpread::Point),
    };
    let norm = normal.norm();
    let slope_rad = if norm < MIN_NORMAL_NORM {
        // A vertical line: every plane through it is vertical.
        std::f64::consts::FRAC_PI_2
    } else {
        (normal.dot(&up).abs() / norm).min(1.0).acos()
    };
    GeometryFeatures {
        slope_rad,
        plane_residual_m2: residual,
        height_variance_m2: cov[(2, 2)],
        height_range_m,
        spread,
        point_count: n,
    }
}

/// Columns of [`patch_geometry_table`]: the patch index, its point count,
/// whether it has geometry (1) or too few points (0, features 0), then the
/// four [`GeometryFeatures`].
pub const PATCH_TABLE_COLUMNS: [&str; 4 + GEOMETRY_FEATURE_COUNT] = [
    "forward_index",
    "right_index",
    "point_count",
    "has_geometry",
    "slope_rad",
    "residual_m2",
    "height_variance_m2",
    "height_range_m",
];

/// Geometry features of every 20 cm patch that world-frame points fall in
/// (`[forward, right, down]` m).
#[derive(Debug, Clone, PartialEq)]
pub struct PatchGeometryTable {
    /// One row per patch in patch-index order, columns
    /// [`PATCH_TABLE_COLUMNS`].
    pub rows: Vec<[f64; PATCH_TABLE_COLUMNS.len()]>,
    /// Patches with fewer than [`MIN_POINTS_FOR_GEOMETRY`] points (or
    /// degenerate ones): their features are 0.
    pub without_geometry: usize,
    /// Points left out for a NaN or infinite coordinate.
    pub dropped_non_finite: usize,
}

/// Group `points_in_world_m` by 20 cm patch and compute each patch's
/// geometry features (`terralearn features geometry --per-patch` and the
/// Python binding's `geometry_features(per_patch=True)`).
///
/// ```
/// use terra_vision::geometry::patch_geometry_table;
/// let pts = [[0.05, 0.05, 0.0], [0.15, 0.05, 0.0], [0.05, 0.15, 0.0], [0.5, 0.5, f64::NAN]];
/// let t = patch_geometry_table(&pts);
/// assert_eq!(t.rows.len(), 1);
/// assert_eq!((t.rows[0][2], t.rows[0][3]), (3.0, 1.0));
/// assert_eq!(t.dropped_non_finite, 1);
/// ```
pub fn patch_geometry_table(points_in_world_m: &[[f64; 3]]) -> PatchGeometryTable {
    use terra_core::grid::PatchIndex;
    let mut by_patch: std::collections::BTreeMap<PatchIndex, Vec<[f64; 3]>> =
        std::collections::BTreeMap::new();
    let mut dropped_non_finite = 0;
    for &p in points_in_world_m {
        if p.iter().all(|v| v.is_finite()) {
            by_patch
                .entry(PatchIndex::from_position_m(p[0], p[1]))
                .or_default()
                .push(p);
        } else {
            dropped_non_finite += 1;
        }
    }
    let mut rows = vec![[0.0; PATCH_TABLE_COLUMNS.len()]; by_patch.len()];
    let mut without_geometry = 0;
    for (row, (index, pts)) in rows.iter_mut().zip(&by_patch) {
        row[0] = f64::from(index.forward);
        row[1] = f64::from(index.right);
        row[2] = pts.len() as f64;
        match geometry_from_points(pts) {
            Ok(g) => {
                row[3] = 1.0;
                row[4..].copy_from_slice(&g.to_array());
            }
            Err(_) => without_geometry += 1,
        }
    }
    PatchGeometryTable {
        rows,
        without_geometry,
        dropped_non_finite,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    fn grid_plane(slope_x: f64, slope_y: f64, offset: [f64; 3]) -> Vec<[f64; 3]> {
        let mut pts = Vec::new();
        for i in 0..5 {
            for j in 0..4 {
                let x = i as f64 * 0.05;
                let y = j as f64 * 0.05;
                pts.push([
                    offset[0] + x,
                    offset[1] + y,
                    offset[2] + slope_x * x + slope_y * y,
                ]);
            }
        }
        pts
    }

    #[test]
    fn horizontal_plane() -> Result<()> {
        let g = geometry_from_points(&grid_plane(0.0, 0.0, [10.0, -3.0, 0.2]))?;
        assert_eq!(g.spread, PointSpread::Plane);
        assert_abs_diff_eq!(g.slope_rad, 0.0, epsilon = 1e-9);
        assert_eq!(g.plane_residual_m2, 0.0);
        assert_abs_diff_eq!(g.height_variance_m2, 0.0, epsilon = 1e-15);
        assert_eq!(g.height_range_m, 0.0);
        Ok(())
    }

    #[test]
    fn tilted_planes() -> Result<()> {
        for (sx, sy) in [(0.3f64, 0.0f64), (0.0, -1.0), (0.5, 0.5), (2.0, -0.1)] {
            let g = geometry_from_points(&grid_plane(sx, sy, [100.0, 50.0, -1.0]))?;
            let expected = (sx * sx + sy * sy).sqrt().atan();
            assert_abs_diff_eq!(g.slope_rad, expected, epsilon = 1e-7);
            assert_eq!(g.spread, PointSpread::Plane);
            assert_eq!(g.plane_residual_m2, 0.0);
            let range = (sx * 0.2).abs() + (sy * 0.15).abs();
            let signs = sx.signum() == sy.signum() || sx == 0.0 || sy == 0.0;
            if signs {
                assert_abs_diff_eq!(g.height_range_m, range, epsilon = 1e-9);
            }
        }
        Ok(())
    }

    #[test]
    fn rough_patch_has_residual_and_height_stats() -> Result<()> {
        // Horizontal plane with heights alternating ±1 cm: residual = variance = 1e-4 m².
        let mut pts = grid_plane(0.0, 0.0, [0.0; 3]);
        for (k, p) in pts.iter_mut().enumerate() {
            p[2] = if k % 2 == 0 { 0.01 } else { -0.01 };
        }
        let g = geometry_from_points(&pts)?;
        assert_eq!(g.spread, PointSpread::Volume);
        assert_abs_diff_eq!(g.height_variance_m2, 1e-4, epsilon = 1e-12);
        assert_abs_diff_eq!(g.height_range_m, 0.02, epsilon = 1e-12);
        assert!(g.plane_residual_m2 <= g.height_variance_m2 + 1e-15);
        assert!(g.plane_residual_m2 > 0.0);
        Ok(())
    }

    #[test]
    fn lines_are_degenerate_but_defined() -> Result<()> {
        // Horizontal line: the vertical is perpendicular to it, slope 0.
        let flat: Vec<_> = (0..6).map(|k| [k as f64 * 0.03, 0.0, 0.1]).collect();
        let g = geometry_from_points(&flat)?;
        assert_eq!(g.spread, PointSpread::Line);
        assert_abs_diff_eq!(g.slope_rad, 0.0, epsilon = 1e-9);
        // Line rising at 45 degrees: the closest-to-vertical normal is tilted 45 degrees.
        let rising: Vec<_> = (0..6)
            .map(|k| [k as f64 * 0.03, 0.0, -(k as f64) * 0.03])
            .collect();
        let g = geometry_from_points(&rising)?;
        assert_eq!(g.spread, PointSpread::Line);
        assert_abs_diff_eq!(g.slope_rad, FRAC_PI_4, epsilon = 1e-9);
        assert_eq!(g.plane_residual_m2, 0.0);
        // Vertical line: undefined in Table E-2, defined here as a vertical plane.
        let vertical: Vec<_> = (0..4).map(|k| [1.0, 2.0, k as f64 * 0.05]).collect();
        let g = geometry_from_points(&vertical)?;
        assert_eq!(g.spread, PointSpread::Line);
        assert_eq!(g.slope_rad, FRAC_PI_2);
        assert_abs_diff_eq!(g.height_range_m, 0.15, epsilon = 1e-12);
        Ok(())
    }

    #[test]
    fn coincident_points() -> Result<()> {
        let g = geometry_from_points(&[[1.0, 2.0, 3.0]; 5])?;
        assert_eq!(g.spread, PointSpread::Point);
        assert_eq!(g.to_array(), [0.0; 4]);
        Ok(())
    }

    #[test]
    fn too_few_and_non_finite_points() {
        assert_eq!(
            geometry_from_points(&[]),
            Err(VisionError::TooFewPoints { count: 0, min: 3 })
        );
        assert_eq!(
            geometry_from_points(&[[0.0; 3], [1.0, 0.0, 0.0]]),
            Err(VisionError::TooFewPoints { count: 2, min: 3 })
        );
        assert_eq!(
            geometry_from_points(&[[0.0; 3], [f64::NAN, 0.0, 0.0], [1.0; 3]]),
            Err(VisionError::NonFinitePoint { index: 1 })
        );
    }

    #[test]
    fn three_points_span_a_plane() -> Result<()> {
        let g = geometry_from_points(&[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, -0.1]])?;
        assert_eq!(g.spread, PointSpread::Plane);
        assert_abs_diff_eq!(g.slope_rad, FRAC_PI_4, epsilon = 1e-9);
        Ok(())
    }

    proptest! {
        #[test]
        fn features_finite_bounded_and_translation_invariant(
            pts in prop::collection::vec((-0.1f64..0.1, -0.1f64..0.1, -0.05f64..0.05), 3..40),
            shift in (-1e3f64..1e3, -1e3f64..1e3, -10.0f64..10.0),
        ) {
            let a: Vec<[f64; 3]> = pts.iter().map(|&(x, y, z)| [x, y, z]).collect();
            let b: Vec<[f64; 3]> = a.iter().map(|p| [p[0] + shift.0, p[1] + shift.1, p[2] + shift.2]).collect();
            let fa = geometry_from_points(&a).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let fb = geometry_from_points(&b).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(fa.to_array().iter().all(|v| v.is_finite() && *v >= 0.0));
            prop_assert!(fa.slope_rad <= FRAC_PI_2 + 1e-12);
            prop_assert!(fa.plane_residual_m2 <= fa.height_variance_m2 + 1e-12);
            prop_assert!((fa.height_variance_m2 - fb.height_variance_m2).abs() < 1e-9);
            prop_assert!((fa.height_range_m - fb.height_range_m).abs() < 1e-9);
            if fa.spread == PointSpread::Volume && fb.spread == PointSpread::Volume {
                prop_assert!((fa.plane_residual_m2 - fb.plane_residual_m2).abs() < 1e-8);
            }
        }
    }
}
