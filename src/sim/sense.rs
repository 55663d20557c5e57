//! Stage 2 of a step: what the active UAVs sense. Their states are gathered into flat
//! arrays (indexed by position among the active UAVs), and the total gradient
//! `∇(J_swarm + J_obs)` of eqs. (6) and (33) is evaluated, with each UAV's nearest
//! neighbour distance for the trackers and, for the feed-forward law, the exact rate
//! of the obstacle part (moving obstacles included).

use super::kinematic::KinematicWork;
use super::model::Model;
use super::swarm::Swarm;
use super::world::World;
use crate::obstacles::P2;
use crate::potential::{threads, Workspace};

/// One point mass's uncertainty at RK4's three stage times and its four stages.
pub(crate) type Rk4Stages = ([[f64; 2]; 3], [[f64; 4]; 4]);

/// Per-step arrays over the active UAVs; owned by the simulator so a step never allocates.
#[derive(Debug, Clone)]
pub struct Scratch {
    /// Positions.
    pub xs: Vec<f64>,
    /// Positions.
    pub ys: Vec<f64>,
    /// Inertial velocities (point-mass).
    pub vx: Vec<f64>,
    /// Inertial velocities (point-mass).
    pub vy: Vec<f64>,
    /// ∇J, swarm and obstacles.
    pub gx: Vec<f64>,
    /// ∇J, swarm and obstacles.
    pub gy: Vec<f64>,
    /// Feed-forward d/dt ∇J (or the kinematic ẋ).
    pub fx: Vec<f64>,
    /// Feed-forward d/dt ∇J (or the kinematic ẋ).
    pub fy: Vec<f64>,
    /// d/dt ∇J_obs.
    pub ox: Vec<f64>,
    /// d/dt ∇J_obs.
    pub oy: Vec<f64>,
    /// Squared distance to the nearest other active UAV.
    pub d2: Vec<f64>,
    /// `(sin ψ, cos ψ)` of each active UAV at the start of the step (second-order
    /// models): the velocity, the body frame of the law and the integrator's first
    /// stage all use them, computed once.
    pub trig: Vec<(f64, f64)>,
    /// Positions as points (for pop-up detection and ovals).
    pub pts: Vec<P2>,
    /// The double integrator's `[x, y, ẋ, ẏ]` after the step, per active UAV, between
    /// the integrate stage's two passes.
    pub(crate) next: Vec<[f64; 4]>,
    /// The point mass's uncertainty at RK4's stage times and its four stages, per
    /// active UAV, between the integrate stage's passes.
    pub(crate) rk4: Vec<Rk4Stages>,
    pub(crate) kin: KinematicWork,
    pub(crate) ws: Workspace,
    pub(crate) rate: Vec<f64>,
    pub(crate) threads: usize,
    /// `(fx, fy)` already hold the swarm's d/dt ∇J: the gradient's pair pass computed
    /// it too ([`crate::potential::SwarmPotential::gradient_and_rate_with`]).
    pub(crate) rate_ready: bool,
    /// `(gx, gy)`, `(fx, fy)` and `(ox, oy)` came from the UAVs' own measurements
    /// ([`super::perceive::Perception`]): the swarm's rate, a blend's time term
    /// included, is complete and must not be recomputed from the true state.
    pub(crate) sensed: bool,
}

impl Scratch {
    /// Scratch for `n` UAVs.
    pub fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Self {
            xs: z.clone(),
            ys: z.clone(),
            vx: z.clone(),
            vy: z.clone(),
            gx: z.clone(),
            gy: z.clone(),
            fx: z.clone(),
            fy: z.clone(),
            ox: z.clone(),
            oy: z.clone(),
            d2: z,
            trig: vec![(0.0, 1.0); n],
            pts: Vec::with_capacity(n),
            next: Vec::with_capacity(n),
            rk4: Vec::with_capacity(n),
            kin: KinematicWork::new(n),
            ws: Workspace::default(),
            rate: Vec::new(),
            threads: threads(),
            rate_ready: false,
            sensed: false,
        }
    }

    /// The active UAVs' positions as points.
    pub fn points(&mut self, swarm: &Swarm) -> &[P2] {
        self.pts.clear();
        self.pts.extend(
            swarm
                .ids
                .iter()
                .map(|&i| [swarm.agents[i].x, swarm.agents[i].y]),
        );
        &self.pts
    }

    /// Gathers the active UAVs' states.
    pub fn gather(&mut self, swarm: &Swarm, model: Model) {
        let m = swarm.ids.len();
        // The buffers change length together, in `resize` alone: `xs` stands for all.
        if self.xs.len() != m {
            self.resize(m);
        }
        debug_assert!([&self.ys, &self.vx, &self.vy, &self.d2]
            .iter()
            .all(|v| v.len() == m));
        for (a, &i) in swarm.ids.iter().enumerate() {
            let s = &swarm.agents[i];
            self.xs[a] = s.x;
            self.ys[a] = s.y;
            if model.is_second_order() {
                self.trig[a] = swarm.heading_trig(i);
                let v = s.velocity_rotated(self.trig[a]);
                self.vx[a] = v[0];
                self.vy[a] = v[1];
            }
        }
    }

    /// Every per-UAV buffer to `m` entries (they change length together, when the
    /// swarm does: a step with the same swarm calls nothing).
    fn resize(&mut self, m: usize) {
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
            &mut self.d2,
        ] {
            v.resize(m, 0.0);
        }
        self.trig.resize(m, (0.0, 1.0));
    }

    /// Only what the trackers need of the pair pass when no UAV uses the gradient
    /// ([`super::law::Law::uses_gradient`]): each UAV's squared nearest-neighbour
    /// distance, the same `dx² + dy²` the kernel takes (and so the same bits), without
    /// its `exp`.
    pub fn nearest_only(&mut self) {
        self.sensed = false;
        self.rate_ready = false;
        nearest_d2(&self.xs, &self.ys, &mut self.d2);
    }

    /// The total gradient at the gathered state; with `with_rate`, also the exact
    /// d/dt ∇J_obs into `(ox, oy)`, and the swarm's d/dt ∇J into `(fx, fy)` where the
    /// same pair pass gives it (`rate_ready`).
    pub fn sense(&mut self, swarm: &Swarm, world: &World, with_rate: bool) {
        self.sensed = false;
        self.d2.iter_mut().for_each(|d| *d = f64::INFINITY);
        self.rate_ready = if with_rate {
            swarm.pot.gradient_and_rate_with(
                &self.xs,
                &self.ys,
                &self.vx,
                &self.vy,
                (&mut self.gx, &mut self.gy),
                (&mut self.fx, &mut self.fy),
                &mut self.d2,
                &mut self.ws,
                self.threads,
            )
        } else {
            swarm.pot.gradient_with(
                &self.xs,
                &self.ys,
                &mut self.gx,
                &mut self.gy,
                Some(&mut self.d2),
                &mut self.ws,
                self.threads,
            );
            false
        };
        let field = world.field();
        if field.is_empty() {
            if with_rate {
                self.ox.iter_mut().for_each(|v| *v = 0.0);
                self.oy.iter_mut().for_each(|v| *v = 0.0);
            }
            return;
        }
        for a in 0..self.xs.len() {
            let p = [self.xs[a], self.ys[a]];
            let mut g = [self.gx[a], self.gy[a]];
            if with_rate {
                let mut gd = [0.0, 0.0];
                let v = [self.vx[a], self.vy[a]];
                field.accumulate_with_rate(p, v, &mut g, &mut gd, |_, _| {});
                (self.ox[a], self.oy[a]) = (gd[0], gd[1]);
            } else {
                field.accumulate(p, &mut g, |_, _| {});
            }
            (self.gx[a], self.gy[a]) = (g[0], g[1]);
        }
    }
}

/// Up to this many UAVs [`Scratch::nearest_only`] takes the plain pair loop; above, the
/// kernel's cell list is the faster way to the same minima.
pub const NEAREST_ONLY_MAX: usize = 256;

/// Up to this many UAVs [`nearest_d2`] takes each row's minimum on its own.
const ROW_MIN_MAX: usize = 16;

/// `d2[i]`: the smallest `dx² + dy²` from UAV `i` to another (∞ alone), by the plain
/// pair loop. O(N²) without an `exp`; the kernel's cell list finds the same minima.
fn nearest_d2(xs: &[f64], ys: &[f64], d2: &mut [f64]) {
    let n = xs.len();
    if n <= ROW_MIN_MAX {
        // Each row on its own: twice the pairs, but no row waits on another's stores.
        // `min` drops NaN and r² is never −0, so any order gives the same bits.
        for (i, d) in d2.iter_mut().enumerate().take(n) {
            let (xi, yi) = (xs[i], ys[i]);
            let mut m = f64::INFINITY;
            for j in (0..n).filter(|&j| j != i) {
                let (dx, dy) = (xi - xs[j], yi - ys[j]);
                m = m.min(dx * dx + dy * dy);
            }
            *d = m;
        }
        return;
    }
    d2.iter_mut().for_each(|d| *d = f64::INFINITY);
    for i in 0..n {
        let (xi, yi) = (xs[i], ys[i]);
        let mut mi = f64::INFINITY;
        for j in (i + 1)..n {
            let (dx, dy) = (xi - xs[j], yi - ys[j]);
            let r2 = dx * dx + dy * dy;
            mi = mi.min(r2);
            d2[j] = d2[j].min(r2);
        }
        d2[i] = d2[i].min(mi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::potential::SwarmPotential;

    /// Guards the commanded swarm's shortcut: its nearest distances must be the
    /// kernel's, bit for bit, on every path the kernel takes (one-pass, two-pass,
    /// threaded rows, cell list), or the trackers would see other collisions.
    #[test]
    fn nearest_only_gives_the_kernels_bits() {
        let pot = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        for (n, spread) in [
            (1, 1.0),
            (2, 50.0),
            (6, 300.0),
            (16, 400.0),
            (17, 400.0),
            (40, 900.0),
            (256, 3000.0),
            (700, 40000.0),
        ] {
            let mut u = crate::testing::uniform(0x9e37_79b9_7f4a_7c15_u64 ^ n as u64);
            let mut next = || u() * spread;
            let xs: Vec<f64> = (0..n).map(|_| next()).collect();
            let ys: Vec<f64> = (0..n).map(|_| next()).collect();
            let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
            let mut want = vec![f64::INFINITY; n];
            let mut ws = Workspace::default();
            pot.gradient_with(&xs, &ys, &mut gx, &mut gy, Some(&mut want), &mut ws, 2);
            let mut got = vec![0.0; n];
            nearest_d2(&xs, &ys, &mut got);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "n = {n}");
        }
    }
}
