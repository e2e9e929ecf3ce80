//! The shapes of a scene as something to draw (the viewer, docs/howto/view.md):
//! in 2D the outline of each shape, in 3D a triangle mesh of its surface,
//! both in the manipulator's base frame, from parry's own triangulations.

use crate::frame::{Frame, Vector};
use crate::geometry::{Geo, Geometry};

use super::exact::Scene;
use super::shape::{inverse, Kind};

/// One shape drawn: in 2D `vertices` trace its outline (closed, no
/// triangles); in 3D they are the vertices of `triangles`, its surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Drawing<const D: usize> {
    /// Points in the manipulator's base frame.
    pub vertices: Vec<Vector<D>>,
    /// Three vertex indices per triangle (3D only).
    pub triangles: Vec<[u32; 3]>,
}

/// Circles and spheres are drawn with this many segments around.
const AROUND: u32 = 32;

/// The drawing of a shape kind in its own frame.
pub trait Draw<const D: usize> {
    /// Outline (2D) or surface (3D) of `kind`, in its local frame.
    fn draw(kind: &Kind<D>) -> Drawing<D>;
}

fn lift<const D: usize>(points: impl IntoIterator<Item = Vector<D>>) -> Drawing<D> {
    Drawing { vertices: points.into_iter().collect(), triangles: Vec::new() }
}

impl Draw<2> for Geo<2> {
    fn draw(kind: &Kind<2>) -> Drawing<2> {
        use parry2d_f64::shape::{Ball, Capsule, Cuboid};
        let coords = |p: parry2d_f64::math::Point<f64>| p.coords;
        match kind {
            Kind::Box { half } => lift(Cuboid::new(*half).to_polyline().into_iter().map(coords)),
            Kind::Ball { center, radius } => {
                lift(Ball::new(*radius).to_polyline(AROUND).into_iter().map(|p| p.coords + center))
            }
            Kind::Capsule { a, b, radius } => {
                lift(Capsule::new((*a).into(), (*b).into(), *radius).to_polyline(AROUND / 2).into_iter().map(coords))
            }
            Kind::ConvexHull { points } => {
                let points: Vec<_> = points.iter().map(|&p| p.into()).collect();
                lift(parry2d_f64::transformation::convex_hull(&points).into_iter().map(coords))
            }
            Kind::Polygon { points } => lift(points.iter().copied()),
            // Meshes are 3D obstacles: a 2D scene never holds one.
            Kind::Mesh { .. } => lift(std::iter::empty()),
        }
    }
}

impl Draw<3> for Geo<3> {
    fn draw(kind: &Kind<3>) -> Drawing<3> {
        use parry3d_f64::shape::{Ball, Capsule, Cuboid};
        let mesh = |(points, triangles): (Vec<parry3d_f64::math::Point<f64>>, Vec<[u32; 3]>), shift: Vector<3>| {
            Drawing { vertices: points.into_iter().map(|p| p.coords + shift).collect(), triangles }
        };
        match kind {
            Kind::Box { half } => mesh(Cuboid::new(*half).to_trimesh(), Vector::zeros()),
            Kind::Ball { center, radius } => mesh(Ball::new(*radius).to_trimesh(AROUND / 2, AROUND), *center),
            Kind::Capsule { a, b, radius } => mesh(
                Capsule::new((*a).into(), (*b).into(), *radius).to_trimesh(AROUND / 2, AROUND / 4),
                Vector::zeros(),
            ),
            Kind::ConvexHull { points } => {
                let points: Vec<_> = points.iter().map(|&p| p.into()).collect();
                mesh(parry3d_f64::transformation::convex_hull(&points), Vector::zeros())
            }
            Kind::Mesh { vertices, triangles } => Drawing { vertices: vertices.clone(), triangles: triangles.clone() },
            // Polygons are 2D obstacles: a 3D scene never holds one.
            Kind::Polygon { .. } => Drawing { vertices: Vec::new(), triangles: Vec::new() },
        }
    }
}

impl<const D: usize> Scene<D>
where
    Geo<D>: Geometry<D> + Draw<D>,
{
    /// Every shape drawn, in the order given, in the manipulator's base frame.
    pub fn drawings(&self) -> Vec<Drawing<D>> {
        let to_base = inverse(self.base());
        self.specs()
            .iter()
            .map(|spec| {
                let place: Frame<D> = to_base.compose(&spec.pose);
                let local = <Geo<D> as Draw<D>>::draw(&spec.kind);
                Drawing {
                    vertices: local.vertices.iter().map(|p| place.apply(p)).collect(),
                    triangles: local.triangles,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ShapeSpec;

    #[test]
    fn drawings_lie_on_their_shapes() {
        let pose = Frame { r: crate::frame::Rot::<3>::identity(), b: Vector::<3>::new(0.5, 0.0, 0.2) };
        let specs = vec![
            ShapeSpec { kind: Kind::Box { half: Vector::<3>::new(0.1, 0.2, 0.3) }, pose },
            ShapeSpec { kind: Kind::Ball { center: Vector::<3>::new(0.0, 0.4, 0.0), radius: 0.1 }, pose },
        ];
        let scene = Scene::<3>::new(specs, Frame::identity(), 8, Some(1.0)).unwrap();
        let drawn = scene.drawings();
        assert_eq!(drawn[0].triangles.len(), 12);
        for v in &drawn[0].vertices {
            let local = v - pose.b;
            assert!((local.x.abs() - 0.1).abs() < 1e-12 || (local.y.abs() - 0.2).abs() < 1e-12);
        }
        for v in &drawn[1].vertices {
            assert!(((v - pose.b - Vector::<3>::new(0.0, 0.4, 0.0)).norm() - 0.1).abs() < 1e-9);
        }
        let square = ShapeSpec {
            kind: Kind::Box { half: Vector::<2>::new(0.1, 0.1) },
            pose: Frame { r: crate::frame::Rot::<2>::identity(), b: Vector::<2>::new(0.3, 0.0) },
        };
        let flat = Scene::<2>::new(vec![square], Frame::identity(), 8, Some(1.0)).unwrap();
        let outline = &flat.drawings()[0];
        assert_eq!((outline.vertices.len(), outline.triangles.len()), (4, 0));
    }
}
