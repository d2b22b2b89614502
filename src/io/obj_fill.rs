//! Attributes of the faces and vertices hole filling adds to an OBJ document, decided when
//! the document is written (after `fair::holes::fill_holes` returns):
//!
//! * each patch (new faces connected through shared vertices) is written after the
//!   material, object, group and smoothing-group statements (`usemtl`, `o`, `g`, `s`) that
//!   hold for the majority of the input faces around its loop;
//! * when every loop vertex has one texture coordinate (the loop lies in one UV chart), the
//!   new vertices get the discrete harmonic extension of the loop's UVs (cotan weights on
//!   the filled patch, clamped at 0 so the maximum principle holds and UVs stay inside the
//!   loop's range; conjugate gradients to 1e-12). When a loop vertex has several (a UV seam
//!   crosses the loop) no extension is consistent: the new vertices copy the UV of the loop
//!   vertex they are reached from, and a warning says so;
//! * vertex colours (the values after a `v` line's `x y z` when there are three or more:
//!   `v x y z r g b`) belong to the vertex, not to its corners, so a UV seam does not affect
//!   them: the new vertices get the harmonic extension of every one of those values, as
//!   many as the loop's `v` lines have, written with as many decimals as the loop's values
//!   (so they stay inside the loop's range). Where a welded loop vertex has copies of
//!   different colours (a colour seam) they copy the colour of the loop vertex they are
//!   reached from, with a warning. When some of a loop's vertices have colours and others
//!   do not (or have a different number of values), the patch's new vertices are written
//!   without colours, with a warning naming the hole;
//! * a split pinched vertex copies the text after its original's coordinates verbatim;
//! * new vertices get the area-weighted vertex normal; loop corners reuse the loop
//!   vertex's own `vt`/`vn`.

use super::document::Update;
use super::fill_attributes::{
    extend_from_loop, fill_patches, harmonic_extension, majority, FillPatch,
};
use super::float_text::write_triple;
use super::obj_document::ObjDocument;
use std::collections::{HashMap, HashSet};
use std::io::Write;

/// One patch: its new faces (indices into the result's faces) and input corners, and the
/// majority state.
struct Patch {
    fill: FillPatch,
    /// Loop (input or split-copy) vertices → the vt and vn of their input corners.
    loop_vt: HashMap<usize, Vec<u32>>,
    loop_vn: HashMap<usize, u32>,
    state: Option<u32>,
}

/// Per-vertex values (u, v) of the new vertices, one row per added vertex.
type Rows = Vec<Vec<f64>>;

impl ObjDocument {
    /// Group the new faces into patches with their loops' corners and majority state.
    fn patches(&self, update: &Update) -> Vec<Patch> {
        fill_patches(update.result, update.file_faces.len())
            .into_iter()
            .map(|shared| {
                let mut patch = Patch {
                    loop_vt: HashMap::new(),
                    loop_vn: HashMap::new(),
                    state: majority(shared.corners.iter().map(|&(t, _)| self.triangle_state[t])),
                    fill: shared,
                };
                for &(t, c) in &patch.fill.corners {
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

    /// The UV interpolated for one loop vertex (empty when the file has none).
    fn loop_values(&self, patch: &Patch, w: usize) -> Option<Vec<f64>> {
        match patch.loop_vt.get(&w) {
            Some(vt) if vt.len() == 1 => Some(self.uvs[vt[0] as usize].to_vec()),
            Some(vt) if vt.is_empty() && self.uvs.is_empty() => Some(Vec::new()),
            _ => None,
        }
    }

    /// Harmonic UVs of a patch's interior vertices, or `None` across a seam.
    fn harmonic(&self, update: &Update, patch: &Patch) -> Option<HashMap<usize, Vec<f64>>> {
        let result = update.result;
        let mut fixed: HashMap<usize, Vec<f64>> = HashMap::new();
        for &w in patch.loop_vt.keys() {
            fixed.insert(w, self.loop_values(patch, w)?);
        }
        if fixed.values().next().is_none_or(Vec::is_empty) {
            return Some(HashMap::new());
        }
        Some(harmonic_extension(result, &patch.fill.faces, fixed))
    }

    /// The words after file vertex `v`'s coordinates when they are its colours: three or
    /// more, all numbers.
    fn colour_words(&self, v: usize) -> Option<Vec<String>> {
        let text = self.vertex_extra(v)?;
        let words: Vec<String> = text.split_ascii_whitespace().map(str::to_string).collect();
        (words.len() >= 3 && words.iter().all(|w| w.parse::<f64>().is_ok())).then_some(words)
    }

    /// The colour values of file vertex `v` (see [`ObjDocument::colour_words`]).
    fn colour_values(&self, v: usize) -> Option<Vec<f64>> {
        let words = self.colour_words(v)?;
        Some(words.iter().map(|w| w.parse().unwrap_or(0.0)).collect())
    }

    /// Per added vertex, the colour text written after its coordinates (with its leading
    /// space; empty for none), extended from each patch's loop (module documentation).
    fn added_colours(
        &self,
        update: &Update,
        patches: &[Patch],
        warnings: &mut Vec<String>,
    ) -> Vec<String> {
        let welded = update.weld.num_welded();
        let mut out = vec![String::new(); update.new_positions.len()];
        if self.colored_vertices == 0 {
            return out;
        }
        for (p, patch) in patches.iter().enumerate() {
            let corners = &patch.fill.corners;
            let loop_words: Vec<Option<Vec<String>>> = corners
                .iter()
                .map(|&(t, c)| self.colour_words(update.file_faces[t][c]))
                .collect();
            let width = majority(loop_words.iter().flatten().map(Vec::len));
            let Some(width) = width else {
                // No loop vertex has colours: nothing to extend, nothing lost.
                continue;
            };
            let mut lacking: Vec<usize> = corners
                .iter()
                .zip(&loop_words)
                .filter(|(_, words)| words.as_ref().map(Vec::len) != Some(width))
                .map(|(&(t, c), _)| update.file_faces[t][c])
                .collect();
            if !lacking.is_empty() {
                lacking.sort_unstable();
                lacking.dedup();
                let named: Vec<String> = lacking
                    .iter()
                    .take(5)
                    .map(|v| (v + 1).to_string())
                    .collect();
                let more = if lacking.len() > 5 { ", …" } else { "" };
                warnings.push(format!(
                    "{}: filled hole {p}: {} of its loop vertices (v {}{more}) have no colour                      or not {width} colour values, so the hole's new vertices are written                      without vertex colours",
                    update.output.display(),
                    lacking.len(),
                    named.join(", "),
                ));
                continue;
            }
            // Decimals per column: the most any loop value has (None: not plain decimals).
            let mut decimals: Vec<Option<usize>> = vec![Some(0); width];
            for words in loop_words.iter().flatten() {
                for (d, w) in decimals.iter_mut().zip(words) {
                    *d = d.zip(plain_decimals(w)).map(|(a, b)| a.max(b));
                }
            }
            let corner_value = |t: usize, c: usize| self.colour_values(update.file_faces[t][c]);
            let (rows, seam) = extend_from_loop(update.result, &patch.fill, &corner_value, true);
            if seam {
                warnings.push(format!(
                    "{}: filled hole {p} crosses a seam of the vertex colours (a loop vertex                      has copies of different colours): its new vertices copy the colour of                      the loop vertex they are reached from",
                    update.output.display()
                ));
            }
            for (w, row) in rows {
                if w < welded || row.len() != width {
                    continue;
                }
                let mut text = String::new();
                for (x, d) in row.iter().zip(&decimals) {
                    match d {
                        Some(d) => text.push_str(&format!(" {x:.d$}")),
                        None => text.push_str(&format!(" {x:?}")),
                    }
                }
                out[w - welded] = text;
            }
        }
        out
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
        let colours = self.added_colours(update, &patches, warnings);
        // Split pinched vertices (new file vertices used by input corners) copy their
        // original's text after the coordinates.
        let split: HashSet<usize> = update.corner_changes.iter().map(|c| c.2).collect();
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
                         texture coordinates): its new vertices copy the UV of the loop \
                         vertex they are reached from, so the texture is stretched there",
                        update.output.display()
                    ));
                    for &i in &patch.fill.faces {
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
            write_triple(out, &mut line, "v ", [p.x, p.y, p.z])?;
            let file_index = update.file.len() + k;
            if split.contains(&file_index) {
                if let Some(rest) = self.vertex_extra(update.sources[k]) {
                    out.write_all(rest.as_bytes())?;
                }
            } else {
                out.write_all(colours[k].as_bytes())?;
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
            for &i in &patch.fill.faces {
                let corners: Vec<String> = update.result.faces[i]
                    .iter()
                    .map(|&w| self.corner(update, patch, w, has_uv, has_vn))
                    .collect();
                writeln!(out, "f {}", corners.join(" "))?;
            }
        }
        Ok(())
    }

    /// A new vertex's UV copied from file vertex `source` (its first corner's).
    fn copied_values(&self, source: usize) -> Vec<f64> {
        self.first_vt_of(source)
            .map_or(vec![0.0, 0.0], |k| self.uvs[k as usize].to_vec())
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

/// The digits after the point of a plain decimal number (`-0.25` → 2, `7` → 0); `None` for
/// other forms (exponents, `inf`, `nan`).
fn plain_decimals(word: &str) -> Option<usize> {
    let digits = word.strip_prefix(['-', '+']).unwrap_or(word);
    let (whole, fraction) = digits.split_once('.').unwrap_or((digits, ""));
    let plain = !(whole.is_empty() && fraction.is_empty())
        && whole.bytes().all(|b| b.is_ascii_digit())
        && fraction.bytes().all(|b| b.is_ascii_digit());
    plain.then_some(fraction.len())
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
