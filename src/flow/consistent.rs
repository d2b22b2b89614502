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
use crate::energy::willmore::{
    willmore_energy, MassKind, MeanCurvature, WillmoreEnergy, WillmoreOptions,
};
use crate::energy::willmore_gradient::{ConsistentWillmore, RadiusMode};
use crate::mesh::validate::is_zero_area;
use crate::operators::belkin::HeatTime;
use crate::operators::lumped_mass;
use crate::operators::radius::RadiusRule;
use crate::{Result, TriMesh, Vec3};

/// `W_h` at any positions of one connectivity, with the radius fixed at the start.
#[derive(Clone, Debug)]
pub struct ConsistentMonitor {
    /// How a step's value is computed.
    evaluator: Evaluator,
    /// The input's positions: asked for them, the monitor returns `initial`.
    positions0: Vec<Vec3>,
    options: WillmoreOptions,
    scaling: Scaling,
    initial: WillmoreEnergy,
}

/// How the input's radius and heat parameter follow the area.
#[derive(Clone, Copy, Debug)]
struct Scaling {
    area0: f64,
    radius0: Option<f64>,
    heat0: Option<f64>,
    tie_to_area: bool,
}

impl Scaling {
    /// `options` with the radius `r₀·√(area/area₀)` and the heat parameter
    /// `t₀·area/area₀` (the ratio is 1 unless tied to the area).
    fn options_at(&self, options: &WillmoreOptions, area: f64) -> WillmoreOptions {
        let ratio = if self.tie_to_area && self.area0 > 0.0 && area > 0.0 {
            area / self.area0
        } else {
            1.0
        };
        let mut options = *options;
        if let Some(r) = self.radius0 {
            options.laplacian.radius = RadiusRule::Absolute(r * ratio.sqrt());
        }
        if let Some(t) = self.heat0 {
            options.laplacian.heat = HeatTime::Absolute(t * ratio);
        }
        options
    }
}

/// The value at a step: the reused hat evaluator (the default: hats and the lumped mass),
/// or the operator built afresh on a copy of the mesh (the other operators, the consistent
/// mass). The hat evaluator keeps the connectivity itself, so the monitor holds no second
/// copy of the mesh (72 bytes a vertex).
#[derive(Clone, Debug)]
enum Evaluator {
    Hats(Box<ConsistentWillmore>),
    Rebuild(TriMesh),
}

impl ConsistentMonitor {
    /// Prepare the monitor for `mesh` (its positions fix the radius) with `options`.
    /// Errors as [`willmore_energy`] (bad radius parameters, no faces, non-finite input).
    ///
    /// With the hats and the lumped mass the input's value comes from the hat evaluator the
    /// steps reuse: one pass over the hats instead of two, and no cotan
    /// matrix, normals or second grid (at 655k vertices, about a second).
    pub fn new(mesh: &TriMesh, options: WillmoreOptions) -> Result<Self> {
        Self::with_boundary(mesh, options, None)
    }

    /// As [`ConsistentMonitor::new`], with `is_boundary` the mesh's boundary vertices when
    /// known ([`crate::mesh::Topology::is_boundary_vertex`]; `None`: computed here).
    pub fn with_boundary(
        mesh: &TriMesh,
        options: WillmoreOptions,
        is_boundary: Option<&[bool]>,
    ) -> Result<Self> {
        let mode = RadiusMode::for_rule(&options.laplacian.radius);
        let tie_to_area = mode == RadiusMode::TiedToArea;
        let area0 = mesh.area();
        let hats_apply = options.laplacian.kind.uses_hats() && options.mass == MassKind::Lumped;
        let (evaluator, initial) = if hats_apply {
            // A tied radius on a mesh without area fails here and takes the rebuild path,
            // whose errors are willmore_energy's.
            match hat_initial(mesh, &options, mode, is_boundary) {
                Some((hats, initial)) => (Evaluator::Hats(Box::new(hats)), initial),
                None => rebuilt_initial(mesh, &options)?,
            }
        } else {
            rebuilt_initial(mesh, &options)?
        };
        Ok(ConsistentMonitor {
            evaluator,
            positions0: mesh.positions.clone(),
            options,
            scaling: Scaling {
                area0,
                radius0: initial.curvature.radius,
                heat0: initial.curvature.heat_t,
                tie_to_area,
            },
            initial,
        })
    }

    /// The input's `W_h` with everything [`willmore_energy`] reports (its per-vertex arrays
    /// — 𝐇, normals, masses — are emptied; the figures, radius, h and counts are kept).
    pub fn initial(&self) -> &WillmoreEnergy {
        &self.initial
    }

    /// `W_h` at positions `x` (same connectivity), with everything [`willmore_energy`]
    /// reports, the operator built afresh.
    pub fn evaluate(&mut self, x: &[Vec3]) -> Result<WillmoreEnergy> {
        let (scaling, options) = (self.scaling, self.options);
        let owned;
        let mesh = match &mut self.evaluator {
            Evaluator::Rebuild(scratch) => {
                scratch.positions.copy_from_slice(x);
                &*scratch
            }
            Evaluator::Hats(hats) => {
                owned = TriMesh::new(x.to_vec(), hats.faces());
                &owned
            }
        };
        let options = scaling.options_at(&options, mesh.area());
        willmore_energy(mesh, &options)
    }

    /// `W_h` at positions `x`: the input's value for the input's positions, otherwise the
    /// reused hat evaluator (or, for the other operators, [`ConsistentMonitor::evaluate`]);
    /// NaN where it cannot be evaluated or `x` has the wrong length.
    pub fn energy(&mut self, x: &[Vec3]) -> f64 {
        if x.len() != self.positions0.len() {
            return f64::NAN;
        }
        if x == self.positions0.as_slice() {
            return self.initial.energy;
        }
        match &mut self.evaluator {
            Evaluator::Hats(hats) => hats.value(x),
            Evaluator::Rebuild(_) => self.evaluate(x).map_or(f64::NAN, |w| w.energy),
        }
    }
}

impl MonitorEnergy for ConsistentMonitor {
    /// `W_h` at `x`; NaN where it cannot be evaluated (a degenerate or non-finite mesh).
    fn value(&mut self, x: &[Vec3]) -> f64 {
        self.energy(x)
    }
}

/// The operator built afresh at each step, and the input's `W_h` by [`willmore_energy`]
/// (its per-vertex arrays emptied: only the figures are needed after the first record).
fn rebuilt_initial(
    mesh: &TriMesh,
    options: &WillmoreOptions,
) -> Result<(Evaluator, WillmoreEnergy)> {
    let mut initial = willmore_energy(mesh, options)?;
    let c = &mut initial.curvature;
    (c.vectors, c.signed, c.normals, c.used, c.mass) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    Ok((Evaluator::Rebuild(mesh.clone()), initial))
}

/// The hat evaluator for `mesh` with `options` (hats, lumped mass; radius from the rule on
/// `mesh`, following `mode`) and the input's `W_h` from it, with the figures
/// [`willmore_energy`] reports (its per-vertex arrays left empty). The value equals
/// [`willmore_energy`]'s to rounding: the same sums in another order. `None` where the
/// evaluator cannot be built or gives no finite value: the caller then takes
/// [`willmore_energy`]'s path, with its errors.
fn hat_initial(
    mesh: &TriMesh,
    options: &WillmoreOptions,
    mode: RadiusMode,
    is_boundary: Option<&[bool]>,
) -> Option<(ConsistentWillmore, WillmoreEnergy)> {
    let rule = options.laplacian.radius;
    let h = rule.mesh_size(mesh);
    // The area as `Laplacian::new` sums it, so that the radius is the same to the bit.
    let area: f64 = lumped_mass(mesh).iter().sum();
    let radius = rule.radius_for(h, area).ok()?;
    let kind = options.laplacian.kind;
    let mut hats = ConsistentWillmore::with_boundary(mesh, kind, radius, mode, is_boundary).ok()?;
    let energy = hats.value(&mesh.positions);
    if !energy.is_finite() {
        return None;
    }
    let last = *hats.last_evaluation();
    // Until the first step the denoiser or the flow runs with its own buffers: the grid and
    // kernel sums of this evaluation would only raise the peak (2.6M vertices: +270 MiB).
    hats.release_pass_buffers();
    let curvature = MeanCurvature {
        laplacian: options.laplacian.kind,
        vectors: Vec::new(),
        signed: Vec::new(),
        normals: Vec::new(),
        used: Vec::new(),
        vertices_used: last.vertices_used,
        referenced_vertices: last.vertices_used + last.vertices_left_out,
        mass: Vec::new(),
        radius: Some(radius),
        heat_t: None,
        support_radius: radius,
        mesh_size_h: h,
        degenerate_faces: (0..mesh.num_faces())
            .filter(|&f| is_zero_area(mesh, f))
            .count(),
        mean_neighbours: last.mean_neighbours,
    };
    let initial = WillmoreEnergy {
        energy,
        mass_kind: MassKind::Lumped,
        curvature,
    };
    Some((hats, initial))
}
