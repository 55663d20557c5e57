//! What a learning agent sees of a running [`Simulator`], per UAV, as plain floats:
//! its own state, the reference of eq. (9), its `k` nearest neighbours (relative) and
//! the nearest points of its `m` nearest obstacles (relative). Free of PyO3; the
//! environments in `swarmsmc.envs` read these through `_core.Batch`.
//!
//! It sees what the UAV senses ([`crate::decentral::Sensing`]): neighbours and
//! obstacles within the sensing range only, with the sensing noise of this step (the
//! same draws the potential's measurements use), and under
//! `communication.sgc = "consensus"` the reference formed from its own SGC estimate.

use super::simulator::Simulator;
use crate::decentral::{normals, Stream};
use crate::guidance::{Command, Guidance};
use crate::obstacles::P2;

/// What each observation holds, and the scales that make it O(1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserveSpec {
    /// Nearest neighbours listed (padded with zeros when fewer are left).
    pub neighbours: usize,
    /// Nearest obstacles listed (padded with zeros when fewer are present).
    pub obstacles: usize,
    /// Positions are divided by this, ft.
    pub pos_scale: f64,
    /// Velocities are divided by this, ft/s.
    pub vel_scale: f64,
}

/// Every observed value is clamped to ±this (scaled units): a Box space needs finite
/// bounds, and 10⁴ × `pos_scale` is beyond any battlefield.
pub const OBS_BOUND: f64 = 1e4;

fn put(out: &mut [f32], vals: &[f64]) {
    for (o, x) in out.iter_mut().zip(vals) {
        *o = x.clamp(-OBS_BOUND, OBS_BOUND) as f32;
    }
}

/// Floats before the neighbours: velocity (2), cos ψ and sin ψ (2), speed (1), the
/// reference position relative to the UAV (2) and the reference velocity (2).
pub const OWN_DIM: usize = 9;
/// Floats per neighbour: relative position (2), relative velocity (2), present (1).
pub const NEIGHBOUR_DIM: usize = 5;
/// Floats per obstacle: the nearest point of its own shape, relative (2), present (1).
pub const OBSTACLE_DIM: usize = 3;

impl ObserveSpec {
    /// Floats per UAV.
    pub fn dim(&self) -> usize {
        OWN_DIM + NEIGHBOUR_DIM * self.neighbours + OBSTACLE_DIM * self.obstacles
    }
}

/// The SGC (eq. 8) of the active UAVs and its velocity, summed in index order and
/// scaled by 1/n exactly as the control law forms them; `None` when none is left.
pub fn sgc(sim: &Simulator) -> Option<(P2, P2)> {
    sim.swarm().sgc()
}

/// The reference of eq. (9) now, formed from the current SGC (not the last step's).
pub fn reference(sim: &Simulator) -> Option<Command> {
    let (x, v) = sgc(sim)?;
    Some(reference_at(sim, x, v))
}

/// [`reference`] for the SGC `x` moving at `v` (what [`sgc`] gives now).
pub fn reference_at(sim: &Simulator, x: P2, v: P2) -> Command {
    let m = sim.mission();
    m.guidance().command(m.local_time(sim.time()), x, v)
}

/// UAV `i`'s own reference under consensus: formed from its own SGC estimate (as of
/// its last update); `None` with exact information, or before its first estimate.
fn own_reference(sim: &Simulator, i: usize) -> Option<Command> {
    let c = sim.comms();
    if !c.consensus() {
        return None;
    }
    let e = c.estimates[i];
    if !e.iter().all(|v| v.is_finite()) {
        return None;
    }
    let m = sim.mission();
    Some(
        m.guidance()
            .command(m.local_time(sim.time()), [e[0], e[1]], [e[2], e[3]]),
    )
}

/// How far UAV `i` has come along the mission, ft: the arc length of the path point
/// nearest to it (path guidance), minus its distance to the goal (goal guidance), or
/// its position along the constant command (constant guidance; 0 if that is zero).
pub fn progress(sim: &Simulator, i: usize) -> f64 {
    let a = &sim.agents()[i];
    match sim.mission().guidance() {
        Guidance::Path { path, .. } => path.nearest([a.x, a.y]),
        Guidance::Goal { goal, .. } => -(goal[0] - a.x).hypot(goal[1] - a.y),
        Guidance::Constant { v, .. } => {
            let s = v[0].hypot(v[1]);
            if s > 0.0 {
                (a.x * v[0] + a.y * v[1]) / s
            } else {
                0.0
            }
        }
    }
}

/// The distance from UAV `i` to the nearest other UAV in the swarm, ft (true
/// positions; infinite when none is left).
pub fn nearest_uav(sim: &Simulator, i: usize) -> f64 {
    let ags = sim.agents();
    let me = &ags[i];
    let mut d2 = f64::INFINITY;
    for (j, a) in ags.iter().enumerate() {
        if j != i && sim.active()[j] {
            d2 = d2.min((a.x - me.x).powi(2) + (a.y - me.y).powi(2));
        }
    }
    d2.sqrt()
}

/// UAV `i`'s signed distance to the nearest present obstacle where it is now, ft
/// (negative inside; its true position; infinite when none is present).
pub fn clearance(sim: &Simulator, i: usize) -> f64 {
    let a = &sim.agents()[i];
    let t = sim.time();
    let mut best = f64::INFINITY;
    for o in sim.world().obstacles.iter().filter(|o| o.present()) {
        let off = o.offset(t);
        best = best.min(o.spec.shape.signed_distance([a.x - off[0], a.y - off[1]]));
    }
    best
}

/// Writes the observation of every UAV into `out` (N × `spec.dim()`), zeros for a
/// failed one.
pub fn observe(sim: &Simulator, spec: &ObserveSpec, out: &mut [f32]) {
    observe_rows(sim, spec, out, false);
}

/// [`observe`] into rows of `spec.dim() + 1` floats when `flagged`: the last one says
/// whether the UAV is still in the swarm (1 or 0), as the environments' observations
/// have it, so no copy is needed to append it.
pub fn observe_rows(sim: &Simulator, spec: &ObserveSpec, out: &mut [f32], flagged: bool) {
    let d = spec.dim();
    let stride = d + flagged as usize;
    debug_assert_eq!(out.len(), sim.agents().len() * stride);
    out.fill(0.0);
    let cmd = reference(sim);
    // The sort lists live per thread: an environment observes every copy every step.
    SCRATCH.with(|cell| {
        let (scratch, pts) = &mut *cell.borrow_mut();
        for (i, row) in out.chunks_exact_mut(stride).enumerate() {
            if !sim.active()[i] {
                continue;
            }
            let (row, flag) = row.split_at_mut(d);
            if let Some(f) = flag.first_mut() {
                *f = 1.0;
            }
            let (own, rest) = row.split_at_mut(OWN_DIM);
            let mine = own_reference(sim, i);
            own_state(sim, spec, i, mine.as_ref().or(cmd.as_ref()), own);
            let (nb, ob) = rest.split_at_mut(NEIGHBOUR_DIM * spec.neighbours);
            neighbours(sim, spec, i, nb, scratch);
            obstacles(sim, spec, i, ob, scratch, pts);
        }
    });
}

/// The (distance, index) list and the nearest points [`observe_rows`] sorts.
type Lists = (Vec<(f64, usize)>, Vec<P2>);

thread_local! {
    static SCRATCH: std::cell::RefCell<Lists> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

fn own_state(
    sim: &Simulator,
    spec: &ObserveSpec,
    i: usize,
    cmd: Option<&Command>,
    out: &mut [f32],
) {
    let a = &sim.agents()[i];
    let (s, c) = sim.swarm().heading_trig(i);
    let v = a.velocity_rotated((s, c));
    let (ps, vs) = (spec.pos_scale, spec.vel_scale);
    let (r, rv) = cmd.map_or(([a.x, a.y], [0.0; 2]), |c| (c.p_ref, c.v));
    let vals = [
        v[0] / vs,
        v[1] / vs,
        c,
        s,
        a.v / vs,
        (r[0] - a.x) / ps,
        (r[1] - a.y) / ps,
        rv[0] / vs,
        rv[1] / vs,
    ];
    put(out, &vals);
}

/// The `k` nearest active neighbours of UAV `i`, nearest first (ties: lower index).
/// The `k` nearest of `by` (distance, index), nearest first: selected in O(len), then
/// only those sorted. The order is total, so they are the full sort's first `k`.
fn nearest_first(by: &mut Vec<(f64, usize)>, k: usize) {
    let cmp = |p: &(f64, usize), q: &(f64, usize)| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1));
    if k < by.len() {
        by.select_nth_unstable_by(k, cmp);
        by.truncate(k);
    }
    by.sort_by(cmp);
}

fn neighbours(
    sim: &Simulator,
    spec: &ObserveSpec,
    i: usize,
    out: &mut [f32],
    by: &mut Vec<(f64, usize)>,
) {
    if spec.neighbours == 0 {
        return;
    }
    let ags = sim.agents();
    let me = &ags[i];
    let p = sim.perception();
    let s = p.sensing;
    let r2 = s.range * s.range;
    by.clear();
    for (j, a) in ags.iter().enumerate() {
        let d2 = (a.x - me.x).powi(2) + (a.y - me.y).powi(2);
        if j != i && sim.active()[j] && d2 <= r2 {
            by.push((d2, j));
        }
    }
    nearest_first(by, spec.neighbours);
    let (ps, vs) = (spec.pos_scale, spec.vel_scale);
    let mv = sim.swarm().velocity_of(i);
    let k = sim.steps_taken();
    for (slot, &(_, j)) in out.chunks_exact_mut(NEIGHBOUR_DIM).zip(by.iter()) {
        let a = &ags[j];
        let v = sim.swarm().velocity_of(j);
        let mut vals = [a.x - me.x, a.y - me.y, v[0] - mv[0], v[1] - mv[1], 1.0];
        let (i, j) = (i as u64, j as u64);
        if s.position_noise > 0.0 {
            let n: P2 = normals(s.position_noise, p.seed, Stream::UavPosition, k, i, j);
            (vals[0], vals[1]) = (vals[0] + n[0], vals[1] + n[1]);
        }
        if s.velocity_noise > 0.0 {
            let n: P2 = normals(s.velocity_noise, p.seed, Stream::UavVelocity, k, i, j);
            (vals[2], vals[3]) = (vals[2] + n[0], vals[3] + n[1]);
        }
        vals[0] /= ps;
        vals[1] /= ps;
        vals[2] /= vs;
        vals[3] /= vs;
        put(slot, &vals);
    }
}

/// The nearest points of the `m` nearest present obstacles (their own shapes, where
/// they are now), nearest first (ties: lower index).
fn obstacles(
    sim: &Simulator,
    spec: &ObserveSpec,
    i: usize,
    out: &mut [f32],
    by: &mut Vec<(f64, usize)>,
    pts: &mut Vec<P2>,
) {
    if spec.obstacles == 0 {
        return;
    }
    let a = &sim.agents()[i];
    let t = sim.time();
    // Where the UAV measures itself against the obstacles (the sensing stage's draws).
    let p = sim.perception();
    let s = p.sensing;
    let k = sim.steps_taken();
    let mut own = [a.x, a.y];
    if s.position_noise > 0.0 {
        let n: P2 = normals(s.position_noise, p.seed, Stream::Obstacle, k, i as u64, 0);
        own = [own[0] + n[0], own[1] + n[1]];
    }
    let gps = sim.comms().zones.gps_noise([a.x, a.y], t);
    if gps > 0.0 {
        let n: P2 = normals(gps, p.seed, Stream::Gps, k, i as u64, 0);
        own = [own[0] + n[0], own[1] + n[1]];
    }
    pts.clear();
    by.clear();
    for o in sim.world().obstacles.iter().filter(|o| o.present()) {
        let off = o.offset(t);
        let pr = o.spec.shape.project([own[0] - off[0], own[1] - off[1]]);
        let q = [pr.closest[0] + off[0], pr.closest[1] + off[1]];
        let d = if pr.inside { 0.0 } else { pr.distance };
        if d <= s.range {
            by.push((d, pts.len()));
            pts.push(q);
        }
    }
    nearest_first(by, spec.obstacles);
    let ps = spec.pos_scale;
    for (slot, &(_, k)) in out.chunks_exact_mut(OBSTACLE_DIM).zip(by.iter()) {
        let q = pts[k];
        let vals = [(q[0] - own[0]) / ps, (q[1] - own[1]) / ps, 1.0];
        put(slot, &vals);
    }
}
