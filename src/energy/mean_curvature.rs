//! Signed mean curvature from mean curvature vectors, and a diverging colour map of it.
//!
//! Convention (DESIGN §1): `𝐇 = Δ_M x = −2H·N` with N the outward normal, so H > 0 on an
//! outward-oriented sphere. Per vertex, `H_i = −½ 𝐇_i·N_i` with N_i the area-weighted vertex
//! normal ([`crate::TriMesh::vertex_normals`]).

use crate::Vec3;

/// `H_i = −½ 𝐇_i·N_i` (0 where the normal is undefined).
pub fn signed_mean_curvature(vectors: &[Vec3], normals: &[Vec3]) -> Vec<f64> {
    vectors
        .iter()
        .zip(normals)
        .map(|(h, n)| -0.5 * h.dot(n))
        .collect()
}

/// Per-vertex colours and the value mapped to the ends of the scale.
#[derive(Clone, Debug)]
pub struct CurvatureColors {
    /// sRGB colour per vertex.
    pub colors: Vec<[u8; 3]>,
    /// Values at or beyond ±clip get the end colours; 0 is the neutral middle.
    pub clip: f64,
}

/// The percentile of |H| (over the selected vertices) that sets the colour scale's ends.
pub const DEFAULT_CLIP_PERCENTILE: f64 = 0.98;

/// A diverging colour map of `values`, symmetric about 0: blue for negative, light grey at
/// 0, red for positive (the end and middle colours of Moreland's cool-warm map, linear in
/// between). The scale is clipped at the `percentile` (0..1) of |value| over the vertices
/// with `select[v]` (all when `None`), so a few extreme vertices do not wash the rest out.
/// Unselected vertices are drawn in a dark grey. Non-finite values count as 0.
pub fn diverging_colors(
    values: &[f64],
    select: Option<&[bool]>,
    percentile: f64,
) -> CurvatureColors {
    let selected = |v: usize| select.is_none_or(|s| s[v]);
    let mut mags: Vec<f64> = (0..values.len())
        .filter(|&v| selected(v) && values[v].is_finite())
        .map(|v| values[v].abs())
        .collect();
    mags.sort_unstable_by(|a, b| a.total_cmp(b));
    let clip = if mags.is_empty() {
        0.0
    } else {
        let p = percentile.clamp(0.0, 1.0);
        mags[((mags.len() - 1) as f64 * p).round() as usize]
    };
    const UNUSED: [u8; 3] = [64, 64, 64];
    let colors = (0..values.len())
        .map(|v| {
            if !selected(v) {
                return UNUSED;
            }
            let x = if values[v].is_finite() && clip > 0.0 {
                values[v] / clip
            } else {
                0.0
            };
            diverging_color(x)
        })
        .collect();
    CurvatureColors { colors, clip }
}

/// The colour of `x` on the diverging map of [`diverging_colors`]: −1 (and below) blue, 0
/// light grey, +1 (and above) red, linear in between (non-finite counts as 0).
pub fn diverging_color(x: f64) -> [u8; 3] {
    const NEG: [f64; 3] = [59.0, 76.0, 192.0];
    const MID: [f64; 3] = [221.0, 221.0, 221.0];
    const POS: [f64; 3] = [180.0, 4.0, 38.0];
    let x = if x.is_finite() {
        x.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let end = if x < 0.0 { NEG } else { POS };
    let t = x.abs();
    let mix = |k: usize| (MID[k] + (end[k] - MID[k]) * t).round().clamp(0.0, 255.0) as u8;
    [mix(0), mix(1), mix(2)]
}
