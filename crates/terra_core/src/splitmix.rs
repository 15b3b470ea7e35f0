//! SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014): a tiny deterministic generator and bit mixer.
//!
//! terralearn's modelled randomness (sensor noise, SVM folds, k-means
//! starts) is seeded ChaCha from `rand_chacha`. SplitMix64 is for numbers
//! that must be reproduced bit for bit somewhere else: the benchmark data
//! that the Python reference scripts (`benches/reference/*.py`) regenerate
//! with the same three lines, per-patch seeds derived from a seed, a time
//! and a cell, and test schedules.
//!
//! ```
//! use terra_core::splitmix::{SplitMix64, mix};
//! let mut g = SplitMix64::new(7);
//! let first = g.next_u64();
//! assert_eq!(first, mix(7));
//! let u = g.uniform();
//! assert!((0.0..1.0).contains(&u));
//! ```

/// The increment of the state per draw (2^64 / golden ratio, odd).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// One SplitMix64 output from state `x`: `x + GAMMA`, then the finalizer
/// (two xor-shift-multiplies and a final xor-shift). Also a good 64-bit
/// hash of `x`.
pub fn mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The SplitMix64 generator: `next_u64` returns [`mix`] of the state and
/// advances it by [`GAMMA`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output is `mix(seed)`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let z = mix(self.state);
        self.state = self.state.wrapping_add(GAMMA);
        z
    }

    /// Uniform in `[0, 1)`: the top 53 bits of the next output over 2^53.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Standard normal by Box–Muller, one value per pair of uniforms
    /// (`sqrt(-2 ln(1 - u1)) cos(2 pi u2)`).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_reference_sequence() {
        // splitmix64.c (Vigna) seeded with 0: its first three outputs.
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn uniform_and_normal_are_in_range() {
        let mut g = SplitMix64::new(42);
        let n = 20_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let u = g.uniform();
            assert!((0.0..1.0).contains(&u));
            let z = g.normal();
            sum += z;
            sum2 += z * z;
        }
        let mean = sum / f64::from(n);
        let var = sum2 / f64::from(n) - mean * mean;
        assert!(
            mean.abs() < 0.05 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
