//! Feature extractors of Ch. 2 and 3.1.2.1, as `terralearn features` runs
//! them: `terra_signal` (vibration, torque) and `terra_vision` (color,
//! texture, geometry).

use ndarray::{Array1, Array2, Array3, Ix1, Ix2, Ix3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use terra_signal::torque::{TORQUE_FEATURE_COUNT, features_from_state};
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
use terra_vision::geometry::{geometry_from_points, patch_geometry_table};
use terra_vision::{Image, RgbImage};

use pyo3::exceptions::PyTypeError;

use crate::convert::{array, describe, error, is, need_cols, rust_err, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(vibration_features, m)?)?;
    m.add_function(wrap_pyfunction!(torque_features, m)?)?;
    m.add_function(wrap_pyfunction!(color_features, m)?)?;
    m.add_function(wrap_pyfunction!(texture_features, m)?)?;
    m.add_function(wrap_pyfunction!(geometry_features, m)?)?;
    Ok(())
}

/// `(features, frequencies_hz, skipped messages)` of [`vibration_features`].
type VibrationOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Vec<String>,
);

/// Rows of features and the messages of what was skipped.
type Rows = (Vec<Vec<f64>>, Vec<String>);

/// Log-PSD vibration features (2.1.2.1): `signal` 1-D (a continuous
/// signal, cut into segments of `segment_s`) or 2-D (one segment per row),
/// float64 or float32. Returns `(features (n, d), frequencies_hz (d,),
/// skipped messages)`, as `terralearn features vibration --in`.
#[pyfunction]
#[pyo3(signature = (signal, rate_hz = 44_100.0, segment_s = 1.0, min_freq_hz = 0.0, max_freq_hz = 12_000.0, nfft = None))]
pub fn vibration_features<'py>(
    py: Python<'py>,
    signal: &Bound<'py, PyAny>,
    rate_hz: f64,
    segment_s: f64,
    min_freq_hz: f64,
    max_freq_hz: f64,
    nfft: Option<usize>,
) -> PyResult<VibrationOut<'py>> {
    if !(segment_s > 0.0 && segment_s.is_finite()) {
        return Err(value_error(
            "segment_s",
            format!("must be positive, got {segment_s}"),
        ));
    }
    let segment_len = (segment_s * rate_hz).round().max(0.0) as usize;
    let mut config = VibrationFeatureConfig {
        sample_rate_hz: rate_hz,
        segment_len,
        min_freq_hz,
        max_freq_hz,
        ..Default::default()
    };
    if let Some(n) = nfft {
        config.nfft = n;
    }
    let extractor = VibrationFeatures::new(config)
        .map_err(|e| rust_err("vibration feature configuration", &e))?;
    let run = |rows: &mut Vec<Vec<f64>>, skipped: &mut Vec<String>, segments: Vec<&[f64]>| {
        for (i, s) in segments.into_iter().enumerate() {
            match extractor.features_from_segment(s) {
                Ok(f) => rows.push(f),
                Err(e) => skipped.push(format!("segment {i} skipped: {e}")),
            }
        }
    };
    let continuous = |s: &[f64]| -> Rows {
        let (results, remainder) = extractor.features_from_signal(s);
        let mut rows = Vec::new();
        let mut skipped = Vec::new();
        for (i, r) in results.into_iter().enumerate() {
            match r {
                Ok(f) => rows.push(f),
                Err(e) => skipped.push(format!("segment {i} skipped: {e}")),
            }
        }
        if remainder > 0 {
            skipped.push(format!(
                "dropped a trailing partial segment of {remainder} samples"
            ));
        }
        (rows, skipped)
    };
    let (rows, skipped): Rows = if is::<f64, Ix1>(signal) {
        let a = array::<f64, Ix1>(signal, "signal", "float64")?;
        let s = a.as_slice()?;
        py.detach(|| continuous(s))
    } else if is::<f32, Ix1>(signal) {
        let a = array::<f32, Ix1>(signal, "signal", "float32")?;
        let s: Vec<f64> = a.as_array().iter().map(|&v| f64::from(v)).collect();
        py.detach(|| continuous(&s))
    } else if is::<f64, Ix2>(signal) {
        let a = array::<f64, Ix2>(signal, "signal", "float64")?;
        let view = a.as_array();
        py.detach(|| {
            let (mut rows, mut skipped) = (Vec::new(), Vec::new());
            let segments: Vec<&[f64]> = view
                .outer_iter()
                .map(|r| r.to_slice().unwrap_or(&[]))
                .collect();
            run(&mut rows, &mut skipped, segments);
            (rows, skipped)
        })
    } else if is::<f32, Ix2>(signal) {
        let a = array::<f32, Ix2>(signal, "signal", "float32")?;
        let owned: Vec<Vec<f64>> = a
            .as_array()
            .outer_iter()
            .map(|r| r.iter().map(|&v| f64::from(v)).collect())
            .collect();
        py.detach(|| {
            let (mut rows, mut skipped) = (Vec::new(), Vec::new());
            run(
                &mut rows,
                &mut skipped,
                owned.iter().map(Vec::as_slice).collect(),
            );
            (rows, skipped)
        })
    } else {
        return Err(PyTypeError::new_err(format!(
            "signal: expected a 1-D (continuous) or 2-D (one segment per row) float64 or float32 NumPy array, got {}",
            describe(signal)
        )));
    };
    if rows.is_empty() {
        return Err(error(format!(
            "signal: no segment of {segment_len} samples could be turned into features{}",
            skipped
                .first()
                .map(|s| format!(" ({s})"))
                .unwrap_or_default()
        )));
    }
    let d = extractor.feature_count();
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let features = Array2::from_shape_vec((n, d), flat)
        .map_err(|e| rust_err("assembling the feature matrix", &e))?;
    Ok((
        features.into_pyarray(py),
        Array1::from(extractor.frequencies_hz()).into_pyarray(py),
        skipped,
    ))
}

/// Torque features (2.2.2.2) `[mean, std, max, min, range]` N m over the
/// second half of each high-slip state: `t_s` and `torque_nm` 1-D float64
/// of one length, `states` (k, 2) float64 rows `[t_start_s, t_end_s]`.
/// Returns `(features (n, 5), skipped messages)`, as `terralearn features
/// torque`.
#[pyfunction]
pub fn torque_features<'py>(
    py: Python<'py>,
    t_s: &Bound<'py, PyAny>,
    torque_nm: &Bound<'py, PyAny>,
    states: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<String>)> {
    let t = array::<f64, Ix1>(t_s, "t_s", "float64")?;
    let tau = array::<f64, Ix1>(torque_nm, "torque_nm", "float64")?;
    let st = array::<f64, Ix2>(states, "states", "float64")?;
    need_cols("states", st.shape(), 2, "rows [t_start_s, t_end_s]")?;
    if t.len() != tau.len() {
        return Err(value_error(
            "torque_nm",
            format!("{} samples but t_s has {}", tau.len(), t.len()),
        ));
    }
    let (times, torque) = (t.as_slice()?, tau.as_slice()?);
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for (i, s) in st.as_array().outer_iter().enumerate() {
        let (t0, t1) = (s[0], s[1]);
        match features_from_state(times, torque, t0, t1) {
            Ok(f) => rows.extend(f.to_array()),
            Err(e) => skipped.push(format!("state {i} [{t0}, {t1}] s skipped: {e}")),
        }
    }
    let n = rows.len() / TORQUE_FEATURE_COUNT;
    if n == 0 {
        return Err(error(format!(
            "states: no state yielded torque features{}",
            skipped
                .first()
                .map(|s| format!(" ({s})"))
                .unwrap_or_default()
        )));
    }
    let a = Array2::from_shape_vec((n, TORQUE_FEATURE_COUNT), rows)
        .map_err(|e| rust_err("assembling the feature matrix", &e))?;
    Ok((a.into_pyarray(py), skipped))
}

/// An RGB image from `(H, W, 3)` uint8 (0-255) or float32/float64 in [0, 1].
fn rgb_image(py: Python<'_>, rgb: &Bound<'_, PyAny>, name: &str) -> PyResult<RgbImage> {
    if is::<u8, Ix3>(rgb) {
        let a = array::<u8, Ix3>(rgb, name, "uint8")?;
        let (h, w, c) = a.as_array().dim();
        check_rgb_shape(name, h, w, c)?;
        let bytes = a.as_slice()?;
        return py
            .detach(|| RgbImage::from_rgb8(w, h, bytes))
            .map_err(|e| rust_err(name, &e));
    }
    let (h, w, pixels) = if is::<f32, Ix3>(rgb) {
        float_pixels::<f32>(rgb, name, "float32", |v| v)?
    } else {
        float_pixels::<f64>(rgb, name, "uint8, float32 or float64 (H, W, 3)", |v| {
            v as f32
        })?
    };
    RgbImage::new(w, h, pixels).map_err(|e| rust_err(name, &e))
}

/// `(H, W, pixels)` of an `(H, W, 3)` float array, converted by `to_f32`
/// and checked (as the CLI's `.npy` input: finite values in [0, 1]) in the
/// same pass.
fn float_pixels<T: numpy::Element + Copy>(
    rgb: &Bound<'_, PyAny>,
    name: &str,
    dtype: &str,
    to_f32: fn(T) -> f32,
) -> PyResult<(usize, usize, Vec<[f32; 3]>)> {
    let a = array::<T, Ix3>(rgb, name, dtype)?;
    let (h, w, c) = a.as_array().dim();
    check_rgb_shape(name, h, w, c)?;
    let mut pixels = Vec::with_capacity(h * w);
    for (i, p) in a.as_slice()?.chunks_exact(3).enumerate() {
        let q = [to_f32(p[0]), to_f32(p[1]), to_f32(p[2])];
        // NaN fails both comparisons.
        if !q.iter().all(|&v| (0.0..=1.0).contains(&v)) {
            return Err(value_error(
                name,
                format!(
                    "pixel (row {}, column {}) = {q:?}; float RGB values must be finite and in [0, 1]",
                    i / w,
                    i % w
                ),
            ));
        }
        pixels.push(q);
    }
    Ok((h, w, pixels))
}

fn check_rgb_shape(name: &str, h: usize, w: usize, c: usize) -> PyResult<()> {
    if c != 3 || h == 0 || w == 0 {
        return Err(value_error(
            name,
            format!("expected shape (H, W, 3) with H, W > 0, got ({h}, {w}, {c})"),
        ));
    }
    Ok(())
}

/// Pixels of an image as an `(H, W, C)` float32 array (no copy of the data).
fn image_array<'py, const C: usize>(
    py: Python<'py>,
    image: Image<C>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let (h, w) = (image.height(), image.width());
    let flat = image.into_data().into_flattened();
    let a = Array3::from_shape_vec((h, w, C), flat)
        .map_err(|e| rust_err("assembling the feature image", &e))?;
    Ok(a.into_pyarray(py))
}

/// Color features (3.1.2.1.1) `[sin(hue), cos(hue), saturation, value]`
/// per pixel: `rgb` `(H, W, 3)` uint8, or float32/float64 in [0, 1].
/// Returns `(H, W, 4)` float32, as `terralearn features color`.
#[pyfunction]
pub fn color_features<'py>(
    py: Python<'py>,
    rgb: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let image = rgb_image(py, rgb, "rgb")?;
    let features = py.detach(|| terra_vision::color::color_from_rgb(&image));
    image_array(py, features)
}

/// Wavelet texture features (eqs. 3-1 to 3-21), 9 per pixel `[fh3, fd3,
/// fv3, fh2, fd2, fv2, fh1, fd1, fv1]`: `image` `(H, W, 3)` RGB (uint8, or
/// float in [0, 1]) or `(H, W)` gray (uint8, or float32/float64 in [0, 1]).
/// Returns `(H, W, 9)` float32, as `terralearn features texture`.
#[pyfunction]
pub fn texture_features<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let gray: Option<(usize, usize, Vec<[f32; 1]>)> = if is::<u8, Ix2>(image) {
        let a = array::<u8, Ix2>(image, "image", "uint8")?;
        let (h, w) = a.as_array().dim();
        Some((
            h,
            w,
            a.as_slice()?
                .iter()
                .map(|&v| [f32::from(v) / 255.0])
                .collect(),
        ))
    } else if is::<f32, Ix2>(image) {
        let a = array::<f32, Ix2>(image, "image", "float32")?;
        let (h, w) = a.as_array().dim();
        Some((h, w, a.as_slice()?.iter().map(|&v| [v]).collect()))
    } else if is::<f64, Ix2>(image) {
        let a = array::<f64, Ix2>(image, "image", "float64")?;
        let (h, w) = a.as_array().dim();
        Some((h, w, a.as_slice()?.iter().map(|&v| [v as f32]).collect()))
    } else {
        None
    };
    let features = match gray {
        Some((h, w, pixels)) => {
            if let Some(i) = pixels
                .iter()
                .position(|p| !(p[0].is_finite() && (0.0..=1.0).contains(&p[0])))
            {
                return Err(value_error(
                    "image",
                    format!(
                        "gray pixel (row {}, column {}) = {}; values must be finite and in [0, 1]",
                        i / w.max(1),
                        i % w.max(1),
                        pixels[i][0]
                    ),
                ));
            }
            let g = Image::new(w, h, pixels).map_err(|e| rust_err("image", &e))?;
            py.detach(|| terra_vision::texture::texture_from_gray(&g))
        }
        None => {
            let rgb = rgb_image(py, image, "image")?;
            py.detach(|| terra_vision::texture::texture_from_rgb(&rgb))
        }
    };
    image_array(py, features)
}

/// Geometry features (eqs. 3-22 to 3-27) of `points` `(N, 3)` float64 or
/// float32, world frame `[forward, right, down]` m: `[slope_rad,
/// plane_residual_m2, height_variance_m2, height_range_m]` of all points,
/// or with `per_patch` a table, one row per 20 cm patch: `[forward_index,
/// right_index, point_count, has_geometry, slope_rad, residual_m2,
/// height_variance_m2, height_range_m]`. Returns `(array, points dropped
/// as non-finite)`, as `terralearn features geometry`.
#[pyfunction]
#[pyo3(signature = (points, per_patch = false))]
pub fn geometry_features<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    per_patch: bool,
) -> PyResult<(Bound<'py, PyAny>, usize)> {
    let pts: Vec<[f64; 3]> = if is::<f32, Ix2>(points) {
        let a = array::<f32, Ix2>(points, "points", "float32")?;
        need_cols("points", a.shape(), 3, "[forward, right, down] m")?;
        a.as_slice()?
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]].map(f64::from))
            .collect()
    } else {
        let a = array::<f64, Ix2>(points, "points", "float64 or float32")?;
        need_cols("points", a.shape(), 3, "[forward, right, down] m")?;
        a.as_slice()?
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect()
    };
    if !per_patch {
        let g =
            geometry_from_points(&pts).map_err(|e| rust_err("points: geometry features", &e))?;
        let a = Array1::from(g.to_array().to_vec()).into_pyarray(py);
        return Ok((a.into_any(), 0));
    }
    let t = py.detach(|| patch_geometry_table(&pts));
    let table = Array2::from(t.rows);
    Ok((table.into_pyarray(py).into_any(), t.dropped_non_finite))
}
