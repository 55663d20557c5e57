//! # swarmsmc
//!
//! Decentralized UAV swarm control after "Unmanned aerial vehicle swarm control using
//! potential functions and sliding mode control": Gazi's attraction/repulsion potential
//! (eq. 6), SGC guidance (eqs. 8, 9), point-mass UAVs (eq. 10) under sliding-mode
//! control (eqs. 15 to 24), Khatib obstacle potentials (eq. 33) with exact distances
//! through parry, and pop-up threats reshaped into ovals (eqs. 34 to 36).
//!
//! The physics is plain Rust. The PyO3 bindings live in `bindings` behind the
//! `python` feature, which maturin turns on.

pub mod control;
pub mod decentral;
pub mod dynamics;
pub mod error;
pub mod events;
pub mod guidance;
pub mod interrupt;
pub mod obstacles;
pub mod obstacles3d;
pub mod pool;
pub mod potential;
pub mod safety;
pub mod sim;
pub mod sim3;
pub mod space;

#[cfg(feature = "python")]
mod bindings;
#[cfg(test)]
mod testing;

pub use error::{Error, Result};
