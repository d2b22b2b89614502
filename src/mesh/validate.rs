//! Validation of a freshly read mesh: hard errors (non-finite coordinates, indices out of
//! range, faces with a repeated vertex, no faces) and counted warnings (zero-area faces,
//! duplicate faces, unreferenced vertices, duplicate vertices) with an opt-in repair.

use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;
use std::collections::HashSet;

/// Relative threshold under which a triangle counts as zero-area:
/// `|(b−a)×(c−a)| ≤ ZERO_AREA_RELATIVE · (longest edge)²`.
pub const ZERO_AREA_RELATIVE: f64 = 1e-12;

/// Counted, non-fatal problems of a mesh.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ValidationReport {
    /// Faces whose area is zero up to [`ZERO_AREA_RELATIVE`].
    pub zero_area_faces: usize,
    /// Faces using the same three vertices as an earlier face (either orientation).
    pub duplicate_faces: usize,
    /// Vertices no face uses.
    pub unreferenced_vertices: usize,
    /// Referenced vertices at exactly the position of an earlier referenced vertex: a
    /// triangle soup, a texture seam or a split pinched vertex (where the faces meeting at
    /// the position are not connected), or a collapsed edge.
    pub duplicate_vertices: usize,
}

impl ValidationReport {
    /// One line per non-zero count, for stderr.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.zero_area_faces > 0 {
            w.push(format!("{} zero-area face(s)", self.zero_area_faces));
        }
        if self.duplicate_faces > 0 {
            w.push(format!("{} duplicate face(s)", self.duplicate_faces));
        }
        if self.unreferenced_vertices > 0 {
            w.push(format!(
                "{} unreferenced vertex(es) (kept, in file order)",
                self.unreferenced_vertices
            ));
        }
        if self.duplicate_vertices > 0 {
            w.push(format!(
                "{} duplicate vertex(es) (at exactly the position of an earlier vertex)",
                self.duplicate_vertices
            ));
        }
        w
    }
}

/// Which problems [`repair`] removes.
#[derive(Clone, Copy, Debug, Default)]
pub struct RepairOptions {
    /// Remove zero-area faces.
    pub zero_area_faces: bool,
    /// Remove duplicate faces (the first occurrence is kept).
    pub duplicate_faces: bool,
    /// Remove unreferenced vertices (renumbers the rest, keeping their order).
    pub unreferenced_vertices: bool,
    /// Weld duplicate vertices into the first vertex at their position (faces that then
    /// repeat a vertex are removed and counted as zero-area faces; the welded copies are
    /// left unreferenced).
    pub duplicate_vertices: bool,
}

impl RepairOptions {
    /// Repair everything.
    pub fn all() -> Self {
        RepairOptions {
            zero_area_faces: true,
            duplicate_faces: true,
            unreferenced_vertices: true,
            duplicate_vertices: true,
        }
    }
}

/// True when face `f` has zero area up to [`ZERO_AREA_RELATIVE`].
pub fn is_zero_area(mesh: &TriMesh, f: usize) -> bool {
    let [a, b, c] = mesh.triangle(f);
    is_zero_area_triangle(&a, &b, &c)
}

/// True when the triangle (a, b, c) has zero area up to [`ZERO_AREA_RELATIVE`]:
/// `|(b−a)×(c−a)| ≤ ZERO_AREA_RELATIVE · (longest edge)²`.
pub fn is_zero_area_triangle(a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
    let longest = (b - a)
        .norm_squared()
        .max((c - b).norm_squared())
        .max((a - c).norm_squared());
    (b - a).cross(&(c - a)).norm() <= ZERO_AREA_RELATIVE * longest
}

/// Check `mesh` (read from `source`, used in messages) and count its warnings.
pub fn validate(mesh: &TriMesh, source: &str) -> Result<ValidationReport> {
    check(mesh, source)?;
    Ok(count_warnings(mesh))
}

/// As [`validate`], with `first` the mesh's [`first_at_same_position`] already computed
/// (a reader that needed it to decide on welding saves the second sort).
pub fn validate_with_first(
    mesh: &TriMesh,
    source: &str,
    first: &[usize],
) -> Result<ValidationReport> {
    check(mesh, source)?;
    Ok(count_warnings_with_first(mesh, first))
}

/// The errors of [`validate`] without counting its warnings (O(V + F), no sorting): for
/// callers such as hole filling that only need a usable mesh.
pub fn check(mesh: &TriMesh, source: &str) -> Result<()> {
    let n = mesh.num_vertices();
    if n == 0 {
        return Err(Error::BadInput(format!(
            "{source}: no vertices (empty mesh)"
        )));
    }
    if mesh.faces.is_empty() {
        return Err(Error::BadInput(format!(
            "{source}: {n} vertices but no faces"
        )));
    }
    if let Some(v) = mesh
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(Error::BadInput(format!(
            "{source}: vertex {v} has a non-finite coordinate ({}, {}, {})",
            mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z
        )));
    }
    for (f, face) in mesh.faces.iter().enumerate() {
        if let Some(&v) = face.iter().find(|&&v| v >= n) {
            return Err(Error::BadInput(format!(
                "{source}: face {f} refers to vertex {v}, but there are only {n} vertices"
            )));
        }
        if face[0] == face[1] || face[1] == face[2] || face[2] == face[0] {
            return Err(Error::BadInput(format!(
                "{source}: face {f} repeats a vertex ({} {} {})",
                face[0], face[1], face[2]
            )));
        }
    }
    Ok(())
}

fn sorted(face: &[usize; 3]) -> [usize; 3] {
    let mut s = *face;
    s.sort_unstable();
    s
}

/// Count zero-area faces, duplicate faces, unreferenced and duplicate vertices.
pub fn count_warnings(mesh: &TriMesh) -> ValidationReport {
    count_warnings_with_first(mesh, &first_at_same_position(mesh))
}

/// As [`count_warnings`], with `first` the mesh's [`first_at_same_position`].
fn count_warnings_with_first(mesh: &TriMesh, first: &[usize]) -> ValidationReport {
    let zero_area_faces = (0..mesh.num_faces())
        .into_par_iter()
        .filter(|&f| is_zero_area(mesh, f))
        .count();
    let duplicate_faces = count_duplicate_faces(mesh);
    let unreferenced_vertices = mesh.referenced_vertices().iter().filter(|&&u| !u).count();
    let duplicate_vertices = first
        .iter()
        .enumerate()
        .filter(|&(v, &first)| first != v)
        .count();
    ValidationReport {
        zero_area_faces,
        duplicate_faces,
        unreferenced_vertices,
        duplicate_vertices,
    }
}

/// For each vertex, the first referenced vertex at exactly its position (itself when it is
/// the first, or unreferenced). `-0.0` and `0.0` count as the same coordinate.
pub fn first_at_same_position(mesh: &TriMesh) -> Vec<usize> {
    let used = mesh.referenced_vertices();
    let key = |v: usize| {
        let p = mesh.positions[v];
        [
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ]
    };
    let referenced: Vec<usize> = (0..mesh.num_vertices()).filter(|&v| used[v]).collect();
    let mut first: Vec<usize> = (0..mesh.num_vertices()).collect();
    for_each_equal_run(&referenced, key, |run| {
        for &v in &run[1..] {
            first[v] = run[0];
        }
    });
    first
}

/// Faces using the same three vertices as an earlier face (either orientation).
fn count_duplicate_faces(mesh: &TriMesh) -> usize {
    let faces: Vec<usize> = (0..mesh.num_faces()).collect();
    let mut count = 0;
    let key = |f: usize| sorted(&mesh.faces[f]).map(|v| v as u64);
    for_each_equal_run(&faces, key, |run| count += run.len() - 1);
    count
}

/// A 32-bit mix of `words` (for grouping keys; collisions only cost a comparison).
fn mix32(words: [u64; 3]) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    for w in words {
        h = (h ^ w).wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 29;
    }
    h >> 32
}

/// Call `on_run` for every group of two or more `items` with equal `key`s, each group in
/// ascending item order.
///
/// Sorting beats hashing into a table here, and a sort of one `u64` per item (a 32-bit
/// hash of the key above the item's index) beats a sort of the keys themselves: only items
/// whose hashes collide have their keys compared, in a sort of their own.
fn for_each_equal_run(
    items: &[usize],
    key: impl Fn(usize) -> [u64; 3] + Sync,
    mut on_run: impl FnMut(&[usize]),
) {
    let mut keyed: Vec<([u64; 3], usize)> = Vec::new();
    let mut run: Vec<usize> = Vec::new();
    let mut report = |group: &mut Vec<([u64; 3], usize)>, on_run: &mut dyn FnMut(&[usize])| {
        group.sort_unstable();
        for equal in group.chunk_by(|a, b| a.0 == b.0).filter(|g| g.len() > 1) {
            run.clear();
            run.extend(equal.iter().map(|&(_, i)| i));
            on_run(&run);
        }
    };
    if items.iter().any(|&i| i > u32::MAX as usize) {
        keyed.extend(items.iter().map(|&i| (key(i), i)));
        return report(&mut keyed, &mut on_run);
    }
    let mut hashed: Vec<u64> = items
        .par_iter()
        .map(|&i| (mix32(key(i)) << 32) | i as u64)
        .collect();
    hashed.par_sort_unstable();
    for same_hash in hashed.chunk_by(|a, b| a >> 32 == b >> 32) {
        if same_hash.len() > 1 {
            keyed.clear();
            keyed.extend(same_hash.iter().map(|&h| {
                let i = (h & u64::from(u32::MAX)) as usize;
                (key(i), i)
            }));
            report(&mut keyed, &mut on_run);
        }
    }
}

/// Remove what `options` asks for; returns what was removed.
pub fn repair(mesh: &mut TriMesh, options: RepairOptions) -> ValidationReport {
    let mut removed = ValidationReport::default();
    if options.duplicate_vertices {
        let first = first_at_same_position(mesh);
        removed.duplicate_vertices = first.iter().enumerate().filter(|&(v, &f)| f != v).count();
        if removed.duplicate_vertices > 0 {
            for face in &mut mesh.faces {
                *face = face.map(|v| first[v]);
            }
            let before = mesh.faces.len();
            mesh.faces
                .retain(|f| f[0] != f[1] && f[1] != f[2] && f[2] != f[0]);
            removed.zero_area_faces += before - mesh.faces.len();
        }
    }
    if options.zero_area_faces {
        let zero: Vec<bool> = (0..mesh.num_faces())
            .map(|f| is_zero_area(mesh, f))
            .collect();
        removed.zero_area_faces += zero.iter().filter(|&&z| z).count();
        let mut f = 0;
        mesh.faces.retain(|_| {
            f += 1;
            !zero[f - 1]
        });
    }
    if options.duplicate_faces {
        let mut seen = HashSet::with_capacity(mesh.num_faces());
        let before = mesh.faces.len();
        mesh.faces.retain(|f| seen.insert(sorted(f)));
        removed.duplicate_faces = before - mesh.faces.len();
    }
    if options.unreferenced_vertices {
        let before = mesh.num_vertices();
        mesh.compact_vertices();
        // The welded copies were counted as duplicate vertices.
        removed.unreferenced_vertices = before - mesh.num_vertices() - removed.duplicate_vertices;
    }
    removed
}

/// Reorient faces so that the two faces of every manifold edge traverse it in opposite
/// directions; returns how many faces were flipped. Each connected piece (faces joined
/// across edges with exactly two faces) keeps the orientation of most of its faces, or,
/// when it is closed, is oriented outward (positive signed volume). A non-orientable piece
/// (a Möbius strip) keeps its conflicts. Vertices are not touched.
pub fn orient_consistently(mesh: &mut TriMesh) -> usize {
    use super::topology::{halfedge_vertices, Topology};
    let t = Topology::build(mesh);
    let nf = mesh.num_faces();
    // The other half-edge of each half-edge on an edge with exactly two faces.
    let mut first_on_edge = vec![usize::MAX; t.edges.len()];
    let mut partner = vec![usize::MAX; 3 * nf];
    for h in 0..3 * nf {
        let e = t.halfedge_edge[h];
        if t.edge_face_count[e] != 2 {
            continue;
        }
        if first_on_edge[e] == usize::MAX {
            first_on_edge[e] = h;
        } else {
            partner[h] = first_on_edge[e];
            partner[first_on_edge[e]] = h;
        }
    }
    let faces = &mesh.faces;
    let mut flip = vec![false; nf];
    let mut seen = vec![false; nf];
    let mut piece = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..nf {
        if seen[seed] {
            continue;
        }
        seen[seed] = true;
        piece.clear();
        stack.push(seed);
        let mut closed = true;
        while let Some(f) = stack.pop() {
            piece.push(f);
            for k in 0..3 {
                let h = 3 * f + k;
                let g_h = partner[h];
                if g_h == usize::MAX {
                    closed &= t.edge_face_count[t.halfedge_edge[h]] != 1;
                    continue;
                }
                let g = g_h / 3;
                // End of h as f is oriented now; g must start its half-edge there.
                let (a, b) = halfedge_vertices(faces, h);
                let end = if flip[f] { a } else { b };
                let start_g = halfedge_vertices(faces, g_h).0;
                if !seen[g] {
                    seen[g] = true;
                    flip[g] = start_g != end;
                    stack.push(g);
                }
            }
        }
        let flipped = piece.iter().filter(|&&f| flip[f]).count();
        let invert = if closed {
            let volume: f64 = piece
                .iter()
                .map(|&f| {
                    let [a, b, c] = mesh.triangle(f);
                    let v = a.dot(&b.cross(&c));
                    if flip[f] {
                        -v
                    } else {
                        v
                    }
                })
                .sum();
            volume < 0.0
        } else {
            2 * flipped > piece.len()
        };
        if invert {
            for &f in &piece {
                flip[f] = !flip[f];
            }
        }
    }
    let mut count = 0;
    for (face, &fl) in mesh.faces.iter_mut().zip(&flip) {
        if fl {
            face.swap(1, 2);
            count += 1;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn duplicate_vertices_are_counted_and_welded() {
        // Two triangles sharing an edge, written as a soup (six vertices), plus a
        // degenerate face that the weld turns into a repeated vertex.
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, -0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let mut mesh = TriMesh::new(
            vec![p[0], p[1], p[2], p[1], p[3], Vec3::new(0.0, 1.0, 0.0), p[0]],
            vec![[0, 1, 2], [3, 4, 5], [0, 1, 6]],
        );
        let report = count_warnings(&mesh);
        assert_eq!(report.duplicate_vertices, 3, "{report:?}");
        assert_eq!(report.warnings().len(), 2, "{report:?}"); // + the zero-area face
        let removed = repair(&mut mesh, RepairOptions::all());
        assert_eq!(removed.duplicate_vertices, 3);
        assert_eq!(removed.zero_area_faces, 1);
        assert_eq!(removed.unreferenced_vertices, 0);
        assert_eq!(mesh.positions, p.to_vec());
        assert_eq!(mesh.faces, vec![[0, 1, 2], [1, 3, 2]]);
        assert_eq!(count_warnings(&mesh), ValidationReport::default());
    }

    #[test]
    fn orientation_is_made_consistent_and_outward() {
        let clean = crate::scenes::icosphere(2);
        let mut mesh = clean.clone();
        // (Flipping swaps corners 1 and 2, so flipping back gives the faces bitwise.)
        for f in [0, 7, 100] {
            mesh.faces[f].swap(1, 2);
        }
        assert_eq!(orient_consistently(&mut mesh), 3);
        assert!(mesh.faces == clean.faces);
        // All faces inward: a closed piece is turned outward.
        for f in &mut mesh.faces {
            f.swap(1, 2);
        }
        assert_eq!(orient_consistently(&mut mesh), clean.num_faces());
        assert!(mesh.faces == clean.faces);
        // An open piece keeps its majority orientation.
        let mut open = crate::scenes::sphere_without_cap(2, 0.5);
        let reference = open.clone();
        open.faces[3].swap(1, 2);
        assert_eq!(orient_consistently(&mut open), 1);
        assert!(open.faces == reference.faces);
    }
}
