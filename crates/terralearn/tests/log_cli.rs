//! `terralearn log info` on a small log written through terra_log's writer.

mod common;
use common::{BIN, TestResult, assert_fails_with, failure_stderr, success_stdout};

use std::path::Path;
use std::process::{Command, Output};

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
    let (log, truth) = terra_truth::sample::rover_log(40.0);
    terra_truth::write_log(dir, &log, Some(&truth))?;
    Ok(())
}

#[test]
fn info_lists_every_stream_with_rates() -> TestResult {
    let tmp = tempfile::tempdir()?;
    small_log(tmp.path())?;
    let out = log_info(tmp.path(), false)?;
    let text = success_stdout(&out)?;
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
    success_stdout(&out)?;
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
    let log = terra_log::sample::rover_log(10.0);
    terra_truth::write_log(tmp.path(), &log, None)?;
    let out = log_info(tmp.path(), true)?;
    success_stdout(&out)?;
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
    assert_fails_with(&out, "nope");

    small_log(tmp.path())?;
    let torque = tmp.path().join("torque.npy");
    let bytes = std::fs::read(&torque)?;
    std::fs::write(&torque, &bytes[..bytes.len() / 2])?;
    let out = log_info(tmp.path(), false)?;
    let stderr = failure_stderr(&out);
    assert!(
        stderr.contains("torque.npy") && stderr.contains("truncated"),
        "{stderr}"
    );
    Ok(())
}

/// A tiny simulated beach log with small camera frames (96x72 stereo, 48x36
/// belly) and range from the error model (every pixel a point or not by
/// the model; matching needs wider images).
fn camera_log(dir: &Path) -> TestResult {
    let mut s = terra_sim::Scenario::builtin("beach")?;
    s.drive.distance_m = 0.1;
    s.cameras.enabled = true;
    s.cameras.range = terra_sim::RangeSource::Model;
    s.cameras.stereo_width_px = 96;
    s.cameras.stereo_height_px = 72;
    s.cameras.belly_width_px = 48;
    s.cameras.belly_height_px = 36;
    s.cameras.belly_rate_hz = 0.5;
    terra_sim::simulate(&s, 4)?.write(dir)?;
    Ok(())
}

#[test]
fn info_lists_camera_streams() -> TestResult {
    let tmp = tempfile::tempdir()?;
    camera_log(tmp.path())?;
    let log = terra_log::read_sensor_log(tmp.path())?;
    let stereo_times = log.stereo_frames.clone().ok_or("stereo frames")?;
    let belly_times = log.belly_frames.clone().ok_or("belly frames")?;
    assert!(stereo_times.len() >= 2, "{}", stereo_times.len());
    // Frame 1 loses all its range (as in a frame looking at the sky).
    let mut frame = terra_log::read_stereo_frame(tmp.path(), &log.manifest, 1)?;
    frame.points_in_camera_m.fill(f32::NAN);
    terra_log::write_stereo_frame(tmp.path(), &log.manifest, 1, &frame)?;

    let out = log_info(tmp.path(), true)?;
    success_stdout(&out)?;
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let cams = v["cameras"].as_array().ok_or("cameras")?;
    assert_eq!(cams.len(), 2);
    let stereo = cams
        .iter()
        .find(|c| c["camera"] == "stereo_left")
        .ok_or("stereo")?;
    assert_eq!(stereo["frames"], stereo_times.len());
    assert_eq!(stereo["width_px"], 96);
    assert_eq!(stereo["height_px"], 72);
    assert_eq!(stereo["frames_without_range"], 1);
    assert_eq!(stereo["frames_unreadable"], 0);
    // Every 20th stereo frame has a class image: frame 0 only.
    assert_eq!(stereo["truth_class_images"], 1);
    let rate = stereo["measured_rate_hz"].as_f64().ok_or("rate")?;
    assert!((rate - 0.66).abs() < 0.05, "{rate}");
    let fraction = stereo["mean_valid_range_fraction"]
        .as_f64()
        .ok_or("fraction")?;
    assert!(fraction > 0.0 && fraction < 1.0, "{fraction}");
    let belly = cams
        .iter()
        .find(|c| c["camera"] == "belly")
        .ok_or("belly")?;
    assert_eq!(belly["frames"], belly_times.len());
    assert!(belly["frames_without_range"].is_null());
    assert!(belly["truth_class_images"].is_null());

    // Without the truth folder the class images are not mentioned; a broken
    // belly PNG is reported, not fatal.
    std::fs::remove_dir_all(tmp.path().join("truth"))?;
    std::fs::write(tmp.path().join("belly").join("000000.png"), b"not a png")?;
    let out = log_info(tmp.path(), false)?;
    let text = success_stdout(&out)?;
    assert!(
        text.contains("stereo_left") && text.contains("96x72"),
        "{text}"
    );
    assert!(
        text.contains("1 of") && text.contains("without valid range"),
        "{text}"
    );
    assert!(!text.contains("class image"), "{text}");
    assert!(
        text.contains("UNREADABLE: 1 frames") && text.contains("000000.png"),
        "{text}"
    );
    Ok(())
}
