//! From aggregated costs to disparities: winner-take-all for the left and
//! the right image, uniqueness, parabolic subpixel refinement, the
//! left–right check (per row, in parallel), then speckle removal.

use rayon::prelude::*;

use super::params::StereoParams;

/// Per-row settings of [`disparity_rows`].
pub(crate) struct RowRule {
    pub(crate) width: usize,
    pub(crate) max_disparity: usize,
    pub(crate) uniqueness_percent: u8,
    pub(crate) lr_max_diff: Option<u16>,
    pub(crate) subpixel: bool,
}

impl RowRule {
    pub(crate) fn new(width: usize, params: &StereoParams) -> Self {
        RowRule {
            width,
            max_disparity: params.max_disparity,
            uniqueness_percent: params.uniqueness_percent,
            lr_max_diff: params.lr_max_diff_px,
            subpixel: params.subpixel,
        }
    }
}

/// Left disparities (NaN = invalid) of every row from `S = S_down + S_up`.
pub(crate) fn disparity_rows(rule: &RowRule, down: &[u16], up: &[u16], out: &mut [f32]) {
    let (w, dn) = (rule.width, rule.max_disparity);
    out.par_chunks_mut(w)
        .zip(down.par_chunks(w * dn))
        .zip(up.par_chunks(w * dn))
        .for_each_init(
            || (vec![0u16; w * dn], vec![0u32; w]),
            |(sum, right), ((row_out, d_row), u_row)| {
                row_dispatch(rule, d_row, u_row, sum, right, row_out);
            },
        );
}

with_x86_features! {
    fn row_dispatch(
        rule: &RowRule,
        down: &[u16],
        up: &[u16],
        sum: &mut [u16],
        right: &mut [u32],
        out: &mut [f32],
    ) => row_impl, "avx2"
}

/// Cost and disparity in one `u32`: the minimum is the lowest cost, then
/// the smallest disparity.
#[inline(always)]
fn key(cost: u16, d: usize) -> u32 {
    (u32::from(cost) << 16) | d as u32
}

#[inline(always)]
fn row_impl(
    rule: &RowRule,
    down: &[u16],
    up: &[u16],
    sum: &mut [u16],
    right: &mut [u32],
    out: &mut [f32],
) {
    let (w, dn) = (rule.width, rule.max_disparity);
    for ((s, &a), &b) in sum.iter_mut().zip(down).zip(up) {
        *s = a.wrapping_add(b);
    }
    // Right image: D_R(xr) = argmin_d S(xr + d, d), kept mirrored
    // (`right[w - 1 - xr]`) so that the disparities of one left pixel
    // update consecutive entries in increasing order (vectorizes).
    right.iter_mut().for_each(|r| *r = u32::MAX);
    for (x, costs) in sum.chunks_exact(dn).enumerate() {
        let seen = (x + 1).min(dn);
        let targets = &mut right[w - 1 - x..w - 1 - x + seen];
        for (d, (r, &c)) in targets.iter_mut().zip(&costs[..seen]).enumerate() {
            *r = (*r).min(key(c, d));
        }
    }
    let keep = u32::from(100 - rule.uniqueness_percent);
    for (x, (costs, o)) in sum.chunks_exact(dn).zip(out.iter_mut()).enumerate() {
        *o = f32::NAN;
        let seen = (x + 1).min(dn);
        let costs = &costs[..seen];
        let best_key = costs
            .iter()
            .enumerate()
            .fold(u32::MAX, |m, (d, &c)| m.min(key(c, d)));
        let best = (best_key & 0xFFFF) as usize;
        let best_cost = best_key >> 16;
        // Uniqueness: the best of the disparities more than 1 px away.
        let below = costs[..best.saturating_sub(1)].iter().copied().min();
        let above = costs.get(best + 2..).and_then(|c| c.iter().copied().min());
        let second = match (below, above) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) | (None, Some(a)) => a,
            // Nothing to compare with: uniqueness cannot be shown.
            (None, None) => continue,
        };
        if u32::from(second) * keep <= best_cost * 100 {
            continue;
        }
        if let Some(max_diff) = rule.lr_max_diff {
            let dr = (right[w - 1 - (x - best)] & 0xFFFF) as usize;
            if dr.abs_diff(best) > usize::from(max_diff) {
                continue;
            }
        }
        let mut d = best as f32;
        if rule.subpixel && best > 0 && best + 1 < seen {
            let (l, c, r) = (
                f32::from(costs[best - 1]),
                best_cost as f32,
                f32::from(costs[best + 1]),
            );
            let curvature = l + r - 2.0 * c;
            if curvature > 0.0 {
                d += ((l - r) / (2.0 * curvature)).clamp(-0.5, 0.5);
            }
        }
        *o = d;
    }
    debug_assert_eq!(sum.len(), w * dn);
}

/// Speckle removal: 4-connected regions (neighbours within `range` px)
/// smaller than `window` pixels become NaN.
pub(crate) fn remove_speckles(
    disparity: &mut [f32],
    width: usize,
    height: usize,
    window: usize,
    range: f32,
) {
    if window == 0 {
        return;
    }
    const UNSEEN: u32 = u32::MAX;
    let mut label = vec![UNSEEN; width * height];
    let mut region: Vec<usize> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut next = 0u32;
    for seed in 0..width * height {
        if label[seed] != UNSEEN || disparity[seed].is_nan() {
            continue;
        }
        region.clear();
        stack.push(seed);
        label[seed] = next;
        while let Some(p) = stack.pop() {
            region.push(p);
            let (x, y) = (p % width, p / width);
            let dp = disparity[p];
            let mut visit = |q: usize| {
                if label[q] == UNSEEN && (disparity[q] - dp).abs() <= range {
                    label[q] = next;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < width {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - width);
            }
            if y + 1 < height {
                visit(p + width);
            }
        }
        if region.len() < window {
            for &p in &region {
                disparity[p] = f32::NAN;
            }
        }
        next = next.wrapping_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speckles_smaller_than_the_window_go() {
        // 6x4: a 2-pixel island of 9 in a field of 1.
        let mut d = vec![1.0f32; 24];
        d[7] = 9.0;
        d[8] = 9.5;
        d[20] = f32::NAN;
        remove_speckles(&mut d, 6, 4, 3, 1.0);
        assert!(d[7].is_nan() && d[8].is_nan());
        assert_eq!(d.iter().filter(|v| v.is_nan()).count(), 3);
        // Window 0: untouched.
        let mut e = vec![1.0f32, 5.0];
        remove_speckles(&mut e, 2, 1, 0, 1.0);
        assert_eq!(e, vec![1.0, 5.0]);
    }
}
