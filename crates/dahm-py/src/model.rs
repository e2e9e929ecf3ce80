//! Modules and manipulators: their tables, forward kinematics, collision
//! queries, real targets and batch evaluation.

use std::sync::OnceLock;

use dahm_core::flat::{AnyManipulator, AnyModule, AnyObstacles, AnySweeper};
use dahm_core::planning::PlanOptions;
use dahm_core::{Build, Met, WorkspaceOptions};
use numpy::{PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::obstacles::{detached_on, held, Held};
use crate::plan::Plan;
use crate::solve::{Options, Solution};
use crate::{array, detached, elements, err, flat, into_i64, ArrayPair, Watch};

/// One module and its offline tables (docs/algorithm.md §2, §3).
#[pyclass(name = "Module", module = "dahm._core", frozen)]
pub struct Module(pub AnyModule);

#[pymethods]
impl Module {
    #[staticmethod]
    fn vgt(link: f64, ad: Vec<f64>, ac: Vec<f64>, bc: Vec<f64>) -> PyResult<Self> {
        AnyModule::vgt(link, &ad, &ac, &bc).map(Module).map_err(err)
    }

    #[staticmethod]
    fn rps(a: f64, b: f64, legs: [Vec<f64>; 3]) -> PyResult<Self> {
        AnyModule::rps(a, b, [&legs[0], &legs[1], &legs[2]]).map(Module).map_err(err)
    }

    #[staticmethod]
    fn from_table(
        dim: usize,
        frames: PyReadonlyArrayDyn<'_, f64>,
        corners: Vec<PyReadonlyArrayDyn<'_, f64>>,
    ) -> PyResult<Self> {
        let corners: Vec<Vec<f64>> = corners.iter().map(flat).collect();
        AnyModule::from_table(dim, &flat(&frames), &corners).map(Module).map_err(err)
    }

    /// The module during the switch from `a` to `b` at `s` in [0, 1]: its end
    /// frame (d+1, d+1) and corners (K, d) in its base frame.
    fn transition<'py>(&self, py: Python<'py>, a: usize, b: usize, s: f64) -> PyResult<ArrayPair<'py, f64, f64>> {
        let (g, corners) = self.0.transition(a, b, s).map_err(err)?;
        let d = self.0.dim();
        let k = corners.len() / d;
        Ok((array(py, g, &[d + 1, d + 1]), array(py, corners, &[k, d])))
    }

    /// How the module was built: `(kind, lengths, states)`, kind "vgt"
    /// (lengths `[link]`, states of AD, AC, BC), "rps" (lengths `[a, b]`,
    /// states of legs 1–3) or "table" (both empty).
    #[getter]
    fn build(&self) -> (&'static str, Vec<f64>, Vec<Vec<f64>>) {
        match self.0.build() {
            Build::Table => ("table", Vec::new(), Vec::new()),
            Build::Vgt { link, states } => ("vgt", vec![link], states.to_vec()),
            Build::Rps { a, b, states } => ("rps", vec![a, b], states.to_vec()),
        }
    }
    #[getter]
    fn dim(&self) -> usize {
        self.0.dim()
    }
    #[getter]
    fn n_configs(&self) -> usize {
        self.0.n_configs()
    }
    #[getter]
    fn frames<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let d = self.0.dim() + 1;
        array(py, self.0.frames(), &[self.0.n_configs(), d, d])
    }
    #[getter]
    fn corners<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim();
        self.0
            .corners()
            .into_iter()
            .map(|c| {
                let k = c.len() / d;
                array(py, c, &[k, d])
            })
            .collect()
    }
    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.0.centers(), &[self.0.n_configs(), self.0.dim()])
    }
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.0.radii(), &[self.0.n_configs()])
    }
    #[getter]
    fn mean_frame<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let d = self.0.dim() + 1;
        array(py, self.0.mean_frame(), &[d, d])
    }
}

/// What `workspace` returns: counts, free counts, totals, exactness, half size.
type WorkspaceMap<'py> = (Bound<'py, PyArrayDyn<u64>>, Bound<'py, PyArrayDyn<u64>>, u64, u64, u64, bool, f64);

/// What `instant` returns: frames, corners per module, obstacle contacts, meeting pairs.
type Instant<'py> = (Bound<'py, PyArrayDyn<f64>>, Vec<Bound<'py, PyArrayDyn<f64>>>, Vec<bool>, Vec<(usize, usize)>);

/// What `evaluate` returns: distances, penalties, self-collision verdicts.
type Evaluated<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<bool>>);

/// A chain of modules on a fixed base (docs/algorithm.md §3), and the swept
/// tests of its steps, built on the first plan and kept for the others.
#[pyclass(name = "Manipulator", module = "dahm._core", frozen)]
pub struct Manipulator(pub AnyManipulator, OnceLock<AnySweeper>);

/// A core call that plans to target frames: plan_to_target or track.
type TowardCall<T> = for<'a> fn(
    &AnyManipulator,
    &AnySweeper,
    Option<AnyObstacles<'a>>,
    &[f64],
    &[i64],
    &dahm_core::Options,
    &PlanOptions,
) -> dahm_core::Result<T>;

impl Manipulator {
    /// `call` (the core's plan_to_target or track) on the target frames,
    /// start, obstacles and options as the core takes them and the
    /// manipulator's sweeper, the GIL released.
    #[allow(clippy::too_many_arguments)]
    fn toward<T: Send>(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        targets: PyReadonlyArrayDyn<'_, f64>,
        start: PyReadonlyArray1<'_, i64>,
        options: &Options,
        plan_opts: PlanOptions,
        call: TowardCall<T>,
    ) -> PyResult<T> {
        let (targets, start) = (elements(&targets, "targets")?, start.as_slice()?.to_vec());
        let opts = options.0;
        let sweeper = self.1.get_or_init(|| self.0.sweeper());
        detached_on(py, obstacles, |view| call(&self.0, sweeper, view, &targets, &start, &opts, &plan_opts))
    }
}

#[pymethods]
impl Manipulator {
    #[new]
    #[pyo3(signature = (modules, self_gap=None))]
    fn new(modules: Vec<PyRef<'_, Module>>, self_gap: Option<usize>) -> PyResult<Self> {
        let modules: Vec<AnyModule> = modules.iter().map(|m| m.0.clone()).collect();
        let m = AnyManipulator::new(&modules).map_err(err)?;
        let m = match self_gap {
            Some(gap) if gap != m.self_gap() => m.with_self_gap(gap).map_err(err)?,
            _ => m,
        };
        Ok(Manipulator(m, OnceLock::new()))
    }

    /// The first of `n` evenly spaced instants of a step at which the chain
    /// collides by the ordinary tests: `(s, module, met)` or None.
    #[pyo3(signature = (obstacles, itself, config, switches, n))]
    fn dense_collision(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        itself: bool,
        config: PyReadonlyArray1<'_, i64>,
        switches: Vec<(usize, usize)>,
        n: usize,
    ) -> PyResult<Option<(f64, usize, Option<usize>)>> {
        let config = config.as_slice()?.to_vec();
        detached_on(py, obstacles, |view| self.0.dense_collision(view, itself, &config, &switches, n))
    }

    /// The chain at instant `s` of a step: each module's base frame, then the
    /// end frame (N+1, d+1, d+1); each module's corners (K, d) in its base
    /// frame; whether each meets the obstacles; the pairs (k, i) that meet.
    #[pyo3(signature = (obstacles, itself, config, switches, s))]
    fn instant<'py>(
        &self,
        py: Python<'py>,
        obstacles: Option<&Bound<'py, PyAny>>,
        itself: bool,
        config: PyReadonlyArray1<'_, i64>,
        switches: Vec<(usize, usize)>,
        s: f64,
    ) -> PyResult<Instant<'py>> {
        let config = config.as_slice()?.to_vec();
        let at = detached_on(py, obstacles, |view| self.0.instant(view, itself, &config, &switches, s))?;
        let d = self.0.dim();
        let frames = array(py, at.frames, &[self.0.n_modules() + 1, d + 1, d + 1]);
        let corners = at.corners.into_iter().map(|c| {
            let k = c.len() / d;
            array(py, c, &[k, d])
        });
        Ok((frames, corners.collect(), at.obstacle, at.meeting))
    }

    /// The connected components of the switch graph: per configuration
    /// (mixed radix) its component's smallest index, -1 when it collides.
    #[pyo3(signature = (obstacles, itself, margin=None))]
    fn components<'py>(
        &self,
        py: Python<'py>,
        obstacles: Option<&Bound<'py, PyAny>>,
        itself: bool,
        margin: Option<f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<i64>>> {
        let sweeper = self.1.get_or_init(|| self.0.sweeper());
        let labels = detached_on(py, obstacles, |view| self.0.components(sweeper, view, itself, margin))?;
        let k = labels.len();
        Ok(array(py, labels, &[k]))
    }

    /// The goal for `target` chosen toward `start` (docs/algorithm.md
    /// §17.6) and where it came from (one of GOAL_ORIGINS), the GIL released.
    fn choose_goal(
        &self,
        py: Python<'_>,
        target: PyReadonlyArrayDyn<'_, f64>,
        obstacles: Option<&Bound<'_, PyAny>>,
        start: PyReadonlyArray1<'_, i64>,
        options: &Options,
    ) -> PyResult<(Solution, &'static str)> {
        let (target, start) = (flat(&target), start.as_slice()?.to_vec());
        let opts = options.0;
        let (s, origin) = detached_on(py, obstacles, |view| self.0.choose_goal(view, &target, &start, &opts))?;
        Ok((Solution::new(s, self.0.dim()), origin.name()))
    }

    /// A goal for `target` chosen with the plan from `start` in mind, the
    /// plan to it and where the goal came from (docs/algorithm.md §17.6),
    /// the GIL released.
    #[pyo3(signature = (obstacles, target, start, options, parallel, limit, margin=None))]
    #[allow(clippy::too_many_arguments)]
    fn plan_to_target(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        target: PyReadonlyArrayDyn<'_, f64>,
        start: PyReadonlyArray1<'_, i64>,
        options: &Options,
        parallel: usize,
        limit: u64,
        margin: Option<f64>,
    ) -> PyResult<(Solution, Plan, &'static str)> {
        let plan_opts = PlanOptions { parallel, limit, margin };
        let (s, p, o) =
            self.toward(py, obstacles, target, start, options, plan_opts, AnyManipulator::plan_to_target)?;
        Ok((Solution::new(s, self.0.dim()), Plan(p), o.name()))
    }

    /// A track of `targets` from `start` (docs/algorithm.md §17.7): per
    /// target taken, its goal's answer, the plan to it and where the goal
    /// came from; the GIL released.
    #[pyo3(signature = (obstacles, targets, start, options, parallel, limit, margin=None))]
    #[allow(clippy::too_many_arguments)]
    fn track(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        targets: PyReadonlyArrayDyn<'_, f64>,
        start: PyReadonlyArray1<'_, i64>,
        options: &Options,
        parallel: usize,
        limit: u64,
        margin: Option<f64>,
    ) -> PyResult<Vec<(Solution, Plan, &'static str)>> {
        let plan_opts = PlanOptions { parallel, limit, margin };
        let legs = self.toward(py, obstacles, targets, start, options, plan_opts, AnyManipulator::track)?;
        let dim = self.0.dim();
        Ok(legs.into_iter().map(|(s, p, o)| (Solution::new(s, dim), Plan(p), o.name())).collect())
    }

    /// A switching plan from `start` to `goal` (docs/algorithm.md §17.4),
    /// the GIL released while the core searches.
    #[pyo3(signature = (obstacles, itself, start, goal, parallel, limit, margin=None))]
    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        itself: bool,
        start: PyReadonlyArray1<'_, i64>,
        goal: PyReadonlyArray1<'_, i64>,
        parallel: usize,
        limit: u64,
        margin: Option<f64>,
    ) -> PyResult<Plan> {
        let (start, goal) = (start.as_slice()?.to_vec(), goal.as_slice()?.to_vec());
        let opts = PlanOptions { parallel, limit, margin };
        let sweeper = self.1.get_or_init(|| self.0.sweeper());
        let p = detached_on(py, obstacles, |view| self.0.plan(sweeper, view, itself, &start, &goal, &opts))?;
        Ok(Plan(p))
    }

    #[getter]
    fn dim(&self) -> usize {
        self.0.dim()
    }
    #[getter]
    fn n_modules(&self) -> usize {
        self.0.n_modules()
    }
    #[getter]
    fn module_configs(&self) -> Vec<usize> {
        self.0.module_configs()
    }
    #[getter]
    fn l_min(&self) -> f64 {
        self.0.l_min()
    }
    #[getter]
    fn l_max(&self) -> f64 {
        self.0.l_max()
    }
    #[getter]
    fn reach(&self) -> f64 {
        self.0.reach()
    }
    #[getter]
    fn extent(&self) -> f64 {
        self.0.extent()
    }
    #[getter]
    fn self_gap(&self) -> usize {
        self.0.self_gap()
    }
    #[getter]
    fn modules(&self) -> Vec<Module> {
        self.0.modules().into_iter().map(Module).collect()
    }

    fn forward<'py>(
        &self,
        py: Python<'py>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim() + 1;
        Ok(array(py, self.0.forward(config.as_slice()?).map_err(err)?, &[d, d]))
    }

    /// Checks every row of `configs` (P rows of one index per module) as a
    /// configuration of this manipulator, naming row r `{name}[{r}]`.
    fn check_configs(&self, configs: PyReadonlyArrayDyn<'_, i64>, name: &str) -> PyResult<()> {
        self.0.check_configs(&elements(&configs, name)?, name).map_err(err)
    }

    /// Checks a swept test's margin for this manipulator, as a plan does.
    fn check_margin(&self, margin: f64) -> PyResult<()> {
        self.0.check_margin(margin).map_err(err)
    }

    fn module_frames<'py>(
        &self,
        py: Python<'py>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim() + 1;
        let frames = self.0.module_frames(config.as_slice()?).map_err(err)?;
        Ok(array(py, frames, &[self.0.n_modules() + 1, d, d]))
    }

    /// The first collision of a configuration: `(module, met)`, `met` None
    /// for an obstacle or the index of the earlier module it meets (the GIL
    /// released: a long chain's self-collision test takes seconds).
    fn first_contact(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        config: PyReadonlyArray1<'_, i64>,
        itself: bool,
    ) -> PyResult<Option<(usize, Option<usize>)>> {
        let config = config.as_slice()?;
        let contact = detached_on(py, obstacles, |view| self.0.first_contact(view, config, itself))?;
        Ok(contact.map(|c| {
            let met = match c.met {
                Met::Obstacle => None,
                Met::Module(k) => Some(k),
            };
            (c.module, met)
        }))
    }

    /// Whether each module of a configuration meets the obstacles.
    fn obstacle_contacts(
        &self,
        obstacles: Option<&Bound<'_, PyAny>>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Vec<bool>> {
        let o = held(obstacles)?;
        self.0.obstacle_contacts(o.as_ref().map(Held::view), config.as_slice()?).map_err(err)
    }

    /// The pairs `(k, i)` of modules of a configuration that meet, a `(P,
    /// 2)` int64 array in ascending order of `(i, k)` (one allocation, asked
    /// of the allocator without aborting: a folded chain has millions), the
    /// GIL released.
    fn self_collisions<'py>(
        &self,
        py: Python<'py>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<i64>>> {
        let config = config.as_slice()?;
        let pairs = detached(py, || {
            let pairs = self.0.self_collisions(config)?;
            let what = || format!("the {} pairs of modules that meet", pairs.len());
            let mut flat = dahm_core::error::reserve(2 * pairs.len(), &what)?;
            flat.extend(pairs.iter().flat_map(|&(k, i)| [k as i64, i as i64]));
            Ok(flat)
        })?;
        let rows = pairs.len() / 2;
        Ok(array(py, pairs, &[rows, 2]))
    }

    /// The obstacles' penalty of a configuration (C* for a grid), plus with
    /// `itself` one per pair of modules that meet.
    fn penalty(
        &self,
        py: Python<'_>,
        obstacles: Option<&Bound<'_, PyAny>>,
        config: PyReadonlyArray1<'_, i64>,
        itself: bool,
    ) -> PyResult<f64> {
        let config = config.as_slice()?;
        detached_on(py, obstacles, |view| self.0.penalty(view, config, itself))
    }

    /// The answer `config` gives, measured as the core measures a method's
    /// (for the GA, which runs in Python).
    #[allow(clippy::too_many_arguments)]
    fn measure(
        &self,
        py: Python<'_>,
        target: PyReadonlyArrayDyn<'_, f64>,
        obstacles: Option<&Bound<'_, PyAny>>,
        config: PyReadonlyArray1<'_, i64>,
        options: &Options,
        evaluations: u64,
        seconds: f64,
    ) -> PyResult<Solution> {
        let (target, config) = (flat(&target), config.as_slice()?.to_vec());
        let opts = options.0;
        let s = detached_on(py, obstacles, |view| self.0.measure(&target, view, &config, &opts, evaluations, seconds))?;
        Ok(Solution::new(s, self.0.dim()))
    }

    /// Solves one problem; the GIL is released while the core works.
    fn solve(
        &self,
        py: Python<'_>,
        target: PyReadonlyArrayDyn<'_, f64>,
        obstacles: Option<&Bound<'_, PyAny>>,
        options: &Options,
    ) -> PyResult<Solution> {
        let target = flat(&target);
        let opts = options.0;
        let s = detached_on(py, obstacles, |view| self.0.solve(&target, view, &opts))?;
        Ok(Solution::new(s, self.0.dim()))
    }

    /// `(distances, penalties, self_collision_free)` for a `(P, N)` batch
    /// of configurations.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArrayDyn<'_, f64>,
        obstacles: Option<&Bound<'py, PyAny>>,
        configs: PyReadonlyArrayDyn<'_, i64>,
        l: f64,
        itself: bool,
    ) -> PyResult<Evaluated<'py>> {
        let (target, configs) = (flat(&target), elements(&configs, "configs")?);
        let e = detached_on(py, obstacles, |view| self.0.evaluate(&target, view, &configs, l, itself))?;
        let rows = e.distances.len();
        Ok((
            array(py, e.distances, &[rows]),
            array(py, e.penalties, &[rows]),
            array(py, e.self_collision_free, &[rows]),
        ))
    }

    /// The workspace map (docs/algorithm.md §18): `(counts, free, total,
    /// free_total, outside, exact, half_size)`, the counts as `(n,)*d`
    /// arrays; on `threads` threads (0: one per core), the GIL released,
    /// `progress` called with the units done as `solve_batch`'s is.
    #[pyo3(signature = (obstacles, itself, n, half_size, samples, seed, threads, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn workspace<'py>(
        &self,
        py: Python<'py>,
        obstacles: Option<&Bound<'py, PyAny>>,
        itself: bool,
        n: usize,
        half_size: Option<f64>,
        samples: Option<u64>,
        seed: u64,
        threads: usize,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<WorkspaceMap<'py>> {
        let opts = WorkspaceOptions { n, half_size, samples, seed };
        let mut watch = Watch::new(progress);
        let w = detached_on(py, obstacles, |view| {
            self.0.workspace(view, itself, &opts, threads, &mut |done| watch.call(done))
        });
        let w = watch.finish(w)?;
        let shape = vec![w.n; self.0.dim()];
        Ok((
            array(py, w.counts, &shape),
            array(py, w.free, &shape),
            w.total,
            w.free_total,
            w.outside,
            w.exact,
            w.half_size,
        ))
    }

    fn real_targets<'py>(
        &self,
        py: Python<'py>,
        obstacles: Option<&Bound<'py, PyAny>>,
        itself: bool,
        count: usize,
        seed: u64,
    ) -> PyResult<ArrayPair<'py, f64, i64>> {
        let (frames, configs) = detached_on(py, obstacles, |view| self.0.real_targets(view, itself, count, seed))?;
        let d = self.0.dim() + 1;
        Ok((array(py, frames, &[count, d, d]), array(py, into_i64(configs), &[count, self.0.n_modules()])))
    }
}
