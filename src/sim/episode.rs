//! One episode of a learning environment over a [`Simulator`]: the agents' commanded
//! accelerations held for a decision interval, then the reward, who terminated, and
//! whether the episode is over. Free of PyO3; `_core.Batch` steps many of these.
//!
//! The reward of UAV `i` over one decision interval is
//! `w_progress·Δprogress_i − w_collision·[i collided] − w_danger·Δdanger_time_i`,
//! with `progress` as in [`super::observe::progress`] (ft) and `danger_time` the
//! tracker's seconds inside danger areas. A UAV that collides (the core's collision
//! event: inside an obstacle, or closer than the collision distance to another UAV)
//! is taken out of the swarm, as a failure is.

use super::events::EventKind;
use super::observe::{progress, sgc};
use super::simulator::Simulator;
use crate::error::Result;
use crate::obstacles::P2;

/// The reward's weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// Per ft of progress along the mission.
    pub progress: f64,
    /// Per collision (once, as the UAV leaves).
    pub collision: f64,
    /// Per second inside a danger area.
    pub danger: f64,
}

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
    events_seen: usize,
}

impl Episode {
    /// An episode at the simulator's current state.
    pub fn new(sim: Simulator) -> Self {
        let n = sim.agents().len();
        let last_progress = (0..n).map(|i| progress(&sim, i)).collect();
        Self {
            last_danger: sim.trackers().danger_time.clone(),
            events_seen: sim.events().len(),
            last_progress,
            sim,
        }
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
        let at_goal = m.goal_distance().is_some_and(|d| d <= m.goal_tolerance);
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
        let m = self.sim.mission();
        match (m.goal, sgc(&self.sim)) {
            (Some(g), Some((x, _))) => (g[0] - x[0]).hypot(g[1] - x[1]) <= m.goal_tolerance,
            _ => false,
        }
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
        let before: Vec<bool> = self.sim.active().to_vec();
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
        let danger = &self.sim.trackers().danger_time;
        for i in 0..n {
            let p = progress(&self.sim, i);
            out.reward[i] = if before[i] {
                let dp = p - self.last_progress[i];
                let dd = danger[i] - self.last_danger[i];
                w.progress * dp - w.danger * dd - if out.collided[i] { w.collision } else { 0.0 }
            } else {
                0.0
            };
            out.terminated[i] = before[i] && !self.sim.active()[i];
            self.last_progress[i] = p;
        }
        self.last_danger.clone_from(danger);
        Ok(())
    }
}
