//! `terralearn view` end to end: simulate a tiny beach with small camera
//! frames, then view a frame; bad frame index and camera-less logs are errors.

mod common;
use common::{BIN, TestResult, assert_fails_with, builtin_toml, failure_stderr, success_stdout};

use std::process::Command;

/// The built-in beach, 10 cm of driving, 96x72 stereo and 48x36 belly
/// frames, range from the error model (matching needs an image wider than
/// its 96 disparities).
fn tiny_beach_toml(cameras: bool) -> String {
    let beach = builtin_toml("beach");
    beach
        .replace("distance_m = 10.0", "distance_m = 0.1")
        .replace("range = \"matched\"", "range = \"model\"")
        .replace(
            "[cameras]\nenabled = true",
            &format!(
                "[cameras]\nenabled = {cameras}\nstereo_width_px = 96\nstereo_height_px = 72\n\
             belly_width_px = 48\nbelly_height_px = 36\nbelly_rate_hz = 0.5"
            ),
        )
}

fn simulate(dir: &std::path::Path, cameras: bool) -> TestResult {
    let scenario = dir.join(format!("tiny-{cameras}.toml"));
    std::fs::write(&scenario, tiny_beach_toml(cameras))?;
    let out = Command::new(BIN)
        .args(["simulate", "--quiet", "--seed", "2", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(dir.join(format!("log-{cameras}")))
        .output()?;
    success_stdout(&out)?;
    Ok(())
}

#[test]
fn view_writes_a_two_panel_png_and_json() -> TestResult {
    let tmp = tempfile::tempdir()?;
    simulate(tmp.path(), true)?;
    let png = tmp.path().join("view.png");
    let out = Command::new(BIN)
        .arg("view")
        .arg(tmp.path().join("log-true"))
        .args(["--frame", "1", "--out"])
        .arg(&png)
        .output()?;
    let text = success_stdout(&out)?;
    assert!(
        text.contains("view.png") && text.contains("with range"),
        "{text}"
    );
    let img = terra_log::camera::read_png_rgb(&png, None)?;
    assert_eq!(img.dim(), (72, 2 * 96, 3));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(png.with_extension("json"))?)?;
    assert_eq!(json["frame"], 1);
    assert!(
        json["valid_range_fraction"]
            .as_f64()
            .is_some_and(|f| (0.0..=1.0).contains(&f))
    );

    // A frame the log does not have.
    let out = Command::new(BIN)
        .arg("view")
        .arg(tmp.path().join("log-true"))
        .args(["--frame", "999"])
        .output()?;
    assert_fails_with(&out, "out of range");
    Ok(())
}

#[test]
fn view_of_a_log_without_cameras_says_what_to_do() -> TestResult {
    let tmp = tempfile::tempdir()?;
    simulate(tmp.path(), false)?;
    let out = Command::new(BIN)
        .arg("view")
        .arg(tmp.path().join("log-false"))
        .output()?;
    let err = failure_stderr(&out);
    assert!(
        err.contains("no stereo frames") && err.contains("enabled = true"),
        "{err}"
    );
    Ok(())
}

#[test]
fn view_of_a_frame_without_range_is_a_picture_not_a_failure() -> TestResult {
    let tmp = tempfile::tempdir()?;
    simulate(tmp.path(), true)?;
    let dir = tmp.path().join("log-true");
    let log = terra_log::read_sensor_log(&dir)?;
    let mut frame = terra_log::read_stereo_frame(&dir, &log.manifest, 0)?;
    frame.points_in_camera_m.fill(f32::NAN);
    terra_log::write_stereo_frame(&dir, &log.manifest, 0, &frame)?;
    let png = tmp.path().join("empty.png");
    let out = Command::new(BIN)
        .arg("view")
        .arg(&dir)
        .args(["--frame", "0", "--out"])
        .arg(&png)
        .output()?;
    let text = success_stdout(&out)?;
    assert!(text.contains("0.0 % of pixels with range"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(png.with_extension("json"))?)?;
    assert_eq!(json["valid_range_fraction"], 0.0);
    assert_eq!(json["patches_with_range"], 0);
    Ok(())
}
