#![allow(clippy::unwrap_used)]
//! MCAP in and out, checked against the official Python packages: the
//! fixtures were written by `tools/mcap_check.py fixtures` (mcap +
//! mcap-ros2-support encode the ROS 2 messages), and bags we write are
//! decoded by the same packages when they are installed.

use std::path::{Path, PathBuf};

use terra_ros::msgs::{Header, JointState, MsgType};
use terra_ros::{BagWriter, Compression, McapMapping, RosError, export_log, import_bag};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn expected() -> serde_json::Value {
    let text = std::fs::read_to_string(fixtures().join("expected.json")).expect("expected.json");
    serde_json::from_str(&text).expect("json")
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().expect("number")
}

fn mapping() -> McapMapping {
    McapMapping::from_file(&fixtures().join("robot.toml")).expect("mapping")
}

#[test]
fn python_written_fixtures_import() {
    let exp = expected();
    for name in [
        "robot_unchunked.mcap",
        "robot_zstd.mcap",
        "robot_lz4_cloud.mcap",
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("log");
        let report = import_bag(&fixtures().join(name), &mapping(), &out).expect(name);
        assert_eq!(
            report.ignored.get("/diagnostics"),
            Some(&1),
            "{name}: {report}"
        );
        assert_eq!(
            report.stereo_frames as u64,
            exp["frames"].as_u64().unwrap(),
            "{name}"
        );
        let log = terra_log::read_sensor_log(&out).expect("imported log reads back");
        let torque = log.torque.as_ref().unwrap();
        assert_eq!(torque.len() as u64, exp["joint_states"].as_u64().unwrap());
        assert_eq!(torque[10].torque_nm, f(&exp["torque_nm_at_10"]));
        let enc = log.wheel_encoders.as_ref().unwrap();
        assert_eq!(enc[10].angle_rad[0], f(&exp["encoder_fl_at_10"]));
        let odo = log.odometry.as_ref().unwrap();
        assert_eq!(odo.len() as u64, exp["odometry"].as_u64().unwrap());
        let o = &exp["odometry_at_20"];
        assert!((odo[20].t.as_secs_f64() - f(&o["t_s"])).abs() < 1e-9);
        assert_eq!(odo[20].pose.position_m[0], f(&o["x_m"]));
        // REP 103 y left becomes terralearn y right; yaw changes sign.
        assert_eq!(odo[20].pose.position_m[1], f(&o["y_m"]));
        assert!((odo[20].pose.yaw_rad - f(&o["yaw_rad"])).abs() < 1e-12);
        let imu = log.vibration_channels.as_ref().unwrap();
        assert_eq!(imu.times.len() as u64, exp["imu"].as_u64().unwrap());
        assert_eq!(imu.values[7 * 3 + 2], f(&exp["accel_z_at_7"]));
        let cam = log
            .manifest
            .cameras
            .iter()
            .find(|c| c.name == "stereo_left")
            .unwrap();
        assert!((cam.stereo_baseline_m.unwrap() - f(&exp["baseline_m"])).abs() < 1e-12);
        assert!((cam.rate_hz - 2.0).abs() < 1e-9);
        let frames = log.stereo_frames.as_ref().unwrap();
        let e5 = &exp["frame_5"];
        assert!((frames[5].as_secs_f64() - f(&e5["t_s"])).abs() < 1e-9);
        let pair = terra_log::read_stereo_pair(&out, &log.manifest, 5).unwrap();
        let rgb: Vec<u64> = (0..3)
            .map(|c| u64::from(pair.left_rgb[[3, 4, c]]))
            .collect();
        let want: Vec<u64> = e5["rgb_at_3_4"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(rgb, want, "{name}");
        // The right image was bgr8: it comes back as RGB, equal to the left.
        assert_eq!(pair.right_rgb.as_ref().unwrap(), &pair.left_rgb);
        let pts = pair.points_in_camera_m.unwrap();
        for (c, w) in e5["point_at_10_7"].as_array().unwrap().iter().enumerate() {
            assert!(
                (f64::from(pts[[10, 7, c]]) - f(w)).abs() < 1e-5,
                "{name} point {c}"
            );
        }
        assert!(
            pts[[0, 0, 2]].is_nan(),
            "{name}: a NaN depth stays no range"
        );
    }
}

#[test]
fn summary_lists_topics_types_and_rates() {
    let s = terra_ros::summarize(&fixtures().join("robot_zstd.mcap")).unwrap();
    let js = &s.topics["/joint_states"];
    assert_eq!(js.channel.schema_name, "sensor_msgs/msg/JointState");
    assert_eq!(js.count, 200);
    assert!((js.rate_hz().unwrap() - 50.0).abs() < 1e-6);
    let text = s.to_string();
    assert!(
        text.contains("/camera/depth") && text.contains("sensor_msgs/msg/Image"),
        "{text}"
    );
}

fn assert_err_contains(r: Result<terra_ros::ImportReport, RosError>, parts: &[&str]) {
    let e = r.expect_err("should fail").to_string();
    for p in parts {
        assert!(e.contains(p), "error {e:?} lacks {p:?}");
    }
}

#[test]
fn truncated_and_corrupt_bags_are_clear_errors() {
    let src = std::fs::read(fixtures().join("robot_zstd.mcap")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("cut.mcap");
    for cut in [
        0,
        7,
        8,
        100,
        src.len() / 3,
        src.len() / 2,
        src.len() - 9,
        src.len() - 1,
    ] {
        std::fs::write(&bag, &src[..cut]).unwrap();
        assert_err_contains(
            import_bag(&bag, &mapping(), &dir.path().join("out")),
            &["cut.mcap"],
        );
        assert!(terra_ros::summarize(&bag).is_err(), "cut at {cut}");
    }
    // A flipped byte inside the first chunk's compressed data: bad CRC (or
    // a zstd error), never a panic.
    let mut bad = src.clone();
    bad[2000] ^= 0x55;
    std::fs::write(&bag, &bad).unwrap();
    assert_err_contains(
        import_bag(&bag, &mapping(), &dir.path().join("out")),
        &["cut.mcap", "MCAP"],
    );
    // An interrupted import leaves no manifest.
    assert!(!dir.path().join("out/manifest.json").exists());
}

/// A length prefix that claims more than its record holds is an error
/// naming the field, found before anything is reserved for it (the fuzz
/// harness found a channel topic length of 2^32 - 1 reserving 4 GiB).
#[test]
fn length_prefixes_beyond_their_record_are_errors() {
    let src = std::fs::read(fixtures().join("robot_unchunked.mcap")).unwrap();
    // Top-level records after the 8-byte magic: opcode, u64 length, body.
    let mut at = 8;
    let mut channel = None;
    while at + 9 <= src.len() {
        let len = u64::from_le_bytes(src[at + 1..at + 9].try_into().unwrap()) as usize;
        if src[at] == 0x04 {
            channel = Some(at + 9);
            break;
        }
        at += 9 + len;
    }
    let body = channel.expect("the fixture has a top-level channel record");
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("long.mcap");
    for (offset, field) in [(4, "channel topic"), (0, "channel and schema id")] {
        let mut bad = src.clone();
        if offset == 4 {
            bad[body + 4..body + 8].copy_from_slice(&u32::MAX.to_le_bytes());
        } else {
            // The record's own length cut to 1 byte: its body is too short.
            bad[body - 8..body].copy_from_slice(&1u64.to_le_bytes());
        }
        std::fs::write(&bag, &bad).unwrap();
        let e = terra_ros::summarize(&bag).expect_err("corrupt").to_string();
        assert!(e.contains("long.mcap"), "{e}");
        if offset == 4 {
            assert!(e.contains(field) && e.contains("record 0x04"), "{e}");
        }
    }
}

#[test]
fn mapped_topic_problems_name_the_topic() {
    let dir = tempfile::tempdir().unwrap();
    let bag = fixtures().join("robot_unchunked.mcap");
    let out = dir.path().join("out");
    let text = std::fs::read_to_string(fixtures().join("robot.toml")).unwrap();
    let m = |t: String| McapMapping::from_toml(&t, Path::new("m.toml")).unwrap();
    // Missing topic.
    let missing = m(text.replace("topic = \"/odom\"", "topic = \"/odometry/filtered\""));
    assert_err_contains(
        import_bag(&bag, &missing, &out),
        &["/odometry/filtered", "no messages"],
    );
    // A topic of the wrong type on a stream.
    let wrong = m(text.replace("topic = \"/odom\"", "topic = \"/imu/data\""));
    assert_err_contains(
        import_bag(&bag, &wrong, &out),
        &["/imu/data", "sensor_msgs/msg/Imu", "nav_msgs/msg/Odometry"],
    );
    // A joint that is not in the messages.
    let joint = m(text.replace(
        "torque_joint = \"front_right_wheel\"",
        "torque_joint = \"fr\"",
    ));
    assert_err_contains(
        import_bag(&bag, &joint, &out),
        &["/joint_states", "message 0", "\"fr\""],
    );
    // Unknown keys in the mapping.
    let e = McapMapping::from_toml(
        &format!("{text}\n[odometry2]\ntopic = \"x\"\n"),
        Path::new("m.toml"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("m.toml"), "{e}");
}

fn joint_state(t_ns: i64) -> Vec<u8> {
    let js = JointState {
        header: Header {
            stamp_ns: t_ns,
            frame_id: "base_link".into(),
        },
        name: vec!["w".into()],
        effort: vec![1.0],
        ..JointState::default()
    };
    terra_ros::export::encode(|w| js.write(w))
}

#[test]
fn out_of_order_stamps_and_unsupported_encodings() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("order.mcap");
    let mut w = BagWriter::create(&bag, Compression::None).unwrap();
    for (k, t) in [0i64, 10_000_000, 20_000_000, 15_000_000]
        .into_iter()
        .enumerate()
    {
        w.write(
            "/js",
            MsgType::JointState,
            1_000 + k as i64,
            &joint_state(t),
        )
        .unwrap();
    }
    w.finish().unwrap();
    let mapping = McapMapping::from_toml(
        "[rover]\nname = \"r\"\nwheel_radius_m = 0.1\nwheel_width_m = 0.05\ngrouser_count = 0\n\
         grouser_height_m = 0.0\nwheelbase_m = 0.5\ntrack_m = 0.5\nmass_kg = 10.0\n\
         static_wheel_load_n = [25.0, 25.0, 25.0, 25.0]\n[[joints]]\ntopic = \"/js\"\ntorque_joint = \"w\"\n",
        Path::new("m.toml"),
    )
    .unwrap();
    assert_err_contains(
        import_bag(&bag, &mapping, &dir.path().join("o")),
        &["/js", "message 3", "out of order"],
    );

    // An image in an encoding we do not read names it.
    let bag = dir.path().join("yuv.mcap");
    let mut w = BagWriter::create(&bag, Compression::Zstd).unwrap();
    let data = vec![0u8; 8];
    let img = terra_ros::msgs::Image {
        header: Header {
            stamp_ns: 5,
            frame_id: "cam".into(),
        },
        height: 2,
        width: 2,
        encoding: "yuv422".into(),
        is_bigendian: 0,
        step: 4,
        data: &data,
    };
    w.write(
        "/img",
        MsgType::Image,
        5,
        &terra_ros::export::encode(|x| img.write(x)),
    )
    .unwrap();
    w.finish().unwrap();
    let mapping = McapMapping::from_toml(
        "[stereo]\nimage = \"/img\"\ninfo = \"/info\"\nrange = \"/depth\"\n",
        Path::new("m.toml"),
    )
    .unwrap();
    assert_err_contains(
        import_bag(&bag, &mapping, &dir.path().join("o")),
        &["/img", "message 0", "yuv422"],
    );
}

fn python_mcap() -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import mcap, mcap_ros2, numpy, cv2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!(
            "SKIP: python3 with mcap, mcap-ros2-support, numpy and opencv-python-headless is not \
             installed (pip install mcap mcap-ros2-support); the Python cross-check did not run"
        );
    }
    ok
}

#[test]
fn our_bags_decode_with_the_official_python_reader() {
    let dir = tempfile::tempdir().unwrap();
    let log_dir = dir.path().join("log");
    terra_log::write_sensor_log(&log_dir, &terra_log::sample::rover_log(20.0)).unwrap();
    let bag = dir.path().join("log.mcap");
    let report = export_log(&log_dir, &bag, Compression::Lz4).unwrap();
    assert_eq!(report.inexact_orientations, 0, "{report:?}");
    // And back: the same streams, bit for bit.
    let back = dir.path().join("back");
    import_bag(&bag, &McapMapping::terralearn(), &back).unwrap();
    let (a, b) = (
        terra_log::read_sensor_log(&log_dir).unwrap(),
        terra_log::read_sensor_log(&back).unwrap(),
    );
    assert_eq!(a, b);
    if !python_mcap() {
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/mcap_check.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg("verify-log")
        .arg(&bag)
        .arg(&log_dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("odometry:") && text.contains("match"),
        "{text}"
    );
}
