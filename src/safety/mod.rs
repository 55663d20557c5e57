//! The safety filter (issue 25): each UAV changes the swarm law's command as little as
//! it can so that control barrier functions stay non-negative, one for each UAV it
//! senses (`‖xᵢ − xⱼ‖ ≥ d`) and one for each obstacle (`distance ≥ d_o`, moving
//! obstacles and pop-up ovals included), within the vehicle's limits.
//!
//! - [`barrier`]: the rows of the barrier condition (over `[f64; D]`),
//! - [`qp`]: the per-UAV quadratic program, solved exactly,
//! - [`Safety`]: the `[safety]` settings.
//!
//! The stage that applies it is [`crate::sim`]'s `shield`.

pub use self::barrier::{
    obstacle_h, obstacle_reach, obstacle_row, pair_h, pair_reach, pair_reach_alone, pair_row,
};
pub use self::qp::{solve, Bounds, Row, Solution};
pub use self::settings::{Filter, Safety, DEFAULT_GAIN};

pub mod barrier;
pub mod qp;
mod settings;
