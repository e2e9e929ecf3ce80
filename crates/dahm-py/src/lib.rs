//! Python bindings of dahm-core: conversion between NumPy and the core's
//! flat arrays, errors as `dahm.DahmError`, and the GIL released around work.
//! Argument types and shapes are checked by the Python layer (python/dahm);
//! values are checked by the core. No algorithm lives here.

use numpy::ndarray::{Array, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

mod grid;
mod model;
mod obstacles;
mod scene;
mod solve;

pyo3::import_exception!(dahm.errors, DahmError);

/// A core error as a `dahm.DahmError`.
pub(crate) fn err(e: dahm_core::Error) -> PyErr {
    DahmError::new_err(e.to_string())
}

/// A flat row-major buffer as an array of `shape`.
pub(crate) fn array<'py, T: numpy::Element>(py: Python<'py>, flat: Vec<T>, shape: &[usize]) -> Bound<'py, PyArrayDyn<T>> {
    Array::from_shape_vec(IxDyn(shape), flat).expect("the core returns whole arrays").into_pyarray(py)
}

/// A NumPy array's elements in C order.
pub(crate) fn flat<T: numpy::Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> Vec<T> {
    a.as_array().iter().copied().collect()
}

/// 0-based configuration indices as NumPy's int64.
pub(crate) fn to_i64(config: &[usize]) -> Vec<i64> {
    config.iter().map(|&j| j as i64).collect()
}

#[pymodule]
fn _core(m: &Bound<'_, pyo3::types::PyModule>) -> PyResult<()> {
    m.add_class::<model::Module>()?;
    m.add_class::<model::Manipulator>()?;
    m.add_class::<grid::Grid>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<scene::SceneIn>()?;
    m.add_function(wrap_pyfunction!(scene::load_mesh_file, m)?)?;
    m.add_class::<solve::Options>()?;
    m.add_class::<solve::Solution>()?;
    m.add_function(wrap_pyfunction!(solve::distance, m)?)?;
    m.add("METHODS", dahm_core::Method::ALL.map(|x| x.name()).to_vec())?;
    Ok(())
}
