//! A module and its offline tables [3.1]: per configuration j the end frame
//! g_j, the centre C_j, the radius R_j, the module's mean frame [App. B],
//! and its body (the convex hull of its corners, docs/algorithm.md §13).

// The assembly geometry is reused by the switching motion (crate::plan).
pub(crate) mod rps;
pub(crate) mod vgt;

use std::sync::OnceLock;

use crate::error::{invalid, Result};
use crate::frame::{polar, Frame, Rot, Vector, MAX_LENGTH};
use crate::geometry::{Bodies, Geo, Geometry, Outline};

/// How a module was built: from actuators (with the geometry that assembles
/// it from any lengths) or from a table of configurations.
#[derive(Debug, Clone, PartialEq)]
pub enum Build {
    /// Given by its end frames and corners: no actuators.
    Table,
    /// A VGT module: its fixed link and the states of AD, AC, BC.
    Vgt {
        /// The length of the fixed links AB and CD.
        link: f64,
        /// The sorted states of AD, AC and BC.
        states: [Vec<f64>; 3],
    },
    /// A 3-RPS module: its circumradii and the states of its three legs.
    Rps {
        /// The base's circumradius.
        a: f64,
        /// The plate's circumradius.
        b: f64,
        /// The sorted states of legs 1, 2 and 3.
        states: [Vec<f64>; 3],
    },
}

/// One module: per configuration its end frame and corner points in its base frame, and the offline tables built from them.
#[derive(Debug, Clone)]
pub struct Module<const D: usize> {
    frames: Vec<Frame<D>>,
    corners: Vec<Vec<Vector<D>>>,
    centers: Vec<Vector<D>>,
    radii: Vec<f64>,
    mean: Frame<D>,
    mean_unprojected: Frame<D>,
    build: Build,
    /// Built on first use (a module whose bodies are never asked for pays nothing).
    bodies: OnceLock<Bodies>,
}

impl<const D: usize> Module<D> {
    /// A module given by one end frame and a set of corner points per
    /// configuration, both in the module's base frame. During a switch its
    /// end frame follows the constant-twist path and its corners move
    /// linearly, paired by index (docs/algorithm.md §17.1).
    pub fn from_table(frames: Vec<Frame<D>>, corners: Vec<Vec<Vector<D>>>) -> Result<Self> {
        if frames.is_empty() {
            return Err(invalid!("a module needs at least one configuration"));
        }
        if frames.len() > MAX_MODULE_CONFIGS {
            return Err(invalid!(
                "a module may have at most {MAX_MODULE_CONFIGS} configurations, got {}",
                frames.len()
            ));
        }
        if corners.len() != frames.len() {
            return Err(invalid!(
                "corners must give one point set per configuration: {} frames but {} corner sets",
                frames.len(),
                corners.len()
            ));
        }
        if let Some(j) = corners.iter().position(|c| c.is_empty()) {
            return Err(invalid!("corners of configuration {j} are empty"));
        }
        if corners.iter().flatten().any(|p| p.iter().any(|v| !(v.abs() <= crate::frame::MAX_LENGTH))) {
            return Err(invalid!(
                "corners must have finite coordinates of magnitude at most {:e}",
                crate::frame::MAX_LENGTH
            ));
        }
        let centers: Vec<Vector<D>> = frames.iter().map(|g| g.b / 2.0).collect();
        let radii =
            corners.iter().zip(&centers).map(|(cs, c)| cs.iter().map(|p| (p - c).norm()).fold(0.0, f64::max)).collect();
        let n = frames.len() as f64;
        let b_m = frames.iter().map(|g| g.b).sum::<Vector<D>>() / n;
        let m = frames.iter().map(|g| g.r).sum::<Rot<D>>() / n;
        let mean_unprojected = Frame { r: m, b: b_m };
        let mean = Frame { r: polar(&m)?, b: b_m };
        Ok(Module {
            frames,
            corners,
            centers,
            radii,
            mean,
            mean_unprojected,
            build: Build::Table,
            bodies: OnceLock::new(),
        })
    }

    /// Builds a module from its actuators' states: `assemble` gives the end
    /// frame and corners for one combination of lengths, numbered as docs/algorithm.md §2.
    pub(crate) fn from_actuators<const A: usize>(
        actuators: &[Vec<f64>; A],
        build: Build,
        assemble: impl Fn([f64; A]) -> Result<(Frame<D>, Vec<Vector<D>>)>,
    ) -> Result<Self> {
        // The number of configurations before any is made: a module of too
        // many states is refused, not allocated.
        let total =
            actuators.iter().try_fold(1usize, |t, a| t.checked_mul(a.len()).filter(|&t| t <= MAX_MODULE_CONFIGS));
        if total.is_none() {
            let counts: Vec<String> = actuators.iter().map(|a| a.len().to_string()).collect();
            return Err(invalid!(
                "a module may have at most {MAX_MODULE_CONFIGS} configurations, its actuators' states give {} = {}",
                counts.join("·"),
                exact_product(actuators.iter().map(|a| a.len() as u64))
            ));
        }
        let (frames, corners) =
            configurations(actuators).into_iter().map(assemble).collect::<Result<Vec<_>>>()?.into_iter().unzip();
        Ok(Module { build, ..Module::from_table(frames, corners)? })
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        D
    }
    /// The number of configurations J.
    pub fn n_configs(&self) -> usize {
        self.frames.len()
    }
    /// The end frame g_j of each configuration, in the module's base frame.
    pub fn frames(&self) -> &[Frame<D>] {
        &self.frames
    }
    /// Whether the module was built from actuators (a VGT or 3-RPS module),
    /// not given as a table: its configuration 0 then has every actuator at
    /// its smallest state and its last configuration every one at its largest.
    pub fn has_actuators(&self) -> bool {
        self.build != Build::Table
    }

    /// How the module was built (its actuators' geometry and states).
    pub(crate) fn build(&self) -> &Build {
        &self.build
    }

    /// Configuration `j` as the obstacle tests see it: its bounding sphere,
    /// corners and body.
    pub fn outline(&self, j: usize) -> Outline<'_, D> {
        Outline {
            centre: self.centers[j],
            radius: self.radii[j],
            corners: &self.corners[j],
            bodies: &self.bodies,
            all: &self.corners,
            index: j,
        }
    }

    /// The bodies of every configuration, built on first use.
    pub(crate) fn bodies(&self) -> &Bodies {
        self.bodies.get_or_init(|| Bodies::of(&self.corners))
    }

    /// The body of configuration `j` in the module's base frame: the convex
    /// hull of its corners (a flat hull as the union of its simplices).
    pub fn body(&self, j: usize) -> &<Geo<D> as Geometry<D>>::Shape
    where
        Geo<D>: Geometry<D>,
    {
        Geo::<D>::body(self.bodies(), j)
    }

    /// The end frame g_j of configuration `j`.
    pub fn frame(&self, j: usize) -> &Frame<D> {
        &self.frames[j]
    }
    /// The corner points of each configuration, in the module's base frame.
    pub fn corners(&self) -> &[Vec<Vector<D>>] {
        &self.corners
    }
    /// The centre C_j = b_j / 2 of each configuration.
    pub fn centers(&self) -> &[Vector<D>] {
        &self.centers
    }
    /// The radius R_j of each configuration: the largest distance from C_j to a corner.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }
    /// `g_mean = (b_m, polar(M))`.
    pub fn mean_frame(&self) -> &Frame<D> {
        &self.mean
    }
    /// `[[M, b_m], [0, 1]]`, the workspace-mean estimate's contribution.
    pub fn mean_unprojected(&self) -> &Frame<D> {
        &self.mean_unprojected
    }
}

/// Checks and sorts the discrete states of one actuator (docs/algorithm.md §2).
/// The shortest length a module is built of (a VGT's link, an actuator's
/// state, a 3-RPS radius): far below any chain whose distances stay finite
/// (L_min, §15.3), far above 1e-154, where the squares of its assembly
/// underflow and triangles that close would seem not to.
pub const MIN_MODULE_LENGTH: f64 = 1e-100;

/// Whether a module may be built of length `v` (from [`MIN_MODULE_LENGTH`] to [`MAX_LENGTH`]).
pub(crate) fn is_module_length(v: f64) -> bool {
    (MIN_MODULE_LENGTH..=MAX_LENGTH).contains(&v)
}

pub(crate) fn actuator_states(name: &str, states: &[f64]) -> Result<Vec<f64>> {
    if states.is_empty() {
        return Err(invalid!("{name} needs at least one state"));
    }
    if let Some(s) = states.iter().find(|s| !is_module_length(**s)) {
        return Err(invalid!("{name} states must be lengths from {MIN_MODULE_LENGTH:e} to {MAX_LENGTH:e}, got {s:?}"));
    }
    let mut sorted = states.to_vec();
    sorted.sort_by(f64::total_cmp);
    // The first repeated value and its count, not the list: a list of any
    // length is named in one short line.
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        let count = states.iter().filter(|s| **s == w[0]).count();
        return Err(invalid!("{name} has duplicate states: {:?} appears {count} times", w[0]));
    }
    Ok(sorted)
}

/// The most configurations a module may have (far beyond the paper's 8):
/// its tables, and every search over its configurations, stay small.
pub const MAX_MODULE_CONFIGS: usize = 1 << 16;

/// A product of counts, exactly, in decimal (however large: a manipulator's
/// number of configurations is often beyond 64 bits).
pub fn exact_product(counts: impl IntoIterator<Item = u64>) -> String {
    // Little-endian limbs of 10^9.
    const BASE: u128 = 1_000_000_000;
    let mut limbs: Vec<u128> = vec![1];
    for c in counts {
        let mut carry = 0u128;
        for limb in limbs.iter_mut() {
            let v = *limb * c as u128 + carry;
            *limb = v % BASE;
            carry = v / BASE;
        }
        while carry > 0 {
            limbs.push(carry % BASE);
            carry /= BASE;
        }
        if c == 0 {
            limbs = vec![0];
        }
    }
    let mut out = limbs.last().map(|v| v.to_string()).unwrap_or_default();
    for limb in limbs.iter().rev().skip(1) {
        out.push_str(&format!("{limb:09}"));
    }
    out
}

/// Every combination of actuator states in the numbering of docs/algorithm.md §2: mixed
/// radix, the first actuator most significant.
pub(crate) fn configurations<const A: usize>(actuators: &[Vec<f64>; A]) -> Vec<[f64; A]> {
    let total: usize = actuators.iter().map(Vec::len).product();
    (0..total)
        .map(|j| {
            let mut rest = j;
            let mut lengths = [0.0; A];
            for i in (0..A).rev() {
                let n = actuators[i].len();
                lengths[i] = actuators[i][rest % n];
                rest /= n;
            }
            lengths
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_are_exact() {
        assert_eq!(exact_product([8; 20]), "1152921504606846976");
        assert_eq!(exact_product([]), "1");
        assert_eq!(exact_product([3, 0, 5]), "0");
        assert_eq!(exact_product([1_000_000_000, 1_000_000_000]), "1000000000000000000");
        assert_eq!(exact_product([2; 100]), "1267650600228229401496703205376");
    }

    #[test]
    fn too_many_configurations_are_refused_before_they_are_made() {
        let states: Vec<f64> = (1..=100).map(|k| 1.0 + k as f64 * 1e-3).collect();
        let e = Module::vgt(1.0, &states, &states, &states).unwrap_err().to_string();
        assert!(e.contains("100·100·100 = 1000000"), "{e}");
    }

    #[test]
    fn mixed_radix_first_actuator_most_significant() {
        let c = configurations(&[vec![1.0, 2.0], vec![10.0, 20.0, 30.0]]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], [1.0, 10.0]);
        assert_eq!(c[1], [1.0, 20.0]);
        assert_eq!(c[3], [2.0, 10.0]);
        assert_eq!(c[5], [2.0, 30.0]);
    }

    #[test]
    fn states_are_sorted_and_checked() {
        assert_eq!(actuator_states("x", &[2.0, 1.0]).unwrap(), vec![1.0, 2.0]);
        assert!(actuator_states("x", &[1.0, 1.0]).is_err());
        // A long list is named by its first repeated value, not echoed.
        let many = [vec![0.5, 0.25, 0.125], vec![0.05; 100_000]].concat();
        let e = actuator_states("ad", &many).unwrap_err().to_string();
        assert!(e.ends_with("ad has duplicate states: 0.05 appears 100000 times"), "{e}");
        assert!(actuator_states("x", &[0.0, 1.0]).is_err());
        assert!(actuator_states("x", &[]).is_err());
        assert!(actuator_states("x", &[f64::NAN]).is_err());
    }
}
