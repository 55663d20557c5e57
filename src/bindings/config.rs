//! The simulator configuration dict (built by `swarmsmc.simulate.build`) into a
//! [`SimConfig`], and the run-time changes into [`Change`]s. Conversion only.

use super::convert::{pair, points, square, vector, Real};
use super::decentral::{parse_communication, parse_sensing, parse_zone};
use super::dict::{dict, get, get_f64, get_opt, get_opt_f64, get_str};
use super::errors::{invalid, IntoPy};
use super::shapes::extract_shape;
use crate::control::{Gain, Smc, Switching};
use crate::dynamics::{Integrator, Limits, Uncertainty};
use crate::guidance::{Guidance, Ramp, RoundedPath};
use crate::potential::{Khatib, Lattice, SwarmPotential};
use crate::sim::{
    Arrival, Change, Failure, Model, ObstacleSpec, Scheduled, SimConfig, Slots, Spacing,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// `controller.gain`, `switching`, `boundary_layer` and `epsilon` from `d`.
pub(crate) fn parse_smc(d: &Bound<'_, PyDict>) -> PyResult<Smc> {
    let gain_obj = get(d, "gain")?;
    const GAINS: &str = "must be \"equivalent\", \"paper\" or a number";
    let gain = if let Ok(v) = gain_obj.extract::<f64>() {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid("controller.gain", format!("must be ≥ 0, got {v}")));
        }
        Gain::Constant(v)
    } else {
        let s = gain_obj
            .extract::<String>()
            .map_err(|_| invalid("controller.gain", GAINS))?;
        match s.as_str() {
            "equivalent" => Gain::Equivalent,
            "paper" => Gain::Paper,
            s => return Err(invalid("controller.gain", format!("{GAINS}, got {s:?}"))),
        }
    };
    let phi = get_f64(d, "boundary_layer")?;
    let layer = || crate::error::positive("controller.boundary_layer", phi).py_err();
    let switching = match get_str(d, "switching")?.as_str() {
        "sign" => Switching::Sign,
        "sat" => Switching::Sat(layer()?),
        "tanh" => Switching::Tanh(layer()?),
        s => {
            return Err(invalid(
                "controller.switching",
                format!("must be \"sign\", \"sat\" or \"tanh\", got {s:?}"),
            ))
        }
    };
    let epsilon = crate::error::positive("controller.epsilon", get_f64(d, "epsilon")?).py_err()?;
    Ok(Smc {
        gain,
        switching,
        epsilon,
    })
}

fn parse_guidance(g: &Bound<'_, PyDict>) -> PyResult<Guidance> {
    Ok(match get_str(g, "kind")?.as_str() {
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
                ramp: match get_opt_f64(g, "ramp", "guidance.ramp")? {
                    Some(accel) => Some(Ramp {
                        accel,
                        v_start: get_opt_f64(g, "v_start", "guidance.v_start")?.unwrap_or(0.0),
                    }),
                    None => None,
                },
            }
        }
        s => return Err(invalid("guidance.kind", format!("unknown guidance {s:?}"))),
    })
}

/// One obstacle dict: `shape`, `eta`, `influence`, and optionally `appear_at`,
/// `detect_range`, `reshape`, `velocity`, `disappear_at`, `danger` (a shape).
pub(crate) fn parse_obstacle(od: &Bound<'_, PyDict>, key: &str) -> PyResult<ObstacleSpec> {
    let shape = extract_shape(&get(od, "shape")?, &format!("{key}.shape"))?;
    let khatib =
        Khatib::new(get_f64(od, "eta")?, get_f64(od, "influence")?).map_err(|e| invalid(key, e))?;
    let reshape = match get_opt(od, "reshape")? {
        Some(v) => v
            .extract::<bool>()
            .map_err(|_| invalid(&format!("{key}.reshape"), "must be true or false"))?,
        None => false,
    };
    let velocity = match get_opt(od, "velocity")? {
        Some(v) => pair(&v, &format!("{key}.velocity"))?,
        None => [0.0; 2],
    };
    let danger = get_opt(od, "danger")?
        .map(|s| extract_shape(&s, &format!("{key}.danger_radius")))
        .transpose()?;
    Ok(ObstacleSpec {
        shape,
        khatib,
        appear_at: get_opt_f64(od, "appear_at", &format!("{key}.appear_at"))?,
        detect_range: get_opt_f64(od, "detect_range", &format!("{key}.detect_range"))?,
        reshape,
        velocity,
        disappear_at: get_opt_f64(od, "disappear_at", &format!("{key}.disappear_at"))?,
        danger,
    })
}

/// A formation change: `spacing` (a number) or `formation` (an N×N matrix), `blend`.
pub(crate) fn parse_spacing(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Spacing> {
    match (get_opt(d, "spacing")?, get_opt(d, "formation")?) {
        (Some(s), None) => Ok(Spacing::Uniform(
            s.extract::<Real>()
                .map_err(|_| invalid(&format!("{key}.spacing"), "must be a number"))?
                .0,
        )),
        (None, Some(f)) => Ok(Spacing::Matrix(square(&f, &format!("{key}.formation"))?.1)),
        _ => Err(invalid(key, "give exactly one of spacing and formation")),
    }
}

/// A scheduled `[[event]]` dict (`at`, `kind` and its keys) into a [`Scheduled`].
fn parse_event(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Scheduled> {
    let at = get_f64(d, "at")?;
    let change = match get_str(d, "kind")?.as_str() {
        "formation" => Change::Formation {
            spacing: parse_spacing(d, key)?,
            blend: get_opt_f64(d, "blend", &format!("{key}.blend"))?.unwrap_or(0.0),
        },
        "controller" => Change::Controller(parse_smc(d)?),
        "failure" => Change::Failure {
            agent: get(d, "agent")?
                .extract::<usize>()
                .map_err(|_| invalid(&format!("{key}.agent"), "must be an integer ≥ 0"))?,
        },
        s => {
            return Err(invalid(
                &format!("{key}.kind"),
                format!("unknown event kind {s:?}"),
            ))
        }
    };
    Ok(Scheduled { at, change })
}

pub(crate) fn parse_list<T>(
    d: &Bound<'_, PyDict>,
    list_key: &str,
    item_key: &str,
    f: impl Fn(&Bound<'_, PyDict>, &str) -> PyResult<T>,
) -> PyResult<Vec<T>> {
    let list = get(d, list_key)?;
    let list = list
        .cast::<PyList>()
        .map_err(|_| invalid(list_key, "must be a list"))?;
    list.iter()
        .enumerate()
        .map(|(i, item)| {
            let key = format!("{item_key}[{i}]");
            f(dict(&item, &key)?, &key)
        })
        .collect()
}

pub(crate) fn parse_failures(d: &Bound<'_, PyDict>) -> PyResult<Vec<Failure>> {
    let mut failures = Vec::new();
    for (i, item) in get(d, "failures")?.try_iter()?.enumerate() {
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
    Ok(failures)
}

pub(crate) fn parse_potential(d: &Bound<'_, PyDict>) -> PyResult<SwarmPotential> {
    let c1 = get_f64(d, "c1")?;
    let c3 = get_f64(d, "c3")?;
    // Present only for swarm.potential = "lattice" (absent or None: eq. 6).
    if let Some(l) = get_opt(d, "lattice")? {
        // [d, r, h, ε, a, b], resolved by the scenario layer (swarm.potential = "lattice").
        let v = vector(&l, "swarm.lattice", Some(6))?;
        let lat = Lattice::new(v[0], v[1], v[2], v[3], v[4], v[5]).py_err()?;
        return Ok(SwarmPotential::lattice(lat, c1, c3));
    }
    match get_opt(d, "formation")? {
        Some(f) => {
            let (m, dm) = square(&f, "swarm.formation")?;
            SwarmPotential::formation(&dm, m, c1, c3).py_err()
        }
        None => SwarmPotential::new(c1, get_f64(d, "c2")?, c3).py_err(),
    }
}

fn parse_model(d: &Bound<'_, PyDict>) -> PyResult<Model> {
    match get_str(d, "model")?.as_str() {
        "point-mass" => Ok(Model::PointMass),
        "kinematic" => Ok(Model::Kinematic),
        "double-integrator" => Ok(Model::DoubleIntegrator),
        s => Err(invalid(
            "swarm.model",
            format!("must be \"point-mass\", \"kinematic\" or \"double-integrator\", got {s:?}"),
        )),
    }
}

/// `mission.arrival` ("stop" when absent) and `mission.loiter_radius`: "loiter" with a
/// radius orbits, without one hovers (the simulator checks the model can).
pub(crate) fn parse_arrival(d: &Bound<'_, PyDict>) -> PyResult<Arrival> {
    if get_opt(d, "arrival")?.is_none() {
        return Ok(Arrival::Stop);
    }
    let a = get_str(d, "arrival")?;
    let radius = match get_opt(d, "loiter_radius")? {
        Some(_) => Some(get_f64(d, "loiter_radius")?),
        None => None,
    };
    if let Some(r) = radius.filter(|r| r.is_nan() || *r <= 0.0) {
        return Err(invalid(
            "mission.loiter_radius",
            format!("must be > 0, got {r}"),
        ));
    }
    match a.as_str() {
        "stop" => Ok(Arrival::Stop),
        "loiter" => Ok(radius.map_or(Arrival::Hover, |radius| Arrival::Loiter { radius })),
        s => Err(invalid(
            "mission.arrival",
            format!("must be \"stop\" or \"loiter\", got {s:?}"),
        )),
    }
}

/// `formation_slots` (N×2, along/cross) and `slot_gain`, present only when used.
pub(crate) fn parse_slots(d: &Bound<'_, PyDict>) -> PyResult<Option<Slots>> {
    let Some(o) = get_opt(d, "formation_slots")? else {
        return Ok(None);
    };
    let offsets = points(&o, "swarm.formation_slots")?;
    let n = offsets.len();
    Ok(Some(
        Slots::new(offsets, get_f64(d, "slot_gain")?, n).py_err()?,
    ))
}

/// The whole configuration dict.
pub(crate) fn parse_config(d: &Bound<'_, PyDict>) -> PyResult<SimConfig> {
    let positions = points(&get(d, "positions")?, "swarm.positions")?;
    let n = positions.len();
    let phases = points(&get(d, "phases")?, "uncertainty.phase")?;
    if phases.len() != n {
        return Err(invalid(
            "uncertainty.phase",
            format!("need one pair per UAV ({n}), got {}", phases.len()),
        ));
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
    let goal = get_opt(d, "goal")?
        .map(|v| pair(&v, "mission.goal"))
        .transpose()?;
    let near_miss = get_f64(d, "near_miss_distance")?;
    Ok(SimConfig {
        model: parse_model(d)?,
        integrator: Integrator::parse(&get_str(d, "integrator")?).py_err()?,
        dt: get_f64(d, "dt")?,
        duration: get_f64(d, "duration")?,
        record_every: record_every as usize,
        speeds: vector(&get(d, "speeds")?, "swarm.speed", Some(n))?,
        headings: vector(&get(d, "headings")?, "swarm.heading_deg", Some(n))?,
        positions,
        potential: parse_potential(d)?,
        limits: Limits {
            v_min: get_f64(d, "v_min")?,
            v_max: get_f64(d, "v_max")?,
            u1_max: get_f64(d, "u1_max")?,
            u2_max: get_f64(d, "u2_max")?,
        },
        uncertainty: Uncertainty {
            amplitude: pair(&get(d, "f_amplitude")?, "uncertainty.amplitude")?,
            omega: pair(&get(d, "f_omega")?, "uncertainty.omega")?,
        },
        phases,
        controller: parse_smc(d)?,
        guidance: parse_guidance(dict(&get(d, "guidance")?, "guidance")?)?,
        goal,
        goal_tolerance: get_f64(d, "goal_tolerance")?,
        obstacles: parse_list(d, "obstacles", "obstacle", parse_obstacle)?,
        failures: parse_failures(d)?,
        collision_distance: get_f64(d, "collision_distance")?,
        near_miss_distance: near_miss,
        changes: parse_list(d, "events", "event", parse_event)?,
        seed: get(d, "seed")?
            .extract::<u64>()
            .map_err(|_| invalid("sim.seed", "must be an integer ≥ 0"))?,
        sensing: parse_sensing(dict(&get(d, "sensing")?, "sensing")?)?,
        communication: parse_communication(dict(&get(d, "communication")?, "communication")?)?,
        zones: parse_list(d, "zones", "zone", parse_zone)?,
        safety: super::safety::parse_safety(dict(&get(d, "safety")?, "safety")?, near_miss)?,
    })
}
