//! Artificial potentials: Gazi's swarm attraction/repulsion (eqs. 1, 6, 7) and the
//! Khatib obstacle potential (eq. 33), and Olfati-Saber's α-lattice (finite range).
//!
//! Positions are passed in structure-of-arrays form (`xs`, `ys`), so that the pair
//! loops vectorise.

pub use self::cells::CUTOFF_RATIO;
pub use self::fastexp::{exp_neg, EXP_CLAMP};
pub use self::grid::Grid;
pub use self::kernel::{
    available_simd, set_threads, simd_level, threads, Simd, Workspace, BLOCKS, PAR_MIN_AGENTS,
    SPLIT_MIN_AGENTS,
};
pub use self::khatib::{Khatib, ObstacleField, KHATIB_FLOOR_FRACTION, MAX_ETA, MIN_INFLUENCE};
pub use self::lattice::Lattice;
pub use self::swarm::{
    centroid as swarm_centroid, Repulsion, SwarmPotential, MAX_C1, MAX_C2, MAX_C3,
};

mod cells;
mod fastexp;
mod fused;
mod grid;
mod kernel;
mod khatib;
mod lattice;
mod pairs;
mod swarm;
pub mod tune;
