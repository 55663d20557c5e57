//! The `[safety]` dict (resolved by the scenario layer) into [`Safety`]. Conversion only.

use super::dict::{f64_or, get_opt, get_str, known_keys};
use super::errors::invalid;
use crate::safety::{Filter, Safety};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The `[safety]` dict; `distance` defaults to `near_miss` (sim.near_miss_distance).
pub(crate) fn parse_safety(d: &Bound<'_, PyDict>, near_miss: f64) -> PyResult<Safety> {
    let k = "safety";
    known_keys(
        d,
        k,
        &[
            "filter",
            "distance",
            "obstacle_distance",
            "gain",
            "commanded",
        ],
    )?;
    let filter = match get_opt(d, "filter")? {
        None => Filter::None,
        Some(_) => match get_str(d, "filter")?.as_str() {
            "none" => Filter::None,
            "cbf" => Filter::Cbf,
            s => {
                return Err(invalid(
                    "safety.filter",
                    format!("must be \"none\" or \"cbf\", got {s:?}"),
                ))
            }
        },
    };
    let commanded = match get_opt(d, "commanded")? {
        None => true,
        Some(v) => v
            .extract::<bool>()
            .map_err(|_| invalid("safety.commanded", "must be true or false"))?,
    };
    Ok(Safety {
        filter,
        distance: f64_or(d, "distance", k, near_miss)?,
        obstacle_distance: f64_or(d, "obstacle_distance", k, 0.0)?,
        gain: f64_or(d, "gain", k, crate::safety::DEFAULT_GAIN)?,
        commanded,
    })
}
