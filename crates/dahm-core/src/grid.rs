//! The case space and obstacle matrix [2.2.2.1] on a Cartesian grid, with a
//! summed-area table so that a module area's query costs O(1) whatever its
//! size (SPEC 4).

use crate::error::{invalid, Result};
use crate::frame::Vector;

/// Inclusive cell index ranges `[lo, hi]` along each axis.
pub type Area<const D: usize> = [(usize, usize); D];

#[derive(Debug, Clone)]
pub struct ObstacleGrid<const D: usize> {
    n: usize,
    half_size: f64,
    delta: f64,
    /// Row-major (C order): `[ix, iy]` / `[ix, iy, iz]`, x first.
    occupancy: Vec<bool>,
    /// `(n+1)^D` prefix sums of the occupancy, shifted by one cell per axis.
    summed: Vec<u32>,
}

/// The most cells a grid may have: the summed-area table takes 4 bytes per
/// cell, so this bounds a grid's memory near 700 MB.
pub const MAX_CELLS: usize = 1 << 27;

/// Checks a number of divisions per axis and returns the number of cells.
pub fn cell_count<const D: usize>(n: usize) -> Result<usize> {
    if n == 0 || !n.is_multiple_of(2) {
        return Err(invalid!("the grid needs an even number n of divisions per axis, got n = {n}"));
    }
    match (n + 1).checked_pow(D as u32) {
        Some(cells) if cells <= MAX_CELLS => Ok(n.pow(D as u32)),
        _ => Err(invalid!("a grid of n = {n} divisions per axis in {D}D is too large (at most {MAX_CELLS} cells)")),
    }
}

impl<const D: usize> ObstacleGrid<D> {
    pub fn new(occupancy: Vec<bool>, n: usize, half_size: f64) -> Result<Self> {
        if !(half_size.is_finite() && half_size > 0.0) {
            return Err(invalid!("half_size must be a positive finite length, got {half_size}"));
        }
        let cells = cell_count::<D>(n)?;
        if occupancy.len() != cells {
            return Err(invalid!("occupancy must hold n^{D} = {cells} cells, got {}", occupancy.len()));
        }
        let summed = summed_area_table::<D>(&occupancy, n);
        Ok(ObstacleGrid { n, half_size, delta: (2.0 * half_size) / n as f64, occupancy, summed })
    }

    pub fn n(&self) -> usize {
        self.n
    }
    pub fn half_size(&self) -> f64 {
        self.half_size
    }
    pub fn occupancy(&self) -> &[bool] {
        &self.occupancy
    }
    pub fn n_occupied(&self) -> usize {
        *self.summed.last().unwrap() as usize
    }

    /// The cells covered by the box `[center - radius, center + radius]`
    /// [B.2.4], or None when it covers no cell of the grid.
    #[inline]
    pub fn area(&self, center: &Vector<D>, radius: f64) -> Option<Area<D>> {
        let offset = (self.n / 2) as f64 - 1.0;
        let last = (self.n - 1) as f64;
        let mut area = [(0, 0); D];
        for (k, range) in area.iter_mut().enumerate() {
            let lo = ((center[k] - radius) / self.delta).ceil() + offset;
            let hi = ((center[k] + radius) / self.delta).ceil() + offset;
            let (lo, hi) = (lo.max(0.0), hi.min(last));
            if !(lo <= hi) {
                return None;
            }
            *range = (lo as usize, hi as usize);
        }
        Some(area)
    }

    /// The number of occupied cells in an area, from the summed-area table.
    #[inline]
    pub fn occupied_in(&self, area: &Area<D>) -> u32 {
        let side = self.n + 1;
        let mut total: i64 = 0;
        for corner in 0..(1usize << D) {
            let mut index = 0;
            let mut sign = 1i64;
            for (k, &(lo, hi)) in area.iter().enumerate() {
                let take_hi = corner >> k & 1 == 1;
                index = index * side + if take_hi { hi + 1 } else { lo };
                if !take_hi {
                    sign = -sign;
                }
            }
            total += sign * self.summed[index] as i64;
        }
        total as u32
    }

    /// Linear indices of the occupied cells of an area (for C*).
    pub fn occupied_cells(&self, area: &Area<D>, out: &mut Vec<usize>) {
        let mut idx = [0usize; D];
        for (k, &(lo, _)) in area.iter().enumerate() {
            idx[k] = lo;
        }
        loop {
            let linear = idx.iter().fold(0, |acc, &i| acc * self.n + i);
            if self.occupancy[linear] {
                out.push(linear);
            }
            // Odometer increment, last axis fastest.
            let mut k = D;
            loop {
                if k == 0 {
                    return;
                }
                k -= 1;
                if idx[k] < area[k].1 {
                    idx[k] += 1;
                    break;
                }
                idx[k] = area[k].0;
            }
        }
    }
}

fn summed_area_table<const D: usize>(occupancy: &[bool], n: usize) -> Vec<u32> {
    let side = n + 1;
    let mut table = vec![0u32; side.pow(D as u32)];
    for (linear, _) in occupancy.iter().enumerate().filter(|(_, &o)| o) {
        let mut rest = linear;
        let mut index = 0;
        let mut stride = 1;
        for _ in 0..D {
            index += (rest % n + 1) * stride;
            rest /= n;
            stride *= side;
        }
        table[index] = 1;
    }
    // A running sum along each axis in turn turns counts into prefix sums.
    let mut stride = 1;
    for _ in 0..D {
        for i in 0..table.len() {
            if (i / stride) % side != 0 {
                table[i] += table[i - stride];
            }
        }
        stride *= side;
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn summed_area_matches_a_direct_count(
            cells in prop::collection::vec(any::<bool>(), 6 * 6 * 6),
            a in prop::array::uniform3(0usize..6), b in prop::array::uniform3(0usize..6),
        ) {
            let g = ObstacleGrid::<3>::new(cells, 6, 1.0).unwrap();
            let area = [0, 1, 2].map(|k| (a[k].min(b[k]), a[k].max(b[k])));
            let mut found = Vec::new();
            g.occupied_cells(&area, &mut found);
            prop_assert_eq!(g.occupied_in(&area) as usize, found.len());
        }
    }

    #[test]
    fn area_follows_the_ceil_rule() {
        // n = 4, h = 1: cells (-1,-0.5], (-0.5,0], (0,0.5], (0.5,1].
        let g = ObstacleGrid::<2>::new(vec![false; 16], 4, 1.0).unwrap();
        let a = g.area(&Vector::<2>::new(0.1, -0.7), 0.05).unwrap();
        assert_eq!(a, [(2, 2), (0, 0)]);
        // A box ending exactly on a cell boundary does not enter the next cell.
        let a = g.area(&Vector::<2>::new(0.25, 0.25), 0.25).unwrap();
        assert_eq!(a, [(1, 2), (1, 2)]);
        assert!(g.area(&Vector::<2>::new(3.0, 0.0), 0.1).is_none());
        assert!(ObstacleGrid::<2>::new(vec![false; 9], 3, 1.0).is_err());
        assert!(ObstacleGrid::<2>::new(vec![false; 16], 4, 0.0).is_err());
    }
}
