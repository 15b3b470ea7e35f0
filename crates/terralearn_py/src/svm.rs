//! `terra_learn::svm` (App. D): training, decision values, labels,
//! probabilities and LIBSVM model files, as `terralearn svm` uses them.

use ndarray::Ix2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use terra_core::learn::Fit;
use terra_learn::Dataset;
use terra_learn::svm::{self, Kernel, SvmKind, SvmModel, SvmParams};

use crate::convert::{array, error, rust_err, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySvmModel>()?;
    m.add_function(wrap_pyfunction!(check_finite, m)?)?;
    Ok(())
}

/// Refuse NaN or infinite features in `x` (float64, 2-D), naming the row
/// and feature (`terra_learn::check_finite`).
#[pyfunction]
pub fn check_finite(x: &Bound<'_, PyAny>) -> PyResult<()> {
    let a = array::<f64, Ix2>(x, "X", "float64")?;
    terra_learn::check_finite(a.as_array()).map_err(|e| rust_err("X", &e))
}

/// A fitted SVM (C-SVC one-vs-one or one-class), LIBSVM-compatible.
#[pyclass(name = "SvmModel", module = "terralearn._terralearn", frozen)]
pub struct PySvmModel {
    model: SvmModel,
}

/// `x` checked as a C-contiguous float64 `(n, n_features)` array.
fn features<'py>(
    x: &Bound<'py, PyAny>,
    n_features: usize,
) -> PyResult<PyReadonlyArray<'py, f64, Ix2>> {
    let a = array::<f64, Ix2>(x, "X", "float64")?;
    if a.shape()[1] != n_features {
        return Err(value_error(
            "X",
            format!(
                "has {} features per row but the model uses {n_features}",
                a.shape()[1]
            ),
        ));
    }
    Ok(a)
}

fn kernel(name: &str, gamma: f64, degree: u32, coef0: f64) -> PyResult<Kernel> {
    Ok(match name {
        "linear" => Kernel::Linear,
        "poly" | "polynomial" => Kernel::Polynomial {
            degree,
            gamma,
            coef0,
        },
        "rbf" => Kernel::Rbf { gamma },
        "sigmoid" => Kernel::Sigmoid { gamma, coef0 },
        other => {
            return Err(value_error(
                "kernel",
                format!("unknown kernel {other:?} (linear, poly, rbf, sigmoid)"),
            ));
        }
    })
}

#[pymethods]
impl PySvmModel {
    /// Train on `x` `(n, d)` float64 and `y` `(n,)` int32 labels (LIBSVM's
    /// class order: first appearance). `kind` is `"c_svc"` or
    /// `"one_class"`; `class_weight` pairs `(label, weight)` scale C as
    /// LIBSVM's `-wi`; `seed` seeds the probability folds.
    #[staticmethod]
    #[pyo3(signature = (x, y, *, kind = "c_svc", kernel_name = "rbf", gamma = 1.0, degree = 3, coef0 = 0.0, c = 1.0, nu = 0.5, tol = 1e-3, cache_mb = 100.0, shrinking = true, probability = false, class_weight = Vec::new(), seed = svm::DEFAULT_SEED))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        kind: &str,
        kernel_name: &str,
        gamma: f64,
        degree: u32,
        coef0: f64,
        c: f64,
        nu: f64,
        tol: f64,
        cache_mb: f64,
        shrinking: bool,
        probability: bool,
        class_weight: Vec<(i32, f64)>,
        seed: u64,
    ) -> PyResult<Self> {
        let xa = array::<f64, Ix2>(x, "X", "float64")?;
        let ya = array::<i32, ndarray::Ix1>(y, "y", "int32")?;
        if ya.len() != xa.shape()[0] {
            return Err(value_error(
                "y",
                format!("{} labels for {} rows of X", ya.len(), xa.shape()[0]),
            ));
        }
        let k = kernel(kernel_name, gamma, degree, coef0)?;
        let mut params = match kind {
            "c_svc" => SvmParams::c_svc(k),
            "one_class" => SvmParams::one_class(k),
            other => {
                return Err(value_error(
                    "kind",
                    format!("{other:?}: expected \"c_svc\" or \"one_class\""),
                ));
            }
        }
        .c(c)
        .nu(nu)
        .cache_size_mb(cache_mb)
        .tolerance(tol)
        .shrinking(shrinking)
        .probability(probability)
        .seed(seed);
        for (label, w) in class_weight {
            params = params.class_weight(label, w);
        }
        let xv = xa.as_array();
        let labels = ya.as_slice()?;
        let model = py.detach(|| {
            let data =
                Dataset::new(xv.to_owned(), labels.to_vec()).map_err(|e| rust_err("X / y", &e))?;
            params
                .fit(&data)
                .map_err(|e| rust_err("training the SVM", &e))
        })?;
        Ok(PySvmModel { model })
    }

    /// Read a LIBSVM model file.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let file = std::fs::File::open(&path)
            .map_err(|e| rust_err(&format!("opening {}", path.display()), &e))?;
        let model = svm::read_model(std::io::BufReader::new(file))
            .map_err(|e| rust_err(&format!("reading LIBSVM model file {}", path.display()), &e))?;
        Ok(PySvmModel { model })
    }

    /// A model from LIBSVM model-file text.
    #[staticmethod]
    fn from_libsvm(text: &str) -> PyResult<Self> {
        let model = svm::read_model(text.as_bytes())
            .map_err(|e| rust_err("reading LIBSVM model text", &e))?;
        Ok(PySvmModel { model })
    }

    /// The model as LIBSVM model-file text.
    fn to_libsvm(&self) -> PyResult<String> {
        let mut bytes = Vec::new();
        svm::write_model(&mut bytes, &self.model).map_err(|e| rust_err("writing the model", &e))?;
        String::from_utf8(bytes).map_err(|e| rust_err("writing the model", &e))
    }

    /// Write a LIBSVM model file (`svm-predict` and `terralearn svm predict` read it).
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        let text = self.to_libsvm()?;
        std::fs::write(&path, text)
            .map_err(|e| rust_err(&format!("writing {}", path.display()), &e))
    }

    /// A copy with the class labels renamed (`labels[i]` replaces the
    /// model's `i`-th label; the classes keep their order and coefficients).
    fn relabel(&self, labels: Vec<i32>) -> PyResult<Self> {
        let mut parts = self.model.parts().clone();
        let mut sorted = labels.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if labels.len() != parts.labels.len() || sorted.len() != labels.len() {
            return Err(value_error(
                "labels",
                format!(
                    "expected {} distinct labels, got {labels:?}",
                    parts.labels.len()
                ),
            ));
        }
        parts.labels = labels;
        let model = SvmModel::from_parts(parts).map_err(|e| rust_err("relabel", &e))?;
        Ok(PySvmModel { model })
    }

    /// A copy that accepts rows of `n_features` (≥ the model's; LIBSVM
    /// models of sparse data may use fewer features than the data has).
    fn with_n_features(&self, n_features: usize) -> PyResult<Self> {
        let model = self
            .model
            .with_n_features(n_features)
            .map_err(|e| rust_err("with_n_features", &e))?;
        Ok(PySvmModel { model })
    }

    /// Decision values `(n, n_pairs)` (one-vs-one pairs in `labels` order,
    /// positive = the pair's first class; one-class: 1 column).
    fn decision_values<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = features(x, self.model.n_features())?;
        let v = a.as_array();
        let d = py
            .detach(|| self.model.decision_values(v))
            .map_err(|e| rust_err("decision values", &e))?;
        Ok(d.into_pyarray(py))
    }

    /// Labels by one-vs-one votes (LIBSVM's `svm_predict`).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<i32>>> {
        let a = features(x, self.model.n_features())?;
        let v = a.as_array();
        let l = py
            .detach(|| self.model.predict_labels(v))
            .map_err(|e| rust_err("prediction", &e))?;
        Ok(ndarray::Array1::from(l).into_pyarray(py))
    }

    /// Probabilities `(n, n_classes)` in `labels` order (LIBSVM's
    /// `svm_predict_probability`); the model must have been trained with
    /// `probability=True`.
    fn predict_proba<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !self.model.has_probability() {
            return Err(error(
                "the model has no probability information: train it with probability=True",
            ));
        }
        let a = features(x, self.model.n_features())?;
        let v = a.as_array();
        let p = py
            .detach(|| self.model.predict_probabilities(v))
            .map_err(|e| rust_err("probabilities", &e))?;
        Ok(p.into_pyarray(py))
    }

    /// Labels of the classes, in the model's order.
    #[getter]
    fn labels(&self) -> Vec<i32> {
        self.model.labels()
    }

    /// Features per row.
    #[getter]
    fn n_features(&self) -> usize {
        self.model.n_features()
    }

    /// `"c_svc"` or `"one_class"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.model.kind() {
            SvmKind::CSvc => "c_svc",
            SvmKind::OneClass => "one_class",
        }
    }

    /// Whether the model has Platt probability parameters.
    #[getter]
    fn has_probability(&self) -> bool {
        self.model.has_probability()
    }

    /// Support vectors per class, in `labels` order.
    #[getter]
    fn n_sv_per_class(&self) -> Vec<usize> {
        self.model.parts().n_sv_per_class.clone()
    }

    /// The support vectors `(n_sv, n_features)`.
    #[getter]
    fn support_vectors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.model.parts().support_vectors.clone().into_pyarray(py)
    }

    /// LIBSVM's `sv_coef` `(n_classes - 1, n_sv)`.
    #[getter]
    fn sv_coef<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.model.parts().sv_coef.clone().into_pyarray(py)
    }

    /// LIBSVM's `rho`, one per decision value.
    #[getter]
    fn rho(&self) -> Vec<f64> {
        self.model.parts().rho.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "SvmModel(kind={:?}, labels={:?}, n_features={}, n_support_vectors={}, probability={})",
            self.kind(),
            self.model.labels(),
            self.model.n_features(),
            self.model.n_support_vectors(),
            self.model.has_probability()
        )
    }
}

impl PySvmModel {
    /// The wrapped model (for the learner's vibration-supervised mode).
    pub fn model(&self) -> &SvmModel {
        &self.model
    }
}
