//! `terra_mech` DP/W bounds (Ch. 4), with the fields of `terralearn mech
//! bounds --json`.

use pyo3::prelude::*;
use serde_json::{Value, json};
use terra_mech::{
    AbsoluteSinkageMeasurement, BoundsConfig, BoundsOutcome, RelativeSinkageMeasurement,
    SlipMeasurement, TORTOISE_WHEEL, WheelGeometry, bas_bounds, brs_bounds, cras_bounds,
};

use crate::convert::{rust_err, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dpw_bounds_json, m)?)?;
    Ok(())
}

fn need(v: Option<f64>, name: &str, model: &str) -> PyResult<f64> {
    v.ok_or_else(|| value_error(name, format!("model={model:?} needs {name}")))
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<Value> {
    serde_json::to_value(v).map_err(|e| rust_err("serializing", &e))
}

/// DP/W lower and upper bounds from torque and sinkage (`model` `"cras"`,
/// `"bas"`: one slip and absolute sinkage; `"brs"`: two slips and the
/// relative sinkage) as the JSON object of `terralearn mech bounds --json`
/// (`feasible`, `lower`, `upper`, the optima's parameters, ...).
#[pyfunction]
#[pyo3(signature = (model, *, torque_nm = None, load_n = None, sinkage_m = None, slip = None, slip1 = None, torque1_nm = None, load1_n = None, slip2 = None, torque2_nm = None, load2_n = None, relative_sinkage_m = None, radius_m = TORTOISE_WHEEL.radius_m, width_m = TORTOISE_WHEEL.width_m, starts = BoundsConfig::default().starts, seed = BoundsConfig::default().seed))]
#[allow(clippy::too_many_arguments)]
pub fn dpw_bounds_json(
    py: Python<'_>,
    model: &str,
    torque_nm: Option<f64>,
    load_n: Option<f64>,
    sinkage_m: Option<f64>,
    slip: Option<f64>,
    slip1: Option<f64>,
    torque1_nm: Option<f64>,
    load1_n: Option<f64>,
    slip2: Option<f64>,
    torque2_nm: Option<f64>,
    load2_n: Option<f64>,
    relative_sinkage_m: Option<f64>,
    radius_m: f64,
    width_m: f64,
    starts: usize,
    seed: u64,
) -> PyResult<String> {
    let wheel = WheelGeometry {
        radius_m,
        width_m,
        // The estimators ignore grousers (as the thesis did).
        grouser_count: 0,
        grouser_height_m: 0.0,
    };
    wheel
        .validate()
        .map_err(|e| rust_err("bad wheel geometry (radius_m, width_m)", &e))?;
    let config = BoundsConfig {
        starts,
        seed,
        ..BoundsConfig::default()
    };
    let mut report = json!({
        "model": model,
        "wheel_radius_m": radius_m,
        "wheel_width_m": width_m,
    });
    let fields: Value = match model {
        "cras" | "bas" => {
            let m = AbsoluteSinkageMeasurement {
                torque_nm: need(torque_nm, "torque_nm", model)?,
                load_n: need(load_n, "load_n", model)?,
                sinkage_m: need(sinkage_m, "sinkage_m", model)?,
                slip: need(slip, "slip", model)?,
            };
            report["measurement"] = to_json(&m)?;
            if model == "cras" {
                let b = cras_bounds(&m, &wheel)
                    .map_err(|e| rust_err("invalid CRAS measurement", &e))?;
                let theta1 = m
                    .theta1_rad(&wheel)
                    .map_err(|e| rust_err("invalid CRAS measurement", &e))?;
                json!({"feasible": true, "lower": b.lower, "upper": b.upper, "cras_theta1_rad": theta1})
            } else {
                let outcome = py
                    .detach(|| bas_bounds(&m, &wheel, &config))
                    .map_err(|e| rust_err("invalid BAS measurement", &e))?;
                outcome_fields(&outcome)?
            }
        }
        "brs" => {
            let m = RelativeSinkageMeasurement {
                first: SlipMeasurement {
                    slip: need(slip1, "slip1", model)?,
                    torque_nm: need(torque1_nm, "torque1_nm", model)?,
                    load_n: need(load1_n.or(load_n), "load1_n (or load_n)", model)?,
                },
                second: SlipMeasurement {
                    slip: need(slip2, "slip2", model)?,
                    torque_nm: need(torque2_nm, "torque2_nm", model)?,
                    load_n: need(load2_n.or(load_n), "load2_n (or load_n)", model)?,
                },
                relative_sinkage_m: need(relative_sinkage_m, "relative_sinkage_m", model)?,
            };
            report["measurement"] = to_json(&m)?;
            let outcome = py
                .detach(|| brs_bounds(&m, &wheel, &config))
                .map_err(|e| rust_err("invalid BRS measurement", &e))?;
            outcome_fields(&outcome)?
        }
        other => {
            return Err(value_error(
                "model",
                format!("{other:?}: expected \"cras\", \"bas\" or \"brs\""),
            ));
        }
    };
    if let (Value::Object(r), Value::Object(f)) = (&mut report, fields) {
        r.extend(f);
    }
    serde_json::to_string(&report).map_err(|e| rust_err("serializing", &e))
}

fn outcome_fields(outcome: &BoundsOutcome) -> PyResult<Value> {
    let s = outcome.summary();
    Ok(match outcome {
        BoundsOutcome::Bounded(b) => json!({
            "feasible": s.feasible, "lower": s.lower, "upper": s.upper,
            "lower_optimum": to_json(&b.lower)?, "upper_optimum": to_json(&b.upper)?,
            "feasible_starts": b.feasible_starts, "starts": b.starts,
        }),
        BoundsOutcome::NoMatchingTerrain(n) => json!({
            "feasible": s.feasible, "lower": s.lower, "upper": s.upper,
            "starts": n.attempts, "best_residual": n.best_residual,
        }),
    })
}
