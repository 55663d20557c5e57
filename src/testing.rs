//! What the unit tests share: a seeded stream of uniform numbers (xorshift64; the
//! tests need varied, reproducible inputs, not statistical quality).

/// Uniform numbers in [0, 1) from `seed` (non-zero), the same sequence on every run.
pub(crate) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}
