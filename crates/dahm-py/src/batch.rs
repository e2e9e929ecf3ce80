//! Many problems in one call (docs/algorithm.md §14): the core's batch
//! columns as NumPy arrays, the GIL released while the worker threads solve.

use dahm_core::Columns;
use numpy::{PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::model::Manipulator;
use crate::obstacles::detached_on;
use crate::solve::{trace_columns, Options, TraceColumns};
use crate::{array, detached, elements, to_i64, Watch};

/// Checks `(K, d+1, d+1)` targets as rigid frames, naming a bad one
/// `targets[i]`, without solving anything. Returns K. A C-contiguous array
/// is read in place with the GIL released: the caller's own copy
/// (`dahm.solve_batch`'s), which nothing else writes.
#[pyfunction]
fn check_targets(py: Python<'_>, m: &Manipulator, targets: PyReadonlyArrayDyn<'_, f64>) -> PyResult<usize> {
    let targets = elements(&targets, "targets")?;
    detached(py, || m.0.check_targets(&targets))
}

/// Solves `targets[i]` with `seeds[i]` and the other `options` on `threads`
/// worker threads (0: one per core). Returns the answers as `BatchColumns`.
/// `first` is the index of `targets[0]` in the caller's batch, for error
/// messages. `progress`, if given, is called with the number of problems
/// solved so far, about every 50 ms while the workers solve; an exception
/// it raises stops the batch (no further problem starts) and is raised
/// again. Python's signal handlers run as often (on the main thread): an
/// exception from one, such as Ctrl-C's KeyboardInterrupt, stops the
/// problems in flight too and is raised again.
#[pyfunction]
#[pyo3(signature = (m, targets, obstacles, options, seeds, threads, first=0, progress=None))]
#[allow(clippy::too_many_arguments)]
fn solve_batch<'py>(
    py: Python<'py>,
    m: &Manipulator,
    targets: PyReadonlyArrayDyn<'_, f64>,
    obstacles: Option<&Bound<'py, PyAny>>,
    options: &Options,
    seeds: PyReadonlyArray1<'_, u64>,
    threads: usize,
    first: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<BatchColumns> {
    let (targets, seeds) = (elements(&targets, "targets")?, elements(&seeds, "seeds")?);
    let opts = options.0;
    let dim = m.0.dim();
    let mut watch = Watch::new(progress);
    let c = detached_on(py, obstacles, |view| {
        let c = m.0.solve_batch(&targets, &seeds, view, &opts, threads, first, &mut |done| watch.call(done))?;
        Ok((c, dahm_core::flat::steered(dim, &targets)?))
    });
    let (c, targets) = watch.finish(c)?;
    Ok(BatchColumns { c, targets, dim, keep_trace: opts.trace, has_tol: opts.tol.is_some() })
}

/// The answers of one batch call, a column per `dahm.Solution` field
/// (docs/algorithm.md §14): each getter returns a new array (or list).
/// End frames are not kept (each is the forward kinematics of its
/// configuration).
#[pyclass(name = "BatchColumns", module = "dahm._core", frozen)]
pub struct BatchColumns {
    c: Columns,
    /// The targets steered to, flat `(K, d+1, d+1)`.
    targets: Vec<f64>,
    dim: usize,
    keep_trace: bool,
    has_tol: bool,
}

#[pymethods]
impl BatchColumns {
    fn __len__(&self) -> usize {
        self.c.len()
    }
    /// The configurations, `(K, N)` int64.
    #[getter]
    fn configs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<i64>> {
        array(py, to_i64(&self.c.configs), &[self.c.len(), self.c.n_modules])
    }
    /// The targets steered to, `(K, d+1, d+1)` float64.
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let d = self.dim + 1;
        array(py, self.targets.clone(), &[self.c.len(), d, d])
    }
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.c.errors.clone(), &[self.c.len()])
    }
    #[getter]
    fn position_errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.c.position_errors.clone(), &[self.c.len()])
    }
    #[getter]
    fn angle_errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.c.angle_errors.clone(), &[self.c.len()])
    }
    #[getter]
    fn collision_free<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<bool>> {
        array(py, self.c.collision_free.clone(), &[self.c.len()])
    }
    #[getter]
    fn self_collision_free<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<bool>> {
        array(py, self.c.self_collision_free.clone(), &[self.c.len()])
    }
    /// `reached` of each answer; None without a tolerance.
    #[getter]
    fn reached<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArrayDyn<bool>>> {
        self.has_tol.then(|| array(py, self.c.reached.clone(), &[self.c.len()]))
    }
    /// Status codes: indices into `STATUSES`.
    #[getter]
    fn status_codes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<u8>> {
        array(py, self.c.statuses.iter().map(|s| s.code()).collect(), &[self.c.len()])
    }
    #[getter]
    fn loops<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<i64>> {
        array(py, self.c.loops.iter().map(|&x| x as i64).collect(), &[self.c.len()])
    }
    #[getter]
    fn evaluations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<u64>> {
        array(py, self.c.evaluations.clone(), &[self.c.len()])
    }
    #[getter]
    fn online_seconds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        array(py, self.c.online_seconds.clone(), &[self.c.len()])
    }
    /// Each problem's trace as the four columns of `Solution.trace_columns`;
    /// None unless the options keep traces.
    #[getter]
    fn traces<'py>(&self, py: Python<'py>) -> Option<Vec<TraceColumns<'py>>> {
        let n = self.c.n_modules;
        self.keep_trace.then(|| self.c.traces.iter().map(|steps| trace_columns(py, steps, n)).collect())
    }
    /// Each problem's warnings (the core's advice, docs/algorithm.md §15.3).
    #[getter]
    fn warnings(&self) -> Vec<Vec<String>> {
        self.c.warnings.clone()
    }
}

/// Adds the batch functions and `BatchColumns` to the extension module.
pub fn register(m: &Bound<'_, pyo3::types::PyModule>) -> PyResult<()> {
    m.add_class::<BatchColumns>()?;
    m.add_function(wrap_pyfunction!(check_targets, m)?)?;
    m.add_function(wrap_pyfunction!(solve_batch, m)?)?;
    Ok(())
}
