//! The linear system of one implicit step, `(M + τB) Δ = r`, on the free vertices.
//!
//! `B = ½ S W M⁻¹ S` is the Hessian of the frozen-operator bending energy
//! `¼ Σ_i w_i |(SX)_i|² / m_i` (the cotan Willmore energy with S and M held fixed), with
//! `W = diag(w)` the vertices that enter the energy: symmetric positive semi-definite, so
//! `M + τB` is symmetric positive definite (M is diagonal with positive masses on the free
//! vertices). Both S and M are recomputed at the current positions before every step; the
//! sparsity pattern (the 2-ring of each free vertex, restricted to free vertices, explicit
//! zeros kept) depends only on the connectivity and the held vertices, so the sparse
//! Cholesky's symbolic analysis is done once per flow.
//!
//! The matrix is stored as the upper triangle of a column-compressed matrix over the free
//! vertices (free index order = vertex order), the layout faer's Cholesky takes.

use crate::energy::cotan_willmore::face_cotangents_and_area;
use crate::mesh::topology::vertex_corners;
use crate::Vec3;
use rayon::prelude::*;

/// Marks a held vertex in the free-index map.
pub(crate) const HELD: usize = usize::MAX;

/// Connectivity-derived patterns and the per-step values of S, M and `M + τB`.
#[derive(Clone, Debug)]
pub(crate) struct BendingSystem {
    pub faces: Vec<[usize; 3]>,
    star_offsets: Vec<usize>,
    star: Vec<usize>,
    enters: Vec<bool>,
    /// S over all vertices (CSR; each row: the vertex and its one-ring, sorted).
    s_offsets: Vec<usize>,
    s_cols: Vec<usize>,
    s_vals: Vec<f64>,
    mass: Vec<f64>,
    face_cot: Vec<[f64; 3]>,
    face_area: Vec<f64>,
    /// Free vertices in order, and the free index of each vertex (or [`HELD`]).
    pub free: Vec<usize>,
    pub free_index: Vec<usize>,
    /// Upper triangle of `M + τB` on the free vertices (CSC).
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub values: Vec<f64>,
    scratch: Vec<Vec3>,
}

impl BendingSystem {
    /// Patterns for `faces` on `n` vertices; `held[v]` removes v from the system, `enters[v]`
    /// says whether v's bending term is in B. Face indices must be in range.
    pub fn new(n: usize, faces: &[[usize; 3]], held: &[bool], enters: &[bool]) -> Self {
        let (star_offsets, star) = vertex_corners(n, faces);
        // S pattern: the vertex and its one-ring.
        let mut s_offsets = vec![0usize; n + 1];
        let mut s_cols = Vec::with_capacity(7 * n);
        let mut row: Vec<usize> = Vec::with_capacity(32);
        for i in 0..n {
            row.clear();
            row.push(i);
            for &c in &star[star_offsets[i]..star_offsets[i + 1]] {
                let f = &faces[c / 3];
                row.push(f[(c % 3 + 1) % 3]);
                row.push(f[(c % 3 + 2) % 3]);
            }
            row.sort_unstable();
            row.dedup();
            s_cols.extend_from_slice(&row);
            s_offsets[i + 1] = s_cols.len();
        }
        let mut free = Vec::new();
        let mut free_index = vec![HELD; n];
        for v in 0..n {
            if !held[v] {
                free_index[v] = free.len();
                free.push(v);
            }
        }
        // Pattern of M + τB: for free a, every free b ≤ a reachable as a → i → b with i
        // entering the energy; plus the diagonal.
        let mut col_ptr = Vec::with_capacity(free.len() + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(10 * free.len());
        for (a, &va) in free.iter().enumerate() {
            row.clear();
            row.push(a);
            for &i in &s_cols[s_offsets[va]..s_offsets[va + 1]] {
                if !enters[i] {
                    continue;
                }
                for &j in &s_cols[s_offsets[i]..s_offsets[i + 1]] {
                    let b = free_index[j];
                    if b != HELD && b <= a {
                        row.push(b);
                    }
                }
            }
            row.sort_unstable();
            row.dedup();
            row_idx.extend_from_slice(&row);
            col_ptr.push(row_idx.len());
        }
        let nnz_s = s_cols.len();
        let nnz_a = row_idx.len();
        BendingSystem {
            faces: faces.to_vec(),
            star_offsets,
            star,
            enters: enters.to_vec(),
            s_offsets,
            s_cols,
            s_vals: vec![0.0; nnz_s],
            mass: vec![0.0; n],
            face_cot: vec![[0.0; 3]; faces.len()],
            face_area: vec![0.0; faces.len()],
            free,
            free_index,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz_a],
            scratch: vec![Vec3::zeros(); n],
        }
    }

    /// Number of free vertices (the system's dimension).
    pub fn dim(&self) -> usize {
        self.free.len()
    }

    /// Recompute the cotan matrix S and the lumped masses at positions `x` (zero-area faces
    /// left out, as in the energy).
    pub fn update(&mut self, x: &[Vec3]) {
        let faces = &self.faces;
        self.face_cot
            .par_iter_mut()
            .zip(self.face_area.par_iter_mut())
            .zip(faces.par_iter())
            .for_each(|((cot, area), f)| {
                (*cot, *area) = face_cotangents_and_area(&x[f[0]], &x[f[1]], &x[f[2]])
                    .unwrap_or(([0.0; 3], 0.0));
            });
        let (face_cot, face_area) = (&self.face_cot, &self.face_area);
        let (offsets, star, s_cols) = (&self.star_offsets, &self.star, &self.s_cols);
        let s_offsets = &self.s_offsets;
        let n = self.mass.len();
        crate::util::par_segments(s_offsets, 0, n, &mut self.s_vals, &|i, vals| {
            let cols = &s_cols[s_offsets[i]..s_offsets[i + 1]];
            vals.iter_mut().for_each(|v| *v = 0.0);
            for &c in &star[offsets[i]..offsets[i + 1]] {
                let (f, k) = (c / 3, c % 3);
                let face = &faces[f];
                let w = &face_cot[f];
                let (next, prev) = (face[(k + 1) % 3], face[(k + 2) % 3]);
                let (w_next_edge, w_prev_edge) = (w[(k + 2) % 3], w[(k + 1) % 3]);
                if let Ok(p) = cols.binary_search(&next) {
                    vals[p] -= w_next_edge;
                }
                if let Ok(p) = cols.binary_search(&prev) {
                    vals[p] -= w_prev_edge;
                }
                if let Ok(p) = cols.binary_search(&i) {
                    vals[p] += w_next_edge + w_prev_edge;
                }
            }
        });
        self.mass.par_iter_mut().enumerate().for_each(|(i, m)| {
            *m = star[offsets[i]..offsets[i + 1]]
                .iter()
                .map(|&c| face_area[c / 3])
                .sum::<f64>()
                / 3.0;
        });
    }

    /// Fill the values of `M + τB` (after [`BendingSystem::update`]); with a per-vertex
    /// `time_scale` σ, of `diag(1/σ) M + τB`.
    pub fn assemble(&mut self, tau: f64, time_scale: Option<&[f64]>) {
        let (s_offsets, s_cols, s_vals) = (&self.s_offsets, &self.s_cols, &self.s_vals);
        let (mass, enters, free, free_index) =
            (&self.mass, &self.enters, &self.free, &self.free_index);
        let (col_ptr, row_idx) = (&self.col_ptr, &self.row_idx);
        crate::util::par_segments(col_ptr, 0, free.len(), &mut self.values, &|a, vals| {
            let rows = &row_idx[col_ptr[a]..col_ptr[a + 1]];
            vals.iter_mut().for_each(|v| *v = 0.0);
            let va = free[a];
            // The diagonal is the last entry of the (upper-triangle) column.
            // A time scale σ (constant on each connected component) runs the vertex's
            // component at σ times the flow time: (M/σ + τB) Δ = −τ g, i.e. (M + τσB) Δ = −τσg,
            // still symmetric because B has no entry between components.
            if let Some(d) = vals.last_mut() {
                *d = time_scale.map_or(mass[va], |sigma| mass[va] / sigma[va]);
            }
            let (ri, rv) = (
                &s_cols[s_offsets[va]..s_offsets[va + 1]],
                &s_vals[s_offsets[va]..s_offsets[va + 1]],
            );
            for (&i, &s_ai) in ri.iter().zip(rv) {
                if !enters[i] || mass[i] <= 0.0 || s_ai == 0.0 {
                    continue;
                }
                let c = 0.5 * tau * s_ai / mass[i];
                let (rj, vj) = (
                    &s_cols[s_offsets[i]..s_offsets[i + 1]],
                    &s_vals[s_offsets[i]..s_offsets[i + 1]],
                );
                for (&j, &s_ij) in rj.iter().zip(vj) {
                    let b = free_index[j];
                    if b == HELD || b > a {
                        continue;
                    }
                    if let Ok(p) = rows.binary_search(&b) {
                        vals[p] += c * s_ij;
                    }
                }
            }
        });
    }

    /// `out = B x = ½ S W M⁻¹ S x` over all vertices (after [`BendingSystem::update`]): the
    /// gradient of the frozen-operator bending energy, the right-hand side of the linear
    /// bi-Laplacian step.
    pub fn bending_gradient(&mut self, x: &[Vec3], out: &mut [Vec3]) {
        let mut z = std::mem::take(&mut self.scratch);
        self.weighted_inverse_mass_s(x, &mut z);
        out.par_iter_mut()
            .enumerate()
            .for_each(|(i, o)| *o = self.s_row_times(i, &z) * 0.5);
        self.scratch = z;
    }
}

impl BendingSystem {
    /// `out = (diag(1/σ) M + τB) x` on the free vertices, without the assembled matrix
    /// (after [`BendingSystem::update`]): `x` and `out` hold three columns (the coordinates)
    /// of one entry per free vertex, column-major like the direct solver's right-hand side;
    /// `full` and `z` are scratch buffers of one entry per vertex. Two products with the
    /// one-ring matrix S instead of one with the two-ring `M + τB`: what the iterative
    /// solver applies.
    pub fn apply(
        &self,
        tau: f64,
        time_scale: Option<&[f64]>,
        x: &[f64],
        full: &mut [Vec3],
        z: &mut [Vec3],
        out: &mut [f64],
    ) {
        let (mass, free, free_index) = (&self.mass, &self.free, &self.free_index);
        let nf = free.len();
        full.par_iter_mut().enumerate().for_each(|(v, f)| {
            let a = free_index[v];
            *f = if a == HELD {
                Vec3::zeros()
            } else {
                Vec3::new(x[a], x[nf + a], x[2 * nf + a])
            };
        });
        self.weighted_inverse_mass_s(full, z);
        let z = &*z;
        let (ox, rest) = out.split_at_mut(nf);
        let (oy, oz) = rest.split_at_mut(nf);
        (ox, oy, oz)
            .into_par_iter()
            .enumerate()
            .for_each(|(a, (ox, oy, oz))| {
                let va = free[a];
                let sz = self.s_row_times(va, z) * (0.5 * tau);
                let m = time_scale.map_or(mass[va], |sigma| mass[va] / sigma[va]);
                *ox = x[a] * m + sz.x;
                *oy = x[nf + a] * m + sz.y;
                *oz = x[2 * nf + a] * m + sz.z;
            });
    }

    /// `(S u)_i`, row i of the one-ring matrix S times per-vertex vectors `u`.
    #[inline]
    fn s_row_times(&self, i: usize, u: &[Vec3]) -> Vec3 {
        let r = self.s_offsets[i]..self.s_offsets[i + 1];
        self.s_cols[r.clone()]
            .iter()
            .zip(&self.s_vals[r])
            .fold(Vec3::zeros(), |s, (&j, &v)| s + u[j] * v)
    }

    /// `z = W M⁻¹ S x` over all vertices: zero where a vertex does not enter the energy or
    /// has no mass (the inner product of `B = ½ S W M⁻¹ S`).
    fn weighted_inverse_mass_s(&self, x: &[Vec3], z: &mut [Vec3]) {
        let (mass, enters) = (&self.mass, &self.enters);
        z.par_iter_mut().enumerate().for_each(|(i, zi)| {
            *zi = if enters[i] && mass[i] > 0.0 {
                self.s_row_times(i, x) / mass[i]
            } else {
                Vec3::zeros()
            };
        });
    }

    /// The diagonal of `diag(1/σ) M + τB` on the free vertices (after
    /// [`BendingSystem::update`]), into `out`: `m_a/σ_a + ½τ Σ_i w_i S_ai² / m_i`, the Jacobi
    /// preconditioner of the iterative solver.
    pub fn diagonal(&self, tau: f64, time_scale: Option<&[f64]>, out: &mut [f64]) {
        let (s_offsets, s_cols, s_vals) = (&self.s_offsets, &self.s_cols, &self.s_vals);
        let (mass, enters, free) = (&self.mass, &self.enters, &self.free);
        out.par_iter_mut().enumerate().for_each(|(a, d)| {
            let va = free[a];
            let r = s_offsets[va]..s_offsets[va + 1];
            let bending: f64 = s_cols[r.clone()]
                .iter()
                .zip(&s_vals[r])
                .filter(|&(&i, _)| enters[i] && mass[i] > 0.0)
                .map(|(&i, &v)| v * v / mass[i])
                .sum();
            let m = time_scale.map_or(mass[va], |sigma| mass[va] / sigma[va]);
            *d = m + 0.5 * tau * bending;
        });
    }
}

/// Lumped masses `m_i = Σ area/3` over the faces of vertex i at positions `x`, zero-area
/// faces left out as in [`BendingSystem::update`] (without building the cotan pattern).
pub fn lumped_masses(x: &[Vec3], faces: &[[usize; 3]]) -> Vec<f64> {
    let mut mass = vec![0.0; x.len()];
    for f in faces {
        if let Some((_, area)) = face_cotangents_and_area(&x[f[0]], &x[f[1]], &x[f[2]]) {
            for &v in f {
                mass[v] += area / 3.0;
            }
        }
    }
    mass
}
