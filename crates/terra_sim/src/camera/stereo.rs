//! Stereo range synthesized from the true geometry with SVS-like errors
//! (`cameras.range = "model"`; `"matched"` matches a rendered pair instead).
//!
//! This model runs no matcher: the errors that matter to the learner
//! (3.1.2, App. A) are modelled directly, each for its physical reason
//! (kinder than a real matcher's: no streaks, no wrong matches):
//!
//! * **Depth noise ∝ distance².** A matcher's disparity error is a roughly
//!   constant fraction of a pixel, `σ_d` (`disparity_noise_px`). Depth is
//!   `z = f·B/d`, so `∂z/∂d = -z²/(f·B)` and `σ_z ≈ z²·σ_d/(f·B)`. We draw
//!   the measured disparity `d + σ_d·N(0,1)` and recompute `z` exactly, so
//!   the error also has the real skew (far points scatter further away).
//!   The point moves along its pixel's ray.
//! * **Low texture.** Correlation stereo needs image texture inside its
//!   window: where the mean absolute gradient of the (noise-free) left
//!   image over a 7x7 window is below `texture_threshold` gray levels per
//!   pixel (SVS's texture filter), range drops out — on smooth sand, in
//!   deep shadow, on distant terrain whose texture is below a pixel.
//! * **Occlusion.** A left pixel is hidden from the right camera when a
//!   nearer surface to its right covers its right-image position
//!   (`u' - d(u') <= u - d(u)` for some `u' > u`), or when it falls off the
//!   right image (`u - d < 0`); pixels at depth discontinuities (disparity
//!   jump > 1 px to a neighbour) are dropped too (matching windows
//!   straddling an edge).
//! * **Beyond `max_range_m`** (8 m, App. A) range is dropped.
//! * Sky has no range.

use ndarray::Array3;
use rayon::prelude::*;

use crate::random::{normal, stream};

/// Half-size of the texture window (7x7).
const TEXTURE_HALF: usize = 3;
/// Disparity jump marking a depth discontinuity, px.
const DISCONTINUITY_PX: f64 = 1.0;

/// Inputs of the range synthesis for one frame.
pub(crate) struct RangeInput<'a> {
    /// True points in the camera frame, `(h, w)` row-major, NaN for sky.
    pub true_points: &'a [[f32; 3]],
    /// Noise-free gray image, gray levels.
    pub gray: &'a [f32],
    /// Width and height, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// Focal length times baseline, px m.
    pub f_times_baseline: f64,
    /// Disparity noise, px.
    pub disparity_noise_px: f64,
    /// Texture threshold, gray levels per px.
    pub texture_threshold: f64,
    /// Maximum range, m.
    pub max_range_m: f64,
    /// Seed and frame index for the noise stream.
    pub seed: u64,
    /// Frame index.
    pub frame: u64,
}

/// Mean absolute gradient over a 7x7 window, per pixel.
pub(crate) fn texture_measure(gray: &[f32], w: usize, h: usize) -> Vec<f32> {
    let g = |r: usize, c: usize| gray[r * w + c];
    let mut grad = vec![0.0f64; w * h];
    for r in 0..h {
        for c in 0..w {
            let gx = if c > 0 && c + 1 < w {
                0.5 * (g(r, c + 1) - g(r, c - 1))
            } else {
                0.0
            };
            let gy = if r > 0 && r + 1 < h {
                0.5 * (g(r + 1, c) - g(r - 1, c))
            } else {
                0.0
            };
            grad[r * w + c] = f64::from(gx.abs() + gy.abs());
        }
    }
    // Integral image.
    let mut integral = vec![0.0f64; (w + 1) * (h + 1)];
    for r in 0..h {
        let mut row = 0.0;
        for c in 0..w {
            row += grad[r * w + c];
            integral[(r + 1) * (w + 1) + c + 1] = integral[r * (w + 1) + c + 1] + row;
        }
    }
    let mut out = vec![0.0f32; w * h];
    for r in 0..h {
        let (r0, r1) = (
            r.saturating_sub(TEXTURE_HALF),
            (r + TEXTURE_HALF + 1).min(h),
        );
        for c in 0..w {
            let (c0, c1) = (
                c.saturating_sub(TEXTURE_HALF),
                (c + TEXTURE_HALF + 1).min(w),
            );
            let s = integral[r1 * (w + 1) + c1]
                - integral[r0 * (w + 1) + c1]
                - integral[r1 * (w + 1) + c0]
                + integral[r0 * (w + 1) + c0];
            out[r * w + c] = (s / ((r1 - r0) * (c1 - c0)) as f64) as f32;
        }
    }
    out
}

/// The measured range image, `(h, w, 3)` camera-frame points, NaN invalid.
pub(crate) fn synthesize_range(input: &RangeInput<'_>) -> Array3<f32> {
    let (w, h) = (input.width, input.height);
    let fb = input.f_times_baseline;
    let texture = texture_measure(input.gray, w, h);
    let disparity: Vec<f64> = input
        .true_points
        .iter()
        .map(|p| {
            let z = f64::from(p[2]);
            if z.is_finite() && z > 0.0 {
                fb / z
            } else {
                f64::NAN
            }
        })
        .collect();
    let mut out = vec![f32::NAN; w * h * 3];
    out.par_chunks_mut(w * 3)
        .enumerate()
        .for_each(|(r, row_out)| {
            let mut rng = stream(
                input.seed,
                "camera.stereo.range",
                input.frame * 65_536 + r as u64,
            );
            let d = &disparity[r * w..(r + 1) * w];
            // Largest disparity in the row bounds the occlusion search.
            let max_d = d
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(0.0, f64::max);
            for c in 0..w {
                // Draw for every pixel, valid or not, so the stream does not
                // depend on which pixels are valid.
                let noise = normal(&mut rng);
                let dc = d[c];
                if !dc.is_finite() {
                    continue;
                }
                if f64::from(texture[r * w + c]) < input.texture_threshold {
                    continue;
                }
                if (c as f64) - dc < 0.0 {
                    continue;
                }
                let jump = |o: Option<f64>| {
                    o.is_some_and(|x| !x.is_finite() || (x - dc).abs() > DISCONTINUITY_PX)
                };
                let up = (r > 0).then(|| disparity[(r - 1) * w + c]);
                let down = (r + 1 < h).then(|| disparity[(r + 1) * w + c]);
                let left = (c > 0).then(|| d[c - 1]);
                let right = (c + 1 < w).then(|| d[c + 1]);
                if jump(up) || jump(down) || jump(left) || jump(right) {
                    continue;
                }
                let target = c as f64 - dc;
                let reach = ((max_d - dc).max(0.0).ceil() as usize).min(w - 1 - c);
                let occluded = (1..=reach).any(|k| {
                    let dk = d[c + k];
                    dk.is_finite() && (c + k) as f64 - dk <= target - 0.5
                });
                if occluded {
                    continue;
                }
                let measured_d = dc + input.disparity_noise_px * noise;
                if measured_d <= 0.0 {
                    continue;
                }
                let p = input.true_points[r * w + c];
                let scale = dc / measured_d;
                let q = [0, 1, 2].map(|k| f64::from(p[k]) * scale);
                let range = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                if range > input.max_range_m {
                    continue;
                }
                for k in 0..3 {
                    row_out[c * 3 + k] = q[k] as f32;
                }
            }
        });
    // Invariant: out has h * w * 3 values.
    Array3::from_shape_vec((h, w, 3), out).expect("h * w * 3 values")
}

#[cfg(test)]
mod tests {
    use super::*;

    const FB: f64 = 554.3 * 0.19;

    /// A fronto-parallel textured wall at `depth_m` seen by a 320x40 camera.
    fn wall(depth_m: f32, max_range_m: f64, textured: bool) -> Array3<f32> {
        let (w, h) = (320usize, 40usize);
        let (fx, cx, cy) = (554.3f32, 159.5f32, 19.5f32);
        let points: Vec<[f32; 3]> = (0..h)
            .flat_map(|r| {
                (0..w).map(move |c| {
                    [
                        (c as f32 - cx) / fx * depth_m,
                        (r as f32 - cy) / fx * depth_m,
                        depth_m,
                    ]
                })
            })
            .collect();
        let gray: Vec<f32> = (0..h * w)
            .map(|i| {
                if textured {
                    ((i * 7919) % 23) as f32 * 3.0
                } else {
                    90.0
                }
            })
            .collect();
        synthesize_range(&RangeInput {
            true_points: &points,
            gray: &gray,
            width: w,
            height: h,
            f_times_baseline: FB,
            disparity_noise_px: 0.25,
            texture_threshold: 0.45,
            max_range_m,
            seed: 5,
            frame: 0,
        })
    }

    fn depth_errors(range: &Array3<f32>, true_z: f32) -> Vec<f64> {
        range
            .outer_iter()
            .flat_map(|row| {
                row.outer_iter()
                    .map(|p| f64::from(p[2] - true_z))
                    .filter(|e| e.is_finite())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    fn std(v: &[f64]) -> f64 {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    }

    #[test]
    fn depth_error_grows_with_distance_squared() {
        let near = depth_errors(&wall(2.0, 100.0, true), 2.0);
        let far = depth_errors(&wall(6.0, 100.0, true), 6.0);
        assert!(
            near.len() > 5000 && far.len() > 5000,
            "{} {}",
            near.len(),
            far.len()
        );
        let (s2, s6) = (std(&near), std(&far));
        // sigma_z = z^2 sigma_d / (f B).
        let model = |z: f64| z * z * 0.25 / FB;
        assert!(
            (s2 / model(2.0) - 1.0).abs() < 0.1,
            "{s2} vs {}",
            model(2.0)
        );
        assert!(
            (s6 / model(6.0) - 1.0).abs() < 0.15,
            "{s6} vs {}",
            model(6.0)
        );
        let ratio = s6 / s2;
        assert!(
            (ratio / 9.0 - 1.0).abs() < 0.15,
            "std ratio {ratio}, expected 9"
        );
    }

    #[test]
    fn no_range_beyond_max_range() {
        let far = wall(9.0, 8.0, true);
        assert!(far.iter().all(|v| v.is_nan()));
        let near = wall(7.0, 8.0, true);
        let valid = near.iter().filter(|v| v.is_finite()).count() / 3;
        assert!(valid > 320 * 40 / 2, "{valid}");
        for p in near
            .outer_iter()
            .flat_map(|r| r.outer_iter().map(|p| p.to_owned()).collect::<Vec<_>>())
        {
            if p[2].is_finite() {
                let range = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                assert!(range <= 8.0, "{range}");
            }
        }
    }

    #[test]
    fn low_texture_drops_out() {
        assert!(wall(3.0, 8.0, false).iter().all(|v| v.is_nan()));
    }

    #[test]
    fn occluded_background_drops_out() {
        // Left half far (6 m), right half near (1.5 m): background pixels just
        // left of the edge are hidden from the right camera.
        let (w, h) = (200usize, 4usize);
        let points: Vec<[f32; 3]> = (0..h * w)
            .map(|i| {
                let z = if i % w < 100 { 6.0 } else { 1.5 };
                [0.0, 0.0, z]
            })
            .collect();
        let gray: Vec<f32> = (0..h * w).map(|i| ((i * 7919) % 23) as f32 * 3.0).collect();
        let range = synthesize_range(&RangeInput {
            true_points: &points,
            gray: &gray,
            width: w,
            height: h,
            f_times_baseline: FB,
            disparity_noise_px: 0.0,
            texture_threshold: 0.45,
            max_range_m: 100.0,
            seed: 1,
            frame: 0,
        });
        let d_near = FB / 1.5;
        let d_far = FB / 6.0;
        let hidden = (d_near - d_far).floor() as usize;
        for c in (100 - hidden + 1)..100 {
            assert!(range[[1, c, 2]].is_nan(), "column {c} should be occluded");
        }
        assert!(range[[1, 100 - hidden - 3, 2]].is_finite());
    }

    #[test]
    fn flat_image_has_no_texture() {
        let gray = vec![100.0f32; 20 * 10];
        assert!(texture_measure(&gray, 20, 10).iter().all(|&t| t == 0.0));
    }
}
