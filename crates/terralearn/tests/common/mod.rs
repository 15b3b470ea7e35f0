//! Helpers shared by the command-line tests (each test binary uses some).
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Result of a test that may fail with any error.
pub type TestResult = Result<(), Box<dyn std::error::Error>>;

/// The `terralearn` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_terralearn");

/// The TOML text of built-in scenario `name` (empty if there is none).
pub fn builtin_toml(name: &str) -> String {
    terra_sim::BUILTINS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("", |(_, t)| *t)
        .to_string()
}

/// Stdout of a command that must have succeeded; the failure message shows
/// its stderr.
pub fn success_stdout(out: &Output) -> Result<String, Box<dyn std::error::Error>> {
    assert!(
        out.status.success(),
        "stderr: {}\nstdout: {}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    Ok(String::from_utf8(out.stdout.clone())?)
}

/// Stderr of a command that must have failed; the failure message shows
/// its stdout.
pub fn failure_stderr(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "the command succeeded; stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A command that must have failed with `needle` in its stderr.
pub fn assert_fails_with(out: &Output, needle: &str) {
    let err = failure_stderr(out);
    assert!(err.contains(needle), "stderr lacks {needle:?}: {err}");
}

/// `terralearn features KIND --in INPUT [EXTRA...] --out OUT`.
pub fn features(
    kind: &str,
    input: &Path,
    out: &Path,
    extra: &[&std::ffi::OsStr],
) -> std::io::Result<Output> {
    Command::new(BIN)
        .args(["features", kind, "--in"])
        .arg(input)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
}
