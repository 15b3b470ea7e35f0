//! Bad input gives a clear error, never a panic or a NaN model (issue 3).
#![allow(clippy::unwrap_used)]

use ndarray::{Array2, array};
use terra_core::learn::{Fit, Predict};
use terra_learn::kmeans::{KMeansError, KMeansParams};
use terra_learn::mixture::{GmmError, GmmParams};
use terra_learn::svm::{Kernel, SvmError, SvmParams, read_data, read_model};
use terra_learn::{Dataset, DatasetError};

fn two_class() -> Dataset {
    Dataset::new(
        array![[0.0, 0.0], [0.1, 0.2], [1.0, 1.0], [0.9, 1.1]],
        vec![1, 1, -1, -1],
    )
    .unwrap()
}

#[test]
fn svm_training_rejects_bad_data_and_parameters() {
    let empty = Dataset::new(Array2::zeros((0, 2)), vec![]).unwrap();
    assert!(matches!(
        SvmParams::c_svc(Kernel::Linear).fit(&empty),
        Err(SvmError::EmptyData)
    ));
    let one = Dataset::new(array![[0.0], [1.0]], vec![3, 3]).unwrap();
    let err = SvmParams::c_svc(Kernel::Linear).fit(&one).unwrap_err();
    assert!(matches!(err, SvmError::SingleClass { label: 3 }));
    assert!(err.to_string().contains("one-class"));
    // ... but a one-class SVM accepts it.
    assert!(
        SvmParams::one_class(Kernel::Rbf { gamma: 1.0 })
            .fit(&one)
            .is_ok()
    );
    assert!(matches!(
        Dataset::new(array![[0.0, f64::INFINITY]], vec![1]),
        Err(DatasetError::NonFinite {
            row: 0,
            column: 1,
            ..
        })
    ));
    let data = two_class();
    for params in [
        SvmParams::c_svc(Kernel::Linear).c(0.0),
        SvmParams::c_svc(Kernel::Linear).c(-1.0),
        SvmParams::c_svc(Kernel::Rbf { gamma: 0.0 }),
        SvmParams::c_svc(Kernel::Rbf { gamma: -2.0 }),
        SvmParams::c_svc(Kernel::Sigmoid {
            gamma: f64::NAN,
            coef0: 0.0,
        }),
        SvmParams::c_svc(Kernel::Linear).class_weight(7, 0.5),
        SvmParams::one_class(Kernel::Linear).nu(0.0),
    ] {
        assert!(
            matches!(params.fit(&data), Err(SvmError::InvalidParameter(_))),
            "{params:?}"
        );
    }
}

#[test]
fn svm_prediction_rejects_wrong_width_and_nan() {
    let model = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 })
        .fit(&two_class())
        .unwrap();
    let err = model.predict(array![[0.0, 0.0, 0.0]].view()).unwrap_err();
    assert!(matches!(
        err,
        SvmError::DimensionMismatch {
            expected: 2,
            got: 3
        }
    ));
    assert!(model.predict(array![[f64::NAN, 0.0]].view()).is_err());
    assert!(matches!(
        model.predict_probabilities(array![[0.0, 0.0]].view()),
        Err(SvmError::NoProbabilityModel)
    ));
    // Empty batches are fine.
    assert_eq!(
        model.predict(Array2::zeros((0, 2)).view()).unwrap(),
        Vec::<i32>::new()
    );
}

#[test]
fn huge_parameters_do_not_produce_nan_models() {
    // Absurd C and gamma still give finite decision values (or an error).
    let data = two_class();
    if let Ok(m) = SvmParams::c_svc(Kernel::Rbf { gamma: 1e300 })
        .c(1e300)
        .fit(&data)
    {
        let d = m.decision_values(data.features()).unwrap();
        assert!(d.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn malformed_files_name_the_line() {
    let err = read_data("+1 1:1 2:2\n-1 3:1 2:2\n".as_bytes()).unwrap_err();
    assert!(matches!(err, SvmError::Parse { line: 2, .. }), "{err}");
    let err = read_data("+1 1:1\n\n+1 1:1e999\n".as_bytes()).unwrap_err();
    assert!(matches!(err, SvmError::Parse { line: 3, .. }), "{err}");
    assert!(
        read_data("+1 1:1\n".as_bytes())
            .unwrap()
            .to_dataset(None)
            .is_ok()
    );
    let non_integer = read_data("0.5 1:1\n1 1:2\n".as_bytes()).unwrap();
    assert!(matches!(
        non_integer.to_dataset(None),
        Err(SvmError::Parse { line: 1, .. })
    ));
}

#[test]
fn newer_or_broken_model_files_are_rejected() {
    let header = "svm_type c_svc\nkernel_type linear\nnr_class 2\ntotal_sv 2\nrho 0\nlabel 1 -1\nnr_sv 1 1\nSV\n";
    assert!(read_model(format!("{header}1 1:1\n-1 1:-1\n").as_bytes()).is_ok());
    let newer = header.replace("rho 0", "rho 0\nsv_weights_v4 1 2");
    assert!(matches!(
        read_model(newer.as_bytes()),
        Err(SvmError::Parse { line: 6, .. })
    ));
    let precomputed = header.replace("linear", "precomputed");
    assert!(matches!(
        read_model(precomputed.as_bytes()),
        Err(SvmError::Parse { line: 2, .. })
    ));
    let wrong_rho = header.replace("rho 0", "rho 0 1");
    assert!(matches!(
        read_model(format!("{wrong_rho}1 1:1\n-1 1:-1\n").as_bytes()),
        Err(SvmError::InvalidModel(_))
    ));
    assert!(read_model(format!("{header}1 1:1\n-1 1:-1\n0.5 1:2\n").as_bytes()).is_err());
    assert!(read_model(format!("{header}1 1:1\n-1 2:1 1:3\n").as_bytes()).is_err());
    let no_gamma = header.replace("linear", "rbf");
    assert!(read_model(format!("{no_gamma}1 1:1\n-1 1:-1\n").as_bytes()).is_err());
    assert!(read_model("svm_type c_svc\n".as_bytes()).is_err());
}

#[test]
fn clustering_rejects_bad_input() {
    let x = array![[0.0, 1.0], [f64::NAN, 0.0]];
    assert!(matches!(
        KMeansParams::new(1).fit(&x.view()),
        Err(KMeansError::Data(_))
    ));
    assert!(matches!(
        GmmParams::new(1).fit(&x.view()),
        Err(GmmError::Data(_))
    ));
    let x = array![[0.0, 1.0], [1.0, 0.0]];
    assert!(matches!(
        GmmParams::new(3).fit(&x.view()),
        Err(GmmError::TooFewSamples { .. })
    ));
    let km = KMeansParams::new(2).fit(&x.view()).unwrap();
    assert!(matches!(
        km.predict(array![[0.0]].view()),
        Err(KMeansError::DimensionMismatch { .. })
    ));
    let g = GmmParams::new(1).fit(&x.view()).unwrap();
    assert!(matches!(
        g.log_density(array![[0.0]].view()),
        Err(GmmError::DimensionMismatch { .. })
    ));
}

#[test]
fn public_types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<terra_learn::svm::SvmModel>();
    check::<terra_learn::svm::SvmParams>();
    check::<terra_learn::svm::SvmError>();
    check::<terra_learn::kmeans::KMeans>();
    check::<terra_learn::mixture::GaussianMixture>();
    check::<terra_learn::metrics::RocCurve>();
    check::<Dataset>();
}
