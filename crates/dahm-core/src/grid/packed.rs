//! A grid's cells packed 8 a byte, the form pickles and .npz files hold
//! (docs/algorithm.md §15.2): C order, the first cell in a byte's highest bit
//! (NumPy's `packbits`), no padding between rows, every bit after the last
//! cell zero, so that equal grids pack to equal bytes. Packed and read a word
//! of a row at a time: the bools of a 1024³ grid took a second each way.

use super::ObstacleGrid;
use crate::error::{filled, invalid, reserve, Result};

impl<const D: usize> ObstacleGrid<D> {
    /// The cells packed 8 a byte, ⌈n^D / 8⌉ bytes.
    pub fn packed(&self) -> Result<Vec<u8>> {
        let cells = self.n.pow(D as u32);
        let mut out = reserve(cells.div_ceil(8), &|| format!("the packed cells of a grid of n = {} in {D}D", self.n))?;
        // The cells not yet written, from the highest bit down.
        let (mut pending, mut len) = (0u128, 0);
        for row in self.bits.chunks_exact(self.words_per_row) {
            for (w, &word) in row.iter().enumerate() {
                // A row's word holds its first cell in the lowest bit (and no bit beyond n).
                pending |= (u128::from(word.reverse_bits()) << 64) >> len;
                len += (self.n - 64 * w).min(64);
                if len >= 64 {
                    out.extend_from_slice(&((pending >> 64) as u64).to_be_bytes());
                    pending <<= 64;
                    len -= 64;
                }
            }
        }
        out.extend_from_slice(&((pending >> 64) as u64).to_be_bytes()[..len.div_ceil(8)]);
        Ok(out)
    }

    /// The grid of n cells per axis whose cells are `packed` (as
    /// [`ObstacleGrid::packed`] gives them); a wrong length or a bit set
    /// after the last cell is an error.
    pub fn from_packed(n: usize, half_size: f64, packed: &[u8]) -> Result<Self> {
        super::check_half_size(half_size)?;
        let cells = super::cell_count::<D>(n)?;
        if packed.len() != cells.div_ceil(8) {
            return Err(invalid!(
                "the packed cells of a grid of n = {n} in {D}D take {} bytes, got {}",
                cells.div_ceil(8),
                packed.len()
            ));
        }
        let used = cells % 8; // of the last byte's bits, from the highest
        if used != 0 && packed.last().is_some_and(|&last| last & (0xFF >> used) != 0) {
            return Err(invalid!(
                "the packed bits of a grid of {cells} cells set a bit after the last cell (those bits must be zero)"
            ));
        }
        let words_per_row = n.div_ceil(64);
        let mut bits =
            filled(cells / n * words_per_row, 0u64, &|| format!("a grid of n = {n} cells per axis in {D}D"))?;
        for (row, words) in bits.chunks_exact_mut(words_per_row).enumerate() {
            for (w, word) in words.iter_mut().enumerate() {
                let count = (n - 64 * w).min(64);
                let top = bits_from(packed, row * n + 64 * w) & !(u64::MAX.checked_shr(count as u32).unwrap_or(0));
                *word = top.reverse_bits();
            }
        }
        Self::with_bits(n, half_size, bits, Self::block_for(n))
    }
}

/// The 64 bits of `packed` from bit `start` on (highest first), zeros after its end.
#[inline]
fn bits_from(packed: &[u8], start: usize) -> u64 {
    let (byte, shift) = (start / 8, start % 8);
    if let Some(nine) = packed.get(byte..byte + 9) {
        // Away from the end, 8 bytes and the next one's high bits, without a copy of variable length.
        let mut eight = [0u8; 8];
        eight.copy_from_slice(&nine[..8]);
        let next = u64::from(nine[8]) << 56;
        return u64::from_be_bytes(eight) << shift | next.checked_shr(64 - shift as u32).unwrap_or(0);
    }
    let end = packed.len().min(byte + 9);
    let mut window = [0u8; 16];
    window[..end - byte].copy_from_slice(&packed[byte..end]);
    ((u128::from_be_bytes(window) << shift) >> 64) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packed cells are NumPy's packbits of the bools, for rows of a
    /// multiple of 64 cells, of 8, and of neither, and read back to the same grid.
    #[test]
    fn packed_cells_are_packbits_and_read_back() {
        let mut rng = crate::rng::SplitMix64::new(5);
        for n in [2usize, 6, 8, 10, 64, 66, 130] {
            let cells: Vec<bool> = (0..n * n).map(|_| rng.below(3) == 0).collect();
            let g = ObstacleGrid::<2>::new(cells.clone(), n, 1.0).unwrap();
            let want: Vec<u8> = cells
                .chunks(8)
                .map(|c| c.iter().enumerate().fold(0u8, |b, (k, &o)| b | (u8::from(o) << (7 - k))))
                .collect();
            let packed = g.packed().unwrap();
            assert_eq!(packed, want, "n = {n}");
            let back = ObstacleGrid::<2>::from_packed(n, 1.0, &packed).unwrap();
            assert!(back.same_cells(&g) && back.n_occupied() == g.n_occupied(), "n = {n}");
            assert_eq!(back.blocks, g.blocks);
        }
        let g = ObstacleGrid::<3>::from_cells(6, 1.0, [0, 7, 215]).unwrap();
        let back = ObstacleGrid::<3>::from_packed(6, 1.0, &g.packed().unwrap()).unwrap();
        assert_eq!(back.occupancy(), g.occupancy());
    }

    /// Packed cells of the wrong length, with a bit after the last cell, or
    /// of a bad n or half size are errors.
    #[test]
    fn bad_packed_cells_are_errors() {
        let packed = ObstacleGrid::<2>::from_cells(6, 1.0, [35]).unwrap().packed().unwrap();
        assert_eq!(packed.len(), 5);
        assert!(ObstacleGrid::<2>::from_packed(6, 1.0, &packed[..4]).is_err());
        assert!(ObstacleGrid::<2>::from_packed(6, 1.0, &[packed.clone(), vec![0]].concat()).is_err());
        let mut padded = packed.clone();
        padded[4] |= 1;
        let e = ObstacleGrid::<2>::from_packed(6, 1.0, &padded).unwrap_err();
        assert!(e.to_string().contains("after the last cell"), "{e}");
        assert!(ObstacleGrid::<2>::from_packed(7, 1.0, &packed).is_err());
        assert!(ObstacleGrid::<2>::from_packed(6, f64::NAN, &packed).is_err());
        assert!(ObstacleGrid::<3>::from_packed(1026, 1.0, &packed).is_err());
    }
}
