//! The nested-dissection ordering of the sparse Cholesky factor: a permutation, the same
//! solution as the AMD-ordered factor, and less fill on a mesh.

use fair::flow::ordering::nested_dissection;
use fair::flow::solver::{Ordering, SparseCholesky};
use fair::scenes::icosphere;

/// The upper triangle (CSC) of `A = (L + I)²`-like SPD pattern of a mesh: `L` the graph
/// Laplacian of the edges, so that A has the two-ring pattern of the step matrices. Values
/// are those of `I + L·L` computed densely per column from the one-ring lists.
fn two_ring_system(level: u32) -> (usize, Vec<usize>, Vec<usize>, Vec<f64>) {
    let mesh = icosphere(level);
    let n = mesh.num_vertices();
    let mut ring: Vec<Vec<usize>> = vec![Vec::new(); n];
    for f in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            ring[a].push(b);
            ring[b].push(a);
        }
    }
    for r in &mut ring {
        r.sort_unstable();
        r.dedup();
    }
    // L = D − Adj; column j of L·L: Σ_k L_kj L_·k.
    let lap = |i: usize, j: usize| -> f64 {
        if i == j {
            ring[i].len() as f64
        } else if ring[i].binary_search(&j).is_ok() {
            -1.0
        } else {
            0.0
        }
    };
    let (mut col_ptr, mut row_idx, mut values) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        let mut rows: Vec<usize> = std::iter::once(j)
            .chain(ring[j].iter().copied())
            .flat_map(|k| std::iter::once(k).chain(ring[k].iter().copied()))
            .filter(|&i| i <= j)
            .collect();
        rows.sort_unstable();
        rows.dedup();
        for &i in &rows {
            let middle = std::iter::once(j).chain(ring[j].iter().copied());
            let v: f64 = middle.map(|k| lap(i, k) * lap(k, j)).sum();
            row_idx.push(i);
            values.push(v + if i == j { 1.0 } else { 0.0 });
        }
        col_ptr.push(row_idx.len());
    }
    (n, col_ptr, row_idx, values)
}

fn solve(
    system: &(usize, Vec<usize>, Vec<usize>, Vec<f64>),
    ordering: Ordering,
    rhs: &[f64],
) -> (Vec<f64>, usize) {
    let (n, col_ptr, row_idx, values) = system;
    let mut chol =
        SparseCholesky::with_ordering(*n, col_ptr.clone(), row_idx.clone(), false, ordering)
            .expect("symbolic analysis");
    chol.factorize(values).expect("positive definite");
    let mut x = rhs.to_vec();
    chol.solve_in_place(&mut x, 1).expect("solve");
    (x, chol.factor_nnz())
}

#[test]
fn nested_dissection_is_a_permutation() {
    let (n, col_ptr, row_idx, _) = two_ring_system(4);
    let (forward, inverse) = nested_dissection(n, &col_ptr, &row_idx);
    let mut seen = vec![false; n];
    for (k, &v) in forward.iter().enumerate() {
        assert!(!seen[v], "vertex {v} ordered twice");
        seen[v] = true;
        assert_eq!(inverse[v], k);
    }
    assert!(seen.iter().all(|&s| s));
}

#[test]
fn nested_dissection_solves_like_amd_with_less_fill() {
    let system = two_ring_system(6);
    let n = system.0;
    let rhs: Vec<f64> = (0..n)
        .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
        .collect();
    let (x_nd, fill_nd) = solve(&system, Ordering::NestedDissection, &rhs);
    let (x_amd, fill_amd) = solve(&system, Ordering::Amd, &rhs);
    let scale = x_amd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in x_nd.iter().zip(&x_amd) {
        assert!((a - b).abs() <= 1e-9 * scale, "{a} vs {b}");
    }
    // Residual of the nested-dissection solve: A x = b (A symmetric, upper triangle given).
    let (_, col_ptr, row_idx, values) = &system;
    let mut ax = vec![0.0; n];
    for j in 0..n {
        for k in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[k];
            ax[i] += values[k] * x_nd[j];
            if i != j {
                ax[j] += values[k] * x_nd[i];
            }
        }
    }
    let residual = ax
        .iter()
        .zip(&rhs)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = rhs.iter().map(|b| b * b).sum::<f64>().sqrt();
    assert!(residual <= 1e-10 * norm, "residual {residual}");
    // On a 41k-vertex sphere's two-ring pattern the dissection fills less than AMD.
    assert!(
        fill_nd < fill_amd,
        "nested dissection {fill_nd} entries, AMD {fill_amd}"
    );
}
