//! The online learner on a tiny simulated Mars traverse (the 5.2
//! instantiation): it maps every frame, labels patches by the BAS lower
//! bound, recalls their stored appearance, retrains lazily, and is
//! deterministic.

mod common;

use terra_core::TractionClass;
use terra_system::events::LogFrames;
use terra_system::learner::{FrameOutcome, FrameReport, Learner, LearnerConfig, Reclassify};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn run(config: LearnerConfig) -> Result<(Learner, Vec<FrameReport>), Box<dyn std::error::Error>> {
    let f = common::fixture();
    let mut learner = Learner::new(config, &f.log.manifest)?;
    let events = learner.events_from_log(&f.log)?;
    let mut frames = LogFrames::new(&f.path, &f.log.manifest);
    let reports = learner.replay(&events, &mut frames, &mut |_, _| {});
    Ok((learner, reports))
}

#[test]
fn learns_and_maps_a_tiny_mars_traverse() -> TestResult {
    let f = common::fixture();
    let (learner, reports) = run(LearnerConfig::traction())?;
    let r = learner.report();
    let n_frames = f.log.stereo_frames.as_ref().map_or(0, Vec::len);
    assert!(n_frames >= 20, "fixture too short: {n_frames} frames");
    // A clean log: every frame mapped, nothing skipped.
    assert_eq!(r.frames_mapped, n_frames, "{r:?}");
    assert_eq!(
        r.frames_dropped + r.frames_invalid + r.frames_without_range,
        0
    );
    assert!(r.odometry_jumps.is_empty(), "{:?}", r.odometry_jumps);
    // Slip cycles gave labels, and labelled patches reached the buffer.
    assert!(r.labels >= 2, "{r:?}");
    assert!(r.patches_labelled >= 2, "{r:?}");
    assert!(r.training_sets_added > 0, "{r:?}");
    assert!(r.retrains >= 1, "{r:?}");
    assert_eq!(r.world_pixels, 2000);
    // Before the first retrain every patch is Unknown (5.2.4, Fig. 5-12).
    let first_trained = reports
        .iter()
        .position(|f| f.retrained)
        .ok_or("never retrained")?;
    assert!(first_trained > 0);
    for fr in &reports[..first_trained] {
        assert_eq!(fr.outcome, FrameOutcome::Mapped);
        assert_eq!(fr.unknown_patches, fr.patches, "frame at {} s", fr.time_s);
        assert_eq!(fr.known_classes, 0);
    }
    assert!(
        reports[first_trained..]
            .iter()
            .all(|f| f.known_classes >= 1)
    );
    // Cells the wheel touched carry the Table 5-3 class of their lower bound.
    let mut touched = 0;
    for (_, cell) in learner.map().cells() {
        if let Some(p) = cell.proprio {
            touched += 1;
            let b = p.dpw_bounds.ok_or("traction label without bounds")?;
            assert!(b.lower <= b.upper);
            assert_eq!(
                usize::from(p.class_code),
                TractionClass::from_dpw_lower_bound(b.lower).index()
            );
        }
        // Unknown terrain never gets an optimistic DP/W.
        if let Some(pred) = &cell.prediction {
            if pred.fused.code == learner.map().legend().unknown_code() {
                assert_eq!(pred.fused.conservative_dpw(), None);
            }
            let total: f64 = pred.probabilities.iter().sum();
            assert!((total - 1.0).abs() < 1e-9, "{:?}", pred.probabilities);
        }
    }
    assert_eq!(touched, r.patches_labelled);
    // The memory keeps one view per range bin (near and far appearance,
    // 5.1.2.4.2): patches approached from afar have several, in distinct
    // bins, nearest first.
    let memory = learner.memory();
    let cfg = *memory.config();
    assert!(
        memory.view_count() > memory.len(),
        "only one view per patch"
    );
    assert!(memory.view_count() <= memory.len() * cfg.range_bins);
    for v in memory.iter() {
        let bins: Vec<usize> = memory
            .recall_all(v.patch)
            .iter()
            .map(|w| cfg.range_bin(w.mean_range_m))
            .collect();
        assert!(bins.windows(2).all(|b| b[0] < b[1]), "{bins:?}");
    }
    Ok(())
}

/// After the last retrain every remembered patch carries that retrain's
/// knowledge (`Reclassify::Memory`), while the thesis's latest-frame map
/// keeps older verdicts for patches out of view.
#[test]
fn one_pair_in_n_is_all_the_learner_asks_for() -> TestResult {
    let f = common::fixture();
    let config = LearnerConfig::traction().with_range_every(3);
    let learner = Learner::new(config.clone(), &f.log.manifest)?;
    let frames: Vec<usize> = learner
        .events_from_log(&f.log)?
        .iter()
        .filter_map(|e| match e {
            terra_system::events::Event::StereoFrame { index, .. } => Some(*index),
            _ => None,
        })
        .collect();
    let n_frames = f.log.stereo_frames.as_ref().map_or(0, Vec::len);
    assert_eq!(frames, (0..n_frames).step_by(3).collect::<Vec<_>>());
    let (learner, _) = run(config)?;
    assert_eq!(learner.report().frames_mapped, n_frames.div_ceil(3));
    assert!(
        Learner::new(
            LearnerConfig::traction().with_range_every(0),
            &f.log.manifest
        )
        .is_err()
    );
    Ok(())
}

#[test]
fn retrains_reclassify_the_memory_unless_thesis_behaviour() -> TestResult {
    let (mem, reports) = run(LearnerConfig::traction().with_reclassify(Reclassify::Memory))?;
    let retrain_times: Vec<f64> = reports
        .iter()
        .filter(|f| f.retrained)
        .map(|f| f.time_s)
        .collect();
    let last = *retrain_times.last().ok_or("never retrained")?;
    let r = mem.report();
    assert_eq!(r.reclassify_passes, retrain_times.len());
    assert!(r.patches_reclassified > 0, "{r:?}");
    let memory_patches: std::collections::BTreeSet<_> = mem.memory().patches().collect();
    let mut checked = 0;
    for (p, cell) in mem.map().cells() {
        if let (true, Some(pred)) = (memory_patches.contains(&p), &cell.prediction) {
            checked += 1;
            assert!(
                pred.time.as_secs_f64() >= last - 1e-9,
                "{p:?} at {:?}",
                pred.time
            );
            assert!(pred.seen <= pred.time);
        }
    }
    assert!(checked > 0);

    let (thesis, _) = run(LearnerConfig::traction().with_reclassify(Reclassify::LatestFrame))?;
    assert_eq!(thesis.report().reclassify_passes, 0);
    assert_eq!(thesis.report().patches_reclassified, 0);
    let stale = thesis
        .map()
        .cells()
        .filter_map(|(_, c)| c.prediction.as_ref())
        .filter(|p| p.time.as_secs_f64() < last - 1e-9)
        .count();
    assert!(stale > 0, "the thesis map keeps old verdicts out of view");
    // Same training either way: the map differs, the labels do not.
    assert_eq!(thesis.report().patches_labelled, r.patches_labelled);
    assert_eq!(thesis.report().retrains, r.retrains);
    Ok(())
}

#[test]
fn same_log_gives_the_same_map() -> TestResult {
    let (a, _) = run(LearnerConfig::traction())?;
    let (b, _) = run(LearnerConfig::traction())?;
    let (la, lb) = (a.map().layers()?, b.map().layers()?);
    assert_eq!(la.shape, lb.shape);
    assert_eq!(la.class_code, lb.class_code);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&la.p_unknown), bits(&lb.p_unknown));
    assert_eq!(bits(&la.height_m), bits(&lb.height_m));
    assert_eq!(a.report(), b.report());
    Ok(())
}

#[test]
fn disagreeing_labels_on_a_patch_give_no_training_data() -> TestResult {
    use terra_core::Timestamp;
    use terra_system::proprio::{ProprioClass, ProprioLabel};
    let f = common::fixture();
    let mut learner = Learner::new(LearnerConfig::traction(), &f.log.manifest)?;
    for p in f.log.odometry.as_deref().unwrap_or_default() {
        learner.on_odometry(*p);
    }
    let label = |t0: f64, class| ProprioLabel {
        start: Timestamp::from_secs_f64(t0),
        end: Timestamp::from_secs_f64(t0 + 1.0),
        class: ProprioClass::Traction(class),
        probability: None,
        dpw_bounds: None,
    };
    // Two segments over the same stretch of wheel track disagree ...
    learner.on_label(&label(40.0, TractionClass::B));
    learner.on_label(&label(40.1, TractionClass::C));
    // ... a later, lone segment elsewhere agrees with itself.
    learner.on_label(&label(60.0, TractionClass::B));
    learner.flush_labels(Timestamp::from_secs_f64(70.0));
    let r = learner.report();
    assert!(r.patches_disagreed >= 1, "{r:?}");
    assert!(r.patches_labelled >= 1, "{r:?}");
    // Disagreed patches get no wheel label in the map.
    let touched = learner
        .map()
        .cells()
        .filter(|(_, c)| c.is_touched())
        .count();
    assert_eq!(touched, r.patches_labelled);
    // The wheel coming back over a committed patch updates the map only.
    let before = learner.training_buffer().len();
    learner.on_label(&label(60.0, TractionClass::B));
    learner.flush_labels(Timestamp::from_secs_f64(70.0));
    assert!(learner.report().patches_relabelled >= 1);
    assert_eq!(learner.training_buffer().len(), before);
    // Labels for a class the learner does not know are counted, not used.
    let mut other = label(65.0, TractionClass::B);
    other.class = ProprioClass::Material(terra_core::TerrainClass::Sand);
    learner.on_label(&other);
    assert_eq!(
        learner.report().proprio_skipped.get("class_not_configured"),
        Some(&1)
    );
    Ok(())
}

#[test]
fn retraining_waits_for_a_large_enough_change() -> TestResult {
    // Every change retrains with a share of 0; a share no class can reach
    // retrains only for new classes (and the first training), deferring
    // the rest, and the report counts the frames at which it waited.
    let mut every = LearnerConfig::traction();
    every.retrain_min_change = 0.0;
    let (l_every, _) = run(every)?;
    let mut rare = LearnerConfig::traction();
    rare.retrain_min_change = 1e6;
    let (l_rare, reports) = run(rare)?;
    let (e, r) = (l_every.report(), l_rare.report());
    assert_eq!(e.retrains_deferred, 0, "{e:?}");
    assert_eq!(e.training_sets_added, r.training_sets_added);
    assert!(r.retrains_deferred > 0, "{r:?}");
    assert!(r.retrains < e.retrains, "{} vs {}", r.retrains, e.retrains);
    let classes = reports.iter().map(|f| f.known_classes).max().unwrap_or(0);
    assert!(r.retrains >= 1 && classes >= 1, "{r:?}");
    // A bad share is refused by name.
    let mut bad = LearnerConfig::traction();
    bad.retrain_min_change = f64::NAN;
    let err = Learner::new(bad, &common::fixture().log.manifest).expect_err("NaN accepted");
    assert!(err.to_string().contains("retrain_min_change"), "{err}");
    Ok(())
}
