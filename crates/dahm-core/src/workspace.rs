//! Workspace maps (docs/algorithm.md §18): where the end origin of a
//! manipulator can be, as counts of configurations per cell of a grid over
//! `[-h, h]^d`, and, with something to avoid, how many of them are
//! collision-free.
//!
//! Exact by enumeration when the manipulator has at most
//! [`MAX_ENUMERATED`] configurations (a depth-first walk that composes each
//! module's frame once per prefix and, with obstacles, drops a prefix's whole
//! subtree at its first collision); otherwise sampled: uniform random
//! configurations, sample `i` drawn from its own generator so that the map
//! depends only on the seed and the number of samples, never on the threads.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use crate::error::{invalid, Error, Result};
use crate::frame::{Frame, Vector};
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::rng::SplitMix64;

/// The most configurations enumerated exactly (2^24: eight modules of eight).
pub const MAX_ENUMERATED: u64 = 1 << 24;

/// The samples of a sampled map unless told otherwise.
pub const DEFAULT_SAMPLES: u64 = 1 << 20;

/// The most cells a map may have (a 256³ voxel grid).
pub const MAX_MAP_CELLS: usize = 1 << 24;

/// Samples drawn from one generator: the unit of work (and of determinism).
const CHUNK: u64 = 4096;

/// SplitMix64's increment per draw (docs/algorithm.md §5.1).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// What to map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceOptions {
    /// Cells per axis of the map.
    pub n: usize,
    /// The half size h of the mapped cube `[-h, h]^d`; None: the reach bound.
    pub half_size: Option<f64>,
    /// Samples of a sampled map; None: exact when the configurations can be
    /// enumerated, else [`DEFAULT_SAMPLES`]. Some(k) samples k configurations
    /// even when they could be enumerated.
    pub samples: Option<u64>,
    /// The seed of the samples.
    pub seed: u64,
}

/// A workspace map.
#[derive(Debug, Clone, PartialEq)]
pub struct Workspace {
    /// Cells per axis.
    pub n: usize,
    /// The mapped cube is `[-h, h]^d`.
    pub half_size: f64,
    /// Per cell (C order, x first), the configurations (or samples) whose end
    /// origin lies in it.
    pub counts: Vec<u64>,
    /// Per cell, those of them that are collision-free (every cell of
    /// `counts` when nothing is avoided).
    pub free: Vec<u64>,
    /// Configurations enumerated, or samples drawn.
    pub total: u64,
    /// Of them, collision-free.
    pub free_total: u64,
    /// End origins outside the mapped cube (counted in `total`, not in a cell).
    pub outside: u64,
    /// Whether every configuration was enumerated (else sampled).
    pub exact: bool,
}

impl Workspace {
    /// The fraction of configurations that are collision-free.
    pub fn free_fraction(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            self.free_total as f64 / self.total as f64
        }
    }

    /// The standard error of [`Workspace::free_fraction`]: 0 when exact,
    /// `sqrt(p (1 - p) / samples)` when sampled.
    pub fn free_fraction_error(&self) -> f64 {
        if self.exact || self.total == 0 {
            return 0.0;
        }
        let p = self.free_fraction();
        (p * (1.0 - p) / self.total as f64).sqrt()
    }
}

/// The cells of a map, and where an end origin falls.
struct Cells<const D: usize> {
    n: usize,
    half_size: f64,
    delta: f64,
}

impl<const D: usize> Cells<D> {
    /// The linear index of the cell holding `p`, if inside `[-h, h]^d`.
    #[inline]
    fn index(&self, p: &Vector<D>) -> Option<usize> {
        let mut index = 0;
        for k in 0..D {
            let x = ((p[k] + self.half_size) / self.delta).floor();
            if !(x >= 0.0 && x < self.n as f64) {
                // The upper face belongs to the last cell.
                if p[k] == self.half_size {
                    index = index * self.n + (self.n - 1);
                    continue;
                }
                return None;
            }
            index = index * self.n + x as usize;
        }
        Some(index)
    }
}

/// Counts gathered by one unit of work.
pub(crate) struct Tally {
    counts: Vec<u64>,
    /// Empty when nothing is avoided (every configuration is free).
    free: Vec<u64>,
    total: u64,
    free_total: u64,
    outside: u64,
}

impl Tally {
    /// Zero counts of `cells` cells, and free counts `with_free`; `None`
    /// when the memory cannot be had.
    fn new(cells: usize, with_free: bool) -> Option<Self> {
        let zeros = |len| crate::error::filled(len, 0u64, &String::new).ok();
        let (counts, free) = (zeros(cells)?, zeros(if with_free { cells } else { 0 })?);
        Some(Tally { counts, free, total: 0, free_total: 0, outside: 0 })
    }

    /// Adds `other`'s counts to these.
    fn add(&mut self, other: &Tally) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        for (a, b) in self.free.iter_mut().zip(&other.free) {
            *a += b;
        }
        self.total += other.total;
        self.free_total += other.free_total;
        self.outside += other.outside;
    }

    #[inline]
    fn count(&mut self, cell: Option<usize>, weight: u64, free: bool) {
        self.total += weight;
        if free {
            self.free_total += weight;
        }
        match cell {
            Some(c) => {
                self.counts[c] += weight;
                if free {
                    if let Some(f) = self.free.get_mut(c) {
                        *f += weight;
                    }
                }
            }
            None => self.outside += weight,
        }
    }
}

/// The map of `m` (docs/algorithm.md §18), avoiding what `avoid` says, on
/// `threads` worker threads (0: one per core) while the calling thread calls
/// `watch` with the units done so far about every [`crate::WATCH_EVERY`]; a
/// false watch stops the work (`Error::Interrupted`). The map is the same
/// on any number of threads.
pub fn workspace<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &WorkspaceOptions,
    threads: usize,
    watch: &mut dyn FnMut(usize) -> bool,
) -> Result<Workspace> {
    let stopped = AtomicBool::new(false);
    let with_free = avoid.any();
    // One tally per worker thread, reserved before the work starts so that a
    // map too large for the memory is refused here, not aborted in a worker;
    // a unit counts into whichever tally is free. The counts are integers:
    // their sum does not depend on which thread counted what.
    let mut map =
        |units: usize, cells_count: usize, work: &(dyn Fn(usize, &mut Tally) -> Result<()> + Sync)| -> Result<Tally> {
            let workers = crate::pool::workers_for(threads, units);
            let tallies = (0..workers).map(|_| Tally::new(cells_count, with_free)).collect::<Option<Vec<_>>>();
            let tallies = tallies.ok_or_else(|| {
                let maps = if with_free { "counts and free counts" } else { "counts" };
                invalid!(
                    "a workspace map of {n}^{D} cells needs {} bytes ({maps} of {cells_count} cells for each of \
                     {workers} worker threads), more memory than could be had; choose a smaller n{}",
                    workers * 8 * cells_count * if with_free { 2 } else { 1 },
                    if workers > 1 { " or fewer threads" } else { "" },
                    n = opts.n
                )
            })?;
            let slots: Vec<Mutex<Tally>> = tallies.into_iter().map(Mutex::new).collect();
            let one = |u: usize| {
                if stopped.load(Ordering::Relaxed) {
                    return Err(Error::Interrupted);
                }
                // At most `workers` units run at once, so one tally is free;
                // waiting on one is only a fallback.
                let mut slot = slots.iter().find_map(|s| s.try_lock().ok());
                let mut tally = match slot.take() {
                    Some(t) => t,
                    None => slots[u % slots.len()].lock().unwrap_or_else(|e| e.into_inner()),
                };
                work(u, &mut tally)
            };
            let mut go_on = |done: usize| {
                let go = !stopped.load(Ordering::Relaxed) && watch(done);
                if !go {
                    stopped.store(true, Ordering::Relaxed);
                }
                go
            };
            // Each unit's counts go into a tally as it ends, so nothing is
            // kept per unit: any number of samples runs in this memory.
            let out = crate::pool::each(units, threads, one, &mut go_on);
            if stopped.load(Ordering::Relaxed) {
                return Err(Error::Interrupted);
            }
            out?;
            let mut slots = slots.into_iter().map(|s| s.into_inner().unwrap_or_else(|e| e.into_inner()));
            let mut sum = slots.next().expect("one tally at least");
            for t in slots {
                sum.add(&t);
            }
            Ok(sum)
        };
    let n = opts.n;
    let cells_count = n.checked_pow(D as u32).filter(|&c| n >= 1 && c <= MAX_MAP_CELLS).ok_or_else(|| {
        invalid!("a workspace map of n = {n} cells per axis in {D}D is too large (at most {MAX_MAP_CELLS} cells)")
    })?;
    let half_size = opts.half_size.unwrap_or_else(|| m.reach());
    crate::grid::check_half_size(half_size)?;
    let cells = Cells::<D> { n, half_size, delta: 2.0 * half_size / n as f64 };
    let count = m.modules().iter().try_fold(1u64, |a, x| a.checked_mul(x.n_configs() as u64));
    let exact = opts.samples.is_none() && count.is_some_and(|c| c <= MAX_ENUMERATED);
    let tallies = if exact {
        // One unit per configuration of the first module (or of the first two).
        let split = split_depth(m);
        let units = m.modules()[..split].iter().map(|x| x.n_configs()).product();
        let work = |u: usize, tally: &mut Tally| enumerate(m, avoid, &cells, split, u, tally);
        map(units, cells_count, &work)?
    } else {
        let samples = opts.samples.unwrap_or(DEFAULT_SAMPLES);
        if samples == 0 {
            return Err(invalid!("samples must be at least 1"));
        }
        let units =
            usize::try_from(samples.div_ceil(CHUNK)).map_err(|_| invalid!("samples = {samples} is too many"))?;
        let work = |u: usize, tally: &mut Tally| {
            let drawn = CHUNK.min(samples - u as u64 * CHUNK);
            sample(m, avoid, &cells, opts.seed, u as u64, drawn, tally)
        };
        map(units, cells_count, &work)?
    };
    let all = tallies;
    let free = if with_free {
        all.free
    } else {
        let what = || format!("the free counts of a workspace map of {n}^{D} cells");
        crate::error::collected(all.counts.iter().copied(), &what)?
    };
    Ok(Workspace {
        n,
        half_size,
        counts: all.counts,
        free,
        total: all.total,
        free_total: all.free_total,
        outside: all.outside,
        exact,
    })
}

/// Modules whose configurations split an enumeration into units: enough
/// for a few dozen units (so that threads balance), one or two modules.
fn split_depth<const D: usize>(m: &Manipulator<D>) -> usize {
    if m.n_modules() >= 2 && m.modules()[0].n_configs() < 32 {
        2
    } else {
        1
    }
}

/// Enumerates every configuration whose first `split` modules spell unit
/// `u` (mixed radix, module 0 most significant).
fn enumerate<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    cells: &Cells<D>,
    split: usize,
    u: usize,
    tally: &mut Tally,
) -> Result<()> {
    let n = m.n_modules();
    let mut config = vec![0; n];
    let mut rest = u;
    for i in (0..split).rev() {
        let c = m.modules()[i].n_configs();
        config[i] = rest % c;
        rest /= c;
    }
    let mut bases = vec![Frame::<D>::identity(); n + 1];
    // The prefix: a collision there makes every completion collide.
    let mut free = true;
    for i in 0..split {
        free = free && !avoid.module_collides(m, i, config[i], &bases[i], |k| (bases[k], config[k]));
        bases[i + 1] = bases[i].compose(m.modules()[i].frame(config[i]));
    }
    walk(m, avoid, cells, split, free, &mut config, &mut bases, tally)
}

/// The depth-first walk from module `i`: every configuration is visited
/// (each end origin is part of the workspace); collisions are tested only
/// along prefixes that are still free, so a collision's subtree costs no
/// further test.
#[allow(clippy::too_many_arguments)]
fn walk<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    cells: &Cells<D>,
    i: usize,
    free: bool,
    config: &mut [usize],
    bases: &mut [Frame<D>],
    tally: &mut Tally,
) -> Result<()> {
    let n = m.n_modules();
    if i == n {
        tally.count(cells.index(&bases[n].b), 1, free);
        return Ok(());
    }
    if i + 3 == n.max(3) {
        crate::interrupt::check()?;
    }
    let module = &m.modules()[i];
    for j in 0..module.n_configs() {
        config[i] = j;
        let here = free && !avoid.module_collides(m, i, j, &bases[i], |k| (bases[k], config[k]));
        bases[i + 1] = bases[i].compose(module.frame(j));
        walk(m, avoid, cells, i + 1, here, config, bases, tally)?;
    }
    Ok(())
}

/// `drawn` uniform random configurations of chunk `u`, from a generator of
/// its own.
fn sample<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    cells: &Cells<D>,
    seed: u64,
    u: u64,
    drawn: u64,
    tally: &mut Tally,
) -> Result<()> {
    // Chunk u starts where u·CHUNK draws of one sequence would have left the
    // state of SplitMix64 (a counter): the chunks are disjoint runs of it.
    let skipped = u.wrapping_mul(CHUNK).wrapping_mul(m.n_modules() as u64);
    let mut rng = SplitMix64::new(seed.wrapping_add(skipped.wrapping_mul(GOLDEN_GAMMA)));
    let mut config = vec![0; m.n_modules()];
    for _ in 0..drawn {
        crate::interrupt::check()?;
        for (c, module) in config.iter_mut().zip(m.modules()) {
            *c = rng.below(module.n_configs());
        }
        let free = !avoid.any() || avoid.is_free(m, &config);
        tally.count(cells.index(&m.forward(&config).b), 1, free);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::module::Module;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn vgt(n: usize) -> Manipulator<2> {
        Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), n).unwrap()
    }

    fn opts(n: usize, samples: Option<u64>) -> WorkspaceOptions {
        WorkspaceOptions { n, half_size: None, samples, seed: 7 }
    }

    #[test]
    fn enumeration_counts_every_configuration_once() {
        let m = vgt(5);
        let grid = ObstacleGrid::<2>::p_field(40, m.l_max()).unwrap();
        let map = workspace(&m, &Avoid::new(Some(&grid), true), &opts(16, None), 2, &mut |_| true).unwrap();
        assert!(map.exact);
        assert_eq!(map.total, 8u64.pow(5));
        assert_eq!(map.counts.iter().sum::<u64>() + map.outside, map.total);
        // The free ones, configuration by configuration.
        let avoid = Avoid::new(Some(&grid), true);
        let mut free = 0;
        for k in 0..8usize.pow(5) {
            let c: Vec<usize> = (0..5).rev().map(|i| k / 8usize.pow(i) % 8).collect();
            free += u64::from(avoid.is_free(&m, &c));
        }
        assert_eq!(map.free_total, free);
        assert_eq!(map.free.iter().sum::<u64>(), free);
        assert!(free > 0 && free < map.total, "{free}");
        assert_eq!(map.free_fraction_error(), 0.0);
    }

    #[test]
    fn samples_are_one_generator_whatever_the_chunks() {
        let m = vgt(6);
        let samples = 2 * CHUNK + 17;
        let map =
            workspace(&m, &Avoid::new(None::<&ObstacleGrid<2>>, false), &opts(8, Some(samples)), 3, &mut |_| true)
                .unwrap();
        assert!(!map.exact);
        assert_eq!(map.total, samples);
        let cells = Cells::<2> { n: 8, half_size: m.reach(), delta: 2.0 * m.reach() / 8.0 };
        let mut rng = SplitMix64::new(7);
        let mut counts = vec![0u64; 64];
        for _ in 0..samples {
            let c: Vec<usize> = (0..6).map(|_| rng.below(8)).collect();
            if let Some(i) = cells.index(&m.forward(&c).b) {
                counts[i] += 1;
            }
        }
        assert_eq!(map.counts, counts);
        assert_eq!(map.free, map.counts);
    }

    #[test]
    fn a_sampled_free_fraction_is_within_its_error() {
        let m = vgt(6);
        let grid = ObstacleGrid::<2>::s_field(40, m.l_max()).unwrap();
        let avoid = Avoid::new(Some(&grid), false);
        let exact = workspace(&m, &avoid, &opts(10, None), 1, &mut |_| true).unwrap();
        let sampled = workspace(&m, &avoid, &opts(10, Some(20_000)), 2, &mut |_| true).unwrap();
        let stopped = workspace(&m, &avoid, &opts(10, Some(20_000)), 2, &mut |_| false);
        assert_eq!(stopped, Err(Error::Interrupted));
        let (p, e) = (sampled.free_fraction(), sampled.free_fraction_error());
        assert!(e > 0.0 && (p - exact.free_fraction()).abs() < 4.0 * e, "{p} ± {e} vs {}", exact.free_fraction());
    }

    #[test]
    fn any_number_of_samples_runs_in_bounded_memory_and_stops_when_asked() {
        // 2^60 samples once kept a result per unit of 4096: 9 PB, an abort.
        let m = vgt(3);
        let nothing = Avoid::new(None::<&ObstacleGrid<2>>, false);
        for samples in [1 << 60, u64::MAX] {
            for threads in [1, 2] {
                let mut calls = 0;
                let stopped = workspace(&m, &nothing, &opts(8, Some(samples)), threads, &mut |_| {
                    calls += 1;
                    calls < 3
                });
                assert_eq!(stopped, Err(Error::Interrupted));
            }
        }
    }

    #[test]
    fn bad_sizes_are_refused() {
        let m = vgt(3);
        let nothing = Avoid::new(None::<&ObstacleGrid<2>>, false);
        assert!(workspace(&m, &nothing, &opts(0, None), 1, &mut |_| true).is_err());
        assert!(workspace(&m, &nothing, &opts(1 << 13, None), 1, &mut |_| true).is_err());
        assert!(workspace(&m, &nothing, &opts(8, Some(0)), 1, &mut |_| true).is_err());
        let bad = WorkspaceOptions { half_size: Some(f64::NAN), ..opts(8, None) };
        assert!(workspace(&m, &nothing, &bad, 1, &mut |_| true).is_err());
    }
}
