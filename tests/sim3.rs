//! The 3-D closed loop (issue 27) against results that do not come from its code:
//! eq. (7)'s spacing for two agents, the limits of the 3-D point mass on every step of
//! a climbing path, the sliding layer once reached, and the swarm's clearance above a
//! sphere it must climb over.

#![allow(clippy::unwrap_used)]

use swarmsmc::control::{Gain, Smc, Switching};
use swarmsmc::dynamics::{Integrator, Limits3, Uncertainty3};
use swarmsmc::guidance::RoundedPath;
use swarmsmc::obstacles3d::Shape3;
use swarmsmc::potential::{Khatib, SwarmPotential};
use swarmsmc::sim3::{Config3, Guidance3, Model3, Obstacle3, Profile, Simulator3};

const G: f64 = 32.174;

fn base(model: Model3, positions: Vec<[f64; 3]>, guidance: Guidance3) -> Config3 {
    let n = positions.len();
    Config3 {
        dt: 0.01,
        steps: 20_000,
        record_every: 1,
        integrator: Integrator::Rk4,
        model,
        speeds: vec![200.0; n],
        headings: vec![0.0; n],
        gammas: vec![0.0; n],
        positions,
        potential: SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap(),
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
        phases: (0..n)
            .map(|i| [0.3 * i as f64, 1.0, -0.5 * i as f64])
            .collect(),
        controller: Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        },
        guidance,
        goal: None,
        goal_tolerance: 500.0,
        hover: false,
        obstacles: vec![],
        failures: vec![],
        collision_distance: 10.0,
        near_miss_distance: 30.0,
    }
}

fn hexagon(c: [f64; 3]) -> Vec<[f64; 3]> {
    (0..6)
        .map(|k| {
            let a = k as f64 * std::f64::consts::FRAC_PI_3;
            [
                c[0] + 60.0 * a.cos(),
                c[1] + 60.0 * a.sin(),
                c[2] + 20.0 * (k % 2) as f64,
            ]
        })
        .collect()
}

#[test]
fn two_agents_settle_at_the_spacing_of_eq_7_in_three_dimensions() {
    // Eq. (7): c1 = c2·exp(−δ²/c3) at equilibrium, so δ = 100 ft for with_spacing(100).
    let still = Guidance3::Constant {
        v: [0.0; 3],
        origin: [0.0; 3],
    };
    let mut cfg = base(
        Model3::Kinematic,
        vec![[0.0, 0.0, 0.0], [30.0, -40.0, 120.0]],
        still,
    );
    cfg.steps = 20_000;
    cfg.record_every = 20_000;
    let mut sim = Simulator3::new(cfg).unwrap();
    sim.step(usize::MAX).unwrap();
    let p = sim.positions();
    let d =
        ((p[0][0] - p[1][0]).powi(2) + (p[0][1] - p[1][1]).powi(2) + (p[0][2] - p[1][2]).powi(2))
            .sqrt();
    assert!((d - 100.0).abs() < 1e-6, "settled at {d} ft");
    // The axis of the pair is kept (a gradient flow moves along it only).
    let axis = [30.0, -40.0, 120.0].map(|v: f64| v / 130.0);
    let dir = [0, 1, 2].map(|k| (p[1][k] - p[0][k]) / d);
    assert!((0..3).all(|k| (axis[k] - dir[k]).abs() < 1e-9));
}

fn climbing_path() -> Guidance3 {
    let path =
        RoundedPath::new(&[[0.0, 0.0], [30_000.0, 0.0], [30_000.0, 20_000.0]], 3000.0).unwrap();
    let profile = Profile::new(
        vec![0.0, 5000.0, 15_000.0, 40_000.0],
        vec![1000.0, 1000.0, 2500.0, 2500.0],
        3000.0,
    )
    .unwrap();
    Guidance3::Path {
        path,
        profile,
        speed: 200.0,
        gain: 0.2,
        max_correction: 50.0,
        ramp: None,
    }
}

#[test]
fn the_point_mass_climbs_within_its_limits_and_stays_in_the_layer() {
    let mut cfg = base(
        Model3::PointMass,
        hexagon([0.0, 0.0, 1000.0]),
        climbing_path(),
    );
    cfg.steps = 40_000;
    // The run ends at the path's end (a fixed wing cannot wait there).
    cfg.goal = Some([30_000.0, 20_000.0, 2500.0]);
    let lim = cfg.limits;
    let mut sim = Simulator3::new(cfg).unwrap();
    sim.step(usize::MAX).unwrap();
    let r = sim.recorder();
    let n = r.n;
    for f in 0..r.len() {
        for i in 0..n {
            let u = &r.controls[(f * n + i) * 3..(f * n + i) * 3 + 3];
            assert!(
                u[0].abs() <= lim.u1_max && u[1].abs() <= lim.u2_max && u[2].abs() <= lim.u3_max
            );
            let v = r.speeds[f * n + i];
            assert!((lim.v_min..=lim.v_max).contains(&v), "V = {v}");
            let g = r.flight_path[f * n + i];
            assert!((lim.gamma_min..=lim.gamma_max).contains(&g), "γ = {g}");
        }
    }
    let tr = sim.trackers();
    assert_eq!(tr.entered.iter().filter(|e| **e).count(), n);
    assert_eq!(tr.left_layer, 0, "s left the layer after entering it");
    assert!(tr.s_max_after_entry <= 5.0);
    assert!(tr.events.iter().any(|e| e.kind == "goal"));
    // The SGC follows the climb: at the end it is within 50 ft of the reference.
    let t = r.len() - 1;
    let e: f64 = (0..3)
        .map(|k| (r.sgc[3 * t + k] - r.reference[3 * t + k]).powi(2))
        .sum();
    assert!(e.sqrt() < 50.0, "tracking error {} ft", e.sqrt());
    assert!((r.sgc[3 * t + 2] - 2500.0).abs() < 50.0);
    assert!(
        tr.closest_pair() > 30.0,
        "closest pair {}",
        tr.closest_pair()
    );
}

#[test]
fn the_swarm_climbs_over_a_sphere_with_clearance_and_runs_are_repeatable() {
    let path = RoundedPath::new(&[[0.0, 0.0], [40_000.0, 0.0]], 3000.0).unwrap();
    // The reference passes 700 ft above the top of a sphere of radius 1500 at x = 20 000.
    let profile = Profile::new(
        vec![0.0, 8000.0, 16_000.0, 24_000.0, 32_000.0],
        vec![1000.0, 1000.0, 2700.0, 2700.0, 1000.0],
        3000.0,
    )
    .unwrap();
    let g = Guidance3::Path {
        path,
        profile,
        speed: 200.0,
        gain: 0.2,
        max_correction: 50.0,
        ramp: None,
    };
    let mut cfg = base(Model3::PointMass, hexagon([0.0, 0.0, 1000.0]), g);
    cfg.goal = Some([40_000.0, 0.0, 1000.0]);
    cfg.obstacles.push(Obstacle3 {
        shape: Shape3::sphere([20_000.0, 0.0, 500.0], 1500.0).unwrap(),
        khatib: Khatib::new(1e9, 400.0).unwrap(),
        appear_at: None,
        velocity: [0.0; 3],
        reshape: false,
        danger: None,
    });
    let mut a = Simulator3::new(cfg.clone()).unwrap();
    a.step(usize::MAX).unwrap();
    let mut b = Simulator3::new(cfg).unwrap();
    while !b.is_done() {
        b.step(777).unwrap();
    }
    assert_eq!(a.recorder().positions, b.recorder().positions);
    let tr = a.trackers();
    assert!(tr.events.iter().any(|e| e.kind == "goal"));
    let clear = tr
        .known_obstacle
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // Independent check of the tracker: the smallest distance to the sphere over the
    // recorded frames, from the closed form ‖x − c‖ − R.
    let r = a.recorder();
    let mut oracle = f64::INFINITY;
    for p in r.positions.chunks(3) {
        let d = ((p[0] - 20_000.0).powi(2) + p[1].powi(2) + (p[2] - 500.0).powi(2)).sqrt() - 1500.0;
        oracle = oracle.min(d);
    }
    assert!(
        clear <= oracle + 1e-9 && clear > oracle - 5.0,
        "{clear} vs {oracle}"
    );
    assert!(clear > 400.0, "came within {clear} ft of the sphere");
}
