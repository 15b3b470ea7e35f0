//! The terrain map as data files: `.npy` layers and `map.json`, format
//! `terralearn-map` version 1 (docs/map-format.md).

use std::path::Path;

use ndarray::{Array2, Array3, ArrayD, IxDyn};
use ndarray_npy::{WritableElement, WriteNpyExt};
use serde::{Deserialize, Serialize};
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MapSnapshotInfo {
    /// Time of the snapshot (the latest stereo frame), s since log start.
    pub time_s: f64,
    /// Distance travelled by then (by the pose estimate), m.
    pub distance_m: f64,
    /// Free text: scenario or log, seed.
    pub source: String,
}

/// One `.npy` layer described in [`MAP_JSON`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

/// One layer of a map folder as read by [`read_map_data`], in its dtype.
#[derive(Debug, Clone, PartialEq)]
pub enum MapLayer {
    /// `<f4` (NaN = none).
    F32(ArrayD<f32>),
    /// `|u1` (codes and flags).
    U8(ArrayD<u8>),
    /// `<u4` (counts).
    U32(ArrayD<u32>),
}

impl MapLayer {
    /// The array's shape.
    pub fn shape(&self) -> &[usize] {
        match self {
            MapLayer::F32(a) => a.shape(),
            MapLayer::U8(a) => a.shape(),
            MapLayer::U32(a) => a.shape(),
        }
    }
}

/// A map folder read back: [`MAP_JSON`] and every layer it lists.
#[derive(Debug, Clone, PartialEq)]
pub struct MapData {
    /// The description.
    pub index: MapDataIndex,
    /// The layers in [`MapDataIndex::layers`] order, by name.
    pub layers: Vec<(String, MapLayer)>,
}

/// Read a map folder written by [`write_map_data`] and check it: format and
/// version of [`MAP_JSON`], cell size, class lists, and for every layer a
/// plain `.npy` file name in the folder, a known dtype, the map's shape
/// (plus the class count for 3-D layers), and an array of exactly that
/// dtype and shape (read with `terra_log::io::read_npy_checked`, so a
/// header's claim never drives an allocation).
///
/// # Errors
/// [`RunError::MapData`] wrapping a [`terra_log::LogError`] that names the
/// file and the problem.
///
/// # Example
/// ```
/// let err = terra_run::map_file::read_map_data(std::path::Path::new("no/such/map")).unwrap_err();
/// assert!(err.to_string().contains("no/such/map"), "{err}");
/// ```
pub fn read_map_data(dir: &Path) -> Result<MapData> {
    use terra_log::LogError;
    let path = dir.join(MAP_JSON);
    let bad = |message: String| RunError::MapData(LogError::invalid(&path, message));
    let index: MapDataIndex =
        terra_log::io::read_versioned_json(&path, MAP_FORMAT_NAME, MAP_FORMAT_VERSION)
            .map_err(RunError::MapData)?;
    if index.cell_size_m != PATCH_SIZE_M {
        return Err(bad(format!(
            "cell_size_m is {}, this reader knows {PATCH_SIZE_M} m cells",
            index.cell_size_m
        )));
    }
    if !index.origin_m.iter().all(|v| v.is_finite()) {
        return Err(bad(format!("origin_m {:?} is not finite", index.origin_m)));
    }
    let classes = index.class_letters.len();
    if classes == 0 || classes != index.class_names.len() {
        return Err(bad(format!(
            "{classes} class_letters but {} class_names (need the same, at least one)",
            index.class_names.len()
        )));
    }
    let mut layers: Vec<(String, MapLayer)> = Vec::new();
    for (i, layer) in index.layers.iter().enumerate() {
        let plain = Path::new(&layer.file)
            .file_name()
            .is_some_and(|n| n == layer.file.as_str());
        if !plain || !layer.file.ends_with(".npy") {
            return Err(bad(format!(
                "layers[{i}].file {:?} must be a .npy file name in the map folder",
                layer.file
            )));
        }
        if layers.iter().any(|(n, _)| *n == layer.name) {
            return Err(bad(format!(
                "layers[{i}]: layer {:?} listed twice",
                layer.name
            )));
        }
        let want: Vec<usize> = match layer.shape.len() {
            3 => vec![index.shape[0], index.shape[1], classes],
            _ => index.shape.to_vec(),
        };
        if layer.shape != want {
            return Err(bad(format!(
                "layers[{i}] ({}): shape {:?}, expected {want:?} (the map's shape{})",
                layer.name,
                layer.shape,
                if want.len() == 3 {
                    " and class count"
                } else {
                    ""
                }
            )));
        }
        let file = dir.join(&layer.file);
        if !file.is_file() {
            return Err(bad(format!(
                "layers[{i}] ({}): file {} is missing",
                layer.name,
                file.display()
            )));
        }
        let array = match layer.dtype.as_str() {
            "<f4" => terra_log::io::read_npy_checked::<f32, IxDyn>(&file).map(MapLayer::F32),
            "|u1" => terra_log::io::read_npy_checked::<u8, IxDyn>(&file).map(MapLayer::U8),
            "<u4" => terra_log::io::read_npy_checked::<u32, IxDyn>(&file).map(MapLayer::U32),
            other => {
                return Err(bad(format!(
                    "layers[{i}] ({}): dtype {other:?} (this reader knows <f4, |u1, <u4)",
                    layer.name
                )));
            }
        }
        .map_err(RunError::MapData)?;
        if array.shape() != layer.shape.as_slice() {
            return Err(RunError::MapData(LogError::Shape {
                path: file,
                found: array.shape().to_vec(),
                expected: format!("{:?} as {MAP_JSON} says", layer.shape),
            }));
        }
        layers.push((layer.name.clone(), array));
    }
    Ok(MapData { index, layers })
}
