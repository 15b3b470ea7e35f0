//! Per-frame cost of the map side of the learner step (issue 8 budget: the
//! whole learner step at most 100 ms per stereo frame): map update with one
//! frame's patches, dense layers for output, remote-memory store, training
//! buffer addition, class/property fusion.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use terra_core::appearance::{PIXEL_DIM, PatchAppearance};
use terra_core::{TerrainPrediction, Timestamp, TractionClass, grid::PatchIndex};
use terra_map::{
    AppearanceMemory, ClassLegend, FrameObservation, MemoryConfig, PatchTopography, TerrainMap,
    TrainingBuffer, TrainingBufferConfig, conservative_dpw,
};

/// Patches one 640x480 frame sees out to 8 m (about 32 m² of ground).
const PATCHES_PER_FRAME: i32 = 800;
/// Pixels of a mid-range patch.
const PIXELS_PER_PATCH: usize = 600;

fn patch(k: i32, offset: i32) -> PatchIndex {
    PatchIndex {
        forward: offset + k / 25,
        right: k % 25 - 12,
    }
}

fn frame_observations(offset: i32) -> Vec<FrameObservation> {
    (0..PATCHES_PER_FRAME)
        .map(|k| {
            let p = patch(k, offset);
            let h = 0.01 * f64::from(k % 7);
            FrameObservation {
                patch: p,
                topography: Some(PatchTopography {
                    mean_height_m: h,
                    min_height_m: h - 0.01,
                    max_height_m: h + 0.01,
                    point_count: 300,
                }),
                geometry: Some([0.05, 1e-4, 1e-4, 0.02]),
                // Invariant: a probability vector.
                probabilities: TerrainPrediction::new(vec![0.1, 0.6, 0.1, 0.05, 0.05, 0.1]).ok(),
            }
        })
        .collect()
}

fn views(offset: i32) -> Vec<PatchAppearance> {
    (0..PATCHES_PER_FRAME)
        .map(|k| PatchAppearance {
            patch: patch(k, offset),
            time: Timestamp(i64::from(offset)),
            pixels: vec![[0.25; PIXEL_DIM]; PIXELS_PER_PATCH],
            geometry: Some([0.05, 1e-4, 1e-4, 0.02]),
            mean_range_m: 8.0 - f64::from(offset) * 0.01,
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    // A map after a 10 m traverse: frames every 0.3 m, 800 patches each.
    let mut map = TerrainMap::new(ClassLegend::traction(0.8).expect("valid confidence"));
    for f in 0..33 {
        map.update_from_frame(Timestamp(i64::from(f)), &frame_observations(f * 3));
    }
    let obs = frame_observations(100);
    c.bench_function("map update_from_frame (800 patches)", |b| {
        b.iter(|| black_box(map.update_from_frame(Timestamp(1000), black_box(&obs))))
    });
    c.bench_function(&format!("map layers ({} cells)", map.len()), |b| {
        b.iter(|| black_box(map.layers()))
    });

    let mut memory = AppearanceMemory::new(MemoryConfig::default()).expect("valid config");
    memory.store_frame(views(0));
    c.bench_function("memory store_frame (800 patches x 600 px, nearer)", |b| {
        b.iter_batched(
            || (memory.clone(), views(1)),
            |(mut m, v)| {
                let report = m.store_frame(v);
                (m, report) // dropped outside the timing
            },
            BatchSize::LargeInput,
        )
    });

    let mut buffer = TrainingBuffer::new(TrainingBufferConfig::default()).expect("valid config");
    let view = &views(0)[0];
    for _ in 0..50 {
        buffer
            .add_appearance(TractionClass::B, view)
            .expect("finite rows");
    }
    c.bench_function("buffer add_appearance (full class, 600 rows)", |b| {
        b.iter_batched(
            || buffer.clone(),
            |mut bf| black_box(bf.add_appearance(TractionClass::B, view)),
            BatchSize::SmallInput,
        )
    });

    let p = [0.50, 0.25, 0.06, 0.10, 0.04, 0.05];
    c.bench_function("conservative_dpw", |b| {
        b.iter(|| black_box(conservative_dpw(black_box(&p), 0.8)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
