//! Tinting camera images for figures: pixels blended half and half with a
//! class colour ([`crate::plot::color`]), the rest dimmed, so a reader sees
//! at a glance which pixels a classifier labelled what (Figs. 3-5 to 3-7,
//! 5-3).
//!
//! ```
//! use ndarray::Array3;
//! use terra_report::tint::{UNKNOWN_RGB, tint_patches};
//! let image = Array3::<u8>::from_elem((2, 2, 3), 100);
//! let tinted = tint_patches(&image, &[(&[0, 3], UNKNOWN_RGB)]);
//! assert_eq!(tinted[[0, 0, 0]], 165); // painted: (100 + 230) / 2
//! assert_eq!(tinted[[0, 1, 0]], 45); // dimmed to 45 %
//! ```

use ndarray::Array3;

/// Magenta: unknown / unclassified / cannot be scored.
pub const UNKNOWN_RGB: [u8; 3] = [230, 40, 200];

/// How much an unpainted pixel keeps of its brightness.
const DIMMED: f32 = 0.45;

/// Pixels (row-major indices) of a patch and the RGB colour to tint them.
pub type PatchPaint<'a> = (&'a [u32], [u8; 3]);

/// RGB of class `i` in the figures ([`crate::plot::color`]).
pub fn class_rgb(i: usize) -> [u8; 3] {
    let p = crate::plot::color(i);
    [p.0, p.1, p.2]
}

/// The legend of a tinted picture: `names[i]` in [`class_rgb`]`(i)`, then
/// `unknown` in [`UNKNOWN_RGB`].
pub fn class_legend<S: AsRef<str>>(names: &[S], unknown: &str) -> Vec<(String, [u8; 3])> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_ref().to_string(), class_rgb(i)))
        .chain(std::iter::once((unknown.to_string(), UNKNOWN_RGB)))
        .collect()
}

/// `a` and `b` blended half and half, per channel.
fn blend(a: u8, b: u8) -> u8 {
    ((u16::from(a) + u16::from(b)) / 2) as u8
}

/// `rgb` (rows × columns × 3) with pixel `(row, column)` blended with
/// `paint(row, column)` where it gives a colour and the others dimmed.
pub fn tint_by(
    rgb: &Array3<u8>,
    mut paint: impl FnMut(usize, usize) -> Option<[u8; 3]>,
) -> Array3<u8> {
    let (h, w, _) = rgb.dim();
    let mut out = rgb.mapv(|v| (f32::from(v) * DIMMED) as u8);
    for r in 0..h {
        for c in 0..w {
            if let Some(p) = paint(r, c) {
                for q in 0..3 {
                    out[[r, c, q]] = blend(rgb[[r, c, q]], p[q]);
                }
            }
        }
    }
    out
}

/// Tint `rgb` per patch: each patch's pixels blended half and half with its
/// colour (a later patch over an earlier one); pixels of no patch dimmed.
/// Indices past the image are ignored.
pub fn tint_patches(rgb: &Array3<u8>, patches: &[PatchPaint<'_>]) -> Array3<u8> {
    let (h, w, _) = rgb.dim();
    let mut out = rgb.mapv(|v| (f32::from(v) * DIMMED) as u8);
    for (pixels, color) in patches {
        for &k in *pixels {
            let (r, c) = (k as usize / w.max(1), k as usize % w.max(1));
            if r < h {
                for q in 0..3 {
                    out[[r, c, q]] = blend(rgb[[r, c, q]], color[q]);
                }
            }
        }
    }
    out
}

/// `rgb` with the pixels of `mask` (row-major indices) blended with
/// [`UNKNOWN_RGB`] and the others left as they are (an outline of where
/// training pixels came from).
pub fn highlight_pixels(rgb: &Array3<u8>, mask: &[u32]) -> Array3<u8> {
    let mut out = rgb.clone();
    let (h, w, _) = rgb.dim();
    for &k in mask {
        let (r, c) = (k as usize / w.max(1), k as usize % w.max(1));
        if r < h {
            for q in 0..3 {
                out[[r, c, q]] = blend(rgb[[r, c, q]], UNKNOWN_RGB[q]);
            }
        }
    }
    out
}
