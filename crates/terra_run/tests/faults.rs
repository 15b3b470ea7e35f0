//! `terralearn run --faults` on a tiny traverse: every kind of fault is
//! injected and counted, the learner keeps going and says what it did,
//! the truth is untouched, and the same seed gives the same bytes; and a
//! run that uses one stereo pair in N fetches and pictures only those.

use std::path::Path;

use terra_run::faults::FaultSpec;
use terra_run::{RunInput, RunOptions, run_to_folder};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// A tiny mars traverse (small images, a couple of metres).
fn tiny_mars() -> Result<RunInput, Box<dyn std::error::Error>> {
    let mut s = terra_sim::Scenario::builtin("mars")?;
    s.drive.distance_m = 1.5;
    s.cameras.stereo_width_px = 160;
    s.cameras.stereo_height_px = 120;
    s.cameras.belly_rate_hz = 0.0;
    Ok(RunInput::Simulation {
        scenario: Box::new(s),
        seed: 3,
    })
}

fn options(faults: Option<FaultSpec>) -> RunOptions {
    RunOptions {
        every: 0,
        moments_s: Vec::new(),
        eval_every: 10,
        faults,
        // Every pair: the tiny traverse has few, and each meets its faults.
        range_every: 1,
        ..RunOptions::default()
    }
}

fn read(dir: &Path, name: &str) -> Result<String, Box<dyn std::error::Error>> {
    Ok(std::fs::read_to_string(dir.join(name))?)
}

#[test]
fn faults_are_injected_counted_and_survived() -> TestResult {
    let input = tiny_mars()?;
    let tmp = tempfile::tempdir()?;
    let clean = run_to_folder(&input, &options(None), &tmp.path().join("clean"))?;
    assert!(clean.outcome.faults.is_none());
    assert!(clean.outcome.learner.stream_repairs.is_empty());
    assert!(!read(&tmp.path().join("clean"), "run.json")?.contains("faults"));

    let spec = FaultSpec {
        jump_window_s: 5.0,
        torque_gap_s: 1.0,
        ..FaultSpec::uniform(0.3, 11)
    };
    let a_dir = tmp.path().join("a");
    let a = run_to_folder(&input, &options(Some(spec.clone())), &a_dir)?;
    let f = a.outcome.faults.as_ref().ok_or("no fault report")?;
    // Every kind was injected.
    for (kind, n) in f.injected.by_kind() {
        assert!(n > 0, "no {kind} fault injected: {:?}", f.injected);
    }
    // ... and the learner did something about each.
    let h = &f.handled;
    let r = &a.outcome.learner;
    assert!(
        h.frames_skipped_missing > 0
            && h.frames_skipped_missing <= f.injected.stereo_frames_dropped
    );
    assert!(h.frames_skipped_no_range > 0 && h.frames_skipped_no_range <= f.injected.range_blanked);
    assert!(h.jumps_detected > 0, "{h:?}");
    for stream in ["odometry", "torque", "stereo_frames"] {
        let rep = r.stream_repairs.get(stream).ok_or(stream)?;
        assert!(rep.duplicates_dropped > 0, "{stream}: {rep:?}");
        assert!(rep.reordered + rep.late_dropped > 0, "{stream}: {rep:?}");
    }
    assert_eq!(
        r.frames_offered,
        r.frames_mapped
            + r.frames_dropped
            + r.frames_invalid
            + r.frames_without_range
            + r.frames_without_pose
    );
    assert!(r.frames_mapped > 0, "{r:?}");
    // The truth is not touched: the true distance is the clean run's,
    // and the faulty map is still scored.
    assert_eq!(a.outcome.true_distance_m, clean.outcome.true_distance_m);
    assert!(a.outcome.final_score.is_some());
    // The reports count the faults.
    let run_json: serde_json::Value = serde_json::from_str(&read(&a_dir, "run.json")?)?;
    assert_eq!(
        run_json["about"]["faults"]["injected"]["stereo_frames_dropped"].as_u64(),
        Some(f.injected.stereo_frames_dropped as u64)
    );
    let md = read(&a_dir, "summary.md")?;
    assert!(md.contains("| odometry_jump |"), "{md}");
    assert!(terra_run::summary_brief(&a).contains("faults:"));

    // Same seed, same bytes.
    let b_dir = tmp.path().join("b");
    run_to_folder(&input, &options(Some(spec)), &b_dir)?;
    assert_eq!(read(&a_dir, "summary.json")?, read(&b_dir, "summary.json")?);
    assert_eq!(
        std::fs::read(a_dir.join("final/map/map.json"))?,
        std::fs::read(b_dir.join("final/map/map.json"))?
    );
    Ok(())
}

#[test]
fn the_learner_survives_extreme_faults() -> TestResult {
    let input = tiny_mars()?;
    let tmp = tempfile::tempdir()?;
    let spec = FaultSpec {
        max_delay_s: 5.0,
        max_jump_m: 2.0,
        max_jump_rad: 3.0,
        jump_window_s: 1.0,
        ..FaultSpec::uniform(0.9, 2)
    };
    let s = run_to_folder(&input, &options(Some(spec)), tmp.path())?;
    let f = s.outcome.faults.as_ref().ok_or("no fault report")?;
    assert!(f.injected.total() > 0);
    assert!(tmp.path().join("run.json").is_file());
    // Almost nothing survives, and the report says so.
    assert!(s.outcome.learner.frames_mapped < s.outcome.frames_total / 4);
    Ok(())
}

#[test]
fn one_pair_in_n_is_all_the_learner_fetches_and_pictures() -> TestResult {
    let input = tiny_mars()?;
    let tmp = tempfile::tempdir()?;
    let options = RunOptions {
        every: 2,
        range_every: 4,
        ..options(None)
    };
    let s = run_to_folder(&input, &options, tmp.path())?;
    let o = &s.outcome;
    assert_eq!(o.frames_used, o.frames_total.div_ceil(4), "{o:?}");
    assert_eq!(o.learner.frames_offered, o.frames_used);
    assert!(o.learner.frames_mapped > 0);
    // Map pictures: every 2nd frame used (multiples of 8), and the last.
    assert!(!o.snapshots.is_empty());
    let last_used = (o.frames_total - 1) / 4 * 4;
    for r in &o.snapshots {
        assert!(
            r.frame % 8 == 0 || r.frame == last_used,
            "snapshot of frame {} (not every 2nd frame used, nor the last)",
            r.frame
        );
    }
    assert!(o.snapshots.iter().any(|r| r.frame == last_used));
    assert!(terra_run::summary_brief(&s).contains(&format!("one pair in 4 of {}", o.frames_total)));
    Ok(())
}
