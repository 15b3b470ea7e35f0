//! Bad input and faults (issue 8): dropped and corrupt frames, a frame with
//! no valid range, a gap in the proprioceptive data, an odometry jump, a
//! non-finite pose, labels for patches the cameras never saw, frames
//! before any pose. The learner keeps going, never panics, and its report
//! says what it skipped.

mod common;

use terra_core::{Timestamp, TractionClass};
use terra_log::{BehaviorState, PoseSample};
use terra_system::events::{Event, FrameFetchErrorKind, LogEvents, LogFrames, sort_events};
use terra_system::learner::{FrameOutcome, Learner, LearnerConfig};
use terra_system::proprio::{ProprioClass, ProprioLabel, ProprioOutcome};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn secs(t: Timestamp) -> f64 {
    t.as_secs_f64()
}

#[test]
fn learner_reports_every_fault_and_keeps_going() -> TestResult {
    let f = common::fixture();
    let work = tempfile::tempdir()?;
    let dir = work.path().join("damaged");
    common::copy_log(&f.path, &dir);
    let mut log = f.log.clone();
    let n_frames = log.stereo_frames.as_ref().map_or(0, Vec::len);
    assert!(n_frames > 12);

    // Dropped frames: the files of frame 3 are gone, frame 7 lost its range.
    for p in [
        terra_log::camera::stereo_left_path(&dir, 3),
        terra_log::camera::stereo_range_path(&dir, 3),
        terra_log::camera::stereo_range_path(&dir, 7),
    ] {
        std::fs::remove_file(p)?;
    }
    // A corrupt frame: frame 9's image is not a PNG.
    std::fs::write(terra_log::camera::stereo_left_path(&dir, 9), b"not a png")?;
    // A frame with no valid range: stereo matched nothing in frame 5.
    let mut blind = terra_log::read_stereo_frame(&dir, &log.manifest, 5)?;
    blind.points_in_camera_m.fill(f32::NAN);
    terra_log::write_stereo_frame(&dir, &log.manifest, 5, &blind)?;

    // A proprioceptive gap: no torque during the second 67 % slip state.
    let slip67: Vec<_> = log
        .behavior
        .as_ref()
        .ok_or("no behavior stream")?
        .iter()
        .filter(|b| b.state == BehaviorState::Slip67)
        .copied()
        .collect();
    assert!(slip67.len() >= 3, "{} slip cycles", slip67.len());
    let gap = slip67[1];
    log.torque
        .as_mut()
        .ok_or("no torque")?
        .retain(|s| s.t < gap.start || s.t >= gap.end);

    // An odometry jump of 1 m forward halfway through, and one NaN pose.
    let odo = log.odometry.as_mut().ok_or("no odometry")?;
    let jump_at = odo.len() * 3 / 4;
    for s in &mut odo[jump_at..] {
        s.pose.position_m[0] += 1.0;
    }
    let jump_time = odo[jump_at].t;
    let mut bad_pose = odo[10];
    bad_pose.pose.yaw_rad = f64::NAN;

    let mut learner = Learner::new(LearnerConfig::traction(), &log.manifest)?;
    let mut events = learner.events_from_log(&log)?;
    events.push(Event::Odometry(bad_pose));
    // A label for the patch the rover starts on, which the mast cameras
    // (looking a metre and more ahead) never saw.
    events.push(Event::Proprio(ProprioOutcome::Label(ProprioLabel {
        start: Timestamp::from_secs_f64(1.0),
        end: Timestamp::from_secs_f64(2.0),
        class: ProprioClass::Traction(TractionClass::B),
        probability: None,
        dpw_bounds: Some((0.3, 0.45)),
    })));
    sort_events(&mut events);
    let mut frames = LogFrames::new(&dir, &log.manifest);
    let reports = learner.replay(&events, &mut frames, &mut |_, _| {});
    let r = learner.report();

    assert_eq!(reports.len(), n_frames);
    assert_eq!(r.frames_offered, n_frames);
    assert_eq!(r.frames_dropped, 2, "{:?}", r.notes);
    assert_eq!(r.frames_invalid, 1, "{:?}", r.notes);
    assert_eq!(r.frames_without_range, 1);
    assert_eq!(r.frames_mapped, n_frames - 4);
    assert!(matches!(
        reports[3].outcome,
        FrameOutcome::Dropped {
            kind: FrameFetchErrorKind::Missing,
            ..
        }
    ));
    assert!(matches!(
        reports[9].outcome,
        FrameOutcome::Dropped {
            kind: FrameFetchErrorKind::Invalid,
            ..
        }
    ));
    assert_eq!(reports[5].outcome, FrameOutcome::NoValidRange);
    // The torque gap is a skipped cycle, not a label.
    assert_eq!(r.proprio_skipped.get("no_measurement"), Some(&1), "{r:?}");
    // The jump is reported once, with its size and time.
    assert_eq!(r.odometry_jumps.len(), 1, "{:?}", r.odometry_jumps);
    let j = r.odometry_jumps[0];
    assert!((j.step_m - 1.0).abs() < 0.05, "{j:?}");
    assert!((j.time_s - secs(jump_time)).abs() < 1e-6);
    assert!(j.yaw_step_rad.abs() < 0.01, "{j:?}");
    assert_eq!(r.poses_rejected, 1);
    // The injected label (and the first real one, at the start) fell on
    // patches the cameras never saw.
    assert!(r.labels_for_unseen_patches >= 1, "{r:?}");
    // Notes explain the skips in words.
    let notes = r.notes.join("\n");
    for needle in [
        "odometry jump",
        "never seen",
        "no pixel has valid range",
        "frame skipped",
    ] {
        assert!(notes.contains(needle), "no note with {needle:?}:\n{notes}");
    }
    // The map still holds what the good frames saw.
    assert!(learner.map().len() > 100);
    Ok(())
}

#[test]
fn frames_before_any_pose_and_out_of_order_poses() -> TestResult {
    let f = common::fixture();
    let mut learner = Learner::new(LearnerConfig::traction(), &f.log.manifest)?;
    let mut frames = LogFrames::new(&f.path, &f.log.manifest);
    let frame = terra_system::events::FrameSource::frame(&mut frames, 0)?;
    let r = learner.on_stereo_frame(Timestamp::from_secs_f64(0.0), &frame);
    assert_eq!(r.outcome, FrameOutcome::NoPose);
    assert_eq!(learner.report().frames_without_pose, 1);
    // A pose long before the frame is too old to place it.
    let odo = f.log.odometry.as_ref().ok_or("no odometry")?;
    learner.on_odometry(odo[0]);
    let late = Timestamp::from_secs_f64(secs(odo[0].t) + 30.0);
    assert_eq!(
        learner.on_stereo_frame(late, &frame).outcome,
        FrameOutcome::NoPose
    );
    // A pose earlier than the last is rejected; the learner carries on.
    learner.on_odometry(odo[5]);
    learner.on_odometry(PoseSample {
        t: odo[2].t,
        ..odo[2]
    });
    assert_eq!(learner.report().poses_rejected, 1);
    // A sudden half-turn of the heading estimate is a jump, too.
    let mut turned = odo[6];
    turned.pose.yaw_rad += 3.0;
    learner.on_odometry(turned);
    let jumps = &learner.report().odometry_jumps;
    assert_eq!(jumps.len(), 1, "{jumps:?}");
    assert!((jumps[0].yaw_step_rad - 3.0).abs() < 1e-3);
    let r = learner.on_stereo_frame(odo[6].t, &frame);
    assert_eq!(r.outcome, FrameOutcome::Mapped);
    assert!(r.patches > 0 && r.unknown_patches == r.patches);
    // A frame whose arrays do not fit the camera model is skipped with the reason.
    let small = terra_log::StereoFrame {
        left_rgb: ndarray::Array3::zeros((4, 4, 3)),
        points_in_camera_m: ndarray::Array3::zeros((4, 4, 3)),
    };
    match learner.on_stereo_frame(odo[6].t, &small).outcome {
        FrameOutcome::Invalid { message } => assert!(message.contains("shape"), "{message}"),
        other => panic!("expected an invalid frame, got {other:?}"),
    }
    assert_eq!(learner.report().frames_invalid, 1);
    Ok(())
}

#[test]
fn duplicated_and_out_of_order_timestamps_are_repaired() -> TestResult {
    let f = common::fixture();
    let mut log = f.log.clone();
    let n_frames = log.stereo_frames.as_ref().map_or(0, Vec::len);
    // Odometry: sample 20 arrives 0.3 s late (behind the next samples),
    // sample 40 arrives 5 s late (beyond the 1 s window), samples 60 and
    // 61 share a stamp.
    let odo = log.odometry.as_mut().ok_or("no odometry")?;
    let n_odo = odo.len();
    assert!(n_odo > 300, "{n_odo} poses");
    let late = odo.remove(20);
    let at = odo.partition_point(|s| s.t <= Timestamp(late.t.0 + 300_000_000));
    odo.insert(at, late);
    let very_late = odo.remove(40);
    let at = odo.partition_point(|s| s.t <= Timestamp(very_late.t.0 + 5_000_000_000));
    odo.insert(at, very_late);
    odo[61].t = odo[60].t;
    // Torque: reversed pairs everywhere (each sample 1 period late).
    let torque = log.torque.as_mut().ok_or("no torque")?;
    for pair in torque.chunks_exact_mut(2) {
        pair.swap(0, 1);
    }
    let swapped = torque.len() / 2;
    // Frames: frame 4 stamped like frame 3, frame 8 before frame 7.
    let frames = log.stereo_frames.as_mut().ok_or("no frames")?;
    frames[4] = frames[3];
    frames[8] = Timestamp(frames[7].0 - 100_000_000);

    let mut faulty = log.clone();
    let mut learner = Learner::new(LearnerConfig::traction(), &log.manifest)?;
    let events = learner.events_from_repaired_log(&mut log)?;
    assert!(events.windows(2).all(|w| w[0].time() <= w[1].time()));
    let r = learner.report().stream_repairs.clone();
    // With the odometry held once: the same events in the same order, the
    // same repairs, and the log's odometry moved out.
    let mut l3 = Learner::new(LearnerConfig::traction(), &faulty.manifest)?;
    let held_once = l3.repaired_log_events(&mut faulty)?;
    assert_eq!(held_once.len(), events.len());
    assert_eq!(held_once.iter().collect::<Vec<_>>(), events);
    assert_eq!(l3.report().stream_repairs, r);
    assert!(faulty.odometry.is_none());
    assert_eq!(Some(held_once.odometry()), log.odometry.as_deref());
    // An unordered pose list is refused, naming the sample.
    let mut backwards = held_once.odometry().to_vec();
    backwards.swap(3, 4);
    let err = LogEvents::new(backwards, Vec::new()).expect_err("unordered odometry accepted");
    assert!(err.contains("sample 4"), "{err}");
    let odo_r = r.get("odometry").ok_or("odometry not repaired")?;
    assert_eq!(
        (
            odo_r.reordered,
            odo_r.late_dropped,
            odo_r.duplicates_dropped
        ),
        (1, 1, 1),
        "{odo_r:?}"
    );
    let odo = log.odometry.as_ref().ok_or("no odometry")?;
    assert_eq!(odo.len(), n_odo - 2);
    assert!(odo.windows(2).all(|w| w[0].t < w[1].t));
    assert_eq!(r.get("torque").map(|t| t.reordered), Some(swapped));
    let fr = r.get("stereo_frames").ok_or("frames not repaired")?;
    assert_eq!((fr.duplicates_dropped, fr.reordered), (1, 1), "{fr:?}");
    let frame_events = events
        .iter()
        .filter(|e| matches!(e, Event::StereoFrame { .. }))
        .count();
    assert_eq!(frame_events, n_frames - 1);
    // The learner runs on the repaired events as on any.
    let mut frames = LogFrames::new(&f.path, &log.manifest);
    let reports = learner.replay(&events, &mut frames, &mut |_, _| {});
    assert_eq!(reports.len(), n_frames - 1);
    assert_eq!(learner.report().poses_rejected, 0);
    assert!(
        learner
            .report()
            .notes
            .iter()
            .any(|n| n.contains("reorder window"))
    );
    // A log in order is left alone and gives the plain events.
    let mut clean = f.log.clone();
    let mut l2 = Learner::new(LearnerConfig::traction(), &clean.manifest)?;
    let plain = l2.events_from_log(&clean)?;
    assert_eq!(l2.events_from_repaired_log(&mut clean)?, plain);
    assert!(l2.report().stream_repairs.is_empty());
    Ok(())
}
