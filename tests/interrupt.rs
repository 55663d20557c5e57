//! `swarmsmc::interrupt` against the real kernels: an armed call stops early when the
//! hook says so, an unarmed one never does, and an interrupted call leaves nothing
//! behind (the next call gives the uninterrupted answer bit for bit).
//!
//! The hook is process-wide, so every case runs inside one test, in order.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use swarmsmc::interrupt;
use swarmsmc::potential::SwarmPotential;

static CALLS: AtomicUsize = AtomicUsize::new(0);

fn yes() -> bool {
    CALLS.fetch_add(1, Ordering::SeqCst);
    true
}

fn no() -> bool {
    CALLS.fetch_add(1, Ordering::SeqCst);
    false
}

fn cloud(n: usize, side: f64) -> (Vec<f64>, Vec<f64>) {
    let mut s = 12345u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| (side * next(), side * next())).unzip()
}

#[test]
fn armed_kernels_stop_early_and_unarmed_ones_never_do() {
    let pot = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
    let (xs, ys) = cloud(1500, 80.0);
    let reference = pot.gradient(&xs, &ys);
    let e_ref = pot.energy(&xs, &ys);

    // Unarmed: the hook is never asked, the answer is the full one.
    interrupt::set_hook(Some(yes));
    assert_eq!(pot.gradient(&xs, &ys), reference);
    assert_eq!(pot.energy(&xs, &ys).to_bits(), e_ref.to_bits());
    assert_eq!(CALLS.load(Ordering::SeqCst), 0);

    // Armed, with a hook that says stop: requested() after the call, and the hook is
    // asked only after a full period (the first poll is not a hook call).
    let g = interrupt::arm();
    std::thread::sleep(interrupt::PERIOD);
    let e = pot.energy(&xs, &ys);
    assert!(interrupt::requested());
    assert!(e.is_nan(), "an interrupted energy is NaN, got {e}");
    let _ = pot.gradient(&xs, &ys);
    let _ = pot.try_gradient_rate(&xs, &ys, &xs, &ys);
    assert!(pot.hessian_bound(&xs, &ys).is_nan());
    assert_eq!(
        CALLS.load(Ordering::SeqCst),
        1,
        "the request is remembered, not re-asked"
    );
    drop(g);
    assert!(!interrupt::requested());

    // The interrupted calls left the workspace and the pool usable: same answer.
    assert_eq!(pot.gradient(&xs, &ys), reference);

    // Armed with a hook that says go on: full answers, and the hook asked at most
    // once per period of wall time.
    interrupt::set_hook(Some(no));
    CALLS.store(0, Ordering::SeqCst);
    let g = interrupt::arm();
    let t0 = Instant::now();
    let mut e2 = 0.0;
    for _ in 0..2 {
        e2 = pot.energy(&xs, &ys);
        assert_eq!(pot.gradient(&xs, &ys), reference);
    }
    let elapsed = t0.elapsed();
    drop(g);
    assert_eq!(e2.to_bits(), e_ref.to_bits());
    let calls = CALLS.load(Ordering::SeqCst) as f64;
    let most = elapsed.as_secs_f64() / interrupt::PERIOD.as_secs_f64() + 1.0;
    assert!(calls <= most, "{calls} hook calls in {elapsed:?}");
    interrupt::set_hook(None);
}
