//! Wavelet texture features (thesis 3.1.2.1.2, eqs. 3-1 to 3-21).
//!
//! 1. Grayscale by eq. 3-1 (MATLAB `rgb2gray` weights).
//! 2. Three levels of the filter bank `l = [0.25, 0.5, 0.25]` (smoothing),
//!    `h = [-0.5, 0, 0.5]` (derivative), each downsampling by 2 (eqs. 3-2 to
//!    3-12): `A` = l rows, l cols (input of the next level); `H` = l along
//!    rows, h along columns (horizontal derivative); `V` = h along rows, l
//!    along columns (vertical derivative); `D` = h along both. Level-k
//!    coefficient `(i, j)` (0-based) reads input rows `2i..=2i+2` and columns
//!    `2j..=2j+2`, i.e. eqs. 3-2 to 3-12 shifted to 0-based indices; a level
//!    of `n` samples has `ceil(n / 2)` coefficients.
//! 3. Window means over 11 / 9 / 7 coefficients at levels 1 / 2 / 3
//!    (eqs. 3-13 to 3-21), centred on the coefficient of the pixel.
//!
//! # Choices (where the thesis is silent or self-contradictory)
//! * **Magnitudes.** The text says the *magnitudes* of the wavelet
//!   coefficients are averaged; eqs. 3-13 to 3-21 average signed values.
//!   Averaging signed derivatives of natural texture gives nearly zero, so we
//!   average `|coefficient|` (the text's reading).
//! * **Boundaries: reflect.** The thesis sets each level's border
//!   coefficients to 0 and treats coefficients outside the image as 0 in the
//!   window means, which makes texture fall off artificially near image
//!   edges. We instead reflect without repeating the edge sample
//!   (`-1 -> 1`, `n -> n - 2`, "reflect-101") both for filter taps and for
//!   window means, so a constant image has zero texture everywhere and a
//!   periodic texture keeps its value up to the border (except the last
//!   coefficient of a level, whose third tap is reflected).
//! * **Level to pixel mapping.** As eqs. 3-13 to 3-21 (`ceil(i / 2^k)` with
//!   1-based indices): full-resolution pixel `(r, c)` (0-based) takes level-k
//!   coefficient `(r >> k, c >> k)`; every pixel of a `2^k x 2^k` block gets
//!   the same level-k features.
//!
//! Output order per pixel: `[fh3, fd3, fv3, fh2, fd2, fv2, fh1, fd1, fv1]`.

use rayon::prelude::*;

use crate::image::{Image, RgbImage, TextureImage};

/// Number of texture features per pixel.
pub const TEXTURE_FEATURE_COUNT: usize = 9;
/// Window widths (in coefficients) of levels 1, 2, 3 (2-, 4-, 8-pixel scales).
pub const TEXTURE_WINDOWS: [usize; 3] = [11, 9, 7];
/// Grayscale weights of eq. 3-1 (MATLAB `rgb2gray`).
pub const GRAY_WEIGHTS: [f32; 3] = [0.2989, 0.587, 0.114];

/// Rows per rayon task when expanding features to full resolution.
const ROWS_PER_TASK: usize = 8;

/// Grayscale by eq. 3-1.
///
/// ```
/// # use terra_vision::{Image, texture::gray_from_rgb};
/// let g = gray_from_rgb(&Image::<3>::new(1, 1, vec![[1.0, 0.0, 0.0]])?);
/// assert_eq!(g.pixel(0, 0), [0.2989]);
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn gray_from_rgb(rgb: &RgbImage) -> Image<1> {
    let data = rgb
        .data()
        .par_iter()
        .map(|&[r, g, b]| [GRAY_WEIGHTS[0] * r + GRAY_WEIGHTS[1] * g + GRAY_WEIGHTS[2] * b])
        .collect();
    // Invariant: one gray pixel per input pixel.
    Image::new(rgb.width(), rgb.height(), data).expect("same size as the input image")
}

/// The 9 texture features of every pixel of an RGB image (eqs. 3-1 to 3-21).
///
/// ```
/// # use terra_vision::{Image, texture::texture_from_rgb};
/// // A horizontal intensity ramp: only horizontal derivatives, growing with scale.
/// let img = Image::<3>::from_fn(64, 64, |_, c| [c as f32 / 64.0; 3])?;
/// let f = texture_from_rgb(&img).pixel(32, 32);
/// assert!((f[6] - 1.0 / 64.0).abs() < 1e-4); // fh1: 1 gray level step per pixel
/// assert!(f[7].abs() < 1e-6 && f[8].abs() < 1e-6); // no diagonal or vertical texture
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn texture_from_rgb(rgb: &RgbImage) -> TextureImage {
    texture_from_gray(&gray_from_rgb(rgb))
}

/// The 9 texture features of every pixel of a grayscale image (eqs. 3-2 to 3-21).
pub fn texture_from_gray(gray: &Image<1>) -> TextureImage {
    let width = gray.width();
    let height = gray.height();
    let level0 = Plane {
        width,
        height,
        data: gray.data().iter().map(|p| p[0]).collect(),
    };
    // Level k: window means of |H|, |D|, |V|.
    let mut means: Vec<[Plane; 3]> = Vec::with_capacity(3);
    let mut approx = level0;
    for &window in &TEXTURE_WINDOWS {
        let bands = analyze(&approx);
        means.push([
            window_mean_abs(&bands.horizontal, window),
            window_mean_abs(&bands.diagonal, window),
            window_mean_abs(&bands.vertical, window),
        ]);
        approx = bands.approx;
    }
    let mut out = vec![[0.0f32; TEXTURE_FEATURE_COUNT]; width * height];
    out.par_chunks_mut(width * ROWS_PER_TASK)
        .enumerate()
        .for_each(|(task, rows)| {
            for (dr, row) in rows.chunks_mut(width).enumerate() {
                let r = task * ROWS_PER_TASK + dr;
                for (c, px) in row.iter_mut().enumerate() {
                    // Output order: level 3 first (fh3, fd3, fv3), then 2, then 1.
                    for (slot, level) in [(0usize, 2usize), (3, 1), (6, 0)] {
                        let shift = level + 1;
                        let m = &means[level];
                        let idx = m[0].index(r >> shift, c >> shift);
                        px[slot] = m[0].data[idx];
                        px[slot + 1] = m[1].data[idx];
                        px[slot + 2] = m[2].data[idx];
                    }
                }
            }
        });
    // Invariant: one feature vector per input pixel.
    TextureImage::new(width, height, out).expect("same size as the input image")
}

/// A single-channel working plane.
#[derive(Debug, Clone)]
struct Plane {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl Plane {
    /// Index of `(row, col)`, clamped into the plane (only ever needed as a guard:
    /// `p >> k < ceil(n / 2^k)` for every pixel `p < n`).
    fn index(&self, row: usize, col: usize) -> usize {
        row.min(self.height - 1) * self.width + col.min(self.width - 1)
    }
}

/// One level of the filter bank.
struct Bands {
    approx: Plane,
    horizontal: Plane,
    vertical: Plane,
    diagonal: Plane,
}

/// Reflect-101 index into `0..n` for any integer `i` (periodic with period `2(n-1)`).
fn reflect(i: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let m = i.rem_euclid(period);
    if m >= n as isize {
        (period - m) as usize
    } else {
        m as usize
    }
}

const LOW: [f32; 3] = [0.25, 0.5, 0.25];
const HIGH: [f32; 3] = [-0.5, 0.0, 0.5];

/// Filter and downsample one level (eqs. 3-2 to 3-12, reflected borders).
fn analyze(input: &Plane) -> Bands {
    let (w, h) = (input.width, input.height);
    let ow = w.div_ceil(2);
    let oh = h.div_ceil(2);
    // Column taps (same for every row): reflected indices 2j, 2j+1, 2j+2.
    let col_taps: Vec<[usize; 3]> = (0..ow)
        .map(|j| {
            let j = 2 * j as isize;
            [reflect(j, w), reflect(j + 1, w), reflect(j + 2, w)]
        })
        .collect();
    // Horizontal pass: low and high along columns, for every input row.
    let mut low_cols = vec![0.0f32; h * ow];
    let mut high_cols = vec![0.0f32; h * ow];
    low_cols
        .par_chunks_mut(ow)
        .zip(high_cols.par_chunks_mut(ow))
        .enumerate()
        .for_each(|(r, (lo, hi))| {
            let row = &input.data[r * w..(r + 1) * w];
            for (j, t) in col_taps.iter().enumerate() {
                let (a, b, c) = (row[t[0]], row[t[1]], row[t[2]]);
                lo[j] = LOW[0] * a + LOW[1] * b + LOW[2] * c;
                hi[j] = HIGH[0] * a + HIGH[2] * c;
            }
        });
    // Vertical pass.
    let mut approx = vec![0.0f32; oh * ow];
    let mut horizontal = vec![0.0f32; oh * ow];
    let mut vertical = vec![0.0f32; oh * ow];
    let mut diagonal = vec![0.0f32; oh * ow];
    approx
        .par_chunks_mut(ow)
        .zip(horizontal.par_chunks_mut(ow))
        .zip(vertical.par_chunks_mut(ow))
        .zip(diagonal.par_chunks_mut(ow))
        .enumerate()
        .for_each(|(i, (((a_row, h_row), v_row), d_row))| {
            let i2 = 2 * i as isize;
            let rows = [reflect(i2, h), reflect(i2 + 1, h), reflect(i2 + 2, h)];
            let lo = rows.map(|r| &low_cols[r * ow..(r + 1) * ow]);
            let hi = rows.map(|r| &high_cols[r * ow..(r + 1) * ow]);
            for j in 0..ow {
                a_row[j] = LOW[0] * lo[0][j] + LOW[1] * lo[1][j] + LOW[2] * lo[2][j];
                h_row[j] = LOW[0] * hi[0][j] + LOW[1] * hi[1][j] + LOW[2] * hi[2][j];
                v_row[j] = HIGH[0] * lo[0][j] + HIGH[2] * lo[2][j];
                d_row[j] = HIGH[0] * hi[0][j] + HIGH[2] * hi[2][j];
            }
        });
    let plane = |data| Plane {
        width: ow,
        height: oh,
        data,
    };
    Bands {
        approx: plane(approx),
        horizontal: plane(horizontal),
        vertical: plane(vertical),
        diagonal: plane(diagonal),
    }
}

/// Mean of `|x|` over a centred `window x window` block, reflected borders (eqs. 3-13 to 3-21).
fn window_mean_abs(input: &Plane, window: usize) -> Plane {
    let (w, h) = (input.width, input.height);
    let radius = (window / 2) as isize;
    let scale = 1.0 / (window * window) as f32;
    // Horizontal sums via prefix sums over a reflected row.
    let mut row_sums = vec![0.0f32; w * h];
    row_sums.par_chunks_mut(w).enumerate().for_each(|(r, out)| {
        let row = &input.data[r * w..(r + 1) * w];
        let mut prefix = Vec::with_capacity(w + window + 1);
        let mut acc = 0.0f32;
        prefix.push(0.0);
        for k in -radius..(w as isize + radius) {
            acc += row[reflect(k, w)].abs();
            prefix.push(acc);
        }
        for (j, o) in out.iter_mut().enumerate() {
            *o = prefix[j + window] - prefix[j];
        }
    });
    // Vertical sums of `window` reflected rows (direct: windows are at most 11 rows).
    let mut out = vec![0.0f32; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(i, o)| {
        for d in -radius..=radius {
            let r = reflect(i as isize + d, h);
            let src = &row_sums[r * w..(r + 1) * w];
            for (x, s) in o.iter_mut().zip(src) {
                *x += s;
            }
        }
        for x in o.iter_mut() {
            *x *= scale;
        }
    });
    Plane {
        width: w,
        height: h,
        data: out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn reflect_101() {
        assert_eq!(reflect(-1, 5), 1);
        assert_eq!(reflect(5, 5), 3);
        assert_eq!(reflect(6, 5), 2);
        assert_eq!(reflect(-7, 5), 1);
        assert_eq!(reflect(3, 1), 0);
        assert_eq!(reflect(2, 2), 0);
    }

    #[test]
    fn constant_image_has_zero_texture() -> crate::Result<()> {
        let img = RgbImage::new(50, 33, vec![[0.3, 0.6, 0.9]; 50 * 33])?;
        let t = texture_from_rgb(&img);
        assert!(t.data().iter().flatten().all(|&v| v == 0.0));
        Ok(())
    }

    #[test]
    fn ramps_give_derivatives_doubling_per_level() -> crate::Result<()> {
        let step = 1.0 / 512.0;
        let horizontal = Image::<1>::from_fn(256, 256, |_, c| [c as f32 * step])?;
        let vertical = Image::<1>::from_fn(256, 256, |r, _| [r as f32 * step])?;
        for (img, slots) in [(&horizontal, [0usize, 3, 6]), (&vertical, [2, 5, 8])] {
            let t = texture_from_gray(img);
            for r in (96..160).step_by(7) {
                for c in (96..160).step_by(5) {
                    let f = t.pixel(r, c);
                    // Level 1 derivative = one pixel step, doubling with each level.
                    assert_abs_diff_eq!(f[slots[2]], step, epsilon = 1e-5);
                    assert_abs_diff_eq!(f[slots[1]], 2.0 * step, epsilon = 1e-5);
                    assert_abs_diff_eq!(f[slots[0]], 4.0 * step, epsilon = 1e-5);
                    let others: f32 = (0..9)
                        .filter(|k| !slots.contains(k))
                        .map(|k| f[k].abs())
                        .sum();
                    assert!(others < 1e-5, "{f:?}");
                }
            }
        }
        Ok(())
    }

    #[test]
    fn checkerboards_hand_computed() -> crate::Result<()> {
        // 2-pixel squares: level-1 taps see (a, a, 1-a): |H1| = |V1| = 1/4, |D1| = 1/2;
        // the level-1 approximation is a 1-pixel checkerboard, which the
        // [-0.5, 0, 0.5] filter cannot see, so levels 2 and 3 are zero.
        let two = Image::<1>::from_fn(256, 256, |r, c| [((r / 2 + c / 2) % 2) as f32])?;
        let t = texture_from_gray(&two);
        for r in (96..160).step_by(3) {
            for c in (96..160).step_by(3) {
                let f = t.pixel(r, c);
                let expected = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25, 0.5, 0.25];
                for k in 0..9 {
                    assert_abs_diff_eq!(f[k], expected[k], epsilon = 1e-6);
                }
            }
        }
        // 1-pixel squares lie at the filter's blind Nyquist frequency: zero texture.
        let one = Image::<1>::from_fn(64, 48, |r, c| [((r + c) % 2) as f32])?;
        let t = texture_from_gray(&one);
        assert!(t.data().iter().flatten().all(|v| v.abs() < 1e-6));
        Ok(())
    }

    #[test]
    fn odd_and_tiny_sizes_work() -> crate::Result<()> {
        for (w, h) in [(1, 1), (1, 7), (3, 2), (17, 9)] {
            let img = Image::<1>::from_fn(w, h, |r, c| [((r * 7 + c * 3) % 5) as f32 / 5.0])?;
            let t = texture_from_gray(&img);
            assert_eq!((t.width(), t.height()), (w, h));
            assert!(
                t.data()
                    .iter()
                    .flatten()
                    .all(|v| v.is_finite() && *v >= 0.0)
            );
        }
        Ok(())
    }

    #[test]
    fn block_pixels_share_level_features() -> crate::Result<()> {
        let img = Image::<1>::from_fn(40, 40, |r, c| [((r * r + 3 * c) % 11) as f32 / 11.0])?;
        let t = texture_from_gray(&img);
        // Pixels (8..16, 8..16) share one level-3 coefficient.
        let a = t.pixel(8, 8);
        let b = t.pixel(15, 15);
        assert_eq!(a[0..3], b[0..3]);
        Ok(())
    }

    proptest! {
        #[test]
        fn texture_is_nonnegative_and_scales_linearly(seed in 0u64..1000, k in 0.1f32..2.0) {
            let img = Image::<1>::from_fn(24, 20, |r, c| {
                let x = (seed.wrapping_mul(6364136223846793005).wrapping_add(((r * 24 + c) as u64).wrapping_mul(1442695040888963407)) >> 40) as f32;
                [x / (1u64 << 24) as f32]
            }).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let scaled = Image::<1>::new(24, 20, img.data().iter().map(|p| [p[0] * k]).collect())
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let a = texture_from_gray(&img);
            let b = texture_from_gray(&scaled);
            for (x, y) in a.data().iter().flatten().zip(b.data().iter().flatten()) {
                prop_assert!(*x >= 0.0);
                prop_assert!((x * k - y).abs() <= 1e-4 * (1.0 + y.abs()));
            }
        }
    }
}
