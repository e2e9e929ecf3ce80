//! Many problems at once (docs/algorithm.md §14): a slice of targets, one
//! seed per target and one set of options, solved on a pool of worker
//! threads. Problem `i` is solved exactly as [`solver::solve`] with the seed
//! `seeds[i]`, so its answer depends only on its target, its seed and the
//! options: the thread count and the way the work is split change nothing
//! but the time.

use std::sync::atomic::{AtomicBool, Ordering};
#[cfg(feature = "parallel")]
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::error::{invalid, Error, Result};
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::solver::{self, Options, Solution, Status, Step};

/// The answers of a batch as columns, in input order. End frames are not
/// kept (each is the forward kinematics of its configuration), so millions
/// of answers stay small.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    /// N, the length of each configuration row.
    pub n_modules: usize,
    /// The configurations, row-major `(K, N)`.
    pub configs: Vec<usize>,
    /// D of each end frame to its target, lengths normalised.
    pub errors: Vec<f64>,
    pub position_errors: Vec<f64>,
    pub angle_errors: Vec<f64>,
    pub collision_free: Vec<bool>,
    /// With a tolerance, `reached` of each answer; empty without one.
    pub reached: Vec<bool>,
    pub statuses: Vec<Status>,
    pub loops: Vec<usize>,
    pub evaluations: Vec<u64>,
    /// Each problem's own solve time (not the batch's wall time).
    pub online_seconds: Vec<f64>,
    /// One trace per problem when the options keep traces; empty otherwise.
    pub traces: Vec<Vec<Step>>,
}

impl Columns {
    /// The number of answers.
    pub fn len(&self) -> usize {
        self.errors.len()
    }

    /// Whether there are no answers.
    pub fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }

    fn with_capacity(k: usize, n_modules: usize) -> Self {
        Columns {
            n_modules,
            configs: Vec::with_capacity(k * n_modules),
            errors: Vec::with_capacity(k),
            position_errors: Vec::with_capacity(k),
            angle_errors: Vec::with_capacity(k),
            collision_free: Vec::with_capacity(k),
            reached: Vec::new(),
            statuses: Vec::with_capacity(k),
            loops: Vec::with_capacity(k),
            evaluations: Vec::with_capacity(k),
            online_seconds: Vec::with_capacity(k),
            traces: Vec::new(),
        }
    }

    fn push<G>(&mut self, s: Solution<G>, keep_trace: bool) {
        self.configs.extend_from_slice(&s.config);
        self.errors.push(s.error);
        self.position_errors.push(s.position_error);
        self.angle_errors.push(s.angle_error);
        self.collision_free.push(s.collision_free);
        if let Some(r) = s.reached {
            self.reached.push(r);
        }
        self.statuses.push(s.status);
        self.loops.push(s.loops);
        self.evaluations.push(s.evaluations);
        self.online_seconds.push(s.online_seconds);
        if keep_trace {
            self.traces.push(s.trace);
        }
    }
}

/// Reads `K` flat row-major `(D+1)²` matrices as rigid frames; a bad one is
/// named `targets[first + i]`, its index in the caller's whole batch.
pub fn targets<const D: usize>(flat: &[f64], first: usize) -> Result<Vec<Frame<D>>> {
    let n = (D + 1) * (D + 1);
    if !flat.len().is_multiple_of(n) {
        return Err(invalid!("targets must be an array of {}x{} matrices", D + 1, D + 1));
    }
    flat.chunks_exact(n)
        .enumerate()
        .map(|(i, g)| Frame::<D>::from_homogeneous(g, &format!("targets[{}]", first + i)))
        .collect()
}

/// How often the calling thread hands progress to the caller's watch while
/// the workers solve: often enough that Ctrl-C lands at once, rarely enough
/// to cost nothing.
pub const WATCH_EVERY: Duration = Duration::from_millis(50);

/// Solves problem `i` for every `targets[i]` with the seed `seeds[i]` and
/// the other options of `opts`, on `threads` worker threads (0: one per
/// core; one thread solves on the calling thread). Without the `parallel`
/// feature the problems are solved in turn on the calling thread and
/// `threads` is ignored.
///
/// The whole slice is one pool of work that the threads steal from, so a
/// long problem holds up no other. The calling thread calls `watch(0)`
/// before the first problem, then `watch(done)` about every [`WATCH_EVERY`]
/// with the number of problems solved so far; when it returns false, no
/// further problem starts, the watch is not called again, and the
/// batch ends with [`Error::Interrupted`] (problems already running finish,
/// unless the watch also calls [`crate::interrupt::request`]).
pub fn solve_batch<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    targets: &[Frame<D>],
    seeds: &[u64],
    obstacles: Option<&O>,
    opts: &Options,
    threads: usize,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<Columns> {
    if seeds.len() != targets.len() {
        return Err(invalid!(
            "seeds must give one seed per target: {} targets but {} seeds",
            targets.len(),
            seeds.len()
        ));
    }
    opts.check(m.n_modules())?;
    let stopped = AtomicBool::new(false);
    let one = |i: usize| {
        if stopped.load(Ordering::Relaxed) {
            return Err(Error::Interrupted);
        }
        solver::solve(m, &targets[i], obstacles, &Options { seed: seeds[i], ..*opts })
    };
    let mut watch_and_stop = |done: usize| {
        // Once stopped, the watch is not asked again.
        let go_on = !stopped.load(Ordering::Relaxed) && watch(done);
        if !go_on {
            stopped.store(true, Ordering::Relaxed);
        }
        go_on
    };
    let solutions = run(targets.len(), threads, one, &mut watch_and_stop)?;
    if stopped.load(Ordering::Relaxed) {
        // Asked to stop, even if every problem had started: the caller's
        // reason to stop (a Ctrl-C it consumed) must not be lost.
        return Err(Error::Interrupted);
    }
    let mut columns = Columns::with_capacity(targets.len(), m.n_modules());
    for (i, s) in solutions.into_iter().enumerate() {
        // The options were checked above, so a failure here is the problem's own.
        let s = s.map_err(|e| match e {
            Error::Interrupted => e,
            e => invalid!("targets[{i}]: {e}"),
        })?;
        columns.push(s, opts.trace);
    }
    Ok(columns)
}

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

/// `f(0) … f(k-1)` in index order, computed on a pool of `threads` threads
/// (0: one per core) while the calling thread watches.
#[cfg(feature = "parallel")]
fn run<T: Send>(
    k: usize,
    threads: usize,
    f: impl Fn(usize) -> T + Sync + Send,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<Vec<T>> {
    use rayon::prelude::*;
    use std::sync::atomic::AtomicUsize;
    let threads = if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads };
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
fn run<T: Send>(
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

/// Pools whose workers are idle, by thread count, and the process that
/// built them.
#[cfg(feature = "parallel")]
type Idle = (u32, std::collections::HashMap<usize, Vec<rayon::ThreadPool>>);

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
        let idle = with_idle(pid, |idle| idle.get_mut(&threads).and_then(Vec::pop));
        let pool = match idle {
            Some(p) => p,
            None => rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("dahm-batch-{i}"))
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
        with_idle(self.pid, |idle| idle.entry(self.threads).or_default().push(pool));
    }
}

/// Runs `f` on the idle pools of process `pid`, forgetting (never dropping)
/// pools inherited from a parent process.
#[cfg(feature = "parallel")]
fn with_idle<R>(pid: u32, f: impl FnOnce(&mut std::collections::HashMap<usize, Vec<rayon::ThreadPool>>) -> R) -> R {
    let mut guard = IDLE.lock().unwrap_or_else(|e| e.into_inner());
    let (owner, idle) = guard.get_or_insert_with(|| (pid, Default::default()));
    if *owner != pid {
        std::mem::forget(std::mem::take(idle));
        *owner = pid;
    }
    f(idle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::module::Module;
    use crate::targets::real_targets;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn case() -> (Manipulator<2>, ObstacleGrid<2>, Vec<Frame<2>>) {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 20).unwrap();
        let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
        let frames = real_targets(&m, Some(&grid), 12, 7).unwrap().into_iter().map(|(f, _)| f).collect();
        (m, grid, frames)
    }

    /// Everything but the timing, which differs from run to run.
    fn answers(c: &Columns) -> Columns {
        Columns { online_seconds: Vec::new(), ..c.clone() }
    }

    #[test]
    fn each_answer_is_the_single_solve_with_its_seed() {
        let (m, grid, frames) = case();
        let seeds: Vec<u64> = (0..frames.len() as u64).map(|i| i * 7919 + 3).collect();
        // Few loops keep the debug-build test short and still leave failures.
        let opts = Options { trace: true, tol: Some((0.05, 0.1)), max_loops: 20, ..Options::default() };
        let batch = solve_batch(&m, &frames, &seeds, Some(&grid), &opts, 2, &mut |_| true).unwrap();
        assert_eq!(batch.len(), frames.len());
        assert_eq!(batch.reached.len(), frames.len());
        for (i, target) in frames.iter().enumerate() {
            let s = solver::solve(&m, target, Some(&grid), &Options { seed: seeds[i], ..opts }).unwrap();
            assert_eq!(&batch.configs[i * 20..(i + 1) * 20], &s.config[..], "problem {i}");
            assert_eq!(batch.errors[i].to_bits(), s.error.to_bits());
            assert_eq!((batch.statuses[i], batch.loops[i], batch.evaluations[i]), (s.status, s.loops, s.evaluations));
            assert_eq!((batch.collision_free[i], Some(batch.reached[i])), (s.collision_free, s.reached));
            assert_eq!(batch.traces[i], s.trace);
        }
        assert!(batch.statuses.iter().any(|&s| s != Status::Ok), "the S-field case should have failures too");
    }

    #[test]
    fn thread_count_and_splitting_change_nothing() {
        let (m, grid, frames) = case();
        let seeds: Vec<u64> = (0..frames.len() as u64).collect();
        let opts = Options { trace: false, max_loops: 20, ..Options::default() };
        let whole = answers(&solve_batch(&m, &frames, &seeds, Some(&grid), &opts, 1, &mut |_| true).unwrap());
        assert!(whole.traces.is_empty() && whole.reached.is_empty());
        for threads in [0, 2, 3] {
            assert_eq!(
                answers(&solve_batch(&m, &frames, &seeds, Some(&grid), &opts, threads, &mut |_| true).unwrap()),
                whole
            );
        }
        let (a, b) = (
            solve_batch(&m, &frames[..5], &seeds[..5], Some(&grid), &opts, 2, &mut |_| true).unwrap(),
            solve_batch(&m, &frames[5..], &seeds[5..], Some(&grid), &opts, 2, &mut |_| true).unwrap(),
        );
        assert_eq!([a.errors, b.errors].concat(), whole.errors);
        assert_eq!([a.configs, b.configs].concat(), whole.configs);
    }

    #[test]
    fn the_watch_sees_progress_and_can_stop_the_batch() {
        let (m, grid, frames) = case();
        let seeds: Vec<u64> = (0..frames.len() as u64).collect();
        let opts = Options { trace: false, ..Options::default() };
        for threads in [1, 2] {
            let mut seen = Vec::new();
            let all = solve_batch(&m, &frames, &seeds, Some(&grid), &opts, threads, &mut |done| {
                seen.push(done);
                true
            })
            .unwrap();
            assert_eq!(all.len(), frames.len());
            assert_eq!(seen.first(), Some(&0));
            assert!(seen.windows(2).all(|w| w[0] <= w[1]) && seen.iter().all(|&d| d <= frames.len()), "{seen:?}");
            let mut calls = 0;
            let stop = solve_batch(&m, &frames, &seeds, Some(&grid), &opts, threads, &mut |_| {
                calls += 1;
                false
            });
            assert_eq!((stop.unwrap_err(), calls), (Error::Interrupted, 1), "{threads} threads");
        }
    }

    #[test]
    fn bad_inputs_are_named() {
        let (m, grid, frames) = case();
        let err = solve_batch(&m, &frames, &[0, 1], Some(&grid), &Options::default(), 1, &mut |_| true).unwrap_err();
        assert!(err.to_string().contains("one seed per target"), "{err}");
        let opts = Options { max_loops: 0, ..Options::default() };
        assert!(solve_batch(&m, &frames[..1], &[0], Some(&grid), &opts, 1, &mut |_| true).is_err());
        let mut flat: Vec<f64> = frames[..3].iter().flat_map(|g| g.to_homogeneous()).collect();
        assert_eq!(targets::<2>(&flat, 10).unwrap().len(), 3);
        flat[9] = 2.0; // the second frame's rotation block is no longer orthonormal
        let err = targets::<2>(&flat, 10).unwrap_err().to_string();
        assert!(err.starts_with("targets[11] is not a rigid transform"), "{err}");
        assert!(targets::<2>(&flat[..8], 0).is_err());
        let empty = solve_batch(&m, &[], &[], Some(&grid), &Options::default(), 2, &mut |_| true).unwrap();
        assert!(empty.is_empty());
    }
}
