//! The double integrator under the sliding-mode law (issue 14, item 3), through the
//! plain Rust API. Oracle: the reaching condition of eqs. (15)–(24). With sign
//! switching, `ṡ_k = −u0·sign(s_k) + f_k` and `u0 = f̄ + ε`, so `|s_k|` falls at a
//! rate between `ε` and `u0 + f̄`: a vehicle at rest told to fly at `v` reaches the
//! surface between `|v_k|/(ε + 2f̄)` and `|v_k|/ε` seconds, whatever the disturbance.

// Fixtures in an integration test may unwrap: a failure here is a failed test.
#![allow(clippy::unwrap_used)]

use swarmsmc::sim::Simulator;

mod common;

/// The first recorded time at which `|s_k| ≤ tol`, for component `k` of the one UAV.
fn reach_time(sim: &Simulator, k: usize, tol: f64) -> f64 {
    let r = sim.recorder();
    let i = r.sliding.chunks(2).position(|s| s[k].abs() <= tol).unwrap();
    r.t[i]
}

#[test]
fn reaches_the_surface_within_the_sliding_mode_bounds() {
    let (v, eps, amp) = ([30.0, -12.0], 4.0, [0.5, 0.3]);
    let f_bar = f64::hypot(amp[0], amp[1]);
    let mut sim = Simulator::new(common::double_integrator(v, 40.0, eps, amp)).unwrap();
    sim.run().unwrap();
    let dt = 0.01;
    for k in 0..2 {
        // Chattering keeps |s| within about u0·dt of 0 once there.
        let tol = 2.0 * (f_bar + eps) * dt;
        let t = reach_time(&sim, k, tol);
        let (lo, hi) = (v[k].abs() / (eps + 2.0 * f_bar), v[k].abs() / eps);
        assert!(
            t >= lo - 2.0 * dt && t <= hi + 2.0 * dt,
            "s[{k}] reached at {t}, not in [{lo}, {hi}]"
        );
        let r = sim.recorder();
        let after = r.t.iter().position(|&s| s >= t).unwrap();
        let stays = r.sliding.chunks(2).skip(after).all(|s| s[k].abs() <= tol);
        assert!(stays, "s[{k}] left the surface");
    }
    // On the surface the velocity is the command (one vehicle: no swarm term).
    let r = sim.recorder();
    let last = &r.velocities[r.velocities.len() - 2..];
    assert!((last[0] - v[0]).abs() < 0.1 && (last[1] - v[1]).abs() < 0.1);
}

#[test]
fn the_disc_limit_scales_the_demand_and_keeps_its_direction() {
    // Sign switching asks for u0·(1, 1) while both components of s are negative; with
    // ‖u‖ ≤ 5 < u0·√2 it is scaled onto the disc, so ẋ grows at exactly a_max along
    // (1, 1)/√2 until ẋ_x reaches 30 ft/s (t = 30·√2/5 ≈ 8.5 s). No disturbance.
    let (v, a_max) = ([30.0, 40.0], 5.0);
    let mut sim = Simulator::new(common::double_integrator(v, a_max, 10.0, [0.0, 0.0])).unwrap();
    sim.run().unwrap();
    let r = sim.recorder();
    // At t = 5 s (frame 500) the speed is a_max·t = 25 ft/s, at 45°.
    let (vx, vy) = (r.velocities[2 * 500], r.velocities[2 * 500 + 1]);
    assert!((vx.hypot(vy) - 25.0).abs() < 1e-9, "{vx} {vy}");
    assert!((vy / vx - 1.0).abs() < 1e-12);
    assert!(r
        .controls
        .chunks(2)
        .all(|u| u[0].hypot(u[1]) <= a_max * (1.0 + 1e-12)));
}
