//! The three SVM benchmarks of issue 3, on synthetic seeded data with
//! overlapping classes (generated identically by
//! `benches/reference/libsvm_bench.py`, which times LIBSVM and scikit-learn
//! on the same data; results in BENCHMARKS.md).
//!
//! (a) RBF C-SVC, 2400 x 17 (400 known vs 2000 world), C = 1, gamma = 1,
//!     weights 1 : 0.05 — decision values for 100 000 points, and training.
//! (b) linear C-SVC with probabilities, 3 classes x 400 x 4 features, C = 10
//!     — probabilities for 300 000 points.
//! (c) RBF C-SVC with probabilities, 1593 x 558 (1289 / 209 / 95), C = 100,
//!     gamma = 5e-5 — training.
//!
//! Naive baseline: `libsvm-rs`'s one-row-at-a-time `predict_values` (what
//! LIBSVM's `svm_predict` does), on a 5 000-point slice.
#![allow(missing_docs, clippy::unwrap_used)]

use std::time::Duration;
use terra_core::splitmix::SplitMix64; // mirrored in benches/reference/*.py

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::{Array2, s};
use terra_core::learn::Fit;
use terra_learn::Dataset;
use terra_learn::svm::{Kernel, SvmParams, libsvm_rs_decision_values, to_libsvm_rs};

/// (a) "known" terrain (+1) vs "world" (-1): the world is 20 % known-like
/// pixels and 80 % broader appearance; features roughly in [0, 1].
fn novelty_rows(rng: &mut SplitMix64, n: usize, known: bool) -> Array2<f64> {
    let mut x = Array2::zeros((n, 17));
    for i in 0..n {
        let like_known = known || rng.uniform() < 0.2;
        for j in 0..17 {
            x[[i, j]] = if like_known {
                0.55 + 0.1 * (j as f64 / 17.0) + 0.12 * rng.normal()
            } else {
                0.5 + 0.25 * rng.normal()
            };
        }
    }
    x
}

fn novelty_data() -> (Dataset, Array2<f64>) {
    let mut rng = SplitMix64::new(1);
    let known = novelty_rows(&mut rng, 400, true);
    let world = novelty_rows(&mut rng, 2000, false);
    let x = ndarray::concatenate![ndarray::Axis(0), known, world];
    let y: Vec<i32> = (0..2400).map(|i| if i < 400 { 1 } else { -1 }).collect();
    let mut test = novelty_rows(&mut rng, 100_000, false);
    // A quarter of the test pixels are of the known terrain.
    let k = novelty_rows(&mut rng, 25_000, true);
    test.slice_mut(s![..25_000, ..]).assign(&k);
    (Dataset::new(x, y).unwrap(), test)
}

/// (b) three terrain classes in a 4-D colour space, overlapping.
fn color_rows(rng: &mut SplitMix64, n: usize, class: usize) -> Array2<f64> {
    const MEANS: [[f64; 4]; 3] = [
        [0.2, 0.3, 0.5, 0.1],
        [0.5, 0.4, 0.3, 0.3],
        [0.4, 0.6, 0.2, 0.5],
    ];
    let mut x = Array2::zeros((n, 4));
    for i in 0..n {
        for j in 0..4 {
            x[[i, j]] = MEANS[class][j] + 0.12 * rng.normal();
        }
    }
    x
}

fn color_data() -> (Dataset, Array2<f64>) {
    let mut rng = SplitMix64::new(2);
    let parts: Vec<Array2<f64>> = (0..3).map(|c| color_rows(&mut rng, 400, c)).collect();
    let x = ndarray::concatenate![ndarray::Axis(0), parts[0], parts[1], parts[2]];
    let y: Vec<i32> = (0..1200).map(|i: i32| i / 400 + 1).collect();
    let tests: Vec<Array2<f64>> = (0..3).map(|c| color_rows(&mut rng, 100_000, c)).collect();
    let test = ndarray::concatenate![ndarray::Axis(0), tests[0], tests[1], tests[2]];
    (Dataset::new(x, y).unwrap(), test)
}

/// (c) 558 features of scale ~5, class means differing on the first 60.
fn wide_data() -> Dataset {
    let mut rng = SplitMix64::new(3);
    let counts = [1289usize, 209, 95];
    let n: usize = counts.iter().sum();
    let mut x = Array2::zeros((n, 558));
    let mut y = Vec::with_capacity(n);
    let mut row = 0;
    for (c, &count) in counts.iter().enumerate() {
        for _ in 0..count {
            for j in 0..558 {
                let shift = if j < 60 {
                    2.0 * ((c + j) % 3) as f64
                } else {
                    0.0
                };
                x[[row, j]] = 20.0 + shift + 5.0 * rng.normal();
            }
            y.push(c as i32 + 1);
            row += 1;
        }
    }
    Dataset::new(x, y).unwrap()
}

fn bench(c: &mut Criterion) {
    libsvm_rs::set_quiet(true);
    let (novelty, novelty_test) = novelty_data();
    let params_a = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 })
        .c(1.0)
        .class_weight(-1, 0.05);
    let model_a = params_a.fit(&novelty).unwrap();
    eprintln!("(a) {} support vectors", model_a.n_support_vectors());
    let mut g = c.benchmark_group("a_rbf_novelty_2400x17");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("decision_values_100k", |b| {
        b.iter(|| model_a.decision_values(novelty_test.view()).unwrap())
    });
    let reference = to_libsvm_rs(&model_a);
    let slice = novelty_test.slice(s![..5_000, ..]);
    g.bench_function("naive_libsvm_rs_decision_values_5k", |b| {
        b.iter(|| libsvm_rs_decision_values(&reference, slice))
    });
    g.bench_function("train", |b| b.iter(|| params_a.fit(&novelty).unwrap()));
    g.finish();

    let (color, color_test) = color_data();
    let params_b = SvmParams::c_svc(Kernel::Linear).c(10.0).probability(true);
    let model_b = params_b.fit(&color).unwrap();
    eprintln!("(b) {} support vectors", model_b.n_support_vectors());
    let mut g = c.benchmark_group("b_linear_prob_3x400x4");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("decision_values_300k", |b| {
        b.iter(|| model_b.decision_values(color_test.view()).unwrap())
    });
    g.bench_function("probabilities_300k", |b| {
        b.iter(|| model_b.predict_probabilities(color_test.view()).unwrap())
    });
    g.bench_function("train", |b| b.iter(|| params_b.fit(&color).unwrap()));
    g.finish();

    let wide = wide_data();
    let params_c = SvmParams::c_svc(Kernel::Rbf { gamma: 5e-5 })
        .c(100.0)
        .probability(true);
    let model_c = params_c.fit(&wide).unwrap();
    eprintln!("(c) {} support vectors", model_c.n_support_vectors());
    let mut g = c.benchmark_group("c_rbf_prob_1593x558");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("train", |b| b.iter(|| params_c.fit(&wide).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
