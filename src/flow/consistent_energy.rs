//! The consistent Willmore energy `W_h` as a flow energy (with its exact gradient,
//! [`ConsistentWillmore`]), and the choice of what a flow minimises: `cotan`, `hp` or `mixed`
//! (DESIGN §4).
//!
//! * `cotan`: the classical `W_cot = ¼ Σ m_i |(M⁻¹SX)_i|²` ([`CotanWillmore`]);
//! * `hp`: `W_h` alone, with the operator and radius rule given (hp or hp-sym, lumped
//!   mass; the radius is evaluated on the input and tied to the area for the default
//!   reference length, [`crate::energy::willmore_gradient::RadiusMode::for_rule`]);
//! * `mixed`: `W_cot + c·W_h`, by default `c = 1` and `W_h` with `r = ℓ·(h/ℓ)^{1/2}` tied to
//!   the area ([`mixed_hat_options`]): W_cot sees mesh-scale curvature (alone, W_h has
//!   spurious mesh-scale minima), W_h is the consistent measure.
//!
//! [`flow_energy`] builds any of them as a boxed [`FlowEnergy`] for [`crate::flow::fair`].

use super::energy::{FlowEnergy, WeightedSum};
use crate::energy::cotan_willmore::CotanWillmore;
use crate::energy::willmore::WillmoreOptions;
use crate::energy::willmore_gradient::ConsistentWillmore;
use crate::mesh::Topology;
use crate::operators::laplacian::LaplacianKind;
use crate::operators::radius::RadiusRule;
use crate::{Error, Result, TriMesh, Vec3};
use std::str::FromStr;

impl FlowEnergy for ConsistentWillmore {
    /// `hp` or `hp-sym`.
    fn name(&self) -> &str {
        self.kind().name()
    }

    fn num_vertices(&self) -> usize {
        ConsistentWillmore::num_vertices(self)
    }

    fn value(&mut self, x: &[Vec3]) -> f64 {
        ConsistentWillmore::value(self, x)
    }

    fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64 {
        ConsistentWillmore::value_and_gradient(self, x, gradient)
    }
}

/// What a flow minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum FlowEnergyKind {
    /// The cotan Willmore energy `W_cot`.
    #[default]
    Cotan,
    /// The consistent `W_h` alone.
    Hp,
    /// `W_cot + c·W_h`.
    Mixed,
}

impl FlowEnergyKind {
    /// All kinds.
    pub const ALL: [FlowEnergyKind; 3] = [
        FlowEnergyKind::Cotan,
        FlowEnergyKind::Hp,
        FlowEnergyKind::Mixed,
    ];

    /// `cotan`, `hp` or `mixed` (the command line's names).
    pub fn name(&self) -> &'static str {
        match self {
            FlowEnergyKind::Cotan => "cotan",
            FlowEnergyKind::Hp => "hp",
            FlowEnergyKind::Mixed => "mixed",
        }
    }
}

impl std::fmt::Display for FlowEnergyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FlowEnergyKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        FlowEnergyKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                Error::BadInput(format!(
                    "unknown flow energy '{s}' (expected cotan, hp or mixed)"
                ))
            })
    }
}

/// Exponent α of the hat radius `r = ℓ·(h/ℓ)^α` in the default `mixed` energy.
pub const MIXED_RADIUS_EXPONENT: f64 = 0.5;

/// The `W_h` of the default `mixed` energy with operator `kind`: lumped mass,
/// `r = ℓ·(h/ℓ)^{1/2}` with ℓ = √(area/4π), evaluated on the input and tied to the area.
pub fn mixed_hat_options(kind: LaplacianKind) -> WillmoreOptions {
    WillmoreOptions::new(kind).with_radius(RadiusRule::with_exponent(MIXED_RADIUS_EXPONENT))
}

/// `W_h` with `options` as a flow energy (see [`ConsistentWillmore::from_options`]).
pub fn consistent_energy(mesh: &TriMesh, options: &WillmoreOptions) -> Result<ConsistentWillmore> {
    ConsistentWillmore::from_options(mesh, options)
}

/// `W_cot + hat_weight·W_h` (W_cot with its default vertices: referenced, not on the
/// boundary; W_h with `hat`), named `mixed`. Errors as the two energies' constructors, and
/// on a weight that is not positive and finite.
pub fn mixed_energy(
    mesh: &TriMesh,
    topology: &Topology,
    hat: &WillmoreOptions,
    hat_weight: f64,
) -> Result<WeightedSum> {
    if !(hat_weight > 0.0 && hat_weight.is_finite()) {
        return Err(Error::BadInput(format!(
            "the weight of W_h must be positive and finite (got {hat_weight})"
        )));
    }
    let cot = CotanWillmore::new(mesh, topology)?;
    let hp = ConsistentWillmore::from_options(mesh, hat)?;
    WeightedSum::new(
        "mixed",
        vec![
            (1.0, Box::new(cot) as Box<dyn FlowEnergy>),
            (hat_weight, Box::new(hp) as Box<dyn FlowEnergy>),
        ],
    )
    .ok_or_else(|| Error::BadInput("mixed energy: vertex counts differ".into()))
}

/// The flow energy of `kind` for `mesh`: `cotan` ignores `hat`; `hp` is `W_h` with `hat`;
/// `mixed` is `W_cot + W_h` with `hat` (pass [`mixed_hat_options`] for the default).
pub fn flow_energy(
    mesh: &TriMesh,
    topology: &Topology,
    kind: FlowEnergyKind,
    hat: &WillmoreOptions,
) -> Result<Box<dyn FlowEnergy>> {
    Ok(match kind {
        FlowEnergyKind::Cotan => Box::new(CotanWillmore::new(mesh, topology)?),
        FlowEnergyKind::Hp => Box::new(ConsistentWillmore::from_options(mesh, hat)?),
        FlowEnergyKind::Mixed => Box::new(mixed_energy(mesh, topology, hat, 1.0)?),
    })
}
