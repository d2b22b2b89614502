//! Dense Cholesky solves of the hole filler's small symmetric positive definite systems,
//! on memory kept per thread.
//!
//! Two systems of a fill are small and nearly dense: the continuation's fit (a kernel
//! matrix of a few hundred samples, `super::continuation`) and the polyharmonic solve of a
//! small patch (a few hundred free vertices whose rows reach three rings,
//! `super::fair_patch`). A dense factorisation of such a system costs less than a sparse
//! one's ordering and symbolic analysis alone, and a matrix allocated afresh for every hole
//! pays its page faults each time (2.9 ms for a 2.3 MB matrix on a cold fill against
//! 0.3–0.6 ms to fill it warm): the matrix and the factorisation's stack stay allocated on
//! each thread, grown to the largest system it has solved.

use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Conj, MatMut, Par};
use std::cell::RefCell;
use std::mem::MaybeUninit;

/// A thread's matrix and stack memory.
#[derive(Default)]
struct Scratch {
    matrix: Vec<f64>,
    stack: Vec<MaybeUninit<u8>>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Solve `A X = rhs` in place for the `n × n` symmetric positive definite `A` whose lower
/// triangle `fill_lower` writes into a zeroed matrix, by a Cholesky factorisation on the
/// calling thread (the fills already run one hole per thread). `false`, with `rhs` left
/// as it was, when `A` is not numerically positive definite.
pub(crate) fn solve_positive_definite(
    n: usize,
    fill_lower: impl FnOnce(MatMut<'_, f64>),
    mut rhs: MatMut<'_, f64>,
) -> bool {
    assert_eq!(rhs.nrows(), n, "right-hand side rows");
    let par = Par::Seq;
    SCRATCH.with_borrow_mut(|scratch| {
        if scratch.matrix.len() < n * n {
            scratch.matrix.resize(n * n, 0.0);
        }
        let matrix = &mut scratch.matrix[..n * n];
        matrix.fill(0.0);
        let mut a = MatMut::from_column_major_slice_mut(matrix, n, n);
        fill_lower(a.rb_mut());
        let need = llt::factor::cholesky_in_place_scratch::<f64>(n, par, Default::default()).or(
            llt::solve::solve_in_place_scratch::<f64>(n, rhs.ncols(), par),
        );
        let bytes = need.size_bytes() + need.align_bytes();
        if scratch.stack.len() < bytes {
            scratch.stack.resize(bytes, MaybeUninit::uninit());
        }
        let stack = MemStack::new(&mut scratch.stack[..bytes]);
        let factored = llt::factor::cholesky_in_place(
            a.rb_mut(),
            Default::default(),
            par,
            stack,
            Default::default(),
        );
        if factored.is_err() {
            return false;
        }
        llt::solve::solve_in_place_with_conj(a.rb(), Conj::No, rhs.rb_mut(), par, stack);
        true
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    #[test]
    fn a_positive_definite_system_is_solved_and_an_indefinite_one_refused() {
        // The 1D Laplacian plus identity: tridiagonal, positive definite.
        let n = 50;
        let matrix = |i: usize, j: usize| match i.abs_diff(j) {
            0 => 3.0,
            1 => -1.0,
            _ => 0.0,
        };
        let x_true = Mat::<f64>::from_fn(n, 2, |i, c| (i as f64 * 0.1 + c as f64).sin());
        let mut b = Mat::<f64>::from_fn(n, 2, |i, c| {
            (0..n).map(|j| matrix(i, j) * x_true[(j, c)]).sum::<f64>()
        });
        let fill = |mut a: MatMut<'_, f64>| {
            for j in 0..n {
                for i in j..n {
                    a[(i, j)] = matrix(i, j);
                }
            }
        };
        assert!(solve_positive_definite(n, fill, b.as_mut()));
        for i in 0..n {
            for c in 0..2 {
                assert!((b[(i, c)] - x_true[(i, c)]).abs() < 1e-12);
            }
        }
        // A smaller system after the larger one reuses the scratch, zeroed.
        let mut b = Mat::<f64>::from_fn(3, 1, |i, _| i as f64 + 1.0);
        let diagonal = |mut a: MatMut<'_, f64>| {
            for i in 0..3 {
                a[(i, i)] = 2.0;
            }
        };
        assert!(solve_positive_definite(3, diagonal, b.as_mut()));
        for (i, expected) in [0.5, 1.0, 1.5].into_iter().enumerate() {
            assert!((b[(i, 0)] - expected).abs() < 1e-14, "{}", b[(i, 0)]);
        }
        // Indefinite: refused, the right-hand side untouched.
        let mut b = Mat::<f64>::from_fn(2, 1, |_, _| 1.0);
        let indefinite = |mut a: MatMut<'_, f64>| {
            a[(0, 0)] = 1.0;
            a[(1, 0)] = 2.0;
            a[(1, 1)] = 1.0;
        };
        assert!(!solve_positive_definite(2, indefinite, b.as_mut()));
        assert_eq!((b[(0, 0)], b[(1, 0)]), (1.0, 1.0));
    }
}
