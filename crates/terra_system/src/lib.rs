//! # terra_system — the online self-supervised terrain learner (Brooks 2009, Ch. 5)
//!
//! Brief overview: this crate wires the component crates into the system
//! that learns, while the rover drives, to predict the terrain ahead from
//! how it looks (Fig. 5-11). It sits at layer 2 of the workspace
//! (ARCHITECTURE.md): it depends on `terra_core`, `terra_log` (to replay
//! the sensor part of a log) and the algorithm crates, and is used by
//! `terra_eval` and the `terralearn` binary.
//!
//! **Invariant:** the learner sees only sensors. It consumes a
//! `terra_log::SensorLog` (or the same events live) and never reads
//! `terra_truth::GroundTruth`: this crate does not depend on `terra_truth`
//! (the evaluation in `terra_run` and `terra_eval` does).
//!
//! Built so far:
//! * [`mech_measure`] — steady-state wheel torque and sinkage from a log,
//!   per Incremental Slip cycle (4.3.2, 5.2.2.2) or per testbed
//!   terrain/load/slip (4.3.1), ready for `terra_mech`'s DP/W bounds
//!   (the Ch. 5 proprioceptive classifier's input).
//! * [`frames`] — a logged stereo frame (`terra_log::StereoFrame` +
//!   `CameraInfo`) to `terra_vision` inputs, and
//!   [`frames::stereo_frame_appearances`]: one `PatchAppearance` per seen patch.
//!
//! * [`proprio`] — sensor-side segmentation (vibration segments, slip
//!   cycles, wheel patches) and the two proprioceptive labelers: vibration
//!   SVM (5.1) and DP/W lower bound → traction class A-E (5.2, Table 5-3).
//! * [`events`] — time-ordered [`events::Event`]s from a log (poses,
//!   proprioceptive outcomes, frame times) and [`events::FrameSource`] for
//!   the pixels, so replay and a live rover feed the learner alike.
//! * [`learner`] — the online learner of Fig. 5-11: [`learner::Learner`]
//!   (`on_odometry`, `on_proprio`, `on_stereo_frame`, `map`, `report`),
//!   instantiated by [`learner::LearnerConfig::traction`] (5.2) or
//!   [`learner::LearnerConfig::vibration_supervised`] (5.1).
//!   Retraining waits until some class's feature sets changed by
//!   [`learner::LearnerConfig::retrain_min_change`] (10 %) of what it had at
//!   the last training; after a retrain every mapped patch's remembered
//!   view is classified again ([`learner::Reclassify::Memory`], the 5.2
//!   default) or a cell keeps its latest frame's verdict
//!   ([`learner::Reclassify::LatestFrame`], as in the thesis). Every skip
//!   is counted in [`learner::LearnerReport`].
//! * [`windows`] — hand-labelled feature windows cut from recorded logs
//!   (a robot's own recordings with terrain annotations): the Chapter 2
//!   classifiers' data on real sensors.
//! * [`repair`] — streams with duplicated or out-of-order timestamps put
//!   back in time order (a bounded reorder window; duplicates and samples
//!   later than the window dropped, counted), as
//!   [`learner::Learner::events_from_repaired_log`] does before replay.
//!
//! Replaying a log through the learner:
//! ```no_run
//! use terra_system::events::LogFrames;
//! use terra_system::learner::{Learner, LearnerConfig};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = std::path::Path::new("mars-log");
//! let log = terra_log::read_sensor_log(dir)?;
//! let mut learner = Learner::new(LearnerConfig::traction(), &log.manifest)?;
//! let events = learner.events_from_log(&log)?;
//! let mut frames = LogFrames::new(dir, &log.manifest);
//! let per_frame = learner.replay(&events, &mut frames, &mut |_, _| {});
//! println!("{} frames, {} map cells", per_frame.len(), learner.map().len());
//! println!("skipped: {:?}", learner.report());
//! # Ok(()) }
//! ```
//!
//! ## Example
//! ```
//! use terra_system::mech_measure::median;
//! use terra_mech::{cras_bounds, AbsoluteSinkageMeasurement, TORTOISE_WHEEL};
//! // Median of the torque samples of a window (NaN rows are skipped)...
//! let torque_nm = median(&mut [1.4, 1.6, f64::NAN, 1.5]).expect("finite samples");
//! // ... becomes a measurement the Ch. 4 estimators bound.
//! let m = AbsoluteSinkageMeasurement { torque_nm, load_n: 29.4, sinkage_m: 0.01, slip: 0.5 };
//! let b = cras_bounds(&m, &TORTOISE_WHEEL)?;
//! assert!(b.lower < b.upper);
//! # Ok::<(), terra_mech::MechError>(())
//! ```
#![deny(missing_docs)]

pub mod events;
pub mod frames;
pub mod learner;
pub mod mech_measure;
pub mod proprio;
pub mod repair;
pub mod windows;
