//! The monitored consistent Willmore energy `W_h` (DESIGN §2, the operators of
//! [`crate::operators::laplacian`]) as a [`MonitorEnergy`]: the `willmore_energy` column of
//! the flow's records.
//!
//! The hat radius (and Belkin's heat parameter) is evaluated once, on the input, and then
//! follows the surface's size only: `r(X) = r₀·√(area(X)/area₀)` (and `t(X) = t₀·area(X)/
//! area₀`) when the rule's reference length is the default `√(area/4π)`, so the monitored
//! figure is scale invariant like W and does not jump when the mesh size h (a maximum over
//! triangles) changes during the flow. With a fixed reference length or an absolute radius
//! the radius stays as given.
//!
//! Memory: with the hats (`hp`, `hp-sym`) and the lumped mass — the default — the value at
//! each step is computed by a [`ConsistentWillmore`] kept for the whole run (same
//! connectivity, same radius, its grid and columns reused), so a step allocates nothing
//! (`tests/flow_memory.rs`); it equals [`willmore_energy`]'s to rounding
//! (`tests/flow_monitor.rs`). The other operators and the consistent mass build the
//! operator afresh at each step ([`ConsistentMonitor::evaluate`]).
//!
//! The input's value is computed once, by [`ConsistentMonitor::new`]: asked again for the
//! input's positions (a flow's or the denoiser's initial record), the monitor returns it
//! instead of evaluating the hats a second time (at 655k vertices one evaluation is several
//! seconds).

use super::energy::MonitorEnergy;
use crate::energy::willmore::{willmore_energy, MassKind, WillmoreEnergy, WillmoreOptions};
use crate::energy::willmore_gradient::{ConsistentWillmore, RadiusMode};
use crate::operators::belkin::HeatTime;
use crate::operators::radius::{RadiusRule, ReferenceLength};
use crate::{Result, TriMesh, Vec3};

/// `W_h` at any positions of one connectivity, with the radius fixed at the start.
#[derive(Clone, Debug)]
pub struct ConsistentMonitor {
    scratch: TriMesh,
    /// The input's positions, whose energy is `initial`.
    positions0: Vec<Vec3>,
    options: WillmoreOptions,
    area0: f64,
    radius0: Option<f64>,
    heat0: Option<f64>,
    tie_to_area: bool,
    initial: WillmoreEnergy,
    /// `hp`/`hp-sym` with the lumped mass: the value with reused buffers.
    hats: Option<ConsistentWillmore>,
}

impl ConsistentMonitor {
    /// Prepare the monitor for `mesh` (its positions fix the radius) with `options`.
    /// Errors as [`willmore_energy`] (bad radius parameters, no faces, non-finite input).
    pub fn new(mesh: &TriMesh, options: WillmoreOptions) -> Result<Self> {
        let mut initial = willmore_energy(mesh, &options)?;
        // Only the figures are kept: the per-vertex arrays (65 bytes a vertex) are not
        // needed for the rest of a run.
        let c = &mut initial.curvature;
        (c.vectors, c.signed, c.normals, c.used, c.mass) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let tie_to_area = matches!(
            options.laplacian.radius,
            RadiusRule::Scaled {
                reference_length: ReferenceLength::SphereEquivalent,
                ..
            }
        );
        let radius0 = initial.curvature.radius;
        let hats = match radius0 {
            Some(r) if options.laplacian.kind.uses_hats() && options.mass == MassKind::Lumped => {
                Some(ConsistentWillmore::new(
                    mesh,
                    options.laplacian.kind,
                    r,
                    RadiusMode::Fixed,
                )?)
            }
            _ => None,
        };
        Ok(ConsistentMonitor {
            scratch: mesh.clone(),
            positions0: mesh.positions.clone(),
            options,
            area0: mesh.area(),
            radius0,
            heat0: initial.curvature.heat_t,
            tie_to_area,
            initial,
            hats,
        })
    }

    /// The energy of the input, with its radius, used vertices and mesh size (its
    /// per-vertex arrays — vectors, signed curvature, normals, used flags, masses — are
    /// empty: call [`willmore_energy`] for them).
    pub fn initial(&self) -> &WillmoreEnergy {
        &self.initial
    }

    /// The options in force for a surface of the given area.
    fn options_for(&self, area: f64) -> WillmoreOptions {
        let mut options = self.options;
        let ratio = if self.tie_to_area && self.area0 > 0.0 && area > 0.0 {
            area / self.area0
        } else {
            1.0
        };
        if let Some(r) = self.radius0 {
            options.laplacian.radius = RadiusRule::Absolute(r * ratio.sqrt());
        }
        if let Some(t) = self.heat0 {
            options.laplacian.heat = HeatTime::Absolute(t * ratio);
        }
        options
    }

    /// `W_h` at positions `x` with its details (mean curvature vectors, normals, used
    /// vertices: this builds the operator afresh); errors as [`willmore_energy`].
    pub fn evaluate(&mut self, x: &[Vec3]) -> Result<WillmoreEnergy> {
        self.scratch.positions.copy_from_slice(x);
        let options = self.options_for(self.scratch.area());
        willmore_energy(&self.scratch, &options)
    }

    /// `W_h` at positions `x` (the number only); NaN where it cannot be evaluated. With the
    /// hats and the lumped mass this reuses one evaluator's buffers and allocates nothing
    /// after the first call; otherwise it is [`ConsistentMonitor::evaluate`]'s energy.
    pub fn energy(&mut self, x: &[Vec3]) -> f64 {
        if x.len() != self.scratch.num_vertices() {
            return f64::NAN;
        }
        if x == self.positions0.as_slice() {
            return self.initial.energy;
        }
        if self.hats.is_none() {
            return self.evaluate(x).map_or(f64::NAN, |w| w.energy);
        }
        self.scratch.positions.copy_from_slice(x);
        let options = self.options_for(self.scratch.area());
        match (self.hats.as_mut(), options.laplacian.radius) {
            (Some(hats), RadiusRule::Absolute(r)) => hats.value_at_radius(x, r),
            _ => f64::NAN,
        }
    }
}

impl MonitorEnergy for ConsistentMonitor {
    /// `W_h` at `x`; NaN where it cannot be evaluated (a degenerate or non-finite mesh).
    fn value(&mut self, x: &[Vec3]) -> f64 {
        self.energy(x)
    }
}
