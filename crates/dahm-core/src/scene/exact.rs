//! A scene of solids: its conservative grid, and exact collision of module
//! bodies with the solids (docs/algorithm.md §13).

use crate::error::{invalid, Error, Result};
use crate::frame::{Frame, Vector};
use crate::grid::{cell_count, ObstacleGrid};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{Growth, Obstacles};

use super::raster::{box_shape, rasterise, Cells};
use super::shape::{Fill, ShapeSpec, Solid};
use crate::geometry::{Geo, Geometry, Outline};

/// Obstacle shapes placed in a manipulator's base frame, in a BVH, with the
/// grid rasterised from them. As [`Obstacles`] it is the exact test; its
/// [`Scene::grid`] is the paper's.
pub struct Scene<const D: usize>
where
    Geo<D>: Geometry<D>,
{
    specs: Vec<ShapeSpec<D>>,
    base: Frame<D>,
    solids: Vec<Solid<D>>,
    bvh: <Geo<D> as Geometry<D>>::Bvh,
    grid: ObstacleGrid<D>,
    cells: Cells,
}

impl<const D: usize> Scene<D>
where
    Geo<D>: Geometry<D>,
{
    /// Places `specs` (world coordinates) in the frame of a base standing at
    /// `base`, and rasterises them on `n` cells per axis of `[-h, h]^D`;
    /// without `half_size`, h is the largest coordinate of the shapes'
    /// bounds in the base frame (the grid then covers every shape).
    pub fn new(specs: Vec<ShapeSpec<D>>, base: Frame<D>, n: usize, half_size: Option<f64>) -> Result<Self> {
        let total = cell_count::<D>(n)?;
        let solids = specs
            .iter()
            .enumerate()
            .map(|(i, s)| s.solid(&base).map_err(|e| of_shape(i, e)))
            .collect::<Result<Vec<_>>>()?;
        let half_size = half_size
            .unwrap_or_else(|| solids.iter().map(|s| s.lo.abs().max().max(s.hi.abs().max())).fold(0.0, f64::max));
        // The grid's own range, before any cell is rasterised.
        crate::grid::check_half_size(half_size)?;
        let cells = Cells::new(n, half_size);
        let mut occupancy = crate::error::filled(total, false, &|| format!("a scene's grid of n = {n} in {D}D"))?;
        for solid in &solids {
            rasterise(&cells, solid, &mut occupancy)?;
        }
        let grid = ObstacleGrid::new(occupancy, n, half_size)?;
        let boxes: Vec<_> = solids.iter().map(|s| (s.lo, s.hi)).collect();
        let bvh = Geo::<D>::bvh(&boxes);
        Ok(Scene { specs, base, solids, bvh, grid, cells })
    }

    /// The conservative grid: a cell is occupied when its closed box meets a shape.
    pub fn grid(&self) -> &ObstacleGrid<D> {
        &self.grid
    }
    /// The shapes as given (world coordinates).
    pub fn specs(&self) -> &[ShapeSpec<D>] {
        &self.specs
    }
    /// The pose of the manipulator's base in the world.
    pub fn base(&self) -> &Frame<D> {
        &self.base
    }

    /// Whether the body of `module` in configuration `j`, its base at `base`,
    /// meets a solid.
    pub fn body_collides(&self, base: &Frame<D>, module: &Module<D>, j: usize) -> bool {
        let corners = &module.corners()[j];
        let (lo, hi) = bounds(base, corners);
        let inside = base.apply(&corners[0]);
        let pose = Geo::<D>::pose(base);
        let hull = module.body(j);
        Geo::<D>::any_near(&self.bvh, &lo, &hi, |i| self.solids[i].meets(&pose, hull, &inside))
    }

    /// The occupied cells of the grid that meet the body of `module` in
    /// configuration `j` (linear indices, added to `out`).
    fn cells_met(&self, base: &Frame<D>, module: &Module<D>, j: usize, out: &mut Vec<usize>) {
        let Some(area) = self.grid.module_area(base, module, j) else { return };
        let mut occupied = Vec::new();
        self.grid.occupied_cells(&area, &mut occupied);
        let pose = Geo::<D>::pose(base);
        let hull = module.body(j);
        for linear in occupied {
            let mut idx = [0usize; D];
            let mut rest = linear;
            for k in (0..D).rev() {
                idx[k] = rest % self.cells.n;
                rest /= self.cells.n;
            }
            let (a, b) = self.cells.block(&idx, &idx);
            let (cell_pose, cell) = box_shape(&a, &b);
            if Geo::<D>::intersects(&pose, hull, &cell_pose, &cell) {
                out.push(linear);
            }
        }
    }
}

/// The axis-aligned bounds of corners placed by `base`.
fn bounds<const D: usize>(base: &Frame<D>, corners: &[Vector<D>]) -> (Vector<D>, Vector<D>) {
    let first = base.apply(&corners[0]);
    corners.iter().skip(1).fold((first, first), |(lo, hi), c| {
        let p = base.apply(c);
        (lo.inf(&p), hi.sup(&p))
    })
}

impl<const D: usize> Obstacles<D> for Scene<D>
where
    Geo<D>: Geometry<D>,
{
    fn collides(&self, base: &Frame<D>, module: &Module<D>, j: usize) -> bool {
        self.body_collides(base, module, j)
    }

    /// Every solid near the body is farther from it than `growth.points`; the
    /// clearance is the least distance beyond that, up to `cap` (solids whose
    /// bounds are farther are not measured).
    fn clearance(&self, base: &Frame<D>, outline: &Outline<'_, D>, growth: &Growth, cap: f64) -> Option<f64> {
        let (lo, hi) = bounds(base, outline.corners());
        let reach = Vector::<D>::repeat(growth.points + cap.max(0.0));
        let inside = base.apply(&outline.corners()[0]);
        let pose = Geo::<D>::pose(base);
        let hull = outline.body();
        let mut least = cap;
        let met = Geo::<D>::any_near(&self.bvh, &(lo - reach), &(hi + reach), |i| {
            let solid = &self.solids[i];
            // Off a mesh's surface the body may still lie inside it or hold it.
            if solid.fill == Fill::Surface
                && (Geo::<D>::contains(&solid.pose, &solid.shape, &inside)
                    || Geo::<D>::contains(&pose, hull, &solid.point))
            {
                return true;
            }
            let d = Geo::<D>::distance(&pose, hull, &solid.pose, &solid.shape) - growth.points;
            least = least.min(d);
            !(d > 0.0)
        });
        (!met).then_some(least.max(0.0))
    }

    /// The occupied cells of the conservative grid met by the body of a
    /// colliding module (their union), and 1 for each colliding module that
    /// meets none (it collides outside the case space): 0 exactly when no
    /// body meets a shape.
    fn penalty(&self, m: &Manipulator<D>, config: &[usize]) -> f64 {
        let mut cells = Vec::new();
        let mut outside = 0usize;
        let mut base = Frame::identity();
        for (module, &j) in m.modules().iter().zip(config) {
            if self.body_collides(&base, module, j) {
                let before = cells.len();
                self.cells_met(&base, module, j, &mut cells);
                outside += usize::from(cells.len() == before);
            }
            base = base.compose(module.frame(j));
        }
        cells.sort_unstable();
        cells.dedup();
        (cells.len() + outside) as f64
    }
}

/// A shape's error named by its index; a stop on Ctrl-C (checking a large
/// polygon) stays a stop, not a bad shape.
pub(super) fn of_shape(i: usize, e: Error) -> Error {
    match e {
        Error::Interrupted => e,
        e => invalid!("shapes[{i}]: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_while_checking_a_shape_stays_a_stop() {
        assert_eq!(of_shape(0, Error::Interrupted), Error::Interrupted);
        assert_eq!(of_shape(3, invalid!("a ball's radius ...")), invalid!("shapes[3]: a ball's radius ..."));
    }
}
