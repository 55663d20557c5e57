//! Changes to a run in flight: the paper's "varying environments" and "formation
//! reconfiguration and relocation" (§6). A change comes from the scenario file (an
//! `[[event]]`, a `[[failure]]`, an obstacle's `disappear_at`) or from the API; either way
//! it is applied by [`super::Simulator::apply`] between two steps, so the same change at
//! the same step gives the same bits.

use super::model::Model;
use super::obstacle_spec::ObstacleSpec;
use crate::control::Smc;
use crate::decentral::{Communication, Sensing, ZoneSpec};
use crate::error::{finite, positive, Error, Result};
use crate::obstacles::check_velocity;
use crate::obstacles::P2;
use crate::safety::Safety;

/// The spacing a formation change moves to.
#[derive(Debug, Clone, PartialEq)]
pub enum Spacing {
    /// One δ for every pair, ft.
    Uniform(f64),
    /// A symmetric N×N matrix of δ_ij (row-major, all N UAVs, failed ones included).
    Matrix(Vec<f64>),
}

/// One change.
#[derive(Debug, Clone)]
pub enum Change {
    /// A UAV stops and drops out of the swarm.
    Failure {
        /// The UAV, 0-based.
        agent: usize,
    },
    /// An obstacle enters the potential now (it counts as a pop-up in Table 1).
    AddObstacle(Box<ObstacleSpec>),
    /// An obstacle leaves the potential for good.
    RemoveObstacle(usize),
    /// An obstacle moves at a new velocity from now on, ft/s.
    ObstacleVelocity(usize, P2),
    /// The formation moves to a new spacing, blended over `blend` seconds.
    Formation {
        /// The new spacing.
        spacing: Spacing,
        /// Blend time, s (0: at once).
        blend: f64,
    },
    /// New controller settings.
    Controller(Smc),
    /// UAV `agent` tracks the inertial acceleration `accel` (ft/s²) through its own SMC.
    Command {
        /// The UAV.
        agent: usize,
        /// Commanded inertial acceleration, ft/s².
        accel: P2,
    },
    /// UAV `agent` goes back under the swarm law.
    Release {
        /// The UAV.
        agent: usize,
    },
    /// New `[sensing]` settings from now on.
    Sensing(Sensing),
    /// New `[communication]` settings from now on.
    Communication(Communication),
    /// A zone (jamming, GPS denied) acts from now on.
    AddZone(Box<ZoneSpec>),
    /// A zone stops acting for good.
    RemoveZone(usize),
    /// New `[safety]` settings from now on.
    Safety(Safety),
    /// Relocation: a new goal and the path planned to it from where the SGC is now.
    Route {
        /// The path's waypoints (the first is the SGC now).
        waypoints: Vec<P2>,
        /// Corner radius, ft.
        turn_radius: f64,
        /// The new goal.
        goal: P2,
    },
}

/// A change due at time `at`.
#[derive(Debug, Clone)]
pub struct Scheduled {
    /// When, s.
    pub at: f64,
    /// What.
    pub change: Change,
}

fn check_agent(key: &str, agent: usize, n: usize) -> Result<()> {
    if agent >= n {
        return Err(Error::invalid(
            format!("{key}.agent"),
            format!("must be < {n}, got {agent}"),
        ));
    }
    Ok(())
}

/// Checks a formation change for `n` UAVs: its blend time finite and ≥ 0, and its
/// spacing ([`check_spacing`]).
pub fn check_formation(key: &str, spacing: &Spacing, blend: f64, n: usize) -> Result<()> {
    if !(blend.is_finite() && blend >= 0.0) {
        return Err(Error::invalid(
            format!("{key}.blend"),
            format!("must be ≥ 0, got {blend}"),
        ));
    }
    check_spacing(key, spacing, n)
}

/// Checks a spacing change for `n` UAVs: every δ finite and > 0, the matrix N×N and
/// symmetric.
pub fn check_spacing(key: &str, s: &Spacing, n: usize) -> Result<()> {
    match s {
        Spacing::Uniform(d) => positive(&format!("{key}.spacing"), *d).map(|_| ()),
        Spacing::Matrix(d) => {
            if d.len() != n * n {
                return Err(Error::invalid(
                    format!("{key}.formation"),
                    format!("must be {n}×{n}, got {} entries", d.len()),
                ));
            }
            for i in 0..n {
                for j in 0..n {
                    let v = d[i * n + j];
                    if i != j {
                        positive(&format!("{key}.formation[{i}][{j}]"), v)?;
                        if v != d[j * n + i] {
                            return Err(Error::invalid(
                                format!("{key}.formation[{i}][{j}]"),
                                format!("must equal formation[{j}][{i}] = {}", d[j * n + i]),
                            ));
                        }
                    }
                }
            }
            Ok(())
        }
    }
}

impl Scheduled {
    /// Checks the change for a run of `n` UAVs of `model` stepped at `dt`; the error
    /// names `key`.
    pub fn validate(&self, key: &str, n: usize, model: Model, dt: f64) -> Result<()> {
        if !(self.at.is_finite() && self.at >= 0.0) {
            return Err(Error::invalid(
                format!("{key}.at"),
                format!("must be ≥ 0, got {}", self.at),
            ));
        }
        match &self.change {
            Change::Failure { agent } | Change::Release { agent } => check_agent(key, *agent, n),
            Change::Command { agent, accel } => {
                check_agent(key, *agent, n)?;
                if model == Model::Kinematic {
                    return Err(Error::invalid(
                        key,
                        "an outside command needs point-mass or double-integrator UAVs (a kinematic agent has no acceleration)",
                    ));
                }
                // The key is formed only for the error (an env applies one per UAV
                // per decision).
                for (k, &a) in accel.iter().enumerate() {
                    if !a.is_finite() {
                        finite(&format!("{key}.accel[{k}]"), a)?;
                    }
                }
                Ok(())
            }
            Change::Formation { spacing, blend } => check_formation(key, spacing, *blend, n),
            Change::ObstacleVelocity(_, v) => check_velocity(&format!("{key}.velocity"), *v),
            Change::AddObstacle(spec) => check_velocity(&format!("{key}.velocity"), spec.velocity),
            Change::Route {
                waypoints,
                turn_radius,
                goal,
            } => {
                positive(&format!("{key}.turn_radius"), *turn_radius)?;
                crate::obstacles::check_point(&format!("{key}.goal"), *goal)?;
                if waypoints.len() < 2 {
                    return Err(Error::invalid(
                        format!("{key}.waypoints"),
                        "need at least two points",
                    ));
                }
                Ok(())
            }
            Change::Sensing(s) => {
                check_decentral(key, model, !s.is_exact())?;
                s.validate(key, dt)
            }
            Change::Communication(c) => {
                check_decentral(key, model, c.consensus())?;
                c.validate(key, dt)
            }
            Change::AddZone(z) => z.validate(key),
            Change::Safety(s) => {
                s.validate(key)?;
                check_safety(key, model, s.on())
            }
            Change::Controller(_) => check_controller(key, model),
            Change::RemoveObstacle(_) | Change::RemoveZone(_) => Ok(()),
        }
    }
}

/// Sensing for itself and estimating the SGC need UAVs with a velocity state under the
/// sliding-mode law (the kinematic swarm of eq. 9 is the paper's idealisation).
pub fn check_decentral(key: &str, model: Model, used: bool) -> Result<()> {
    if used && model == Model::Kinematic {
        return Err(Error::invalid(
            key,
            "needs swarm.model = \"point-mass\" or \"double-integrator\" (the kinematic \
             swarm of eq. 9 knows every UAV exactly)",
        ));
    }
    Ok(())
}

/// A controller change needs a sliding-mode law to change: the kinematic swarm of
/// eq. (9) has none, and taking the change would record an event that does nothing.
pub fn check_controller(key: &str, model: Model) -> Result<()> {
    if model == Model::Kinematic {
        return Err(Error::invalid(
            key,
            "a kinematic swarm (swarm.model = \"kinematic\", eq. 9) has no sliding-mode \
             controller to change",
        ));
    }
    Ok(())
}

/// The safety filter acts on an acceleration: it needs UAVs with a velocity state.
pub fn check_safety(key: &str, model: Model, on: bool) -> Result<()> {
    if on && model == Model::Kinematic {
        return Err(Error::invalid(
            format!("{key}.filter"),
            "\"cbf\" needs swarm.model = \"point-mass\" or \"double-integrator\" (its \
             barriers bound an acceleration; the kinematic swarm of eq. 9 has none)",
        ));
    }
    Ok(())
}

/// The filter's barriers count on a UAV braking at its limit less the uncertainty's
/// bound f̄ (ā of [`crate::safety::barrier`]): refused when f̄ leaves no braking.
pub fn check_brake(
    key: &str,
    model: Model,
    lim: &crate::dynamics::Limits,
    f_bar: f64,
    on: bool,
) -> Result<()> {
    let (limit, name) = match model {
        Model::DoubleIntegrator => (lim.u1_max, "a_max"),
        _ => (lim.u1_max.min(lim.u2_max), "min(u1_max, u2_max)"),
    };
    if on && f_bar >= limit {
        return Err(Error::invalid(
            format!("{key}.filter"),
            format!(
                "\"cbf\" counts on braking at the vehicle's {name} = {limit:.2} ft/s² less the \
                 uncertainty's bound f̄ = ‖(A1, A2)‖ = {f_bar:.2} ft/s², which leaves none: \
                 lower uncertainty.f1/f2 amplitude"
            ),
        ));
    }
    Ok(())
}
