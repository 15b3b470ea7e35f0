//! Render stereo frame `K` and belly frame 0 of a scenario into PNGs:
//! `cargo run --release -p terra_sim --example render_frame -- SCENARIO SEED K OUT_DIR`.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("beach", String::as_str);
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let k: usize = args.get(3).map_or(Ok(0), |s| s.parse())?;
    let out = PathBuf::from(args.get(4).map_or("results/render", String::as_str));
    let mut scenario = terra_sim::Scenario::load(name)?;
    scenario.cameras.enabled = true;
    scenario.drive.distance_m = scenario.drive.distance_m.min(0.05 * (k as f64 + 2.0));
    let sim = terra_sim::simulate(&scenario, seed)?;
    let cams = sim.cameras.ok_or("no cameras")?;
    let t0 = std::time::Instant::now();
    let r = cams.render_stereo(k.min(cams.stereo.len() - 1));
    eprintln!(
        "stereo frame rendered in {:.3} s",
        t0.elapsed().as_secs_f64()
    );
    let t0 = std::time::Instant::now();
    let belly = cams.render_belly(0);
    eprintln!(
        "belly frame rendered in {:.3} s",
        t0.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(&out)?;
    std::fs::write(
        out.join("left.png"),
        terra_log::camera::encode_png_rgb(&out, &r.frame.left_rgb)?,
    )?;
    std::fs::write(
        out.join("belly.png"),
        terra_log::camera::encode_png_rgb(&out, &belly)?,
    )?;
    let (h, w, _) = r.frame.points_in_camera_m.dim();
    let mask =
        ndarray::Array3::from_shape_fn(
            (h, w, 3),
            |(i, j, _)| if r.frame.has_range(i, j) { 255u8 } else { 0 },
        );
    std::fs::write(
        out.join("mask.png"),
        terra_log::camera::encode_png_rgb(&out, &mask)?,
    )?;
    let valid = (0..h)
        .flat_map(|i| (0..w).map(move |j| (i, j)))
        .filter(|&(i, j)| r.frame.has_range(i, j))
        .count();
    eprintln!(
        "valid range: {:.1} %",
        100.0 * valid as f64 / (h * w) as f64
    );
    Ok(())
}
