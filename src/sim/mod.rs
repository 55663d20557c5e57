//! The closed loop: UAVs (eq. 10) under sliding-mode control (eqs. 15 to 24), the swarm
//! and obstacle potentials (eqs. 6 and 33), SGC guidance (eqs. 8 and 9) and pop-up
//! reshaping (eqs. 34 to 36), stepped at a fixed `dt`.

pub use self::config::{Failure, Model, ObstacleSpec, SimConfig};
pub use self::events::{Event, EventKind};
pub use self::kinematic::{aggregate, aggregate_until, kinematic_rhs};
pub use self::popup::oval;
pub use self::recorder::Recorder;
pub use self::simulator::{MinDistances, Simulator};

mod config;
mod events;
mod kinematic;
mod popup;
mod recorder;
mod simulator;
