//! `terralearn view LOG_DIR --frame N [--out FILE.png]`: one stereo frame of
//! a sensor log as a picture a person can check.
//!
//! The PNG has two panels side by side, both at the camera's resolution:
//!
//! 1. the left image with the 20 cm patch grid (`terra_core::grid`, world
//!    frame) overlaid: yellow where the patch boundaries come from stereo
//!    range, faint cyan where there is no range and the boundary is that of
//!    the flat ground plane under the rover (out to the frame's farthest
//!    range point, 8 m when it has none);
//! 2. the valid-range mask: pixels with range keep their colour, pixels
//!    without range are dark blue-gray, with the same grid;
//! 3. for a logged stereo pair (format v3, a camera with
//!    `stereo_baseline_m`), the disparity `fx · b / z` of the frame's range
//!    (blue near 0 to red at the largest), black where there is none. A
//!    pair logged without range is matched here (`terra_vision::stereo`
//!    defaults), as `terralearn run --log` does.
//!
//! Patches are placed with the log's **odometry** pose at the frame time
//! (the rover's own estimate, what the learner would use), the camera's
//! `body_from_camera` and intrinsics from the manifest. A JSON summary is
//! written beside the PNG.

use std::path::PathBuf;

use anyhow::{Context, bail};
use ndarray::Array3;
use serde::Serialize;
use terra_core::grid::PatchIndex;
use terra_log::read_sensor_log_with;

/// Arguments of `terralearn view`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sensor-log directory (written by `terralearn simulate` with cameras on).
    pub log_dir: PathBuf,
    /// Stereo frame index (row of `stereo/frames.npy`).
    #[arg(long, default_value_t = 0)]
    pub frame: usize,
    /// Output PNG (default: results/view/<log name>-<frame>.png); a `.json`
    /// summary is written beside it.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Summary written beside the PNG.
#[derive(Debug, Serialize)]
struct ViewSummary {
    log_dir: String,
    frame: usize,
    t_s: f64,
    width_px: usize,
    height_px: usize,
    valid_range_fraction: f64,
    valid_range_max_m: f64,
    patches_with_range: usize,
    pose_source: &'static str,
    png: String,
}

const GRID_RANGE: [u8; 3] = [255, 220, 0];
const GRID_PLANE: [u8; 3] = [80, 200, 220];
/// Plane-grid reach along the ray in a frame without any range, m (App. A's 8 m).
const PLANE_GRID_DEFAULT_MAX_M: f64 = 8.0;

/// Run the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let options = terra_log::ReadOptions {
        load_vibration: false,
    };
    let log = read_sensor_log_with(&args.log_dir, &options)
        .with_context(|| format!("reading the sensor log {}", args.log_dir.display()))?;
    let Some(times) = &log.stereo_frames else {
        bail!(
            "{} has no stereo frames; simulate with `terralearn simulate --cameras` (or [cameras] enabled = true in the scenario)",
            args.log_dir.display()
        );
    };
    if args.frame >= times.len() {
        bail!(
            "--frame {} is out of range: the log has {} stereo frames (0..{})",
            args.frame,
            times.len(),
            times.len().saturating_sub(1)
        );
    }
    let t = times[args.frame];
    let info = terra_system::frames::stereo_camera_info(&log.manifest)?;
    // The same checks as the learner's (finite mount, unit rotation).
    let camera = terra_system::frames::camera_model(info)?;
    let pair = terra_log::read_stereo_pair(&args.log_dir, &log.manifest, args.frame)
        .with_context(|| format!("reading stereo frame {}", args.frame))?;
    let (h, w, _) = pair.left_rgb.dim();
    let points_in_camera_m = match (pair.points_in_camera_m, &pair.right_rgb) {
        (Some(points), _) => points,
        (None, Some(right)) => match_pair_range(info, &pair.left_rgb, right)
            .with_context(|| format!("matching the pair of stereo frame {}", args.frame))?,
        (None, None) => bail!(
            "stereo frame {} has neither range nor a right image",
            args.frame
        ),
    };
    let frame = terra_log::StereoFrame {
        left_rgb: pair.left_rgb,
        points_in_camera_m,
    };
    // The disparity panel of a pair.
    let disparity_panel = match (info.stereo_baseline_m, &pair.right_rgb) {
        (Some(b), Some(_)) => {
            let fb = (info.fx_px * b) as f32;
            let d: Vec<f32> = frame
                .points_in_camera_m
                .outer_iter()
                .flat_map(|row| row.outer_iter().map(|p| fb / p[2]).collect::<Vec<_>>())
                .map(|d| {
                    if d.is_finite() && d > 0.0 {
                        d
                    } else {
                        f32::NAN
                    }
                })
                .collect();
            let max = d
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(1.0f32, f32::max);
            Some(super::stereo::colour_map(&d, w, h, max.ceil() as usize)?)
        }
        _ => None,
    };
    let (pose, pose_source) = terra_system::frames::odometry_pose_at(log.odometry.as_deref(), t);
    let wheel_radius_m = log.manifest.rover.wheel_radius_m;

    // Patch of every pixel: from range where valid, else from the flat ground plane.
    let mut patch: Vec<Option<(PatchIndex, bool)>> = vec![None; w * h];
    let mut valid = 0usize;
    let mut max_range_m = 0.0f64;
    let mut patches = std::collections::BTreeSet::new();
    let world_from_rover = pose.world_from_rover();
    let ground_z = pose.position_m[2] + wheel_radius_m;
    // The plane grid stops where stereo range stops (the frame's farthest
    // point): farther, 20 cm patches are under a pixel or two tall and their
    // boundaries would paint the whole far field.
    let plane_grid_max_m = frame
        .points_in_camera_m
        .outer_iter()
        .flat_map(|row| {
            row.outer_iter()
                .map(|p| {
                    let d2: f32 = p.iter().map(|v| v * v).sum();
                    f64::from(d2.sqrt())
                })
                .filter(|d| d.is_finite())
                .collect::<Vec<_>>()
        })
        .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))))
        .unwrap_or(PLANE_GRID_DEFAULT_MAX_M);
    for r in 0..h {
        for c in 0..w {
            let p = frame.points_in_camera_m.slice(ndarray::s![r, c, ..]);
            let (px, py, pz) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            patch[r * w + c] = if pz.is_finite() {
                valid += 1;
                max_range_m = max_range_m.max((px * px + py * py + pz * pz).sqrt());
                let q = pose.point_in_world(camera.point_in_rover([px, py, pz]));
                let idx = PatchIndex::from_position_m(q[0], q[1]);
                patches.insert(idx);
                Some((idx, true))
            } else {
                let (o, d) = camera.ray_in_world(&world_from_rover, [c as f64, r as f64]);
                // Ray meets the flat plane under the rover (z down): o.z + s d.z = ground_z.
                (d[2] > 1e-6)
                    .then(|| (ground_z - o[2]) / d[2])
                    .filter(|s| *s > 0.0 && *s <= plane_grid_max_m)
                    .map(|s| {
                        let idx = PatchIndex::from_position_m(o[0] + s * d[0], o[1] + s * d[1]);
                        (idx, false)
                    })
            };
        }
    }
    let panels = if disparity_panel.is_some() { 3 } else { 2 };
    let mut out = Array3::<u8>::zeros((h, panels * w, 3));
    if let Some(d) = &disparity_panel {
        out.slice_mut(ndarray::s![.., 2 * w.., ..]).assign(d);
    }
    for r in 0..h {
        for c in 0..w {
            let here = patch[r * w + c];
            let right = (c + 1 < w).then(|| patch[r * w + c + 1]).flatten();
            let down = (r + 1 < h).then(|| patch[(r + 1) * w + c]).flatten();
            let boundary = here.and_then(|(a, from_range)| {
                let differs = |o: Option<(PatchIndex, bool)>| o.is_some_and(|(b, _)| b != a);
                (differs(right) || differs(down)).then_some(from_range)
            });
            let src = [0, 1, 2].map(|k| frame.left_rgb[[r, c, k]]);
            let has_range = here.is_some_and(|(_, v)| v);
            let masked = if has_range {
                src
            } else {
                let g = (u16::from(src[0]) + u16::from(src[1]) + u16::from(src[2])) / 12;
                [g as u8 + 20, g as u8 + 25, g as u8 + 45]
            };
            let (a, b) = match boundary {
                Some(true) => (blend(src, GRID_RANGE), GRID_RANGE),
                Some(false) => (
                    blend(src, blend(src, GRID_PLANE)),
                    blend(masked, GRID_PLANE),
                ),
                None => (src, masked),
            };
            for k in 0..3 {
                out[[r, c, k]] = a[k];
                out[[r, w + c, k]] = b[k];
            }
        }
    }
    let png = args.out.clone().unwrap_or_else(|| {
        let name = args
            .log_dir
            .file_name()
            .map_or_else(|| "log".to_owned(), |n| n.to_string_lossy().into_owned());
        PathBuf::from("results")
            .join("view")
            .join(format!("{name}-{:06}.png", args.frame))
    });
    if let Some(parent) = png.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let bytes = terra_log::camera::encode_png_rgb(&png, &out).context("encoding the view PNG")?;
    std::fs::write(&png, bytes).with_context(|| format!("writing {}", png.display()))?;
    let summary = ViewSummary {
        log_dir: args.log_dir.display().to_string(),
        frame: args.frame,
        t_s: terra_log::secs_f64(t),
        width_px: w,
        height_px: h,
        valid_range_fraction: valid as f64 / (w * h).max(1) as f64,
        valid_range_max_m: max_range_m,
        patches_with_range: patches.len(),
        pose_source,
        png: png.display().to_string(),
    };
    let json = png.with_extension("json");
    let text = serde_json::to_string_pretty(&summary).context("encoding JSON")?;
    std::fs::write(&json, text).with_context(|| format!("writing {}", json.display()))?;
    println!(
        "wrote {} and {} (frame {} at t = {:.2} s: {:.1} % of pixels with range, up to {:.2} m; {} patches of 20 cm; pose from {})",
        png.display(),
        json.display(),
        args.frame,
        summary.t_s,
        100.0 * summary.valid_range_fraction,
        max_range_m,
        summary.patches_with_range,
        pose_source
    );
    Ok(())
}

/// Range of a logged pair without range: the matcher's defaults, the
/// disparity range narrowed below the image width when needed.
fn match_pair_range(
    info: &terra_log::CameraInfo,
    left: &Array3<u8>,
    right: &Array3<u8>,
) -> anyhow::Result<Array3<f32>> {
    let baseline_m = info
        .stereo_baseline_m
        .context("the stereo camera has a right image but no stereo_baseline_m")?;
    let (h, w, _) = left.dim();
    let params = terra_vision::stereo::default_params_for_width(w);
    let mut matcher = terra_vision::stereo::StereoMatcher::new(params)?;
    let calibration = terra_vision::stereo::StereoCalibration {
        fx_px: info.fx_px,
        fy_px: info.fy_px,
        cx_px: info.cx_px,
        cy_px: info.cy_px,
        baseline_m,
    };
    let bytes = |rgb: &Array3<u8>| rgb.iter().copied().collect::<Vec<u8>>();
    let points = terra_vision::stereo::range_from_rgb_pair(
        &mut matcher,
        &bytes(left),
        &bytes(right),
        w,
        h,
        &calibration,
        f64::INFINITY,
    )?;
    let flat: Vec<f32> = points.iter().flatten().copied().collect();
    Ok(Array3::from_shape_vec((h, w, 3), flat)?)
}

fn blend(a: [u8; 3], b: [u8; 3]) -> [u8; 3] {
    [0, 1, 2].map(|k| ((u16::from(a[k]) + u16::from(b[k])) / 2) as u8)
}
