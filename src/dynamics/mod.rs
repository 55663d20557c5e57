//! Vehicle models: the 2-D point mass of eq. (10), the double integrator (issue 14),
//! the kinematic swarm of eq. (9), and their 3-D forms (issue 27): the point mass with a
//! flight-path angle and the double integrator in D dimensions.

pub use self::holonomic::{saturate_norm_n, step_n};
pub use self::integrator::Integrator;
pub use self::point_mass::{Limits, PointMass, TrigCarry, Uncertainty};
pub use self::point_mass3::{body_frame, from_body, to_body, Limits3, PointMass3, Uncertainty3};

pub mod double_integrator;
pub mod holonomic;
mod integrator;
mod point_mass;
mod point_mass3;
