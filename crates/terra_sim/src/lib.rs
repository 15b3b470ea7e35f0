//! # terra_sim — terralearn's field site
//!
//! Brief overview: no TORTOISE data exists here, so this crate stands in
//! for the rover, the beach and the lab (thesis App. A-C). A scenario TOML
//! describes a world (height field, terrain classes laid out as blobs,
//! outcrops, mats and bands, per-class geometry, true soil parameters with
//! per-patch scatter), the rover and its drive plan, the sensors, and every
//! difficulty as a named parameter (see `docs/scenarios.md`). Simulating it
//! with a seed yields a `terra_log::SensorLog` (what the rover measured) and
//! a separate `terra_truth::GroundTruth` (what only the simulator knows).
//!
//! Place in the data flow (ARCHITECTURE.md, layer 2): `terra_sim` writes
//! logs through `terra_log` and asks `terra_mech`'s `TruthWheelModel` for
//! the steady wheel-terrain state; the learner (`terra_system`) only ever
//! sees the sensor part; `terra_eval` reads the truth.
//!
//! Main types and functions:
//! * [`Scenario`] — a parsed and validated scenario ([`Scenario::load`],
//!   built-ins `beach`, `testbed`, `mars` embedded with `include_str!`).
//! * [`World`] — the generated height field, class raster and patch scatter.
//! * [`simulate`] → [`Simulation`] (`log`, `truth`, [`Summary`]); write it
//!   with [`Simulation::write`].
//! * [`behavior::Schedule`] — Behaviors 1 and 2 of 2.2.2.1 with their exact timings.
//! * [`SimError`] — names the scenario file, the key and what was expected.
//!
//! **Invariant:** truth and measurement are kept apart: `traverse` and
//! `testbed` produce true state records; `sensors` and `vibration` turn
//! them into readings with their own random streams. Every random choice
//! derives from the one `u64` seed, so the same scenario and seed give
//! byte-identical logs.
//!
//! ## Example
//! ```
//! use terra_sim::{simulate, Scenario};
//! let mut scenario = Scenario::builtin("beach")?;
//! scenario.drive.distance_m = 0.3; // a short traverse
//! scenario.cameras.enabled = false; // proprioception only (cameras: tests/camera.rs)
//! let sim = simulate(&scenario, 7)?;
//! assert!(sim.log.torque.as_ref().is_some_and(|t| !t.is_empty()));
//! assert!(sim.truth.class_raster.is_some());
//! let dir = tempfile::tempdir().map_err(|e| terra_sim::SimError::Log(e.to_string()))?;
//! sim.write(dir.path())?;
//! # Ok::<(), terra_sim::SimError>(())
//! ```
#![deny(missing_docs)]

pub mod behavior;
pub mod camera;
mod error;
mod output;
pub mod random;
pub mod rover;
pub mod scenario;
mod sensors;
pub mod soil;
mod testbed;
mod traverse;
pub mod vibration;
pub mod world;

pub use camera::{CameraRig, CameraSpec, LightingSpec, RangeSource, StereoRender};
pub use error::{Result, SimError};
pub use output::{CameraFrames, Simulation, Summary, VibrationTarget};
pub use scenario::{BUILTINS, Scenario, ScenarioKind, builtin_names};
pub use world::World;

/// Simulate `scenario` with `seed`.
///
/// # Errors
/// When the wheel-terrain model finds no equilibrium for a class's soil
/// ([`SimError::WheelModel`]) or the result breaks the log format.
pub fn simulate(scenario: &Scenario, seed: u64) -> Result<Simulation> {
    simulate_with_progress(scenario, seed, &|_| {})
}

/// [`simulate`], calling `progress(fraction_done)` now and then (from the
/// simulating thread; fractions are in [0, 1]).
///
/// # Errors
/// As [`simulate`].
pub fn simulate_with_progress(
    scenario: &Scenario,
    seed: u64,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation> {
    simulate_to(scenario, seed, VibrationTarget::Memory, progress)
}

/// [`simulate_with_progress`] with the traverse's microphone signal
/// written into `target` as it is synthesized: with
/// [`VibrationTarget::Wav`] a traverse of any length takes memory for its
/// 26.7 Hz streams and truth only (the testbed has no microphone and
/// ignores `target`).
///
/// # Errors
/// As [`simulate`], and [`SimError::Log`] when the WAV file cannot be written.
pub fn simulate_to(
    scenario: &Scenario,
    seed: u64,
    target: VibrationTarget<'_>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation> {
    match scenario.kind {
        ScenarioKind::Traverse => output::traverse_simulation(scenario, seed, target, progress),
        ScenarioKind::Testbed => testbed::simulate(scenario, seed, progress),
    }
}
