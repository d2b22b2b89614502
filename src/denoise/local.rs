//! Where a mesh is noisy, for the meshes that the global gauge reads as clean although part
//! of them is noisy.
//!
//! [`super::noise::noise_gauge`] is a median over the vertices, so noise on less than half
//! of the surface reads as clean: ±1 ē on 40 % of spot's vertices reads 0.035 against the
//! clean threshold 0.045, and the mesh was left as it was. One vertex's estimate is a single
//! noisy draw, so it cannot mark a vertex as noisy. The median over its two rings (about 19
//! vertices) can. Its median is 0.16–0.19 inside a region at ±1 ē, and its 99th percentile
//! is below 0.09 on the six clean benchmark meshes: a crease, one or two vertices wide, is a
//! minority of any two-ring (`docs/fairing.md`, seventh round).
//! Where enough of the mesh reads noisy ([`PARTIAL_MIN_FRACTION`]), the run denoises with
//! the noisy region's gauge and blends its result in by [`LocalNoise::weights`]. The
//! rest of the mesh keeps its positions bitwise.

use super::{CLEAN_GAUGE, LIGHT_GAUGE};
use crate::mesh::topology::Adjacency;
use crate::util::upper_median;
use rayon::prelude::*;

/// The smallest fraction of the estimated vertices whose two-ring median reads at least
/// [`LIGHT_GAUGE`] for the run to denoise locally.
pub const PARTIAL_MIN_FRACTION: f64 = 0.1;

/// A mesh counts as noisy in part, and is denoised locally, when the global gauge reads it as
/// clean or when the noisy part's gauge is at least this multiple of the global one. Uniform
/// noise gives 1.1–1.3 (the noisy part's gauge is the median over the vertices above
/// [`LIGHT_GAUGE`], biased up at light noise); ±1 ē on 40 % of armadillo or fandisk 3.0–3.6.
pub const PARTIAL_GAUGE_RATIO: f64 = 1.5;

/// A noisy part of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalNoise {
    /// The median of the estimates over the noisy vertices (two-ring median at least
    /// [`LIGHT_GAUGE`]): the gauge of the noisy part.
    pub gauge: f64,
    /// Fraction of the estimated vertices that are noisy.
    pub fraction: f64,
    /// Per vertex, how much of the denoised move it takes: 0 up to a two-ring median of
    /// [`CLEAN_GAUGE`], 1 from [`LIGHT_GAUGE`] on, linear between, within two rings of a
    /// noisy vertex; 0 farther away, where a clean mesh's own detail (two-ring medians up to
    /// 0.086 on the clean benchmark meshes) would otherwise take a share. A vertex with no
    /// estimate in its two rings (all of their hats reach the boundary, about two mean
    /// edges from it) takes 0.
    pub weights: Vec<f64>,
}

/// The median of the known estimates over each vertex's two rings (itself included);
/// `None` where none of them is known.
pub fn ring_medians(estimates: &[Option<f64>], neighbours: &Adjacency) -> Vec<Option<f64>> {
    (0..estimates.len())
        .into_par_iter()
        .map_init(Vec::new, |ring, v| {
            ring.clear();
            ring.push(v);
            for &j in neighbours.of(v) {
                ring.push(j);
                ring.extend(neighbours.of(j).iter().copied());
            }
            ring.sort_unstable();
            ring.dedup();
            let mut known: Vec<f64> = ring.iter().filter_map(|&j| estimates[j]).collect();
            upper_median(&mut known)
        })
        .collect()
}

/// The vertices within two rings of one whose two-ring median satisfies `noisy`.
fn two_rings_of(
    medians: &[Option<f64>],
    neighbours: &Adjacency,
    noisy: impl Fn(f64) -> bool,
) -> Vec<bool> {
    let mut near: Vec<bool> = medians.iter().map(|m| m.is_some_and(&noisy)).collect();
    for _ in 0..2 {
        let grown: Vec<bool> = (0..near.len())
            .map(|v| near[v] || neighbours.of(v).iter().any(|&j| near[j]))
            .collect();
        near = grown;
    }
    near
}

/// The noisy part of a mesh from its vertices' `estimates`
/// ([`super::noise::noise_estimates`]) and the whole mesh's gauge `whole` (their median), or
/// `None` when less than [`PARTIAL_MIN_FRACTION`] of the estimated vertices read noisy, or
/// when the whole mesh reads noisy (at least [`CLEAN_GAUGE`]) and the part's gauge is below
/// [`PARTIAL_GAUGE_RATIO`] times `whole`: noise all over, for the global schedule. The
/// weights are only built for a part that is kept.
pub fn local_noise(
    estimates: &[Option<f64>],
    neighbours: &Adjacency,
    whole: f64,
) -> Option<LocalNoise> {
    let medians = ring_medians(estimates, neighbours);
    let known = medians.iter().flatten().count();
    let mut noisy: Vec<f64> = estimates
        .iter()
        .zip(&medians)
        .filter(|(_, m)| m.is_some_and(|m| m >= LIGHT_GAUGE))
        .filter_map(|(&s, _)| s)
        .collect();
    let fraction = noisy.len() as f64 / known.max(1) as f64;
    if fraction < PARTIAL_MIN_FRACTION {
        return None;
    }
    let gauge = upper_median(&mut noisy)?;
    if whole >= CLEAN_GAUGE && gauge < PARTIAL_GAUGE_RATIO * whole {
        return None;
    }
    let near = two_rings_of(&medians, neighbours, |m| m >= LIGHT_GAUGE);
    let weights = medians
        .iter()
        .zip(&near)
        .map(|(m, &near)| match m {
            Some(m) if near => ((m - CLEAN_GAUGE) / (LIGHT_GAUGE - CLEAN_GAUGE)).clamp(0.0, 1.0),
            _ => 0.0,
        })
        .collect();
    Some(LocalNoise {
        gauge,
        fraction,
        weights,
    })
}
