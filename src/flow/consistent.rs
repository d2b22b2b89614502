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

use super::energy::MonitorEnergy;
use crate::energy::willmore::{willmore_energy, WillmoreEnergy, WillmoreOptions};
use crate::operators::belkin::HeatTime;
use crate::operators::radius::{RadiusRule, ReferenceLength};
use crate::{Result, TriMesh, Vec3};

/// `W_h` at any positions of one connectivity, with the radius fixed at the start.
#[derive(Clone, Debug)]
pub struct ConsistentMonitor {
    scratch: TriMesh,
    options: WillmoreOptions,
    area0: f64,
    radius0: Option<f64>,
    heat0: Option<f64>,
    tie_to_area: bool,
    initial: WillmoreEnergy,
}

impl ConsistentMonitor {
    /// Prepare the monitor for `mesh` (its positions fix the radius) with `options`.
    /// Errors as [`willmore_energy`] (bad radius parameters, no faces, non-finite input).
    pub fn new(mesh: &TriMesh, options: WillmoreOptions) -> Result<Self> {
        let initial = willmore_energy(mesh, &options)?;
        let tie_to_area = matches!(
            options.laplacian.radius,
            RadiusRule::Scaled {
                reference_length: ReferenceLength::SphereEquivalent,
                ..
            }
        );
        Ok(ConsistentMonitor {
            scratch: mesh.clone(),
            options,
            area0: mesh.area(),
            radius0: initial.curvature.radius,
            heat0: initial.curvature.heat_t,
            tie_to_area,
            initial,
        })
    }

    /// The energy of the input, with its radius, used vertices and mesh size.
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

    /// `W_h` at positions `x` with its details; errors as [`willmore_energy`].
    pub fn evaluate(&mut self, x: &[Vec3]) -> Result<WillmoreEnergy> {
        self.scratch.positions.copy_from_slice(x);
        let options = self.options_for(self.scratch.area());
        willmore_energy(&self.scratch, &options)
    }
}

impl MonitorEnergy for ConsistentMonitor {
    /// `W_h` at `x`; NaN where it cannot be evaluated (a degenerate or non-finite mesh).
    fn value(&mut self, x: &[Vec3]) -> f64 {
        if x.len() != self.scratch.num_vertices() {
            return f64::NAN;
        }
        self.evaluate(x).map_or(f64::NAN, |w| w.energy)
    }
}
