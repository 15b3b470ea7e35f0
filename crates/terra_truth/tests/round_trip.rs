//! A log with its truth: write → read → equal, and deterministic bytes.

use std::path::Path;

use terra_log::{
    Manifest, Platform, RoverGeometry, SensorInfo, SensorLog, StreamKind, TestbedRun, TimeSpan,
    read_manifest, read_sensor_log,
};
use terra_truth::{GroundTruth, TestbedRunTruth, read_ground_truth, write_log};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn files_in(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("readable temp dir") {
            let p = e.expect("dir entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p
                    .strip_prefix(dir)
                    .expect("inside dir")
                    .display()
                    .to_string();
                out.push((rel, std::fs::read(&p).expect("readable file")));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn rover_log_round_trips() -> TestResult {
    let (log, truth) = terra_truth::sample::rover_log(40.0);
    let dir = tempfile::tempdir()?;
    write_log(dir.path(), &log, Some(&truth))?;
    let back = read_sensor_log(dir.path())?;
    assert_eq!(back, log);
    let truth_back = read_ground_truth(dir.path())?.ok_or("truth missing")?;
    assert_eq!(truth_back, truth);
    assert_eq!(read_manifest(dir.path())?, log.manifest);
    Ok(())
}

#[test]
fn sensor_reader_never_needs_truth() -> TestResult {
    let (log, truth) = terra_truth::sample::rover_log(5.0);
    let dir = tempfile::tempdir()?;
    write_log(dir.path(), &log, Some(&truth))?;
    // Make truth/ unreadable garbage: the sensor part must still read.
    std::fs::remove_dir_all(dir.path().join("truth"))?;
    std::fs::write(dir.path().join("truth"), b"not a folder")?;
    assert_eq!(read_sensor_log(dir.path())?, log);
    assert!(read_ground_truth(dir.path())?.is_none());
    Ok(())
}

#[test]
fn writing_twice_gives_identical_bytes() -> TestResult {
    let (log, truth) = terra_truth::sample::rover_log(20.0);
    let a = tempfile::tempdir()?;
    let b = tempfile::tempdir()?;
    write_log(a.path(), &log, Some(&truth))?;
    write_log(b.path(), &log, Some(&truth))?;
    let (fa, fb) = (files_in(a.path()), files_in(b.path()));
    assert_eq!(
        fa.len(),
        9 + 6,
        "{:?}",
        fa.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert_eq!(fa, fb);
    // Read back and write again: still the same bytes.
    let c = tempfile::tempdir()?;
    let back = read_sensor_log(a.path())?;
    let truth_back = read_ground_truth(a.path())?;
    write_log(c.path(), &back, truth_back.as_ref())?;
    assert_eq!(files_in(c.path()), fa);
    Ok(())
}

#[test]
fn testbed_log_round_trips() -> TestResult {
    use terra_core::{TerrainClass, Timestamp};
    let span = TimeSpan {
        start: Timestamp::ZERO,
        end: Timestamp::from_secs_f64(20.0),
    };
    let mut rover = RoverGeometry::tortoise();
    rover.wheelbase_m = None;
    rover.track_m = None;
    let mut m = Manifest::new(Platform::Testbed, "testbed", 3, rover, span);
    m.sensors
        .push(SensorInfo::new(StreamKind::Torque, Some(26.7)));
    m.sensors
        .push(SensorInfo::new(StreamKind::DrawbarPull, Some(100.0)));
    m.runs = vec![
        TestbedRun {
            run_id: 1,
            terrain: TerrainClass::Bentonite,
            vertical_load_n: 30.0,
            commanded_slip: 0.3,
            start: Timestamp::ZERO,
            end: Timestamp::from_secs_f64(10.0),
        },
        TestbedRun {
            run_id: 2,
            terrain: TerrainClass::WetTopsoil,
            vertical_load_n: 50.0,
            commanded_slip: 0.6,
            start: Timestamp::from_secs_f64(10.0),
            end: Timestamp::from_secs_f64(20.0),
        },
    ];
    let mut log = SensorLog::new(m);
    let t = |k: usize, hz: f64| Timestamp::from_secs_f64(k as f64 / hz);
    log.torque = Some(
        (0..500)
            .map(|k| terra_log::TorqueSample {
                t: t(k, 26.7),
                torque_nm: 0.1 * k as f64,
            })
            .collect(),
    );
    log.drawbar_pull = Some(
        (0..2000)
            .map(|k| terra_log::DrawbarPullSample {
                t: t(k, 100.0),
                force_n: -1.5,
            })
            .collect(),
    );
    let (_, mut truth) = terra_truth::sample::rover_log(2.0);
    truth.runs = Some(vec![TestbedRunTruth {
        run_id: 1,
        terrain: TerrainClass::Bentonite,
        soil: truth.patches.as_ref().ok_or("patches")?[0].soil.clone(),
        vertical_load_n: 30.2,
        slip: 0.31,
        drawbar_pull_n: 4.0,
        dpw: 4.0 / 30.2,
    }]);
    let truth = GroundTruth {
        poses: None,
        height_field: None,
        ..truth
    };
    let dir = tempfile::tempdir()?;
    write_log(dir.path(), &log, Some(&truth))?;
    assert_eq!(read_sensor_log(dir.path())?, log);
    assert_eq!(read_ground_truth(dir.path())?.as_ref(), Some(&truth));
    Ok(())
}

#[test]
fn invalid_logs_are_not_written() -> TestResult {
    let (mut log, _) = terra_truth::sample::rover_log(5.0);
    if let Some(t) = log.torque.as_mut() {
        t.swap(3, 4);
    }
    let dir = tempfile::tempdir()?;
    let err = write_log(&dir.path().join("x"), &log, None)
        .err()
        .ok_or("expected an error")?;
    assert!(err.to_string().contains("torque.npy"), "{err}");
    assert!(!dir.path().join("x").exists());
    Ok(())
}

#[test]
fn vibration_can_be_streamed_instead_of_loaded() -> TestResult {
    use terra_log::{ReadOptions, VibrationReader, read_sensor_log_with};
    let (log, _) = terra_truth::sample::rover_log(6.0);
    let dir = tempfile::tempdir()?;
    write_log(dir.path(), &log, None)?;
    let light = read_sensor_log_with(
        dir.path(),
        &ReadOptions {
            load_vibration: false,
        },
    )?;
    assert_eq!(light.torque, log.torque);
    let full = log.vibration.ok_or("sample has vibration")?;
    // Left in the file: the same stream, read back in chunks of any size.
    let backed = light
        .vibration
        .as_ref()
        .ok_or("listed vibration is present")?;
    assert!(backed.samples.in_memory().is_none());
    assert_eq!(backed.samples.len(), full.samples.len());
    assert_eq!(
        (backed.start, backed.sample_rate_hz),
        (full.start, full.sample_rate_hz)
    );
    let mut chunked = Vec::new();
    backed.for_each_chunk(777, |first, chunk| {
        assert_eq!(first, chunked.len());
        chunked.extend_from_slice(chunk);
        Ok::<(), terra_log::LogError>(())
    })?;
    assert_eq!(Some(chunked.as_slice()), full.samples.in_memory());
    // Writing a file-backed log elsewhere copies the samples.
    let copy = tempfile::tempdir()?;
    write_log(copy.path(), &light, None)?;
    assert_eq!(
        terra_log::read_sensor_log(copy.path())?.vibration.as_ref(),
        Some(&full)
    );
    let mut reader = VibrationReader::open(dir.path(), &light.manifest)?;
    assert_eq!(reader.len(), full.samples.len());
    let head = reader.read_chunk(1000)?;
    let all = full.samples.in_memory().ok_or("read whole")?;
    assert_eq!(head, all[..1000]);
    let rest = reader.read_all()?;
    assert_eq!(rest.samples.in_memory(), Some(&all[1000..]));
    assert_eq!(rest.start, full.time_of(1000));
    // Streaming still requires the file to exist.
    std::fs::remove_file(dir.path().join("vibration.wav"))?;
    let err = read_sensor_log_with(
        dir.path(),
        &ReadOptions {
            load_vibration: false,
        },
    )
    .err()
    .ok_or("accepted")?;
    assert!(err.to_string().contains("vibration.wav"), "{err}");
    Ok(())
}

#[test]
fn public_types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<SensorLog>();
    check::<GroundTruth>();
    check::<Manifest>();
    check::<terra_log::LogError>();
    check::<terra_log::VibrationReader>();
}

#[test]
fn overwriting_leaves_exactly_the_new_log() -> TestResult {
    let dir = tempfile::tempdir()?;
    let (log, truth) = terra_truth::sample::rover_log(10.0);
    write_log(dir.path(), &log, Some(&truth))?;
    // Now a log without tilt and without truth into the same folder.
    let mut smaller = log.clone();
    smaller.tilt = None;
    smaller
        .manifest
        .sensors
        .retain(|s| s.stream != StreamKind::Tilt);
    write_log(dir.path(), &smaller, None)?;
    assert!(!dir.path().join("tilt.npy").exists());
    assert!(!dir.path().join("truth").exists());
    let fresh = tempfile::tempdir()?;
    write_log(fresh.path(), &smaller, None)?;
    assert_eq!(files_in(dir.path()), files_in(fresh.path()));
    Ok(())
}
