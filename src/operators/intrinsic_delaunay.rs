//! The intrinsic Delaunay cotan Laplacian (Bobenko & Springborn 2007; the edge-flip
//! algorithm of Fisher, Springborn, Bobenko & Schröder 2006).
//!
//! The cotan weights of a mesh with slivers are large and of both signs, so a discrete
//! Laplacian of the positions — the curvature a G² hole fill continues — is noisy wherever
//! the tessellation is. The same piecewise-flat surface has an *intrinsic* Delaunay
//! triangulation on the same vertices: flip every interior edge whose opposite angles sum
//! to more than π, with the new edge's length measured on the surface (the two triangles
//! unfolded into the plane), until none is left. Its cotan weights are all non-negative and
//! its Laplacian is that of the same surface, so on a flat region it still annihilates the
//! coordinates; on a mesh whose triangulation is already Delaunay it is the cotan Laplacian.
//! The vertices do not move: only the connectivity the operator reads changes.

use super::cotan::stiffness_from_face_weights;
use super::sparse::CsrMatrix;
use crate::mesh::topology::{vertex_corners, NONE};
use crate::TriMesh;

/// An intrinsic triangulation: faces on the mesh's vertices, each half-edge `3f + k` (from
/// corner k to corner k + 1 of face f) with its length and its twin (or [`NONE`]).
struct IntrinsicTriangulation {
    faces: Vec<[usize; 3]>,
    length: Vec<f64>,
    twin: Vec<usize>,
}

impl IntrinsicTriangulation {
    /// The mesh's own triangulation; twins from the vertices' corner lists, and only
    /// edges with exactly two oppositely oriented half-edges get one (non-manifold and
    /// inconsistent edges stay unflippable).
    fn of(mesh: &TriMesh) -> IntrinsicTriangulation {
        let faces = mesh.faces.clone();
        let tail = |h: usize| faces[h / 3][h % 3];
        let head = |h: usize| faces[h / 3][(h % 3 + 1) % 3];
        let length: Vec<f64> = (0..3 * faces.len())
            .map(|h| (mesh.positions[head(h)] - mesh.positions[tail(h)]).norm())
            .collect();
        // Half-edge 3f + k leaves the vertex of corner 3f + k.
        let (offsets, corners) = vertex_corners(mesh.num_vertices(), &faces);
        let leaving = |a: usize, b: usize| {
            corners[offsets[a]..offsets[a + 1]]
                .iter()
                .copied()
                .filter(move |&h| head(h) == b)
        };
        let mut twin = vec![NONE; 3 * faces.len()];
        for h in 0..twin.len() {
            let (a, b) = (tail(h), head(h));
            if a >= b || leaving(a, b).nth(1).is_some() {
                continue;
            }
            let mut back = leaving(b, a);
            if let (Some(t), None) = (back.next(), back.next()) {
                twin[h] = t;
                twin[t] = h;
            }
        }
        IntrinsicTriangulation {
            faces,
            length,
            twin,
        }
    }

    /// Area of face `f` from its edge lengths.
    fn area(&self, f: usize) -> f64 {
        triangle_area(
            self.length[3 * f],
            self.length[3 * f + 1],
            self.length[3 * f + 2],
        )
    }

    /// Half cotangents of face `f`'s angles in the layout of
    /// [`super::cotan::half_cotangents`] (entry k for the angle at corner k), from its
    /// lengths and `area`; `None` for a face without area, which the assembly leaves out.
    fn face_half_cotangents(&self, f: usize, area: f64) -> Option<[f64; 3]> {
        if area <= 0.0 {
            return None;
        }
        // The angle at corner m is opposite half-edge 3f + m + 1 (from corner m + 1 to m + 2).
        let l = |k: usize| self.length[3 * f + k % 3];
        let at = |m: usize| half_cot(l(m + 1), l(m + 2), l(m), area);
        Some([at(0), at(1), at(2)])
    }

    /// Half the cotangent of the angle opposite half-edge `h` in its face (0 for a
    /// degenerate face).
    fn half_cot_opposite(&self, h: usize) -> f64 {
        let f = h / 3;
        let (a, b, c) = (
            self.length[h],
            self.length[3 * f + (h + 1) % 3],
            self.length[3 * f + (h + 2) % 3],
        );
        let area = triangle_area(a, b, c);
        if area > 0.0 {
            half_cot(a, b, c, area)
        } else {
            0.0
        }
    }

    /// Whether the edge of `h` violates the Delaunay condition (its two opposite angles
    /// sum to more than π, by more than rounding).
    fn is_flippable(&self, h: usize) -> bool {
        let t = self.twin[h];
        t != NONE && self.half_cot_opposite(h) + self.half_cot_opposite(t) < -1e-12
    }

    /// Flip the edge of `h`: faces (i, j, k) and (j, i, l) become (i, l, k) and (l, j, k),
    /// the new edge (k, l) as long as the two triangles unfolded into the plane say.
    /// Returns the four outer half-edges, whose edges may now need flipping.
    fn flip(&mut self, h: usize) -> [usize; 4] {
        let t = self.twin[h];
        let (f, g) = (h / 3, t / 3);
        let (hk, tm) = (h % 3, t % 3);
        let (i, j, k) = (
            self.faces[f][hk],
            self.faces[f][(hk + 1) % 3],
            self.faces[f][(hk + 2) % 3],
        );
        let l = self.faces[g][(tm + 2) % 3];
        let (jk, ki) = (3 * f + (hk + 1) % 3, 3 * f + (hk + 2) % 3);
        let (il, lj) = (3 * g + (tm + 1) % 3, 3 * g + (tm + 2) % 3);
        let (l_ij, l_jk, l_ki, l_il, l_lj) = (
            self.length[h],
            self.length[jk],
            self.length[ki],
            self.length[il],
            self.length[lj],
        );
        let (t_jk, t_ki, t_il, t_lj) = (self.twin[jk], self.twin[ki], self.twin[il], self.twin[lj]);
        // The angle at i of the unfolded quad: its two triangles' angles there.
        let angle_at_i = corner_angle(l_ij, l_ki, l_jk) + corner_angle(l_ij, l_il, l_lj);
        let l_kl = (l_ki * l_ki + l_il * l_il - 2.0 * l_ki * l_il * angle_at_i.cos())
            .max(0.0)
            .sqrt();
        self.faces[f] = [i, l, k];
        self.faces[g] = [l, j, k];
        let set = |tri: &mut Self, h: usize, length: f64, twin: usize| {
            tri.length[h] = length;
            tri.twin[h] = twin;
            if twin != NONE {
                tri.twin[twin] = h;
            }
        };
        set(self, 3 * f, l_il, t_il);
        set(self, 3 * f + 2, l_ki, t_ki);
        set(self, 3 * g, l_lj, t_lj);
        set(self, 3 * g + 1, l_jk, t_jk);
        self.length[3 * f + 1] = l_kl;
        self.length[3 * g + 2] = l_kl;
        self.twin[3 * f + 1] = 3 * g + 2;
        self.twin[3 * g + 2] = 3 * f + 1;
        [3 * f, 3 * f + 2, 3 * g, 3 * g + 1]
    }

    /// Flip until every edge is Delaunay (each flip lowers the Dirichlet energy of every
    /// function, so the loop ends; capped at a generous multiple of the edge count).
    fn make_delaunay(&mut self) {
        let mut queue: Vec<usize> = (0..self.twin.len())
            .filter(|&h| self.twin[h] != NONE && h < self.twin[h])
            .collect();
        let mut queued = vec![false; self.twin.len()];
        queue.iter().for_each(|&h| queued[h] = true);
        let mut budget = 50 * self.twin.len() + 100;
        while let Some(h) = queue.pop() {
            queued[h] = false;
            if budget == 0 {
                break;
            }
            if !self.is_flippable(h) {
                continue;
            }
            budget -= 1;
            for outer in self.flip(h) {
                let t = self.twin[outer];
                let key = if t != NONE { outer.min(t) } else { outer };
                if t != NONE && !queued[key] {
                    queued[key] = true;
                    queue.push(key);
                }
            }
        }
    }
}

/// Half the cotangent of the angle opposite side `a` of a triangle with sides `a`, `b`, `c`
/// and area `area` > 0: `(b² + c² − a²) / 8A`.
fn half_cot(a: f64, b: f64, c: f64, area: f64) -> f64 {
    (b * b + c * c - a * a) / (8.0 * area)
}

/// The angle between sides `b` and `c` of a triangle whose third side is `a`.
fn corner_angle(b: f64, c: f64, a: f64) -> f64 {
    if b > 0.0 && c > 0.0 {
        ((b * b + c * c - a * a) / (2.0 * b * c))
            .clamp(-1.0, 1.0)
            .acos()
    } else {
        0.0
    }
}

/// Heron's formula in its stable form (sides sorted), 0 for a degenerate triangle.
fn triangle_area(a: f64, b: f64, c: f64) -> f64 {
    let mut s = [a, b, c];
    s.sort_unstable_by(|x, y| y.total_cmp(x));
    let [a, b, c] = s;
    let q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    0.25 * q.max(0.0).sqrt()
}

/// The cotan stiffness matrix S (positive semi-definite: `S_ij = −½(cot α + cot β)`,
/// `S_ii = −Σ_j S_ij`) and the lumped (barycentric) vertex areas of the intrinsic Delaunay
/// triangulation of `mesh`. Face indices must be in range.
pub fn intrinsic_delaunay_laplacian(mesh: &TriMesh) -> (CsrMatrix, Vec<f64>) {
    let n = mesh.num_vertices();
    let mut tri = IntrinsicTriangulation::of(mesh);
    tri.make_delaunay();
    let mut mass = vec![0.0; n];
    let weights: Vec<Option<[f64; 3]>> = (0..tri.faces.len())
        .map(|f| {
            let area = tri.area(f);
            for &v in &tri.faces[f] {
                mass[v] += area / 3.0;
            }
            tri.face_half_cotangents(f, area)
        })
        .collect();
    (stiffness_from_face_weights(n, &tri.faces, &weights).0, mass)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    /// An n × n unit grid in the plane z = 0, each square split along a diagonal chosen by
    /// `along`, with its interior vertices.
    fn grid(n: usize, along: impl Fn(usize, usize) -> bool) -> (TriMesh, Vec<usize>) {
        let id = |i: usize, j: usize| i * (n + 1) + j;
        let mut positions = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                // A sheared grid: the squares' two diagonals have different lengths, so
                // only one split of each is Delaunay.
                positions.push(Vec3::new(j as f64 + 0.4 * i as f64, i as f64, 0.0));
            }
        }
        let mut faces = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j));
                if along(i, j) {
                    faces.extend([[a, b, c], [a, c, d]]);
                } else {
                    faces.extend([[a, b, d], [b, c, d]]);
                }
            }
        }
        let interior = (1..n).flat_map(|i| (1..n).map(move |j| id(i, j))).collect();
        (TriMesh { positions, faces }, interior)
    }

    fn off_diagonal_max(s: &CsrMatrix) -> f64 {
        (0..s.rows)
            .flat_map(|i| {
                let (cols, vals) = s.row(i);
                cols.iter()
                    .zip(vals)
                    .filter(move |(&j, _)| j != i)
                    .map(|(_, &v)| v)
                    .collect::<Vec<_>>()
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    #[test]
    fn a_non_delaunay_grid_gets_non_negative_weights_and_keeps_linear_precision() {
        // Every square split along its long diagonal: obtuse pairs, negative cotan weights.
        let (mesh, interior) = grid(6, |_, _| true);
        let cotan = crate::operators::cotan_stiffness(&mesh).matrix;
        assert!(
            off_diagonal_max(&cotan) > 0.1,
            "the cotan weights are not all positive"
        );
        let (s, mass) = intrinsic_delaunay_laplacian(&mesh);
        assert!(off_diagonal_max(&s) <= 1e-12, "{}", off_diagonal_max(&s));
        // Linear functions are harmonic at interior vertices, and the areas add up.
        for &v in &interior {
            let (cols, vals) = s.row(v);
            for c in 0..2 {
                let sx: f64 = cols
                    .iter()
                    .zip(vals)
                    .map(|(&j, &w)| w * mesh.positions[j][c])
                    .sum();
                assert!(sx.abs() < 1e-9, "vertex {v}: (S x)_{c} = {sx}");
            }
        }
        assert!((mass.iter().sum::<f64>() - mesh.area()).abs() < 1e-9);
    }

    #[test]
    fn a_delaunay_mesh_keeps_its_cotan_laplacian() {
        // Split along the short diagonals: already Delaunay, so nothing flips.
        let (mesh, _) = grid(5, |_, _| false);
        let cotan = crate::operators::cotan_stiffness(&mesh).matrix;
        let (s, _) = intrinsic_delaunay_laplacian(&mesh);
        for i in 0..s.rows {
            let (cols, vals) = s.row(i);
            let (cols_c, vals_c) = cotan.row(i);
            assert_eq!(cols, cols_c);
            for (a, b) in vals.iter().zip(vals_c) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn heron_is_exact_on_a_right_triangle_and_zero_when_flat() {
        assert!((triangle_area(3.0, 4.0, 5.0) - 6.0).abs() < 1e-12);
        assert_eq!(triangle_area(1.0, 2.0, 3.0), 0.0);
    }

    #[test]
    fn a_flip_keeps_the_quad_and_measures_the_other_diagonal() {
        // The unit square split along (0, 2) flips to (1, 3), of length √2.
        let mesh = TriMesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            faces: vec![[0, 1, 2], [0, 2, 3]],
        };
        let mut tri = IntrinsicTriangulation::of(&mesh);
        let h = (0..6).find(|&h| tri.twin[h] != NONE).unwrap();
        tri.flip(h);
        let mut corners: Vec<usize> = tri.faces.iter().flatten().copied().collect();
        corners.sort_unstable();
        assert_eq!(corners, vec![0, 1, 1, 2, 3, 3]);
        let diagonal = (0..6).find(|&h| tri.twin[h] != NONE).unwrap();
        assert!((tri.length[diagonal] - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(tri.twin[tri.twin[diagonal]], diagonal);
    }
}
