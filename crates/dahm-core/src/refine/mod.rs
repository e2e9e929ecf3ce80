//! `method="refine"` (docs/algorithm.md §11): the paper method's answer, or
//! a steered growth when that collides, improved by collision-aware local
//! moves that keep the whole chain collision-free, within a fixed budget of
//! evaluations.
//!
//! One evaluation is one distance (or lower bound of a distance) to the
//! target computed for a candidate: a configuration of the paper start's
//! searches, a changed prefix, a table entry, or a k-d tree cell. Collision
//! tests are not counted; each belongs to a counted candidate.

mod chain;
mod kdtree;
mod moves;
mod start;
mod tail;

use crate::error::Result;
use crate::frame::Frame;
use crate::least::TIE;
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::paper::paper_loop;
use crate::problem::{Method, Options, Outcome, Status, Trace};
use crate::rng::SplitMix64;

use chain::{Budget, Chain};
use moves::{Exhausted, Refiner};
pub use tail::TailTable;

/// The default budget of evaluations of one refine solve.
pub const DEFAULT_BUDGET: u64 = 200_000;

/// The paper starts and their single-move descents may use at most
/// 1/START_SHARE of the budget: each start's max_loops is lowered until its
/// worst case fits in half of what is left of that share (so that a paper
/// run caught in a cycle of escapes leaves room for the next).
const START_SHARE: u64 = 2;

/// No paper start may use more than 1/PAPER_SHARE of the starts' share: a
/// paper run that needs more loops is most likely caught in a cycle of
/// escapes (its answer would collide), and the next seed is a better use.
const PAPER_SHARE: u64 = 8;

/// The default number of paper starts.
pub const DEFAULT_RESTARTS: usize = 8;

/// Start r uses the seed `seed + RESTART_STRIDE·r` (r = 0: the caller's).
pub const RESTART_STRIDE: u64 = 1000;

/// Prefix modules a kick moves at random.
const KICK_MODULES: usize = 2;

/// Kicks in a row without a better answer after which refine stops.
const STALL_KICKS: usize = 8;

/// Draws a kick makes before it gives up (each costs an evaluation).
const KICK_TRIES: usize = 32;

/// Solves one problem with refine; see the module documentation.
pub fn refine<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &Options,
) -> Result<Outcome> {
    let avoid = *avoid;
    let metric = m.metric(opts.l);
    let table = TailTable::cached(m, metric);
    let mut budget = Budget { used: 0, limit: opts.budget.unwrap_or(DEFAULT_BUDGET) };
    let restarts = opts.restarts.unwrap_or(DEFAULT_RESTARTS);

    // The starts, within 1/START_SHARE of the budget, each paper run and
    // each descent given at most half of what is left of that share and at
    // most 1/PAPER_SHARE of it: the paper method's answer with
    // the caller's seed, the steered growth from the base, then the paper
    // method's answers with seeds seed + STRIDE·r; each descended by single
    // moves.
    let share_end = budget.limit / START_SHARE;
    let half_left = |b: &Budget| share_end.saturating_sub(b.used) / 2;
    let mut starts: Vec<Chain<'_, D, O>> = Vec::new();
    let mut first_start: Option<(Vec<usize>, usize)> = None;
    for r in 0..=restarts {
        let chain = if r == 1 {
            let mut chain = Chain::new(
                m,
                avoid,
                *target,
                metric,
                first_start.as_ref().map_or_else(|| vec![0; m.n_modules()], |s| s.0.clone()),
            );
            let mut sub =
                Budget { used: budget.used, limit: budget.limit.min(budget.used.saturating_add(half_left(&budget))) };
            let grown = grow_start(&mut chain, &table, &mut sub, starts.is_empty(), None);
            budget.used = sub.used;
            if !grown {
                continue;
            }
            chain
        } else {
            let seed = opts.seed.wrapping_add(RESTART_STRIDE.wrapping_mul(r.saturating_sub(1) as u64));
            let share = half_left(&budget).min(share_end / PAPER_SHARE);
            let Some((config, loops)) = paper_start(m, target, &avoid, &Options { seed, ..*opts }, share, &mut budget)?
            else {
                break;
            };
            let chain = Chain::new(m, avoid, *target, metric, config);
            if first_start.is_none() {
                first_start = Some((chain.config.clone(), loops));
            }
            if chain.collision_free() {
                chain
            } else {
                // Repaired: its modules before the first collision kept, the
                // rest grown (steered) within the start's allowance.
                let mut chain = chain;
                let kept = avoid.first_contact(m, &chain.config).map_or(0, |c| c.kept());
                let from = kept.min(table.first);
                let cap = half_left(&budget).min(share_end / PAPER_SHARE);
                let mut sub = Budget { used: budget.used, limit: budget.limit.min(budget.used.saturating_add(cap)) };
                let grown = from > 0 && start::grow(&mut chain, &table, from, &mut sub, None) == Ok(true);
                budget.used = sub.used;
                if !grown {
                    continue;
                }
                chain
            }
        };
        let cap = half_left(&budget).min(share_end / PAPER_SHARE);
        starts.push(descend_within(chain, &table, &mut budget, cap, opts.tol));
        if starts.last().is_some_and(|c| c.within(opts.tol)) {
            break;
        }
    }
    let (fallback, loops) = first_start.unwrap_or_else(|| (vec![0; m.n_modules()], 0));
    if starts.is_empty() {
        // No start is collision-free: the growth may use the whole budget.
        let mut chain = Chain::new(m, avoid, *target, metric, fallback.clone());
        // Steered first, within half of what is left; then the real
        // targets' random growth, with the rest.
        let mut sub = Budget { used: budget.used, limit: budget.used + (budget.limit - budget.used) / 2 };
        let steered = grow_start(&mut chain, &table, &mut sub, true, None);
        budget.used = sub.used;
        let mut rng = SplitMix64::new(opts.seed);
        if !steered && !grow_start(&mut chain, &table, &mut budget, false, Some(&mut rng)) {
            // Honest either way: the fallback (the first start, or every
            // module in configuration 0 when the budget allowed no start) is
            // tested, a test that costs no evaluation.
            let free = Chain::new(m, avoid, *target, metric, fallback.clone()).collision_free();
            crate::interrupt::check()?;
            return Ok(outcome(fallback, if free { Status::Ok } else { Status::Collides }, loops, budget.used));
        }
        starts.push(chain);
    }

    // The starts from the best: descended with pair moves too, while the
    // budget lasts.
    let mut exhausted = budget.used >= budget.limit;
    let mut order: Vec<usize> = (0..starts.len()).collect();
    order.sort_by(|&a, &b| starts[a].value.total_cmp(&starts[b].value).then(a.cmp(&b)));
    let mut best = starts[order[0]].clone();
    let mut refiner = Refiner::new(best.clone(), &table, budget, opts.tol);
    for &s in &order {
        if exhausted || best.within(opts.tol) {
            break;
        }
        refiner.chain = starts[s].clone();
        exhausted = refiner.descend(true).is_err();
        if refiner.chain.value < best.value - TIE {
            best = refiner.chain.clone();
        }
    }

    // Iterated local search on the best: kick, descend, keep only a better
    // result; it stops after STALL_KICKS kicks in a row without one.
    let mut rng = SplitMix64::new(opts.seed);
    let mut stalled = 0;
    while !exhausted && !best.within(opts.tol) && stalled < STALL_KICKS {
        refiner.chain = best.clone();
        match refiner.kick(&mut rng, KICK_MODULES, KICK_TRIES) {
            Ok(true) => {}
            Ok(false) | Err(Exhausted) => break,
        }
        exhausted = refiner.descend(true).is_err();
        if refiner.chain.value < best.value - TIE {
            best = refiner.chain.clone();
            stalled = 0;
        } else {
            stalled += 1;
        }
    }
    crate::interrupt::check()?;
    Ok(outcome(best.config, Status::Ok, loops, refiner.budget.used))
}

/// A chain descended by single moves within `cap` more evaluations (and the
/// budget).
fn descend_within<'a, const D: usize, O: Obstacles<D> + ?Sized>(
    chain: Chain<'a, D, O>,
    table: &'a TailTable<D>,
    budget: &mut Budget,
    cap: u64,
    tol: Option<(f64, f64)>,
) -> Chain<'a, D, O> {
    let sub = Budget { used: budget.used, limit: budget.limit.min(budget.used.saturating_add(cap)) };
    let mut refiner = Refiner::new(chain, table, sub, tol);
    // Running out of the cap only ends this descent; the moves made stay.
    let _ = refiner.descend(false);
    budget.used = refiner.budget.used;
    refiner.chain
}

fn outcome(config: Vec<usize>, status: Status, loops: usize, evaluations: u64) -> Outcome {
    Outcome { config, status, loops, evaluations, trace: Trace::new(false) }
}

/// The paper method with the caller's options and seed, its max_loops
/// lowered so that its worst case fits in `share` evaluations (none when
/// even one loop does not fit). Returns its configuration and loops.
fn paper_start<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &Options,
    share: u64,
    budget: &mut Budget,
) -> Result<Option<(Vec<usize>, usize)>> {
    let (ik, per_loop) = paper_cost(m, opts.iterations);
    if share < ik.saturating_add(per_loop) || budget.used.saturating_add(share) > budget.limit {
        return Ok(None);
    }
    let max_loops = opts.max_loops.min(((share - ik) / per_loop) as usize).max(1);
    let paper = Options { method: Method::Paper, max_loops, trace: false, tol: None, ..*opts };
    let s = paper_loop(m, target, avoid, &paper)?;
    budget.used += s.evaluations;
    Ok(Some((s.config, s.loops)))
}

/// Upper bounds of the evaluations of the paper method's inverse kinematics
/// and of each of its loops (escaping and `iterations` pair searches).
fn paper_cost<const D: usize>(m: &Manipulator<D>, iterations: usize) -> (u64, u64) {
    let j = m.modules().iter().map(|x| x.n_configs() as u64).max().unwrap_or(1);
    let pairs = m.n_modules().div_ceil(2) as u64;
    let pair = j.saturating_mul(j);
    (pairs.saturating_mul(pair), j.saturating_add((iterations as u64).saturating_mul(pair)))
}

/// The growth from the base (steered, or shuffled by `rng`); with `repair`,
/// first from the first collision of `chain` (the modules before it kept).
/// Whether it found a collision-free configuration (then in `chain`) within
/// the budget.
fn grow_start<const D: usize, O: Obstacles<D> + ?Sized>(
    chain: &mut Chain<'_, D, O>,
    table: &TailTable<D>,
    budget: &mut Budget,
    repair: bool,
    mut rng: Option<&mut SplitMix64>,
) -> bool {
    let kept = chain.avoid.first_contact(chain.m, &chain.config).map_or(0, |c| c.kept());
    let from = if repair { kept.min(table.first) } else { 0 };
    let attempts: &[usize] = if from > 0 { &[from, 0] } else { &[0] };
    for &from in attempts {
        match start::grow(chain, table, from, budget, rng.as_deref_mut()) {
            Ok(true) => return true,
            Ok(false) if from > 0 => continue,
            _ => return false,
        }
    }
    false
}

#[cfg(test)]
mod tests;
