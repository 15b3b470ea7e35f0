//! `manifest.json`: what a log is, who wrote it, which streams it holds.
//!
//! Every struct here rejects unknown JSON keys (`deny_unknown_fields`): a key
//! this reader does not know is either a typo or comes from a newer format
//! version, and both deserve an error rather than silent data loss. Optional
//! fields (reserved for later issues, e.g. [`Manifest::cameras`]) may be
//! absent. See docs/log-format.md.

use serde::{Deserialize, Serialize};
use terra_core::{TerrainClass, Timestamp};

use crate::secs;

/// The `format` string of a sensor-log manifest.
pub const FORMAT_NAME: &str = "terralearn-log";
/// The newest sensor-log format version this crate reads. Writers write the
/// oldest version that can hold the log ([`StreamKind::min_version`]): a log
/// with only the thesis's streams stays version 1, byte for byte.
pub const FORMAT_VERSION: u32 = 3;

/// Wheel order used by every per-wheel array: front-left, front-right,
/// rear-left, rear-right.
pub const WHEEL_ORDER: [&str; 4] = ["FL", "FR", "RL", "RR"];

/// Index of the right-front wheel (the instrumented one: torque, sinkage,
/// contact microphone, belly camera) in [`WHEEL_ORDER`].
pub const RIGHT_FRONT: usize = 1;

/// Wheel-centre positions in the rover body frame `[forward, right, down]`,
/// m, in [`WHEEL_ORDER`]: half a wheelbase ahead of or behind the body
/// origin, half a track to either side, at its height. The one rule for
/// where a wheel is, for the simulator and the learner alike.
///
/// ```
/// use terra_log::{RIGHT_FRONT, wheel_positions_in_rover_m};
/// assert_eq!(wheel_positions_in_rover_m(0.6, 0.4)[RIGHT_FRONT], [0.3, 0.2, 0.0]);
/// ```
pub fn wheel_positions_in_rover_m(wheelbase_m: f64, track_m: f64) -> [[f64; 3]; 4] {
    let (a, b) = (wheelbase_m / 2.0, track_m / 2.0);
    [[a, -b, 0.0], [a, b, 0.0], [-a, -b, 0.0], [-a, b, 0.0]]
}

/// The nominal rate of the 26.7 Hz TORTOISE control-computer streams
/// (torque, encoders, tilt, relative sinkage, odometry; thesis 2.2.2.2, 5.1.3).
pub const PROPRIO_RATE_HZ: f64 = 26.7;
/// Nominal contact-microphone sample rate (thesis 2.1.3).
pub const VIBRATION_RATE_HZ: u32 = 44_100;
/// Nominal belly-camera rate, hence of absolute sinkage (thesis 5.1.3, footnote 28).
pub const BELLY_CAMERA_RATE_HZ: f64 = 2.0;

/// Contents of `manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Format version; this crate reads versions `<=` [`FORMAT_VERSION`].
    pub version: u32,
    /// What recorded the log.
    pub platform: Platform,
    /// Scenario name (built-in name or scenario file stem).
    pub scenario: String,
    /// Seed of the simulation run (0 for real data).
    pub seed: u64,
    /// Rover (or testbed wheel) geometry.
    pub rover: RoverGeometry,
    /// Streams present in the sensor part, each at most once (conventionally
    /// in [`StreamKind`] order; any order is accepted).
    pub sensors: Vec<SensorInfo>,
    /// Frame conventions (fixed in v1; recorded for readers outside Rust).
    #[serde(default)]
    pub frames: Frames,
    /// Units (fixed SI in v1; recorded for readers outside Rust).
    #[serde(default)]
    pub units: Units,
    /// Time span covered by the streams; every sample lies inside it.
    pub time_span: TimeSpan,
    /// Free-form notes (simulator version, difficulty settings, ...).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Lab testbed only: the runs of the experiment, in time order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<TestbedRun>,
    /// Camera models and mounting (`stereo_left`, `belly`); empty for logs
    /// without cameras. See [`crate::camera`] for the frame files.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cameras: Vec<CameraInfo>,
}

impl Manifest {
    /// A manifest with the format fields, SI units and frames filled in and
    /// no sensors; the caller adds sensors, runs and notes.
    pub fn new(
        platform: Platform,
        scenario: impl Into<String>,
        seed: u64,
        rover: RoverGeometry,
        time_span: TimeSpan,
    ) -> Self {
        Manifest {
            format: FORMAT_NAME.to_owned(),
            version: 1,
            platform,
            scenario: scenario.into(),
            seed,
            rover,
            sensors: Vec::new(),
            frames: Frames::default(),
            units: Units::default(),
            time_span,
            notes: Vec::new(),
            runs: Vec::new(),
            cameras: Vec::new(),
        }
    }

    /// The sensor entry of `kind`, if the log has that stream.
    pub fn sensor(&self, kind: StreamKind) -> Option<&SensorInfo> {
        self.sensors.iter().find(|s| s.stream == kind)
    }
}

/// What recorded a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Platform {
    /// A four-wheeled rover (TORTOISE, App. A) driving over terrain.
    Rover,
    /// The single-wheel terramechanics testbed (App. C, 4.3.1).
    Testbed,
}

/// Rover geometry (thesis Appendix A). Lengths in metres, mass in kg, loads
/// in newtons. For the testbed only the wheel fields are meaningful and the
/// vehicle fields are `None`; per-run loads live in [`Manifest::runs`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoverGeometry {
    /// Vehicle name, e.g. `"TORTOISE"`.
    pub name: String,
    /// Wheel radius to the rim (without grousers), m.
    pub wheel_radius_m: f64,
    /// Wheel width, m.
    pub wheel_width_m: f64,
    /// Grousers per wheel.
    pub grouser_count: u32,
    /// Grouser height above the rim, m.
    pub grouser_height_m: f64,
    /// Front-to-rear axle distance, m.
    pub wheelbase_m: Option<f64>,
    /// Left-to-right wheel centre distance, m.
    pub track_m: Option<f64>,
    /// Total vehicle mass, kg.
    pub mass_kg: Option<f64>,
    /// Static vertical load per wheel on level ground, N, in [`WHEEL_ORDER`].
    pub static_wheel_load_n: Option<[f64; 4]>,
}

impl RoverGeometry {
    /// Centre of wheel `wheel` (index into [`WHEEL_ORDER`]) in the body
    /// frame, as [`wheel_positions_in_rover_m`]; `None` without a wheelbase
    /// and track, or for an index past the fourth wheel.
    pub fn wheel_in_rover_m(&self, wheel: usize) -> Option<[f64; 3]> {
        let p = wheel_positions_in_rover_m(self.wheelbase_m?, self.track_m?);
        p.get(wheel).copied()
    }

    /// TORTOISE's wheel and body dimensions (Table A-1): 20 cm diameter,
    /// 5.1 cm wide wheels with 20 grousers of 1.0 cm; 80 cm long and 50 cm
    /// wide overall, hence a wheelbase of 0.60 m and a track of 0.449 m
    /// (wheel centres). The thesis gives no mass: `mass_kg` and
    /// `static_wheel_load_n` are `None` here and filled in by the simulator.
    pub fn tortoise() -> Self {
        RoverGeometry {
            name: "TORTOISE".to_owned(),
            wheel_radius_m: 0.10,
            wheel_width_m: 0.051,
            grouser_count: 20,
            grouser_height_m: 0.010,
            wheelbase_m: Some(0.60),
            track_m: Some(0.449),
            mass_kg: None,
            static_wheel_load_n: None,
        }
    }
}

/// The streams a log can hold. The enum order is the order of
/// [`Manifest::sensors`] and of `terralearn log info`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum StreamKind {
    /// Contact microphone, right-front suspension strut (`vibration.wav`).
    Vibration,
    /// Right-front wheel torque (`torque.npy`).
    Torque,
    /// Wheel angles, all four wheels (`wheel_encoders.npy`).
    WheelEncoders,
    /// Commanded behavior states (`behavior.csv`).
    Behavior,
    /// Absolute right-front sinkage from the belly camera (`sinkage_abs.npy`).
    SinkageAbs,
    /// Relative right-front sinkage from suspension geometry (`sinkage_rel.npy`).
    SinkageRel,
    /// Body pitch and roll from the two-axis tilt sensor (`tilt.npy`).
    Tilt,
    /// The rover's own pose estimate (`odometry.npy`).
    Odometry,
    /// Testbed drawbar-pull force sensor (`drawbar_pull.npy`).
    DrawbarPull,
    /// Vibration at any rate with one or more named channels, e.g. IMU
    /// accelerometer axes (`vibration_channels.npy`; format v2).
    VibrationChannels,
    /// Torque per wheel or motor, N m, any rate (`wheel_torque.npy`; v2).
    WheelTorque,
    /// Rim speed per wheel or motor, m/s, any rate (`wheel_speed.npy`; v2).
    WheelSpeed,
    /// Terrain annotations (hand labels) per interval (`terrain_labels.csv`; v2).
    TerrainLabels,
}

impl StreamKind {
    /// Every stream kind, in manifest order.
    pub const ALL: [StreamKind; 13] = [
        StreamKind::Vibration,
        StreamKind::Torque,
        StreamKind::WheelEncoders,
        StreamKind::Behavior,
        StreamKind::SinkageAbs,
        StreamKind::SinkageRel,
        StreamKind::Tilt,
        StreamKind::Odometry,
        StreamKind::DrawbarPull,
        StreamKind::VibrationChannels,
        StreamKind::WheelTorque,
        StreamKind::WheelSpeed,
        StreamKind::TerrainLabels,
    ];

    /// The first format version that has this stream.
    pub fn min_version(self) -> u32 {
        match self {
            StreamKind::VibrationChannels
            | StreamKind::WheelTorque
            | StreamKind::WheelSpeed
            | StreamKind::TerrainLabels => 2,
            _ => 1,
        }
    }

    /// Whether the stream is a [`crate::ChannelStream`] (named channels,
    /// `(N, 1 + channels)` float64).
    pub fn is_channel_stream(self) -> bool {
        matches!(
            self,
            StreamKind::VibrationChannels | StreamKind::WheelTorque | StreamKind::WheelSpeed
        )
    }

    /// Whether the stream is a list of intervals rather than samples
    /// (`behavior`, `terrain_labels`): it has no rate.
    pub fn is_event_stream(self) -> bool {
        matches!(self, StreamKind::Behavior | StreamKind::TerrainLabels)
    }

    /// File name of the stream inside the log folder.
    pub fn file_name(self) -> &'static str {
        match self {
            StreamKind::Vibration => "vibration.wav",
            StreamKind::Torque => "torque.npy",
            StreamKind::WheelEncoders => "wheel_encoders.npy",
            StreamKind::Behavior => "behavior.csv",
            StreamKind::SinkageAbs => "sinkage_abs.npy",
            StreamKind::SinkageRel => "sinkage_rel.npy",
            StreamKind::Tilt => "tilt.npy",
            StreamKind::Odometry => "odometry.npy",
            StreamKind::DrawbarPull => "drawbar_pull.npy",
            StreamKind::VibrationChannels => "vibration_channels.npy",
            StreamKind::WheelTorque => "wheel_torque.npy",
            StreamKind::WheelSpeed => "wheel_speed.npy",
            StreamKind::TerrainLabels => "terrain_labels.csv",
        }
    }

    /// The snake_case name used in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            StreamKind::Vibration => "vibration",
            StreamKind::Torque => "torque",
            StreamKind::WheelEncoders => "wheel_encoders",
            StreamKind::Behavior => "behavior",
            StreamKind::SinkageAbs => "sinkage_abs",
            StreamKind::SinkageRel => "sinkage_rel",
            StreamKind::Tilt => "tilt",
            StreamKind::Odometry => "odometry",
            StreamKind::DrawbarPull => "drawbar_pull",
            StreamKind::VibrationChannels => "vibration_channels",
            StreamKind::WheelTorque => "wheel_torque",
            StreamKind::WheelSpeed => "wheel_speed",
            StreamKind::TerrainLabels => "terrain_labels",
        }
    }

    /// Column names of the fixed-layout `.npy` streams (`None` for WAV, CSV
    /// and channel streams, whose columns the manifest's `channels` name).
    pub fn npy_columns(self) -> Option<&'static [&'static str]> {
        match self {
            StreamKind::Vibration
            | StreamKind::Behavior
            | StreamKind::TerrainLabels
            | StreamKind::VibrationChannels
            | StreamKind::WheelTorque
            | StreamKind::WheelSpeed => None,
            StreamKind::Torque => Some(&["t_s", "torque_nm"]),
            StreamKind::WheelEncoders => Some(&[
                "t_s",
                "angle_fl_rad",
                "angle_fr_rad",
                "angle_rl_rad",
                "angle_rr_rad",
            ]),
            StreamKind::SinkageAbs | StreamKind::SinkageRel => Some(&["t_s", "sinkage_m"]),
            StreamKind::Tilt => Some(&["t_s", "pitch_rad", "roll_rad"]),
            StreamKind::Odometry => Some(&[
                "t_s",
                "x_m",
                "y_m",
                "z_m",
                "roll_rad",
                "pitch_rad",
                "yaw_rad",
            ]),
            StreamKind::DrawbarPull => Some(&["t_s", "force_n"]),
        }
    }
}

impl std::fmt::Display for StreamKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One entry of [`Manifest::sensors`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorInfo {
    /// Which stream.
    pub stream: StreamKind,
    /// File inside the log folder; must equal [`StreamKind::file_name`].
    pub file: String,
    /// Nominal sample rate, Hz; `None` for event streams (behavior).
    /// Measured rates must agree within [`crate::RATE_TOLERANCE`].
    pub rate_hz: Option<f64>,
    /// Vibration only: the physical value of full scale (i16 = 32767), in
    /// [`SensorInfo::full_scale_unit`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub full_scale: Option<f64>,
    /// Vibration only: unit of [`SensorInfo::full_scale`] (e.g. `"m/s^2"` or `"V"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub full_scale_unit: Option<String>,
    /// Free-form description (mounting, noise, range).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Channel streams only (format v2): name and unit of each value column
    /// after `t_s`, in column order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub channels: Vec<crate::Channel>,
}

impl SensorInfo {
    /// An entry with the standard file name for `kind`.
    pub fn new(kind: StreamKind, rate_hz: Option<f64>) -> Self {
        SensorInfo {
            stream: kind,
            file: kind.file_name().to_owned(),
            rate_hz,
            full_scale: None,
            full_scale_unit: None,
            description: String::new(),
            channels: Vec::new(),
        }
    }
}

/// Frame conventions (fixed by terra_core::frames in v1).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frames {
    /// The world (inertial) frame.
    pub world: String,
    /// The rover body frame.
    pub body: String,
    /// Euler-angle convention of poses.
    pub angles: String,
}

impl Default for Frames {
    fn default() -> Self {
        Frames {
            world: "inertial frame of thesis 3.1.2.1.3: origin at the rover start position, \
                    x forward (initial heading), y right, z down; metres"
                .to_owned(),
            body: "rover body: origin at the centre of the wheelbase at axle height, \
                   x forward, y right, z down"
                .to_owned(),
            angles: "Z-Y-X Tait-Bryan (yaw, then pitch, then roll), radians; \
                     positive pitch raises the nose, positive roll lowers the right side"
                .to_owned(),
        }
    }
}

/// Units of every stream (SI, fixed in v1).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// Time unit in files.
    pub time: String,
    /// Length unit.
    pub length: String,
    /// Angle unit.
    pub angle: String,
    /// Force unit.
    pub force: String,
    /// Torque unit.
    pub torque: String,
    /// Mass unit.
    pub mass: String,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            time: "s".to_owned(),
            length: "m".to_owned(),
            angle: "rad".to_owned(),
            force: "N".to_owned(),
            torque: "N m".to_owned(),
            mass: "kg".to_owned(),
        }
    }
}

/// A closed time interval. Stored in JSON as seconds (`start_s`, `end_s`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpan {
    /// First instant covered.
    #[serde(rename = "start_s", with = "secs")]
    pub start: Timestamp,
    /// Last instant covered.
    #[serde(rename = "end_s", with = "secs")]
    pub end: Timestamp,
}

impl TimeSpan {
    /// Duration in seconds.
    pub fn duration_s(&self) -> f64 {
        crate::secs::seconds_between(self.start, self.end)
    }
}

/// One run of the lab testbed (App. C, 4.3.1), as the experimenter knows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestbedRun {
    /// Run id, unique in the log.
    pub run_id: u32,
    /// Terrain in the bin, as the experimenter prepared it.
    pub terrain: TerrainClass,
    /// Vertical load on the wheel, N.
    pub vertical_load_n: f64,
    /// Commanded slip ratio (0..1).
    pub commanded_slip: f64,
    /// Start of the run.
    #[serde(rename = "start_s", with = "secs")]
    pub start: Timestamp,
    /// End of the run.
    #[serde(rename = "end_s", with = "secs")]
    pub end: Timestamp,
}

/// A camera's pinhole model and mounting. Frame files:
/// `stereo/NNNNNN_left.png`, `stereo/NNNNNN_range.npy`, `belly/NNNNNN.png`
/// (see [`crate::camera`]). Pixel convention: the centre of pixel
/// (column i, row j) is at (i, j); camera frame x right, y down, z forward
/// (optical axis), as `terra_vision::camera`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraInfo {
    /// Camera name, e.g. `"stereo_left"` or `"belly"`.
    pub name: String,
    /// Folder of the frames inside the log, e.g. `"stereo"`.
    pub folder: String,
    /// Nominal frame rate, Hz.
    pub rate_hz: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Pinhole focal length along x, pixels.
    pub fx_px: f64,
    /// Pinhole focal length along y, pixels.
    pub fy_px: f64,
    /// Principal point x, pixels.
    pub cx_px: f64,
    /// Principal point y, pixels.
    pub cy_px: f64,
    /// Camera pose in the body frame (`body_from_camera`, i.e. `rover_from_camera`).
    pub body_from_camera: RigidTransform,
    /// Free-form description (sensor, colour calibration, range error model).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Stereo camera only (format v3): the rectified pair's baseline, m —
    /// the right camera sits this far along the left camera's x axis, with
    /// the same intrinsics. Present when frames may carry a right image
    /// (`stereo/NNNNNN_right.png`), from which a reader can match range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stereo_baseline_m: Option<f64>,
}

impl CameraInfo {
    /// The first format version that can hold this camera: 3 with a
    /// stereo baseline (stereo pairs), 1 otherwise.
    pub fn min_version(&self) -> u32 {
        if self.stereo_baseline_m.is_some() {
            3
        } else {
            1
        }
    }
}

/// A rigid transform `b_from_a` stored as translation and unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidTransform {
    /// Translation, m.
    pub translation_m: [f64; 3],
    /// Rotation as a unit quaternion `[w, x, y, z]`.
    pub rotation_wxyz: [f64; 4],
}

impl RigidTransform {
    /// From a `terra_core` isometry.
    pub fn from_isometry(iso: &terra_core::frames::Isometry) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation.quaternion();
        RigidTransform {
            translation_m: [t.x, t.y, t.z],
            rotation_wxyz: [q.w, q.i, q.j, q.k],
        }
    }

    /// As a `terra_core` isometry (the quaternion is renormalized).
    pub fn to_isometry(&self) -> terra_core::frames::Isometry {
        let [w, x, y, z] = self.rotation_wxyz;
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let [tx, ty, tz] = self.translation_m;
        terra_core::frames::Isometry::from_parts(nalgebra::Translation3::new(tx, ty, tz), q)
    }
}
