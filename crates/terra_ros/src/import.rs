//! A ROS 2 MCAP bag into a terralearn sensor log (`terralearn import mcap`).
//!
//! One pass over the bag: small messages become stream samples, camera
//! images are paired by stamp (left, right, range) and written to the log
//! folder as each frame completes, so memory holds the streams and a few
//! frames, never the bag. The manifest is written last: an interrupted
//! import leaves a folder that reads as incomplete.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ndarray::{Array3, ArrayView3};
use terra_core::Timestamp;
use terra_log::{
    AbsSinkageSample, BELLY_CAMERA, BehaviorInterval, CameraInfo as LogCamera, Channel,
    ChannelStream, DrawbarPullSample, EncoderSample, Manifest, Platform, PoseSample,
    RigidTransform, STEREO_CAMERA, SensorInfo, SensorLog, SinkageSample, StreamKind, TiltSample,
    TimeSpan, TorqueSample, VibrationSamples, VibrationStream, VibrationWriter,
};

use crate::bag::{BagMessage, read_bag};
use crate::cdr::CdrReader;
use crate::convert::{frd_pose, rpy_from_quaternion};
use crate::error::{RosError, io_err};
use crate::export::topics;
use crate::mapping::{CameraSpec, McapMapping};
use crate::msgs::{
    AudioDataStamped, CameraInfo, CompressedImage, Image, Imu, JointState, MsgType, Odometry,
    POINT_FIELD_FLOAT32, POINT_FIELD_FLOAT64, PointCloud2, Vector3Stamped,
};

/// What [`import_bag`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportReport {
    /// The log folder written.
    pub log_dir: PathBuf,
    /// Messages used, per mapped topic.
    pub used: BTreeMap<String, u64>,
    /// Unmapped topics and their message counts (ignored).
    pub ignored: BTreeMap<String, u64>,
    /// Stereo frames written.
    pub stereo_frames: usize,
    /// Belly frames written.
    pub belly_frames: usize,
    /// Stereo images left without a partner within the sync tolerance, or
    /// partners without a left image (not written).
    pub unpaired_images: u64,
    /// Notes (time origin, manifest source).
    pub notes: Vec<String>,
    /// Bytes of message data read.
    pub bytes_read: u64,
}

impl std::fmt::Display for ImportReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "log: {}", self.log_dir.display())?;
        for (t, n) in &self.used {
            writeln!(f, "  {t}: {n} messages")?;
        }
        writeln!(
            f,
            "  stereo frames: {}, belly frames: {}",
            self.stereo_frames, self.belly_frames
        )?;
        if self.unpaired_images > 0 {
            writeln!(
                f,
                "  unpaired stereo images (not written): {}",
                self.unpaired_images
            )?;
        }
        for (t, n) in &self.ignored {
            writeln!(
                f,
                "  note: topic {t} is not mapped; its {n} messages were ignored"
            )?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}

/// A decoded camera image, `(H, W, 3)` RGB.
type Rgb = Array3<u8>;

#[derive(Default)]
struct PendingFrame {
    left: Option<Rgb>,
    right: Option<Rgb>,
    points: Option<Array3<f32>>,
}

struct CameraState {
    spec: CameraSpec,
    info: Option<CameraInfo>,
    right_info: Option<CameraInfo>,
    /// Pending frames by left stamp, ns.
    pending: BTreeMap<i64, PendingFrame>,
    times: Vec<Timestamp>,
}

impl CameraState {
    fn new(spec: CameraSpec) -> Self {
        CameraState {
            spec,
            info: None,
            right_info: None,
            pending: BTreeMap::new(),
            times: Vec::new(),
        }
    }
    fn tolerance_ns(&self) -> i64 {
        (self.spec.sync_tolerance_s.unwrap_or(0.005) * 1e9).round() as i64
    }
    fn complete(&self, f: &PendingFrame) -> bool {
        // Intrinsics first: the frame is written with them.
        self.info.is_some()
            && (self.spec.right_info.is_none() || self.right_info.is_some())
            && f.left.is_some()
            && (self.spec.right_image.is_none() || f.right.is_some())
            && (self.spec.range.is_none() || f.points.is_some())
    }
    /// The pending slot for an image stamped `t`: an existing one within the
    /// tolerance, or a new one.
    fn slot(&mut self, t: i64) -> &mut PendingFrame {
        let tol = self.tolerance_ns();
        let key = self
            .pending
            .range(t.saturating_sub(tol)..=t.saturating_add(tol))
            .map(|(&k, _)| k)
            .min_by_key(|&k| (k - t).abs())
            .unwrap_or(t);
        self.pending.entry(key).or_default()
    }
}

struct Importer<'m> {
    mapping: &'m McapMapping,
    bag: PathBuf,
    out: PathBuf,
    origin_ns: Option<i64>,
    odometry: Vec<PoseSample>,
    /// Exact (roll, pitch, yaw) by stamp, ns, from `odometry.angles_topic`.
    angles: BTreeMap<i64, [f64; 3]>,
    torque: Vec<TorqueSample>,
    encoders: Vec<EncoderSample>,
    tilt: Vec<TiltSample>,
    sinkage_rel: Vec<SinkageSample>,
    sinkage_abs: Vec<AbsSinkageSample>,
    drawbar: Vec<DrawbarPullSample>,
    behavior: Vec<BehaviorInterval>,
    imu_times: Vec<Timestamp>,
    imu_values: Vec<f64>,
    vib_writer: Option<VibrationWriter>,
    vib_start: Option<i64>,
    vib_samples: u64,
    vib_rate: Option<u32>,
    stereo: Option<CameraState>,
    belly: Option<CameraState>,
    bag_manifest: Option<Manifest>,
    report: ImportReport,
}

fn cdr<'a>(msg: &BagMessage<'a>, bag: &Path) -> Result<CdrReader<'a>, RosError> {
    let c = msg.channel;
    if c.message_encoding != "cdr" {
        return Err(RosError::Topic {
            path: bag.to_owned(),
            topic: c.topic.clone(),
            message: format!(
                "message encoding {:?} is not supported (only cdr)",
                c.message_encoding
            ),
        });
    }
    CdrReader::new(msg.data).map_err(|e| msg_err(msg, bag, e.to_string()))
}

fn msg_err(msg: &BagMessage<'_>, bag: &Path, message: String) -> RosError {
    RosError::Message {
        path: bag.to_owned(),
        topic: msg.channel.topic.clone(),
        index: msg.index,
        message,
    }
}

fn expect_type(msg: &BagMessage<'_>, bag: &Path, allowed: &[MsgType]) -> Result<MsgType, RosError> {
    let name = &msg.channel.schema_name;
    match MsgType::from_name(name) {
        Some(t) if allowed.contains(&t) => Ok(t),
        _ => Err(RosError::Topic {
            path: bag.to_owned(),
            topic: msg.channel.topic.clone(),
            message: format!(
                "schema {:?} cannot feed this stream (expected {})",
                if name.is_empty() { "(none)" } else { name },
                allowed
                    .iter()
                    .map(|t| t.name())
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        }),
    }
}

/// Decode an image message (`Image` rgb8/bgr8/rgba8/bgra8/mono8, or
/// `CompressedImage` png/jpeg) to RGB.
fn decode_image(msg: &BagMessage<'_>, bag: &Path) -> Result<(i64, Rgb), RosError> {
    let ty = expect_type(msg, bag, &[MsgType::Image, MsgType::CompressedImage])?;
    let mut r = cdr(msg, bag)?;
    let e = |m: String| msg_err(msg, bag, m);
    if ty == MsgType::CompressedImage {
        let c = CompressedImage::read(&mut r).map_err(|x| e(x.to_string()))?;
        let f = c.format.to_ascii_lowercase();
        let format = if f.contains("png") {
            image::ImageFormat::Png
        } else if f.contains("jpeg") || f.contains("jpg") {
            image::ImageFormat::Jpeg
        } else {
            return Err(e(format!(
                "compressed image format {:?} is not supported (png, jpeg)",
                c.format
            )));
        };
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(c.data), format);
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(16_384);
        limits.max_image_height = Some(16_384);
        limits.max_alloc = Some(1 << 29);
        reader.limits(limits);
        let img = reader
            .decode()
            .map_err(|x| e(format!("cannot decode {format:?} image: {x}")))?;
        let rgb = img.to_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        let arr =
            Array3::from_shape_vec((h, w, 3), rgb.into_raw()).map_err(|x| e(x.to_string()))?;
        return Ok((c.header.stamp_ns, arr));
    }
    let img = Image::read(&mut r).map_err(|x| e(x.to_string()))?;
    let (h, w) = (img.height as usize, img.width as usize);
    let (channels, order): (usize, [usize; 3]) = match img.encoding.as_str() {
        "rgb8" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "rgba8" => (4, [0, 1, 2]),
        "bgra8" => (4, [2, 1, 0]),
        "mono8" => (1, [0, 0, 0]),
        other => {
            return Err(e(format!(
                "image encoding {other:?} is not supported (rgb8, bgr8, rgba8, bgra8, mono8)"
            )));
        }
    };
    let step = img.step as usize;
    if step < w * channels || img.data.len() < step.saturating_mul(h) {
        return Err(e(format!(
            "{w} x {h} {} image needs step >= {} and {} bytes; has step {step} and {} bytes",
            img.encoding,
            w * channels,
            step.saturating_mul(h),
            img.data.len()
        )));
    }
    let mut out = Vec::with_capacity(h * w * 3);
    for row in img.data.chunks(step).take(h) {
        for px in row[..w * channels].chunks_exact(channels) {
            out.extend(order.iter().map(|&c| px[c]));
        }
    }
    let arr = Array3::from_shape_vec((h, w, 3), out).map_err(|x| e(x.to_string()))?;
    Ok((img.header.stamp_ns, arr))
}

/// Points `(H, W, 3)` in the left optical frame from an organized
/// `PointCloud2` or a depth `Image`.
fn decode_range(
    msg: &BagMessage<'_>,
    bag: &Path,
    info: Option<&CameraInfo>,
) -> Result<(i64, Array3<f32>), RosError> {
    let ty = expect_type(msg, bag, &[MsgType::PointCloud2, MsgType::Image])?;
    let mut r = cdr(msg, bag)?;
    let e = |m: String| msg_err(msg, bag, m);
    if ty == MsgType::Image {
        let img = Image::read(&mut r).map_err(|x| e(x.to_string()))?;
        let info =
            info.ok_or_else(|| e("a depth image needs the left camera's CameraInfo first".into()))?;
        let (h, w) = (img.height as usize, img.width as usize);
        let (bytes, scale) = match img.encoding.as_str() {
            "32FC1" => (4, 1.0f32),
            "16UC1" | "mono16" => (2, 1e-3f32),
            other => {
                return Err(e(format!(
                    "depth encoding {other:?} is not supported (32FC1 m, 16UC1 mm)"
                )));
            }
        };
        let step = img.step as usize;
        if step < w * bytes || img.data.len() < step.saturating_mul(h) {
            return Err(e(format!(
                "{w} x {h} depth image is shorter than its size says"
            )));
        }
        let (fx, fy, cx, cy) = (info.k[0], info.k[4], info.k[2], info.k[5]);
        let mut pts = Array3::from_elem((h, w, 3), f32::NAN);
        for v in 0..h {
            let row = &img.data[v * step..v * step + w * bytes];
            for u in 0..w {
                let b = &row[u * bytes..(u + 1) * bytes];
                let z = if bytes == 4 {
                    let a = [b[0], b[1], b[2], b[3]];
                    if img.is_bigendian != 0 {
                        f32::from_be_bytes(a)
                    } else {
                        f32::from_le_bytes(a)
                    }
                } else {
                    let a = [b[0], b[1]];
                    let raw = if img.is_bigendian != 0 {
                        u16::from_be_bytes(a)
                    } else {
                        u16::from_le_bytes(a)
                    };
                    if raw == 0 {
                        f32::NAN
                    } else {
                        f32::from(raw) * scale
                    }
                };
                if z.is_finite() && z > 0.0 {
                    let zf = f64::from(z);
                    pts[[v, u, 0]] = ((u as f64 - cx) * zf / fx) as f32;
                    pts[[v, u, 1]] = ((v as f64 - cy) * zf / fy) as f32;
                    pts[[v, u, 2]] = z;
                }
            }
        }
        return Ok((img.header.stamp_ns, pts));
    }
    let c = PointCloud2::read(&mut r).map_err(|x| e(x.to_string()))?;
    let (h, w) = (c.height as usize, c.width as usize);
    if h < 2 {
        return Err(e(format!(
            "point cloud is not organized (height {h}); range needs one point per left pixel"
        )));
    }
    let field = |name: &str| {
        c.fields
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| e(format!("point cloud has no field {name:?}")))
    };
    let (fx, fy, fz) = (field("x")?, field("y")?, field("z")?);
    let step = c.point_step as usize;
    let row_step = c.row_step as usize;
    let mut offsets = [0usize; 3];
    let mut width_bytes = 4;
    for (i, f) in [fx, fy, fz].into_iter().enumerate() {
        let size = match f.datatype {
            POINT_FIELD_FLOAT32 => 4,
            POINT_FIELD_FLOAT64 => 8,
            d => {
                return Err(e(format!(
                    "field {} has datatype {d}; x, y, z must be FLOAT32 (7) or FLOAT64 (8)",
                    f.name
                )));
            }
        };
        if i > 0 && size != width_bytes {
            return Err(e("fields x, y, z must share one datatype".into()));
        }
        width_bytes = size;
        if f.offset as usize + size > step {
            return Err(e(format!(
                "field {} at offset {} does not fit point_step {step}",
                f.name, f.offset
            )));
        }
        offsets[i] = f.offset as usize;
    }
    if row_step < step.saturating_mul(w) || c.data.len() < row_step.saturating_mul(h) {
        return Err(e(format!(
            "{w} x {h} cloud needs row_step >= {} and {} bytes; has row_step {row_step} and {} bytes",
            step.saturating_mul(w),
            row_step.saturating_mul(h),
            c.data.len()
        )));
    }
    let mut pts = Array3::<f32>::zeros((h, w, 3));
    for v in 0..h {
        for u in 0..w {
            let p = &c.data[v * row_step + u * step..];
            for (i, &off) in offsets.iter().enumerate() {
                let b = &p[off..off + width_bytes];
                let val = if width_bytes == 4 {
                    let a = [b[0], b[1], b[2], b[3]];
                    if c.is_bigendian {
                        f32::from_be_bytes(a)
                    } else {
                        f32::from_le_bytes(a)
                    }
                } else {
                    let mut a = [0u8; 8];
                    a.copy_from_slice(b);
                    (if c.is_bigendian {
                        f64::from_be_bytes(a)
                    } else {
                        f64::from_le_bytes(a)
                    }) as f32
                };
                pts[[v, u, i]] = val;
            }
            if (0..3).any(|i| !pts[[v, u, i]].is_finite()) {
                for i in 0..3 {
                    pts[[v, u, i]] = f32::NAN;
                }
            }
        }
    }
    Ok((c.header.stamp_ns, pts))
}

impl Importer<'_> {
    fn time(&mut self, t_ns: i64) -> Timestamp {
        let origin = *self
            .origin_ns
            .get_or_insert(t_ns.div_euclid(1_000_000_000) * 1_000_000_000);
        Timestamp(t_ns - origin)
    }

    fn check_order(
        &self,
        msg: &BagMessage<'_>,
        last: Option<Timestamp>,
        t: Timestamp,
    ) -> Result<(), RosError> {
        match last {
            Some(l) if t <= l => Err(msg_err(
                msg,
                &self.bag,
                format!(
                    "time stamp {:.9} s is not after the previous one ({:.9} s): out of order or repeated",
                    t.as_secs_f64(),
                    l.as_secs_f64()
                ),
            )),
            _ => Ok(()),
        }
    }

    fn on_message(&mut self, msg: BagMessage<'_>) -> Result<(), RosError> {
        let topic = msg.channel.topic.as_str();
        let m = self.mapping;
        let mut used = false;
        let bag = self.bag.clone();
        let is =
            |s: &Option<crate::mapping::TopicSpec>| s.as_ref().is_some_and(|s| s.topic == topic);
        let e = |x: crate::cdr::CdrError| msg_err(&msg, &bag, x.to_string());
        if m.odometry.as_ref().and_then(|o| o.angles_topic.as_deref()) == Some(topic) {
            expect_type(&msg, &bag, &[MsgType::Vector3Stamped])?;
            let v = Vector3Stamped::read(&mut cdr(&msg, &bag)?).map_err(e)?;
            let t = self.time(v.header.stamp_ns);
            self.angles.insert(t.as_nanos(), v.vector);
            used = true;
        }
        if m.odometry.as_ref().is_some_and(|o| o.topic == topic) {
            expect_type(&msg, &bag, &[MsgType::Odometry])?;
            let o = Odometry::read(&mut cdr(&msg, &bag)?).map_err(e)?;
            let t = self.time(o.header.stamp_ns);
            self.check_order(&msg, self.odometry.last().map(|s| s.t), t)?;
            let pose = frd_pose(o.position, o.orientation_xyzw);
            self.odometry.push(PoseSample { t, pose });
            used = true;
        }
        for j in &m.joints {
            if j.topic != topic {
                continue;
            }
            expect_type(&msg, &bag, &[MsgType::JointState])?;
            let js = JointState::read(&mut cdr(&msg, &bag)?).map_err(e)?;
            let t = self.time(js.header.stamp_ns);
            let find = |name: &str, values: &[f64], what: &str| -> Result<f64, RosError> {
                let i = js.name.iter().position(|n| n == name).ok_or_else(|| {
                    msg_err(
                        &msg,
                        &bag,
                        format!("joint {name:?} is not in this message ({:?})", js.name),
                    )
                })?;
                values.get(i).copied().ok_or_else(|| {
                    msg_err(
                        &msg,
                        &bag,
                        format!("joint {name:?} has no {what} ({} values)", values.len()),
                    )
                })
            };
            if let Some(name) = &j.torque_joint {
                let v = find(name, &js.effort, "effort")?;
                self.check_order(&msg, self.torque.last().map(|s| s.t), t)?;
                self.torque.push(TorqueSample { t, torque_nm: v });
            }
            if let Some(names) = &j.wheel_joints {
                let mut angle_rad = [0.0; 4];
                for (a, n) in angle_rad.iter_mut().zip(names) {
                    *a = find(n, &js.position, "position")?;
                }
                self.check_order(&msg, self.encoders.last().map(|s| s.t), t)?;
                self.encoders.push(EncoderSample { t, angle_rad });
            }
            used = true;
        }
        if is(&m.tilt) {
            let ty = expect_type(&msg, &bag, &[MsgType::Imu, MsgType::Vector3Stamped])?;
            let (stamp, roll, pitch) = if ty == MsgType::Imu {
                let imu = Imu::read(&mut cdr(&msg, &bag)?).map_err(e)?;
                let (roll, pitch_ros, _) = rpy_from_quaternion(imu.orientation_xyzw);
                (imu.header.stamp_ns, roll, 0.0 - pitch_ros)
            } else {
                let v = Vector3Stamped::read(&mut cdr(&msg, &bag)?).map_err(e)?;
                (v.header.stamp_ns, v.vector[0], v.vector[1])
            };
            let t = self.time(stamp);
            self.check_order(&msg, self.tilt.last().map(|s| s.t), t)?;
            self.tilt.push(TiltSample {
                t,
                pitch_rad: pitch,
                roll_rad: roll,
            });
            used = true;
        }
        if is(&m.imu_vibration) {
            expect_type(&msg, &bag, &[MsgType::Imu])?;
            let imu = Imu::read(&mut cdr(&msg, &bag)?).map_err(e)?;
            let t = self.time(imu.header.stamp_ns);
            self.check_order(&msg, self.imu_times.last().copied(), t)?;
            self.imu_times.push(t);
            self.imu_values.extend(imu.linear_acceleration);
            used = true;
        }
        for (spec, which) in [
            (&m.sinkage_rel, 0),
            (&m.sinkage_abs, 1),
            (&m.drawbar_pull, 2),
        ] {
            if !is(spec) {
                continue;
            }
            expect_type(&msg, &bag, &[MsgType::Float64])?;
            let v = cdr(&msg, &bag)?.f64().map_err(e)?;
            let t = self.time(i64::try_from(msg.log_time_ns).unwrap_or(i64::MAX));
            match which {
                0 => {
                    self.check_order(&msg, self.sinkage_rel.last().map(|s| s.t), t)?;
                    self.sinkage_rel.push(SinkageSample { t, sinkage_m: v });
                }
                1 => {
                    self.check_order(&msg, self.sinkage_abs.last().map(|s| s.t), t)?;
                    self.sinkage_abs.push(AbsSinkageSample {
                        t,
                        sinkage_m: v.is_finite().then_some(v),
                    });
                }
                _ => {
                    self.check_order(&msg, self.drawbar.last().map(|s| s.t), t)?;
                    self.drawbar.push(DrawbarPullSample { t, force_n: v });
                }
            }
            used = true;
        }
        if is(&m.behavior) {
            expect_type(&msg, &bag, &[MsgType::String])?;
            let text = cdr(&msg, &bag)?.string().map_err(e)?;
            let (start_ns, end_ns, mut b) =
                crate::parse_behavior_json(&text).map_err(|x| msg_err(&msg, &bag, x))?;
            b.start = self.time(start_ns);
            b.end = self.time(end_ns);
            if let Some(last) = self.behavior.last()
                && b.start < last.end
            {
                return Err(msg_err(
                    &msg,
                    &bag,
                    "behavior interval starts before the previous one ends".into(),
                ));
            }
            self.behavior.push(b);
            used = true;
        }
        if let Some(v) = &m.vibration
            && v.topic == topic
        {
            expect_type(&msg, &bag, &[MsgType::AudioDataStamped])?;
            let a = AudioDataStamped::read(&mut cdr(&msg, &bag)?).map_err(e)?;
            self.on_audio(&msg, a.header.stamp_ns, a.data)?;
            used = true;
        }
        for stereo in [true, false] {
            used |= self.on_camera_message(&msg, stereo)?;
        }
        if used {
            *self.report.used.entry(topic.to_owned()).or_insert(0) += 1;
            self.report.bytes_read += msg.data.len() as u64;
        } else {
            *self.report.ignored.entry(topic.to_owned()).or_insert(0) += 1;
        }
        Ok(())
    }

    fn mapped_rate(&self, kind: StreamKind) -> Option<f64> {
        let m = self.mapping;
        let joint = |torque: bool| {
            m.joints
                .iter()
                .find(|j| {
                    if torque {
                        j.torque_joint.is_some()
                    } else {
                        j.wheel_joints.is_some()
                    }
                })
                .and_then(|j| j.rate_hz)
        };
        match kind {
            StreamKind::Odometry => m.odometry.as_ref().and_then(|s| s.rate_hz),
            StreamKind::Torque => joint(true),
            StreamKind::WheelEncoders => joint(false),
            StreamKind::Tilt => m.tilt.as_ref().and_then(|s| s.rate_hz),
            StreamKind::SinkageRel => m.sinkage_rel.as_ref().and_then(|s| s.rate_hz),
            StreamKind::SinkageAbs => m.sinkage_abs.as_ref().and_then(|s| s.rate_hz),
            StreamKind::DrawbarPull => m.drawbar_pull.as_ref().and_then(|s| s.rate_hz),
            StreamKind::VibrationChannels => m.imu_vibration.as_ref().and_then(|s| s.rate_hz),
            _ => None,
        }
    }

    fn vibration_rate(&self) -> Option<u32> {
        self.mapping
            .vibration
            .as_ref()
            .and_then(|v| v.rate_hz)
            .or_else(|| {
                self.bag_manifest
                    .as_ref()
                    .and_then(|m| m.sensor(StreamKind::Vibration))
                    .and_then(|s| s.rate_hz)
                    .map(|r| r.round() as u32)
            })
    }

    fn on_audio(
        &mut self,
        msg: &BagMessage<'_>,
        stamp_ns: i64,
        data: &[u8],
    ) -> Result<(), RosError> {
        let bag = self.bag.clone();
        let e = |m: String| msg_err(msg, &bag, m);
        if !data.len().is_multiple_of(2) {
            return Err(e(format!(
                "{} bytes of audio: 16-bit samples need an even count",
                data.len()
            )));
        }
        let rate = match self.vib_rate {
            Some(r) => r,
            None => {
                let r = self.vibration_rate().ok_or_else(|| {
                    e("the sample rate is unknown: give vibration.rate_hz in the mapping".into())
                })?;
                self.vib_rate = Some(r);
                r
            }
        };
        let t = self.time(stamp_ns).as_nanos();
        match self.vib_start {
            None => {
                self.vib_start = Some(t);
                let path = self.out.join(StreamKind::Vibration.file_name());
                std::fs::create_dir_all(&self.out).map_err(|x| io_err(&self.out, x))?;
                self.vib_writer = Some(VibrationWriter::create(&path, rate)?);
            }
            Some(start) => {
                let expected =
                    start + (self.vib_samples as f64 / f64::from(rate) * 1e9).round() as i64;
                let half_sample = (0.5e9 / f64::from(rate)).ceil() as i64;
                if (t - expected).abs() > half_sample {
                    return Err(e(format!(
                        "audio chunk stamped {:.6} s, but the samples so far end at {:.6} s: a gap or \
                         overlap in the microphone stream",
                        t as f64 * 1e-9,
                        expected as f64 * 1e-9
                    )));
                }
            }
        }
        let samples: Vec<i16> = data
            .chunks_exact(2)
            .map(|b| i16::from_le_bytes([b[0], b[1]]))
            .collect();
        if let Some(w) = self.vib_writer.as_mut() {
            w.write(&samples)?;
        }
        self.vib_samples += samples.len() as u64;
        Ok(())
    }

    /// Handle `msg` if it is one of the camera's topics.
    fn on_camera_message(&mut self, msg: &BagMessage<'_>, stereo: bool) -> Result<bool, RosError> {
        let bag = self.bag.clone();
        let Some(cam) = (if stereo {
            self.stereo.as_ref()
        } else {
            self.belly.as_ref()
        }) else {
            return Ok(false);
        };
        let topic = msg.channel.topic.as_str();
        let spec = cam.spec.clone();
        let read_info = |msg: &BagMessage<'_>| -> Result<CameraInfo, RosError> {
            expect_type(msg, &bag, &[MsgType::CameraInfo])?;
            CameraInfo::read(&mut cdr(msg, &bag)?).map_err(|x| msg_err(msg, &bag, x.to_string()))
        };
        let mut used = false;
        if spec.info == topic {
            let info = read_info(msg)?;
            if let Some(c) = self.cam_mut(stereo) {
                c.info.get_or_insert(info);
            }
            used = true;
        }
        if spec.right_info.as_deref() == Some(topic) {
            let info = read_info(msg)?;
            if let Some(c) = self.cam_mut(stereo) {
                c.right_info.get_or_insert(info);
            }
            used = true;
        }
        if spec.image == topic {
            let (stamp, rgb) = decode_image(msg, &bag)?;
            let t = self.time(stamp).as_nanos();
            let last = self.cam_mut(stereo).and_then(|c| c.times.last().copied());
            self.check_order(msg, last, Timestamp(t))?;
            if let Some(c) = self.cam_mut(stereo) {
                c.slot(t).left = Some(rgb);
            }
            used = true;
        }
        if spec.right_image.as_deref() == Some(topic) {
            let (stamp, rgb) = decode_image(msg, &bag)?;
            let t = self.time(stamp).as_nanos();
            if let Some(c) = self.cam_mut(stereo) {
                c.slot(t).right = Some(rgb);
            }
            used = true;
        }
        if spec.range.as_deref() == Some(topic) {
            let info = self.cam_mut(stereo).and_then(|c| c.info.clone());
            let (stamp, pts) = decode_range(msg, &bag, info.as_ref())?;
            let t = self.time(stamp).as_nanos();
            if let Some(c) = self.cam_mut(stereo) {
                c.slot(t).points = Some(pts);
            }
            used = true;
        }
        if used {
            self.flush_camera(stereo, false, Some(msg))?;
        }
        Ok(used)
    }

    fn cam_mut(&mut self, stereo: bool) -> Option<&mut CameraState> {
        if stereo {
            self.stereo.as_mut()
        } else {
            self.belly.as_mut()
        }
    }

    /// Write the frames that are complete (or, at the end or once a newer
    /// frame is complete, the ones that never will be).
    fn flush_camera(
        &mut self,
        stereo: bool,
        at_end: bool,
        msg: Option<&BagMessage<'_>>,
    ) -> Result<(), RosError> {
        loop {
            let Some(cam) = self.cam_mut(stereo) else {
                return Ok(());
            };
            let Some((&t, first)) = cam.pending.iter().next() else {
                return Ok(());
            };
            let newer_complete = cam.pending.iter().skip(1).any(|(_, f)| cam.complete(f));
            if !(cam.complete(first) || at_end || newer_complete) {
                return Ok(());
            }
            let Some(frame) = cam.pending.remove(&t) else {
                return Ok(());
            };
            let usable = frame.left.is_some()
                && (frame.points.is_some() || frame.right.is_some() || !stereo);
            if !usable {
                self.report.unpaired_images += 1;
                continue;
            }
            self.write_frame(stereo, t, frame, msg)?;
        }
    }

    fn camera_entry(&self, stereo: bool) -> Result<LogCamera, RosError> {
        let (name, cam) = if stereo {
            (STEREO_CAMERA, self.stereo.as_ref())
        } else {
            (BELLY_CAMERA, self.belly.as_ref())
        };
        let Some(cam) = cam else {
            return Err(RosError::Invalid {
                what: name.to_owned(),
                message: "camera is not mapped".into(),
            });
        };
        let from_bag = self
            .bag_manifest
            .as_ref()
            .and_then(|m| m.cameras.iter().find(|c| c.name == name));
        let info = cam.info.as_ref().ok_or_else(|| RosError::Topic {
            path: self.bag.clone(),
            topic: cam.spec.info.clone(),
            message: "no CameraInfo arrived before the first complete frame".into(),
        })?;
        let body_from_camera: RigidTransform = cam
            .spec
            .body_from_camera
            .or_else(|| from_bag.map(|c| c.body_from_camera))
            .ok_or_else(|| RosError::Mapping {
                path: self.mapping.path.clone(),
                message: format!(
                    "{}: give body_from_camera (the bag has no terralearn manifest to take it from)",
                    if stereo { "stereo" } else { "belly" }
                ),
            })?;
        let baseline = cam.right_info.as_ref().and_then(|r| {
            let fx = r.p[0];
            (fx != 0.0 && r.p[3] != 0.0).then(|| -r.p[3] / fx)
        });
        Ok(LogCamera {
            name: name.to_owned(),
            folder: if stereo { "stereo" } else { "belly" }.to_owned(),
            rate_hz: cam
                .spec
                .rate_hz
                .or(from_bag.map(|c| c.rate_hz))
                .unwrap_or(1.0),
            width_px: info.width,
            height_px: info.height,
            fx_px: info.k[0],
            fy_px: info.k[4],
            cx_px: info.k[2],
            cy_px: info.k[5],
            body_from_camera,
            description: from_bag.map(|c| c.description.clone()).unwrap_or_default(),
            stereo_baseline_m: if stereo {
                from_bag.and_then(|c| c.stereo_baseline_m).or(baseline)
            } else {
                None
            },
        })
    }

    fn write_frame(
        &mut self,
        stereo: bool,
        t_ns: i64,
        f: PendingFrame,
        msg: Option<&BagMessage<'_>>,
    ) -> Result<(), RosError> {
        let entry = self.camera_entry(stereo)?;
        let mut manifest = Manifest::new(
            Platform::Rover,
            "import",
            0,
            terra_log::RoverGeometry::tortoise(),
            TimeSpan {
                start: Timestamp::ZERO,
                end: Timestamp::ZERO,
            },
        );
        if stereo && f.right.is_some() && entry.stereo_baseline_m.is_none() {
            return Err(RosError::Invalid {
                what: self.bag.display().to_string(),
                message: "stereo right images need a baseline: the right CameraInfo's p[3] is 0"
                    .into(),
            });
        }
        manifest.cameras.push(entry);
        let bag = self.bag.clone();
        let size_err = |what: &str, hw: (usize, usize), cam: &LogCamera| -> RosError {
            let text = format!(
                "{what} is {} x {} pixels, the CameraInfo says {} x {}",
                hw.1, hw.0, cam.width_px, cam.height_px
            );
            match msg {
                Some(m) => msg_err(m, &bag, text),
                None => RosError::Invalid {
                    what: bag.display().to_string(),
                    message: text,
                },
            }
        };
        let cam = &manifest.cameras[0];
        let hw = (cam.height_px as usize, cam.width_px as usize);
        let Some(left) = f.left else { return Ok(()) };
        let dims = |a: &ArrayView3<'_, u8>| (a.dim().0, a.dim().1);
        if dims(&left.view()) != hw {
            return Err(size_err("an image", dims(&left.view()), cam));
        }
        let k = self.cam_mut(stereo).map_or(0, |c| c.times.len());
        if stereo {
            match f.points {
                Some(points) => {
                    let (ph, pw, _) = points.dim();
                    if (ph, pw) != hw {
                        return Err(size_err("a range image", (ph, pw), cam));
                    }
                    terra_log::write_stereo_frame(
                        &self.out,
                        &manifest,
                        k,
                        &terra_log::StereoFrame {
                            left_rgb: left,
                            points_in_camera_m: points,
                        },
                    )?;
                }
                None => {
                    let path = terra_log::camera::stereo_left_path(&self.out, k);
                    terra_log::camera::create_parent(&path)?;
                    let png = terra_log::camera::encode_png_rgb(&path, &left)?;
                    std::fs::write(&path, png).map_err(|x| io_err(&path, x))?;
                }
            }
            if let Some(right) = f.right {
                if dims(&right.view()) != hw {
                    return Err(size_err("a right image", dims(&right.view()), cam));
                }
                terra_log::write_stereo_right(&self.out, &manifest, k, &right)?;
            }
            self.report.stereo_frames += 1;
        } else {
            terra_log::write_belly_frame(&self.out, &manifest, k, &left)?;
            self.report.belly_frames += 1;
        }
        if let Some(c) = self.cam_mut(stereo) {
            c.times.push(Timestamp(t_ns));
        }
        Ok(())
    }

    fn finish(mut self) -> Result<ImportReport, RosError> {
        for stereo in [true, false] {
            self.flush_camera(stereo, true, None)?;
        }
        for t in self.mapping.topics() {
            if !self.mapping.missing_topics_ok && !self.report.used.contains_key(t) {
                return Err(RosError::Topic {
                    path: self.bag.clone(),
                    topic: t.to_owned(),
                    message: "mapped, but the bag has no messages on it".into(),
                });
            }
        }
        let bag_manifest = self.bag_manifest.clone();
        let rover = self
            .mapping
            .rover
            .clone()
            .or_else(|| bag_manifest.as_ref().map(|m| m.rover.clone()))
            .ok_or_else(|| RosError::Mapping {
                path: self.mapping.path.clone(),
                message: "give [rover] (the bag has no terralearn manifest to take it from)".into(),
            })?;
        let scenario = self
            .mapping
            .dataset
            .as_ref()
            .map(|d| d.name.clone())
            .or_else(|| bag_manifest.as_ref().map(|m| m.scenario.clone()))
            .unwrap_or_else(|| "mcap".to_owned());
        let mut cameras = Vec::new();
        for stereo in [true, false] {
            let has = self.cam_mut(stereo).is_some_and(|c| !c.times.is_empty());
            if has {
                let mut entry = self.camera_entry(stereo)?;
                let times = &self
                    .cam_mut(stereo)
                    .map(|c| c.times.clone())
                    .unwrap_or_default();
                if self
                    .cam_mut(stereo)
                    .is_some_and(|c| c.spec.rate_hz.is_none())
                    && !bag_manifest
                        .as_ref()
                        .is_some_and(|m| m.cameras.iter().any(|c| c.name == entry.name))
                {
                    entry.rate_hz = measured_rate(times).unwrap_or(entry.rate_hz);
                }
                cameras.push(entry);
            }
        }
        let mut log = SensorLog::new(Manifest::new(
            bag_manifest
                .as_ref()
                .map_or(Platform::Rover, |m| m.platform),
            scenario,
            bag_manifest.as_ref().map_or(0, |m| m.seed),
            rover,
            TimeSpan {
                start: Timestamp::ZERO,
                end: Timestamp::ZERO,
            },
        ));
        if let Some(angles_topic) = self
            .mapping
            .odometry
            .as_ref()
            .and_then(|o| o.angles_topic.clone())
        {
            for s in &mut self.odometry {
                let [roll, pitch, yaw] =
                    *self
                        .angles
                        .get(&s.t.as_nanos())
                        .ok_or_else(|| RosError::Topic {
                            path: self.bag.clone(),
                            topic: angles_topic.clone(),
                            message: format!(
                                "no angles stamped {:.9} s, the time of an odometry message",
                                s.t.as_secs_f64()
                            ),
                        })?;
                s.pose.roll_rad = roll;
                s.pose.pitch_rad = pitch;
                s.pose.yaw_rad = yaw;
            }
        }
        log.odometry = nonempty(std::mem::take(&mut self.odometry));
        log.torque = nonempty(std::mem::take(&mut self.torque));
        log.wheel_encoders = nonempty(std::mem::take(&mut self.encoders));
        log.tilt = nonempty(std::mem::take(&mut self.tilt));
        log.sinkage_rel = nonempty(std::mem::take(&mut self.sinkage_rel));
        log.sinkage_abs = nonempty(std::mem::take(&mut self.sinkage_abs));
        log.drawbar_pull = nonempty(std::mem::take(&mut self.drawbar));
        log.behavior = nonempty(std::mem::take(&mut self.behavior));
        if !self.imu_times.is_empty() {
            log.vibration_channels = Some(ChannelStream {
                channels: ["accel_x", "accel_y", "accel_z"]
                    .map(|n| Channel::new(n, "m/s^2"))
                    .to_vec(),
                times: std::mem::take(&mut self.imu_times),
                values: std::mem::take(&mut self.imu_values),
            });
        }
        if let (Some(w), Some(start), Some(rate)) =
            (self.vib_writer.take(), self.vib_start, self.vib_rate)
        {
            let samples: VibrationSamples = w.finish()?;
            let from_bag = bag_manifest
                .as_ref()
                .and_then(|m| m.sensor(StreamKind::Vibration));
            let spec = self.mapping.vibration.as_ref();
            let full_scale = spec
                .and_then(|v| v.full_scale)
                .or(from_bag.and_then(|s| s.full_scale))
                .ok_or_else(|| RosError::Mapping {
                    path: self.mapping.path.clone(),
                    message: "vibration: give full_scale (the bag has no terralearn manifest)"
                        .into(),
                })?;
            let unit = spec
                .and_then(|v| v.full_scale_unit.clone())
                .or(from_bag.and_then(|s| s.full_scale_unit.clone()))
                .unwrap_or_else(|| "m/s^2".to_owned());
            let _ = rate;
            log.vibration = Some(VibrationStream {
                sample_rate_hz: rate,
                start: Timestamp(start),
                full_scale,
                full_scale_unit: unit,
                samples,
            });
        }
        log.stereo_frames = self.stereo.as_ref().and_then(|c| nonempty(c.times.clone()));
        log.belly_frames = self.belly.as_ref().and_then(|c| nonempty(c.times.clone()));
        log.manifest.cameras = cameras;
        // Sensors, their rates and the time span.
        let mut sensors = Vec::new();
        for kind in StreamKind::ALL {
            if !log.has_stream(kind) {
                continue;
            }
            let from_bag = bag_manifest.as_ref().and_then(|m| m.sensor(kind)).cloned();
            let info = match from_bag {
                Some(i) => i,
                None => {
                    let rate = if kind == StreamKind::Behavior {
                        None
                    } else {
                        self.mapped_rate(kind)
                            .or_else(|| log.stream_summary(kind).and_then(|s| s.measured_rate_hz()))
                    };
                    let mut i = SensorInfo::new(kind, rate);
                    if kind == StreamKind::Vibration
                        && let Some(v) = &log.vibration
                    {
                        i.rate_hz = Some(f64::from(v.sample_rate_hz));
                        i.full_scale = Some(v.full_scale);
                        i.full_scale_unit = Some(v.full_scale_unit.clone());
                    }
                    if kind == StreamKind::VibrationChannels
                        && let Some(c) = &log.vibration_channels
                    {
                        i.channels = c.channels.clone();
                    }
                    i
                }
            };
            sensors.push(info);
        }
        log.manifest.sensors = sensors;
        log.manifest.time_span = match bag_manifest.as_ref() {
            Some(m) => m.time_span,
            None => span_of(&log),
        };
        let mut notes = bag_manifest
            .as_ref()
            .map(|m| m.notes.clone())
            .unwrap_or_default();
        if let Some(d) = &self.mapping.dataset
            && let Some(src) = &d.source
        {
            notes.push(format!("source: {src}"));
        }
        if bag_manifest.is_none() {
            let origin = self.origin_ns.unwrap_or(0);
            let note = format!(
                "imported from the MCAP bag {}; time 0 is bag time {origin} ns",
                self.bag
                    .file_name()
                    .map_or_else(String::new, |f| f.to_string_lossy().into_owned())
            );
            self.report.notes.push(note.clone());
            notes.push(note);
        } else {
            self.report.notes.push(
                "manifest (rover, mounting, rates) taken from the bag's terralearn metadata".into(),
            );
        }
        log.manifest.notes = notes;
        terra_log::begin_log(&self.out, &log)?;
        terra_log::write_sensor_streams(&self.out, &log)?;
        terra_log::commit_manifest(&self.out, &log)?;
        self.report.log_dir = self.out.clone();
        Ok(self.report)
    }
}

/// The span of every sample of `log` (streams, microphone, frames).
fn span_of(log: &SensorLog) -> TimeSpan {
    let mut first: Option<Timestamp> = None;
    let mut last: Option<Timestamp> = None;
    let mut add = |a: Option<Timestamp>, b: Option<Timestamp>| {
        if let Some(a) = a {
            first = Some(first.map_or(a, |f| f.min(a)));
        }
        if let Some(b) = b {
            last = Some(last.map_or(b, |l| l.max(b)));
        }
    };
    for kind in StreamKind::ALL {
        if let Some(s) = log.stream_summary(kind) {
            add(s.first, s.last);
        }
    }
    for times in [&log.stereo_frames, &log.belly_frames]
        .into_iter()
        .flatten()
    {
        add(times.first().copied(), times.last().copied());
    }
    if let Some(b) = &log.behavior {
        add(b.first().map(|b| b.start), b.last().map(|b| b.end));
    }
    let start = first.unwrap_or(Timestamp::ZERO);
    TimeSpan {
        start,
        end: last.unwrap_or(start),
    }
}

fn nonempty<T>(v: Vec<T>) -> Option<Vec<T>> {
    (!v.is_empty()).then_some(v)
}

fn measured_rate(times: &[Timestamp]) -> Option<f64> {
    let (first, last) = (times.first()?, times.last()?);
    let span = (last.as_nanos() - first.as_nanos()) as f64 * 1e-9;
    (times.len() > 1 && span > 0.0).then(|| (times.len() - 1) as f64 / span)
}

/// Import the bag at `bag` into a log folder `out` as `mapping` says.
///
/// # Errors
/// [`RosError`] naming the bag, topic and message index (or the mapping).
pub fn import_bag(bag: &Path, mapping: &McapMapping, out: &Path) -> Result<ImportReport, RosError> {
    // A first look for the terralearn manifest (metadata may come anywhere).
    let metadata = read_bag(bag, |_| Ok(()))?;
    let bag_manifest = match metadata
        .get(topics::METADATA)
        .and_then(|m| m.get("manifest"))
    {
        Some(json) => {
            Some(
                serde_json::from_str::<Manifest>(json).map_err(|e| RosError::Invalid {
                    what: format!("{}: metadata {}", bag.display(), topics::METADATA),
                    message: format!("manifest is not a terralearn manifest: {e}"),
                })?,
            )
        }
        None => None,
    };
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    terra_log::remove_if_present(&out.join(terra_log::MANIFEST_FILE))?;
    let mut imp = Importer {
        mapping,
        bag: bag.to_owned(),
        out: out.to_owned(),
        origin_ns: bag_manifest.as_ref().map(|_| 0),
        odometry: Vec::new(),
        angles: BTreeMap::new(),
        torque: Vec::new(),
        encoders: Vec::new(),
        tilt: Vec::new(),
        sinkage_rel: Vec::new(),
        sinkage_abs: Vec::new(),
        drawbar: Vec::new(),
        behavior: Vec::new(),
        imu_times: Vec::new(),
        imu_values: Vec::new(),
        vib_writer: None,
        vib_start: None,
        vib_samples: 0,
        vib_rate: None,
        stereo: mapping.stereo.clone().map(CameraState::new),
        belly: mapping.belly.clone().map(CameraState::new),
        bag_manifest,
        report: ImportReport::default(),
    };
    read_bag(bag, |m| imp.on_message(m))?;
    imp.finish()
}
