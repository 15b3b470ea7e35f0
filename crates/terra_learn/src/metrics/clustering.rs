//! "Maximum classification accuracy" of a clustering (2.2.4, Table 2-2).

use super::MetricsError;

/// Accuracy of a clustering against true classes, with the mapping used.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusteringAccuracy {
    /// Fraction of samples whose cluster maps to their true class, in [0, 1].
    pub accuracy: f64,
    /// Class assigned to each cluster (`None` for a cluster left unmapped,
    /// possible only in the one-to-one variant with more clusters than classes).
    pub class_of_cluster: Vec<Option<usize>>,
}

fn contingency(clusters: &[usize], classes: &[usize]) -> Result<Vec<Vec<usize>>, MetricsError> {
    if clusters.len() != classes.len() {
        return Err(MetricsError::LengthMismatch(clusters.len(), classes.len()));
    }
    if clusters.is_empty() {
        return Err(MetricsError::TooFewSamples { needed: 1, got: 0 });
    }
    let k = clusters.iter().max().map_or(0, |m| m + 1);
    let c = classes.iter().max().map_or(0, |m| m + 1);
    let mut table = vec![vec![0usize; c]; k];
    for (&a, &b) in clusters.iter().zip(classes) {
        table[a][b] += 1;
    }
    Ok(table)
}

/// The thesis's metric: "the largest fraction of terrain that can be
/// classified correctly, subject to the limitation that all terrain within
/// the same cluster must be assigned the same class label" — each cluster
/// takes its majority class, so several clusters may share a class
/// ("it does not penalize ... finer distinctions"), and the score is at
/// least the fraction of the most common class.
///
/// # Errors
/// Length mismatch or empty input.
pub fn max_clustering_accuracy(
    clusters: &[usize],
    classes: &[usize],
) -> Result<ClusteringAccuracy, MetricsError> {
    let table = contingency(clusters, classes)?;
    let mut correct = 0;
    let mut class_of_cluster = Vec::with_capacity(table.len());
    for row in &table {
        let (best, count) = row
            .iter()
            .enumerate()
            .fold((0, 0), |acc, (j, &v)| if v > acc.1 { (j, v) } else { acc });
        correct += count;
        class_of_cluster.push((count > 0).then_some(best));
    }
    Ok(ClusteringAccuracy {
        accuracy: correct as f64 / clusters.len() as f64,
        class_of_cluster,
    })
}

/// The stricter variant: the best one-to-one mapping of clusters to classes
/// (best label permutation, Hungarian algorithm).
///
/// # Errors
/// Length mismatch or empty input.
pub fn best_permutation_accuracy(
    clusters: &[usize],
    classes: &[usize],
) -> Result<ClusteringAccuracy, MetricsError> {
    let table = contingency(clusters, classes)?;
    let k = table.len();
    let c = table[0].len();
    let size = k.max(c);
    let max_count = clusters.len() as i64;
    // Square cost matrix: maximize matches = minimize (max - count).
    let cost: Vec<Vec<i64>> = (0..size)
        .map(|i| {
            (0..size)
                .map(|j| {
                    max_count
                        - if i < k && j < c {
                            table[i][j] as i64
                        } else {
                            0
                        }
                })
                .collect()
        })
        .collect();
    let assignment = hungarian(&cost);
    let mut correct = 0;
    let mut class_of_cluster = vec![None; k];
    for (i, &j) in assignment.iter().enumerate() {
        if i < k && j < c {
            correct += table[i][j];
            class_of_cluster[i] = Some(j);
        }
    }
    Ok(ClusteringAccuracy {
        accuracy: correct as f64 / clusters.len() as f64,
        class_of_cluster,
    })
}

/// Minimum-cost perfect assignment on a square matrix (Kuhn–Munkres with
/// potentials, O(n³)). Returns the column of each row.
fn hungarian(cost: &[Vec<i64>]) -> Vec<usize> {
    let n = cost.len();
    let inf = i64::MAX / 4;
    let mut u = vec![0i64; n + 1];
    let mut v = vec![0i64; n + 1];
    let mut p = vec![0usize; n + 1]; // row matched to column j (1-based), 0 = none
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut row_to_col = vec![0; n];
    for j in 1..=n {
        if p[j] > 0 {
            row_to_col[p[j] - 1] = j - 1;
        }
    }
    row_to_col
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn permutations(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for p in permutations(n - 1) {
            for pos in 0..=p.len() {
                let mut q = p.clone();
                q.insert(pos, n - 1);
                out.push(q);
            }
        }
        out
    }

    #[test]
    fn thesis_metric_allows_finer_clusters() -> Result<(), MetricsError> {
        // Two clusters both mostly class 0: thesis metric maps both to 0.
        let clusters = [0, 0, 0, 1, 1, 1];
        let classes = [0, 0, 1, 0, 0, 0];
        assert_eq!(
            max_clustering_accuracy(&clusters, &classes)?.accuracy,
            5.0 / 6.0
        );
        assert_eq!(
            best_permutation_accuracy(&clusters, &classes)?.accuracy,
            4.0 / 6.0
        );
        Ok(())
    }

    proptest! {
        #[test]
        fn hungarian_matches_brute_force(
            pairs in proptest::collection::vec((0usize..4, 0usize..4), 1..40)
        ) {
            let clusters: Vec<usize> = pairs.iter().map(|p| p.0).collect();
            let classes: Vec<usize> = pairs.iter().map(|p| p.1).collect();
            let got = best_permutation_accuracy(&clusters, &classes).unwrap().accuracy;
            let table = contingency(&clusters, &classes).unwrap();
            let size = table.len().max(table[0].len());
            let mut best = 0;
            for perm in permutations(size) {
                let s: usize = perm.iter().enumerate()
                    .filter(|&(i, &j)| i < table.len() && j < table[0].len())
                    .map(|(i, &j)| table[i][j]).sum();
                best = best.max(s);
            }
            prop_assert!((got - best as f64 / clusters.len() as f64).abs() < 1e-12);
            let thesis = max_clustering_accuracy(&clusters, &classes).unwrap().accuracy;
            prop_assert!(thesis >= got - 1e-12);
        }
    }
}
