//! Fixtures shared by the integration tests: a point-mass swarm under the paper's
//! limits flying a rounded path, and a fixed circle.

// Fixtures may unwrap: a failure here is a failed test. Not every test uses all of them.
#![allow(clippy::unwrap_used, dead_code)]

use swarmsmc::control::{Gain, Smc, Switching};
use swarmsmc::dynamics::{Integrator, Limits, Uncertainty};
use swarmsmc::guidance::{Guidance, RoundedPath};
use swarmsmc::obstacles::{Circle, Shape, P2};
use swarmsmc::potential::{Khatib, SwarmPotential};
use swarmsmc::sim::{Model, ObstacleSpec, SimConfig};

/// ft/s².
pub const G: f64 = 32.174;

/// A circle of η = 10⁹, ρ0 = 400 ft, moving at `velocity`.
pub fn circle(c: P2, r: f64, velocity: P2) -> ObstacleSpec {
    ObstacleSpec {
        velocity,
        ..ObstacleSpec::fixed(
            Shape::Circle(Circle::new(c, r).unwrap()),
            Khatib::new(1e9, 400.0).unwrap(),
        )
    }
}

/// UAVs at `positions` flying east at 200 ft/s along `waypoints` (corners of
/// `turn_radius`) to the last one, δ = 100 ft, the paper's limits and the "equivalent"
/// law, no obstacles and no disturbance phases; every frame recorded.
pub fn point_mass(
    positions: Vec<P2>,
    waypoints: &[P2],
    turn_radius: f64,
    duration: f64,
) -> SimConfig {
    let n = positions.len();
    SimConfig {
        model: Model::PointMass,
        integrator: Integrator::Rk4,
        dt: 0.01,
        duration,
        record_every: 1,
        positions,
        speeds: vec![200.0; n],
        headings: vec![0.0; n],
        potential: SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap(),
        limits: Limits {
            v_min: 100.0,
            v_max: 300.0,
            u1_max: 1.5 * G,
            u2_max: 3.0 * G,
        },
        uncertainty: Uncertainty {
            amplitude: [0.1, 0.1],
            omega: [0.2, 0.2],
        },
        phases: vec![[0.0, 0.0]; n],
        controller: Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        },
        guidance: Guidance::Path {
            path: RoundedPath::new(waypoints, turn_radius).unwrap(),
            speed: 200.0,
            gain: 0.1,
            max_correction: 50.0,
            ramp: None,
        },
        goal: waypoints.last().copied(),
        goal_tolerance: 300.0,
        obstacles: vec![],
        failures: vec![],
        collision_distance: 1.0,
        near_miss_distance: 25.0,
        changes: vec![],
        seed: 0,
        sensing: Default::default(),
        communication: Default::default(),
        zones: vec![],
        safety: swarmsmc::safety::Safety::none(30.0),
    }
}

/// One double integrator at rest at the origin (heading 0), ‖u‖ ≤ `a_max`, ‖ẋ‖ ≤ 50 ft/s,
/// told to fly at the constant `v_cmd` under sign switching with ε = `epsilon` and the
/// disturbance `amplitude` (ω = 0.7, 1.3 rad/s); every frame recorded.
pub fn double_integrator(v_cmd: P2, a_max: f64, epsilon: f64, amplitude: P2) -> SimConfig {
    SimConfig {
        model: Model::DoubleIntegrator,
        speeds: vec![0.0],
        limits: Limits {
            v_min: 0.0,
            v_max: 50.0,
            u1_max: a_max,
            u2_max: a_max,
        },
        uncertainty: Uncertainty {
            amplitude,
            omega: [0.7, 1.3],
        },
        controller: Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sign,
            epsilon,
        },
        guidance: Guidance::Constant {
            v: v_cmd,
            origin: [0.0, 0.0],
        },
        goal: None,
        ..point_mass(vec![[0.0, 0.0]], &[[0.0, 0.0], [1000.0, 0.0]], 100.0, 10.0)
    }
}

/// The property tests' settings: 256 cases from the fixed `seed` (reproducible);
/// `PROPTEST_CASES` / `PROPTEST_RNG_SEED` in the environment override them, and no
/// proptest-regressions/ files are written into the source tree.
pub fn proptest_config(seed: u64) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, RngSeed};
    let base = Config::default();
    let env = |k: &str| std::env::var_os(k).is_some();
    Config {
        cases: if env("PROPTEST_CASES") {
            base.cases
        } else {
            256
        },
        rng_seed: if env("PROPTEST_RNG_SEED") {
            base.rng_seed
        } else {
            RngSeed::Fixed(seed)
        },
        failure_persistence: None,
        ..base
    }
}

/// Crossing-number point-in-polygon (open set; the boundary is excluded by the callers).
pub fn crossing_inside(v: &[P2], p: P2) -> bool {
    let n = v.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}
