//! Mass matrices: lumped (barycentric) `m_i = Σ_{t∋i} area(t)/3` and consistent
//! `M_c = area/12·(1 + δ_ij)` per triangle.

use super::sparse::CsrMatrix;
use crate::TriMesh;

/// Lumped (barycentric) vertex masses; `∫ u_h = Σ m_i u_i` for piecewise-linear u_h.
/// Unreferenced vertices get mass 0.
pub fn lumped_mass(mesh: &TriMesh) -> Vec<f64> {
    let mut m = vec![0.0; mesh.num_vertices()];
    for (f, face) in mesh.faces.iter().enumerate() {
        let a = mesh.face_area(f) / 3.0;
        for &v in face {
            m[v] += a;
        }
    }
    m
}

/// Consistent (Galerkin) mass matrix: `∫ u_h v_h = vᵀ M_c u`.
pub fn consistent_mass(mesh: &TriMesh) -> CsrMatrix {
    let mut triplets = Vec::with_capacity(9 * mesh.num_faces());
    for (f, face) in mesh.faces.iter().enumerate() {
        let a = mesh.face_area(f);
        for &i in face {
            for &j in face {
                triplets.push((i, j, if i == j { a / 6.0 } else { a / 12.0 }));
            }
        }
    }
    CsrMatrix::from_triplets(mesh.num_vertices(), mesh.num_vertices(), &triplets)
}
