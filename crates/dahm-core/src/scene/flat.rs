//! The scene with its dimension as a run-time value (for the bindings), and
//! the collision mode a solve uses.

use crate::error::{invalid, Result};
use crate::flat::AnyObstacles;
use crate::frame::{Frame, Vector};

use super::exact::Scene;
use super::shape::{Kind, ShapeSpec};

/// How a module is tested against a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Collision {
    /// The paper's module-area test on the conservative grid (§4).
    #[default]
    Grid,
    /// The module's body (the hull of its corners) against the shapes (§13).
    Exact,
}

impl Collision {
    /// Every mode, the default first.
    pub const ALL: [Collision; 2] = [Collision::Grid, Collision::Exact];

    /// The name `dahm.solve(collision=...)` takes.
    pub fn name(self) -> &'static str {
        match self {
            Collision::Grid => "grid",
            Collision::Exact => "exact",
        }
    }

    /// The mode of a name: "grid" or "exact".
    pub fn parse(name: &str) -> Result<Self> {
        Collision::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| invalid!("unknown collision {name:?}: expected \"grid\" or \"exact\""))
    }
}

/// One shape as flat arrays: `kind` is "box", "ball", "capsule",
/// "convex-hull", "polygon" or "mesh"; `points` are the defining points
/// (box: its half extents; ball: its centre; capsule: a then b; the others:
/// their points), `radius` for balls and capsules, `triangles` for meshes,
/// `pose` a flat homogeneous matrix.
#[derive(Debug, Clone, Default)]
pub struct FlatShape {
    /// The kind's name.
    pub kind: String,
    /// The defining points, flat (`dim` coordinates each).
    pub points: Vec<f64>,
    /// The radius of a ball or capsule (unused otherwise).
    pub radius: f64,
    /// A mesh's vertex indices, three per triangle (empty otherwise).
    pub triangles: Vec<u32>,
    /// The shape's pose in the world, a flat `(dim+1)²` matrix.
    pub pose: Vec<f64>,
}

/// A scene of either dimension.
pub enum AnyScene {
    /// In two dimensions.
    D2(Scene<2>),
    /// In three dimensions.
    D3(Scene<3>),
}

fn spec<const D: usize>(s: &FlatShape, i: usize) -> Result<ShapeSpec<D>> {
    let what = |e: crate::Error| invalid!("shapes[{i}] ({}): {e}", s.kind);
    let pose = Frame::<D>::from_homogeneous(&s.pose, "pose").map_err(what)?;
    if !s.points.len().is_multiple_of(D) {
        return Err(what(invalid!("points must have {D} coordinates each")));
    }
    let points: Vec<Vector<D>> = s.points.chunks_exact(D).map(Vector::<D>::from_column_slice).collect();
    let count = |k: usize| {
        if points.len() == k {
            Ok(())
        } else {
            Err(what(invalid!("needs {k} points, got {}", points.len())))
        }
    };
    let kind = match s.kind.as_str() {
        "box" => count(1).map(|_| Kind::Box { half: points[0] })?,
        "ball" => count(1).map(|_| Kind::Ball { center: points[0], radius: s.radius })?,
        "capsule" => count(2).map(|_| Kind::Capsule { a: points[0], b: points[1], radius: s.radius })?,
        "convex-hull" => Kind::ConvexHull { points },
        "polygon" => Kind::Polygon { points },
        "mesh" => {
            if !s.triangles.len().is_multiple_of(3) {
                return Err(what(invalid!("triangles must have 3 vertex indices each")));
            }
            Kind::Mesh {
                vertices: points,
                triangles: s.triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
            }
        }
        other => return Err(invalid!("shapes[{i}]: unknown kind {other:?}")),
    };
    Ok(ShapeSpec { kind, pose })
}

fn scene<const D: usize>(shapes: &[FlatShape], base: &[f64], n: usize, half_size: Option<f64>) -> Result<Scene<D>>
where
    super::Geo<D>: super::Geometry<D>,
{
    let base = Frame::<D>::from_homogeneous(base, "base")?;
    let specs = shapes.iter().enumerate().map(|(i, s)| spec::<D>(s, i)).collect::<Result<Vec<_>>>()?;
    Scene::new(specs, base, n, half_size)
}

impl AnyScene {
    /// A scene of `dim` from flat shapes, its base pose and its grid.
    pub fn new(dim: usize, shapes: &[FlatShape], base: &[f64], n: usize, half_size: Option<f64>) -> Result<Self> {
        match dim {
            2 => Ok(AnyScene::D2(scene::<2>(shapes, base, n, half_size)?)),
            3 => Ok(AnyScene::D3(scene::<3>(shapes, base, n, half_size)?)),
            _ => Err(invalid!("dim must be 2 or 3, got {dim}")),
        }
    }

    /// Checks one flat shape of `dim` as a scene of it would, without
    /// building what a scene keeps (a mesh's parry structure, the grid).
    pub fn check_shape(dim: usize, shape: &FlatShape) -> Result<()> {
        let checked = match dim {
            2 => spec::<2>(shape, 0)?.check(),
            3 => spec::<3>(shape, 0)?.check(),
            _ => return Err(invalid!("dim must be 2 or 3, got {dim}")),
        };
        checked.map_err(|e| super::exact::of_shape(0, e))
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        match self {
            AnyScene::D2(_) => 2,
            AnyScene::D3(_) => 3,
        }
    }
    /// Grid divisions per axis.
    pub fn n(&self) -> usize {
        match self {
            AnyScene::D2(s) => s.grid().n(),
            AnyScene::D3(s) => s.grid().n(),
        }
    }
    /// h of the case space `[-h, h]^d`.
    pub fn half_size(&self) -> f64 {
        match self {
            AnyScene::D2(s) => s.grid().half_size(),
            AnyScene::D3(s) => s.grid().half_size(),
        }
    }

    /// Every shape drawn in the base frame (`Scene::drawings`): flat vertices
    /// and triangles (none in 2D, where the vertices trace an outline).
    pub fn drawings(&self) -> Vec<(Vec<f64>, Vec<u32>)> {
        fn flat<const D: usize>(d: super::Drawing<D>) -> (Vec<f64>, Vec<u32>) {
            (d.vertices.iter().flat_map(|p| p.iter().copied()).collect(), d.triangles.into_iter().flatten().collect())
        }
        match self {
            AnyScene::D2(s) => s.drawings().into_iter().map(flat).collect(),
            AnyScene::D3(s) => s.drawings().into_iter().map(flat).collect(),
        }
    }

    /// The conservative grid as a dimension-erased grid.
    pub fn grid(&self) -> crate::flat::AnyGrid {
        match self {
            AnyScene::D2(s) => crate::flat::AnyGrid::D2(s.grid().clone()),
            AnyScene::D3(s) => crate::flat::AnyGrid::D3(s.grid().clone()),
        }
    }

    /// The scene as the solvers see it in a collision mode.
    pub fn as_obstacles(&self, collision: Collision) -> AnyObstacles<'_> {
        match (self, collision) {
            (AnyScene::D2(s), Collision::Grid) => AnyObstacles::D2(s.grid()),
            (AnyScene::D3(s), Collision::Grid) => AnyObstacles::D3(s.grid()),
            (AnyScene::D2(s), Collision::Exact) => AnyObstacles::D2(s),
            (AnyScene::D3(s), Collision::Exact) => AnyObstacles::D3(s),
        }
    }
}
