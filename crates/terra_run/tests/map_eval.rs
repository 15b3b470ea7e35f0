//! Map evaluation on a hand-made map against hand-made truth: every count
//! worked out by hand; pose-corrected alignment undoes a known drift; bad
//! inputs are errors.

use std::collections::BTreeSet;

use terra_core::frames::Pose;
use terra_core::{TerrainClass, TerrainPrediction, Timestamp, TractionClass, grid::PatchIndex};
use terra_log::PoseSample;
use terra_map::{ClassLegend, DpwBounds, FrameObservation, ProprioCell, TerrainMap};
use terra_run::map_eval::{
    Alignment, FirstTouches, MapEvalConfig, MapScoreSeries, TruthCell, TruthIndex,
    driven_classes_until, evaluate_map, novel_classes_at, plot_series,
};
use terra_truth::{GroundTruth, WheelStateSample};
use terra_truth::{PatchTruth, SoilParameters};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn patch(f: i32, r: i32) -> PatchIndex {
    PatchIndex {
        forward: f,
        right: r,
    }
}

/// True world: forward 0..10, right 0..2. Sand B (0.3) for f < 5, rock A
/// (0.6) for f = 5, 6, rock C (0.2) at f = 7, drift E (-0.05) for f >= 8.
fn truth_cell(f: i32) -> TruthCell {
    match f {
        0..=4 => TruthCell {
            class: Some(TerrainClass::Sand),
            dpw: 0.3,
        },
        5 | 6 => TruthCell {
            class: Some(TerrainClass::Rock),
            dpw: 0.6,
        },
        7 => TruthCell {
            class: Some(TerrainClass::Rock),
            dpw: 0.2,
        },
        _ => TruthCell {
            class: Some(TerrainClass::Drift),
            dpw: -0.05,
        },
    }
}

fn truth_index() -> TruthIndex {
    TruthIndex::from_cells(
        0.67,
        (0..10).flat_map(|f| (0..2).map(move |r| (patch(f, r), truth_cell(f)))),
    )
}

/// The map, with every index shifted `shift` patches forward (drift).
fn hand_map(shift: i32) -> Result<TerrainMap, Box<dyn std::error::Error>> {
    let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
    let mut obs = Vec::new();
    for f in 0..10 {
        for r in 0..2 {
            let probs = match f {
                0..=4 => vec![0.0, 0.9, 0.0, 0.0, 0.0, 0.1],   // B, 0.25
                5..=7 => vec![0.85, 0.0, 0.0, 0.0, 0.0, 0.15], // A, 0.5
                8 => vec![0.1, 0.0, 0.0, 0.0, 0.0, 0.9],       // U
                _ => vec![0.9, 0.0, 0.0, 0.0, 0.05, 0.05],     // A, 0.5 (wrong: drift is E)
            };
            obs.push(FrameObservation {
                patch: patch(f + shift, r),
                topography: None,
                geometry: None,
                probabilities: Some(TerrainPrediction::new(probs)?),
            });
        }
    }
    // One cell outside the true world.
    obs.push(FrameObservation {
        patch: patch(40 + shift, 0),
        topography: None,
        geometry: None,
        probabilities: Some(TerrainPrediction::new(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0])?),
    });
    let report = map.update_from_frame(Timestamp::from_secs_f64(10.0), &obs);
    assert!(report.rejected.is_empty());
    map.set_proprio(
        patch(shift, 0),
        ProprioCell::traction(
            TractionClass::B,
            Some(DpwBounds {
                lower: 0.26,
                upper: 0.4,
            }),
            Timestamp::from_secs_f64(10.0),
        ),
    )?;
    map.set_proprio(
        patch(5 + shift, 0),
        ProprioCell::traction(
            TractionClass::A,
            Some(DpwBounds {
                lower: 0.65,
                upper: 0.8,
            }),
            Timestamp::from_secs_f64(10.0),
        ),
    )?;
    Ok(map)
}

fn novel() -> MapEvalConfig {
    MapEvalConfig {
        novel_classes: BTreeSet::from([TerrainClass::Drift]),
        ..MapEvalConfig::default()
    }
}

#[test]
fn hand_made_map_scores_as_worked_out() -> TestResult {
    let s = evaluate_map(&hand_map(0)?, &truth_index(), Alignment::AsMapped, &novel())?;
    assert_eq!((s.cells_predicted, s.cells_without_truth), (21, 1));
    let q = &s.quality;
    let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-12);
    // The learned map: 20 seen cells with truth; claims on f 0..7 and f 9
    // (18), Unknown at f 8.
    let o = &q.ours;
    assert_eq!((o.cells, o.claimed), (20, 18));
    assert_eq!(o.informativeness, Some(18.0 / 20.0));
    // Touched terrain classes (sand, rock: f 0..7) are all claimed.
    assert_eq!((o.touched_class_cells, o.touched_class_claimed), (16, 16));
    // Safety: truth below the claim at f 7 (0.2 < 0.5) and f 9 (-0.05 < 0.5).
    assert_eq!(o.claimed_true_below, 4);
    assert_eq!(o.share_true_below, Some(4.0 / 18.0));
    // Sharpness: (10 x 0.05 + 4 x 0.1 - 2 x 0.3 - 2 x 0.55) / 18.
    assert!(close(o.sharpness_dpw, -0.8 / 18.0), "{:?}", o.sharpness_dpw);
    // Most probable class right on f 0..6 (14 of the 18 not Unknown).
    assert_eq!((o.classed_cells, o.most_probable_correct), (18, 14));
    assert_eq!((o.novel_cells, o.novel_unknown), (4, 2));
    assert_eq!(o.share_novel_unknown, Some(0.5));
    // Always E: safe, says nothing, right where the truth is E.
    let e = &q.always_e;
    assert_eq!((e.cells, e.claimed, e.touched_class_claimed), (20, 0, 0));
    assert_eq!((e.share_true_below, e.sharpness_dpw), (None, None));
    assert_eq!(e.informativeness_touched_classes, Some(0.0));
    assert_eq!(e.most_probable_accuracy, Some(4.0 / 20.0));
    assert_eq!(e.share_novel_unknown, Some(0.0));
    // Proprioception only: the two touched cells, their measured lower bounds.
    let w = &q.proprio_only;
    assert_eq!((w.claimed, w.claimed_true_below), (2, 1));
    assert_eq!(w.informativeness_touched_classes, Some(2.0 / 16.0));
    assert!(
        close(w.sharpness_dpw, (0.04 - 0.05) / 2.0),
        "{:?}",
        w.sharpness_dpw
    );
    assert_eq!(w.most_probable_accuracy, Some(1.0));
    assert_eq!(w.share_novel_unknown, Some(1.0));
    // The oracle: sand 0.3, rock 0.2 (its worst patch), drift E (no claim).
    let or = &q.oracle;
    assert_eq!((or.claimed, or.claimed_true_below), (16, 0));
    assert_eq!(or.share_true_below, Some(0.0));
    assert!(
        close(or.sharpness_dpw, 1.6 / 16.0),
        "{:?}",
        or.sharpness_dpw
    );
    assert_eq!(or.most_probable_accuracy, Some(16.0 / 20.0));
    assert_eq!(or.share_novel_unknown, Some(0.0));
    // Per value: 0.5 on 8 cells (f 5..7, 9), 4 below; 0.25 on 10 cells, none below.
    let bins: Vec<_> = q
        .ours_by_value
        .iter()
        .map(|b| (b.dpw, b.cells, b.true_below))
        .collect();
    assert_eq!(
        bins,
        vec![(0.5, 8, 4), (0.25, 10, 0), (0.1, 0, 0), (0.0, 0, 0)]
    );
    assert_eq!(q.ours_by_value[0].class, "A");
    // Novelty: drift at f 8, 9 = 4 cells, 2 labelled U; none of the 16 others.
    assert_eq!(
        (s.novelty.novel_cells, s.novelty.novel_labelled_unknown),
        (4, 2)
    );
    assert_eq!(s.novelty.share_novel_unknown, Some(0.5));
    assert_eq!(s.novelty.share_known_unknown, Some(0.0));
    // Touched: both classes right; the rock's measured lower bound 0.65 > truth 0.6.
    assert_eq!((s.touched.cells, s.touched.class_correct), (2, 2));
    assert_eq!(s.touched.class_not_optimistic, 2);
    assert_eq!(
        (s.touched.true_below_lower, s.touched.true_above_upper),
        (1, 0)
    );

    // Only cells classified since a later time: none.
    let later = MapEvalConfig {
        predicted_since: Some(Timestamp::from_secs_f64(11.0)),
        ..novel()
    };
    let s = evaluate_map(&hand_map(0)?, &truth_index(), Alignment::AsMapped, &later)?;
    assert_eq!(s.cells_predicted, 0);
    assert_eq!(s.quality.ours.share_true_below, None);
    assert_eq!(s.quality.ours.informativeness, None);
    Ok(())
}

#[test]
fn pose_corrected_alignment_undoes_known_drift() -> TestResult {
    // The estimate is 1 m (5 patches) ahead of the truth at the frame time.
    let t = Timestamp::from_secs_f64(10.0);
    let estimated = vec![PoseSample {
        t,
        pose: Pose::from_xyz_rpy([3.0, 0.0, 0.0], [0.0; 3]),
    }];
    let true_poses = vec![PoseSample {
        t,
        pose: Pose::from_xyz_rpy([2.0, 0.0, 0.0], [0.0; 3]),
    }];
    let drifted = hand_map(5)?;
    let reference = evaluate_map(&hand_map(0)?, &truth_index(), Alignment::AsMapped, &novel())?;
    let as_mapped = evaluate_map(&drifted, &truth_index(), Alignment::AsMapped, &novel())?;
    assert_ne!(as_mapped.quality, reference.quality);
    let corrected = evaluate_map(
        &drifted,
        &truth_index(),
        Alignment::PoseCorrected {
            estimated: &estimated,
            truth: &true_poses,
        },
        &novel(),
    )?;
    assert_eq!(corrected.quality, reference.quality);
    assert_eq!(corrected.novelty, reference.novelty);
    assert_eq!(corrected.touched, reference.touched);
    assert_eq!(corrected.alignment, "pose_corrected");
    Ok(())
}

fn soil() -> SoilParameters {
    SoilParameters {
        cohesion_pa: 100.0,
        friction_angle_rad: 0.5,
        sinkage_exponent: 1.0,
        k_c: 1e3,
        k_phi: 1e5,
        shear_modulus_m: 0.02,
        density_kg_m3: None,
        extra: Default::default(),
    }
}

fn ground_truth() -> GroundTruth {
    let patches = [
        (0, TerrainClass::Sand),
        (1, TerrainClass::Rock),
        (2, TerrainClass::Drift),
    ]
    .into_iter()
    .map(|(f, c)| PatchTruth {
        patch: patch(f, 0),
        class: Some(c),
        soil: soil(),
        dpw_at_slip: [0.4, 0.3, 0.2 + 0.1 * f64::from(f)],
    })
    .collect();
    let wheel = (0..10)
        .map(|k| WheelStateSample {
            t: Timestamp::from_secs_f64(f64::from(k)),
            slip: 0.0,
            load_n: 30.0,
            sinkage_m: 0.01,
            drawbar_pull_n: 1.0,
            torque_nm: 0.5,
            class: Some(if k < 5 {
                TerrainClass::Sand
            } else {
                TerrainClass::Rock
            }),
        })
        .collect();
    GroundTruth {
        patches: Some(patches),
        wheel_state: Some(wheel),
        ..GroundTruth::default()
    }
}

#[test]
fn truth_index_and_novel_classes_from_ground_truth() -> TestResult {
    let g = ground_truth();
    let idx = TruthIndex::from_ground_truth(&g, 0.67)?;
    assert_eq!(idx.get(patch(2, 0)).map(|c| c.dpw), Some(0.4));
    assert_eq!(
        idx.get(patch(2, 0)).map(|c| c.traction_class()),
        Some(TractionClass::B)
    );
    let idx = TruthIndex::from_ground_truth(&g, 0.33)?;
    assert_eq!(idx.get(patch(2, 0)).map(|c| c.dpw), Some(0.4));
    assert!(TruthIndex::from_ground_truth(&g, 0.4).is_err());
    let t = Timestamp::from_secs_f64;
    assert_eq!(
        driven_classes_until(&g, t(3.0))?,
        BTreeSet::from([TerrainClass::Sand])
    );
    assert_eq!(
        novel_classes_at(&g, t(3.0))?,
        BTreeSet::from([TerrainClass::Rock, TerrainClass::Drift])
    );
    assert_eq!(
        novel_classes_at(&g, t(9.0))?,
        BTreeSet::from([TerrainClass::Drift])
    );
    let empty = GroundTruth::default();
    assert!(TruthIndex::from_ground_truth(&empty, 0.67).is_err());
    assert!(driven_classes_until(&empty, t(1.0)).is_err());
    Ok(())
}

/// First touches answer "driven over by t" as reading the wheel state in
/// order up to the first sample later than t does, also when the samples
/// are out of time order and some have no class.
#[test]
fn first_touches_match_reading_the_wheel_state_in_order() -> TestResult {
    let classes = [
        None,
        Some(TerrainClass::Sand),
        Some(TerrainClass::Rock),
        Some(TerrainClass::Drift),
        Some(TerrainClass::Bedrock),
    ];
    // A deterministic scramble of times 0..40 s with repeats and jumps back.
    let times: Vec<f64> = (0..60u32)
        .map(|k| f64::from((k * 37 + k * k * 11) % 41) * 0.5 + f64::from(k / 20) * 3.0)
        .collect();
    let wheel: Vec<WheelStateSample> = times
        .iter()
        .enumerate()
        .map(|(k, &t)| WheelStateSample {
            t: Timestamp::from_secs_f64(t),
            slip: 0.0,
            load_n: 30.0,
            sinkage_m: 0.01,
            drawbar_pull_n: 1.0,
            torque_nm: 0.5,
            class: classes[(k * 7 + k / 3) % classes.len()],
        })
        .collect();
    let g = GroundTruth {
        wheel_state: Some(wheel.clone()),
        ..GroundTruth::default()
    };
    let touches = FirstTouches::from_ground_truth(&g)?;
    let mut differing_sets = BTreeSet::new();
    for q in 0..100 {
        let t = Timestamp::from_secs_f64(f64::from(q) * 0.3 - 1.0);
        let in_order: BTreeSet<TerrainClass> = wheel
            .iter()
            .take_while(|s| s.t <= t)
            .filter_map(|s| s.class)
            .collect();
        assert_eq!(touches.driven_until(t), in_order, "at {t:?}");
        assert_eq!(driven_classes_until(&g, t)?, in_order);
        differing_sets.insert(in_order.len());
    }
    // The times above reach several different answers (not only "none").
    assert!(differing_sets.len() >= 3, "{differing_sets:?}");
    assert!(FirstTouches::from_ground_truth(&GroundTruth::default()).is_err());
    Ok(())
}

#[test]
fn bad_inputs_are_errors() -> TestResult {
    let truth = truth_index();
    let named = TerrainMap::new(ClassLegend::named(&[("sand", 'S')])?);
    assert!(evaluate_map(&named, &truth, Alignment::AsMapped, &novel()).is_err());
    let map = hand_map(0)?;
    let bad_conf = MapEvalConfig {
        confidence: 1.5,
        ..novel()
    };
    assert!(evaluate_map(&map, &truth, Alignment::AsMapped, &bad_conf).is_err());
    let empty: Vec<PoseSample> = Vec::new();
    let one = vec![PoseSample {
        t: Timestamp::ZERO,
        pose: Pose::default(),
    }];
    let unordered = vec![
        PoseSample {
            t: Timestamp(5),
            pose: Pose::default(),
        },
        PoseSample {
            t: Timestamp(1),
            pose: Pose::default(),
        },
    ];
    for (e, t) in [(&empty, &one), (&one, &empty), (&unordered, &one)] {
        let a = Alignment::PoseCorrected {
            estimated: e,
            truth: t,
        };
        assert!(evaluate_map(&map, &truth, a, &novel()).is_err());
    }
    Ok(())
}

#[test]
fn series_over_distance_plots() -> TestResult {
    let truth = truth_index();
    let mut series = MapScoreSeries::default();
    for (k, d) in [0.0, 1.5, 3.0].into_iter().enumerate() {
        let map = hand_map(k as i32)?;
        series.push(
            10.0 * k as f64,
            d,
            evaluate_map(&map, &truth, Alignment::AsMapped, &novel())?,
        );
    }
    let lines = series.lines();
    assert_eq!(lines.len(), 5);
    assert_eq!(lines[0].points.len(), 3);
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("map_scores.png");
    plot_series(&path, &series, "map against truth")?;
    if let Ok(keep) = std::env::var("TERRALEARN_KEEP_FIGURES") {
        let _ = std::fs::copy(&path, std::path::Path::new(&keep).join("map_scores.png"));
    }
    let img = image::open(&path)?;
    assert_eq!((img.width(), img.height()), (800, 640));
    let names: Vec<_> = std::fs::read_dir(dir.path())?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["map_scores.png".to_string()]);
    let json = serde_json::to_string(&series)?;
    assert!(json.contains("share_below"));
    Ok(())
}
