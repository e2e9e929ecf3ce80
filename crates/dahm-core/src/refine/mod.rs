//! `method="refine"` (docs/algorithm.md §11): the paper method's answer and
//! other starts (paper runs with other seeds, steered growths) improved by
//! collision-aware local moves that keep the whole chain collision-free,
//! then rounds of search that move the rest of the budget to where it helps,
//! within a fixed budget of evaluations.
//!
//! One evaluation is one distance (or lower bound of a distance) to the
//! target computed for a candidate: a configuration of the paper start's
//! searches, a changed prefix, a tail-table entry, a k-d tree cell, or a
//! module's configuration offered by a growth. Collision tests are not
//! counted; each belongs to a counted candidate.
//!
//! The run is a sequence of stages, each a set of independent jobs whose
//! allowances are fixed before they start; the jobs of a stage may run on
//! several threads, and their results are combined in job order, so the
//! answer is the same for any thread count.

mod chain;
mod kdtree;
mod moves;
mod paper_run;
mod start;
mod tail;

use crate::error::Result;
use crate::frame::{Frame, Metric, Vector};
use crate::least::TIE;
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::problem::{Options, Outcome, Status, Trace};
use crate::rng::SplitMix64;

use chain::{left_divide, Budget, Chain};
pub(crate) use kdtree::KdTree;
use moves::{Cursor, Exhausted, Refiner};
use paper_run::paper_run;
pub use tail::TailTable;

/// The default budget of evaluations of one refine solve.
pub const DEFAULT_BUDGET: u64 = 200_000;

/// The default number of paper starts.
pub const DEFAULT_RESTARTS: usize = 8;

/// Start r uses the seed `seed + RESTART_STRIDE·r` (r = 0: the caller's).
pub const RESTART_STRIDE: u64 = 1000;

/// The paper's own answer may use 1/PAPER_SHARE of the budget, or enough
/// for FIRST_LOOPS loops if that is more (never more than the budget): a
/// paper run that needs more loops is most likely caught in a cycle of
/// escapes, and its answer collides.
const PAPER_SHARE: u64 = 8;
const FIRST_LOOPS: u64 = 32;

/// The other starts may use 1/START_SHARE of what the paper's answer left.
const START_SHARE: u64 = 2;

/// The least allowance worth a job of its own (a start, or a round's search).
const MIN_JOB: u64 = 2_000;

/// The most starts made at once, whatever `restarts` and the budget allow:
/// each is a job held in memory until it runs (restarts = 10^8 with a
/// budget of 2^62 made 6.4 GB of them, then aborted); the later rounds'
/// fresh starts take their seeds past `restarts` as before.
const MAX_STARTS: u64 = 1 << 16;

/// The most allowance of one job of a round: longer rounds would leave the
/// search fewer chances to move its budget where it helps.
const MAX_JOB: u64 = 50_000;

/// Rounds the search aims at, at least, with what the starts left.
const MIN_ROUNDS: u64 = 4;

/// Jobs of a round that searches on many fronts (kicks, or a hard
/// problem's mixture), whatever the thread count.
const ROUND_JOBS: usize = 4;

/// Pair moves a descent on several threads tries side by side, per thread.
const BATCH_PER_THREAD: usize = 4;

/// Lines of search kept from round to round.
const LINES: usize = 4;

/// Prefix modules a kick moves at random.
const KICK_MODULES: usize = 2;

/// Draws a kick makes before it gives up (each costs an evaluation).
const KICK_TRIES: usize = 32;

/// One kick in REGROW_EVERY regrows the chain from a random module instead.
const REGROW_EVERY: u64 = 4;

/// Growths a growth start attempts (each perturbed afresh) before it gives up.
const GROW_ATTEMPTS: u64 = 8;

/// The perturbation of a randomised growth's order: keys times `exp(±NOISE)`.
const NOISE: f64 = 1.0;

/// A problem is hard when the best answer's D is above HARD_RATIO times the
/// D of the nearest tail after its prefix, collisions ignored (tails nearer
/// the target exist there, and the obstacles or the chain stop them) ...
const HARD_RATIO: f64 = 2.0;

/// ... or above FAR times the spacing of the table's end frames (the prefix
/// does not bring the target where the tails are dense) ...
const FAR: f64 = 4.0;

/// ... or when STALL_ROUNDS rounds of kicks in a row (every line settled)
/// have not improved it.
const STALL_ROUNDS: u32 = 2;

/// The search ends, budget left or not, once it has gone on without a gain
/// for (STALL_FACTOR - 1) times the evaluations it took to reach its best
/// (and for at least [`DEFAULT_BUDGET`]).
const STALL_FACTOR: u64 = 4;

/// Without a budget given, a problem whose best answer is still more than
/// EXTEND_FAR times the table's distinct spacing when the default budget is
/// nearly spent gets [`DEFAULT_BUDGET`] more, again while it stays that far,
/// to EXTEND_TIMES times it in all: the few problems whose every start lies
/// in a poor basin get the evaluations that reach a better one, the others
/// cost what they did.
const EXTEND_FAR: f64 = 2.0;
const EXTEND_TIMES: u64 = 4;

/// A kind of work's rate of gain counts from a prior of one unit of gain
/// (in ln D) per PRIOR_EVALUATIONS evaluations.
const PRIOR_EVALUATIONS: f64 = 50_000.0;

/// What one solve shares with all its jobs.
struct Context<'a, const D: usize, O: Obstacles<D> + ?Sized> {
    m: &'a Manipulator<D>,
    avoid: Avoid<'a, D, O>,
    target: Frame<D>,
    metric: Metric,
    table: &'a TailTable<D>,
    opts: &'a Options,
    /// Pair moves a descent tries side by side (1: in turn).
    batch: usize,
}

/// A collision-free configuration and its D.
#[derive(Debug, Clone, PartialEq)]
struct Found {
    config: Vec<usize>,
    value: f64,
}

/// A line of search: its incumbent and where its descent stands.
#[derive(Debug, Clone)]
struct Line {
    found: Found,
    cursor: Cursor,
}

/// What a job reports: its answer and where its descent stands, the
/// evaluations it used, and whether it could go on no further.
#[derive(Debug, Clone, Default)]
struct Report {
    found: Option<Found>,
    cursor: Cursor,
    used: u64,
    stuck: bool,
}

/// How a start is made.
#[derive(Debug, Clone)]
enum Start {
    /// A collision-free configuration as it is.
    Given(Vec<usize>),
    /// A colliding configuration grown again from its first collision (the
    /// modules before it kept if possible).
    Repair(Vec<usize>),
    /// The steered growth from the base (by way of random waypoint `w`, if
    /// given); if it finds nothing, growths perturbed afresh.
    Grow(Option<u64>),
    /// The paper method with a seed and the run's own collision test,
    /// repaired if it collides.
    Paper(u64),
    /// The modules of one configuration up to a module, the rest from
    /// another, repaired if that collides.
    Cross(Vec<usize>, Vec<usize>, usize),
}

/// An independent part of the run.
#[derive(Debug, Clone)]
enum Job {
    /// A start, descended by single moves.
    Start(Start),
    /// A line's descent (single and pair moves), resumed where it stands.
    Descend(Line),
    /// Iterated local search from a line's incumbent with a seed: kick,
    /// descend by single moves, keep only a better result.
    Kicks(Line, u64),
}

/// The kinds of work of a round.
const DESCEND: usize = 0;
const KICKS: usize = 1;
const FRESH: usize = 2;

impl<'a, const D: usize, O: Obstacles<D> + ?Sized> Context<'a, D, O> {
    fn chain(&self, config: Vec<usize>) -> Chain<'a, D, O> {
        Chain::new(self.m, self.avoid, self.target, self.metric, config)
    }

    fn refiner(&self, chain: Chain<'a, D, O>, budget: Budget) -> Refiner<'a, D, O> {
        Refiner::new(chain, self.table, budget, self.opts.tol)
    }

    /// Runs `job` within `allowance` evaluations.
    fn run(&self, job: &Job, allowance: u64) -> Report {
        let mut budget = Budget { used: 0, limit: allowance };
        match job {
            Job::Start(start) => {
                let Some(chain) = self.start(start, &mut budget) else {
                    return Report { used: budget.used, stuck: true, ..Report::default() };
                };
                let mut refiner = self.refiner(chain, budget);
                // Running out of the allowance only ends this descent; the moves made stay.
                let mut cursor = Cursor::new(false);
                let _ = refiner.descend_singles(&mut cursor);
                Report { found: Some(found(&refiner.chain)), cursor, used: refiner.budget.used, stuck: false }
            }
            Job::Descend(line) => {
                let mut refiner = self.refiner(self.chain(line.found.config.clone()), budget);
                let mut cursor = line.cursor;
                let _ = refiner.descend_batched(&mut cursor, self.batch);
                Report { found: Some(found(&refiner.chain)), cursor, used: refiner.budget.used, stuck: false }
            }
            Job::Kicks(line, seed) => self.kicks(&line.found, *seed, budget),
        }
    }

    /// The collision-free chain `start` makes, if it finds one within the budget.
    fn start(&self, start: &Start, budget: &mut Budget) -> Option<Chain<'a, D, O>> {
        match start {
            Start::Given(config) => Some(self.chain(config.clone())),
            Start::Repair(config) => self.repaired(self.chain(config.clone()), budget),
            Start::Grow(waypoint_index) => {
                let waypoint = waypoint_index.map(|w| self.waypoint(w));
                for attempt in 0..GROW_ATTEMPTS {
                    let mut chain = self.chain(vec![0; self.m.n_modules()]);
                    let way = waypoint_index.map_or(0, |w| (w + 1).wrapping_mul(0xD1B5_4A32_D192_ED03));
                    let seed = self.opts.seed ^ way ^ attempt.wrapping_mul(0x9E37_79B9_7F4A_7C15);
                    let mut rng = SplitMix64::new(seed);
                    let noise = (attempt > 0).then_some((&mut rng, NOISE));
                    let order = start::Order::Steered(start::Steer { noise, waypoint });
                    match start::grow(&mut chain, self.table, 0, budget, order) {
                        Ok(true) => return Some(chain),
                        Ok(false) => {}
                        Err(Exhausted) => return None,
                    }
                }
                None
            }
            Start::Paper(seed) => {
                let opts = Options { seed: *seed, ..*self.opts };
                let share = budget.limit / 2;
                let (config, _) = paper_start(self.m, &self.target, &self.avoid, &opts, share, budget).ok()??;
                let chain = self.chain(config);
                if chain.collision_free() {
                    Some(chain)
                } else {
                    self.repaired(chain, budget)
                }
            }
            Start::Cross(a, b, cut) => {
                let config: Vec<usize> = a[..*cut].iter().chain(&b[*cut..]).copied().collect();
                let chain = self.chain(config);
                if chain.collision_free() {
                    Some(chain)
                } else {
                    self.repaired(chain, budget)
                }
            }
        }
    }

    /// `chain` (colliding) repaired from its first collision.
    fn repaired(&self, mut chain: Chain<'a, D, O>, budget: &mut Budget) -> Option<Chain<'a, D, O>> {
        // Ctrl-C ends the repair as a spent budget does (the caller reports it).
        let kept = self.avoid.first_contact(self.m, &chain.config).ok()?.map_or(0, |c| c.kept());
        (start::repair(&mut chain, self.table, kept, budget) == Ok(true)).then_some(chain)
    }

    /// Iterated local search from `line`: kick (a few random modules, or a
    /// regrowth from a random module), descend by single moves, keep the
    /// result only if better, until the budget is spent or the tolerance
    /// reached.
    fn kicks(&self, line: &Found, seed: u64, budget: Budget) -> Report {
        let mut rng = SplitMix64::new(seed);
        let mut best = self.chain(line.config.clone());
        let mut refiner = self.refiner(best.clone(), budget);
        let mut stuck = false;
        let mut kicks = 0u64;
        while !best.within(self.opts.tol) {
            refiner.chain = best.clone();
            kicks += 1;
            let regrow = kicks.is_multiple_of(REGROW_EVERY);
            let kicked = if regrow {
                start::regrow(&mut refiner, &mut rng, NOISE)
            } else {
                refiner.kick(&mut rng, KICK_MODULES, KICK_TRIES)
            };
            match kicked {
                Ok(true) => {}
                Ok(false) => {
                    // Nothing free that way: the other kind of kick, once.
                    let other = if regrow {
                        refiner.kick(&mut rng, KICK_MODULES, KICK_TRIES)
                    } else {
                        start::regrow(&mut refiner, &mut rng, NOISE)
                    };
                    match other {
                        Ok(true) => {}
                        Ok(false) => {
                            stuck = true;
                            break;
                        }
                        Err(Exhausted) => break,
                    }
                }
                Err(Exhausted) => break,
            }
            let done = refiner.descend_singles(&mut Cursor::new(false)).is_err();
            if refiner.chain.value < best.value - TIE {
                best = refiner.chain.clone();
            }
            if done {
                break;
            }
        }
        Report { found: Some(found(&best)), cursor: Cursor::new(true), used: refiner.budget.used, stuck }
    }

    /// Random waypoint `w`: the first half of the chain steered to a point
    /// beside the straight way from the base to the target, half way along
    /// it, in a random direction across it and a random fraction of the
    /// first half's reach away (drawn from the seed and `w`).
    fn waypoint(&self, w: u64) -> start::Waypoint<D> {
        let k = self.m.n_modules() / 2;
        let goal = self.target.b;
        let along = if goal.norm() > 0.0 { goal / goal.norm() } else { Vector::<D>::zeros() };
        let mut rng = SplitMix64::new(self.opts.seed ^ (w + 1).wrapping_mul(0xD1B5_4A32_D192_ED03));
        let mut side = Vector::<D>::zeros();
        for k in 0..D {
            side[k] = 2.0 * unit(&mut rng) - 1.0;
        }
        side -= along * along.dot(&side);
        let side = if side.norm() > 0.0 { side / side.norm() } else { side };
        let reach = self.m.l_max() * k as f64 / self.m.n_modules().max(1) as f64;
        start::Waypoint { position: goal * 0.5 + side * (unit(&mut rng) * reach), module: k }
    }

    /// D of the nearest tail after the prefix of `config`, collisions
    /// ignored (its evaluations from `budget`).
    fn nearest_tail(&self, config: &[usize], budget: &mut Budget) -> Option<f64> {
        let chain = self.chain(config.to_vec());
        let q = left_divide(&chain.bases[self.table.first], &self.target);
        let mut heap = std::collections::BinaryHeap::new();
        let budget = (&mut budget.used, budget.limit);
        self.table
            .tree
            .first_accepted(&self.table.metric, &q, f64::INFINITY, &mut heap, budget, |_, _| true)
            .ok()
            .map(|hit| hit.1)
    }
}

fn found<const D: usize, O: Obstacles<D> + ?Sized>(chain: &Chain<'_, D, O>) -> Found {
    Found { config: chain.config.clone(), value: chain.value }
}

/// A uniform draw in [0, 1).
fn unit(rng: &mut SplitMix64) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// What a kind of work has gained per evaluation, `(gain in ln D,
/// evaluations)`, counted from the prior.
fn rate(g: &(f64, u64)) -> f64 {
    (g.0 + 1.0) / (g.1 as f64 + PRIOR_EVALUATIONS)
}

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
    let limit = opts.budget.unwrap_or(DEFAULT_BUDGET);
    let cap = if opts.budget.is_none() { DEFAULT_BUDGET.saturating_mul(EXTEND_TIMES) } else { limit };
    let restarts = opts.restarts.unwrap_or(DEFAULT_RESTARTS);
    let threads = crate::pool::workers(opts.threads);
    let batch = if threads > 1 { BATCH_PER_THREAD * threads } else { 1 };
    let ctx = Context { m, avoid, target: *target, metric, table: &table, opts, batch };
    let mut used = 0u64;
    let mut best: Option<Found> = None;
    let within = |best: &Option<Found>| best.as_ref().is_some_and(|b| ctx.chain(b.config.clone()).within(opts.tol));

    // 1. The paper's own answer: the paper method exactly as
    // `method="paper"` runs it with these options and refine's own
    // collision test (the obstacles, and the chain itself unless
    // `self_collision` is off), within its allowance. With the paper's
    // default test (obstacles only) its answer could meet the chain itself,
    // and refine, which cannot keep it, would lose the start it promises
    // never to be worse than.
    let (ik, per_loop) = paper_cost(m, opts.iterations);
    let first_share = (limit / PAPER_SHARE).max(ik.saturating_add(per_loop.saturating_mul(FIRST_LOOPS - 1))).min(limit);
    let mut budget = Budget { used: 0, limit };
    let first = paper_start(m, target, &avoid, opts, first_share, &mut budget)?;
    used += budget.used;
    let (fallback, loops) = match &first {
        Some((config, loops)) => (Some(config.clone()), *loops),
        None => (None, 0),
    };
    let mut starts = Vec::new();
    if let Some((config, _)) = &first {
        if ctx.chain(config.clone()).collision_free() {
            keep(&mut best, &Some(found(&ctx.chain(config.clone()))));
            starts.push(Start::Given(config.clone()));
        } else {
            starts.push(Start::Repair(config.clone()));
        }
    }

    // Every module in configuration 0, the answer of last resort, is
    // evaluated (one evaluation) and, if free, returned when nothing else
    // does better (at once when it is exact or within tol): without this a
    // budget that pays for no search returned it exact while a larger one
    // returned a worse searched answer. Kept aside, not in `best`, so that
    // the steps for a collision-free answer (the real targets' growth) and
    // the starts run as before.
    let mut spare: Option<Found> = None;
    if !within(&best) && used < limit {
        used += 1;
        let chain = ctx.chain(vec![0; m.n_modules()]);
        if chain.collision_free() && best.as_ref().is_none_or(|b| chain.value < b.value - TIE) {
            if chain.within(opts.tol) || chain.value == 0.0 {
                crate::interrupt::check()?;
                return Ok(outcome(chain.config, Status::Ok, loops, used));
            }
            spare = Some(found(&chain));
        }
    }

    // The real targets' growth (every module in a shuffled order, no table):
    // the cheapest way to some collision-free configuration.
    let mut lines: Vec<Line> = Vec::new();
    let real_growth = |used: &mut u64, best: &mut Option<Found>, lines: &mut Vec<Line>| {
        let mut chain = ctx.chain(vec![0; m.n_modules()]);
        let mut rng = SplitMix64::new(opts.seed);
        let mut budget = Budget { used: *used, limit };
        let grown = start::grow(&mut chain, &table, 0, &mut budget, start::Order::Shuffled(&mut rng)) == Ok(true);
        *used = budget.used;
        if grown {
            let f = found(&chain);
            keep(best, &Some(f.clone()));
            lines.push(Line { found: f, cursor: Cursor::new(false) });
        }
    };
    // A budget too small for the paper's run (it stopped before a step it
    // could not afford, its answer colliding) and too small for a start of
    // its own: a collision-free answer first, whatever its error.
    let mut grown_first = false;
    if best.is_none() && limit - used < START_SHARE * MIN_JOB {
        real_growth(&mut used, &mut best, &mut lines);
        grown_first = true;
    }

    // 2. The starts: the paper's answer descended (or repaired), the steered
    // growth, the paper method with other seeds; each descended by single
    // moves, within an equal share of the starts' allowance.
    if !within(&best) && limit > used {
        let share = (limit - used) / START_SHARE;
        // Only the starts the share affords are made (restarts may be huge).
        let affordable = (share / MIN_JOB).clamp(1, MAX_STARTS) as usize;
        starts.push(Start::Grow(None));
        for r in (1..restarts).take(affordable.saturating_sub(starts.len())) {
            starts.push(Start::Paper(opts.seed.wrapping_add(RESTART_STRIDE.wrapping_mul(r as u64))));
        }
        starts.truncate(affordable);
        let allowance = share / starts.len() as u64;
        let jobs: Vec<Job> = starts.into_iter().map(Job::Start).collect();
        for r in run_jobs(&ctx, &jobs, allowance)? {
            used += r.used;
            keep(&mut best, &r.found);
            if let Some(f) = r.found {
                lines.push(Line { found: f, cursor: r.cursor });
            }
        }
    }

    // No collision-free start: the real targets' growth with the rest.
    if best.is_none() && !grown_first {
        real_growth(&mut used, &mut best, &mut lines);
    }
    if best.is_none() {
        return unrefined(&ctx, fallback, spare, loops, used, limit);
    }

    // 3. Rounds while the budget lasts. An easy problem descends its lines
    // one after the other, best first, then kicks the best; a hard one
    // shares each round between its lines' descents, kicks and new starts
    // by what each kind of work has gained per evaluation so far.
    sort_lines(&mut lines);
    let mut search = Search { lines, best, used, limit, cap, restarts, gains: [(0.0, 0); 3], fresh: 0, round: 0 };
    search.rounds(&ctx)?;
    let Search { best, used, .. } = search;
    crate::interrupt::check()?;
    let mut best = best.expect("a collision-free answer was found");
    if let Some(s) = spare {
        if s.value < best.value - TIE {
            best = s;
        }
    }
    Ok(outcome(best.config, Status::Ok, loops, used))
}

/// `found` in place of `best` if it is better.
fn keep(best: &mut Option<Found>, found: &Option<Found>) {
    if let Some(f) = found {
        if best.as_ref().is_none_or(|b| f.value < b.value - TIE) {
            *best = Some(f.clone());
        }
    }
}

/// The rounds' state (§11.4 step 4): the lines, the best answer, the
/// budget, and what each kind of work has gained.
struct Search {
    lines: Vec<Line>,
    best: Option<Found>,
    used: u64,
    limit: u64,
    /// The most the budget may be extended to (the limit when one was given).
    cap: u64,
    restarts: usize,
    /// Per kind of work, `(gain in ln D, evaluations)`.
    gains: [(f64, u64); 3],
    /// New starts made so far.
    fresh: u64,
    round: u64,
}

impl Search {
    /// Rounds until the budget is spent, the tolerance reached, nothing can
    /// move or the search has stalled for long.
    fn rounds<const D: usize, O: Obstacles<D> + ?Sized>(&mut self, ctx: &Context<'_, D, O>) -> Result<()> {
        let table = ctx.table;
        let pairs = table.first * table.first.saturating_sub(1) / 2;
        let (mut stalled, mut last_gain) = (0u32, self.used);
        let mut extended = false;
        while !self.best.as_ref().is_some_and(|b| ctx.chain(b.config.clone()).within(ctx.opts.tol))
            && !self.lines.is_empty()
        {
            let mut probe = Budget { used: self.used, limit: self.limit };
            let near = ctx.nearest_tail(&self.lines[0].found.config, &mut probe);
            self.used = probe.used;
            let value = self.lines[0].found.value;
            let hard =
                near.is_some_and(|d| value > HARD_RATIO * d) || value > FAR * table.spacing || stalled >= STALL_ROUNDS;
            if value > EXTEND_FAR * table.distinct_spacing
                && self.limit - self.used < ROUND_JOBS as u64 * MIN_JOB
                && self.limit < self.cap
            {
                self.limit += DEFAULT_BUDGET;
                extended = true;
            }
            let left = self.limit - self.used;
            // Once extended, the rounds are sized for the budget the run may
            // reach, as that budget given would size them (issue 19).
            let reach = if extended { self.cap } else { self.limit } - self.used;
            let allowance =
                (reach / (ROUND_JOBS as u64 * MIN_ROUNDS)).clamp(MIN_JOB, MAX_JOB).min(left / ROUND_JOBS as u64);
            if allowance == 0 {
                break;
            }
            let open: Vec<usize> = (0..self.lines.len()).filter(|&l| !self.lines[l].cursor.settled(pairs)).collect();
            let (jobs, owners) = self.jobs(ctx, hard, &open);
            // A round of fewer jobs gives each of them more.
            let allowance = allowance * ROUND_JOBS as u64 / jobs.len() as u64;
            let reports = run_jobs(ctx, &jobs, allowance)?;
            let best_before = self.best.as_ref().map_or(f64::INFINITY, |b| b.value);
            let (spent, stuck) = self.take(&jobs, &owners, reports, best_before);
            self.used += spent;
            // The search stalls when its kicks (every line settled) bring nothing.
            let improved = self.best.as_ref().is_some_and(|b| b.value < best_before);
            stalled = if improved {
                0
            } else if open.is_empty() {
                stalled + 1
            } else {
                stalled
            };
            if improved {
                last_gain = self.used;
            }
            self.round += 1;
            // Nothing could move, or the search has gone on without a gain for
            // three times as long as it took to reach its best (and at least a
            // default budget): it has had its chances, even with budget left.
            let quiet = self.used - last_gain;
            if spent == 0 || stuck || quiet >= DEFAULT_BUDGET.max(last_gain.saturating_mul(STALL_FACTOR - 1)) {
                break;
            }
        }
        Ok(())
    }

    /// The jobs of a round and the line each works on (none for a new
    /// start): an easy problem's one descent of the first open line (or,
    /// every line settled, kicks from the best), a hard problem's mixture
    /// of descents, kicks and new starts by what each kind has gained.
    fn jobs<const D: usize, O: Obstacles<D> + ?Sized>(
        &mut self,
        ctx: &Context<'_, D, O>,
        hard: bool,
        open: &[usize],
    ) -> (Vec<Job>, Vec<Option<usize>>) {
        let mut counts = [0usize; 3];
        if !hard {
            counts[if open.is_empty() { KICKS } else { DESCEND }] = if open.is_empty() { ROUND_JOBS } else { 1 };
        } else {
            let mut kinds = [DESCEND, KICKS, FRESH];
            kinds.sort_by(|&a, &b| rate(&self.gains[b]).total_cmp(&rate(&self.gains[a])).then(a.cmp(&b)));
            for (r, &k) in kinds.iter().enumerate() {
                counts[k] = if r == 0 { ROUND_JOBS + 1 - kinds.len() } else { 1 };
            }
            if open.len() < counts[DESCEND] {
                counts[KICKS] += counts[DESCEND] - open.len();
                counts[DESCEND] = open.len();
            }
        }
        let seed_of = |j: usize| {
            ctx.opts.seed
                ^ (self.round + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (j as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03)
        };
        let mut jobs = Vec::new();
        let mut owners = Vec::new();
        for &l in open.iter().take(counts[DESCEND]) {
            jobs.push(Job::Descend(self.lines[l].clone()));
            owners.push(Some(l));
        }
        for j in 0..counts[KICKS] {
            jobs.push(Job::Kicks(self.lines[0].clone(), seed_of(j)));
            owners.push(Some(0));
        }
        for _ in 0..counts[FRESH] {
            jobs.push(Job::Start(fresh_start(ctx, &self.lines, self.restarts, self.fresh)));
            owners.push(None);
            self.fresh += 1;
        }
        (jobs, owners)
    }

    /// Takes a round's reports in job order: the gains of each kind, the
    /// best answer, per line its descent's result (improved or not, with
    /// where it stands) or a kick's that beats it, and the new starts as
    /// lines. Returns the evaluations spent and whether no job could move.
    fn take(&mut self, jobs: &[Job], owners: &[Option<usize>], reports: Vec<Report>, best_before: f64) -> (u64, bool) {
        let (mut spent, mut stuck) = (0, true);
        let mut winners: Vec<Option<Line>> = vec![None; self.lines.len()];
        let mut fresh_lines = Vec::new();
        for ((job, owner), r) in jobs.iter().zip(owners).zip(reports) {
            let (kind, before) = match (job, owner) {
                (Job::Descend(..), Some(l)) => (DESCEND, self.lines[*l].found.value),
                (Job::Kicks(..), Some(l)) => (KICKS, self.lines[*l].found.value),
                _ => (FRESH, best_before),
            };
            let after = r.found.as_ref().map_or(f64::INFINITY, |f| f.value);
            self.gains[kind].0 += if after < before { (before / after).ln() } else { 0.0 };
            self.gains[kind].1 += r.used;
            spent += r.used;
            stuck &= r.stuck;
            keep(&mut self.best, &r.found);
            let Some(f) = r.found else { continue };
            let line = Line { found: f, cursor: r.cursor };
            let Some(l) = *owner else {
                fresh_lines.push(line);
                continue;
            };
            let beats = match &winners[l] {
                None => matches!(job, Job::Descend(..)) || line.found.value < self.lines[l].found.value - TIE,
                Some(w) => line.found.value < w.found.value - TIE,
            };
            if beats {
                winners[l] = Some(line);
            }
        }
        for (l, w) in winners.into_iter().enumerate() {
            if let Some(w) = w {
                self.lines[l] = w;
            }
        }
        self.lines.extend(fresh_lines);
        sort_lines(&mut self.lines);
        (spent, stuck)
    }
}

/// The answer when no search found a collision-free configuration: the
/// configuration 0 evaluated if it is free, else the paper's answer (every
/// module in configuration 0 when there was none), with status `collides` if
/// it collides, and always a notice that it was not refined (nothing else
/// would tell the user that the answer was never searched: modules of many
/// configurations can make one search cost the budget).
fn unrefined<const D: usize, O: Obstacles<D> + ?Sized>(
    ctx: &Context<'_, D, O>,
    fallback: Option<Vec<usize>>,
    spare: Option<Found>,
    loops: usize,
    used: u64,
    limit: u64,
) -> Result<Outcome> {
    let m = ctx.m;
    let (config, what) = match (spare, fallback) {
        (Some(s), _) => (s.config, "every module in configuration 0"),
        (None, Some(config)) => (config, "the paper method's answer"),
        (None, None) => (vec![0; m.n_modules()], "every module in configuration 0"),
    };
    // The collision test costs no evaluation.
    let free = ctx.chain(config.clone()).collision_free();
    crate::interrupt::check()?;
    let mut answer = outcome(config, if free { Status::Ok } else { Status::Collides }, loops, used);
    let most = m.modules().iter().map(|x| x.n_configs()).max().unwrap_or(1);
    let plural = if limit == 1 { "evaluation" } else { "evaluations" };
    // A search grows every module once at least: less than that left, the
    // budget ran out; more, the searches gave up (the obstacles stopped them).
    let growth: u64 = m.modules().iter().map(|x| x.n_configs() as u64).sum();
    let left = limit - used;
    let state = if free { "collision-free but" } else { "colliding and" };
    answer.warnings.push(if left < growth {
        format!(
            "refine's budget of {limit} {plural} ran out before any of its searches gave an answer (its modules \
             have up to {most} configurations each): the answer is {what}, {state} not refined; pass a larger \
             `budget`"
        )
    } else {
        format!(
            "refine's searches found no collision-free configuration, {left} of its budget of {limit} {plural} \
             left: the answer is {what}, {state} not refined"
        )
    });
    Ok(answer)
}

/// Lines from the best, each configuration once, at most [`LINES`].
fn sort_lines(lines: &mut Vec<Line>) {
    lines.sort_by(|a, b| a.found.value.total_cmp(&b.found.value));
    lines.dedup_by(|a, b| a.found.config == b.found.config);
    lines.truncate(LINES);
}

/// The `k`-th new start of a hard problem, in turn: the paper method with a
/// further seed, a growth by way of a random waypoint, and the best line's
/// modules up to a random module with the rest of another line's (a growth
/// from the base, perturbed, when there is one line).
fn fresh_start<const D: usize, O: Obstacles<D> + ?Sized>(
    ctx: &Context<'_, D, O>,
    lines: &[Line],
    restarts: usize,
    k: u64,
) -> Start {
    let seed = ctx.opts.seed;
    match k % 3 {
        0 => Start::Paper(seed.wrapping_add(RESTART_STRIDE.wrapping_mul(restarts as u64 + k / 3))),
        1 => Start::Grow(Some(k)),
        _ if lines.len() > 1 => {
            let mut rng = SplitMix64::new(seed ^ (k + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let other = 1 + rng.below(lines.len() - 1);
            let cut = 1 + rng.below(ctx.table.first.max(1));
            Start::Cross(lines[0].found.config.clone(), lines[other].found.config.clone(), cut)
        }
        _ => Start::Grow(Some(k)),
    }
}

/// Runs `jobs`, each within `allowance` evaluations, on the options'
/// threads; the reports in job order.
fn run_jobs<const D: usize, O: Obstacles<D> + ?Sized>(
    ctx: &Context<'_, D, O>,
    jobs: &[Job],
    allowance: u64,
) -> Result<Vec<Report>> {
    // The calling thread, waiting on the workers, looks for a stop: their own checks never poll.
    crate::pool::run(jobs.len(), ctx.opts.threads, |i| ctx.run(&jobs[i], allowance), &mut |_| {
        crate::interrupt::watching()
    })
}

fn outcome(config: Vec<usize>, status: Status, loops: usize, evaluations: u64) -> Outcome {
    Outcome { config, status, loops, evaluations, trace: Trace::new(false), warnings: Vec::new() }
}

/// The paper method with the caller's options and seed and the collision
/// test of `avoid`, stopped before a step that could pass `share`
/// evaluations ([`paper_run()`]; none when even its inverse kinematics could).
/// Returns its configuration and loops.
fn paper_start<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    opts: &Options,
    share: u64,
    budget: &mut Budget,
) -> Result<Option<(Vec<usize>, usize)>> {
    Ok(paper_run(m, target, avoid, opts, share, budget)?.map(|a| (a.config, a.loops)))
}

/// Upper bounds of the evaluations of the paper method's inverse kinematics
/// and of each of its loops (escaping and `iterations` pair searches).
fn paper_cost<const D: usize>(m: &Manipulator<D>, iterations: usize) -> (u64, u64) {
    let j = m.modules().iter().map(|x| x.n_configs() as u64).max().unwrap_or(1);
    let pairs = m.n_modules().div_ceil(2) as u64;
    let pair = j.saturating_mul(j);
    (pairs.saturating_mul(pair), j.saturating_add((iterations as u64).saturating_mul(pair)))
}

#[cfg(test)]
mod tests;
