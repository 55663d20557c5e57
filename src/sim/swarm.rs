//! The swarm: the UAVs (eq. 10), who is still in it, the potential of eq. (6) over the
//! active ones, a formation change in progress, and the UAVs under outside command.

use super::change::Spacing;
use super::formation::Blend;
use super::model::Model;
use super::slots::Slots;
use crate::dynamics::double_integrator::within;
use crate::dynamics::{Limits, PointMass};
use crate::error::Result;
use crate::obstacles::P2;
use crate::potential::SwarmPotential;

/// A UAV under outside command: it tracks `accel` through its own sliding surface
/// `s = ẋ_i − v_ref`, with `v̇_ref = accel` from its velocity when the command began.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Commanded {
    /// Inertial acceleration asked for, ft/s².
    pub accel: P2,
    /// The velocity it should have now, ft/s.
    pub v_ref: P2,
}

/// The UAVs and the potential that holds them together.
#[derive(Debug, Clone)]
pub struct Swarm {
    /// Every UAV's state (failed ones frozen where they stopped).
    pub agents: Vec<PointMass>,
    /// Inertial velocity at the last step, ft/s (0 for a failed UAV).
    pub vel: Vec<P2>,
    /// Whether each UAV is still in the swarm.
    pub active: Vec<bool>,
    /// The active UAVs, in order.
    pub ids: Vec<usize>,
    /// The potential over all N UAVs (the target of a blend, once it ends).
    full: SwarmPotential,
    /// The potential over the active UAVs now.
    pub pot: SwarmPotential,
    /// A formation change in progress.
    pub blend: Option<Blend>,
    /// Outside commands, per UAV.
    pub commanded: Vec<Option<Commanded>>,
    /// Formation slots in the path frame (`swarm.formation_slots`).
    pub slots: Option<Slots>,
    /// `(sin ψ, cos ψ)` of each UAV's heading as it was last remembered, with the bits
    /// of that ψ: [`Swarm::heading_trig`] answers from it while ψ is unchanged.
    trig: Vec<(u64, (f64, f64))>,
}

impl Swarm {
    /// UAV `i`'s speed and heading as the frames record them: 0 (and its last heading)
    /// once failed, `(V, ψ)` for a vehicle with a velocity state, those of `ẋ` for a
    /// kinematic agent.
    pub fn speed_heading(&self, i: usize, model: Model) -> (f64, f64) {
        let a = &self.agents[i];
        if !self.active[i] {
            (0.0, a.psi)
        } else if model.is_second_order() {
            (a.v, a.psi)
        } else {
            let v = self.vel[i];
            (v[0].hypot(v[1]), v[1].atan2(v[0]))
        }
    }

    /// N UAVs at rest in `full`'s potential.
    pub fn new(agents: Vec<PointMass>, full: SwarmPotential) -> Self {
        let n = agents.len();
        let vel = agents.iter().map(|a| a.velocity()).collect();
        let trig = agents
            .iter()
            .map(|a| (a.psi.to_bits(), a.psi.sin_cos()))
            .collect();
        Self {
            trig,
            agents,
            vel,
            active: vec![true; n],
            ids: (0..n).collect(),
            pot: full.clone(),
            full,
            blend: None,
            commanded: vec![None; n],
            slots: None,
        }
    }

    /// `(sin ψ, cos ψ)` of UAV `i`'s heading now: the remembered pair while ψ has the
    /// bits it was remembered with, else computed (the same bits either way).
    #[inline]
    pub fn heading_trig(&self, i: usize) -> (f64, f64) {
        let psi = self.agents[i].psi;
        match self.trig.get(i) {
            Some(&(b, sc)) if b == psi.to_bits() => sc,
            _ => psi.sin_cos(),
        }
    }

    /// Remembers UAV `i`'s `(sin ψ, cos ψ)` (the integrate stage, after a step: the
    /// next sense stage and the environments' observations then read it).
    #[inline]
    pub fn remember_trig(&mut self, i: usize) {
        let psi = self.agents[i].psi;
        if let Some(slot) = self.trig.get_mut(i) {
            if slot.0 != psi.to_bits() {
                *slot = (psi.to_bits(), psi.sin_cos());
            }
        }
    }

    /// UAV `i`'s inertial velocity `V·(cos ψ, sin ψ)` (bit for bit
    /// [`PointMass::velocity`]), from [`Swarm::heading_trig`].
    #[inline]
    pub fn velocity_of(&self, i: usize) -> P2 {
        self.agents[i].velocity_rotated(self.heading_trig(i))
    }

    /// The SGC (eq. 8) of the active UAVs and its velocity, summed in index order and
    /// scaled by 1/n exactly as the control law forms them; `None` when none is left.
    pub fn sgc(&self) -> Option<(P2, P2)> {
        let on = || (0..self.len()).filter(|&i| self.active[i]);
        let count = on().count();
        if count == 0 {
            return None;
        }
        let inv = 1.0 / count as f64;
        // Summed from −0.0 in index order, as `Iterator::sum` does (the same bits).
        let (mut x, mut v) = ([-0.0; 2], [-0.0; 2]);
        for i in on() {
            let (a, vi) = (&self.agents[i], self.velocity_of(i));
            (x[0], x[1]) = (x[0] + a.x, x[1] + a.y);
            (v[0], v[1]) = (v[0] + vi[0], v[1] + vi[1]);
        }
        Some(([x[0] * inv, x[1] * inv], [v[0] * inv, v[1] * inv]))
    }

    /// Number of UAVs, failed ones included.
    pub fn len(&self) -> usize {
        self.agents.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.agents.is_empty()
    }

    /// The potential over all N UAVs (as it will be once a blend ends).
    pub fn full_potential(&self) -> &SwarmPotential {
        &self.full
    }

    /// UAV `i` drops out; false if it had already.
    pub fn fail(&mut self, i: usize) -> bool {
        if !self.active[i] {
            return false;
        }
        self.active[i] = false;
        self.ids.retain(|&j| j != i);
        self.vel[i] = [0.0, 0.0];
        self.commanded[i] = None;
        if self.blend.is_none() {
            self.pot = self.full.subset(&self.ids);
        }
        true
    }

    /// Starts a formation change at `t` (an ongoing one is taken over from where it is).
    pub fn start_blend(&mut self, spacing: &Spacing, t: f64, duration: f64) -> Result<()> {
        let n = self.len();
        if let Some(b) = self.blend.as_mut() {
            // The current potential over all UAVs, as the blend has it now.
            let all: Vec<usize> = (0..n).collect();
            let mut now = self.full.clone();
            b.apply(t, &all, &mut now);
            self.full = now;
        }
        let b = Blend::new(&self.full, spacing, n, t, duration)?;
        self.full = b.target(self.full.c1, self.full.c3);
        self.blend = Some(b);
        self.blend_to(t);
        Ok(())
    }

    /// Sets the active potential for time `t`; ends the blend when it is over.
    pub fn blend_to(&mut self, t: f64) {
        let Some(b) = self.blend.as_mut() else {
            return;
        };
        if b.finished(t) {
            self.blend = None;
            self.pot = self.full.subset(&self.ids);
        } else {
            b.apply(t, &self.ids, &mut self.pot);
        }
    }

    /// UAV `i` comes under outside command (or has its command updated).
    /// Returns whether it was newly engaged.
    pub fn command(&mut self, i: usize, accel: P2) -> bool {
        match self.commanded[i].as_mut() {
            Some(c) => {
                c.accel = accel;
                false
            }
            None => {
                self.commanded[i] = Some(Commanded {
                    accel,
                    v_ref: self.agents[i].velocity(),
                });
                true
            }
        }
    }

    /// The commanded UAVs' reference velocities move on by `accel·dt`, kept within the
    /// speed range (a reference the vehicle cannot fly would wind up).
    pub fn advance_commands(&mut self, dt: f64, lim: &Limits) {
        for c in self.commanded.iter_mut().flatten() {
            let v = [c.v_ref[0] + c.accel[0] * dt, c.v_ref[1] + c.accel[1] * dt];
            // Inside the speed range for certain (no `hypot` needed): k = 1.
            let inner = lim.v_min * (1.0 + 1e-12);
            let m2 = v[0] * v[0] + v[1] * v[1];
            if inner * inner < m2 * (1.0 - 1e-12) && within(v, lim.v_max) {
                c.v_ref = v;
                continue;
            }
            let s = v[0].hypot(v[1]);
            let k = if s > lim.v_max {
                lim.v_max / s
            } else if s < lim.v_min && s > 0.0 {
                lim.v_min / s
            } else {
                1.0
            };
            c.v_ref = [v[0] * k, v[1] * k];
        }
    }

    /// UAV `i` goes back under the swarm law; false if it was not commanded.
    pub fn release(&mut self, i: usize) -> bool {
        self.commanded[i].take().is_some()
    }
}
