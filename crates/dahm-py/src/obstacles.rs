//! Whatever Python passes as obstacles, as the core's solvers see it.

use dahm_core::any::AnyObstacles;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::grid::Grid;

/// Obstacles held by a Python object for the length of one call.
pub enum Held<'py> {
    Grid(PyRef<'py, Grid>),
}

impl<'py> Held<'py> {
    /// Borrows the obstacles of `obj` (a core `ObstacleGrid`).
    pub fn of(obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Ok(g) = obj.cast::<Grid>() {
            return Ok(Held::Grid(g.borrow()));
        }
        Err(PyTypeError::new_err("obstacles must be a dahm._core.ObstacleGrid"))
    }

    /// The view the solvers take.
    pub fn view(&self) -> AnyObstacles<'_> {
        match self {
            Held::Grid(g) => g.0.as_obstacles(),
        }
    }
}

/// `Held::of` for an optional argument.
pub fn held<'py>(obj: Option<&Bound<'py, PyAny>>) -> PyResult<Option<Held<'py>>> {
    obj.map(Held::of).transpose()
}
