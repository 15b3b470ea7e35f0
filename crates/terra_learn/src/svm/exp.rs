//! A branch-free, auto-vectorizable `exp` for the RBF kernel.
//!
//! `std`'s `exp` is a scalar libm call; the RBF prediction loop evaluates one
//! exponential per (point, support vector) pair, so it must vectorize. This
//! is Cody–Waite range reduction `x = k ln 2 + r`, `|r| <= ln2 / 2`, a
//! degree-13 Taylor polynomial for `exp(r)` (truncation error < 1e-17
//! relative) and `2^k` assembled from the exponent bits. Measured maximum
//! relative error against `f64::exp` on [-708, 0]: a few ulp (see tests).

/// 1.5 * 2^52: adding it rounds a double of magnitude < 2^51 to an integer
/// and leaves that integer in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split in a high part with trailing zero bits (so `k * LN2_HI` is
/// exact for |k| < 2^11) and the remainder (fdlibm's constants).
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// Below this the result would be subnormal; we return 0 there (an absolute
/// error below 3e-308, far under any decision-value tolerance).
pub(crate) const EXP_LOWER_LIMIT: f64 = -708.0;

/// `exp(x)` for `x <= 0` (larger `x` is clamped to 0 by the caller's domain:
/// the RBF argument `-gamma |x-s|²` is never positive).
#[cfg(test)]
fn exp_nonpositive(x: f64) -> f64 {
    exp_nonpositive_with::<false>(x)
}

/// `a * b + c`, fused when `FMA` (only use `FMA = true` inside functions
/// compiled with the `fma` target feature: elsewhere `mul_add` is a slow
/// libm call).
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// [`exp_nonpositive`], with fused multiply-adds when `FMA`.
#[inline(always)]
pub(crate) fn exp_nonpositive_with<const FMA: bool>(x: f64) -> f64 {
    let xc = if x < EXP_LOWER_LIMIT {
        EXP_LOWER_LIMIT
    } else {
        x
    };
    let t = xc * LOG2_E + ROUND_MAGIC;
    let k = t - ROUND_MAGIC;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    // Horner form of sum_{n=0}^{13} r^n / n!.
    let mut p = 1.0 / 6_227_020_800.0;
    p = madd::<FMA>(p, r, 1.0 / 479_001_600.0);
    p = madd::<FMA>(p, r, 1.0 / 39_916_800.0);
    p = madd::<FMA>(p, r, 1.0 / 3_628_800.0);
    p = madd::<FMA>(p, r, 1.0 / 362_880.0);
    p = madd::<FMA>(p, r, 1.0 / 40_320.0);
    p = madd::<FMA>(p, r, 1.0 / 5_040.0);
    p = madd::<FMA>(p, r, 1.0 / 720.0);
    p = madd::<FMA>(p, r, 1.0 / 120.0);
    p = madd::<FMA>(p, r, 1.0 / 24.0);
    p = madd::<FMA>(p, r, 1.0 / 6.0);
    p = madd::<FMA>(p, r, 0.5);
    p = madd::<FMA>(p, r, 1.0);
    p = madd::<FMA>(p, r, 1.0);
    // k is in [-1022, 0], so the biased exponent k + 1023 is in [1, 1023].
    let biased = t
        .to_bits()
        .wrapping_sub(ROUND_MAGIC.to_bits())
        .wrapping_add(1023);
    let scale = f64::from_bits(biased << 52);
    if x < EXP_LOWER_LIMIT { 0.0 } else { p * scale }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn matches_std_exp_on_a_grid() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -708.0 * (i as f64) / 200_000.0;
            let want = x.exp();
            let got = exp_nonpositive(x);
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 1e-15, "max relative error {worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-800.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
        // The fused variant (software fma here) agrees as closely.
        for i in 0..=1000 {
            let x = -700.0 * f64::from(i) / 1000.0;
            let want = x.exp();
            assert!(((exp_nonpositive_with::<true>(x) - want) / want).abs() < 1e-15);
        }
    }

    proptest! {
        #[test]
        fn relative_error_is_tiny(x in -708.0f64..0.0) {
            let want = x.exp();
            prop_assert!(((exp_nonpositive(x) - want) / want).abs() < 1e-15);
        }
    }
}
