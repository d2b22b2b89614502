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

use crate::operators::laplacian::{Laplacian, LaplacianKind, LaplacianOptions};
use crate::operators::radius::RadiusRule;
use crate::{Result, TriMesh};

/// Hat radius of the gauge, in mean edge lengths: wide enough to hold ~15 vertices, narrow
/// enough to follow the curvature of features a few edges wide.
pub const GAUGE_RADIUS: f64 = 2.0;

/// The noise gauge of `mesh` in units of `mean_edge` (see the module notes). Vertices whose
/// hat reaches the boundary are left out; with no vertex left the gauge is 0.
pub fn noise_gauge(mesh: &TriMesh, mean_edge: f64) -> Result<f64> {
    let options = LaplacianOptions::new(LaplacianKind::Hp)
        .with_radius(RadiusRule::Absolute(GAUGE_RADIUS * mean_edge));
    let lap = Laplacian::new(mesh, &options)?;
    let consistent = lap.mean_curvature_vectors(mesh);
    let stiff = lap.stiffness_times(&mesh.positions);
    let used = lap.used_vertices();
    let mut estimates: Vec<f64> = (0..mesh.num_vertices())
        .filter(|&v| used[v])
        .filter_map(|v| {
            let (cols, vals) = lap.stiffness.matrix.row(v);
            let (sum, sum_sq) = cols
                .iter()
                .zip(vals)
                .filter(|(&j, _)| j != v)
                .fold((0.0, 0.0), |(s, q), (_, &w)| (s - w, q + w * w));
            let c = sum * sum + sum_sq;
            let residual = -stiff[v] - consistent[v] * lap.mass[v];
            (c > 0.0).then(|| residual.norm_squared() / c)
        })
        .filter(|q| q.is_finite())
        .collect();
    if estimates.is_empty() {
        return Ok(0.0);
    }
    let mid = estimates.len() / 2;
    let (_, median, _) = estimates.select_nth_unstable_by(mid, f64::total_cmp);
    Ok(median.sqrt() / mean_edge)
}
