//! What one stereo frame saw of one 20 cm terrain patch (thesis 3.1.2,
//! 5.1.2.4.2): the shared currency between `terra_vision` (which computes
//! it), `terra_map` (which stores it for remote training) and
//! `terra_learn`'s visual classifiers (which read it).
//!
//! A pixel's full feature vector is the 17-element concatenation of 3.2.2.2:
//! 4 color + 9 texture features of the pixel and the 4 geometry features of
//! the patch it falls on ([`PatchAppearance::feature_rows`]).

use serde::{Deserialize, Serialize};

use crate::Timestamp;
use crate::grid::PatchIndex;

/// Color features per pixel: `[sin(hue), cos(hue), saturation, value]` (3.1.2.1.1).
pub const COLOR_DIM: usize = 4;
/// Texture features per pixel: eqs. 3-1 to 3-21.
pub const TEXTURE_DIM: usize = 9;
/// Geometry features per patch: `[slope rad, plane residual m², height variance m², height range m]`.
pub const GEOMETRY_DIM: usize = 4;
/// Color + texture per pixel, in that order.
pub const PIXEL_DIM: usize = COLOR_DIM + TEXTURE_DIM;
/// The concatenated feature of 3.2.2.2: color, texture, then the patch's geometry.
pub const FULL_DIM: usize = PIXEL_DIM + GEOMETRY_DIM;

/// Column ranges of the three sensing modes inside a [`FULL_DIM`] row.
pub mod columns {
    use std::ops::Range;
    /// Color columns.
    pub const COLOR: Range<usize> = 0..super::COLOR_DIM;
    /// Texture columns.
    pub const TEXTURE: Range<usize> = super::COLOR_DIM..super::PIXEL_DIM;
    /// Geometry columns.
    pub const GEOMETRY: Range<usize> = super::PIXEL_DIM..super::FULL_DIM;
}

/// The appearance of one patch in one stereo frame.
///
/// **Invariant** (kept by the producer, checked by [`PatchAppearance::is_valid`]):
/// every number is finite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchAppearance {
    /// The 20 cm inertial patch (under the pose estimate at `time`).
    pub patch: PatchIndex,
    /// Time of the stereo frame.
    pub time: Timestamp,
    /// Color + texture features of the patch's pixels (`[4 color, 9 texture]`).
    pub pixels: Vec<[f32; PIXEL_DIM]>,
    /// Geometry features of the patch's points; `None` with fewer than 3 points
    /// (Table E-2).
    pub geometry: Option<[f64; GEOMETRY_DIM]>,
    /// Mean distance of the patch's points from the camera, m.
    pub mean_range_m: f64,
}

impl PatchAppearance {
    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.pixels.len()
    }

    /// Whether every stored number is finite.
    pub fn is_valid(&self) -> bool {
        self.mean_range_m.is_finite()
            && self
                .geometry
                .is_none_or(|g| g.iter().all(|v| v.is_finite()))
            && self.pixels.iter().all(|p| p.iter().all(|v| v.is_finite()))
    }

    /// The 17-element rows (color, texture, patch geometry) of every pixel,
    /// or `None` when the patch has no geometry.
    pub fn feature_rows(&self) -> Option<impl Iterator<Item = [f64; FULL_DIM]> + '_> {
        let g = self.geometry?;
        Some(self.pixels.iter().map(move |p| {
            let mut row = [0.0; FULL_DIM];
            for (dst, src) in row.iter_mut().zip(p.iter()) {
                *dst = f64::from(*src);
            }
            row[PIXEL_DIM..].copy_from_slice(&g);
            row
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_concatenate_pixel_and_patch_features() {
        let mut a = PatchAppearance {
            patch: PatchIndex {
                forward: 3,
                right: -1,
            },
            time: Timestamp::from_secs_f64(1.0),
            pixels: vec![[0.5; PIXEL_DIM], [0.25; PIXEL_DIM]],
            geometry: Some([0.1, 0.2, 0.3, 0.4]),
            mean_range_m: 2.0,
        };
        let rows: Vec<_> = a.feature_rows().into_iter().flatten().collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1][0], 0.25);
        assert_eq!(rows[1][columns::GEOMETRY.start], 0.1);
        assert_eq!(rows[0][FULL_DIM - 1], 0.4);
        assert!(a.is_valid());
        a.pixels[1][3] = f32::NAN;
        assert!(!a.is_valid());
        a.geometry = None;
        assert!(a.feature_rows().is_none());
    }
}
