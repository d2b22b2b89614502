//! The fairing defaults: how much to fair, chosen from the mesh's own scale.
//!
//! Willmore flow run to convergence turns every closed genus-0 mesh into a round sphere, so
//! without user constraints (nothing held but the boundary of an open mesh) the default is
//! a **bounded** amount of fairing: flow time `T = (L·ē)⁴` with `ē` the mean edge length and
//! `L` the smoothing length in edge lengths ([`DEFAULT_SMOOTHING_LENGTH`]). W is scale
//! invariant and its flow has units length⁴/time, so bumps narrower than a few `L·ē` are
//! flattened and wider shape is kept, on any mesh of any size. With user constraints (held
//! vertices, a region, a hole patch) the default runs **to convergence**.
//!
//! Both start with one linear implicit bi-Laplacian step `(M + τ·½SM⁻¹S) x = M x₀` with
//! `τ = (L·ē)⁴` (DESIGN §4's measured recipe, confirmed by this crate's own measurements, see
//! the README), kept only if it lowers the flow energy, and then run the nonlinear flow
//! ([`ImplicitFlow`]) for another `(L·ē)⁴` (bounded) or to convergence. The linear step
//! removes the edge-scale noise the nonlinear flow stalls on (sliver meshes) and shrinks
//! curved features of radius ρ by about `2τ/ρ⁴`; the scale-invariant flow does not shrink
//! but rounds; the two together kept the volume best on every mesh measured.
//! [`Method::Lbfgs`] minimises the energy directly ([`minimize_lbfgs`]).

use super::constraints::Constraints;
use super::energy::{FlowEnergy, MonitorEnergy};
use super::implicit::{FlowOptions, ImplicitFlow};
use super::interrupt::Interrupt;
use super::lbfgs::{minimize_lbfgs, LbfgsOptions};
use super::monitor::FlowObserver;
use super::report::FlowReport;
use super::step_solver::LinearSolver;
use crate::mesh::measures::mean_edge_length;
use crate::mesh::Topology;
use crate::{Error, Result, TriMesh};
use std::time::Duration;

/// Default smoothing length `L`, in mean edge lengths: linear step τ and flow time `(L·ē)⁴`
/// each. Measured (README, `tests/flow_measure.rs`): on a ±1% noisy icosphere L5 it cuts
/// the radial spread 7.2× with a volume change of 1e-6 and moves the round sphere by
/// 1.3e-4 of its radius; L = 2 gives 9.6× but alters coarse real meshes twice as much
/// (spot: volume −2.9% instead of −1.6%).
pub const DEFAULT_SMOOTHING_LENGTH: f64 = 1.5;

/// How much to fair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Extent {
    /// Bounded without user constraints, to convergence with them.
    #[default]
    Auto,
    /// Flow time `(L·ē)⁴` (the linear step included).
    Bounded,
    /// Until the energy stops decreasing (or a step or time limit).
    Converge,
}

/// The minimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// The implicit flow `(M + τB) Δ = −τ g` with Armijo step control.
    #[default]
    Implicit,
    /// argmin's L-BFGS with a More–Thuente line search.
    Lbfgs,
}

/// User-level fairing options (scale-free: lengths in mean edge lengths).
#[derive(Clone, Debug, PartialEq)]
pub struct FairingOptions {
    /// How much to fair.
    pub extent: Extent,
    /// Smoothing length `L` in mean edge lengths (bounded fairing: flow time `(L·ē)⁴`; also
    /// the τ of the linear step).
    pub smoothing_length: f64,
    /// Start with the linear bi-Laplacian step.
    pub linear_step: bool,
    /// Maximum number of steps (or L-BFGS iterations).
    pub max_steps: usize,
    /// Initial time step in units of `ē⁴`.
    pub tau0: f64,
    /// Relative energy decrease below which a converging run stops.
    pub rel_tol: f64,
    /// Wall-clock limit.
    pub time_limit: Option<Duration>,
    /// A stop request from another thread (e.g. a Ctrl-C handler).
    pub interrupt: Option<Interrupt>,
    /// Move vertices along their normals only ([`FlowOptions::normal_only`]; the implicit
    /// flow only, L-BFGS ignores it).
    pub normal_only: bool,
    /// The minimiser.
    pub method: Method,
    /// Let faer use rayon in the factorisation (the sequential code was faster on 2 cores).
    pub parallel_factorization: bool,
    /// How each step's system is solved (default [`LinearSolver::Auto`]: iterative for
    /// bounded runs, direct for runs to convergence).
    pub solver: LinearSolver,
}

impl Default for FairingOptions {
    fn default() -> Self {
        FairingOptions {
            extent: Extent::Auto,
            smoothing_length: DEFAULT_SMOOTHING_LENGTH,
            linear_step: true,
            max_steps: 200,
            tau0: 1.0,
            rel_tol: 1e-6,
            time_limit: None,
            interrupt: None,
            normal_only: false,
            method: Method::Implicit,
            parallel_factorization: false,
            solver: LinearSolver::Auto,
        }
    }
}

/// What [`plan_fairing`] decided, in the mesh's units.
#[derive(Clone, Debug, PartialEq)]
pub struct FairingPlan {
    /// Mean edge length ē.
    pub mean_edge_length: f64,
    /// Object length ℓ = √(area/4π) (τ is capped at ℓ⁴).
    pub length: f64,
    /// True for bounded fairing, false for a run to convergence.
    pub bounded: bool,
    /// The implicit flow's options.
    pub flow: FlowOptions,
    /// The L-BFGS options.
    pub lbfgs: LbfgsOptions,
    /// The minimiser.
    pub method: Method,
}

/// Turn scale-free options into options in the mesh's units.
pub fn plan_fairing(
    mesh: &TriMesh,
    topology: &Topology,
    constraints: &Constraints,
    options: &FairingOptions,
) -> Result<FairingPlan> {
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !positive(options.smoothing_length) {
        return Err(Error::BadInput(format!(
            "smoothing length must be positive (got {})",
            options.smoothing_length
        )));
    }
    if !positive(options.tau0) {
        return Err(Error::BadInput(format!(
            "initial τ must be positive (got {})",
            options.tau0
        )));
    }
    if options.rel_tol.is_nan() || options.rel_tol < 0.0 {
        return Err(Error::BadInput(format!(
            "tolerance must be non-negative (got {})",
            options.rel_tol
        )));
    }
    let edge = mean_edge_length(mesh, topology);
    let area = mesh.area();
    if !positive(edge) || !positive(area) {
        return Err(Error::BadInput(
            "fairing needs a mesh with edges of positive length and positive area".into(),
        ));
    }
    let length = (area / (4.0 * std::f64::consts::PI)).sqrt();
    let bounded = match options.extent {
        Extent::Auto => !constraints.user_constraints,
        Extent::Bounded => true,
        Extent::Converge => false,
    };
    let smoothing_time = (options.smoothing_length * edge).powi(4);
    if !positive(smoothing_time) {
        return Err(Error::BadInput(format!(
            "smoothing length {:e} with mean edge {edge:e} gives the flow time (L·ē)⁴ = {smoothing_time:e}, outside the floating-point range",
            options.smoothing_length
        )));
    }
    let mut flow = FlowOptions::for_scale(edge, length);
    flow.tau0 = options.tau0 * edge.powi(4);
    flow.tau_max = flow.tau_max.max(flow.tau0);
    flow.max_steps = options.max_steps;
    flow.rel_tol = options.rel_tol;
    flow.time_limit = options.time_limit;
    flow.interrupt = options.interrupt.clone();
    flow.normal_only = options.normal_only;
    flow.parallel_factorization = options.parallel_factorization;
    flow.solver = options.solver;
    flow.linear_step_tau = options.linear_step.then_some(smoothing_time);
    if bounded {
        // Each connected component is faired for its own (L·ē_c)⁴.
        flow.time_scale = component_time_scale(mesh, topology, edge);
        // The linear step's τ and the nonlinear flow's time, each (L·ē)⁴.
        flow.max_flow_time = if options.linear_step {
            2.0 * smoothing_time
        } else {
            smoothing_time
        };
    }
    let lbfgs = LbfgsOptions {
        max_steps: options.max_steps,
        rel_tol: options.rel_tol.max(1e-12),
        time_limit: options.time_limit,
        interrupt: options.interrupt.clone(),
        ..LbfgsOptions::default()
    };
    Ok(FairingPlan {
        mean_edge_length: edge,
        length,
        bounded,
        flow,
        lbfgs,
        method: options.method,
    })
}

/// Per-vertex time scale `σ = (ē_c/ē)⁴` with `ē_c` the mean edge length of the vertex's
/// connected component and `ē` the whole mesh's, so that bounded fairing gives every
/// component the flow time `(L·ē_c)⁴` of its own resolution (a flow time `(L·ē)⁴` would
/// over-fair a component finer than the mean by `(ē/ē_c)⁴`). `None` when there is one
/// component or all have the same mean edge length.
pub fn component_time_scale(mesh: &TriMesh, topology: &Topology, edge: f64) -> Option<Vec<f64>> {
    let k = topology.num_components;
    if k < 2 || !(edge.is_finite() && edge > 0.0) {
        return None;
    }
    let mut total = vec![0.0f64; k];
    let mut count = vec![0usize; k];
    for &[a, b] in &topology.edges {
        let c = topology.vertex_component[a];
        total[c] += (mesh.positions[a] - mesh.positions[b]).norm();
        count[c] += 1;
    }
    let sigma: Vec<f64> = (0..k)
        .map(|c| {
            let s = (total[c] / count[c].max(1) as f64 / edge).powi(4);
            if s.is_finite() && s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    if sigma.iter().all(|&s| (s - 1.0).abs() <= 1e-12) {
        return None;
    }
    Some(
        topology
            .vertex_component
            .iter()
            .map(|&c| sigma.get(c).copied().unwrap_or(1.0))
            .collect(),
    )
}

/// Fair `mesh` in place (vertex positions only; held vertices bitwise unchanged) by
/// minimising `energy` as planned by [`plan_fairing`]. [`Method::Lbfgs`] minimises the
/// energy directly (no linear step, no flow-time bound: L-BFGS has no notion of time).
pub fn fair(
    mesh: &mut TriMesh,
    topology: &Topology,
    constraints: &Constraints,
    energy: &mut dyn FlowEnergy,
    options: &FairingOptions,
    monitor: Option<&mut dyn MonitorEnergy>,
    observer: &mut dyn FlowObserver,
) -> Result<(FlowReport, FairingPlan)> {
    let plan = plan_fairing(mesh, topology, constraints, options)?;
    let report = match plan.method {
        Method::Implicit => {
            let mut flow = ImplicitFlow::new(
                mesh,
                topology,
                constraints,
                plan.flow.parallel_factorization,
            )?;
            flow.run(&mut mesh.positions, energy, &plan.flow, monitor, observer)?
        }
        Method::Lbfgs => minimize_lbfgs(
            &mut mesh.positions,
            energy,
            constraints,
            &plan.lbfgs,
            monitor,
            observer,
        )?,
    };
    Ok((report, plan))
}

/// Fair `mesh` with every default of the Willmore flow (`fair IN -o OUT --smoothing-length
/// 1.5`; the command's own default is the denoiser, [`crate::denoise::denoise_mesh`]): the
/// cotan Willmore energy as the flow energy, the
/// consistent `W_h` (`hp`, default radius rule) as the monitored energy, boundary and
/// unreferenced vertices held, [`FairingOptions::default`]. Meshes with non-manifold edges
/// or inconsistent orientation are refused; pinched vertices are held.
pub fn fair_default(mesh: &mut TriMesh) -> Result<FlowReport> {
    use crate::energy::willmore::WillmoreOptions;
    use crate::operators::laplacian::LaplacianKind;
    let topology = Topology::build(mesh);
    topology.require_manifold_edges("fairing")?;
    let constraints = Constraints::new(mesh, &topology);
    let mut energy = crate::energy::cotan_willmore::CotanWillmore::new(mesh, &topology)?;
    let mut monitor =
        super::consistent::ConsistentMonitor::new(mesh, WillmoreOptions::new(LaplacianKind::Hp))?;
    let (report, _) = fair(
        mesh,
        &topology,
        &constraints,
        &mut energy,
        &FairingOptions::default(),
        Some(&mut monitor),
        &mut super::monitor::NoObserver,
    )?;
    Ok(report)
}
