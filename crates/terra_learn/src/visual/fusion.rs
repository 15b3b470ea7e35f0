//! Probabilities for the learner (5.2.2.3): the two stages combined,
//! eqs. 5-1 and 5-2, as the one representation the learner hands to the
//! map: a [`TerrainPrediction`], `[P(class 1), ..., P(class k),
//! P(Unknown)]` (`terra_map`'s `FrameObservation::probabilities`, in its
//! legend's order).

use terra_core::prediction::{PredictionError, TerrainPrediction};

use super::classifier::PatchClassification;
use super::novelty::NoveltyScore;

/// Eqs. 5-1 and 5-2, the one place they are written: `p_known[i]` is
/// `P(class i | Known)` (any class order), `p_novel` the novelty detector's
/// `P(Novel)`. Returns `[P(class 1), ..., P(class k), P(Unknown)]` with
/// `P(class i) = P(class i | Known) (1 - P(Novel))` and
/// `P(Unknown) = P(Novel)`. The known posteriors are normalized to sum 1
/// first (a classifier's, up to rounding); `p_novel` is clamped to `[0, 1]`.
/// No known-class mass, or a non-finite `p_novel` (a patch the detector
/// could not score), makes the patch entirely Unknown.
///
/// # Errors
/// A known posterior that is negative or not finite (a classifier fault):
/// the result would not be a probability vector.
///
/// ```
/// use terra_learn::visual::two_stage;
/// let p = two_stage(&[0.5, 0.3, 0.2], 0.25)?;
/// assert!((p[0] - 0.375).abs() < 1e-12 && (p.p_unknown() - 0.25).abs() < 1e-12);
/// assert_eq!(two_stage(&[0.0, 0.0], 0.0)?.probabilities(), &[0.0, 0.0, 1.0]);
/// assert_eq!(two_stage(&[0.6, 0.4], f64::NAN)?.probabilities(), &[0.0, 0.0, 1.0]);
/// assert!(two_stage(&[1.5, -0.5], 0.1).is_err());
/// # Ok::<(), terra_core::prediction::PredictionError>(())
/// ```
pub fn two_stage(p_known: &[f64], p_novel: f64) -> Result<TerrainPrediction, PredictionError> {
    let total: f64 = p_known.iter().sum();
    if !(total > 0.0 && p_novel.is_finite()) {
        return Ok(TerrainPrediction::unknown(p_known.len()));
    }
    let p_novel = p_novel.clamp(0.0, 1.0);
    let mut out: Vec<f64> = p_known
        .iter()
        .map(|&p| (p / total) * (1.0 - p_novel))
        .collect();
    out.push(p_novel);
    TerrainPrediction::new(out)
}

/// [`two_stage`] for a classified patch and its novelty score, in the
/// classifier's label order (`known.labels`), *Unknown* last: a patch the
/// detector could not score (`None`: no geometry or no pixels) is entirely
/// Unknown.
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
/// let p = two_stage_probabilities(&known, Some(&novelty))?;
/// assert!((p[0] - 0.6).abs() < 1e-12 && (p[2] - 0.2).abs() < 1e-12);
/// assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
/// assert_eq!(two_stage_probabilities(&known, None)?.probabilities(), &[0.0, 0.0, 1.0]);
/// # Ok::<(), terra_core::prediction::PredictionError>(())
/// ```
///
/// # Errors
/// As [`two_stage`].
pub fn two_stage_probabilities(
    known: &PatchClassification,
    novelty: Option<&NoveltyScore>,
) -> Result<TerrainPrediction, PredictionError> {
    two_stage(&known.posterior, novelty.map_or(f64::NAN, |n| n.p_novel))
}
