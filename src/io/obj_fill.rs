//! Attributes of the faces and vertices hole filling adds to an OBJ document, decided when
//! the document is written (after `fair::holes::fill_holes` returns):
//!
//! * each patch (new faces connected through shared vertices) is written after the
//!   material, object, group and smoothing-group statements (`usemtl`, `o`, `g`, `s`) that
//!   hold for the majority of the input faces around its loop;
//! * when every loop vertex has one texture coordinate (the loop lies in one UV chart), the
//!   new vertices get the discrete harmonic extension of the loop's UVs, and of its vertex
//!   colours when the file has them (cotan weights on the filled patch, clamped at 0 so
//!   the maximum principle holds and UVs stay inside the loop's range; conjugate gradients
//!   to 1e-12). When a loop vertex has several (a UV seam crosses the loop) no extension is
//!   consistent: the new vertices copy the UV and colour of the loop vertex they are
//!   reached from, and a warning says so;
//! * new vertices get the area-weighted vertex normal; loop corners reuse the loop
//!   vertex's own `vt`/`vn`.

use super::document::Update;
use super::fill_attributes::{fill_patches, harmonic_extension, majority};
use super::float_text::write_triple;
use super::obj_document::ObjDocument;
use std::collections::HashMap;
use std::io::Write;

/// One patch: its new faces (indices into the result's faces) and the majority state.
struct Patch {
    faces: Vec<usize>,
    /// Loop (input or split-copy) vertices → the vt and vn of their input corners.
    loop_vt: HashMap<usize, Vec<u32>>,
    loop_vn: HashMap<usize, u32>,
    state: Option<u32>,
}

/// Per-vertex values (u, v, colours) of the new vertices, one row per added vertex.
type Rows = Vec<Vec<f64>>;

impl ObjDocument {
    /// Group the new faces into patches with their loops' corners and majority state.
    fn patches(&self, update: &Update) -> Vec<Patch> {
        fill_patches(update.result, update.file_faces.len())
            .into_iter()
            .map(|shared| {
                let mut patch = Patch {
                    faces: shared.faces,
                    loop_vt: HashMap::new(),
                    loop_vn: HashMap::new(),
                    state: majority(shared.corners.iter().map(|&(t, _)| self.triangle_state[t])),
                };
                for &(t, c) in &shared.corners {
                    let v = update.result.faces[t][c];
                    let vt = patch.loop_vt.entry(v).or_default();
                    let corner = self.corner_vt_of(3 * t + c);
                    if corner != u32::MAX
                        && !vt
                            .iter()
                            .any(|&k| self.uvs[k as usize] == self.uvs[corner as usize])
                    {
                        vt.push(corner);
                    }
                    let normal = self.corner_vn_of(3 * t + c);
                    if normal != u32::MAX {
                        patch.loop_vn.entry(v).or_insert(normal);
                    }
                }
                patch
            })
            .collect()
    }

    /// The values interpolated for one vertex: u, v, then its colour when the file has them.
    fn loop_values(&self, update: &Update, patch: &Patch, w: usize) -> Option<Vec<f64>> {
        let mut row = match patch.loop_vt.get(&w) {
            Some(vt) if vt.len() == 1 => self.uvs[vt[0] as usize].to_vec(),
            Some(vt) if vt.is_empty() && self.uvs.is_empty() => Vec::new(),
            _ => return None,
        };
        if self.colored_vertices > 0 {
            row.extend(self.vertex_color(file_vertex(update, w))?);
        }
        Some(row)
    }

    /// Harmonic values of a patch's interior vertices, or `None` across a seam.
    fn harmonic(&self, update: &Update, patch: &Patch) -> Option<HashMap<usize, Vec<f64>>> {
        let result = update.result;
        let mut fixed: HashMap<usize, Vec<f64>> = HashMap::new();
        for &w in patch.loop_vt.keys() {
            fixed.insert(w, self.loop_values(update, patch, w)?);
        }
        if fixed.values().next().is_none_or(Vec::is_empty) {
            return Some(HashMap::new());
        }
        Some(harmonic_extension(result, &patch.faces, fixed))
    }

    /// The `r g b` (or more) values after a `v` line's coordinates, if all are numbers.
    fn vertex_color(&self, file_vertex: usize) -> Option<Vec<f64>> {
        let text = self.vertex_extra(file_vertex)?;
        let values: Option<Vec<f64>> = text
            .split_ascii_whitespace()
            .map(|t| t.parse().ok())
            .collect();
        values
            .filter(|v| v.len() >= 3)
            .map(|v| v[v.len() - 3..].to_vec())
    }

    /// Write the vertices and faces added by hole filling (see the module documentation).
    pub(super) fn write_added(
        &self,
        out: &mut dyn Write,
        update: &Update,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let welded = update.weld.num_welded();
        let added = update.new_positions.len();
        let patches = self.patches(update);
        let normals = update.result.vertex_normals();
        let mut values: Rows = vec![Vec::new(); added];
        for (p, patch) in patches.iter().enumerate() {
            match self.harmonic(update, patch) {
                Some(map) => {
                    for (w, row) in map {
                        if w >= welded {
                            values[w - welded] = row;
                        }
                    }
                }
                None => {
                    warnings.push(format!(
                        "{}: filled hole {p} crosses a UV seam (a loop vertex has several \
                         texture coordinates): its new vertices copy the UV and colour of the \
                         loop vertex they are reached from, so the texture is stretched there",
                        update.output.display()
                    ));
                    for &i in &patch.faces {
                        for &w in &update.result.faces[i] {
                            if w >= welded && values[w - welded].is_empty() {
                                let source = update.sources[w - welded];
                                values[w - welded] = self.copied_values(source);
                            }
                        }
                    }
                }
            }
        }
        let has_uv = !self.uvs.is_empty();
        let has_vn = !self.normals.is_empty();
        let mut line = Vec::new();
        for (k, p) in update.new_positions.iter().enumerate() {
            let row = &values[k];
            write_triple(out, &mut line, "v ", [p.x, p.y, p.z])?;
            if self.colored_vertices > 0 && row.len() >= 5 {
                write!(out, " {:.6} {:.6} {:.6}", row[2], row[3], row[4])?;
            }
            writeln!(out)?;
        }
        if has_uv {
            for row in &values {
                let (u, v) = (
                    row.first().copied().unwrap_or(0.0),
                    row.get(1).copied().unwrap_or(0.0),
                );
                writeln!(out, "vt {u:?} {v:?}")?;
            }
        }
        if has_vn {
            for n in &normals[welded..] {
                write_triple(out, &mut line, "vn ", [n.x, n.y, n.z])?;
                writeln!(out)?;
            }
        }
        for patch in &patches {
            if let Some(state) = patch.state {
                let mut in_force: Vec<u32> = self.states[state as usize]
                    .iter()
                    .flatten()
                    .copied()
                    .collect();
                in_force.sort_unstable();
                for line in in_force {
                    out.write_all(self.line_text(line as usize))?;
                    writeln!(out)?;
                }
            }
            for &i in &patch.faces {
                let corners: Vec<String> = update.result.faces[i]
                    .iter()
                    .map(|&w| self.corner(update, patch, w, has_uv, has_vn))
                    .collect();
                writeln!(out, "f {}", corners.join(" "))?;
            }
        }
        Ok(())
    }

    /// A new vertex's values copied from file vertex `source` (its first corner's UV).
    fn copied_values(&self, source: usize) -> Vec<f64> {
        let mut row = self
            .first_vt_of(source)
            .map_or(vec![0.0, 0.0], |k| self.uvs[k as usize].to_vec());
        if let Some(c) = self.vertex_color(source) {
            row.extend(c);
        }
        row
    }

    /// `v/vt/vn` of one corner of a new face.
    fn corner(
        &self,
        update: &Update,
        patch: &Patch,
        w: usize,
        has_uv: bool,
        has_vn: bool,
    ) -> String {
        let welded = update.weld.num_welded();
        let v = file_vertex_or_new(update, w) + 1;
        let (vt, vn) = if w >= welded && !patch.loop_vt.contains_key(&w) {
            (
                self.uvs.len() + w - welded + 1,
                self.normals.len() + w - welded + 1,
            )
        } else {
            let vt = patch
                .loop_vt
                .get(&w)
                .and_then(|l| l.first())
                .map_or(0, |&k| k as usize + 1);
            let vn = patch.loop_vn.get(&w).map_or(0, |&k| k as usize + 1);
            (vt, vn)
        };
        match (has_uv && vt > 0, has_vn && vn > 0) {
            (true, true) => format!("{v}/{vt}/{vn}"),
            (true, false) => format!("{v}/{vt}"),
            (false, true) => format!("{v}//{vn}"),
            (false, false) => format!("{v}"),
        }
    }
}

/// The file vertex behind result vertex `w` (its first copy, or the vertex a split copy
/// came from).
fn file_vertex(update: &Update, w: usize) -> usize {
    let welded = update.weld.num_welded();
    if w < welded {
        update.weld.first_copy[w]
    } else {
        update.sources[w - welded]
    }
}

/// The file index result vertex `w` is written as (added vertices after the file's).
fn file_vertex_or_new(update: &Update, w: usize) -> usize {
    let welded = update.weld.num_welded();
    if w < welded {
        update.weld.first_copy[w]
    } else {
        update.file.len() + w - welded
    }
}
