//! The CSV importer: runs found, logs written and read back, and every kind
//! of bad input a clear error naming the file (and line), never a panic.

use std::path::{Path, PathBuf};

use terra_import::sample::{MAPPING, imu_csv, pro_csv};
use terra_import::{ImportError, Mapping, discover_runs, import_runs};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn mapping() -> Mapping {
    Mapping::from_toml(MAPPING, Path::new("test.toml")).expect("the test mapping is valid")
}

/// A data folder with terrains `SNOW` (runs 00, 01) and `ICE` (run 00, no
/// pro file).
fn data() -> Result<tempfile::TempDir, Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    for (terrain, run, with_pro) in [
        ("SNOW", "00", true),
        ("SNOW", "01", true),
        ("ICE", "00", false),
    ] {
        let d = dir.path().join(terrain);
        std::fs::create_dir_all(&d)?;
        std::fs::write(d.join(format!("imu_{run}.csv")), imu_csv(500, 0.01))?;
        if with_pro {
            std::fs::write(d.join(format!("pro_{run}.csv")), pro_csv(50))?;
        }
    }
    Ok(dir)
}

#[test]
fn data_folder_imports_and_reports_missing_files() -> TestResult {
    let dir = data()?;
    let outcome = import_runs(&mapping(), &[dir.path().to_owned()])?;
    let names: Vec<&str> = outcome.runs.iter().map(|r| r.files.name.as_str()).collect();
    assert_eq!(names, ["snow_00", "snow_01"]);
    assert_eq!(outcome.skipped.len(), 1);
    assert_eq!(outcome.skipped[0].files.name, "ice_00");
    assert!(outcome.skipped[0].reason.path().ends_with("ICE/pro_00.csv"));
    let run = &outcome.runs[0];
    assert_eq!(run.streams[0].rate_hz, 100.0);
    assert_eq!(run.streams[1].rate_hz, 10.0);
    let torque = run.log.wheel_torque.as_ref().expect("torque imported");
    assert_eq!(torque.values[0], 3.0, "scale k_t = 2 applied to 1.5 A");
    assert_eq!(
        terra_log::secs_f64(torque.times[1]),
        0.1,
        "ms converted to s"
    );
    // Written and read back as a v2 log.
    let out = tempfile::tempdir()?;
    terra_log::write_sensor_log(out.path(), &run.log)?;
    let back = terra_log::read_sensor_log(out.path())?;
    // Exact: 40 kg gives static loads of 98.10000000000001 N, which JSON
    // must read back to the last bit (serde_json's `float_roundtrip`).
    assert_eq!(back.manifest, run.log.manifest);
    assert!(
        back.vibration_channels == run.log.vibration_channels,
        "vibration differs"
    );
    assert!(back.wheel_torque == run.log.wheel_torque, "torque differs");
    assert_eq!(back.terrain_labels, run.log.terrain_labels);
    assert_eq!(back.manifest.version, 2);
    Ok(())
}

#[test]
fn single_files_import_their_own_run() -> TestResult {
    let dir = data()?;
    let runs = discover_runs(&mapping(), &[dir.path().join("SNOW/pro_01.csv")])?;
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0].id, "01");
    let e = discover_runs(&mapping(), &[dir.path().join("nope.csv")]).expect_err("missing");
    assert!(e.to_string().contains("nope.csv"), "{e}");
    std::fs::write(dir.path().join("other.txt"), "x")?;
    let e = discover_runs(&mapping(), &[dir.path().join("other.txt")]).expect_err("no pattern");
    assert!(e.to_string().contains("matches no stream pattern"), "{e}");
    Ok(())
}

/// Import a SNOW/00 run whose IMU file has `imu` as content; the error.
fn imu_error(imu: &str) -> ImportError {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path().join("SNOW");
    std::fs::create_dir_all(&d).expect("folder");
    std::fs::write(d.join("imu_00.csv"), imu).expect("write");
    std::fs::write(d.join("pro_00.csv"), pro_csv(50)).expect("write");
    let outcome = import_runs(&mapping(), &[dir.path().to_owned()]).expect("discovery works");
    assert!(outcome.runs.is_empty(), "expected the run to be skipped");
    outcome
        .skipped
        .into_iter()
        .next()
        .map(|s| s.reason)
        .expect("one skipped run")
}

#[test]
fn bad_csv_content_names_file_and_line() {
    for (text, needle) in [
        (
            "time,ax,az\n0,1,2\n0.01,x,2\n",
            ":3: value \"x\" in column \"ax\"",
        ),
        ("time,ax,az\n0,1,2\n0.01,1\n", ":3:"),
        ("time,ax\n0,1\n", "no column \"az\""),
        ("time,ax,az\n0,1,2\n0,1,2\n", ":3: time 0 repeats"),
        (
            "time,ax,az\n0,1,2\n0.02,1,2\n0.01,1,2\n",
            ":4: time 0.01 goes back",
        ),
        ("time,ax,az\n0,1,2\nnan,1,2\n", ":3: time NaN is not finite"),
        ("time,ax,az\n0,1,inf\n0.01,1,2\n", "infinite"),
        ("time,ax,az\n0,1,2\n", "fewer than two rows"),
        ("", "no column"),
        ("time,ax,az\n\u{0}\u{ff}\u{fe},1\n", "imu_00.csv"),
    ] {
        let e = imu_error(text);
        let msg = e.to_string();
        assert!(msg.contains("imu_00.csv"), "{text:?}: {msg}");
        assert!(msg.contains(needle), "{text:?}: {msg}");
    }
}

#[test]
fn nan_values_are_kept_and_gaps_reported() -> TestResult {
    let dir = tempfile::tempdir()?;
    let d = dir.path().join("SNOW");
    std::fs::create_dir_all(&d)?;
    let mut imu = String::from("time,ax,az\n");
    for k in 0..300 {
        let t = if k < 150 {
            k as f64 * 0.01
        } else {
            2.0 + k as f64 * 0.01
        };
        let ax = if k == 10 {
            String::new()
        } else {
            "0.5".to_owned()
        };
        imu += &format!("{t},{ax},9.8\n");
    }
    std::fs::write(d.join("imu_00.csv"), imu)?;
    std::fs::write(d.join("pro_00.csv"), pro_csv(50))?;
    let outcome = import_runs(&mapping(), &[dir.path().to_owned()])?;
    let run = &outcome.runs[0];
    assert_eq!(run.streams[0].nan_values, 1);
    assert_eq!(run.streams[0].gaps, 1);
    assert!((run.streams[0].longest_step_s - 2.01).abs() < 1e-9);
    let v = run.log.vibration_channels.as_ref().expect("present");
    assert!(v.values[20].is_nan());
    assert_eq!(v.contiguous_runs(0.03), vec![0..10, 11..150, 150..300]);
    Ok(())
}

#[test]
fn bad_mappings_are_errors_naming_the_mapping() {
    let cases: Vec<(String, &str)> = vec![
        (
            MAPPING.replace("time_unit = \"ms\"", "time_unit = \"fortnights\""),
            "time_unit",
        ),
        (
            MAPPING.replace("unit = \"N m\"", "unit = \"A\""),
            "does not parse",
        ),
        (MAPPING.replace("scale = \"k_t\"", "scale = \"k_q\""), "k_q"),
        (MAPPING.replace("imu_{run}.csv", "imu.csv"), "{run}"),
        (
            MAPPING.replace("kind = \"wheel_torque\"", "kind = \"vibration_channels\""),
            "second stream",
        ),
        (
            MAPPING.replace("kind = \"wheel_torque\"", "kind = \"odometry\""),
            "cannot be imported",
        ),
        (
            MAPPING.replace("wheel_radius_m = 0.165", "wheel_radius_m = -1"),
            "wheel_radius_m",
        ),
        (MAPPING.replace("[dataset]", "[datasets]"), "test.toml"),
        (MAPPING.replace("k_t = 2.0", "k_t = 0.0"), "non-zero"),
        (format!("{MAPPING}\nextra = 1\n"), "unknown field"),
        ("not toml at all [".to_owned(), "test.toml"),
    ];
    for (text, needle) in cases {
        let e = Mapping::from_toml(&text, Path::new("test.toml")).expect_err(needle);
        let msg = e.to_string();
        assert!(msg.starts_with("test.toml"), "{needle}: {msg}");
        assert!(msg.contains(needle), "{needle}: {msg}");
    }
    let e = Mapping::from_file(&PathBuf::from("no/such/mapping.toml")).expect_err("missing");
    assert!(e.to_string().contains("no/such/mapping.toml"));
}

#[test]
fn shipped_borealtc_mapping_parses() -> TestResult {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/mappings/borealtc.toml");
    let m = Mapping::from_file(&path)?;
    assert_eq!(m.streams.len(), 3);
    assert_eq!(m.streams[0].channels.len(), 6);
    Ok(())
}

/// Regression (issue 16 fuzzing): `mass_kg = 1e308` passed the mapping
/// check and made the wheel loads infinite, an error only at the written
/// manifest; now the mapping itself is refused, naming the file.
#[test]
fn absurd_mass_is_refused_by_the_mapping() -> TestResult {
    let text = MAPPING.replace("mass_kg = 40.0", "mass_kg = 1e308");
    let err = Mapping::from_toml(&text, Path::new("big.toml"))
        .err()
        .ok_or("1e308 kg accepted")?;
    let shown = err.to_string();
    assert!(
        shown.contains("big.toml") && shown.contains("mass_kg"),
        "{shown}"
    );
    Ok(())
}
