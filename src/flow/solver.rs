//! Sparse Cholesky of the step matrix with faer's low-level API: the symbolic analysis
//! (fill-reducing ordering, elimination tree, supernodal structure) once per pattern, then a numeric
//! LLᵀ factorisation per step into a reused value buffer with reused scratch memory, and
//! in-place solves for the three coordinates at once. Nothing is allocated per step.
//!
//! Counters: [`SparseCholesky::symbolic_factorizations`] and
//! [`SparseCholesky::numeric_factorizations`] count per solver;
//! [`symbolic_factorizations_on_this_thread`] counts every symbolic analysis run on the
//! calling thread, whoever owns the solver, so a test can check that a whole flow did
//! exactly one.

use crate::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::cell::Cell;

thread_local! {
    static SYMBOLIC_ON_THREAD: Cell<usize> = const { Cell::new(0) };
}

/// The fill-reducing ordering of the factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ordering {
    /// faer's approximate minimum degree.
    Amd,
    /// [`super::ordering::nested_dissection`].
    NestedDissection,
}

impl Ordering {
    /// Systems at least this large are ordered by nested dissection.
    pub const NESTED_DISSECTION_FROM: usize = 100_000;

    /// The ordering for an `n × n` system: nested dissection from
    /// [`Ordering::NESTED_DISSECTION_FROM`] on, AMD below; `FAIR_ORDERING=amd|nd` overrides
    /// it (for benchmarks of the orderings themselves).
    pub fn for_dimension(n: usize) -> Ordering {
        match std::env::var("FAIR_ORDERING").ok().as_deref() {
            Some("amd") => Ordering::Amd,
            Some("nd") => Ordering::NestedDissection,
            _ if n >= Self::NESTED_DISSECTION_FROM => Ordering::NestedDissection,
            _ => Ordering::Amd,
        }
    }

    /// True for [`Ordering::NestedDissection`].
    pub fn is_nested_dissection(self) -> bool {
        self == Ordering::NestedDissection
    }
}

/// Number of symbolic Cholesky analyses run so far on the calling thread.
pub fn symbolic_factorizations_on_this_thread() -> usize {
    SYMBOLIC_ON_THREAD.with(|c| c.get())
}

/// A sparse symmetric positive definite solver for a fixed pattern (upper triangle, CSC).
pub struct SparseCholesky {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    par: Par,
    factored: bool,
    symbolic_count: usize,
    numeric_count: usize,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("n", &self.n)
            .field("nnz", &self.row_idx.len())
            .field("factor_nnz", &self.l_values.len())
            .field("symbolic_count", &self.symbolic_count)
            .field("numeric_count", &self.numeric_count)
            .finish()
    }
}

impl SparseCholesky {
    /// Symbolic analysis of the `n × n` pattern given as the upper triangle in CSC form
    /// (`col_ptr` of length n + 1, sorted row indices ≤ column in each column, diagonal
    /// present). `parallel` lets the numeric factorisation and solves use rayon (on two
    /// cores the sequential code was faster).
    pub fn new(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>, parallel: bool) -> Result<Self> {
        Self::with_ordering(n, col_ptr, row_idx, parallel, Ordering::for_dimension(n))
    }

    /// [`SparseCholesky::new`] with a chosen fill-reducing ordering.
    pub fn with_ordering(
        n: usize,
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
        parallel: bool,
        ordering: Ordering,
    ) -> Result<Self> {
        if col_ptr.len() != n + 1 || col_ptr[n] != row_idx.len() {
            return Err(Error::Compute(
                "sparse Cholesky: inconsistent pattern".into(),
            ));
        }
        let par = if parallel { Par::rayon(0) } else { Par::Seq };
        let dissection = ordering
            .is_nested_dissection()
            .then(|| super::ordering::nested_dissection(n, &col_ptr, &row_idx));
        let symbolic = {
            let pattern = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
            let ordering = match &dissection {
                Some((forward, inverse)) => {
                    SymmetricOrdering::Custom(PermRef::new_checked(forward, inverse, n))
                }
                None => SymmetricOrdering::Amd,
            };
            factorize_symbolic_cholesky(
                pattern,
                Side::Upper,
                ordering,
                CholeskySymbolicParams {
                    supernodal_flop_ratio_threshold: SupernodalThreshold::AUTO,
                    ..Default::default()
                },
            )
            .map_err(|e| Error::Compute(format!("sparse Cholesky (symbolic): {e:?}")))?
        };
        SYMBOLIC_ON_THREAD.with(|c| c.set(c.get() + 1));
        let l_values = vec![0.0; symbolic.len_val()];
        let factor_mem = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|_| Error::Compute("sparse Cholesky: out of memory".into()))?;
        let solve_mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(3, par))
            .map_err(|_| Error::Compute("sparse Cholesky: out of memory".into()))?;
        Ok(SparseCholesky {
            n,
            col_ptr,
            row_idx,
            symbolic,
            l_values,
            factor_mem,
            solve_mem,
            par,
            factored: false,
            symbolic_count: 1,
            numeric_count: 0,
        })
    }

    /// Dimension of the system.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of stored entries of the factor L.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Symbolic analyses done by this solver (always 1).
    pub fn symbolic_factorizations(&self) -> usize {
        self.symbolic_count
    }

    /// Numeric factorisations done by this solver.
    pub fn numeric_factorizations(&self) -> usize {
        self.numeric_count
    }

    /// Numeric LLᵀ factorisation of the matrix with this pattern and `values` (upper
    /// triangle). Errors when it is not numerically positive definite.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.row_idx.len() {
            return Err(Error::Compute(
                "sparse Cholesky: wrong number of values".into(),
            ));
        }
        self.factored = false;
        self.numeric_count += 1;
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(
                self.n,
                self.n,
                &self.col_ptr,
                None,
                &self.row_idx,
            ),
            values,
        );
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                self.par,
                MemStack::new(&mut self.factor_mem),
                Default::default(),
            )
            .map_err(|e| Error::Compute(format!("sparse Cholesky (numeric): {e:?}")))?;
        self.factored = true;
        Ok(())
    }

    /// Solve `A X = B` in place for `ncols ≤ 3` right-hand sides stored column-major in
    /// `rhs` (length `n·ncols`). Errors before a successful [`SparseCholesky::factorize`].
    pub fn solve_in_place(&mut self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        if !self.factored {
            return Err(Error::Compute(
                "sparse Cholesky: solve before factorisation".into(),
            ));
        }
        if ncols > 3 || rhs.len() != self.n * ncols {
            return Err(Error::Compute(
                "sparse Cholesky: bad right-hand side".into(),
            ));
        }
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        let x = MatMut::from_column_major_slice_mut(rhs, self.n, ncols);
        llt.solve_in_place_with_conj(Conj::No, x, self.par, MemStack::new(&mut self.solve_mem));
        Ok(())
    }
}
