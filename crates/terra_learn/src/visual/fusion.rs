//! Probabilities for the learner (5.2.2.3): the two stages combined,
//! eqs. 5-1 and 5-2.

use super::classifier::PatchClassification;
use super::novelty::NoveltyScore;

/// `[P(class 1), ..., P(class k), P(Unknown)]` of one patch.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassProbabilities {
    /// Known class labels (ascending, as the classifier's).
    pub labels: Vec<i32>,
    /// `P(class) = P(class | Known) P(Known)` (eq. 5-1).
    pub p_class: Vec<f64>,
    /// `P(Unknown) = P(Novel)` (eq. 5-2).
    pub p_unknown: f64,
}

impl ClassProbabilities {
    /// Sum of all probabilities (1 up to rounding).
    pub fn total(&self) -> f64 {
        self.p_class.iter().sum::<f64>() + self.p_unknown
    }

    /// The most probable outcome: `Some(label)` or `None` for Unknown
    /// (Unknown wins ties).
    pub fn most_probable(&self) -> Option<i32> {
        let mut best: Option<(i32, f64)> = None;
        for (&l, &p) in self.labels.iter().zip(&self.p_class) {
            if best.is_none_or(|(_, bp)| p > bp) {
                best = Some((l, p));
            }
        }
        match best {
            Some((l, p)) if p > self.p_unknown => Some(l),
            _ => None,
        }
    }
}

/// Combine the known-class posterior with the novelty detector's output
/// (eqs. 5-1, 5-2): `P(Known) = 1 - p_novel`, where `p_novel` is the share
/// of the patch's voting pixels judged novel. A patch the detector could not
/// score (`None`: no geometry or no pixels) is entirely Unknown.
///
/// # Example
/// ```
/// use terra_learn::visual::{ModeSet, NoveltyScore, PatchClassification, two_stage_probabilities};
/// let known = PatchClassification {
///     labels: vec![1, 2],
///     posterior: vec![0.75, 0.25],
///     best: 1,
///     best_posterior: 0.75,
///     modes_used: ModeSet::ALL,
///     mode_log_likelihood: [None, None, None],
/// };
/// let novelty = NoveltyScore { p_novel: 0.2, score: -0.3, pixels_used: 32 };
/// let p = two_stage_probabilities(&known, Some(&novelty));
/// assert!((p.p_class[0] - 0.6).abs() < 1e-12);
/// assert!((p.total() - 1.0).abs() < 1e-12);
/// assert_eq!(two_stage_probabilities(&known, None).p_unknown, 1.0);
/// ```
pub fn two_stage_probabilities(
    known: &PatchClassification,
    novelty: Option<&NoveltyScore>,
) -> ClassProbabilities {
    let p_novel = novelty.map_or(1.0, |n| {
        if n.p_novel.is_finite() {
            n.p_novel.clamp(0.0, 1.0)
        } else {
            1.0
        }
    });
    let p_known = 1.0 - p_novel;
    ClassProbabilities {
        labels: known.labels.clone(),
        p_class: known.posterior.iter().map(|&p| p * p_known).collect(),
        p_unknown: p_novel,
    }
}
