//! The same energy minimised with argmin's L-BFGS and a More–Thuente line search, over the
//! free vertices' coordinates, reporting through the same observer as the implicit flow.
//!
//! argmin's solver is driven one iteration at a time here (instead of through its
//! `Executor`), so the observer sees every iteration as it happens, the wall-clock limit
//! and step limit apply between iterations, and a failed line search ends the run with the
//! last accepted positions instead of an error.

use super::constraints::Constraints;
use super::energy::{FlowEnergy, MonitorEnergy};
use super::interrupt::{halt_reason, Interrupt};
use super::monitor::{FlowObserver, StepKind, StepRecord};
use super::report::{FlowReport, PhaseTimings, StopReason};
use crate::{Error, Result, Vec3};
use argmin::core::{CostFunction, Gradient, IterState, Problem, Solver, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use std::cell::RefCell;
use std::time::{Duration, Instant};

/// Options of [`minimize_lbfgs`].
#[derive(Clone, Debug, PartialEq)]
pub struct LbfgsOptions {
    /// Maximum number of iterations.
    pub max_steps: usize,
    /// Number of correction pairs kept.
    pub memory: usize,
    /// Stop when an iteration lowers the energy by less than this fraction of it.
    pub rel_tol: f64,
    /// Stop when the gradient norm falls below this fraction of the initial one.
    pub grad_tol: f64,
    /// Wall-clock limit, checked between iterations.
    pub time_limit: Option<Duration>,
    /// A stop request from another thread, checked between iterations.
    pub interrupt: Option<Interrupt>,
}

impl Default for LbfgsOptions {
    fn default() -> Self {
        LbfgsOptions {
            max_steps: 1000,
            memory: 10,
            rel_tol: 1e-9,
            grad_tol: 1e-9,
            time_limit: None,
            interrupt: None,
        }
    }
}

/// A cached evaluation: parameters, energy, gradient.
type Evaluation = (Vec<f64>, f64, Vec<f64>);

/// The energy as a function of the free coordinates (x, y, z of each free vertex in
/// order), with the gradient of the last cost evaluation cached for argmin's separate
/// gradient call.
struct FreeProblem<'a> {
    energy: RefCell<&'a mut dyn FlowEnergy>,
    free: &'a [usize],
    positions: RefCell<Vec<Vec3>>,
    gradient: RefCell<Vec<Vec3>>,
    cache: RefCell<Option<Evaluation>>,
    seconds: RefCell<f64>,
}

impl FreeProblem<'_> {
    fn evaluate(&self, p: &[f64]) -> (f64, Vec<f64>) {
        if let Some((q, e, g)) = self.cache.borrow().as_ref() {
            if q.as_slice() == p {
                return (*e, g.clone());
            }
        }
        let t = Instant::now();
        let mut x = self.positions.borrow_mut();
        for (a, &v) in self.free.iter().enumerate() {
            x[v] = Vec3::new(p[3 * a], p[3 * a + 1], p[3 * a + 2]);
        }
        let mut grad = self.gradient.borrow_mut();
        let e = self.energy.borrow_mut().value_and_gradient(&x, &mut grad);
        let e = if e.is_finite() { e } else { f64::INFINITY };
        let g: Vec<f64> = self
            .free
            .iter()
            .flat_map(|&v| [grad[v].x, grad[v].y, grad[v].z])
            .collect();
        *self.seconds.borrow_mut() += t.elapsed().as_secs_f64();
        *self.cache.borrow_mut() = Some((p.to_vec(), e, g.clone()));
        (e, g)
    }
}

impl CostFunction for FreeProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.evaluate(p).0)
    }
}

impl Gradient for FreeProblem<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, p: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        Ok(self.evaluate(p).1)
    }
}

type LbfgsState = IterState<Vec<f64>, Vec<f64>, (), (), (), f64>;

/// argmin's L-BFGS with a More–Thuente line search over the free coordinates.
type Lbfgs = LBFGS<MoreThuenteLineSearch<Vec<f64>, Vec<f64>, f64>, Vec<f64>, Vec<f64>, f64>;

/// Minimise `energy` over the free vertices of `constraints` (held vertices are never
/// written) with L-BFGS and a More–Thuente line search. Records go to `observer` (kind
/// [`StepKind::Lbfgs`], τ and step size 0), the monitored energy is evaluated at the start
/// and after every iteration. An iteration that would raise the energy or produce a
/// non-finite one is not taken; the run stops there.
pub fn minimize_lbfgs(
    positions: &mut [Vec3],
    energy: &mut dyn FlowEnergy,
    constraints: &Constraints,
    options: &LbfgsOptions,
    monitor: Option<&mut dyn MonitorEnergy>,
    observer: &mut dyn FlowObserver,
) -> Result<FlowReport> {
    let n = positions.len();
    if constraints.num_vertices() != n || energy.num_vertices() != n {
        return Err(Error::BadInput(format!(
            "L-BFGS: {n} positions, constraints for {}, energy for {} vertices",
            constraints.num_vertices(),
            energy.num_vertices()
        )));
    }
    if options.memory == 0 {
        return Err(Error::BadInput("L-BFGS: memory must be at least 1".into()));
    }
    let start = Instant::now();
    let free: Vec<usize> = (0..n).filter(|&v| !constraints.is_held(v)).collect();
    let p0 = free_coordinates(positions, &free);
    let problem = FreeProblem {
        energy: RefCell::new(energy),
        free: &free,
        positions: RefCell::new(positions.to_vec()),
        gradient: RefCell::new(vec![Vec3::zeros(); n]),
        cache: RefCell::new(None),
        seconds: RefCell::new(0.0),
    };
    let (e0, g0) = problem.evaluate(&p0);
    if !e0.is_finite() {
        return Err(Error::Compute(
            "L-BFGS: the energy of the input is not finite".into(),
        ));
    }
    // Shorten the trait object's lifetime to the run's (a coercion `Option` does not do).
    let monitor = monitor.map(|m| m as &mut dyn MonitorEnergy);
    let mut run = LbfgsRun::start(
        positions,
        &free,
        options,
        monitor,
        observer,
        start,
        e0,
        norm(&g0),
    );
    let mut problem = Problem::new(problem);
    let mut solver = Lbfgs::new(MoreThuenteLineSearch::new(), options.memory);
    let mut state = run.init_solver(&mut solver, &mut problem, p0, g0);
    while run.stop.is_none() {
        state = run.iteration(&mut solver, &mut problem, state);
    }
    for (a, &v) in free.iter().enumerate() {
        positions[v] = Vec3::new(run.best[3 * a], run.best[3 * a + 1], run.best[3 * a + 2]);
    }
    run.timings.energy_and_gradient = problem
        .problem
        .as_ref()
        .map_or(0.0, |p| *p.seconds.borrow());
    Ok(run.report(n))
}

/// x, y, z of each free vertex, in order.
fn free_coordinates(positions: &[Vec3], free: &[usize]) -> Vec<f64> {
    free.iter()
        .flat_map(|&v| [positions[v].x, positions[v].y, positions[v].z])
        .collect()
}

/// Euclidean norm of a coordinate vector.
fn norm(g: &[f64]) -> f64 {
    g.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The state of one [`minimize_lbfgs`] run: the best (last accepted) coordinates, the
/// energies, the counters and the last row reported.
struct LbfgsRun<'a> {
    options: &'a LbfgsOptions,
    monitor: Option<&'a mut dyn MonitorEnergy>,
    observer: &'a mut dyn FlowObserver,
    start: Instant,
    free: &'a [usize],
    /// The last accepted free coordinates.
    best: Vec<f64>,
    /// All positions at `best`.
    x: Vec<Vec3>,
    e0: f64,
    w0: Option<f64>,
    e: f64,
    w: Option<f64>,
    gnorm0: f64,
    steps: usize,
    accepted: usize,
    rejected: usize,
    record: StepRecord,
    stop: Option<StopReason>,
    timings: PhaseTimings,
}

impl<'a> LbfgsRun<'a> {
    /// The run at the input (energy `e0`, gradient norm `gnorm0`): the monitor's first
    /// value and row 0 for the observer.
    #[allow(clippy::too_many_arguments)]
    fn start(
        positions: &[Vec3],
        free: &'a [usize],
        options: &'a LbfgsOptions,
        mut monitor: Option<&'a mut dyn MonitorEnergy>,
        observer: &'a mut dyn FlowObserver,
        start: Instant,
        e0: f64,
        gnorm0: f64,
    ) -> Self {
        let mut timings = PhaseTimings::default();
        let w0 = timings.monitor_value(monitor.as_deref_mut(), positions);
        let record = StepRecord {
            step: 0,
            kind: StepKind::Lbfgs,
            tau: 0.0,
            step_size: 0.0,
            energy: e0,
            willmore_energy: w0,
            grad_norm: gnorm0,
            max_displacement: 0.0,
            accepted: true,
            seconds: start.elapsed().as_secs_f64(),
            flow_time: 0.0,
        };
        let mut run = LbfgsRun {
            options,
            monitor,
            observer,
            start,
            free,
            best: free_coordinates(positions, free),
            x: positions.to_vec(),
            e0,
            w0,
            e: e0,
            w: w0,
            gnorm0,
            steps: 0,
            accepted: 0,
            rejected: 0,
            record,
            stop: None,
            timings,
        };
        run.observer.accepted_positions(positions);
        if run.observer.observe(&run.record).is_break() {
            run.stop = Some(StopReason::Observer);
        }
        if free.is_empty() {
            run.stop = Some(StopReason::NothingToDo);
        }
        run
    }

    /// argmin's state at the input (coordinates `p0`, gradient `g0`); `None` (and the run
    /// stopped) when the solver cannot start.
    fn init_solver(
        &mut self,
        solver: &mut Lbfgs,
        problem: &mut Problem<FreeProblem<'_>>,
        p0: Vec<f64>,
        g0: Vec<f64>,
    ) -> Option<LbfgsState> {
        if self.stop.is_some() {
            return None;
        }
        let init = IterState::new().param(p0).cost(self.e0).gradient(g0);
        match solver.init(problem, init) {
            Ok((mut s, _)) => {
                s.update();
                Some(s)
            }
            Err(_) => {
                self.stop = Some(StopReason::Solver);
                None
            }
        }
    }

    /// One iteration from `state`, accepted when it lowers the energy to a finite value
    /// at finite coordinates; otherwise (or at the step limit, a halt, a solver error) the
    /// run stops. Returns the state for the next iteration.
    fn iteration(
        &mut self,
        solver: &mut Lbfgs,
        problem: &mut Problem<FreeProblem<'_>>,
        state: Option<LbfgsState>,
    ) -> Option<LbfgsState> {
        if self.steps >= self.options.max_steps {
            self.stop = Some(StopReason::MaxSteps);
            return None;
        }
        let options = self.options;
        if let Some(reason) =
            halt_reason(options.interrupt.as_ref(), options.time_limit, &self.start)
        {
            self.stop = Some(reason);
            return None;
        }
        let Some(current) = state else {
            self.stop = Some(StopReason::Solver);
            return None;
        };
        self.steps += 1;
        let Ok((mut next, _)) = solver.next_iter(problem, current) else {
            self.rejected += 1;
            self.stop = Some(StopReason::Solver);
            return None;
        };
        next.update();
        next.increment_iter();
        let e_new = next.get_cost();
        let p_new = next
            .get_param()
            .cloned()
            .unwrap_or_else(|| self.best.clone());
        let finite = p_new.iter().all(|c| c.is_finite());
        if !(e_new.is_finite() && finite && e_new <= self.e) {
            self.reject();
            return None;
        }
        self.accept(p_new, e_new, next.get_gradient().map_or(0.0, |g| norm(g)));
        Some(next)
    }

    /// The iteration is not taken: report it as rejected and stop.
    fn reject(&mut self) {
        self.rejected += 1;
        self.stop = Some(StopReason::Solver);
        self.record = StepRecord {
            step: self.steps,
            accepted: false,
            max_displacement: 0.0,
            seconds: self.start.elapsed().as_secs_f64(),
            ..self.record
        };
        let _ = self.observer.observe(&self.record);
    }

    /// Take the iteration's coordinates `p_new` (energy `e_new`, gradient norm `gnorm`),
    /// report it and stop on the observer's request, a small gradient or a small decrease.
    fn accept(&mut self, p_new: Vec<f64>, e_new: f64, gnorm: f64) {
        let max_disp = p_new
            .chunks_exact(3)
            .zip(self.best.chunks_exact(3))
            .map(|(p, b)| Vec3::new(p[0] - b[0], p[1] - b[1], p[2] - b[2]).norm())
            .fold(0.0, f64::max);
        for (a, &v) in self.free.iter().enumerate() {
            self.x[v] = Vec3::new(p_new[3 * a], p_new[3 * a + 1], p_new[3 * a + 2]);
        }
        let rel = (self.e - e_new) / self.e.abs().max(f64::MIN_POSITIVE);
        self.e = e_new;
        self.w = self
            .timings
            .monitor_value(self.monitor.as_deref_mut(), &self.x);
        self.best = p_new;
        self.accepted += 1;
        self.record = StepRecord {
            step: self.steps,
            kind: StepKind::Lbfgs,
            tau: 0.0,
            step_size: 0.0,
            energy: self.e,
            willmore_energy: self.w,
            grad_norm: gnorm,
            max_displacement: max_disp,
            accepted: true,
            seconds: self.start.elapsed().as_secs_f64(),
            flow_time: 0.0,
        };
        self.observer.accepted_positions(&self.x);
        if self.observer.observe(&self.record).is_break() {
            self.stop = Some(StopReason::Observer);
        } else if gnorm <= self.options.grad_tol * self.gnorm0 {
            self.stop = Some(StopReason::SmallGradient);
        } else if rel < self.options.rel_tol {
            self.stop = Some(StopReason::Converged);
        }
    }

    /// The report of the finished run on `n` vertices.
    fn report(&self, n: usize) -> FlowReport {
        FlowReport {
            initial_energy: self.e0,
            final_energy: self.e,
            initial_willmore_energy: self.w0,
            final_willmore_energy: self.w,
            steps: self.steps,
            accepted_steps: self.accepted,
            rejected_steps: self.rejected,
            seconds: self.start.elapsed().as_secs_f64(),
            stop_reason: self.stop.unwrap_or(StopReason::MaxSteps),
            flow_time: 0.0,
            free_vertices: self.free.len(),
            held_vertices: n - self.free.len(),
            symbolic_factorizations: 0,
            numeric_factorizations: 0,
            linear_solver: "none",
            iterative_solves: 0,
            cg_iterations: 0,
            timings: self.timings,
        }
    }
}
