//! A k-d tree over frames that hands out its points in ascending distance D
//! to a query (docs/algorithm.md §11.2).
//!
//! A point T is placed by its coordinates `(b, R)` (translation, then the
//! rotation block row by row), weighted `s` (the metric's scale) and
//! `w = L/√2`. Since `‖R1 - R2‖_F = 2√2 sin(θ/2) ≤ √2 θ`, the weighted
//! Euclidean distance of two points never exceeds D, so the distance of a
//! query to a cell's box is a lower bound of D for every point in it, and a
//! best-first scan over cells and points yields the points in exact order of D.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::frame::{Frame, Metric};

/// Points per leaf: small enough that a leaf's bounds stay tight.
const LEAF: usize = 8;

/// Points of a cell sampled to choose the coordinate it is split along.
const AXIS_SAMPLE: usize = 32;

/// The weight of a rotation coordinate when the widest coordinate of a cell
/// is chosen (translations weigh 1): `L/√2` for the default L = 0.1.
const SPLIT_ROTATION_WEIGHT: f64 = 0.1 / std::f64::consts::SQRT_2;

/// A cell of the tree: a leaf holds the points `start..end` (tree order),
/// a split its two children.
#[derive(Debug, Clone, Copy)]
enum Node {
    Leaf { start: u32, end: u32 },
    Split { left: u32, right: u32 },
}

/// The tree: points reordered so that every cell's points are contiguous.
/// It depends on the points only: the metric comes with each query (the
/// cells are split along the coordinate of widest range weighed as the
/// default metric of a chain of unit length weighs it, translation 1 and
/// rotation `0.1/√2`; any other metric finds the same points, in the same
/// order).
#[derive(Debug, Clone)]
pub struct KdTree<const D: usize> {
    /// The points, in tree order.
    frames: Vec<Frame<D>>,
    /// The caller's index of each point, in tree order.
    ids: Vec<u32>,
    nodes: Vec<Node>,
    /// Per node: the lower corner, then the upper corner, of its points'
    /// coordinates `(b, R row by row)` (unweighted).
    boxes: Vec<f64>,
}

/// Coordinates per point: the translation, then the rotation row by row.
const fn width(d: usize) -> usize {
    d + d * d
}

/// Coordinate `k` of a frame.
#[inline]
fn coord<const D: usize>(g: &Frame<D>, k: usize) -> f64 {
    if k < D {
        g.b[k]
    } else {
        g.r[((k - D) / D, (k - D) % D)]
    }
}

/// The most coordinates of a point (3D).
const MAX_WIDTH: usize = 12;

/// A query as the scan uses it: its coordinates, their squared weights,
/// and the frame itself.
struct Prepared<const D: usize> {
    coords: [f64; MAX_WIDTH],
    weight2: [f64; MAX_WIDTH],
    query: Frame<D>,
}

impl<const D: usize> Prepared<D> {
    fn new(query: &Frame<D>, metric: &Metric) -> Self {
        let w = metric.l / std::f64::consts::SQRT_2;
        let (mut coords, mut weight2) = ([0.0; MAX_WIDTH], [0.0; MAX_WIDTH]);
        for k in 0..width(D) {
            coords[k] = coord(query, k);
            weight2[k] = if k < D { metric.scale * metric.scale } else { w * w };
        }
        Prepared { coords, weight2, query: *query }
    }

    /// The lower bound of D for the point `g`.
    #[inline]
    fn point_bound(&self, g: &Frame<D>) -> f64 {
        let mut sum = 0.0;
        for k in 0..width(D) {
            let d = coord(g, k) - self.coords[k];
            sum += self.weight2[k] * d * d;
        }
        sum.sqrt()
    }

    /// The lower bound of D for every point in the box `lo..hi`.
    #[inline]
    fn cell_bound(&self, lo: &[f64], hi: &[f64]) -> f64 {
        let w = width(D);
        let (lo, hi) = (&lo[..w], &hi[..w]);
        let mut sum = 0.0;
        for k in 0..w {
            let d = (lo[k] - self.coords[k]).max(self.coords[k] - hi[k]).max(0.0);
            sum += self.weight2[k] * d * d;
        }
        sum.sqrt()
    }
}

/// One entry of the best-first scan: a cell (by its box bound), a point by
/// its bound, or a point by its exact D.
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
    /// Builds the tree over `frames`.
    pub fn build(frames: Vec<Frame<D>>) -> Self {
        let mut order: Vec<u32> = (0..frames.len() as u32).collect();
        let mut tree = KdTree { frames: Vec::new(), ids: Vec::new(), nodes: Vec::new(), boxes: Vec::new() };
        if !frames.is_empty() {
            // The coordinates side by side while the tree is split.
            let w = width(D);
            let all: Vec<f64> = frames.iter().flat_map(|g| (0..w).map(move |k| coord(g, k))).collect();
            tree.split(&all, &mut order, 0);
        }
        tree.frames = order.iter().map(|&i| frames[i as usize]).collect();
        tree.ids = order;
        tree
    }

    /// Builds the cell over `order` (the points `offset..offset + len` in
    /// tree order; `all` holds every point's coordinates) and returns its
    /// node index; its box is its points' (a leaf's) or its children's.
    fn split(&mut self, all: &[f64], order: &mut [u32], offset: usize) -> u32 {
        let w = width(D);
        let id = self.nodes.len() as u32;
        self.boxes.extend(std::iter::repeat_n(0.0, 2 * w));
        if order.len() <= LEAF {
            self.nodes.push(Node::Leaf { start: offset as u32, end: (offset + order.len()) as u32 });
            let b = &mut self.boxes[id as usize * 2 * w..(id as usize + 1) * 2 * w];
            b[..w].fill(f64::INFINITY);
            b[w..].fill(f64::NEG_INFINITY);
            for &i in order.iter() {
                for k in 0..w {
                    let x = all[i as usize * w + k];
                    b[k] = b[k].min(x);
                    b[w + k] = b[w + k].max(x);
                }
            }
            return id;
        }
        self.nodes.push(Node::Leaf { start: 0, end: 0 }); // replaced below
                                                          // The widest coordinate, as the default metric weighs it, over a
                                                          // sample of the cell's points.
        let weight = |k: usize| if k < D { 1.0 } else { SPLIT_ROTATION_WEIGHT };
        let step = (order.len() / AXIS_SAMPLE).max(1);
        let (mut lo, mut hi) = ([f64::INFINITY; MAX_WIDTH], [f64::NEG_INFINITY; MAX_WIDTH]);
        for &i in order.iter().step_by(step) {
            for k in 0..w {
                let x = all[i as usize * w + k];
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
        let axis = (0..w)
            .max_by(|&a, &b| ((hi[a] - lo[a]) * weight(a)).total_cmp(&((hi[b] - lo[b]) * weight(b))))
            .expect("width > 0");
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| {
            all[a as usize * w + axis].total_cmp(&all[b as usize * w + axis]).then(a.cmp(&b))
        });
        let (left_part, right_part) = order.split_at_mut(mid);
        let left = self.split(all, left_part, offset);
        let right = self.split(all, right_part, offset + mid);
        self.nodes[id as usize] = Node::Split { left, right };
        // The cell's box: its children's together.
        for k in 0..2 * w {
            let (l, r) = (self.boxes[left as usize * 2 * w + k], self.boxes[right as usize * 2 * w + k]);
            self.boxes[id as usize * 2 * w + k] = if k < w { l.min(r) } else { l.max(r) };
        }
        id
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// The `p`-th point in tree order.
    pub fn frame(&self, p: usize) -> Frame<D> {
        self.frames[p]
    }

    /// Scans the points in ascending D (measured with `metric`) to `query`,
    /// offering each whose D is below `radius` to `accept` (with its caller
    /// index and D) until one is accepted. Every bound and distance computed
    /// costs one evaluation from `budget` (`used`, `limit`); the scan stops
    /// when it would exceed it.
    pub fn first_accepted(
        &self,
        metric: &Metric,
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
        let q = Prepared::new(query, metric);
        let w = width(D);
        let cell = |c: u32| {
            let b = &self.boxes[c as usize * 2 * w..(c as usize + 1) * 2 * w];
            q.cell_bound(&b[..w], &b[w..])
        };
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
        let root = cell(0);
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
                    let d = metric.distance(&self.frames[p as usize], &q.query);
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
                            let key = q.point_bound(&self.frames[p as usize]);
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
                            let key = cell(child);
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
        let tree = KdTree::build(frames.clone());
        assert_eq!(tree.len(), 500);
        let mut heap = BinaryHeap::new();
        for q in random_frames(5, 2) {
            let mut seen = Vec::new();
            let mut used = 0;
            let miss = tree.first_accepted(&metric, &q, f64::INFINITY, &mut heap, (&mut used, u64::MAX), |i, d| {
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
            let got =
                tree.first_accepted(&metric, &q, want[3].1 + 1e-9, &mut heap, (&mut used, u64::MAX), |i, _| i % 2 == 1);
            let odd = want.iter().take(4).find(|w| w.0 % 2 == 1).copied();
            assert_eq!(got.ok().map(|g| g.0), odd.map(|o| o.0));
            let mut used = 0;
            assert_eq!(
                tree.first_accepted(&metric, &q, f64::INFINITY, &mut heap, (&mut used, 5), |_, _| false),
                Err(Miss::Budget)
            );
            assert!(used <= 5);
        }
    }
}
