//! One swept test (docs/algorithm.md §17.3). [0, 1] is halved into dyadic
//! pieces until, on each, the bound on how far any point of a moving module
//! can be from where it is at the piece's midpoint (§17.2: the switching
//! modules' own motion, carried up the chain by their end frames) is at
//! most the margin δ; each midpoint is then tested with the areas or bodies
//! grown by that bound. Each piece's bound is first predicted from the chain
//! at s = 0 and 1 (no placement is spent on pieces that are plainly too
//! long), then computed exactly at its midpoint.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::frame::{Frame, Vector};
use crate::geometry::Outline;
use crate::manipulator::Manipulator;
use crate::obstacle::{Avoid, Growth, Met, Obstacles};
use crate::plan::cache::{Sample, Switch, KEPT_LEVEL};
use crate::plan::twist::inverse;
use crate::plan::verdict::{Blocked, Sweep};

/// Halvings of [0, 1] before the bound is declared unable to fall below
/// the margin (pieces of 2^-30).
const MAX_LEVEL: u32 = 30;

/// Rounding in placing the chain, covered: this fraction of the reach is
/// added to every growth.
const SLACK: f64 = 1e-10;

/// A switching module of a step.
pub(crate) struct Mover<const D: usize> {
    pub module: usize,
    /// Its switch is read from the higher state to the lower.
    pub reversed: bool,
    pub switch: Arc<Switch<D>>,
}

impl<const D: usize> Mover<D> {
    /// The switch's own parameter at the step's `s`.
    fn own(&self, s: f64) -> f64 {
        if self.reversed {
            1.0 - s
        } else {
            s
        }
    }
}

/// How far a mover can be, within the current piece, from its pose at the
/// piece's midpoint: its end origin, its end frame (as the chord `2 sin(φ/2)`
/// of its turn φ, what a point at distance 1 moves), its corners.
#[derive(Debug, Clone, Copy, Default)]
struct Reach {
    origin: f64,
    chord: f64,
    corners: f64,
}

/// One swept test: the step, its scratch space and what it found.
pub(crate) struct Run<'a, 'o, const D: usize, O: ?Sized> {
    m: &'a Manipulator<D>,
    avoid: &'a Avoid<'o, D, O>,
    config: &'a [usize],
    movers: Vec<Mover<D>>,
    /// Per module, its index among the movers.
    mover_of: Vec<Option<usize>>,
    first: usize,
    margin: f64,
    slack: f64,
    /// The least clearance so far (starts at the cap).
    clearance: f64,
    tested: usize,
    reach: Vec<Reach>,
    /// Per module and mover below it, `max` over s = 0 and 1 of the lever
    /// `|C_m - O_p| + R_m` (for predicting a piece's bound).
    levers: Vec<f64>,
    // The chain at the current instant.
    samples: Vec<Arc<Sample<D>>>,
    frames: Vec<Frame<D>>,
    centres: Vec<Vector<D>>,
    radii: Vec<f64>,
    growth: Vec<Growth>,
    /// Per module m and mover p below it: how far p's motion can carry m's points.
    terms: Vec<f64>,
}

impl<'a, 'o, const D: usize, O: Obstacles<D> + ?Sized> Run<'a, 'o, D, O> {
    pub(crate) fn new(
        m: &'a Manipulator<D>,
        avoid: &'a Avoid<'o, D, O>,
        config: &'a [usize],
        switches: &[(usize, usize)],
        movers: Vec<Mover<D>>,
        margin: f64,
        cap: f64,
    ) -> Self {
        let n = m.n_modules();
        let p = movers.len();
        let mut mover_of = vec![None; n];
        for (k, mv) in movers.iter().enumerate() {
            mover_of[mv.module] = Some(k);
        }
        let first = movers[0].module;
        let mut end = config.to_vec();
        for &(i, j) in switches {
            end[i] = j;
        }
        // The chain at both ends, for the levers that predict each piece's bound.
        let mut levers = vec![0.0f64; n * p];
        for c in [config, end.as_slice()] {
            let frames = m.module_frames(c);
            for i in first..n {
                let module = &m.modules()[i];
                let centre = frames[i].apply(&module.centers()[c[i]]);
                for (q, mv) in movers.iter().enumerate().take_while(|(_, mv)| mv.module < i) {
                    let lever = (centre - frames[mv.module + 1].b).norm() + module.radii()[c[i]];
                    levers[i * p + q] = levers[i * p + q].max(lever);
                }
            }
        }
        let frames = m.module_frames(config);
        let centres = (0..n).map(|i| frames[i].apply(&m.modules()[i].centers()[config[i]])).collect();
        let radii = (0..n).map(|i| m.modules()[i].radii()[config[i]]).collect();
        let samples = Vec::with_capacity(p);
        Run {
            m,
            avoid,
            config,
            movers,
            mover_of,
            first,
            margin,
            slack: SLACK * m.reach(),
            clearance: cap,
            tested: 1,
            reach: vec![Reach::default(); p],
            levers,
            samples,
            frames,
            centres,
            radii,
            growth: vec![Growth::default(); n],
            terms: vec![0.0; n * p],
        }
    }

    /// Sweeps the step (its start is free).
    pub(crate) fn sweep(mut self) -> Result<Sweep> {
        let mut pieces = vec![(0u32, 0u64)];
        while let Some((level, k)) = pieces.pop() {
            crate::interrupt::check()?;
            let width = 0.5f64.powi(level as i32);
            let (s0, s1) = (k as f64 * width, (k + 1) as f64 * width);
            let s = 0.5 * (s0 + s1);
            self.reach_over(s, s0, s1);
            let can_split = level < MAX_LEVEL;
            if can_split && !(self.predicted() <= self.margin) {
                pieces.extend([(level + 1, 2 * k + 1), (level + 1, 2 * k)]);
                continue;
            }
            self.place(s, level)?;
            if !(self.bound() <= self.margin) {
                if can_split {
                    pieces.extend([(level + 1, 2 * k + 1), (level + 1, 2 * k)]);
                    continue;
                }
                return Err(Error::Infeasible(format!(
                    "the motion bound near s = {s} does not fall below the margin {} (a margin too small for the chain?)",
                    self.margin
                )));
            }
            self.tested += 1;
            match self.test(s) {
                Ok(clearance) => self.clearance = clearance,
                Err(blocked) => {
                    return Ok(Sweep {
                        blocked: Some(blocked),
                        samples: self.tested,
                        clearance: 0.0,
                        margin: self.margin,
                    })
                }
            }
        }
        Ok(Sweep { blocked: None, samples: self.tested, clearance: self.clearance, margin: self.margin })
    }

    /// Each mover's reach over `[s0, s1]` from `s`.
    pub(crate) fn reach_over(&mut self, s: f64, s0: f64, s1: f64) {
        for (mv, reach) in self.movers.iter().zip(self.reach.iter_mut()) {
            // Movers are made only from possible switches; were one not, no
            // piece of it could be accepted.
            let Ok(profile) = &mv.switch.profile else {
                *reach = Reach { origin: f64::INFINITY, chord: 2.0, corners: f64::INFINITY };
                continue;
            };
            let motion = if mv.reversed {
                profile.reach_from(1.0 - s, 1.0 - s1, 1.0 - s0)
            } else {
                profile.reach_from(s, s0, s1)
            };
            let chord = 2.0 * (0.5 * motion.angle.min(std::f64::consts::PI)).sin();
            *reach = Reach { origin: motion.origin, chord, corners: motion.corners };
        }
    }

    /// A mover's own growth: the sphere's (its centre b/2 and radius) and
    /// its points'.
    fn own(&self, m: usize) -> (f64, f64) {
        self.mover_of[m].map_or((0.0, 0.0), |p| {
            let r = &self.reach[p];
            (r.origin + r.corners, r.corners)
        })
    }

    /// The piece's bound predicted from the levers at both ends of the step.
    fn predicted(&self) -> f64 {
        let p = self.movers.len();
        let mut worst = 0.0f64;
        for m in self.first..self.m.n_modules() {
            let (sphere, points) = self.own(m);
            let carried: f64 = (0..p)
                .take_while(|&q| self.movers[q].module < m)
                .map(|q| self.reach[q].origin + self.reach[q].chord * self.levers[m * p + q])
                .sum();
            worst = worst.max(sphere.max(points) + carried);
        }
        worst
    }

    /// Places the chain at `s`: the movers' poses, every module's frame and sphere.
    pub(crate) fn place(&mut self, s: f64, level: u32) -> Result<()> {
        self.samples.clear();
        for mv in &self.movers {
            let module = &self.m.modules()[mv.module];
            self.samples.push(mv.switch.sample(module, mv.own(s), level <= KEPT_LEVEL)?);
        }
        let modules = self.m.modules();
        for (i, module) in modules.iter().enumerate().skip(self.first) {
            let (frame, centre, radius) = match self.mover_of[i] {
                Some(p) => {
                    let sample = &self.samples[p];
                    let outline = sample.outline();
                    (sample.frame, *outline.centre(), outline.radius())
                }
                None => {
                    let j = self.config[i];
                    (*module.frame(j), module.centers()[j], module.radii()[j])
                }
            };
            self.centres[i] = self.frames[i].apply(&centre);
            self.radii[i] = radius;
            self.frames[i + 1] = self.frames[i].compose(&frame);
        }
        Ok(())
    }

    /// Each moving module's growth at the placed instant (and the terms of
    /// the pairs' bounds); returns the largest.
    pub(crate) fn bound(&mut self) -> f64 {
        let p = self.movers.len();
        let mut worst = 0.0f64;
        for m in self.first..self.m.n_modules() {
            let (mut sphere, mut points) = self.own(m);
            for (q, mv) in self.movers.iter().enumerate().take_while(|(_, mv)| mv.module < m) {
                let r = &self.reach[q];
                let lever = (self.centres[m] - self.frames[mv.module + 1].b).norm();
                let term = r.origin + r.chord * (lever + self.radii[m]);
                sphere += r.origin + r.chord * lever;
                points += term;
                self.terms[m * p + q] = term;
            }
            self.growth[m] = Growth { sphere, points };
            worst = worst.max(sphere.max(points));
        }
        worst
    }

    /// Each module's growth at the placed instant (see [`Run::bound`]).
    #[cfg(test)]
    pub(crate) fn growths(self) -> Vec<Growth> {
        self.growth
    }

    /// Module `m`'s shape at the placed instant.
    fn outline(&self, m: usize) -> Outline<'_, D> {
        match self.mover_of[m] {
            Some(p) => self.samples[p].outline(),
            None => self.m.modules()[m].outline(self.config[m]),
        }
    }

    /// Tests the placed instant with every moving module grown by its
    /// bound: the least clearance so far, or the first module that fails.
    fn test(&self, s: f64) -> std::result::Result<f64, Blocked> {
        let chain = &self.m;
        let (n, p, gap) = (chain.n_modules(), self.movers.len(), chain.self_gap());
        let blocked = |module, met, certain| Blocked::Collides { s, module, met, certain };
        let mut clearance = self.clearance;
        let mut top = 0; // the last mover at or below the module tested
        for m in self.first..n {
            while top + 1 < p && self.movers[top + 1].module <= m {
                top += 1;
            }
            let outline = self.outline(m);
            if let Some(o) = self.avoid.obstacles {
                let g =
                    Growth { sphere: self.growth[m].sphere + self.slack, points: self.growth[m].points + self.slack };
                match o.clearance(&self.frames[m], &outline, &g, clearance) {
                    Some(c) => clearance = clearance.min(c),
                    None => {
                        let certain = o.clearance(&self.frames[m], &outline, &Growth::default(), 0.0).is_none();
                        return Err(blocked(m, Met::Obstacle, certain));
                    }
                }
            }
            if !self.avoid.itself || m < gap {
                continue;
            }
            // Pairs (k, m) whose relative pose changes: a mover in [k, m].
            let last = (m - gap).min(self.movers[top].module);
            let own_m = self.mover_of[m].map_or(0.0, |q| self.reach[q].corners);
            let mut from = 0; // the first mover at or above k
            for k in 0..=last {
                while self.movers[from].module < k {
                    from += 1;
                }
                let carried: f64 =
                    (from..p).take_while(|&q| self.movers[q].module < m).map(|q| self.terms[m * p + q]).sum();
                let own_k = self.mover_of[k].map_or(0.0, |q| self.reach[q].corners);
                let mu = own_k + carried + own_m + self.slack;
                let reach = self.radii[k] + self.radii[m] + mu + clearance;
                if (self.centres[k] - self.centres[m]).norm_squared() > reach * reach {
                    continue;
                }
                let (bk, jk) = self.outline(k).bodies();
                let (bm, jm) = outline.bodies();
                let relative = inverse(&self.frames[k]).compose(&self.frames[m]);
                let d = bk.distance(jk, bm, jm, &relative);
                if !(d > mu) {
                    return Err(blocked(m, Met::Module(k), bk.meet(jk, bm, jm, &relative)));
                }
                clearance = clearance.min(d - mu);
            }
        }
        Ok(clearance)
    }
}
