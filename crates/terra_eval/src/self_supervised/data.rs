//! The data sets (5.1.3): the beach traverses with the belly camera on,
//! the vibration labels (trained on the other data sets' hand-labelled
//! segments) and the rendered range and labelled frames.

use super::*;
use terra_learn::metrics::ConfusionMatrix;

/// The scenario of one data set: [`scenario_for`] with the belly camera on.
pub(super) fn scenario(
    spec: &DataSetSpec,
    config: &SelfSupervisedConfig,
) -> Result<terra_sim::Scenario> {
    let mut s = scenario_for(spec, &config.data)?;
    s.name = format!("beach_self_supervised_{}", spec.name);
    s.cameras.belly_rate_hz = terra_log::BELLY_CAMERA_RATE_HZ;
    s.cameras.belly_width_px = config.belly_width_px;
    s.cameras.belly_height_px = config.belly_height_px;
    s.validate(&s.name.clone())
        .map_err(|e| EvalError::Config(e.to_string()))?;
    Ok(s)
}

/// One simulated data set with its vibration segments.
pub(super) struct Traverse {
    pub(super) spec: DataSetSpec,
    pub(super) sim: terra_sim::Simulation,
    pub(super) segments: Vec<VibrationSegment>,
    /// Truth path: the hand label of each segment.
    pub(super) hand_labels: Vec<Option<usize>>,
}

/// **Truth path — the thesis's manual supervision of the vibration
/// classifier**: the class (index into [`CLASSES`]) truly under the
/// right-front wheel over each segment, `None` when the wheel crossed a
/// class boundary or left the class raster (such segments are not labelled).
pub fn hand_labelled_segments(
    truth: &terra_truth::GroundTruth,
    segments: &[VibrationSegment],
) -> Vec<Option<usize>> {
    let Some(wheel) = truth.wheel_state.as_deref() else {
        return vec![None; segments.len()];
    };
    segments
        .iter()
        .map(|s| {
            terra_truth::label::label_over(wheel, s.start, s.end)
                .class()
                .and_then(class_index)
        })
        .collect()
}

pub(super) fn simulate(spec: &DataSetSpec, config: &SelfSupervisedConfig) -> Result<Traverse> {
    let scenario = scenario(spec, config)?;
    let sim = terra_sim::simulate(&scenario, spec.seed).map_err(|e| RunError::Simulation {
        scenario: scenario.name.clone(),
        seed: spec.seed,
        message: e.to_string(),
    })?;
    // Sensor path: the microphone's 1 s segments and their features.
    let v = sim.log.vibration.as_ref().ok_or(RunError::Missing {
        log: scenario.name.clone(),
        what: "the vibration stream",
    })?;
    let rate = v.sample_rate_hz as usize;
    let extractor = VibrationFeatures::new(VibrationFeatureConfig {
        sample_rate_hz: f64::from(v.sample_rate_hz),
        segment_len: rate,
        ..Default::default()
    })
    .map_err(|e| EvalError::learn(format!("vibration features of {}", scenario.name), e))?;
    let segments = sensors::vibration_segments(&sim.log, &extractor, rate)
        .map_err(|e| EvalError::learn(format!("vibration of {}", scenario.name), e))?
        .unwrap_or_default();
    let hand_labels = hand_labelled_segments(&sim.truth, &segments);
    Ok(Traverse {
        spec: spec.clone(),
        sim,
        segments,
        hand_labels,
    })
}

/// The vibration SVM of data set `held_out`, trained on the hand-labelled
/// segments of every other data set. Returns the model and the training
/// counts per class.
pub(super) fn vibration_svm(
    traverses: &[Traverse],
    held_out: usize,
    config: &SelfSupervisedConfig,
) -> Result<(SvmModel, Vec<usize>)> {
    let mut rows: Vec<&[f64]> = Vec::new();
    let mut labels = Vec::new();
    let mut counts = vec![0; CLASSES.len()];
    for (i, t) in traverses.iter().enumerate() {
        if i == held_out {
            continue;
        }
        for (s, l) in t.segments.iter().zip(&t.hand_labels) {
            if let (Ok(f), Some(c)) = (&s.features, l) {
                rows.push(f);
                labels.push(i32::from(CLASSES[*c].code()));
                counts[*c] += 1;
            }
        }
    }
    let what = || format!("vibration SVM for {}", traverses[held_out].spec.name);
    let d = rows.first().map_or(0, |r| r.len());
    let mut x = Array2::zeros((rows.len(), d));
    for (i, r) in rows.iter().enumerate() {
        for (j, v) in r.iter().take(d).enumerate() {
            x[[i, j]] = *v;
        }
    }
    let data = Dataset::new(x, labels).map_err(|e| EvalError::learn(what(), e))?;
    let model = SvmParams::c_svc(Kernel::Rbf {
        gamma: config.vibration_gamma,
    })
    .c(config.vibration_c)
    .probability(true)
    .seed(config.vibration_seed)
    .fit(&data)
    .map_err(|e| EvalError::learn(what(), e))?;
    Ok((model, counts))
}

/// A vibration label of one segment: `[start, end)` and class index.
#[derive(Debug, Clone, Copy)]
pub(super) struct SelfLabel {
    pub(super) start: Timestamp,
    pub(super) end: Timestamp,
    pub(super) class: usize,
}

/// Label every segment with the vibration SVM (sensor path) and score the
/// labels against the hand labels (evaluation).
pub(super) fn self_labels(
    t: &Traverse,
    model: SvmModel,
    training_counts: Vec<usize>,
) -> Result<(Vec<SelfLabel>, VibrationSummary)> {
    let classes: Vec<TerrainClass> = model
        .labels()
        .iter()
        .filter_map(|&l| u8::try_from(l).ok().and_then(TerrainClass::from_code))
        .collect();
    let labeler = VibrationLabeler::new(model, classes)
        .map_err(|e| EvalError::learn(format!("vibration labeler for {}", t.spec.name), e))?;
    let k = CLASSES.len();
    let mut labels = Vec::new();
    let mut per_class = vec![0; k];
    let mut confusion = ConfusionMatrix::new(k);
    let mut skipped = 0;
    for (s, hand) in t.segments.iter().zip(&t.hand_labels) {
        match labeler.label_segment(s) {
            ProprioOutcome::Label(l) => {
                let ProprioClass::Material(c) = l.class else {
                    skipped += 1;
                    continue;
                };
                let Some(ci) = class_index(c) else {
                    skipped += 1;
                    continue;
                };
                per_class[ci] += 1;
                if let Some(h) = hand {
                    confusion.add(*h, Some(ci));
                }
                labels.push(SelfLabel {
                    start: l.start,
                    end: l.end,
                    class: ci,
                });
            }
            _ => skipped += 1,
        }
    }
    Ok((
        labels,
        VibrationSummary {
            training_segments_per_class: training_counts,
            segments: t.segments.len(),
            labelled_per_class: per_class,
            skipped,
            accuracy: confusion.accuracy(),
            confusion: confusion.decided_rows(),
        },
    ))
}

/// A rendered stereo frame: its patches and, when hand-labelled, the
/// truth per patch.
pub(super) struct Rendered {
    pub(super) index: usize,
    pub(super) patches: Vec<PatchAppearance>,
    pub(super) truth: Option<Vec<PatchMajority>>,
}

/// Which range frames stay out of the remote memory: those within
/// `config.test_exclusion_s` of a hand-labelled **test** frame (every
/// labelled frame after the first `train_frames`), so remote classifiers
/// never train on views from the frames they are tested on or their time
/// neighbourhood. `None` for every frame with `test_exclusion_s = None`.
pub(super) fn excluded_near_test(times: &[Timestamp], config: &SelfSupervisedConfig) -> Vec<bool> {
    let Some(window_s) = config.test_exclusion_s else {
        return vec![false; times.len()];
    };
    let labelled: Vec<usize> = (0..times.len())
        .filter(|k| k % config.data.label_every == 0)
        .collect();
    let n_train = config.train_frames.min(labelled.len().saturating_sub(1));
    let test: Vec<Timestamp> = labelled[n_train.min(labelled.len())..]
        .iter()
        .map(|&k| times[k])
        .collect();
    times
        .iter()
        .map(|&t| {
            test.iter()
                .any(|&q| (t.0 - q.0).unsigned_abs() as f64 * 1e-9 <= window_s)
        })
        .collect()
}

/// Render (in parallel, a chunk at a time) the range frames and the
/// hand-labelled frames; range frames go into the remote memory in time
/// order, except those near a test frame ([`excluded_near_test`]);
/// hand-labelled frames are returned, with the number of range frames
/// stored and excluded.
pub(super) fn render_stereo(
    t: &Traverse,
    config: &SelfSupervisedConfig,
    memory: &mut AppearanceMemory,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Rendered>, usize, usize)> {
    let name = &t.spec.name;
    let cameras = t.sim.cameras.clone().ok_or_else(|| RunError::Simulation {
        scenario: name.clone(),
        seed: t.spec.seed,
        message: "the scenario rendered no cameras".into(),
    })?;
    let times: Vec<Timestamp> = t.sim.log.stereo_frames.clone().unwrap_or_default();
    let n = times.len().min(cameras.stereo.len());
    let camera = terra_system::frames::stereo_camera_info(&t.sim.log.manifest)
        .map_err(|e| EvalError::Config(format!("{name}: {e}")))?;
    let odometry = t.sim.log.odometry.as_deref();
    let label_every = config.data.label_every;
    let needed: Vec<usize> = (0..n)
        .filter(|k| k % config.range_every == 0 || k % label_every == 0)
        .collect();
    let progress = bar(
        needed.len() as u64,
        &format!("stereo frames {name}"),
        config.show_progress,
    );
    let excluded = excluded_near_test(&times[..n], config);
    let mut labelled = Vec::new();
    let mut stored = 0;
    let mut left_out = 0;
    for chunk in needed.chunks(8) {
        let results: Vec<std::result::Result<Rendered, String>> = chunk
            .par_iter()
            .map(|&k| {
                let render = cameras.render_stereo(k);
                let s = terra_system::frames::frame_patches(
                    k,
                    times[k],
                    &render.frame,
                    camera,
                    odometry,
                )
                .map_err(|e| format!("stereo frame {k}: {e}"))?;
                let truth = (k % label_every == 0).then(|| {
                    patch_majorities(
                        &render.true_class,
                        &s.pixel_indices,
                        &CLASSES,
                        config.data.pure_patch_fraction,
                    )
                });
                progress.inc(1);
                Ok(Rendered {
                    index: k,
                    patches: s.patches,
                    truth,
                })
            })
            .collect();
        for r in results {
            match r {
                Ok(r) => {
                    if r.patches.is_empty() {
                        warnings.push(format!(
                            "{name}: stereo frame {} has no valid range (no patches)",
                            r.index
                        ));
                    }
                    if r.index % config.range_every == 0 && excluded[r.index] {
                        left_out += 1;
                    } else if r.index % config.range_every == 0 {
                        stored += 1;
                        let report = memory.store_frame(r.patches.iter().cloned());
                        for e in report.rejected.iter().take(3) {
                            warnings.push(format!("{name}: frame {}: memory: {e}", r.index));
                        }
                    }
                    if r.truth.is_some() {
                        labelled.push(r);
                    }
                }
                Err(e) => warnings.push(format!("{name}: stereo frame dropped: {e}")),
            }
        }
    }
    progress.finish_and_clear();
    Ok((labelled, stored, left_out))
}
