//! The stepper. One step at time `t`:
//! 1. apply scheduled failures and pop-up appearances/detections due by `t`;
//! 2. evaluate the total gradient ∇(J_swarm + J_obs) for the active UAVs, and track
//!    the minimum distances of Table 1 and collisions;
//! 3. form the SGC command (eq. 9) and, for point-mass UAVs, the sliding surface
//!    (eq. 15) and the control (NOTES.md's corrected eq. 22), saturated to the limits;
//! 4. record the frame if due; stop at the goal or at the end of the duration;
//! 5. integrate over `dt` with the control held (zero-order hold): RK4 or Euler.

use super::config::{Model, SimConfig};
use super::events::{Event, EventKind};
use super::kinematic::KinematicWork;
use super::popup::oval;
use super::recorder::Recorder;
use crate::control::Gain;
use crate::dynamics::PointMass;
use crate::error::{Error, Result};
use crate::guidance::Command;
use crate::obstacles::{Shape, P2};
use crate::potential::{threads, ObstacleField, SwarmPotential, Workspace};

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

/// A running simulation.
#[derive(Debug, Clone)]
pub struct Simulator {
    cfg: SimConfig,
    k: u64,
    n_steps: u64,
    done: bool,
    agents: Vec<PointMass>,
    vel: Vec<P2>,
    active: Vec<bool>,
    ids: Vec<usize>,
    pot: SwarmPotential,
    field: ObstacleField,
    popup: Vec<bool>,
    appeared: Vec<bool>,
    detected: Vec<bool>,
    failed: Vec<bool>,
    // Table 1 trackers.
    min_uav2: Vec<f64>,
    min_known: Vec<f64>,
    min_popup: Vec<f64>,
    travel: Vec<f64>,
    next_check: Vec<f64>,
    in_obstacle: Vec<bool>,
    uav_close: Vec<bool>,
    events: Vec<Event>,
    rec: Recorder,
    k_bound: Option<f64>,
    u: Vec<[f64; 2]>,
    s: Vec<[f64; 2]>,
    cmd: Command,
    sgc: P2,
    // Scratch, indexed by position in `ids`.
    xs: Vec<f64>,
    ys: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    gx: Vec<f64>,
    gy: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    ox: Vec<f64>,
    oy: Vec<f64>,
    step_d2: Vec<f64>,
    kin: KinematicWork,
    ws: Workspace,
    phase_cs: Vec<[(f64, f64); 2]>,
    threads: usize,
    rate_scratch: Vec<f64>,
}

fn hyp(a: P2, b: P2) -> f64 {
    // Plain sqrt: libm's hypot guards against overflow we cannot have, at 5× the cost.
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

impl Simulator {
    /// Validates the configuration and sets up the run at t = 0.
    pub fn new(cfg: SimConfig) -> Result<Self> {
        cfg.validate()?;
        let n = cfg.positions.len();
        let m = cfg.obstacles.len();
        let steps_f = (cfg.duration / cfg.dt).round();
        if steps_f > 1e12 {
            return Err(Error::invalid(
                "sim.duration",
                format!("{steps_f} steps is too many"),
            ));
        }
        let n_steps = steps_f as u64;
        let frames = (n_steps / cfg.record_every as u64 + 2) as usize;
        let rec = Recorder::with_capacity(n, frames)?;
        let agents: Vec<PointMass> = (0..n)
            .map(|i| PointMass {
                x: cfg.positions[i][0],
                y: cfg.positions[i][1],
                v: cfg.speeds[i],
                psi: cfg.headings[i],
            })
            .collect();
        let vel = agents.iter().map(|a| a.velocity()).collect();
        let popup: Vec<bool> = cfg
            .obstacles
            .iter()
            .map(|o| o.appear_at.is_some())
            .collect();
        let field = ObstacleField::new(
            cfg.obstacles.iter().map(|o| o.shape.clone()).collect(),
            cfg.obstacles.iter().map(|o| o.khatib).collect(),
        );
        let mut sim = Self {
            k: 0,
            n_steps,
            done: false,
            agents,
            vel,
            active: vec![true; n],
            ids: (0..n).collect(),
            pot: cfg.potential.clone(),
            field,
            appeared: popup.iter().map(|p| !p).collect(),
            detected: popup.iter().map(|p| !p).collect(),
            popup,
            failed: vec![false; cfg.failures.len()],
            min_uav2: vec![f64::INFINITY; n],
            min_known: vec![f64::INFINITY; n],
            min_popup: vec![f64::INFINITY; n],
            travel: vec![0.0; n],
            next_check: vec![0.0; n * m],
            in_obstacle: vec![false; n * m],
            uav_close: vec![false; n],
            events: Vec::new(),
            rec,
            k_bound: None,
            u: vec![[0.0; 2]; n],
            s: vec![[0.0; 2]; n],
            cmd: Command {
                p_ref: [0.0; 2],
                v: [0.0; 2],
                a: [0.0; 2],
            },
            sgc: [0.0; 2],
            xs: vec![0.0; n],
            ys: vec![0.0; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            gx: vec![0.0; n],
            gy: vec![0.0; n],
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            ox: vec![0.0; n],
            oy: vec![0.0; n],
            step_d2: vec![0.0; n],
            kin: KinematicWork::new(n),
            ws: Workspace::default(),
            threads: threads(),
            rate_scratch: Vec::new(),
            phase_cs: cfg
                .phases
                .iter()
                .map(|p| [(p[0].cos(), p[0].sin()), (p[1].cos(), p[1].sin())])
                .collect(),
            cfg,
        };
        for k in 0..m {
            if sim.popup[k] {
                sim.field.set_active(k, false);
            }
        }
        Ok(sim)
    }

    /// Threads for the pair kernel (large swarms only). Results do not depend on it.
    pub fn set_threads(&mut self, n: usize) {
        self.threads = if n == 0 { threads() } else { n };
        self.kin.threads = self.threads;
    }

    /// The thread count in use.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.cfg.dt
    }

    /// Steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.k
    }

    /// Total steps the duration allows.
    pub fn steps_total(&self) -> u64 {
        self.n_steps
    }

    /// Whether the run is over (goal reached or duration used up).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Current UAV states (failed UAVs are frozen where they stopped).
    pub fn agents(&self) -> &[PointMass] {
        &self.agents
    }

    /// Whether each UAV is still in the swarm.
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// Events so far.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The recorded frames.
    pub fn recorder(&self) -> &Recorder {
        &self.rec
    }

    /// The obstacles as they act in the potential now (pop-ups reshaped once detected).
    pub fn field(&self) -> &ObstacleField {
        &self.field
    }

    /// Table 1 so far.
    pub fn min_distances(&self) -> MinDistances {
        let n = self.agents.len();
        let any_known = self.popup.iter().any(|p| !p);
        let any_popup = self.popup.iter().any(|p| *p);
        let fin = |v: f64, exists: bool| if exists && v.is_finite() { v } else { f64::NAN };
        MinDistances {
            inter_uav: (0..n)
                .map(|i| fin(self.min_uav2[i].sqrt(), n > 1))
                .collect(),
            known_obstacle: (0..n).map(|i| fin(self.min_known[i], any_known)).collect(),
            popup: (0..n).map(|i| fin(self.min_popup[i], any_popup)).collect(),
        }
    }

    /// Takes a UAV out of the swarm now (as a `[[failure]]` would).
    pub fn fail(&mut self, agent: usize) -> Result<()> {
        if agent >= self.agents.len() {
            return Err(Error::invalid(
                "agent",
                format!("must be < {}, got {agent}", self.agents.len()),
            ));
        }
        if self.active[agent] {
            self.active[agent] = false;
            self.ids.retain(|&i| i != agent);
            self.pot = self.cfg.potential.subset(&self.ids);
            self.vel[agent] = [0.0, 0.0];
            self.u[agent] = [0.0, 0.0];
            self.s[agent] = [0.0, 0.0];
            self.events.push(Event {
                t: self.time(),
                kind: EventKind::Failure,
                agent: Some(agent),
                data: vec![],
            });
        }
        Ok(())
    }

    /// Advances up to `n` steps; stops early when the run is over. Returns the steps taken.
    pub fn step(&mut self, n: u64) -> Result<u64> {
        let mut taken = 0;
        while taken < n && !self.done {
            self.step_once()?;
            if !self.done {
                taken += 1;
            }
        }
        Ok(taken)
    }

    /// Runs to the end.
    pub fn run(&mut self) -> Result<()> {
        while !self.done {
            self.step_once()?;
        }
        Ok(())
    }

    fn schedule(&mut self) -> Result<()> {
        let t = self.time();
        for f in 0..self.cfg.failures.len() {
            if !self.failed[f] && self.cfg.failures[f].at <= t + 1e-9 * self.cfg.dt {
                self.failed[f] = true;
                let a = self.cfg.failures[f].agent;
                self.fail(a)?;
            }
        }
        for k in 0..self.cfg.obstacles.len() {
            if !self.popup[k] || self.detected[k] {
                continue;
            }
            let spec = &self.cfg.obstacles[k];
            let at = spec.appear_at.unwrap_or(0.0);
            if !self.appeared[k] && at <= t + 1e-9 * self.cfg.dt {
                self.appeared[k] = true;
            }
            if !self.appeared[k] {
                continue;
            }
            if let Some(r) = spec.detect_range {
                // Until detection this runs every step: no allocation here.
                let near = self
                    .ids
                    .iter()
                    .map(|&i| spec.shape.distance([self.agents[i].x, self.agents[i].y]))
                    .fold(f64::INFINITY, f64::min);
                if near > r {
                    continue;
                }
            }
            self.detected[k] = true;
            let pts: Vec<P2> = self
                .ids
                .iter()
                .map(|&i| [self.agents[i].x, self.agents[i].y])
                .collect();
            let shape = if spec.reshape {
                let c = spec.shape.center();
                let tan = self.cfg.guidance.tangent_near(c, self.sgc_now());
                Shape::Ellipse(oval(&spec.shape, tan, &pts, spec.khatib.rho0)?)
            } else {
                spec.shape.clone()
            };
            let data = match &shape {
                Shape::Ellipse(e) => vec![
                    k as f64,
                    e.center[0],
                    e.center[1],
                    e.semi_axes[0],
                    e.semi_axes[1],
                    e.angle,
                    1.0,
                ],
                s => {
                    let c = s.center();
                    let r = s.r_max();
                    vec![k as f64, c[0], c[1], r, r, 0.0, 0.0]
                }
            };
            self.field.replace(k, shape);
            self.field.set_active(k, true);
            self.events.push(Event {
                t,
                kind: EventKind::Popup,
                agent: None,
                data,
            });
        }
        Ok(())
    }

    fn sgc_now(&self) -> P2 {
        let n = self.ids.len().max(1) as f64;
        let sx: f64 = self.ids.iter().map(|&i| self.agents[i].x).sum();
        let sy: f64 = self.ids.iter().map(|&i| self.agents[i].y).sum();
        [sx / n, sy / n]
    }

    fn gather(&mut self) {
        let m = self.ids.len();
        for v in [
            &mut self.xs,
            &mut self.ys,
            &mut self.vx,
            &mut self.vy,
            &mut self.gx,
            &mut self.gy,
            &mut self.fx,
            &mut self.fy,
            &mut self.ox,
            &mut self.oy,
            &mut self.step_d2,
        ] {
            v.resize(m, 0.0);
        }
        for (a, &i) in self.ids.iter().enumerate() {
            self.xs[a] = self.agents[i].x;
            self.ys[a] = self.agents[i].y;
            if self.cfg.model == Model::PointMass {
                let v = self.agents[i].velocity();
                self.vx[a] = v[0];
                self.vy[a] = v[1];
            }
        }
    }

    /// The gradient at the current state, plus the Table 1 bookkeeping.
    fn observe(&mut self) {
        let t = self.time();
        self.step_d2.iter_mut().for_each(|d| *d = f64::INFINITY);
        self.pot.gradient_with(
            &self.xs,
            &self.ys,
            &mut self.gx,
            &mut self.gy,
            Some(&mut self.step_d2),
            &mut self.ws,
            self.threads,
        );
        // Obstacles: ∇J_obs, and for the feed-forward law its exact rate (into ox, oy).
        let with_rate = self.cfg.model == Model::PointMass && self.cfg.controller.feeds_forward();
        if !self.field.is_empty() {
            for a in 0..self.xs.len() {
                let p = [self.xs[a], self.ys[a]];
                let mut g = [self.gx[a], self.gy[a]];
                if with_rate {
                    let mut gd = [0.0, 0.0];
                    let v = [self.vx[a], self.vy[a]];
                    self.field
                        .accumulate_with_rate(p, v, &mut g, &mut gd, |_, _| {});
                    (self.ox[a], self.oy[a]) = (gd[0], gd[1]);
                } else {
                    self.field.accumulate(p, &mut g, |_, _| {});
                }
                (self.gx[a], self.gy[a]) = (g[0], g[1]);
            }
        } else if with_rate {
            self.ox.iter_mut().for_each(|v| *v = 0.0);
            self.oy.iter_mut().for_each(|v| *v = 0.0);
        }
        let cd2 = self.cfg.collision_distance * self.cfg.collision_distance;
        for (a, &i) in self.ids.iter().enumerate() {
            let d2 = self.step_d2[a];
            self.min_uav2[i] = self.min_uav2[i].min(d2);
            let close = d2 < cd2;
            if close && !self.uav_close[i] {
                self.events.push(Event {
                    t,
                    kind: EventKind::Collision,
                    agent: Some(i),
                    data: vec![-1.0, d2.sqrt()],
                });
            }
            self.uav_close[i] = close;
        }
        // Obstacles: exact distances, re-queried only when the UAV has travelled far
        // enough that a new minimum (or a collision) is possible. ρ is 1-Lipschitz.
        let m = self.cfg.obstacles.len();
        for slot in 0..self.ids.len() {
            let i = self.ids[slot];
            let p = [self.agents[i].x, self.agents[i].y];
            for k in 0..m {
                if !self.appeared[k] || self.travel[i] < self.next_check[i * m + k] {
                    continue;
                }
                let d = self.cfg.obstacles[k].shape.distance(p);
                self.table1(t, i, k, d);
            }
        }
    }

    /// Table 1 bookkeeping for UAV `i` at distance `d` from obstacle `k`.
    fn table1(&mut self, t: f64, i: usize, k: usize, d: f64) {
        let m = self.cfg.obstacles.len();
        {
            let rec = if self.popup[k] {
                &mut self.min_popup[i]
            } else {
                &mut self.min_known[i]
            };
            if d < *rec {
                *rec = d;
            }
            let inside = d == 0.0;
            if inside && !self.in_obstacle[i * m + k] {
                self.events.push(Event {
                    t,
                    kind: EventKind::Collision,
                    agent: Some(i),
                    data: vec![k as f64],
                });
            }
            self.in_obstacle[i * m + k] = inside;
            self.next_check[i * m + k] = self.travel[i] + (d - *rec).max(0.0);
        }
    }

    fn control(&mut self) -> Result<()> {
        let t = self.time();
        let n = self.ids.len();
        let inv = 1.0 / n.max(1) as f64;
        self.sgc = [
            self.xs.iter().sum::<f64>() * inv,
            self.ys.iter().sum::<f64>() * inv,
        ];
        if self.cfg.model == Model::Kinematic {
            self.cmd = self.cfg.guidance.command(t, self.sgc, [0.0, 0.0]);
            for (a, &i) in self.ids.iter().enumerate() {
                // ẋ at the start of the step: also stage 1 of the kinematic RK4.
                self.fx[a] = -self.gx[a] + self.cmd.v[0];
                self.fy[a] = -self.gy[a] + self.cmd.v[1];
                self.vel[i] = [self.fx[a], self.fy[a]];
            }
            return Ok(());
        }
        let vsgc = [
            self.vx.iter().sum::<f64>() * inv,
            self.vy.iter().sum::<f64>() * inv,
        ];
        self.cmd = self.cfg.guidance.command(t, self.sgc, vsgc);
        let c = self.cfg.controller;
        let f_bar = self.cfg.uncertainty.bound();
        let mut j_bar = 0.0;
        let vc = self.cmd.v;
        if c.feeds_forward() {
            self.pot.gradient_rate_with(
                &self.xs,
                &self.ys,
                &self.vx,
                &self.vy,
                &mut self.fx,
                &mut self.fy,
                &mut self.rate_scratch,
            );
            for a in 0..n {
                self.fx[a] += self.ox[a];
                self.fy[a] += self.oy[a];
            }
        } else {
            self.fx.iter_mut().for_each(|v| *v = 0.0);
            self.fy.iter_mut().for_each(|v| *v = 0.0);
            if matches!(c.gain, Gain::Paper) {
                let alpha = (0..n)
                    .map(|a| self.gx[a].hypot(self.gy[a]))
                    .fold(0.0, f64::max);
                let k = *self.k_bound.get_or_insert_with(|| {
                    let dv = (0..n)
                        .map(|a| (self.vx[a] - vc[0]).hypot(self.vy[a] - vc[1]))
                        .fold(0.0, f64::max);
                    alpha + dv
                });
                let beta = self.pot.hessian_bound(&self.xs, &self.ys);
                j_bar = n as f64 * beta * (k + alpha + vc[0].hypot(vc[1]));
            }
        }
        let u0 = c.u0(f_bar, j_bar);
        for (a, &i) in self.ids.iter().enumerate() {
            let s = [
                self.vx[a] + self.gx[a] - vc[0],
                self.vy[a] + self.gy[a] - vc[1],
            ];
            let u = c.control(
                self.agents[i].psi,
                s,
                self.cmd.a,
                [self.fx[a], self.fy[a]],
                u0,
            );
            let u = self.cfg.limits.saturate(u);
            if !(u[0].is_finite() && u[1].is_finite()) {
                return Err(Error::Simulation {
                    t,
                    agent: i,
                    what: format!(
                        "control is not finite (u = [{}, {}], s = [{}, {}])",
                        u[0], u[1], s[0], s[1]
                    ),
                });
            }
            self.s[i] = s;
            self.u[i] = u;
            self.vel[i] = [self.vx[a], self.vy[a]];
        }
        Ok(())
    }

    fn record(&mut self) {
        let t = self.time();
        let r = &mut self.rec;
        r.t.push(t);
        for (i, a) in self.agents.iter().enumerate() {
            r.positions.extend_from_slice(&[a.x, a.y]);
            r.velocities.extend_from_slice(&self.vel[i]);
            let (sp, hd) = if !self.active[i] {
                // A failed UAV has stopped: speed 0, consistent with its zero velocity.
                (0.0, a.psi)
            } else if self.cfg.model == Model::PointMass {
                (a.v, a.psi)
            } else {
                let v = self.vel[i];
                (v[0].hypot(v[1]), v[1].atan2(v[0]))
            };
            r.speeds.push(sp);
            r.headings.push(hd);
            r.controls.extend_from_slice(&self.u[i]);
            r.sliding.extend_from_slice(&self.s[i]);
            r.active.push(self.active[i]);
        }
        r.sgc.extend_from_slice(&self.sgc);
        r.reference.extend_from_slice(&self.cmd.p_ref);
    }

    fn step_once(&mut self) -> Result<()> {
        if self.done {
            return Ok(());
        }
        let t = self.time();
        self.schedule()?;
        self.gather();
        self.observe();
        self.control()?;
        let due = self.k % self.cfg.record_every as u64 == 0;
        let at_goal = self
            .cfg
            .goal
            .map(|g| hyp(g, self.sgc) <= self.cfg.goal_tolerance)
            .unwrap_or(false);
        let at_end = self.k >= self.n_steps;
        if due || at_goal || at_end {
            self.record();
        }
        if at_goal {
            let d = hyp(self.cfg.goal.unwrap_or([0.0; 2]), self.sgc);
            self.events.push(Event {
                t,
                kind: EventKind::Goal,
                agent: None,
                data: vec![d],
            });
        }
        if at_goal || at_end || self.ids.is_empty() {
            self.done = true;
            return Ok(());
        }
        let dt = self.cfg.dt;
        match self.cfg.model {
            Model::PointMass => {
                let unc = &self.cfg.uncertainty;
                let trig = unc.trig(t, dt);
                for &i in &self.ids {
                    let before = [self.agents[i].x, self.agents[i].y];
                    let f = unc.stages(&trig, self.phase_cs[i]);
                    self.agents[i].step(self.u[i], &f, dt, &self.cfg.limits, self.cfg.integrator);
                    self.travel[i] += hyp(before, [self.agents[i].x, self.agents[i].y]);
                }
            }
            Model::Kinematic => {
                self.kin.step(
                    &self.pot,
                    &self.field,
                    &self.cfg.guidance,
                    self.cfg.integrator,
                    t,
                    dt,
                    &mut self.xs,
                    &mut self.ys,
                    Some((&self.fx, &self.fy)),
                );
                for (a, &i) in self.ids.iter().enumerate() {
                    let before = [self.agents[i].x, self.agents[i].y];
                    self.agents[i].x = self.xs[a];
                    self.agents[i].y = self.ys[a];
                    self.travel[i] += hyp(before, [self.xs[a], self.ys[a]]);
                }
            }
        }
        for &i in &self.ids {
            let a = &self.agents[i];
            for (name, v) in [("x", a.x), ("y", a.y), ("speed", a.v), ("heading", a.psi)] {
                if !v.is_finite() {
                    return Err(Error::Simulation {
                        t: t + dt,
                        agent: i,
                        what: format!("{name} is not finite"),
                    });
                }
            }
        }
        self.k += 1;
        Ok(())
    }
}
