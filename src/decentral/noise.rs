//! Counter-based random numbers: every draw is a pure function of its key
//! (seed, stream, step, two agent indices, axis), hashed with SplitMix64's finaliser
//! (Steele, Lea & Flood 2014). No generator state is carried, so a draw does not
//! depend on which draws came before it, on the evaluation order, or on the threads.

/// What a draw is for; each has its own sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// UAV `i`'s measurement of UAV `j`'s relative position.
    UavPosition = 1,
    /// UAV `i`'s measurement of UAV `j`'s relative velocity.
    UavVelocity = 2,
    /// UAV `i`'s measurement of the obstacles around it.
    Obstacle = 3,
    /// UAV `i`'s own position in a GPS-denied zone.
    Gps = 4,
    /// Whether the message from `i` to `j` is lost.
    Loss = 5,
}

#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[inline(always)]
fn hash(seed: u64, stream: Stream, step: u64, i: u64, j: u64, axis: u64) -> u64 {
    let mut h = mix(seed ^ mix(stream as u64));
    h = mix(h ^ step);
    h = mix(h ^ i);
    h = mix(h ^ j);
    mix(h ^ axis)
}

/// A uniform number in [0, 1) (53 bits) for the key.
#[inline]
pub fn uniform(seed: u64, stream: Stream, step: u64, i: u64, j: u64, axis: u64) -> f64 {
    (hash(seed, stream, step, i, j, axis) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number for the key (Box–Muller on two hashed uniforms).
#[inline]
pub fn normal(seed: u64, stream: Stream, step: u64, i: u64, j: u64, axis: u64) -> f64 {
    let u1 = uniform(seed, stream, step, i, j, 2 * axis);
    let u2 = uniform(seed, stream, step, i, j, 2 * axis + 1);
    // 1 − u1 is in (0, 1]: the logarithm is finite.
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `D` independent standard normals for the key, one per axis, times `sigma`.
#[inline]
pub fn normals<const D: usize>(
    sigma: f64,
    seed: u64,
    stream: Stream,
    step: u64,
    i: u64,
    j: u64,
) -> [f64; D] {
    let mut out = [0.0; D];
    if sigma > 0.0 {
        for (k, o) in out.iter_mut().enumerate() {
            *o = sigma * normal(seed, stream, step, i, j, k as u64);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_have_unit_variance_and_no_correlation_between_axes_or_keys() {
        let n = 200_000u64;
        let (mut s, mut s2, mut sxy, mut slag) = (0.0, 0.0, 0.0, 0.0);
        let mut prev = 0.0;
        for k in 0..n {
            let [x, y] = normals::<2>(1.0, 7, Stream::UavPosition, k, 3, 4);
            s += x;
            s2 += x * x;
            sxy += x * y;
            slag += x * prev;
            prev = x;
        }
        let nf = n as f64;
        // Standard errors: 1/√n ≈ 0.0022 for the mean and the correlations.
        assert!((s / nf).abs() < 0.01, "mean {}", s / nf);
        assert!((s2 / nf - 1.0).abs() < 0.015, "variance {}", s2 / nf);
        assert!((sxy / nf).abs() < 0.01, "axes {}", sxy / nf);
        assert!((slag / nf).abs() < 0.01, "steps {}", slag / nf);
    }

    #[test]
    fn a_draw_depends_on_every_part_of_its_key() {
        let base = uniform(1, Stream::Loss, 2, 3, 4, 0);
        assert_eq!(base, uniform(1, Stream::Loss, 2, 3, 4, 0));
        for other in [
            uniform(2, Stream::Loss, 2, 3, 4, 0),
            uniform(1, Stream::Gps, 2, 3, 4, 0),
            uniform(1, Stream::Loss, 3, 3, 4, 0),
            uniform(1, Stream::Loss, 2, 4, 3, 0),
            uniform(1, Stream::Loss, 2, 3, 4, 1),
        ] {
            assert_ne!(base, other);
        }
    }
}
