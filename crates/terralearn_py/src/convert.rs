//! Argument checks (dtype, dimensions, shape, contiguity) and error
//! conversion shared by every binding.

use numpy::{Element, PyReadonlyArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    _terralearn,
    TerralearnError,
    pyo3::exceptions::PyValueError,
    "An error reported by terralearn's Rust core; the message is the Rust error's."
);

/// A Rust error as a `TerralearnError`: `context: error: cause: ...`.
pub fn rust_err(context: &str, e: &dyn std::error::Error) -> PyErr {
    let mut message = format!("{context}: {e}");
    let mut source = e.source();
    while let Some(s) = source {
        message.push_str(&format!(": {s}"));
        source = s.source();
    }
    TerralearnError::new_err(message)
}

/// A `TerralearnError` with a plain message.
pub fn error(message: impl Into<String>) -> PyErr {
    TerralearnError::new_err(message.into())
}

/// What `obj` is, for messages: dtype and shape of an array, else its type.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    match (obj.getattr("dtype"), obj.getattr("shape")) {
        (Ok(d), Ok(s)) => format!(
            "an array of dtype {} and shape {}",
            d.str().map(|s| s.to_string()).unwrap_or_default(),
            s.str().map(|s| s.to_string()).unwrap_or_default()
        ),
        _ => format!(
            "a {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "Python object".into())
        ),
    }
}

/// `obj` as a C-contiguous `ndim`-D array of `T` (no copy), or a
/// `TypeError` (dtype, dimensions) / `ValueError` (contiguity) naming
/// `name`. `dtype` is the NumPy name of `T`, for the message.
pub fn array<'py, T: Element, D: ndarray::Dimension>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    dtype: &str,
) -> PyResult<PyReadonlyArray<'py, T, D>> {
    let ndim = D::NDIM.map_or("an".to_string(), |n| format!("a {n}-D"));
    let a: PyReadonlyArray<'py, T, D> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name}: expected {ndim} {dtype} NumPy array, got {}",
            describe(obj)
        ))
    })?;
    if !a.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "{name}: the array must be C-contiguous (pass np.ascontiguousarray({name}))"
        )));
    }
    Ok(a)
}

/// Whether `obj` is an array of dtype `T` with `D`'s dimensions.
pub fn is<T: Element, D: ndarray::Dimension>(obj: &Bound<'_, PyAny>) -> bool {
    obj.extract::<PyReadonlyArray<'_, T, D>>().is_ok()
}

/// A `ValueError` about `name`.
pub fn value_error(name: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {message}"))
}

/// Check that a 2-D array has `cols` columns.
pub fn need_cols(name: &str, shape: &[usize], cols: usize, what: &str) -> PyResult<()> {
    if shape.len() != 2 || shape[1] != cols {
        return Err(value_error(
            name,
            format!("expected shape (N, {cols}) ({what}), got {shape:?}"),
        ));
    }
    Ok(())
}
