//! End-to-end tests of the simulator on short scenarios (kept fast in the
//! dev profile).

use terra_log::sample::folder_bytes;

use terra_core::TerrainClass;
use terra_log::{BehaviorState, StreamKind};
use terra_sim::scenario::BehaviorKind;
use terra_sim::{Scenario, SimError, World, simulate};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn short_beach(distance_m: f64) -> Result<Scenario, SimError> {
    let mut s = Scenario::builtin("beach")?;
    s.drive.distance_m = distance_m;
    // Proprioception only: the cameras have their own tests (tests/camera.rs).
    s.cameras.enabled = false;
    Ok(s)
}

#[test]
fn same_scenario_and_seed_give_byte_identical_logs() -> TestResult {
    let scenario = short_beach(0.6)?;
    let (a, b, c) = (
        tempfile::tempdir()?,
        tempfile::tempdir()?,
        tempfile::tempdir()?,
    );
    simulate(&scenario, 11)?.write(a.path())?;
    simulate(&scenario, 11)?.write(b.path())?;
    simulate(&scenario, 12)?.write(c.path())?;
    let (fa, fb, fc) = (
        folder_bytes(a.path()),
        folder_bytes(b.path()),
        folder_bytes(c.path()),
    );
    assert!(
        fa.len() >= 15,
        "expected all sensor and truth files, got {}",
        fa.len()
    );
    assert_eq!(
        fa.iter().map(|f| &f.0).collect::<Vec<_>>(),
        fb.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{name} differs between two runs with the same seed");
    }
    // Thread count does not change the bytes (parallel work uses per-item streams).
    let d = tempfile::tempdir()?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| simulate(&scenario, 11))?.write(d.path())?;
    assert!(
        folder_bytes(d.path()) == fa,
        "one thread and many threads differ"
    );
    let differing = fa.iter().zip(&fc).filter(|(x, y)| x.1 != y.1).count();
    assert!(
        differing > 5,
        "a different seed should change most files ({differing} differ)"
    );
    // Streaming the microphone straight into the log's WAV file (as
    // `terralearn simulate` does) writes the same bytes as holding it.
    let e = tempfile::tempdir()?;
    let wav = e.path().join("vibration.wav");
    let streamed = terra_sim::simulate_to(
        &scenario,
        11,
        terra_sim::VibrationTarget::Wav(&wav),
        &|_| {},
    )?;
    let v = streamed.log.vibration.as_ref().ok_or("vibration")?;
    assert!(v.samples.in_memory().is_none(), "left in the file");
    streamed.write(e.path())?;
    assert!(
        folder_bytes(e.path()) == fa,
        "streamed and in-memory logs differ"
    );
    Ok(())
}

#[test]
fn written_log_reads_back_with_all_streams_at_their_rates() -> TestResult {
    let scenario = short_beach(0.5)?;
    let sim = simulate(&scenario, 3)?;
    let dir = tempfile::tempdir()?;
    sim.write(dir.path())?;
    let log = terra_log::read_sensor_log(dir.path())?;
    // Every stream of the rover, and none of the testbed's force sensor or
    // of the format-2 channels of imported robots.
    for kind in StreamKind::ALL {
        let expected = !matches!(
            kind,
            StreamKind::DrawbarPull
                | StreamKind::VibrationChannels
                | StreamKind::WheelTorque
                | StreamKind::WheelSpeed
                | StreamKind::TerrainLabels
        );
        assert_eq!(log.has_stream(kind), expected, "stream {kind}");
    }
    let duration = log.manifest.time_span.duration_s();
    let torque = log.torque.as_ref().map_or(0, Vec::len) as f64;
    assert!(
        (torque / duration - 26.7).abs() < 0.5,
        "torque rate {}",
        torque / duration
    );
    let vib = log.vibration.as_ref().map_or(0, |v| v.samples.len()) as f64;
    assert!(
        (vib / duration - 44_100.0).abs() < 50.0,
        "vibration rate {}",
        vib / duration
    );
    let frames = log.sinkage_abs.as_ref().map_or(0, Vec::len) as f64;
    assert!(
        (frames / duration - 2.0).abs() < 0.2,
        "camera rate {}",
        frames / duration
    );
    let truth = terra_truth::read_ground_truth(dir.path())?.ok_or("truth part")?;
    assert!(truth.patches.as_ref().is_some_and(|p| !p.is_empty()));
    assert!(
        truth
            .height_field
            .as_ref()
            .is_some_and(|h| h.geometry.resolution_m <= 0.02)
    );
    Ok(())
}

#[test]
fn beach_class_proportions_along_the_path_are_roughly_81_13_6() -> TestResult {
    let scenario = Scenario::builtin("beach")?;
    let mut rasters = Vec::new();
    for seed in 1..=4 {
        let world = World::generate(&scenario, seed);
        let frac = |c: TerrainClass| {
            world
                .track_fractions
                .iter()
                .find(|(k, _)| *k == c)
                .map_or(0.0, |x| x.1)
        };
        let (sand, grass, rock) = (
            frac(TerrainClass::Sand),
            frac(TerrainClass::BeachGrass),
            frac(TerrainClass::Rock),
        );
        assert!((sand - 0.81).abs() < 0.05, "seed {seed}: sand {sand}");
        assert!((grass - 0.13).abs() < 0.04, "seed {seed}: grass {grass}");
        assert!((rock - 0.06).abs() < 0.03, "seed {seed}: rock {rock}");
        rasters.push(world.class_codes);
    }
    for i in 0..rasters.len() {
        for j in i + 1..rasters.len() {
            assert!(
                rasters[i] != rasters[j],
                "seeds {} and {} gave the same traverse",
                i + 1,
                j + 1
            );
        }
    }
    Ok(())
}

#[test]
fn testbed_covers_all_12_combinations_at_two_slips_twice() -> TestResult {
    let scenario = Scenario::builtin("testbed")?;
    let sim = simulate(&scenario, 5)?;
    let runs = &sim.log.manifest.runs;
    let tb = scenario.testbed.as_ref().ok_or("testbed table")?;
    assert_eq!(tb.combos.len(), 12);
    for c in &tb.combos {
        let of = |lo: f64, hi: f64| {
            runs.iter()
                .filter(|r| {
                    r.terrain == c.class
                        && r.vertical_load_n == c.load_n
                        && (lo..=hi).contains(&r.commanded_slip)
                })
                .count()
        };
        assert!(
            of(0.04, 0.23) >= 2,
            "{} at {} N: low-slip runs",
            c.class,
            c.load_n
        );
        assert!(
            of(0.2, 0.5) >= 2,
            "{} at {} N: high-slip runs",
            c.class,
            c.load_n
        );
    }
    assert!(sim.log.drawbar_pull.as_ref().is_some_and(|d| !d.is_empty()));
    let truth_runs = sim.truth.runs.as_ref().ok_or("run truth")?;
    assert_eq!(truth_runs.len(), runs.len());
    // Physics the truth must show: more slip, more pull (same combination).
    for c in &tb.combos {
        let dpw = |lo: f64, hi: f64| {
            let v: Vec<f64> = truth_runs
                .iter()
                .filter(|r| {
                    r.terrain == c.class
                        && r.vertical_load_n == c.load_n
                        && r.slip >= lo
                        && r.slip < hi
                })
                .map(|r| r.dpw)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let low_runs = truth_runs
            .iter()
            .filter(|r| r.terrain == c.class && r.vertical_load_n == c.load_n)
            .map(|r| r.slip)
            .fold(f64::INFINITY, f64::min);
        let high_runs = truth_runs
            .iter()
            .filter(|r| r.terrain == c.class && r.vertical_load_n == c.load_n)
            .map(|r| r.slip)
            .fold(0.0, f64::max);
        if high_runs - low_runs > 0.05 {
            assert!(
                dpw(0.0, low_runs + 0.02) <= dpw(high_runs - 0.02, 1.0) + 0.02,
                "{} {}",
                c.class,
                c.load_n
            );
        }
    }
    Ok(())
}

#[test]
fn torque_clips_at_the_sensor_range() -> TestResult {
    let mut scenario = short_beach(0.8)?;
    scenario.sensors.torque.range_nm = 0.6;
    let sim = simulate(&scenario, 2)?;
    let torque = sim.log.torque.as_ref().ok_or("torque")?;
    assert!(torque.iter().all(|s| s.torque_nm.abs() <= 0.6));
    let clipped = torque.iter().filter(|s| s.torque_nm.abs() >= 0.6).count();
    assert!(clipped > 10, "expected clipped samples, got {clipped}");
    assert!(sim.summary.torque_clipped_fraction > 0.0);
    // The truth is not clipped.
    let truth = sim.truth.wheel_state.as_ref().ok_or("wheel state")?;
    assert!(truth.iter().any(|w| w.torque_nm > 0.6));
    Ok(())
}

#[test]
fn induced_slip_raises_torque_and_sinkage() -> TestResult {
    // One Behavior-1 cycle and a bit (20 s): 11 s drive, then 33/50/67 %.
    let mut scenario = short_beach(0.6)?;
    scenario.drive.behavior = BehaviorKind::IncrementalSlip;
    let sim = simulate(&scenario, 4)?;
    let torque = sim.log.torque.as_ref().ok_or("torque")?;
    let behavior = sim.log.behavior.as_ref().ok_or("behavior")?;
    let truth = sim.truth.wheel_state.as_ref().ok_or("truth")?;
    let mean_in = |state: BehaviorState| {
        let v: Vec<(f64, f64)> = torque
            .iter()
            .zip(truth)
            .filter(|(t, _)| {
                behavior
                    .iter()
                    .any(|b| b.state == state && b.start <= t.t && t.t < b.end)
            })
            .map(|(t, w)| (t.torque_nm, w.slip))
            .collect();
        let n = v.len().max(1) as f64;
        (
            v.iter().map(|x| x.0).sum::<f64>() / n,
            v.iter().map(|x| x.1).sum::<f64>() / n,
            v.len(),
        )
    };
    let (drive_t, drive_s, nd) = mean_in(BehaviorState::Drive);
    let (slip_t, slip_s, ns) = mean_in(BehaviorState::Slip67);
    assert!(nd > 100 && ns > 20, "{nd} {ns}");
    assert!(
        slip_s > 0.55 && drive_s < 0.2,
        "true slip {drive_s} -> {slip_s}"
    );
    assert!(slip_t > drive_t + 0.3, "torque {drive_t} -> {slip_t}");
    Ok(())
}

#[test]
fn stop_and_spin_reaches_full_slip_and_stops_the_body() -> TestResult {
    let mut scenario = short_beach(0.35)?;
    scenario.drive.behavior = BehaviorKind::StopAndSpin;
    let sim = simulate(&scenario, 6)?;
    let truth = sim.truth.wheel_state.as_ref().ok_or("truth")?;
    let poses = sim.truth.poses.as_ref().ok_or("poses")?;
    // During the second half of the first spin (13-15 s) slip is 1 and the body is still.
    let spin: Vec<usize> = truth
        .iter()
        .enumerate()
        .filter(|(_, w)| (13.0..14.9).contains(&w.t.as_secs_f64()))
        .map(|(i, _)| i)
        .collect();
    assert!(!spin.is_empty());
    for &i in &spin {
        assert!(truth[i].slip > 0.99, "slip {}", truth[i].slip);
    }
    let (a, b) = (
        poses[spin[0]].pose.position_m[0],
        poses[spin[spin.len() - 1]].pose.position_m[0],
    );
    assert!(
        (b - a).abs() < 1e-6,
        "body moved {} m while spinning",
        b - a
    );
    Ok(())
}

#[test]
fn odometry_drifts_because_wheels_slip() -> TestResult {
    let mut scenario = short_beach(1.5)?;
    scenario.sensors.odometry.radius_error = 0.0;
    scenario.sensors.odometry.heading_noise_rad_per_sqrt_m = 0.0;
    scenario.sensors.odometry.heading_bias_rad = 0.0;
    let sim = simulate(&scenario, 8)?;
    let odo = sim.log.odometry.as_ref().ok_or("odometry")?;
    let truth = sim.truth.poses.as_ref().ok_or("poses")?;
    let (o, t) = (
        odo[odo.len() - 1].pose.position_m[0],
        truth[truth.len() - 1].pose.position_m[0],
    );
    // Slip makes the wheels turn more than the body travels: odometry overestimates.
    assert!(o > t * 1.01, "odometry {o} m vs true {t} m");
    assert!(o < t * 1.3);
    Ok(())
}

#[test]
fn mars_drift_first_appears_well_into_the_traverse() -> TestResult {
    let scenario = Scenario::builtin("mars")?;
    for seed in [1, 2] {
        let world = World::generate(&scenario, seed);
        let track_y = scenario.rover_track_m() / 2.0;
        let first = (0..1500)
            .map(|k| f64::from(k) * 0.01)
            .find(|&x| world.class_at(x, track_y) == TerrainClass::Drift)
            .ok_or("no drift on the track")?;
        assert!(first >= 6.0, "seed {seed}: drift at {first} m");
    }
    Ok(())
}

#[test]
fn every_builtin_simulates_for_several_seeds() -> TestResult {
    for name in ["beach", "mars", "testbed"] {
        let mut scenario = Scenario::builtin(name)?;
        scenario.drive.distance_m = 0.25;
        scenario.cameras.enabled = false;
        for seed in [21, 22, 23] {
            let sim = simulate(&scenario, seed)?;
            let dir = tempfile::tempdir()?;
            sim.write(dir.path())?;
            assert!(sim.summary.duration_s > 5.0, "{name} seed {seed}");
        }
    }
    Ok(())
}
