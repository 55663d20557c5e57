//! The frames kept of a 3-D run (every `record_every`-th step), row-major.

/// Arrays with a leading time axis; N UAVs, 3 coordinates.
#[derive(Debug, Clone, Default)]
pub struct Recorder3 {
    /// UAVs.
    pub n: usize,
    /// (T,) s.
    pub t: Vec<f64>,
    /// (T, N, 3) ft.
    pub positions: Vec<f64>,
    /// (T, N, 3) ft/s.
    pub velocities: Vec<f64>,
    /// (T, N) ft/s.
    pub speeds: Vec<f64>,
    /// (T, N) ψ, rad.
    pub headings: Vec<f64>,
    /// (T, N) γ, rad.
    pub flight_path: Vec<f64>,
    /// (T, N, 3): u (body frame for the point mass, inertial otherwise).
    pub controls: Vec<f64>,
    /// (T, N, 3): the sliding variable s of eq. (15).
    pub sliding: Vec<f64>,
    /// (T, 3): the SGC (NaN once no UAV is left).
    pub sgc: Vec<f64>,
    /// (T, 3): the reference point.
    pub reference: Vec<f64>,
    /// (T, N).
    pub active: Vec<bool>,
}

impl Recorder3 {
    /// The number of frames.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no frame is kept.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}
