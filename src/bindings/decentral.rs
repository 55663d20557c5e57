//! `[sensing]`, `[communication]` and `[[zone]]` dicts (resolved by the scenario layer)
//! into [`Sensing`], [`Communication`] and [`ZoneSpec`]. Conversion only.

use super::convert::pair;
use super::dict::{f64_or, get, get_opt, get_str, known_keys, opt_f64};
use super::errors::invalid;
use super::shapes::extract_shape;
use crate::decentral::{Communication, ConsensusGains, Sensing, SgcMode, ZoneEffect, ZoneSpec};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The `[sensing]` dict (`range` None for unlimited, `rate` None for every step).
pub(crate) fn parse_sensing(d: &Bound<'_, PyDict>) -> PyResult<Sensing> {
    let k = "sensing";
    known_keys(d, k, &["range", "position_noise", "velocity_noise", "rate"])?;
    Ok(Sensing {
        range: f64_or(d, "range", k, f64::INFINITY)?,
        position_noise: f64_or(d, "position_noise", k, 0.0)?,
        velocity_noise: f64_or(d, "velocity_noise", k, 0.0)?,
        rate: opt_f64(d, "rate", k)?,
    })
}

/// The `[communication]` dict.
pub(crate) fn parse_communication(d: &Bound<'_, PyDict>) -> PyResult<Communication> {
    let k = "communication";
    let keys = [
        "sgc", "range", "latency", "loss", "rate", "leak", "kp", "ki",
    ];
    known_keys(d, k, &keys)?;
    let sgc = match get_opt(d, "sgc")? {
        None => SgcMode::Exact,
        Some(_) => match get_str(d, "sgc")?.as_str() {
            "exact" => SgcMode::Exact,
            "consensus" => SgcMode::Consensus,
            s => {
                return Err(invalid(
                    "communication.sgc",
                    format!("must be \"exact\" or \"consensus\", got {s:?}"),
                ))
            }
        },
    };
    let g = ConsensusGains::default();
    Ok(Communication {
        sgc,
        range: f64_or(d, "range", k, f64::INFINITY)?,
        latency: f64_or(d, "latency", k, 0.0)?,
        loss: f64_or(d, "loss", k, 0.0)?,
        rate: opt_f64(d, "rate", k)?,
        gains: ConsensusGains {
            leak: f64_or(d, "leak", k, g.leak)?,
            kp: f64_or(d, "kp", k, g.kp)?,
            ki: f64_or(d, "ki", k, g.ki)?,
        },
    })
}

/// One zone dict: `shape`, `effect`, and optionally `position_noise`, `appear_at`,
/// `disappear_at`, `velocity`.
pub(crate) fn parse_zone(d: &Bound<'_, PyDict>, key: &str) -> PyResult<ZoneSpec> {
    let keys = [
        "shape",
        "effect",
        "position_noise",
        "appear_at",
        "disappear_at",
        "velocity",
    ];
    known_keys(d, key, &keys)?;
    let shape = extract_shape(&get(d, "shape")?, &format!("{key}.shape"))?;
    let effect = match get_str(d, "effect")?.as_str() {
        "jamming" => ZoneEffect::Jamming,
        "gps_denied" => ZoneEffect::GpsDenied {
            position_noise: f64_or(d, "position_noise", key, 100.0)?,
        },
        s => {
            return Err(invalid(
                &format!("{key}.effect"),
                format!("must be \"jamming\" or \"gps_denied\", got {s:?}"),
            ))
        }
    };
    let velocity = match get_opt(d, "velocity")? {
        Some(v) => pair(&v, &format!("{key}.velocity"))?,
        None => [0.0; 2],
    };
    Ok(ZoneSpec {
        shape,
        effect,
        appear_at: opt_f64(d, "appear_at", key)?,
        disappear_at: opt_f64(d, "disappear_at", key)?,
        velocity,
    })
}
