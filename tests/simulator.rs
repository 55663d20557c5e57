//! Integration tests of the closed loop through the plain Rust API (no Python).

// Fixtures in an integration test may unwrap: a failure here is a failed test.
#![allow(clippy::unwrap_used)]

use swarmsmc::obstacles::P2;
use swarmsmc::sim::{EventKind, SimConfig, Simulator};

mod common;
use common::G;

/// `n` UAVs on a 100 ft grid, a rounded two-leg path, one circle near the first leg.
fn config(n: usize) -> SimConfig {
    let cols = (n as f64).sqrt().ceil() as usize;
    let positions: Vec<P2> = (0..n)
        .map(|i| {
            [
                (i % cols) as f64 * 100.0 - 150.0,
                (i / cols) as f64 * 100.0 - 50.0,
            ]
        })
        .collect();
    let legs = [[0.0, 0.0], [6000.0, 0.0], [6000.0, 6000.0]];
    let mut c = common::point_mass(positions, &legs, 1500.0, 120.0);
    c.obstacles = vec![common::circle([3000.0, 700.0], 300.0, [0.0, 0.0])];
    c
}

#[test]
fn reaches_the_goal_within_the_limits_and_clear_of_the_obstacle() {
    let mut sim = Simulator::new(config(6)).unwrap();
    sim.run().unwrap();
    assert!(sim.events().iter().any(|e| e.kind == EventKind::Goal));
    assert!(!sim.events().iter().any(|e| e.kind == EventKind::Collision));
    let r = sim.recorder();
    assert!(r
        .controls
        .chunks(2)
        .all(|u| u[0].abs() <= 1.5 * G + 1e-12 && u[1].abs() <= 3.0 * G + 1e-12));
    assert!(r.speeds.iter().all(|&v| (100.0..=300.0).contains(&v)));
    let m = sim.min_distances();
    assert!(m.known_obstacle.iter().all(|&d| d > 0.0));
    // Independent check of Table 1: the minimum over the recorded frames (every step
    // here) of the exact circle distance |p − c| − R.
    let n = r.n;
    for i in 0..n {
        let frames = r
            .positions
            .chunks(2 * n)
            .map(|f| ((f[2 * i] - 3000.0).hypot(f[2 * i + 1] - 700.0) - 300.0).max(0.0));
        let oracle = frames.fold(f64::INFINITY, f64::min);
        assert!(
            (m.known_obstacle[i] - oracle).abs() < 1e-9,
            "UAV {i}: {} vs {oracle}",
            m.known_obstacle[i]
        );
    }
}

#[test]
fn same_configuration_same_bits_for_any_thread_count() {
    let run = |threads: usize| {
        let mut sim = Simulator::new(config(300)).unwrap();
        sim.set_threads(threads);
        sim.step(200).unwrap();
        sim.recorder().positions.clone()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn two_threads_keep_the_bits_of_one_when_uavs_fail() {
    // Guards the fused pair pass's two blocks (64 to 255 UAVs; with two threads the
    // first calls are timed on one thread and on two) through failures: gaps in the
    // active ids, next to the middle one, must change nothing.
    let run = |threads: usize| {
        let mut cfg = config(101);
        cfg.failures = [0, 49, 50, 51, 100]
            .map(|agent| swarmsmc::sim::Failure { agent, at: 0.03 })
            .to_vec();
        let mut sim = Simulator::new(cfg).unwrap();
        sim.set_threads(threads);
        sim.step(120).unwrap();
        let r = sim.recorder();
        (r.positions.clone(), r.speeds.clone(), r.headings.clone())
    };
    let one = run(1);
    assert_eq!(one, run(2));
}

#[test]
fn a_failed_uav_stops_and_the_rest_fly_on() {
    let mut cfg = config(6);
    cfg.failures = vec![swarmsmc::sim::Failure { agent: 2, at: 10.0 }];
    let mut sim = Simulator::new(cfg).unwrap();
    sim.run().unwrap();
    assert!(sim
        .events()
        .iter()
        .any(|e| e.kind == EventKind::Failure && e.agent == Some(2)));
    assert!(sim.events().iter().any(|e| e.kind == EventKind::Goal));
    assert!(!sim.active()[2] && sim.active().iter().filter(|a| **a).count() == 5);
}
