//! A chain of possibly dissimilar modules of one dimension [3], its forward
//! kinematics, and the frame estimate of a partly decided chain (docs/algorithm.md §3).

use std::sync::Arc;

use crate::error::{invalid, Result};
use crate::frame::{Frame, Metric, Vector, MAX_LENGTH, MAX_NORMALISED};
use crate::module::Module;

/// How undecided modules are estimated while the others are being chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeanMode {
    /// Every undecided module contributes its `g_mean` [3.1 (3)], [A.4.1].
    ModuleMeans,
    /// Undecided modules contribute `[[M, b_m], [0, 1]]`; the product's
    /// rotation is projected at the end [App. B].
    WorkspaceMean,
}

impl MeanMode {
    /// Every mode, the default first.
    pub const ALL: [MeanMode; 2] = [MeanMode::ModuleMeans, MeanMode::WorkspaceMean];

    /// The name `dahm.solve(mean=...)` takes.
    pub fn name(self) -> &'static str {
        match self {
            MeanMode::ModuleMeans => "module-means",
            MeanMode::WorkspaceMean => "workspace-mean",
        }
    }

    /// The mode of a name: "module-means" or "workspace-mean".
    pub fn parse(name: &str) -> Result<Self> {
        MeanMode::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| invalid!("unknown mean {name:?}: expected \"module-means\" or \"workspace-mean\""))
    }
}

/// A chain of modules on a fixed base: the base frame is the identity, the end frame `g(1) ∘ … ∘ g(N)`.
#[derive(Debug, Clone)]
pub struct Manipulator<const D: usize> {
    modules: Vec<Arc<Module<D>>>,
    l_min: f64,
    l_max: f64,
    /// See [`Manipulator::reach`]; computed once (every solve's advice asks).
    reach: f64,
    /// See [`Manipulator::extent`].
    extent: f64,
    /// See [`Manipulator::self_gap`].
    self_gap: usize,
}

/// The most modules a manipulator may have: far beyond any built one, and
/// small enough that its tables fit in memory and a solve ends.
pub const MAX_MODULES: usize = 1 << 16;

/// The default [`Manipulator::self_gap`]: every pair of modules that are not
/// neighbours is tested.
pub const DEFAULT_SELF_GAP: usize = 2;

impl<const D: usize> Manipulator<D> {
    /// A chain of the given modules, base first; its lengths (docs/algorithm.md
    /// §3.2) are measured once. With every module built from actuators,
    /// L_min and L_max are the paper's: the distance from the base to the
    /// end origin with every actuator at its smallest (configuration 0) or
    /// largest state (the last configuration). A chain that holds a table
    /// module has no such configurations, so its L_min and L_max are the
    /// sums over the modules of their shortest and longest end offsets
    /// `min_j |b_j|`, `max_j |b_j|` (the length of the chain stretched
    /// straight, whatever the order of the table's rows). For the paper's
    /// modules the two rules agree.
    pub fn new(modules: Vec<Arc<Module<D>>>) -> Result<Self> {
        if modules.is_empty() {
            return Err(invalid!("a manipulator needs at least one module"));
        }
        if modules.len() > MAX_MODULES {
            return Err(invalid!("a manipulator may have at most {MAX_MODULES} modules, got {}", modules.len()));
        }
        // Each distinct module's shortest and longest end offset and the
        // farthest point of its bodies from its base, computed once: a chain
        // repeats one module up to MAX_MODULES times, each of up to
        // MAX_MODULE_CONFIGS configurations.
        let mut seen = std::collections::HashMap::<*const Module<D>, (f64, f64, f64)>::new();
        let offsets: Vec<(f64, f64, f64)> = modules
            .iter()
            .map(|m| {
                *seen.entry(Arc::as_ptr(m)).or_insert_with(|| {
                    let norms = m.frames().iter().map(|g| length_of(&g.b));
                    let (lo, hi) = norms.fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
                    let body = m.centers().iter().zip(m.radii()).map(|(c, r)| c.norm() + r).fold(0.0, f64::max);
                    (lo, hi, body)
                })
            })
            .collect();
        let (l_min, l_max) = if modules.iter().all(|m| m.has_actuators()) {
            let length = |pick: &dyn Fn(&Module<D>) -> usize| {
                length_of(&modules.iter().fold(Frame::<D>::identity(), |g, m| g.compose(m.frame(pick(m)))).b)
            };
            (length(&|_| 0), length(&|m| m.n_configs() - 1))
        } else {
            (offsets.iter().map(|o| o.0).sum(), offsets.iter().map(|o| o.1).sum())
        };
        if !(l_min > 0.0) {
            return Err(invalid!(
                "L_min is 0: the manipulator's shortest configuration ends at its base, so lengths cannot be normalised"
            ));
        }
        let reach: f64 = offsets.iter().map(|o| o.1).sum();
        // Module i's body lies within its bound of its base, which lies
        // within the longest offsets of the modules before it.
        let (_, extent) = offsets.iter().fold((0.0, reach), |(before, far), o| (before + o.1, far.max(before + o.2)));
        // Targets, grids and case spaces accept lengths up to MAX_LENGTH: a
        // chain that can reach beyond it could not be given its own end
        // frames as targets nor a grid around its bodies.
        if !(extent <= MAX_LENGTH) {
            return Err(invalid!(
                "the manipulator is too large: its modules' bodies and end can reach {extent:e} from the base \
                 (reach bound {reach:e}), beyond the {MAX_LENGTH:e} that targets and grids accept"
            ));
        }
        // Distances are divided by L_min: a chain far shorter in its shortest
        // configuration than the lengths around it would square them to infinity.
        if !((reach + MAX_LENGTH) / l_min <= MAX_NORMALISED) {
            return Err(invalid!(
                "L_min = {l_min:?} is too small: lengths divided by it (the reach bound {reach:?}, targets up to \
                 {MAX_LENGTH:e}) would pass {MAX_NORMALISED:e} and distances overflow"
            ));
        }
        Ok(Manipulator { modules, l_min, l_max, reach, extent, self_gap: DEFAULT_SELF_GAP })
    }

    /// The same chain with pairs of modules at least `gap` apart tested for
    /// self-collision (docs/algorithm.md §16): for modules whose
    /// neighbours-but-one cannot meet. At least 2 (neighbours share a face).
    pub fn with_self_gap(self, gap: usize) -> Result<Self> {
        if gap < 2 {
            return Err(invalid!("self_gap must be at least 2 (modules next to each other share a face), got {gap}"));
        }
        Ok(Manipulator { self_gap: gap, ..self })
    }

    /// The least distance, in modules, between two modules tested for
    /// self-collision.
    pub fn self_gap(&self) -> usize {
        self.self_gap
    }

    /// `n` copies of one module (the paper's case studies).
    pub fn repeat(module: Module<D>, n: usize) -> Result<Self> {
        let m = Arc::new(module);
        Manipulator::new(vec![m; n])
    }

    /// The modules, base first.
    pub fn modules(&self) -> &[Arc<Module<D>>] {
        &self.modules
    }
    /// N, the number of modules.
    pub fn n_modules(&self) -> usize {
        self.modules.len()
    }
    /// L_min, the length that normalises distances (see [`Manipulator::new`]).
    pub fn l_min(&self) -> f64 {
        self.l_min
    }
    /// L_max (see [`Manipulator::new`]).
    pub fn l_max(&self) -> f64 {
        self.l_max
    }

    /// The reach bound: how far the end origin can get from the base, at
    /// most. The sum over the modules of their longest end offset
    /// `max_j |b_j|` (by the triangle inequality); exact for the paper's
    /// modules, whose longest configurations stretch the chain straight.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The extent bound: how far any point of the chain (a module's body or
    /// the end origin) can get from the base, at most: the largest, over the
    /// modules, of the longest offsets of the modules before it plus the
    /// farthest point of its bodies' bounding spheres, and the reach bound.
    /// A case space of this half size holds every body the chain can take,
    /// so a grid of shapes that size misses no shape a body can meet.
    pub fn extent(&self) -> f64 {
        self.extent
    }

    /// The normalised distance of docs/algorithm.md §6: lengths divided by L_min.
    pub fn metric(&self, l: f64) -> Metric {
        Metric { l, scale: 1.0 / self.l_min }
    }

    /// Checks a configuration: one valid index per module.
    pub fn check_config(&self, config: &[usize]) -> Result<()> {
        self.check_named_config(config, "config")
    }

    /// [`Manipulator::check_config`] of an argument called `name` (its
    /// messages say `name`, e.g. `configs[4]` for a row of a batch).
    pub fn check_named_config(&self, config: &[usize], name: &str) -> Result<()> {
        if config.len() != self.modules.len() {
            return Err(invalid!(
                "{name} must have one index per module: got {} for {} modules",
                config.len(),
                self.modules.len()
            ));
        }
        for (i, (&j, m)) in config.iter().zip(&self.modules).enumerate() {
            if j >= m.n_configs() {
                return Err(invalid!(
                    "{name}[{i}] = {j} is out of range: module {i} has {} configurations",
                    m.n_configs()
                ));
            }
        }
        Ok(())
    }

    /// The end frame `g(1) ∘ … ∘ g(N)`.
    pub fn forward(&self, config: &[usize]) -> Frame<D> {
        self.modules.iter().zip(config).fold(Frame::identity(), |g, (m, &j)| g.compose(m.frame(j)))
    }

    /// The base frame, then the end frame of each module, in the base frame.
    pub fn module_frames(&self, config: &[usize]) -> Vec<Frame<D>> {
        let mut out = Vec::with_capacity(self.modules.len() + 1);
        out.push(Frame::identity());
        for (m, &j) in self.modules.iter().zip(config) {
            let g = out.last().unwrap().compose(m.frame(j));
            out.push(g);
        }
        out
    }

    /// The factor module `i` contributes to the chain: its frame when it is
    /// decided, its estimate (docs/algorithm.md §3) when it is not.
    #[inline]
    pub fn factor(&self, i: usize, state: Option<usize>, mean: MeanMode) -> &Frame<D> {
        let m = &self.modules[i];
        match (state, mean) {
            (Some(j), _) => m.frame(j),
            (None, MeanMode::ModuleMeans) => m.mean_frame(),
            (None, MeanMode::WorkspaceMean) => m.mean_unprojected(),
        }
    }

    /// The estimated end frame of a partly decided chain (docs/algorithm.md §3).
    pub fn estimate(&self, state: &[Option<usize>], mean: MeanMode) -> Result<Frame<D>> {
        let g = (0..self.modules.len()).fold(Frame::identity(), |g, i| g.compose(self.factor(i, state[i], mean)));
        finish_estimate(g, mean, state.iter().any(Option::is_none))
    }
}

/// Projects the rotation of a workspace-mean product that holds undecided
/// factors; module-means products and fully decided chains are already rigid.
#[inline]
pub fn finish_estimate<const D: usize>(g: Frame<D>, mean: MeanMode, any_undecided: bool) -> Result<Frame<D>> {
    if mean == MeanMode::WorkspaceMean && any_undecided {
        g.projected()
    } else {
        Ok(g)
    }
}

/// |v|, also where its square underflows (below ~1e-154 |v|² is 0, and a
/// chain of tiny modules would seem to end at its base); elsewhere exactly
/// nalgebra's norm, so every ordinary chain's L_min is as it was.
fn length_of<const D: usize>(v: &Vector<D>) -> f64 {
    let n = v.norm();
    let s = v.amax();
    if n > 1e-150 || s == 0.0 {
        n
    } else {
        s * (v / s).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Rot, Vector};

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    #[test]
    fn paper_manipulators_have_unit_minimum_length() {
        let vgt = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 20).unwrap();
        assert!((vgt.l_min() - 1.0).abs() < 1e-12, "{}", vgt.l_min());
        assert!((vgt.l_max() - 1.5).abs() < 1e-12, "{}", vgt.l_max());
        let rps = Manipulator::repeat(Module::rps(1.0 / 20.0, 1.0 / 20.0, [&S, &S, &S]).unwrap(), 20).unwrap();
        assert!((rps.l_min() - 1.0).abs() < 1e-12);
        assert!((rps.l_max() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn a_table_copy_in_another_order_has_the_same_lengths() {
        let vgt = Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap();
        let order = [5, 2, 7, 0, 3, 6, 1, 4];
        let copy = Module::from_table(
            order.iter().map(|&j| *vgt.frame(j)).collect(),
            order.iter().map(|&j| vgt.corners()[j].clone()).collect(),
        )
        .unwrap();
        assert!(!copy.has_actuators() && vgt.has_actuators());
        let (a, b) = (Manipulator::repeat(vgt, 20).unwrap(), Manipulator::repeat(copy, 20).unwrap());
        for (x, y) in [(a.l_min(), b.l_min()), (a.l_max(), b.l_max()), (a.reach(), b.reach())] {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
        // The paper's modules: the reach bound is exact.
        assert!((a.reach() - a.l_max()).abs() < 1e-12);
    }

    #[test]
    fn a_serial_arm_of_tables_is_as_long_as_its_links() {
        // A link of 0.08 turning by ±0.5 rad: every configuration has the
        // same offset, and its first and last configurations curl the chain.
        let (frames, corners) = [-0.5f64, 0.5]
            .iter()
            .map(|&q| {
                let tip = crate::frame::Vector::<2>::new(-0.08 * q.sin(), 0.08 * q.cos());
                let r = crate::frame::Rot::<2>::new(q.cos(), -q.sin(), q.sin(), q.cos());
                (Frame { r, b: tip }, vec![crate::frame::Vector::<2>::zeros(), tip])
            })
            .unzip();
        let m = Manipulator::repeat(Module::from_table(frames, corners).unwrap(), 15).unwrap();
        assert!((m.l_min() - 1.2).abs() < 1e-12 && (m.l_max() - 1.2).abs() < 1e-12 && (m.reach() - 1.2).abs() < 1e-12);
    }

    #[test]
    fn a_chain_too_short_to_normalise_by_is_refused() {
        let at = |x: f64| Frame { r: Rot::<2>::identity(), b: Vector::<2>::new(x, 0.0) };
        let module = |x: f64| Module::from_table(vec![at(x)], vec![vec![Vector::<2>::zeros()]]).unwrap();
        let e = Manipulator::repeat(module(1e-150), 1).unwrap_err().to_string();
        assert!(e.contains("L_min = 1e-150 is too small"), "{e}");
        // Below ~1e-154 a translation's square underflows: still refused for being short, not as ending at the base.
        let e = Manipulator::repeat(module(1e-300), 300).unwrap_err().to_string();
        assert!(e.starts_with("L_min = 2.99") && e.contains("e-298 is too small"), "{e}");
        let d = Manipulator::repeat(module(1e-100), 1).unwrap().metric(MAX_LENGTH).distance(&at(0.0), &at(MAX_LENGTH));
        assert!(d.is_finite() && d > 1e108, "{d}");
    }

    #[test]
    fn a_chain_reaching_beyond_the_length_bound_is_refused() {
        let at = |x: f64| Frame { r: Rot::<2>::identity(), b: Vector::<2>::new(0.0, x) };
        let link = Module::from_table(vec![at(1e8)], vec![vec![Vector::<2>::zeros()]]).unwrap();
        // Ten links reach 1e9 exactly: their end frame is still a target.
        assert_eq!(Manipulator::repeat(link.clone(), 10).unwrap().extent(), MAX_LENGTH);
        let e = Manipulator::repeat(link, 100).unwrap_err().to_string();
        assert!(e.contains("reach 1e10") && e.contains("reach bound 1e10") && e.contains("1e9"), "{e}");
    }

    #[test]
    fn module_frames_end_at_forward() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 5).unwrap();
        let c = [1, 6, 3, 0, 7];
        let frames = m.module_frames(&c);
        assert_eq!(frames.len(), 6);
        assert_eq!(frames[5], m.forward(&c));
        assert!(m.check_config(&[0, 8, 0, 0, 0]).is_err());
        assert!(m.check_config(&[0; 4]).is_err());
    }

    #[test]
    fn estimate_of_a_decided_chain_is_forward() {
        let m = Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), 4).unwrap();
        let c = [2, 5, 1, 7];
        let state: Vec<_> = c.iter().map(|&j| Some(j)).collect();
        for mean in [MeanMode::ModuleMeans, MeanMode::WorkspaceMean] {
            assert_eq!(m.estimate(&state, mean).unwrap(), m.forward(&c));
        }
        let undecided = vec![None; 4];
        let g = m.estimate(&undecided, MeanMode::WorkspaceMean).unwrap();
        assert!((g.r.determinant() - 1.0).abs() < 1e-12);
    }
}
