//! Making an experiment's data sets: simulate a traverse, write its log,
//! read it back through `terra_log` — the sensor part with
//! `read_sensor_log`, the truth part with `read_ground_truth` — and keep
//! the two apart in [`Traverse`].

use std::path::Path;

use terra_log::SensorLog;
use terra_sim::Scenario;
use terra_truth::GroundTruth;

use crate::error::{EvalError, Result};
use terra_run::RunError;

/// One simulated traverse as the experiments see it: what the rover
/// measured, and (separately) what only the simulator knows.
#[derive(Debug, Clone)]
pub struct Traverse {
    /// `scenario-seed`, e.g. `beach_vibration-1`.
    pub name: String,
    /// Simulation seed.
    pub seed: u64,
    /// The sensor part (what features are computed from).
    pub sensors: SensorLog,
    /// The truth part (what labels are taken from).
    pub truth: GroundTruth,
}

/// Simulate `scenario` with `seed`, write the log under `work_dir`, read
/// both parts back, and remove the folder (a 15 m traverse is about 50 MB).
///
/// # Errors
/// [`RunError::Simulation`], [`RunError::Log`], or
/// [`RunError::Missing`] when the log has no truth part.
pub fn simulate_traverse(scenario: &Scenario, seed: u64, work_dir: &Path) -> Result<Traverse> {
    let sim_error = |message: String| RunError::Simulation {
        scenario: scenario.name.clone(),
        seed,
        message,
    };
    let sim = terra_sim::simulate(scenario, seed).map_err(|e| sim_error(e.to_string()))?;
    let name = format!("{}-{seed}", scenario.name);
    let dir = work_dir.join(&name);
    sim.write(&dir).map_err(|e| sim_error(e.to_string()))?;
    drop(sim);
    let log_error = |source| RunError::Log {
        path: dir.clone(),
        source,
    };
    // The sensor path and the truth path: two readers, two values.
    let sensors = terra_log::read_sensor_log(&dir).map_err(log_error)?;
    let truth = terra_truth::read_ground_truth(&dir)
        .map_err(log_error)?
        .ok_or_else(|| RunError::Missing {
            log: name.clone(),
            what: "the truth part (truth/)",
        })?;
    // Best effort: a leftover folder in a temporary directory is harmless.
    let _ = std::fs::remove_dir_all(&dir);
    Ok(Traverse {
        name,
        seed,
        sensors,
        truth,
    })
}

/// Set a traverse scenario's behavior and distance, making the terrain long
/// enough to hold the drive (the simulator's world ends at `terrain.length_m`),
/// with the cameras off (the proprioceptive experiments do not use them).
///
/// # Errors
/// [`EvalError::Config`] if the scenario rejects the values.
pub fn with_drive(
    mut scenario: Scenario,
    name: &str,
    behavior: terra_sim::scenario::BehaviorKind,
    distance_m: f64,
) -> Result<Scenario> {
    scenario.name = name.to_string();
    scenario.drive.behavior = behavior;
    scenario.drive.distance_m = distance_m;
    // Chapter 2 uses proprioception only: rendering stereo and belly frames
    // would multiply the simulation time and log size for nothing.
    scenario.cameras.enabled = false;
    // Margin for the rover's length and the final state.
    scenario.terrain.length_m = scenario.terrain.length_m.max(distance_m + 2.0);
    scenario
        .validate(name)
        .map_err(|e| EvalError::Config(e.to_string()))?;
    Ok(scenario)
}
