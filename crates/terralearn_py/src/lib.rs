//! # terralearn_py — terralearn from Python (`import terralearn`)
//!
//! Brief overview: the PyO3 extension module `terralearn._terralearn`
//! behind the Python package `terralearn` (`python/terralearn/`), built by
//! maturin into an abi3 wheel for CPython ≥ 3.10. It wraps the existing
//! public APIs of the workspace and reimplements nothing, mirroring what
//! the `terralearn` CLI calls so the numbers are identical:
//!
//! * [`features`] — `terra_signal` vibration and torque features,
//!   `terra_vision` color, texture and geometry features (the CLI's
//!   `terralearn features`);
//! * [`svm`] — `terra_learn::svm` training, decision values, labels,
//!   probabilities, LIBSVM model files (the CLI's `terralearn svm`);
//!   the scikit-learn-style `SVC` is Python over it;
//! * [`cluster`] — `terra_learn::kmeans` and `terra_learn::mixture`;
//! * [`mech`] — `terra_mech` DP/W bounds (the CLI's `terralearn mech bounds`);
//! * [`log`] — `terra_log::read_sensor_log` and `terra_sim::simulate` as a
//!   `SensorLog` object whose streams are NumPy arrays;
//! * [`learner`] — `terra_system::learner::Learner` as a streaming object,
//!   its map as 2-D arrays (`terra_map::MapLayers`) and its report.
//!
//! **Invariant:** inputs are checked for dtype, number of dimensions,
//! shape and C-contiguity before any work, with a message naming the
//! argument ([`convert`]); a Rust error becomes
//! `terralearn.TerralearnError` (a `ValueError`) carrying the Rust message
//! and its causes; nothing panics on user input. Long calls (training,
//! feature extraction on images, simulation, learner steps) release the
//! GIL. Every random choice takes a seed argument. No `unsafe` beyond what
//! the PyO3 macros generate.
//!
//! **Boundary:** bindings only; the Python conventions (scikit-learn
//! estimator API, dataclasses, warnings) live in `python/terralearn/`.
//!
//! The crate has no Rust test binary (it would need libpython at run
//! time); it is tested from Python (`tests/*.py`, run by `.ci/run`):
//!
//! ```text
//! $ cd crates/terralearn_py && maturin develop && python -c '
//! import numpy as np, terralearn
//! rgb = np.zeros((48, 64, 3), np.uint8)
//! print(terralearn.texture_features(rgb).shape)'
//! (48, 64, 9)
//! ```
#![deny(missing_docs)]

use pyo3::prelude::*;

pub mod cluster;
pub mod convert;
pub mod features;
pub mod learner;
pub mod log;
pub mod mech;
pub mod svm;

/// The extension module `terralearn._terralearn`.
#[pymodule]
fn _terralearn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "TerralearnError",
        m.py().get_type::<convert::TerralearnError>(),
    )?;
    features::register(m)?;
    svm::register(m)?;
    cluster::register(m)?;
    mech::register(m)?;
    log::register(m)?;
    learner::register(m)?;
    Ok(())
}
