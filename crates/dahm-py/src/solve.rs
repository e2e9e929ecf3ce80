//! Solve options in, typed solutions out.

use dahm_core::flat::AnySolution;
use dahm_core::{MeanMode, Method};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{array, err, flat, to_i64};

/// The options of one solve (docs/algorithm.md §6, §10, §11); values are
/// checked by the core when it solves. Every argument is required: the
/// defaults are the core's `Options::default()`, read with `defaults()`.
#[pyclass(name = "Options", module = "dahm._core", frozen)]
pub struct Options(pub dahm_core::Options);

#[pymethods]
impl Options {
    #[new]
    #[pyo3(signature = (*, method, iterations, weight, seed, mean, max_loops, l, k, trace, tol, budget, restarts, self_collision))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        method: &str,
        iterations: usize,
        weight: f64,
        seed: u64,
        mean: &str,
        max_loops: usize,
        l: f64,
        k: usize,
        trace: bool,
        tol: Option<(f64, f64)>,
        budget: Option<u64>,
        restarts: Option<usize>,
        self_collision: Option<bool>,
    ) -> PyResult<Self> {
        Ok(Options(dahm_core::Options {
            method: Method::parse(method).map_err(err)?,
            iterations,
            weight,
            seed,
            mean: MeanMode::parse(mean).map_err(err)?,
            max_loops,
            l,
            k,
            trace,
            tol,
            budget,
            restarts,
            self_collision,
            threads: 1,
        }))
    }

    /// These options with `threads` worker threads for one solve (0: one per
    /// core; refine runs its independent parts on them).
    fn with_threads(&self, threads: usize) -> Self {
        Options(dahm_core::Options { threads, ..self.0 })
    }

    /// Checks the values against manipulator `m`, as a solve does before
    /// any work (a scene file checks its options at load).
    fn check(&self, m: &crate::model::Manipulator) -> PyResult<()> {
        m.0.check_options(&self.0).map_err(err)
    }

    /// Checks the values that need no manipulator (all but `k`'s range and
    /// the exhaustive method's size limit).
    fn check_values(&self) -> PyResult<()> {
        self.0.check_values().map_err(err)
    }

    /// The core's `Options::default()` as a dict keyed by the arguments of
    /// `Options(...)` (the method and mean by name).
    #[staticmethod]
    fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let o = dahm_core::Options::default();
        let d = PyDict::new(py);
        d.set_item("method", o.method.name())?;
        d.set_item("iterations", o.iterations)?;
        d.set_item("weight", o.weight)?;
        d.set_item("seed", o.seed)?;
        d.set_item("mean", o.mean.name())?;
        d.set_item("max_loops", o.max_loops)?;
        d.set_item("l", o.l)?;
        d.set_item("k", o.k)?;
        d.set_item("trace", o.trace)?;
        d.set_item("tol", o.tol)?;
        d.set_item("budget", o.budget)?;
        d.set_item("restarts", o.restarts)?;
        d.set_item("self_collision", o.self_collision)?;
        Ok(d)
    }
}

/// Adds the option names and constants to the extension module.
pub fn register(m: &Bound<'_, pyo3::types::PyModule>) -> PyResult<()> {
    m.add_class::<Options>()?;
    m.add_class::<Solution>()?;
    m.add_function(wrap_pyfunction!(distance, m)?)?;
    m.add_function(wrap_pyfunction!(rigid_frame, m)?)?;
    m.add("MAX_CELLS", dahm_core::MAX_CELLS)?;
    m.add("MAX_CONFIGURATIONS", dahm_core::MAX_CONFIGURATIONS)?;
    m.add("METHODS", Method::ALL.map(|x| x.name()).to_vec())?;
    m.add("MEANS", MeanMode::ALL.map(|x| x.name()).to_vec())?;
    m.add("COLLISIONS", dahm_core::scene::Collision::ALL.map(|x| x.name()).to_vec())?;
    m.add(
        "SELF_COLLISION_METHODS",
        Method::ALL.into_iter().filter(|x| x.avoids_itself_by_default()).map(|x| x.name()).collect::<Vec<_>>(),
    )?;
    let reads = PyDict::new(m.py());
    for x in Method::ALL {
        reads.set_item(x.name(), x.options().to_vec())?;
    }
    m.add("METHOD_OPTIONS", reads)?;
    m.add("OPTIONS_READ_BY_ALL", dahm_core::Options::READ_BY_ALL.to_vec())?;
    m.add("STEP_KINDS", dahm_core::StepKind::ALL.map(|x| x.name()).to_vec())?;
    m.add("STATUSES", dahm_core::Status::ALL.map(|s| s.name()).to_vec())?;
    m.add("DEFAULT_BUDGET", dahm_core::DEFAULT_BUDGET)?;
    m.add("DEFAULT_RESTARTS", dahm_core::DEFAULT_RESTARTS)?;
    Ok(())
}

/// What the core found for one problem.
#[pyclass(name = "Solution", module = "dahm._core", frozen)]
pub struct Solution {
    s: AnySolution,
    dim: usize,
}

impl Solution {
    pub fn new(s: AnySolution, dim: usize) -> Self {
        Solution { s, dim }
    }
}

#[pymethods]
impl Solution {
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<i64>> {
        array(py, to_i64(&self.s.config), &[self.s.config.len()])
    }
    #[getter]
    fn end_frame<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.s.end_frame.clone(), &[self.dim + 1, self.dim + 1])
    }
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.s.target.clone(), &[self.dim + 1, self.dim + 1])
    }
    #[getter]
    fn error(&self) -> f64 {
        self.s.error
    }
    #[getter]
    fn position_error(&self) -> f64 {
        self.s.position_error
    }
    #[getter]
    fn angle_error(&self) -> f64 {
        self.s.angle_error
    }
    #[getter]
    fn collision_free(&self) -> bool {
        self.s.collision_free
    }
    #[getter]
    fn self_collision_free(&self) -> bool {
        self.s.self_collision_free
    }
    #[getter]
    fn reached(&self) -> Option<bool> {
        self.s.reached
    }
    #[getter]
    fn status(&self) -> &'static str {
        self.s.status.name()
    }
    #[getter]
    fn loops(&self) -> usize {
        self.s.loops
    }
    #[getter]
    fn evaluations(&self) -> u64 {
        self.s.evaluations
    }
    #[getter]
    fn online_seconds(&self) -> f64 {
        self.s.online_seconds
    }
    /// What is suspicious about the problem, one sentence each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.s.warnings.clone()
    }
    /// The steps as columns: kind codes (indices into `STEP_KINDS`), m_col
    /// and m_pos (-1 where they do not apply) and the configuration after
    /// each step, `(steps, N)`. Four arrays, however long the trace, so a
    /// kept trace costs little until its steps are read.
    #[getter]
    fn trace_columns<'py>(&self, py: Python<'py>) -> TraceColumns<'py> {
        trace_columns(py, &self.s.trace, self.s.config.len())
    }
}

/// A trace's columns: kind codes, m_col, m_pos, configurations.
pub(crate) type TraceColumns<'py> =
    (Bound<'py, PyArrayDyn<u8>>, Bound<'py, PyArrayDyn<i64>>, Bound<'py, PyArrayDyn<i64>>, Bound<'py, PyArrayDyn<i64>>);

/// The plain distance D of two rigid frames of dimension `dim`.
#[pyfunction]
pub fn distance(dim: usize, g1: PyReadonlyArrayDyn<'_, f64>, g2: PyReadonlyArrayDyn<'_, f64>, l: f64) -> PyResult<f64> {
    dahm_core::flat::distance(dim, &flat(&g1), &flat(&g2), l).map_err(err)
}

/// A `(d+1, d+1)` matrix read as a rigid frame the way the core reads a
/// target (a near-rigid one projected onto the nearest rigid transform,
/// docs/algorithm.md §1.1); `what` names it in the error.
#[pyfunction]
pub fn rigid_frame<'py>(
    py: Python<'py>,
    dim: usize,
    g: PyReadonlyArrayDyn<'_, f64>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let frame = dahm_core::flat::rigid_frame(dim, &flat(&g), what).map_err(err)?;
    Ok(array(py, frame, &[dim + 1, dim + 1]))
}

/// A trace's steps as its four columns (see `Solution.trace_columns`).
pub(crate) fn trace_columns<'py>(py: Python<'py>, steps: &[dahm_core::Step], n: usize) -> TraceColumns<'py> {
    let module = |m: Option<usize>| m.map_or(-1, |i| i as i64);
    (
        array(py, steps.iter().map(|t| t.kind.code()).collect(), &[steps.len()]),
        array(py, steps.iter().map(|t| module(t.m_col)).collect(), &[steps.len()]),
        array(py, steps.iter().map(|t| module(t.m_pos)).collect(), &[steps.len()]),
        array(py, steps.iter().flat_map(|t| to_i64(&t.config)).collect(), &[steps.len(), n]),
    )
}
