//! `Batch`: K independent episodes of one configuration, stepped in one call with the
//! GIL released and the copies spread over the batch's persistent [`Pool`]. Each copy
//! is stepped by one thread alone, so the results do not depend on the thread count.

use super::config::parse_config;
use super::convert::{points, thread_count};
use super::errors::{invalid, IntoPy};
use crate::obstacles::P2;
use crate::pool::Pool;
use crate::sim::{
    observe, observe_rows, Ending, Episode, ObserveSpec, RewardWeights, SimConfig, Simulator,
    StepOut,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The per-copy outputs of one batched step, row-major (K × N × ...): the batch's own
/// vectors, or the caller's numpy buffers ([`PyBatch::step_into`]).
struct Outputs<'a> {
    obs: &'a mut [f32],
    /// Each UAV's observation row ends with its in-the-swarm flag.
    flagged: bool,
    reward: &'a mut [f64],
    terminated: &'a mut [bool],
    collided: &'a mut [bool],
    terms: &'a mut [f64],
    ending: &'a mut [i8],
}

fn ending_code(e: Ending) -> i8 {
    match e {
        Ending::Running => 0,
        Ending::Terminated => 1,
        Ending::Truncated => 2,
    }
}

/// K episodes of one scenario.
#[pyclass(name = "Batch", module = "swarmsmc._core")]
pub(crate) struct PyBatch {
    /// The configuration's simulator before its first step: a reset is a copy of it,
    /// placed at the copy's positions ([`Simulator::placed`]); its configuration is
    /// the batch's.
    template: Simulator,
    eps: Vec<Episode>,
    spec: ObserveSpec,
    weights: RewardWeights,
    repeat: u64,
    threads: usize,
    /// Workers for `threads > 1`, kept for the batch's life.
    pool: Option<Pool>,
}

fn positive_count(v: i64, key: &str) -> PyResult<usize> {
    usize::try_from(v)
        .ok()
        .filter(|&k| k >= 1)
        .ok_or_else(|| invalid(key, format!("must be ≥ 1, got {v}")))
}

fn finite_pos(v: f64, key: &str) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, format!("must be finite and > 0, got {v}")))
    }
}

/// Free address space kept in hand while copying episodes: each copy is made only
/// once this much could be reserved, so a copy (far smaller) never meets an allocation
/// failure, which would abort the interpreter.
const HEADROOM: usize = 64 << 20;

/// `k` clones of `ep`, or `MemoryError` naming `copies` when memory runs out first.
/// A clone allocates infallibly (every vector of the simulator); so before each, room
/// of `headroom` bytes is reserved and released (the check costs one unused mapping),
/// and the copies stop while the allocator can still answer.
fn try_copies(ep: Episode, k: usize, headroom: usize) -> crate::Result<Vec<Episode>> {
    let mut eps = crate::error::try_with_capacity::<Episode>("copies", k)?;
    let room = |made: usize| {
        let mut probe: Vec<u8> = Vec::new();
        probe
            .try_reserve_exact(headroom)
            .map_err(|_| crate::Error::OutOfMemory {
                what: format!("copies (memory ran out after {made} of {k} episodes)"),
                bytes: headroom as u128,
            })
    };
    for made in 1..k {
        room(made)?;
        eps.push(ep.clone());
    }
    eps.push(ep);
    Ok(eps)
}

fn new_episode(cfg: SimConfig) -> PyResult<Episode> {
    let mut sim = Simulator::new(cfg).py_err()?;
    // One thread per copy: the batch spreads copies over threads instead.
    sim.set_threads(1);
    Ok(Episode::new(sim))
}

impl PyBatch {
    fn n(&self) -> usize {
        self.template.config().positions.len()
    }

    fn skip_flags(&self, skip: Option<Vec<bool>>) -> PyResult<Vec<bool>> {
        let k = self.eps.len();
        let skip = skip.unwrap_or_else(|| vec![false; k]);
        if skip.len() != k {
            return Err(invalid(
                "skip",
                format!("need one flag per copy ({k}), got {}", skip.len()),
            ));
        }
        Ok(skip)
    }

    fn copy_index(&self, k: i64) -> PyResult<usize> {
        usize::try_from(k)
            .ok()
            .filter(|&k| k < self.eps.len())
            .ok_or_else(|| invalid("copy", format!("must be in 0..{}, got {k}", self.eps.len())))
    }

    /// The action as inertial accelerations: as given, or with `scale`, actions in
    /// [-1, 1] (clipped) times `scale` (the environments' "accel" action, the same
    /// arithmetic as `np.clip(a, -1, 1) * scale`).
    fn accel(&self, a: &Bound<'_, PyAny>, scale: Option<f64>) -> PyResult<Vec<P2>> {
        let arr: PyReadonlyArrayDyn<'_, f64> = a
            .extract()
            .map_err(|_| invalid("action", "must be a float64 array"))?;
        let want = [self.eps.len(), self.n(), 2];
        if arr.shape() != want {
            return Err(invalid(
                "action",
                format!("must have shape {want:?}, got {:?}", arr.shape()),
            ));
        }
        let v = arr.as_array();
        let flat: Vec<f64> = match scale {
            Some(k) => v.iter().map(|x| x.clamp(-1.0, 1.0) * k).collect(),
            None => v.iter().copied().collect(),
        };
        if let Some(i) = flat.iter().position(|x| !x.is_finite()) {
            return Err(invalid(
                "action",
                format!("must be finite, got {} at flat index {i}", flat[i]),
            ));
        }
        Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
    }

    /// Steps every copy that is still running; fills `out`. The copies are cut into
    /// `threads` chunks, run on the batch's persistent pool (the calling thread takes
    /// its share; one copy, or one thread, wakes no worker).
    fn step_all(&mut self, accel: &[P2], skip: &[bool], out: Outputs<'_>) -> crate::Result<()> {
        let (n, d) = (self.n(), self.spec.dim() + out.flagged as usize);
        let per = self.eps.len().div_ceil(self.threads.max(1));
        let how = How {
            spec: self.spec,
            weights: self.weights,
            repeat: self.repeat,
            n,
            d,
            flagged: out.flagged,
        };
        let chunks: Vec<Chunk<'_>> = self
            .eps
            .chunks_mut(per)
            .zip(accel.chunks(per * n))
            .zip(out.obs.chunks_mut(per * n * d))
            .zip(out.reward.chunks_mut(per * n))
            .zip(out.terminated.chunks_mut(per * n))
            .zip(out.collided.chunks_mut(per * n))
            .zip(out.terms.chunks_mut(per * n * RewardWeights::N))
            .zip(out.ending.chunks_mut(per))
            .zip(skip.chunks(per))
            .map(
                |(
                    (((((((eps, accel), obs), reward), terminated), collided), terms), ending),
                    skip,
                )| {
                    Chunk {
                        eps,
                        accel,
                        obs,
                        reward,
                        terminated,
                        collided,
                        terms,
                        ending,
                        skip,
                    }
                },
            )
            .collect();
        let mut jobs: Vec<(Chunk<'_>, crate::Result<()>)> =
            chunks.into_iter().map(|c| (c, Ok(()))).collect();
        let run = |_: usize, part: &mut [(Chunk<'_>, crate::Result<()>)]| {
            for (c, r) in part {
                *r = run_chunk(c, &how);
            }
        };
        // One chunk per thread, on the batch's persistent pool (a fork and join costs
        // about a microsecond, not the ~40 µs of spawning threads per call).
        match self.pool.as_mut() {
            Some(pool) if jobs.len() > 1 => pool.run_chunks(&mut jobs, 1, &run),
            _ => run(0, &mut jobs),
        }
        jobs.into_iter().try_for_each(|(_, r)| r)
    }
}

/// What every copy of a step shares.
#[derive(Clone, Copy)]
struct How {
    spec: ObserveSpec,
    weights: RewardWeights,
    repeat: u64,
    n: usize,
    /// Floats per UAV row of the observation (with the flag, if `flagged`).
    d: usize,
    flagged: bool,
}

/// Consecutive copies and their rows of the outputs.
struct Chunk<'a> {
    eps: &'a mut [Episode],
    accel: &'a [P2],
    obs: &'a mut [f32],
    reward: &'a mut [f64],
    terminated: &'a mut [bool],
    collided: &'a mut [bool],
    terms: &'a mut [f64],
    ending: &'a mut [i8],
    skip: &'a [bool],
}

/// Steps the running copies of `c` (those not skipped) and observes all of them.
fn run_chunk(c: &mut Chunk<'_>, how: &How) -> crate::Result<()> {
    let (n, d) = (how.n, how.d);
    for (k, ep) in c.eps.iter_mut().enumerate() {
        let r = k * n..(k + 1) * n;
        let t = RewardWeights::N;
        let o = StepOut {
            reward: &mut c.reward[r.clone()],
            terminated: &mut c.terminated[r.clone()],
            collided: &mut c.collided[r.clone()],
            terms: &mut c.terms[r.start * t..r.end * t],
        };
        if !c.skip[k] && ep.ending() == Ending::Running {
            ep.step(&c.accel[r], how.repeat, &how.weights, o)?;
        } else {
            // Every row is written (the caller's buffers may be uninitialised).
            o.reward.fill(0.0);
            o.terminated.fill(false);
            o.collided.fill(false);
            o.terms.fill(0.0);
        }
        c.ending[k] = ending_code(ep.ending());
        let rows = &mut c.obs[k * n * d..(k + 1) * n * d];
        observe_rows(&ep.sim, &how.spec, rows, how.flagged);
    }
    Ok(())
}

/// A writable numpy array of `T` for an output, or an error naming `what`.
fn buffer<'py, T: numpy::Element>(
    a: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<numpy::PyReadwriteArrayDyn<'py, T>> {
    let arr = a.cast::<PyArrayDyn<T>>().map_err(|_| {
        invalid(
            what,
            format!("must be a numpy array of {}", std::any::type_name::<T>()),
        )
    })?;
    arr.try_readwrite()
        .map_err(|_| invalid(what, "must be writable and not borrowed elsewhere"))
}

fn expect_shape(got: &[usize], want: &[usize], what: &str) -> PyResult<()> {
    if got == want {
        Ok(())
    } else {
        Err(invalid(
            what,
            format!("must have shape {want:?}, got {got:?}"),
        ))
    }
}

fn contiguous<'a, T: numpy::Element>(
    a: &'a mut numpy::PyReadwriteArrayDyn<'_, T>,
    what: &str,
) -> PyResult<&'a mut [T]> {
    // `as_slice_mut` takes a Fortran-ordered array too, whose rows would be wrong.
    if !a.is_c_contiguous() {
        return Err(invalid(what, "must be C-contiguous"));
    }
    a.as_slice_mut()
        .map_err(|_| invalid(what, "must be C-contiguous"))
}

/// One reset job: the episode, its initial positions (None: the template's own), and
/// the outcome.
type Renewal<'a> = (&'a mut Episode, Option<Vec<P2>>, PyResult<()>);

/// Each job's episode starts over from `template` at its positions, on the pool's
/// threads (each on one thread, so the episodes do not depend on the count). A job
/// whose placing fails keeps its episode and says why.
fn renew(template: &Simulator, jobs: &mut [Renewal<'_>], pool: Option<&mut Pool>) {
    let make = |_: usize, part: &mut [Renewal<'_>]| {
        for (ep, block, r) in part {
            let sim = match block.take() {
                Some(p) => template.placed(&p),
                None => Ok(template.clone()),
            };
            match sim {
                // The old episode is freed here, and the next job's copy reuses its
                // memory: one episode more at a time, not K.
                Ok(sim) => **ep = Episode::new(sim),
                Err(e) => *r = Err(e).py_err(),
            }
        }
    };
    match pool {
        Some(p) if jobs.len() > 1 => {
            let per = jobs.len().div_ceil(p.width());
            p.run_chunks(jobs, per, &make);
        }
        _ => make(0, jobs),
    }
}

fn arr<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), v)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

type StepResult<'py> = (
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<f64>>,
    Bound<'py, PyArrayDyn<bool>>,
    Bound<'py, PyArrayDyn<bool>>,
    Bound<'py, PyArrayDyn<i8>>,
    Bound<'py, PyArrayDyn<f64>>,
);

/// The reward's weights (one per term of [`RewardWeights::TERMS`], finite) and scales
/// (finite, > 0), checked.
fn reward_weights(
    w: Vec<f64>,
    spacing: f64,
    clearance: f64,
    accel: f64,
) -> PyResult<RewardWeights> {
    let n = RewardWeights::N;
    let w: [f64; RewardWeights::N] = w.try_into().map_err(|w: Vec<f64>| {
        invalid(
            "reward",
            format!(
                "need {n} weights ({}), got {}",
                RewardWeights::TERMS.join(", "),
                w.len()
            ),
        )
    })?;
    for (v, key) in w.iter().zip(RewardWeights::TERMS) {
        if !v.is_finite() {
            return Err(invalid(
                &format!("reward.{key}"),
                format!("must be finite, got {v}"),
            ));
        }
    }
    Ok(RewardWeights {
        w,
        spacing: finite_pos(spacing, "spacing")?,
        clearance: finite_pos(clearance, "clearance")?,
        accel_scale: finite_pos(accel, "accel_scale")?,
    })
}

/// Copy-major (K × ...) rows of one measure per episode, as an array of `shape`.
fn rows<'py>(
    py: Python<'py>,
    eps: &[Episode],
    shape: &[usize],
    f: impl Fn(&Episode) -> Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    arr(py, eps.iter().flat_map(f).collect(), shape)
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(signature = (config, copies, repeat, neighbours, obstacles, pos_scale, vel_scale, weights, spacing, clearance, accel_scale, threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config: &Bound<'_, PyDict>,
        copies: i64,
        repeat: i64,
        neighbours: i64,
        obstacles: i64,
        pos_scale: f64,
        vel_scale: f64,
        weights: Vec<f64>,
        spacing: f64,
        clearance: f64,
        accel_scale: f64,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let base = parse_config(config)?;
        let k = positive_count(copies, "copies")?;
        let repeat = positive_count(repeat, "repeat")? as u64;
        let count = |v: i64, key: &str| {
            usize::try_from(v).map_err(|_| invalid(key, format!("must be ≥ 0, got {v}")))
        };
        let spec = ObserveSpec {
            neighbours: count(neighbours, "neighbours")?,
            obstacles: count(obstacles, "obstacles")?,
            pos_scale: finite_pos(pos_scale, "pos_scale")?,
            vel_scale: finite_pos(vel_scale, "vel_scale")?,
        };
        let weights = reward_weights(weights, spacing, clearance, accel_scale)?;
        let threads = match threads {
            Some(t) => thread_count(t, 1)?,
            None => crate::potential::threads(),
        }
        .min(k);
        let n = base.positions.len();
        if spec.neighbours > n.saturating_sub(1) {
            return Err(invalid(
                "neighbours",
                format!(
                    "must be ≤ {} (the other UAVs of a swarm of {n}), got {}",
                    n.saturating_sub(1),
                    spec.neighbours
                ),
            ));
        }
        let mut template = Simulator::new(base.clone()).py_err()?;
        // One thread per copy: the batch spreads copies over threads instead.
        template.set_threads(1);
        let ep = Episode::new(template.clone());
        let headroom = HEADROOM.max(n.saturating_mul(16 << 10));
        Ok(Self {
            eps: try_copies(ep, k, headroom).py_err()?,
            template,
            spec,
            weights,
            repeat,
            threads,
            pool: (threads > 1).then(|| Pool::new(threads - 1)),
        })
    }

    /// The reward's terms, in the order of the weights and of each UAV's row of terms.
    #[staticmethod]
    fn reward_terms() -> Vec<&'static str> {
        RewardWeights::TERMS.to_vec()
    }

    /// Copies in the batch.
    #[getter]
    fn copies(&self) -> usize {
        self.eps.len()
    }

    /// UAVs per copy.
    #[getter]
    fn n_agents(&self) -> usize {
        self.n()
    }

    /// Floats per UAV observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.spec.dim()
    }

    /// Observed values are clamped to ±this.
    #[getter]
    fn obs_bound(&self) -> f64 {
        crate::sim::OBS_BOUND
    }

    /// Core steps per environment step.
    #[getter]
    fn repeat(&self) -> u64 {
        self.repeat
    }

    /// Threads the copies are spread over.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Copy `copy` starts over from the configuration, with these initial positions
    /// ((N, 2), ft) and headings ((N,), rad) if given.
    #[pyo3(signature = (copy, positions = None, headings = None))]
    fn reset(
        &mut self,
        copy: i64,
        positions: Option<&Bound<'_, PyAny>>,
        headings: Option<Vec<f64>>,
    ) -> PyResult<()> {
        let k = self.copy_index(copy)?;
        let mut cfg = self.template.config().clone();
        if let Some(p) = positions {
            let p = points(p, "positions")?;
            if p.len() != self.n() {
                return Err(invalid(
                    "positions",
                    format!("need {} rows, got {}", self.n(), p.len()),
                ));
            }
            cfg.positions = p;
        }
        if let Some(h) = headings {
            if h.len() != self.n() || h.iter().any(|x| !x.is_finite()) {
                return Err(invalid(
                    "headings",
                    format!("need {} finite angles", self.n()),
                ));
            }
            cfg.headings = h;
        }
        self.eps[k] = new_episode(cfg)?;
        Ok(())
    }

    /// Every UAV's observation, (K, N, obs_dim) float32.
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let (n, d) = (self.n(), self.spec.dim());
        let mut out =
            crate::error::try_filled("observation", self.eps.len() * n * d, 0f32).py_err()?;
        for (ep, o) in self.eps.iter().zip(out.chunks_exact_mut(n * d)) {
            observe(&ep.sim, &self.spec, o);
        }
        arr(py, out, &[self.eps.len(), n, d])
    }

    /// Every active UAV of every running copy tracks `action[k, i]` (ft/s², inertial)
    /// for `repeat` core steps. Returns (obs (K, N, D) float32, reward (K, N),
    /// terminated (K, N), collided (K, N), ending (K,): 0 running, 1 terminated,
    /// 2 truncated, terms (K, N, T): each UAV's unweighted reward terms in the order of
    /// `Batch.reward_terms()`). Copies that had ended, and those where `skip` (K,) is true, are
    /// left as they are (reward and terms 0; their observation is returned).
    #[pyo3(signature = (action, skip = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
        skip: Option<Vec<bool>>,
    ) -> PyResult<StepResult<'py>> {
        let accel = self.accel(action, None)?;
        let (k, n, d) = (self.eps.len(), self.n(), self.spec.dim());
        let skip = self.skip_flags(skip)?;
        let filled = |what: &str, len: usize| crate::error::try_filled(what, len, 0.0).py_err();
        let flags = |len: usize| crate::error::try_filled("step flags", len, false).py_err();
        let mut obs = crate::error::try_filled("observation", k * n * d, 0f32).py_err()?;
        let mut reward = filled("reward", k * n)?;
        let (mut terminated, mut collided) = (flags(k * n)?, flags(k * n)?);
        let mut terms = filled("reward terms", k * n * RewardWeights::N)?;
        let mut ending = crate::error::try_filled("ending", k, 0i8).py_err()?;
        let out = Outputs {
            obs: &mut obs,
            flagged: false,
            reward: &mut reward,
            terminated: &mut terminated,
            collided: &mut collided,
            terms: &mut terms,
            ending: &mut ending,
        };
        py.detach(|| self.step_all(&accel, &skip, out)).py_err()?;
        Ok((
            arr(py, obs, &[k, n, d])?,
            arr(py, reward, &[k, n])?,
            arr(py, terminated, &[k, n])?,
            arr(py, collided, &[k, n])?,
            arr(py, ending, &[k])?,
            arr(py, terms, &[k, n, RewardWeights::N])?,
        ))
    }

    /// [`PyBatch::step`] with the outputs written into the caller's arrays, `out` =
    /// (obs, reward, terminated, collided, ending, terms), each C-contiguous with the
    /// dtype and shape `step` returns; `obs` may also be (K, N, D + 1) float32, each
    /// row then ending with the UAV's in-the-swarm flag (1 or 0), as the environments
    /// observe. With `scale`, `action` holds actions in [-1, 1] (clipped) and the
    /// accelerations are `action · scale`. Nothing is allocated per copy.
    #[pyo3(signature = (action, out, skip = None, scale = None))]
    fn step_into(
        &mut self,
        py: Python<'_>,
        action: &Bound<'_, PyAny>,
        out: &Bound<'_, PyTuple>,
        skip: Option<Vec<bool>>,
        scale: Option<f64>,
    ) -> PyResult<()> {
        if let Some(v) = scale {
            finite_pos(v, "scale")?;
        }
        let accel = self.accel(action, scale)?;
        let skip = self.skip_flags(skip)?;
        let (k, n, d) = (self.eps.len(), self.n(), self.spec.dim());
        if out.len() != 6 {
            return Err(invalid(
                "out",
                format!(
                    "need 6 arrays (obs, reward, terminated, collided, ending, terms), got {}",
                    out.len()
                ),
            ));
        }
        let item = |i: usize| out.get_item(i);
        let mut obs = buffer::<f32>(&item(0)?, "out[0] (obs)")?;
        let flagged = obs.shape() == [k, n, d + 1];
        if !flagged {
            expect_shape(obs.shape(), &[k, n, d], "out[0] (obs)")?;
        }
        let mut reward = buffer::<f64>(&item(1)?, "out[1] (reward)")?;
        let mut terminated = buffer::<bool>(&item(2)?, "out[2] (terminated)")?;
        let mut collided = buffer::<bool>(&item(3)?, "out[3] (collided)")?;
        let mut ending = buffer::<i8>(&item(4)?, "out[4] (ending)")?;
        let mut terms = buffer::<f64>(&item(5)?, "out[5] (terms)")?;
        expect_shape(reward.shape(), &[k, n], "out[1] (reward)")?;
        expect_shape(terminated.shape(), &[k, n], "out[2] (terminated)")?;
        expect_shape(collided.shape(), &[k, n], "out[3] (collided)")?;
        expect_shape(ending.shape(), &[k], "out[4] (ending)")?;
        expect_shape(terms.shape(), &[k, n, RewardWeights::N], "out[5] (terms)")?;
        let out = Outputs {
            obs: contiguous(&mut obs, "out[0] (obs)")?,
            flagged,
            reward: contiguous(&mut reward, "out[1] (reward)")?,
            terminated: contiguous(&mut terminated, "out[2] (terminated)")?,
            collided: contiguous(&mut collided, "out[3] (collided)")?,
            terms: contiguous(&mut terms, "out[5] (terms)")?,
            ending: contiguous(&mut ending, "out[4] (ending)")?,
        };
        py.detach(|| self.step_all(&accel, &skip, out)).py_err()
    }

    /// The copies in `copies` start over from the configuration, in one call (spread
    /// over the batch's threads), with these initial positions ((M, N, 2) ft, one
    /// (N, 2) block per listed copy) if given: `reset(copy, positions)` for each.
    #[pyo3(signature = (copies, positions = None))]
    fn reset_copies(
        &mut self,
        py: Python<'_>,
        copies: Vec<i64>,
        positions: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let ks = copies
            .iter()
            .map(|&c| self.copy_index(c))
            .collect::<PyResult<Vec<usize>>>()?;
        let n = self.n();
        // Extracted here, not by the signature, so that a float32 array or a list is
        // refused by name (PyO3's own error says "'ndarray' object is not an instance
        // of 'ndarray'").
        let positions: Option<PyReadonlyArrayDyn<'_, f64>> = positions
            .map(|p| {
                p.extract().map_err(|_| {
                    invalid(
                        "positions",
                        format!("must be a float64 array of shape {:?}", [ks.len(), n, 2]),
                    )
                })
            })
            .transpose()?;
        let pos: Option<Vec<f64>> = match &positions {
            None => None,
            Some(p) => {
                expect_shape(p.shape(), &[ks.len(), n, 2], "positions")?;
                let v: Vec<f64> = p.as_array().iter().copied().collect();
                if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    return Err(invalid(
                        "positions",
                        format!("must be finite, got {} at flat index {i}", v[i]),
                    ));
                }
                Some(v)
            }
        };
        let mut slot_of = vec![None; self.eps.len()];
        for (m, &k) in ks.iter().enumerate() {
            if slot_of[k].replace(m).is_some() {
                return Err(invalid("copies", format!("copy {k} is listed twice")));
            }
        }
        let block = |m: usize| -> Option<Vec<P2>> {
            pos.as_ref().map(|p| {
                p[m * 2 * n..(m + 1) * 2 * n]
                    .chunks_exact(2)
                    .map(|c| [c[0], c[1]])
                    .collect()
            })
        };
        // Every block was checked above (count, finite), so placing cannot fail (a copy
        // it failed for would keep its episode and the call say why): each copy is
        // replaced in place, so memory for K new episodes beside K old is never needed.
        let mut jobs: Vec<Renewal<'_>> = self
            .eps
            .iter_mut()
            .zip(&slot_of)
            .filter_map(|(ep, m)| m.map(|m| (ep, block(m), Ok(()))))
            .collect();
        let (template, pool) = (&self.template, self.pool.as_mut());
        py.detach(|| renew(template, &mut jobs, pool));
        jobs.into_iter().try_for_each(|(_, _, r)| r)
    }

    /// Which UAVs are still in the swarm, (K, N).
    fn active<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let v: Vec<bool> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.active().to_vec())
            .collect();
        arr(py, v, &[self.eps.len(), self.n()])
    }

    /// Per copy and UAV, the steps flown so far whose command the safety filter changed
    /// and those of them with no safe command, (K, N, 2) ([`crate::sim::Shield`]).
    fn shield_counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u64>>> {
        let v: Vec<u64> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.shield().per_uav.iter().flatten().copied())
            .collect();
        arr(py, v, &[self.eps.len(), self.n(), 2])
    }

    /// Positions, (K, N, 2) ft.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.agents().iter().flat_map(|a| [a.x, a.y]))
            .collect();
        arr(py, v, &[self.eps.len(), self.n(), 2])
    }

    /// Each UAV's own SGC estimate, (K, N, 2) ft ([`crate::sim::Simulator::sgc_estimates`]:
    /// the true SGC now under "exact"; NaN out of the swarm).
    fn sgc_estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.sgc_estimates().into_iter().flatten())
            .collect();
        arr(py, v, &[self.eps.len(), self.n(), 2])
    }

    /// Headings, (K, N) rad.
    fn headings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.speeds_headings().map(|(_, h)| h))
            .collect();
        arr(py, v, &[self.eps.len(), self.n()])
    }

    /// Speeds, (K, N) ft/s.
    fn speeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.speeds_headings().map(|(s, _)| s))
            .collect();
        arr(py, v, &[self.eps.len(), self.n()])
    }

    /// Seconds each UAV spent inside danger areas, (K, N).
    fn danger_time<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self
            .eps
            .iter()
            .flat_map(|e| e.sim.trackers().danger_time.clone())
            .collect();
        arr(py, v, &[self.eps.len(), self.n()])
    }

    /// Core steps taken by each copy, (K,).
    fn steps_taken(&self) -> Vec<u64> {
        self.eps.iter().map(|e| e.sim.steps_taken()).collect()
    }

    /// What a reward function sees of every copy now, as arrays (K × ...): `velocities`
    /// (K, N, 2) ft/s; `sgc`, `sgc_velocity`, `reference` (p_ref), `reference_velocity`
    /// (ẋ_cmd) (K, 2), NaN where no UAV is left; `progress` (K, N) ft along the mission;
    /// `nearest_uav` and `clearance` (K, N) ft (infinite where there is none).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (k, n) = (self.eps.len(), self.n());
        let d = PyDict::new(py);
        let vel = |e: &Episode| e.sim.agents().iter().flat_map(|a| a.velocity()).collect();
        d.set_item("velocities", rows(py, &self.eps, &[k, n, 2], vel)?)?;
        let names = ["sgc", "sgc_velocity", "reference", "reference_velocity"];
        for (m, name) in names.iter().enumerate() {
            let f = |e: &Episode| {
                e.sgc_and_reference()
                    .map_or(vec![f64::NAN; 2], |s| s[m].to_vec())
            };
            d.set_item(*name, rows(py, &self.eps, &[k, 2], f)?)?;
        }
        for (m, name) in ["progress", "nearest_uav", "clearance"].iter().enumerate() {
            let f = |e: &Episode| (0..n).map(|i| e.measures(i)[m]).collect();
            d.set_item(*name, rows(py, &self.eps, &[k, n], f)?)?;
        }
        Ok(d)
    }

    /// Copy `copy`'s obstacles where they are now: whether each is present (M,) and
    /// its offset from where it was defined (M, 2) ft (moving ones move).
    fn obstacles_now<'py>(
        &self,
        py: Python<'py>,
        copy: i64,
    ) -> PyResult<(Vec<bool>, Bound<'py, PyArrayDyn<f64>>)> {
        let sim = &self.eps[self.copy_index(copy)?].sim;
        let obs = &sim.world().obstacles;
        let t = sim.time();
        let present = obs.iter().map(|o| o.present()).collect();
        let off = obs.iter().flat_map(|o| o.offset(t)).collect();
        Ok((present, arr(py, off, &[obs.len(), 2])?))
    }

    /// Simulated time of each copy, s.
    fn times(&self) -> Vec<f64> {
        self.eps.iter().map(|e| e.sim.time()).collect()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyBatch>()?;
    Ok(())
}
