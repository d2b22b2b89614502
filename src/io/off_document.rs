//! The OFF document: the file's text, written back byte for byte except the coordinates of
//! moved vertices (the rest of a vertex line — colours, normals, texture coordinates — and
//! every face line, face colours included, are kept) and, after hole filling, the counts in
//! the header and the vertices and faces appended to their sections: a new vertex's extra
//! values (colours) are extended harmonically from its hole's loop (copied from a loop
//! vertex, with a warning, across a seam), and a new face takes the colour of the loop's
//! majority face.

use super::document::{hash_bits, polygon_corner, Update};
use super::fan::Apices;
use super::fill_attributes::{fill_patches, loop_rows, majority};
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
    /// The polygons fanned around another corner than their first.
    pub(super) apices: Apices,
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
        let first_triangle = self.first_triangles();
        for &(t, c, v) in &update.corner_changes {
            let (line, corner) = polygon_corner(&first_triangle, &self.apices, t, c);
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

    /// The numbers after a vertex's coordinates (`None` if one is not a number).
    fn extra_values(&self, v: usize) -> Option<Vec<f64>> {
        String::from_utf8_lossy(self.extra(v))
            .split_ascii_whitespace()
            .map(|t| t.parse().ok())
            .collect()
    }

    /// The extra text of each vertex added by hole filling: its values extended from the
    /// loop (harmonic inside one chart, copied across a seam with a warning), written as
    /// integers where its source vertex has integers (colours 0–255); the source vertex's
    /// text when the values are not all numbers.
    fn added_extras(&self, update: &Update, warnings: &mut Vec<String>) -> Vec<Vec<u8>> {
        let corner_value = |t: usize, c: usize| self.extra_values(update.file_faces[t][c]);
        let rows = if (0..self.coordinates.len()).any(|v| !self.extra(v).trim_ascii().is_empty()) {
            loop_rows(update, &corner_value, "vertex colours", warnings)
        } else {
            vec![None; update.new_positions.len()]
        };
        rows.into_iter()
            .enumerate()
            .map(|(k, row)| {
                let source = self.extra(update.sources[k]);
                let text = String::from_utf8_lossy(source);
                let template: Vec<&str> = text.split_ascii_whitespace().collect();
                match row.filter(|r| r.len() == template.len() && !r.is_empty()) {
                    Some(r) => {
                        let tokens: Vec<String> = r
                            .iter()
                            .zip(&template)
                            .map(|(x, t)| match t.parse::<i64>() {
                                Ok(_) => format!("{}", x.round() as i64),
                                Err(_) => format!("{x:?}"),
                            })
                            .collect();
                        format!(" {}", tokens.join(" ")).into_bytes()
                    }
                    None => source.to_vec(),
                }
            })
            .collect()
    }

    /// The text after the indices of each face added by hole filling (face colours): that
    /// of the loop's majority face line (ties: the first in the file).
    fn added_face_extras(&self, update: &Update) -> Vec<Vec<u8>> {
        let old = update.file_faces.len();
        let mut out = vec![Vec::new(); update.new_faces.len()];
        let extra_of = |line: usize| -> String {
            let (start, end) = self.faces[line];
            let text = String::from_utf8_lossy(&self.text[start..end]);
            let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
            let n: usize = tokens.first().and_then(|n| n.parse().ok()).unwrap_or(3);
            tokens.get(n + 1..).map_or(String::new(), |t| t.join(" "))
        };
        if (0..self.faces.len()).all(|l| extra_of(l).is_empty()) {
            return out;
        }
        let first_triangle = self.first_triangles();
        let mut first_with: std::collections::HashMap<String, usize> = Default::default();
        for patch in fill_patches(update.result, old) {
            let chosen = majority(patch.corners.iter().map(|&(t, c)| {
                let line = polygon_corner(&first_triangle, &self.apices, t, c).0;
                *first_with.entry(extra_of(line)).or_insert(line)
            }));
            if let Some(line) = chosen {
                let extra = extra_of(line);
                for &i in &patch.faces {
                    if !extra.is_empty() {
                        out[i - old] = format!(" {extra}").into_bytes();
                    }
                }
            }
        }
        out
    }

    /// The first triangle of each polygon line (fan triangulation: n − 2 triangles).
    fn first_triangles(&self) -> Vec<usize> {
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
        first_triangle
    }

    /// Write the text with `update` applied; `warnings` get the holes whose loop crosses a
    /// colour seam.
    pub(crate) fn write(
        &self,
        w: &mut dyn Write,
        update: &Update,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let added = !update.new_positions.is_empty() || !update.new_faces.is_empty();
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
            let extras = self.added_extras(update, warnings);
            for (p, extra) in update.new_positions.iter().zip(&extras) {
                text.push(b'\n');
                text.extend_from_slice(self.coordinates_text(p).as_bytes());
                text.extend_from_slice(extra);
            }
            edits.push((at, at, text));
            let mut text = Vec::new();
            let face_extras = self.added_face_extras(update);
            for (f, extra) in update.new_faces.iter().zip(&face_extras) {
                text.extend_from_slice(format!("\n3 {} {} {}", f[0], f[1], f[2]).as_bytes());
                text.extend_from_slice(extra);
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
