//! Criterion bench of one fork-join of [`swarmsmc::pool::Pool`] in a tight loop, against
//! `std::thread::scope` (a thread spawned per call) and the caller alone.
//!
//! `empty`: two tasks that do nothing, so the time is the fork-join itself (with one
//! extra worker: the caller posts the job, the spinning worker picks it up, both
//! finish, the caller sees the worker's flag). `cargo bench --bench pool`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use swarmsmc::pool::Pool;

fn fork_join(c: &mut Criterion) {
    let mut group = c.benchmark_group("fork_join");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    let task = |i: usize| {
        black_box(i);
    };
    let mut pool = Pool::new(1);
    group.bench_function("pool_1_worker_empty", |b| b.iter(|| pool.run(2, &task)));
    let mut alone = Pool::new(0);
    group.bench_function("caller_alone_empty", |b| b.iter(|| alone.run(2, &task)));
    group.bench_function("thread_scope_empty", |b| {
        b.iter(|| {
            std::thread::scope(|s| {
                s.spawn(|| task(1));
                task(0);
            })
        })
    });
    group.finish();
}

criterion_group!(benches, fork_join);
criterion_main!(benches);
