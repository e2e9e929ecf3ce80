//! Collision of module areas with the obstacle grid [2.2.2], [B.2]: a module
//! area is the box around its bounding circle (sphere) in the base frame.

use crate::frame::Frame;
use crate::geometry::Outline;
use crate::grid::{Area, ObstacleGrid};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{Growth, Obstacles};

impl<const D: usize> ObstacleGrid<D> {
    /// The cells covered by `module` in configuration `j` whose base frame is
    /// `base` (the product of the modules before it).
    #[inline]
    pub fn module_area(&self, base: &Frame<D>, module: &Module<D>, j: usize) -> Option<Area<D>> {
        let centre = base.apply(&module.centers()[j]);
        self.area(&centre, module.radii()[j])
    }

    /// Whether that module area covers an occupied cell.
    #[inline]
    pub fn collides(&self, base: &Frame<D>, module: &Module<D>, j: usize) -> bool {
        self.module_area(base, module, j).is_some_and(|a| self.any_occupied_in(&a))
    }

    /// The first colliding module from the base [3.2 B], if any.
    pub fn first_collision(&self, m: &Manipulator<D>, config: &[usize]) -> Option<usize> {
        Obstacles::first_collision(self, m, config)
    }

    /// C* [2.3]: occupied cells covered by the union of all module areas.
    pub fn collision_cells(&self, m: &Manipulator<D>, config: &[usize]) -> usize {
        let mut cells = Vec::new();
        let mut base = Frame::identity();
        for (module, &j) in m.modules().iter().zip(config) {
            if let Some(area) = self.module_area(&base, module, j) {
                self.occupied_cells(&area, &mut cells);
            }
            base = base.compose(module.frame(j));
        }
        cells.sort_unstable();
        cells.dedup();
        cells.len()
    }
}

impl<const D: usize> Obstacles<D> for ObstacleGrid<D> {
    #[inline]
    fn collides(&self, base: &Frame<D>, module: &Module<D>, j: usize) -> bool {
        ObstacleGrid::collides(self, base, module, j)
    }

    fn extent(&self) -> Option<f64> {
        Some(self.half_size())
    }

    /// The area of the outline's sphere grown by `growth.sphere` covers no
    /// occupied cell; the clearance is k·Δ for the most whole layers of cells
    /// k (up to `cap`) around it that hold none either.
    fn clearance(&self, base: &Frame<D>, outline: &Outline<'_, D>, growth: &Growth, cap: f64) -> Option<f64> {
        let centre = base.apply(outline.centre());
        let radius = outline.radius() + growth.sphere;
        let free = |k: usize| {
            let grown = radius + k as f64 * self.cell_size();
            self.area(&centre, grown).is_none_or(|a| !self.any_occupied_in(&a))
        };
        // The most layers first: far from obstacles one query answers.
        let layers = (cap / self.cell_size()).floor().clamp(0.0, self.n() as f64) as usize;
        (0..=layers).rev().find(|&k| free(k)).map(|k| k as f64 * self.cell_size())
    }

    fn resolution(&self) -> Option<f64> {
        Some(self.cell_size())
    }

    /// C*, the occupied cells covered by the union of all module areas.
    fn penalty(&self, m: &Manipulator<D>, config: &[usize]) -> f64 {
        self.collision_cells(m, config) as f64
    }
}
