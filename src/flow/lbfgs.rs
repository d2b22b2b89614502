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
    mut monitor: Option<&mut dyn MonitorEnergy>,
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
    let p0: Vec<f64> = free
        .iter()
        .flat_map(|&v| [positions[v].x, positions[v].y, positions[v].z])
        .collect();
    let mut timings = PhaseTimings::default();
    let mut eval_monitor = |x: &[Vec3], timings: &mut PhaseTimings| {
        monitor.as_mut().map(|m| {
            let t = Instant::now();
            let w = m.value(x);
            timings.monitor += t.elapsed().as_secs_f64();
            w
        })
    };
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
    let norm = |g: &[f64]| g.iter().map(|v| v * v).sum::<f64>().sqrt();
    let gnorm0 = norm(&g0);
    let w0 = eval_monitor(positions, &mut timings);
    let mut record = StepRecord {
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
    let mut stop = None;
    observer.accepted_positions(positions);
    if observer.observe(&record).is_break() {
        stop = Some(StopReason::Observer);
    }
    if free.is_empty() {
        stop = Some(StopReason::NothingToDo);
    }

    let mut best = p0.clone();
    let (mut e, mut w) = (e0, w0);
    let (mut steps, mut accepted, mut rejected) = (0, 0, 0);
    let mut problem = Problem::new(problem);
    let mut solver = LBFGS::new(MoreThuenteLineSearch::new(), options.memory);
    let mut state: Option<LbfgsState> = None;
    if stop.is_none() {
        let init = IterState::new().param(p0.clone()).cost(e0).gradient(g0);
        match solver.init(&mut problem, init) {
            Ok((mut s, _)) => {
                s.update();
                state = Some(s);
            }
            Err(_) => stop = Some(StopReason::Solver),
        }
    }
    let mut x = positions.to_vec();
    while stop.is_none() {
        if steps >= options.max_steps {
            stop = Some(StopReason::MaxSteps);
            break;
        }
        if let Some(reason) = halt_reason(options.interrupt.as_ref(), options.time_limit, &start) {
            stop = Some(reason);
            break;
        }
        let Some(current) = state.take() else {
            stop = Some(StopReason::Solver);
            break;
        };
        steps += 1;
        let (mut next, _) = match solver.next_iter(&mut problem, current) {
            Ok(r) => r,
            Err(_) => {
                rejected += 1;
                stop = Some(StopReason::Solver);
                break;
            }
        };
        next.update();
        next.increment_iter();
        let e_new = next.get_cost();
        let p_new = next.get_param().cloned().unwrap_or_else(|| best.clone());
        let finite = p_new.iter().all(|c| c.is_finite());
        if !(e_new.is_finite() && finite && e_new <= e) {
            rejected += 1;
            stop = Some(StopReason::Solver);
            record = StepRecord {
                step: steps,
                accepted: false,
                max_displacement: 0.0,
                seconds: start.elapsed().as_secs_f64(),
                ..record
            };
            let _ = observer.observe(&record);
            break;
        }
        let max_disp = (0..free.len())
            .map(|a| {
                let d = Vec3::new(
                    p_new[3 * a] - best[3 * a],
                    p_new[3 * a + 1] - best[3 * a + 1],
                    p_new[3 * a + 2] - best[3 * a + 2],
                );
                d.norm()
            })
            .fold(0.0, f64::max);
        for (a, &v) in free.iter().enumerate() {
            x[v] = Vec3::new(p_new[3 * a], p_new[3 * a + 1], p_new[3 * a + 2]);
        }
        let rel = (e - e_new) / e.abs().max(f64::MIN_POSITIVE);
        e = e_new;
        w = eval_monitor(&x, &mut timings);
        best = p_new;
        accepted += 1;
        let gnorm = next.get_gradient().map_or(0.0, |g| norm(g));
        record = StepRecord {
            step: steps,
            kind: StepKind::Lbfgs,
            tau: 0.0,
            step_size: 0.0,
            energy: e,
            willmore_energy: w,
            grad_norm: gnorm,
            max_displacement: max_disp,
            accepted: true,
            seconds: start.elapsed().as_secs_f64(),
            flow_time: 0.0,
        };
        observer.accepted_positions(&x);
        if observer.observe(&record).is_break() {
            stop = Some(StopReason::Observer);
        } else if gnorm <= options.grad_tol * gnorm0 {
            stop = Some(StopReason::SmallGradient);
        } else if rel < options.rel_tol {
            stop = Some(StopReason::Converged);
        }
        state = Some(next);
    }
    for (a, &v) in free.iter().enumerate() {
        positions[v] = Vec3::new(best[3 * a], best[3 * a + 1], best[3 * a + 2]);
    }
    timings.energy_and_gradient = problem
        .problem
        .as_ref()
        .map_or(0.0, |p| *p.seconds.borrow());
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
        flow_time: 0.0,
        free_vertices: free.len(),
        held_vertices: n - free.len(),
        symbolic_factorizations: 0,
        numeric_factorizations: 0,
        linear_solver: "none",
        iterative_solves: 0,
        cg_iterations: 0,
        timings,
    })
}
