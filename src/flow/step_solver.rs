//! Solving one step's system `(M/σ + τB) Δ = r` on the free vertices, by the cheaper of a
//! direct and an iterative method ([`LinearSolver`]).
//!
//! * **Iterative** (bounded runs: the flow time, so τ, is bounded): Jacobi-preconditioned
//!   CG on the matrix-free operator (two products with the one-ring S per iteration, no
//!   two-ring assembly, no factorisation), warm-started from the previous step's solution
//!   scaled by the ratio of the τ's. If it does not reach the tolerance within
//!   [`JACOBI_MAX_ITERATIONS`], the run switches to the direct method for good.
//! * **Direct** (runs to convergence, τ growing to the object's scale, where Jacobi-PCG
//!   would need thousands of iterations): a numeric factorisation (faer's supernodal
//!   Cholesky, symbolic analysis once) and solve every step.
//! * **Direct with reuse** (`LinearSolver::DirectReuse`, on request): later steps run CG
//!   preconditioned by the last factor (τ changes by a factor 2 or ¼ per step, so the
//!   preconditioned system has a condition number of at most 4) and refactor only when CG
//!   needs more than [`REUSE_MAX_ITERATIONS`]. Measured at 164k vertices it was *slower*
//!   than refactoring (45.6 s against 28.7 s for a bounded run): faer's two triangular
//!   solves cost 1/16 of a numeric factorisation, and ~13 iterations are needed.
//!
//! Every iterative solve stops at a relative residual of [`TOLERANCE`] per coordinate
//! (the direct solve's accuracy for these systems: 2e-8 mean edge lengths at 164k), so the
//! step is the same descent direction to that accuracy and the flow's Armijo test, energy
//! decrease and stop rules are unchanged.

use super::iterative::{pcg, CgOutcome, CgWorkspace};
use super::report::PhaseTimings;
use super::solver::SparseCholesky;
use super::system::BendingSystem;
use crate::{Error, Result, Vec3};
use std::time::Instant;

/// Relative residual at which an iterative solve stops.
pub const TOLERANCE: f64 = 1e-10;
/// Jacobi-PCG iterations allowed before a run switches to the direct method.
pub const JACOBI_MAX_ITERATIONS: usize = 1000;
/// CG iterations preconditioned by an old factor allowed before refactoring.
pub const REUSE_MAX_ITERATIONS: usize = 30;

/// How the step system is solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearSolver {
    /// Iterative when the flow time is bounded, direct otherwise (the default).
    #[default]
    Auto,
    /// Jacobi-PCG (falling back to the direct method if it does not converge).
    Iterative,
    /// Direct with factor reuse: CG preconditioned by the last factor, refactored when
    /// that takes more than [`REUSE_MAX_ITERATIONS`].
    DirectReuse,
    /// A numeric factorisation and direct solve at every step.
    Direct,
}

impl LinearSolver {
    /// `auto`, `iterative`, `direct-reuse` or `direct`.
    pub fn name(&self) -> &'static str {
        match self {
            LinearSolver::Auto => "auto",
            LinearSolver::Iterative => "iterative",
            LinearSolver::DirectReuse => "direct-reuse",
            LinearSolver::Direct => "direct",
        }
    }

    /// The method `Auto` stands for in a run with flow-time limit `max_flow_time`.
    pub fn resolve(self, max_flow_time: f64) -> LinearSolver {
        match self {
            LinearSolver::Auto if max_flow_time.is_finite() => LinearSolver::Iterative,
            LinearSolver::Auto => LinearSolver::Direct,
            other => other,
        }
    }
}

/// Counts of the solves of a run, by method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolveCounts {
    /// Solves by Jacobi-PCG alone.
    pub jacobi_solves: usize,
    /// Solves by CG preconditioned by an old factor.
    pub reused_factor_solves: usize,
    /// Direct solves (each after a numeric factorisation).
    pub direct_solves: usize,
    /// CG iterations over all iterative solves (failed attempts included).
    pub cg_iterations: usize,
}

/// The solver state of one flow: the factor (made when first needed), CG buffers, the
/// previous solution for warm starts.
pub struct StepSolver {
    nf: usize,
    parallel: bool,
    cholesky: Option<SparseCholesky>,
    /// A factor from an earlier step is in `cholesky` (reusable as a preconditioner).
    factored: bool,
    /// Jacobi-PCG failed once in this flow: the direct method from then on.
    jacobi_failed: bool,
    cg: CgBuffers,
    diagonal: Vec<f64>,
    previous: Vec<f64>,
    previous_tau: Option<f64>,
    counts: SolveCounts,
}

impl std::fmt::Debug for StepSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StepSolver")
            .field("free", &self.nf)
            .field("cholesky", &self.cholesky)
            .field("counts", &self.counts)
            .finish()
    }
}

impl StepSolver {
    /// Buffers for `system` (`n` vertices); the factor is made when a step first needs it.
    pub(crate) fn new(system: &BendingSystem, n: usize, parallel: bool) -> Self {
        let nf = system.dim();
        StepSolver {
            nf,
            parallel,
            cholesky: None,
            factored: false,
            jacobi_failed: false,
            cg: CgBuffers {
                workspace: CgWorkspace::new(nf),
                full: vec![Vec3::zeros(); n],
                z: vec![Vec3::zeros(); n],
                guess: vec![0.0; 3 * nf],
            },
            diagonal: vec![0.0; nf],
            previous: vec![0.0; 3 * nf],
            previous_tau: None,
            counts: SolveCounts::default(),
        }
    }

    /// The sparse Cholesky, if one was made.
    pub fn cholesky(&self) -> Option<&SparseCholesky> {
        self.cholesky.as_ref()
    }

    /// The solves so far, by method.
    pub fn counts(&self) -> SolveCounts {
        self.counts
    }

    /// The symbolic analysis, the first time a step needs a factor.
    fn analyse(&mut self, system: &BendingSystem, timings: &mut PhaseTimings) -> Result<()> {
        if self.cholesky.is_none() && self.nf > 0 {
            let t = Instant::now();
            self.cholesky = Some(SparseCholesky::new(
                self.nf,
                system.col_ptr.clone(),
                system.row_idx.clone(),
                self.parallel,
            )?);
            timings.symbolic_factorization += t.elapsed().as_secs_f64();
        }
        Ok(())
    }

    /// Solve `(diag(1/σ) M + τB) Δ = rhs` (after `system.update`): `rhs` holds the three
    /// right-hand-side columns and receives Δ. `method` is already resolved (not `Auto`).
    pub(crate) fn solve(
        &mut self,
        system: &mut BendingSystem,
        tau: f64,
        time_scale: Option<&[f64]>,
        method: LinearSolver,
        rhs: &mut [f64],
        timings: &mut PhaseTimings,
    ) -> Result<()> {
        if self.nf == 0 {
            return Err(Error::Compute("flow: no free vertex".into()));
        }
        self.warm_start(tau);
        let solved = match method {
            LinearSolver::Iterative if !self.jacobi_failed => {
                self.try_jacobi(system, tau, time_scale, rhs, timings)
            }
            LinearSolver::Iterative | LinearSolver::DirectReuse if self.factored => {
                self.try_reused_factor(system, tau, time_scale, rhs, timings)?
            }
            _ => false,
        };
        if !solved {
            self.factor_and_solve(system, tau, time_scale, rhs, timings)?;
        }
        self.previous.copy_from_slice(rhs);
        self.previous_tau = Some(tau);
        Ok(())
    }

    /// The initial guess: the previous solution times τ/τ_prev (Δ ≈ −τ M⁻¹g for small τ),
    /// or zero.
    fn warm_start(&mut self, tau: f64) {
        match self.previous_tau {
            Some(t) if t > 0.0 => {
                let s = tau / t;
                self.cg
                    .guess
                    .iter_mut()
                    .zip(&self.previous)
                    .for_each(|(g, p)| *g = s * p);
            }
            _ => self.cg.guess.iter_mut().for_each(|g| *g = 0.0),
        }
    }

    /// Jacobi-PCG on the matrix-free operator; true (solution in `rhs`) if it converged.
    fn try_jacobi(
        &mut self,
        system: &BendingSystem,
        tau: f64,
        time_scale: Option<&[f64]>,
        rhs: &mut [f64],
        timings: &mut PhaseTimings,
    ) -> bool {
        let t = Instant::now();
        system.diagonal(tau, time_scale, &mut self.diagonal);
        let (nf, diagonal) = (self.nf, &self.diagonal);
        let jacobi = |r: &[f64], out: &mut [f64]| {
            for (k, (o, &r)) in out.iter_mut().zip(r).enumerate() {
                *o = r / diagonal[k % nf];
            }
            Ok(())
        };
        let outcome = self
            .cg
            .solve(system, tau, time_scale, jacobi, JACOBI_MAX_ITERATIONS, rhs)
            .unwrap_or_default();
        timings.solve += t.elapsed().as_secs_f64();
        self.counts.cg_iterations += outcome.iterations;
        if outcome.converged {
            self.counts.jacobi_solves += 1;
        } else {
            self.jacobi_failed = true;
        }
        outcome.converged
    }

    /// CG preconditioned by the factor of an earlier step; true if it converged within
    /// [`REUSE_MAX_ITERATIONS`].
    fn try_reused_factor(
        &mut self,
        system: &BendingSystem,
        tau: f64,
        time_scale: Option<&[f64]>,
        rhs: &mut [f64],
        timings: &mut PhaseTimings,
    ) -> Result<bool> {
        let Some(cholesky) = self.cholesky.as_mut() else {
            return Ok(false);
        };
        let t = Instant::now();
        let factor = |r: &[f64], out: &mut [f64]| {
            out.copy_from_slice(r);
            cholesky.solve_in_place(out, 3)
        };
        let outcome = self
            .cg
            .solve(system, tau, time_scale, factor, REUSE_MAX_ITERATIONS, rhs)?;
        timings.solve += t.elapsed().as_secs_f64();
        self.counts.cg_iterations += outcome.iterations;
        if outcome.converged {
            self.counts.reused_factor_solves += 1;
        }
        Ok(outcome.converged)
    }

    /// Assemble `M + τB`, factor it (symbolic analysis the first time) and solve.
    fn factor_and_solve(
        &mut self,
        system: &mut BendingSystem,
        tau: f64,
        time_scale: Option<&[f64]>,
        rhs: &mut [f64],
        timings: &mut PhaseTimings,
    ) -> Result<()> {
        let t = Instant::now();
        system.assemble(tau, time_scale);
        timings.assembly += t.elapsed().as_secs_f64();
        self.analyse(system, timings)?;
        let cholesky = self
            .cholesky
            .as_mut()
            .ok_or_else(|| Error::Compute("flow: no free vertex".into()))?;
        self.factored = false;
        let t = Instant::now();
        let r = cholesky.factorize(&system.values);
        timings.numeric_factorization += t.elapsed().as_secs_f64();
        r?;
        self.factored = true;
        let t = Instant::now();
        let r = cholesky.solve_in_place(rhs, 3);
        timings.solve += t.elapsed().as_secs_f64();
        self.counts.direct_solves += 1;
        r
    }
}

/// The buffers of the iterative solves: the CG workspace, the operator's two per-vertex
/// scratch arrays and the initial guess (which receives the solution).
struct CgBuffers {
    workspace: CgWorkspace,
    full: Vec<Vec3>,
    z: Vec<Vec3>,
    guess: Vec<f64>,
}

impl CgBuffers {
    /// PCG on the matrix-free step operator from the guess, with `precondition`; on
    /// convergence the solution is copied into `rhs`.
    fn solve(
        &mut self,
        system: &BendingSystem,
        tau: f64,
        time_scale: Option<&[f64]>,
        precondition: impl FnMut(&[f64], &mut [f64]) -> Result<()>,
        max_iterations: usize,
        rhs: &mut [f64],
    ) -> Result<CgOutcome> {
        let (full, z) = (&mut self.full, &mut self.z);
        let outcome = pcg(
            |x, y| system.apply(tau, time_scale, x, full, z, y),
            precondition,
            rhs,
            &mut self.guess,
            TOLERANCE,
            max_iterations,
            &mut self.workspace,
        )?;
        if outcome.converged {
            rhs.copy_from_slice(&self.guess);
        }
        Ok(outcome)
    }
}
