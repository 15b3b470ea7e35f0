//! The 5.1 instantiation (vibration-supervised, known classes, no novelty
//! stage) on the tiny Mars traverse.
//!
//! The "a-priori" vibration SVM here is a stand-in: it is trained on the
//! traverse's own segments, the first half called sand and the second half
//! rock. Its labels mean nothing physically; what is tested is the 5.1
//! wiring — segment labels with probabilities, per-patch agreement
//! (5.1.2.2), recall into the buffer, a two-class known-class classifier,
//! no Unknown without a novelty stage, a named-class map legend.

mod common;

use ndarray::Array2;
use terra_core::TerrainClass;
use terra_core::learn::Fit;
use terra_learn::Dataset;
use terra_learn::svm::{Kernel, SvmParams};
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
use terra_system::events::LogFrames;
use terra_system::learner::{FrameOutcome, Learner, LearnerConfig};
use terra_system::proprio::vibration_segments;

type TestResult = Result<(), Box<dyn std::error::Error>>;

#[test]
fn vibration_supervised_learner_trains_on_two_known_classes() -> TestResult {
    let f = common::fixture();
    let extractor = VibrationFeatures::new(VibrationFeatureConfig::default())?;
    let segments = vibration_segments(&f.log, &extractor, 44_100)?.ok_or("no vibration")?;
    let usable: Vec<&Vec<f64>> = segments
        .iter()
        .filter_map(|s| s.features.as_ref().ok())
        .collect();
    assert!(usable.len() > 20);
    let d = usable[0].len();
    let x = Array2::from_shape_fn((usable.len(), d), |(i, j)| usable[i][j]);
    let half = usable.len() / 2;
    let (sand, rock) = (TerrainClass::Sand, TerrainClass::Rock);
    let y: Vec<i32> = (0..usable.len())
        .map(|i| i32::from(if i < half { sand.code() } else { rock.code() }))
        .collect();
    let model = SvmParams::c_svc(Kernel::Linear)
        .c(1.0)
        .probability(true)
        .seed(3)
        .fit(&Dataset::new(x, y)?)?;

    let config = LearnerConfig::vibration_supervised(model, vec![sand, rock])?;
    assert!(!config.use_novelty);
    let mut learner = Learner::new(config, &f.log.manifest)?;
    let events = learner.events_from_log(&f.log)?;
    let mut frames = LogFrames::new(&f.path, &f.log.manifest);
    let reports = learner.replay(&events, &mut frames, &mut |_, _| {});
    let r = learner.report();
    // One label per 1 s segment (less any unusable ones).
    assert!(r.labels >= usable.len() - 1, "{r:?}");
    assert!(r.patches_labelled >= 2, "{r:?}");
    assert!(r.training_sets_added > 0, "{r:?}");
    assert_eq!(
        r.world_pixels, 0,
        "5.1 has no novelty stage, so no world data"
    );
    // The legend is the named classes; without novelty, a trained frame has
    // no Unknown patch.
    let letters = learner.map().legend().letters();
    assert_eq!(letters, vec!['S', 'R', 'U']);
    let trained: Vec<_> = reports.iter().filter(|f| f.known_classes >= 1).collect();
    assert!(!trained.is_empty(), "never trained: {r:?}");
    assert!(
        trained.iter().any(|f| f.known_classes == 2),
        "never trained on both classes: {r:?}"
    );
    for fr in trained {
        assert_eq!(fr.outcome, FrameOutcome::Mapped);
        assert_eq!(fr.unknown_patches, 0, "frame at {} s", fr.time_s);
        assert!(!fr.has_novelty_detector);
    }
    Ok(())
}
