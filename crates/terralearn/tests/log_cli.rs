//! `terralearn log info` on a small log written through terra_log's writer.

use std::path::Path;
use std::process::{Command, Output};

type TestResult = Result<(), Box<dyn std::error::Error>>;

const BIN: &str = env!("CARGO_BIN_EXE_terralearn");

fn log_info(dir: &Path, json: bool) -> std::io::Result<Output> {
    let mut cmd = Command::new(BIN);
    cmd.args(["log", "info"]).arg(dir);
    if json {
        cmd.arg("--json");
    }
    cmd.output()
}

/// A 40 s synthetic rover log with truth (every rover stream).
fn small_log(dir: &Path) -> TestResult {
    let (log, truth) = terra_log::sample::rover_log(40.0);
    terra_log::write_log(dir, &log, Some(&truth))?;
    Ok(())
}

#[test]
fn info_lists_every_stream_with_rates() -> TestResult {
    let tmp = tempfile::tempdir()?;
    small_log(tmp.path())?;
    let out = log_info(tmp.path(), false)?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout)?;
    for stream in [
        "vibration",
        "torque",
        "wheel_encoders",
        "behavior",
        "sinkage_abs",
        "sinkage_rel",
        "tilt",
        "odometry",
    ] {
        assert!(text.contains(stream), "missing {stream} in\n{text}");
    }
    assert!(
        text.contains("26.700"),
        "measured 26.7 Hz rate missing:\n{text}"
    );
    assert!(text.contains("stop_and_spin/spin"), "{text}");
    assert!(text.contains("sand") && text.contains("rock"), "{text}");
    Ok(())
}

#[test]
fn info_json_is_machine_readable() -> TestResult {
    let tmp = tempfile::tempdir()?;
    small_log(tmp.path())?;
    let out = log_info(tmp.path(), true)?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    assert_eq!(v["format"], "terralearn-log");
    assert_eq!(v["duration_s"], 40.0);
    let streams = v["streams"].as_array().ok_or("streams")?;
    assert_eq!(streams.len(), 8);
    let torque = streams
        .iter()
        .find(|s| s["stream"] == "torque")
        .ok_or("torque")?;
    let rate = torque["measured_rate_hz"].as_f64().ok_or("rate")?;
    assert!((rate - 26.7).abs() < 0.1, "{rate}");
    // 3 cm/s for 30 s of driving (Stop and Spin: 10 s drive per 15 s cycle).
    let truth_m = v["distance_truth_m"].as_f64().ok_or("truth distance")?;
    assert!((truth_m - 0.03 * 30.0).abs() < 0.01, "{truth_m}");
    assert!(
        v["distance_odometry_m"]
            .as_f64()
            .ok_or("odometry distance")?
            > truth_m
    );
    assert_eq!(v["behavior"]["stop_and_spin/spin"]["count"], 2);
    let fractions = v["truth_class_fraction"].as_object().ok_or("fractions")?;
    let total: f64 = fractions.values().filter_map(|f| f.as_f64()).sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    assert!(fractions["sand"].as_f64().ok_or("sand")? > 0.5);
    Ok(())
}

#[test]
fn info_without_truth() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let (log, _) = terra_log::sample::rover_log(10.0);
    terra_log::write_log(tmp.path(), &log, None)?;
    let out = log_info(tmp.path(), true)?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    assert_eq!(v["has_truth"], false);
    assert!(v["truth_class_fraction"].is_null());
    assert!(v["distance_truth_m"].is_null());
    Ok(())
}

#[test]
fn bad_logs_fail_with_the_file_named() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let out = log_info(&tmp.path().join("nope"), false)?;
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope"));

    small_log(tmp.path())?;
    let torque = tmp.path().join("torque.npy");
    let bytes = std::fs::read(&torque)?;
    std::fs::write(&torque, &bytes[..bytes.len() / 2])?;
    let out = log_info(tmp.path(), false)?;
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("torque.npy") && stderr.contains("truncated"),
        "{stderr}"
    );
    Ok(())
}
