//! The stepper. One step at time `t` is five stages over state that each stage owns:
//! 1. **timeline**: changes due by `t` (scheduled `[[event]]`s and failures), obstacles
//!    placed where they are at `t`, pop-ups appearing or detected, departures, and the
//!    formation blend ([`Timeline`], [`World`], [`Swarm`]);
//! 2. **sense**: the total gradient ∇(J_swarm + J_obs) for the active UAVs
//!    ([`Scratch`]), and the per-step measurements: Table 1, collision episodes, near
//!    misses, danger areas ([`Trackers`]);
//! 3. **control**: the SGC command (eq. 9) and, for point-mass UAVs, the sliding surface
//!    (eq. 15) and the control (eq. 22 as corrected in docs/paper.md), saturated ([`Law`],
//!    [`Mission`]);
//! 4. **record** the frame if due; stop at the goal or at the end of the duration
//!    ([`Recorder`]);
//! 5. **integrate** over `dt` with the control held (zero-order hold): RK4 or Euler.
//!
//! A change made through [`Simulator::apply`] between steps goes through the same code
//! as one scheduled in the file for that step, so the two give the same bits.

use super::change::{check_decentral, check_spacing, Change, Scheduled, Spacing};
use super::communicate::Comms;
use super::config::SimConfig;
use super::integrate::{self, hyp};
use super::law::Law;
use super::mission::{Arrival, Mission};
use super::model::Model;
use super::perceive::Perception;
use super::recorder::Recorder;
use super::sense::Scratch;
use super::shield::{Shield, View};
use super::slots::Slots;
use super::swarm::Swarm;
use super::timeline::Timeline;
use super::trackers::Trackers;
use super::world::World;
use crate::control::{Gain, Smc, Switching};
use crate::dynamics::{Integrator, PointMass, TrigCarry};
use crate::error::{Error, Result};
use crate::events::{Event, EventKind};
use crate::obstacles::P2;
use crate::potential::{threads, ObstacleField};

/// Table 1: per UAV, the smallest distance seen at any step to another UAV, to a known
/// obstacle and to a pop-up threat (its original shape, once it has appeared).
/// `NaN` where there is no such obstacle (or no other UAV).
#[derive(Debug, Clone, PartialEq)]
pub struct MinDistances {
    /// ft.
    pub inter_uav: Vec<f64>,
    /// ft.
    pub known_obstacle: Vec<f64>,
    /// ft.
    pub popup: Vec<f64>,
}

/// Where the run is in time.
#[derive(Debug, Clone, Copy)]
struct Clock {
    k: u64,
    n_steps: u64,
    done: bool,
    /// The last step whose frame was recorded.
    recorded: Option<u64>,
}

/// A running simulation.
#[derive(Debug, Clone)]
pub struct Simulator {
    cfg: SimConfig,
    clock: Clock,
    swarm: Swarm,
    world: World,
    mission: Mission,
    timeline: Timeline,
    law: Law,
    trackers: Trackers,
    events: Vec<Event>,
    rec: Recorder,
    sc: Scratch,
    phase_cs: Vec<[(f64, f64); 2]>,
    trig_carry: TrigCarry,
    perception: Perception,
    comms: Comms,
    shield: Shield,
    /// The first time every UAV in the swarm was within the goal tolerance of the goal
    /// in force (NaN: not yet; a relocation starts it afresh).
    all_at_goal: f64,
}

/// An error naming the first active UAV (and the first of its x, y, speed, heading)
/// that is not finite at time `t`.
fn check_finite(ids: &[usize], agents: &[PointMass], t: f64) -> Result<()> {
    for &i in ids {
        let a = &agents[i];
        for (name, v) in [("x", a.x), ("y", a.y), ("speed", a.v), ("heading", a.psi)] {
            if !v.is_finite() {
                return Err(Error::Simulation {
                    t,
                    agent: i,
                    what: format!("{name} is not finite"),
                });
            }
        }
    }
    Ok(())
}

fn controller_data(c: &Smc) -> Vec<f64> {
    let (g, u0) = match c.gain {
        Gain::Equivalent => (0.0, f64::NAN),
        Gain::Paper => (1.0, f64::NAN),
        Gain::Constant(u) => (2.0, u),
    };
    let (sw, phi) = match c.switching {
        Switching::Sign => (0.0, f64::NAN),
        Switching::Sat(p) => (1.0, p),
        Switching::Tanh(p) => (2.0, p),
    };
    vec![g, u0, sw, phi, c.epsilon]
}

/// The most steps a run may take (`sim.duration / sim.dt`).
pub const MAX_STEPS: f64 = 1e12;

impl Simulator {
    /// Validates the configuration and sets up the run at t = 0.
    pub fn new(cfg: SimConfig) -> Result<Self> {
        cfg.validate()?;
        let n = cfg.positions.len();
        let steps_f = (cfg.duration / cfg.dt).round();
        if steps_f > MAX_STEPS {
            return Err(Error::invalid(
                "sim.dt",
                format!(
                    "{:e} s makes sim.duration = {} s {steps_f:.3e} steps, more than {MAX_STEPS:e}",
                    cfg.dt, cfg.duration
                ),
            ));
        }
        let n_steps = steps_f as u64;
        let frames = (n_steps / cfg.record_every as u64 + 2) as usize;
        let agents: Vec<PointMass> = (0..n)
            .map(|i| PointMass {
                x: cfg.positions[i][0],
                y: cfg.positions[i][1],
                v: cfg.speeds[i],
                psi: cfg.headings[i],
            })
            .collect();
        Ok(Self {
            clock: Clock {
                k: 0,
                n_steps,
                done: false,
                recorded: None,
            },
            swarm: Swarm::new(agents, cfg.potential.clone()),
            world: World::new(&cfg.obstacles),
            mission: Mission::new(cfg.guidance.clone(), cfg.goal, cfg.goal_tolerance),
            timeline: Timeline::new(&cfg.failures, &cfg.changes),
            law: Law::new(cfg.controller, n),
            trackers: Trackers::new(n, cfg.obstacles.len()),
            events: Vec::new(),
            rec: Recorder::with_capacity(n, frames)?,
            sc: Scratch::new(n),
            perception: Perception::new(cfg.sensing, cfg.seed, n),
            shield: Shield::new(cfg.safety, n),
            comms: Comms::new(
                cfg.communication,
                crate::decentral::Zones::new(&cfg.zones),
                cfg.seed,
                n,
            ),
            all_at_goal: f64::NAN,
            trig_carry: TrigCarry::default(),
            phase_cs: cfg
                .phases
                .iter()
                .map(|p| [(p[0].cos(), p[0].sin()), (p[1].cos(), p[1].sin())])
                .collect(),
            cfg,
        })
    }

    /// This simulator as [`Simulator::new`] would make it from its configuration with
    /// these initial `positions` instead: only the agents' positions depend on them, so
    /// a clone with those replaced is that state, without building the world, the
    /// mission and the buffers again (an environment's reset). Only before the first
    /// step; the positions are checked as `validate` checks them.
    pub fn placed(&self, positions: &[P2]) -> Result<Simulator> {
        if self.clock.k != 0 || self.clock.recorded.is_some() || !self.events.is_empty() {
            return Err(Error::invalid(
                "positions",
                "a simulator can be placed anew only before its first step",
            ));
        }
        if positions.len() != self.cfg.positions.len() {
            return Err(Error::invalid(
                "positions",
                format!(
                    "need {} rows, got {}",
                    self.cfg.positions.len(),
                    positions.len()
                ),
            ));
        }
        for (i, p) in positions.iter().enumerate() {
            crate::obstacles::check_point(&format!("swarm.positions[{i}]"), *p)?;
        }
        let mut s = self.clone();
        s.cfg.positions.copy_from_slice(positions);
        for (a, p) in s.swarm.agents.iter_mut().zip(positions) {
            (a.x, a.y) = (p[0], p[1]);
        }
        Ok(s)
    }

    /// What the swarm does at the goal (`mission.arrival`); set before the first step.
    /// Loitering needs a goal; point-mass UAVs orbit it on a radius they can turn on
    /// (`R ≥ V²/u2_max` at the mission speed V), and a double integrator hovers there
    /// ([`Arrival::Hover`], a loiter without a radius).
    pub fn set_arrival(&mut self, arrival: Arrival) -> Result<()> {
        if arrival != Arrival::Stop && self.mission.goal.is_none() {
            return Err(Error::invalid(
                "mission.arrival",
                "\"loiter\" needs mission.goal",
            ));
        }
        match (arrival, self.cfg.model) {
            (Arrival::Stop, _)
            | (Arrival::Loiter { .. }, Model::PointMass)
            | (Arrival::Hover, Model::DoubleIntegrator) => {}
            (Arrival::Hover, Model::PointMass) => {
                return Err(Error::invalid(
                    "mission.loiter_radius",
                    "point-mass UAVs cannot hover: \"loiter\" needs an orbit radius",
                ))
            }
            (Arrival::Loiter { .. }, Model::DoubleIntegrator) => {
                return Err(Error::invalid(
                    "mission.loiter_radius",
                    "does not apply to a double integrator (it hovers at the goal)",
                ))
            }
            (_, Model::Kinematic) => {
                return Err(Error::invalid(
                    "mission.arrival",
                    "\"loiter\" needs swarm.model = \"point-mass\" (orbit) or \
                     \"double-integrator\" (hover)",
                ))
            }
        }
        if let Arrival::Loiter { radius } = arrival {
            let v = match self.mission.guidance() {
                crate::guidance::Guidance::Path { speed, .. }
                | crate::guidance::Guidance::Goal { speed, .. } => *speed,
                crate::guidance::Guidance::Constant { .. } => 0.0,
            };
            let r_min = v * v / self.cfg.limits.u2_max;
            if !(radius.is_finite() && radius >= r_min && radius > 0.0) {
                return Err(Error::invalid(
                    "mission.loiter_radius",
                    format!(
                        "must be ≥ V²/u2_max = {r_min:.1} ft (the tightest turn at the mission \
                         speed {v} ft/s), got {radius}"
                    ),
                ));
            }
        }
        self.mission.arrival = arrival;
        Ok(())
    }

    /// Formation slots that turn with the path ([`Slots`]); set before the first step.
    /// Point-mass UAVs, with path (or constant) guidance.
    pub fn set_slots(&mut self, slots: Slots) -> Result<()> {
        if !self.cfg.model.is_second_order() {
            return Err(Error::invalid(
                "swarm.formation_slots",
                "needs swarm.model = \"point-mass\" or \"double-integrator\"",
            ));
        }
        if self.mission.heading(0.0).is_none() {
            return Err(Error::invalid(
                "swarm.formation_slots",
                "needs a path to turn with (this run's guidance flies straight at the goal)",
            ));
        }
        if !self.perception.exact() || self.comms.consensus() {
            return Err(Error::invalid(
                "swarm.formation_slots",
                "does not combine with [sensing] or communication.sgc = \"consensus\" yet \
                 (the slots are placed around the true SGC)",
            ));
        }
        let slots = Slots::new(slots.offsets, slots.gain, self.swarm.len())?;
        self.swarm.slots = Some(slots);
        Ok(())
    }

    /// The most threads the pair kernel may use (from 64 UAVs; whether more than one pays
    /// is measured as the simulator runs, [`crate::potential::tune`]). Results do not
    /// depend on it.
    pub fn set_threads(&mut self, n: usize) {
        self.sc.threads = if n == 0 { threads() } else { n };
        self.sc.kin.threads = self.sc.threads;
    }

    /// The thread count in use.
    pub fn threads(&self) -> usize {
        self.sc.threads
    }

    /// Makes this simulator an environment's copy from now on, which reports no
    /// Table 1 and no control statistics: it keeps neither (the limits, effort and
    /// chattering stay zero; the obstacle minima read NaN, and a fixed obstacle is
    /// queried only once a UAV could have reached it, which is all the collision
    /// episodes need), and it takes the uncertainty's sin/cos from a per-thread memo
    /// shared with the other copies stepped on its thread. Trajectories, events,
    /// rewards and observations keep their bits.
    pub fn as_environment_copy(&mut self) {
        let tr = &mut self.trackers;
        tr.control_stats = false;
        tr.obstacle_minima = false;
        tr.min_known.fill(f64::NAN);
        tr.min_popup.fill(f64::NAN);
        self.trig_carry = TrigCarry::shared();
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.clock.k as f64 * self.cfg.dt
    }

    /// Steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.clock.k
    }

    /// Total steps the duration allows.
    pub fn steps_total(&self) -> u64 {
        self.clock.n_steps
    }

    /// Whether the run is over (goal reached, duration used up, or no UAV left).
    pub fn is_done(&self) -> bool {
        self.clock.done
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Current UAV states (failed UAVs are frozen where they stopped).
    pub fn agents(&self) -> &[PointMass] {
        &self.swarm.agents
    }

    /// Each UAV's speed and heading now, as the frames record them
    /// ([`Swarm::speed_heading`]).
    pub fn speeds_headings(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        (0..self.swarm.len()).map(|i| self.swarm.speed_heading(i, self.cfg.model))
    }

    /// Whether each UAV is still in the swarm.
    pub fn active(&self) -> &[bool] {
        &self.swarm.active
    }

    /// The swarm now.
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }

    /// The mission now (goal, guidance, last command).
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The controller's settings now.
    pub fn controller(&self) -> Smc {
        self.law.smc
    }

    /// The first time every UAV still in the swarm was within the goal tolerance of the
    /// goal in force, s (NaN if not yet, or no goal).
    pub fn all_at_goal(&self) -> f64 {
        self.all_at_goal
    }

    /// How many UAVs in the swarm are within the goal tolerance of the goal now, and
    /// how many are in the swarm.
    pub fn within_goal(&self) -> (usize, usize) {
        let sw = &self.swarm;
        let Some(g) = self.mission.goal else {
            return (0, sw.ids.len());
        };
        let tol = self.mission.goal_tolerance;
        let k = sw
            .ids
            .iter()
            .filter(|&&i| hyp([sw.agents[i].x, sw.agents[i].y], g) <= tol)
            .count();
        (k, sw.ids.len())
    }

    /// Events so far.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The recorded frames.
    pub fn recorder(&self) -> &Recorder {
        &self.rec
    }

    /// The per-step measurements so far.
    pub fn trackers(&self) -> &Trackers {
        &self.trackers
    }

    /// The obstacles as they act in the potential now (pop-ups reshaped once detected,
    /// moving ones by their offsets).
    pub fn field(&self) -> &ObstacleField {
        self.world.field()
    }

    /// What the UAVs sense, and the sensing graph's groups.
    pub fn perception(&self) -> &Perception {
        &self.perception
    }

    /// Each UAV's own SGC estimate now: under consensus the one it formed in the last
    /// step (the one its control used); with exact information the true SGC of the
    /// current state. NaN for a UAV out of the swarm.
    pub fn sgc_estimates(&self) -> Vec<P2> {
        let n = self.swarm.len();
        if self.comms.consensus() {
            return self.comms.estimates.iter().map(|z| [z[0], z[1]]).collect();
        }
        let mut out = vec![[f64::NAN; 2]; n];
        if let Some((x, _)) = self.swarm.sgc() {
            for &i in &self.swarm.ids {
                out[i] = x;
            }
        }
        out
    }

    /// The safety filter: its settings, what it did this step, its totals.
    pub fn shield(&self) -> &Shield {
        &self.shield
    }

    /// What the UAVs hear: estimates, message counts, zones.
    pub fn comms(&self) -> &Comms {
        &self.comms
    }

    /// The world now.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Table 1 so far.
    pub fn min_distances(&self) -> MinDistances {
        let n = self.swarm.len();
        let any_known = self.world.obstacles.iter().any(|o| !o.popup);
        let any_popup = self.world.obstacles.iter().any(|o| o.popup);
        let fin = |v: f64, exists: bool| if exists && v.is_finite() { v } else { f64::NAN };
        let t = &self.trackers;
        MinDistances {
            inter_uav: (0..n).map(|i| fin(t.min_uav2[i].sqrt(), n > 1)).collect(),
            known_obstacle: (0..n).map(|i| fin(t.min_known[i], any_known)).collect(),
            popup: (0..n).map(|i| fin(t.min_popup[i], any_popup)).collect(),
        }
    }

    /// Takes a UAV out of the swarm now (as a `[[failure]]` would).
    pub fn fail(&mut self, agent: usize) -> Result<()> {
        self.apply(Change::Failure { agent }, "fail").map(|_| ())
    }

    /// Applies a change now, between steps, exactly as a change scheduled in the file
    /// for this step would be. `key` names the change in errors. Returns the index of
    /// an added obstacle.
    pub fn apply(&mut self, change: Change, key: &str) -> Result<Option<usize>> {
        let s = Scheduled {
            at: self.time(),
            change,
        };
        s.validate(key, self.swarm.len(), self.cfg.model, self.cfg.dt)?;
        self.apply_at(s.change, key)
    }

    fn obstacle_index(&self, k: usize, key: &str) -> Result<usize> {
        if k < self.world.len() {
            Ok(k)
        } else {
            Err(Error::invalid(
                key,
                format!("no obstacle {k} (there are {})", self.world.len()),
            ))
        }
    }

    fn apply_at(&mut self, change: Change, key: &str) -> Result<Option<usize>> {
        let t = self.time();
        match change {
            Change::Failure { agent } => {
                if self.swarm.fail(agent) {
                    self.law.clear(agent);
                    self.trackers.close(agent, t, &mut self.events);
                    self.shield.clear(agent, t, &mut self.events);
                    self.events
                        .push(Event::new(t, EventKind::Failure, Some(agent), vec![]));
                }
            }
            Change::AddObstacle(spec) => {
                let k = self.world.add(*spec, t, &mut self.events);
                self.trackers.add_obstacle();
                return Ok(Some(k));
            }
            Change::RemoveObstacle(k) => {
                let k = self.obstacle_index(k, key)?;
                self.world.remove(k, t, key, &mut self.events)?;
            }
            Change::ObstacleVelocity(k, v) => {
                let k = self.obstacle_index(k, key)?;
                self.world.set_velocity(k, v, t, key, &mut self.events)?;
            }
            Change::Formation { spacing, blend } => {
                check_spacing(key, &spacing, self.swarm.len())?;
                self.swarm.start_blend(&spacing, t, blend)?;
                let d = match spacing {
                    Spacing::Uniform(d) => d,
                    Spacing::Matrix(_) => f64::NAN,
                };
                self.events
                    .push(Event::new(t, EventKind::Formation, None, vec![blend, d]));
            }
            Change::Controller(smc) => {
                self.law.set(smc);
                let data = controller_data(&smc);
                self.events
                    .push(Event::new(t, EventKind::Controller, None, data));
            }
            Change::Command { agent, accel } => self.command(agent, accel, key)?,
            Change::Release { agent } => {
                if self.swarm.release(agent) {
                    self.events
                        .push(Event::new(t, EventKind::Command, Some(agent), vec![0.0]));
                }
            }
            Change::Route {
                waypoints,
                turn_radius,
                goal,
            } => {
                self.relocate(goal, &waypoints, turn_radius)?;
                self.all_at_goal = f64::NAN;
            }
            Change::Safety(s) => {
                let (c, on) = (&self.cfg, s.on());
                let f_bar = c.uncertainty.bound();
                super::change::check_brake(key, c.model, &c.limits, f_bar, on)?;
                self.shield.set(s, t, &mut self.events);
                let data = vec![
                    f64::from(u8::from(s.on())),
                    s.distance,
                    s.obstacle_distance,
                    s.gain,
                    f64::from(u8::from(s.commanded)),
                ];
                self.events
                    .push(Event::new(t, EventKind::Safety, None, data));
            }
            c @ (Change::Sensing(_)
            | Change::Communication(_)
            | Change::AddZone(_)
            | Change::RemoveZone(_)) => return self.apply_information(c, key),
        }
        Ok(None)
    }

    /// The changes to what the UAVs sense and hear ([`Perception`], [`Comms`]); returns
    /// the index of an added zone.
    fn apply_information(&mut self, change: Change, key: &str) -> Result<Option<usize>> {
        let t = self.time();
        let (kind, data) = match change {
            Change::Sensing(s) => {
                self.check_no_slots(key, !s.is_exact())?;
                self.perception.set(s);
                let rate = s.rate.unwrap_or(f64::NAN);
                let data = vec![s.range, s.position_noise, s.velocity_noise, rate];
                (EventKind::Sensing, data)
            }
            Change::Communication(c) => {
                self.check_no_slots(key, c.consensus())?;
                self.comms.set(c);
                let sgc = f64::from(u8::from(c.consensus()));
                let rate = c.rate.unwrap_or(f64::NAN);
                (
                    EventKind::Communication,
                    vec![sgc, c.range, c.latency, c.loss, rate],
                )
            }
            Change::AddZone(z) => return Ok(Some(self.comms.zones.add(*z, t, &mut self.events))),
            Change::RemoveZone(k) => {
                self.comms.zones.remove(k, t, key, &mut self.events)?;
                return Ok(None);
            }
            _ => return Ok(None),
        };
        self.events.push(Event::new(t, kind, None, data));
        Ok(None)
    }

    /// Formation slots sit around the true SGC: they do not combine with sensing or
    /// estimating for oneself.
    fn check_no_slots(&self, key: &str, used: bool) -> Result<()> {
        check_decentral(key, self.cfg.model, used)?;
        if used && self.swarm.slots.is_some() {
            return Err(Error::invalid(
                key,
                "does not combine with swarm.formation_slots yet (the slots are placed \
                 around the true SGC)",
            ));
        }
        Ok(())
    }

    fn command(&mut self, agent: usize, accel: P2, key: &str) -> Result<()> {
        if !self.swarm.active[agent] {
            return Err(Error::invalid(
                key,
                format!("UAV {agent} has failed and cannot be commanded"),
            ));
        }
        if self.swarm.command(agent, accel) {
            let t = self.time();
            let data = vec![1.0, accel[0], accel[1]];
            self.events
                .push(Event::new(t, EventKind::Command, Some(agent), data));
        }
        Ok(())
    }

    fn relocate(&mut self, goal: P2, waypoints: &[P2], turn_radius: f64) -> Result<()> {
        let t = self.time();
        self.mission
            .relocate(t, goal, waypoints, turn_radius, &mut self.events)?;
        // A swarm that had arrived flies on to the new goal while time remains.
        if self.clock.done && !self.swarm.ids.is_empty() && self.clock.k < self.clock.n_steps {
            self.clock.done = false;
        }
        Ok(())
    }

    /// Advances up to `n` steps; stops early when the run is over. Returns the steps taken.
    ///
    /// Interruptible ([`crate::interrupt`]): on an armed thread it looks once per step,
    /// and a step whose kernels were interrupted is thrown away (the state is that of the
    /// last whole step).
    pub fn step(&mut self, n: u64) -> Result<u64> {
        let mut taken = 0;
        while taken < n && !self.clock.done {
            if crate::interrupt::poll() {
                break;
            }
            let k = self.clock.k;
            self.step_once()?;
            taken += self.clock.k - k;
        }
        Ok(taken)
    }

    /// Runs to the end (or until interrupted, see [`Simulator::step`]).
    pub fn run(&mut self) -> Result<()> {
        while !self.clock.done && !crate::interrupt::poll() {
            self.step_once()?;
        }
        Ok(())
    }

    /// The run as it stands, with a last frame at the current state if that was not
    /// recorded yet: the frame the next step would record (its timeline applied, its
    /// controls as they would be applied). `self` is left as it is.
    pub fn snapshot(&self) -> Result<Simulator> {
        let mut s = self.clone();
        if s.clock.recorded != Some(s.clock.k) && !s.clock.done {
            let t = s.time();
            s.schedule(t)?;
            if !s.sense(t) {
                return Ok(s);
            }
            s.law_control(t)?;
            s.record(t);
        }
        Ok(s)
    }

    /// Stage 1: the timeline.
    fn schedule(&mut self, t: f64) -> Result<()> {
        let eps = 1e-9 * self.cfg.dt;
        while let Some(c) = self.timeline.pop_due(t, eps) {
            self.apply_at(c, "event")?;
        }
        self.world.place(t);
        self.comms.zones.update(t, eps, &mut self.events);
        // The UAVs' positions and SGC only while some obstacle may yet appear or be
        // detected (the only parts of the update that read them).
        let (pts, sgc) = if self.world.awaits_detection() {
            let n = self.swarm.ids.len().max(1) as f64;
            let sx: f64 = self.swarm.ids.iter().map(|&i| self.swarm.agents[i].x).sum();
            let sy: f64 = self.swarm.ids.iter().map(|&i| self.swarm.agents[i].y).sum();
            (self.sc.points(&self.swarm), [sx / n, sy / n])
        } else {
            (&[][..], [f64::NAN; 2])
        };
        let g = self.mission.guidance();
        self.world.update(t, eps, pts, sgc, g, &mut self.events)?;
        self.swarm.blend_to(t);
        Ok(())
    }

    /// Stage 2: the gradient and the per-step measurements. False if the kernel was
    /// interrupted (its result is partial: nothing is measured).
    fn sense(&mut self, t: f64) -> bool {
        let model = self.cfg.model;
        self.sc.gather(&self.swarm, model);
        let with_rate = model.is_second_order() && self.law.smc.feeds_forward();
        // A GPS-denied zone makes every UAV measure itself against the obstacles.
        let exact = self.perception.exact() && !self.comms.zones.any_gps();
        let small = self.swarm.ids.len() <= super::sense::NEAREST_ONLY_MAX;
        if exact && small && !self.law.uses_gradient(&self.swarm, model) {
            self.sc.nearest_only();
        } else if exact {
            self.sc.sense(&self.swarm, &self.world, with_rate);
        } else {
            let (k, dt) = (self.clock.k, self.cfg.dt);
            let z = &self.comms.zones;
            let p = &mut self.perception;
            p.sense(
                k,
                t,
                dt,
                &self.swarm,
                &self.world,
                z,
                &mut self.sc,
                with_rate,
            );
        }
        if crate::interrupt::requested() {
            return false;
        }
        let m = self.swarm.ids.len();
        self.perception.track_groups(t, m, &mut self.events);
        let range = self.perception.sensing.range;
        let (k, dt) = (self.clock.k, self.cfg.dt);
        self.comms.step(k, t, dt, &self.swarm, &self.sc, range);
        // The heading only with slots to turn (it evaluates the path).
        let slots = self.swarm.slots.as_ref();
        if let Some((s, (hd, _))) = slots.and_then(|s| Some((s, self.mission.heading(t)?))) {
            let sc = &mut self.sc;
            s.add_gradient(
                &self.swarm.ids,
                &sc.xs,
                &sc.ys,
                hd,
                [&mut sc.gx, &mut sc.gy],
            );
        }
        let tr = &mut self.trackers;
        let (ids, agents) = (&self.swarm.ids, &self.swarm.agents);
        let (cd, nd) = (self.cfg.collision_distance, self.cfg.near_miss_distance);
        tr.pairs(t, ids, &self.sc.d2, cd, nd, &mut self.events);
        tr.obstacles(t, ids, agents, &self.world, &mut self.events);
        tr.danger(t, ids, agents, &self.world);
        true
    }

    /// Stage 3: the command and the controls.
    fn law_control(&mut self, t: f64) -> Result<()> {
        let c = &self.cfg;
        self.law.control(
            t,
            c.model,
            &mut self.mission,
            &mut self.swarm,
            &self.world,
            &mut self.sc,
            &c.limits,
            &c.uncertainty,
            self.comms.consensus().then_some(&self.comms.estimates[..]),
        )?;
        if self.swarm.ids.is_empty() {
            // No UAV left: there is no SGC (not the origin).
            self.mission.sgc = [f64::NAN; 2];
        }
        self.filter(t);
        Ok(())
    }

    /// Stage 3b: the safety filter over the commands ([`Shield`]).
    fn filter(&mut self, t: f64) {
        if !self.shield.safety.on() {
            // Only the record of the law's command: what the filter would start from.
            let ids = &self.swarm.ids;
            let u = &self.law.u;
            self.shield.keep(ids, u);
            return;
        }
        let c = &self.cfg;
        let view = View {
            k: self.clock.k,
            t,
            dt: c.dt,
            model: c.model,
            swarm: &self.swarm,
            sc: &self.sc,
            field: self.world.field(),
            sensing: &self.perception.sensing,
            seed: self.perception.seed,
            zones: &self.comms.zones,
            lim: &c.limits,
            f_bar: c.uncertainty.bound(),
        };
        self.shield.apply(&view, &mut self.law.u);
    }

    /// Stage 4: records the frame if due; returns whether the run ends here.
    fn record_or_stop(&mut self, t: f64) -> bool {
        let due = self.clock.k % self.cfg.record_every as u64 == 0;
        let at_goal = self.mission.at_goal();
        let at_end = self.clock.k >= self.clock.n_steps;
        if self.all_at_goal.is_nan() && at_goal {
            let (k, m) = self.within_goal();
            if k == m && m > 0 {
                self.all_at_goal = t;
            }
        }
        // A loitering swarm arrives once and flies on until the duration ends.
        let loiters = self.mission.loiters();
        let arrives = at_goal && !self.mission.loitering();
        let last = (at_goal && !loiters) || at_end || self.swarm.ids.is_empty();
        if (due || last) && self.clock.recorded != Some(self.clock.k) {
            self.record(t);
        }
        if arrives {
            // The test is the SGC's: say too how many UAVs were within the tolerance.
            let (k, m) = self.within_goal();
            let dist = self.mission.goal_distance().unwrap_or(f64::NAN);
            let data = vec![dist, k as f64, m as f64];
            self.events.push(Event::new(t, EventKind::Goal, None, data));
            if loiters {
                // Radius and speed were checked by set_arrival.
                self.mission.arrive(t).ok();
            }
        }
        if last {
            self.clock.done = true;
        }
        last
    }

    fn record(&mut self, t: f64) {
        let model = self.cfg.model;
        let (sw, law) = (&self.swarm, &self.law);
        let r = &mut self.rec;
        r.t.push(t);
        for (i, a) in sw.agents.iter().enumerate() {
            r.positions.extend_from_slice(&[a.x, a.y]);
            r.velocities.extend_from_slice(&sw.vel[i]);
            // A failed UAV has stopped: speed 0, consistent with its zero velocity.
            let (sp, hd) = sw.speed_heading(i, model);
            r.speeds.push(sp);
            r.headings.push(hd);
            r.controls.extend_from_slice(&law.u[i]);
            r.nominal.extend_from_slice(&self.shield.nominal[i]);
            r.safety.push(self.shield.state[i]);
            r.sliding.extend_from_slice(&law.s[i]);
            r.active.push(sw.active[i]);
            let e = self.comms.estimates[i];
            r.estimates.extend_from_slice(&[e[0], e[1]]);
        }
        r.components.push(self.perception.groups as u32);
        r.sgc.extend_from_slice(&self.mission.sgc);
        r.reference.extend_from_slice(&self.mission.cmd().p_ref);
        self.clock.recorded = Some(self.clock.k);
    }

    /// Stage 5: integrates the active UAVs over `dt`.
    fn integrate(&mut self, t: f64) -> Result<()> {
        let dt = self.cfg.dt;
        let c = &self.cfg;
        let sw = &mut self.swarm;
        let tr = &mut self.trackers;
        tr.accrue(dt, &sw.ids);
        if tr.control_stats {
            tr.controls(dt, &sw.ids, &self.law.u, &sw.agents, &c.limits, c.model);
        }
        match c.model {
            Model::PointMass | Model::DoubleIntegrator => {
                let s = integrate::Step {
                    dt,
                    lim: &c.limits,
                    integ: c.integrator,
                    unc: &c.uncertainty,
                    trig: c.uncertainty.trig_carried(t, dt, &mut self.trig_carry),
                    u: &self.law.u,
                    phase_cs: &self.phase_cs,
                };
                let (sc, travel) = (&mut self.sc, &mut tr.travel);
                match (c.model, c.integrator) {
                    (Model::DoubleIntegrator, _) => {
                        integrate::double_integrator(&s, sw, sc, travel)
                    }
                    (_, Integrator::Rk4) => integrate::point_mass_rk4(&s, sw, sc, travel),
                    _ => integrate::point_mass(&s, sw, sc, travel),
                }
            }
            Model::Kinematic => {
                let sc = &mut self.sc;
                let lt = self.mission.local_time(t);
                let g = self.mission.guidance();
                let field = self.world.field();
                let k1 = Some((&sc.fx[..], &sc.fy[..]));
                sc.kin.step(
                    &sw.pot,
                    field,
                    g,
                    c.integrator,
                    lt,
                    dt,
                    &mut sc.xs,
                    &mut sc.ys,
                    k1,
                );
                for (a, &i) in sw.ids.iter().enumerate() {
                    let s = &mut sw.agents[i];
                    let before = [s.x, s.y];
                    (s.x, s.y) = (sc.xs[a], sc.ys[a]);
                    tr.travel[i] += hyp(before, [s.x, s.y]);
                }
            }
        }
        check_finite(&sw.ids, &sw.agents, t + dt)
    }

    fn step_once(&mut self) -> Result<()> {
        if self.clock.done {
            return Ok(());
        }
        let t = self.time();
        self.schedule(t)?;
        // An interrupted kernel leaves the step undone; stage 1 is idempotent, so the
        // step can be taken again from here.
        if !self.sense(t) {
            return Ok(());
        }
        self.law_control(t)?;
        if crate::interrupt::requested() {
            return Ok(());
        }
        if self.record_or_stop(t) {
            return Ok(());
        }
        let sh = &mut self.shield;
        sh.commit(&self.swarm.ids, &self.sc.d2, t, &mut self.events);
        self.integrate(t)?;
        self.clock.k += 1;
        Ok(())
    }
}
