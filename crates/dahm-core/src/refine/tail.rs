//! The offline table of tail end frames (docs/algorithm.md §11): every
//! configuration of the last t modules and the frame it spans, in a k-d tree.
//!
//! D is left-invariant, `D(P ∘ T, target) = D(T, P⁻¹ ∘ target)`, so the tail
//! a prefix P needs is a nearest-neighbour query for `P⁻¹ ∘ target`.
//! Tables are built once per tail (module frames and metric) and shared.

use std::any::Any;
use std::sync::{Arc, Mutex, OnceLock};

use crate::frame::{Frame, Metric};
use crate::manipulator::Manipulator;
use crate::refine::kdtree::KdTree;

/// The most entries a tail table holds: t is the largest number of last
/// modules whose configuration counts multiply to at most this.
pub const MAX_TAIL_ENTRIES: usize = 1 << 15;

/// Tables kept for reuse (the oldest is dropped beyond this).
const CACHED_TABLES: usize = 8;

/// Every configuration of modules `first..N` and its frame.
#[derive(Debug)]
pub struct TailTable<const D: usize> {
    /// The first tail module; the prefix is `0..first`.
    pub first: usize,
    /// Configuration counts of the tail modules.
    counts: Vec<usize>,
    /// The tail end frames, searched by distance.
    pub tree: KdTree<D>,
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
        let n = m.n_modules();
        let first = n - t;
        let modules = &m.modules()[first..];
        let counts: Vec<usize> = modules.iter().map(|x| x.n_configs()).collect();
        let total: usize = counts.iter().product();
        let mut frames = Vec::with_capacity(total);
        // An odometer over the tail, the first tail module most significant.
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
                    return TailTable { first, counts, tree: KdTree::build(&frames, metric) };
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

    /// The configurations of the tail modules of entry `index`.
    pub fn decode(&self, index: usize, out: &mut [usize]) {
        let mut rest = index;
        for (o, &c) in out.iter_mut().zip(&self.counts).rev() {
            *o = rest % c;
            rest /= c;
        }
    }

    /// The table for `m`'s tail and `metric`, built on first use and shared
    /// by every later solve with the same tail modules and metric.
    pub fn cached(m: &Manipulator<D>, metric: Metric) -> Arc<Self> {
        type Cache = Mutex<Vec<(Vec<u64>, Arc<dyn Any + Send + Sync>)>>;
        static CACHE: OnceLock<Cache> = OnceLock::new();
        let t = Self::length(m);
        let key = fingerprint(m, t, metric);
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        // A poisoned lock only means another solve panicked mid-build: the
        // entries themselves are complete, so keep using them.
        let mut tables = cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(found) = tables.iter().find(|(k, _)| *k == key).and_then(|(_, t)| t.clone().downcast::<Self>().ok())
        {
            return found;
        }
        let table = Arc::new(Self::build(m, t, metric));
        if tables.len() == CACHED_TABLES {
            tables.remove(0);
        }
        tables.push((key, table.clone()));
        table
    }
}

/// What a table depends on, exactly: the dimension, the metric and the
/// frames of the tail modules.
fn fingerprint<const D: usize>(m: &Manipulator<D>, t: usize, metric: Metric) -> Vec<u64> {
    let mut key = vec![D as u64, t as u64, metric.l.to_bits(), metric.scale.to_bits()];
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
        assert_eq!(TailTable::length(&m), 5); // 8^5 = 32768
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
            .first_accepted(&query, f64::INFINITY, &mut Default::default(), (&mut used, u64::MAX), |_, _| true)
            .unwrap();
        table.decode(index, &mut config[4..]);
        assert!(d < 1e-12 && m.metric(0.1).distance(&m.forward(&config), &target) < 1e-12);
        assert!(Arc::ptr_eq(&TailTable::cached(&m, m.metric(0.1)), &TailTable::cached(&m, m.metric(0.1))));
    }
}
