//! Many problems at once (docs/algorithm.md §14): a slice of targets, one
//! seed per target and one set of options, solved on a pool of worker
//! threads. Problem `i` is solved exactly as [`crate::solve()`] with the seed
//! `seeds[i]`, so its answer depends only on its target, its seed and the
//! options: the thread count and the way the work is split change nothing
//! but the time.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{invalid, reserve, Error, Result};
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;
use crate::pool::run;
pub use crate::pool::WATCH_EVERY;
use crate::problem::{Options, Solution, Status, Step};
use crate::solve::solve;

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
    /// Distance between each end origin and its target's, in length units.
    pub position_errors: Vec<f64>,
    /// Rotation angle between each end frame and its target, in radians.
    pub angle_errors: Vec<f64>,
    /// Whether each answer is collision-free.
    pub collision_free: Vec<bool>,
    /// Whether no two modules of each answer meet.
    pub self_collision_free: Vec<bool>,
    /// With a tolerance, `reached` of each answer; empty without one.
    pub reached: Vec<bool>,
    /// How each solve ended.
    pub statuses: Vec<Status>,
    /// Passes of "finding the first collision" of each solve.
    pub loops: Vec<usize>,
    /// Candidates each solve evaluated.
    pub evaluations: Vec<u64>,
    /// Each problem's own solve time (not the batch's wall time).
    pub online_seconds: Vec<f64>,
    /// One trace per problem when the options keep traces; empty otherwise.
    pub traces: Vec<Vec<Step>>,
    /// What is suspicious about each problem or answer (docs/algorithm.md §15.3).
    pub warnings: Vec<Vec<String>>,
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

    fn with_capacity(k: usize, n_modules: usize) -> Result<Self> {
        // The one column whose size is a product (a solution's own config
        // is counted in it): reserved without aborting.
        let configs = k.saturating_mul(n_modules);
        Ok(Columns {
            n_modules,
            configs: crate::error::reserve(configs, &|| {
                format!("the configurations of {k} answers of {n_modules} modules")
            })?,
            errors: Vec::with_capacity(k),
            position_errors: Vec::with_capacity(k),
            angle_errors: Vec::with_capacity(k),
            collision_free: Vec::with_capacity(k),
            self_collision_free: Vec::with_capacity(k),
            reached: Vec::new(),
            statuses: Vec::with_capacity(k),
            loops: Vec::with_capacity(k),
            evaluations: Vec::with_capacity(k),
            online_seconds: Vec::with_capacity(k),
            traces: Vec::new(),
            warnings: Vec::with_capacity(k),
        })
    }

    fn push<G>(&mut self, s: Solution<G>, keep_trace: bool) {
        self.configs.extend_from_slice(&s.config);
        self.errors.push(s.error);
        self.position_errors.push(s.position_error);
        self.angle_errors.push(s.angle_error);
        self.collision_free.push(s.collision_free);
        self.self_collision_free.push(s.self_collision_free);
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
        self.warnings.push(s.warnings);
    }
}

/// Reads `K` flat row-major `(D+1)²` matrices as rigid frames; a bad one is
/// named `targets[first + i]`, its index in the caller's whole batch. The
/// frames are reserved without aborting (K is the caller's).
pub fn targets<const D: usize>(flat: &[f64], first: usize) -> Result<Vec<Frame<D>>> {
    let n = (D + 1) * (D + 1);
    if !flat.len().is_multiple_of(n) {
        return Err(invalid!("targets must be an array of {}x{} matrices", D + 1, D + 1));
    }
    let mut frames = reserve(flat.len() / n, &|| format!("{} targets as frames", flat.len() / n))?;
    for (i, g) in flat.chunks_exact(n).enumerate() {
        frames.push(Frame::<D>::from_homogeneous(g, &format!("targets[{}]", first + i))?);
    }
    Ok(frames)
}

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
        solve(m, &targets[i], obstacles, &Options { seed: seeds[i], ..*opts })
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
    let mut columns = Columns::with_capacity(targets.len(), m.n_modules())?;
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
            let s = solve(&m, target, Some(&grid), &Options { seed: seeds[i], ..opts }).unwrap();
            assert_eq!(&batch.configs[i * 20..(i + 1) * 20], &s.config[..], "problem {i}");
            assert_eq!(batch.errors[i].to_bits(), s.error.to_bits());
            assert_eq!((batch.statuses[i], batch.loops[i], batch.evaluations[i]), (s.status, s.loops, s.evaluations));
            assert_eq!((batch.collision_free[i], Some(batch.reached[i])), (s.collision_free, s.reached));
            assert_eq!(batch.traces[i], s.trace);
            assert_eq!(batch.warnings[i], s.warnings);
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
