//! `terralearn experiment` end to end on tiny data sets.

mod common;
use common::{BIN, TestResult, failure_stderr};

use std::process::Command;

#[test]
fn experiment_all_tiny_writes_tables_and_figures() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let out = Command::new(BIN)
        .args(["experiment", "all", "--tiny", "--quiet", "--out"])
        .arg(tmp.path())
        .output()?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Ours beside the thesis's, printed.
    assert!(stdout.contains("| confidence with 50 % classified | 92.0 % |"));
    assert!(stdout.contains("Stop and Spin, thesis"));
    for f in [
        "vibration/vibration.json",
        "vibration/vibration.md",
        "vibration/fig2-4_roc.png",
        "vibration/fig2-4_classified_vs_confidence.png",
        "vibration/fig2-5_pca.png",
        "torque-clustering/torque-clustering.json",
        "torque-clustering/torque-clustering.md",
        "torque-clustering/fig2-6_torque_driving.png",
        "torque-clustering/fig2-7_torque_slip.png",
    ] {
        assert!(tmp.path().join(f).is_file(), "{f} missing");
    }
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
        tmp.path().join("vibration/vibration.json"),
    )?)?;
    assert!(json["runs"][0]["scored"].as_u64().is_some_and(|n| n > 0));
    Ok(())
}

#[test]
fn experiment_reports_bad_settings() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let out = Command::new(BIN)
        .args(["experiment", "vibration", "--quiet", "--scenario-typo"])
        .output()?;
    assert!(!out.status.success());
    let out = Command::new(BIN)
        .args([
            "experiment",
            "torque-clustering",
            "--tiny",
            "--quiet",
            "--distance-m=-1",
            "--out",
        ])
        .arg(tmp.path())
        .output()?;
    let stderr = failure_stderr(&out);
    assert!(
        stderr.starts_with("error: experiment torque-clustering"),
        "{stderr}"
    );
    Ok(())
}
