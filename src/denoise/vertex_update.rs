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
        let current: &[Vec3] = positions;
        next.resize(current.len(), Vec3::zeros());
        next.par_iter_mut().enumerate().for_each(|(v, out)| {
            let x = current[v];
            let around = vertex_faces.of(v);
            if held[v] || around.is_empty() {
                *out = x;
                return;
            }
            let pull = around.iter().fold(Vec3::zeros(), |s, &f| {
                let n = normals[f];
                s + n * n.dot(&(centroids[f] - x))
            });
            *out = x + pull / around.len() as f64;
        });
        std::mem::swap(positions, next);
    }
}
