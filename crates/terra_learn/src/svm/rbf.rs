//! The fused RBF decision kernel: dot products, exponentials and the
//! coefficient sums in one pass over register tiles, so the kernel matrix
//! is never stored.
//!
//! Tile: `TILE_ROWS` input rows x `LANES` support vectors. For each tile the
//! `TILE_ROWS * LANES` dot products accumulate over the features in
//! registers (support vectors are stored feature-major, so each feature is
//! one contiguous `LANES`-wide load, reused by every row of the tile); then
//! `d = |x|² + |s|² - 2 x·s` (clamped at 0), `k = exp(-gamma d)` by the
//! vectorized exponential, and `k * coef` is added to per-lane partial sums
//! of each class pair. The code is plain loops over fixed-size arrays that
//! LLVM vectorizes; it is compiled three times (baseline, AVX2+FMA,
//! AVX-512) and the best one the CPU supports is chosen at run time.

use ndarray::{Array2, ArrayView2};

use super::exp::{exp_nonpositive_with, madd};

/// Support vectors per tile: one AVX-512 register of doubles, two AVX2 ones.
pub(crate) const LANES: usize = 8;
/// Input rows per tile.
const TILE_ROWS: usize = 4;

/// `LANES` values as a fixed-size array (the callers slice exactly `LANES`).
#[inline(always)]
fn lanes(v: &[f64]) -> &[f64; LANES] {
    v.try_into().expect("slice of exactly LANES values")
}

/// Mutable [`lanes`].
#[inline(always)]
fn lanes_mut(v: &mut [f64]) -> &mut [f64; LANES] {
    v.try_into().expect("slice of exactly LANES values")
}

/// Support-vector tables laid out for the fused kernel.
#[derive(Debug, Clone)]
pub(crate) struct RbfTables {
    n_features: usize,
    /// Support vectors padded to a multiple of `LANES`.
    n_sv_padded: usize,
    /// Blocks of `LANES` support vectors scaled by `2 gamma`, each
    /// feature-major: `sv_blocked[(block * n_features + f) * LANES + l]`.
    sv_blocked: Vec<f64>,
    /// `gamma |s|²` per padded support vector (0 for padding).
    sv_sq: Vec<f64>,
    /// `n_pairs x n_sv_padded` pair coefficients (0 for padding).
    coef_t: Vec<f64>,
    n_pairs: usize,
    gamma: f64,
}

impl RbfTables {
    pub(crate) fn new(sv: ArrayView2<'_, f64>, pair_coef: &Array2<f64>, gamma: f64) -> Self {
        let (n_sv, n_features) = sv.dim();
        let n_pairs = pair_coef.ncols();
        let n_sv_padded = n_sv.div_ceil(LANES).max(1) * LANES;
        let mut sv_blocked = vec![0.0; n_features * n_sv_padded];
        let mut sv_sq = vec![0.0; n_sv_padded];
        let mut coef_t = vec![0.0; n_pairs * n_sv_padded];
        for (s, row) in sv.outer_iter().enumerate() {
            for (f, &v) in row.iter().enumerate() {
                sv_blocked[((s / LANES) * n_features + f) * LANES + s % LANES] = 2.0 * gamma * v;
            }
            sv_sq[s] = gamma * row.dot(&row);
            for p in 0..n_pairs {
                coef_t[p * n_sv_padded + s] = pair_coef[[s, p]];
            }
        }
        Self {
            n_features,
            n_sv_padded,
            sv_blocked,
            sv_sq,
            coef_t,
            n_pairs,
            gamma,
        }
    }

    /// Decision values (before `- rho`) of `rows` (row-major,
    /// `n_rows x n_features`) into `out` (`n_rows x n_pairs`).
    pub(crate) fn sums(&self, rows: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX-512F, AVX2 and FMA (checked
                // just above), the only requirement of `sums_avx512`.
                #[allow(unsafe_code)]
                unsafe {
                    self.sums_avx512(rows, out);
                }
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above),
                // the only requirement of `sums_avx2`.
                #[allow(unsafe_code)]
                unsafe {
                    self.sums_avx2(rows, out);
                }
                return;
            }
        }
        self.sums_generic::<false>(rows, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn sums_avx512(&self, rows: &[f64], out: &mut [f64]) {
        self.sums_generic::<true>(rows, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn sums_avx2(&self, rows: &[f64], out: &mut [f64]) {
        self.sums_generic::<true>(rows, out);
    }

    // Fixed-length lane loops (not iterators) are what LLVM vectorizes here.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn sums_generic<const FMA: bool>(&self, rows: &[f64], out: &mut [f64]) {
        let n = self.n_features;
        let np = self.n_pairs;
        let nsv = self.n_sv_padded;
        let n_rows = rows.len().checked_div(n).unwrap_or(out.len() / np.max(1));
        // Feature-major tile of the input rows: xt[f * TILE_ROWS + r].
        let mut xt = vec![0.0; n * TILE_ROWS];
        let mut partial = vec![0.0f64; TILE_ROWS * np * LANES];
        for r0 in (0..n_rows).step_by(TILE_ROWS) {
            let rows_here = TILE_ROWS.min(n_rows - r0);
            xt.iter_mut().for_each(|v| *v = 0.0);
            let mut xx = [0.0f64; TILE_ROWS];
            for r in 0..rows_here {
                let row = &rows[(r0 + r) * n..(r0 + r + 1) * n];
                for (f, &v) in row.iter().enumerate() {
                    xt[f * TILE_ROWS + r] = v;
                }
                xx[r] = self.gamma * row.iter().map(|v| v * v).sum::<f64>();
            }
            partial.iter_mut().for_each(|p| *p = 0.0);
            for (vb, block) in self.sv_blocked.chunks_exact(n * LANES).enumerate() {
                let v0 = vb * LANES;
                // acc[r * LANES + l] = x_r . s_{v0 + l}
                let mut acc = [0.0f64; TILE_ROWS * LANES];
                for (s, xf) in block.chunks_exact(LANES).zip(xt.chunks_exact(TILE_ROWS)) {
                    for r in 0..TILE_ROWS {
                        let xv = xf[r];
                        let a = &mut acc[r * LANES..(r + 1) * LANES];
                        for l in 0..LANES {
                            a[l] = madd::<FMA>(xv, s[l], a[l]);
                        }
                    }
                }
                let ss: &[f64; LANES] = lanes(&self.sv_sq[v0..v0 + LANES]);
                let mut k = [0.0f64; TILE_ROWS * LANES];
                for ((kr, ar), &x2) in k
                    .chunks_exact_mut(LANES)
                    .zip(acc.chunks_exact(LANES))
                    .zip(&xx)
                {
                    let kr: &mut [f64; LANES] = lanes_mut(kr);
                    let ar: &[f64; LANES] = lanes(ar);
                    for l in 0..LANES {
                        // -gamma |x - s|² = 2 gamma x·s - gamma |x|² - gamma |s|², at most 0.
                        kr[l] = (ar[l] - x2 - ss[l]).min(0.0);
                    }
                }
                for v in k.iter_mut() {
                    *v = exp_nonpositive_with::<FMA>(*v);
                }
                for p in 0..np {
                    let c: [f64; LANES] = *lanes(&self.coef_t[p * nsv + v0..p * nsv + v0 + LANES]);
                    let dst: &mut [f64; TILE_ROWS * LANES] = (&mut partial
                        [p * TILE_ROWS * LANES..(p + 1) * TILE_ROWS * LANES])
                        .try_into()
                        .expect("slice of exactly TILE_ROWS * LANES values");
                    for r in 0..TILE_ROWS {
                        for l in 0..LANES {
                            let i = r * LANES + l;
                            dst[i] = madd::<FMA>(c[l], k[i], dst[i]);
                        }
                    }
                }
            }
            for r in 0..rows_here {
                for p in 0..np {
                    let base = (p * TILE_ROWS + r) * LANES;
                    out[(r0 + r) * np + p] = partial[base..base + LANES].iter().sum();
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn every_variant_matches_the_naive_sum() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n_sv, n, n_pairs, n_rows) = (21, 5, 3, 11);
        let sv = Array2::from_shape_fn((n_sv, n), |_| rng.random_range(-1.0..1.0));
        let coef = Array2::from_shape_fn((n_sv, n_pairs), |_| rng.random_range(-2.0..2.0));
        let x: Vec<f64> = (0..n_rows * n)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let gamma = 0.7;
        let tables = RbfTables::new(sv.view(), &coef, gamma);
        let mut naive = vec![0.0; n_rows * n_pairs];
        for r in 0..n_rows {
            for s in 0..n_sv {
                let d: f64 = (0..n).map(|f| (x[r * n + f] - sv[[s, f]]).powi(2)).sum();
                let k = (-gamma * d).exp();
                for p in 0..n_pairs {
                    naive[r * n_pairs + p] += coef[[s, p]] * k;
                }
            }
        }
        let mut generic = vec![0.0; n_rows * n_pairs];
        tables.sums_generic::<false>(&x, &mut generic);
        let mut dispatched = vec![0.0; n_rows * n_pairs];
        tables.sums(&x, &mut dispatched);
        let mut avx2 = dispatched.clone();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: AVX2 and FMA are present (checked just above).
            #[allow(unsafe_code)]
            unsafe {
                tables.sums_avx2(&x, &mut avx2);
            }
        }
        for (((a, b), c), d) in naive.iter().zip(&generic).zip(&dispatched).zip(&avx2) {
            assert!(
                (a - b).abs() < 1e-13 * a.abs().max(1.0),
                "{a} vs generic {b}"
            );
            assert!(
                (a - c).abs() < 1e-13 * a.abs().max(1.0),
                "{a} vs dispatched {c}"
            );
            assert!((a - d).abs() < 1e-13 * a.abs().max(1.0), "{a} vs avx2 {d}");
        }
    }
}
