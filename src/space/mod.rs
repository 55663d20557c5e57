//! Dimension-generic pieces of the method, written once over `[f64; D]`: Gazi's swarm
//! potential (eq. 6) and its rate, Khatib's obstacle push (eq. 33) over the 3-D shapes,
//! and the capped SGC correction of eq. (9). The 3-D closed loop ([`crate::sim3`])
//! runs on them; the planar loop ([`crate::sim`]) keeps its own tuned SoA kernels, and
//! the tests here check that `D = 2` agrees with them.

pub use self::field::Field3;
pub use self::gazi::{add_blend_term, energy, gradient, gradient_rate, hessian_bound};
pub use self::vector::{add, dot, norm, saturated, scale, sub, Vector};

mod field;
mod gazi;
mod vector;
