//! The chain's collision with itself (docs/algorithm.md §16): a module's
//! body is the convex hull of its corners in its configuration; modules next
//! to each other share a face and never count; any two modules at least the
//! manipulator's `self_gap` apart (2 by default) collide when their bodies
//! intersect.
//!
//! Every test first compares the modules' bounding spheres (the centres C_j
//! and radii R_j of the offline tables, placed in the base frame): a pair
//! whose spheres are apart cannot meet, so only pairs that are close pay
//! parry's hull test. A whole chain is swept along one axis, so that a long
//! chain pays for the pairs that are near each other, not for all N² pairs.
//! A search that tests many candidates against the same earlier modules
//! keeps their placed spheres ([`Manipulator::meets_placed`]), so that a
//! pair far apart costs a comparison, not a placement.
//!
//! A whole chain's sweep may compare millions of pairs (a chain of 65536
//! modules folded onto itself): the whole-chain tests check for Ctrl-C every
//! [`SPHERES_PER_CHECK`] sphere comparisons and [`BODIES_PER_CHECK`] body
//! tests. The per-candidate tests of the searches
//! ([`Manipulator::meets_placed`], [`Manipulator::meets_earlier`]) and
//! [`Manipulator::first_meeting`] without a check do not: their callers check.

use std::convert::Infallible;

use rustc_hash::FxHashMap;

use crate::error::{invalid, Error};
use crate::frame::{Frame, Vector};
use crate::interrupt;
use crate::manipulator::Manipulator;

/// Sphere comparisons (a nanosecond each) of a sweep between two checks.
const SPHERES_PER_CHECK: usize = 1 << 12;

/// Body tests (parry's hull test, about a microsecond) between two checks.
const BODIES_PER_CHECK: usize = 1 << 6;

/// A module's bounding sphere placed in the base frame of the manipulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere<const D: usize> {
    /// The placed centre C_j.
    pub centre: Vector<D>,
    /// The radius R_j.
    pub radius: f64,
}

impl<const D: usize> Default for Sphere<D> {
    fn default() -> Self {
        Sphere { centre: Vector::zeros(), radius: 0.0 }
    }
}

impl<const D: usize> Sphere<D> {
    /// Whether the two spheres overlap (touching counts).
    #[inline]
    fn overlaps(&self, other: &Sphere<D>) -> bool {
        let reach = self.radius + other.radius;
        (self.centre - other.centre).norm_squared() <= reach * reach
    }
}

/// A module placed in the chain: its base frame, its configuration, and its
/// bounding sphere in the base frame of the manipulator.
#[derive(Debug, Clone, Copy)]
struct Placed<const D: usize> {
    base: Frame<D>,
    j: usize,
    sphere: Sphere<D>,
}

/// `g⁻¹ ∘ h` for a rigid `g`.
#[inline]
fn relative<const D: usize>(g: &Frame<D>, h: &Frame<D>) -> Frame<D> {
    let rt = g.r.transpose();
    Frame { r: rt * h.r, b: rt * (h.b - g.b) }
}

impl<const D: usize> Manipulator<D> {
    #[inline]
    fn placed(&self, i: usize, j: usize, base: &Frame<D>) -> Placed<D> {
        Placed { base: *base, j, sphere: self.sphere(i, j, base) }
    }

    /// The bounding sphere of module `i` in configuration `j` with base frame `base`.
    #[inline]
    pub fn sphere(&self, i: usize, j: usize, base: &Frame<D>) -> Sphere<D> {
        let module = &self.modules()[i];
        Sphere { centre: base.apply(&module.centers()[j]), radius: module.radii()[j] }
    }

    /// Whether module `i` in configuration `j` with base frame `base` (its
    /// sphere `sphere`) meets a module `k <= i - self_gap`, given the placed
    /// spheres of modules `0..` (`spheres[k]`) and `earlier(k)`, the base
    /// frame and configuration of module k (asked only for those whose
    /// spheres overlap module i's). The same answer as
    /// [`Manipulator::meets_earlier`], the far modules costing a comparison.
    #[inline]
    pub fn meets_placed(
        &self,
        i: usize,
        j: usize,
        base: &Frame<D>,
        sphere: &Sphere<D>,
        spheres: &[Sphere<D>],
        earlier: impl Fn(usize) -> (Frame<D>, usize),
    ) -> bool {
        let Some(last) = i.checked_sub(self.self_gap()) else { return false };
        spheres[..=last].iter().enumerate().any(|(k, s)| {
            s.overlaps(sphere) && {
                let (g, jk) = earlier(k);
                self.bodies_meet(k, jk, &g, i, j, base)
            }
        })
    }

    /// [`Manipulator::meets_placed`] for `at = (i, j, base, sphere)`, with
    /// the placed spheres of modules `0..i` held in `index`: the same answer, only the modules in the grid
    /// cells around module i's compared (all when the grid cannot bound them).
    pub fn meets_indexed(
        &self,
        at: (usize, usize, &Frame<D>, &Sphere<D>),
        index: &PlacedIndex<D>,
        earlier: impl Fn(usize) -> (Frame<D>, usize),
    ) -> bool {
        let (i, j, base, sphere) = at;
        let Some(last) = i.checked_sub(self.self_gap()) else { return false };
        let Some(cells) = index.cells_near(sphere) else {
            return self.meets_placed(i, j, base, sphere, &index.spheres, earlier);
        };
        cells.flat_map(|cell| index.cells.get(&cell).into_iter().flatten()).any(|&k| {
            let k = k as usize;
            k <= last && index.spheres[k].overlaps(sphere) && {
                let (g, jk) = earlier(k);
                self.bodies_meet(k, jk, &g, i, j, base)
            }
        })
    }

    /// Whether modules `a` and `b` (placed) meet: their spheres overlap and
    /// their bodies intersect.
    #[inline]
    fn pair_meets(&self, a: usize, pa: &Placed<D>, b: usize, pb: &Placed<D>) -> bool {
        pa.sphere.overlaps(&pb.sphere) && self.bodies_meet(a, pa.j, &pa.base, b, pb.j, &pb.base)
    }

    /// Whether the bodies of modules `a` (configuration `ja`, base frame
    /// `ga`) and `b` (`jb`, `gb`) intersect.
    #[inline]
    fn bodies_meet(&self, a: usize, ja: usize, ga: &Frame<D>, b: usize, jb: usize, gb: &Frame<D>) -> bool {
        let (ma, mb) = (&self.modules()[a], &self.modules()[b]);
        ma.bodies().meet(ja, mb.bodies(), jb, &relative(ga, gb))
    }

    /// The first module `k <= i - self_gap` that module `i` meets, module
    /// `i` in configuration `j` with base frame `base`, and `earlier(k)` the
    /// base frame and configuration of module k (asked only for those k).
    #[inline]
    pub fn meets_earlier(
        &self,
        i: usize,
        j: usize,
        base: &Frame<D>,
        earlier: impl Fn(usize) -> (Frame<D>, usize),
    ) -> Option<usize> {
        let last = i.checked_sub(self.self_gap())?;
        let p = self.placed(i, j, base);
        (0..=last).find(|&k| {
            let (g, jk) = earlier(k);
            self.pair_meets(k, &self.placed(k, jk, &g), i, &p)
        })
    }

    /// The placed modules of `config` and the pairs `(k, i)`, `k + self_gap
    /// <= i`, whose spheres overlap, in ascending order of `(i, k)`: a sweep
    /// along the axis on which the spheres spread most. No pairs (`None`)
    /// when their list cannot be had: a folded chain of 65536 modules has
    /// tens of millions, and an allocation that fails must not abort.
    #[allow(clippy::type_complexity)]
    fn close_pairs<E>(
        &self,
        config: &[usize],
        check: &mut impl FnMut() -> Result<(), E>,
    ) -> Result<(Vec<Placed<D>>, Option<Vec<(usize, usize)>>), E> {
        let frames = self.module_frames(config);
        let placed: Vec<Placed<D>> = (0..config.len()).map(|i| self.placed(i, config[i], &frames[i])).collect();
        let axis = (0..D).max_by(|&a, &b| spread(&placed, a).total_cmp(&spread(&placed, b))).expect("a dimension");
        let mut order: Vec<usize> = (0..placed.len()).collect();
        order.sort_by(|&a, &b| low(&placed[a], axis).total_cmp(&low(&placed[b], axis)).then(a.cmp(&b)));
        let gap = self.self_gap();
        let mut pairs = Vec::new();
        let mut open: Vec<usize> = Vec::new();
        let mut compared = 0;
        for &i in &order {
            compared += open.len();
            if compared >= SPHERES_PER_CHECK {
                compared = 0;
                check()?;
            }
            let lo = low(&placed[i], axis);
            open.retain(|&k| high(&placed[k], axis) >= lo);
            for &k in &open {
                let (a, b) = (k.min(i), k.max(i));
                if b - a >= gap && placed[a].sphere.overlaps(&placed[b].sphere) {
                    if !grown(&mut pairs) {
                        return Ok((placed, None));
                    }
                    pairs.push((a, b));
                }
            }
            open.push(i);
        }
        pairs.sort_unstable_by_key(|&(k, i)| (i, k));
        Ok((placed, Some(pairs)))
    }

    /// Every pair `(k, i)`, `k + self_gap <= i`, of modules of `config` that
    /// meet, in ascending order of `(i, k)`. A long chain folded onto itself
    /// may have millions (each module meeting the hundreds beside it);
    /// `Err(Interrupted)` on Ctrl-C, an `Invalid` error naming the pairs when
    /// their list does not fit in memory.
    pub fn self_collisions(&self, config: &[usize]) -> Result<Vec<(usize, usize)>, Error> {
        let mut meeting = Vec::new();
        let mut full = false;
        self.each_meeting(config, &mut interrupt::check, |pair| {
            full = !grown(&mut meeting);
            if !full {
                meeting.push(pair);
            }
            !full
        })?;
        if full {
            return Err(invalid!(
                "the pairs of modules that meet in this configuration of {} modules ({} found so far) need more \
                 memory than could be had",
                config.len(),
                meeting.len()
            ));
        }
        Ok(meeting)
    }

    /// The first module from the base that meets an earlier module (at
    /// least `self_gap` before it), if any, as `(k, i)`: module i meets
    /// module k (the first it meets). `Err(Interrupted)` on Ctrl-C.
    pub fn first_self_collision(&self, config: &[usize]) -> Result<Option<(usize, usize)>, Error> {
        self.first_meeting(config, interrupt::check)
    }

    /// [`Manipulator::first_self_collision`], `check()` called between units
    /// of work (a stop ends the test with its error): the bodies of the
    /// close pairs are tested in order until one meets. With a check that
    /// never stops, for searches that check between their tests.
    pub fn first_meeting<E>(
        &self,
        config: &[usize],
        mut check: impl FnMut() -> Result<(), E>,
    ) -> Result<Option<(usize, usize)>, E> {
        let mut first = None;
        self.each_meeting(config, &mut check, |pair| {
            first = Some(pair);
            false
        })?;
        Ok(first)
    }

    /// Hands `found` each pair of modules that meet, in ascending order of
    /// `(i, k)`, while it returns true; the bodies of the close pairs are
    /// tested in that order, `check()` called between units of work. When
    /// the close pairs do not fit in memory, every pair is compared in that
    /// order instead (N² sphere comparisons, no list).
    fn each_meeting<E>(
        &self,
        config: &[usize],
        check: &mut impl FnMut() -> Result<(), E>,
        mut found: impl FnMut((usize, usize)) -> bool,
    ) -> Result<(), E> {
        let (placed, pairs) = self.close_pairs(config, check)?;
        let Some(pairs) = pairs else { return self.each_meeting_unlisted(&placed, check, found) };
        for (n, &(k, i)) in pairs.iter().enumerate() {
            if n % BODIES_PER_CHECK == 0 {
                check()?;
            }
            if self.pair_meets(k, &placed[k], i, &placed[i]) && !found((k, i)) {
                break;
            }
        }
        Ok(())
    }

    /// [`Manipulator::each_meeting`] without the list of close pairs: every
    /// pair `(k, i)` compared in ascending order of `(i, k)`.
    fn each_meeting_unlisted<E>(
        &self,
        placed: &[Placed<D>],
        check: &mut impl FnMut() -> Result<(), E>,
        mut found: impl FnMut((usize, usize)) -> bool,
    ) -> Result<(), E> {
        let gap = self.self_gap();
        let mut work = 0;
        for i in gap..placed.len() {
            for k in 0..=i - gap {
                work += 1;
                if placed[k].sphere.overlaps(&placed[i].sphere) {
                    // A body test costs as much as many sphere comparisons.
                    work += SPHERES_PER_CHECK / BODIES_PER_CHECK;
                    if self.pair_meets(k, &placed[k], i, &placed[i]) && !found((k, i)) {
                        return Ok(());
                    }
                }
                if work >= SPHERES_PER_CHECK {
                    work = 0;
                    check()?;
                }
            }
        }
        Ok(())
    }
}

/// The placed modules `0..len` of a growth in a uniform grid, each by the
/// cell of its sphere's centre (cells as wide as the largest sphere's
/// diameter), so that a module's test meets only the spheres in the cells
/// around its own, not every placed module's (§16): a growth of thousands
/// of modules made millions of tests, each comparing thousands of spheres.
/// Modules are added and removed at the end, as the growth places them and
/// steps back.
#[derive(Debug)]
pub struct PlacedIndex<const D: usize> {
    /// The cell width, and the largest radius of a module.
    width: f64,
    reach: f64,
    /// The modules in each cell, in ascending order (a removed module is the last of its cell).
    /// (Fx hashing: the default hasher costs more than the few sphere
    /// comparisons a cell saves.)
    cells: FxHashMap<[i64; D], Vec<u32>>,
    /// The cell and the sphere of each module held.
    held: Vec<[i64; D]>,
    spheres: Vec<Sphere<D>>,
}

/// A grid query spans at most this many cells along an axis (3 unless
/// rounding adds one): wider, the coordinates are too large for the grid.
const MOST_CELLS_PER_AXIS: i64 = 4;

impl<const D: usize> PlacedIndex<D> {
    /// An empty index for the modules of `m`; `None` when their spheres
    /// give no usable cell width (all radii zero or not finite).
    pub fn new(m: &Manipulator<D>) -> Option<Self> {
        let reach = m.modules().iter().flat_map(|module| module.radii().iter().copied()).fold(0.0, f64::max);
        let width = 2.0 * reach;
        (width > 0.0 && width.is_finite()).then(|| PlacedIndex {
            width,
            reach,
            cells: FxHashMap::default(),
            held: Vec::new(),
            spheres: Vec::new(),
        })
    }

    /// Holds modules `0..len` only.
    pub fn truncate(&mut self, len: usize) {
        // The dropped modules are the last of each of their cells.
        if self.held.len() > len {
            for cell in self.held.drain(len..) {
                if let Some(filed) = self.cells.get_mut(&cell) {
                    filed.pop();
                }
            }
            self.spheres.truncate(len);
        }
    }

    /// Adds module `len()` with its placed sphere.
    pub fn push(&mut self, sphere: &Sphere<D>) {
        let cell = self.cell(&sphere.centre);
        self.cells.entry(cell).or_default().push(self.held.len() as u32);
        self.held.push(cell);
        self.spheres.push(*sphere);
    }

    fn cell(&self, at: &Vector<D>) -> [i64; D] {
        std::array::from_fn(|a| (at[a] / self.width).floor() as i64)
    }

    /// The cells holding every centre of a sphere that may overlap
    /// `sphere`, or `None` when they cannot be bounded.
    fn cells_near(&self, sphere: &Sphere<D>) -> Option<impl Iterator<Item = [i64; D]>> {
        // A margin far above rounding in the sums and in `overlaps`.
        let scale = sphere.centre.amax() + self.width;
        let half = sphere.radius + self.reach + 1e-9 * scale;
        let lo = self.cell(&sphere.centre.add_scalar(-half));
        let hi = self.cell(&sphere.centre.add_scalar(half));
        let spans: [i64; D] = std::array::from_fn(|a| hi[a].saturating_sub(lo[a]) + 1);
        if !spans.iter().all(|&s| (1..=MOST_CELLS_PER_AXIS).contains(&s)) {
            return None;
        }
        let count = spans.iter().product::<i64>();
        Some((0..count).map(move |mut n| {
            std::array::from_fn(|a| {
                let c = lo[a] + n % spans[a];
                n /= spans[a];
                c
            })
        }))
    }
}

/// Whether `v` has room for one more element, grown (doubled) without
/// aborting when it has none.
fn grown<T>(v: &mut Vec<T>) -> bool {
    v.len() < v.capacity() || v.try_reserve(v.len().max(64)).is_ok()
}

/// The check of a test that is never stopped.
pub(crate) fn unchecked() -> Result<(), Infallible> {
    Ok(())
}

fn low<const D: usize>(p: &Placed<D>, axis: usize) -> f64 {
    p.sphere.centre[axis] - p.sphere.radius
}

fn high<const D: usize>(p: &Placed<D>, axis: usize) -> f64 {
    p.sphere.centre[axis] + p.sphere.radius
}

fn spread<const D: usize>(placed: &[Placed<D>], axis: usize) -> f64 {
    let (lo, hi) = placed.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.sphere.centre[axis]), hi.max(p.sphere.centre[axis]))
    });
    hi - lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::module::Module;
    use crate::rng::SplitMix64;
    use std::sync::Arc;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn vgt(n: usize) -> Manipulator<2> {
        Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), n).unwrap()
    }

    fn rps(n: usize) -> Manipulator<3> {
        Manipulator::repeat(Module::rps(1.0 / 20.0, 1.0 / 20.0, [&S, &S, &S]).unwrap(), n).unwrap()
    }

    /// Every pair tested with parry directly, no broad phase.
    fn brute_force<const D: usize>(m: &Manipulator<D>, config: &[usize]) -> Vec<(usize, usize)> {
        let frames = m.module_frames(config);
        let mut pairs = Vec::new();
        for i in 0..config.len() {
            for k in 0..i {
                if i - k < m.self_gap() {
                    continue;
                }
                let (mk, mi) = (&m.modules()[k], &m.modules()[i]);
                if mk.bodies().meet(config[k], mi.bodies(), config[i], &relative(&frames[k], &frames[i])) {
                    pairs.push((k, i));
                }
            }
        }
        pairs
    }

    /// A random configuration of runs of equal configurations (runs of a
    /// turning configuration fold the chain onto itself).
    fn random_config<const D: usize>(m: &Manipulator<D>, rng: &mut SplitMix64) -> Vec<usize> {
        let mut config = Vec::new();
        while config.len() < m.n_modules() {
            let j = rng.below(m.modules()[config.len()].n_configs());
            for _ in 0..1 + rng.below(12) {
                config.push(j);
            }
        }
        config.truncate(m.n_modules());
        config
    }

    #[test]
    fn the_sweep_finds_every_meeting_pair() {
        let mut rng = SplitMix64::new(4);
        let (m2, m3) = (vgt(30), rps(30));
        let mut met = (0, 0);
        for _ in 0..200 {
            let c = random_config(&m2, &mut rng);
            let pairs = m2.self_collisions(&c).unwrap();
            assert_eq!(pairs, brute_force(&m2, &c), "{c:?}");
            met.0 += usize::from(!pairs.is_empty());
            let c = random_config(&m3, &mut rng);
            let pairs = m3.self_collisions(&c).unwrap();
            assert_eq!(pairs, brute_force(&m3, &c), "{c:?}");
            met.1 += usize::from(!pairs.is_empty());
        }
        // Random long chains fold onto themselves often enough to test both answers.
        assert!(met.0 > 20 && met.0 < 180 && met.1 > 20 && met.1 < 180, "{met:?}");
    }

    #[test]
    fn meets_earlier_agrees_with_the_pairs() {
        let mut rng = SplitMix64::new(9);
        let m = vgt(25);
        for _ in 0..200 {
            let c = random_config(&m, &mut rng);
            let frames = m.module_frames(&c);
            let pairs = m.self_collisions(&c).unwrap();
            for i in 0..c.len() {
                let expected = pairs.iter().filter(|p| p.1 == i).map(|p| p.0).min();
                assert_eq!(m.meets_earlier(i, c[i], &frames[i], |k| (frames[k], c[k])), expected);
            }
            assert_eq!(m.first_self_collision(&c).unwrap(), pairs.first().copied());
        }
    }

    #[test]
    fn straight_chains_and_neighbours_never_count() {
        for m in [vgt(40)] {
            for j in 0..8 {
                assert!(m.self_collisions(&vec![j; 40]).unwrap().is_empty() || j != 0 && j != 7, "config {j}");
            }
        }
        assert!(rps(40).self_collisions(&[0; 40]).unwrap().is_empty());
        // Neighbours share a face: counted only when the gap allows it.
        let m = vgt(3);
        let touching = Manipulator::new(m.modules().to_vec()).unwrap().with_self_gap(1);
        assert!(touching.is_err());
        let a = Arc::new(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap());
        let far = Manipulator::new(vec![a; 6]).unwrap().with_self_gap(4).unwrap();
        assert_eq!(far.self_gap(), 4);
    }

    /// Grows `config` module by module as a growth does (stepping back at
    /// random), testing every module in each configuration with and
    /// without the grid; returns how many tests met.
    fn grid_agrees<const D: usize>(m: &Manipulator<D>, config: &[usize], rng: &mut SplitMix64) -> usize {
        let frames = m.module_frames(config);
        let spheres: Vec<Sphere<D>> = (0..config.len()).map(|i| m.sphere(i, config[i], &frames[i])).collect();
        let mut index = PlacedIndex::new(m).expect("a cell width");
        let (mut i, mut met) = (0, 0);
        while i < config.len() {
            index.truncate(i);
            for j in 0..m.modules()[i].n_configs() {
                let sphere = m.sphere(i, j, &frames[i]);
                let earlier = |k: usize| (frames[k], config[k]);
                let expected = m.meets_placed(i, j, &frames[i], &sphere, &spheres, earlier);
                assert_eq!(m.meets_indexed((i, j, &frames[i], &sphere), &index, earlier), expected, "{i} {j}");
                met += usize::from(expected);
            }
            index.push(&spheres[i]);
            i = if i > 10 && rng.below(20) == 0 { i - 1 - rng.below(10) } else { i + 1 };
        }
        met
    }

    #[test]
    fn the_grid_of_placed_modules_gives_the_same_answers() {
        let (m2, m3, mut rng) = (vgt(400), rps(400), SplitMix64::new(21));
        let met: (usize, usize) = (0..10).fold((0, 0), |(a, b), _| {
            let a = a + grid_agrees(&m2, &random_config(&m2, &mut rng), &mut rng);
            (a, b + grid_agrees(&m3, &random_config(&m3, &mut rng), &mut rng))
        });
        // Folded chains meet themselves often: both answers are tested.
        assert!(met.0 > 1000 && met.1 > 1000, "{met:?}");
        // A chain far from the origin (large coordinates) gives them too.
        let far = vgt(300);
        let c = random_config(&far, &mut rng);
        let frames = far.module_frames(&c);
        let shift = Frame { r: frames[0].r, b: Vector::from_element(1e7) };
        let moved: Vec<Frame<2>> = frames.iter().map(|f| shift.compose(f)).collect();
        let spheres: Vec<Sphere<2>> = (0..c.len()).map(|i| far.sphere(i, c[i], &moved[i])).collect();
        let mut index = PlacedIndex::new(&far).expect("a cell width");
        for i in 0..c.len() {
            let earlier = |k: usize| (moved[k], c[k]);
            let expected = far.meets_placed(i, c[i], &moved[i], &spheres[i], &spheres, earlier);
            assert_eq!(far.meets_indexed((i, c[i], &moved[i], &spheres[i]), &index, earlier), expected);
            index.push(&spheres[i]);
        }
    }

    #[test]
    fn without_the_list_of_close_pairs_the_same_pairs_meet_in_the_same_order() {
        // The path taken when the close pairs do not fit in memory.
        let mut rng = SplitMix64::new(11);
        let (m, folded) = (vgt(60), (0..60).map(|i| if i % 7 == 0 { 3 } else { 0 }).collect::<Vec<usize>>());
        for c in std::iter::once(folded).chain((0..100).map(|_| random_config(&m, &mut rng))) {
            let (placed, _) = m.close_pairs(&c, &mut unchecked).unwrap();
            let mut unlisted = Vec::new();
            let Ok(()) = m.each_meeting_unlisted(&placed, &mut unchecked, |p| {
                unlisted.push(p);
                true
            });
            assert_eq!(unlisted, m.self_collisions(&c).unwrap());
            let mut first = None;
            let Ok(()) = m.each_meeting_unlisted(&placed, &mut unchecked, |p| {
                first = Some(p);
                false
            });
            assert_eq!(first, m.first_self_collision(&c).unwrap());
        }
    }
}
