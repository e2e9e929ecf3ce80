//! Many problems in one call (docs/algorithm.md §14): the core's batch
//! columns as NumPy arrays, the GIL released while the worker threads solve.

use dahm_core::{Columns, Status};
use numpy::{PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::model::Manipulator;
use crate::obstacles::{held, Held};
use crate::solve::Options;
use crate::{array, detached, flat, to_i64};

/// The status names in the order of their codes in a batch's `statuses`.
const STATUSES: [Status; 5] = Status::ALL;

/// Checks `(K, d+1, d+1)` targets as rigid frames, naming a bad one
/// `targets[i]`, without solving anything. Returns K.
#[pyfunction]
fn check_targets(py: Python<'_>, m: &Manipulator, targets: PyReadonlyArrayDyn<'_, f64>) -> PyResult<usize> {
    let targets = flat(&targets);
    detached(py, || m.0.check_targets(&targets))
}

/// Solves `targets[i]` with `seeds[i]` and the other `options` on `threads`
/// worker threads (0: one per core). Returns a dict of arrays: configs
/// (K, N), errors, position_errors, angle_errors, collision_free, reached
/// (None without a tolerance), statuses (codes into `STATUSES`), loops,
/// evaluations, online_seconds, and traces (a list of trace rows per
/// problem, None unless the options keep traces). `first` is the index of
/// `targets[0]` in the caller's batch, for error messages. `progress`, if
/// given, is called with the number of problems solved so far, about every
/// 50 ms while the workers solve; an exception it raises stops the batch
/// (no further problem starts) and is raised again. Python's signal
/// handlers run as often (on the main thread): an exception from one, such
/// as Ctrl-C's KeyboardInterrupt, stops the problems in flight too and is
/// raised again.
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
) -> PyResult<Bound<'py, PyDict>> {
    let (targets, seeds) = (flat(&targets), seeds.as_array().to_vec());
    let o = held(obstacles)?;
    let view = o.as_ref().map(Held::view);
    let opts = options.0;
    let mut failure = None;
    let mut watch = |done: usize| {
        Python::attach(|py| {
            // Python's signal handlers (Ctrl-C raises KeyboardInterrupt), then the callback.
            let signalled = py.check_signals();
            let stop_all = signalled.is_err();
            let outcome = signalled.and_then(|()| match &progress {
                Some(p) => p.call1(py, (done,)).map(drop),
                None => Ok(()),
            });
            match outcome {
                Ok(()) => true,
                Err(e) => {
                    if stop_all || e.is_instance_of::<PyKeyboardInterrupt>(py) {
                        // The problems in flight stop too, not only the ones not yet started.
                        dahm_core::interrupt::request();
                    }
                    failure = Some(e);
                    false
                }
            }
        })
    };
    let c = detached(py, || m.0.solve_batch(&targets, &seeds, view, &opts, threads, first, &mut watch));
    if let Some(e) = failure {
        return Err(e);
    }
    columns(py, c?, opts.trace, opts.tol.is_some())
}

fn columns<'py>(py: Python<'py>, c: Columns, keep_trace: bool, has_tol: bool) -> PyResult<Bound<'py, PyDict>> {
    let (k, n) = (c.len(), c.n_modules);
    let out = PyDict::new(py);
    out.set_item("configs", array(py, to_i64(&c.configs), &[k, n]))?;
    out.set_item("errors", array(py, c.errors, &[k]))?;
    out.set_item("position_errors", array(py, c.position_errors, &[k]))?;
    out.set_item("angle_errors", array(py, c.angle_errors, &[k]))?;
    out.set_item("collision_free", array(py, c.collision_free, &[k]))?;
    let reached = has_tol.then(|| array(py, c.reached, &[k]));
    out.set_item("reached", reached)?;
    out.set_item("statuses", array(py, c.statuses.into_iter().map(Status::code).collect(), &[k]))?;
    out.set_item("loops", array(py, c.loops.into_iter().map(|x| x as i64).collect(), &[k]))?;
    out.set_item("evaluations", array(py, c.evaluations, &[k]))?;
    out.set_item("online_seconds", array(py, c.online_seconds, &[k]))?;
    if keep_trace {
        let traces = PyList::empty(py);
        for steps in &c.traces {
            let rows = PyList::empty(py);
            for step in steps {
                let cfg = array(py, to_i64(&step.config), &[step.config.len()]);
                rows.append((step.kind.name(), step.m_col, step.m_pos, cfg))?;
            }
            traces.append(rows)?;
        }
        out.set_item("traces", traces)?;
    } else {
        out.set_item("traces", py.None())?;
    }
    Ok(out)
}

/// Adds the batch functions and `STATUSES` to the extension module.
pub fn register(m: &Bound<'_, pyo3::types::PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_targets, m)?)?;
    m.add_function(wrap_pyfunction!(solve_batch, m)?)?;
    m.add("STATUSES", STATUSES.map(|s| s.name()).to_vec())?;
    Ok(())
}
