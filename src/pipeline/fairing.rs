//! `fair IN -o OUT` on a mesh in memory: [`FairJob::prepare`] checks the settings and
//! plans the run, [`FairJob::run`] denoises or runs the Willmore flow exactly as the
//! command does, and [`summary_json`] is the command's `--json` object.

use super::settings::{describe_radius, FairSettings};
use crate::denoise::{denoise_with_guide, DenoiseOptions, DenoisePlan, DenoiseRun};
use crate::energy::cotan_willmore::default_energy_vertices;
use crate::energy::willmore::{willmore_energy, MeanCurvature, WillmoreOptions};
use crate::flow::consistent_energy::{flow_energy, mixed_hat_options, FlowEnergyKind};
use crate::flow::LinearSolver;
use crate::flow::{
    fair as run_fairing, plan_fairing, ConsistentMonitor, Constraints, Extent, FairingOptions,
    FairingPlan, FlowObserver, FlowReport, Interrupt, Method, MonitorEnergy, NoObserver,
};
use crate::mesh::Topology;
use crate::operators::radius::RadiusRule;
use crate::{Result, TriMesh};
use serde_json::json;
use std::time::Instant;

/// What the report says about the monitored energy W_h.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonitorInfo {
    /// The hat radius fixed on the input (`None` for operators without hats).
    pub radius: Option<f64>,
    /// Vertices whose terms enter W_h.
    pub vertices_used: usize,
    /// Vertices left out of W_h (their hats reach the boundary).
    pub vertices_left_out: usize,
}

/// What only a finished run knows about its energies.
#[derive(Clone, Debug)]
pub struct FlowDetails {
    /// Vertices whose terms enter the minimised energy.
    pub vertices_used: usize,
    /// The monitored W_h.
    pub monitor: MonitorInfo,
    /// The denoiser's plan, when it ran instead of the flow.
    pub denoise: Option<DenoisePlan>,
    /// Seconds spent building the flow energy and the monitor (the input's W_h).
    pub energies_seconds: f64,
}

/// Wall-clock seconds of a run's phases (the `phase_seconds` of `--json`): where a large
/// run's time goes besides the flow itself. `read` and `write` are 0 for a mesh given in
/// memory.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhaseSeconds {
    /// Reading and welding the input.
    pub read: f64,
    /// Topology, validation, constraints and the fairing plan.
    pub prepare: f64,
    /// Building the flow energy and the monitor (the input's W_h).
    pub energies: f64,
    /// The denoising (its plan included) or the flow: the report's `seconds`.
    pub flow: f64,
    /// Writing the output and the log, plot and snapshot files.
    pub write: f64,
}

/// A run that ended (whatever stopped it).
#[derive(Clone, Debug)]
pub struct FairDone {
    /// The faired mesh (same vertex order and faces as the input).
    pub mesh: TriMesh,
    /// Energies, steps, stop reason, timings.
    pub report: FlowReport,
    /// What the report adds for a finished run.
    pub details: FlowDetails,
}

/// A fairing checked and planned, ready to run (on any thread).
#[derive(Debug)]
pub struct FairJob {
    mesh: TriMesh,
    topology: Topology,
    constraints: Constraints,
    settings: FairSettings,
    options: FairingOptions,
    plan: FairingPlan,
}

impl FairJob {
    /// Check `settings` ([`FairSettings::validate`]) and the mesh (a consistent orientation,
    /// and for the flow manifold edges; pinched vertices, and for the denoiser the vertices
    /// of non-manifold edges, are allowed and held), build the
    /// constraints (`fix`, `region`, `fixed_rings`, the boundary) and plan the run. Bad
    /// values fail here, before any work, with the command line's messages.
    pub fn prepare(
        mesh: TriMesh,
        settings: &FairSettings,
        interrupt: Option<Interrupt>,
    ) -> Result<FairJob> {
        settings.validate()?;
        let topology = Topology::build(&mesh);
        if settings.runs_flow() {
            topology.require_manifold_edges("fairing")?;
        } else {
            topology.require_consistent_orientation("denoising")?;
        }
        let constraints = constraints(&mesh, &topology, settings)?;
        let options = fairing_options(settings, interrupt);
        let plan = plan_fairing(&mesh, &topology, &constraints, &options)?;
        Ok(FairJob {
            mesh,
            topology,
            constraints,
            settings: settings.clone(),
            options,
            plan,
        })
    }

    /// The plan (mean edge length, bounded or not, the minimiser).
    pub fn plan(&self) -> &FairingPlan {
        &self.plan
    }

    /// The mesh's connectivity.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// The held and free vertices.
    pub fn constraints(&self) -> &Constraints {
        &self.constraints
    }

    /// The input mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// Denoise, or run the flow when a flow option is given, as the command does. The
    /// wall-clock limit is what is left of `deadline` when the work starts (`None`: the
    /// settings' `time_limit` from now). `on_monitor` sees the monitored W_h of the input
    /// before any step (the command warns about the radius there); `observer` every step.
    pub fn run(
        self,
        deadline: Option<Instant>,
        observer: &mut dyn FlowObserver,
        on_monitor: &mut dyn FnMut(&MeanCurvature, &MonitorInfo),
    ) -> Result<FairDone> {
        let FairJob {
            mut mesh,
            topology,
            constraints,
            settings,
            mut options,
            plan: _,
        } = self;
        let started = Instant::now();
        let kind = settings.energy_kind();
        let hat_options = flow_hat_options(&settings);
        let mut energy = flow_energy(&mesh, &topology, kind, &hat_options)?;
        let vertices_used = energy_vertices_used(&mesh, &topology, kind, &hat_options)?;
        // The monitored willmore_energy: W_h with the chosen operator, radius fixed on the input.
        let mut monitor = ConsistentMonitor::with_boundary(
            &mesh,
            WillmoreOptions::new(settings.laplacian).with_radius(settings.radius),
            Some(&topology.is_boundary_vertex),
        )?;
        let initial = &monitor.initial().curvature;
        let monitor_info = MonitorInfo {
            radius: initial.radius,
            vertices_used: initial.vertices_used,
            vertices_left_out: monitor.initial().vertices_left_out(),
        };
        on_monitor(initial, &monitor_info);
        let energies_seconds = started.elapsed().as_secs_f64();
        options.time_limit = match deadline {
            Some(d) => Some(d.saturating_duration_since(Instant::now())),
            None => settings.time_limit,
        };
        let monitor = Some(&mut monitor as &mut dyn MonitorEnergy);
        let (report, denoise_plan) = if settings.runs_flow() {
            let (report, _) = run_fairing(
                &mut mesh,
                &topology,
                &constraints,
                energy.as_mut(),
                &options,
                monitor,
                observer,
            )?;
            (report, None)
        } else {
            let (report, plan) = run_denoiser(
                &mut mesh,
                &topology,
                &constraints,
                energy.as_mut(),
                &options,
                monitor,
                observer,
            )?;
            (report, Some(plan))
        };
        Ok(FairDone {
            mesh,
            report,
            details: FlowDetails {
                vertices_used,
                monitor: monitor_info,
                denoise: denoise_plan,
                energies_seconds,
            },
        })
    }
}

/// How many vertices the flow energy uses: W_h's own count for the consistent energy, else
/// W_cot's selection (counted without building a second copy of its buffers).
fn energy_vertices_used(
    mesh: &TriMesh,
    topology: &Topology,
    kind: FlowEnergyKind,
    hat_options: &WillmoreOptions,
) -> Result<usize> {
    Ok(match kind {
        FlowEnergyKind::Hp => willmore_energy(mesh, hat_options)?.curvature.vertices_used,
        _ => default_energy_vertices(mesh, topology)
            .iter()
            .filter(|&&u| u)
            .count(),
    })
}

/// The default run: plan the denoising (noise gauge, guide shape) and denoise, with the
/// flow's time limit and interrupt. The plan's time is part of the report's `seconds`, so
/// the phases add up to the command.
fn run_denoiser(
    mesh: &mut TriMesh,
    topology: &Topology,
    constraints: &Constraints,
    energy: &mut dyn crate::flow::FlowEnergy,
    options: &FairingOptions,
    monitor: Option<&mut dyn MonitorEnergy>,
    observer: &mut dyn FlowObserver,
) -> Result<(FlowReport, DenoisePlan)> {
    let denoise_options = DenoiseOptions {
        time_limit: options.time_limit,
        interrupt: options.interrupt.clone(),
        ..DenoiseOptions::default()
    };
    let planning = Instant::now();
    let (plan, guide) =
        crate::denoise::plan_with_guide(mesh, topology, constraints.held(), &denoise_options)?;
    let planning = planning.elapsed().as_secs_f64();
    let run = DenoiseRun {
        topology,
        held: constraints.held(),
        plan: &plan,
        first_guide: Some(guide),
    };
    let mut report = denoise_with_guide(mesh, run, energy, monitor, observer)?;
    report.seconds += planning;
    Ok((report, plan))
}

/// Fair `mesh` with `settings` from start to end, as `fair IN -o OUT --json` does between
/// reading and writing: the faired run and the command's `--json` object. The time limit
/// counts from `start` (the command's start; `None`: now).
pub fn fair_mesh(
    mesh: TriMesh,
    settings: &FairSettings,
    interrupt: Option<Interrupt>,
    start: Option<Instant>,
) -> Result<(FairDone, serde_json::Value)> {
    let start = start.unwrap_or_else(Instant::now);
    let deadline = settings.time_limit.and_then(|l| start.checked_add(l));
    let clock = Instant::now();
    let job = FairJob::prepare(mesh, settings, interrupt)?;
    let prepare = clock.elapsed().as_secs_f64();
    let (plan, boundary) = (job.plan().clone(), job.constraints().boundary);
    let done = job.run(deadline, &mut NoObserver, &mut |_, _| {})?;
    let phases = PhaseSeconds {
        prepare,
        energies: done.details.energies_seconds,
        flow: done.report.seconds,
        ..PhaseSeconds::default()
    };
    let value = summary_json(
        settings,
        &done.report,
        &plan,
        boundary,
        Some(&done.details),
        &phases,
    );
    Ok((done, value))
}

/// The always-held vertices (boundary, unreferenced) and the settings' `fix`, `region` and
/// `fixed_rings`.
fn constraints(
    mesh: &TriMesh,
    topology: &Topology,
    settings: &FairSettings,
) -> Result<Constraints> {
    let mut constraints = Constraints::new(mesh, topology);
    if let Some(list) = &settings.fix {
        constraints.hold(list)?;
    }
    if let Some(list) = &settings.region {
        constraints.restrict_to_region(list)?;
    }
    if settings.fixed_rings > 0 {
        constraints.hold_rings_near_boundary(topology, settings.fixed_rings);
    }
    Ok(constraints)
}

/// The library's fairing options for `settings` (the time limit is set when the run
/// starts).
fn fairing_options(settings: &FairSettings, interrupt: Option<Interrupt>) -> FairingOptions {
    FairingOptions {
        extent: if settings.converge {
            Extent::Converge
        } else if settings.smoothing_length.is_some() {
            Extent::Bounded
        } else {
            Extent::Auto
        },
        smoothing_length: settings.smoothing_length_or_default(),
        linear_step: !settings.no_linear_step,
        max_steps: settings.steps,
        tau0: settings.tau,
        rel_tol: settings.tol,
        time_limit: None,
        interrupt,
        normal_only: false,
        method: settings.method.unwrap_or(Method::Implicit),
        parallel_factorization: false,
        solver: settings.solver.unwrap_or(LinearSolver::Auto),
    }
}

/// The hats of W_h in the minimised energy: `mixed` takes W_h at α = ½ (measured best, and
/// cheapest) unless the radius is not the default.
fn flow_hat_options(settings: &FairSettings) -> WillmoreOptions {
    if settings.energy_kind() == FlowEnergyKind::Mixed && settings.radius == RadiusRule::default() {
        mixed_hat_options(settings.laplacian)
    } else {
        WillmoreOptions::new(settings.laplacian).with_radius(settings.radius)
    }
}

/// The command's `--json` object for a run; `details` is `None` for a run abandoned in the
/// middle of a step (what only a finished run knows is then `null`).
pub fn summary_json(
    settings: &FairSettings,
    report: &FlowReport,
    plan: &FairingPlan,
    boundary_vertices: usize,
    details: Option<&FlowDetails>,
    phases: &PhaseSeconds,
) -> serde_json::Value {
    let laplacian = settings.laplacian;
    let finite = |x: f64| x.is_finite().then_some(x);
    let monitor = details.map(|d| &d.monitor);
    let denoised = !settings.runs_flow();
    let bounded_flow = plan.bounded && !denoised;
    let method = match (denoised, plan.method) {
        (true, _) => "denoise",
        (false, Method::Implicit) => "implicit",
        (false, Method::Lbfgs) => "lbfgs",
    };
    json!({
        "initial_energy": finite(report.initial_energy),
        "final_energy": finite(report.final_energy),
        "initial_willmore_energy": report.initial_willmore_energy,
        "final_willmore_energy": report.final_willmore_energy,
        "steps": report.steps,
        "accepted_steps": report.accepted_steps,
        "rejected_steps": report.rejected_steps,
        "seconds": report.seconds,
        "stop_reason": report.stop_reason.as_str(),
        "energy": settings.energy_kind().name(),
        "laplacian": laplacian.name(),
        "radius": if laplacian.uses_hats() { monitor.and_then(|m| m.radius) } else { None },
        "radius_rule": describe_radius(&settings.radius),
        "willmore_vertices_used": monitor.map(|m| m.vertices_used),
        "willmore_vertices_left_out": monitor.map(|m| m.vertices_left_out),
        "method": method,
        "bounded": plan.bounded || denoised,
        "flow_time": report.flow_time,
        "max_flow_time": if bounded_flow && plan.flow.max_flow_time.is_finite() { Some(plan.flow.max_flow_time) } else { None },
        "smoothing_length": if bounded_flow { Some(settings.smoothing_length_or_default()) } else { None },
        "denoise": details.and_then(|d| d.denoise.as_ref()),
        "mean_edge_length": plan.mean_edge_length,
        "free_vertices": report.free_vertices,
        "held_vertices": report.held_vertices,
        "boundary_vertices": boundary_vertices,
        "vertices_used": details.map(|d| d.vertices_used),
        "symbolic_factorizations": details.map(|_| report.symbolic_factorizations),
        "numeric_factorizations": details.map(|_| report.numeric_factorizations),
        "linear_solver": details.map(|_| report.linear_solver),
        "iterative_solves": details.map(|_| report.iterative_solves),
        "cg_iterations": details.map(|_| report.cg_iterations),
        "timings": details.map(|_| report.timings),
        "phase_seconds": phases,
        "abandoned_mid_step": details.is_none(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenes::{add_noise, icosphere, NoiseKind};

    fn noisy() -> TriMesh {
        // The bundled scenes/noisy-sphere-4.obj.
        let mut mesh = icosphere(4);
        add_noise(&mut mesh, 0.01, NoiseKind::Radial, 1);
        mesh
    }

    fn run(settings: &FairSettings) -> (FairDone, serde_json::Value) {
        fair_mesh(noisy(), settings, None, None).unwrap()
    }

    #[test]
    fn default_denoises_and_flow_options_run_the_flow() {
        let (done, value) = run(&FairSettings::default());
        assert_eq!(value["method"], "denoise");
        assert!(value["denoise"].is_object());
        assert_ne!(done.mesh.positions, noisy().positions);
        let flow = FairSettings {
            smoothing_length: Some(1.0),
            ..FairSettings::default()
        };
        let (done, value) = run(&flow);
        assert_eq!(value["method"], "implicit");
        assert_eq!(value["smoothing_length"], 1.0);
        assert!(done.report.final_energy < done.report.initial_energy);
    }

    #[test]
    fn a_requested_interrupt_stops_the_flow_at_once() {
        let interrupt = Interrupt::new();
        interrupt.request();
        let settings = FairSettings {
            converge: true,
            ..FairSettings::default()
        };
        let (done, _) = fair_mesh(noisy(), &settings, Some(interrupt), None).unwrap();
        assert_eq!(done.report.stop_reason.as_str(), "interrupted");
        assert_eq!(done.report.accepted_steps, 0);
    }
}
