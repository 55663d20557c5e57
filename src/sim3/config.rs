//! Everything a 3-D run needs, as plain data; [`Config3::validate`] checks it.

use super::guidance::Guidance3;
use crate::control::Smc;
use crate::dynamics::{Integrator, Limits3, Uncertainty3};
use crate::error::{positive, Error, Result};
use crate::obstacles3d::{Shape3, P3};
use crate::potential::{Khatib, Repulsion, SwarmPotential};

/// Which vehicle model the agents follow in 3-D.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model3 {
    /// The 3-D point mass (x, y, z, V, ψ, γ) under sliding-mode control, u in the body
    /// frame T(ψ, γ) ([`crate::dynamics::PointMass3`]).
    PointMass,
    /// `ẍ = u + f`, `‖u‖ ≤ a_max`, `‖ẋ‖ ≤ v_max`, the law in the inertial frame.
    DoubleIntegrator,
    /// Eq. (9): `ẋ_i = −∇_i J + ẋ_cmd`.
    Kinematic,
}

/// One obstacle of a 3-D run.
#[derive(Debug, Clone)]
pub struct Obstacle3 {
    /// The solid (a radar's critical sphere).
    pub shape: Shape3,
    /// η and ρ0 of eq. (33).
    pub khatib: Khatib,
    /// A pop-up appears (enters the potential) at this time, s; `None`: known from the start.
    pub appear_at: Option<f64>,
    /// Constant velocity, ft/s.
    pub velocity: P3,
    /// A pop-up is replaced, when it appears, by the oval prism of eqs. (34)–(36): the
    /// oval of its footprint between its floor and ceiling ([`super::popup`]).
    pub reshape: bool,
    /// A radar's danger volume (for the `danger_time` tracker).
    pub danger: Option<Shape3>,
}

/// A 3-D run.
#[derive(Debug, Clone)]
pub struct Config3 {
    /// s.
    pub dt: f64,
    /// Upper bound on the number of steps.
    pub steps: usize,
    /// Keep every k-th step.
    pub record_every: usize,
    /// RK4 or Euler.
    pub integrator: Integrator,
    /// The vehicles.
    pub model: Model3,
    /// Initial positions, ft.
    pub positions: Vec<P3>,
    /// Initial speeds, ft/s.
    pub speeds: Vec<f64>,
    /// Initial headings ψ, rad.
    pub headings: Vec<f64>,
    /// Initial flight-path angles γ, rad.
    pub gammas: Vec<f64>,
    /// Eq. (6) (uniform or per-pair c2; not the lattice).
    pub potential: SwarmPotential,
    /// Vehicle limits (a double integrator's a_max is `u1_max`, its v_max `v_max`).
    pub limits: Limits3,
    /// f(t), body frame for the point mass, inertial for the double integrator.
    pub uncertainty: Uncertainty3,
    /// Per-UAV phases of f1, f2, f3, rad.
    pub phases: Vec<[f64; 3]>,
    /// The sliding-mode law.
    pub controller: Smc,
    /// The SGC command.
    pub guidance: Guidance3,
    /// The run ends when the SGC is within `goal_tolerance` of it.
    pub goal: Option<P3>,
    /// ft.
    pub goal_tolerance: f64,
    /// The swarm hovers at the goal (a double integrator, `mission.arrival = "loiter"`):
    /// the run goes on after the arrival until its duration ends.
    pub hover: bool,
    /// Obstacles, known and pop-up.
    pub obstacles: Vec<Obstacle3>,
    /// `(agent, time)`: the agent drops out of the swarm at that time.
    pub failures: Vec<(usize, f64)>,
    /// Two UAVs closer than this collide, ft.
    pub collision_distance: f64,
    /// Two UAVs closer than this are a near miss, ft.
    pub near_miss_distance: f64,
}

impl Config3 {
    /// The number of UAVs.
    pub fn count(&self) -> usize {
        self.positions.len()
    }

    /// Checks every field; the error names the key.
    pub fn validate(&self) -> Result<()> {
        let n = self.count();
        if n == 0 {
            return Err(Error::invalid("swarm.count", "needs at least one UAV"));
        }
        positive("sim.dt", self.dt)?;
        if self.record_every == 0 {
            return Err(Error::invalid("sim.record_every", "must be ≥ 1, got 0"));
        }
        for (key, len) in [
            ("swarm.speed", self.speeds.len()),
            ("swarm.heading_deg", self.headings.len()),
            ("swarm.flight_path_deg", self.gammas.len()),
            ("uncertainty.phase", self.phases.len()),
        ] {
            if len != n {
                return Err(Error::invalid(key, format!("needs {n} values, got {len}")));
            }
        }
        let finite = |key: &str, v: &[f64]| -> Result<()> {
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(Error::invalid(key, format!("[{i}] is not finite"))),
                None => Ok(()),
            }
        };
        finite("swarm.positions", self.positions.as_flattened())?;
        finite("swarm.speed", &self.speeds)?;
        finite("swarm.heading_deg", &self.headings)?;
        finite("swarm.flight_path_deg", &self.gammas)?;
        self.check_limits()?;
        if let Repulsion::Lattice(_) = self.potential.repulsion {
            return Err(Error::invalid(
                "swarm.potential",
                "the lattice has no 3-D form yet; use eq. (6)",
            ));
        }
        self.potential.check_count(n)?;
        positive("mission.goal_tolerance", self.goal_tolerance)?;
        if self.hover && self.model != Model3::DoubleIntegrator {
            return Err(Error::invalid(
                "mission.arrival",
                "\"loiter\" in 3-D: only a double integrator (it hovers at the goal)",
            ));
        }
        positive("sim.collision_distance", self.collision_distance)?;
        for &(a, t) in &self.failures {
            if a >= n || !t.is_finite() {
                return Err(Error::invalid(
                    "failure",
                    format!("agent {a} at {t} s: needs an agent below {n} and a finite time"),
                ));
            }
        }
        Ok(())
    }

    fn check_limits(&self) -> Result<()> {
        let l = &self.limits;
        positive("vehicle.u1_max_g", l.u1_max)?;
        positive("vehicle.u2_max_g", l.u2_max)?;
        positive("vehicle.u3_max_g", l.u3_max)?;
        let v_ok = l.v_min >= 0.0 && l.v_min < l.v_max && l.v_max.is_finite();
        if !v_ok {
            return Err(Error::invalid(
                "vehicle.speed_range",
                format!("needs 0 ≤ lo < hi, got [{}, {}]", l.v_min, l.v_max),
            ));
        }
        if self.model != Model3::PointMass {
            return Ok(()); // no flight-path angle limits: they bound the point mass only
        }
        let lim = 80f64.to_radians();
        if !(l.gamma_min < 0.0 && l.gamma_max > 0.0 && -l.gamma_min < lim && l.gamma_max < lim) {
            return Err(Error::invalid(
                "vehicle.flight_path_deg",
                format!(
                    "needs −80° < lo < 0 < hi < 80°, got [{:.3}, {:.3}]°",
                    l.gamma_min.to_degrees(),
                    l.gamma_max.to_degrees()
                ),
            ));
        }
        match self
            .gammas
            .iter()
            .position(|g| *g < l.gamma_min || *g > l.gamma_max)
        {
            Some(i) => Err(Error::invalid(
                "swarm.flight_path_deg",
                format!("UAV {i}: outside vehicle.flight_path_deg"),
            )),
            None => Ok(()),
        }
    }
}
