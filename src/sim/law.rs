//! Stage 3 of a step: the SGC command (eq. 9) and, for point-mass UAVs, the sliding
//! surface (eq. 15) and the control `u = T(ψ)ᵀ(ẍ_cmd − FF − u0·σ(s))` (eq. 22 as
//! corrected in docs/paper.md), saturated to the limits. A double integrator has the
//! same surface and law with `T = I` (the inertial frame), saturated to `‖u‖ ≤ a_max`. A UAV under outside command
//! switches on its own surface `s = ẋ_i − v_ref` instead, with `v̇_ref` the commanded acceleration.

use super::mission::Mission;
use super::model::Model;
use super::sense::Scratch;
use super::swarm::Swarm;
use super::world::World;
use crate::control::{Gain, Smc};
use crate::dynamics::{double_integrator, Limits, Uncertainty};
use crate::error::{Error, Result};
use crate::guidance::Command;
use crate::obstacles::P2;

/// The controller: its settings and what it applies.
#[derive(Debug, Clone)]
pub struct Law {
    /// Settings (changeable in flight).
    pub smc: Smc,
    /// K of eq. (21) for the "paper" gain, fixed at its first step.
    k_bound: Option<f64>,
    /// u1, u2 per UAV as applied.
    pub u: Vec<P2>,
    /// s per UAV.
    pub s: Vec<P2>,
    /// f̄ of eq. (11) with the amplitudes it was formed from (bit for bit): a `hypot`
    /// per run, not per step.
    f_bar: ([u64; 2], f64),
}

impl Law {
    /// A controller for `n` UAVs.
    pub fn new(smc: Smc, n: usize) -> Self {
        Self {
            smc,
            k_bound: None,
            u: vec![[0.0; 2]; n],
            s: vec![[0.0; 2]; n],
            f_bar: ([f64::NAN.to_bits(); 2], f64::NAN),
        }
    }

    /// New settings from now on.
    pub fn set(&mut self, smc: Smc) {
        self.smc = smc;
        self.k_bound = None;
    }

    /// Zeroes UAV `i`'s control (it failed).
    pub fn clear(&mut self, i: usize) {
        self.u[i] = [0.0; 2];
        self.s[i] = [0.0; 2];
    }

    /// Whether this step's law reads the gradient of eq. (6) and (33): false when every
    /// active UAV is under outside command (each switches on its own surface, and the
    /// "paper" gain's K is fixed already), so the sense stage need not form it.
    pub fn uses_gradient(&self, swarm: &Swarm, model: Model) -> bool {
        let fixed = self.k_bound.is_some() || self.smc.feeds_forward();
        model == Model::Kinematic
            || !fixed
            || swarm.slots.is_some()
            || swarm.ids.iter().any(|&i| swarm.commanded[i].is_none())
    }

    /// Forms the command and the controls of the active UAVs at time `t`.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        t: f64,
        model: Model,
        mission: &mut Mission,
        swarm: &mut Swarm,
        world: &World,
        sc: &mut Scratch,
        lim: &Limits,
        unc: &Uncertainty,
        estimates: Option<&[[f64; 4]]>,
    ) -> Result<()> {
        let inv = 1.0 / swarm.ids.len().max(1) as f64;
        let sgc = [
            sc.xs.iter().sum::<f64>() * inv,
            sc.ys.iter().sum::<f64>() * inv,
        ];
        if model == Model::Kinematic {
            kinematic(mission.command(t, sgc, [0.0, 0.0]), swarm, sc);
            return Ok(());
        }
        let vsgc = [
            sc.vx.iter().sum::<f64>() * inv,
            sc.vy.iter().sum::<f64>() * inv,
        ];
        // Nothing reads the SGC's command, the feed-forward or J̄ when every UAV is
        // commanded (and K is fixed): the command is formed only if it is read (a
        // recorded frame, the start of a loiter).
        let uses = self.uses_gradient(swarm, model);
        let cmd = if uses {
            mission.command(t, sgc, vsgc)
        } else {
            mission.defer(t, sgc, vsgc);
            Command::zero()
        };
        let heading = swarm.slots.as_ref().and_then(|_| mission.heading(t));
        let j_bar = if uses {
            self.feed_forward(swarm, world, sc, cmd.v, heading)
        } else {
            0.0
        };
        let (u0, u0_own) = self.gains(unc, j_bar);
        // The double integrator is driven in the inertial frame: T(ψ) = I.
        let holonomic = model == Model::DoubleIntegrator;
        for (a, &i) in swarm.ids.iter().enumerate() {
            let v = [sc.vx[a], sc.vy[a]];
            let (s, a_cmd, ff, k) = match swarm.commanded[i] {
                Some(c) => (
                    [v[0] - c.v_ref[0], v[1] - c.v_ref[1]],
                    c.accel,
                    [0.0; 2],
                    u0_own,
                ),
                None => {
                    // Each UAV's own command from its own estimate of the SGC (eq. 9).
                    let c = match estimates {
                        Some(e) => mission.command_at(t, [e[i][0], e[i][1]], [e[i][2], e[i][3]]),
                        None => cmd,
                    };
                    (
                        [v[0] + sc.gx[a] - c.v[0], v[1] + sc.gy[a] - c.v[1]],
                        c.a,
                        [sc.fx[a], sc.fy[a]],
                        u0,
                    )
                }
            };
            let u = if holonomic {
                let w = self.smc.inertial(s, a_cmd, ff, k);
                double_integrator::saturate_norm(w, lim.u1_max)
            } else {
                lim.saturate(self.smc.control_rotated(sc.trig[a], s, a_cmd, ff, k))
            };
            finite(t, i, u, s)?;
            self.s[i] = s;
            self.u[i] = u;
            swarm.vel[i] = v;
        }
        Ok(())
    }

    /// The switching gains: the swarm's `u0` (ε of eq. 24 plus f̄, and J̄ of eq. 21 for
    /// the "paper" gain) and a commanded UAV's `f̄ + ε`; f̄ is formed once per set of
    /// amplitudes.
    #[inline]
    fn gains(&mut self, unc: &Uncertainty, j_bar: f64) -> (f64, f64) {
        let amp = unc.amplitude.map(f64::to_bits);
        if self.f_bar.0 != amp {
            self.f_bar = (amp, unc.bound());
        }
        let f_bar = self.f_bar.1;
        (self.smc.u0(f_bar, j_bar), f_bar + self.smc.epsilon)
    }

    /// The feed-forward `d/dt ∇J` into `(fx, fy)` for the "equivalent" law (with the
    /// explicit time term while a formation blends), or zero and J̄ of eq. (21) for
    /// the "paper" gain. Returns J̄ (0 unless "paper").
    fn feed_forward(
        &mut self,
        swarm: &Swarm,
        world: &World,
        sc: &mut Scratch,
        vc: P2,
        heading: Option<(P2, f64)>,
    ) -> f64 {
        let n = swarm.ids.len();
        if self.smc.feeds_forward() {
            if !sc.rate_ready {
                swarm.pot.gradient_rate_with(
                    &sc.xs,
                    &sc.ys,
                    &sc.vx,
                    &sc.vy,
                    &mut sc.fx,
                    &mut sc.fy,
                    &mut sc.rate,
                );
            }
            for a in 0..n {
                sc.fx[a] += sc.ox[a];
                sc.fy[a] += sc.oy[a];
            }
            if let (Some(b), false) = (&swarm.blend, sc.sensed) {
                b.add_time_term(swarm.pot.c3, &sc.xs, &sc.ys, &mut sc.fx, &mut sc.fy);
            }
            if let (Some(s), Some((hd, w))) = (&swarm.slots, heading) {
                s.add_rate(&swarm.ids, &sc.vx, &sc.vy, hd, w, [&mut sc.fx, &mut sc.fy]);
            }
            return 0.0;
        }
        sc.fx.iter_mut().for_each(|v| *v = 0.0);
        sc.fy.iter_mut().for_each(|v| *v = 0.0);
        if !matches!(self.smc.gain, Gain::Paper) {
            return 0.0;
        }
        let alpha = (0..n).map(|a| sc.gx[a].hypot(sc.gy[a])).fold(0.0, f64::max);
        let k = *self.k_bound.get_or_insert_with(|| {
            let dv = (0..n)
                .map(|a| (sc.vx[a] - vc[0]).hypot(sc.vy[a] - vc[1]))
                .fold(0.0, f64::max);
            alpha + dv
        });
        // Eq. (19) bounds the Hessian of the whole J: the obstacle part adds to the
        // diagonal blocks, so β ≤ β_swarm + max_i β_obs,i.
        let field = world.field();
        let beta_obs = (0..n)
            .map(|a| field.hessian_bound_at([sc.xs[a], sc.ys[a]]))
            .fold(0.0, f64::max);
        // The slot term's Hessian blocks are k·(1 − 1/N)·I and −(k/N)·I: at most k.
        let beta_slots = swarm.slots.as_ref().map_or(0.0, |s| s.gain);
        let beta = swarm.pot.hessian_bound(&sc.xs, &sc.ys) + beta_obs + beta_slots;
        n as f64 * beta * (k + alpha + vc[0].hypot(vc[1]))
    }
}

/// The kinematic swarm's velocity (eq. 9), `ẋ = −∇J + ẋ_cmd`, at the start of the step:
/// also stage 1 of its RK4.
fn kinematic(cmd: Command, swarm: &mut Swarm, sc: &mut Scratch) {
    for (a, &i) in swarm.ids.iter().enumerate() {
        sc.fx[a] = -sc.gx[a] + cmd.v[0];
        sc.fy[a] = -sc.gy[a] + cmd.v[1];
        swarm.vel[i] = [sc.fx[a], sc.fy[a]];
    }
}

/// UAV `i`'s control `u`, or the error that stops the run at `t` when it is not finite.
#[inline]
fn finite(t: f64, i: usize, u: [f64; 2], s: [f64; 2]) -> Result<()> {
    if u[0].is_finite() && u[1].is_finite() {
        return Ok(());
    }
    Err(Error::Simulation {
        t,
        agent: i,
        what: format!(
            "control is not finite (u = [{}, {}], s = [{}, {}])",
            u[0], u[1], s[0], s[1]
        ),
    })
}
