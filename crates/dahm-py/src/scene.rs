//! Scenes of obstacle shapes (docs/algorithm.md §13): built from flat
//! arrays, their conservative grid, a collision mode, and mesh files.

use dahm_core::scene::{load_mesh, AnyScene, Collision, FlatShape};
use numpy::PyReadonlyArrayDyn;
use pyo3::prelude::*;

use crate::grid::Grid;
use crate::{array, detached, err, flat};

/// One shape as flat arrays: (kind, points (K, d), radius, triangles (T, 3), pose).
type ShapeArgs<'py> = (String, PyReadonlyArrayDyn<'py, f64>, f64, Vec<u32>, PyReadonlyArrayDyn<'py, f64>);

fn flat_shape((kind, points, radius, triangles, pose): &ShapeArgs<'_>) -> FlatShape {
    FlatShape {
        kind: kind.clone(),
        points: flat(points),
        radius: *radius,
        triangles: triangles.clone(),
        pose: flat(pose),
    }
}

/// Checks one shape of `dim` as a scene of it would (what a shape's
/// constructor refuses), without building the scene.
#[pyfunction]
pub fn check_shape(py: Python<'_>, dim: usize, shape: ShapeArgs<'_>) -> PyResult<()> {
    let shape = flat_shape(&shape);
    detached(py, || AnyScene::check_shape(dim, &shape))
}

/// Obstacle shapes placed in a manipulator's base frame, with their grid.
#[pyclass(name = "Scene", module = "dahm._core", frozen)]
pub struct Scene(pub AnyScene);

#[pymethods]
impl Scene {
    #[new]
    #[pyo3(signature = (dim, shapes, base, n, half_size=None))]
    fn new(
        py: Python<'_>,
        dim: usize,
        shapes: Vec<ShapeArgs<'_>>,
        base: PyReadonlyArrayDyn<'_, f64>,
        n: usize,
        half_size: Option<f64>,
    ) -> PyResult<Self> {
        let shapes: Vec<FlatShape> = shapes.iter().map(flat_shape).collect();
        let base = flat(&base);
        detached(py, || AnyScene::new(dim, &shapes, &base, n, half_size)).map(Scene)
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

    /// Every shape drawn in the base frame: `(vertices (V, d), triangles
    /// (T, 3))` each (2D: no triangles, the vertices trace its outline).
    fn drawings<'py>(&self, py: Python<'py>) -> Vec<crate::ArrayPair<'py, f64, u32>> {
        let d = self.0.dim();
        self.0
            .drawings()
            .into_iter()
            .map(|(v, t)| {
                let (nv, nt) = (v.len() / d, t.len() / 3);
                (array(py, v, &[nv, d]), array(py, t, &[nt, 3]))
            })
            .collect()
    }

    /// The conservative grid, as an `ObstacleGrid`.
    fn grid(&self) -> Grid {
        Grid(self.0.grid())
    }

    /// The scene as obstacles tested in `collision` mode ("grid" or "exact").
    fn within(slf: Bound<'_, Self>, collision: &str) -> PyResult<SceneIn> {
        let collision = Collision::parse(collision).map_err(err)?;
        Ok(SceneIn { scene: slf.unbind(), collision })
    }
}

/// A scene together with the collision mode its queries use.
#[pyclass(name = "SceneIn", module = "dahm._core", frozen)]
pub struct SceneIn {
    pub scene: Py<Scene>,
    pub collision: Collision,
}

/// The vertices (V, 3) and triangles (T, 3) of an STL or OBJ file.
#[pyfunction]
pub fn load_mesh_file<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<crate::ArrayPair<'py, f64, i64>> {
    let (vertices, triangles) = py.detach(|| load_mesh(&path)).map_err(err)?;
    let (nv, nt) = (vertices.len(), triangles.len());
    let v = vertices.into_iter().flatten().collect();
    let t = triangles.into_iter().flatten().map(i64::from).collect();
    Ok((array(py, v, &[nv, 3]), array(py, t, &[nt, 3])))
}
