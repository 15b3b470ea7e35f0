//! # terra_ros — ROS 2 recordings in and out (MCAP bags)
//!
//! Brief overview: field robots record ROS 2 bags, and MCAP is rosbag2's
//! default storage. This crate reads MCAP bags with CDR-encoded ROS 2
//! messages into terralearn sensor logs ([`import_bag`], driven by a TOML
//! [`McapMapping`]: which topic is which stream, joint names, camera
//! mounting), writes logs back out as bags ([`export_log`], so a simulated
//! traverse opens in Foxglove), and gives the building blocks for writing
//! the learner's output over time ([`BagWriter`], `foxglove_msgs/Grid`,
//! `PosesInFrame`). docs/ros2-mcap.md documents topics, frames and the
//! mapping.
//!
//! The container is the `mcap` crate (chunked or not, zstd/lz4, CRCs
//! checked); the messages are decoded by our own small CDR reader
//! ([`cdr`]) for exactly the types of [`msgs::MsgType`] — ARCHITECTURE.md
//! says why. Frames: terralearn's x-forward/y-right/z-down frames become
//! REP 103's x-forward/y-left/z-up ones ([`convert`]); orientations are
//! written so that an export followed by an import is exact.
//!
//! **Invariant:** nothing here panics on any input; allocation follows the
//! bytes present (every CDR length is checked against the payload); errors
//! name the bag, topic and message index. **Boundary:** writes logs only
//! through `terra_log`; no truth is read or written.
//!
//! ## Example
//! ```
//! use terra_ros::{Compression, McapMapping, export_log, import_bag};
//!
//! let dir = tempfile::tempdir()?;
//! let (log_dir, bag, back) = (dir.path().join("log"), dir.path().join("log.mcap"), dir.path().join("back"));
//! terra_log::write_sensor_log(&log_dir, &terra_log::sample::rover_log(20.0))?;
//! let wrote = export_log(&log_dir, &bag, Compression::Zstd)?;
//! assert!(wrote.messages["/odom"] > 0);
//! import_bag(&bag, &McapMapping::terralearn(), &back)?;
//! let (a, b) = (terra_log::read_sensor_log(&log_dir)?, terra_log::read_sensor_log(&back)?);
//! assert_eq!(a.odometry, b.odometry);
//! assert_eq!(a.torque, b.torque);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod bag;
pub mod cdr;
pub mod convert;
mod error;
pub mod export;
mod import;
pub mod mapping;
pub mod msgs;

pub use bag::{BagSummary, summarize};
pub use error::RosError;
pub use export::{BagWriter, Compression, ExportReport, export_log};
pub use import::{ImportReport, import_bag};
pub use mapping::McapMapping;

use terra_log::{Behavior, BehaviorInterval, BehaviorState};

/// One commanded behavior interval as the JSON text of the `/behavior`
/// topic: `{"start_ns":…,"end_ns":…,"behavior":"normal","state":"drive","commanded_slip":0.0}`.
pub fn behavior_json(b: &BehaviorInterval) -> String {
    serde_json::json!({
        "start_ns": b.start.as_nanos(),
        "end_ns": b.end.as_nanos(),
        "behavior": b.behavior.name(),
        "state": b.state.name(),
        "commanded_slip": b.commanded_slip,
    })
    .to_string()
}

/// Parse [`behavior_json`]'s text: `(start_ns, end_ns, interval)` (the
/// interval's times are set from the nanoseconds as given).
///
/// # Errors
/// A message saying which field is missing or invalid.
pub fn parse_behavior_json(text: &str) -> Result<(i64, i64, BehaviorInterval), String> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("behavior is not JSON: {e}"))?;
    let int = |k: &str| {
        v.get(k)
            .and_then(serde_json::Value::as_i64)
            .ok_or(format!("behavior has no integer {k:?}"))
    };
    let text_of = |k: &str| {
        v.get(k)
            .and_then(serde_json::Value::as_str)
            .ok_or(format!("behavior has no text {k:?}"))
    };
    let (start_ns, end_ns) = (int("start_ns")?, int("end_ns")?);
    if end_ns < start_ns {
        return Err(format!(
            "behavior interval ends ({end_ns} ns) before it starts ({start_ns} ns)"
        ));
    }
    let behavior = Behavior::from_name(text_of("behavior")?).ok_or("unknown behavior name")?;
    let state = BehaviorState::from_name(text_of("state")?).ok_or("unknown behavior state")?;
    let commanded_slip = v
        .get("commanded_slip")
        .and_then(serde_json::Value::as_f64)
        .ok_or("behavior has no number \"commanded_slip\"")?;
    Ok((
        start_ns,
        end_ns,
        BehaviorInterval {
            start: terra_core::Timestamp(start_ns),
            end: terra_core::Timestamp(end_ns),
            behavior,
            state,
            commanded_slip,
        },
    ))
}
