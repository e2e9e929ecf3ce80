//! The search every method of the paper is built on [2.2.1], [3.2 A.4]:
//! the state of a partly decided chain, and the re-choice of a set of
//! pending modules (one, a pair, or k) with the others held, decided or
//! estimated by their mean frames. The methods that order these searches are
//! in [`ik`] (inverse kinematics) and [`escaping`].

mod escaping;
mod ik;

use std::ops::Range;

use crate::error::{invalid, Result};
use crate::frame::{Frame, Metric};
use crate::least::Least;
use crate::manipulator::{finish_estimate, Manipulator, MeanMode};

/// The most candidates one pending-set search may scan (the product of the
/// pending modules' configuration counts): 2^26, about a second of work.
pub const MAX_SET_CANDIDATES: usize = 1 << 26;

/// The state of a solve: which modules are decided and in which
/// configuration, and what they are steered towards.
pub struct Search<'a, const D: usize> {
    /// The manipulator.
    pub m: &'a Manipulator<D>,
    /// The target frame the searches steer to.
    pub target: Frame<D>,
    /// The normalised distance D.
    pub metric: Metric,
    /// How undecided modules are estimated.
    pub mean: MeanMode,
    /// Per module: its configuration once decided, None while undecided.
    pub state: Vec<Option<usize>>,
    /// Scratch for the suffix products `g_k ∘ S` of a pair search.
    suffixes: Vec<Frame<D>>,
    /// Candidate end frames evaluated so far (every search counts its scan).
    pub evaluations: u64,
}

impl<'a, const D: usize> Search<'a, D> {
    /// A search with every module undecided.
    pub fn new(m: &'a Manipulator<D>, target: Frame<D>, metric: Metric, mean: MeanMode) -> Self {
        Search { m, target, metric, mean, state: vec![None; m.n_modules()], suffixes: Vec::new(), evaluations: 0 }
    }

    /// The configuration once every module is decided.
    pub fn config(&self) -> Vec<usize> {
        self.state.iter().map(|s| s.expect("every module is decided")).collect()
    }

    /// Decides every module: module i in configuration `config[i]`.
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

    /// Offers the candidate end frame `head ∘ tail` to `best`. Its position
    /// is formed first: D is at least its position part, in floating point
    /// too (adding the non-negative rotation part cannot round below it), so
    /// a candidate whose position part already misses `best`'s bar could not
    /// win and its rotation (the product, the angle, a projection) is never
    /// computed. The winner is the one the full scan picks.
    #[inline]
    fn offer<T: Copy>(
        &self,
        best: &mut Least<T>,
        item: T,
        head: &Frame<D>,
        tail: &Frame<D>,
        estimated: bool,
    ) -> Result<()> {
        let b = head.apply(&tail.b);
        if let Some(bar) = best.bar() {
            if !(self.metric.position_part(&b, &self.target.b) < bar) {
                return Ok(());
            }
        }
        best.offer(item, self.distance(Frame { r: head.r * tail.r, b }, estimated)?);
        Ok(())
    }

    /// Re-chooses module `i` alone, the others held.
    pub fn search_single(&mut self, i: usize) -> Result<()> {
        // The products cost O(N) a call, O(N²) a sweep: long chains need Ctrl-C here.
        crate::interrupt::check()?;
        let n = self.m.n_modules();
        let (prefix, suffix) = (self.product(0..i), self.product(i + 1..n));
        let estimated = self.undecided_besides(&[i]);
        let module = &self.m.modules()[i];
        self.evaluations += module.n_configs() as u64;
        let mut best = Least::default();
        for j in 0..module.n_configs() {
            self.offer(&mut best, j, &prefix.compose(module.frame(j)), &suffix, estimated)?;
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
        self.evaluations += (first.n_configs() * second.n_configs()) as u64;
        let mut best = Least::default();
        for j in 0..first.n_configs() {
            crate::interrupt::check()?;
            let head = prefix.compose(first.frame(j)).compose(&middle);
            for (k, tail) in suffixes.iter().enumerate() {
                self.offer(&mut best, (j, k), &head, tail, estimated)?;
            }
        }
        self.suffixes = suffixes;
        let (j, k) = best.item();
        self.state[i1] = Some(j);
        self.state[i2] = Some(k);
        Ok(())
    }

    /// Re-chooses a set of pending modules (ascending, distinct) jointly:
    /// every combination of their configurations, the first module's
    /// outermost. The chain `P ∘ g_a ∘ M_1 ∘ g_b ∘ … ∘ g_z ∘ S` keeps one
    /// partial product per pending module, so moving the odometer recomposes
    /// only the products after the module that changed. One and two modules
    /// use the single and pair searches (the same scan order).
    pub fn search_set(&mut self, pending: &[usize]) -> Result<()> {
        debug_assert!(pending.windows(2).all(|w| w[0] < w[1]));
        match *pending {
            [] => return Ok(()),
            [i] => return self.search_single(i),
            [i1, i2] => return self.search_pair(i1, i2),
            _ => {}
        }
        let modules = self.m.modules();
        let counts: Vec<usize> = pending.iter().map(|&i| modules[i].n_configs()).collect();
        let total = counts.iter().try_fold(1usize, |a, &c| a.checked_mul(c).filter(|&t| t <= MAX_SET_CANDIDATES));
        let Some(total) = total else {
            return Err(invalid!(
                "a search over modules {pending:?} would scan more than {MAX_SET_CANDIDATES} combinations; choose a smaller k"
            ));
        };
        let k = pending.len();
        // gaps[t]: the product of the held modules just before pending[t].
        let mut gaps = Vec::with_capacity(k);
        let mut lo = 0;
        for &p in pending {
            gaps.push(self.product(lo..p));
            lo = p + 1;
        }
        let suffix = self.product(lo..self.m.n_modules());
        let last = &modules[pending[k - 1]];
        let tails: Vec<Frame<D>> = last.frames().iter().map(|g| g.compose(&suffix)).collect();
        let estimated = self.undecided_besides(pending);
        // heads[t]: the chain up to pending[t]'s base, for the digits before t.
        let mut digits = vec![0usize; k - 1];
        let mut heads = vec![gaps[0]; k];
        let mut from = 1;
        let mut best = Least::default();
        let mut linear = 0usize;
        self.evaluations += total as u64;
        loop {
            crate::interrupt::check()?;
            for t in from..k {
                heads[t] = heads[t - 1].compose(modules[pending[t - 1]].frame(digits[t - 1])).compose(&gaps[t]);
            }
            for tail in &tails {
                self.offer(&mut best, linear, &heads[k - 1], tail, estimated)?;
                linear += 1;
            }
            // The odometer over the first k-1 digits, the last fastest.
            let mut t = k - 1;
            loop {
                if t == 0 {
                    let mut rest = best.item();
                    for (&i, &c) in pending.iter().zip(&counts).rev() {
                        self.state[i] = Some(rest % c);
                        rest /= c;
                    }
                    return Ok(());
                }
                t -= 1;
                digits[t] += 1;
                if digits[t] < counts[t] {
                    break;
                }
                digits[t] = 0;
            }
            from = t + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::module::Module;
    use proptest::prelude::*;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn chains() -> (Manipulator<2>, Manipulator<3>) {
        (
            Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 6).unwrap(),
            Manipulator::repeat(Module::rps(1.0 / 20.0, 1.0 / 20.0, [&S, &S, &S]).unwrap(), 6).unwrap(),
        )
    }

    /// The searches without the position-part shortcut: every candidate's
    /// frame composed in full and its D computed (single and pair exactly
    /// as before the shortcut; larger sets as plain products, which round
    /// differently only far below the tie margin).
    fn full_scan<const D: usize>(s: &Search<'_, D>, pending: &[usize]) -> Vec<usize> {
        let n = s.m.n_modules();
        let estimated = s.undecided_besides(pending);
        let modules = s.m.modules();
        match *pending {
            [i] => {
                let (prefix, suffix) = (s.product(0..i), s.product(i + 1..n));
                let mut best = Least::default();
                for j in 0..modules[i].n_configs() {
                    let g = prefix.compose(modules[i].frame(j)).compose(&suffix);
                    best.offer(j, s.distance(g, estimated).unwrap());
                }
                vec![best.item()]
            }
            [i1, i2] => {
                let (prefix, middle, suffix) = (s.product(0..i1), s.product(i1 + 1..i2), s.product(i2 + 1..n));
                let tails: Vec<Frame<D>> = modules[i2].frames().iter().map(|g| g.compose(&suffix)).collect();
                let mut best = Least::default();
                for j in 0..modules[i1].n_configs() {
                    let head = prefix.compose(modules[i1].frame(j)).compose(&middle);
                    for (k, tail) in tails.iter().enumerate() {
                        best.offer((j, k), s.distance(head.compose(tail), estimated).unwrap());
                    }
                }
                let (j, k) = best.item();
                vec![j, k]
            }
            _ => {
                // Every combination, the first module outermost, each end
                // frame as the plain product of the chain's factors.
                let counts: Vec<usize> = pending.iter().map(|&i| modules[i].n_configs()).collect();
                let total: usize = counts.iter().product();
                let mut trial = Search::new(s.m, s.target, s.metric, s.mean);
                trial.state = s.state.clone();
                let mut best = Least::default();
                for linear in 0..total {
                    let mut rest = linear;
                    for (&i, &c) in pending.iter().zip(&counts).rev() {
                        trial.state[i] = Some(rest % c);
                        rest /= c;
                    }
                    best.offer(linear, trial.distance(trial.product(0..n), estimated).unwrap());
                }
                let mut rest = best.item();
                let mut chosen = vec![0; pending.len()];
                for (t, &c) in counts.iter().enumerate().rev() {
                    chosen[t] = rest % c;
                    rest /= c;
                }
                chosen
            }
        }
    }

    fn check<const D: usize>(m: &Manipulator<D>, target: &[usize], held: &[Option<usize>], pending: &[usize], l: f64) {
        for mean in [MeanMode::ModuleMeans, MeanMode::WorkspaceMean] {
            let mut s = Search::new(m, m.forward(target), m.metric(l), mean);
            s.state = held.to_vec();
            let expected = full_scan(&s, pending);
            s.search_set(pending).unwrap();
            let chosen: Vec<usize> = pending.iter().map(|&i| s.state[i].unwrap()).collect();
            assert_eq!(chosen, expected, "{D}D, {mean:?}, pending {pending:?}, held {held:?}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        /// Skipping candidates whose position part misses the bar picks the
        /// winner of the full scan (one, two or three pending modules), in
        /// 2D and 3D, with either estimate.
        #[test]
        fn the_shortcut_picks_the_full_scans_winner(
            target in proptest::collection::vec(0usize..8, 6),
            held in proptest::collection::vec(proptest::option::of(0usize..8), 6),
            a in 0usize..6,
            b in 0usize..6,
            c in proptest::option::of(0usize..6),
            l in prop_oneof![Just(0.0), Just(0.1), 0.0f64..2.0],
        ) {
            let (vgt, rps) = chains();
            let mut pending: Vec<usize> = [Some(a), Some(b), c].into_iter().flatten().collect();
            pending.sort_unstable();
            pending.dedup();
            let mut held = held;
            for &i in &pending {
                held[i] = None;
            }
            check(&vgt, &target, &held, &pending, l);
            check(&rps, &target, &held, &pending, l);
        }
    }
}
