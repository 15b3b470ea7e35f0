//! [`SvmModel`]: a fitted SVM (C-SVC or one-class), in LIBSVM's layout.

use ndarray::{Array2, ArrayView2};
use terra_core::learn::{DecisionFunction, Predict, argmax};

use super::error::{Result, SvmError};
use super::params::{Kernel, SvmKind};
use super::parts::ModelParts;
use super::predict::Engine;

/// A fitted SVM with a fast batch prediction engine (App. D).
///
/// Made by [`Fit::fit`](terra_core::learn::Fit::fit) on
/// [`SvmParams`](super::SvmParams), or read from a LIBSVM model file
/// ([`read_model`](super::read_model)). Prediction takes dense rows with
/// exactly [`n_features`](Self::n_features) columns.
///
/// # Example
/// ```
/// use ndarray::array;
/// use terra_core::learn::{Fit, Predict};
/// use terra_learn::svm::{Kernel, SvmParams};
/// use terra_learn::Dataset;
/// let data = Dataset::new(array![[0.0, 0.0], [0.1, 0.2], [1.0, 1.0], [0.9, 1.1]], vec![1, 1, 2, 2])?;
/// let model = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 }).c(10.0).fit(&data)?;
/// assert_eq!(model.predict(array![[0.05, 0.1], [1.0, 0.95]].view())?, vec![1, 2]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct SvmModel {
    parts: ModelParts,
    pub(crate) engine: Engine,
}

impl PartialEq for SvmModel {
    fn eq(&self, other: &Self) -> bool {
        self.parts == other.parts
    }
}

impl SvmModel {
    /// A model from its parts, after checking that they are consistent.
    ///
    /// # Errors
    /// [`SvmError::InvalidModel`] naming the inconsistency (counts that do
    /// not add up, non-finite numbers, bad kernel parameters).
    pub fn from_parts(parts: ModelParts) -> Result<Self> {
        validate(&parts)?;
        let engine = Engine::new(&parts);
        Ok(Self { parts, engine })
    }

    /// The parts (LIBSVM layout).
    pub fn parts(&self) -> &ModelParts {
        &self.parts
    }

    /// Formulation.
    pub fn kind(&self) -> SvmKind {
        self.parts.kind
    }

    /// Kernel.
    pub fn kernel(&self) -> Kernel {
        self.parts.kernel
    }

    /// Class labels in LIBSVM order (the column order of probabilities);
    /// `[1, -1]` for a one-class model (inlier, outlier).
    pub fn labels(&self) -> Vec<i32> {
        match self.parts.kind {
            SvmKind::CSvc => self.parts.labels.clone(),
            SvmKind::OneClass => vec![1, -1],
        }
    }

    /// Number of classes (2 for one-class, as LIBSVM counts).
    pub fn n_classes(&self) -> usize {
        match self.parts.kind {
            SvmKind::CSvc => self.parts.labels.len(),
            SvmKind::OneClass => 2,
        }
    }

    /// Number of decision values per row: one per class pair, 1 for one-class.
    pub fn n_decision_values(&self) -> usize {
        self.parts.rho.len()
    }

    /// Number of features the model expects.
    pub fn n_features(&self) -> usize {
        self.parts.support_vectors.ncols()
    }

    /// Number of support vectors.
    pub fn n_support_vectors(&self) -> usize {
        self.parts.support_vectors.nrows()
    }

    /// Whether the model carries probability estimates (LIBSVM -b 1).
    pub fn has_probability(&self) -> bool {
        match self.parts.kind {
            SvmKind::CSvc => !self.parts.prob_a.is_empty(),
            SvmKind::OneClass => !self.parts.prob_density_marks.is_empty(),
        }
    }

    /// The same model expecting `n_features` columns: support vectors are
    /// padded with zero columns. A LIBSVM model file does not record the
    /// feature count, and LIBSVM's sparse rows treat absent features as 0,
    /// so padding reproduces `svm-predict` on wider inputs.
    ///
    /// # Errors
    /// [`SvmError::DimensionMismatch`] if `n_features` is smaller than the
    /// current count.
    pub fn with_n_features(&self, n_features: usize) -> Result<SvmModel> {
        let current = self.n_features();
        if n_features < current {
            return Err(SvmError::DimensionMismatch {
                expected: current,
                got: n_features,
            });
        }
        if n_features == current {
            return Ok(self.clone());
        }
        let mut parts = self.parts.clone();
        let mut sv = Array2::zeros((parts.support_vectors.nrows(), n_features));
        sv.slice_mut(ndarray::s![.., ..current])
            .assign(&parts.support_vectors);
        parts.support_vectors = sv;
        SvmModel::from_parts(parts)
    }

    /// Decision values, `n_rows x n_decision_values` (class pairs in
    /// LIBSVM order; one column for one-class).
    ///
    /// # Errors
    /// [`SvmError::DimensionMismatch`] for a wrong column count,
    /// [`SvmError::Data`] for non-finite inputs.
    pub fn decision_values(&self, x: ArrayView2<'_, f64>) -> Result<Array2<f64>> {
        self.check_input(x)?;
        Ok(self.engine.decision_values(&self.parts, x))
    }

    /// Predicted labels (one-vs-one vote; `+1`/`-1` for one-class), as
    /// LIBSVM's `svm_predict`.
    ///
    /// # Errors
    /// As [`decision_values`](Self::decision_values).
    pub fn predict_labels(&self, x: ArrayView2<'_, f64>) -> Result<Vec<i32>> {
        let dec = self.decision_values(x)?;
        Ok(self
            .engine
            .labels_from_decision_values(&self.parts, dec.view()))
    }

    /// Class probabilities, `n_rows x n_classes` in [`labels`](Self::labels)
    /// order (Platt sigmoids + Wu–Lin–Weng coupling), as LIBSVM's
    /// `svm_predict_probability`.
    ///
    /// # Errors
    /// [`SvmError::NoProbabilityModel`] if the model has none, else as
    /// [`decision_values`](Self::decision_values).
    pub fn predict_probabilities(&self, x: ArrayView2<'_, f64>) -> Result<Array2<f64>> {
        if !self.has_probability() {
            return Err(SvmError::NoProbabilityModel);
        }
        let dec = self.decision_values(x)?;
        Ok(self
            .engine
            .probabilities_from_decision_values(&self.parts, dec.view()))
    }

    /// Labels and probabilities as `svm-predict -b 1` reports them: the
    /// label is the most probable class (for one-class, the sign of the
    /// decision value).
    ///
    /// # Errors
    /// As [`predict_probabilities`](Self::predict_probabilities).
    pub fn predict_labels_and_probabilities(
        &self,
        x: ArrayView2<'_, f64>,
    ) -> Result<(Vec<i32>, Array2<f64>)> {
        if !self.has_probability() {
            return Err(SvmError::NoProbabilityModel);
        }
        let dec = self.decision_values(x)?;
        let prob = self
            .engine
            .probabilities_from_decision_values(&self.parts, dec.view());
        let labels = match self.parts.kind {
            SvmKind::OneClass => self
                .engine
                .labels_from_decision_values(&self.parts, dec.view()),
            SvmKind::CSvc => prob
                .outer_iter()
                .map(|row| self.parts.labels[argmax(row.iter().copied()).map_or(0, |b| b.0)])
                .collect(),
        };
        Ok((labels, prob))
    }

    /// [`predict_probabilities`](Self::predict_probabilities) with the
    /// columns in the order of `labels` instead of the model's: column `j`
    /// is the probability of `labels[j]`, 0 for a label the model was not
    /// trained on (a class missing from a cross-validation fold's training
    /// data).
    ///
    /// # Errors
    /// As [`predict_probabilities`](Self::predict_probabilities).
    pub fn predict_probabilities_for(
        &self,
        x: ArrayView2<'_, f64>,
        labels: &[i32],
    ) -> Result<Array2<f64>> {
        Ok(self.columns_for(self.predict_probabilities(x)?, labels))
    }

    /// [`predict_labels_and_probabilities`](Self::predict_labels_and_probabilities)
    /// with the probability columns in the order of `labels`, as
    /// [`predict_probabilities_for`](Self::predict_probabilities_for).
    ///
    /// # Errors
    /// As [`predict_probabilities`](Self::predict_probabilities).
    pub fn predict_labels_and_probabilities_for(
        &self,
        x: ArrayView2<'_, f64>,
        labels: &[i32],
    ) -> Result<(Vec<i32>, Array2<f64>)> {
        let (predicted, prob) = self.predict_labels_and_probabilities(x)?;
        Ok((predicted, self.columns_for(prob, labels)))
    }

    /// `prob` (columns in [`labels`](Self::labels) order) rearranged to
    /// `labels` order.
    fn columns_for(&self, prob: Array2<f64>, labels: &[i32]) -> Array2<f64> {
        let own = self.labels();
        let mut out = Array2::zeros((prob.nrows(), labels.len()));
        for (j, l) in labels.iter().enumerate() {
            if let Some(m) = own.iter().position(|o| o == l) {
                out.column_mut(j).assign(&prob.column(m));
            }
        }
        out
    }

    fn check_input(&self, x: ArrayView2<'_, f64>) -> Result<()> {
        if x.ncols() != self.n_features() {
            return Err(SvmError::DimensionMismatch {
                expected: self.n_features(),
                got: x.ncols(),
            });
        }
        crate::data::check_finite(x)?;
        Ok(())
    }
}

impl Predict<ArrayView2<'_, f64>> for SvmModel {
    type Output = Result<Vec<i32>>;
    fn predict(&self, x: ArrayView2<'_, f64>) -> Self::Output {
        self.predict_labels(x)
    }
}

impl DecisionFunction<ArrayView2<'_, f64>> for SvmModel {
    type Output = Result<Array2<f64>>;
    fn decision_function(&self, x: ArrayView2<'_, f64>) -> Self::Output {
        self.decision_values(x)
    }
}

fn invalid(message: String) -> SvmError {
    SvmError::InvalidModel(message)
}

fn validate(parts: &ModelParts) -> Result<()> {
    parts.kernel.check().map_err(|e| invalid(e.to_string()))?;
    let n_sv = parts.support_vectors.nrows();
    match parts.kind {
        SvmKind::CSvc => {
            let k = parts.labels.len();
            if k < 2 {
                return Err(invalid(format!(
                    "a C-SVC model needs at least 2 classes, has {k}"
                )));
            }
            for (i, a) in parts.labels.iter().enumerate() {
                if parts.labels[..i].contains(a) {
                    return Err(invalid(format!("class label {a} appears twice")));
                }
            }
            if parts.n_sv_per_class.len() != k {
                return Err(invalid(format!(
                    "{} support-vector counts for {k} classes",
                    parts.n_sv_per_class.len()
                )));
            }
            let total: usize = parts.n_sv_per_class.iter().sum();
            if total != n_sv {
                return Err(invalid(format!(
                    "support-vector counts sum to {total} but there are {n_sv} support vectors"
                )));
            }
            let pairs = k * (k - 1) / 2;
            if parts.rho.len() != pairs {
                return Err(invalid(format!(
                    "{} rho values for {pairs} class pairs",
                    parts.rho.len()
                )));
            }
            if parts.sv_coef.dim() != (k - 1, n_sv) {
                return Err(invalid(format!(
                    "coefficient matrix is {:?}, expected ({}, {n_sv})",
                    parts.sv_coef.dim(),
                    k - 1
                )));
            }
            let has_a = !parts.prob_a.is_empty();
            let has_b = !parts.prob_b.is_empty();
            if has_a != has_b
                || (has_a && (parts.prob_a.len() != pairs || parts.prob_b.len() != pairs))
            {
                return Err(invalid(format!(
                    "probA/probB need {pairs} values each, have {} and {}",
                    parts.prob_a.len(),
                    parts.prob_b.len()
                )));
            }
            if !parts.prob_density_marks.is_empty() {
                return Err(invalid(
                    "density marks belong to one-class models only".into(),
                ));
            }
        }
        SvmKind::OneClass => {
            if parts.rho.len() != 1 || parts.sv_coef.dim() != (1, n_sv) {
                return Err(invalid(format!(
                    "a one-class model needs 1 rho and a 1 x {n_sv} coefficient row, has {} and {:?}",
                    parts.rho.len(),
                    parts.sv_coef.dim()
                )));
            }
            if !parts.labels.is_empty() || !parts.n_sv_per_class.is_empty() {
                return Err(invalid("a one-class model has no class labels".into()));
            }
            if !parts.prob_a.is_empty() || !parts.prob_b.is_empty() {
                return Err(invalid("probA/probB belong to C-SVC models".into()));
            }
        }
    }
    if n_sv == 0 {
        return Err(invalid("the model has no support vectors".into()));
    }
    let all_finite = parts.support_vectors.iter().all(|v| v.is_finite())
        && parts.sv_coef.iter().all(|v| v.is_finite())
        && parts.rho.iter().all(|v| v.is_finite())
        && parts.prob_a.iter().all(|v| v.is_finite())
        && parts.prob_b.iter().all(|v| v.is_finite())
        && parts.prob_density_marks.iter().all(|v| v.is_finite());
    if !all_finite {
        return Err(SvmError::NonFiniteModel(
            "NaN or infinite coefficients".into(),
        ));
    }
    Ok(())
}
