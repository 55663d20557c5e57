//! Criterion bench of the swarm gradient of eq. (6), `SwarmPotential::gradient_into`.
//!
//! States as in shared/perf/ANCHORS.md (c1 = 0.01, c2 = 20, c3 = 1e4): `spread` is N
//! points uniform in a square of side 50·√N·10 ft (a fixed SplitMix64 seed, not numpy's
//! generator), `compact` is that swarm after 300 kinematic steps
//! `x += dt·(v_cmd − ∇J)`, dt = 0.01, v_cmd = (200, 0). The throughput is N(N−1)
//! ordered pairs per call, so criterion's "elem/s" reads as pairs/s: ns per ordered pair
//! is 1e9 / that figure.
//!
//! `feed_forward` times what one feed-forward step asks of eq. (6) at N = 200 (the
//! gradient with each agent's nearest distance, and d/dt ∇J): `two_passes` as two
//! kernel calls, `fused` as the one pair pass of `gradient_and_rate_with`, and
//! `fused_2_threads` as that pass with its second row block on a pool worker.
//!
//! `cargo bench --bench gradient`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;
use swarmsmc::potential::{SwarmPotential, Workspace};

/// Unwraps a fixture: a bench cannot run without it, so a failure aborts the run.
#[allow(clippy::panic)]
fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("bench fixture: {e}"),
    }
}

struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `cargo test --all-targets` runs this binary without `--bench`: criterion then runs
/// each routine once, and a short compaction keeps that quick in a debug build.
fn bench_mode() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn states(pot: &SwarmPotential, n: usize) -> [(&'static str, Vec<f64>, Vec<f64>); 2] {
    let mut rng = SplitMix(12345 + n as u64);
    let side = 50.0 * (n as f64).sqrt() * 10.0;
    let xs: Vec<f64> = (0..n).map(|_| side * rng.next_f64()).collect();
    let ys: Vec<f64> = (0..n).map(|_| side * rng.next_f64()).collect();
    let (mut cx, mut cy) = (xs.clone(), ys.clone());
    let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
    let steps = if bench_mode() { 300 } else { 2 };
    for _ in 0..steps {
        pot.gradient_into(&cx, &cy, &mut gx, &mut gy, None);
        for i in 0..n {
            cx[i] += 0.01 * (200.0 - gx[i]);
            cy[i] -= 0.01 * gy[i];
        }
    }
    [("compact", cx, cy), ("spread", xs, ys)]
}

fn gradient(c: &mut Criterion) {
    let pot = ok(SwarmPotential::new(0.01, 20.0, 1e4));
    let mut group = c.benchmark_group("gradient");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for n in [6usize, 100, 1000] {
        for (state, xs, ys) in states(&pot, n) {
            let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
            group.throughput(Throughput::Elements((n * (n - 1)) as u64));
            group.bench_with_input(BenchmarkId::new(state, n), &n, |b, _| {
                b.iter(|| {
                    pot.gradient_into(black_box(&xs), black_box(&ys), &mut gx, &mut gy, None);
                    black_box((&gx, &gy));
                })
            });
        }
    }
    group.finish();
}

fn feed_forward(c: &mut Criterion) {
    let pot = ok(SwarmPotential::with_spacing(100.0, 0.01, 2000.0));
    let mut group = c.benchmark_group("feed_forward");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let n = 200;
    let [(_, xs, ys), _] = states(&pot, n);
    let vx: Vec<f64> = (0..n).map(|i| 200.0 + (i % 7) as f64).collect();
    let vy: Vec<f64> = (0..n).map(|i| (i % 5) as f64 - 2.0).collect();
    let mut ws = Workspace::default();
    let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
    let (mut rx, mut ry, mut scratch) = (vec![0.0; n], vec![0.0; n], Vec::new());
    group.throughput(Throughput::Elements((n * (n - 1) / 2) as u64));
    group.bench_function(BenchmarkId::new("two_passes", n), |b| {
        b.iter(|| {
            let (x, y) = (black_box(&xs), black_box(&ys));
            pot.gradient_with(x, y, &mut gx, &mut gy, Some(&mut d2), &mut ws, 1);
            pot.gradient_rate_with(x, y, &vx, &vy, &mut rx, &mut ry, &mut scratch);
            black_box((&gx, &rx, &d2));
        })
    });
    group.bench_function(BenchmarkId::new("fused", n), |b| {
        b.iter(|| {
            let (x, y) = (black_box(&xs), black_box(&ys));
            let (g, r) = ((&mut gx[..], &mut gy[..]), (&mut rx[..], &mut ry[..]));
            pot.gradient_and_rate_with(x, y, &vx, &vy, g, r, &mut d2, &mut ws, 1);
            black_box((&gx, &rx, &d2));
        })
    });
    // The same pass with its second block on a worker, every call (not timed).
    let mut two = Workspace::untuned();
    group.bench_function(BenchmarkId::new("fused_2_threads", n), |b| {
        b.iter(|| {
            let (x, y) = (black_box(&xs), black_box(&ys));
            let (g, r) = ((&mut gx[..], &mut gy[..]), (&mut rx[..], &mut ry[..]));
            pot.gradient_and_rate_with(x, y, &vx, &vy, g, r, &mut d2, &mut two, 2);
            black_box((&gx, &rx, &d2));
        })
    });
    group.finish();
}

criterion_group!(benches, gradient, feed_forward);
criterion_main!(benches);
