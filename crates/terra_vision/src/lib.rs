//! `terra_vision` — what the stereo cameras tell about terrain (thesis 3.1.2, E.2).
//!
//! # Brief overview
//! Place in the data flow: a stereo frame (left RGB image + a range image of
//! 3-D points) comes in; per-pixel **color** and **texture** features and
//! per-patch **geometry** features go out, grouped by the 20 cm inertial
//! terrain patch each pixel falls on. `terra_map` stores them as a patch's
//! appearance (remote training, 5.1.2.4.2) and the visual classifiers read them.
//!
//! * [`Image`] — row-major f32 image with the channel count in its type:
//!   [`RgbImage`] (3), [`ColorImage`] (4), [`TextureImage`] (9).
//! * [`color::color_from_rgb`] — `[sin(hue), cos(hue), saturation, value]` (3.1.2.1.1).
//! * [`texture::texture_from_rgb`] — the 9 wavelet texture features of eqs. 3-1 to 3-21.
//! * [`geometry::geometry_from_points`] — `[slope, plane residual, height variance,
//!   height range]` of a patch's points (eqs. 3-22 to 3-27, Table E-2, with its
//!   degenerate cases as [`geometry::PointSpread`]).
//! * [`patches::patches_from_range`] — pixels to patches via `rover_from_camera`
//!   and the pose estimate: a [`patches::PatchTable`] per frame.
//! * [`camera`] — pinhole camera model and `rover_from_camera`.
//! * [`frame::frame_appearances`] — the whole per-frame pipeline: left image +
//!   range + pose estimate → one `terra_core::appearance::PatchAppearance` per
//!   seen patch (color + texture per pixel, geometry per patch), with the
//!   frame's accounting ([`FrameAppearances`]: valid pixels, patches without
//!   geometry, pixels past the range limit or the per-patch cap).
//! * [`stereo`] — semi-global stereo matching of a rectified gray pair
//!   ([`stereo::match_pair`], [`stereo::StereoMatcher`], [`stereo::StereoParams`]):
//!   census cost, 8 or 4 aggregation paths, left–right check, uniqueness and
//!   speckle removal → disparity (NaN = none) →
//!   [`stereo::points_from_disparity`] camera-frame range; [`stereo::eval`]
//!   scores it against ground truth.
//!
//! Features are f32 (image data), geometry is f64. No file I/O; nothing printed.
//!
//! # Example
//! ```
//! use terra_vision::{Image, color::color_from_rgb, texture::texture_from_rgb};
//! use terra_vision::patches::{patches_from_range, RangeImage};
//! use terra_core::frames::{Isometry, Pose};
//!
//! let rgb = Image::<3>::from_fn(64, 48, |r, c| [0.5, 0.4 + 0.1 * ((r + c) % 2) as f32, 0.3])?;
//! let color = color_from_rgb(&rgb);
//! let texture = texture_from_rgb(&rgb);
//! // Range: every pixel sees flat ground 1 m below a downward-looking camera.
//! let points = (0..64 * 48)
//!     .map(|k| [0.01 * (k % 64) as f32, 0.01 * (k / 64) as f32, 1.0])
//!     .collect();
//! let range = RangeImage::new(64, 48, points)?;
//! let table = patches_from_range(&range, &Isometry::identity(), &Pose::default().world_from_rover());
//! let patch = &table.patches[0];
//! let features = table.pixel_features(patch, &color, &texture)?; // 13 per pixel
//! assert_eq!(features.len(), patch.point_count);
//! # Ok::<(), terra_vision::VisionError>(())
//! ```
#![deny(missing_docs)]

pub mod camera;
pub mod color;
pub mod error;
pub mod frame;
pub mod geometry;
pub mod image;
pub mod patches;
pub mod stereo;
pub mod texture;

pub use error::{Result, VisionError};
pub use frame::{FrameAppearances, FrameOptions, frame_appearances};
pub use image::{ColorImage, Image, RgbImage, TextureImage};

#[cfg(test)]
mod tests {
    /// Public types can cross threads (the learner runs stages on rayon).
    #[test]
    fn autotraits() {
        fn check<T: Send + Sync>() {}
        check::<crate::RgbImage>();
        check::<crate::TextureImage>();
        check::<crate::patches::RangeImage>();
        check::<crate::patches::PatchTable>();
        check::<crate::geometry::GeometryFeatures>();
        check::<crate::VisionError>();
        check::<crate::FrameAppearances>();
        check::<crate::stereo::StereoMatcher>();
        check::<crate::stereo::DisparityMap>();
        check::<crate::stereo::GrayImage>();
    }
}
