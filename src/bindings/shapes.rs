//! `Circle`, `Polygon`, `Ellipse`: exact distance, nearest point and containment,
//! batched over an (M, 2) array in one call.

use super::convert::{pair, points, points_to_numpy, to_numpy, Real};
use super::errors::{invalid, IntoPy};
use super::interrupt;
use crate::error::try_with_capacity;
use crate::obstacles::{Circle, Ellipse, Polygon, Shape};
use numpy::IntoPyArray;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyBool;

/// `f` at every row of `p`, with the GIL released, interruptible, and without aborting
/// when memory is short.
fn batch<T: Send>(
    py: Python<'_>,
    p: &Bound<'_, PyAny>,
    f: impl Fn([f64; 2]) -> T + Sync,
) -> PyResult<Vec<T>> {
    let pts = points(p, "P")?;
    interrupt::detached(py, || -> crate::Result<Vec<T>> {
        let mut out = try_with_capacity("output", pts.len())?;
        for (k, q) in pts.iter().enumerate() {
            if k % 1024 == 0 && crate::interrupt::poll() {
                break;
            }
            out.push(f(*q));
        }
        Ok(out)
    })?
    .py_err()
}

fn batch_distance<'py>(
    py: Python<'py>,
    s: &Shape,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let d = batch(py, p, |q| s.distance(q))?;
    let n = d.len();
    to_numpy(py, d, &[n])
}

fn batch_signed_distance<'py>(
    py: Python<'py>,
    s: &Shape,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let d = batch(py, p, |q| s.signed_distance(q))?;
    let n = d.len();
    to_numpy(py, d, &[n])
}

fn batch_closest<'py>(
    py: Python<'py>,
    s: &Shape,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let c = batch(py, p, |q| s.project(q).closest)?;
    points_to_numpy(py, &c)
}

fn batch_contains<'py>(
    py: Python<'py>,
    s: &Shape,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    // Straight into a numpy bool array: no Python list of M objects in between.
    let c = batch(py, p, |q| s.contains(q))?;
    Ok(c.into_pyarray(py).into_any())
}

fn batch_normals<'py>(
    py: Python<'py>,
    s: &Shape,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let c = batch(py, p, |q| s.project(q).normal)?;
    points_to_numpy(py, &c)
}

macro_rules! shape_class {
    ($t:ty, { $($extra:tt)* }) => {
        #[pymethods]
        impl $t {
            $($extra)*

            /// ρ of eq. (32) for each row of P (M, 2): 0 on or inside the shape.
            #[allow(non_snake_case)]
            fn distance<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                batch_distance(py, &self.inner, P)
            }
            /// The signed distance for each row of P (M, 2): ρ outside, minus the depth
            /// (the distance to the nearest boundary point) inside, 0 on the boundary.
            #[allow(non_snake_case)]
            fn signed_distance<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                batch_signed_distance(py, &self.inner, P)
            }
            /// The nearest boundary point for each row of P (M, 2).
            #[allow(non_snake_case)]
            fn closest_points<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                batch_closest(py, &self.inner, P)
            }
            /// Whether each row of P (M, 2) is on or inside the shape.
            #[allow(non_snake_case)]
            fn contains<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
                batch_contains(py, &self.inner, P)
            }
            /// The outward unit normal at the nearest boundary point (the push direction).
            #[allow(non_snake_case)]
            fn normals<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                batch_normals(py, &self.inner, P)
            }
            /// Axis-aligned bounding box ((xmin, ymin), (xmax, ymax)).
            fn aabb(&self) -> ((f64, f64), (f64, f64)) {
                let (a, b) = self.inner.aabb();
                ((a[0], a[1]), (b[0], b[1]))
            }
            /// r_max of eq. (36), from the shape's centre.
            #[getter]
            fn r_max(&self) -> f64 {
                self.inner.r_max()
            }
        }
    };
}

/// A circle (parry `Ball`).
#[pyclass(name = "Circle", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyCircle {
    inner: Shape,
}

shape_class!(PyCircle, {
    #[new]
    fn new(center: &Bound<'_, PyAny>, radius: Real) -> PyResult<Self> {
        let radius = radius.0;
        let c = pair(center, "center")?;
        Ok(Self {
            inner: Shape::Circle(Circle::new(c, radius).py_err()?),
        })
    }
    #[getter]
    fn center(&self) -> (f64, f64) {
        let c = self.inner.center();
        (c[0], c[1])
    }
    #[getter]
    fn radius(&self) -> f64 {
        self.inner.r_max()
    }
    fn __repr__(&self) -> String {
        let c = self.inner.center();
        format!(
            "Circle(center=({}, {}), radius={})",
            c[0],
            c[1],
            self.inner.r_max()
        )
    }
});

/// A simple polygon; concave ones are split into convex parts.
#[pyclass(name = "Polygon", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyPolygon {
    inner: Shape,
}

impl PyPolygon {
    fn poly(&self) -> &Polygon {
        match &self.inner {
            Shape::Polygon(p) => p,
            _ => unreachable!("PyPolygon always holds a polygon"),
        }
    }
}

shape_class!(PyPolygon, {
    #[new]
    fn new(py: Python<'_>, vertices: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v = points(vertices, "vertices")?;
        let poly = interrupt::detached(py, || Polygon::new(&v))?.py_err()?;
        Ok(Self {
            inner: Shape::Polygon(poly),
        })
    }
    /// The vertices, counter-clockwise (K, 2).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        points_to_numpy(py, self.poly().vertices())
    }
    /// The convex parts, each a (K_i, 2) array, counter-clockwise.
    #[getter]
    fn parts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyArrayDyn<f64>>>> {
        self.poly()
            .parts()
            .iter()
            .map(|p| points_to_numpy(py, p))
            .collect()
    }
    /// Area centroid.
    #[getter]
    fn center(&self) -> (f64, f64) {
        let c = self.inner.center();
        (c[0], c[1])
    }
    fn __repr__(&self) -> String {
        format!(
            "Polygon(<{} vertices, {} convex parts>)",
            self.poly().vertices().len(),
            self.poly().n_parts()
        )
    }
});

/// An ellipse with semi-axes (a, b), rotated by `angle` rad.
#[pyclass(name = "Ellipse", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyEllipse {
    inner: Shape,
}

impl PyEllipse {
    fn ell(&self) -> &Ellipse {
        match &self.inner {
            Shape::Ellipse(e) => e,
            _ => unreachable!("PyEllipse always holds an ellipse"),
        }
    }
}

shape_class!(PyEllipse, {
    #[new]
    #[pyo3(signature = (center, semi_axes, angle = Real(0.0)))]
    fn new(center: &Bound<'_, PyAny>, semi_axes: &Bound<'_, PyAny>, angle: Real) -> PyResult<Self> {
        let angle = angle.0;
        let c = pair(center, "center")?;
        let s = pair(semi_axes, "semi_axes")?;
        Ok(Self {
            inner: Shape::Ellipse(Ellipse::new(c, s, angle).py_err()?),
        })
    }
    #[getter]
    fn center(&self) -> (f64, f64) {
        let c = self.ell().center;
        (c[0], c[1])
    }
    #[getter]
    fn semi_axes(&self) -> (f64, f64) {
        let s = self.ell().semi_axes;
        (s[0], s[1])
    }
    #[getter]
    fn angle(&self) -> f64 {
        self.ell().angle
    }
    fn __repr__(&self) -> String {
        let e = self.ell();
        format!(
            "Ellipse(center=({}, {}), semi_axes=({}, {}), angle={})",
            e.center[0], e.center[1], e.semi_axes[0], e.semi_axes[1], e.angle
        )
    }
});

/// Any of the three shape classes, as a core `Shape`.
pub(crate) fn extract_shape(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Shape> {
    if let Ok(c) = obj.cast::<PyCircle>() {
        return Ok(c.get().inner.clone());
    }
    if let Ok(c) = obj.cast::<PyPolygon>() {
        return Ok(c.get().inner.clone());
    }
    if let Ok(c) = obj.cast::<PyEllipse>() {
        return Ok(c.get().inner.clone());
    }
    Err(invalid(
        key,
        format!(
            "must be a Circle, Polygon or Ellipse, got {}",
            obj.get_type().name()?
        ),
    ))
}

/// A sequence of shapes.
pub(crate) fn extract_shapes(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Shape>> {
    if obj.is_none() {
        return Ok(Vec::new());
    }
    if obj.is_instance_of::<PyBool>() {
        return Err(invalid("obstacles", "must be a sequence of shapes"));
    }
    let mut out = Vec::new();
    for (i, item) in obj
        .try_iter()
        .map_err(|_| invalid("obstacles", "must be a sequence of shapes"))?
        .enumerate()
    {
        out.push(extract_shape(&item?, &format!("obstacles[{i}]"))?);
    }
    Ok(out)
}

/// Wraps a core shape in its Python class.
pub(crate) fn shape_to_py<'py>(py: Python<'py>, s: &Shape) -> PyResult<Bound<'py, PyAny>> {
    Ok(match s {
        Shape::Circle(_) => Bound::new(py, PyCircle { inner: s.clone() })?.into_any(),
        Shape::Polygon(_) => Bound::new(py, PyPolygon { inner: s.clone() })?.into_any(),
        Shape::Ellipse(_) => Bound::new(py, PyEllipse { inner: s.clone() })?.into_any(),
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCircle>()?;
    m.add_class::<PyPolygon>()?;
    m.add_class::<PyEllipse>()?;
    Ok(())
}
