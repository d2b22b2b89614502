//! Wavefront OBJ. Reads `v` and `f` lines (`f v`, `v/vt`, `v//vn`, `v/vt/vn`, negative
//! relative indices), fan-triangulates polygons (around a corner that draws no zero-area
//! triangle where one does: see `src/io/fan.rs`), ignores everything else (a missing `.mtl`
//! is not an error), and keeps the file's vertex order and its unreferenced vertices.
//!
//! Hand-written rather than through tobj, because tobj renumbers vertices in order of use
//! and drops unreferenced ones (see the dependency notes), and fairing must write the
//! input's numbering back.

use super::fan::Runs;
use super::float_text::write_triple;
pub use super::obj_document::ObjDocument;
use super::obj_document::{vertex_rest, ObjChunk, ReadStart, STATE_KEYWORDS};
use super::VertexAttributes;
use crate::mesh::concat;
use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;
use std::io::Write;

/// Parse OBJ text; `source` names the file in messages.
pub fn read(bytes: &[u8], source: &str) -> Result<TriMesh> {
    Ok(parse(bytes, source, false)?.0)
}

/// Parse OBJ text into the mesh of its `v` and `f` lines and the document that writes every
/// line back ([`ObjDocument`]).
pub fn read_document(bytes: Vec<u8>, source: &str) -> Result<(TriMesh, ObjDocument)> {
    let (mesh, doc) = parse(&bytes, source, true)?;
    let mut doc = doc.unwrap_or_default();
    doc.text = bytes;
    Ok((mesh, doc))
}

/// Bytes per chunk of the parallel parse, at least (smaller files are one chunk).
const MIN_CHUNK_BYTES: usize = 1 << 20;

/// One chunk's mesh part: its vertices, its triangles (file vertex indices; polygons
/// fanned from corner 0, noted in `runs`) and the largest positive face index with its line
/// (forward references are checked, and the fans' apices chosen, once all are read).
struct ChunkMesh {
    positions: Vec<Vec3>,
    faces: Vec<[usize; 3]>,
    runs: Runs,
    max_index: (usize, usize),
}

/// The reader (with `record`, also the document of every line).
///
/// The text is cut into chunks at line ends and read on the rayon pool in two passes: the
/// first counts each chunk's lines, `v`/`vt`/`vn` lines and `usemtl`/`o`/`g`/`s` lines, so
/// that the second reads every chunk exactly as a reader going through the whole file
/// would (line numbers of the messages, relative indices, `vt`/`vn` ranges); the first
/// error in file order is the one reported, and the result does not depend on the chunks.
fn parse(bytes: &[u8], source: &str, record: bool) -> Result<(TriMesh, Option<ObjDocument>)> {
    let most = 4 * rayon::current_num_threads();
    parse_in_chunks(
        bytes,
        source,
        record,
        chunk_ranges(bytes, MIN_CHUNK_BYTES, most),
    )
}

/// [`parse`] over the chunks `ranges` (consecutive, each ending after a `\n` but the last).
fn parse_in_chunks(
    bytes: &[u8],
    source: &str,
    record: bool,
    ranges: Vec<std::ops::Range<usize>>,
) -> Result<(TriMesh, Option<ObjDocument>)> {
    let counts: Vec<ChunkCounts> = ranges
        .par_iter()
        .map(|r| ChunkCounts::of(&bytes[r.clone()]))
        .collect();
    let mut starts = Vec::with_capacity(ranges.len());
    let mut start = ReadStart::default();
    for c in &counts {
        starts.push(start);
        c.advance(&mut start);
    }
    let parsed: Vec<Result<(ChunkMesh, Option<ObjChunk>)>> = ranges
        .par_iter()
        .zip(&starts)
        .map(|(r, s)| parse_chunk(bytes, r.clone(), *s, source, record))
        .collect();
    let mut meshes = Vec::with_capacity(parsed.len());
    let mut docs = Vec::with_capacity(parsed.len());
    for p in parsed {
        let (mesh, doc) = p?;
        meshes.push(mesh);
        docs.extend(doc);
    }
    let vertices: usize = meshes.iter().map(|m| m.positions.len()).sum();
    // The largest index, at the first line that has it (as a reader going through the file).
    let max_index = meshes
        .iter()
        .map(|m| m.max_index)
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
        .unwrap_or((0, 0));
    if max_index.0 > vertices {
        return Err(bad_line(
            source,
            max_index.1,
            format!(
                "face index {} out of range (the file has {vertices} vertices)",
                max_index.0
            ),
        ));
    }
    let positions = concat(meshes.iter().map(|m| &m.positions[..]));
    // Each chunk's polygons fanned around their apices, and the rotated ones (first
    // triangle in the file, apex, corners).
    let rotated: Vec<Vec<(usize, usize, usize)>> = meshes
        .par_iter_mut()
        .map(|m| m.runs.refan(&positions, &mut m.faces))
        .collect();
    let faces = concat(meshes.iter().map(|m| &m.faces[..]));
    let doc = record.then(|| {
        let mut doc = ObjDocument::join(docs, vertices);
        let mut offset = 0;
        for (mesh, rotated) in meshes.iter().zip(rotated) {
            for (first, apex, n) in rotated {
                doc.rotate_fan(offset + first, apex, n);
            }
            offset += mesh.faces.len();
        }
        doc
    });
    Ok((TriMesh::new(positions, faces), doc))
}

/// The error for line `line` of `source`.
fn bad_line(source: &str, line: usize, msg: String) -> Error {
    Error::BadInput(format!("{source}:{line}: {msg}"))
}

/// Byte ranges of at most `most` chunks of at least `min_bytes` each (one for a smaller
/// text), about equal, each ending just after a `\n` (the last at the end of the text).
fn chunk_ranges(bytes: &[u8], min_bytes: usize, most: usize) -> Vec<std::ops::Range<usize>> {
    let wanted = (bytes.len() / min_bytes).clamp(1, most.max(1));
    let mut ranges = Vec::with_capacity(wanted);
    let mut start = 0;
    for k in 1..=wanted {
        let target = (bytes.len() * k / wanted).max(start);
        let end = match bytes[target..].iter().position(|&b| b == b'\n') {
            Some(i) if k < wanted => target + i + 1,
            _ => bytes.len(),
        };
        if end > start {
            ranges.push(start..end);
            start = end;
        }
    }
    ranges
}

/// The lines of a chunk: its `\n`-separated pieces, without the empty piece after a final
/// `\n` (which is the next chunk's start, or the end of the file).
fn chunk_lines(chunk: &[u8]) -> impl Iterator<Item = &[u8]> {
    let body = chunk.strip_suffix(b"\n").unwrap_or(chunk);
    let empty = chunk.is_empty();
    body.split(|&b| b == b'\n').filter(move |_| !empty)
}

/// What the first pass counts in a chunk (see [`parse`]).
#[derive(Default)]
struct ChunkCounts {
    lines: usize,
    vertices: usize,
    uvs: usize,
    normals: usize,
    /// The chunk's last `usemtl`, `o`, `g` and `s` lines (0-based within the chunk).
    state_lines: [Option<usize>; 4],
}

impl ChunkCounts {
    /// Count `chunk`'s lines as the reader and the document classify them: a line is a
    /// vertex when its trimmed first word is `v` (the reader), `vt`, `vn` and the state
    /// keywords by its first word (the document). Lines after one that is not UTF-8 are
    /// not counted: reading stops there with an error.
    fn of(chunk: &[u8]) -> ChunkCounts {
        let mut counts = ChunkCounts::default();
        for raw in chunk_lines(chunk) {
            let (reader, document) = match raw {
                [b'v', b' ' | b'\t', ..] => ("v", "v"),
                [b'f', b' ' | b'\t', ..] => ("f", "f"),
                [b'v', b't', b' ' | b'\t', ..] => ("vt", "vt"),
                [b'v', b'n', b' ' | b'\t', ..] => ("vn", "vn"),
                _ => match std::str::from_utf8(raw) {
                    Ok(line) => (
                        line.trim().split_ascii_whitespace().next().unwrap_or(""),
                        line.split_ascii_whitespace().next().unwrap_or(""),
                    ),
                    Err(_) => break,
                },
            };
            counts.vertices += usize::from(reader == "v");
            counts.uvs += usize::from(document == "vt");
            counts.normals += usize::from(document == "vn");
            if let Some(k) = STATE_KEYWORDS.iter().position(|&k| k == document) {
                counts.state_lines[k] = Some(counts.lines);
            }
            counts.lines += 1;
        }
        counts
    }

    /// Move `start` past this chunk.
    fn advance(&self, start: &mut ReadStart) {
        for (slot, line) in start.current.iter_mut().zip(self.state_lines) {
            if let Some(l) = line {
                *slot = Some((start.line + l) as u32);
            }
        }
        start.line += self.lines;
        start.vertices += self.vertices;
        start.uvs += self.uvs;
        start.normals += self.normals;
    }
}

/// Read the lines of `bytes[range]`, a chunk starting at `start` (with `record`, also its
/// document records).
fn parse_chunk(
    bytes: &[u8],
    range: std::ops::Range<usize>,
    start: ReadStart,
    source: &str,
    record: bool,
) -> Result<(ChunkMesh, Option<ObjChunk>)> {
    let chunk = &bytes[range.clone()];
    let mut doc = record.then(|| ObjChunk::new(start));
    let mut mesh = ChunkMesh {
        positions: Vec::with_capacity(chunk.len() / 64),
        faces: Vec::with_capacity(chunk.len() / 32),
        runs: Runs::default(),
        max_index: (0, 0),
    };
    let mut polygon: Vec<usize> = Vec::with_capacity(8);
    let mut offset = range.start;
    let (text, binary) = utf8_lines(chunk);
    let mut lines = 0;
    for (number, line) in text.enumerate() {
        lines += 1;
        let line_no = start.line + number + 1;
        let line_start = offset;
        offset += line.len() + 1;
        let bad = |msg: String| bad_line(source, line_no, msg);
        let trimmed = line.trim();
        if let Some(doc) = doc.as_mut() {
            if !is_plain_vertex(line, trimmed) {
                doc.record(line, line_start).map_err(bad)?;
            }
        }
        let vertices = start.vertices + mesh.positions.len();
        let mut tokens = trimmed.split_ascii_whitespace();
        match tokens.next() {
            Some("v") => {
                if let Some(doc) = doc.as_mut().filter(|_| is_plain_vertex(line, trimmed)) {
                    let (rest, colored) = vertex_rest(line, tokens.clone());
                    doc.record_vertex(line, line_start, rest, colored)
                        .map_err(bad)?;
                }
                mesh.positions.push(parse_vertex(tokens).map_err(bad)?)
            }
            Some("f") => {
                let slashes =
                    parse_polygon(tokens, vertices, line_no, &mut mesh.max_index, &mut polygon)
                        .map_err(bad)?;
                mesh.runs.polygon(mesh.faces.len(), polygon.len());
                super::fan::push_fan(&mut mesh.faces, &polygon, 0);
                if let Some(doc) = doc.as_mut() {
                    doc.fan_corners(line, &polygon, vertices, slashes);
                }
            }
            _ => {}
        }
    }
    if binary {
        let line_no = start.line + lines + 1;
        return Err(bad_line(
            source,
            line_no,
            "binary data in a text OBJ file".into(),
        ));
    }
    Ok((mesh, doc))
}

/// The lines of `chunk` (as [`chunk_lines`]) up to the first that is not UTF-8, and whether
/// there is one (the chunk is validated at once, not line by line).
fn utf8_lines(chunk: &[u8]) -> (impl Iterator<Item = &str>, bool) {
    let (text, binary) = match std::str::from_utf8(chunk) {
        Ok(text) => (text, false),
        Err(e) => {
            // The valid text up to the start of the line with the bad byte.
            let cut = chunk[..e.valid_up_to()]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
            (std::str::from_utf8(&chunk[..cut]).unwrap_or_default(), true)
        }
    };
    let body = text.strip_suffix('\n').unwrap_or(text);
    let empty = text.is_empty();
    (body.split('\n').filter(move |_| !empty), binary)
}

/// True for a `v` line whose words the reader (after trimming) and the document (without)
/// see alike: its ends hold no whitespace but ASCII (the common case, read in one pass).
fn is_plain_vertex(line: &str, trimmed: &str) -> bool {
    matches!(line.as_bytes(), [b'v', b' ' | b'\t', ..]) && trimmed.len() == line.trim_ascii().len()
}

/// The position of a `v` line from the words after `v`.
fn parse_vertex(mut tokens: std::str::SplitAsciiWhitespace) -> std::result::Result<Vec3, String> {
    let mut c = [0.0f64; 3];
    for (k, slot) in c.iter_mut().enumerate() {
        let t = tokens
            .next()
            .ok_or_else(|| format!("vertex has {k} coordinates, needs 3"))?;
        *slot = t.parse().map_err(|_| format!("bad coordinate '{t}'"))?;
        if !slot.is_finite() {
            return Err(format!("non-finite coordinate '{t}'"));
        }
    }
    Ok(Vec3::new(c[0], c[1], c[2]))
}

/// The file vertices of an `f` line (words after `f`) into `polygon`, with `vertices` `v`
/// lines before it (line `line_no`); `max_index` keeps the largest positive index and its
/// line. True when a word has a `/` (corner attributes).
fn parse_polygon(
    tokens: std::str::SplitAsciiWhitespace,
    vertices: usize,
    line_no: usize,
    max_index: &mut (usize, usize),
    polygon: &mut Vec<usize>,
) -> std::result::Result<bool, String> {
    polygon.clear();
    let mut slashes = false;
    for t in tokens {
        let end = t.bytes().position(|b| b == b'/').unwrap_or(t.len());
        slashes |= end < t.len();
        let i = parse_index(&t[..end]).ok_or_else(|| format!("bad face index '{t}'"))?;
        let v = if i > 0 {
            let v = (i - 1) as usize;
            if v >= max_index.0 {
                *max_index = (v + 1, line_no);
            }
            v
        } else if i < 0 && i.unsigned_abs() <= vertices as u64 {
            // unsigned_abs: `-i` would overflow for i64::MIN.
            vertices - i.unsigned_abs() as usize
        } else {
            return Err(format!(
                "face index {i} out of range ({vertices} vertices so far)"
            ));
        };
        polygon.push(v);
    }
    if polygon.len() < 3 {
        return Err(format!(
            "face has {} vertices, needs at least 3",
            polygon.len()
        ));
    }
    // (Sort-based for long polygons: a pairwise check is quadratic.)
    if let Some(v) = super::ply::repeated(polygon) {
        return Err(format!("face repeats vertex {} (1-based)", v + 1));
    }
    Ok(slashes)
}

/// An OBJ index as `i64` parses it (plain digits without the general parser).
fn parse_index(text: &str) -> Option<i64> {
    let digits = text.as_bytes();
    if !digits.is_empty() && digits.len() <= 18 && digits.iter().all(u8::is_ascii_digit) {
        return Some(digits.iter().fold(0, |n, &d| 10 * n + i64::from(d - b'0')));
    }
    text.parse().ok()
}

/// Write OBJ text: `v x y z` lines (with `r g b` in [0, 1] appended when colours are
/// given; normals as `vn` lines referenced by the faces), then `f` lines, 1-based.
pub fn write(
    w: &mut dyn Write,
    mesh: &TriMesh,
    attributes: &VertexAttributes,
) -> std::io::Result<()> {
    writeln!(w, "# written by fair {}", env!("CARGO_PKG_VERSION"))?;
    let mut line = Vec::new();
    for (v, p) in mesh.positions.iter().enumerate() {
        match attributes.colors {
            Some(c) => {
                let [r, g, b] = c[v];
                writeln!(
                    w,
                    "v {:?} {:?} {:?} {:.4} {:.4} {:.4}",
                    p.x,
                    p.y,
                    p.z,
                    r as f64 / 255.0,
                    g as f64 / 255.0,
                    b as f64 / 255.0
                )?
            }
            None => {
                write_triple(w, &mut line, "v ", [p.x, p.y, p.z])?;
                writeln!(w)?
            }
        }
    }
    if let Some(normals) = attributes.normals {
        for n in normals {
            write_triple(w, &mut line, "vn ", [n.x, n.y, n.z])?;
            writeln!(w)?;
        }
        for &[a, b, c] in &mesh.faces {
            writeln!(w, "f {0}//{0} {1}//{1} {2}//{2}", a + 1, b + 1, c + 1)?;
        }
    } else {
        for &[a, b, c] in &mesh.faces {
            writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mesh, the document (every field, through `Debug`) or the error of `text` read in
    /// chunks of about `bytes` bytes.
    fn read_in_chunks(text: &[u8], bytes: usize) -> String {
        let ranges = chunk_ranges(text, bytes, usize::MAX);
        match parse_in_chunks(text, "t.obj", true, ranges) {
            Ok((mesh, doc)) => format!("{mesh:?}\n{doc:?}"),
            Err(e) => e.to_string(),
        }
    }

    /// Chunks of every size read a file as one chunk does.
    fn assert_chunking_invisible(text: &[u8]) {
        let whole = read_in_chunks(text, usize::MAX);
        for bytes in [1, 2, 7, 16, 40, 100, 333] {
            assert_eq!(
                read_in_chunks(text, bytes),
                whole,
                "chunks of {bytes} bytes"
            );
        }
    }

    #[test]
    fn chunks_keep_attributes_states_and_relative_indices() {
        let text = "# a comment\r\nmtllib m.mtl\no obj\nv 0 0 0\nv 1 0 0 0.5 0.5 0.5\nvt 0 0\n\
                    vt 1 0\nvn 0 0 1\ng one\nusemtl red\nf 1/1/1 2/2/1 4/-1/1\nv 0 1 0\n\
                    s 1\nf -3 -2 -1\nv 1 1 0\n\tf 2//1 5//1 4//1 3//1\nusemtl red\ng one\n\
                    f 1/2 2/1 3/2\nl 1 2\nv 2 2 2\u{3000}\nf 1 3 6\n";
        assert_chunking_invisible(text.as_bytes());
        assert_chunking_invisible(&text.as_bytes()[..text.len() - 1]);
    }

    #[test]
    fn chunks_report_the_first_error_with_its_line() {
        let good = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        for bad in [
            "f 1 2 -9\n",
            "v 1 x 0\n",
            "f 1 2\n",
            "f 1 2 2\n",
            "f 1 2 99\n",
            "v 1 1e999 0\n",
            "\u{00ff}\n",
        ] {
            let text = format!("{good}{good}{bad}{good}f 1 2 77\n{bad}");
            let mut bytes = text.into_bytes();
            if bad.starts_with('\u{00ff}') {
                let at = bytes.iter().position(|&b| b == 0xc3).unwrap();
                bytes[at] = 0xff;
            }
            let whole = read_in_chunks(&bytes, usize::MAX);
            assert!(whole.starts_with("t.obj:"), "{whole}");
            assert_chunking_invisible(&bytes);
        }
    }

    /// Merged quads (a hexagon) and a T-junction pentagon whose faces come before their
    /// vertices, a clean quad, and a `vt`/`vn` per corner: at vertex v (0-based), `vt`
    /// 10 − v and `vn` v % 3 (0-based).
    const COLLINEAR: &str = "vt 0 0\nvt 0 0.1\nvt 0 0.2\nvt 0 0.3\nvt 0 0.4\nvt 0 0.5\n\
        vt 0 0.6\nvt 0 0.7\nvt 0 0.8\nvt 0 0.9\nvt 0 1\nvn 0 0 1\nvn 0 0 -1\nvn 1 0 0\n\
        f 1/11/1 2/10/2 3/9/3 4/8/1 5/7/2 6/6/3\nf 7/5/1 8/4/2 9/3/3 10/2/1 11/1/2\n\
        f 1/11/1 3/9/3 4/8/1 6/6/3\n\
        v 0 0 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 0 1 0\n\
        v 3 0 0\nv 3.5 0 0\nv 4 0 0\nv 4 1 0\nv 3 1 0\n";

    #[test]
    fn rotated_fans_keep_each_corners_vt_and_vn() {
        let (mesh, doc) = read_document(COLLINEAR.as_bytes().to_vec(), "t.obj").unwrap();
        assert_eq!(mesh.faces.len(), 4 + 3 + 2);
        // The hexagon around a midpoint corner, the pentagon around its T-junction corner,
        // the quad from its first corner.
        assert_eq!(mesh.faces[0], [1, 2, 3]);
        assert_eq!(mesh.faces[4][0], 7);
        assert_eq!(mesh.faces[7..], [[0, 2, 3], [0, 3, 5]]);
        for t in 0..mesh.faces.len() {
            let [a, b, c] = mesh.triangle(t);
            assert!((b - a).cross(&(c - a)).z > 0.0, "face {t}");
            for (c, &v) in mesh.faces[t].iter().enumerate() {
                let corner = 3 * t + c;
                assert_eq!(doc.corner_vt_of(corner) as usize, 10 - v, "{t} {c}");
                assert_eq!(doc.corner_vn_of(corner) as usize, v % 3, "{t} {c}");
            }
        }
        assert_eq!(doc.apices.corner(0, 1, 0), 1);
        assert_eq!(doc.apices.corner(4, 3, 2), 0);
        assert_eq!(doc.apices.corner(7, 2, 2), 3);
        assert_chunking_invisible(COLLINEAR.as_bytes());
    }

    #[test]
    fn chunks_read_the_shared_meshes_as_one() {
        let Some(dir) = std::env::var_os("FAIR_TEST_MESHES") else {
            eprintln!("FAIR_TEST_MESHES not set: skipped");
            return;
        };
        for name in ["bob_tri.obj", "spot.obj"] {
            let text = std::fs::read(std::path::Path::new(&dir).join(name)).unwrap();
            let whole = read_in_chunks(&text, usize::MAX);
            for bytes in [4096, 65536] {
                assert_eq!(read_in_chunks(&text, bytes), whole, "{name}, {bytes} bytes");
            }
        }
    }
}
