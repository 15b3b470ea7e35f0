//! Sensor logs as NumPy arrays: `terra_log::read_sensor_log` (a log
//! folder) and `terra_sim::simulate` (in memory, stereo frames rendered on
//! request).

use std::path::PathBuf;
use std::sync::Arc;

use ndarray::{Array1, Array2};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use terra_log::{SensorLog, StereoFrame};
use terra_sim::CameraFrames;

use crate::convert::{error, rust_err};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySensorLog>()?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_scenarios, m)?)?;
    Ok(())
}

/// `(time_s, left_rgb, points_in_camera_m)` of one stereo frame.
type FrameOut<'py> = (
    f64,
    Bound<'py, numpy::PyArray3<u8>>,
    Bound<'py, numpy::PyArray3<f32>>,
);

/// Where a log's stereo pixels come from.
#[derive(Clone)]
pub(crate) enum Pixels {
    /// A log folder (`terra_system::events::LogFrames`).
    Folder(PathBuf),
    /// A simulation: rendered on request.
    Rendered(Arc<CameraFrames>),
    /// No stereo frames.
    None,
}

/// A sensor log: streams in memory, stereo pixels on request.
#[pyclass(name = "SensorLog", module = "terralearn._terralearn", frozen)]
pub struct PySensorLog {
    pub(crate) log: SensorLog,
    pub(crate) pixels: Pixels,
    /// A simulation's true right-front wheel state (evaluation only: the
    /// learner is given `log`, never this).
    pub(crate) true_wheel: Option<Vec<terra_truth::WheelStateSample>>,
}

fn secs(t: terra_core::Timestamp) -> f64 {
    terra_log::secs_f64(t)
}

fn times<T>(v: &[T], t: impl Fn(&T) -> terra_core::Timestamp) -> Array1<f64> {
    v.iter().map(|s| secs(t(s))).collect()
}

fn name_of<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => String::new(),
    }
}

#[pymethods]
impl PySensorLog {
    /// The log's streams: `{stream: {column: array}}`, times in seconds
    /// (`t_s`), SI units in the column names.
    fn streams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        let l = &self.log;
        if let Some(v) = &l.vibration {
            let d = PyDict::new(py);
            d.set_item("sample_rate_hz", v.sample_rate_hz)?;
            d.set_item("start_s", secs(v.start))?;
            d.set_item("full_scale", v.full_scale)?;
            d.set_item("full_scale_unit", &v.full_scale_unit)?;
            let mut samples: Vec<i16> = Vec::new();
            v.for_each_chunk(1 << 16, |_, chunk: &[i16]| {
                samples.extend_from_slice(chunk);
                Ok::<(), terra_log::LogError>(())
            })
            .map_err(|e| rust_err("reading the vibration samples", &e))?;
            d.set_item("samples", Array1::from(samples).into_pyarray(py))?;
            out.set_item("vibration", d)?;
        }
        if let Some(s) = &l.torque {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let v: Array1<f64> = s.iter().map(|x| x.torque_nm).collect();
            d.set_item("torque_nm", v.into_pyarray(py))?;
            out.set_item("torque", d)?;
        }
        if let Some(s) = &l.wheel_encoders {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let flat: Vec<f64> = s.iter().flat_map(|x| x.angle_rad).collect();
            let a = Array2::from_shape_vec((s.len(), 4), flat)
                .map_err(|e| rust_err("wheel_encoders", &e))?;
            d.set_item("angle_rad", a.into_pyarray(py))?;
            out.set_item("wheel_encoders", d)?;
        }
        if let Some(s) = &l.behavior {
            let d = PyDict::new(py);
            d.set_item("start_s", times(s, |x| x.start).into_pyarray(py))?;
            d.set_item("end_s", times(s, |x| x.end).into_pyarray(py))?;
            let b: Vec<String> = s.iter().map(|x| name_of(&x.behavior)).collect();
            let st: Vec<String> = s.iter().map(|x| name_of(&x.state)).collect();
            d.set_item("behavior", b)?;
            d.set_item("state", st)?;
            let c: Array1<f64> = s.iter().map(|x| x.commanded_slip).collect();
            d.set_item("commanded_slip", c.into_pyarray(py))?;
            out.set_item("behavior", d)?;
        }
        if let Some(s) = &l.sinkage_abs {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let v: Array1<f64> = s.iter().map(|x| x.sinkage_m.unwrap_or(f64::NAN)).collect();
            d.set_item("sinkage_m", v.into_pyarray(py))?;
            out.set_item("sinkage_abs", d)?;
        }
        if let Some(s) = &l.sinkage_rel {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let v: Array1<f64> = s.iter().map(|x| x.sinkage_m).collect();
            d.set_item("sinkage_m", v.into_pyarray(py))?;
            out.set_item("sinkage_rel", d)?;
        }
        if let Some(s) = &l.tilt {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let p: Array1<f64> = s.iter().map(|x| x.pitch_rad).collect();
            let r: Array1<f64> = s.iter().map(|x| x.roll_rad).collect();
            d.set_item("pitch_rad", p.into_pyarray(py))?;
            d.set_item("roll_rad", r.into_pyarray(py))?;
            out.set_item("tilt", d)?;
        }
        if let Some(s) = &l.odometry {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let flat: Vec<f64> = s.iter().flat_map(|x| x.pose.position_m).collect();
            let a =
                Array2::from_shape_vec((s.len(), 3), flat).map_err(|e| rust_err("odometry", &e))?;
            d.set_item("position_m", a.into_pyarray(py))?;
            for (name, f) in [
                (
                    "roll_rad",
                    (|x: &terra_log::PoseSample| x.pose.roll_rad) as fn(&_) -> f64,
                ),
                ("pitch_rad", |x| x.pose.pitch_rad),
                ("yaw_rad", |x| x.pose.yaw_rad),
            ] {
                let v: Array1<f64> = s.iter().map(f).collect();
                d.set_item(name, v.into_pyarray(py))?;
            }
            out.set_item("odometry", d)?;
        }
        if let Some(s) = &l.drawbar_pull {
            let d = PyDict::new(py);
            d.set_item("t_s", times(s, |x| x.t).into_pyarray(py))?;
            let v: Array1<f64> = s.iter().map(|x| x.force_n).collect();
            d.set_item("force_n", v.into_pyarray(py))?;
            out.set_item("drawbar_pull", d)?;
        }
        for (name, frames) in [
            ("stereo_frames", &l.stereo_frames),
            ("belly_frames", &l.belly_frames),
        ] {
            if let Some(f) = frames {
                let d = PyDict::new(py);
                d.set_item("t_s", times(f, |x| *x).into_pyarray(py))?;
                out.set_item(name, d)?;
            }
        }
        for (name, stream) in [
            ("vibration_channels", &l.vibration_channels),
            ("wheel_torque", &l.wheel_torque),
            ("wheel_speed", &l.wheel_speed),
        ] {
            if let Some(c) = stream {
                let d = PyDict::new(py);
                d.set_item("t_s", times(&c.times, |x| *x).into_pyarray(py))?;
                let names: Vec<&str> = c.channels.iter().map(|ch| ch.name.as_str()).collect();
                let units: Vec<&str> = c.channels.iter().map(|ch| ch.unit.as_str()).collect();
                d.set_item("channels", names)?;
                d.set_item("units", units)?;
                let a = Array2::from_shape_vec((c.times.len(), c.channels.len()), c.values.clone())
                    .map_err(|e| rust_err(name, &e))?;
                d.set_item("values", a.into_pyarray(py))?;
                out.set_item(name, d)?;
            }
        }
        if let Some(a) = &l.terrain_labels {
            let d = PyDict::new(py);
            d.set_item("start_s", times(a, |x| x.start).into_pyarray(py))?;
            d.set_item("end_s", times(a, |x| x.end).into_pyarray(py))?;
            let t: Vec<&str> = a.iter().map(|x| x.terrain.as_str()).collect();
            d.set_item("terrain", t)?;
            out.set_item("terrain_labels", d)?;
        }
        Ok(out)
    }

    /// The manifest as JSON text (`manifest.json`'s fields).
    fn manifest_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.log.manifest).map_err(|e| rust_err("manifest", &e))
    }

    /// A simulation's true state under the right-front wheel, for
    /// evaluation (the learner never sees it): `{t_s, slip, load_n,
    /// sinkage_m, drawbar_pull_n, torque_nm, terrain}` (`terrain`: class
    /// name, `None` off the terrain map). `None` for a log read from a
    /// folder (its `truth/` is not read).
    fn true_wheel_state<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(w) = &self.true_wheel else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("t_s", times(w, |x| x.t).into_pyarray(py))?;
        for (name, f) in [
            (
                "slip",
                (|x: &terra_truth::WheelStateSample| x.slip) as fn(&_) -> f64,
            ),
            ("load_n", |x| x.load_n),
            ("sinkage_m", |x| x.sinkage_m),
            ("drawbar_pull_n", |x| x.drawbar_pull_n),
            ("torque_nm", |x| x.torque_nm),
        ] {
            let v: Array1<f64> = w.iter().map(f).collect();
            d.set_item(name, v.into_pyarray(py))?;
        }
        let terrain: Vec<Option<&str>> = w.iter().map(|x| x.class.map(|c| c.name())).collect();
        d.set_item("terrain", terrain)?;
        Ok(Some(d))
    }

    /// Number of stereo frames.
    #[getter]
    fn n_stereo_frames(&self) -> usize {
        self.log.stereo_frames.as_ref().map_or(0, Vec::len)
    }

    /// The folder the log was read from (`None` for a simulation).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        match &self.pixels {
            Pixels::Folder(p) => Some(p.clone()),
            _ => None,
        }
    }

    /// Stereo frame `k`: `(time_s, left_rgb (H, W, 3) uint8,
    /// points_in_camera_m (H, W, 3) float32, NaN = no range)`; read from
    /// the folder (a pair without range is matched) or rendered.
    fn stereo_frame<'py>(&self, py: Python<'py>, k: usize) -> PyResult<FrameOut<'py>> {
        let n = self.n_stereo_frames();
        let Some(t) = self.log.stereo_frames.as_ref().and_then(|f| f.get(k)) else {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "stereo frame {k}: the log has {n} stereo frames"
            )));
        };
        let mut source = self.frame_source();
        let frame = py
            .detach(|| source.frame(k))
            .map_err(|e| rust_err(&format!("stereo frame {k}"), &e))?;
        let StereoFrame {
            left_rgb,
            points_in_camera_m,
        } = frame;
        Ok((
            secs(*t),
            left_rgb.into_pyarray(py),
            points_in_camera_m.into_pyarray(py),
        ))
    }

    fn __repr__(&self) -> String {
        let l = &self.log;
        let mut streams = Vec::new();
        for (name, present) in [
            ("vibration", l.vibration.is_some()),
            ("torque", l.torque.is_some()),
            ("odometry", l.odometry.is_some()),
            ("sinkage_abs", l.sinkage_abs.is_some()),
            ("stereo_frames", l.stereo_frames.is_some()),
            ("vibration_channels", l.vibration_channels.is_some()),
            ("wheel_torque", l.wheel_torque.is_some()),
        ] {
            if present {
                streams.push(name);
            }
        }
        format!(
            "SensorLog(path={:?}, streams={streams:?}, stereo_frames={})",
            self.path(),
            self.n_stereo_frames()
        )
    }
}

/// Stereo frames of a simulation, rendered on request.
pub(crate) struct RenderedFrames(pub Arc<CameraFrames>);

impl terra_system::events::FrameSource for RenderedFrames {
    fn frame(
        &mut self,
        index: usize,
    ) -> Result<StereoFrame, terra_system::events::FrameFetchError> {
        if index >= self.0.stereo.len() {
            return Err(terra_system::events::FrameFetchError {
                index,
                kind: terra_system::events::FrameFetchErrorKind::Missing,
                message: format!(
                    "stereo frame {index}: the simulation rendered {} frames",
                    self.0.stereo.len()
                ),
            });
        }
        Ok(self.0.render_stereo(index).frame)
    }
}

/// No stereo frames at all.
struct NoFrames;

impl terra_system::events::FrameSource for NoFrames {
    fn frame(
        &mut self,
        index: usize,
    ) -> Result<StereoFrame, terra_system::events::FrameFetchError> {
        Err(terra_system::events::FrameFetchError {
            index,
            kind: terra_system::events::FrameFetchErrorKind::Missing,
            message: format!("stereo frame {index}: the log has no stereo pixels"),
        })
    }
}

impl PySensorLog {
    /// A frame source over this log's pixels.
    pub(crate) fn frame_source(&self) -> Box<dyn terra_system::events::FrameSource + Send> {
        match &self.pixels {
            Pixels::Folder(dir) => Box::new(terra_system::events::LogFrames::new(
                dir,
                &self.log.manifest,
            )),
            Pixels::Rendered(c) => Box::new(RenderedFrames(Arc::clone(c))),
            Pixels::None => Box::new(NoFrames),
        }
    }
}

/// Read the sensor log in folder `path` (`terra_log::read_sensor_log`;
/// never the `truth/` folder). With `load_vibration=False` the microphone
/// stays in its WAV file (`streams()` then reads it on request).
#[pyfunction]
#[pyo3(signature = (path, *, load_vibration = true))]
pub fn read_log(py: Python<'_>, path: PathBuf, load_vibration: bool) -> PyResult<PySensorLog> {
    let options = terra_log::ReadOptions { load_vibration };
    let log = py
        .detach(|| terra_log::read_sensor_log_with(&path, &options))
        .map_err(|e| rust_err(&format!("reading sensor log {}", path.display()), &e))?;
    Ok(PySensorLog {
        log,
        pixels: Pixels::Folder(path),
        true_wheel: None,
    })
}

/// Simulate `scenario` (a built-in name — `beach`, `testbed`, `mars` — or
/// a scenario TOML file) with `seed`, in memory; `distance_m` shortens the
/// traverse. Stereo frames are rendered when asked for (`stereo_frame`,
/// the learner). Of the truth only the wheel state is kept, apart from
/// the sensor streams (`true_wheel_state`).
#[pyfunction]
#[pyo3(signature = (scenario, seed, *, distance_m = None))]
pub fn simulate(
    py: Python<'_>,
    scenario: &str,
    seed: u64,
    distance_m: Option<f64>,
) -> PyResult<PySensorLog> {
    let mut s = terra_sim::Scenario::load(scenario)
        .map_err(|e| rust_err(&format!("loading scenario {scenario}"), &e))?;
    if let Some(d) = distance_m {
        if !(d > 0.0 && d.is_finite()) {
            return Err(error(format!("distance_m must be positive, got {d}")));
        }
        s = s.shortened(d);
    }
    let sim = py
        .detach(|| terra_sim::simulate(&s, seed))
        .map_err(|e| rust_err(&format!("simulating {scenario} (seed {seed})"), &e))?;
    let pixels = match sim.cameras {
        Some(c) => Pixels::Rendered(c),
        None => Pixels::None,
    };
    Ok(PySensorLog {
        log: sim.log,
        pixels,
        true_wheel: sim.truth.wheel_state,
    })
}

/// Names of the built-in scenarios.
#[pyfunction]
pub fn builtin_scenarios() -> String {
    terra_sim::scenario::builtin_names()
}
