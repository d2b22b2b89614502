//! The classical cotan Willmore energy and its exact gradient.
//!
//! `W_cot(X) = ¼ Σ_i w_i m_i |(M⁻¹ S X)_i|² = ¼ Σ_i w_i |(S X)_i|² / m_i`, with `S` the cotan
//! stiffness matrix, `m_i` the lumped (barycentric) vertex masses and `w_i ∈ {0, 1}` the
//! vertices that enter the energy. On a closed mesh every referenced vertex enters; on an
//! open mesh only interior vertices do ([`CotanWillmore::new`]): at a boundary vertex
//! `(M⁻¹SX)_i` is not a mean curvature vector (it carries the boundary's co-normal), and the
//! flows of this crate hold boundary vertices anyway, so their positions still shape the
//! energy of their interior neighbours (the G¹ boundary condition of a hole patch).
//!
//! The gradient `∂W_cot/∂X` is exact (reverse mode): from `∂W/∂Y_i = ½ w_i Y_i / m_i` and
//! `∂W/∂m_i = −¼ w_i |Y_i|² / m_i²` back through `Y = S X`, the per-face half cotangents
//! (which define `S`) and the per-face areas (which define `m`).
//!
//! Zero-area faces (the test of [`crate::mesh::validate::is_zero_area`]) are left out of
//! both `S` and `m`, exactly as [`crate::operators::cotan_stiffness`] leaves them out of `S`:
//! their cotangents are undefined, so the energy never sees NaN or infinity from them. A
//! vertex whose faces are all zero-area has `m_i = 0` and `(SX)_i = 0`; it contributes 0.
//!
//! Evaluation is parallel and deterministic: per-face quantities (cotangents, areas, the
//! per-corner gradient terms) are computed in parallel over faces into buffers owned by
//! the energy, and per-vertex sums are gathered in parallel over each vertex's corners, so
//! there are no atomics, no per-thread accumulators and no per-face allocation, and the
//! result is bitwise the same for any number of threads.

use crate::mesh::validate::ZERO_AREA_RELATIVE;
use crate::mesh::Topology;
use crate::mesh::{
    all_finite,
    topology::{compact_faces, VertexStars},
};
use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;

/// Half cotangents of the three angles of triangle `(a, b, c)` (entry k belongs to the angle
/// at corner k, i.e. to the opposite edge `(k+1, k+2)`) and the triangle's area; `None` for
/// a zero-area triangle (same test as [`crate::mesh::validate::is_zero_area`]) or non-finite
/// coordinates.
#[inline]
pub fn face_cotangents_and_area(a: &Vec3, b: &Vec3, c: &Vec3) -> Option<([f64; 3], f64)> {
    let (ab, ac, bc) = (b - a, c - a, c - b);
    let normal = ab.cross(&ac);
    let twice_area = normal.norm();
    let longest = ab
        .norm_squared()
        .max(bc.norm_squared())
        .max(ac.norm_squared());
    // Written so that NaN counts as degenerate.
    let non_degenerate = twice_area > ZERO_AREA_RELATIVE * longest && twice_area.is_finite();
    if !non_degenerate {
        return None;
    }
    let d = [ab.dot(&ac), -ab.dot(&bc), ac.dot(&bc)];
    let s = 0.5 / twice_area;
    Some(([s * d[0], s * d[1], s * d[2]], 0.5 * twice_area))
}

/// Reverse mode through [`face_cotangents_and_area`]: given the adjoints `cot_bar[k]` of the
/// three half cotangents and `area_bar` of the area, the gradient with respect to the three
/// corners. The face must be non-degenerate.
#[inline]
pub fn face_cotangents_and_area_adjoint(
    x: &[Vec3; 3],
    cot_bar: [f64; 3],
    area_bar: f64,
) -> [Vec3; 3] {
    let normal = (x[1] - x[0]).cross(&(x[2] - x[0]));
    let e = normal.norm();
    let nh = normal / e;
    let mut grad = [Vec3::zeros(); 3];
    // Half cotangent k is ½ d_k / e with d_k = (x_{k+1} − x_k)·(x_{k+2} − x_k), e = |N| = 2A.
    let mut e_bar = 0.5 * area_bar;
    for k in 0..3 {
        let (p, q, r) = (x[k], x[(k + 1) % 3], x[(k + 2) % 3]);
        let (u, v) = (q - p, r - p);
        let d = u.dot(&v);
        let d_bar = cot_bar[k] * 0.5 / e;
        e_bar -= cot_bar[k] * 0.5 * d / (e * e);
        grad[k] -= (u + v) * d_bar;
        grad[(k + 1) % 3] += v * d_bar;
        grad[(k + 2) % 3] += u * d_bar;
    }
    // ∂e/∂x_k = n̂ × (x_{k+2} − x_{k+1}).
    for k in 0..3 {
        grad[k] += nh.cross(&(x[(k + 2) % 3] - x[(k + 1) % 3])) * e_bar;
    }
    grad
}

/// One face's corner gradients of an energy of `Y = S X` and the lumped masses: `y_bar` are
/// the adjoints of Y at the face's three corners, `w` its half cotangents and `area_bar` the
/// adjoint of its area. Y gets `w_k (x_q − x_r)` at q and the opposite at r for the edge
/// (q, r) opposite corner k, so the result is the adjoint through the cotangents and the
/// area ([`face_cotangents_and_area_adjoint`]) plus the direct term S·ȳ. The face must be
/// non-degenerate.
#[inline]
pub fn face_corner_gradient(
    p: &[Vec3; 3],
    w: &[f64; 3],
    y_bar: [Vec3; 3],
    area_bar: f64,
) -> [Vec3; 3] {
    let mut cot_bar = [0.0; 3];
    let mut direct = [Vec3::zeros(); 3];
    for k in 0..3 {
        let (q, r) = ((k + 1) % 3, (k + 2) % 3);
        let dz = y_bar[q] - y_bar[r];
        cot_bar[k] = dz.dot(&(p[q] - p[r]));
        direct[q] += dz * w[k];
        direct[r] -= dz * w[k];
    }
    let g = face_cotangents_and_area_adjoint(p, cot_bar, area_bar);
    [g[0] + direct[0], g[1] + direct[1], g[2] + direct[2]]
}

/// Every face's corner gradients ([`face_corner_gradient`]) into `corner_grad`, in
/// parallel, zero for a zero-area face; `adjoints(face)` gives the adjoints of Y at the
/// face's corners and of its area.
pub fn corner_gradients_into(
    x: &[Vec3],
    faces: &[[u32; 3]],
    face_cot: &[[f64; 3]],
    face_area: &[f64],
    corner_grad: &mut [[Vec3; 3]],
    adjoints: impl Fn(&[usize; 3]) -> ([Vec3; 3], f64) + Sync,
) {
    corner_grad
        .par_iter_mut()
        .enumerate()
        .for_each(|(f, grad)| {
            if face_area[f] == 0.0 {
                *grad = [Vec3::zeros(); 3];
                return;
            }
            let face = faces[f].map(|v| v as usize);
            let p = [x[face[0]], x[face[1]], x[face[2]]];
            let (y_bar, area_bar) = adjoints(&face);
            *grad = face_corner_gradient(&p, &face_cot[f], y_bar, area_bar);
        });
}

/// `Σ` of the corner gradients of vertex `i`'s corners (`stars.of(i)`, corner `c` = face
/// `c / 3`, slot `c % 3`).
#[inline]
pub fn gather_corners(stars: &VertexStars, corner_grad: &[[Vec3; 3]], i: usize) -> Vec3 {
    stars.of(i).iter().fold(Vec3::zeros(), |s, &c| {
        let c = c as usize;
        s + corner_grad[c / 3][c % 3]
    })
}

/// The sum of the areas of vertex `i`'s faces (three times its lumped mass) and
/// `Y_i = (S X)_i`, from the faces' half cotangents and areas (`face_cot`, `face_area`).
#[inline]
pub fn star_area_and_y(
    x: &[Vec3],
    faces: &[[u32; 3]],
    stars: &VertexStars,
    face_cot: &[[f64; 3]],
    face_area: &[f64],
    i: usize,
) -> (f64, Vec3) {
    let (mut area, mut y) = (0.0, Vec3::zeros());
    for &corner in stars.of(i) {
        let (f, k) = (corner as usize / 3, corner as usize % 3);
        let (next, prev) = ((k + 1) % 3, (k + 2) % 3);
        let face = &faces[f];
        let w = &face_cot[f];
        area += face_area[f];
        let (xn, xp) = (x[face[next] as usize], x[face[prev] as usize]);
        // Edge (i, next) is opposite corner prev; edge (i, prev) opposite next.
        y += (x[i] - xn) * w[prev] + (x[i] - xp) * w[next];
    }
    (area, y)
}

/// Half cotangents and areas of every face at positions `x`, in parallel, into the caller's
/// buffers (zeros for a degenerate face, which so drops out of S and the masses).
pub fn face_cotangents_and_areas(
    x: &[Vec3],
    faces: &[[u32; 3]],
    face_cot: &mut [[f64; 3]],
    face_area: &mut [f64],
) {
    face_cot
        .par_iter_mut()
        .zip(face_area.par_iter_mut())
        .zip(faces.par_iter())
        .for_each(|((cot, area), f)| {
            let [a, b, c] = f.map(|v| v as usize);
            match face_cotangents_and_area(&x[a], &x[b], &x[c]) {
                Some((w, a)) => {
                    *cot = w;
                    *area = a;
                }
                None => {
                    *cot = [0.0; 3];
                    *area = 0.0;
                }
            }
        });
}

/// Per-vertex quantities of one evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct VertexTerms {
    /// Lumped mass m_i.
    mass: f64,
    /// Y_i = (S X)_i.
    y: Vec3,
    /// ∂W/∂Y_i.
    y_bar: Vec3,
    /// ∂W/∂m_i.
    mass_bar: f64,
    /// The vertex's term of W.
    energy: f64,
}

/// The cotan Willmore energy of a fixed connectivity, with its evaluation buffers.
///
/// Build once per mesh, then evaluate at any positions with the same number of vertices:
/// [`CotanWillmore::value`] and [`CotanWillmore::value_and_gradient`] reuse the buffers and
/// do not allocate.
#[derive(Clone, Debug)]
pub struct CotanWillmore {
    /// The triangles, with 32-bit indices.
    faces: Vec<[u32; 3]>,
    /// Corners `3f + k` around each vertex.
    stars: VertexStars,
    enters: Vec<bool>,
    used: usize,
    face_cot: Vec<[f64; 3]>,
    face_area: Vec<f64>,
    corner_grad: Vec<[Vec3; 3]>,
    vertex: Vec<VertexTerms>,
}

impl CotanWillmore {
    /// The energy of `mesh`'s connectivity with the default vertex selection: every
    /// referenced vertex that is not on the boundary.
    pub fn new(mesh: &TriMesh, topology: &Topology) -> Result<Self> {
        let enters = default_energy_vertices(mesh, topology);
        Self::with_vertices(mesh, enters)
    }

    /// The energy with an explicit selection: vertex i enters when `enters[i]`.
    ///
    /// Errors ([`Error::BadInput`]) when `enters` has the wrong length or a face index is out
    /// of range.
    pub fn with_vertices(mesh: &TriMesh, enters: Vec<bool>) -> Result<Self> {
        let n = mesh.num_vertices();
        if enters.len() != n {
            return Err(Error::BadInput(format!(
                "cotan Willmore energy: {} vertex flags for {n} vertices",
                enters.len()
            )));
        }
        if let Some((f, _)) = mesh
            .faces
            .iter()
            .enumerate()
            .find(|(_, face)| face.iter().any(|&v| v >= n))
        {
            return Err(Error::BadInput(format!(
                "cotan Willmore energy: face {f} has a vertex index out of range ({n} vertices)"
            )));
        }
        let stars = VertexStars::build(n, &mesh.faces)?;
        let used = (0..n).filter(|&v| enters[v] && stars.is_used(v)).count();
        let nf = mesh.num_faces();
        Ok(CotanWillmore {
            faces: compact_faces(&mesh.faces)?,
            stars,
            enters,
            used,
            face_cot: vec![[0.0; 3]; nf],
            face_area: vec![0.0; nf],
            // Sized by the first gradient evaluation (a caller of `value` only, such as the
            // denoiser's acceptance test, never needs these 72 bytes per face).
            corner_grad: Vec::new(),
            vertex: vec![VertexTerms::default(); n],
        })
    }

    /// Number of vertices the energy is defined for.
    pub fn num_vertices(&self) -> usize {
        self.vertex.len()
    }

    /// Number of (referenced) vertices that enter the energy.
    pub fn vertices_used(&self) -> usize {
        self.used
    }

    /// Which vertices enter the energy.
    pub fn energy_vertices(&self) -> &[bool] {
        &self.enters
    }

    /// `W_cot` at positions `x`; NaN if a coordinate is not finite.
    ///
    /// # Panics
    /// If `x.len()` differs from the number of vertices.
    pub fn value(&mut self, x: &[Vec3]) -> f64 {
        assert_eq!(x.len(), self.vertex.len(), "one position per vertex");
        if !all_finite(x) {
            return f64::NAN;
        }
        self.forward(x, false)
    }

    /// `W_cot` at positions `x`, and its gradient written to `gradient` (every entry is
    /// overwritten; zero where the energy does not depend on a vertex). NaN (and an
    /// unspecified gradient) if a coordinate is not finite.
    ///
    /// # Panics
    /// If `x.len()` or `gradient.len()` differs from the number of vertices.
    pub fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64 {
        assert_eq!(x.len(), self.vertex.len(), "one position per vertex");
        assert_eq!(gradient.len(), self.vertex.len(), "one gradient per vertex");
        if !all_finite(x) {
            gradient.iter_mut().for_each(|g| *g = Vec3::zeros());
            return f64::NAN;
        }
        let energy = self.forward(x, true);
        if self.corner_grad.len() != self.faces.len() {
            self.corner_grad = vec![[Vec3::zeros(); 3]; self.faces.len()];
        }
        self.backward(x, gradient);
        energy
    }

    /// Forward pass: face cotangents and areas, vertex masses and Y = S X, the energy and
    /// (if `adjoints`) ∂W/∂Y and ∂W/∂m.
    fn forward(&mut self, x: &[Vec3], adjoints: bool) -> f64 {
        let faces = &self.faces;
        face_cotangents_and_areas(x, faces, &mut self.face_cot, &mut self.face_area);
        let (face_cot, face_area) = (&self.face_cot, &self.face_area);
        let (stars, enters) = (&self.stars, &self.enters);
        self.vertex.par_iter_mut().enumerate().for_each(|(i, t)| {
            let (area, y) = star_area_and_y(x, faces, stars, face_cot, face_area, i);
            let mass = area / 3.0;
            t.mass = mass;
            t.y = y;
            if enters[i] && mass > 0.0 {
                let y2 = y.norm_squared();
                t.energy = 0.25 * y2 / mass;
                if adjoints {
                    t.y_bar = y * (0.5 / mass);
                    t.mass_bar = -0.25 * y2 / (mass * mass);
                }
            } else {
                t.energy = 0.0;
                t.y_bar = Vec3::zeros();
                t.mass_bar = 0.0;
            }
        });
        // Sequential sum in vertex order: deterministic, and cheap next to the passes above.
        self.vertex.iter().map(|t| t.energy).sum()
    }

    /// Reverse pass after `forward(x, true)`: per-face corner gradients, then per-vertex
    /// gathers.
    fn backward(&mut self, x: &[Vec3], gradient: &mut [Vec3]) {
        let vertex = &self.vertex;
        corner_gradients_into(
            x,
            &self.faces,
            &self.face_cot,
            &self.face_area,
            &mut self.corner_grad,
            |face| {
                let t = [vertex[face[0]], vertex[face[1]], vertex[face[2]]];
                let y_bar = [t[0].y_bar, t[1].y_bar, t[2].y_bar];
                (y_bar, (t[0].mass_bar + t[1].mass_bar + t[2].mass_bar) / 3.0)
            },
        );
        let (stars, corner_grad) = (&self.stars, &self.corner_grad);
        gradient.par_iter_mut().enumerate().for_each(|(i, g)| {
            *g = gather_corners(stars, corner_grad, i);
        });
    }

    /// The lumped masses of the last evaluation (zeros before the first).
    pub fn last_masses(&self) -> Vec<f64> {
        self.vertex.iter().map(|t| t.mass).collect()
    }
}

/// The default vertices of the cotan energy: referenced and not on the boundary.
pub fn default_energy_vertices(mesh: &TriMesh, topology: &Topology) -> Vec<bool> {
    let used = mesh.referenced_vertices();
    (0..mesh.num_vertices())
        .map(|v| used[v] && !topology.is_boundary_vertex.get(v).copied().unwrap_or(false))
        .collect()
}

/// `W_cot` of a mesh with the default vertex selection (a convenience for one-off
/// evaluations; build a [`CotanWillmore`] to evaluate repeatedly).
pub fn cotan_willmore_energy(mesh: &TriMesh) -> Result<f64> {
    let topology = Topology::build(mesh);
    Ok(CotanWillmore::new(mesh, &topology)?.value(&mesh.positions))
}
