//! The implicit Willmore-gradient flow `(M + τB) Δ = −τ g`, `X ← X + sΔ` (DESIGN §4), and
//! the linear implicit bi-Laplacian step that starts the default fairing.

use super::constraints::Constraints;
use super::energy::{FlowEnergy, MonitorEnergy};
use super::interrupt::{halt_reason, Interrupt};
use super::monitor::{FlowObserver, StepKind, StepRecord};
use super::report::{FlowReport, PhaseTimings, StopReason};
use super::step_control::StepControl;
use super::step_solver::{LinearSolver, StepSolver};
use super::system::{lumped_masses, BendingSystem};
use crate::energy::cotan_willmore::default_energy_vertices;
use crate::mesh::Topology;
use crate::{Error, Result, TriMesh, Vec3};
use std::time::{Duration, Instant};

/// Options of [`ImplicitFlow::run`], in the mesh's own units (see
/// [`FlowOptions::for_scale`] for scale-aware defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct FlowOptions {
    /// Maximum number of steps (accepted + rejected, the linear step included).
    pub max_steps: usize,
    /// Initial time step τ₀.
    pub tau0: f64,
    /// Largest time step.
    pub tau_max: f64,
    /// Smallest time step: a rejection that would shrink τ below it stops the flow
    /// ([`StopReason::StepTooSmall`]).
    pub tau_min: f64,
    /// Stop when an accepted step at `τ ≥ converged_tau` lowers the energy by less than
    /// this fraction.
    pub rel_tol: f64,
    /// The τ from which a small relative decrease counts as convergence; `None`: the smaller
    /// of `tau_max` and `ℓ_free⁴`, with `ℓ_free = √(area of the free vertices / π)` (at
    /// that τ a step is close to a Newton step on the free region, so a small decrease
    /// means stationarity rather than a small step).
    pub converged_tau: Option<f64>,
    /// Stop when the gradient norm falls below this fraction of the initial one.
    pub grad_tol: f64,
    /// Stop when the accumulated flow time Σ s·τ reaches this (the last step is shortened
    /// to land on it). `f64::INFINITY` for no limit.
    pub max_flow_time: f64,
    /// Wall-clock limit from the start of [`ImplicitFlow::run`], checked between the phases
    /// of a step (assembly, factorisation and solve, each line-search trial).
    pub time_limit: Option<Duration>,
    /// A stop request from another thread, checked where the time limit is.
    pub interrupt: Option<Interrupt>,
    /// Move the free vertices along their area-weighted vertex normals only: the gradient
    /// and the step are projected, `Δ = P (M + τB)⁻¹ P (−τ g)` with `P = diag(n nᵀ)` at the
    /// current positions (still a descent direction). The continuous Willmore flow is a
    /// normal flow; the tangential part of the discrete gradient only slides vertices and,
    /// run long on a free patch, can degenerate its triangles.
    pub normal_only: bool,
    /// Per-vertex time scale σ, constant on each connected component: the component moves
    /// as if its flow time (and every τ) were σ times the flow's (so components of
    /// different resolution each get their own `ē⁴` time scale). `None`: σ = 1.
    pub time_scale: Option<Vec<f64>>,
    /// τ of the linear implicit bi-Laplacian step `(M + τ·½SM⁻¹S) x = M x₀` taken first
    /// (kept only if it lowers the flow energy; counts as flow time τ). `None`: no linear
    /// step.
    pub linear_step_tau: Option<f64>,
    /// Armijo constant σ.
    pub armijo: f64,
    /// τ factor after an accepted full step.
    pub tau_growth: f64,
    /// τ factor after a rejected step.
    pub tau_shrink: f64,
    /// Halvings of the step size tried before a step is rejected.
    pub max_backtracks: usize,
    /// Let faer use rayon for factorisation and solves (sequential was faster on 2 cores).
    pub parallel_factorization: bool,
    /// How each step's linear system is solved ([`LinearSolver::Auto`]: iterative when
    /// `max_flow_time` is finite, direct otherwise).
    pub solver: LinearSolver,
}

impl Default for FlowOptions {
    fn default() -> Self {
        FlowOptions::for_scale(1.0, 1.0)
    }
}

impl FlowOptions {
    /// Defaults for a mesh with mean edge length `mean_edge` and object length `length`
    /// (e.g. `√(area/4π)`): τ₀ = ē⁴, doubling after each full accepted step up to ℓ⁴
    /// (DESIGN §4, lesson 5), at most 200 steps, relative tolerance 1e-6, no flow-time or
    /// wall-clock limit, no linear step.
    pub fn for_scale(mean_edge: f64, length: f64) -> Self {
        FlowOptions {
            max_steps: 200,
            tau0: mean_edge.powi(4),
            tau_max: length.powi(4).max(mean_edge.powi(4)),
            tau_min: 1e-8 * mean_edge.powi(4),
            rel_tol: 1e-6,
            converged_tau: None,
            grad_tol: 1e-9,
            max_flow_time: f64::INFINITY,
            time_limit: None,
            interrupt: None,
            normal_only: false,
            time_scale: None,
            linear_step_tau: None,
            armijo: 1e-4,
            tau_growth: 2.0,
            tau_shrink: 0.25,
            max_backtracks: 3,
            parallel_factorization: false,
            solver: LinearSolver::Auto,
        }
    }

    /// The step control these options start a run with.
    fn step_control(&self) -> StepControl {
        let mut ctrl = StepControl::new(self.tau0, self.tau_max);
        ctrl.tau_min = self.tau_min.min(ctrl.tau);
        ctrl.armijo = self.armijo;
        ctrl.growth = self.tau_growth;
        ctrl.shrink = self.tau_shrink;
        ctrl.max_backtracks = self.max_backtracks;
        ctrl
    }

    fn check(&self) -> Result<()> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.tau0) || !positive(self.tau_max) || !positive(self.tau_min) {
            return Err(Error::BadInput(format!(
                "flow: τ₀, τ_min and τ_max must be positive and finite (got {}, {} and {})",
                self.tau0, self.tau_min, self.tau_max
            )));
        }
        if self.max_flow_time.is_nan() || self.max_flow_time <= 0.0 {
            return Err(Error::BadInput(format!(
                "flow: the flow time limit must be positive (got {})",
                self.max_flow_time
            )));
        }
        let non_negative = |x: f64| x >= 0.0;
        if !non_negative(self.rel_tol) || !non_negative(self.grad_tol) {
            return Err(Error::BadInput(
                "flow: tolerances must be non-negative".into(),
            ));
        }
        if let Some(t) = self.linear_step_tau {
            if !positive(t) {
                return Err(Error::BadInput(format!(
                    "flow: the linear step's τ must be positive (got {t})"
                )));
            }
        }
        if let Some(sigma) = &self.time_scale {
            if let Some(bad) = sigma.iter().find(|&&x| !positive(x)) {
                return Err(Error::BadInput(format!(
                    "flow: time scales must be positive and finite (got {bad})"
                )));
            }
        }
        let valid = self.tau_growth >= 1.0 && self.tau_shrink > 0.0 && self.tau_shrink < 1.0;
        if !valid {
            return Err(Error::BadInput(
                "flow: τ growth must be ≥ 1 and τ shrink in (0, 1)".into(),
            ));
        }
        Ok(())
    }
}

/// A prepared implicit flow on one connectivity with one set of held vertices: the step
/// matrix's pattern, the step solver (its symbolic Cholesky analysis done once, when a step
/// first needs a factor) and every buffer a step needs.
pub struct ImplicitFlow {
    n: usize,
    system: BendingSystem,
    solver: StepSolver,
    held: Vec<bool>,
    free_area: f64,
    rhs: Vec<f64>,
    timings: PhaseTimings,
}

impl std::fmt::Debug for ImplicitFlow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImplicitFlow")
            .field("vertices", &self.n)
            .field("free", &self.system.dim())
            .field("solver", &self.solver)
            .finish()
    }
}

impl ImplicitFlow {
    /// Prepare the flow for `mesh` (its connectivity; its current positions only decide
    /// which vertices have zero mass, which are held too) with the held vertices of
    /// `constraints`. `parallel` lets faer use rayon.
    pub fn new(
        mesh: &TriMesh,
        topology: &Topology,
        constraints: &Constraints,
        parallel: bool,
    ) -> Result<Self> {
        let n = mesh.num_vertices();
        if constraints.num_vertices() != n || topology.num_vertices != n {
            return Err(Error::BadInput(format!(
                "flow: constraints for {} and topology for {} vertices, mesh has {n}",
                constraints.num_vertices(),
                topology.num_vertices
            )));
        }
        let enters = default_energy_vertices(mesh, topology);
        // Vertices without area (all their faces zero-area) cannot move: hold them.
        let mut held: Vec<bool> = constraints.held().to_vec();
        let mass = lumped_masses(&mesh.positions, &mesh.faces);
        for (h, &m) in held.iter_mut().zip(&mass) {
            let has_area = m > 0.0;
            if !has_area {
                *h = true;
            }
        }
        let system = BendingSystem::new(n, &mesh.faces, &held, &enters);
        let free_area = system.free.iter().map(|&v| mass[v]).sum();
        let timings = PhaseTimings::default();
        let solver = StepSolver::new(&system, n, parallel);
        let rhs = vec![0.0; 3 * system.dim()];
        Ok(ImplicitFlow {
            n,
            system,
            solver,
            held,
            free_area,
            rhs,
            timings,
        })
    }

    /// Number of free vertices.
    pub fn num_free(&self) -> usize {
        self.system.dim()
    }

    /// The held flags actually used (the constraints plus zero-mass vertices).
    pub fn held(&self) -> &[bool] {
        &self.held
    }

    /// Symbolic analyses done for this flow (1 once a step needed a factor, else 0).
    pub fn symbolic_factorizations(&self) -> usize {
        self.solver
            .cholesky()
            .map_or(0, |s| s.symbolic_factorizations())
    }

    /// Numeric factorisations so far.
    pub fn numeric_factorizations(&self) -> usize {
        self.solver
            .cholesky()
            .map_or(0, |s| s.numeric_factorizations())
    }

    /// The step solves so far, by method.
    pub fn solve_counts(&self) -> super::step_solver::SolveCounts {
        self.solver.counts()
    }

    /// Number of stored entries of the upper triangle of the step matrix.
    pub fn matrix_nnz(&self) -> usize {
        self.system.row_idx.len()
    }

    /// Number of stored entries of the Cholesky factor (0 before a step needed one).
    pub fn factor_nnz(&self) -> usize {
        self.solver.cholesky().map_or(0, |s| s.factor_nnz())
    }

    /// Cumulative time per phase since [`ImplicitFlow::new`].
    pub fn timings(&self) -> PhaseTimings {
        self.timings
    }

    /// One linear implicit bi-Laplacian step at positions `x`: solve
    /// `(M + τ·½ S W M⁻¹ S) x' = M x` with S and M taken at `x` and the held vertices fixed,
    /// i.e. `(M + τB) Δ = −τ B x` on the free vertices. Writes `x'` to `out` (held vertices
    /// copied bitwise). This is the classical linear fairing step (with `2τ` it is
    /// `M + τ S M⁻¹ S`).
    /// Solved directly (a factorisation), as the classical step is.
    pub fn linear_step(&mut self, x: &[Vec3], tau: f64, out: &mut [Vec3]) -> Result<()> {
        self.linear_step_scaled(x, tau, None, LinearSolver::Direct, out)
    }

    /// [`ImplicitFlow::linear_step`] with a per-vertex time scale
    /// ([`FlowOptions::time_scale`]).
    fn linear_step_scaled(
        &mut self,
        x: &[Vec3],
        tau: f64,
        time_scale: Option<&[f64]>,
        method: LinearSolver,
        out: &mut [Vec3],
    ) -> Result<()> {
        self.check_len(x)?;
        self.check_len(out)?;
        let t = Instant::now();
        self.system.update(x);
        // out temporarily holds B x.
        self.system.bending_gradient(x, out);
        self.timings.assembly += t.elapsed().as_secs_f64();
        let nf = self.system.dim();
        for (a, &v) in self.system.free.iter().enumerate() {
            for (c, &b) in out[v].iter().enumerate() {
                self.rhs[c * nf + a] = -tau * b;
            }
        }
        self.solve(tau, time_scale, method)?;
        out.copy_from_slice(x);
        for (a, &v) in self.system.free.iter().enumerate() {
            let d = Vec3::new(self.rhs[a], self.rhs[nf + a], self.rhs[2 * nf + a]);
            out[v] = x[v] + d;
        }
        Ok(())
    }

    fn check_len(&self, x: &[Vec3]) -> Result<()> {
        self.check_len_of(x.len(), "positions")
    }

    fn check_len_of(&self, len: usize, what: &str) -> Result<()> {
        if len != self.n {
            return Err(Error::BadInput(format!(
                "flow: {len} {what} for a mesh of {} vertices",
                self.n
            )));
        }
        Ok(())
    }

    /// Solve the step system for the right-hand sides in `self.rhs` (after
    /// `self.system.update`), in place.
    fn solve(&mut self, tau: f64, time_scale: Option<&[f64]>, method: LinearSolver) -> Result<()> {
        self.solver.solve(
            &mut self.system,
            tau,
            time_scale,
            method,
            &mut self.rhs,
            &mut self.timings,
        )
    }

    /// Run the flow from `positions` (updated in place: free vertices only — held vertices
    /// are never written) minimising `energy`, reporting every step to `observer` and
    /// evaluating `monitor` (the monitored `W_h`) at the start and after every accepted
    /// step.
    ///
    /// Every accepted step lowers the energy (Armijo), and no step writes a non-finite
    /// coordinate: a trial with a non-finite position or energy is rejected. On return the
    /// positions are those of the last accepted step. Errors: wrong lengths, bad options,
    /// or an input whose energy is not finite.
    ///
    /// Phases (private functions): `start_run` (the input's energy, the monitor, row 0),
    /// `linear_stage` (the linear step), then `implicit_step` (assemble → solve → line
    /// search → accept or reject) until `stop_before_step` or a step stops the run, and
    /// `report`.
    pub fn run(
        &mut self,
        positions: &mut [Vec3],
        energy: &mut dyn FlowEnergy,
        options: &FlowOptions,
        monitor: Option<&mut dyn MonitorEnergy>,
        observer: &mut dyn FlowObserver,
    ) -> Result<FlowReport> {
        options.check()?;
        self.check_len(positions)?;
        if let Some(sigma) = &options.time_scale {
            self.check_len_of(sigma.len(), "time scales")?;
        }
        if energy.num_vertices() != self.n {
            return Err(Error::BadInput(format!(
                "flow: the energy is for {} vertices, the mesh has {}",
                energy.num_vertices(),
                self.n
            )));
        }
        let baseline = (
            self.numeric_factorizations(),
            self.solve_counts(),
            self.timings,
        );
        // Shorten the trait object's lifetime to the run's (behind `&mut` that takes a
        // coercion, which `Option` does not do by itself).
        let monitor = monitor.map(|m| m as &mut dyn MonitorEnergy);
        let mut run = self.start_run(positions, energy, options, monitor, observer)?;
        if let (None, Some(tau_lin)) = (run.stop, options.linear_step_tau) {
            self.linear_stage(&mut run, tau_lin);
        }
        while run.stop.is_none() {
            if let Some(reason) = run.stop_before_step() {
                run.stop = Some(reason);
                break;
            }
            self.implicit_step(&mut run);
        }
        for &v in &run.free {
            positions[v] = run.x[v];
        }
        Ok(self.report(&run, baseline))
    }

    /// Set up a run: buffers, the input's energy and gradient (an error when not finite),
    /// the monitor's first value and row 0 for the observer.
    fn start_run<'a>(
        &mut self,
        positions: &[Vec3],
        energy: &'a mut dyn FlowEnergy,
        options: &'a FlowOptions,
        monitor: Option<&'a mut dyn MonitorEnergy>,
        observer: &'a mut dyn FlowObserver,
    ) -> Result<FlowRun<'a>> {
        let (n, nf) = (self.n, self.system.dim());
        let converged_tau = options.converged_tau.unwrap_or_else(|| {
            options
                .tau_max
                .min((self.free_area / std::f64::consts::PI).powi(2))
        });
        let mut run = FlowRun {
            options,
            energy,
            monitor,
            observer,
            method: options.solver.resolve(options.max_flow_time),
            start: Instant::now(),
            free: self.system.free.clone(),
            x: positions.to_vec(),
            trial: positions.to_vec(),
            g: vec![Vec3::zeros(); n],
            g_trial: vec![Vec3::zeros(); n],
            delta: vec![Vec3::zeros(); nf],
            normals: if options.normal_only {
                vec![Vec3::zeros(); n]
            } else {
                Vec::new()
            },
            e: 0.0,
            e0: 0.0,
            gnorm: 0.0,
            gnorm0: 0.0,
            w: None,
            w0: None,
            ctrl: options.step_control(),
            converged_tau,
            steps: 0,
            accepted: 0,
            rejected: 0,
            flow_time: 0.0,
            stop: None,
        };
        let t = Instant::now();
        run.e = run.energy.value_and_gradient(&run.x, &mut run.g);
        self.timings.energy_and_gradient += t.elapsed().as_secs_f64();
        if !run.e.is_finite() {
            return Err(Error::Compute(format!(
                "flow: the {} energy of the input is not finite ({}); degenerate or non-finite input?",
                run.energy.name(),
                run.e
            )));
        }
        run.gnorm = run.grad_norm(&run.g);
        run.gnorm0 = run.gnorm;
        run.w = run.evaluate_monitor(&mut self.timings);
        (run.e0, run.w0) = (run.e, run.w);
        let record = StepRecord::initial(run.e, run.w, run.gnorm, run.seconds());
        run.observer.accepted_positions(&run.x);
        if run.observer.observe(&record).is_break() {
            run.stop = Some(StopReason::Observer);
        }
        if nf == 0 {
            run.stop = Some(StopReason::NothingToDo);
        }
        Ok(run)
    }

    /// The linear bi-Laplacian step of time `tau_lin` (capped by the flow time), kept only
    /// if it lowers the flow energy.
    fn linear_stage(&mut self, run: &mut FlowRun<'_>, tau_lin: f64) {
        if run.options.max_steps == 0 {
            run.stop = Some(StopReason::MaxSteps);
            return;
        }
        if let Some(reason) = run.halt() {
            run.stop = Some(reason);
            return;
        }
        run.steps += 1;
        let tau_lin = tau_lin.min(run.options.max_flow_time);
        let time_scale = run.options.time_scale.as_deref();
        let solved =
            self.linear_step_scaled(&run.x, tau_lin, time_scale, run.method, &mut run.trial);
        let mut ok = solved.is_ok() && run.free.iter().all(|&v| is_finite(&run.trial[v]));
        let mut e_t = f64::NAN;
        if ok {
            e_t = run.trial_energy(&mut self.timings);
            ok = e_t.is_finite() && e_t <= run.e;
        }
        let mut max_disp = 0.0;
        if ok {
            max_disp = run
                .free
                .iter()
                .map(|&v| (run.trial[v] - run.x[v]).norm())
                .fold(0.0, f64::max);
            run.take_trial(e_t, tau_lin, &mut self.timings);
        } else {
            run.rejected += 1;
        }
        // Keep the trial buffer equal to x on held vertices (it is, bitwise: the linear
        // step copies them) and on free ones for the next trial's base.
        run.trial.copy_from_slice(&run.x);
        let record = run.record(StepKind::Linear, tau_lin, 1.0, max_disp, ok);
        if ok {
            run.observer.accepted_positions(&run.x);
        }
        run.observe(&record);
    }

    /// One implicit step: assemble and solve `(M + τB) Δ = −τ g` at the current positions,
    /// search the step size along Δ, then accept or reject. A halt between the phases
    /// abandons the step (it does not count); a direction with nothing left to gain above
    /// rounding stops the run as converged.
    fn implicit_step(&mut self, run: &mut FlowRun<'_>) {
        let tau = run.ctrl.tau.min(run.options.max_flow_time - run.flow_time);
        run.steps += 1;
        let (taken, last_s) = match self.step_direction(run, tau) {
            Direction::Halted => {
                run.steps -= 1;
                return;
            }
            Direction::Descent(slope) if -slope <= 1e-14 * run.e.abs() => {
                // Nothing left to gain above rounding level.
                run.steps -= 1;
                run.stop = Some(StopReason::Converged);
                return;
            }
            Direction::Descent(slope) if slope < 0.0 => run.line_search(slope, &mut self.timings),
            // No usable direction (or an ascent from rounding): the step is rejected.
            Direction::Descent(_) | Direction::Unusable => (None, 0.0),
        };
        if run.stop.is_some() && taken.is_none() {
            // The step was abandoned mid-way: it is not a step.
            run.steps -= 1;
            return;
        }
        let record = match taken {
            Some((s, e_t)) => run.accept_step(tau, s, e_t, &mut self.timings),
            None => run.reject_step(tau, last_s),
        };
        run.observe(&record);
    }

    /// Assemble and solve the step system at τ into `run.delta` (projected onto the normals
    /// for a normal-only flow), with its slope g·Δ.
    fn step_direction(&mut self, run: &mut FlowRun<'_>, tau: f64) -> Direction {
        let t = Instant::now();
        self.system.update(&run.x);
        self.timings.assembly += t.elapsed().as_secs_f64();
        if let Some(reason) = run.halt() {
            run.stop = Some(reason);
            return Direction::Halted;
        }
        if run.options.normal_only {
            crate::mesh::vertex_normals_into(&run.x, &self.system.faces, &mut run.normals);
        }
        let nf = self.system.dim();
        for (a, &v) in run.free.iter().enumerate() {
            for (c, &gc) in run.project(v, run.g[v]).iter().enumerate() {
                self.rhs[c * nf + a] = -tau * gc;
            }
        }
        let time_scale = run.options.time_scale.as_deref();
        let solved = self.solve(tau, time_scale, run.method);
        if let Some(reason) = run.halt() {
            run.stop = Some(reason);
            return Direction::Halted;
        }
        if solved.is_err() {
            return Direction::Unusable;
        }
        let mut slope = 0.0;
        let mut finite = true;
        for a in 0..nf {
            let solution = Vec3::new(self.rhs[a], self.rhs[nf + a], self.rhs[2 * nf + a]);
            let d = run.project(run.free[a], solution);
            finite &= is_finite(&d);
            slope += run.g[run.free[a]].dot(&d);
            run.delta[a] = d;
        }
        if finite {
            Direction::Descent(slope)
        } else {
            Direction::Unusable
        }
    }

    /// The report of a finished run; `baseline` holds the factorisation count, solve counts
    /// and timings before it (a flow object can run more than once).
    fn report(
        &self,
        run: &FlowRun<'_>,
        baseline: (usize, super::step_solver::SolveCounts, PhaseTimings),
    ) -> FlowReport {
        let (numeric0, counts0, timings0) = baseline;
        let t1 = self.timings;
        let counts = self.solve_counts();
        let nf = self.system.dim();
        FlowReport {
            initial_energy: run.e0,
            final_energy: run.e,
            initial_willmore_energy: run.w0,
            final_willmore_energy: run.w,
            steps: run.steps,
            accepted_steps: run.accepted,
            rejected_steps: run.rejected,
            seconds: run.seconds(),
            stop_reason: run.stop.unwrap_or(StopReason::MaxSteps),
            flow_time: run.flow_time,
            free_vertices: nf,
            held_vertices: self.n - nf,
            symbolic_factorizations: self.symbolic_factorizations(),
            numeric_factorizations: self.numeric_factorizations() - numeric0,
            linear_solver: run.method.name(),
            iterative_solves: counts.jacobi_solves + counts.reused_factor_solves
                - counts0.jacobi_solves
                - counts0.reused_factor_solves,
            cg_iterations: counts.cg_iterations - counts0.cg_iterations,
            timings: PhaseTimings {
                energy_and_gradient: t1.energy_and_gradient - timings0.energy_and_gradient,
                assembly: t1.assembly - timings0.assembly,
                numeric_factorization: t1.numeric_factorization - timings0.numeric_factorization,
                solve: t1.solve - timings0.solve,
                symbolic_factorization: t1.symbolic_factorization,
                monitor: t1.monitor - timings0.monitor,
            },
        }
    }
}

/// What solving a step's system gave.
enum Direction {
    /// A halt (interrupt, time limit) came between the phases; `stop` is set.
    Halted,
    /// The solve failed or gave a non-finite direction.
    Unusable,
    /// A finite direction with this slope g·Δ (negative for a descent direction).
    Descent(f64),
}

/// The state of one [`ImplicitFlow::run`]: the energy, monitor and observer it reports to,
/// the current and trial positions and gradients, the step control and the counters.
/// Held vertices are equal, bitwise, in `x` and `trial` throughout (no step writes them).
struct FlowRun<'a> {
    options: &'a FlowOptions,
    energy: &'a mut dyn FlowEnergy,
    monitor: Option<&'a mut dyn MonitorEnergy>,
    observer: &'a mut dyn FlowObserver,
    method: LinearSolver,
    start: Instant,
    free: Vec<usize>,
    x: Vec<Vec3>,
    trial: Vec<Vec3>,
    g: Vec<Vec3>,
    g_trial: Vec<Vec3>,
    /// The step direction on the free vertices.
    delta: Vec<Vec3>,
    /// Vertex normals at `x` (normal-only flows).
    normals: Vec<Vec3>,
    e: f64,
    e0: f64,
    gnorm: f64,
    gnorm0: f64,
    w: Option<f64>,
    w0: Option<f64>,
    ctrl: StepControl,
    converged_tau: f64,
    steps: usize,
    accepted: usize,
    rejected: usize,
    flow_time: f64,
    stop: Option<StopReason>,
}

impl FlowRun<'_> {
    /// Why the run must stop before its next implicit step, if it must: the step limit,
    /// the flow time reached, a small gradient, an interrupt or the time limit.
    fn stop_before_step(&self) -> Option<StopReason> {
        let options = self.options;
        if self.steps >= options.max_steps {
            Some(StopReason::MaxSteps)
        } else if self.flow_time >= options.max_flow_time * (1.0 - 1e-12) {
            Some(StopReason::FlowTime)
        } else if self.gnorm <= options.grad_tol * self.gnorm0 {
            Some(StopReason::SmallGradient)
        } else {
            self.halt()
        }
    }

    /// An outside stop request or the wall-clock limit, checked between phases.
    fn halt(&self) -> Option<StopReason> {
        halt_reason(
            self.options.interrupt.as_ref(),
            self.options.time_limit,
            &self.start,
        )
    }

    /// Seconds since the run started.
    fn seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Euclidean norm of `g` over the free vertices.
    fn grad_norm(&self, g: &[Vec3]) -> f64 {
        self.free
            .iter()
            .map(|&v| g[v].norm_squared())
            .sum::<f64>()
            .sqrt()
    }

    /// `d` as the step may use it at vertex `v`: projected onto the vertex normal for a
    /// normal-only flow, unchanged otherwise.
    fn project(&self, v: usize, d: Vec3) -> Vec3 {
        if self.options.normal_only {
            self.normals[v] * self.normals[v].dot(&d)
        } else {
            d
        }
    }

    /// The monitored energy at `x` (timed), `None` without a monitor.
    fn evaluate_monitor(&mut self, timings: &mut PhaseTimings) -> Option<f64> {
        timings.monitor_value(self.monitor.as_deref_mut(), &self.x)
    }

    /// The flow energy and its gradient (into `g_trial`) at `trial`, timed.
    fn trial_energy(&mut self, timings: &mut PhaseTimings) -> f64 {
        let t = Instant::now();
        let e = self
            .energy
            .value_and_gradient(&self.trial, &mut self.g_trial);
        timings.energy_and_gradient += t.elapsed().as_secs_f64();
        e
    }

    /// Backtracking line search along `delta` with the Armijo test: the accepted step size
    /// and energy, if any, and the last step size tried. A halt stops it (`stop` set).
    fn line_search(&mut self, slope: f64, timings: &mut PhaseTimings) -> (Option<(f64, f64)>, f64) {
        let mut last_s = 0.0;
        for s in self.ctrl.step_sizes() {
            if let Some(reason) = self.halt() {
                self.stop = Some(reason);
                break;
            }
            last_s = s;
            let mut ok = true;
            for (a, &v) in self.free.iter().enumerate() {
                self.trial[v] = self.x[v] + self.delta[a] * s;
                ok &= is_finite(&self.trial[v]);
            }
            if !ok {
                continue;
            }
            let e_t = self.trial_energy(timings);
            if self.ctrl.armijo_accepts(self.e, e_t, s, slope) {
                return (Some((s, e_t)), last_s);
            }
        }
        (None, last_s)
    }

    /// Make the trial (energy `e_t`, flow time `dt`) the current state: positions,
    /// gradient, energy, gradient norm and the monitor's value.
    fn take_trial(&mut self, e_t: f64, dt: f64, timings: &mut PhaseTimings) {
        std::mem::swap(&mut self.x, &mut self.trial);
        std::mem::swap(&mut self.g, &mut self.g_trial);
        self.e = e_t;
        self.gnorm = self.grad_norm(&self.g);
        self.w = self.evaluate_monitor(timings);
        self.flow_time += dt;
        self.accepted += 1;
    }

    /// Accept the implicit step of time `tau` taken with step size `s` (energy `e_t`); stop
    /// as converged when its relative decrease is below the tolerance at a converged τ.
    fn accept_step(
        &mut self,
        tau: f64,
        s: f64,
        e_t: f64,
        timings: &mut PhaseTimings,
    ) -> StepRecord {
        let max_disp = self.delta.iter().map(|d| d.norm() * s).fold(0.0, f64::max);
        let rel = (self.e - e_t) / self.e.abs().max(f64::MIN_POSITIVE);
        self.take_trial(e_t, s * tau, timings);
        self.ctrl.accepted(s);
        let record = self.record(StepKind::Implicit, tau, s, max_disp, true);
        self.restore_trial();
        if rel < self.options.rel_tol && tau >= self.converged_tau * (1.0 - 1e-12) {
            self.stop = Some(StopReason::Converged);
        }
        self.observer.accepted_positions(&self.x);
        record
    }

    /// Reject the implicit step of time `tau` (last step size tried `last_s`): τ shrinks,
    /// and the run stops when it falls below the smallest τ.
    fn reject_step(&mut self, tau: f64, last_s: f64) -> StepRecord {
        self.rejected += 1;
        self.restore_trial();
        if !self.ctrl.rejected() {
            self.stop = Some(StopReason::StepTooSmall);
        }
        self.record(StepKind::Implicit, tau, last_s, 0.0, false)
    }

    /// Make `trial` equal to `x` on the free vertices before the next trial writes into it
    /// (held ones are never written, so they agree bitwise).
    fn restore_trial(&mut self) {
        for &v in &self.free {
            self.trial[v] = self.x[v];
        }
    }

    /// The row of the step just taken, with the current energies and counters.
    fn record(
        &self,
        kind: StepKind,
        tau: f64,
        step_size: f64,
        max_disp: f64,
        accepted: bool,
    ) -> StepRecord {
        StepRecord {
            step: self.steps,
            kind,
            tau,
            step_size,
            energy: self.e,
            willmore_energy: self.w,
            grad_norm: self.gnorm,
            max_displacement: max_disp,
            accepted,
            seconds: self.seconds(),
            flow_time: self.flow_time,
        }
    }

    /// Report `record` to the observer; stop when it asks to.
    fn observe(&mut self, record: &StepRecord) {
        if self.observer.observe(record).is_break() {
            self.stop = Some(StopReason::Observer);
        }
    }
}

#[inline]
fn is_finite(p: &Vec3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}
