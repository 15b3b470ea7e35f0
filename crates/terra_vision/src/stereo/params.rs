//! [`StereoParams`]: the matcher's settings, validated.

use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError};

/// Census window of the matching cost (bits = window pixels − 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CensusWindow {
    /// 5 columns × 5 rows: 24 bits, costs 0–24.
    #[serde(rename = "5x5")]
    W5x5,
    /// 9 columns × 7 rows: 62 bits, costs 0–62 (Hirschmüller's and most
    /// census-SGM implementations' choice).
    #[serde(rename = "9x7")]
    W9x7,
}

impl CensusWindow {
    /// Half width and half height of the window, pixels.
    pub fn radii(self) -> (usize, usize) {
        match self {
            CensusWindow::W5x5 => (2, 2),
            CensusWindow::W9x7 => (4, 3),
        }
    }

    /// Bits per census signature, the largest matching cost.
    pub fn bits(self) -> u16 {
        let (rx, ry) = self.radii();
        ((2 * rx + 1) * (2 * ry + 1) - 1) as u16
    }
}

/// How many aggregation paths (Hirschmüller 2008, sec. 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathCount {
    /// Left→right, right→left, top→bottom, bottom→top.
    Four,
    /// The four above and the four diagonals.
    Eight,
}

/// Settings of [`crate::stereo::match_pair`]. Costs and penalties are in
/// census bits (a cost is the Hamming distance of two census signatures).
///
/// The defaults suit the rover's 640x480 pair (terra_sim's `[cameras]`:
/// 60° horizontal field of view, so `fx = 554.3 px`; 19 cm baseline; 0.9 m
/// mast pitched 21° down). The nearest flat ground in view (bottom image
/// row, 44.4° below the horizon, 0.85 m ahead of the rover) lies 1.18 m
/// deep along the optical axis, a disparity of `554.3 · 0.19 / 1.18 =
/// 89 px`, so [`Self::max_disparity`] is 96 (the next multiple of 16;
/// [`max_disparity_for_depth`] does this sum). With 64 the matcher sees
/// depths from 1.65 m on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StereoParams {
    /// Disparities searched: `0..max_disparity` px. A multiple of 16 and
    /// less than the image width.
    pub max_disparity: usize,
    /// Census window of the matching cost.
    pub census: CensusWindow,
    /// Aggregation paths.
    pub paths: PathCount,
    /// Penalty for a ±1 px disparity change between neighbours along a path.
    pub p1: u16,
    /// Penalty for a larger disparity change (before edge adaptation);
    /// `p1 < p2 <= 4000`.
    pub p2: u16,
    /// Edge adaptation of `p2` (Hirschmüller 2008, eq. 13, softened): along
    /// a path step whose left-image intensity changes by `|ΔI|` gray levels,
    /// the large-jump penalty is `max(p1 + 1, p2 · g / (g + |ΔI|))` with
    /// `g = p2_edge_gray`, so depth may jump more cheaply at image edges.
    /// 0 turns adaptation off (`p2` everywhere).
    pub p2_edge_gray: f32,
    /// Uniqueness margin, percent: a pixel is kept only when every
    /// disparity more than 1 px from the best costs more than
    /// `best · 100 / (100 − uniqueness_percent)`; ties always fail, so
    /// textureless pixels come out invalid even at 0. At most 99.
    pub uniqueness_percent: u8,
    /// Left–right check: the right image's winner-take-all disparity (the
    /// same aggregated costs searched along the diagonal) must agree with
    /// the left's within this many pixels. `None` skips the check.
    pub lr_max_diff_px: Option<u16>,
    /// Speckle removal: 4-connected regions of valid pixels whose
    /// neighbours differ by at most [`Self::speckle_range_px`] and that are
    /// smaller than this many pixels become invalid. 0 turns it off.
    pub speckle_window_px: usize,
    /// Largest disparity step inside one speckle region, px (> 0).
    pub speckle_range_px: f32,
    /// Refine the winning disparity by a parabola through its cost and its
    /// neighbours'.
    pub subpixel: bool,
}

impl Default for StereoParams {
    fn default() -> Self {
        StereoParams {
            max_disparity: 96,
            census: CensusWindow::W9x7,
            paths: PathCount::Eight,
            p1: 10,
            p2: 120,
            p2_edge_gray: 0.0,
            uniqueness_percent: 10,
            lr_max_diff_px: Some(1),
            speckle_window_px: 100,
            speckle_range_px: 2.0,
            subpixel: true,
        }
    }
}

impl StereoParams {
    /// The defaults with another disparity range.
    pub fn with_max_disparity(max_disparity: usize) -> Self {
        StereoParams {
            max_disparity,
            ..StereoParams::default()
        }
    }

    /// Check every field.
    ///
    /// # Errors
    /// [`VisionError::InvalidOption`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, value: String, expected: &'static str| {
            Err(VisionError::InvalidOption {
                name,
                value,
                expected,
            })
        };
        if self.max_disparity == 0 || !self.max_disparity.is_multiple_of(16) {
            return bad(
                "max_disparity",
                self.max_disparity.to_string(),
                "a positive multiple of 16",
            );
        }
        if self.max_disparity > 1024 {
            return bad(
                "max_disparity",
                self.max_disparity.to_string(),
                "at most 1024",
            );
        }
        if self.p1 == 0 {
            return bad("p1", self.p1.to_string(), "at least 1");
        }
        if self.p2 <= self.p1 || self.p2 > MAX_P2 {
            return bad(
                "p2",
                self.p2.to_string(),
                "greater than p1 and at most 4000",
            );
        }
        if !(self.p2_edge_gray.is_finite() && self.p2_edge_gray >= 0.0) {
            return bad(
                "p2_edge_gray",
                self.p2_edge_gray.to_string(),
                "a finite number of gray levels >= 0 (0 = no adaptation)",
            );
        }
        if self.uniqueness_percent > 99 {
            return bad(
                "uniqueness_percent",
                self.uniqueness_percent.to_string(),
                "0 to 99",
            );
        }
        if !(self.speckle_range_px.is_finite() && self.speckle_range_px > 0.0) {
            return bad(
                "speckle_range_px",
                self.speckle_range_px.to_string(),
                "a finite disparity step > 0 px",
            );
        }
        Ok(())
    }
}

/// Largest allowed [`StereoParams::p2`]: eight paths of cost ≤ 62 + p2
/// still fit a `u16` sum.
pub(crate) const MAX_P2: u16 = 4000;

/// The smallest multiple of 16 that covers the disparity of a point
/// `min_depth_m` deep (along the optical axis) seen by a pair of focal
/// length `fx_px` and baseline `baseline_m`: `ceil16(fx · b / z)`.
///
/// # Errors
/// [`VisionError::InvalidOption`] when an argument is not finite and
/// positive or the disparity exceeds 1024 px.
///
/// ```
/// use terra_vision::stereo::max_disparity_for_depth;
/// // The rover: fx = 554.3 px, 19 cm baseline, nearest ground 1.18 m deep.
/// assert_eq!(max_disparity_for_depth(554.3, 0.19, 1.18)?, 96);
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn max_disparity_for_depth(fx_px: f64, baseline_m: f64, min_depth_m: f64) -> Result<usize> {
    for (name, v) in [
        ("fx_px", fx_px),
        ("baseline_m", baseline_m),
        ("min_depth_m", min_depth_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(VisionError::InvalidOption {
                name,
                value: v.to_string(),
                expected: "finite and > 0",
            });
        }
    }
    let d = (fx_px * baseline_m / min_depth_m).ceil();
    if d.is_nan() || d > 1024.0 {
        return Err(VisionError::InvalidOption {
            name: "min_depth_m",
            value: min_depth_m.to_string(),
            expected: "deep enough for a disparity of at most 1024 px",
        });
    }
    let d = (d as usize).max(1);
    Ok(d.div_ceil(16) * 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate() {
        assert!(StereoParams::default().validate().is_ok());
        assert_eq!(CensusWindow::W9x7.bits(), 62);
        assert_eq!(CensusWindow::W5x5.bits(), 24);
    }

    #[test]
    fn bad_fields_are_named() {
        let cases: Vec<(StereoParams, &str)> = vec![
            (StereoParams::with_max_disparity(0), "max_disparity"),
            (StereoParams::with_max_disparity(40), "max_disparity"),
            (
                StereoParams {
                    p1: 0,
                    ..StereoParams::default()
                },
                "p1",
            ),
            (
                StereoParams {
                    p2: 10,
                    ..StereoParams::default()
                },
                "p2",
            ),
            (
                StereoParams {
                    p2_edge_gray: f32::NAN,
                    ..StereoParams::default()
                },
                "p2_edge_gray",
            ),
            (
                StereoParams {
                    uniqueness_percent: 100,
                    ..StereoParams::default()
                },
                "uniqueness_percent",
            ),
            (
                StereoParams {
                    speckle_range_px: 0.0,
                    ..StereoParams::default()
                },
                "speckle_range_px",
            ),
        ];
        for (p, field) in cases {
            match p.validate() {
                Err(VisionError::InvalidOption { name, .. }) => assert_eq!(name, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }

    #[test]
    fn rover_max_disparity() {
        // terra_sim's defaults: 60° hfov, 21° pitch, 0.9 m mast.
        let fx = 320.0 / 30f64.to_radians().tan();
        let below_axis = ((479.0 - 239.5) / fx).atan();
        let depression = 21f64.to_radians() + below_axis;
        let range = 0.9 / depression.sin();
        let depth = range * below_axis.cos();
        assert!((depth - 1.18).abs() < 0.01, "{depth}");
        assert_eq!(max_disparity_for_depth(fx, 0.19, depth), Ok(96));
        assert_eq!(StereoParams::default().max_disparity, 96);
        assert!(max_disparity_for_depth(fx, 0.0, depth).is_err());
        assert!(max_disparity_for_depth(fx, 0.19, 1e-9).is_err());
    }
}
