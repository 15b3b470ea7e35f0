//! `terralearn features color|texture|geometry` on PNG and `.npy` files.

mod common;
use common::{TestResult, assert_fails_with};

use ndarray::{Array1, Array2, Array3};
use ndarray_npy::{read_npy, write_npy};

/// `terralearn features KIND --in INPUT --out OUT [--per-patch]`.
fn run(
    kind: &str,
    input: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> std::io::Result<std::process::Output> {
    let extra: Vec<&std::ffi::OsStr> = extra.iter().map(|e| e.as_ref()).collect();
    common::features(kind, input, out, &extra)
}

#[test]
fn color_of_red_png() -> TestResult {
    let dir = tempfile::tempdir()?;
    let png = dir.path().join("red.png");
    image::RgbImage::from_pixel(4, 3, image::Rgb([255, 0, 0])).save(&png)?;
    let out = dir.path().join("color.npy");
    let o = run("color", &png, &out, &[])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f: Array3<f32> = read_npy(&out)?;
    assert_eq!(f.dim(), (3, 4, 4));
    for px in f
        .outer_iter()
        .flat_map(|r| r.outer_iter().map(|p| p.to_vec()).collect::<Vec<_>>())
    {
        assert_eq!(px, vec![0.0, 1.0, 1.0, 1.0]);
    }
    Ok(())
}

#[test]
fn sixteen_bit_png_is_scaled_and_grayscale_is_refused_for_color() -> TestResult {
    let dir = tempfile::tempdir()?;
    let png16 = dir.path().join("green16.png");
    let img: image::ImageBuffer<image::Rgb<u16>, Vec<u16>> =
        image::ImageBuffer::from_pixel(2, 2, image::Rgb([0, 32768, 0]));
    img.save(&png16)?;
    let out = dir.path().join("c.npy");
    let o = run("color", &png16, &out, &[])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f: Array3<f32> = read_npy(&out)?;
    assert!((f[[0, 0, 0]] - 0.866_025_4).abs() < 1e-5 && (f[[0, 0, 1]] + 0.5).abs() < 1e-5);
    assert!((f[[1, 1, 3]] - 32768.0 / 65535.0).abs() < 1e-6);

    let gray = dir.path().join("gray.png");
    image::GrayImage::from_pixel(8, 8, image::Luma([100])).save(&gray)?;
    let o = run("color", &gray, &out, &[])?;
    assert_fails_with(&o, "grayscale");
    // Texture accepts a grayscale PNG as the gray image of eq. 3-1: constant -> zero texture.
    let tex = dir.path().join("t.npy");
    let o = run("texture", &gray, &tex, &[])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: Array3<f32> = read_npy(&tex)?;
    assert_eq!(t.dim(), (8, 8, 9));
    assert!(t.iter().all(|&v| v == 0.0));
    Ok(())
}

#[test]
fn texture_of_npy_ramp_and_bad_npy_values() -> TestResult {
    let dir = tempfile::tempdir()?;
    let ramp = Array3::from_shape_fn((64, 64, 3), |(_, c, _)| c as f32 / 64.0);
    let input = dir.path().join("ramp.npy");
    write_npy(&input, &ramp)?;
    let out = dir.path().join("t.npy");
    let o = run("texture", &input, &out, &[])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: Array3<f32> = read_npy(&out)?;
    assert_eq!(t.dim(), (64, 64, 9));
    // fh1 = one gray step per pixel (eq. 3-1 weights sum to 0.9999).
    assert!((t[[32, 32, 6]] - 1.0 / 64.0).abs() < 1e-4);

    let mut bad = ramp.clone();
    bad[[3, 5, 1]] = f32::NAN;
    write_npy(&input, &bad)?;
    let o = run("texture", &input, &out, &[])?;
    assert_fails_with(&o, "row 3, column 5");

    let two_channels = Array3::<f32>::zeros((4, 4, 2));
    write_npy(&input, &two_channels)?;
    let o = run("color", &input, &out, &[])?;
    assert_fails_with(&o, "x 3");
    Ok(())
}

#[test]
fn geometry_of_points_and_per_patch_table() -> TestResult {
    let dir = tempfile::tempdir()?;
    // A plane rising 1 m per m forward (z down): slope pi/4.
    let plane = Array2::from_shape_fn((12, 3), |(k, j)| {
        let x = (k % 4) as f64 * 0.04;
        let y = (k / 4) as f64 * 0.05;
        [x, y, -x][j]
    });
    let input = dir.path().join("plane.npy");
    write_npy(&input, &plane)?;
    let out = dir.path().join("g.npy");
    let o = run("geometry", &input, &out, &[])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g: Array1<f64> = read_npy(&out)?;
    assert_eq!(g.len(), 4);
    assert!((g[0] - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
    assert_eq!(g[1], 0.0);

    // Too few points: a clear error.
    write_npy(&input, &Array2::<f64>::zeros((2, 3)))?;
    let o = run("geometry", &input, &out, &[])?;
    assert_fails_with(&o, "at least 3 points");

    // Per patch: 3 points in patch (0, 0), 1 in patch (2, 0), a NaN point dropped.
    let pts = Array2::from_shape_vec(
        (5, 3),
        vec![
            0.01,
            0.01,
            0.0,
            0.1,
            0.01,
            0.0,
            0.01,
            0.1,
            0.0,
            0.45,
            0.05,
            0.0,
            f64::NAN,
            0.0,
            0.0,
        ],
    )?;
    write_npy(&input, &pts)?;
    let o = run("geometry", &input, &out, &["--per-patch"])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("dropped 1 points"));
    let table: Array2<f64> = read_npy(&out)?;
    assert_eq!(table.dim(), (2, 8));
    assert_eq!(table.row(0).to_vec()[..4], [0.0, 0.0, 3.0, 1.0]);
    assert_eq!(
        table.row(1).to_vec(),
        vec![2.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    );

    // No valid points at all: an explicit empty table.
    write_npy(&input, &Array2::from_elem((3, 3), f64::NAN))?;
    let o = run("geometry", &input, &out, &["--per-patch"])?;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("empty table"));
    let table: Array2<f64> = read_npy(&out)?;
    assert_eq!(table.dim(), (0, 8));
    Ok(())
}
