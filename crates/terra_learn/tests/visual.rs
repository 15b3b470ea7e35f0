//! The visual classifier, the novelty detectors and eqs. 5-1/5-2 on small
//! synthetic terrains (issue 6).
#![allow(clippy::unwrap_used)] // in tests a panic is the failure report

use ndarray::Array2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_core::Timestamp;
use terra_core::appearance::{FULL_DIM, GEOMETRY_DIM, PIXEL_DIM, PatchAppearance};
use terra_core::grid::PatchIndex;
use terra_learn::metrics::RocCurve;
use terra_learn::visual::{
    MixtureBaselineParams, Mode, ModeSet, NoveltyParams, NoveltyScorer, OneClassParams,
    VisualClassifierParams, VisualError, two_stage_probabilities,
};

/// Scales of the geometry features (slope rad, residual m², variance m²,
/// range m): far apart, as in the real features, so standardisation matters.
const GEOMETRY_SCALE: [f64; GEOMETRY_DIM] = [0.2, 1e-4, 1e-3, 0.05];

/// A synthetic terrain: mean color/texture per pixel and mean geometry.
struct Terrain {
    pixel_mean: [f64; PIXEL_DIM],
    geometry_mean: [f64; GEOMETRY_DIM],
}

fn terrains(n: usize, seed: u64) -> Vec<Terrain> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| Terrain {
            pixel_mean: std::array::from_fn(|_| rng.random_range(0.0..1.0)),
            geometry_mean: std::array::from_fn(|j| GEOMETRY_SCALE[j] * rng.random_range(0.0..1.0)),
        })
        .collect()
}

/// A patch of `terrain` with `pixels` pixels; pixel noise `sd` (in feature
/// units), geometry noise `sd` relative to the geometry scale.
fn patch(
    terrain: &Terrain,
    pixels: usize,
    sd: f64,
    id: i32,
    rng: &mut ChaCha8Rng,
) -> PatchAppearance {
    let normal = |rng: &mut ChaCha8Rng| {
        // Box-Muller.
        let u1: f64 = rng.random_range(f64::EPSILON..1.0);
        let u2: f64 = rng.random_range(0.0..1.0);
        sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    };
    PatchAppearance {
        patch: PatchIndex {
            forward: id,
            right: id % 7,
        },
        time: Timestamp::from_secs_f64(1.5),
        pixels: (0..pixels)
            .map(|_| std::array::from_fn(|j| (terrain.pixel_mean[j] + normal(rng)) as f32))
            .collect(),
        geometry: Some(std::array::from_fn(|j| {
            terrain.geometry_mean[j] + GEOMETRY_SCALE[j] * normal(rng)
        })),
        mean_range_m: 3.0,
    }
}

/// 17-element rows of `patches`, with `label` each.
fn rows_of(patches: &[PatchAppearance]) -> Array2<f64> {
    let rows: Vec<[f64; FULL_DIM]> = patches
        .iter()
        .flat_map(|p| p.feature_rows().unwrap())
        .collect();
    Array2::from_shape_fn((rows.len(), FULL_DIM), |(i, j)| rows[i][j])
}

/// Training patches and rows of `classes` (labels 10, 20, 30, ...).
fn training(
    ts: &[Terrain],
    classes: &[usize],
    patches_per_class: usize,
    sd: f64,
    seed: u64,
) -> (Vec<PatchAppearance>, Vec<i32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut patches = Vec::new();
    let mut labels = Vec::new();
    for &c in classes {
        for i in 0..patches_per_class {
            patches.push(patch(&ts[c], 12, sd, (c * 1000 + i) as i32, &mut rng));
            labels.push(10 * (c as i32 + 1));
        }
    }
    (patches, labels)
}

fn pixel_labels(patches: &[PatchAppearance], labels: &[i32]) -> Vec<i32> {
    patches
        .iter()
        .zip(labels)
        .flat_map(|(p, &l)| std::iter::repeat_n(l, p.pixels.len()))
        .collect()
}

fn small_params() -> VisualClassifierParams {
    VisualClassifierParams {
        per_class: 120,
        ..VisualClassifierParams::thesis()
    }
}

#[test]
fn separable_classes_are_classified_correctly() {
    let ts = terrains(3, 1);
    let (train, labels) = training(&ts, &[0, 1, 2], 20, 0.05, 2);
    let rows = rows_of(&train);
    let model = small_params()
        .fit(rows.view(), &pixel_labels(&train, &labels))
        .unwrap();
    assert_eq!(model.labels(), &[10, 20, 30]);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let test: Vec<_> = (0..30)
        .map(|i| patch(&ts[i % 3], 15, 0.05, i as i32, &mut rng))
        .collect();
    let out = model.classify_patches(&test).unwrap();
    for (i, c) in out.iter().enumerate() {
        assert_eq!(c.best, 10 * (i as i32 % 3 + 1), "patch {i}: {c:?}");
        assert!(c.best_posterior > 0.9);
        assert_eq!(c.modes_used, ModeSet::ALL);
        assert!((c.posterior.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
    // Trained on per-patch geometry (distinct vectors), subsampled pixels.
    assert_eq!(model.training_rows(Mode::Geometry), Some(60));
    assert_eq!(model.training_rows(Mode::Color), Some(3 * 120));
}

#[test]
fn fit_patches_agrees_with_fit_on_rows() {
    let ts = terrains(2, 4);
    let (train, labels) = training(&ts, &[0, 1], 15, 0.1, 5);
    let a = small_params().fit_patches(&train, &labels).unwrap();
    let rows = rows_of(&train);
    let b = small_params()
        .fit(rows.view(), &pixel_labels(&train, &labels))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let test: Vec<_> = (0..10)
        .map(|i| patch(&ts[i % 2], 10, 0.1, i as i32, &mut rng))
        .collect();
    for (x, y) in a
        .classify_patches(&test)
        .unwrap()
        .iter()
        .zip(b.classify_patches(&test).unwrap())
    {
        assert_eq!(x.best, y.best);
    }
}

/// Eq. 3-29 by hand: the color likelihood of a patch is the geometric mean of
/// its pixels' color probabilities; eq. 3-28 by hand for color + texture.
#[test]
fn geometric_mean_and_naive_bayes_match_hand_computation() {
    let ts = terrains(3, 7);
    // Overlapping classes, so that probabilities are far from 0 and 1.
    let (train, labels) = training(&ts, &[0, 1, 2], 20, 0.4, 8);
    let rows = rows_of(&train);
    let model = VisualClassifierParams {
        modes: ModeSet::PIXEL,
        ..small_params()
    }
    .fit(rows.view(), &pixel_labels(&train, &labels))
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let p = patch(&ts[1], 9, 0.4, 1, &mut rng);
    let c = model.classify_patch(&p).unwrap();
    let x = rows_of(std::slice::from_ref(&p));
    let mut fused = [1.0; 3];
    for mode in [Mode::Color, Mode::Texture] {
        let probs = model.pixel_probabilities(mode, x.view()).unwrap();
        assert_eq!(probs.dim(), (9, 3));
        for (k, f) in fused.iter_mut().enumerate() {
            let gm = probs.column(k).iter().product::<f64>().powf(1.0 / 9.0);
            let ours = c.mode_log_likelihood[mode.index()].as_ref().unwrap()[k].exp();
            assert!(
                (gm - ours).abs() < 1e-12 * gm.max(1e-300),
                "{mode:?} {k}: {gm} vs {ours}"
            );
            *f *= gm;
        }
    }
    let total: f64 = fused.iter().sum();
    for (f, post) in fused.iter().zip(&c.posterior) {
        assert!((f / total - post).abs() < 1e-12);
    }
    assert!(c.mode_log_likelihood[Mode::Geometry.index()].is_none());
    assert_eq!(c.modes_used, ModeSet::PIXEL);
    // Geometry columns were never read: NaN there is accepted.
    let mut nan_geometry = rows.clone();
    nan_geometry.column_mut(15).fill(f64::NAN);
    assert!(
        VisualClassifierParams {
            modes: ModeSet::PIXEL,
            ..small_params()
        }
        .fit(nan_geometry.view(), &pixel_labels(&train, &labels))
        .is_ok()
    );
}

#[test]
fn patch_without_geometry_uses_the_two_pixel_modes() {
    let ts = terrains(2, 10);
    let (train, labels) = training(&ts, &[0, 1], 15, 0.2, 11);
    let model = small_params().fit_patches(&train, &labels).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut p = patch(&ts[0], 10, 0.2, 3, &mut rng);
    let with = model.classify_patch(&p).unwrap();
    p.geometry = None;
    let without = model.classify_patch(&p).unwrap();
    assert_eq!(with.modes_used, ModeSet::ALL);
    assert_eq!(without.modes_used, ModeSet::PIXEL);
    assert_eq!(without, with.restricted_to(ModeSet::PIXEL));
    assert_eq!(without.best, 10);
    // No pixels and no geometry: uniform, nothing used ("unclassified").
    p.pixels.clear();
    let nothing = model.classify_patch(&p).unwrap();
    assert_eq!(nothing.modes_used, ModeSet::NONE);
    assert_eq!(nothing.posterior, vec![0.5, 0.5]);
    // Geometry only.
    p.geometry = Some(ts[1].geometry_mean);
    let geometry = model.classify_patch(&p).unwrap();
    assert_eq!(geometry.modes_used, ModeSet::GEOMETRY_ONLY);
}

/// Known: terrains 0 and 1. World: 0, 1 and the novel terrain 2.
struct NoveltyCase {
    known: Array2<f64>,
    world: Array2<f64>,
    known_patches: Vec<PatchAppearance>,
    novel_patches: Vec<PatchAppearance>,
}

fn novelty_case(seed: u64) -> NoveltyCase {
    let ts = terrains(3, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let known_train: Vec<_> = (0..40)
        .map(|i| patch(&ts[i % 2], 12, 0.08, i as i32, &mut rng))
        .collect();
    let world_train: Vec<_> = (0..120)
        .map(|i| patch(&ts[i % 3], 12, 0.08, 100 + i as i32, &mut rng))
        .collect();
    let known_patches: Vec<_> = (0..20)
        .map(|i| patch(&ts[i % 2], 40, 0.08, 500 + i as i32, &mut rng))
        .collect();
    let novel_patches: Vec<_> = (0..20)
        .map(|i: i32| patch(&ts[2], 40, 0.08, 700 + i, &mut rng))
        .collect();
    NoveltyCase {
        known: rows_of(&known_train),
        world: rows_of(&world_train),
        known_patches,
        novel_patches,
    }
}

/// Scores of known (false) and novel (true) patches as an ROC AUC; every
/// patch must be scorable.
fn auc(detector: &dyn NoveltyScorer, case: &NoveltyCase) -> (f64, Vec<f64>, Vec<f64>) {
    let known = detector.patch_novelties(&case.known_patches).unwrap();
    let novel = detector.patch_novelties(&case.novel_patches).unwrap();
    let p_known: Vec<f64> = known.iter().map(|s| s.unwrap().p_novel).collect();
    let p_novel: Vec<f64> = novel.iter().map(|s| s.unwrap().p_novel).collect();
    let scores: Vec<f64> = known
        .iter()
        .chain(&novel)
        .map(|s| s.unwrap().score)
        .collect();
    let truth: Vec<bool> = (0..scores.len()).map(|i| i >= known.len()).collect();
    (
        RocCurve::from_scores(&scores, &truth).unwrap().auc(),
        p_known,
        p_novel,
    )
}

#[test]
fn two_class_detector_flags_the_novel_cluster_only() {
    let case = novelty_case(20);
    let detector = NoveltyParams::thesis()
        .fit(case.known.view(), case.world.view())
        .unwrap();
    let (auc, p_known, p_novel) = auc(&detector, &case);
    assert!(auc > 0.99, "AUC {auc}");
    // Majority vote at the SVM's own threshold.
    assert!(p_novel.iter().all(|&p| p > 0.5), "novel {p_novel:?}");
    assert!(p_known.iter().all(|&p| p < 0.5), "known {p_known:?}");
}

/// Eq. 3-39 by hand: p_novel is the share of voting pixels with a negative
/// decision value, and `score > 0` exactly when a strict majority is novel.
#[test]
fn majority_vote_matches_pixel_decisions() {
    let case = novelty_case(30);
    // Every pixel votes (vote_pixels >= pixels per patch).
    let detector = NoveltyParams {
        vote_pixels: 1000,
        ..NoveltyParams::thesis()
    }
    .fit(case.known.view(), case.world.view())
    .unwrap();
    for p in case
        .known_patches
        .iter()
        .chain(&case.novel_patches)
        .take(30)
    {
        let s = detector.patch_novelty(p).unwrap().unwrap();
        let d = detector
            .pixel_decision_values(rows_of(std::slice::from_ref(p)).view())
            .unwrap();
        let novel = d.iter().filter(|&&v| v < 0.0).count();
        assert_eq!(s.pixels_used, p.pixels.len());
        assert_eq!(s.p_novel, novel as f64 / d.len() as f64);
        assert_eq!(s.score > 0.0, 2 * novel > d.len());
    }
    // A subsample votes when the patch has more pixels.
    let sub = NoveltyParams {
        vote_pixels: 16,
        ..NoveltyParams::thesis()
    }
    .fit(case.known.view(), case.world.view())
    .unwrap();
    let s = sub.patch_novelty(&case.novel_patches[0]).unwrap().unwrap();
    assert_eq!(s.pixels_used, 16);
}

/// The votes' single-precision decision values track the `f64` SVM's:
/// within 1e-5 of `sum |coef|`, and the same sign wherever the `f64` value
/// is clear of that margin.
#[test]
fn vote_decision_values_track_the_f64_svm() {
    let case = novelty_case(31);
    let detector = NoveltyParams::thesis()
        .fit(case.known.view(), case.world.view())
        .unwrap();
    let rows = rows_of(&case.novel_patches[..5])
        .into_iter()
        .chain(rows_of(&case.known_patches[..5]))
        .collect::<Vec<f64>>();
    let rows = Array2::from_shape_vec((rows.len() / FULL_DIM, FULL_DIM), rows).unwrap();
    let votes = detector.pixel_decision_values(rows.view()).unwrap();
    let svm = detector.svm();
    let exact = svm
        .decision_values(detector.scaling().apply(rows.view()).view())
        .unwrap();
    let sign = if svm.labels()[0] == 1 { 1.0 } else { -1.0 };
    let margin = 1e-5 * svm.parts().sv_coef.iter().map(|c| c.abs()).sum::<f64>();
    let (mut worst, mut clear) = (0.0f64, 0);
    for (v, e) in votes.iter().zip(exact.column(0)) {
        let e = sign * e;
        worst = worst.max((v - e).abs());
        if e.abs() > margin {
            assert_eq!(v.signum(), e.signum(), "vote {v} vs f64 {e}");
            clear += 1;
        }
    }
    assert!(worst < margin, "worst difference {worst}, margin {margin}");
    // Not vacuous: rows on both sides, and the paths really differ.
    assert!(clear > votes.len() / 2);
    assert!(votes.iter().any(|&v| v > 0.0) && votes.iter().any(|&v| v < 0.0));
    assert!(worst > 0.0);
}

#[test]
fn baselines_rank_the_novel_cluster_above_known_terrain() {
    let case = novelty_case(40);
    let one_class = OneClassParams::thesis().fit(case.known.view()).unwrap();
    let (auc_oc, _, p_novel) = auc(&one_class, &case);
    assert!(auc_oc > 0.95, "one-class AUC {auc_oc}");
    assert!(p_novel.iter().all(|&p| p > 0.5));
    let mixture = MixtureBaselineParams {
        max_components: 3,
        ..MixtureBaselineParams::thesis()
    }
    .fit(case.known.view())
    .unwrap();
    let (auc_mog, p_known, p_novel) = auc(&mixture, &case);
    assert!(auc_mog > 0.95, "mixture AUC {auc_mog}");
    assert!(p_novel.iter().all(|&p| p > 0.5));
    assert!(p_known.iter().sum::<f64>() / (p_known.len() as f64) < 0.3);
    for mode in Mode::ALL {
        // Two known terrains: CV should prefer more than one component
        // somewhere, and never more than allowed.
        assert!((1..=3).contains(&mixture.components(mode)));
    }
    assert!(Mode::ALL.iter().any(|&m| mixture.components(m) >= 2));
}

#[test]
fn two_stage_probabilities_sum_to_one() {
    let ts = terrains(3, 50);
    let (train, labels) = training(&ts, &[0, 1, 2], 12, 0.3, 51);
    let model = small_params().fit_patches(&train, &labels).unwrap();
    let case = novelty_case(52);
    let detector = NoveltyParams::thesis()
        .fit(case.known.view(), case.world.view())
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(53);
    let mut patches: Vec<_> = (0..12)
        .map(|i| patch(&ts[i % 3], 20, 0.3, i as i32, &mut rng))
        .collect();
    patches[3].geometry = None;
    let known = model.classify_patches(&patches).unwrap();
    let novelty = detector.patch_novelties(&patches).unwrap();
    assert!(novelty[3].is_none(), "no geometry: cannot be scored");
    for (k, n) in known.iter().zip(&novelty) {
        let p = two_stage_probabilities(k, n.as_ref()).unwrap();
        assert_eq!(p.len(), k.labels.len() + 1);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p.iter().all(|&v| (0.0..=1.0).contains(&v)));
        let p_novel = n.map_or(1.0, |s| s.p_novel);
        assert_eq!(p[k.labels.len()], p_novel);
        for (pc, &post) in p.iter().zip(&k.posterior) {
            assert!((pc - post * (1.0 - p_novel)).abs() < 1e-12);
        }
    }
    let unknown = two_stage_probabilities(&known[3], None).unwrap();
    assert_eq!(unknown.last(), Some(&1.0));
    assert!(unknown[..known[3].labels.len()].iter().all(|&v| v == 0.0));
}

#[test]
fn same_inputs_and_seed_give_the_same_outputs() {
    let ts = terrains(3, 60);
    let (train, labels) = training(&ts, &[0, 1, 2], 20, 0.3, 61);
    let rows = rows_of(&train);
    let y = pixel_labels(&train, &labels);
    let a = small_params().fit(rows.view(), &y).unwrap();
    let b = small_params().fit(rows.view(), &y).unwrap();
    let c = VisualClassifierParams {
        seed: 99,
        ..small_params()
    }
    .fit(rows.view(), &y)
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(62);
    let test: Vec<_> = (0..20)
        .map(|i| patch(&ts[i % 3], 25, 0.3, i as i32, &mut rng))
        .collect();
    let ca = a.classify_patches(&test).unwrap();
    assert_eq!(ca, b.classify_patches(&test).unwrap());
    assert_ne!(
        ca,
        c.classify_patches(&test).unwrap(),
        "the seed picks the training rows"
    );
    // Batched = one at a time.
    for (p, batched) in test.iter().zip(&ca) {
        assert_eq!(&a.classify_patch(p).unwrap(), batched);
    }
    let case = novelty_case(63);
    let params = NoveltyParams {
        vote_pixels: 8,
        ..NoveltyParams::thesis()
    };
    let d1 = params.fit(case.known.view(), case.world.view()).unwrap();
    let d2 = params.fit(case.known.view(), case.world.view()).unwrap();
    let n1 = d1.patch_novelties(&case.novel_patches).unwrap();
    assert_eq!(n1, d2.patch_novelties(&case.novel_patches).unwrap());
    // Same voting pixels for a patch alone or in a reversed batch.
    let mut reversed = case.novel_patches.clone();
    reversed.reverse();
    let mut n_rev = d1.patch_novelties(&reversed).unwrap();
    n_rev.reverse();
    assert_eq!(n1, n_rev);
    assert_eq!(d1.patch_novelty(&case.novel_patches[4]).unwrap(), n1[4]);
    let m = MixtureBaselineParams {
        max_components: 2,
        folds: 3,
        ..MixtureBaselineParams::thesis()
    };
    assert_eq!(
        m.fit(case.known.view())
            .unwrap()
            .patch_novelties(&case.known_patches)
            .unwrap(),
        m.fit(case.known.view())
            .unwrap()
            .patch_novelties(&case.known_patches)
            .unwrap()
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let ts = terrains(2, 70);
    let (train, labels) = training(&ts, &[0, 1], 10, 0.2, 71);
    let rows = rows_of(&train);
    let y = pixel_labels(&train, &labels);
    let p = small_params();

    let mut nan = rows.clone();
    nan[[7, 2]] = f64::NAN;
    let e = p.fit(nan.view(), &y).unwrap_err();
    assert!(
        matches!(
            e,
            VisualError::NonFinite {
                row: 7,
                column: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("training rows"));

    let narrow = rows.slice(ndarray::s![.., ..13]).to_owned();
    let e = p.fit(narrow.view(), &y).unwrap_err();
    assert!(
        matches!(
            e,
            VisualError::WrongColumns {
                expected: 17,
                got: 13,
                ..
            }
        ),
        "{e}"
    );

    let e = p.fit(rows.view(), &y[1..]).unwrap_err();
    assert!(matches!(e, VisualError::LengthMismatch { .. }), "{e}");

    let e = p.fit(rows.view(), &vec![3; y.len()]).unwrap_err();
    assert!(matches!(e, VisualError::SingleClass { label: 3 }), "{e}");

    let e = p.fit(rows.slice(ndarray::s![..0, ..]), &[]).unwrap_err();
    assert!(matches!(e, VisualError::TooFewRows { .. }), "{e}");

    // Class 20 with only 3 rows.
    let mut few = y.clone();
    for l in few.iter_mut() {
        *l = 10;
    }
    for l in few.iter_mut().take(3) {
        *l = 20;
    }
    let e = p.fit(rows.view(), &few).unwrap_err();
    assert!(
        matches!(&e, VisualError::TooFewRows { got: 3, .. }) && e.to_string().contains("class 20"),
        "{e}"
    );

    let e = VisualClassifierParams {
        c: 0.0,
        ..p.clone()
    }
    .fit(rows.view(), &y)
    .unwrap_err();
    assert!(
        matches!(e, VisualError::InvalidParameter { name: "c", .. }),
        "{e}"
    );
    let e = VisualClassifierParams {
        modes: ModeSet::NONE,
        ..p.clone()
    }
    .fit(rows.view(), &y)
    .unwrap_err();
    assert!(
        matches!(e, VisualError::InvalidParameter { name: "modes", .. }),
        "{e}"
    );

    let model = p.fit(rows.view(), &y).unwrap();
    let mut bad = train[0].clone();
    bad.pixels[2][5] = f32::INFINITY;
    let e = model
        .classify_patches(&[train[1].clone(), bad.clone()])
        .unwrap_err();
    assert!(e.to_string().contains("patch 1"), "{e}");
    let e = model
        .pixel_probabilities(Mode::Color, ndarray::Array2::zeros((3, 5)).view())
        .unwrap_err();
    assert!(matches!(e, VisualError::WrongColumns { .. }), "{e}");
    let color_only = VisualClassifierParams {
        modes: ModeSet::COLOR_ONLY,
        ..p.clone()
    }
    .fit(rows.view(), &y)
    .unwrap();
    let e = color_only
        .pixel_probabilities(Mode::Texture, rows.view())
        .unwrap_err();
    assert!(
        matches!(
            e,
            VisualError::ModeNotTrained {
                mode: Mode::Texture
            }
        ),
        "{e}"
    );

    // Novelty: no world data, NaN world, bad cost ratio, bad patch.
    let n = NoveltyParams::thesis();
    let e = n
        .fit(rows.view(), rows.slice(ndarray::s![..0, ..]))
        .unwrap_err();
    assert!(
        matches!(&e, VisualError::TooFewRows { got: 0, .. }) && e.to_string().contains("world"),
        "{e}"
    );
    let e = n.fit(rows.view(), nan.view()).unwrap_err();
    assert!(e.to_string().contains("world rows"), "{e}");
    let e = NoveltyParams {
        world_cost_ratio: -1.0,
        ..n.clone()
    }
    .fit(rows.view(), rows.view())
    .unwrap_err();
    assert!(matches!(
        e,
        VisualError::InvalidParameter {
            name: "world_cost_ratio",
            ..
        }
    ));
    let detector = n.fit(rows.view(), rows.view()).unwrap();
    assert!(detector.patch_novelties(&[bad.clone()]).is_err());
    let mut empty = train[0].clone();
    empty.pixels.clear();
    assert_eq!(detector.patch_novelty(&empty).unwrap(), None);
    assert_eq!(
        detector.patch_novelties(&[empty.clone()]).unwrap(),
        vec![None]
    );

    let e = OneClassParams {
        nu: 1.5,
        ..OneClassParams::thesis()
    }
    .fit(rows.view())
    .unwrap_err();
    assert!(matches!(
        e,
        VisualError::InvalidParameter { name: "nu", .. }
    ));
    let e = MixtureBaselineParams::thesis()
        .fit(rows.slice(ndarray::s![..3, ..]))
        .unwrap_err();
    assert!(matches!(e, VisualError::TooFewRows { .. }), "{e}");
}

#[test]
fn public_types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<terra_learn::visual::VisualClassifier>();
    check::<terra_learn::visual::NoveltyDetector>();
    check::<terra_learn::visual::OneClassBaseline>();
    check::<terra_learn::visual::MixtureBaseline>();
    check::<VisualError>();
}

#[test]
fn c_is_tuned_by_cross_validation() {
    let ts = terrains(2, 80);
    let (train, labels) = training(&ts, &[0, 1], 10, 0.15, 81);
    let rows = rows_of(&train);
    let y = pixel_labels(&train, &labels);
    let p = VisualClassifierParams {
        per_class: 60,
        ..small_params()
    };
    let t = p.tune_c(rows.view(), &y, &[0.001, 1.0, 10.0], 3).unwrap();
    assert_eq!(t.accuracy.len(), 3, "one entry per mode");
    assert!(t.c_values.contains(&t.best_c));
    for (_, a) in &t.accuracy {
        assert_eq!(a.len(), 3);
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
    }
    // Separable terrains: some C separates them in every mode.
    for (mode, a) in &t.accuracy {
        assert!(
            a.iter().copied().fold(0.0, f64::max) > 0.9,
            "{mode:?} {a:?}"
        );
    }
    assert!(p.tune_c(rows.view(), &y, &[], 3).is_err());
    assert!(p.tune_c(rows.view(), &y, &[1.0], 1).is_err());
}

/// A frame with no valid range has no patches: empty answers, no error.
#[test]
fn empty_frame_gives_empty_answers() {
    let case = novelty_case(90);
    let ts = terrains(2, 91);
    let (train, labels) = training(&ts, &[0, 1], 10, 0.2, 92);
    let classifier = small_params().fit_patches(&train, &labels).unwrap();
    assert!(classifier.classify_patches(&[]).unwrap().is_empty());
    let detectors: Vec<Box<dyn NoveltyScorer>> = vec![
        Box::new(
            NoveltyParams::thesis()
                .fit(case.known.view(), case.world.view())
                .unwrap(),
        ),
        Box::new(OneClassParams::thesis().fit(case.known.view()).unwrap()),
        Box::new(
            MixtureBaselineParams {
                max_components: 1,
                ..MixtureBaselineParams::thesis()
            }
            .fit(case.known.view())
            .unwrap(),
        ),
    ];
    for d in &detectors {
        assert!(d.patch_novelties(&[]).unwrap().is_empty());
        let mut no_geometry = case.known_patches[0].clone();
        no_geometry.geometry = None;
        assert_eq!(d.patch_novelty(&no_geometry).unwrap(), None);
    }
}
