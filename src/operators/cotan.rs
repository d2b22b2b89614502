//! The cotan stiffness matrix S: `∫ ∇u_h·∇v_h = vᵀ S u` for piecewise-linear functions.
//! For an interior edge ij with opposite angles α, β: `S_ij = −½(cot α + cot β)`,
//! `S_ii = −Σ_{j≠i} S_ij`.

use super::sparse::CsrMatrix;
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
    let n = mesh.num_vertices();
    let faces = &mesh.faces;
    // Half cotangents per face; None for a skipped (zero-area) face.
    let weights: Vec<Option<[f64; 3]>> = (0..faces.len())
        .into_par_iter()
        .map(|f| {
            if is_zero_area(mesh, f) {
                None
            } else {
                let [a, b, c] = mesh.triangle(f);
                Some(half_cotangents(&a, &b, &c))
            }
        })
        .collect();
    let degenerate_faces = weights.iter().filter(|w| w.is_none()).count();
    // Vertex → faces (counting sort).
    let mut offsets = vec![0usize; n + 1];
    for face in faces {
        for &v in face {
            offsets[v + 1] += 1;
        }
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut vertex_faces = vec![0usize; offsets[n]];
    for (f, face) in faces.iter().enumerate() {
        for &v in face {
            vertex_faces[fill[v]] = f;
            fill[v] += 1;
        }
    }
    const CHUNK: usize = 1024;
    type Part = (Vec<usize>, Vec<usize>, Vec<f64>, Vec<bool>);
    let parts: Vec<Part> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map_init(
            || Vec::<(usize, f64, bool)>::with_capacity(32),
            |scratch, c| {
                let rows = CHUNK * c..(CHUNK * (c + 1)).min(n);
                let mut lens = Vec::with_capacity(rows.len());
                let mut cols = Vec::with_capacity(7 * rows.len());
                let mut vals = Vec::with_capacity(7 * rows.len());
                let mut boundary = Vec::with_capacity(rows.len());
                for i in rows {
                    scratch.clear();
                    for &f in &vertex_faces[offsets[i]..offsets[i + 1]] {
                        let face = faces[f];
                        let Some(k) = face.iter().position(|&v| v == i) else {
                            continue;
                        };
                        let (j, l) = (face[(k + 1) % 3], face[(k + 2) % 3]);
                        // Edge (i, j) is opposite corner k+2, edge (i, l) opposite corner k+1.
                        match weights[f] {
                            Some(w) => {
                                scratch.push((j, w[(k + 2) % 3], true));
                                scratch.push((l, w[(k + 1) % 3], true));
                            }
                            None => {
                                scratch.push((j, 0.0, false));
                                scratch.push((l, 0.0, false));
                            }
                        }
                    }
                    scratch.sort_unstable_by_key(|e| e.0);
                    let start = cols.len();
                    let mut diag = 0.0;
                    let mut has_pattern = false;
                    let mut diag_at = None;
                    let mut on_boundary = false;
                    let mut e = 0;
                    while e < scratch.len() {
                        let j = scratch[e].0;
                        let (mut w, mut count, mut pattern) = (0.0, 0, false);
                        while e < scratch.len() && scratch[e].0 == j {
                            w += scratch[e].1;
                            pattern |= scratch[e].2;
                            count += 1;
                            e += 1;
                        }
                        on_boundary |= count == 1;
                        if pattern {
                            if diag_at.is_none() && j > i {
                                diag_at = Some(cols.len());
                                cols.push(i);
                                vals.push(0.0);
                            }
                            cols.push(j);
                            vals.push(-w);
                            diag += w;
                            has_pattern = true;
                        }
                    }
                    if has_pattern {
                        match diag_at {
                            Some(d) => vals[d] = diag,
                            None => {
                                cols.push(i);
                                vals.push(diag);
                            }
                        }
                    }
                    lens.push(cols.len() - start);
                    boundary.push(on_boundary);
                }
                (lens, cols, vals, boundary)
            },
        )
        .collect();
    let nnz: usize = parts.iter().map(|p| p.1.len()).sum();
    let mut row_offsets = Vec::with_capacity(n + 1);
    row_offsets.push(0);
    let mut col_indices = Vec::with_capacity(nnz);
    let mut values = Vec::with_capacity(nnz);
    let mut boundary = Vec::with_capacity(n);
    for (lens, c, v, b) in parts {
        for l in lens {
            row_offsets.push(row_offsets.last().copied().unwrap_or(0) + l);
        }
        col_indices.extend_from_slice(&c);
        values.extend_from_slice(&v);
        boundary.extend_from_slice(&b);
    }
    (
        CotanStiffness {
            matrix: CsrMatrix {
                rows: n,
                cols: n,
                row_offsets,
                col_indices,
                values,
            },
            degenerate_faces,
        },
        boundary,
    )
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
