//! One kinematic step of ../shared/perf/kernel.c, with swarmsmc's kernel, behind the
//! same command line, so that `benches/kernel_vs_c.py` can run the two side by side:
//!
//! ```text
//! kernel_step time   STATE N K REPS [THREADS] -> REPS lines: seconds per step
//! kernel_step verify STATE N K OUT  [THREADS] -> K evolving steps, written to OUT
//! ```
//!
//! STATE and OUT hold 2·N little-endian doubles, (x, y) per agent. A step is
//! `out = x + dt·(v_cmd − ∇J(x))` (c1 = 0.01, c2 = 20, c3 = 1e4, dt = 0.01,
//! v_cmd = (200, 0)), the gradient by `SwarmPotential::gradient_with` (the cell list
//! too, unless `SWARMSMC_CELLS=0`), each timed step from the same input state.
//! THREADS (default 2) is the most the kernel may use; whether the second pays is
//! measured by the workspace, as in a simulator.

use std::process::ExitCode;
use std::time::Instant;
use swarmsmc::potential::{SwarmPotential, Workspace};

const DT: f64 = 0.01;
const V_CMD: [f64; 2] = [200.0, 0.0];

struct Step {
    pot: SwarmPotential,
    ws: Workspace,
    threads: usize,
    gx: Vec<f64>,
    gy: Vec<f64>,
}

impl Step {
    /// One step from `(xs, ys)` into `(ox, oy)`.
    fn run(&mut self, xs: &[f64], ys: &[f64], ox: &mut [f64], oy: &mut [f64]) {
        let (gx, gy) = (&mut self.gx, &mut self.gy);
        self.pot
            .gradient_with(xs, ys, gx, gy, None, &mut self.ws, self.threads);
        for i in 0..xs.len() {
            ox[i] = xs[i] + DT * (V_CMD[0] - gx[i]);
            oy[i] = ys[i] + DT * (V_CMD[1] - gy[i]);
        }
    }
}

fn read_state(path: &str, n: usize) -> Result<(Vec<f64>, Vec<f64>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    if bytes.len() < 16 * n {
        return Err(format!("{path}: {} bytes, need {}", bytes.len(), 16 * n));
    }
    let at = |k: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[8 * k..8 * k + 8]);
        f64::from_le_bytes(b)
    };
    Ok((
        (0..n).map(|i| at(2 * i)).collect(),
        (0..n).map(|i| at(2 * i + 1)).collect(),
    ))
}

fn number(args: &[String], k: usize, what: &str) -> Result<usize, String> {
    args.get(k)
        .ok_or_else(|| format!("missing {what}"))?
        .parse()
        .map_err(|e| format!("{what}: {e}"))
}

fn main_inner(args: &[String]) -> Result<(), String> {
    let mode = args.get(1).map(String::as_str).unwrap_or("");
    let state = args.get(2).ok_or("missing STATE")?;
    let n = number(args, 3, "N")?;
    let k = number(args, 4, "K")?;
    let threads = if args.len() > 6 {
        number(args, 6, "THREADS")?
    } else {
        2
    };
    let (xs, ys) = read_state(state, n)?;
    let pot = SwarmPotential::new(0.01, 20.0, 1e4).map_err(|e| e.to_string())?;
    let mut step = Step {
        pot,
        ws: Workspace::default(),
        threads,
        gx: vec![0.0; n],
        gy: vec![0.0; n],
    };
    let (mut ox, mut oy) = (vec![0.0; n], vec![0.0; n]);
    match mode {
        "time" => {
            let reps = number(args, 5, "REPS")?;
            // Warm-up: buffers, the workers, and the workspace's thread measurement.
            for _ in 0..20 {
                step.run(&xs, &ys, &mut ox, &mut oy);
            }
            let mut chk = 0.0;
            for _ in 0..reps {
                let t0 = Instant::now();
                for s in 0..k {
                    step.run(&xs, &ys, &mut ox, &mut oy);
                    chk += std::hint::black_box(&ox)[s % n];
                }
                println!("{:.9e}", t0.elapsed().as_secs_f64() / k as f64);
            }
            eprintln!("chk {chk:.17} threads {threads}");
        }
        "verify" => {
            let out = args.get(5).ok_or("missing OUT")?;
            let (mut x, mut y) = (xs, ys);
            for _ in 0..k {
                step.run(&x, &y, &mut ox, &mut oy);
                std::mem::swap(&mut x, &mut ox);
                std::mem::swap(&mut y, &mut oy);
            }
            let bytes: Vec<u8> = x
                .iter()
                .zip(&y)
                .flat_map(|(a, b)| [a.to_le_bytes(), b.to_le_bytes()])
                .flatten()
                .collect();
            std::fs::write(out, bytes).map_err(|e| format!("{out}: {e}"))?;
        }
        _ => return Err("usage: kernel_step time|verify STATE N K REPS|OUT [THREADS]".into()),
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    match main_inner(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kernel_step: {e}");
            ExitCode::from(2)
        }
    }
}
