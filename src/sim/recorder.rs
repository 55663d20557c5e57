//! Preallocated storage of the recorded frames.

use crate::error::{Error, Result};

/// Recorded frames, each field a flat row-major array.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// Number of UAVs.
    pub n: usize,
    /// Times, (T,).
    pub t: Vec<f64>,
    /// (T, N, 2).
    pub positions: Vec<f64>,
    /// (T, N, 2).
    pub velocities: Vec<f64>,
    /// (T, N).
    pub speeds: Vec<f64>,
    /// (T, N).
    pub headings: Vec<f64>,
    /// (T, N, 2), u1 and u2 as applied.
    pub controls: Vec<f64>,
    /// (T, N, 2), s of eq. (15).
    pub sliding: Vec<f64>,
    /// (T, 2).
    pub sgc: Vec<f64>,
    /// (T, 2).
    pub reference: Vec<f64>,
    /// (T, N), whether each UAV is still in the swarm.
    pub active: Vec<bool>,
    /// (T, N, 2): each UAV's own estimate of the SGC (NaN out of the swarm).
    pub estimates: Vec<f64>,
    /// (T,): connected groups of the sensing graph.
    pub components: Vec<u32>,
    /// (T, N, 2): the swarm law's command before the safety filter.
    pub nominal: Vec<f64>,
    /// (T, N): what the safety filter did (0 kept, 1 changed, 2 infeasible).
    pub safety: Vec<u8>,
}

fn reserve<T>(v: &mut Vec<T>, n: usize) -> Result<()> {
    v.try_reserve_exact(n).map_err(|_| {
        Error::invalid(
            "sim.record_every",
            format!("cannot allocate the recording ({n} values); raise record_every"),
        )
    })
}

impl Recorder {
    /// Room for `frames` frames of `n` UAVs, allocated now so that the loop never allocates.
    pub fn with_capacity(n: usize, frames: usize) -> Result<Self> {
        let bytes = (frames as f64) * (n as f64) * 15.2 * 8.0;
        if bytes > 16e9 {
            return Err(Error::invalid(
                "sim.record_every",
                format!("the recording would need {:.1} GB ({frames} frames of {n} UAVs); raise record_every", bytes * 1e-9),
            ));
        }
        let mut r = Recorder {
            n,
            ..Default::default()
        };
        reserve(&mut r.t, frames)?;
        reserve(&mut r.positions, frames * n * 2)?;
        reserve(&mut r.velocities, frames * n * 2)?;
        reserve(&mut r.speeds, frames * n)?;
        reserve(&mut r.headings, frames * n)?;
        reserve(&mut r.controls, frames * n * 2)?;
        reserve(&mut r.sliding, frames * n * 2)?;
        reserve(&mut r.sgc, frames * 2)?;
        reserve(&mut r.reference, frames * 2)?;
        reserve(&mut r.active, frames * n)?;
        reserve(&mut r.estimates, frames * n * 2)?;
        reserve(&mut r.components, frames)?;
        reserve(&mut r.nominal, frames * n * 2)?;
        reserve(&mut r.safety, frames * n)?;
        Ok(r)
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}
