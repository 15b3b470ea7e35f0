//! One stereo frame in, one [`PatchAppearance`] per seen patch out: the
//! per-frame vision pipeline of the learner (thesis 3.1.2, 5.1.2.4.2).
//!
//! [`frame_appearances`] runs the color and texture features of the left
//! image (3.1.2.1.1-2) alongside the pixel-to-patch projection with patch
//! geometry ([`crate::patches::patches_from_range`], 3.1.2.1.3), then gathers
//! per patch the `[4 color, 9 texture]` features of its pixels, its geometry
//! (`None` when Table E-2 has too few points) and its mean range. The result
//! also reports what was lost on the way (pixels without range, pixels past
//! the range limit, pixels dropped by the per-patch cap, patches without
//! geometry), so partial failures are visible instead of hidden.
//!
//! Explicit outcomes:
//! * a frame with no valid range gives [`FrameAppearances::is_empty`], not an error;
//! * images of different sizes, a non-finite RGB sample and options out of
//!   range are errors ([`VisionError`]).
//!
//! The per-patch pixel cap ([`FrameOptions::max_pixels_per_patch`]) draws a
//! uniform subset without replacement with a ChaCha8 generator seeded from
//! [`FrameOptions::seed`], the frame time and the patch index, so the same
//! frame gives the same subset whatever else was processed before.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use terra_core::Timestamp;
use terra_core::appearance::{PIXEL_DIM, PatchAppearance};
use terra_core::frames::Isometry;
use terra_core::grid::PatchIndex;

use crate::color::color_from_rgb_pixel;
use crate::error::{Result, VisionError};
use crate::image::RgbImage;
use crate::patches::{PIXEL_FEATURE_COUNT, PatchEntry, PatchTable, RangeImage, patches_from_range};
use crate::texture::texture_from_rgb;

// The appearance layout of terra_core and the features computed here must agree.
const _: () = assert!(PIXEL_DIM == PIXEL_FEATURE_COUNT);

/// How [`frame_appearances`] treats a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOptions {
    /// Keep at most this many pixels per patch (a seeded uniform subset,
    /// ascending pixel order); `None` keeps every pixel. Patches near the
    /// camera hold thousands of pixels, far ones a handful; a cap bounds the
    /// memory of remote training. Geometry and mean range always use every
    /// point of the patch. Must be at least 1.
    pub max_pixels_per_patch: Option<usize>,
    /// Range points farther than this from the camera (Euclidean, metres)
    /// are treated as having no range; `None` keeps all. Stereo range is
    /// unreliable past about 8 m (Appendix A). Must be finite and positive.
    pub max_range_m: Option<f64>,
    /// Seed of the per-patch pixel subsample.
    pub seed: u64,
}

impl Default for FrameOptions {
    /// Every pixel, every range point, seed 0.
    fn default() -> Self {
        FrameOptions {
            max_pixels_per_patch: None,
            max_range_m: None,
            seed: 0,
        }
    }
}

impl FrameOptions {
    /// Check the documented ranges.
    ///
    /// # Errors
    /// [`VisionError::InvalidOption`] naming the option.
    pub fn validate(&self) -> Result<()> {
        if self.max_pixels_per_patch == Some(0) {
            return Err(VisionError::InvalidOption {
                name: "max_pixels_per_patch",
                value: "0".to_owned(),
                expected: "at least 1, or None for every pixel",
            });
        }
        if let Some(r) = self.max_range_m
            && !(r.is_finite() && r > 0.0)
        {
            return Err(VisionError::InvalidOption {
                name: "max_range_m",
                value: r.to_string(),
                expected: "a finite distance > 0 m, or None for no limit",
            });
        }
        Ok(())
    }
}

/// What one stereo frame saw, patch by patch, with the frame's accounting.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameAppearances {
    /// Time of the frame.
    pub time: Timestamp,
    /// One appearance per patch with at least one valid range pixel, sorted
    /// by patch index; `patches[i]` is `table.patches[i]`.
    pub patches: Vec<PatchAppearance>,
    /// The frame's pixel-to-patch table (all pixel indices per patch, before
    /// any cap), e.g. to paint per-patch predictions back onto the image.
    pub table: PatchTable,
    /// Pixels in the frame (`width * height`).
    pub pixel_count: usize,
    /// Pixels with a finite range point within [`FrameOptions::max_range_m`].
    pub valid_pixel_count: usize,
    /// Pixels whose finite range point lay beyond [`FrameOptions::max_range_m`].
    pub beyond_max_range_count: usize,
    /// Patches whose geometry is `None` (1 or 2 points, Table E-2).
    pub patches_without_geometry: usize,
    /// Pixels left out of [`PatchAppearance::pixels`] by [`FrameOptions::max_pixels_per_patch`].
    pub pixels_dropped_by_cap: usize,
}

impl FrameAppearances {
    /// Whether the frame had no valid range (no patches).
    pub fn is_empty(&self) -> bool {
        self.patches.is_empty()
    }

    /// Pixels with no usable range (no stereo match, or beyond the range limit).
    pub fn pixels_without_range(&self) -> usize {
        self.pixel_count - self.valid_pixel_count
    }
}

/// Compute the appearance of every patch one stereo frame saw.
///
/// `rgb` is the left image, `range` its per-pixel points in the camera frame
/// (same size), `rover_from_camera` the camera mounting, `world_from_rover`
/// the pose *estimate* at `time`.
///
/// # Errors
/// [`VisionError::FrameSizeMismatch`] if the image and range differ in size,
/// [`VisionError::NonFiniteSample`] for a NaN or infinite RGB sample,
/// [`VisionError::InvalidOption`] for options out of range.
///
/// ```
/// use terra_vision::frame::{frame_appearances, FrameOptions};
/// use terra_vision::{Image, patches::RangeImage};
/// use terra_core::{Timestamp, frames::Isometry};
/// // A 4x1 gray image; a camera 1 m above flat ground looking straight down
/// // (camera axes = world axes) sees 3 pixels in patch (0, 0), one in (1, 0).
/// let rgb = Image::<3>::new(4, 1, vec![[0.5; 3]; 4])?;
/// let points = vec![[0.05, 0.05, 1.0], [0.1, 0.05, 1.0], [0.05, 0.1, 1.0], [0.3, 0.05, 1.0]];
/// let range = RangeImage::new(4, 1, points)?;
/// let frame = frame_appearances(&rgb, &range, &Isometry::identity(), &Isometry::identity(),
///     Timestamp::from_secs_f64(2.0), &FrameOptions::default())?;
/// assert_eq!(frame.patches.len(), 2);
/// assert_eq!(frame.patches[0].pixel_count(), 3);
/// assert!(frame.patches[0].geometry.is_some());
/// assert!(frame.patches[1].geometry.is_none()); // one point: Table E-2 has no plane
/// assert_eq!(frame.patches_without_geometry, 1);
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
pub fn frame_appearances(
    rgb: &RgbImage,
    range: &RangeImage,
    rover_from_camera: &Isometry,
    world_from_rover: &Isometry,
    time: Timestamp,
    options: &FrameOptions,
) -> Result<FrameAppearances> {
    options.validate()?;
    if (rgb.width(), rgb.height()) != (range.width(), range.height()) {
        return Err(VisionError::FrameSizeMismatch {
            what: "left image vs. range image",
            width_a: rgb.width(),
            height_a: rgb.height(),
            width_b: range.width(),
            height_b: range.height(),
        });
    }
    if let Some(index) = rgb
        .data()
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return Err(VisionError::NonFiniteSample {
            what: "left image",
            index,
        });
    }
    let limited;
    let (range, beyond_max_range_count) = match options.max_range_m {
        Some(max_m) => {
            let (r, beyond) = limit_range(range, max_m)?;
            limited = r;
            (&limited, beyond)
        }
        None => (range, 0),
    };
    // Color is computed per kept pixel while gathering (it is per-pixel and
    // cheap), which saves writing and re-reading a whole color image.
    let (texture, table) = rayon::join(
        || texture_from_rgb(rgb),
        || patches_from_range(range, rover_from_camera, world_from_rover),
    );
    let cap = options.max_pixels_per_patch;
    let patches: Vec<(PatchAppearance, usize)> = table
        .patches
        .par_iter()
        .map(|entry| {
            let all = table.pixels_of(entry);
            let kept = subsample(all, cap, options.seed, time, entry.index);
            let pixels = kept
                .iter()
                .map(|&k| {
                    let c = color_from_rgb_pixel(rgb.data()[k as usize]);
                    let t = texture.data()[k as usize];
                    let mut out = [0.0f32; PIXEL_DIM];
                    out[..c.len()].copy_from_slice(&c);
                    out[c.len()..].copy_from_slice(&t);
                    out
                })
                .collect::<Vec<_>>();
            let dropped = all.len() - pixels.len();
            (appearance(entry, time, pixels), dropped)
        })
        .collect();
    let pixels_dropped_by_cap = patches.iter().map(|(_, d)| d).sum();
    let patches: Vec<PatchAppearance> = patches.into_iter().map(|(a, _)| a).collect();
    let patches_without_geometry = patches.iter().filter(|p| p.geometry.is_none()).count();
    Ok(FrameAppearances {
        time,
        pixel_count: table.width * table.height,
        valid_pixel_count: table.valid_pixel_count,
        beyond_max_range_count,
        patches_without_geometry,
        pixels_dropped_by_cap,
        patches,
        table,
    })
}

fn appearance(
    entry: &PatchEntry,
    time: Timestamp,
    pixels: Vec<[f32; PIXEL_DIM]>,
) -> PatchAppearance {
    PatchAppearance {
        patch: entry.index,
        time,
        pixels,
        geometry: entry.geometry.features().map(|g| g.to_array()),
        mean_range_m: entry.mean_range_m,
    }
}

/// The range image with points beyond `max_m` from the camera set to NaN,
/// and how many finite points that removed.
fn limit_range(range: &RangeImage, max_m: f64) -> Result<(RangeImage, usize)> {
    let max2 = max_m * max_m;
    let mut beyond = 0usize;
    let points = range
        .points_in_camera_m()
        .iter()
        .map(|p| {
            if p.iter().all(|v| v.is_finite()) {
                let d2: f64 = p.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
                if d2 > max2 {
                    beyond += 1;
                    return [f32::NAN; 3];
                }
            }
            *p
        })
        .collect();
    Ok((
        RangeImage::new(range.width(), range.height(), points)?,
        beyond,
    ))
}

/// All of `pixels`, or a seeded uniform subset of `cap` of them in ascending order.
fn subsample(
    pixels: &[u32],
    cap: Option<usize>,
    seed: u64,
    time: Timestamp,
    patch: PatchIndex,
) -> std::borrow::Cow<'_, [u32]> {
    match cap {
        Some(cap) if pixels.len() > cap => {
            let mut rng = ChaCha8Rng::seed_from_u64(patch_seed(seed, time, patch));
            let mut picked = rand::seq::index::sample(&mut rng, pixels.len(), cap).into_vec();
            picked.sort_unstable();
            std::borrow::Cow::Owned(picked.into_iter().map(|i| pixels[i]).collect())
        }
        _ => std::borrow::Cow::Borrowed(pixels),
    }
}

/// A per-(frame, patch) seed: SplitMix64 over the seed, time and patch index.
fn patch_seed(seed: u64, time: Timestamp, patch: PatchIndex) -> u64 {
    use terra_core::splitmix::mix as splitmix64;
    let cell = u64::from(patch.forward as u32) | (u64::from(patch.right as u32) << 32);
    splitmix64(splitmix64(splitmix64(seed) ^ time.as_nanos() as u64) ^ cell)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::color_from_rgb_pixel;
    use crate::image::Image;
    use approx::assert_abs_diff_eq;
    use terra_core::frames::Pose;

    const T: Timestamp = Timestamp(3_000_000_000);

    /// A `w x h` frame: camera axes = world axes, 1 m above flat ground
    /// (z = 1 m), pixel (r, c) sees the point (0.05 c, 0.05 r, 1) — 4x4 pixels per patch.
    fn flat_frame(w: usize, h: usize) -> (RgbImage, RangeImage) {
        let rgb = Image::from_fn(w, h, |r, c| {
            if (r / 4 + c / 4) % 2 == 0 {
                [0.8, 0.6, 0.2]
            } else {
                [0.2, 0.3, 0.7]
            }
        })
        .expect("non-empty");
        let points = (0..w * h)
            .map(|k| {
                let (r, c) = (k / w, k % w);
                [0.05 * c as f32 + 0.01, 0.05 * r as f32 + 0.01, 1.0]
            })
            .collect();
        (rgb, RangeImage::new(w, h, points).expect("sizes match"))
    }

    fn run(rgb: &RgbImage, range: &RangeImage, options: &FrameOptions) -> Result<FrameAppearances> {
        frame_appearances(
            rgb,
            range,
            &Isometry::identity(),
            &Isometry::identity(),
            T,
            options,
        )
    }

    #[test]
    fn checkerboard_patches_carry_their_colors_and_flat_geometry() -> Result<()> {
        let (rgb, range) = flat_frame(16, 8);
        let f = run(&rgb, &range, &FrameOptions::default())?;
        // 16 x 8 pixels at 5 cm = 4 x 2 patches of 4 x 4 pixels.
        assert_eq!(f.patches.len(), 8);
        assert_eq!(f.pixel_count, 128);
        assert_eq!(f.valid_pixel_count, 128);
        assert_eq!(f.patches_without_geometry, 0);
        assert_eq!(f.pixels_dropped_by_cap, 0);
        let warm = color_from_rgb_pixel([0.8, 0.6, 0.2]);
        let cool = color_from_rgb_pixel([0.2, 0.3, 0.7]);
        for p in &f.patches {
            assert!(p.is_valid());
            assert_eq!(p.time, T);
            assert_eq!(p.pixel_count(), 16);
            // Patch (forward = x / 0.2, right = y / 0.2) = (column block, row block).
            let expect = if (p.patch.forward + p.patch.right) % 2 == 0 {
                warm
            } else {
                cool
            };
            for px in &p.pixels {
                assert_eq!(&px[..4], &expect[..]);
            }
            let g = p
                .geometry
                .ok_or(VisionError::TooFewPoints { count: 0, min: 3 })?;
            assert_abs_diff_eq!(g[0], 0.0, epsilon = 1e-9); // slope
            assert_abs_diff_eq!(g[3], 0.0, epsilon = 1e-6); // height range
            assert!(p.mean_range_m > 1.0 && p.mean_range_m < 1.5);
        }
        // Matches the table, patch for patch.
        for (a, e) in f.patches.iter().zip(&f.table.patches) {
            assert_eq!(a.patch, e.index);
        }
        Ok(())
    }

    #[test]
    fn features_equal_the_whole_image_functions() -> Result<()> {
        let rgb = Image::from_fn(24, 16, |r, c| {
            [(r * 7 % 11) as f32 / 10.0, (c * 5 % 13) as f32 / 12.0, 0.3]
        })?;
        let (_, range) = flat_frame(24, 16);
        let f = run(&rgb, &range, &FrameOptions::default())?;
        let color = crate::color::color_from_rgb(&rgb);
        let texture = texture_from_rgb(&rgb);
        for (a, e) in f.patches.iter().zip(&f.table.patches) {
            assert_eq!(a.pixels, f.table.pixel_features(e, &color, &texture)?);
        }
        Ok(())
    }

    #[test]
    fn no_range_is_an_explicit_empty_frame() -> Result<()> {
        let (rgb, _) = flat_frame(8, 4);
        let range = RangeImage::new(8, 4, vec![[f32::NAN; 3]; 32])?;
        let f = run(&rgb, &range, &FrameOptions::default())?;
        assert!(f.is_empty());
        assert_eq!(f.pixels_without_range(), 32);
        Ok(())
    }

    #[test]
    fn small_patches_have_no_geometry_and_are_counted() -> Result<()> {
        let rgb = Image::new(3, 1, vec![[0.5; 3]; 3])?;
        // Two points in patch (0,0), one in (2,0).
        let points = vec![[0.05, 0.05, 1.0], [0.1, 0.1, 1.0], [0.45, 0.05, 1.0]];
        let f = run(
            &rgb,
            &RangeImage::new(3, 1, points)?,
            &FrameOptions::default(),
        )?;
        assert_eq!(f.patches.len(), 2);
        assert_eq!(f.patches_without_geometry, 2);
        assert!(
            f.patches
                .iter()
                .all(|p| p.geometry.is_none() && p.is_valid())
        );
        assert!(f.patches.iter().all(|p| p.feature_rows().is_none()));
        Ok(())
    }

    #[test]
    fn max_range_drops_far_points() -> Result<()> {
        let (rgb, range) = flat_frame(16, 8);
        // Distances run from 1.0 m to sqrt(0.76^2 + 0.36^2 + 1) = 1.31 m.
        let options = FrameOptions {
            max_range_m: Some(1.2),
            ..FrameOptions::default()
        };
        let f = run(&rgb, &range, &options)?;
        let far = range
            .points_in_camera_m()
            .iter()
            .filter(|p| p.iter().map(|v| f64::from(*v).powi(2)).sum::<f64>() > 1.44)
            .count();
        assert!(far > 0 && far < 128);
        assert_eq!(f.beyond_max_range_count, far);
        assert_eq!(f.valid_pixel_count, 128 - far);
        assert!(f.patches.iter().all(|p| p.mean_range_m <= 1.2));
        Ok(())
    }

    #[test]
    fn cap_subsamples_deterministically() -> Result<()> {
        let (rgb, range) = flat_frame(16, 8);
        let options = FrameOptions {
            max_pixels_per_patch: Some(5),
            seed: 7,
            ..FrameOptions::default()
        };
        let a = run(&rgb, &range, &options)?;
        let b = run(&rgb, &range, &options)?;
        assert_eq!(a, b);
        assert!(a.patches.iter().all(|p| p.pixel_count() == 5));
        assert_eq!(a.pixels_dropped_by_cap, 8 * 11);
        // Geometry still from all 16 points: identical to the uncapped frame.
        let full = run(&rgb, &range, &FrameOptions::default())?;
        for (p, q) in a.patches.iter().zip(&full.patches) {
            assert_eq!(p.geometry, q.geometry);
            assert_eq!(p.mean_range_m, q.mean_range_m);
        }
        // Another seed picks other pixels (texture differs by position in the checkerboard).
        let c = run(&rgb, &range, &FrameOptions { seed: 8, ..options })?;
        assert_ne!(a.patches, c.patches);
        Ok(())
    }

    #[test]
    fn bad_inputs_are_errors() -> Result<()> {
        let (rgb, range) = flat_frame(8, 4);
        let (small, _) = flat_frame(4, 4);
        assert!(matches!(
            run(&small, &range, &FrameOptions::default()),
            Err(VisionError::FrameSizeMismatch { .. })
        ));
        let mut data = rgb.clone().into_data();
        data[5][1] = f32::NAN;
        let nan = Image::new(8, 4, data)?;
        assert!(matches!(
            run(&nan, &range, &FrameOptions::default()),
            Err(VisionError::NonFiniteSample { index: 5, .. })
        ));
        for options in [
            FrameOptions {
                max_pixels_per_patch: Some(0),
                ..FrameOptions::default()
            },
            FrameOptions {
                max_range_m: Some(f64::NAN),
                ..FrameOptions::default()
            },
            FrameOptions {
                max_range_m: Some(-1.0),
                ..FrameOptions::default()
            },
        ] {
            assert!(matches!(
                run(&rgb, &range, &options),
                Err(VisionError::InvalidOption { .. })
            ));
        }
        Ok(())
    }

    #[test]
    fn pose_estimate_places_the_patches() -> Result<()> {
        let (rgb, range) = flat_frame(4, 4);
        let pose = Pose::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, 0.0]).world_from_rover();
        let f = frame_appearances(
            &rgb,
            &range,
            &Isometry::identity(),
            &pose,
            T,
            &FrameOptions::default(),
        )?;
        assert_eq!(f.patches.len(), 1);
        assert_eq!(
            f.patches[0].patch,
            PatchIndex {
                forward: 5,
                right: 0
            }
        );
        Ok(())
    }
}
