//! Switching plans (docs/algorithm.md §17.4): from the configuration a
//! manipulator is in to a goal, a sequence of steps (one or several modules
//! switching at once) whose every configuration and every motion misses the
//! obstacles and, by default, the chain itself, for every instant of every
//! switch ([`crate::plan::Sweeper`]).
//!
//! The search (`planner.rs`: direct orders, then a bidirectional best-first
//! search over switches) finds a plan of single switches; with
//! `parallel = k`, consecutive switches of different modules are then merged
//! into steps of up to k modules wherever their common motion is free too.

use std::time::Instant;

use crate::error::{invalid, Result};
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::plan::Sweeper;
use crate::planner::{search, Found, Steps, Strategy, Toward};

/// The switch tests a plan may make unless told otherwise.
pub const DEFAULT_LIMIT: u64 = 20_000;

/// What a plan is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// The most modules that may switch in one step (at least 1).
    pub parallel: usize,
    /// The most tests (configurations and switches) the search may make.
    pub limit: u64,
    /// The margin δ of the swept tests (None: the sweeper's default).
    pub margin: Option<f64>,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions { parallel: 1, limit: DEFAULT_LIMIT, margin: None }
    }
}

/// How a plan ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanStatus {
    /// A plan was found.
    Ok,
    /// No plan: `proven` when the search reached every configuration
    /// reachable from one end at a margin at most the finest the default
    /// path tries (so none exists for single switches as the swept test at
    /// that margin decides them), else it stopped at its limit or reached
    /// them all at a larger margin given (docs/algorithm.md §17.4).
    NoPlan {
        /// Whether it is proven that none exists in the switch graph as the
        /// swept test at the plan's margin decides it.
        proven: bool,
    },
}

impl PlanStatus {
    /// The names a plan's status takes, as [`PlanStatus::name`] gives them.
    pub const NAMES: [&'static str; 2] = ["ok", "no-plan"];

    /// The name a plan reports.
    pub fn name(self) -> &'static str {
        match self {
            PlanStatus::Ok => Self::NAMES[0],
            PlanStatus::NoPlan { .. } => Self::NAMES[1],
        }
    }
}

/// One step: the modules that switch together, each `(module, from, to)`,
/// modules ascending, all moving over the same s from 0 to 1.
pub type Step = Vec<(usize, usize, usize)>;

/// A switching plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The configurations from the start to the goal (the start alone for
    /// an empty plan or when none was found).
    pub configs: Vec<Vec<usize>>,
    /// The steps between consecutive configurations.
    pub steps: Vec<Step>,
    /// The least clearance of each step's motion (docs/algorithm.md §17.3).
    pub clearances: Vec<f64>,
    /// How the search ended.
    pub status: PlanStatus,
    /// How the plan was found (None without one).
    pub strategy: Option<Strategy>,
    /// The tests made: configurations and switches (and merged steps).
    pub checks: u64,
    /// The time the planning took, in seconds.
    pub online_seconds: f64,
    /// The margin δ the swept tests used (the last one tried), 0 when none
    /// was tested.
    pub margin: f64,
}

impl Plan {
    /// No plan from `start`, none searched (its goal collides).
    pub fn none(start: &[usize]) -> Self {
        Plan {
            configs: vec![start.to_vec()],
            steps: Vec::new(),
            clearances: Vec::new(),
            status: PlanStatus::NoPlan { proven: false },
            strategy: None,
            checks: 0,
            online_seconds: 0.0,
            margin: 0.0,
        }
    }

    /// Whether a plan was found.
    pub fn is_ok(&self) -> bool {
        self.status == PlanStatus::Ok
    }

    /// The number of module switches (a step of k modules counts k).
    pub fn n_switches(&self) -> usize {
        self.steps.iter().map(Vec::len).sum()
    }
}

/// The scene as the search sees it: free configurations, free switches.
struct Scene<'a, 'o, const D: usize, O: ?Sized> {
    sweeper: &'a Sweeper<D>,
    avoid: &'a Avoid<'o, D, O>,
    margin: Option<f64>,
}

impl<const D: usize, O: Obstacles<D> + ?Sized> Steps for Scene<'_, '_, D, O> {
    fn collision(&mut self, config: &[usize]) -> Result<Option<usize>> {
        Ok(self.avoid.first_collision(self.sweeper.manipulator(), config))
    }
    fn switch_free(&mut self, config: &[usize], i: usize, j: usize) -> Result<bool> {
        Ok(self.sweeper.sweep(self.avoid, config, &[(i, j)], self.margin)?.is_free())
    }
    fn states(&self, i: usize) -> usize {
        self.sweeper.manipulator().modules()[i].n_configs()
    }
}

/// A plan from `start` to `goal` (both checked, both collision-free) that
/// avoids what `avoid` says, its switches tested by `sweeper` (built for
/// `m`). A start or goal that collides is an error.
pub fn plan<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    sweeper: &Sweeper<D>,
    avoid: &Avoid<'_, D, O>,
    start: &[usize],
    goal: &[usize],
    opts: &PlanOptions,
) -> Result<Plan> {
    let began = Instant::now();
    check_start(m, avoid, start, opts)?;
    m.check_config(goal).map_err(|e| invalid!("goal: {e}"))?;
    check_free(m, avoid, "goal", goal)?;
    // A proof of no plan holds for the swept test at its margin, which may
    // refuse a switch free by less (§17.3): with the default margin, finer
    // ones are tried before it is believed; a given margin's proof is
    // believed only at the finest of those or below (§17.4).
    let default = sweeper.default_margin(avoid);
    let finest = default / finest_margin_divisor();
    let (mut margin, mut finer, mut checks) = (opts.margin.unwrap_or(default), 0, 0);
    let found = loop {
        let mut scene = Scene { sweeper, avoid, margin: Some(margin) };
        let (found, made) = search(&mut scene, start, goal, opts.limit - checks)?;
        checks += made;
        if !matches!(found, Found::None { proven: true }) {
            break found;
        }
        if opts.margin.is_some() || finer == FINER_MARGINS {
            break Found::None { proven: margin <= finest };
        }
        if checks >= opts.limit {
            break Found::None { proven: false };
        }
        finer += 1;
        margin /= MARGIN_STEP;
    };
    finished(sweeper, avoid, start, found, (checks, margin, began), opts)
}

/// A plan from `start` toward a target frame (docs/algorithm.md §17.6):
/// the planner's search toward the target, its goal the configuration
/// `toward` offers where the search stops, every switch tested with the
/// margin of `opts` (None: the default one). A start that collides is an
/// error.
pub fn plan_toward<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    sweeper: &Sweeper<D>,
    avoid: &Avoid<'_, D, O>,
    start: &[usize],
    toward: &mut dyn Toward,
    opts: &PlanOptions,
) -> Result<Plan> {
    let began = Instant::now();
    check_start(m, avoid, start, opts)?;
    // As for a proof (§17.4): when the search has reached all it offers,
    // finer margins are tried before it gives up.
    let (mut margin, mut finer, mut checks) = (opts.margin.unwrap_or_else(|| sweeper.default_margin(avoid)), 0, 0);
    let found = loop {
        let mut scene = Scene { sweeper, avoid, margin: Some(margin) };
        let (found, made) = crate::planner::toward(&mut scene, toward, start, opts.limit - checks)?;
        checks += made;
        match found {
            Found::None { proven: true } if opts.margin.is_none() && finer < FINER_MARGINS && checks < opts.limit => {
                finer += 1;
                margin /= MARGIN_STEP;
            }
            // Exhausting the switches the search offers proves nothing about plans.
            Found::None { .. } => break Found::None { proven: false },
            plan => break plan,
        }
    };
    finished(sweeper, avoid, start, found, (checks, margin, began), opts)
}

/// An error when `start` is not a free configuration of `m` or `opts`
/// asks for no module per step.
fn check_start<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    start: &[usize],
    opts: &PlanOptions,
) -> Result<()> {
    m.check_config(start).map_err(|e| invalid!("start: {e}"))?;
    if opts.parallel < 1 {
        return Err(invalid!("parallel must be at least 1, got {}", opts.parallel));
    }
    check_free(m, avoid, "start", start)
}

/// The plan a search found from `start` (its tests made so far, the margin
/// they used, when planning began), its switches merged into steps.
fn finished<const D: usize, O: Obstacles<D> + ?Sized>(
    sweeper: &Sweeper<D>,
    avoid: &Avoid<'_, D, O>,
    start: &[usize],
    found: Found,
    (mut checks, margin, began): (u64, f64, Instant),
    opts: &PlanOptions,
) -> Result<Plan> {
    let (configs, status, strategy) = match found {
        Found::Plan(configs, strategy) => (configs, PlanStatus::Ok, Some(strategy)),
        Found::None { proven } => (vec![start.to_vec()], PlanStatus::NoPlan { proven }, None),
    };
    let at = PlanOptions { margin: Some(margin), ..*opts };
    let (configs, steps, clearances) = merge(sweeper, avoid, configs, &at, &mut checks)?;
    let online_seconds = began.elapsed().as_secs_f64();
    Ok(Plan { configs, steps, clearances, status, strategy, checks, online_seconds, margin })
}

/// How many finer margins a plan tries after the default one proves none.
const FINER_MARGINS: u32 = 2;
/// Each finer margin is the one before divided by this.
const MARGIN_STEP: f64 = 4.0;

/// The default margin over the finest a plan tries.
fn finest_margin_divisor() -> f64 {
    MARGIN_STEP.powi(FINER_MARGINS as i32)
}

/// An error naming what `config` (the `name` configuration) meets, if it collides.
pub(crate) fn check_free<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    name: &str,
    config: &[usize],
) -> Result<()> {
    match avoid.first_contact(m, config)? {
        None => Ok(()),
        Some(c) => {
            let what = match c.met {
                crate::obstacle::Met::Obstacle => "an obstacle".to_string(),
                crate::obstacle::Met::Module(k) => format!("module {k}"),
            };
            Err(invalid!("the {name} configuration collides: its module {} meets {what}", c.module))
        }
    }
}

/// The configurations, steps and clearances of a plan.
type Steps3 = (Vec<Vec<usize>>, Vec<Step>, Vec<f64>);

/// The plan's single switches as steps of up to `parallel` modules: a run
/// of consecutive switches of different modules becomes one step while its
/// common motion is free (each merge one more test).
fn merge<const D: usize, O: Obstacles<D> + ?Sized>(
    sweeper: &Sweeper<D>,
    avoid: &Avoid<'_, D, O>,
    configs: Vec<Vec<usize>>,
    opts: &PlanOptions,
    checks: &mut u64,
) -> Result<Steps3> {
    let switch_of = |a: &[usize], b: &[usize]| -> (usize, usize, usize) {
        let i = (0..a.len()).find(|&i| a[i] != b[i]).expect("consecutive configurations differ in one module");
        (i, a[i], b[i])
    };
    let singles: Vec<(usize, usize, usize)> = configs.windows(2).map(|w| switch_of(&w[0], &w[1])).collect();
    let mut out_configs = vec![configs[0].clone()];
    let (mut steps, mut clearances) = (Vec::new(), Vec::new());
    let mut k = 0;
    while k < singles.len() {
        let from = out_configs.last().expect("the start").clone();
        let mut step: Step = vec![singles[k]];
        *checks += 1;
        let mut sweep = sweeper.sweep(avoid, &from, &[(singles[k].0, singles[k].2)], opts.margin)?;
        while step.len() < opts.parallel && k + step.len() < singles.len() {
            let next = singles[k + step.len()];
            if step.iter().any(|s| s.0 == next.0) {
                break;
            }
            let mut wider = step.clone();
            wider.push(next);
            wider.sort_unstable();
            let switches: Vec<(usize, usize)> = wider.iter().map(|s| (s.0, s.2)).collect();
            *checks += 1;
            let tried = sweeper.sweep(avoid, &from, &switches, opts.margin)?;
            if !tried.is_free() {
                break;
            }
            step = wider;
            sweep = tried;
        }
        debug_assert!(sweep.is_free(), "every switch of a plan was tested free");
        let mut to = from.clone();
        for &(i, _, j) in &step {
            to[i] = j;
        }
        k += step.len();
        out_configs.push(to);
        clearances.push(sweep.clearance);
        steps.push(step);
    }
    Ok((out_configs, steps, clearances))
}

/// The most configurations [`components`] enumerates (2^20).
pub const MAX_COMPONENT_CONFIGS: u64 = 1 << 20;

/// The connected components of the switch graph (docs/algorithm.md §17.5):
/// every configuration of `m` (mixed radix, module 0 most significant), and
/// for each the smallest configuration index of its component, or None when
/// it collides. Two free configurations one switch apart are joined when the
/// swept test calls the switch free; so a plan of single switches exists
/// between two configurations exactly when they share a component. For
/// small manipulators (at most [`MAX_COMPONENT_CONFIGS`] configurations):
/// the ground truth the planner's "proven" is checked against. Without a
/// margin, the finest one a plan tries before it believes a proof.
pub fn components<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    sweeper: &Sweeper<D>,
    avoid: &Avoid<'_, D, O>,
    margin: Option<f64>,
) -> Result<Vec<Option<u64>>> {
    let counts: Vec<u64> = m.modules().iter().map(|x| x.n_configs() as u64).collect();
    let total = counts.iter().try_fold(1u64, |a, &c| a.checked_mul(c).filter(|&t| t <= MAX_COMPONENT_CONFIGS));
    let Some(total) = total else {
        return Err(invalid!("components enumerate at most {MAX_COMPONENT_CONFIGS} configurations"));
    };
    let decode = |mut k: u64| -> Vec<usize> {
        let mut c = vec![0; counts.len()];
        for (slot, &n) in c.iter_mut().zip(&counts).rev() {
            *slot = (k % n) as usize;
            k /= n;
        }
        c
    };
    let margin = margin.or_else(|| Some(sweeper.default_margin(avoid) / finest_margin_divisor()));
    let mut parent: Vec<u64> = (0..total).collect();
    let free: Vec<bool> = (0..total).map(|k| avoid.is_free(m, &decode(k))).collect();
    fn root(parent: &mut [u64], mut k: u64) -> u64 {
        while parent[k as usize] != k {
            parent[k as usize] = parent[parent[k as usize] as usize];
            k = parent[k as usize];
        }
        k
    }
    // Each edge once: from a configuration to those above it in one module.
    let mut stride = total;
    for (i, &n) in counts.iter().enumerate() {
        stride /= n;
        for k in 0..total {
            if !free[k as usize] {
                continue;
            }
            crate::interrupt::check()?;
            let config = decode(k);
            for j in config[i] + 1..n as usize {
                let other = k + (j - config[i]) as u64 * stride;
                if !free[other as usize] || root(&mut parent, k) == root(&mut parent, other) {
                    continue;
                }
                if sweeper.sweep(avoid, &config, &[(i, j)], margin)?.is_free() {
                    let (a, b) = (root(&mut parent, k), root(&mut parent, other));
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    Ok((0..total).map(|k| free[k as usize].then(|| root(&mut parent, k))).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::module::Module;
    use crate::rng::SplitMix64;
    use crate::targets::real_targets;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    /// A goal `steps` free switches away from `start`, each with a clearance
    /// of at least `clearance` (so a plan exists).
    fn walk<const D: usize, O: Obstacles<D> + ?Sized>(
        sweeper: &Sweeper<D>,
        avoid: &Avoid<'_, D, O>,
        start: &[usize],
        steps: usize,
        clearance: f64,
        rng: &mut SplitMix64,
    ) -> Vec<usize> {
        let m = sweeper.manipulator();
        let mut config = start.to_vec();
        let mut made = 0;
        for _ in 0..steps * 200 {
            let i = rng.below(m.n_modules());
            let j = rng.below(m.modules()[i].n_configs());
            if j == config[i] {
                continue;
            }
            let sweep = sweeper.sweep(avoid, &config, &[(i, j)], None).unwrap();
            if sweep.is_free() && sweep.clearance >= clearance {
                config[i] = j;
                made += 1;
                if made == steps {
                    break;
                }
            }
        }
        config
    }

    fn check<const D: usize, O: Obstacles<D> + ?Sized>(
        sweeper: &Sweeper<D>,
        avoid: &Avoid<'_, D, O>,
        p: &Plan,
        parallel: usize,
    ) {
        assert_eq!(p.configs.len(), p.steps.len() + 1);
        for (k, step) in p.steps.iter().enumerate() {
            assert!(!step.is_empty() && step.len() <= parallel);
            let (from, to) = (&p.configs[k], &p.configs[k + 1]);
            let mut expected = from.clone();
            for &(i, a, b) in step {
                assert_eq!(from[i], a);
                expected[i] = b;
            }
            assert_eq!(&expected, to);
            let switches: Vec<(usize, usize)> = step.iter().map(|&(i, _, b)| (i, b)).collect();
            assert!(sweeper.sweep(avoid, from, &switches, Some(p.margin)).unwrap().is_free(), "step {k}");
        }
    }

    /// The planner finds a plan between every two configurations of one
    /// component of the switch graph and proves there is none between any
    /// two of different components (a 3-module VGT among random cells).
    #[test]
    fn the_planner_agrees_with_the_components_of_the_switch_graph() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 3).unwrap();
        let mut rng = SplitMix64::new(21);
        let (mut connected, mut separated) = (0, 0);
        for density in [0.1, 0.2] {
            let n = 16;
            // Random cells, none within four cells of the base (where every configuration's first
            // modules stand: one cell there would leave nothing free).
            let near_base = |i: usize| (i / n).abs_diff(n / 2) <= 4 && (i % n).abs_diff(n / 2) <= 4;
            let occupancy: Vec<bool> =
                (0..n * n).map(|i| !near_base(i) && rng.below(1000) < (density * 1000.0) as usize).collect();
            let grid = ObstacleGrid::<2>::new(occupancy, n, m.reach()).unwrap();
            let sweeper = Sweeper::new(&m);
            let avoid = Avoid::new(Some(&grid), true);
            let labels = components(&m, &sweeper, &avoid, None).unwrap();
            let free: Vec<usize> = (0..labels.len()).filter(|&k| labels[k].is_some()).collect();
            assert!(free.len() > 20, "{} free configurations", free.len());
            let decode = |k: usize| vec![k / 64, k / 8 % 8, k % 8];
            for _ in 0..60 {
                let (a, b) = (free[rng.below(free.len())], free[rng.below(free.len())]);
                let p = plan(
                    &m,
                    &sweeper,
                    &avoid,
                    &decode(a),
                    &decode(b),
                    &PlanOptions { limit: 1 << 20, ..PlanOptions::default() },
                )
                .unwrap();
                if labels[a] == labels[b] {
                    assert_eq!(p.status, PlanStatus::Ok, "{a} -> {b}");
                    check(&sweeper, &avoid, &p, 1);
                    connected += 1;
                } else {
                    assert_eq!(p.status, PlanStatus::NoPlan { proven: true }, "{a} -> {b}");
                    separated += 1;
                }
            }
        }
        assert!(connected > 10 && separated > 10, "{connected} connected, {separated} separated pairs");
    }

    #[test]
    fn connected_pairs_are_planned_and_every_step_is_free() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 20).unwrap();
        let grid = ObstacleGrid::<2>::p_field(80, 1.5).unwrap();
        let sweeper = Sweeper::new(&m);
        let avoid = Avoid::new(Some(&grid), true);
        let mut rng = SplitMix64::new(2);
        let mut found = 0;
        for (k, (_, start)) in real_targets(&m, Some(&grid), 4, 9).unwrap().into_iter().enumerate() {
            let goal = walk(&sweeper, &avoid, &start, 12, grid.cell_size(), &mut rng);
            for parallel in [1, 3] {
                let opts = PlanOptions { parallel, ..PlanOptions::default() };
                let p = plan(&m, &sweeper, &avoid, &start, &goal, &opts).unwrap();
                assert_eq!(p.status, PlanStatus::Ok, "pair {k}");
                assert_eq!((p.configs.first(), p.configs.last()), (Some(&start), Some(&goal)));
                check(&sweeper, &avoid, &p, parallel);
                found += 1;
            }
        }
        assert_eq!(found, 8);
        // A start that collides is an error, start == goal an empty plan.
        let (_, free) = real_targets(&m, Some(&grid), 1, 1).unwrap().remove(0);
        let empty = plan(&m, &sweeper, &avoid, &free, &free, &PlanOptions::default()).unwrap();
        assert_eq!((empty.steps.len(), empty.strategy), (0, Some(Strategy::Empty)));
        let blocked = ObstacleGrid::<2>::new(vec![true; 80 * 80], 80, 1.5).unwrap();
        assert!(plan(&m, &sweeper, &Avoid::new(Some(&blocked), true), &free, &free, &PlanOptions::default()).is_err());
    }
}
