//! Stage 2 when UAVs sense for themselves (`[sensing]` other than exact): each UAV
//! sums the swarm potential (eq. 6, or the α-lattice) over the UAVs it measures
//! within range, at their measured relative positions and velocities, and the
//! obstacle potential (eq. 33) over the obstacles within range, at its own measured
//! position. Measurements are taken every `every` steps and held in between (the
//! sums over them, which depend only on the relative measurements, are held). The
//! trackers still see the true distances. Alongside, the connected groups of the
//! sensing graph (who is within range of whom) every step.
//!
//! Each UAV's sum runs over its neighbours in index order, with its own noise per
//! neighbour ([`crate::decentral::noise`]): the result does not depend on the threads.

use super::sense::Scratch;
use super::swarm::Swarm;
use super::world::World;
use crate::decentral::{components, normals, Neighbours, Sensing, Stream, Zones};
use crate::events::{Event, EventKind};
use crate::obstacles::P2;
use crate::potential::{exp_neg, Repulsion};

/// What the sensing stage keeps between steps.
#[derive(Debug, Clone)]
pub struct Perception {
    /// The settings now.
    pub sensing: Sensing,
    /// Seed of the measurement noise.
    pub seed: u64,
    nb: Neighbours,
    /// The held sums per UAV: ∇J, the swarm's d/dt ∇J, the obstacles' d/dt ∇J.
    held: Vec<[P2; 3]>,
    /// The step of the last sample (`None`: sample at the next step).
    sampled: Option<u64>,
    labels: Vec<u32>,
    pts: Vec<P2>,
    /// Connected groups of the sensing graph at the last step.
    pub groups: usize,
    /// The largest number of groups seen.
    pub groups_max: usize,
    /// The groups at the first step measured (`None` before it): a graph that starts in
    /// several groups did not split.
    pub groups_start: Option<usize>,
}

impl Perception {
    /// Sensing for `n` UAVs.
    pub fn new(sensing: Sensing, seed: u64, n: usize) -> Self {
        Self {
            sensing,
            seed,
            nb: Neighbours::default(),
            held: vec![[[0.0; 2]; 3]; n],
            sampled: None,
            labels: Vec::new(),
            pts: Vec::new(),
            groups: usize::from(n > 0),
            groups_max: usize::from(n > 0),
            groups_start: None,
        }
    }

    /// New settings from now on; the next step takes a fresh sample.
    pub fn set(&mut self, sensing: Sensing) {
        self.sensing = sensing;
        self.sampled = None;
    }

    /// Whether the exact, centralised path applies.
    pub fn exact(&self) -> bool {
        self.sensing.is_exact()
    }

    /// The sensed gradient (and rates, with `with_rate`) into `sc` at step `k`, the
    /// true nearest distances into `sc.d2`. Needs `sc.gather` first.
    #[allow(clippy::too_many_arguments)]
    pub fn sense(
        &mut self,
        k: u64,
        t: f64,
        dt: f64,
        swarm: &Swarm,
        world: &World,
        zones: &Zones,
        sc: &mut Scratch,
        with_rate: bool,
    ) {
        let m = swarm.ids.len();
        self.pts.clear();
        self.pts.extend((0..m).map(|a| [sc.xs[a], sc.ys[a]]));
        self.nb.build(&self.pts, self.sensing.range);
        for a in 0..m {
            sc.d2[a] = self.nb.nearest_d2[a];
        }
        let every = self.sensing.every(dt);
        let fresh = self.sampled.is_none_or(|s| k >= s + every);
        if fresh {
            self.sampled = Some(k);
            for a in 0..m {
                let i = swarm.ids[a];
                self.held[i] = self.sample(a, k, t, swarm, world, zones, sc, with_rate);
            }
        }
        for (a, &i) in swarm.ids.iter().enumerate() {
            let [g, f, o] = self.held[i];
            (sc.gx[a], sc.gy[a]) = (g[0], g[1]);
            (sc.fx[a], sc.fy[a]) = (f[0], f[1]);
            (sc.ox[a], sc.oy[a]) = (o[0], o[1]);
        }
        sc.rate_ready = with_rate;
        sc.sensed = true;
    }

    /// One UAV's sums from its measurements now: `[∇J, swarm d/dt ∇J, obstacle d/dt ∇J]`.
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &self,
        a: usize,
        k: u64,
        t: f64,
        swarm: &Swarm,
        world: &World,
        zones: &Zones,
        sc: &Scratch,
        with_rate: bool,
    ) -> [P2; 3] {
        let s = &self.sensing;
        let i = swarm.ids[a];
        let (mut g, mut f) = ([0.0; 2], [0.0; 2]);
        for &b in self.nb.of(a) {
            let b = b as usize;
            let j = swarm.ids[b] as u64;
            // d = x_i − x̂_j as UAV i measures it, and its rate.
            let n: P2 = normals(
                s.position_noise,
                self.seed,
                Stream::UavPosition,
                k,
                i as u64,
                j,
            );
            let d = [sc.xs[a] - sc.xs[b] - n[0], sc.ys[a] - sc.ys[b] - n[1]];
            let nv: P2 = if with_rate {
                normals(
                    s.velocity_noise,
                    self.seed,
                    Stream::UavVelocity,
                    k,
                    i as u64,
                    j,
                )
            } else {
                [0.0; 2]
            };
            let dv = [sc.vx[a] - sc.vx[b] - nv[0], sc.vy[a] - sc.vy[b] - nv[1]];
            let (pg, pf) = pair_terms(swarm, a, b, d, dv, with_rate);
            (g[0], g[1]) = (g[0] + pg[0], g[1] + pg[1]);
            (f[0], f[1]) = (f[0] + pf[0], f[1] + pf[1]);
        }
        let field = world.field();
        let mut o = [0.0; 2];
        if !field.is_empty() {
            let np: P2 = normals(
                s.position_noise,
                self.seed,
                Stream::Obstacle,
                k,
                i as u64,
                0,
            );
            let own = [sc.xs[a], sc.ys[a]];
            let gps = zones.gps_noise(own, t);
            let ng: P2 = normals(gps, self.seed, Stream::Gps, k, i as u64, 0);
            let p = [own[0] + np[0] + ng[0], own[1] + np[1] + ng[1]];
            let v = [sc.vx[a], sc.vy[a]];
            field.accumulate_within(p, v, s.range, &mut g, with_rate.then_some(&mut o));
        }
        [g, f, o]
    }

    /// The connected groups of the sensing graph as last built; a split (one group
    /// becoming several) and a join (back to one) are events.
    pub fn track_groups(&mut self, t: f64, m: usize, events: &mut Vec<Event>) {
        let groups = if self.sensing.limited() && !self.nb.is_empty() {
            components(&self.nb, &mut self.labels)
        } else {
            usize::from(m > 0)
        };
        if self.groups_start.is_none() {
            // The first state: nothing split or joined yet.
            self.groups_start = Some(groups);
        } else if groups > 1 && self.groups <= 1 {
            events.push(Event::new(t, EventKind::Split, None, vec![groups as f64]));
        } else if groups == 1 && self.groups > 1 {
            events.push(Event::new(t, EventKind::Join, None, vec![1.0]));
        }
        self.groups = groups;
        self.groups_max = self.groups_max.max(groups);
    }
}

/// One measured pair's share of UAV `a`'s ∇J and d/dt ∇J, for the measured
/// `d = x_a − x̂_b` and `dv` its rate: eq. (6)'s term `d·(c1 − c2_ab·e)` and its exact
/// rate (with a blend's `−ċ2·e·d`), or the α-lattice's.
fn pair_terms(swarm: &Swarm, a: usize, b: usize, d: P2, dv: P2, with_rate: bool) -> (P2, P2) {
    let pot = &swarm.pot;
    if let Repulsion::Lattice(l) = &pot.repulsion {
        let g = l.pair_gradient(d[0], d[1]);
        let f = if with_rate {
            l.pair_rate(d[0], d[1], dv[0], dv[1])
        } else {
            [0.0; 2]
        };
        return (g, f);
    }
    let inv_c3 = 1.0 / pot.c3;
    let c2 = pot.c2(a, b);
    let e = exp_neg(-(d[0] * d[0] + d[1] * d[1]) * inv_c3);
    let w = pot.c1 - c2 * e;
    let g = [w * d[0], w * d[1]];
    if !with_rate {
        return (g, [0.0; 2]);
    }
    let q = 2.0 * c2 * e * inv_c3 * (d[0] * dv[0] + d[1] * dv[1]);
    let m = swarm.ids.len();
    let tr = swarm.blend.as_ref().map_or(0.0, |bl| bl.c2_rate(a, b, m));
    let f = [
        w * dv[0] + q * d[0] - tr * e * d[0],
        w * dv[1] + q * d[1] - tr * e * d[1],
    ];
    (g, f)
}
