//! [`KMeans`]: fitted centers, and the algorithm of Table 2-1.

use ndarray::{Array1, Array2, ArrayView1, ArrayView2};
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use terra_core::learn::{Fit, Predict};

use super::error::KMeansError;
use super::params::{EmptyClusterPolicy, KMeansParams};
use crate::data::check_finite;

/// A fitted k-means clustering.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    centers: Array2<f64>,
    assignments: Vec<usize>,
    within_cluster_sum_of_squares: f64,
    iterations: usize,
    skipped_replicates: usize,
}

impl KMeans {
    /// Cluster centers, `k x n_features`.
    pub fn centers(&self) -> ArrayView2<'_, f64> {
        self.centers.view()
    }

    /// Cluster of each training row.
    pub fn assignments(&self) -> &[usize] {
        &self.assignments
    }

    /// Sum over training rows of the squared distance to their center.
    pub fn within_cluster_sum_of_squares(&self) -> f64 {
        self.within_cluster_sum_of_squares
    }

    /// Iterations the winning replicate ran.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Replicates dropped for an empty cluster (`SkipReplicate` only).
    pub fn skipped_replicates(&self) -> usize {
        self.skipped_replicates
    }

    /// Index of the nearest center (ties to the lower index).
    pub fn nearest(&self, row: ArrayView1<'_, f64>) -> usize {
        nearest(&self.centers, row).0
    }
}

fn nearest(centers: &Array2<f64>, row: ArrayView1<'_, f64>) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (c, center) in centers.outer_iter().enumerate() {
        let d: f64 = center
            .iter()
            .zip(row.iter())
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        if d < best.1 {
            best = (c, d);
        }
    }
    best
}

struct Replicate {
    centers: Array2<f64>,
    assignments: Vec<usize>,
    wcss: f64,
    iterations: usize,
}

fn run_replicate(
    x: ArrayView2<'_, f64>,
    params: &KMeansParams,
    replicate: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Replicate, KMeansError> {
    let (n, d) = x.dim();
    let k = params.n_clusters;
    let init = sample(rng, n, k);
    let mut centers = Array2::zeros((k, d));
    for (c, i) in init.iter().enumerate() {
        centers.row_mut(c).assign(&x.row(i));
    }
    let mut assignments = vec![usize::MAX; n];
    let mut iterations = 0;
    for iteration in 1..=params.max_iterations {
        iterations = iteration;
        let mut changed = false;
        for (i, row) in x.outer_iter().enumerate() {
            let (c, _) = nearest(&centers, row);
            if assignments[i] != c {
                assignments[i] = c;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        let mut sums = Array2::<f64>::zeros((k, d));
        let mut counts = vec![0usize; k];
        for (i, row) in x.outer_iter().enumerate() {
            let c = assignments[i];
            counts[c] += 1;
            let mut s = sums.row_mut(c);
            s += &row;
        }
        if let Some(cluster) = counts.iter().position(|&c| c == 0) {
            return Err(KMeansError::EmptyCluster {
                replicate,
                iteration,
                cluster,
            });
        }
        for (c, mut s) in sums.outer_iter_mut().enumerate() {
            s /= counts[c] as f64;
        }
        centers = sums;
    }
    let wcss = x
        .outer_iter()
        .zip(&assignments)
        .map(|(row, &c)| {
            let center: ArrayView1<'_, f64> = centers.row(c);
            center
                .iter()
                .zip(row.iter())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        })
        .sum();
    Ok(Replicate {
        centers,
        assignments,
        wcss,
        iterations,
    })
}

impl Fit<ArrayView2<'_, f64>> for KMeansParams {
    type Model = KMeans;
    type Error = KMeansError;

    /// Cluster the rows of `x`.
    ///
    /// # Errors
    /// Bad parameters, fewer rows than clusters, non-finite values, or an
    /// empty cluster (see [`EmptyClusterPolicy`]).
    fn fit(&self, x: &ArrayView2<'_, f64>) -> Result<KMeans, KMeansError> {
        self.check()?;
        check_finite(x.view())?;
        if x.nrows() < self.n_clusters {
            return Err(KMeansError::TooFewSamples {
                n_samples: x.nrows(),
                n_clusters: self.n_clusters,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut best: Option<Replicate> = None;
        let mut skipped = 0;
        for r in 0..self.replicates {
            match run_replicate(x.view(), self, r, &mut rng) {
                Ok(rep) => {
                    if best.as_ref().is_none_or(|b| rep.wcss < b.wcss) {
                        best = Some(rep);
                    }
                }
                Err(e @ KMeansError::EmptyCluster { .. }) => match self.empty_cluster {
                    EmptyClusterPolicy::Error => return Err(e),
                    EmptyClusterPolicy::SkipReplicate => skipped += 1,
                },
                Err(e) => return Err(e),
            }
        }
        let best = best.ok_or(KMeansError::AllReplicatesFailed(self.replicates))?;
        Ok(KMeans {
            centers: best.centers,
            assignments: best.assignments,
            within_cluster_sum_of_squares: best.wcss,
            iterations: best.iterations,
            skipped_replicates: skipped,
        })
    }
}

impl Predict<ArrayView2<'_, f64>> for KMeans {
    type Output = Result<Vec<usize>, KMeansError>;

    /// Nearest center of each row.
    fn predict(&self, x: ArrayView2<'_, f64>) -> Self::Output {
        if x.ncols() != self.centers.ncols() {
            return Err(KMeansError::DimensionMismatch {
                expected: self.centers.ncols(),
                got: x.ncols(),
            });
        }
        check_finite(x)?;
        Ok(x.outer_iter().map(|row| self.nearest(row)).collect())
    }
}

impl KMeans {
    /// Squared distances of each row to each center (`n x k`).
    ///
    /// # Errors
    /// [`KMeansError::DimensionMismatch`] for a wrong width.
    pub fn squared_distances(&self, x: ArrayView2<'_, f64>) -> Result<Array2<f64>, KMeansError> {
        if x.ncols() != self.centers.ncols() {
            return Err(KMeansError::DimensionMismatch {
                expected: self.centers.ncols(),
                got: x.ncols(),
            });
        }
        let k = self.centers.nrows();
        let mut out = Array2::zeros((x.nrows(), k));
        for (mut o, row) in out.outer_iter_mut().zip(x.outer_iter()) {
            for (c, center) in self.centers.outer_iter().enumerate() {
                let diff: Array1<f64> = &center - &row;
                o[c] = diff.dot(&diff);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use ndarray::array;
    use proptest::prelude::*;

    fn blobs() -> Array2<f64> {
        let mut rows = Vec::new();
        for (cx, cy) in [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)] {
            for i in 0..10 {
                let t = f64::from(i);
                rows.push([cx + 0.1 * (t * 1.7).sin(), cy + 0.1 * (t * 2.3).cos()]);
            }
        }
        Array2::from(rows)
    }

    #[test]
    fn finds_three_blobs() -> Result<(), KMeansError> {
        let x = blobs();
        let model = KMeansParams::new(3).replicates(5).seed(3).fit(&x.view())?;
        let a = model.assignments();
        for b in 0..3 {
            assert!(a[b * 10..(b + 1) * 10].iter().all(|&c| c == a[b * 10]));
        }
        assert!(model.within_cluster_sum_of_squares() < 1.0);
        assert_eq!(model.predict(x.view())?, a.to_vec());
        Ok(())
    }

    #[test]
    fn empty_cluster_is_an_error_or_skipped() {
        // Three identical rows and k = 2: every init picks two equal centers,
        // and the tie rule sends everything to cluster 0.
        let x = array![[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]];
        let err = KMeansParams::new(2).fit(&x.view()).unwrap_err();
        assert!(matches!(
            err,
            KMeansError::EmptyCluster {
                replicate: 0,
                iteration: 1,
                cluster: 1
            }
        ));
        let err = KMeansParams::new(2)
            .empty_cluster(EmptyClusterPolicy::SkipReplicate)
            .fit(&x.view())
            .unwrap_err();
        assert_eq!(err, KMeansError::AllReplicatesFailed(5));
    }

    #[test]
    fn bad_input() {
        let x = array![[1.0], [f64::NAN]];
        assert!(matches!(
            KMeansParams::new(1).fit(&x.view()),
            Err(KMeansError::Data(_))
        ));
        let x = array![[1.0]];
        assert!(matches!(
            KMeansParams::new(2).fit(&x.view()),
            Err(KMeansError::TooFewSamples { .. })
        ));
        assert!(KMeansParams::new(0).fit(&x.view()).is_err());
    }

    proptest! {
        #[test]
        fn more_replicates_never_worse(seed in 0u64..50) {
            let x = blobs();
            let one = KMeansParams::new(3).replicates(1).seed(seed)
                .empty_cluster(EmptyClusterPolicy::SkipReplicate).fit(&x.view());
            let five = KMeansParams::new(3).replicates(5).seed(seed)
                .empty_cluster(EmptyClusterPolicy::SkipReplicate).fit(&x.view());
            if let (Ok(one), Ok(five)) = (one, five) {
                // The first replicate is shared (same seed, same stream).
                prop_assert!(five.within_cluster_sum_of_squares() <= one.within_cluster_sum_of_squares() + 1e-12);
            }
        }
    }
}
