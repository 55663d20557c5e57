//! What a run measures at every integration step (not only at the recorded frames):
//! Table 1's minimum distances, collision episodes, near misses, time inside danger
//! areas, time at the hard limits, control effort and chattering.

use super::model::Model;
use super::world::World;
use crate::dynamics::{Limits, PointMass};
use crate::events::{Event, EventKind};
use crate::obstacles::P2;

/// At most this many collision episodes are listed as events; the rest are counted
/// (memory stays bounded however often UAVs touch).
pub const MAX_COLLISION_EVENTS: usize = 10_000;

/// Per obstacle: when each UAV must query it again, and whether it is inside.
#[derive(Debug, Clone)]
struct PerObstacle {
    next_check: Vec<f64>,
    /// The open collision episode of each UAV with this obstacle (index into events).
    open: Vec<Option<usize>>,
    /// UAV is inside the obstacle (with or without a listed episode).
    inside: Vec<bool>,
    /// Some UAV may be inside (so that an obstacle that left is cleared once).
    any_inside: bool,
}

impl PerObstacle {
    fn new(n: usize) -> Self {
        Self {
            next_check: vec![0.0; n],
            open: vec![None; n],
            inside: vec![false; n],
            any_inside: false,
        }
    }
}

/// Counts of steps at the hard limits, over the active UAVs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LimitCounts {
    /// UAV-steps counted.
    pub steps: u64,
    /// |u1| at its limit.
    pub u1: u64,
    /// |u2| at its limit.
    pub u2: u64,
    /// V at V_min.
    pub v_min: u64,
    /// V at V_max.
    pub v_max: u64,
}

/// Everything measured per step.
#[derive(Debug, Clone)]
pub struct Trackers {
    /// Table 1: squared distance to the nearest other UAV, per UAV.
    pub min_uav2: Vec<f64>,
    /// Table 1: signed distance to a known obstacle, per UAV (negative: it was inside
    /// one, and minus the depth it reached).
    pub min_known: Vec<f64>,
    /// Table 1: signed distance to a pop-up threat (its own shape, not its oval), per
    /// UAV (negative: minus the depth reached inside one).
    pub min_popup: Vec<f64>,
    /// Path length flown, per UAV (drives the lazy obstacle queries).
    pub travel: Vec<f64>,
    per_obstacle: Vec<PerObstacle>,
    /// Each UAV's open collision episode with another UAV.
    uav_open: Vec<Option<usize>>,
    uav_close: Vec<bool>,
    /// Collision episodes not listed as events (beyond [`MAX_COLLISION_EVENTS`]).
    pub unlisted_collisions: u64,
    listed_collisions: usize,
    /// Near misses (closer than the near-miss distance), episodes per UAV.
    pub near_episodes: Vec<u64>,
    /// Seconds each UAV spent closer than the near-miss distance to another.
    pub near_time: Vec<f64>,
    near: Vec<bool>,
    in_danger: Vec<bool>,
    /// Seconds each UAV spent inside a danger area.
    pub danger_time: Vec<f64>,
    /// Seconds during which any UAV was inside a danger area.
    pub danger_time_any: f64,
    /// Steps at the hard limits.
    pub limits: LimitCounts,
    /// Σ_k ‖u_i‖·dt, per UAV.
    pub effort: Vec<f64>,
    /// Σ_k ‖u_i(k) − u_i(k−1)‖, per UAV: the chattering index.
    pub chatter: Vec<f64>,
    /// Whether [`Trackers::controls`] runs: false for a learning environment's copies
    /// (nothing reads their limits, effort or chattering, which stay zero).
    pub control_stats: bool,
    /// Whether Table 1's obstacle minima are kept (default true). Without them (a
    /// learning environment's copies, [`crate::sim::Simulator::as_environment_copy`])
    /// a fixed obstacle is queried only once the UAV could have reached it, which is
    /// all the collision episodes need; the minima then read NaN, not a stale number.
    pub obstacle_minima: bool,
    u_prev: Vec<Option<[f64; 2]>>,
}

fn at_limit(v: f64, lim: f64) -> bool {
    v.abs() >= lim * (1.0 - 1e-12)
}

impl Trackers {
    /// Trackers for `n` UAVs and `m` obstacles.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            min_uav2: vec![f64::INFINITY; n],
            min_known: vec![f64::INFINITY; n],
            min_popup: vec![f64::INFINITY; n],
            travel: vec![0.0; n],
            per_obstacle: (0..m).map(|_| PerObstacle::new(n)).collect(),
            uav_open: vec![None; n],
            uav_close: vec![false; n],
            unlisted_collisions: 0,
            listed_collisions: 0,
            near_episodes: vec![0; n],
            near_time: vec![0.0; n],
            near: vec![false; n],
            in_danger: vec![false; n],
            danger_time: vec![0.0; n],
            danger_time_any: 0.0,
            limits: LimitCounts::default(),
            effort: vec![0.0; n],
            chatter: vec![0.0; n],
            u_prev: vec![None; n],
            control_stats: true,
            obstacle_minima: true,
        }
    }

    /// Room for an obstacle added at run time.
    pub fn add_obstacle(&mut self) {
        let n = self.min_uav2.len();
        self.per_obstacle.push(PerObstacle::new(n));
    }

    fn open_episode(&mut self, events: &mut Vec<Event>, ev: Event) -> Option<usize> {
        if self.listed_collisions >= MAX_COLLISION_EVENTS {
            self.unlisted_collisions += 1;
            return None;
        }
        self.listed_collisions += 1;
        events.push(ev);
        Some(events.len() - 1)
    }

    /// Inter-UAV distances of this step: `d2[a]` is the squared distance from UAV
    /// `ids[a]` to its nearest neighbour.
    #[allow(clippy::too_many_arguments)]
    pub fn pairs(
        &mut self,
        t: f64,
        ids: &[usize],
        d2: &[f64],
        collision: f64,
        near_miss: f64,
        events: &mut Vec<Event>,
    ) {
        let (cd2, nd2) = (collision * collision, near_miss * near_miss);
        for (a, &i) in ids.iter().enumerate() {
            let d2 = d2[a];
            self.min_uav2[i] = self.min_uav2[i].min(d2);
            let close = d2 < cd2;
            if close && !self.uav_close[i] {
                let ev = Event::new(
                    t,
                    EventKind::Collision,
                    Some(i),
                    vec![-1.0, d2.sqrt(), f64::NAN],
                );
                self.uav_open[i] = self.open_episode(events, ev);
            } else if close {
                if let Some(e) = self.uav_open[i] {
                    events[e].data[1] = events[e].data[1].min(d2.sqrt());
                }
            } else if let Some(e) = self.uav_open[i].take() {
                events[e].data[2] = t;
            }
            self.uav_close[i] = close;
            let near = d2 < nd2;
            if near && !self.near[i] {
                self.near_episodes[i] += 1;
            }
            self.near[i] = near;
        }
    }

    /// Obstacle distances of this step for the active UAVs, signed (minus the depth
    /// inside). A fixed obstacle is re-queried only once the UAV has travelled far
    /// enough for a new minimum or a collision to be possible (ρ is 1-Lipschitz), and
    /// every step while the UAV is inside it; a moving one every step.
    pub fn obstacles(
        &mut self,
        t: f64,
        ids: &[usize],
        agents: &[PointMass],
        world: &World,
        events: &mut Vec<Event>,
    ) {
        for (k, o) in world.obstacles.iter().enumerate() {
            if !o.present() {
                self.gone(k, t, events);
                continue;
            }
            let moving = o.moves();
            for &i in ids {
                if !moving && self.travel[i] < self.per_obstacle[k].next_check[i] {
                    continue;
                }
                let d = o.signed_distance([agents[i].x, agents[i].y], t);
                self.obstacle(t, i, k, d, o.popup, events);
            }
        }
    }

    /// Obstacle `k` is not there (it left): the episodes inside it end now.
    fn gone(&mut self, k: usize, t: f64, events: &mut [Event]) {
        let po = &mut self.per_obstacle[k];
        if !po.any_inside {
            return;
        }
        for (open, inside) in po.open.iter_mut().zip(po.inside.iter_mut()) {
            if let Some(e) = open.take() {
                events[e].data[2] = t;
            }
            *inside = false;
        }
        po.any_inside = false;
    }

    /// UAV `i` is at signed distance `d` from obstacle `k` (≤ 0: inside, by −d). Table
    /// 1's minimum takes it as it is, so it goes negative with a penetration; an episode
    /// opens at the first step inside and keeps in `data[1]` the most negative `d`
    /// seen while it lasts (the deepest point), closing at the first step outside.
    fn obstacle(
        &mut self,
        t: f64,
        i: usize,
        k: usize,
        d: f64,
        popup: bool,
        events: &mut Vec<Event>,
    ) {
        // Without the minima, only entering matters: as if rec were 0.
        let rec = if !self.obstacle_minima {
            0.0
        } else if popup {
            self.min_popup[i] = self.min_popup[i].min(d);
            self.min_popup[i]
        } else {
            self.min_known[i] = self.min_known[i].min(d);
            self.min_known[i]
        };
        // Outside, a new minimum needs d − rec of travel and entering this obstacle d:
        // the smaller is d − max(rec, 0) (rec ≥ 0 until a UAV has been inside one).
        // Inside, the next step is queried whatever the travel.
        let inside = d <= 0.0;
        let next = if inside {
            self.travel[i]
        } else {
            self.travel[i] + (d - rec.max(0.0)).max(0.0)
        };
        let was = self.per_obstacle[k].inside[i];
        if inside && !was {
            let ev = Event::new(
                t,
                EventKind::Collision,
                Some(i),
                vec![k as f64, d, f64::NAN],
            );
            self.per_obstacle[k].open[i] = self.open_episode(events, ev);
        } else if inside {
            if let Some(e) = self.per_obstacle[k].open[i] {
                events[e].data[1] = events[e].data[1].min(d);
            }
        } else if let Some(e) = self.per_obstacle[k].open[i].take() {
            events[e].data[2] = t;
        }
        let po = &mut self.per_obstacle[k];
        po.inside[i] = inside;
        po.any_inside |= inside;
        po.next_check[i] = next;
    }

    /// Closes UAV `i`'s open episodes (it failed at `t`).
    pub fn close(&mut self, i: usize, t: f64, events: &mut [Event]) {
        if let Some(e) = self.uav_open[i].take() {
            events[e].data[2] = t;
        }
        for po in &mut self.per_obstacle {
            if let Some(e) = po.open[i].take() {
                events[e].data[2] = t;
            }
        }
        self.uav_close[i] = false;
        self.near[i] = false;
        self.in_danger[i] = false;
    }

    /// Which active UAVs are inside a danger area now.
    pub fn danger(&mut self, t: f64, ids: &[usize], agents: &[PointMass], world: &World) {
        for &i in ids {
            self.in_danger[i] = false;
        }
        for o in &world.obstacles {
            let Some(area) = &o.spec.danger else { continue };
            if !o.present() {
                continue;
            }
            let off = o.offset(t);
            for &i in ids {
                let p = [agents[i].x - off[0], agents[i].y - off[1]];
                self.in_danger[i] |= area.contains(p);
            }
        }
    }

    /// The step from the current state is integrated over `dt`: time near another UAV
    /// and inside danger areas accrues (a left Riemann sum, like the integrator's).
    pub fn accrue(&mut self, dt: f64, ids: &[usize]) {
        let mut any = false;
        for &i in ids {
            if self.near[i] {
                self.near_time[i] += dt;
            }
            if self.in_danger[i] {
                self.danger_time[i] += dt;
                any = true;
            }
        }
        if any {
            self.danger_time_any += dt;
        }
    }

    /// Limits, effort and chattering of the controls `u` applied over this step.
    pub fn controls(
        &mut self,
        dt: f64,
        ids: &[usize],
        u: &[P2],
        agents: &[PointMass],
        lim: &Limits,
        model: Model,
    ) {
        for &i in ids {
            let c = &mut self.limits;
            c.steps += 1;
            let ui = u[i];
            let norm = ui[0].hypot(ui[1]);
            match model {
                Model::PointMass => {
                    c.u1 += at_limit(ui[0], lim.u1_max) as u64;
                    c.u2 += at_limit(ui[1], lim.u2_max) as u64;
                }
                // One limit, on ‖u‖: counted as u1's.
                Model::DoubleIntegrator => c.u1 += at_limit(norm, lim.u1_max) as u64,
                Model::Kinematic => {}
            }
            if model.is_second_order() {
                let v = agents[i].v;
                c.v_min += (v <= lim.v_min * (1.0 + 1e-12)) as u64;
                c.v_max += (v >= lim.v_max * (1.0 - 1e-12)) as u64;
            }
            self.effort[i] += norm * dt;
            if let Some(p) = self.u_prev[i] {
                self.chatter[i] += (ui[0] - p[0]).hypot(ui[1] - p[1]);
            }
            self.u_prev[i] = Some(ui);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_episode_keeps_its_deepest_point_and_table_1_goes_negative() {
        // UAV 0 enters known obstacle 0 at t = 1, goes 70 ft deep, comes back out at t = 5.
        let mut tr = Trackers::new(1, 1);
        let mut ev = Vec::new();
        for (t, d) in [
            (0.0, 12.0),
            (1.0, -10.0),
            (2.0, -70.0),
            (3.0, -30.0),
            (4.0, -0.0),
        ] {
            tr.obstacle(t, 0, 0, d, false, &mut ev);
        }
        tr.obstacle(5.0, 0, 0, 3.0, false, &mut ev);
        assert_eq!(ev.len(), 1);
        assert_eq!((ev[0].t, ev[0].agent), (1.0, Some(0)));
        assert_eq!(ev[0].data, vec![0.0, -70.0, 5.0]);
        assert_eq!(tr.min_known[0], -70.0);
        assert_eq!(tr.min_popup[0], f64::INFINITY);
    }

    #[test]
    fn the_skip_counts_from_zero_once_the_minimum_is_negative() {
        // After 70 ft inside obstacle 0 (min −70), obstacle 1 at 100 ft must be queried
        // again after 100 ft of travel, not 170; inside, at the very next step.
        let mut tr = Trackers::new(1, 2);
        let mut ev = Vec::new();
        tr.travel[0] = 50.0;
        tr.obstacle(0.0, 0, 0, -70.0, false, &mut ev);
        assert_eq!(tr.per_obstacle[0].next_check[0], 50.0);
        tr.obstacle(0.0, 0, 1, 100.0, false, &mut ev);
        assert_eq!(tr.per_obstacle[1].next_check[0], 150.0);
        // Before any penetration the skip is the old d − min (a new minimum needs it).
        let mut tr = Trackers::new(1, 2);
        tr.obstacle(0.0, 0, 0, 40.0, false, &mut ev);
        tr.obstacle(0.0, 0, 1, 100.0, false, &mut ev);
        assert_eq!(tr.per_obstacle[1].next_check[0], 60.0);
    }
}
