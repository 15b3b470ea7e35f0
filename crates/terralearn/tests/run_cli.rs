//! `terralearn run` end to end on a tiny Mars traverse (1.5 m, 160 x 120
//! stereo frames): in memory, from a recorded log, bad inputs, re-runs;
//! and `terralearn experiment learning-system --tiny`.

mod common;
use common::{BIN, TestResult, builtin_toml};

use std::path::Path;
use std::process::{Command, Output};

/// The built-in mars scenario, 1.5 m long with the drift from 0.8 m and
/// small stereo frames.
fn tiny_mars_toml() -> String {
    let mars = builtin_toml("mars");
    let t = mars
        .replace("distance_m = 10.0", "distance_m = 1.5")
        .replace("first_at_m = 6.0", "first_at_m = 0.8")
        .replace(
            "enabled = true",
            "enabled = true\nstereo_width_px = 160\nstereo_height_px = 120",
        );
    assert!(t.contains("distance_m = 1.5") && t.contains("stereo_width_px"));
    t
}

fn run(args: &[&str], extra: &[&Path]) -> std::io::Result<Output> {
    let mut c = Command::new(BIN);
    c.args(args);
    for p in extra {
        c.arg(p);
    }
    c.output()
}

fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "stderr: {}\nstdout: {}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
}

/// Fails with a message, no panic.
fn assert_clean_failure(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "should fail: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("error:") && err.contains(needle), "{err}");
}

#[test]
fn run_writes_images_map_data_summary_and_reruns_cleanly() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let scenario = tmp.path().join("tiny.toml");
    std::fs::write(&scenario, tiny_mars_toml())?;
    let dir = tmp.path().join("out");
    let args = ["run", "--quiet", "--every", "2", "--scenario"];
    let out = run(&args, &[&scenario, Path::new("--out"), &dir])?;
    assert_ok(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("wrote") && stdout.contains(&dir.display().to_string()),
        "{stdout}"
    );
    for f in [
        "frames/frame_0000_plan.png",
        "frames/frame_0000_3d.png",
        "frames/frame_0010_plan.png",
        "final/plan.png",
        "final/3d.png",
        "final/map/map.json",
        "final/map/dpw.npy",
        "map_scores.png",
        "summary.md",
        "summary.json",
        "run.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    assert!(!dir.join(".run-in-progress").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
    let o = &summary["outcome"];
    assert!(o["frames_total"].as_u64().is_some_and(|n| n > 10), "{o}");
    assert!(o["distance_m"].as_f64().is_some_and(|d| d > 1.0));
    // A simulation has truth: the map was scored along the traverse.
    assert!(
        o["series"]["points"]
            .as_array()
            .is_some_and(|p| !p.is_empty())
    );
    assert!(o["final_score"]["quality"]["allowed_share_below"].is_number());
    assert!(o["final_score"]["quality"]["oracle"]["cells"].is_number());
    let md = std::fs::read_to_string(dir.join("summary.md"))?;
    assert!(
        md.contains("How right the map was") && md.contains("Fig. 5-12"),
        "{md}"
    );
    let first = std::fs::read(dir.join("summary.json"))?;

    // Re-run into the same folder: a stale file of the old run is gone,
    // the results are byte-identical (same scenario and seed).
    std::fs::write(dir.join("frames/frame_9999_plan.png"), b"stale")?;
    let args2 = ["run", "--quiet", "--every", "0", "--scenario"];
    let out = run(&args2, &[&scenario, Path::new("--out"), &dir])?;
    assert_ok(&out);
    assert!(!dir.join("frames/frame_9999_plan.png").exists());
    assert!(
        !dir.join("frames/frame_0010_plan.png").exists(),
        "--every 0"
    );
    assert!(dir.join("run.json").is_file());
    let second: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
    let first: serde_json::Value = serde_json::from_slice(&first)?;
    assert_eq!(first["outcome"]["series"], second["outcome"]["series"]);
    assert_eq!(first["outcome"]["learner"], second["outcome"]["learner"]);
    Ok(())
}

#[test]
fn run_seeds_writes_a_table_with_intervals() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let scenario = tmp.path().join("tiny.toml");
    std::fs::write(&scenario, tiny_mars_toml())?;
    let dir = tmp.path().join("seeds");
    let out = run(
        &[
            "run",
            "--quiet",
            "--seeds",
            "2",
            "--seed",
            "3",
            "--scenario",
        ],
        &[&scenario, Path::new("--out"), &dir],
    )?;
    assert_ok(&out);
    for f in ["seeds.md", "seeds.json", "seeds.png", "run.json"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let md = std::fs::read_to_string(dir.join("seeds.md"))?;
    assert!(
        md.contains("| **learned map** |") && md.contains("oracle"),
        "{md}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("seeds.json"))?)?;
    assert_eq!(j["seeds"], serde_json::json!([3, 4]));
    assert_eq!(j["runs"].as_array().map(Vec::len), Some(2));
    // Two scored seeds give an interval; always E never claims anything.
    let st = &j["stats"][0];
    assert_eq!(st["scored_seeds"], 2);
    assert!(st["ours"]["informativeness"]["mean_ci"].is_array(), "{st}");
    assert_eq!(st["always_e"]["informativeness"]["mean"], 0.0);
    Ok(())
}

#[test]
fn run_replays_a_recorded_log_with_truth() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let scenario = tmp.path().join("tiny.toml");
    std::fs::write(&scenario, tiny_mars_toml())?;
    let log = tmp.path().join("log");
    let out = run(
        &["simulate", "--quiet", "--seed", "2", "--scenario"],
        &[&scenario, Path::new("--out"), &log],
    )?;
    assert_ok(&out);
    let dir = tmp.path().join("replay");
    let out = run(
        &["run", "--quiet", "--log"],
        &[&log, Path::new("--out"), &dir],
    )?;
    assert_ok(&out);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
    assert_eq!(summary["input"]["kind"], "log");
    assert_eq!(summary["input"]["seed"], 2);
    assert!(
        summary["outcome"]["final_score"].is_object(),
        "truth/ is scored"
    );
    assert!(dir.join("final/plan.png").is_file() && dir.join("run.json").is_file());

    // Without truth/ the run still works and says it is not scored.
    std::fs::remove_dir_all(log.join("truth"))?;
    let dir2 = tmp.path().join("replay-no-truth");
    let out = run(
        &["run", "--quiet", "--log"],
        &[&log, Path::new("--out"), &dir2],
    )?;
    assert_ok(&out);
    let md = std::fs::read_to_string(dir2.join("summary.md"))?;
    assert!(md.contains("Not scored"), "{md}");

    // A dropped frame is reported, not fatal (frame 5: one the learner
    // uses, one pair in five).
    std::fs::remove_file(log.join("stereo").join("000005_left.png"))?;
    let dir3 = tmp.path().join("replay-dropped");
    let out = run(
        &["run", "--quiet", "--log"],
        &[&log, Path::new("--out"), &dir3],
    )?;
    assert_ok(&out);
    let md = std::fs::read_to_string(dir3.join("summary.md"))?;
    assert!(md.contains("dropped"), "{md}");
    Ok(())
}

#[test]
fn bad_inputs_fail_with_a_message_not_a_panic() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let missing = tmp.path().join("no-such-log");
    let out = run(&["run", "--quiet", "--log"], &[&missing])?;
    assert_clean_failure(&out, "no such folder");

    // A log folder whose manifest is not JSON.
    let corrupt = tmp.path().join("corrupt");
    std::fs::create_dir_all(&corrupt)?;
    std::fs::write(corrupt.join("manifest.json"), b"{ not json")?;
    let out = run(
        &["run", "--quiet", "--log"],
        &[&corrupt, Path::new("--out"), &tmp.path().join("o1")],
    )?;
    assert_clean_failure(&out, "manifest.json");
    assert!(
        !tmp.path().join("o1").exists(),
        "no output folder for bad input"
    );

    let out = run(
        &["run", "--quiet", "--scenario", "moon", "--out"],
        &[&tmp.path().join("o2")],
    )?;
    assert_clean_failure(&out, "moon");

    let out = run(&["run", "--quiet", "--distance-m=-3"], &[])?;
    assert_clean_failure(&out, "--distance-m");

    // Nonsense --seeds, --distance-m, --every: an error before any output.
    let o3 = tmp.path().join("o3");
    for (args, needle) in [
        (&["--seeds", "1"][..], "--seeds"),
        (&["--seeds", "0"][..], "--seeds"),
        (&["--seeds", "many"][..], "--seeds"),
        (&["--seeds", "3", "--distance-m", "0"][..], "--distance-m"),
        (&["--seeds", "3", "--distance-m", "nan"][..], "--distance-m"),
        (&["--seeds", "3", "--scenario", "mars,moon"][..], "moon"),
        (&["--seeds", "3", "--scenario", ","][..], "--scenario"),
        (&["--every=-2"][..], "--every"),
        (&["--every", "often"][..], "--every"),
        (&["--reclassify", "sometimes"][..], "--reclassify"),
        (&["--faults", "1.5"][..], "--faults"),
        (&["--faults", "no-such-faults.toml"][..], "--faults"),
        (&["--fault", "bogus=0.1"][..], "bogus"),
        (&["--fault", "stereo_drop"][..], "KIND=SHARE"),
        (
            &["--faults", "0.1", "--fault", "torque_gap=-1"][..],
            "torque_gap",
        ),
        (&["--fault-sweep", "0,2"][..], "fault sweep"),
        (&["--fault-sweep", "0,x"][..], "--fault-sweep"),
    ] {
        let mut a = vec!["run", "--quiet"];
        a.extend_from_slice(args);
        a.push("--out");
        let out = run(&a, &[&o3])?;
        assert_clean_failure(&out, needle);
        assert!(!o3.exists(), "{args:?}: no output folder for bad input");
    }

    // A non-empty folder that is not a run folder is refused, untouched.
    let foreign = tmp.path().join("foreign");
    std::fs::create_dir_all(&foreign)?;
    std::fs::write(foreign.join("notes.txt"), b"mine")?;
    let scenario = tmp.path().join("tiny.toml");
    std::fs::write(&scenario, tiny_mars_toml())?;
    let out = run(
        &["run", "--quiet", "--scenario"],
        &[&scenario, Path::new("--out"), &foreign],
    )?;
    assert_clean_failure(&out, "not empty");
    assert!(foreign.join("notes.txt").is_file());
    Ok(())
}

#[test]
fn run_with_faults_counts_them() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let scenario = tmp.path().join("tiny.toml");
    std::fs::write(&scenario, tiny_mars_toml())?;
    let faults = tmp.path().join("faults.toml");
    std::fs::write(&faults, "stereo_drop = 0.3\nout_of_order = 0.2\n")?;
    let dir = tmp.path().join("out");
    let out = run(
        &[
            "run",
            "--quiet",
            "--every",
            "0",
            "--fault",
            "blank_range=0.2",
            "--faults",
        ],
        &[
            &faults,
            Path::new("--scenario"),
            &scenario,
            Path::new("--out"),
            &dir,
        ],
    )?;
    assert_ok(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "faults:",
        "stereo_drop:",
        "blank_range:",
        "put back in order",
    ] {
        assert!(stdout.contains(needle), "no {needle:?} in\n{stdout}");
    }
    let run_json = std::fs::read_to_string(dir.join("run.json"))?;
    assert!(run_json.contains("\"blank_range\": 0.2"), "{run_json}");
    Ok(())
}

#[test]
fn experiment_learning_system_tiny_writes_figures_and_table() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let out = run(
        &[
            "experiment",
            "learning-system",
            "--tiny",
            "--quiet",
            "--out",
        ],
        &[tmp.path()],
    )?;
    assert_ok(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("| 5-12 | 5 | 0.13 |"), "{stdout}");
    for f in [
        "learning-system.json",
        "learning-system.md",
        "fig5-12a_3d.png",
        "fig5-12b_plan.png",
        "final_plan.png",
        "map_scores.png",
    ] {
        assert!(tmp.path().join(f).is_file(), "{f} missing");
    }
    Ok(())
}
