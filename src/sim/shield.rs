//! Stage 3b of a step: the safety filter ([`crate::safety`]). After the swarm law has
//! formed each UAV's command, each filtered UAV replaces it with the nearest command,
//! within its limits, that keeps the barrier condition for every UAV it senses and
//! every obstacle, and, when the limits allow none, with the command of least
//! violation (a "safety_infeasible" step; each run of them is an event).
//!
//! Decentralized: a UAV looks only at what it senses (the UAVs within `[sensing]`'s
//! range, at its own noisy measurements, drawn fresh every step; the obstacles within
//! range at its own noisy fix) and takes half of each pairwise condition, trusting its
//! neighbour with the other half, or all of it when that neighbour is not filtered (a
//! commanded UAV with `commanded = false`, which it takes to hold its velocity).
//! Each UAV's program depends only on the state, so the result does not depend on the
//! order or the threads.

use super::model::Model;
use super::sense::Scratch;
use super::swarm::Swarm;
use crate::decentral::{normals, Buckets, Sensing, Stream, Zones};
use crate::dynamics::Limits;
use crate::events::{Event, EventKind};
use crate::obstacles::P2;
use crate::potential::ObstacleField;
use crate::safety::{
    obstacle_reach, obstacle_row, pair_reach, pair_reach_alone, pair_row, solve, Bounds, Row,
    Safety, Solution,
};

/// What the filter did to a UAV's command this step.
pub const KEPT: u8 = 0;
/// The filter changed the command.
pub const CHANGED: u8 = 1;
/// The limits allowed no safe command: the least violating one was taken.
pub const INFEASIBLE: u8 = 2;

/// What the filter counts over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ShieldCounts {
    /// UAV-steps that went through the filter.
    pub filtered: u64,
    /// Of those, the ones whose command it changed (infeasible ones included).
    pub changed: u64,
    /// Of those, the ones where the limits allowed no safe command.
    pub infeasible: u64,
    /// The largest violation taken, ft/s².
    pub max_slack: f64,
    /// The closest any filtered UAV came to another at a filtered step, ft (∞: none).
    pub closest: f64,
    /// The most a filtered UAV's nearest neighbour came inside the distance in force
    /// at a filtered step, ft (≤ 0: it was kept; −∞: no filtered step).
    pub shortfall: f64,
}

impl ShieldCounts {
    fn new() -> Self {
        Self {
            closest: f64::INFINITY,
            shortfall: f64::NEG_INFINITY,
            ..Self::default()
        }
    }
}

/// What one step of the filter reads.
pub struct View<'a> {
    /// Step index and time.
    pub k: u64,
    /// Time, s.
    pub t: f64,
    /// Step, s.
    pub dt: f64,
    /// The vehicle model.
    pub model: Model,
    /// The swarm.
    pub swarm: &'a Swarm,
    /// The active UAVs' states, gathered.
    pub sc: &'a Scratch,
    /// The obstacles as they act now.
    pub field: &'a ObstacleField,
    /// What the UAVs sense, and the noise seed.
    pub sensing: &'a Sensing,
    /// Seed of the measurement noise.
    pub seed: u64,
    /// GPS-denied zones.
    pub zones: &'a Zones,
    /// The vehicle's limits.
    pub lim: &'a Limits,
    /// The bound f̄ on the uncertainty.
    pub f_bar: f64,
}

/// The filter's state between steps.
#[derive(Debug, Clone)]
pub struct Shield {
    /// The settings now.
    pub safety: Safety,
    /// Whether the filter was on at any step.
    pub used: bool,
    /// Per UAV, this step: [`KEPT`], [`CHANGED`] or [`INFEASIBLE`].
    pub state: Vec<u8>,
    /// Per UAV, this step: the swarm law's command before the filter.
    pub nominal: Vec<P2>,
    /// Totals.
    pub counts: ShieldCounts,
    /// Per UAV: the steps flown whose command the filter changed, and those of them with
    /// no safe command (the environments' per-decision counts are differences of these).
    pub per_uav: Vec<[u64; 2]>,
    /// Per UAV: the event of its infeasible run going on.
    open: Vec<Option<usize>>,
    grid: Buckets,
    near: Vec<u32>,
    /// The largest distance of a velocity from the mean velocity this step, ft/s.
    w: f64,
    /// Per active UAV: its distance of velocity from the mean.
    spread: Vec<f64>,
    /// Per active UAV: the share of a pair's condition its neighbours leave it.
    share: Vec<f64>,
    /// Whether some UAV is not filtered (its neighbours brake alone).
    alone: bool,
    /// Per UAV, this step: whether it went through the filter, and its shortfall.
    filtered: Vec<bool>,
    slack: Vec<f64>,
    /// ā this step.
    brake: f64,
    rows: Vec<Row>,
}

impl Shield {
    /// The filter for `n` UAVs.
    pub fn new(safety: Safety, n: usize) -> Self {
        Self {
            safety,
            used: safety.on(),
            state: vec![KEPT; n],
            nominal: vec![[0.0; 2]; n],
            counts: ShieldCounts::new(),
            per_uav: vec![[0; 2]; n],
            open: vec![None; n],
            grid: Buckets::default(),
            near: Vec::new(),
            w: 0.0,
            spread: Vec::new(),
            share: Vec::new(),
            alone: false,
            filtered: vec![false; n],
            slack: vec![0.0; n],
            brake: 0.0,
            rows: Vec::new(),
        }
    }

    /// New settings from now on; runs of infeasible steps going on end at `t`.
    pub fn set(&mut self, safety: Safety, t: f64, events: &mut [Event]) {
        if !safety.on() {
            for i in 0..self.open.len() {
                self.close(i, t, events);
            }
        }
        self.safety = safety;
        self.used |= safety.on();
    }

    /// UAV `i` failed at `t`: nothing of it is filtered from now on.
    pub fn clear(&mut self, i: usize, t: f64, events: &mut [Event]) {
        self.close(i, t, events);
        self.state[i] = KEPT;
        self.nominal[i] = [0.0; 2];
        self.filtered[i] = false;
        self.slack[i] = 0.0;
    }

    /// Ends UAV `i`'s infeasible run, if one is going on, at `t`.
    pub fn close(&mut self, i: usize, t: f64, events: &mut [Event]) {
        if let Some(e) = self.open[i].take() {
            events[e].data[0] = t;
        }
    }

    /// Whether UAV `i`'s command goes through the filter.
    fn filters(&self, swarm: &Swarm, i: usize) -> bool {
        self.safety.on() && (self.safety.commanded || swarm.commanded[i].is_none())
    }

    /// The law's commands kept as they are (the filter is off): the record of its input.
    pub fn keep(&mut self, ids: &[usize], u: &[P2]) {
        for &i in ids {
            self.nominal[i] = u[i];
            self.state[i] = KEPT;
            self.filtered[i] = false;
        }
    }

    /// Filters the commands `u` (per UAV, as the law formed them) in place.
    ///
    /// Which UAVs and obstacles a UAV must look at depends on how hard it accelerates: a row whose
    /// bound is at least `‖u‖` holds at `u`, and [`pair_reach`] gives the distance
    /// beyond which every row's bound is at least a given acceleration. So a UAV first
    /// looks within the reach of its own command's magnitude: if no row there breaks
    /// its command, none farther does either, and it keeps it. Otherwise it solves its
    /// program over those rows, and looks again within the reach of the solution's
    /// magnitude, until the solution is no larger than the magnitude it looked for (or
    /// it has looked as far as its limits reach): the rows left out then hold at the
    /// solution, which is therefore the solution of the whole program.
    pub fn apply(&mut self, v: &View<'_>, u: &mut [P2]) {
        let ids = &v.swarm.ids;
        self.keep(ids, u);
        if !self.safety.on() || ids.is_empty() {
            return;
        }
        let a_u = match v.model {
            Model::DoubleIntegrator => v.lim.u1_max,
            _ => (v.lim.u1_max * v.lim.u1_max + v.lim.u2_max * v.lim.u2_max).sqrt(),
        };
        self.w = spread(v.sc, &mut self.spread);
        self.brake = brake(v);
        self.share.clear();
        let sw = v.swarm;
        for &j in ids {
            self.share.push(if self.filters(sw, j) { 0.5 } else { 1.0 });
        }
        self.alone = self.share.contains(&1.0);
        let cell = self.reach(v, 0.25 * a_u, 2.0 * self.w);
        self.grid.build(&v.sc.xs, &v.sc.ys, cell);
        for (a, &i) in ids.iter().enumerate() {
            self.filtered[i] = self.filters(v.swarm, i);
            if !self.filtered[i] {
                continue;
            }
            if let Some(sol) = self.filter_one(v, a, a_u, u[i]) {
                u[i] = sol.u;
                self.slack[i] = sol.slack;
                self.state[i] = if sol.slack > 0.0 { INFEASIBLE } else { CHANGED };
            }
        }
    }

    /// Counts this step's filtering, once the step is taken (the controls of a last
    /// frame, recorded but never flown, do not count), and opens, extends or ends each
    /// UAV's run of infeasible steps. `d2` is each active UAV's squared distance to its
    /// nearest other (the trackers' measure), for what the filter kept.
    pub fn commit(&mut self, ids: &[usize], d2: &[f64], t: f64, events: &mut Vec<Event>) {
        for (a, &i) in ids.iter().enumerate() {
            if !self.filtered[i] {
                self.close(i, t, events);
                continue;
            }
            self.counts.filtered += 1;
            if d2[a].is_finite() {
                let near = d2[a].sqrt();
                let c = &mut self.counts;
                c.closest = c.closest.min(near);
                c.shortfall = c.shortfall.max(self.safety.distance - near);
            }
            if self.state[i] != KEPT {
                self.counts.changed += 1;
                self.per_uav[i][0] += 1;
            }
            if self.state[i] == INFEASIBLE {
                self.per_uav[i][1] += 1;
                self.infeasible(i, t, self.slack[i], events);
            } else {
                self.close(i, t, events);
            }
        }
    }

    /// The distance beyond which no pair row binds a command of magnitude `acc`, for
    /// relative speeds up to `w`.
    fn reach(&self, v: &View<'_>, acc: f64, w: f64) -> f64 {
        let s = &self.safety;
        let (a, b) = (acc + v.f_bar, self.brake);
        let mut r = pair_reach(s.gain, s.distance, b, a, w);
        if self.alone {
            r = r.max(pair_reach_alone(s.gain, s.distance, b, a, w));
        }
        r.min(v.sensing.range)
    }

    /// UAV `a`'s filtered command, or None if it keeps `u0`.
    fn filter_one(&mut self, v: &View<'_>, a: usize, a_u: f64, u0: P2) -> Option<Solution> {
        let i = v.swarm.ids[a];
        let bounds = bounds(v, a);
        let frame = Frame::of(v, i);
        let eff = bounds.project(u0);
        let mut looked = (eff[0] * eff[0] + eff[1] * eff[1]).sqrt().min(a_u);
        let mut hard = self.gather(v, a, looked, &frame, &bounds);
        if self.rows.iter().all(|r| r.excess(eff) <= 0.0) {
            return None;
        }
        loop {
            let sol = solve(u0, &self.rows, hard, &bounds);
            let m = (sol.u[0] * sol.u[0] + sol.u[1] * sol.u[1]).sqrt();
            if m <= looked || looked >= a_u {
                return Some(sol);
            }
            looked = m.max(1.5 * looked).min(a_u);
            hard = self.gather(v, a, looked, &frame, &bounds);
        }
    }

    /// UAV `a`'s rows that a command of magnitude `acc` could break (the obstacles'
    /// first), in the control's frame; returns how many are the obstacles'.
    fn gather(
        &mut self,
        v: &View<'_>,
        a: usize,
        acc: f64,
        frame: &Frame,
        bounds: &Bounds,
    ) -> usize {
        // Any other UAV's velocity is within w of the mean, this one's within spread[a].
        let w = self.spread[a] + self.w;
        self.rows.clear();
        self.obstacle_rows(v, a, acc);
        let hard = self.settle(0, frame, bounds);
        self.pair_rows(v, a, acc, self.reach(v, acc, w));
        self.settle(hard, frame, bounds);
        hard
    }

    /// Rows `from..` into the control's frame, less those the limits cannot break
    /// (their bound at least the limits' support); returns how many rows remain.
    fn settle(&mut self, from: usize, frame: &Frame, bounds: &Bounds) -> usize {
        let mut keep = from;
        for k in from..self.rows.len() {
            let mut r = self.rows[k];
            r.a = frame.to_control(r.a);
            if r.b < bounds.support(r.a) {
                self.rows[keep] = r;
                keep += 1;
            }
        }
        self.rows.truncate(keep);
        keep
    }

    /// Counts an infeasible step of UAV `i`, opening or extending its run's event
    /// (`[until, largest violation ft/s², steps]`).
    fn infeasible(&mut self, i: usize, t: f64, slack: f64, events: &mut Vec<Event>) {
        self.counts.infeasible += 1;
        self.counts.max_slack = self.counts.max_slack.max(slack);
        match self.open[i] {
            Some(e) => {
                let d = &mut events[e].data;
                d[1] = d[1].max(slack);
                d[2] += 1.0;
            }
            None => {
                let data = vec![f64::NAN, slack, 1.0];
                events.push(Event::new(t, EventKind::SafetyInfeasible, Some(i), data));
                self.open[i] = Some(events.len() - 1);
            }
        }
    }

    /// UAV `a`'s rows for the UAVs it senses within `radius`, at its measurements, in
    /// increasing index order.
    fn pair_rows(&mut self, v: &View<'_>, a: usize, acc: f64, radius: f64) {
        let sc = v.sc;
        let r2 = radius * radius;
        let mut near = std::mem::take(&mut self.near);
        near.clear();
        self.grid.around(sc.xs[a], sc.ys[a], radius, |b| {
            let (dx, dy) = (sc.xs[a] - sc.xs[b], sc.ys[a] - sc.ys[b]);
            if b != a && dx * dx + dy * dy <= r2 {
                near.push(b as u32);
            }
        });
        near.sort_unstable();
        for &b in &near {
            self.pair_row(v, a, b as usize, acc);
        }
        self.near = near;
    }

    /// UAV `a`'s row for UAV `b` (indices among the active), if it can bind.
    #[inline]
    fn pair_row(&mut self, v: &View<'_>, a: usize, b: usize, acc: f64) {
        let (s, sc) = (&self.safety, v.sc);
        let (i, j) = (v.swarm.ids[a], v.swarm.ids[b]);
        let mut dp = [sc.xs[a] - sc.xs[b], sc.ys[a] - sc.ys[b]];
        if dp == [0.0, 0.0] {
            // At one point there is no direction to part along: take one, the same for
            // the pair whoever asks (the lower index goes east).
            dp = [if i < j { 1e-9 } else { -1e-9 }, 0.0];
        }
        let mut dv = [sc.vx[a] - sc.vx[b], sc.vy[a] - sc.vy[b]];
        if !v.sensing.is_exact() {
            let (ki, kj) = (i as u64, j as u64);
            let np: P2 = normals(
                v.sensing.position_noise,
                v.seed,
                Stream::UavPosition,
                v.k,
                ki,
                kj,
            );
            let nv: P2 = normals(
                v.sensing.velocity_noise,
                v.seed,
                Stream::UavVelocity,
                v.k,
                ki,
                kj,
            );
            dp = [dp[0] - np[0], dp[1] - np[1]];
            dv = [dv[0] - nv[0], dv[1] - nv[1]];
        }
        let share = self.share[b];
        // pair_row's normal is a unit vector already.
        if let Some((n, bound)) = pair_row(dp, dv, s.distance, s.gain, self.brake, share, v.f_bar) {
            if bound < acc {
                self.rows.push(Row { a: n, b: bound });
            }
        }
    }

    /// UAV `a`'s rows for the obstacles within range and reach, at its own fix.
    fn obstacle_rows(&mut self, v: &View<'_>, a: usize, acc: f64) {
        let field = v.field;
        if field.is_empty() {
            return;
        }
        let (s, sc) = (&self.safety, v.sc);
        let i = v.swarm.ids[a] as u64;
        let own = [sc.xs[a], sc.ys[a]];
        let np: P2 = normals(
            v.sensing.position_noise,
            v.seed,
            Stream::Obstacle,
            v.k,
            i,
            0,
        );
        let gps = v.zones.gps_noise(own, v.t);
        let ng: P2 = normals(gps, v.seed, Stream::Gps, v.k, i, 0);
        let p = [own[0] + np[0] + ng[0], own[1] + np[1] + ng[1]];
        let vel = [sc.vx[a], sc.vy[a]];
        let speed = (vel[0] * vel[0] + vel[1] * vel[1]).sqrt();
        let reach = |closing: f64| {
            obstacle_reach(
                s.gain,
                s.obstacle_distance,
                self.brake,
                acc + v.f_bar,
                closing,
            )
        };
        let at_rest = reach(speed);
        for k in (0..field.len()).filter(|&k| field.is_active(k)) {
            let w = field.velocity(k);
            let reach = if w == [0.0, 0.0] {
                at_rest
            } else {
                reach(speed + (w[0] * w[0] + w[1] * w[1]).sqrt())
            };
            let lb = field.box_distance(k, p);
            if lb > reach || lb > v.sensing.range {
                continue;
            }
            let pr = field.project_at(k, p);
            let sd = pr.signed_distance(p);
            if sd > v.sensing.range {
                continue;
            }
            let v_rel = [vel[0] - w[0], vel[1] - w[1]];
            let (n, bound) = obstacle_row(
                sd,
                pr.normal,
                pr.curvature_radius,
                v_rel,
                s.obstacle_distance,
                s.gain,
                brake(v),
                v.f_bar,
            );
            if let Some(r) = Row::unit(n, bound).filter(|r| r.b < acc) {
                self.rows.push(r);
            }
        }
    }
}

/// ā, the deceleration the barriers count on a UAV to have in any direction, less
/// the uncertainty's bound f̄: a point mass's smaller limit (u1 or u2), a double
/// integrator's a_max.
fn brake(v: &View<'_>) -> f64 {
    let a = match v.model {
        Model::DoubleIntegrator => v.lim.u1_max,
        _ => v.lim.u1_max.min(v.lim.u2_max),
    };
    // f̄ < a: refused otherwise when the filter is set (change::check_brake).
    a - v.f_bar
}

/// A bound on any two active UAVs' relative speed: twice the largest distance of a
/// velocity from the mean velocity.
/// Each active UAV's distance of velocity from the mean velocity into `out`; returns
/// the largest. Two UAVs' relative speed is at most the sum of theirs.
fn spread(sc: &Scratch, out: &mut Vec<f64>) -> f64 {
    let m = sc.vx.len().max(1) as f64;
    let mean = [sc.vx.iter().sum::<f64>() / m, sc.vy.iter().sum::<f64>() / m];
    out.clear();
    out.extend(
        sc.vx
            .iter()
            .zip(&sc.vy)
            .map(|(x, y)| ((x - mean[0]).powi(2) + (y - mean[1]).powi(2)).sqrt()),
    );
    out.iter().copied().fold(0.0, f64::max)
}

/// UAV `i`'s limits on its control: a point mass's box, with `u1` kept to what the
/// speed range allows over the step; a double integrator's disc.
fn bounds(v: &View<'_>, a: usize) -> Bounds {
    let (l, i) = (v.lim, v.swarm.ids[a]);
    match v.model {
        Model::DoubleIntegrator => {
            // At its top speed a double integrator drops the outward part of u (its
            // dynamics): along its velocity it gets what the speed left allows.
            let vel = [v.sc.vx[a], v.sc.vy[a]];
            let speed = (vel[0] * vel[0] + vel[1] * vel[1]).sqrt();
            let room = ((l.v_max - speed) / v.dt).max(0.0);
            if speed > 0.0 && room < l.u1_max {
                let cap = Row {
                    a: [vel[0] / speed, vel[1] / speed],
                    b: room,
                };
                Bounds::Capped { r: l.u1_max, cap }
            } else {
                Bounds::Disc { r: l.u1_max }
            }
        }
        _ => {
            let speed = v.swarm.agents[i].v;
            let lo = (-l.u1_max).max((l.v_min - speed) / v.dt).min(0.0);
            let hi = l.u1_max.min((l.v_max - speed) / v.dt).max(0.0);
            Bounds::Box {
                lo: [lo, -l.u2_max],
                hi: [hi, l.u2_max],
            }
        }
    }
}

/// The frame of a UAV's control: a point mass's body axes (the acceleration is
/// `u1·t + u2·n`, `t` along the velocity), a double integrator's inertial axes.
struct Frame {
    t: P2,
    n: P2,
}

impl Frame {
    fn of(v: &View<'_>, i: usize) -> Frame {
        match v.model {
            Model::DoubleIntegrator => Frame {
                t: [1.0, 0.0],
                n: [0.0, 1.0],
            },
            _ => {
                let (s, c) = v.swarm.agents[i].psi.sin_cos();
                Frame {
                    t: [c, s],
                    n: [-s, c],
                }
            }
        }
    }

    /// An inertial row normal in the control's coordinates (a rotation: still unit).
    fn to_control(&self, a: P2) -> P2 {
        [
            a[0] * self.t[0] + a[1] * self.t[1],
            a[0] * self.n[0] + a[1] * self.n[1],
        ]
    }
}
