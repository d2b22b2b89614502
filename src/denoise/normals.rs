//! Bilateral filtering of face normals (Zheng, Fu, Au and Tai 2011, "Bilateral normal
//! filtering for mesh denoising"), the first half of each denoising iteration.
//!
//! Each face normal is replaced by the normalised weighted mean of the normals of the faces
//! that share a vertex with it:
//!
//! `n_f ← normalise( Σ_g A_g · W_s(|c_f − c_g|) · W_r(|n_f − n_g|) · n_g )`,
//!
//! with face areas `A_g`, centroids `c_g`, `W_s(d) = exp(−d²/2σ_s²)` (σ_s the mean distance
//! between the centroids of neighbouring faces) and `W_r(d) = exp(−d²/2σ_r²)`. The range
//! weight keeps creases: a face across a sharp edge has a normal far from `n_f` and hardly
//! contributes.

use crate::mesh::topology::Adjacency;
use crate::Vec3;
use rayon::prelude::*;

/// The faces sharing at least one vertex with each face (itself included), as compressed
/// rows. Depends on the connectivity only, so it is built once per denoising run.
#[derive(Clone, Debug)]
pub struct FaceRings {
    offsets: Vec<usize>,
    faces: Vec<u32>,
}

impl FaceRings {
    /// Build the rings from `vertex_faces`, the faces around each vertex
    /// ([`crate::mesh::Topology::vertex_faces`]).
    pub fn new(faces: &[[usize; 3]], vertex_faces: &Adjacency) -> Self {
        let (offsets, faces) = compressed_rows(faces.len(), |f, ring| {
            ring.extend(
                faces[f]
                    .iter()
                    .flat_map(|&v| vertex_faces.of(v))
                    .map(|&g| g as u32),
            );
            ring.sort_unstable();
            ring.dedup();
        });
        FaceRings { offsets, faces }
    }

    /// The ring of face `f`.
    #[inline]
    pub fn of(&self, f: usize) -> &[u32] {
        &self.faces[self.offsets[f]..self.offsets[f + 1]]
    }

    /// Number of faces.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True when there are no faces.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Rows `0..count` of indices as compressed rows: the offsets (one more than the rows) and
/// the concatenated entries. `row(i, out)` appends row `i` to the empty `out`, the same
/// row each time it is asked.
///
/// Two parallel passes, the row lengths and then the entries straight into the result, so
/// that no row is kept on its own: a `Vec` per row cost its header, its unused capacity
/// and the allocator's overhead, about 110 bytes a face for the face rings (2.6M
/// vertices: 580 MB alive at once beside the result).
pub(crate) fn compressed_rows(
    count: usize,
    row: impl Fn(usize, &mut Vec<u32>) + Sync,
) -> (Vec<usize>, Vec<u32>) {
    const BLOCK: usize = 4096;
    let lengths: Vec<usize> = (0..count)
        .into_par_iter()
        .map_init(Vec::new, |scratch, i| {
            scratch.clear();
            row(i, scratch);
            scratch.len()
        })
        .collect();
    let mut offsets = Vec::with_capacity(count + 1);
    offsets.push(0);
    for len in lengths {
        offsets.push(offsets.last().copied().unwrap_or(0) + len);
    }
    let mut entries = vec![0u32; offsets[count]];
    // One slice of the result per block of rows, filled in parallel.
    let mut blocks = Vec::with_capacity(count.div_ceil(BLOCK));
    let mut rest = &mut entries[..];
    for start in (0..count).step_by(BLOCK) {
        let end = (start + BLOCK).min(count);
        let (head, tail) = rest.split_at_mut(offsets[end] - offsets[start]);
        blocks.push((start..end, head));
        rest = tail;
    }
    blocks.into_par_iter().for_each(|(rows, out)| {
        let mut scratch = Vec::new();
        let mut at = 0;
        for i in rows {
            scratch.clear();
            row(i, &mut scratch);
            out[at..at + scratch.len()].copy_from_slice(&scratch);
            at += scratch.len();
        }
        debug_assert_eq!(at, out.len(), "a row changed between the passes");
    });
    (offsets, entries)
}

/// Centroids, unit normals and areas of the faces at the current positions (a zero-area
/// face gets a zero normal and area, so it contributes nothing).
#[derive(Clone, Debug, Default)]
pub struct FaceGeometry {
    /// Centroid of each face.
    pub centroids: Vec<Vec3>,
    /// Unit normal of each face (zero for a zero-area face).
    pub normals: Vec<Vec3>,
    /// Area of each face.
    pub areas: Vec<f64>,
}

impl FaceGeometry {
    /// Recompute in place for `positions` (no allocation after the first call).
    pub fn update(&mut self, positions: &[Vec3], faces: &[[usize; 3]]) {
        let nf = faces.len();
        self.centroids.resize(nf, Vec3::zeros());
        self.normals.resize(nf, Vec3::zeros());
        self.areas.resize(nf, 0.0);
        self.centroids
            .par_iter_mut()
            .zip(self.normals.par_iter_mut())
            .zip(self.areas.par_iter_mut())
            .zip(faces.par_iter())
            .for_each(|(((c, n), a), &[i, j, k])| {
                let (p, q, r) = (positions[i], positions[j], positions[k]);
                *c = (p + q + r) / 3.0;
                let cross = (q - p).cross(&(r - p));
                let len = cross.norm();
                *a = 0.5 * len;
                *n = if len > 0.0 {
                    cross / len
                } else {
                    Vec3::zeros()
                };
            });
    }
}

/// The spatial scale σ_s: the mean distance between the centroids of faces in one ring.
pub fn mean_ring_distance(rings: &FaceRings, centroids: &[Vec3]) -> f64 {
    let others = |f: usize| {
        rings
            .of(f)
            .iter()
            .map(|&g| g as usize)
            .filter(move |&g| g != f)
    };
    // Fixed blocks added in order (`par_sum`): the same bits on any number of threads (a
    // rayon `reduce` of floats is not, which made the default command's output depend on
    // the thread count).
    let sum = crate::util::par_sum(rings.len(), |f| {
        others(f)
            .map(|g| (centroids[f] - centroids[g]).norm())
            .sum()
    });
    let count: usize = (0..rings.len())
        .into_par_iter()
        .map(|f| others(f).count())
        .sum();
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// `iterations` passes of the bilateral filter over `normals` (in place; `scratch` is
/// resized and reused). `sigma_s` and `sigma_r` as in the module notes.
pub fn bilateral_filter(
    rings: &FaceRings,
    geometry: &FaceGeometry,
    sigma_s: f64,
    sigma_r: f64,
    iterations: usize,
    normals: &mut Vec<Vec3>,
    scratch: &mut Vec<Vec3>,
) {
    let widths = FilterWidths::new(sigma_s, sigma_r);
    for _ in 0..iterations {
        scratch.resize(normals.len(), Vec3::zeros());
        joint_bilateral_pass(rings, geometry, widths, normals, normals, scratch);
        std::mem::swap(normals, scratch);
    }
}

/// The two widths of the filter, stored as the factors `1/2σ²` of the exponents.
#[derive(Clone, Copy, Debug)]
pub struct FilterWidths {
    inv_s: f64,
    inv_r: f64,
}

impl FilterWidths {
    /// From the spatial width σ_s and the range width σ_r.
    pub fn new(sigma_s: f64, sigma_r: f64) -> Self {
        FilterWidths {
            inv_s: 1.0 / (2.0 * sigma_s * sigma_s),
            inv_r: 1.0 / (2.0 * sigma_r * sigma_r),
        }
    }
}

/// One pass of the joint bilateral filter: `out[f]` is the normalised weighted mean of the
/// `current` normals over the ring of `f`, with range weights from the distances between
/// the `range` normals (`range = current`: the plain bilateral filter; guidance normals:
/// the guided filter of [`super::guided`]).
pub fn joint_bilateral_pass(
    rings: &FaceRings,
    geometry: &FaceGeometry,
    widths: FilterWidths,
    range: &[Vec3],
    current: &[Vec3],
    out: &mut [Vec3],
) {
    out.par_iter_mut().enumerate().for_each(|(f, out)| {
        let (cf, rf) = (geometry.centroids[f], range[f]);
        let mut sum = Vec3::zeros();
        for &g in rings.of(f) {
            let g = g as usize;
            let ds = (cf - geometry.centroids[g]).norm_squared();
            let dr = (rf - range[g]).norm_squared();
            sum +=
                current[g] * (geometry.areas[g] * (-ds * widths.inv_s - dr * widths.inv_r).exp());
        }
        let len = sum.norm();
        *out = if len > 0.0 { sum / len } else { current[f] };
    });
}
