//! What a 3-D run measures at every integration step (not only at the recorded frames):
//! Table 1's minima, collisions and near misses, the hard limits, the sliding layer.

use crate::dynamics::Limits3;
use crate::obstacles3d::P3;
use crate::space::{norm, sub};

/// Something that happened in a 3-D run.
#[derive(Debug, Clone, PartialEq)]
pub struct Event3 {
    /// s.
    pub t: f64,
    /// "collision" (two UAVs), "obstacle" (a UAV inside an obstacle), "goal",
    /// "failure", "popup" (an obstacle appeared).
    pub kind: &'static str,
    /// The UAV (or usize::MAX).
    pub agent: usize,
    /// The other UAV or the obstacle (or usize::MAX).
    pub other: usize,
    /// The distance, ft (NaN where none applies): for a collision, the closest the pair
    /// came while it lasted; inside an obstacle, the deepest signed distance.
    pub value: f64,
    /// When a collision or obstacle episode ended, s (NaN: it lasted to the end).
    pub until: f64,
}

/// Counts of UAV-steps at each hard limit.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LimitCounts3 {
    /// UAV-steps flown.
    pub steps: u64,
    /// |u1| at its limit (a double integrator: ‖u‖ = a_max).
    pub u1: u64,
    /// |u2| at its limit.
    pub u2: u64,
    /// |u3| at its limit.
    pub u3: u64,
    /// V at v_min.
    pub v_min: u64,
    /// V at v_max.
    pub v_max: u64,
    /// γ at either bound.
    pub gamma: u64,
}

/// The trackers.
#[derive(Debug, Clone)]
pub struct Trackers3 {
    n: usize,
    /// Per UAV, the smallest distance to another UAV, ft.
    pub inter_uav: Vec<f64>,
    /// Per UAV, the smallest signed distance to a known obstacle, ft (negative inside).
    pub known_obstacle: Vec<f64>,
    /// Per UAV, the smallest signed distance to a pop-up once it was there, ft.
    pub popup: Vec<f64>,
    /// Events in the order they happened.
    pub events: Vec<Event3>,
    /// Hard limits.
    pub limits: LimitCounts3,
    /// Per UAV, episodes with its nearest neighbour closer than the near-miss distance.
    pub near_episodes: Vec<u64>,
    /// Per UAV, s with its nearest neighbour closer than the near-miss distance.
    pub near_time: Vec<f64>,
    /// Per UAV, Σ‖u‖·dt.
    pub effort: Vec<f64>,
    /// Per UAV, Σ‖Δu‖.
    pub chattering: Vec<f64>,
    /// s with any UAV inside a danger volume.
    pub danger_time: f64,
    /// Per UAV: whether ‖s‖∞ has come within the layer φ.
    pub entered: Vec<bool>,
    /// UAV-steps with ‖s‖∞ > φ after the UAV had entered the layer.
    pub left_layer: u64,
    /// UAV-steps after entering the layer.
    pub in_layer_steps: u64,
    /// Largest ‖s‖∞ after entering the layer.
    pub s_max_after_entry: f64,
    /// When every UAV in the swarm was first within the goal tolerance, s (NaN: never).
    pub all_within_goal_at: f64,
    near: Vec<bool>,
    /// Per UAV, its open collision event (index into `events`), or usize::MAX.
    open_pair: Vec<usize>,
    /// Per (obstacle, UAV), the open "obstacle" event, or usize::MAX.
    inside: Vec<usize>,
    last_u: Vec<Option<[f64; 3]>>,
}

impl Trackers3 {
    /// For `n` UAVs and `m` obstacles.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            inter_uav: vec![f64::INFINITY; n],
            known_obstacle: vec![f64::INFINITY; n],
            popup: vec![f64::INFINITY; n],
            events: Vec::new(),
            limits: LimitCounts3::default(),
            near_episodes: vec![0; n],
            near_time: vec![0.0; n],
            near: vec![false; n],
            effort: vec![0.0; n],
            chattering: vec![0.0; n],
            danger_time: 0.0,
            entered: vec![false; n],
            left_layer: 0,
            in_layer_steps: 0,
            s_max_after_entry: 0.0,
            all_within_goal_at: f64::NAN,
            open_pair: vec![usize::MAX; n],
            inside: vec![usize::MAX; n * m.max(1)],
            last_u: vec![None; n],
        }
    }

    /// Each UAV's nearest neighbour among `ids` at `p`, as the planar trackers count
    /// them: per UAV, the minimum, a "collision" episode while the nearest is closer
    /// than `collide` (the event names it and keeps the closest distance), and
    /// near-miss episodes and time below `near`. `dt` is the step about to be flown.
    pub fn pairs(&mut self, t: f64, dt: f64, ids: &[usize], p: &[P3], collide: f64, near: f64) {
        for &i in ids {
            let (mut best, mut who) = (f64::INFINITY, usize::MAX);
            for &j in ids {
                if j != i {
                    let d = norm(sub(p[i], p[j]));
                    if d < best {
                        (best, who) = (d, j);
                    }
                }
            }
            if who == usize::MAX {
                continue;
            }
            self.inter_uav[i] = self.inter_uav[i].min(best);
            let open = self.open_pair[i];
            if best < collide {
                if open == usize::MAX {
                    self.open_pair[i] = self.events.len();
                    self.events.push(Event3 {
                        t,
                        kind: "collision",
                        agent: i,
                        other: who,
                        value: best,
                        until: f64::NAN,
                    });
                } else {
                    let e = &mut self.events[open];
                    e.value = e.value.min(best);
                }
            } else if open != usize::MAX {
                self.events[open].until = t;
                self.open_pair[i] = usize::MAX;
            }
            let close = best < near;
            if close {
                self.near_episodes[i] += u64::from(!self.near[i]);
                self.near_time[i] += dt;
            }
            self.near[i] = close;
        }
    }

    /// UAV `i`'s signed distance `sd` to obstacle `k` (a pop-up when `popup`): minima
    /// and an "obstacle" event each time it goes inside.
    pub fn obstacle(&mut self, t: f64, i: usize, k: usize, sd: f64, popup: bool) {
        let m = if popup {
            &mut self.popup[i]
        } else {
            &mut self.known_obstacle[i]
        };
        *m = m.min(sd);
        let slot = k * self.n + i;
        if slot >= self.inside.len() {
            self.inside.resize(slot + 1, usize::MAX);
        }
        let open = self.inside[slot];
        if sd < 0.0 {
            if open == usize::MAX {
                self.inside[slot] = self.events.len();
                self.events.push(Event3 {
                    t,
                    kind: "obstacle",
                    agent: i,
                    other: k,
                    value: sd,
                    until: f64::NAN,
                });
            } else {
                let e = &mut self.events[open];
                e.value = e.value.min(sd);
            }
        } else if open != usize::MAX {
            self.events[open].until = t;
            self.inside[slot] = usize::MAX;
        }
    }

    /// UAV `i`'s control `u`, its state `(V, γ)` and sliding variable `s` this step.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        i: usize,
        u: [f64; 3],
        holonomic: bool,
        v: f64,
        gamma: f64,
        s: [f64; 3],
        phi: f64,
        lim: &Limits3,
        dt: f64,
    ) {
        let l = &mut self.limits;
        l.steps += 1;
        let at = |x: f64, m: f64| x.abs() >= m * (1.0 - 1e-9);
        if holonomic {
            l.u1 += at(norm(u), lim.u1_max) as u64;
        } else {
            l.u1 += at(u[0], lim.u1_max) as u64;
            l.u2 += at(u[1], lim.u2_max) as u64;
            l.u3 += at(u[2], lim.u3_max) as u64;
            l.v_min += (v <= lim.v_min * (1.0 + 1e-9)) as u64;
            l.gamma += (gamma <= lim.gamma_min + 1e-9 || gamma >= lim.gamma_max - 1e-9) as u64;
        }
        l.v_max += (v >= lim.v_max * (1.0 - 1e-9)) as u64;
        self.effort[i] += norm(u) * dt;
        if let Some(prev) = self.last_u[i] {
            self.chattering[i] += norm(sub(u, prev));
        }
        self.last_u[i] = Some(u);
        let sm = s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !self.entered[i] && sm <= phi {
            self.entered[i] = true;
        }
        if self.entered[i] {
            self.in_layer_steps += 1;
            self.left_layer += (sm > phi) as u64;
            self.s_max_after_entry = self.s_max_after_entry.max(sm);
        }
    }

    /// UAV `i`'s smallest distance so far to a known obstacle, or to a pop-up.
    pub fn minimum(&self, i: usize, popup: bool) -> f64 {
        if popup {
            self.popup[i]
        } else {
            self.known_obstacle[i]
        }
    }

    /// Whether UAV `i` is inside obstacle `k` now (an episode is open).
    pub fn inside(&self, i: usize, k: usize) -> bool {
        self.inside
            .get(k * self.n + i)
            .is_some_and(|&e| e != usize::MAX)
    }

    /// The smallest distance between two UAVs over the run, ft.
    pub fn closest_pair(&self) -> f64 {
        self.inter_uav.iter().copied().fold(f64::INFINITY, f64::min)
    }
}
