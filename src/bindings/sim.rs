//! `aggregate` (eq. 9), `round_path`, and the closed-loop `Simulator`.

use super::convert::{pair, points, points_to_numpy, square, to_numpy, vector, Real};
use super::errors::{invalid, IntoPy};
use super::potential::{field_with_defaults, PySwarmPotential};
use super::shapes::{extract_shape, shape_to_py};
use crate::control::{Gain, Smc, Switching};
use crate::dynamics::{Integrator, Limits, Uncertainty};
use crate::guidance::{Guidance, RoundedPath};
use crate::potential::{Khatib, SwarmPotential};
use crate::sim::{
    aggregate_until as core_aggregate, Failure, Model, ObstacleSpec, SimConfig, Simulator,
};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Integrates eq. (9) and returns the (steps+1, N, 2) positions.
#[pyfunction]
#[pyo3(signature = (X0, potential, v_cmd = None, dt = Real(0.05), steps = 2000, obstacles = None, integrator = "rk4", eta = None, influence = None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn aggregate<'py>(
    py: Python<'py>,
    X0: &Bound<'py, PyAny>,
    potential: PySwarmPotential,
    v_cmd: Option<&Bound<'py, PyAny>>,
    dt: Real,
    steps: i64,
    obstacles: Option<&Bound<'py, PyAny>>,
    integrator: &str,
    eta: Option<&Bound<'py, PyAny>>,
    influence: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let dt = dt.0;
    let x0 = points(X0, "X0")?;
    if steps < 0 {
        return Err(invalid("steps", format!("must be ≥ 0, got {steps}")));
    }
    let v = match v_cmd {
        Some(v) => pair(v, "v_cmd")?,
        None => [0.0, 0.0],
    };
    let integ = Integrator::parse(integrator).py_err()?;
    let none = py.None().into_bound(py);
    let field = field_with_defaults(py, obstacles.unwrap_or(&none), eta, influence)?;
    let n = x0.len();
    let steps = steps as usize;
    // Ctrl-C: the loop asks for the GIL every 64 steps (at most every 50 ms) to look.
    let mut last = std::time::Instant::now();
    let stop = || {
        if last.elapsed() < std::time::Duration::from_millis(50) {
            return false;
        }
        last = std::time::Instant::now();
        Python::attach(|py| {
            py.check_signals().is_err_and(|e| {
                e.restore(py);
                true
            })
        })
    };
    let (out, stopped) = py
        .detach(|| core_aggregate(&x0, &potential.inner, v, dt, steps, &field, integ, stop))
        .py_err()?;
    if stopped {
        return Err(PyErr::take(py)
            .unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted")));
    }
    to_numpy(py, out, &[steps + 1, n, 2])
}

/// Rounds the corners of a polyline into arcs and samples it every `spacing` ft.
#[pyfunction]
#[pyo3(signature = (waypoints, turn_radius, spacing = 50.0))]
fn round_path<'py>(
    py: Python<'py>,
    waypoints: &Bound<'py, PyAny>,
    turn_radius: f64,
    spacing: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let w = points(waypoints, "waypoints")?;
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(invalid("spacing", format!("must be > 0, got {spacing}")));
    }
    let p = RoundedPath::new(&w, turn_radius).py_err()?;
    if p.length() / spacing > 1e7 {
        return Err(invalid(
            "spacing",
            format!("{spacing} ft is too fine for a path of {} ft", p.length()),
        ));
    }
    points_to_numpy(py, &p.sample(spacing))
}

fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| invalid(key, "is missing from the simulator configuration"))
}

fn get_f64(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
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

fn get_opt<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(d.get_item(key)?.filter(|v| !v.is_none()))
}

fn get_str(d: &Bound<'_, PyDict>, key: &str) -> PyResult<String> {
    get(d, key)?
        .extract::<String>()
        .map_err(|_| invalid(key, "must be a string"))
}

fn parse_config(d: &Bound<'_, PyDict>) -> PyResult<SimConfig> {
    let model = match get_str(d, "model")?.as_str() {
        "point-mass" => Model::PointMass,
        "kinematic" => Model::Kinematic,
        s => {
            return Err(invalid(
                "swarm.model",
                format!("must be \"point-mass\" or \"kinematic\", got {s:?}"),
            ))
        }
    };
    let integrator = Integrator::parse(&get_str(d, "integrator")?).py_err()?;
    let positions = points(&get(d, "positions")?, "swarm.positions")?;
    let n = positions.len();
    let speeds = vector(&get(d, "speeds")?, "swarm.speed", Some(n))?;
    let headings = vector(&get(d, "headings")?, "swarm.heading_deg", Some(n))?;
    let c1 = get_f64(d, "c1")?;
    let c3 = get_f64(d, "c3")?;
    let potential = match get_opt(d, "formation")? {
        Some(f) => {
            let (m, dm) = square(&f, "swarm.formation")?;
            SwarmPotential::formation(&dm, m, c1, c3).py_err()?
        }
        None => SwarmPotential::new(c1, get_f64(d, "c2")?, c3).py_err()?,
    };
    let limits = Limits {
        v_min: get_f64(d, "v_min")?,
        v_max: get_f64(d, "v_max")?,
        u1_max: get_f64(d, "u1_max")?,
        u2_max: get_f64(d, "u2_max")?,
    };
    let uncertainty = Uncertainty {
        amplitude: pair(&get(d, "f_amplitude")?, "uncertainty.amplitude")?,
        omega: pair(&get(d, "f_omega")?, "uncertainty.omega")?,
    };
    let ph = points(&get(d, "phases")?, "uncertainty.phase")?;
    if ph.len() != n {
        return Err(invalid(
            "uncertainty.phase",
            format!("need one pair per UAV ({n}), got {}", ph.len()),
        ));
    }
    let gain_obj = get(d, "gain")?;
    let gain = if let Ok(v) = gain_obj.extract::<f64>() {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid("controller.gain", format!("must be ≥ 0, got {v}")));
        }
        Gain::Constant(v)
    } else {
        match gain_obj
            .extract::<String>()
            .map_err(|_| {
                invalid(
                    "controller.gain",
                    "must be \"equivalent\", \"paper\" or a number",
                )
            })?
            .as_str()
        {
            "equivalent" => Gain::Equivalent,
            "paper" => Gain::Paper,
            s => {
                return Err(invalid(
                    "controller.gain",
                    format!("must be \"equivalent\", \"paper\" or a number, got {s:?}"),
                ))
            }
        }
    };
    let phi = get_f64(d, "boundary_layer")?;
    let switching = match get_str(d, "switching")?.as_str() {
        "sign" => Switching::Sign,
        "sat" => Switching::Sat(crate::error::positive("controller.boundary_layer", phi).py_err()?),
        "tanh" => {
            Switching::Tanh(crate::error::positive("controller.boundary_layer", phi).py_err()?)
        }
        s => {
            return Err(invalid(
                "controller.switching",
                format!("must be \"sign\", \"sat\" or \"tanh\", got {s:?}"),
            ))
        }
    };
    let epsilon = get_f64(d, "epsilon")?;
    let g = get(d, "guidance")?;
    let g = g
        .cast::<PyDict>()
        .map_err(|_| invalid("guidance", "must be a dict"))?;
    let guidance = match get_str(g, "kind")?.as_str() {
        "constant" => Guidance::Constant {
            v: pair(&get(g, "v")?, "guidance.v")?,
            origin: pair(&get(g, "origin")?, "guidance.origin")?,
        },
        "goal" => Guidance::Goal {
            goal: pair(&get(g, "goal")?, "mission.goal")?,
            speed: get_f64(g, "speed")?,
            gain: get_f64(g, "gain")?,
        },
        "path" => {
            let w = points(&get(g, "waypoints")?, "mission.waypoints")?;
            let path = RoundedPath::new(&w, get_f64(g, "turn_radius")?).py_err()?;
            Guidance::Path {
                path,
                speed: get_f64(g, "speed")?,
                gain: get_f64(g, "gain")?,
                max_correction: get_f64(g, "max_correction")?,
            }
        }
        s => return Err(invalid("guidance.kind", format!("unknown guidance {s:?}"))),
    };
    let goal = match get_opt(d, "goal")? {
        Some(v) => Some(pair(&v, "mission.goal")?),
        None => None,
    };
    let mut obstacles = Vec::new();
    let list = get(d, "obstacles")?;
    let list = list
        .cast::<PyList>()
        .map_err(|_| invalid("obstacles", "must be a list"))?;
    for (i, item) in list.iter().enumerate() {
        let key = format!("obstacle[{i}]");
        let od = item
            .cast::<PyDict>()
            .map_err(|_| invalid(&key, "must be a dict"))?;
        let shape = extract_shape(&get(od, "shape")?, &format!("{key}.shape"))?;
        let khatib = Khatib::new(get_f64(od, "eta")?, get_f64(od, "influence")?)
            .map_err(|e| invalid(&key, e))?;
        let appear_at = get_opt(od, "appear_at")?
            .map(|v| v.extract::<f64>())
            .transpose()
            .map_err(|_| invalid(&format!("{key}.appear_at"), "must be a number"))?;
        let detect_range = get_opt(od, "detect_range")?
            .map(|v| v.extract::<f64>())
            .transpose()
            .map_err(|_| invalid(&format!("{key}.detect_range"), "must be a number"))?;
        let reshape = get(od, "reshape")?
            .extract::<bool>()
            .map_err(|_| invalid(&format!("{key}.reshape"), "must be true or false"))?;
        obstacles.push(ObstacleSpec {
            shape,
            khatib,
            appear_at,
            detect_range,
            reshape,
        });
    }
    let mut failures = Vec::new();
    let fl = get(d, "failures")?;
    for (i, item) in fl.try_iter()?.enumerate() {
        let (agent, at): (i64, f64) = item?
            .extract()
            .map_err(|_| invalid(&format!("failure[{i}]"), "must be (agent, at)"))?;
        if agent < 0 {
            return Err(invalid(
                &format!("failure[{i}].agent"),
                format!("must be ≥ 0, got {agent}"),
            ));
        }
        failures.push(Failure {
            agent: agent as usize,
            at,
        });
    }
    let record_every = get(d, "record_every")?
        .extract::<i64>()
        .map_err(|_| invalid("sim.record_every", "must be an integer"))?;
    if record_every < 1 {
        return Err(invalid(
            "sim.record_every",
            format!("must be ≥ 1, got {record_every}"),
        ));
    }
    Ok(SimConfig {
        model,
        integrator,
        dt: get_f64(d, "dt")?,
        duration: get_f64(d, "duration")?,
        record_every: record_every as usize,
        positions,
        speeds,
        headings,
        potential,
        limits,
        uncertainty,
        phases: ph,
        controller: Smc {
            gain,
            switching,
            epsilon,
        },
        guidance,
        goal,
        goal_tolerance: get_f64(d, "goal_tolerance")?,
        obstacles,
        failures,
        collision_distance: get_f64(d, "collision_distance")?,
    })
}

/// The closed loop, stepped in Rust with the GIL released.
#[pyclass(name = "Simulator", module = "swarmsmc._core")]
pub(crate) struct PySimulator {
    inner: Simulator,
}

#[pymethods]
impl PySimulator {
    #[new]
    fn new(config: &Bound<'_, PyDict>) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        Ok(Self {
            inner: Simulator::new(cfg).py_err()?,
        })
    }

    /// Advances up to `n` steps (fewer if the run ends); returns the steps taken.
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<u64> {
        if n < 0 {
            return Err(invalid("n", format!("must be ≥ 0, got {n}")));
        }
        // In chunks, looking for Ctrl-C between them (at most every 50 ms).
        let sim = &mut self.inner;
        let (taken, interrupted) = py
            .detach(|| -> crate::Result<(u64, bool)> {
                let mut taken = 0u64;
                let mut chunk = 256u64;
                while taken < n as u64 && !sim.is_done() {
                    let t0 = std::time::Instant::now();
                    taken += sim.step(chunk.min(n as u64 - taken))?;
                    let el = t0.elapsed().as_secs_f64();
                    // Aim for chunks of about 20 ms.
                    chunk = if el > 0.0 {
                        ((chunk as f64) * 0.02 / el).clamp(16.0, 1e7) as u64
                    } else {
                        chunk * 2
                    };
                    if Python::attach(|py| {
                        py.check_signals().is_err_and(|e| {
                            e.restore(py);
                            true
                        })
                    }) {
                        return Ok((taken, true));
                    }
                }
                Ok((taken, false))
            })
            .py_err()?;
        if interrupted {
            return Err(PyErr::take(py)
                .unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted")));
        }
        Ok(taken)
    }

    /// Takes a UAV out of the swarm now.
    fn fail(&mut self, agent: i64) -> PyResult<()> {
        if agent < 0 {
            return Err(invalid("agent", format!("must be ≥ 0, got {agent}")));
        }
        self.inner.fail(agent as usize).py_err()
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Threads for the pair kernel of large swarms (results do not depend on it).
    #[getter]
    fn get_threads(&self) -> usize {
        self.inner.threads()
    }

    #[setter]
    fn set_threads(&mut self, n: i64) -> PyResult<()> {
        if n < 0 {
            return Err(invalid(
                "threads",
                format!("must be ≥ 0 (0: the default), got {n}"),
            ));
        }
        self.inner.set_threads(n as usize);
        Ok(())
    }

    #[getter]
    fn steps_taken(&self) -> u64 {
        self.inner.steps_taken()
    }

    #[getter]
    fn steps_total(&self) -> u64 {
        self.inner.steps_total()
    }

    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }

    /// Current positions (N, 2).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p: Vec<[f64; 2]> = self.inner.agents().iter().map(|a| [a.x, a.y]).collect();
        points_to_numpy(py, &p)
    }

    /// Current speeds (N,).
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.inner.agents().iter().map(|a| a.v).collect();
        let n = v.len();
        to_numpy(py, v, &[n])
    }

    /// Current headings (N,).
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.inner.agents().iter().map(|a| a.psi).collect();
        let n = v.len();
        to_numpy(py, v, &[n])
    }

    /// Whether each UAV is still in the swarm (N,).
    #[getter]
    fn active(&self) -> Vec<bool> {
        self.inner.active().to_vec()
    }

    /// The recorded frames as a dict of arrays.
    fn recorded<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.inner.recorder();
        let (t, n) = (r.len(), r.n);
        let d = PyDict::new(py);
        d.set_item("t", to_numpy(py, r.t.clone(), &[t])?)?;
        d.set_item("positions", to_numpy(py, r.positions.clone(), &[t, n, 2])?)?;
        d.set_item(
            "velocities",
            to_numpy(py, r.velocities.clone(), &[t, n, 2])?,
        )?;
        d.set_item("speeds", to_numpy(py, r.speeds.clone(), &[t, n])?)?;
        d.set_item("headings", to_numpy(py, r.headings.clone(), &[t, n])?)?;
        d.set_item("controls", to_numpy(py, r.controls.clone(), &[t, n, 2])?)?;
        d.set_item("sliding", to_numpy(py, r.sliding.clone(), &[t, n, 2])?)?;
        d.set_item("sgc", to_numpy(py, r.sgc.clone(), &[t, 2])?)?;
        d.set_item("reference", to_numpy(py, r.reference.clone(), &[t, 2])?)?;
        let np = py.import("numpy")?;
        let act = np
            .call_method1("array", (r.active.clone(), "bool"))?
            .call_method1("reshape", ((t, n),))?;
        d.set_item("active", act)?;
        Ok(d)
    }

    /// Events as (t, kind, agent or None, data) tuples.
    fn events(&self) -> Vec<(f64, &'static str, Option<usize>, Vec<f64>)> {
        self.inner
            .events()
            .iter()
            .map(|e| (e.t, e.kind.name(), e.agent, e.data.clone()))
            .collect()
    }

    /// Table 1 so far: dict of (N,) arrays `inter_uav`, `known_obstacle`, `popup`.
    fn min_distances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.inner.min_distances();
        let n = m.inter_uav.len();
        let d = PyDict::new(py);
        d.set_item("inter_uav", to_numpy(py, m.inter_uav, &[n])?)?;
        d.set_item("known_obstacle", to_numpy(py, m.known_obstacle, &[n])?)?;
        d.set_item("popup", to_numpy(py, m.popup, &[n])?)?;
        Ok(d)
    }

    /// The obstacles as they act in the potential now (pop-ups reshaped once detected).
    fn field_shapes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.inner
            .field()
            .shapes()
            .iter()
            .map(|s| shape_to_py(py, s))
            .collect()
    }
}

/// Sets the default thread count for the pair kernel (0: `SWARMSMC_THREADS` or the
/// machine's cores). Results do not depend on it.
#[pyfunction]
fn set_threads(n: i64) -> PyResult<()> {
    if n < 0 {
        return Err(invalid(
            "threads",
            format!("must be ≥ 0 (0: the default), got {n}"),
        ));
    }
    crate::potential::set_threads(n as usize);
    Ok(())
}

/// The default thread count for the pair kernel.
#[pyfunction]
fn get_threads() -> usize {
    crate::potential::threads()
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(get_threads, m)?)?;
    m.add_function(wrap_pyfunction!(aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(round_path, m)?)?;
    m.add_class::<PySimulator>()?;
    Ok(())
}
