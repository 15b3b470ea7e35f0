//! Camera rendering through the public API: determinism, sizes, logging.

use terra_sim::{Scenario, SimError, simulate};

fn small_beach() -> Result<Scenario, SimError> {
    let mut s = Scenario::builtin("beach")?;
    s.drive.distance_m = 0.1;
    s.cameras.enabled = true;
    s.cameras.stereo_width_px = 96;
    s.cameras.stereo_height_px = 72;
    s.cameras.belly_width_px = 48;
    s.cameras.belly_height_px = 36;
    s.cameras.belly_rate_hz = 0.5;
    Ok(s)
}

#[test]
fn rendering_is_deterministic_and_seed_dependent() -> Result<(), SimError> {
    let s = small_beach()?;
    let a = simulate(&s, 11)?
        .cameras
        .ok_or(SimError::Log("no cameras".into()))?;
    let b = simulate(&s, 11)?
        .cameras
        .ok_or(SimError::Log("no cameras".into()))?;
    let c = simulate(&s, 12)?
        .cameras
        .ok_or(SimError::Log("no cameras".into()))?;
    let (ra, rb, rc) = (a.render_stereo(0), b.render_stereo(0), c.render_stereo(0));
    assert_eq!(ra.frame.left_rgb, rb.frame.left_rgb);
    // NaN != NaN: compare bit patterns.
    let bits = |r: &terra_sim::StereoRender| {
        r.frame
            .points_in_camera_m
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&ra), bits(&rb));
    assert_eq!(ra.true_class, rb.true_class);
    assert_ne!(ra.frame.left_rgb, rc.frame.left_rgb);
    assert_eq!(a.render_belly(0), b.render_belly(0));
    assert_eq!(ra.frame.left_rgb.dim(), (72, 96, 3));
    // The camera sees terrain (not only sky) and some of it has range.
    let terrain = ra.true_class.iter().filter(|&&c| c != 255).count();
    assert!(terrain > 72 * 96 / 2, "{terrain}");
    Ok(())
}

#[test]
fn cameras_on_by_default_for_beach_and_mars_only() -> Result<(), SimError> {
    // The field scenarios render their cameras (issue 5: `simulate --scenario beach`
    // writes stereo and belly frames); the lab testbed has none.
    for name in ["beach", "mars"] {
        assert!(Scenario::builtin(name)?.cameras.enabled, "{name}");
    }
    assert!(!Scenario::builtin("testbed")?.cameras.enabled);
    // A scenario file without a `[cameras]` table has no cameras.
    let beach = terra_sim::BUILTINS
        .iter()
        .find(|(n, _)| *n == "beach")
        .map_or("", |(_, t)| *t);
    let start = beach.find("[cameras]").unwrap_or(beach.len());
    let without = &beach[..start];
    let s = Scenario::from_toml_str(without, "beach without cameras")?;
    assert!(!s.cameras.enabled);
    Ok(())
}

#[test]
fn written_log_has_frames_and_truth_class_images() -> Result<(), Box<dyn std::error::Error>> {
    let s = small_beach()?;
    let sim = simulate(&s, 3)?;
    let dir = tempfile::tempdir()?;
    sim.write(dir.path())?;
    let log = terra_log::read_sensor_log(dir.path())?;
    let times = log.stereo_frames.clone().ok_or("no stereo frames")?;
    assert!(!times.is_empty());
    let frame = terra_log::read_stereo_frame(dir.path(), &log.manifest, 0)?;
    assert_eq!(frame.left_rgb.dim(), (72, 96, 3));
    let class = terra_truth::read_true_class_image(dir.path(), 0)?.ok_or("no class image")?;
    assert_eq!(class.dim(), (72, 96));
    if times.len() > 1 {
        assert!(terra_truth::read_true_class_image(dir.path(), 1)?.is_none());
    }
    let belly = log.belly_frames.clone().ok_or("no belly frames")?;
    let img = terra_log::read_belly_frame(dir.path(), &log.manifest, belly.len() - 1)?;
    assert_eq!(img.dim(), (36, 48, 3));
    // Same scenario and seed, same bytes.
    let dir2 = tempfile::tempdir()?;
    simulate(&s, 3)?.write(dir2.path())?;
    for f in [
        "stereo/000000_left.png",
        "stereo/000000_range.npy",
        "belly/000000.png",
        "manifest.json",
    ] {
        assert_eq!(
            std::fs::read(dir.path().join(f))?,
            std::fs::read(dir2.path().join(f))?,
            "{f}"
        );
    }
    Ok(())
}

/// `cameras.range = "matched"`: the right image is rendered and matched, and
/// the matched range lies on the true surface where it exists (median
/// relative depth error of a few per cent at this small size), with fewer
/// points than the true geometry has (matching drops pixels).
#[test]
fn matched_range_comes_from_the_rendered_pair() -> Result<(), Box<dyn std::error::Error>> {
    let mut s = Scenario::builtin("mars")?;
    s.drive.distance_m = 0.2;
    s.cameras.enabled = true;
    s.cameras.stereo_width_px = 240;
    s.cameras.stereo_height_px = 180;
    s.cameras.range = terra_sim::RangeSource::Matched;
    // 240 px wide: the nearest ground at 0.85 m is ~33 px of disparity.
    s.cameras.matcher.max_disparity = 48;
    let sim = simulate(&s, 2)?;
    let r = sim
        .cameras
        .as_ref()
        .ok_or("cameras are on")?
        .render_stereo(0);
    let right = r
        .right_rgb
        .as_ref()
        .ok_or("a matched frame carries its right image")?;
    assert_eq!(right.shape(), r.frame.left_rgb.shape());
    assert_ne!(
        right, &r.frame.left_rgb,
        "the right camera sees from elsewhere"
    );
    let (mut matched, mut truth_in_range, mut rel_err) = (0usize, 0usize, Vec::new());
    for (m, t) in r
        .frame
        .points_in_camera_m
        .outer_iter()
        .flat_map(|row| row.outer_iter().map(|p| p.to_owned()).collect::<Vec<_>>())
        .zip(
            r.true_points_in_camera_m
                .outer_iter()
                .flat_map(|row| row.outer_iter().map(|p| p.to_owned()).collect::<Vec<_>>()),
        )
    {
        let true_range = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        if t[2].is_finite() && true_range <= s.cameras.max_range_m as f32 {
            truth_in_range += 1;
        }
        if m[2].is_finite() {
            matched += 1;
            let range = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
            assert!(
                range <= s.cameras.max_range_m as f32 + 1e-3,
                "range {range}"
            );
            if t[2].is_finite() {
                rel_err.push(f64::from((m[2] - t[2]).abs() / t[2]));
            }
        }
    }
    assert!(
        matched > truth_in_range / 5,
        "{matched} matched of {truth_in_range}"
    );
    assert!(
        matched < truth_in_range,
        "{matched} matched of {truth_in_range}"
    );
    rel_err.sort_by(f64::total_cmp);
    let median = rel_err[rel_err.len() / 2];
    assert!(median < 0.05, "median relative depth error {median}");
    Ok(())
}

#[test]
fn matched_range_needs_a_disparity_range_narrower_than_the_image()
-> Result<(), Box<dyn std::error::Error>> {
    let text = terra_sim::BUILTINS
        .iter()
        .find(|(name, _)| *name == "mars")
        .map(|(_, text)| *text)
        .ok_or("no built-in mars")?;
    // Whatever the built-in's range, matched at 80 px wide.
    let text: String = text
        .lines()
        .filter(|l| !l.starts_with("range = "))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = text.replace(
        "[cameras]",
        "[cameras]\nrange = \"matched\"\nstereo_width_px = 80",
    );
    let err = Scenario::from_toml_str(&text, "narrow matched mars")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("cameras.matcher.max_disparity"), "{err}");
    let bad = text.replace("range = \"matched\"", "range = \"lidar\"");
    assert!(Scenario::from_toml_str(&bad, "lidar mars").is_err());
    Ok(())
}

/// A class's look comes from `[class.appearance]`: repainting rippled sand
/// blue in the scenario alone turns its pixels blue; bad values are errors
/// naming the key.
#[test]
fn class_appearance_comes_from_the_scenario() -> Result<(), Box<dyn std::error::Error>> {
    let text = terra_sim::BUILTINS
        .iter()
        .find(|(name, _)| *name == "mars")
        .map(|(_, text)| *text)
        .ok_or("no built-in mars")?;
    let small = |text: &str| -> Result<terra_sim::StereoRender, Box<dyn std::error::Error>> {
        let mut s = Scenario::from_toml_str(text, "mars look")?;
        s.drive.distance_m = 0.1;
        s.cameras.enabled = true;
        s.cameras.stereo_width_px = 96;
        s.cameras.stereo_height_px = 72;
        let sim = simulate(&s, 4)?;
        Ok(sim.cameras.as_ref().ok_or("cameras on")?.render_stereo(0))
    };
    let sand = "color = [0.58, 0.42, 0.30]";
    assert!(text.contains(sand), "mars's rippled sand colour moved");
    let base = small(text)?;
    let blue = small(&text.replacen(sand, "color = [0.10, 0.20, 0.60]", 1))?;
    let code = terra_core::TerrainClass::RippledSand.code();
    let (mut n, mut blue_minus_red, mut base_minus_red) = (0.0, 0.0, 0.0);
    for ((&c, a), b) in base
        .true_class
        .iter()
        .zip(
            base.frame
                .left_rgb
                .outer_iter()
                .flat_map(|r| r.outer_iter().map(|p| p.to_owned()).collect::<Vec<_>>()),
        )
        .zip(
            blue.frame
                .left_rgb
                .outer_iter()
                .flat_map(|r| r.outer_iter().map(|p| p.to_owned()).collect::<Vec<_>>()),
        )
    {
        if c == code {
            n += 1.0;
            base_minus_red += f64::from(a[2]) - f64::from(a[0]);
            blue_minus_red += f64::from(b[2]) - f64::from(b[0]);
        }
    }
    assert!(n > 100.0, "{n} rippled-sand pixels");
    assert!(
        base_minus_red / n < 0.0 && blue_minus_red / n > 30.0,
        "{base_minus_red} {blue_minus_red}"
    );
    let bad = text.replacen(sand, "color = [1.5, 0.42, 0.30]", 1);
    let err = Scenario::from_toml_str(&bad, "bad look")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("appearance.color[0]"), "{err}");
    Ok(())
}
