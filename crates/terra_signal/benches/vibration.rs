//! Vibration-feature benchmarks of issue 4 (thesis 2.1.2).
//!
//! (a) `features_1593_segments_*`: the 558 log-PSD features (MATLAB
//!     `pwelch(x, [], [], 2048)` semantics: 8 Hamming sub-windows of 9800
//!     samples, 50 % overlap, each folded to 2048 points) of 1593 one-second
//!     segments at 44.1 kHz — the thesis's data set size — on one thread and
//!     on all cores (rayon). The segments cycle through a pool of 64 distinct
//!     seeded noise segments (the work per segment does not depend on its
//!     values; 1593 x 44100 f64 would be 560 MB). `reference/welch_bench.py`
//!     times scipy/numpy on exactly the same pool and count.
//! (b) `one_segment_end_to_end`: features of one segment plus an RBF C-SVC
//!     with probabilities (C = 100, gamma = 5e-5, 3 classes trained on 600
//!     synthetic segments) — the per-segment cost on the rover; target < 1 ms.
#![allow(missing_docs, clippy::unwrap_used)]

use std::time::Duration;
use terra_core::splitmix::SplitMix64; // mirrored in benches/reference/*.py

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;
use rayon::prelude::*;
use terra_core::learn::Fit;
use terra_learn::Dataset;
use terra_learn::svm::{Kernel, SvmParams};
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};

const SEGMENT_LEN: usize = 44_100;
const POOL: usize = 64;
const SEGMENTS: usize = 1593;

/// AR(1) noise `x[n] = a x[n-1] + e[n]`: `a` sets the spectral tilt.
fn segment(rng: &mut SplitMix64, a: f64) -> Vec<f64> {
    let mut x = vec![0.0; SEGMENT_LEN];
    let mut prev = 0.0;
    for v in &mut x {
        prev = a * prev + 0.1 * rng.normal();
        *v = prev;
    }
    x
}

fn pool() -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(2009);
    (0..POOL)
        .map(|i| segment(&mut rng, 0.3 + 0.6 * (i % 8) as f64 / 8.0))
        .collect()
}

fn features(c: &mut Criterion) {
    let extractor = VibrationFeatures::new(VibrationFeatureConfig::default()).unwrap();
    let pool = pool();
    let mut g = c.benchmark_group("vibration");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    g.bench_function("features_1593_segments_1_thread", |b| {
        b.iter(|| {
            (0..SEGMENTS)
                .map(|i| extractor.features_from_segment(&pool[i % POOL]).unwrap()[1])
                .sum::<f64>()
        })
    });
    g.bench_function("features_1593_segments_all_cores", |b| {
        b.iter(|| {
            (0..SEGMENTS)
                .into_par_iter()
                .map(|i| extractor.features_from_segment(&pool[i % POOL]).unwrap()[1])
                .sum::<f64>()
        })
    });
    g.finish();
}

fn end_to_end(c: &mut Criterion) {
    let extractor = VibrationFeatures::new(VibrationFeatureConfig::default()).unwrap();
    // Three overlapping "terrains": AR coefficients around 0.5, 0.6, 0.7
    // with per-segment jitter and gain scatter, 400 / 120 / 80 segments.
    let mut rng = SplitMix64::new(7);
    let counts = [400usize, 120, 80];
    let mut rows = Vec::new();
    let mut labels = Vec::new();
    for (class, &n) in counts.iter().enumerate() {
        for _ in 0..n {
            let a = 0.5 + 0.1 * class as f64 + 0.08 * rng.normal();
            let gain = (0.4 * rng.normal()).exp();
            let x: Vec<f64> = segment(&mut rng, a.clamp(0.0, 0.95))
                .iter()
                .map(|v| v * gain)
                .collect();
            rows.push(x);
            labels.push(class as i32);
        }
    }
    let feats: Vec<Vec<f64>> = extractor
        .features_from_segments(&rows)
        .into_iter()
        .map(|f| f.unwrap())
        .collect();
    let d = extractor.feature_count();
    let x = Array2::from_shape_fn((feats.len(), d), |(i, j)| feats[i][j]);
    let data = Dataset::new(x, labels).unwrap();
    let model = SvmParams::c_svc(Kernel::Rbf { gamma: 5e-5 })
        .c(100.0)
        .probability(true)
        .seed(1)
        .fit(&data)
        .unwrap();
    eprintln!(
        "end-to-end model: {} support vectors, {} features",
        model.n_support_vectors(),
        model.n_features()
    );
    let probe = rows[3].clone();
    let mut g = c.benchmark_group("vibration");
    g.bench_function("one_segment_end_to_end", |b| {
        b.iter(|| {
            let f = extractor.features_from_segment(&probe).unwrap();
            let x = Array2::from_shape_vec((1, d), f).unwrap();
            model.predict_probabilities(x.view()).unwrap()[[0, 0]]
        })
    });
    g.bench_function("one_segment_features_only", |b| {
        b.iter(|| extractor.features_from_segment(&probe).unwrap()[1])
    });
    g.finish();
}

criterion_group!(benches, features, end_to_end);
criterion_main!(benches);
