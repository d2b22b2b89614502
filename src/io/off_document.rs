//! The OFF document: the file's text, written back byte for byte except the coordinates of
//! moved vertices (the rest of a vertex line — colours, normals, texture coordinates — and
//! every face line, face colours included, are kept) and, after hole filling, the counts in
//! the header and the vertices and faces appended to their sections (a new vertex copies the
//! extra values of the nearest input vertex).

use super::document::{hash_bits, polygon_corner, Update};
use std::io::Write;

/// Byte spans of what an OFF write changes.
#[derive(Clone, Debug, Default)]
pub struct OffDocument {
    pub(super) text: Vec<u8>,
    /// The vertex and face count tokens of the header.
    pub(super) counts: [(usize, usize); 2],
    /// `4OFF`: coordinates are homogeneous (written back with w = 1).
    pub(super) homogeneous: bool,
    /// Per vertex: the span of its coordinates and the end of its line's content.
    pub(super) coordinates: Vec<(usize, usize, usize)>,
    /// Per polygon: the span of its line's content.
    pub(super) faces: Vec<(usize, usize)>,
}

impl OffDocument {
    /// Record vertex line `text` (a slice of `bytes`) with `wanted` coordinates.
    pub(super) fn record_vertex(&mut self, bytes: &[u8], text: &str, wanted: usize) {
        let start = text.as_ptr() as usize - bytes.as_ptr() as usize;
        let last = text
            .split_ascii_whitespace()
            .nth(wanted - 1)
            .unwrap_or(text);
        let end = last.as_ptr() as usize - bytes.as_ptr() as usize + last.len();
        self.coordinates.push((start, end, start + text.len()));
    }

    /// The values after a vertex's coordinates.
    fn extra(&self, v: usize) -> &[u8] {
        let (_, end, line_end) = self.coordinates[v];
        &self.text[end..line_end]
    }

    /// One key per vertex: the values after its coordinates.
    pub(crate) fn vertex_keys(&self, n: usize) -> Vec<u64> {
        (0..n)
            .map(|v| {
                hash_bits(
                    self.extra(v)
                        .split(u8::is_ascii_whitespace)
                        .map(|w| hash_bits(w.iter().map(|&b| b as u64))),
                )
            })
            .collect()
    }

    /// What the file holds besides positions and faces.
    pub(crate) fn contents(&self) -> Vec<String> {
        let with_extra = (0..self.coordinates.len())
            .filter(|&v| !self.extra(v).trim_ascii().is_empty())
            .count();
        if with_extra > 0 {
            vec![format!(
                "{with_extra} vertex lines' extra values (colours, normals or texture coordinates)"
            )]
        } else {
            Vec::new()
        }
    }

    fn coordinates_text(&self, p: &crate::Vec3) -> String {
        if self.homogeneous {
            format!("{:?} {:?} {:?} 1", p.x, p.y, p.z)
        } else {
            format!("{:?} {:?} {:?}", p.x, p.y, p.z)
        }
    }

    /// Face lines whose corners now use an added vertex, rewritten: (start, end, text).
    fn face_edits(&self, update: &Update) -> Vec<(usize, usize, Vec<u8>)> {
        let mut by_line: std::collections::BTreeMap<usize, Vec<(usize, usize)>> =
            Default::default();
        let mut first_triangle = Vec::with_capacity(self.faces.len());
        let mut t = 0;
        for &(start, end) in &self.faces {
            first_triangle.push(t);
            let n: usize = String::from_utf8_lossy(&self.text[start..end])
                .split_ascii_whitespace()
                .next()
                .and_then(|n| n.parse().ok())
                .unwrap_or(3);
            t += n - 2;
        }
        for &(t, c, v) in &update.corner_changes {
            let (line, corner) = polygon_corner(&first_triangle, t, c);
            by_line.entry(line).or_default().push((corner, v));
        }
        by_line
            .into_iter()
            .map(|(line, corners)| {
                let (start, end) = self.faces[line];
                let text = String::from_utf8_lossy(&self.text[start..end]);
                let mut tokens: Vec<String> =
                    text.split_ascii_whitespace().map(str::to_string).collect();
                for (j, v) in corners {
                    tokens[j + 1] = v.to_string();
                }
                (start, end, tokens.join(" ").into_bytes())
            })
            .collect()
    }

    /// Write the text with `update` applied (`_warnings`: nothing is dropped).
    pub(crate) fn write(
        &self,
        w: &mut dyn Write,
        update: &Update,
        _warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let added = !update.new_positions.is_empty() || !update.new_faces.is_empty();
        let nearest = &update.sources;
        // Edits in file order: (start, end, replacement).
        let mut edits: Vec<(usize, usize, Vec<u8>)> = self.face_edits(update);
        if added {
            let nv = update.positions.len() + update.new_positions.len();
            let nf = update.file_faces.len() + update.new_faces.len();
            edits.push((
                self.counts[0].0,
                self.counts[0].1,
                nv.to_string().into_bytes(),
            ));
            edits.push((
                self.counts[1].0,
                self.counts[1].1,
                nf.to_string().into_bytes(),
            ));
        }
        for (v, &(start, end, _)) in self.coordinates.iter().enumerate() {
            if update.file_moved(v) {
                edits.push((
                    start,
                    end,
                    self.coordinates_text(&update.positions[v]).into_bytes(),
                ));
            }
        }
        if added {
            let at = self.coordinates.last().map_or(0, |c| c.2);
            let mut text = Vec::new();
            for (k, p) in update.new_positions.iter().enumerate() {
                text.push(b'\n');
                text.extend_from_slice(self.coordinates_text(p).as_bytes());
                text.extend_from_slice(self.extra(nearest[k]));
            }
            edits.push((at, at, text));
            let mut text = Vec::new();
            for f in &update.new_faces {
                text.extend_from_slice(format!("\n3 {} {} {}", f[0], f[1], f[2]).as_bytes());
            }
            let at = self.faces.last().map_or(at, |f| f.1);
            edits.push((at, at, text));
        }
        edits.sort_by_key(|e| (e.0, e.1));
        let mut out = std::io::BufWriter::with_capacity(1 << 16, w);
        let mut pos = 0;
        for (start, end, replacement) in edits {
            out.write_all(&self.text[pos..start])?;
            out.write_all(&replacement)?;
            pos = end;
        }
        out.write_all(&self.text[pos..])?;
        out.flush()
    }
}
