//! The rover traverse: the physics time loop that drives TORTOISE over the
//! world and records the **true** state. Sensors (module `sensors`) and the
//! microphone (module `vibration`) turn these records into measurements
//! afterwards, with their own random streams: truth and measurement are
//! kept apart.
//!
//! The physics runs at 16 x 26.7 Hz = 427.2 Hz so that every 26.7 Hz
//! sample falls exactly on a step.

use std::collections::HashMap;
use std::sync::Arc;

use rayon::prelude::*;
use terra_core::{TerrainClass, Timestamp, frames::Pose, grid::PatchIndex};

use crate::behavior::Schedule;
use crate::error::Result;
use crate::random::{OrnsteinUhlenbeck, normal, stream};
use crate::rover::{FL, FR, RL, RR, RoverGeometry, body_pose, wheel_contact, wheel_ground_points};
use crate::scenario::{ClassSpec, Scenario};
use crate::soil::{SteadyTable, TrueSoil, true_soil};
use crate::vibration::{ExcitationParams, StepRecord};
use crate::world::World;

/// Physics steps per 26.7 Hz sample.
pub const STEPS_PER_SAMPLE: usize = 16;

/// Motor speed-controller time constant, s.
const MOTOR_TAU_S: f64 = 0.12;
/// Time constant of sinkage development, s.
const SINKAGE_TAU_S: f64 = 0.8;
/// Decay of torque after braking, s.
const BRAKE_TAU_S: f64 = 0.15;
/// Time constant of the torque drop while a rigid contact slides, s.
const SLIDE_TAU_S: f64 = 0.04;
/// Extra motor torque per newton of load and metre of excavated sinkage (bulldozing), N m / (N m).
const DIG_TORQUE_PER_N_M: f64 = 3.0;
/// Travel over which a dug-in wheel climbs back out, m.
const DIG_RECOVERY_M: f64 = 0.05;
/// DP/W the three driving wheels must deliver in normal driving (rolling
/// resistance of the rover), which sets their slip.
const DRIVE_DPW: f64 = 0.06;
/// Ground speed at which the full torque fluctuation of a class is met, m/s.
const ROLLING_FLUCTUATION_SPEED_M_PER_S: f64 = 0.015;
/// Travel over which the RF axle-path slope is smoothed, m.
const CLIMB_SMOOTHING_M: f64 = 0.02;
/// Damping ratio of the compliant-contact (grass) torque response.
const COMPLIANCE_DAMPING: f64 = 0.45;

/// One true state sample at the 26.7 Hz sensor clock.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TruthSample {
    pub t: Timestamp,
    pub pose: Pose,
    /// Cumulative wheel angles, rad (motor side, FL FR RL RR).
    pub wheel_angle_rad: [f64; 4],
    pub slip: f64,
    pub load_n: f64,
    pub sinkage_m: f64,
    pub drawbar_pull_n: f64,
    /// Instantaneous true RF torque, N m.
    pub torque_nm: f64,
    /// Mean true RF torque over the preceding sample period (what an
    /// anti-aliased A/D sees), N m.
    pub torque_mean_nm: f64,
    pub class: TerrainClass,
    /// Right strut pair pitch relative to the body, rad (what the shoulder potentiometer sees).
    pub right_pair_rel_pitch_rad: f64,
    /// Whether the RF wheel's interface is hidden from the belly camera (class occlusion factor).
    pub occlusion: f64,
}

/// Everything the traverse produced.
#[derive(Debug, Clone)]
pub(crate) struct TraverseRecord {
    pub samples: Vec<TruthSample>,
    /// Physics steps that belong to the traverse (those `run` passed on
    /// after this are past the last sample).
    pub n_steps: usize,
    pub end: Timestamp,
    pub schedule: Schedule,
}

/// Soil of a (patch, class) pair and its steady-state table.
struct PatchPhysics {
    soil: TrueSoil,
    table: SteadyTable,
    excitation: ExcitationParams,
}

type PhysicsCache = HashMap<(PatchIndex, u8), Arc<PatchPhysics>>;
type CacheEntry = ((PatchIndex, u8), Arc<PatchPhysics>);

/// Per-class nominal physics for the non-instrumented wheels.
struct ClassNominal {
    table: SteadyTable,
    drive_slip: f64,
}

/// The physics step, s (`STEPS_PER_SAMPLE` per 26.7 Hz sample).
pub(crate) fn step_dt_s() -> f64 {
    1.0 / (terra_log::PROPRIO_RATE_HZ * STEPS_PER_SAMPLE as f64)
}

/// Run the traverse. `progress(fraction)` is called now and then; every
/// physics step goes to `on_step` as it is made (the microphone synthesizer
/// streams them), and the record says how many of them to keep
/// ([`TraverseRecord::n_steps`]: the steps past the last sample are trimmed).
pub(crate) fn run(
    scenario: &Scenario,
    world: &World,
    seed: u64,
    progress: &(dyn Fn(f64) + Sync),
    on_step: &mut dyn FnMut(StepRecord) -> Result<()>,
) -> Result<TraverseRecord> {
    let geom = RoverGeometry::from_scenario(scenario);
    let wheel = geom.wheel();
    let static_loads = geom.static_wheel_loads_n();
    let rf_load0 = static_loads[FR];
    let schedule = Schedule::new(scenario.drive.behavior, scenario.drive.speed_m_per_s);
    let vib_params = crate::vibration::blended_class_params(scenario);

    // Nominal per-class tables (other wheels' sinkage and drive slip).
    let mut nominal: HashMap<u8, ClassNominal> = HashMap::new();
    for c in &scenario.classes {
        let soil = true_soil(c, &[0.0; crate::soil::SCATTER_DIMS], geom.wheel_width_m);
        let table = SteadyTable::new(&soil, &wheel, rf_load0)?;
        let drive_slip = table.slip_for_dpw(DRIVE_DPW).clamp(0.0, 0.3);
        nominal.insert(c.name.code(), ClassNominal { table, drive_slip });
    }

    // Precompute the physics of every (patch, class) near the RF track, in parallel.
    let track_y = crate::world::track_y_m(scenario);
    let x_end = scenario.drive.distance_m + geom.wheelbase_m + 0.4;
    let mut keys: Vec<(PatchIndex, TerrainClass)> = Vec::new();
    let res = world.geometry.resolution_m;
    let mut x = 0.0;
    while x < x_end {
        let mut y = track_y - 0.3;
        while y < track_y + 0.3 {
            let key = (PatchIndex::from_position_m(x, y), world.class_at(x, y));
            keys.push(key);
            y += res;
        }
        x += res;
    }
    keys.sort();
    keys.dedup();
    let built: Vec<Result<CacheEntry>> = keys
        .par_iter()
        .map(|&(patch, class)| {
            let phys = build_physics(
                scenario,
                world,
                seed,
                patch,
                class,
                &geom,
                rf_load0,
                &vib_params,
            )?;
            Ok(((patch, class.code()), Arc::new(phys)))
        })
        .collect();
    let mut cache: PhysicsCache = HashMap::new();
    for b in built {
        let (k, v) = b?;
        cache.insert(k, v);
    }

    let dt = step_dt_s();
    let r = geom.wheel_radius_m;
    let r_roll_rock = r + geom.grouser_height_m;
    let mut rng = stream(seed, "traverse.dynamics", 0);
    let mut jitter: [OrnsteinUhlenbeck; 3] = [0, 1, 2].map(|_| OrnsteinUhlenbeck::new(&mut rng));
    let mut fluct = OrnsteinUhlenbeck::new(&mut rng);
    let stiffness = scenario.rover.drivetrain_stiffness_nm_per_rad;
    let distance = scenario.drive.distance_m;
    let max_steps = ((distance / scenario.drive.speed_m_per_s) * 3.0 / dt) as usize + 10_000;

    let mut omega = [0.0f64; 4];
    let mut angle = [0.0f64; 4];
    let (mut x_m, mut y_m, mut yaw) = (0.0f64, 0.0f64, 0.0f64);
    let mut travelled = 0.0;
    let mut t_soil = 0.0f64; // lagged soil torque
    let mut comp = [0.0f64; 2]; // compliance state (value, rate)
    let mut spring = 0.0f64; // rigid-contact drivetrain torque
    let mut sliding = false;
    let mut z_dyn = 0.0f64;
    let mut z_extra = 0.0f64;
    let mut dp_dyn = 0.0f64;
    let mut sinkage_others = [0.0f64; 4];
    let mut torque_acc = 0.0;
    // Reserve for the nominal duration (the bound above is 3x that).
    let mut samples = Vec::with_capacity(max_steps / 3 / STEPS_PER_SAMPLE + 1);
    let mut grouser_pos = 0.0f64;
    let mut prev_axle_rf: Option<f64> = None;
    let mut axle_slope = 0.0f64;
    let progress_every = 4000;

    let mut k = 0usize;
    loop {
        let t_s = k as f64 * dt;
        let cmd = schedule.command_at(t_s);
        // Motor speed control.
        let targets = [
            cmd.other_rim_speed_m_per_s,
            cmd.rf_rim_speed_m_per_s,
            cmd.other_rim_speed_m_per_s,
            cmd.other_rim_speed_m_per_s,
        ];
        for w in 0..4 {
            let target = targets[w] / r;
            omega[w] += (target - omega[w]) * (dt / MOTOR_TAU_S).min(1.0);
            if target == 0.0 && omega[w].abs() < 1e-4 {
                omega[w] = 0.0;
            }
        }
        let grounds = wheel_ground_points(&geom, x_m, y_m, yaw);
        let classes = grounds.map(|[gx, gy]| world.class_at(gx, gy));
        // Body speed from the three non-instrumented wheels and their slip.
        let mut v_sum = 0.0;
        for (n, w) in [FL, RL, RR].into_iter().enumerate() {
            let nom = nominal.get(&classes[w].code());
            let base = nom.map_or(0.05, |c| c.drive_slip);
            let s = (base + scenario.drive.slip_jitter * jitter[n].step(&mut rng, dt, 0.7))
                .clamp(-0.1, 0.6);
            v_sum += omega[w] * r * (1.0 - s);
            sinkage_others[w] = nom.map_or(0.0, |c| c.table.at(static_loads[w], s).sinkage_m);
        }
        let v = (v_sum / 3.0).max(0.0);
        let ds = v * dt;
        x_m += ds * yaw.cos();
        y_m += ds * yaw.sin();
        yaw += scenario.drive.yaw_wander_rad_per_sqrt_m * ds.sqrt() * normal(&mut rng);
        travelled += ds;
        for w in 0..4 {
            angle[w] += omega[w] * dt;
        }

        // RF wheel physics.
        let [gx, gy] = grounds[FR];
        let patch = PatchIndex::from_position_m(gx, gy);
        let rf_class = classes[FR];
        let phys = match cache.get(&(patch, rf_class.code())) {
            Some(p) => Arc::clone(p),
            None => {
                let p = Arc::new(build_physics(
                    scenario,
                    world,
                    seed,
                    patch,
                    rf_class,
                    &geom,
                    rf_load0,
                    &vib_params,
                )?);
                cache.insert((patch, rf_class.code()), Arc::clone(&p));
                p
            }
        };
        let spec = scenario.class(rf_class);
        let tspec = spec.map(|c| c.torque.clone()).unwrap_or_default();
        let rim_speed = omega[FR] * r;
        let slip = if rim_speed > 1e-5 {
            (1.0 - v / rim_speed).clamp(-1.0, 1.0)
        } else {
            0.0
        };

        // Pose and loads (sinkage of the RF wheel from the previous step).
        let mut axle = [0.0; 4];
        for w in 0..4 {
            let z = if w == FR {
                z_dyn + z_extra
            } else {
                sinkage_others[w]
            };
            axle[w] = wheel_contact(world, grounds[w][0], grounds[w][1], yaw, r, z).axle_height_m;
        }
        // Slope of the RF axle's path, smoothed over a centimetre of travel:
        // lifting the load over a step costs torque W r dh/dx.
        if ds > 1e-7 {
            if let Some(prev) = prev_axle_rf {
                let slope: f64 = (axle[FR] - prev) / ds;
                axle_slope +=
                    (slope.clamp(-3.0, 3.0) - axle_slope) * (ds / CLIMB_SMOOTHING_M).min(1.0);
            }
            prev_axle_rf = Some(axle[FR]);
        }
        let (pose, pair_pitch) = body_pose(&geom, x_m, y_m, yaw, axle);
        let loads = geom.wheel_loads_n(pose.pitch_rad, pose.roll_rad);
        let load = loads[FR];
        let steady = phys.table.at(load, slip);
        let braked = cmd.rf_rim_speed_m_per_s == 0.0;

        // Soil inhomogeneity is met by rolling onto new ground: a spinning
        // wheel in place sees only a fraction of it (rolling contact vs. pure
        // spin, 2.2.4).
        let rolling = (v / ROLLING_FLUCTUATION_SPEED_M_PER_S).min(1.0);
        let fl = fluct.step(&mut rng, dt, tspec.fluctuation_time_s)
            * (tspec.spin_fluctuation_share + (1.0 - tspec.spin_fluctuation_share) * rolling);
        grouser_pos += rim_speed * dt / (std::f64::consts::TAU * r) * f64::from(geom.grouser_count);
        let grouser_phase = grouser_pos.fract();
        let torque_true;
        if braked {
            t_soil += (0.0 - t_soil) * (dt / BRAKE_TAU_S).min(1.0);
            spring += (0.0 - spring) * (dt / BRAKE_TAU_S).min(1.0);
            comp = [t_soil, 0.0];
            sliding = false;
            dp_dyn += (0.0 - dp_dyn) * (dt / BRAKE_TAU_S).min(1.0);
            torque_true = if phys.soil.rigid { spring } else { t_soil };
        } else if phys.soil.rigid {
            z_dyn += (0.0 - z_dyn) * (dt / 0.05).min(1.0);
            z_extra = 0.0;
            let s = &spec.map(|c| c.soil.clone());
            let (ratio, limit_coeff) = s.as_ref().map_or((1.25, 0.9), |s| {
                (
                    s.static_friction_ratio,
                    s.friction_kinetic + s.grouser_interlock,
                )
            });
            let t_kin = limit_coeff * load * r_roll_rock;
            let t_static = ratio * t_kin;
            if steady.torque_nm < 0.95 * t_kin {
                // Creep regime: the contact does not break loose.
                spring += (steady.torque_nm - spring) * (dt / 0.05).min(1.0);
                sliding = false;
            } else if sliding {
                let low = 2.0 * t_kin - t_static;
                spring += (low - spring) * (dt / SLIDE_TAU_S).min(1.0);
                if spring <= low + 0.03 * t_kin {
                    sliding = false;
                }
            } else {
                // Stuck: the rim rolls at v / r_roll while the motor turns at omega.
                spring += stiffness * (omega[FR] - v / r_roll_rock).max(0.0) * dt;
                if spring >= t_static {
                    sliding = true;
                }
            }
            t_soil = spring;
            comp = [spring, 0.0];
            dp_dyn += (steady.drawbar_pull_n - dp_dyn) * (dt / 0.1).min(1.0);
            // Grousers catch on asperities: sharp, decaying ripple.
            let catch = 4.0 * (1.0 - grouser_phase).powi(3) - 1.0;
            torque_true = spring * (1.0 + tspec.grouser_ripple * catch + tspec.fluctuation * fl);
        } else {
            // Deformable: shear builds up, sinkage develops, spinning digs in.
            if slip > 0.9 {
                z_extra += tspec.spin_dig_rate * rim_speed * dt;
            } else {
                z_extra *= (-ds / DIG_RECOVERY_M).exp();
            }
            z_dyn += (steady.sinkage_m - z_dyn) * (dt / SINKAGE_TAU_S).min(1.0);
            let target = steady.torque_nm + DIG_TORQUE_PER_N_M * load * z_extra;
            t_soil += (target - t_soil) * (dt / tspec.buildup_s).min(1.0);
            let out = if tspec.compliance_s > 0.0 {
                let wn = 1.0 / tspec.compliance_s;
                let acc = wn * wn * (t_soil - comp[0]) - 2.0 * COMPLIANCE_DAMPING * wn * comp[1];
                comp[1] += acc * dt;
                comp[0] += comp[1] * dt;
                comp[0]
            } else {
                comp = [t_soil, 0.0];
                t_soil
            };
            spring = out;
            sliding = false;
            dp_dyn += (steady.drawbar_pull_n - DIG_TORQUE_PER_N_M * load * z_extra / r - dp_dyn)
                * (dt / tspec.buildup_s).min(1.0);
            let ripple = (std::f64::consts::TAU * grouser_phase).cos();
            torque_true = out * (1.0 + tspec.grouser_ripple * ripple + tspec.fluctuation * fl);
        }
        // Climbing onto a step needs torque to lift the wheel (contact ahead of the axle).
        let climb = if rim_speed > 1e-5 && ds > 1e-7 {
            load * r * axle_slope
        } else {
            0.0
        };
        let torque_total = torque_true + climb;
        torque_acc += torque_total;

        on_step(StepRecord {
            rf_omega_rad_per_s: omega[FR] as f32,
            other_omega_rad_per_s: ((omega[FL] + omega[RL] + omega[RR]) / 3.0) as f32,
            rf_torque_nm: torque_total as f32,
            ground_speed_m_per_s: v as f32,
            slip_speed_m_per_s: (rim_speed - v).max(0.0) as f32,
            grouser_count: grouser_pos,
            sliding,
            excitation: phys.excitation,
        })?;

        if k.is_multiple_of(STEPS_PER_SAMPLE) {
            let n = k / STEPS_PER_SAMPLE;
            let occlusion = spec.map_or(1.0, |c: &ClassSpec| c.sinkage_occlusion);
            samples.push(TruthSample {
                t: Timestamp::from_secs_f64(n as f64 / terra_log::PROPRIO_RATE_HZ),
                pose,
                wheel_angle_rad: angle,
                slip,
                load_n: load,
                sinkage_m: if phys.soil.rigid {
                    0.0
                } else {
                    z_dyn + z_extra
                },
                drawbar_pull_n: dp_dyn,
                torque_nm: torque_total,
                torque_mean_nm: if n == 0 {
                    torque_total
                } else {
                    torque_acc / STEPS_PER_SAMPLE as f64
                },
                class: rf_class,
                right_pair_rel_pitch_rad: pair_pitch[1] - pose.pitch_rad,
                occlusion,
            });
            torque_acc = 0.0;
        }
        if k.is_multiple_of(progress_every) {
            progress((travelled / distance).min(1.0));
        }
        k += 1;
        let at_sample_boundary = k.is_multiple_of(STEPS_PER_SAMPLE);
        if (travelled >= distance && at_sample_boundary) || k >= max_steps {
            break;
        }
    }
    let end = samples.last().map_or(Timestamp::ZERO, |s| s.t);
    // Trim physics steps past the last sample so every stream ends together.
    let n_steps = (samples.len() - 1) * STEPS_PER_SAMPLE + 1;
    progress(1.0);
    Ok(TraverseRecord {
        samples,
        n_steps,
        end,
        schedule,
    })
}

#[allow(clippy::too_many_arguments)]
fn build_physics(
    scenario: &Scenario,
    world: &World,
    seed: u64,
    patch: PatchIndex,
    class: TerrainClass,
    geom: &RoverGeometry,
    load_n: f64,
    vib_params: &[(TerrainClass, ExcitationParams)],
) -> Result<PatchPhysics> {
    // Invariant: world classes come from the scenario's [[class]] list.
    let spec = scenario.class(class).or_else(|| scenario.classes.first());
    let Some(spec) = spec else {
        return Err(crate::SimError::WheelModel {
            class: class.to_string(),
            message: "class not defined".into(),
        });
    };
    let soil = true_soil(spec, world.scatter_at(patch), geom.wheel_width_m);
    let table = SteadyTable::new(&soil, &geom.wheel(), load_n)?;
    let base = vib_params
        .iter()
        .find(|(c, _)| *c == class)
        .map_or_else(ExcitationParams::default, |(_, p)| *p);
    let excitation = crate::vibration::scatter_excitation(
        base,
        scenario.sensors.vibration.excitation_scatter,
        seed,
        patch,
        class,
    );
    Ok(PatchPhysics {
        soil,
        table,
        excitation,
    })
}
