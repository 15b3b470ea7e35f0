//! Per-frame cost of the visual classifier and the novelty detectors
//! (issue 6; results in BENCHMARKS.md).
//!
//! A synthetic frame of 400 patches x 300 pixels (120 000 pixels, about a
//! 640x480 frame's valid range) of 5 overlapping terrain classes; the
//! classifier trained on 3 modes x 5 classes x 400 rows, the detectors on
//! 400 known + 2000 world rows (the novel sixth terrain is in the world).
//!
//! Baselines: the classifier through the LIBSVM-faithful engine
//! (`SvmModel::predict_probabilities`, iterative coupling, every pixel) and
//! the two-class detector voting with every pixel (`vote_pixels` = all).
#![allow(missing_docs, clippy::unwrap_used)]

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_core::Timestamp;
use terra_core::appearance::{FULL_DIM, GEOMETRY_DIM, PIXEL_DIM, PatchAppearance};
use terra_core::grid::PatchIndex;
use terra_learn::metrics::RocCurve;
use terra_learn::visual::{
    MixtureBaselineParams, Mode, NoveltyParams, NoveltyScorer, OneClassParams,
    VisualClassifierParams,
};

const CLASSES: usize = 5;
const PATCHES: usize = 400;
const PIXELS_PER_PATCH: usize = 300;
const GEOMETRY_SCALE: [f64; GEOMETRY_DIM] = [0.2, 1e-4, 1e-3, 0.05];

struct Terrain {
    pixel_mean: [f64; PIXEL_DIM],
    geometry_mean: [f64; GEOMETRY_DIM],
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn patch(t: &Terrain, pixels: usize, id: usize, rng: &mut ChaCha8Rng) -> PatchAppearance {
    PatchAppearance {
        patch: PatchIndex {
            forward: (id / 40) as i32,
            right: (id % 40) as i32,
        },
        time: Timestamp::from_secs_f64(3.0),
        pixels: (0..pixels)
            .map(|_| std::array::from_fn(|j| (t.pixel_mean[j] + 0.25 * normal(rng)) as f32))
            .collect(),
        geometry: Some(std::array::from_fn(|j| {
            t.geometry_mean[j] + 0.3 * GEOMETRY_SCALE[j] * normal(rng)
        })),
        mean_range_m: 4.0,
    }
}

fn rows(patches: &[PatchAppearance]) -> Array2<f64> {
    let r: Vec<[f64; FULL_DIM]> = patches
        .iter()
        .flat_map(|p| p.feature_rows().unwrap())
        .collect();
    Array2::from_shape_fn((r.len(), FULL_DIM), |(i, j)| r[i][j])
}

struct Setup {
    train_rows: Array2<f64>,
    train_labels: Vec<i32>,
    known: Array2<f64>,
    world: Array2<f64>,
    frame: Vec<PatchAppearance>,
}

fn setup() -> Setup {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let terrains: Vec<Terrain> = (0..=CLASSES)
        .map(|_| Terrain {
            pixel_mean: std::array::from_fn(|_| rng.random_range(0.0..1.0)),
            geometry_mean: std::array::from_fn(|j| GEOMETRY_SCALE[j] * rng.random_range(0.0..1.0)),
        })
        .collect();
    // Training: 40 patches x 20 pixels per class (800 pixel rows, 40
    // distinct geometry vectors per class).
    let mut train = Vec::new();
    let mut labels = Vec::new();
    for (c, t) in terrains.iter().take(CLASSES).enumerate() {
        for i in 0..40 {
            let p = patch(t, 20, c * 100 + i, &mut rng);
            labels.extend(std::iter::repeat_n(c as i32, p.pixels.len()));
            train.push(p);
        }
    }
    let train_rows = rows(&train);
    // World: all six terrains.
    let world_patches: Vec<_> = (0..120)
        .map(|i| patch(&terrains[i % (CLASSES + 1)], 20, 5000 + i, &mut rng))
        .collect();
    let frame: Vec<_> = (0..PATCHES)
        .map(|i| patch(&terrains[i % (CLASSES + 1)], PIXELS_PER_PATCH, i, &mut rng))
        .collect();
    Setup {
        known: train_rows.clone(),
        train_rows,
        train_labels: labels,
        world: rows(&world_patches),
        frame,
    }
}

fn bench(c: &mut Criterion) {
    libsvm_rs::set_quiet(true);
    let s = setup();
    let cp = VisualClassifierParams::thesis();
    let classifier = cp.fit(s.train_rows.view(), &s.train_labels).unwrap();
    let np = NoveltyParams::thesis();
    let detector = np.fit(s.known.view(), s.world.view()).unwrap();
    let op = OneClassParams::thesis();
    let one_class = op.fit(s.known.view()).unwrap();
    let mp = MixtureBaselineParams::thesis();
    let mixture = mp.fit(s.known.view()).unwrap();
    let vote16 = NoveltyParams {
        vote_pixels: 16,
        ..np.clone()
    }
    .fit(s.known.view(), s.world.view())
    .unwrap();
    let full_vote = NoveltyParams {
        vote_pixels: usize::MAX,
        ..np.clone()
    }
    .fit(s.known.view(), s.world.view())
    .unwrap();
    eprintln!(
        "support vectors: color {}, texture {}, geometry {}, novelty {}, one-class {}; mixture components {:?}",
        classifier.svm(Mode::Color).unwrap().n_support_vectors(),
        classifier.svm(Mode::Texture).unwrap().n_support_vectors(),
        classifier.svm(Mode::Geometry).unwrap().n_support_vectors(),
        detector.svm().n_support_vectors(),
        one_class.svm().n_support_vectors(),
        Mode::ALL.map(|m| mixture.components(m)),
    );

    // Accuracy of the vote subsample on this frame: the sixth terrain
    // (patch i % 6 == 5) is novel.
    let truth: Vec<bool> = (0..PATCHES).map(|i| i % (CLASSES + 1) == CLASSES).collect();
    for (name, scorer) in [
        ("two-class vote 32", &detector as &dyn NoveltyScorer),
        ("two-class vote 16", &vote16),
        ("two-class every pixel", &full_vote),
        ("one-class vote 32", &one_class),
        ("mixture 32 pixels", &mixture),
    ] {
        let scores: Vec<f64> = scorer
            .patch_novelties(&s.frame)
            .unwrap()
            .iter()
            .map(|n| n.unwrap().score)
            .collect();
        let roc = RocCurve::from_scores(&scores, &truth).unwrap();
        let best = roc.best_operating_point();
        eprintln!(
            "accuracy {name}: P(A) {:.4}, best point {:.1} % true novel, {:.1} % false novel",
            roc.auc(),
            100.0 * best.true_positive_rate,
            100.0 * best.false_positive_rate
        );
    }
    if std::env::var_os("VISUAL_BENCH_CPU").is_some() {
        cpu_time_per_call("classify_patches", || {
            classifier.classify_patches(&s.frame).unwrap();
        });
        cpu_time_per_call("novelty_two_class_vote32", || {
            detector.patch_novelties(&s.frame).unwrap();
        });
        cpu_time_per_call("novelty_two_class_vote16", || {
            vote16.patch_novelties(&s.frame).unwrap();
        });
        cpu_time_per_call("novelty_one_class_vote32", || {
            one_class.patch_novelties(&s.frame).unwrap();
        });
        cpu_time_per_call("novelty_mixture_vote32", || {
            mixture.patch_novelties(&s.frame).unwrap();
        });
        cpu_time_per_call("novelty_two_class_every_pixel", || {
            full_vote.patch_novelties(&s.frame).unwrap();
        });
        cpu_time_per_call("train_one_class", || {
            op.fit(s.known.view()).unwrap();
        });
        cpu_time_per_call("train_mixture", || {
            mp.fit(s.known.view()).unwrap();
        });
        cpu_time_per_call("train_classifier", || {
            cp.fit(s.train_rows.view(), &s.train_labels).unwrap();
        });
        cpu_time_per_call("train_novelty", || {
            np.fit(s.known.view(), s.world.view()).unwrap();
        });
        return;
    }
    let mut g = c.benchmark_group("visual_frame_400x300");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("classify_patches", |b| {
        b.iter(|| classifier.classify_patches(&s.frame).unwrap())
    });
    g.bench_function("novelty_two_class_vote32", |b| {
        b.iter(|| detector.patch_novelties(&s.frame).unwrap())
    });
    g.bench_function("novelty_two_class_vote16", |b| {
        b.iter(|| vote16.patch_novelties(&s.frame).unwrap())
    });
    g.bench_function("classify_plus_novelty", |b| {
        b.iter(|| {
            (
                classifier.classify_patches(&s.frame).unwrap(),
                detector.patch_novelties(&s.frame).unwrap(),
            )
        })
    });
    g.bench_function("novelty_one_class_vote32", |b| {
        b.iter(|| one_class.patch_novelties(&s.frame).unwrap())
    });
    g.bench_function("novelty_mixture_vote32", |b| {
        b.iter(|| mixture.patch_novelties(&s.frame).unwrap())
    });
    // Baseline: LIBSVM-faithful probabilities of every pixel, color + texture.
    let color: Array2<f64> = pixel_matrix(&s.frame, Mode::Color);
    let texture: Array2<f64> = pixel_matrix(&s.frame, Mode::Texture);
    g.bench_function("baseline_engine_probabilities_color_texture", |b| {
        b.iter(|| {
            for (mode, x) in [(Mode::Color, &color), (Mode::Texture, &texture)] {
                let scaled = classifier.scaling(mode).unwrap().apply(x.view());
                classifier
                    .svm(mode)
                    .unwrap()
                    .predict_probabilities(scaled.view())
                    .unwrap();
            }
        })
    });
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("baseline_novelty_two_class_every_pixel", |b| {
        b.iter(|| full_vote.patch_novelties(&s.frame).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("visual_train");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("classifier_3_modes_5x400", |b| {
        b.iter(|| cp.fit(s.train_rows.view(), &s.train_labels).unwrap())
    });
    g.bench_function("novelty_400_2000", |b| {
        b.iter(|| np.fit(s.known.view(), s.world.view()).unwrap())
    });
    g.bench_function("one_class_400", |b| {
        b.iter(|| op.fit(s.known.view()).unwrap())
    });
    g.bench_function("mixture_3_modes_cv", |b| {
        b.iter(|| mp.fit(s.known.view()).unwrap())
    });
    g.finish();
}

/// Process CPU time (user + system, all threads) in seconds, from
/// /proc/self/stat (10 ms ticks); `None` off Linux.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// CPU time per call of `f` over at least 2 s of CPU: on this shared
/// machine wall-clock times depend on the other jobs, CPU time much less.
fn cpu_time_per_call(name: &str, mut f: impl FnMut()) {
    let (Some(start), wall) = (cpu_seconds(), std::time::Instant::now()) else {
        return;
    };
    let mut n = 0;
    loop {
        f();
        n += 1;
        let Some(now) = cpu_seconds() else { return };
        if now - start >= 2.0 {
            eprintln!(
                "cpu-time {name}: {:.1} ms CPU per call ({n} calls, {:.1} ms wall per call)",
                1e3 * (now - start) / n as f64,
                1e3 * wall.elapsed().as_secs_f64() / n as f64
            );
            return;
        }
    }
}

fn pixel_matrix(frame: &[PatchAppearance], mode: Mode) -> Array2<f64> {
    let cols = mode.columns();
    let n: usize = frame.iter().map(|p| p.pixels.len()).sum();
    let mut x = Array2::zeros((n, cols.len()));
    let mut i = 0;
    for p in frame {
        for px in &p.pixels {
            for (j, c) in cols.clone().enumerate() {
                x[[i, j]] = f64::from(px[c]);
            }
            i += 1;
        }
    }
    x
}

criterion_group!(benches, bench);
criterion_main!(benches);
