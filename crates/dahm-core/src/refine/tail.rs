//! The offline table of tail end frames (docs/algorithm.md §11.2): every
//! configuration of the last t modules and the frame it spans, in a k-d tree.
//!
//! D is left-invariant, `D(P ∘ T, target) = D(T, P⁻¹ ∘ target)`, so the tail
//! a prefix P needs is a nearest-neighbour query for `P⁻¹ ∘ target`.
//! The tree depends only on the tail modules' frames, so it is built once
//! per tail and shared by every manipulator that ends in those modules,
//! whatever its length or metric.

use std::any::Any;
use std::sync::{Arc, Mutex, OnceLock};

use crate::frame::{Frame, Metric};
use crate::manipulator::Manipulator;
use crate::refine::kdtree::{KdTree, Miss};

/// The most entries a tail table holds: t is the largest number of last
/// modules whose configuration counts multiply to at most this (six of the
/// paper's modules of 8 configurations; about 20 MB in 2D, 40 MB in 3D).
pub const MAX_TAIL_ENTRIES: usize = 1 << 18;

/// Trees kept for reuse (the oldest is dropped beyond this).
const CACHED_TREES: usize = 4;

/// Tables (a tree, a manipulator's split and metric) kept for reuse.
const CACHED_TABLES: usize = 8;

/// Entries whose distance to their nearest neighbour gives the spacing.
const SPACING_SAMPLE: usize = 256;

/// End frames nearer than this are the same frame for [`TailTable::distinct_spacing`].
const SAME_FRAME: f64 = 1e-9;

/// The most keys of one memoised tail position ([`TailTable::memo_slots_of`]).
const MEMO_KEYS: usize = 4096;

/// Every configuration of modules `first..N` and its frame.
#[derive(Debug)]
pub struct TailTable<const D: usize> {
    /// The first tail module; the prefix is `0..first`.
    pub first: usize,
    /// Configuration counts of the tail modules.
    counts: Vec<usize>,
    /// The tail end frames, searched by distance.
    pub tree: Arc<KdTree<D>>,
    /// The normalised D the table is searched with.
    pub metric: Metric,
    /// The spacing of the table's end frames: the median, over a sample of
    /// entries, of the D to the nearest entry with another frame.
    pub spacing: f64,
    /// The same median, of the D to the nearest entry further than
    /// 1e-9 (`SAME_FRAME`): a 2D table holds many tails whose end frames differ
    /// only by rounding (about 1e-16), which make `spacing` that small.
    pub distinct_spacing: f64,
    /// Per memoised tail position q (the first ones, while their keys are
    /// at most [`MEMO_KEYS`]): the offset of its keys and the divisor that
    /// turns an entry index into its key (the configurations of tail
    /// modules 0..=q). Whether tail module q collides depends, within one
    /// query, only on that key.
    memo: Vec<(usize, usize)>,
}

impl<const D: usize> TailTable<D> {
    /// The number of tail modules of `m`: as many last modules as fit in
    /// [`MAX_TAIL_ENTRIES`] entries, at least one.
    pub fn length(m: &Manipulator<D>) -> usize {
        let mut entries = 1usize;
        let mut t = 0;
        for module in m.modules().iter().rev() {
            match entries.checked_mul(module.n_configs()) {
                Some(e) if e <= MAX_TAIL_ENTRIES => {
                    entries = e;
                    t += 1;
                }
                _ => break,
            }
        }
        t.max(1)
    }

    /// Builds the table of the last `t` modules of `m`.
    pub fn build(m: &Manipulator<D>, t: usize, metric: Metric) -> Self {
        Self::with_tree(m, t, metric, Arc::new(KdTree::build(tail_frames(m, t))))
    }

    /// The table of the last `t` modules of `m` over an already built tree.
    fn with_tree(m: &Manipulator<D>, t: usize, metric: Metric, tree: Arc<KdTree<D>>) -> Self {
        let first = m.n_modules() - t;
        let counts: Vec<usize> = m.modules()[first..].iter().map(|x| x.n_configs()).collect();
        let mut memo = Vec::new();
        let (mut keys, mut offset) = (1usize, 0);
        for q in 0..counts.len() {
            keys *= counts[q];
            if keys > MEMO_KEYS {
                break;
            }
            memo.push((offset, counts[q + 1..].iter().product()));
            offset += keys;
        }
        let mut table = TailTable { first, counts, tree, metric, spacing: 0.0, distinct_spacing: 0.0, memo };
        table.spacing = table.sampled_spacing(0.0);
        table.distinct_spacing = table.sampled_spacing(SAME_FRAME);
        table
    }

    /// The median, over evenly spread entries, of the D to the nearest
    /// entry further than `least`.
    fn sampled_spacing(&self, least: f64) -> f64 {
        let mut heap = Default::default();
        let step = (self.tree.len() / SPACING_SAMPLE).max(1);
        let mut d: Vec<f64> = (0..self.tree.len())
            .step_by(step)
            .filter_map(|i| {
                let g = self.tree.frame(i);
                let mut used = 0;
                let hit = self.tree.first_accepted(
                    &self.metric,
                    &g,
                    f64::INFINITY,
                    &mut heap,
                    (&mut used, u64::MAX),
                    |_, d| d > least,
                );
                match hit {
                    Ok((_, d)) => Some(d),
                    Err(Miss::None | Miss::Budget) => None,
                }
            })
            .collect();
        d.sort_by(f64::total_cmp);
        d.get(d.len() / 2).copied().unwrap_or(f64::INFINITY)
    }

    /// The memo slots of entry `index`, one per memoised tail position.
    #[inline]
    pub fn memo_slots_of(&self, index: usize, out: &mut Vec<usize>) {
        out.clear();
        out.extend(self.memo.iter().map(|&(offset, divisor)| offset + index / divisor));
    }

    /// The number of memo slots of all memoised positions.
    pub fn memo_slots(&self) -> usize {
        self.memo.last().map_or(0, |&(offset, divisor)| offset + self.tree.len() / divisor)
    }

    /// The configurations of the tail modules of entry `index`.
    pub fn decode(&self, index: usize, out: &mut [usize]) {
        let mut rest = index;
        for (o, &c) in out.iter_mut().zip(&self.counts).rev() {
            *o = rest % c;
            rest /= c;
        }
    }

    /// The table for `m`'s tail and `metric`: its tree built on first use
    /// and shared by every later solve whose manipulator ends in the same
    /// modules (same configurations, same frames).
    pub fn cached(m: &Manipulator<D>, metric: Metric) -> Arc<Self> {
        type Cache = Mutex<Vec<(Vec<u64>, Arc<dyn Any + Send + Sync>)>>;
        static TREES: OnceLock<Cache> = OnceLock::new();
        static TABLES: OnceLock<Cache> = OnceLock::new();
        let t = Self::length(m);
        let frames_key = fingerprint(m, t);
        let mut key = frames_key.clone();
        key.extend([m.n_modules() as u64, metric.l.to_bits(), metric.scale.to_bits()]);
        // A poisoned lock only means another solve panicked mid-build: the
        // entries themselves are complete, so keep using them.
        let mut tables = TABLES.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|e| e.into_inner());
        if let Some(found) = find::<Self>(&tables, &key) {
            return found;
        }
        let tree = {
            let mut trees = TREES.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|e| e.into_inner());
            match find::<KdTree<D>>(&trees, &frames_key) {
                Some(tree) => tree,
                None => {
                    let tree = Arc::new(KdTree::build(tail_frames(m, t)));
                    if trees.len() == CACHED_TREES {
                        trees.remove(0);
                    }
                    trees.push((frames_key, tree.clone()));
                    tree
                }
            }
        };
        let table = Arc::new(Self::with_tree(m, t, metric, tree));
        if tables.len() == CACHED_TABLES {
            tables.remove(0);
        }
        tables.push((key, table.clone()));
        table
    }
}

/// The entry of `cache` under `key`, as a `T`.
fn find<T: Send + Sync + 'static>(cache: &[(Vec<u64>, Arc<dyn Any + Send + Sync>)], key: &[u64]) -> Option<Arc<T>> {
    cache.iter().find(|(k, _)| k == key).and_then(|(_, t)| t.clone().downcast::<T>().ok())
}

/// The end frame of every configuration of the last `t` modules of `m`, in
/// the order of the entry index (the first tail module most significant).
fn tail_frames<const D: usize>(m: &Manipulator<D>, t: usize) -> Vec<Frame<D>> {
    let modules = &m.modules()[m.n_modules() - t..];
    let counts: Vec<usize> = modules.iter().map(|x| x.n_configs()).collect();
    let mut frames = Vec::with_capacity(counts.iter().product());
    // An odometer over the tail.
    let mut digits = vec![0usize; t];
    let mut partial = vec![Frame::<D>::identity(); t + 1];
    let mut from = 0;
    loop {
        for k in from..t {
            partial[k + 1] = partial[k].compose(modules[k].frame(digits[k]));
        }
        frames.push(partial[t]);
        let mut k = t;
        loop {
            if k == 0 {
                return frames;
            }
            k -= 1;
            digits[k] += 1;
            if digits[k] < counts[k] {
                break;
            }
            digits[k] = 0;
        }
        from = k;
    }
}

/// What a tree depends on, exactly: the dimension and the frames of the
/// tail modules.
fn fingerprint<const D: usize>(m: &Manipulator<D>, t: usize) -> Vec<u64> {
    let mut key = vec![D as u64, t as u64];
    for module in &m.modules()[m.n_modules() - t..] {
        key.push(module.n_configs() as u64);
        for g in module.frames() {
            key.extend(g.r.iter().chain(g.b.iter()).map(|x| x.to_bits()));
        }
    }
    key
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::module::Module;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    #[test]
    fn entries_are_the_tail_end_frames() {
        let m = Manipulator::repeat(Module::vgt(0.05, &S, &S, &S).unwrap(), 7).unwrap();
        assert_eq!(TailTable::length(&m), 6); // 8^6 = 262144 = MAX_TAIL_ENTRIES
        let table = TailTable::build(&m, 3, m.metric(0.1));
        assert_eq!((table.first, table.tree.len()), (4, 512));
        let mut tail = [0; 3];
        table.decode(8 * 8 * 5 + 8 * 2 + 7, &mut tail);
        assert_eq!(tail, [5, 2, 7]);
        // The nearest entry to a tail's own frame is at distance 0.
        let mut config = vec![1, 2, 3, 4, 5, 2, 7];
        let target = m.forward(&config);
        let head = m.forward(&config[..4]);
        let query = Frame { r: head.r.transpose(), b: -(head.r.transpose() * head.b) }.compose(&target);
        let mut used = 0;
        let (index, d) = table
            .tree
            .first_accepted(
                &table.metric,
                &query,
                f64::INFINITY,
                &mut Default::default(),
                (&mut used, u64::MAX),
                |_, _| true,
            )
            .unwrap();
        table.decode(index, &mut config[4..]);
        assert!(d < 1e-12 && m.metric(0.1).distance(&m.forward(&config), &target) < 1e-12);
        assert!(Arc::ptr_eq(&TailTable::cached(&m, m.metric(0.1)), &TailTable::cached(&m, m.metric(0.1))));
        // One tree serves every manipulator ending in the same modules.
        let longer = Manipulator::repeat(Module::vgt(0.05, &S, &S, &S).unwrap(), 9).unwrap();
        let (a, b) = (TailTable::cached(&m, m.metric(0.1)), TailTable::cached(&longer, longer.metric(0.1)));
        assert!(Arc::ptr_eq(&a.tree, &b.tree) && (a.first, b.first) == (1, 3));
        // The spacing is a typical distance between neighbouring entries.
        assert!(table.spacing > 0.0 && table.spacing < 0.1, "{}", table.spacing);
        assert!(table.distinct_spacing >= table.spacing && table.distinct_spacing > SAME_FRAME);
    }
}
