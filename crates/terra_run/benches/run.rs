//! The whole main job, `terralearn run`, on a short traverse: simulate
//! mars (1 m, seed 1), render its stereo frames ahead on a thread, feed the
//! learner, score and draw the map, write the run folder. The issue 14
//! budget is for the default 10 m run (260 frames: at most 60 s wall on an
//! idle 2-core machine without AVX-512); this entry times the same path on
//! about a tenth of it so `cargo bench` stays short. `terralearn run`
//! itself prints the full run's wall time and where it went.

use criterion::{Criterion, criterion_group, criterion_main};
use terra_run::{RunInput, RunOptions, run_to_folder};

fn bench_run(c: &mut Criterion) {
    let scenario = terra_sim::Scenario::builtin("mars")
        .expect("built-in mars scenario")
        .shortened(1.0);
    let input = RunInput::Simulation {
        scenario: Box::new(scenario),
        seed: 1,
    };
    let options = RunOptions::default();
    let mut group = c.benchmark_group("run");
    group.sample_size(10);
    group.bench_function("mars_1m", |b| {
        b.iter(|| {
            let dir = tempfile::tempdir().expect("temporary folder");
            std::hint::black_box(
                run_to_folder(&input, &options, dir.path()).expect("the run succeeds"),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench_run);
criterion_main!(benches);
