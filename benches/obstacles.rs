//! Criterion bench of the obstacle queries: 6 UAVs against 10, 100 and 1000 obstacles
//! (alternating circles and star-shaped polygons, about half of them concave) at a fixed
//! local density: one obstacle per 2000 × 2000 ft cell, so the field grows with the
//! count. The UAVs fly in the middle of the field, each within ρ0 of an obstacle.
//!
//! - `gradient_at`: `ObstacleField::gradient_at` for each UAV (eq. 33 through the
//!   broad-phase grid). Throughput is 6 UAVs per call: the time per UAV should stay
//!   flat as the field grows.
//! - `distance_all`: `Shape::distance` from each UAV to every obstacle (brute force).
//!   Throughput is 6·M UAV–obstacle pairs per call: the cost per pair, which stays flat
//!   while the total grows with M.
//!
//! `cargo bench --bench obstacles`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Duration;
use swarmsmc::obstacles::{Circle, Polygon, Shape, P2};
use swarmsmc::potential::{Khatib, ObstacleField};

const CELL: f64 = 2000.0;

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

/// Unwraps a fixture: a bench cannot run without it, so a failure aborts the run.
#[allow(clippy::panic)]
fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("bench fixture: {e}"),
    }
}

/// `m` obstacles on a jittered grid of `CELL`-sized cells, and 6 UAVs near the middle.
fn scene(m: usize) -> (Vec<Shape>, ObstacleField, Vec<P2>) {
    let mut rng = SplitMix(7 + m as u64);
    let cols = (m as f64).sqrt().ceil() as usize;
    let mut shapes = Vec::with_capacity(m);
    for k in 0..m {
        let c = [
            ((k % cols) as f64 + 0.3 + 0.4 * rng.next_f64()) * CELL,
            ((k / cols) as f64 + 0.3 + 0.4 * rng.next_f64()) * CELL,
        ];
        let size = 200.0 + 200.0 * rng.next_f64();
        if k % 2 == 0 {
            shapes.push(Shape::Circle(ok(Circle::new(c, size))));
        } else {
            // Star-shaped (angles sorted), hence simple; radii vary, so often concave.
            let nv = 5 + (k / 2) % 4;
            let v: Vec<P2> = (0..nv)
                .map(|i| {
                    let a = TAU * (i as f64 + 0.3 * rng.next_f64()) / nv as f64;
                    let r = size * (0.5 + 0.5 * rng.next_f64());
                    [c[0] + r * a.cos(), c[1] + r * a.sin()]
                })
                .collect();
            shapes.push(Shape::Polygon(ok(Polygon::new(&v))));
        }
    }
    let params = vec![ok(Khatib::new(1e8, 400.0)); m];
    let field = ObstacleField::new(shapes.clone(), params);
    // Each UAV flies 150 ft outside r_max of one of the 6 obstacles nearest the middle,
    // so that it is within ρ0 of at least that one.
    let mid = 0.5 * cols as f64 * CELL;
    let d2 = |s: &Shape| {
        let c = s.center();
        (c[0] - mid).powi(2) + (c[1] - mid).powi(2)
    };
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| d2(&shapes[a]).total_cmp(&d2(&shapes[b])));
    let uavs = order[..6]
        .iter()
        .map(|&k| {
            let (c, r, a) = (
                shapes[k].center(),
                shapes[k].r_max() + 150.0,
                TAU * rng.next_f64(),
            );
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect();
    (shapes, field, uavs)
}

fn obstacles(c: &mut Criterion) {
    let mut group = c.benchmark_group("obstacles");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for m in [10usize, 100, 1000] {
        let (shapes, field, uavs) = scene(m);
        group.throughput(Throughput::Elements(uavs.len() as u64));
        group.bench_with_input(BenchmarkId::new("gradient_at", m), &m, |b, _| {
            b.iter(|| {
                let mut s = [0.0; 2];
                for &p in &uavs {
                    let g = field.gradient_at(black_box(p));
                    s[0] += g[0];
                    s[1] += g[1];
                }
                black_box(s)
            })
        });
        group.throughput(Throughput::Elements((uavs.len() * m) as u64));
        group.bench_with_input(BenchmarkId::new("distance_all", m), &m, |b, _| {
            b.iter(|| {
                let mut best = f64::INFINITY;
                for &p in &uavs {
                    for s in &shapes {
                        best = best.min(s.distance(black_box(p)));
                    }
                }
                black_box(best)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, obstacles);
criterion_main!(benches);
