//! Sweeping a threshold on the posterior of each sample's decided class:
//! the combined ROC over all classes of 5.1.4.1 (Tables 5-1, 5-2) and the
//! fraction-classified-vs-confidence curve of 2.1.4, from one sweep.

/// A sample's decision: `(decided class index, its posterior)`; `None`
/// when the classifier could not label it.
pub type Decision = (Option<usize>, f64);

/// One step of [`posterior_sweep`]: every sample whose posterior is at
/// least `threshold` is labelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepStep {
    /// The posterior threshold of this step (one distinct posterior).
    pub threshold: f64,
    /// Samples labelled at this threshold.
    pub labelled: usize,
    /// Of those, labelled with their true class.
    pub correct: usize,
}

/// One step per distinct finite posterior, highest first: `items[i]` is
/// `(posterior, labelled right?)` of sample `i`. Ties make one step (a
/// threshold cannot separate them); non-finite posteriors never enter.
pub fn posterior_sweep(items: &[(f64, bool)]) -> Vec<SweepStep> {
    let mut order: Vec<usize> = (0..items.len())
        .filter(|&i| items[i].0.is_finite())
        .collect();
    order.sort_by(|&a, &b| items[b].0.total_cmp(&items[a].0));
    let mut steps = Vec::new();
    let (mut labelled, mut correct) = (0usize, 0usize);
    while labelled < order.len() {
        let threshold = items[order[labelled]].0;
        while labelled < order.len() && items[order[labelled]].0 == threshold {
            correct += usize::from(items[order[labelled]].1);
            labelled += 1;
        }
        steps.push(SweepStep {
            threshold,
            labelled,
            correct,
        });
    }
    steps
}

/// One point of the combined ROC (fractions of all test samples).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OperatingPoint {
    /// Posterior threshold: samples whose decided class has a lower
    /// posterior are left unclassified (`inf` at the origin).
    pub threshold: f64,
    /// Correctly labelled / test samples.
    pub true_positive: f64,
    /// Wrongly labelled / test samples.
    pub false_positive: f64,
}

impl OperatingPoint {
    /// `%TP / (%TP + %FP)`: the share of labelled samples labelled right.
    pub fn tp_over_tp_plus_fp(&self) -> Option<f64> {
        let s = self.true_positive + self.false_positive;
        (s > 0.0).then(|| self.true_positive / s)
    }
}

/// The combined ROC over all classes (5.1.4.1): the origin, then one point
/// per distinct posterior, in decreasing threshold order, ending where
/// nothing is left unclassified. `truth[i]` is the true class index of
/// sample `i`; the fractions are of all `min(decisions, truth)` samples,
/// undecided ones included. Empty input gives only the origin.
///
/// ```
/// use terra_learn::metrics::{best_point, combined_roc};
/// let roc = combined_roc(&[(Some(0), 0.9), (Some(1), 0.8), (None, 0.0)], &[0, 0, 1]);
/// assert_eq!(roc.len(), 3);
/// assert_eq!(best_point(&roc).map(|p| p.threshold), Some(0.9));
/// ```
pub fn combined_roc(decisions: &[Decision], truth: &[usize]) -> Vec<OperatingPoint> {
    let n = decisions.len().min(truth.len());
    let items: Vec<(f64, bool)> = (0..n)
        .map(|i| match decisions[i] {
            (Some(c), p) => (p, c == truth[i]),
            (None, _) => (f64::NAN, false),
        })
        .collect();
    let denom = n.max(1) as f64;
    std::iter::once(OperatingPoint {
        threshold: f64::INFINITY,
        true_positive: 0.0,
        false_positive: 0.0,
    })
    .chain(posterior_sweep(&items).into_iter().map(|s| OperatingPoint {
        threshold: s.threshold,
        true_positive: s.correct as f64 / denom,
        false_positive: (s.labelled - s.correct) as f64 / denom,
    }))
    .collect()
}

/// The point of `roc` with the largest `%TP − %FP` (the highest threshold
/// among ties).
pub fn best_point(roc: &[OperatingPoint]) -> Option<OperatingPoint> {
    roc.iter().copied().fold(None, |best, p| match best {
        Some(b) if b.true_positive - b.false_positive >= p.true_positive - p.false_positive => {
            Some(b)
        }
        _ => Some(p),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_roc_counts_right_and_wrong_over_all_samples() {
        // Four samples: right at 0.9, wrong at 0.8, right at 0.6, unlabelled.
        let d: Vec<Decision> = vec![
            (Some(0), 0.9),
            (Some(1), 0.8),
            (Some(2), 0.6),
            (None, f64::NEG_INFINITY),
        ];
        let truth = [0, 0, 2, 1];
        let roc = combined_roc(&d, &truth);
        assert_eq!(roc.len(), 4);
        assert_eq!((roc[1].true_positive, roc[1].false_positive), (0.25, 0.0));
        assert_eq!((roc[2].true_positive, roc[2].false_positive), (0.25, 0.25));
        assert_eq!((roc[3].true_positive, roc[3].false_positive), (0.5, 0.25));
        let best = best_point(&roc).expect("points");
        // 0.25 - 0 ties with 0.5 - 0.25: the higher threshold wins.
        assert_eq!(best.threshold, 0.9);
        assert_eq!(best.tp_over_tp_plus_fp(), Some(1.0));
        assert_eq!(roc[3].tp_over_tp_plus_fp(), Some(0.5 / 0.75));
    }

    #[test]
    fn tied_posteriors_make_one_point() {
        let d: Vec<Decision> = vec![(Some(0), 0.7), (Some(1), 0.7)];
        let roc = combined_roc(&d, &[0, 0]);
        assert_eq!(roc.len(), 2);
        assert_eq!((roc[1].true_positive, roc[1].false_positive), (0.5, 0.5));
        assert_eq!(combined_roc(&[], &[]).len(), 1);
    }

    #[test]
    fn a_decided_sample_with_a_nan_posterior_is_never_labelled() {
        let steps = posterior_sweep(&[(f64::NAN, true), (0.5, true), (0.5, false), (0.2, true)]);
        let got: Vec<(f64, usize, usize)> = steps
            .iter()
            .map(|s| (s.threshold, s.labelled, s.correct))
            .collect();
        assert_eq!(got, vec![(0.5, 2, 1), (0.2, 3, 2)]);
    }
}
