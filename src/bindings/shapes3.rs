//! `Sphere`, `Cuboid`, `Cylinder`, `Prism`: the 3-D obstacles of `crate::obstacles3d`,
//! with the queries of the 2-D shapes (distance, signed distance, nearest boundary
//! point, containment, outward normal) for one point `[x, y, z]` or an (M, 3) array.

use super::convert::{as_f64, pair, shape_str, Real};
use super::errors::{invalid, IntoPy};
use super::interrupt;
use super::shapes::{extract_shape, shape_to_py};
use crate::error::{finite, try_with_capacity};
use crate::obstacles::{check_length, MAX_COORD};
use crate::obstacles3d::{Projection3, Shape3, P3};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

/// Query points: one `[x, y, z]` (`single`) or the rows of an (M, 3) array.
struct Query {
    points: Vec<P3>,
    single: bool,
}

/// `[x, y, z]` or an (M, 3) array of finite coordinates within ±1e12 ft.
fn query(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Query> {
    let a = as_f64(obj, key)?;
    let shape = a.shape().to_vec();
    let single = shape == [3];
    if !(single || (shape.len() == 2 && shape[1] == 3)) {
        return Err(invalid(
            key,
            format!(
                "must be a point [x, y, z] or an (M, 3) array, got shape {}",
                shape_str(&shape)
            ),
        ));
    }
    let flat: Vec<f64> = a.as_array().iter().copied().collect();
    let mut points = try_with_capacity(key, flat.len() / 3).py_err()?;
    for (i, c) in flat.chunks_exact(3).enumerate() {
        let p = [c[0], c[1], c[2]];
        if p.iter().any(|x| !x.is_finite()) {
            let row = if single {
                String::new()
            } else {
                format!(" in row {i}")
            };
            return Err(invalid(
                key,
                format!("must be finite, got [{}, {}, {}]{row}", p[0], p[1], p[2]),
            ));
        }
        if p.iter().any(|x| x.abs() > MAX_COORD) {
            return Err(invalid(
                key,
                format!("[{}, {}, {}] is beyond ±{MAX_COORD:e} ft", p[0], p[1], p[2]),
            ));
        }
        points.push(p);
    }
    Ok(Query { points, single })
}

/// `f` of every query point, with the GIL released and interruptible.
fn each<T: Send>(py: Python<'_>, q: &Query, f: impl Fn(P3) -> T + Sync) -> PyResult<Vec<T>> {
    interrupt::detached(py, || -> crate::Result<Vec<T>> {
        let mut out = try_with_capacity("output", q.points.len())?;
        for (k, p) in q.points.iter().enumerate() {
            if k % 1024 == 0 && crate::interrupt::poll() {
                break;
            }
            out.push(f(*p));
        }
        Ok(out)
    })?
    .py_err()
}

/// `f` of each query point in `P`: a scalar for one point, a 1-D array for (M, 3).
#[allow(non_snake_case)]
fn per_point<'py, T>(
    py: Python<'py>,
    P: &Bound<'py, PyAny>,
    f: impl Fn(P3) -> T + Sync,
) -> PyResult<Bound<'py, PyAny>>
where
    T: numpy::Element + Copy + Send + IntoPyObject<'py>,
{
    let q = query(P, "P")?;
    let v = each(py, &q, f)?;
    scalars(py, &q, v)
}

/// A scalar for one point, a 1-D array for (M, 3).
fn scalars<'py, T>(py: Python<'py>, q: &Query, v: Vec<T>) -> PyResult<Bound<'py, PyAny>>
where
    T: numpy::Element + Copy + IntoPyObject<'py>,
{
    if q.single {
        return v[0].into_bound_py_any(py);
    }
    Ok(Array1::from(v).into_pyarray(py).into_any())
}

/// A (3,) array for one point, an (M, 3) array for (M, 3).
fn vectors<'py>(py: Python<'py>, q: &Query, v: Vec<P3>) -> PyResult<Bound<'py, PyAny>> {
    if q.single {
        return Ok(Array1::from(v[0].to_vec()).into_pyarray(py).into_any());
    }
    let n = v.len();
    let flat: Vec<f64> = v.into_iter().flatten().collect();
    let a = Array2::from_shape_vec((n, 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// A finite `[x, y, z]` within ±1e12 ft.
fn point3(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<P3> {
    let shape = as_f64(obj, key)?.shape().to_vec();
    if shape != [3] {
        return Err(invalid(
            key,
            format!("must be a point [x, y, z], got shape {}", shape_str(&shape)),
        ));
    }
    Ok(query(obj, key)?.points[0])
}

fn t3(p: P3) -> (f64, f64, f64) {
    (p[0], p[1], p[2])
}

macro_rules! shape3_class {
    ($t:ty, { $($extra:tt)* }) => {
        #[pymethods]
        impl $t {
            $($extra)*

            /// ρ of eq. (32) at `P` ([x, y, z] or (M, 3)): 0 on or inside the solid.
            #[allow(non_snake_case)]
            fn distance<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
                per_point(py, P, |p| self.inner.distance(p))
            }
            /// ρ outside, minus the depth (distance to the nearest boundary point)
            /// inside, 0 on the boundary.
            #[allow(non_snake_case)]
            fn signed_distance<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
                per_point(py, P, |p| self.inner.signed_distance(p))
            }
            /// Whether each point is on or inside the (closed) solid.
            #[allow(non_snake_case)]
            fn contains<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
                per_point(py, P, |p| self.inner.contains(p))
            }
            /// The nearest point of the boundary surface (also from inside).
            #[allow(non_snake_case)]
            fn closest_points<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
                let q = query(P, "P")?;
                let v = each(py, &q, |p| self.inner.project(p).closest)?;
                vectors(py, &q, v)
            }
            /// The outward unit normal at the nearest boundary point (the push direction).
            #[allow(non_snake_case)]
            fn normals<'py>(&self, py: Python<'py>, P: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
                let q = query(P, "P")?;
                let v = each(py, &q, |p| self.inner.project(p).normal)?;
                vectors(py, &q, v)
            }
            /// For one point `[x, y, z]`: (the nearest boundary point as a (3,) array,
            /// whether the point is on or inside the solid).
            fn project<'py>(&self, py: Python<'py>, p: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, bool)> {
                let pr: Projection3 = self.inner.project(point3(p, "p")?);
                Ok((Array1::from(pr.closest.to_vec()).into_pyarray(py).into_any(), pr.inside))
            }
            /// Axis-aligned bounding box ((xmin, ymin, zmin), (xmax, ymax, zmax)).
            fn aabb(&self) -> ((f64, f64, f64), (f64, f64, f64)) {
                let (a, b) = self.inner.aabb();
                (t3(a), t3(b))
            }
        }
    };
}

/// A ball of `radius` about `center` (parry `Ball`).
#[pyclass(name = "Sphere", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PySphere {
    inner: Shape3,
    center: P3,
    radius: f64,
}

shape3_class!(PySphere, {
    #[new]
    fn new(center: &Bound<'_, PyAny>, radius: Real) -> PyResult<Self> {
        let c = point3(center, "center")?;
        Ok(Self {
            inner: Shape3::sphere(c, radius.0).py_err()?,
            center: c,
            radius: radius.0,
        })
    }
    #[getter]
    fn center(&self) -> (f64, f64, f64) {
        t3(self.center)
    }
    #[getter]
    fn radius(&self) -> f64 {
        self.radius
    }
    fn __repr__(&self) -> String {
        let c = self.center;
        format!(
            "Sphere(center=({}, {}, {}), radius={})",
            c[0], c[1], c[2], self.radius
        )
    }
});

/// A box of full `size` (lx, ly, lz) about `center`, turned by `angle_deg` about the
/// vertical (parry `Cuboid`).
#[pyclass(name = "Cuboid", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyCuboid {
    inner: Shape3,
    center: P3,
    size: P3,
    angle_deg: f64,
}

shape3_class!(PyCuboid, {
    #[new]
    #[pyo3(signature = (center, size, angle_deg = Real(0.0)))]
    fn new(center: &Bound<'_, PyAny>, size: &Bound<'_, PyAny>, angle_deg: Real) -> PyResult<Self> {
        let c = point3(center, "center")?;
        let s = point3(size, "size")?;
        for (i, l) in s.iter().enumerate() {
            check_length(&format!("size[{i}]"), *l).py_err()?;
        }
        let a = finite("angle_deg", angle_deg.0).py_err()?;
        let half = [0.5 * s[0], 0.5 * s[1], 0.5 * s[2]];
        Ok(Self {
            inner: Shape3::cuboid(c, half, a.to_radians()).py_err()?,
            center: c,
            size: s,
            angle_deg: a,
        })
    }
    #[getter]
    fn center(&self) -> (f64, f64, f64) {
        t3(self.center)
    }
    /// The full lengths along the box's own axes, ft.
    #[getter]
    fn size(&self) -> (f64, f64, f64) {
        t3(self.size)
    }
    /// The yaw about the vertical, degrees counter-clockwise seen from above.
    #[getter]
    fn angle_deg(&self) -> f64 {
        self.angle_deg
    }
    fn __repr__(&self) -> String {
        let (c, s) = (self.center, self.size);
        format!(
            "Cuboid(center=({}, {}, {}), size=({}, {}, {}), angle_deg={})",
            c[0], c[1], c[2], s[0], s[1], s[2], self.angle_deg
        )
    }
});

/// A solid vertical cylinder on the axis `center` (x, y), from `floor` to `ceiling`.
#[pyclass(name = "Cylinder", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyCylinder {
    inner: Shape3,
    center: [f64; 2],
    radius: f64,
    floor: f64,
    ceiling: f64,
}

shape3_class!(PyCylinder, {
    #[new]
    fn new(center: &Bound<'_, PyAny>, radius: Real, floor: Real, ceiling: Real) -> PyResult<Self> {
        let c = pair(center, "center")?;
        Ok(Self {
            inner: Shape3::cylinder(c, radius.0, floor.0, ceiling.0).py_err()?,
            center: c,
            radius: radius.0,
            floor: floor.0,
            ceiling: ceiling.0,
        })
    }
    /// The vertical axis (x, y).
    #[getter]
    fn center(&self) -> (f64, f64) {
        (self.center[0], self.center[1])
    }
    #[getter]
    fn radius(&self) -> f64 {
        self.radius
    }
    #[getter]
    fn floor(&self) -> f64 {
        self.floor
    }
    #[getter]
    fn ceiling(&self) -> f64 {
        self.ceiling
    }
    fn __repr__(&self) -> String {
        let c = self.center;
        format!(
            "Cylinder(center=({}, {}), radius={}, floor={}, ceiling={})",
            c[0], c[1], self.radius, self.floor, self.ceiling
        )
    }
});

/// A 2-D `Circle`, `Polygon` or `Ellipse` extruded from `floor` to `ceiling`.
#[pyclass(name = "Prism", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyPrism {
    inner: Shape3,
    floor: f64,
    ceiling: f64,
}

impl PyPrism {
    fn footprint(&self) -> &crate::obstacles::Shape {
        match &self.inner {
            Shape3::Prism(p) => p.footprint(),
            _ => unreachable!("PyPrism always holds a prism"),
        }
    }
}

shape3_class!(PyPrism, {
    #[new]
    fn new(shape: &Bound<'_, PyAny>, floor: Real, ceiling: Real) -> PyResult<Self> {
        let footprint = extract_shape(shape, "shape")?;
        Ok(Self {
            inner: Shape3::prism(footprint, floor.0, ceiling.0).py_err()?,
            floor: floor.0,
            ceiling: ceiling.0,
        })
    }
    /// The 2-D footprint (a new `Circle`, `Polygon` or `Ellipse` on each read).
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        shape_to_py(py, self.footprint())
    }
    #[getter]
    fn floor(&self) -> f64 {
        self.floor
    }
    #[getter]
    fn ceiling(&self) -> f64 {
        self.ceiling
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = shape_to_py(py, self.footprint())?.repr()?.to_string();
        Ok(format!(
            "Prism({s}, floor={}, ceiling={})",
            self.floor, self.ceiling
        ))
    }
});

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySphere>()?;
    m.add_class::<PyCuboid>()?;
    m.add_class::<PyCylinder>()?;
    m.add_class::<PyPrism>()?;
    Ok(())
}
