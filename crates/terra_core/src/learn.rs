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

/// Index and value of the largest of `values`, the first on ties (as LIBSVM
/// and every decision rule here choose); a NaN never wins over an earlier
/// value. `None` when `values` is empty.
///
/// ```
/// use terra_core::learn::argmax;
/// assert_eq!(argmax([0.2, 0.5, 0.5, 0.1]), Some((1, 0.5)));
/// assert_eq!(argmax(std::iter::empty()), None);
/// ```
pub fn argmax(values: impl IntoIterator<Item = f64>) -> Option<(usize, f64)> {
    let mut values = values.into_iter().enumerate();
    let (_, first) = values.next()?;
    Some(values.fold(
        (0, first),
        |best, (i, v)| if v > best.1 { (i, v) } else { best },
    ))
}

#[cfg(test)]
mod tests {
    use super::argmax;

    #[test]
    fn argmax_takes_the_first_maximum_and_skips_a_later_nan() {
        assert_eq!(argmax([1.0, 3.0, 3.0]), Some((1, 3.0)));
        assert_eq!(argmax([2.0, f64::NAN, 1.0]), Some((0, 2.0)));
        assert_eq!(argmax([-1.0]), Some((0, -1.0)));
    }
}
