//! Vehicle models: the 2-D point mass of eq. (10), the double integrator (issue 14) and
//! the kinematic swarm of eq. (9).

pub use self::integrator::Integrator;
pub use self::point_mass::{Limits, PointMass, Uncertainty};

pub mod double_integrator;
mod integrator;
mod point_mass;
