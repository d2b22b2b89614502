//! r-local extrinsic hat functions (paper eqs. 20–21) and the matrix Φ they define.
//!
//! For vertex i and radius r, the unnormalised hat takes the values
//!
//! ```text
//! K_ij = φ̃_i(v_j) = max(0, 1 − d_ij / r),      d_ij = |x_j − x_i|,
//! ```
//!
//! and is normalised in L¹ with the lumped mass m (so `∫ φ_i = 1` for the piecewise-linear
//! interpolant):
//!
//! ```text
//! D_i = Σ_k m_k K_ik,        Φ_ij = K_ij / D_i.
//! ```
//!
//! K is symmetric (one radius for all hats), so `Φ = D⁻¹K` and `Φᵀ u = K (D⁻¹ u)`: both Φ and
//! its transpose are applied with the same radius queries, without storing anything. A
//! query is answered by a uniform grid ([`PointGrid`]) and every whole-mesh pass runs its
//! rows in parallel with no per-row allocation. Where a flow reuses Φ many times it can
//! store it instead ([`HatOperator::to_csr`]).
//!
//! # Pieces for the exact gradient
//!
//! [`HatOperator::neighbourhoods`] lists, for every vertex i, the j with `d_ij < r` and their
//! distances; [`HatOperator::normalisers`] holds `D_i`. With `Y = S X` and `𝐇 = −Φ Y`,
//! for `0 < d_ij < r`:
//!
//! ```text
//! ∂K_ij/∂x_j = −(x_j − x_i) / (r d_ij) = −∂K_ij/∂x_i,     ∂K_ij/∂r = d_ij / r²,
//! ∂D_i = Σ_k (∂m_k K_ik + m_k ∂K_ik),      ∂Φ_ij = (∂K_ij − Φ_ij ∂D_i) / D_i,
//! ```
//!
//! where `m_k = Σ_{t∋k} area(t)/3` depends on the positions through the triangle areas. K is
//! not differentiable where `d_ij = r` exactly (the hat's kink); elsewhere W_h is smooth.
//!
//! # Boundaries
//!
//! `⟨Δ_h u | φ⟩ = −φᵀ S u` holds only for φ vanishing on the boundary, so a hat is usable
//! only when its support holds no boundary vertex: [`HatNormalisers::touches_boundary`].

use super::grid::{HatKernel, PointGrid, RadialKernel, NOT_IN_GRID};
use super::sparse::CsrMatrix;
use crate::{Error, Result, Vec3};
use rayon::prelude::*;
use std::sync::OnceLock;

/// Per-vertex results of the normalisation pass.
#[derive(Clone, Debug, Default)]
pub struct HatNormalisers {
    /// `D_i = Σ_k m_k φ̃_i(v_k)`: the L¹ norm of the unnormalised hat at vertex i (0 for a
    /// vertex outside the grid, e.g. one no face uses).
    pub normalisers: Vec<f64>,
    /// True when the hat's support (the vertices with `d_ij < r`) holds a boundary vertex.
    pub touches_boundary: Vec<bool>,
    /// Number of vertices with `φ̃_i(v_j) > 0`, i itself included.
    pub neighbour_counts: Vec<u32>,
}

impl HatNormalisers {
    /// Mean of [`HatNormalisers::neighbour_counts`] over the vertices in the grid.
    pub fn mean_neighbours(&self) -> f64 {
        mean_of_nonzero(&self.neighbour_counts)
    }
}

/// Mean of the non-zero counts (0 when there is none): the mean support size over the
/// vertices that have a support.
pub fn mean_of_nonzero(counts: &[u32]) -> f64 {
    let (sum, n) = counts
        .iter()
        .filter(|&&c| c > 0)
        .fold((0u64, 0u64), |(s, n), &c| (s + c as u64, n + 1));
    if n == 0 {
        0.0
    } else {
        sum as f64 / n as f64
    }
}

/// The hat's neighbour lists with distances: the sparsity pattern of Φ in CSR layout.
#[derive(Clone, Debug, Default)]
pub struct HatNeighbourhoods {
    /// Row i occupies `offsets[i]..offsets[i + 1]` of `neighbours` and `distances`.
    pub offsets: Vec<usize>,
    /// The j with `d_ij < r` (and a positive hat value), ascending within each row; i itself
    /// is among them (`d_ii = 0`).
    pub neighbours: Vec<usize>,
    /// `d_ij = |x_j − x_i|`.
    pub distances: Vec<f64>,
}

impl HatNeighbourhoods {
    /// Neighbours and distances of row i.
    pub fn row(&self, i: usize) -> (&[usize], &[f64]) {
        let r = self.offsets[i]..self.offsets[i + 1];
        (&self.neighbours[r.clone()], &self.distances[r])
    }
}

/// A hat value at an arbitrary centre (not necessarily a vertex): `⟨u | φ_c⟩`.
#[derive(Clone, Copy, Debug)]
pub struct HatSample {
    /// `Σ_j φ̃_c(v_j) u_j / Σ_k m_k φ̃_c(v_k)` (zero when the normaliser is 0).
    pub value: Vec3,
    /// `Σ_k m_k φ̃_c(v_k)`.
    pub normaliser: f64,
    /// True when a boundary vertex is within r of the centre.
    pub touches_boundary: bool,
    /// Number of vertices with a positive hat value.
    pub neighbours: u32,
}

/// The hat functions of one radius on one mesh: Φ, applied without storing it.
#[derive(Debug)]
pub struct HatOperator {
    radius: f64,
    kernel: HatKernel,
    grid: PointGrid,
    num_vertices: usize,
    mass_slots: Vec<f64>,
    /// Per slot: a boundary vertex lies within r.
    touches_slots: Vec<bool>,
    /// Per slot: the vertex is a boundary vertex.
    is_boundary_slot: Vec<bool>,
    normalisers: OnceLock<HatNormalisers>,
}

impl HatOperator {
    /// Hats of radius `radius` over the vertices with `include[v]` (normally: used by a
    /// face), with lumped masses `mass` and boundary flags `boundary` (one per vertex).
    ///
    /// Errors on a non-positive or non-finite radius, non-finite positions or masses, and
    /// mismatched lengths.
    pub fn new(
        positions: &[Vec3],
        mass: &[f64],
        boundary: &[bool],
        include: &[bool],
        radius: f64,
    ) -> Result<Self> {
        let n = positions.len();
        if mass.len() != n || boundary.len() != n || include.len() != n {
            return Err(Error::BadInput(format!(
                "hat operator: {n} positions but {} masses, {} boundary flags, {} include flags",
                mass.len(),
                boundary.len(),
                include.len()
            )));
        }
        if let Some(v) = (0..n).find(|&v| include[v] && !(mass[v] >= 0.0 && mass[v].is_finite())) {
            return Err(Error::BadInput(format!(
                "hat operator: vertex {v} has mass {}",
                mass[v]
            )));
        }
        let grid = PointGrid::build(positions, Some(include), radius)?;
        let mass_slots = grid.to_slots(|v| mass[v]);
        let kernel = HatKernel::new(radius);
        let (touches_slots, is_boundary_slot) =
            grid.boundary_flags(&kernel, positions, boundary, include);
        Ok(HatOperator {
            radius,
            kernel,
            grid,
            num_vertices: n,
            mass_slots,
            touches_slots,
            is_boundary_slot,
            normalisers: OnceLock::new(),
        })
    }

    /// The radius r.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Number of vertices (rows and columns of Φ).
    pub fn num_vertices(&self) -> usize {
        self.num_vertices
    }

    /// The spatial index.
    pub fn grid(&self) -> &PointGrid {
        &self.grid
    }

    /// The normalisers `D_i`, boundary contacts and neighbour counts (computed by one pass
    /// the first time they are needed, then kept).
    pub fn normalisers(&self) -> &HatNormalisers {
        self.normalisers.get_or_init(|| {
            let sums = self.grid.kernel_sums_all(&self.kernel, &[&self.mass_slots]);
            self.unpack_normalisers(sums.iter().map(|(s, c)| (s[0], *c)))
        })
    }

    fn unpack_normalisers(
        &self,
        per_slot: impl ExactSizeIterator<Item = (f64, u32)>,
    ) -> HatNormalisers {
        let n = self.num_vertices;
        let mut out = HatNormalisers {
            normalisers: vec![0.0; n],
            touches_boundary: vec![false; n],
            neighbour_counts: vec![0; n],
        };
        for (s, (d, c)) in per_slot.enumerate() {
            let v = self.grid.order()[s];
            out.normalisers[v] = d;
            out.touches_boundary[v] = self.touches_slots[s];
            out.neighbour_counts[v] = c;
        }
        out
    }

    fn columns(&self, u: &[Vec3]) -> [Vec<f64>; 3] {
        assert_eq!(u.len(), self.num_vertices, "one value per vertex");
        [
            self.grid.to_slots(|v| u[v].x),
            self.grid.to_slots(|v| u[v].y),
            self.grid.to_slots(|v| u[v].z),
        ]
    }

    fn scatter(&self, per_slot: impl Iterator<Item = Vec3>) -> Vec<Vec3> {
        let mut out = vec![Vec3::zeros(); self.num_vertices];
        for (s, value) in per_slot.enumerate() {
            out[self.grid.order()[s]] = value;
        }
        out
    }

    /// `Φ u` for per-vertex vectors: `(Φu)_i = Σ_j K_ij u_j / D_i` (0 where D_i = 0).
    /// The first call also computes the normalisers in the same pass.
    pub fn apply(&self, u: &[Vec3]) -> Vec<Vec3> {
        let [c0, c1, c2] = self.columns(u);
        let div = |s: [f64; 3], d: f64| {
            if d > 0.0 {
                Vec3::new(s[0], s[1], s[2]) / d
            } else {
                Vec3::zeros()
            }
        };
        if let Some(norm) = self.normalisers.get() {
            let sums = self.grid.kernel_sums_all(&self.kernel, &[&c0, &c1, &c2]);
            let order = self.grid.order();
            return self.scatter(
                sums.iter()
                    .enumerate()
                    .map(|(s, (k, _))| div(*k, norm.normalisers[order[s]])),
            );
        }
        let sums = self
            .grid
            .kernel_sums_all(&self.kernel, &[&c0, &c1, &c2, &self.mass_slots]);
        let _ = self
            .normalisers
            .set(self.unpack_normalisers(sums.iter().map(|(s, c)| (s[3], *c))));
        self.scatter(sums.iter().map(|(s, _)| div([s[0], s[1], s[2]], s[3])))
    }

    /// `Φᵀ u = K (D⁻¹ u)` (rows with D_i = 0 contribute nothing).
    pub fn apply_transpose(&self, u: &[Vec3]) -> Vec<Vec3> {
        let scaled = self.scaled_by_inverse_normalisers(u);
        let [c0, c1, c2] = self.columns(&scaled);
        let sums = self.grid.kernel_sums_all(&self.kernel, &[&c0, &c1, &c2]);
        self.scatter(sums.iter().map(|(s, _)| Vec3::new(s[0], s[1], s[2])))
    }

    /// `½(Φ + Φᵀ) u` in one pass (after the normalisers are known).
    pub fn apply_symmetric(&self, u: &[Vec3]) -> Vec<Vec3> {
        let scaled = self.scaled_by_inverse_normalisers(u);
        let [c0, c1, c2] = self.columns(u);
        let [t0, t1, t2] = self.columns(&scaled);
        let norm = &self.normalisers().normalisers;
        let order = self.grid.order();
        let sums = self
            .grid
            .kernel_sums_all(&self.kernel, &[&c0, &c1, &c2, &t0, &t1, &t2]);
        self.scatter(sums.iter().enumerate().map(|(s, (k, _))| {
            let d = norm[order[s]];
            let phi = if d > 0.0 {
                Vec3::new(k[0], k[1], k[2]) / d
            } else {
                Vec3::zeros()
            };
            0.5 * (phi + Vec3::new(k[3], k[4], k[5]))
        }))
    }

    fn scaled_by_inverse_normalisers(&self, u: &[Vec3]) -> Vec<Vec3> {
        assert_eq!(u.len(), self.num_vertices, "one value per vertex");
        let norm = &self.normalisers().normalisers;
        u.par_iter()
            .zip(norm.par_iter())
            .map(|(x, &d)| if d > 0.0 { x / d } else { Vec3::zeros() })
            .collect()
    }

    /// The hat centred at an arbitrary point `center` applied to `u`: `⟨u | φ_c⟩` with
    /// `φ_c` the normalised extrinsic hat of radius r around `center`. With `u = S X` and a
    /// minus sign this is the paper's pointwise mean-curvature estimate.
    pub fn apply_at(&self, center: &Vec3, u: &[Vec3]) -> HatSample {
        assert_eq!(u.len(), self.num_vertices, "one value per vertex");
        let p = [center.x, center.y, center.z];
        let mut nb = Vec::new();
        self.grid.neighbours_within(p, self.radius, &mut nb);
        let (mut value, mut normaliser, mut touches, mut count) = (Vec3::zeros(), 0.0, false, 0);
        for &(s, d2) in &nb {
            let w = self.kernel.weight(d2);
            if w > 0.0 {
                let v = self.grid.order()[s];
                value += u[v] * w;
                normaliser += self.mass_slots[s] * w;
                touches |= self.is_boundary_slot[s];
                count += 1;
            }
        }
        HatSample {
            value: if normaliser > 0.0 {
                value / normaliser
            } else {
                Vec3::zeros()
            },
            normaliser,
            touches_boundary: touches,
            neighbours: count,
        }
    }

    /// The neighbour lists with distances (rows in vertex order, columns ascending).
    /// Memory: one index and one distance per stored entry (the mean neighbour count times
    /// the number of vertices).
    pub fn neighbourhoods(&self) -> HatNeighbourhoods {
        let (offsets, neighbours, distances) = self.rows(|d, _| d);
        HatNeighbourhoods {
            offsets,
            neighbours,
            distances,
        }
    }

    /// Φ as a stored sparse matrix (rows in vertex order, columns ascending), for reuse.
    pub fn to_csr(&self) -> CsrMatrix {
        let norm = &self.normalisers().normalisers;
        let (row_offsets, col_indices, mut values) = self.rows(|_, w| w);
        let mut rest: &mut [f64] = &mut values;
        let mut row_slices = Vec::with_capacity(self.num_vertices);
        for i in 0..self.num_vertices {
            let (head, tail) = rest.split_at_mut(row_offsets[i + 1] - row_offsets[i]);
            row_slices.push(head);
            rest = tail;
        }
        row_slices
            .into_par_iter()
            .zip(norm.par_iter())
            .for_each(|(row, &d)| {
                for v in row.iter_mut() {
                    *v = if d > 0.0 { *v / d } else { 0.0 };
                }
            });
        CsrMatrix {
            rows: self.num_vertices,
            cols: self.num_vertices,
            row_offsets,
            col_indices,
            values,
        }
    }

    /// Rows in vertex order: for each j with a positive hat value, `value(d_ij, K_ij)`.
    fn rows(&self, value: impl Fn(f64, f64) -> f64 + Sync) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        const CHUNK: usize = 512;
        let n = self.num_vertices;
        let nchunks = n.div_ceil(CHUNK);
        let order = self.grid.order();
        let slot_of = self.grid.slot_of();
        let parts: Vec<(Vec<usize>, Vec<usize>, Vec<f64>)> = (0..nchunks)
            .into_par_iter()
            .map_init(
                || Vec::<(usize, f64)>::with_capacity(1024),
                |scratch, c| {
                    let mut lens = Vec::with_capacity(CHUNK);
                    let mut cols = Vec::new();
                    let mut vals = Vec::new();
                    for &s in &slot_of[CHUNK * c..(CHUNK * (c + 1)).min(n)] {
                        if s == NOT_IN_GRID {
                            lens.push(0);
                            continue;
                        }
                        scratch.clear();
                        self.grid
                            .neighbours_within(self.grid.position(s), self.radius, scratch);
                        for e in scratch.iter_mut() {
                            e.0 = order[e.0];
                        }
                        scratch.sort_unstable_by_key(|e| e.0);
                        let before = cols.len();
                        for &(j, d2) in scratch.iter() {
                            let w = self.kernel.weight(d2);
                            if w > 0.0 {
                                cols.push(j);
                                vals.push(value(d2.sqrt(), w));
                            }
                        }
                        lens.push(cols.len() - before);
                    }
                    (lens, cols, vals)
                },
            )
            .collect();
        let total: usize = parts.iter().map(|p| p.1.len()).sum();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        let mut cols = Vec::with_capacity(total);
        let mut vals = Vec::with_capacity(total);
        for (lens, c, v) in parts {
            for l in lens {
                offsets.push(offsets.last().copied().unwrap_or(0) + l);
            }
            cols.extend_from_slice(&c);
            vals.extend_from_slice(&v);
        }
        (offsets, cols, vals)
    }
}
