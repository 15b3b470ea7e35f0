//! Stereo matching: a rectified grayscale pair → disparity → range.
//!
//! A semi-global matcher after Hirschmüller, "Stereo processing by
//! semiglobal matching and mutual information" (IEEE TPAMI 30(2), 2008),
//! with a census matching cost:
//!
//! 1. **Cost** (`cost`): census signatures over a 9x7 (or 5x5) window of
//!    each image; the cost of disparity `d` at pixel `(x, y)` of the left
//!    image is the Hamming distance (popcount of the XOR) between the left
//!    signature at `x` and the right one at `x − d`, a `u8` volume
//!    `height × width × max_disparity` (disparity fastest). Disparities that
//!    would leave the right image are never chosen.
//! 2. **Aggregation** (`aggregate`): path costs along 8 (or 4) directions
//!    with penalties `P1` (±1 px) and `P2` (larger jumps, optionally lowered
//!    across intensity edges), summed into `S(p, d)` (`u16`). Two sweeps (the
//!    four paths from above and the left, the four from below and the
//!    right) run in parallel.
//! 3. **Disparity** (`post`): winner-take-all on `S` for the left image and,
//!    on the same `S` searched along the diagonal `S(x + d, d)`, for the right
//!    image; a pixel is kept when its best cost is unique by the
//!    uniqueness margin, and when the right image's disparity at its match
//!    agrees within [`StereoParams::lr_max_diff_px`] (occlusions and
//!    mismatches fail); then a parabola through the neighbouring costs
//!    gives the subpixel disparity, and connected regions smaller than
//!    [`StereoParams::speckle_window_px`] are removed.
//!
//! Invalid pixels are NaN. Constant or all-black pairs give no disparity
//! at all (every cost ties, so no match is unique). Memory: the cost volume
//! (1 byte per pixel and disparity) and two `u16` sums (4 bytes), 5 bytes
//! per pixel and disparity (98 MB for 640x480 with 64 disparities).
//!
//! [`points_from_disparity`] turns a disparity image into camera-frame
//! points (the [`crate::camera`] convention: x right, y down, z forward;
//! NaN = none), the layout of terra_log's range `.npy`. [`eval`] scores a
//! disparity image against ground truth (bad-1, bad-2, mean absolute
//! error, density).
//!
//! ```
//! use terra_vision::stereo::{GrayImage, StereoParams, match_pair};
//! // A random-texture pair, the right image shifted by 5 px.
//! let (w, h) = (80, 40);
//! let texture = |x: usize, y: usize| ((x * 7919 + y * 104_729) % 251) as u8;
//! let left = GrayImage::new(w, h, (0..w * h).map(|k| texture(k % w + 5, k / w)).collect())?;
//! let right = GrayImage::new(w, h, (0..w * h).map(|k| texture(k % w + 10, k / w)).collect())?;
//! let disparity = match_pair(&left, &right, &StereoParams::with_max_disparity(16))?;
//! // In texture with a right pixel to match (x >= 5), nearly every pixel is 5 px.
//! let row = &disparity.values()[20 * w + 10..20 * w + 70];
//! assert!(row.iter().all(|d| (d - 5.0).abs() < 0.5));
//! # Ok::<(), terra_vision::VisionError>(())
//! ```

/// `fn $name(args)` that runs `$inner(args)` built for the listed x86
/// features when the CPU has them all (checked at run time), and the
/// baseline build of `$inner` otherwise. `$inner` is `#[inline(always)]`,
/// so each build vectorizes it for its own instruction set; the results
/// are the same integers either way.
macro_rules! with_x86_features {
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $inner:ident, $($feature:tt),+) => {
        $(#[$meta])*
        fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                $(#[target_feature(enable = $feature)])+
                $(#[$meta])*
                fn fast($($arg: $ty),*) {
                    $inner($($arg),*)
                }
                if $(std::arch::is_x86_feature_detected!($feature))&&+ {
                    // SAFETY: the CPU has every feature `fast` is built for
                    // (checked just above), its only requirement; `fast`
                    // itself is safe code.
                    #[allow(unsafe_code)]
                    unsafe {
                        fast($($arg),*);
                    }
                    return;
                }
            }
            $inner($($arg),*)
        }
    };
}

mod aggregate;
mod cost;
pub mod eval;
mod params;
mod post;
mod rgb_pair;

pub use params::{CensusWindow, PathCount, StereoParams, max_disparity_for_depth};
pub use rgb_pair::{default_params_for_width, range_from_rgb_pair};

use crate::error::{Result, VisionError};
use crate::patches::RangeImage;

/// An 8-bit grayscale image, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayImage {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl GrayImage {
    /// A gray image from row-major pixels.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] or [`VisionError::SizeMismatch`].
    pub fn new(width: usize, height: usize, pixels: Vec<u8>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        if width.checked_mul(height) != Some(pixels.len()) {
            return Err(VisionError::SizeMismatch {
                width,
                height,
                expected: width.saturating_mul(height),
                actual: pixels.len(),
            });
        }
        Ok(GrayImage {
            width,
            height,
            pixels,
        })
    }

    /// Luma of interleaved 8-bit RGB (`rgb.len() == 3 · width · height`),
    /// `Y = 0.299 R + 0.587 G + 0.114 B` rounded (ITU-R BT.601, as OpenCV's
    /// `COLOR_RGB2GRAY`).
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] or [`VisionError::SizeMismatch`] (counted
    /// in samples).
    pub fn from_rgb8(width: usize, height: usize, rgb: &[u8]) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        let expected = width.saturating_mul(height).saturating_mul(3);
        if rgb.len() != expected {
            return Err(VisionError::SizeMismatch {
                width,
                height,
                expected,
                actual: rgb.len(),
            });
        }
        let pixels = rgb
            .chunks_exact(3)
            .map(|p| {
                // Fixed point, weights sum to 2^14.
                let y = 4899 * u32::from(p[0]) + 9617 * u32::from(p[1]) + 1868 * u32::from(p[2]);
                ((y + (1 << 13)) >> 14) as u8
            })
            .collect();
        GrayImage::new(width, height, pixels)
    }

    /// Width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row-major pixels.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }
}

/// Disparity of each left-image pixel, px (`x_left − x_right`); NaN where
/// the matcher found none.
#[derive(Debug, Clone, PartialEq)]
pub struct DisparityMap {
    width: usize,
    height: usize,
    values: Vec<f32>,
}

impl DisparityMap {
    /// A disparity image from row-major values.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] or [`VisionError::SizeMismatch`].
    pub fn new(width: usize, height: usize, values: Vec<f32>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        if width.checked_mul(height) != Some(values.len()) {
            return Err(VisionError::SizeMismatch {
                width,
                height,
                expected: width.saturating_mul(height),
                actual: values.len(),
            });
        }
        Ok(DisparityMap {
            width,
            height,
            values,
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

    /// Row-major disparities, px; NaN = none.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The disparities, row-major.
    pub fn into_values(self) -> Vec<f32> {
        self.values
    }

    /// Pixels with a disparity.
    pub fn valid_count(&self) -> usize {
        self.values.iter().filter(|d| d.is_finite()).count()
    }
}

/// Match a rectified pair (left image the reference) with the semi-global
/// matcher of the module docs. [`StereoMatcher`] does the same and keeps
/// its buffers for the next pair.
///
/// # Errors
/// [`VisionError::InvalidOption`] for bad `params` (see
/// [`StereoParams::validate`]) or a `max_disparity` not below the image
/// width; [`VisionError::FrameSizeMismatch`] when the images differ in size.
pub fn match_pair(
    left: &GrayImage,
    right: &GrayImage,
    params: &StereoParams,
) -> Result<DisparityMap> {
    StereoMatcher::new(params.clone())?.match_pair(left, right)
}

/// The matcher with its working memory (census signatures, the cost volume
/// and the two aggregated sums, 5 bytes per pixel and disparity), kept from
/// one pair to the next while the image size stays the same (a camera's
/// frames): no allocation or page faults after the first pair.
#[derive(Debug, Clone)]
pub struct StereoMatcher {
    params: StereoParams,
    census_left: Vec<u64>,
    census_right: Vec<u64>,
    volume: Vec<u8>,
    down: Vec<u16>,
    up: Vec<u16>,
}

/// `buffer` with exactly `len` elements, reallocated when the size changed.
fn sized<T: Copy>(buffer: &mut Vec<T>, len: usize, fill: T) -> &mut [T] {
    if buffer.len() != len {
        *buffer = Vec::new();
        *buffer = vec![fill; len];
    }
    buffer
}

impl StereoMatcher {
    /// A matcher with validated parameters.
    ///
    /// # Errors
    /// [`StereoParams::validate`]'s.
    pub fn new(params: StereoParams) -> Result<Self> {
        params.validate()?;
        Ok(StereoMatcher {
            params,
            census_left: Vec::new(),
            census_right: Vec::new(),
            volume: Vec::new(),
            down: Vec::new(),
            up: Vec::new(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &StereoParams {
        &self.params
    }

    /// Match a rectified pair (left image the reference).
    ///
    /// # Errors
    /// [`VisionError::InvalidOption`] for a `max_disparity` not below the
    /// image width; [`VisionError::FrameSizeMismatch`] when the images
    /// differ in size.
    pub fn match_pair(&mut self, left: &GrayImage, right: &GrayImage) -> Result<DisparityMap> {
        let params = &self.params;
        if (left.width, left.height) != (right.width, right.height) {
            return Err(VisionError::FrameSizeMismatch {
                what: "stereo pair (left vs right image)",
                width_a: left.width,
                height_a: left.height,
                width_b: right.width,
                height_b: right.height,
            });
        }
        let (w, h, dn) = (left.width, left.height, params.max_disparity);
        if dn >= w {
            return Err(VisionError::InvalidOption {
                name: "max_disparity",
                value: format!("{dn} (image width {w})"),
                expected: "less than the image width",
            });
        }
        let cells = w
            .checked_mul(h)
            .and_then(|n| n.checked_mul(dn))
            .ok_or_else(|| VisionError::InvalidOption {
                name: "max_disparity",
                value: format!("{dn} for a {w}x{h} image"),
                expected: "a cost volume that fits in memory",
            })?;
        let census_l = sized(&mut self.census_left, w * h, 0);
        cost::census_into(left, params.census, census_l);
        let census_r = sized(&mut self.census_right, w * h, 0);
        cost::census_into(right, params.census, census_r);
        let volume = sized(&mut self.volume, cells, 0);
        cost::cost_volume(&self.census_left, &self.census_right, w, dn, volume);

        let penalties = aggregate::Penalties::new(params.p1, params.p2, params.p2_edge_gray);
        let sweep = aggregate::Sweep {
            cost: &self.volume,
            gray: left.pixels(),
            width: w,
            height: h,
            max_disparity: dn,
            paths: params.paths,
            penalties: &penalties,
        };
        let down = sized(&mut self.down, cells, 0);
        let up = sized(&mut self.up, cells, 0);
        aggregate::aggregate(&sweep, down, up);

        let mut values = vec![f32::NAN; w * h];
        post::disparity_rows(&post::RowRule::new(w, params), down, up, &mut values);
        post::remove_speckles(
            &mut values,
            w,
            h,
            params.speckle_window_px,
            params.speckle_range_px,
        );
        DisparityMap::new(w, h, values)
    }
}

/// A rectified pair's calibration: the left camera's intrinsics (pixels)
/// and the baseline (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoCalibration {
    /// Focal length along columns, px.
    pub fx_px: f64,
    /// Focal length along rows, px.
    pub fy_px: f64,
    /// Principal point column, px (pixel-centre convention of [`crate::camera`]).
    pub cx_px: f64,
    /// Principal point row, px.
    pub cy_px: f64,
    /// Distance between the optical centres, m.
    pub baseline_m: f64,
}

impl StereoCalibration {
    /// Check every value.
    ///
    /// # Errors
    /// [`VisionError::InvalidOption`] naming the first value that is not
    /// finite (or, for focal lengths and baseline, not positive).
    pub fn validate(&self) -> Result<()> {
        for (name, v, positive) in [
            ("fx_px", self.fx_px, true),
            ("fy_px", self.fy_px, true),
            ("cx_px", self.cx_px, false),
            ("cy_px", self.cy_px, false),
            ("baseline_m", self.baseline_m, true),
        ] {
            if !v.is_finite() || (positive && v <= 0.0) {
                return Err(VisionError::InvalidOption {
                    name,
                    value: v.to_string(),
                    expected: if positive { "finite and > 0" } else { "finite" },
                });
            }
        }
        Ok(())
    }
}

/// Camera-frame points (x right, y down, z forward, metres) of a disparity
/// image: depth `z = fx · b / d`, `x = (u − cx) z / fx`, `y = (v − cy) z /
/// fy`. Pixels without a positive finite disparity are NaN.
///
/// # Errors
/// [`StereoCalibration::validate`]'s.
///
/// ```
/// use terra_vision::stereo::{DisparityMap, StereoCalibration, points_from_disparity};
/// let d = DisparityMap::new(2, 1, vec![10.0, f32::NAN])?;
/// let k = StereoCalibration { fx_px: 500.0, fy_px: 500.0, cx_px: 0.0, cy_px: 0.0, baseline_m: 0.2 };
/// let range = points_from_disparity(&d, &k)?;
/// assert_eq!(range.points_in_camera_m()[0], [0.0, 0.0, 10.0]);
/// assert!(range.points_in_camera_m()[1][2].is_nan());
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn points_from_disparity(
    disparity: &DisparityMap,
    calibration: &StereoCalibration,
) -> Result<RangeImage> {
    calibration.validate()?;
    let k = calibration;
    let w = disparity.width;
    let points = disparity
        .values
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            if !(d.is_finite() && d > 0.0) {
                return [f32::NAN; 3];
            }
            let z = k.fx_px * k.baseline_m / f64::from(d);
            let (u, v) = ((i % w) as f64, (i / w) as f64);
            [
                ((u - k.cx_px) * z / k.fx_px) as f32,
                ((v - k.cy_px) * z / k.fy_px) as f32,
                z as f32,
            ]
        })
        .collect();
    RangeImage::new(w, disparity.height, points)
}
