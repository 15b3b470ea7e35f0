//! # terra_core — the shared vocabulary of terralearn
//!
//! Brief overview: every other terralearn crate speaks in the types defined
//! here, so a sensor log written by `terra_sim`, a label from the
//! proprioceptive classifier and a cell of the terrain map all mean the same
//! thing. The crate sits at layer 0 of the workspace (see ARCHITECTURE.md):
//! it depends on no other terralearn crate and does no I/O.
//!
//! * [`Timestamp`] — time since the start of a log, integer nanoseconds.
//! * [`frames`] — the inertial frame `[forward, right, down]` of thesis
//!   3.1.2.1.3 and rover poses (`world_from_rover`).
//! * [`grid`] — the 20 cm terrain patch grid (thesis 1.4.2, 5.1.2.4).
//! * [`class`] — terrain classes by appearance ([`TerrainClass`]) and by
//!   traction ([`TractionClass`], Table 5-3).
//! * [`appearance`] — what one stereo frame saw of one patch
//!   ([`appearance::PatchAppearance`]), the 17-element feature layout.
//! * [`learn`] — the `Fit` / `Predict` / `DecisionFunction` traits shared
//!   by every learner.
//! * [`prediction`] — a patch's class probabilities with *Unknown* last
//!   ([`TerrainPrediction`]), from the classifier to the map.
//! * [`splitmix`] — SplitMix64, for numbers reproduced bit for bit outside
//!   Rust (benchmark data of the Python reference scripts, derived seeds).
//!
//! ## Example
//! ```
//! use terra_core::{frames::Pose, grid::PatchIndex, Timestamp, TractionClass};
//! let pose = Pose::from_xyz_rpy([1.05, 0.0, 0.0], [0.0, 0.0, 0.0]);
//! let patch = PatchIndex::from_position_m(pose.position_m[0], pose.position_m[1]);
//! assert_eq!(patch, PatchIndex { forward: 5, right: 0 });
//! assert_eq!(Timestamp::from_secs_f64(1.5).as_nanos(), 1_500_000_000);
//! assert_eq!(TractionClass::from_dpw_lower_bound(0.3), TractionClass::B);
//! ```
#![deny(missing_docs)]

pub mod appearance;
pub mod class;
pub mod frames;
pub mod grid;
pub mod learn;
pub mod prediction;
pub mod splitmix;
mod time;

pub use class::{TerrainClass, TractionClass};
pub use prediction::TerrainPrediction;
pub use time::Timestamp;
