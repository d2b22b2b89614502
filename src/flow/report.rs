//! The summary of a flow run: energies, step counts, why it stopped, and where the time
//! went.

use serde::Serialize;

/// Why a flow stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The relative energy decrease of an accepted step at a converged time step fell below
    /// the tolerance, or the predicted decrease fell below rounding level.
    Converged,
    /// The gradient norm fell below its tolerance (relative to the initial gradient).
    SmallGradient,
    /// The step limit was reached.
    MaxSteps,
    /// The flow time limit (the bounded amount of fairing) was reached.
    FlowTime,
    /// The wall-clock limit was reached (checked between the phases of a step).
    TimeLimit,
    /// A stop was requested through an [`Interrupt`](super::Interrupt) (e.g. Ctrl-C).
    Interrupted,
    /// Steps kept being rejected until τ fell below its minimum.
    StepTooSmall,
    /// The observer asked to stop.
    Observer,
    /// No vertex is free to move.
    NothingToDo,
    /// L-BFGS (argmin) ended on its own criterion (e.g. a failed line search).
    Solver,
}

impl StopReason {
    /// The snake_case name used in JSON and logs.
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::SmallGradient => "small_gradient",
            StopReason::MaxSteps => "max_steps",
            StopReason::FlowTime => "flow_time",
            StopReason::TimeLimit => "time_limit",
            StopReason::Interrupted => "interrupted",
            StopReason::StepTooSmall => "step_too_small",
            StopReason::Observer => "observer",
            StopReason::NothingToDo => "nothing_to_do",
            StopReason::Solver => "solver",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Cumulative wall-clock seconds per phase of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PhaseTimings {
    /// Flow energy and gradient evaluations (line-search trials included).
    pub energy_and_gradient: f64,
    /// Recomputing S and M and filling `M + τB`.
    pub assembly: f64,
    /// Numeric Cholesky factorisations.
    pub numeric_factorization: f64,
    /// Triangular solves.
    pub solve: f64,
    /// The symbolic analysis (once per flow).
    pub symbolic_factorization: f64,
    /// Monitored-energy evaluations.
    pub monitor: f64,
}

impl PhaseTimings {
    /// The monitored energy at `x`, its time added to [`PhaseTimings::monitor`]; `None`
    /// without a monitor.
    pub(crate) fn monitor_value<'m>(
        &mut self,
        monitor: Option<&mut (dyn super::energy::MonitorEnergy + 'm)>,
        x: &[crate::Vec3],
    ) -> Option<f64> {
        monitor.map(|m| {
            let t = std::time::Instant::now();
            let w = m.value(x);
            self.monitor += t.elapsed().as_secs_f64();
            w
        })
    }
}

/// Summary of a flow run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlowReport {
    /// Minimised energy of the input.
    pub initial_energy: f64,
    /// Minimised energy of the result.
    pub final_energy: f64,
    /// Monitored energy of the input (`None` without a monitor).
    pub initial_willmore_energy: Option<f64>,
    /// Monitored energy of the result.
    pub final_willmore_energy: Option<f64>,
    /// Steps tried (accepted + rejected; row 0 is not a step).
    pub steps: usize,
    /// Steps taken.
    pub accepted_steps: usize,
    /// Steps rejected.
    pub rejected_steps: usize,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// Accumulated flow time Σ s·τ of the accepted steps.
    pub flow_time: f64,
    /// Vertices the flow could move.
    pub free_vertices: usize,
    /// Vertices held in place.
    pub held_vertices: usize,
    /// Symbolic Cholesky analyses (1 per implicit flow, 0 for L-BFGS).
    pub symbolic_factorizations: usize,
    /// Numeric Cholesky factorisations.
    pub numeric_factorizations: usize,
    /// The step solver's method in this run (`iterative`, `direct-reuse` or `direct`;
    /// [`crate::flow::step_solver::LinearSolver`]).
    pub linear_solver: &'static str,
    /// Step systems solved iteratively (Jacobi-PCG, or CG preconditioned by an old factor).
    pub iterative_solves: usize,
    /// CG iterations over all iterative solves.
    pub cg_iterations: usize,
    /// Where the time went.
    pub timings: PhaseTimings,
}
