//! Discrete Willmore energies `W_h = ¼ ∫ |𝐇_h|²` from the mean curvature vectors of a
//! discrete Laplacian (paper §5, DESIGN §1–2).
//!
//! * lumped: `W_h = ¼ Σ_i m_i |𝐇_i|²` (the default);
//! * consistent: `W_h = ¼ tr(𝐇ᵀ M_c 𝐇)`, the L² norm of the piecewise-linear 𝐇.
//!
//! On open meshes only the vertices allowed by the boundary rule enter the sum (their test
//! function vanishes on the boundary; see [`Laplacian::used_vertices`]); the others count as
//! `𝐇 = 0` in the energy and are reported in [`MeanCurvature::used`]. The smooth reference
//! values are in DESIGN §1: `4π` for any round sphere, `π²c²/√(c²−1)` for the torus of
//! revolution with c = R/ρ.

use super::mean_curvature::signed_mean_curvature;
use crate::operators::laplacian::{Laplacian, LaplacianKind, LaplacianOptions};
use crate::operators::mass::consistent_mass;
use crate::operators::radius::RadiusRule;
use crate::{Result, TriMesh, Vec3};

/// Which mass matrix the energy's L² norm uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MassKind {
    /// `m_i = Σ_{t∋i} area(t)/3` (the default; the paper's choice).
    #[default]
    Lumped,
    /// The consistent (Galerkin) mass matrix `M_c`.
    Consistent,
}

impl MassKind {
    /// `lumped` or `consistent`.
    pub fn name(&self) -> &'static str {
        match self {
            MassKind::Lumped => "lumped",
            MassKind::Consistent => "consistent",
        }
    }
}

/// Options of [`willmore_energy`] and [`mean_curvature_vectors`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WillmoreOptions {
    /// The operator and its radius/heat parameters.
    pub laplacian: LaplacianOptions,
    /// The mass matrix of the energy.
    pub mass: MassKind,
}

impl WillmoreOptions {
    /// Options for `kind` with the default radius rule (α = 1/2, c = 1, ℓ = √(area/4π), h the
    /// largest enclosing radius).
    pub fn new(kind: LaplacianKind) -> Self {
        WillmoreOptions {
            laplacian: LaplacianOptions::new(kind),
            mass: MassKind::Lumped,
        }
    }

    /// These options with another radius rule.
    pub fn with_radius(mut self, radius: RadiusRule) -> Self {
        self.laplacian.radius = radius;
        self
    }

    /// These options with another mass matrix.
    pub fn with_mass(mut self, mass: MassKind) -> Self {
        self.mass = mass;
        self
    }
}

/// Mean curvature vectors with what was needed to get them.
#[derive(Clone, Debug)]
pub struct MeanCurvature {
    /// The operator.
    pub laplacian: LaplacianKind,
    /// `𝐇_i = (L X)_i` for every vertex (zero for vertices no face uses).
    pub vectors: Vec<Vec3>,
    /// Signed mean curvature `H_i = −½ 𝐇_i·N_i` (positive on an outward sphere).
    pub signed: Vec<f64>,
    /// Outward area-weighted unit vertex normals N_i.
    pub normals: Vec<Vec3>,
    /// True for the vertices that enter the energy (boundary rule, DESIGN §2).
    pub used: Vec<bool>,
    /// Number of used vertices.
    pub vertices_used: usize,
    /// Number of vertices used by a face.
    pub referenced_vertices: usize,
    /// Lumped vertex masses.
    pub mass: Vec<f64>,
    /// The hat radius r from the radius rule (`None` where it could not be evaluated and
    /// the operator does not need it).
    pub radius: Option<f64>,
    /// The heat parameter t (`belkin` only).
    pub heat_t: Option<f64>,
    /// Radius of a row's support: r for the hats, the kernel cutoff for `belkin`, 0 for
    /// `cotan`.
    pub support_radius: f64,
    /// Mesh size h, under the radius rule's definition ([`crate::mesh::measures::MeshSize`]).
    pub mesh_size_h: f64,
    /// Zero-area faces skipped in the cotan assembly.
    pub degenerate_faces: usize,
    /// Mean number of vertices in a row's support.
    pub mean_neighbours: f64,
}

/// A discrete Willmore energy with its mean curvature.
#[derive(Clone, Debug)]
pub struct WillmoreEnergy {
    /// `W_h`.
    pub energy: f64,
    /// The mass matrix used.
    pub mass_kind: MassKind,
    /// The mean curvature vectors, used vertices, radius, h, degenerate faces.
    pub curvature: MeanCurvature,
}

impl WillmoreEnergy {
    /// Vertices left out of the energy by the boundary rule (referenced, not used).
    pub fn vertices_left_out(&self) -> usize {
        self.curvature.referenced_vertices - self.curvature.vertices_used
    }
}

/// Mean curvature vectors `𝐇 = L X` with the operator of `options`, signed mean curvature
/// and the boundary rule. Errors ([`crate::Error::BadInput`]) as [`Laplacian::new`].
pub fn mean_curvature_vectors(mesh: &TriMesh, options: &WillmoreOptions) -> Result<MeanCurvature> {
    let lap = Laplacian::new(mesh, &options.laplacian)?;
    Ok(mean_curvature_with(mesh, &lap))
}

/// [`mean_curvature_vectors`] with an operator prepared already.
pub fn mean_curvature_with(mesh: &TriMesh, lap: &Laplacian) -> MeanCurvature {
    let vectors = lap.mean_curvature_vectors(mesh);
    let used = lap.used_vertices();
    let normals = mesh.vertex_normals();
    let signed = signed_mean_curvature(&vectors, &normals);
    MeanCurvature {
        laplacian: lap.kind(),
        vertices_used: used.iter().filter(|&&u| u).count(),
        referenced_vertices: lap.referenced.iter().filter(|&&r| r).count(),
        mean_neighbours: lap.mean_neighbours(),
        vectors,
        signed,
        normals,
        used,
        mass: lap.mass.clone(),
        radius: lap.radius,
        heat_t: lap.heat_t,
        support_radius: lap.support_radius(),
        mesh_size_h: lap.mesh_size_h,
        degenerate_faces: lap.stiffness.degenerate_faces,
    }
}

/// The discrete Willmore energy `W_h` of `mesh` (see the module notes).
pub fn willmore_energy(mesh: &TriMesh, options: &WillmoreOptions) -> Result<WillmoreEnergy> {
    let curvature = mean_curvature_vectors(mesh, options)?;
    let energy = energy_of(
        mesh,
        &curvature.vectors,
        &curvature.used,
        &curvature.mass,
        options.mass,
    );
    Ok(WillmoreEnergy {
        energy,
        mass_kind: options.mass,
        curvature,
    })
}

/// `¼ Σ_i m_i |𝐇_i|²` (lumped) or `¼ tr(𝐇ᵀ M_c 𝐇)` (consistent) over the vertices with
/// `used[i]` (the others count as 𝐇 = 0). `lumped` are the lumped masses of `mesh`.
pub fn energy_of(
    mesh: &TriMesh,
    vectors: &[Vec3],
    used: &[bool],
    lumped: &[f64],
    mass: MassKind,
) -> f64 {
    match mass {
        MassKind::Lumped => {
            0.25 * crate::util::par_sum(vectors.len(), |i| {
                if used[i] {
                    lumped[i] * vectors[i].norm_squared()
                } else {
                    0.0
                }
            })
        }
        MassKind::Consistent => {
            let mc = consistent_mass(mesh);
            let masked: Vec<Vec3> = vectors
                .iter()
                .zip(used)
                .map(|(h, &u)| if u { *h } else { Vec3::zeros() })
                .collect();
            let mh = mc.mul_vec3(&masked);
            0.25 * crate::util::par_sum(masked.len(), |i| masked[i].dot(&mh[i]))
        }
    }
}
