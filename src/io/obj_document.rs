//! The OBJ document: every line of the file, in order, written back as read except `v`
//! lines of moved vertices (new coordinates, the rest of the line — `w`, colours — kept),
//! `vn` lines recomputed around moved vertices, and `mtllib` paths rewritten relative to the
//! output's folder when it differs from the input's (the `.mtl` and its textures stay where
//! they are and remain found). Vertices and faces added by hole filling are appended.

use super::document::{hash_bits, recompute_normals, relative_path, Update};
use super::fan::Apices;
use super::float_text::push_triple;
use crate::{TriMesh, Vec3};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::Path;

/// Lines formatted per chunk of [`ObjDocument::write`] (large enough that a chunk's work
/// dwarfs the pool's overhead, small enough to spread a file over the cores).
const WRITE_CHUNK_LINES: usize = 1 << 15;

/// Chunks formatted at once (their text is held until written).
const WRITE_BATCH_CHUNKS: usize = 8;

/// Where a chunk of lines starts (see [`ObjDocument::write`]).
struct ChunkStart {
    line: usize,
    vertex: usize,
    normal: usize,
}

/// What a written line may need: the update, the recomputed normals, the changed faces.
struct LineUpdates<'a> {
    update: &'a Update<'a>,
    normals: HashMap<usize, Vec3>,
    changed: HashMap<usize, Vec<(usize, usize)>>,
}

/// What a line of the file is. The `k`-th `v` line is file vertex k, the `k`-th `vn` line
/// normal k.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum LineKind {
    /// `v`.
    Vertex,
    /// `vn`.
    Normal,
    /// `mtllib`.
    Mtllib,
    /// Anything else, written back verbatim.
    Other,
}

impl LineKind {
    /// Advance the running file vertex and normal numbers past a line of this kind.
    fn count(self, vertex: &mut usize, normal: &mut usize) {
        match self {
            LineKind::Vertex => *vertex += 1,
            LineKind::Normal => *normal += 1,
            _ => {}
        }
    }
}

/// Every line of an OBJ file with the corner attributes of its triangles.
#[derive(Clone, Debug, Default)]
pub struct ObjDocument {
    pub(super) text: Vec<u8>,
    /// Per line: the byte where it starts (lines are the text's `\n`-separated pieces, so
    /// line l ends one byte before line l + 1 starts) and what it is. Nine bytes a line: a
    /// multi-million-line file keeps its lines in a fraction of its text's size.
    line_starts: Vec<u64>,
    line_kinds: Vec<LineKind>,
    /// Where the last line ends.
    last_end: usize,
    /// `vt` values (u, v).
    pub(super) uvs: Vec<[f64; 2]>,
    /// `vn` values.
    pub(super) normals: Vec<Vec3>,
    /// Per triangle corner: the `vt` and `vn` indices (`u32::MAX`: none). Empty when no
    /// corner has one (most large scans): read through
    /// [`ObjDocument::corner_vt_of`] and [`ObjDocument::corner_vn_of`].
    corner_vt: Vec<u32>,
    corner_vn: Vec<u32>,
    /// Per file vertex: its `v` line, the byte (from the line's start) where the text after
    /// `x y z` starts, and the `vt` of its first corner.
    vertex_line: Vec<u32>,
    vertex_rest: Vec<u32>,
    first_vt: Vec<u32>,
    /// The distinct combinations of `usemtl`, `o`, `g` and `s` lines in force met by the
    /// faces, in order of first use.
    pub(super) states: Vec<[Option<u32>; 4]>,
    /// Per triangle: its combination (index into `states`).
    pub(super) triangle_state: Vec<u32>,
    /// Per triangle: its `f` line (a line index) and its place k in the fan
    /// (corners 0, k, k + 1 of the polygon, or apex, apex + k, apex + k + 1 for the
    /// polygons in `apices`).
    triangle_line: Vec<u32>,
    triangle_fan: Vec<u32>,
    /// The polygons fanned around another corner than their first (see [`super::fan`]).
    pub(super) apices: Apices,
    /// Statements by keyword (for the conversion warnings).
    keywords: BTreeMap<String, usize>,
    /// `v` lines with more than `x y z [w]`: colours.
    pub(super) colored_vertices: usize,
}

/// An `f` line with the vertex index of some polygon corners replaced (`vt`/`vn` kept).
fn write_face(out: &mut dyn Write, raw: &[u8], corners: &[(usize, usize)]) -> std::io::Result<()> {
    let text = String::from_utf8_lossy(raw);
    let mut tokens: Vec<String> = text.split_ascii_whitespace().map(str::to_string).collect();
    for &(j, v) in corners {
        if let Some(token) = tokens.get_mut(j + 1) {
            let rest = token.find('/').map_or("", |k| &token[k..]).to_string();
            *token = format!("{}{rest}", v + 1);
        }
    }
    out.write_all(tokens.join(" ").as_bytes())
}

/// The 0-based index an OBJ index token means, given `count` elements so far.
fn resolve(token: Option<&str>, count: usize) -> u32 {
    match token.and_then(|t| t.parse::<i64>().ok()) {
        Some(i) if i > 0 && (i as u64) <= count as u64 => (i - 1) as u32,
        Some(i) if i < 0 && i.unsigned_abs() <= count as u64 => {
            (count - i.unsigned_abs() as usize) as u32
        }
        _ => u32::MAX,
    }
}

fn floats<const N: usize>(tokens: &mut std::str::SplitAsciiWhitespace) -> [f64; N] {
    let mut out = [0.0; N];
    for slot in &mut out {
        *slot = tokens.next().and_then(|t| t.parse().ok()).unwrap_or(0.0);
    }
    out
}

/// Where a chunk of an OBJ file starts: the lines, `v` lines (as the reader counts them),
/// `vt` and `vn` lines before it, and the `usemtl`/`o`/`g`/`s` lines in force there.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct ReadStart {
    pub(super) line: usize,
    pub(super) vertices: usize,
    pub(super) uvs: usize,
    pub(super) normals: usize,
    pub(super) current: [Option<u32>; 4],
}

/// The document's records of one chunk of lines, read on its own thread: line, vertex and
/// `vt`/`vn` numbers are the file's (from the chunk's [`ReadStart`]); the `usemtl`/`o`/`g`/
/// `s` combinations are numbered within the chunk until [`ObjDocument::join`].
#[derive(Debug, Default)]
pub(super) struct ObjChunk {
    start: ReadStart,
    line_starts: Vec<u64>,
    line_kinds: Vec<LineKind>,
    last_end: Option<usize>,
    uvs: Vec<[f64; 2]>,
    normals: Vec<Vec3>,
    /// Per triangle corner from the chunk's first corner with a `vt` (`vn`) on (`u32::MAX`
    /// for none), after `vt_from` (`vn_from`) corners without: empty while none has one.
    corner_vt: Vec<u32>,
    corner_vn: Vec<u32>,
    vt_from: usize,
    vn_from: usize,
    vertex_line: Vec<u32>,
    vertex_rest: Vec<u32>,
    /// (file vertex, `vt`) of every corner with a `vt` on a vertex already read, in order:
    /// the first per vertex is its first corner's.
    first_vt: Vec<(usize, u32)>,
    current: [Option<u32>; 4],
    states: Vec<[Option<u32>; 4]>,
    state_ids: HashMap<[Option<u32>; 4], u32>,
    /// The last combination looked up and its id (consecutive faces nearly always share it).
    last_state: Option<([Option<u32>; 4], u32)>,
    /// The `vt`/`vn` indices of the current face's corners (reused from face to face).
    corner_scratch: Vec<(u32, u32)>,
    triangle_state: Vec<u32>,
    triangle_line: Vec<u32>,
    triangle_fan: Vec<u32>,
    keywords: BTreeMap<String, usize>,
    colored_vertices: usize,
}

/// The `usemtl`, `o`, `g` and `s` keywords, in the order of the combinations' slots.
pub(super) const STATE_KEYWORDS: [&str; 4] = ["usemtl", "o", "g", "s"];

impl ObjChunk {
    /// An empty chunk starting at `start`.
    pub(super) fn new(start: ReadStart) -> ObjChunk {
        ObjChunk {
            start,
            current: start.current,
            ..ObjChunk::default()
        }
    }

    /// The file's line number (0-based) of the next line recorded.
    fn line_index(&self) -> usize {
        self.start.line + self.line_starts.len()
    }

    /// Record one line (`start`: its byte offset in the file).
    pub(super) fn record(&mut self, line: &str, start: usize) -> Result<(), String> {
        let mut tokens = line.split_ascii_whitespace();
        let keyword = tokens.next().unwrap_or("");
        let kind = match keyword {
            "v" => {
                let (rest, colored) = vertex_rest(line, tokens);
                return self.record_vertex(line, start, rest, colored);
            }
            "vn" => {
                let [x, y, z] = floats::<3>(&mut tokens);
                self.normals.push(Vec3::new(x, y, z));
                LineKind::Normal
            }
            "vt" => {
                self.uvs.push(floats::<2>(&mut tokens));
                LineKind::Other
            }
            "mtllib" => LineKind::Mtllib,
            _ => {
                if let Some(k) = STATE_KEYWORDS.iter().position(|&k| k == keyword) {
                    self.current[k] = Some(self.line_index() as u32);
                }
                LineKind::Other
            }
        };
        // `v` and `f` are the bulk of a file and never named in the conversion warnings.
        if !matches!(keyword, "" | "v" | "f") {
            let key = if keyword.starts_with('#') {
                "#"
            } else {
                keyword
            };
            match self.keywords.get_mut(key) {
                Some(count) => *count += 1,
                None => {
                    self.keywords.insert(key.to_string(), 1);
                }
            }
        }
        self.line_starts.push(start as u64);
        self.line_kinds.push(kind);
        self.last_end = Some(start + line.len());
        Ok(())
    }

    /// Record a `v` line, its words already split ([`vertex_rest`]): `rest` is where the
    /// text after `x y z` starts, `colored` whether three more words follow.
    pub(super) fn record_vertex(
        &mut self,
        line: &str,
        start: usize,
        rest: usize,
        colored: bool,
    ) -> Result<(), String> {
        let rest =
            u32::try_from(rest).map_err(|_| "a vertex line longer than 4 GiB".to_string())?;
        self.colored_vertices += usize::from(colored);
        self.vertex_line.push(self.line_index() as u32);
        self.vertex_rest.push(rest);
        self.line_starts.push(start as u64);
        self.line_kinds.push(LineKind::Vertex);
        self.last_end = Some(start + line.len());
        Ok(())
    }

    /// The `vt`/`vn` indices of the corners of a fan-triangulated `f` line whose corners
    /// are the file vertices `polygon` (as the reader resolved them; `vertices`: `v` lines
    /// so far; `slashes`: some word has a `/`).
    pub(super) fn fan_corners(
        &mut self,
        line: &str,
        polygon: &[usize],
        vertices: usize,
        slashes: bool,
    ) {
        let mut corners = std::mem::take(&mut self.corner_scratch);
        corners.clear();
        if slashes {
            let (uvs, normals) = (
                self.start.uvs + self.uvs.len(),
                self.start.normals + self.normals.len(),
            );
            for (t, &v) in line.split_ascii_whitespace().skip(1).zip(polygon) {
                let mut parts = t.split('/').skip(1);
                let vt = resolve(parts.next(), uvs);
                let vn = resolve(parts.next(), normals);
                // A forward reference (v ≥ vertices so far) has no slot yet.
                if v < vertices && vt != u32::MAX {
                    self.first_vt.push((v, vt));
                }
                corners.push((vt, vn));
            }
        } else {
            // `f a b c`: no corner has a `vt` or `vn` (most large scans).
            corners.resize(polygon.len(), (u32::MAX, u32::MAX));
        }
        let state = self.state_id();
        let line = self.line_index() as u32 - 1;
        for k in 1..corners.len().saturating_sub(1) {
            self.triangle_state.push(state);
            self.triangle_line.push(line);
            self.triangle_fan.push(k as u32);
            for c in [corners[0], corners[k], corners[k + 1]] {
                push_corner(&mut self.corner_vt, &mut self.vt_from, c.0);
                push_corner(&mut self.corner_vn, &mut self.vn_from, c.1);
            }
        }
        self.corner_scratch = corners;
    }

    /// The chunk-local id of the `usemtl`/`o`/`g`/`s` combination in force, registered when
    /// new.
    fn state_id(&mut self) -> u32 {
        if let Some((state, id)) = self.last_state {
            if state == self.current {
                return id;
            }
        }
        let next = self.states.len() as u32;
        let id = *self.state_ids.entry(self.current).or_insert(next);
        if id == next {
            self.states.push(self.current);
        }
        self.last_state = Some((self.current, id));
        id
    }
}

/// Where the text after a `v` line's `x y z` starts (the line's end without three words),
/// and whether three more words follow (colours), from the words after `v`.
pub(super) fn vertex_rest(line: &str, mut words: std::str::SplitAsciiWhitespace) -> (usize, bool) {
    let rest = words.nth(2).map_or(line.len(), |z| {
        z.as_ptr() as usize - line.as_ptr() as usize + z.len()
    });
    (rest, words.nth(2).is_some())
}

/// Append corner attribute `k` to `list`, which is empty (and `from` counts the corners)
/// until the first `k` that is not `u32::MAX`.
fn push_corner(list: &mut Vec<u32>, from: &mut usize, k: u32) {
    if list.is_empty() && k == u32::MAX {
        *from += 1;
    } else {
        list.push(k);
    }
}

/// `part`'s corner list for the whole file: `from` corners without, then `list`.
fn extend_corners(out: &mut Vec<u32>, list: &[u32], from: usize) {
    out.resize(out.len() + from, u32::MAX);
    out.extend_from_slice(list);
}

impl ObjDocument {
    /// The document of a file read in `chunks` (in file order) with `vertices` `v` lines.
    pub(super) fn join(chunks: Vec<ObjChunk>, vertices: usize) -> ObjDocument {
        let mut doc = ObjDocument::default();
        let mut state_ids: HashMap<[Option<u32>; 4], u32> = HashMap::new();
        let lines: usize = chunks.iter().map(|c| c.line_starts.len()).sum();
        let triangles: usize = chunks.iter().map(|c| c.triangle_line.len()).sum();
        doc.line_starts.reserve_exact(lines);
        doc.line_kinds.reserve_exact(lines);
        for t in [
            &mut doc.triangle_state,
            &mut doc.triangle_line,
            &mut doc.triangle_fan,
        ] {
            t.reserve_exact(triangles);
        }
        let vt = chunks.iter().any(|c| !c.corner_vt.is_empty());
        let vn = chunks.iter().any(|c| !c.corner_vn.is_empty());
        for chunk in chunks {
            let local: Vec<u32> = chunk
                .states
                .iter()
                .map(|state| {
                    let next = doc.states.len() as u32;
                    let id = *state_ids.entry(*state).or_insert(next);
                    if id == next {
                        doc.states.push(*state);
                    }
                    id
                })
                .collect();
            doc.triangle_state
                .extend(chunk.triangle_state.iter().map(|&s| local[s as usize]));
            doc.line_starts.extend_from_slice(&chunk.line_starts);
            doc.line_kinds.extend_from_slice(&chunk.line_kinds);
            doc.last_end = chunk.last_end.unwrap_or(doc.last_end);
            doc.uvs.extend_from_slice(&chunk.uvs);
            doc.normals.extend_from_slice(&chunk.normals);
            if vt {
                extend_corners(&mut doc.corner_vt, &chunk.corner_vt, chunk.vt_from);
            }
            if vn {
                extend_corners(&mut doc.corner_vn, &chunk.corner_vn, chunk.vn_from);
            }
            doc.vertex_line.extend_from_slice(&chunk.vertex_line);
            doc.vertex_rest.extend_from_slice(&chunk.vertex_rest);
            if !chunk.first_vt.is_empty() {
                doc.first_vt.resize(vertices, u32::MAX);
                for (v, k) in chunk.first_vt {
                    if doc.first_vt[v] == u32::MAX {
                        doc.first_vt[v] = k;
                    }
                }
            }
            doc.triangle_line.extend_from_slice(&chunk.triangle_line);
            doc.triangle_fan.extend_from_slice(&chunk.triangle_fan);
            for (key, count) in chunk.keywords {
                *doc.keywords.entry(key).or_insert(0) += count;
            }
            doc.colored_vertices += chunk.colored_vertices;
        }
        doc
    }
}

impl ObjDocument {
    /// Fan the n-gon whose first triangle is `first` (read fanned from corner 0) around
    /// `apex`: its corners' `vt`/`vn` indices follow the reader's triangles.
    pub(super) fn rotate_fan(&mut self, first: usize, apex: usize, n: usize) {
        let corners = 3 * first..3 * (first + n - 2);
        for list in [&mut self.corner_vt, &mut self.corner_vn] {
            if !list.is_empty() {
                super::fan::rotate_fan(&mut list[corners.clone()], apex);
            }
        }
        self.apices.insert(first, apex, n);
    }

    /// Number of lines recorded.
    fn line_count(&self) -> usize {
        self.line_starts.len()
    }

    /// The byte range of line `l` (without its `\n`).
    fn line_span(&self, l: usize) -> std::ops::Range<usize> {
        let start = self.line_starts[l] as usize;
        let end = match self.line_starts.get(l + 1) {
            Some(&next) => next as usize - 1,
            None => self.last_end,
        };
        start..end
    }

    /// The `vt` index of triangle corner `c` (`3t + k`), `u32::MAX` for none.
    pub(super) fn corner_vt_of(&self, c: usize) -> u32 {
        self.corner_vt.get(c).copied().unwrap_or(u32::MAX)
    }

    /// The `vn` index of triangle corner `c`, `u32::MAX` for none.
    pub(super) fn corner_vn_of(&self, c: usize) -> u32 {
        self.corner_vn.get(c).copied().unwrap_or(u32::MAX)
    }

    /// The text of line `l`.
    pub(super) fn line_text(&self, l: usize) -> &[u8] {
        &self.text[self.line_span(l)]
    }

    /// The text of file vertex `v`'s `v` line after its coordinates.
    fn vertex_rest_text(&self, v: usize) -> Option<&[u8]> {
        let span = self.line_span(*self.vertex_line.get(v)? as usize);
        Some(&self.text[span.start + self.vertex_rest[v] as usize..span.end])
    }

    /// The text after a `v` line's coordinates.
    pub(super) fn vertex_extra(&self, v: usize) -> Option<String> {
        Some(String::from_utf8_lossy(self.vertex_rest_text(v)?).into_owned())
    }

    /// The `vt` of file vertex `v`'s first corner.
    pub(super) fn first_vt_of(&self, v: usize) -> Option<u32> {
        self.first_vt.get(v).copied().filter(|&k| k != u32::MAX)
    }

    /// One key per file vertex: its `v` line's extra values (colours) and the `vt`/`vn`
    /// values of its corners; copies that differ in any of them were split for attributes.
    pub(crate) fn vertex_keys(&self, mesh: &TriMesh) -> Vec<u64> {
        let n = mesh.num_vertices();
        let mut lo = vec![u64::MAX; n];
        let mut hi = vec![0u64; n];
        for c in 0..3 * self.triangle_line.len() {
            let (vt, vn) = (self.corner_vt_of(c), self.corner_vn_of(c));
            let uv = self.uvs.get(vt as usize).copied().unwrap_or([f64::NAN; 2]);
            let nv = self
                .normals
                .get(vn as usize)
                .copied()
                .unwrap_or(Vec3::repeat(f64::NAN));
            let h = hash_bits([uv[0], uv[1], nv.x, nv.y, nv.z].map(f64::to_bits));
            let v = mesh.faces[c / 3][c % 3];
            lo[v] = lo[v].min(h);
            hi[v] = hi[v].max(h);
        }
        let mut keys: Vec<u64> = (0..n).map(|v| hash_bits([lo[v], hi[v]])).collect();
        for (index, key) in keys.iter_mut().enumerate() {
            if let Some(extra) = self.vertex_rest_text(index) {
                let extra = String::from_utf8_lossy(extra);
                let words = extra.split_ascii_whitespace().map(|w| {
                    w.parse::<f64>()
                        .map_or(hash_bits(w.bytes().map(u64::from)), f64::to_bits)
                });
                *key = hash_bits(std::iter::once(*key).chain(words));
            }
        }
        keys
    }

    /// What the file holds besides `v x y z` and `f`, one phrase per kind (for the warnings
    /// of a conversion to another format).
    pub(crate) fn contents(&self) -> Vec<String> {
        let count = |k: &str| self.keywords.get(k).copied().unwrap_or(0);
        let mut out = Vec::new();
        let mut add = |n: usize, what: &str| {
            if n > 0 {
                out.push(format!("{n} {what}"));
            }
        };
        add(count("vt"), "texture coordinates (vt)");
        add(count("vn"), "normals (vn)");
        add(self.colored_vertices, "vertex colours (v lines with r g b)");
        add(count("mtllib"), "material libraries (mtllib)");
        add(count("usemtl"), "material assignments (usemtl)");
        add(count("o") + count("g"), "object/group names (o, g)");
        add(count("s"), "smoothing groups (s)");
        add(count("l") + count("p"), "line/point elements (l, p)");
        add(count("#"), "comments");
        let known = [
            "v", "vt", "vn", "f", "mtllib", "usemtl", "o", "g", "s", "l", "p", "#",
        ];
        let other: Vec<&str> = self
            .keywords
            .keys()
            .map(String::as_str)
            .filter(|k| !known.contains(k))
            .collect();
        let n_other: usize = other.iter().map(|k| count(k)).sum();
        if n_other > 0 {
            out.push(format!("{n_other} other statements ({})", other.join(", ")));
        }
        out
    }

    /// Write the document with `update`'s positions, normals and added elements; a
    /// material library that cannot be found is kept as written, with a warning.
    ///
    /// The lines are formatted in chunks of [`WRITE_CHUNK_LINES`] on the rayon pool (a
    /// batch of chunks at a time, so the memory held is a few MiB) and written in order:
    /// the text is the same as line by line, warnings included.
    pub(crate) fn write(
        &self,
        w: &mut dyn Write,
        update: &Update,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let lines = LineUpdates {
            update,
            normals: recompute_normals(update, &self.corner_vn, &self.normals),
            changed: self.changed_face_lines(update),
        };
        let starts = self.chunk_starts();
        let mut out = std::io::BufWriter::with_capacity(1 << 16, w);
        for batch in starts.chunks(WRITE_BATCH_CHUNKS) {
            let texts: Vec<std::io::Result<(Vec<u8>, Vec<String>)>> = batch
                .par_iter()
                .map(|start| self.format_chunk(start, &lines))
                .collect();
            for text in texts {
                let (bytes, chunk_warnings) = text?;
                out.write_all(&bytes)?;
                warnings.extend(chunk_warnings);
            }
        }
        self.write_added(&mut out, update, warnings)?;
        out.flush()
    }

    /// Face lines whose corners now use an added vertex: line → (polygon corner, vertex).
    fn changed_face_lines(&self, update: &Update) -> HashMap<usize, Vec<(usize, usize)>> {
        let mut changed: HashMap<usize, Vec<(usize, usize)>> = HashMap::new();
        for &(t, c, v) in &update.corner_changes {
            let k = self.triangle_fan[t] as usize;
            let j = self.apices.corner(t + 1 - k, k, c);
            changed
                .entry(self.triangle_line[t] as usize)
                .or_default()
                .push((j, v));
        }
        changed
    }

    /// Where each chunk of [`WRITE_CHUNK_LINES`] lines starts: its first line and the file
    /// vertex and normal its first `v` and `vn` lines are.
    fn chunk_starts(&self) -> Vec<ChunkStart> {
        let mut starts = Vec::with_capacity(self.line_count() / WRITE_CHUNK_LINES + 1);
        let (mut vertex, mut normal) = (0usize, 0usize);
        for (l, &kind) in self.line_kinds.iter().enumerate() {
            if l % WRITE_CHUNK_LINES == 0 {
                starts.push(ChunkStart {
                    line: l,
                    vertex,
                    normal,
                });
            }
            kind.count(&mut vertex, &mut normal);
        }
        starts
    }

    /// The text of the chunk of lines from `start`, and its warnings.
    fn format_chunk(
        &self,
        start: &ChunkStart,
        lines: &LineUpdates,
    ) -> std::io::Result<(Vec<u8>, Vec<String>)> {
        let end = (start.line + WRITE_CHUNK_LINES).min(self.line_count());
        let mut out = Vec::with_capacity(self.line_span_bytes(start.line, end) + 1024);
        let mut warnings = Vec::new();
        let (mut vertex, mut normal) = (start.vertex, start.normal);
        for l in start.line..end {
            let kind = self.line_kinds[l];
            let (index, k) = (vertex, normal);
            kind.count(&mut vertex, &mut normal);
            self.write_line(&mut out, l, kind, (index, k), lines, &mut warnings)?;
        }
        Ok((out, warnings))
    }

    /// Bytes of the text from line `a` up to (not including) line `b`.
    fn line_span_bytes(&self, a: usize, b: usize) -> usize {
        if a >= b {
            return 0;
        }
        self.line_span(b - 1).end - self.line_span(a).start + 1
    }

    /// Line `l` (of `kind`; `(vertex, normal)`: the file vertex and normal it is when it is
    /// a `v` or `vn` line) with its `\n`.
    fn write_line(
        &self,
        out: &mut Vec<u8>,
        l: usize,
        kind: LineKind,
        (vertex, normal): (usize, usize),
        lines: &LineUpdates,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let raw = self.line_text(l);
        let update = lines.update;
        if let Some(corners) = lines.changed.get(&l) {
            write_face(out, raw, corners)?;
        } else {
            match kind {
                LineKind::Vertex if update.file_moved(vertex) => {
                    let p = update.positions[vertex];
                    out.extend_from_slice(b"v ");
                    push_triple(out, [p.x, p.y, p.z]);
                    out.extend_from_slice(&raw[self.vertex_rest[vertex] as usize..]);
                }
                LineKind::Normal if lines.normals.contains_key(&normal) => {
                    let n = lines.normals[&normal];
                    out.extend_from_slice(b"vn ");
                    push_triple(out, [n.x, n.y, n.z]);
                }
                LineKind::Mtllib => self.write_mtllib(out, raw, update, warnings)?,
                _ => out.extend_from_slice(raw),
            }
        }
        out.push(b'\n');
        Ok(())
    }

    /// An `mtllib` line, its path rewritten relative to the output's folder when that is not
    /// the input's.
    fn write_mtllib(
        &self,
        out: &mut dyn Write,
        raw: &[u8],
        update: &Update,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let folder = |p: &Path| match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => std::path::PathBuf::from("."),
        };
        let (from, to) = (folder(update.input), folder(update.output));
        let same = match (from.canonicalize(), to.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        let text = String::from_utf8_lossy(raw);
        let name = text.trim().trim_start_matches("mtllib").trim();
        if same || name.is_empty() {
            return out.write_all(raw);
        }
        let library = from.join(name);
        if !library.is_file() {
            warnings.push(format!(
                "{}: material library '{name}' not found next to the input; the mtllib line \
                 is written as it was and will not resolve from the output's folder",
                update.input.display()
            ));
            return out.write_all(raw);
        }
        let path = relative_path(&to, &library);
        let path = path.to_string_lossy().replace('\\', "/");
        write!(out, "mtllib {path}")
    }
}
