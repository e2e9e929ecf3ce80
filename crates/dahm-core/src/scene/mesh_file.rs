//! Triangle meshes from STL (the stl_io crate, ASCII and binary) and OBJ
//! files (the tobj crate; polygon faces are triangulated).

use std::fs::File;
use std::io::{BufRead, BufReader, Cursor, ErrorKind, Read, Seek, SeekFrom};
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
            let mesh = read_stl(path)?;
            let vertices = mesh.vertices.iter().map(|v| v.0.map(f64::from)).collect();
            let triangles = mesh.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
            (vertices, triangles)
        }
        Some("obj") => {
            let models = read_obj(path)?;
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

fn open(path: &Path) -> Result<File> {
    File::open(path).map_err(|e| invalid!("cannot open mesh file {}: {e}", path.display()))
}

fn read_all(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| invalid!("cannot read mesh file {}: {e}", path.display()))
}

/// An STL file, ASCII or binary. The format is chosen as the reader does
/// (ASCII if it starts with "solid "), except that a file whose size is
/// exactly what its binary header claims is binary whatever its first
/// bytes (many binary writers put "solid" in the header).
fn read_stl(path: &Path) -> Result<stl_io::IndexedMesh> {
    let name = path.display();
    let mut file = open(path)?;
    let (header, size) = stl_header(path, &mut file)?;
    let binary_size = header.get(80..84).map(|c| 84 + 50 * u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    let ascii = header.starts_with(b"solid ") && binary_size != Some(size);
    if header.starts_with(b"solid ") && !ascii {
        // The reader would take it as ASCII: its first byte, in the
        // ignored header, is changed in a copy so that it reads it as binary.
        let mut bytes = read_all(path)?;
        bytes[0] = b' ';
        return stl_io::read_stl(&mut Cursor::new(bytes)).map_err(|e| invalid!("{name} is not a valid STL file: {e}"));
    }
    let e = match stl_io::read_stl(&mut file) {
        Ok(mesh) => return Ok(mesh),
        Err(e) => e,
    };
    if ascii {
        let bytes = read_all(path)?;
        if e.kind() == ErrorKind::UnexpectedEof {
            return Err(invalid!(
                "{name} is not a valid ASCII STL file: it ends after line {} without \"endsolid\" ({})",
                line_of(&bytes, bytes.len()).0,
                shortened(&e.to_string())
            ));
        }
        let (line, _) = failing_line(&bytes, |lines| drop(stl_io::read_stl(lines)));
        return Err(invalid!("{name} is not a valid ASCII STL file: line {line}: {}", shortened(&e.to_string())));
    }
    if let Some(needed) = binary_size.filter(|n| e.kind() == ErrorKind::UnexpectedEof && size < *n) {
        let claimed = (needed - 84) / 50;
        return Err(invalid!(
            "{name} is not a valid STL file: truncated: its header claims {claimed} triangles \
             ({needed} bytes), the file holds {size} bytes"
        ));
    }
    Err(invalid!("{name} is not a valid STL file: {e}"))
}

/// The first 84 bytes of a file (fewer if it is shorter), and its size,
/// the file left at its start.
fn stl_header(path: &Path, file: &mut File) -> Result<(Vec<u8>, u64)> {
    let io = |e: std::io::Error| invalid!("cannot read mesh file {}: {e}", path.display());
    let size = file.metadata().map_err(io)?.len();
    let mut header = Vec::with_capacity(84);
    file.by_ref().take(84).read_to_end(&mut header).map_err(io)?;
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    Ok((header, size))
}

/// The UTF-8 byte-order mark, which some editors write first.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// An OBJ file's models, read without its materials (a mesh keeps only
/// the geometry; a material library is not opened). A UTF-8 byte-order
/// mark is skipped, as in scenes.
fn read_obj(path: &Path) -> Result<Vec<tobj::Model>> {
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
    let parse = |mut reader: &mut dyn BufRead| {
        tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed)).map(|(models, _)| models)
    };
    let mut reader = BufReader::new(open(path)?);
    let starts_with_bom = reader.fill_buf().is_ok_and(|b| b.starts_with(BOM));
    if starts_with_bom {
        reader.consume(BOM.len());
    }
    let e = match parse(&mut reader) {
        Ok(models) => return Ok(models),
        Err(e) => e,
    };
    let name = path.display();
    let bytes = read_all(path)?;
    let text = &bytes[if starts_with_bom { BOM.len() } else { 0 }..];
    if let Err(bad) = std::str::from_utf8(text) {
        let at = bad.valid_up_to();
        let line = 1 + text[..at].iter().filter(|b| **b == b'\n').count();
        return Err(invalid!(
            "cannot read OBJ file {name}: line {line}: not UTF-8 text (byte 0x{:02x} at offset {}); OBJ files are text",
            text[at],
            at + bytes.len() - text.len()
        ));
    }
    use tobj::LoadError as E;
    // These are found when a model is put together, not on one line.
    let whole = [
        E::FaceVertexOutOfBounds,
        E::FaceTexCoordOutOfBounds,
        E::FaceNormalOutOfBounds,
        E::FaceColorOutOfBounds,
        E::InvalidPolygon,
    ];
    if whole.contains(&e) {
        return Err(invalid!("cannot read OBJ file {name}: {e}"));
    }
    let (line, text_of_line) = failing_line(text, |lines| drop(parse(&mut BufReader::new(lines))));
    let echo = shortened(&String::from_utf8_lossy(text_of_line));
    Err(invalid!("cannot read OBJ file {name}: line {line}: {e}: {echo:?}"))
}

/// Text handed out at most one line a read, so that a reader that stops
/// at a bad line (even through a `BufReader`) has read exactly through it.
struct LineByLine<'a> {
    text: &'a [u8],
    at: usize,
}

impl Read for LineByLine<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let rest = &self.text[self.at..];
        let line = rest.iter().position(|b| *b == b'\n').map_or(rest.len(), |i| i + 1);
        let n = line.min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        self.at += n;
        Ok(n)
    }
}

impl Seek for LineByLine<'_> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let len = self.text.len() as i64;
        let at = match to {
            SeekFrom::Start(n) => i64::try_from(n).unwrap_or(i64::MAX),
            SeekFrom::End(d) => len.saturating_add(d),
            SeekFrom::Current(d) => (self.at as i64).saturating_add(d),
        };
        self.at = at.clamp(0, len) as usize;
        Ok(self.at as u64)
    }
}

/// The 1-based number and the text (without its line break) of the line
/// at which `parse`, a reader that stops at the first bad line, stops on
/// `text`: one more pass, the line read last.
fn failing_line(text: &[u8], parse: impl FnOnce(&mut LineByLine<'_>)) -> (usize, &[u8]) {
    let mut lines = LineByLine { text, at: 0 };
    parse(&mut lines);
    line_of(text, lines.at)
}

/// The number and the text of the line that ends at byte `end` of `text`.
fn line_of(text: &[u8], end: usize) -> (usize, &[u8]) {
    let line = text[..end].strip_suffix(b"\n").unwrap_or(&text[..end]);
    let start = line.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    let number = 1 + text[..start].iter().filter(|b| **b == b'\n').count();
    let line = &line[start..];
    (number, line.strip_suffix(b"\r").unwrap_or(line))
}

/// At most this many characters of a file's text are echoed in a message.
const ECHOED: usize = 80;

/// `text`, its middle left out beyond [`ECHOED`] characters, with its
/// length: a message stays one short line whatever the file holds.
fn shortened(text: &str) -> String {
    let n = text.chars().count();
    if n <= ECHOED {
        return text.to_string();
    }
    let head: String = text.chars().take(ECHOED - 20).collect();
    let tail: String = text.chars().skip(n - 12).collect();
    format!("{head} ...({n} characters)... {tail}")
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

    const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

    fn loaded(name: &str, bytes: &[u8]) -> Result<MeshData> {
        let path = written(name, bytes);
        let got = load_mesh(&path);
        std::fs::remove_file(&path).unwrap();
        got
    }

    /// The cube as an ASCII STL, one facet per triangle of `CUBE_OBJ`.
    fn cube_stl() -> String {
        let v: Vec<&str> = CUBE_OBJ.lines().filter_map(|l| l.strip_prefix("v ")).collect();
        let mut text = String::from("solid cube\n");
        for f in CUBE_OBJ.lines().filter_map(|l| l.strip_prefix("f ")) {
            text += "facet normal 0 0 0\nouter loop\n";
            for i in f.split(' ') {
                text += &format!("vertex {}\n", v[i.parse::<usize>().unwrap() - 1]);
            }
            text += "endloop\nendfacet\n";
        }
        text + "endsolid cube\n"
    }

    #[test]
    fn an_obj_with_a_byte_order_mark_loads_as_without() {
        let plain = loaded("plain.obj", CUBE_OBJ.as_bytes()).unwrap();
        let marked = loaded("bom.obj", &[BOM, CUBE_OBJ.as_bytes()].concat()).unwrap();
        assert_eq!(marked, plain);
        assert_eq!(plain.1.len(), 12);
    }

    #[test]
    fn an_obj_parse_error_names_its_line_and_echoes_it() {
        let bad = CUBE_OBJ.replacen("v 1 0 0\n", "v 1 0\n", 1);
        let e = loaded("short.obj", bad.as_bytes()).unwrap_err().to_string();
        assert!(e.ends_with("line 2: position parse error: \"v 1 0\""), "{e}");
        let nul = CUBE_OBJ.replacen("v 1 1 1\n", "v 1 1\x001\n", 1);
        let e = loaded("nul.obj", nul.as_bytes()).unwrap_err().to_string();
        assert!(e.ends_with("line 7: position parse error: \"v 1 1\\01\""), "{e}");
        let long = CUBE_OBJ.replacen("f 4 5 8\n", &format!("f 4 5 {}\n", "9".repeat(100_000)), 1);
        let e = loaded("long.obj", long.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 20: face parse error: \"f 4 5 999"), "{e}");
        assert!(e.len() < 200 && e.contains("(100006 characters)"), "{e}");
    }

    #[test]
    fn a_truncated_ascii_stl_is_named_ascii_with_its_last_line() {
        let text = cube_stl();
        assert_eq!(loaded("cube.stl", text.as_bytes()).unwrap().1.len(), 12);
        let half: String = text.lines().take(40).map(|l| format!("{l}\n")).collect();
        let e = loaded("half.stl", half.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("is not a valid ASCII STL file: it ends after line 40 without \"endsolid\""), "{e}");
        assert!(!e.contains("header claims"), "{e}");
    }

    #[test]
    fn an_ascii_stl_error_names_its_line() {
        let bad = cube_stl().replacen("vertex 1 1 1\n", "vertex 1 1 x\n", 1);
        let line = 1 + bad.lines().position(|l| l == "vertex 1 1 x").unwrap();
        let e = loaded("bad.stl", bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains(&format!("is not a valid ASCII STL file: line {line}: ")), "{e}");
    }

    #[test]
    fn a_binary_stl_whose_header_starts_with_solid_loads() {
        let (vertices, triangles) = loaded("cube.obj", CUBE_OBJ.as_bytes()).unwrap();
        let mut bytes = b"solid made by a binary writer".to_vec();
        bytes.resize(80, b' ');
        bytes.extend((triangles.len() as u32).to_le_bytes());
        for t in &triangles {
            bytes.extend([0u8; 12]);
            for i in t {
                bytes.extend(vertices[*i as usize].iter().flat_map(|x| (*x as f32).to_le_bytes()));
            }
            bytes.extend([0u8; 2]);
        }
        assert_eq!(loaded("binary.stl", &bytes).unwrap().1.len(), 12);
    }

    #[test]
    fn an_obj_that_is_not_utf8_names_its_first_bad_byte() {
        let path = written("latin.obj", b"# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let e = load_mesh(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(e.ends_with("line 1: not UTF-8 text (byte 0xe9 at offset 5); OBJ files are text"), "{e}");
    }
}
