//! Where the virtual target of a path is (eq. 9's reference), as a speed profile along
//! the path: the paper's constant speed, or a ramp that starts and stops smoothly for
//! vehicles that can hover (issue 14).

/// A speed ramp: the target speeds up from `v_start` to the mission speed at `accel`,
/// and slows at `accel` to a stop at the path's end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// ft/s², > 0.
    pub accel: f64,
    /// Speed of the target where the path starts, ft/s (≥ 0).
    pub v_start: f64,
}

/// The virtual target at time `t` on a path of length `len`: its arc length, speed and
/// rate of speed `(s, v, v̇)`.
///
/// - `ramp = None`: `speed` from the start to the end, then 0 (the paper).
/// - `Some(Ramp { accel: a, v_start: v_s })`: from `v_s` at `+a` up to the cruise speed
///   `v_c = min(speed, √(a·len + v_s²/2))` (the highest that still stops at the end),
///   then at `v_c`, then at `−a` to a stop exactly at `len`. A target too fast to stop
///   in `len` (`v_s² > 2·a·len`) brakes from the start and stops at the end at once.
///
/// `s` may run past `len` (the path clamps it); `v = 0` once there. The target is still
/// under way while `s < len`, even at `v = 0` when it starts from rest.
pub fn target(len: f64, speed: f64, ramp: Option<Ramp>, t: f64) -> (f64, f64, f64) {
    let Some(Ramp { accel: a, v_start }) = ramp.filter(|r| r.accel > 0.0) else {
        let s = speed * t;
        return (s, if s < len { speed } else { 0.0 }, 0.0);
    };
    if len.is_nan() || len <= 0.0 || t.is_nan() {
        return (len.max(0.0), 0.0, 0.0);
    }
    let vs = v_start.clamp(0.0, speed.max(0.0));
    let vc = speed.min((a * len + 0.5 * vs * vs).sqrt()).max(vs);
    if vc <= 0.0 {
        return (len, 0.0, 0.0);
    }
    // Speeding up: t_a, d_a; cruising from d_a to the braking point d_a + vc·t_c.
    let t_a = (vc - vs) / a;
    let d_a = (vc * vc - vs * vs) / (2.0 * a);
    let t_c = ((len - vc * vc / (2.0 * a) - d_a) / vc).max(0.0);
    let t = t.max(0.0);
    let (s, v, dv) = if t < t_a {
        (vs * t + 0.5 * a * t * t, vs + a * t, a)
    } else if t <= t_a + t_c {
        (d_a + vc * (t - t_a), vc, 0.0)
    } else {
        let tau = t - t_a - t_c;
        if tau >= vc / a {
            return (len, 0.0, 0.0); // stopped at the end
        }
        (
            d_a + vc * t_c + vc * tau - 0.5 * a * tau * tau,
            vc - a * tau,
            -a,
        )
    };
    // At rest at the start (v = 0) it has not arrived: it is about to speed up.
    if s < len {
        (s, v, dv)
    } else {
        (len, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: f64 = 4.0;

    fn ramp(v_start: f64) -> Option<Ramp> {
        Some(Ramp { accel: A, v_start })
    }

    /// The speed never jumps by more than `a·dt` between samples `dt` apart, and the
    /// target stops at `len` at the closed-form time.
    fn continuous_and_stops(len: f64, speed: f64, vs: f64, t_stop: f64) {
        let dt = 0.01;
        let mut last = target(len, speed, ramp(vs), 0.0).1;
        assert!((last - vs.min(speed)).abs() < 1e-12, "starts at {last}");
        let mut k = 1;
        while (k as f64) * dt < t_stop + 1.0 {
            let (s, v, _) = target(len, speed, ramp(vs), k as f64 * dt);
            assert!(
                (v - last).abs() <= A * dt + 1e-9,
                "speed jumps at {}",
                k as f64 * dt
            );
            assert!(s <= len && v >= 0.0);
            last = v;
            k += 1;
        }
        let (s, v, _) = target(len, speed, ramp(vs), t_stop - 1e-9);
        assert!(
            (len - s).abs() < 1e-6 && v.abs() < 1e-6,
            "{s} {v} at {t_stop}"
        );
        assert_eq!(target(len, speed, ramp(vs), t_stop + 1e-6), (len, 0.0, 0.0));
    }

    #[test]
    fn from_rest_to_a_stop_on_a_long_path() {
        // Trapezoid: up 7.5 s (112.5 ft), cruise (3000 − 225)/30 s, down 7.5 s.
        let t_stop = 7.5 + (3000.0 - 225.0) / 30.0 + 7.5;
        continuous_and_stops(3000.0, 30.0, 0.0, t_stop);
        let (s, v, dv) = target(3000.0, 30.0, ramp(0.0), 2.0);
        assert!((s - 8.0).abs() < 1e-12 && (v - 8.0).abs() < 1e-12 && dv == A);
    }

    #[test]
    fn a_short_path_is_a_triangle_and_a_fast_start_brakes_at_once() {
        // 50 ft from rest: peak √(a·L) = √200, up and down in 2·√200/4 s.
        continuous_and_stops(50.0, 30.0, 0.0, 2.0 * 200f64.sqrt() / A);
        // From 20 ft/s on 50 ft: peak √(200 + 200) = 20: no speeding up, braking from 0.
        continuous_and_stops(50.0, 30.0, 20.0, 5.0);
    }

    #[test]
    fn from_rest_it_starts_at_the_start_not_the_end() {
        // Regression: v = 0 at t = 0 once read as "stopped", which put the target at
        // the path's end.
        assert_eq!(target(3000.0, 30.0, ramp(0.0), 0.0), (0.0, 0.0, A));
    }

    #[test]
    fn without_a_ramp_it_is_the_papers_constant_speed() {
        assert_eq!(target(1000.0, 200.0, None, 2.0), (400.0, 200.0, 0.0));
        assert_eq!(target(1000.0, 200.0, None, 6.0), (1200.0, 0.0, 0.0));
    }
}
