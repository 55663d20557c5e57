//! One episode of a learning environment over a [`Simulator`]: the agents' commanded
//! accelerations held for a decision interval, then the reward, who terminated, and
//! whether the episode is over. Free of PyO3; `_core.Batch` steps many of these.
//!
//! The reward of UAV `i` over one decision interval is `Σ_k w_k·term_k`, over the terms
//! of [`RewardWeights::TERMS`] (docs/envs.md): progress (ft gained, as in
//! [`super::observe::progress`]), time in danger areas, collision, the SGC's tracking
//! error, cohesion, near misses, obstacle clearance, control effort, arrival and
//! failure. A UAV that collides (the core's collision event: inside an obstacle, or
//! closer than the collision distance to another UAV) is taken out of the swarm, as a
//! failure is. A term whose weight is 0 adds nothing (not even a signed zero), so the
//! weights `progress`, `danger`, `collision` alone give the former reward bit for bit.

use super::observe::{clearance, nearest_uav, progress, reference, reference_at, sgc};
use super::simulator::Simulator;
use crate::error::Result;
use crate::events::EventKind;
use crate::obstacles::P2;

/// The reward's weights, one per term of [`RewardWeights::TERMS`], and the lengths the
/// shaped terms are measured against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// Weights in the order of [`RewardWeights::TERMS`].
    pub w: [f64; RewardWeights::N],
    /// Cohesion compares each UAV's nearest-neighbour distance with this, ft (> 0).
    pub spacing: f64,
    /// Clearance penalizes a UAV closer than this to an obstacle's edge, ft (> 0).
    pub clearance: f64,
    /// Effort is `(‖accel‖ / accel_scale)²` per second, ft/s² (> 0).
    pub accel_scale: f64,
}

impl RewardWeights {
    /// Terms per UAV.
    pub const N: usize = 10;
    /// The terms, in the order of [`RewardWeights::w`] and of each UAV's row of terms
    /// written by [`Episode::step`]. Each is signed so that a positive weight rewards
    /// what the task wants: per decision interval of `Δt` s,
    /// - `progress`: ft gained along the mission ([`super::observe::progress`]);
    /// - `danger`: −(s inside danger areas);
    /// - `collision`: −1 in the interval the UAV collided;
    /// - `tracking`: −‖SGC − p_ref‖·Δt (ft·s), the SGC's tracking error of eq. (9);
    /// - `cohesion`: −|d/spacing − 1|·Δt, `d` the distance to its nearest other UAV;
    /// - `separation`: −(s closer than the near-miss distance to another UAV);
    /// - `clearance`: −max(0, 1 − c/clearance)·Δt, `c` its signed distance to the
    ///   nearest present obstacle;
    /// - `effort`: −(‖accel‖/accel_scale)²·Δt, its commanded acceleration;
    /// - `arrival`: +1 in the interval the SGC reached the goal;
    /// - `failure`: −1 in the interval it left the swarm without colliding.
    pub const TERMS: [&'static str; RewardWeights::N] = [
        "progress",
        "danger",
        "collision",
        "tracking",
        "cohesion",
        "separation",
        "clearance",
        "effort",
        "arrival",
        "failure",
    ];

    /// The weighted sum of one UAV's terms, in [`RewardWeights::TERMS`] order; terms
    /// weighted 0 are skipped (the first, progress, always counts).
    pub fn total(&self, terms: &[f64]) -> f64 {
        let mut r = self.w[0] * terms[0];
        for (w, t) in self.w.iter().zip(terms).skip(1) {
            if *w != 0.0 {
                r += w * t;
            }
        }
        r
    }
}

const PROGRESS: usize = 0;
const DANGER: usize = 1;
const COLLISION: usize = 2;
const TRACKING: usize = 3;
const COHESION: usize = 4;
const SEPARATION: usize = 5;
const CLEARANCE: usize = 6;
const EFFORT: usize = 7;
const ARRIVAL: usize = 8;
const FAILURE: usize = 9;

/// What one decision interval gave, per UAV (slices of length N, written by
/// [`Episode::step`]).
#[derive(Debug)]
pub struct StepOut<'a> {
    /// Reward over the interval.
    pub reward: &'a mut [f64],
    /// The UAV was in the swarm at the start and is not any more (failure or collision).
    pub terminated: &'a mut [bool],
    /// The UAV collided during the interval.
    pub collided: &'a mut [bool],
    /// Each UAV's unweighted terms (N × [`RewardWeights::N`], row-major).
    pub terms: &'a mut [f64],
}

/// How an episode ended, if it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Still running.
    Running,
    /// The SGC reached the goal, or no UAV is left: the remaining agents terminate.
    Terminated,
    /// The duration is used up: the remaining agents are truncated.
    Truncated,
}

/// A simulator and what the reward needs to remember between decisions.
#[derive(Debug, Clone)]
pub struct Episode {
    /// The run.
    pub sim: Simulator,
    last_progress: Vec<f64>,
    last_danger: Vec<f64>,
    last_near: Vec<f64>,
    events_seen: usize,
    /// Who was in the swarm at the start of the decision (kept between decisions, so
    /// that a step allocates nothing).
    before: Vec<bool>,
}

impl Episode {
    /// An episode at the simulator's current state.
    pub fn new(mut sim: Simulator) -> Self {
        // Rewards, observations and terminations read neither the control statistics
        // nor Table 1 (the collisions stay exact).
        sim.as_environment_copy();
        let n = sim.agents().len();
        let last_progress = (0..n).map(|i| progress(&sim, i)).collect();
        Self {
            last_danger: sim.trackers().danger_time.clone(),
            last_near: sim.trackers().near_time.clone(),
            events_seen: sim.events().len(),
            before: Vec::with_capacity(n),
            last_progress,
            sim,
        }
    }

    /// The SGC of the UAVs in the swarm and its velocity, and the reference `p_ref` and
    /// `ẋ_cmd` of eq. (9) formed from them now; `None` when none is left.
    pub fn sgc_and_reference(&self) -> Option<[P2; 4]> {
        let (x, v) = sgc(&self.sim)?;
        let c = reference(&self.sim)?;
        Some([x, v, c.p_ref, c.v])
    }

    /// UAV `i`'s progress along the mission (ft), distance to its nearest other UAV in
    /// the swarm (ft, infinite if none) and signed distance to the nearest present
    /// obstacle (ft, infinite if none), from its true position now.
    pub fn measures(&self, i: usize) -> [f64; 3] {
        [
            progress(&self.sim, i),
            nearest_uav(&self.sim, i),
            clearance(&self.sim, i),
        ]
    }

    /// How the episode stands.
    pub fn ending(&self) -> Ending {
        let none_left = !self.sim.active().iter().any(|&a| a);
        if none_left {
            return Ending::Terminated;
        }
        if !self.sim.is_done() {
            return Ending::Running;
        }
        let m = self.sim.mission();
        let at_goal = m.at_goal();
        if at_goal || self.sim.steps_taken() < self.sim.steps_total() {
            Ending::Terminated
        } else {
            Ending::Truncated
        }
    }

    /// Whether the core will end the run at its next step: the duration is used up,
    /// or the SGC of the active UAVs is within the goal tolerance (as the core tests).
    fn over(&self) -> bool {
        if self.sim.steps_taken() >= self.sim.steps_total() {
            return true;
        }
        sgc(&self.sim).is_some_and(|(x, _)| self.sim.mission().reached_from(x))
    }

    /// Every active UAV tracks `accel[i]` (ft/s², inertial) through its own SMC for
    /// `repeat` steps (fewer if the run ends); then rewards and terminations go to `out`.
    pub fn step(
        &mut self,
        accel: &[P2],
        repeat: u64,
        w: &RewardWeights,
        out: StepOut<'_>,
    ) -> Result<()> {
        let n = self.sim.agents().len();
        let mut before = std::mem::take(&mut self.before);
        before.clear();
        before.extend_from_slice(self.sim.active());
        let t0 = self.sim.time();
        if !self.sim.is_done() {
            for (i, &a) in accel.iter().enumerate().take(n) {
                if before[i] {
                    self.sim
                        .apply(super::Change::Command { agent: i, accel: a }, "action")?;
                }
            }
            self.sim.step(repeat)?;
            if self.over() {
                // The core flags the end at the start of its next step (which senses
                // the last state, records it, and integrates nothing): take it now, so
                // the last decision is not an empty one.
                self.sim.step(1)?;
            }
        }
        out.collided.fill(false);
        for e in &self.sim.events()[self.events_seen..] {
            if let (EventKind::Collision, Some(i)) = (e.kind, e.agent) {
                out.collided[i] |= before[i];
            }
        }
        for (i, &hit) in out.collided.iter().enumerate() {
            if hit && self.sim.active()[i] {
                self.sim.fail(i)?;
            }
        }
        self.events_seen = self.sim.events().len();
        let dt = self.sim.time() - t0;
        self.terms(accel, &before, dt, w, out.collided, out.terms);
        let rows = out.terms.chunks_exact(RewardWeights::N);
        for (i, (row, &was)) in rows.zip(&before).enumerate() {
            out.reward[i] = if was { w.total(row) } else { 0.0 };
            out.terminated[i] = was && !self.sim.active()[i];
        }
        let tr = self.sim.trackers();
        self.last_danger.clone_from(&tr.danger_time);
        self.last_near.clone_from(&tr.near_time);
        self.before = before;
        Ok(())
    }

    /// Each UAV's unweighted terms over an interval of `dt` s (rows of `out`; zeros for
    /// a UAV that was not in the swarm at its start). The terms of the state at the end
    /// (tracking, cohesion, clearance, arrival) go to the UAVs still in the swarm.
    fn terms(
        &mut self,
        accel: &[P2],
        before: &[bool],
        dt: f64,
        w: &RewardWeights,
        collided: &[bool],
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let sim = &self.sim;
        let tr = sim.trackers();
        let track = sgc(sim).map_or(0.0, |(x, v)| {
            let c = reference_at(sim, x, v);
            (x[0] - c.p_ref[0]).hypot(x[1] - c.p_ref[1])
        });
        // The run ended with UAVs left (at the goal, as [`Episode::ending`] tells).
        let arrived = self.ending() == Ending::Terminated && sim.active().iter().any(|&a| a);
        for (i, row) in out.chunks_exact_mut(RewardWeights::N).enumerate() {
            let p = progress(sim, i);
            let dp = p - self.last_progress[i];
            self.last_progress[i] = p;
            if !before[i] {
                continue;
            }
            row[PROGRESS] = dp;
            row[DANGER] = -(tr.danger_time[i] - self.last_danger[i]);
            row[COLLISION] = if collided[i] { -1.0 } else { 0.0 };
            row[SEPARATION] = -(tr.near_time[i] - self.last_near[i]);
            let a = accel.get(i).copied().unwrap_or([0.0; 2]);
            row[EFFORT] = -(a[0].hypot(a[1]) / w.accel_scale).powi(2) * dt;
            if !sim.active()[i] {
                row[FAILURE] = if collided[i] { 0.0 } else { -1.0 };
                continue;
            }
            row[TRACKING] = -track * dt;
            let d = nearest_uav(sim, i);
            if d.is_finite() {
                row[COHESION] = -(d / w.spacing - 1.0).abs() * dt;
            }
            let c = clearance(sim, i);
            if c.is_finite() {
                row[CLEARANCE] = -(1.0 - c / w.clearance).max(0.0) * dt;
            }
            row[ARRIVAL] = if arrived { 1.0 } else { 0.0 };
        }
    }
}
