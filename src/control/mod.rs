//! The sliding-mode controller of eqs. (15) to (24), with the inertial-frame
//! correction of docs/paper.md: `u = T(ψ)ᵀ·(ẍ_cmd − FF − u0·σ(s))`.

pub use self::smc::{Gain, Smc};
pub use self::switching::Switching;

mod smc;
mod switching;
