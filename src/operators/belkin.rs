//! The mesh Laplacian of Belkin, Sun and Wang ("Discrete Laplace operator on meshed
//! surfaces", SoCG 2008; the point-cloud version SODA 2009), the comparison operator of the
//! paper's §4:
//!
//! ```text
//! (L_t u)(x_i) = 1/(4π t²) Σ_j m_j e^{−|x_j − x_i|²/4t} (u_j − u_i),
//! ```
//!
//! with the lumped masses `m_j = Σ_{T∋j} area(T)/3` (BSW's `Σ_T area(T)/3 Σ_{p∈T}`). It
//! tends to the Laplace–Beltrami operator (same sign convention as ours: `L_t X → 𝐇`) when
//! `t → 0` slowly enough. The Gaussian is truncated where it falls below about 1e-12
//! (radius ≈ 10.5 √t, see [`GAUSS_CUTOFF_EXPONENT`]).
//!
//! # The heat parameter
//!
//! [`HeatTime`] gives `t = c·ℓ²·(h/ℓ)^β`. The default β = 2/5 is the rate-optimal choice of
//! BSW's consistency bound `O(h/t² + t^{1/2})` (BSW09, as quoted by Hildebrandt–Polthier §4;
//! BSW08's theorem takes `t = h^{1/(2.5+ε)}`). That bound is pessimistic and the resulting
//! kernel is wide (√t ≈ 0.54 ℓ at h = 0.044 ℓ): on moderate meshes the bias `O(t)`
//! dominates and every row touches most of the mesh. `examples/paper_tables.rs` also reports
//! the kernel matched to the hat's second moment, `t = 0.075 r²` ([`HeatTime::MatchHat`]).

use super::grid::{GaussKernel, PointGrid, RadialKernel, GAUSS_CUTOFF_EXPONENT};
use super::radius::ReferenceLength;
use crate::{Error, Result, Vec3};

/// How the heat parameter t of the mesh Laplacian is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeatTime {
    /// `t = scale · ℓ² · (h/ℓ)^exponent`.
    Scaled {
        /// β (default 2/5, BSW's rate-optimal choice).
        exponent: f64,
        /// c (default 1).
        scale: f64,
        /// ℓ (default √(area/4π)).
        reference_length: ReferenceLength,
    },
    /// `t = 0.075 r²` with r the hat radius: the Gaussian `e^{−d²/4t}` then has the same
    /// second moment `∫ d² φ = 0.3 r²` as the normalised hat of radius r.
    MatchHat,
    /// A fixed t.
    Absolute(f64),
}

impl Default for HeatTime {
    /// β = 2/5, c = 1, ℓ = √(area/4π).
    fn default() -> Self {
        HeatTime::Scaled {
            exponent: 0.4,
            scale: 1.0,
            reference_length: ReferenceLength::SphereEquivalent,
        }
    }
}

impl HeatTime {
    /// t for mesh size `h`, total area `area` and hat radius `radius` (used by
    /// [`HeatTime::MatchHat`] only). Errors where t would not be positive and finite.
    pub fn value(&self, h: f64, area: f64, radius: Option<f64>) -> Result<f64> {
        let t = match *self {
            HeatTime::Absolute(t) => t,
            HeatTime::MatchHat => {
                let r = radius.ok_or_else(|| {
                    Error::BadInput("heat time tied to the hat radius, but no radius".into())
                })?;
                0.075 * r * r
            }
            HeatTime::Scaled {
                exponent,
                scale,
                reference_length,
            } => {
                let l = reference_length.value(area);
                if !(h > 0.0 && l > 0.0 && exponent.is_finite()) {
                    return Err(Error::BadInput(format!(
                        "heat time: needs h > 0, ℓ > 0 and a finite exponent (h = {h}, ℓ = {l}, β = {exponent})"
                    )));
                }
                scale * l * l * (h / l).powf(exponent)
            }
        };
        if t > 0.0 && t.is_finite() {
            Ok(t)
        } else {
            Err(Error::BadInput(format!(
                "heat time t must be positive and finite, got {t}"
            )))
        }
    }
}

/// The truncation radius of the heat kernel for parameter t.
pub fn heat_cutoff(t: f64) -> f64 {
    (4.0 * t * GAUSS_CUTOFF_EXPONENT).sqrt()
}

/// The mesh Laplacian `L_t` of one mesh and one t, applied without storing it.
#[derive(Debug)]
pub struct BelkinOperator {
    t: f64,
    kernel: GaussKernel,
    grid: PointGrid,
    num_vertices: usize,
    mass_slots: Vec<f64>,
    touches_slots: Vec<bool>,
    is_boundary_slot: Vec<bool>,
}

/// `L_t u` and, per vertex, whether a boundary vertex lies within the kernel's cutoff.
#[derive(Clone, Debug)]
pub struct BelkinApplied {
    /// `(L_t u)_i` (zero for vertices outside the grid).
    pub values: Vec<Vec3>,
    /// True where the truncated kernel reaches a boundary vertex.
    pub touches_boundary: Vec<bool>,
    /// Number of vertices within the cutoff, i itself included.
    pub neighbour_counts: Vec<u32>,
}

impl BelkinOperator {
    /// The operator with heat parameter `t` over the vertices with `include[v]`, lumped
    /// masses `mass` and boundary flags `boundary`.
    pub fn new(
        positions: &[Vec3],
        mass: &[f64],
        boundary: &[bool],
        include: &[bool],
        t: f64,
    ) -> Result<Self> {
        if !(t > 0.0 && t.is_finite()) {
            return Err(Error::BadInput(format!(
                "heat time t must be positive and finite, got {t}"
            )));
        }
        let n = positions.len();
        if mass.len() != n || boundary.len() != n || include.len() != n {
            return Err(Error::BadInput(
                "mesh Laplacian: one mass, boundary flag and include flag per vertex".into(),
            ));
        }
        let kernel = GaussKernel::new(t);
        let grid = PointGrid::build(positions, Some(include), kernel.cutoff())?;
        let mass_slots = grid.to_slots(|v| mass[v]);
        let (touches_slots, is_boundary_slot) =
            grid.boundary_flags(&kernel, positions, boundary, include);
        Ok(BelkinOperator {
            t,
            kernel,
            grid,
            num_vertices: n,
            mass_slots,
            touches_slots,
            is_boundary_slot,
        })
    }

    /// The heat parameter t.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The truncation radius of the kernel.
    pub fn cutoff(&self) -> f64 {
        self.kernel.cutoff()
    }

    /// `(L_t u)(c)` at an arbitrary point `c` where u takes the value `u_c`:
    /// `1/(4πt²) Σ_j m_j e^{−|x_j − c|²/4t} (u_j − u_c)`, and whether the truncated kernel
    /// reaches a boundary vertex.
    pub fn apply_at(&self, center: &Vec3, u_c: &Vec3, u: &[Vec3]) -> (Vec3, bool) {
        assert_eq!(u.len(), self.num_vertices, "one value per vertex");
        let p = [center.x, center.y, center.z];
        let mut nb = Vec::new();
        self.grid
            .neighbours_within(p, self.kernel.cutoff(), &mut nb);
        let mut acc = Vec3::zeros();
        let mut touches = false;
        let order = self.grid.order();
        for &(s, d2) in &nb {
            let w = self.kernel.weight(d2) * self.mass_slots[s];
            acc += (u[order[s]] - u_c) * w;
            touches |= self.is_boundary_slot[s];
        }
        let scale = 1.0 / (4.0 * std::f64::consts::PI * self.t * self.t);
        (acc * scale, touches)
    }

    /// `L_t u` for per-vertex vectors, with the boundary contacts.
    pub fn apply(&self, u: &[Vec3]) -> BelkinApplied {
        assert_eq!(u.len(), self.num_vertices, "one value per vertex");
        let g = &self.grid;
        let order = g.order();
        let m = &self.mass_slots;
        let c0: Vec<f64> = (0..g.len()).map(|s| m[s] * u[order[s]].x).collect();
        let c1: Vec<f64> = (0..g.len()).map(|s| m[s] * u[order[s]].y).collect();
        let c2: Vec<f64> = (0..g.len()).map(|s| m[s] * u[order[s]].z).collect();
        let sums = g.kernel_sums_all(&self.kernel, &[&c0, &c1, &c2, m]);
        let scale = 1.0 / (4.0 * std::f64::consts::PI * self.t * self.t);
        let n = self.num_vertices;
        let mut out = BelkinApplied {
            values: vec![Vec3::zeros(); n],
            touches_boundary: vec![false; n],
            neighbour_counts: vec![0; n],
        };
        for (s, (k, count)) in sums.iter().enumerate() {
            let v = order[s];
            out.values[v] = (Vec3::new(k[0], k[1], k[2]) - u[v] * k[3]) * scale;
            out.touches_boundary[v] = self.touches_slots[s];
            out.neighbour_counts[v] = *count;
        }
        out
    }
}
