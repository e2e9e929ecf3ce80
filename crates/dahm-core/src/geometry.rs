//! The parry glue, one implementation per dimension: parry2d-f64 and
//! parry3d-f64 are separate crates with the same API, so one macro writes
//! both impls of [`Geometry`] and the rest of the code is generic over D
//! (docs/algorithm.md §13). Module bodies ([`Bodies`]) are held for either
//! dimension, so that modules and the chain's self-collision test need no
//! bound on D.

use std::sync::OnceLock;

use crate::error::{invalid, Result};
use crate::frame::{Frame, Vector};

/// The parry types of dimension `D`, named by [`Geo<D>`].
pub struct Geo<const D: usize>;

/// What the scene needs from parry in dimension `D`.
pub trait Geometry<const D: usize> {
    /// A parry shape (`SharedShape`), in its own local frame.
    type Shape: Clone + Send + Sync + std::fmt::Debug;
    /// A rigid placement (parry's `Isometry`).
    type Pose: Copy + Send + Sync + std::fmt::Debug;
    /// A bounding-volume hierarchy over the shapes' boxes.
    type Bvh: Send + Sync;

    /// The placement of a rigid frame.
    fn pose(frame: &Frame<D>) -> Self::Pose;
    /// A box of these half extents centred on its local origin.
    fn cuboid(half: &Vector<D>) -> Self::Shape;
    /// A ball (disc in 2D) of `radius` centred on its local origin.
    fn ball(radius: f64) -> Self::Shape;
    /// The points within `radius` of the segment `a`–`b`.
    fn capsule(a: &Vector<D>, b: &Vector<D>, radius: f64) -> Self::Shape;
    /// The convex hull of `points`; None when it is flat (no D-volume).
    fn hull(points: &[Vector<D>]) -> Option<Self::Shape>;
    /// The union of convex parts, each given by its points (a flat hull
    /// replaced by its simplices).
    fn union_of_simplices(points: &[Vector<D>]) -> Self::Shape;
    /// A simple polygon as its solid triangles (2D only).
    fn polygon(points: &[Vector<D>]) -> Result<Self::Shape>;
    /// A closed, outward-oriented triangle mesh, as its surface with
    /// pseudo-normals for inside tests (3D only).
    fn mesh(vertices: &[Vector<D>], triangles: &[[u32; 3]]) -> Result<Self::Shape>;

    /// Whether two placed shapes intersect (touching counts).
    fn intersects(p1: &Self::Pose, s1: &Self::Shape, p2: &Self::Pose, s2: &Self::Shape) -> bool;
    /// A lower bound on the distance between two placed shapes, 0 when they
    /// intersect (or when parry cannot say).
    fn distance(p1: &Self::Pose, s1: &Self::Shape, p2: &Self::Pose, s2: &Self::Shape) -> f64;
    /// Whether a placed shape contains a point (its boundary included).
    fn contains(pose: &Self::Pose, shape: &Self::Shape, point: &Vector<D>) -> bool;
    /// The axis-aligned bounds `(lo, hi)` of a placed shape.
    fn bounds(pose: &Self::Pose, shape: &Self::Shape) -> (Vector<D>, Vector<D>);

    /// A hierarchy over axis-aligned boxes `(lo, hi)`, leaf i for box i.
    fn bvh(boxes: &[(Vector<D>, Vector<D>)]) -> Self::Bvh;
    /// Calls `f` with each box index whose box meets `[lo, hi]` until `f`
    /// returns true; returns whether it did.
    fn any_near(bvh: &Self::Bvh, lo: &Vector<D>, hi: &Vector<D>, f: impl FnMut(usize) -> bool) -> bool;

    /// Body `j` of a module's bodies (which are of this dimension).
    fn body(bodies: &Bodies, j: usize) -> &Self::Shape;
}

macro_rules! geometry {
    ($d:literal, $parry:ident, $rotation:ty, { $($specific:item)* }) => {
        impl Geometry<$d> for Geo<$d> {
            type Shape = $parry::shape::SharedShape;
            type Pose = $parry::math::Isometry<f64>;
            type Bvh = $parry::partitioning::Bvh;

            fn pose(frame: &Frame<$d>) -> Self::Pose {
                let r = nalgebra::Rotation::<f64, $d>::from_matrix_unchecked(frame.r);
                Self::Pose::from_parts(nalgebra::Translation::from(frame.b), <$rotation>::from_rotation_matrix(&r))
            }
            fn cuboid(half: &Vector<$d>) -> Self::Shape {
                Self::Shape::new($parry::shape::Cuboid::new(*half))
            }
            fn ball(radius: f64) -> Self::Shape {
                Self::Shape::ball(radius)
            }
            fn capsule(a: &Vector<$d>, b: &Vector<$d>, radius: f64) -> Self::Shape {
                Self::Shape::capsule((*a).into(), (*b).into(), radius)
            }
            fn hull(points: &[Vector<$d>]) -> Option<Self::Shape> {
                // parry asserts on point sets that do not span the space
                // (found by fuzzing): those have no solid hull.
                if !spans(points) {
                    return None;
                }
                let points: Vec<_> = points.iter().map(|&p| p.into()).collect();
                Self::Shape::convex_hull(&points)
            }
            fn union_of_simplices(points: &[Vector<$d>]) -> Self::Shape {
                // Carathéodory: a flat hull is the union of the simplices of
                // its points one dimension down (segments in 2D, triangles in
                // 3D); a single point is a ball of radius 0.
                let id = Self::Pose::identity();
                let mut parts: Vec<(Self::Pose, Self::Shape)> = Vec::new();
                let k = points.len();
                for a in 0..k {
                    for b in a + 1..k {
                        if $d == 2 {
                            parts.push((id, Self::Shape::segment(points[a].into(), points[b].into())));
                            continue;
                        }
                        for c in b + 1..k {
                            let (p, q, r) = (points[a], points[b], points[c]);
                            if (q - p).norm() > 0.0 && (r - p).norm() > 0.0 {
                                parts.push((id, Self::Shape::triangle(p.into(), q.into(), r.into())));
                            }
                        }
                        parts.push((id, Self::Shape::segment(points[a].into(), points[b].into())));
                    }
                }
                if parts.is_empty() {
                    let at = Self::Pose::from_parts(nalgebra::Translation::from(points[0]), <$rotation>::identity());
                    parts.push((at, Self::Shape::ball(0.0)));
                }
                Self::Shape::compound(parts)
            }
            fn intersects(p1: &Self::Pose, s1: &Self::Shape, p2: &Self::Pose, s2: &Self::Shape) -> bool {
                // Every pair of the scene's shape kinds is supported by parry.
                $parry::query::intersection_test(p1, s1.as_ref(), p2, s2.as_ref()).unwrap_or(true)
            }
            fn distance(p1: &Self::Pose, s1: &Self::Shape, p2: &Self::Pose, s2: &Self::Shape) -> f64 {
                // GJK stops once its bounds agree to a relative 5e-8 and reports
                // the upper one: shrunk by DISTANCE_SLACK it is a lower bound.
                $parry::query::distance(p1, s1.as_ref(), p2, s2.as_ref()).map_or(0.0, |d| d * (1.0 - DISTANCE_SLACK))
            }
            fn contains(pose: &Self::Pose, shape: &Self::Shape, point: &Vector<$d>) -> bool {
                shape.as_ref().contains_point(pose, &(*point).into())
            }
            fn bounds(pose: &Self::Pose, shape: &Self::Shape) -> (Vector<$d>, Vector<$d>) {
                let aabb = shape.as_ref().compute_aabb(pose);
                (aabb.mins.coords, aabb.maxs.coords)
            }
            fn bvh(boxes: &[(Vector<$d>, Vector<$d>)]) -> Self::Bvh {
                use $parry::bounding_volume::Aabb;
                let leaves: Vec<Aabb> = boxes.iter().map(|(lo, hi)| Aabb::new((*lo).into(), (*hi).into())).collect();
                $parry::partitioning::Bvh::from_leaves($parry::partitioning::BvhBuildStrategy::default(), &leaves)
            }
            fn any_near(bvh: &Self::Bvh, lo: &Vector<$d>, hi: &Vector<$d>, mut f: impl FnMut(usize) -> bool) -> bool {
                let aabb = $parry::bounding_volume::Aabb::new((*lo).into(), (*hi).into());
                let found = bvh.intersect_aabb(&aabb).any(|i| f(i as usize));
                found
            }
            $($specific)*
        }
    };
}

geometry!(2, parry2d_f64, nalgebra::UnitComplex<f64>, {
    fn body(bodies: &Bodies, j: usize) -> &Self::Shape {
        match bodies {
            Bodies::D2(b) => &b[j],
            Bodies::D3(_) => unreachable!("2D code holds 2D bodies"),
        }
    }
    fn polygon(points: &[Vector<2>]) -> Result<Self::Shape> {
        let mut pts: Vec<parry2d_f64::math::Point<f64>> = points.iter().map(|&p| p.into()).collect();
        if signed_area(points) < 0.0 {
            pts.reverse(); // ear clipping wants counter-clockwise vertices
        }
        parry2d_f64::shape::TriMesh::from_polygon(pts)
            .map(Self::Shape::new)
            .ok_or_else(|| invalid!("the polygon could not be triangulated: its points must trace a simple polygon"))
    }
    fn mesh(_: &[Vector<2>], _: &[[u32; 3]]) -> Result<Self::Shape> {
        Err(invalid!("a triangle mesh is a 3D obstacle; in 2D use a polygon"))
    }
});

geometry!(3, parry3d_f64, nalgebra::UnitQuaternion<f64>, {
    fn body(bodies: &Bodies, j: usize) -> &Self::Shape {
        match bodies {
            Bodies::D3(b) => &b[j],
            Bodies::D2(_) => unreachable!("3D code holds 3D bodies"),
        }
    }
    fn polygon(_: &[Vector<3>]) -> Result<Self::Shape> {
        Err(invalid!("a polygon is a 2D obstacle; in 3D use a mesh or a convex hull"))
    }
    fn mesh(vertices: &[Vector<3>], triangles: &[[u32; 3]]) -> Result<Self::Shape> {
        use parry3d_f64::shape::{TriMesh, TriMeshFlags};
        let pts = vertices.iter().map(|&p| p.into()).collect();
        let (triangles, flags) = (triangles.to_vec(), TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES);
        // parry's build takes seconds at the triangle limit and never polls.
        crate::interrupt::unpolled(move || TriMesh::with_flags(pts, triangles, flags))?
            .map(Self::Shape::new)
            .map_err(|e| invalid!("the mesh is not a valid triangle mesh: {e}"))
    }
});

/// The bodies of one module: per configuration the convex hull of its
/// corner points in its base frame (a flat hull as the union of its
/// simplices), held for either dimension so that D-generic code can place
/// and test them without a bound on D.
#[derive(Debug, Clone)]
pub enum Bodies {
    /// Planar bodies (parry2d).
    D2(Vec<parry2d_f64::shape::SharedShape>),
    /// Spatial bodies (parry3d).
    D3(Vec<parry3d_f64::shape::SharedShape>),
}

/// The same point with its coordinates read as another (equal) dimension.
fn recast<const D: usize, const E: usize>(p: &Vector<D>) -> Vector<E> {
    Vector::<E>::from_fn(|i, _| p[i])
}

/// The same frame read as another (equal) dimension.
fn recast_frame<const D: usize, const E: usize>(g: &Frame<D>) -> Frame<E> {
    Frame { r: crate::frame::Rot::<E>::from_fn(|i, j| g.r[(i, j)]), b: recast(&g.b) }
}

fn body_of<const E: usize>(corners: &[Vector<E>]) -> <Geo<E> as Geometry<E>>::Shape
where
    Geo<E>: Geometry<E>,
{
    Geo::<E>::hull(corners).unwrap_or_else(|| Geo::<E>::union_of_simplices(corners))
}

impl Bodies {
    /// The bodies of a module whose configurations have these corner points
    /// (D is 2 or 3).
    pub fn of<const D: usize>(corners: &[Vec<Vector<D>>]) -> Self {
        fn each<const D: usize, const E: usize>(corners: &[Vec<Vector<D>>]) -> Vec<<Geo<E> as Geometry<E>>::Shape>
        where
            Geo<E>: Geometry<E>,
        {
            corners.iter().map(|c| body_of::<E>(&c.iter().map(recast::<D, E>).collect::<Vec<_>>())).collect()
        }
        if D == 2 {
            Bodies::D2(each::<D, 2>(corners))
        } else {
            Bodies::D3(each::<D, 3>(corners))
        }
    }

    /// A lower bound on the distance between body `a` of these bodies and
    /// body `b` of `other`, placed as in [`Bodies::meet`] (0 when they meet).
    pub fn distance<const D: usize>(&self, a: usize, other: &Bodies, b: usize, relative: &Frame<D>) -> f64 {
        match (self, other) {
            (Bodies::D2(x), Bodies::D2(y)) => {
                let pose = Geo::<2>::pose(&recast_frame::<D, 2>(relative));
                Geo::<2>::distance(&Default::default(), &x[a], &pose, &y[b])
            }
            (Bodies::D3(x), Bodies::D3(y)) => {
                let pose = Geo::<3>::pose(&recast_frame::<D, 3>(relative));
                Geo::<3>::distance(&Default::default(), &x[a], &pose, &y[b])
            }
            _ => unreachable!("the modules of one manipulator share its dimension"),
        }
    }

    /// Whether body `a` of these bodies meets body `b` of `other` when the
    /// second's base frame, seen from the first's, is `relative` (touching
    /// counts).
    pub fn meet<const D: usize>(&self, a: usize, other: &Bodies, b: usize, relative: &Frame<D>) -> bool {
        match (self, other) {
            (Bodies::D2(x), Bodies::D2(y)) => {
                let pose = Geo::<2>::pose(&recast_frame::<D, 2>(relative));
                Geo::<2>::intersects(&Default::default(), &x[a], &pose, &y[b])
            }
            (Bodies::D3(x), Bodies::D3(y)) => {
                let pose = Geo::<3>::pose(&recast_frame::<D, 3>(relative));
                Geo::<3>::intersects(&Default::default(), &x[a], &pose, &y[b])
            }
            _ => unreachable!("the modules of one manipulator share its dimension"),
        }
    }
}

/// The relative shortfall of parry's distance (its GJK's relative
/// tolerance is sqrt(10·ε) ≈ 4.7e-8): [`Geometry::distance`] is the
/// distance parry reports shrunk by it.
pub const DISTANCE_SLACK: f64 = 1e-7;

/// A module's shape at one instant, in its base frame: what an obstacle
/// test needs of it (docs/algorithm.md §17.3). A configuration's outline is
/// `Module::outline(j)`; during a switch the sweep makes its own.
#[derive(Debug, Clone, Copy)]
pub struct Outline<'a, const D: usize> {
    pub(crate) centre: Vector<D>,
    pub(crate) radius: f64,
    pub(crate) corners: &'a [Vector<D>],
    /// The bodies of `all` (built on first use), of which this is `index`.
    pub(crate) bodies: &'a OnceLock<Bodies>,
    pub(crate) all: &'a [Vec<Vector<D>>],
    pub(crate) index: usize,
}

impl<'a, const D: usize> Outline<'a, D> {
    /// The centre C of its bounding sphere (half its end offset, §3.3).
    pub fn centre(&self) -> &Vector<D> {
        &self.centre
    }
    /// The radius R of its bounding sphere: the largest distance from C to a corner.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Its corner points.
    pub fn corners(&self) -> &'a [Vector<D>] {
        self.corners
    }
    /// Its body, the convex hull of its corners (§13.3), as one of a set of bodies.
    pub fn bodies(&self) -> (&'a Bodies, usize) {
        (self.bodies.get_or_init(|| Bodies::of(self.all)), self.index)
    }
    /// Its body as a parry shape.
    pub fn body(&self) -> &'a <Geo<D> as Geometry<D>>::Shape
    where
        Geo<D>: Geometry<D>,
    {
        let (bodies, j) = self.bodies();
        Geo::<D>::body(bodies, j)
    }
}

/// Twice the signed area of a polygon (positive when counter-clockwise).
/// Whether points span the space (not all on one line in 2D, one plane in
/// 3D), with a tolerance relative to their spread.
pub fn spans<const D: usize>(points: &[Vector<D>]) -> bool {
    let Some(p0) = points.first() else { return false };
    let far = |from: &Vector<D>| points.iter().max_by(|a, b| (*a - from).norm().total_cmp(&(*b - from).norm()));
    let Some(p1) = far(p0) else { return false };
    let u = p1 - p0;
    let scale = u.norm();
    if !(scale > 0.0) {
        return false;
    }
    // The point farthest from the line p0 p1, then (3D) from the plane.
    let off_line = |p: &Vector<D>| {
        let w = p - p0;
        (w - u * (w.dot(&u) / (scale * scale))).norm()
    };
    let Some(p2) = points.iter().max_by(|a, b| off_line(a).total_cmp(&off_line(b))) else { return false };
    if !(off_line(p2) > 1e-9 * scale) {
        return false;
    }
    if D == 2 {
        return true;
    }
    let v = p2 - p0;
    let normal = Vector::<3>::new(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]);
    let n = normal / normal.norm();
    points.iter().any(|p| {
        let w = p - p0;
        (w[0] * n[0] + w[1] * n[1] + w[2] * n[2]).abs() > 1e-9 * scale
    })
}

pub fn signed_area(points: &[Vector<2>]) -> f64 {
    let k = points.len();
    (0..k)
        .map(|i| {
            let (p, q) = (points[i], points[(i + 1) % k]);
            p.x * q.y - q.x * p.y
        })
        .sum()
}
