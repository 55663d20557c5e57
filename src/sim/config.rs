//! Everything a run needs, as plain data. The Python scenario layer validates the TOML
//! and builds this; [`SimConfig::validate`] checks it again on the Rust side.

use super::change::{check_decentral, Scheduled};
use super::model::Model;
use super::obstacle_spec::ObstacleSpec;
use crate::control::Smc;
use crate::decentral::{Communication, Sensing, ZoneSpec};
use crate::dynamics::{Integrator, Limits, Uncertainty};
use crate::error::{positive, Error, Result};
use crate::guidance::Guidance;
use crate::obstacles::check_velocity;
use crate::obstacles::P2;
use crate::potential::SwarmPotential;
use crate::safety::Safety;

/// A UAV that stops and drops out of the swarm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// The UAV, 0-based.
    pub agent: usize,
    /// When, s.
    pub at: f64,
}

/// A whole run.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Vehicle model.
    pub model: Model,
    /// Integrator.
    pub integrator: Integrator,
    /// Fixed step, s.
    pub dt: f64,
    /// Upper bound on the simulated time, s.
    pub duration: f64,
    /// Keep every k-th step.
    pub record_every: usize,
    /// Initial positions, ft.
    pub positions: Vec<P2>,
    /// Initial speeds, ft/s.
    pub speeds: Vec<f64>,
    /// Initial headings, rad.
    pub headings: Vec<f64>,
    /// The swarm potential.
    pub potential: SwarmPotential,
    /// Vehicle limits.
    pub limits: Limits,
    /// f(t).
    pub uncertainty: Uncertainty,
    /// Per-UAV phases of f1 and f2, rad.
    pub phases: Vec<[f64; 2]>,
    /// Controller.
    pub controller: Smc,
    /// SGC guidance.
    pub guidance: Guidance,
    /// Goal: the run ends when the SGC is within `goal_tolerance` of it.
    pub goal: Option<P2>,
    /// ft.
    pub goal_tolerance: f64,
    /// Obstacles, known and pop-up.
    pub obstacles: Vec<ObstacleSpec>,
    /// Scheduled failures.
    pub failures: Vec<Failure>,
    /// Two UAVs closer than this collide, ft.
    pub collision_distance: f64,
    /// Two UAVs closer than this are a near miss (counted, not an event), ft.
    pub near_miss_distance: f64,
    /// Changes scheduled in the scenario file (`[[event]]`), applied at their times.
    pub changes: Vec<Scheduled>,
    /// The run's seed (measurement noise, message losses).
    pub seed: u64,
    /// What each UAV measures (`[sensing]`; default exact).
    pub sensing: Sensing,
    /// How each UAV learns the SGC (`[communication]`; default exact).
    pub communication: Communication,
    /// Areas that jam links or deny GPS (`[[zone]]`).
    pub zones: Vec<ZoneSpec>,
    /// `[safety]`: the control-barrier-function filter over each UAV's command.
    pub safety: Safety,
}

impl SimConfig {
    /// The vehicle's limits: `0 < V_min < V_max` for the point mass (eq. 10 divides by
    /// V), `V_min = 0 < V_max` and `u1_max = u2_max = a_max` for the double integrator.
    fn validate_limits(&self) -> Result<()> {
        let l = &self.limits;
        if self.model == Model::DoubleIntegrator {
            if l.v_min != 0.0 || !(l.v_max.is_finite() && l.v_max > 0.0) {
                return Err(Error::invalid(
                    "vehicle.speed_range",
                    format!(
                        "a double integrator needs [0, v_max] with v_max > 0, got [{}, {}]",
                        l.v_min, l.v_max
                    ),
                ));
            }
            positive("vehicle.accel_max_g", l.u1_max)?;
            if l.u2_max != l.u1_max {
                return Err(Error::invalid(
                    "vehicle.accel_max_g",
                    "a double integrator has one acceleration limit (u1_max = u2_max)",
                ));
            }
            return Ok(());
        }
        positive("vehicle.speed_range[0]", l.v_min)?;
        if !(l.v_max.is_finite() && l.v_max > l.v_min) {
            return Err(Error::invalid(
                "vehicle.speed_range",
                format!("need 0 < min < max, got [{}, {}]", l.v_min, l.v_max),
            ));
        }
        positive("vehicle.u1_max_g", l.u1_max)?;
        positive("vehicle.u2_max_g", l.u2_max).map(|_| ())
    }

    /// Checks the configuration; the error names the field.
    pub fn validate(&self) -> Result<()> {
        let n = self.validate_run()?;
        self.validate_swarm(n)?;
        self.validate_schedule(n)?;
        positive("mission.goal_tolerance", self.goal_tolerance)?;
        positive("sim.collision_distance", self.collision_distance)?;
        if !(self.near_miss_distance.is_finite() && self.near_miss_distance >= 0.0) {
            return Err(Error::invalid(
                "sim.near_miss_distance",
                format!("must be ≥ 0, got {}", self.near_miss_distance),
            ));
        }
        self.validate_motion()?;
        for (i, c) in self.changes.iter().enumerate() {
            c.validate(&format!("event[{i}]"), n, self.model, self.dt)?;
        }
        self.sensing.validate("sensing", self.dt)?;
        self.communication.validate("communication", self.dt)?;
        check_decentral("sensing", self.model, !self.sensing.is_exact())?;
        check_decentral("communication", self.model, self.communication.consensus())?;
        for (i, z) in self.zones.iter().enumerate() {
            z.validate(&format!("zone[{i}]"))?;
        }
        self.safety.validate("safety")?;
        let on = self.safety.on();
        super::change::check_safety("safety", self.model, on)?;
        let f_bar = self.uncertainty.bound();
        super::change::check_brake("safety", self.model, &self.limits, f_bar, on)
    }

    /// The run's own settings and the swarm's size; returns N.
    fn validate_run(&self) -> Result<usize> {
        let n = self.positions.len();
        if n == 0 {
            return Err(Error::invalid("swarm.count", "need at least one UAV"));
        }
        positive("sim.dt", self.dt)?;
        if !(self.duration.is_finite() && self.duration >= 0.0) {
            return Err(Error::invalid(
                "sim.duration",
                format!("must be finite and ≥ 0, got {}", self.duration),
            ));
        }
        if self.record_every == 0 {
            return Err(Error::invalid("sim.record_every", "must be ≥ 1, got 0"));
        }
        if self.speeds.len() != n || self.headings.len() != n || self.phases.len() != n {
            return Err(Error::invalid(
                "swarm",
                "speeds, headings and phases need one entry per UAV",
            ));
        }
        Ok(n)
    }

    /// Positions, the potential's size, the vehicle limits and the initial speeds.
    fn validate_swarm(&self, n: usize) -> Result<()> {
        for (i, p) in self.positions.iter().enumerate() {
            crate::obstacles::check_point(&format!("swarm.positions[{i}]"), *p)?;
        }
        self.potential.check_count(n)?;
        self.validate_limits()?;
        let l = &self.limits;
        if self.model.is_second_order() {
            for (i, &v) in self.speeds.iter().enumerate() {
                if !(v >= l.v_min && v <= l.v_max) {
                    return Err(Error::invalid(
                        "swarm.speed",
                        format!(
                            "UAV {i}: must be within the speed range [{}, {}], got {v}",
                            l.v_min, l.v_max
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The failures' UAVs and times, and when pop-ups appear and are detected.
    fn validate_schedule(&self, n: usize) -> Result<()> {
        for (i, f) in self.failures.iter().enumerate() {
            if f.agent >= n {
                return Err(Error::invalid(
                    format!("failure[{i}].agent"),
                    format!("must be < {n}, got {}", f.agent),
                ));
            }
            if !(f.at.is_finite() && f.at >= 0.0) {
                return Err(Error::invalid(
                    format!("failure[{i}].at"),
                    format!("must be ≥ 0, got {}", f.at),
                ));
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            if let Some(a) = o.appear_at {
                if !(a.is_finite() && a >= 0.0) {
                    return Err(Error::invalid(
                        format!("obstacle[{i}].appear_at"),
                        format!("must be ≥ 0, got {a}"),
                    ));
                }
            }
            if let Some(r) = o.detect_range {
                positive(&format!("obstacle[{i}].detect_range"), r)?;
            }
        }
        Ok(())
    }

    /// How the obstacles move and when they leave.
    fn validate_motion(&self) -> Result<()> {
        for (i, o) in self.obstacles.iter().enumerate() {
            check_velocity(&format!("obstacle[{i}].velocity"), o.velocity)?;
            if let Some(a) = o.disappear_at {
                if !(a.is_finite() && a >= o.appear_at.unwrap_or(0.0)) {
                    return Err(Error::invalid(
                        format!("obstacle[{i}].disappear_at"),
                        format!("must be ≥ appear_at (or 0), got {a}"),
                    ));
                }
            }
        }
        Ok(())
    }
}
