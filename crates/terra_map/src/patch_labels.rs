//! Patch labels from agreeing proprioceptive segments (thesis 5.1.2.2).
//!
//! "Since the rover travels at a slow speed, multiple vibration segments
//! correspond to the same terrain patch, and each of them is classified
//! independently. If any of these terrain class assignments disagree, no
//! training data from that terrain patch is used."
//!
//! A segment that the proprioceptive classifier left *unclassified* (its
//! confidence below threshold) carries no class assignment and is simply
//! not observed; callers pass only segments that received a label. A
//! segment whose wheel track crosses two patches is observed on each of
//! them ([`PatchLabels::observe_segment`]).

use std::collections::BTreeMap;

use terra_core::grid::PatchIndex;

/// What is known about the label of one patch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchLabelStatus<L> {
    /// No segment has been observed on the patch.
    Unobserved,
    /// Every observed segment gave `label`.
    Agreed {
        /// The label all segments agree on.
        label: L,
        /// Number of segments observed on the patch (at least 1).
        segments: usize,
    },
    /// At least two segments gave different labels: the patch has no label.
    Disagreed {
        /// Number of segments observed on the patch (at least 2).
        segments: usize,
    },
}

impl<L: Copy> PatchLabelStatus<L> {
    /// The agreed label, if there is one.
    pub fn label(&self) -> Option<L> {
        match *self {
            PatchLabelStatus::Agreed { label, .. } => Some(label),
            _ => None,
        }
    }

    /// Segments observed on the patch.
    pub fn segments(&self) -> usize {
        match *self {
            PatchLabelStatus::Unobserved => 0,
            PatchLabelStatus::Agreed { segments, .. }
            | PatchLabelStatus::Disagreed { segments } => segments,
        }
    }
}

/// Per-patch record: the first label seen, whether any later label
/// differed, and how many segments were seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Record<L> {
    first: L,
    has_conflict: bool,
    segments: usize,
}

/// Accumulates `(PatchIndex, label)` observations of proprioceptive
/// segments and answers "label for patch P, or none" (5.1.2.2).
///
/// Generic over the label type so it serves the vibration classifier
/// (`terra_core::TerrainClass`), torque clusters (`usize`) and traction
/// classes alike. Memory is one small record per observed patch; the
/// answer for a patch is independent of the order of its observations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PatchLabels<L> {
    records: BTreeMap<PatchIndex, Record<L>>,
}

impl<L> Default for PatchLabels<L> {
    fn default() -> Self {
        PatchLabels {
            records: BTreeMap::new(),
        }
    }
}

impl<L: Copy + PartialEq> PatchLabels<L> {
    /// An empty collection.
    ///
    /// ```
    /// let labels = terra_map::PatchLabels::<u8>::new();
    /// assert_eq!(labels.observed_patch_count(), 0);
    /// ```
    pub fn new() -> Self {
        Self::default()
    }

    /// Record that one segment on `patch` was classified as `label`.
    pub fn observe(&mut self, patch: PatchIndex, label: L) {
        self.records
            .entry(patch)
            .and_modify(|r| {
                r.segments += 1;
                if r.first != label {
                    r.has_conflict = true;
                }
            })
            .or_insert(Record {
                first: label,
                has_conflict: false,
                segments: 1,
            });
    }

    /// Record one segment that touched every patch in `patches` (e.g. the
    /// patches under the wheel from the segment's start to its end).
    /// Repeated patches in the list count once for this segment.
    ///
    /// ```
    /// use terra_core::grid::PatchIndex;
    /// let (a, b) = (PatchIndex { forward: 0, right: 0 }, PatchIndex { forward: 1, right: 0 });
    /// let mut labels = terra_map::PatchLabels::new();
    /// labels.observe_segment([a, a, b], 'x');
    /// assert_eq!(labels.status(a).segments(), 1);
    /// assert_eq!(labels.label(b), Some('x'));
    /// ```
    pub fn observe_segment(&mut self, patches: impl IntoIterator<Item = PatchIndex>, label: L) {
        let mut unique: Vec<PatchIndex> = patches.into_iter().collect();
        unique.sort_unstable();
        unique.dedup();
        for p in unique {
            self.observe(p, label);
        }
    }

    /// The label of `patch` if at least one segment was observed on it and
    /// all its segments agree; `None` otherwise.
    pub fn label(&self, patch: PatchIndex) -> Option<L> {
        self.status(patch).label()
    }

    /// Full status of `patch`.
    pub fn status(&self, patch: PatchIndex) -> PatchLabelStatus<L> {
        match self.records.get(&patch) {
            None => PatchLabelStatus::Unobserved,
            Some(r) if r.has_conflict => PatchLabelStatus::Disagreed {
                segments: r.segments,
            },
            Some(r) => PatchLabelStatus::Agreed {
                label: r.first,
                segments: r.segments,
            },
        }
    }

    /// Every patch with an agreed label, sorted by patch index.
    pub fn labelled(&self) -> impl Iterator<Item = (PatchIndex, L)> + '_ {
        self.records
            .iter()
            .filter(|(_, r)| !r.has_conflict)
            .map(|(p, r)| (*p, r.first))
    }

    /// Every observed patch with its status, sorted by patch index.
    pub fn statuses(&self) -> impl Iterator<Item = (PatchIndex, PatchLabelStatus<L>)> + '_ {
        self.records.keys().map(|p| (*p, self.status(*p)))
    }

    /// Number of patches with at least one observation.
    pub fn observed_patch_count(&self) -> usize {
        self.records.len()
    }

    /// Number of patches whose segments disagree.
    pub fn disagreed_patch_count(&self) -> usize {
        self.records.values().filter(|r| r.has_conflict).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn p(forward: i32, right: i32) -> PatchIndex {
        PatchIndex { forward, right }
    }

    #[test]
    fn unobserved_agreed_disagreed() {
        let mut l = PatchLabels::new();
        assert_eq!(l.status(p(0, 0)), PatchLabelStatus::Unobserved);
        assert_eq!(l.label(p(0, 0)), None);
        l.observe(p(0, 0), 2u8);
        assert_eq!(
            l.status(p(0, 0)),
            PatchLabelStatus::Agreed {
                label: 2,
                segments: 1
            }
        );
        l.observe(p(0, 0), 2);
        assert_eq!(l.label(p(0, 0)), Some(2));
        l.observe(p(0, 0), 3);
        assert_eq!(
            l.status(p(0, 0)),
            PatchLabelStatus::Disagreed { segments: 3 }
        );
        // Once disagreed, agreeing segments do not restore the label.
        l.observe(p(0, 0), 2);
        assert_eq!(l.label(p(0, 0)), None);
        assert_eq!(l.disagreed_patch_count(), 1);
        assert_eq!(l.labelled().count(), 0);
    }

    #[test]
    fn segment_straddling_two_patches_labels_both() {
        let mut l = PatchLabels::new();
        l.observe_segment([p(1, 0), p(2, 0), p(1, 0)], 'a');
        l.observe_segment([p(2, 0), p(3, 0)], 'b');
        assert_eq!(l.label(p(1, 0)), Some('a'));
        assert_eq!(l.label(p(2, 0)), None);
        assert_eq!(l.label(p(3, 0)), Some('b'));
        assert_eq!(l.status(p(1, 0)).segments(), 1);
        let all: Vec<_> = l.statuses().map(|(q, s)| (q, s.segments())).collect();
        assert_eq!(all, vec![(p(1, 0), 1), (p(2, 0), 2), (p(3, 0), 1)]);
    }

    proptest! {
        /// The label exists exactly when every observation on the patch
        /// carries the same value, and it is that value.
        #[test]
        fn label_iff_all_segments_agree(obs in proptest::collection::vec((0i32..4, 0u8..3), 0..60)) {
            let mut l = PatchLabels::new();
            for &(f, c) in &obs {
                l.observe(p(f, 0), c);
            }
            for f in 0..4 {
                let on_patch: Vec<u8> = obs.iter().filter(|o| o.0 == f).map(|o| o.1).collect();
                let expected = match on_patch.first() {
                    Some(&c) if on_patch.iter().all(|&x| x == c) => Some(c),
                    _ => None,
                };
                prop_assert_eq!(l.label(p(f, 0)), expected);
                prop_assert_eq!(l.status(p(f, 0)).segments(), on_patch.len());
            }
        }

        /// The answer does not depend on the order of the observations.
        #[test]
        fn order_independent(mut obs in proptest::collection::vec((0i32..5, -2i32..2, 0u8..3), 0..50), seed in 0u64..1000) {
            let mut a = PatchLabels::new();
            for &(f, r, c) in &obs {
                a.observe(p(f, r), c);
            }
            // A deterministic shuffle driven by `seed`.
            let n = obs.len();
            for i in (1..n).rev() {
                let j = ((seed.wrapping_mul(6364136223846793005).wrapping_add(i as u64)) >> 33) as usize % (i + 1);
                obs.swap(i, j);
            }
            let mut b = PatchLabels::new();
            for &(f, r, c) in &obs {
                b.observe(p(f, r), c);
            }
            prop_assert_eq!(a.labelled().collect::<Vec<_>>(), b.labelled().collect::<Vec<_>>());
            prop_assert_eq!(a.disagreed_patch_count(), b.disagreed_patch_count());
        }
    }
}
