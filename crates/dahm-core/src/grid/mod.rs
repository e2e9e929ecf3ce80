//! The case space and obstacle matrix [2.2.2.1] on a Cartesian grid
//! (docs/algorithm.md §4), stored one bit a cell so that 512³ grids fit, with
//! a summed-area table of occupied cells per block: per cell (exact O(1) box
//! queries) up to 2^25 entries (256³), per 8³ block beyond, where a box query is
//! O(1) in free space and scans its rows of bits otherwise.

mod benchmark_fields;
mod collision;
mod packed;
mod surface;

pub use surface::Quad;

use crate::error::{filled, invalid, Result};
use crate::frame::{Vector, MAX_LENGTH, MIN_LENGTH};

/// Inclusive cell index ranges `[lo, hi]` along each axis.
pub type Area<const D: usize> = [(usize, usize); D];

/// Cells per axis of a summary block on large grids: a box query first asks
/// the block summary whether any covering block holds an occupied cell, so
/// boxes in free space cost O(1); only the others scan their rows of bits.
const BLOCK: usize = 8;

/// Up to this many summary entries the summary is per cell (blocks of one
/// cell, 128 MiB at most): every box query is then exact in O(1), as fast as
/// the paper's grids need.
const CELL_SUMMARY_LIMIT: usize = 1 << 25;

/// The occupancy of the case space, one bit a cell.
#[derive(Debug, Clone)]
pub struct ObstacleGrid<const D: usize> {
    n: usize,
    half_size: f64,
    delta: f64,
    /// Bits in C order (`[ix, iy]` / `[ix, iy, iz]`, the last axis fastest),
    /// each row along the last axis padded to whole words.
    bits: Vec<u64>,
    words_per_row: usize,
    /// `(nb+1)^D` prefix sums of the occupied cells per block (`nb` blocks
    /// of `block` cells per axis), shifted by one block per axis.
    blocks: Vec<u32>,
    block: usize,
    nb: usize,
    occupied: usize,
}

/// The 8 cells of each byte of a row's bits, lowest bit first.
const BYTE_CELLS: [[bool; 8]; 256] = {
    let mut table = [[false; 8]; 256];
    let mut byte = 0;
    while byte < 256 {
        let mut k = 0;
        while k < 8 {
            table[byte][k] = byte >> k & 1 == 1;
            k += 1;
        }
        byte += 1;
    }
    table
};

/// The most cells a grid may have (1024³): its bits then take 128 MiB.
pub const MAX_CELLS: usize = 1 << 30;

/// Checks the half size h of a case space: a length from [`MIN_LENGTH`] to
/// [`MAX_LENGTH`], so that every cell of every accepted grid is a normal
/// floating-point length and the grid's test stays conservative.
pub fn check_half_size(half_size: f64) -> Result<()> {
    if !(MIN_LENGTH..=MAX_LENGTH).contains(&half_size) {
        return Err(invalid!(
            "half_size must be a length from {MIN_LENGTH:e} to {MAX_LENGTH:e}, got {half_size:?} \
             (cells smaller or larger lose the precision that keeps the grid's test conservative)"
        ));
    }
    Ok(())
}

/// Checks a number of divisions per axis and returns the number of cells.
pub fn cell_count<const D: usize>(n: usize) -> Result<usize> {
    if n == 0 || !n.is_multiple_of(2) {
        return Err(invalid!("the grid needs an even number n of divisions per axis, got n = {n}"));
    }
    match n.checked_pow(D as u32) {
        Some(cells) if cells <= MAX_CELLS => Ok(cells),
        _ => Err(invalid!("a grid of n = {n} divisions per axis in {D}D is too large (at most {MAX_CELLS} cells)")),
    }
}

impl<const D: usize> ObstacleGrid<D> {
    /// A grid from one bool per cell in C order (`[ix, iy(, iz)]`, x first).
    pub fn new(occupancy: Vec<bool>, n: usize, half_size: f64) -> Result<Self> {
        let cells = cell_count::<D>(n)?;
        if occupancy.len() != cells {
            return Err(invalid!("occupancy must hold n^{D} = {cells} cells, got {}", occupancy.len()));
        }
        Self::from_cells(n, half_size, occupancy.iter().enumerate().filter(|(_, &o)| o).map(|(i, _)| i))
    }

    /// A grid from the linear (C order) indices of its occupied cells.
    pub fn from_cells(n: usize, half_size: f64, occupied: impl IntoIterator<Item = usize>) -> Result<Self> {
        Self::with_blocks(n, half_size, occupied, Self::block_for(n))
    }

    /// The summary block side for n cells per axis: one cell while the
    /// summary fits [`CELL_SUMMARY_LIMIT`].
    fn block_for(n: usize) -> usize {
        if (n + 1).pow(D as u32) <= CELL_SUMMARY_LIMIT {
            1
        } else {
            BLOCK
        }
    }

    /// [`ObstacleGrid::from_cells`] with summary blocks of `block` cells per axis.
    fn with_blocks(n: usize, half_size: f64, occupied: impl IntoIterator<Item = usize>, block: usize) -> Result<Self> {
        // Beyond MAX_LENGTH a cell's size (or a module's cell index) loses the
        // precision that keeps the module-area test conservative; below
        // MIN_LENGTH cells approach the subnormal numbers, where it loses it too.
        check_half_size(half_size)?;
        let cells = cell_count::<D>(n)?;
        let words_per_row = n.div_ceil(64);
        let mut bits =
            filled(cells / n * words_per_row, 0u64, &|| format!("a grid of n = {n} cells per axis in {D}D"))?;
        for i in occupied {
            if i >= cells {
                return Err(invalid!("cell index {i} is outside a grid of {cells} cells"));
            }
            let (row, t) = (i / n, i % n);
            bits[row * words_per_row + t / 64] |= 1 << (t % 64);
        }
        Self::with_bits(n, half_size, bits, block)
    }

    /// The grid of rows of bits (each padded to whole words, no bit set
    /// beyond n) for an n and a half size already checked.
    fn with_bits(n: usize, half_size: f64, bits: Vec<u64>, block: usize) -> Result<Self> {
        let words_per_row = n.div_ceil(64);
        let nb = n.div_ceil(block);
        let mut grid = ObstacleGrid {
            n,
            half_size,
            delta: (2.0 * half_size) / n as f64,
            bits,
            words_per_row,
            blocks: Vec::new(),
            block,
            nb,
            occupied: 0,
        };
        grid.blocks = grid.block_table()?;
        grid.occupied = grid.bits.iter().map(|w| w.count_ones() as usize).sum();
        Ok(grid)
    }

    /// The divisions n per axis.
    pub fn n(&self) -> usize {
        self.n
    }
    /// h of the case space `[-h, h]^D`.
    pub fn half_size(&self) -> f64 {
        self.half_size
    }
    /// The side Δ = 2h/n of a cell.
    pub fn cell_size(&self) -> f64 {
        self.delta
    }
    /// One bool per cell in C order.
    pub fn occupancy(&self) -> Vec<bool> {
        let mut cells = Vec::with_capacity(self.n.pow(D as u32));
        (0..self.rows()).for_each(|row| self.push_row(row, &mut cells));
        cells
    }
    /// [`ObstacleGrid::occupancy`] in memory asked for without aborting
    /// (a grid's bools take 8 times its bits), stopped between rows by a
    /// stop request (Ctrl-C): 2^30 cells take a second or so.
    pub fn try_occupancy(&self) -> Result<Vec<bool>> {
        let what = || format!("the occupancy of a grid of n = {} in {D}D", self.n);
        let mut cells = crate::error::reserve(self.n.pow(D as u32), &what)?;
        for row in 0..self.rows() {
            crate::interrupt::check()?;
            self.push_row(row, &mut cells);
        }
        Ok(cells)
    }
    /// Whether two grids of one dimension have the same n and the same
    /// occupied cells (their half sizes aside), from their bits.
    pub fn same_cells(&self, other: &Self) -> bool {
        // Bits beyond n in a row's last word are never set: equal cells are equal words.
        self.n == other.n && self.bits == other.bits
    }
    fn rows(&self) -> usize {
        self.n.pow(D as u32 - 1)
    }
    /// Appends a row's cells (along the last axis) to `cells`, 8 a byte of its bits.
    fn push_row(&self, row: usize, cells: &mut Vec<bool>) {
        let words = &self.bits[row * self.words_per_row..][..self.words_per_row];
        let eight = |k: usize| &BYTE_CELLS[(words[k / 8] >> (8 * (k % 8))) as u8 as usize];
        (0..self.n / 8).for_each(|k| cells.extend_from_slice(eight(k)));
        if !self.n.is_multiple_of(8) {
            cells.extend_from_slice(&eight(self.n / 8)[..self.n % 8]);
        }
    }
    /// The number of occupied cells.
    pub fn n_occupied(&self) -> usize {
        self.occupied
    }
    /// Bytes held by the grid's tables.
    pub fn memory_bytes(&self) -> usize {
        self.bits.len() * 8 + self.blocks.len() * 4
    }

    #[inline]
    fn bit(&self, row: usize, t: usize) -> bool {
        self.bits[row * self.words_per_row + t / 64] >> (t % 64) & 1 == 1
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

    /// Whether an area holds an occupied cell.
    #[inline]
    pub fn any_occupied_in(&self, area: &Area<D>) -> bool {
        let covering = self.blocks_occupied(area);
        covering > 0 && (self.block == 1 || self.rows_of(area).any(|(row, lo, hi)| self.row_count(row, lo, hi) > 0))
    }

    /// The number of occupied cells in an area.
    #[inline]
    pub fn occupied_in(&self, area: &Area<D>) -> u32 {
        let covering = self.blocks_occupied(area);
        if covering == 0 || self.block == 1 {
            return covering;
        }
        self.rows_of(area).map(|(row, lo, hi)| self.row_count(row, lo, hi)).sum()
    }

    /// Linear indices of the occupied cells of an area (for C*).
    pub fn occupied_cells(&self, area: &Area<D>, out: &mut Vec<usize>) {
        if self.blocks_occupied(area) == 0 {
            return;
        }
        for (row, lo, hi) in self.rows_of(area) {
            for t in lo..=hi {
                if self.bit(row, t) {
                    out.push(row * self.n + t);
                }
            }
        }
    }

    /// Occupied cells in the rows `row` between `lo` and `hi` (inclusive).
    #[inline]
    fn row_count(&self, row: usize, lo: usize, hi: usize) -> u32 {
        let base = row * self.words_per_row;
        let mut count = 0;
        for w in lo / 64..=hi / 64 {
            let from = if w == lo / 64 { lo % 64 } else { 0 };
            let to = if w == hi / 64 { hi % 64 } else { 63 };
            let mask = (u64::MAX >> (63 - to)) & (u64::MAX << from);
            count += (self.bits[base + w] & mask).count_ones();
        }
        count
    }

    /// The rows of an area: (row index, lo, hi) along the last axis.
    fn rows_of(&self, area: &Area<D>) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        let (lo, hi) = area[D - 1];
        let mut idx = [0usize; D];
        for k in 0..D - 1 {
            idx[k] = area[k].0;
        }
        let mut done = false;
        let area = *area;
        std::iter::from_fn(move || {
            if done {
                return None;
            }
            let row = idx[..D - 1].iter().fold(0, |acc, &i| acc * self.n + i);
            // Odometer over the leading axes, the last of them fastest.
            done = true;
            for k in (0..D - 1).rev() {
                if idx[k] < area[k].1 {
                    idx[k] += 1;
                    done = false;
                    break;
                }
                idx[k] = area[k].0;
            }
            Some((row, lo, hi))
        })
    }

    /// Occupied cells in the blocks that cover an area (0 means none in it).
    #[inline]
    fn blocks_occupied(&self, area: &Area<D>) -> u32 {
        let side = self.nb + 1;
        let mut total: i64 = 0;
        for corner in 0..(1usize << D) {
            let mut index = 0;
            let mut sign = 1i64;
            for (k, &(lo, hi)) in area.iter().enumerate() {
                let take_hi = corner >> k & 1 == 1;
                index = index * side + if take_hi { hi / self.block + 1 } else { lo / self.block };
                if !take_hi {
                    sign = -sign;
                }
            }
            total += sign * self.blocks[index] as i64;
        }
        total as u32
    }

    /// Counts per block, turned into prefix sums by a running sum along
    /// each axis in turn.
    fn block_table(&self) -> Result<Vec<u32>> {
        let (n, side, block) = (self.n, self.nb + 1, self.block);
        let mut table = filled(side.pow(D as u32), 0u32, &|| format!("the block table of a grid of n = {n} in {D}D"))?;
        for (row, words) in self.bits.chunks_exact(self.words_per_row).enumerate() {
            // The blocks of the row's leading indices; its cell t adds t / block + 1.
            let (mut rest, mut first, mut stride) = (row, 0, side);
            for _ in 0..D - 1 {
                first += (rest % n / block + 1) * stride;
                rest /= n;
                stride *= side;
            }
            for (w, &word) in words.iter().enumerate() {
                let mut word = word;
                while word != 0 {
                    let t = w * 64 + word.trailing_zeros() as usize;
                    word &= word - 1;
                    table[first + t / block + 1] += 1;
                }
            }
        }
        // Axis strides: the last axis has stride 1 in this layout. Each run of
        // `side` entries along the axis is summed in place, skipping its first
        // (the shifted zero); no division per entry (two per entry took a
        // second on 4097² entries, as long as the rest of a grid's build).
        let mut stride = 1;
        for _ in 0..D {
            for run in table.chunks_exact_mut(stride * side) {
                for i in stride..run.len() {
                    run[i] += run[i - stride];
                }
            }
            stride *= side;
        }
        Ok(table)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Occupied cells of an area counted directly from the bools.
    fn direct_count<const D: usize>(occ: &[bool], n: usize, area: &Area<D>) -> usize {
        (0..occ.len())
            .filter(|&i| {
                let mut rest = i;
                let mut inside = true;
                for k in (0..D).rev() {
                    let c = rest % n;
                    rest /= n;
                    inside &= area[k].0 <= c && c <= area[k].1;
                }
                inside && occ[i]
            })
            .count()
    }

    /// Half sizes whose cells are not normal lengths are refused, and the
    /// limits themselves accepted.
    #[test]
    fn half_sizes_outside_the_lengths_are_refused() {
        for h in [0.0, -1.0, 5e-324, 1e-300, 1e-10, 1.1e9, 1e308, f64::INFINITY, f64::NAN] {
            assert!(ObstacleGrid::<2>::new(vec![false; 4], 2, h).is_err(), "{h}");
        }
        for h in [MIN_LENGTH, 1.0, MAX_LENGTH] {
            assert!(ObstacleGrid::<3>::new(vec![false; 8], 2, h).is_ok(), "{h}");
        }
    }

    /// A grid's cells read back whole, for rows of a multiple of 8 cells, of
    /// 64, and of neither (a last byte or word partly used); grids of the
    /// same cells are the same, one cell apart they are not.
    #[test]
    fn occupancy_reads_back_and_compares_by_cells() {
        let mut rng = crate::rng::SplitMix64::new(3);
        for n in [2usize, 6, 8, 34, 64, 130] {
            let cells: Vec<bool> = (0..n * n).map(|_| rng.below(3) == 0).collect();
            let g = ObstacleGrid::<2>::new(cells.clone(), n, 1.0).unwrap();
            assert_eq!(g.occupancy(), cells);
            assert!(g.same_cells(&ObstacleGrid::<2>::new(cells.clone(), n, 2.0).unwrap()));
            let mut flipped = cells.clone();
            flipped[n * n - 1] ^= true;
            assert!(!g.same_cells(&ObstacleGrid::<2>::new(flipped, n, 1.0).unwrap()));
        }
        let a = ObstacleGrid::<2>::empty(8, 1.0).unwrap();
        assert!(!a.same_cells(&ObstacleGrid::<2>::empty(10, 1.0).unwrap()));
    }

    /// At the limits of what is accepted (tiny and huge case spaces, coarse
    /// and fine grids), a box around any point of a cell covers that cell:
    /// the module-area test stays conservative.
    #[test]
    fn areas_cover_their_own_cells_at_the_limits() {
        let mut rng = crate::rng::SplitMix64::new(11);
        for &h in &[1e-9, 1e-3, 1.0, 1.5, 1e6, MAX_LENGTH] {
            for &n in &[2usize, 32, 1024] {
                let grid = ObstacleGrid::<2>::empty(n, h).unwrap();
                let d = grid.cell_size();
                assert!(d.is_finite() && d > 0.0);
                for _ in 0..200 {
                    let cell = [rng.below(n), rng.below(n)];
                    // A point strictly inside the cell's half-open interval (lo, hi].
                    let p = Vector::<2>::from_fn(|k, _| {
                        -h + (cell[k] as f64 + 0.001 + 0.998 * rng.below(1000) as f64 / 1000.0) * d
                    });
                    let radius = d * rng.below(3) as f64 / 4.0;
                    let area = grid.area(&p, radius).expect("a point of the grid covers a cell");
                    for k in 0..2 {
                        assert!(
                            area[k].0 <= cell[k] && cell[k] <= area[k].1,
                            "h {h}, n {n}, cell {cell:?}, area {area:?}"
                        );
                    }
                }
            }
        }
        assert!(ObstacleGrid::<2>::empty(32, 1e308).is_err());
        assert!(ObstacleGrid::<2>::empty(32, f64::INFINITY).is_err());
    }

    proptest! {
            #[test]
        fn box_queries_match_a_direct_count_3d(
            cells in prop::collection::vec(prop::bool::weighted(0.05), 10 * 10 * 10),
            a in prop::array::uniform3(0usize..10), b in prop::array::uniform3(0usize..10),
        ) {
            let area = [0, 1, 2].map(|k| (a[k].min(b[k]), a[k].max(b[k])));
            let want = direct_count(&cells, 10, &area);
            let occupied = cells.iter().enumerate().filter(|(_, &c)| c).map(|(i, _)| i);
            for block in [1, BLOCK] {
                let g = ObstacleGrid::<3>::with_blocks(10, 1.0, occupied.clone(), block).unwrap();
                let mut found = Vec::new();
                g.occupied_cells(&area, &mut found);
                prop_assert_eq!(g.occupied_in(&area) as usize, want);
                prop_assert_eq!(found.len(), want);
                prop_assert!(found.iter().all(|&i| cells[i]));
                prop_assert_eq!(g.any_occupied_in(&area), want > 0);
                prop_assert_eq!(g.occupancy(), cells.clone());
            }
        }

        #[test]
        fn box_queries_match_a_direct_count_2d_across_words(
            cells in prop::collection::vec(prop::bool::weighted(0.02), 130 * 130),
            a in prop::array::uniform2(0usize..130), b in prop::array::uniform2(0usize..130),
        ) {
            let area = [0, 1].map(|k| (a[k].min(b[k]), a[k].max(b[k])));
            let want = direct_count(&cells, 130, &area);
            let occupied = cells.iter().enumerate().filter(|(_, &c)| c).map(|(i, _)| i);
            for block in [1, BLOCK] {
                let g = ObstacleGrid::<2>::with_blocks(130, 1.0, occupied.clone(), block).unwrap();
                prop_assert_eq!(g.occupied_in(&area) as usize, want);
                prop_assert_eq!(g.any_occupied_in(&area), want > 0);
                prop_assert_eq!(g.n_occupied(), cells.iter().filter(|&&c| c).count());
            }
        }
    }

    #[test]
    fn a_512_cube_fits_in_little_memory() {
        let n = 512;
        let g = ObstacleGrid::<3>::from_cells(n, 1.5, [0, n * n * n - 1, 12345678]).unwrap();
        assert!(g.memory_bytes() < 20 << 20, "{} bytes", g.memory_bytes());
        assert_eq!(g.n_occupied(), 3);
        assert!(g.any_occupied_in(&[(0, 0), (0, 0), (0, 0)]));
        assert!(!g.any_occupied_in(&[(1, 100), (1, 100), (1, 100)]));
        assert!(ObstacleGrid::<3>::from_cells(n, 1.5, [n * n * n]).is_err());
        assert!(cell_count::<3>(1026).is_err());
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
