//! Taubin's λ|μ smoothing (Taubin 1995, "A signal processing approach to fair surface
//! design"): alternating shrinking and inflating umbrella steps, a low-pass filter that
//! keeps the low frequencies (the shape) nearly unchanged. The denoiser uses it only as a
//! guide: the normals of the smoothed mesh seed the normal filter, the positions are not
//! kept.

use crate::mesh::topology::Adjacency;
use crate::Vec3;
use rayon::prelude::*;

/// Taubin's shrinking factor λ.
pub const LAMBDA: f64 = 0.5;
/// Taubin's inflating factor μ (|μ| > λ; pass-band 1/λ + 1/μ ≈ 0.11).
pub const MU: f64 = -0.53;

/// `passes` λ|μ pairs of umbrella steps `x_i ← x_i + f·(mean of neighbours − x_i)` on
/// `positions` (in place; `next` is scratch). Held vertices and vertices without
/// neighbours do not move.
pub fn taubin_smooth(
    positions: &mut Vec<Vec3>,
    neighbours: &Adjacency,
    held: &[bool],
    passes: usize,
    next: &mut Vec<Vec3>,
) {
    for _ in 0..passes {
        for factor in [LAMBDA, MU] {
            umbrella_step(positions, neighbours, held, factor, next);
        }
    }
}

fn umbrella_step(
    positions: &mut Vec<Vec3>,
    neighbours: &Adjacency,
    held: &[bool],
    factor: f64,
    next: &mut Vec<Vec3>,
) {
    let current: &[Vec3] = positions;
    next.resize(current.len(), Vec3::zeros());
    next.par_iter_mut().enumerate().for_each(|(v, out)| {
        let ring = neighbours.of(v);
        let x = current[v];
        *out = if held[v] || ring.is_empty() {
            x
        } else {
            let mean = ring.iter().fold(Vec3::zeros(), |s, &j| s + current[j]) / ring.len() as f64;
            x + (mean - x) * factor
        };
    });
    std::mem::swap(positions, next);
}
