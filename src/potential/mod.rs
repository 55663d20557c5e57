//! Artificial potentials: Gazi's swarm attraction/repulsion (eqs. 1, 6, 7) and the
//! Khatib obstacle potential (eq. 33).
//!
//! Positions are passed in structure-of-arrays form (`xs`, `ys`), so that the pair
//! loops vectorise.

pub use self::khatib::{Khatib, ObstacleField, KHATIB_FLOOR_FRACTION};
pub use self::swarm::{centroid as swarm_centroid, Repulsion, SwarmPotential, EXP_CLAMP};

mod khatib;
mod swarm;
