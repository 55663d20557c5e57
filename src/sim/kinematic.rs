//! The kinematic swarm of eq. (9): `ẋ_i = −∇_{x_i}(J_swarm + J_obs) + ẋ_cmd`.

use crate::dynamics::Integrator;
use crate::error::{Error, Result};
use crate::guidance::Guidance;
use crate::potential::{threads, ObstacleField, SwarmPotential, Workspace};

/// Writes `ẋ` of eq. (9) for every agent into `(ox, oy)`. The command comes from
/// `guidance` at time `t` for the swarm's current centroid. `gx, gy` are scratch and
/// hold the total gradient afterwards.
#[allow(clippy::too_many_arguments)]
pub fn kinematic_rhs(
    pot: &SwarmPotential,
    field: &ObstacleField,
    guidance: &Guidance,
    t: f64,
    xs: &[f64],
    ys: &[f64],
    gx: &mut [f64],
    gy: &mut [f64],
    ox: &mut [f64],
    oy: &mut [f64],
    ws: &mut Workspace,
    threads: usize,
) {
    pot.gradient_with(xs, ys, gx, gy, None, ws, threads);
    add_obstacles(field, xs, ys, gx, gy);
    let n = xs.len().max(1) as f64;
    let c = [xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n];
    // The SGC velocity is not needed for ẋ_cmd itself (only for ẍ_cmd).
    let cmd = guidance.command(t, c, [0.0, 0.0]);
    for i in 0..xs.len() {
        ox[i] = -gx[i] + cmd.v[0];
        oy[i] = -gy[i] + cmd.v[1];
    }
}

/// Adds `∇J_obs` to the gradients.
pub(crate) fn add_obstacles(
    field: &ObstacleField,
    xs: &[f64],
    ys: &[f64],
    gx: &mut [f64],
    gy: &mut [f64],
) {
    if field.is_empty() {
        return;
    }
    for i in 0..xs.len() {
        let mut g = [gx[i], gy[i]];
        field.accumulate([xs[i], ys[i]], &mut g, |_, _| {});
        gx[i] = g[0];
        gy[i] = g[1];
    }
}

/// Scratch space for one kinematic step.
#[derive(Debug, Clone, Default)]
pub(crate) struct KinematicWork {
    gx: Vec<f64>,
    gy: Vec<f64>,
    k: [Vec<f64>; 8],
    tx: Vec<f64>,
    ty: Vec<f64>,
    ws: Workspace,
    pub(crate) threads: usize,
}

impl KinematicWork {
    pub(crate) fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Self {
            gx: z.clone(),
            gy: z.clone(),
            k: std::array::from_fn(|_| z.clone()),
            tx: z.clone(),
            ty: z,
            ws: Workspace::default(),
            threads: threads(),
        }
    }

    /// One step of eq. (9) in place. `(k1x, k1y)`, if given, is ẋ at the start of the
    /// step (already computed by the caller).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step(
        &mut self,
        pot: &SwarmPotential,
        field: &ObstacleField,
        guidance: &Guidance,
        integ: Integrator,
        t: f64,
        dt: f64,
        xs: &mut [f64],
        ys: &mut [f64],
        k1: Option<(&[f64], &[f64])>,
    ) {
        let n = xs.len();
        for v in self
            .k
            .iter_mut()
            .chain([&mut self.gx, &mut self.gy, &mut self.tx, &mut self.ty])
        {
            v.resize(n, 0.0);
        }
        let threads = self.threads;
        let rhs = |t: f64,
                   x: &[f64],
                   y: &[f64],
                   g: [&mut Vec<f64>; 2],
                   k: [&mut [f64]; 2],
                   ws: &mut Workspace| {
            let ([gx, gy], [kx, ky]) = (g, k);
            kinematic_rhs(pot, field, guidance, t, x, y, gx, gy, kx, ky, ws, threads);
        };
        let [k1x, k1y, ..] = &mut self.k;
        match k1 {
            Some((a, b)) => {
                k1x.copy_from_slice(a);
                k1y.copy_from_slice(b);
            }
            None => rhs(
                t,
                xs,
                ys,
                [&mut self.gx, &mut self.gy],
                [k1x, k1y],
                &mut self.ws,
            ),
        }
        if integ == Integrator::Euler {
            for i in 0..n {
                xs[i] += dt * k1x[i];
                ys[i] += dt * k1y[i];
            }
            return;
        }
        // Stages 2 to 4 of RK4: each from the state moved along the last stage's slope
        // (by dt/2, dt/2, then dt), evaluated at t + dt/2, t + dt/2 and t + dt.
        for (s, c) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
            let (done, next) = self.k.split_at_mut(2 * s);
            let (kx, ky, h) = (&done[2 * s - 2], &done[2 * s - 1], c * dt);
            for i in 0..n {
                self.tx[i] = xs[i] + h * kx[i];
                self.ty[i] = ys[i] + h * ky[i];
            }
            let [nx, ny, ..] = next else { unreachable!() };
            let g = [&mut self.gx, &mut self.gy];
            rhs(t + h, &self.tx, &self.ty, g, [nx, ny], &mut self.ws);
        }
        let [k1x, k1y, k2x, k2y, k3x, k3y, k4x, k4y] = &self.k;
        let h = dt / 6.0;
        for i in 0..n {
            xs[i] += h * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i]);
            ys[i] += h * (k1y[i] + 2.0 * k2y[i] + 2.0 * k3y[i] + k4y[i]);
        }
    }
}

/// Integrates eq. (9) with a constant command for `steps` steps and returns the
/// positions of every step, initial state included, as a row-major `(steps+1, N, 2)` array.
#[allow(clippy::too_many_arguments)]
pub fn aggregate(
    x0: &[[f64; 2]],
    pot: &SwarmPotential,
    v_cmd: [f64; 2],
    dt: f64,
    steps: usize,
    field: &ObstacleField,
    integ: Integrator,
) -> Result<Vec<f64>> {
    aggregate_until(x0, pot, v_cmd, dt, steps, field, integ, || false).map(|(v, _)| v)
}

/// [`aggregate`], asking `stop()` every 64 steps whether to give up (the bindings check
/// for Ctrl-C there). Returns the positions so far and whether it stopped early.
#[allow(clippy::too_many_arguments)]
pub fn aggregate_until(
    x0: &[[f64; 2]],
    pot: &SwarmPotential,
    v_cmd: [f64; 2],
    dt: f64,
    steps: usize,
    field: &ObstacleField,
    integ: Integrator,
    mut stop: impl FnMut() -> bool,
) -> Result<(Vec<f64>, bool)> {
    crate::error::positive("dt", dt)?;
    pot.check_count(x0.len())?;
    let n = x0.len();
    if n == 0 {
        // Nothing moves: the answer is (steps+1, 0, 2) of nothing, without looping.
        return Ok((Vec::new(), false));
    }
    let total = (steps + 1).checked_mul(n * 2).ok_or_else(|| {
        Error::invalid(
            "steps",
            format!("{steps} steps of {n} agents do not fit in memory"),
        )
    })?;
    let mut out: Vec<f64> = Vec::new();
    out.try_reserve_exact(total).map_err(|_| {
        Error::invalid(
            "steps",
            format!(
                "{steps} steps of {n} agents need {} GB",
                total as f64 * 8e-9
            ),
        )
    })?;
    let mut xs: Vec<f64> = x0.iter().map(|p| p[0]).collect();
    let mut ys: Vec<f64> = x0.iter().map(|p| p[1]).collect();
    let origin = crate::potential::swarm_centroid(&xs, &ys);
    let guidance = Guidance::Constant {
        v: v_cmd,
        origin: [origin.0, origin.1],
    };
    let mut work = KinematicWork::new(n);
    let push = |out: &mut Vec<f64>, xs: &[f64], ys: &[f64]| {
        for i in 0..n {
            out.push(xs[i]);
            out.push(ys[i]);
        }
    };
    push(&mut out, &xs, &ys);
    for k in 0..steps {
        if k % 64 == 63 && stop() {
            return Ok((out, true));
        }
        work.step(
            pot,
            field,
            &guidance,
            integ,
            k as f64 * dt,
            dt,
            &mut xs,
            &mut ys,
            None,
        );
        if let Some(i) = (0..n).find(|&i| !(xs[i].is_finite() && ys[i].is_finite())) {
            return Err(Error::Simulation {
                t: (k + 1) as f64 * dt,
                agent: i,
                what: "position is not finite".into(),
            });
        }
        push(&mut out, &xs, &ys);
    }
    Ok((out, false))
}
