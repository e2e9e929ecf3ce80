//! The paper's benchmark obstacle fields [4.1], cell for cell as docs/algorithm.md §4.

use crate::error::{invalid, Result};
use crate::grid::{cell_count, ObstacleGrid};

fn check_n<const D: usize>(n: usize) -> Result<()> {
    if n < 32 || !n.is_multiple_of(2) {
        return Err(invalid!("benchmark fields need an even n >= 32, got n = {n}"));
    }
    cell_count::<D>(n).map(|_| ())
}

/// Plus shapes every 10 cells, centred at (5 + 10a, 5 + 10b): the occupied
/// `(ix, iy)`, listed rather than held as n² bools (n = 2^15 is a legal 2D grid).
fn p_field_2d(n: usize) -> impl Iterator<Item = (usize, usize)> + Clone {
    let centres = (5..=n - 2).step_by(10);
    centres.clone().flat_map(move |x| {
        centres.clone().flat_map(move |y| {
            [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)]
                .map(|(dx, dy): (i64, i64)| ((x as i64 + dx) as usize, (y as i64 + dy) as usize))
        })
    })
}

/// A square fence 12 cells from the base, 3 thick, open at its corners: the
/// occupied `(ix, iy)`, all within 16 cells of the centre.
fn s_field_2d(n: usize) -> impl Iterator<Item = (usize, usize)> + Clone {
    let c = (n / 2) as i64;
    let within = move |v: i64, lo: i64, hi: i64| (c + lo..=c + hi).contains(&v);
    let wall = move |v: i64| within(v, 12, 14) || within(v, -15, -13);
    let span = move |v: i64| within(v, -15, 14);
    let corner = move |v: i64| within(v, 11, 15) || within(v, -16, -12);
    let window = c - 16..c + 16;
    window.clone().flat_map(move |ix| window.clone().map(move |iy| (ix, iy))).filter_map(move |(ix, iy)| {
        let fence = (wall(ix) && span(iy)) || (wall(iy) && span(ix));
        let opening = corner(ix) && corner(iy);
        (fence && !opening).then_some((ix as usize, iy as usize))
    })
}

/// The linear indices of a 2D field's cells; in 3D `occ3[ix, iy, iz] = occ2[iy, iz]`.
fn extrude<const D: usize>(
    occ2: impl Iterator<Item = (usize, usize)> + Clone,
    n: usize,
) -> impl Iterator<Item = usize> {
    let layers = if D == 2 { 1 } else { n };
    (0..layers).flat_map(move |x| occ2.clone().map(move |(a, b)| (x * n + a) * n + b))
}

impl<const D: usize> ObstacleGrid<D> {
    /// The paper's P-field [4.1]: plus shapes every 10 cells (an easy field); in 3D extruded along x. Needs an even n >= 32.
    pub fn p_field(n: usize, half_size: f64) -> Result<Self> {
        check_n::<D>(n)?;
        ObstacleGrid::from_cells(n, half_size, extrude::<D>(p_field_2d(n), n))
    }

    /// The paper's S-field [4.1]: a square fence around the base, open at its corners (a hard field); in 3D extruded along x. Needs an even n >= 32.
    pub fn s_field(n: usize, half_size: f64) -> Result<Self> {
        check_n::<D>(n)?;
        ObstacleGrid::from_cells(n, half_size, extrude::<D>(s_field_2d(n), n))
    }

    /// A grid of `n` cells per axis with no occupied cell.
    pub fn empty(n: usize, half_size: f64) -> Result<Self> {
        cell_count::<D>(n)?;
        ObstacleGrid::from_cells(n, half_size, [])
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
