//! Triangle meshes from STL (the stl_io crate, ASCII and binary) and OBJ
//! files (the tobj crate; polygon faces are triangulated), at most
//! [`MAX_MESH_TRIANGLES`] triangles, Ctrl-C polled while they are read.

use std::fs::File;
use std::io::{BufRead, BufReader, Cursor, ErrorKind, Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{invalid, Error, Result};

/// The most triangles a mesh file may hold: a binary STL of 2^20 triangles
/// (50 MB) is read and checked in 1.3-1.6 s on two busy cores, and the
/// parry structure of a scene that holds it takes 6-7 s more at 0.8 GB;
/// twice as many took twice the time and memory. A binary STL is refused by its
/// header's count before it is read, a text file as soon as the count
/// passes the limit.
pub const MAX_MESH_TRIANGLES: usize = 1 << 20;

/// A mesh's vertices and its triangles (indices into the vertices).
pub type MeshData = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The vertices and triangles of a mesh file, chosen by its extension
/// (`.stl` or `.obj`, any case). All the objects of an OBJ file are merged.
pub fn load_mesh(path: &Path) -> Result<MeshData> {
    let name = path.display();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (vertices, triangles) = match ext.as_deref() {
        Some("stl") => read_stl(path)?,
        Some("obj") => {
            let models = read_obj(path)?;
            let mut vertices: Vec<[f64; 3]> = Vec::new();
            let mut triangles = Vec::new();
            for model in &models {
                crate::interrupt::check()?;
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
fn read_stl(path: &Path) -> Result<MeshData> {
    let name = path.display();
    let mut file = open(path)?;
    let (header, size) = stl_header(path, &mut file)?;
    let binary_size = header.get(80..84).map(|c| 84 + 50 * u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    let ascii = header.starts_with(b"solid ") && binary_size != Some(size);
    if let Some(needed) = binary_size.filter(|_| !ascii) {
        let claimed = (needed - 84) / 50;
        if claimed > MAX_MESH_TRIANGLES as u64 {
            return Err(invalid!(
                "mesh file {name} holds {claimed} triangles by its header; a mesh may have at most {MAX_MESH_TRIANGLES}"
            ));
        }
        // The format has nothing after the triangles: more bytes mean a
        // wrong count (the reader would stop at the count, silently).
        if size > needed {
            return Err(invalid!(
                "{name} is not a valid STL file: its header claims {claimed} triangles ({needed} bytes), \
                 the file holds {size} bytes"
            ));
        }
    }
    if header.starts_with(b"solid ") && !ascii {
        // The reader would take it as ASCII: its first byte, in the
        // ignored header, is changed in a copy so that it reads it as binary.
        let mut bytes = read_all(path)?;
        bytes[0] = b' ';
        return stl_triangles(path, &mut Cursor::new(bytes))?
            .map_err(|e| invalid!("{name} is not a valid STL file: {e}"));
    }
    let e = match stl_triangles(path, &mut file)? {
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
        let (line, _) = failing_line(&bytes, |lines| drop(stl_triangles(path, lines)));
        crate::interrupt::check()?;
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

/// The triangles an STL reader gives, equal vertices merged (as stl_io
/// does), Ctrl-C polled between triangles and their count held to
/// [`MAX_MESH_TRIANGLES`]; the inner error is the reader's.
fn stl_triangles(path: &Path, read: &mut (impl Read + Seek)) -> Result<std::io::Result<MeshData>> {
    let triangles_read = match stl_io::create_stl_reader(read) {
        Ok(reader) => reader,
        Err(e) => return Ok(Err(e)),
    };
    let mut corners = Vec::new();
    for triangle in triangles_read {
        crate::interrupt::check()?;
        let triangle = match triangle {
            Ok(t) => t,
            Err(e) => return Ok(Err(e)),
        };
        if corners.len() == 3 * MAX_MESH_TRIANGLES {
            return Err(too_many(path));
        }
        // Bit patterns: f32 has no Eq, and equal bits are one vertex.
        corners.extend(triangle.vertices.map(|v| v.0.map(f32::to_bits)));
    }
    Ok(Ok(merged(&corners)))
}

/// Triangles of `corners` (three a triangle), corners of equal bits one
/// vertex, numbered in the order they first appear. A sort, not a hash map:
/// the million triangles of the largest file merge in a fraction of a second.
fn merged(corners: &[[u32; 3]]) -> MeshData {
    let mut order: Vec<([u32; 3], u32)> = corners.iter().copied().zip(0..).collect();
    order.sort_unstable();
    // Each corner's first corner of the same bits.
    let mut first = vec![0u32; corners.len()];
    for w in 0..order.len() {
        let (bits, c) = order[w];
        first[c as usize] = if w > 0 && order[w - 1].0 == bits { first[order[w - 1].1 as usize] } else { c };
    }
    let (mut vertices, mut id) = (Vec::new(), vec![0u32; corners.len()]);
    for (c, bits) in corners.iter().enumerate() {
        let f = first[c] as usize;
        id[c] = if f == c {
            vertices.push(bits.map(|b| f64::from(f32::from_bits(b))));
            vertices.len() as u32 - 1
        } else {
            id[f]
        };
    }
    (vertices, id.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect())
}

fn too_many(path: &Path) -> Error {
    invalid!("mesh file {} holds more than {MAX_MESH_TRIANGLES} triangles, the most a mesh may have", path.display())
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
    count_obj_triangles(path)?;
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
    let parse = |reader: &mut dyn BufRead| {
        let mut reader = Polled(reader);
        tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed)).map(|(models, _)| models)
    };
    let mut reader = BufReader::new(open(path)?);
    let starts_with_bom = reader.fill_buf().is_ok_and(|b| b.starts_with(BOM));
    if starts_with_bom {
        reader.consume(BOM.len());
    }
    let e = match parse(&mut reader) {
        Ok(models) => return Ok(models),
        Err(_) if crate::interrupt::requested() => return Err(Error::Interrupted),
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
    crate::interrupt::check()?;
    let echo = shortened(&String::from_utf8_lossy(text_of_line));
    Err(invalid!("cannot read OBJ file {name}: line {line}: {e}: {echo:?}"))
}

/// Refuses an OBJ file as soon as its faces make more than
/// [`MAX_MESH_TRIANGLES`] triangles (a face of k corners makes k - 2), in
/// one pass before it is parsed.
fn count_obj_triangles(path: &Path) -> Result<()> {
    let mut reader = BufReader::new(open(path)?);
    let (mut line, mut triangles) = (Vec::new(), 0usize);
    loop {
        crate::interrupt::check()?;
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .map_err(|e| invalid!("cannot read mesh file {}: {e}", path.display()))?;
        if n == 0 {
            return Ok(());
        }
        let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        if words.next() == Some(b"f") {
            triangles += words.count().saturating_sub(2);
            if triangles > MAX_MESH_TRIANGLES {
                return Err(too_many(path));
            }
        }
    }
}

/// A reader that polls Ctrl-C at each refill and fails once a stop is
/// requested (tobj reads the whole file in one call).
struct Polled<'a>(&'a mut dyn BufRead);

impl Read for Polled<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(buf.len());
        buf[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for Polled<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        crate::interrupt::check().map_err(|_| std::io::Error::other("interrupted"))?;
        self.0.fill_buf()
    }
    fn consume(&mut self, n: usize) {
        self.0.consume(n)
    }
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

    /// A binary STL of `count` triangles by its header, `records` zero
    /// triangles after it and `extra` bytes after those.
    fn binary(count: u32, records: usize, extra: usize) -> Vec<u8> {
        let mut bytes = vec![0u8; 80];
        bytes.extend(count.to_le_bytes());
        bytes.resize(84 + 50 * records + extra, 0);
        bytes
    }

    #[test]
    fn equal_corners_are_one_vertex_numbered_as_they_first_appear() {
        let c = |x: f32, y: f32| [x.to_bits(), y.to_bits(), 0];
        let corners = [c(1.0, 0.0), c(0.0, 0.0), c(2.0, 0.0), c(0.0, 0.0), c(3.0, 0.0), c(1.0, 0.0), c(-0.0, 0.0)];
        let (vertices, triangles) = merged(&corners[..6]);
        assert_eq!(vertices, vec![[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]);
        assert_eq!(triangles, vec![[0, 1, 2], [1, 3, 0]]);
        // -0 and 0 differ in bits: the mesh check merges equal coordinates.
        assert_eq!(merged(&[corners[1], corners[6], corners[0]]).0.len(), 3);
    }

    #[test]
    fn a_truncated_stl_says_what_its_header_claims() {
        let e = loaded("trunc.stl", &binary(1000, 0, 0)).unwrap_err().to_string();
        assert!(
            e.ends_with("truncated: its header claims 1000 triangles (50084 bytes), the file holds 84 bytes"),
            "{e}"
        );
    }

    #[test]
    fn an_stl_with_more_bytes_than_its_header_claims_is_refused() {
        for (records, extra) in [(12, 0), (3, 1)] {
            let e = loaded("long.stl", &binary(3, records, extra)).unwrap_err().to_string();
            let size = 84 + 50 * records + extra;
            assert!(
                e.ends_with(&format!("its header claims 3 triangles (234 bytes), the file holds {size} bytes")),
                "{e}"
            );
        }
    }

    #[test]
    fn a_mesh_file_of_more_triangles_than_the_limit_is_refused() {
        let e = loaded("huge.stl", &binary(u32::MAX, 0, 0)).unwrap_err().to_string();
        assert!(e.ends_with("holds 4294967295 triangles by its header; a mesh may have at most 1048576"), "{e}");
        let most = MAX_MESH_TRIANGLES as u32;
        assert_eq!(loaded("most.stl", &binary(most, most as usize, 0)).unwrap().1.len(), MAX_MESH_TRIANGLES);
        // A text file is refused as it passes the limit: one facet more.
        let facet = "facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 0\nvertex 0 0 0\nendloop\nendfacet\n";
        let text = format!("solid big\n{}endsolid big\n", facet.repeat(MAX_MESH_TRIANGLES + 1));
        let path = Path::new("big.stl");
        let e = stl_triangles(path, &mut Cursor::new(text.as_bytes())).unwrap_err().to_string();
        assert_eq!(e, "mesh file big.stl holds more than 1048576 triangles, the most a mesh may have");
        let at_limit = text.replacen(facet, "", 1);
        assert_eq!(
            stl_triangles(path, &mut Cursor::new(at_limit.as_bytes())).unwrap().unwrap().1.len(),
            MAX_MESH_TRIANGLES
        );
        // An OBJ face of k corners makes k - 2 triangles.
        let face = |k: usize| (1..=k).map(|i| format!(" {i}")).collect::<String>();
        let obj = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf{}\n", face(MAX_MESH_TRIANGLES + 3));
        let e = loaded("big.obj", obj.as_bytes()).unwrap_err().to_string();
        assert!(e.ends_with("big.obj holds more than 1048576 triangles, the most a mesh may have"), "{e}");
        let obj = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf{}\n", face(MAX_MESH_TRIANGLES + 2));
        let e = loaded("limit.obj", obj.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("cannot read OBJ file") && !e.contains("more than"), "{e}");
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
