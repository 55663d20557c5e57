//! Decentralized in fact: what each UAV measures of the others and of the obstacles
//! ([`Sensing`]), the links over which UAVs talk ([`Communication`], [`Links`]), the
//! estimate each UAV keeps of the swarm's geometry centre ([`Consensus`]), and the
//! areas that jam links or deny GPS ([`Zone`]).
//!
//! Everything here is written over `[f64; D]` vectors so that it carries into 3-D;
//! the simulator instantiates it with `D = 2`. Every random draw is a counter-based
//! hash of (seed, stream, step, agents, axis) ([`noise`]), so results do not depend on
//! the order of evaluation or the thread count.

pub use self::buckets::Buckets;
pub use self::components::components;
pub use self::consensus::{Consensus, ConsensusGains, Heard};
pub use self::links::{Communication, Links, MessageCounts, SgcMode};
pub use self::neighbours::Neighbours;
pub use self::noise::{normal, normals, uniform, Stream};
pub use self::sensing::Sensing;
pub use self::zones::{Zone, ZoneEffect, ZoneSpec, Zones};

mod buckets;
mod components;
mod consensus;
mod links;
mod neighbours;
mod noise;
mod sensing;
mod zones;
