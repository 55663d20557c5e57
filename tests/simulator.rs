//! Integration tests of the closed loop through the plain Rust API (no Python).

// Fixtures in an integration test may unwrap: a failure here is a failed test.
#![allow(clippy::unwrap_used)]

use swarmsmc::control::{Gain, Smc, Switching};
use swarmsmc::dynamics::{Integrator, Limits, Uncertainty};
use swarmsmc::guidance::{Guidance, RoundedPath};
use swarmsmc::obstacles::{Circle, Shape, P2};
use swarmsmc::potential::{Khatib, SwarmPotential};
use swarmsmc::sim::{EventKind, Model, ObstacleSpec, SimConfig, Simulator};

const G: f64 = 32.174;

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
    let path = RoundedPath::new(&[[0.0, 0.0], [6000.0, 0.0], [6000.0, 6000.0]], 1500.0).unwrap();
    SimConfig {
        model: Model::PointMass,
        integrator: Integrator::Rk4,
        dt: 0.01,
        duration: 120.0,
        record_every: 1,
        positions,
        speeds: vec![200.0; n],
        headings: vec![0.0; n],
        potential: SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap(),
        limits: Limits {
            v_min: 100.0,
            v_max: 300.0,
            u1_max: 1.5 * G,
            u2_max: 3.0 * G,
        },
        uncertainty: Uncertainty {
            amplitude: [0.1, 0.1],
            omega: [0.2, 0.2],
        },
        phases: vec![[0.0, 0.0]; n],
        controller: Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        },
        guidance: Guidance::Path {
            path,
            speed: 200.0,
            gain: 0.1,
            max_correction: 50.0,
        },
        goal: Some([6000.0, 6000.0]),
        goal_tolerance: 300.0,
        obstacles: vec![ObstacleSpec {
            shape: Shape::Circle(Circle::new([3000.0, 700.0], 300.0).unwrap()),
            khatib: Khatib::new(1e9, 400.0).unwrap(),
            appear_at: None,
            detect_range: None,
            reshape: false,
            velocity: [0.0, 0.0],
            disappear_at: None,
            danger: None,
        }],
        failures: vec![],
        collision_distance: 1.0,
        near_miss_distance: 25.0,
        changes: vec![],
    }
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
