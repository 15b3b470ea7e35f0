//! Rendering one full-size (640x480) stereo frame of the beach, with range.
//! Target: <= 0.5 s per frame in release on 2 cores.

use criterion::{Criterion, criterion_group, criterion_main};
use terra_sim::{Scenario, simulate};

fn bench_render(c: &mut Criterion) {
    let mut scenario = Scenario::builtin("beach").expect("built-in beach parses");
    scenario.drive.distance_m = 0.3;
    scenario.cameras.enabled = true;
    let sim = simulate(&scenario, 3).expect("beach simulates");
    let cameras = sim.cameras.expect("cameras enabled");
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    group.bench_function("stereo_640x480_with_range", |b| {
        b.iter(|| std::hint::black_box(cameras.render_stereo(0)))
    });
    group.bench_function("belly_320x240", |b| {
        b.iter(|| std::hint::black_box(cameras.render_belly(0)))
    });
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
