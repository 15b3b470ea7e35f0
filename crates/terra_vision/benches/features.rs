//! Per-frame cost of the visual features on one 640x480 frame (issue 5 budgets:
//! color + texture <= 15 ms, pixel-to-patch + geometry <= 10 ms; thesis MATLAB:
//! 17.3 s texture, 5 s geometry, 5.1.4.3).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use terra_core::Timestamp;
use terra_core::frames::Pose;
use terra_vision::color::color_from_rgb;
use terra_vision::frame::{FrameOptions, frame_appearances};
use terra_vision::patches::patches_from_range;
use terra_vision::texture::texture_from_rgb;

mod common;
use common::{MAX_RANGE_M, frame_range, frame_rgb};

fn bench_features(c: &mut Criterion) {
    let rgb = frame_rgb();
    c.bench_function("color_640x480", |b| {
        b.iter(|| color_from_rgb(black_box(&rgb)))
    });
    c.bench_function("texture_640x480", |b| {
        b.iter(|| texture_from_rgb(black_box(&rgb)))
    });
    c.bench_function("color_and_texture_640x480", |b| {
        b.iter(|| {
            (
                color_from_rgb(black_box(&rgb)),
                texture_from_rgb(black_box(&rgb)),
            )
        })
    });
    let (range, rover_from_camera) = frame_range();
    let world_from_rover =
        Pose::from_xyz_rpy([3.0, 1.0, 0.0], [0.02, -0.03, 0.4]).world_from_rover();
    let table = patches_from_range(&range, &rover_from_camera, &world_from_rover);
    eprintln!(
        "range frame: {} valid pixels, {} patches",
        table.valid_pixel_count,
        table.patches.len()
    );
    c.bench_function("patches_and_geometry_640x480", |b| {
        b.iter(|| patches_from_range(black_box(&range), &rover_from_camera, &world_from_rover))
    });
    // The whole per-frame pipeline (the learner's per-frame budget is 100 ms).
    let time = Timestamp::from_secs_f64(1.5);
    for (name, options) in [
        ("frame_appearances_640x480", FrameOptions::default()),
        (
            "frame_appearances_640x480_cap200_8m",
            FrameOptions {
                max_pixels_per_patch: Some(200),
                max_range_m: Some(MAX_RANGE_M),
                seed: 1,
            },
        ),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                frame_appearances(
                    black_box(&rgb),
                    black_box(&range),
                    &rover_from_camera,
                    &world_from_rover,
                    time,
                    &options,
                )
            })
        });
    }
}

criterion_group!(benches, bench_features);
criterion_main!(benches);
