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
//! ## Which view is kept
//! A patch is seen in many frames as the rover approaches it. The thesis
//! does not say which view it recalls; we keep **one view per patch** and,
//! by default ([`KeepPolicy::Nearest`]), the view with the **smallest mean
//! range**, because
//! * stereo range error grows with the square of the distance, so the
//!   nearest view has the best geometry features and the best pixel-to-patch
//!   assignment;
//! * the rover drives towards the patch, so the nearest view is normally
//!   also the latest one before the patch leaves the field of view: the
//!   least odometry drift accumulates between frame time t0 and label time
//!   t1 (see below);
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
//! pixels (an even, deterministic subsample); one view per patch, so memory
//! is proportional to the mapped area, never to the number of frames. The
//! default cap, 400, is what one patch can contribute to a class of the
//! training buffer at most (footnote 27).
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

/// Which view of a patch seen in several frames is kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KeepPolicy {
    /// The view with the smallest mean range (ties: the later view).
    #[default]
    Nearest,
    /// The latest view.
    Latest,
}

/// Configuration of an [`AppearanceMemory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryConfig {
    /// At most this many pixels are kept per patch view.
    pub max_pixels_per_patch: usize,
    /// Which view to keep.
    pub keep: KeepPolicy,
    /// Views whose mean range exceeds this are not stored, metres
    /// (`f64::INFINITY`: no limit).
    pub max_range_m: f64,
}

impl Default for MemoryConfig {
    fn default() -> Self {
        MemoryConfig {
            max_pixels_per_patch: DEFAULT_MAX_PIXELS_PER_PATCH,
            keep: KeepPolicy::Nearest,
            max_range_m: f64::INFINITY,
        }
    }
}

/// What [`AppearanceMemory::store`] did with a view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StoreOutcome {
    /// First view of the patch.
    New,
    /// Replaced the stored view.
    Replaced,
    /// The stored view was better; the new one was dropped.
    KeptStored,
    /// Beyond [`MemoryConfig::max_range_m`] or without pixels: not stored.
    NotStored,
}

/// What [`AppearanceMemory::store_frame`] did with one frame's views.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StoreReport {
    /// Patches stored for the first time.
    pub new: usize,
    /// Patches whose stored view was replaced.
    pub replaced: usize,
    /// Views dropped because the stored view was better.
    pub kept_stored: usize,
    /// Views not stored (beyond range limit or no pixels).
    pub not_stored: usize,
    /// Views rejected as invalid, with the reason (partial failure, reported).
    pub rejected: Vec<MapError>,
}

/// One stored view per patch (see the module docs for which one).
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
/// memory.store(view(0.0, 5.0))?;
/// memory.store(view(1.5, 3.0))?; // nearer: replaces
/// memory.store(view(3.0, 4.0))?; // farther: dropped
/// let recalled = memory.recall(patch).expect("stored");
/// assert_eq!(recalled.mean_range_m, 3.0);
/// assert_eq!(recalled.pixel_count(), 400); // pixel cap
/// # Ok::<(), terra_map::MapError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct AppearanceMemory {
    config: MemoryConfig,
    views: BTreeMap<PatchIndex, PatchAppearance>,
}

impl AppearanceMemory {
    /// An empty memory.
    ///
    /// # Errors
    /// [`MapError::InvalidConfig`] if the pixel cap is 0 or the range limit
    /// is NaN or not positive.
    pub fn new(config: MemoryConfig) -> Result<Self> {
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

    /// Offer one frame's view of one patch.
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
        let outcome = match self.views.get(&view.patch) {
            None => StoreOutcome::New,
            Some(stored) if self.is_better(&view, stored) => StoreOutcome::Replaced,
            Some(_) => return Ok(StoreOutcome::KeptStored),
        };
        cap_pixels(&mut view.pixels, self.config.max_pixels_per_patch);
        if !view.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())) {
            return Err(MapError::InvalidAppearance(view.patch));
        }
        self.views.insert(view.patch, view);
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

    /// The stored view of `patch` (index under the pose estimate at label
    /// time; see the module docs on drift), if the cameras saw it.
    pub fn recall(&self, patch: PatchIndex) -> Option<&PatchAppearance> {
        self.views.get(&patch)
    }

    /// Number of patches stored.
    pub fn len(&self) -> usize {
        self.views.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.views.is_empty()
    }

    /// Pixels stored over all patches (at most `len() * max_pixels_per_patch`).
    pub fn pixel_count(&self) -> usize {
        self.views.values().map(PatchAppearance::pixel_count).sum()
    }

    /// Stored views in patch order.
    pub fn iter(&self) -> impl Iterator<Item = &PatchAppearance> {
        self.views.values()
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
        let mut m = AppearanceMemory::new(MemoryConfig::default())?;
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
            ..MemoryConfig::default()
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
