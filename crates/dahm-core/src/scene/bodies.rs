//! Module bodies as an offline table: per module and configuration, the
//! convex hull of its corner points in its base frame (docs/algorithm.md §13).

use std::sync::{Arc, RwLock};

use crate::frame::Vector;
use crate::module::Module;

use super::geometry::{Geo, Geometry};

/// The bodies of one module, one per configuration.
#[derive(Debug)]
pub struct Bodies<const D: usize>
where
    Geo<D>: Geometry<D>,
{
    /// The corners the hulls were built from, to recognise the module.
    corners: Vec<Vec<Vector<D>>>,
    hulls: Vec<<Geo<D> as Geometry<D>>::Shape>,
}

impl<const D: usize> Bodies<D>
where
    Geo<D>: Geometry<D>,
{
    /// The hulls of every configuration of `module`.
    pub fn new(module: &Module<D>) -> Self {
        let hulls = module
            .corners()
            .iter()
            .map(|c| Geo::<D>::hull(c).unwrap_or_else(|| Geo::<D>::union_of_simplices(c)))
            .collect();
        Bodies { corners: module.corners().to_vec(), hulls }
    }

    /// The body of configuration `j`.
    pub fn hull(&self, j: usize) -> &<Geo<D> as Geometry<D>>::Shape {
        &self.hulls[j]
    }
}

/// The most modules whose tables a scene keeps; beyond it the table starts
/// afresh (a scene usually serves one manipulator of a few distinct modules).
const KEPT: usize = 64;

/// The tables of the modules a scene has met, found by the module's address
/// and confirmed by its corners (so a reused address cannot mislead it).
#[derive(Debug, Default)]
pub struct BodyCache<const D: usize>
where
    Geo<D>: Geometry<D>,
{
    entries: RwLock<Vec<(usize, Arc<Bodies<D>>)>>,
}

impl<const D: usize> BodyCache<D>
where
    Geo<D>: Geometry<D>,
{
    /// Calls `f` with the body of `module` in configuration `j`, building
    /// the module's table on first use.
    pub fn with_hull<R>(
        &self,
        module: &Module<D>,
        j: usize,
        f: impl FnOnce(&<Geo<D> as Geometry<D>>::Shape) -> R,
    ) -> R {
        let key = module as *const Module<D> as usize;
        // The same address with the same corners of j has the same hull j.
        let matches = |b: &Bodies<D>| b.corners.get(j).map(Vec::as_slice) == Some(module.corners()[j].as_slice());
        {
            let entries = self.entries.read().unwrap();
            if let Some((_, b)) = entries.iter().find(|(k, b)| *k == key && matches(b)) {
                return f(b.hull(j));
            }
        }
        let bodies = Arc::new(Bodies::new(module));
        let out = f(bodies.hull(j));
        let mut entries = self.entries.write().unwrap();
        entries.retain(|(k, _)| *k != key);
        if entries.len() >= KEPT {
            entries.clear();
        }
        entries.push((key, bodies));
        out
    }
}
