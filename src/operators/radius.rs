//! The hat radius: `r = c·ℓ·(h/ℓ)^α`, or an absolute radius.
//!
//! h is the mesh size ([`mesh_size`]): by default the largest smallest-enclosing-circle
//! radius ([`MeshSize::EnclosingRadius`]), which equals the paper's largest circumradius on
//! meshes without obtuse triangles but cannot be set by one flat sliver; the paper's
//! definition is [`MeshSize::Circumradius`]. α = 1/3 is the paper's choice for symmetric
//! hats, with its proven error O(h^{2/3}); α = 1/2 (the default) is the general one, measured
//! more accurate than 1/3 on regular, jittered and noisy meshes, with about 5× fewer
//! neighbours per hat (`docs/energy.md`). The
//! reference length ℓ makes the rule scale invariant: with the default ℓ = √(area/4π) (the
//! radius of the sphere of the same area) scaling the mesh by s scales r by s, so the
//! discrete Willmore energy is unchanged, as the smooth one is. The paper's own
//! experiments use ℓ = 1 ([`RadiusRule::paper`]).
//!
//! The radius is fixed when a computation (or a flow) starts; h changes discontinuously
//! with the positions, so it is not re-derived in the middle of one.

use crate::mesh::measures::{mesh_size, MeshSize};
use crate::{Error, Result, TriMesh};

/// The length ℓ in `r = c·ℓ·(h/ℓ)^α`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReferenceLength {
    /// `√(area/4π)`: the radius of the sphere with the mesh's area (the default).
    SphereEquivalent,
    /// A fixed length (the paper uses 1).
    Fixed(f64),
}

impl ReferenceLength {
    /// The length for a mesh of total area `area`.
    pub fn value(&self, area: f64) -> f64 {
        match *self {
            ReferenceLength::SphereEquivalent => (area / (4.0 * std::f64::consts::PI)).sqrt(),
            ReferenceLength::Fixed(l) => l,
        }
    }
}

/// How the radius of the r-local hats is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RadiusRule {
    /// `r = scale · ℓ · (h/ℓ)^exponent`.
    Scaled {
        /// α (default 1/2).
        exponent: f64,
        /// c (default 1).
        scale: f64,
        /// ℓ (default √(area/4π)).
        reference_length: ReferenceLength,
        /// Which triangle size h is the largest of (default: the enclosing radius).
        mesh_size: MeshSize,
    },
    /// A fixed radius, independent of the mesh.
    Absolute(f64),
}

/// The default hat exponent α.
pub const DEFAULT_EXPONENT: f64 = 0.5;

impl Default for RadiusRule {
    /// α = 1/2, c = 1, ℓ = √(area/4π), h the largest enclosing radius.
    fn default() -> Self {
        RadiusRule::with_exponent(DEFAULT_EXPONENT)
    }
}

impl RadiusRule {
    /// The paper's setting `r = h^α` (c = ℓ = 1, h the largest circumradius).
    pub fn paper(exponent: f64) -> Self {
        RadiusRule::Scaled {
            exponent,
            scale: 1.0,
            reference_length: ReferenceLength::Fixed(1.0),
            mesh_size: MeshSize::Circumradius,
        }
    }

    /// `r = h^α·ℓ^{1−α}` with ℓ = √(area/4π) (c = 1, h the largest enclosing radius): the
    /// scale-invariant rule.
    pub fn with_exponent(exponent: f64) -> Self {
        RadiusRule::Scaled {
            exponent,
            scale: 1.0,
            reference_length: ReferenceLength::SphereEquivalent,
            mesh_size: MeshSize::EnclosingRadius,
        }
    }

    /// The same rule with h taken as `kind` (no effect on an absolute radius).
    pub fn with_mesh_size(mut self, kind: MeshSize) -> Self {
        if let RadiusRule::Scaled { mesh_size, .. } = &mut self {
            *mesh_size = kind;
        }
        self
    }

    /// The definition of h this rule uses ([`MeshSize::EnclosingRadius`] for an absolute
    /// radius, where h only enters reports).
    pub fn mesh_size_kind(&self) -> MeshSize {
        match *self {
            RadiusRule::Scaled { mesh_size, .. } => mesh_size,
            RadiusRule::Absolute(_) => MeshSize::default(),
        }
    }

    /// The mesh size h of `mesh` under this rule's definition.
    pub fn mesh_size(&self, mesh: &TriMesh) -> f64 {
        mesh_size(mesh, self.mesh_size_kind())
    }

    /// Check the parameters: finite exponent, positive finite scale, length and radius.
    pub fn validate(&self) -> Result<()> {
        let positive = |x: f64| x > 0.0 && x.is_finite();
        match *self {
            RadiusRule::Scaled {
                exponent,
                scale,
                reference_length,
                ..
            } => {
                if !exponent.is_finite() {
                    return Err(Error::BadInput(format!(
                        "radius exponent must be finite, got {exponent}"
                    )));
                }
                if !positive(scale) {
                    return Err(Error::BadInput(format!(
                        "radius scale must be positive and finite, got {scale}"
                    )));
                }
                if let ReferenceLength::Fixed(l) = reference_length {
                    if !positive(l) {
                        return Err(Error::BadInput(format!(
                            "reference length must be positive and finite, got {l}"
                        )));
                    }
                }
                Ok(())
            }
            RadiusRule::Absolute(r) => {
                if positive(r) {
                    Ok(())
                } else {
                    Err(Error::BadInput(format!(
                        "radius must be positive and finite, got {r}"
                    )))
                }
            }
        }
    }

    /// The radius for mesh size `h` and total area `area`. Errors on invalid parameters,
    /// and when the rule needs h or the area and they are not positive (a mesh without a
    /// non-degenerate triangle).
    pub fn radius_for(&self, h: f64, area: f64) -> Result<f64> {
        self.validate()?;
        match *self {
            RadiusRule::Absolute(r) => Ok(r),
            RadiusRule::Scaled {
                exponent,
                scale,
                reference_length,
                ..
            } => {
                if !(h > 0.0 && h.is_finite()) {
                    return Err(Error::BadInput(format!(
                        "mesh size h = {h}: the mesh has no non-degenerate triangle"
                    )));
                }
                let l = reference_length.value(area);
                if !(l > 0.0 && l.is_finite()) {
                    return Err(Error::BadInput(format!(
                        "reference length √(area/4π) = {l}: the mesh has no area"
                    )));
                }
                let r = scale * l * (h / l).powf(exponent);
                if r > 0.0 && r.is_finite() {
                    Ok(r)
                } else {
                    Err(Error::BadInput(format!(
                        "radius rule gives r = {r} (h = {h}, ℓ = {l})"
                    )))
                }
            }
        }
    }

    /// The radius for `mesh` (its h and area), or an error as [`RadiusRule::radius_for`].
    pub fn try_radius(&self, mesh: &TriMesh) -> Result<f64> {
        match self {
            RadiusRule::Absolute(_) => self.radius_for(0.0, 0.0),
            RadiusRule::Scaled { .. } => self.radius_for(self.mesh_size(mesh), mesh.area()),
        }
    }

    /// The radius for `mesh`; 0 where [`RadiusRule::try_radius`] would fail (never NaN).
    pub fn radius(&self, mesh: &TriMesh) -> f64 {
        self.try_radius(mesh).unwrap_or(0.0)
    }
}
