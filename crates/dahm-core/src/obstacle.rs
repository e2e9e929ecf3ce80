//! The one obstacle abstraction the solvers see: whether a module placed in
//! the chain collides, the first collision of a configuration [3.2 B], and the
//! penalty that escaping's neighbours and the GA minimise [2.3].
//!
//! The voxel grid (the paper's module-area test) and a scene of exact shapes
//! both implement it, so solver, escaping, targets and batch never care which
//! they hold.

use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::module::Module;

/// Obstacles a manipulator must not touch.
pub trait Obstacles<const D: usize>: Sync {
    /// Whether `module` in configuration `j`, its base frame at `base` (the
    /// product of the modules before it), collides.
    fn collides(&self, base: &Frame<D>, module: &Module<D>, j: usize) -> bool;

    /// How much a whole configuration collides: 0 exactly when it is
    /// collision-free, larger the deeper it is in (C* for the grid).
    fn penalty(&self, m: &Manipulator<D>, config: &[usize]) -> f64;

    /// The half size h of the case space `[-h, h]^d` outside which nothing
    /// is known to be occupied, if the obstacles have one (a grid does).
    fn extent(&self) -> Option<f64> {
        None
    }

    /// The first colliding module from the base [3.2 B], if any.
    fn first_collision(&self, m: &Manipulator<D>, config: &[usize]) -> Option<usize> {
        first_collision_from(self, m, config, 0, &Frame::identity())
    }
}

/// The first colliding module among `from..N`, `base` being the frame of
/// module `from`'s base (the modules before it are not checked).
pub fn first_collision_from<const D: usize, O: Obstacles<D> + ?Sized>(
    obstacles: &O,
    m: &Manipulator<D>,
    config: &[usize],
    from: usize,
    base: &Frame<D>,
) -> Option<usize> {
    let mut base = *base;
    for (i, (module, &j)) in m.modules().iter().zip(config).enumerate().skip(from) {
        if obstacles.collides(&base, module, j) {
            return Some(i);
        }
        base = base.compose(module.frame(j));
    }
    None
}
