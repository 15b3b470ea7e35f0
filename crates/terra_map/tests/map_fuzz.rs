//! No input makes the map, the memory or the buffer panic: arbitrary
//! numbers (NaN, infinities, negative counts of nothing) and extreme patch
//! indices are either applied, rejected with a reason, or refused.

use proptest::prelude::*;
use terra_core::appearance::{PIXEL_DIM, PatchAppearance};
use terra_core::{TerrainPrediction, Timestamp, grid::PatchIndex};
use terra_map::{
    AppearanceMemory, ClassLegend, DpwBounds, FrameObservation, MemoryConfig, PatchTopography,
    ProprioCell, TerrainMap, TrainingBuffer, TrainingBufferConfig,
};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        -10.0f64..10.0,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(1.0),
    ]
}

fn any_index() -> impl Strategy<Value = i32> {
    prop_oneof![-20i32..20, Just(i32::MIN), Just(i32::MAX)]
}

fn observation() -> impl Strategy<Value = FrameObservation> {
    (
        any_index(),
        any_index(),
        prop::option::of((any_f64(), any_f64(), any_f64(), 0usize..5)),
        prop::option::of(prop::array::uniform4(any_f64())),
        prop::option::of(prop::collection::vec(any_f64(), 0..8)),
    )
        .prop_map(|(f, r, topo, geometry, probabilities)| FrameObservation {
            patch: PatchIndex {
                forward: f,
                right: r,
            },
            topography: topo.map(|(mean, lo, hi, n)| PatchTopography {
                mean_height_m: mean,
                min_height_m: lo,
                max_height_m: hi,
                point_count: n,
            }),
            geometry,
            // Invalid vectors cannot become a prediction (terra_core tests
            // the rules): the values are normalized, so predictions of every
            // length (most not fitting the legend) reach the map.
            probabilities: probabilities.and_then(|p| {
                let sum: f64 = p.iter().map(|v| v.abs()).sum();
                TerrainPrediction::new(p.iter().map(|v| v.abs() / sum).collect()).ok()
            }),
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn map_never_panics(
        frames in prop::collection::vec(prop::collection::vec(observation(), 0..12), 1..4),
        proprio in prop::collection::vec((any_index(), any_index(), 0u8..8, any_f64(), any_f64()), 0..4),
    ) {
        let mut map = TerrainMap::new(ClassLegend::traction(0.8).map_err(|e| TestCaseError::fail(e.to_string()))?);
        for (k, obs) in frames.iter().enumerate() {
            let report = map.update_from_frame(Timestamp(k as i64), obs);
            prop_assert_eq!(report.applied + report.rejected.len(), obs.len());
        }
        for (f, r, code, lo, hi) in proprio {
            let cell = ProprioCell {
                class_code: code,
                dpw_bounds: Some(DpwBounds { lower: lo, upper: hi }),
                time: Timestamp(9),
            };
            let _ = map.set_proprio(PatchIndex { forward: f, right: r }, cell);
        }
        match map.layers() {
            Ok(l) => prop_assert_eq!(l.class_code.len(), l.shape[0] * l.shape[1]),
            Err(e) => prop_assert!(e.to_string().contains("cells")),
        }
        for (_, cell) in map.cells() {
            if let Some(v) = cell.dpw() {
                prop_assert!(!v.is_nan());
            }
        }
    }

    #[test]
    fn memory_and_buffer_never_panic(
        values in prop::collection::vec(any_f64(), 1..6),
        range_m in any_f64(),
        n in 0usize..30,
    ) {
        let mut memory = AppearanceMemory::new(MemoryConfig::default())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let px: Vec<[f32; PIXEL_DIM]> = (0..n)
            .map(|i| [values[i % values.len()] as f32; PIXEL_DIM])
            .collect();
        let view = PatchAppearance {
            patch: PatchIndex { forward: 1, right: 2 },
            time: Timestamp(0),
            pixels: px,
            geometry: Some([values[0]; 4]),
            mean_range_m: range_m,
        };
        let stored = memory.store(view.clone());
        let mut buffer: TrainingBuffer<u8> = TrainingBuffer::new(TrainingBufferConfig::default())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let added = buffer.add_appearance(0, &view);
        // Whatever the memory accepted, the buffer accepts too.
        if stored.is_ok() && view.is_valid() {
            prop_assert!(added.is_ok());
        }
        prop_assert!(buffer.class_count(0) <= 400);
    }
}
