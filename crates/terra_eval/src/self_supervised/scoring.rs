//! Scoring (5.1.4.1): the combined ROC over all classes, its best
//! `%TP − %FP` point, per-class ROC curves, and the evaluation of every
//! classifier on the hand-labelled test frames.

use super::*;

/// The five classifiers of Tables 5-1 and 5-2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Which {
    Local,
    Manual,
    ManualColor,
    Remote,
    ManualPrior,
}

pub(super) const WHICH: [Which; 5] = [
    Which::Local,
    Which::Manual,
    Which::ManualColor,
    Which::Remote,
    Which::ManualPrior,
];

impl Which {
    pub(super) fn name(self) -> &'static str {
        match self {
            Which::Local => "self-supervised, local training (color only)",
            Which::Manual => "manually supervised",
            Which::ManualColor => "manually supervised (color only)",
            Which::Remote => "self-supervised, remote training",
            Which::ManualPrior => "manually supervised (prior data set)",
        }
    }
}

/// The test set of one data set: pure patches of the test frames.
pub(super) struct TestSet {
    pub(super) patches: Vec<PatchAppearance>,
    pub(super) truth: Vec<usize>,
}

pub(super) fn pure_patches(frames: &[Rendered]) -> TestSet {
    let (patches, truth) = crate::visual_data::pure_patches(
        frames
            .iter()
            .map(|f| (f.patches.as_slice(), f.truth.as_deref())),
    )
    .into_iter()
    .map(|(p, c, _)| (p.clone(), c))
    .unzip();
    TestSet { patches, truth }
}

pub(super) fn decisions(
    model: &VisualClassifier,
    test: &TestSet,
    what: &str,
    warnings: &mut Vec<String>,
) -> Option<Vec<Decision>> {
    match model.classify_patches(&test.patches) {
        Ok(v) => Some(v.iter().map(decide).collect()),
        Err(e) => {
            warnings.push(format!("{what}: classification failed: {e}"));
            None
        }
    }
}

pub(super) fn decide(c: &PatchClassification) -> Decision {
    if c.modes_used.is_empty() {
        return (None, f64::NEG_INFINITY);
    }
    (usize::try_from(c.best).ok(), c.best_posterior)
}

pub(super) fn per_class_roc(d: &[Decision], truth: &[usize], class: usize) -> Option<RocCurve> {
    let scores: Vec<f64> = d
        .iter()
        .map(|&(p, s)| {
            if p == Some(class) {
                s
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect();
    let is_pos: Vec<bool> = truth.iter().map(|&t| t == class).collect();
    RocCurve::from_scores(&scores, &is_pos).ok()
}

pub(super) fn score(
    which: Which,
    model: Option<&VisualClassifier>,
    instances: Vec<usize>,
    d: Option<&[Decision]>,
    truth: &[usize],
) -> ClassifierScore {
    let classes_trained = model
        .map(crate::visual_data::trained_class_names)
        .unwrap_or_default();
    let (best, end, per_class_auc) = match d {
        Some(d) if !truth.is_empty() => {
            let roc = combined_roc(d, truth);
            (
                best_point(&roc),
                roc.last().copied(),
                (0..CLASSES.len())
                    .map(|c| per_class_roc(d, truth, c).map(|r| r.auc()))
                    .collect(),
            )
        }
        _ => (None, None, vec![None; CLASSES.len()]),
    };
    ClassifierScore {
        classifier: which.name().to_string(),
        classes_trained,
        training_instances_per_class: instances,
        best,
        best_tp_over_tp_plus_fp: best.and_then(|b| b.tp_over_tp_plus_fp()),
        end,
        per_class_auc,
    }
}

pub(super) fn counts(classes: &[usize]) -> Vec<usize> {
    let mut n = vec![0; CLASSES.len()];
    for &c in classes {
        n[c] += 1;
    }
    n
}

/// What one data set leaves behind for the tables and figures.
pub(super) struct Evaluated {
    pub(super) result: DataSetResult,
    /// Decisions per classifier (WHICH order, prior filled later) on the test set.
    pub(super) decisions: Vec<Option<Vec<Decision>>>,
    pub(super) truth: Vec<usize>,
    /// This data set's manual classifier (the next data set's prior).
    pub(super) manual: Option<VisualClassifier>,
    /// The test set, kept only for the first data set (its prior is the last).
    pub(super) test: Option<TestSet>,
    /// Belly picture: the image with the training pixels tinted.
    pub(super) belly_picture: Option<Array3<u8>>,
}

pub(super) fn evaluate(
    traverses: &[Traverse],
    i: usize,
    config: &SelfSupervisedConfig,
    prior: Option<&VisualClassifier>,
    warnings: &mut Vec<String>,
) -> Result<Evaluated> {
    let started = Instant::now();
    let t = &traverses[i];
    let name = t.spec.name.clone();
    // Vibration labels (the SVM never saw this data set).
    let (labels, vibration) = match vibration_svm(traverses, i, config) {
        Ok((model, counts)) => self_labels(t, model, counts)?,
        Err(e) => {
            warnings.push(format!("{name}: {e}; no self-supervised labels"));
            (
                Vec::new(),
                VibrationSummary {
                    training_segments_per_class: vec![0; CLASSES.len()],
                    segments: t.segments.len(),
                    labelled_per_class: vec![0; CLASSES.len()],
                    skipped: t.segments.len(),
                    accuracy: None,
                    confusion: vec![vec![0; CLASSES.len()]; CLASSES.len()],
                },
            )
        }
    };
    // Stereo frames: remote memory and hand-labelled frames.
    let mut memory = AppearanceMemory::new(MemoryConfig::default())
        .map_err(|e| EvalError::Config(format!("remote memory: {e}")))?;
    let (labelled, frames_stored, frames_excluded) =
        render_stereo(t, config, &mut memory, warnings)?;
    let (train_frames, test_frames) = crate::visual_data::split_train_test(
        &labelled,
        config.train_frames,
        |n| {
            format!(
                "{name}: {} hand-labelled frames: {n} train the manual classifiers",
                labelled.len()
            )
        },
        warnings,
    );
    let train = pure_patches(train_frames);
    let test = pure_patches(test_frames);
    if test.patches.is_empty() {
        warnings.push(format!("{name}: no pure test patch; data set not scored"));
    }
    // Remote training.
    let (remote_p, remote_c, mut remote) = remote_training_set(t, &labels, &memory, frames_stored);
    remote.frames_excluded_near_test = frames_excluded;
    remote.training_label_accuracy = remote_label_accuracy(&t.sim.truth, &remote_p, &remote_c);
    drop(memory);
    // Geometry has one vector per patch: with fewer than
    // MIN_ROWS_PER_CLASS patches with geometry in a trained class, train
    // colour and texture only (and say so).
    let remote_modes = remote_modes(&remote_p, &remote_c, config.min_class_instances);
    if remote_modes != ModeSet::ALL {
        warnings.push(format!(
            "{name}: remote training: a class has fewer than {MIN_ROWS_PER_CLASS} patches with geometry; trained on color and texture only"
        ));
    }
    remote.modes = mode_names(remote_modes);
    let remote_model = fit_patches(
        &params(config, remote_modes),
        &remote_p,
        &remote_c,
        config.min_class_instances,
        &format!("{name}: remote training"),
        warnings,
    );
    drop(remote_p);
    // Local training.
    let LocalTraining {
        x: lx,
        y: ly,
        summary: local,
        picture: belly_picture,
    } = local_training_set(t, &labels, config)?;
    let usable = usable_classes(
        &local.frames_per_class,
        config.min_class_instances,
        &format!("{name}: local training"),
        warnings,
    );
    let local_model = fit_rows(
        &params(config, ModeSet::COLOR_ONLY),
        &lx,
        &ly,
        &usable,
        &format!("{name}: local training"),
        warnings,
    );
    // Manual training.
    let mut manual_on = |modes: ModeSet, what: &str| {
        let what = format!("{name}: manual training{what}");
        let p = params(config, modes);
        fit_patches(
            &p,
            &train.patches,
            &train.truth,
            MIN_ROWS_PER_CLASS,
            &what,
            warnings,
        )
    };
    let manual = manual_on(ModeSet::ALL, "");
    let manual_color = manual_on(ModeSet::COLOR_ONLY, " (color only)");
    let models = [
        local_model.as_ref(),
        manual.as_ref(),
        manual_color.as_ref(),
        remote_model.as_ref(),
        prior,
    ];
    let instances = [
        local.frames_per_class.clone(),
        counts(&train.truth),
        counts(&train.truth),
        remote.training_patches_per_class.clone(),
        Vec::new(),
    ];
    let mut all = Vec::new();
    let mut scores = Vec::new();
    for ((which, model), inst) in WHICH.iter().zip(models).zip(instances) {
        let d =
            model.and_then(|m| decisions(m, &test, &format!("{name}: {}", which.name()), warnings));
        scores.push(score(*which, model, inst, d.as_deref(), &test.truth));
        all.push(d);
    }
    let result = DataSetResult {
        spec: t.spec.clone(),
        stereo_frames: t.sim.log.stereo_frames.as_ref().map_or(0, Vec::len),
        distance_m: t.sim.summary.distance_m,
        odometry_error_m: t.sim.summary.odometry_error_m,
        train_frames: train_frames.iter().map(|f| f.index).collect(),
        test_frames: test_frames.iter().map(|f| f.index).collect(),
        test_patches_per_class: counts(&test.truth),
        vibration,
        remote,
        local,
        scores,
        seconds: started.elapsed().as_secs_f64(),
    };
    let truth = test.truth.clone();
    Ok(Evaluated {
        result,
        decisions: all,
        truth,
        manual,
        test: (i == 0).then_some(test),
        belly_picture,
    })
}

pub(super) fn column(name: &str, evaluated: &[Evaluated], which: Which) -> TableColumn {
    let k = WHICH.iter().position(|&w| w == which).unwrap_or(0);
    let best: Vec<OperatingPoint> = evaluated
        .iter()
        .filter_map(|e| e.result.scores.get(k).and_then(|s| s.best))
        .collect();
    let tp: Vec<f64> = best.iter().map(|b| b.true_positive).collect();
    let fp: Vec<f64> = best.iter().map(|b| b.false_positive).collect();
    let ratio: Vec<f64> = best.iter().filter_map(|b| b.tp_over_tp_plus_fp()).collect();
    TableColumn {
        name: name.to_string(),
        true_positive: MeanStd::of(&tp),
        false_positive: MeanStd::of(&fp),
        tp_over_tp_plus_fp: MeanStd::of(&ratio),
    }
}

pub(super) fn roc_series(d: &[Decision], truth: &[usize]) -> Vec<RocSeries> {
    (0..CLASSES.len())
        .filter_map(|c| {
            let roc = per_class_roc(d, truth, c)?;
            Some(RocSeries {
                class: CLASSES[c].name().to_string(),
                points: roc.thinned(400),
            })
        })
        .collect()
}
