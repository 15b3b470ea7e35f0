//! ROC curves (threshold sweeps), P(A) and the best operating point.

use ndarray::ArrayView2;
use terra_core::learn::argmax;

use super::MetricsError;

/// One point of a ROC curve: samples with score >= `threshold` are called
/// positive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RocPoint {
    /// Decision threshold (`+inf` for the origin point).
    pub threshold: f64,
    /// True positive fraction %TP/100 in [0, 1].
    pub true_positive_rate: f64,
    /// False positive fraction %FP/100 in [0, 1].
    pub false_positive_rate: f64,
}

impl RocPoint {
    /// `%TP − %FP` (as fractions), the quantity the thesis maximizes.
    pub fn informedness(&self) -> f64 {
        self.true_positive_rate - self.false_positive_rate
    }

    /// `%TP / (%TP + %FP)` (Tables 3-1, 5-1); `None` at the origin.
    pub fn tp_over_tp_plus_fp(&self) -> Option<f64> {
        let s = self.true_positive_rate + self.false_positive_rate;
        (s > 0.0).then(|| self.true_positive_rate / s)
    }
}

/// A ROC curve from the origin to the last threshold, with tied scores
/// grouped into one point.
#[derive(Debug, Clone, PartialEq)]
pub struct RocCurve {
    /// Points in order of decreasing threshold (increasing rates).
    pub points: Vec<RocPoint>,
    /// Number of positive samples.
    pub n_positive: usize,
    /// Number of negative samples.
    pub n_negative: usize,
}

impl RocCurve {
    /// Sweep the threshold over `scores` (higher = more positive).
    /// A score of `-inf` means "never called positive" (e.g. left
    /// unclassified at every threshold); such samples never enter the curve,
    /// which then ends before (1, 1).
    ///
    /// # Errors
    /// Length mismatch, NaN or `+inf` scores, no positives or no negatives.
    pub fn from_scores(scores: &[f64], is_positive: &[bool]) -> Result<Self, MetricsError> {
        if scores.len() != is_positive.len() {
            return Err(MetricsError::LengthMismatch(
                scores.len(),
                is_positive.len(),
            ));
        }
        for (index, &value) in scores.iter().enumerate() {
            if value.is_nan() || value == f64::INFINITY {
                return Err(MetricsError::BadValue {
                    index,
                    value,
                    reason: "scores must be finite or -inf",
                });
            }
        }
        let n_positive = is_positive.iter().filter(|&&p| p).count();
        let n_negative = is_positive.len() - n_positive;
        if n_positive == 0 || n_negative == 0 {
            return Err(MetricsError::OneSided {
                positives: n_positive,
                negatives: n_negative,
            });
        }
        let mut order: Vec<usize> = (0..scores.len())
            .filter(|&i| scores[i] > f64::NEG_INFINITY)
            .collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
        let mut points = vec![RocPoint {
            threshold: f64::INFINITY,
            true_positive_rate: 0.0,
            false_positive_rate: 0.0,
        }];
        let (mut tp, mut fp) = (0usize, 0usize);
        let mut k = 0;
        while k < order.len() {
            let t = scores[order[k]];
            while k < order.len() && scores[order[k]] == t {
                if is_positive[order[k]] {
                    tp += 1;
                } else {
                    fp += 1;
                }
                k += 1;
            }
            points.push(RocPoint {
                threshold: t,
                true_positive_rate: tp as f64 / n_positive as f64,
                false_positive_rate: fp as f64 / n_negative as f64,
            });
        }
        Ok(Self {
            points,
            n_positive,
            n_negative,
        })
    }

    /// Area under the curve, P(A), by trapezoids. Ties count one half, so
    /// for a complete curve this is the probability that a positive scores
    /// above a negative, plus half the probability that they tie. For a
    /// curve ending before (1, 1) it is the area under the part that exists.
    pub fn auc(&self) -> f64 {
        self.points
            .windows(2)
            .map(|w| {
                (w[1].false_positive_rate - w[0].false_positive_rate)
                    * (w[1].true_positive_rate + w[0].true_positive_rate)
                    / 2.0
            })
            .sum()
    }

    /// The point maximizing `%TP − %FP` (the highest threshold among ties).
    pub fn best_operating_point(&self) -> RocPoint {
        let mut best = self.points[0];
        for p in &self.points[1..] {
            if p.informedness() > best.informedness() {
                best = *p;
            }
        }
        best
    }

    /// The last point (every sample with a finite score called positive).
    pub fn end_point(&self) -> RocPoint {
        // Invariant: `points` always holds the origin.
        self.points[self.points.len() - 1]
    }

    /// `(false positive rate, true positive rate)` pairs for a figure: every
    /// `len / max_points`-th point (all of them for a short curve), then the
    /// end point, so at most about `max_points + 1`.
    pub fn thinned(&self, max_points: usize) -> Vec<(f64, f64)> {
        let step = (self.points.len() / max_points.max(1)).max(1);
        let end = self.end_point();
        self.points
            .iter()
            .step_by(step)
            .chain(std::iter::once(&end))
            .map(|p| (p.false_positive_rate, p.true_positive_rate))
            .collect()
    }

    /// The highest true positive rate at a false positive rate of at most
    /// `max_fp` (0 when no point qualifies).
    pub fn tp_rate_at_fp(&self, max_fp: f64) -> f64 {
        self.points
            .iter()
            .filter(|p| p.false_positive_rate <= max_fp + 1e-12)
            .map(|p| p.true_positive_rate)
            .fold(0.0, f64::max)
    }
}

fn check_shapes(
    scores: ArrayView2<'_, f64>,
    labels: &[i32],
    classes: &[i32],
) -> Result<(), MetricsError> {
    if scores.nrows() != labels.len() {
        return Err(MetricsError::LengthMismatch(scores.nrows(), labels.len()));
    }
    if scores.ncols() != classes.len() {
        return Err(MetricsError::LengthMismatch(scores.ncols(), classes.len()));
    }
    Ok(())
}

/// One-vs-rest ROC curve per class: column `c` of `scores` scores class
/// `classes[c]` against all others.
///
/// # Errors
/// Shape mismatches, or any [`RocCurve::from_scores`] error.
pub fn roc_one_vs_rest(
    scores: ArrayView2<'_, f64>,
    labels: &[i32],
    classes: &[i32],
) -> Result<Vec<RocCurve>, MetricsError> {
    check_shapes(scores, labels, classes)?;
    classes
        .iter()
        .enumerate()
        .map(|(c, &class)| {
            let truth: Vec<bool> = labels.iter().map(|&l| l == class).collect();
            RocCurve::from_scores(&scores.column(c).to_vec(), &truth)
        })
        .collect()
}

/// The thesis's ROC (2.1.4, Fig. 2-4): each sample is given its most
/// probable class if that probability is at least the threshold, else left
/// unclassified; sweeping the threshold traces one curve per class, ending
/// where nothing is unclassified. Columns of `probabilities` follow `classes`.
///
/// # Errors
/// Shape mismatches, or any [`RocCurve::from_scores`] error.
pub fn roc_unclassified_sweep(
    probabilities: ArrayView2<'_, f64>,
    labels: &[i32],
    classes: &[i32],
) -> Result<Vec<RocCurve>, MetricsError> {
    check_shapes(probabilities, labels, classes)?;
    let argmax: Vec<(usize, f64)> = probabilities
        .outer_iter()
        .map(|row| argmax(row.iter().copied()).unwrap_or((0, f64::NAN)))
        .collect();
    classes
        .iter()
        .enumerate()
        .map(|(c, &class)| {
            let scores: Vec<f64> = argmax
                .iter()
                .map(|&(b, p)| if b == c { p } else { f64::NEG_INFINITY })
                .collect();
            let truth: Vec<bool> = labels.iter().map(|&l| l == class).collect();
            RocCurve::from_scores(&scores, &truth)
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// P(positive score > negative score) + 0.5 P(tie), by brute force.
    fn mann_whitney(scores: &[f64], truth: &[bool]) -> f64 {
        let (mut wins, mut pairs) = (0.0, 0.0);
        for i in 0..scores.len() {
            for j in 0..scores.len() {
                if truth[i] && !truth[j] {
                    pairs += 1.0;
                    if scores[i] > scores[j] {
                        wins += 1.0;
                    } else if scores[i] == scores[j] {
                        wins += 0.5;
                    }
                }
            }
        }
        wins / pairs
    }

    #[test]
    fn perfect_and_best_point() -> Result<(), MetricsError> {
        let roc = RocCurve::from_scores(&[3.0, 2.0, 1.0, 0.0], &[true, true, false, false])?;
        assert_eq!(roc.auc(), 1.0);
        let best = roc.best_operating_point();
        assert_eq!(
            (
                best.true_positive_rate,
                best.false_positive_rate,
                best.threshold
            ),
            (1.0, 0.0, 2.0)
        );
        assert_eq!(best.tp_over_tp_plus_fp(), Some(1.0));
        assert!(RocCurve::from_scores(&[1.0], &[true]).is_err());
        assert!(RocCurve::from_scores(&[f64::NAN, 1.0], &[true, false]).is_err());
        Ok(())
    }

    #[test]
    fn unclassified_sweep_ends_at_full_assignment() -> Result<(), MetricsError> {
        let p = ndarray::array![[0.9, 0.1], [0.6, 0.4], [0.3, 0.7], [0.45, 0.55]];
        let curves = roc_unclassified_sweep(p.view(), &[1, 2, 2, 1], &[1, 2])?;
        let end = curves[0].end_point();
        // Class 1 is assigned to rows 0 and 1: one of two true, one of two false.
        assert_eq!(
            (end.true_positive_rate, end.false_positive_rate),
            (0.5, 0.5)
        );
        Ok(())
    }

    proptest! {
        #[test]
        fn auc_in_unit_interval_equals_mann_whitney_and_is_rescaling_invariant(
            data in proptest::collection::vec((-5i32..5, any::<bool>()), 2..40)
        ) {
            let scores: Vec<f64> = data.iter().map(|d| f64::from(d.0)).collect();
            let truth: Vec<bool> = data.iter().map(|d| d.1).collect();
            if let Ok(roc) = RocCurve::from_scores(&scores, &truth) {
                let auc = roc.auc();
                prop_assert!((0.0..=1.0).contains(&auc));
                prop_assert!((auc - mann_whitney(&scores, &truth)).abs() < 1e-12);
                let rescaled: Vec<f64> = scores.iter().map(|s| (0.3 * s).exp() * 7.0 - 2.0).collect();
                let roc2 = RocCurve::from_scores(&rescaled, &truth).unwrap();
                prop_assert!((roc2.auc() - auc).abs() < 1e-12);
            }
        }
    }
}
