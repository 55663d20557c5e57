//! The SGC estimator against theory: on a fixed connected graph with fixed inputs, the
//! disagreement decays at the rate the graph's algebraic connectivity predicts, and the
//! mean of the estimates stays the mean of the inputs. The graph is a ring of N UAVs
//! with Metropolis weights a = 1/3, whose Laplacian eigenvalues are known in closed
//! form: λ_k = (2/3)(1 − cos(2πk/N)).

use swarmsmc::decentral::{Consensus, ConsensusGains, Heard, Links};

/// The slowest decay rate (1/s) of mode λ of the estimator: the smaller root of
/// s² + (γ + kP·λ)s + kI²λ² = 0 in magnitude (its real part).
fn mode_rate(g: ConsensusGains, lambda: f64) -> f64 {
    let b = g.leak + g.kp * lambda;
    let c = (g.ki * lambda).powi(2);
    let disc = b * b - 4.0 * c;
    if disc >= 0.0 {
        (b - disc.sqrt()) / 2.0
    } else {
        b / 2.0
    }
}

fn ring(n: usize) -> Vec<Vec<u32>> {
    (0..n)
        .map(|i| {
            let mut v = vec![((i + n - 1) % n) as u32, ((i + 1) % n) as u32];
            v.sort_unstable();
            v
        })
        .collect()
}

/// Runs the estimator on the ring for `steps` with constant inputs; returns the RMS
/// disagreement from the mean input at each step, and the mean estimate's error.
fn run(n: usize, g: ConsensusGains, dt: f64, steps: u64) -> (Vec<f64>, Vec<f64>) {
    let r: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            [
                (i as f64 * 1.7).sin() * 300.0,
                (i as f64 * 0.9).cos() * 200.0,
            ]
        })
        .collect();
    let mean = [
        r.iter().map(|q| q[0]).sum::<f64>() / n as f64,
        r.iter().map(|q| q[1]).sum::<f64>() / n as f64,
    ];
    let mut c = Consensus::new(g, r.clone(), r.clone());
    let mut links = Links::<2>::default();
    let nb = ring(n);
    let mut heard = Vec::new();
    let (mut dis, mut mean_err) = (Vec::new(), Vec::new());
    for k in 0..steps {
        let mut deg = vec![0u32; n];
        for i in 0..n {
            links.read(i, k, 0, dt, &mut heard);
            deg[i] = heard.len() as u32;
            c.update(i, r[i], &heard, dt);
        }
        let said = (0..n)
            .map(|j| {
                Some(Heard {
                    z: c.z[j],
                    drift: [0.0; 2],
                    w: c.w[j],
                    degree: deg[j].max(2),
                })
            })
            .collect();
        links.send(k, 0, 0.0, said, &vec![false; n], |i| &nb[i][..]);
        let e2: f64 =
            c.z.iter()
                .map(|z| (z[0] - mean[0]).powi(2) + (z[1] - mean[1]).powi(2))
                .sum();
        dis.push((e2 / n as f64).sqrt());
        let mz = [
            c.z.iter().map(|z| z[0]).sum::<f64>() / n as f64,
            c.z.iter().map(|z| z[1]).sum::<f64>() / n as f64,
        ];
        mean_err.push((mz[0] - mean[0]).hypot(mz[1] - mean[1]));
    }
    (dis, mean_err)
}

#[test]
fn disagreement_decays_at_the_rate_of_the_algebraic_connectivity() {
    let dt = 0.01;
    for (n, g) in [
        (8, ConsensusGains::default()),
        (12, ConsensusGains::default()),
        (
            8,
            ConsensusGains {
                leak: 0.5,
                kp: 5.0,
                ki: 2.0,
            },
        ),
    ] {
        let lambda2 = (2.0 / 3.0) * (1.0 - (std::f64::consts::TAU / n as f64).cos());
        // The slowest mode over every Laplacian eigenvalue (λ2 is expected to be it).
        let predicted = (1..n)
            .map(|k| {
                let l = (2.0 / 3.0) * (1.0 - (std::f64::consts::TAU * k as f64 / n as f64).cos());
                mode_rate(g, l)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (predicted - mode_rate(g, lambda2)).abs() < 1e-12,
            "λ2 is the slowest"
        );
        let steps = (12.0 / predicted / dt) as u64;
        let (dis, mean_err) = run(n, g, dt, steps);
        // The log-slope over the last two thirds, after the faster modes have gone.
        let (k0, k1) = ((steps / 3) as usize, (steps - 1) as usize);
        let measured = (dis[k0] / dis[k1]).ln() / ((k1 - k0) as f64 * dt);
        let rel = (measured - predicted).abs() / predicted;
        eprintln!("N = {n}, {g:?}: λ2 = {lambda2:.4}, predicted {predicted:.4}/s, measured {measured:.4}/s ({:.2}%)", 100.0 * rel);
        assert!(
            rel < 0.03,
            "N = {n}: measured {measured}, predicted {predicted}"
        );
        // Symmetric links: the mean estimate is the mean input at every step.
        let worst = mean_err.iter().cloned().fold(0.0, f64::max);
        assert!(worst < 1e-9, "mean drifted by {worst}");
    }
}

#[test]
fn a_message_is_read_one_step_plus_the_latency_after_it_is_sent() {
    let mut links = Links::<2>::default();
    let msg = |v: f64| {
        Some(Heard {
            z: [v, 0.0],
            drift: [10.0, 0.0],
            w: [0.0; 2],
            degree: 1,
        })
    };
    let nb = [vec![1u32], vec![0u32]];
    links.send(5, 0, 0.0, vec![msg(1.0), msg(2.0)], &[false, false], |i| {
        &nb[i][..]
    });
    let mut heard = Vec::new();
    let dt = 0.1;
    // Latency 3 steps: sent in step 5, read from step 9 on.
    links.read(0, 8, 3, dt, &mut heard);
    assert!(heard.is_empty());
    links.read(0, 9, 3, dt, &mut heard);
    assert_eq!(heard.len(), 1);
    // Carried forward to step 8 (the time the correction refers to) at its drift.
    assert!((heard[0].z[0] - (2.0 + 3.0 * dt * 10.0)).abs() < 1e-12);
    // Jammed or lost: nothing arrives, and the counts say why.
    links.send(10, 0, 0.0, vec![msg(1.0), msg(2.0)], &[true, false], |i| {
        &nb[i][..]
    });
    links.read(0, 11, 0, dt, &mut heard);
    assert!(heard.is_empty());
    assert_eq!(links.counts.jammed, 2);
    assert_eq!(links.counts.sent, 4);
}

#[test]
fn losses_follow_the_loss_probability() {
    // Binomial: 40 000 messages at p = 0.3 have σ = 0.0023 in the lost fraction.
    let mut links = Links::<2>::default();
    let n = 201;
    let nb: Vec<Vec<u32>> = (0..n)
        .map(|i| (0..n).filter(|&j| j != i).map(|j| j as u32).collect())
        .collect();
    let said: Vec<_> = (0..n)
        .map(|_| {
            Some(Heard {
                z: [0.0; 2],
                drift: [0.0; 2],
                w: [0.0; 2],
                degree: 0,
            })
        })
        .collect();
    links.send(0, 42, 0.3, said, &vec![false; n], |i| &nb[i][..]);
    let c = links.counts;
    let frac = c.lost as f64 / c.sent as f64;
    assert_eq!(c.sent, (n * (n - 1)) as u64);
    // Not read yet: the ones not lost are in flight, none delivered.
    assert_eq!((c.delivered, c.in_flight()), (0, c.sent - c.lost));
    assert!((frac - 0.3).abs() < 4.0 * 0.0023, "{frac}");
    // Read a step later: delivered (once, however many receivers read the round).
    let mut heard = Vec::new();
    for i in 0..n {
        links.read(i, 1, 0, 0.01, &mut heard);
    }
    let c = links.counts;
    assert_eq!(c.sent, c.lost + c.delivered);
    assert_eq!(c.in_flight(), 0);
}

#[test]
fn a_round_overtaken_or_cleared_unread_is_dropped_not_delivered() {
    // Three rounds in flight with a latency of 5 steps; reading at step 3 with no
    // latency finds round 2 the newest readable, so rounds 0 and 1 were never read.
    let mut links = Links::<2>::default();
    let nb: Vec<Vec<u32>> = vec![vec![1], vec![0]];
    let msg = || {
        Some(Heard {
            z: [0.0; 2],
            drift: [0.0; 2],
            w: [0.0; 2],
            degree: 0,
        })
    };
    for step in 0..3 {
        links.send(step, 0, 0.0, vec![msg(), msg()], &[false, false], |i| {
            &nb[i][..]
        });
    }
    let mut heard = Vec::new();
    links.read(0, 3, 0, 0.01, &mut heard);
    assert_eq!(heard.len(), 1);
    let c = links.counts;
    assert_eq!(
        (c.sent, c.delivered, c.dropped, c.in_flight()),
        (6, 2, 4, 0)
    );
    links.send(
        3,
        0,
        0.0,
        vec![msg(), msg()],
        &[false, false],
        |i| &nb[i][..],
    );
    links.clear();
    let c = links.counts;
    assert_eq!(
        (c.sent, c.delivered, c.dropped, c.in_flight()),
        (8, 2, 6, 0)
    );
}
