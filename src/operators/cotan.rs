//! The cotan stiffness matrix S: `∫ ∇u_h·∇v_h = vᵀ S u` for piecewise-linear functions.
//! For an interior edge ij with opposite angles α, β: `S_ij = −½(cot α + cot β)`,
//! `S_ii = −Σ_{j≠i} S_ij`.

use super::sparse::CsrMatrix;
use crate::mesh::topology::vertex_corners;
use crate::mesh::validate::is_zero_area;
use crate::{TriMesh, Vec3};
use rayon::prelude::*;

/// Half cotangents of the three angles of a triangle: entry k belongs to the angle at
/// corner k, i.e. to the edge opposite it, `(corner k+1, corner k+2)`.
#[inline]
pub fn half_cotangents(a: &Vec3, b: &Vec3, c: &Vec3) -> [f64; 3] {
    let half_cot = |p: &Vec3, q: &Vec3, r: &Vec3| {
        let (u, v) = (q - p, r - p);
        0.5 * u.dot(&v) / u.cross(&v).norm()
    };
    [half_cot(a, b, c), half_cot(b, c, a), half_cot(c, a, b)]
}

/// The cotan matrix and how many faces were skipped as degenerate.
#[derive(Clone, Debug)]
pub struct CotanStiffness {
    /// S, symmetric positive semi-definite, n×n.
    pub matrix: CsrMatrix,
    /// Zero-area faces left out of the assembly (their cotangents are undefined); a
    /// warning for the caller to report.
    pub degenerate_faces: usize,
}

/// Assemble S. Zero-area triangles (see [`is_zero_area`]) are skipped and counted, so the
/// matrix never holds NaN or infinity. Every edge of every non-skipped face gets an entry
/// (explicit zeros for right angles), so the pattern depends on the connectivity only.
pub fn cotan_stiffness(mesh: &TriMesh) -> CotanStiffness {
    cotan_stiffness_with_boundary(mesh).0
}

/// [`cotan_stiffness`] and, from the same pass, the boundary vertices (those on an edge
/// with exactly one face, degenerate faces included, as
/// [`crate::mesh::Topology::is_boundary_vertex`]).
///
/// Rows are assembled in parallel from the vertex–face adjacency, with no triplet list and
/// no global sort: each row gathers its (neighbour, weight) pairs into a per-thread scratch
/// buffer, sorts them and merges duplicates. Face indices must be in range.
pub fn cotan_stiffness_with_boundary(mesh: &TriMesh) -> (CotanStiffness, Vec<bool>) {
    let weights = face_half_cotangents(mesh);
    let degenerate_faces = weights.iter().filter(|w| w.is_none()).count();
    let (matrix, boundary) =
        stiffness_from_face_weights(mesh.num_vertices(), &mesh.faces, &weights);
    let stiffness = CotanStiffness {
        matrix,
        degenerate_faces,
    };
    (stiffness, boundary)
}

/// The stiffness matrix of a triangulation `faces` on `n` vertices from each face's half
/// cotangents (`weights[f][k]` for the edge opposite corner k; `None` for a face left out,
/// whose edges still count for the boundary flags), and the boundary flags. Rows are
/// assembled in parallel as [`cotan_stiffness_with_boundary`] describes; an edge from a
/// vertex to itself (possible in an intrinsic triangulation) contributes nothing.
pub(crate) fn stiffness_from_face_weights(
    n: usize,
    faces: &[[usize; 3]],
    weights: &[Option<[f64; 3]>],
) -> (CsrMatrix, Vec<bool>) {
    const CHUNK: usize = 1024;
    let (offsets, corners) = vertex_corners(n, faces);
    let blocks: Vec<RowBlock> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map_init(
            || Vec::<StarEntry>::with_capacity(32),
            |scratch, c| {
                let rows = CHUNK * c..(CHUNK * (c + 1)).min(n);
                let mut block = RowBlock::with_capacity(rows.len());
                for i in rows {
                    star_entries(
                        i,
                        &corners[offsets[i]..offsets[i + 1]],
                        faces,
                        weights,
                        scratch,
                    );
                    block.push_row(i, scratch);
                }
                block
            },
        )
        .collect();
    join_row_blocks(n, blocks)
}

/// Half cotangents of every face ([`half_cotangents`]); `None` for a zero-area face, which
/// the assembly skips.
fn face_half_cotangents(mesh: &TriMesh) -> Vec<Option<[f64; 3]>> {
    (0..mesh.faces.len())
        .into_par_iter()
        .map(|f| {
            if is_zero_area(mesh, f) {
                None
            } else {
                let [a, b, c] = mesh.triangle(f);
                Some(half_cotangents(&a, &b, &c))
            }
        })
        .collect()
}

/// One edge of a vertex star: the other end, the half cotangent the face gives it, and
/// whether the face is non-degenerate (only those put the edge into the pattern).
type StarEntry = (usize, f64, bool);

/// The two star edges of each corner of vertex `i` (`corners`, as [`vertex_corners`] gives
/// them) into `scratch`: edge (i, j) is opposite corner k+2, edge (i, l) opposite k+1.
fn star_entries(
    i: usize,
    corners: &[usize],
    faces: &[[usize; 3]],
    weights: &[Option<[f64; 3]>],
    scratch: &mut Vec<StarEntry>,
) {
    scratch.clear();
    for &corner in corners {
        let (f, k) = (corner / 3, corner % 3);
        let face = faces[f];
        let (j, l) = (face[(k + 1) % 3], face[(k + 2) % 3]);
        let (w_ij, w_il) = match weights[f] {
            Some(w) => ((w[(k + 2) % 3], true), (w[(k + 1) % 3], true)),
            None => ((0.0, false), (0.0, false)),
        };
        if j != i {
            scratch.push((j, w_ij.0, w_ij.1));
        }
        if l != i {
            scratch.push((l, w_il.0, w_il.1));
        }
    }
}

/// Consecutive rows of S in compressed form, with each row's boundary flag.
struct RowBlock {
    lens: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    boundary: Vec<bool>,
}

impl RowBlock {
    fn with_capacity(rows: usize) -> Self {
        RowBlock {
            lens: Vec::with_capacity(rows),
            cols: Vec::with_capacity(7 * rows),
            vals: Vec::with_capacity(7 * rows),
            boundary: Vec::with_capacity(rows),
        }
    }

    /// Row `i` from its star edges: the entries of one neighbour summed, `S_ij = −Σ w`,
    /// the diagonal `Σ_j w` in column order; the vertex is on the boundary when an edge
    /// has exactly one face.
    fn push_row(&mut self, i: usize, entries: &mut [StarEntry]) {
        entries.sort_unstable_by_key(|e| e.0);
        let start = self.cols.len();
        let mut diag = 0.0;
        let mut has_pattern = false;
        let mut diag_at = None;
        let mut on_boundary = false;
        for group in entries.chunk_by(|a, b| a.0 == b.0) {
            let j = group[0].0;
            let w: f64 = group.iter().fold(0.0, |sum, e| sum + e.1);
            on_boundary |= group.len() == 1;
            if group.iter().any(|e| e.2) {
                if diag_at.is_none() && j > i {
                    diag_at = Some(self.cols.len());
                    self.cols.push(i);
                    self.vals.push(0.0);
                }
                self.cols.push(j);
                self.vals.push(-w);
                diag += w;
                has_pattern = true;
            }
        }
        if has_pattern {
            match diag_at {
                Some(d) => self.vals[d] = diag,
                None => {
                    self.cols.push(i);
                    self.vals.push(diag);
                }
            }
        }
        self.lens.push(self.cols.len() - start);
        self.boundary.push(on_boundary);
    }
}

/// The n×n matrix and the boundary flags from the row blocks, in order.
fn join_row_blocks(n: usize, blocks: Vec<RowBlock>) -> (CsrMatrix, Vec<bool>) {
    let nnz: usize = blocks.iter().map(|b| b.cols.len()).sum();
    let mut row_offsets = Vec::with_capacity(n + 1);
    row_offsets.push(0);
    let mut col_indices = Vec::with_capacity(nnz);
    let mut values = Vec::with_capacity(nnz);
    let mut boundary = Vec::with_capacity(n);
    for block in blocks {
        for l in block.lens {
            row_offsets.push(row_offsets.last().copied().unwrap_or(0) + l);
        }
        col_indices.extend_from_slice(&block.cols);
        values.extend_from_slice(&block.vals);
        boundary.extend_from_slice(&block.boundary);
    }
    let matrix = CsrMatrix {
        rows: n,
        cols: n,
        row_offsets,
        col_indices,
        values,
    };
    (matrix, boundary)
}

/// The reference assembly from `(i, j, value)` triplets (serial; for tests).
pub fn cotan_stiffness_triplets(mesh: &TriMesh) -> CotanStiffness {
    let mut triplets = Vec::with_capacity(12 * mesh.num_faces());
    let mut degenerate_faces = 0;
    for (f, face) in mesh.faces.iter().enumerate() {
        if is_zero_area(mesh, f) {
            degenerate_faces += 1;
            continue;
        }
        let [a, b, c] = mesh.triangle(f);
        let w = half_cotangents(&a, &b, &c);
        for k in 0..3 {
            let (i, j) = (face[(k + 1) % 3], face[(k + 2) % 3]);
            triplets.push((i, j, -w[k]));
            triplets.push((j, i, -w[k]));
            triplets.push((i, i, w[k]));
            triplets.push((j, j, w[k]));
        }
    }
    CotanStiffness {
        matrix: CsrMatrix::from_triplets(mesh.num_vertices(), mesh.num_vertices(), &triplets),
        degenerate_faces,
    }
}
