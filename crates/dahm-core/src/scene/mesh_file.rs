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
            let mesh = stl_io::read_stl(&mut file).map_err(|e| stl_error(path, &e))?;
            let vertices = mesh.vertices.iter().map(|v| v.0.map(f64::from)).collect();
            let triangles = mesh.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
            (vertices, triangles)
        }
        Some("obj") => {
            let options = tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
            let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| obj_error(path, e))?;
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

/// Why an STL file could not be read. A binary file shorter than its header
/// says (84 bytes, then 50 a triangle) is named truncated with both
/// counts, instead of the reader's "failed to fill whole buffer".
fn stl_error(path: &Path, e: &std::io::Error) -> crate::Error {
    let name = path.display();
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        if let Some((claimed, size)) = stl_header(path) {
            let needed = 84 + 50 * u64::from(claimed);
            if size < needed {
                return invalid!(
                    "{name} is not a valid STL file: truncated: its header claims {claimed} triangles \
                     ({needed} bytes), the file holds {size} bytes"
                );
            }
        }
    }
    invalid!("{name} is not a valid STL file: {e}")
}

/// Why an OBJ file could not be read: text that is not UTF-8 is named with
/// its first bad byte (the reader says only "read error").
fn obj_error(path: &Path, e: tobj::LoadError) -> crate::Error {
    let name = path.display();
    if let Ok(bytes) = std::fs::read(path) {
        if let Err(bad) = std::str::from_utf8(&bytes) {
            let at = bad.valid_up_to();
            return invalid!(
                "cannot read OBJ file {name}: not UTF-8 text (byte 0x{:02x} at offset {at}); OBJ files are text",
                bytes[at]
            );
        }
    }
    invalid!("cannot read OBJ file {name}: {e}")
}

/// The triangle count a binary STL header claims, and the file's size.
fn stl_header(path: &Path) -> Option<(u32, u64)> {
    use std::io::Read;
    let mut file = std::fs::File::open(path).ok()?;
    let size = file.metadata().ok()?.len();
    let mut header = [0u8; 84];
    file.read_exact(&mut header).ok()?;
    Some((u32::from_le_bytes([header[80], header[81], header[82], header[83]]), size))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("dahm-mesh-file-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn a_truncated_stl_says_what_its_header_claims() {
        let mut bytes = vec![0u8; 84];
        bytes[80..84].copy_from_slice(&(1u32 << 31).to_le_bytes());
        let path = written("trunc.stl", &bytes);
        let e = load_mesh(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(
            e.ends_with(
                "truncated: its header claims 2147483648 triangles (107374182484 bytes), the file holds 84 bytes"
            ),
            "{e}"
        );
    }

    #[test]
    fn an_obj_that_is_not_utf8_names_its_first_bad_byte() {
        let path = written("latin.obj", b"# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let e = load_mesh(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(e.ends_with("not UTF-8 text (byte 0xe9 at offset 5); OBJ files are text"), "{e}");
    }
}
