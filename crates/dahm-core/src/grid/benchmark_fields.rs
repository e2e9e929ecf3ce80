//! The paper's benchmark obstacle fields [4.1], cell for cell as docs/algorithm.md §4.

use crate::error::{invalid, Result};
use crate::grid::{cell_count, ObstacleGrid};

fn check_n<const D: usize>(n: usize) -> Result<()> {
    if n < 32 || !n.is_multiple_of(2) {
        return Err(invalid!("benchmark fields need an even n >= 32, got n = {n}"));
    }
    cell_count::<D>(n).map(|_| ())
}

/// Plus shapes every 10 cells, centred at (5 + 10a, 5 + 10b).
fn p_field_2d(n: usize) -> Vec<bool> {
    let mut occ = vec![false; n * n];
    let centres: Vec<usize> = (5..=n - 2).step_by(10).collect();
    for &x in &centres {
        for &y in &centres {
            for (dx, dy) in [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (ix, iy) = ((x as i64 + dx) as usize, (y as i64 + dy) as usize);
                occ[ix * n + iy] = true;
            }
        }
    }
    occ
}

/// A square fence 12 cells from the base, 3 thick, open at its corners.
fn s_field_2d(n: usize) -> Vec<bool> {
    let c = (n / 2) as i64;
    let within = |v: i64, lo: i64, hi: i64| (c + lo..=c + hi).contains(&v);
    let wall = |v: i64| within(v, 12, 14) || within(v, -15, -13);
    let span = |v: i64| within(v, -15, 14);
    let corner = |v: i64| within(v, 11, 15) || within(v, -16, -12);
    let mut occ = vec![false; n * n];
    for ix in 0..n as i64 {
        for iy in 0..n as i64 {
            let fence = (wall(ix) && span(iy)) || (wall(iy) && span(ix));
            let opening = corner(ix) && corner(iy);
            occ[(ix * n as i64 + iy) as usize] = fence && !opening;
        }
    }
    occ
}

/// 2D fields as they are; 3D: `occ3[ix, iy, iz] = occ2[iy, iz]`.
fn extrude<const D: usize>(occ2: Vec<bool>, n: usize) -> Vec<bool> {
    if D == 2 {
        return occ2;
    }
    (0..n).flat_map(|_| occ2.iter().copied()).collect()
}

impl<const D: usize> ObstacleGrid<D> {
    /// The paper's P-field [4.1]: plus shapes every 10 cells (an easy field); in 3D extruded along x. Needs an even n >= 32.
    pub fn p_field(n: usize, half_size: f64) -> Result<Self> {
        check_n::<D>(n)?;
        ObstacleGrid::new(extrude::<D>(p_field_2d(n), n), n, half_size)
    }

    /// The paper's S-field [4.1]: a square fence around the base, open at its corners (a hard field); in 3D extruded along x. Needs an even n >= 32.
    pub fn s_field(n: usize, half_size: f64) -> Result<Self> {
        check_n::<D>(n)?;
        ObstacleGrid::new(extrude::<D>(s_field_2d(n), n), n, half_size)
    }

    /// A grid of `n` cells per axis with no occupied cell.
    pub fn empty(n: usize, half_size: f64) -> Result<Self> {
        ObstacleGrid::new(vec![false; cell_count::<D>(n)?], n, half_size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_field_sizes() {
        let p = ObstacleGrid::<2>::p_field(80, 1.5).unwrap();
        assert_eq!(p.n_occupied(), 64 * 5);
        let s = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
        // Four walls of 30 × 3 cells share four 3 × 3 corner blocks; each 5 × 5
        // opening clears its block and the 2 × 3 wall ends beside it (15 cells).
        let fence = 4 * 30 * 3 - 4 * 9;
        assert_eq!(s.n_occupied(), fence - 4 * 15);
        let s3 = ObstacleGrid::<3>::s_field(80, 1.5).unwrap();
        assert_eq!(s3.n_occupied(), 80 * s.n_occupied());
        assert!(ObstacleGrid::<2>::p_field(30, 1.5).is_err());
    }
}
