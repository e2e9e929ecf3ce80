//! A k-d tree over frames that hands out its points in ascending distance D
//! to a query frame (docs/algorithm.md §11).
//!
//! Each frame is embedded as `(s·b, (L/√2)·R)` (translation scaled as the
//! metric scales it, then the entries of the rotation block). Since
//! `‖R1 - R2‖_F = 2√2 sin(θ/2) ≤ √2 θ`, the Euclidean distance of two
//! embeddings never exceeds D, so the distance of a query to a cell's box is a
//! lower bound of D for every point in it, and a best-first scan over cells
//! and points yields the points in exact order of D.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::frame::{Frame, Metric};

/// Points per leaf: small enough that a leaf's bounds stay tight.
const LEAF: usize = 8;

/// A cell of the tree: a leaf holds the points `start..end` (tree order),
/// a split its two children.
#[derive(Debug, Clone, Copy)]
enum Node {
    Leaf { start: u32, end: u32 },
    Split { left: u32, right: u32 },
}

/// The tree: points reordered so that every cell's points are contiguous.
#[derive(Debug, Clone)]
pub struct KdTree<const D: usize> {
    /// Coordinates of the embedding per point.
    width: usize,
    metric: Metric,
    coords: Vec<f64>,
    frames: Vec<Frame<D>>,
    /// The caller's index of each point, in tree order.
    ids: Vec<u32>,
    nodes: Vec<Node>,
    /// Per node: `width` lower corners, then `width` upper corners.
    boxes: Vec<f64>,
}

/// The embedding of a frame: its Euclidean distances are lower bounds of D.
fn embed<const D: usize>(g: &Frame<D>, metric: &Metric, out: &mut Vec<f64>) {
    out.extend(g.b.iter().map(|x| x * metric.scale));
    let w = metric.l / std::f64::consts::SQRT_2;
    out.extend(g.r.iter().map(|x| x * w));
}

/// One entry of the best-first scan: a cell (by its box bound), a point by
/// its embedding bound, or a point by its exact D.
#[derive(Debug, Clone, Copy)]
pub struct Item {
    key: f64,
    kind: Kind,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Exact(u32),
    Bound(u32),
    Cell(u32),
}

impl PartialEq for Item {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Item {
    /// Reversed, so that the max-heap pops the least key first; equal keys
    /// pop exact points first, then in tree order (deterministic).
    fn cmp(&self, other: &Self) -> Ordering {
        other.key.total_cmp(&self.key).then_with(|| other.kind.cmp(&self.kind))
    }
}

/// Why a scan ended without an accepted point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Miss {
    /// No point below the radius was accepted.
    None,
    /// The evaluation budget ran out first.
    Budget,
}

impl<const D: usize> KdTree<D> {
    /// Builds the tree over `frames` for distances measured with `metric`.
    pub fn build(frames: &[Frame<D>], metric: Metric) -> Self {
        let width = D + D * D;
        let mut all = Vec::with_capacity(frames.len() * width);
        for g in frames {
            embed(g, &metric, &mut all);
        }
        let mut order: Vec<u32> = (0..frames.len() as u32).collect();
        let mut tree = KdTree {
            width,
            metric,
            coords: Vec::new(),
            frames: Vec::new(),
            ids: Vec::new(),
            nodes: Vec::new(),
            boxes: Vec::new(),
        };
        if !frames.is_empty() {
            tree.split(&all, &mut order, 0);
        }
        tree.coords =
            order.iter().flat_map(|&i| all[i as usize * width..(i as usize + 1) * width].iter().copied()).collect();
        tree.frames = order.iter().map(|&i| frames[i as usize]).collect();
        tree.ids = order;
        tree
    }

    /// Builds the cell over `order` (the points `offset..offset + len` in
    /// tree order) and returns its node index.
    fn split(&mut self, all: &[f64], order: &mut [u32], offset: usize) -> u32 {
        let w = self.width;
        let (mut lo, mut hi) = (vec![f64::INFINITY; w], vec![f64::NEG_INFINITY; w]);
        for &i in order.iter() {
            for (k, &x) in all[i as usize * w..(i as usize + 1) * w].iter().enumerate() {
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
        let id = self.nodes.len() as u32;
        self.boxes.extend_from_slice(&lo);
        self.boxes.extend_from_slice(&hi);
        if order.len() <= LEAF {
            self.nodes.push(Node::Leaf { start: offset as u32, end: (offset + order.len()) as u32 });
            return id;
        }
        self.nodes.push(Node::Leaf { start: 0, end: 0 }); // replaced below
        let axis = (0..w).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).expect("width > 0");
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| {
            all[a as usize * w + axis].total_cmp(&all[b as usize * w + axis]).then(a.cmp(&b))
        });
        let (left_part, right_part) = order.split_at_mut(mid);
        let left = self.split(all, left_part, offset);
        let right = self.split(all, right_part, offset + mid);
        self.nodes[id as usize] = Node::Split { left, right };
        id
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// The lower bound of D from the embedded query to cell `node`'s box.
    #[inline]
    fn cell_bound(&self, node: u32, q: &[f64]) -> f64 {
        let w = self.width;
        let b = &self.boxes[node as usize * 2 * w..(node as usize + 1) * 2 * w];
        let mut s = 0.0;
        for k in 0..w {
            let d = (b[k] - q[k]).max(q[k] - b[w + k]).max(0.0);
            s += d * d;
        }
        s.sqrt()
    }

    #[inline]
    fn point_bound(&self, p: u32, q: &[f64]) -> f64 {
        let w = self.width;
        let c = &self.coords[p as usize * w..(p as usize + 1) * w];
        c.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()
    }

    /// Scans the points in ascending D to `query`, offering each whose D is
    /// below `radius` to `accept` (with its caller index and D) until one is
    /// accepted. Every bound and distance computed costs one evaluation from
    /// `budget` (`used`, `limit`); the scan stops when it would exceed it.
    pub fn first_accepted(
        &self,
        query: &Frame<D>,
        radius: f64,
        heap: &mut BinaryHeap<Item>,
        budget: (&mut u64, u64),
        mut accept: impl FnMut(usize, f64) -> bool,
    ) -> Result<(usize, f64), Miss> {
        let (used, limit) = budget;
        heap.clear();
        if self.nodes.is_empty() {
            return Err(Miss::None);
        }
        let mut q = Vec::with_capacity(self.width);
        embed(query, &self.metric, &mut q);
        let spend = |n: u64, used: &mut u64| -> bool {
            if used.saturating_add(n) > limit {
                return false;
            }
            *used += n;
            true
        };
        if !spend(1, used) {
            return Err(Miss::Budget);
        }
        let root = self.cell_bound(0, &q);
        if root < radius {
            heap.push(Item { key: root, kind: Kind::Cell(0) });
        }
        while let Some(item) = heap.pop() {
            if !(item.key < radius) {
                break;
            }
            match item.kind {
                Kind::Exact(p) => {
                    if accept(self.ids[p as usize] as usize, item.key) {
                        return Ok((self.ids[p as usize] as usize, item.key));
                    }
                }
                Kind::Bound(p) => {
                    if !spend(1, used) {
                        return Err(Miss::Budget);
                    }
                    let d = self.metric.distance(&self.frames[p as usize], query);
                    if d < radius {
                        heap.push(Item { key: d, kind: Kind::Exact(p) });
                    }
                }
                Kind::Cell(c) => match self.nodes[c as usize] {
                    Node::Leaf { start, end } => {
                        if !spend((end - start) as u64, used) {
                            return Err(Miss::Budget);
                        }
                        for p in start..end {
                            let key = self.point_bound(p, &q);
                            if key < radius {
                                heap.push(Item { key, kind: Kind::Bound(p) });
                            }
                        }
                    }
                    Node::Split { left, right } => {
                        if !spend(2, used) {
                            return Err(Miss::Budget);
                        }
                        for child in [left, right] {
                            let key = self.cell_bound(child, &q);
                            if key < radius {
                                heap.push(Item { key, kind: Kind::Cell(child) });
                            }
                        }
                    }
                },
            }
        }
        Err(Miss::None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use nalgebra::{Rotation3, Unit, Vector3};

    fn random_frames(n: usize, seed: u64) -> Vec<Frame<3>> {
        let mut rng = SplitMix64::new(seed);
        let mut u = || rng.next_u64() as f64 / u64::MAX as f64 - 0.5;
        (0..n)
            .map(|_| {
                let axis = Unit::new_normalize(Vector3::new(u(), u(), u()));
                let r = *Rotation3::from_axis_angle(&axis, 4.0 * u()).matrix();
                Frame { r, b: Vector3::new(u(), u(), u()) }
            })
            .collect()
    }

    #[test]
    fn points_come_in_exact_order_of_distance() {
        let metric = Metric { l: 0.1, scale: 2.0 };
        let frames = random_frames(500, 1);
        let tree = KdTree::build(&frames, metric);
        assert_eq!(tree.len(), 500);
        let mut heap = BinaryHeap::new();
        for q in random_frames(5, 2) {
            let mut seen = Vec::new();
            let mut used = 0;
            let miss = tree.first_accepted(&q, f64::INFINITY, &mut heap, (&mut used, u64::MAX), |i, d| {
                seen.push((i, d));
                false
            });
            assert_eq!(miss, Err(Miss::None));
            let mut want: Vec<(usize, f64)> =
                frames.iter().enumerate().map(|(i, g)| (i, metric.distance(g, &q))).collect();
            want.sort_by(|a, b| a.1.total_cmp(&b.1));
            assert_eq!(seen.len(), 500);
            for (s, w) in seen.iter().zip(&want) {
                assert!((s.1 - w.1).abs() < 1e-12, "{s:?} {w:?}");
            }
            // The first accepted below a radius, and the budget honoured.
            let mut used = 0;
            let got = tree.first_accepted(&q, want[3].1 + 1e-9, &mut heap, (&mut used, u64::MAX), |i, _| i % 2 == 1);
            let odd = want.iter().take(4).find(|w| w.0 % 2 == 1).copied();
            assert_eq!(got.ok().map(|g| g.0), odd.map(|o| o.0));
            let mut used = 0;
            assert_eq!(
                tree.first_accepted(&q, f64::INFINITY, &mut heap, (&mut used, 5), |_, _| false),
                Err(Miss::Budget)
            );
            assert!(used <= 5);
        }
    }
}
