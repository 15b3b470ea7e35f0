//! Issue 5's bad input through the public API: NaN and infinite points,
//! patches with 0-2 points, frames with no valid range, images of the wrong
//! size. Each gives a clear error or an explicit empty result, never a panic.

use proptest::prelude::*;
use terra_core::Timestamp;
use terra_core::frames::{Isometry, Pose};
use terra_vision::frame::{FrameOptions, frame_appearances};
use terra_vision::geometry::geometry_from_points;
use terra_vision::patches::{RangeImage, patches_from_range};
use terra_vision::{Image, VisionError};

/// A coordinate that is often not a number, infinite, huge or zero.
fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -10.0f32..10.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => prop_oneof![Just(1.0e30f32), Just(-1.0e30f32), Just(f32::MAX)],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any range content: no panic, and the accounting adds up.
    #[test]
    fn frame_appearances_never_panics_on_any_range(
        width in 1usize..9,
        height in 1usize..7,
        raw in proptest::collection::vec([coordinate(), coordinate(), coordinate()], 63),
        cap in proptest::option::of(1usize..4),
        max_range in proptest::option::of(0.1f64..20.0),
        yaw in -3.0f64..3.0,
    ) {
        let n = width * height;
        let points: Vec<[f32; 3]> = raw.iter().cycle().take(n).copied().collect();
        let rgb = Image::from_fn(width, height, |r, c| [(r % 2) as f32, (c % 3) as f32 / 2.0, 0.5])?;
        let range = RangeImage::new(width, height, points.clone())?;
        let pose = Pose::from_xyz_rpy([1.0, -2.0, 0.0], [0.0, 0.1, yaw]).world_from_rover();
        let options = FrameOptions { max_pixels_per_patch: cap, max_range_m: max_range, seed: 3 };
        let f = frame_appearances(&rgb, &range, &Isometry::identity(), &pose, Timestamp(5), &options)?;
        let finite = points.iter().filter(|p| p.iter().all(|v| v.is_finite())).count();
        prop_assert_eq!(f.valid_pixel_count + f.beyond_max_range_count, finite);
        prop_assert_eq!(f.pixels_without_range() + f.valid_pixel_count, n);
        let kept: usize = f.patches.iter().map(|p| p.pixel_count()).sum();
        prop_assert_eq!(kept + f.pixels_dropped_by_cap, f.valid_pixel_count);
        prop_assert_eq!(f.is_empty(), f.valid_pixel_count == 0);
        for p in &f.patches {
            // Every stored number finite, even for points at 1e30 m.
            prop_assert!(p.is_valid(), "{:?}", p);
            prop_assert!(p.pixel_count() >= 1);
            if let Some(c) = cap {
                prop_assert!(p.pixel_count() <= c);
            }
        }
    }
}

#[test]
fn geometry_of_nan_or_too_few_points_is_an_error() {
    assert!(matches!(
        geometry_from_points(&[[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [1.0, 1.0, 0.0]]),
        Err(VisionError::NonFinitePoint { index: 1 })
    ));
    for n in 0..3 {
        let points = vec![[0.1, 0.2, 0.3]; n];
        assert!(
            matches!(
                geometry_from_points(&points),
                Err(VisionError::TooFewPoints { count, min: 3 }) if count == n
            ),
            "{n} points"
        );
    }
}

#[test]
fn no_valid_range_is_an_explicit_empty_result() -> Result<(), VisionError> {
    let range = RangeImage::new(6, 4, vec![[f32::NAN, 1.0, f32::INFINITY]; 24])?;
    let table = patches_from_range(&range, &Isometry::identity(), &Isometry::identity());
    assert!(table.is_empty());
    let rgb = Image::new(6, 4, vec![[0.2, 0.4, 0.6]; 24])?;
    let f = frame_appearances(
        &rgb,
        &range,
        &Isometry::identity(),
        &Isometry::identity(),
        Timestamp(0),
        &FrameOptions::default(),
    )?;
    assert!(f.is_empty());
    assert_eq!(f.pixels_without_range(), 24);
    assert_eq!(f.patches_without_geometry, 0);
    Ok(())
}

#[test]
fn wrong_sizes_are_errors_that_say_so() {
    let err = RangeImage::new(4, 4, vec![[0.0; 3]; 15]).err();
    assert!(
        err.as_ref()
            .is_some_and(|e| e.to_string().contains("needs 16 pixels")),
        "{err:?}"
    );
    assert!(matches!(
        Image::<3>::new(0, 4, vec![]),
        Err(VisionError::EmptyImage { .. })
    ));
    // RGB and range of one frame must agree in size.
    let rgb = Image::new(4, 3, vec![[0.5; 3]; 12]);
    let range = RangeImage::new(3, 4, vec![[0.0, 0.0, 1.0]; 12]);
    if let (Ok(rgb), Ok(range)) = (rgb, range) {
        let err = frame_appearances(
            &rgb,
            &range,
            &Isometry::identity(),
            &Isometry::identity(),
            Timestamp(0),
            &FrameOptions::default(),
        )
        .err();
        assert!(
            err.as_ref()
                .is_some_and(|e| e.to_string().contains("4x3 and 3x4")),
            "{err:?}"
        );
    } else {
        panic!("test images must build");
    }
}
