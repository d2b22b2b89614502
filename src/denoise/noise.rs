//! A noise gauge from the two Laplacians of this crate: the cotan mean curvature vector
//! `𝐇_cot = −M⁻¹SX` sees edge-scale noise, the consistent `𝐇_h = −ΦSX` of Hildebrandt &
//! Polthier averages it away over the hat radius r, so their difference is noise.
//!
//! For i.i.d. displacements of standard deviation s along the normals,
//! `(S ε)_i = Σ_j w_ij (ε_i − ε_j)` has variance `s² c_i` with
//! `c_i = (Σ_j w_ij)² + Σ_j w_ij²`, so each vertex gives the estimate
//! `s_i² = m_i² |𝐇_cot,i − 𝐇_h,i|² / c_i`. The gauge is the square root of their median,
//! in mean edge lengths: 0 (up to the mesh's own irregularity) on a clean mesh, growing
//! with the noise. It reads low by a factor of about 0.6 at small noise (the hats absorb
//! part of it) and saturates as noise folds triangles (the noisy cotan weights shrink),
//! so it is used as a monotone control of the amount of smoothing, not as an
//! absolute measurement.
//!
//! Beyond about ±1 ē the gauge *falls* again (±1.5 ē reads 0.15–0.17, ±2 ē 0.13–0.15,
//! ±3 ē 0.12: in units of the noisy mesh's own, inflated, mean edge and with folded
//! triangles' cotan weights). [`inflation_noise`] reads heavy noise where the gauge cannot:
//! normal noise lengthens the edges, and a low-pass guide takes most of that back.

use crate::mesh::Topology;
use crate::operators::laplacian::{Laplacian, LaplacianKind, LaplacianOptions};
use crate::operators::radius::RadiusRule;
use crate::util::{par_sum, upper_median};
use crate::{Result, TriMesh, Vec3};

/// Hat radius of the gauge, in mean edge lengths: wide enough to hold ~15 vertices, narrow
/// enough to follow the curvature of features a few edges wide.
pub const GAUGE_RADIUS: f64 = 2.0;

/// The noise gauge of `mesh` in units of `mean_edge` (see the module notes): the median of
/// [`noise_estimates`]. Vertices whose hat reaches the boundary are left out; with no vertex
/// left the gauge is 0.
pub fn noise_gauge(mesh: &TriMesh, mean_edge: f64) -> Result<f64> {
    let estimates = noise_estimates(mesh, mean_edge)?;
    Ok(median_estimate(&estimates))
}

/// The median of the vertices' estimates (0 without any).
pub fn median_estimate(estimates: &[Option<f64>]) -> f64 {
    let mut known: Vec<f64> = estimates.iter().flatten().copied().collect();
    upper_median(&mut known).unwrap_or(0.0)
}

/// Each vertex's own noise estimate `sᵢ = m_i |𝐇_cot,i − 𝐇_h,i| / √cᵢ` in units of
/// `mean_edge` (see the module notes); `None` where the hat reaches the boundary, the
/// weights vanish or the value is not finite. One vertex's estimate is a single draw of
/// the noise (it spreads from 0.10 to 0.23 ē at the 50th and 90th percentiles under uniform
/// ±0.3 ē); [`noise_gauge`] is their median.
pub fn noise_estimates(mesh: &TriMesh, mean_edge: f64) -> Result<Vec<Option<f64>>> {
    let options = LaplacianOptions::new(LaplacianKind::Hp)
        .with_radius(RadiusRule::Absolute(GAUGE_RADIUS * mean_edge));
    let lap = Laplacian::new(mesh, &options)?;
    let consistent = lap.mean_curvature_vectors(mesh);
    let stiff = lap.stiffness_times(&mesh.positions);
    let used = lap.used_vertices();
    Ok((0..mesh.num_vertices())
        .map(|v| {
            if !used[v] {
                return None;
            }
            let (cols, vals) = lap.stiffness.matrix.row(v);
            let (sum, sum_sq) = cols
                .iter()
                .zip(vals)
                .filter(|(&j, _)| j != v)
                .fold((0.0, 0.0), |(s, q), (_, &w)| (s - w, q + w * w));
            let c = sum * sum + sum_sq;
            let residual = -stiff[v] - consistent[v] * lap.mass[v];
            let q = residual.norm_squared() / c;
            (c > 0.0 && q.is_finite()).then(|| q.sqrt() / mean_edge)
        })
        .collect())
}

/// Taubin λ|μ pairs of the guide whose edges [`inflation_noise`] compares with the input's.
pub const INFLATION_GUIDE_PASSES: usize = 10;

/// The amplitude `a` (in mean edge lengths of `guide`) of uniform noise along the normals
/// that lengthens the edges of `mesh` by as much as they are longer than those of `guide`,
/// its low-passed copy (same faces, [`INFLATION_GUIDE_PASSES`] Taubin pairs with the `held`
/// vertices fixed). Only edges with a free end count: a held edge keeps its length.
///
/// Offsets δᵢ, δⱼ ~ U(−a, a) at an edge's ends add `δᵢ − δⱼ` across it, of mean square
/// `2a²/3`, so the edge-length ratio is `R ≈ √(1 + 2a²/3)` and `a = √(3/2 (R² − 1))`.
/// Measured on the six benchmark meshes (`docs/fairing.md`, sixth round): R = 1.01–1.04
/// clean (their own irregularity, a = 0.2–0.35), 1.27–1.31 at ±1 ē (a = 0.95–1.04), 1.48–1.54
/// at ±1.5 ē, 1.70–1.77 at ±2 ē, 2.1–2.2 at ±3 ē: monotone where the gauge is not, but
/// blind to light noise, which lengthens edges by little next to their irregularity.
/// 0 when `guide` or `held` is not one entry per vertex, or no free edge has a length.
pub fn inflation_noise(mesh: &TriMesh, topology: &Topology, guide: &[Vec3], held: &[bool]) -> f64 {
    let n = mesh.num_vertices();
    if guide.len() != n || held.len() != n {
        return 0.0;
    }
    let free: Vec<[usize; 2]> = topology
        .edges
        .iter()
        .copied()
        .filter(|&[a, b]| !(held[a] && held[b]))
        .collect();
    let total = |positions: &[Vec3]| {
        par_sum(free.len(), |e| {
            let [a, b] = free[e];
            (positions[a] - positions[b]).norm()
        })
    };
    let (input, smooth) = (total(&mesh.positions), total(guide));
    if !(input > 0.0 && smooth > 0.0 && input.is_finite() && smooth.is_finite()) {
        return 0.0;
    }
    let ratio = input / smooth;
    (1.5 * (ratio * ratio - 1.0).max(0.0)).sqrt()
}
