//! `ScenarioError(ValueError)` for bad input, `SimulationError(RuntimeError)` for a
//! failure during integration.

use crate::Error;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    swarmsmc,
    ScenarioError,
    PyValueError,
    "Bad input: names the file, the key and the problem."
);
create_exception!(
    swarmsmc,
    SimulationError,
    PyRuntimeError,
    "A failure during integration: names the time and the agent."
);

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    Ok(())
}

/// Maps a core error onto its Python exception.
pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::Invalid { .. } => ScenarioError::new_err(e.to_string()),
        Error::Simulation { .. } => SimulationError::new_err(e.to_string()),
        Error::OutOfMemory { .. } => pyo3::exceptions::PyMemoryError::new_err(e.to_string()),
    }
}

/// A `ScenarioError` for `key`.
pub(crate) fn invalid(key: &str, msg: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(format!("{key}: {msg}"))
}

/// `.map_err(to_py)` in one word.
pub(crate) trait IntoPy<T> {
    fn py_err(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for crate::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}
