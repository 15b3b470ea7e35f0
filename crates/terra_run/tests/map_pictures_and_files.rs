//! Map pictures and data files: PNG sizes, `.npy` layers and `map.json`,
//! bad options are errors.
//!
//! Set `TERRALEARN_KEEP_FIGURES=<dir>` to keep the figures for a look.

use std::path::Path;

use terra_core::{TerrainPrediction, Timestamp, TractionClass, grid::PatchIndex};
use terra_map::{
    ClassLegend, DpwBounds, FrameObservation, PatchTopography, ProprioCell, TerrainMap,
};
use terra_report::map_view::{
    ObliqueViewOptions, PlanViewOptions, oblique_view_png, plan_view_png, write_oblique_view,
    write_plan_view,
};
use terra_run::map_file::{MAP_JSON, MapSnapshotInfo, write_map_data};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// A hand-made 5.2 map: a strip 0..3 m forward, -0.6..0.6 m right, class
/// B near the start, unknown far away, a ridge; three touched cells.
fn sample_map() -> Result<TerrainMap, Box<dyn std::error::Error>> {
    let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
    let mut obs = Vec::new();
    for f in 2..16 {
        for r in -3..3 {
            let p = PatchIndex {
                forward: f,
                right: r,
            };
            if (f + r) % 7 == 0 {
                continue; // a gap, as in sparse stereo
            }
            let h = 0.03 * (f64::from(f) * 0.5).sin() + 0.01 * f64::from(r);
            let probs = match f {
                2..=6 => vec![0.1, 0.8, 0.05, 0.03, 0.02, 0.0],
                7..=9 => vec![0.50, 0.25, 0.06, 0.10, 0.04, 0.05],
                10..=11 => vec![0.0, 0.1, 0.1, 0.3, 0.5, 0.0],
                _ => vec![0.1, 0.1, 0.0, 0.0, 0.0, 0.8],
            };
            obs.push(FrameObservation {
                patch: p,
                topography: Some(PatchTopography::from_heights(p, &[h - 0.005, h + 0.005])?),
                geometry: Some([0.05, 1e-4, 1e-4, 0.01]),
                probabilities: Some(TerrainPrediction::new(probs)?),
            });
        }
    }
    let report = map.update_from_frame(Timestamp::from_secs_f64(129.0), &obs);
    assert!(report.rejected.is_empty(), "{:?}", report.rejected);
    for f in [3, 4, 5] {
        let b = DpwBounds {
            lower: 0.3,
            upper: 0.45,
        };
        map.set_proprio(
            PatchIndex {
                forward: f,
                right: 0,
            },
            ProprioCell::traction(TractionClass::B, Some(b), Timestamp::from_secs_f64(100.0)),
        )?;
    }
    Ok(map)
}

fn path_m() -> Vec<[f64; 2]> {
    (0..20).map(|k| [f64::from(k) * 0.05, 0.1]).collect()
}

fn png_size(bytes: &[u8]) -> Result<(u32, u32), Box<dyn std::error::Error>> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)?;
    Ok((img.width(), img.height()))
}

fn keep(name: &str, bytes: &[u8]) {
    if let Ok(dir) = std::env::var("TERRALEARN_KEEP_FIGURES") {
        let _ = std::fs::write(Path::new(&dir).join(name), bytes);
    }
}

#[test]
fn plan_and_oblique_views_have_the_requested_size() -> TestResult {
    let map = sample_map()?;
    let layers = map.layers()?;
    let plan = plan_view_png(
        &layers,
        &PlanViewOptions {
            width_px: 900,
            height_px: 700,
            title: "t = 129.0 s, distance travelled 0.95 m".into(),
            rover_path_m: path_m(),
            ..PlanViewOptions::default()
        },
    )?;
    keep("plan.png", &plan);
    assert_eq!(png_size(&plan)?, (900, 700));
    let view = oblique_view_png(
        &layers,
        &ObliqueViewOptions {
            width_px: 800,
            height_px: 500,
            title: "t = 129.0 s".into(),
            rover_path_m: path_m(),
            ..ObliqueViewOptions::default()
        },
    )?;
    keep("oblique.png", &view);
    assert_eq!(png_size(&view)?, (800, 500));
    // Not blank: many distinct colours.
    let img = image::load_from_memory(&plan)?.to_rgb8();
    let mut colors: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    colors.sort_unstable();
    colors.dedup();
    assert!(colors.len() > 20, "{} colours", colors.len());

    let dir = tempfile::tempdir()?;
    let p = dir.path().join("plan.png");
    write_plan_view(&p, &layers, &PlanViewOptions::default())?;
    assert_eq!(png_size(&std::fs::read(&p)?)?, (1000, 800));
    let p = dir.path().join("view.png");
    write_oblique_view(&p, &layers, &ObliqueViewOptions::default())?;
    assert_eq!(png_size(&std::fs::read(&p)?)?, (1000, 700));
    // No temporary files left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains("tmp")), "{names:?}");
    Ok(())
}

#[test]
fn empty_map_and_named_legend_render() -> TestResult {
    let empty = TerrainMap::new(ClassLegend::traction(0.8)?);
    let l = empty.layers()?;
    let png = plan_view_png(&l, &PlanViewOptions::default())?;
    assert_eq!(png_size(&png)?, (1000, 800));
    let png = oblique_view_png(&l, &ObliqueViewOptions::default())?;
    assert_eq!(png_size(&png)?, (1000, 700));

    let mut map = TerrainMap::new(ClassLegend::named(&[
        ("sand", 'S'),
        ("beach_grass", 'G'),
        ("rock", 'R'),
    ])?);
    let p = PatchIndex {
        forward: 1,
        right: 1,
    };
    map.update_from_frame(
        Timestamp::ZERO,
        &[FrameObservation {
            patch: p,
            topography: None,
            geometry: None,
            probabilities: Some(TerrainPrediction::new(vec![0.1, 0.6, 0.3, 0.0])?),
        }],
    );
    let png = plan_view_png(&map.layers()?, &PlanViewOptions::default())?;
    keep("plan_named.png", &png);
    assert_eq!(png_size(&png)?, (1000, 800));
    Ok(())
}

#[test]
fn bad_view_options_are_errors() -> TestResult {
    let layers = sample_map()?.layers()?;
    for (w, h) in [(0, 100), (100, 10), (100_000, 100)] {
        let o = PlanViewOptions {
            width_px: w,
            height_px: h,
            ..PlanViewOptions::default()
        };
        assert!(plan_view_png(&layers, &o).is_err());
    }
    let o = PlanViewOptions {
        dpw_range: (0.5, 0.5),
        ..PlanViewOptions::default()
    };
    assert!(plan_view_png(&layers, &o).is_err());
    let o = ObliqueViewOptions {
        elevation_rad: 2.0,
        ..ObliqueViewOptions::default()
    };
    assert!(oblique_view_png(&layers, &o).is_err());
    let o = ObliqueViewOptions {
        height_exaggeration: f64::NAN,
        ..ObliqueViewOptions::default()
    };
    assert!(oblique_view_png(&layers, &o).is_err());
    let mut broken = layers.clone();
    broken.dpw.pop();
    assert!(plan_view_png(&broken, &PlanViewOptions::default()).is_err());
    // NaN path points are skipped, not drawn.
    let o = PlanViewOptions {
        rover_path_m: vec![[f64::NAN, 0.0], [0.5, f64::INFINITY], [0.2, 0.1]],
        ..PlanViewOptions::default()
    };
    assert!(plan_view_png(&layers, &o).is_ok());
    Ok(())
}

#[test]
fn map_data_layers_and_json() -> TestResult {
    let map = sample_map()?;
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("map_0129");
    let info = MapSnapshotInfo {
        time_s: 129.0,
        distance_m: 0.95,
        source: "hand-made".into(),
    };
    let index = write_map_data(&out, &map, &info)?;
    assert_eq!(index.shape, [14, 6]);
    assert_eq!(
        index.origin_patch,
        PatchIndex {
            forward: 2,
            right: -3
        }
    );
    assert!((index.origin_m[0] - 0.4).abs() < 1e-12 && (index.origin_m[1] + 0.6).abs() < 1e-12);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(MAP_JSON))?)?;
    assert_eq!(json["format"], "terralearn-map");
    assert_eq!(json["cell_size_m"], 0.2);
    let files: Vec<String> = json["layers"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|l| l["file"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    assert!(files.len() >= 12);
    for f in &files {
        let bytes = std::fs::read(out.join(f))?;
        assert_eq!(&bytes[..6], b"\x93NUMPY", "{f}");
    }
    // The dpw layer: header then 14 * 6 little-endian f32.
    let bytes = std::fs::read(out.join("dpw.npy"))?;
    let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let data = &bytes[10 + header_len..];
    assert_eq!(data.len(), 14 * 6 * 4);
    let values: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // Cell forward 3, right 0 (row 1, col 3) was touched: measured lower bound 0.3.
    assert_eq!(values[6 + 3], 0.3);
    // Cell forward 8, right 0 (row 6, col 3): the 5.2.2.5 example -> 0.1.
    assert_eq!(values[6 * 6 + 3], 0.1);
    // Re-writing the same map gives the same bytes.
    let again = dir.path().join("again");
    write_map_data(&again, &map, &info)?;
    for f in files.iter().map(String::as_str).chain([MAP_JSON]) {
        assert_eq!(
            std::fs::read(out.join(f))?,
            std::fs::read(again.join(f))?,
            "{f}"
        );
    }
    Ok(())
}

/// `read_map_data` reads back what `write_map_data` wrote, and refuses a
/// corrupt folder with an error naming the file (issue 16: the harness in
/// crates/terra_fuzz attacks it; these are the cases it found).
#[test]
fn map_data_reads_back_and_corruptions_name_the_file() -> TestResult {
    use terra_run::map_file::{MapLayer, read_map_data};
    let map = sample_map()?;
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("map");
    let info = MapSnapshotInfo::default();
    let index = write_map_data(&out, &map, &info)?;
    let back = read_map_data(&out)?;
    assert_eq!(back.index, index);
    assert_eq!(back.layers.len(), index.layers.len());
    let dpw = back
        .layers
        .iter()
        .find(|(n, _)| n == "dpw")
        .map(|(_, l)| l.clone())
        .ok_or("no dpw layer")?;
    let MapLayer::F32(dpw) = dpw else {
        return Err("dpw is not f32".into());
    };
    assert_eq!(dpw[[1, 3]], 0.3);
    let json = out.join(MAP_JSON);
    let text = std::fs::read_to_string(&json)?;
    // A layer whose shape in map.json lost a dimension: the error names
    // map.json (it used to name the layer file, as if that were wrong).
    let one_d = text.replacen(
        "\"shape\": [\n        14,\n        6\n      ]",
        "\"shape\": [\n        6\n      ]",
        1,
    );
    assert_ne!(one_d, text, "pattern not found");
    // A layer file name corrupted in map.json: names map.json too.
    let renamed = text.replacen("\"file\": \"dpw.npy\"", "\"file\": \"dpx.npy\"", 1);
    let escaping = text.replacen("\"file\": \"dpw.npy\"", "\"file\": \"../dpw.npy\"", 1);
    for bad in [one_d, renamed, escaping] {
        std::fs::write(&json, &bad)?;
        let err = read_map_data(&out).err().ok_or("corrupt map.json read")?;
        assert!(
            err.to_string().contains(&json.display().to_string()),
            "{err}"
        );
    }
    std::fs::write(&json, &text)?;
    // A truncated layer names the layer.
    let layer = out.join("dpw.npy");
    let bytes = std::fs::read(&layer)?;
    std::fs::write(&layer, &bytes[..bytes.len() - 4])?;
    let err = read_map_data(&out).err().ok_or("truncated layer read")?;
    assert!(
        err.to_string().contains(&layer.display().to_string()),
        "{err}"
    );
    Ok(())
}
