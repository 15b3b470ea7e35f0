//! Color features (thesis 3.1.2.1.1): `[sin(hue), cos(hue), saturation, value]`.
//!
//! HSV is the hexcone model of MATLAB's `rgb2hsv`, which the thesis used:
//! value = max(r, g, b), saturation = (max - min) / max (0 when max = 0),
//! hue in radians, 0 at red, 2π/3 at green, 4π/3 at blue. Hue is undefined
//! for achromatic pixels (max = min); like `rgb2hsv` we set it to 0, so a
//! gray pixel has `[0, 1, 0, value]` (saturation 0 tells it apart from red).

use rayon::prelude::*;

use crate::image::{ColorImage, RgbImage};

/// Number of color features per pixel.
pub const COLOR_FEATURE_COUNT: usize = 4;

/// Rows per rayon task: big enough to amortize scheduling, small enough to balance 2+ cores.
const ROWS_PER_TASK: usize = 16;

/// Color features of one RGB pixel (channels in `[0, 1]`; values outside are clamped).
///
/// ```
/// # use terra_vision::color::color_from_rgb_pixel;
/// let [s, c, sat, val] = color_from_rgb_pixel([0.0, 0.5, 0.0]); // green: hue 2π/3
/// assert!((s - 0.866_025_4).abs() < 1e-6 && (c + 0.5).abs() < 1e-6);
/// assert_eq!((sat, val), (1.0, 0.5));
/// ```
pub fn color_from_rgb_pixel(rgb: [f32; 3]) -> [f32; COLOR_FEATURE_COUNT] {
    let [r, g, b] = rgb.map(|v| v.clamp(0.0, 1.0));
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let saturation = if max > 0.0 { delta / max } else { 0.0 };
    if delta <= 0.0 {
        return [0.0, 1.0, saturation, max];
    }
    // Hue in sixths of a turn, in [0, 6).
    let sextant = if max == r {
        let h = (g - b) / delta;
        if h < 0.0 { h + 6.0 } else { h }
    } else if max == g {
        (b - r) / delta + 2.0
    } else {
        (r - g) / delta + 4.0
    };
    let (sin, cos) = sin_cos_of_sextant(sextant);
    [sin, cos, saturation, max]
}

/// `(sin, cos)` of the hue angle `sextant * π/3`, `sextant` in `[0, 6]`.
///
/// Angle addition about the centre of the sextant, `(2k + 1) π/6`, with
/// Taylor series for the offset `|e| <= π/6` (truncation error below 1e-8,
/// well under f32 resolution); several times faster than `f32::sin_cos`,
/// which dominated the per-frame cost.
fn sin_cos_of_sextant(sextant: f32) -> (f32, f32) {
    // (sin, cos) of 30, 90, 150, 210, 270, 330 degrees.
    const HALF: f32 = 0.5;
    const ROOT3_2: f32 = 0.866_025_4;
    const CENTRES: [(f32, f32); 6] = [
        (HALF, ROOT3_2),
        (1.0, 0.0),
        (HALF, -ROOT3_2),
        (-HALF, -ROOT3_2),
        (-1.0, 0.0),
        (-HALF, ROOT3_2),
    ];
    let k = (sextant as usize).min(5);
    let e = (sextant - k as f32 - 0.5) * (std::f32::consts::PI / 3.0);
    let e2 = e * e;
    let sin_e = e * (1.0 - e2 / 6.0 * (1.0 - e2 / 20.0 * (1.0 - e2 / 42.0)));
    let cos_e = 1.0 - e2 / 2.0 * (1.0 - e2 / 12.0 * (1.0 - e2 / 30.0 * (1.0 - e2 / 56.0)));
    let (s0, c0) = CENTRES[k];
    (s0 * cos_e + c0 * sin_e, c0 * cos_e - s0 * sin_e)
}

/// Color features of every pixel (3.1.2.1.1), in parallel over rows.
///
/// ```
/// # use terra_vision::{Image, color::color_from_rgb};
/// let red = Image::<3>::new(1, 1, vec![[1.0, 0.0, 0.0]])?;
/// assert_eq!(color_from_rgb(&red).pixel(0, 0), [0.0, 1.0, 1.0, 1.0]);
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn color_from_rgb(rgb: &RgbImage) -> ColorImage {
    let width = rgb.width();
    let mut out = vec![[0.0f32; COLOR_FEATURE_COUNT]; rgb.data().len()];
    out.par_chunks_mut(width * ROWS_PER_TASK)
        .zip(rgb.data().par_chunks(width * ROWS_PER_TASK))
        .for_each(|(dst, src)| {
            for (d, s) in dst.iter_mut().zip(src) {
                *d = color_from_rgb_pixel(*s);
            }
        });
    // Invariant: `out` has one entry per input pixel, so the size check cannot fail.
    ColorImage::new(width, rgb.height(), out).expect("same size as the input image")
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;
    use std::f32::consts::PI;

    fn hue_of(f: [f32; 4]) -> f32 {
        f[0].atan2(f[1]).rem_euclid(2.0 * PI)
    }

    #[test]
    fn primaries_and_secondaries() {
        let cases = [
            ([1.0, 0.0, 0.0], 0.0),
            ([1.0, 1.0, 0.0], PI / 3.0),
            ([0.0, 1.0, 0.0], 2.0 * PI / 3.0),
            ([0.0, 1.0, 1.0], PI),
            ([0.0, 0.0, 1.0], 4.0 * PI / 3.0),
            ([1.0, 0.0, 1.0], 5.0 * PI / 3.0),
        ];
        for (rgb, hue) in cases {
            let f = color_from_rgb_pixel(rgb);
            assert_abs_diff_eq!(f[0], hue.sin(), epsilon = 1e-6);
            assert_abs_diff_eq!(f[1], hue.cos(), epsilon = 1e-6);
            assert_abs_diff_eq!(f[2], 1.0);
            assert_abs_diff_eq!(f[3], 1.0);
        }
    }

    #[test]
    fn gray_and_black() {
        assert_eq!(color_from_rgb_pixel([0.4, 0.4, 0.4]), [0.0, 1.0, 0.0, 0.4]);
        assert_eq!(color_from_rgb_pixel([0.0, 0.0, 0.0]), [0.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn out_of_range_is_clamped() {
        assert_eq!(
            color_from_rgb_pixel([2.0, -1.0, -1.0]),
            [0.0, 1.0, 1.0, 1.0]
        );
    }

    #[test]
    fn constant_image_gives_constant_features() -> crate::Result<()> {
        let img = RgbImage::new(37, 5, vec![[0.8, 0.6, 0.4]; 37 * 5])?;
        let out = color_from_rgb(&img);
        let expected = color_from_rgb_pixel([0.8, 0.6, 0.4]);
        // Tan: hue 30 degrees, saturation 0.5, value 0.8.
        assert_abs_diff_eq!(hue_of(expected), PI / 6.0, epsilon = 1e-6);
        assert_abs_diff_eq!(expected[2], 0.5, epsilon = 1e-6);
        assert!(out.data().iter().all(|p| *p == expected));
        Ok(())
    }

    #[test]
    fn fast_sin_cos_matches_std() {
        for i in 0..=6000 {
            let sextant = i as f32 / 1000.0;
            let (s, c) = sin_cos_of_sextant(sextant);
            let (s_ref, c_ref) = (f64::from(sextant) * std::f64::consts::PI / 3.0).sin_cos();
            assert!((f64::from(s) - s_ref).abs() < 3e-7, "{sextant}");
            assert!((f64::from(c) - c_ref).abs() < 3e-7, "{sextant}");
        }
    }

    proptest! {
        #[test]
        fn features_are_bounded_and_scale_free(r in 0.0f32..1.0, g in 0.0f32..1.0, b in 0.0f32..1.0, k in 0.1f32..1.0) {
            let f = color_from_rgb_pixel([r, g, b]);
            prop_assert!((f[0] * f[0] + f[1] * f[1] - 1.0).abs() < 1e-5);
            prop_assert!((0.0..=1.0).contains(&f[2]) && (0.0..=1.0).contains(&f[3]));
            // Hue and saturation ignore overall brightness (the reason for HSV, 3.1.2.1.1).
            let dim = color_from_rgb_pixel([r * k, g * k, b * k]);
            if f[2] > 1e-2 && f[3] > 1e-2 {
                prop_assert!((dim[0] - f[0]).abs() < 1e-3 && (dim[1] - f[1]).abs() < 1e-3);
                prop_assert!((dim[2] - f[2]).abs() < 1e-3);
            }
        }
    }
}
