//! The paper's online algorithm [3.2], Fig. 3: inverse kinematics, then the
//! loop of finding the first collision, escaping and reconfiguration
//! (docs/algorithm.md §6). The inverse-kinematics-only methods are its first
//! step alone; `multi-module` is the loop with k pending modules per search.

use crate::error::Result;
use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::problem::{Method, Options, Outcome, Status, StepKind, Trace};
use crate::rng::SplitMix64;
use crate::search::Search;

/// The method's answer before it is measured: inverse kinematics, then (for
/// Paper and MultiModule) the loop of first collision, escaping and
/// reconfiguration until no module collides, the posterior module steps
/// back past the base, or `max_loops` passes were made.
pub(crate) fn paper_loop<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &Options,
) -> Result<Outcome> {
    let mut rng = SplitMix64::new(opts.seed);
    let mut search = Search::new(m, *target, m.metric(opts.l), opts.mean);
    let mut trace = Trace::new(opts.trace);
    let k = pending_modules(opts);
    inverse_kinematics(&mut search, &mut rng, opts)?;
    trace.record(StepKind::InverseKinematics, None, None, &search.config());

    let (mut status, mut loops) = (Status::Ok, 0);
    if !opts.method.ik_only() {
        let mut previous: Option<(usize, usize)> = None; // (m_col, m_pos) of the last escaping
        loop {
            crate::interrupt::check()?;
            loops += 1;
            let config = search.config();
            let m_col = avoid.first_collision(m, &config);
            trace.record(StepKind::FirstCollision, m_col, None, &config);
            let Some(m_col) = m_col else { break };
            if loops == opts.max_loops {
                status = Status::LoopLimit;
                break;
            }
            let Some(m_pos) = posterior_module(previous, m_col) else {
                status = Status::NoEscape;
                break;
            };
            search.escape(avoid, m_col, m_pos, opts.weight);
            trace.record(StepKind::Escaping, Some(m_col), Some(m_pos), &search.config());
            reconfigure(&mut search, &mut rng, m_col, opts.iterations, k)?;
            trace.record(StepKind::Reconfiguration, Some(m_col), None, &search.config());
            previous = Some((m_col, m_pos));
        }
    }
    Ok(Outcome { config: search.config(), status, loops, evaluations: search.evaluations, trace, warnings: Vec::new() })
}

/// Pending modules per search: k for MultiModule, 2 (the paper's pairs) otherwise.
fn pending_modules(opts: &Options) -> usize {
    if opts.method == Method::MultiModule {
        opts.k
    } else {
        2
    }
}

/// Step 1 [2.2.1], [3.2 A]: every module decided by the method's searches.
fn inverse_kinematics<const D: usize>(search: &mut Search<'_, D>, rng: &mut SplitMix64, opts: &Options) -> Result<()> {
    match opts.method {
        Method::Suthakorn => search.suthakorn(),
        Method::Iteration => {
            search.two_by_two(rng)?;
            search.iterate(rng, 0, opts.iterations)
        }
        // Two-by-two, Paper and MultiModule: k pending modules (2 for the first two).
        _ => search.multi_module(rng, pending_modules(opts)),
    }
}

/// The posterior module of escaping [3.2 C.1], [D.7]: the module before the
/// first collision, or one further back when the same module collides again
/// after the last escaping; None once that would pass the base.
fn posterior_module(previous: Option<(usize, usize)>, m_col: usize) -> Option<usize> {
    match previous {
        Some((c, p)) if c == m_col => p.checked_sub(1),
        _ => m_col.checked_sub(1),
    }
}

/// Step 4, reconfiguration [2.2.4], [3.2 D]: `iterations` searches of `k`
/// pending modules drawn among the anterior part `m_col + 1 .. N`, the
/// modules up to the first collision held.
fn reconfigure<const D: usize>(
    search: &mut Search<'_, D>,
    rng: &mut SplitMix64,
    m_col: usize,
    iterations: usize,
    k: usize,
) -> Result<()> {
    search.iterate_sets(rng, m_col + 1, iterations, k)
}
