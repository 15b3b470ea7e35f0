//! A terralearn sensor log as a ROS 2 MCAP bag (`terralearn simulate
//! --format mcap`, `terralearn log export`): every v1/v3 stream as a
//! standard message on the topics of [`topics`], time-ordered, with the
//! log's manifest as MCAP metadata so that `import mcap` gives the same log
//! back. docs/ros2-mcap.md lists topic, type and conversion per stream.

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use terra_core::Timestamp;
use terra_log::{
    BELLY_CAMERA, CameraInfo as LogCamera, Manifest, ReadOptions, STEREO_CAMERA, SensorLog,
    VibrationReader,
};

use crate::cdr::CdrWriter;
use crate::convert::{ros_from_frd, ros_pose, ros_rotation_of_frd};
use crate::error::{RosError, io_err, mcap_err};
use crate::msgs::{
    AudioDataStamped, CameraInfo, Header, Image, JointState, MsgType, Odometry,
    POINT_FIELD_FLOAT32, PointCloud2, PointField, TfMessage, TransformStamped, Vector3Stamped,
};

/// Topics, frames and joint names of bags terralearn writes.
pub mod topics {
    /// `nav_msgs/Odometry`, `odom` → `base_link`.
    pub const ODOMETRY: &str = "/odom";
    /// `geometry_msgs/Vector3Stamped`: the odometry's exact (roll, pitch,
    /// yaw), terralearn convention (the quaternion of `/odom` converts back
    /// to within an ulp or two; this makes the round trip exact).
    pub const ODOMETRY_ANGLES: &str = "/terralearn/odometry_angles";
    /// `tf2_msgs/TFMessage`: `odom` → `base_link` at each odometry sample.
    pub const TF: &str = "/tf";
    /// `tf2_msgs/TFMessage`: `base_link` → camera optical frames.
    pub const TF_STATIC: &str = "/tf_static";
    /// `sensor_msgs/JointState`: wheel angles (position, rad).
    pub const WHEEL_ENCODERS: &str = "/wheels/joint_states";
    /// `sensor_msgs/JointState`: right-front wheel torque (effort, N m).
    pub const TORQUE: &str = "/wheels/torque";
    /// `geometry_msgs/Vector3Stamped`: tilt, x = roll, y = pitch (rad,
    /// terralearn convention: positive pitch raises the nose).
    pub const TILT: &str = "/tilt";
    /// `std_msgs/Float64`: relative sinkage, m (time = log time).
    pub const SINKAGE_REL: &str = "/sinkage/relative";
    /// `std_msgs/Float64`: absolute (visual) sinkage, m, NaN = none.
    pub const SINKAGE_ABS: &str = "/sinkage/absolute";
    /// `std_msgs/Float64`: testbed drawbar pull, N.
    pub const DRAWBAR_PULL: &str = "/drawbar_pull";
    /// `std_msgs/String`: one commanded behavior interval as JSON.
    pub const BEHAVIOR: &str = "/behavior";
    /// `audio_common_msgs/AudioDataStamped`: contact microphone, 16-bit LE PCM.
    pub const VIBRATION: &str = "/vibration";
    /// `sensor_msgs/Image` rgb8.
    pub const STEREO_LEFT: &str = "/stereo/left/image_raw";
    /// `sensor_msgs/CameraInfo`.
    pub const STEREO_LEFT_INFO: &str = "/stereo/left/camera_info";
    /// `sensor_msgs/Image` rgb8.
    pub const STEREO_RIGHT: &str = "/stereo/right/image_raw";
    /// `sensor_msgs/CameraInfo` (`p[3] = -fx * baseline`).
    pub const STEREO_RIGHT_INFO: &str = "/stereo/right/camera_info";
    /// `sensor_msgs/PointCloud2`: organized, x y z float32, left optical frame.
    pub const STEREO_POINTS: &str = "/stereo/points";
    /// `sensor_msgs/Image` rgb8.
    pub const BELLY: &str = "/belly/image_raw";
    /// `sensor_msgs/CameraInfo`.
    pub const BELLY_INFO: &str = "/belly/camera_info";
    /// Frame of the odometry.
    pub const ODOM_FRAME: &str = "odom";
    /// The body.
    pub const BASE_FRAME: &str = "base_link";
    /// Left stereo camera, optical (x right, y down, z forward).
    pub const STEREO_FRAME: &str = "stereo_left_optical";
    /// Belly camera, optical.
    pub const BELLY_FRAME: &str = "belly_optical";
    /// Wheel joints in `WHEEL_ORDER` (FL, FR, RL, RR).
    pub const WHEEL_JOINTS: [&str; 4] = ["fl_wheel", "fr_wheel", "rl_wheel", "rr_wheel"];
    /// MCAP metadata record holding the log's manifest (key `manifest`).
    pub const METADATA: &str = "terralearn";
}

/// Compression of the MCAP chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed chunks.
    None,
    /// zstd (the MCAP CLI's default).
    #[default]
    Zstd,
    /// LZ4 frames.
    Lz4,
}

impl Compression {
    /// From `none` / `zstd` / `lz4`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "none" => Some(Compression::None),
            "zstd" => Some(Compression::Zstd),
            "lz4" => Some(Compression::Lz4),
            _ => None,
        }
    }
    fn to_mcap(self) -> Option<mcap::Compression> {
        match self {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        }
    }
}

/// What [`export_log`] wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportReport {
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
    /// Poses whose quaternion does not convert back bit for bit (see
    /// [`crate::convert::quaternion_exact`]).
    pub inexact_orientations: u64,
    /// Streams of the log that have no ROS counterpart here (v2 channel
    /// streams, annotations), by name.
    pub not_exported: Vec<String>,
    /// Bytes written.
    pub bytes: u64,
}

/// A bag being written: schemas and channels registered on first use.
pub struct BagWriter<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schemas: BTreeMap<MsgType, u16>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
    counts: BTreeMap<String, u64>,
    path: std::path::PathBuf,
}

impl BagWriter<BufWriter<std::fs::File>> {
    /// Create `path` (overwriting it).
    ///
    /// # Errors
    /// The file cannot be created.
    pub fn create(path: &Path, compression: Compression) -> Result<Self, RosError> {
        let file = std::fs::File::create(path).map_err(|e| io_err(path, e))?;
        let opts = mcap::WriteOptions::new()
            .compression(compression.to_mcap())
            .profile("ros2")
            .library(concat!("terralearn ", env!("CARGO_PKG_VERSION")));
        let writer = opts
            .create(BufWriter::new(file))
            .map_err(|e| mcap_err(path, e))?;
        Ok(BagWriter {
            writer,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            sequence: 0,
            counts: BTreeMap::new(),
            path: path.to_owned(),
        })
    }
}

impl<W: Write + Seek> BagWriter<W> {
    fn channel(&mut self, topic: &str, ty: MsgType) -> Result<u16, RosError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let schema = match self.schemas.get(&ty) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(ty.name(), "ros2msg", ty.schema().as_bytes())
                    .map_err(|e| mcap_err(&self.path, e))?;
                self.schemas.insert(ty, id);
                id
            }
        };
        let id = self
            .writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .map_err(|e| mcap_err(&self.path, e))?;
        self.channels.insert(topic.to_owned(), id);
        Ok(id)
    }

    /// Write one CDR message on `topic` at `t_ns` (log and publish time).
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(
        &mut self,
        topic: &str,
        ty: MsgType,
        t_ns: i64,
        cdr: &[u8],
    ) -> Result<(), RosError> {
        let channel_id = self.channel(topic, ty)?;
        self.sequence = self.sequence.wrapping_add(1);
        let t = u64::try_from(t_ns.max(0)).unwrap_or(0);
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: t,
                    publish_time: t,
                },
                cdr,
            )
            .map_err(|e| mcap_err(&self.path, e))?;
        *self.counts.entry(topic.to_owned()).or_insert(0) += 1;
        Ok(())
    }

    /// [`write`](Self::write) the message `encode_fields` writes into a
    /// fresh [`CdrWriter`].
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write_with(
        &mut self,
        topic: &str,
        ty: MsgType,
        t_ns: i64,
        encode_fields: impl FnOnce(&mut CdrWriter),
    ) -> Result<(), RosError> {
        self.write(topic, ty, t_ns, &encode(encode_fields))
    }

    /// An MCAP metadata record.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), RosError> {
        self.writer
            .write_metadata(&mcap::records::Metadata {
                name: name.to_owned(),
                metadata: entries,
            })
            .map_err(|e| mcap_err(&self.path, e))
    }

    /// Finish the file (summary, footer); messages written per topic.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn finish(mut self) -> Result<BTreeMap<String, u64>, RosError> {
        self.writer.finish().map_err(|e| mcap_err(&self.path, e))?;
        let mut inner = self.writer.into_inner();
        inner.flush().map_err(|e| io_err(&self.path, e))?;
        Ok(self.counts)
    }
}

/// Encode with a fresh [`CdrWriter`].
pub fn encode(f: impl FnOnce(&mut CdrWriter)) -> Vec<u8> {
    let mut w = CdrWriter::new();
    f(&mut w);
    w.finish()
}

fn header(t: Timestamp, frame: &str) -> Header {
    Header {
        stamp_ns: t.as_nanos(),
        frame_id: frame.to_owned(),
    }
}

/// `sensor_msgs/CameraInfo` of a logged camera (rectified pinhole, no
/// distortion); `baseline_m` makes it the right camera of the pair.
pub fn camera_info(
    cam: &LogCamera,
    t: Timestamp,
    frame: &str,
    baseline_m: Option<f64>,
) -> CameraInfo {
    let (fx, fy, cx, cy) = (cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px);
    let tx = baseline_m.map_or(0.0, |b| -fx * b);
    CameraInfo {
        header: header(t, frame),
        height: cam.height_px,
        width: cam.width_px,
        distortion_model: "plumb_bob".to_owned(),
        d: vec![0.0; 5],
        k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [fx, 0.0, cx, tx, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

/// An rgb8 `sensor_msgs/Image` of an `(H, W, 3)` array.
pub fn rgb_image<'a>(rgb: &'a [u8], h: usize, w: usize, hdr: Header) -> Image<'a> {
    Image {
        header: hdr,
        height: h as u32,
        width: w as u32,
        encoding: "rgb8".to_owned(),
        is_bigendian: 0,
        step: (w * 3) as u32,
        data: rgb,
    }
}

/// Bytes of an organized x-y-z float32 cloud from `(H, W, 3)` points.
fn cloud_bytes(points: &ndarray::Array3<f32>) -> Vec<u8> {
    let mut out = Vec::with_capacity(points.len() * 4);
    for v in points.iter() {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Event {
    // Order within one time stamp: static, then streams, then frames.
    TfStatic,
    Odometry(usize),
    Encoders(usize),
    Torque(usize),
    Tilt(usize),
    SinkageRel(usize),
    SinkageAbs(usize),
    Drawbar(usize),
    Behavior(usize),
    Vibration(usize),
    Stereo(usize),
    Belly(usize),
}

/// Chunk of the microphone per message, samples (0.1 s at 44.1 kHz).
pub const VIBRATION_CHUNK: usize = 4410;

fn push_times<T>(
    ev: &mut Vec<(i64, Event)>,
    v: Option<&Vec<T>>,
    t: impl Fn(&T) -> Timestamp,
    e: fn(usize) -> Event,
) {
    for (k, s) in v.into_iter().flatten().enumerate() {
        ev.push((t(s).as_nanos(), e(k)));
    }
}

/// Export the log in `log_dir` to the bag `out`.
///
/// # Errors
/// [`RosError`] naming the log file or the bag.
pub fn export_log(
    log_dir: &Path,
    out: &Path,
    compression: Compression,
) -> Result<ExportReport, RosError> {
    let log = terra_log::read_sensor_log_with(
        log_dir,
        &ReadOptions {
            load_vibration: false,
        },
    )?;
    let mut bag = BagWriter::create(out, compression)?;
    let report = write_log_messages(&mut bag, log_dir, &log)?;
    let messages = bag.finish()?;
    let bytes = std::fs::metadata(out).map_err(|e| io_err(out, e))?.len();
    Ok(ExportReport {
        messages,
        bytes,
        ..report
    })
}

fn manifest_json(m: &Manifest) -> Result<String, RosError> {
    serde_json::to_string(m).map_err(|e| RosError::Invalid {
        what: "log manifest".into(),
        message: format!("cannot serialize: {e}"),
    })
}

/// Write every message of `log` (read from `dir`) into `bag`.
///
/// # Errors
/// [`RosError`] naming the log file or the bag.
pub fn write_log_messages<W: Write + Seek>(
    bag: &mut BagWriter<W>,
    dir: &Path,
    log: &SensorLog,
) -> Result<ExportReport, RosError> {
    use topics as tp;
    let m = &log.manifest;
    let mut report = ExportReport::default();
    bag.metadata(
        tp::METADATA,
        BTreeMap::from([("manifest".to_owned(), manifest_json(m)?)]),
    )?;
    for (name, present) in [
        ("vibration_channels", log.vibration_channels.is_some()),
        ("wheel_torque", log.wheel_torque.is_some()),
        ("wheel_speed", log.wheel_speed.is_some()),
        ("terrain_labels", log.terrain_labels.is_some()),
    ] {
        if present {
            report.not_exported.push(name.to_owned());
        }
    }
    let mut ev: Vec<(i64, Event)> = vec![(m.time_span.start.as_nanos(), Event::TfStatic)];
    push_times(&mut ev, log.odometry.as_ref(), |s| s.t, Event::Odometry);
    push_times(
        &mut ev,
        log.wheel_encoders.as_ref(),
        |s| s.t,
        Event::Encoders,
    );
    push_times(&mut ev, log.torque.as_ref(), |s| s.t, Event::Torque);
    push_times(&mut ev, log.tilt.as_ref(), |s| s.t, Event::Tilt);
    push_times(
        &mut ev,
        log.sinkage_rel.as_ref(),
        |s| s.t,
        Event::SinkageRel,
    );
    push_times(
        &mut ev,
        log.sinkage_abs.as_ref(),
        |s| s.t,
        Event::SinkageAbs,
    );
    push_times(&mut ev, log.drawbar_pull.as_ref(), |s| s.t, Event::Drawbar);
    push_times(&mut ev, log.behavior.as_ref(), |s| s.start, Event::Behavior);
    push_times(&mut ev, log.stereo_frames.as_ref(), |t| *t, Event::Stereo);
    push_times(&mut ev, log.belly_frames.as_ref(), |t| *t, Event::Belly);
    let mut vib = match &log.vibration {
        Some(v) => {
            let reader = VibrationReader::open(dir, m)?;
            let n = v.samples.len();
            let rate = f64::from(v.sample_rate_hz);
            for k in 0..n.div_ceil(VIBRATION_CHUNK) {
                let t =
                    v.start.as_nanos() + ((k * VIBRATION_CHUNK) as f64 / rate * 1e9).round() as i64;
                ev.push((t, Event::Vibration(k)));
            }
            Some(reader)
        }
        None => None,
    };
    ev.sort();
    let stereo = m.cameras.iter().find(|c| c.name == STEREO_CAMERA);
    let belly = m.cameras.iter().find(|c| c.name == BELLY_CAMERA);
    for (t_ns, e) in ev {
        let t = Timestamp(t_ns);
        match e {
            Event::TfStatic => {
                let mut transforms = Vec::new();
                for (cam, frame) in [(stereo, tp::STEREO_FRAME), (belly, tp::BELLY_FRAME)] {
                    if let Some(c) = cam {
                        transforms.push(TransformStamped {
                            header: header(t, tp::BASE_FRAME),
                            child_frame_id: frame.to_owned(),
                            translation: ros_from_frd(c.body_from_camera.translation_m),
                            rotation_xyzw: ros_rotation_of_frd(c.body_from_camera.rotation_wxyz),
                        });
                    }
                }
                if !transforms.is_empty() {
                    let msg = TfMessage { transforms };
                    bag.write_with(tp::TF_STATIC, MsgType::TfMessage, t_ns, |w| msg.write(w))?;
                }
            }
            Event::Odometry(k) => {
                let Some(s) = log.odometry.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                let (p, q, exact) = ros_pose(&s.pose);
                report.inexact_orientations += u64::from(!exact);
                let odo = Odometry {
                    header: header(t, tp::ODOM_FRAME),
                    child_frame_id: tp::BASE_FRAME.to_owned(),
                    position: p,
                    orientation_xyzw: q,
                    pose_covariance: [0.0; 36],
                    twist: [0.0; 6],
                    twist_covariance: [0.0; 36],
                };
                bag.write_with(tp::ODOMETRY, MsgType::Odometry, t_ns, |w| odo.write(w))?;
                let angles = Vector3Stamped {
                    header: header(t, tp::BASE_FRAME),
                    vector: [s.pose.roll_rad, s.pose.pitch_rad, s.pose.yaw_rad],
                };
                bag.write_with(tp::ODOMETRY_ANGLES, MsgType::Vector3Stamped, t_ns, |w| {
                    angles.write(w)
                })?;
                let tf = TfMessage {
                    transforms: vec![TransformStamped {
                        header: header(t, tp::ODOM_FRAME),
                        child_frame_id: tp::BASE_FRAME.to_owned(),
                        translation: p,
                        rotation_xyzw: q,
                    }],
                };
                bag.write_with(tp::TF, MsgType::TfMessage, t_ns, |w| tf.write(w))?;
            }
            Event::Encoders(k) => {
                let Some(s) = log.wheel_encoders.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                let js = JointState {
                    header: header(t, tp::BASE_FRAME),
                    name: tp::WHEEL_JOINTS.iter().map(|s| (*s).to_owned()).collect(),
                    position: s.angle_rad.to_vec(),
                    ..JointState::default()
                };
                bag.write_with(tp::WHEEL_ENCODERS, MsgType::JointState, t_ns, |w| {
                    js.write(w)
                })?;
            }
            Event::Torque(k) => {
                let Some(s) = log.torque.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                let js = JointState {
                    header: header(t, tp::BASE_FRAME),
                    name: vec![tp::WHEEL_JOINTS[1].to_owned()],
                    effort: vec![s.torque_nm],
                    ..JointState::default()
                };
                bag.write_with(tp::TORQUE, MsgType::JointState, t_ns, |w| js.write(w))?;
            }
            Event::Tilt(k) => {
                let Some(s) = log.tilt.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                let tilt = Vector3Stamped {
                    header: header(t, tp::BASE_FRAME),
                    vector: [s.roll_rad, s.pitch_rad, 0.0],
                };
                bag.write_with(tp::TILT, MsgType::Vector3Stamped, t_ns, |w| tilt.write(w))?;
            }
            Event::SinkageRel(k) => {
                let Some(s) = log.sinkage_rel.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                bag.write_with(tp::SINKAGE_REL, MsgType::Float64, t_ns, |w| {
                    w.f64(s.sinkage_m)
                })?;
            }
            Event::SinkageAbs(k) => {
                let Some(s) = log.sinkage_abs.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                let v = s.sinkage_m.unwrap_or(f64::NAN);
                bag.write_with(tp::SINKAGE_ABS, MsgType::Float64, t_ns, |w| w.f64(v))?;
            }
            Event::Drawbar(k) => {
                let Some(s) = log.drawbar_pull.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                bag.write_with(tp::DRAWBAR_PULL, MsgType::Float64, t_ns, |w| {
                    w.f64(s.force_n)
                })?;
            }
            Event::Behavior(k) => {
                let Some(b) = log.behavior.as_ref().and_then(|v| v.get(k)) else {
                    continue;
                };
                let text = crate::behavior_json(b);
                bag.write_with(tp::BEHAVIOR, MsgType::String, t_ns, |w| w.string(&text))?;
            }
            Event::Vibration(_) => {
                let Some(reader) = vib.as_mut() else { continue };
                let chunk = reader.read_chunk(VIBRATION_CHUNK)?;
                let mut bytes = Vec::with_capacity(chunk.len() * 2);
                for s in &chunk {
                    bytes.extend_from_slice(&s.to_le_bytes());
                }
                let msg = AudioDataStamped {
                    header: header(t, tp::BASE_FRAME),
                    data: &bytes,
                };
                bag.write_with(tp::VIBRATION, MsgType::AudioDataStamped, t_ns, |w| {
                    msg.write(w)
                })?;
            }
            Event::Stereo(k) => {
                let Some(cam) = stereo else { continue };
                let frame = terra_log::read_stereo_pair(dir, m, k)?;
                let (h, w) = (cam.height_px as usize, cam.width_px as usize);
                let left = frame.left_rgb.as_standard_layout();
                let img = rgb_image(
                    left.as_slice().unwrap_or_default(),
                    h,
                    w,
                    header(t, tp::STEREO_FRAME),
                );
                bag.write_with(tp::STEREO_LEFT, MsgType::Image, t_ns, |wr| img.write(wr))?;
                let info = camera_info(cam, t, tp::STEREO_FRAME, None);
                bag.write_with(tp::STEREO_LEFT_INFO, MsgType::CameraInfo, t_ns, |wr| {
                    info.write(wr)
                })?;
                if let Some(right) = &frame.right_rgb {
                    let right = right.as_standard_layout();
                    let img = rgb_image(
                        right.as_slice().unwrap_or_default(),
                        h,
                        w,
                        header(t, tp::STEREO_FRAME),
                    );
                    bag.write_with(tp::STEREO_RIGHT, MsgType::Image, t_ns, |wr| img.write(wr))?;
                    let info = camera_info(cam, t, tp::STEREO_FRAME, cam.stereo_baseline_m);
                    bag.write_with(tp::STEREO_RIGHT_INFO, MsgType::CameraInfo, t_ns, |wr| {
                        info.write(wr)
                    })?;
                }
                if let Some(points) = &frame.points_in_camera_m {
                    let data = cloud_bytes(points);
                    let field = |name: &str, offset| PointField {
                        name: name.to_owned(),
                        offset,
                        datatype: POINT_FIELD_FLOAT32,
                        count: 1,
                    };
                    let cloud = PointCloud2 {
                        header: header(t, tp::STEREO_FRAME),
                        height: h as u32,
                        width: w as u32,
                        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
                        is_bigendian: false,
                        point_step: 12,
                        row_step: (12 * w) as u32,
                        data: &data,
                        is_dense: false,
                    };
                    bag.write_with(tp::STEREO_POINTS, MsgType::PointCloud2, t_ns, |wr| {
                        cloud.write(wr)
                    })?;
                }
            }
            Event::Belly(k) => {
                let Some(cam) = belly else { continue };
                let rgb = terra_log::read_belly_frame(dir, m, k)?;
                let rgb = rgb.as_standard_layout();
                let (h, w) = (cam.height_px as usize, cam.width_px as usize);
                let img = rgb_image(
                    rgb.as_slice().unwrap_or_default(),
                    h,
                    w,
                    header(t, tp::BELLY_FRAME),
                );
                bag.write_with(tp::BELLY, MsgType::Image, t_ns, |wr| img.write(wr))?;
                let info = camera_info(cam, t, tp::BELLY_FRAME, None);
                bag.write_with(tp::BELLY_INFO, MsgType::CameraInfo, t_ns, |wr| {
                    info.write(wr)
                })?;
            }
        }
    }
    Ok(report)
}
