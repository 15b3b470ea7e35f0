//! Remote training memory (thesis 5.1.2.4.2): what the stereo pair saw of
//! each patch, kept until the wheel reaches it.
//!
//! "Color, visual texture, and geometry features associated with a given
//! terrain patch, located at position (x,y) are stored in memory after
//! being observed by the forward-looking stereo cameras at time t0. When,
//! at a later time t1, the rover reaches position (x,y), it uses
//! proprioceptive sensors to identify the terrain class C associated with
//! terrain patch P. The proprioceptively identified terrain class C, and
//! the remotely sensed visual features … are then used to train the visual
//! terrain classifier."
//!
//! ## Which views are kept
//! A patch is seen in many frames as the rover approaches it, at ranges
//! from the camera's limit down to about a metre. The thesis does not say
//! which view it recalls. The classifier and the novelty detector are
//! then *tested* on patches at every range (the map is built from 1–8 m),
//! and appearance changes with range: texture loses its fine scale, colour
//! its contrast. Training only on the nearest view trains on what the
//! classifier is least often tested on, and a far patch of a known class
//! then looks novel. So the memory keeps **one view per range bin** of
//! each patch ([`MemoryConfig::range_bin_width_m`],
//! [`MemoryConfig::range_bins`]; default three bins, 0–2.5, 2.5–5 and
//! beyond 5 m) and [`AppearanceMemory::recall_all`] returns all of them, so
//! a labelled patch trains on how it looked near *and* far.
//! [`MemoryConfig::single_view`] (one bin) is the earlier behaviour.
//!
//! Within a bin, by default ([`KeepPolicy::Nearest`]), the view with the
//! **smallest mean range** is kept, because
//! * stereo range error grows with the square of the distance, so the
//!   nearest view has the best geometry features and the best pixel-to-patch
//!   assignment;
//! * the rover drives towards the patch, so the nearest view is normally
//!   also the latest one: the least odometry drift accumulates between
//!   frame time t0 and label time t1 (see below; a far bin's view is older
//!   and carries more drift — the price of training on far appearance);
//! * it has the most pixels.
//!
//! A view with geometry features (≥ 3 range points) always beats one
//! without, since only views with geometry give 17-element training rows.
//! [`KeepPolicy::Latest`] (the latest view within
//! [`MemoryConfig::max_range_m`]) is the alternative, for illumination that
//! changes over a traverse. Views beyond `max_range_m` are never stored.
//!
//! ## Bounded memory
//! A stored view keeps at most [`MemoryConfig::max_pixels_per_patch`]
//! pixels (an even, deterministic subsample); at most `range_bins` views
//! per patch, so memory is proportional to the mapped area, never to the
//! number of frames. The default cap, 400, is what one patch can
//! contribute to a class of the training buffer at most (footnote 27).
//!
//! ## Registration and pose drift
//! The stored view's [`PatchIndex`] was computed by the producer from the
//! **pose estimate at frame time t0**; the label's patch index is computed
//! from the **pose estimate at label time t1**. Odometry drifts between the
//! two (wheel slip), so [`AppearanceMemory::recall`] of the label's patch
//! may return the appearance of a neighbouring true patch. That mismatch is
//! the registration error the thesis accepts ("relies heavily on the
//! accuracy of stereo processing and rover position estimation"). The
//! memory uses no true pose; evaluation code measures the effect.

use std::collections::BTreeMap;

use terra_core::appearance::PatchAppearance;
use terra_core::grid::PatchIndex;

use crate::{MapError, Result};

/// Default pixel cap per stored patch view (= footnote 27's 400).
pub const DEFAULT_MAX_PIXELS_PER_PATCH: usize = 400;

/// Default width of a range bin, m (three bins: 0–2.5, 2.5–5, beyond 5 m).
pub const DEFAULT_RANGE_BIN_WIDTH_M: f64 = 2.5;

/// Default number of range bins (views kept per patch).
pub const DEFAULT_RANGE_BINS: usize = 3;

/// Which view of a patch seen in several frames is kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KeepPolicy {
    /// Per range bin, the view with the smallest mean range (ties: the
    /// later view).
    #[default]
    Nearest,
    /// Per range bin, the latest view.
    Latest,
}

/// Configuration of an [`AppearanceMemory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryConfig {
    /// At most this many pixels are kept per patch view (per range bin).
    pub max_pixels_per_patch: usize,
    /// Which view to keep.
    pub keep: KeepPolicy,
    /// Views whose mean range exceeds this are not stored, metres
    /// (`f64::INFINITY`: no limit).
    pub max_range_m: f64,
    /// Width of a range bin, m: a view of mean range `r` is in bin
    /// `min(floor(r / width), range_bins - 1)`.
    pub range_bin_width_m: f64,
    /// Number of range bins = views kept per patch (1: one view per patch).
    pub range_bins: usize,
}

impl Default for MemoryConfig {
    fn default() -> Self {
        MemoryConfig {
            max_pixels_per_patch: DEFAULT_MAX_PIXELS_PER_PATCH,
            keep: KeepPolicy::Nearest,
            max_range_m: f64::INFINITY,
            range_bin_width_m: DEFAULT_RANGE_BIN_WIDTH_M,
            range_bins: DEFAULT_RANGE_BINS,
        }
    }
}

impl MemoryConfig {
    /// One view per patch (a single range bin): the nearest (or latest)
    /// view of all.
    pub fn single_view() -> Self {
        MemoryConfig {
            range_bins: 1,
            ..MemoryConfig::default()
        }
    }

    /// The range bin of a view at `mean_range_m` (see
    /// [`MemoryConfig::range_bin_width_m`]).
    pub fn range_bin(&self, mean_range_m: f64) -> usize {
        let last = self.range_bins.saturating_sub(1);
        let b = (mean_range_m / self.range_bin_width_m).floor();
        // Invariant: b >= 0 (ranges are checked non-negative); saturating cast.
        if b >= last as f64 {
            last
        } else {
            b.max(0.0) as usize
        }
    }
}

/// What [`AppearanceMemory::store`] did with a view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StoreOutcome {
    /// First view of the patch in its range bin.
    New,
    /// Replaced the stored view of the range bin.
    Replaced,
    /// The stored view of the range bin was better; the new one was dropped.
    KeptStored,
    /// Beyond [`MemoryConfig::max_range_m`] or without pixels: not stored.
    NotStored,
}

/// What [`AppearanceMemory::store_frame`] did with one frame's views.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StoreReport {
    /// Views stored in a range bin of a patch for the first time.
    pub new: usize,
    /// Views that replaced a stored view of the same range bin.
    pub replaced: usize,
    /// Views dropped because the stored view was better.
    pub kept_stored: usize,
    /// Views not stored (beyond range limit or no pixels).
    pub not_stored: usize,
    /// Views rejected as invalid, with the reason (partial failure, reported).
    pub rejected: Vec<MapError>,
}

/// Up to one stored view per range bin of each patch (see the module docs
/// for which ones).
///
/// # Example
/// ```
/// use terra_core::{appearance::PatchAppearance, grid::PatchIndex, Timestamp};
/// use terra_map::memory::{AppearanceMemory, MemoryConfig};
/// let patch = PatchIndex { forward: 20, right: -1 };
/// let view = |t: f64, range_m: f64| PatchAppearance {
///     patch,
///     time: Timestamp::from_secs_f64(t),
///     pixels: vec![[0.0; 13]; 1000],
///     geometry: Some([0.0; 4]),
///     mean_range_m: range_m,
/// };
/// let mut memory = AppearanceMemory::new(MemoryConfig::default())?;
/// memory.store(view(0.0, 6.0))?; // bin beyond 5 m
/// memory.store(view(1.5, 3.0))?; // bin 2.5-5 m
/// memory.store(view(2.0, 2.6))?; // nearer in the same bin: replaces
/// memory.store(view(3.0, 4.0))?; // farther in the same bin: dropped
/// memory.store(view(4.0, 1.2))?; // bin 0-2.5 m
/// let ranges: Vec<f64> = memory.recall_all(patch).iter().map(|v| v.mean_range_m).collect();
/// assert_eq!(ranges, [1.2, 2.6, 6.0]);
/// let nearest = memory.recall(patch).expect("stored");
/// assert_eq!(nearest.mean_range_m, 1.2);
/// assert_eq!(nearest.pixel_count(), 400); // pixel cap per view
/// # Ok::<(), terra_map::MapError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct AppearanceMemory {
    config: MemoryConfig,
    /// Per patch, its views in range-bin order (at most one per bin).
    views: BTreeMap<PatchIndex, Vec<(usize, PatchAppearance)>>,
}

impl AppearanceMemory {
    /// An empty memory.
    ///
    /// # Errors
    /// [`MapError::InvalidConfig`] if the pixel cap or the number of range
    /// bins is 0, or the range limit or bin width is NaN or not positive.
    pub fn new(config: MemoryConfig) -> Result<Self> {
        if config.range_bins == 0 {
            return Err(MapError::InvalidConfig(
                "appearance memory: range_bins must be at least 1".into(),
            ));
        }
        if !(config.range_bin_width_m.is_finite() && config.range_bin_width_m > 0.0) {
            return Err(MapError::InvalidConfig(format!(
                "appearance memory: range_bin_width_m {} must be a positive number of metres",
                config.range_bin_width_m
            )));
        }
        if config.max_pixels_per_patch == 0 {
            return Err(MapError::InvalidConfig(
                "appearance memory: max_pixels_per_patch must be at least 1".into(),
            ));
        }
        if config.max_range_m.is_nan() || config.max_range_m <= 0.0 {
            return Err(MapError::InvalidConfig(format!(
                "appearance memory: max_range_m {} must be positive (f64::INFINITY for no limit)",
                config.max_range_m
            )));
        }
        Ok(AppearanceMemory {
            config,
            views: BTreeMap::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MemoryConfig {
        &self.config
    }

    /// Offer one frame's view of one patch; it competes with the stored
    /// view of its range bin only.
    ///
    /// The range and geometry are always checked; pixel features are
    /// checked when the view is stored, after the pixel cap (pixels that
    /// are never stored are never used).
    ///
    /// # Errors
    /// [`MapError::InvalidAppearance`] if the view has a non-finite number
    /// or a negative range; the memory is then unchanged.
    pub fn store(&mut self, mut view: PatchAppearance) -> Result<StoreOutcome> {
        let is_header_valid = view.mean_range_m.is_finite()
            && view.mean_range_m >= 0.0
            && view
                .geometry
                .is_none_or(|g| g.iter().all(|v| v.is_finite()));
        if !is_header_valid {
            return Err(MapError::InvalidAppearance(view.patch));
        }
        if view.pixels.is_empty() || view.mean_range_m > self.config.max_range_m {
            return Ok(StoreOutcome::NotStored);
        }
        let bin = self.config.range_bin(view.mean_range_m);
        let stored = self
            .views
            .get(&view.patch)
            .and_then(|vs| vs.iter().position(|(b, _)| *b == bin));
        let outcome = match stored {
            None => StoreOutcome::New,
            Some(i) => {
                let is_better = self
                    .views
                    .get(&view.patch)
                    .and_then(|vs| vs.get(i))
                    .is_some_and(|(_, s)| self.is_better(&view, s));
                if !is_better {
                    return Ok(StoreOutcome::KeptStored);
                }
                StoreOutcome::Replaced
            }
        };
        cap_pixels(&mut view.pixels, self.config.max_pixels_per_patch);
        if !view.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())) {
            return Err(MapError::InvalidAppearance(view.patch));
        }
        let views = self.views.entry(view.patch).or_default();
        match stored.and_then(|i| views.get_mut(i)) {
            Some(slot) => slot.1 = view,
            None => {
                views.push((bin, view));
                views.sort_by_key(|(b, _)| *b);
            }
        }
        Ok(outcome)
    }

    /// Offer every patch view of one frame; invalid views are skipped and
    /// listed in the report.
    pub fn store_frame(&mut self, views: impl IntoIterator<Item = PatchAppearance>) -> StoreReport {
        let mut report = StoreReport::default();
        for view in views {
            match self.store(view) {
                Ok(StoreOutcome::New) => report.new += 1,
                Ok(StoreOutcome::Replaced) => report.replaced += 1,
                Ok(StoreOutcome::KeptStored) => report.kept_stored += 1,
                Ok(StoreOutcome::NotStored) => report.not_stored += 1,
                Err(e) => report.rejected.push(e),
            }
        }
        report
    }

    fn is_better(&self, new: &PatchAppearance, stored: &PatchAppearance) -> bool {
        match (new.geometry.is_some(), stored.geometry.is_some()) {
            (true, false) => return true,
            (false, true) => return false,
            _ => {}
        }
        match self.config.keep {
            KeepPolicy::Nearest => {
                new.mean_range_m < stored.mean_range_m
                    || (new.mean_range_m == stored.mean_range_m && new.time >= stored.time)
            }
            KeepPolicy::Latest => new.time >= stored.time,
        }
    }

    /// The best stored view of `patch` over all range bins (with geometry
    /// first, then by the [`KeepPolicy`]), if the cameras saw it; index
    /// under the pose estimate at label time (see the module docs on
    /// drift).
    pub fn recall(&self, patch: PatchIndex) -> Option<&PatchAppearance> {
        let mut best: Option<&PatchAppearance> = None;
        for (_, v) in self.views.get(&patch)? {
            if best.is_none_or(|b| self.is_better(v, b)) {
                best = Some(v);
            }
        }
        best
    }

    /// Every stored view of `patch`, nearest range bin first (empty if the
    /// cameras never saw it): what remote training recalls.
    pub fn recall_all(&self, patch: PatchIndex) -> Vec<&PatchAppearance> {
        self.views
            .get(&patch)
            .map(|vs| vs.iter().map(|(_, v)| v).collect())
            .unwrap_or_default()
    }

    /// Every patch with a stored view, in patch order.
    pub fn patches(&self) -> impl Iterator<Item = PatchIndex> + '_ {
        self.views.keys().copied()
    }

    /// Forget every patch whose centre is farther than `radius_m` from
    /// `center_m` (world `[x, y]`, m); the number forgotten. A NaN or
    /// infinite radius forgets nothing.
    pub fn retire_beyond(&mut self, center_m: [f64; 2], radius_m: f64) -> usize {
        if !radius_m.is_finite() || !center_m.iter().all(|v| v.is_finite()) {
            return 0;
        }
        let before = self.views.len();
        self.views.retain(|p, _| {
            let (x, y) = p.center_m();
            (x - center_m[0]).hypot(y - center_m[1]) <= radius_m
        });
        before - self.views.len()
    }

    /// Number of patches stored.
    pub fn len(&self) -> usize {
        self.views.len()
    }

    /// Number of views stored over all patches (at most
    /// `len() * range_bins`).
    pub fn view_count(&self) -> usize {
        self.views.values().map(Vec::len).sum()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.views.is_empty()
    }

    /// Pixels stored over all patches (at most `view_count() *
    /// max_pixels_per_patch`).
    pub fn pixel_count(&self) -> usize {
        self.iter().map(PatchAppearance::pixel_count).sum()
    }

    /// Stored views in patch order, then range-bin order.
    pub fn iter(&self) -> impl Iterator<Item = &PatchAppearance> {
        self.views.values().flat_map(|vs| vs.iter().map(|(_, v)| v))
    }
}

/// Keep `cap` pixels spread evenly over the original order (deterministic),
/// in place, releasing the spare capacity.
fn cap_pixels<T: Copy>(pixels: &mut Vec<T>, cap: usize) {
    let n = pixels.len();
    if n <= cap {
        return;
    }
    for i in 0..cap {
        // Invariant: i * n / cap >= i, so the source is never overwritten
        // before it is read.
        pixels[i] = pixels[i * n / cap];
    }
    pixels.truncate(cap);
    pixels.shrink_to_fit();
}

#[cfg(test)]
mod tests {
    use super::*;
    use terra_core::Timestamp;

    fn view(f: i32, t: f64, range_m: f64, n: usize, geometry: bool) -> PatchAppearance {
        PatchAppearance {
            patch: PatchIndex {
                forward: f,
                right: 0,
            },
            time: Timestamp::from_secs_f64(t),
            pixels: (0..n).map(|i| [i as f32; 13]).collect(),
            geometry: geometry.then_some([0.1; 4]),
            mean_range_m: range_m,
        }
    }

    #[test]
    fn nearest_view_with_geometry_is_kept() -> Result<()> {
        let mut m = AppearanceMemory::new(MemoryConfig::single_view())?;
        assert_eq!(m.store(view(1, 0.0, 6.0, 10, true))?, StoreOutcome::New);
        assert_eq!(
            m.store(view(1, 1.0, 2.0, 10, false))?,
            StoreOutcome::KeptStored
        );
        assert_eq!(
            m.store(view(1, 2.0, 4.0, 10, true))?,
            StoreOutcome::Replaced
        );
        assert_eq!(
            m.store(view(1, 3.0, 5.0, 10, true))?,
            StoreOutcome::KeptStored
        );
        let r = m.recall(PatchIndex {
            forward: 1,
            right: 0,
        });
        assert_eq!(r.map(|v| v.mean_range_m), Some(4.0));
        assert!(
            m.recall(PatchIndex {
                forward: 2,
                right: 0
            })
            .is_none()
        );
        Ok(())
    }

    #[test]
    fn latest_policy_and_range_limit() -> Result<()> {
        let mut m = AppearanceMemory::new(MemoryConfig {
            keep: KeepPolicy::Latest,
            max_range_m: 5.0,
            ..MemoryConfig::single_view()
        })?;
        assert_eq!(
            m.store(view(1, 0.0, 6.0, 10, true))?,
            StoreOutcome::NotStored
        );
        assert_eq!(m.store(view(1, 1.0, 2.0, 10, true))?, StoreOutcome::New);
        assert_eq!(
            m.store(view(1, 2.0, 4.0, 10, true))?,
            StoreOutcome::Replaced
        );
        let r = m.recall(PatchIndex {
            forward: 1,
            right: 0,
        });
        assert_eq!(r.map(|v| v.time), Some(Timestamp::from_secs_f64(2.0)));
        Ok(())
    }

    #[test]
    fn one_view_per_range_bin_nearest_within_each() -> Result<()> {
        let mut m = AppearanceMemory::new(MemoryConfig::default())?;
        let p1 = PatchIndex {
            forward: 1,
            right: 0,
        };
        // A patch approached from 7.5 m to 1 m, one frame per 0.5 m.
        let mut outcomes = Vec::new();
        for (i, r) in (2..=15).rev().map(|k| f64::from(k) * 0.5).enumerate() {
            outcomes.push(m.store(view(1, i as f64, r, 10, true))?);
        }
        // New at 7.5 (bin >= 5 m), 4.5 (2.5-5 m), 2.0 (0-2.5 m); the
        // others replace the stored view of their bin.
        let new = outcomes.iter().filter(|o| **o == StoreOutcome::New).count();
        assert_eq!(new, 3);
        assert!(!outcomes.contains(&StoreOutcome::KeptStored));
        let ranges: Vec<f64> = m.recall_all(p1).iter().map(|v| v.mean_range_m).collect();
        assert_eq!(ranges, [1.0, 2.5, 5.0]);
        assert_eq!(m.recall(p1).map(|v| v.mean_range_m), Some(1.0));
        // A farther view in a filled bin is dropped; the bins stay.
        assert_eq!(
            m.store(view(1, 20.0, 6.0, 10, true))?,
            StoreOutcome::KeptStored
        );
        assert_eq!((m.len(), m.view_count(), m.pixel_count()), (1, 3, 30));
        assert!(
            m.recall_all(PatchIndex {
                forward: 9,
                right: 0
            })
            .is_empty()
        );
        // Geometry beats no geometry within a bin and in recall().
        let mut g = AppearanceMemory::new(MemoryConfig::default())?;
        g.store(view(2, 0.0, 4.0, 10, true))?;
        g.store(view(2, 1.0, 1.0, 10, false))?;
        let p2 = PatchIndex {
            forward: 2,
            right: 0,
        };
        assert_eq!(g.recall_all(p2).len(), 2);
        assert_eq!(g.recall(p2).map(|v| v.mean_range_m), Some(4.0));
        // Bin arithmetic and configuration checks.
        let c = MemoryConfig::default();
        let bins: Vec<usize> = [0.0, 2.49, 2.5, 4.99, 5.0, 50.0]
            .iter()
            .map(|&r| c.range_bin(r))
            .collect();
        assert_eq!(bins, [0, 0, 1, 1, 2, 2]);
        assert_eq!(MemoryConfig::single_view().range_bin(50.0), 0);
        for bad in [
            MemoryConfig {
                range_bins: 0,
                ..MemoryConfig::default()
            },
            MemoryConfig {
                range_bin_width_m: 0.0,
                ..MemoryConfig::default()
            },
            MemoryConfig {
                range_bin_width_m: f64::NAN,
                ..MemoryConfig::default()
            },
        ] {
            assert!(AppearanceMemory::new(bad).is_err());
        }
        Ok(())
    }

    #[test]
    fn patches_beyond_the_radius_retire() -> Result<()> {
        let mut m = AppearanceMemory::new(MemoryConfig::default())?;
        // Patches 0..50 along x (20 cm each: centres 0.1 .. 9.9 m).
        m.store_frame((0..50).map(|f| view(f, 1.0, 2.0, 10, true)));
        assert_eq!(m.len(), 50);
        assert_eq!(m.retire_beyond([9.0, 0.0], f64::INFINITY), 0);
        assert_eq!(m.retire_beyond([f64::NAN, 0.0], 1.0), 0);
        // Rover at x = 9 m, radius 3 m: centres below 6 m go (0.1 .. 5.9: 30).
        assert_eq!(m.retire_beyond([9.0, 0.0], 3.0), 30);
        assert_eq!(m.len(), 20);
        assert!(m.patches().all(|p| p.center_m().0 >= 6.0));
        Ok(())
    }

    #[test]
    fn pixel_cap_bounds_memory_by_area_not_frames() -> Result<()> {
        let mut m = AppearanceMemory::new(MemoryConfig {
            max_pixels_per_patch: 50,
            ..MemoryConfig::default()
        })?;
        for frame in 0..100 {
            let t = f64::from(frame);
            let report = m.store_frame((0..10).map(|f| view(f, t, 10.0 - t * 0.05, 1000, true)));
            assert!(report.rejected.is_empty());
        }
        assert_eq!(m.len(), 10);
        assert_eq!(m.pixel_count(), 500);
        // The subsample spans the original pixels evenly.
        let v = m.recall(PatchIndex {
            forward: 3,
            right: 0,
        });
        let px = v.map(|v| v.pixels.clone()).unwrap_or_default();
        assert_eq!(px.first().map(|p| p[0]), Some(0.0));
        assert_eq!(px.last().map(|p| p[0]), Some(980.0));
        Ok(())
    }

    #[test]
    fn invalid_views_are_rejected_and_reported() -> Result<()> {
        let mut m = AppearanceMemory::new(MemoryConfig::default())?;
        let mut bad = view(1, 0.0, 3.0, 4, true);
        bad.pixels[2][5] = f32::NAN;
        assert!(matches!(
            m.store(bad.clone()),
            Err(MapError::InvalidAppearance(_))
        ));
        let neg = view(2, 0.0, -1.0, 4, true);
        let report = m.store_frame([
            bad,
            neg,
            view(3, 0.0, 3.0, 0, true),
            view(4, 0.0, 3.0, 4, true),
        ]);
        assert_eq!(report.rejected.len(), 2);
        assert_eq!((report.new, report.not_stored), (1, 1));
        assert!(
            AppearanceMemory::new(MemoryConfig {
                max_pixels_per_patch: 0,
                ..MemoryConfig::default()
            })
            .is_err()
        );
        assert!(
            AppearanceMemory::new(MemoryConfig {
                max_range_m: f64::NAN,
                ..MemoryConfig::default()
            })
            .is_err()
        );
        Ok(())
    }
}
