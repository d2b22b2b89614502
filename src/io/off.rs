//! Object File Format (OFF).
//!
//! Reads the ASCII format: an optional header keyword (`OFF` and its variants `COFF`,
//! `NOFF`, `CNOFF`, `STOFF`, `4OFF`, `nOFF`, ...), the counts `vertices faces [edges]`
//! (on the keyword's line or the next one), one vertex per line and one polygon per line
//! (`n i₁ … iₙ`, 0-based, fan-triangulated around a corner that draws no zero-area
//! triangle where one does: see `src/io/fan.rs`). `#` starts a comment; blank lines and CRLF
//! line endings are accepted. Extra values on a vertex line (normals, colours, texture
//! coordinates) or after a polygon's indices (a face colour) are skipped, so every variant
//! reads the same way; `4OFF` coordinates are homogeneous and divided by `w`.
//!
//! The claimed counts are checked against the bytes present before anything is reserved.
//!
//! Writes `OFF` with full-precision coordinates (shortest round-trip formatting).

use super::fan::{choose_apex, push_fan};
use super::float_text::write_triple;
use crate::{Error, Result, TriMesh, Vec3};
use std::io::Write;

pub use super::off_document::OffDocument;

/// Fewest bytes a vertex line can take (`0 0 0\n`).
const MIN_VERTEX_LINE: u64 = 6;
/// Fewest bytes a face line can take (`3 0 1 2\n`).
const MIN_FACE_LINE: u64 = 8;

/// The lines of the file with their 1-based numbers, comments and blank lines removed.
struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    number: usize,
}

impl<'a> Lines<'a> {
    /// The next line with content: its number and its text (comment removed, trimmed).
    fn next_content(&mut self, source: &str) -> Result<Option<(usize, &'a str)>> {
        while self.pos < self.bytes.len() {
            let rest = &self.bytes[self.pos..];
            let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let raw = &rest[..len];
            self.pos += len + 1;
            self.number += 1;
            let raw = match raw.iter().position(|&b| b == b'#') {
                Some(k) => &raw[..k],
                None => raw,
            };
            let text = std::str::from_utf8(raw).map_err(|_| {
                Error::BadInput(format!(
                    "{source}:{}: binary data in an OFF file (binary OFF is not supported)",
                    self.number
                ))
            })?;
            let text = text.trim();
            if !text.is_empty() {
                return Ok(Some((self.number, text)));
            }
        }
        Ok(None)
    }

    /// Bytes after the current position.
    fn remaining(&self) -> u64 {
        self.bytes.len().saturating_sub(self.pos) as u64
    }
}

/// The parts of a header keyword such as `STCNOFF`: (homogeneous `4`, dimension line `n`).
fn parse_keyword(token: &str) -> Option<(bool, bool)> {
    let prefix = token.strip_suffix("OFF")?;
    let mut rest = prefix;
    for part in ["ST", "C", "N", "4", "n"] {
        rest = rest.strip_prefix(part).unwrap_or(rest);
    }
    if !rest.is_empty() {
        return None;
    }
    Some((prefix.contains('4'), prefix.ends_with('n')))
}

/// Parse an OFF file; `source` names the file in messages.
pub fn read(bytes: &[u8], source: &str) -> Result<TriMesh> {
    parse(bytes, source, None)
}

/// Parse an OFF file into its mesh and the document that writes it back
/// ([`OffDocument`]).
pub fn read_document(bytes: &[u8], source: &str) -> Result<(TriMesh, OffDocument)> {
    let mut doc = OffDocument {
        text: bytes.to_vec(),
        ..OffDocument::default()
    };
    let mesh = parse(bytes, source, Some(&mut doc))?;
    Ok((mesh, doc))
}

/// Byte span of `text` (a slice of `bytes`) in `bytes`.
fn span(bytes: &[u8], text: &str) -> (usize, usize) {
    let start = text.as_ptr() as usize - bytes.as_ptr() as usize;
    (start, start + text.len())
}

/// The reader; with `doc` the byte spans of the counts, coordinates and element lines are
/// recorded.
fn parse(bytes: &[u8], source: &str, mut doc: Option<&mut OffDocument>) -> Result<TriMesh> {
    let mut lines = Lines {
        bytes,
        pos: 0,
        number: 0,
    };
    let header = parse_header(&mut lines, source, doc.as_deref_mut())?;
    let positions = parse_vertices(&mut lines, source, &header, doc.as_deref_mut())?;
    let faces = parse_faces(&mut lines, source, &header, &positions, doc)?;
    Ok(TriMesh::new(positions, faces))
}

/// `source:line: msg` as a bad-input error.
fn bad_line(source: &str, line: usize, msg: String) -> Error {
    Error::BadInput(format!("{source}:{line}: {msg}"))
}

/// What the OFF header says.
struct OffHeader {
    /// Positions are `x y z w` (4OFF).
    homogeneous: bool,
    vertices: usize,
    faces: usize,
}

/// The numbers of the header after its keyword, read across lines as needed.
struct HeaderNumbers<'l, 'a> {
    lines: &'l mut Lines<'a>,
    source: &'l str,
    /// The words of the current header line not read yet.
    pending: Vec<&'a str>,
    line: usize,
}

impl<'a> HeaderNumbers<'_, 'a> {
    /// The next header number (`what` names it in errors), its line and its bytes.
    fn next(&mut self, what: &str) -> Result<(usize, u64, (usize, usize))> {
        loop {
            if !self.pending.is_empty() {
                let t = self.pending.remove(0);
                let v = t.parse::<u64>().map_err(|_| {
                    bad_line(
                        self.source,
                        self.line,
                        format!("bad {what} '{t}' in the OFF header"),
                    )
                })?;
                return Ok((self.line, v, span(self.lines.bytes, t)));
            }
            match self.lines.next_content(self.source)? {
                Some((no, text)) => {
                    self.line = no;
                    self.pending = text.split_ascii_whitespace().collect();
                }
                None => {
                    return Err(Error::BadInput(format!(
                        "{}: truncated OFF: the file ends in the header (no {what})",
                        self.source
                    )))
                }
            }
        }
    }
}

/// The header: keyword (optional), dimension for nOFF, then the counts (the edge count,
/// when present, is ignored). The counts are checked against the bytes that follow before
/// anything is reserved.
fn parse_header(
    lines: &mut Lines<'_>,
    source: &str,
    doc: Option<&mut OffDocument>,
) -> Result<OffHeader> {
    let Some((first_no, first)) = lines.next_content(source)? else {
        return Err(Error::BadInput(format!(
            "{source}: no content (only comments or blank lines)"
        )));
    };
    let mut tokens = first.split_ascii_whitespace();
    let head = tokens.next().unwrap_or("");
    let (homogeneous, has_dimension, pending): (bool, bool, Vec<&str>) = match parse_keyword(head) {
        Some((h, d)) => {
            let rest: Vec<&str> = tokens.collect();
            if rest.first() == Some(&"BINARY") {
                return Err(bad_line(
                    source,
                    first_no,
                    "binary OFF is not supported".into(),
                ));
            }
            (h, d, rest)
        }
        None if head.parse::<u64>().is_ok() => {
            (false, false, first.split_ascii_whitespace().collect())
        }
        None => {
            return Err(bad_line(
                source,
                first_no,
                format!("not an OFF file: expected an 'OFF' header, found '{head}'"),
            ))
        }
    };
    let mut numbers = HeaderNumbers {
        lines,
        source,
        pending,
        line: first_no,
    };
    if has_dimension {
        let (line, dim, _) = numbers.next("dimension")?;
        if dim < 3 {
            return Err(bad_line(
                source,
                line,
                format!("nOFF dimension {dim} is not supported (needs at least 3)"),
            ));
        }
    }
    let (count_line, nv, nv_span) = numbers.next("vertex count")?;
    let (_, nf, nf_span) = numbers.next("face count")?;
    if let Some(doc) = doc {
        doc.counts = [nv_span, nf_span];
        doc.homogeneous = homogeneous;
    }
    let needed = nv
        .checked_mul(MIN_VERTEX_LINE)
        .and_then(|a| nf.checked_mul(MIN_FACE_LINE).and_then(|b| a.checked_add(b)));
    let available = lines.remaining() + 1;
    if needed.is_none_or(|n| n > available) {
        return Err(bad_line(
            source,
            count_line,
            format!(
                "the header claims {nv} vertices and {nf} faces, but only {} bytes follow: \
                 truncated file or absurd counts",
                lines.remaining()
            ),
        ));
    }
    Ok(OffHeader {
        homogeneous,
        // Both bounded by the file size.
        vertices: nv as usize,
        faces: nf as usize,
    })
}

/// The header's vertex lines: finite positions, divided by w for 4OFF.
fn parse_vertices(
    lines: &mut Lines<'_>,
    source: &str,
    header: &OffHeader,
    mut doc: Option<&mut OffDocument>,
) -> Result<Vec<Vec3>> {
    let nv = header.vertices;
    let wanted = if header.homogeneous { 4 } else { 3 };
    let mut positions = Vec::with_capacity(nv);
    for k in 0..nv {
        let Some((no, text)) = lines.next_content(source)? else {
            return Err(Error::BadInput(format!(
                "{source}: truncated OFF: the file ends after {k} of {nv} vertices"
            )));
        };
        let mut c = [0.0f64; 4];
        let mut values = text.split_ascii_whitespace();
        for (j, slot) in c.iter_mut().take(wanted).enumerate() {
            let t = values.next().ok_or_else(|| {
                bad_line(
                    source,
                    no,
                    format!("vertex {k} has {j} coordinates, needs {wanted}"),
                )
            })?;
            *slot = t
                .parse()
                .map_err(|_| bad_line(source, no, format!("vertex {k}: bad coordinate '{t}'")))?;
        }
        if header.homogeneous {
            for j in 0..3 {
                c[j] /= c[3];
            }
        }
        if !c[..3].iter().all(|x| x.is_finite()) {
            return Err(bad_line(
                source,
                no,
                format!(
                    "vertex {k} has a non-finite coordinate ({} {} {})",
                    c[0], c[1], c[2]
                ),
            ));
        }
        positions.push(Vec3::new(c[0], c[1], c[2]));
        if let Some(doc) = doc.as_deref_mut() {
            doc.record_vertex(lines.bytes, text, wanted);
        }
    }
    Ok(positions)
}

/// The header's face lines, fanned into triangles ([`choose_apex`] over `positions`; `doc`
/// gets the rotated fans).
fn parse_faces(
    lines: &mut Lines<'_>,
    source: &str,
    header: &OffHeader,
    positions: &[Vec3],
    mut doc: Option<&mut OffDocument>,
) -> Result<Vec<[usize; 3]>> {
    let (nv, nf) = (header.vertices, header.faces);
    let mut faces = Vec::with_capacity(nf);
    let mut polygon: Vec<usize> = Vec::with_capacity(16);
    for k in 0..nf {
        let Some((no, text)) = lines.next_content(source)? else {
            return Err(Error::BadInput(format!(
                "{source}: truncated OFF: the file ends after {k} of {nf} faces"
            )));
        };
        face_indices(text, k, nv, &mut polygon).map_err(|msg| bad_line(source, no, msg))?;
        let apex = choose_apex(positions, &polygon);
        if let Some(doc) = doc.as_deref_mut() {
            doc.faces.push(span(lines.bytes, text));
            doc.apices.insert(faces.len(), apex, polygon.len());
        }
        push_fan(&mut faces, &polygon, apex);
    }
    Ok(faces)
}

/// The vertex indices of face line `text` (face `k`, of a file with `nv` vertices) into
/// `polygon`: at least three, in range, none repeated.
fn face_indices(
    text: &str,
    k: usize,
    nv: usize,
    polygon: &mut Vec<usize>,
) -> std::result::Result<(), String> {
    let mut values = text.split_ascii_whitespace();
    let first = values.next().unwrap_or("");
    let n: usize = first
        .parse()
        .map_err(|_| format!("face {k}: bad vertex count '{first}'"))?;
    if n < 3 {
        return Err(format!("face {k} has {n} vertices, needs at least 3"));
    }
    polygon.clear();
    for j in 0..n {
        let t = values.next().ok_or_else(|| {
            format!("face {k} lists {j} of its {n} vertex indices (truncated line)")
        })?;
        let v: usize = t
            .parse()
            .map_err(|_| format!("face {k}: bad vertex index '{t}'"))?;
        if v >= nv {
            return Err(format!(
                "face {k}: vertex index {v} out of range (the file has {nv} vertices)"
            ));
        }
        polygon.push(v);
    }
    if let Some(v) = super::ply::repeated(polygon) {
        return Err(format!("face {k} repeats vertex {v}"));
    }
    Ok(())
}

/// Write ASCII OFF: header, counts, `x y z` lines (shortest round-trip formatting, so
/// positions read back exactly), `3 a b c` lines.
pub fn write(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    writeln!(w, "OFF")?;
    writeln!(w, "# written by fair {}", env!("CARGO_PKG_VERSION"))?;
    writeln!(w, "{} {} 0", mesh.num_vertices(), mesh.num_faces())?;
    let mut line = Vec::new();
    for p in &mesh.positions {
        write_triple(w, &mut line, "", [p.x, p.y, p.z])?;
        writeln!(w)?;
    }
    for &[a, b, c] in &mesh.faces {
        writeln!(w, "3 {a} {b} {c}")?;
    }
    Ok(())
}
