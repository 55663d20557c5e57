//! Criterion bench of the closed loop: `Simulator::step` for point-mass UAVs under the
//! "equivalent" sliding-mode law (sat, φ = 5 ft/s, ε = 20 ft/s²), RK4, dt = 0.01 s,
//! flying a straight path at 200 ft/s with spacing δ = 100 ft (c1 = 0.01, c3 = 2000).
//! Cases: N = 6 with 20 circles beside the path, N = 50 and N = 200 without obstacles.
//! Each iteration steps a fresh copy of the same initial simulator (the copy is not
//! timed); the throughput is the number of steps, so "elem/s" reads as steps/s.
//! Group `closed_loop_lattice`: the same loop with `swarm.potential = "lattice"`
//! (finite range, cell list) at N = 100, 1000, 10 000 on the 100 ft grid; its
//! throughput is UAV-steps, so "elem/s" reads as UAV-steps/s and should barely move
//! with N (issue 14: the per-UAV cost within 2× across the three).
//!
//! Group `closed_loop_decentralized` (issue 24): N = 200 and 1000 with exact
//! information, a sensing range of 4 δ, and that range with the SGC by consensus.
//!
//! Group `episode` (issue 28): one environment copy's decisions (`hover`-like).
//!
//! `cargo bench --bench closed_loop`

use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::hint::black_box;
use std::time::Duration;
use swarmsmc::control::{Gain, Smc, Switching};
use swarmsmc::dynamics::{Integrator, Limits, Uncertainty};
use swarmsmc::guidance::{Guidance, RoundedPath};
use swarmsmc::obstacles::{Circle, Shape, P2};
use swarmsmc::potential::{Khatib, Lattice, SwarmPotential};
use swarmsmc::sim::{Model, ObstacleSpec, SimConfig, Simulator};

const G: f64 = 32.174;

/// Unwraps a fixture: a bench cannot run without it, so a failure aborts the run.
#[allow(clippy::panic)]
fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("bench fixture: {e}"),
    }
}

/// N UAVs on a 100 ft grid around the origin, heading +x; `circles` as (x, y, r).
fn config(n: usize, circles: &[(f64, f64, f64)]) -> SimConfig {
    let cols = (n as f64).sqrt().ceil() as usize;
    let mut pos: Vec<P2> = (0..n)
        .map(|i| [(i % cols) as f64 * 100.0, (i / cols) as f64 * 100.0])
        .collect();
    let c = [
        pos.iter().map(|p| p[0]).sum::<f64>() / n as f64,
        pos.iter().map(|p| p[1]).sum::<f64>() / n as f64,
    ];
    for p in &mut pos {
        p[0] -= c[0];
        p[1] -= c[1];
    }
    let path = ok(RoundedPath::new(&[[0.0, 0.0], [200_000.0, 0.0]], 800.0));
    let obstacles = circles
        .iter()
        .map(|&(x, y, r)| ObstacleSpec {
            shape: Shape::Circle(ok(Circle::new([x, y], r))),
            khatib: ok(Khatib::new(1e8, 400.0)),
            appear_at: None,
            detect_range: None,
            reshape: false,
            velocity: [0.0, 0.0],
            disappear_at: None,
            danger: None,
        })
        .collect();
    SimConfig {
        model: Model::PointMass,
        integrator: Integrator::Rk4,
        dt: 0.01,
        duration: 1e4,
        record_every: 1_000_000_000,
        positions: pos,
        speeds: (0..n)
            .map(|i| 200.0 + 10.0 * ((i as f64) * 0.7).sin())
            .collect(),
        headings: (0..n).map(|i| 0.2 * ((i as f64) * 1.3).sin()).collect(),
        potential: ok(SwarmPotential::with_spacing(100.0, 0.01, 2000.0)),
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
        phases: (0..n).map(|i| [0.5 * i as f64, 1.1 * i as f64]).collect(),
        controller: Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        },
        guidance: Guidance::Path {
            path,
            speed: 200.0,
            gain: 0.2,
            max_correction: 50.0,
            ramp: None,
        },
        goal: None,
        goal_tolerance: 500.0,
        obstacles,
        failures: vec![],
        collision_distance: 1.0,
        near_miss_distance: 25.0,
        changes: vec![],
        seed: 0,
        sensing: Default::default(),
        communication: Default::default(),
        zones: vec![],
        safety: swarmsmc::safety::Safety::none(30.0),
    }
}

/// 20 circles alternating on both sides of the first 1600 ft of the path: the swarm
/// passes within ρ0 of all of them during the first 1000 steps.
fn twenty_circles() -> Vec<(f64, f64, f64)> {
    (0..10)
        .flat_map(|k| {
            let x = 300.0 + 150.0 * k as f64;
            [
                (x, 380.0 + 20.0 * (k % 3) as f64, 60.0),
                (x + 75.0, -380.0 - 20.0 * (k % 2) as f64, 60.0),
            ]
        })
        .collect()
}

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sampling_mode(SamplingMode::Flat);
    // (name, N, circles, steps per iteration)
    let cases = [
        ("n6_20circles", 6, twenty_circles(), 1000u64),
        ("n50", 50, vec![], 200),
        ("n200", 200, vec![], 50),
    ];
    for (name, n, circles, steps) in cases {
        let sim0 = ok(Simulator::new(config(n, &circles)));
        group.throughput(Throughput::Elements(steps));
        group.bench_with_input(BenchmarkId::new(name, steps), &steps, |b, &steps| {
            b.iter_batched_ref(
                || sim0.clone(),
                |s| black_box(ok(s.step(steps))),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

fn closed_loop_lattice(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_lattice");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sampling_mode(SamplingMode::Flat);
    let lattice = ok(Lattice::with_spacing(100.0));
    // (N, steps per iteration): about 10⁴ UAV-steps each.
    for (n, steps) in [(100usize, 100u64), (1000, 10), (10_000, 1)] {
        let mut cfg = config(n, &[]);
        cfg.potential = SwarmPotential::lattice(lattice.clone(), 0.01, 2000.0);
        let sim0 = ok(Simulator::new(cfg));
        group.throughput(Throughput::Elements(n as u64 * steps));
        group.bench_with_input(BenchmarkId::new("n", n), &steps, |b, &steps| {
            b.iter_batched_ref(
                || sim0.clone(),
                |s| black_box(ok(s.step(steps))),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

/// Issue 24: the same loop at N = 200 and 1000 (Gazi, 100 ft grid) with the paper's
/// exact information, with a sensing range of 4 δ (cell list, O(N)), and with that range
/// and the SGC by consensus over links of 10 δ (latency 0.2 s, loss 20 %). Throughput:
/// UAV-steps.
fn closed_loop_decentralized(c: &mut Criterion) {
    use swarmsmc::decentral::{Communication, Sensing, SgcMode};
    let mut group = c.benchmark_group("closed_loop_decentralized");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sampling_mode(SamplingMode::Flat);
    let sensing = Sensing {
        range: 400.0,
        ..Sensing::EXACT
    };
    let comm = Communication {
        sgc: SgcMode::Consensus,
        range: 1000.0,
        latency: 0.2,
        loss: 0.2,
        ..Communication::default()
    };
    for (n, steps) in [(200usize, 20u64), (1000, 4)] {
        for (name, s, k) in [
            ("exact", Sensing::EXACT, Communication::default()),
            ("sensing", sensing, Communication::default()),
            ("sensing_consensus", sensing, comm),
        ] {
            let mut cfg = config(n, &[]);
            (cfg.sensing, cfg.communication) = (s, k);
            let sim0 = ok(Simulator::new(cfg));
            group.throughput(Throughput::Elements(n as u64 * steps));
            group.bench_with_input(BenchmarkId::new(name, n), &steps, |b, &steps| {
                b.iter_batched_ref(
                    || sim0.clone(),
                    |s| black_box(ok(s.step(steps))),
                    BatchSize::PerIteration,
                )
            });
        }
    }
    group.finish();
}

/// Issue 25: the safety filter's cost, side by side with the same loop without it:
/// N = 6 with 20 circles (the swarm passes within ρ0 of all of them), and N = 200 and
/// 1000 with a sensing range of 4 δ (each UAV filters against what it senses: O(N)
/// through the cell list). Throughput: UAV-steps.
fn closed_loop_safety(c: &mut Criterion) {
    use swarmsmc::decentral::Sensing;
    use swarmsmc::safety::{Filter, Safety};
    let mut group = c.benchmark_group("closed_loop_safety");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sampling_mode(SamplingMode::Flat);
    let cbf = Safety {
        filter: Filter::Cbf,
        ..Safety::none(25.0)
    };
    let sensing = Sensing {
        range: 400.0,
        ..Sensing::EXACT
    };
    let cases = [
        (
            "n6_20circles",
            6usize,
            twenty_circles(),
            Sensing::EXACT,
            1000u64,
        ),
        ("n200_sensing", 200, vec![], sensing, 20),
        ("n1000_sensing", 1000, vec![], sensing, 4),
    ];
    for (name, n, circles, s, steps) in cases {
        for (filter, safety) in [("none", Safety::none(25.0)), ("cbf", cbf)] {
            let mut cfg = config(n, &circles);
            (cfg.sensing, cfg.safety) = (s, safety);
            let sim0 = ok(Simulator::new(cfg));
            group.throughput(Throughput::Elements(n as u64 * steps));
            let id = BenchmarkId::new(format!("{name}_{filter}"), steps);
            group.bench_with_input(id, &steps, |b, &steps| {
                b.iter_batched_ref(
                    || sim0.clone(),
                    |s| black_box(ok(s.step(steps))),
                    BatchSize::PerIteration,
                )
            });
        }
    }
    group.finish();
}

/// Group `episode` (issue 28): an environment copy's decision, the hot path of
/// `SwarmVectorEnv` on `hover`: 6 double integrators (‖u‖ ≤ 0.5 g, ‖ẋ‖ ≤ 50 ft/s), all
/// under outside command, 3 circles far off, 10 core steps per decision, rewards and
/// terminations formed; the actions cycle through a fixed seeded list. Throughput:
/// decisions, so "elem/s" reads as env steps/s of one copy.
fn episode(c: &mut Criterion) {
    use swarmsmc::sim::{Episode, RewardWeights, StepOut};
    let mut group = c.benchmark_group("episode");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sampling_mode(SamplingMode::Flat);
    let mut cfg = config(
        6,
        &[
            (4000.0, 900.0, 500.0),
            (11000.0, 4500.0, 600.0),
            (16000.0, 7000.0, 600.0),
        ],
    );
    cfg.model = Model::DoubleIntegrator;
    cfg.limits = Limits {
        v_min: 0.0,
        v_max: 50.0,
        u1_max: 0.5 * G,
        u2_max: 0.5 * G,
    };
    cfg.speeds = vec![0.0; 6];
    cfg.controller.epsilon = 4.0;
    cfg.controller.switching = Switching::Sat(2.0);
    let ep0 = Episode::new(ok(Simulator::new(cfg)));
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut unit = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let actions: Vec<Vec<P2>> = (0..64)
        .map(|_| {
            (0..6)
                .map(|_| [unit() * 0.5 * G, unit() * 0.5 * G])
                .collect()
        })
        .collect();
    let w = RewardWeights {
        w: [1.0; RewardWeights::N],
        spacing: 100.0,
        clearance: 400.0,
        accel_scale: 0.5 * G,
    };
    let decisions = 100u64;
    group.throughput(Throughput::Elements(decisions));
    group.bench_function(BenchmarkId::new("hover_n6", decisions), |b| {
        b.iter_batched_ref(
            || ep0.clone(),
            |ep| {
                let (mut r, mut te, mut co) = ([0.0; 6], [false; 6], [false; 6]);
                let mut terms = [0.0; 6 * RewardWeights::N];
                for d in 0..decisions as usize {
                    let out = StepOut {
                        reward: &mut r,
                        terminated: &mut te,
                        collided: &mut co,
                        terms: &mut terms,
                    };
                    ok(ep.step(&actions[d % actions.len()], 10, &w, out));
                }
                black_box(r)
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(
    benches,
    closed_loop,
    episode,
    closed_loop_lattice,
    closed_loop_decentralized,
    closed_loop_safety
);
criterion_main!(benches);
