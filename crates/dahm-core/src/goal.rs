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

use std::any::Any;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{invalid, Result};
use crate::frame::{rotation_angle, Frame, Metric};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{Avoid, Obstacles};
use crate::plan::Sweeper;
use crate::planner::{Estimate, Toward};
use crate::planning::{check_free, plan, plan_toward, Plan, PlanOptions};
use crate::problem::{Method, Options, Solution};
use crate::refine::{KdTree, TailTable};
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

/// Where a plan's goal came from (module doc): the method's own answer or
/// another configuration of comparable error, so that its solution is
/// labelled with what produced it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalOrigin {
    /// The method's own answer.
    Method,
    /// The last configuration of the search toward the target.
    TowardTarget,
    /// The start, comparable to the method's answer.
    Start,
    /// The method's answer with modules put back in their start states.
    PutBack,
    /// The method's answer with base modules held in their start states
    /// (then modules put back).
    HeldBase,
    /// The start with only its last modules moved to their best tail.
    ShortTail,
}

impl GoalOrigin {
    /// Every origin, in the order of [`GoalOrigin::NAMES`].
    pub const ALL: [GoalOrigin; 6] = [
        GoalOrigin::Method,
        GoalOrigin::TowardTarget,
        GoalOrigin::Start,
        GoalOrigin::PutBack,
        GoalOrigin::HeldBase,
        GoalOrigin::ShortTail,
    ];

    /// The origins' names ("method" for the method's own answer).
    pub const NAMES: [&'static str; 6] = ["method", "toward-target", "start", "put-back", "held-base", "short-tail"];

    /// The name the bindings report.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// A goal chosen for a target and the plan to it.
#[derive(Debug, Clone)]
pub struct Leg<const D: usize> {
    /// The goal's answer to the target, measured as the method's are.
    pub solution: Solution<Frame<D>>,
    /// Where the goal came from.
    pub origin: GoalOrigin,
    /// The plan from the start to `solution.config` (status no-plan when
    /// none was found to the chosen goal or to the method's answer).
    pub plan: Plan,
}

/// The goal for `target` chosen with the plan from `start` in mind (module
/// doc), measured as the method's answers are (its evaluations and time
/// those of the method's first answer), where it came from, and that first
/// answer's configuration.
pub fn choose_goal<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    target: &Frame<D>,
    start: &[usize],
    opts: &Options,
) -> Result<(Solution<Frame<D>>, GoalOrigin, Vec<usize>)> {
    let (solved, spent) = solve_from(m, obstacles, target, start, opts)?;
    let avoid = Avoid::new(obstacles, opts.avoids_itself());
    let goals = candidates(m, &avoid, obstacles, &solved, start, opts)?;
    let (goal, origin) = goals[0].clone();
    let chosen = answer(m, &solved.target, obstacles, opts, goal, spent)?;
    let own = method_notices(m, obstacles, opts, &solved, spent)?;
    Ok((noticed(chosen, origin, &own), origin, solved.config))
}

/// The notices of the method's answer `solved` that are its own (e.g. an
/// answer never searched), not the measure's (which every goal's answer
/// makes of itself).
fn method_notices<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    obstacles: Option<&O>,
    opts: &Options,
    solved: &Solution<Frame<D>>,
    spent: Spent,
) -> Result<Vec<String>> {
    let measured = answer(m, &solved.target, obstacles, opts, solved.config.clone(), spent)?.warnings;
    Ok(solved.warnings.iter().filter(|w| !measured.contains(w)).cloned().collect())
}

/// A goal's answer `chosen` (from `origin`) with the method's own notices
/// ([`method_notices`]): they hold for a goal comparable to its answer, so
/// every goal says them, as `solve` with a start does.
fn noticed<const D: usize>(mut chosen: Solution<Frame<D>>, origin: GoalOrigin, own: &[String]) -> Solution<Frame<D>> {
    for notice in own {
        chosen.warnings.push(if origin == GoalOrigin::Method {
            notice.clone()
        } else {
            format!("this answer was chosen toward `start` among answers comparable to the method's; of that: {notice}")
        });
    }
    chosen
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
    // Every goal, wherever it came from, says the method's own notices.
    let own = method_notices(m, obstacles, opts, &solved, spent)?;
    let measured = |goal: &[usize], origin| -> Result<Solution<Frame<D>>> {
        Ok(noticed(answer(m, &solved.target, obstacles, opts, goal.to_vec(), spent)?, origin, &own))
    };
    let comparable = Comparable::new(m, &solved.target, opts, &solved.config);
    let mut guide = TailGuide::new(m, &avoid, &comparable);
    let first = PlanOptions { limit: (plan_opts.limit / TOWARD_SHARE).max(1), ..*plan_opts };
    let toward = if guide.offers_per_configuration() <= MAX_TOWARD_OFFERS {
        plan_toward(m, sweeper, &avoid, start, &mut guide, &first)?
    } else {
        Plan::none(start)
    };
    if toward.is_ok() {
        let goal = toward.configs.last().expect("a plan ends at its goal").clone();
        // The search's goal may be the method's answer or the start itself (no step), named as such.
        let origin = if goal == solved.config {
            GoalOrigin::Method
        } else if goal == start {
            GoalOrigin::Start
        } else {
            GoalOrigin::TowardTarget
        };
        return Ok(Leg { solution: measured(&goal, origin)?, origin, plan: toward });
    }
    // Each later attempt gets what the earlier ones left of the limit.
    let left = |spent: u64| PlanOptions { limit: plan_opts.limit.saturating_sub(spent), ..*plan_opts };
    let goals = candidates(m, &avoid, obstacles, &solved, start, opts)?;
    let (goal, origin) = &goals[0];
    let mut leg = Leg { plan: Plan::none(start), solution: measured(goal, *origin)?, origin: *origin };
    // A goal that collides (the method found no free answer) ends no plan.
    if avoid.is_free(m, goal) && left(toward.checks).limit > 0 {
        leg.plan = plan(m, sweeper, &avoid, start, goal, &left(toward.checks))?;
    }
    let spent = toward.checks + leg.plan.checks;
    if !leg.plan.is_ok() && solved.config != *goal && avoid.is_free(m, &solved.config) && left(spent).limit > 0 {
        let p = plan(m, sweeper, &avoid, start, &solved.config, &left(spent))?;
        if p.is_ok() {
            (leg.solution, leg.origin) = (measured(&solved.config, GoalOrigin::Method)?, GoalOrigin::Method);
        }
        leg.plan = spent_too(p, &leg.plan);
    }
    leg.plan = spent_too(leg.plan, &toward);
    Ok(leg)
}

/// The search toward the target may spend 1/TOWARD_SHARE of a plan's limit
/// before the chosen goals are searched to with the rest.
const TOWARD_SHARE: u64 = 2;

/// The most switches (one tail-table query each) the search toward the
/// target ranks at a configuration it reaches; a chain with more goes
/// straight to the chosen goals. The queries are not tests, so the limit
/// does not bound them: 64 modules of 8000 states made 12-15 s a test.
const MAX_TOWARD_OFFERS: usize = 1 << 16;

/// `plan` reporting the tests and time of an earlier attempt too.
fn spent_too(mut plan: Plan, earlier: &Plan) -> Plan {
    plan.checks += earlier.checks;
    plan.online_seconds += earlier.online_seconds;
    plan
}

/// The most tail-table evaluations (bounds and distances) one query for a
/// reached configuration's goal makes (nearest entries first).
const GOAL_QUERIES: u64 = 512;

/// The most states of the modules just before the tail table's that a
/// reached configuration's goals also change: each is one more query of the
/// table, and together they offer that many times the table's tails.
const GOAL_COMBOS: usize = 64;

/// The most tail-table evaluations of all the goal queries for one reached
/// configuration (each entry within reach may cost a collision test).
const GOAL_EVALUATIONS: u64 = 4 * GOAL_QUERIES;

/// The guide of the search toward a target (docs/algorithm.md §17.6): the
/// search switches the modules before the tail table's (§11.2); a switch's
/// estimate is the distance the best tail leaves after it (one
/// nearest-neighbour query of the table, whatever the tail's collisions),
/// ranked first by the turns left to the lattice when the chain's turns
/// make one ([`Lattice`]); a reached configuration offers as goals, for
/// each state of the few modules before the table's (`deep..first`, at most
/// [`GOAL_COMBOS`] states), its nearest tail that is free and comparable,
/// those that change the fewest modules first.
struct TailGuide<'a, const D: usize, O: ?Sized> {
    m: &'a Manipulator<D>,
    avoid: &'a Avoid<'a, D, O>,
    comparable: &'a Comparable<'a, D>,
    table: Arc<TailTable<D>>,
    lattice: Option<Lattice<D>>,
    /// The first module a goal may change.
    deep: usize,
    /// No tail further than this (in D) is comparable.
    radius: f64,
}

impl<'a, const D: usize, O: Obstacles<D> + ?Sized> TailGuide<'a, D, O> {
    fn new(m: &'a Manipulator<D>, avoid: &'a Avoid<'a, D, O>, comparable: &'a Comparable<'a, D>) -> Self {
        let table = TailTable::cached(m, comparable.metric);
        let lattice = Lattice::of(m, &table, comparable);
        let (mut deep, mut combos) = (table.first, 1);
        while deep > 0 && combos * m.modules()[deep - 1].n_configs() <= GOAL_COMBOS {
            deep -= 1;
            combos *= m.modules()[deep].n_configs();
        }
        // Within the tolerance, D is at most that of its position and angle together.
        let metric = comparable.metric;
        let radius = match (comparable.by_tolerance, comparable.tol) {
            (true, Some((p, a))) => (p * metric.scale).hypot(metric.l * a) * (1.0 + 1e-9),
            _ => comparable.bound,
        };
        TailGuide { m, avoid, comparable, table, lattice, deep, radius }
    }

    /// The switches [`Toward::offers`] ranks at each configuration.
    fn offers_per_configuration(&self) -> usize {
        self.m.modules()[..self.table.first].iter().map(|x| x.n_configs() - 1).sum()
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

    /// The estimate of a prefix ending at `prefix`, its turns `class`:
    /// without a lattice, the nearest tail's distance at rank 0; with one,
    /// the class's rank (the turns it lacks), then at rank 0 the distance
    /// of the nearest tail that completes the turn, above it the nearest
    /// tail's.
    fn estimate(&self, prefix: &Frame<D>, class: &Class) -> Estimate {
        let Some(lattice) = &self.lattice else { return (0, self.nearest(prefix)) };
        match lattice.ranks.get(class) {
            Some(0) => {
                (0, lattice.nearest(&self.table.metric, &self.query(prefix)).unwrap_or_else(|| self.nearest(prefix)))
            }
            rank => (rank.copied().unwrap_or(u32::MAX), self.nearest(prefix)),
        }
    }
}

impl<const D: usize, O: Obstacles<D> + ?Sized> Toward for TailGuide<'_, D, O> {
    fn offers(&mut self, config: &[usize]) -> Result<Vec<(usize, usize, Estimate)>> {
        let (modules, first) = (self.m.modules(), self.table.first);
        // after[k]: the frame of modules k..first.
        let mut after = vec![Frame::<D>::identity(); first + 1];
        for k in (0..first).rev() {
            after[k] = modules[k].frame(config[k]).compose(&after[k + 1]);
        }
        let class = self.lattice.as_ref().map_or([0; GENERATORS], |l| l.class_of(&config[..first]));
        let (mut before, mut out) = (Frame::<D>::identity(), Vec::new());
        for i in 0..first {
            for j in (0..modules[i].n_configs()).filter(|&j| j != config[i]) {
                // One nearest-tail query each: 64 modules of 8000 states make
                // half a million a call, seconds, so Ctrl-C is looked for here.
                crate::interrupt::check()?;
                let prefix = before.compose(modules[i].frame(j)).compose(&after[i + 1]);
                let switched = self.lattice.as_ref().map_or(class, |l| l.switched(&class, i, config[i], j));
                out.push((i, j, self.estimate(&prefix, &switched)));
            }
            before = before.compose(modules[i].frame(config[i]));
        }
        Ok(out)
    }

    fn goals(&mut self, config: &[usize]) -> Result<Vec<Vec<usize>>> {
        let (modules, first, deep) = (self.m.modules(), self.table.first, self.deep);
        let base = self.m.forward(&config[..deep]);
        let (table, comparable, avoid, m) = (&self.table, self.comparable, self.avoid, self.m);
        // No switch at all (the table may hold other tails of the same end frame).
        if comparable.accepts(config) && avoid.is_free(m, config) {
            return Ok(vec![config.to_vec()]);
        }
        let counts: Vec<usize> = modules[deep..first].iter().map(|x| x.n_configs()).collect();
        let combos: usize = counts.iter().product();
        let own = config[deep..first].iter().zip(&counts).fold(0, |a, (&j, &n)| a * n + j);
        // Per state of modules deep..first, the configuration's own first:
        // the nearest free, comparable tail, with the modules it changes and
        // its D; all of them within GOAL_EVALUATIONS.
        let (mut found, mut goal, mut heap, mut used) = (Vec::new(), config.to_vec(), Default::default(), 0);
        for c in 0..combos {
            crate::interrupt::check()?;
            let mut index = (own + c) % combos;
            for (k, &n) in counts.iter().enumerate().rev() {
                goal[deep + k] = index % n;
                index /= n;
            }
            let prefix = (deep..first).fold(base, |p, k| p.compose(modules[k].frame(goal[k])));
            let limit = (used + GOAL_QUERIES).min(GOAL_EVALUATIONS);
            let hit = table.tree.first_accepted(
                &table.metric,
                &self.query(&prefix),
                self.radius,
                &mut heap,
                (&mut used, limit),
                |index, _| {
                    table.decode(index, &mut goal[first..]);
                    comparable.accepts(&goal) && avoid.is_free(m, &goal)
                },
            );
            if let Ok((_, d)) = hit {
                found.push((differing(&goal, config), d, goal.clone()));
            }
            if used >= GOAL_EVALUATIONS {
                break;
            }
        }
        // Fewest switches first, then the nearest; ties in the order made.
        found.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        Ok(found.into_iter().map(|(_, _, g)| g).collect())
    }
}

/// The most distinct turn sizes (the lattice's generators) of a chain whose
/// turns are treated as a lattice.
const GENERATORS: usize = 3;

/// The most classes of turns a part of the chain (the prefix, the tail) may
/// make for a lattice: the ranks cost their product (a longer chain is
/// searched without one).
const MAX_CLASSES: usize = 1 << 12;

/// Two turns closer than this (radians) are the same.
const SAME_TURN: f64 = 1e-9;

/// A class of turns: how many times each generator is turned (signed).
type Class = [i32; GENERATORS];

/// The turns of a planar chain whose modules turn by 0 or ± one of a few
/// sizes (the VGT's 0, ±29.12°, ±37.18°), and what they imply for the
/// search toward a target (docs/algorithm.md §17.6). A chain's turn is then
/// a point of the lattice the sizes make (a class: how often each is
/// turned), and a prefix's end can be completed to the target only by a
/// tail whose turn is within the comparable angle of the turn left to make;
/// the nearest tail's distance does not see it (it stays at the smallest
/// miss of a nearby lattice point, whatever the prefix).
struct Lattice<const D: usize> {
    /// Per module and state: its turn's class.
    steps: Vec<Vec<Class>>,
    /// Per class a prefix can make: its L1 distance, in turns, to the
    /// nearest class that some tail completes to a comparable turn.
    ranks: HashMap<Class, u32>,
    turns: Arc<Turns<D>>,
    /// The largest turn error of a comparable configuration.
    slack: f64,
}

/// Per turn of a tail table's tails: the turn and its tails' end frames, in
/// a tree for nearest queries.
type Turns<const D: usize> = Vec<(f64, KdTree<D>)>;

/// The turns of `table`, made on first use and kept for the last few
/// tables (every leg of a track asks for the same one).
fn tail_turns<const D: usize>(table: &Arc<TailTable<D>>) -> Arc<Turns<D>> {
    type Cache = Mutex<Vec<(Arc<dyn Any + Send + Sync>, Arc<dyn Any + Send + Sync>)>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    // A poisoned lock only means a panic elsewhere: the entries are complete.
    let mut cache = CACHE.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|e| e.into_inner());
    let key: Arc<dyn Any + Send + Sync> = table.clone();
    if let Some((_, turns)) = cache.iter().find(|(k, _)| Arc::ptr_eq(k, &key)) {
        if let Ok(turns) = turns.clone().downcast::<Turns<D>>() {
            return turns;
        }
    }
    let mut frames: Vec<(f64, Frame<D>)> =
        (0..table.tree.len()).map(|p| table.tree.frame(p)).map(|g| (turn(&g), g)).collect();
    frames.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut groups: Vec<(f64, Vec<Frame<D>>)> = Vec::new();
    for (t, g) in frames {
        match groups.last_mut() {
            Some((at, tails)) if t - *at <= SAME_TURN => tails.push(g),
            _ => groups.push((t, vec![g])),
        }
    }
    let turns: Arc<Turns<D>> = Arc::new(groups.into_iter().map(|(t, tails)| (t, KdTree::build(tails))).collect());
    if cache.len() == CACHED_TURNS {
        cache.remove(0);
    }
    cache.push((key, turns.clone()));
    turns
}

/// How many tail tables' turns are kept.
const CACHED_TURNS: usize = 4;

/// The signed rotation angle of a planar frame.
fn turn<const D: usize>(g: &Frame<D>) -> f64 {
    g.r[(1, 0)].atan2(g.r[(0, 0)])
}

/// `angle` wrapped to [-π, π).
fn wrapped(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (angle + PI).rem_euclid(TAU) - PI
}

fn add(a: &Class, b: &Class) -> Class {
    std::array::from_fn(|k| a[k] + b[k])
}

impl<const D: usize> Lattice<D> {
    /// The lattice of `m`'s turns for the search toward `comparable`'s
    /// target with `table`'s tail; None in 3-D, when the modules turn by
    /// more than [`GENERATORS`] sizes or make too many classes, or when no
    /// class of the chain makes a comparable turn.
    fn of(m: &Manipulator<D>, table: &Arc<TailTable<D>>, comparable: &Comparable<'_, D>) -> Option<Self> {
        if D != 2 {
            return None;
        }
        let mut sizes: Vec<f64> = Vec::new();
        for module in m.modules() {
            for j in 0..module.n_configs() {
                let t = turn(module.frame(j)).abs();
                if t > SAME_TURN && !sizes.iter().any(|s| (s - t).abs() <= SAME_TURN) {
                    // Given up at once: modules of many states may turn by as many sizes, and each
                    // new one is compared with all before it (64000 states: 10 s, Ctrl-C unheard).
                    if sizes.len() == GENERATORS {
                        return None;
                    }
                    sizes.push(t);
                }
            }
        }
        let steps: Vec<Vec<Class>> = m
            .modules()
            .iter()
            .map(|module| {
                (0..module.n_configs())
                    .map(|j| {
                        let t = turn(module.frame(j));
                        std::array::from_fn(|k| match sizes.get(k) {
                            Some(s) if (t.abs() - s).abs() <= SAME_TURN => t.signum() as i32,
                            _ => 0,
                        })
                    })
                    .collect()
            })
            .collect();
        let angle = |c: &Class| c.iter().zip(&sizes).map(|(&n, s)| f64::from(n) * s).sum::<f64>();
        let slack = match (comparable.by_tolerance, comparable.tol) {
            (true, Some((_, a))) => a,
            _ => comparable.bound / table.metric.l,
        };
        let first = table.first;
        let (prefixes, tails) = (Self::sums(&steps[..first])?, Self::sums(&steps[first..])?);
        let want = turn(comparable.target);
        let completed: Vec<Class> = prefixes
            .iter()
            .filter(|p| tails.iter().any(|t| wrapped(angle(&add(p, t)) - want).abs() <= slack))
            .copied()
            .collect();
        if completed.is_empty() {
            return None;
        }
        let ranks = prefixes
            .iter()
            .map(|p| {
                let far = completed.iter().map(|c| c.iter().zip(p).map(|(a, b)| a.abs_diff(*b)).sum::<u32>());
                (*p, far.min().expect("not empty"))
            })
            .collect();
        let turns = tail_turns(table);
        Some(Lattice { steps, ranks, turns, slack })
    }

    /// The classes the modules of `steps` make together; None when more
    /// than [`MAX_CLASSES`].
    fn sums(steps: &[Vec<Class>]) -> Option<Vec<Class>> {
        let mut classes: std::collections::BTreeSet<Class> = [[0; GENERATORS]].into();
        for states in steps {
            classes = classes.iter().flat_map(|c| states.iter().map(move |s| add(c, s))).collect();
            if classes.len() > MAX_CLASSES {
                return None;
            }
        }
        Some(classes.into_iter().collect())
    }

    /// The class of the prefix `config`.
    fn class_of(&self, config: &[usize]) -> Class {
        config.iter().zip(&self.steps).fold([0; GENERATORS], |c, (&j, states)| add(&c, &states[j]))
    }

    /// `class` with module `i` switched from state `from` to `to`.
    fn switched(&self, class: &Class, i: usize, from: usize, to: usize) -> Class {
        std::array::from_fn(|k| class[k] - self.steps[i][from][k] + self.steps[i][to][k])
    }

    /// The least distance to `q` of a tail whose turn is within the slack
    /// of `q`'s, None when no tail's is.
    fn nearest(&self, metric: &Metric, q: &Frame<D>) -> Option<f64> {
        let want = turn(q);
        let (mut best, mut heap) = (None, Default::default());
        for (_, tails) in self.turns.iter().filter(|(angle, _)| wrapped(angle - want).abs() <= self.slack) {
            // Only a tail nearer than the best of the turns before counts.
            let (radius, mut used) = (best.unwrap_or(f64::INFINITY), 0);
            let hit = tails.first_accepted(metric, q, radius, &mut heap, (&mut used, u64::MAX), |_, _| true);
            best = Some(hit.map_or(radius, |(_, d)| d));
        }
        best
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
/// (module doc) and where each came from (the method's when it is its
/// answer), fewest differing modules first (ties in the order made):
/// the start alone when it is comparable; else the answer with modules put
/// back, the base-held answer with modules put back, every comparable short
/// tail, and the answer itself. When `solved`'s configuration collides,
/// it alone, or the (free) start alone when that is nearer the target.
fn candidates<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    obstacles: Option<&O>,
    solved: &Solution<Frame<D>>,
    start: &[usize],
    opts: &Options,
) -> Result<Vec<(Vec<usize>, GoalOrigin)>> {
    let comparable = Comparable::new(m, &solved.target, opts, &solved.config);
    if !avoid.is_free(m, &solved.config) {
        // The start, free, dominates a colliding answer farther from the target.
        if comparable.distance(start) < comparable.distance(&solved.config) {
            return Ok(vec![(start.to_vec(), GoalOrigin::Start)]);
        }
        return Ok(vec![(solved.config.clone(), GoalOrigin::Method)]);
    }
    if comparable.accepts(start) {
        let origin = if *start == solved.config { GoalOrigin::Method } else { GoalOrigin::Start };
        return Ok(vec![(start.to_vec(), origin)]);
    }
    let mut goals = vec![(revert(m, avoid, &comparable, &solved.config, start), GoalOrigin::PutBack)];
    let asked = Asked { avoid, comparable: &comparable, obstacles, start, opts };
    if let Some(kept) = keep_base(&asked)? {
        goals.push((revert(m, avoid, &comparable, &kept, start), GoalOrigin::HeldBase));
    }
    goals.extend(short_tails(&asked)?.into_iter().map(|tail| (tail, GoalOrigin::ShortTail)));
    goals.push((solved.config.clone(), GoalOrigin::Method));
    let mut unique: Vec<(Vec<usize>, GoalOrigin)> = Vec::new();
    for (goal, origin) in goals {
        // A candidate that is the answer itself (nothing put back) is the method's.
        let origin = if goal == solved.config { GoalOrigin::Method } else { origin };
        if !unique.iter().any(|(g, _)| *g == goal) {
            unique.push((goal, origin));
        }
    }
    unique.sort_by_key(|(goal, _)| differing(goal, start));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::targets::real_targets;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    /// A reached configuration's goals are free and comparable and change
    /// only modules from `deep` on, the fewest first: the configuration
    /// alone when it is comparable, and with a loose bound goals that also
    /// change modules before the tail table's.
    #[test]
    fn goals_change_distal_modules_the_fewest_first() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 16).unwrap();
        let grid = ObstacleGrid::<2>::p_field(40, 0.8).unwrap();
        let avoid = Avoid::new(Some(&grid), false);
        let drawn = real_targets(&m, Some(&grid), 6, 4).unwrap();
        let (mut offered, mut deeper) = (0, 0);
        for (k, (target, own)) in drawn.iter().enumerate() {
            let config = &drawn[(k + 1) % drawn.len()].1;
            for (reached, bound) in [(own, 1e-3), (config, 1e-3), (config, 1.0)] {
                let comparable =
                    Comparable { m: &m, target, metric: m.metric(0.1), tol: None, by_tolerance: false, bound };
                let mut guide = TailGuide::new(&m, &avoid, &comparable);
                let (deep, first) = (guide.deep, guide.table.first);
                assert!(deep < first, "modules {deep}..{first} before the table's");
                let goals = guide.goals(reached).unwrap();
                if reached == own {
                    assert_eq!(goals, vec![own.clone()], "target {k}: its own configuration alone");
                }
                for w in goals.windows(2) {
                    assert!(differing(&w[0], reached) <= differing(&w[1], reached));
                }
                for goal in &goals {
                    assert!(comparable.accepts(goal) && avoid.is_free(&m, goal));
                    assert_eq!(goal[..deep], reached[..deep]);
                }
                offered += goals.len();
                deeper += goals.iter().filter(|g| g[deep..first] != reached[deep..first]).count();
            }
        }
        assert!(deeper > 0 && offered > deeper, "{offered} goals, {deeper} change the modules before the table's");
    }

    /// A chosen goal's origin is the method's exactly when it is the
    /// method's answer, the start's exactly when it is the start (and not
    /// the answer), and the goals of a P-field problem show more than
    /// one origin.
    #[test]
    fn a_goal_says_where_it_came_from() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 8).unwrap();
        let grid = ObstacleGrid::<2>::p_field(40, 0.8).unwrap();
        let opts = Options { method: Method::Paper, ..Options::default() };
        let drawn = real_targets(&m, Some(&grid), 6, 4).unwrap();
        let start = &drawn[0].1;
        let mut seen = Vec::new();
        for (target, _) in &drawn {
            let (chosen, origin, answer) = choose_goal(&m, Some(&grid), target, start, &opts).unwrap();
            assert_eq!(origin == GoalOrigin::Method, chosen.config == answer, "{origin:?}");
            assert_eq!(origin == GoalOrigin::Start, chosen.config == *start && answer != *start, "{origin:?}");
            seen.push(origin.name());
        }
        seen.dedup();
        assert!(seen.len() > 1 && seen.contains(&"start"), "{seen:?}");
        assert_eq!(GoalOrigin::ALL.map(GoalOrigin::name), GoalOrigin::NAMES);
    }

    /// The lattice of a VGT chain: a configuration's own prefix completes its
    /// own turn (rank 0); a prefix has rank 0 exactly when some tail's turn
    /// completes it, and then its estimate is the least D to a tail of such
    /// a turn (against a scan of the whole table), never below the nearest
    /// tail's.
    #[test]
    fn modules_turning_by_more_sizes_than_the_generators_make_no_lattice() {
        // 8000 states turning by thousands of sizes: given up at the fourth (adversarial run 6, F19).
        let lengths: Vec<f64> = (0..20).map(|k| 0.05 + 0.025 * k as f64 / 19.0).collect();
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &lengths, &lengths, &lengths).unwrap(), 4).unwrap();
        let avoid = Avoid::new(None::<&ObstacleGrid<2>>, true);
        let target = m.forward(&[1, 2, 3, 4]);
        let comparable =
            Comparable { m: &m, target: &target, metric: m.metric(0.1), tol: None, by_tolerance: false, bound: 1e-3 };
        assert!(TailGuide::new(&m, &avoid, &comparable).lattice.is_none());
    }

    #[test]
    fn the_lattice_ranks_prefixes_by_the_turns_they_lack() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 16).unwrap();
        let grid = ObstacleGrid::<2>::p_field(40, 0.8).unwrap();
        let avoid = Avoid::new(Some(&grid), true);
        let (mut completed, mut lacking) = (0, 0);
        for (k, (target, config)) in real_targets(&m, Some(&grid), 4, 3).unwrap().iter().enumerate() {
            let comparable =
                Comparable { m: &m, target, metric: m.metric(0.1), tol: None, by_tolerance: false, bound: 1e-3 };
            let guide = TailGuide::new(&m, &avoid, &comparable);
            let lattice = guide.lattice.as_ref().expect("a VGT chain's turns make a lattice");
            let first = guide.table.first;
            assert_eq!(lattice.ranks[&lattice.class_of(&config[..first])], 0);
            for p in 0..40 {
                // The first 8 hold every module in one state (the extreme turns).
                let prefix: Vec<usize> =
                    (0..first).map(|i| if p < 8 { p } else { (p * 5 + i * (k + 3) + p / 8) % 8 }).collect();
                let end = m.forward(&prefix);
                let q = guide.query(&end);
                let restricted = lattice.nearest(&guide.table.metric, &q);
                let rank = lattice.ranks[&lattice.class_of(&prefix)];
                assert_eq!(rank == 0, restricted.is_some(), "prefix {prefix:?}, rank {rank}");
                let Some(d) = restricted else {
                    lacking += 1;
                    continue;
                };
                completed += 1;
                let scan = (0..guide.table.tree.len())
                    .map(|e| guide.table.tree.frame(e))
                    .filter(|g| wrapped(turn(g) - turn(&q)).abs() <= lattice.slack)
                    .map(|g| guide.table.metric.distance(&g, &q))
                    .fold(f64::INFINITY, f64::min);
                assert!((d - scan).abs() <= 1e-12, "{d} against {scan}");
                assert!(d >= guide.nearest(&end) - 1e-12);
            }
        }
        assert!(completed > 0 && lacking > 0, "{completed} prefixes completed, {lacking} lacking");
    }
}
