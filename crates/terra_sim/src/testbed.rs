//! The FSRL wheel-terrain interaction testbed (App. C) running the
//! experiments of 4.3.1.
//!
//! A 4.8 cm wide, 20 cm diameter sand-bonded plastic wheel (no grousers)
//! is carried along a 90 cm bin at a set forward speed while its angular
//! speed imposes the slip. Each terrain/load combination runs
//! `repeats` times at a low slip (0.04-0.23) and at a high slip (0.2-0.5).
//! The bin is re-prepared before each run, so each run draws its own soil
//! scatter. Streams: torque (7 N m sensor), the wheel tachometer angle
//! (FR column of the encoders), the linear-potentiometer sinkage (as both
//! absolute and relative sinkage), the six-axis sensor's drawbar pull, and
//! the run table; the truth holds each run's soil, true slip and true DP/W.

use terra_core::{TerrainClass, Timestamp};
use terra_log::{
    AbsSinkageSample, Behavior, BehaviorInterval, BehaviorState, DrawbarPullSample, EncoderSample,
    Manifest, Platform, SensorInfo, SensorLog, SinkageSample, StreamKind, TestbedRun, TimeSpan,
    TorqueSample,
};
use terra_mech::WheelGeometry;
use terra_truth::{GroundTruth, TestbedRunTruth, WheelStateSample};

use crate::error::{Result, SimError};
use crate::output::{Simulation, Summary, class_time_fractions, difficulty_notes};
use crate::random::{OrnsteinUhlenbeck, normal, stream, uniform};
use crate::scenario::Scenario;
use crate::sensors::torque_reading;
use crate::soil::{SCATTER_DIMS, steady_state, true_soil};

/// Idle time between runs (wheel lifted, carriage returned), s.
const GAP_S: f64 = 4.0;
/// Margin at each end of the bin, m.
const BIN_MARGIN_M: f64 = 0.05;
/// Physics sub-steps per sample.
const SUBSTEPS: usize = 4;

/// One planned run.
#[derive(Debug, Clone)]
struct Plan {
    run_id: u32,
    class: TerrainClass,
    load_n: f64,
    slip: f64,
}

/// Simulate the testbed scenario.
pub(crate) fn simulate(
    scenario: &Scenario,
    seed: u64,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation> {
    let Some(tb) = scenario.testbed.as_ref() else {
        return Err(SimError::ScenarioValue {
            file: scenario.name.clone(),
            key: "testbed".into(),
            value: "(missing)".into(),
            expected: "a [testbed] table".into(),
        });
    };
    let wheel = WheelGeometry {
        radius_m: tb.wheel_diameter_m / 2.0,
        width_m: tb.wheel_width_m,
        grouser_count: 0,
        grouser_height_m: 0.0,
    };
    let mut rng = stream(seed, "testbed.plan", 0);
    let mut plans = Vec::new();
    for c in &tb.combos {
        for range in [tb.low_slip, tb.high_slip] {
            let nominal = uniform(&mut rng, range[0], range[1]);
            for _ in 0..tb.repeats {
                let slip = (nominal + 0.01 * normal(&mut rng)).clamp(range[0], range[1]);
                plans.push(Plan {
                    run_id: plans.len() as u32 + 1,
                    class: c.class,
                    load_n: c.load_n,
                    slip,
                });
            }
        }
    }

    let rate = tb.rate_hz;
    let dt = 1.0 / (rate * SUBSTEPS as f64);
    let travel_m = tb.bin_length_m - 2.0 * wheel.radius_m - 2.0 * BIN_MARGIN_M;
    let run_s = travel_m / tb.carriage_speed_m_per_s;
    let mut rec = Recorder::new(tb, stream(seed, "testbed.sensors", 0));
    let mut runs = Vec::new();
    let mut run_truth = Vec::new();
    let mut behavior = Vec::new();
    let mut angle = 0.0f64;
    let mut n = 0usize; // sample index
    let total = plans.len();
    for (p_index, plan) in plans.iter().enumerate() {
        let spec = scenario
            .class(plan.class)
            .ok_or_else(|| SimError::WheelModel {
                class: plan.class.to_string(),
                message: "class not defined".into(),
            })?;
        let mut zrng = stream(seed, "testbed.run_soil", u64::from(plan.run_id));
        let mut z = [0.0; SCATTER_DIMS];
        for v in &mut z {
            *v = normal(&mut zrng);
        }
        let soil = true_soil(spec, &z, wheel.width_m);
        let steady = steady_state(&soil, &wheel, plan.load_n, plan.slip)?;
        let mut drng = stream(seed, "testbed.dynamics", u64::from(plan.run_id));
        let mut fluct = OrnsteinUhlenbeck::new(&mut drng);
        let mut slip_noise = OrnsteinUhlenbeck::new(&mut drng);
        let tspec = &spec.torque;

        // Idle gap before the run: wheel resting, nothing turning.
        let gap_end = n as f64 / rate + GAP_S;
        while (n as f64) / rate < gap_end {
            rec.record(
                angle,
                WheelStateSample {
                    t: Timestamp::from_secs_f64(n as f64 / rate),
                    slip: 0.0,
                    load_n: plan.load_n,
                    sinkage_m: 0.0,
                    drawbar_pull_n: 0.0,
                    torque_nm: 0.0,
                    class: Some(plan.class),
                },
            );
            n += 1;
        }
        let start_n = n;
        let start = Timestamp::from_secs_f64(start_n as f64 / rate);
        let (mut t_dyn, mut z_dyn, mut dp_dyn) = (0.0f64, 0.0f64, 0.0f64);
        let (mut slip_sum, mut dp_sum, mut count) = (0.0, 0.0, 0usize);
        let samples_in_run = (run_s * rate).round() as usize;
        for k in 0..samples_in_run {
            let mut slip = plan.slip;
            for _ in 0..SUBSTEPS {
                slip = (plan.slip + 0.005 * slip_noise.step(&mut drng, dt, 0.5)).clamp(0.0, 0.99);
                let f =
                    1.0 + tspec.fluctuation * fluct.step(&mut drng, dt, tspec.fluctuation_time_s);
                let ramp = (k as f64 / rate / 0.5).min(1.0);
                t_dyn += (steady.torque_nm * f * ramp - t_dyn) * (dt / tspec.buildup_s).min(1.0);
                z_dyn += (steady.sinkage_m - z_dyn) * (dt / 0.8).min(1.0);
                dp_dyn +=
                    (steady.drawbar_pull_n * f * ramp - dp_dyn) * (dt / tspec.buildup_s).min(1.0);
                let omega = tb.carriage_speed_m_per_s / (wheel.radius_m * (1.0 - slip));
                angle += omega * dt;
            }
            rec.record(
                angle,
                WheelStateSample {
                    t: Timestamp::from_secs_f64(n as f64 / rate),
                    slip,
                    load_n: plan.load_n,
                    sinkage_m: z_dyn,
                    drawbar_pull_n: dp_dyn,
                    torque_nm: t_dyn,
                    class: Some(plan.class),
                },
            );
            if k * 2 >= samples_in_run {
                slip_sum += slip;
                dp_sum += dp_dyn;
                count += 1;
            }
            n += 1;
        }
        let end = Timestamp::from_secs_f64((n - 1) as f64 / rate);
        runs.push(TestbedRun {
            run_id: plan.run_id,
            terrain: plan.class,
            vertical_load_n: plan.load_n,
            commanded_slip: plan.slip,
            start,
            end,
        });
        behavior.push(BehaviorInterval {
            start,
            end,
            behavior: Behavior::Testbed,
            state: BehaviorState::Run,
            commanded_slip: plan.slip,
        });
        let mean_dp = dp_sum / count.max(1) as f64;
        run_truth.push(TestbedRunTruth {
            run_id: plan.run_id,
            terrain: plan.class,
            soil: soil.params.clone(),
            vertical_load_n: plan.load_n,
            slip: slip_sum / count.max(1) as f64,
            drawbar_pull_n: mean_dp,
            dpw: mean_dp / plan.load_n,
        });
        progress((p_index + 1) as f64 / total as f64);
    }
    let Recorder {
        torque,
        encoders,
        sink_abs,
        sink_rel,
        dp,
        wheel_state,
        ..
    } = rec;
    let end = torque
        .last()
        .map_or(Timestamp::ZERO, |s: &TorqueSample| s.t);

    let geometry = terra_log::RoverGeometry {
        name: "FSRL testbed black plastic wheel".to_owned(),
        wheel_radius_m: wheel.radius_m,
        wheel_width_m: wheel.width_m,
        grouser_count: 0,
        grouser_height_m: 0.0,
        wheelbase_m: None,
        track_m: None,
        mass_kg: None,
        static_wheel_load_n: None,
    };
    let mut manifest = Manifest::new(
        Platform::Testbed,
        scenario.name.clone(),
        seed,
        geometry,
        TimeSpan {
            start: Timestamp::ZERO,
            end,
        },
    );
    let mut info = |kind: StreamKind, description: &str| {
        let mut i = SensorInfo::new(
            kind,
            if kind == StreamKind::Behavior {
                None
            } else {
                Some(rate)
            },
        );
        i.description = description.to_owned();
        manifest.sensors.push(i);
    };
    info(
        StreamKind::Torque,
        "rotating torque sensor (Cooper LXT 982), 7 N m range",
    );
    info(
        StreamKind::WheelEncoders,
        "tachometer-integrated wheel angle in the FR column; other wheels NaN",
    );
    info(
        StreamKind::Behavior,
        "one `run` interval per testbed run at its commanded slip",
    );
    info(
        StreamKind::SinkageAbs,
        "linear potentiometer on the carriage: rim depth below the initial surface",
    );
    info(
        StreamKind::SinkageRel,
        "same potentiometer (relative use: differences between slips)",
    );
    info(
        StreamKind::DrawbarPull,
        "six-axis force-torque sensor (JR3 UFS-3515A100), horizontal force",
    );
    manifest.notes = difficulty_notes(scenario);
    manifest.notes.push(format!(
        "{} runs: {} combos x 2 slips x {} repeats",
        runs.len(),
        tb.combos.len(),
        tb.repeats
    ));
    manifest.runs = runs;
    let mut log = SensorLog::new(manifest);
    let clipped = torque
        .iter()
        .filter(|s| s.torque_nm.abs() >= tb.torque_range_nm)
        .count() as f64
        / torque.len().max(1) as f64;
    log.torque = Some(torque);
    log.wheel_encoders = Some(encoders);
    log.behavior = Some(behavior);
    log.sinkage_abs = Some(sink_abs);
    log.sinkage_rel = Some(sink_rel);
    log.drawbar_pull = Some(dp);
    let summary = Summary {
        scenario: scenario.name.clone(),
        seed,
        duration_s: end.as_secs_f64(),
        distance_m: 0.0,
        class_time_fractions: class_time_fractions(wheel_state.iter().filter_map(|w| w.class)),
        track_fractions: Vec::new(),
        torque_clipped_fraction: clipped,
        odometry_error_m: 0.0,
        testbed_runs: run_truth.len(),
    };
    let truth = GroundTruth {
        poses: None,
        height_field: None,
        class_raster: None,
        patches: None,
        wheel_state: Some(wheel_state),
        runs: Some(run_truth),
        notes: vec![
            "testbed: per-run soil drawn with the class scatter (bin re-prepared each run)"
                .to_owned(),
        ],
    };
    Ok(Simulation {
        log,
        truth,
        summary,
        cameras: None,
    })
}

/// The testbed's sensor streams and the wheel's true state as they are
/// recorded, sample by sample.
struct Recorder<'a> {
    tb: &'a crate::scenario::TestbedSpec,
    rng: crate::random::SimRng,
    torque_bias: f64,
    force_bias: f64,
    torque: Vec<TorqueSample>,
    encoders: Vec<EncoderSample>,
    sink_abs: Vec<AbsSinkageSample>,
    sink_rel: Vec<SinkageSample>,
    dp: Vec<DrawbarPullSample>,
    wheel_state: Vec<WheelStateSample>,
}

impl<'a> Recorder<'a> {
    /// Empty streams; the sensor biases are the first draws of `rng`.
    fn new(tb: &'a crate::scenario::TestbedSpec, mut rng: crate::random::SimRng) -> Self {
        let torque_bias = 0.02 * normal(&mut rng);
        let force_bias = 0.3 * normal(&mut rng);
        Recorder {
            tb,
            rng,
            torque_bias,
            force_bias,
            torque: Vec::new(),
            encoders: Vec::new(),
            sink_abs: Vec::new(),
            sink_rel: Vec::new(),
            dp: Vec::new(),
            wheel_state: Vec::new(),
        }
    }

    /// One sample: what the sensors read of the true state `truth` (its
    /// torque, sinkage and drawbar pull, with noise and biases) at wheel
    /// angle `angle_rad`, and the true state itself.
    fn record(&mut self, angle_rad: f64, truth: WheelStateSample) {
        let (tb, rng, t) = (self.tb, &mut self.rng, truth.t);
        self.torque.push(TorqueSample {
            t,
            torque_nm: torque_reading(
                truth.torque_nm,
                self.torque_bias,
                tb.torque_noise_nm * normal(rng),
                tb.torque_range_nm,
                12,
            ),
        });
        self.encoders.push(EncoderSample {
            t,
            angle_rad: [f64::NAN, angle_rad, f64::NAN, f64::NAN],
        });
        let z = truth.sinkage_m + tb.sinkage_noise_m * normal(rng);
        self.sink_abs.push(AbsSinkageSample {
            t,
            sinkage_m: Some(z),
        });
        self.sink_rel.push(SinkageSample { t, sinkage_m: z });
        self.dp.push(DrawbarPullSample {
            t,
            force_n: truth.drawbar_pull_n + self.force_bias + tb.force_noise_n * normal(rng),
        });
        self.wheel_state.push(truth);
    }
}
