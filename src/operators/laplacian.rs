//! Discrete Laplace–Beltrami operators and mean curvature vectors `𝐇 = L X`.
//!
//! | kind | L | consistency |
//! |---|---|---|
//! | [`LaplacianKind::Hp`] | `−Φ S` (paper eq. 17) | strong: O(h^{2/3}) at r = h^{1/3} |
//! | [`LaplacianKind::HpSym`] | `−½(Φ + Φᵀ) S` | the same; symmetric hats part |
//! | [`LaplacianKind::Cotan`] | `−M⁻¹ S` (lumped M) | none in general (only on special meshes) |
//! | [`LaplacianKind::Belkin`] | BSW mesh Laplacian, heat kernel t | strong, slower rate |
//!
//! S is the cotan stiffness matrix ([`super::cotan::cotan_stiffness`]), M the lumped mass, Φ the
//! normalised hats ([`HatOperator`]). With `S_ij = −½(cot α + cot β)`, `(S X)_i ≈ −m_i ΔX`,
//! so all four approximate `Δ_M` with the analyst's sign: `L X → 𝐇 = −2H·N`.
//!
//! `S u` is evaluated as `Σ_{j≠i} S_ij (u_j − u_i)` (the same in exact arithmetic, since the
//! rows of S sum to zero), which keeps `S X` independent of where the mesh sits in space.

use super::belkin::{heat_cutoff, BelkinOperator, HeatTime};
use super::cotan::{cotan_stiffness_with_boundary, CotanStiffness};
use super::hats::HatOperator;
use super::mass::lumped_mass;
use super::radius::RadiusRule;
use super::sparse::CsrMatrix;
use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;
use std::str::FromStr;

/// Which discrete Laplace–Beltrami operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum LaplacianKind {
    /// Hildebrandt–Polthier `L = −Φ S` with r-local extrinsic hats (the default).
    #[default]
    Hp,
    /// The symmetric variant `L = −½(Φ + Φᵀ) S`.
    HpSym,
    /// The cotan Laplacian `−M⁻¹ S` (lumped mass).
    Cotan,
    /// The Belkin–Sun–Wang mesh Laplacian (heat kernel).
    Belkin,
}

impl LaplacianKind {
    /// All kinds, in the order of the table above.
    pub const ALL: [LaplacianKind; 4] = [
        LaplacianKind::Hp,
        LaplacianKind::HpSym,
        LaplacianKind::Cotan,
        LaplacianKind::Belkin,
    ];

    /// The name used on the command line and in JSON: `hp`, `hp-sym`, `cotan`, `belkin`.
    pub fn name(&self) -> &'static str {
        match self {
            LaplacianKind::Hp => "hp",
            LaplacianKind::HpSym => "hp-sym",
            LaplacianKind::Cotan => "cotan",
            LaplacianKind::Belkin => "belkin",
        }
    }

    /// True for the kinds built from hats (`hp`, `hp-sym`).
    pub fn uses_hats(&self) -> bool {
        matches!(self, LaplacianKind::Hp | LaplacianKind::HpSym)
    }
}

impl std::fmt::Display for LaplacianKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for LaplacianKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        LaplacianKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                Error::BadInput(format!(
                    "unknown Laplacian '{s}' (expected hp, hp-sym, cotan or belkin)"
                ))
            })
    }
}

/// Everything that selects and parametrises an operator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LaplacianOptions {
    /// Which operator.
    pub kind: LaplacianKind,
    /// The hat radius rule (used by `hp`, `hp-sym`, and by `belkin` with
    /// [`HeatTime::MatchHat`]).
    pub radius: RadiusRule,
    /// The heat parameter of `belkin`.
    pub heat: HeatTime,
}

impl LaplacianOptions {
    /// Options for `kind` with the default radius and heat rules.
    pub fn new(kind: LaplacianKind) -> Self {
        LaplacianOptions {
            kind,
            ..Default::default()
        }
    }

    /// These options with another radius rule.
    pub fn with_radius(mut self, radius: RadiusRule) -> Self {
        self.radius = radius;
        self
    }

    /// These options with another heat rule.
    pub fn with_heat(mut self, heat: HeatTime) -> Self {
        self.heat = heat;
        self
    }
}

/// A discrete Laplacian prepared for one mesh (positions fixed at construction).
#[derive(Debug)]
pub struct Laplacian {
    kind: LaplacianKind,
    /// The cotan stiffness S with the count of skipped degenerate faces.
    pub stiffness: CotanStiffness,
    /// Lumped vertex masses.
    pub mass: Vec<f64>,
    /// Mesh size h, under the radius rule's definition ([`crate::mesh::measures::MeshSize`]).
    pub mesh_size_h: f64,
    /// Total area.
    pub area: f64,
    /// The hat radius from the rule (`None` where the rule cannot be evaluated and the
    /// operator does not need it).
    pub radius: Option<f64>,
    /// The heat parameter t (`belkin` only).
    pub heat_t: Option<f64>,
    /// Boundary vertices.
    pub boundary: Vec<bool>,
    /// Vertices used by at least one face.
    pub referenced: Vec<bool>,
    hats: Option<HatOperator>,
    belkin: Option<BelkinOperator>,
    /// Boundary contacts and neighbour counts of the Belkin kernel, filled on first apply.
    belkin_support: std::sync::OnceLock<(Vec<bool>, Vec<u32>)>,
}

/// Check what every operator needs: faces, indices in range, finite positions.
pub fn check_mesh(mesh: &TriMesh) -> Result<()> {
    let n = mesh.num_vertices();
    if mesh.faces.is_empty() {
        return Err(Error::BadInput("the mesh has no faces".into()));
    }
    if let Some((f, face)) = mesh
        .faces
        .iter()
        .enumerate()
        .find(|(_, face)| face.iter().any(|&v| v >= n))
    {
        return Err(Error::BadInput(format!(
            "face {f} {face:?} has a vertex index out of range (0..{n})"
        )));
    }
    let referenced = mesh.referenced_vertices();
    if let Some(v) =
        (0..n).find(|&v| referenced[v] && !mesh.positions[v].iter().all(|c| c.is_finite()))
    {
        return Err(Error::BadInput(format!(
            "vertex {v} has a non-finite position"
        )));
    }
    Ok(())
}

impl Laplacian {
    /// Prepare the operator: S, masses, h, the boundary, and the spatial index of the hats
    /// or the heat kernel. Errors ([`Error::BadInput`]) on a mesh without faces, indices out
    /// of range, non-finite positions, invalid radius or heat parameters, or a mesh without
    /// a non-degenerate triangle where the radius depends on h.
    pub fn new(mesh: &TriMesh, options: &LaplacianOptions) -> Result<Self> {
        check_mesh(mesh)?;
        let kind = options.kind;
        let (stiffness, boundary) = cotan_stiffness_with_boundary(mesh);
        let mass = lumped_mass(mesh);
        let mesh_size_h = options.radius.mesh_size(mesh);
        let area = mass.iter().sum::<f64>();
        let referenced = mesh.referenced_vertices();
        let radius_needed = kind.uses_hats()
            || (kind == LaplacianKind::Belkin && options.heat == HeatTime::MatchHat);
        let radius = match options.radius.radius_for(mesh_size_h, area) {
            Ok(r) => Some(r),
            Err(e) if radius_needed => return Err(e),
            Err(_) => None,
        };
        let mut hats = None;
        let mut belkin = None;
        let mut heat_t = None;
        match kind {
            LaplacianKind::Hp | LaplacianKind::HpSym => {
                let r = radius.unwrap_or(0.0);
                hats = Some(HatOperator::new(
                    &mesh.positions,
                    &mass,
                    &boundary,
                    &referenced,
                    r,
                )?);
            }
            LaplacianKind::Belkin => {
                let t = options.heat.value(mesh_size_h, area, radius)?;
                heat_t = Some(t);
                belkin = Some(BelkinOperator::new(
                    &mesh.positions,
                    &mass,
                    &boundary,
                    &referenced,
                    t,
                )?);
            }
            LaplacianKind::Cotan => {}
        }
        Ok(Laplacian {
            kind,
            stiffness,
            mass,
            mesh_size_h,
            area,
            radius,
            heat_t,
            boundary,
            referenced,
            hats,
            belkin,
            belkin_support: std::sync::OnceLock::new(),
        })
    }

    /// Which operator this is.
    pub fn kind(&self) -> LaplacianKind {
        self.kind
    }

    /// The hats (`hp`, `hp-sym`).
    pub fn hats(&self) -> Option<&HatOperator> {
        self.hats.as_ref()
    }

    /// The mesh Laplacian (`belkin`).
    pub fn belkin(&self) -> Option<&BelkinOperator> {
        self.belkin.as_ref()
    }

    /// The radius of a row's support: r for the hats, the kernel cutoff for `belkin`, 0 for
    /// `cotan` (one-ring).
    pub fn support_radius(&self) -> f64 {
        match self.kind {
            LaplacianKind::Hp | LaplacianKind::HpSym => self.radius.unwrap_or(0.0),
            LaplacianKind::Belkin => self.heat_t.map(heat_cutoff).unwrap_or(0.0),
            LaplacianKind::Cotan => 0.0,
        }
    }

    /// `S u` for per-vertex vectors (see the module notes).
    pub fn stiffness_times(&self, u: &[Vec3]) -> Vec<Vec3> {
        stiffness_times(&self.stiffness.matrix, u)
    }

    /// `L u` for per-vertex vectors (zero rows for vertices no face uses).
    pub fn apply(&self, u: &[Vec3]) -> Vec<Vec3> {
        assert_eq!(u.len(), self.mass.len(), "one value per vertex");
        match self.kind {
            LaplacianKind::Hp => {
                let y = self.stiffness_times(u);
                negate(self.hats.as_ref().map(|h| h.apply(&y)).unwrap_or(y))
            }
            LaplacianKind::HpSym => {
                let y = self.stiffness_times(u);
                negate(
                    self.hats
                        .as_ref()
                        .map(|h| h.apply_symmetric(&y))
                        .unwrap_or(y),
                )
            }
            LaplacianKind::Cotan => {
                let y = self.stiffness_times(u);
                y.par_iter()
                    .zip(self.mass.par_iter())
                    .map(|(y, &m)| if m > 0.0 { -y / m } else { Vec3::zeros() })
                    .collect()
            }
            LaplacianKind::Belkin => {
                let Some(op) = self.belkin.as_ref() else {
                    return vec![Vec3::zeros(); u.len()];
                };
                // L_t annihilates constants: centre the data so the sums stay small.
                let n_ref = self.referenced.iter().filter(|&&r| r).count().max(1);
                let c = u
                    .iter()
                    .zip(&self.referenced)
                    .filter(|(_, &r)| r)
                    .fold(Vec3::zeros(), |s, (x, _)| s + x)
                    / n_ref as f64;
                let centred: Vec<Vec3> = u.iter().map(|x| x - c).collect();
                let applied = op.apply(&centred);
                let _ = self
                    .belkin_support
                    .set((applied.touches_boundary, applied.neighbour_counts));
                applied.values
            }
        }
    }

    /// `𝐇 = L X`: the mean curvature vectors of the mesh's own positions.
    pub fn mean_curvature_vectors(&self, mesh: &TriMesh) -> Vec<Vec3> {
        self.apply(&mesh.positions)
    }

    /// The vertices whose row may enter an energy under the boundary rule of DESIGN §2: a
    /// vertex used by a face whose test function vanishes on the boundary. For `hp` and
    /// `hp-sym`: no boundary vertex within r (and a positive normaliser); for `cotan`: not
    /// a boundary vertex (its nodal hat's support is its one-ring); for `belkin`: no
    /// boundary vertex within the kernel's cutoff. On a closed mesh every referenced vertex
    /// with positive mass (hats: positive normaliser) is used.
    pub fn used_vertices(&self) -> Vec<bool> {
        let n = self.mass.len();
        match self.kind {
            LaplacianKind::Hp | LaplacianKind::HpSym => {
                let Some(h) = self.hats.as_ref() else {
                    return vec![false; n];
                };
                let norm = h.normalisers();
                (0..n)
                    .map(|v| {
                        self.referenced[v] && !norm.touches_boundary[v] && norm.normalisers[v] > 0.0
                    })
                    .collect()
            }
            LaplacianKind::Cotan => (0..n)
                .map(|v| self.referenced[v] && !self.boundary[v] && self.mass[v] > 0.0)
                .collect(),
            LaplacianKind::Belkin => {
                let (touch, _) = self.belkin_support();
                (0..n)
                    .map(|v| self.referenced[v] && !touch[v] && self.mass[v] > 0.0)
                    .collect()
            }
        }
    }

    fn belkin_support(&self) -> &(Vec<bool>, Vec<u32>) {
        self.belkin_support
            .get_or_init(|| match self.belkin.as_ref() {
                Some(op) => {
                    let a = op.apply(&vec![Vec3::zeros(); self.mass.len()]);
                    (a.touches_boundary, a.neighbour_counts)
                }
                None => (vec![false; self.mass.len()], vec![0; self.mass.len()]),
            })
    }

    /// Mean number of vertices in a row's support: hats or heat kernel (after the
    /// normalisers or a first apply); the one-ring plus the vertex itself for `cotan`.
    pub fn mean_neighbours(&self) -> f64 {
        match self.kind {
            LaplacianKind::Hp | LaplacianKind::HpSym => self
                .hats
                .as_ref()
                .map(|h| h.normalisers().mean_neighbours())
                .unwrap_or(0.0),
            LaplacianKind::Cotan => {
                let m = &self.stiffness.matrix;
                let rows = (0..m.rows).filter(|&i| !m.row(i).0.is_empty()).count();
                if rows == 0 {
                    0.0
                } else {
                    m.nnz() as f64 / rows as f64
                }
            }
            LaplacianKind::Belkin => {
                let (_, counts) = self.belkin_support();
                super::hats::mean_of_nonzero(counts)
            }
        }
    }
}

fn negate(v: Vec<Vec3>) -> Vec<Vec3> {
    v.into_par_iter().map(|x| -x).collect()
}

/// `S u` as `Σ_{j≠i} S_ij (u_j − u_i)`: equal to the plain product for a matrix whose rows
/// sum to zero (as S's do), and independent of a constant added to u.
pub fn stiffness_times(s: &CsrMatrix, u: &[Vec3]) -> Vec<Vec3> {
    assert_eq!(u.len(), s.cols, "one value per vertex");
    (0..s.rows)
        .into_par_iter()
        .map(|i| {
            let (c, v) = s.row(i);
            let ui = u[i];
            c.iter()
                .zip(v)
                .filter(|(&j, _)| j != i)
                .fold(Vec3::zeros(), |acc, (&j, &a)| acc + (u[j] - ui) * a)
        })
        .collect()
}

/// `𝐇 = L X` for `mesh` with the given operator (zero for vertices no face uses).
pub fn mean_curvature_vectors(mesh: &TriMesh, options: &LaplacianOptions) -> Result<Vec<Vec3>> {
    Ok(Laplacian::new(mesh, options)?.mean_curvature_vectors(mesh))
}
