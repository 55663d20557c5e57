//! Stage 5's second-order models: each active UAV advanced over one step (eq. 10's point
//! mass, or issue 14's double integrator), its path length accrued and its next
//! `(sin ψ, cos ψ)` remembered.
//!
//! The work runs in passes over the UAVs rather than UAV after UAV: a step's arithmetic
//! is a chain several divisions deep, and each libm call (`sin_cos`, `hypot`, `atan2`)
//! a long sequence of its own, so that one UAV's chain waiting behind another's calls
//! left the core idle. In passes the out-of-order core overlaps them. Each UAV gets
//! the same operations in the same order: the bits do not change.

use super::sense::Scratch;
use super::swarm::Swarm;
use crate::dynamics::{double_integrator, Integrator, Limits, Uncertainty};
use crate::obstacles::P2;

/// What a step of the second-order models reads.
pub(super) struct Step<'a> {
    pub dt: f64,
    pub lim: &'a Limits,
    pub integ: Integrator,
    pub unc: &'a Uncertainty,
    /// The uncertainty's sin/cos at RK4's three stage times.
    pub trig: [[(f64, f64); 2]; 3],
    /// Each UAV's control.
    pub u: &'a [P2],
    /// Each UAV's uncertainty phases `(cos φ_k, sin φ_k)`.
    pub phase_cs: &'a [[(f64, f64); 2]],
}

/// The distance from `a` to `b`.
pub(super) fn hyp(a: P2, b: P2) -> f64 {
    // Plain sqrt: libm's hypot guards against overflow we cannot have, at 5× the cost.
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

/// The double integrator: every UAV's step arithmetic, then the `hypot` and `atan2` of
/// each result.
pub(super) fn double_integrator(
    s: &Step<'_>,
    sw: &mut Swarm,
    sc: &mut Scratch,
    travel: &mut [f64],
) {
    let vm = s.lim.v_max;
    sc.next.clear();
    for (k, &i) in sw.ids.iter().enumerate() {
        let a = &sw.agents[i];
        let f = s.unc.stages(&s.trig, s.phase_cs[i]);
        // The sense stage's velocity, of this same state.
        let v = [sc.vx[k], sc.vy[k]];
        let next = double_integrator::advance([a.x, a.y], v, s.u[i], &f, s.dt, vm, s.integ);
        sc.next.push(next);
    }
    for (k, &next) in sc.next.iter().enumerate() {
        let i = sw.ids[k];
        let a = &mut sw.agents[i];
        let before = [a.x, a.y];
        double_integrator::settle(a, next, vm);
        travel[i] += hyp(before, [a.x, a.y]);
    }
    finish(s, sw);
}

/// The point mass under RK4, stage by stage over the UAVs (each later stage has a
/// `sin_cos`).
pub(super) fn point_mass_rk4(s: &Step<'_>, sw: &mut Swarm, sc: &mut Scratch, travel: &mut [f64]) {
    let (dt, lim) = (s.dt, s.lim);
    sc.rk4.clear();
    for (k, &i) in sw.ids.iter().enumerate() {
        let f = s.unc.stages(&s.trig, s.phase_cs[i]);
        // The sense stage's (sin ψ, cos ψ), of this same state.
        let k1 = sw.agents[i].rk4_first(sc.trig[k], s.u[i], f[0], lim);
        sc.rk4.push((f, [k1, [0.0; 4], [0.0; 4], [0.0; 4]]));
    }
    for (stage, h, at) in [(1, 0.5 * dt, 1), (2, 0.5 * dt, 1), (3, dt, 2)] {
        for (k, (f, ks)) in sc.rk4.iter_mut().enumerate() {
            let i = sw.ids[k];
            ks[stage] = sw.agents[i].rk4_stage(ks[stage - 1], h, s.u[i], f[at], lim);
        }
    }
    for (k, (_, ks)) in sc.rk4.iter().enumerate() {
        let i = sw.ids[k];
        let a = &mut sw.agents[i];
        let before = [a.x, a.y];
        a.rk4_finish(ks, dt, lim);
        travel[i] += hyp(before, [a.x, a.y]);
    }
    finish(s, sw);
}

/// The point mass under any other integrator, UAV after UAV.
pub(super) fn point_mass(s: &Step<'_>, sw: &mut Swarm, sc: &Scratch, travel: &mut [f64]) {
    for k in 0..sw.ids.len() {
        let i = sw.ids[k];
        let a = &mut sw.agents[i];
        let before = [a.x, a.y];
        let f = s.unc.stages(&s.trig, s.phase_cs[i]);
        // The sense stage's (sin ψ, cos ψ), of this same state.
        a.step_rotated(sc.trig[k], s.u[i], &f, s.dt, s.lim, s.integ);
        travel[i] += hyp(before, [a.x, a.y]);
    }
    finish(s, sw);
}

/// The next sense stage's `(sin ψ, cos ψ)` (and the observations'), and the commanded
/// references a step on.
fn finish(s: &Step<'_>, sw: &mut Swarm) {
    for k in 0..sw.ids.len() {
        sw.remember_trig(sw.ids[k]);
    }
    sw.advance_commands(s.dt, s.lim);
}
