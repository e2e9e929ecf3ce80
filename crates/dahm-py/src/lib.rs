//! Python bindings of dahm-core: conversion between NumPy and the core's
//! flat arrays, errors as the subclasses of `dahm.DahmError` (one per kind
//! of the core's `Error`), and the GIL released around work.
//! Argument types and shapes are checked by the Python layer (python/dahm);
//! values are checked by the core. No algorithm lives here.

use dahm_core::interrupt::Poll;
use numpy::ndarray::{Array, Dimension, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::borrow::Cow;
use std::sync::{Mutex, OnceLock};
use std::thread::ThreadId;

mod batch;
mod grid;
mod model;
mod obstacles;
mod plan;
mod scene;
mod solve;

pyo3::import_exception!(dahm.errors, InvalidInputError);
pyo3::import_exception!(dahm.errors, GeometryError);
pyo3::import_exception!(dahm.errors, InfeasibleError);

/// A core error as the `dahm.DahmError` of its kind: `Invalid` as
/// `dahm.InvalidInputError`, `Geometry` as `dahm.GeometryError`,
/// `Infeasible` as `dahm.InfeasibleError`; a stop as the exception of the
/// signal handler that asked for it ([`ctrl_c_pressed`]: Ctrl-C's
/// `KeyboardInterrupt`, or the caller's own, such as a `TimeoutError` from
/// a `SIGALRM` handler). The message is the core's, each option it marks
/// (`` `k` ``) named as the caller names it ([`Named`]).
pub(crate) fn err(e: dahm_core::Error) -> PyErr {
    use dahm_core::Error;
    match e {
        Error::Invalid(message) => InvalidInputError::new_err(Named(message)),
        Error::Geometry(message) => GeometryError::new_err(Named(message)),
        Error::Infeasible(message) => InfeasibleError::new_err(Named(message)),
        Error::Interrupted => {
            let kept = if on_main_thread() { signalled().take() } else { None };
            kept.unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted"))
        }
    }
}

/// A core message whose marked options are named by `dahm.options.named_in`
/// when the exception reaches Python: on the calling thread, so with the
/// names its caller set there (`options.named_as`: the CLI's flags), as the
/// core's warnings are named; without marks, or should that fail, as it is.
struct Named(String);

impl pyo3::PyErrArguments for Named {
    fn arguments(self, py: Python<'_>) -> Py<PyAny> {
        let named = || -> PyResult<String> {
            py.import("dahm.options")?.getattr("named_in")?.call1((self.0.as_str(),))?.extract()
        };
        let text = if self.0.contains('`') { named().unwrap_or(self.0) } else { self.0 };
        pyo3::types::PyString::new(py, &text).into_any().unbind()
    }
}

/// The thread that imported the module: Python delivers signals there.
static MAIN_THREAD: OnceLock<ThreadId> = OnceLock::new();

fn on_main_thread() -> bool {
    MAIN_THREAD.get() == Some(&std::thread::current().id())
}

/// The exception a signal handler raised during the core's poll on the main
/// thread (also a [`Watch`]'s), kept to be raised when the main thread's
/// call returns; no other thread's call sees it.
static SIGNALLED: Mutex<Option<PyErr>> = Mutex::new(None);

fn signalled() -> std::sync::MutexGuard<'static, Option<PyErr>> {
    // A panic while holding it leaves an Option, still whole.
    SIGNALLED.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The core's interrupt poll: on the main thread, take the GIL for a moment
/// and let Python run its signal handlers; an exception one raises stops the
/// work and is raised again when the call returns ([`err`]). Ctrl-C's
/// KeyboardInterrupt stops all work in flight; the caller's own (such as a
/// `TimeoutError` from a `SIGALRM` handler) is meant for the main thread's
/// call, as Python raises it there alone, and stops that call's work only.
fn ctrl_c_pressed() -> Poll {
    if !on_main_thread() {
        return Poll::Go;
    }
    Python::attach(|py| match py.check_signals() {
        Ok(()) => Poll::Go,
        Err(e) => {
            let all = e.is_instance_of::<PyKeyboardInterrupt>(py);
            *signalled() = Some(e);
            if all {
                Poll::StopAll
            } else {
                Poll::StopThread
            }
        }
    })
}

/// Runs core work with the GIL released; Ctrl-C stops it within
/// milliseconds (the core polls between units of work).
pub(crate) fn detached<T: Send>(py: Python<'_>, work: impl Send + FnOnce() -> dahm_core::Result<T>) -> PyResult<T> {
    dahm_core::interrupt::clear();
    let main = on_main_thread();
    if main {
        signalled().take();
    }
    let result = py.detach(work).map_err(err);
    // A handler's exception during the call is the call's even when its work
    // ended anyway: another thread's call, starting, withdrew the stop before
    // the workers saw it (a deadline was lost, docs/algorithm.md §15.1).
    match if main { signalled().take() } else { None } {
        Some(e) => Err(e),
        None => result,
    }
}

/// The calling thread's watch over core work on worker threads: Python's
/// signal handlers (Ctrl-C raises KeyboardInterrupt), looked for as every
/// wait on workers does ([`dahm_core::interrupt::watching`]), then the
/// caller's progress callback, about every 50 ms. A handler's exception
/// stops all work in flight and is raised again by [`err`]; one from the
/// callback stops the work not yet started (a KeyboardInterrupt the work in
/// flight too) and is raised again by [`Watch::finish`].
pub(crate) struct Watch {
    progress: Option<Py<PyAny>>,
    failure: Option<PyErr>,
}

impl Watch {
    pub(crate) fn new(progress: Option<Py<PyAny>>) -> Self {
        Watch { progress, failure: None }
    }

    /// Called with the units of work done so far; false stops the work.
    pub(crate) fn call(&mut self, done: usize) -> bool {
        if !dahm_core::interrupt::watching() {
            return false;
        }
        let Some(progress) = &self.progress else { return true };
        Python::attach(|py| match progress.call1(py, (done,)) {
            Ok(_) => true,
            Err(e) => {
                if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                    // The work in flight stops too, not only the work not yet started.
                    dahm_core::interrupt::request();
                }
                self.failure = Some(e);
                false
            }
        })
    }

    /// The work's result, or the exception that stopped it.
    pub(crate) fn finish<T>(self, result: PyResult<T>) -> PyResult<T> {
        match self.failure {
            Some(e) => Err(e),
            None => result,
        }
    }
}

/// Two arrays returned together (frames and configurations, distances and
/// penalties).
pub(crate) type ArrayPair<'py, A, B> = (Bound<'py, PyArrayDyn<A>>, Bound<'py, PyArrayDyn<B>>);

/// A flat row-major buffer as an array of `shape`.
pub(crate) fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    flat: Vec<T>,
    shape: &[usize],
) -> Bound<'py, PyArrayDyn<T>> {
    Array::from_shape_vec(IxDyn(shape), flat).expect("the core returns whole arrays").into_pyarray(py)
}

/// A NumPy array's elements in C order.
pub(crate) fn flat<T: numpy::Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> Vec<T> {
    a.as_array().iter().copied().collect()
}

/// The elements of `a` in C order: borrowed when it is C-contiguous (a
/// batch's targets, the Python layer's own copy, are read without a copy of
/// their size), else copied into memory asked of the allocator without
/// aborting: an array too large is an error naming `name`.
pub(crate) fn elements<'a, T: numpy::Element + Copy, D: Dimension>(
    a: &'a PyReadonlyArray<'_, T, D>,
    name: &str,
) -> PyResult<Cow<'a, [T]>> {
    // as_slice also borrows a Fortran-ordered array, in its memory order.
    if a.is_c_contiguous() {
        return Ok(Cow::Borrowed(a.as_slice()?));
    }
    let view = a.as_array();
    let what = || format!("{name}: a copy of {} elements", view.len());
    dahm_core::error::collected(view.iter().copied(), &what).map(Cow::Owned).map_err(err)
}

/// 0-based configuration indices as NumPy's int64.
pub(crate) fn to_i64(config: &[usize]) -> Vec<i64> {
    config.iter().map(|&j| j as i64).collect()
}

/// [`to_i64`] of an owned buffer, converted in its own allocation (std
/// collects a same-sized map in place): a batch of configurations near
/// the memory limit needs no second copy.
pub(crate) fn into_i64(configs: Vec<usize>) -> Vec<i64> {
    configs.into_iter().map(|j| j as i64).collect()
}

#[pymodule]
fn _core(m: &Bound<'_, pyo3::types::PyModule>) -> PyResult<()> {
    let _ = MAIN_THREAD.set(std::thread::current().id());
    dahm_core::interrupt::set_poll(ctrl_c_pressed);
    // rust-numpy imports NumPy's C API on the first array made; done later,
    // inside a call, a pending Ctrl-C fails that import and it panics.
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_class::<model::Module>()?;
    m.add_class::<model::Manipulator>()?;
    m.add_class::<plan::Plan>()?;
    m.add("MAX_MODULES", dahm_core::MAX_MODULES)?;
    m.add("DEFAULT_SELF_GAP", dahm_core::DEFAULT_SELF_GAP)?;
    m.add("GOAL_SLACK", dahm_core::goal::GOAL_SLACK)?;
    m.add("MIN_MARGIN", dahm_core::plan::MIN_MARGIN)?;
    m.add("PLAN_STATUSES", dahm_core::planning::PlanStatus::NAMES.to_vec())?;
    m.add("PLAN_STRATEGIES", dahm_core::Strategy::ALL.map(|x| x.name()).to_vec())?;
    m.add("GOAL_ORIGINS", dahm_core::goal::GoalOrigin::NAMES.to_vec())?;
    let search = dahm_core::planning::PlanOptions::default();
    let defaults = pyo3::types::PyDict::new(m.py());
    defaults.set_item("parallel", search.parallel)?;
    defaults.set_item("limit", search.limit)?;
    defaults.set_item("margin", search.margin)?;
    m.add("PLAN_DEFAULTS", defaults)?;
    m.add_class::<grid::Grid>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<scene::SceneIn>()?;
    m.add_function(wrap_pyfunction!(scene::load_mesh_file, m)?)?;
    m.add_function(wrap_pyfunction!(scene::check_shape, m)?)?;
    solve::register(m)?;
    batch::register(m)?;
    Ok(())
}
