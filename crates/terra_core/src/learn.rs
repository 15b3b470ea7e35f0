//! Traits shared by every learner (linfa shape, scikit-learn words).
//!
//! Hyperparameters live in a `...Params` type; [`Fit::fit`] turns them and a
//! data set into a separate fitted-model type, so "not fitted" cannot happen.

/// Learn a model from data.
pub trait Fit<D> {
    /// The fitted model.
    type Model;
    /// What can go wrong (bad data, bad hyperparameters).
    type Error: std::error::Error;
    /// Fit to `data`.
    ///
    /// # Errors
    /// When the data or hyperparameters cannot produce a model.
    fn fit(&self, data: &D) -> Result<Self::Model, Self::Error>;
}

/// Predict an output for each input row.
pub trait Predict<X> {
    /// Prediction for the whole batch.
    type Output;
    /// Predict.
    fn predict(&self, x: X) -> Self::Output;
}

/// Real-valued scores (higher = more of the positive class), for ROC sweeps.
pub trait DecisionFunction<X> {
    /// Scores for the whole batch.
    type Output;
    /// Decision values.
    fn decision_function(&self, x: X) -> Self::Output;
}
