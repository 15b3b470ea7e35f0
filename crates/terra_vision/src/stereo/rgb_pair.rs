//! Range from an 8-bit RGB pair, as a rig's computer (or a reader of a
//! logged pair) gets it: both images to gray, match, disparity to points.

use super::{GrayImage, StereoCalibration, StereoMatcher, StereoParams, points_from_disparity};
use crate::error::Result;

/// Camera-frame range (x right, y down, z forward, m; NaN = none) of a
/// rectified `width` x `height` RGB pair (row-major, 3 bytes per pixel),
/// matched with `matcher` (its buffers are reused), points beyond
/// `max_range_m` along the ray dropped (`f64::INFINITY` keeps all).
///
/// # Errors
/// The images' sizes ([`GrayImage::from_rgb8`]), the matcher's
/// ([`StereoMatcher::match_pair`]) and the calibration's
/// ([`StereoCalibration::validate`]).
///
/// ```
/// use terra_vision::stereo::{StereoCalibration, StereoMatcher, StereoParams, range_from_rgb_pair};
/// // A constant pair has no texture to match: no range anywhere.
/// let (w, h) = (64, 8);
/// let pair = vec![90u8; w * h * 3];
/// let k = StereoCalibration { fx_px: 50.0, fy_px: 50.0, cx_px: 31.5, cy_px: 3.5, baseline_m: 0.2 };
/// let mut matcher = StereoMatcher::new(StereoParams::with_max_disparity(16))?;
/// let range = range_from_rgb_pair(&mut matcher, &pair, &pair, w, h, &k, 8.0)?;
/// assert_eq!(range.len(), w * h);
/// assert!(range.iter().all(|p| p[2].is_nan()));
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn range_from_rgb_pair(
    matcher: &mut StereoMatcher,
    left_rgb: &[u8],
    right_rgb: &[u8],
    width: usize,
    height: usize,
    calibration: &StereoCalibration,
    max_range_m: f64,
) -> Result<Vec<[f32; 3]>> {
    calibration.validate()?;
    let left = GrayImage::from_rgb8(width, height, left_rgb)?;
    let right = GrayImage::from_rgb8(width, height, right_rgb)?;
    let disparity = matcher.match_pair(&left, &right)?;
    let range = points_from_disparity(&disparity, calibration)?;
    let max_r2 = max_range_m * max_range_m;
    Ok(range
        .points_in_camera_m()
        .iter()
        .map(|p| {
            let r2: f64 = p.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
            if r2 <= max_r2 { *p } else { [f32::NAN; 3] }
        })
        .collect())
}

/// [`StereoParams::default`] for images `width_px` wide: the default
/// disparity range, narrowed to the largest multiple of 16 below the width
/// when it is not (for a logged pair whose rig left no matcher settings).
pub fn default_params_for_width(width_px: usize) -> StereoParams {
    let mut params = StereoParams::default();
    if params.max_disparity >= width_px && width_px > 16 {
        params.max_disparity = (width_px - 1) / 16 * 16;
    }
    params
}
