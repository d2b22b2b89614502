//! The file behind a mesh: a [`Document`] keeps a file's own vertices, corners, attributes
//! and statements alongside the welded [`TriMesh`] the numerics see, and writes them back
//! with the new positions (docs/formats.md has the per-format table).
//!
//! **Welding.** A file splits a vertex for its attributes: a textured sphere has two copies
//! of every seam vertex at exactly the same position with different texture coordinates (and
//! flat shading splits every corner by its normal). For topology those copies are one
//! vertex, or the seam reads as a boundary that fairing holds and hole filling calls a slit.
//! [`Weld`] is a position remap (as meshoptimizer's `generateVertexRemap`): file vertex →
//! welded vertex, numbered in order of first occurrence. A group of referenced vertices at
//! exactly the same position is welded when its members do *not* all carry the same
//! attributes (they were split for them); copies identical in every attribute stay apart,
//! as today (counted as duplicate vertices, welded by `--repair`), so a bare triangle soup
//! keeps its numbering. `--weld-tolerance T` ([`ReadOptions::weld_tolerance`]) also welds
//! every pair of referenced vertices at most `T` apart, whatever their attributes. When
//! nothing is welded the remap is the identity and the mesh is the file's, vertex order and
//! unreferenced vertices included.
//!
//! **Writing back.** Every copy of a welded vertex gets the welded vertex's new position
//! (bitwise the same for exact copies; a copy welded by tolerance keeps its offset). Normals
//! stored in the file are recomputed for the corners around moved vertices (and around new
//! faces), by `recompute_normals`; all other values are written back as they were read.
//! Writing to the input's own format keeps the document; writing to another format writes
//! the welded geometry and warns, naming every kind of data the target does not get.

use super::fan::Apices;
use super::{obj, obj_document, off, ply_document, stl, write_atomically, write_mesh, Format};
use crate::mesh::union_find::UnionFind;
use crate::mesh::validate::{
    first_at_same_position, validate, validate_with_first, ValidationReport,
};
use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// How a document is read.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReadOptions {
    /// Also weld referenced vertices at most this far apart (`None`: only exact copies that
    /// differ in their attributes).
    pub weld_tolerance: Option<f64>,
}

/// The file vertex → welded vertex remap (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Weld {
    /// Welded index of each file vertex.
    pub to_welded: Vec<usize>,
    /// The first file vertex of each welded vertex.
    pub first_copy: Vec<usize>,
}

/// The bit pattern of a position, with `-0.0` and `0.0` the same.
fn position_key(p: &Vec3) -> [u64; 3] {
    [
        (p.x + 0.0).to_bits(),
        (p.y + 0.0).to_bits(),
        (p.z + 0.0).to_bits(),
    ]
}

impl Weld {
    /// The identity remap of `n` vertices.
    pub fn identity(n: usize) -> Weld {
        Weld {
            to_welded: (0..n).collect(),
            first_copy: (0..n).collect(),
        }
    }

    /// The remap of `mesh`'s vertices: exact copies whose attribute `keys` (one per vertex)
    /// differ, and with a `tolerance` every referenced pair at most that far apart.
    pub fn build(mesh: &TriMesh, keys: &[u64], tolerance: Option<f64>) -> Weld {
        Self::build_in_groups(mesh, keys, &vec![0; mesh.num_vertices()], tolerance)
    }

    /// As [`Weld::build`], but only vertices of the same group (one per vertex) weld: the
    /// meshes of a glTF document, each in its own frame, never weld with each other.
    pub fn build_in_groups(
        mesh: &TriMesh,
        keys: &[u64],
        groups: &[usize],
        tolerance: Option<f64>,
    ) -> Weld {
        let n = mesh.num_vertices();
        let used = mesh.referenced_vertices();
        let mut sets = UnionFind::new(n);
        Self::union_attribute_splits(mesh, &used, keys, groups, &mut sets);
        if let Some(t) = tolerance {
            Self::union_near(mesh, &used, t, groups, &mut sets);
        }
        let mut first_copy = Vec::new();
        let mut root_index: HashMap<usize, usize> = HashMap::new();
        let to_welded = (0..n)
            .map(|v| {
                let root = sets.find(v);
                *root_index.entry(root).or_insert_with(|| {
                    first_copy.push(v);
                    first_copy.len() - 1
                })
            })
            .collect();
        Weld {
            to_welded,
            first_copy,
        }
    }

    /// Union each group of referenced vertices at exactly one position whose keys differ.
    fn union_attribute_splits(
        mesh: &TriMesh,
        used: &[bool],
        keys: &[u64],
        groups: &[usize],
        sets: &mut UnionFind,
    ) {
        let key = |v: usize| (groups[v], position_key(&mesh.positions[v]));
        let mut order: Vec<usize> = (0..mesh.num_vertices()).filter(|&v| used[v]).collect();
        order.sort_unstable_by_key(|&v| (key(v), v));
        let mut start = 0;
        while start < order.len() {
            let first = key(order[start]);
            let mut end = start + 1;
            while end < order.len() && key(order[end]) == first {
                end += 1;
            }
            let group = &order[start..end];
            if group.iter().any(|&v| keys[v] != keys[group[0]]) {
                for &v in &group[1..] {
                    sets.union(group[0], v);
                }
            }
            start = end;
        }
    }

    /// Union referenced vertices at most `tolerance` apart (a uniform grid of that cell size).
    fn union_near(
        mesh: &TriMesh,
        used: &[bool],
        tolerance: f64,
        groups: &[usize],
        sets: &mut UnionFind,
    ) {
        let cell = |p: &Vec3| -> [i64; 3] {
            [
                (p.x / tolerance).floor() as i64,
                (p.y / tolerance).floor() as i64,
                (p.z / tolerance).floor() as i64,
            ]
        };
        let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for v in (0..mesh.num_vertices()).filter(|&v| used[v]) {
            let p = mesh.positions[v];
            let c = cell(&p);
            for d in 0..27i64 {
                let neighbour = [c[0] + d % 3 - 1, c[1] + (d / 3) % 3 - 1, c[2] + d / 9 - 1];
                for &u in grid.get(&neighbour).map_or(&[][..], |s| s.as_slice()) {
                    if groups[u] == groups[v] && (mesh.positions[u] - p).norm() <= tolerance {
                        sets.union(u, v);
                    }
                }
            }
            grid.entry(c).or_default().push(v);
        }
    }

    /// Number of welded vertices.
    pub fn num_welded(&self) -> usize {
        self.first_copy.len()
    }

    /// True when every file vertex is its own welded vertex, in the same order (O(n)).
    pub fn is_identity(&self) -> bool {
        self.first_copy.len() == self.to_welded.len()
            && self.to_welded.iter().enumerate().all(|(f, &w)| f == w)
    }

    /// File vertices merged into an earlier one.
    pub fn num_merged(&self) -> usize {
        self.to_welded.len() - self.first_copy.len()
    }

    /// The welded mesh of file `positions` and `faces`.
    pub fn apply(&self, positions: &[Vec3], faces: &[[usize; 3]]) -> TriMesh {
        TriMesh {
            positions: self.first_copy.iter().map(|&v| positions[v]).collect(),
            faces: faces.iter().map(|f| f.map(|v| self.to_welded[v])).collect(),
        }
    }

    /// New file positions: each copy of a welded vertex gets its new position (bitwise for a
    /// copy at the welded vertex's old position, with its offset kept otherwise).
    pub fn write_back(&self, file: &[Vec3], old: &[Vec3], new: &[Vec3]) -> Vec<Vec3> {
        file.par_iter()
            .zip(&self.to_welded)
            .map(|(p, &w)| {
                if position_key(&old[w]) == position_key(&new[w]) {
                    *p
                } else if position_key(p) == position_key(&old[w]) {
                    new[w]
                } else {
                    p + (new[w] - old[w])
                }
            })
            .collect()
    }
}

/// True when two referenced vertices share a position, given each vertex's first
/// referenced vertex at its position ([`first_at_same_position`]).
fn shares_positions(first: &[usize]) -> bool {
    first.iter().enumerate().any(|(v, &f)| f != v)
}

/// The format-specific part of a document.
#[derive(Clone, Debug)]
pub(crate) enum FormatData {
    Obj(Box<obj_document::ObjDocument>),
    Ply(ply_document::PlyDocument),
    Off(off::OffDocument),
    Stl(stl::StlDocument),
    Gltf(Box<super::gltf_document::GltfDocument>),
}

/// A mesh file as read: its own vertices and data, the weld, and the welded mesh.
#[derive(Clone, Debug)]
pub struct Document {
    /// The file's format.
    pub format: Format,
    /// Where it was read from.
    pub path: PathBuf,
    /// The file's vertex positions (before welding): empty when the weld is the identity
    /// (they are the mesh's then, and a second copy would cost 72 bytes a vertex); read
    /// through [`Document::file_positions`].
    file_positions: Vec<Vec3>,
    /// The file's triangles in file vertex indices (polygons fan-triangulated), empty like
    /// `file_positions`; [`Document::file_faces`].
    file_faces: Vec<[usize; 3]>,
    /// File vertex → welded vertex.
    pub weld: Weld,
    /// The welded mesh: what fairing, hole filling and measures work on.
    pub mesh: TriMesh,
    pub(crate) data: FormatData,
}

/// What a same-format writer gets: the file's vertices at their new positions, vertices and
/// faces added by hole filling, and the recomputed normals.
pub(crate) struct Update<'a> {
    /// New position of each file vertex.
    pub positions: Vec<Vec3>,
    /// Position of each file vertex as read.
    pub file: &'a [Vec3],
    /// The file's triangles (file vertex indices).
    pub file_faces: &'a [[usize; 3]],
    /// Vertices added after the welded ones (file indices continue after the file's).
    pub new_positions: &'a [Vec3],
    /// Faces added after the file's triangles, in file vertex indices (new vertices
    /// numbered from the file's vertex count on).
    pub new_faces: Vec<[usize; 3]>,
    /// The result mesh (welded numbering).
    pub result: &'a TriMesh,
    /// The welded positions as read.
    pub old: &'a [Vec3],
    /// The document's weld.
    pub weld: &'a Weld,
    /// Where the output goes.
    pub output: &'a Path,
    /// The input's path.
    pub input: &'a Path,
    /// Corners of the file's triangles that now use an added vertex (a pinched vertex split
    /// by hole filling): (triangle, corner 0–2, file index of the added vertex).
    pub corner_changes: Vec<(usize, usize, usize)>,
    /// For each added vertex, the file vertex whose attributes it copies.
    pub sources: Vec<usize>,
}

impl Update<'_> {
    /// True when file vertex `v` is written at a new position.
    pub fn file_moved(&self, v: usize) -> bool {
        position_key(&self.positions[v]) != position_key(&self.file[v])
    }

    /// True when welded vertex `w` has a new position (or is new).
    pub fn moved(&self, w: usize) -> bool {
        w >= self.old.len() || position_key(&self.old[w]) != position_key(&self.result.positions[w])
    }
}

impl Document {
    /// The file's vertex positions (before welding).
    pub fn file_positions(&self) -> &[Vec3] {
        // A read mesh has vertices, so empty file arrays mean an identity weld.
        if self.file_positions.is_empty() {
            &self.mesh.positions
        } else {
            &self.file_positions
        }
    }

    /// The file's triangles in file vertex indices (polygons fan-triangulated).
    pub fn file_faces(&self) -> &[[usize; 3]] {
        if self.file_positions.is_empty() {
            &self.mesh.faces
        } else {
            &self.file_faces
        }
    }

    /// The welded mesh's validation counts for `source`; `first` is the welded mesh's
    /// [`first_at_same_position`] when already known.
    fn validate(&self, first: Option<&[usize]>) -> Result<ValidationReport> {
        let source = self.path.display().to_string();
        for (f, face) in self.mesh.faces.iter().enumerate() {
            let file = self.file_faces()[f];
            let distinct = face[0] != face[1] && face[1] != face[2] && face[2] != face[0];
            let file_distinct = file[0] != file[1] && file[1] != file[2] && file[2] != file[0];
            if !distinct && file_distinct {
                return Err(Error::BadInput(format!(
                    "{source}: welding collapses face {f} (vertices {} {} {} of the file); \
                     use a smaller --weld-tolerance",
                    file[0], file[1], file[2]
                )));
            }
        }
        match first {
            Some(first) => validate_with_first(&self.mesh, &source, first),
            None => validate(&self.mesh, &source),
        }
    }

    /// Write `result` (this document's welded mesh after fairing or hole filling: the same
    /// vertices first, the same triangles first) to `path`, atomically. Returns the
    /// warnings: every kind of data the output cannot keep, named.
    pub fn write(&self, path: &Path, result: &TriMesh) -> Result<Vec<String>> {
        let out_format = Format::writable_from_path(path)?;
        let welded = self.weld.num_welded();
        if result.num_vertices() < welded || result.num_faces() < self.mesh.num_faces() {
            return Err(Error::Output(format!(
                "{}: the result has fewer vertices or faces than the document it was read as",
                path.display()
            )));
        }
        let same = matches!(
            (self.format, out_format),
            (Format::Obj, Format::Obj)
                | (Format::Ply, Format::Ply)
                | (Format::Off, Format::Off)
                | (Format::Stl, Format::Stl)
                | (Format::Gltf | Format::Glb, Format::Glb)
        );
        if !same {
            let lost = self.lost_converting();
            write_mesh(path, &self.scene(result))?;
            return Ok(lost
                .into_iter()
                .map(|what| {
                    format!(
                        "{}: not kept in {}: {what}",
                        path.display(),
                        out_format.name()
                    )
                })
                .collect());
        }
        let update = self.update(path, result);
        let mut warnings = Vec::new();
        write_atomically(path, |w| match &self.data {
            FormatData::Obj(d) => d.write(w, &update, &mut warnings),
            FormatData::Ply(d) => d.write(w, &update, &mut warnings),
            FormatData::Off(d) => d.write(w, &update, &mut warnings),
            FormatData::Stl(d) => d.write(w, &update),
            FormatData::Gltf(d) => d.write(w, &update, &mut warnings),
        })?;
        Ok(warnings)
    }

    /// The positions and added elements for a same-format write of `result` to `output`.
    fn update<'a>(&'a self, output: &'a Path, result: &'a TriMesh) -> Update<'a> {
        let welded = self.weld.num_welded();
        let positions = self.weld.write_back(
            self.file_positions(),
            &self.mesh.positions,
            &result.positions[..welded],
        );
        let n_file = self.file_positions().len();
        let to_file = |w: usize| {
            if w < welded {
                self.weld.first_copy[w]
            } else {
                n_file + (w - welded)
            }
        };
        let new_faces = result.faces[self.mesh.num_faces()..]
            .iter()
            .map(|f| f.map(to_file))
            .collect();
        // (In parallel and in order: a fairing changes no corner, but every face is looked at.)
        let corner_changes = result
            .faces
            .par_iter()
            .zip(&self.mesh.faces)
            .enumerate()
            .flat_map_iter(|(t, (now, was))| {
                (0..3)
                    .filter(|&c| now[c] != was[c])
                    .map(move |c| (t, c, to_file(now[c])))
            })
            .collect();
        let mut update = Update {
            positions,
            file: self.file_positions(),
            file_faces: self.file_faces(),
            new_positions: &result.positions[welded..],
            new_faces,
            result,
            old: &self.mesh.positions,
            weld: &self.weld,
            output,
            input: &self.path,
            corner_changes,
            sources: Vec::new(),
        };
        update.sources = added_vertex_sources(&update);
        update
    }

    /// What converting to `target` loses, one phrase per kind of data.
    fn lost_converting(&self) -> Vec<String> {
        let mut lost = match &self.data {
            FormatData::Obj(d) => d.contents(),
            FormatData::Ply(d) => d.contents(),
            FormatData::Off(d) => d.contents(),
            FormatData::Stl(d) => d.contents(),
            FormatData::Gltf(d) => d.lost.clone(),
        };
        if self.weld.num_merged() > 0 {
            lost.push(format!(
                "{} attribute-split vertex copies (written welded)",
                self.weld.num_merged()
            ));
        }
        lost
    }

    /// The mesh as a scene: for glTF, every instance of every faired mesh with its node
    /// transform applied (`result` is this document's mesh after fairing or filling); for
    /// the other formats `result` itself.
    pub fn scene<'a>(&self, result: &'a TriMesh) -> std::borrow::Cow<'a, TriMesh> {
        match &self.data {
            FormatData::Gltf(d) => {
                std::borrow::Cow::Owned(d.flatten(result, self.mesh.num_faces()))
            }
            _ => std::borrow::Cow::Borrowed(result),
        }
    }

    /// The file as a scene, as the flattened reader reads it: for glTF every triangle mesh
    /// instance with its node transform applied (faired or not), exact copies welded; for the
    /// other formats the welded mesh.
    pub fn scene_mesh(&self) -> TriMesh {
        match &self.data {
            FormatData::Gltf(d) => d.scene.clone(),
            _ => self.mesh.clone(),
        }
    }
}

/// Read `path` as a document (format by extension), weld it and validate the welded mesh.
/// Errors as [`super::read_mesh`].
pub fn read_document(path: &Path, options: &ReadOptions) -> Result<(Document, ValidationReport)> {
    if let Some(t) = options.weld_tolerance {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::BadInput(format!(
                "--weld-tolerance must be positive (got {t})"
            )));
        }
    }
    let format = Format::from_path(path)?;
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, format!("cannot read: {e}")))?;
    if bytes.is_empty() {
        return Err(Error::input(path, "empty file"));
    }
    let source = path.display().to_string();
    let (mesh, data) = match format {
        Format::Obj => {
            let (mesh, d) = obj::read_document(bytes, &source)?;
            (mesh, FormatData::Obj(Box::new(d)))
        }
        Format::Ply => {
            let (mesh, d) = ply_document::read_document(&bytes, &source)?;
            (mesh, FormatData::Ply(d))
        }
        Format::Off => {
            let (mesh, d) = off::read_document(&bytes, &source)?;
            (mesh, FormatData::Off(d))
        }
        Format::Stl => {
            let (mesh, d) = stl::read_document(&bytes, &source)?;
            (mesh, FormatData::Stl(d))
        }
        Format::Gltf | Format::Glb => {
            let base = path.parent().unwrap_or(Path::new("."));
            let (mesh, d) =
                super::gltf_document::read_document(&bytes, &source, base, options.weld_tolerance)?;
            (mesh, FormatData::Gltf(Box::new(d)))
        }
    };
    let n = mesh.num_vertices();
    // Attribute keys only matter (and are only computed) when positions repeat.
    let first = options
        .weld_tolerance
        .is_none()
        .then(|| first_at_same_position(&mesh));
    let weld = if first.as_deref().is_some_and(|f| !shares_positions(f)) {
        Weld::identity(n)
    } else {
        let keys = match &data {
            FormatData::Obj(d) => d.vertex_keys(&mesh),
            FormatData::Ply(d) => d.vertex_keys(),
            FormatData::Off(d) => d.vertex_keys(n),
            FormatData::Gltf(d) => d.vertex_keys(n),
            FormatData::Stl(_) => vec![0; n],
        };
        match &data {
            FormatData::Gltf(d) => {
                Weld::build_in_groups(&mesh, &keys, &d.groups, options.weld_tolerance)
            }
            _ => Weld::build(&mesh, &keys, options.weld_tolerance),
        }
    };
    // An identity weld keeps the file's arrays as the mesh's, without a second copy.
    let (welded, file_positions, file_faces) = if weld.is_identity() {
        (mesh, Vec::new(), Vec::new())
    } else {
        let welded = weld.apply(&mesh.positions, &mesh.faces);
        (welded, mesh.positions, mesh.faces)
    };
    let document = Document {
        format,
        path: path.to_path_buf(),
        mesh: welded,
        file_positions,
        file_faces,
        weld,
        data,
    };
    // The sort behind `first` is reused when the welded mesh is the file's own.
    let same_mesh = document.weld.is_identity();
    let report = document.validate(first.as_deref().filter(|_| same_mesh))?;
    Ok((document, report))
}

/// For each vertex added by hole filling, the file vertex whose attributes it copies: for
/// the copy of a split pinched vertex the file vertex it was split from, otherwise the
/// one reached first when the sources spread from the loop over the new faces (the first
/// file vertex if none is connected).
fn added_vertex_sources(update: &Update) -> Vec<usize> {
    let welded = update.weld.num_welded();
    let added = update.new_positions.len();
    let n_file = update.file.len();
    let mut reached: Vec<usize> = (0..welded).map(|w| update.weld.first_copy[w]).collect();
    reached.resize(welded + added, usize::MAX);
    for &(t, c, v) in &update.corner_changes {
        reached[welded + (v - n_file)] = update.file_faces[t][c];
    }
    let faces = &update.result.faces[update.file_faces.len()..];
    loop {
        let mut grew = false;
        for f in faces {
            let Some(&known) = f.iter().find(|&&v| reached[v] != usize::MAX) else {
                continue;
            };
            for &b in f {
                if reached[b] == usize::MAX {
                    reached[b] = reached[known];
                    grew = true;
                }
            }
        }
        if !grew {
            break;
        }
    }
    reached[welded..]
        .iter()
        .map(|&v| if v == usize::MAX { 0 } else { v })
        .collect()
}

/// Where corner `c` (0–2) of triangle `t` lies in its polygon, for fan-triangulated
/// polygons whose first triangles are `first_triangle` (ascending): (polygon, corner).
/// Triangle k of a polygon has the polygon's corners 0, k, k + 1, or apex, apex + k,
/// apex + k + 1 for the polygons in `apices` (see [`super::fan`]).
pub(crate) fn polygon_corner(
    first_triangle: &[usize],
    apices: &Apices,
    t: usize,
    c: usize,
) -> (usize, usize) {
    let polygon = first_triangle.partition_point(|&f| f <= t) - 1;
    let first = first_triangle[polygon];
    (polygon, apices.corner(first, t - first + 1, c))
}

/// A hash of `values`' bit patterns (for attribute keys).
pub(crate) fn hash_bits(values: impl IntoIterator<Item = u64>) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for v in values {
        v.hash(&mut h);
    }
    h.finish()
}

/// Within this angle (1°) the normals a file stores for the copies of one vertex are "the
/// same" and the vertex is smooth.
const SMOOTH_COS: f64 = 0.999_847_695_156_391_3;

/// Recompute stored normals after a move.
///
/// `corner_slot[3·f + k]` is the normal slot (an index into `slots`, the file's normals)
/// of corner k of triangle f of the document (`u32::MAX`: none). A slot is recomputed when a
/// face around one of the welded vertices using it changed (a vertex moved, or a face was
/// added). Rule: a welded vertex whose slots all held the same normal (within 1°) was
/// smooth and each of its slots gets its area-weighted vertex normal over all its faces; a
/// vertex with differing slots has creases (flat or hard-edged shading), and each slot gets
/// the area-weighted normal of the faces whose corners use it there. A slot shared by
/// several vertices gets the normalised sum of what each gives it. Returns the new value of
/// every recomputed slot.
pub(crate) fn recompute_normals(
    update: &Update,
    corner_slot: &[u32],
    slots: &[Vec3],
) -> HashMap<usize, Vec3> {
    if slots.is_empty() {
        // No normal values, so no corner refers to one: nothing to recompute.
        return HashMap::new();
    }
    let result = update.result;
    let n = result.num_vertices();
    let old_faces = corner_slot.len() / 3;
    let mut vertex_sum = vec![Vec3::zeros(); n];
    let mut dirty = vec![false; n];
    let face_sum = |f: &[usize; 3]| {
        let [a, b, c] = f.map(|v| result.positions[v]);
        (b - a).cross(&(c - a))
    };
    for (i, f) in result.faces.iter().enumerate() {
        let s = face_sum(f);
        let changed = i >= old_faces || f.iter().any(|&v| update.moved(v));
        for &v in f {
            vertex_sum[v] += s;
            dirty[v] |= changed;
        }
    }
    let mut first_slot: Vec<Option<Vec3>> = vec![None; n];
    let mut smooth = vec![true; n];
    let mut per_slot: HashMap<(usize, usize), Vec3> = HashMap::new();
    for (c, &slot) in corner_slot.iter().enumerate() {
        let v = result.faces[c / 3][c % 3];
        if slot == u32::MAX || !dirty[v] {
            continue;
        }
        let value = slots[slot as usize];
        match first_slot[v] {
            None => first_slot[v] = Some(value),
            Some(first) => {
                smooth[v] &= first.normalize().dot(&value.normalize()) >= SMOOTH_COS;
            }
        }
        *per_slot
            .entry((slot as usize, v))
            .or_insert_with(Vec3::zeros) += face_sum(&result.faces[c / 3]);
    }
    let mut out: HashMap<usize, Vec3> = HashMap::new();
    for ((slot, v), sum) in per_slot {
        let part = if smooth[v] { vertex_sum[v] } else { sum };
        *out.entry(slot).or_insert_with(Vec3::zeros) += part.try_normalize(0.0).unwrap_or_default();
    }
    for value in out.values_mut() {
        *value = value.try_normalize(0.0).unwrap_or(Vec3::z());
    }
    out
}

/// The shortest path from folder `from` to `target` (both made absolute), `..` where needed.
pub(crate) fn relative_path(from: &Path, target: &Path) -> PathBuf {
    let from = from.canonicalize().unwrap_or_else(|_| from.to_path_buf());
    let target = target
        .canonicalize()
        .unwrap_or_else(|_| target.to_path_buf());
    let a: Vec<_> = from.components().collect();
    let b: Vec<_> = target.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target;
    }
    let mut out = PathBuf::new();
    for _ in common..a.len() {
        out.push("..");
    }
    for c in &b[common..] {
        out.push(c);
    }
    out
}
