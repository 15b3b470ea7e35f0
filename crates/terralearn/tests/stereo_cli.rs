//! `terralearn stereo` on terra_vision's real-image fixture (a half-size
//! crop of Middlebury 2014 Motorcycle): disparity, range, preview and
//! scores; bad input gives errors naming it.

use std::path::PathBuf;
use std::process::Command;

use ndarray::{Array2, Array3};
use ndarray_npy::read_npy;

fn terralearn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_terralearn"))
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../terra_vision/tests/fixtures/middlebury-motorcycle-half")
        .join(name)
}

#[test]
fn stereo_writes_disparity_range_and_preview() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let (out, range, png) = (
        dir.path().join("d.npy"),
        dir.path().join("sub/range.npy"),
        dir.path().join("d.png"),
    );
    let output = terralearn()
        .args(["stereo", "--left"])
        .arg(fixture("left.png"))
        .arg("--right")
        .arg(fixture("right.png"))
        .args(["--max-disparity", "32", "--out"])
        .arg(&out)
        .arg("--range")
        .arg(&range)
        .args(["--fx", "500", "--baseline-m", "0.2", "--png"])
        .arg(&png)
        .output()?;
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let d: Array2<f32> = read_npy(&out)?;
    assert_eq!(d.dim(), (192, 256));
    let valid = d.iter().filter(|v| v.is_finite()).count();
    assert!(valid > 192 * 256 / 2, "{valid}");
    assert!(d.iter().all(|v| v.is_nan() || (0.0..32.0).contains(v)));
    let r: Array3<f32> = read_npy(&range)?;
    assert_eq!(r.dim(), (192, 256, 3));
    // z = fx b / d where there is a disparity > 0.
    for ((row, col), &disp) in d.indexed_iter() {
        if disp > 0.0 {
            let z = r[(row, col, 2)];
            assert!((z - 100.0 / disp).abs() < 1e-3 * z, "{z} {disp}");
        }
    }
    assert!(std::fs::metadata(&png)?.len() > 1000);
    Ok(())
}

#[test]
fn stereo_bad_input_names_the_problem() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("d.npy");
    let run = |extra: &[&str], right: PathBuf| -> Result<String, Box<dyn std::error::Error>> {
        let output = terralearn()
            .args(["stereo", "--left"])
            .arg(fixture("left.png"))
            .arg("--right")
            .arg(right)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()?;
        assert!(!output.status.success());
        Ok(String::from_utf8_lossy(&output.stderr).into_owned())
    };
    let e = run(&[], fixture("missing.png"))?;
    assert!(e.contains("missing.png"), "{e}");
    let e = run(&["--max-disparity", "256"], fixture("right.png"))?;
    assert!(e.contains("max_disparity") && e.contains("width"), "{e}");
    let e = run(&["--max-disparity", "20"], fixture("right.png"))?;
    assert!(e.contains("multiple of 16"), "{e}");
    let e = run(
        &["--range", "r.npy", "--fx", "inf", "--baseline-m", "0.2"],
        fixture("right.png"),
    )?;
    assert!(e.contains("fx_px"), "{e}");
    let e = run(&["--range", "r.npy"], fixture("right.png"))?;
    assert!(e.contains("--fx"), "{e}");
    Ok(())
}
