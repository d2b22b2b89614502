//! The implicit Willmore-gradient flow (DESIGN §4) and what surrounds it.
//!
//! * [`energy`]: the [`FlowEnergy`] trait (value; value and gradient into a caller's
//!   buffer) that any minimised energy implements, [`WeightedSum`] for mixed energies, and
//!   the [`MonitorEnergy`] hook for the monitored figure;
//! * [`ordering`]: nested dissection, the fill-reducing order of the sparse Cholesky factor;
//! * [`consistent`]: [`ConsistentMonitor`], the consistent `W_h` as that monitored figure;
//! * [`implicit`]: [`ImplicitFlow`], the flow `(M + τB) Δ = −τ g` with `B = ½ S W M⁻¹ S`,
//!   and the linear bi-Laplacian step;
//! * `system` (internal): the step matrix on the free vertices with a fixed pattern;
//! * [`solver`]: faer's sparse Cholesky, symbolic analysis once, numeric per step;
//! * [`iterative`]: preconditioned conjugate gradients, three coordinates at once;
//! * [`step_solver`]: [`LinearSolver`], the choice between them per run (iterative for
//!   bounded runs, a reused factor for runs to convergence);
//! * [`interrupt`]: [`Interrupt`], a stop request from another thread (Ctrl-C, a watchdog);
//! * [`step_control`]: Armijo test, τ growth and shrink;
//! * [`constraints`]: held vertices (boundary, lists, regions, rings) and vertex-list files;
//! * [`monitor`]: per-step records, observers, CSV;
//! * [`report`]: the run's summary and stop reasons;
//! * [`lbfgs`]: the same energy with argmin's L-BFGS and More–Thuente;
//! * [`fairing`]: scale-aware defaults (bounded fairing vs convergence) and [`fair`].

pub mod consistent;
pub mod consistent_energy;
pub mod constraints;
pub mod energy;
pub mod fairing;
pub mod implicit;
pub mod interrupt;
pub mod iterative;
pub mod lbfgs;
pub mod monitor;
pub mod ordering;
pub mod report;
pub mod solver;
pub mod step_control;
pub mod step_solver;
mod system;

pub use consistent::ConsistentMonitor;
pub use constraints::{parse_vertex_list, read_vertex_list, Constraints};
pub use energy::{FlowEnergy, MonitorEnergy, WeightedSum};
pub use fairing::{
    component_time_scale, fair, fair_default, plan_fairing, Extent, FairingOptions, FairingPlan,
    Method,
};
pub use implicit::{FlowOptions, ImplicitFlow};
pub use interrupt::Interrupt;
pub use lbfgs::{minimize_lbfgs, LbfgsOptions};
pub use monitor::{FlowObserver, NoObserver, Recorder, StepKind, StepRecord, CSV_HEADER};
pub use report::{FlowReport, PhaseTimings, StopReason};
pub use step_control::StepControl;
pub use step_solver::LinearSolver;
