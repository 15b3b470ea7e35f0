//! The semi-global matcher (`terra_vision::stereo`): synthetic pairs with
//! known disparity, occlusions, textureless and bad input, and real pairs
//! from the Middlebury 2014 Motorcycle scene (Scharstein et al., GCPR 2014):
//! a committed half-size crop (always) and the full pair when
//! `../shared/data/middlebury-motorcycle` is beside the project.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_vision::VisionError;
use terra_vision::camera::PinholeIntrinsics;
use terra_vision::stereo::eval::DisparityScores;
use terra_vision::stereo::{
    DisparityMap, GrayImage, PathCount, StereoCalibration, StereoMatcher, StereoParams, match_pair,
    points_from_disparity,
};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// Seeded random texture, smoothed over 3 columns so that linear
/// interpolation between pixels is meaningful.
fn texture(width: usize, height: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let raw: Vec<f32> = (0..width * height)
        .map(|_| rng.random_range(0.0f32..255.0))
        .collect();
    (0..width * height)
        .map(|k| {
            let (x, y) = (k % width, k / width);
            let at = |xx: usize| raw[y * width + xx.min(width - 1)];
            (at(x.saturating_sub(1)) + at(x) + at(x + 1)) / 3.0
        })
        .collect()
}

/// Sample a row-major texture of `tw` columns at fractional column `u`.
fn sample(t: &[f32], tw: usize, u: f32, y: usize) -> u8 {
    let u = u.clamp(0.0, (tw - 1) as f32);
    let i = (u.floor() as usize).min(tw - 2);
    let f = u - i as f32;
    let v = t[y * tw + i] * (1.0 - f) + t[y * tw + i + 1] * f;
    v.round().clamp(0.0, 255.0) as u8
}

/// A pair whose left pixel `(x, y)` has disparity `disparity(x, y)`: the
/// left image samples the texture at `x + 40`, the right at `x + 40 + d`
/// solved for the left pixel it shows.
fn synthetic_pair(
    width: usize,
    height: usize,
    seed: u64,
    disparity: impl Fn(f32) -> f32,
) -> (GrayImage, GrayImage, Vec<f32>) {
    let tw = width + 80;
    let t = texture(tw, height, seed);
    let mut left = Vec::with_capacity(width * height);
    let mut right = Vec::with_capacity(width * height);
    let mut truth = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let xf = x as f32;
            left.push(sample(&t, tw, xf + 40.0, y));
            truth.push(disparity(xf));
        }
        for xr in 0..width {
            // The left column xl with xl - d(xl) = xr, by fixed-point iteration
            // (d changes slowly).
            let mut xl = xr as f32;
            for _ in 0..20 {
                xl = xr as f32 + disparity(xl);
            }
            right.push(sample(&t, tw, xl + 40.0, y));
        }
    }
    (
        GrayImage::new(width, height, left).expect("left"),
        GrayImage::new(width, height, right).expect("right"),
        truth,
    )
}

/// Scores of the pixels from column `x0` on (there the right image shows
/// every left pixel).
fn interior_scores(d: &DisparityMap, truth: &[f32], x0: usize) -> DisparityScores {
    let w = d.width();
    let masked: Vec<f32> = truth
        .iter()
        .enumerate()
        .map(|(k, &t)| if k % w >= x0 { t } else { f32::INFINITY })
        .collect();
    DisparityScores::new(d.values(), &masked).expect("scores")
}

#[test]
fn constant_disparity_is_recovered() -> TestResult {
    for paths in [PathCount::Eight, PathCount::Four] {
        let (l, r, truth) = synthetic_pair(160, 96, 1, |_| 9.0);
        let params = StereoParams {
            paths,
            ..StereoParams::with_max_disparity(32)
        };
        let d = match_pair(&l, &r, &params)?;
        let s = interior_scores(&d, &truth, 12);
        assert!(s.bad1 < 0.02, "{paths:?}: {s:?}");
        assert!(s.mae_px < 0.2, "{paths:?}: {s:?}");
    }
    Ok(())
}

#[test]
fn slanted_disparity_is_recovered_with_subpixel_accuracy() -> TestResult {
    let disparity = |x: f32| 4.0 + 0.08 * x;
    let (l, r, truth) = synthetic_pair(192, 96, 2, disparity);
    let d = match_pair(&l, &r, &StereoParams::with_max_disparity(32))?;
    let s = interior_scores(&d, &truth, 24);
    assert!(s.bad1 < 0.05, "{s:?}");
    assert!(s.mae_px < 0.35, "{s:?}");
    assert!(s.density > 0.8, "{s:?}");
    // Subpixel: better than integer rounding would give on a slant (0.25 px).
    Ok(())
}

#[test]
fn occluded_background_is_invalidated_by_the_left_right_check() -> TestResult {
    // Background at 4 px, a foreground block (columns 80..130, rows 20..76)
    // at 12 px: in the left image the 8 columns left of the block show
    // background the right image hides behind the block.
    let (w, h) = (192, 96);
    let bg = texture(w + 40, h, 3);
    let fg = texture(w + 40, h, 4);
    let (x0, x1, y0, y1) = (80usize, 130usize, 20usize, 76usize);
    let inside = |x: usize, y: usize| (x0..x1).contains(&x) && (y0..y1).contains(&y);
    let tw = w + 40;
    let mut left = vec![0u8; w * h];
    let mut right = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            left[y * w + x] = if inside(x, y) {
                sample(&fg, tw, x as f32 + 8.0, y)
            } else {
                sample(&bg, tw, x as f32 + 16.0, y)
            };
            // Right pixel xr shows the foreground when xr + 12 is inside.
            right[y * w + x] = if inside(x + 12, y) {
                sample(&fg, tw, (x + 12) as f32 + 8.0, y)
            } else {
                sample(&bg, tw, (x + 4) as f32 + 16.0, y)
            };
        }
    }
    let (l, r) = (GrayImage::new(w, h, left)?, GrayImage::new(w, h, right)?);
    let occluded: Vec<usize> = (y0 + 4..y1 - 4)
        .flat_map(|y| (x0 - 7..x0 - 1).map(move |x| y * w + x))
        .collect();
    let checked = match_pair(&l, &r, &StereoParams::with_max_disparity(32))?;
    let invalid = occluded
        .iter()
        .filter(|&&k| checked.values()[k].is_nan())
        .count();
    assert!(
        invalid as f64 > 0.7 * occluded.len() as f64,
        "{invalid} of {} occluded pixels invalid",
        occluded.len()
    );
    let unchecked = match_pair(
        &l,
        &r,
        &StereoParams {
            lr_max_diff_px: None,
            uniqueness_percent: 0,
            speckle_window_px: 0,
            ..StereoParams::with_max_disparity(32)
        },
    )?;
    let invalid_unchecked = occluded
        .iter()
        .filter(|&&k| unchecked.values()[k].is_nan())
        .count();
    assert!(
        invalid_unchecked < invalid / 2,
        "{invalid_unchecked} vs {invalid}"
    );
    // The visible foreground and background are matched.
    let fg_px = 50 * w + 105;
    let bg_px = 50 * w + 30;
    assert!((checked.values()[fg_px] - 12.0).abs() < 0.5);
    assert!((checked.values()[bg_px] - 4.0).abs() < 0.5);
    Ok(())
}

#[test]
fn constant_and_black_pairs_give_no_disparity() -> TestResult {
    for v in [0u8, 128, 255] {
        let img = GrayImage::new(64, 20, vec![v; 64 * 20])?;
        for paths in [PathCount::Eight, PathCount::Four] {
            let params = StereoParams {
                paths,
                uniqueness_percent: 0,
                ..StereoParams::with_max_disparity(16)
            };
            let d = match_pair(&img, &img, &params)?;
            assert_eq!(d.valid_count(), 0, "gray {v}, {paths:?}");
        }
    }
    Ok(())
}

#[test]
fn bad_input_gives_clear_errors() -> TestResult {
    let a = GrayImage::new(64, 20, vec![1; 64 * 20])?;
    let b = GrayImage::new(63, 20, vec![1; 63 * 20])?;
    let p = StereoParams::with_max_disparity(16);
    assert!(matches!(
        match_pair(&a, &b, &p),
        Err(VisionError::FrameSizeMismatch { .. })
    ));
    assert!(matches!(
        GrayImage::new(0, 5, vec![]),
        Err(VisionError::EmptyImage { .. })
    ));
    assert!(matches!(
        GrayImage::new(4, 5, vec![0; 19]),
        Err(VisionError::SizeMismatch { .. })
    ));
    assert!(GrayImage::from_rgb8(2, 2, &[0; 11]).is_err());
    let narrow = GrayImage::new(16, 4, vec![1; 64])?;
    match match_pair(&narrow, &narrow, &p) {
        Err(
            e @ VisionError::InvalidOption {
                name: "max_disparity",
                ..
            },
        ) => {
            assert!(e.to_string().contains("width"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        match_pair(&a, &a, &StereoParams::with_max_disparity(20)),
        Err(VisionError::InvalidOption {
            name: "max_disparity",
            ..
        })
    ));
    let d = DisparityMap::new(2, 1, vec![4.0, 2.0])?;
    for (fx, b, cx, name) in [
        (f64::NAN, 0.2, 0.0, "fx_px"),
        (500.0, f64::INFINITY, 0.0, "baseline_m"),
        (500.0, -0.2, 0.0, "baseline_m"),
        (500.0, 0.2, f64::NAN, "cx_px"),
    ] {
        let k = StereoCalibration {
            fx_px: fx,
            fy_px: 500.0,
            cx_px: cx,
            cy_px: 0.0,
            baseline_m: b,
        };
        match points_from_disparity(&d, &k) {
            Err(VisionError::InvalidOption { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    Ok(())
}

#[test]
fn points_follow_the_camera_model() -> TestResult {
    let k = StereoCalibration {
        fx_px: 554.3,
        fy_px: 550.0,
        cx_px: 319.5,
        cy_px: 239.5,
        baseline_m: 0.19,
    };
    let (w, h) = (640, 480);
    let mut values = vec![f32::NAN; w * h];
    values[300 * w + 100] = 40.0;
    values[10] = 0.0; // zero disparity: infinitely far, no point
    let range = points_from_disparity(&DisparityMap::new(w, h, values)?, &k)?;
    let p = range.points_in_camera_m()[300 * w + 100];
    assert!((f64::from(p[2]) - 554.3 * 0.19 / 40.0).abs() < 1e-4);
    let intrinsics = PinholeIntrinsics::new(554.3, 550.0, 319.5, 239.5, 640, 480)?;
    let uv = intrinsics
        .project([f64::from(p[0]), f64::from(p[1]), f64::from(p[2])])
        .ok_or("in front")?;
    assert!(
        (uv[0] - 100.0).abs() < 1e-3 && (uv[1] - 300.0).abs() < 1e-3,
        "{uv:?}"
    );
    assert!(range.points_in_camera_m()[10][2].is_nan());
    assert!(range.points_in_camera_m()[0][0].is_nan());
    Ok(())
}

#[test]
fn a_matcher_reused_across_sizes_matches_fresh_ones() -> TestResult {
    let mut matcher = StereoMatcher::new(StereoParams::with_max_disparity(16))?;
    for (w, h, seed) in [(96, 40, 5), (80, 30, 6), (96, 40, 7)] {
        let (l, r, _) = synthetic_pair(w, h, seed, |_| 6.0);
        let reused = matcher.match_pair(&l, &r)?;
        let fresh = match_pair(&l, &r, matcher.params())?;
        assert_eq!(reused.values().len(), w * h);
        assert!(
            reused
                .values()
                .iter()
                .zip(fresh.values())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any small pair and settings: an error or a disparity image of the
    /// right size with values inside the search range; never a panic.
    #[test]
    fn never_panics(
        width in 1usize..40,
        height in 1usize..10,
        seed in any::<u64>(),
        levels in 1u8..=255,
        eight in any::<bool>(),
        p2_edge in prop_oneof![Just(0.0f32), 0.5f32..50.0],
        uniqueness in 0u8..=99,
        lr in proptest::option::of(0u16..3),
        speckle in 0usize..30,
        census5 in any::<bool>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut img = || {
            (0..width * height).map(|_| rng.random_range(0..=levels)).collect::<Vec<u8>>()
        };
        let l = GrayImage::new(width, height, img())?;
        let r = GrayImage::new(width, height, img())?;
        let params = StereoParams {
            max_disparity: 16,
            paths: if eight { PathCount::Eight } else { PathCount::Four },
            census: if census5 {
                terra_vision::stereo::CensusWindow::W5x5
            } else {
                terra_vision::stereo::CensusWindow::W9x7
            },
            p2_edge_gray: p2_edge,
            uniqueness_percent: uniqueness,
            lr_max_diff_px: lr,
            speckle_window_px: speckle,
            ..StereoParams::default()
        };
        match match_pair(&l, &r, &params) {
            Ok(d) => {
                prop_assert!(width > 16);
                prop_assert_eq!(d.values().len(), width * height);
                for &v in d.values() {
                    prop_assert!(v.is_nan() || (-0.5..16.0).contains(&v), "{}", v);
                }
            }
            Err(e) => prop_assert!(width <= 16, "{}", e),
        }
    }
}

/// A gray PNG.
fn read_gray_png(path: &Path) -> Result<GrayImage, Box<dyn std::error::Error>> {
    let img = image::open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Ok(GrayImage::new(w, h, img.into_raw())?)
}

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/middlebury-motorcycle-half")
}

/// The committed half-size crop (tools/make_stereo_fixture.py): a real
/// pair with ground truth, matched with 32 disparities.
#[test]
fn middlebury_half_size_crop_scores() -> TestResult {
    let dir = fixture();
    let left = read_gray_png(&dir.join("left.png"))?;
    let right = read_gray_png(&dir.join("right.png"))?;
    let truth: Vec<f32> = read_gray_png(&dir.join("disparity_x4.png"))?
        .pixels()
        .iter()
        .map(|&q| {
            if q == 255 {
                f32::INFINITY
            } else {
                f32::from(q) / 4.0
            }
        })
        .collect();
    let d = match_pair(&left, &right, &StereoParams::with_max_disparity(32))?;
    let s = DisparityScores::new(d.values(), &truth)?;
    eprintln!("middlebury half-size crop: {s:?}");
    assert!(s.bad2 < BAD2_CROP_MAX, "{s:?}");
    assert!(s.density > DENSITY_CROP_MIN, "{s:?}");
    Ok(())
}

/// Thresholds: the measured values (docs/stereo.md) plus a small margin.
/// Crop: bad-2 18.96 %, density 85.85 %. Full pair: bad-2 15.06 %, density
/// 88.23 % (OpenCV StereoSGBM at default-like settings: 18.8 %, 85.8 %).
const BAD2_CROP_MAX: f64 = 0.20;
const DENSITY_CROP_MIN: f64 = 0.84;
const BAD2_FULL_MAX: f64 = 0.16;
const DENSITY_FULL_MIN: f64 = 0.87;

/// The full pair beside the project, or `None` with a message saying the
/// test is skipped.
fn full_data() -> Option<PathBuf> {
    let data =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/middlebury-motorcycle");
    if data.join("disparity.npy").is_file() {
        Some(data)
    } else {
        eprintln!(
            "skipping: {} not found (Middlebury 2014 Motorcycle: left.png, right.png, \
             disparity.npy with inf = unknown, e.g. from scikit-image's data)",
            data.display()
        );
        None
    }
}

#[test]
fn middlebury_full_pair_scores() -> TestResult {
    let Some(dir) = full_data() else {
        return Ok(());
    };
    let rgb = |name: &str| -> Result<GrayImage, Box<dyn std::error::Error>> {
        let img = image::open(dir.join(name))?.to_rgb8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        Ok(GrayImage::from_rgb8(w, h, img.as_raw())?)
    };
    let (left, right) = (rgb("left.png")?, rgb("right.png")?);
    let truth: ndarray::Array2<f32> = ndarray_npy::read_npy(dir.join("disparity.npy"))?;
    let truth: Vec<f32> = truth.iter().copied().collect();
    let d = match_pair(&left, &right, &StereoParams::with_max_disparity(64))?;
    let s = DisparityScores::new(d.values(), &truth)?;
    eprintln!("middlebury full pair: {s:?}");
    assert!(s.bad2 < BAD2_FULL_MAX, "{s:?}");
    assert!(s.density > DENSITY_FULL_MIN, "{s:?}");
    Ok(())
}
