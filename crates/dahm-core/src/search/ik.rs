//! Inverse kinematics without obstacles [2.2.1], [3.2 A, D]: the Suthakorn
//! method, the two-by-two searching method, iterations, and their
//! generalisation to k pending modules, each an order of pending-set
//! searches.

use crate::error::Result;
use crate::rng::SplitMix64;

use super::Search;

impl<const D: usize> Search<'_, D> {
    /// The multi-module search: the two-by-two method with `k` pending
    /// modules per search. The shuffled order is cut into sets of k; when k
    /// does not divide N, the r left over are completed by k - r modules
    /// drawn from the rest. k = 2 is the two-by-two method, draw for draw.
    pub fn multi_module(&mut self, rng: &mut SplitMix64, k: usize) -> Result<()> {
        let n = self.m.n_modules();
        if k == 2 || n == 1 {
            return self.two_by_two(rng);
        }
        let mut order: Vec<usize> = (0..n).collect();
        rng.shuffle(&mut order);
        for chunk in order.chunks_exact(k) {
            self.search_set(&sorted(chunk))?;
        }
        let r = n % k;
        if r > 0 {
            let mut set = order[n - r..].to_vec();
            let mut pool = order[..n - r].to_vec();
            for _ in r..k {
                set.push(pool.swap_remove(rng.below(pool.len())));
            }
            self.search_set(&sorted(&set))?;
        }
        Ok(())
    }

    /// `count` iterations with `k` pending modules drawn among `lo..N`; with
    /// fewer than k modules there, all of them at once, without draws.
    /// k = 2 is [`Search::iterate`], draw for draw.
    pub fn iterate_sets(&mut self, rng: &mut SplitMix64, lo: usize, count: usize, k: usize) -> Result<()> {
        let n = self.m.n_modules();
        if k == 2 {
            return self.iterate(rng, lo, count);
        }
        let available = n.saturating_sub(lo);
        for _ in 0..count {
            if available == 0 {
                return Ok(());
            }
            if available < k {
                self.search_set(&(lo..n).collect::<Vec<_>>())?;
            } else {
                self.search_set(&rng.random_set(lo, n, k))?;
            }
        }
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

fn sorted(items: &[usize]) -> Vec<usize> {
    let mut v = items.to_vec();
    v.sort_unstable();
    v
}
