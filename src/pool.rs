//! A persistent fork-join pool on std threads: the pair kernel's blocks, and any other
//! fixed set of independent tasks (a batch of environment copies).
//!
//! - **Fixed assignment.** [`Pool::run`] runs the task indices `0..tasks` on the caller
//!   and the workers, task `i` on thread `i % w` (thread 0 is the caller, `w` the number
//!   of threads taking part), each thread in increasing index order. Which thread runs a
//!   task never depends on timing, and a caller that writes each task's results into its
//!   own output (by task index) and combines them in index order gets the same bits for
//!   any pool width.
//! - **Cheap wake-ups.** Spawning threads with `std::thread::scope` costs about 40 µs per
//!   call on the 2-vCPU CI machine, and waking a thread blocked in the kernel costs
//!   tens of µs there. So a worker spins for [`SPIN`] after each job (the next call
//!   usually comes within microseconds) and only then parks, and the caller spins the
//!   same way for the workers to finish: a fork-join in a tight loop costs about a µs
//!   (`cargo bench --bench pool`).
//! - **Borrowed data.** The task closure may borrow from the caller's stack: `run` does
//!   not return, and does not unwind, before every worker has finished with it (see the
//!   soundness argument on [`Pool::run`]).
//! - **Panics** in a task are caught on the thread that ran it and raised again in the
//!   caller, after every thread is done, with [`std::panic::resume_unwind`]. The pool
//!   stays usable.
//! - **Interrupts.** The workers [`crate::interrupt::adopt`] the caller's token for the
//!   duration of a call, so kernels that poll see the caller's Ctrl-C.
//! - Dropping the pool stops and joins its workers.

use std::any::Any;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::{JoinHandle, Thread};
use std::time::{Duration, Instant};

/// How long a worker spins for the next job (and the caller for the workers) before
/// parking.
pub const SPIN: Duration = Duration::from_micros(200);

/// A panic payload, carried from the thread that ran the task to the caller.
type Payload = Box<dyn Any + Send + 'static>;

/// The task closure with its lifetime erased (see [`Pool::run`] for why that is sound).
type ErasedTask = *const (dyn Fn(usize) + Sync + 'static);

/// One worker's part of a call.
struct Job {
    /// Valid until the worker publishes `done` for this job.
    f: ErasedTask,
    tasks: usize,
    /// This worker's thread index (1 ..) and the number of threads taking part.
    index: usize,
    width: usize,
    /// The caller's interrupt token ([`crate::interrupt::token`]).
    token: u64,
    /// Woken when the job is done.
    caller: Thread,
}

// SAFETY: `f` points to a `Sync` closure (so calling it from another thread is allowed)
// that outlives the job: `Pool::run` waits for `done` before it returns. The other
// fields are `Send`.
unsafe impl Send for Job {}

/// An atomic on its own cache line pair, so that the caller's and the worker's flags
/// do not share one (adjacent-line prefetch moves lines in pairs).
#[repr(align(128))]
struct Line(AtomicU64);

/// What the caller and one worker share.
struct Slot {
    /// The sequence number of the latest job posted to this worker.
    posted: Line,
    /// The sequence number of the latest job it finished.
    done: Line,
    shutdown: AtomicBool,
    job: Mutex<Option<Job>>,
    /// The first panic of the worker's tasks in the latest job.
    panic: Mutex<Option<Payload>>,
}

struct Worker {
    slot: Arc<Slot>,
    handle: Option<JoinHandle<()>>,
}

/// A fixed set of worker threads for fork-join calls ([`Pool::run`]).
pub struct Pool {
    workers: Vec<Worker>,
    /// Sequence number of the latest call.
    seq: u64,
    /// The workers asked for ([`Pool::new`]).
    extra: usize,
    /// The process whose threads the workers are: a child made by `fork` (Python's
    /// `os.fork`, `multiprocessing`'s default start method on Linux) has none of them,
    /// so a call there would wait for ever on workers that do not exist.
    pid: u32,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // Nothing panics while one of the pool's locks is held; a poisoned lock still
    // holds consistent data.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Waits until `ready()` holds: spins for [`SPIN`], then parks in short naps (an
/// `unpark` ends a nap at once).
fn wait(ready: impl Fn() -> bool) {
    let start = Instant::now();
    while !ready() {
        if start.elapsed() < SPIN {
            std::hint::spin_loop();
        } else {
            std::thread::park_timeout(Duration::from_millis(5));
        }
    }
}

/// Runs the tasks `first, first + width, …` below `tasks`, stopping at the first panic.
fn run_share(f: &(dyn Fn(usize) + Sync), tasks: usize, first: usize, width: usize) {
    let mut i = first;
    while i < tasks {
        f(i);
        i += width;
    }
}

fn worker_loop(slot: Arc<Slot>) {
    let mut seen = 0u64;
    loop {
        wait(|| {
            slot.posted.0.load(Ordering::Acquire) != seen || slot.shutdown.load(Ordering::Acquire)
        });
        if slot.shutdown.load(Ordering::Acquire) {
            return;
        }
        seen = slot.posted.0.load(Ordering::Acquire);
        let Some(job) = lock(&slot.job).take() else {
            slot.done.0.store(seen, Ordering::Release);
            continue;
        };
        crate::interrupt::adopt(job.token);
        // SAFETY: the caller of `Pool::run` keeps the closure alive until it sees
        // `done == seen`, which is published below, after the last use of `f`.
        let f = unsafe { &*job.f };
        let r = catch_unwind(AssertUnwindSafe(|| {
            run_share(f, job.tasks, job.index, job.width)
        }));
        crate::interrupt::adopt(0);
        if let Err(p) = r {
            *lock(&slot.panic) = Some(p);
        }
        let caller = job.caller;
        slot.done.0.store(seen, Ordering::Release);
        caller.unpark();
    }
}

impl Pool {
    /// A pool of the calling thread plus `extra_workers` threads. A worker that cannot
    /// be started (memory is short) is left out: [`Pool::width`] says how many threads
    /// a call can use.
    pub fn new(extra_workers: usize) -> Self {
        let mut workers = Vec::with_capacity(extra_workers);
        for _ in 0..extra_workers {
            let slot = Arc::new(Slot {
                posted: Line(AtomicU64::new(0)),
                done: Line(AtomicU64::new(0)),
                shutdown: AtomicBool::new(false),
                job: Mutex::new(None),
                panic: Mutex::new(None),
            });
            let s = Arc::clone(&slot);
            let spawned = std::thread::Builder::new()
                .name("swarmsmc-pool".into())
                .spawn(move || worker_loop(s));
            match spawned {
                Ok(handle) => workers.push(Worker {
                    slot,
                    handle: Some(handle),
                }),
                Err(_) => break,
            }
        }
        Self {
            workers,
            seq: 0,
            extra: extra_workers,
            pid: std::process::id(),
        }
    }

    /// In a child made by `fork` since the workers started: they do not exist here.
    /// Their handles and shared slots are leaked (joining would wait for ever, and a
    /// slot's lock may have been held at the fork), and new workers are started.
    fn after_fork(&mut self) {
        if self.pid == std::process::id() {
            return;
        }
        for w in self.workers.drain(..) {
            std::mem::forget(w);
        }
        // The old pool has no workers left, so dropping it joins nothing.
        *self = Pool::new(self.extra);
    }

    /// The number of threads a call can use: the caller and the workers.
    pub fn width(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs `f(i)` for every `i` in `0..tasks`, exactly once each, on
    /// `w = min(width, tasks)` threads: task `i` on thread `i % w` (0 is the caller),
    /// each thread in increasing `i`. Returns when all are done. If tasks panicked, the
    /// first panic (the caller's own, else that of the lowest worker) is raised again
    /// here once every thread is done; a thread stops at its first panicking task, so
    /// its later tasks do not run.
    ///
    /// `f` may borrow from the caller. Soundness of handing it to other threads: its
    /// lifetime is erased only for the workers' copies of the pointer, and a worker
    /// uses the pointer only between seeing the job posted and publishing `done` for
    /// it. This function returns, or unwinds, only after it has seen `done` from every
    /// worker it posted to: the caller's own share runs under `catch_unwind`, so even a
    /// panic there waits for the workers first. `&mut self` keeps calls on one pool
    /// from overlapping, and a worker never dies while it holds a job (its tasks run
    /// under `catch_unwind`; if it is found finished anyway, it cannot be using `f`).
    pub fn run(&mut self, tasks: usize, f: &(dyn Fn(usize) + Sync)) {
        self.after_fork();
        let width = self.width().min(tasks);
        if width <= 1 {
            run_share(f, tasks, 0, 1);
            return;
        }
        self.seq += 1;
        let seq = self.seq;
        let token = crate::interrupt::token();
        let caller = std::thread::current();
        // SAFETY: only the lifetime changes (same fat-pointer layout); see above for
        // why no worker uses the pointer after this call returns.
        let erased: ErasedTask =
            unsafe { std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), ErasedTask>(f) };
        let posted = &self.workers[..width - 1];
        for (w, worker) in posted.iter().enumerate() {
            *lock(&worker.slot.job) = Some(Job {
                f: erased,
                tasks,
                index: w + 1,
                width,
                token,
                caller: caller.clone(),
            });
            worker.slot.posted.0.store(seq, Ordering::Release);
            if let Some(h) = &worker.handle {
                h.thread().unpark();
            }
        }
        let mut first = catch_unwind(AssertUnwindSafe(|| run_share(f, tasks, 0, width))).err();
        for worker in posted {
            let finished = || worker.handle.as_ref().is_none_or(|h| h.is_finished());
            wait(|| worker.slot.done.0.load(Ordering::Acquire) == seq || finished());
            let p = lock(&worker.slot.panic).take();
            let lost = worker.slot.done.0.load(Ordering::Acquire) != seq;
            if first.is_none() {
                first = p.or_else(|| lost.then(|| Box::new("a pool worker died") as Payload));
            }
        }
        if let Some(p) = first {
            resume_unwind(p);
        }
    }

    /// Splits `data` into consecutive chunks of `chunk` elements (the last one may be
    /// shorter) and runs `f(i, chunk_i)` for each, as [`Pool::run`] does: a safe way for
    /// the tasks to write disjoint outputs.
    pub fn run_chunks<T: Send>(
        &mut self,
        data: &mut [T],
        chunk: usize,
        f: &(dyn Fn(usize, &mut [T]) + Sync),
    ) {
        let chunk = chunk.max(1);
        let len = data.len();
        let base = SharedMut(data.as_mut_ptr());
        self.run(len.div_ceil(chunk), &|i| {
            let start = i * chunk;
            let end = (start + chunk).min(len);
            // SAFETY: `run` calls each task index once, the ranges of distinct indices
            // are disjoint and inside `data`, and `data` stays mutably borrowed (by this
            // call) until every task is done. `T: Send` lets another thread own the
            // chunk meanwhile.
            let part =
                unsafe { std::slice::from_raw_parts_mut(base.get().add(start), end - start) };
            f(i, part)
        });
    }
}

impl Pool {
    /// Runs `a` on the caller and `b` on the first worker (both on the caller if the pool
    /// has none), and returns when both are done; panics as in [`Pool::run`].
    pub fn join<A: FnOnce() + Send, B: FnOnce() + Send>(&mut self, a: A, b: B) {
        let a = Mutex::new(Some(a));
        let b = Mutex::new(Some(b));
        self.run(2, &|i| {
            if i == 0 {
                let f = lock(&a).take();
                if let Some(f) = f {
                    f()
                }
            } else {
                let f = lock(&b).take();
                if let Some(f) = f {
                    f()
                }
            }
        });
    }
}

/// A pointer to the start of a slice whose disjoint chunks go to different tasks.
struct SharedMut<T>(*mut T);

// SAFETY: the tasks only form disjoint chunks from it ([`Pool::run_chunks`]), and
// `T: Send` allows each chunk to be used on another thread.
unsafe impl<T: Send> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    /// Through a method, so that closures capture the whole (`Sync`) wrapper.
    fn get(&self) -> *mut T {
        self.0
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        if self.pid != std::process::id() {
            // A forked child: the workers are the parent's, not to be joined here.
            for w in self.workers.drain(..) {
                std::mem::forget(w);
            }
            return;
        }
        for w in &self.workers {
            w.slot.shutdown.store(true, Ordering::Release);
            if let Some(h) = &w.handle {
                h.thread().unpark();
            }
        }
        for w in &mut self.workers {
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("width", &self.width())
            .finish()
    }
}

/// Runs `f(i)` for `i` in `0..tasks` on `pool` if there is one, else in order on the
/// calling thread: the same tasks, so the same results.
pub fn run_on(pool: Option<&mut Pool>, tasks: usize, f: &(dyn Fn(usize) + Sync)) {
    match pool {
        Some(p) => p.run(tasks, f),
        None => run_share(f, tasks, 0, 1),
    }
}

/// [`Pool::join`] on `pool` if there is one, else `a` then `b` on the calling thread.
pub fn join_on<A: FnOnce() + Send, B: FnOnce() + Send>(pool: Option<&mut Pool>, a: A, b: B) {
    match pool {
        Some(p) => p.join(a, b),
        None => {
            a();
            b();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn every_task_runs_exactly_once_on_its_fixed_thread() {
        for extra in [0usize, 1, 2, 4] {
            let mut pool = Pool::new(extra);
            assert_eq!(pool.width(), extra + 1);
            for tasks in [0usize, 1, 2, 3, 7, 64] {
                let runs: Vec<AtomicUsize> = (0..tasks).map(|_| AtomicUsize::new(0)).collect();
                let names: Vec<Mutex<Option<String>>> =
                    (0..tasks).map(|_| Mutex::new(None)).collect();
                pool.run(tasks, &|i| {
                    runs[i].fetch_add(1, Ordering::Relaxed);
                    *lock(&names[i]) = std::thread::current().name().map(String::from);
                });
                assert!(runs.iter().all(|r| r.load(Ordering::Relaxed) == 1));
                let w = pool.width().min(tasks).max(1);
                for (i, n) in names.iter().enumerate() {
                    // Thread 0 is the caller (the test thread), the others the workers.
                    let on_worker = lock(n).as_deref() == Some("swarmsmc-pool");
                    assert_eq!(on_worker, i % w != 0, "extra {extra}, tasks {tasks}, i {i}");
                }
            }
        }
    }

    /// A task whose result depends on nothing but its index, summed in index order.
    fn reduce_with(extra: usize, data: &[f64]) -> Vec<u64> {
        let mut pool = Pool::new(extra);
        let mut out = vec![0.0f64; 37];
        pool.run_chunks(&mut out, 1, &|i, o| {
            // `+=`: a task run twice would show.
            o[0] += data
                .iter()
                .skip(i)
                .step_by(37)
                .fold(0.1, |a, x| a * 0.5 + x.sin());
        });
        out.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn results_do_not_depend_on_the_number_of_workers() {
        let data: Vec<f64> = (0..5000).map(|k| (k as f64 * 0.37).cos() * 1e3).collect();
        let one = reduce_with(0, &data);
        for extra in [1, 2, 3, 5] {
            assert_eq!(reduce_with(extra, &data), one, "{extra} workers");
        }
    }

    #[test]
    fn borrowed_data_is_read_and_written_in_disjoint_chunks() {
        let input: Vec<u64> = (0..1000).collect();
        let mut out = vec![0u64; 1000];
        let mut pool = Pool::new(3);
        for _ in 0..50 {
            pool.run_chunks(&mut out, 64, &|i, chunk| {
                for (k, o) in chunk.iter_mut().enumerate() {
                    *o = input[i * 64 + k] * 3 + i as u64;
                }
            });
        }
        assert!(out
            .iter()
            .enumerate()
            .all(|(k, &v)| v == k as u64 * 3 + k as u64 / 64));
    }

    #[test]
    fn a_panic_in_a_task_resurfaces_in_the_caller_and_the_pool_survives() {
        let mut pool = Pool::new(2);
        for bad in [0usize, 1, 2, 5] {
            let ran = AtomicUsize::new(0);
            let r = catch_unwind(AssertUnwindSafe(|| {
                pool.run(6, &|i| {
                    if i == bad {
                        resume_unwind(Box::new(format!("task {i}")));
                    }
                    ran.fetch_add(1, Ordering::Relaxed);
                })
            }));
            let msg = r.err().and_then(|p| p.downcast::<String>().ok());
            assert_eq!(
                msg.as_deref().map(String::as_str),
                Some(&*format!("task {bad}"))
            );
            // The panicking thread skipped its later tasks; the others ran theirs.
            let skipped = (bad + 3..6).step_by(3).count();
            assert_eq!(ran.load(Ordering::Relaxed), 5 - skipped, "bad {bad}");
        }
        // Still usable afterwards, and dropped cleanly.
        let sum = AtomicUsize::new(0);
        pool.run(10, &|i| {
            sum.fetch_add(i, Ordering::Relaxed);
        });
        assert_eq!(sum.load(Ordering::Relaxed), 45);
        drop(pool);
    }

    #[test]
    fn workers_see_the_callers_interrupt_token() {
        let mut pool = Pool::new(2);
        let seen: Vec<AtomicU64> = (0..3).map(|_| AtomicU64::new(u64::MAX)).collect();
        let probe = |pool: &mut Pool| {
            pool.run(3, &|i| {
                seen[i].store(crate::interrupt::token(), Ordering::Relaxed)
            });
            seen.iter()
                .map(|s| s.load(Ordering::Relaxed))
                .collect::<Vec<_>>()
        };
        let guard = crate::interrupt::arm();
        let tok = crate::interrupt::token();
        assert_ne!(tok, 0);
        assert_eq!(probe(&mut pool), vec![tok; 3]);
        drop(guard);
        // Unarmed again: the workers detach with the caller.
        assert_eq!(probe(&mut pool), vec![0; 3]);
    }

    #[test]
    fn join_runs_each_closure_once_on_its_own_thread() {
        let mut pool = Pool::new(1);
        let (mut a, mut b) = (None, None);
        pool.join(
            || a = Some(std::thread::current().id()),
            || b = Some(std::thread::current().id()),
        );
        assert_eq!(a, Some(std::thread::current().id()));
        assert!(b.is_some() && b != a);
        let (mut x, mut y) = (0, 0);
        join_on(None, || x += 1, || y += 2);
        assert_eq!((x, y), (1, 2));
    }

    #[test]
    fn run_on_without_a_pool_runs_everything_in_order() {
        let order = Mutex::new(Vec::new());
        run_on(None, 5, &|i| lock(&order).push(i));
        assert_eq!(*lock(&order), vec![0, 1, 2, 3, 4]);
    }
}
