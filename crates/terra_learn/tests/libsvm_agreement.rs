//! Agreement with the real LIBSVM (fixtures from tests/fixtures/make_fixtures.py).
#![allow(clippy::unwrap_used)]

mod common;

use common::{cases, expected_decisions, max_relative_difference};
use terra_core::learn::Fit;
use terra_learn::svm::{SvmKind, read_model, write_model};

/// Decision-value tolerance of issue 3.
const REL_TOL: f64 = 1e-9;
/// Decision values this close to zero are ties: the sign may differ.
const TIE: f64 = 1e-9;

#[test]
fn prediction_engine_matches_libsvm_on_libsvm_models() {
    for case in cases() {
        let dec = case.model.decision_values(case.data.features()).unwrap();
        let want = expected_decisions(&case.expected);
        let rel = max_relative_difference(&dec, &want, &case.model.parts().rho);
        eprintln!(
            "{}: engine vs LIBSVM max relative decision difference {rel:.2e}",
            case.name
        );
        assert!(
            rel < REL_TOL,
            "{}: max relative decision difference {rel:e}",
            case.name
        );
        let labels = case.model.predict_labels(case.data.features()).unwrap();
        for (i, (ours, e)) in labels.iter().zip(&case.expected).enumerate() {
            let tie = e.decision.iter().any(|d| d.abs() < TIE);
            assert!(
                *ours == e.label || tie,
                "{} row {i}: label {ours} vs LIBSVM {}",
                case.name,
                e.label
            );
        }
        if case.model.has_probability() {
            let (plabels, prob) = case
                .model
                .predict_labels_and_probabilities(case.data.features())
                .unwrap();
            let mut worst = 0.0f64;
            for (i, e) in case.expected.iter().enumerate() {
                for (k, &p) in e.probabilities.iter().enumerate() {
                    let d = (prob[[i, k]] - p).abs();
                    worst = worst.max(d);
                    assert!(
                        d < 1e-9,
                        "{} row {i} class {k}: probability {} vs {p}",
                        case.name,
                        prob[[i, k]]
                    );
                }
                assert_eq!(Some(plabels[i]), e.prob_label, "{} row {i}", case.name);
            }
            eprintln!(
                "{}: engine vs LIBSVM max abs probability difference {worst:.2e}",
                case.name
            );
        }
    }
}

#[test]
fn training_on_libsvm_rs_reproduces_libsvm_models() {
    for case in cases() {
        let ours = case.params.fit(&case.data).unwrap();
        let theirs = case.model.parts();
        let mine = ours.parts();
        assert_eq!(mine.labels, theirs.labels, "{}", case.name);
        assert_eq!(mine.n_sv_per_class, theirs.n_sv_per_class, "{}", case.name);
        assert_eq!(
            ours.n_support_vectors(),
            case.model.n_support_vectors(),
            "{}",
            case.name
        );
        for (a, b) in mine.rho.iter().zip(&theirs.rho) {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "{}: rho {a} vs {b}",
                case.name
            );
        }
        let dec = ours.decision_values(case.data.features()).unwrap();
        let want = expected_decisions(&case.expected);
        let rel = max_relative_difference(&dec, &want, &case.model.parts().rho);
        eprintln!(
            "{}: trained model vs LIBSVM max relative decision difference {rel:.2e}",
            case.name
        );
        assert!(
            rel < 1e-6,
            "{}: trained model decision values differ by {rel:e}",
            case.name
        );
        if case.params.has_probability() && case.params.kind() == SvmKind::CSvc {
            // Platt folds are shuffled differently (our seeded RNG vs glibc
            // rand()), so only closeness is expected.
            let prob = ours.predict_probabilities(case.data.features()).unwrap();
            let mut worst = 0.0f64;
            for (i, e) in case.expected.iter().enumerate() {
                for (k, &p) in e.probabilities.iter().enumerate() {
                    worst = worst.max((prob[[i, k]] - p).abs());
                }
            }
            eprintln!(
                "{}: trained probabilities vs LIBSVM max abs difference {worst:.3}",
                case.name
            );
            assert!(
                worst < 0.1,
                "{}: probabilities differ from LIBSVM's by up to {worst}",
                case.name
            );
        }
    }
}

#[test]
fn model_writer_round_trips_and_libsvm_rs_reads_it() {
    for case in cases() {
        let mut buf = Vec::new();
        write_model(&mut buf, &case.model).unwrap();
        let back = read_model(buf.as_slice()).unwrap();
        let back = back.with_n_features(case.model.n_features()).unwrap();
        assert_eq!(back.parts(), case.model.parts(), "{}", case.name);
        // An independent parser (libsvm-rs's port of LIBSVM's reader) loads our file.
        let theirs = libsvm_rs::io::load_model_from_reader(buf.as_slice()).unwrap();
        let dec = terra_learn::svm::libsvm_rs_decision_values(&theirs, case.data.features());
        let rel = max_relative_difference(
            &dec,
            &expected_decisions(&case.expected),
            &case.model.parts().rho,
        );
        assert!(
            rel < REL_TOL,
            "{}: libsvm-rs on our file differs by {rel:e}",
            case.name
        );
    }
}

#[test]
fn training_is_deterministic_and_seeded() {
    let case = cases().into_iter().next().unwrap();
    let a = case.params.clone().seed(1).fit(&case.data).unwrap();
    let b = case.params.clone().seed(1).fit(&case.data).unwrap();
    let c = case.params.clone().seed(2).fit(&case.data).unwrap();
    assert_eq!(a.parts(), b.parts());
    assert_ne!(a.parts().prob_a, c.parts().prob_a);
    assert_eq!(a.parts().rho, c.parts().rho);
}
