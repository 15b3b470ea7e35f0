//! Time the stereo renderer over a traverse and fingerprint its images, to
//! compare renderer versions (speed and "same images").
//!
//! `cargo run --release -p terra_sim --example render_timing -- [SCENARIO] [EVERY] [OUT_DIR] [DISTANCE_M] [RANGE]`
//! renders every EVERY-th stereo frame (default mars, 20; SCENARIO a built-in
//! name or a TOML file) of seed 1 (over
//! the first DISTANCE_M of the traverse when given: a short simulation, so
//! an instruction count under `valgrind --tool=callgrind` is mostly
//! rendering), prints
//! the mean wall time per frame and, per frame, the mean RGB and range
//! validity; with OUT_DIR it also writes the frames as `.npy` (RGB) so two
//! versions can be compared pixel by pixel (and the right image and range
//! when RANGE is `matched`, the scenario's `cameras.range` otherwise).

use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("mars", String::as_str);
    let every: usize = args.get(2).map_or(Ok(20), |s| s.parse())?;
    let out = args
        .get(3)
        .filter(|s| s.as_str() != "-")
        .map(std::path::PathBuf::from);
    let mut scenario = terra_sim::Scenario::load(name)?;
    if let Some(d) = args.get(4).filter(|s| s.as_str() != "-") {
        scenario = scenario.shortened(d.parse()?);
    }
    match args.get(5).map(String::as_str) {
        Some("matched") => scenario.cameras.range = terra_sim::RangeSource::Matched,
        Some("model") => scenario.cameras.range = terra_sim::RangeSource::Model,
        Some(other) => return Err(format!("RANGE must be matched or model, not {other}").into()),
        None => {}
    }
    scenario.cameras.enabled = true;
    let sim = terra_sim::simulate(&scenario, 1)?;
    let cameras = sim.cameras.as_ref().ok_or("cameras disabled")?;
    let n = cameras.stereo.len();
    let mut total_s = 0.0;
    let mut count = 0;
    for k in (0..n).step_by(every.max(1)) {
        let t = Instant::now();
        let r = cameras.render_stereo(k);
        let s = t.elapsed().as_secs_f64();
        total_s += s;
        count += 1;
        let rgb = &r.frame.left_rgb;
        let mean = rgb.iter().map(|&v| f64::from(v)).sum::<f64>() / rgb.len() as f64;
        let valid = r
            .frame
            .points_in_camera_m
            .iter()
            .step_by(3)
            .filter(|v| v.is_finite())
            .count() as f64
            / (rgb.len() / 3) as f64;
        println!(
            "frame {k:>4}: {:>7.1} ms  mean rgb {mean:8.4}  range valid {valid:.4}",
            1e3 * s
        );
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir)?;
            ndarray_npy::write_npy(dir.join(format!("{k:06}_rgb.npy")), rgb)?;
            ndarray_npy::write_npy(
                dir.join(format!("{k:06}_range.npy")),
                &r.frame.points_in_camera_m,
            )?;
            ndarray_npy::write_npy(
                dir.join(format!("{k:06}_true_points.npy")),
                &r.true_points_in_camera_m,
            )?;
            if let Some(right) = &r.right_rgb {
                ndarray_npy::write_npy(dir.join(format!("{k:06}_right_rgb.npy")), right)?;
            }
        }
    }
    println!(
        "{count} frames, mean {:.1} ms per 640x480 frame",
        1e3 * total_s / count.max(1) as f64
    );
    Ok(())
}
