//! The switching function σ(s), applied component by component.

/// `sign(s)` of eq. (22), or a boundary-layer substitute of width φ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Switching {
    /// `sign(s)`: ideal sliding, chatters in discrete time.
    Sign,
    /// `sat(s/φ)`: linear inside the layer |s| ≤ φ.
    Sat(f64),
    /// `tanh(s/φ)`.
    Tanh(f64),
}

impl Switching {
    /// σ of one component.
    #[inline]
    pub fn apply(&self, s: f64) -> f64 {
        match *self {
            Switching::Sign => {
                if s > 0.0 {
                    1.0
                } else if s < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Switching::Sat(phi) => (s / phi).clamp(-1.0, 1.0),
            Switching::Tanh(phi) => (s / phi).tanh(),
        }
    }
}
