//! The obstacle grid.

use dahm_core::flat::AnyGrid;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::{array, err};

/// An occupancy grid of the case space (docs/algorithm.md §4).
#[pyclass(name = "ObstacleGrid", module = "dahm._core", frozen)]
pub struct Grid(pub AnyGrid);

#[pymethods]
impl Grid {
    #[new]
    fn new(occupancy: PyReadonlyArrayDyn<'_, bool>, half_size: f64) -> PyResult<Self> {
        let shape = occupancy.as_array().shape().to_vec();
        let what = || format!("a copy of an occupancy of shape {shape:?}");
        let cells = dahm_core::error::collected(occupancy.as_array().iter().copied(), &what).map_err(err)?;
        AnyGrid::new(&shape, cells, half_size).map(Grid).map_err(err)
    }

    #[staticmethod]
    fn field(name: &str, dim: usize, n: usize, half_size: f64) -> PyResult<Self> {
        AnyGrid::field(name, dim, n, half_size).map(Grid).map_err(err)
    }

    #[getter]
    fn dim(&self) -> usize {
        self.0.dim()
    }
    #[getter]
    fn n(&self) -> usize {
        self.0.n()
    }
    #[getter]
    fn half_size(&self) -> f64 {
        self.0.half_size()
    }
    /// The occupied cells as few rectangles to draw: (Q, 4, d) corners.
    fn surface<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let flat = self.0.surface();
        let d = self.0.dim();
        let q = flat.len() / (4 * d);
        array(py, flat, &[q, 4, d])
    }
    #[getter]
    fn occupancy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        Ok(array(py, self.0.occupancy().map_err(err)?, &vec![self.0.n(); self.0.dim()]))
    }
}
