//! Stage 2b: what each UAV hears, and its estimate of the SGC. With
//! `communication.sgc = "consensus"` every UAV in the swarm reads the messages that
//! reached it ([`Links`]), updates its estimate ([`Consensus`]), and, on a send step,
//! broadcasts it; the law then forms each UAV's command (eqs. 8–9) from its own
//! estimate. With "exact" every UAV's estimate is the true SGC. Either way this stage
//! measures the estimates against the truth.

use super::sense::Scratch;
use super::swarm::Swarm;
use crate::decentral::{
    normals, Communication, Consensus, Heard, Links, Neighbours, Stream, Zones,
};
use crate::obstacles::P2;

/// Estimate errors and link counts so far.
#[derive(Debug, Clone, Copy, Default)]
pub struct EstimateStats {
    /// Σ‖ẑ_i − x_SGC‖² over UAV-steps, ft².
    pub sum2: f64,
    /// UAV-steps measured.
    pub count: u64,
    /// The largest error, ft.
    pub max: f64,
    /// UAV-steps under consensus that heard nobody.
    pub isolated: u64,
    /// UAV-steps under consensus.
    pub steps: u64,
}

/// What the communication stage keeps between steps.
#[derive(Debug, Clone)]
pub struct Comms {
    /// The settings now.
    pub comm: Communication,
    /// The zones.
    pub zones: Zones,
    /// Seed of the losses and the GPS noise.
    pub seed: u64,
    est: Option<Consensus<4>>,
    /// Messages in flight, and the counts.
    pub links: Links<4>,
    nb: Neighbours,
    heard: Vec<Heard<4>>,
    /// Each UAV's input this step (kept to reuse its memory).
    inputs: Vec<[f64; 4]>,
    degree: Vec<u32>,
    jammed: Vec<bool>,
    in_range: Vec<Vec<u32>>,
    pts: Vec<P2>,
    /// Each UAV's estimate now, `[x, y, vx, vy]` (NaN for a UAV out of the swarm).
    pub estimates: Vec<[f64; 4]>,
    /// So far.
    pub stats: EstimateStats,
}

impl Comms {
    /// Communication for `n` UAVs.
    pub fn new(comm: Communication, zones: Zones, seed: u64, n: usize) -> Self {
        Self {
            comm,
            zones,
            seed,
            est: None,
            links: Links::default(),
            nb: Neighbours::default(),
            heard: Vec::new(),
            inputs: Vec::with_capacity(n),
            degree: vec![0; n],
            jammed: vec![false; n],
            in_range: vec![Vec::new(); n],
            pts: Vec::new(),
            estimates: vec![[f64::NAN; 4]; n],
            stats: EstimateStats::default(),
        }
    }

    /// New settings from now on. Switching to consensus starts the estimators afresh;
    /// messages in flight are kept (they carry their send time).
    pub fn set(&mut self, comm: Communication) {
        if !comm.consensus() {
            self.est = None;
            self.links.clear();
        } else if let Some(e) = &mut self.est {
            e.gains = comm.gains;
        }
        self.comm = comm;
    }

    /// Whether the law takes each UAV's own estimate.
    pub fn consensus(&self) -> bool {
        self.comm.consensus()
    }

    /// UAV `i`'s own measurement of itself: its position fix (with the GPS error of a
    /// zone it is in) and velocity.
    fn input(&self, k: u64, t: f64, i: usize, p: P2, v: P2) -> [f64; 4] {
        let s = self.zones.gps_noise(p, t);
        let n: P2 = normals(s, self.seed, Stream::Gps, k, i as u64, 1);
        [p[0] + n[0], p[1] + n[1], v[0], v[1]]
    }

    /// The step-`k` stage over the gathered state `sc` (positions and, for a UAV with
    /// a velocity state, velocities). `sensing_range` bounds where a fresh estimator
    /// starts from: the mean of itself and the UAVs it senses.
    pub fn step(
        &mut self,
        k: u64,
        t: f64,
        dt: f64,
        swarm: &Swarm,
        sc: &Scratch,
        sensing_range: f64,
    ) {
        let m = swarm.ids.len();
        let inv = 1.0 / m.max(1) as f64;
        let sgc = [
            sc.xs.iter().sum::<f64>() * inv,
            sc.ys.iter().sum::<f64>() * inv,
        ];
        let vsgc = [
            sc.vx.iter().sum::<f64>() * inv,
            sc.vy.iter().sum::<f64>() * inv,
        ];
        if !self.comm.consensus() {
            // Each UAV in the swarm knows the SGC; a failed one, nothing.
            let z = [sgc[0], sgc[1], vsgc[0], vsgc[1]];
            if m == self.estimates.len() {
                self.estimates.fill(z);
            } else {
                self.estimates.fill([f64::NAN; 4]);
                for &i in &swarm.ids {
                    self.estimates[i] = z;
                }
            }
            // Exact: no error, counted so that the RMS is over every UAV-step.
            self.stats.count += m as u64;
            return;
        }
        self.estimates.fill([f64::NAN; 4]);
        let n = swarm.len();
        let mut r = std::mem::take(&mut self.inputs);
        r.clear();
        r.extend((0..m).map(|a| {
            let (p, v) = ([sc.xs[a], sc.ys[a]], [sc.vx[a], sc.vy[a]]);
            self.input(k, t, swarm.ids[a], p, v)
        }));
        if self.est.is_none() {
            self.est = Some(self.start(swarm, sc, &r, n, sensing_range));
        }
        let latency = self.comm.latency_steps(dt);
        let Some(est) = self.est.as_mut() else {
            return;
        };
        for (a, &i) in swarm.ids.iter().enumerate() {
            self.links.read(i, k, latency, dt, &mut self.heard);
            self.degree[i] = self.heard.len() as u32;
            if !est.update(i, r[a], &self.heard, dt) {
                self.stats.isolated += 1;
            }
            self.stats.steps += 1;
            let z = est.z[i];
            self.estimates[i] = z;
            let err = (z[0] - sgc[0]).hypot(z[1] - sgc[1]);
            self.stats.sum2 += err * err;
            self.stats.count += 1;
            self.stats.max = self.stats.max.max(err);
        }
        self.inputs = r;
        if k % self.comm.period(dt) == 0 {
            self.send(k, t, swarm, sc);
        }
    }

    /// Fresh estimators: each UAV's estimate is the mean of its own input and of the
    /// UAVs it senses now (their true states: a first exchange before the run).
    fn start(
        &self,
        swarm: &Swarm,
        sc: &Scratch,
        r: &[[f64; 4]],
        n: usize,
        range: f64,
    ) -> Consensus<4> {
        let m = swarm.ids.len();
        let mut z0 = vec![[f64::NAN; 4]; n];
        let mut r0 = vec![[f64::NAN; 4]; n];
        let r2 = range * range;
        for (a, ra) in r.iter().enumerate() {
            let mut s = *ra;
            let mut c = 1.0;
            for b in 0..m {
                let (dx, dy) = (sc.xs[b] - sc.xs[a], sc.ys[b] - sc.ys[a]);
                if b != a && dx * dx + dy * dy <= r2 {
                    let q = [sc.xs[b], sc.ys[b], sc.vx[b], sc.vy[b]];
                    for k in 0..4 {
                        s[k] += q[k];
                    }
                    c += 1.0;
                }
            }
            let i = swarm.ids[a];
            z0[i] = s.map(|v| v / c);
            r0[i] = *ra;
        }
        Consensus::new(self.comm.gains, z0, r0)
    }

    /// One round of messages from every UAV in the swarm.
    fn send(&mut self, k: u64, t: f64, swarm: &Swarm, sc: &Scratch) {
        let m = swarm.ids.len();
        let n = swarm.len();
        let Some(est) = self.est.as_ref() else {
            return;
        };
        let mut said = self.links.said_buffer(n);
        for (a, &i) in swarm.ids.iter().enumerate() {
            said[i] = Some(Heard {
                z: est.z[i],
                drift: [sc.vx[a], sc.vy[a], 0.0, 0.0],
                w: est.w[i],
                degree: self.degree[i],
            });
        }
        self.pts.clear();
        self.pts.extend((0..m).map(|a| [sc.xs[a], sc.ys[a]]));
        self.nb.build(&self.pts, self.comm.range);
        let jam = self.zones.any_jamming();
        for v in self.in_range.iter_mut() {
            v.clear();
        }
        for (a, &i) in swarm.ids.iter().enumerate() {
            self.jammed[i] = jam && self.zones.jammed(self.pts[a], t);
            let row = &mut self.in_range[i];
            row.extend(self.nb.of(a).iter().map(|&b| swarm.ids[b as usize] as u32));
        }
        let rows = &self.in_range;
        self.links
            .send(k, self.seed, self.comm.loss, said, &self.jammed, |i| {
                &rows[i][..]
            });
    }
}
