//! Killed runs never leave a believable half result (issue 16): `simulate`
//! and `run` are killed with SIGKILL at seeded random moments; after every
//! kill the output folder is either complete and identical to an
//! uninterrupted run's, or recognizably incomplete (a log without its
//! manifest, which `log info` calls incomplete; a run folder without
//! `run.json`); and re-running the same command over the leftovers gives
//! the uninterrupted run's bytes.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use terra_log::sample::folder_bytes;

use common::{BIN, TestResult, builtin_toml};

/// Kills per command.
const KILLS: usize = 10;

/// Run `args` to completion; its wall time.
fn complete(args: &[&str]) -> Result<Duration, Box<dyn std::error::Error>> {
    let t0 = Instant::now();
    let out = Command::new(BIN).args(args).output()?;
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(t0.elapsed())
}

/// Start `args` and SIGKILL it after `after` (or let it finish first).
/// Whether it was killed.
fn kill_after(args: &[&str], after: Duration) -> Result<bool, Box<dyn std::error::Error>> {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()?;
    let t0 = Instant::now();
    while t0.elapsed() < after {
        if child.try_wait()?.is_some() {
            return Ok(false);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // `Child::kill` sends SIGKILL on Unix: no handler, no cleanup.
    child.kill()?;
    child.wait()?;
    Ok(true)
}

/// Kill `args` (which write into `out`) [`KILLS`] times at seeded moments
/// within the uninterrupted run's duration, check the folder after each
/// kill with `check_killed`, then re-run once over the leftovers and
/// compare with `reference`. Returns how many starts were really killed.
fn kill_and_rerun(
    args: &[&str],
    out: &Path,
    reference: &[(String, Vec<u8>)],
    duration: Duration,
    seed: u64,
    check_killed: &dyn Fn(&Path) -> TestResult,
) -> Result<usize, Box<dyn std::error::Error>> {
    // The kill moments: SplitMix64 from a fixed seed.
    let mut moments = terra_core::splitmix::SplitMix64::new(seed);
    let mut killed = 0;
    for _ in 0..KILLS {
        let after = duration.mul_f64(0.05 + 0.9 * moments.uniform());
        if kill_after(args, after)? {
            killed += 1;
        }
        let now = folder_bytes(out);
        if now.as_slice() != reference {
            check_killed(out)?;
        }
    }
    complete(args)?;
    assert!(
        folder_bytes(out).as_slice() == reference,
        "{args:?}: re-running over a killed run's leftovers gave other bytes"
    );
    Ok(killed)
}

#[test]
fn killed_simulate_leaves_an_incomplete_log_and_a_rerun_completes_it() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let scenario = tmp.path().join("short.toml");
    // A short beach with smaller camera frames, so ten kills stay quick;
    // frames, WAV, streams and truth are all written.
    let text = builtin_toml("beach")
        .replace("distance_m = 10.0", "distance_m = 0.4")
        .replace(
            "enabled = true",
            "enabled = true\nstereo_width_px = 320\nstereo_height_px = 240",
        );
    std::fs::write(&scenario, text)?;
    let scenario = scenario.to_string_lossy().to_string();
    let reference_dir = tmp.path().join("reference");
    let reference_arg = reference_dir.to_string_lossy().to_string();
    let duration = complete(&[
        "simulate",
        "--scenario",
        &scenario,
        "--quiet",
        "--out",
        &reference_arg,
    ])?;
    let reference = folder_bytes(&reference_dir);
    assert!(reference.len() > 10, "{} files", reference.len());

    let out: PathBuf = tmp.path().join("killed");
    let out_arg = out.to_string_lossy().to_string();
    let args = [
        "simulate",
        "--scenario",
        &scenario,
        "--quiet",
        "--out",
        &out_arg,
    ];
    let check = |dir: &Path| -> TestResult {
        assert!(
            !dir.join("manifest.json").exists(),
            "a killed simulate left a manifest beside other bytes than a complete log's"
        );
        if dir.exists() && std::fs::read_dir(dir)?.next().is_some() {
            let info = Command::new(BIN).args(["log", "info"]).arg(dir).output()?;
            assert!(!info.status.success(), "log info read a killed log");
            let err = String::from_utf8_lossy(&info.stderr);
            assert!(err.contains("incomplete log"), "{err}");
        }
        Ok(())
    };
    let killed = kill_and_rerun(&args, &out, &reference, duration, 16, &check)?;
    assert!(
        killed >= KILLS / 2,
        "only {killed} of {KILLS} starts were killed"
    );
    Ok(())
}

#[test]
fn killed_run_leaves_no_run_json_and_a_rerun_completes_it() -> TestResult {
    let tmp = tempfile::tempdir()?;
    let reference_dir = tmp.path().join("reference");
    let reference_arg = reference_dir.to_string_lossy().to_string();
    let run = |out: &str| ["run", "--distance-m", "1", "--quiet", "--out", out].map(str::to_owned);
    let reference_args = run(&reference_arg);
    let refs: Vec<&str> = reference_args.iter().map(String::as_str).collect();
    let duration = complete(&refs)?;
    let reference = folder_bytes(&reference_dir);
    assert!(
        reference.iter().any(|(n, _)| n == "run.json"),
        "an uninterrupted run writes run.json"
    );

    let out = tmp.path().join("killed");
    let out_arg = out.to_string_lossy().to_string();
    let args_owned = run(&out_arg);
    let args: Vec<&str> = args_owned.iter().map(String::as_str).collect();
    let check = |dir: &Path| -> TestResult {
        assert!(
            !dir.join("run.json").exists(),
            "a killed run left run.json beside other bytes than a complete run's"
        );
        Ok(())
    };
    let killed = kill_and_rerun(&args, &out, &reference, duration, 17, &check)?;
    assert!(
        killed >= KILLS / 2,
        "only {killed} of {KILLS} starts were killed"
    );
    Ok(())
}
