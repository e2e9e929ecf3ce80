//! Triangle meshes from STL (the stl_io crate, ASCII and binary) and OBJ
//! files (the tobj crate; polygon faces are triangulated).

use std::path::Path;

use crate::error::{invalid, Result};

/// A mesh's vertices and its triangles (indices into the vertices).
pub type MeshData = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The vertices and triangles of a mesh file, chosen by its extension
/// (`.stl` or `.obj`, any case). All the objects of an OBJ file are merged.
pub fn load_mesh(path: &Path) -> Result<MeshData> {
    let name = path.display();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (vertices, triangles) = match ext.as_deref() {
        Some("stl") => {
            let mut file = std::fs::File::open(path).map_err(|e| invalid!("cannot open mesh file {name}: {e}"))?;
            let mesh = stl_io::read_stl(&mut file).map_err(|e| invalid!("{name} is not a valid STL file: {e}"))?;
            let vertices = mesh.vertices.iter().map(|v| v.0.map(f64::from)).collect();
            let triangles = mesh.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
            (vertices, triangles)
        }
        Some("obj") => {
            let options = tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
            let (models, _materials) =
                tobj::load_obj(path, &options).map_err(|e| invalid!("cannot read OBJ file {name}: {e}"))?;
            let mut vertices: Vec<[f64; 3]> = Vec::new();
            let mut triangles = Vec::new();
            for model in &models {
                let offset = vertices.len() as u32;
                vertices.extend(model.mesh.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
                triangles
                    .extend(model.mesh.indices.chunks_exact(3).map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]));
            }
            (vertices, triangles)
        }
        _ => return Err(invalid!("mesh file {name} must end in .stl or .obj")),
    };
    if triangles.is_empty() {
        return Err(invalid!("mesh file {name} holds no triangles"));
    }
    Ok((vertices, triangles))
}
