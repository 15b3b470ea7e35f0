//! Semi-global cost aggregation (Hirschmüller 2008, eq. 13):
//!
//! `L_r(p, d) = C(p, d) + min(L_r(p−r, d), L_r(p−r, d±1) + P1,
//!              min_k L_r(p−r, k) + P2') − min_k L_r(p−r, k)`
//!
//! along 4 or 8 straight paths `r`. The paths are run as two sweeps over
//! the image: a **downward** sweep (rows top to bottom, columns left to
//! right) carries the paths coming from the left, top-left, top and
//! top-right; an **upward** sweep (rows bottom to top, columns right to
//! left) the other four. Each sweep keeps only one row of path costs per
//! direction and writes the sum of its paths, `S_down` and `S_up`, as `u16`
//! volumes; the two sweeps run in parallel (`rayon::join`). The inner loops
//! run over the disparities of one pixel on padded `u16` rows (a saturating
//! `u16::MAX` on either end stands in for `d = −1` and `d = D`), written so
//! that LLVM vectorizes them; on x86-64 CPUs with AVX2 the sweep is compiled
//! a second time with AVX2 enabled and picked at run time.

use super::params::PathCount;

/// Penalties of one match: `p1` and the edge-adapted `p2` per gray-level
/// step `|ΔI|` (0..=255).
pub(crate) struct Penalties {
    pub(crate) p1: u16,
    pub(crate) p2_by_step: [u16; 256],
}

impl Penalties {
    /// `p2' = max(p1 + 1, p2 · g / (g + |ΔI|))`, or `p2` when `g == 0`.
    pub(crate) fn new(p1: u16, p2: u16, edge_gray: f32) -> Self {
        let mut p2_by_step = [p2; 256];
        if edge_gray > 0.0 {
            for (step, v) in p2_by_step.iter_mut().enumerate() {
                let g = f64::from(edge_gray);
                let adapted = (f64::from(p2) * g / (g + step as f64)).round() as u16;
                *v = adapted.max(p1 + 1);
            }
        }
        Penalties { p1, p2_by_step }
    }

    #[inline(always)]
    fn p2(&self, a: u8, b: u8) -> u16 {
        self.p2_by_step[usize::from(a.abs_diff(b))]
    }
}

/// One sweep's geometry.
pub(crate) struct Sweep<'a> {
    /// Cost volume `C[(y * w + x) * D + d]`.
    pub(crate) cost: &'a [u8],
    /// Left image, row-major.
    pub(crate) gray: &'a [u8],
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) max_disparity: usize,
    pub(crate) paths: PathCount,
    pub(crate) penalties: &'a Penalties,
}

/// Both sweeps, in parallel: `(S_down, S_up)`.
pub(crate) fn aggregate(sweep: &Sweep<'_>, down: &mut [u16], up: &mut [u16]) {
    rayon::join(
        || run_sweep(sweep, true, down),
        || run_sweep(sweep, false, up),
    );
}

with_x86_features! {
    /// One sweep with the best code path for this CPU (AVX2: 16 `u16`
    /// lanes per instruction).
    fn run_sweep(sweep: &Sweep<'_>, downward: bool, out: &mut [u16]) => sweep_impl, "avx2"
}

/// A padded row of path costs: `[MAX, L(0), …, L(D−1), MAX]` per pixel.
struct PathRow {
    costs: Vec<u16>,
    mins: Vec<u16>,
}

impl PathRow {
    /// A virtual row before the image: every cost 0, so the first pixel of
    /// a path gets `L = C`.
    fn start(pixels: usize, dn: usize) -> Self {
        let mut costs = vec![0u16; pixels * (dn + 2)];
        for px in costs.chunks_exact_mut(dn + 2) {
            px[0] = u16::MAX;
            px[dn + 1] = u16::MAX;
        }
        PathRow {
            costs,
            mins: vec![0; pixels],
        }
    }

    #[inline(always)]
    fn pixel(&self, x: usize, dn: usize) -> (&[u16], u16) {
        (&self.costs[x * (dn + 2)..(x + 1) * (dn + 2)], self.mins[x])
    }
}

#[inline(always)]
fn sweep_impl(sweep: &Sweep<'_>, downward: bool, out: &mut [u16]) {
    let (w, h, dn) = (sweep.width, sweep.height, sweep.max_disparity);
    let eight = sweep.paths == PathCount::Eight;
    let pen = sweep.penalties;
    let diag_pixels = if eight { w } else { 0 };
    let start = PathRow::start(1, dn);
    let (zero, zero_min) = start.pixel(0, dn);
    let mut prev_v = PathRow::start(w, dn);
    let mut cur_v = PathRow::start(w, dn);
    let mut prev_a = PathRow::start(diag_pixels, dn);
    let mut cur_a = PathRow::start(diag_pixels, dn);
    let mut prev_b = PathRow::start(diag_pixels, dn);
    let mut cur_b = PathRow::start(diag_pixels, dn);
    let mut h_prev = PathRow::start(1, dn);
    let mut h_cur = PathRow::start(1, dn);
    let dp = dn + 2;
    for step in 0..h {
        let y = if downward { step } else { h - 1 - step };
        let prev_y = if step == 0 {
            None
        } else if downward {
            Some(y - 1)
        } else {
            Some(y + 1)
        };
        let g_row = &sweep.gray[y * w..(y + 1) * w];
        let g_prev = prev_y.map(|py| &sweep.gray[py * w..(py + 1) * w]);
        let out_row = &mut out[y * w * dn..(y + 1) * w * dn];
        let cost_row = &sweep.cost[y * w * dn..(y + 1) * w * dn];
        for k in 0..w {
            let x = if downward { k } else { w - 1 - k };
            let c = &cost_row[x * dn..(x + 1) * dn];
            let s = &mut out_row[x * dn..(x + 1) * dn];
            let g = g_row[x];
            // Along the row.
            {
                let (prev, pmin, p2) = if k == 0 {
                    (zero, zero_min, pen.p1 + 1)
                } else {
                    let px = if downward { x - 1 } else { x + 1 };
                    let (p, m) = h_prev.pixel(0, dn);
                    (p, m, pen.p2(g, g_row[px]))
                };
                h_cur.mins[0] = step_path::<false>(c, prev, pmin, pen.p1, p2, &mut h_cur.costs, s);
                std::mem::swap(&mut h_prev, &mut h_cur);
            }
            // Along the column.
            {
                let (prev, pmin) = prev_v.pixel(x, dn);
                let p2 = g_prev.map_or(pen.p1 + 1, |gp| pen.p2(g, gp[x]));
                cur_v.mins[x] = step_path::<true>(
                    c,
                    prev,
                    pmin,
                    pen.p1,
                    p2,
                    &mut cur_v.costs[x * dp..(x + 1) * dp],
                    s,
                );
            }
            if eight {
                // From column x − 1 of the previous row.
                let (prev, pmin, p2) = match (g_prev, x.checked_sub(1)) {
                    (Some(gp), Some(px)) => {
                        let (p, m) = prev_a.pixel(px, dn);
                        (p, m, pen.p2(g, gp[px]))
                    }
                    _ => (zero, zero_min, pen.p1 + 1),
                };
                cur_a.mins[x] = step_path::<true>(
                    c,
                    prev,
                    pmin,
                    pen.p1,
                    p2,
                    &mut cur_a.costs[x * dp..(x + 1) * dp],
                    s,
                );
                // From column x + 1 of the previous row.
                let (prev, pmin, p2) = match g_prev {
                    Some(gp) if x + 1 < w => {
                        let (p, m) = prev_b.pixel(x + 1, dn);
                        (p, m, pen.p2(g, gp[x + 1]))
                    }
                    _ => (zero, zero_min, pen.p1 + 1),
                };
                cur_b.mins[x] = step_path::<true>(
                    c,
                    prev,
                    pmin,
                    pen.p1,
                    p2,
                    &mut cur_b.costs[x * dp..(x + 1) * dp],
                    s,
                );
            }
        }
        std::mem::swap(&mut prev_v, &mut cur_v);
        std::mem::swap(&mut prev_a, &mut cur_a);
        std::mem::swap(&mut prev_b, &mut cur_b);
    }
}

/// One path step at one pixel: writes `L_r(p, ·)` into `out[1..=D]`, sets
/// (`ACC = false`) or adds (`ACC = true`) it into `sum`, returns its minimum.
#[inline(always)]
fn step_path<const ACC: bool>(
    cost: &[u8],
    prev: &[u16],
    prev_min: u16,
    p1: u16,
    p2: u16,
    out: &mut [u16],
    sum: &mut [u16],
) -> u16 {
    let dn = cost.len();
    let lower = &prev[..dn];
    let same = &prev[1..dn + 1];
    let upper = &prev[2..dn + 2];
    let out = &mut out[1..dn + 1];
    let sum = &mut sum[..dn];
    let jump = prev_min.saturating_add(p2);
    let mut min = u16::MAX;
    for (((((o, s), &c), &lo), &sa), &up) in out
        .iter_mut()
        .zip(sum.iter_mut())
        .zip(cost)
        .zip(lower)
        .zip(same)
        .zip(upper)
    {
        let best = sa
            .min(lo.saturating_add(p1))
            .min(up.saturating_add(p1))
            .min(jump);
        // best >= prev_min: every term is.
        let l = u16::from(c) + best.wrapping_sub(prev_min);
        *o = l;
        *s = if ACC { s.wrapping_add(l) } else { l };
        min = min.min(l);
    }
    min
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_follows_the_recurrence() {
        let cost = [3u8, 1, 4, 1];
        let prev = [u16::MAX, 5, 0, 9, 20, u16::MAX];
        let mut out = [0u16; 6];
        let mut sum = [100u16; 4];
        let m = step_path::<true>(&cost, &prev, 0, 2, 7, &mut out, &mut sum);
        // d=0: min(5, 0+2, MAX, 7) = 2 -> 3 + 2 = 5
        // d=1: min(0, ...) = 0 -> 1
        // d=2: min(9, 0+2, 20+2, 7) = 2 -> 6
        // d=3: min(20, 9+2, MAX, 7) = 7 -> 8
        assert_eq!(&out[1..5], &[5, 1, 6, 8]);
        assert_eq!(sum, [105, 101, 106, 108]);
        assert_eq!(m, 1);
    }

    #[test]
    fn adapted_p2_falls_with_the_step_but_not_below_p1() {
        let p = Penalties::new(10, 120, 8.0);
        assert_eq!(p.p2_by_step[0], 120);
        assert_eq!(p.p2_by_step[8], 60);
        assert_eq!(p.p2_by_step[255], 11);
        let flat = Penalties::new(10, 120, 0.0);
        assert!(flat.p2_by_step.iter().all(|&v| v == 120));
    }
}
