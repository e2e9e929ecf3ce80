//! The obstacle shapes a user gives, and the solids they become in the
//! manipulator's base frame (docs/algorithm.md §13).

use crate::error::{invalid, reserve, Result};
use crate::frame::{Frame, Vector};

use crate::geometry::{Geo, Geometry};

/// One obstacle as given: a kind and its pose in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeSpec<const D: usize> {
    /// What the shape is, in its local frame.
    pub kind: Kind<D>,
    /// Where the shape's local frame stands in the world.
    pub pose: Frame<D>,
}

/// The kinds of obstacle, each in its local frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind<const D: usize> {
    /// A box `[-half, half]`.
    Box {
        /// The half side lengths, all positive.
        half: Vector<D>,
    },
    /// The points within `radius` of `center`.
    Ball {
        /// The centre.
        center: Vector<D>,
        /// The radius, positive.
        radius: f64,
    },
    /// The points within `radius` of the segment `a`–`b`.
    Capsule {
        /// One end of the segment.
        a: Vector<D>,
        /// The other end of the segment.
        b: Vector<D>,
        /// The radius, positive.
        radius: f64,
    },
    /// The convex hull of the points.
    ConvexHull {
        /// At least D + 1 points not all on one line (plane).
        points: Vec<Vector<D>>,
    },
    /// A simple polygon, possibly non-convex (2D).
    Polygon {
        /// The corners in order around the polygon, either direction.
        points: Vec<Vector<D>>,
    },
    /// A closed triangle mesh (3D); the solid it encloses is the obstacle.
    Mesh {
        /// The vertices.
        vertices: Vec<Vector<D>>,
        /// Three vertex indices per triangle.
        triangles: Vec<[u32; 3]>,
    },
}

/// How a solid answers "does it meet this convex body?".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fill {
    /// A convex shape (or a union of solid triangles): parry's test says it.
    Solid,
    /// A closed surface: the body meets the solid when it crosses the
    /// surface, lies inside it, or holds it.
    Surface,
}

/// A shape placed in the base frame, ready for queries.
#[derive(Debug, Clone)]
pub struct Solid<const D: usize>
where
    Geo<D>: Geometry<D>,
{
    pub shape: <Geo<D> as Geometry<D>>::Shape,
    pub pose: <Geo<D> as Geometry<D>>::Pose,
    pub fill: Fill,
    /// Whether the solid is convex (a box is inside it when its corners are).
    pub convex: bool,
    /// A point of the solid, in the base frame (for a body that holds it).
    pub point: Vector<D>,
    /// Axis-aligned bounds in the base frame.
    pub lo: Vector<D>,
    pub hi: Vector<D>,
}

// The largest coordinate or length a shape may have: parry's predicates do
// not survive overflowed products (found by fuzzing: a NaN cross product
// aborts its polygon triangulation).
use crate::frame::MAX_LENGTH;

fn finite<const D: usize>(points: &[Vector<D>], what: &str) -> Result<()> {
    if points.iter().any(|p| p.iter().any(|v| !(v.abs() <= MAX_LENGTH))) {
        return Err(invalid!("{what} must have finite coordinates of magnitude at most {MAX_LENGTH:e}"));
    }
    Ok(())
}

fn positive(value: f64, what: &str) -> Result<()> {
    if !(value > 0.0 && value <= MAX_LENGTH) {
        return Err(invalid!("{what} must be a positive finite length at most {MAX_LENGTH:e}, got {value:?}"));
    }
    Ok(())
}

impl<const D: usize> ShapeSpec<D>
where
    Geo<D>: Geometry<D>,
{
    /// Checks the shape and places it in the frame of a manipulator whose
    /// base stands at `base` in the world.
    pub fn solid(&self, base: &Frame<D>) -> Result<Solid<D>> {
        let in_base = inverse(base).compose(&self.pose);
        let pose = Geo::<D>::pose(&in_base);
        let (shape, fill, convex, point) = match &self.kind {
            Kind::Box { half } => {
                finite(&[*half], "a box's half extents")?;
                if half.iter().any(|&v| !(v > 0.0)) {
                    return Err(invalid!("a box's half extents must be positive, got {:?}", half.as_slice()));
                }
                (Geo::<D>::cuboid(half), Fill::Solid, true, Vector::zeros())
            }
            Kind::Ball { center, radius } => {
                finite(&[*center], "a ball's center")?;
                positive(*radius, "a ball's radius")?;
                let at = Frame { r: in_base.r, b: in_base.apply(center) };
                return Ok(place(Geo::<D>::ball(*radius), Geo::<D>::pose(&at), Fill::Solid, true, *center, &in_base));
            }
            Kind::Capsule { a, b, radius } => {
                finite(&[*a, *b], "a capsule's end points")?;
                positive(*radius, "a capsule's radius")?;
                (Geo::<D>::capsule(a, b, *radius), Fill::Solid, true, *a)
            }
            Kind::ConvexHull { points } => {
                finite(points, "a convex hull's points")?;
                let shape = Geo::<D>::hull(points).ok_or_else(|| {
                    invalid!(
                        "a convex hull needs {} points that are not all in one {}",
                        D + 1,
                        if D == 2 { "line" } else { "plane" }
                    )
                })?;
                (shape, Fill::Solid, true, points[0])
            }
            Kind::Polygon { .. } | Kind::Mesh { .. } if (D == 2) != matches!(self.kind, Kind::Polygon { .. }) => {
                return Err(invalid!("polygons are 2D obstacles and meshes 3D ones; this scene is {D}D"));
            }
            Kind::Polygon { points } => {
                finite(points, "a polygon's points")?;
                check_simple(points)?;
                (Geo::<D>::polygon(points)?, Fill::Solid, false, points[0])
            }
            Kind::Mesh { vertices, triangles } => {
                let triangles = checked_mesh(vertices, triangles)?;
                (Geo::<D>::mesh(vertices, &triangles)?, Fill::Surface, false, vertices[triangles[0][0] as usize])
            }
        };
        Ok(place(shape, pose, fill, convex, point, &in_base))
    }

    /// Checks the shape as [`solid`](Self::solid) does, without building a
    /// 3D mesh's parry structure (seconds at the triangle limit): parry's
    /// build refuses only an empty mesh, which the checks already refuse.
    pub fn check(&self) -> Result<()> {
        match &self.kind {
            Kind::Mesh { vertices, triangles } if D == 3 => checked_mesh(vertices, triangles).map(drop),
            _ => self.solid(&Frame::identity()).map(drop),
        }
    }
}

/// A mesh's triangles oriented outwards, once its vertices are finite and
/// it is closed.
fn checked_mesh<const D: usize>(vertices: &[Vector<D>], triangles: &[[u32; 3]]) -> Result<Vec<[u32; 3]>> {
    finite(vertices, "a mesh's vertices")?;
    closed_outward(vertices, triangles)
}

fn place<const D: usize>(
    shape: <Geo<D> as Geometry<D>>::Shape,
    pose: <Geo<D> as Geometry<D>>::Pose,
    fill: Fill,
    convex: bool,
    local_point: Vector<D>,
    in_base: &Frame<D>,
) -> Solid<D>
where
    Geo<D>: Geometry<D>,
{
    let (lo, hi) = Geo::<D>::bounds(&pose, &shape);
    Solid { shape, pose, fill, convex, point: in_base.apply(&local_point), lo, hi }
}

/// The inverse of a rigid frame.
pub fn inverse<const D: usize>(g: &Frame<D>) -> Frame<D> {
    let rt = g.r.transpose();
    Frame { r: rt, b: -(rt * g.b) }
}

/// The most corners a polygon may have: its triangulation (parry's ear
/// clipping, quadratic in the corners and not interruptible) then takes
/// well under a second (docs/algorithm.md §15.2).
pub const MAX_POLYGON_POINTS: usize = 4096;

/// A polygon is simple: at least 3 points, non-zero area, no two
/// non-adjacent edges meet. Edges are swept in order of their least x, so
/// only pairs whose x ranges overlap are tested (and their boxes first).
fn check_simple<const D: usize>(points: &[Vector<D>]) -> Result<()> {
    let k = points.len();
    if k < 3 {
        return Err(invalid!("a polygon needs at least 3 points, got {k}"));
    }
    if k > MAX_POLYGON_POINTS {
        return Err(invalid!("a polygon may have at most {MAX_POLYGON_POINTS} points, got {k}"));
    }
    let p: Vec<(f64, f64)> = points.iter().map(|v| (v[0], v[1])).collect();
    // A repeated corner makes a zero-length edge, which the sweep would
    // report as two edges crossing.
    if let Some(i) = (0..k).find(|&i| p[i] == p[(i + 1) % k]) {
        return Err(invalid!(
            "a polygon must be simple: its points {} and {} are equal",
            i.min((i + 1) % k),
            i.max((i + 1) % k)
        ));
    }
    let edge = |i: usize| (p[i], p[(i + 1) % k]);
    let bounds = |i: usize| {
        let (a, b) = edge(i);
        (a.0.min(b.0), a.0.max(b.0), a.1.min(b.1), a.1.max(b.1))
    };
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| bounds(a).0.total_cmp(&bounds(b).0));
    let mut crossing: Option<(usize, usize)> = None;
    for (w, &i) in order.iter().enumerate() {
        crate::interrupt::check()?;
        let bi = bounds(i);
        for &j in &order[w + 1..] {
            let bj = bounds(j);
            if bj.0 > bi.1 {
                break;
            }
            let (lo, hi) = (i.min(j), i.max(j));
            let adjacent = hi == lo + 1 || (lo == 0 && hi == k - 1);
            let (a, b) = edge(lo);
            let (c, d) = edge(hi);
            if !adjacent && bj.2 <= bi.3 && bi.2 <= bj.3 && segments_meet(a, b, c, d) {
                // The first crossing pair in index order, as a plain scan names it.
                crossing = Some(crossing.map_or((lo, hi), |c| c.min((lo, hi))));
            }
        }
    }
    if let Some((i, j)) = crossing {
        return Err(invalid!("a polygon must be simple: its edges {i} and {j} cross"));
    }
    // Twice the signed area (shoelace): 0 for a simple polygon only when its
    // points lie on one line, which encloses nothing for the exact test to
    // meet while the grid marks cells.
    let twice_area: f64 = (0..k).map(|i| p[i].0 * p[(i + 1) % k].1 - p[(i + 1) % k].0 * p[i].1).sum();
    if twice_area == 0.0 {
        return Err(invalid!("a polygon must enclose an area: its {k} points lie on one line"));
    }
    Ok(())
}

fn segments_meet(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
    let orient = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
    let on = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
    };
    let (d1, d2, d3, d4) = (orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on(c, d, a)) || (d2 == 0.0 && on(c, d, b)) || (d3 == 0.0 && on(a, b, c)) || (d4 == 0.0 && on(a, b, d))
}

/// Checks that a mesh is closed (every edge shared by exactly two triangles,
/// in opposite directions) and returns its triangles oriented outwards.
/// A coordinate's bits ordered as the numbers are, -0 and 0 as one: equal
/// keys are equal coordinates (no NaN: the vertices are checked finite).
fn ordered_bits(x: f64) -> u64 {
    let b = (x + 0.0).to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | 1 << 63
    }
}

fn closed_outward<const D: usize>(vertices: &[Vector<D>], triangles: &[[u32; 3]]) -> Result<Vec<[u32; 3]>> {
    if triangles.is_empty() {
        return Err(invalid!("a mesh needs at least one triangle"));
    }
    if let Some(t) = triangles.iter().find(|t| t.iter().any(|&i| i as usize >= vertices.len())) {
        return Err(invalid!("a mesh triangle {t:?} refers to a vertex beyond the {} given", vertices.len()));
    }
    // Vertices with equal coordinates are one vertex (STL repeats them):
    // each stands for the lowest-numbered vertex of its coordinates. Sorts of
    // integer keys, not hash maps: a million triangles are checked in well
    // under a second, before any parry structure is built (§15.2).
    let what = || format!("the check of a mesh of {} triangles", triangles.len());
    let mut keys = reserve::<([u64; D], u32)>(vertices.len(), &what)?;
    keys.extend(vertices.iter().zip(0u32..).map(|(v, i)| (std::array::from_fn(|k| ordered_bits(v[k])), i)));
    keys.sort_unstable();
    let mut same = crate::error::filled(vertices.len(), 0u32, &what)?;
    for w in 0..keys.len() {
        same[keys[w].1 as usize] =
            if w > 0 && keys[w].0 == keys[w - 1].0 { same[keys[w - 1].1 as usize] } else { keys[w].1 };
    }
    drop(keys);
    crate::interrupt::check()?;
    // Per undirected edge (its two ends, the lower first) the direction it
    // is used in; a closed, consistently oriented mesh uses each edge twice,
    // once each way.
    let mut edges = reserve::<(u64, bool)>(3 * triangles.len(), &what)?;
    for t in triangles {
        let v = t.map(|i| same[i as usize]);
        if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
            return Err(invalid!("a mesh triangle {t:?} is degenerate (two equal vertices)"));
        }
        for k in 0..3 {
            let (a, b) = (v[k], v[(k + 1) % 3]);
            edges.push(((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), a < b));
        }
    }
    edges.sort_unstable();
    crate::interrupt::check()?;
    let paired = |w: &[(u64, bool)]| w[0].0 == w[1].0 && w[0].1 != w[1].1;
    let closed = edges.len() % 2 == 0
        && edges.chunks_exact(2).all(paired)
        && edges.windows(3).step_by(2).all(|w| w[1].0 != w[2].0);
    if !closed {
        return Err(invalid!(
            "a mesh must be closed and consistently oriented (every edge shared by two triangles in opposite directions)"
        ));
    }
    // The signed volume tells the orientation; inward meshes are flipped.
    let mut volume = 0.0;
    for t in triangles {
        crate::interrupt::check()?;
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        volume += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    if volume == 0.0 {
        return Err(invalid!("a mesh encloses no volume"));
    }
    Ok(if volume > 0.0 { triangles.to_vec() } else { triangles.iter().map(|&[a, b, c]| [a, c, b]).collect() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Every pair of edges, as the check was first written: the reference
    /// the sweep must agree with, crossing for crossing.
    fn first_crossing(p: &[Vector<2>]) -> Option<(usize, usize)> {
        let k = p.len();
        let at = |i: usize| (p[i][0], p[i][1]);
        (0..k).flat_map(|i| (i + 1..k).map(move |j| (i, j))).find(|&(i, j)| {
            let adjacent = j == i + 1 || (i == 0 && j == k - 1);
            !adjacent && segments_meet(at(i), at((i + 1) % k), at(j), at((j + 1) % k))
        })
    }

    #[test]
    fn the_sweep_finds_the_crossing_every_pair_finds() {
        let mut rng = SplitMix64::new(5);
        let (mut simple, mut crossing) = (0, 0);
        for _ in 0..4000 {
            let k = 3 + rng.below(8);
            // Coordinates on a coarse lattice, so that touching and collinear edges occur.
            let p: Vec<Vector<2>> =
                (0..k).map(|_| Vector::<2>::new(rng.below(5) as f64, rng.below(5) as f64)).collect();
            let twice_area: f64 = (0..k).map(|i| p[i][0] * p[(i + 1) % k][1] - p[(i + 1) % k][0] * p[i][1]).sum();
            let repeated = (0..k).find(|&i| p[i] == p[(i + 1) % k]);
            let want = match first_crossing(&p) {
                _ if repeated.is_some() => {
                    let i = repeated.unwrap();
                    let (a, b) = (i.min((i + 1) % k), i.max((i + 1) % k));
                    Some(format!("a polygon must be simple: its points {a} and {b} are equal"))
                }
                Some((i, j)) => Some(format!("a polygon must be simple: its edges {i} and {j} cross")),
                None if twice_area == 0.0 => {
                    Some(format!("a polygon must enclose an area: its {k} points lie on one line"))
                }
                None => None,
            };
            let got = check_simple(&p).err().map(|e| e.to_string());
            assert_eq!(got, want, "{p:?}");
            if want.is_some() {
                crossing += 1
            } else {
                simple += 1
            }
        }
        assert!(simple > 100 && crossing > 100, "{simple} simple, {crossing} crossing");
    }

    fn tetrahedron() -> (Vec<Vector<3>>, Vec<[u32; 3]>) {
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        (v.iter().map(|p| Vector::<3>::from(*p)).collect(), vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn a_mesh_is_closed_and_oriented_by_its_merged_edges() {
        let (v, t) = tetrahedron();
        assert_eq!(closed_outward(&v, &t), Ok(t.clone()));
        // Inward: flipped back.
        let inward: Vec<_> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
        assert_eq!(closed_outward(&v, &inward), Ok(t.clone()));
        // STL's way: every triangle its own corners, some zeros negative; equal
        // coordinates are one vertex.
        let own: Vec<Vector<3>> = (t.iter().enumerate())
            .flat_map(|(k, f)| f.map(|i| v[i as usize].map(|x| if k % 2 == 1 && x == 0.0 { -0.0 } else { x })))
            .collect();
        let own_t: Vec<[u32; 3]> = (0..4).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        assert!(own.iter().any(|p| p.iter().any(|x| x.is_sign_negative() && *x == 0.0)));
        assert_eq!(closed_outward(&own, &own_t), Ok(own_t.clone()));
        let open = "a mesh must be closed and consistently oriented";
        let refused = |t: &[[u32; 3]]| closed_outward(&v, t).unwrap_err().to_string();
        // A face missing, a face turned, every face twice (each edge four times).
        assert!(refused(&t[1..]).starts_with(open));
        assert!(refused(&[t[0], [0, 3, 1], t[2], t[3]]).starts_with(open));
        assert!(refused(&[t.clone(), t.clone()].concat()).starts_with(open));
        assert_eq!(refused(&[t[0], [1, 1, 3]]), "a mesh triangle [1, 1, 3] is degenerate (two equal vertices)");
    }

    #[test]
    fn a_check_refuses_what_placing_refuses() {
        let (v, t) = tetrahedron();
        let at = |kind: Kind<3>| ShapeSpec { kind, pose: Frame::identity() };
        let far = Frame { r: Frame::<3>::identity().r, b: Vector::<3>::new(3.0, -1.0, 2.0) };
        let mut spiked = v.clone();
        spiked[2][1] = f64::NAN;
        let shapes = [
            at(Kind::Mesh { vertices: v.clone(), triangles: t.clone() }),
            at(Kind::Mesh { vertices: v.clone(), triangles: t[1..].to_vec() }),
            at(Kind::Mesh { vertices: v.clone(), triangles: vec![] }),
            at(Kind::Mesh { vertices: v.clone(), triangles: vec![[0, 1, 7]] }),
            at(Kind::Mesh { vertices: spiked, triangles: t.clone() }),
            at(Kind::Box { half: Vector::<3>::new(1.0, 0.0, 1.0) }),
            at(Kind::Ball { center: Vector::<3>::zeros(), radius: -1.0 }),
            at(Kind::ConvexHull { points: v[..3].to_vec() }),
            at(Kind::ConvexHull { points: v.clone() }),
            at(Kind::Polygon { points: v.clone() }),
        ];
        for s in &shapes {
            let placed = s.solid(&far).map(drop).map_err(|e| e.to_string());
            assert_eq!(s.check().map_err(|e| e.to_string()), placed, "{:?}", s.kind);
        }
        assert_eq!(shapes.iter().filter(|s| s.check().is_ok()).count(), 2);
    }

    #[test]
    fn a_repeated_point_is_named_not_a_crossing() {
        let p = |c: &[(f64, f64)]| -> Vec<Vector<2>> { c.iter().map(|&(x, y)| Vector::<2>::new(x, y)).collect() };
        let e = check_simple(&p(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (1.0, 1.0)])).unwrap_err().to_string();
        assert_eq!(e, "a polygon must be simple: its points 1 and 2 are equal");
        let e = check_simple(&p(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 0.0)])).unwrap_err().to_string();
        assert_eq!(e, "a polygon must be simple: its points 0 and 3 are equal");
    }

    #[test]
    fn a_polygon_on_one_line_is_refused() {
        let on_line: Vec<Vector<2>> =
            [(0.2, 0.0), (0.6, 0.0), (1.0, 0.0)].map(|(x, y)| Vector::<2>::new(x, y)).to_vec();
        let e = check_simple(&on_line).unwrap_err().to_string();
        assert_eq!(e, "a polygon must enclose an area: its 3 points lie on one line");
        let thin: Vec<Vector<2>> = [(0.2, 0.0), (1.0, 0.0), (1.0, 1e-9)].map(|(x, y)| Vector::<2>::new(x, y)).to_vec();
        assert!(check_simple(&thin).is_ok());
    }

    #[test]
    fn a_polygon_has_at_most_its_limit_of_points() {
        let ring = |k: usize| -> Vec<Vector<2>> {
            (0..k)
                .map(|i| (i as f64 / k as f64) * std::f64::consts::TAU)
                .map(|a| Vector::<2>::new(a.cos(), a.sin()))
                .collect()
        };
        assert!(check_simple(&ring(MAX_POLYGON_POINTS)).is_ok());
        let e = check_simple(&ring(MAX_POLYGON_POINTS + 1)).unwrap_err().to_string();
        assert_eq!(e, format!("a polygon may have at most 4096 points, got {}", MAX_POLYGON_POINTS + 1));
    }
}
