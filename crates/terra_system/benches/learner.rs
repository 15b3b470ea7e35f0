//! The learner's cost per 640x480 stereo frame (issue 8 budget: at most
//! 100 ms for the full step — features, novelty, classification, map
//! update — on this 2-core machine; the thesis needed about 20-90 s per
//! frame, 5.1.4.3 and 3.2.4), and the cost of one retrain (measured apart:
//! it happens at most once per frame and only after new labels).
//!
//! Frames come from a short simulated Mars traverse rendered in memory
//! (sensor part only). The learner is first fed the traverse's odometry,
//! ten frames (its world pixels) and labels; labels here are synthetic
//! (two traction classes alternating along the wheel track), because a
//! 2 m traverse has too few slip cycles to train on two classes, and the
//! timing, not the accuracy, is measured.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use terra_core::appearance::FULL_DIM;
use terra_core::{Timestamp, TractionClass};
use terra_learn::visual::{Mode, NoveltyParams, NoveltyScorer, VisualClassifierParams};
use terra_log::StereoFrame;
use terra_system::learner::{Learner, LearnerConfig};
use terra_system::proprio::{ProprioClass, ProprioLabel};

struct Setup {
    learner: Learner,
    frames: Vec<(Timestamp, StereoFrame)>,
    camera: terra_log::CameraInfo,
    /// Pose estimate at each frame.
    world_from_rover: Vec<terra_core::frames::Isometry>,
}

fn setup() -> Setup {
    let mut s = terra_sim::Scenario::builtin("mars").expect("built-in mars scenario");
    s.drive.distance_m = 2.0;
    s.cameras.enabled = true;
    s.cameras.stereo_width_px = 640;
    s.cameras.stereo_height_px = 480;
    s.cameras.belly_rate_hz = 0.0;
    let sim = terra_sim::simulate(&s, 5).expect("mars simulation");
    let cameras = sim.cameras.clone().expect("cameras on");
    let log = sim.log;
    let mut learner = Learner::new(LearnerConfig::traction(), &log.manifest).expect("learner");
    for p in log.odometry.as_deref().unwrap_or_default() {
        learner.on_odometry(*p);
    }
    // Frames 0..12 rendered (sensor part only); the first ten give world pixels.
    let frames: Vec<(Timestamp, StereoFrame)> = (0..12.min(cameras.stereo.len()))
        .map(|k| (cameras.stereo[k].0, cameras.render_stereo(k).frame))
        .collect();
    let odo = log.odometry.as_deref().unwrap_or_default();
    let world_from_rover = frames
        .iter()
        .map(|(t, _)| {
            let k = odo.partition_point(|s| s.t <= *t).saturating_sub(1);
            odo[k].pose.world_from_rover()
        })
        .collect();
    let camera = terra_system::frames::stereo_camera_info(&log.manifest)
        .expect("stereo camera")
        .clone();
    for (t, f) in &frames[..10] {
        learner.on_stereo_frame(*t, f);
    }
    // Synthetic labels every 2 s from 30 s on: patches the cameras saw early.
    let end = log.manifest.time_span.end.as_secs_f64();
    let mut t = 30.0;
    let mut k = 0;
    while t + 1.0 < end {
        let class = if (k / 10) % 2 == 0 {
            TractionClass::B
        } else {
            TractionClass::C
        };
        learner.on_label(&ProprioLabel {
            start: Timestamp::from_secs_f64(t),
            end: Timestamp::from_secs_f64(t + 1.0),
            class: ProprioClass::Traction(class),
            probability: None,
            dpw_bounds: None,
        });
        t += 2.0;
        k += 1;
    }
    learner.flush_labels(Timestamp::from_secs_f64(end));
    learner.retrain_now(Timestamp::from_secs_f64(end));
    eprintln!(
        "bench setup: {} training sets, classes {:?}, report {:?}",
        learner.training_buffer().len(),
        learner.training_buffer().classes(),
        learner.report()
    );
    Setup {
        learner,
        frames,
        camera,
        world_from_rover,
    }
}

fn bench(c: &mut Criterion) {
    let Setup {
        mut learner,
        frames,
        camera,
        world_from_rover,
    } = setup();
    let (t, frame) = &frames[10];
    let report = learner.on_stereo_frame(*t, frame);
    eprintln!("frame 10: {report:?}");
    let options = learner.config().frame;
    let vision = |k: usize| {
        terra_system::frames::stereo_frame_appearances(
            &frames[k].1,
            &camera,
            &world_from_rover[k],
            frames[k].0,
            &options,
        )
        .expect("frame appearances")
    };
    // The two classifier stages alone, trained as the learner trains them.
    let set = learner.training_buffer().training_set();
    let rows = ndarray::Array2::from_shape_fn((set.rows.len(), FULL_DIM), |(i, j)| set.rows[i][j]);
    let mut params = VisualClassifierParams::thesis();
    params.modes = params.modes.without(Mode::Geometry);
    let known = VisualClassifierParams::thesis()
        .fit(rows.view(), &set.labels)
        .or_else(|_| params.fit(rows.view(), &set.labels))
        .expect("known-class classifier");
    let mut world: Vec<[f64; FULL_DIM]> = Vec::new();
    for k in 0..10 {
        for a in vision(k).patches {
            if let Some(r) = a.feature_rows() {
                world.extend(r.step_by(97));
            }
        }
    }
    world.truncate(2000);
    let world = ndarray::Array2::from_shape_fn((world.len(), FULL_DIM), |(i, j)| world[i][j]);
    let novelty = NoveltyParams::thesis()
        .fit(rows.view(), world.view())
        .expect("novelty detector");
    // The detector's (standardised) training set in LIBSVM format, for
    // cross-checks: `svm-train -c 1 -g 1 -w-1 0.05 FILE`.
    if let Some(path) = std::env::var_os("LEARNER_BENCH_NOVELTY_DATA") {
        let (data, _) = NoveltyParams::thesis()
            .training_set(rows.view(), world.view())
            .expect("novelty training set");
        let labels: Vec<f64> = data.labels().iter().map(|&l| f64::from(l)).collect();
        let file = std::fs::File::create(&path).expect("novelty data file");
        terra_learn::svm::write_data(std::io::BufWriter::new(file), data.features(), &labels)
            .expect("writing the novelty data");
        eprintln!("novelty training set written to {}", path.to_string_lossy());
    }
    let patches = vision(10).patches;
    eprintln!(
        "frame 10: {} patches, {} pixels; novelty SVM {} support vectors",
        patches.len(),
        patches.iter().map(|p| p.pixel_count()).sum::<usize>(),
        novelty.svm().n_support_vectors()
    );

    // Wall time depends on what else runs on the machine; the CPU time the
    // process spends (all threads) is a second, load-independent figure.
    cpu_per_call("learner step", 20, || {
        black_box(learner.on_stereo_frame(*t, black_box(frame)));
    });
    cpu_per_call("stage vision", 20, || {
        black_box(vision(10));
    });
    cpu_per_call("stage known classes", 20, || {
        black_box(known.classify_patches(black_box(&patches)).ok());
    });
    cpu_per_call("stage novelty", 20, || {
        black_box(novelty.patch_novelties(black_box(&patches)).ok());
    });
    cpu_per_call("retrain", 5, || {
        black_box(learner.retrain_now(*t));
    });
    // The retrain's two parts alone (the learner trains them concurrently).
    cpu_per_call("retrain part: known classes", 5, || {
        black_box(
            VisualClassifierParams::thesis()
                .fit(rows.view(), &set.labels)
                .or_else(|_| params.fit(rows.view(), &set.labels))
                .ok(),
        );
    });
    cpu_per_call("retrain part: novelty", 5, || {
        black_box(NoveltyParams::thesis().fit(rows.view(), world.view()).ok());
    });

    let mut g = c.benchmark_group("learner");
    g.sample_size(20);
    g.bench_function("step_640x480", |b| {
        b.iter(|| black_box(learner.on_stereo_frame(*t, black_box(frame))))
    });
    g.bench_function("stage_vision_640x480", |b| b.iter(|| black_box(vision(10))));
    g.bench_function("stage_known_classes", |b| {
        b.iter(|| black_box(known.classify_patches(black_box(&patches))))
    });
    g.bench_function("stage_novelty", |b| {
        b.iter(|| black_box(novelty.patch_novelties(black_box(&patches))))
    });
    g.bench_function("retrain", |b| b.iter(|| black_box(learner.retrain_now(*t))));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

/// User + system CPU time of this process, s (Linux `/proc/self/stat`,
/// clock ticks of 10 ms); `None` elsewhere.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are
    // fields 14 and 15 of the whole line.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Print the CPU and wall time per call of `f` over `n` calls.
fn cpu_per_call(what: &str, n: u32, mut f: impl FnMut()) {
    let cpu0 = process_cpu_s();
    let wall0 = std::time::Instant::now();
    for _ in 0..n {
        f();
    }
    let wall_ms = 1e3 * wall0.elapsed().as_secs_f64() / f64::from(n);
    match (cpu0, process_cpu_s()) {
        (Some(a), Some(b)) => eprintln!(
            "{what}: {:.1} ms CPU (user+sys, all threads), {wall_ms:.1} ms wall per call over {n} calls",
            1e3 * (b - a) / f64::from(n)
        ),
        _ => eprintln!("{what}: {wall_ms:.1} ms wall per call over {n} calls"),
    }
}
