//! Guided normal filtering (Zhang, Deng, Zhang, Bouaziz, Liu and Wang 2015, "Guided mesh
//! normal filtering"): a joint bilateral filter whose range weights come from a *guidance*
//! normal per face instead of the face's own noisy normal.
//!
//! The guidance of face `f` is the area-weighted mean normal of the most consistent patch
//! that contains `f`. The candidate patches are the face rings `P_g` ([`FaceRings`]) of the
//! faces `g` in the ring of `f`; patch `P` scores
//!
//! `H(P) = D(P) · R(P)`, `D(P) = max_{i,j ∈ P} |n_i − n_j|`,
//! `R(P) = max_{e ∈ E_P} φ(e) / (ε + Σ_{e ∈ E_P} φ(e))`,
//!
//! with `E_P` the edges between two faces of `P` and `φ(e)` the distance of the normals of
//! the faces on either side of `e`. `D` is small on a flat patch; `R` is small when the
//! normal variation is spread over many edges (noise) rather than one (a crease), so the
//! patch on the right side of a crease wins. The guidance is piecewise constant near
//! creases, which keeps them sharp; on a coarse smooth surface it is biased (a patch
//! average is not the face's normal), which is why the denoiser uses it only on nearly
//! flat guides ([`super::plan`]).

use super::normals::{
    compressed_rows, joint_bilateral_pass, FaceGeometry, FaceRings, FilterWidths,
};
use crate::mesh::topology::NONE;
use crate::Vec3;
use rayon::prelude::*;

/// ε of the score `R(P)`: keeps a noise-free flat patch at score 0 instead of 0/0.
const EPSILON: f64 = 1e-9;

/// The connectivity the patch scores need, built once per run: the pairs of edge-adjacent
/// faces, and for the ring of each face the pairs whose two faces both lie in it.
#[derive(Clone, Debug)]
pub struct PatchEdges {
    adjacent: Vec<[u32; 2]>,
    offsets: Vec<usize>,
    inside: Vec<u32>,
}

impl PatchEdges {
    /// From the face rings and the half-edge `twin` table of the mesh.
    pub fn new(rings: &FaceRings, twin: &[usize]) -> Self {
        let mut index = vec![u32::MAX; twin.len()];
        let mut adjacent = Vec::new();
        for (h, &t) in twin.iter().enumerate() {
            if t != NONE && t > h {
                index[h] = adjacent.len() as u32;
                index[t] = index[h];
                adjacent.push([(h / 3) as u32, (t / 3) as u32]);
            }
        }
        let (offsets, inside) = compressed_rows(rings.len(), |g, row| {
            let patch = rings.of(g);
            row.extend(
                patch
                    .iter()
                    .flat_map(|&h| (0..3).map(move |k| 3 * h as usize + k))
                    .filter(|&e| index[e] != u32::MAX)
                    .filter(|&e| patch.binary_search(&((twin[e] / 3) as u32)).is_ok())
                    .map(|e| index[e]),
            );
            row.sort_unstable();
            row.dedup();
        });
        PatchEdges {
            adjacent,
            offsets,
            inside,
        }
    }

    fn inside(&self, g: usize) -> &[u32] {
        &self.inside[self.offsets[g]..self.offsets[g + 1]]
    }
}

/// The consistency score `H(P_g) = D · R` of the ring of each face `g` (see the module
/// notes), into `scores`; `jumps` is scratch (one `φ` per pair of adjacent faces).
pub fn patch_scores(
    rings: &FaceRings,
    edges: &PatchEdges,
    normals: &[Vec3],
    jumps: &mut Vec<f64>,
    scores: &mut Vec<f64>,
) {
    jumps.resize(edges.adjacent.len(), 0.0);
    jumps
        .par_iter_mut()
        .zip(edges.adjacent.par_iter())
        .for_each(|(j, &[a, b])| *j = (normals[a as usize] - normals[b as usize]).norm());
    let jumps: &[f64] = jumps;
    scores.resize(normals.len(), 0.0);
    scores.par_iter_mut().enumerate().for_each(|(g, out)| {
        let patch = rings.of(g);
        // max |n_i − n_j| = sqrt(2 − 2 min n_i·n_j) for unit normals.
        let mut min_dot: f64 = 1.0;
        for (a, &i) in patch.iter().enumerate() {
            let ni = normals[i as usize];
            for &j in &patch[a + 1..] {
                min_dot = min_dot.min(ni.dot(&normals[j as usize]));
            }
        }
        let spread = (2.0 - 2.0 * min_dot).max(0.0).sqrt();
        let (max_jump, sum_jump) = edges.inside(g).iter().fold((0.0f64, 0.0), |(m, s), &e| {
            let j = jumps[e as usize];
            (m.max(j), s + j)
        });
        *out = spread * max_jump / (EPSILON + sum_jump);
    });
}

/// The guidance normal of each face (see the module notes) into `guidance`, from the
/// current `normals` and the face areas of `geometry`, into `scratch.guidance`.
pub fn guidance_normals(
    rings: &FaceRings,
    edges: &PatchEdges,
    geometry: &FaceGeometry,
    normals: &[Vec3],
    scratch: &mut GuidedScratch,
) {
    let GuidedScratch {
        scores,
        jumps,
        guidance,
        ..
    } = scratch;
    patch_scores(rings, edges, normals, jumps, scores);
    let scores: &[f64] = scores;
    guidance.resize(normals.len(), Vec3::zeros());
    guidance.par_iter_mut().enumerate().for_each(|(f, out)| {
        // The first best patch in ring order: deterministic on ties.
        let best = rings
            .of(f)
            .iter()
            .copied()
            .min_by(|&a, &b| scores[a as usize].total_cmp(&scores[b as usize]))
            .map_or(f, |g| g as usize);
        let sum = rings.of(best).iter().fold(Vec3::zeros(), |s, &h| {
            s + normals[h as usize] * geometry.areas[h as usize]
        });
        let len = sum.norm();
        *out = if len > 0.0 { sum / len } else { normals[f] };
    });
}

/// Scratch buffers of [`guided_filter`] (allocated once per run).
#[derive(Clone, Debug, Default)]
pub struct GuidedScratch {
    scores: Vec<f64>,
    jumps: Vec<f64>,
    guidance: Vec<Vec3>,
    next: Vec<Vec3>,
}

/// `iterations` passes of guided filtering over `normals` (in place): each pass recomputes
/// the guidance from the current normals ([`guidance_normals`]) and applies one joint
/// bilateral pass with it ([`joint_bilateral_pass`]).
pub fn guided_filter(
    rings: &FaceRings,
    edges: &PatchEdges,
    geometry: &FaceGeometry,
    widths: FilterWidths,
    iterations: usize,
    normals: &mut Vec<Vec3>,
    scratch: &mut GuidedScratch,
) {
    for _ in 0..iterations {
        guidance_normals(rings, edges, geometry, normals, scratch);
        scratch.next.resize(normals.len(), Vec3::zeros());
        joint_bilateral_pass(
            rings,
            geometry,
            widths,
            &scratch.guidance,
            normals,
            &mut scratch.next,
        );
        std::mem::swap(normals, &mut scratch.next);
    }
}
