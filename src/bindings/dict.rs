//! Reading the simulator configuration's Python dicts: a key's value, its type, and
//! the errors that name the key (shared by every `parse_*` of the bindings).

use super::convert::Real;
use super::errors::invalid;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The value under `key`, which must be there.
pub(crate) fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| invalid(key, "is missing from the simulator configuration"))
}

/// A finite number under `key`.
pub(crate) fn get_f64(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    let v = get(d, key)?
        .extract::<Real>()
        .map_err(|_| invalid(key, "must be a number"))?
        .0;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be finite, got {v}")))
    }
}

/// The value under `key`, `None` when absent or None.
pub(crate) fn get_opt<'py>(
    d: &Bound<'py, PyDict>,
    key: &str,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(d.get_item(key)?.filter(|v| !v.is_none()))
}

/// A number under `key`, `None` when absent or None; `name` in errors.
pub(crate) fn get_opt_f64(d: &Bound<'_, PyDict>, key: &str, name: &str) -> PyResult<Option<f64>> {
    get_opt(d, key)?
        .map(|v| v.extract::<Real>().map(|r| r.0))
        .transpose()
        .map_err(|_| invalid(name, "must be a number"))
}

/// A string under `key`.
pub(crate) fn get_str(d: &Bound<'_, PyDict>, key: &str) -> PyResult<String> {
    get(d, key)?
        .extract::<String>()
        .map_err(|_| invalid(key, "must be a string"))
}

/// `obj` as a dict, or an error naming `key`.
pub(crate) fn dict<'a, 'py>(
    obj: &'a Bound<'py, PyAny>,
    key: &str,
) -> PyResult<&'a Bound<'py, PyDict>> {
    obj.cast::<PyDict>()
        .map_err(|_| invalid(key, "must be a dict"))
}

/// A number under `key` of `d`, `None` when absent or None; `name` in errors.
pub(crate) fn opt_f64(d: &Bound<'_, PyDict>, key: &str, name: &str) -> PyResult<Option<f64>> {
    get_opt(d, key)?
        .map(|v| v.extract::<Real>().map(|r| r.0))
        .transpose()
        .map_err(|_| invalid(&format!("{name}.{key}"), "must be a number"))
}

/// Refuses a key of `d` that is not in `known` (no setting is silently ignored).
pub(crate) fn known_keys(d: &Bound<'_, PyDict>, name: &str, known: &[&str]) -> PyResult<()> {
    for k in d.keys() {
        let k: String = k
            .extract()
            .map_err(|_| invalid(name, "keys must be strings"))?;
        if !known.contains(&k.as_str()) {
            return Err(invalid(
                &format!("{name}.{k}"),
                format!("unknown key; expected one of {}", known.join(", ")),
            ));
        }
    }
    Ok(())
}

/// [`opt_f64`], or `default` when absent.
pub(crate) fn f64_or(d: &Bound<'_, PyDict>, key: &str, name: &str, default: f64) -> PyResult<f64> {
    Ok(opt_f64(d, key, name)?.unwrap_or(default))
}
