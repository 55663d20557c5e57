//! `SegmentField`: batched segment-against-shape distances for the planner
//! (`swarmsmc.planning.clearance`), computed with the GIL released.

use super::convert::{points, vector};
use super::errors::invalid;
use super::shapes::extract_shapes;
use crate::obstacles::SegmentField;
use numpy::PyArrayDyn;
use pyo3::prelude::*;

/// The known obstacles of a planning query, for distances of many segments at once.
#[pyclass(name = "SegmentField", module = "swarmsmc._core", frozen)]
pub(crate) struct PySegmentField {
    inner: SegmentField,
}

#[pymethods]
impl PySegmentField {
    #[new]
    fn new(shapes: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: SegmentField::new(&extract_shapes(shapes)?),
        })
    }

    /// Number of shapes.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// (M, n) distances of the segments A[m]–B[m] to each shape k, capped at cutoff[k]
    /// (pairs further apart than the cutoff by their boxes read the cutoff). Lower bounds
    /// of the exact distances: exact for circles, within 1e-7 relative otherwise.
    #[allow(non_snake_case)]
    fn distances<'py>(
        &self,
        py: Python<'py>,
        A: &Bound<'py, PyAny>,
        B: &Bound<'py, PyAny>,
        cutoff: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let a = points(A, "A")?;
        let b = points(B, "B")?;
        if a.len() != b.len() {
            return Err(invalid(
                "B",
                format!("must have as many rows as A ({}), got {}", a.len(), b.len()),
            ));
        }
        let n = self.inner.len();
        let cut = vector(cutoff, "cutoff", Some(n))?;
        if let Some(c) = cut.iter().find(|c| **c < 0.0) {
            return Err(invalid("cutoff", format!("must be >= 0, got {c}")));
        }
        let total = a.len().checked_mul(n).filter(|t| *t <= 1 << 31);
        if total.is_none() {
            return Err(pyo3::exceptions::PyMemoryError::new_err(format!(
                "A: {} segments x {n} shapes is too many distances",
                a.len()
            )));
        }
        let d = py.detach(|| self.inner.distances(&a, &b, &cut));
        super::convert::to_numpy(py, d, &[a.len(), n])
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySegmentField>()?;
    Ok(())
}
