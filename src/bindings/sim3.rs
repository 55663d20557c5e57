//! `_core.Simulator3`: the 3-D closed loop ([`crate::sim3`]) from the configuration dict
//! `swarmsmc.space.build` makes. Conversion only.

use super::config::{parse_failures, parse_list, parse_potential, parse_smc};
use super::convert::{pair, to_numpy, vector};
use super::dict::{dict, get, get_f64, get_opt, get_opt_f64, get_str};
use super::errors::{invalid, IntoPy};
use super::shapes::extract_shape;
use crate::dynamics::{Integrator, Limits3, Uncertainty3};
use crate::guidance::{Ramp, RoundedPath};
use crate::obstacles3d::{Shape3, P3};
use crate::potential::Khatib;
use crate::sim3::{Config3, Guidance3, Model3, Obstacle3, Profile, Simulator3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn triple(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<P3> {
    let v = vector(obj, key, Some(3))?;
    Ok([v[0], v[1], v[2]])
}

fn rows3(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Vec<P3>> {
    let flat: Vec<Vec<f64>> = obj
        .extract()
        .map_err(|_| invalid(key, "must be an (N, 3) array of numbers"))?;
    flat.iter()
        .enumerate()
        .map(|(i, r)| match r.as_slice() {
            [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok([*x, *y, *z]),
            _ => Err(invalid(
                &format!("{key}[{i}]"),
                "must be three finite numbers",
            )),
        })
        .collect()
}

fn parse_shape3(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Shape3> {
    let f = |k: &str| get_f64(d, k).map_err(|_| invalid(&format!("{key}.{k}"), "must be a number"));
    let s = match get_str(d, "kind")?.as_str() {
        "sphere" => Shape3::sphere(triple(&get(d, "center")?, key)?, f("radius")?),
        "cuboid" => Shape3::cuboid(
            triple(&get(d, "center")?, key)?,
            triple(&get(d, "half_extents")?, key)?,
            f("yaw")?,
        ),
        "cylinder" => Shape3::cylinder(
            pair(&get(d, "axis")?, key)?,
            f("radius")?,
            f("floor")?,
            f("ceiling")?,
        ),
        "prism" => Shape3::prism(
            extract_shape(&get(d, "footprint")?, &format!("{key}.shape"))?,
            f("floor")?,
            f("ceiling")?,
        ),
        k => {
            return Err(invalid(
                &format!("{key}.kind"),
                format!("unknown 3-D shape {k:?}"),
            ))
        }
    };
    s.map_err(|e| invalid(key, e))
}

fn parse_obstacle3(od: &Bound<'_, PyDict>, key: &str) -> PyResult<Obstacle3> {
    let shape = parse_shape3(dict(&get(od, "shape")?, key)?, key)?;
    let khatib =
        Khatib::new(get_f64(od, "eta")?, get_f64(od, "influence")?).map_err(|e| invalid(key, e))?;
    let velocity = match get_opt(od, "velocity")? {
        Some(v) => triple(&v, &format!("{key}.velocity"))?,
        None => [0.0; 3],
    };
    let danger = get_opt(od, "danger")?
        .map(|s| parse_shape3(dict(&s, key)?, &format!("{key}.danger_radius")))
        .transpose()?;
    Ok(Obstacle3 {
        shape,
        khatib,
        appear_at: get_opt_f64(od, "appear_at", &format!("{key}.appear_at"))?,
        velocity,
        reshape: match get_opt(od, "reshape")? {
            Some(v) => v
                .extract::<bool>()
                .map_err(|_| invalid(&format!("{key}.reshape"), "must be true or false"))?,
            None => false,
        },
        danger,
    })
}

fn parse_guidance3(g: &Bound<'_, PyDict>) -> PyResult<Guidance3> {
    Ok(match get_str(g, "kind")?.as_str() {
        "constant" => Guidance3::Constant {
            v: triple(&get(g, "v")?, "guidance.v")?,
            origin: triple(&get(g, "origin")?, "guidance.origin")?,
        },
        "goal" => Guidance3::Goal {
            goal: triple(&get(g, "goal")?, "mission.goal")?,
            speed: get_f64(g, "speed")?,
            gain: get_f64(g, "gain")?,
        },
        "path" => {
            let w = super::convert::points(&get(g, "waypoints")?, "mission.waypoints")?;
            let path = RoundedPath::new(&w, get_f64(g, "turn_radius")?).py_err()?;
            let s = vector(&get(g, "altitude_s")?, "guidance.altitude_s", None)?;
            let z = vector(&get(g, "altitude_z")?, "guidance.altitude_z", Some(s.len()))?;
            Guidance3::Path {
                path,
                profile: Profile::new(s, z, get_f64(g, "blend")?).py_err()?,
                speed: get_f64(g, "speed")?,
                gain: get_f64(g, "gain")?,
                max_correction: get_f64(g, "max_correction")?,
                ramp: get_opt_f64(g, "ramp", "guidance.ramp")?
                    .map(|accel| -> PyResult<Ramp> {
                        Ok(Ramp {
                            accel,
                            v_start: get_opt_f64(g, "v_start", "guidance.v_start")?.unwrap_or(0.0),
                        })
                    })
                    .transpose()?,
            }
        }
        s => return Err(invalid("guidance.kind", format!("unknown guidance {s:?}"))),
    })
}

fn parse_model3(d: &Bound<'_, PyDict>) -> PyResult<Model3> {
    match get_str(d, "model")?.as_str() {
        "point-mass" => Ok(Model3::PointMass),
        "double-integrator" => Ok(Model3::DoubleIntegrator),
        "kinematic" => Ok(Model3::Kinematic),
        s => Err(invalid("swarm.model", format!("no 3-D model {s:?}"))),
    }
}

fn parse_config3(d: &Bound<'_, PyDict>) -> PyResult<Config3> {
    let positions = rows3(&get(d, "positions")?, "swarm.positions")?;
    let n = positions.len();
    let dt = get_f64(d, "dt")?;
    let duration = get_f64(d, "duration")?;
    let record_every = get(d, "record_every")?
        .extract::<usize>()
        .map_err(|_| invalid("sim.record_every", "must be an integer ≥ 1"))?;
    let amp = triple(&get(d, "f_amplitude")?, "uncertainty.amplitude")?;
    let omega = triple(&get(d, "f_omega")?, "uncertainty.omega")?;
    let goal = get_opt(d, "goal")?
        .map(|v| triple(&v, "mission.goal"))
        .transpose()?;
    Ok(Config3 {
        dt,
        steps: (duration / dt).round().max(0.0) as usize,
        record_every,
        integrator: Integrator::parse(&get_str(d, "integrator")?).py_err()?,
        model: parse_model3(d)?,
        speeds: vector(&get(d, "speeds")?, "swarm.speed", Some(n))?,
        headings: vector(&get(d, "headings")?, "swarm.heading_deg", Some(n))?,
        gammas: vector(&get(d, "gammas")?, "swarm.flight_path_deg", Some(n))?,
        positions,
        potential: parse_potential(d)?,
        limits: Limits3 {
            v_min: get_f64(d, "v_min")?,
            v_max: get_f64(d, "v_max")?,
            u1_max: get_f64(d, "u1_max")?,
            u2_max: get_f64(d, "u2_max")?,
            u3_max: get_f64(d, "u3_max")?,
            gamma_min: get_f64(d, "gamma_min")?,
            gamma_max: get_f64(d, "gamma_max")?,
        },
        uncertainty: Uncertainty3 {
            amplitude: amp,
            omega,
        },
        phases: rows3(&get(d, "phases")?, "uncertainty.phase")?,
        controller: parse_smc(d)?,
        guidance: parse_guidance3(dict(&get(d, "guidance")?, "guidance")?)?,
        goal,
        goal_tolerance: get_f64(d, "goal_tolerance")?,
        hover: match get_opt(d, "hover")? {
            Some(v) => v
                .extract::<bool>()
                .map_err(|_| invalid("hover", "must be a bool"))?,
            None => false,
        },
        obstacles: parse_list(d, "obstacles", "obstacle", parse_obstacle3)?,
        failures: parse_failures(d)?
            .into_iter()
            .map(|f| (f.agent, f.at))
            .collect(),
        collision_distance: get_f64(d, "collision_distance")?,
        near_miss_distance: get_f64(d, "near_miss_distance")?,
    })
}

/// The 3-D closed loop.
#[pyclass(name = "Simulator3", module = "swarmsmc._core")]
pub(crate) struct PySimulator3 {
    inner: Simulator3,
}

#[pymethods]
impl PySimulator3 {
    #[new]
    fn new(config: &Bound<'_, PyDict>) -> PyResult<Self> {
        Ok(Self {
            inner: Simulator3::new(parse_config3(config)?).py_err()?,
        })
    }

    /// Advances up to `n` steps (fewer if the run ends); returns the steps taken.
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<usize> {
        if n < 0 {
            return Err(invalid("n", format!("must be ≥ 0, got {n}")));
        }
        let sim = &mut self.inner;
        super::interrupt::detached(py, || sim.step(n as usize))?.py_err()
    }

    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    #[getter]
    fn steps_taken(&self) -> usize {
        self.inner.steps_taken()
    }

    /// The SGC command now: `(p_ref (3,), ẋ_cmd (3,))`.
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let c = self.inner.reference();
        Ok((
            to_numpy(py, c.p_ref.to_vec(), &[3])?.into_any(),
            to_numpy(py, c.v.to_vec(), &[3])?.into_any(),
        ))
    }

    /// How many events the core has recorded so far.
    #[getter]
    fn event_count(&self) -> usize {
        self.inner.trackers().events.len()
    }

    /// Whether UAV `agent` is under an outside command.
    fn is_commanded(&self, agent: usize) -> bool {
        self.inner.is_commanded(agent)
    }

    #[getter]
    fn steps_total(&self) -> usize {
        self.inner.config().steps
    }

    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = self.inner.positions();
        Ok(to_numpy(py, p.as_flattened().to_vec(), &[p.len(), 3])?.into_any())
    }

    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.inner.velocities();
        Ok(to_numpy(py, v.as_flattened().to_vec(), &[v.len(), 3])?.into_any())
    }

    #[getter]
    fn active<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let a = self.inner.active();
        Ok(to_numpy(py, a.to_vec(), &[a.len()])?.into_any())
    }

    #[getter]
    fn sgc<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(to_numpy(py, self.inner.sgc().to_vec(), &[3])?.into_any())
    }

    /// `(V, ψ, γ)` of every UAV now, an (N, 3) array.
    fn attitudes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.positions().len();
        let v: Vec<f64> = (0..n)
            .flat_map(|i| {
                let (a, b, c) = self.inner.speed_heading_gamma(i);
                [a, b, c]
            })
            .collect();
        Ok(to_numpy(py, v, &[n, 3])?.into_any())
    }

    /// The recorded frames as arrays, ending with one at the current state.
    fn frames<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.inner.frames_now();
        let (t, n) = (r.len(), r.n);
        let d = PyDict::new(py);
        d.set_item("t", to_numpy(py, r.t.clone(), &[t])?)?;
        for (k, v) in [
            ("positions", &r.positions),
            ("velocities", &r.velocities),
            ("controls", &r.controls),
            ("sliding", &r.sliding),
        ] {
            d.set_item(k, to_numpy(py, v.clone(), &[t, n, 3])?)?;
        }
        for (k, v) in [
            ("speeds", &r.speeds),
            ("headings", &r.headings),
            ("flight_path", &r.flight_path),
        ] {
            d.set_item(k, to_numpy(py, v.clone(), &[t, n])?)?;
        }
        d.set_item("sgc", to_numpy(py, r.sgc.clone(), &[t, 3])?)?;
        d.set_item("reference", to_numpy(py, r.reference.clone(), &[t, 3])?)?;
        d.set_item("active", to_numpy(py, r.active.clone(), &[t, n])?)?;
        Ok(d)
    }

    /// What the trackers measured: Table 1's per-UAV minima, limit counts, the sliding
    /// layer, effort, and the events as `(t, kind, agent, other, value, until)` tuples (-1 for
    /// no agent or other).
    fn trackers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let tr = self.inner.trackers();
        let n = tr.inter_uav.len();
        let d = PyDict::new(py);
        d.set_item("inter_uav", to_numpy(py, tr.inter_uav.clone(), &[n])?)?;
        d.set_item(
            "known_obstacle",
            to_numpy(py, tr.known_obstacle.clone(), &[n])?,
        )?;
        d.set_item("popup", to_numpy(py, tr.popup.clone(), &[n])?)?;
        d.set_item("effort", to_numpy(py, tr.effort.clone(), &[n])?)?;
        d.set_item("chattering", to_numpy(py, tr.chattering.clone(), &[n])?)?;
        d.set_item("near_miss_episodes", tr.near_episodes.clone())?;
        d.set_item("near_miss_time", to_numpy(py, tr.near_time.clone(), &[n])?)?;
        let l = &tr.limits;
        for (k, v) in [
            ("steps", l.steps),
            ("at_u1_limit", l.u1),
            ("at_u2_limit", l.u2),
            ("at_u3_limit", l.u3),
            ("at_v_min", l.v_min),
            ("at_v_max", l.v_max),
            ("at_gamma_limit", l.gamma),
            ("left_layer", tr.left_layer),
            ("in_layer_steps", tr.in_layer_steps),
        ] {
            d.set_item(k, v)?;
        }
        d.set_item("entered_layer", tr.entered.iter().filter(|e| **e).count())?;
        d.set_item("s_max_after_entry", tr.s_max_after_entry)?;
        d.set_item("danger_time", tr.danger_time)?;
        let all = tr.all_within_goal_at;
        d.set_item("all_within_goal_at", (!all.is_nan()).then_some(all))?;
        let ev = PyList::empty(py);
        let id = |x: usize| if x == usize::MAX { -1 } else { x as i64 };
        for e in &tr.events {
            ev.append((e.t, e.kind, id(e.agent), id(e.other), e.value, e.until))?;
        }
        d.set_item("events", ev)?;
        Ok(d)
    }

    /// Takes UAV `agent` out of the swarm now; False if it already was.
    fn fail(&mut self, agent: usize) -> PyResult<bool> {
        self.inner.fail(agent).py_err()
    }

    /// An obstacle (a dict as in the configuration's `obstacles`) enters now; returns
    /// its index.
    fn add_obstacle(&mut self, spec: &Bound<'_, PyDict>) -> PyResult<usize> {
        let k = self.inner.config().obstacles.len();
        Ok(self
            .inner
            .add_obstacle(parse_obstacle3(spec, &format!("obstacle[{k}]"))?))
    }

    /// Obstacle `k` leaves now.
    fn remove_obstacle(&mut self, k: usize) -> PyResult<()> {
        self.inner.remove_obstacle(k).py_err()
    }

    /// Obstacle `k` moves at `velocity` (3,) ft/s from now on.
    fn set_obstacle_velocity(&mut self, k: usize, velocity: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = triple(velocity, "velocity")?;
        self.inner.set_obstacle_velocity(k, v).py_err()
    }

    /// How far obstacle `k` has moved from where it was given, (3,) ft.
    fn obstacle_offset<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyAny>> {
        let o = self.inner.obstacle_offset(k).py_err()?;
        Ok(to_numpy(py, o.to_vec(), &[3])?.into_any())
    }

    /// A new goal (3,) and the guidance dict that flies to it (as in the configuration).
    fn set_goal(&mut self, goal: &Bound<'_, PyAny>, guidance: &Bound<'_, PyDict>) -> PyResult<()> {
        let g = triple(goal, "goal")?;
        let guidance = parse_guidance3(guidance)?;
        self.inner.set_goal(g, guidance).py_err()
    }

    /// A formation change: a dict with `spacing` (a number) or `formation` (N×N), and
    /// `blend` (s).
    fn set_formation(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let spacing = super::config::parse_spacing(d, "formation")?;
        self.inner
            .set_formation(&spacing, get_f64(d, "blend")?)
            .py_err()
    }

    /// The controller from now on: a dict with gain, switching, boundary_layer, epsilon.
    fn set_controller(&mut self, settings: &Bound<'_, PyDict>) -> PyResult<()> {
        self.inner.set_controller(parse_smc(settings)?).py_err()
    }

    /// UAV `agent` flies the inertial acceleration `accel` (3,) ft/s² from now on.
    fn command(&mut self, agent: usize, accel: &Bound<'_, PyAny>) -> PyResult<bool> {
        let a = triple(accel, "accel")?;
        self.inner.command(agent, a).py_err()
    }

    /// UAV `agent` returns to the swarm law; False if it was not under command.
    fn release(&mut self, agent: usize) -> PyResult<bool> {
        self.inner.release(agent).py_err()
    }

    /// Signed distances (ft, negative inside) from each of `points` (M, 3) to each
    /// obstacle where it is now: an (M, K) array.
    fn signed_distances<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = rows3(points, "points")?;
        let f = self.inner.field();
        let k = f.len();
        let v: Vec<f64> = p
            .iter()
            .flat_map(|q| (0..k).map(move |j| f.signed_distance(j, *q)))
            .collect();
        Ok(to_numpy(py, v, &[p.len(), k])?.into_any())
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulator3>()
}
