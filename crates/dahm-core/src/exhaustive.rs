//! The exact optimum (docs/algorithm.md §12): the least normalised D to the
//! target among collision-free configurations, by depth-first branch and
//! bound over the modules from the base.
//!
//! A prefix (modules `0..i` decided, product `P`) is cut when its newest
//! module collides, or when a lower bound on D over every completion cannot
//! beat the best answer found. The bound uses left invariance,
//! `D(P ∘ T, target) = D(T, P⁻¹ ∘ target)`, and an [`Envelope`] of the
//! suffix frames `T` of modules `i..N`: a ball holding their origins and a
//! cap on their rotation angle.

use crate::error::{invalid, Result};
use crate::frame::{rotation_angle, Frame, Metric, Vector};
use crate::least::TIE;
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Obstacles};
use crate::problem::{Outcome, Status, Trace};

/// The most configurations (the product of the modules' configuration
/// counts) the method accepts: 2^24, eight modules of eight configurations.
pub const MAX_CONFIGURATIONS: u64 = 1 << 24;

/// The most suffix frames enumerated exactly for one envelope chunk.
const CHUNK_FRAMES: usize = 4096;

/// What every suffix frame `T` of modules `i..N` satisfies:
/// `|b_T - center| <= radius` and `θ(R_T) <= angle`.
#[derive(Debug, Clone, Copy)]
struct Envelope<const D: usize> {
    center: Vector<D>,
    radius: f64,
    angle: f64,
}

/// The envelopes of every suffix, index i for modules `i..N` (index N: the
/// empty suffix, the identity). A suffix is a chunk `A` of the next `w`
/// modules, enumerated exactly, followed by the suffix after it, `B`:
/// `b_T = b_A + R_A b_B` lies within `radius_B` of `b_A + R_A center_B`, so
/// the ball around those points, widened by `radius_B`, holds b_T; and
/// `θ(R_A R_B) <= θ(R_A) + θ(R_B)`. Of the chunk widths that fit, the least
/// radius and the least angle are kept (each is valid on its own).
fn envelopes<const D: usize>(m: &Manipulator<D>) -> Vec<Envelope<D>> {
    let n = m.n_modules();
    let mut env = vec![Envelope { center: Vector::<D>::zeros(), radius: 0.0, angle: 0.0 }; n + 1];
    for i in (0..n).rev() {
        let mut chunk = vec![Frame::<D>::identity()];
        let mut best: Option<Envelope<D>> = None;
        let mut w = 0;
        while i + w < n && (w == 0 || chunk.len() * m.modules()[i + w].n_configs() <= CHUNK_FRAMES) {
            let module = &m.modules()[i + w];
            chunk = chunk.iter().flat_map(|a| module.frames().iter().map(move |g| a.compose(g))).collect();
            w += 1;
            let tail = env[i + w];
            let points: Vec<Vector<D>> = chunk.iter().map(|a| a.apply(&tail.center)).collect();
            let center = box_center(&points);
            let radius = points.iter().map(|p| (p - center).norm()).fold(0.0, f64::max) + tail.radius;
            let turn = chunk.iter().map(|a| rotation_angle(&a.r)).fold(0.0, f64::max);
            let angle = (turn + tail.angle).min(std::f64::consts::PI);
            best = Some(match best {
                None => Envelope { center, radius, angle },
                Some(b) => {
                    let (center, radius) = if radius < b.radius { (center, radius) } else { (b.center, b.radius) };
                    Envelope { center, radius, angle: angle.min(b.angle) }
                }
            });
        }
        env[i] = best.expect("every suffix has at least one module");
    }
    env
}

/// The centre of the bounding box of some points (near the least enclosing
/// ball's centre, and cheap).
fn box_center<const D: usize>(points: &[Vector<D>]) -> Vector<D> {
    let lo = points.iter().fold(Vector::<D>::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = points.iter().fold(Vector::<D>::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    (lo + hi) / 2.0
}

/// The best answers so far. `least` is the least D seen; `within` holds the
/// configurations within [`TIE`] of it that may still be the answer: none is
/// both later in scan order and no better than another one held.
struct Best {
    least: f64,
    within: Vec<(Vec<usize>, f64)>,
}

impl Best {
    fn new() -> Self {
        Best { least: f64::INFINITY, within: Vec::new() }
    }

    /// A prefix whose lower bound exceeds this is cut. The margin beyond the
    /// tie tolerance absorbs the rounding of the bound (about 1e-16).
    fn threshold(&self) -> f64 {
        self.least + 2.0 * TIE
    }

    fn offer(&mut self, config: &[usize], d: f64) {
        if d < self.least {
            self.least = d;
            let limit = d + TIE;
            self.within.retain(|(_, v)| *v <= limit);
        }
        if !(d <= self.least + TIE) || self.within.iter().any(|(c, v)| c.as_slice() < config && *v <= d) {
            return;
        }
        self.within.retain(|(c, v)| !(config < c.as_slice() && d <= *v));
        self.within.push((config.to_vec(), d));
    }

    /// The first configuration in scan order within [`TIE`] of the least D.
    fn answer(self) -> Option<Vec<usize>> {
        self.within.into_iter().map(|(c, _)| c).min()
    }
}

/// One child of a node: module i in configuration j, the chain's frame after
/// it, the lower bound over its completions, and the estimate that orders
/// the children.
#[derive(Clone, Copy)]
struct Child<const D: usize> {
    j: usize,
    frame: Frame<D>,
    bound: f64,
    estimate: f64,
}

/// The state of one branch-and-bound search.
struct BranchAndBound<'a, const D: usize, O: ?Sized> {
    m: &'a Manipulator<D>,
    target: Frame<D>,
    metric: Metric,
    avoid: Avoid<'a, D, O>,
    env: Vec<Envelope<D>>,
    config: Vec<usize>,
    /// The base frame of each module of the prefix being expanded.
    bases: Vec<Frame<D>>,
    /// Per depth, the children of the node being expanded (reused).
    scratch: Vec<Vec<Child<D>>>,
    best: Best,
    nodes: u64,
}

impl<const D: usize, O: Obstacles<D> + ?Sized> BranchAndBound<'_, D, O> {
    /// The lower bound and the ordering estimate of a prefix of `i` modules
    /// with product `p`: with `Q = p⁻¹ ∘ target` and the envelope of modules
    /// `i..N`, the position part is at least `|b_Q - center| - radius` and
    /// the angle part at least `θ(R_Q) - angle`. The estimate measures from
    /// the envelope's centre instead (the suffix's middle).
    #[inline]
    fn bound(&self, i: usize, p: &Frame<D>) -> (f64, f64) {
        let env = &self.env[i];
        let b_q = p.r.transpose() * (self.target.b - p.b);
        let theta = rotation_angle(&(p.r.transpose() * self.target.r));
        let (s, l) = (self.metric.scale, self.metric.l);
        let off = (b_q - env.center).norm();
        let position = (off - env.radius).max(0.0) * s;
        let angle = (theta - env.angle).max(0.0) * l;
        let lower = (position * position + angle * angle).sqrt();
        let estimate = ((off * s).powi(2) + (theta * l).powi(2)).sqrt();
        (lower, estimate)
    }

    /// Expands the node of modules `0..i` decided, their product `prefix`.
    fn visit(&mut self, i: usize, prefix: &Frame<D>) -> Result<()> {
        crate::interrupt::check()?;
        self.bases[i] = *prefix;
        let module = self.m.modules()[i].clone();
        let leaf = i + 1 == self.m.n_modules();
        let mut children = std::mem::take(&mut self.scratch[i]);
        children.clear();
        for (j, g) in module.frames().iter().enumerate() {
            let frame = prefix.compose(g);
            let (bound, estimate) = if leaf {
                // Exactly as the answer is measured (forward, then D).
                let d = self.metric.distance(&frame, &self.target);
                (d, d)
            } else {
                self.bound(i + 1, &frame)
            };
            children.push(Child { j, frame, bound, estimate });
        }
        self.nodes += children.len() as u64;
        if !leaf {
            // Stable: equal estimates keep scan order.
            children.sort_by(|a, b| a.estimate.total_cmp(&b.estimate));
        }
        for child in &children {
            if child.bound > self.best.threshold() {
                continue;
            }
            // The modules before i were checked on the way down.
            let (bases, config) = (&self.bases, &self.config);
            if self.avoid.module_collides(self.m, i, child.j, prefix, |k| (bases[k], config[k])) {
                continue;
            }
            self.config[i] = child.j;
            if leaf {
                self.best.offer(&self.config, child.bound);
            } else {
                self.visit(i + 1, &child.frame)?;
            }
        }
        self.scratch[i] = children;
        Ok(())
    }
}

/// The number of configurations of a manipulator, if at most `limit`.
fn configuration_count<const D: usize>(m: &Manipulator<D>, limit: u64) -> Option<u64> {
    m.modules().iter().try_fold(1u64, |a, module| a.checked_mul(module.n_configs() as u64).filter(|&t| t <= limit))
}

/// Checks that `m` is within the method's size limit (before any work).
pub fn check_size<const D: usize>(m: &Manipulator<D>) -> Result<()> {
    if configuration_count(m, MAX_CONFIGURATIONS).is_none() {
        let counts: Vec<String> = m.modules().iter().map(|x| x.n_configs().to_string()).collect();
        return Err(invalid!(
            "method \"exhaustive\" is limited to MAX_CONFIGURATIONS = {MAX_CONFIGURATIONS} configurations \
             (the product of the modules' configuration counts); this manipulator has {} = {}",
            counts.join("·"),
            crate::module::exact_product(m.modules().iter().map(|x| x.n_configs() as u64))
        ));
    }
    Ok(())
}

/// The first configuration in scan order (mixed radix over the modules,
/// module 0 most significant) whose D is within [`TIE`] of the least D of
/// the collision-free configurations, or None when there are none.
fn optimum<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    metric: Metric,
    nodes: &mut u64,
) -> Result<Option<Vec<usize>>> {
    let n = m.n_modules();
    let mut search = BranchAndBound {
        m,
        target: *target,
        metric,
        avoid: *avoid,
        env: envelopes(m),
        config: vec![0; n],
        bases: vec![Frame::identity(); n],
        scratch: vec![Vec::new(); n],
        best: Best::new(),
        nodes: 0,
    };
    search.visit(0, &Frame::identity())?;
    *nodes += search.nodes;
    Ok(search.best.answer())
}

/// The exact method: status Ok with the optimum; status Infeasible when no
/// configuration is collision-free, the answer then being the optimum
/// when nothing is avoided. `evaluations` counts the nodes generated (a module in
/// one configuration after a prefix: one composition and one bound); the
/// trace is empty (there are no steps of the paper's loop).
pub fn exhaustive<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    avoid: &Avoid<'_, D, O>,
    metric: Metric,
) -> Result<Outcome> {
    check_size(m)?;
    let mut nodes = 0;
    let (config, status) = match optimum(m, target, avoid, metric, &mut nodes)? {
        Some(config) => (config, Status::Ok),
        None => {
            // Avoiding nothing, every configuration is free, so there is an optimum.
            let nothing = Avoid::<D, O>::new(None, false);
            let free = optimum(m, target, &nothing, metric, &mut nodes)?.expect("an unobstructed optimum");
            (free, Status::Infeasible)
        }
    };
    Ok(Outcome { config, status, loops: 0, evaluations: nodes, trace: Trace::default(), warnings: Vec::new() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::module::Module;
    use crate::rng::SplitMix64;
    use crate::targets::real_targets;
    use std::sync::Arc;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];
    const S3: [f64; 3] = [1.0 / 20.0, 1.25 / 20.0, 1.5 / 20.0];

    /// Every configuration in scan order, the least D of the free ones kept
    /// by the rule of [`optimum`].
    fn brute_force<const D: usize>(
        m: &Manipulator<D>,
        t: &Frame<D>,
        o: Option<&ObstacleGrid<D>>,
        itself: bool,
    ) -> Option<Vec<usize>> {
        let metric = m.metric(0.1);
        let counts: Vec<usize> = m.modules().iter().map(|x| x.n_configs()).collect();
        let total: usize = counts.iter().product();
        let all: Vec<(Vec<usize>, f64)> = (0..total)
            .map(|mut k| {
                let mut c = vec![0; counts.len()];
                for (slot, &n) in c.iter_mut().zip(&counts).rev() {
                    *slot = k % n;
                    k /= n;
                }
                c
            })
            .filter(|c| o.is_none_or(|g| g.first_collision(m, c).is_none()))
            .filter(|c| !itself || m.self_collisions(c).unwrap().is_empty())
            .map(|c| {
                let d = metric.distance(&m.forward(&c), t);
                (c, d)
            })
            .collect();
        let least = all.iter().map(|(_, d)| *d).fold(f64::INFINITY, f64::min);
        all.into_iter().find(|(_, d)| *d <= least + TIE).map(|(c, _)| c)
    }

    fn random_grid<const D: usize>(n: usize, h: f64, density: f64, rng: &mut SplitMix64) -> ObstacleGrid<D> {
        let cells = n.pow(D as u32);
        let occ = (0..cells).map(|_| (rng.below(1_000_000) as f64) < density * 1e6).collect();
        ObstacleGrid::new(occ, n, h).unwrap()
    }

    fn dissimilar_2d() -> Manipulator<2> {
        let a = Arc::new(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap());
        let b = Arc::new(Module::vgt(1.2 / 20.0, &S3, &S, &S3).unwrap());
        Manipulator::new(vec![a.clone(), b, a.clone(), a]).unwrap()
    }

    fn rps(n: usize) -> Manipulator<3> {
        Manipulator::repeat(Module::rps(1.0 / 20.0, 1.0 / 20.0, [&S, &S, &S]).unwrap(), n).unwrap()
    }

    /// Checks exhaustive against brute force on random targets in each
    /// field; returns how many problems had a free optimum and how many none.
    fn agrees<const D: usize>(
        m: &Manipulator<D>,
        grids: &[Option<ObstacleGrid<D>>],
        seed: u64,
        itself: bool,
    ) -> (usize, usize) {
        let mut rng = SplitMix64::new(seed);
        let mut seen = (0, 0);
        for g in grids {
            for _ in 0..6 {
                // Random frames near the workspace: real targets moved a little.
                let (mut t, _) = real_targets(m, None::<&ObstacleGrid<D>>, 1, rng.next_u64()).unwrap().remove(0);
                t.b += Vector::<D>::from_fn(|_, _| (rng.below(2001) as f64 / 1000.0 - 1.0) * 0.05);
                let want = brute_force(m, &t, g.as_ref(), itself);
                let got = exhaustive(m, &t, &Avoid::new(g.as_ref(), itself), m.metric(0.1)).unwrap();
                match want {
                    Some(c) => {
                        assert_eq!((got.config, got.status), (c, Status::Ok));
                        seen.0 += 1;
                    }
                    None => {
                        assert_eq!(got.status, Status::Infeasible);
                        seen.1 += 1;
                    }
                }
            }
        }
        seen
    }

    #[test]
    fn equals_brute_force_2d_and_3d() {
        let mut rng = SplitMix64::new(5);
        let m = dissimilar_2d();
        let h = m.l_max();
        let grids: Vec<_> = [None]
            .into_iter()
            .chain((0..4).map(|k| Some(random_grid::<2>(16, h, 0.015 * (k + 1) as f64, &mut rng))))
            .collect();
        let (free, none) = agrees(&m, &grids, 1, false);
        assert!(free >= 20 && none >= 1, "{free} problems with a free optimum, {none} without");
        let m = rps(3);
        let h = m.l_max();
        let grids: Vec<_> = [None]
            .into_iter()
            .chain((0..3).map(|k| Some(random_grid::<3>(8, h, [0.01, 0.03, 0.1][k], &mut rng))))
            .collect();
        let (free, none) = agrees(&m, &grids, 2, false);
        assert!(free >= 15 && none >= 1, "{free} problems with a free optimum, {none} without");
    }

    /// A planar snake: a link of 0.05 turning by one of five angles, its
    /// body the segment from its base to its tip. Six of them curl onto
    /// themselves often.
    fn snake(n: usize) -> Manipulator<2> {
        let (frames, corners) = [-1.6f64, -0.8, 0.0, 0.8, 1.6]
            .iter()
            .map(|&q| {
                let tip = Vector::<2>::new(-0.05 * q.sin(), 0.05 * q.cos());
                let r = crate::frame::Rot::<2>::new(q.cos(), -q.sin(), q.sin(), q.cos());
                (Frame { r, b: tip }, vec![Vector::<2>::zeros(), tip])
            })
            .unzip();
        Manipulator::repeat(Module::from_table(frames, corners).unwrap(), n).unwrap()
    }

    #[test]
    fn equals_brute_force_with_self_collision() {
        let m = snake(6);
        let mut rng = SplitMix64::new(8);
        let grids = [None, Some(random_grid::<2>(16, m.l_max(), 0.03, &mut rng))];
        let (free, _) = agrees(&m, &grids, 3, true);
        assert!(free >= 10);
        // The answers differ from those that ignore the chain itself somewhere.
        let mut differ = 0;
        for seed in 0..40 {
            let (t, _) = real_targets(&m, None::<&ObstacleGrid<2>>, 1, seed).unwrap().remove(0);
            let with = exhaustive(&m, &t, &Avoid::new(None::<&ObstacleGrid<2>>, true), m.metric(0.1)).unwrap();
            let without = exhaustive(&m, &t, &Avoid::new(None::<&ObstacleGrid<2>>, false), m.metric(0.1)).unwrap();
            assert!(m.self_collisions(&with.config).unwrap().is_empty());
            differ += usize::from(with.config != without.config);
        }
        assert!(differ > 0, "self-collision never mattered");
    }

    #[test]
    fn envelopes_hold_every_suffix() {
        let m = dissimilar_2d();
        let env = envelopes(&m);
        let mut rng = SplitMix64::new(3);
        for _ in 0..500 {
            let c: Vec<usize> = m.modules().iter().map(|x| rng.below(x.n_configs())).collect();
            for (i, e) in env.iter().enumerate().take(m.n_modules()) {
                let t = (i..m.n_modules()).fold(Frame::identity(), |g, k| g.compose(m.modules()[k].frame(c[k])));
                assert!((t.b - e.center).norm() <= e.radius + 1e-12);
                assert!(rotation_angle(&t.r) <= e.angle + 1e-12);
            }
        }
    }

    #[test]
    fn a_blocked_base_is_infeasible() {
        let m = rps(3);
        let grid = ObstacleGrid::<3>::new(vec![true; 8 * 8 * 8], 8, m.l_max()).unwrap();
        let t = m.forward(&[1, 2, 3]);
        let out = exhaustive(&m, &t, &Avoid::new(Some(&grid), true), m.metric(0.1)).unwrap();
        assert_eq!(out.status, Status::Infeasible);
        assert_eq!(out.config, brute_force(&m, &t, None, false).unwrap());
    }

    #[test]
    fn the_size_limit_is_refused() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 9).unwrap();
        let nothing = Avoid::new(None::<&ObstacleGrid<2>>, false);
        let err = exhaustive(&m, &m.forward(&[0; 9]), &nothing, m.metric(0.1)).unwrap_err();
        assert!(err.to_string().contains("MAX_CONFIGURATIONS"), "{err}");
    }
}
