//! Vertex positions from filtered face normals (Sun, Rosin, Martin and Langbein 2007,
//! "Fast and effective feature-preserving mesh denoising"), the second half of each
//! denoising iteration.
//!
//! Each pass moves every free vertex towards the planes of its faces, each plane through
//! the face's current centroid `c_f` with the filtered normal `n_f`:
//!
//! `x_i ← x_i + 1/|F_i| · Σ_{f ∋ i} n_f (n_f · (c_f − x_i))`.
//!
//! This is a gradient step on `Σ_f Σ_{i ∈ f} (n_f · (x_i − c_f))²`, the energy that vanishes
//! when every face is orthogonal to its filtered normal; it moves vertices only along the
//! filtered normals, so the triangulation does not drift tangentially.
//!
//! The edge form ([`update_vertices_along_edges`]) fits the edges instead, each orthogonal to
//! the mean of the filtered *vertex* normals at its ends; the denoiser uses it after the
//! bilateral filter at heavy noise ([`super::plan_denoising`]).

use super::normals::FaceGeometry;
use crate::mesh::topology::Adjacency;
use crate::Vec3;
use rayon::prelude::*;

/// `passes` Jacobi passes of the update above on `positions` (in place). Vertices with
/// `held[v]` and vertices without faces are not moved. `geometry` and `next` are scratch
/// buffers (resized and reused).
#[allow(clippy::too_many_arguments)]
pub fn update_vertices(
    positions: &mut Vec<Vec3>,
    faces: &[[usize; 3]],
    vertex_faces: &Adjacency,
    normals: &[Vec3],
    held: &[bool],
    passes: usize,
    geometry: &mut FaceGeometry,
    next: &mut Vec<Vec3>,
) {
    for _ in 0..passes {
        geometry.update(positions, faces);
        let centroids = &geometry.centroids;
        jacobi_pass(positions, next, |v, current| {
            let (x, around) = (current[v], vertex_faces.of(v));
            (!held[v] && !around.is_empty()).then(|| {
                let pull = around.iter().fold(Vec3::zeros(), |s, &f| {
                    let n = normals[f];
                    s + n * n.dot(&(centroids[f] - x))
                });
                pull / around.len() as f64
            })
        });
    }
}

/// One Jacobi pass: every vertex `v` moves by `step(v, current)` computed from the current
/// positions (`None`: it stays), written through `next` and swapped into `positions`.
fn jacobi_pass(
    positions: &mut Vec<Vec3>,
    next: &mut Vec<Vec3>,
    step: impl Fn(usize, &[Vec3]) -> Option<Vec3> + Sync,
) {
    let current: &[Vec3] = positions;
    next.resize(current.len(), Vec3::zeros());
    next.par_iter_mut().enumerate().for_each(|(v, out)| {
        *out = step(v, current).map_or(current[v], |d| current[v] + d);
    });
    std::mem::swap(positions, next);
}

/// Unit vertex normals from filtered face normals: the normalised area-weighted mean of the
/// `normals` of the faces around each vertex (`areas` from the guide), into `out`. A vertex
/// whose faces cancel (or has none) gets a zero normal, so its edges pull only through the
/// other end's normal.
pub fn vertex_normals(
    vertex_faces: &Adjacency,
    normals: &[Vec3],
    areas: &[f64],
    out: &mut Vec<Vec3>,
) {
    out.resize(vertex_faces.len(), Vec3::zeros());
    out.par_iter_mut().enumerate().for_each(|(v, out)| {
        let sum = vertex_faces
            .of(v)
            .iter()
            .fold(Vec3::zeros(), |s, &f| s + normals[f] * areas[f]);
        let len = sum.norm();
        *out = if len > 0.0 { sum / len } else { Vec3::zeros() };
    });
}

/// `passes` Jacobi passes of the edge form of the vertex update on `positions` (in place):
///
/// `x_i ← x_i + 2/(3|N_i|) · Σ_{j ∈ N_i} m_ij (m_ij · (x_j − x_i))`, `m_ij = normalise(n_i + n_j)`,
///
/// a gradient step on `Σ_ij (m_ij · (x_j − x_i))²` with the filtered *vertex* normals `n`
/// ([`vertex_normals`]). A chord of a smooth surface is orthogonal to the mean of its end
/// normals up to third order (on a sphere exactly: `(x_i + x_j)·(x_j − x_i) = |x_j|² − |x_i|²
/// = 0`), so with exact normals any triangulation of a sphere is a fixed point, where the
/// face form, asked to make each face orthogonal to the smooth normal at its centroid,
/// moves it. With *filtered* normals the averaging to the vertices is one more ring of
/// smoothing: on the benchmark's clean curved meshes this form moves the surface further
/// than the face form (armadillo 0.083 against 0.066 ē RMS, rocker-arm 0.052 against 0.043,
/// at the settings of ±0.3 ē), and it removes
/// more noise, which is why the denoiser takes it at heavy noise only. The factor 2/3 is the
/// face form's: there each edge enters through its two faces with weight 1/3. Held vertices
/// and vertices without neighbours do not move.
pub fn update_vertices_along_edges(
    positions: &mut Vec<Vec3>,
    neighbours: &Adjacency,
    vertex_normals: &[Vec3],
    held: &[bool],
    passes: usize,
    next: &mut Vec<Vec3>,
) {
    for _ in 0..passes {
        jacobi_pass(positions, next, |i, current| {
            let (x, ring) = (current[i], neighbours.of(i));
            (!held[i] && !ring.is_empty()).then(|| {
                let ni = vertex_normals[i];
                let pull = ring.iter().fold(Vec3::zeros(), |s, &j| {
                    let m = ni + vertex_normals[j];
                    let len2 = m.norm_squared();
                    if len2 > 0.0 {
                        s + m * (m.dot(&(current[j] - x)) / len2)
                    } else {
                        s
                    }
                });
                pull * (2.0 / (3.0 * ring.len() as f64))
            })
        });
    }
}
