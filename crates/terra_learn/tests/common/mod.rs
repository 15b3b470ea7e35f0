//! Shared helpers of the integration tests: the LIBSVM fixtures.
#![allow(dead_code, clippy::unwrap_used)]

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use ndarray::Array2;
use terra_learn::Dataset;
use terra_learn::svm::{Kernel, SvmModel, SvmParams, read_data, read_model};

/// Path of a fixture file.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// LIBSVM's output for one row.
#[derive(Debug, Clone)]
pub struct Expected {
    pub label: i32,
    pub decision: Vec<f64>,
    pub prob_label: Option<i32>,
    pub probabilities: Vec<f64>,
}

/// One fixture case.
pub struct Case {
    pub name: &'static str,
    pub data: Dataset,
    pub model: SvmModel,
    pub expected: Vec<Expected>,
    /// The parameters make_fixtures.py passed to svm-train.
    pub params: SvmParams,
}

pub fn read_expected(name: &str) -> Vec<Expected> {
    let text = std::fs::read_to_string(fixture(&format!("{name}.expected"))).unwrap();
    text.lines()
        .map(|line| {
            let (dec_part, prob_part) = match line.split_once('|') {
                Some((a, b)) => (a, Some(b)),
                None => (line, None),
            };
            let mut t = dec_part.split_whitespace();
            let label = t.next().unwrap().parse().unwrap();
            let decision = t.map(|v| v.parse().unwrap()).collect();
            let (prob_label, probabilities) = match prob_part {
                Some(p) => {
                    let mut t = p.split_whitespace();
                    let l = t.next().unwrap().parse().unwrap();
                    (Some(l), t.map(|v| v.parse().unwrap()).collect())
                }
                None => (None, Vec::new()),
            };
            Expected {
                label,
                decision,
                prob_label,
                probabilities,
            }
        })
        .collect()
}

pub fn load_case(name: &'static str, params: SvmParams) -> Case {
    let sparse = read_data(BufReader::new(
        File::open(fixture(&format!("{name}.data"))).unwrap(),
    ))
    .unwrap();
    let model = read_model(BufReader::new(
        File::open(fixture(&format!("{name}.model"))).unwrap(),
    ))
    .unwrap();
    let width = sparse.max_index().max(model.n_features());
    let data = sparse.to_dataset(Some(width)).unwrap();
    let model = model.with_n_features(width).unwrap();
    Case {
        name,
        data,
        model,
        expected: read_expected(name),
        params,
    }
}

/// All fixture cases with the svm-train options of make_fixtures.py.
pub fn cases() -> Vec<Case> {
    vec![
        load_case(
            "iris_rbf_prob",
            SvmParams::c_svc(Kernel::Rbf { gamma: 0.5 })
                .c(10.0)
                .probability(true),
        ),
        load_case(
            "wine_poly",
            SvmParams::c_svc(Kernel::Polynomial {
                degree: 3,
                gamma: 0.1,
                coef0: 1.0,
            })
            .c(1.0),
        ),
        load_case(
            "wine_sigmoid",
            SvmParams::c_svc(Kernel::Sigmoid {
                gamma: 0.02,
                coef0: 0.0,
            })
            .c(5.0),
        ),
        load_case(
            "wine_linear_prob",
            SvmParams::c_svc(Kernel::Linear).c(10.0).probability(true),
        ),
        load_case(
            "breast_rbf_weighted",
            SvmParams::c_svc(Kernel::Rbf { gamma: 0.1 })
                .c(1.0)
                .class_weight(-1, 0.05),
        ),
        load_case(
            "breast_linear_prob",
            SvmParams::c_svc(Kernel::Linear).c(1.0).probability(true),
        ),
        load_case(
            "iris_oneclass",
            SvmParams::one_class(Kernel::Rbf { gamma: 0.5 })
                .nu(0.1)
                .probability(true),
        ),
    ]
}

/// Expected decision values as a matrix.
pub fn expected_decisions(expected: &[Expected]) -> Array2<f64> {
    let m = expected[0].decision.len();
    Array2::from_shape_fn((expected.len(), m), |(i, j)| expected[i].decision[j])
}

/// Largest relative difference `|a - b| / max(|b|, floor)`. Decision
/// values at margin support vectors are cancellations (`sum - rho ~ 1e-8`
/// while the terms are ~1): their last bits are rounding noise in LIBSVM
/// too, so values are compared relative to at least `1e-6 * max(1, |rho|)`.
pub fn max_relative_difference(ours: &Array2<f64>, reference: &Array2<f64>, rho: &[f64]) -> f64 {
    let scale = rho.iter().fold(1.0f64, |m, r| m.max(r.abs()));
    let floor = 1e-6 * scale;
    ours.iter()
        .zip(reference.iter())
        .map(|(a, b)| (a - b).abs() / b.abs().max(floor))
        .fold(0.0, f64::max)
}
