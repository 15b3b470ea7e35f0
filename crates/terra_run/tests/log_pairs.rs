//! A stereo rig's recording: frames logged as left/right pairs without
//! range (format v3) get their range by matching when read for the learner.

use terra_system::events::{FrameSource, LogFrames};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// A short mars log whose stereo frames were matched (`w` x `h` px,
/// `max_disparity` disparities), written to a temporary folder.
fn matched_log(
    distance_m: f64,
    (w, h): (u32, u32),
    max_disparity: usize,
) -> Result<tempfile::TempDir, Box<dyn std::error::Error>> {
    let mut s = terra_sim::Scenario::builtin("mars")?;
    s.drive.distance_m = distance_m;
    s.cameras.enabled = true;
    s.cameras.belly_rate_hz = 0.0;
    s.cameras.stereo_width_px = w;
    s.cameras.stereo_height_px = h;
    s.cameras.range = terra_sim::RangeSource::Matched;
    s.cameras.matcher.max_disparity = max_disparity;
    let sim = terra_sim::simulate(&s, 2)?;
    let dir = tempfile::tempdir()?;
    sim.write(dir.path())?;
    Ok(dir)
}

#[test]
fn pairs_without_range_are_matched_when_read() -> TestResult {
    let dir = matched_log(0.2, (240, 180), 48)?;
    let log = terra_log::read_sensor_log(dir.path())?;
    assert_eq!(
        log.manifest.version, 3,
        "a log with stereo pairs is format v3"
    );
    let with_range = LogFrames::new(dir.path(), &log.manifest).frame(0)?;
    // Drop every range file: what a rig that logs only the pair gives.
    for entry in std::fs::read_dir(dir.path().join("stereo"))? {
        let path = entry?.path();
        if path.to_string_lossy().ends_with("_range.npy") {
            std::fs::remove_file(path)?;
        }
    }
    let mut frames = LogFrames::new(dir.path(), &log.manifest);
    let f = frames.frame(0)?;
    assert_eq!(frames.matched_frames(), 1);
    assert_eq!(f.left_rgb, with_range.left_rgb);
    let valid = f
        .points_in_camera_m
        .iter()
        .filter(|v| v.is_finite())
        .count()
        / 3;
    assert!(valid > 240 * 180 / 10, "{valid} pixels with range");
    // Where both have range, the reader's match agrees with the logged one
    // (same matcher, a wider disparity range) nearly everywhere.
    let (mut both, mut close) = (0usize, 0usize);
    for (a, b) in f
        .points_in_camera_m
        .outer_iter()
        .flat_map(|r| r.outer_iter().map(|p| p[2]).collect::<Vec<_>>())
        .zip(
            with_range
                .points_in_camera_m
                .outer_iter()
                .flat_map(|r| r.outer_iter().map(|p| p[2]).collect::<Vec<_>>()),
        )
    {
        if a.is_finite() && b.is_finite() {
            both += 1;
            close += usize::from((a - b).abs() < 0.02 * b);
        }
    }
    assert!(
        both > 0 && close * 10 >= both * 9,
        "{close} of {both} agree"
    );
    // A pair frame missing its right image too is reported, naming a file.
    std::fs::remove_file(terra_log::camera::stereo_right_path(dir.path(), 1))?;
    let err = frames
        .frame(1)
        .err()
        .ok_or("frame 1 has neither range nor pair")?;
    assert!(err.message.contains("000001_range.npy"), "{err}");
    Ok(())
}

#[test]
fn a_baseline_needs_format_version_3() -> TestResult {
    let dir = matched_log(0.1, (96, 72), 32)?;
    let manifest = dir.path().join("manifest.json");
    let text = std::fs::read_to_string(&manifest)?;
    std::fs::write(&manifest, text.replace("\"version\": 3", "\"version\": 2"))?;
    let err = terra_log::read_sensor_log(dir.path())
        .err()
        .ok_or("a v2 manifest with a baseline is invalid")?;
    assert!(err.to_string().contains("format version 3"), "{err}");
    Ok(())
}
