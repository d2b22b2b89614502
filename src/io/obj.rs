//! Wavefront OBJ. Reads `v` and `f` lines (`f v`, `v/vt`, `v//vn`, `v/vt/vn`, negative
//! relative indices), fan-triangulates polygons, ignores everything else (a missing `.mtl`
//! is not an error), and keeps the file's vertex order and its unreferenced vertices.
//!
//! Hand-written rather than through tobj, because tobj renumbers vertices in order of use
//! and drops unreferenced ones (see the dependency notes), and fairing must write the
//! input's numbering back.

pub use super::obj_document::ObjDocument;
use super::VertexAttributes;
use crate::{Error, Result, TriMesh, Vec3};
use std::io::Write;

/// Parse OBJ text; `source` names the file in messages.
pub fn read(bytes: &[u8], source: &str) -> Result<TriMesh> {
    parse(bytes, source, None)
}

/// Parse OBJ text into the mesh of its `v` and `f` lines and the document that writes every
/// line back ([`ObjDocument`]).
pub fn read_document(bytes: Vec<u8>, source: &str) -> Result<(TriMesh, ObjDocument)> {
    let mut doc = ObjDocument::default();
    let mesh = parse(&bytes, source, Some(&mut doc))?;
    doc.drop_absent_corner_attributes();
    doc.text = bytes;
    Ok((mesh, doc))
}

/// The reader; with `doc` every line is also recorded.
fn parse(bytes: &[u8], source: &str, mut doc: Option<&mut ObjDocument>) -> Result<TriMesh> {
    let bad = |line: usize, msg: String| Error::BadInput(format!("{source}:{line}: {msg}"));
    let mut positions: Vec<Vec3> = Vec::with_capacity(bytes.len() / 64);
    let mut faces: Vec<[usize; 3]> = Vec::with_capacity(bytes.len() / 32);
    let mut polygon: Vec<usize> = Vec::with_capacity(8);
    // Largest positive index seen and its line: forward references are resolved at the end.
    let mut max_index = (0usize, 0usize);
    let mut offset = 0usize;
    for (number, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = number + 1;
        let start = offset;
        offset += raw.len() + 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| bad(line_no, "binary data in a text OBJ file".into()))?;
        if let Some(doc) = doc.as_deref_mut() {
            if start < bytes.len() {
                doc.record(line, start, positions.len(), faces.len())
                    .map_err(|msg| bad(line_no, msg))?;
            }
        }
        let line = line.trim();
        let mut tokens = line.split_ascii_whitespace();
        match tokens.next() {
            Some("v") => {
                let mut c = [0.0f64; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let t = tokens.next().ok_or_else(|| {
                        bad(line_no, format!("vertex has {k} coordinates, needs 3"))
                    })?;
                    *slot = t
                        .parse()
                        .map_err(|_| bad(line_no, format!("bad coordinate '{t}'")))?;
                    if !slot.is_finite() {
                        return Err(bad(line_no, format!("non-finite coordinate '{t}'")));
                    }
                }
                positions.push(Vec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                polygon.clear();
                for t in tokens {
                    let index_text = t.split('/').next().unwrap_or("");
                    let i: i64 = index_text
                        .parse()
                        .map_err(|_| bad(line_no, format!("bad face index '{t}'")))?;
                    let v = if i > 0 {
                        let v = (i - 1) as usize;
                        if v >= max_index.0 {
                            max_index = (v + 1, line_no);
                        }
                        v
                    } else if i < 0 && i.unsigned_abs() <= positions.len() as u64 {
                        // unsigned_abs: `-i` would overflow for i64::MIN.
                        positions.len() - i.unsigned_abs() as usize
                    } else {
                        return Err(bad(
                            line_no,
                            format!(
                                "face index {i} out of range ({} vertices so far)",
                                positions.len()
                            ),
                        ));
                    };
                    polygon.push(v);
                }
                if polygon.len() < 3 {
                    return Err(bad(
                        line_no,
                        format!("face has {} vertices, needs at least 3", polygon.len()),
                    ));
                }
                // (Sort-based for long polygons: a pairwise check is quadratic.)
                if let Some(v) = super::ply::repeated(&polygon) {
                    return Err(bad(
                        line_no,
                        format!("face repeats vertex {} (1-based)", v + 1),
                    ));
                }
                for k in 1..polygon.len() - 1 {
                    faces.push([polygon[0], polygon[k], polygon[k + 1]]);
                }
                if let Some(doc) = doc.as_deref_mut() {
                    doc.fan_corners(line, &polygon, positions.len());
                }
            }
            _ => {}
        }
    }
    if max_index.0 > positions.len() {
        return Err(bad(
            max_index.1,
            format!(
                "face index {} out of range (the file has {} vertices)",
                max_index.0,
                positions.len()
            ),
        ));
    }
    Ok(TriMesh::new(positions, faces))
}

/// Write OBJ text: `v x y z` lines (with `r g b` in [0, 1] appended when colours are
/// given; normals as `vn` lines referenced by the faces), then `f` lines, 1-based.
pub fn write(
    w: &mut dyn Write,
    mesh: &TriMesh,
    attributes: &VertexAttributes,
) -> std::io::Result<()> {
    writeln!(w, "# written by fair {}", env!("CARGO_PKG_VERSION"))?;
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
            None => writeln!(w, "v {:?} {:?} {:?}", p.x, p.y, p.z)?,
        }
    }
    if let Some(normals) = attributes.normals {
        for n in normals {
            writeln!(w, "vn {:?} {:?} {:?}", n.x, n.y, n.z)?;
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
