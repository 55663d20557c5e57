//! The closed loop: UAVs (eq. 10) under sliding-mode control (eqs. 15 to 24), the swarm
//! and obstacle potentials (eqs. 6 and 33), SGC guidance (eqs. 8 and 9) and pop-up
//! reshaping (eqs. 34 to 36), stepped at a fixed `dt`, in a world that may change in
//! flight (moving and added obstacles, formation changes, relocation, outside commands).

pub use self::change::{check_controller, check_formation, Change, Scheduled, Spacing};
pub use self::communicate::{Comms, EstimateStats};
pub use self::config::{Failure, SimConfig};
pub use self::episode::{Ending, Episode, RewardWeights, StepOut};
pub use self::formation::Blend;
pub use self::kinematic::{aggregate, aggregate_until, kinematic_rhs};
pub use self::mission::{Arrival, Mission};
pub use self::model::Model;
pub use self::observe::{observe, observe_rows, ObserveSpec, OBS_BOUND};
pub use self::obstacle_spec::ObstacleSpec;
pub use self::perceive::Perception;
pub use self::popup::oval;
pub use self::recorder::Recorder;
pub use self::shield::{Shield, ShieldCounts, CHANGED, INFEASIBLE, KEPT};
pub use self::simulator::{MinDistances, Simulator, MAX_STEPS};
pub use self::slots::Slots;
pub use self::swarm::{Commanded, Swarm};
pub use self::trackers::{LimitCounts, Trackers, MAX_COLLISION_EVENTS};
pub use self::world::{Obstacle, World};
pub use crate::events::{Event, EventKind};
pub use crate::obstacles::{check_velocity, MAX_OBSTACLE_SPEED};

mod change;
mod communicate;
mod config;
mod episode;
mod formation;
mod integrate;
mod kinematic;
mod law;
mod mission;
mod model;
mod observe;
mod obstacle_spec;
mod perceive;
mod popup;
mod recorder;
mod sense;
mod shield;
mod simulator;
mod slots;
mod swarm;
mod timeline;
mod trackers;
mod world;
