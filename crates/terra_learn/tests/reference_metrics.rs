//! Metrics and mixtures against scipy / scikit-learn values
//! (tests/fixtures/reference_metrics.txt, written by make_fixtures.py).
#![allow(clippy::unwrap_used)]

mod common;

use std::collections::HashMap;

use terra_core::learn::Fit;
use terra_learn::metrics::{RocCurve, mean_confidence_interval, std_dev_confidence_interval};
use terra_learn::mixture::GmmParams;

fn reference() -> HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(common::fixture("reference_metrics.txt")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let mut t = l.split_whitespace();
            let key = t.next().unwrap().to_string();
            (key, t.map(|v| v.parse().unwrap()).collect())
        })
        .collect()
}

#[test]
fn confidence_intervals_match_scipy() {
    let r = reference();
    let samples = &r["ci_samples"];
    let m = mean_confidence_interval(samples, 0.95).unwrap();
    let s = std_dev_confidence_interval(samples, 0.95).unwrap();
    for (got, want) in [m.estimate, m.lower, m.upper].iter().zip(&r["mean_ci"]) {
        assert!((got - want).abs() < 1e-9, "mean CI {got} vs scipy {want}");
    }
    for (got, want) in [s.estimate, s.lower, s.upper].iter().zip(&r["sd_ci"]) {
        assert!((got - want).abs() < 1e-9, "sd CI {got} vs scipy {want}");
    }
}

#[test]
fn auc_matches_scikit_learn() {
    let r = reference();
    let truth: Vec<bool> = r["roc_truth"].iter().map(|&v| v == 1.0).collect();
    let roc = RocCurve::from_scores(&r["roc_scores"], &truth).unwrap();
    let want = r["roc_auc"][0];
    assert!(
        (roc.auc() - want).abs() < 1e-12,
        "AUC {} vs sklearn {want}",
        roc.auc()
    );
}

#[test]
fn gmm_reaches_scikit_learn_likelihood_on_iris() {
    let r = reference();
    let case = common::load_case(
        "iris_rbf_prob",
        terra_learn::svm::SvmParams::c_svc(terra_learn::svm::Kernel::Linear),
    );
    let x = case.data.features();
    let gmm = GmmParams::new(3)
        .n_init(10)
        .tolerance(1e-6)
        .max_iterations(500)
        .seed(0)
        .fit(&x)
        .unwrap();
    let want = r["gmm_iris_3_mean_log_likelihood"][0];
    let got = gmm.mean_log_likelihood();
    // EM finds local optima; ours must be at least as good as sklearn's
    // best of 10 up to a small margin.
    assert!(
        got > want - 0.05,
        "mean log-likelihood {got} vs scikit-learn {want}"
    );
}
