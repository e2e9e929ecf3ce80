//! Python bindings of dahm-core: conversion between NumPy and the core's
//! flat arrays, errors as `dahm.DahmError`, and the GIL released around work.
//! Argument types and shapes are checked by the Python layer (python/dahm);
//! values are checked by the core.

use dahm_core::any::{self, AnyGrid, AnyManipulator, AnyModule};
use dahm_core::{MeanMode, Method, Options};
use numpy::ndarray::{Array, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyList;

pyo3::import_exception!(dahm.errors, DahmError);

/// A pair of arrays: frames or distances, and configurations or cell counts.
type FloatsAndInts<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<i64>>);

fn err(e: dahm_core::Error) -> PyErr {
    DahmError::new_err(e.to_string())
}

/// A flat row-major buffer as an array of `shape`.
fn array<'py, T: numpy::Element>(py: Python<'py>, flat: Vec<T>, shape: &[usize]) -> Bound<'py, PyArrayDyn<T>> {
    Array::from_shape_vec(IxDyn(shape), flat).expect("the core returns whole arrays").into_pyarray(py)
}

fn flat<T: numpy::Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> Vec<T> {
    a.as_array().iter().copied().collect()
}

#[pyclass(name = "Module", module = "dahm._core", frozen)]
struct Module(AnyModule);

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
    fn from_table(dim: usize, frames: PyReadonlyArrayDyn<'_, f64>, corners: Vec<PyReadonlyArrayDyn<'_, f64>>) -> PyResult<Self> {
        let corners: Vec<Vec<f64>> = corners.iter().map(flat).collect();
        AnyModule::from_table(dim, &flat(&frames), &corners).map(Module).map_err(err)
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
        self.0.corners().into_iter().map(|c| { let k = c.len() / d; array(py, c, &[k, d]) }).collect()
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

#[pyclass(name = "ObstacleGrid", module = "dahm._core", frozen)]
struct Grid(AnyGrid);

#[pymethods]
impl Grid {
    #[new]
    fn new(occupancy: PyReadonlyArrayDyn<'_, bool>, half_size: f64) -> PyResult<Self> {
        let shape = occupancy.as_array().shape().to_vec();
        AnyGrid::new(&shape, flat(&occupancy), half_size).map(Grid).map_err(err)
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
    #[getter]
    fn occupancy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<bool>> {
        array(py, self.0.occupancy().to_vec(), &vec![self.0.n(); self.0.dim()])
    }
}

#[pyclass(name = "Manipulator", module = "dahm._core", frozen)]
struct Manipulator(AnyManipulator);

#[pymethods]
impl Manipulator {
    #[new]
    fn new(modules: Vec<PyRef<'_, Module>>) -> PyResult<Self> {
        let modules: Vec<AnyModule> = modules.iter().map(|m| m.0.clone()).collect();
        AnyManipulator::new(&modules).map(Manipulator).map_err(err)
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
    fn modules(&self) -> Vec<Module> {
        self.0.modules().into_iter().map(Module).collect()
    }

    fn forward<'py>(&self, py: Python<'py>, config: PyReadonlyArray1<'_, i64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim() + 1;
        Ok(array(py, self.0.forward(config.as_slice()?).map_err(err)?, &[d, d]))
    }

    fn module_frames<'py>(&self, py: Python<'py>, config: PyReadonlyArray1<'_, i64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim() + 1;
        let frames = self.0.module_frames(config.as_slice()?).map_err(err)?;
        Ok(array(py, frames, &[self.0.n_modules() + 1, d, d]))
    }

    fn first_collision(&self, grid: &Grid, config: PyReadonlyArray1<'_, i64>) -> PyResult<Option<usize>> {
        self.0.first_collision(&grid.0, config.as_slice()?).map_err(err)
    }

    fn collision_cells(&self, grid: &Grid, config: PyReadonlyArray1<'_, i64>) -> PyResult<usize> {
        self.0.collision_cells(&grid.0, config.as_slice()?).map_err(err)
    }

    /// Returns `(config, end_frame, error, collision_free, status, loops,
    /// online_seconds, trace)`, trace rows being `(step, m_col, m_pos, config)`.
    #[pyo3(signature = (target, grid, method, iterations, weight, seed, mean, max_loops, l))]
    #[allow(clippy::too_many_arguments)]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArrayDyn<'_, f64>,
        grid: Option<PyRef<'_, Grid>>,
        method: &str,
        iterations: usize,
        weight: f64,
        seed: u64,
        mean: &str,
        max_loops: usize,
        l: f64,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let opts = Options {
            method: Method::parse(method).map_err(err)?,
            iterations,
            weight,
            seed,
            mean: MeanMode::parse(mean).map_err(err)?,
            max_loops,
            l,
        };
        let target = flat(&target);
        let grid = grid.as_ref().map(|g| &g.0);
        let s = py.detach(|| self.0.solve(&target, grid, &opts)).map_err(err)?;
        let d = self.0.dim() + 1;
        let n = self.0.n_modules();
        let to_i64 = |c: &[usize]| c.iter().map(|&j| j as i64).collect::<Vec<_>>();
        let trace = PyList::empty(py);
        for step in &s.trace {
            let row = (step.kind.name(), step.m_col, step.m_pos, array(py, to_i64(&step.config), &[n]));
            trace.append(row)?;
        }
        (
            array(py, to_i64(&s.config), &[n]),
            array(py, s.end_frame, &[d, d]),
            s.error,
            s.collision_free,
            s.status.name(),
            s.loops,
            s.online_seconds,
            trace,
        )
            .into_pyobject(py)
    }

    /// `(distances, cells)` for a `(P, N)` batch of configurations.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArrayDyn<'_, f64>,
        grid: Option<PyRef<'_, Grid>>,
        configs: PyReadonlyArrayDyn<'_, i64>,
        l: f64,
    ) -> PyResult<FloatsAndInts<'py>> {
        let (target, configs) = (flat(&target), flat(&configs));
        let grid = grid.as_ref().map(|g| &g.0);
        let (d, c) = py.detach(|| self.0.evaluate(&target, grid, &configs, l)).map_err(err)?;
        let rows = d.len();
        Ok((array(py, d, &[rows]), array(py, c.into_iter().map(|v| v as i64).collect(), &[rows])))
    }

    fn real_targets<'py>(
        &self,
        py: Python<'py>,
        grid: Option<PyRef<'_, Grid>>,
        count: usize,
        seed: u64,
    ) -> PyResult<FloatsAndInts<'py>> {
        let grid = grid.as_ref().map(|g| &g.0);
        let (frames, configs) = py.detach(|| self.0.real_targets(grid, count, seed)).map_err(err)?;
        let d = self.0.dim() + 1;
        let configs = configs.into_iter().map(|j| j as i64).collect();
        Ok((array(py, frames, &[count, d, d]), array(py, configs, &[count, self.0.n_modules()])))
    }
}

#[pyfunction]
#[pyo3(name = "distance")]
fn py_distance(dim: usize, g1: PyReadonlyArrayDyn<'_, f64>, g2: PyReadonlyArrayDyn<'_, f64>, l: f64) -> PyResult<f64> {
    any::distance(dim, &flat(&g1), &flat(&g2), l).map_err(err)
}

#[pymodule]
fn _core(m: &Bound<'_, pyo3::types::PyModule>) -> PyResult<()> {
    m.add_class::<Module>()?;
    m.add_class::<Manipulator>()?;
    m.add_class::<Grid>()?;
    m.add_function(wrap_pyfunction!(py_distance, m)?)?;
    Ok(())
}
