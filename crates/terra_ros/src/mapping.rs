//! The MCAP import mapping (TOML, docs/ros2-mcap.md): which topic feeds
//! which terralearn stream, joint names, camera mounting, rates and the
//! rover. Unknown keys are rejected; every stream is optional.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use terra_log::{RigidTransform, RoverGeometry};

use crate::error::RosError;

/// A topic feeding one stream.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicSpec {
    /// Topic name.
    pub topic: String,
    /// Nominal rate, Hz (default: the bag's manifest, else measured).
    #[serde(default)]
    pub rate_hz: Option<f64>,
}

/// The pose: `nav_msgs/msg/Odometry`, optionally with its exact Euler angles.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OdometrySpec {
    /// Topic name (`nav_msgs/msg/Odometry`, REP 103 frames).
    pub topic: String,
    /// `geometry_msgs/msg/Vector3Stamped` topic with (roll, pitch, yaw) in
    /// terralearn's convention at the same stamps, as terralearn writes
    /// them: used instead of converting the quaternion, so a round trip
    /// is exact. Real bags have none.
    #[serde(default)]
    pub angles_topic: Option<String>,
    /// Nominal rate, Hz.
    #[serde(default)]
    pub rate_hz: Option<f64>,
}

/// Joint states feeding torque (effort) and/or encoders (position).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Topic name (`sensor_msgs/msg/JointState`).
    pub topic: String,
    /// Joint whose effort is the instrumented wheel's torque, N m.
    #[serde(default)]
    pub torque_joint: Option<String>,
    /// Joints whose positions are the wheel angles, FL, FR, RL, RR (rad).
    #[serde(default)]
    pub wheel_joints: Option<[String; 4]>,
    /// Nominal rate, Hz.
    #[serde(default)]
    pub rate_hz: Option<f64>,
}

/// The contact microphone (`audio_common_msgs/msg/AudioDataStamped`, 16-bit
/// little-endian mono PCM).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AudioSpec {
    /// Topic name.
    pub topic: String,
    /// Sample rate, Hz (default: the bag's manifest).
    #[serde(default)]
    pub rate_hz: Option<u32>,
    /// Physical value of i16 full scale (default: the bag's manifest).
    #[serde(default)]
    pub full_scale: Option<f64>,
    /// Unit of `full_scale`.
    #[serde(default)]
    pub full_scale_unit: Option<String>,
}

/// A camera: image topic, its `CameraInfo`, and mounting.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Image topic (`sensor_msgs/msg/Image` rgb8/bgr8/mono8, or
    /// `CompressedImage` png/jpeg).
    pub image: String,
    /// `sensor_msgs/msg/CameraInfo` topic (intrinsics; the right camera's
    /// `p[3]` gives the baseline).
    pub info: String,
    /// Right image topic of a rectified pair (stereo only).
    #[serde(default)]
    pub right_image: Option<String>,
    /// Right `CameraInfo` topic.
    #[serde(default)]
    pub right_info: Option<String>,
    /// Range topic: organized `sensor_msgs/msg/PointCloud2` (x y z in the
    /// left optical frame) or a depth `Image` (`32FC1` m, `16UC1` mm).
    #[serde(default)]
    pub range: Option<String>,
    /// Camera in the terralearn body frame (x forward, y right, z down);
    /// default: the bag's manifest.
    #[serde(default)]
    pub body_from_camera: Option<RigidTransform>,
    /// Nominal frame rate, Hz (default: the bag's manifest, else measured).
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Largest difference between the stamps of a frame's images, s
    /// (default 0.005).
    #[serde(default)]
    pub sync_tolerance_s: Option<f64>,
}

/// Data set facts for the manifest's notes.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    /// Short name (becomes the scenario name of the log).
    pub name: String,
    /// Citation, licence.
    #[serde(default)]
    pub source: Option<String>,
}

/// The mapping file.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct McapMapping {
    /// Data set.
    #[serde(default)]
    pub dataset: Option<DatasetSpec>,
    /// Rover geometry (SI); default: the bag's manifest.
    #[serde(default)]
    pub rover: Option<RoverGeometry>,
    /// The pose.
    #[serde(default)]
    pub odometry: Option<OdometrySpec>,
    /// Wheel joints (`[[joints]]`, one table per topic).
    #[serde(default)]
    pub joints: Vec<JointSpec>,
    /// Tilt (pitch, roll): `sensor_msgs/msg/Imu` orientation, or
    /// `geometry_msgs/msg/Vector3Stamped` (x roll, y pitch, terralearn's
    /// convention, as terralearn writes it).
    #[serde(default)]
    pub tilt: Option<TopicSpec>,
    /// `std_msgs/msg/Float64` relative sinkage, m.
    #[serde(default)]
    pub sinkage_rel: Option<TopicSpec>,
    /// `std_msgs/msg/Float64` absolute sinkage, m (NaN = none).
    #[serde(default)]
    pub sinkage_abs: Option<TopicSpec>,
    /// `std_msgs/msg/Float64` drawbar pull, N.
    #[serde(default)]
    pub drawbar_pull: Option<TopicSpec>,
    /// `std_msgs/msg/String` commanded behavior intervals (JSON, as
    /// terralearn writes them).
    #[serde(default)]
    pub behavior: Option<TopicSpec>,
    /// Contact microphone.
    #[serde(default)]
    pub vibration: Option<AudioSpec>,
    /// `sensor_msgs/msg/Imu` linear acceleration → `vibration_channels`
    /// (accel_x, accel_y, accel_z, m/s², ROS body frame).
    #[serde(default)]
    pub imu_vibration: Option<TopicSpec>,
    /// Stereo camera (left = range reference).
    #[serde(default)]
    pub stereo: Option<CameraSpec>,
    /// Belly camera.
    #[serde(default)]
    pub belly: Option<CameraSpec>,
    /// Where the mapping came from (for errors).
    #[serde(skip)]
    pub path: PathBuf,
    /// Whether a mapped topic may be absent from the bag (only for the
    /// built-in [`McapMapping::terralearn`], whose bags carry the streams
    /// their log had; a user's mapping names topics that must be there).
    #[serde(skip)]
    pub missing_topics_ok: bool,
}

impl McapMapping {
    /// Parse a mapping; `path` names it in errors.
    ///
    /// # Errors
    /// [`RosError::Mapping`] naming the file: TOML syntax, unknown keys,
    /// invalid values.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, RosError> {
        let bad = |message: String| RosError::Mapping {
            path: path.to_owned(),
            message,
        };
        let mut m: McapMapping = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        m.path = path.to_owned();
        let rates = [
            ("odometry", m.odometry.as_ref().and_then(|s| s.rate_hz)),
            ("tilt", m.tilt.as_ref().and_then(|s| s.rate_hz)),
            (
                "sinkage_rel",
                m.sinkage_rel.as_ref().and_then(|s| s.rate_hz),
            ),
            (
                "sinkage_abs",
                m.sinkage_abs.as_ref().and_then(|s| s.rate_hz),
            ),
            (
                "imu_vibration",
                m.imu_vibration.as_ref().and_then(|s| s.rate_hz),
            ),
            ("stereo", m.stereo.as_ref().and_then(|s| s.rate_hz)),
            ("belly", m.belly.as_ref().and_then(|s| s.rate_hz)),
        ];
        for (name, rate) in rates {
            if let Some(r) = rate
                && !(r.is_finite() && r > 0.0)
            {
                return Err(bad(format!(
                    "{name}.rate_hz = {r}: must be positive and finite"
                )));
            }
        }
        if let Some(v) = &m.vibration {
            if v.rate_hz == Some(0) {
                return Err(bad("vibration.rate_hz must be positive".into()));
            }
            if let Some(fs) = v.full_scale
                && !(fs.is_finite() && fs > 0.0)
            {
                return Err(bad(format!(
                    "vibration.full_scale = {fs}: must be positive and finite"
                )));
            }
        }
        for j in &m.joints {
            if j.torque_joint.is_none() && j.wheel_joints.is_none() {
                return Err(bad(format!(
                    "joints {}: give torque_joint and/or wheel_joints",
                    j.topic
                )));
            }
            if let Some(r) = j.rate_hz
                && !(r.is_finite() && r > 0.0)
            {
                return Err(bad(format!(
                    "joints {}: rate_hz = {r}: must be positive and finite",
                    j.topic
                )));
            }
        }
        if m.joints.iter().filter(|j| j.torque_joint.is_some()).count() > 1
            || m.joints.iter().filter(|j| j.wheel_joints.is_some()).count() > 1
        {
            return Err(bad(
                "joints: torque_joint and wheel_joints may each be given once".into(),
            ));
        }
        for (name, cam) in [("stereo", &m.stereo), ("belly", &m.belly)] {
            if let Some(c) = cam {
                if let Some(t) = c.sync_tolerance_s
                    && !(t.is_finite() && t >= 0.0)
                {
                    return Err(bad(format!("{name}.sync_tolerance_s = {t}: must be >= 0")));
                }
                if name == "belly" && (c.right_image.is_some() || c.range.is_some()) {
                    return Err(bad(
                        "belly: right_image and range are for the stereo camera".into(),
                    ));
                }
                if name == "stereo" && c.range.is_none() && c.right_image.is_none() {
                    return Err(bad(
                        "stereo: give range (a point cloud or depth image) and/or right_image"
                            .into(),
                    ));
                }
                if c.right_image.is_some() != c.right_info.is_some() {
                    return Err(bad(format!(
                        "{name}: right_image and right_info go together"
                    )));
                }
            }
        }
        Ok(m)
    }

    /// Read and parse a mapping file.
    ///
    /// # Errors
    /// As [`McapMapping::from_toml`], or the file cannot be read.
    pub fn from_file(path: &Path) -> Result<Self, RosError> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::error::io_err(path, e))?;
        Self::from_toml(&text, path)
    }

    /// Every mapped topic.
    pub fn topics(&self) -> Vec<&str> {
        let mut t: Vec<&str> = Vec::new();
        if let Some(o) = &self.odometry {
            t.push(&o.topic);
            t.extend(o.angles_topic.as_deref());
        }
        for s in [
            &self.tilt,
            &self.sinkage_rel,
            &self.sinkage_abs,
            &self.drawbar_pull,
            &self.behavior,
            &self.imu_vibration,
        ]
        .into_iter()
        .flatten()
        {
            t.push(&s.topic);
        }
        for j in &self.joints {
            t.push(&j.topic);
        }
        if let Some(v) = &self.vibration {
            t.push(&v.topic);
        }
        for c in [&self.stereo, &self.belly].into_iter().flatten() {
            t.push(&c.image);
            t.push(&c.info);
            t.extend(c.right_image.as_deref());
            t.extend(c.right_info.as_deref());
            t.extend(c.range.as_deref());
        }
        t.sort_unstable();
        t.dedup();
        t
    }

    /// The mapping for bags terralearn writes (the topics of
    /// [`crate::export::topics`]; rover, rates and mounting from the bag's
    /// manifest).
    pub fn terralearn() -> Self {
        use crate::export::topics as tp;
        let topic = |t: &str| {
            Some(TopicSpec {
                topic: t.to_owned(),
                rate_hz: None,
            })
        };
        McapMapping {
            odometry: Some(OdometrySpec {
                topic: tp::ODOMETRY.to_owned(),
                angles_topic: Some(tp::ODOMETRY_ANGLES.to_owned()),
                rate_hz: None,
            }),
            joints: vec![
                JointSpec {
                    topic: tp::WHEEL_ENCODERS.to_owned(),
                    torque_joint: None,
                    wheel_joints: Some(tp::WHEEL_JOINTS.map(str::to_owned)),
                    rate_hz: None,
                },
                JointSpec {
                    topic: tp::TORQUE.to_owned(),
                    torque_joint: Some(tp::WHEEL_JOINTS[1].to_owned()),
                    wheel_joints: None,
                    rate_hz: None,
                },
            ],
            tilt: topic(tp::TILT),
            sinkage_rel: topic(tp::SINKAGE_REL),
            sinkage_abs: topic(tp::SINKAGE_ABS),
            drawbar_pull: topic(tp::DRAWBAR_PULL),
            behavior: topic(tp::BEHAVIOR),
            vibration: Some(AudioSpec {
                topic: tp::VIBRATION.to_owned(),
                rate_hz: None,
                full_scale: None,
                full_scale_unit: None,
            }),
            stereo: Some(CameraSpec {
                image: tp::STEREO_LEFT.to_owned(),
                info: tp::STEREO_LEFT_INFO.to_owned(),
                right_image: Some(tp::STEREO_RIGHT.to_owned()),
                right_info: Some(tp::STEREO_RIGHT_INFO.to_owned()),
                range: Some(tp::STEREO_POINTS.to_owned()),
                body_from_camera: None,
                rate_hz: None,
                sync_tolerance_s: None,
            }),
            belly: Some(CameraSpec {
                image: tp::BELLY.to_owned(),
                info: tp::BELLY_INFO.to_owned(),
                right_image: None,
                right_info: None,
                range: None,
                body_from_camera: None,
                rate_hz: None,
                sync_tolerance_s: None,
            }),
            path: PathBuf::from("(built-in terralearn mapping)"),
            missing_topics_ok: true,
            ..McapMapping::default()
        }
    }
}
