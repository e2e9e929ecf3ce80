//! Choosing a goal with the plan in mind (docs/algorithm.md §17.6): among
//! the collision-free answers of comparable error, one that fewer switches
//! reach from the configuration the manipulator is in.
//!
//! Every module that differs from the start must switch at least once, so
//! the goal keeps as many modules in their start states as it can. The
//! method answers the problem once as posed; a goal must stay comparable
//! to that answer: within the tolerance when one is given and the answer
//! meets it, otherwise within [`GOAL_SLACK`] times its distance, and
//! collision-free. The candidates: the start itself when it is comparable
//! (then it alone); the answer with modules put back in their start states
//! one at a time while it stays so; the answer again with modules 0..k
//! held in their start states (each a one-state table of its start state,
//! so the method moves only the tail), for the largest k found by bisection,
//! modules put back likewise; the start with only its last t modules moved
//! to their best tail, searched exhaustively, for each t that is
//! comparable; and the answer itself. The goal is the candidate with the
//! fewest differing modules; a plan is searched to it, and to the method's
//! own answer when none reaches it ([`plan_to_target`]).

use std::sync::Arc;

use crate::error::{invalid, Result};
use crate::frame::{rotation_angle, Frame, Metric};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{Avoid, Obstacles};
use crate::plan::Sweeper;
use crate::planner::Toward;
use crate::planning::{check_free, plan, plan_toward, Plan, PlanOptions};
use crate::problem::{Method, Options, Solution};
use crate::refine::TailTable;
use crate::solve::{answer, solve};

/// How much larger than the method's distance D a goal chosen for fewer
/// switches may be, when no tolerance decides.
pub const GOAL_SLACK: f64 = 1.5;

/// The most configurations of a tail that the goal choice searches
/// exhaustively (the last t modules of the start moved, the rest held).
const TAIL_CONFIGS: usize = 1 << 15;

/// When a goal's error is comparable to the method's answer (module doc).
struct Comparable<'a, const D: usize> {
    m: &'a Manipulator<D>,
    target: &'a Frame<D>,
    metric: Metric,
    tol: Option<(f64, f64)>,
    /// Whether the tolerance decides (the answer meets it).
    by_tolerance: bool,
    bound: f64,
}

impl<'a, const D: usize> Comparable<'a, D> {
    fn new(m: &'a Manipulator<D>, target: &'a Frame<D>, opts: &Options, answer: &[usize]) -> Self {
        let mut c = Comparable { m, target, metric: m.metric(opts.l), tol: opts.tol, by_tolerance: false, bound: 0.0 };
        c.by_tolerance = c.within(answer);
        c.bound = GOAL_SLACK * c.distance(answer);
        c
    }

    fn within(&self, config: &[usize]) -> bool {
        let end = self.m.forward(config);
        let angle = rotation_angle(&(end.r.transpose() * self.target.r));
        self.tol.is_some_and(|(p, a)| (end.b - self.target.b).norm() <= p && angle <= a)
    }

    fn distance(&self, config: &[usize]) -> f64 {
        self.metric.distance(&self.m.forward(config), self.target)
    }

    fn accepts(&self, config: &[usize]) -> bool {
        if self.by_tolerance {
            self.within(config)
        } else {
            self.distance(config) <= self.bound
        }
    }
}

/// The answer `config` moved toward `start`: modules put back in their
/// start states, the one that costs least distance first, while the
/// configuration stays free and comparable to `config` (module doc).
/// `config` itself when it collides.
pub fn toward_start<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    target: &Frame<D>,
    opts: &Options,
    config: &[usize],
    start: &[usize],
) -> Vec<usize> {
    if !avoid.is_free(m, config) {
        return config.to_vec();
    }
    revert(m, avoid, &Comparable::new(m, target, opts, config), config, start)
}

/// `config` (free and comparable) with modules put back in their `start`
/// states one at a time, the cheapest first, while it stays so.
fn revert<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    comparable: &Comparable<'_, D>,
    config: &[usize],
    start: &[usize],
) -> Vec<usize> {
    let mut goal = config.to_vec();
    loop {
        let mut best: Option<(f64, usize)> = None;
        for i in (0..goal.len()).filter(|&i| goal[i] != start[i]) {
            let mut c = goal.clone();
            c[i] = start[i];
            let d = comparable.distance(&c);
            if comparable.accepts(&c) && best.is_none_or(|(b, _)| d < b) && avoid.is_free(m, &c) {
                best = Some((d, i));
            }
        }
        let Some((_, i)) = best else { return goal };
        goal[i] = start[i];
    }
}

/// The number of modules whose states differ between `a` and `b`.
fn differing(a: &[usize], b: &[usize]) -> usize {
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

/// A goal chosen for a target and the plan to it.
#[derive(Debug, Clone)]
pub struct Leg<const D: usize> {
    /// The goal's answer to the target, measured as the method's are.
    pub solution: Solution<Frame<D>>,
    /// The plan from the start to `solution.config` (status no-plan when
    /// none was found to the chosen goal or to the method's answer).
    pub plan: Plan,
}

/// The goal for `target` chosen with the plan from `start` in mind (module
/// doc), measured as the method's answers are (its evaluations and time
/// those of the method's first answer), and that first answer's
/// configuration.
pub fn choose_goal<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    target: &Frame<D>,
    start: &[usize],
    opts: &Options,
) -> Result<(Solution<Frame<D>>, Vec<usize>)> {
    let (solved, spent) = solve_from(m, obstacles, target, start, opts)?;
    let avoid = Avoid::new(obstacles, opts.avoids_itself());
    let goals = candidates(m, &avoid, obstacles, &solved, start, opts)?;
    let chosen = answer(m, &solved.target, obstacles, opts, goals[0].clone(), spent)?;
    Ok((chosen, solved.config))
}

/// A goal for `target` chosen with the plan from `start` in mind and the
/// plan to it (`plan_opts`): first the search toward the target from the
/// start ([`plan_toward`], module doc), whose goal is reached by
/// construction; when it finds none, the goal chosen toward `start`
/// ([`choose_goal`]), and then the method's own answer, each attempt with
/// what the earlier ones left of `plan_opts.limit` (so the tests of all of
/// them stay within it). (Trying every candidate goal with short searches
/// first was measured: no more plans found, and tracks that drifted into
/// worse regions.)
pub fn plan_to_target<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    sweeper: &Sweeper<D>,
    obstacles: Option<&O>,
    target: &Frame<D>,
    start: &[usize],
    opts: &Options,
    plan_opts: &PlanOptions,
) -> Result<Leg<D>> {
    let (solved, spent) = solve_from(m, obstacles, target, start, opts)?;
    let avoid = Avoid::new(obstacles, opts.avoids_itself());
    let measured = |goal: &[usize]| answer(m, &solved.target, obstacles, opts, goal.to_vec(), spent);
    let comparable = Comparable::new(m, &solved.target, opts, &solved.config);
    let mut guide = TailGuide::new(m, &avoid, &comparable);
    let first = PlanOptions { limit: (plan_opts.limit / TOWARD_SHARE).max(1), ..*plan_opts };
    let toward = plan_toward(m, sweeper, &avoid, start, &mut guide, &first)?;
    if toward.is_ok() {
        let goal = toward.configs.last().expect("a plan ends at its goal").clone();
        return Ok(Leg { solution: measured(&goal)?, plan: toward });
    }
    // Each later attempt gets what the earlier ones left of the limit.
    let left = |spent: u64| PlanOptions { limit: plan_opts.limit.saturating_sub(spent), ..*plan_opts };
    let goals = candidates(m, &avoid, obstacles, &solved, start, opts)?;
    let mut leg = Leg { plan: Plan::none(start), solution: measured(&goals[0])? };
    // A goal that collides (the method found no free answer) ends no plan.
    if avoid.is_free(m, &goals[0]) && left(toward.checks).limit > 0 {
        leg.plan = plan(m, sweeper, &avoid, start, &goals[0], &left(toward.checks))?;
    }
    let spent = toward.checks + leg.plan.checks;
    if !leg.plan.is_ok() && solved.config != goals[0] && avoid.is_free(m, &solved.config) && left(spent).limit > 0 {
        let p = plan(m, sweeper, &avoid, start, &solved.config, &left(spent))?;
        if p.is_ok() {
            leg.solution = measured(&solved.config)?;
        }
        leg.plan = spent_too(p, &leg.plan);
    }
    leg.plan = spent_too(leg.plan, &toward);
    Ok(leg)
}

/// The search toward the target may spend 1/TOWARD_SHARE of a plan's limit
/// before the chosen goals are searched to with the rest.
const TOWARD_SHARE: u64 = 2;

/// `plan` reporting the tests and time of an earlier attempt too.
fn spent_too(mut plan: Plan, earlier: &Plan) -> Plan {
    plan.checks += earlier.checks;
    plan.online_seconds += earlier.online_seconds;
    plan
}

/// The most tail-table entries a reached configuration's goal is looked
/// for among (nearest first).
const GOAL_QUERIES: u64 = 512;

/// The guide of the search toward a target (docs/algorithm.md §17.6): the
/// search switches the modules before the tail table's (§11.2); a switch's
/// estimate is the distance the best tail leaves after it (one
/// nearest-neighbour query of the table, whatever the tail's collisions),
/// and a reached configuration ends the search with its nearest tail that
/// is free and comparable.
struct TailGuide<'a, const D: usize, O: ?Sized> {
    m: &'a Manipulator<D>,
    avoid: &'a Avoid<'a, D, O>,
    comparable: &'a Comparable<'a, D>,
    table: Arc<TailTable<D>>,
}

impl<'a, const D: usize, O: Obstacles<D> + ?Sized> TailGuide<'a, D, O> {
    fn new(m: &'a Manipulator<D>, avoid: &'a Avoid<'a, D, O>, comparable: &'a Comparable<'a, D>) -> Self {
        TailGuide { m, avoid, comparable, table: TailTable::cached(m, comparable.metric) }
    }

    /// What the tail must span after `prefix` (the end frame of modules
    /// 0..first): P⁻¹ ∘ target.
    fn query(&self, prefix: &Frame<D>) -> Frame<D> {
        let r = prefix.r.transpose();
        Frame { r, b: -(r * prefix.b) }.compose(self.comparable.target)
    }

    /// The distance the nearest tail leaves after `prefix`.
    fn nearest(&self, prefix: &Frame<D>) -> f64 {
        let (metric, q, mut used) = (&self.table.metric, self.query(prefix), 0);
        let hit = self.table.tree.first_accepted(
            metric,
            &q,
            f64::INFINITY,
            &mut Default::default(),
            (&mut used, u64::MAX),
            |_, _| true,
        );
        hit.map_or(f64::INFINITY, |(_, d)| d)
    }
}

impl<const D: usize, O: Obstacles<D> + ?Sized> Toward for TailGuide<'_, D, O> {
    fn offers(&mut self, config: &[usize]) -> Vec<(usize, usize, f64)> {
        let (modules, first) = (self.m.modules(), self.table.first);
        // after[k]: the frame of modules k..first.
        let mut after = vec![Frame::<D>::identity(); first + 1];
        for k in (0..first).rev() {
            after[k] = modules[k].frame(config[k]).compose(&after[k + 1]);
        }
        let (mut before, mut out) = (Frame::<D>::identity(), Vec::new());
        for i in 0..first {
            for j in (0..modules[i].n_configs()).filter(|&j| j != config[i]) {
                let prefix = before.compose(modules[i].frame(j)).compose(&after[i + 1]);
                out.push((i, j, self.nearest(&prefix)));
            }
            before = before.compose(modules[i].frame(config[i]));
        }
        out
    }

    fn goal(&mut self, config: &[usize]) -> Option<Vec<usize>> {
        let first = self.table.first;
        let prefix = self.m.forward(&config[..first]);
        let radius = if self.comparable.by_tolerance { f64::INFINITY } else { self.comparable.bound };
        let (q, mut used, mut goal) = (self.query(&prefix), 0, config.to_vec());
        let (table, comparable, avoid, m) = (&self.table, self.comparable, self.avoid, self.m);
        let hit = table.tree.first_accepted(
            &table.metric,
            &q,
            radius,
            &mut Default::default(),
            (&mut used, GOAL_QUERIES),
            |index, _| {
                table.decode(index, &mut goal[first..]);
                comparable.accepts(&goal) && avoid.is_free(m, &goal)
            },
        );
        hit.ok().map(|_| goal)
    }
}

/// What a goal's measures cost: the method's evaluations and the time.
type Spent = (u64, f64);

/// The method's answer to `target` from a checked, free `start`, and what
/// it cost.
fn solve_from<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    target: &Frame<D>,
    start: &[usize],
    opts: &Options,
) -> Result<(Solution<Frame<D>>, Spent)> {
    m.check_config(start).map_err(|e| invalid!("start: {e}"))?;
    let avoid = Avoid::new(obstacles, opts.avoids_itself());
    check_free(m, &avoid, "start", start)?;
    let began = std::time::Instant::now();
    let solved = solve(m, target, obstacles, opts)?;
    let spent = (solved.evaluations, began.elapsed().as_secs_f64());
    Ok((solved, spent))
}

/// The candidate goals toward `start` for the method's answer `solved`
/// (module doc), fewest differing modules first (ties in the order made):
/// the start alone when it is comparable; else the answer with modules put
/// back, the base-held answer with modules put back, every comparable short
/// tail, and the answer itself. `solved`'s configuration alone when it
/// collides.
fn candidates<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    obstacles: Option<&O>,
    solved: &Solution<Frame<D>>,
    start: &[usize],
    opts: &Options,
) -> Result<Vec<Vec<usize>>> {
    if !avoid.is_free(m, &solved.config) {
        return Ok(vec![solved.config.clone()]);
    }
    let comparable = Comparable::new(m, &solved.target, opts, &solved.config);
    if comparable.accepts(start) {
        return Ok(vec![start.to_vec()]);
    }
    let mut goals = vec![revert(m, avoid, &comparable, &solved.config, start)];
    let asked = Asked { avoid, comparable: &comparable, obstacles, start, opts };
    if let Some(kept) = keep_base(&asked)? {
        goals.push(revert(m, avoid, &comparable, &kept, start));
    }
    goals.extend(short_tails(&asked)?);
    goals.push(solved.config.clone());
    let mut unique: Vec<Vec<usize>> = Vec::new();
    for goal in goals {
        if !unique.contains(&goal) {
            unique.push(goal);
        }
    }
    unique.sort_by_key(|goal| differing(goal, start));
    Ok(unique)
}

/// What the re-solves of the goal choice ask: what to avoid, when a goal is
/// comparable (its manipulator and target), the obstacles, the start and
/// the method's options.
struct Asked<'a, const D: usize, O: ?Sized> {
    avoid: &'a Avoid<'a, D, O>,
    comparable: &'a Comparable<'a, D>,
    obstacles: Option<&'a O>,
    start: &'a [usize],
    opts: &'a Options,
}

/// The start with only its last t modules moved to their best free tail
/// (searched exhaustively, t = 1, 2, … while the tail has at most
/// [`TAIL_CONFIGS`] configurations), for every t whose tail is comparable.
fn short_tails<const D: usize, O: Obstacles<D> + ?Sized>(asked: &Asked<'_, D, O>) -> Result<Vec<Vec<usize>>> {
    let Asked { avoid, comparable, obstacles, start, opts } = *asked;
    let (m, target) = (comparable.m, comparable.target);
    let n = m.n_modules();
    let every =
        Options { method: Method::Exhaustive, trace: false, self_collision: Some(opts.avoids_itself()), ..*opts };
    let (mut configs, mut found) = (1usize, Vec::new());
    for t in 1..=n {
        configs = configs.saturating_mul(m.modules()[n - t].n_configs());
        if configs > TAIL_CONFIGS {
            break;
        }
        let config = solve_held(m, start, n - t, target, obstacles, &every)?;
        if comparable.accepts(&config) && avoid.is_free(m, &config) {
            found.push(config);
        }
    }
    Ok(found)
}

/// The answer with the most base modules held in their `start` states that
/// is free and `comparable` (module doc), by bisection on their number;
/// None when holding even one module fails.
fn keep_base<const D: usize, O: Obstacles<D> + ?Sized>(asked: &Asked<'_, D, O>) -> Result<Option<Vec<usize>>> {
    let Asked { avoid, comparable, obstacles, start, opts } = *asked;
    let (m, target) = (comparable.m, comparable.target);
    let quiet = Options { trace: false, ..*opts };
    let (mut lo, mut hi, mut best) = (0, m.n_modules() - 1, None);
    while lo < hi {
        let k = (lo + hi).div_ceil(2);
        let config = solve_held(m, start, k, target, obstacles, &quiet)?;
        if comparable.accepts(&config) && avoid.is_free(m, &config) {
            lo = k;
            best = Some(config);
        } else {
            hi = k - 1;
        }
    }
    Ok(best)
}

/// The answer of `opts`'s method to `target` with modules 0..k held in
/// their `start` states ([`held`]): the start's base and the answer's tail.
fn solve_held<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    start: &[usize],
    k: usize,
    target: &Frame<D>,
    obstacles: Option<&O>,
    opts: &Options,
) -> Result<Vec<usize>> {
    let tail = solve(&held(m, start, k)?, target, obstacles, opts)?;
    Ok((0..m.n_modules()).map(|i| if i < k { start[i] } else { tail.config[i] }).collect())
}

/// `m` with modules 0..k held in their `start` states: each a one-state
/// table of its start state (the same frame and corners, so the same area).
fn held<const D: usize>(m: &Manipulator<D>, start: &[usize], k: usize) -> Result<Manipulator<D>> {
    let modules = m
        .modules()
        .iter()
        .enumerate()
        .map(|(i, module)| {
            if i >= k {
                return Ok(Arc::clone(module));
            }
            let j = start[i];
            Ok(Arc::new(Module::from_table(vec![*module.frame(j)], vec![module.corners()[j].clone()])?))
        })
        .collect::<Result<Vec<_>>>()?;
    Manipulator::new(modules)?.with_self_gap(m.self_gap())
}
