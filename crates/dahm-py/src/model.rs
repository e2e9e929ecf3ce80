//! Modules and manipulators: their tables, forward kinematics, collision
//! queries, real targets and batch evaluation.

use dahm_core::flat::{AnyManipulator, AnyModule};
use numpy::{PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::obstacles::{held, Held};
use crate::solve::{Options, Solution};
use crate::{array, detached, err, flat, to_i64, ArrayPair};

/// One module and its offline tables (docs/algorithm.md §2, §3).
#[pyclass(name = "Module", module = "dahm._core", frozen)]
pub struct Module(pub AnyModule);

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
    fn from_table(
        dim: usize,
        frames: PyReadonlyArrayDyn<'_, f64>,
        corners: Vec<PyReadonlyArrayDyn<'_, f64>>,
    ) -> PyResult<Self> {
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
        self.0
            .corners()
            .into_iter()
            .map(|c| {
                let k = c.len() / d;
                array(py, c, &[k, d])
            })
            .collect()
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

/// A chain of modules on a fixed base (docs/algorithm.md §3).
#[pyclass(name = "Manipulator", module = "dahm._core", frozen)]
pub struct Manipulator(pub AnyManipulator);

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

    fn forward<'py>(
        &self,
        py: Python<'py>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim() + 1;
        Ok(array(py, self.0.forward(config.as_slice()?).map_err(err)?, &[d, d]))
    }

    fn module_frames<'py>(
        &self,
        py: Python<'py>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.0.dim() + 1;
        let frames = self.0.module_frames(config.as_slice()?).map_err(err)?;
        Ok(array(py, frames, &[self.0.n_modules() + 1, d, d]))
    }

    fn first_collision(
        &self,
        obstacles: &Bound<'_, PyAny>,
        config: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Option<usize>> {
        let o = Held::of(obstacles)?;
        self.0.first_collision(o.view(), config.as_slice()?).map_err(err)
    }

    /// The obstacles' penalty of a configuration (C* for a grid).
    fn penalty(&self, obstacles: &Bound<'_, PyAny>, config: PyReadonlyArray1<'_, i64>) -> PyResult<f64> {
        let o = Held::of(obstacles)?;
        self.0.penalty(o.view(), config.as_slice()?).map_err(err)
    }

    /// Solves one problem; the GIL is released while the core works.
    fn solve(
        &self,
        py: Python<'_>,
        target: PyReadonlyArrayDyn<'_, f64>,
        obstacles: Option<&Bound<'_, PyAny>>,
        options: &Options,
    ) -> PyResult<Solution> {
        let target = flat(&target);
        let o = held(obstacles)?;
        let view = o.as_ref().map(Held::view);
        let opts = options.0;
        let s = detached(py, || self.0.solve(&target, view, &opts))?;
        Ok(Solution::new(s, self.0.dim()))
    }

    /// `(distances, penalties)` for a `(P, N)` batch of configurations.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        target: PyReadonlyArrayDyn<'_, f64>,
        obstacles: Option<&Bound<'py, PyAny>>,
        configs: PyReadonlyArrayDyn<'_, i64>,
        l: f64,
    ) -> PyResult<ArrayPair<'py, f64, f64>> {
        let (target, configs) = (flat(&target), flat(&configs));
        let o = held(obstacles)?;
        let view = o.as_ref().map(Held::view);
        let (d, c) = detached(py, || self.0.evaluate(&target, view, &configs, l))?;
        let rows = d.len();
        Ok((array(py, d, &[rows]), array(py, c, &[rows])))
    }

    fn real_targets<'py>(
        &self,
        py: Python<'py>,
        obstacles: Option<&Bound<'py, PyAny>>,
        count: usize,
        seed: u64,
    ) -> PyResult<ArrayPair<'py, f64, i64>> {
        let o = held(obstacles)?;
        let view = o.as_ref().map(Held::view);
        let (frames, configs) = detached(py, || self.0.real_targets(view, count, seed))?;
        let d = self.0.dim() + 1;
        Ok((array(py, frames, &[count, d, d]), array(py, to_i64(&configs), &[count, self.0.n_modules()])))
    }
}
