//! The remote-training path of 5.1.2.4.2 end to end on hand-made data:
//! patches seen by the stereo pair under the pose estimate, a wheel label
//! under a drifted estimate, recall, training buffer, map update; and
//! properties of the class/property fusion.

use proptest::prelude::*;
use terra_core::appearance::{FULL_DIM, PIXEL_DIM, PatchAppearance};
use terra_core::{TerrainPrediction, Timestamp, TractionClass, grid::PatchIndex};
use terra_map::{
    AppearanceMemory, ClassLegend, FrameObservation, MemoryConfig, PatchTopography, TerrainMap,
    TrainingBuffer, TrainingBufferConfig, conservative_dpw,
};

type TestResult = Result<(), terra_map::MapError>;

/// The appearance of true patch `true_forward` seen from `range_m`: pixel
/// features encode the true patch so a test can tell which one was recalled.
fn view(estimated_forward: i32, true_forward: i32, t_s: f64, range_m: f64) -> PatchAppearance {
    PatchAppearance {
        patch: PatchIndex {
            forward: estimated_forward,
            right: 0,
        },
        time: Timestamp::from_secs_f64(t_s),
        pixels: vec![[true_forward as f32; PIXEL_DIM]; 600],
        geometry: Some([0.05, 1e-4, 2e-4, 0.02]),
        mean_range_m: range_m,
    }
}

#[test]
fn labels_recall_stored_views_and_fill_the_buffer() -> TestResult {
    // One view per patch (the range-bin memory is tested in memory.rs).
    let mut memory = AppearanceMemory::new(MemoryConfig::single_view())?;
    // Frames at 0, 1.5, 3 s see true patches 10..20 as the rover
    // approaches; the pose estimate is right at these times.
    for (k, t) in [0.0, 1.5, 3.0].into_iter().enumerate() {
        let views = (10..20).map(|f| view(f, f, t, 6.0 - k as f64));
        let report = memory.store_frame(views);
        assert!(report.rejected.is_empty());
    }
    assert_eq!(memory.len(), 10);
    assert!(memory.pixel_count() <= 10 * 400);
    // Every kept view is the nearest one (3 s, 4 m).
    assert!(memory.iter().all(|v| v.mean_range_m == 4.0));

    // The wheel reaches true patch 12; odometry has drifted one patch
    // (20 cm) ahead, so the label's patch is 13 and recall returns patch
    // 13's appearance: the thesis's registration error, seen without truth.
    let label_patch = PatchIndex {
        forward: 13,
        right: 0,
    };
    let recalled = memory.recall(label_patch).map(|v| v.pixels[0][0]);
    assert_eq!(recalled, Some(13.0));

    let mut buffer = TrainingBuffer::new(TrainingBufferConfig {
        seed: 3,
        ..TrainingBufferConfig::default()
    })?;
    let mut added = Vec::new();
    for f in 10..20 {
        let p = PatchIndex {
            forward: f,
            right: 0,
        };
        if let Some(v) = memory.recall(p) {
            added.push(buffer.add_appearance(TractionClass::B, v)?.added);
        }
    }
    // 400 pixels kept per patch: first patch 400, then 400/2, 400/3, ...
    assert_eq!(&added[..4], &[400, 200, 133, 100]);
    let set = buffer.training_set();
    assert_eq!(set.rows.len(), 400);
    assert!(
        set.rows
            .iter()
            .all(|r: &[f64; FULL_DIM]| r.iter().all(|v| v.is_finite()))
    );
    assert_eq!(buffer.known_rows().len(), 400);

    // The map from the same frame: observations built from appearances.
    let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
    let obs: Vec<_> = memory
        .iter()
        .map(|v| {
            let topo = PatchTopography::from_heights(v.patch, &[0.0, 0.02])?;
            Ok(FrameObservation::from_appearance(
                v,
                Some(topo),
                Some(TerrainPrediction::new(vec![
                    0.1, 0.8, 0.05, 0.0, 0.0, 0.05,
                ])?),
            ))
        })
        .collect::<Result<_, terra_map::MapError>>()?;
    let report = map.update_from_frame(Timestamp::from_secs_f64(3.0), &obs);
    assert_eq!((report.applied, report.new_cells), (10, 10));
    let layers = map.layers()?;
    assert_eq!(layers.shape, [10, 1]);
    assert!(layers.dpw.iter().all(|&v| v == 0.25));
    Ok(())
}

fn probabilities() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(0.0f64..1.0).prop_filter_map("non-zero mass", |w| {
        let s: f64 = w.iter().sum();
        (s > 1e-6).then(|| w.map(|v| v / s))
    })
}

proptest! {
    /// The estimate is honest: the probability of a true lower bound at
    /// least the estimate (classes whose range lies at or above it) is at
    /// least the confidence; and no higher class lower end would satisfy it.
    #[test]
    fn conservative_value_has_the_confidence(p in probabilities(), conf in 0.05f64..1.0) {
        let c = conservative_dpw(&p, conf).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mass_at_or_above = |lower: f64| -> f64 {
            TractionClass::ALL
                .iter()
                .filter(|k| k.dpw_lower_bound_range().0 >= lower)
                .map(|k| p[k.index()])
                .sum()
        };
        if let Some(v) = c.dpw() {
            prop_assert!(mass_at_or_above(v) + 1e-9 >= conf);
        }
        for k in TractionClass::ALL {
            let lower = k.dpw_lower_bound_range().0;
            if lower.is_finite() && c.dpw().is_none_or(|v| lower > v) {
                prop_assert!(mass_at_or_above(lower) < conf + 1e-9);
            }
        }
    }

    /// Moving probability from a class to Unknown never raises the estimate.
    #[test]
    fn unknown_mass_never_helps(p in probabilities(), from in 0usize..5, share in 0.0f64..1.0) {
        let mut q = p;
        let moved = q[from] * share;
        q[from] -= moved;
        q[5] += moved;
        let a = conservative_dpw(&p, 0.8).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let b = conservative_dpw(&q, 0.8).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let v = |x: Option<f64>| x.unwrap_or(f64::NEG_INFINITY);
        prop_assert!(v(b.dpw()) <= v(a.dpw()));
    }
}
