//! The ROS 2 message types terralearn reads and writes, with their `ros2msg`
//! schema texts (as rosbag2 stores them in MCAP: the definition, then each
//! dependency after a line of `=` and `MSG: pkg/Type`).
//!
//! Decoding borrows byte payloads (`uint8[] data` of images, clouds and
//! audio) from the message; everything else is owned. Field order and types
//! follow the `.msg` files of ROS 2 (Humble and later) and of
//! `foxglove_msgs`; the schema texts below are written from those
//! definitions and checked by the official Python decoder in the tests.

use crate::cdr::{CdrError, CdrField, CdrReader, CdrWriter};

/// A message (or nested) struct whose fields, in wire order, are each a
/// [`CdrField`]: the struct as written, plus its `read` (decode the fields
/// in order) and `write` (encode them in order), so a message's layout is
/// listed once.
macro_rules! cdr_struct {
    ($(#[$meta:meta])* pub struct $name:ident<$lt:lifetime> {
        $($(#[$fmeta:meta])* pub $field:ident: $ty:ty,)*
    }) => {
        $(#[$meta])*
        pub struct $name<$lt> {
            $($(#[$fmeta])* pub $field: $ty,)*
        }
        impl<$lt> $name<$lt> {
            cdr_struct!(@methods $lt, $($field)*);
        }
    };
    ($(#[$meta:meta])* pub struct $name:ident {
        $($(#[$fmeta:meta])* pub $field:ident: $ty:ty,)*
    }) => {
        $(#[$meta])*
        pub struct $name {
            $($(#[$fmeta])* pub $field: $ty,)*
        }
        impl $name {
            cdr_struct!(@methods '_, $($field)*);
        }
    };
    (@methods $lt:lifetime, $($field:ident)*) => {
        /// Decode.
        pub fn read(r: &mut CdrReader<$lt>) -> Result<Self, CdrError> {
            Ok(Self {
                $($field: CdrField::read_cdr(r)?,)*
            })
        }
        /// Encode.
        pub fn write(&self, w: &mut CdrWriter) {
            $(CdrField::write_cdr(&self.$field, w);)*
        }
    };
}

/// `builtin_interfaces/Time` as integer nanoseconds.
pub fn read_time(r: &mut CdrReader<'_>) -> Result<i64, CdrError> {
    let sec = i64::from(r.i32()?);
    let nanosec = i64::from(r.u32()?);
    Ok(sec * 1_000_000_000 + nanosec)
}

/// Write integer nanoseconds as `builtin_interfaces/Time` (seconds
/// floor-divided, so negative times keep `0 <= nanosec < 10^9`).
pub fn write_time(w: &mut CdrWriter, t_ns: i64) {
    let sec = t_ns.div_euclid(1_000_000_000);
    let nanosec = t_ns.rem_euclid(1_000_000_000);
    w.i32(i32::try_from(sec).unwrap_or(if sec < 0 { i32::MIN } else { i32::MAX }));
    w.u32(nanosec as u32);
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    /// `stamp`, integer nanoseconds.
    pub stamp_ns: i64,
    /// `frame_id`.
    pub frame_id: String,
}

impl Header {
    /// Decode.
    pub fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Header {
            stamp_ns: read_time(r)?,
            frame_id: r.string()?,
        })
    }
    /// Encode.
    pub fn write(&self, w: &mut CdrWriter) {
        write_time(w, self.stamp_ns);
        w.string(&self.frame_id);
    }
}

impl<'a> CdrField<'a> for Header {
    fn read_cdr(r: &mut CdrReader<'a>) -> Result<Self, CdrError> {
        Header::read(r)
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        self.write(w);
    }
}

const SEP: &str =
    "\n================================================================================\n";

fn with_deps(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.to_owned();
    for (name, def) in deps {
        s.push_str(SEP);
        s.push_str("MSG: ");
        s.push_str(name);
        s.push('\n');
        s.push_str(def);
    }
    s
}

const TIME: (&str, &str) = ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n");
const HEADER: (&str, &str) = (
    "std_msgs/Header",
    "builtin_interfaces/Time stamp\nstring frame_id\n",
);
const POINT: (&str, &str) = ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n");
const QUATERNION: (&str, &str) = (
    "geometry_msgs/Quaternion",
    "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
);
const VECTOR3: (&str, &str) = ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n");
const POSE: (&str, &str) = (
    "geometry_msgs/Pose",
    "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
);

/// A message type: its ROS name and schema text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MsgType {
    /// `sensor_msgs/msg/Image`.
    Image,
    /// `sensor_msgs/msg/CompressedImage`.
    CompressedImage,
    /// `sensor_msgs/msg/CameraInfo`.
    CameraInfo,
    /// `sensor_msgs/msg/JointState`.
    JointState,
    /// `sensor_msgs/msg/Imu`.
    Imu,
    /// `nav_msgs/msg/Odometry`.
    Odometry,
    /// `tf2_msgs/msg/TFMessage`.
    TfMessage,
    /// `sensor_msgs/msg/PointCloud2`.
    PointCloud2,
    /// `audio_common_msgs/msg/AudioDataStamped`.
    AudioDataStamped,
    /// `std_msgs/msg/Float64`.
    Float64,
    /// `std_msgs/msg/String`.
    String,
    /// `foxglove_msgs/msg/Grid`.
    Grid,
    /// `foxglove_msgs/msg/PosesInFrame`.
    PosesInFrame,
    /// `geometry_msgs/msg/Vector3Stamped`.
    Vector3Stamped,
    /// `terralearn_msgs/msg/ProprioLabel`: one proprioceptive label of
    /// `terralearn run --mcap-out` ([`write_proprio_label`]).
    ProprioLabel,
}

impl MsgType {
    /// Every type, for look-ups by name.
    pub const ALL: [MsgType; 15] = [
        MsgType::Image,
        MsgType::CompressedImage,
        MsgType::CameraInfo,
        MsgType::JointState,
        MsgType::Imu,
        MsgType::Odometry,
        MsgType::TfMessage,
        MsgType::PointCloud2,
        MsgType::AudioDataStamped,
        MsgType::Float64,
        MsgType::String,
        MsgType::Grid,
        MsgType::PosesInFrame,
        MsgType::Vector3Stamped,
        MsgType::ProprioLabel,
    ];

    /// The schema name as rosbag2 writes it (`pkg/msg/Type`).
    pub fn name(self) -> &'static str {
        match self {
            MsgType::Image => "sensor_msgs/msg/Image",
            MsgType::CompressedImage => "sensor_msgs/msg/CompressedImage",
            MsgType::CameraInfo => "sensor_msgs/msg/CameraInfo",
            MsgType::JointState => "sensor_msgs/msg/JointState",
            MsgType::Imu => "sensor_msgs/msg/Imu",
            MsgType::Odometry => "nav_msgs/msg/Odometry",
            MsgType::TfMessage => "tf2_msgs/msg/TFMessage",
            MsgType::PointCloud2 => "sensor_msgs/msg/PointCloud2",
            MsgType::AudioDataStamped => "audio_common_msgs/msg/AudioDataStamped",
            MsgType::Float64 => "std_msgs/msg/Float64",
            MsgType::String => "std_msgs/msg/String",
            MsgType::Grid => "foxglove_msgs/msg/Grid",
            MsgType::PosesInFrame => "foxglove_msgs/msg/PosesInFrame",
            MsgType::Vector3Stamped => "geometry_msgs/msg/Vector3Stamped",
            MsgType::ProprioLabel => "terralearn_msgs/msg/ProprioLabel",
        }
    }

    /// The type of a schema name; `pkg/Type` (ROS 1 style) is accepted too.
    pub fn from_name(name: &str) -> Option<MsgType> {
        let norm = name.replacen("/msg/", "/", 1);
        MsgType::ALL
            .into_iter()
            .find(|t| t.name() == name || t.name().replacen("/msg/", "/", 1) == norm)
    }

    /// The `ros2msg` schema text with its dependencies.
    pub fn schema(self) -> String {
        match self {
            MsgType::Image => with_deps(
                "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n\
                 uint8 is_bigendian\nuint32 step\nuint8[] data\n",
                &[HEADER, TIME],
            ),
            MsgType::CompressedImage => with_deps(
                "std_msgs/Header header\nstring format\nuint8[] data\n",
                &[HEADER, TIME],
            ),
            MsgType::CameraInfo => with_deps(
                "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n\
                 float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n\
                 uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
                &[
                    HEADER,
                    TIME,
                    (
                        "sensor_msgs/RegionOfInterest",
                        "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
                    ),
                ],
            ),
            MsgType::JointState => with_deps(
                "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n\
                 float64[] effort\n",
                &[HEADER, TIME],
            ),
            MsgType::Imu => with_deps(
                "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n\
                 float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n\
                 float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n\
                 float64[9] linear_acceleration_covariance\n",
                &[HEADER, TIME, QUATERNION, VECTOR3],
            ),
            MsgType::Odometry => with_deps(
                "std_msgs/Header header\nstring child_frame_id\n\
                 geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
                &[
                    HEADER,
                    TIME,
                    (
                        "geometry_msgs/PoseWithCovariance",
                        "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
                    ),
                    POSE,
                    POINT,
                    QUATERNION,
                    (
                        "geometry_msgs/TwistWithCovariance",
                        "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
                    ),
                    (
                        "geometry_msgs/Twist",
                        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
                    ),
                    VECTOR3,
                ],
            ),
            MsgType::TfMessage => with_deps(
                "geometry_msgs/TransformStamped[] transforms\n",
                &[
                    (
                        "geometry_msgs/TransformStamped",
                        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
                    ),
                    HEADER,
                    TIME,
                    (
                        "geometry_msgs/Transform",
                        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
                    ),
                    VECTOR3,
                    QUATERNION,
                ],
            ),
            MsgType::PointCloud2 => with_deps(
                "std_msgs/Header header\nuint32 height\nuint32 width\n\
                 sensor_msgs/PointField[] fields\nbool is_bigendian\nuint32 point_step\n\
                 uint32 row_step\nuint8[] data\nbool is_dense\n",
                &[
                    HEADER,
                    TIME,
                    (
                        "sensor_msgs/PointField",
                        "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\n\
                         uint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\n\
                         uint32 offset\nuint8 datatype\nuint32 count\n",
                    ),
                ],
            ),
            MsgType::AudioDataStamped => with_deps(
                "std_msgs/Header header\naudio_common_msgs/AudioData audio\n",
                &[
                    HEADER,
                    TIME,
                    ("audio_common_msgs/AudioData", "uint8[] data\n"),
                ],
            ),
            MsgType::Float64 => "float64 data\n".to_owned(),
            MsgType::String => "string data\n".to_owned(),
            MsgType::Grid => with_deps(
                "builtin_interfaces/Time timestamp\nstring frame_id\ngeometry_msgs/Pose pose\n\
                 uint32 column_count\nfoxglove_msgs/Vector2 cell_size\nuint32 row_stride\n\
                 uint32 cell_stride\nfoxglove_msgs/PackedElementField[] fields\nuint8[] data\n",
                &[
                    TIME,
                    POSE,
                    POINT,
                    QUATERNION,
                    ("foxglove_msgs/Vector2", "float64 x\nfloat64 y\n"),
                    (
                        "foxglove_msgs/PackedElementField",
                        "uint8 UNKNOWN=0\nuint8 UINT8=1\nuint8 INT8=2\nuint8 UINT16=3\n\
                         uint8 INT16=4\nuint8 UINT32=5\nuint8 INT32=6\nuint8 FLOAT32=7\n\
                         uint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 type\n",
                    ),
                ],
            ),
            MsgType::Vector3Stamped => with_deps(
                "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n",
                &[HEADER, TIME, VECTOR3],
            ),
            MsgType::PosesInFrame => with_deps(
                "builtin_interfaces/Time timestamp\nstring frame_id\ngeometry_msgs/Pose[] poses\n",
                &[TIME, POSE, POINT, QUATERNION],
            ),
            MsgType::ProprioLabel => with_deps(
                "# When the label is known: the end of the wheel interval it describes.\n\
                 builtin_interfaces/Time stamp\n\
                 # Start of the wheel interval.\n\
                 builtin_interfaces/Time start\n\
                 # \"vibration\" (a material class, thesis 5.1) or \"traction\" (a DP/W class, 5.2).\n\
                 string labeler\n\
                 string class_name\n\
                 # The vibration classifier's probability of the class; NaN for traction labels.\n\
                 float64 probability\n\
                 # BAS DP/W bounds of the slip cycle; NaN for vibration labels.\n\
                 float64 dpw_lower\n\
                 float64 dpw_upper\n\
                 # The rover's estimated position at the label time, in frame odom (REP 103), m.\n\
                 geometry_msgs/Point position\n",
                &[TIME, POINT],
            ),
        }
    }
}

cdr_struct! {
    /// `sensor_msgs/Image`.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Image<'a> {
        /// Header.
        pub header: Header,
        /// Rows.
        pub height: u32,
        /// Columns.
        pub width: u32,
        /// Pixel encoding (`rgb8`, `bgr8`, `mono8`, `32FC1`, `16UC1`, ...).
        pub encoding: String,
        /// Byte order of multi-byte pixels.
        pub is_bigendian: u8,
        /// Bytes per row.
        pub step: u32,
        /// Pixels.
        pub data: &'a [u8],
    }
}

cdr_struct! {
    /// `sensor_msgs/CompressedImage`.
    #[derive(Debug, Clone, PartialEq)]
    pub struct CompressedImage<'a> {
        /// Header.
        pub header: Header,
        /// `png`, `jpeg`, or `rgb8; png compressed` style (image_transport).
        pub format: String,
        /// The compressed image.
        pub data: &'a [u8],
    }
}

/// `sensor_msgs/CameraInfo` (the fields terralearn uses, plus what is needed
/// to write a complete message).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    /// Header.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `plumb_bob`, `rational_polynomial`, ...
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Intrinsic matrix, row-major.
    pub k: [f64; 9],
    /// Rectification rotation, row-major.
    pub r: [f64; 9],
    /// Projection matrix (3x4), row-major; `p[3] = -fx' * baseline` for the
    /// right camera of a rectified pair.
    pub p: [f64; 12],
}

impl CameraInfo {
    /// Decode.
    pub fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let info = CameraInfo {
            header: Header::read(r)?,
            height: r.u32()?,
            width: r.u32()?,
            distortion_model: r.string()?,
            d: r.f64_seq()?,
            k: r.f64_array()?,
            r: r.f64_array()?,
            p: r.f64_array()?,
        };
        // binning and roi: read to check the message is whole.
        for _ in 0..6 {
            r.u32()?;
        }
        r.bool()?;
        Ok(info)
    }
    /// Encode.
    pub fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.distortion_model);
        w.f64_seq(&self.d);
        w.f64_array(&self.k);
        w.f64_array(&self.r);
        w.f64_array(&self.p);
        for _ in 0..6 {
            w.u32(0);
        }
        w.bool(false);
    }
}

cdr_struct! {
    /// `sensor_msgs/JointState`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct JointState {
        /// Header.
        pub header: Header,
        /// Joint names.
        pub name: Vec<String>,
        /// Positions, rad for revolute joints (may be empty).
        pub position: Vec<f64>,
        /// Velocities, rad/s (may be empty).
        pub velocity: Vec<f64>,
        /// Efforts, N m for revolute joints (may be empty).
        pub effort: Vec<f64>,
    }
}

cdr_struct! {
    /// `sensor_msgs/Imu`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Imu {
        /// Header.
        pub header: Header,
        /// Orientation quaternion `[x, y, z, w]`.
        pub orientation_xyzw: [f64; 4],
        /// Row-major; `[0] = -1` means no orientation estimate.
        pub orientation_covariance: [f64; 9],
        /// rad/s.
        pub angular_velocity: [f64; 3],
        /// Row-major; `[0] = -1` means no estimate.
        pub angular_velocity_covariance: [f64; 9],
        /// m/s².
        pub linear_acceleration: [f64; 3],
        /// Row-major; `[0] = -1` means no estimate.
        pub linear_acceleration_covariance: [f64; 9],
    }
}

cdr_struct! {
    /// `nav_msgs/Odometry` (covariances and twist kept as read).
    #[derive(Debug, Clone, PartialEq)]
    pub struct Odometry {
        /// Header (`frame_id`: the odometry frame).
        pub header: Header,
        /// The body frame.
        pub child_frame_id: String,
        /// Position, m.
        pub position: [f64; 3],
        /// Orientation `[x, y, z, w]`.
        pub orientation_xyzw: [f64; 4],
        /// Pose covariance, row-major 6x6.
        pub pose_covariance: [f64; 36],
        /// Twist `[vx, vy, vz, wx, wy, wz]` in the child frame.
        pub twist: [f64; 6],
        /// Twist covariance, row-major 6x6.
        pub twist_covariance: [f64; 36],
    }
}

cdr_struct! {
    /// `geometry_msgs/TransformStamped`.
    #[derive(Debug, Clone, PartialEq)]
    pub struct TransformStamped {
        /// Header (`frame_id`: the parent frame).
        pub header: Header,
        /// The child frame.
        pub child_frame_id: String,
        /// Translation, m.
        pub translation: [f64; 3],
        /// Rotation `[x, y, z, w]`.
        pub rotation_xyzw: [f64; 4],
    }
}

/// `tf2_msgs/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl TfMessage {
    /// Decode.
    pub fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let n = r.seq_len(8 + 4 + 4 + 56)?;
        let mut transforms = Vec::with_capacity(n);
        for _ in 0..n {
            transforms.push(TransformStamped::read(r)?);
        }
        Ok(TfMessage { transforms })
    }
    /// Encode.
    pub fn write(&self, w: &mut CdrWriter) {
        w.seq_len(self.transforms.len());
        for t in &self.transforms {
            t.write(w);
        }
    }
}

cdr_struct! {
    /// `sensor_msgs/PointField`.
    #[derive(Debug, Clone, PartialEq)]
    pub struct PointField {
        /// Field name (`x`, `y`, `z`, `rgb`, ...).
        pub name: String,
        /// Byte offset in the point.
        pub offset: u32,
        /// Data type code (7 = FLOAT32, 8 = FLOAT64).
        pub datatype: u8,
        /// Elements.
        pub count: u32,
    }
}

/// `PointField.FLOAT32`.
pub const POINT_FIELD_FLOAT32: u8 = 7;
/// `PointField.FLOAT64`.
pub const POINT_FIELD_FLOAT64: u8 = 8;

/// `sensor_msgs/PointCloud2`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud2<'a> {
    /// Header.
    pub header: Header,
    /// Rows (1 for an unorganized cloud).
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// Layout of a point.
    pub fields: Vec<PointField>,
    /// Byte order.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// Points.
    pub data: &'a [u8],
    /// No invalid (NaN) points.
    pub is_dense: bool,
}

impl<'a> PointCloud2<'a> {
    /// Decode.
    pub fn read(r: &mut CdrReader<'a>) -> Result<Self, CdrError> {
        let header = Header::read(r)?;
        let height = r.u32()?;
        let width = r.u32()?;
        let n = r.seq_len(4 + 1 + 4 + 1 + 4)?;
        let mut fields = Vec::with_capacity(n);
        for _ in 0..n {
            fields.push(PointField::read(r)?);
        }
        Ok(PointCloud2 {
            header,
            height,
            width,
            fields,
            is_bigendian: r.bool()?,
            point_step: r.u32()?,
            row_step: r.u32()?,
            data: r.bytes()?,
            is_dense: r.bool()?,
        })
    }
    /// Encode.
    pub fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.u32(self.height);
        w.u32(self.width);
        w.seq_len(self.fields.len());
        for f in &self.fields {
            f.write(w);
        }
        w.bool(self.is_bigendian);
        w.u32(self.point_step);
        w.u32(self.row_step);
        w.bytes(self.data);
        w.bool(self.is_dense);
    }
}

cdr_struct! {
    /// `audio_common_msgs/AudioDataStamped`.
    #[derive(Debug, Clone, PartialEq)]
    pub struct AudioDataStamped<'a> {
        /// Header: the time of the first sample.
        pub header: Header,
        /// Raw audio (terralearn: 16-bit little-endian mono PCM).
        pub data: &'a [u8],
    }
}

cdr_struct! {
    /// `geometry_msgs/Vector3Stamped`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Vector3Stamped {
        /// Header.
        pub header: Header,
        /// The vector.
        pub vector: [f64; 3],
    }
}

/// `geometry_msgs/Pose`: position and `[x, y, z, w]` orientation.
pub fn write_pose(w: &mut CdrWriter, position: [f64; 3], orientation_xyzw: [f64; 4]) {
    w.f64_array(&position);
    w.f64_array(&orientation_xyzw);
}

/// `foxglove_msgs/PackedElementField` type codes.
pub mod packed {
    /// `UINT8`.
    pub const UINT8: u8 = 1;
    /// `FLOAT32`.
    pub const FLOAT32: u8 = 7;
}

/// `foxglove_msgs/Grid`, for writing.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<'a> {
    /// Time of the grid, ns.
    pub timestamp_ns: i64,
    /// Frame of `pose`.
    pub frame_id: String,
    /// Pose of the grid's corner (cell (0, 0)).
    pub origin_m: [f64; 3],
    /// Its orientation `[x, y, z, w]`.
    pub orientation_xyzw: [f64; 4],
    /// Columns (cells along the grid's x).
    pub column_count: u32,
    /// Cell size along x and y, m.
    pub cell_size_m: [f64; 2],
    /// Bytes per row.
    pub row_stride: u32,
    /// Bytes per cell.
    pub cell_stride: u32,
    /// `(name, offset, type)` per field.
    pub fields: Vec<(String, u32, u8)>,
    /// Cells, row-major.
    pub data: &'a [u8],
}

impl Grid<'_> {
    /// Encode.
    pub fn write(&self, w: &mut CdrWriter) {
        write_time(w, self.timestamp_ns);
        w.string(&self.frame_id);
        write_pose(w, self.origin_m, self.orientation_xyzw);
        w.u32(self.column_count);
        w.f64_array(&self.cell_size_m);
        w.u32(self.row_stride);
        w.u32(self.cell_stride);
        w.seq_len(self.fields.len());
        for (name, offset, ty) in &self.fields {
            w.string(name);
            w.u32(*offset);
            w.u8(*ty);
        }
        w.bytes(self.data);
    }
}

/// Encode a `foxglove_msgs/PosesInFrame`.
pub fn write_poses_in_frame(
    w: &mut CdrWriter,
    timestamp_ns: i64,
    frame_id: &str,
    poses: &[([f64; 3], [f64; 4])],
) {
    write_time(w, timestamp_ns);
    w.string(frame_id);
    w.seq_len(poses.len());
    for (p, q) in poses {
        write_pose(w, *p, *q);
    }
}

/// One proprioceptive label, as [`MsgType::ProprioLabel`] (stamp and
/// start in ns since the log start; NaN for a value the labeler does not
/// give; `position_m` in frame `odom`).
#[derive(Debug, Clone, PartialEq)]
pub struct ProprioLabelMsg<'a> {
    /// Label time (end of the interval), ns.
    pub stamp_ns: i64,
    /// Start of the interval, ns.
    pub start_ns: i64,
    /// `"vibration"` or `"traction"`.
    pub labeler: &'a str,
    /// Class name (material name or traction letter).
    pub class_name: &'a str,
    /// Vibration classifier probability, or NaN.
    pub probability: f64,
    /// DP/W lower bound, or NaN.
    pub dpw_lower: f64,
    /// DP/W upper bound, or NaN.
    pub dpw_upper: f64,
    /// Rover position estimate, m (odom, REP 103).
    pub position_m: [f64; 3],
}

/// Encode a [`ProprioLabelMsg`].
pub fn write_proprio_label(w: &mut CdrWriter, m: &ProprioLabelMsg<'_>) {
    write_time(w, m.stamp_ns);
    write_time(w, m.start_ns);
    w.string(m.labeler);
    w.string(m.class_name);
    w.f64(m.probability);
    w.f64(m.dpw_lower);
    w.f64(m.dpw_upper);
    for v in m.position_m {
        w.f64(v);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names_and_schemas() {
        for t in MsgType::ALL {
            assert_eq!(MsgType::from_name(t.name()), Some(t));
            assert!(t.schema().ends_with('\n'));
        }
        assert_eq!(MsgType::from_name("sensor_msgs/Imu"), Some(MsgType::Imu));
        assert_eq!(MsgType::from_name("sensor_msgs/msg/LaserScan"), None);
    }

    #[test]
    fn negative_time_keeps_nanosec_in_range() {
        let mut w = CdrWriter::new();
        write_time(&mut w, -1);
        let buf = w.finish();
        let mut r = CdrReader::new(&buf).unwrap();
        assert_eq!(read_time(&mut r).unwrap(), -1);
    }

    #[test]
    fn joint_state_round_trip() {
        let js = JointState {
            header: Header {
                stamp_ns: 1_500_000_000,
                frame_id: "base_link".into(),
            },
            name: vec!["a".into(), "bb".into()],
            position: vec![1.0, 2.0],
            velocity: vec![],
            effort: vec![0.25, f64::NAN],
        };
        let mut w = CdrWriter::new();
        js.write(&mut w);
        let buf = w.finish();
        let back = JointState::read(&mut CdrReader::new(&buf).unwrap()).unwrap();
        assert_eq!(back.name, js.name);
        assert_eq!(back.header, js.header);
        assert!(back.effort[1].is_nan());
    }
}
