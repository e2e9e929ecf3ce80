//! The worker threads of one call: `k` jobs in index order on a pool that
//! the call has to itself, while the calling thread watches (progress and
//! Ctrl-C), and the idle pools kept for the next call (docs/algorithm.md §14).
//! Batches run their problems on it, and refine the independent parts of
//! one problem (§11); it sits below both.

#[cfg(feature = "parallel")]
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::error::{invalid, Result};
#[cfg(feature = "parallel")]
use std::sync::atomic::Ordering;

/// How often the calling thread hands progress to the caller's watch while
/// the workers solve: often enough that Ctrl-C lands at once, rarely enough
/// to cost nothing.
pub const WATCH_EVERY: Duration = Duration::from_millis(50);

/// `f(0) … f(k-1)` in index order on the calling thread, calling `watch`
/// first and then between two calls once [`WATCH_EVERY`] has passed. A false
/// watch stops nothing here: `f` sees it (through the caller's flag) and
/// returns early.
fn in_turn<T>(k: usize, f: impl Fn(usize) -> T, watch: &mut dyn FnMut(usize) -> bool) -> Vec<T> {
    watch(0);
    let mut last = Instant::now();
    (0..k)
        .map(|i| {
            let out = f(i);
            if last.elapsed() >= WATCH_EVERY {
                watch(i + 1);
                last = Instant::now();
            }
            out
        })
        .collect()
}

/// The worker threads that `threads` asks for (0: one per core), so that
/// callers can hold one buffer per worker.
pub(crate) fn workers(threads: usize) -> usize {
    if !cfg!(feature = "parallel") {
        return 1;
    }
    match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    }
}

/// `f(0) … f(k-1)` in index order, computed on a pool of `threads` threads
/// (0: one per core) while the calling thread watches.
#[cfg(feature = "parallel")]
pub(crate) fn run<T: Send>(
    k: usize,
    threads: usize,
    f: impl Fn(usize) -> T + Sync + Send,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<Vec<T>> {
    use rayon::prelude::*;
    use std::sync::atomic::AtomicUsize;
    let threads = workers(threads);
    if threads == 1 {
        // On the calling thread: a pool thread would only add a wake-up.
        return Ok(in_turn(k, f, watch));
    }
    watch(0);
    let done = AtomicUsize::new(0);
    let finished = Finished::default();
    let out = Mutex::new(Vec::new());
    let lease = Lease::new(threads)?;
    lease.pool().in_place_scope(|s| {
        s.spawn(|_| {
            let _signal = finished.on_drop();
            // Split down to single problems: a block left whole would be
            // solved by one thread while the others wait.
            let all: Vec<T> = (0..k)
                .into_par_iter()
                .with_max_len(1)
                .map(|i| {
                    let x = f(i);
                    done.fetch_add(1, Ordering::Relaxed);
                    x
                })
                .collect();
            *out.lock().unwrap_or_else(|e| e.into_inner()) = all;
        });
        while !finished.wait(WATCH_EVERY) {
            watch(done.load(Ordering::Relaxed));
        }
    });
    Ok(out.into_inner().unwrap_or_else(|e| e.into_inner()))
}

/// Without rayon: in turn, on the calling thread.
#[cfg(not(feature = "parallel"))]
pub(crate) fn run<T: Send>(
    k: usize,
    _threads: usize,
    f: impl Fn(usize) -> T + Sync + Send,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<Vec<T>> {
    Ok(in_turn(k, f, watch))
}

/// The end of the workers' job, signalled to the watching thread.
#[cfg(feature = "parallel")]
#[derive(Default)]
struct Finished {
    done: Mutex<bool>,
    cv: std::sync::Condvar,
}

#[cfg(feature = "parallel")]
impl Finished {
    /// A guard that signals the end when dropped, so that a job that
    /// unwinds still releases the watcher (the scope then re-raises).
    fn on_drop(&self) -> impl Drop + '_ {
        struct Signal<'a>(&'a Finished);
        impl Drop for Signal<'_> {
            fn drop(&mut self) {
                *self.0.done.lock().unwrap_or_else(|e| e.into_inner()) = true;
                self.0.cv.notify_all();
            }
        }
        Signal(self)
    }

    /// Waits up to `timeout` for the end; whether it came.
    fn wait(&self, timeout: Duration) -> bool {
        let done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        let (done, _) = self.cv.wait_timeout_while(done, timeout, |d| !*d).unwrap_or_else(|e| e.into_inner());
        *done
    }
}

/// Pools whose workers are idle with their thread counts, the one handed
/// back last at the end, and the process that built them.
#[cfg(feature = "parallel")]
type Idle = (u32, Vec<(usize, rayon::ThreadPool)>);

/// The most idle worker threads kept between calls: enough for a few
/// callers' pools of one per core, so a sweep over thread counts (or one
/// call asking for 1024) does not leave its threads alive for the process's
/// life. Pools handed back longest ago are dropped first.
#[cfg(feature = "parallel")]
fn max_idle_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, |n| n.get()).max(4)
}

#[cfg(feature = "parallel")]
static IDLE: Mutex<Option<Idle>> = Mutex::new(None);

/// A pool of worker threads that one call has to itself, handed back to
/// the idle pools when the call ends. Pools are kept because callers may
/// send many small batches (an executor's chunks, a loop over designs) and
/// starting threads for each would cost more than some of them; a call
/// never shares its pool, because rayon serves a second caller's work only
/// when the first leaves nothing to steal, so a small batch beside a large
/// one would wait for all of it. Rayon's global pool is not used, and a
/// process forked from the one that built the pools (Python's
/// `multiprocessing`) builds its own: a fork copies a pool but not its
/// threads, and a copied pool never answers.
#[cfg(feature = "parallel")]
struct Lease {
    threads: usize,
    pid: u32,
    pool: Option<rayon::ThreadPool>,
}

#[cfg(feature = "parallel")]
impl Lease {
    fn new(threads: usize) -> Result<Lease> {
        let pid = std::process::id();
        let idle = with_idle(pid, |idle| {
            let last = idle.iter().rposition(|(t, _)| *t == threads)?;
            Some(idle.remove(last).1)
        });
        let pool = match idle {
            Some(p) => p,
            None => rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("dahm-worker-{i}"))
                .build()
                .map_err(|e| invalid!("cannot start {threads} worker threads: {e}"))?,
        };
        Ok(Lease { threads, pid, pool: Some(pool) })
    }

    fn pool(&self) -> &rayon::ThreadPool {
        self.pool.as_ref().expect("a lease holds its pool until dropped")
    }
}

#[cfg(feature = "parallel")]
impl Drop for Lease {
    fn drop(&mut self) {
        let Some(pool) = self.pool.take() else { return };
        if std::process::id() != self.pid {
            // Built by the parent: its threads are gone, and dropping it would wait for them.
            std::mem::forget(pool);
            return;
        }
        // Dropping a rayon pool tells its threads to end without waiting for them.
        with_idle(self.pid, |idle| {
            idle.push((self.threads, pool));
            let cap = max_idle_threads();
            while idle.iter().map(|(t, _)| t).sum::<usize>() > cap {
                idle.remove(0);
            }
        });
    }
}

/// Runs `f` on the idle pools of process `pid`, forgetting (never dropping)
/// pools inherited from a parent process.
#[cfg(feature = "parallel")]
fn with_idle<R>(pid: u32, f: impl FnOnce(&mut Vec<(usize, rayon::ThreadPool)>) -> R) -> R {
    let mut guard = IDLE.lock().unwrap_or_else(|e| e.into_inner());
    let (owner, idle) = guard.get_or_insert_with(|| (pid, Default::default()));
    if *owner != pid {
        std::mem::forget(std::mem::take(idle));
        *owner = pid;
    }
    f(idle)
}

#[cfg(all(test, feature = "parallel"))]
mod tests {
    use super::*;

    fn idle_threads() -> usize {
        with_idle(std::process::id(), |idle| idle.iter().map(|(t, _)| t).sum())
    }

    #[test]
    fn a_sweep_over_thread_counts_keeps_a_bounded_number_of_idle_threads() {
        for threads in 2..40 {
            let out = run(3, threads, |i| i * 2, &mut |_| true).unwrap();
            assert_eq!(out, vec![0, 2, 4]);
            assert!(idle_threads() <= max_idle_threads(), "{} idle after threads={threads}", idle_threads());
        }
    }
}
