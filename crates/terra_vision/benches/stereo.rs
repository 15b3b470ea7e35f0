//! Semi-global matching of one 640x480 pair (issue 13: ≤ 60 ms with 64
//! disparities on the 2-core machine). The pair is synthetic: seeded
//! hash-noise texture smoothed over 3 columns, the right image warped by a
//! disparity that grows from 4 px at the top row to 52 px at the bottom
//! (like ground seen from a mast), so every path and the post-processing do
//! real work.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use terra_vision::stereo::{GrayImage, PathCount, StereoMatcher, StereoParams};

const WIDTH: usize = 640;
const HEIGHT: usize = 480;

fn noise(k: u64) -> f32 {
    let x = k
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(0xD1B5_4A32_D192_ED03);
    ((x >> 40) as f32) / (1u64 << 24) as f32 * 255.0
}

/// Texture at fractional column `u` of row `y` (linear interpolation of a
/// 3-column box-smoothed noise).
fn texture(u: f32, y: usize) -> u8 {
    let at = |i: i64| {
        let base = (y as u64) << 20;
        (noise(base + (i - 1).max(0) as u64)
            + noise(base + i.max(0) as u64)
            + noise(base + (i + 1).max(0) as u64))
            / 3.0
    };
    let i = u.floor() as i64;
    let f = u - i as f32;
    (at(i) * (1.0 - f) + at(i + 1) * f).round() as u8
}

fn pair() -> (GrayImage, GrayImage) {
    let mut left = Vec::with_capacity(WIDTH * HEIGHT);
    let mut right = Vec::with_capacity(WIDTH * HEIGHT);
    for y in 0..HEIGHT {
        let d = 4.0 + 48.0 * y as f32 / (HEIGHT - 1) as f32;
        for x in 0..WIDTH {
            left.push(texture(x as f32 + 64.0, y));
            right.push(texture(x as f32 + 64.0 + d, y));
        }
    }
    (
        GrayImage::new(WIDTH, HEIGHT, left).expect("size"),
        GrayImage::new(WIDTH, HEIGHT, right).expect("size"),
    )
}

fn bench(c: &mut Criterion) {
    let (left, right) = pair();
    let mut group = c.benchmark_group("stereo_640x480");
    group.sample_size(20);
    for (name, disparities, paths) in [
        ("64_disparities_8_paths", 64, PathCount::Eight),
        ("64_disparities_4_paths", 64, PathCount::Four),
        (
            "96_disparities_8_paths (rover default)",
            96,
            PathCount::Eight,
        ),
    ] {
        let params = StereoParams {
            paths,
            ..StereoParams::with_max_disparity(disparities)
        };
        let mut matcher = StereoMatcher::new(params).expect("valid params");
        // One match first: the buffers are allocated once per image size.
        let valid = matcher
            .match_pair(&left, &right)
            .expect("match")
            .valid_count();
        eprintln!(
            "{name}: {:.1} % of pixels valid",
            100.0 * valid as f64 / (WIDTH * HEIGHT) as f64
        );
        group.bench_function(name, |b| {
            b.iter(|| black_box(matcher.match_pair(black_box(&left), black_box(&right))))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
