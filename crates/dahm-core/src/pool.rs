//! The worker threads of one call: `k` jobs in index order on a pool that
//! the call has to itself, while the calling thread watches (progress and
//! Ctrl-C), and the idle pools kept for the next call (docs/algorithm.md §14).
//! Batches run their problems on it, and refine the independent parts of
//! one problem (§11); it sits below both.

#[cfg(feature = "parallel")]
use std::sync::Mutex;
use std::time::{Duration, Instant};

#[cfg(feature = "parallel")]
use crate::error::invalid;
use crate::error::{reserve, Result};
#[cfg(feature = "parallel")]
use std::sync::atomic::Ordering;

/// How often the calling thread hands progress to the caller's watch while
/// the workers solve: often enough that Ctrl-C lands at once, rarely enough
/// to cost nothing.
pub const WATCH_EVERY: Duration = Duration::from_millis(50);

/// `f(0) … f(k-1)` in index order on the calling thread until one returns
/// false, calling `watch` first and then between two calls once
/// [`WATCH_EVERY`] has passed. A false watch stops nothing here: `f` sees
/// it (through the caller's flag) and returns early.
fn in_turn(k: usize, mut f: impl FnMut(usize) -> bool, watch: &mut dyn FnMut(usize) -> bool) {
    watch(0);
    let mut last = Instant::now();
    for i in 0..k {
        if !f(i) {
            return;
        }
        if last.elapsed() >= WATCH_EVERY {
            watch(i + 1);
            last = Instant::now();
        }
    }
}

/// The most worker threads a call starts, 4 × max(cores, 4), and the most
/// idle ones kept between calls (the pools handed back longest ago are
/// dropped first), so that any call's pool is kept for the next while a
/// sweep over thread counts does not leave its threads alive for the
/// process's life. More threads than that on CPU-bound work would only add
/// their start (1024 of them took seconds a call) and their buffers; the
/// answers do not depend on the count.
pub(crate) fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, |n| n.get()).max(4)
}

/// The worker threads that `threads` asks for (0: one per core), at most
/// [`max_threads`], so that callers can hold one buffer per worker.
pub(crate) fn workers(threads: usize) -> usize {
    if !cfg!(feature = "parallel") {
        return 1;
    }
    match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    }
    .min(max_threads())
}

/// The worker threads of a call of `k` units: [`workers`], and never more
/// than there are units (a thread without one would only be started).
pub(crate) fn workers_for(threads: usize, k: usize) -> usize {
    workers(threads).clamp(1, k.max(1))
}

/// `f(0) … f(k-1)` in index order, computed on a pool of `threads` threads
/// (0: one per core; see [`workers_for`]) while the calling thread watches.
/// The `k` results are reserved before any work: a `k` the memory cannot
/// hold is an error, not an abort.
pub(crate) fn run<T: Send>(
    k: usize,
    threads: usize,
    f: impl Fn(usize) -> T + Sync + Send,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<Vec<T>> {
    let mut out = reserve(k, &|| format!("the results of {k} units of work"))?;
    let threads = workers_for(threads, k);
    if threads == 1 {
        // On the calling thread: a pool thread would only add a wake-up.
        in_turn(
            k,
            |i| {
                out.push(f(i));
                true
            },
            watch,
        );
        return Ok(out);
    }
    #[cfg(feature = "parallel")]
    watched(
        threads,
        |done, stop| {
            use rayon::prelude::*;
            // Split down to single units: a block left whole would be
            // solved by one thread while the others wait.
            (0..k)
                .into_par_iter()
                .with_max_len(1)
                .map(|i| {
                    let x = crate::interrupt::within(stop, || f(i));
                    done.fetch_add(1, Ordering::Relaxed);
                    x
                })
                .collect_into_vec(&mut out);
        },
        watch,
    )?;
    Ok(out)
}

/// `f(0) … f(k-1)` as [`run`] computes them, keeping no result, until one
/// fails: the units not yet started are then skipped, and the error is
/// that of the lowest unit that failed (callers whose units fail only when
/// stopped, as a workspace map's, get the same answer on any number of
/// threads). Its memory does not grow with `k`, so a `k` the user sets
/// without bound (a workspace's samples) needs no limit.
pub(crate) fn each(
    k: usize,
    threads: usize,
    f: impl Fn(usize) -> Result<()> + Sync + Send,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<()> {
    let first: std::sync::Mutex<Option<(usize, crate::error::Error)>> = Default::default();
    let keep = |i: usize| {
        let Err(e) = f(i) else { return true };
        let mut first = first.lock().unwrap_or_else(|e| e.into_inner());
        if first.as_ref().is_none_or(|(j, _)| i < *j) {
            *first = Some((i, e));
        }
        false
    };
    let threads = workers_for(threads, k);
    if threads == 1 {
        in_turn(k, keep, watch);
    } else {
        #[cfg(feature = "parallel")]
        watched(
            threads,
            |done, stop| {
                use rayon::prelude::*;
                // try_for_each stops splitting and starting units at the first Err.
                let _ = (0..k).into_par_iter().with_max_len(1).try_for_each(|i| {
                    let go_on = crate::interrupt::within(stop, || keep(i));
                    done.fetch_add(1, Ordering::Relaxed);
                    if go_on {
                        Ok(())
                    } else {
                        Err(())
                    }
                });
            },
            watch,
        )?;
    }
    first.into_inner().unwrap_or_else(|e| e.into_inner()).map_or(Ok(()), |(_, e)| Err(e))
}

/// `job` on a leased pool of `threads` threads while the calling thread
/// hands `job`'s count of units done to `watch` every [`WATCH_EVERY`],
/// first before any. A false watch sets the call's own stop, which `job`
/// runs its units [`crate::interrupt::within`]: the units in flight stop
/// too, and no other call's (a process-wide request was withdrawn by any
/// other thread's call as it started, and stopped that call's work too).
#[cfg(feature = "parallel")]
fn watched(
    threads: usize,
    job: impl FnOnce(&std::sync::atomic::AtomicUsize, &std::sync::Arc<std::sync::atomic::AtomicBool>) + Send,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<()> {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(!watch(0)));
    let done = std::sync::atomic::AtomicUsize::new(0);
    let finished = Finished::default();
    let lease = Lease::new(threads)?;
    lease.pool().in_place_scope(|s| {
        s.spawn(|_| {
            let _signal = finished.on_drop();
            job(&done, &stop);
        });
        while !finished.wait(WATCH_EVERY) {
            if !watch(done.load(Ordering::Relaxed)) {
                stop.store(true, Ordering::Relaxed);
            }
        }
    });
    Ok(())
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
            let cap = max_threads();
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
    use crate::error::Error;

    fn idle_threads() -> usize {
        with_idle(std::process::id(), |idle| idle.iter().map(|(t, _)| t).sum())
    }

    #[test]
    fn a_sweep_over_thread_counts_keeps_a_bounded_number_of_idle_threads() {
        for threads in (2..40).chain([1024]) {
            let out = run(64, threads, |i| i * 2, &mut |_| true).unwrap();
            assert_eq!(out, (0..64).map(|i| i * 2).collect::<Vec<_>>());
            assert!(idle_threads() <= max_threads(), "{} idle after threads={threads}", idle_threads());
        }
    }

    #[test]
    fn a_call_starts_no_more_threads_than_units_or_the_cap() {
        assert_eq!(workers_for(1024, 3), 3);
        assert_eq!(workers_for(1024, 0), 1);
        assert_eq!(workers(1024), max_threads());
        assert_eq!(workers_for(2, 1 << 40), 2);
        // The pool a call of 1024 threads leased is the cap's, kept idle.
        run(1 << 12, 1024, |i| i, &mut |_| true).unwrap();
        let kept = with_idle(std::process::id(), |idle| idle.iter().any(|(t, _)| *t == max_threads()));
        assert!(kept);
    }

    #[test]
    fn results_the_memory_cannot_hold_are_an_error_not_an_abort() {
        for threads in [1, 2] {
            let e = run(usize::MAX / 2, threads, |i| i, &mut |_| true).unwrap_err();
            assert!(
                e.to_string().starts_with(&format!("the results of {} units of work needs", usize::MAX / 2)),
                "{e}"
            );
        }
    }

    #[test]
    fn each_keeps_no_result_and_stops_at_an_error() {
        for threads in [1, 2, 5] {
            let f = |i: usize| if i == 3 { Err(Error::Invalid(format!("unit {i}"))) } else { Ok(()) };
            assert_eq!(each(100, threads, f, &mut |_| true), Err(Error::Invalid("unit 3".to_string())));
            assert_eq!(each(100, threads, |_| Ok(()), &mut |_| true), Ok(()));
        }
        // Units beyond any memory of one result each: the work stops on its flag.
        let stop = std::sync::atomic::AtomicBool::new(false);
        let f = |i: usize| {
            if i > 1000 {
                stop.store(true, Ordering::Relaxed);
            }
            if stop.load(Ordering::Relaxed) {
                Err(Error::Interrupted)
            } else {
                Ok(())
            }
        };
        assert_eq!(each(usize::MAX / 2, 2, f, &mut |_| true), Err(Error::Interrupted));
    }
}
