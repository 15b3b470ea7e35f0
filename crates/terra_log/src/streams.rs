//! In-memory sensor streams: one typed sample struct per `.npy` row.
//!
//! Time stamps are [`Timestamp`]s (integer ns) in memory and `t_s` float64
//! seconds on disk; the conversion is exact for logs shorter than ~10^6 s.

use serde::{Deserialize, Serialize};
use terra_core::{Timestamp, frames::Pose};

use crate::channels::{ChannelStream, TerrainAnnotation};
use crate::manifest::{Manifest, StreamKind};

/// One right-front wheel torque reading (`torque.npy` row `[t_s, torque_nm]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueSample {
    /// Time of the reading.
    pub t: Timestamp,
    /// Motor-side wheel torque, N m (positive drives the rover forward).
    pub torque_nm: f64,
}

/// One reading of all four wheel encoders
/// (`wheel_encoders.npy` row `[t_s, fl, fr, rl, rr]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderSample {
    /// Time of the reading.
    pub t: Timestamp,
    /// Cumulative wheel rotation angle, rad, in [`crate::WHEEL_ORDER`]
    /// (positive = rolling forward; unwrapped, starts near 0). NaN marks a
    /// wheel that does not exist (testbed: only FR is used).
    pub angle_rad: [f64; 4],
}

/// One sinkage reading (`sinkage_rel.npy` row `[t_s, sinkage_m]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinkageSample {
    /// Time of the reading.
    pub t: Timestamp,
    /// Sinkage of the right-front wheel, m (positive = rim below the surface).
    pub sinkage_m: f64,
}

/// One belly-camera frame's absolute sinkage (`sinkage_abs.npy` row
/// `[t_s, sinkage_m]`, NaN where the frame gave no measurement).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbsSinkageSample {
    /// Time of the camera frame.
    pub t: Timestamp,
    /// Absolute sinkage of the right-front wheel, m; `None` when the
    /// wheel-terrain interface could not be measured in that frame.
    pub sinkage_m: Option<f64>,
}

/// One two-axis tilt reading (`tilt.npy` row `[t_s, pitch_rad, roll_rad]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltSample {
    /// Time of the reading.
    pub t: Timestamp,
    /// Body pitch, rad (positive = nose up).
    pub pitch_rad: f64,
    /// Body roll, rad (positive = right side down).
    pub roll_rad: f64,
}

/// A time-stamped pose (`odometry.npy` and `truth/poses.npy` row
/// `[t_s, x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad]`, world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// Time of the pose.
    pub t: Timestamp,
    /// Body pose in the world frame (`world_from_rover`).
    pub pose: Pose,
}

/// One drawbar-pull force reading of the testbed
/// (`drawbar_pull.npy` row `[t_s, force_n]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawbarPullSample {
    /// Time of the reading.
    pub t: Timestamp,
    /// Net horizontal force of the wheel on the carriage, N (positive = pulling forward).
    pub force_n: f64,
}

/// A commanded behavior (thesis 2.2.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Behavior {
    /// Normal driving, all wheels at 3 cm/s.
    Normal,
    /// Behavior 1, "Incremental Slip".
    IncrementalSlip,
    /// Behavior 2, "Stop and Spin".
    StopAndSpin,
    /// A run of the lab testbed at a commanded slip (App. C).
    Testbed,
}

impl Behavior {
    /// Every behavior, in file order.
    pub const ALL: [Behavior; 4] = [
        Behavior::Normal,
        Behavior::IncrementalSlip,
        Behavior::StopAndSpin,
        Behavior::Testbed,
    ];

    /// The snake_case name used in `behavior.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Behavior::Normal => "normal",
            Behavior::IncrementalSlip => "incremental_slip",
            Behavior::StopAndSpin => "stop_and_spin",
            Behavior::Testbed => "testbed",
        }
    }

    /// Parse a snake_case name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|b| b.name() == name)
    }
}

impl std::fmt::Display for Behavior {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A state within a behavior (thesis 2.2.2.1, Behaviors 1 and 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum BehaviorState {
    /// Driving all wheels at the same speed (commanded slip 0).
    Drive,
    /// Incremental Slip, first 3 s: commanded slip 0.33.
    Slip33,
    /// Incremental Slip, second 3 s: commanded slip 0.5.
    Slip50,
    /// Incremental Slip, last 3 s: commanded slip 0.67.
    Slip67,
    /// Stop and Spin: all wheels braked (1 s).
    Stop,
    /// Stop and Spin: right-front wheel spins, others braked (slip 1, 4 s).
    Spin,
    /// Testbed run at the commanded slip of the row.
    Run,
}

impl BehaviorState {
    /// Every state, in file order.
    pub const ALL: [BehaviorState; 7] = [
        BehaviorState::Drive,
        BehaviorState::Slip33,
        BehaviorState::Slip50,
        BehaviorState::Slip67,
        BehaviorState::Stop,
        BehaviorState::Spin,
        BehaviorState::Run,
    ];

    /// The snake_case name used in `behavior.csv`.
    pub fn name(self) -> &'static str {
        match self {
            BehaviorState::Drive => "drive",
            BehaviorState::Slip33 => "slip_33",
            BehaviorState::Slip50 => "slip_50",
            BehaviorState::Slip67 => "slip_67",
            BehaviorState::Stop => "stop",
            BehaviorState::Spin => "spin",
            BehaviorState::Run => "run",
        }
    }

    /// Parse a snake_case name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.name() == name)
    }
}

impl std::fmt::Display for BehaviorState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One commanded behavior-state interval (`behavior.csv` row
/// `t_start_s,t_end_s,behavior,state,commanded_slip`). Intervals are in
/// time order and do not overlap; `start < end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BehaviorInterval {
    /// Start of the state (inclusive).
    pub start: Timestamp,
    /// End of the state (exclusive).
    pub end: Timestamp,
    /// The behavior being executed.
    pub behavior: Behavior,
    /// The state within the behavior.
    pub state: BehaviorState,
    /// Commanded slip ratio of the right-front wheel, 0..=1 (1 = pure spin;
    /// 0 while driving normally or stopped).
    pub commanded_slip: f64,
}

/// The contact-microphone recording (`vibration.wav`, 16-bit mono PCM).
#[derive(Debug, Clone, PartialEq)]
pub struct VibrationStream {
    /// Sample rate, Hz (44 100 for TORTOISE, thesis 2.1.3).
    pub sample_rate_hz: u32,
    /// Time of sample 0; sample `k` is at `start + k / sample_rate_hz`.
    pub start: Timestamp,
    /// Physical value of full scale (`i16::MAX`), in `full_scale_unit`.
    pub full_scale: f64,
    /// Unit of `full_scale`, e.g. `"m/s^2"`.
    pub full_scale_unit: String,
    /// Raw samples: in memory, or left in a checked WAV file and read in
    /// chunks ([`VibrationStream::for_each_chunk`]), so a traverse of any
    /// length fits in memory.
    pub samples: VibrationSamples,
}

/// Where the samples of a [`VibrationStream`] are.
#[derive(Debug, Clone, PartialEq)]
pub enum VibrationSamples {
    /// Loaded into memory.
    Memory(Vec<i16>),
    /// In a 16-bit mono PCM WAV file whose header was checked against its
    /// size when this was made ([`crate::VibrationReader`],
    /// [`crate::VibrationWriter`]); read on demand.
    Wav {
        /// The file.
        path: std::path::PathBuf,
        /// Number of samples in it.
        len: usize,
    },
}

impl VibrationSamples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            VibrationSamples::Memory(v) => v.len(),
            VibrationSamples::Wav { len, .. } => *len,
        }
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The samples when they are in memory.
    pub fn in_memory(&self) -> Option<&[i16]> {
        match self {
            VibrationSamples::Memory(v) => Some(v),
            VibrationSamples::Wav { .. } => None,
        }
    }
}

impl From<Vec<i16>> for VibrationSamples {
    fn from(v: Vec<i16>) -> Self {
        VibrationSamples::Memory(v)
    }
}

impl VibrationStream {
    /// Duration covered, s (`samples.len() / sample_rate_hz`).
    pub fn duration_s(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.sample_rate_hz.max(1))
    }

    /// Call `f(first_index, chunk)` on consecutive chunks of at most
    /// `chunk_len` samples (the last may be shorter), reading a WAV-backed
    /// stream piece by piece, so memory stays at one chunk.
    ///
    /// # Errors
    /// [`crate::LogError`] naming the WAV file when it cannot be read (or
    /// has changed since it was checked), or whatever `f` returns.
    pub fn for_each_chunk<E: From<crate::LogError>>(
        &self,
        chunk_len: usize,
        mut f: impl FnMut(usize, &[i16]) -> Result<(), E>,
    ) -> Result<(), E> {
        let chunk_len = chunk_len.max(1);
        match &self.samples {
            VibrationSamples::Memory(v) => {
                for (k, chunk) in v.chunks(chunk_len).enumerate() {
                    f(k * chunk_len, chunk)?;
                }
                Ok(())
            }
            VibrationSamples::Wav { path, len } => {
                let mut reader = crate::vibration::VibrationReader::open_wav(path)?;
                if reader.len() != *len {
                    return Err(crate::LogError::Wav {
                        path: path.clone(),
                        message: format!(
                            "holds {} samples, {len} when the log was opened (changed on disk?)",
                            reader.len()
                        ),
                    }
                    .into());
                }
                let mut first = 0;
                loop {
                    let chunk = reader.read_chunk(chunk_len)?;
                    if chunk.is_empty() {
                        return Ok(());
                    }
                    f(first, &chunk)?;
                    first += chunk.len();
                }
            }
        }
    }

    /// Sample `k` in physical units.
    /// `None` past the end or when the samples are not in memory.
    pub fn physical(&self, k: usize) -> Option<f64> {
        self.samples
            .in_memory()?
            .get(k)
            .map(|&s| f64::from(s) / f64::from(i16::MAX) * self.full_scale)
    }

    /// Time stamp of sample `k`.
    pub fn time_of(&self, k: usize) -> Timestamp {
        let rate = i128::from(self.sample_rate_hz.max(1));
        // i128: k * 1e9 overflows i64 only past ~9e9 samples, but be safe.
        let offset_ns = (k as i128 * 1_000_000_000) / rate;
        Timestamp(
            self.start
                .0
                .saturating_add(offset_ns.min(i128::from(i64::MAX)) as i64),
        )
    }

    /// The index range of samples in `[from, to)`.
    pub fn index_range(&self, from: Timestamp, to: Timestamp) -> std::ops::Range<usize> {
        let rate = self.sample_rate_hz as f64;
        let idx = |t: Timestamp| {
            let k = (crate::seconds_between(self.start, t) * rate).ceil();
            (k.max(0.0) as usize).min(self.samples.len())
        };
        let (a, b) = (idx(from), idx(to));
        a..b.max(a)
    }
}

/// The sensor part of a log: what the rover itself measured.
///
/// A stream is `Some` exactly when [`Manifest::sensors`] lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorLog {
    /// The manifest.
    pub manifest: Manifest,
    /// Contact microphone.
    pub vibration: Option<VibrationStream>,
    /// Right-front wheel torque, 26.7 Hz.
    pub torque: Option<Vec<TorqueSample>>,
    /// Wheel encoders, 26.7 Hz.
    pub wheel_encoders: Option<Vec<EncoderSample>>,
    /// Commanded behavior states.
    pub behavior: Option<Vec<BehaviorInterval>>,
    /// Belly-camera absolute sinkage, 2 Hz, one row per camera frame.
    pub sinkage_abs: Option<Vec<AbsSinkageSample>>,
    /// Relative sinkage from suspension geometry, 26.7 Hz.
    pub sinkage_rel: Option<Vec<SinkageSample>>,
    /// Body pitch and roll, 26.7 Hz.
    pub tilt: Option<Vec<TiltSample>>,
    /// The rover's own pose estimate, 26.7 Hz.
    pub odometry: Option<Vec<PoseSample>>,
    /// Testbed drawbar-pull force sensor.
    pub drawbar_pull: Option<Vec<DrawbarPullSample>>,
    /// Stereo frame times (`stereo/frames.npy`), frame `k` at index `k`;
    /// pixels via [`crate::read_stereo_frame`].
    pub stereo_frames: Option<Vec<Timestamp>>,
    /// Belly-camera frame times (`belly/frames.npy`); pixels via
    /// [`crate::read_belly_frame`].
    pub belly_frames: Option<Vec<Timestamp>>,
    /// Multi-channel vibration at any rate (format v2), e.g. IMU axes.
    pub vibration_channels: Option<ChannelStream>,
    /// Torque per wheel or motor, N m (format v2).
    pub wheel_torque: Option<ChannelStream>,
    /// Rim speed per wheel or motor, m/s (format v2).
    pub wheel_speed: Option<ChannelStream>,
    /// Terrain annotations (hand labels; format v2). Sensor-side: what a
    /// person said about the recording, not simulator truth.
    pub terrain_labels: Option<Vec<TerrainAnnotation>>,
}

impl SensorLog {
    /// An empty log (no streams) with this manifest.
    pub fn new(manifest: Manifest) -> Self {
        SensorLog {
            manifest,
            vibration: None,
            torque: None,
            wheel_encoders: None,
            behavior: None,
            sinkage_abs: None,
            sinkage_rel: None,
            tilt: None,
            odometry: None,
            drawbar_pull: None,
            stereo_frames: None,
            belly_frames: None,
            vibration_channels: None,
            wheel_torque: None,
            wheel_speed: None,
            terrain_labels: None,
        }
    }

    /// The channel stream of `kind` (`None` for other kinds or when absent).
    pub fn channel_stream(&self, kind: StreamKind) -> Option<&ChannelStream> {
        match kind {
            StreamKind::VibrationChannels => self.vibration_channels.as_ref(),
            StreamKind::WheelTorque => self.wheel_torque.as_ref(),
            StreamKind::WheelSpeed => self.wheel_speed.as_ref(),
            _ => None,
        }
    }

    /// The oldest format version that can hold this log: 1 unless a
    /// stream (or a camera, [`crate::CameraInfo::min_version`]) of a later
    /// version is present.
    pub fn required_format_version(&self) -> u32 {
        let streams = StreamKind::ALL
            .iter()
            .filter(|k| self.has_stream(**k))
            .map(|k| k.min_version());
        let cameras = self
            .manifest
            .cameras
            .iter()
            .map(crate::CameraInfo::min_version);
        streams.chain(cameras).max().unwrap_or(1)
    }

    /// Whether the stream `kind` is present.
    pub fn has_stream(&self, kind: StreamKind) -> bool {
        self.stream_summary(kind).is_some()
    }

    /// Sample count, first and last time stamp of a present stream
    /// (behavior: interval count, first start, last end).
    pub fn stream_summary(&self, kind: StreamKind) -> Option<StreamSummary> {
        fn of<T>(v: &Option<Vec<T>>, t: impl Fn(&T) -> Timestamp) -> Option<StreamSummary> {
            v.as_ref().map(|v| StreamSummary {
                count: v.len(),
                first: v.first().map(&t),
                last: v.last().map(&t),
            })
        }
        match kind {
            StreamKind::Vibration => self.vibration.as_ref().map(|v| StreamSummary {
                count: v.samples.len(),
                first: (!v.samples.is_empty()).then_some(v.start),
                last: v.samples.len().checked_sub(1).map(|k| v.time_of(k)),
            }),
            StreamKind::Torque => of(&self.torque, |s| s.t),
            StreamKind::WheelEncoders => of(&self.wheel_encoders, |s| s.t),
            StreamKind::Behavior => self.behavior.as_ref().map(|v| StreamSummary {
                count: v.len(),
                first: v.first().map(|b| b.start),
                last: v.last().map(|b| b.end),
            }),
            StreamKind::SinkageAbs => of(&self.sinkage_abs, |s| s.t),
            StreamKind::SinkageRel => of(&self.sinkage_rel, |s| s.t),
            StreamKind::Tilt => of(&self.tilt, |s| s.t),
            StreamKind::Odometry => of(&self.odometry, |s| s.t),
            StreamKind::DrawbarPull => of(&self.drawbar_pull, |s| s.t),
            StreamKind::VibrationChannels | StreamKind::WheelTorque | StreamKind::WheelSpeed => {
                self.channel_stream(kind).map(|c| StreamSummary {
                    count: c.len(),
                    first: c.times.first().copied(),
                    last: c.times.last().copied(),
                })
            }
            StreamKind::TerrainLabels => self.terrain_labels.as_ref().map(|v| StreamSummary {
                count: v.len(),
                first: v.first().map(|a| a.start),
                last: v.last().map(|a| a.end),
            }),
        }
    }
}

/// Count and time extent of one stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamSummary {
    /// Number of samples (rows, WAV samples or intervals).
    pub count: usize,
    /// First time stamp, if any sample.
    pub first: Option<Timestamp>,
    /// Last time stamp, if any sample.
    pub last: Option<Timestamp>,
}

impl StreamSummary {
    /// `last - first` in seconds (0 for fewer than two samples).
    pub fn duration_s(&self) -> f64 {
        match (self.first, self.last) {
            (Some(a), Some(b)) => crate::seconds_between(a, b),
            _ => 0.0,
        }
    }

    /// Measured rate `(count - 1) / duration`, Hz; `None` for fewer than two
    /// samples or zero duration.
    pub fn measured_rate_hz(&self) -> Option<f64> {
        let d = self.duration_s();
        (self.count >= 2 && d > 0.0).then(|| (self.count - 1) as f64 / d)
    }
}

/// Horizontal path length of a pose series, m: the sum of world-frame
/// `(x, y)` distances between consecutive poses (the vertical is left out,
/// as in "distance driven").
///
/// ```
/// use terra_core::{frames::Pose, Timestamp};
/// use terra_log::{path_length_xy_m, PoseSample};
/// let p = |t: i64, x: f64, y: f64| PoseSample { t: Timestamp(t), pose: Pose::from_xyz_rpy([x, y, 0.0], [0.0; 3]) };
/// assert_eq!(path_length_xy_m(&[p(0, 0.0, 0.0), p(1, 3.0, 4.0), p(2, 3.0, 5.0)]), 6.0);
/// ```
pub fn path_length_xy_m(poses: &[PoseSample]) -> f64 {
    poses
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].pose.position_m, w[1].pose.position_m);
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .sum()
}
