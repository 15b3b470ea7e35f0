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
