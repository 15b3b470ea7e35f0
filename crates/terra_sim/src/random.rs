//! Seeded randomness: independent, named ChaCha streams from one `u64` seed,
//! and smooth value noise for height fields.
//!
//! **Invariant:** every random draw in the simulator comes from a
//! [`stream`] of the scenario seed, so the same scenario and seed give the
//! same bytes regardless of thread count or scheduling (parallel work takes
//! one stream per work item, never a shared generator).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The generator used everywhere.
pub type SimRng = ChaCha8Rng;

/// SplitMix64 finaliser: a bijective mixer of 64-bit words.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a hash of a stream name (stable across platforms and versions).
fn fnv1a(name: &str) -> u64 {
    name.bytes().fold(0xCBF2_9CE4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3)
    })
}

/// An independent generator for the named purpose and index.
pub fn stream(seed: u64, name: &str, index: u64) -> SimRng {
    SimRng::seed_from_u64(mix64(mix64(seed ^ fnv1a(name)).wrapping_add(index)))
}

/// One standard normal draw.
pub(crate) fn normal(rng: &mut SimRng) -> f64 {
    StandardNormal.sample(rng)
}

/// Uniform in `[lo, hi)`.
pub(crate) fn uniform(rng: &mut SimRng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Smooth 2-D value noise with unit standard deviation (approximately) and
/// correlation length `wavelength_m`, evaluated lazily from a lattice of
/// seeded Gaussian values with C1 (smoothstep) interpolation.
#[derive(Debug, Clone)]
pub(crate) struct ValueNoise {
    lattice: Vec<f64>,
    nx: usize,
    ny: usize,
    origin_m: [f64; 2],
    spacing_m: f64,
}

impl ValueNoise {
    /// Noise covering `[x0, x0 + len_x] x [y0, y0 + len_y]`.
    pub(crate) fn new(
        rng: &mut SimRng,
        origin_m: [f64; 2],
        extent_m: [f64; 2],
        wavelength_m: f64,
    ) -> Self {
        let spacing_m = wavelength_m.max(1e-3);
        let nx = (extent_m[0] / spacing_m).ceil() as usize + 3;
        let ny = (extent_m[1] / spacing_m).ceil() as usize + 3;
        // Smoothstep interpolation of unit-variance lattice values loses
        // variance; 1/0.6 approximately restores it.
        let lattice = (0..nx * ny).map(|_| normal(rng) / 0.6f64.sqrt()).collect();
        ValueNoise {
            lattice,
            nx,
            ny,
            origin_m,
            spacing_m,
        }
    }

    /// The noise at world `(x, y)`; clamps outside the covered area.
    pub(crate) fn at(&self, x_m: f64, y_m: f64) -> f64 {
        let fx =
            ((x_m - self.origin_m[0]) / self.spacing_m).clamp(0.0, (self.nx - 2) as f64 - 1e-9);
        let fy =
            ((y_m - self.origin_m[1]) / self.spacing_m).clamp(0.0, (self.ny - 2) as f64 - 1e-9);
        let (i, j) = (fx as usize, fy as usize);
        let (tx, ty) = (smooth(fx - i as f64), smooth(fy - j as f64));
        let v = |a: usize, b: usize| self.lattice[a * self.ny + b];
        let top = v(i, j) * (1.0 - ty) + v(i, j + 1) * ty;
        let bottom = v(i + 1, j) * (1.0 - ty) + v(i + 1, j + 1) * ty;
        top * (1.0 - tx) + bottom * tx
    }
}

fn smooth(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// A first-order (Ornstein-Uhlenbeck) coloured-noise process with unit
/// stationary standard deviation and correlation time `tau_s`.
#[derive(Debug, Clone)]
pub(crate) struct OrnsteinUhlenbeck {
    value: f64,
}

impl OrnsteinUhlenbeck {
    pub(crate) fn new(rng: &mut SimRng) -> Self {
        OrnsteinUhlenbeck { value: normal(rng) }
    }

    /// Advance by `dt_s` and return the new value.
    pub(crate) fn step(&mut self, rng: &mut SimRng, dt_s: f64, tau_s: f64) -> f64 {
        let a = (-dt_s / tau_s.max(1e-6)).exp();
        self.value = a * self.value + (1.0 - a * a).sqrt() * normal(rng);
        self.value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(1, "x", 0).random();
        let b: u64 = stream(1, "x", 0).random();
        let c: u64 = stream(1, "x", 1).random();
        let d: u64 = stream(1, "y", 0).random();
        let e: u64 = stream(2, "x", 0).random();
        assert_eq!(a, b);
        assert!(a != c && a != d && a != e);
    }

    #[test]
    fn value_noise_has_roughly_unit_spread() {
        let mut rng = stream(3, "noise", 0);
        let n = ValueNoise::new(&mut rng, [0.0, 0.0], [50.0, 50.0], 1.0);
        let vals: Vec<f64> = (0..2500)
            .map(|k| n.at((k % 50) as f64 + 0.37, (k / 50) as f64 + 0.61))
            .collect();
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64).sqrt();
        assert!(
            mean.abs() < 0.15 && (0.6..1.4).contains(&sd),
            "mean {mean} sd {sd}"
        );
    }
}
