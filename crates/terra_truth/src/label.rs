//! Labels for scoring, from truth only: the true class under the
//! right-front wheel over an interval ([`label_over`]), and the majority
//! true class of each patch of a frame from its true class image
//! ([`patch_majorities`]). The experiments and the main job's scoring read
//! these; the learner never does.

use ndarray::Array2;
use serde::Serialize;
use terra_core::{TerrainClass, Timestamp};

use crate::WheelStateSample;

/// The true terrain class under the right-front wheel over an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TruthLabel {
    /// Every truth sample in the interval has this class.
    Pure(TerrainClass),
    /// The wheel crossed a class boundary during the interval: like the
    /// thesis's "cycles in which the terrain ... is unclear" (2.2.3.3),
    /// such intervals are not labelled.
    Mixed,
    /// Some sample has no class (off the class raster).
    Unclassed,
    /// No truth sample falls in the interval.
    NoSamples,
}

impl TruthLabel {
    /// The class, for a pure interval.
    pub fn class(self) -> Option<TerrainClass> {
        match self {
            TruthLabel::Pure(c) => Some(c),
            _ => None,
        }
    }
}

/// Label of `[from, to)` from the true right-front wheel state series
/// (sorted by time, as `terra_log` guarantees).
pub fn label_over(wheel_state: &[WheelStateSample], from: Timestamp, to: Timestamp) -> TruthLabel {
    let window = &wheel_state[terra_log::samples_between_by(wheel_state, |s| s.t, from, to)];
    let Some(first) = window.first() else {
        return TruthLabel::NoSamples;
    };
    let Some(class) = first.class else {
        return TruthLabel::Unclassed;
    };
    for s in window {
        match s.class {
            None => return TruthLabel::Unclassed,
            Some(c) if c != class => return TruthLabel::Mixed,
            Some(_) => {}
        }
    }
    TruthLabel::Pure(class)
}

/// The true class of one patch of a frame, from the frame's true class
/// image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PatchMajority {
    /// Majority class of the patch's pixels (`None`: the majority is sky,
    /// the rover's own wheel, or a class not among those asked for).
    pub majority: Option<TerrainClass>,
    /// Share of the patch's pixels in the majority class.
    pub majority_fraction: f64,
    /// Whether the majority reaches the purity threshold.
    pub is_pure: bool,
}

impl PatchMajority {
    /// The class if the patch is pure and of a class asked for.
    pub fn scored_class(&self) -> Option<TerrainClass> {
        self.majority.filter(|_| self.is_pure)
    }
}

/// Majority true class of each patch given its pixels (row-major indices
/// into `true_class`, the codes of [`TerrainClass::code`]). Pixels of no
/// class in `classes` count together as "other"; ties go to the class
/// listed first, "other" last. A patch is pure when its majority is a class
/// of `classes` covering at least `pure_fraction` of its pixels.
pub fn patch_majorities(
    true_class: &Array2<u8>,
    pixel_indices: &[Vec<u32>],
    classes: &[TerrainClass],
    pure_fraction: f64,
) -> Vec<PatchMajority> {
    let codes = true_class.as_slice();
    let (_, w) = true_class.dim();
    pixel_indices
        .iter()
        .map(|pixels| {
            let mut counts = vec![0usize; classes.len() + 1];
            for &k in pixels {
                let k = k as usize;
                let code = match codes {
                    Some(c) => c.get(k).copied(),
                    None => true_class.get((k / w.max(1), k % w.max(1))).copied(),
                };
                let slot = code
                    .and_then(TerrainClass::from_code)
                    .and_then(|c| classes.iter().position(|&x| x == c))
                    .unwrap_or(classes.len());
                counts[slot] += 1;
            }
            let total: usize = counts.iter().sum();
            let (best, n) = counts
                .iter()
                .enumerate()
                .max_by_key(|&(i, &n)| (n, usize::MAX - i))
                .map_or((classes.len(), 0), |(i, &n)| (i, n));
            let fraction = if total > 0 {
                n as f64 / total as f64
            } else {
                0.0
            };
            let majority = classes.get(best).copied();
            PatchMajority {
                majority,
                majority_fraction: fraction,
                is_pure: majority.is_some() && fraction >= pure_fraction,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, class: Option<TerrainClass>) -> WheelStateSample {
        WheelStateSample {
            t: Timestamp::from_secs_f64(t_s),
            slip: 0.0,
            load_n: 30.0,
            sinkage_m: 0.0,
            drawbar_pull_n: 0.0,
            torque_nm: 0.0,
            class,
        }
    }

    #[test]
    fn pure_mixed_unclassed_empty() {
        use TerrainClass::{Rock, Sand};
        let s: Vec<_> = (0..40)
            .map(|k| {
                let t = k as f64 * 0.1;
                let c = if t < 2.0 {
                    Some(Sand)
                } else if t < 3.0 {
                    Some(Rock)
                } else {
                    None
                };
                sample(t, c)
            })
            .collect();
        let ts = Timestamp::from_secs_f64;
        assert_eq!(label_over(&s, ts(0.0), ts(1.0)), TruthLabel::Pure(Sand));
        assert_eq!(label_over(&s, ts(1.5), ts(2.5)), TruthLabel::Mixed);
        assert_eq!(label_over(&s, ts(2.0), ts(3.0)).class(), Some(Rock));
        assert_eq!(label_over(&s, ts(3.0), ts(4.0)), TruthLabel::Unclassed);
        assert_eq!(label_over(&s, ts(9.0), ts(10.0)), TruthLabel::NoSamples);
        assert_eq!(label_over(&[], ts(0.0), ts(1.0)), TruthLabel::NoSamples);
    }

    #[test]
    fn patch_majority_counts_other_classes_together() {
        use TerrainClass::{BeachGrass, Rock, Sand};
        // Row-major 2 x 3: sand, sand, rock / grass, sky (255), rock.
        let image = Array2::from_shape_vec(
            (2, 3),
            vec![
                Sand.code(),
                Sand.code(),
                Rock.code(),
                BeachGrass.code(),
                255,
                Rock.code(),
            ],
        )
        .expect("shape");
        let classes = [Sand, Rock];
        let m = patch_majorities(
            &image,
            &[vec![0, 1, 2], vec![3, 4, 5], vec![2, 5], vec![]],
            &classes,
            0.6,
        );
        assert_eq!((m[0].majority, m[0].is_pure), (Some(Sand), true));
        // Grass and sky are "other" (2 of 3): no scored class.
        assert_eq!((m[1].majority, m[1].scored_class()), (None, None));
        assert_eq!(m[2].scored_class(), Some(Rock));
        assert_eq!((m[3].majority_fraction, m[3].is_pure), (0.0, false));
    }
}
