//! `terralearn run --mcap-out RUN.mcap`: the learner's output over time as a
//! ROS 2 bag that Foxglove opens (docs/ros2-mcap.md, "What you see").
//!
//! At every map snapshot (the thesis moments, `--every N` frames, and the
//! final map) it writes:
//! * `/terralearn/map` — `foxglove_msgs/msg/Grid` in frame `odom` (REP 103),
//!   one cell per 20 cm patch, fields `red green blue alpha` (the plan
//!   view's colours: DP/W from red to green, Unknown grey, no guarantee
//!   dark red), `class_code` (u8, 255 = none), `touched` (u8),
//!   `dpw_conservative`, `p_unknown` and `elevation_m` (f32, NaN = none);
//! * `/terralearn/path` — `foxglove_msgs/msg/PosesInFrame`, the rover's
//!   estimated path so far (odometry);
//! * `/terralearn/snapshot` — `std_msgs/msg/String`, JSON with the frame,
//!   time, distance, thesis moment and the class letters of the codes;
//! * `/terralearn/labels` — `terralearn_msgs/msg/ProprioLabel`, every
//!   proprioceptive label stamped with the time it arrived (class, the
//!   vibration classifier's probability or the DP/W bounds, the rover's
//!   estimated position); they are written at the next snapshot, in time
//!   order before its map, so the bag's log times stay in order.

use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use terra_map::MapLayers;
use terra_map::map::NO_CLASS_CODE;
use terra_ros::msgs::{
    Grid, MsgType, ProprioLabelMsg, packed, write_poses_in_frame, write_proprio_label,
};
use terra_ros::{BagWriter, Compression, export::encode};
use terra_system::proprio::ProprioClass;

use crate::session::SnapshotView;
use crate::{Result, RunError};

/// Topic of the map grid.
pub const MAP_TOPIC: &str = "/terralearn/map";
/// Topic of the rover path.
pub const PATH_TOPIC: &str = "/terralearn/path";
/// Topic of the snapshot notes.
pub const SNAPSHOT_TOPIC: &str = "/terralearn/snapshot";
/// Topic of the proprioceptive labels.
pub const LABELS_TOPIC: &str = "/terralearn/labels";

/// Bytes per grid cell: rgba, class, touched, 2 pad, three f32.
const CELL_STRIDE: usize = 20;

/// Writes the run's bag.
pub struct McapOut<W: Write + Seek> {
    bag: BagWriter<W>,
}

fn ros_err(e: terra_ros::RosError) -> RunError {
    RunError::Config(format!("writing the MCAP output: {e}"))
}

impl McapOut<BufWriter<std::fs::File>> {
    /// Create the bag at `path`.
    ///
    /// # Errors
    /// The file cannot be created.
    pub fn create(path: &Path) -> Result<Self> {
        Ok(McapOut {
            bag: BagWriter::create(path, Compression::Zstd).map_err(ros_err)?,
        })
    }
}

/// The cells of `layers` packed as a Grid's data: column = forward patch
/// index, row = right patch index (the grid is rotated half a turn about
/// x, so its +y is terralearn's right).
pub fn grid_cells(layers: &MapLayers) -> Vec<u8> {
    let [nf, nr] = layers.shape;
    let mut data = vec![0u8; nf * nr * CELL_STRIDE];
    for j in 0..nr {
        for i in 0..nf {
            let k = i * nr + j;
            let cell = &mut data[(j * nf + i) * CELL_STRIDE..][..CELL_STRIDE];
            if let Some(rgb) = terra_report::map_view::cell_rgb(layers, k) {
                cell[..3].copy_from_slice(&rgb);
                cell[3] = 255;
            }
            cell[4] = layers.class_code.get(k).copied().unwrap_or(NO_CLASS_CODE);
            cell[5] = layers.touched.get(k).copied().unwrap_or(0);
            let f = |v: Option<&f32>| v.copied().unwrap_or(f32::NAN).to_le_bytes();
            cell[8..12].copy_from_slice(&f(layers.conservative_dpw.get(k)));
            cell[12..16].copy_from_slice(&f(layers.p_unknown.get(k)));
            cell[16..20].copy_from_slice(&f(layers.height_m.get(k)));
        }
    }
    data
}

impl<W: Write + Seek> McapOut<W> {
    /// Write one snapshot's messages.
    ///
    /// # Errors
    /// The map has no dense layers, or the file cannot be written.
    pub fn snapshot(&mut self, view: &SnapshotView<'_>) -> Result<()> {
        let t_ns = (view.time_s * 1e9).round() as i64;
        for (label, [forward, right]) in view.new_labels {
            let stamp_ns = label.end.as_nanos();
            let nan = f64::NAN;
            let (lower, upper) = label.dpw_bounds.unwrap_or((nan, nan));
            let msg = ProprioLabelMsg {
                stamp_ns,
                start_ns: label.start.as_nanos(),
                labeler: match label.class {
                    ProprioClass::Material(_) => "vibration",
                    ProprioClass::Traction(_) => "traction",
                },
                class_name: &label.class.name(),
                probability: label.probability.unwrap_or(nan),
                dpw_lower: lower,
                dpw_upper: upper,
                position_m: [*forward, 0.0 - *right, 0.0],
            };
            self.bag
                .write(
                    LABELS_TOPIC,
                    MsgType::ProprioLabel,
                    stamp_ns.min(t_ns),
                    &encode(|w| write_proprio_label(w, &msg)),
                )
                .map_err(ros_err)?;
        }
        let layers = view
            .map
            .layers()
            .map_err(|e| RunError::Config(format!("map layers: {e}")))?;
        let cs = layers.cell_size_m;
        let data = grid_cells(&layers);
        let fields = [
            ("red", 0, packed::UINT8),
            ("green", 1, packed::UINT8),
            ("blue", 2, packed::UINT8),
            ("alpha", 3, packed::UINT8),
            ("class_code", 4, packed::UINT8),
            ("touched", 5, packed::UINT8),
            ("dpw_conservative", 8, packed::FLOAT32),
            ("p_unknown", 12, packed::FLOAT32),
            ("elevation_m", 16, packed::FLOAT32),
        ];
        let grid = Grid {
            timestamp_ns: t_ns,
            frame_id: "odom".into(),
            // Corner of cell (0, 0): terralearn (forward, right) → ROS (x, -y).
            origin_m: [
                f64::from(layers.origin.forward) * cs,
                0.0 - f64::from(layers.origin.right) * cs,
                0.0,
            ],
            // Half a turn about x: the grid's +y is terralearn's right.
            orientation_xyzw: [1.0, 0.0, 0.0, 0.0],
            column_count: layers.shape[0] as u32,
            cell_size_m: [cs, cs],
            row_stride: (layers.shape[0] * CELL_STRIDE) as u32,
            cell_stride: CELL_STRIDE as u32,
            fields: fields
                .iter()
                .map(|(n, o, t)| ((*n).to_owned(), *o, *t))
                .collect(),
            data: &data,
        };
        let err = ros_err;
        self.bag
            .write(MAP_TOPIC, MsgType::Grid, t_ns, &encode(|w| grid.write(w)))
            .map_err(err)?;
        let poses: Vec<([f64; 3], [f64; 4])> = view
            .rover_path_m
            .iter()
            .map(|p| ([p[0], 0.0 - p[1], 0.0], [0.0, 0.0, 0.0, 1.0]))
            .collect();
        self.bag
            .write(
                PATH_TOPIC,
                MsgType::PosesInFrame,
                t_ns,
                &encode(|w| write_poses_in_frame(w, t_ns, "odom", &poses)),
            )
            .map_err(err)?;
        let note = serde_json::json!({
            "frame": view.frame,
            "time_s": view.time_s,
            "distance_m": view.distance_m,
            "thesis_moment_s": view.moment.map(|m| m.time_s),
            "final": view.is_final,
            "class_letters": layers.letters.iter().map(char::to_string).collect::<Vec<_>>(),
        });
        self.bag
            .write(
                SNAPSHOT_TOPIC,
                MsgType::String,
                t_ns,
                &encode(|w| w.string(&note.to_string())),
            )
            .map_err(err)?;
        Ok(())
    }

    /// Finish the bag.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn finish(self) -> Result<()> {
        self.bag.finish().map(|_| ()).map_err(ros_err)
    }
}
