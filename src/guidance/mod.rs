//! Guidance of the swarm geometry centre (SGC, eq. 8): the command `ẋ_cmd` of eq. (9)
//! and its derivative `ẍ_cmd`, used by the sliding surface (eq. 15) and the control law.

pub use self::orbit::Orbit;
pub use self::path::{PathPoint, RoundedPath};
pub use self::ramp::{target, Ramp};
pub use self::sgc::{Command, Guidance};

mod orbit;
mod path;
mod ramp;
mod sgc;
