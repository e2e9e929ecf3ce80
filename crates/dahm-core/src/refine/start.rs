//! A collision-free start for refine when the paper method's answer
//! collides (docs/algorithm.md §11): a backtracking growth from the base,
//! steered towards the target, that ends every prefix with the nearest
//! collision-free tail of the table.

use crate::frame::Frame;
use crate::obstacle::Obstacles;
use crate::refine::chain::{Budget, Chain, Earlier};
use crate::refine::moves::{best_tail, Exhausted, Known, Scratch};
use crate::refine::tail::TailTable;
use crate::rng::SplitMix64;

/// Tails tried after each grown prefix before the growth steps back.
pub const GROW_TAIL_TRIES: usize = 64;

/// Grows modules `from..first` of `chain` (the modules before `from` kept)
/// depth first: each module reached orders its configurations by the
/// distance to the target of the chain completed with the later modules'
/// mean frames (one evaluation each) and takes the first whose own area is
/// free; a complete prefix takes the nearest collision-free tail among its
/// [`GROW_TAIL_TRIES`] nearest; a dead end steps back one module.
///
/// With `shuffle`, the growth of the real targets instead (docs/algorithm.md §8): every
/// module to the last in a random order (one evaluation per configuration),
/// no table; it finds a free configuration wherever the real targets do.
/// Returns whether a collision-free configuration was found (then in `chain`).
pub fn grow<const D: usize, O: Obstacles<D> + ?Sized>(
    chain: &mut Chain<'_, D, O>,
    table: &TailTable<D>,
    from: usize,
    budget: &mut Budget,
    mut shuffle: Option<&mut SplitMix64>,
) -> Result<bool, Exhausted> {
    let m = chain.m;
    let n = m.n_modules();
    let first = if shuffle.is_some() { n } else { table.first };
    // means[i]: the mean-frame estimate of modules i..N.
    let mut means = vec![Frame::<D>::identity(); n + 1];
    for i in (0..n).rev() {
        means[i] = m.modules()[i].mean_frame().compose(&means[i + 1]);
    }
    if chain.segment_free(0, from, &Frame::identity(), |k| chain.config[k], Earlier::Chain).is_none() {
        return Ok(false);
    }
    chain.update_from(0);
    let mut scratch = Scratch::default();
    let mut untried: Vec<Vec<usize>> = vec![Vec::new(); first.max(from)];
    let mut i = from;
    let mut reached = true;
    loop {
        if i == n {
            chain.update_from(n);
            return Ok(true);
        }
        if i == first {
            let head = chain.bases[first];
            let tries = GROW_TAIL_TRIES;
            let found = best_tail(chain, table, &mut scratch, budget, &head, f64::INFINITY, tries, Known::Chain)?;
            if let Some((index, _)) = found {
                table.decode(index, &mut chain.config[first..]);
                chain.update_from(first);
                return Ok(true);
            }
            if i == from {
                return Ok(false);
            }
            i -= 1;
            reached = false;
        }
        let module = &m.modules()[i];
        if reached {
            let count = module.n_configs();
            if !budget.spend(count as u64) {
                return Err(Exhausted);
            }
            let base = chain.bases[i];
            untried[i] = if let Some(rng) = shuffle.as_deref_mut() {
                let mut order: Vec<usize> = (0..count).collect();
                rng.shuffle(&mut order);
                order
            } else {
                let mut order: Vec<(f64, usize)> = (0..count)
                    .map(|j| {
                        (chain.metric.distance(&base.compose(module.frame(j)).compose(&means[i + 1]), &chain.target), j)
                    })
                    .collect();
                order.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
                order.into_iter().map(|(_, j)| j).collect()
            };
            // Tried from the back: the nearest (or the first drawn) last.
        }
        let base = chain.bases[i];
        let free = std::iter::from_fn(|| untried[i].pop()).find(|&j| !chain.module_collides(i, j));
        match free {
            Some(j) => {
                chain.config[i] = j;
                chain.bases[i + 1] = base.compose(module.frame(j));
                i += 1;
                reached = true;
            }
            None if i == from => return Ok(false),
            None => {
                i -= 1;
                reached = false;
            }
        }
    }
}
