//! `terralearn svm train|predict` end to end, against the LIBSVM fixtures of
//! crates/terra_learn/tests/fixtures (made by the real LIBSVM).
#![allow(clippy::unwrap_used)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ndarray::{Array1, Array2};

mod common;
use common::{assert_fails_with, failure_stderr};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../terra_learn/tests/fixtures")
        .join(name)
}

fn terralearn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_terralearn"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// LIBSVM's labels and decision values from a `.expected` fixture.
fn expected(name: &str) -> Vec<(i32, Vec<f64>)> {
    fs::read_to_string(fixture(&format!("{name}.expected")))
        .unwrap()
        .lines()
        .map(|l| {
            let mut t = l.split('|').next().unwrap().split_whitespace();
            let label = t.next().unwrap().parse().unwrap();
            (label, t.map(|v| v.parse().unwrap()).collect())
        })
        .collect()
}

fn predictions(path: &Path) -> Vec<(i32, Vec<f64>)> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut t = l.split_whitespace();
            let label = t.next().unwrap().parse().unwrap();
            (label, t.map(|v| v.parse().unwrap()).collect())
        })
        .collect()
}

#[test]
fn train_and_predict_reproduce_libsvm() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("iris.model");
    let data = fixture("iris_rbf_prob.data");
    let out = terralearn(&[
        "svm",
        "train",
        "-q",
        "-g",
        "0.5",
        "-c",
        "10",
        "-b",
        "1",
        data.to_str().unwrap(),
        model.to_str().unwrap(),
    ]);
    ok(&out);
    let pred = dir.path().join("iris.pred");
    let out = terralearn(&[
        "svm",
        "predict",
        "--decision-values",
        data.to_str().unwrap(),
        model.to_str().unwrap(),
        pred.to_str().unwrap(),
    ]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("Accuracy = "));
    let ours = predictions(&pred);
    let theirs = expected("iris_rbf_prob");
    assert_eq!(ours.len(), theirs.len());
    for ((l1, d1), (l2, d2)) in ours.iter().zip(&theirs) {
        assert_eq!(l1, l2);
        for (a, b) in d1.iter().zip(d2) {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1e-6),
                "{a} vs LIBSVM {b}"
            );
        }
    }
    // -b 1 output: header + one row of probabilities per sample.
    let prob = dir.path().join("iris.prob");
    ok(&terralearn(&[
        "svm",
        "predict",
        "-q",
        "-b",
        "1",
        data.to_str().unwrap(),
        model.to_str().unwrap(),
        prob.to_str().unwrap(),
    ]));
    let text = fs::read_to_string(&prob).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("labels 1 2 3"));
    for line in lines {
        let p: f64 = line
            .split_whitespace()
            .skip(1)
            .map(|v| v.parse::<f64>().unwrap())
            .sum();
        assert!((p - 1.0).abs() < 1e-9);
    }
}

#[test]
fn predicts_with_a_model_written_by_libsvm() {
    let dir = tempfile::tempdir().unwrap();
    let pred = dir.path().join("wine.pred");
    let out = terralearn(&[
        "svm",
        "predict",
        "-q",
        "--decision-values",
        fixture("wine_poly.data").to_str().unwrap(),
        fixture("wine_poly.model").to_str().unwrap(),
        pred.to_str().unwrap(),
    ]);
    ok(&out);
    let labels: Vec<i32> = predictions(&pred).into_iter().map(|p| p.0).collect();
    let want: Vec<i32> = expected("wine_poly").into_iter().map(|e| e.0).collect();
    assert_eq!(labels, want);
}

#[test]
fn class_weight_flags_reach_the_solver() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("b.model");
    let data = fixture("breast_rbf_weighted.data");
    ok(&terralearn(&[
        "svm",
        "train",
        "-q",
        "-g",
        "0.1",
        "-w-1",
        "0.05",
        data.to_str().unwrap(),
        model.to_str().unwrap(),
    ]));
    let ours = fs::read_to_string(&model).unwrap();
    let theirs = fs::read_to_string(fixture("breast_rbf_weighted.model")).unwrap();
    let nr_sv = |t: &str| {
        t.lines()
            .find(|l| l.starts_with("nr_sv"))
            .unwrap()
            .to_string()
    };
    assert_eq!(nr_sv(&ours), nr_sv(&theirs));
}

#[test]
fn npy_input_and_cross_validation() {
    let dir = tempfile::tempdir().unwrap();
    let mut x = Array2::<f64>::zeros((60, 2));
    let mut y = Array1::<i64>::zeros(60);
    for i in 0..60 {
        let c = (i % 2) as f64;
        let t = i as f64;
        x[[i, 0]] = c * 2.0 + 0.4 * (t * 1.3).sin();
        x[[i, 1]] = c - 0.4 * (t * 0.7).cos();
        y[i] = if i % 2 == 0 { 1 } else { 2 };
    }
    let xf = dir.path().join("x.npy");
    let yf = dir.path().join("y.npy");
    ndarray_npy::write_npy(&xf, &x).unwrap();
    ndarray_npy::write_npy(&yf, &y).unwrap();
    let model = dir.path().join("m.model");
    ok(&terralearn(&[
        "svm",
        "train",
        "-q",
        "--npy",
        "-t",
        "0",
        xf.to_str().unwrap(),
        yf.to_str().unwrap(),
        model.to_str().unwrap(),
    ]));
    let pred = dir.path().join("p.txt");
    let out = terralearn(&[
        "svm",
        "predict",
        "--npy",
        "--labels",
        yf.to_str().unwrap(),
        xf.to_str().unwrap(),
        model.to_str().unwrap(),
        pred.to_str().unwrap(),
    ]);
    ok(&out);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("Accuracy = 100% (60/60)"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = terralearn(&[
        "svm",
        "train",
        "--npy",
        "-v",
        "5",
        xf.to_str().unwrap(),
        yf.to_str().unwrap(),
    ]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("Cross Validation Accuracy = "));
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.data");
    fs::write(&bad, "1 1:0.5 2:1\n-1 1:0.2 2:oops\n").unwrap();
    let out = terralearn(&[
        "svm",
        "train",
        bad.to_str().unwrap(),
        dir.path().join("m").to_str().unwrap(),
    ]);
    let err = failure_stderr(&out);
    assert!(err.contains("line 2") && err.contains("oops"), "{err}");

    let data = fixture("iris_rbf_prob.data");
    let out = terralearn(&[
        "svm",
        "train",
        "-c",
        "0",
        data.to_str().unwrap(),
        dir.path().join("m").to_str().unwrap(),
    ]);
    assert_fails_with(&out, "C must be");

    let one_class = dir.path().join("one.data");
    fs::write(&one_class, "1 1:0.5\n1 1:0.7\n").unwrap();
    let out = terralearn(&[
        "svm",
        "train",
        one_class.to_str().unwrap(),
        dir.path().join("m").to_str().unwrap(),
    ]);
    assert_fails_with(&out, "only class 1");

    let broken = dir.path().join("broken.model");
    fs::write(&broken, "svm_type c_svc\nkernel_type rbf\ngamma 1\nnr_class 2\ntotal_sv 3\nrho 0\nlabel 1 -1\nnr_sv 2 1\nSV\n1 1:1\n").unwrap();
    let out = terralearn(&[
        "svm",
        "predict",
        data.to_str().unwrap(),
        broken.to_str().unwrap(),
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert_fails_with(&out, "total_sv");

    let out = terralearn(&["svm", "train", "-x", "1", data.to_str().unwrap()]);
    assert_fails_with(&out, "unknown option -x");
}
