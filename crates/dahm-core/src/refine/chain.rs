//! The incumbent of a refine run: a configuration with its module base
//! frames and value D, the collision tests a move needs, and the budget of
//! evaluations (docs/algorithm.md §11).

use std::cell::RefCell;

use crate::frame::{Frame, Metric};
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::self_collision::Sphere;

/// A count of evaluations that never passes its limit.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Evaluations spent so far.
    pub used: u64,
    /// The most that may be spent.
    pub limit: u64,
}

impl Budget {
    /// Spends `n` evaluations, or none (and false) if that would pass the
    /// limit or a stop was requested (Ctrl-C, docs/algorithm.md §15.1: the
    /// run then ends as if its budget were spent, and `refine` reports the
    /// interrupt).
    #[inline]
    pub fn spend(&mut self, n: u64) -> bool {
        if self.used.saturating_add(n) > self.limit || crate::interrupt::check().is_err() {
            return false;
        }
        self.used += n;
        true
    }
}

/// Where the modules before a tested segment stand (for self-collision).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Earlier {
    /// As in the chain.
    Chain,
    /// As the last tests left them staged (a prefix just tested).
    Staged,
}

/// The base frames, configurations and placed spheres of the candidate
/// being tested, for the self-collision test of its later modules.
#[derive(Debug, Clone, Default)]
struct Staged<const D: usize> {
    bases: Vec<Frame<D>>,
    config: Vec<usize>,
    spheres: Vec<Sphere<D>>,
}

/// A whole configuration, its frames and its distance to the target.
pub struct Chain<'a, const D: usize, O: Obstacles<D> + ?Sized> {
    /// The manipulator.
    pub m: &'a Manipulator<D>,
    /// What the chain must not touch.
    pub avoid: Avoid<'a, D, O>,
    /// The target.
    pub target: Frame<D>,
    /// The normalised D.
    pub metric: Metric,
    /// One configuration index per module.
    pub config: Vec<usize>,
    /// `bases[i]`: the base frame of module i; `bases[N]`: the end frame.
    pub bases: Vec<Frame<D>>,
    /// D from the end frame to the target, lengths normalised.
    pub value: f64,
    /// `spheres[i]`: the placed bounding sphere of module i (empty when the
    /// chain may meet itself): its self-collision tests compare them, not
    /// place them again.
    spheres: Vec<Sphere<D>>,
    /// Scratch of the self-collision tests (empty when the chain may meet itself).
    staged: RefCell<Staged<D>>,
}

// Not derived: that would ask `O: Clone`, and only the reference is copied.
impl<const D: usize, O: Obstacles<D> + ?Sized> Clone for Chain<'_, D, O> {
    fn clone(&self) -> Self {
        Chain {
            m: self.m,
            avoid: self.avoid,
            target: self.target,
            metric: self.metric,
            config: self.config.clone(),
            bases: self.bases.clone(),
            value: self.value,
            spheres: self.spheres.clone(),
            staged: self.staged.clone(),
        }
    }
}

impl<'a, const D: usize, O: Obstacles<D> + ?Sized> Chain<'a, D, O> {
    /// The chain of `config`, its frames and value computed.
    pub fn new(
        m: &'a Manipulator<D>,
        avoid: Avoid<'a, D, O>,
        target: Frame<D>,
        metric: Metric,
        config: Vec<usize>,
    ) -> Self {
        let n = m.n_modules();
        let staged = if avoid.itself {
            Staged { bases: vec![Frame::identity(); n + 1], config: vec![0; n], spheres: vec![Sphere::default(); n] }
        } else {
            Staged::default()
        };
        let mut chain = Chain {
            m,
            avoid,
            target,
            metric,
            config,
            bases: vec![Frame::identity(); n + 1],
            value: 0.0,
            spheres: if avoid.itself { vec![Sphere::default(); n] } else { Vec::new() },
            staged: RefCell::new(staged),
        };
        chain.update_from(0);
        chain
    }

    /// Recomputes the frames of modules `from..N` and the value after a
    /// change of those modules' configurations.
    pub fn update_from(&mut self, from: usize) {
        for i in from..self.config.len() {
            self.bases[i + 1] = self.bases[i].compose(self.m.modules()[i].frame(self.config[i]));
        }
        self.place_spheres(from, self.config.len());
        self.value = self.metric.distance(&self.bases[self.config.len()], &self.target);
    }

    /// Sets module `i` (the modules before it as they stand) to
    /// configuration `j`: its configuration, its end frame and its sphere.
    /// The value is not recomputed ([`Chain::update_from`] does).
    pub fn place(&mut self, i: usize, j: usize) {
        self.config[i] = j;
        self.bases[i + 1] = self.bases[i].compose(self.m.modules()[i].frame(j));
        self.place_spheres(i, i + 1);
    }

    /// The spheres of modules `from..to` placed at their base frames.
    fn place_spheres(&mut self, from: usize, to: usize) {
        if self.avoid.itself {
            for i in from..to {
                self.spheres[i] = self.m.sphere(i, self.config[i], &self.bases[i]);
            }
        }
    }

    /// Whether modules `from..to`, module k in configuration `config(k)` and
    /// module `from` based at `base`, are collision-free; if so, the frame
    /// at the end of module `to - 1`. With self-collision, each module is
    /// also tested against the modules before it, those before `from`
    /// standing as `earlier` says; the segment is then staged for the tests
    /// that follow ([`Earlier::Staged`]).
    #[inline]
    pub fn segment_free(
        &self,
        from: usize,
        to: usize,
        base: &Frame<D>,
        config: impl Fn(usize) -> usize,
        earlier: Earlier,
    ) -> Option<Frame<D>> {
        self.segment_free_with(from, to, base, config, earlier, |_| None, |_, _| {})
    }

    /// [`Chain::segment_free`] with what is already known of each module:
    /// `known(k)` says whether module k is collision-free (obstacles and
    /// the modules before it), if that is known, and `learn(k, free)` is
    /// told what the tests found of the modules not known.
    ///
    /// The obstacles are tested first along the whole segment, and the
    /// chain against itself only once they let it through: the answer is
    /// the same, and a segment that meets an obstacle pays nothing for the
    /// self-collision test (docs/algorithm.md §16).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn segment_free_with(
        &self,
        from: usize,
        to: usize,
        base: &Frame<D>,
        config: impl Fn(usize) -> usize,
        earlier: Earlier,
        known: impl Fn(usize) -> Option<bool>,
        mut learn: impl FnMut(usize, bool),
    ) -> Option<Frame<D>> {
        let mut staged = self.avoid.itself.then(|| self.staged.borrow_mut());
        if let (Some(s), Earlier::Chain) = (staged.as_mut(), earlier) {
            s.bases[..from].copy_from_slice(&self.bases[..from]);
            s.config[..from].copy_from_slice(&self.config[..from]);
            s.spheres[..from].copy_from_slice(&self.spheres[..from]);
        }
        let mut g = *base;
        for k in from..to {
            let module = &self.m.modules()[k];
            let j = config(k);
            match known(k) {
                Some(false) => return None,
                Some(true) => {}
                None if self.avoid.obstacles.is_some_and(|o| o.collides(&g, module, j)) => {
                    learn(k, false);
                    return None;
                }
                None => {}
            }
            if let Some(s) = staged.as_mut() {
                s.bases[k] = g;
                s.config[k] = j;
            }
            g = g.compose(module.frame(j));
        }
        match staged.as_mut() {
            Some(s) => {
                for k in from..to {
                    // A long chain folded onto itself takes seconds here; a
                    // stop reads as a collision, and the caller's next check
                    // ends the run.
                    if crate::interrupt::check().is_err() {
                        return None;
                    }
                    let (base, j) = (s.bases[k], s.config[k]);
                    s.spheres[k] = self.m.sphere(k, j, &base);
                    if known(k).is_some() {
                        continue;
                    }
                    let s = &**s;
                    let meets =
                        self.m.meets_placed(k, j, &base, &s.spheres[k], &s.spheres, |e| (s.bases[e], s.config[e]));
                    learn(k, !meets);
                    if meets {
                        return None;
                    }
                }
            }
            None => (from..to).filter(|&k| known(k).is_none()).for_each(|k| learn(k, true)),
        }
        Some(g)
    }

    /// Whether every module's kept sphere is where its frame places it.
    #[cfg(test)]
    pub fn spheres_in_place(&self) -> bool {
        !self.avoid.itself
            || (0..self.config.len()).all(|i| self.spheres[i] == self.m.sphere(i, self.config[i], &self.bases[i]))
    }

    /// Whether the whole chain is collision-free.
    pub fn collision_free(&self) -> bool {
        self.segment_free(0, self.config.len(), &Frame::identity(), |k| self.config[k], Earlier::Chain).is_some()
    }

    /// Whether module `i` in configuration `j` collides when based at the
    /// chain's frame `bases[i]`, the modules before it as in the chain.
    pub fn module_collides(&self, i: usize, j: usize) -> bool {
        let base = &self.bases[i];
        self.avoid.obstacles.is_some_and(|o| o.collides(base, &self.m.modules()[i], j))
            || self.avoid.itself
                && self.m.meets_placed(i, j, base, &self.m.sphere(i, j, base), &self.spheres, |e| {
                    (self.bases[e], self.config[e])
                })
    }

    /// Whether the answer is within a tolerance `(position, angle)` (the
    /// chain being collision-free).
    pub fn within(&self, tol: Option<(f64, f64)>) -> bool {
        tol.is_some_and(|(p, a)| {
            let end = &self.bases[self.config.len()];
            (end.b - self.target.b).norm() <= p
                && crate::frame::rotation_angle(&(end.r.transpose() * self.target.r)) <= a
        })
    }
}

/// `g⁻¹ ∘ h` for a rigid `g`.
#[inline]
pub fn left_divide<const D: usize>(g: &Frame<D>, h: &Frame<D>) -> Frame<D> {
    let rt = g.r.transpose();
    Frame { r: rt * h.r, b: rt * (h.b - g.b) }
}
