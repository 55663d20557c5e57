//! The altitude of the reference along the horizontal arc length: a climb-limited
//! polyline `(s_k, z_k)` from the planner with each vertex blended by a parabola, so
//! that `z′` is continuous and `z″` bounded (the vertical counterpart of the rounded
//! corners of [`crate::guidance::RoundedPath`]).

use crate::error::{Error, Result};

/// `z(s)`: piecewise linear between the vertices, a parabola of half-width `b_k` around
/// each interior vertex: `z = z_k + m₁·(s − s_k) + (m₂ − m₁)·(s − s_k + b)²/(4b)` on
/// `[s_k − b, s_k + b]`, which meets both legs with their slopes. It departs from the
/// polyline by at most `|m₂ − m₁|·b/4` at the vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    s: Vec<f64>,
    z: Vec<f64>,
    b: Vec<f64>,
}

impl Profile {
    /// A profile through `(s, z)` (s strictly increasing from 0) with blends of at most
    /// `blend` ft (each at most half of either adjacent leg).
    pub fn new(s: Vec<f64>, z: Vec<f64>, blend: f64) -> Result<Self> {
        let bad = |msg: String| Error::invalid("guidance.altitude", msg);
        if s.len() != z.len() || s.is_empty() {
            return Err(bad(format!(
                "needs as many arc lengths as altitudes, at least one (got {} and {})",
                s.len(),
                z.len()
            )));
        }
        if s.iter().chain(&z).any(|v| !v.is_finite()) || !(blend >= 0.0 && blend.is_finite()) {
            return Err(bad(
                "arc lengths, altitudes and the blend must be finite".into()
            ));
        }
        if s.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad("arc lengths must increase strictly".into()));
        }
        let n = s.len();
        let b = (0..n)
            .map(|k| {
                if k == 0 || k + 1 == n {
                    return 0.0;
                }
                (0.5 * blend)
                    .min(0.5 * (s[k] - s[k - 1]))
                    .min(0.5 * (s[k + 1] - s[k]))
            })
            .collect();
        Ok(Self { s, z, b })
    }

    /// A level profile at `z`.
    pub fn level(z: f64) -> Self {
        Self {
            s: vec![0.0],
            z: vec![z],
            b: vec![0.0],
        }
    }

    fn slope(&self, k: usize) -> f64 {
        (self.z[k + 1] - self.z[k]) / (self.s[k + 1] - self.s[k])
    }

    /// `(z, dz/ds, d²z/ds²)` at `s` (held level beyond either end).
    pub fn eval(&self, s: f64) -> (f64, f64, f64) {
        let n = self.s.len();
        if n == 1 || s <= self.s[0] {
            return (self.z[0], 0.0, 0.0);
        }
        if s >= self.s[n - 1] {
            return (self.z[n - 1], 0.0, 0.0);
        }
        // The vertex nearest below s, and whether s is inside its blend or the next's.
        let k = self.s.partition_point(|&v| v <= s) - 1;
        for j in [k, k + 1] {
            if j == 0 || j + 1 >= n {
                continue;
            }
            let (b, sk) = (self.b[j], self.s[j]);
            if b > 0.0 && (s - sk).abs() < b {
                let (m1, m2) = (self.slope(j - 1), self.slope(j));
                let u = s - sk + b;
                return (
                    self.z[j] + m1 * (s - sk) + (m2 - m1) * u * u / (4.0 * b),
                    m1 + (m2 - m1) * u / (2.0 * b),
                    (m2 - m1) / (2.0 * b),
                );
            }
        }
        let m = self.slope(k);
        (self.z[k] + m * (s - self.s[k]), m, 0.0)
    }

    /// The highest altitude on the profile.
    pub fn max_altitude(&self) -> f64 {
        self.z.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blends_are_c1_and_their_curvature_is_the_finite_difference() {
        let p = Profile::new(
            vec![0.0, 1000.0, 3000.0, 3500.0, 6000.0],
            vec![500.0, 500.0, 852.0, 852.0, 300.0],
            800.0,
        )
        .unwrap();
        let h = 1e-3;
        let mut s = 0.5;
        while s < 6000.0 {
            let (z, d, dd) = p.eval(s);
            let (zp, dp, _) = p.eval(s + h);
            let (zm, dm, _) = p.eval(s - h);
            assert!(((zp - zm) / (2.0 * h) - d).abs() < 1e-6, "z' at {s}");
            assert!(((dp - dm) / (2.0 * h) - dd).abs() < 1e-6, "z'' at {s}");
            assert!(z.is_finite());
            s += 7.3;
        }
        // Continuity of z' across each blend's edges.
        for (sk, b) in [(1000.0, 400.0), (3000.0, 250.0), (3500.0, 250.0)] {
            for e in [sk - b, sk + b] {
                let (_, a, _) = p.eval(e - 1e-9);
                let (_, c, _) = p.eval(e + 1e-9);
                assert!((a - c).abs() < 1e-6);
            }
        }
        // Far from the vertices it is the polyline.
        assert!((p.eval(2000.0).0 - (500.0 + 352.0 * 0.5)).abs() < 1e-9);
        assert_eq!(p.eval(-5.0), (500.0, 0.0, 0.0));
        assert_eq!(p.eval(7000.0), (300.0, 0.0, 0.0));
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(Profile::new(vec![0.0, 0.0], vec![1.0, 2.0], 10.0).is_err());
        assert!(Profile::new(vec![0.0], vec![], 10.0).is_err());
        assert!(Profile::new(vec![0.0, 1.0], vec![1.0, f64::NAN], 10.0).is_err());
    }
}
