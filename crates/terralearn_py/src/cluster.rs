//! `terra_learn::kmeans` (Table 2-1) and `terra_learn::mixture` (EM with
//! full covariances); the scikit-learn-style `KMeans` and
//! `GaussianMixture` are Python over these.

use ndarray::{Array1, Array3, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use terra_core::learn::Fit;
use terra_learn::kmeans::{KMeans, KMeansParams};
use terra_learn::mixture::{GaussianMixture, GmmInit, GmmParams};

use crate::convert::{array, rust_err, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyKMeans>()?;
    m.add_class::<PyGaussianMixture>()?;
    Ok(())
}

fn check_width(shape: &[usize], d: usize) -> PyResult<()> {
    if shape[1] != d {
        return Err(value_error(
            "X",
            format!("has {} features per row but the model uses {d}", shape[1]),
        ));
    }
    Ok(())
}

/// A fitted k-means clustering.
#[pyclass(name = "KMeansModel", module = "terralearn._terralearn", frozen)]
pub struct PyKMeans {
    model: KMeans,
}

#[pymethods]
impl PyKMeans {
    /// Cluster the rows of `x` `(n, d)` float64: `replicates` seeded starts,
    /// the lowest within-cluster sum of squares kept.
    #[staticmethod]
    #[pyo3(signature = (x, n_clusters, *, max_iterations = 100, replicates = 5, seed = 42))]
    fn fit(
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        n_clusters: usize,
        max_iterations: usize,
        replicates: usize,
        seed: u64,
    ) -> PyResult<Self> {
        let a = array::<f64, Ix2>(x, "X", "float64")?;
        let v = a.as_array();
        let params = KMeansParams::new(n_clusters)
            .max_iterations(max_iterations)
            .replicates(replicates)
            .seed(seed);
        let model = py
            .detach(|| params.fit(&v))
            .map_err(|e| rust_err("k-means", &e))?;
        Ok(PyKMeans { model })
    }

    /// Cluster centers `(k, d)`.
    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.model.centers().to_owned().into_pyarray(py)
    }

    /// Cluster of each training row.
    #[getter]
    fn assignments<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        Array1::from_iter(self.model.assignments().iter().map(|&a| a as i64)).into_pyarray(py)
    }

    /// Within-cluster sum of squares of the kept replicate.
    #[getter]
    fn within_cluster_sum_of_squares(&self) -> f64 {
        self.model.within_cluster_sum_of_squares()
    }

    /// Iterations of the kept replicate.
    #[getter]
    fn iterations(&self) -> usize {
        self.model.iterations()
    }

    /// Squared distances `(n, k)` of rows of `x` to the centers.
    fn squared_distances<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = array::<f64, Ix2>(x, "X", "float64")?;
        check_width(a.shape(), self.model.centers().ncols())?;
        let v = a.as_array();
        let d = py
            .detach(|| self.model.squared_distances(v))
            .map_err(|e| rust_err("k-means distances", &e))?;
        Ok(d.into_pyarray(py))
    }
}

/// A fitted Gaussian mixture.
#[pyclass(
    name = "GaussianMixtureModel",
    module = "terralearn._terralearn",
    frozen
)]
pub struct PyGaussianMixture {
    model: GaussianMixture,
}

#[pymethods]
impl PyGaussianMixture {
    /// Fit by EM from `n_init` seeded initializations (`init`: `"kmeans"`
    /// or `"random"`), keeping the best likelihood.
    #[staticmethod]
    #[pyo3(signature = (x, n_components, *, reg_covar = 1e-6, tol = 1e-3, max_iterations = 100, n_init = 3, init = "kmeans", seed = 42))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        n_components: usize,
        reg_covar: f64,
        tol: f64,
        max_iterations: usize,
        n_init: usize,
        init: &str,
        seed: u64,
    ) -> PyResult<Self> {
        let a = array::<f64, Ix2>(x, "X", "float64")?;
        let init = match init {
            "kmeans" => GmmInit::KMeans,
            "random" => GmmInit::RandomPoints,
            other => {
                return Err(value_error(
                    "init_params",
                    format!("{other:?}: expected \"kmeans\" or \"random\""),
                ));
            }
        };
        let params = GmmParams::new(n_components)
            .reg_covar(reg_covar)
            .tolerance(tol)
            .max_iterations(max_iterations)
            .n_init(n_init)
            .init(init)
            .seed(seed);
        let v = a.as_array();
        let model = py
            .detach(|| params.fit(&v))
            .map_err(|e| rust_err("Gaussian mixture", &e))?;
        Ok(PyGaussianMixture { model })
    }

    /// Component weights `(k,)`.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.model.weights().clone().into_pyarray(py)
    }

    /// Component means `(k, d)`.
    #[getter]
    fn means<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.model.means().clone().into_pyarray(py)
    }

    /// Component covariances `(k, d, d)`.
    #[getter]
    fn covariances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let covs = self.model.covariances();
        let d = self.model.n_features();
        let flat: Vec<f64> = covs.iter().flat_map(|c| c.iter().copied()).collect();
        let a = Array3::from_shape_vec((covs.len(), d, d), flat)
            .map_err(|e| rust_err("covariances", &e))?;
        Ok(a.into_pyarray(py))
    }

    /// Whether EM converged.
    #[getter]
    fn converged(&self) -> bool {
        self.model.converged()
    }

    /// EM iterations of the kept fit.
    #[getter]
    fn iterations(&self) -> usize {
        self.model.iterations()
    }

    /// Mean log-likelihood of the training data.
    #[getter]
    fn mean_log_likelihood(&self) -> f64 {
        self.model.mean_log_likelihood()
    }

    /// Log density of each row of `x`.
    fn log_density<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = array::<f64, Ix2>(x, "X", "float64")?;
        check_width(a.shape(), self.model.n_features())?;
        let v = a.as_array();
        let d = py
            .detach(|| self.model.log_density(v))
            .map_err(|e| rust_err("log density", &e))?;
        Ok(d.into_pyarray(py))
    }

    /// Responsibilities `(n, k)` of each component for each row of `x`.
    fn responsibilities<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = array::<f64, Ix2>(x, "X", "float64")?;
        check_width(a.shape(), self.model.n_features())?;
        let v = a.as_array();
        let r = py
            .detach(|| self.model.responsibilities(v))
            .map_err(|e| rust_err("responsibilities", &e))?;
        Ok(r.into_pyarray(py))
    }
}
