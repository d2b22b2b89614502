//! STL (stereolithography).
//!
//! Reads binary and ASCII STL. A file is binary when its size is exactly `84 + 50·n`
//! bytes, `n` being the triangle count at offset 80 (whatever its first bytes say: many
//! binary files begin with `solid`); otherwise it is read as ASCII (`solid … facet normal …
//! outer loop vertex … endloop endfacet … endsolid`). STL stores every triangle with its
//! own corners, so identical positions are welded on read (exact bit patterns, with −0 and
//! +0 taken as equal), numbered in order of first appearance.
//!
//! Writes binary STL (f32 coordinates, face normals).

use crate::{Error, Result, TriMesh, Vec3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::io::Write;

/// Size of the binary header (80 bytes of text plus the u32 triangle count).
const HEADER: usize = 84;
/// Size of one binary triangle record.
const RECORD: usize = 50;

/// A small hasher for the welding map: multiply-rotate mixing per word and a final
/// avalanche, so that the many zero low bits of f32-derived f64 patterns still spread over
/// the table (SipHash would dominate the read time).
#[derive(Default)]
struct WeldHasher(u64);

impl Hasher for WeldHasher {
    fn finish(&self) -> u64 {
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }

    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0 ^ v)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(29);
    }

    #[inline]
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// Welds corners with identical coordinates into shared vertices.
struct Welder {
    map: HashMap<[u64; 3], usize, BuildHasherDefault<WeldHasher>>,
    positions: Vec<Vec3>,
}

impl Welder {
    fn with_capacity(corners: usize) -> Self {
        let vertices = corners / 6 + 16;
        Welder {
            map: HashMap::with_capacity_and_hasher(vertices, Default::default()),
            positions: Vec::with_capacity(vertices),
        }
    }

    /// The vertex at `p` (a new one if no earlier corner had exactly these coordinates).
    #[inline]
    fn vertex(&mut self, p: [f64; 3]) -> usize {
        // Adding +0.0 turns −0.0 into +0.0, so the two zeros weld.
        let key = [
            (p[0] + 0.0).to_bits(),
            (p[1] + 0.0).to_bits(),
            (p[2] + 0.0).to_bits(),
        ];
        let next = self.positions.len();
        let v = *self.map.entry(key).or_insert(next);
        if v == next {
            self.positions.push(Vec3::new(p[0], p[1], p[2]));
        }
        v
    }
}

/// A finite, plausibly sized f32 (or zero): used to tell a truncated binary STL from a
/// file that is not STL at all.
fn plausible(x: f32) -> bool {
    x == 0.0 || (x.is_finite() && x.abs() > 1e-30 && x.abs() < 1e20)
}

/// Parse an STL file (binary or ASCII); `source` names the file in messages.
pub fn read(bytes: &[u8], source: &str) -> Result<TriMesh> {
    let count = bytes
        .get(80..HEADER)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64);
    let claimed_size = count.map(|n| HEADER as u64 + RECORD as u64 * n);
    let mesh = read_any(bytes, source, count, claimed_size)?;
    if mesh.faces.is_empty() {
        return Err(Error::BadInput(format!(
            "{source}: no triangles (an empty STL solid)"
        )));
    }
    Ok(mesh)
}

fn read_any(
    bytes: &[u8],
    source: &str,
    count: Option<u64>,
    claimed_size: Option<u64>,
) -> Result<TriMesh> {
    if claimed_size == Some(bytes.len() as u64) {
        return read_binary(bytes, source);
    }
    let text_start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    let looks_ascii = bytes[text_start..]
        .get(..5)
        .is_some_and(|s| s.eq_ignore_ascii_case(b"solid"));
    if looks_ascii {
        return read_ascii(bytes, source);
    }
    let (Some(n), Some(claimed)) = (count, claimed_size) else {
        return Err(Error::BadInput(format!(
            "{source}: not an STL file: {} bytes is too short for binary STL (at least 84) \
             and there is no ASCII 'solid' keyword",
            bytes.len()
        )));
    };
    // Neither ASCII nor a binary file of the right size. If the triangle records that are
    // present hold garbage, it is not an STL file; otherwise it is a truncated (or padded)
    // binary STL.
    let records = &bytes[HEADER..];
    let garbage = records.chunks_exact(RECORD).take(64).any(|r| {
        r[..48]
            .chunks_exact(4)
            .any(|c| !plausible(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
    });
    if garbage {
        return Err(Error::BadInput(format!(
            "{source}: not an STL file (binary garbage?): no ASCII 'solid' keyword, and as \
             binary STL its size ({} bytes) does not match its triangle count ({n}) and its \
             triangle data is implausible",
            bytes.len()
        )));
    }
    if claimed > bytes.len() as u64 {
        Err(Error::BadInput(format!(
            "{source}: truncated binary STL: the header claims {n} triangles ({claimed} bytes), \
             but the file has only {} bytes",
            bytes.len()
        )))
    } else {
        Err(Error::BadInput(format!(
            "{source}: bad binary STL: the header claims {n} triangles ({claimed} bytes), but \
             the file has {} bytes (trailing data)",
            bytes.len()
        )))
    }
}

fn read_binary(bytes: &[u8], source: &str) -> Result<TriMesh> {
    let records = &bytes[HEADER..];
    let n = records.len() / RECORD;
    let mut welder = Welder::with_capacity(3 * n);
    let mut faces = Vec::with_capacity(n);
    for (t, r) in records.chunks_exact(RECORD).enumerate() {
        let f = |k: usize| {
            let o = 12 + 4 * k;
            f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]) as f64
        };
        let mut face = [0usize; 3];
        for (c, slot) in face.iter_mut().enumerate() {
            let p = [f(3 * c), f(3 * c + 1), f(3 * c + 2)];
            if !p.iter().all(|x| x.is_finite()) {
                return Err(Error::BadInput(format!(
                    "{source}: triangle {t}: corner {c} has a non-finite coordinate ({} {} {})",
                    p[0], p[1], p[2]
                )));
            }
            *slot = welder.vertex(p);
        }
        check_corners(&face, || format!("{source}: triangle {t}"))?;
        faces.push(face);
    }
    Ok(TriMesh::new(welder.positions, faces))
}

/// A triangle whose corners weld to fewer than three vertices is an error.
fn check_corners(face: &[usize; 3], at: impl Fn() -> String) -> Result<()> {
    if face[0] == face[1] || face[1] == face[2] || face[2] == face[0] {
        return Err(Error::BadInput(format!(
            "{}: two corners have identical coordinates (a face with a repeated vertex)",
            at()
        )));
    }
    Ok(())
}

/// Where the ASCII STL parser is: outside a solid, inside a solid, inside a facet, inside
/// its loop, or after its `endloop`.
#[derive(PartialEq, Eq, Clone, Copy)]
enum State {
    Outside,
    Solid,
    Facet,
    Loop,
    LoopDone,
}

/// The keywords of ASCII STL, in their canonical (lower-case) spelling.
const KEYWORDS: [&str; 7] = [
    "solid", "endsolid", "facet", "outer", "vertex", "endloop", "endfacet",
];

/// The error for line `line` of `source`.
fn line_error(source: &str, line: usize, msg: String) -> Error {
    Error::BadInput(format!("{source}:{line}: {msg}"))
}

/// The state of an ASCII STL parse: the welded vertices and triangles so far, and the facet
/// being read.
struct AsciiParser<'s> {
    source: &'s str,
    welder: Welder,
    faces: Vec<[usize; 3]>,
    /// The corners of the current facet's loop.
    polygon: Vec<usize>,
    state: State,
    /// The line of the current (or last) `facet` keyword.
    facet_line: usize,
}

impl<'s> AsciiParser<'s> {
    /// Handle one non-blank line: `keyword` is its first token, `tokens` the rest.
    fn line<'t>(
        &mut self,
        line_no: usize,
        keyword: &str,
        tokens: impl Iterator<Item = &'t str>,
    ) -> Result<()> {
        let unexpected = || {
            line_error(
                self.source,
                line_no,
                format!("unexpected '{keyword}' in ASCII STL"),
            )
        };
        let canonical: &str = KEYWORDS
            .iter()
            .find(|k| k.eq_ignore_ascii_case(keyword))
            .copied()
            .ok_or_else(unexpected)?;
        match (canonical, self.state) {
            ("solid", State::Outside) => self.state = State::Solid,
            ("endsolid", State::Solid) => self.state = State::Outside,
            ("facet", State::Solid) => {
                self.state = State::Facet;
                self.facet_line = line_no;
            }
            ("outer", State::Facet) => {
                self.state = State::Loop;
                self.polygon.clear();
            }
            ("vertex", State::Loop) => {
                let p: [f64; 3] = parse_vertex(self.source, line_no, tokens)?;
                self.polygon.push(self.welder.vertex(p));
            }
            ("endloop", State::Loop) => self.state = State::LoopDone,
            ("endfacet", State::LoopDone) => {
                self.close_facet()?;
                self.state = State::Solid;
            }
            _ => return Err(unexpected()),
        }
        Ok(())
    }

    /// End the current facet: check its loop and fan it into triangles (around a corner
    /// that draws no zero-area triangle where one does: [`super::fan::choose_apex`]).
    fn close_facet(&mut self) -> Result<()> {
        let polygon: &[usize] = &self.polygon;
        if polygon.len() < 3 {
            return Err(line_error(
                self.source,
                self.facet_line,
                format!("facet has {} vertices, needs 3", polygon.len()),
            ));
        }
        if let Some(_v) = super::ply::repeated(polygon) {
            return Err(line_error(
                self.source,
                self.facet_line,
                "facet: two corners have identical coordinates (a face with a \
                 repeated vertex)"
                    .into(),
            ));
        }
        let apex = super::fan::choose_apex(&self.welder.positions, polygon);
        super::fan::push_fan(&mut self.faces, polygon, apex);
        Ok(())
    }

    /// The mesh read, or an error if the file ended inside a facet.
    fn finish(self) -> Result<TriMesh> {
        match self.state {
            State::Outside | State::Solid => Ok(TriMesh::new(self.welder.positions, self.faces)),
            _ => Err(Error::BadInput(format!(
                "{}: truncated ASCII STL: the file ends inside the facet of line {}",
                self.source, self.facet_line
            ))),
        }
    }
}

/// The three finite coordinates after a `vertex` keyword on line `line_no`.
fn parse_vertex<'t>(
    source: &str,
    line_no: usize,
    mut tokens: impl Iterator<Item = &'t str>,
) -> Result<[f64; 3]> {
    let mut p = [0.0f64; 3];
    for (k, slot) in p.iter_mut().enumerate() {
        let t: &str = tokens.next().ok_or_else(|| {
            line_error(
                source,
                line_no,
                format!("vertex has {k} coordinates, needs 3"),
            )
        })?;
        *slot = t
            .parse()
            .map_err(|_| line_error(source, line_no, format!("bad coordinate '{t}'")))?;
    }
    if !p.iter().all(|x| x.is_finite()) {
        return Err(line_error(
            source,
            line_no,
            format!("non-finite coordinate ({} {} {})", p[0], p[1], p[2]),
        ));
    }
    Ok(p)
}

/// Read ASCII STL line by line: `solid`, then per facet `facet`, `outer loop`, its
/// `vertex` lines, `endloop`, `endfacet`; keywords in any case. Polygons are fanned into
/// triangles and exact copies of a corner are welded.
fn read_ascii(bytes: &[u8], source: &str) -> Result<TriMesh> {
    let mut parser = AsciiParser {
        source,
        welder: Welder::with_capacity(bytes.len() / 40),
        faces: Vec::with_capacity(bytes.len() / 250),
        polygon: Vec::with_capacity(8),
        state: State::Outside,
        facet_line: 0,
    };
    for (k, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no: usize = k + 1;
        let text: &str = std::str::from_utf8(raw).map_err(|_| {
            line_error(
                source,
                line_no,
                "binary data in an ASCII STL file (or a binary STL whose size does not \
                 match its triangle count)"
                    .into(),
            )
        })?;
        let mut tokens = text.split_ascii_whitespace();
        if let Some(keyword) = tokens.next() {
            parser.line(line_no, keyword, tokens)?;
        }
    }
    parser.finish()
}

/// Write binary STL: an 80-byte header (not starting with `solid`), the triangle count,
/// and per triangle its unit normal and corners as f32.
pub fn write(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    let n = u32::try_from(mesh.num_faces()).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} triangles do not fit a binary STL", mesh.num_faces()),
        )
    })?;
    let mut header = [b' '; 80];
    let text = format!("binary STL written by fair {}", env!("CARGO_PKG_VERSION"));
    let len = text.len().min(80);
    header[..len].copy_from_slice(&text.as_bytes()[..len]);
    w.write_all(&header)?;
    w.write_all(&n.to_le_bytes())?;
    const CHUNK: usize = 1 << 16;
    let mut buf: Vec<u8> = Vec::with_capacity(CHUNK + RECORD);
    for f in 0..mesh.num_faces() {
        let normal = mesh.face_normal(f);
        let [a, b, c] = mesh.triangle(f);
        for p in [normal, a, b, c] {
            for x in [p.x, p.y, p.z] {
                buf.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        buf.extend_from_slice(&[0, 0]);
        if buf.len() >= CHUNK {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// What an STL file holds besides its triangles: the binary header's 80 bytes and every
/// triangle's 2 attribute bytes, or the ASCII solid's name.
#[derive(Clone, Debug, Default)]
pub struct StlDocument {
    /// The binary header (`None`: ASCII).
    header: Option<Vec<u8>>,
    /// Binary attribute bytes, one value per triangle.
    attributes: Vec<u16>,
    /// The ASCII solid's name (the first solid's; `solids` counts them).
    name: String,
    solids: usize,
}

/// Parse an STL file into its mesh ([`read`]) and its document.
pub fn read_document(bytes: &[u8], source: &str) -> Result<(TriMesh, StlDocument)> {
    let mesh = read(bytes, source)?;
    let count = bytes
        .get(80..HEADER)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let mut doc = StlDocument::default();
    if count.is_some_and(|n| HEADER + RECORD * n == bytes.len()) {
        doc.header = Some(bytes[..80].to_vec());
        doc.attributes = bytes[HEADER..]
            .chunks_exact(RECORD)
            .map(|r| u16::from_le_bytes([r[48], r[49]]))
            .collect();
    } else {
        let text = String::from_utf8_lossy(bytes);
        let mut solids = text
            .lines()
            .map(str::trim)
            .filter(|l| l.len() >= 5 && l[..5].eq_ignore_ascii_case("solid"));
        doc.name = solids.next().map_or("", |l| l[5..].trim()).to_string();
        doc.solids = 1 + solids.count();
    }
    Ok((mesh, doc))
}

impl StlDocument {
    /// What the file holds besides triangles, for the conversion warnings.
    pub(crate) fn contents(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.name.is_empty() {
            out.push(format!("the solid name '{}'", self.name));
        }
        if let Some(h) = &self.header {
            if h.iter().any(|&b| b != 0 && b != b' ') {
                out.push("the 80-byte binary header".into());
            }
        }
        let set = self.attributes.iter().filter(|&&a| a != 0).count();
        if set > 0 {
            out.push(format!("{set} triangles' attribute bytes"));
        }
        out
    }

    /// Write the result's triangles in the input's encoding: binary with the header and
    /// attribute bytes as read (0 for new triangles), or ASCII with the solid's name (several
    /// solids are written as one).
    pub(crate) fn write(
        &self,
        w: &mut dyn Write,
        update: &super::document::Update,
    ) -> std::io::Result<()> {
        let mesh = update.result;
        let Some(header) = &self.header else {
            return self.write_ascii(w, mesh);
        };
        let n = u32::try_from(mesh.num_faces()).map_err(|_| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "too many triangles for STL",
            )
        })?;
        let mut out = std::io::BufWriter::with_capacity(1 << 16, w);
        out.write_all(header)?;
        out.write_all(&n.to_le_bytes())?;
        for f in 0..mesh.num_faces() {
            let normal = mesh.face_normal(f);
            let [a, b, c] = mesh.triangle(f);
            for p in [normal, a, b, c] {
                for x in [p.x, p.y, p.z] {
                    out.write_all(&(x as f32).to_le_bytes())?;
                }
            }
            let attribute = self.attributes.get(f).copied().unwrap_or(0);
            out.write_all(&attribute.to_le_bytes())?;
        }
        out.flush()
    }

    fn write_ascii(&self, w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
        let mut out = std::io::BufWriter::with_capacity(1 << 16, w);
        writeln!(out, "solid {}", self.name)?;
        for f in 0..mesh.num_faces() {
            let n = mesh.face_normal(f);
            writeln!(
                out,
                "  facet normal {:e} {:e} {:e}\n    outer loop",
                n.x, n.y, n.z
            )?;
            for p in mesh.triangle(f) {
                writeln!(out, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z)?;
            }
            writeln!(out, "    endloop\n  endfacet")?;
        }
        writeln!(out, "endsolid {}", self.name)?;
        out.flush()
    }
}
