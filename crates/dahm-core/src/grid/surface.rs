//! The occupied cells of a grid as few shapes to draw (the viewer): in 2D
//! the cells merged into rectangles, in 3D the outer faces of the occupied
//! region merged into rectangles (greedy meshing: each slice of faces is
//! covered by maximal rectangles), so that a 256³ field draws as thousands
//! of quads, not millions of cubes.

use crate::frame::Vector;

use super::ObstacleGrid;

/// A rectangle of the drawing: four corners in order around it.
pub type Quad<const D: usize> = [Vector<D>; 4];

/// Covers the true entries of a `rows × cols` mask with maximal rectangles,
/// greedily (the first true entry, extended along the row, then down):
/// `(row, col, height, width)` each.
fn rectangles(mask: &mut [bool], rows: usize, cols: usize) -> Vec<(usize, usize, usize, usize)> {
    let mut out = Vec::new();
    for r in 0..rows {
        let mut c = 0;
        while c < cols {
            if !mask[r * cols + c] {
                c += 1;
                continue;
            }
            let mut w = 1;
            while c + w < cols && mask[r * cols + c + w] {
                w += 1;
            }
            let mut h = 1;
            while r + h < rows && (c..c + w).all(|k| mask[(r + h) * cols + k]) {
                h += 1;
            }
            for rr in r..r + h {
                for k in c..c + w {
                    mask[rr * cols + k] = false;
                }
            }
            out.push((r, c, h, w));
            c += w;
        }
    }
    out
}

impl<const D: usize> ObstacleGrid<D> {
    /// The coordinate of cell boundary `i` along an axis.
    fn boundary(&self, i: usize) -> f64 {
        -self.half_size() + i as f64 * self.cell_size()
    }

    /// Whether cell `idx` (x first) is occupied; false outside the grid.
    fn occupied_at(&self, idx: [usize; 3]) -> bool {
        let n = self.n();
        let row = if D == 2 { idx[0] } else { idx[0] * n + idx[1] };
        self.bit(row, idx[D - 1])
    }

    /// The drawing of the occupied cells: in 2D rectangles covering them, in
    /// 3D rectangles covering the faces between an occupied cell and a free
    /// one (or the outside), in the case space's coordinates.
    pub fn surface(&self) -> Vec<Quad<D>> {
        let n = self.n();
        let point = |c: [f64; 3]| Vector::<D>::from_fn(|k, _| c[k]);
        if D == 2 {
            let mut mask: Vec<bool> = (0..n * n).map(|i| self.occupied_at([i / n, i % n, 0])).collect();
            return rectangles(&mut mask, n, n)
                .into_iter()
                .map(|(x, y, h, w)| {
                    let (x0, x1, y0, y1) =
                        (self.boundary(x), self.boundary(x + h), self.boundary(y), self.boundary(y + w));
                    [point([x0, y0, 0.0]), point([x1, y0, 0.0]), point([x1, y1, 0.0]), point([x0, y1, 0.0])]
                })
                .collect();
        }
        let mut quads = Vec::new();
        let mut mask = vec![false; n * n];
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for k in 0..=n {
                for side in [false, true] {
                    // side false: the face's cell is below k (k-1 occupied, k free), its normal +axis.
                    for a in 0..n {
                        for b in 0..n {
                            let cell = |t: usize| {
                                let mut idx = [0; 3];
                                idx[axis] = t;
                                idx[u] = a;
                                idx[v] = b;
                                self.occupied_at(idx)
                            };
                            let below = k > 0 && cell(k - 1);
                            let above = k < n && cell(k);
                            mask[a * n + b] = if side { above && !below } else { below && !above };
                        }
                    }
                    for (a, b, h, w) in rectangles(&mut mask, n, n) {
                        let corner = |da: usize, db: usize| {
                            let mut c = [0.0; 3];
                            c[axis] = self.boundary(k);
                            c[u] = self.boundary(a + da);
                            c[v] = self.boundary(b + db);
                            point(c)
                        };
                        quads.push([corner(0, 0), corner(h, 0), corner(h, w), corner(0, w)]);
                    }
                }
            }
        }
        quads
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_of_cells_is_one_rectangle_or_six_faces() {
        let n = 8;
        let occupied = |i: usize, j: usize, k: usize| (2..5).contains(&i) && (1..4).contains(&j) && (3..7).contains(&k);
        let occ3: Vec<bool> = (0..n * n * n).map(|c| occupied(c / (n * n), c / n % n, c % n)).collect();
        let grid = ObstacleGrid::<3>::new(occ3, n, 1.0).unwrap();
        let faces = grid.surface();
        assert_eq!(faces.len(), 6);
        let area: f64 = faces
            .iter()
            .map(|q| {
                let (e1, e2) = (q[1] - q[0], q[3] - q[0]);
                e1.cross(&e2).norm()
            })
            .sum();
        let d = grid.cell_size();
        assert!((area - 2.0 * d * d * (3.0 * 3.0 + 3.0 * 4.0 + 3.0 * 4.0)).abs() < 1e-12);
        let occ2: Vec<bool> = (0..n * n).map(|c| occupied(c / n, c % n, 4)).collect();
        let flat = ObstacleGrid::<2>::new(occ2, n, 1.0).unwrap();
        assert_eq!(flat.surface().len(), 1);
    }

    #[test]
    fn the_benchmark_fields_draw_as_few_faces() {
        let s = ObstacleGrid::<3>::s_field(80, 1.5).unwrap();
        let faces = s.surface();
        // The fence extruded along x: its outline of 2D edges, each one face.
        assert!(faces.len() < 200, "{}", faces.len());
        assert!(!ObstacleGrid::<2>::p_field(80, 1.5).unwrap().surface().is_empty());
    }
}
