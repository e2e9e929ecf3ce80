//! How a module moves while it switches from configuration a to b
//! (docs/algorithm.md §17.1), and how fast (§17.2).
//!
//! A module built from actuators moves every actuator at once, each
//! linearly in length, and is assembled at every s by the geometry that
//! builds its states (so s = 0 and s = 1 are its configurations a and b, bit
//! for bit). A table module's end frame follows the constant-twist path and
//! its corners move linearly, paired by index. A switch and its reverse are
//! one motion: `transition(b, a, s)` is `transition(a, b, 1 - s)`.

use crate::error::{invalid, Error, Result};
use crate::frame::{Frame, Vector};
use crate::module::{rps, vgt, Build, Module};
use crate::plan::profile::{Leaf, Motion, Profile, Speeds};
use crate::plan::twist::{exp, inverse, log};

/// The same frame and points read in another (equal) dimension.
fn recast<const E: usize, const D: usize>(g: &Frame<E>, points: &[Vector<E>]) -> (Frame<D>, Vec<Vector<D>>) {
    let frame =
        Frame { r: crate::frame::Rot::<D>::from_fn(|i, j| g.r[(i, j)]), b: Vector::<D>::from_fn(|i, _| g.b[i]) };
    (frame, points.iter().map(|p| Vector::<D>::from_fn(|i, _| p[i])).collect())
}

/// The lengths of an actuator module's configuration `j` (mixed radix, the
/// first actuator most significant, docs/algorithm.md §2.1).
fn lengths(states: &[Vec<f64>; 3], j: usize) -> [f64; 3] {
    let mut rest = j;
    let mut out = [0.0; 3];
    for i in (0..3).rev() {
        let n = states[i].len();
        out[i] = states[i][rest % n];
        rest /= n;
    }
    out
}

/// `(1 - s)·x + s·y`, exactly x at s = 0 and exactly y at s = 1.
fn lerp(x: &[f64; 3], y: &[f64; 3], s: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| (1.0 - s) * x[i] + s * y[i])
}

/// A module at one instant of a switch.
pub(crate) struct Pose<const D: usize> {
    /// The end frame, in the module's base frame.
    pub frame: Frame<D>,
    /// The corner points, in the module's base frame.
    pub corners: Vec<Vector<D>>,
    /// A 3-RPS module's leg angles (to check that they are on the
    /// certified branch).
    pub legs: Option<[f64; 3]>,
}

impl<const D: usize> Module<D> {
    fn check_states(&self, a: usize, b: usize) -> Result<()> {
        let n = self.n_configs();
        if a >= n || b >= n {
            return Err(invalid!("a switch needs two configurations of the {n} of the module, got {a} and {b}"));
        }
        Ok(())
    }

    /// The module during the switch from configuration `a` to `b` at `s` in
    /// [0, 1] (docs/algorithm.md §17.1): its end frame and corner points in
    /// its base frame. An Error::Geometry when it cannot be assembled there.
    pub fn transition(&self, a: usize, b: usize, s: f64) -> Result<(Frame<D>, Vec<Vector<D>>)> {
        self.check_states(a, b)?;
        if !(0.0..=1.0).contains(&s) {
            return Err(invalid!("s must be in [0, 1], got {s:?}"));
        }
        self.pose_at(a, b, s).map(|p| (p.frame, p.corners))
    }

    /// Whether the switch from `a` to `b` is possible: an Error::Geometry
    /// naming it when the module cannot be assembled throughout (for a
    /// 3-RPS module: when that cannot be certified, docs/algorithm.md §17.2).
    /// Every switch of a VGT or a table module is possible.
    pub fn check_switch(&self, a: usize, b: usize) -> Result<()> {
        self.check_states(a, b)?;
        self.profile(a, b).map(|_| ())
    }

    /// A bound on how far the module moves during `[s0, s1]` of the switch
    /// from `a` to `b` (docs/algorithm.md §17.2), between any two instants
    /// of it. For a 3-RPS module each call certifies the whole switch.
    pub fn motion_bound(&self, a: usize, b: usize, s0: f64, s1: f64) -> Result<Motion> {
        self.check_states(a, b)?;
        if !(0.0 <= s0 && s0 <= s1 && s1 <= 1.0) {
            return Err(invalid!("need 0 <= s0 <= s1 <= 1, got [{s0}, {s1}]"));
        }
        let profile = self.profile(a, b)?;
        Ok(if a <= b { profile.motion(s0, s1) } else { profile.motion(1.0 - s1, 1.0 - s0) })
    }

    /// The speeds of the switch between `a` and `b`, read from the lower
    /// configuration to the higher (the motion is the same either way).
    pub(crate) fn profile(&self, a: usize, b: usize) -> Result<Profile> {
        let (lo, hi) = (a.min(b), a.max(b));
        if lo == hi {
            return Ok(Profile::still());
        }
        let named = |e: Error| match e {
            Error::Geometry(why) => Error::Geometry(format!("the switch {a} -> {b} is impossible: {why}")),
            other => other,
        };
        match self.build() {
            Build::Vgt { link, states } => crate::plan::vgt::profile(*link, lengths(states, lo), lengths(states, hi)),
            Build::Rps { a: ra, b: rb, states } => {
                crate::plan::rps::profile(*ra, *rb, lengths(states, lo), lengths(states, hi))
            }
            Build::Table => Ok(self.table_profile(lo, hi)),
        }
        .map_err(named)
    }

    /// The module at `s` of the switch from `a` to `b`.
    pub(crate) fn pose_at(&self, a: usize, b: usize, s: f64) -> Result<Pose<D>> {
        if a > b {
            return self.pose_at(b, a, 1.0 - s);
        }
        let state = |j: usize| Pose { frame: *self.frame(j), corners: self.corners()[j].clone(), legs: None };
        if a == b {
            return Ok(state(a));
        }
        match self.build() {
            Build::Vgt { link, states } => {
                let [ad, ac, bc] = lerp(&lengths(states, a), &lengths(states, b), s);
                let (g, corners) = vgt::assemble(*link, ad, ac, bc)?;
                let (frame, corners) = recast(&g, &corners);
                Ok(Pose { frame, corners, legs: None })
            }
            Build::Rps { a: ra, b: rb, states } => {
                let l = lerp(&lengths(states, a), &lengths(states, b), s);
                let theta = rps::leg_angles(*ra, *rb, l)?;
                let (g, corners) = rps::place(*ra, l, theta);
                let (frame, corners) = recast(&g, &corners);
                Ok(Pose { frame, corners, legs: Some(theta) })
            }
            // The ends exactly: the path's exp(log(·)) is exact only to rounding.
            Build::Table if s <= 0.0 => Ok(state(a)),
            Build::Table if s >= 1.0 => Ok(state(b)),
            Build::Table => {
                let ga = self.frame(a);
                let frame = ga.compose(&exp(&log(&inverse(ga).compose(self.frame(b))), s));
                let corners =
                    paired(&self.corners()[a], &self.corners()[b]).map(|(p, q)| p * (1.0 - s) + q * s).collect();
                Ok(Pose { frame, corners, legs: None })
            }
        }
    }

    /// A table module's speeds are constant: the twist's, and each paired
    /// corner's straight line.
    fn table_profile(&self, a: usize, b: usize) -> Profile {
        let xi = log(&inverse(self.frame(a)).compose(self.frame(b)));
        let corners = paired(&self.corners()[a], &self.corners()[b]).map(|(p, q)| (q - p).norm()).fold(0.0, f64::max);
        let grow = 1.0 + 1e-12;
        let speeds = Speeds { origin: xi.speed() * grow, angle: xi.turn() * grow, corners: corners * grow };
        Profile::new(vec![Leaf { s0: 0.0, s1: 1.0, speeds, tube: None }])
    }
}

/// The corners of two configurations paired by index; the shorter list
/// repeats its last corner (docs/algorithm.md §17.1).
fn paired<'a, const D: usize>(
    a: &'a [Vector<D>],
    b: &'a [Vector<D>],
) -> impl Iterator<Item = (&'a Vector<D>, &'a Vector<D>)> + 'a {
    (0..a.len().max(b.len())).map(move |k| (&a[k.min(a.len() - 1)], &b[k.min(b.len() - 1)]))
}
