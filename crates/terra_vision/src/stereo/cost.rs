//! Matching cost: census transform (Zabih & Woodfill 1994) and the
//! Hamming-distance cost volume `C[y][x][d]` (u8, disparity fastest).

use rayon::prelude::*;

use super::GrayImage;
use super::params::CensusWindow;

/// Census signature of every pixel: bit `k` says whether the `k`-th window
/// pixel (row-major, the centre skipped) is darker than the centre.
/// Pixels outside the image repeat the nearest edge pixel.
/// `out` holds `width * height` signatures.
pub(crate) fn census_into(image: &GrayImage, window: CensusWindow, out: &mut [u64]) {
    let (w, h) = (image.width(), image.height());
    let (rx, ry) = window.radii();
    let px = image.pixels();
    out.par_chunks_mut(w).enumerate().for_each_init(
        || vec![0u8; w + 2 * rx],
        |padded, (y, sig)| census_row_dispatch(px, w, h, y, rx, ry, padded, sig),
    );
}

#[cfg(test)]
fn census(image: &GrayImage, window: CensusWindow) -> Vec<u64> {
    let mut out = vec![0u64; image.width() * image.height()];
    census_into(image, window, &mut out);
    out
}

with_x86_features! {
    #[allow(clippy::too_many_arguments)]
    fn census_row_dispatch(
        px: &[u8],
        w: usize,
        h: usize,
        y: usize,
        rx: usize,
        ry: usize,
        padded: &mut [u8],
        sig: &mut [u64],
    ) => census_row, "avx2"
}

/// Census signatures of row `y`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn census_row(
    px: &[u8],
    w: usize,
    h: usize,
    y: usize,
    rx: usize,
    ry: usize,
    padded: &mut [u8],
    sig: &mut [u64],
) {
    let centre = &px[y * w..(y + 1) * w];
    sig.iter_mut().for_each(|s| *s = 0);
    for dy in -(ry as isize)..=(ry as isize) {
        let sy = (y as isize + dy).clamp(0, h as isize - 1) as usize;
        let row = &px[sy * w..(sy + 1) * w];
        padded[rx..rx + w].copy_from_slice(row);
        let (first, last) = (row[0], row[w - 1]);
        padded[..rx].iter_mut().for_each(|v| *v = first);
        padded[rx + w..].iter_mut().for_each(|v| *v = last);
        for dx in 0..=2 * rx {
            if dy == 0 && dx == rx {
                continue;
            }
            let src = &padded[dx..dx + w];
            for ((s, &q), &c) in sig.iter_mut().zip(src).zip(centre) {
                *s = (*s << 1) | u64::from(q < c);
            }
        }
    }
}

/// Cost volume `C[(y * w + x) * D + d] = popcount(left[x] ^ right[max(x - d, 0)])`:
/// past its left edge the right image repeats its first column (as the
/// census does at the borders), so the unmatched disparities neither
/// attract nor repel the paths; the winner-take-all never picks them.
pub(crate) fn cost_volume(
    left: &[u64],
    right: &[u64],
    width: usize,
    max_disparity: usize,
    volume: &mut [u8],
) {
    let dn = max_disparity;
    volume
        .par_chunks_mut(width * dn)
        .zip(left.par_chunks(width))
        .zip(right.par_chunks(width))
        .for_each(|((vol_row, l_row), r_row)| {
            cost_row_dispatch(l_row, r_row, dn, vol_row);
        });
}

with_x86_features! {
    fn cost_row_dispatch(l_row: &[u64], r_row: &[u64], dn: usize, vol_row: &mut [u8]) => cost_row, "avx2", "popcnt"
}

/// One row of the cost volume.
#[inline(always)]
fn cost_row(l_row: &[u64], r_row: &[u64], dn: usize, vol_row: &mut [u8]) {
    for (x, (cost, &l)) in vol_row.chunks_exact_mut(dn).zip(l_row).enumerate() {
        // d = 0..=x uses right[x], right[x-1], ..., right[x-d].
        let seen = (x + 1).min(dn);
        let window = &r_row[x + 1 - seen..=x];
        for (c, &r) in cost[..seen].iter_mut().zip(window.iter().rev()) {
            *c = (l ^ r).count_ones() as u8;
        }
        // Past the image edge the right image repeats its first pixel.
        let edge = (l ^ r_row[0]).count_ones() as u8;
        cost[seen..].iter_mut().for_each(|c| *c = edge);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn census_of_a_constant_image_is_zero_and_of_a_peak_is_full() {
        let flat = GrayImage::new(6, 5, vec![7; 30]).expect("image");
        assert!(census(&flat, CensusWindow::W5x5).iter().all(|&s| s == 0));
        let mut px = vec![0u8; 81];
        px[4 * 9 + 4] = 200; // a bright centre: every neighbour darker
        let peak = GrayImage::new(9, 9, px).expect("image");
        let sig = census(&peak, CensusWindow::W9x7);
        assert_eq!(sig[4 * 9 + 4].count_ones(), 62);
        let sig5 = census(&peak, CensusWindow::W5x5);
        assert_eq!(sig5[4 * 9 + 4].count_ones(), 24);
    }

    #[test]
    fn cost_volume_is_hamming_distance_along_the_row() {
        let left = [0b1011u64, 0b0001, 0b1111];
        let right = [0b1010u64, 0b0000, 0b1111];
        let mut vol = vec![0u8; 3 * 16];
        cost_volume(&left, &right, 3, 16, &mut vol);
        // x = 2: d = 0 -> right[2], d = 1 -> right[1], d = 2 -> right[0].
        assert_eq!(&vol[32..36], &[0, 4, 2, 2]);
        assert_eq!(vol[0], 1);
        assert!(vol[1..16].iter().all(|&c| c == 1));
    }
}
