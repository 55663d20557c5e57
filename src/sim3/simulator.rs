//! The 3-D closed loop: one step is sense → potential → guide → control → track →
//! record → fly, over state each stage owns.

use super::config::{Config3, Model3};
use super::fleet::{disturbance, Fleet};
use super::law::{Inputs, Law3};
use super::popup;
use super::recorder::Recorder3;
use super::trackers::{Event3, Trackers3};
use crate::control::Switching;
use crate::error::Result;
use crate::obstacles3d::{Shape3, P3};
use crate::potential::SwarmPotential;
use crate::space::{self, add, norm, scale, sub, Field3};

/// A 3-D run, stepped at a fixed `dt`.
#[derive(Debug, Clone)]
pub struct Simulator3 {
    pub(super) cfg: Config3,
    pub(super) fleet: Fleet,
    pub(super) field: Field3,
    pub(super) law: Law3,
    /// The UAVs still in the swarm, and the potential among them.
    pub(super) ids: Vec<usize>,
    pub(super) active: Vec<bool>,
    pub(super) pot: SwarmPotential,
    pub(super) k: usize,
    pub(super) done: bool,
    /// The SGC has reached the goal (a hovering swarm flies on).
    pub(super) arrived: bool,
    /// When the guidance in force was given (a relocation restarts the path), s.
    pub(super) t_path: f64,
    /// Per UAV, an outside command: `(acceleration, reference velocity)`.
    pub(super) commanded: Vec<Option<(P3, P3)>>,
    /// A formation change in progress (the planar [`crate::sim::Blend`], over all N).
    pub(super) blend: Option<crate::sim::Blend>,
    /// The sense stage's buffers, kept between steps (no allocation per step).
    scratch: Sensed,
    /// Pending failures `(step, agent)`, soonest last.
    pub(super) failures: Vec<(usize, usize)>,
    pub(super) appeared: Vec<bool>,
    pub(super) rec: Recorder3,
    pub(super) trackers: Trackers3,
}

/// The swarm as sensed this step (indexed like `ids`).
#[derive(Debug, Clone, Default)]
struct Sensed {
    /// Each UAV's squared distance to its nearest other (the gradient lowers it).
    d2: Vec<f64>,
    x: Vec<P3>,
    v: Vec<P3>,
    g: Vec<P3>,
    ff: Vec<P3>,
    attitude: Vec<(f64, f64)>,
}

fn mean(p: &[P3]) -> P3 {
    let inv = 1.0 / p.len().max(1) as f64;
    std::array::from_fn(|k| p.iter().map(|x| x[k]).sum::<f64>() * inv)
}

fn step_of(t: f64, dt: f64) -> usize {
    // The first step whose start time reaches t (to within round-off).
    ((t / dt) - 1e-9).ceil().max(0.0) as usize
}

impl Simulator3 {
    /// Checks the configuration and places the swarm.
    pub fn new(cfg: Config3) -> Result<Self> {
        cfg.validate()?;
        let n = cfg.count();
        let mut field = Field3::default();
        for o in &cfg.obstacles {
            let k = field.push(o.shape.clone(), o.khatib);
            field.set_velocity(k, o.velocity, 0.0);
            field.set_active(k, o.appear_at.is_none_or(|t| t <= 0.0));
        }
        let mut failures: Vec<(usize, usize)> = cfg
            .failures
            .iter()
            .map(|&(a, t)| (step_of(t, cfg.dt), a))
            .collect();
        failures.sort_by(|a, b| b.cmp(a));
        let appeared = cfg
            .obstacles
            .iter()
            .map(|o| o.appear_at.is_none())
            .collect();
        Ok(Self {
            fleet: Fleet::new(&cfg),
            law: Law3::new(cfg.controller, n),
            ids: (0..n).collect(),
            active: vec![true; n],
            pot: cfg.potential.clone(),
            k: 0,
            done: false,
            arrived: false,
            t_path: 0.0,
            commanded: vec![None; n],
            blend: None,
            scratch: Sensed::default(),
            failures,
            appeared,
            rec: Recorder3 {
                n,
                ..Default::default()
            },
            trackers: Trackers3::new(n, cfg.obstacles.len()),
            field,
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config3 {
        &self.cfg
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.cfg.dt
    }

    /// Steps taken.
    pub fn steps_taken(&self) -> usize {
        self.k
    }

    /// Whether the run is over (goal, duration, or no UAV left).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The recorded frames.
    pub fn recorder(&self) -> &Recorder3 {
        &self.rec
    }

    /// The trackers.
    pub fn trackers(&self) -> &Trackers3 {
        &self.trackers
    }

    /// Positions now, ft.
    pub fn positions(&self) -> &[P3] {
        &self.fleet.p
    }

    /// Velocities now, ft/s.
    pub fn velocities(&self) -> &[P3] {
        &self.fleet.v
    }

    /// Whether each UAV is in the swarm.
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// `(V, ψ, γ)` of UAV `i` now.
    pub fn speed_heading_gamma(&self, i: usize) -> (f64, f64, f64) {
        self.fleet.speed_heading_gamma(i)
    }

    /// The SGC now (NaN once no UAV is left).
    pub fn sgc(&self) -> P3 {
        if self.ids.is_empty() {
            return [f64::NAN; 3];
        }
        mean(
            &self
                .ids
                .iter()
                .map(|&i| self.fleet.p[i])
                .collect::<Vec<_>>(),
        )
    }

    /// The SGC command now: the reference point `p_ref`, `ẋ_cmd` and `ẍ_cmd` (eq. 9) for
    /// the swarm as it is (the learning environments' tracking term reads it).
    pub fn reference(&self) -> super::guidance::Command3 {
        let v: Vec<P3> = self.ids.iter().map(|&i| self.fleet.v[i]).collect();
        self.cfg
            .guidance
            .command(self.time() - self.t_path, self.sgc(), mean(&v))
    }

    /// The obstacle field (as it is now).
    pub fn field(&self) -> &Field3 {
        &self.field
    }

    /// Advances up to `n` steps (fewer if the run ends or Ctrl-C is pressed); returns
    /// the steps taken.
    pub fn step(&mut self, n: usize) -> Result<usize> {
        let mut taken = 0;
        while taken < n && !self.done {
            if crate::interrupt::poll() {
                break;
            }
            self.step_once()?;
            taken += 1;
        }
        Ok(taken)
    }

    fn step_once(&mut self) -> Result<()> {
        let t = self.time();
        self.apply_due(t)?;
        self.blend_to(t);
        // The duration used up: this step senses and records the last state, with the
        // changes due at it applied, and integrates nothing (as in 2-D, so that a
        // failure or a pop-up at exactly `duration` shows in the last frame).
        if self.ids.is_empty() || self.k >= self.cfg.steps {
            return self.finish(t);
        }
        let mut sn = std::mem::take(&mut self.scratch);
        self.sense(&mut sn);
        let out = self.fly_sensed(t, &mut sn);
        self.scratch = sn;
        out
    }

    /// The rest of a step, from the swarm as sensed.
    fn fly_sensed(&mut self, t: f64, sn: &mut Sensed) -> Result<()> {
        let sgc = mean(&sn.x);
        if self.arrive(t, sgc) && !self.cfg.hover {
            return self.finish(t);
        }
        if self.cfg.model == Model3::Kinematic {
            return self.kinematic_step(t, sn);
        }
        let cmd = self.cfg.guidance.command(t - self.t_path, sgc, mean(&sn.v));
        self.potential(sn);
        let j_bar = self.j_bar(sn, cmd.v);
        let inputs = Inputs {
            ids: &self.ids,
            v: &sn.v,
            g: &sn.g,
            ff: &sn.ff,
            attitude: &sn.attitude,
            j_bar,
            f_bar: self.cfg.uncertainty.bound(),
            commanded: &self.commanded,
        };
        self.law
            .control(t, self.cfg.model, &cmd, &inputs, &self.cfg.limits)?;
        self.track(t);
        if self.k % self.cfg.record_every == 0 {
            self.record(t);
        }
        self.fly(t);
        self.advance();
        Ok(())
    }

    fn advance(&mut self) {
        self.k += 1;
        self.field.move_to(self.time());
    }

    /// The potential of the UAVs in the swarm at `t` while a formation blends (and the
    /// target's, once the blend is over).
    pub(super) fn blend_to(&mut self, t: f64) {
        let Some(b) = self.blend.as_mut() else {
            return;
        };
        if b.finished(t) {
            self.blend = None;
            self.pot = self.cfg.potential.subset(&self.ids);
        } else {
            b.apply(t, &self.ids, &mut self.pot);
        }
    }

    /// UAV `a` leaves the swarm now (a failure): false if it had already.
    pub(super) fn drop_out(&mut self, a: usize, t: f64) -> bool {
        if !self.active[a] {
            return false;
        }
        self.active[a] = false;
        self.ids.retain(|&i| i != a);
        self.pot = self.cfg.potential.subset(&self.ids);
        self.blend_to(t);
        self.law.u[a] = [0.0; 3];
        self.law.s[a] = [0.0; 3];
        self.commanded[a] = None;
        self.trackers.events.push(Event3 {
            t,
            kind: "failure",
            agent: a,
            other: usize::MAX,
            value: f64::NAN,
            until: f64::NAN,
        });
        true
    }

    /// The goal test at `t` for an SGC at `sgc`: the first arrival is a "goal" event
    /// (its `agent` and `other` say how many UAVs were within the tolerance, and of how
    /// many); whether every UAV is within it is watched from then on. True at arrival.
    fn arrive(&mut self, t: f64, sgc: P3) -> bool {
        let Some(goal) = self.cfg.goal else {
            return false;
        };
        let tol = self.cfg.goal_tolerance;
        let d = norm(sub(sgc, goal));
        let first = !self.arrived && d <= tol;
        if !(self.arrived || first) {
            return false;
        }
        let within = self
            .ids
            .iter()
            .filter(|&&i| norm(sub(self.fleet.p[i], goal)) <= tol)
            .count();
        if within == self.ids.len() && self.trackers.all_within_goal_at.is_nan() {
            self.trackers.all_within_goal_at = t;
        }
        if first {
            self.arrived = true;
            self.trackers.events.push(Event3 {
                t,
                kind: "goal",
                agent: within,
                other: self.ids.len(),
                value: d,
                until: f64::NAN,
            });
        }
        first
    }

    /// Failures and pop-ups due at this step (failures first).
    fn apply_due(&mut self, t: f64) -> Result<()> {
        while let Some(&(k, a)) = self.failures.last() {
            if k > self.k {
                break;
            }
            self.failures.pop();
            self.drop_out(a, t);
        }
        for k in 0..self.cfg.obstacles.len() {
            let o = &self.cfg.obstacles[k];
            let due = o
                .appear_at
                .is_some_and(|at| step_of(at, self.cfg.dt) <= self.k);
            if self.appeared[k] || !due {
                continue;
            }
            self.appeared[k] = true;
            let reshaped = o.reshape && !self.ids.is_empty();
            if reshaped {
                let oval = self.oval(k)?;
                self.field.replace(k, oval);
            }
            self.field.set_active(k, true);
            self.trackers.events.push(Event3 {
                t,
                kind: "popup",
                agent: usize::MAX,
                other: k,
                value: f64::from(u8::from(reshaped)),
                until: f64::NAN,
            });
        }
        Ok(())
    }

    /// Pop-up `k`'s oval prism (eqs. 34–36 in 3-D, [`super::popup`]): the ort axis is
    /// the horizontal direction of approach, the route's tangent near the threat less
    /// the threat's own velocity; the UAVs are taken in the threat's frame.
    fn oval(&self, k: usize) -> Result<Shape3> {
        let o = &self.cfg.obstacles[k];
        let off = self.field.offset(k);
        let c = o.shape.center();
        let here = [c[0] + off[0], c[1] + off[1]];
        let tan = self.cfg.guidance.tangent_near(here, self.sgc());
        let speed = self.cfg.guidance.cruise_speed();
        let rel = [
            speed * tan[0] - o.velocity[0],
            speed * tan[1] - o.velocity[1],
        ];
        let l = rel[0].hypot(rel[1]);
        let axis = if l > 0.0 {
            [rel[0] / l, rel[1] / l]
        } else {
            tan
        };
        let uavs: Vec<P3> = self
            .ids
            .iter()
            .map(|&i| sub(self.fleet.p[i], off))
            .collect();
        popup::oval_prism(&o.shape, axis, &uavs, o.khatib.rho0)
    }

    fn sense(&self, sn: &mut Sensed) {
        let f = &self.fleet;
        let m = self.ids.len();
        sn.x.clear();
        sn.x.extend(self.ids.iter().map(|&i| f.p[i]));
        sn.v.clear();
        sn.v.extend(self.ids.iter().map(|&i| f.v[i]));
        sn.attitude.clear();
        sn.attitude.extend(self.ids.iter().map(|&i| match f.model {
            Model3::PointMass => (f.pm[i].psi, f.pm[i].gamma),
            _ => f.attitude[i],
        }));
        for buf in [&mut sn.g, &mut sn.ff] {
            buf.clear();
            buf.resize(m, [0.0; 3]);
        }
        sn.d2.clear();
        sn.d2.resize(m, f64::INFINITY);
    }

    /// ∇J (eq. 6 plus eq. 33) into `sn.g`, and d/dt ∇J into `sn.ff` when the law feeds
    /// it forward.
    fn potential(&self, sn: &mut Sensed) {
        let m = sn.x.len();
        space::gradient(&self.pot, &sn.x, &mut sn.g, &mut sn.d2);
        for a in 0..m {
            sn.g[a] = add(sn.g[a], self.field.gradient_at(sn.x[a]));
        }
        if self.law.smc.feeds_forward() {
            space::gradient_rate(&self.pot, &sn.x, &sn.v, &mut sn.ff);
            if let Some(b) = &self.blend {
                space::add_blend_term(b, self.pot.c3, &sn.x, &mut sn.ff);
            }
            for a in 0..m {
                sn.ff[a] = add(sn.ff[a], self.field.gradient_rate_at(sn.x[a], sn.v[a]));
            }
        }
    }

    fn j_bar(&mut self, sn: &Sensed, vc: P3) -> f64 {
        if self.law.smc.feeds_forward() {
            return 0.0;
        }
        let beta_obs =
            sn.x.iter()
                .map(|x| self.field.hessian_bound_at(*x))
                .fold(0.0, f64::max);
        let beta = space::hessian_bound(&self.pot, &sn.x) + beta_obs;
        self.law.j_bar(&sn.g, &sn.v, vc, beta)
    }

    fn phi(&self) -> f64 {
        match self.cfg.controller.switching {
            Switching::Sign => 0.0,
            Switching::Sat(p) | Switching::Tanh(p) => p,
        }
    }

    /// The state's measurements at `t`: pair distances, obstacle distances (to each
    /// threat as given, not to its oval), and whether a UAV is in a danger volume; `dt`
    /// is the time the state is held (0 for the final state: it is measured, not flown).
    fn track_state(&mut self, t: f64, dt: f64) {
        let (collide, near) = (self.cfg.collision_distance, self.cfg.near_miss_distance);
        self.trackers
            .pairs(t, dt, &self.ids, &self.fleet.p, collide, near);
        let mut danger = false;
        for &i in &self.ids {
            let p = self.fleet.p[i];
            for (k, o) in self.cfg.obstacles.iter().enumerate() {
                if !self.field.is_active(k) {
                    continue;
                }
                if let Some(d) = &o.danger {
                    danger |= d.contains(sub(p, self.field.offset(k)));
                }
                // The acting shape's box bounds the threat as given (a reshaped pop-up's
                // oval holds it): a UAV farther from it than its smallest distance so
                // far, outside, with no episode open, changes nothing in Table 1.
                let popup = o.appear_at.is_some();
                let lb = self.field.lower_bound(k, p);
                if lb > 0.0 && lb >= self.trackers.minimum(i, popup) && !self.trackers.inside(i, k)
                {
                    continue;
                }
                let sd = self.field.signed_distance_of(&o.shape, k, p);
                self.trackers.obstacle(t, i, k, sd, popup);
            }
        }
        if danger {
            self.trackers.danger_time += dt;
        }
    }

    /// [`Simulator3::track_state`] for the step about to be flown, and the controls.
    fn track(&mut self, t: f64) {
        self.track_state(t, self.cfg.dt);
        let holonomic = self.cfg.model == Model3::DoubleIntegrator;
        let (phi, lim, dt) = (self.phi(), self.cfg.limits, self.cfg.dt);
        for &i in &self.ids {
            let (v, _, gamma) = self.fleet.speed_heading_gamma(i);
            let (u, s) = (self.law.u[i], self.law.s[i]);
            self.trackers
                .control(i, u, holonomic, v, gamma, s, phi, &lim, dt);
        }
    }

    fn fly(&mut self, t: f64) {
        let (dt, integ) = (self.cfg.dt, self.cfg.integrator);
        let (lo, hi) = (self.cfg.limits.v_min, self.cfg.limits.v_max);
        for (a, v_ref) in self.commanded.iter_mut().flatten() {
            // The reference velocity moves on by a·dt, kept within the speed range (a
            // reference the vehicle cannot fly would wind up).
            let v = add(*v_ref, scale(dt, *a));
            let m = norm(v);
            let k = if m > hi {
                hi / m
            } else if m < lo && m > 0.0 {
                lo / m
            } else {
                1.0
            };
            *v_ref = scale(k, v);
        }
        for idx in 0..self.ids.len() {
            let i = self.ids[idx];
            let f = disturbance(&self.cfg.uncertainty, self.cfg.phases[i], t, dt);
            self.fleet
                .fly(i, self.law.u[i], &f, dt, &self.cfg.limits, integ);
        }
    }

    fn finish(&mut self, t: f64) -> Result<()> {
        if !self.done {
            self.done = true;
            // The final state is measured too (Table 1 is over every state flown).
            self.track_state(t, 0.0);
            self.record(t);
        }
        Ok(())
    }

    fn record(&mut self, t: f64) {
        let mut r = std::mem::take(&mut self.rec);
        self.push_frame(&mut r, t);
        self.rec = r;
    }

    /// Appends the state at `t` to `r` (nothing if its last frame is at `t`).
    fn push_frame(&self, r: &mut Recorder3, t: f64) {
        if r.t.last() == Some(&t) {
            return;
        }
        let sgc = self.sgc();
        // The reference point depends on t alone (or on the SGC, for foraging).
        let reference = self
            .cfg
            .guidance
            .command(t - self.t_path, sgc, [0.0; 3])
            .p_ref;
        r.t.push(t);
        for i in 0..self.fleet.p.len() {
            let (v, psi, gamma) = self.fleet.speed_heading_gamma(i);
            r.positions.extend_from_slice(&self.fleet.p[i]);
            r.velocities.extend_from_slice(&self.fleet.v[i]);
            r.speeds.push(v);
            r.headings.push(psi);
            r.flight_path.push(gamma);
            r.controls.extend_from_slice(&self.law.u[i]);
            r.sliding.extend_from_slice(&self.law.s[i]);
            r.active.push(self.active[i]);
        }
        r.sgc.extend_from_slice(&sgc);
        r.reference.extend_from_slice(&reference);
    }

    /// The frames so far, ending with one at the current state (as the 2-D
    /// `Simulator.result()` does): the recorded frames, untouched, plus the state now.
    pub fn frames_now(&self) -> Recorder3 {
        let mut r = self.rec.clone();
        self.push_frame(&mut r, self.time());
        r
    }

    /// Eq. (9) in 3-D: `ẋ_i = −∇_i J + ẋ_cmd`, by the configured integrator.
    fn kinematic_step(&mut self, t: f64, sn: &Sensed) -> Result<()> {
        let dt = self.cfg.dt;
        let rhs = |x: &[P3], tau: f64| -> Vec<P3> {
            let m = x.len();
            let mut g = vec![[0.0; 3]; m];
            space::gradient(&self.pot, x, &mut g, &mut vec![f64::INFINITY; m]);
            let c = self
                .cfg
                .guidance
                .command(tau - self.t_path, mean(x), [0.0; 3]);
            (0..m)
                .map(|a| add(scale(-1.0, add(g[a], self.field.gradient_at(x[a]))), c.v))
                .collect()
        };
        let x0 = &sn.x;
        let k1 = rhs(x0, t);
        let shift = |x: &[P3], k: &[P3], h: f64| -> Vec<P3> {
            x.iter()
                .zip(k)
                .map(|(p, d)| add(*p, scale(h, *d)))
                .collect()
        };
        let d: Vec<P3> = match self.cfg.integrator {
            crate::dynamics::Integrator::Euler => k1.clone(),
            crate::dynamics::Integrator::Rk4 => {
                let k2 = rhs(&shift(x0, &k1, 0.5 * dt), t + 0.5 * dt);
                let k3 = rhs(&shift(x0, &k2, 0.5 * dt), t + 0.5 * dt);
                let k4 = rhs(&shift(x0, &k3, dt), t + dt);
                (0..x0.len())
                    .map(|a| {
                        std::array::from_fn(|m| {
                            (k1[a][m] + 2.0 * k2[a][m] + 2.0 * k3[a][m] + k4[a][m]) / 6.0
                        })
                    })
                    .collect()
            }
        };
        for (a, &i) in self.ids.iter().enumerate() {
            self.fleet.v[i] = k1[a];
            self.fleet.orient(i);
            self.law.u[i] = [0.0; 3];
            self.law.s[i] = [0.0; 3];
        }
        self.track_state(t, self.cfg.dt);
        if self.k % self.cfg.record_every == 0 {
            self.record(t);
        }
        for (a, &i) in self.ids.iter().enumerate() {
            self.fleet.p[i] = add(x0[a], scale(dt, d[a]));
        }
        self.advance();
        Ok(())
    }
}
