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
//! `terra_log::GroundTruth`; only `terra_eval` does.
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
//! Still to come: the learner object itself (`on_stereo_frame`,
//! `on_proprio_segment`, `on_pose`), remote training and the map.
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
pub mod mech_measure;
pub mod proprio;
