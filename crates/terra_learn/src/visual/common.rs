//! Shared pieces of the visual learners: sensing modes, feature scaling,
//! seeded subsampling, input validation, patch gathering.

use std::collections::HashSet;
use std::ops::Range;

use ndarray::{Array2, ArrayView2};
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use terra_core::appearance::{FULL_DIM, PatchAppearance, columns};

use super::error::{Result, VisualError};

/// A sensing mode of 3.1.2.1: its columns in the 17-element row of
/// [`terra_core::appearance`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// `[sin hue, cos hue, saturation, value]` per pixel (3.1.2.1.1).
    Color,
    /// 9 wavelet texture features per pixel (3.1.2.1.2).
    Texture,
    /// `[slope rad, plane residual m², height variance m², height range m]`
    /// per patch (3.1.2.1.3).
    Geometry,
}

impl Mode {
    /// The three modes in column order.
    pub const ALL: [Mode; 3] = [Mode::Color, Mode::Texture, Mode::Geometry];

    /// Column range inside a 17-element row.
    pub fn columns(self) -> Range<usize> {
        match self {
            Mode::Color => columns::COLOR,
            Mode::Texture => columns::TEXTURE,
            Mode::Geometry => columns::GEOMETRY,
        }
    }

    /// Number of features of the mode.
    pub fn dim(self) -> usize {
        self.columns().len()
    }

    /// Lower-case name (`"color"`, `"texture"`, `"geometry"`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::Color => "color",
            Mode::Texture => "texture",
            Mode::Geometry => "geometry",
        }
    }

    /// Index 0, 1, 2 in [`Mode::ALL`].
    pub fn index(self) -> usize {
        match self {
            Mode::Color => 0,
            Mode::Texture => 1,
            Mode::Geometry => 2,
        }
    }
}

/// A set of sensing modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ModeSet {
    /// Color.
    pub color: bool,
    /// Texture.
    pub texture: bool,
    /// Geometry.
    pub geometry: bool,
}

impl ModeSet {
    /// Color, texture and geometry (the thesis's classifier).
    pub const ALL: ModeSet = ModeSet {
        color: true,
        texture: true,
        geometry: true,
    };
    /// Color alone (Table 3-1's first row).
    pub const COLOR_ONLY: ModeSet = ModeSet {
        color: true,
        texture: false,
        geometry: false,
    };
    /// Texture alone.
    pub const TEXTURE_ONLY: ModeSet = ModeSet {
        color: false,
        texture: true,
        geometry: false,
    };
    /// Geometry alone.
    pub const GEOMETRY_ONLY: ModeSet = ModeSet {
        color: false,
        texture: false,
        geometry: true,
    };
    /// The per-pixel modes: color and texture.
    pub const PIXEL: ModeSet = ModeSet {
        color: true,
        texture: true,
        geometry: false,
    };
    /// No mode.
    pub const NONE: ModeSet = ModeSet {
        color: false,
        texture: false,
        geometry: false,
    };

    /// Whether `mode` is in the set.
    pub fn contains(self, mode: Mode) -> bool {
        match mode {
            Mode::Color => self.color,
            Mode::Texture => self.texture,
            Mode::Geometry => self.geometry,
        }
    }

    /// The set with `mode` added.
    pub fn with(mut self, mode: Mode) -> ModeSet {
        match mode {
            Mode::Color => self.color = true,
            Mode::Texture => self.texture = true,
            Mode::Geometry => self.geometry = true,
        }
        self
    }

    /// The set with `mode` removed.
    pub fn without(mut self, mode: Mode) -> ModeSet {
        match mode {
            Mode::Color => self.color = false,
            Mode::Texture => self.texture = false,
            Mode::Geometry => self.geometry = false,
        }
        self
    }

    /// The modes in the set, in column order.
    pub fn modes(self) -> impl Iterator<Item = Mode> {
        Mode::ALL.into_iter().filter(move |&m| self.contains(m))
    }

    /// Whether no mode is in the set.
    pub fn is_empty(self) -> bool {
        !(self.color || self.texture || self.geometry)
    }

    /// Number of modes in the set.
    pub fn len(self) -> usize {
        self.modes().count()
    }

    /// Modes in both sets.
    pub fn intersection(self, other: ModeSet) -> ModeSet {
        ModeSet {
            color: self.color && other.color,
            texture: self.texture && other.texture,
            geometry: self.geometry && other.geometry,
        }
    }
}

/// Per-column standardisation `(x - mean) / scale`, fitted on training data
/// and stored in the model so that prediction scales identically.
///
/// The thesis's RBF `gamma = 1` and linear `C = 10` presume features of
/// comparable scale, which ours are not (a plane residual in m² is ~1e-4, a
/// hue sine ~1), so by default every learner standardises each column to
/// zero mean and unit variance on its training rows. A column with
/// (near-)zero spread keeps scale 1.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureScaling {
    /// Column means of the training rows.
    pub mean: Vec<f64>,
    /// Column standard deviations of the training rows (1 where < 1e-12).
    pub scale: Vec<f64>,
}

/// Smallest standard deviation treated as spread.
const MIN_SCALE: f64 = 1e-12;

impl FeatureScaling {
    /// The identity scaling of `dim` columns.
    pub fn identity(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            scale: vec![1.0; dim],
        }
    }

    /// Means and standard deviations of the columns of `x` (identity for an
    /// empty `x`).
    pub fn fit(x: ArrayView2<'_, f64>) -> Self {
        let n = x.nrows();
        let dim = x.ncols();
        if n == 0 {
            return Self::identity(dim);
        }
        let mut mean = vec![0.0; dim];
        for row in x.outer_iter() {
            for (m, &v) in mean.iter_mut().zip(row.iter()) {
                *m += v;
            }
        }
        for m in &mut mean {
            *m /= n as f64;
        }
        let mut var = vec![0.0; dim];
        for row in x.outer_iter() {
            for ((s, &v), &m) in var.iter_mut().zip(row.iter()).zip(mean.iter()) {
                *s += (v - m) * (v - m);
            }
        }
        let scale = var
            .iter()
            .map(|&s| {
                let sd = (s / n as f64).sqrt();
                if sd > MIN_SCALE { sd } else { 1.0 }
            })
            .collect();
        Self { mean, scale }
    }

    /// Zero mean and variance `1 / d` per column (`d` = number of columns):
    /// unit *total* variance, so two random training rows are at a mean
    /// squared distance of 2 whatever `d` is. This is the regime the RBF
    /// detectors' `gamma = 1` presumes (features in about a unit range, as
    /// the thesis's raw color features are; the same as unit variance with
    /// LIBSVM's default `gamma = 1 / d`). Per-column unit variance would make
    /// `gamma = 1` a `d` times narrower kernel: on our 17-element test data
    /// 97 % of the training rows became support vectors and the detector,
    /// at its own threshold, flagged only 13 % of novel pixels.
    pub fn fit_unit_total_variance(x: ArrayView2<'_, f64>) -> Self {
        let mut s = Self::fit(x);
        let root_d = (s.dim() as f64).sqrt();
        for v in &mut s.scale {
            *v *= root_d;
        }
        s
    }

    /// Scaling fitted on `x` when `standardize`, else the identity.
    pub(crate) fn fit_or_identity(x: ArrayView2<'_, f64>, standardize: bool) -> Self {
        if standardize {
            Self::fit(x)
        } else {
            Self::identity(x.ncols())
        }
    }

    /// [`fit_unit_total_variance`](Self::fit_unit_total_variance) on `x`
    /// when `standardize`, else the identity.
    pub(crate) fn fit_total_or_identity(x: ArrayView2<'_, f64>, standardize: bool) -> Self {
        if standardize {
            Self::fit_unit_total_variance(x)
        } else {
            Self::identity(x.ncols())
        }
    }

    /// Number of columns.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Scale `x` in place.
    ///
    /// # Panics
    /// If `x` has a different number of columns (a bug in the caller).
    pub fn apply_in_place(&self, x: &mut Array2<f64>) {
        assert_eq!(x.ncols(), self.dim(), "scaling width");
        let inv: Vec<f64> = self.scale.iter().map(|s| 1.0 / s).collect();
        for mut row in x.outer_iter_mut() {
            for ((v, &m), &s) in row.iter_mut().zip(self.mean.iter()).zip(inv.iter()) {
                *v = (*v - m) * s;
            }
        }
    }

    /// A scaled copy of `x`.
    pub fn apply(&self, x: ArrayView2<'_, f64>) -> Array2<f64> {
        let mut out = x.to_owned();
        self.apply_in_place(&mut out);
        out
    }
}

/// SplitMix64 finaliser: derive independent seeds from one seed and a tag.
pub(crate) fn derive_seed(seed: u64, tag: u64) -> u64 {
    let mut z = seed ^ tag.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seeded generator for stream `tag` of `seed`.
pub(crate) fn rng_for(seed: u64, tag: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(seed, tag))
}

/// At most `max` of `items`, chosen uniformly without replacement with a
/// seeded generator, returned in their original order.
pub(crate) fn subsample<T: Copy>(items: &[T], max: usize, rng: &mut ChaCha8Rng) -> Vec<T> {
    if items.len() <= max {
        return items.to_vec();
    }
    let mut picked = sample(rng, items.len(), max).into_vec();
    picked.sort_unstable();
    picked.into_iter().map(|i| items[i]).collect()
}

/// Seed of the vote subsample of one patch: a function of the learner's
/// seed and of the patch's identity (index and frame time) only, so a patch
/// gets the same pixels alone or in any batch.
pub(crate) fn patch_seed(seed: u64, patch: &PatchAppearance) -> u64 {
    let id = (u64::from(patch.patch.forward as u32) << 32) | u64::from(patch.patch.right as u32);
    derive_seed(derive_seed(seed, id), patch.time.as_nanos() as u64)
}

/// Name of a patch in error messages.
pub(crate) fn patch_name(i: usize, patch: &PatchAppearance) -> String {
    format!(
        "patch {i} (forward {}, right {})",
        patch.patch.forward, patch.patch.right
    )
}

/// Check `rows` has `expected` columns and finite values in `cols`.
pub(crate) fn check_rows(
    input: &str,
    rows: ArrayView2<'_, f64>,
    expected: usize,
    cols: &[Range<usize>],
) -> Result<()> {
    if rows.ncols() != expected {
        return Err(VisualError::WrongColumns {
            input: input.to_string(),
            expected,
            got: rows.ncols(),
        });
    }
    for (r, row) in rows.outer_iter().enumerate() {
        for range in cols {
            for c in range.clone() {
                let value = row[c];
                if !value.is_finite() {
                    return Err(VisualError::NonFinite {
                        input: input.to_string(),
                        row: r,
                        column: c,
                        value,
                    });
                }
            }
        }
    }
    Ok(())
}

/// Check every patch is finite.
pub(crate) fn check_patches(patches: &[PatchAppearance]) -> Result<()> {
    for (i, p) in patches.iter().enumerate() {
        if !p.is_valid() {
            return Err(VisualError::InvalidPatch {
                input: patch_name(i, p),
            });
        }
    }
    Ok(())
}

/// Rows `indices` of `rows`, columns `cols`, as a new matrix.
pub(crate) fn gather(
    rows: ArrayView2<'_, f64>,
    indices: &[usize],
    cols: Range<usize>,
) -> Array2<f64> {
    let mut out = Array2::zeros((indices.len(), cols.len()));
    for (dst, &i) in out.outer_iter_mut().zip(indices) {
        let src = rows.row(i);
        for (d, c) in dst.into_iter().zip(cols.clone()) {
            *d = src[c];
        }
    }
    out
}

/// Indices of `indices` whose geometry columns are distinct (first
/// occurrence kept): the 17-element rows repeat a patch's geometry on every
/// pixel, so deduplication turns per-pixel geometry rows back into per-patch
/// rows.
pub(crate) fn distinct_geometry(rows: ArrayView2<'_, f64>, indices: &[usize]) -> Vec<usize> {
    let mut seen = HashSet::new();
    indices
        .iter()
        .copied()
        .filter(|&i| {
            let key: Vec<u64> = columns::GEOMETRY.map(|c| rows[[i, c]].to_bits()).collect();
            seen.insert(key)
        })
        .collect()
}

/// Columns of `mode` from `rows` that are either `mode.dim()` or
/// [`FULL_DIM`] wide.
pub(crate) fn mode_columns(
    input: &str,
    mode: Mode,
    rows: ArrayView2<'_, f64>,
) -> Result<Array2<f64>> {
    let cols = if rows.ncols() == FULL_DIM {
        mode.columns()
    } else if rows.ncols() == mode.dim() {
        0..mode.dim()
    } else {
        return Err(VisualError::WrongColumns {
            input: format!(
                "{input} ({} mode: {} or {FULL_DIM} columns)",
                mode.name(),
                mode.dim()
            ),
            expected: mode.dim(),
            got: rows.ncols(),
        });
    };
    check_rows(input, rows, rows.ncols(), std::slice::from_ref(&cols))?;
    let all: Vec<usize> = (0..rows.nrows()).collect();
    Ok(gather(rows, &all, cols))
}

/// Validate a positive finite parameter.
pub(crate) fn positive(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(VisualError::InvalidParameter {
            name,
            message: format!("must be finite and > 0, got {v}"),
        })
    }
}

/// Validate a count of at least `min`.
pub(crate) fn at_least(name: &'static str, v: usize, min: usize) -> Result<()> {
    if v >= min {
        Ok(())
    } else {
        Err(VisualError::InvalidParameter {
            name,
            message: format!("must be >= {min}, got {v}"),
        })
    }
}

/// The order statistic `values[n / 2]` (sorted in place; non-empty,
/// NaN-free input): the `n / 2`-th smallest of `n` values is below a
/// threshold exactly when a strict majority of the values is, so a patch is
/// novel by the majority vote of eq. 3-39 at decision threshold `t` exactly
/// when this statistic is below `t`.
pub(crate) fn vote_statistic(values: &mut [f64]) -> f64 {
    values.sort_unstable_by(f64::total_cmp);
    values[values.len() / 2]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn scaling_standardises_and_keeps_constant_columns() {
        let x = array![[1.0, 5.0], [3.0, 5.0]];
        let s = FeatureScaling::fit(x.view());
        assert_eq!(s.mean, vec![2.0, 5.0]);
        assert_eq!(s.scale, vec![1.0, 1.0]);
        let y = s.apply(x.view());
        assert_eq!(y, array![[-1.0, 0.0], [1.0, 0.0]]);
    }

    #[test]
    fn subsample_is_seeded_and_ordered() {
        let items: Vec<usize> = (0..100).collect();
        let a = subsample(&items, 10, &mut rng_for(3, 1));
        let b = subsample(&items, 10, &mut rng_for(3, 1));
        let c = subsample(&items, 10, &mut rng_for(4, 1));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(subsample(&items[..5], 10, &mut rng_for(3, 1)).len(), 5);
    }

    #[test]
    fn vote_statistic_is_below_zero_exactly_for_a_strict_majority() {
        // 2 of 4 below zero: no strict majority.
        assert!(vote_statistic(&mut [-1.0, -2.0, 3.0, 4.0]) >= 0.0);
        // 3 of 4 below zero.
        assert!(vote_statistic(&mut [-1.0, -2.0, -3.0, 4.0]) < 0.0);
        // 2 of 3.
        assert!(vote_statistic(&mut [-1.0, 2.0, -3.0]) < 0.0);
        assert_eq!(vote_statistic(&mut [5.0]), 5.0);
    }
}
