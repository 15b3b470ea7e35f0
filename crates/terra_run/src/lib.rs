//! # terra_run — the main job: the terrain learning system over a traverse
//!
//! Brief overview: the engine of `terralearn run` (and of the
//! `learning-system` experiment). It runs the thesis 5.2 learner
//! (`terra_system::learner::Learner`) over a simulated traverse or a
//! recorded log and writes what it learned:
//! * [`session`] — [`session::prepare`] splits the input at the source
//!   into the sensor side (events and frames for the learner) and the
//!   truth side (evaluation only); [`session::drive`] feeds every event in
//!   time order, calls back at snapshot frames and scores the map;
//! * [`source`] — a simulation's stereo frames rendered ahead of the
//!   learner on a background thread, true class images split off there;
//! * [`job`] — [`run_to_folder`]: the whole job into a [`folder::RunFolder`]
//!   (map images over time, the final map, `summary.md`/`.json`,
//!   `run.json` last);
//! * [`map_file`] — the map as data: `.npy` layers + `map.json`
//!   (format `terralearn-map` v1, docs/map-format.md);
//! * [`map_eval`] — the map scored against per-patch truth;
//! * [`seeds`] — `terralearn run --seeds N`: the final map's scores over
//!   several seeds of several scenarios, mean and 95 % CI;
//! * [`faults`] — seeded fault injection on the sensor side (`run
//!   --faults`): dropped frames, blank range, torque gaps, odometry jumps,
//!   duplicated and out-of-order timestamps, counted beside what the
//!   learner did about them; [`fault_sweep`] — the map's scores from 0 to
//!   50 % faults (`run --fault-sweep`, docs/faults.md);
//! * [`moments`] — the moments of Figs. 5-12 to 5-14, snapshot frames,
//!   distance by odometry.
//! * [`mcap_out`] — `run --mcap-out`: the map as a `foxglove_msgs/Grid`,
//!   the path and the new labels at every snapshot, through
//!   `terra_ros::BagWriter`, renamed into place when complete;
//! * `memory` — a long traverse keeps only what it still reads: once the
//!   events exist the log's 26.7 Hz streams are dropped and given back to
//!   the kernel (`malloc_trim` on glibc), and the truth side is reduced to
//!   the true poses, a per-patch index and first-touch times.
//!
//! Place in the data flow (ARCHITECTURE.md, layer 3): above `terra_system`
//! and `terra_sim`, below the binary. **Boundary:** the learner is fed
//! sensor events and sensor frames only; truth (a simulation's
//! `GroundTruth`, true class images) stays on the evaluation side of
//! [`session`]. **Invariant:** same input and options ⇒ same JSON and
//! `.npy` bytes.
//!
//! ## Example
//! ```
//! use terra_core::Timestamp;
//! use terra_run::moments::{THESIS_MOMENTS, snapshot_frames};
//!
//! // Which stereo frames of a 4 Hz traverse get map pictures: every 100th,
//! // the frames nearest the moments of Figs. 5-12 to 5-14, and the last.
//! let times: Vec<Timestamp> = (0..1000).map(|k| Timestamp::from_secs_f64(0.25 * k as f64)).collect();
//! let moments: Vec<f64> = THESIS_MOMENTS.iter().map(|m| m.time_s).collect();
//! let frames = snapshot_frames(&times, Timestamp::ZERO, 100, &moments);
//! assert!(frames.contains(&20) && frames.contains(&516) && frames.contains(&906));
//! assert!(frames.contains(&0) && frames.contains(&999));
//! ```
//! Running the main job on a scenario (about a minute in release):
//! ```no_run
//! use terra_run::{RunInput, RunOptions, run_to_folder};
//! let scenario = terra_sim::Scenario::load("mars")?.shortened(2.0);
//! let input = RunInput::Simulation { scenario: Box::new(scenario), seed: 1 };
//! let summary = run_to_folder(&input, &RunOptions::default(), "results/run/mars-1".as_ref())?;
//! println!("{}", terra_run::summary_brief(&summary));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod error;
pub mod fault_sweep;
pub mod faults;
pub mod folder;
pub mod job;
pub mod map_eval;
pub mod map_file;
pub mod mcap_out;
mod memory;
pub mod moments;
pub mod seeds;
pub mod session;
pub mod source;

pub use error::{Result, RunError};
pub use job::{
    RunSummary, run_to_folder, run_to_folder_with, summary_brief, summary_markdown, timing_brief,
};
pub use session::{RunInput, RunOptions, THESIS_RANGE_EVERY};
/// How the learner's map treats patches out of view after a retrain (`RunOptions::reclassify`).
pub use terra_system::learner::Reclassify;
