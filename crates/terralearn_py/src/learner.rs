//! The online learner of Ch. 5 (`terra_system::learner::Learner`, the 5.2
//! traction learner) as a streaming object: feed it odometry, proprio
//! labels and stereo frames yourself, or step it through a log's events
//! as `terralearn run` does; read its map (`terra_map::MapLayers`) and
//! report at any time.

use std::sync::Mutex;

use ndarray::{Array2, Ix3};
use numpy::{IntoPyArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use terra_core::{Timestamp, TractionClass, frames::Pose};
use terra_log::{PoseSample, StereoFrame};
use terra_system::events::{EventCursor, FrameSource, LogEvents};
use terra_system::learner::{Learner, LearnerConfig, Reclassify};
use terra_system::proprio::{ProprioClass, ProprioLabel, ProprioOutcome};

use crate::convert::{array, error, rust_err, value_error};
use crate::log::PySensorLog;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLearner>()?;
    Ok(())
}

struct State {
    learner: Learner,
    /// The log's events (`repaired_log_events`: the odometry held once),
    /// fed by `step` from `next`.
    events: LogEvents,
    next: EventCursor,
    frames: Box<dyn FrameSource + Send>,
    /// Latest time fed, for the final flush.
    last_time: Timestamp,
}

/// The 5.2 learner (classes A-E from DP/W bounds, visual classifier with
/// novelty, conservative DP/W map) for the rover described by a log.
#[pyclass(name = "Learner", module = "terralearn._terralearn")]
pub struct PyLearner {
    state: Mutex<State>,
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| rust_err("serializing", &e))
}

fn time(t_s: f64, name: &str) -> PyResult<Timestamp> {
    if !t_s.is_finite() {
        return Err(value_error(name, format!("must be finite, got {t_s}")));
    }
    Ok(Timestamp::from_secs_f64(t_s))
}

impl PyLearner {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, State>> {
        self.state
            .lock()
            .map_err(|_| error("the learner was poisoned by an earlier panic"))
    }
}

#[pymethods]
impl PyLearner {
    /// A learner for the rover (camera model, wheel position) of `log`,
    /// whose events (`step`, `run`) are the log's, streams put back in
    /// time order as `terralearn run` does. `seed` seeds every random
    /// choice; `reclassify` is `"memory"` (5.2 default) or `"latest_frame"`.
    #[new]
    #[pyo3(signature = (log, *, seed = 1, reclassify = "memory"))]
    fn new(py: Python<'_>, log: &PySensorLog, seed: u64, reclassify: &str) -> PyResult<Self> {
        let reclassify = match reclassify {
            "memory" => Reclassify::Memory,
            "latest_frame" => Reclassify::LatestFrame,
            other => {
                return Err(value_error(
                    "reclassify",
                    format!("{other:?}: expected \"memory\" or \"latest_frame\""),
                ));
            }
        };
        let config = LearnerConfig::traction()
            .with_seed(seed)
            .with_reclassify(reclassify);
        let mut sensor_log = log.log.clone();
        let frames = log.frame_source();
        let (learner, events) = py.detach(|| {
            let mut learner = Learner::new(config, &sensor_log.manifest)
                .map_err(|e| rust_err("building the 5.2 learner for this log", &e))?;
            let events = learner
                .repaired_log_events(&mut sensor_log)
                .map_err(|e| rust_err("reading the proprioceptive events of the log", &e))?;
            Ok::<_, PyErr>((learner, events))
        })?;
        Ok(PyLearner {
            state: Mutex::new(State {
                learner,
                events,
                next: EventCursor::default(),
                frames,
                last_time: Timestamp::ZERO,
            }),
        })
    }

    /// Events of the log not yet fed by `step`.
    #[getter]
    fn events_left(&self) -> PyResult<usize> {
        let s = self.lock()?;
        Ok(s.events.len() - s.next.taken())
    }

    /// Feed the next `n` events of the log (all with `None`); returns the
    /// frame reports (JSON objects, one per stereo frame fed). At the end
    /// of the log, labels still pending are committed.
    #[pyo3(signature = (n = None))]
    fn step(&self, py: Python<'_>, n: Option<usize>) -> PyResult<Vec<String>> {
        let mut guard = self.lock()?;
        let s = &mut *guard;
        let reports = py.detach(|| {
            let total = s.events.len();
            let end = n.map_or(total, |n| (s.next.taken() + n).min(total));
            let mut reports = Vec::new();
            while s.next.taken() < end {
                let Some(event) = s.events.next_event(&mut s.next) else {
                    break;
                };
                s.last_time = s.last_time.max(event.time());
                if let Some(r) = s.learner.on_event(&event, s.frames.as_mut()) {
                    reports.push(r);
                }
            }
            if s.next.taken() == total && end > 0 {
                s.learner.flush_labels(s.last_time);
            }
            reports
        });
        reports.iter().map(to_json).collect()
    }

    /// A pose estimate at `t_s`: position `[forward, right, down]` m in
    /// the world frame, roll, pitch, yaw rad.
    #[pyo3(signature = (t_s, position_m, yaw_rad, *, roll_rad = 0.0, pitch_rad = 0.0))]
    fn on_odometry(
        &self,
        t_s: f64,
        position_m: [f64; 3],
        yaw_rad: f64,
        roll_rad: f64,
        pitch_rad: f64,
    ) -> PyResult<()> {
        let t = time(t_s, "t_s")?;
        let mut s = self.lock()?;
        s.last_time = s.last_time.max(t);
        s.learner.on_odometry(PoseSample {
            t,
            pose: Pose {
                position_m,
                roll_rad,
                pitch_rad,
                yaw_rad,
            },
        });
        Ok(())
    }

    /// A proprioceptive traction label for the right-front wheel's
    /// interval `[start_s, end_s]`: class `"A"`..`"E"` (Table 5-3) and the
    /// BAS DP/W bounds of the cycle if known.
    #[pyo3(signature = (start_s, end_s, traction_class, *, dpw_lower = None, dpw_upper = None))]
    fn on_proprio(
        &self,
        start_s: f64,
        end_s: f64,
        traction_class: &str,
        dpw_lower: Option<f64>,
        dpw_upper: Option<f64>,
    ) -> PyResult<()> {
        let class = TractionClass::ALL
            .iter()
            .copied()
            .find(|c| format!("{c:?}") == traction_class)
            .ok_or_else(|| {
                value_error(
                    "traction_class",
                    format!("{traction_class:?}: expected one of A, B, C, D, E"),
                )
            })?;
        let (start, end) = (time(start_s, "start_s")?, time(end_s, "end_s")?);
        if end < start {
            return Err(value_error(
                "end_s",
                format!("{end_s} is before start_s {start_s}"),
            ));
        }
        let dpw_bounds = match (dpw_lower, dpw_upper) {
            (Some(l), Some(u)) => Some((l, u)),
            (None, None) => None,
            _ => {
                return Err(value_error(
                    "dpw_lower/dpw_upper",
                    "give both bounds or neither",
                ));
            }
        };
        let mut s = self.lock()?;
        s.last_time = s.last_time.max(end);
        s.learner.on_proprio(&ProprioOutcome::Label(ProprioLabel {
            start,
            end,
            class: ProprioClass::Traction(class),
            probability: None,
            dpw_bounds,
        }));
        Ok(())
    }

    /// One stereo frame at `t_s`: `left_rgb` `(H, W, 3)` uint8 and
    /// `points_in_camera_m` `(H, W, 3)` float32 (left camera frame, NaN =
    /// no range), of the log's stereo camera. Returns the frame report
    /// (JSON object); a bad frame gives a report with the reason.
    fn on_stereo_frame(
        &self,
        py: Python<'_>,
        t_s: f64,
        left_rgb: &Bound<'_, PyAny>,
        points_in_camera_m: &Bound<'_, PyAny>,
    ) -> PyResult<String> {
        let t = time(t_s, "t_s")?;
        let rgb = array::<u8, Ix3>(left_rgb, "left_rgb", "uint8")?;
        let pts = array::<f32, Ix3>(points_in_camera_m, "points_in_camera_m", "float32")?;
        if rgb.shape() != pts.shape() || rgb.shape()[2] != 3 {
            return Err(value_error(
                "points_in_camera_m",
                format!(
                    "shape {:?} must equal left_rgb's {:?}, both (H, W, 3)",
                    pts.shape(),
                    rgb.shape()
                ),
            ));
        }
        let frame = StereoFrame {
            left_rgb: rgb.as_array().to_owned(),
            points_in_camera_m: pts.as_array().to_owned(),
        };
        let mut guard = self.lock()?;
        let s = &mut *guard;
        s.last_time = s.last_time.max(t);
        let report = py.detach(|| s.learner.on_stereo_frame(t, &frame));
        to_json(&report)
    }

    /// Commit labelled patches still waiting for the wheel to leave them.
    fn flush_labels(&self, t_s: f64) -> PyResult<()> {
        let t = time(t_s, "t_s")?;
        self.lock()?.learner.flush_labels(t);
        Ok(())
    }

    /// The learner's report (JSON object): what it did and skipped.
    fn report(&self) -> PyResult<String> {
        to_json(self.lock()?.learner.report())
    }

    /// The map as 2-D arrays `(forward cells, right cells)` plus its
    /// geometry: `origin_index` (patch of cell `[0, 0]`), `cell_size_m`,
    /// `letters` (class code → letter, last `U` = Unknown). `None` before
    /// anything was mapped.
    fn map_layers<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let s = self.lock()?;
        if s.learner.map().is_empty() {
            return Ok(None);
        }
        let l = s
            .learner
            .map()
            .layers()
            .map_err(|e| rust_err("map layers", &e))?;
        drop(s);
        let shape = (l.shape[0], l.shape[1]);
        let d = PyDict::new(py);
        d.set_item("origin_index", (l.origin.forward, l.origin.right))?;
        d.set_item("cell_size_m", l.cell_size_m)?;
        d.set_item("shape", shape)?;
        d.set_item("letters", l.letters.iter().collect::<String>())?;
        macro_rules! layer {
            ($($name:ident),*) => {$(
                let a = Array2::from_shape_vec(shape, l.$name)
                    .map_err(|e| rust_err(stringify!($name), &e))?;
                d.set_item(stringify!($name), a.into_pyarray(py))?;
            )*};
        }
        layer!(
            class_code,
            predicted_code,
            conservative_dpw,
            dpw,
            p_unknown,
            prediction_time_s,
            height_m,
            height_range_m,
            point_count,
            touched,
            proprio_dpw_lower,
            proprio_dpw_upper
        );
        Ok(Some(d))
    }
}
