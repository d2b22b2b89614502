//! `fair IN -o OUT`: fair a mesh, keeping its vertex order and faces, with an energy
//! monitor (`--log`, `--plot`, `--json`) and a progress bar on stderr. Without options it
//! denoises ([`fair::denoise`]: as much smoothing as the measured noise asks for); the
//! Willmore flow options (`--smoothing-length`, `--converge`, `--fix`, `--region`,
//! `--energy`, `--method`, `--no-linear-step`) run the implicit Willmore flow (or L-BFGS).

use super::common::{check_output, load_document, print_json, save, warn_sliver_radius};
use super::fill::{run_fill, FillArgs, FillRun};
use super::radius_args::RadiusArgs;
use super::signals;
use clap::{Args, ValueEnum};
use fair::denoise::{DenoisePlan, VertexUpdate};
use fair::energy::willmore::MeanCurvature;
use fair::flow::consistent_energy::FlowEnergyKind;
use fair::flow::LinearSolver;
use fair::flow::{
    read_vertex_list, FairingPlan, FlowObserver, FlowReport, Interrupt, Method, StepRecord,
    StopReason, CSV_HEADER,
};
use fair::io::document::Document;
use fair::io::write_atomically;
use fair::operators::laplacian::LaplacianKind as OperatorKind;
use fair::operators::radius::RadiusRule;
use fair::pipeline::{summary_json, FairJob, FairSettings, FlowDetails, MonitorInfo, PhaseSeconds};
use fair::{Error, Result, TriMesh, Vec3};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The energy the flow minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EnergyKind {
    /// The classical cotan Willmore energy W_cot = ¼ Σ m_i |(M⁻¹SX)_i|².
    Cotan,
    /// The consistent W_h alone (operator from --laplacian hp|hp-sym, radius from the radius
    /// flags, tied to the current area). Alone it has mesh-scale minima and does not denoise:
    /// see the README.
    Hp,
    /// W_cot + W_h, with W_h at r = ℓ·(h/ℓ)^{1/2} (ℓ = √(area/4π)) tied to the current area.
    Mixed,
}

impl From<EnergyKind> for FlowEnergyKind {
    fn from(k: EnergyKind) -> Self {
        match k {
            EnergyKind::Cotan => FlowEnergyKind::Cotan,
            EnergyKind::Hp => FlowEnergyKind::Hp,
            EnergyKind::Mixed => FlowEnergyKind::Mixed,
        }
    }
}

/// The operator of the monitored `willmore_energy` (and of W_h in `--energy hp|mixed`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LaplacianKind {
    /// Hildebrandt–Polthier L = −ΦS with r-local extrinsic hats (the consistent W_h).
    Hp,
    /// The symmetric variant L = −½(Φ+Φᵀ)S.
    HpSym,
    /// The cotan Laplacian −M⁻¹S.
    Cotan,
    /// The Belkin–Sun–Wang mesh Laplacian (heat kernel, default heat parameter).
    Belkin,
}

impl From<LaplacianKind> for OperatorKind {
    fn from(k: LaplacianKind) -> Self {
        match k {
            LaplacianKind::Hp => OperatorKind::Hp,
            LaplacianKind::HpSym => OperatorKind::HpSym,
            LaplacianKind::Cotan => OperatorKind::Cotan,
            LaplacianKind::Belkin => OperatorKind::Belkin,
        }
    }
}

/// The minimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Implicit flow (M + τB)Δ = −τg with Armijo step control.
    Implicit,
    /// argmin's L-BFGS with a More–Thuente line search.
    Lbfgs,
}

/// How the flow's step systems are solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Iterative for bounded runs, direct for runs to convergence.
    Auto,
    /// Jacobi-preconditioned conjugate gradients (direct if they do not converge).
    Iterative,
    /// Factor once, then conjugate gradients preconditioned by that factor; refactor when
    /// they take too long.
    DirectReuse,
    /// A sparse Cholesky factorisation and direct solve at every step.
    Direct,
}

impl From<SolverArg> for LinearSolver {
    fn from(k: SolverArg) -> Self {
        match k {
            SolverArg::Auto => LinearSolver::Auto,
            SolverArg::Iterative => LinearSolver::Iterative,
            SolverArg::DirectReuse => LinearSolver::DirectReuse,
            SolverArg::Direct => LinearSolver::Direct,
        }
    }
}

/// Arguments of the default command, `fair IN -o OUT`.
///
/// Without options it denoises: the noise is measured (the cotan against the consistent
/// mean curvature) and removed by a Taubin-guided bilateral normal filter and a vertex
/// update; a clean mesh is left as it is. The Willmore flow runs instead when one of its
/// options is given: --smoothing-length L (a linear bi-Laplacian step and the flow, each
/// for time (L·ē)⁴), --converge, --fix or --region (to convergence), --energy, --method or
/// --no-linear-step.
#[derive(Args, Debug)]
pub struct FairArgs {
    /// Input mesh (.obj .ply .off .stl .gltf .glb).
    #[arg(required = true)]
    pub input: Option<PathBuf>,
    /// Output mesh (format by extension; same vertex order and faces as the input).
    #[arg(short, long, required = true)]
    pub output: Option<PathBuf>,
    /// Maximum number of steps (rejected steps and the linear step count).
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub steps: usize,
    /// Initial time step τ₀ in units of ē⁴ (ē = mean edge length); τ doubles after each full
    /// accepted step up to ℓ⁴ (ℓ = √(area/4π)) and shrinks ×¼ after a rejected one.
    #[arg(long, value_name = "T", default_value_t = 1.0)]
    pub tau: f64,
    /// Stop when an accepted step (at a converged τ) lowers the energy by less than this
    /// fraction.
    #[arg(long, value_name = "TOL", default_value_t = 1e-6)]
    pub tol: f64,
    /// Wall-clock limit in seconds from the start of the command: the flow stops between
    /// the phases of a step, and a phase still running ¼ s after the limit is abandoned;
    /// the result of the last accepted step is written. With --fill-holes: holes not started
    /// by then stay open, a patch being faired keeps its last accepted step.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// On Ctrl-C (or SIGTERM/SIGHUP) write the last accepted state (and --log/--plot), then
    /// exit with code 130; without it an interrupted run writes nothing. A second signal
    /// quits at once without saving. With --fill-holes: the holes filled so far.
    #[arg(long)]
    pub save_on_interrupt: bool,
    /// The energy the flow minimises (cotan when not given; giving it runs the flow).
    #[arg(long, value_enum)]
    pub energy: Option<EnergyKind>,
    /// Operator of the monitored willmore_energy (W_h); its radius is fixed on the input and
    /// then follows the surface's size (r ∝ √area), so the figure stays scale invariant.
    #[arg(long, value_enum, default_value_t = LaplacianKind::Hp)]
    pub laplacian: LaplacianKind,
    #[command(flatten)]
    pub radius: RadiusArgs,
    /// Run the Willmore flow for a bounded time instead of denoising: smoothing length L in
    /// mean edge lengths (flow time (L·ē)⁴ for the linear step and again for the flow; 1.5
    /// was the default before the denoiser). With --fix/--region and no L the flow runs to
    /// convergence.
    #[arg(long, value_name = "L", conflicts_with = "converge")]
    pub smoothing_length: Option<f64>,
    /// Run to convergence even without held vertices (a closed genus-0 mesh then tends to
    /// a round sphere).
    #[arg(long)]
    pub converge: bool,
    /// Skip the linear bi-Laplacian step that starts the flow.
    #[arg(long)]
    pub no_linear_step: bool,
    /// The flow's minimiser (implicit when not given; giving it runs the flow).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// How the implicit flow solves its step systems [default: auto; giving it runs the
    /// flow].
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// File of vertex indices to hold (one 0-based index per line, # comments).
    #[arg(long, value_name = "FILE")]
    pub fix: Option<PathBuf>,
    /// File of vertex indices of the free region; every other vertex is held.
    #[arg(long, value_name = "FILE")]
    pub region: Option<PathBuf>,
    /// Rings of vertices held next to the boundary (boundary vertices are always held).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub fixed_rings: usize,
    /// Write the energy monitor as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,
    /// Plot the energy against the step as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Write a before/after picture (PNG): the input beside the output, same camera; with
    /// --fill-holes the new patches are highlighted.
    #[arg(long, value_name = "FILE.png")]
    pub snapshot: Option<PathBuf>,
    /// Print one JSON object on stdout (summary of the run).
    #[arg(long)]
    pub json: bool,
    /// No progress bar, warnings or summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// Allow the output to replace the input file.
    #[arg(long)]
    pub overwrite: bool,
    /// Hole filling (`--fill-holes` fills holes instead of fairing the whole mesh).
    #[command(flatten)]
    pub fill: FillArgs,
}

impl FairArgs {
    /// The library settings of these arguments, checked with the command's messages; the
    /// `--fix` and `--region` lists are read by [`FairArgs::read_vertex_lists`] once the
    /// mesh is known.
    pub fn settings(&self) -> Result<FairSettings> {
        let settings = FairSettings {
            steps: self.steps,
            tau: self.tau,
            tol: self.tol,
            time_limit: None,
            energy: self.energy.map(FlowEnergyKind::from),
            laplacian: self.laplacian.into(),
            radius: self.radius.rule()?,
            smoothing_length: self.smoothing_length,
            converge: self.converge,
            no_linear_step: self.no_linear_step,
            method: self.method.map(|m| match m {
                MethodArg::Implicit => Method::Implicit,
                MethodArg::Lbfgs => Method::Lbfgs,
            }),
            fix: None,
            region: None,
            fixed_rings: self.fixed_rings,
            solver: self.solver.map(LinearSolver::from),
        };
        settings.validate()?;
        Ok(settings)
    }

    /// With `--fill-holes`: the hole-filling pipeline fairs its patches itself; the
    /// whole-mesh fairing options would be silently ignored, so they are refused.
    pub fn refuse_fairing_only(&self) -> Result<()> {
        let fairing_only = [
            (self.log.is_some(), "--log"),
            (self.plot.is_some(), "--plot"),
            (self.fix.is_some(), "--fix"),
            (self.region.is_some(), "--region"),
            (self.converge, "--converge"),
            (self.smoothing_length.is_some(), "--smoothing-length"),
        ];
        match fairing_only.iter().find(|(given, _)| *given) {
            Some((_, flag)) => Err(Error::BadInput(format!(
                "{flag} applies to fairing the whole mesh, not to --fill-holes"
            ))),
            None => Ok(()),
        }
    }

    /// Read the `--fix` and `--region` files for a mesh of `n` vertices into `settings`.
    pub fn read_vertex_lists(&self, settings: &mut FairSettings, n: usize) -> Result<()> {
        settings.fix = self
            .fix
            .as_deref()
            .map(|p| read_vertex_list(p, n))
            .transpose()?;
        settings.region = self
            .region
            .as_deref()
            .map(|p| read_vertex_list(p, n))
            .transpose()?;
        Ok(())
    }
}

/// What the flow has done so far, shared with the main thread: every record (for the log
/// and plot) and the positions of the last accepted step (saved if the run is abandoned).
struct Progress {
    /// The last accepted positions; empty until a step is accepted (then the input's
    /// positions are the last accepted state, and no copy of them is kept).
    positions: Vec<Vec3>,
    records: Vec<StepRecord>,
}

/// Shows progress on stderr and keeps the [`Progress`].
struct CliObserver {
    bar: ProgressBar,
    progress: Arc<Mutex<Progress>>,
}

impl CliObserver {
    fn progress(&self) -> std::sync::MutexGuard<'_, Progress> {
        self.progress.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl FlowObserver for CliObserver {
    fn observe(&mut self, r: &StepRecord) -> ControlFlow<()> {
        self.progress().records.push(*r);
        self.bar.set_position(r.step as u64);
        self.bar.set_message(format!(
            "energy {:.6e}  τ {:.2e}{}",
            r.energy,
            r.tau,
            if r.accepted { "" } else { "  (rejected)" }
        ));
        ControlFlow::Continue(())
    }

    fn accepted_positions(&mut self, positions: &[Vec3]) {
        let mut progress = self.progress();
        progress.positions.clear();
        progress.positions.extend_from_slice(positions);
    }
}

/// How long a flow asked to stop (deadline or interrupt) may take to return before its
/// last accepted state is taken without it.
const STOP_GRACE: Duration = Duration::from_millis(250);

/// How [`supervise`] ended.
enum Outcome<T> {
    /// The work returned.
    Finished(T),
    /// The deadline passed or an interrupt came, and the work did not return within
    /// [`STOP_GRACE`]: it is left running (it ends with the process).
    Abandoned(StopReason),
}

/// Run `work` on its own thread and wait for it, but not past `deadline` (plus
/// [`STOP_GRACE`]) or an interrupt (plus the grace): the flow checks both between the
/// phases of a step, and a phase (a factorisation of a large system, an energy evaluation)
/// can take seconds.
fn supervise<T: Send + 'static>(
    deadline: Option<Instant>,
    interrupt: &Interrupt,
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<Outcome<T>> {
    let handle = std::thread::Builder::new()
        .name("fair-flow".into())
        .spawn(work)
        .map_err(|e| Error::Compute(format!("cannot start the flow thread: {e}")))?;
    let mut stopping: Option<(StopReason, Instant)> = None;
    loop {
        if handle.is_finished() {
            return handle
                .join()
                .map(Outcome::Finished)
                .map_err(|_| Error::Compute("internal error: the flow thread panicked".into()));
        }
        let now = Instant::now();
        match stopping {
            None if interrupt.is_requested() => stopping = Some((StopReason::Interrupted, now)),
            None if deadline.is_some_and(|d| now >= d) => {
                stopping = Some((StopReason::TimeLimit, now))
            }
            Some((reason, since)) if now.duration_since(since) >= STOP_GRACE => {
                return Ok(Outcome::Abandoned(reason))
            }
            _ => {}
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The summary of an abandoned run, from its records (the factorisation counts and phase
/// timings are not known: zero, and `null` in the JSON).
fn report_from_records(
    records: &[StepRecord],
    reason: StopReason,
    free: usize,
    held: usize,
) -> FlowReport {
    let first = records.first();
    let last_accepted = records.iter().rev().find(|r| r.accepted);
    let accepted = records.iter().skip(1).filter(|r| r.accepted).count();
    let steps = records.last().map_or(0, |r| r.step);
    FlowReport {
        initial_energy: first.map_or(f64::NAN, |r| r.energy),
        final_energy: last_accepted.map_or(f64::NAN, |r| r.energy),
        initial_willmore_energy: first.and_then(|r| r.willmore_energy),
        final_willmore_energy: last_accepted.and_then(|r| r.willmore_energy),
        steps,
        accepted_steps: accepted,
        rejected_steps: steps.saturating_sub(accepted),
        seconds: signals::started().elapsed().as_secs_f64(),
        stop_reason: reason,
        flow_time: last_accepted.map_or(0.0, |r| r.flow_time),
        free_vertices: free,
        held_vertices: held,
        symbolic_factorizations: 0,
        numeric_factorizations: 0,
        linear_solver: "none",
        iterative_solves: 0,
        cg_iterations: 0,
        timings: Default::default(),
    }
}

/// Run the fairing flow: read, prepare and run the job on its own thread (supervised for
/// the time limit and interrupts), write the mesh and the side outputs, report.
pub fn run(args: &FairArgs) -> Result<()> {
    let (Some(input), Some(output)) = (args.input.as_deref(), args.output.as_deref()) else {
        return Err(Error::BadInput("usage: fair IN -o OUT".into()));
    };
    if args.fill.fill_holes {
        args.refuse_fairing_only()?;
        return run_fill(
            input,
            output,
            &FillRun {
                overwrite: args.overwrite,
                json: args.json,
                quiet: args.quiet,
                deadline: deadline(args.time_limit)?,
                save_on_interrupt: args.save_on_interrupt,
                snapshot: args.snapshot.clone(),
            },
            &args.fill,
        );
    }
    check_output(input, output, args.overwrite)?;
    check_side_outputs(args)?;
    let deadline = deadline(args.time_limit)?;
    let mut settings = args.settings()?;
    let clock = Instant::now();
    let mut document = load_document(input, args.quiet)?;
    let mut phases = PhaseSeconds {
        read: clock.elapsed().as_secs_f64(),
        ..PhaseSeconds::default()
    };
    let fairing = run_job(
        args,
        input,
        &mut document,
        &mut settings,
        deadline,
        &mut phases,
    )?;
    let interrupted = fairing.report.stop_reason == StopReason::Interrupted;
    if interrupted && !args.save_on_interrupt {
        return Err(Error::Interrupted("interrupted; nothing written".into()));
    }
    if let Some(d) = &fairing.details {
        phases.energies = d.energies_seconds;
    }
    phases.flow = fairing.report.seconds;
    let clock = Instant::now();
    write_outputs(args, input, output, &document, &fairing)?;
    phases.write = clock.elapsed().as_secs_f64();
    print_results(args, output, &settings, &fairing, &phases);
    if interrupted {
        return Err(Error::Interrupted(format!(
            "interrupted after {} accepted steps; wrote the last accepted state to {}",
            fairing.report.accepted_steps,
            output.display()
        )));
    }
    Ok(())
}

/// `--plot`, `--log` and `--snapshot` must name `.svg`, `.csv` and `.png` files.
fn check_side_outputs(args: &FairArgs) -> Result<()> {
    for (path, ext, flag) in [
        (args.plot.as_deref(), "svg", "--plot"),
        (args.log.as_deref(), "csv", "--log"),
        (args.snapshot.as_deref(), "png", "--snapshot"),
    ] {
        if let Some(p) = path {
            let ok = p
                .extension()
                .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case(ext));
            if !ok {
                return Err(Error::BadInput(format!(
                    "{}: {flag} writes .{ext} files",
                    p.display()
                )));
            }
        }
    }
    Ok(())
}

/// What a fairing run left to write and report.
struct Fairing {
    /// The result (the last accepted state when the run was abandoned).
    mesh: TriMesh,
    report: FlowReport,
    /// `None` for an abandoned run.
    details: Option<FlowDetails>,
    /// Every step's row, for `--log` and `--plot`.
    records: Vec<StepRecord>,
    plan: FairingPlan,
    boundary_vertices: usize,
}

/// Prepare the job on the document's mesh (the `prepare` phase) and run it, supervised.
///
/// Fairing keeps the connectivity, so the job can have the document's faces and give them
/// back (2.6M vertices: 126 MB less at the peak), unless the run may be abandoned with its
/// result to be written (a time limit, `--save-on-interrupt`): the flow thread then keeps
/// them, and the command writes the last accepted state with its own copy.
fn run_job(
    args: &FairArgs,
    input: &Path,
    document: &mut Document,
    settings: &mut FairSettings,
    deadline: Option<Instant>,
    phases: &mut PhaseSeconds,
) -> Result<Fairing> {
    let clock = Instant::now();
    let lend_faces = deadline.is_none() && !args.save_on_interrupt;
    let mesh = TriMesh {
        positions: document.mesh.positions.clone(),
        faces: if lend_faces {
            std::mem::take(&mut document.mesh.faces)
        } else {
            document.mesh.faces.clone()
        },
    };
    let n = mesh.num_vertices();
    args.read_vertex_lists(settings, n)?;
    let interrupt = signals::interrupt();
    // Planned before the flow starts: bad options fail before any work, and an abandoned
    // run still reports its plan.
    let job = FairJob::prepare(mesh, settings, Some(interrupt.clone()))?;
    phases.prepare = clock.elapsed().as_secs_f64();
    if args.fixed_rings > 0 && job.topology().is_closed() && !args.quiet {
        eprintln!("fair: note: the mesh has no boundary; --fixed-rings has no effect");
    }
    let plan = job.plan().clone();
    let boundary_vertices = job.constraints().boundary;
    let free = job.constraints().num_free();
    if !args.quiet {
        warn_pinched(input, job.topology());
        warn_non_manifold(input, job.topology());
    }
    if !args.quiet && free == 0 {
        eprintln!("fair: warning: every vertex is held; the output equals the input");
    }
    let bar = progress_bar(args);
    let progress = Arc::new(Mutex::new(Progress {
        positions: Vec::new(),
        records: Vec::new(),
    }));
    let mut observer = CliObserver {
        bar: bar.clone(),
        progress: Arc::clone(&progress),
    };
    let notes = MonitorNotes {
        quiet: args.quiet,
        radius_from_rule: args.radius.radius.is_none(),
        input: input.to_path_buf(),
        rule: settings.radius,
        mean_edge: plan.mean_edge_length,
        bar: bar.clone(),
    };
    let graceful = args.save_on_interrupt.then(signals::graceful);
    let outcome = supervise(deadline, &interrupt, move || {
        job.run(deadline, &mut observer, &mut |c, m| notes.print(c, m))
    })?;
    // From here a signal ends the process once the write in progress is complete.
    drop(graceful);
    bar.finish_and_clear();
    let p = progress.lock().unwrap_or_else(|e| e.into_inner());
    let (mesh, report, details) = match outcome {
        Outcome::Finished(done) => {
            let done = done?;
            if lend_faces {
                document.mesh.faces.clone_from(&done.mesh.faces);
            }
            (done.mesh, done.report, Some(done.details))
        }
        // The flow is inside a long phase (a factorisation, an energy evaluation): take its
        // last accepted state; the thread ends with the process. (With lent faces this is
        // an interrupt without --save-on-interrupt: nothing is written.)
        Outcome::Abandoned(reason) => (
            last_accepted_mesh(document, &p.positions),
            report_from_records(&p.records, reason, free, n - free),
            None,
        ),
    };
    Ok(Fairing {
        mesh,
        report,
        details,
        records: p.records.clone(),
        plan,
        boundary_vertices,
    })
}

/// The mesh of an abandoned run: the last accepted positions (the input's when none was
/// reported) on the input's faces (fairing keeps the connectivity).
fn last_accepted_mesh(document: &Document, positions: &[Vec3]) -> TriMesh {
    TriMesh {
        positions: if positions.is_empty() {
            document.mesh.positions.clone()
        } else {
            positions.to_vec()
        },
        faces: document.mesh.faces.clone(),
    }
}

/// Write the faired mesh (through the document, keeping its attributes) and the
/// requested log, plot and snapshot.
fn write_outputs(
    args: &FairArgs,
    input: &Path,
    output: &Path,
    document: &Document,
    fairing: &Fairing,
) -> Result<()> {
    save(document, output, &fairing.mesh, args.quiet)?;
    if let Some(path) = &args.log {
        write_log(path, &fairing.records)?;
    }
    if let Some(path) = &args.plot {
        super::plot::write_plot(path, &fairing.records, &fairing.mesh)?;
    }
    if let Some(path) = &args.snapshot {
        super::render::snapshot(path, input, &fairing.mesh, false)?;
    }
    Ok(())
}

/// The JSON summary (`--json`) or the text one (unless `--quiet`).
fn print_results(
    args: &FairArgs,
    output: &Path,
    settings: &FairSettings,
    fairing: &Fairing,
    phases: &PhaseSeconds,
) {
    if args.json {
        print_json(&summary_json(
            settings,
            &fairing.report,
            &fairing.plan,
            fairing.boundary_vertices,
            fairing.details.as_ref(),
            phases,
        ));
    } else if !args.quiet {
        print_summary(
            output,
            &fairing.report,
            &fairing.plan,
            fairing.details.as_ref().and_then(|d| d.denoise.as_ref()),
        );
    }
}

/// The notes the command prints once the monitored W_h of the input is known: a hat radius
/// set by a sliver, vertices left out near the boundary.
struct MonitorNotes {
    quiet: bool,
    /// No `--radius` was given: the monitor's radius comes from the rule.
    radius_from_rule: bool,
    input: PathBuf,
    /// The radius rule (its definition of h names the warning's way out).
    rule: RadiusRule,
    mean_edge: f64,
    bar: ProgressBar,
}

impl MonitorNotes {
    fn print(&self, curvature: &MeanCurvature, monitor: &MonitorInfo) {
        if self.quiet {
            return;
        }
        if self.radius_from_rule {
            self.bar
                .suspend(|| warn_sliver_radius(&self.input, curvature, &self.rule, self.mean_edge));
        }
        if monitor.vertices_left_out > 0 {
            self.bar.suspend(|| {
                eprintln!(
                    "fair: note: {} vertices near the boundary are left out of the monitored W_h (their hats reach the boundary)",
                    monitor.vertices_left_out
                )
            });
        }
    }
}

/// The progress bar on stderr (hidden with `--quiet`): step count, energy and τ (a bounded
/// run ends on its flow time long before the step limit, so no bar to fill).
fn progress_bar(args: &FairArgs) -> ProgressBar {
    if args.quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(args.steps as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "fair: {spinner} step {pos} (at most {len})  {msg}  [{elapsed}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// The instant `--time-limit` seconds after the start of the command (`None`: no limit, or
/// a limit beyond what an `Instant` holds).
fn deadline(time_limit: Option<f64>) -> Result<Option<Instant>> {
    match time_limit {
        None => Ok(None),
        Some(t) if t.is_finite() && t > 0.0 => Ok(Duration::try_from_secs_f64(t)
            .ok()
            .and_then(|l| signals::started().checked_add(l))),
        Some(t) => Err(Error::BadInput(format!(
            "--time-limit must be a positive number of seconds (got {t})"
        ))),
    }
}

fn print_summary(
    output: &Path,
    report: &FlowReport,
    plan: &FairingPlan,
    denoised: Option<&DenoisePlan>,
) {
    outln!("output                {}", output.display());
    outln!(
        "mode                  {}",
        if let Some(d) = denoised {
            format!(
                "denoising, noise gauge {:.3} mean edges{}: {}",
                d.noise_gauge,
                if d.local_weights.is_some() {
                    format!(
                        " on the noisy {:.0} % of the mesh (the whole reads {:.3}), blended into the rest",
                        100.0 * d.noisy_fraction,
                        d.measured_gauge
                    )
                } else if d.inflation_noise >= 1.0 {
                    format!(
                        " (measured {:.3}; the edges' inflation reads ±{:.2} mean edges of heavy noise)",
                        d.measured_gauge, d.inflation_noise
                    )
                } else {
                    String::new()
                },
                if d.iterations == 0 {
                    "clean, left as it is".to_string()
                } else {
                    format!(
                        "guide {} Taubin pairs, {} normal pass(es) at σr {:.2}, {} vertex passes ({})",
                        d.guide_passes,
                        d.normal_passes,
                        d.sigma_r,
                        d.vertex_passes,
                        match d.vertex_update {
                            VertexUpdate::Faces => "face planes",
                            VertexUpdate::Edges => "edges",
                        }
                    )
                }
            )
        } else if plan.bounded {
            format!(
                "bounded fairing, flow time {:.3e} (mean edge {:.3e})",
                plan.flow.max_flow_time, plan.mean_edge_length
            )
        } else {
            "to convergence".to_string()
        }
    );
    outln!(
        "energy                {:.6e} -> {:.6e}",
        report.initial_energy,
        report.final_energy
    );
    if let (Some(a), Some(b)) = (report.initial_willmore_energy, report.final_willmore_energy) {
        outln!("willmore energy       {a:.6e} -> {b:.6e}");
    }
    outln!(
        "steps                 {} ({} accepted, {} rejected), stopped: {}",
        report.steps,
        report.accepted_steps,
        report.rejected_steps,
        report.stop_reason
    );
    outln!(
        "vertices              {} free, {} held",
        report.free_vertices,
        report.held_vertices
    );
    outln!("seconds               {:.3}", report.seconds);
}

fn write_log(path: &Path, records: &[StepRecord]) -> Result<()> {
    write_atomically(path, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for r in records {
            writeln!(w, "{}", r.csv_row())?;
        }
        Ok(())
    })
}

/// The warning for non-manifold edges (more than two faces), whose vertices the denoiser
/// holds in place (the flows refuse such meshes before this).
fn warn_non_manifold(input: &std::path::Path, topology: &fair::mesh::Topology) {
    if let Some(&e) = topology.non_manifold_edges.first() {
        let [a, b] = topology.edges[e];
        eprintln!(
            "fair: warning: {}: {} non-manifold edge(s), first ({a}, {b}) with {} faces \
             (0-based): their {} vertices are held in place, not denoised",
            input.display(),
            topology.non_manifold_edges.len(),
            topology.edge_face_count[e],
            topology.non_manifold_edge_vertices().len()
        );
    }
}

/// The warning for pinched (bow-tie) vertices, which the fairing holds in place.
fn warn_pinched(input: &std::path::Path, topology: &fair::mesh::Topology) {
    if let Some(&v) = topology.pinched_vertices.first() {
        eprintln!(
            "fair: warning: {}: {} pinched vertex(es), first {v} (0-based): surface sheets meet \
             there at one point; held in place, each sheet is faired up to it",
            input.display(),
            topology.pinched_vertices.len()
        );
    }
}
