//! The Chapter 3 data sets: tiny traverses render only the frames used,
//! the sensor path yields patches, the truth path labels them.

use terra_eval::visual_data::{
    CLASSES, DataSetConfig, scenario_for, simulate_data_set, thesis_data_sets,
};

type TestResult = Result<(), Box<dyn std::error::Error>>;

#[test]
fn six_data_sets_vary_terrain_and_lighting() -> TestResult {
    let specs = thesis_data_sets(1);
    assert_eq!(specs.len(), 6);
    let config = DataSetConfig::default();
    for s in &specs {
        let scenario = scenario_for(s, &config)?;
        assert!(scenario.cameras.enabled);
        assert!(s.terrains().len() >= 2);
        assert!(scenario.drive.distance_m >= 10.0);
    }
    let direct: Vec<f64> = specs.iter().map(|s| s.lighting.direct_fraction).collect();
    assert!(direct.iter().any(|&d| d < 0.2) && direct.iter().any(|&d| d > 0.8));
    Ok(())
}

#[test]
fn tiny_data_set_has_labelled_and_world_frames() -> TestResult {
    let config = DataSetConfig::tiny();
    let spec = &thesis_data_sets(1)[5];
    let data = simulate_data_set(spec, &config, "test", false)?;
    assert!(data.warnings.is_empty(), "{:?}", data.warnings);
    let labelled: Vec<usize> = data.labelled().map(|f| f.sensor.index).collect();
    assert_eq!(labelled, data.summary.labelled_frames);
    assert!(labelled.len() >= 3, "{labelled:?}");
    assert_eq!(data.world().count(), config.world_frames);
    for f in &data.frames {
        assert!(!f.sensor.patches.is_empty());
        assert_eq!(f.sensor.patches.len(), f.sensor.pixel_indices.len());
        assert_eq!(f.sensor.pose_source, "odometry");
        for (p, px) in f.sensor.patches.iter().zip(&f.sensor.pixel_indices) {
            assert_eq!(p.pixel_count(), px.len());
            assert!(p.is_valid());
        }
        if let Some(t) = &f.truth {
            assert_eq!(t.len(), f.sensor.patches.len());
        }
    }
    // Sand everywhere, and the purity rule leaves some patches mixed.
    assert!(data.summary.pure_patches_per_class[0] > 0);
    assert_eq!(data.summary.pure_patches_per_class.len(), CLASSES.len());
    assert!(data.summary.valid_range_fraction > 0.1);
    Ok(())
}

/// `cameras.appearance.color_overlap` (added for these experiments) tints
/// sand without changing classes or geometry, and is range-checked.
#[test]
fn color_overlap_tints_sand_only_in_appearance() -> TestResult {
    let mut s = terra_sim::Scenario::builtin("beach")?;
    s.drive.distance_m = 0.1;
    s.cameras.belly_rate_hz = 0.0;
    s.cameras.stereo_width_px = 160;
    s.cameras.stereo_height_px = 120;
    let render = |overlap: f64| -> Result<terra_sim::StereoRender, Box<dyn std::error::Error>> {
        let mut s = s.clone();
        s.cameras.appearance.color_overlap = overlap;
        let sim = terra_sim::simulate(&s, 5)?;
        Ok(sim.cameras.ok_or("no cameras")?.render_stereo(0))
    };
    let (plain, tinted) = (render(0.0)?, render(1.0)?);
    assert_eq!(plain.true_class, tinted.true_class);
    assert_ne!(plain.frame.left_rgb, tinted.frame.left_rgb);
    // Mean red-minus-blue over sand pixels: tan patches raise it.
    let sand = terra_core::TerrainClass::Sand.code();
    let warmth = |r: &terra_sim::StereoRender| {
        let (h, w) = r.true_class.dim();
        let (mut sum, mut n) = (0.0, 0usize);
        for i in 0..h {
            for j in 0..w {
                if r.true_class[[i, j]] == sand {
                    sum += f64::from(r.frame.left_rgb[[i, j, 0]])
                        - f64::from(r.frame.left_rgb[[i, j, 2]]);
                    n += 1;
                }
            }
        }
        sum / n.max(1) as f64
    };
    assert!(warmth(&tinted) > warmth(&plain) + 1.0);
    s.cameras.appearance.color_overlap = 1.5;
    assert!(s.validate("test").is_err());
    Ok(())
}
