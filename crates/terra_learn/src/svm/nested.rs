//! Nested cross-validation by group: every outer fold chooses its feature
//! representation and its RBF `(C, gamma)` by a grid search over inner
//! folds of its own training groups, then trains on all of them and
//! predicts its held-out groups. Nothing about a test recording reaches the
//! choice, which is how results on real recordings must be measured (train
//! and test split by recording, parameters chosen on training folds only).

use ndarray::{Array2, ArrayView2};
use terra_core::learn::Fit;

use super::error::{Result, SvmError};
use super::params::{Kernel, SvmParams};
use super::select::{GridCell, grid_search_with_folds, grouped_folds};
use crate::data::{Dataset, Standardizer};

/// One feature representation to choose among (e.g. one FFT length).
#[derive(Debug, Clone, Copy)]
pub struct Candidate<'a> {
    /// Features of every sample, one row per entry of the labels.
    pub x: ArrayView2<'a, f64>,
    /// Scale of each column after standardization (1 = plain z-score;
    /// columns past its end keep 1), see [`Standardizer::fit_weighted`].
    pub weights: &'a [f64],
}

/// The grid every outer fold searches.
#[derive(Debug, Clone, Copy)]
pub struct NestedSearch<'a> {
    /// Costs `C`.
    pub c_values: &'a [f64],
    /// Kernel widths as `gamma × n_features`: a candidate with `d` columns
    /// tries `gamma = value / d`, so one grid serves candidates of different
    /// widths.
    pub gamma_per_feature: &'a [f64],
    /// Inner folds (over the training groups of the outer fold).
    pub inner_folds: usize,
    /// Seed of the SVMs; the inner folds of outer fold `f` are dealt with
    /// `seed + 1 + f`.
    pub seed: u64,
}

/// What one outer fold chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldChoice {
    /// Index into the candidates.
    pub candidate: usize,
    /// The chosen `(C, gamma)` and its inner cross-validated accuracy.
    pub cell: GridCell,
}

/// Held-out predictions of every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct NestedOutcome {
    /// Predicted label of each sample (by the model of its outer fold).
    pub predicted: Vec<i32>,
    /// Class probabilities of each sample, columns in the order of the
    /// `classes` given.
    pub probabilities: Array2<f64>,
    /// Per outer fold, in fold order.
    pub choices: Vec<FoldChoice>,
}

/// Run the nested cross-validation: outer folds `outer[i]` in `0..n_folds`
/// (e.g. from [`grouped_folds`]); inner folds grouped by `groups` within
/// each outer fold's training samples; the candidate with the best inner
/// accuracy wins (ties to the earlier candidate, then as
/// [`grid_search_with_folds`]). `on_fold` is called after each outer fold
/// (for a progress bar).
///
/// # Errors
/// No candidate, inputs of different lengths, an outer fold without
/// training or test samples, or any inner-fold, grid-search or training
/// error ([`SvmError::InFold`] names the fold and the step).
#[allow(clippy::too_many_arguments)]
pub fn nested_grouped_cv(
    candidates: &[Candidate<'_>],
    labels: &[i32],
    groups: &[usize],
    outer: &[usize],
    n_folds: usize,
    classes: &[i32],
    search: &NestedSearch<'_>,
    mut on_fold: impl FnMut(usize),
) -> Result<NestedOutcome> {
    let n = labels.len();
    if candidates.is_empty() {
        return Err(SvmError::InvalidParameter(
            "nested cross-validation needs at least one candidate".into(),
        ));
    }
    if groups.len() != n || outer.len() != n || candidates.iter().any(|c| c.x.nrows() != n) {
        return Err(SvmError::InvalidParameter(format!(
            "nested cross-validation: {n} labels, {} groups, {} fold indices and candidate rows {:?} must agree",
            groups.len(),
            outer.len(),
            candidates.iter().map(|c| c.x.nrows()).collect::<Vec<_>>()
        )));
    }
    let mut predicted = vec![0i32; n];
    let mut probabilities = Array2::zeros((n, classes.len()));
    let mut choices = Vec::with_capacity(n_folds);
    for f in 0..n_folds {
        let in_fold = |step, e| SvmError::InFold {
            fold: f,
            step,
            source: Box::new(e),
        };
        let train: Vec<usize> = (0..n).filter(|&i| outer[i] != f).collect();
        let test: Vec<usize> = (0..n).filter(|&i| outer[i] == f).collect();
        if train.is_empty() || test.is_empty() {
            return Err(in_fold(
                "splitting",
                SvmError::InvalidParameter(format!(
                    "{} training and {} test samples",
                    train.len(),
                    test.len()
                )),
            ));
        }
        let train_y: Vec<i32> = train.iter().map(|&i| labels[i]).collect();
        let train_g: Vec<usize> = train.iter().map(|&i| groups[i]).collect();
        let inner = grouped_folds(
            &train_g,
            &train_y,
            search.inner_folds,
            search.seed + 1 + f as u64,
        )
        .map_err(|e| in_fold("inner folds", e))?;
        let training = |c: &Candidate<'_>| -> Result<(Standardizer, Dataset)> {
            let st = Standardizer::fit_weighted(c.x, &train, c.weights);
            let data = Dataset::new(st.apply(c.x, &train), train_y.clone())?;
            Ok((st, data))
        };
        let mut best: Option<FoldChoice> = None;
        for (v, c) in candidates.iter().enumerate() {
            let d = c.x.ncols() as f64;
            let (_, data) = training(c).map_err(|e| in_fold("training data", e))?;
            let base = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 / d }).seed(search.seed);
            let gammas: Vec<f64> = search.gamma_per_feature.iter().map(|g| g / d).collect();
            let gs = grid_search_with_folds(&base, &data, search.c_values, &gammas, &inner)
                .map_err(|e| in_fold("grid search", e))?;
            if best.is_none_or(|b| gs.best.accuracy > b.cell.accuracy) {
                best = Some(FoldChoice {
                    candidate: v,
                    cell: gs.best,
                });
            }
        }
        // Invariant: at least one candidate (checked), so `best` is set.
        let Some(choice) = best else {
            return Err(SvmError::InvalidParameter("no candidate".into()));
        };
        let c = &candidates[choice.candidate];
        let (st, data) = training(c).map_err(|e| in_fold("training data", e))?;
        let model = SvmParams::c_svc(Kernel::Rbf {
            gamma: choice.cell.gamma,
        })
        .c(choice.cell.c)
        .seed(search.seed)
        .probability(true)
        .fit(&data)
        .map_err(|e| in_fold("training", e))?;
        let (pred, prob) = model
            .predict_labels_and_probabilities_for(st.apply(c.x, &test).view(), classes)
            .map_err(|e| in_fold("predicting", e))?;
        for (row, &i) in test.iter().enumerate() {
            predicted[i] = pred[row];
            probabilities.row_mut(i).assign(&prob.row(row));
        }
        choices.push(choice);
        on_fold(f);
    }
    Ok(NestedOutcome {
        predicted,
        probabilities,
        choices,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    /// Eight recordings of two classes, the class visible in column 0 and
    /// noise in column 1.
    fn data() -> (Array2<f64>, Vec<i32>, Vec<usize>) {
        let mut x = Array2::zeros((40, 2));
        let (mut labels, mut groups) = (Vec::new(), Vec::new());
        for i in 0..40 {
            let g = i / 5;
            let y = (g % 2) as i32;
            x[[i, 0]] = f64::from(y) * 2.0 + 0.1 * ((i * 7) % 5) as f64;
            x[[i, 1]] = ((i * 13) % 11) as f64;
            labels.push(y);
            groups.push(g);
        }
        (x, labels, groups)
    }

    #[test]
    fn separable_recordings_are_predicted_and_the_informative_candidate_wins() -> Result<()> {
        let (x, labels, groups) = data();
        let noise = x.column(1).to_owned().insert_axis(ndarray::Axis(1));
        let outer = grouped_folds(&groups, &labels, 2, 3)?;
        let candidates = [
            Candidate {
                x: noise.view(),
                weights: &[],
            },
            Candidate {
                x: x.view(),
                weights: &[1.0, 0.0],
            },
        ];
        let search = NestedSearch {
            c_values: &[1.0, 10.0],
            gamma_per_feature: &[1.0],
            inner_folds: 2,
            seed: 5,
        };
        let mut folds_seen = Vec::new();
        let out = nested_grouped_cv(
            &candidates,
            &labels,
            &groups,
            &outer,
            2,
            &[1, 0],
            &search,
            |f| {
                folds_seen.push(f);
            },
        )?;
        assert_eq!(folds_seen, vec![0, 1]);
        assert!(
            out.choices.iter().all(|c| c.candidate == 1),
            "{:?}",
            out.choices
        );
        assert_eq!(out.predicted, labels);
        // Columns in the order asked for: label 1 first.
        for (row, &y) in out.probabilities.outer_iter().zip(&labels) {
            assert_eq!(row[0] > row[1], y == 1);
        }
        Ok(())
    }

    #[test]
    fn mismatched_inputs_and_empty_folds_are_errors() {
        let (x, labels, groups) = data();
        let c = [Candidate {
            x: x.view(),
            weights: &[],
        }];
        let search = NestedSearch {
            c_values: &[1.0],
            gamma_per_feature: &[1.0],
            inner_folds: 2,
            seed: 0,
        };
        let outer = vec![0; 40];
        let e = nested_grouped_cv(
            &c,
            &labels[..39],
            &groups,
            &outer,
            1,
            &[0, 1],
            &search,
            |_| {},
        );
        assert!(matches!(e, Err(SvmError::InvalidParameter(_))));
        let e = nested_grouped_cv(&c, &labels, &groups, &outer, 1, &[0, 1], &search, |_| {});
        assert!(
            matches!(
                e,
                Err(SvmError::InFold {
                    fold: 0,
                    step: "splitting",
                    ..
                })
            ),
            "{e:?}"
        );
        assert!(
            nested_grouped_cv(&[], &labels, &groups, &outer, 1, &[0, 1], &search, |_| {}).is_err()
        );
    }
}
