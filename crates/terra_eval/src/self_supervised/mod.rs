//! Experiment `self-supervised`: thesis 5.1.3-5.1.4, Tables 5-1 and 5-2,
//! Figs. 5-8 to 5-10 — self-supervised visual classifiers labelled by a
//! vibration classifier, against manually supervised ones.
//!
//! * **Data** (5.1.3): the six simulated beach data sets of
//!   [`crate::visual_data`] (straight traverses over two or three of sand,
//!   beach grass and rock, lighting from overcast to low sun), here with the
//!   belly camera on (2 Hz, its own colour calibration, the rover's shadow).
//!   Range is computed for every [`SelfSupervisedConfig::range_every`]th
//!   stereo frame (thesis: every 5th), and every
//!   [`DataSetConfig::label_every`]th frame is hand-labelled (the
//!   simulator's true class image; thesis: every 20th). Only those frames
//!   are rendered, in parallel.
//! * **Vibration labels** (5.1.3.3): for each data set, an RBF C-SVC with
//!   probabilities on the 558 log-PSD features of 1 s segments, trained on
//!   the **hand-labelled** vibration segments of the *other* data sets
//!   ([`hand_labelled_segments`]: the truth class under the right-front
//!   wheel, segments straddling a class boundary dropped — the thesis's
//!   manual supervision of the vibration classifier). It then labels every
//!   segment of its own data set through the learner's own
//!   `terra_system::proprio::VibrationLabeler` (sensor path only).
//! * **Local training** (5.1.4.1): at each belly frame inside a labelled
//!   segment, the colour features (`terra_vision::color`) of the belly
//!   pixels that show the ground next to the right-front wheel
//!   ([`BellyRegion::mask`]: found with the belly camera model and the
//!   wheel geometry of the log's manifest, never with truth) get the
//!   segment's label; a colour-only classifier is trained on them.
//! * **Remote training** (5.1.4.2): every range frame's patch appearances
//!   — except frames within [`SelfSupervisedConfig::test_exclusion_s`] of a
//!   hand-labelled test frame, so no classifier trains on views from the
//!   frames it is tested on (issue 14; `None` restores the leak) — go into
//!   the remote memory (`terra_map::AppearanceMemory`, nearest view
//!   per patch, patches registered by the odometry pose estimate); each
//!   labelled segment is mapped to the patches under the right-front wheel
//!   by the odometry (`terra_system::proprio::wheel_patches`); a patch
//!   whose segments agree (`terra_map::PatchLabels`, 5.1.2.2) recalls its
//!   stored appearance. Colour, texture and geometry are trained on it —
//!   colour and texture only when a class has fewer than
//!   `MIN_ROWS_PER_CLASS` (5) patches with geometry, since geometry has
//!   one vector per patch (reported in [`RemoteSummary::modes`]).
//! * **Manual training** (5.1.3.3): the pure patches (one class covers at
//!   least [`DataSetConfig::pure_patch_fraction`] of the pixels) of the
//!   first [`SelfSupervisedConfig::train_frames`] hand-labelled frames, all
//!   modes and colour only; and, for Table 5-2, the manual classifier of
//!   the **prior** data set (data set `i - 1`; the first data set uses the
//!   last one, so every data set has a value).
//! * Every classifier is trained once at the end of the traverse with at
//!   most [`SelfSupervisedConfig::per_class`] (thesis: 400) features per
//!   sensing mode per class, and tested on the pure patches of the same
//!   hand-labelled test frames (every labelled frame after the training
//!   ones). Classes with fewer than
//!   [`SelfSupervisedConfig::min_class_instances`] labelled patches (belly
//!   frames for local training) are left out and reported.
//! * **Metric** (5.1.4.1): the combined ROC of all classes, sweeping the
//!   threshold on the most probable class's posterior below which a patch
//!   is left unclassified: `%TP` = correctly labelled / test patches,
//!   `%FP` = wrongly labelled / test patches ([`terra_learn::metrics::combined_roc`]); per data
//!   set the point where `%TP − %FP` is largest; mean and standard
//!   deviation over data sets with 95 % confidence intervals (Student t,
//!   chi-square) of `%TP`, `%FP` and `%TP/(%TP + %FP)`.
//! * **Figs. 5-8 to 5-10**: per-class ROC curves of one data set (the one
//!   with all three classes in its test frames and the median manual
//!   `%TP`) for local, manual and remote training.
//!
//! Sensor path and truth path stay apart: truth enters only in
//! [`hand_labelled_segments`] (training the vibration SVMs of the *other*
//! data sets), the manual classifiers' training patches, the test labels,
//! and the evaluation of the vibration labels' accuracy.

use std::fmt::Write as _;
use std::time::Instant;

use ndarray::{Array2, Array3};
use rayon::prelude::*;
use serde::Serialize;
use terra_core::appearance::{FULL_DIM, PatchAppearance, columns};
use terra_core::grid::PatchIndex;
use terra_core::learn::Fit;
use terra_core::{TerrainClass, Timestamp};
use terra_learn::Dataset;
use terra_learn::metrics::{Decision, OperatingPoint, RocCurve, best_point, combined_roc};
use terra_learn::svm::{Kernel, SvmModel, SvmParams};
use terra_learn::visual::{
    MIN_ROWS_PER_CLASS, ModeSet, PatchClassification, VisualClassifier, VisualClassifierParams,
};
use terra_map::{AppearanceMemory, MemoryConfig, PatchLabels};
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
use terra_system::proprio::{ProprioClass, ProprioOutcome, VibrationLabeler};

use crate::error::{EvalError, Result};
use crate::sensors::{self, VibrationSegment};
use crate::visual_data::{
    CLASSES, DataSetConfig, DataSetSpec, class_index, scenario_for, thesis_data_sets,
};
use terra_report::output::{OutputDir, pct};
use terra_report::plot::image_panels;
use terra_report::progress::bar;
use terra_report::stats::MeanStd;
use terra_run::RunError;
use terra_truth::label::{PatchMajority, patch_majorities};

mod data;
mod local;
mod remote;
mod report;
mod scoring;

pub use data::hand_labelled_segments;
use data::*;
use local::*;
use remote::*;
pub use report::*;
use scoring::*;
pub use terra_system::frames::BellyRegion;

/// Experiment name (CLI and default output folder).
pub const NAME: &str = "self-supervised";

crate::experiment::experiment! {
    /// The experiment: Tables 5-1, 5-2 and Figs. 5-8 to 5-10 (self-supervised local and remote training vs manual supervision).
    SelfSupervised(SelfSupervisedConfig => SelfSupervisedReport), "Tables 5-1, 5-2, Figs. 5-8 to 5-10",
    |c, o| {
        o.apply_to_data_sets(&mut c.data, &mut c.first_seed);
    }
}

/// The thesis's vibration SVM cost (2.1.2.2).
pub const VIBRATION_C: f64 = crate::vibration::THESIS_C;
/// The thesis's vibration SVM RBF gamma (2.1.2.2).
pub const VIBRATION_GAMMA: f64 = crate::vibration::THESIS_GAMMA;

/// Settings of the self-supervised experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfSupervisedConfig {
    /// How data sets are made (traverse length, image size, labelled
    /// frames, patch purity); `world_frames` is not used here.
    pub data: DataSetConfig,
    /// Seed of the first data set (the same six as Ch. 3 by default).
    pub first_seed: u64,
    /// How many of the six data sets (2-6: each vibration SVM trains on the others).
    pub data_sets: usize,
    /// Range for every this many stereo frames (thesis: 5); these frames
    /// fill the remote memory.
    pub range_every: usize,
    /// Range frames within this many seconds of a hand-labelled test frame
    /// (the test frame itself included) are kept out of the remote memory,
    /// s; `None` stores every range frame (before issue 14: remote
    /// classifiers could train on views from their own test frames).
    /// Default 4 s: at the thesis's 0.66 Hz and range every 5th frame, the
    /// test frame itself; with range on every frame, its two neighbours on
    /// each side too.
    pub test_exclusion_s: Option<f64>,
    /// Hand-labelled frames that train the manual classifiers (thesis: 2).
    pub train_frames: usize,
    /// At most this many features per sensing mode per class (thesis: 400).
    pub per_class: usize,
    /// Linear SVM cost of the visual classifiers (thesis: 10).
    pub visual_c: f64,
    /// Vibration SVM cost (thesis: 100).
    pub vibration_c: f64,
    /// Vibration SVM RBF gamma (thesis: 5e-5).
    pub vibration_gamma: f64,
    /// Belly camera image width, px (thesis: 320).
    pub belly_width_px: u32,
    /// Belly camera image height, px (thesis: 240).
    pub belly_height_px: u32,
    /// Use every this many belly frames (1 = all, 2 Hz; default 2, i.e.
    /// 1 Hz: still far more than the 400 colour rows per class trained).
    pub belly_every: usize,
    /// At most this many ground pixels per belly frame (an even,
    /// deterministic subsample), so long traverses stay small.
    pub belly_pixels_per_frame: usize,
    /// Which ground next to the wheel the belly pixels show.
    pub belly_region: BellyRegion,
    /// A self-supervised class needs at least this many labelled patches
    /// (remote) or belly frames (local) to be trained (thesis: every
    /// agreed patch is training data, so 1).
    pub min_class_instances: usize,
    /// Seed of the visual classifiers (subsampling, probability CV).
    pub classifier_seed: u64,
    /// Seed of the vibration SVMs' probability CV.
    pub vibration_seed: u64,
    /// Draw progress bars on stderr.
    #[serde(skip)]
    pub show_progress: bool,
}

impl Default for SelfSupervisedConfig {
    fn default() -> Self {
        SelfSupervisedConfig {
            // Thesis: traverses of 10 to 35 m, 10 to 28 labelled frames
            // (105 over six data sets: about 16 m each on average).
            data: DataSetConfig {
                distance_m: 15.0,
                ..DataSetConfig::default()
            },
            first_seed: 301,
            data_sets: 6,
            range_every: 5,
            test_exclusion_s: Some(4.0),
            train_frames: 2,
            per_class: 400,
            visual_c: 10.0,
            vibration_c: VIBRATION_C,
            vibration_gamma: VIBRATION_GAMMA,
            belly_width_px: 320,
            belly_height_px: 240,
            belly_every: 2,
            belly_pixels_per_frame: 64,
            belly_region: BellyRegion::default(),
            min_class_instances: 1,
            classifier_seed: 7,
            vibration_seed: 42,
            show_progress: false,
        }
    }
}

impl SelfSupervisedConfig {
    /// Seconds: three data sets of 1.5 m, 320x240 stereo and 160x120 belly
    /// frames, a hand label every 6th frame, range every 2nd.
    pub fn tiny() -> Self {
        SelfSupervisedConfig {
            data: DataSetConfig {
                distance_m: 1.5,
                label_every: 6,
                ..DataSetConfig::tiny()
            },
            data_sets: 3,
            range_every: 2,
            belly_width_px: 160,
            belly_height_px: 120,
            belly_every: 2,
            ..Self::default()
        }
    }

    fn check(&self) -> Result<()> {
        let bad = |what: String| Err(EvalError::Config(what));
        if !(2..=6).contains(&self.data_sets) {
            return bad(format!(
                "data_sets must be 2-6 (each vibration classifier trains on the others), got {}",
                self.data_sets
            ));
        }
        if self.range_every == 0 || self.belly_every == 0 || self.data.label_every == 0 {
            return bad("range_every, belly_every and label_every must be positive".into());
        }
        if self.train_frames == 0 {
            return bad("train_frames must be at least 1".into());
        }
        if let Some(w) = self.test_exclusion_s
            && !(w.is_finite() && w >= 0.0)
        {
            return bad(format!(
                "test_exclusion_s must be a finite number of seconds >= 0, got {w}"
            ));
        }
        if self.per_class < MIN_ROWS_PER_CLASS {
            return bad(format!(
                "per_class must be at least {MIN_ROWS_PER_CLASS}, got {}",
                self.per_class
            ));
        }
        for (name, v) in [
            ("visual_c", self.visual_c),
            ("vibration_c", self.vibration_c),
            ("vibration_gamma", self.vibration_gamma),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be a positive number, got {v}"));
            }
        }
        if self.belly_width_px < 8 || self.belly_height_px < 8 {
            return bad("the belly image must be at least 8x8 px".into());
        }
        if self.belly_pixels_per_frame == 0 || self.min_class_instances == 0 {
            return bad("belly_pixels_per_frame and min_class_instances must be positive".into());
        }
        self.belly_region
            .check()
            .map_err(|e| EvalError::Config(e.to_string()))
    }
}

fn draw_roc(path: &std::path::Path, title: &str, curves: &[RocSeries]) -> Result<()> {
    Ok(terra_report::plot::draw_class_roc(
        path,
        title,
        curves,
        &CLASSES.map(|c| c.name()),
        true,
    )?)
}

/// Run the experiment; write `self-supervised.json`, `self-supervised.md`
/// and the figures into `out`.
///
/// # Errors
/// Bad configuration, simulation errors, no data set scored, I/O errors.
pub fn run(config: &SelfSupervisedConfig, out: &mut OutputDir) -> Result<SelfSupervisedReport> {
    let started = Instant::now();
    config.check()?;
    let specs: Vec<DataSetSpec> = thesis_data_sets(config.first_seed)
        .into_iter()
        .take(config.data_sets)
        .collect();
    let mut warnings = Vec::new();
    // Pass 1: simulate every traverse (cheap: frames are rendered later)
    // and cut its vibration into segments.
    let progress = bar(
        specs.len() as u64,
        "simulating traverses",
        config.show_progress,
    );
    let mut traverses = Vec::new();
    for spec in &specs {
        traverses.push(simulate(spec, config)?);
        progress.inc(1);
    }
    progress.finish_and_clear();
    // Pass 2: per data set, label, render, train, test.
    let mut evaluated: Vec<Evaluated> = Vec::new();
    let progress = bar(
        specs.len() as u64,
        "self-supervised data sets",
        config.show_progress,
    );
    for i in 0..traverses.len() {
        let prior = i
            .checked_sub(1)
            .and_then(|p| evaluated.get(p))
            .and_then(|e| e.manual.as_ref());
        let e = evaluate(&traverses, i, config, prior, &mut warnings)?;
        evaluated.push(e);
        progress.inc(1);
    }
    progress.finish_and_clear();
    drop(traverses);
    // The first data set's prior is the last data set.
    let k_prior = WHICH.len() - 1;
    if let Some((first, rest)) = evaluated.split_first_mut()
        && let (Some(test), Some(model)) = (
            first.test.take(),
            rest.last().and_then(|e| e.manual.as_ref()),
        )
    {
        let what = format!("{}: {}", first.result.spec.name, Which::ManualPrior.name());
        let d = decisions(model, &test, &what, &mut warnings);
        first.result.scores[k_prior] = score(
            Which::ManualPrior,
            Some(model),
            Vec::new(),
            d.as_deref(),
            &test.truth,
        );
        first.decisions[k_prior] = d;
    }
    let manual_counts: Vec<Vec<usize>> = evaluated
        .iter()
        .map(|e| e.result.scores[1].training_instances_per_class.clone())
        .collect();
    let n_sets = evaluated.len();
    for (i, e) in evaluated.iter_mut().enumerate() {
        let prior = (i + n_sets - 1) % n_sets;
        e.result.scores[k_prior].training_instances_per_class = manual_counts[prior].clone();
    }
    if evaluated
        .iter()
        .all(|e| e.result.scores.iter().all(|s| s.best.is_none()))
    {
        return Err(EvalError::NoData {
            experiment: NAME,
            reason: "no classifier could be trained and tested on any data set; drive longer traverses (--distance-m)".into(),
        });
    }
    let table_5_1 = vec![
        column(Which::Local.name(), &evaluated, Which::Local),
        column(Which::Manual.name(), &evaluated, Which::Manual),
        column(Which::ManualColor.name(), &evaluated, Which::ManualColor),
    ];
    let table_5_2 = vec![
        column(Which::Remote.name(), &evaluated, Which::Remote),
        column(Which::Manual.name(), &evaluated, Which::Manual),
        column(Which::ManualPrior.name(), &evaluated, Which::ManualPrior),
    ];
    // Representative data set: all classes in its test frames, median
    // manual %TP (else any data set with a manual score).
    let manual_tp = |e: &Evaluated| e.result.scores[1].best.map(|b| b.true_positive);
    let mut candidates: Vec<(usize, f64)> = evaluated
        .iter()
        .enumerate()
        .filter(|(_, e)| e.result.test_patches_per_class.iter().all(|&n| n > 0))
        .filter(|(_, e)| e.decisions[0].is_some() && e.decisions[3].is_some())
        .filter_map(|(i, e)| manual_tp(e).map(|tp| (i, tp)))
        .collect();
    if candidates.is_empty() {
        candidates = evaluated
            .iter()
            .enumerate()
            .filter_map(|(i, e)| manual_tp(e).map(|tp| (i, tp)))
            .collect();
    }
    candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
    let rep = candidates.get(candidates.len() / 2).map(|&(i, _)| i);
    let mut figures = Vec::new();
    if let Some(r) = rep {
        let e = &evaluated[r];
        let name = &e.result.spec.name;
        for (k, file, fig, label) in [
            (
                0,
                "fig5-8_local_roc.png",
                "Fig. 5-8",
                "local training (color only)",
            ),
            (1, "fig5-9_manual_roc.png", "Fig. 5-9", "manually trained"),
            (3, "fig5-10_remote_roc.png", "Fig. 5-10", "remote training"),
        ] {
            if let Some(d) = &e.decisions[k] {
                let curves = roc_series(d, &e.truth);
                let title = format!("{fig}: {label}, data set {name}");
                draw_roc(&out.file(file), &title, &curves)?;
                figures.push(FigureRoc {
                    figure: format!("{fig} ({label})"),
                    curves,
                });
            }
        }
        if let Some(img) = &e.belly_picture {
            image_panels(
                &out.file("belly_training_pixels.png"),
                &format!("Local training pixels ({name})"),
                &[(
                    "belly frame, training pixels tinted".to_string(),
                    img.clone(),
                )],
                &[("training pixels".to_string(), [230, 40, 200])],
            )?;
        }
    }
    let report = SelfSupervisedReport {
        config: config.clone(),
        classes: CLASSES.iter().map(|c| c.name().to_string()).collect(),
        representative: rep.map(|i| evaluated[i].result.spec.name.clone()),
        data_sets: evaluated.into_iter().map(|e| e.result).collect(),
        table_5_1,
        table_5_2,
        thesis_table_5_1: THESIS_TABLE_5_1.to_vec(),
        thesis_table_5_2: THESIS_TABLE_5_2.to_vec(),
        figures,
        wall_time_s: started.elapsed().as_secs_f64(),
        warnings,
    };
    out.write_json("self-supervised.json", &report)?;
    out.write_text("self-supervised.md", &markdown(&report))?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_config_is_an_error() {
        let mut c = SelfSupervisedConfig::tiny();
        c.data_sets = 1;
        assert!(c.check().is_err());
        let mut c = SelfSupervisedConfig::tiny();
        c.range_every = 0;
        assert!(c.check().is_err());
        let mut c = SelfSupervisedConfig::tiny();
        c.belly_region.forward_m = [0.1, -0.1];
        assert!(c.check().is_err());
        assert!(SelfSupervisedConfig::default().check().is_ok());
    }

    #[test]
    fn thesis_tables_are_fractions() {
        for t in THESIS_TABLE_5_1.iter().chain(&THESIS_TABLE_5_2) {
            let r = &t.rates;
            for v in [
                r.mean_tp,
                r.mean_fp,
                r.std_tp,
                r.std_fp,
                r.mean_ratio,
                r.std_ratio,
            ] {
                assert!(v.iter().all(|x| (0.0..=1.0).contains(x)), "{}", t.name);
                assert!(v[1] <= v[0] && v[0] <= v[2], "{}", t.name);
            }
        }
    }
}
