//! A nonlinear cotan-Willmore flow for hole patches (free vertices only), used while the
//! crate's general flow (`fair::flow`, issue 4) offers no API for fixed vertices.
//!
//! Energy: `W_cot(X) = ¼ Σ_{i∈E} |(S X)_i|² / m_i` over the energy vertices E, with S the
//! cotan stiffness and m the lumped masses, both depending on X. Its exact gradient is
//! computed in reverse mode through the half cotangents and the triangle areas.
//!
//! Step (DESIGN §4): `(M + τ B) Δ = −τ g` on the free vertices, `B = ½ S M⁻¹ S` (the
//! Hessian of the energy with S and M frozen), re-assembled every step on a fixed sparsity
//! pattern whose symbolic Cholesky factorisation is computed once; Armijo backtracking on
//! the step size; τ doubles after an accepted step and shrinks fourfold after a step that
//! needed heavy backtracking. Held vertices are never written.

use super::fair_patch::SpdPattern;
use crate::flow::{Interrupt, StopReason};
use crate::operators::CsrMatrix;
use crate::{TriMesh, Vec3};
use std::time::Instant;

/// Stop rules and step control of [`cotan_willmore_flow`].
#[derive(Clone, Debug, PartialEq)]
pub struct PatchFlowOptions {
    /// Maximum number of steps (accepted or not).
    pub max_steps: usize,
    /// Stop when an accepted step lowers the energy by less than this fraction.
    pub rel_tol: f64,
    /// First τ in units of ē⁴ (ē the mean edge length of the submesh).
    pub tau0: f64,
    /// Armijo constant σ.
    pub armijo: f64,
    /// Move vertices along their normals only: the gradient and the step are projected
    /// onto the vertex normals (`Δ = P (M + τB)⁻¹ P (−τ g)`, still a descent direction).
    /// The continuous Willmore flow is a normal flow; the tangential part of the discrete
    /// cotan gradient only slides vertices and, run long, degenerates triangles.
    pub normal_only: bool,
    /// Stop at the last accepted step once this instant has passed.
    pub deadline: Option<Instant>,
    /// Stop at the last accepted step once a stop is requested.
    pub interrupt: Option<Interrupt>,
}

impl PatchFlowOptions {
    /// Why the flow must stop now, if it must: an interrupt or the deadline.
    pub fn halt(&self) -> Option<StopReason> {
        if self.interrupt.as_ref().is_some_and(|i| i.is_requested()) {
            Some(StopReason::Interrupted)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopReason::TimeLimit)
        } else {
            None
        }
    }
}

impl Default for PatchFlowOptions {
    fn default() -> Self {
        PatchFlowOptions {
            max_steps: 200,
            rel_tol: 1e-7,
            tau0: 100.0,
            armijo: 1e-4,
            normal_only: true,
            deadline: None,
            interrupt: None,
        }
    }
}

/// What the flow did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PatchFlowResult {
    /// Steps tried.
    pub steps: usize,
    /// Steps accepted.
    pub accepted: usize,
    /// Final energy.
    pub energy: f64,
    /// Set when the flow stopped early on [`PatchFlowOptions::halt`].
    pub stopped: Option<StopReason>,
}

/// Half cotangents of face `(a, b, c)`: entry k for the angle at corner k (edge opposite).
#[inline]
fn half_cots(p: [Vec3; 3]) -> [f64; 3] {
    let mut w = [0.0; 3];
    for (k, wk) in w.iter_mut().enumerate() {
        let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
        *wk = 0.5 * u.dot(&v) / u.cross(&v).norm();
    }
    w
}

/// `W_cot` over `in_energy` and, if asked, its gradient (all vertices).
fn energy_and_gradient(
    positions: &[Vec3],
    faces: &[[usize; 3]],
    in_energy: &[bool],
    gradient: Option<&mut Vec<Vec3>>,
) -> f64 {
    let n = positions.len();
    let mut y = vec![Vec3::zeros(); n];
    let mut m = vec![0.0f64; n];
    for f in faces {
        let p = f.map(|v| positions[v]);
        let w = half_cots(p);
        for k in 0..3 {
            let (i, j) = (f[(k + 1) % 3], f[(k + 2) % 3]);
            let d = (positions[i] - positions[j]) * w[k];
            y[i] += d;
            y[j] -= d;
        }
        let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
        for &v in f {
            m[v] += area / 3.0;
        }
    }
    let mut energy = 0.0;
    for i in 0..n {
        if in_energy[i] {
            energy += 0.25 * y[i].norm_squared() / m[i];
        }
    }
    let Some(g) = gradient else {
        return energy;
    };
    g.clear();
    g.resize(n, Vec3::zeros());
    if !energy.is_finite() {
        return energy;
    }
    let ybar: Vec<Vec3> = (0..n)
        .map(|i| {
            if in_energy[i] {
                y[i] * (0.5 / m[i])
            } else {
                Vec3::zeros()
            }
        })
        .collect();
    let mbar: Vec<f64> = (0..n)
        .map(|i| {
            if in_energy[i] {
                -0.25 * y[i].norm_squared() / (m[i] * m[i])
            } else {
                0.0
            }
        })
        .collect();
    for f in faces {
        let p = f.map(|v| positions[v]);
        let w = half_cots(p);
        for k in 0..3 {
            let (i, j) = (f[(k + 1) % 3], f[(k + 2) % 3]);
            let dx = positions[i] - positions[j];
            let dy = ybar[i] - ybar[j];
            // Through y = S x with S fixed.
            g[i] += dy * w[k];
            g[j] -= dy * w[k];
            // Through the half cotangent at corner k.
            let wbar = 0.5 * dy.dot(&dx);
            if wbar != 0.0 {
                let (c0, c1, c2) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
                let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                let d = u.dot(&v);
                let s = u.cross(&v).norm();
                let s3 = s * s * s;
                let du = v / s - (u * v.norm_squared() - v * d) * (d / s3);
                let dv = u / s - (v * u.norm_squared() - u * d) * (d / s3);
                g[c1] += du * wbar;
                g[c2] += dv * wbar;
                g[c0] -= (du + dv) * wbar;
            }
        }
        // Through the lumped masses: m_v += A/3 for each corner.
        let abar = (mbar[f[0]] + mbar[f[1]] + mbar[f[2]]) / 3.0;
        if abar != 0.0 {
            let c = (p[1] - p[0]).cross(&(p[2] - p[0]));
            let len = c.norm();
            if len > 0.0 {
                let nrm = c / len;
                for k in 0..3 {
                    let opp = p[(k + 2) % 3] - p[(k + 1) % 3];
                    g[f[k]] += nrm.cross(&opp) * (0.5 * abar);
                }
            }
        }
    }
    energy
}

/// The stiffness matrix with one entry per face edge, always (so the pattern depends on the
/// connectivity only), and the lumped masses.
fn stiffness_and_mass(positions: &[Vec3], faces: &[[usize; 3]]) -> (CsrMatrix, Vec<f64>) {
    let n = positions.len();
    let mut triplets = Vec::with_capacity(12 * faces.len());
    let mut m = vec![0.0; n];
    for f in faces {
        let p = f.map(|v| positions[v]);
        let mut w = half_cots(p);
        for wk in &mut w {
            if !wk.is_finite() {
                *wk = 0.0;
            }
        }
        for k in 0..3 {
            let (i, j) = (f[(k + 1) % 3], f[(k + 2) % 3]);
            triplets.push((i, j, -w[k]));
            triplets.push((j, i, -w[k]));
            triplets.push((i, i, w[k]));
            triplets.push((j, j, w[k]));
        }
        let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
        for &v in f {
            m[v] += area / 3.0;
        }
    }
    (CsrMatrix::from_triplets(n, n, &triplets), m)
}

/// Lower triangle of `M_FF + τ·½(S M⁻¹ S)_FF`, in a fixed order given the connectivity.
fn step_matrix(
    s: &CsrMatrix,
    m: &[f64],
    free_list: &[usize],
    free_index: &[usize],
    tau: f64,
) -> (Vec<(usize, usize)>, Vec<f64>) {
    let mut pattern = Vec::new();
    let mut values = Vec::new();
    for (fi, &i) in free_list.iter().enumerate() {
        pattern.push((fi, fi));
        values.push(m[i]);
        let (cols_i, vals_i) = s.row(i);
        for (&k, &s_ik) in cols_i.iter().zip(vals_i) {
            let inv = if m[k] > 0.0 { 1.0 / m[k] } else { 0.0 };
            let (cols_k, vals_k) = s.row(k);
            for (&j, &s_kj) in cols_k.iter().zip(vals_k) {
                let fj = free_index[j];
                if fj != usize::MAX && fj <= fi {
                    pattern.push((fi, fj));
                    values.push(0.5 * tau * s_ik * s_kj * inv);
                }
            }
        }
    }
    (pattern, values)
}

/// Area-weighted unit normals of the free vertices (indexed by free index).
fn free_vertex_normals(
    positions: &[Vec3],
    faces: &[[usize; 3]],
    free_index: &[usize],
    num_free: usize,
) -> Vec<Vec3> {
    let mut n = vec![Vec3::zeros(); num_free];
    for f in faces {
        let c = (positions[f[1]] - positions[f[0]]).cross(&(positions[f[2]] - positions[f[0]]));
        for &v in f {
            if free_index[v] != usize::MAX {
                n[free_index[v]] += c;
            }
        }
    }
    n.into_iter()
        .map(|v| v.try_normalize(0.0).unwrap_or(Vec3::zeros()))
        .collect()
}

/// Run the cotan-Willmore flow on `mesh` with only the `free` vertices moving, the energy
/// summed over `energy_vertices`, to convergence or the step limit.
pub fn cotan_willmore_flow(
    mesh: &mut TriMesh,
    free: &[bool],
    energy_vertices: &[usize],
    options: &PatchFlowOptions,
) -> std::result::Result<PatchFlowResult, String> {
    let n = mesh.num_vertices();
    let mut in_energy = vec![false; n];
    for &v in energy_vertices {
        if v < n {
            in_energy[v] = true;
        }
    }
    let mut free_index = vec![usize::MAX; n];
    let mut free_list = Vec::new();
    for v in 0..n {
        if free[v] {
            free_index[v] = free_list.len();
            free_list.push(v);
        }
    }
    let mut result = PatchFlowResult::default();
    let mut grad = Vec::new();
    let mut energy = energy_and_gradient(&mesh.positions, &mesh.faces, &in_energy, Some(&mut grad));
    result.energy = energy;
    if free_list.is_empty() {
        return Ok(result);
    }
    if !energy.is_finite() {
        return Err("the patch has degenerate triangles (infinite cotan energy)".into());
    }
    let mean_edge = {
        let (mut total, mut count) = (0.0, 0usize);
        for f in &mesh.faces {
            for k in 0..3 {
                total += (mesh.positions[f[k]] - mesh.positions[f[(k + 1) % 3]]).norm();
                count += 1;
            }
        }
        total / count.max(1) as f64
    };
    let mut tau = options.tau0 * mean_edge.powi(4);
    let tau_max = 1e12 * mean_edge.powi(4);
    let (s, m) = stiffness_and_mass(&mesh.positions, &mesh.faces);
    let (pattern, _) = step_matrix(&s, &m, &free_list, &free_index, tau);
    let solver = SpdPattern::new(free_list.len(), &pattern)?;
    let mut trial = mesh.positions.clone();
    while result.steps < options.max_steps {
        if let Some(reason) = options.halt() {
            result.stopped = Some(reason);
            break;
        }
        result.steps += 1;
        let (s, m) = stiffness_and_mass(&mesh.positions, &mesh.faces);
        let (_, values) = step_matrix(&s, &m, &free_list, &free_index, tau);
        let normals = if options.normal_only {
            free_vertex_normals(&mesh.positions, &mesh.faces, &free_index, free_list.len())
        } else {
            Vec::new()
        };
        let project = |i: usize, v: Vec3| {
            if options.normal_only {
                normals[i] * normals[i].dot(&v)
            } else {
                v
            }
        };
        let rhs: Vec<Vec3> = free_list
            .iter()
            .enumerate()
            .map(|(i, &v)| project(i, -grad[v] * tau))
            .collect();
        let delta = match solver.solve(&values, &rhs) {
            Ok(d) => d
                .into_iter()
                .enumerate()
                .map(|(i, d)| project(i, d))
                .collect::<Vec<_>>(),
            Err(e) => {
                if result.accepted > 0 {
                    break;
                }
                return Err(e);
            }
        };
        let slope: f64 = free_list
            .iter()
            .zip(&delta)
            .map(|(&v, d)| grad[v].dot(d))
            .sum();
        if slope >= 0.0 {
            break;
        }
        // Armijo backtracking.
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..12 {
            trial.copy_from_slice(&mesh.positions);
            for (&v, d) in free_list.iter().zip(&delta) {
                trial[v] += d * step;
            }
            let e = energy_and_gradient(&trial, &mesh.faces, &in_energy, None);
            if e.is_finite() && e <= energy + options.armijo * step * slope {
                accepted = Some(e);
                break;
            }
            step *= 0.5;
        }
        match accepted {
            Some(e) => {
                mesh.positions.copy_from_slice(&trial);
                let decrease = (energy - e) / energy.abs().max(f64::MIN_POSITIVE);
                energy =
                    energy_and_gradient(&mesh.positions, &mesh.faces, &in_energy, Some(&mut grad));
                result.accepted += 1;
                if std::env::var_os("FAIR_HOLES_DEBUG").is_some() {
                    eprintln!(
                        "step {} tau {:.3e} s {} E {:.10e} dec {:.3e}",
                        result.steps, tau, step, e, decrease
                    );
                }
                if step < 0.25 {
                    tau *= 0.25;
                } else {
                    tau = (tau * 2.0).min(tau_max);
                }
                if decrease < options.rel_tol {
                    break;
                }
            }
            None => {
                tau *= 0.25;
                if tau < 1e-12 * mean_edge.powi(4) {
                    break;
                }
            }
        }
    }
    result.energy = energy;
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::SplitMix64;

    #[test]
    fn gradient_matches_finite_differences() {
        let mut mesh = crate::scenes::sphere_without_cap(1, 0.5);
        let mut rng = SplitMix64::new(3);
        for p in &mut mesh.positions {
            *p += Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 0.05;
        }
        let n = mesh.num_vertices();
        let in_energy: Vec<bool> = (0..n).map(|v| v % 3 != 0).collect();
        let mut g = Vec::new();
        energy_and_gradient(&mesh.positions, &mesh.faces, &in_energy, Some(&mut g));
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        let scale = g.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for v in 0..n {
            for c in 0..3 {
                let mut p = mesh.positions.clone();
                p[v][c] += h;
                let ep = energy_and_gradient(&p, &mesh.faces, &in_energy, None);
                p[v][c] -= 2.0 * h;
                let em = energy_and_gradient(&p, &mesh.faces, &in_energy, None);
                let fd = (ep - em) / (2.0 * h);
                worst = worst.max((fd - g[v][c]).abs() / scale);
            }
        }
        assert!(worst < 1e-6, "relative gradient error {worst}");
    }
}
