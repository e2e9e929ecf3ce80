//! Obstacles as shapes (parry): boxes, balls, capsules, convex hulls,
//! polygons and meshes placed in the world; the grid rasterised from them
//! conservatively; and the exact collision of module bodies with them
//! (docs/algorithm.md §13).

mod drawing;
mod exact;
mod flat;
mod mesh_file;
mod raster;
mod shape;

pub use crate::geometry::{Geo, Geometry};
pub use drawing::{Draw, Drawing};
pub use exact::Scene;
pub use flat::{AnyScene, Collision, FlatShape};
pub use mesh_file::{load_mesh, MeshData};
pub use raster::TOUCH;
pub use shape::{Kind, ShapeSpec};

#[cfg(test)]
mod tests;
