//! Format v2: channel streams and terrain annotations round-trip, v1 logs
//! stay v1, and bad v2 input gives errors naming the file.

use std::path::Path;

use terra_log::{LogError, StreamKind, read_manifest, read_sensor_log, sample, write_sensor_log};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn edit_manifest(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) -> TestResult {
    let p = dir.join("manifest.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p)?)?;
    f(&mut v);
    std::fs::write(&p, serde_json::to_string_pretty(&v)?)?;
    Ok(())
}

fn err_of(dir: &Path) -> LogError {
    match read_sensor_log(dir) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

#[test]
fn channel_log_round_trips_as_version_2() -> TestResult {
    let log = sample::channel_log(12.0);
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    assert_eq!(read_manifest(dir.path())?.version, 2);
    let back = read_sensor_log(dir.path())?;
    assert_eq!(back, log);
    let bytes = std::fs::read(dir.path().join("vibration_channels.npy"))?;
    write_sensor_log(dir.path(), &back)?;
    assert_eq!(
        bytes,
        std::fs::read(dir.path().join("vibration_channels.npy"))?
    );
    let labels = std::fs::read_to_string(dir.path().join("terrain_labels.csv"))?;
    assert_eq!(
        labels,
        "t_start_s,t_end_s,terrain\n0,6,asphalt\n6,12,snow\n"
    );
    Ok(())
}

#[test]
fn thesis_logs_stay_version_1() -> TestResult {
    let log = sample::rover_log(5.0);
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    assert_eq!(read_manifest(dir.path())?.version, 1);
    Ok(())
}

#[test]
fn gaps_and_nan_are_allowed_infinity_is_not() -> TestResult {
    let mut log = sample::channel_log(12.0);
    let accel = log.vibration_channels.as_mut().expect("sample has it");
    // Drop 50 rows (a 0.5 s recorder gap) and blank one value.
    accel.times.drain(300..350);
    accel.values.drain(900..1050);
    accel.values[10] = f64::NAN;
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    let back = read_sensor_log(dir.path())?;
    let c = back.vibration_channels.as_ref().expect("present");
    assert!(c.values[10].is_nan());
    assert_eq!(c.contiguous_runs(0.05).len(), 3);

    let accel = log.vibration_channels.as_mut().expect("sample has it");
    accel.values[20] = f64::INFINITY;
    let e = write_sensor_log(dir.path(), &log).expect_err("infinite value");
    assert!(e.path().ends_with("vibration_channels.npy"), "{e}");
    assert!(e.to_string().contains("infinite"), "{e}");
    Ok(())
}

#[test]
fn bad_v2_manifests_are_named_errors() -> TestResult {
    let log = sample::channel_log(6.0);
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;

    edit_manifest(dir.path(), |v| v["version"] = 1.into())?;
    let e = err_of(dir.path());
    assert!(e.to_string().contains("need format version 2"), "{e}");

    edit_manifest(dir.path(), |v| {
        v["version"] = (terra_log::FORMAT_VERSION + 1).into();
    })?;
    let e = err_of(dir.path());
    assert!(e.to_string().contains("upgrade terralearn"), "{e}");

    edit_manifest(dir.path(), |v| {
        v["version"] = 2.into();
        v["sensors"][0]["channels"] = serde_json::json!([]);
    })?;
    let e = err_of(dir.path());
    assert!(e.to_string().contains("channels"), "{e}");

    // One channel fewer in the manifest than columns in the file.
    write_sensor_log(dir.path(), &log)?;
    edit_manifest(dir.path(), |v| {
        v["sensors"][0]["channels"]
            .as_array_mut()
            .expect("array")
            .pop();
    })?;
    let e = err_of(dir.path());
    assert!(e.path().ends_with("vibration_channels.npy"), "{e}");

    // Rate far from the median interval.
    write_sensor_log(dir.path(), &log)?;
    edit_manifest(dir.path(), |v| v["sensors"][0]["rate_hz"] = 200.0.into())?;
    let e = err_of(dir.path());
    assert!(e.to_string().contains("median"), "{e}");
    Ok(())
}

#[test]
fn bad_label_files_are_csv_errors_with_lines() -> TestResult {
    let log = sample::channel_log(6.0);
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    let p = dir.path().join(StreamKind::TerrainLabels.file_name());
    for (text, needle) in [
        ("t0,t1,terrain\n", "header"),
        ("t_start_s,t_end_s,terrain\n0,x,snow\n", "line 2"),
        ("t_start_s,t_end_s,terrain\n0,3,snow\n2,6,ice\n", "overlaps"),
        ("t_start_s,t_end_s,terrain\n0,3\n", "fields"),
        ("t_start_s,t_end_s,terrain\n0,99,snow\n", "time_span"),
        ("t_start_s,t_end_s,terrain\n3,1,snow\n", "before"),
    ] {
        std::fs::write(&p, text)?;
        let e = err_of(dir.path());
        assert!(e.path().ends_with("terrain_labels.csv"), "{text}: {e}");
        assert!(e.to_string().contains(needle), "{text}: {e}");
    }
    Ok(())
}

#[test]
fn a_stream_time_stamp_that_is_nan_or_beyond_1e9_s_is_an_error_naming_file_and_row() -> TestResult {
    use ndarray::Array2;
    use terra_log::io::{read_array2, write_array2};
    for (log, file) in [
        (sample::rover_log(5.0), "torque.npy"),
        (sample::channel_log(12.0), "vibration_channels.npy"),
    ] {
        for bad in [f64::NAN, 2e9] {
            let dir = tempfile::tempdir()?;
            write_sensor_log(dir.path(), &log)?;
            let path = dir.path().join(file);
            let mut a: Array2<f64> = read_array2(&path, None)?;
            a[[3, 0]] = bad;
            write_array2(&path, &a)?;
            let e = err_of(dir.path());
            assert!(e.path().ends_with(file), "{e}");
            assert!(e.to_string().contains("row 3: time stamp"), "{e}");
        }
    }
    Ok(())
}
