//! Regressions found by the issue 16 corruption harness (crates/terra_fuzz).

use std::path::Path;

use terra_log::*;

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn written_sample() -> Result<tempfile::TempDir, Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    write_sensor_log(dir.path(), &sample::rover_log(2.0))?;
    Ok(dir)
}

fn edit(path: &Path, from: &str, to: &str) -> TestResult {
    let text = std::fs::read_to_string(path)?;
    assert!(text.contains(from), "{from} not in {}", path.display());
    std::fs::write(path, text.replacen(from, to, 1))?;
    Ok(())
}

/// A manifest whose rate or time span is corrupt used to give an error
/// naming only the stream file, though the bad value is in the manifest:
/// the error names both.
#[test]
fn rate_and_span_mismatches_name_the_manifest_too() -> TestResult {
    for (from, to) in [
        ("\"rate_hz\": 26.7", "\"rate_hz\": 9223372036854775808"),
        ("\"rate_hz\": 8000.0", "\"rate_hz\": 18446744073709551616"),
        ("\"end_s\": 2.0", "\"end_s\": 0.5"),
    ] {
        let dir = written_sample()?;
        let manifest = dir.path().join(MANIFEST_FILE);
        edit(&manifest, from, to)?;
        let err = read_sensor_log(dir.path())
            .err()
            .ok_or("corrupt manifest read")?;
        let shown = err.to_string();
        assert!(
            shown.contains(&manifest.display().to_string()),
            "{from} -> {to}: {shown}"
        );
    }
    Ok(())
}
