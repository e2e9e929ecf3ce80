//! The occupied cells of a grid as few shapes to draw (the viewer and the
//! pictures): in 2D the cells merged into rectangles, in 3D the outer faces
//! of the occupied region merged into rectangles (greedy meshing: each
//! slice of faces is covered by maximal rectangles), so that a 256³ field
//! draws as thousands of quads, not millions of cubes. A picture asks for
//! the faces within its axes' box that face its camera, split into those
//! that hide none of the chain and those that would (drawn cut away).

use crate::error::{invalid, Result};
use crate::frame::Vector;

use super::ObstacleGrid;

/// A rectangle of the drawing: four corners in order around it.
pub type Quad<const D: usize> = [Vector<D>; 4];

/// Covers the true entries of a `rows × cols` mask with maximal rectangles
/// of at most `cap` entries a side, greedily (the first true entry,
/// extended along the row, then down): `(row, col, height, width)` each;
/// a stop request (Ctrl-C) is checked every row.
fn rectangles(mask: &mut [bool], rows: usize, cols: usize, cap: usize) -> Result<Vec<(usize, usize, usize, usize)>> {
    let mut out = Vec::new();
    for r in 0..rows {
        crate::interrupt::check()?;
        let mut c = 0;
        while c < cols {
            if !mask[r * cols + c] {
                c += 1;
                continue;
            }
            let mut w = 1;
            while c + w < cols && w < cap && mask[r * cols + c + w] {
                w += 1;
            }
            let mut h = 1;
            while r + h < rows && h < cap && (c..c + w).all(|k| mask[(r + h) * cols + k]) {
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
    Ok(out)
}

/// The part of a grid drawn: the cells meeting the box `[lo, hi]`, their
/// faces cut to it, merged into rectangles of at most `cap` cells a side.
struct Window<const D: usize> {
    lo: Vector<D>,
    hi: Vector<D>,
    cap: usize,
}

/// A camera: only faces turned towards `direction` (a face turned away is
/// hidden by the cells' own faces), and those within a cell of where a ray
/// from a sample point towards the camera crosses their plane cut away.
struct View<'a> {
    direction: Vector<3>,
    samples: &'a [Vector<3>],
}

impl<const D: usize> ObstacleGrid<D> {
    /// The coordinate of cell boundary `i` along an axis.
    fn boundary(&self, i: usize) -> f64 {
        -self.half_size() + i as f64 * self.cell_size()
    }

    /// Whether cell `idx` (x first) is occupied.
    fn occupied_at(&self, idx: [usize; 3]) -> bool {
        let n = self.n();
        let row = if D == 2 { idx[0] } else { idx[0] * n + idx[1] };
        self.bit(row, idx[D - 1])
    }

    /// The cell `index` holding coordinate `x` (unclamped: may lie outside the grid).
    fn cell_of(&self, x: f64) -> i64 {
        ((x + self.half_size()) / self.cell_size()).floor() as i64
    }

    /// The drawing of the occupied cells: in 2D rectangles covering them, in
    /// 3D rectangles covering the faces between an occupied cell and a free
    /// one (or the outside), in the case space's coordinates; stopped by a
    /// stop request (Ctrl-C: a 1024³ grid's faces take seconds).
    pub fn surface(&self) -> Result<Vec<Quad<D>>> {
        let h = self.half_size();
        let whole = Window { lo: Vector::repeat(-h), hi: Vector::repeat(h), cap: usize::MAX };
        Ok(self.faces(&whole, None)?.0)
    }

    /// The quads of `window` (cells outside it count as free), as (solid,
    /// cut): without a view all solid; with one only the 3D faces turned
    /// towards it, those near a sample's ray cut. A stop request is checked
    /// every row of cells.
    fn faces(&self, window: &Window<D>, view: Option<&View<'_>>) -> Result<(Vec<Quad<D>>, Vec<Quad<D>>)> {
        let (n, cs) = (self.n() as f64, self.cell_size());
        let mut a0 = [0usize; 3];
        let mut a1 = [0usize; 3];
        for k in 0..D {
            let h = self.half_size();
            a0[k] = ((window.lo[k] + h) / cs).floor().clamp(0.0, n) as usize;
            a1[k] = ((window.hi[k] + h) / cs).ceil().clamp(0.0, n) as usize;
        }
        let clip = |c: [f64; 3]| Vector::<D>::from_fn(|k, _| c[k].clamp(window.lo[k], window.hi[k]));
        if D == 2 {
            let (rows, cols) = (a1[0].saturating_sub(a0[0]), a1[1].saturating_sub(a0[1]));
            let mut mask = Vec::with_capacity(rows * cols);
            for r in 0..rows {
                crate::interrupt::check()?;
                mask.extend((0..cols).map(|c| self.occupied_at([a0[0] + r, a0[1] + c, 0])));
            }
            let quads = rectangles(&mut mask, rows, cols, window.cap)?
                .into_iter()
                .map(|(r, c, h, w)| {
                    let (x0, x1) = (self.boundary(a0[0] + r), self.boundary(a0[0] + r + h));
                    let (y0, y1) = (self.boundary(a0[1] + c), self.boundary(a0[1] + c + w));
                    [clip([x0, y0, 0.0]), clip([x1, y0, 0.0]), clip([x1, y1, 0.0]), clip([x0, y1, 0.0])]
                })
                .collect();
            return Ok((quads, Vec::new()));
        }
        let (mut solid, mut cut) = (Vec::new(), Vec::new());
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let (rows, cols) = (a1[u].saturating_sub(a0[u]), a1[v].saturating_sub(a0[v]));
            if rows == 0 || cols == 0 || a1[axis] <= a0[axis] {
                continue;
            }
            let mut face = vec![false; rows * cols];
            let mut hidden = vec![false; rows * cols];
            let mut part = vec![false; rows * cols];
            // The cells of the slices either side of plane k (below: k-1, above: k),
            // each slice read once and kept for the next plane (free outside the window).
            let (mut below, mut above) = (vec![false; rows * cols], vec![false; rows * cols]);
            for k in a0[axis]..=a1[axis] {
                let plane = self.boundary(k);
                if let Some(view) = view {
                    self.mark_hidden(&mut hidden, view, axis, plane, [a0[u], a0[v]], [rows, cols]);
                }
                for a in 0..rows {
                    crate::interrupt::check()?;
                    for b in 0..cols {
                        let mut idx = [0; 3];
                        idx[axis] = k;
                        idx[u] = a0[u] + a;
                        idx[v] = a0[v] + b;
                        above[a * cols + b] = k < a1[axis] && self.occupied_at(idx);
                    }
                }
                // side false: the face's cell is below k (k-1 occupied, k free), its normal +axis.
                for side in [false, true] {
                    let normal = if side { -1.0 } else { 1.0 };
                    if view.is_some_and(|view| normal * view.direction[axis] <= 1e-9) {
                        continue;
                    }
                    let mut any = false;
                    for ((f, &lo), &hi) in face.iter_mut().zip(&below).zip(&above) {
                        *f = if side { hi && !lo } else { lo && !hi };
                        any |= *f;
                    }
                    if !any {
                        continue;
                    }
                    for (is_cut, out) in [(false, &mut solid), (true, &mut cut)] {
                        for ((p, f), x) in part.iter_mut().zip(&face).zip(&hidden) {
                            *p = *f && *x == is_cut;
                        }
                        for (a, b, h, w) in rectangles(&mut part, rows, cols, window.cap)? {
                            let corner = |da: usize, db: usize| {
                                let mut c = [0.0; 3];
                                c[axis] = plane;
                                c[u] = self.boundary(a0[u] + a + da);
                                c[v] = self.boundary(a0[v] + b + db);
                                clip(c)
                            };
                            out.push([corner(0, 0), corner(h, 0), corner(h, w), corner(0, w)]);
                        }
                    }
                }
                std::mem::swap(&mut below, &mut above);
            }
        }
        Ok((solid, cut))
    }

    /// Marks in `hidden` (the `size` cells of a face plane from cell `first`
    /// on) the cells within one of where a sample's ray towards the camera
    /// crosses the plane (at `plane` along `axis`).
    fn mark_hidden(
        &self,
        hidden: &mut [bool],
        view: &View<'_>,
        axis: usize,
        plane: f64,
        first: [usize; 2],
        size: [usize; 2],
    ) {
        hidden.fill(false);
        let d = view.direction;
        if d[axis].abs() <= 1e-9 {
            return; // both sides are turned away: nothing is drawn on this plane
        }
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for s in view.samples {
            let t = (plane - s[axis]) / d[axis];
            if !(t > 0.0) {
                continue;
            }
            let hit = s + d * t;
            let (iu, iv) = (self.cell_of(hit[u]) - first[0] as i64, self.cell_of(hit[v]) - first[1] as i64);
            for ju in iu - 1..=iu + 1 {
                for jv in iv - 1..=iv + 1 {
                    if (0..size[0] as i64).contains(&ju) && (0..size[1] as i64).contains(&jv) {
                        hidden[ju as usize * size[1] + jv as usize] = true;
                    }
                }
            }
        }
    }
}

impl ObstacleGrid<3> {
    /// The faces a 3D picture draws (the cells meeting the box `[lo, hi]`,
    /// their faces cut to it and merged into rectangles of at most `cap`
    /// cells a side), only those turned towards the camera (`direction`),
    /// as (solid, cut): cut the ones within a cell of where a ray from one
    /// of `samples` towards the camera crosses them, which would hide it.
    pub fn seen_faces(
        &self,
        lo: Vector<3>,
        hi: Vector<3>,
        cap: usize,
        direction: Vector<3>,
        samples: &[Vector<3>],
    ) -> Result<(Vec<Quad<3>>, Vec<Quad<3>>)> {
        if !(lo.iter().chain(hi.iter()).all(|x| x.is_finite()) && lo.iter().zip(hi.iter()).all(|(a, b)| a <= b)) {
            return Err(invalid!("lo and hi must be finite with lo <= hi, got {lo:?} and {hi:?}"));
        }
        if cap == 0 {
            return Err(invalid!("cap must be at least 1 cell"));
        }
        if !(direction.iter().all(|x| x.is_finite()) && direction.norm() > 0.0) {
            return Err(invalid!("direction must be a finite non-zero vector, got {direction:?}"));
        }
        if !samples.iter().all(|s| s.iter().all(|x| x.is_finite())) {
            return Err(invalid!("samples must be finite points"));
        }
        let view = View { direction: direction.normalize(), samples };
        self.faces(&Window { lo, hi, cap }, Some(&view))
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
        let faces = grid.surface().unwrap();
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
        assert_eq!(flat.surface().unwrap().len(), 1);
    }

    #[test]
    fn a_picture_gets_the_faces_it_sees_within_its_box_and_cut_where_they_hide() {
        let n = 8;
        let occ: Vec<bool> = (0..n * n * n).map(|c| (2..6).contains(&(c / (n * n)))).collect();
        let grid = ObstacleGrid::<3>::new(occ, n, 1.0).unwrap(); // a slab x in [-0.5, 0.5)
        let (lo, hi) = (Vector::<3>::new(-1.0, -0.4, -0.4), Vector::<3>::new(1.0, 0.4, 0.4));
        let along_x = Vector::<3>::new(1.0, 0.0, 0.0);
        let (solid, cut) = grid.seen_faces(lo, hi, 2, along_x, &[]).unwrap();
        // Only the face at x = 0.5 faces the camera; cut to |y|, |z| <= 0.4 and at most 2 cells a side.
        assert!(cut.is_empty() && !solid.is_empty());
        assert!(solid.iter().flatten().all(|p| (p.x - 0.5).abs() < 1e-12 && p.y.abs() <= 0.4 && p.z.abs() <= 0.4));
        let area: f64 = solid.iter().map(|q| (q[1] - q[0]).cross(&(q[3] - q[0])).norm()).sum();
        assert!((area - 0.8 * 0.8).abs() < 1e-12);
        assert!(solid.iter().all(|q| (q[1] - q[0]).norm() <= 0.5 + 1e-12 && (q[3] - q[0]).norm() <= 0.5 + 1e-12));
        // A point behind the slab: the cells around its ray's crossing are cut, the rest stays solid.
        let (solid, cut) = grid.seen_faces(lo, hi, 2, along_x, &[Vector::<3>::new(-0.9, 0.0, 0.0)]).unwrap();
        let cut_area: f64 = cut.iter().map(|q| (q[1] - q[0]).cross(&(q[3] - q[0])).norm()).sum();
        // The ray crosses at (0.5, 0, 0), in cell 4 of y and z (of side 0.25): cells 3 to 5, cut at 0.4.
        assert!((cut_area - 0.65 * 0.65).abs() < 1e-12, "{cut_area}");
        assert!(!solid.is_empty());
        assert!(grid.seen_faces(hi, lo, 2, along_x, &[]).is_err());
        assert!(grid.seen_faces(lo, hi, 0, along_x, &[]).is_err());
        assert!(grid.seen_faces(lo, hi, 2, Vector::zeros(), &[]).is_err());
    }

    #[test]
    fn the_benchmark_fields_draw_as_few_faces() {
        let s = ObstacleGrid::<3>::s_field(80, 1.5).unwrap();
        let faces = s.surface().unwrap();
        // The fence extruded along x: its outline of 2D edges, each one face.
        assert!(faces.len() < 200, "{}", faces.len());
        assert!(!ObstacleGrid::<2>::p_field(80, 1.5).unwrap().surface().unwrap().is_empty());
    }
}
