//! Collision of module areas with the obstacle grid [2.2.2], [B.2]: a module
//! area is the box around its bounding circle (sphere) in the base frame.

use crate::frame::Frame;
use crate::grid::{Area, ObstacleGrid};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::Obstacles;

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

    /// C*, the occupied cells covered by the union of all module areas.
    fn penalty(&self, m: &Manipulator<D>, config: &[usize]) -> f64 {
        self.collision_cells(m, config) as f64
    }
}
