//! Whatever Python passes as obstacles, as the core's solvers see it.

use dahm_core::flat::AnyObstacles;
use dahm_core::scene::Collision;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::detached;
use crate::grid::Grid;
use crate::scene::{Scene, SceneIn};

/// Obstacles held by a Python object for the length of one call.
pub enum Held<'py> {
    Grid(PyRef<'py, Grid>),
    /// A scene of shapes and the collision mode its queries use.
    Scene(PyRef<'py, Scene>, Collision),
}

impl<'py> Held<'py> {
    /// Borrows the obstacles of `obj`: a core `ObstacleGrid`, a `Scene`
    /// (tested on its grid) or a `SceneIn` (a scene in a collision mode).
    pub fn of(obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Ok(g) = obj.cast::<Grid>() {
            return Ok(Held::Grid(g.borrow()));
        }
        if let Ok(s) = obj.cast::<Scene>() {
            return Ok(Held::Scene(s.borrow(), Collision::Grid));
        }
        if let Ok(s) = obj.cast::<SceneIn>() {
            let s = s.get();
            return Ok(Held::Scene(s.scene.bind(obj.py()).borrow(), s.collision));
        }
        Err(PyTypeError::new_err("obstacles must be a dahm._core.ObstacleGrid, Scene or SceneIn"))
    }

    /// The view the solvers take.
    pub fn view(&self) -> AnyObstacles<'_> {
        match self {
            Held::Grid(g) => g.0.as_obstacles(),
            Held::Scene(s, collision) => s.0.as_obstacles(*collision),
        }
    }
}

/// `Held::of` for an optional argument.
pub fn held<'py>(obj: Option<&Bound<'py, PyAny>>) -> PyResult<Option<Held<'py>>> {
    obj.map(Held::of).transpose()
}

/// `work` on the obstacles `obj` (if any) as the core takes them, the GIL
/// released ([`detached`]).
pub fn detached_on<T: Send>(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    work: impl Send + for<'a> FnOnce(Option<AnyObstacles<'a>>) -> dahm_core::Result<T>,
) -> PyResult<T> {
    let o = held(obj)?;
    let view = o.as_ref().map(Held::view);
    detached(py, || work(view))
}
