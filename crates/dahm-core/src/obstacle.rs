//! The one obstacle abstraction the solvers see: whether a module placed in
//! the chain collides, the first collision of a configuration [3.2 B], and the
//! penalty that escaping's neighbours and the GA minimise [2.3].
//!
//! The voxel grid (the paper's module-area test) and a scene of exact shapes
//! both implement it, so solver, escaping, targets and batch never care which
//! they hold.

use crate::error::Result;
use crate::frame::Frame;
use crate::geometry::Outline;
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::self_collision::unchecked;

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

    /// The clearance of a module at one instant of a switch (docs/algorithm.md
    /// §17.3), its shape `outline` placed at `base` and grown by `growth`:
    /// None when the grown area (a grid's test) or body (exact shapes) may
    /// meet an obstacle; otherwise how much more it could grow and still miss
    /// them, a lower bound looked for up to `cap` (a grid counts whole cells).
    /// With no growth and no cap, `Some` exactly when the outline misses.
    fn clearance(&self, base: &Frame<D>, outline: &Outline<'_, D>, growth: &Growth, cap: f64) -> Option<f64>;

    /// The cell size of a grid's test, None for exact shapes: a switch test's
    /// default margin is a quarter of it.
    fn resolution(&self) -> Option<f64> {
        None
    }
}

/// How far a module's shape at an instant of a switch may be from the shape
/// at any other instant of its piece of the switch (docs/algorithm.md §17.2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Growth {
    /// How much the bounding sphere must grow to hold the other instants'
    /// spheres: its centre's motion plus its radius's change (the grid's area).
    pub sphere: f64,
    /// How far any point of the body can move (exact shapes).
    pub points: f64,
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

/// Whether each module of a configuration meets the obstacles: every module
/// tested, not only up to the first collision (what a picture colours).
pub fn obstacle_contacts<const D: usize, O: Obstacles<D> + ?Sized>(
    obstacles: &O,
    m: &Manipulator<D>,
    config: &[usize],
) -> Vec<bool> {
    let mut base = Frame::identity();
    m.modules()
        .iter()
        .zip(config)
        .map(|(module, &j)| {
            let hit = obstacles.collides(&base, module, j);
            base = base.compose(module.frame(j));
            hit
        })
        .collect()
}

/// What the first colliding module of a configuration meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Met {
    /// An obstacle.
    Obstacle,
    /// The module of this index (before it in the chain).
    Module(usize),
}

/// The first collision of a configuration: the first module from the base
/// that collides, and what it meets (an obstacle when it meets both).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// The first colliding module.
    pub module: usize,
    /// What it meets.
    pub met: Met,
}

impl Contact {
    /// The modules before the collision that can be kept when the
    /// configuration is repaired: those before the colliding module, or,
    /// when it meets an earlier module k, those up to k (the chain folds
    /// back between k and it).
    pub fn kept(&self) -> usize {
        match self.met {
            Met::Obstacle => self.module,
            Met::Module(k) => k + 1,
        }
    }
}

/// What a configuration must not touch: the obstacles, if any, and, when
/// `itself` is set, its own modules (docs/algorithm.md §16). The methods
/// test collisions only through it, so that "collides" means the same in
/// every step of every method.
pub struct Avoid<'a, const D: usize, O: ?Sized> {
    /// The obstacles, or None.
    pub obstacles: Option<&'a O>,
    /// Whether a module that meets an earlier module (at least the
    /// manipulator's `self_gap` before it) collides.
    pub itself: bool,
}

// Not derived: that would ask `O: Clone`, and only the reference is copied.
impl<const D: usize, O: ?Sized> Clone for Avoid<'_, D, O> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<const D: usize, O: ?Sized> Copy for Avoid<'_, D, O> {}

impl<'a, const D: usize, O: Obstacles<D> + ?Sized> Avoid<'a, D, O> {
    /// The obstacles, and the manipulator itself when `itself` is set.
    pub fn new(obstacles: Option<&'a O>, itself: bool) -> Self {
        Avoid { obstacles, itself }
    }

    /// Whether anything is to be avoided.
    #[inline]
    pub fn any(&self) -> bool {
        self.obstacles.is_some() || self.itself
    }

    /// Whether module `i` in configuration `j`, its base frame at `base`,
    /// collides: it meets an obstacle or (with `itself`) a module `k <= i -
    /// self_gap` whose base frame and configuration are `earlier(k)`.
    #[inline]
    pub fn module_collides(
        &self,
        m: &Manipulator<D>,
        i: usize,
        j: usize,
        base: &Frame<D>,
        earlier: impl Fn(usize) -> (Frame<D>, usize),
    ) -> bool {
        self.obstacles.is_some_and(|o| o.collides(base, &m.modules()[i], j))
            || (self.itself && m.meets_earlier(i, j, base, earlier).is_some())
    }

    /// The first colliding module from the base: the first that meets an
    /// obstacle or (with `itself`) an earlier module. Not stopped by Ctrl-C:
    /// for searches that check between their tests.
    pub fn first_collision(&self, m: &Manipulator<D>, config: &[usize]) -> Option<usize> {
        let Ok(contact) = self.contact(m, config, unchecked);
        contact.map(|c| c.module)
    }

    /// The first collision and what it meets; `Err(Interrupted)` on Ctrl-C
    /// (a long chain's self-collision test checks).
    pub fn first_contact(&self, m: &Manipulator<D>, config: &[usize]) -> Result<Option<Contact>> {
        self.contact(m, config, crate::interrupt::check)
    }

    /// [`Avoid::first_contact`], the self-collision test calling `check`.
    fn contact<E>(
        &self,
        m: &Manipulator<D>,
        config: &[usize],
        check: impl FnMut() -> std::result::Result<(), E>,
    ) -> std::result::Result<Option<Contact>, E> {
        let obstacle = self.obstacles.and_then(|o| o.first_collision(m, config));
        // Modules after the first obstacle collision cannot come first.
        let itself = if self.itself && obstacle != Some(0) { m.first_meeting(config, check)? } else { None };
        let at_obstacle = |module| Contact { module, met: Met::Obstacle };
        Ok(match (obstacle, itself) {
            (Some(a), Some((k, b))) if b < a => Some(Contact { module: b, met: Met::Module(k) }),
            (Some(a), _) => Some(at_obstacle(a)),
            (None, Some((k, b))) => Some(Contact { module: b, met: Met::Module(k) }),
            (None, None) => None,
        })
    }

    /// Whether no module collides (not stopped by Ctrl-C, as
    /// [`Avoid::first_collision`]).
    pub fn is_free(&self, m: &Manipulator<D>, config: &[usize]) -> bool {
        self.first_collision(m, config).is_none()
    }

    /// How much a configuration collides: the obstacles' penalty, plus (with
    /// `itself`) one for each pair of modules that meet; 0 exactly when no
    /// module collides.
    pub fn penalty(&self, m: &Manipulator<D>, config: &[usize]) -> Result<f64> {
        let obstacles = self.obstacles.map_or(0.0, |o| o.penalty(m, config));
        let itself = if self.itself { m.self_collisions(config)?.len() as f64 } else { 0.0 };
        Ok(obstacles + itself)
    }
}
