//! Quick timing of the gradient kernel per instruction set (criterion lives in benches/).
use std::time::Instant;
use swarmsmc::potential::{available_simd, SwarmPotential, Workspace};

fn main() -> Result<(), swarmsmc::Error> {
    let p = SwarmPotential::new(0.01, 20.0, 1e4)?;
    for &n in &[6usize, 100, 1000, 4000, 8000] {
        let side = 50.0 * (n as f64).sqrt() * 10.0;
        let mut s = 12345u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * side
        };
        // The ANCHORS 'spread' state: uniform in a square of side 50·√N·10 ft.
        let xs: Vec<f64> = (0..n).map(|_| r()).collect();
        let ys: Vec<f64> = (0..n).map(|_| r()).collect();
        let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
        let mut ws = Workspace::default();
        for t in [1usize, 2] {
            let reps = (2e8 / (n * n) as f64).clamp(3.0, 1e6) as usize;
            let t0 = Instant::now();
            for _ in 0..reps {
                p.gradient_with(&xs, &ys, &mut gx, &mut gy, None, &mut ws, t);
            }
            let dt = t0.elapsed().as_secs_f64() / reps as f64;
            println!(
                "n={n:5} threads={t} {:10.2} µs  {:6.3} ns/pair  simd={:?}",
                dt * 1e6,
                dt * 1e9 / (n * (n - 1)) as f64,
                available_simd().last()
            );
        }
    }
    Ok(())
}
