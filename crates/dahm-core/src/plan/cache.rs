//! What switch tests keep between calls, per distinct module of a
//! manipulator: each switch's certified profile, and the module's pose at
//! each instant sampled (with its hull, built on first use). A planner tests
//! the same switch of a module in many chains; the instants sampled are
//! dyadic, so they recur.

use std::collections::HashMap;
use std::sync::{Arc, OnceLock, RwLock};

use crate::error::{Error, Result};
use crate::frame::{Frame, Vector};
use crate::geometry::{Bodies, Outline};
use crate::module::Module;
use crate::plan::profile::Profile;

/// Instants up to this depth of halving (1024 per switch) are kept.
pub(crate) const KEPT_LEVEL: u32 = 10;

/// A module at one instant of a switch, as the obstacle tests see it.
#[derive(Debug)]
pub(crate) struct Sample<const D: usize> {
    pub frame: Frame<D>,
    corners: Vec<Vector<D>>,
    centre: Vector<D>,
    radius: f64,
    body: OnceLock<Bodies>,
}

impl<const D: usize> Sample<D> {
    /// Its bounding sphere by the rule of the states (docs/algorithm.md §3.3):
    /// C = b/2, R the farthest corner from C.
    fn new(frame: Frame<D>, corners: Vec<Vector<D>>) -> Self {
        let centre = frame.b / 2.0;
        let radius = corners.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
        Sample { frame, corners, centre, radius, body: OnceLock::new() }
    }

    pub(crate) fn outline(&self) -> Outline<'_, D> {
        Outline {
            centre: self.centre,
            radius: self.radius,
            corners: &self.corners,
            bodies: &self.body,
            all: std::slice::from_ref(&self.corners),
            index: 0,
        }
    }
}

/// One switch of one module, between configurations `lo < hi`, read from
/// `lo` to `hi`.
#[derive(Debug)]
pub(crate) struct Switch<const D: usize> {
    lo: usize,
    hi: usize,
    /// Its speeds, or why it is impossible.
    pub profile: std::result::Result<Profile, Error>,
    samples: RwLock<HashMap<u64, Arc<Sample<D>>>>,
}

impl<const D: usize> Switch<D> {
    /// The switch and its profile; an interrupted certificate is an error,
    /// not a verdict to keep.
    fn new(module: &Module<D>, lo: usize, hi: usize) -> Result<Self> {
        let profile = match module.profile(lo, hi) {
            Err(Error::Interrupted) => return Err(Error::Interrupted),
            other => other,
        };
        Ok(Switch { lo, hi, profile, samples: RwLock::new(HashMap::new()) })
    }

    /// The module at `s` (read from `lo`), kept when `keep`; an error when a
    /// 3-RPS assembly there is not on the certified branch.
    pub(crate) fn sample(&self, module: &Module<D>, s: f64, keep: bool) -> Result<Arc<Sample<D>>> {
        let key = s.to_bits();
        if let Some(found) = self.samples.read().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(found.clone());
        }
        let pose = module.pose_at(self.lo, self.hi, s)?;
        if let (Some(theta), Ok(profile)) = (pose.legs, &self.profile) {
            if !profile.leaf_at(s).and_then(|l| l.tube).is_some_and(|t| t.holds(&theta)) {
                return Err(Error::Geometry(format!(
                    "3-RPS: the assembly at s = {s} of the switch {} -> {} is not on its certified branch",
                    self.lo, self.hi
                )));
            }
        }
        let sample = Arc::new(Sample::new(pose.frame, pose.corners));
        if keep {
            let mut kept = self.samples.write().unwrap_or_else(|e| e.into_inner());
            return Ok(kept.entry(key).or_insert(sample).clone());
        }
        Ok(sample)
    }
}

/// The switches of one module, made on first use.
#[derive(Debug, Default)]
pub(crate) struct Switches<const D: usize> {
    made: RwLock<HashMap<(usize, usize), Arc<Switch<D>>>>,
}

impl<const D: usize> Switches<D> {
    /// The switch between `a` and `b` (either order).
    pub(crate) fn get(&self, module: &Module<D>, a: usize, b: usize) -> Result<Arc<Switch<D>>> {
        let key = (a.min(b), a.max(b));
        if let Some(found) = self.made.read().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(found.clone());
        }
        let switch = Arc::new(Switch::new(module, key.0, key.1)?);
        Ok(self.made.write().unwrap_or_else(|e| e.into_inner()).entry(key).or_insert(switch).clone())
    }
}
