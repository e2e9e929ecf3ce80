//! Conservative rasterisation (docs/algorithm.md §13): a cell is occupied
//! exactly when its closed box meets a solid. Blocks of cells are tested
//! whole and split only where a solid's boundary passes, so the cost grows
//! with the boundary's cells, not the volume's.

use crate::error::Result;
use crate::frame::{Frame, Vector};

use super::shape::{Fill, Solid};
use crate::geometry::{Geo, Geometry};

/// Closed boxes are grown by this fraction of a cell, so that a shape that
/// touches a cell's face exactly still occupies the cell whatever parry's
/// rounding says.
pub const TOUCH: f64 = 1e-9;

/// The case space `[-h, h]^D` cut into `n` cells per axis (§4).
#[derive(Debug, Clone, Copy)]
pub struct Cells {
    pub n: usize,
    pub half_size: f64,
    pub delta: f64,
}

impl Cells {
    /// `n` cells per axis (even) of `[-half_size, half_size]^D`.
    pub fn new(n: usize, half_size: f64) -> Self {
        Cells { n, half_size, delta: (2.0 * half_size) / n as f64 }
    }

    /// The closed box of cells `lo..=hi` per axis, grown by [`TOUCH`].
    pub fn block<const D: usize>(&self, lo: &[usize; D], hi: &[usize; D]) -> (Vector<D>, Vector<D>) {
        let grow = TOUCH * self.delta;
        let a = Vector::<D>::from_fn(|k, _| -self.half_size + lo[k] as f64 * self.delta - grow);
        let b = Vector::<D>::from_fn(|k, _| -self.half_size + (hi[k] + 1) as f64 * self.delta + grow);
        (a, b)
    }

    /// The cells whose closed boxes may meet `[lo, hi]`, or None.
    pub fn range<const D: usize>(&self, lo: &Vector<D>, hi: &Vector<D>) -> Option<([usize; D], [usize; D])> {
        let (mut a, mut b) = ([0; D], [0; D]);
        let last = (self.n - 1) as f64;
        for k in 0..D {
            let from = ((lo[k] + self.half_size) / self.delta - 1.0 - 2.0 * TOUCH).floor().max(0.0);
            let to = ((hi[k] + self.half_size) / self.delta + 2.0 * TOUCH).floor().min(last);
            if !(from <= to) {
                return None;
            }
            (a[k], b[k]) = (from as usize, to as usize);
        }
        Some((a, b))
    }
}

/// A closed axis-aligned box as a parry shape and placement.
pub fn box_shape<const D: usize>(
    lo: &Vector<D>,
    hi: &Vector<D>,
) -> (<Geo<D> as Geometry<D>>::Pose, <Geo<D> as Geometry<D>>::Shape)
where
    Geo<D>: Geometry<D>,
{
    let centre = Frame { r: crate::frame::Rot::<D>::identity(), b: (lo + hi) / 2.0 };
    (Geo::<D>::pose(&centre), Geo::<D>::cuboid(&((hi - lo) / 2.0)))
}

impl<const D: usize> Solid<D>
where
    Geo<D>: Geometry<D>,
{
    /// Whether the solid meets a convex body (placed shape) whose vertex
    /// `inside` is one of its points.
    pub fn meets(
        &self,
        pose: &<Geo<D> as Geometry<D>>::Pose,
        body: &<Geo<D> as Geometry<D>>::Shape,
        inside: &Vector<D>,
    ) -> bool {
        if Geo::<D>::intersects(pose, body, &self.pose, &self.shape) {
            return true;
        }
        // Off the surface, the body is wholly inside or outside the solid,
        // and the solid wholly inside or outside the body.
        self.fill == Fill::Surface
            && (Geo::<D>::contains(&self.pose, &self.shape, inside) || Geo::<D>::contains(pose, body, &self.point))
    }

    /// How the closed box `[lo, hi]` (placed shape `pose`, `body`) lies
    /// against the solid, with one surface test for a mesh.
    fn classify(
        &self,
        lo: &Vector<D>,
        hi: &Vector<D>,
        pose: &<Geo<D> as Geometry<D>>::Pose,
        body: &<Geo<D> as Geometry<D>>::Shape,
    ) -> Place {
        let crosses = Geo::<D>::intersects(pose, body, &self.pose, &self.shape);
        match self.fill {
            Fill::Solid if !crosses => Place::Miss,
            Fill::Solid if self.convex && corners_inside(self, lo, hi) => Place::Inside,
            Fill::Solid => Place::Partial,
            Fill::Surface if crosses => Place::Partial,
            // Off the surface the box is wholly inside or outside the solid.
            Fill::Surface if Geo::<D>::contains(&self.pose, &self.shape, &((lo + hi) / 2.0)) => Place::Inside,
            Fill::Surface if Geo::<D>::contains(pose, body, &self.point) => Place::Partial,
            Fill::Surface => Place::Miss,
        }
    }
}

/// Where a box of cells lies against a solid.
enum Place {
    Miss,
    Inside,
    /// It meets the solid and is not known to lie inside it.
    Partial,
}

/// Whether every corner of `[lo, hi]` lies in the (convex) solid.
fn corners_inside<const D: usize>(solid: &Solid<D>, lo: &Vector<D>, hi: &Vector<D>) -> bool
where
    Geo<D>: Geometry<D>,
{
    (0..1usize << D).all(|c| {
        let corner = Vector::<D>::from_fn(|k, _| if c >> k & 1 == 1 { hi[k] } else { lo[k] });
        Geo::<D>::contains(&solid.pose, &solid.shape, &corner)
    })
}

/// Marks in `occupancy` (C order, x first) every cell whose closed box meets
/// the solid. A fine grid of a curved shape takes a second or more, so each
/// block tested is a unit of work that a stop request ends (docs/algorithm.md §15.1).
pub fn rasterise<const D: usize>(cells: &Cells, solid: &Solid<D>, occupancy: &mut [bool]) -> Result<()>
where
    Geo<D>: Geometry<D>,
{
    match cells.range(&solid.lo, &solid.hi) {
        Some((lo, hi)) => visit(cells, solid, lo, hi, occupancy),
        None => Ok(()),
    }
}

fn visit<const D: usize>(
    cells: &Cells,
    solid: &Solid<D>,
    lo: [usize; D],
    hi: [usize; D],
    occupancy: &mut [bool],
) -> Result<()>
where
    Geo<D>: Geometry<D>,
{
    crate::interrupt::check()?;
    let (a, b) = cells.block(&lo, &hi);
    let (pose, body) = box_shape(&a, &b);
    match solid.classify(&a, &b, &pose, &body) {
        Place::Miss => return Ok(()),
        Place::Inside => {
            fill(cells.n, &lo, &hi, occupancy);
            return Ok(());
        }
        Place::Partial if (0..D).all(|k| lo[k] == hi[k]) => {
            fill(cells.n, &lo, &hi, occupancy);
            return Ok(());
        }
        Place::Partial => {}
    }
    // Split the longest side in two.
    let k = (0..D).max_by_key(|&k| hi[k] - lo[k]).unwrap();
    let mid = (lo[k] + hi[k]) / 2;
    let (mut hi1, mut lo2) = (hi, lo);
    hi1[k] = mid;
    lo2[k] = mid + 1;
    visit(cells, solid, lo, hi1, occupancy)?;
    visit(cells, solid, lo2, hi, occupancy)
}

fn fill<const D: usize>(n: usize, lo: &[usize; D], hi: &[usize; D], occupancy: &mut [bool]) {
    let mut idx = *lo;
    loop {
        let linear = idx.iter().fold(0, |acc, &i| acc * n + i);
        occupancy[linear] = true;
        let mut k = D;
        loop {
            if k == 0 {
                return;
            }
            k -= 1;
            if idx[k] < hi[k] {
                idx[k] += 1;
                break;
            }
            idx[k] = lo[k];
        }
    }
}
