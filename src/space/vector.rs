//! `[f64; D]` arithmetic, and the capped correction `sat_m(k·e)` of eq. (9).

/// A point or vector in D dimensions.
pub type Vector<const D: usize> = [f64; D];

/// `a + b`.
#[inline]
pub fn add<const D: usize>(a: Vector<D>, b: Vector<D>) -> Vector<D> {
    std::array::from_fn(|k| a[k] + b[k])
}

/// `a − b`.
#[inline]
pub fn sub<const D: usize>(a: Vector<D>, b: Vector<D>) -> Vector<D> {
    std::array::from_fn(|k| a[k] - b[k])
}

/// `s·a`.
#[inline]
pub fn scale<const D: usize>(s: f64, a: Vector<D>) -> Vector<D> {
    a.map(|x| s * x)
}

/// `a·b`.
#[inline]
pub fn dot<const D: usize>(a: Vector<D>, b: Vector<D>) -> f64 {
    (0..D).map(|k| a[k] * b[k]).sum()
}

/// `‖a‖` as the root of the sum of squares: coordinates are bounded by ±1e12 ft (the
/// bindings refuse more), so the squares cannot overflow, and this is about ten times
/// faster than chaining `hypot`, which the profile of the 3-D loop was dominated by.
#[inline]
pub fn norm<const D: usize>(a: Vector<D>) -> f64 {
    dot(a, a).sqrt()
}

/// `c = sat_m(k·e)` and its time derivative for `ė`: `k·ė` inside the cap, else
/// `m·(I − ê·êᵀ)·ė/‖e‖` (the planar [`crate::guidance`] form, in D dimensions).
pub fn saturated<const D: usize>(
    k: f64,
    e: Vector<D>,
    ed: Vector<D>,
    m: f64,
) -> (Vector<D>, Vector<D>) {
    let l = norm(e);
    if k * l <= m || l == 0.0 {
        return (scale(k, e), scale(k, ed));
    }
    let u = scale(1.0 / l, e);
    let d = dot(u, ed);
    let g = m / l;
    (scale(m, u), std::array::from_fn(|i| g * (ed[i] - d * u[i])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_rate_is_the_derivative_of_the_cap() {
        // Central difference of sat_m(k·e(t)) along e(t) = e0 + t·ed.
        let (k, m) = (0.5, 40.0);
        let e0 = [300.0, -120.0, 80.0];
        let ed = [-3.0, 7.0, 2.5];
        let (c, cd) = saturated(k, e0, ed, m);
        assert!((norm(c) - m).abs() < 1e-9);
        let h = 1e-4;
        let (cp, _) = saturated(k, add(e0, scale(h, ed)), ed, m);
        let (cm, _) = saturated(k, sub(e0, scale(h, ed)), ed, m);
        for i in 0..3 {
            let fd = (cp[i] - cm[i]) / (2.0 * h);
            assert!((fd - cd[i]).abs() < 1e-6, "{i}: {fd} vs {}", cd[i]);
        }
        let (c, cd) = saturated(k, [10.0, 0.0, 0.0], ed, m);
        assert_eq!((c, cd), ([5.0, 0.0, 0.0], scale(k, ed)));
    }
}
