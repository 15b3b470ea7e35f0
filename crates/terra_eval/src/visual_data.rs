//! The six simulated beach data sets of Chapter 3 (thesis 3.1.3, 3.2.3).
//!
//! Each data set is a straight-line traverse of at least 10 m over two or
//! three of sand, beach grass and rock, under its own lighting, from
//! overcast diffuse light to low direct sun ([`thesis_data_sets`]); each is
//! a variant of `Scenario::builtin("beach")` built in code
//! ([`scenario_for`]), and every parameter that differs is written into the
//! experiments' JSON ([`DataSetSpec`]).
//!
//! Rendering a 640x480 stereo frame costs about 0.3 s, so the traverse is
//! simulated with the cameras on but only the frames the experiments use are
//! rendered ([`simulate_data_set`], in parallel): the hand-labelled frames
//! (every [`DataSetConfig::label_every`]th, 3.1.3.3) and the first
//! [`DataSetConfig::world_frames`] frames with range, one every
//! [`DataSetConfig::world_frame_spacing`] (3.2.3.3: range was computed for
//! every fifth image pair).
//!
//! Two paths, kept apart:
//! * [`terra_system::frames::frame_patches`] — what the rover measured: left RGB + range → color,
//!   texture and geometry features per 20 cm patch
//!   ([`terra_core::appearance::PatchAppearance`]), the patch found with the
//!   pose **estimate** from the log's odometry, never the true pose.
//! * [`terra_truth::label::patch_majorities`] — what only the simulator knows: the true class image of a
//!   labelled frame → per-patch majority class; patches whose majority
//!   covers less than [`DataSetConfig::pure_patch_fraction`] of their pixels
//!   are *mixed*, excluded from scoring and counted.

use ndarray::{Array2, Array3};
use rayon::prelude::*;
use serde::Serialize;
use terra_core::TerrainClass;
use terra_core::Timestamp;
use terra_core::appearance::PatchAppearance;
use terra_sim::scenario::{BehaviorKind, FeatureShape, FeatureSpec};
use terra_sim::{LightingSpec, RangeSource, Scenario};

use crate::error::{EvalError, Result};
use terra_report::progress::bar;
use terra_run::RunError;
use terra_system::frames::{SensorFrame, frame_patches};
use terra_truth::label::{PatchMajority, patch_majorities};

/// The visual classes of the beach, in the order of every per-class list.
pub const CLASSES: [TerrainClass; 3] = [
    TerrainClass::Sand,
    TerrainClass::BeachGrass,
    TerrainClass::Rock,
];

/// Index of `class` in [`CLASSES`].
pub fn class_index(class: TerrainClass) -> Option<usize> {
    CLASSES.iter().position(|&c| c == class)
}

/// One data set: which terrains, which lighting, which seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSetSpec {
    /// Short name, e.g. `overcast-grass`.
    pub name: String,
    /// Simulation seed (terrain layout, camera scatter, sensor noise).
    pub seed: u64,
    /// Lighting in words (overcast, partly sunny, low sun).
    pub lighting_label: String,
    /// Fraction of the right-front track on beach grass mats (0 = no grass
    /// anywhere).
    pub grass_path_fraction: f64,
    /// Fraction of the right-front track on rock outcrops (0 = no rock).
    pub rock_path_fraction: f64,
    /// Off-track grass mats per m² (appearance only).
    pub grass_off_track_per_m2: f64,
    /// Off-track rock outcrops per m².
    pub rock_off_track_per_m2: f64,
    /// The `[cameras.lighting]` table of the scenario.
    pub lighting: LightingSpec,
}

impl DataSetSpec {
    /// The classes laid out in this data set.
    pub fn terrains(&self) -> Vec<TerrainClass> {
        let mut v = vec![TerrainClass::Sand];
        if self.grass_path_fraction > 0.0 || self.grass_off_track_per_m2 > 0.0 {
            v.push(TerrainClass::BeachGrass);
        }
        if self.rock_path_fraction > 0.0 || self.rock_off_track_per_m2 > 0.0 {
            v.push(TerrainClass::Rock);
        }
        v
    }
}

fn lighting(elevation_deg: f64, azimuth_deg: f64, direct_fraction: f64) -> LightingSpec {
    LightingSpec {
        sun_elevation_deg: elevation_deg,
        sun_azimuth_deg: azimuth_deg,
        direct_fraction,
        ..LightingSpec::default()
    }
}

/// The six data sets (3.1.3.2: "a combination of two or three terrains",
/// lighting "from diffuse lighting from an overcast sky to harsh point
/// lighting from low, direct sunlight"), seeds `first_seed..first_seed + 6`.
///
/// Four have all three terrains; one is sand + grass, one sand + rock, so
/// each novelty experiment (rock or grass removed) has five data sets that
/// contain its novel class.
pub fn thesis_data_sets(first_seed: u64) -> Vec<DataSetSpec> {
    let spec =
        |k: u64, name: &str, label: &str, grass: f64, rock: f64, l: LightingSpec| DataSetSpec {
            name: name.to_string(),
            seed: first_seed + k,
            lighting_label: label.to_string(),
            grass_path_fraction: grass,
            rock_path_fraction: rock,
            grass_off_track_per_m2: if grass > 0.0 { 0.3 } else { 0.0 },
            rock_off_track_per_m2: if rock > 0.0 { 0.2 } else { 0.0 },
            lighting: l,
        };
    vec![
        spec(
            0,
            "overcast-grass",
            "overcast (diffuse)",
            0.22,
            0.0,
            lighting(45.0, 150.0, 0.08),
        ),
        spec(
            1,
            "overcast-mixed",
            "overcast (diffuse)",
            0.16,
            0.10,
            lighting(50.0, 120.0, 0.15),
        ),
        spec(
            2,
            "sunny-rock",
            "partly sunny, sun 35° behind-right",
            0.0,
            0.14,
            lighting(35.0, 150.0, 0.6),
        ),
        spec(
            3,
            "sunny-mixed",
            "partly sunny, sun 45° ahead-right",
            0.15,
            0.10,
            lighting(45.0, 60.0, 0.55),
        ),
        spec(
            4,
            "low-sun-behind",
            "low direct sun, 12° behind",
            0.18,
            0.10,
            lighting(12.0, 180.0, 0.85),
        ),
        spec(
            5,
            "low-sun-side",
            "low direct sun, 15° from the right",
            0.20,
            0.12,
            lighting(15.0, 90.0, 0.85),
        ),
    ]
}

/// How the data sets are made and sampled.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSetConfig {
    /// Traverse length, m (thesis: at least 10).
    pub distance_m: f64,
    /// Stereo image width, px (thesis: 640).
    pub image_width_px: u32,
    /// Stereo image height, px (thesis: 480).
    pub image_height_px: u32,
    /// Every this many stereo frames has a true class image (thesis: 20).
    pub label_every: usize,
    /// World frames: the first this many frames with range (thesis: 10).
    pub world_frames: usize,
    /// Frames with range are every this many frames (thesis: 5, 3.2.3.3).
    pub world_frame_spacing: usize,
    /// A patch is pure when its majority class covers at least this
    /// fraction of its pixels; others are mixed and not scored.
    pub pure_patch_fraction: f64,
    /// `cameras.appearance.color_overlap` of every data set: with the
    /// built-in 0, per-pixel colour alone classified 99.9 % of patches
    /// (thesis, colour only: 96.6 %, Table 5-1), so the simulated beach
    /// was too easy; 0.5 adds tan damp sand, gray weathered rock and sand
    /// between grass blades.
    pub color_overlap: f64,
    /// `cameras.range` of every data set: the rendered pair matched by
    /// `terra_vision::stereo` (the default, as the built-in beach does) or
    /// the range error model (`terralearn experiment ... --stereo-range
    /// model`).
    pub stereo_range: RangeSource,
}

impl Default for DataSetConfig {
    fn default() -> Self {
        DataSetConfig {
            distance_m: 10.0,
            image_width_px: 640,
            image_height_px: 480,
            label_every: 20,
            world_frames: 10,
            world_frame_spacing: 5,
            pure_patch_fraction: 0.75,
            color_overlap: 1.0,
            stereo_range: RangeSource::Matched,
        }
    }
}

impl DataSetConfig {
    /// Seconds-long data sets for tests: 1.2 m, 320x240 frames, a label
    /// every 5 frames, 4 world frames, range from the error model (matched
    /// 320x240 frames leave about a third of the tiny data sets' patches
    /// without geometry, too few to score a detector on).
    pub fn tiny() -> Self {
        DataSetConfig {
            distance_m: 1.2,
            image_width_px: 320,
            image_height_px: 240,
            label_every: 5,
            world_frames: 4,
            world_frame_spacing: 2,
            stereo_range: RangeSource::Model,
            ..Self::default()
        }
    }

    fn check(&self) -> Result<()> {
        let bad = |what: &str| Err(EvalError::Config(what.to_string()));
        if !(self.distance_m.is_finite() && self.distance_m > 0.0) {
            return bad("distance_m must be a positive number of metres");
        }
        if self.label_every == 0 || self.world_frame_spacing == 0 || self.world_frames == 0 {
            return bad("label_every, world_frames and world_frame_spacing must be positive");
        }
        if !(0.5..=1.0).contains(&self.pure_patch_fraction) {
            return bad("pure_patch_fraction must be in [0.5, 1]");
        }
        Ok(())
    }
}

/// The beach scenario for one data set: cameras on (belly off: Chapter 3
/// uses the stereo pair only), Normal driving along a straight line,
/// the data set's terrains and lighting.
///
/// # Errors
/// [`EvalError::Config`] if the scenario rejects the values.
pub fn scenario_for(spec: &DataSetSpec, config: &DataSetConfig) -> Result<Scenario> {
    config.check()?;
    let mut s = Scenario::builtin("beach").map_err(|e| EvalError::Config(e.to_string()))?;
    s.name = format!("beach_visual_{}", spec.name);
    s.drive.behavior = BehaviorKind::Normal;
    s.drive.distance_m = config.distance_m;
    // The cameras see up to max_range_m ahead of the last pose.
    s.terrain.length_m = s
        .terrain
        .length_m
        .max(config.distance_m + s.cameras.max_range_m + 3.0);
    let layer = |class: TerrainClass| {
        s.terrain
            .features
            .iter()
            .find(|f| f.class == class)
            .cloned()
    };
    let grass = layer(TerrainClass::BeachGrass).unwrap_or(FeatureSpec {
        class: TerrainClass::BeachGrass,
        shape: FeatureShape::Mats,
        path_fraction: 0.13,
        length_m: [0.35, 0.9],
        width_m: [0.5, 1.4],
        first_at_m: 0.0,
        off_track_per_m2: 0.3,
    });
    let rock = layer(TerrainClass::Rock).unwrap_or(FeatureSpec {
        class: TerrainClass::Rock,
        shape: FeatureShape::Outcrops,
        path_fraction: 0.06,
        length_m: [0.2, 0.45],
        width_m: [0.3, 0.9],
        first_at_m: 0.0,
        off_track_per_m2: 0.2,
    });
    s.terrain.features.clear();
    for (mut f, path, off) in [
        (grass, spec.grass_path_fraction, spec.grass_off_track_per_m2),
        (rock, spec.rock_path_fraction, spec.rock_off_track_per_m2),
    ] {
        if path > 0.0 || off > 0.0 {
            f.path_fraction = path;
            f.off_track_per_m2 = off;
            s.terrain.features.push(f);
        }
    }
    s.cameras.enabled = true;
    s.cameras.belly_rate_hz = 0.0;
    s.cameras.stereo_width_px = config.image_width_px;
    s.cameras.stereo_height_px = config.image_height_px;
    s.cameras.true_class_every = config.label_every;
    s.cameras.lighting = spec.lighting.clone();
    s.cameras.appearance.color_overlap = config.color_overlap;
    s.cameras.range = config.stereo_range;
    // The matcher's disparity range stays below the image width (tiny frames).
    s.cameras.matcher.max_disparity = s.cameras.matcher.max_disparity.min(
        terra_vision::stereo::default_params_for_width(config.image_width_px as usize)
            .max_disparity,
    );
    s.validate(&s.name.clone())
        .map_err(|e| EvalError::Config(e.to_string()))?;
    Ok(s)
}

/// A rendered frame: sensor features, the left image (for pictures) and,
/// for labelled frames, the truth.
#[derive(Debug, Clone)]
pub struct FrameRecord {
    /// The sensor path's result.
    pub sensor: SensorFrame,
    /// Left image `(h, w, 3)`, for the figures.
    pub left_rgb: Array3<u8>,
    /// Labelled frames only: per-patch truth (order of `sensor.patches`).
    pub truth: Option<Vec<PatchMajority>>,
    /// Labelled frames only: the true class image, for the figures.
    pub true_class: Option<Array2<u8>>,
}

impl FrameRecord {
    /// Whether the frame is hand-labelled (has truth).
    pub fn is_labelled(&self) -> bool {
        self.truth.is_some()
    }
}

/// A scored patch: the patch, the index of its true class in [`CLASSES`],
/// and where it came from, `(frame position, patch index)`.
pub type PurePatch<'a> = (&'a PatchAppearance, usize, (usize, usize));

/// The scored patches of a run of frames, each given as its patches and,
/// when hand-labelled, their truth: every patch whose true majority is one
/// of [`CLASSES`] and covers enough of it (not mixed), frame by frame.
/// Unlabelled frames add nothing but keep their position.
pub fn pure_patches<'a, I>(frames: I) -> Vec<PurePatch<'a>>
where
    I: IntoIterator<Item = (&'a [PatchAppearance], Option<&'a [PatchMajority]>)>,
{
    let mut v = Vec::new();
    for (fi, (patches, truth)) in frames.into_iter().enumerate() {
        let Some(truth) = truth else { continue };
        for (pi, (p, t)) in patches.iter().zip(truth).enumerate() {
            if let Some(c) = t.scored_class().and_then(class_index) {
                v.push((p, c, (fi, pi)));
            }
        }
    }
    v
}

/// The first `train_frames` hand-labelled frames train and the rest test,
/// with at least one frame kept to test; when fewer than `train_frames`
/// train, `warning(trained)` is added to `warnings`.
pub fn split_train_test<'s, T>(
    labelled: &'s [T],
    train_frames: usize,
    warning: impl FnOnce(usize) -> String,
    warnings: &mut Vec<String>,
) -> (&'s [T], &'s [T]) {
    let n_train = train_frames.min(labelled.len().saturating_sub(1));
    if n_train < train_frames {
        warnings.push(warning(n_train));
    }
    labelled.split_at(n_train)
}

/// The names of the classes a visual classifier was trained on (its
/// labels are indices into [`CLASSES`]).
pub fn trained_class_names(model: &terra_learn::visual::VisualClassifier) -> Vec<String> {
    model
        .labels()
        .iter()
        .filter_map(|&l| usize::try_from(l).ok())
        .filter_map(|l| CLASSES.get(l))
        .map(|c| c.name().to_string())
        .collect()
}

/// [`pure_patches`] of simulated frames.
pub fn pure_frame_patches<'a>(frames: &[&'a FrameRecord]) -> Vec<PurePatch<'a>> {
    pure_patches(
        frames
            .iter()
            .map(|f| (f.sensor.patches.as_slice(), f.truth.as_deref())),
    )
}

/// Counts describing one data set (written to JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSetSummary {
    /// Stereo frames in the traverse.
    pub stereo_frames: usize,
    /// Frames rendered (labelled ∪ world).
    pub rendered_frames: usize,
    /// Labelled frame indices.
    pub labelled_frames: Vec<usize>,
    /// World frame indices.
    pub world_frames: Vec<usize>,
    /// Distance the body truly drove, m (truth).
    pub distance_m: f64,
    /// Final odometry position error, m (truth).
    pub odometry_error_m: f64,
    /// Pure patches per class over all labelled frames.
    pub pure_patches_per_class: Vec<usize>,
    /// Mixed patches (majority below the purity threshold) over labelled frames.
    pub mixed_patches: usize,
    /// Patches whose majority is no beach class (sky, the rover's wheel).
    pub non_terrain_patches: usize,
    /// Mean share of image pixels with range over rendered frames.
    pub valid_range_fraction: f64,
}

/// One data set ready for the experiments.
#[derive(Debug, Clone)]
pub struct DataSet {
    /// What it is.
    pub spec: DataSetSpec,
    /// Rendered frames in frame order.
    pub frames: Vec<FrameRecord>,
    /// Counts.
    pub summary: DataSetSummary,
    /// Partial failures (frames dropped, no range, ...).
    pub warnings: Vec<String>,
}

impl DataSet {
    /// Labelled frames in order.
    pub fn labelled(&self) -> impl Iterator<Item = &FrameRecord> {
        self.frames.iter().filter(|f| f.is_labelled())
    }

    /// World frames (the first frames with range, labelled or not).
    pub fn world(&self) -> impl Iterator<Item = &FrameRecord> {
        self.frames
            .iter()
            .filter(|f| self.summary.world_frames.contains(&f.sensor.index))
    }
}

/// Simulate data set `spec` and render the frames the experiments use.
///
/// # Errors
/// Scenario or simulation errors; [`EvalError::NoData`] when the traverse
/// has no stereo frame.
pub fn simulate_data_set(
    spec: &DataSetSpec,
    config: &DataSetConfig,
    experiment: &'static str,
    show_progress: bool,
) -> Result<DataSet> {
    let scenario = scenario_for(spec, config)?;
    let sim_error = |message: String| RunError::Simulation {
        scenario: scenario.name.clone(),
        seed: spec.seed,
        message,
    };
    let sim = terra_sim::simulate(&scenario, spec.seed).map_err(|e| sim_error(e.to_string()))?;
    let cameras = sim
        .cameras
        .clone()
        .ok_or_else(|| sim_error("the scenario rendered no cameras".into()))?;
    let times: Vec<Timestamp> = sim.log.stereo_frames.clone().unwrap_or_default();
    let n = times.len().min(cameras.stereo.len());
    if n == 0 {
        return Err(EvalError::NoData {
            experiment,
            reason: format!(
                "data set {} has no stereo frames; drive a longer traverse",
                spec.name
            ),
        });
    }
    let labelled: Vec<usize> = (0..n).step_by(config.label_every).collect();
    let world: Vec<usize> = (0..n)
        .step_by(config.world_frame_spacing)
        .take(config.world_frames)
        .collect();
    let mut needed: Vec<usize> = labelled.iter().chain(&world).copied().collect();
    needed.sort_unstable();
    needed.dedup();
    let camera = sim
        .log
        .manifest
        .cameras
        .iter()
        .find(|c| c.name == terra_log::STEREO_CAMERA)
        .ok_or(RunError::Missing {
            log: scenario.name.clone(),
            what: "the stereo camera in the manifest",
        })?;
    let odometry = sim.log.odometry.as_deref();
    let progress = bar(
        needed.len() as u64,
        &format!("rendering {}", spec.name),
        show_progress,
    );
    let results: Vec<std::result::Result<FrameRecord, String>> = needed
        .par_iter()
        .map(|&k| {
            let render = cameras.render_stereo(k);
            let sensor = frame_patches(k, times[k], &render.frame, camera, odometry)
                .map_err(|e| format!("stereo frame {k}: {e}"))?;
            let is_labelled = k % config.label_every == 0;
            let truth = is_labelled.then(|| {
                patch_majorities(
                    &render.true_class,
                    &sensor.pixel_indices,
                    &CLASSES,
                    config.pure_patch_fraction,
                )
            });
            progress.inc(1);
            Ok(FrameRecord {
                sensor,
                left_rgb: render.frame.left_rgb,
                truth,
                true_class: is_labelled.then_some(render.true_class),
            })
        })
        .collect();
    progress.finish_and_clear();
    let mut frames = Vec::with_capacity(results.len());
    let mut warnings = Vec::new();
    for r in results {
        match r {
            Ok(f) => {
                if f.sensor.patches.is_empty() {
                    warnings.push(format!(
                        "{}: stereo frame {} has no valid range (no patches)",
                        spec.name, f.sensor.index
                    ));
                }
                if f.sensor.pose_source != "odometry" {
                    warnings.push(format!(
                        "{}: frame {}: pose from {}",
                        spec.name, f.sensor.index, f.sensor.pose_source
                    ));
                }
                frames.push(f);
            }
            Err(e) => warnings.push(format!("{}: frame dropped: {e}", spec.name)),
        }
    }
    let mut pure = vec![0usize; CLASSES.len()];
    let (mut mixed, mut non_terrain) = (0, 0);
    for t in frames.iter().filter_map(|f| f.truth.as_ref()).flatten() {
        match (t.majority.and_then(class_index), t.is_pure) {
            (Some(c), true) => pure[c] += 1,
            (Some(_), false) => mixed += 1,
            (None, _) => non_terrain += 1,
        }
    }
    let pixels = f64::from(config.image_width_px) * f64::from(config.image_height_px);
    let valid_range_fraction = if frames.is_empty() {
        0.0
    } else {
        frames
            .iter()
            .map(|f| f.sensor.valid_range_pixels as f64 / pixels.max(1.0))
            .sum::<f64>()
            / frames.len() as f64
    };
    let summary = DataSetSummary {
        stereo_frames: n,
        rendered_frames: frames.len(),
        labelled_frames: labelled,
        world_frames: world,
        distance_m: sim.summary.distance_m,
        odometry_error_m: sim.summary.odometry_error_m,
        pure_patches_per_class: pure,
        mixed_patches: mixed,
        non_terrain_patches: non_terrain,
        valid_range_fraction,
    };
    Ok(DataSet {
        spec: spec.clone(),
        frames,
        summary,
        warnings,
    })
}

/// Tint `rgb` by the true class per pixel (sky and the rover unchanged but dimmed).
pub fn tint_true_classes(rgb: &Array3<u8>, true_class: &Array2<u8>) -> Array3<u8> {
    terra_report::tint::tint_by(rgb, |r, c| {
        let code = true_class.get((r, c)).copied().unwrap_or(u8::MAX);
        TerrainClass::from_code(code)
            .and_then(class_index)
            .map(terra_report::tint::class_rgb)
    })
}

/// The class legend of the pictures: beach classes, then the magenta
/// "unknown" tint (novel / unclassified / no geometry).
pub fn class_legend(unknown: &str) -> Vec<(String, [u8; 3])> {
    terra_report::tint::class_legend(&CLASSES.map(TerrainClass::name), unknown)
}
