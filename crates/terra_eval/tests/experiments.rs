//! Tiny end-to-end runs of every experiment, and the bad-input contract
//! (a clear error or an explicit "no features / no label", never a panic or
//! a NaN feature).

use terra_eval::EvalError;
use terra_eval::sensors::{Unusable, slip_cycles, vibration_segments};
use terra_eval::{torque, vibration};
use terra_log::{BehaviorState, sample::rover_log};
use terra_report::output::OutputDir;
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn small_extractor() -> Result<VibrationFeatures, terra_signal::SignalError> {
    VibrationFeatures::new(VibrationFeatureConfig {
        sample_rate_hz: 8000.0,
        segment_len: 8000,
        nfft: 256,
        min_freq_hz: 0.0,
        max_freq_hz: 3000.0,
    })
}

#[test]
fn silent_and_missing_vibration_are_reported() -> TestResult {
    let mut log = rover_log(5.0);
    let extractor = small_extractor()?;
    if let Some(terra_log::VibrationSamples::Memory(v)) =
        log.vibration.as_mut().map(|v| &mut v.samples)
    {
        v[..8000].iter_mut().for_each(|s| *s = 0);
    }
    let segs = vibration_segments(&log, &extractor, 8000)?.ok_or("no vibration")?;
    assert_eq!(segs.len(), 5);
    assert_eq!(segs[0].features.as_ref().err(), Some(&Unusable::Silent));
    for s in &segs[1..] {
        let f = s.features.as_ref().map_err(|e| format!("{e:?}"))?;
        assert!(f.iter().all(|v| v.is_finite()));
    }
    log.vibration = None;
    assert!(vibration_segments(&log, &extractor, 8000)?.is_none());
    Ok(())
}

#[test]
fn slip_cycles_too_few_samples_and_none_at_all() -> TestResult {
    let mut log = rover_log(40.0);
    let cycles = slip_cycles(&log).ok_or("no streams")?;
    assert!(!cycles.is_empty());
    assert!(cycles.iter().all(|c| c.features.is_ok()));
    // Drop the torque samples of the first spin state: too few samples.
    let spin = cycles[0].clone();
    if let Some(t) = log.torque.as_mut() {
        t.retain(|s| s.t < spin.start || s.t > spin.end);
    }
    let cycles = slip_cycles(&log).ok_or("no streams")?;
    assert!(matches!(cycles[0].features, Err(Unusable::Signal(_))));
    // A NaN torque sample in the second spin state: reported, not a NaN feature.
    let second = cycles[1].clone();
    if let Some(t) = log.torque.as_mut() {
        for s in t
            .iter_mut()
            .filter(|s| s.t > second.used_from && s.t < second.end)
        {
            s.torque_nm = f64::NAN;
        }
    }
    let cycles = slip_cycles(&log).ok_or("no streams")?;
    assert!(matches!(cycles[1].features, Err(Unusable::Signal(_))));
    assert!(cycles[2..].iter().all(|c| {
        c.features
            .as_ref()
            .is_ok_and(|f| f.to_array().iter().all(|v| v.is_finite()))
    }));
    // A traverse with no slip cycles: an empty list, not an error.
    if let Some(b) = log.behavior.as_mut() {
        for s in b.iter_mut() {
            s.state = BehaviorState::Drive;
        }
    }
    assert!(slip_cycles(&log).ok_or("no streams")?.is_empty());
    log.torque = None;
    assert!(slip_cycles(&log).is_none());
    Ok(())
}

#[test]
fn tiny_vibration_experiment_writes_everything() -> TestResult {
    let dir = tempfile::tempdir()?;
    let mut out = OutputDir::create(dir.path())?;
    let report = vibration::run(&vibration::VibrationConfig::tiny(), &mut out)?;
    for f in [
        "vibration.json",
        "vibration.md",
        "fig2-4_roc.png",
        "fig2-4_classified_vs_confidence.png",
        "fig2-5_pca.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    assert!(!report.runs.is_empty());
    for run in &report.runs {
        assert!(run.scored > 0);
        assert!((0.0..=1.0).contains(&run.accuracy_all_classified));
        for c in &run.per_class {
            assert!((0.0..=1.0).contains(&c.auc));
        }
    }
    let json = std::fs::read_to_string(dir.path().join("vibration.json"))?;
    assert!(!json.contains("NaN") && !json.contains("null,\n      \"auc\""));
    let md = vibration::markdown(&report);
    assert!(md.contains("92.0 %"), "thesis number beside ours");
    Ok(())
}

#[test]
fn tiny_torque_experiment_is_deterministic() -> TestResult {
    let mut texts = Vec::new();
    for _ in 0..2 {
        let dir = tempfile::tempdir()?;
        let mut out = OutputDir::create(dir.path())?;
        let report = torque::run(&torque::TorqueConfig::tiny(), &mut out)?;
        assert_eq!(report.behaviors.len(), 2);
        for f in [
            "torque-clustering.json",
            "torque-clustering.md",
            "fig2-6_torque_driving.png",
            "fig2-7_torque_slip.png",
        ] {
            assert!(dir.path().join(f).is_file(), "{f} missing");
        }
        for b in &report.behaviors {
            for row in &b.rows {
                if let Some(m) = row.mean {
                    assert!((0.0..=1.0).contains(&m));
                }
            }
            // Each accuracy is a count of labelled cycles over the labelled
            // cycles of its traverse, and each row of Table 2-2 summarises
            // exactly the traverses' accuracies for its k.
            for t in &b.traverses {
                let n: usize = t.labelled_per_class.iter().sum();
                for a in t.accuracy.iter().flatten() {
                    let correct = a * n as f64;
                    assert!((correct - correct.round()).abs() < 1e-9, "{a} of {n}");
                }
            }
            for (j, row) in b.rows.iter().enumerate() {
                let acc: Vec<f64> = b.traverses.iter().filter_map(|t| t.accuracy[j]).collect();
                assert_eq!(row.traverses, acc.len());
                assert_eq!(
                    row.perfect_traverses,
                    acc.iter().filter(|&&a| a >= 1.0).count()
                );
                if let Some(m) = row.mean {
                    let want = acc.iter().sum::<f64>() / acc.len() as f64;
                    assert!((m - want).abs() < 1e-12, "k = {}: {m} vs {want}", row.k);
                }
            }
        }
        texts.push(std::fs::read_to_string(
            dir.path().join("torque-clustering.json"),
        )?);
    }
    assert_eq!(texts[0], texts[1]);
    Ok(())
}

#[test]
fn bad_configuration_is_an_error() -> TestResult {
    // Keep the folder alive for the whole test: the runs must fail on
    // their configuration, not because the output folder vanished.
    let dir = tempfile::tempdir()?;
    let mut out = OutputDir::create(dir.path())?;
    let cfg = vibration::VibrationConfig {
        traverses: 1,
        ..vibration::VibrationConfig::tiny()
    };
    let err = vibration::run(&cfg, &mut out)
        .err()
        .ok_or("1 traverse accepted")?;
    assert!(matches!(err, EvalError::Config(_)), "{err}");
    assert!(err.to_string().contains("at least 2 traverses"), "{err}");
    let cfg = torque::TorqueConfig {
        clusters: vec![0],
        ..torque::TorqueConfig::tiny()
    };
    let err = torque::run(&cfg, &mut out)
        .err()
        .ok_or("0 clusters accepted")?;
    assert!(matches!(err, EvalError::Config(_)), "{err}");
    assert!(err.to_string().contains("cluster counts"), "{err}");
    // Nothing was written for either.
    assert!(out.written().is_empty(), "{:?}", out.written());
    Ok(())
}
