//! Model selection: k-fold cross-validation and a parallel `(C, gamma)`
//! grid search, as the thesis tuned its SVMs (e.g. C = 10 in 3.1.2.2).
//!
//! Folds are stratified by class for C-SVC (as LIBSVM's
//! `svm_cross_validation`) and shuffled with a seeded `ChaCha8Rng`. Fold
//! models are trained without probability estimates (accuracy uses the
//! one-vs-one labels), in parallel.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::error::{Result, SvmError};
use super::params::{SvmKind, SvmParams};
use super::train::train;
use crate::data::Dataset;

/// Outcome of a cross-validation.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossValidation {
    /// Held-out prediction for every sample, in data order.
    pub predicted: Vec<i32>,
    /// Fraction of samples predicted correctly, in [0, 1].
    pub accuracy: f64,
}

/// Fold index of each sample: stratified by label, shuffled with `seed`.
///
/// # Errors
/// [`SvmError::InvalidParameter`] for `k < 2` or `k > n_samples`.
pub fn stratified_folds(labels: &[i32], k: usize, seed: u64) -> Result<Vec<usize>> {
    if k < 2 || k > labels.len() {
        return Err(SvmError::InvalidParameter(format!(
            "cross-validation needs 2 <= folds <= samples ({}), got {k}",
            labels.len()
        )));
    }
    Ok(deal_stratified(
        labels,
        k,
        &mut ChaCha8Rng::seed_from_u64(seed),
    ))
}

/// The fold of each item, dealt stratified by label: each label's items
/// (labels in order of first appearance, items in order) are shuffled with
/// `rng` and dealt round-robin to `k` folds, the deal continuing across
/// labels so fold sizes differ by at most one.
fn deal_stratified(labels: &[i32], k: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut classes: Vec<i32> = Vec::new();
    for &l in labels {
        if !classes.contains(&l) {
            classes.push(l);
        }
    }
    let mut fold = vec![0; labels.len()];
    let mut next = 0;
    for c in classes {
        let mut members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        members.shuffle(rng);
        for i in members {
            fold[i] = next % k;
            next += 1;
        }
    }
    fold
}

/// Fold index of each sample such that **no group is split** (e.g. all
/// windows of one recording in one fold), stratified by each group's label:
/// the groups of each label (in order of first appearance) are shuffled
/// with `seed` and dealt round-robin, continuing the deal across labels.
/// `groups[i]` and `labels[i]` describe sample `i`; a group's label is that
/// of its first sample.
///
/// # Errors
/// [`SvmError::InvalidParameter`] for mismatched lengths, `k < 2` or fewer
/// groups than folds.
///
/// ```
/// use terra_learn::svm::grouped_folds;
/// let groups = [0, 0, 1, 1, 2, 2, 3, 3];
/// let labels = [1, 1, 1, 1, 2, 2, 2, 2];
/// let f = grouped_folds(&groups, &labels, 2, 7)?;
/// assert!(f.chunks(2).all(|g| g[0] == g[1]));          // groups stay whole
/// assert_ne!(f[0], f[2]);                              // each fold gets a label-1 group
/// # Ok::<(), terra_learn::svm::SvmError>(())
/// ```
pub fn grouped_folds(groups: &[usize], labels: &[i32], k: usize, seed: u64) -> Result<Vec<usize>> {
    if groups.len() != labels.len() {
        return Err(SvmError::InvalidParameter(format!(
            "{} groups for {} labels",
            groups.len(),
            labels.len()
        )));
    }
    let mut order: Vec<(usize, i32)> = Vec::new();
    for (&g, &l) in groups.iter().zip(labels) {
        if !order.iter().any(|(og, _)| *og == g) {
            order.push((g, l));
        }
    }
    if k < 2 || k > order.len() {
        return Err(SvmError::InvalidParameter(format!(
            "grouped cross-validation needs 2 <= folds <= groups ({}), got {k}",
            order.len()
        )));
    }
    let group_labels: Vec<i32> = order.iter().map(|&(_, l)| l).collect();
    let dealt = deal_stratified(&group_labels, k, &mut ChaCha8Rng::seed_from_u64(seed));
    let fold_of_group: std::collections::HashMap<usize, usize> =
        order.iter().map(|&(g, _)| g).zip(dealt).collect();
    Ok(groups.iter().map(|g| fold_of_group[g]).collect())
}

/// Cross-validation with given folds (`folds[i]` in `0..k` is the fold of
/// sample `i`), e.g. from [`grouped_folds`]; every fold must be non-empty.
///
/// # Errors
/// Mismatched lengths, an empty fold, or any training error of a fold.
pub fn cross_validate_with_folds(
    params: &SvmParams,
    data: &Dataset,
    folds: &[usize],
) -> Result<CrossValidation> {
    params.check()?;
    let labels = data.labels();
    if folds.len() != labels.len() {
        return Err(SvmError::InvalidParameter(format!(
            "{} fold indices for {} samples",
            folds.len(),
            labels.len()
        )));
    }
    let k = folds.iter().max().map_or(0, |m| m + 1);
    if (0..k).any(|f| !folds.contains(&f)) || k < 2 {
        return Err(SvmError::InvalidParameter(
            "cross-validation folds must number 0..k (k >= 2) with none empty".into(),
        ));
    }
    let fold_params = params.clone().probability(false);
    let results: Vec<Result<Vec<(usize, i32)>>> = (0..k)
        .into_par_iter()
        .map(|f| {
            let train_idx: Vec<usize> = (0..labels.len()).filter(|&i| folds[i] != f).collect();
            let test_idx: Vec<usize> = (0..labels.len()).filter(|&i| folds[i] == f).collect();
            let model = train(&fold_params, &data.select(&train_idx), false)?;
            let test = data.select(&test_idx);
            let predicted = model.predict_labels(test.features())?;
            Ok(test_idx.into_iter().zip(predicted).collect())
        })
        .collect();
    let mut predicted = vec![0; labels.len()];
    for r in results {
        for (i, p) in r? {
            predicted[i] = p;
        }
    }
    let correct = predicted.iter().zip(labels).filter(|(p, y)| p == y).count();
    Ok(CrossValidation {
        accuracy: correct as f64 / labels.len() as f64,
        predicted,
    })
}

/// k-fold cross-validation of `params` on `data` (LIBSVM `-v k`).
///
/// # Errors
/// Bad `k`, or any training error of a fold (e.g. a fold with one class).
pub fn cross_validate(
    params: &SvmParams,
    data: &Dataset,
    k: usize,
    seed: u64,
) -> Result<CrossValidation> {
    params.check()?;
    let labels = data.labels();
    let folds = match params.kind {
        SvmKind::CSvc => stratified_folds(labels, k, seed)?,
        SvmKind::OneClass => stratified_folds(&vec![0; labels.len()], k, seed)?,
    };
    cross_validate_with_folds(params, data, &folds)
}

/// One cell of a grid search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridCell {
    /// Cost `C`.
    pub c: f64,
    /// Kernel `gamma`.
    pub gamma: f64,
    /// Cross-validated accuracy in [0, 1].
    pub accuracy: f64,
}

/// Result of [`grid_search`]: every cell, and the best one.
#[derive(Debug, Clone, PartialEq)]
pub struct GridSearch {
    /// Cells in `(C outer, gamma inner)` order.
    pub cells: Vec<GridCell>,
    /// Highest accuracy; ties go to the earlier cell (smaller C, then
    /// smaller gamma when the value lists are ascending).
    pub best: GridCell,
}

/// [`grid_search`] with given folds (e.g. [`grouped_folds`]), the same for
/// every cell.
///
/// # Errors
/// As [`grid_search`] and [`cross_validate_with_folds`].
pub fn grid_search_with_folds(
    params: &SvmParams,
    data: &Dataset,
    c_values: &[f64],
    gamma_values: &[f64],
    folds: &[usize],
) -> Result<GridSearch> {
    grid_search_by(params, c_values, gamma_values, |p| {
        cross_validate_with_folds(p, data, folds)
    })
}

/// Cross-validate every `(C, gamma)` combination in parallel, with the same
/// folds (same `seed`) for every cell so they compare fairly.
///
/// # Errors
/// Empty value lists, non-positive values, or any cross-validation error.
pub fn grid_search(
    params: &SvmParams,
    data: &Dataset,
    c_values: &[f64],
    gamma_values: &[f64],
    k: usize,
    seed: u64,
) -> Result<GridSearch> {
    grid_search_by(params, c_values, gamma_values, |p| {
        cross_validate(p, data, k, seed)
    })
}

fn grid_search_by(
    params: &SvmParams,
    c_values: &[f64],
    gamma_values: &[f64],
    cv: impl Fn(&SvmParams) -> Result<CrossValidation> + Sync,
) -> Result<GridSearch> {
    if c_values.is_empty() || gamma_values.is_empty() {
        return Err(SvmError::InvalidParameter(
            "grid search needs at least one C and one gamma".into(),
        ));
    }
    let grid: Vec<(f64, f64)> = c_values
        .iter()
        .flat_map(|&c| gamma_values.iter().map(move |&g| (c, g)))
        .collect();
    let cells: Vec<Result<GridCell>> = grid
        .par_iter()
        .map(|&(c, gamma)| {
            let p = params.clone().c(c).kernel(params.kernel.with_gamma(gamma));
            let cv = cv(&p)?;
            Ok(GridCell {
                c,
                gamma,
                accuracy: cv.accuracy,
            })
        })
        .collect();
    let cells: Vec<GridCell> = cells.into_iter().collect::<Result<_>>()?;
    let mut best = cells[0];
    for cell in &cells[1..] {
        if cell.accuracy > best.accuracy {
            best = *cell;
        }
    }
    Ok(GridSearch { cells, best })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;

    #[test]
    fn folds_are_stratified_and_balanced() -> Result<()> {
        let labels: Vec<i32> = (0..30).map(|i| if i < 20 { 1 } else { 2 }).collect();
        let folds = stratified_folds(&labels, 5, 3)?;
        for f in 0..5 {
            let ones = (0..30).filter(|&i| folds[i] == f && labels[i] == 1).count();
            let twos = (0..30).filter(|&i| folds[i] == f && labels[i] == 2).count();
            assert_eq!(ones, 4);
            assert_eq!(twos, 2);
        }
        assert_eq!(folds, stratified_folds(&labels, 5, 3)?);
        assert_ne!(folds, stratified_folds(&labels, 5, 4)?);
        assert!(stratified_folds(&labels, 1, 0).is_err());
        Ok(())
    }

    #[test]
    fn grouped_folds_keep_groups_whole_and_spread_labels() -> Result<()> {
        // 10 groups of 3 samples; groups 0..6 label 1, 6..10 label 2.
        let groups: Vec<usize> = (0..30).map(|i| i / 3).collect();
        let labels: Vec<i32> = groups.iter().map(|&g| if g < 6 { 1 } else { 2 }).collect();
        let folds = grouped_folds(&groups, &labels, 3, 11)?;
        for g in 0..10 {
            let f: Vec<usize> = (0..30)
                .filter(|&i| groups[i] == g)
                .map(|i| folds[i])
                .collect();
            assert!(f.iter().all(|&x| x == f[0]), "group {g} split: {f:?}");
        }
        for f in 0..3 {
            let ones = (0..10).filter(|&g| folds[g * 3] == f && g < 6).count();
            assert_eq!(ones, 2, "fold {f}");
        }
        assert_eq!(folds, grouped_folds(&groups, &labels, 3, 11)?);
        assert!(grouped_folds(&groups, &labels, 11, 0).is_err());
        assert!(grouped_folds(&groups[..3], &labels, 2, 0).is_err());
        Ok(())
    }
}
