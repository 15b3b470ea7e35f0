//! The terrain map as data files: `.npy` layers and `map.json`, format
//! `terralearn-map` version 1 (docs/map-format.md).

use std::path::Path;

use ndarray::{Array2, Array3};
use ndarray_npy::{WritableElement, WriteNpyExt};
use serde::Serialize;
use terra_core::grid::{PATCH_SIZE_M, PatchIndex};
use terra_map::map::{Fusion, NO_CLASS_CODE, TerrainMap};
use terra_report::output::write_atomic;

use crate::error::{Result, RunError};

/// Name of the JSON description written by [`write_map_data`].
pub const MAP_JSON: &str = "map.json";
/// `format` string of [`MAP_JSON`].
pub const MAP_FORMAT_NAME: &str = "terralearn-map";
/// Version of the map data format.
pub const MAP_FORMAT_VERSION: u32 = 1;

/// Context of one map snapshot, recorded in [`MAP_JSON`].
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct MapSnapshotInfo {
    /// Time of the snapshot (the latest stereo frame), s since log start.
    pub time_s: f64,
    /// Distance travelled by then (by the pose estimate), m.
    pub distance_m: f64,
    /// Free text: scenario or log, seed.
    pub source: String,
}

/// One `.npy` layer described in [`MAP_JSON`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayerInfo {
    /// Layer name.
    pub name: String,
    /// File name in the folder.
    pub file: String,
    /// NumPy dtype (`<f4`, `|u1`, `<u4`).
    pub dtype: String,
    /// Array shape: `[forward rows, right cols]` (+ classes for probabilities).
    pub shape: Vec<usize>,
    /// Unit.
    pub unit: String,
    /// Value meaning "none".
    pub missing: String,
    /// What it is.
    pub description: String,
}

/// Contents of [`MAP_JSON`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapDataIndex {
    /// Always [`MAP_FORMAT_NAME`].
    pub format: String,
    /// [`MAP_FORMAT_VERSION`].
    pub version: u32,
    /// The frame of the map.
    pub frame: String,
    /// Height convention.
    pub height_convention: String,
    /// Cell side, m.
    pub cell_size_m: f64,
    /// Patch index of array element `[0, 0]`.
    pub origin_patch: PatchIndex,
    /// World `[forward, right]` of the corner of cell `[0, 0]` (its minimum), m.
    pub origin_m: [f64; 2],
    /// `[forward rows, right cols]`.
    pub shape: [usize; 2],
    /// Array axes.
    pub axes: [String; 2],
    /// Class letters by code (last is `U`, *Unknown*).
    pub class_letters: Vec<String>,
    /// Class names by code.
    pub class_names: Vec<String>,
    /// Code meaning "no class".
    pub no_class_code: u8,
    /// How probabilities were fused.
    pub fusion: String,
    /// Cells with any data.
    pub cells_mapped: usize,
    /// Snapshot context.
    pub snapshot: MapSnapshotInfo,
    /// The layers.
    pub layers: Vec<LayerInfo>,
}

fn write_npy<A: WritableElement, D: ndarray::Dimension>(
    dir: &Path,
    file: &str,
    array: &ndarray::Array<A, D>,
) -> Result<()> {
    let path = dir.join(file);
    let mut bytes = Vec::new();
    array.write_npy(&mut bytes).map_err(|e| RunError::Io {
        path: path.clone(),
        source: std::io::Error::other(e.to_string()),
    })?;
    Ok(write_atomic(&path, &bytes)?)
}

fn grid<A: Clone>(shape: [usize; 2], v: &[A], name: &str) -> Result<Array2<A>> {
    Array2::from_shape_vec((shape[0], shape[1]), v.to_vec()).map_err(|e| {
        RunError::Config(format!(
            "map layer {name}: {e} (layers must come from TerrainMap::layers)"
        ))
    })
}

/// Write the map as data into folder `dir` (created if needed): one `.npy`
/// per layer of `TerrainMap::layers`, `probabilities.npy`
/// (`rows x cols x classes+1`, NaN where unclassified) and [`MAP_JSON`]
/// describing them, written last. Each file goes through a temporary name
/// and a rename.
///
/// # Errors
/// [`RunError::Config`] if the map's bounding box is too large for dense
/// layers; [`RunError::Io`].
pub fn write_map_data(
    dir: &Path,
    map: &TerrainMap,
    info: &MapSnapshotInfo,
) -> Result<MapDataIndex> {
    std::fs::create_dir_all(dir).map_err(|source| RunError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let l = map
        .layers()
        .map_err(|e| RunError::Config(format!("map layers: {e}")))?;
    let s = l.shape;
    let mut layers = Vec::new();
    let mut add = |name: &str, dtype: &str, unit: &str, missing: &str, description: &str| {
        layers.push(LayerInfo {
            name: name.into(),
            file: format!("{name}.npy"),
            dtype: dtype.into(),
            shape: vec![s[0], s[1]],
            unit: unit.into(),
            missing: missing.into(),
            description: description.into(),
        });
    };
    let f4 = "<f4";
    write_npy(
        dir,
        "class_code.npy",
        &grid(s, &l.class_code, "class_code")?,
    )?;
    add(
        "class_code",
        "|u1",
        "code",
        "255",
        "shown class: the wheel's class where it touched, else the predicted class (see class_letters)",
    );
    write_npy(
        dir,
        "predicted_code.npy",
        &grid(s, &l.predicted_code, "predicted_code")?,
    )?;
    add(
        "predicted_code",
        "|u1",
        "code",
        "255",
        "class of the latest prediction (fusion of the probabilities)",
    );
    write_npy(
        dir,
        "conservative_dpw.npy",
        &grid(s, &l.conservative_dpw, "conservative_dpw")?,
    )?;
    add(
        "conservative_dpw",
        f4,
        "DP/W (dimensionless)",
        "NaN (none, or no guarantee: Unknown or class E)",
        "conservative DP/W of the prediction at the fusion confidence (5.2.2.5)",
    );
    write_npy(dir, "dpw.npy", &grid(s, &l.dpw, "dpw")?)?;
    add(
        "dpw",
        f4,
        "DP/W (dimensionless)",
        "NaN",
        "the cell's single DP/W: measured lower bound where the wheel touched, else conservative_dpw",
    );
    write_npy(dir, "p_unknown.npy", &grid(s, &l.p_unknown, "p_unknown")?)?;
    add(
        "p_unknown",
        f4,
        "probability",
        "NaN",
        "P(Unknown) of the latest prediction (eq. 5-2)",
    );
    write_npy(
        dir,
        "prediction_time_s.npy",
        &grid(s, &l.prediction_time_s, "prediction_time_s")?,
    )?;
    add(
        "prediction_time_s",
        f4,
        "s",
        "NaN",
        "time the cell was last classified (its frame, or the retrain that re-classified its remembered view)",
    );
    write_npy(dir, "height_m.npy", &grid(s, &l.height_m, "height_m")?)?;
    add(
        "height_m",
        f4,
        "m",
        "NaN",
        "mean height of all range points seen in the cell (up positive)",
    );
    write_npy(
        dir,
        "height_range_m.npy",
        &grid(s, &l.height_range_m, "height_range_m")?,
    )?;
    add(
        "height_range_m",
        f4,
        "m",
        "NaN",
        "highest minus lowest range point seen in the cell",
    );
    write_npy(
        dir,
        "point_count.npy",
        &grid(s, &l.point_count, "point_count")?,
    )?;
    add(
        "point_count",
        "<u4",
        "points",
        "0",
        "range points seen in the cell over all frames",
    );
    write_npy(dir, "touched.npy", &grid(s, &l.touched, "touched")?)?;
    add(
        "touched",
        "|u1",
        "flag",
        "0",
        "1 where the wheel touched the cell (proprioceptive label)",
    );
    write_npy(
        dir,
        "proprio_dpw_lower.npy",
        &grid(s, &l.proprio_dpw_lower, "proprio_dpw_lower")?,
    )?;
    add(
        "proprio_dpw_lower",
        f4,
        "DP/W (dimensionless)",
        "NaN",
        "measured DP/W lower bound where the wheel touched",
    );
    write_npy(
        dir,
        "proprio_dpw_upper.npy",
        &grid(s, &l.proprio_dpw_upper, "proprio_dpw_upper")?,
    )?;
    add(
        "proprio_dpw_upper",
        f4,
        "DP/W (dimensionless)",
        "NaN",
        "measured DP/W upper bound where the wheel touched",
    );
    let k = map.legend().probability_len();
    let mut probs = Array3::<f32>::from_elem((s[0], s[1], k), f32::NAN);
    for (patch, cell) in map.cells() {
        if let (Some(idx), Some(p)) = (l.index(patch), &cell.prediction) {
            let (i, j) = (idx / s[1].max(1), idx % s[1].max(1));
            for (c, v) in p.probabilities.iter().enumerate().take(k) {
                probs[[i, j, c]] = *v as f32;
            }
        }
    }
    write_npy(dir, "probabilities.npy", &probs)?;
    layers.push(LayerInfo {
        name: "probabilities".into(),
        file: "probabilities.npy".into(),
        dtype: f4.into(),
        shape: vec![s[0], s[1], k],
        unit: "probability".into(),
        missing: "NaN".into(),
        description: "latest class probabilities [P(class 0), ..., P(Unknown)] in class_letters order (eqs. 5-1, 5-2)".into(),
    });
    let legend = map.legend();
    let index = MapDataIndex {
        format: MAP_FORMAT_NAME.into(),
        version: MAP_FORMAT_VERSION,
        frame: "inertial [forward, right, down] from the rover start (thesis 3.1.2.1.3), as estimated by the rover's pose estimate (odometry); not corrected by truth".into(),
        height_convention: "height_m = -down, metres, up positive".into(),
        cell_size_m: PATCH_SIZE_M,
        origin_patch: l.origin,
        origin_m: [
            f64::from(l.origin.forward) * PATCH_SIZE_M,
            f64::from(l.origin.right) * PATCH_SIZE_M,
        ],
        shape: s,
        axes: ["forward (axis 0)".into(), "right (axis 1)".into()],
        class_letters: l.letters.iter().map(|c| c.to_string()).collect(),
        class_names: legend
            .classes()
            .iter()
            .map(|c| c.name.clone())
            .chain(std::iter::once("Unknown".to_string()))
            .collect(),
        no_class_code: NO_CLASS_CODE,
        fusion: match legend.fusion() {
            Fusion::ConservativeDpw { confidence } => format!(
                "conservative DP/W: the highest Table 5-3 lower end with at least {confidence} probability that the true value is higher; Unknown never counts (5.2.2.5)"
            ),
            Fusion::MostProbable => "most probable class; no DP/W".into(),
        },
        cells_mapped: map.len(),
        snapshot: info.clone(),
        layers,
    };
    let mut text = serde_json::to_string_pretty(&index).map_err(|e| RunError::Io {
        path: dir.join(MAP_JSON),
        source: std::io::Error::other(e),
    })?;
    text.push('\n');
    write_atomic(&dir.join(MAP_JSON), text.as_bytes())?;
    Ok(index)
}
