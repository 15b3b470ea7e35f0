//! The confusion matrix of a classifier that may also decline to decide
//! (a patch left unclassified, a segment below the confidence threshold).

/// Counts of `(true class, decided class)` over classes `0..k`, with one
/// more column for "no decision".
///
/// ```
/// use terra_learn::metrics::ConfusionMatrix;
/// let m = ConfusionMatrix::from_pairs(2, [(0, Some(0)), (0, Some(1)), (1, Some(1)), (1, None)]);
/// assert_eq!(m.correct(), 2);
/// assert_eq!(m.recall(0), Some(0.5));
/// assert_eq!(m.false_positives(1), 1);
/// assert_eq!(m.decided_rows(), vec![vec![1, 1], vec![0, 1]]);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfusionMatrix {
    /// `k` rows of `k + 1` counts; the last column is "no decision".
    counts: Vec<Vec<usize>>,
}

impl ConfusionMatrix {
    /// An empty matrix over `k` classes.
    pub fn new(k: usize) -> Self {
        ConfusionMatrix {
            counts: vec![vec![0; k + 1]; k],
        }
    }

    /// A matrix over `k` classes counting `pairs` (see [`add`](Self::add)).
    pub fn from_pairs(k: usize, pairs: impl IntoIterator<Item = (usize, Option<usize>)>) -> Self {
        let mut m = Self::new(k);
        for (truth, decided) in pairs {
            m.add(truth, decided);
        }
        m
    }

    /// Count one sample of class `truth` decided as `decided` (`None`: no
    /// decision). A class outside `0..k` is not counted and gives `false`.
    pub fn add(&mut self, truth: usize, decided: Option<usize>) -> bool {
        let k = self.classes();
        let column = decided.unwrap_or(k);
        if truth >= k || column > k {
            return false;
        }
        self.counts[truth][column] += 1;
        true
    }

    /// Number of classes `k`.
    pub fn classes(&self) -> usize {
        self.counts.len()
    }

    /// Samples counted.
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }

    /// Samples decided as their true class.
    pub fn correct(&self) -> usize {
        (0..self.classes()).map(|c| self.counts[c][c]).sum()
    }

    /// Samples with no decision.
    pub fn undecided(&self) -> usize {
        let k = self.classes();
        self.counts.iter().map(|row| row[k]).sum()
    }

    /// Samples of true class `c` (decided or not); 0 outside `0..k`.
    pub fn positives(&self, c: usize) -> usize {
        self.counts.get(c).map_or(0, |row| row.iter().sum())
    }

    /// Samples of other classes decided as `c`.
    pub fn false_positives(&self, c: usize) -> usize {
        (0..self.classes())
            .filter(|&t| t != c)
            .map(|t| self.counts[t].get(c).copied().unwrap_or(0))
            .sum()
    }

    /// %TP of class `c`: its samples decided as `c` over all its samples;
    /// `None` when it has none.
    pub fn recall(&self, c: usize) -> Option<f64> {
        let n = self.positives(c);
        (n > 0).then(|| self.counts[c][c] as f64 / n as f64)
    }

    /// Correct over all samples; `None` when there are none.
    pub fn accuracy(&self) -> Option<f64> {
        let n = self.total();
        (n > 0).then(|| self.correct() as f64 / n as f64)
    }

    /// Mean [`recall`](Self::recall) over the classes that have samples;
    /// `None` when none has.
    pub fn balanced_accuracy(&self) -> Option<f64> {
        let recalls: Vec<f64> = (0..self.classes()).filter_map(|c| self.recall(c)).collect();
        (!recalls.is_empty()).then(|| recalls.iter().sum::<f64>() / recalls.len() as f64)
    }

    /// `k × k` counts `[true][decided]`, the undecided left out.
    pub fn decided_rows(&self) -> Vec<Vec<usize>> {
        let k = self.classes();
        self.counts.iter().map(|row| row[..k].to_vec()).collect()
    }

    /// `k × (k + 1)` counts `[true][decided]`, the last column undecided.
    pub fn rows_with_undecided(&self) -> Vec<Vec<usize>> {
        self.counts.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_rates_and_out_of_range_classes() {
        let mut m = ConfusionMatrix::new(3);
        assert_eq!(m.accuracy(), None);
        assert_eq!(m.balanced_accuracy(), None);
        assert!(m.add(0, Some(0)));
        assert!(m.add(0, Some(0)));
        assert!(m.add(0, Some(2)));
        assert!(m.add(2, None));
        assert!(!m.add(3, Some(0)));
        assert!(!m.add(0, Some(4)));
        assert_eq!((m.total(), m.correct(), m.undecided()), (4, 2, 1));
        assert_eq!(m.recall(0), Some(2.0 / 3.0));
        assert_eq!(m.recall(1), None);
        assert_eq!(m.recall(2), Some(0.0));
        assert_eq!(m.false_positives(2), 1);
        assert_eq!(m.accuracy(), Some(0.5));
        assert_eq!(m.balanced_accuracy(), Some(1.0 / 3.0));
        assert_eq!(m.rows_with_undecided()[2], vec![0, 0, 0, 1]);
        assert_eq!(m.decided_rows()[0], vec![2, 0, 1]);
    }
}
