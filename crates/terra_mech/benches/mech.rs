//! Benchmarks of the forward model and the DP/W bound estimators.
//! Issue 7 target: BAS bounds (both, all starts) for one measurement in at
//! most 20 ms on the 2-core dev machine. Measured (2 cores, shared with other
//! builds, so noisy): central-difference gradients 163-170 ms single-thread
//! per measurement; analytic gradients (crate::tangent) 69-74 ms
//! single-thread, about 87 ms in this bench with 2 rayon threads on the
//! loaded machine. The target is not met: about 2200 SLSQP iterations over
//! 40 runs (12 projected random starts x min/max, plus elimination starts)
//! remain, with ~12 us of solver overhead per iteration besides ~5 us per
//! force evaluation. scipy 1.17.1 SLSQP on the same formulation
//! (benches/reference/bas_scipy.py: 12 projected starts, min and max,
//! numerical gradients) takes 13.5 s for the same measurement and finds the
//! same bounds (0.2306, 0.3828).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use terra_mech::{
    AbsoluteSinkageMeasurement, BekkerModel, BekkerParams, BoundsConfig,
    RelativeSinkageMeasurement, SlipMeasurement, TORTOISE_WHEEL, TruthWheelModel, bas_bounds,
    brs_bounds, cras_bounds, wheel_state,
};

fn soil() -> BekkerParams {
    BekkerParams {
        cohesion_pa: 3.0e3,
        ..BekkerParams::table_4_2_centre()
    }
}

fn forward(c: &mut Criterion) {
    let bekker = BekkerModel::new(soil());
    let truth = TruthWheelModel::soil(soil());
    c.bench_function("wheel_state/bekker", |b| {
        b.iter(|| wheel_state(&bekker, &TORTOISE_WHEEL, black_box(35.0), black_box(0.5)))
    });
    c.bench_function("wheel_state/truth_soil", |b| {
        b.iter(|| wheel_state(&truth, &TORTOISE_WHEEL, black_box(35.0), black_box(0.5)))
    });
}

fn bounds(c: &mut Criterion) {
    let model = BekkerModel::new(soil());
    let (s1, s2) = match (
        wheel_state(&model, &TORTOISE_WHEEL, 35.0, 0.2),
        wheel_state(&model, &TORTOISE_WHEEL, 35.0, 0.5),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        _ => panic!("benchmark soil must carry 35 N"),
    };
    let m = AbsoluteSinkageMeasurement {
        torque_nm: s2.torque_nm,
        load_n: 35.0,
        sinkage_m: s2.sinkage_m,
        slip: 0.5,
    };
    let rm = RelativeSinkageMeasurement {
        first: SlipMeasurement {
            slip: 0.2,
            torque_nm: s1.torque_nm,
            load_n: 35.0,
        },
        second: SlipMeasurement {
            slip: 0.5,
            torque_nm: s2.torque_nm,
            load_n: 35.0,
        },
        relative_sinkage_m: s2.sinkage_m - s1.sinkage_m,
    };
    let config = BoundsConfig::default();
    c.bench_function("cras_bounds", |b| {
        b.iter(|| cras_bounds(black_box(&m), &TORTOISE_WHEEL))
    });
    let mut group = c.benchmark_group("bounds");
    group.sample_size(10);
    group.bench_function("bas_both_bounds_all_starts", |b| {
        b.iter(|| bas_bounds(black_box(&m), &TORTOISE_WHEEL, &config))
    });
    group.bench_function("brs_both_bounds_all_starts", |b| {
        b.iter(|| brs_bounds(black_box(&rm), &TORTOISE_WHEEL, &config))
    });
    group.finish();
}

criterion_group!(benches, forward, bounds);
criterion_main!(benches);
