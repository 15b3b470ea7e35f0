//! Benchmark: simulate a 10 m beach traverse (about 375 s of rover time with
//! Incremental Slip, all streams including 44.1 kHz vibration).
//! Target (issue 2): at most 10 s wall on the 2-core dev machine.

use criterion::{Criterion, criterion_group, criterion_main};
use terra_sim::{Scenario, simulate};

fn beach_10m(c: &mut Criterion) {
    let mut scenario = Scenario::builtin("beach").expect("built-in beach scenario parses");
    scenario.drive.distance_m = 10.0;
    let mut group = c.benchmark_group("simulate");
    group.sample_size(10);
    group.bench_function("beach_10m", |b| {
        b.iter(|| simulate(&scenario, 1).expect("beach simulates"));
    });
    group.finish();
}

criterion_group!(benches, beach_10m);
criterion_main!(benches);
