//! Camera frames in the log: round trip and bad input.

use ndarray::Array3;
use terra_core::Timestamp;
use terra_log::*;

fn camera_info(name: &str, folder: &str, w: u32, h: u32) -> CameraInfo {
    sample::camera_info(name, folder, w, h)
}

fn log_with_cameras() -> SensorLog {
    let span = TimeSpan {
        start: Timestamp::ZERO,
        end: Timestamp::from_secs_f64(3.0),
    };
    let mut m = Manifest::new(Platform::Rover, "cam", 1, RoverGeometry::tortoise(), span);
    m.cameras = vec![
        camera_info(STEREO_CAMERA, "stereo", 8, 6),
        camera_info(BELLY_CAMERA, "belly", 4, 3),
    ];
    let mut log = SensorLog::new(m);
    log.stereo_frames = Some(vec![Timestamp::ZERO, Timestamp::from_secs_f64(1.5)]);
    log.belly_frames = Some(vec![Timestamp::from_secs_f64(0.5)]);
    log
}

fn stereo_frame(seed: u8) -> StereoFrame {
    StereoFrame {
        left_rgb: Array3::from_shape_fn((6, 8, 3), |(r, c, k)| {
            seed.wrapping_add((r * 40 + c * 5 + k) as u8)
        }),
        points_in_camera_m: Array3::from_shape_fn((6, 8, 3), |(r, c, k)| {
            if r == 0 {
                f32::NAN
            } else {
                (r * 8 + c) as f32 * 0.1 + k as f32
            }
        }),
    }
}

fn bits(f: &StereoFrame) -> Vec<u32> {
    f.points_in_camera_m.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn frames_round_trip_and_bytes_are_deterministic() -> Result<(), Box<dyn std::error::Error>> {
    let log = log_with_cameras();
    let dirs = [tempfile::tempdir()?, tempfile::tempdir()?];
    for dir in &dirs {
        write_sensor_log(dir.path(), &log)?;
        for k in 0..2 {
            write_stereo_frame(dir.path(), &log.manifest, k, &stereo_frame(k as u8))?;
        }
        let belly = Array3::from_elem((3, 4, 3), 77u8);
        write_belly_frame(dir.path(), &log.manifest, 0, &belly)?;
    }
    let back = read_sensor_log(dirs[0].path())?;
    assert_eq!(back, log);
    for k in 0..2 {
        let f = read_stereo_frame(dirs[0].path(), &back.manifest, k)?;
        assert_eq!(f.left_rgb, stereo_frame(k as u8).left_rgb);
        assert_eq!(bits(&f), bits(&stereo_frame(k as u8)));
        assert!(!f.has_range(0, 0) && f.has_range(1, 0));
    }
    assert_eq!(
        read_belly_frame(dirs[0].path(), &back.manifest, 0)?,
        Array3::from_elem((3, 4, 3), 77u8)
    );
    for f in [
        "manifest.json",
        "stereo/frames.npy",
        "stereo/000001_left.png",
        "stereo/000001_range.npy",
        "belly/000000.png",
    ] {
        assert_eq!(
            std::fs::read(dirs[0].path().join(f))?,
            std::fs::read(dirs[1].path().join(f))?,
            "{f}"
        );
    }
    // The transform survives the trip through an isometry.
    let iso = back.manifest.cameras[0].body_from_camera.to_isometry();
    let again = RigidTransform::from_isometry(&iso);
    for (a, b) in again
        .rotation_wxyz
        .iter()
        .zip(log.manifest.cameras[0].body_from_camera.rotation_wxyz)
    {
        assert!((a - b).abs() < 1e-12);
    }
    Ok(())
}

#[test]
fn wrong_png_size_or_depth_is_an_error_naming_the_file() -> Result<(), Box<dyn std::error::Error>> {
    let log = log_with_cameras();
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    write_stereo_frame(dir.path(), &log.manifest, 0, &stereo_frame(0))?;
    let left = dir.path().join("stereo/000000_left.png");
    // Wrong size: a valid 5x5 RGB PNG.
    let small = terra_log::camera::encode_png_rgb(&left, &Array3::zeros((5, 5, 3)))?;
    std::fs::write(&left, small)?;
    let err = read_stereo_frame(dir.path(), &log.manifest, 0)
        .err()
        .ok_or("accepted a 5x5 PNG")?;
    assert!(matches!(err, LogError::Shape { .. }), "{err}");
    assert!(err.to_string().contains("000000_left.png"), "{err}");
    // Wrong depth: a 16-bit gray PNG of the right size.
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(8, 6);
    img.save(&left)?;
    let err = read_stereo_frame(dir.path(), &log.manifest, 0)
        .err()
        .ok_or("accepted a 16-bit PNG")?;
    assert!(err.to_string().contains("8-bit RGB"), "{err}");
    // Not a PNG at all.
    std::fs::write(&left, b"hello")?;
    let err = read_stereo_frame(dir.path(), &log.manifest, 0)
        .err()
        .ok_or("accepted text")?;
    assert!(err.to_string().contains("not a valid PNG"), "{err}");
    // Range of the wrong shape.
    write_stereo_frame(dir.path(), &log.manifest, 0, &stereo_frame(0))?;
    let wrong = StereoFrame {
        left_rgb: Array3::zeros((6, 8, 3)),
        points_in_camera_m: Array3::zeros((6, 7, 3)),
    };
    assert!(write_stereo_frame(dir.path(), &log.manifest, 1, &wrong).is_err());
    // Missing frame.
    let err = read_stereo_frame(dir.path(), &log.manifest, 5)
        .err()
        .ok_or("read a missing frame")?;
    assert!(matches!(err, LogError::Missing { .. }), "{err}");
    Ok(())
}

#[test]
fn camera_manifest_rules() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    // Frames without a camera entry.
    let mut log = log_with_cameras();
    log.manifest.cameras.truncate(1);
    assert!(write_sensor_log(dir.path(), &log).is_err());
    // Camera entry without frames.
    let mut log = log_with_cameras();
    log.stereo_frames = None;
    assert!(write_sensor_log(dir.path(), &log).is_err());
    // Non-increasing frame times.
    let mut log = log_with_cameras();
    log.stereo_frames = Some(vec![
        Timestamp::from_secs_f64(1.0),
        Timestamp::from_secs_f64(1.0),
    ]);
    let err = write_sensor_log(dir.path(), &log)
        .err()
        .ok_or("accepted repeated frame times")?;
    assert!(err.path().ends_with("frames.npy"), "{err}");
    assert!(err.to_string().contains("row 1: time stamp"), "{err}");
    // Not a unit quaternion.
    let mut log = log_with_cameras();
    log.manifest.cameras[0].body_from_camera.rotation_wxyz = [1.0, 1.0, 0.0, 0.0];
    let err = write_sensor_log(dir.path(), &log)
        .err()
        .ok_or("accepted a bad quaternion")?;
    assert!(err.to_string().contains("unit quaternion"), "{err}");
    Ok(())
}

#[test]
fn bad_range_files_are_errors_naming_the_file() -> Result<(), Box<dyn std::error::Error>> {
    let log = log_with_cameras();
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    write_stereo_frame(dir.path(), &log.manifest, 0, &stereo_frame(0))?;
    let range = dir.path().join("stereo/000000_range.npy");
    let expect_error = |what: &str| -> Result<String, Box<dyn std::error::Error>> {
        let err = read_stereo_frame(dir.path(), &log.manifest, 0)
            .err()
            .ok_or(format!("accepted {what}"))?;
        let text = err.to_string();
        assert!(text.contains("000000_range.npy"), "{what}: {text}");
        Ok(text)
    };
    // Two coordinates per pixel instead of three.
    ndarray_npy::write_npy(&range, &Array3::<f32>::zeros((6, 8, 2)))?;
    expect_error("(6, 8, 2) points")?;
    // The wrong image size.
    ndarray_npy::write_npy(&range, &Array3::<f32>::zeros((6, 7, 3)))?;
    expect_error("a 6x7 range image")?;
    // float64 instead of float32.
    ndarray_npy::write_npy(&range, &Array3::<f64>::zeros((6, 8, 3)))?;
    expect_error("float64 points")?;
    // A truncated file.
    write_stereo_frame(dir.path(), &log.manifest, 0, &stereo_frame(0))?;
    let bytes = std::fs::read(&range)?;
    std::fs::write(&range, &bytes[..bytes.len() - 7])?;
    expect_error("a truncated file")?;
    // No valid range at all is not an error: every pixel reads as "no range".
    let mut empty = stereo_frame(0);
    empty.points_in_camera_m.fill(f32::NAN);
    write_stereo_frame(dir.path(), &log.manifest, 0, &empty)?;
    let back = read_stereo_frame(dir.path(), &log.manifest, 0)?;
    assert!((0..6).all(|r| (0..8).all(|c| !back.has_range(r, c))));
    Ok(())
}

#[test]
fn stereo_pairs_need_a_baseline_and_round_trip_as_version_3()
-> Result<(), Box<dyn std::error::Error>> {
    let log = log_with_cameras();
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    let right = Array3::from_shape_fn((6, 8, 3), |(r, c, k)| (r * 40 + c * 3 + k) as u8);
    // Without a baseline the log cannot say where the right camera is.
    let err = write_stereo_right(dir.path(), &log.manifest, 0, &right)
        .err()
        .ok_or("a right image without a baseline")?;
    assert!(err.to_string().contains("stereo_baseline_m"), "{err}");

    let mut log = log_with_cameras();
    log.manifest.cameras[0].stereo_baseline_m = Some(0.19);
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    let back = read_sensor_log(dir.path())?;
    assert_eq!(back.manifest.version, 3);
    assert_eq!(back.manifest.cameras[0].stereo_baseline_m, Some(0.19));
    // A pair without range.
    let left = stereo_frame(0).left_rgb;
    write_stereo_frame(dir.path(), &back.manifest, 0, &stereo_frame(0))?;
    std::fs::remove_file(terra_log::camera::stereo_range_path(dir.path(), 0))?;
    write_stereo_right(dir.path(), &back.manifest, 0, &right)?;
    let pair = read_stereo_pair(dir.path(), &back.manifest, 0)?;
    assert_eq!(pair.left_rgb, left);
    assert_eq!(pair.right_rgb.as_ref(), Some(&right));
    assert!(pair.points_in_camera_m.is_none());
    // The range-only reader says the range is missing.
    assert!(read_stereo_frame(dir.path(), &back.manifest, 0).is_err());
    // A wrong-size right image is an error naming it.
    write_stereo_right(dir.path(), &back.manifest, 1, &right)?;
    let path = terra_log::camera::stereo_right_path(dir.path(), 1);
    std::fs::write(
        &path,
        terra_log::camera::encode_png_rgb(&path, &Array3::zeros((5, 5, 3)))?,
    )?;
    write_stereo_frame(dir.path(), &back.manifest, 1, &stereo_frame(1))?;
    let err = read_stereo_pair(dir.path(), &back.manifest, 1)
        .err()
        .ok_or("a 5x5 right image")?;
    assert!(err.to_string().contains("000001_right.png"), "{err}");
    // A baseline must be positive.
    let mut bad = log_with_cameras();
    bad.manifest.cameras[0].stereo_baseline_m = Some(-1.0);
    let dir = tempfile::tempdir()?;
    assert!(write_sensor_log(dir.path(), &bad).is_err());
    Ok(())
}

/// Regression (issue 16 fuzzing): a corrupt camera height in the manifest
/// gave a size error naming only the frame; it names the manifest too.
#[test]
fn frame_size_mismatch_names_the_manifest() -> Result<(), Box<dyn std::error::Error>> {
    let mut log = log_with_cameras();
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &log)?;
    write_stereo_frame(dir.path(), &log.manifest, 0, &stereo_frame(0))?;
    write_belly_frame(
        dir.path(),
        &log.manifest,
        0,
        &Array3::from_elem((3, 4, 3), 7u8),
    )?;
    log.manifest.cameras[0].height_px = 2_147_483_648;
    log.manifest.cameras[1].height_px = 5;
    let manifest = dir.path().join(MANIFEST_FILE).display().to_string();
    for err in [
        read_stereo_frame(dir.path(), &log.manifest, 0).err(),
        read_stereo_pair(dir.path(), &log.manifest, 0).err(),
        read_belly_frame(dir.path(), &log.manifest, 0).err(),
    ] {
        let shown = err.map(|e| e.to_string()).unwrap_or_default();
        assert!(shown.contains(&manifest), "{shown}");
    }
    Ok(())
}
