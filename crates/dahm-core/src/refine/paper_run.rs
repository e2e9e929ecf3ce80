//! The paper method's run inside refine (docs/algorithm.md §11.4): the
//! loop of `method="paper"` (§6, `crate::paper`) step for step, draw for
//! draw, with refine's collision test, that stops before a step whose
//! evaluations could pass its allowance. Each step's cost is bounded from
//! the modules it will search (exact when they all have the same number of
//! configurations), so a run whose steps fit in the allowance is the paper
//! method's own run, whatever their number, and a run that does not fit
//! never passes the allowance.

use crate::error::Result;
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::problem::Options;
use crate::refine::chain::Budget;
use crate::rng::SplitMix64;
use crate::search::Search;

/// The paper method's answer: its configuration, its loops, and whether it
/// ran to its own end (no module collides, no escape is left, or the
/// options' `max_loops`) rather than to the end of its allowance.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PaperAnswer {
    pub config: Vec<usize>,
    pub loops: usize,
    pub finished: bool,
}

/// The paper method (two-by-two inverse kinematics, then first collision,
/// escaping and reconfiguration, `opts.iterations` pair searches each) with
/// `opts.seed`, `opts.mean`, `opts.l`, `opts.weight`, `opts.max_loops` and
/// the collision test of `avoid`, within `share` evaluations (and what is
/// left of `budget`, which it spends). None when even its inverse
/// kinematics could pass the allowance.
pub(super) fn paper_run<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &Options,
    share: u64,
    budget: &mut Budget,
) -> Result<Option<PaperAnswer>> {
    let share = share.min(budget.limit.saturating_sub(budget.used));
    let n = m.n_modules();
    let counts: Vec<u64> = m.modules().iter().map(|x| x.n_configs() as u64).collect();
    if inverse_kinematics_cost(&counts) > share {
        return Ok(None);
    }
    let mut rng = SplitMix64::new(opts.seed);
    let mut search = Search::new(m, *target, m.metric(opts.l), opts.mean);
    // `method="paper"`'s inverse kinematics: the multi-module search with
    // pairs, which is the two-by-two method.
    search.multi_module(&mut rng, 2)?;
    let (mut loops, mut finished) = (0usize, true);
    let mut previous: Option<(usize, usize)> = None;
    loop {
        crate::interrupt::check()?;
        loops += 1;
        let config = search.config();
        let Some(m_col) = avoid.first_collision(m, &config) else { break };
        if loops == opts.max_loops {
            break;
        }
        let Some(m_pos) = posterior_module(previous, m_col) else { break };
        let step = counts[m_pos].saturating_add(reconfiguration_cost(&counts[(m_col + 1).min(n)..], opts.iterations));
        if search.evaluations.saturating_add(step) > share {
            finished = false;
            break;
        }
        search.escape(avoid, m_col, m_pos, opts.weight);
        search.iterate_sets(&mut rng, m_col + 1, opts.iterations, 2)?;
        previous = Some((m_col, m_pos));
    }
    debug_assert!(search.evaluations <= share);
    budget.used += search.evaluations;
    Ok(Some(PaperAnswer { config: search.config(), loops, finished }))
}

/// The paper's posterior module (`crate::paper`, [3.2 C.1]): the module
/// before the first collision, or one further back when the same module
/// collides again after the last escaping; None once that would pass the base.
fn posterior_module(previous: Option<(usize, usize)>, m_col: usize) -> Option<usize> {
    match previous {
        Some((c, p)) if c == m_col => p.checked_sub(1),
        _ => m_col.checked_sub(1),
    }
}

/// The two largest of `counts` (0 where there are fewer).
fn two_largest(counts: &[u64]) -> (u64, u64) {
    counts.iter().fold((0, 0), |(a, b), &c| if c > a { (c, a) } else { (a, b.max(c)) })
}

/// At most the evaluations of the two-by-two inverse kinematics: ⌈N/2⌉
/// pair searches (one module alone when N = 1).
pub(super) fn inverse_kinematics_cost(counts: &[u64]) -> u64 {
    let (a, b) = two_largest(counts);
    if counts.len() == 1 {
        return a;
    }
    (counts.len().div_ceil(2) as u64).saturating_mul(a.saturating_mul(b))
}

/// At most the evaluations of a reconfiguration of the modules `anterior`:
/// `iterations` pair searches among them (single searches when there is
/// one, none when there is none).
fn reconfiguration_cost(anterior: &[u64], iterations: usize) -> u64 {
    let (a, b) = two_largest(anterior);
    let each = if anterior.len() == 1 { a } else { a.saturating_mul(b) };
    (iterations as u64).saturating_mul(each)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_bound_each_search() {
        assert_eq!(two_largest(&[3, 8, 5, 8]), (8, 8));
        assert_eq!(two_largest(&[3, 9, 5]), (9, 5));
        assert_eq!(inverse_kinematics_cost(&[8; 5]), 3 * 64);
        assert_eq!(inverse_kinematics_cost(&[7]), 7);
        assert_eq!(reconfiguration_cost(&[], 10), 0);
        assert_eq!(reconfiguration_cost(&[6], 10), 60);
        assert_eq!(reconfiguration_cost(&[6, 4, 2], 10), 240);
    }
}
