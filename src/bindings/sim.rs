//! `aggregate` (eq. 9), `round_path`, and the closed-loop `Simulator`.

use super::config::{
    parse_arrival, parse_config, parse_obstacle, parse_slots, parse_smc, parse_spacing,
};
use super::convert::{pair, points, points_to_numpy, thread_count, to_numpy, Real, MAX_THREADS};
use super::errors::{invalid, IntoPy};
use super::potential::{field_with_defaults, PySwarmPotential};
use super::shapes::shape_to_py;
use crate::dynamics::Integrator;
use crate::guidance::RoundedPath;
use crate::sim::{aggregate_until as core_aggregate, Change, Model, Simulator};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;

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
    // Ctrl-C: the loop and its kernels look by wall time (crate::interrupt).
    let (out, _) = super::interrupt::detached(py, || {
        core_aggregate(
            &x0,
            &potential.inner,
            v,
            dt,
            steps,
            &field,
            integ,
            crate::interrupt::poll,
        )
    })?
    .py_err()?;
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
    points_to_numpy(py, &p.try_sample(spacing).py_err()?)
}

/// Each waypoint's corner as `round_path` rounds it: (turn angle θ in rad, arc radius
/// in ft) per point, (0, 0) at the ends, at repeats and where the legs go straight on.
#[pyfunction]
fn corner_arcs<'py>(
    py: Python<'py>,
    waypoints: &Bound<'py, PyAny>,
    turn_radius: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let w = points(waypoints, "waypoints")?;
    let a = RoundedPath::corner_arcs(&w, turn_radius).py_err()?;
    let n = a.len();
    to_numpy(
        py,
        a.into_iter().flat_map(|(t, r)| [t, r]).collect(),
        &[n, 2],
    )
}

fn index(k: i64, key: &str) -> PyResult<usize> {
    usize::try_from(k).map_err(|_| invalid(key, format!("must be ≥ 0, got {k}")))
}

/// The closed loop, stepped in Rust with the GIL released.
#[pyclass(name = "Simulator", module = "swarmsmc._core")]
pub(crate) struct PySimulator {
    inner: Simulator,
}

impl PySimulator {
    fn apply(&mut self, change: Change, key: &str) -> PyResult<()> {
        self.inner.apply(change, key).py_err().map(|_| ())
    }
}

#[pymethods]
impl PySimulator {
    #[new]
    fn new(config: &Bound<'_, PyDict>) -> PyResult<Self> {
        let cfg = parse_config(config)?;
        let arrival = parse_arrival(config)?;
        let mut inner = Simulator::new(cfg).py_err()?;
        inner.set_arrival(arrival).py_err()?;
        if let Some(s) = parse_slots(config)? {
            inner.set_slots(s).py_err()?;
        }
        Ok(Self { inner })
    }

    /// Advances up to `n` steps (fewer if the run ends); returns the steps taken.
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<u64> {
        if n < 0 {
            return Err(invalid("n", format!("must be ≥ 0, got {n}")));
        }
        // Ctrl-C: the core looks by wall time, once per step and inside the kernels.
        let sim = &mut self.inner;
        super::interrupt::detached(py, || sim.step(n as u64))?.py_err()
    }

    /// Takes a UAV out of the swarm now.
    fn fail(&mut self, agent: i64) -> PyResult<()> {
        let agent = index(agent, "agent")?;
        self.inner.fail(agent).py_err()
    }

    /// An obstacle (a dict as in the configuration's `obstacles`) enters now; returns
    /// its index.
    fn add_obstacle(&mut self, spec: &Bound<'_, PyDict>) -> PyResult<usize> {
        let spec = parse_obstacle(spec, "obstacle")?;
        let k = self
            .inner
            .apply(Change::AddObstacle(Box::new(spec)), "add_obstacle")
            .py_err()?;
        Ok(k.unwrap_or(usize::MAX))
    }

    /// Obstacle `k` leaves for good.
    fn remove_obstacle(&mut self, k: i64) -> PyResult<()> {
        let k = index(k, "obstacle")?;
        self.apply(Change::RemoveObstacle(k), "remove_obstacle")
    }

    /// Obstacle `k` moves with `velocity` (ft/s) from now on.
    fn set_obstacle_velocity(&mut self, k: i64, velocity: &Bound<'_, PyAny>) -> PyResult<()> {
        let k = index(k, "obstacle")?;
        let v = pair(velocity, "velocity")?;
        self.apply(Change::ObstacleVelocity(k, v), "set_obstacle_velocity")
    }

    /// A formation change: a dict with `spacing` or `formation`, and `blend` (s).
    fn set_formation(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let spacing = parse_spacing(d, "set_formation")?;
        let blend = super::dict::get_f64(d, "blend")?;
        self.apply(Change::Formation { spacing, blend }, "set_formation")
    }

    /// New controller settings: a dict with `gain`, `switching`, `boundary_layer`, `epsilon`.
    fn set_controller(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let smc = parse_smc(d)?;
        self.apply(Change::Controller(smc), "set_controller")
    }

    /// UAV `agent` tracks the inertial acceleration `accel` (ft/s²) through its own SMC.
    fn command(&mut self, agent: i64, accel: &Bound<'_, PyAny>) -> PyResult<()> {
        let agent = index(agent, "agent")?;
        let accel = pair(accel, "accel")?;
        self.apply(Change::Command { agent, accel }, "command")
    }

    /// UAV `agent` goes back under the swarm law.
    fn release(&mut self, agent: i64) -> PyResult<()> {
        let agent = index(agent, "agent")?;
        self.apply(Change::Release { agent }, "release")
    }

    /// New `[sensing]` settings (a whole resolved dict) from now on.
    fn set_sensing(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let s = super::decentral::parse_sensing(d)?;
        self.apply(Change::Sensing(s), "set_sensing")
    }

    /// New `[safety]` settings (a whole resolved dict) from now on.
    fn set_safety(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let near = self.inner.config().near_miss_distance;
        let s = super::safety::parse_safety(d, near)?;
        self.apply(Change::Safety(s), "set_safety")
    }

    /// New `[communication]` settings (a whole resolved dict) from now on.
    fn set_communication(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let c = super::decentral::parse_communication(d)?;
        self.apply(Change::Communication(c), "set_communication")
    }

    /// A zone (a dict as in the configuration's `zones`) acts from now on; returns its
    /// index.
    fn add_zone(&mut self, d: &Bound<'_, PyDict>) -> PyResult<usize> {
        let z = super::decentral::parse_zone(d, "zone")?;
        let k = self
            .inner
            .apply(Change::AddZone(Box::new(z)), "add_zone")
            .py_err()?;
        Ok(k.unwrap_or(usize::MAX))
    }

    /// Zone `k` stops acting for good.
    fn remove_zone(&mut self, k: i64) -> PyResult<()> {
        let k = index(k, "zone")?;
        self.apply(Change::RemoveZone(k), "remove_zone")
    }

    /// Each UAV's estimate of the SGC now (N, 2); NaN out of the swarm.
    #[getter]
    fn sgc_estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        points_to_numpy(py, &self.inner.sgc_estimates())
    }

    /// Relocation: a new goal and the path to it (waypoints from the SGC now).
    fn relocate(
        &mut self,
        goal: &Bound<'_, PyAny>,
        waypoints: &Bound<'_, PyAny>,
        turn_radius: f64,
    ) -> PyResult<()> {
        let change = Change::Route {
            goal: pair(goal, "goal")?,
            waypoints: points(waypoints, "waypoints")?,
            turn_radius,
        };
        self.apply(change, "set_goal")
    }

    /// A copy of the run with a last frame at the current state (for `result()`).
    fn snapshot(&self) -> PyResult<Self> {
        Ok(Self {
            inner: self.inner.snapshot().py_err()?,
        })
    }

    /// The SGC of the active UAVs now (NaN if none is left).
    #[getter]
    fn sgc(&self) -> (f64, f64) {
        let sw = self.inner.swarm();
        if sw.ids.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        let n = sw.ids.len() as f64;
        let x: f64 = sw.ids.iter().map(|&i| sw.agents[i].x).sum();
        let y: f64 = sw.ids.iter().map(|&i| sw.agents[i].y).sum();
        (x / n, y / n)
    }

    /// How many events the run has recorded so far.
    #[getter]
    fn event_count(&self) -> usize {
        self.inner.events().len()
    }

    /// The goal now, if any.
    #[getter]
    fn goal(&self) -> Option<(f64, f64)> {
        self.inner.mission().goal.map(|g| (g[0], g[1]))
    }

    /// Each obstacle now: a dict of `offset`, `velocity`, `present`, `acting`, `popup`.
    fn obstacle_states<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let t = self.inner.time();
        let w = self.inner.world();
        w.obstacles
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let d = PyDict::new(py);
                let off = o.displacement(t);
                let v = o.velocity();
                d.set_item("offset", (off[0], off[1]))?;
                d.set_item("velocity", (v[0], v[1]))?;
                d.set_item("present", o.present())?;
                d.set_item("acting", w.field().is_active(k))?;
                d.set_item("popup", o.popup)?;
                Ok(d)
            })
            .collect()
    }

    /// The per-step measurements so far (a dict of numbers and (N,) arrays).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let tr = self.inner.trackers();
        let n = tr.effort.len();
        let d = PyDict::new(py);
        let l = tr.limits;
        let frac = |c: u64| {
            if l.steps > 0 {
                c as f64 / l.steps as f64
            } else {
                f64::NAN
            }
        };
        d.set_item("uav_steps", l.steps)?;
        let all_in = self.inner.all_at_goal();
        d.set_item("all_within_goal_at", (!all_in.is_nan()).then_some(all_in))?;
        // A double integrator has one limit on ‖u‖ (counted as u1's) and V_min = 0 is
        // hovering, not a limit: those two are not numbers for it.
        let di = self.inner.config().model == Model::DoubleIntegrator;
        let not_di = |c: u64| if di { f64::NAN } else { frac(c) };
        d.set_item("at_u1_limit", frac(l.u1))?;
        d.set_item("at_u2_limit", not_di(l.u2))?;
        d.set_item("at_v_min", not_di(l.v_min))?;
        d.set_item("at_v_max", frac(l.v_max))?;
        d.set_item("effort", to_numpy(py, tr.effort.clone(), &[n])?)?;
        d.set_item("chattering", to_numpy(py, tr.chatter.clone(), &[n])?)?;
        d.set_item("danger_time", tr.danger_time_any)?;
        d.set_item(
            "danger_time_per_uav",
            to_numpy(py, tr.danger_time.clone(), &[n])?,
        )?;
        d.set_item("near_miss_episodes", tr.near_episodes.clone())?;
        d.set_item("near_miss_time", to_numpy(py, tr.near_time.clone(), &[n])?)?;
        d.set_item("unlisted_collisions", tr.unlisted_collisions)?;
        d.set_item("near_miss_distance", self.inner.config().near_miss_distance)?;
        d.set_item("collision_distance", self.inner.config().collision_distance)?;
        comms_stats(&self.inner, &d)?;
        safety_stats(&self.inner, &d)?;
        Ok(d)
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// The most threads the pair kernel may use (from 64 UAVs; whether a second one pays
    /// is measured as the simulator runs). Results do not depend on it.
    #[getter]
    fn get_threads(&self) -> usize {
        self.inner.threads()
    }

    #[setter]
    fn set_threads(&mut self, n: &Bound<'_, PyAny>) -> PyResult<()> {
        self.inner.set_threads(thread_count(n, 0)?);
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

    /// Current speeds (N,), as the frames record them: 0 for a failed UAV.
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.inner.speeds_headings().map(|(s, _)| s).collect();
        let n = v.len();
        to_numpy(py, v, &[n])
    }

    /// Current headings (N,), as the frames record them.
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.inner.speeds_headings().map(|(_, h)| h).collect();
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
        d.set_item(
            "sgc_estimates",
            to_numpy(py, r.estimates.clone(), &[t, n, 2])?,
        )?;
        let comp = np
            .call_method1("array", (r.components.clone(), "int64"))?
            .call_method1("reshape", ((t,),))?;
        d.set_item("components", comp)?;
        // The safety filter's record, for a run that had it on at some step.
        if self.inner.shield().used {
            d.set_item(
                "nominal_controls",
                to_numpy(py, r.nominal.clone(), &[t, n, 2])?,
            )?;
            d.set_item("safety", to_numpy(py, r.safety.clone(), &[t, n])?)?;
        }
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
/// machine's cores): the most it may use; whether more than one pays is measured per
/// simulator (and per calling thread). Results do not depend on it.
#[pyfunction]
fn set_threads(n: &Bound<'_, PyAny>) -> PyResult<()> {
    crate::potential::set_threads(thread_count(n, 0)?);
    Ok(())
}

/// `n` as a thread count of at least `least` (up to `MAX_THREADS`), or the
/// `ScenarioError` naming `threads` that `Simulator.threads = n` would raise.
#[pyfunction]
#[pyo3(signature = (n, least = 0))]
fn check_threads(n: &Bound<'_, PyAny>, least: usize) -> PyResult<usize> {
    thread_count(n, least)
}

/// The default thread count for the pair kernel.
#[pyfunction]
fn get_threads() -> usize {
    crate::potential::threads()
}

/// The sensing and communication part of `Simulator.stats`: the SGC estimates' error,
/// isolation, the message counts and the largest number of groups.
fn comms_stats(sim: &Simulator, d: &Bound<'_, PyDict>) -> PyResult<()> {
    let c = sim.comms();
    let e = c.stats;
    let rms = if e.count > 0 {
        (e.sum2 / e.count as f64).sqrt()
    } else {
        f64::NAN
    };
    d.set_item("sgc_estimate_rms", rms)?;
    d.set_item(
        "sgc_estimate_max",
        if e.count > 0 { e.max } else { f64::NAN },
    )?;
    let iso = if e.steps > 0 {
        e.isolated as f64 / e.steps as f64
    } else {
        0.0
    };
    d.set_item("sgc_isolated", iso)?;
    let m = c.links.counts;
    d.set_item("messages_sent", m.sent)?;
    d.set_item("messages_delivered", m.delivered)?;
    d.set_item("messages_lost", m.lost)?;
    d.set_item("messages_jammed", m.jammed)?;
    d.set_item("messages_dropped", m.dropped)?;
    d.set_item("messages_in_flight", m.in_flight())?;
    d.set_item("components_max", sim.perception().groups_max)?;
    let start = sim.perception().groups_start;
    d.set_item("components_start", start.unwrap_or(sim.perception().groups))?;
    Ok(())
}

/// The safety filter's part of `Simulator.stats`.
fn safety_stats(sim: &Simulator, d: &Bound<'_, PyDict>) -> PyResult<()> {
    let s = sim.shield().counts;
    let of = |c: u64| {
        if s.filtered > 0 {
            c as f64 / s.filtered as f64
        } else {
            0.0
        }
    };
    d.set_item("safety_filtered_steps", s.filtered)?;
    d.set_item("safety_active_steps", s.changed)?;
    d.set_item("safety_infeasible_steps", s.infeasible)?;
    d.set_item("safety_active", of(s.changed))?;
    d.set_item("safety_infeasible", of(s.infeasible))?;
    d.set_item("safety_max_violation", s.max_slack)?;
    // What the filter kept while it was on: the closest pair then, and the most a
    // pair came inside the distance in force then (None: no filtered step, or no
    // pair).
    let fin = |v: f64| v.is_finite().then_some(v);
    d.set_item("safety_closest_pair", fin(s.closest))?;
    d.set_item("safety_shortfall", fin(s.shortfall))?;
    Ok(())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(check_threads, m)?)?;
    m.add("MAX_THREADS", MAX_THREADS)?;
    m.add("MAX_STEPS", crate::sim::MAX_STEPS)?;
    m.add_function(wrap_pyfunction!(get_threads, m)?)?;
    m.add_function(wrap_pyfunction!(aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(round_path, m)?)?;
    m.add_function(wrap_pyfunction!(corner_arcs, m)?)?;
    m.add_class::<PySimulator>()?;
    Ok(())
}
