//! The closed loop in three dimensions (issue 27): the same method as [`crate::sim`]
//! over `[f64; 3]`. Gazi's potential, Khatib's, the SGC and the sliding surface come
//! from [`crate::space`] (one dimension-generic code path); the vehicles are the 3-D
//! point mass (x, y, z, V, ψ, γ), the 3-D double integrator and the kinematic swarm;
//! the reference is the planar rounded path plus an altitude profile.
//!
//! A stage loop over state each stage owns: sense (positions, velocities, the SGC),
//! potential (eq. 6 and 33 gradients and rates), guide (eq. 9), control (eqs. 15–24),
//! fly (eq. 10 in 3-D), track (Table 1, limits, events) and record.

pub use self::config::{Config3, Model3, Obstacle3};
pub use self::guidance::{Command3, Guidance3};
pub use self::profile::Profile;
pub use self::recorder::Recorder3;
pub use self::simulator::Simulator3;
pub use self::trackers::{Event3, Trackers3};

mod change;
mod config;
mod fleet;
mod guidance;
mod law;
mod popup;
mod profile;
mod recorder;
mod simulator;
mod trackers;
