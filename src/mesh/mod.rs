//! The triangle mesh and what is derived from it: connectivity ([`topology`]),
//! measures ([`measures`]), validation ([`validate`]) and exact point-to-mesh distance
//! ([`distance`]).

pub mod distance;
pub mod measures;
pub mod topology;
pub mod union_find;
pub mod validate;

pub use distance::PointToMesh;
pub use measures::MeshMeasures;
pub use topology::Topology;
pub use validate::{RepairOptions, ValidationReport};

/// True when every coordinate of every point is finite (checked in parallel).
pub fn all_finite(points: &[Vec3]) -> bool {
    use rayon::prelude::*;
    points.par_iter().all(|p| p.iter().all(|c| c.is_finite()))
}

/// The slices `parts` one after the other.
pub(crate) fn concat<'a, T: Copy + 'a>(parts: impl Iterator<Item = &'a [T]>) -> Vec<T> {
    let parts: Vec<&[T]> = parts.collect();
    let mut out = Vec::with_capacity(parts.iter().map(|p| p.len()).sum());
    for part in parts {
        out.extend_from_slice(part);
    }
    out
}

/// A point or vector in R³ (f64).
pub type Vec3 = nalgebra::Vector3<f64>;

/// A triangle mesh: vertex positions and oriented triangles (counter-clockwise seen from
/// the outside), indices 0-based into `positions`.
///
/// The vertex order is the order of the file the mesh was read from, unreferenced vertices
/// included: operations that only move vertices keep it, so results can be written back
/// over the input's numbering.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Oriented triangles as vertex indices.
    pub faces: Vec<[usize; 3]>,
}

impl TriMesh {
    /// A mesh from positions and faces (not validated; see [`validate::validate`]).
    pub fn new(positions: Vec<Vec3>, faces: Vec<[usize; 3]>) -> Self {
        TriMesh { positions, faces }
    }

    /// Number of vertices (unreferenced ones included).
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn num_faces(&self) -> usize {
        self.faces.len()
    }

    /// The three corner positions of face `f`.
    #[inline]
    pub fn triangle(&self, f: usize) -> [Vec3; 3] {
        let [a, b, c] = self.faces[f];
        [self.positions[a], self.positions[b], self.positions[c]]
    }

    /// Area of face `f`.
    #[inline]
    pub fn face_area(&self, f: usize) -> f64 {
        let [a, b, c] = self.triangle(f);
        0.5 * (b - a).cross(&(c - a)).norm()
    }

    /// Unit normal of face `f` (zero for a degenerate face).
    pub fn face_normal(&self, f: usize) -> Vec3 {
        let [a, b, c] = self.triangle(f);
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        if len > 0.0 {
            n / len
        } else {
            Vec3::zeros()
        }
    }

    /// Area-weighted vertex normals, normalised (zero where undefined).
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        let mut normals = vec![Vec3::zeros(); self.positions.len()];
        vertex_normals_into(&self.positions, &self.faces, &mut normals);
        normals
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.faces.len()).map(|f| self.face_area(f)).sum()
    }

    /// Signed enclosed volume (positive for a closed mesh oriented outward).
    pub fn signed_volume(&self) -> f64 {
        self.faces
            .iter()
            .map(|&[a, b, c]| {
                self.positions[a].dot(&self.positions[b].cross(&self.positions[c])) / 6.0
            })
            .sum()
    }

    /// Which vertices are used by at least one face.
    pub fn referenced_vertices(&self) -> Vec<bool> {
        let mut used = vec![false; self.positions.len()];
        for f in &self.faces {
            for &v in f {
                used[v] = true;
            }
        }
        used
    }

    /// Axis-aligned bounding box `(min, max)` of the vertices (zeros for an empty mesh).
    pub fn bounding_box(&self) -> (Vec3, Vec3) {
        bounding_box_of(&self.positions)
    }

    /// Keep only the faces for which `keep(face_index)` is true, then drop the vertices no
    /// face uses any more, keeping the order of the rest. Returns the old index of each new
    /// vertex.
    pub fn retain_faces(&mut self, mut keep: impl FnMut(usize) -> bool) -> Vec<usize> {
        let mut f = 0;
        self.faces.retain(|_| {
            let k = keep(f);
            f += 1;
            k
        });
        self.compact_vertices()
    }

    /// Drop vertices no face uses, keeping the order of the rest. Returns the old index of
    /// each kept vertex.
    pub fn compact_vertices(&mut self) -> Vec<usize> {
        let used = self.referenced_vertices();
        let mut new_index = vec![usize::MAX; self.positions.len()];
        let mut old_of_new = Vec::new();
        for (v, &u) in used.iter().enumerate() {
            if u {
                new_index[v] = old_of_new.len();
                old_of_new.push(v);
            }
        }
        self.positions = old_of_new.iter().map(|&v| self.positions[v]).collect();
        for f in &mut self.faces {
            for v in f.iter_mut() {
                *v = new_index[*v];
            }
        }
        old_of_new
    }
}

/// Area-weighted unit vertex normals of `faces` at `positions` into `normals` (one per
/// position; zero where undefined), without allocating.
pub fn vertex_normals_into(positions: &[Vec3], faces: &[[usize; 3]], normals: &mut [Vec3]) {
    normals.iter_mut().for_each(|n| *n = Vec3::zeros());
    for &[a, b, c] in faces {
        let n = (positions[b] - positions[a]).cross(&(positions[c] - positions[a]));
        normals[a] += n;
        normals[b] += n;
        normals[c] += n;
    }
    for n in normals.iter_mut() {
        let len = n.norm();
        if len > 0.0 {
            *n /= len;
        }
    }
}

/// Axis-aligned bounding box `(min, max)` of `points` (zeros when there are none).
pub fn bounding_box_of(points: &[Vec3]) -> (Vec3, Vec3) {
    if points.is_empty() {
        return (Vec3::zeros(), Vec3::zeros());
    }
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}
