//! Single-precision RBF decision values of a model with one decision value
//! (binary C-SVC or one-class): the novelty detectors' pixel votes.
//!
//! The same fused, register-tiled scheme as the `rbf` module (dot products
//! over feature-major support-vector blocks, `d = |x|² + |s|² - 2 x·s`
//! clamped at 0, vectorized `exp`, coefficient sums, the kernel matrix never
//! stored), but in `f32`: twice the lanes per register and a cheaper
//! exponential (degree-7 polynomial, about 1 ulp). The squared norms are
//! computed in `f64` and the per-lane partial sums are added up in `f64`.
//! Decision values then differ from the `f64` engine's by about
//! `1e-6 * sum |coef|` (tested), which only matters for pixels whose
//! decision value is within that distance of 0.
//!
//! Compiled twice: portable (baseline x86-64: SSE2, no FMA) and AVX2+FMA,
//! picked at run time with `is_x86_feature_detected!`. The two differ only
//! by the rounding of the fused multiply-adds (tested to agree closely);
//! on one machine the same input always gives the same bits.

use ndarray::ArrayView2;
use rayon::prelude::*;

/// Support vectors per tile: two AVX2 registers of `f32`.
pub(crate) const LANES: usize = 16;
/// Input rows per tile.
const TILE_ROWS: usize = 4;
/// Rows per parallel work item.
const ROW_BLOCK: usize = 64;

/// 1.5 * 2^23: adding it rounds an `f32` of magnitude < 2^22 to an integer
/// held in the low mantissa bits.
const ROUND_MAGIC: f32 = 12_582_912.0;
const LOG2_E: f32 = std::f32::consts::LOG2_E;
/// ln 2 in a short high part (`k * LN2_HI` exact for |k| < 2^14) and the
/// remainder (Cephes' constants).
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
/// Below this `exp` would leave the normal range; we return 0 there (an
/// absolute error below 2e-38).
const EXP_LOWER_LIMIT: f32 = -87.0;

/// `a * b + c`, fused when `FMA` (only inside functions compiled with the
/// `fma` target feature: elsewhere `mul_add` is a slow libm call).
#[inline(always)]
fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// `exp(x)` for `x <= 0` in `f32`: Cody–Waite reduction, degree-7 Taylor
/// polynomial on `|r| <= ln2 / 2` (truncation < 6e-9 relative), `2^k` from
/// the exponent bits.
#[inline(always)]
pub(crate) fn exp_nonpositive_f32<const FMA: bool>(x: f32) -> f32 {
    let xc = if x < EXP_LOWER_LIMIT {
        EXP_LOWER_LIMIT
    } else {
        x
    };
    let t = madd::<FMA>(xc, LOG2_E, ROUND_MAGIC);
    let k = t - ROUND_MAGIC;
    let r = madd::<FMA>(-k, LN2_LO, madd::<FMA>(-k, LN2_HI, xc));
    let mut p = 1.0 / 5_040.0;
    p = madd::<FMA>(p, r, 1.0 / 720.0);
    p = madd::<FMA>(p, r, 1.0 / 120.0);
    p = madd::<FMA>(p, r, 1.0 / 24.0);
    p = madd::<FMA>(p, r, 1.0 / 6.0);
    p = madd::<FMA>(p, r, 0.5);
    p = madd::<FMA>(p, r, 1.0);
    p = madd::<FMA>(p, r, 1.0);
    // k is in [-126, 0], so the biased exponent k + 127 is in [1, 127].
    let biased = t
        .to_bits()
        .wrapping_sub(ROUND_MAGIC.to_bits())
        .wrapping_add(127);
    let scale = f32::from_bits(biased << 23);
    if x < EXP_LOWER_LIMIT { 0.0 } else { p * scale }
}

/// Support-vector tables of a one-decision-value RBF model, in `f32`.
#[derive(Debug, Clone)]
pub(crate) struct RbfF32 {
    n_features: usize,
    /// Blocks of `LANES` support vectors scaled by `2 gamma`, each
    /// feature-major: `sv_blocked[(block * n_features + f) * LANES + l]`.
    sv_blocked: Vec<f32>,
    /// `gamma |s|²` per padded support vector (0 for padding).
    sv_sq: Vec<f32>,
    /// Coefficient per padded support vector (0 for padding).
    coef: Vec<f32>,
    gamma: f64,
    rho: f64,
}

impl RbfF32 {
    /// Tables for `sum_s coef[s] exp(-gamma |x - s|²) - rho`.
    pub(crate) fn new(sv: ArrayView2<'_, f64>, coef: &[f64], gamma: f64, rho: f64) -> Self {
        let (n_sv, n_features) = sv.dim();
        let padded = n_sv.div_ceil(LANES).max(1) * LANES;
        let mut sv_blocked = vec![0.0f32; n_features * padded];
        let mut sv_sq = vec![0.0f32; padded];
        let mut coef_p = vec![0.0f32; padded];
        for (s, row) in sv.outer_iter().enumerate() {
            for (f, &v) in row.iter().enumerate() {
                sv_blocked[((s / LANES) * n_features + f) * LANES + s % LANES] =
                    (2.0 * gamma * v) as f32;
            }
            sv_sq[s] = (gamma * row.dot(&row)) as f32;
            coef_p[s] = coef[s] as f32;
        }
        Self {
            n_features,
            sv_blocked,
            sv_sq,
            coef: coef_p,
            gamma,
            rho,
        }
    }

    /// Number of features.
    pub(crate) fn n_features(&self) -> usize {
        self.n_features
    }

    /// Decision values of `rows` (row-major, `n_rows x n_features`), in
    /// parallel blocks of rows.
    pub(crate) fn decision_values(&self, rows: &[f64]) -> Vec<f64> {
        let n = self.n_features.max(1);
        let n_rows = rows.len() / n;
        let mut out = vec![0.0; n_rows];
        out.par_chunks_mut(ROW_BLOCK)
            .zip(rows.par_chunks(ROW_BLOCK * n))
            .for_each(|(o, x)| self.sums(x, o));
        for v in &mut out {
            *v -= self.rho;
        }
        out
    }

    /// Sums (before `- rho`) of `rows` into `out`, best variant for this CPU.
    fn sums(&self, rows: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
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

    /// Fill the feature-major tile `xt[f * TILE_ROWS + r]` and
    /// `xx[r] = gamma |x_r|²` (in `f64`, rounded once) for rows
    /// `r0..r0 + rows_here`; the rest of the tile is zero.
    fn fill_tile(
        &self,
        rows: &[f64],
        r0: usize,
        rows_here: usize,
        xt: &mut [f32],
    ) -> [f32; TILE_ROWS] {
        let n = self.n_features;
        xt.iter_mut().for_each(|v| *v = 0.0);
        let mut xx = [0.0f32; TILE_ROWS];
        for (r, x2) in xx.iter_mut().enumerate().take(rows_here) {
            let row = &rows[(r0 + r) * n..(r0 + r + 1) * n];
            for (f, &v) in row.iter().enumerate() {
                xt[f * TILE_ROWS + r] = v as f32;
            }
            *x2 = (self.gamma * row.iter().map(|v| v * v).sum::<f64>()) as f32;
        }
        xx
    }

    /// Blocks of `LANES` support vectors: the block's features, `gamma |s|²`
    /// and coefficients.
    fn blocks(&self) -> impl Iterator<Item = (&[f32], &[f32; LANES], &[f32; LANES])> {
        self.sv_blocked
            .chunks_exact(self.n_features * LANES)
            .zip(self.sv_sq.chunks_exact(LANES))
            .zip(self.coef.chunks_exact(LANES))
            .map(|((b, ss), c)| {
                (
                    b,
                    ss.try_into().expect("LANES values"),
                    c.try_into().expect("LANES values"),
                )
            })
    }

    /// The AVX2+FMA variant, written with intrinsics: the same operations
    /// in the same order as [`sums_generic::<true>`](Self::sums_generic)
    /// (so the same bits, tested), eight lanes per instruction.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[allow(unsafe_code)]
    // Index loops over the tile's rows and halves mirror the scalar variant.
    #[allow(clippy::needless_range_loop)]
    fn sums_avx2(&self, rows: &[f64], out: &mut [f64]) {
        use std::arch::x86_64::{
            __m256, _CMP_LT_OQ, _mm256_add_epi32, _mm256_andnot_ps, _mm256_castps_si256,
            _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_fmadd_ps, _mm256_fnmadd_ps, _mm256_loadu_ps,
            _mm256_max_ps, _mm256_min_ps, _mm256_mul_ps, _mm256_set1_epi32, _mm256_set1_ps,
            _mm256_setzero_ps, _mm256_slli_epi32, _mm256_storeu_ps, _mm256_sub_epi32,
            _mm256_sub_ps,
        };
        // exp_nonpositive_f32::<true>, eight lanes.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        fn exp8(x: __m256) -> __m256 {
            let lim = _mm256_set1_ps(EXP_LOWER_LIMIT);
            let magic = _mm256_set1_ps(ROUND_MAGIC);
            let xc = _mm256_max_ps(x, lim);
            let t = _mm256_fmadd_ps(xc, _mm256_set1_ps(LOG2_E), magic);
            let k = _mm256_sub_ps(t, magic);
            let r = _mm256_fnmadd_ps(
                k,
                _mm256_set1_ps(LN2_LO),
                _mm256_fnmadd_ps(k, _mm256_set1_ps(LN2_HI), xc),
            );
            let mut p = _mm256_set1_ps(1.0 / 5_040.0);
            for c in [
                1.0 / 720.0,
                1.0 / 120.0,
                1.0 / 24.0,
                1.0 / 6.0,
                0.5,
                1.0,
                1.0,
            ] {
                p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(c));
            }
            let biased = _mm256_add_epi32(
                _mm256_sub_epi32(
                    _mm256_castps_si256(t),
                    _mm256_set1_epi32(ROUND_MAGIC.to_bits() as i32),
                ),
                _mm256_set1_epi32(127),
            );
            let scale = _mm256_castsi256_ps(_mm256_slli_epi32::<23>(biased));
            let below = _mm256_cmp_ps::<_CMP_LT_OQ>(x, lim);
            _mm256_andnot_ps(below, _mm256_mul_ps(p, scale))
        }
        /// Eight `f32` from `v[at..at + 8]`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        fn load8(v: &[f32], at: usize) -> __m256 {
            let lanes: &[f32; 8] = v[at..at + 8].try_into().expect("8 values");
            // SAFETY: `lanes` is 8 readable f32s; the load is unaligned.
            unsafe { _mm256_loadu_ps(lanes.as_ptr()) }
        }
        let n = self.n_features;
        let n_rows = out.len();
        let mut xt = vec![0.0f32; n * TILE_ROWS];
        let zero = _mm256_setzero_ps();
        for r0 in (0..n_rows).step_by(TILE_ROWS) {
            let rows_here = TILE_ROWS.min(n_rows - r0);
            let xx = self.fill_tile(rows, r0, rows_here, &mut xt);
            let xxv = [0, 1, 2, 3].map(|r| _mm256_set1_ps(xx[r]));
            // partial[2 r + h]: lanes 8 h .. 8 h + 8 of row r.
            let mut partial = [zero; 2 * TILE_ROWS];
            for (block, ss, c) in self.blocks() {
                let mut acc = [zero; 2 * TILE_ROWS];
                for (f, xf) in xt.chunks_exact(TILE_ROWS).enumerate() {
                    let s0 = load8(block, f * LANES);
                    let s1 = load8(block, f * LANES + 8);
                    for r in 0..TILE_ROWS {
                        let xv = _mm256_set1_ps(xf[r]);
                        acc[2 * r] = _mm256_fmadd_ps(xv, s0, acc[2 * r]);
                        acc[2 * r + 1] = _mm256_fmadd_ps(xv, s1, acc[2 * r + 1]);
                    }
                }
                let ssv = [load8(ss, 0), load8(ss, 8)];
                let cv = [load8(c, 0), load8(c, 8)];
                for r in 0..TILE_ROWS {
                    for h in 0..2 {
                        let i = 2 * r + h;
                        let arg = _mm256_min_ps(
                            _mm256_sub_ps(_mm256_sub_ps(acc[i], xxv[r]), ssv[h]),
                            zero,
                        );
                        partial[i] = _mm256_fmadd_ps(cv[h], exp8(arg), partial[i]);
                    }
                }
            }
            for r in 0..rows_here {
                let mut lanes = [0.0f32; LANES];
                // SAFETY: `lanes` has room for 16 f32s; the stores are unaligned.
                unsafe {
                    _mm256_storeu_ps(lanes.as_mut_ptr(), partial[2 * r]);
                    _mm256_storeu_ps(lanes.as_mut_ptr().add(8), partial[2 * r + 1]);
                }
                out[r0 + r] = lanes.iter().map(|&v| f64::from(v)).sum();
            }
        }
    }

    /// The portable variant (and, with `FMA`, the reference the AVX2
    /// variant reproduces bit for bit).
    // Fixed-length lane loops (not iterators) mirror the SIMD variant.
    #[allow(clippy::needless_range_loop)]
    fn sums_generic<const FMA: bool>(&self, rows: &[f64], out: &mut [f64]) {
        let n = self.n_features;
        let n_rows = out.len();
        let mut xt = vec![0.0f32; n * TILE_ROWS];
        for r0 in (0..n_rows).step_by(TILE_ROWS) {
            let rows_here = TILE_ROWS.min(n_rows - r0);
            let xx = self.fill_tile(rows, r0, rows_here, &mut xt);
            let mut partial = [0.0f32; TILE_ROWS * LANES];
            for (block, ss, c) in self.blocks() {
                // acc[r * LANES + l] = 2 gamma x_r . s_l
                let mut acc = [0.0f32; TILE_ROWS * LANES];
                for (s, xf) in block.chunks_exact(LANES).zip(xt.chunks_exact(TILE_ROWS)) {
                    for r in 0..TILE_ROWS {
                        for l in 0..LANES {
                            acc[r * LANES + l] = madd::<FMA>(xf[r], s[l], acc[r * LANES + l]);
                        }
                    }
                }
                for r in 0..TILE_ROWS {
                    for l in 0..LANES {
                        let i = r * LANES + l;
                        // -gamma |x - s|² = 2 gamma x·s - gamma |x|² - gamma |s|², at most 0.
                        let arg = (acc[i] - xx[r] - ss[l]).min(0.0);
                        let k = exp_nonpositive_f32::<FMA>(arg);
                        partial[i] = madd::<FMA>(c[l], k, partial[i]);
                    }
                }
            }
            for r in 0..rows_here {
                out[r0 + r] = partial[r * LANES..(r + 1) * LANES]
                    .iter()
                    .map(|&v| f64::from(v))
                    .sum();
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use ndarray::Array2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn exp_is_within_two_ulp_of_std() {
        for fma in [false, true] {
            let mut worst = 0.0f64;
            for i in 0..=100_000 {
                let x = -87.0 * (i as f32) / 100_000.0;
                let want = f64::from(x).exp();
                let got = if fma {
                    exp_nonpositive_f32::<true>(x)
                } else {
                    exp_nonpositive_f32::<false>(x)
                };
                worst = worst.max(((f64::from(got) - want) / want).abs());
            }
            assert!(worst < 2.5e-7, "fma {fma}: max relative error {worst}");
        }
        assert_eq!(exp_nonpositive_f32::<false>(0.0), 1.0);
        assert_eq!(exp_nonpositive_f32::<false>(-100.0), 0.0);
        assert_eq!(exp_nonpositive_f32::<false>(f32::NEG_INFINITY), 0.0);
    }

    /// The portable and the AVX2+FMA variants agree with the `f64` sum and
    /// with each other, on sizes that leave partial tiles and blocks.
    #[test]
    fn both_variants_match_the_f64_sum() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n_sv, n, n_rows) = (37, 17, 203);
        let sv = Array2::from_shape_fn((n_sv, n), |_| rng.random_range(-0.6..0.6));
        let coef: Vec<f64> = (0..n_sv).map(|_| rng.random_range(-1.0..1.0)).collect();
        let x: Vec<f64> = (0..n_rows * n)
            .map(|_| rng.random_range(-0.6..0.6))
            .collect();
        let (gamma, rho) = (1.0, 0.3);
        let tables = RbfF32::new(sv.view(), &coef, gamma, rho);
        let exact: Vec<f64> = (0..n_rows)
            .map(|r| {
                (0..n_sv)
                    .map(|s| {
                        let d: f64 = (0..n).map(|f| (x[r * n + f] - sv[[s, f]]).powi(2)).sum();
                        coef[s] * (-gamma * d).exp()
                    })
                    .sum::<f64>()
                    - rho
            })
            .collect();
        let scale: f64 = coef.iter().map(|c| c.abs()).sum();
        let mut portable = vec![0.0; n_rows];
        tables.sums_generic::<false>(&x, &mut portable);
        portable.iter_mut().for_each(|v| *v -= rho);
        let dispatched = tables.decision_values(&x);
        let mut spread = 0.0f64;
        for ((e, p), d) in exact.iter().zip(&portable).zip(&dispatched) {
            assert!((e - p).abs() < 2e-6 * scale, "exact {e} vs portable {p}");
            assert!((e - d).abs() < 2e-6 * scale, "exact {e} vs dispatched {d}");
            spread = spread.max((e - p).abs());
        }
        // Single precision is visible (the test would not see a wrong path
        // that silently fell back to f64 otherwise)...
        assert!(spread > 0.0);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            let mut avx2 = vec![0.0; n_rows];
            // SAFETY: AVX2 and FMA are present (checked just above).
            #[allow(unsafe_code)]
            unsafe {
                tables.sums_avx2(&x, &mut avx2);
            }
            for (a, p) in avx2.iter().zip(&portable) {
                assert!(
                    (a - rho - p).abs() < 1e-6 * scale,
                    "avx2 {a} vs portable {p}"
                );
            }
            // The intrinsics reproduce the fused scalar reference exactly.
            let mut fused = vec![0.0; n_rows];
            tables.sums_generic::<true>(&x, &mut fused);
            for (a, f) in avx2.iter().zip(&fused) {
                assert_eq!(a.to_bits(), f.to_bits(), "avx2 {a} vs fused reference {f}");
            }
            // ...and the dispatched path is the AVX2 one, bit for bit.
            for (a, d) in avx2.iter().zip(&dispatched) {
                assert_eq!((a - rho).to_bits(), d.to_bits());
            }
        }
    }

    /// Far-away rows give `-rho` exactly (every kernel value underflows to 0).
    #[test]
    fn distant_rows_give_minus_rho() {
        let sv = Array2::from_shape_fn((3, 2), |(i, j)| (i + j) as f64 * 0.1);
        let tables = RbfF32::new(sv.view(), &[1.0, -0.5, 0.25], 2.0, 0.125);
        let d = tables.decision_values(&[100.0, -100.0, 0.1, 0.1]);
        assert_eq!(d[0], -0.125);
        let near: f64 = [(1.0, 0.01), (-0.5, 0.01), (0.25, 0.05)]
            .iter()
            .map(|&(c, d2): &(f64, f64)| c * (-2.0 * d2).exp())
            .sum::<f64>()
            - 0.125;
        assert!((d[1] - near).abs() < 1e-6, "{} vs {near}", d[1]);
    }
}
