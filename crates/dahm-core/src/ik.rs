//! Inverse kinematics without obstacles [2.2.1], [3.2 A, D]: the Suthakorn
//! method, the two-by-two searching method and iterations, all built on one
//! search that re-chooses one or two modules with the others held fixed.

use std::ops::Range;

use crate::error::Result;
use crate::frame::{Frame, Metric};
use crate::manipulator::{finish_estimate, Manipulator, MeanMode};
use crate::rng::SplitMix64;

/// Candidates whose values differ by at most this are ties (SPEC 6).
pub const TIE: f64 = 1e-12;

/// The least value seen in scan order: the first candidate is the incumbent
/// and a later one wins only if lower by more than [`TIE`], so float noise
/// never decides a tie.
#[derive(Debug, Clone, Copy, Default)]
pub struct Least<T>(Option<(T, f64)>);

impl<T: Copy> Least<T> {
    #[inline]
    pub fn offer(&mut self, item: T, value: f64) {
        match self.0 {
            Some((_, incumbent)) if !(value < incumbent - TIE) => {}
            _ => self.0 = Some((item, value)),
        }
    }
    /// The winner; every search offers at least one candidate.
    pub fn item(&self) -> T {
        self.0.expect("a search offers at least one candidate").0
    }
}

/// The state of a solve: which modules are decided and in which
/// configuration, and what they are steered towards.
pub struct Search<'a, const D: usize> {
    pub m: &'a Manipulator<D>,
    pub target: Frame<D>,
    pub metric: Metric,
    pub mean: MeanMode,
    pub state: Vec<Option<usize>>,
    /// Scratch for the suffix products `g_k ∘ S` of a pair search.
    suffixes: Vec<Frame<D>>,
}

impl<'a, const D: usize> Search<'a, D> {
    pub fn new(m: &'a Manipulator<D>, target: Frame<D>, metric: Metric, mean: MeanMode) -> Self {
        Search { m, target, metric, mean, state: vec![None; m.n_modules()], suffixes: Vec::new() }
    }

    /// The configuration once every module is decided.
    pub fn config(&self) -> Vec<usize> {
        self.state.iter().map(|s| s.expect("every module is decided")).collect()
    }

    pub fn set_config(&mut self, config: &[usize]) {
        self.state = config.iter().map(|&j| Some(j)).collect();
    }

    /// The product of the factors of modules `range` (decided or estimated).
    pub fn product(&self, range: Range<usize>) -> Frame<D> {
        range.fold(Frame::identity(), |g, i| g.compose(self.m.factor(i, self.state[i], self.mean)))
    }

    fn undecided_besides(&self, pending: &[usize]) -> bool {
        self.state.iter().enumerate().any(|(i, s)| s.is_none() && !pending.contains(&i))
    }

    /// Distance to the target of an end-frame product (projected when the
    /// workspace-mean estimate left a general matrix in it).
    #[inline]
    fn distance(&self, g: Frame<D>, estimated: bool) -> Result<f64> {
        let g = finish_estimate(g, self.mean, estimated)?;
        Ok(self.metric.distance(&g, &self.target))
    }

    /// Re-chooses module `i` alone, the others held.
    pub fn search_single(&mut self, i: usize) -> Result<()> {
        let n = self.m.n_modules();
        let (prefix, suffix) = (self.product(0..i), self.product(i + 1..n));
        let estimated = self.undecided_besides(&[i]);
        let module = &self.m.modules()[i];
        let mut best = Least::default();
        for j in 0..module.n_configs() {
            let g = prefix.compose(module.frame(j)).compose(&suffix);
            best.offer(j, self.distance(g, estimated)?);
        }
        self.state[i] = Some(best.item());
        Ok(())
    }

    /// Re-chooses the pending pair `i1 < i2` [A.4]: every (j, k), j outer.
    /// The chain is `P ∘ g_j ∘ M ∘ g_k ∘ S`; P ∘ g_j ∘ M and g_k ∘ S are
    /// formed once each, so a candidate costs one composition.
    pub fn search_pair(&mut self, i1: usize, i2: usize) -> Result<()> {
        debug_assert!(i1 < i2);
        let n = self.m.n_modules();
        let prefix = self.product(0..i1);
        let middle = self.product(i1 + 1..i2);
        let suffix = self.product(i2 + 1..n);
        let estimated = self.undecided_besides(&[i1, i2]);
        let (first, second) = (&self.m.modules()[i1], &self.m.modules()[i2]);
        let mut suffixes = std::mem::take(&mut self.suffixes);
        suffixes.clear();
        suffixes.extend(second.frames().iter().map(|g| g.compose(&suffix)));
        let mut best = Least::default();
        for j in 0..first.n_configs() {
            let head = prefix.compose(first.frame(j)).compose(&middle);
            for (k, tail) in suffixes.iter().enumerate() {
                best.offer((j, k), self.distance(head.compose(tail), estimated)?);
            }
        }
        self.suffixes = suffixes;
        let (j, k) = best.item();
        self.state[i1] = Some(j);
        self.state[i2] = Some(k);
        Ok(())
    }

    /// The Suthakorn method [14]: modules chosen one by one from the base.
    pub fn suthakorn(&mut self) -> Result<()> {
        for i in 0..self.m.n_modules() {
            self.search_single(i)?;
        }
        Ok(())
    }

    /// The two-by-two searching method [A.2–A.5].
    pub fn two_by_two(&mut self, rng: &mut SplitMix64) -> Result<()> {
        let n = self.m.n_modules();
        if n == 1 {
            return self.search_single(0);
        }
        let mut order: Vec<usize> = (0..n).collect();
        rng.shuffle(&mut order);
        for pair in order.chunks_exact(2) {
            self.search_pair(pair[0].min(pair[1]), pair[0].max(pair[1]))?;
        }
        if n % 2 == 1 {
            let (a, b) = (order[n - 1], order[rng.below(n - 1)]);
            self.search_pair(a.min(b), a.max(b))?;
        }
        Ok(())
    }

    /// `count` iterations on the decided modules `lo..N` [D.3–D.5].
    pub fn iterate(&mut self, rng: &mut SplitMix64, lo: usize, count: usize) -> Result<()> {
        let n = self.m.n_modules();
        for _ in 0..count {
            match n.saturating_sub(lo) {
                0 => return Ok(()),
                1 => self.search_single(lo)?,
                _ => {
                    let (a, b) = rng.random_pair(lo, n);
                    self.search_pair(a, b)?;
                }
            }
        }
        Ok(())
    }
}
