//! The obstacle grid.

use dahm_core::flat::AnyGrid;
use numpy::ndarray::{Ix2, Ix3};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::{array, detached, elements, err, flat};

/// An occupancy grid of the case space (docs/algorithm.md §4).
#[pyclass(name = "ObstacleGrid", module = "dahm._core", frozen)]
pub struct Grid(pub AnyGrid);

#[pymethods]
impl Grid {
    #[new]
    fn new(py: Python<'_>, occupancy: PyReadonlyArrayDyn<'_, bool>, half_size: f64) -> PyResult<Self> {
        let a = occupancy.as_array();
        let shape = a.shape().to_vec();
        // A C-ordered array is read as a slice (the common case); a strided
        // view in C order with its number of axes fixed, which walks it
        // several times faster than with a dynamic one.
        if let Some(cells) = a.as_slice() {
            return from_cells(py, &shape, half_size, cells.iter()).map(Grid);
        }
        match shape.len() {
            2 => from_cells(py, &shape, half_size, a.into_dimensionality::<Ix2>().expect("2 axes").iter()),
            3 => from_cells(py, &shape, half_size, a.into_dimensionality::<Ix3>().expect("3 axes").iter()),
            _ => from_cells(py, &shape, half_size, a.iter()),
        }
        .map(Grid)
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
    /// The occupied cells as few rectangles to draw: (Q, 4, d) corners,
    /// found with the GIL released (Ctrl-C heard).
    fn surface<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let flat = detached(py, || self.0.surface())?;
        let d = self.0.dim();
        let q = flat.len() / (4 * d);
        Ok(array(py, flat, &[q, 4, d]))
    }
    /// The faces a 3D picture draws within the box (lo, hi), turned towards
    /// `direction`, merged into rectangles of at most `cap` cells a side:
    /// (solid (Q, 4, 3), cut (C, 4, 3)), cut those that would hide one of
    /// `samples` (S, 3).
    fn seen_faces<'py>(
        &self,
        py: Python<'py>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        cap: usize,
        direction: Vec<f64>,
        samples: PyReadonlyArrayDyn<'_, f64>,
    ) -> PyResult<crate::ArrayPair<'py, f64, f64>> {
        let samples = flat(&samples);
        let (solid, cut) = detached(py, || self.0.seen_faces(&lo, &hi, cap, &direction, &samples))?;
        let quads = |v: Vec<f64>| {
            let q = v.len() / 12;
            array(py, v, &[q, 4, 3])
        };
        Ok((quads(solid), quads(cut)))
    }
    /// The bools of the cells, unpacked with the GIL released (Ctrl-C heard
    /// between rows); the array takes the core's buffer, not a copy.
    #[getter]
    fn occupancy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let cells = detached(py, || self.0.occupancy())?;
        Ok(array(py, cells, &vec![self.0.n(); self.0.dim()]))
    }
    /// The cells packed 8 a byte in C order (NumPy's `packbits`), packed
    /// by the core with the GIL released: what pickles and .npz files hold.
    fn packed<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let bytes = detached(py, || self.0.packed())?;
        let len = bytes.len();
        Ok(array(py, bytes, &[len]))
    }
    /// The grid of `dim` axes, `n` cells per axis and half size
    /// `half_size` whose cells `packed` holds, read with the GIL released.
    #[staticmethod]
    fn from_packed(
        py: Python<'_>,
        dim: usize,
        n: usize,
        half_size: f64,
        packed: PyReadonlyArrayDyn<'_, u8>,
    ) -> PyResult<Self> {
        let bytes = elements(&packed, "packed")?;
        detached(py, || AnyGrid::from_packed(dim, n, half_size, &bytes)).map(Grid)
    }
    #[getter]
    fn n_occupied(&self) -> usize {
        self.0.n_occupied()
    }
    /// Whether `other` has the same dimension, n and occupied cells.
    fn same_cells(&self, other: &Grid) -> bool {
        self.0.same_cells(&other.0)
    }
}

/// How many cells are read between two polls of Ctrl-C: a legal grid has up
/// to 2^30 cells, a few seconds' reading.
const POLL_CELLS: usize = 1 << 22;

/// The grid of `shape` whose cells, in C order, are `cells`; the core checks
/// the shape before reading any cell (a grid too large is refused at once),
/// and Ctrl-C stops the reading.
fn from_cells<'a>(
    py: Python<'_>,
    shape: &[usize],
    half_size: f64,
    cells: impl Iterator<Item = &'a bool>,
) -> PyResult<AnyGrid> {
    let mut signalled = None;
    let occupied = cells
        .enumerate()
        .take_while(|&(i, _)| {
            if i % POLL_CELLS != 0 || i == 0 {
                return true;
            }
            py.check_signals().map_err(|e| signalled = Some(e)).is_ok()
        })
        .filter(|&(_, &o)| o)
        .map(|(i, _)| i);
    let grid = AnyGrid::from_occupied(shape, half_size, occupied);
    match signalled {
        Some(e) => Err(e),
        None => grid.map_err(err),
    }
}
