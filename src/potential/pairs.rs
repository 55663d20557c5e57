//! The input every pass over the pairs of eq. (6) shares: positions in
//! structure-of-arrays form and the repulsion magnitudes `c2` (uniform, or one per pair
//! for a formation), with `1/c3`. Its own file so that the kernel, the fused pass and
//! the cell list all read it without reading each other.

/// The per-pair repulsion magnitudes `c2`.
#[derive(Clone, Copy)]
pub(crate) enum C2<'a> {
    Uniform(f64),
    /// Row-major N×N.
    Matrix(&'a [f64]),
}

/// What one pass over a block of rows needs.
#[derive(Clone, Copy)]
pub(crate) struct Pairs<'a> {
    pub xs: &'a [f64],
    pub ys: &'a [f64],
    pub c2: C2<'a>,
    pub inv_c3: f64,
}
