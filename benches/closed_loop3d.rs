//! Criterion bench of the 3-D closed loop (issue 27): `Simulator3::step` for N = 6
//! point-mass UAVs (x, y, z, V, ψ, γ) under the "equivalent" law (sat, φ = 5 ft/s,
//! ε = 20 ft/s²), RK4, dt = 0.01 s, climbing along a straight route at 200 ft/s with
//! δ = 100 ft, with 20 spheres beside it: the 3-D counterpart of `closed_loop`'s
//! `n6_20circles`. Also N = 50 without obstacles. Throughput: steps.
//!
//! `cargo bench --bench closed_loop3d`

use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::hint::black_box;
use std::time::Duration;
use swarmsmc::control::{Gain, Smc, Switching};
use swarmsmc::dynamics::{Integrator, Limits3, Uncertainty3};
use swarmsmc::guidance::RoundedPath;
use swarmsmc::obstacles3d::Shape3;
use swarmsmc::potential::{Khatib, SwarmPotential};
use swarmsmc::sim3::{Config3, Guidance3, Model3, Obstacle3, Profile, Simulator3};

const G: f64 = 32.174;

#[allow(clippy::panic)]
fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("bench fixture: {e}"),
    }
}

fn config(n: usize, spheres: bool) -> Config3 {
    let side = (n as f64).sqrt().ceil() as usize;
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let (a, b) = ((i % side) as f64, (i / side) as f64);
            [100.0 * a, 100.0 * b, 1000.0 + 30.0 * (i % 2) as f64]
        })
        .collect();
    let obstacles = if spheres {
        (0..10)
            .flat_map(|k| {
                let x = 2000.0 + 3000.0 * k as f64;
                [(x, 420.0), (x + 1500.0, -420.0)]
            })
            .map(|(x, y)| Obstacle3 {
                shape: ok(Shape3::sphere([x, y, 1200.0], 60.0)),
                khatib: ok(Khatib::new(1e9, 400.0)),
                appear_at: None,
                velocity: [0.0; 3],
                reshape: false,
                danger: None,
            })
            .collect()
    } else {
        vec![]
    };
    Config3 {
        dt: 0.01,
        steps: 1_000_000,
        record_every: 10,
        integrator: Integrator::Rk4,
        model: Model3::PointMass,
        speeds: vec![200.0; n],
        headings: vec![0.0; n],
        gammas: vec![0.0; n],
        positions,
        potential: ok(SwarmPotential::with_spacing(100.0, 0.01, 2000.0)),
        limits: Limits3 {
            v_min: 100.0,
            v_max: 300.0,
            u1_max: 1.5 * G,
            u2_max: 3.0 * G,
            u3_max: 2.0 * G,
            gamma_min: -20f64.to_radians(),
            gamma_max: 20f64.to_radians(),
        },
        uncertainty: Uncertainty3 {
            amplitude: [0.1; 3],
            omega: [0.2; 3],
        },
        phases: vec![[0.0; 3]; n],
        controller: Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        },
        guidance: Guidance3::Path {
            path: ok(RoundedPath::new(&[[0.0, 0.0], [1e6, 0.0]], 800.0)),
            profile: ok(Profile::new(
                vec![0.0, 1e6],
                vec![1000.0, 1000.0 + 1e5],
                0.0,
            )),
            speed: 200.0,
            gain: 0.1,
            max_correction: 50.0,
            ramp: None,
        },
        goal: None,
        goal_tolerance: 500.0,
        hover: false,
        obstacles,
        failures: vec![],
        collision_distance: 1.0,
        near_miss_distance: 25.0,
    }
}

fn closed_loop3d(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop3d");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sampling_mode(SamplingMode::Flat);
    for (name, n, spheres, steps) in [("n6_20spheres", 6, true, 1000u64), ("n50", 50, false, 200)] {
        let sim0 = ok(Simulator3::new(config(n, spheres)));
        group.throughput(Throughput::Elements(steps));
        group.bench_with_input(BenchmarkId::new(name, steps), &steps, |b, &steps| {
            b.iter_batched_ref(
                || sim0.clone(),
                |s| black_box(ok(s.step(steps as usize))),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop3d);
criterion_main!(benches);
