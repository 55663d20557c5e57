//! Persistent workers for the pair kernel.
//!
//! Spawning threads with `std::thread::scope` costs about 40 µs per step here, and
//! waking a thread blocked on a channel costs tens of µs on this VM. So a worker
//! spins for a short while after each job (the next step usually comes within
//! microseconds) and only then parks. The pool belongs to a [`super::Workspace`] (a
//! simulator owns its workers) and shuts down when the workspace is dropped.

use super::kernel::{run_blocks, Pairs, Simd, C2};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker (or the caller) spins before parking.
const SPIN: Duration = Duration::from_micros(200);

/// Work for one worker: its blocks of rows, and a buffer of `5·N` per block.
struct Job {
    xs: Arc<Vec<f64>>,
    ys: Arc<Vec<f64>>,
    c2: f64,
    inv_c3: f64,
    track: bool,
    level: Simd,
    blocks: Vec<Range<usize>>,
    buf: Vec<f64>,
    /// The caller's interrupt token ([`crate::interrupt::token`]).
    token: u64,
}

/// What the caller and one worker share.
struct Slot {
    /// Bumped by the caller when a job is posted.
    posted: AtomicU64,
    /// Set to `posted` by the worker when the job is done.
    done: AtomicU64,
    shutdown: AtomicBool,
    job: Mutex<Option<Job>>,
    result: Mutex<Option<Vec<f64>>>,
    /// The thread waiting for the result, woken when it is ready.
    caller: Mutex<Option<std::thread::Thread>>,
}

struct Worker {
    slot: Arc<Slot>,
    handle: Option<JoinHandle<()>>,
}

/// A fixed set of workers.
pub(crate) struct Pool {
    workers: Vec<Worker>,
    seq: u64,
    /// Buffers handed back by the workers, reused on the next step.
    pub(crate) bufs: Vec<Vec<f64>>,
    xs: Arc<Vec<f64>>,
    ys: Arc<Vec<f64>>,
}

fn work(job: Job) -> Vec<f64> {
    let mut buf = job.buf;
    crate::interrupt::adopt(job.token);
    {
        let p = Pairs {
            xs: &job.xs,
            ys: &job.ys,
            c2: C2::Uniform(job.c2),
            inv_c3: job.inv_c3,
        };
        run_blocks(job.level, job.track, &p, &job.blocks, &mut buf);
    }
    crate::interrupt::adopt(0);
    buf
}

/// Waits until `ready()` holds: spins for [`SPIN`], then parks in short naps.
fn wait(ready: impl Fn() -> bool) {
    let start = Instant::now();
    while !ready() {
        if start.elapsed() < SPIN {
            std::hint::spin_loop();
        } else {
            std::thread::park_timeout(Duration::from_micros(500));
        }
    }
}

fn worker_loop(slot: Arc<Slot>) {
    let mut seen = 0u64;
    loop {
        wait(|| {
            slot.posted.load(Ordering::Acquire) != seen || slot.shutdown.load(Ordering::Acquire)
        });
        if slot.shutdown.load(Ordering::Acquire) {
            return;
        }
        seen = slot.posted.load(Ordering::Acquire);
        let job = slot.job.lock().ok().and_then(|mut j| j.take());
        let out = job.map(work).unwrap_or_default();
        if let Ok(mut r) = slot.result.lock() {
            *r = Some(out);
        }
        slot.done.store(seen, Ordering::Release);
        if let Some(t) = slot.caller.lock().ok().and_then(|c| c.clone()) {
            t.unpark();
        }
    }
}

impl Pool {
    /// `extra` workers besides the calling thread.
    pub(crate) fn new(extra: usize) -> Option<Self> {
        let mut workers = Vec::with_capacity(extra);
        for _ in 0..extra {
            let slot = Arc::new(Slot {
                posted: AtomicU64::new(0),
                done: AtomicU64::new(0),
                shutdown: AtomicBool::new(false),
                job: Mutex::new(None),
                result: Mutex::new(None),
                caller: Mutex::new(None),
            });
            let s = Arc::clone(&slot);
            let handle = std::thread::Builder::new()
                .name("swarmsmc-kernel".into())
                .spawn(move || worker_loop(s))
                .ok()?;
            workers.push(Worker {
                slot,
                handle: Some(handle),
            });
        }
        Some(Self {
            workers,
            seq: 0,
            bufs: Vec::new(),
            xs: Arc::new(Vec::new()),
            ys: Arc::new(Vec::new()),
        })
    }

    /// Room for `n` shared positions, so that [`Pool::run`] does not allocate them.
    pub(crate) fn try_reserve_positions(&mut self, n: usize) -> crate::Result<()> {
        for v in [&mut self.xs, &mut self.ys] {
            let v = Arc::make_mut(v);
            if v.capacity() < n {
                v.try_reserve_exact(n - v.len())
                    .map_err(|_| crate::Error::OutOfMemory {
                        what: "workspace".into(),
                        bytes: n as u128 * 8,
                    })?;
            }
        }
        Ok(())
    }

    /// Number of threads including the caller.
    pub(crate) fn width(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs the blocks `assign[w]` on worker `w` (for w ≥ 1; `assign[0]` is the
    /// caller's, run by `mine`). Returns each worker's buffer, block-major, or `None`
    /// if a worker died (the caller then runs everything itself).
    pub(crate) fn run(
        &mut self,
        p: &Pairs<'_>,
        c2: f64,
        track: bool,
        level: Simd,
        assign: &[Vec<Range<usize>>],
        mine: impl FnOnce(),
    ) -> Option<Vec<Vec<f64>>> {
        let n = p.xs.len();
        // Refill the shared positions in place (the workers dropped their handles).
        let xs = Arc::make_mut(&mut self.xs);
        xs.clear();
        xs.extend_from_slice(p.xs);
        let ys = Arc::make_mut(&mut self.ys);
        ys.clear();
        ys.extend_from_slice(p.ys);
        self.seq += 1;
        let token = crate::interrupt::token();
        for (w, worker) in self.workers.iter().enumerate() {
            let blocks = assign.get(w + 1).cloned().unwrap_or_default();
            let mut buf = self.bufs.pop().unwrap_or_default();
            buf.resize(blocks.len() * 5 * n, 0.0);
            let job = Job {
                xs: Arc::clone(&self.xs),
                ys: Arc::clone(&self.ys),
                c2,
                inv_c3: p.inv_c3,
                track,
                level,
                blocks,
                buf,
                token,
            };
            *worker.slot.job.lock().ok()? = Some(job);
            *worker.slot.caller.lock().ok()? = Some(std::thread::current());
            worker.slot.posted.store(self.seq, Ordering::Release);
            if let Some(h) = &worker.handle {
                h.thread().unpark();
            }
        }
        mine();
        let mut out = Vec::with_capacity(self.workers.len());
        for worker in &self.workers {
            let alive = || worker.handle.as_ref().is_some_and(|h| !h.is_finished());
            wait(|| worker.slot.done.load(Ordering::Acquire) == self.seq || !alive());
            if worker.slot.done.load(Ordering::Acquire) != self.seq {
                return None;
            }
            out.push(worker.slot.result.lock().ok()?.take()?);
        }
        Some(out)
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.slot.shutdown.store(true, Ordering::Release);
            if let Some(h) = w.handle.take() {
                h.thread().unpark();
                let _ = h.join();
            }
        }
    }
}
