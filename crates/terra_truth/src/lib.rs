//! # terra_truth — the truth part of a log, for evaluation only
//!
//! Brief overview: what the simulator knows and the rover does not, stored
//! beside a sensor log in `truth/` (docs/log-format.md, "Truth part"):
//! [`GroundTruth`] (true poses, height field, class raster, per-patch soil
//! and DP/W, true wheel state, testbed run truth) with its reader
//! [`read_ground_truth`], writer [`write_ground_truth`] and rules
//! [`validate_ground_truth`]; [`write_log`] writes a log and its truth
//! together; the true class images of stereo frames
//! ([`read_true_class_image`], [`write_true_class_image`]);
//! [`sample::rover_log`] is the truth of `terra_log::sample::rover_log`;
//! [`label`] turns truth into the labels scoring needs (the class under the
//! wheel over an interval, the majority class of a frame's patches).
//!
//! Place in the data flow (ARCHITECTURE.md, layer 1, above `terra_log`):
//! written by `terra_sim`, read by `terra_run`'s evaluation side and by
//! `terra_eval`. **Boundary:** `terra_system` (the learner) does not depend
//! on this crate, so the learner cannot read truth; its `no_truth` test
//! scans its sources too. **Invariant:** readers never panic on file
//! contents; writing the same truth twice gives identical bytes.
//!
//! ## Example
//! ```
//! use terra_truth::{read_ground_truth, sample, write_log};
//!
//! let dir = tempfile::tempdir()?;
//! let (log, truth) = sample::rover_log(5.0);
//! write_log(dir.path(), &log, Some(&truth))?;
//! // The sensor reader never opens truth/; the truth reader does.
//! assert_eq!(terra_log::read_sensor_log(dir.path())?, log);
//! assert_eq!(read_ground_truth(dir.path())?, Some(truth));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod images;
pub mod label;
mod read;
pub mod sample;
mod types;
mod validate;
mod write;

pub use images::{read_true_class_image, true_class_path, write_true_class_image};
pub use read::read_ground_truth;
pub use types::*;
pub use validate::validate_ground_truth;
pub use write::{write_ground_truth, write_log, write_log_with};
