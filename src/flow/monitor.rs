//! The energy monitor: one [`StepRecord`] per step, handed to a [`FlowObserver`] as the flow
//! runs, and the CSV form of the records.

use crate::Vec3;
use std::ops::ControlFlow;

/// What produced a record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// Row 0: the input, before any step.
    Initial,
    /// The linear implicit bi-Laplacian step `(M + τ·½SM⁻¹S) x = M x₀` that starts the
    /// default fairing (accepted only if it lowers the flow energy).
    Linear,
    /// A step of the implicit flow `(M + τB) Δ = −τ g`.
    Implicit,
    /// An iteration of L-BFGS.
    Lbfgs,
    /// An iteration of the denoiser (normal filter + vertex update, [`crate::denoise`]).
    Denoise,
}

/// One row of the energy monitor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Step number; 0 is the input.
    pub step: usize,
    /// What produced the row.
    pub kind: StepKind,
    /// Time step τ of the linear system (0 for row 0 and for L-BFGS).
    pub tau: f64,
    /// Step size s along the solved direction (the last one tried on a rejected row; for
    /// L-BFGS the More–Thuente step length is not exposed and this is 0).
    pub step_size: f64,
    /// The minimised energy after the step (unchanged on a rejected row; never higher than
    /// the previous row's on an accepted row).
    pub energy: f64,
    /// The monitored energy (consistent `W_h` when available) after the step; `None` when
    /// the flow runs without a monitor.
    pub willmore_energy: Option<f64>,
    /// Euclidean norm of the energy's gradient over the free vertices, after the step.
    pub grad_norm: f64,
    /// Largest vertex displacement of the step (0 on a rejected row).
    pub max_displacement: f64,
    /// Whether the step was taken.
    pub accepted: bool,
    /// Wall-clock seconds since the flow started.
    pub seconds: f64,
    /// Accumulated flow time Σ s·τ over accepted steps (the linear step counts its τ).
    pub flow_time: f64,
}

/// The CSV header of [`StepRecord::csv_row`].
pub const CSV_HEADER: &str =
    "step,tau,step_size,energy,willmore_energy,grad_norm,max_displacement,accepted,seconds";

impl StepRecord {
    /// Row 0: the input, with its energy, monitored energy and gradient norm, before any
    /// step (accepted, no displacement, no flow time).
    pub fn initial(
        energy: f64,
        willmore_energy: Option<f64>,
        grad_norm: f64,
        seconds: f64,
    ) -> Self {
        StepRecord {
            step: 0,
            kind: StepKind::Initial,
            tau: 0.0,
            step_size: 0.0,
            energy,
            willmore_energy,
            grad_norm,
            max_displacement: 0.0,
            accepted: true,
            seconds,
            flow_time: 0.0,
        }
    }

    /// The record as a CSV row matching [`CSV_HEADER`] (full precision; `willmore_energy`
    /// empty when not monitored; `accepted` as `true`/`false`).
    pub fn csv_row(&self) -> String {
        let w = self
            .willmore_energy
            .map(|w| format!("{w:e}"))
            .unwrap_or_default();
        format!(
            "{},{:e},{:e},{:e},{},{:e},{:e},{},{:.6}",
            self.step,
            self.tau,
            self.step_size,
            self.energy,
            w,
            self.grad_norm,
            self.max_displacement,
            self.accepted,
            self.seconds
        )
    }
}

/// Receives each record as the flow produces it; returning `ControlFlow::Break(())` stops
/// the flow after that step (stop reason [`crate::flow::StopReason::Observer`]).
///
/// Any `FnMut(&StepRecord) -> ControlFlow<()>` is an observer; [`NoObserver`] ignores
/// everything.
pub trait FlowObserver {
    /// Called once per record, in order, starting with row 0.
    fn observe(&mut self, record: &StepRecord) -> ControlFlow<()>;

    /// Called with every vertex's position for row 0 and after each accepted step, before
    /// [`FlowObserver::observe`]: the state the flow would return if it stopped now (e.g. to
    /// save it when the process is interrupted mid-step). The default ignores it.
    fn accepted_positions(&mut self, _positions: &[Vec3]) {}
}

impl<F: FnMut(&StepRecord) -> ControlFlow<()>> FlowObserver for F {
    fn observe(&mut self, record: &StepRecord) -> ControlFlow<()> {
        self(record)
    }
}

/// An observer that ignores every record.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl FlowObserver for NoObserver {
    fn observe(&mut self, _record: &StepRecord) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// An observer that keeps every record (and forwards it to an inner observer).
#[derive(Debug, Default)]
pub struct Recorder<O = NoObserver> {
    /// The records so far.
    pub records: Vec<StepRecord>,
    /// The observer records are forwarded to.
    pub inner: O,
}

impl Recorder<NoObserver> {
    /// A recorder that only records.
    pub fn new() -> Self {
        Recorder::default()
    }
}

impl<O: FlowObserver> FlowObserver for Recorder<O> {
    fn observe(&mut self, record: &StepRecord) -> ControlFlow<()> {
        self.records.push(*record);
        self.inner.observe(record)
    }

    fn accepted_positions(&mut self, positions: &[Vec3]) {
        self.inner.accepted_positions(positions);
    }
}
