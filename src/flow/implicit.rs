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
    pub fn run(
        &mut self,
        positions: &mut [Vec3],
        energy: &mut dyn FlowEnergy,
        options: &FlowOptions,
        mut monitor: Option<&mut dyn MonitorEnergy>,
        observer: &mut dyn FlowObserver,
    ) -> Result<FlowReport> {
        options.check()?;
        self.check_len(positions)?;
        if let Some(sigma) = &options.time_scale {
            self.check_len_of(sigma.len(), "time scales")?;
        }
        let time_scale = options.time_scale.as_deref();
        let method = options.solver.resolve(options.max_flow_time);
        if energy.num_vertices() != self.n {
            return Err(Error::BadInput(format!(
                "flow: the energy is for {} vertices, the mesh has {}",
                energy.num_vertices(),
                self.n
            )));
        }
        let start = Instant::now();
        let numeric0 = self.numeric_factorizations();
        let counts0 = self.solve_counts();
        let timings0 = self.timings;
        let n = self.n;
        let nf = self.system.dim();
        let free = self.system.free.clone();
        let mut x: Vec<Vec3> = positions.to_vec();
        let mut trial = x.clone();
        let mut g = vec![Vec3::zeros(); n];
        let mut g_trial = vec![Vec3::zeros(); n];
        let mut delta = vec![Vec3::zeros(); nf];
        let mut normals = if options.normal_only {
            vec![Vec3::zeros(); n]
        } else {
            Vec::new()
        };

        let t = Instant::now();
        let mut e = energy.value_and_gradient(&x, &mut g);
        self.timings.energy_and_gradient += t.elapsed().as_secs_f64();
        if !e.is_finite() {
            return Err(Error::Compute(format!(
                "flow: the {} energy of the input is not finite ({e}); degenerate or non-finite input?",
                energy.name()
            )));
        }
        let grad_norm = |g: &[Vec3]| {
            free.iter()
                .map(|&v| g[v].norm_squared())
                .sum::<f64>()
                .sqrt()
        };
        let mut gnorm = grad_norm(&g);
        let gnorm0 = gnorm;
        let mut evaluate_monitor = |x: &[Vec3], timings: &mut PhaseTimings| {
            monitor.as_mut().map(|m| {
                let t = Instant::now();
                let w = m.value(x);
                timings.monitor += t.elapsed().as_secs_f64();
                w
            })
        };
        let mut w = evaluate_monitor(&x, &mut self.timings);
        let (e0, w0) = (e, w);
        let mut record = StepRecord::initial(e, w, gnorm, start.elapsed().as_secs_f64());
        let mut stop = None;
        observer.accepted_positions(&x);
        if observer.observe(&record).is_break() {
            stop = Some(StopReason::Observer);
        }
        if nf == 0 {
            stop = Some(StopReason::NothingToDo);
        }

        let mut ctrl = StepControl::new(options.tau0, options.tau_max);
        ctrl.tau_min = options.tau_min.min(ctrl.tau);
        ctrl.armijo = options.armijo;
        ctrl.growth = options.tau_growth;
        ctrl.shrink = options.tau_shrink;
        ctrl.max_backtracks = options.max_backtracks;
        let converged_tau = options.converged_tau.unwrap_or_else(|| {
            options
                .tau_max
                .min((self.free_area / std::f64::consts::PI).powi(2))
        });
        let (mut steps, mut accepted, mut rejected) = (0usize, 0usize, 0usize);
        let mut flow_time = 0.0;
        // An outside stop request or the wall-clock limit, checked between phases.
        let halt =
            |start: &Instant| halt_reason(options.interrupt.as_ref(), options.time_limit, start);

        // The linear bi-Laplacian step, kept only if it lowers the flow energy.
        if let (None, Some(tau_lin)) = (stop, options.linear_step_tau) {
            if options.max_steps == 0 {
                stop = Some(StopReason::MaxSteps);
            } else if let Some(reason) = halt(&start) {
                stop = Some(reason);
            } else {
                steps += 1;
                let tau_lin = tau_lin.min(options.max_flow_time);
                let solved = self.linear_step_scaled(&x, tau_lin, time_scale, method, &mut trial);
                let mut ok = solved.is_ok() && free.iter().all(|&v| is_finite(&trial[v]));
                let mut e_t = f64::NAN;
                if ok {
                    let t = Instant::now();
                    e_t = energy.value_and_gradient(&trial, &mut g_trial);
                    self.timings.energy_and_gradient += t.elapsed().as_secs_f64();
                    ok = e_t.is_finite() && e_t <= e;
                }
                let mut max_disp = 0.0;
                if ok {
                    max_disp = free
                        .iter()
                        .map(|&v| (trial[v] - x[v]).norm())
                        .fold(0.0, f64::max);
                    std::mem::swap(&mut x, &mut trial);
                    std::mem::swap(&mut g, &mut g_trial);
                    e = e_t;
                    gnorm = grad_norm(&g);
                    w = evaluate_monitor(&x, &mut self.timings);
                    flow_time += tau_lin;
                    accepted += 1;
                } else {
                    rejected += 1;
                }
                // Keep the trial buffer equal to x on held vertices (it is, bitwise: the
                // linear step copies them) and on free ones for the next trial's base.
                trial.copy_from_slice(&x);
                record = StepRecord {
                    step: steps,
                    kind: StepKind::Linear,
                    tau: tau_lin,
                    step_size: 1.0,
                    energy: e,
                    willmore_energy: w,
                    grad_norm: gnorm,
                    max_displacement: max_disp,
                    accepted: ok,
                    seconds: start.elapsed().as_secs_f64(),
                    flow_time,
                };
                if ok {
                    observer.accepted_positions(&x);
                }
                if observer.observe(&record).is_break() {
                    stop = Some(StopReason::Observer);
                }
            }
        }

        while stop.is_none() {
            if steps >= options.max_steps {
                stop = Some(StopReason::MaxSteps);
                break;
            }
            if flow_time >= options.max_flow_time * (1.0 - 1e-12) {
                stop = Some(StopReason::FlowTime);
                break;
            }
            if gnorm <= options.grad_tol * gnorm0 {
                stop = Some(StopReason::SmallGradient);
                break;
            }
            if let Some(reason) = halt(&start) {
                stop = Some(reason);
                break;
            }
            let tau = ctrl.tau.min(options.max_flow_time - flow_time);
            steps += 1;

            // Assemble and solve (M + τB) Δ = −τ g at the current positions.
            let t = Instant::now();
            self.system.update(&x);
            self.timings.assembly += t.elapsed().as_secs_f64();
            if let Some(reason) = halt(&start) {
                steps -= 1;
                stop = Some(reason);
                break;
            }
            if options.normal_only {
                crate::mesh::vertex_normals_into(&x, &self.system.faces, &mut normals);
            }
            let project = |v: usize, d: Vec3| {
                if options.normal_only {
                    normals[v] * normals[v].dot(&d)
                } else {
                    d
                }
            };
            for (a, &v) in free.iter().enumerate() {
                for (c, &gc) in project(v, g[v]).iter().enumerate() {
                    self.rhs[c * nf + a] = -tau * gc;
                }
            }
            let solved = self.solve(tau, time_scale, method);
            if let Some(reason) = halt(&start) {
                steps -= 1;
                stop = Some(reason);
                break;
            }
            let mut slope = 0.0;
            let mut finite = solved.is_ok();
            if finite {
                for (a, d) in delta.iter_mut().enumerate() {
                    let solution = Vec3::new(self.rhs[a], self.rhs[nf + a], self.rhs[2 * nf + a]);
                    *d = project(free[a], solution);
                    finite &= is_finite(d);
                    slope += g[free[a]].dot(d);
                }
            }
            if finite && -slope <= 1e-14 * e.abs() {
                // Nothing left to gain above rounding level.
                steps -= 1;
                stop = Some(StopReason::Converged);
                break;
            }

            // Backtracking line search on s with the Armijo test.
            let mut taken = None;
            let mut last_s = 0.0;
            if finite && slope < 0.0 {
                for s in ctrl.step_sizes() {
                    if let Some(reason) = halt(&start) {
                        stop = Some(reason);
                        break;
                    }
                    last_s = s;
                    let mut ok = true;
                    for (a, &v) in free.iter().enumerate() {
                        trial[v] = x[v] + delta[a] * s;
                        ok &= is_finite(&trial[v]);
                    }
                    if !ok {
                        continue;
                    }
                    let t = Instant::now();
                    let e_t = energy.value_and_gradient(&trial, &mut g_trial);
                    self.timings.energy_and_gradient += t.elapsed().as_secs_f64();
                    if ctrl.armijo_accepts(e, e_t, s, slope) {
                        taken = Some((s, e_t));
                        break;
                    }
                }
            }
            if stop.is_some() && taken.is_none() {
                // The step was abandoned mid-way: it is not a step.
                steps -= 1;
                break;
            }
            match taken {
                Some((s, e_t)) => {
                    let max_disp = delta.iter().map(|d| d.norm() * s).fold(0.0, f64::max);
                    std::mem::swap(&mut x, &mut trial);
                    std::mem::swap(&mut g, &mut g_trial);
                    let rel = (e - e_t) / e.abs().max(f64::MIN_POSITIVE);
                    e = e_t;
                    gnorm = grad_norm(&g);
                    w = evaluate_monitor(&x, &mut self.timings);
                    flow_time += s * tau;
                    accepted += 1;
                    ctrl.accepted(s);
                    record = StepRecord {
                        step: steps,
                        kind: StepKind::Implicit,
                        tau,
                        step_size: s,
                        energy: e,
                        willmore_energy: w,
                        grad_norm: gnorm,
                        max_displacement: max_disp,
                        accepted: true,
                        seconds: start.elapsed().as_secs_f64(),
                        flow_time,
                    };
                    // Both buffers must agree on free vertices before the next trial writes
                    // into `trial` (held ones are never written, so they agree bitwise).
                    for &v in &free {
                        trial[v] = x[v];
                    }
                    if rel < options.rel_tol && tau >= converged_tau * (1.0 - 1e-12) {
                        stop = Some(StopReason::Converged);
                    }
                    observer.accepted_positions(&x);
                }
                None => {
                    rejected += 1;
                    for &v in &free {
                        trial[v] = x[v];
                    }
                    if !ctrl.rejected() {
                        stop = Some(StopReason::StepTooSmall);
                    }
                    record = StepRecord {
                        step: steps,
                        kind: StepKind::Implicit,
                        tau,
                        step_size: last_s,
                        energy: e,
                        willmore_energy: w,
                        grad_norm: gnorm,
                        max_displacement: 0.0,
                        accepted: false,
                        seconds: start.elapsed().as_secs_f64(),
                        flow_time,
                    };
                }
            }
            if observer.observe(&record).is_break() {
                stop = Some(StopReason::Observer);
            }
        }

        for &v in &free {
            positions[v] = x[v];
        }
        let t1 = self.timings;
        let counts = self.solve_counts();
        Ok(FlowReport {
            initial_energy: e0,
            final_energy: e,
            initial_willmore_energy: w0,
            final_willmore_energy: w,
            steps,
            accepted_steps: accepted,
            rejected_steps: rejected,
            seconds: start.elapsed().as_secs_f64(),
            stop_reason: stop.unwrap_or(StopReason::MaxSteps),
            flow_time,
            free_vertices: nf,
            held_vertices: n - nf,
            symbolic_factorizations: self.symbolic_factorizations(),
            numeric_factorizations: self.numeric_factorizations() - numeric0,
            linear_solver: method.name(),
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
        })
    }
}

#[inline]
fn is_finite(p: &Vec3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}
