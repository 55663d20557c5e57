//! `SwarmPotential` (eqs. 6, 7) and the obstacle potential field (eq. 33).

use super::convert::{columns, points, points3, points_soa, square, to_numpy, vector, Real};
use super::errors::{invalid, IntoPy};
use super::interrupt;
use super::shapes::extract_shapes;
use crate::error::try_with_capacity;
use crate::potential::{Khatib, Lattice, ObstacleField, Repulsion, SwarmPotential};
use numpy::PyArrayDyn;
use pyo3::prelude::*;

/// Gazi's swarm potential of eq. (6).
#[pyclass(name = "SwarmPotential", module = "swarmsmc", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PySwarmPotential {
    pub(crate) inner: SwarmPotential,
}

/// A 2-D array with neither 2 nor 3 columns is told that both are accepted.
fn planar_or_3d(e: PyErr, x: &Bound<'_, PyAny>, key: &str) -> PyErr {
    match columns(x) {
        Some(c) if c != 2 => {
            let n = x.len().unwrap_or(0);
            invalid(
                key,
                format!("must be an (N, 2) array, or (N, 3) for a 3-D swarm, got shape ({n}, {c})"),
            )
        }
        _ => e,
    }
}

impl PySwarmPotential {
    /// 3-D points for this potential: eq. (6) only (the lattice has no 3-D form), and
    /// as many as a per-pair potential was made for.
    fn points3(&self, x: &Bound<'_, PyAny>, key: &str) -> PyResult<Vec<[f64; 3]>> {
        if matches!(
            self.inner.repulsion,
            crate::potential::Repulsion::Lattice(_)
        ) {
            return Err(invalid(
                key,
                "the α-lattice has no 3-D form; give (N, 2) points",
            ));
        }
        let p = points3(x, key)?;
        self.inner.check_count(p.len()).py_err()?;
        Ok(p)
    }

    #[allow(non_snake_case)]
    fn gradient3<'py>(
        &self,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let x = self.points3(X, "X")?;
        let pot = &self.inner;
        let g = interrupt::detached(py, || {
            let mut g = vec![[0.0; 3]; x.len()];
            crate::space::gradient(pot, &x, &mut g, &mut vec![f64::INFINITY; x.len()]);
            g
        })?;
        to_numpy(py, g.as_flattened().to_vec(), &[x.len(), 3])
    }

    #[allow(non_snake_case)]
    fn rate3<'py>(
        &self,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
        V: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let x = self.points3(X, "X")?;
        let v = points3(V, "V")?;
        if v.len() != x.len() {
            return Err(invalid(
                "V",
                format!(
                    "must have the shape of X, ({}, 3), got ({}, 3)",
                    x.len(),
                    v.len()
                ),
            ));
        }
        let pot = &self.inner;
        let r = interrupt::detached(py, || {
            let mut r = vec![[0.0; 3]; x.len()];
            crate::space::gradient_rate(pot, &x, &v, &mut r);
            r
        })?;
        to_numpy(py, r.as_flattened().to_vec(), &[x.len(), 3])
    }
}

#[pymethods]
impl PySwarmPotential {
    #[new]
    #[pyo3(signature = (c1 = Real(0.01), c2 = Real(20.0), c3 = Real(1e4)))]
    fn new(c1: Real, c2: Real, c3: Real) -> PyResult<Self> {
        let (c1, c2, c3) = (c1.0, c2.0, c3.0);
        Ok(Self {
            inner: SwarmPotential::new(c1, c2, c3).py_err()?,
        })
    }

    /// Solves eq. (7) for c2 so that pairs settle at `delta`.
    #[staticmethod]
    #[pyo3(signature = (delta, c1 = Real(0.01), c3 = Real(1e4)))]
    fn with_spacing(delta: Real, c1: Real, c3: Real) -> PyResult<Self> {
        let (delta, c1, c3) = (delta.0, c1.0, c3.0);
        Ok(Self {
            inner: SwarmPotential::with_spacing(delta, c1, c3).py_err()?,
        })
    }

    /// Olfati-Saber's α-lattice with spacing `d`, range `r` (ft), bump `h`, σ-norm
    /// `epsilon`, attraction `a` and repulsion `b` (ft/s); None: the documented defaults.
    #[staticmethod]
    #[pyo3(signature = (d, r = None, h = None, epsilon = None, a = None, b = None))]
    fn lattice(
        d: Real,
        r: Option<Real>,
        h: Option<Real>,
        epsilon: Option<Real>,
        a: Option<Real>,
        b: Option<Real>,
    ) -> PyResult<Self> {
        let d = d.0;
        let base = Lattice::with_spacing(d).py_err()?;
        let pick = |v: Option<Real>, dflt: f64| v.map_or(dflt, |x| x.0);
        let lat = Lattice::new(
            d,
            pick(r, base.r),
            pick(h, base.h),
            pick(epsilon, base.eps),
            pick(a, base.a),
            pick(b, base.b),
        )
        .py_err()?;
        Ok(Self {
            inner: SwarmPotential::lattice(lat, 0.01, 2000.0),
        })
    }

    /// The lattice's [d, r, h, epsilon, a, b], or None for eq. (6).
    #[getter]
    fn lattice_parameters(&self) -> Option<Vec<f64>> {
        self.inner
            .as_lattice()
            .map(|l| vec![l.d, l.r, l.h, l.eps, l.a, l.b])
    }

    /// A formation with per-pair spacings `D` (N×N, symmetric).
    #[staticmethod]
    #[pyo3(signature = (D, c1 = Real(0.01), c3 = Real(1e4)))]
    #[allow(non_snake_case)]
    fn formation(D: &Bound<'_, PyAny>, c1: Real, c3: Real) -> PyResult<Self> {
        let (c1, c3) = (c1.0, c3.0);
        let (n, d) = square(D, "D")?;
        Ok(Self {
            inner: SwarmPotential::formation(&d, n, c1, c3).py_err()?,
        })
    }

    #[getter]
    fn c1(&self) -> f64 {
        self.inner.c1
    }

    #[getter]
    fn c3(&self) -> f64 {
        self.inner.c3
    }

    /// The uniform c2, or None for a formation.
    #[getter]
    fn c2(&self) -> Option<f64> {
        match self.inner.repulsion {
            Repulsion::Uniform(c) => Some(c),
            Repulsion::Pairwise { .. } | Repulsion::Lattice(_) => None,
        }
    }

    /// The (N, N) c2_ij matrix of a formation, or None.
    #[getter]
    fn c2_matrix<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        match &self.inner.repulsion {
            Repulsion::Uniform(_) | Repulsion::Lattice(_) => Ok(None),
            Repulsion::Pairwise { n, c2 } => Ok(Some(to_numpy(py, c2.clone(), &[*n, *n])?)),
        }
    }

    /// Eq. (7): sqrt(c3·ln(c2/c1)); None for a formation.
    #[getter]
    fn equilibrium_distance(&self) -> Option<f64> {
        self.inner.equilibrium_distance()
    }

    /// ∇J: row i is ∇_{x_i} J. X is (N, 2), or (N, 3) for a 3-D swarm (eq. 6 in any
    /// dimension; not the lattice).
    #[allow(non_snake_case)]
    fn gradient<'py>(
        &self,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        // The planar path first, as it was; (N, 3) points only when (N, 2) is refused.
        let (xs, ys) = match points_soa(X, "X") {
            Ok(v) => v,
            Err(e) if columns(X) != Some(3) => return Err(planar_or_3d(e, X, "X")),
            Err(_) => return self.gradient3(py, X),
        };
        self.inner.check_count(xs.len()).py_err()?;
        let n = xs.len();
        let work = || -> crate::Result<Vec<f64>> {
            let (gx, gy) = self.inner.try_gradient(&xs, &ys)?;
            interleave(&gx, &gy)
        };
        // Releasing the GIL costs more than the whole gradient for small swarms.
        let out = if n >= 64 {
            interrupt::detached(py, work)?
        } else {
            interrupt::attached(work)?
        };
        to_numpy(py, out.py_err()?, &[n, 2])
    }

    /// J(x) of eq. (1).
    #[allow(non_snake_case)]
    fn energy(&self, py: Python<'_>, X: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (xs, ys) = match points_soa(X, "X") {
            Ok(v) => v,
            Err(e) if columns(X) != Some(3) => return Err(planar_or_3d(e, X, "X")),
            Err(_) => {
                let x = self.points3(X, "X")?;
                return interrupt::detached(py, || crate::space::energy(&self.inner, &x));
            }
        };
        self.inner.check_count(xs.len()).py_err()?;
        if xs.len() >= 64 {
            interrupt::detached(py, || self.inner.energy(&xs, &ys))
        } else {
            interrupt::attached(|| self.inner.energy(&xs, &ys))
        }
    }

    /// The exact d/dt ∇J for positions X moving with velocities V (docs/paper.md).
    #[allow(non_snake_case)]
    fn gradient_rate<'py>(
        &self,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
        V: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (xs, ys) = match points_soa(X, "X") {
            Ok(v) => v,
            Err(e) if columns(X) != Some(3) => return Err(planar_or_3d(e, X, "X")),
            Err(_) => return self.rate3(py, X, V),
        };
        let (vx, vy) = points_soa(V, "V")?;
        if vx.len() != xs.len() {
            return Err(invalid(
                "V",
                format!(
                    "must have the shape of X, ({}, 2), got ({}, 2)",
                    xs.len(),
                    vx.len()
                ),
            ));
        }
        self.inner.check_count(xs.len()).py_err()?;
        let n = xs.len();
        let out = interrupt::detached(py, || -> crate::Result<Vec<f64>> {
            let (ox, oy) = self.inner.try_gradient_rate(&xs, &ys, &vx, &vy)?;
            interleave(&ox, &oy)
        })?;
        to_numpy(py, out.py_err()?, &[n, 2])
    }

    fn __repr__(&self) -> String {
        match &self.inner.repulsion {
            Repulsion::Uniform(c2) => format!(
                "SwarmPotential(c1={}, c2={}, c3={})",
                self.inner.c1, c2, self.inner.c3
            ),
            Repulsion::Pairwise { n, .. } => format!(
                "SwarmPotential.formation(<{n}×{n}>, c1={}, c3={})",
                self.inner.c1, self.inner.c3
            ),
            Repulsion::Lattice(l) => format!(
                "SwarmPotential.lattice(d={}, r={}, h={}, epsilon={}, a={}, b={})",
                l.d, l.r, l.h, l.eps, l.a, l.b
            ),
        }
    }
}

/// Rows (x_i, y_i) of an (N, 2) array, without aborting when memory is short.
fn interleave(xs: &[f64], ys: &[f64]) -> crate::Result<Vec<f64>> {
    let mut out = try_with_capacity("output", 2 * xs.len())?;
    out.extend(xs.iter().zip(ys).flat_map(|(a, b)| [*a, *b]));
    Ok(out)
}

/// Builds an obstacle field from shapes with one η and ρ0 (or one per shape).
pub(crate) fn field_from(
    obstacles: &Bound<'_, PyAny>,
    eta: &Bound<'_, PyAny>,
    influence: &Bound<'_, PyAny>,
) -> PyResult<ObstacleField> {
    let shapes = extract_shapes(obstacles)?;
    let m = shapes.len();
    let per = |obj: &Bound<'_, PyAny>, key: &str| -> PyResult<Vec<f64>> {
        if let Ok(v) = obj.extract::<f64>() {
            Ok(vec![v; m])
        } else {
            vector(obj, key, Some(m))
        }
    };
    let etas = per(eta, "eta")?;
    let rhos = per(influence, "influence")?;
    let params = etas
        .iter()
        .zip(&rhos)
        .map(|(&e, &r)| Khatib::new(e, r))
        .collect::<crate::Result<Vec<_>>>()
        .py_err()?;
    Ok(ObstacleField::new(shapes, params))
}

type ArrayPair<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

/// Default η and ρ0 (SPEC.md `[obstacle_defaults]`) where not given.
pub(crate) fn field_with_defaults<'py>(
    py: Python<'py>,
    obstacles: &Bound<'py, PyAny>,
    eta: Option<&Bound<'py, PyAny>>,
    influence: Option<&Bound<'py, PyAny>>,
) -> PyResult<ObstacleField> {
    let eta_d = 1e9f64.into_pyobject(py)?.into_any();
    let rho_d = 400.0f64.into_pyobject(py)?.into_any();
    field_from(
        obstacles,
        eta.unwrap_or(&eta_d),
        influence.unwrap_or(&rho_d),
    )
}

/// J_obs and ∇J_obs of eq. (33) at points P (M, 2): returns (energy (M,), gradient (M, 2)).
#[pyfunction]
#[pyo3(signature = (P, obstacles, eta = None, influence = None))]
#[allow(non_snake_case)]
fn obstacle_potential<'py>(
    py: Python<'py>,
    P: &Bound<'py, PyAny>,
    obstacles: &Bound<'py, PyAny>,
    eta: Option<&Bound<'py, PyAny>>,
    influence: Option<&Bound<'py, PyAny>>,
) -> PyResult<ArrayPair<'py>> {
    let pts = points(P, "P")?;
    let field = field_with_defaults(py, obstacles, eta, influence)?;
    let (e, g) = interrupt::detached(py, || -> crate::Result<(Vec<f64>, Vec<f64>)> {
        let mut e = try_with_capacity("energy", pts.len())?;
        let mut g = try_with_capacity("gradient", 2 * pts.len())?;
        for p in &pts {
            if crate::interrupt::poll() {
                break;
            }
            let mut gg = [0.0, 0.0];
            e.push(field.accumulate(*p, &mut gg, |_, _| {}));
            g.extend_from_slice(&gg);
        }
        Ok((e, g))
    })?
    .py_err()?;
    Ok((
        to_numpy(py, e, &[pts.len()])?,
        to_numpy(py, g, &[pts.len(), 2])?,
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySwarmPotential>()?;
    m.add_function(wrap_pyfunction!(obstacle_potential, m)?)?;
    // The bounds the constructors check, for the schema to check the same at load.
    use crate::potential::{MAX_C1, MAX_C2, MAX_C3, MAX_ETA, MIN_INFLUENCE};
    for (name, v) in [
        ("MAX_C1", MAX_C1),
        ("MAX_C2", MAX_C2),
        ("MAX_C3", MAX_C3),
        ("MAX_ETA", MAX_ETA),
        ("MIN_INFLUENCE", MIN_INFLUENCE),
    ] {
        m.add(name, v)?;
    }
    Ok(())
}
