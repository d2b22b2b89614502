//! Which vertices lie on the mesh boundary, and which are used by a face, computed from the
//! faces alone (cheaper than a full [`crate::mesh::Topology`] when only these are needed).

use crate::TriMesh;
use rayon::prelude::*;

/// True for every vertex on a boundary edge (an edge with exactly one face), the same rule
/// as [`crate::mesh::Topology::is_boundary_vertex`]. Face indices must be in range.
pub fn boundary_vertices(mesh: &TriMesh) -> Vec<bool> {
    let mut keys: Vec<u128> = mesh
        .faces
        .par_iter()
        .flat_map_iter(|f| {
            (0..3).map(move |k| {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                ((lo as u128) << 64) | hi as u128
            })
        })
        .collect();
    keys.par_sort_unstable();
    let mut boundary = vec![false; mesh.num_vertices()];
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j] == keys[i] {
            j += 1;
        }
        if j - i == 1 {
            boundary[(keys[i] >> 64) as usize] = true;
            boundary[(keys[i] as u64) as usize] = true;
        }
        i = j;
    }
    boundary
}
