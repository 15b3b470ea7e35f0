//! `terralearn stereo --left L.png --right R.png --out disparity.npy`:
//! match a rectified pair with terra_vision's semi-global matcher.
//!
//! Writes the disparity as float32 `(H, W)` `.npy` (NaN = none); with
//! `--range` also the camera-frame points as float32 `(H, W, 3)` (x right,
//! y down, z forward, metres; NaN = none: terra_log's range layout); with
//! `--png` a colour-mapped preview (near = red, far = blue, none = black);
//! with `--truth` the scores against a ground-truth disparity `.npy`
//! (non-finite = unknown), printed as JSON.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use ndarray::{Array2, Array3};
use ndarray_npy::write_npy;
use terra_vision::stereo::eval::DisparityScores;
use terra_vision::stereo::{
    GrayImage, PathCount, StereoCalibration, StereoMatcher, StereoParams, points_from_disparity,
};

/// Arguments of `terralearn stereo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Left (reference) image, PNG (RGB, gray or RGBA; matched as gray).
    #[arg(long)]
    pub left: PathBuf,
    /// Right image, PNG, same size as the left.
    #[arg(long)]
    pub right: PathBuf,
    /// Disparities searched: 0..N px, a multiple of 16 below the image width
    /// (default: the rover's 96).
    #[arg(long)]
    pub max_disparity: Option<usize>,
    /// Aggregation paths: 4 or 8.
    #[arg(long, default_value_t = 8)]
    pub paths: u8,
    /// Penalty for a 1 px disparity change along a path [census bits] (default 10).
    #[arg(long)]
    pub p1: Option<u16>,
    /// Penalty for larger changes [census bits] (default 120).
    #[arg(long)]
    pub p2: Option<u16>,
    /// Lower P2 across intensity edges: P2' = max(P1 + 1, P2 g / (g + |dI|)) [gray levels]; 0 = off (default).
    #[arg(long)]
    pub p2_edge_gray: Option<f32>,
    /// Uniqueness margin [%] (default 10).
    #[arg(long)]
    pub uniqueness: Option<u8>,
    /// Output disparity, float32 (H, W) .npy, NaN = none.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write camera-frame points, float32 (H, W, 3) .npy [m]; needs --fx and --baseline-m.
    #[arg(long)]
    pub range: Option<PathBuf>,
    /// Focal length along columns [px].
    #[arg(long)]
    pub fx: Option<f64>,
    /// Focal length along rows [px] (default: --fx).
    #[arg(long)]
    pub fy: Option<f64>,
    /// Principal point column [px] (default: the image centre, (W - 1) / 2).
    #[arg(long)]
    pub cx: Option<f64>,
    /// Principal point row [px] (default: (H - 1) / 2).
    #[arg(long)]
    pub cy: Option<f64>,
    /// Stereo baseline [m].
    #[arg(long)]
    pub baseline_m: Option<f64>,
    /// Also write a colour-mapped preview PNG (invalid = black).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Ground-truth disparity .npy (H, W), non-finite = unknown: print scores as JSON.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Match this many times and report the median matching time (for timing).
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
}

/// Run the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let left = read_gray(&args.left)?;
    let right = read_gray(&args.right)?;
    if (left.width(), left.height()) != (right.width(), right.height()) {
        bail!(
            "{} is {}x{} px but {} is {}x{} px; a stereo pair needs images of one size",
            args.left.display(),
            left.width(),
            left.height(),
            args.right.display(),
            right.width(),
            right.height()
        );
    }
    let paths = match args.paths {
        4 => PathCount::Four,
        8 => PathCount::Eight,
        n => bail!("--paths {n}: use 4 or 8"),
    };
    let mut params = StereoParams {
        paths,
        ..StereoParams::default()
    };
    if let Some(n) = args.max_disparity {
        params.max_disparity = n;
    }
    if let Some(v) = args.p1 {
        params.p1 = v;
    }
    if let Some(v) = args.p2 {
        params.p2 = v;
    }
    if let Some(v) = args.p2_edge_gray {
        params.p2_edge_gray = v;
    }
    if let Some(v) = args.uniqueness {
        params.uniqueness_percent = v;
    }
    let calibration = match (&args.range, args.fx, args.baseline_m) {
        (None, _, _) => None,
        (Some(_), Some(fx), Some(baseline_m)) => {
            let k = StereoCalibration {
                fx_px: fx,
                fy_px: args.fy.unwrap_or(fx),
                cx_px: args.cx.unwrap_or(0.5 * (left.width() as f64 - 1.0)),
                cy_px: args.cy.unwrap_or(0.5 * (left.height() as f64 - 1.0)),
                baseline_m,
            };
            k.validate().context("--fx/--fy/--cx/--cy/--baseline-m")?;
            Some(k)
        }
        (Some(_), _, _) => bail!("--range needs --fx and --baseline-m"),
    };
    let mut matcher = StereoMatcher::new(params.clone()).context("stereo parameters")?;
    let mut times_ms = Vec::new();
    let mut disparity = None;
    for _ in 0..args.repeat.max(1) {
        let t0 = Instant::now();
        let d = matcher.match_pair(&left, &right).with_context(|| {
            format!(
                "matching {} with {}",
                args.left.display(),
                args.right.display()
            )
        })?;
        times_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        disparity = Some(d);
    }
    let Some(disparity) = disparity else {
        bail!("no match ran");
    };
    times_ms.sort_by(f64::total_cmp);
    let median_ms = times_ms[times_ms.len() / 2];
    let (w, h) = (disparity.width(), disparity.height());

    let array = Array2::from_shape_vec((h, w), disparity.values().to_vec())?;
    create_parent(&args.out)?;
    write_npy(&args.out, &array).with_context(|| format!("writing {}", args.out.display()))?;
    if let (Some(path), Some(k)) = (&args.range, calibration) {
        let range = points_from_disparity(&disparity, &k)?;
        let flat: Vec<f32> = range
            .points_in_camera_m()
            .iter()
            .flat_map(|p| p.iter().copied())
            .collect();
        let points = Array3::from_shape_vec((h, w, 3), flat)?;
        create_parent(path)?;
        write_npy(path, &points).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.png {
        let rgb = colour_map(disparity.values(), w, h, params.max_disparity)?;
        let bytes = terra_log::camera::encode_png_rgb(path, &rgb)
            .with_context(|| format!("encoding {}", path.display()))?;
        create_parent(path)?;
        std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))?;
    }
    eprintln!(
        "matched {w}x{h} px, {} disparities, {} paths: {:.1} % of pixels with a disparity; \
         match_ms {median_ms:.1} (median of {})",
        params.max_disparity,
        args.paths,
        100.0 * disparity.valid_count() as f64 / (w * h) as f64,
        times_ms.len()
    );
    if let Some(path) = &args.truth {
        let truth: Array2<f32> = terra_log::io::read_npy_checked(path)
            .with_context(|| format!("reading {}", path.display()))?;
        if truth.dim() != (h, w) {
            bail!(
                "{} is {:?} but the pair is {h}x{w} (rows x columns)",
                path.display(),
                truth.dim()
            );
        }
        let truth: Vec<f32> = truth.iter().copied().collect();
        let scores = DisparityScores::new(disparity.values(), &truth)?;
        println!("{}", serde_json::to_string_pretty(&scores)?);
    }
    Ok(())
}

fn create_parent(path: &Path) -> anyhow::Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    Ok(())
}

/// A PNG (any 8-bit colour type) as gray.
fn read_gray(path: &Path) -> anyhow::Result<GrayImage> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    terra_log::camera::check_png_size(path, &bytes)?;
    let image = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .with_context(|| format!("{} is not a valid PNG", path.display()))?;
    let rgb = image.to_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    GrayImage::from_rgb8(w, h, rgb.as_raw()).with_context(|| format!("{}", path.display()))
}

/// Disparity 0..max as blue → cyan → green → yellow → red; NaN black.
pub(crate) fn colour_map(
    values: &[f32],
    w: usize,
    h: usize,
    max: usize,
) -> anyhow::Result<Array3<u8>> {
    const STOPS: [[f32; 3]; 5] = [
        [0.0, 0.0, 160.0],
        [0.0, 200.0, 255.0],
        [40.0, 220.0, 40.0],
        [255.0, 230.0, 0.0],
        [230.0, 20.0, 0.0],
    ];
    let mut rgb = Array3::<u8>::zeros((h, w, 3));
    for (i, &d) in values.iter().enumerate() {
        if !d.is_finite() {
            continue;
        }
        let t = (d / max as f32).clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
        let k = (t.floor() as usize).min(STOPS.len() - 2);
        let f = t - k as f32;
        for c in 0..3 {
            rgb[(i / w, i % w, c)] = (STOPS[k][c] * (1.0 - f) + STOPS[k + 1][c] * f).round() as u8;
        }
    }
    Ok(rgb)
}
