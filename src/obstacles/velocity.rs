//! How fast anything in the world may move (an obstacle, a sensing zone): a bound that
//! keeps a run inside the ±1e12 ft world that coordinates are limited to.

use super::P2;
use crate::error::{Error, Result};

/// The fastest an obstacle may move, ft/s (about 900 times the speed of sound). Much
/// faster, it leaves the ±1e12 ft world that coordinates are limited to within a run,
/// and later calls (a relocation's planning, the viewer) fail on its position instead.
pub const MAX_OBSTACLE_SPEED: f64 = 1e6;

/// Checks an obstacle velocity: finite, each component within ±[`MAX_OBSTACLE_SPEED`].
pub fn check_velocity(key: &str, v: P2) -> Result<()> {
    for (i, &c) in v.iter().enumerate() {
        if !(c.is_finite() && c.abs() <= MAX_OBSTACLE_SPEED) {
            return Err(Error::invalid(
                format!("{key}[{i}]"),
                format!(
                    "must be finite and within ±{MAX_OBSTACLE_SPEED:e} ft/s (faster, the \
                     obstacle leaves the ±1e12 ft world within a run), got {c}"
                ),
            ));
        }
    }
    Ok(())
}
