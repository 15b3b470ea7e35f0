//! Small synthetic logs for tests, examples and downstream crates' unit
//! tests. They obey every rule of the format but carry **no physics**: use
//! `terra_sim` for realistic data.

use terra_core::{Timestamp, frames::Pose};

use crate::manifest::{
    BELLY_CAMERA_RATE_HZ, CameraInfo, Manifest, PROPRIO_RATE_HZ, Platform, RigidTransform,
    RoverGeometry, SensorInfo, StreamKind, TimeSpan,
};
use crate::streams::*;

/// Rover speed of the synthetic drive, m/s (thesis: 3 cm/s).
pub const SAMPLE_SPEED_M_S: f64 = 0.03;
/// Sample rate of the synthetic vibration; low to keep tests fast.
pub const SAMPLE_VIBRATION_RATE_HZ: u32 = 8_000;

fn times(rate_hz: f64, duration_s: f64) -> impl Iterator<Item = Timestamp> {
    let n = (duration_s * rate_hz).floor() as usize + 1;
    (0..n).map(move |k| Timestamp::from_secs_f64(k as f64 / rate_hz))
}

/// Whether the sample rover drives at `t` (no behavior interval, or a
/// `Drive` one, covers it).
pub fn is_driving(behavior: &[BehaviorInterval], t: Timestamp) -> bool {
    behavior
        .iter()
        .find(|b| b.start <= t && t < b.end)
        .is_none_or(|b| b.state == BehaviorState::Drive)
}

/// Distance the sample rover has driven by `t`, m: [`SAMPLE_SPEED_M_S`]
/// over the `Drive` intervals before `t`.
pub fn driven_m(behavior: &[BehaviorInterval], t: Timestamp) -> f64 {
    behavior
        .iter()
        .filter(|b| b.state == BehaviorState::Drive && b.start < t)
        .map(|b| crate::seconds_between(b.start, b.end.min(t)) * SAMPLE_SPEED_M_S)
        .sum()
}

/// A rover log of `duration_s` seconds with every rover stream: a straight
/// drive at 3 cm/s along world x, Stop-and-Spin behavior (10 s drive, 1 s
/// stop, 4 s spin), sinkage gaps every fifth camera frame. Its truth (a
/// sand/rock world) is `terra_truth::sample::rover_log`.
///
/// # Example
/// ```
/// let log = terra_log::sample::rover_log(20.0);
/// assert!(log.torque.as_ref().is_some_and(|t| t.len() > 500));
/// ```
pub fn rover_log(duration_s: f64) -> SensorLog {
    let duration_s = duration_s.max(1.0);
    let span = TimeSpan {
        start: Timestamp::ZERO,
        end: Timestamp::from_secs_f64(duration_s),
    };
    let mut rover = RoverGeometry::tortoise();
    rover.mass_kg = Some(12.0);
    rover.static_wheel_load_n = Some([29.4; 4]);
    let mut manifest = Manifest::new(Platform::Rover, "sample", 1, rover, span);
    let proprio = Some(PROPRIO_RATE_HZ);
    for kind in StreamKind::ALL {
        let rate = match kind {
            StreamKind::Vibration => Some(f64::from(SAMPLE_VIBRATION_RATE_HZ)),
            StreamKind::Behavior => None,
            StreamKind::SinkageAbs => Some(BELLY_CAMERA_RATE_HZ),
            StreamKind::DrawbarPull => continue,
            // The v2 streams of real robots are not part of the TORTOISE sample.
            k if k.min_version() > 1 => continue,
            _ => proprio,
        };
        let mut info = SensorInfo::new(kind, rate);
        if kind == StreamKind::Vibration {
            info.full_scale = Some(50.0);
            info.full_scale_unit = Some("m/s^2".to_owned());
        }
        manifest.sensors.push(info);
    }
    manifest
        .notes
        .push("synthetic sample log (terra_log::sample), no physics".to_owned());

    // Stop and Spin: 10 s drive, 1 s stop, 4 s spin (thesis Behavior 2).
    let mut behavior = Vec::new();
    let mut t0 = 0.0;
    'outer: loop {
        for (len_s, state, slip) in [
            (10.0, BehaviorState::Drive, 0.0),
            (1.0, BehaviorState::Stop, 0.0),
            (4.0, BehaviorState::Spin, 1.0),
        ] {
            let t1 = f64::min(t0 + len_s, duration_s);
            if t1 <= t0 {
                break 'outer;
            }
            behavior.push(BehaviorInterval {
                start: Timestamp::from_secs_f64(t0),
                end: Timestamp::from_secs_f64(t1),
                behavior: Behavior::StopAndSpin,
                state,
                commanded_slip: slip,
            });
            t0 = t1;
        }
    }
    let moving = |t: Timestamp| is_driving(&behavior, t);
    let x_at = |t: Timestamp| driven_m(&behavior, t);
    let wheel_r = 0.1;

    let mut log = SensorLog::new(manifest);
    let n_vib = (duration_s * f64::from(SAMPLE_VIBRATION_RATE_HZ)) as usize;
    log.vibration = Some(VibrationStream {
        sample_rate_hz: SAMPLE_VIBRATION_RATE_HZ,
        start: Timestamp::ZERO,
        full_scale: 50.0,
        full_scale_unit: "m/s^2".to_owned(),
        samples: (0..n_vib)
            .map(|k| ((k as f64 * 0.37).sin() * 8000.0) as i16)
            .collect::<Vec<_>>()
            .into(),
    });
    let ts: Vec<Timestamp> = times(PROPRIO_RATE_HZ, duration_s).collect();
    log.torque = Some(
        ts.iter()
            .map(|&t| TorqueSample {
                t,
                torque_nm: if moving(t) { 0.4 } else { 1.2 },
            })
            .collect(),
    );
    log.wheel_encoders = Some(
        ts.iter()
            .map(|&t| {
                let a = x_at(t) / wheel_r;
                EncoderSample {
                    t,
                    angle_rad: [a, a * 1.02, a, a],
                }
            })
            .collect(),
    );
    log.behavior = Some(behavior.clone());
    log.sinkage_abs = Some(
        times(BELLY_CAMERA_RATE_HZ, duration_s)
            .enumerate()
            .map(|(k, t)| AbsSinkageSample {
                t,
                sinkage_m: (k % 5 != 4).then_some(0.01),
            })
            .collect(),
    );
    log.sinkage_rel = Some(
        ts.iter()
            .map(|&t| SinkageSample {
                t,
                sinkage_m: 0.002,
            })
            .collect(),
    );
    log.tilt = Some(
        ts.iter()
            .map(|&t| TiltSample {
                t,
                pitch_rad: 0.01,
                roll_rad: -0.005,
            })
            .collect(),
    );
    log.odometry = Some(
        ts.iter()
            .map(|&t| PoseSample {
                t,
                pose: Pose::from_xyz_rpy([x_at(t) * 1.02, 0.0, 0.0], [0.0; 3]),
            })
            .collect(),
    );

    log
}

/// A small synthetic log of a real robot's kind (format v2): a three-axis
/// accelerometer at 100 Hz in `vibration_channels`, left/right motor torque
/// and rim speed at 6.5 Hz, and two terrain annotations (`"asphalt"` for the
/// first half, `"snow"` for the second). No physics: the accelerometer is a
/// tone whose frequency changes with the terrain, plus gravity on `z`.
///
/// ```
/// let log = terra_log::sample::channel_log(10.0);
/// assert_eq!(log.required_format_version(), 2);
/// assert_eq!(log.vibration_channels.as_ref().map(|c| c.channel_count()), Some(3));
/// ```
pub fn channel_log(duration_s: f64) -> SensorLog {
    use crate::{Channel, ChannelStream, TerrainAnnotation};
    let duration_s = duration_s.max(2.0);
    let span = TimeSpan {
        start: Timestamp::ZERO,
        end: Timestamp::from_secs_f64(duration_s),
    };
    let mut rover = RoverGeometry::tortoise();
    rover.name = "sample four-wheeled robot".to_owned();
    let mut manifest = Manifest::new(Platform::Rover, "sample-channels", 0, rover, span);
    let half = duration_s / 2.0;
    let mut accel = ChannelStream::new(vec![
        Channel::new("accel_x", "m/s^2"),
        Channel::new("accel_y", "m/s^2"),
        Channel::new("accel_z", "m/s^2"),
    ]);
    let imu_rate = 100.0;
    for k in 0..=((duration_s * imu_rate) as usize) {
        let t = k as f64 / imu_rate;
        let f = if t < half { 7.0 } else { 23.0 };
        let w = (2.0 * std::f64::consts::PI * f * t).sin();
        // Invariant: three values for three channels.
        let _ = accel.push(Timestamp::from_secs_f64(t), &[0.1 * w, 0.05 * w, 9.81 + w]);
    }
    let motor = |unit: &str| {
        ChannelStream::new(vec![
            Channel::new("left", unit),
            Channel::new("right", unit),
        ])
    };
    let (mut torque, mut speed) = (motor("N m"), motor("m/s"));
    let pro_rate = 6.5;
    for k in 0..=((duration_s * pro_rate) as usize) {
        let t = k as f64 / pro_rate;
        let tau = if t < half { 1.0 } else { 3.0 };
        let _ = torque.push(Timestamp::from_secs_f64(t), &[tau, tau * 1.1]);
        let _ = speed.push(Timestamp::from_secs_f64(t), &[0.3, 0.3]);
    }
    for (kind, rate, stream) in [
        (StreamKind::VibrationChannels, imu_rate, &accel),
        (StreamKind::WheelTorque, pro_rate, &torque),
        (StreamKind::WheelSpeed, pro_rate, &speed),
    ] {
        let mut info = SensorInfo::new(kind, Some(rate));
        info.channels = stream.channels.clone();
        manifest.sensors.push(info);
    }
    manifest
        .sensors
        .push(SensorInfo::new(StreamKind::TerrainLabels, None));
    manifest.version = 2;
    let mut log = SensorLog::new(manifest);
    log.vibration_channels = Some(accel);
    log.wheel_torque = Some(torque);
    log.wheel_speed = Some(speed);
    log.terrain_labels = Some(vec![
        TerrainAnnotation {
            start: Timestamp::ZERO,
            end: Timestamp::from_secs_f64(half),
            terrain: "asphalt".to_owned(),
        },
        TerrainAnnotation {
            start: Timestamp::from_secs_f64(half),
            end: Timestamp::from_secs_f64(duration_s),
            terrain: "snow".to_owned(),
        },
    ]);
    log
}

/// Every file below `dir` as `(path relative to dir, bytes)`, sorted by
/// path: what tests compare when they say "the same bytes". Unreadable
/// entries are skipped.
///
/// # Example
/// ```
/// let dir = tempfile::tempdir()?;
/// terra_log::write_sensor_log(dir.path(), &terra_log::sample::rover_log(1.0))?;
/// let files = terra_log::sample::folder_bytes(dir.path());
/// assert!(files.iter().any(|(name, _)| name == "manifest.json"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn folder_bytes(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(bytes) = std::fs::read(&p) {
                let name = p
                    .strip_prefix(dir)
                    .map_or_else(|_| p.display().to_string(), |r| r.display().to_string());
                out.push((name, bytes));
            }
        }
    }
    out.sort();
    out
}

/// A small pinhole camera entry of `w` x `h` pixels (focal length 50 px,
/// centred, 1 Hz, looking down and ahead from 0.8 m), no stereo baseline:
/// for tests that write frames.
///
/// ```
/// let c = terra_log::sample::camera_info(terra_log::STEREO_CAMERA, "stereo", 8, 6);
/// assert_eq!((c.width_px, c.height_px), (8, 6));
/// ```
pub fn camera_info(name: &str, folder: &str, w: u32, h: u32) -> CameraInfo {
    CameraInfo {
        name: name.to_owned(),
        folder: folder.to_owned(),
        rate_hz: 1.0,
        width_px: w,
        height_px: h,
        fx_px: 50.0,
        fy_px: 50.0,
        cx_px: (f64::from(w) - 1.0) / 2.0,
        cy_px: (f64::from(h) - 1.0) / 2.0,
        body_from_camera: RigidTransform {
            translation_m: [0.1, -0.095, -0.8],
            rotation_wxyz: [0.5, 0.5, 0.5, 0.5],
        },
        description: String::new(),
        stereo_baseline_m: None,
    }
}
