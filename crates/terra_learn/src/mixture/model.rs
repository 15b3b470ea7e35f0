//! [`GaussianMixture`] and EM (Bilmes 1998, full covariances).

use ndarray::{Array1, Array2, ArrayView1, ArrayView2, Axis};
use rand::seq::SliceRandom;
use rand::seq::index::sample;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use terra_core::learn::{Fit, Predict, argmax};

use super::error::GmmError;
use super::params::{GmmInit, GmmParams};
use crate::data::check_finite;
use crate::kmeans::KMeansParams;

const LN_2PI: f64 = 1.837_877_066_409_345_5;
/// Components whose total responsibility falls below this are empty.
const MIN_COMPONENT_MASS: f64 = 1e-10;

/// A fitted Gaussian mixture `p(x) = sum_k w_k N(x | mu_k, Sigma_k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianMixture {
    weights: Array1<f64>,
    means: Array2<f64>,
    covariances: Vec<Array2<f64>>,
    /// Lower Cholesky factor of each covariance.
    cholesky: Vec<Array2<f64>>,
    /// `sum_i ln L_ii` per component.
    half_log_det: Vec<f64>,
    mean_log_likelihood: f64,
    iterations: usize,
    converged: bool,
}

/// Lower Cholesky factor, or `None` if `a` is not positive definite.
fn cholesky(a: &Array2<f64>) -> Option<Array2<f64>> {
    let d = a.nrows();
    let mut l = Array2::zeros((d, d));
    for j in 0..d {
        let mut s = a[[j, j]];
        for k in 0..j {
            s -= l[[j, k]] * l[[j, k]];
        }
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let ljj = s.sqrt();
        l[[j, j]] = ljj;
        for i in j + 1..d {
            let mut s = a[[i, j]];
            for k in 0..j {
                s -= l[[i, k]] * l[[j, k]];
            }
            l[[i, j]] = s / ljj;
        }
    }
    Some(l)
}

/// `|L^{-1} v|²` by forward substitution.
fn mahalanobis_sq(l: &Array2<f64>, v: &[f64], work: &mut [f64]) -> f64 {
    let d = v.len();
    let mut total = 0.0;
    for i in 0..d {
        let mut s = v[i];
        for k in 0..i {
            s -= l[[i, k]] * work[k];
        }
        let z = s / l[[i, i]];
        work[i] = z;
        total += z * z;
    }
    total
}

impl GaussianMixture {
    fn from_parameters(
        weights: Array1<f64>,
        means: Array2<f64>,
        covariances: Vec<Array2<f64>>,
    ) -> Result<Self, GmmError> {
        let mut cholesky_factors = Vec::with_capacity(covariances.len());
        let mut half_log_det = Vec::with_capacity(covariances.len());
        for (component, cov) in covariances.iter().enumerate() {
            let l = cholesky(cov).ok_or(GmmError::NotPositiveDefinite { component })?;
            half_log_det.push(l.diag().iter().map(|v| v.ln()).sum());
            cholesky_factors.push(l);
        }
        Ok(Self {
            weights,
            means,
            covariances,
            cholesky: cholesky_factors,
            half_log_det,
            mean_log_likelihood: f64::NEG_INFINITY,
            iterations: 0,
            converged: false,
        })
    }

    /// Component weights (sum to 1).
    pub fn weights(&self) -> &Array1<f64> {
        &self.weights
    }

    /// Component means, `k x d`.
    pub fn means(&self) -> &Array2<f64> {
        &self.means
    }

    /// Component covariances (`d x d` each, regularized).
    pub fn covariances(&self) -> &[Array2<f64>] {
        &self.covariances
    }

    /// Mean log-likelihood per training row at the end of EM.
    pub fn mean_log_likelihood(&self) -> f64 {
        self.mean_log_likelihood
    }

    /// EM iterations of the winning initialization.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Whether EM met the tolerance before the iteration limit.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// Number of features.
    pub fn n_features(&self) -> usize {
        self.means.ncols()
    }

    /// `ln w_k + ln N(x | mu_k, Sigma_k)` for each row and component, `n x k`.
    fn weighted_log_prob(&self, x: ArrayView2<'_, f64>) -> Array2<f64> {
        let (n, d) = x.dim();
        let k = self.weights.len();
        let mut out = Array2::zeros((n, k));
        let mut diff = vec![0.0; d];
        let mut work = vec![0.0; d];
        for (row, mut o) in x.outer_iter().zip(out.outer_iter_mut()) {
            for c in 0..k {
                for (j, v) in diff.iter_mut().enumerate() {
                    *v = row[j] - self.means[[c, j]];
                }
                let m = mahalanobis_sq(&self.cholesky[c], &diff, &mut work);
                o[c] = self.weights[c].ln() - 0.5 * (d as f64 * LN_2PI + m) - self.half_log_det[c];
            }
        }
        out
    }

    fn check_input(&self, x: ArrayView2<'_, f64>) -> Result<(), GmmError> {
        if x.ncols() != self.n_features() {
            return Err(GmmError::DimensionMismatch {
                expected: self.n_features(),
                got: x.ncols(),
            });
        }
        check_finite(x)?;
        Ok(())
    }

    /// Natural log of the mixture density at each row.
    ///
    /// # Errors
    /// Wrong width or non-finite input.
    pub fn log_density(&self, x: ArrayView2<'_, f64>) -> Result<Array1<f64>, GmmError> {
        self.check_input(x)?;
        let lp = self.weighted_log_prob(x);
        Ok(lp.outer_iter().map(|r| log_sum_exp(r)).collect())
    }

    /// Posterior probability of each component for each row (rows sum to 1).
    ///
    /// # Errors
    /// Wrong width or non-finite input.
    pub fn responsibilities(&self, x: ArrayView2<'_, f64>) -> Result<Array2<f64>, GmmError> {
        self.check_input(x)?;
        let mut lp = self.weighted_log_prob(x);
        for mut row in lp.outer_iter_mut() {
            let lse = log_sum_exp(row.view());
            row.mapv_inplace(|v| (v - lse).exp());
        }
        Ok(lp)
    }

    /// Mean log-density over the rows of `x` (held-out likelihood).
    ///
    /// # Errors
    /// Wrong width or non-finite input.
    pub fn score(&self, x: ArrayView2<'_, f64>) -> Result<f64, GmmError> {
        let ld = self.log_density(x)?;
        Ok(ld.mean().unwrap_or(f64::NEG_INFINITY))
    }
}

fn log_sum_exp(v: ArrayView1<'_, f64>) -> f64 {
    let m = v.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|&x| (x - m).exp()).sum::<f64>().ln()
}

/// M-step: parameters from responsibilities `resp` (`n x k`).
fn m_step(
    x: ArrayView2<'_, f64>,
    resp: &Array2<f64>,
    reg: f64,
) -> Result<GaussianMixture, GmmError> {
    let (n, d) = x.dim();
    let k = resp.ncols();
    let nk = resp.sum_axis(Axis(0));
    if let Some(component) = nk
        .iter()
        .position(|&m| m.partial_cmp(&MIN_COMPONENT_MASS) != Some(std::cmp::Ordering::Greater))
    {
        return Err(GmmError::EmptyComponent { component });
    }
    let means = resp.t().dot(&x) / nk.view().insert_axis(Axis(1));
    let mut covariances = Vec::with_capacity(k);
    for c in 0..k {
        let mut cov = Array2::<f64>::zeros((d, d));
        for (i, row) in x.outer_iter().enumerate() {
            let r = resp[[i, c]];
            if r == 0.0 {
                continue;
            }
            for a in 0..d {
                let da = row[a] - means[[c, a]];
                for b in 0..=a {
                    cov[[a, b]] += r * da * (row[b] - means[[c, b]]);
                }
            }
        }
        for a in 0..d {
            for b in 0..=a {
                let v = cov[[a, b]] / nk[c];
                cov[[a, b]] = v;
                cov[[b, a]] = v;
            }
            cov[[a, a]] += reg;
        }
        covariances.push(cov);
    }
    let weights = nk / n as f64;
    GaussianMixture::from_parameters(weights, means, covariances)
}

/// E-step: responsibilities and mean log-likelihood.
fn e_step(model: &GaussianMixture, x: ArrayView2<'_, f64>) -> (Array2<f64>, f64) {
    let mut lp = model.weighted_log_prob(x);
    let mut total = 0.0;
    for mut row in lp.outer_iter_mut() {
        let lse = log_sum_exp(row.view());
        total += lse;
        row.mapv_inplace(|v| (v - lse).exp());
    }
    (lp, total / x.nrows() as f64)
}

fn run_em(
    x: ArrayView2<'_, f64>,
    params: &GmmParams,
    rng: &mut ChaCha8Rng,
) -> Result<GaussianMixture, GmmError> {
    let (n, d) = x.dim();
    let k = params.n_components;
    let mut model = match params.init {
        GmmInit::KMeans => {
            let km = KMeansParams::new(k)
                .replicates(1)
                .seed(rng.random())
                .fit(&x)?;
            let mut resp = Array2::zeros((n, k));
            for (i, &c) in km.assignments().iter().enumerate() {
                resp[[i, c]] = 1.0;
            }
            m_step(x, &resp, params.reg_covar)?
        }
        GmmInit::RandomPoints => {
            let idx = sample(rng, n, k);
            let mut means = Array2::zeros((k, d));
            for (c, i) in idx.iter().enumerate() {
                means.row_mut(c).assign(&x.row(i));
            }
            let all = Array2::from_elem((n, 1), 1.0);
            let global = m_step(x, &all, params.reg_covar)?;
            let cov = global.covariances[0].clone();
            GaussianMixture::from_parameters(
                Array1::from_elem(k, 1.0 / k as f64),
                means,
                vec![cov; k],
            )?
        }
    };
    let mut previous = f64::NEG_INFINITY;
    for iteration in 1..=params.max_iterations {
        let (resp, ll) = e_step(&model, x);
        model.mean_log_likelihood = ll;
        model.iterations = iteration;
        if (ll - previous).abs() < params.tolerance {
            model.converged = true;
            return Ok(model);
        }
        previous = ll;
        model = m_step(x, &resp, params.reg_covar)?;
    }
    let (_, ll) = e_step(&model, x);
    model.mean_log_likelihood = ll;
    model.iterations = params.max_iterations;
    Ok(model)
}

impl Fit<ArrayView2<'_, f64>> for GmmParams {
    type Model = GaussianMixture;
    type Error = GmmError;

    /// Fit by EM from `n_init` initializations; keep the best likelihood.
    ///
    /// # Errors
    /// Bad parameters, fewer rows than components, non-finite data, or a
    /// degenerate component in every initialization (the first error is
    /// returned).
    fn fit(&self, x: &ArrayView2<'_, f64>) -> Result<GaussianMixture, GmmError> {
        self.check()?;
        check_finite(x.view())?;
        if x.nrows() < self.n_components || x.ncols() == 0 {
            return Err(GmmError::TooFewSamples {
                n_samples: x.nrows(),
                n_components: self.n_components,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut best: Option<GaussianMixture> = None;
        let mut first_error = None;
        for _ in 0..self.n_init {
            match run_em(x.view(), self, &mut rng) {
                Ok(m) => {
                    if best
                        .as_ref()
                        .is_none_or(|b| m.mean_log_likelihood > b.mean_log_likelihood)
                    {
                        best = Some(m);
                    }
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match (best, first_error) {
            (Some(m), _) => Ok(m),
            (None, Some(e)) => Err(e),
            (None, None) => Err(GmmError::InvalidParameter("no initialization ran".into())),
        }
    }
}

impl Predict<ArrayView2<'_, f64>> for GaussianMixture {
    type Output = Result<Vec<usize>, GmmError>;

    /// Most responsible component of each row.
    fn predict(&self, x: ArrayView2<'_, f64>) -> Self::Output {
        let r = self.responsibilities(x)?;
        Ok(r.outer_iter()
            .map(|row| argmax(row.iter().copied()).map_or(0, |b| b.0))
            .collect())
    }
}

/// Result of [`select_n_components`].
#[derive(Debug, Clone)]
pub struct ComponentSelection {
    /// Candidate component counts, as given.
    pub candidates: Vec<usize>,
    /// Mean held-out log-likelihood per row for each candidate (NEG_INFINITY
    /// where a fold could not be fitted).
    pub held_out_log_likelihood: Vec<f64>,
    /// The candidate with the highest held-out likelihood.
    pub best: usize,
    /// The best candidate refitted on all the data.
    pub model: GaussianMixture,
}

/// Choose the number of components by `folds`-fold cross-validated
/// log-likelihood, then refit the winner on all rows.
///
/// # Errors
/// Empty candidates, `folds < 2` or more folds than rows, or no candidate
/// that fits.
pub fn select_n_components(
    params: &GmmParams,
    x: ArrayView2<'_, f64>,
    candidates: &[usize],
    folds: usize,
    seed: u64,
) -> Result<ComponentSelection, GmmError> {
    check_finite(x)?;
    let n = x.nrows();
    if candidates.is_empty() || folds < 2 || folds > n {
        return Err(GmmError::InvalidParameter(format!(
            "need candidates and 2 <= folds <= rows ({n}), got {} candidates, {folds} folds",
            candidates.len()
        )));
    }
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let fold_of: Vec<usize> = {
        let mut f = vec![0; n];
        for (pos, &i) in perm.iter().enumerate() {
            f[i] = pos % folds;
        }
        f
    };
    let jobs: Vec<(usize, usize)> = (0..candidates.len())
        .flat_map(|c| (0..folds).map(move |f| (c, f)))
        .collect();
    let scores: Vec<f64> = jobs
        .par_iter()
        .map(|&(c, f)| {
            let train: Vec<usize> = (0..n).filter(|&i| fold_of[i] != f).collect();
            let test: Vec<usize> = (0..n).filter(|&i| fold_of[i] == f).collect();
            let xt = x.select(Axis(0), &train);
            let xs = x.select(Axis(0), &test);
            let p = GmmParams {
                n_components: candidates[c],
                ..params.clone()
            };
            p.fit(&xt.view())
                .and_then(|m| m.score(xs.view()))
                .unwrap_or(f64::NEG_INFINITY)
        })
        .collect();
    let held_out: Vec<f64> = (0..candidates.len())
        .map(|c| scores[c * folds..(c + 1) * folds].iter().sum::<f64>() / folds as f64)
        .collect();
    let mut best_idx = 0;
    for (i, &s) in held_out.iter().enumerate() {
        if s > held_out[best_idx] {
            best_idx = i;
        }
    }
    let best = candidates[best_idx];
    let model = GmmParams {
        n_components: best,
        ..params.clone()
    }
    .fit(&x)?;
    Ok(ComponentSelection {
        candidates: candidates.to_vec(),
        held_out_log_likelihood: held_out,
        best,
        model,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;
    use ndarray::array;
    use proptest::prelude::*;

    fn two_blobs(seed: u64) -> Array2<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut x = Array2::zeros((80, 2));
        for i in 0..80 {
            let (cx, cy) = if i < 40 { (0.0, 0.0) } else { (6.0, 3.0) };
            x[[i, 0]] = cx + rng.random_range(-1.0..1.0);
            x[[i, 1]] = cy + 0.5 * rng.random_range(-1.0..1.0);
        }
        x
    }

    #[test]
    fn single_gaussian_matches_closed_form() -> Result<(), GmmError> {
        let x = array![[0.0, 1.0], [2.0, 0.0], [1.0, 3.0], [3.0, 2.0]];
        let g = GmmParams::new(1).reg_covar(0.0).fit(&x.view())?;
        assert!((g.means()[[0, 0]] - 1.5).abs() < 1e-12);
        assert!((g.means()[[0, 1]] - 1.5).abs() < 1e-12);
        // Biased covariance: var(x0) = 1.25.
        assert!((g.covariances()[0][[0, 0]] - 1.25).abs() < 1e-12);
        // Log-density at the mean: -ln(2 pi) - 0.5 ln det.
        let c = &g.covariances()[0];
        let det = c[[0, 0]] * c[[1, 1]] - c[[0, 1]] * c[[1, 0]];
        let want = -(2.0 * std::f64::consts::PI).ln() - 0.5 * det.ln();
        let got = g.log_density(array![[1.5, 1.5]].view())?[0];
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        Ok(())
    }

    #[test]
    fn separates_two_blobs_and_selects_two() -> Result<(), GmmError> {
        let x = two_blobs(1);
        let g = GmmParams::new(2).seed(5).fit(&x.view())?;
        let a = g.predict(x.view())?;
        assert!(a[..40].iter().all(|&c| c == a[0]));
        assert!(a[40..].iter().all(|&c| c == a[40]));
        assert_ne!(a[0], a[40]);
        let sel = select_n_components(&GmmParams::new(1).seed(2), x.view(), &[1, 2], 4, 9)?;
        assert_eq!(sel.best, 2, "{:?}", sel.held_out_log_likelihood);
        Ok(())
    }

    #[test]
    fn degenerate_input_is_an_error() {
        let x = array![[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]];
        assert!(GmmParams::new(1).reg_covar(0.0).fit(&x.view()).is_err());
        assert!(GmmParams::new(1).fit(&x.view()).is_ok()); // reg_covar keeps it positive definite
        assert!(GmmParams::new(4).fit(&x.view()).is_err());
        let nan = array![[f64::NAN, 1.0]];
        assert!(GmmParams::new(1).fit(&nan.view()).is_err());
    }

    proptest! {
        #[test]
        fn responsibilities_sum_to_one(seed in 0u64..20, px in -10.0f64..10.0, py in -10.0f64..10.0) {
            let x = two_blobs(seed);
            let g = GmmParams::new(2).init(GmmInit::RandomPoints).seed(seed).fit(&x.view()).unwrap();
            let r = g.responsibilities(array![[px, py]].view()).unwrap();
            prop_assert!((r.sum() - 1.0).abs() < 1e-12);
            prop_assert!(r.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }
}
