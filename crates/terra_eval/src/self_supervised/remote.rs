//! Remote training (5.1.4.2) and the shared training helpers: recalled
//! appearances of agreed wheel patches, sensing modes, fitting.

use super::*;

/// The recalled appearance of every patch whose labels agree.
pub(super) fn remote_training_set(
    t: &Traverse,
    labels: &[SelfLabel],
    memory: &AppearanceMemory,
    frames_stored: usize,
) -> (Vec<PatchAppearance>, Vec<usize>, RemoteSummary) {
    let mut patch_labels: PatchLabels<usize> = PatchLabels::new();
    for l in labels {
        patch_labels.observe_segment(sensors::wheel_patches(&t.sim.log, l.start, l.end), l.class);
    }
    let mut patches = Vec::new();
    let mut classes = Vec::new();
    let mut per_class = vec![0; CLASSES.len()];
    let mut never_seen = 0;
    let agreed: Vec<(PatchIndex, usize)> = patch_labels.labelled().collect();
    for (p, c) in agreed {
        match memory.recall(p) {
            Some(view) => {
                patches.push(view.clone());
                classes.push(c);
                per_class[c] += 1;
            }
            None => never_seen += 1,
        }
    }
    let summary = RemoteSummary {
        frames_stored,
        frames_excluded_near_test: 0,
        patches_in_memory: memory.len(),
        patches_labelled: patch_labels.observed_patch_count(),
        patches_disagreed: patch_labels.disagreed_patch_count(),
        patches_never_seen: never_seen,
        training_patches_per_class: per_class,
        training_label_accuracy: None,
        modes: String::new(),
    };
    (patches, classes, summary)
}

/// **Truth path (evaluation only)**: the share of remote training patches
/// whose label is the dominant true class of their patch.
pub(super) fn remote_label_accuracy(
    truth: &terra_truth::GroundTruth,
    patches: &[PatchAppearance],
    classes: &[usize],
) -> Option<f64> {
    let by_patch: std::collections::HashMap<PatchIndex, TerrainClass> = truth
        .patches
        .as_deref()?
        .iter()
        .filter_map(|p| p.class.map(|c| (p.patch, c)))
        .collect();
    let (mut right, mut scored) = (0usize, 0usize);
    for (p, &c) in patches.iter().zip(classes) {
        if let Some(t) = by_patch.get(&p.patch).copied().and_then(class_index) {
            scored += 1;
            right += usize::from(t == c);
        }
    }
    (scored > 0).then(|| right as f64 / scored as f64)
}

/// Which classes have at least `min` instances; warns about the others.
pub(super) fn usable_classes(
    counts: &[usize],
    min: usize,
    what: &str,
    warnings: &mut Vec<String>,
) -> Vec<bool> {
    counts
        .iter()
        .enumerate()
        .map(|(c, &n)| {
            let ok = n >= min;
            if n > 0 && !ok {
                warnings.push(format!(
                    "{what}: class {} has {n} training instances (< {min}); left out",
                    CLASSES[c].name()
                ));
            }
            ok
        })
        .collect()
}

/// All modes if every class with at least `min` patches has at least
/// `MIN_ROWS_PER_CLASS` patches with geometry, else colour + texture.
pub(super) fn remote_modes(patches: &[PatchAppearance], classes: &[usize], min: usize) -> ModeSet {
    let k = CLASSES.len();
    let (mut n, mut g) = (vec![0; k], vec![0; k]);
    for (p, &c) in patches.iter().zip(classes) {
        n[c] += 1;
        g[c] += usize::from(p.geometry.is_some());
    }
    if (0..k).all(|c| n[c] < min || g[c] >= MIN_ROWS_PER_CLASS) {
        ModeSet::ALL
    } else {
        ModeSet::PIXEL
    }
}

pub(super) fn mode_names(m: ModeSet) -> String {
    let mut v = Vec::new();
    if m.color {
        v.push("color");
    }
    if m.texture {
        v.push("texture");
    }
    if m.geometry {
        v.push("geometry");
    }
    v.join(" + ")
}

pub(super) fn params(config: &SelfSupervisedConfig, modes: ModeSet) -> VisualClassifierParams {
    VisualClassifierParams {
        c: config.visual_c,
        modes,
        per_class: config.per_class,
        seed: config.classifier_seed,
        ..VisualClassifierParams::thesis()
    }
}

/// Train on patches, leaving out classes with fewer than `min` patches
/// (for all modes: fewer than `MIN_ROWS_PER_CLASS` with geometry).
pub(super) fn fit_patches(
    params: &VisualClassifierParams,
    patches: &[PatchAppearance],
    classes: &[usize],
    min: usize,
    what: &str,
    warnings: &mut Vec<String>,
) -> Option<VisualClassifier> {
    let k = CLASSES.len();
    let mut counts = vec![0; k];
    let mut with_geometry = vec![0; k];
    for (p, &c) in patches.iter().zip(classes) {
        counts[c] += 1;
        if p.geometry.is_some() {
            with_geometry[c] += 1;
        }
    }
    let mut usable = usable_classes(&counts, min, what, warnings);
    if params.modes.geometry {
        for c in 0..k {
            if usable[c] && with_geometry[c] < MIN_ROWS_PER_CLASS {
                warnings.push(format!(
                    "{what}: class {} has {} patches with geometry (< {MIN_ROWS_PER_CLASS}); left out",
                    CLASSES[c].name(),
                    with_geometry[c]
                ));
                usable[c] = false;
            }
        }
    }
    let (p, l): (Vec<PatchAppearance>, Vec<i32>) = patches
        .iter()
        .zip(classes)
        .filter(|(_, c)| usable[**c])
        .map(|(p, &c)| (p.clone(), c as i32))
        .unzip();
    match params.fit_patches(&p, &l) {
        Ok(m) => Some(m),
        Err(e) => {
            warnings.push(format!("{what}: not trained: {e}"));
            None
        }
    }
}

pub(super) fn fit_rows(
    params: &VisualClassifierParams,
    x: &Array2<f64>,
    y: &[i32],
    usable: &[bool],
    what: &str,
    warnings: &mut Vec<String>,
) -> Option<VisualClassifier> {
    let keep: Vec<usize> = (0..y.len())
        .filter(|&i| usize::try_from(y[i]).is_ok_and(|c| usable.get(c).copied().unwrap_or(false)))
        .collect();
    let xs = x.select(ndarray::Axis(0), &keep);
    let ys: Vec<i32> = keep.iter().map(|&i| y[i]).collect();
    match params.fit(xs.view(), &ys) {
        Ok(m) => Some(m),
        Err(e) => {
            warnings.push(format!("{what}: not trained: {e}"));
            None
        }
    }
}
