//! numpy ↔ Rust. Any array-like is accepted; float64 arrays of any layout take the
//! fast path without a Python-level conversion.

use super::errors::{invalid, IntoPy};
use crate::error::try_with_capacity;
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// Coordinates and lengths beyond this (ft) are refused: squares of larger numbers
/// overflow, and no battlefield is 190 million miles across.
pub(crate) const MAX_COORD: f64 = 1e12;

/// A real-number argument: an int or a float, not a bool (which Python would take as 0/1).
pub(crate) struct Real(pub f64);

impl<'a, 'py> FromPyObject<'a, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if obj.is_instance_of::<pyo3::types::PyBool>() || is_numpy_bool(&obj) {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "expected a real number, got a bool",
            ));
        }
        Ok(Real(obj.extract::<f64>()?))
    }
}

/// A thread count from Python: an integer from `least` to [`MAX_THREADS`], not a bool
/// (`threads=True` is not a count) and not a float (2.5 threads is not a count either);
/// anything else is a `ScenarioError` naming `threads`.
pub(crate) fn thread_count(obj: &Bound<'_, PyAny>, least: usize) -> PyResult<usize> {
    // An integer of any type has `__index__` (a float has not); so has a bool.
    let is_int = obj.hasattr("__index__")?;
    if !is_int || obj.is_instance_of::<pyo3::types::PyBool>() || is_numpy_bool(&obj.as_borrowed()) {
        return Err(invalid(
            "threads",
            format!("must be an integer, got {}", obj.repr()?),
        ));
    }
    let what = || match least {
        0 => format!("must be ≥ 0 (0: the default), got {obj}"),
        _ => format!("must be ≥ {least}, got {obj}"),
    };
    let n: i128 = match obj.extract::<i128>() {
        Ok(n) => n,
        Err(_) if obj.gt(0)? => i128::MAX,
        Err(_) => return Err(invalid("threads", what())),
    };
    if n < least as i128 {
        return Err(invalid("threads", what()));
    }
    if n > MAX_THREADS as i128 {
        return Err(invalid(
            "threads",
            format!("must be ≤ {MAX_THREADS}, got {obj}"),
        ));
    }
    Ok(n as usize)
}

/// The most threads any call may be given: far more than any machine's cores, few
/// enough that a mistyped count does not start a million threads.
pub(crate) const MAX_THREADS: usize = 1024;

/// Whether `obj` is a numpy boolean scalar (`np.bool_`), which converts to 0.0/1.0.
fn is_numpy_bool(obj: &pyo3::Borrowed<'_, '_, PyAny>) -> bool {
    if obj.is_instance_of::<pyo3::types::PyFloat>() || obj.is_instance_of::<pyo3::types::PyInt>() {
        return false;
    }
    obj.get_type()
        .fully_qualified_name()
        .is_ok_and(|n| matches!(n.to_str(), Ok("numpy.bool" | "numpy.bool_")))
}

/// Reads any array-like of floats into an owned ndarray (float64).
pub(crate) fn as_f64<'py>(
    obj: &Bound<'py, PyAny>,
    key: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        return Ok(a);
    }
    let np = obj.py().import("numpy")?;
    // Only real numbers: numpy would parse strings, drop imaginary parts, and take
    // booleans as 0/1 without a word.
    let raw = np
        .call_method1("asarray", (obj,))
        .map_err(|e| invalid(key, format!("must be an array of numbers ({e})")))?;
    let kind: String = raw.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        let dt = raw.getattr("dtype")?.str()?.to_string();
        return Err(invalid(
            key,
            format!("must be an array of real numbers, got dtype {dt}"),
        ));
    }
    let conv = np
        .call_method1("asarray", (raw, "float64"))
        .map_err(|e| invalid(key, format!("must be an array of numbers ({e})")))?;
    conv.extract::<PyReadonlyArrayDyn<'py, f64>>()
        .map_err(|e| invalid(key, e))
}

pub(crate) fn shape_str(s: &[usize]) -> String {
    let inner: Vec<String> = s.iter().map(|d| d.to_string()).collect();
    if inner.len() == 1 {
        format!("({},)", inner[0])
    } else {
        format!("({})", inner.join(", "))
    }
}

fn check_finite(key: &str, v: &[f64]) -> PyResult<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(invalid(
            key,
            format!("must be finite, got {} at index {i}", v[i]),
        ));
    }
    Ok(())
}

fn check_finite_rows(key: &str, xs: &[f64], ys: &[f64]) -> PyResult<()> {
    for (i, (x, y)) in xs.iter().zip(ys).enumerate() {
        if !(x.is_finite() && y.is_finite()) {
            let col = if x.is_finite() { 1 } else { 0 };
            let v = if col == 0 { x } else { y };
            return Err(invalid(
                key,
                format!("must be finite, got {v:?} at [{i}, {col}]"),
            ));
        }
        if x.abs() > MAX_COORD || y.abs() > MAX_COORD {
            return Err(invalid(
                key,
                format!("row {i}: [{x:?}, {y:?}] is beyond ±{MAX_COORD:e} ft"),
            ));
        }
    }
    Ok(())
}

/// An (N, 2) array of finite floats, as points.
pub(crate) fn points(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Vec<[f64; 2]>> {
    let a = as_f64(obj, key)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 2 {
        return Err(invalid(
            key,
            format!("must be an (N, 2) array, got shape {}", shape_str(&shape)),
        ));
    }
    let v = a.as_array();
    let mut out = try_with_capacity(key, shape[0]).py_err()?;
    for row in v.outer_iter() {
        let p = [row[0], row[1]];
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(invalid(
                key,
                format!(
                    "must be finite, got [{}, {}] in row {}",
                    p[0],
                    p[1],
                    out.len()
                ),
            ));
        }
        if p[0].abs() > MAX_COORD || p[1].abs() > MAX_COORD {
            let msg = format!(
                "row {}: [{:?}, {:?}] is beyond ±{MAX_COORD:e} ft",
                out.len(),
                p[0],
                p[1]
            );
            return Err(invalid(key, msg));
        }
        out.push(p);
    }
    Ok(out)
}

/// The number of columns of a 2-D array-like (`None` if it is not one): how the
/// potential's bindings tell planar points from 3-D ones.
pub(crate) fn columns(obj: &Bound<'_, PyAny>) -> Option<usize> {
    let a = as_f64(obj, "X").ok()?;
    let shape = a.shape();
    (shape.len() == 2).then(|| shape[1])
}

/// An (N, 3) array of finite floats within ±[`MAX_COORD`], as 3-D points.
pub(crate) fn points3(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Vec<[f64; 3]>> {
    let a = as_f64(obj, key)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(invalid(
            key,
            format!("must be an (N, 3) array, got shape {}", shape_str(&shape)),
        ));
    }
    let mut out = try_with_capacity(key, shape[0]).py_err()?;
    for row in a.as_array().outer_iter() {
        let p = [row[0], row[1], row[2]];
        if let Some(v) = p.iter().find(|v| !v.is_finite() || v.abs() > MAX_COORD) {
            return Err(invalid(
                key,
                format!(
                    "row {}: {p:?} has {v:?}, not finite within ±{MAX_COORD:e} ft",
                    out.len()
                ),
            ));
        }
        out.push(p);
    }
    Ok(out)
}

/// Structure-of-arrays form of an (N, 2) array.
pub(crate) fn points_soa(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let a = as_f64(obj, key)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != 2 {
        return Err(invalid(
            key,
            format!("must be an (N, 2) array, got shape {}", shape_str(&shape)),
        ));
    }
    let v = a.as_array();
    let n = shape[0];
    let mut xs = try_with_capacity(key, n).py_err()?;
    let mut ys = try_with_capacity(key, n).py_err()?;
    for row in v.outer_iter() {
        xs.push(row[0]);
        ys.push(row[1]);
    }
    check_finite_rows(key, &xs, &ys)?;
    Ok((xs, ys))
}

/// A square (N, N) matrix, row-major.
pub(crate) fn square(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<(usize, Vec<f64>)> {
    let a = as_f64(obj, key)?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[0] != shape[1] {
        return Err(invalid(
            key,
            format!(
                "must be a square (N, N) array, got shape {}",
                shape_str(&shape)
            ),
        ));
    }
    let mut v: Vec<f64> = try_with_capacity(key, a.len()).py_err()?;
    v.extend(a.as_array().iter().copied());
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        let n = shape[0];
        return Err(invalid(
            key,
            format!("must be finite, got {} at [{}, {}]", v[k], k / n, k % n),
        ));
    }
    Ok((shape[0], v))
}

/// A 1-D array of finite floats of length `n` (any length if `None`).
pub(crate) fn vector(obj: &Bound<'_, PyAny>, key: &str, n: Option<usize>) -> PyResult<Vec<f64>> {
    let a = as_f64(obj, key)?;
    let shape = a.shape().to_vec();
    if shape.len() != 1 || n.is_some_and(|n| n != shape[0]) {
        let want = n
            .map(|n| format!("({n},)"))
            .unwrap_or_else(|| "(M,)".into());
        return Err(invalid(
            key,
            format!("must have shape {want}, got shape {}", shape_str(&shape)),
        ));
    }
    let mut v: Vec<f64> = try_with_capacity(key, a.len()).py_err()?;
    v.extend(a.as_array().iter().copied());
    check_finite(key, &v)?;
    Ok(v)
}

/// A pair of finite floats.
pub(crate) fn pair(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<[f64; 2]> {
    let v = vector(obj, key, Some(2))?;
    Ok([v[0], v[1]])
}

/// A row-major flat vector as a numpy array of `shape`.
pub(crate) fn to_numpy<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), v)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// Points as an (M, 2) numpy array.
pub(crate) fn points_to_numpy<'py>(
    py: Python<'py>,
    p: &[[f64; 2]],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut v = try_with_capacity("output", 2 * p.len()).py_err()?;
    v.extend(p.iter().flat_map(|q| [q[0], q[1]]));
    to_numpy(py, v, &[p.len(), 2])
}
