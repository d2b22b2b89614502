//! Preconditioned conjugate gradients for the step system `(M/σ + τB) Δ = r`, the three
//! coordinates at once (three independent CG recurrences sharing each operator
//! application).
//!
//! At the τ of a bounded fairing run the step matrix is well conditioned: Jacobi-PCG
//! reaches a relative residual of 1e-10 in about 150 iterations per coordinate at 164k
//! vertices and 300 at 655k, each iteration two products with the one-ring cotan matrix,
//! so no factorisation is needed ([`crate::flow::step_solver::LinearSolver`]). With a large τ
//! (`--converge`) the last Cholesky factor, reused as the preconditioner, takes a handful
//! of iterations while τ changes by a small factor, so the matrix is refactored only when
//! that count grows.
//!
//! Vectors are column-major with three columns (`3·n` entries), like the direct solver's
//! right-hand side. Dot products add fixed blocks in order, so a solve has the same bits
//! on any number of threads; nothing is allocated per iteration.

use crate::Result;
use rayon::prelude::*;

/// Terms per block of the reproducible dot products.
const DOT_BLOCK: usize = 4096;

/// What one solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgOutcome {
    /// Iterations (operator applications after the initial residual).
    pub iterations: usize,
    /// Every column reached the tolerance.
    pub converged: bool,
    /// The largest relative residual `‖b − Ax‖ / ‖b‖` over the columns at the end.
    pub relative_residual: f64,
}

/// The buffers of a PCG solve of dimension `n` with three columns, allocated once.
#[derive(Clone, Debug)]
pub struct CgWorkspace {
    n: usize,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    blocks: Vec<[f64; 3]>,
}

impl CgWorkspace {
    /// Buffers for systems of dimension `n`.
    pub fn new(n: usize) -> Self {
        CgWorkspace {
            n,
            r: vec![0.0; 3 * n],
            z: vec![0.0; 3 * n],
            p: vec![0.0; 3 * n],
            q: vec![0.0; 3 * n],
            blocks: vec![[0.0; 3]; n.div_ceil(DOT_BLOCK)],
        }
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.n
    }
}

/// `[a_c · b_c]` for the three columns, reproducibly (fixed blocks added in order).
fn dot3(n: usize, a: &[f64], b: &[f64], blocks: &mut [[f64; 3]]) -> [f64; 3] {
    blocks.par_iter_mut().enumerate().for_each(|(k, out)| {
        let range = k * DOT_BLOCK..((k + 1) * DOT_BLOCK).min(n);
        for (c, o) in out.iter_mut().enumerate() {
            let (ac, bc) = (&a[c * n..(c + 1) * n], &b[c * n..(c + 1) * n]);
            *o = range.clone().map(|i| ac[i] * bc[i]).sum();
        }
    });
    let mut total = [0.0; 3];
    for b in blocks.iter() {
        for c in 0..3 {
            total[c] += b[c];
        }
    }
    total
}

/// `y_c += s_c · x_c` for the three columns.
fn axpy3(n: usize, s: [f64; 3], x: &[f64], y: &mut [f64]) {
    y.par_iter_mut()
        .zip(x.par_iter())
        .enumerate()
        .for_each(|(k, (y, &x))| *y += s[k / n] * x);
}

/// Solve `A X = B` (three columns, column-major, `A` symmetric positive definite) by
/// preconditioned conjugate gradients: `apply(x, y)` writes `y = A x`,
/// `precondition(r, z)` writes `z ≈ A⁻¹ r` (a symmetric positive definite approximation).
/// `x` holds the initial guess and receives the solution. Stops when every column's
/// relative residual is at most `tol` or after `max_iterations`; a column whose right-hand
/// side is zero gets the zero solution. A breakdown (a non-positive or non-finite
/// curvature `pᵀAp`) ends the solve unconverged. Errors only from `precondition`.
pub fn pcg(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&[f64], &mut [f64]) -> Result<()>,
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    max_iterations: usize,
    ws: &mut CgWorkspace,
) -> Result<CgOutcome> {
    let n = ws.n;
    assert!(
        b.len() == 3 * n && x.len() == 3 * n,
        "three columns of the workspace's size"
    );
    let CgWorkspace {
        r, z, p, q, blocks, ..
    } = ws;
    let b_norm = dot3(n, b, b, blocks).map(f64::sqrt);
    for c in 0..3 {
        if b_norm[c] == 0.0 {
            x[c * n..(c + 1) * n].iter_mut().for_each(|v| *v = 0.0);
        }
    }
    apply(x, q);
    r.par_iter_mut()
        .zip(b.par_iter().zip(q.par_iter()))
        .for_each(|(r, (&b, &q))| *r = b - q);
    let relative = |rr: [f64; 3]| {
        let mut worst: f64 = 0.0;
        let mut done = [true; 3];
        for c in 0..3 {
            if b_norm[c] > 0.0 {
                let rel = rr[c].sqrt() / b_norm[c];
                done[c] = rel <= tol;
                worst = if rel.is_nan() {
                    f64::NAN
                } else {
                    worst.max(rel)
                };
            }
        }
        (worst, done)
    };
    let (mut worst, mut done) = relative(dot3(n, r, r, blocks));
    let mut outcome = CgOutcome {
        iterations: 0,
        converged: done == [true; 3],
        relative_residual: worst,
    };
    if outcome.converged {
        return Ok(outcome);
    }
    precondition(r, z)?;
    let mut rz = dot3(n, r, z, blocks);
    p.copy_from_slice(z);
    for it in 1..=max_iterations {
        apply(p, q);
        let pq = dot3(n, p, q, blocks);
        let mut alpha = [0.0; 3];
        for c in 0..3 {
            if !done[c] {
                if !(pq[c] > 0.0 && pq[c].is_finite()) {
                    return Ok(outcome);
                }
                alpha[c] = rz[c] / pq[c];
            }
        }
        axpy3(n, alpha, p, x);
        axpy3(n, alpha.map(|a| -a), q, r);
        (worst, done) = relative(dot3(n, r, r, blocks));
        outcome = CgOutcome {
            iterations: it,
            converged: done == [true; 3],
            relative_residual: worst,
        };
        if outcome.converged || worst.is_nan() {
            return Ok(outcome);
        }
        precondition(r, z)?;
        let rz_new = dot3(n, r, z, blocks);
        let mut beta = [0.0; 3];
        for c in 0..3 {
            if !done[c] && rz[c] != 0.0 {
                beta[c] = rz_new[c] / rz[c];
            }
        }
        rz = rz_new;
        p.par_iter_mut()
            .zip(z.par_iter())
            .enumerate()
            .for_each(|(k, (p, &z))| *p = z + beta[k / n] * *p);
    }
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D Laplacian plus a diagonal shift: SPD, condition number ~ 4/shift.
    fn apply_tridiagonal(n: usize, shift: f64, x: &[f64], y: &mut [f64]) {
        for c in 0..3 {
            let (xc, yc) = (&x[c * n..(c + 1) * n], &mut y[c * n..(c + 1) * n]);
            for i in 0..n {
                let left = if i > 0 { xc[i - 1] } else { 0.0 };
                let right = if i + 1 < n { xc[i + 1] } else { 0.0 };
                yc[i] = (2.0 + shift) * xc[i] - left - right;
            }
        }
    }

    #[test]
    fn pcg_solves_to_the_tolerance_and_reports_it() {
        let n = 5000;
        let shift = 1e-2;
        let truth: Vec<f64> = (0..3 * n).map(|k| ((k * 37) % 101) as f64 - 50.0).collect();
        let mut b = vec![0.0; 3 * n];
        apply_tridiagonal(n, shift, &truth, &mut b);
        // The third column's right-hand side is zero: its solution is zero.
        b[2 * n..].iter_mut().for_each(|v| *v = 0.0);
        let mut x = vec![1.0; 3 * n];
        let mut ws = CgWorkspace::new(n);
        let jacobi = |r: &[f64], z: &mut [f64]| {
            z.iter_mut()
                .zip(r)
                .for_each(|(z, r)| *z = r / (2.0 + shift));
            Ok(())
        };
        let out = pcg(
            |x, y| apply_tridiagonal(n, shift, x, y),
            jacobi,
            &b,
            &mut x,
            1e-10,
            2000,
            &mut ws,
        )
        .unwrap();
        assert!(out.converged && out.relative_residual <= 1e-10, "{out:?}");
        // The residual bound holds for the returned x (recomputed here).
        let mut ax = vec![0.0; 3 * n];
        apply_tridiagonal(n, shift, &x, &mut ax);
        for c in 0..2 {
            let res: f64 = (c * n..(c + 1) * n)
                .map(|i| (ax[i] - b[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let bn: f64 = b[c * n..(c + 1) * n]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt();
            assert!(res <= 1.0001e-10 * bn, "column {c}: {res} vs {bn}");
        }
        assert!(x[2 * n..].iter().all(|&v| v == 0.0));
        // Too few iterations: reported as not converged.
        let mut x = vec![0.0; 3 * n];
        let out = pcg(
            |x, y| apply_tridiagonal(n, shift, x, y),
            jacobi,
            &b,
            &mut x,
            1e-10,
            5,
            &mut ws,
        )
        .unwrap();
        assert!(!out.converged && out.iterations == 5 && out.relative_residual > 1e-10);
        // The exact inverse as preconditioner: one iteration (from the zero guess).
        let mut x = vec![0.0; 3 * n];
        let exact = |r: &[f64], z: &mut [f64]| {
            // Solve the tridiagonal system exactly (Thomas algorithm) per column.
            for c in 0..3 {
                let (rc, zc) = (&r[c * n..(c + 1) * n], &mut z[c * n..(c + 1) * n]);
                let mut cp = vec![0.0; n];
                let mut dp = vec![0.0; n];
                let d = 2.0 + shift;
                cp[0] = -1.0 / d;
                dp[0] = rc[0] / d;
                for i in 1..n {
                    let m = d + cp[i - 1];
                    cp[i] = -1.0 / m;
                    dp[i] = (rc[i] + dp[i - 1]) / m;
                }
                zc[n - 1] = dp[n - 1];
                for i in (0..n - 1).rev() {
                    zc[i] = dp[i] - cp[i] * zc[i + 1];
                }
            }
            Ok(())
        };
        let out = pcg(
            |x, y| apply_tridiagonal(n, shift, x, y),
            exact,
            &b,
            &mut x,
            1e-10,
            50,
            &mut ws,
        )
        .unwrap();
        assert!(out.converged && out.iterations <= 2, "{out:?}");
    }
}
