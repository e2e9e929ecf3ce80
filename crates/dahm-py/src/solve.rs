//! Solve options in, typed solutions out.

use dahm_core::flat::AnySolution;
use dahm_core::{MeanMode, Method};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::{array, err, flat, to_i64};

/// The options of one solve (docs/algorithm.md §6, §10, §11); values are checked
/// by the core when it solves.
#[pyclass(name = "Options", module = "dahm._core", frozen)]
pub struct Options(pub dahm_core::Options);

#[pymethods]
impl Options {
    #[new]
    #[pyo3(signature = (*, method="paper", iterations=10, weight=0.5, seed=0, mean="module-means", max_loops=1000, l=0.1, k=3, trace=true, tol=None, budget=None, restarts=None))]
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
        }))
    }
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
        let steps = &self.s.trace;
        let n = self.s.config.len();
        let module = |m: Option<usize>| m.map_or(-1, |i| i as i64);
        (
            array(py, steps.iter().map(|t| t.kind.code()).collect(), &[steps.len()]),
            array(py, steps.iter().map(|t| module(t.m_col)).collect(), &[steps.len()]),
            array(py, steps.iter().map(|t| module(t.m_pos)).collect(), &[steps.len()]),
            array(py, steps.iter().flat_map(|t| to_i64(&t.config)).collect(), &[steps.len(), n]),
        )
    }
}

/// A trace's columns: kind codes, m_col, m_pos, configurations.
type TraceColumns<'py> =
    (Bound<'py, PyArrayDyn<u8>>, Bound<'py, PyArrayDyn<i64>>, Bound<'py, PyArrayDyn<i64>>, Bound<'py, PyArrayDyn<i64>>);

/// The plain distance D of two rigid frames of dimension `dim`.
#[pyfunction]
pub fn distance(dim: usize, g1: PyReadonlyArrayDyn<'_, f64>, g2: PyReadonlyArrayDyn<'_, f64>, l: f64) -> PyResult<f64> {
    dahm_core::flat::distance(dim, &flat(&g1), &flat(&g2), l).map_err(err)
}
