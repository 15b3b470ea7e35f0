//! CPU cost per stage, for `perf stat` on a busy machine (criterion wall time
//! is meaningless when other jobs share the cores):
//! `perf stat -e task-clock target/release/examples/frame_cost texture 100`
//! (stages: `color`, `texture`, `patches`, `frame` = `frame_appearances`, `all`).
//!
//! Per-frame cost of the visual features on one 640x480 frame (issue 5 budgets:
//! color + texture <= 15 ms, pixel-to-patch + geometry <= 10 ms; thesis MATLAB:
//! 17.3 s texture, 5 s geometry, 5.1.4.3).

use std::hint::black_box;
use terra_core::Timestamp;
use terra_core::frames::Pose;
use terra_vision::color::color_from_rgb;
use terra_vision::frame::{FrameOptions, frame_appearances};
use terra_vision::patches::patches_from_range;
use terra_vision::texture::texture_from_rgb;

#[path = "../benches/common/mod.rs"]
mod common;
use common::{frame_range, frame_rgb};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let stage = args.get(1).map_or("all", String::as_str);
    let iterations: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(50);
    let rgb = frame_rgb();
    let (range, rover_from_camera) = frame_range();
    let world_from_rover =
        Pose::from_xyz_rpy([3.0, 1.0, 0.0], [0.02, -0.03, 0.4]).world_from_rover();
    let start = std::time::Instant::now();
    for _ in 0..iterations {
        match stage {
            "color" => drop(black_box(color_from_rgb(black_box(&rgb)))),
            "texture" => drop(black_box(texture_from_rgb(black_box(&rgb)))),
            "patches" => drop(black_box(patches_from_range(
                black_box(&range),
                &rover_from_camera,
                &world_from_rover,
            ))),
            "frame" => drop(black_box(frame_appearances(
                black_box(&rgb),
                black_box(&range),
                &rover_from_camera,
                &world_from_rover,
                Timestamp(0),
                &FrameOptions::default(),
            ))),
            _ => {
                black_box(color_from_rgb(black_box(&rgb)));
                black_box(texture_from_rgb(black_box(&rgb)));
                black_box(patches_from_range(
                    black_box(&range),
                    &rover_from_camera,
                    &world_from_rover,
                ));
            }
        }
    }
    println!(
        "{stage}: {:.2} ms wall per frame over {iterations} frames",
        start.elapsed().as_secs_f64() * 1e3 / iterations as f64
    );
}
