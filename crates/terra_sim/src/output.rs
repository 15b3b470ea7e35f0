//! Assembling a simulation into a `SensorLog` and a `GroundTruth`.

use std::path::Path;

use ndarray::Array2;
use rayon::prelude::*;
use terra_core::{TerrainClass, Timestamp};
use terra_log::{
    Manifest, Platform, PoseSample, SensorInfo, SensorLog, StreamKind, TimeSpan, VibrationStream,
};
use terra_truth::{ClassRaster, GroundTruth, HeightField, PatchTruth, WheelStateSample};

use crate::error::{Result, SimError};
use crate::rover::{FR, RoverGeometry};
use crate::scenario::Scenario;
use crate::soil::{true_dpw, true_soil};
use crate::world::World;

/// A finished simulation: the sensor log, its truth and a summary.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// What the rover (or testbed) measured.
    pub log: SensorLog,
    /// What only the simulator knows (read by `terra_eval` only).
    pub truth: GroundTruth,
    /// A short human summary.
    pub summary: Summary,
    /// Camera frames to render when the log is written (`None` when the
    /// scenario's `[cameras]` are off or for the testbed).
    pub cameras: Option<std::sync::Arc<CameraFrames>>,
}

/// The camera frames of a traverse: what is needed to render them. Images
/// are large, so they are rendered frame by frame while the log is written
/// ([`Simulation::write`]) rather than held in memory.
#[derive(Debug, Clone)]
pub struct CameraFrames {
    /// Camera models, lighting and response of this data set.
    pub rig: crate::camera::CameraRig,
    /// The world the cameras see (private: the ray-casting acceleration
    /// below is built from it).
    world: World,
    /// Stereo frames: time and the rover's true pose.
    pub stereo: Vec<(Timestamp, terra_core::frames::Pose)>,
    /// Belly frames: time, true pose and right-front wheel angle (rad).
    pub belly: Vec<(Timestamp, terra_core::frames::Pose, f64)>,
    /// The world's ray-casting acceleration, built at the first render and
    /// shared by every frame after it (a pass over every height cell,
    /// which per frame would grow the cost of a frame with the world).
    accel: std::sync::OnceLock<crate::camera::TerrainAccel>,
}

impl CameraFrames {
    /// Render stereo frame `k` (sensor and truth part).
    ///
    /// # Panics
    /// If `k >= self.stereo.len()`.
    pub fn render_stereo(&self, k: usize) -> crate::camera::StereoRender {
        self.rig
            .render_stereo(&self.world, self.accel(), k, &self.stereo[k].1)
    }

    /// The world the cameras see.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world's ray-casting acceleration (built on first use).
    fn accel(&self) -> &crate::camera::TerrainAccel {
        self.accel
            .get_or_init(|| crate::camera::TerrainAccel::new(&self.world))
    }

    /// Render belly frame `k`.
    ///
    /// # Panics
    /// If `k >= self.belly.len()`.
    pub fn render_belly(&self, k: usize) -> ndarray::Array3<u8> {
        let (_, pose, angle) = &self.belly[k];
        self.rig
            .render_belly(&self.world, self.accel(), k, pose, *angle)
    }

    /// Render and write every frame into the log folder `dir` (whose
    /// manifest lists the cameras); `progress(done, total)` after each frame.
    ///
    /// # Errors
    /// [`SimError::Log`] with the writer's message.
    pub fn write(
        &self,
        dir: &Path,
        manifest: &Manifest,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<()> {
        let every = self.rig.spec.true_class_every.max(1);
        let total = self.stereo.len() + self.belly.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let tick = || {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, total);
        };
        let log_err = |e: terra_log::LogError| SimError::Log(e.to_string());
        (0..self.stereo.len()).into_par_iter().try_for_each(|k| {
            let r = self.render_stereo(k);
            terra_log::write_stereo_frame(dir, manifest, k, &r.frame).map_err(log_err)?;
            if let Some(right) = &r.right_rgb {
                terra_log::write_stereo_right(dir, manifest, k, right).map_err(log_err)?;
            }
            if k % every == 0 {
                terra_truth::write_true_class_image(dir, k, &r.true_class).map_err(log_err)?;
            }
            tick();
            Ok::<(), SimError>(())
        })?;
        (0..self.belly.len()).into_par_iter().try_for_each(|k| {
            let img = self.render_belly(k);
            terra_log::write_belly_frame(dir, manifest, k, &img).map_err(log_err)?;
            tick();
            Ok::<(), SimError>(())
        })
    }
}

/// What a simulation produced, for the CLI's report.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// True distance driven by the body, m (0 for the testbed).
    pub distance_m: f64,
    /// Fraction of time the right-front wheel spent on each class (truth), sorted by class.
    pub class_time_fractions: Vec<(TerrainClass, f64)>,
    /// Fraction of the nominal right-front track per class, as generated.
    pub track_fractions: Vec<(TerrainClass, f64)>,
    /// Fraction of torque samples clipped at the sensor range.
    pub torque_clipped_fraction: f64,
    /// Final odometry position error, m (0 for the testbed).
    pub odometry_error_m: f64,
    /// Testbed runs (0 for a traverse).
    pub testbed_runs: usize,
}

impl Simulation {
    /// Write the log (sensor part and `truth/`) into `dir` (created if needed).
    ///
    /// # Errors
    /// [`SimError::Log`] with the log writer's message (naming the file).
    pub fn write(&self, dir: &Path) -> Result<()> {
        self.write_with_progress(dir, &|_, _| {})
    }

    /// [`Simulation::write`], calling `progress(frames_done, frames_total)`
    /// while camera frames are rendered.
    ///
    /// # Errors
    /// As [`Simulation::write`].
    pub fn write_with_progress(
        &self,
        dir: &Path,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<()> {
        // Camera frames are rendered between the truth and the manifest,
        // which comes last: an interrupted write reads as incomplete.
        let mut frames: Result<()> = Ok(());
        let written = terra_truth::write_log_with(dir, &self.log, Some(&self.truth), || {
            if let Some(c) = &self.cameras {
                frames = c.write(dir, &self.log.manifest, progress);
                if let Err(e) = &frames {
                    return Err(terra_log::LogError::invalid(dir, e.to_string()));
                }
            }
            Ok(())
        });
        frames?;
        written.map_err(|e| SimError::Log(e.to_string()))
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "scenario {} seed {}: {:.1} s simulated",
            self.scenario, self.seed, self.duration_s
        )?;
        if self.testbed_runs > 0 {
            writeln!(f, "  testbed runs: {}", self.testbed_runs)?;
        } else {
            writeln!(
                f,
                "  distance driven: {:.2} m (odometry error at the end {:.3} m)",
                self.distance_m, self.odometry_error_m
            )?;
        }
        let list = |v: &[(TerrainClass, f64)]| {
            v.iter()
                .map(|(c, x)| format!("{c} {:.1} %", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if !self.track_fractions.is_empty() {
            writeln!(
                f,
                "  classes along the right-front track: {}",
                list(&self.track_fractions)
            )?;
        }
        writeln!(
            f,
            "  right-front wheel time on each class: {}",
            list(&self.class_time_fractions)
        )?;
        write!(
            f,
            "  torque samples clipped at the sensor range: {:.2} %",
            100.0 * self.torque_clipped_fraction
        )
    }
}

/// The log's rover geometry for a scenario.
pub(crate) fn rover_geometry(scenario: &Scenario) -> terra_log::RoverGeometry {
    let g = RoverGeometry::from_scenario(scenario);
    terra_log::RoverGeometry {
        name: "TORTOISE".to_owned(),
        wheel_radius_m: g.wheel_radius_m,
        wheel_width_m: g.wheel_width_m,
        grouser_count: g.grouser_count,
        grouser_height_m: g.grouser_height_m,
        wheelbase_m: Some(g.wheelbase_m),
        track_m: Some(g.track_m),
        mass_kg: Some(g.mass_kg),
        static_wheel_load_n: Some(g.static_wheel_loads_n()),
    }
}

/// Difficulty settings recorded in the manifest notes.
pub(crate) fn difficulty_notes(scenario: &Scenario) -> Vec<String> {
    let s = &scenario.sensors;
    vec![
        format!(
            "simulated by terra_sim {} from scenario {:?}",
            env!("CARGO_PKG_VERSION"),
            scenario.name
        ),
        format!(
            "difficulty: vibration.class_overlap={} vibration.excitation_scatter={} vibration.mode_scatter={} torque.noise_nm={} torque.range_nm={} \
             sinkage.camera_noise_m={} sinkage.gap_fraction={} odometry.radius_error={} odometry.heading_noise_rad_per_sqrt_m={} \
             drive.slip_jitter={}",
            s.vibration.class_overlap,
            s.vibration.excitation_scatter,
            s.vibration.mode_scatter,
            s.torque.noise_nm,
            s.torque.range_nm,
            s.sinkage.camera_noise_m,
            s.sinkage.gap_fraction,
            s.odometry.radius_error,
            s.odometry.heading_noise_rad_per_sqrt_m,
            scenario.drive.slip_jitter
        ),
    ]
}

fn fractions(classes: impl Iterator<Item = TerrainClass>) -> Vec<(TerrainClass, f64)> {
    let mut counts: std::collections::BTreeMap<TerrainClass, usize> =
        std::collections::BTreeMap::new();
    let mut n = 0usize;
    for c in classes {
        *counts.entry(c).or_default() += 1;
        n += 1;
    }
    counts
        .into_iter()
        .map(|(c, k)| (c, k as f64 / n.max(1) as f64))
        .collect()
}

pub(crate) fn class_time_fractions(
    classes: impl Iterator<Item = TerrainClass>,
) -> Vec<(TerrainClass, f64)> {
    fractions(classes)
}

/// Where a traverse's microphone signal goes while it is synthesized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VibrationTarget<'a> {
    /// Into memory ([`terra_log::VibrationSamples::Memory`]): 88 kB per
    /// second of traverse at 44.1 kHz.
    Memory,
    /// Into this WAV file, second by second
    /// ([`terra_log::VibrationSamples::Wav`]): memory stays a few seconds'
    /// worth whatever the traverse's length. A log written into the same
    /// folder keeps the file as it is.
    Wav(&'a Path),
}

/// Simulate a rover traverse.
pub(crate) fn traverse_simulation(
    scenario: &Scenario,
    seed: u64,
    target: VibrationTarget<'_>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Simulation> {
    let world = World::generate(scenario, seed);
    let vib = &scenario.sensors.vibration;
    // The microphone is synthesized while the traverse runs, one second at
    // a time, into memory or straight into the WAV file.
    let mut memory: Vec<i16> = Vec::new();
    let mut wav = match target {
        VibrationTarget::Memory => None,
        VibrationTarget::Wav(path) => Some(
            terra_log::VibrationWriter::create(path, vib.sample_rate_hz)
                .map_err(|e| SimError::Log(e.to_string()))?,
        ),
    };
    let mut sink = |x: &[i16]| -> Result<()> {
        match &mut wav {
            Some(w) => w.write(x).map_err(|e| SimError::Log(e.to_string())),
            None => {
                memory.extend_from_slice(x);
                Ok(())
            }
        }
    };
    let mut synth = crate::vibration::VibrationSynth::new(
        scenario,
        seed,
        crate::traverse::step_dt_s(),
        scenario.rover.gear_ratio,
    );
    let record = crate::traverse::run(
        scenario,
        &world,
        seed,
        &|f| progress(0.05 + 0.8 * f),
        &mut |step| synth.push(step, &mut sink),
    )?;
    let n_samples = (record.end.as_secs_f64() * f64::from(vib.sample_rate_hz)).floor() as usize + 1;
    synth.finish(record.n_steps, n_samples, &mut sink)?;
    let vibration = match wav {
        Some(w) => w.finish().map_err(|e| SimError::Log(e.to_string()))?,
        None => terra_log::VibrationSamples::Memory(memory),
    };
    let measured = crate::sensors::measure(scenario, seed, &record.samples, record.end);
    progress(0.9);

    // Manifest and sensor part.
    let span = TimeSpan {
        start: Timestamp::ZERO,
        end: record.end,
    };
    let mut manifest = Manifest::new(
        Platform::Rover,
        scenario.name.clone(),
        seed,
        rover_geometry(scenario),
        span,
    );
    let s = &scenario.sensors;
    let mut info = |kind: StreamKind, rate: Option<f64>, description: String| {
        let mut i = SensorInfo::new(kind, rate);
        i.description = description;
        if kind == StreamKind::Vibration {
            i.full_scale = Some(1.0);
            i.full_scale_unit = Some("V".to_owned());
        }
        manifest.sensors.push(i);
    };
    info(StreamKind::Vibration, Some(f64::from(vib.sample_rate_hz)), "contact microphone (Signal Flex SF-20) on the right-front strut, laptop audio input; uncalibrated volts".into());
    info(
        StreamKind::Torque,
        Some(s.torque.rate_hz),
        format!(
            "right-front wheel torque (Futek T5160), range +-{} N m, noise {} N m",
            s.torque.range_nm, s.torque.noise_nm
        ),
    );
    info(
        StreamKind::WheelEncoders,
        Some(s.odometry.rate_hz),
        format!(
            "magnetic motor encoders, {} counts per motor turn, {}:1",
            s.odometry.counts_per_motor_rev, scenario.rover.gear_ratio
        ),
    );
    info(
        StreamKind::Behavior,
        None,
        format!("{} (thesis 2.2.2.1)", record.schedule.behavior()),
    );
    info(
        StreamKind::SinkageAbs,
        Some(s.sinkage.camera_rate_hz),
        format!(
            "belly camera, hand-labelled rim, noise {} m, gaps {} of frames",
            s.sinkage.camera_noise_m, s.sinkage.gap_fraction
        ),
    );
    info(StreamKind::SinkageRel, Some(s.sinkage.relative_rate_hz), "right shoulder potentiometer + tilt: wheelbase x sin(right strut pair pitch), RF relative to RR".into());
    info(
        StreamKind::Tilt,
        Some(s.tilt.rate_hz),
        "two-axis tilt sensor (Crossbow CXTA02)".into(),
    );
    info(
        StreamKind::Odometry,
        Some(s.odometry.rate_hz),
        "dead reckoning from the four wheel encoders and tilt; drifts with slip".into(),
    );
    manifest.notes = difficulty_notes(scenario);
    let mut log = SensorLog::new(manifest);
    log.vibration = Some(VibrationStream {
        sample_rate_hz: vib.sample_rate_hz,
        start: Timestamp::ZERO,
        full_scale: 1.0,
        full_scale_unit: "V".to_owned(),
        samples: vibration,
    });
    log.behavior = Some(record.schedule.intervals(record.end));
    log.torque = Some(measured.torque);
    log.wheel_encoders = Some(measured.encoders);
    log.sinkage_abs = Some(measured.sinkage_abs);
    log.sinkage_rel = Some(measured.sinkage_rel);
    log.tilt = Some(measured.tilt);
    let odometry = measured.odometry;

    // Truth part.
    let g = &world.geometry;
    let height = Array2::from_shape_vec((g.rows, g.cols), world.height_m.clone())
        .map_err(|e| SimError::Log(e.to_string()))?;
    let codes = Array2::from_shape_vec((g.rows, g.cols), world.class_codes.clone())
        .map_err(|e| SimError::Log(e.to_string()))?;
    let geom = RoverGeometry::from_scenario(scenario);
    let wheel = geom.wheel();
    let rf_load = geom.static_wheel_loads_n()[FR];
    let patch_list: Vec<_> = world.patches().collect();
    let patches: Vec<Result<PatchTruth>> = patch_list
        .par_iter()
        .map(|&patch| {
            let class = world.dominant_class(patch);
            let spec = class
                .and_then(|c| scenario.class(c))
                .or_else(|| scenario.classes.first());
            let Some(spec) = spec else {
                return Err(SimError::WheelModel {
                    class: "?".into(),
                    message: "no classes".into(),
                });
            };
            let soil = true_soil(spec, world.scatter_at(patch), geom.wheel_width_m);
            let dpw = true_dpw(&soil, &wheel, rf_load)?;
            Ok(PatchTruth {
                patch,
                class,
                soil: soil.params,
                dpw_at_slip: dpw,
            })
        })
        .collect();
    let mut patches = patches.into_iter().collect::<Result<Vec<_>>>()?;
    patches.sort_by_key(|p| p.patch);
    let poses: Vec<PoseSample> = record
        .samples
        .iter()
        .map(|x| PoseSample {
            t: x.t,
            pose: x.pose,
        })
        .collect();
    let wheel_state: Vec<WheelStateSample> = record
        .samples
        .iter()
        .map(|x| WheelStateSample {
            t: x.t,
            slip: x.slip,
            load_n: x.load_n,
            sinkage_m: x.sinkage_m,
            drawbar_pull_n: x.drawbar_pull_n,
            torque_nm: x.torque_nm,
            class: Some(x.class),
        })
        .collect();
    let last_true = poses.last().map_or([0.0; 3], |p| p.pose.position_m);
    let last_odo = odometry.last().map_or([0.0; 3], |p| p.pose.position_m);
    let odometry_error_m =
        ((last_true[0] - last_odo[0]).powi(2) + (last_true[1] - last_odo[1]).powi(2)).sqrt();
    log.odometry = Some(odometry);
    // The world moves into the camera frames (no second copy of a long
    // traverse's height field); what the truth needs of it is kept here.
    let geometry = world.geometry;
    let track_fractions = world.track_fractions.clone();
    let cameras = if scenario.cameras.enabled {
        let rig = crate::camera::CameraRig::new(scenario, seed)?;
        log.manifest.cameras = rig.camera_infos();
        let samples = &record.samples;
        // Latest true sample at or before t (samples are in time order).
        let at = |t: Timestamp| {
            let i = samples.partition_point(|s| s.t <= t).saturating_sub(1);
            samples.get(i)
        };
        let stereo: Vec<_> =
            crate::camera::frame_times(scenario.cameras.stereo_rate_hz, record.end)
                .into_iter()
                .filter_map(|t| at(t).map(|s| (t, s.pose)))
                .collect();
        let belly: Vec<_> = crate::camera::frame_times(scenario.cameras.belly_rate_hz, record.end)
            .into_iter()
            .filter_map(|t| at(t).map(|s| (t, s.pose, s.wheel_angle_rad[FR])))
            .collect();
        if scenario.cameras.stereo_rate_hz > 0.0 {
            log.stereo_frames = Some(stereo.iter().map(|f| f.0).collect());
        }
        if scenario.cameras.belly_rate_hz > 0.0 {
            log.belly_frames = Some(belly.iter().map(|f| f.0).collect());
        }
        Some(std::sync::Arc::new(CameraFrames {
            rig,
            world,
            stereo,
            belly,
            accel: std::sync::OnceLock::new(),
        }))
    } else {
        None
    };
    let summary = Summary {
        scenario: scenario.name.clone(),
        seed,
        duration_s: record.end.as_secs_f64(),
        distance_m: poses
            .last()
            .map_or(0.0, |p| p.pose.position_m[0].hypot(p.pose.position_m[1])),
        class_time_fractions: class_time_fractions(record.samples.iter().map(|x| x.class)),
        track_fractions: track_fractions.clone(),
        torque_clipped_fraction: measured.torque_clipped_fraction,
        odometry_error_m,
        testbed_runs: 0,
    };
    let truth = GroundTruth {
        poses: Some(poses),
        height_field: Some(HeightField { geometry, height_m: height }),
        class_raster: Some(ClassRaster { geometry, codes }),
        patches: Some(patches),
        wheel_state: Some(wheel_state),
        runs: None,
        notes: vec![
            format!("right-front track class fractions (nominal straight path): {track_fractions:?}"),
            "wheel_state torque_nm is the instantaneous true torque incl. step-climbing torque".to_owned(),
            "patch soil extra keys: slip_sinkage, grouser_shear_efficiency, c1, c2 (soil); rigid_contact, friction_kinetic, grouser_interlock, static_friction_ratio, slip_saturation, rolling_resistance (rock)".to_owned(),
        ],
    };
    progress(1.0);
    Ok(Simulation {
        log,
        truth,
        summary,
        cameras,
    })
}
