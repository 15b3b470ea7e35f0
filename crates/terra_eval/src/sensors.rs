//! **The sensor path**: everything here reads only `terra_log::SensorLog`
//! (what a real rover would have measured). Features come from here.
//!
//! The segmentation lives in `terra_system::proprio` (the learner needs
//! the same segments); this module re-exports it so the experiments and
//! the learner cut a log the same way.

pub use terra_system::proprio::{
    TorqueWindow, Unusable, VibrationSegment, driving_windows, slip_cycles, vibration_segments,
    wheel_patches,
};
