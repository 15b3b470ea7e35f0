//! # terra_eval — the thesis's tables and figures, regenerated
//!
//! Brief overview: every thesis result we reproduce has an experiment here
//! that makes its data sets with the simulator (`terra_sim`), computes
//! features from the **sensor part** of each log with the same crates the
//! rover uses (`terra_signal`, `terra_learn`), scores them against the
//! **truth part**, and writes JSON results, a markdown table with our
//! numbers beside the thesis's, and PNG figures (through `terra_report`).
//! Each is an [`experiment::Experiment`]; [`experiment::ALL`] lists them.
//!
//! Place in the data flow (ARCHITECTURE.md, layer 3): on top of everything.
//! **Boundary:** reads truth (`terra_truth::GroundTruth`) only to score. The two
//! paths are separate modules: [`sensors`] reads only `SensorLog` (features),
//! [`terra_truth::label`] reads only `GroundTruth` (labels); [`data::Traverse`] carries
//! both side by side, read back from disk by `terra_log::read_sensor_log` and
//! `terra_truth::read_ground_truth`.
//!
//! Experiments:
//! * [`vibration`] — Fig. 2-4 (per-class ROC, leave-one-traverse-out; the
//!   fraction classified vs. confidence curve) and Fig. 2-5 (PCA), plus the
//!   5.1.2.2 patch-label agreement rule (`terra_map::PatchLabels`) applied
//!   to the held-out predictions, with patches from the rover's odometry.
//! * [`torque`] — Table 2-2 (k-means maximum classification accuracy, mean
//!   and 95 % CI over traverses, per behavior) and Figs. 2-6, 2-7.
//! * [`visual_classifier`] — Table 3-1 and Fig. 3-5 (per-mode linear SVMs
//!   fused by naive Bayes on six simulated beach data sets, C = 10 and C
//!   tuned by cross-validation), and [`novelty`] — Table 3-2 and Figs. 3-6,
//!   3-7 (two-class vs one-class SVM vs mixture of Gaussians, rock and grass
//!   novel); their data sets come from [`visual_data`] (sensor path and
//!   truth path in separate modules).
//! * [`learning_system`] — Figs. 5-12 to 5-14 (the 5.2 learner on a
//!   simulated 10 m beach traverse, run by `terra_run`, the engine of
//!   `terralearn run`) with the map scored against truth over distance.
//!
//! ## Example
//! ```
//! use terra_core::{TerrainClass, Timestamp};
//! use terra_truth::label::{label_over, TruthLabel};
//! use terra_truth::WheelStateSample;
//!
//! // The truth path: which class was under the right-front wheel in [0, 1) s?
//! let wheel: Vec<WheelStateSample> = (0..27)
//!     .map(|k| WheelStateSample {
//!         t: Timestamp::from_secs_f64(k as f64 / 26.7),
//!         slip: 0.0, load_n: 29.4, sinkage_m: 0.01, drawbar_pull_n: 1.0, torque_nm: 0.5,
//!         class: Some(TerrainClass::Sand),
//!     })
//!     .collect();
//! let label = label_over(&wheel, Timestamp::ZERO, Timestamp::from_secs_f64(1.0));
//! assert_eq!(label, TruthLabel::Pure(TerrainClass::Sand));
//! ```
//! Running a full experiment (a few minutes in release):
//! ```no_run
//! use terra_eval::vibration;
//! use terra_report::output::OutputDir;
//! let mut out = OutputDir::create(&OutputDir::default_path(vibration::NAME))?;
//! let report = vibration::run(&vibration::VibrationConfig::default(), &mut out)?;
//! println!("{}", vibration::markdown(&report));
//! # Ok::<(), terra_eval::EvalError>(())
//! ```
#![deny(missing_docs)]

pub mod borealtc;
pub mod data;
mod error;
pub mod experiment;
pub mod learning_system;
pub mod mech;
pub mod novelty;
pub mod self_supervised;
pub mod sensors;
pub mod torque;
pub mod vibration;
pub mod visual_classifier;
pub mod visual_data;

pub use error::{EvalError, Result};
