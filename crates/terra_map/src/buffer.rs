//! The training buffer of the self-supervised visual classifier (thesis
//! 5.1.2.4.3 and footnote 27).
//!
//! "To limit the training time for the visual classifier, each terrain
//! class is limited to a maximum of 400 sets of features—some of the older
//! data is discarded if new data arrives that would exceed that maximum."
//!
//! Footnote 27, the addition rule implemented here word for word:
//!
//! > "The number of new feature sets added to the training data is the
//! > number of new feature sets sensed, up to the maximum of (1) 400 minus
//! > the number of old sets of features, (2) 400 divided by the number of
//! > terrain patches represented in the training data, and (3) four
//! > (representing 1% of 400). If adding this many new feature sets would
//! > increase the training data beyond the 400 sets of features, older
//! > feature sets are discarded randomly to decrease the number to 400
//! > feature sets. Randomly discarding older features has the effect of
//! > providing an exponentially decreasing likelihood that a feature from
//! > an older data set will be maintained, thus allowing the visual terrain
//! > classifier to adapt to slow changes in illumination, while not being
//! > excessively sensitive to the appearance of the most recently added
//! > terrain patches."
//!
//! So, per class, when a labelled patch with `sensed` feature sets arrives:
//!
//! ```text
//! allowance = max(400 - old_count, 400 / patches, 4)     (integer division)
//! added     = min(sensed, allowance)
//! discarded = max(0, old_count + added - 400)            (random, older sets only)
//! ```
//!
//! It is the *maximum* of the three terms, not the minimum (issue 8 says
//! "min"): with the minimum, term (1) would be 0 once a class is full, no
//! data could ever be added again, and the footnote's discard sentence
//! could never apply. `patches` is the number of distinct terrain patches
//! represented in the class's training data *including the arriving patch*
//! (so the first patch of a class may fill it; counting without it would
//! divide by zero). When more sets are sensed than added, which of them are
//! added is a seeded random choice too. Patches whose sets have all been
//! discarded are no longer "represented".
//!
//! Every random choice draws from one `ChaCha8Rng` seeded by
//! [`TrainingBufferConfig::seed`], so the same sequence of calls gives the
//! same buffer.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use terra_core::appearance::{FULL_DIM, PatchAppearance};
use terra_core::grid::PatchIndex;

use crate::{MapError, Result};

/// Thesis maximum of feature sets per class (5.1.2.4.3, footnote 26).
pub const MAX_SETS_PER_CLASS: usize = 400;
/// Footnote 27's term (3): "four (representing 1% of 400)".
pub const MIN_SETS_PER_PATCH: usize = 4;

/// Hyperparameters of a [`TrainingBuffer`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrainingBufferConfig {
    /// Maximum feature sets per class (thesis 400).
    pub max_sets_per_class: usize,
    /// Footnote 27's term (3) (thesis 4, 1 % of 400).
    pub min_sets_per_patch: usize,
    /// Seed of the random subset and discard choices.
    pub seed: u64,
}

impl Default for TrainingBufferConfig {
    fn default() -> Self {
        TrainingBufferConfig {
            max_sets_per_class: MAX_SETS_PER_CLASS,
            min_sets_per_patch: MIN_SETS_PER_PATCH,
            seed: 0,
        }
    }
}

/// What one [`TrainingBuffer::add_patch`] call did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AddReport {
    /// Feature sets offered (sensed) for the patch.
    pub sensed: usize,
    /// Footnote 27's allowance `max(400 - old, 400 / patches, 4)`.
    pub allowance: usize,
    /// Feature sets added (`min(sensed, allowance)`).
    pub added: usize,
    /// Older feature sets discarded at random to get back to the maximum.
    pub discarded: usize,
    /// Feature sets of the class after the call.
    pub class_count: usize,
    /// Distinct patches represented in the class after the call.
    pub patches_represented: usize,
}

/// One class's sets, oldest first, with the patch each came from.
#[derive(Debug, Clone, PartialEq)]
struct ClassSets<const D: usize> {
    rows: Vec<[f64; D]>,
    patches: Vec<PatchIndex>,
}

impl<const D: usize> ClassSets<D> {
    fn patches_represented(&self) -> usize {
        let mut p = self.patches.clone();
        p.sort_unstable();
        p.dedup();
        p.len()
    }
}

/// Rows and labels ready for a classifier: `rows[i]` has label `labels[i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet<L, const D: usize = FULL_DIM> {
    /// Feature rows, `n x D`.
    pub rows: Vec<[f64; D]>,
    /// Class of each row.
    pub labels: Vec<L>,
}

impl<L, const D: usize> TrainingSet<L, D> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// Per-class store of labelled feature sets, at most
/// [`TrainingBufferConfig::max_sets_per_class`] per class, filled by the
/// footnote 27 rule (see the module docs).
///
/// Generic over the label (`TractionClass` for 5.2, `TerrainClass` for 5.1)
/// and the row width `D` (17 = [`FULL_DIM`] color+texture+geometry for
/// remote training; 4 color features for local training with the belly
/// camera, 5.1.2.4.1).
///
/// # Example
/// ```
/// use terra_core::{grid::PatchIndex, TractionClass};
/// use terra_map::buffer::{TrainingBuffer, TrainingBufferConfig};
/// let mut buffer: TrainingBuffer<TractionClass, 2> =
///     TrainingBuffer::new(TrainingBufferConfig::default())?;
/// let rows = vec![[0.5, 1.0]; 1000];
/// let p = PatchIndex { forward: 10, right: 0 };
/// let first = buffer.add_patch(TractionClass::B, p, &rows)?;
/// assert_eq!(first.added, 400); // max(400 - 0, 400 / 1, 4)
/// let q = PatchIndex { forward: 11, right: 0 };
/// let second = buffer.add_patch(TractionClass::B, q, &rows)?;
/// assert_eq!((second.added, second.discarded), (200, 200)); // max(0, 400 / 2, 4)
/// assert_eq!(buffer.training_set().len(), 400);
/// # Ok::<(), terra_map::MapError>(())
/// ```
#[derive(Debug, Clone)]
pub struct TrainingBuffer<L, const D: usize = FULL_DIM> {
    config: TrainingBufferConfig,
    classes: BTreeMap<L, ClassSets<D>>,
    rng: ChaCha8Rng,
    revision: u64,
}

impl<L: Copy + Ord, const D: usize> TrainingBuffer<L, D> {
    /// An empty buffer.
    ///
    /// # Errors
    /// [`MapError::InvalidConfig`] if `max_sets_per_class` is 0 or
    /// `min_sets_per_patch` is 0 or above `max_sets_per_class`.
    pub fn new(config: TrainingBufferConfig) -> Result<Self> {
        if config.max_sets_per_class == 0 {
            return Err(MapError::InvalidConfig(
                "training buffer: max_sets_per_class must be at least 1 (thesis 400)".into(),
            ));
        }
        if config.min_sets_per_patch == 0 || config.min_sets_per_patch > config.max_sets_per_class {
            return Err(MapError::InvalidConfig(format!(
                "training buffer: min_sets_per_patch {} must be in 1..={} (thesis 4)",
                config.min_sets_per_patch, config.max_sets_per_class
            )));
        }
        Ok(TrainingBuffer {
            config,
            classes: BTreeMap::new(),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            revision: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TrainingBufferConfig {
        &self.config
    }

    /// Add the feature sets `sensed` of one labelled patch by the footnote
    /// 27 rule. An empty `sensed` changes nothing.
    ///
    /// # Errors
    /// [`MapError::NonFiniteFeatures`] if any value is not finite; the
    /// buffer is then unchanged.
    pub fn add_patch(
        &mut self,
        label: L,
        patch: PatchIndex,
        sensed: &[[f64; D]],
    ) -> Result<AddReport> {
        if let Some(row) = sensed.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(MapError::NonFiniteFeatures { patch, row });
        }
        let max = self.config.max_sets_per_class;
        let min_per_patch = self.config.min_sets_per_patch;
        let sets = self.classes.entry(label).or_insert_with(|| ClassSets {
            rows: Vec::new(),
            patches: Vec::new(),
        });
        let old_count = sets.rows.len();
        if sensed.is_empty() {
            return Ok(AddReport {
                sensed: 0,
                allowance: 0,
                added: 0,
                discarded: 0,
                class_count: old_count,
                patches_represented: sets.patches_represented(),
            });
        }
        let is_new_patch = !sets.patches.contains(&patch);
        let patches = sets.patches_represented() + usize::from(is_new_patch);
        // Invariant: patches >= 1 (the arriving patch counts).
        let allowance = (max.saturating_sub(old_count))
            .max(max / patches)
            .max(min_per_patch);
        let added = sensed.len().min(allowance);

        // Which of the sensed sets: all of them, or a seeded random subset
        // kept in sensing order.
        let mut chosen: Vec<usize> = if added == sensed.len() {
            (0..added).collect()
        } else {
            sample(&mut self.rng, sensed.len(), added).into_vec()
        };
        chosen.sort_unstable();

        // Discard older sets at random to make room.
        let discarded = (old_count + added).saturating_sub(max).min(old_count);
        if discarded > 0 {
            let mut drop = vec![false; old_count];
            for i in sample(&mut self.rng, old_count, discarded) {
                drop[i] = true;
            }
            let mut keep = drop.iter().map(|d| !d);
            sets.rows.retain(|_| keep.next().unwrap_or(true));
            let mut keep = drop.iter().map(|d| !d);
            sets.patches.retain(|_| keep.next().unwrap_or(true));
        }
        for i in chosen {
            sets.rows.push(sensed[i]);
            sets.patches.push(patch);
        }
        self.revision += 1;
        Ok(AddReport {
            sensed: sensed.len(),
            allowance,
            added,
            discarded,
            class_count: sets.rows.len(),
            patches_represented: sets.patches_represented(),
        })
    }

    /// Feature sets of one class.
    pub fn class_count(&self, label: L) -> usize {
        self.classes.get(&label).map_or(0, |s| s.rows.len())
    }

    /// Distinct patches represented in one class's sets.
    pub fn patches_represented(&self, label: L) -> usize {
        self.classes
            .get(&label)
            .map_or(0, ClassSets::patches_represented)
    }

    /// Classes holding at least one feature set, in label order.
    pub fn classes(&self) -> Vec<L> {
        self.classes
            .iter()
            .filter(|(_, s)| !s.rows.is_empty())
            .map(|(l, _)| *l)
            .collect()
    }

    /// Total feature sets over all classes.
    pub fn len(&self) -> usize {
        self.classes.values().map(|s| s.rows.len()).sum()
    }

    /// Whether no class holds any feature set.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Increases with every change, so a learner can retrain only when the
    /// training data changed.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// All rows with their labels, classes in label order, each class's
    /// rows oldest first: the training data of the known-terrain classifier.
    pub fn training_set(&self) -> TrainingSet<L, D> {
        let mut out = TrainingSet {
            rows: Vec::with_capacity(self.len()),
            labels: Vec::with_capacity(self.len()),
        };
        for (label, sets) in &self.classes {
            out.rows.extend_from_slice(&sets.rows);
            out.labels
                .extend(std::iter::repeat_n(*label, sets.rows.len()));
        }
        out
    }

    /// The rows of one class, oldest first.
    pub fn class_rows(&self, label: L) -> &[[f64; D]] {
        self.classes.get(&label).map_or(&[], |s| s.rows.as_slice())
    }

    /// Every row of every class: the "known terrain" examples of the
    /// novelty detector (3.2.2.3), in the order of [`Self::training_set`].
    pub fn known_rows(&self) -> Vec<[f64; D]> {
        self.classes
            .values()
            .flat_map(|s| s.rows.iter().copied())
            .collect()
    }
}

impl<L: Copy + Ord> TrainingBuffer<L, FULL_DIM> {
    /// Add a recalled patch appearance (remote training, 5.1.2.4.2): its
    /// 17-element rows ([`PatchAppearance::feature_rows`]).
    ///
    /// A patch without geometry features (fewer than 3 range points) has no
    /// 17-element rows; it adds nothing and the report says `sensed: 0`.
    ///
    /// # Errors
    /// [`MapError::NonFiniteFeatures`] as for [`Self::add_patch`].
    pub fn add_appearance(&mut self, label: L, appearance: &PatchAppearance) -> Result<AddReport> {
        let rows: Vec<[f64; FULL_DIM]> = match appearance.feature_rows() {
            Some(rows) => rows.collect(),
            None => Vec::new(),
        };
        self.add_patch(label, appearance.patch, &rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(f: i32) -> PatchIndex {
        PatchIndex {
            forward: f,
            right: 0,
        }
    }

    fn rows(n: usize, tag: f64) -> Vec<[f64; 2]> {
        (0..n).map(|i| [tag, i as f64]).collect()
    }

    #[test]
    fn footnote_27_step_by_step() -> Result<()> {
        let mut b: TrainingBuffer<u8, 2> = TrainingBuffer::new(TrainingBufferConfig::default())?;
        // First patch, 10 sets: allowance max(400, 400/1, 4) = 400, all added.
        let r = b.add_patch(0, p(0), &rows(10, 0.0))?;
        assert_eq!(
            (r.allowance, r.added, r.discarded, r.class_count),
            (400, 10, 0, 10)
        );
        // Second patch, 500 sets: max(390, 200, 4) = 390 -> 390 added, none discarded.
        let r = b.add_patch(0, p(1), &rows(500, 1.0))?;
        assert_eq!(
            (r.allowance, r.added, r.discarded, r.class_count),
            (390, 390, 0, 400)
        );
        // Third patch, 500 sets: max(0, 133, 4) = 133 added, 133 older discarded.
        let r = b.add_patch(0, p(2), &rows(500, 2.0))?;
        assert_eq!(
            (r.allowance, r.added, r.discarded, r.class_count),
            (133, 133, 133, 400)
        );
        // Many patches later term (3) rules: 400 / 101 = 3 < 4.
        for f in 3..200 {
            b.add_patch(0, p(f), &rows(50, f64::from(f)))?;
        }
        let patches = b.patches_represented(0);
        let r = b.add_patch(0, p(1000), &rows(50, 1000.0))?;
        let expected = (400 / (patches + 1)).max(4);
        assert_eq!(r.allowance, expected);
        assert_eq!(r.added, expected);
        assert_eq!(r.class_count, 400);
        // Fewer sensed than allowed: all of them.
        let r = b.add_patch(0, p(1001), &rows(2, 1001.0))?;
        assert_eq!((r.added, r.discarded), (2, 2));
        // A known patch again does not raise the patch count.
        let before = b.patches_represented(0);
        let r = b.add_patch(0, p(1001), &rows(3, 1001.5))?;
        assert_eq!(r.patches_represented, before);
        // Classes are independent.
        let r = b.add_patch(1, p(0), &rows(7, 9.0))?;
        assert_eq!((r.added, r.class_count), (7, 7));
        assert_eq!(b.class_count(0), 400);
        assert_eq!(b.classes(), vec![0, 1]);
        Ok(())
    }

    #[test]
    fn only_older_sets_are_discarded() -> Result<()> {
        let mut b: TrainingBuffer<u8, 2> = TrainingBuffer::new(TrainingBufferConfig::default())?;
        b.add_patch(0, p(0), &rows(400, 0.0))?;
        let r = b.add_patch(0, p(1), &rows(300, 1.0))?;
        assert_eq!((r.added, r.discarded), (200, 200));
        let kept_new = b.class_rows(0).iter().filter(|r| r[0] == 1.0).count();
        assert_eq!(kept_new, 200);
        // New sets come last.
        assert!(b.class_rows(0)[200..].iter().all(|r| r[0] == 1.0));
        Ok(())
    }

    #[test]
    fn seeded_discard_is_deterministic_and_seed_dependent() -> Result<()> {
        let run = |seed| -> Result<Vec<[f64; 2]>> {
            let mut b: TrainingBuffer<u8, 2> = TrainingBuffer::new(TrainingBufferConfig {
                seed,
                ..TrainingBufferConfig::default()
            })?;
            for f in 0..20 {
                b.add_patch(0, p(f), &rows(300, f64::from(f)))?;
            }
            Ok(b.class_rows(0).to_vec())
        };
        assert_eq!(run(7)?, run(7)?);
        assert_ne!(run(7)?, run(8)?);
        Ok(())
    }

    #[test]
    fn small_cap_and_training_rows() -> Result<()> {
        let mut b: TrainingBuffer<char, 2> = TrainingBuffer::new(TrainingBufferConfig {
            max_sets_per_class: 10,
            min_sets_per_patch: 2,
            seed: 1,
        })?;
        b.add_patch('B', p(0), &rows(4, 0.0))?;
        b.add_patch('A', p(1), &rows(3, 1.0))?;
        let r = b.add_patch('B', p(2), &rows(20, 2.0))?;
        // max(10 - 4, 10 / 2, 2) = 6
        assert_eq!((r.allowance, r.added, r.discarded), (6, 6, 0));
        let r = b.add_patch('B', p(3), &rows(20, 3.0))?;
        // max(0, 10 / 3, 2) = 3
        assert_eq!((r.allowance, r.added, r.discarded), (3, 3, 3));
        let t = b.training_set();
        assert_eq!(t.len(), 13);
        assert_eq!(&t.labels[..3], &['A'; 3]);
        assert_eq!(b.known_rows().len(), 13);
        Ok(())
    }

    #[test]
    fn bad_input_leaves_buffer_unchanged() -> Result<()> {
        let mut b: TrainingBuffer<u8, 2> = TrainingBuffer::new(TrainingBufferConfig::default())?;
        b.add_patch(0, p(0), &rows(5, 0.0))?;
        let bad = vec![[1.0, 2.0], [f64::NAN, 0.0]];
        assert_eq!(
            b.add_patch(0, p(1), &bad),
            Err(MapError::NonFiniteFeatures {
                patch: p(1),
                row: 1
            })
        );
        assert_eq!(b.class_count(0), 5);
        assert!(
            TrainingBuffer::<u8, 2>::new(TrainingBufferConfig {
                max_sets_per_class: 0,
                ..TrainingBufferConfig::default()
            })
            .is_err()
        );
        assert!(
            TrainingBuffer::<u8, 2>::new(TrainingBufferConfig {
                min_sets_per_patch: 500,
                ..TrainingBufferConfig::default()
            })
            .is_err()
        );
        let r = b.add_patch(0, p(9), &[])?;
        assert_eq!(r.added, 0);
        Ok(())
    }
}
