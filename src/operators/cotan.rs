//! The cotan stiffness matrix S: `∫ ∇u_h·∇v_h = vᵀ S u` for piecewise-linear functions.
//! For an interior edge ij with opposite angles α, β: `S_ij = −½(cot α + cot β)`,
//! `S_ii = −Σ_{j≠i} S_ij`.

use super::sparse::CsrMatrix;
use crate::mesh::validate::is_zero_area;
use crate::{TriMesh, Vec3};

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
