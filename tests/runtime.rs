//! Changes in flight through the plain Rust API (issue 13): every kind of change,
//! scheduled in the configuration or applied between steps at the same step, gives the
//! same bits; and a snapshot's last frame is the frame the run records at that step.

// Fixtures in an integration test may unwrap: a failure here is a failed test.
#![allow(clippy::unwrap_used)]

use swarmsmc::control::{Gain, Smc, Switching};
use swarmsmc::obstacles::P2;
use swarmsmc::sim::{Change, Event, Recorder, Scheduled, SimConfig, Simulator, Spacing};

mod common;
use common::circle;

/// Four UAVs flying east along a straight path; a circle crossing it at 200 ft/s.
fn config() -> SimConfig {
    let positions: Vec<P2> = (0..4)
        .map(|i| [(i % 2) as f64 * 100.0 - 50.0, (i / 2) as f64 * 100.0 - 50.0])
        .collect();
    let mut c = common::point_mass(positions, &[[0.0, 0.0], [30000.0, 0.0]], 800.0, 20.0);
    c.obstacles = vec![circle([3500.0, -3000.0], 150.0, [0.0, 200.0])];
    c
}

/// Every kind of change, with the step it is due at (whole steps: `at = step·dt`).
fn changes() -> Vec<(u64, Change)> {
    vec![
        (
            300,
            Change::Command {
                agent: 1,
                accel: [0.0, 3.0],
            },
        ),
        (
            400,
            Change::AddObstacle(Box::new(circle([2500.0, 450.0], 100.0, [0.0, -10.0]))),
        ),
        (500, Change::ObstacleVelocity(0, [20.0, 100.0])),
        (600, Change::Release { agent: 1 }),
        (
            700,
            Change::Formation {
                spacing: Spacing::Uniform(140.0),
                blend: 4.0,
            },
        ),
        (900, Change::RemoveObstacle(1)),
        (1000, Change::Failure { agent: 3 }),
        (
            1100,
            Change::Controller(Smc {
                gain: Gain::Equivalent,
                switching: Switching::Tanh(3.0),
                epsilon: 25.0,
            }),
        ),
        (
            1200,
            Change::Route {
                waypoints: vec![[2400.0, 0.0], [6000.0, 3000.0]],
                turn_radius: 800.0,
                goal: [6000.0, 3000.0],
            },
        ),
    ]
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn same_recording(a: &Recorder, b: &Recorder) -> Vec<&'static str> {
    let mut bad = vec![];
    for (name, x, y) in [
        ("t", &a.t, &b.t),
        ("positions", &a.positions, &b.positions),
        ("velocities", &a.velocities, &b.velocities),
        ("speeds", &a.speeds, &b.speeds),
        ("headings", &a.headings, &b.headings),
        ("controls", &a.controls, &b.controls),
        ("sliding", &a.sliding, &b.sliding),
        ("sgc", &a.sgc, &b.sgc),
        ("reference", &a.reference, &b.reference),
    ] {
        if !same_bits(x, y) {
            bad.push(name);
        }
    }
    if a.active != b.active {
        bad.push("active");
    }
    bad
}

fn same_events(a: &[Event], b: &[Event]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.t.to_bits() == y.t.to_bits()
                && x.kind == y.kind
                && x.agent == y.agent
                && same_bits(&x.data, &y.data)
        })
}

#[test]
fn every_change_scheduled_or_applied_at_the_same_step_gives_the_same_bits() {
    let mut cfg = config();
    cfg.changes = changes()
        .into_iter()
        .map(|(k, change)| Scheduled {
            at: k as f64 * cfg.dt,
            change,
        })
        .collect();
    let mut scheduled = Simulator::new(cfg).unwrap();
    scheduled.run().unwrap();

    let mut applied = Simulator::new(config()).unwrap();
    for (k, change) in changes() {
        let now = applied.steps_taken();
        assert_eq!(applied.step(k - now).unwrap(), k - now);
        applied.apply(change, "change").unwrap();
    }
    applied.run().unwrap();

    assert_eq!(
        same_recording(scheduled.recorder(), applied.recorder()),
        Vec::<&str>::new()
    );
    assert!(same_events(scheduled.events(), applied.events()));
    assert_eq!(scheduled.min_distances(), applied.min_distances());
    // Every change left its event (nine changes; the failure and release included).
    assert!(scheduled.events().len() >= 9, "{:?}", scheduled.events());
}

#[test]
fn a_snapshot_ends_with_the_frame_the_run_records_at_that_step() {
    // The circle crosses the path just ahead of the swarm around t = 15 s; stopped at
    // step 1531 (not a recorded step with record_every = 10), the snapshot's last frame
    // must be what the uninterrupted run (every step recorded) records at step 1531.
    let mut whole = Simulator::new(config()).unwrap();
    whole.run().unwrap();
    let k = 1531;
    let mut cfg = config();
    cfg.record_every = 10;
    let mut sim = Simulator::new(cfg).unwrap();
    sim.step(k).unwrap();
    let snap = sim.snapshot().unwrap();
    let r = snap.recorder();
    let w = whole.recorder();
    let n = r.n;
    let last = r.len() - 1;
    let j = k as usize;
    assert_eq!(r.t[last].to_bits(), w.t[j].to_bits());
    let frame = |v: &Vec<f64>, f: usize, width: usize| v[f * width..(f + 1) * width].to_vec();
    // The obstacle pushes here: the test is about a moving obstacle.
    let p = frame(&w.positions, j, 2 * n);
    let c = [3500.0, -3000.0 + 200.0 * w.t[j]];
    let near = (0..n)
        .map(|i| (p[2 * i] - c[0]).hypot(p[2 * i + 1] - c[1]) - 150.0)
        .fold(f64::INFINITY, f64::min);
    assert!(near < 400.0, "nearest UAV {near} ft from the circle");
    assert!(same_bits(
        &frame(&r.positions, last, 2 * n),
        &frame(&w.positions, j, 2 * n)
    ));
    for (name, a, b) in [
        ("controls", &r.controls, &w.controls),
        ("sliding", &r.sliding, &w.sliding),
    ] {
        let (x, y) = (frame(a, last, 2 * n), frame(b, j, 2 * n));
        assert!(same_bits(&x, &y), "{name}: snapshot {x:?} vs run {y:?}");
    }
}
