//! The environment layer in plain Rust: observations against brute force and the
//! circle's exact nearest point, and an episode's collisions, penalties and endings.

// Fixtures in an integration test may unwrap: a failure here is a failed test.
#![allow(clippy::unwrap_used)]

use swarmsmc::dynamics::Uncertainty;
use swarmsmc::guidance::Guidance;
use swarmsmc::obstacles::P2;
use swarmsmc::sim::{
    observe, Ending, Episode, ObserveSpec, RewardWeights, SimConfig, Simulator, StepOut,
};

mod common;
use common::circle;

/// UAVs at `positions` on a rounded two-leg path past two circles; a frame per 10 s.
fn config(positions: Vec<P2>, duration: f64) -> SimConfig {
    let legs = [[0.0, 0.0], [6000.0, 0.0], [6000.0, 6000.0]];
    let mut c = common::point_mass(positions, &legs, 1500.0, duration);
    c.record_every = 1000;
    c.uncertainty = Uncertainty::default();
    c.collision_distance = 5.0;
    c.obstacles = vec![
        circle([3000.0, 700.0], 300.0, [0.0, 0.0]),
        circle([-2000.0, -900.0], 500.0, [0.0, 0.0]),
    ];
    c
}

const SPEC: ObserveSpec = ObserveSpec {
    neighbours: 4,
    obstacles: 3,
    pos_scale: 1.0,
    vel_scale: 1.0,
};

fn four() -> Vec<P2> {
    vec![[0.0, 0.0], [130.0, 40.0], [-70.0, 90.0], [20.0, -300.0]]
}

#[test]
fn neighbours_are_the_nearest_first_and_pad_with_zeros() {
    let mut sim = Simulator::new(config(four(), 10.0)).unwrap();
    sim.step(3).unwrap();
    sim.fail(2).unwrap();
    let d = SPEC.dim();
    let mut out = vec![0f32; 4 * d];
    observe(&sim, &SPEC, &mut out);
    let a = sim.agents();
    for i in [0, 1, 3] {
        // Brute force: the other active UAVs by distance.
        let mut by: Vec<(f64, usize)> = [0, 1, 3]
            .into_iter()
            .filter(|&j| j != i)
            .map(|j| ((a[j].x - a[i].x).hypot(a[j].y - a[i].y), j))
            .collect();
        by.sort_by(|p, q| p.0.total_cmp(&q.0));
        let row = &out[i * d..(i + 1) * d];
        for (slot, &(_, j)) in by.iter().enumerate() {
            let nb = &row[9 + 5 * slot..9 + 5 * slot + 5];
            assert!((nb[0] as f64 - (a[j].x - a[i].x)).abs() < 1e-3);
            assert!((nb[1] as f64 - (a[j].y - a[i].y)).abs() < 1e-3);
            assert_eq!(nb[4], 1.0);
        }
        // Two neighbours left of four slots: the last two are zeros.
        assert!(row[9 + 10..9 + 20].iter().all(|&x| x == 0.0));
    }
    // The failed UAV observes nothing.
    assert!(out[2 * d..3 * d].iter().all(|&x| x == 0.0));
}

#[test]
fn obstacle_slots_hold_the_circles_nearest_points_nearest_first() {
    let sim = Simulator::new(config(four(), 10.0)).unwrap();
    let d = SPEC.dim();
    let mut out = vec![0f32; 4 * d];
    observe(&sim, &SPEC, &mut out);
    for (i, a) in sim.agents().iter().enumerate() {
        let exact = |c: P2, r: f64| {
            let (dx, dy) = (a.x - c[0], a.y - c[1]);
            let l = dx.hypot(dy);
            ([c[0] + r * dx / l - a.x, c[1] + r * dy / l - a.y], l - r)
        };
        let mut both = [
            exact([3000.0, 700.0], 300.0),
            exact([-2000.0, -900.0], 500.0),
        ];
        both.sort_by(|p, q| p.1.total_cmp(&q.1));
        let ob = &out[i * d + 9 + 20..(i + 1) * d];
        for (slot, (p, _)) in both.iter().enumerate() {
            assert!(
                (ob[3 * slot] as f64 - p[0]).abs() < 1e-2,
                "UAV {i} slot {slot}"
            );
            assert!((ob[3 * slot + 1] as f64 - p[1]).abs() < 1e-2);
            assert_eq!(ob[3 * slot + 2], 1.0);
        }
        // Two obstacles, three slots.
        assert_eq!(&ob[6..9], &[0.0, 0.0, 0.0]);
    }
}

/// The former reward's three weights; every other term 0.
fn weights(progress: f64, collision: f64, danger: f64) -> RewardWeights {
    let mut w = [0.0; RewardWeights::N];
    for (k, name) in RewardWeights::TERMS.iter().enumerate() {
        w[k] = match *name {
            "progress" => progress,
            "collision" => collision,
            "danger" => danger,
            _ => 0.0,
        };
    }
    RewardWeights {
        w,
        spacing: 100.0,
        clearance: 100.0,
        accel_scale: 100.0,
    }
}

fn step(ep: &mut Episode, accel: &[P2], w: &RewardWeights) -> (Vec<f64>, Vec<bool>, Vec<bool>) {
    let n = accel.len();
    let (mut r, mut t, mut c) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut terms = vec![0.0; n * RewardWeights::N];
    let out = StepOut {
        reward: &mut r,
        terminated: &mut t,
        collided: &mut c,
        terms: &mut terms,
    };
    ep.step(accel, 10, w, out).unwrap();
    (r, t, c)
}

#[test]
fn colliders_terminate_once_with_the_penalty_and_leave_the_swarm() {
    let cfg = config(vec![[0.0, 0.0], [300.0, 0.0], [0.0, 900.0]], 20.0);
    let mut ep = Episode::new(Simulator::new(cfg).unwrap());
    let w = weights(0.0, 10.0, 0.0);
    let mut hits = vec![0; 3];
    let mut total = [0.0; 3];
    for _ in 0..100 {
        let a = ep.sim.agents();
        let (dx, dy) = (a[1].x - a[0].x, a[1].y - a[0].y);
        let l = dx.hypot(dy).max(1e-9);
        let u = [100.0 * dx / l, 100.0 * dy / l];
        let (r, t, c) = step(&mut ep, &[u, [-u[0], -u[1]], [0.0, 0.0]], &w);
        for i in 0..3 {
            total[i] += r[i];
            hits[i] += c[i] as u32;
            assert_eq!(t[i], c[i], "terminated exactly when collided");
        }
    }
    assert_eq!(hits, vec![1, 1, 0]);
    assert_eq!(total, [-10.0, -10.0, 0.0]);
    assert_eq!(ep.sim.active(), &[false, false, true]);
    assert_eq!(ep.ending(), Ending::Running);
}

#[test]
fn the_episode_truncates_at_the_duration_and_rewards_progress_along_the_path() {
    let cfg = config(four(), 1.0);
    let path = match &cfg.guidance {
        Guidance::Path { path, .. } => path.clone(),
        _ => unreachable!(),
    };
    let mut ep = Episode::new(Simulator::new(cfg).unwrap());
    let s0: Vec<f64> = ep
        .sim
        .agents()
        .iter()
        .map(|a| path.nearest([a.x, a.y]))
        .collect();
    let w = weights(1.0, 0.0, 0.0);
    let mut total = [0.0; 4];
    let mut decisions = 0;
    while ep.ending() == Ending::Running {
        let (r, _, _) = step(&mut ep, &[[0.0, 0.0]; 4], &w);
        for i in 0..4 {
            total[i] += r[i];
        }
        decisions += 1;
    }
    assert_eq!(ep.ending(), Ending::Truncated);
    assert_eq!(decisions, 10, "1 s of decisions of 0.1 s, none empty");
    for (i, (a, x0)) in ep.sim.agents().iter().zip(four()).enumerate() {
        let gained = path.nearest([a.x, a.y]) - s0[i];
        assert!((total[i] - gained).abs() < 1e-9);
        // On the first leg (the x axis from 0) the arc length is x clamped at 0.
        let exact = a.x.max(0.0) - x0[0].max(0.0);
        assert!(
            (gained - exact).abs() < 1e-6,
            "UAV {i}: {gained} vs {exact}"
        );
        assert!(a.x - x0[0] > 190.0, "UAV {i} held about 200 ft/s for 1 s");
    }
}

#[test]
fn reaching_the_goal_terminates_without_an_empty_decision() {
    // A tolerance that the SGC crosses a few seconds in.
    let mut cfg = config(four(), 60.0);
    let d0 = (6000.0f64 - 20.0).hypot(6000.0 + 42.5);
    cfg.goal_tolerance = d0 - 500.0;
    let mut ep = Episode::new(Simulator::new(cfg).unwrap());
    let w = weights(1.0, 10.0, 0.0);
    let mut taken = vec![];
    while ep.ending() == Ending::Running {
        let k = ep.sim.steps_taken();
        step(&mut ep, &[[0.0, 0.0]; 4], &w);
        taken.push(ep.sim.steps_taken() - k);
    }
    assert_eq!(ep.ending(), Ending::Terminated);
    // The core stops at the step the SGC is within tolerance, which may be inside the
    // last decision; none is empty and none is longer.
    let (last, full) = taken.split_last().unwrap();
    assert!(full.len() > 5 && full.iter().all(|&k| k == 10), "{taken:?}");
    assert!((1..=10).contains(last), "{taken:?}");
    let goal = ep
        .sim
        .events()
        .iter()
        .filter(|e| e.kind == swarmsmc::sim::EventKind::Goal);
    assert_eq!(goal.count(), 1);
}

/// Guards `Simulator::as_environment_copy` (what every environment copy runs with):
/// UAVs commanded straight through two circles and past a third open and close the
/// same collision episodes, at the same steps with the same depths, as a run that keeps
/// Table 1; the skipped run's obstacle minima read NaN, not a number it did not keep.
#[test]
fn skipping_the_obstacle_minima_keeps_every_collision_episode() {
    let mut cfg = config(vec![[0.0, 0.0], [0.0, 150.0], [0.0, -400.0]], 30.0);
    cfg.obstacles = vec![
        circle([1500.0, 0.0], 200.0, [0.0, 0.0]),
        circle([3200.0, 150.0], 120.0, [0.0, 0.0]),
        circle([2500.0, -700.0], 250.0, [0.0, 0.0]),
    ];
    let mut kept = Simulator::new(cfg).unwrap();
    let mut skipped = kept.clone();
    skipped.as_environment_copy();
    for sim in [&mut kept, &mut skipped] {
        for i in 0..3 {
            let accel = [0.0, if i == 2 { 4.0 } else { 0.0 }];
            sim.apply(swarmsmc::sim::Change::Command { agent: i, accel }, "test")
                .unwrap();
        }
        sim.step(3000).unwrap();
    }
    let episodes = |s: &Simulator| -> Vec<(u64, Option<usize>, Vec<u64>)> {
        let hits = s
            .events()
            .iter()
            .filter(|e| e.kind == swarmsmc::sim::EventKind::Collision);
        hits.map(|e| {
            (
                e.t.to_bits(),
                e.agent,
                e.data.iter().map(|v| v.to_bits()).collect(),
            )
        })
        .collect()
    };
    let (a, b) = (episodes(&kept), episodes(&skipped));
    assert!(a.len() >= 3, "the test must fly through obstacles: {a:?}");
    assert_eq!(a, b);
    let (mk, ms) = (kept.min_distances(), skipped.min_distances());
    assert!(mk.known_obstacle.iter().all(|d| d.is_finite()));
    assert!(ms.known_obstacle.iter().all(|d| d.is_nan()));
    assert_eq!(mk.inter_uav, ms.inter_uav);
    assert_eq!(kept.agents(), skipped.agents());
}
