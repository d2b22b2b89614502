//! Refinement of a hole's patch to the edge length of the surrounding mesh.
//!
//! Two stages, both restricted to the patch (the loop's vertices and edges never change):
//!
//! * [`PatchMesh::liepa_refine`]: Liepa's (2003) density control. Each loop vertex gets
//!   a target size σ (the caller's: in [`super::fill`], the mean length of its mesh edges,
//!   at most the mean of its two loop edges); a triangle whose centroid c
//!   satisfies `α·|c − v| > max(σ(c), σ(v))` for all three corners v is split at c (σ(c) =
//!   mean of the corners, raised to `min_i σ_i + g·|c − p_i|` over the loop vertices p_i
//!   when the sizes grade away from the loop, [`RefineOptions::gradation`]), followed by
//!   angle-improving edge flips; repeated until nothing splits. α = √2.
//! * [`PatchMesh::remesh`]: isotropic remeshing (Botsch & Kobbelt 2004) to the target
//!   sizes: split edges longer than 4/3 of their target, collapse edges shorter than 4/5,
//!   flip edges where that raises the smaller of the two triangles' minimum angles, and
//!   move free vertices towards the area-weighted centroid of their triangles in their
//!   tangent plane.
//!   Run after a first fairing, on the smooth surface, it gives well-shaped triangles
//!   (minimum angle ≥ 20° on smooth holes).
//!
//! No operation creates an edge that exists already, in the patch or (between two loop
//! vertices) in the mesh.

use super::size_field::GradedSizeField;
use super::triangulate::LoopConstraints;
use crate::Vec3;
use std::collections::HashMap;
use std::sync::Arc;

const NO_FACE: u32 = u32::MAX;

/// Triangles of a faired patch with a smaller angle (degrees) at a corner the loop does
/// not force get their new vertices smoothed ([`PatchMesh::smooth_slivers`]).
pub const SLIVER_DEG: f64 = 20.0;

/// A sliver whose largest angle is at least this (degrees) is a cap: its longest edge is
/// split before the smoothing of [`PatchMesh::smooth_slivers`].
pub const CAP_DEG: f64 = 120.0;

/// Smoothing steps of a vertex [`PatchMesh::smooth_slivers`] inserts into a cap.
const SPLIT_SMOOTHING: usize = 3;

/// Grid points on either side of the start along each axis in
/// [`PatchMesh::place_fan_centre`].
const FAN_GRID: i32 = 12;

/// Compass-search steps of [`PatchMesh::optimise_vertex`] (moves and step halvings).
const OPTIMISE_STEPS: usize = 24;

/// Longest edge (times the target length of the collapsed pair) a collapse of
/// [`PatchMesh::smooth_slivers`] may create.
pub const COLLAPSE_MAX_LENGTH: f64 = 2.0;

/// Largest distance (times the target length of the collapsed pair) between the vertex a
/// collapse of [`PatchMesh::smooth_slivers`] removes and the faces that replace its star.
pub const COLLAPSE_MAX_DEVIATION: f64 = 0.1;

/// Patches of at most this many triangles (a scan hole of a few edges) try pairs of edits
/// in the angle search when no single one helps (`PatchMesh::optimise_sliver_vertices`).
pub const LOOKAHEAD_MAX_FACES: usize = 30;

/// Step of [`PatchMesh::smooth_slivers`] towards the neighbours' mean.
const SLIVER_STEP: f64 = 1.0;

/// A hole's patch under refinement: vertices `0..num_fixed` are the loop's (held, in loop
/// order), the rest are new. Faces are oriented like the mesh.
#[derive(Clone, Debug)]
pub struct PatchMesh {
    /// Vertex positions (loop vertices first).
    pub positions: Vec<Vec3>,
    /// Target edge length at each vertex.
    pub sizing: Vec<f64>,
    /// Number of loop (held) vertices.
    pub num_fixed: usize,
    faces: Vec<[u32; 3]>,
    alive: Vec<bool>,
    /// [`min_angle_cos`] of each face at the current positions (the flip test reads it for
    /// the two faces it would replace).
    face_cos: Vec<f64>,
    vertex_alive: Vec<bool>,
    edge_faces: EdgeMap,
    vertex_faces: Vec<Vec<u32>>,
    outer: LoopConstraints,
    new_alive: usize,
    /// The graded size field of the loop vertices when a gradation is set
    /// ([`PatchMesh::set_gradation`]; shared by the copies the angle search makes: the loop
    /// vertices and their sizes never change).
    size_field: Option<Arc<GradedSizeField>>,
}

/// Parameters of the refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineOptions {
    /// Liepa's density factor α (√2 in the paper).
    pub density: f64,
    /// Iterations of isotropic remeshing.
    pub remesh_iterations: usize,
    /// Upper bound on new vertices per hole (refinement stops growing the patch there).
    pub max_new_vertices: usize,
    /// Growth of the target size away from the loop ([`PatchMesh::set_gradation`]): a new
    /// vertex at distance d from loop vertex i gets at least σ_i + g·d. 0 keeps Liepa's
    /// uniform sizes; 0.2 fills a hole of perimeter P with O(P log P) vertices instead of
    /// O(P²) (docs/holes.md: 4× faster on large holes, the same area-weighted accuracy).
    /// The default 0.5, with two remeshing rounds
    /// ([`RefineOptions::graded_remesh_iterations`]), fills a level-7 sphere cap (a
    /// 520-edge loop) with 872 new vertices instead of 20,632, 7.2e-3 off the sphere
    /// (the uniform fill 4.4e-3), every angle above 20° (docs/holes.md, tenth round).
    pub gradation: f64,
    /// Grade only holes whose uniform refinement would add more than this many vertices
    /// (smaller holes keep the surrounding density everywhere).
    pub grade_above_vertices: usize,
    /// Iterations of isotropic remeshing on a graded hole (0: none, and no first fairing
    /// before it; the graded Liepa refinement is faired once, as CGAL does). Default 2:
    /// without remeshing the graded refinement's long triangles left the fill as far off
    /// as CGAL's and below 20° (grading every cut hole of `examples/holes_real.rs`:
    /// area-weighted RMS 1.21× CGAL's and 15 holes with slivers without, 0.81× and none
    /// with two rounds; the uniform fill 0.80×).
    pub graded_remesh_iterations: usize,
    /// Stop remeshing after a round whose splits and collapses are at most this fraction
    /// of the new vertices ([`PatchMesh::remesh`]; 0 runs every round).
    pub remesh_settle: f64,
    /// Target edge length of the patch relative to the mean length of the mesh edges at
    /// each loop vertex (still at most the mean of its two loop edges).
    pub size_factor: f64,
    /// Order of the linear polyharmonic solve that places the refined patch before
    /// remeshing (2 biharmonic, 3 triharmonic), at most the order of the final fairing
    /// ([`super::FillOptions::fairing`]), whose held rings it uses. On
    /// `examples/holes_real.rs` the biharmonic start leaves no new triangle under
    /// min(20°, forced) (spot's 8 % hole: 21.2°, against 19.5° with the triharmonic start)
    /// for an RMS sum 0.83× CGAL's instead of 0.82×, and takes 26 instead of 42 ms of CPU
    /// over the 18 cut holes (docs/holes.md, fifth round).
    pub remesh_start_order: usize,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            density: std::f64::consts::SQRT_2,
            remesh_iterations: 6,
            max_new_vertices: 2_000_000,
            gradation: 0.5,
            grade_above_vertices: 5000,
            graded_remesh_iterations: 2,
            remesh_settle: 0.1,
            size_factor: 1.0,
            remesh_start_order: 2,
        }
    }
}

/// The quality key of a set of faces given their cached minimum-angle cosines: the ones
/// below 30° (cosine above cos 30°), worst first ([`PatchMesh::quality_key`]).
fn quality_key_of(cosines: impl Iterator<Item = f64>) -> Vec<f64> {
    let limit = 30f64.to_radians().cos();
    let mut k: Vec<f64> = cosines.filter(|&c| c > limit).collect();
    k.sort_unstable_by(|x, y| y.total_cmp(x));
    k
}

/// The index and key of the candidate with the best quality key among `candidates` whose
/// key beats `bound` (the first of equals).
fn best_beating(bound: &[f64], candidates: &[PatchMesh]) -> Option<(usize, Vec<f64>)> {
    let mut best: Option<(usize, Vec<f64>)> = None;
    for (i, candidate) in candidates.iter().enumerate() {
        let k = candidate.quality_key();
        if k_better(&k, best.as_ref().map_or(bound, |b| &b.1)) {
            best = Some((i, k));
        }
    }
    best
}

/// Whether quality key `a` is better than `b` ([`PatchMesh::quality_key`]): smaller at the
/// first difference (beyond rounding), or a prefix of it (fewer bad faces).
fn k_better(a: &[f64], b: &[f64]) -> bool {
    for (x, y) in a.iter().zip(b) {
        if (x - y).abs() > 1e-12 {
            return x < y;
        }
    }
    a.len() < b.len()
}

/// Two unit vectors spanning the plane normal to the unit vector `n`.
fn tangent_basis(n: &Vec3) -> (Vec3, Vec3) {
    let seed = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let t1 = n.cross(&seed).normalize();
    (t1, n.cross(&t1))
}

#[inline]
fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Cosine of the smallest interior angle of a triangle (the angle opposite its shortest
/// edge): a cheap, monotone stand-in for the minimum angle (larger cosine = worse).
/// 1 for a triangle with a zero-length edge.
#[inline]
fn min_angle_cos(a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let (la, lb, lc) = (
        (b - c).norm_squared(),
        (c - a).norm_squared(),
        (a - b).norm_squared(),
    );
    let (short, o1, o2) = if la <= lb && la <= lc {
        (la, lb, lc)
    } else if lb <= lc {
        (lb, la, lc)
    } else {
        (lc, la, lb)
    };
    let d = 2.0 * (o1 * o2).sqrt();
    if d > 0.0 {
        ((o1 + o2 - short) / d).min(1.0)
    } else {
        1.0
    }
}

/// A fast hasher for the edge map and the hole's vertex and face maps (integer keys, well
/// spread already; SipHash showed in the profile).
#[derive(Clone, Copy, Default)]
pub(crate) struct PairHasher(u64);

impl std::hash::Hasher for PairHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64);
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

/// A hash map with integer keys hashed by [`PairHasher`].
pub(crate) type FastMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<PairHasher>>;

type EdgeMap = FastMap<(u32, u32), [u32; 2]>;

impl PatchMesh {
    /// A patch on the loop `points` (held) with target sizes `sizing` and faces in
    /// loop-local indices; `outer` lists the mesh's edges among loop vertices.
    pub fn new(
        points: &[Vec3],
        sizing: &[f64],
        faces: &[[usize; 3]],
        outer: LoopConstraints,
    ) -> PatchMesh {
        let mut patch = PatchMesh {
            positions: points.to_vec(),
            sizing: sizing.to_vec(),
            num_fixed: points.len(),
            faces: Vec::with_capacity(faces.len() * 4),
            alive: Vec::with_capacity(faces.len() * 4),
            face_cos: Vec::with_capacity(faces.len() * 4),
            vertex_alive: vec![true; points.len()],
            edge_faces: EdgeMap::with_capacity_and_hasher(faces.len() * 4, Default::default()),
            vertex_faces: vec![Vec::new(); points.len()],
            outer,
            new_alive: 0,
            size_field: None,
        };
        for f in faces {
            patch.add_face([f[0] as u32, f[1] as u32, f[2] as u32]);
        }
        patch
    }

    /// The fan of the loop `points` (held, sizes `sizing`) around one new vertex at
    /// `centre` with size `centre_size`: faces `(i, i + 1, c)`, or `(i + 1, i, c)` when
    /// `forward` is false, so that they run along the loop as the mesh's faces do.
    pub fn fan(
        points: &[Vec3],
        sizing: &[f64],
        (centre, centre_size): (Vec3, f64),
        forward: bool,
        outer: LoopConstraints,
    ) -> PatchMesh {
        let mut patch = PatchMesh::new(points, sizing, &[], outer);
        let c = patch.add_vertex(centre, centre_size);
        let k = points.len() as u32;
        for i in 0..k {
            let j = (i + 1) % k;
            patch.add_face(if forward { [i, j, c] } else { [j, i, c] });
        }
        patch
    }

    /// Number of new (non-loop) vertices alive.
    pub fn num_new_vertices(&self) -> usize {
        self.new_alive
    }

    /// Number of faces alive.
    pub fn num_faces(&self) -> usize {
        self.alive.iter().filter(|&&a| a).count()
    }

    #[inline]
    fn is_fixed(&self, v: u32) -> bool {
        (v as usize) < self.num_fixed
    }

    fn add_vertex(&mut self, p: Vec3, sizing: f64) -> u32 {
        self.positions.push(p);
        self.sizing.push(sizing);
        self.vertex_alive.push(true);
        self.vertex_faces.push(Vec::new());
        self.new_alive += 1;
        (self.positions.len() - 1) as u32
    }

    fn add_face(&mut self, f: [u32; 3]) -> u32 {
        let id = self.faces.len() as u32;
        self.faces.push(f);
        self.alive.push(true);
        self.face_cos.push(self.face_min_angle_cos(&f));
        for k in 0..3 {
            let e = self
                .edge_faces
                .entry(key(f[k], f[(k + 1) % 3]))
                .or_insert([NO_FACE; 2]);
            if e[0] == NO_FACE {
                e[0] = id;
            } else {
                e[1] = id;
            }
            self.vertex_faces[f[k] as usize].push(id);
        }
        id
    }

    fn remove_face(&mut self, id: u32) {
        let f = self.faces[id as usize];
        self.alive[id as usize] = false;
        for k in 0..3 {
            let kk = key(f[k], f[(k + 1) % 3]);
            if let Some(e) = self.edge_faces.get_mut(&kk) {
                if e[0] == id {
                    e[0] = e[1];
                    e[1] = NO_FACE;
                } else if e[1] == id {
                    e[1] = NO_FACE;
                }
                if e[0] == NO_FACE {
                    self.edge_faces.remove(&kk);
                }
            }
            let list = &mut self.vertex_faces[f[k] as usize];
            if let Some(pos) = list.iter().position(|&g| g == id) {
                list.swap_remove(pos);
            }
        }
    }

    /// True when an edge (a, b) exists in the patch or, between loop vertices, in the mesh.
    fn edge_taken(&self, a: u32, b: u32) -> bool {
        self.edge_faces.contains_key(&key(a, b))
            || (self.is_fixed(a)
                && self.is_fixed(b)
                && self.outer.edge_exists(a as usize, b as usize))
    }

    /// The two faces of an interior patch edge.
    fn interior_faces(&self, a: u32, b: u32) -> Option<[u32; 2]> {
        self.edge_faces
            .get(&key(a, b))
            .copied()
            .filter(|e| e[1] != NO_FACE)
    }

    /// The two faces of the interior edge (a, b), the first holding the half-edge a → b,
    /// and the vertices opposite the edge in each: `(f1, f2, c, d)`.
    fn edge_diamond(&self, a: u32, b: u32) -> Option<(u32, u32, u32, u32)> {
        let [f1, f2] = self.interior_faces(a, b)?;
        let (f1, f2) = if self.has_halfedge(f1, a, b) {
            (f1, f2)
        } else {
            (f2, f1)
        };
        Some((f1, f2, self.opposite(f1, a, b), self.opposite(f2, a, b)))
    }

    /// Vertex of face `f` opposite edge (a, b).
    fn opposite(&self, f: u32, a: u32, b: u32) -> u32 {
        let face = self.faces[f as usize];
        face.iter()
            .copied()
            .find(|&v| v != a && v != b)
            .unwrap_or(a)
    }

    /// Whether face `f` traverses a → b.
    fn has_halfedge(&self, f: u32, a: u32, b: u32) -> bool {
        let face = self.faces[f as usize];
        (0..3).any(|k| face[k] == a && face[(k + 1) % 3] == b)
    }

    fn face_cross(&self, f: &[u32; 3]) -> Vec3 {
        let (a, b, c) = (
            self.positions[f[0] as usize],
            self.positions[f[1] as usize],
            self.positions[f[2] as usize],
        );
        (b - a).cross(&(c - a))
    }

    fn face_min_angle_cos(&self, f: &[u32; 3]) -> f64 {
        min_angle_cos(
            &self.positions[f[0] as usize],
            &self.positions[f[1] as usize],
            &self.positions[f[2] as usize],
        )
    }

    fn neighbours(&self, v: u32) -> Vec<u32> {
        let mut out: Vec<u32> = Vec::with_capacity(8);
        for &f in &self.vertex_faces[v as usize] {
            for &w in &self.faces[f as usize] {
                if w != v && !out.contains(&w) {
                    out.push(w);
                }
            }
        }
        out
    }

    /// The undirected interior edges alive now.
    fn interior_edges(&self) -> Vec<(u32, u32)> {
        let mut edges: Vec<(u32, u32)> = self
            .edge_faces
            .iter()
            .filter(|(_, e)| e[1] != NO_FACE)
            .map(|(&k, _)| k)
            .collect();
        edges.sort_unstable();
        edges
    }

    /// Flip edge (a, b) if that is legal and raises the smaller minimum angle of its two
    /// triangles (its cosine drops by more than `margin`). Returns the two opposite
    /// vertices (the new edge) when it flipped.
    fn flip_if_better(&mut self, a: u32, b: u32, margin: f64) -> Option<(u32, u32)> {
        let (f1, f2, c, d) = self.edge_diamond(a, b)?;
        if c == d {
            return None;
        }
        // Free vertices keep at least three faces.
        for v in [a, b] {
            if !self.is_fixed(v) && self.vertex_faces[v as usize].len() <= 3 {
                return None;
            }
        }
        let old = [self.faces[f1 as usize], self.faces[f2 as usize]];
        let new = [[a, d, c], [d, b, c]];
        // Worst (largest) cosine of the minimum angles, before and after.
        let before = self.face_cos[f1 as usize].max(self.face_cos[f2 as usize]);
        // The angle test first, one new face at a time (the worse decides): it rejects
        // most edges after one cosine and without a hash lookup.
        if self.face_min_angle_cos(&new[0]) >= before - margin
            || self.face_min_angle_cos(&new[1]) >= before - margin
            || self.edge_taken(c, d)
        {
            return None;
        }
        // No fold: the new normals agree with the old pair's.
        let reference = self.face_cross(&old[0]) + self.face_cross(&old[1]);
        let (n0, n1) = (self.face_cross(&new[0]), self.face_cross(&new[1]));
        let cos_ok = |n: &Vec3| {
            let d = n.norm() * reference.norm();
            d > 0.0 && n.dot(&reference) > 0.5 * d
        };
        if !cos_ok(&n0) || !cos_ok(&n1) {
            return None;
        }
        self.remove_face(f1);
        self.remove_face(f2);
        self.add_face(new[0]);
        self.add_face(new[1]);
        Some((c, d))
    }

    /// Angle-improving flips over all interior edges until none applies. Returns the
    /// number of flips.
    pub fn relax(&mut self) -> usize {
        let edges = self.interior_edges();
        self.relax_from(edges)
    }

    /// Angle-improving flips starting from the edges `work`; after a flip the four outer
    /// edges of its quadrilateral are checked again. Every flip raises the smaller minimum
    /// angle of its pair, and the total is capped, so it terminates.
    fn relax_from(&mut self, mut work: Vec<(u32, u32)>) -> usize {
        let cap = 20 * (self.edge_faces.len() + work.len()) + 100;
        let mut flips = 0;
        // First in, first out: sweep the seed edges in order before revisiting.
        let mut head = 0;
        while head < work.len() {
            let (a, b) = work[head];
            head += 1;
            if flips >= cap {
                break;
            }
            if let Some((c, d)) = self.flip_if_better(a, b, 1e-9) {
                flips += 1;
                work.extend_from_slice(&[(a, c), (c, b), (b, d), (d, a)]);
            }
        }
        flips
    }

    /// Let the target size grow away from the loop: a new vertex at `x` gets at least
    /// `min_i (σ_i + g·|x − p_i|)` over the loop vertices `p_i` (sizes `σ_i`), so a large
    /// hole is filled with O(perimeter · log) vertices instead of O(area). 0 (the
    /// default) keeps Liepa's sizes (the mean of the corners').
    pub fn set_gradation(&mut self, g: f64) {
        self.size_field = (g > 0.0).then(|| {
            let k = self.num_fixed;
            Arc::new(GradedSizeField::new(
                &self.positions[..k],
                &self.sizing[..k],
                g,
            ))
        });
    }

    /// Whether the target sizes grow away from the loop ([`PatchMesh::set_gradation`]).
    pub fn is_graded(&self) -> bool {
        self.size_field.is_some()
    }

    /// The size of a new vertex at `x` whose interpolated size is `interpolated`.
    fn graded_size(&self, x: &Vec3, interpolated: f64) -> f64 {
        match &self.size_field {
            Some(field) => interpolated.max(field.at(x)),
            None => interpolated,
        }
    }

    /// Liepa's density control (see the module documentation).
    pub fn liepa_refine(&mut self, density: f64, max_new_vertices: usize) {
        let alpha = density;
        // Graded size of each face's centroid, computed once per face (O(loop) each).
        let mut graded: Vec<f64> = Vec::new();
        for _ in 0..64 {
            let mut split_any = false;
            let count = self.faces.len();
            graded.resize(count, f64::NAN);
            for (id, graded_size) in graded.iter_mut().enumerate() {
                if !self.alive[id] {
                    continue;
                }
                if self.num_new_vertices() >= max_new_vertices {
                    return;
                }
                let f = self.faces[id];
                let p = f.map(|v| self.positions[v as usize]);
                let s = f.map(|v| self.sizing[v as usize]);
                let c = (p[0] + p[1] + p[2]) / 3.0;
                let splits = |sc: f64| {
                    (0..3).all(|m| {
                        let d = alpha * (c - p[m]).norm();
                        d > sc && d > s[m]
                    })
                };
                // The graded size is never below the interpolated one, so a face that
                // does not split at the interpolated size does not split at all.
                let mut sc = (s[0] + s[1] + s[2]) / 3.0;
                if !splits(sc) {
                    continue;
                }
                if self.size_field.is_some() {
                    if graded_size.is_nan() {
                        *graded_size = self.graded_size(&c, sc);
                    }
                    sc = *graded_size;
                    if !splits(sc) {
                        continue;
                    }
                }
                let v = self.add_vertex(c, sc);
                self.remove_face(id as u32);
                let [a, b, cc] = f;
                self.add_face([a, b, v]);
                self.add_face([b, cc, v]);
                self.add_face([cc, a, v]);
                self.relax_from(vec![(a, b), (b, cc), (cc, a)]);
                split_any = true;
            }
            if !split_any {
                break;
            }
        }
        self.relax();
    }

    /// Split the interior edge (a, b) at its midpoint.
    fn split_edge(&mut self, a: u32, b: u32) -> Option<u32> {
        let (f1, f2, c, d) = self.edge_diamond(a, b)?;
        let mid = 0.5 * (self.positions[a as usize] + self.positions[b as usize]);
        let s = 0.5 * (self.sizing[a as usize] + self.sizing[b as usize]);
        let v = self.add_vertex(mid, s);
        self.remove_face(f1);
        self.remove_face(f2);
        // f1 = (a, b, c) → (a, v, c), (v, b, c); f2 = (b, a, d) → (b, v, d), (v, a, d).
        self.add_face([a, v, c]);
        self.add_face([v, b, c]);
        self.add_face([b, v, d]);
        self.add_face([v, a, d]);
        Some(v)
    }

    /// Collapse edge (keep, gone): `gone` (a new vertex) is removed and its faces go to
    /// `keep`, which moves to the midpoint unless it is a loop vertex. Returns whether it
    /// collapsed.
    fn collapse(&mut self, keep: u32, gone: u32, max_len: f64) -> bool {
        let Some(checked) = self.collapse_check(keep, gone, max_len) else {
            return false;
        };
        self.apply_collapse(keep, gone, checked);
        true
    }

    /// The collapse of edge (keep, gone) that [`PatchMesh::collapse_check`] allowed, with
    /// the edge's two faces and `keep`'s new position it returned.
    fn apply_collapse(&mut self, keep: u32, gone: u32, ([f1, f2], target): ([u32; 2], Vec3)) {
        let s = 0.5 * (self.sizing[keep as usize] + self.sizing[gone as usize]);
        self.remove_face(f1);
        self.remove_face(f2);
        let rest: Vec<u32> = self.vertex_faces[gone as usize].clone();
        for f in rest {
            let old = self.faces[f as usize];
            self.remove_face(f);
            self.add_face(old.map(|v| if v == gone { keep } else { v }));
        }
        if !self.is_fixed(keep) {
            self.positions[keep as usize] = target;
            self.refresh_face_cos(keep);
            self.sizing[keep as usize] = s;
        }
        self.vertex_alive[gone as usize] = false;
        self.new_alive -= 1;
    }

    /// The tests of [`PatchMesh::collapse`] without the collapse: the two faces of the
    /// edge and where `keep` goes, or `None` when it may not collapse.
    fn collapse_check(&self, keep: u32, gone: u32, max_len: f64) -> Option<([u32; 2], Vec3)> {
        if self.is_fixed(gone) {
            return None;
        }
        let [f1, f2] = self.interior_faces(keep, gone)?;
        let c = self.opposite(f1, keep, gone);
        let d = self.opposite(f2, keep, gone);
        let nk = self.neighbours(keep);
        let ng = self.neighbours(gone);
        // Link condition: the common neighbours are exactly c and d.
        let common = nk.iter().filter(|v| ng.contains(v)).count();
        if common != 2 {
            return None;
        }
        // Free vertices c, d keep at least three faces.
        for v in [c, d] {
            if !self.is_fixed(v) && self.vertex_faces[v as usize].len() <= 3 {
                return None;
            }
        }
        if !self.is_fixed(keep)
            && self.vertex_faces[keep as usize].len() + self.vertex_faces[gone as usize].len() <= 6
        {
            return None;
        }
        let target = if self.is_fixed(keep) {
            self.positions[keep as usize]
        } else {
            0.5 * (self.positions[keep as usize] + self.positions[gone as usize])
        };
        for &x in &ng {
            if x == keep || x == c || x == d {
                continue;
            }
            if self.is_fixed(keep)
                && self.is_fixed(x)
                && self.outer.edge_exists(keep as usize, x as usize)
            {
                return None;
            }
            if (self.positions[x as usize] - target).norm() > max_len {
                return None;
            }
        }
        // No face may flip or degenerate.
        let moved: Vec<u32> = self.vertex_faces[gone as usize]
            .iter()
            .chain(self.vertex_faces[keep as usize].iter())
            .copied()
            .filter(|&f| f != f1 && f != f2)
            .collect();
        for &f in &moved {
            let old = self.faces[f as usize];
            let new = old.map(|v| if v == gone { keep } else { v });
            let n_old = self.face_cross(&old);
            let pos = |v: u32| {
                if v == keep {
                    target
                } else {
                    self.positions[v as usize]
                }
            };
            let (pa, pb, pc) = (pos(new[0]), pos(new[1]), pos(new[2]));
            let n_new = (pb - pa).cross(&(pc - pa));
            let dn = n_new.norm() * n_old.norm();
            if dn <= 0.0 || n_new.dot(&n_old) < 0.5 * dn || min_angle_cos(&pa, &pb, &pc) > 0.9987 {
                return None;
            }
        }
        Some(([f1, f2], target))
    }

    fn target_length(&self, a: u32, b: u32) -> f64 {
        0.5 * (self.sizing[a as usize] + self.sizing[b as usize])
    }

    /// Move free vertices towards the area-weighted centroid of their triangles, within
    /// their tangent planes (Jacobi sweeps with step `lambda`).
    pub fn tangential_smooth(&mut self, sweeps: usize, lambda: f64) {
        // Per sweep, each face's doubled-area normal and centroid, computed once.
        let mut cross = vec![Vec3::zeros(); self.faces.len()];
        let mut centroid = vec![Vec3::zeros(); self.faces.len()];
        let mut updates: Vec<(usize, Vec3)> = Vec::with_capacity(self.new_alive);
        for _ in 0..sweeps {
            for (f, face) in self.faces.iter().enumerate() {
                if self.alive[f] {
                    cross[f] = self.face_cross(face);
                    centroid[f] = (self.positions[face[0] as usize]
                        + self.positions[face[1] as usize]
                        + self.positions[face[2] as usize])
                        / 3.0;
                }
            }
            updates.clear();
            for v in self.num_fixed..self.positions.len() {
                if !self.vertex_alive[v] || self.vertex_faces[v].is_empty() {
                    continue;
                }
                // Area-weighted centroid of the incident triangles' centroids.
                let (mut mean, mut weight, mut normal) = (Vec3::zeros(), 0.0, Vec3::zeros());
                for &f in &self.vertex_faces[v] {
                    let area = 0.5 * cross[f as usize].norm();
                    mean += centroid[f as usize] * area;
                    weight += area;
                    normal += cross[f as usize];
                }
                let mean = if weight > 0.0 {
                    mean / weight
                } else {
                    self.positions[v]
                };
                let len = normal.norm();
                let n = if len > 0.0 { normal / len } else { normal };
                let d = mean - self.positions[v];
                updates.push((v, self.positions[v] + lambda * (d - n * n.dot(&d))));
            }
            for &(v, p) in &updates {
                self.positions[v] = p;
            }
        }
        self.refresh_all_face_cos();
    }

    /// Recompute the cached minimum-angle cosines of the faces around `v` (after it moved).
    fn refresh_face_cos(&mut self, v: u32) {
        for i in 0..self.vertex_faces[v as usize].len() {
            let f = self.vertex_faces[v as usize][i] as usize;
            self.face_cos[f] = self.face_min_angle_cos(&self.faces[f]);
        }
    }

    /// Recompute every alive face's cached minimum-angle cosine (after vertices moved).
    fn refresh_all_face_cos(&mut self) {
        for f in 0..self.faces.len() {
            if self.alive[f] {
                self.face_cos[f] = self.face_min_angle_cos(&self.faces[f]);
            }
        }
    }

    /// Isotropic remeshing restricted to the patch (see the module documentation), at most
    /// `iterations` rounds; stops after a round whose splits and collapses are at most
    /// `settle` times the new vertices (0: run every round). Returns the rounds run.
    pub fn remesh(&mut self, iterations: usize, max_new_vertices: usize, settle: f64) -> usize {
        for round in 0..iterations {
            let changed = self.split_long_edges(max_new_vertices) + self.collapse_short_edges();
            self.relax();
            self.tangential_smooth(3, 0.5);
            self.relax();
            if (changed as f64) <= settle * self.new_alive as f64 {
                return round + 1;
            }
        }
        iterations
    }

    /// Repair of the triangles whose smallest angle is below [`SLIVER_DEG`] at a corner the
    /// loop does not force (the corner is not between two loop edges), in two stages, each
    /// kept only when the patch's smallest angle grows (otherwise undone):
    ///
    /// 1. `sweeps` Jacobi sweeps move the new vertices of such slivers in their tangent
    ///    planes all the way to their neighbours' mean (step 1), each followed by
    ///    angle-improving flips;
    /// 2. up to `sweeps` times, while the worst triangle is such a sliver and a *cap*
    ///    (largest angle at least [`CAP_DEG`]) with an interior longest edge, that edge is
    ///    split at its midpoint and the new vertex smoothed and flipped around. A flip
    ///    cannot remove a cap whose other diagonal the mesh already has (three loop
    ///    vertices around a notch of a scan's border, bunny-scan-bun000: 1.8° → 3.1°).
    ///
    /// 3. `PatchMesh::optimise_sliver_vertices`, up to `sweeps` plus the number of such
    ///    slivers times (one step repairs about one sliver, and a scan's jagged border
    ///    leaves dozens: bunny-scan-bun000's 1,406-edge border 3.7° after 8 steps, 11.2°
    ///    after all): while the worst triangle is such a sliver,
    ///    its new vertices and their new neighbours are moved in their tangent
    ///    planes to maximise the smallest angle of their faces, or one of its interior
    ///    edges is split and the new vertex placed likewise (a short loop edge next to a
    ///    long one, the Stanford bunny: 9.2° → 15.7°), or one of its new vertices is
    ///    collapsed into a corner where it carries no shape
    ///    (`PatchMesh::collapse_candidates`).
    ///
    /// The moves are tangential, a split point lies on an edge of the faired patch and a
    /// collapsed vertex lies near the triangles replacing it, so the surface barely
    /// changes. Returns whether anything was kept.
    pub fn smooth_slivers(&mut self, sweeps: usize) -> bool {
        let smoothed = self.smooth_sliver_vertices(sweeps);
        let split = self.split_worst_caps(sweeps);
        let rounds = sweeps + self.sliver_faces().len();
        let optimised = self.optimise_sliver_vertices(rounds);
        smoothed || split || optimised
    }

    /// Up to `rounds` times, while the worst triangle is a sliver
    /// ([`PatchMesh::worst_sliver`]): move its new vertices, then their new neighbours,
    /// each within its tangent plane to where the smallest angle of its faces is largest
    /// ([`PatchMesh::optimise_vertex`]), then flip around them; when that does not help,
    /// split one of its interior edges at the midpoint and optimise the new vertex
    /// likewise, or collapse one of its new vertices ([`PatchMesh::collapse_candidates`]):
    /// the best of the splits and collapses. A cap of three loop vertices, which has
    /// nothing to move, goes straight to them (bunny-scan-bun000's 1406-edge border 2.4° →
    /// 4.2°). A step is kept only when it makes the patch's list of triangles below 30°,
    /// worst first, lexicographically better ([`PatchMesh::quality_key`]), so the smallest
    /// angle never drops; it stops at the first step that does not (on a patch of a few
    /// triangles, after trying pairs of edits: [`PatchMesh::best_edit`]). Returns whether
    /// anything was kept.
    fn optimise_sliver_vertices(&mut self, rounds: usize) -> bool {
        let mut any = false;
        for _ in 0..rounds {
            let Some(face) = self.worst_sliver() else {
                break;
            };
            let seeds = self.vertices_of_faces(&[face]);
            if self.move_if_better(&seeds) {
                any = true;
                continue;
            }
            let key = self.quality_key();
            let Some(mesh) = self.best_edit(face, &seeds, &key) else {
                break;
            };
            *self = mesh;
            any = true;
        }
        any
    }

    /// The best of the splits and collapses on sliver `face` (new vertices `seeds`) whose
    /// quality key beats `key`; on a patch of at most [`LOOKAHEAD_MAX_FACES`] triangles
    /// where none does, the best pair of edits (a second one on the first's worst sliver):
    /// a small scan hole can need two vertices where one is worse than none
    /// (bunny-scan-bun000's 8-edge hole: 16.7° → 20.5°).
    fn best_edit(&self, face: u32, seeds: &[usize], key: &[f64]) -> Option<PatchMesh> {
        let mut candidates = self.edit_candidates(face, seeds);
        if let Some((i, _)) = best_beating(key, &candidates) {
            return Some(candidates.swap_remove(i));
        }
        if self.num_faces() > LOOKAHEAD_MAX_FACES {
            return None;
        }
        let mut best: Option<(Vec<f64>, PatchMesh)> = None;
        for candidate in &candidates {
            let Some(second_face) = candidate.worst_sliver() else {
                continue;
            };
            let second_seeds = candidate.vertices_of_faces(&[second_face]);
            let mut seconds = candidate.edit_candidates(second_face, &second_seeds);
            let bound = best.as_ref().map_or(key, |b| &b.0);
            if let Some((i, k)) = best_beating(bound, &seconds) {
                best = Some((k, seconds.swap_remove(i)));
            }
        }
        best.map(|(_, mesh)| mesh)
    }

    /// Optimise the new vertices `seeds` and their new neighbours in place
    /// ([`PatchMesh::optimise_vertex`]); kept, with flips around them, when that makes the
    /// quality key better ([`PatchMesh::quality_key`]), else undone. Only the faces around
    /// the vertices that may move change, so their keys before and after decide: sorted
    /// lists that share the other faces' values compare as the lists without them.
    fn move_if_better(&mut self, seeds: &[usize]) -> bool {
        let movable = self.with_new_neighbours(seeds);
        let mut faces: Vec<u32> = movable
            .iter()
            .flat_map(|&v| self.vertex_faces[v].iter().copied())
            .collect();
        faces.sort_unstable();
        faces.dedup();
        let before = self.faces_key(&faces);
        let saved: Vec<Vec3> = movable.iter().map(|&v| self.positions[v]).collect();
        let moved = self.optimise_vertices(&movable);
        if moved.is_empty() {
            return false;
        }
        if k_better(&self.faces_key(&faces), &before) {
            self.flip_around(&moved);
            return true;
        }
        for (&v, p) in movable.iter().zip(saved) {
            self.positions[v] = p;
            self.refresh_face_cos(v as u32);
        }
        false
    }

    /// The key of [`PatchMesh::quality_key`] over the faces `faces` only.
    fn faces_key(&self, faces: &[u32]) -> Vec<f64> {
        quality_key_of(faces.iter().map(|&f| self.face_cos[f as usize]))
    }

    /// The splits and collapses tried on sliver `face` (new vertices `seeds`).
    fn edit_candidates(&self, face: u32, seeds: &[usize]) -> Vec<PatchMesh> {
        let mut candidates = self.split_candidates(face, seeds);
        candidates.extend(self.collapse_candidates(face));
        candidates
    }

    /// The splits tried on sliver `face` (new vertices `seeds`): each interior edge split at
    /// its midpoint, the new vertex and `seeds` optimised, flipped around.
    fn split_candidates(&self, face: u32, seeds: &[usize]) -> Vec<PatchMesh> {
        let f = self.faces[face as usize];
        let mut out = Vec::with_capacity(3);
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if self.interior_faces(a, b).is_none() {
                continue;
            }
            let mut c = self.clone();
            if let Some(v) = c.split_edge(a, b) {
                let mut s = vec![v as usize];
                s.extend(seeds.iter().copied());
                c.optimise_around(&s, true);
                out.push(c);
            }
        }
        out
    }

    /// The collapses tried on sliver `face`: each of its new vertices merged into each
    /// other corner ([`PatchMesh::collapse`]; a new `keep` moves to the midpoint), then
    /// `keep`'s new neighbours (and `keep` itself, if new) optimised and flipped around.
    /// A needle (one short edge) has no cap to split; removing the vertex that makes it
    /// does, where the patch holds more vertices than its triangles need (a 4-edge scan
    /// hole refined with one centre vertex: 19.5°, the quad's better diagonal 32.7°).
    /// Only collapses that keep the surface are tried: every new edge at most
    /// [`COLLAPSE_MAX_LENGTH`] times the pair's target length and the removed vertex
    /// within [`COLLAPSE_MAX_DEVIATION`] of it from the triangles that replace its star.
    fn collapse_candidates(&self, face: u32) -> Vec<PatchMesh> {
        let f = self.faces[face as usize];
        let mut out = Vec::new();
        for k in 0..3 {
            for (keep, gone) in [(f[k], f[(k + 1) % 3]), (f[(k + 1) % 3], f[k])] {
                if self.is_fixed(gone) {
                    continue;
                }
                let target = self.target_length(keep, gone);
                let Some(checked) = self.collapse_check(keep, gone, COLLAPSE_MAX_LENGTH * target)
                else {
                    continue;
                };
                let removed = self.positions[gone as usize];
                let mut c = self.clone();
                c.apply_collapse(keep, gone, checked);
                if c.distance_to_star(keep, &removed) > COLLAPSE_MAX_DEVIATION * target {
                    continue;
                }
                let mut seeds: Vec<usize> = c
                    .neighbours(keep)
                    .into_iter()
                    .chain(std::iter::once(keep))
                    .filter(|&w| !c.is_fixed(w))
                    .map(|w| w as usize)
                    .collect();
                seeds.sort_unstable();
                seeds.dedup();
                c.optimise_around(&seeds, true);
                if seeds.is_empty() {
                    c.flip_around(&[keep as usize]);
                }
                out.push(c);
            }
        }
        out
    }

    /// Distance from `p` to the nearest face around vertex `v`.
    fn distance_to_star(&self, v: u32, p: &Vec3) -> f64 {
        self.vertex_faces[v as usize]
            .iter()
            .map(|&f| {
                let [a, b, c] = self.faces[f as usize].map(|w| self.positions[w as usize]);
                (crate::mesh::distance::closest_point_on_triangle(p, &a, &b, &c) - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The cached minimum-angle cosines of the faces below 30°, worst first: a patch is
    /// better than another when its list is lexicographically smaller ([`k_better`]).
    fn quality_key(&self) -> Vec<f64> {
        let alive = self.face_cos.iter().zip(&self.alive).filter(|(_, &a)| a);
        quality_key_of(alive.map(|(&c, _)| c))
    }

    /// The worst sliver ([`PatchMesh::sliver_faces`]): the largest cached minimum-angle
    /// cosine among them.
    fn worst_sliver(&self) -> Option<u32> {
        self.sliver_faces()
            .into_iter()
            .max_by(|&x, &y| self.face_cos[x as usize].total_cmp(&self.face_cos[y as usize]))
    }

    /// Optimise the new vertices `seeds` ([`PatchMesh::optimise_vertex`]), then their new
    /// neighbours, then (if `flip`) flip around all of them. Returns the vertices moved.
    fn optimise_around(&mut self, seeds: &[usize], flip: bool) -> Vec<usize> {
        let all = self.with_new_neighbours(seeds);
        let moved = self.optimise_vertices(&all);
        if flip {
            self.flip_around(&all);
        }
        moved
    }

    /// `seeds`, then their new neighbours not among them (sorted).
    fn with_new_neighbours(&self, seeds: &[usize]) -> Vec<usize> {
        let mut ring: Vec<usize> = seeds
            .iter()
            .flat_map(|&v| self.neighbours(v as u32))
            .filter(|&w| !self.is_fixed(w))
            .map(|w| w as usize)
            .filter(|w| !seeds.contains(w))
            .collect();
        ring.sort_unstable();
        ring.dedup();
        let mut all = seeds.to_vec();
        all.extend(ring);
        all
    }

    /// [`PatchMesh::optimise_vertex`] on each of `vertices` in turn; the ones that moved.
    fn optimise_vertices(&mut self, vertices: &[usize]) -> Vec<usize> {
        vertices
            .iter()
            .copied()
            .filter(|&v| self.optimise_vertex(v))
            .collect()
    }

    /// Angle-improving flips starting from the edges around `vertices`.
    fn flip_around(&mut self, vertices: &[usize]) -> usize {
        let around: Vec<(u32, u32)> = vertices
            .iter()
            .flat_map(|&v| {
                self.neighbours(v as u32)
                    .into_iter()
                    .map(move |w| (v as u32, w))
            })
            .collect();
        self.relax_from(around)
    }

    /// Move new vertex `v` within its tangent plane to the position where the smallest
    /// angle of its faces is largest: a compass search (eight directions, the step halved
    /// when none improves) from a third of its mean edge length, never folding a face
    /// (each keeps its normal within 60° of where it was). Returns whether it moved.
    fn optimise_vertex(&mut self, v: usize) -> bool {
        let start = self.positions[v];
        let reference: Vec<Vec3> = self.vertex_faces[v]
            .iter()
            .map(|&f| self.face_cross(&self.faces[f as usize]))
            .collect();
        let normal: Vec3 = reference.iter().sum();
        let Some(n) = normal.try_normalize(0.0) else {
            return false;
        };
        let (t1, t2) = tangent_basis(&n);
        let neighbours = self.neighbours(v as u32);
        let mean_len = neighbours
            .iter()
            .map(|&w| (self.positions[w as usize] - start).norm())
            .sum::<f64>()
            / neighbours.len().max(1) as f64;
        let mut best = self.star_worst_cos(v, &start, &reference, f64::INFINITY);
        let (mut pos, mut step) = (start, mean_len / 4.0);
        let dirs: Vec<Vec3> = (0..8)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_4;
                t1 * a.cos() + t2 * a.sin()
            })
            .collect();
        for _ in 0..OPTIMISE_STEPS {
            let mut found = None;
            for d in &dirs {
                let p = pos + d * step;
                let bound = found.map_or(best - 1e-12, |(c, _)| c);
                let c = self.star_worst_cos(v, &p, &reference, bound);
                if c < bound {
                    found = Some((c, p));
                }
            }
            match found {
                Some((c, p)) => (best, pos) = (c, p),
                None => step *= 0.5,
            }
            if step < 1e-2 * mean_len {
                break;
            }
        }
        if pos == start {
            return false;
        }
        self.positions[v] = pos;
        self.refresh_face_cos(v as u32);
        true
    }

    /// Place the one new vertex of a fan ([`PatchMesh::fan`]) where the smallest angle of
    /// its faces is largest, at its height: the best of a grid of 25 × 25 points over the
    /// plane through it normal to the loop's area vector, as wide as the loop, and of the
    /// centroids of every pair and triple of loop vertices (a thin loop's valid centres can
    /// lie between the grid's points), then the compass search of the angle repair
    /// (`optimise_vertex`) from there. Returns whether a position was found where no face
    /// folds; otherwise the vertex stays where it was. No face
    /// may turn more than 60° from the area vector. A thin loop's best centre is far from
    /// where the fairing puts it, past kinks of the smallest angle where the compass search
    /// alone stops.
    pub fn place_fan_centre(&mut self) -> bool {
        let v = self.num_fixed;
        if self.positions.len() != v + 1 {
            return false;
        }
        let start = self.positions[v];
        // The loop's area vector: the sum of the fan's face normals, wherever its vertex is.
        let area_vector: Vec3 = self.vertex_faces[v]
            .iter()
            .map(|&f| self.face_cross(&self.faces[f as usize]))
            .sum();
        let Some(n) = area_vector.try_normalize(0.0) else {
            return false;
        };
        let reference = vec![n; self.vertex_faces[v].len()];
        let (t1, t2) = tangent_basis(&n);
        let reach = self.positions[..v]
            .iter()
            .map(|p| (p - start).norm())
            .fold(0.0, f64::max);
        let step = reach / FAN_GRID as f64;
        let mut best = (
            self.star_worst_cos(v, &start, &reference, f64::INFINITY),
            start,
        );
        let grid = (-FAN_GRID..=FAN_GRID).flat_map(|i| {
            (-FAN_GRID..=FAN_GRID).map(move |j| start + (t1 * i as f64 + t2 * j as f64) * step)
        });
        let loop_points = &self.positions[..v];
        let pairs = (0..v).flat_map(|a| (a + 1..v).map(move |b| (a, b)));
        let centroids = pairs.flat_map(|(a, b)| {
            let pair = 0.5 * (loop_points[a] + loop_points[b]);
            let triples =
                (b + 1..v).map(move |c| (loop_points[a] + loop_points[b] + loop_points[c]) / 3.0);
            std::iter::once(pair).chain(triples)
        });
        // Onto the plane through the vertex, normal to the area vector.
        let on_plane = |p: Vec3| p - n * n.dot(&(p - start));
        for p in grid.chain(centroids.map(on_plane)) {
            let c = self.star_worst_cos(v, &p, &reference, best.0);
            if c < best.0 {
                best = (c, p);
            }
        }
        if !best.0.is_finite() {
            return false;
        }
        self.positions[v] = best.1;
        self.refresh_face_cos(v as u32);
        self.optimise_vertex(v);
        true
    }

    /// The worst (largest) [`min_angle_cos`] of the faces of vertex `v` with `v` at `p`,
    /// or infinity when one of them would turn more than 60° from its doubled-area normal
    /// `reference` (in the order of `vertex_faces[v]`).
    fn star_worst_cos(&self, v: usize, p: &Vec3, reference: &[Vec3], bound: f64) -> f64 {
        let mut worst = f64::NEG_INFINITY;
        for (&f, r) in self.vertex_faces[v].iter().zip(reference) {
            let corners = self.faces[f as usize].map(|w| {
                if w as usize == v {
                    *p
                } else {
                    self.positions[w as usize]
                }
            });
            let cross = (corners[1] - corners[0]).cross(&(corners[2] - corners[0]));
            let d = cross.norm() * r.norm();
            if d <= 0.0 || cross.dot(r) <= 0.5 * d {
                return f64::INFINITY;
            }
            worst = worst.max(min_angle_cos(&corners[0], &corners[1], &corners[2]));
            if worst >= bound {
                return worst;
            }
        }
        worst
    }

    /// The sweeps of [`PatchMesh::smooth_slivers`], kept when the smallest angle grows.
    fn smooth_sliver_vertices(&mut self, sweeps: usize) -> bool {
        let before = self.worst_cos();
        let mut saved: Option<PatchMesh> = None;
        for _ in 0..sweeps {
            let targets = self.vertices_of_faces(&self.sliver_faces());
            if targets.is_empty() {
                break;
            }
            saved.get_or_insert_with(|| self.clone());
            let updates: Vec<(usize, Vec3)> = targets
                .iter()
                .map(|&v| (v, self.tangential_target(v, SLIVER_STEP)))
                .collect();
            for &(v, p) in &updates {
                self.positions[v] = p;
                self.refresh_face_cos(v as u32);
            }
            self.relax_near(&targets);
        }
        self.keep_if_better(before, saved)
    }

    /// Angle-improving flips starting from every edge whose two triangles touch one of
    /// `moved` (its star and its link edges): after moving only those vertices on a
    /// relaxed patch, no other edge's flip test changed, so this is the full
    /// [`PatchMesh::relax`] at the cost of the moved vertices' rings.
    fn relax_near(&mut self, moved: &[usize]) -> usize {
        let mut seeds: Vec<(u32, u32)> = Vec::new();
        for &v in moved {
            for &f in &self.vertex_faces[v] {
                let [a, b, c] = self.faces[f as usize];
                seeds.extend_from_slice(&[key(a, b), key(b, c), key(c, a)]);
            }
        }
        seeds.sort_unstable();
        seeds.dedup();
        self.relax_from(seeds)
    }

    /// Up to `rounds` times, while the worst triangle is a cap among the slivers: split its
    /// longest edge at the midpoint, move the new vertex to its neighbours' mean in its
    /// tangent plane and flip around it. Kept when the smallest angle grows.
    fn split_worst_caps(&mut self, rounds: usize) -> bool {
        let before = self.worst_cos();
        let mut saved: Option<PatchMesh> = None;
        for _ in 0..rounds {
            let Some((a, b)) = self.worst_sliver_cap() else {
                break;
            };
            if self.interior_faces(a, b).is_none() {
                break;
            }
            saved.get_or_insert_with(|| self.clone());
            let Some(v) = self.split_edge(a, b) else {
                break;
            };
            for _ in 0..SPLIT_SMOOTHING {
                self.positions[v as usize] = self.tangential_target(v as usize, SLIVER_STEP);
                self.refresh_face_cos(v);
                let around: Vec<(u32, u32)> =
                    self.neighbours(v).into_iter().map(|w| (v, w)).collect();
                self.relax_from(around);
            }
        }
        self.keep_if_better(before, saved)
    }

    /// The longest edge (opposite the largest angle) of the worst sliver
    /// ([`PatchMesh::sliver_faces`]) when that sliver is a cap (largest angle at least
    /// [`CAP_DEG`]).
    fn worst_sliver_cap(&self) -> Option<(u32, u32)> {
        let worst = self.worst_sliver()?;
        let face = self.faces[worst as usize];
        let p = face.map(|v| self.positions[v as usize]);
        let angles = crate::mesh::measures::triangle_angles(&p[0], &p[1], &p[2]);
        let corner = (0..3)
            .max_by(|&x, &y| angles[x].total_cmp(&angles[y]))
            .unwrap_or(0);
        (angles[corner] >= CAP_DEG.to_radians())
            .then_some((face[(corner + 1) % 3], face[(corner + 2) % 3]))
    }

    /// Keep the changes made since `saved` was taken when the smallest angle grew past
    /// `before` (a cosine), else restore `saved`. Returns whether changes were kept.
    fn keep_if_better(&mut self, before: f64, saved: Option<PatchMesh>) -> bool {
        match saved {
            Some(_) if self.worst_cos() < before => true,
            Some(original) => {
                *self = original;
                false
            }
            None => false,
        }
    }

    /// The largest cached minimum-angle cosine over the alive faces (the worst triangle).
    fn worst_cos(&self) -> f64 {
        self.face_cos
            .iter()
            .zip(&self.alive)
            .filter(|(_, &a)| a)
            .map(|(&c, _)| c)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The faces below [`SLIVER_DEG`] at a corner the loop does not force.
    fn sliver_faces(&self) -> Vec<u32> {
        let limit = SLIVER_DEG.to_radians().cos();
        let mut out = Vec::new();
        for (f, face) in self.faces.iter().enumerate() {
            if !self.alive[f] || self.face_cos[f] <= limit {
                continue;
            }
            // The smallest angle is opposite the shortest edge (no trigonometry needed).
            let p = face.map(|v| self.positions[v as usize]);
            let opposite = |k: usize| (p[(k + 1) % 3] - p[(k + 2) % 3]).norm_squared();
            let corner = (0..3)
                .min_by(|&x, &y| opposite(x).total_cmp(&opposite(y)))
                .unwrap_or(0);
            let (prev, at, next) = (face[(corner + 2) % 3], face[corner], face[(corner + 1) % 3]);
            let on_loop = |a: u32, b: u32| self.interior_faces(a, b).is_none();
            if !(on_loop(prev, at) && on_loop(at, next)) {
                out.push(f as u32);
            }
        }
        out
    }

    /// The new vertices of the faces `faces` (sorted, without repeats).
    fn vertices_of_faces(&self, faces: &[u32]) -> Vec<usize> {
        let mut out: Vec<usize> = faces
            .iter()
            .flat_map(|&f| self.faces[f as usize])
            .filter(|&v| !self.is_fixed(v))
            .map(|v| v as usize)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Where tangential smoothing with step `lambda` moves free vertex `v`: towards the
    /// mean of its neighbours (uniform weights: the area-weighted centroid would pull a
    /// sliver's vertex away from its small triangle), within its tangent plane.
    fn tangential_target(&self, v: usize, lambda: f64) -> Vec3 {
        let neighbours = self.neighbours(v as u32);
        if neighbours.is_empty() {
            return self.positions[v];
        }
        let mean = neighbours
            .iter()
            .map(|&w| self.positions[w as usize])
            .sum::<Vec3>()
            / neighbours.len() as f64;
        let normal: Vec3 = self.vertex_faces[v]
            .iter()
            .map(|&f| self.face_cross(&self.faces[f as usize]))
            .sum();
        let len = normal.norm();
        let n = if len > 0.0 { normal / len } else { normal };
        let d = mean - self.positions[v];
        self.positions[v] + lambda * (d - n * n.dot(&d))
    }

    /// Split the interior edges longer than 4/3 of their target (up to four passes).
    /// Returns the splits.
    fn split_long_edges(&mut self, max_new_vertices: usize) -> usize {
        let mut total = 0;
        for _ in 0..4 {
            let mut split = 0;
            for (a, b) in self.interior_edges() {
                if self.num_new_vertices() >= max_new_vertices {
                    break;
                }
                let len = (self.positions[a as usize] - self.positions[b as usize]).norm();
                if len > 4.0 / 3.0 * self.target_length(a, b) && self.split_edge(a, b).is_some() {
                    split += 1;
                }
            }
            total += split;
            if split == 0 {
                break;
            }
        }
        total
    }

    /// Collapse the interior edges shorter than 4/5 of their target. Returns the collapses.
    fn collapse_short_edges(&mut self) -> usize {
        let mut collapsed = 0;
        for (a, b) in self.interior_edges() {
            if !self.edge_faces.contains_key(&(a, b))
                || !self.vertex_alive[a as usize]
                || !self.vertex_alive[b as usize]
            {
                continue;
            }
            let target = self.target_length(a, b);
            let len = (self.positions[a as usize] - self.positions[b as usize]).norm();
            if len < 0.8 * target {
                let max_len = 4.0 / 3.0 * target;
                if self.collapse(a, b, max_len) || self.collapse(b, a, max_len) {
                    collapsed += 1;
                }
            }
        }
        collapsed
    }

    /// Drop removed vertices and faces, so that vertices `0..num_fixed` are the loop's and
    /// `num_fixed + i` is the i-th new vertex alive, in creation order.
    pub fn compact(&mut self) {
        let (patch, new_sizing) = self.extract();
        let k = self.num_fixed;
        let outer = std::mem::take(&mut self.outer);
        let mut positions = self.positions[..k].to_vec();
        positions.extend_from_slice(&patch.new_positions);
        let mut sizing = self.sizing[..k].to_vec();
        sizing.extend_from_slice(&new_sizing);
        let mut fresh = PatchMesh::new(&positions[..k], &sizing[..k], &[], outer);
        fresh.size_field = self.size_field.clone();
        for (p, s) in patch.new_positions.iter().zip(&new_sizing) {
            fresh.add_vertex(*p, *s);
        }
        for f in &patch.faces {
            fresh.add_face([f[0] as u32, f[1] as u32, f[2] as u32]);
        }
        *self = fresh;
    }

    /// The patch as it stands, compacted first (see [`PatchMesh::compact`]).
    pub fn to_patch(&mut self) -> Patch {
        self.compact();
        self.extract().0
    }

    /// Set the positions of the new vertices of a compacted patch (in the order of
    /// [`PatchMesh::to_patch`]).
    pub fn set_new_positions(&mut self, new_positions: &[Vec3]) {
        let k = self.num_fixed;
        for (slot, p) in self.positions[k..].iter_mut().zip(new_positions) {
            *slot = *p;
        }
        self.refresh_all_face_cos();
    }

    fn extract(&self) -> (Patch, Vec<f64>) {
        let k = self.num_fixed;
        let mut index = vec![u32::MAX; self.positions.len()];
        for (v, slot) in index.iter_mut().enumerate().take(k) {
            *slot = v as u32;
        }
        let mut new_positions = Vec::new();
        let mut new_sizing = Vec::new();
        for (v, slot) in index.iter_mut().enumerate().skip(k) {
            if self.vertex_alive[v] && !self.vertex_faces[v].is_empty() {
                *slot = (k + new_positions.len()) as u32;
                new_positions.push(self.positions[v]);
                new_sizing.push(self.sizing[v]);
            }
        }
        let faces = self
            .faces
            .iter()
            .zip(&self.alive)
            .filter(|(_, &a)| a)
            .map(|(f, _)| f.map(|v| index[v as usize] as usize))
            .collect();
        (
            Patch {
                num_loop_vertices: k,
                new_positions,
                faces,
            },
            new_sizing,
        )
    }
}

/// A finished patch of one hole, in patch indices: `0..num_loop_vertices` are the loop's
/// vertices in loop order, `num_loop_vertices + i` is `new_positions[i]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Patch {
    /// Number of loop vertices.
    pub num_loop_vertices: usize,
    /// Positions of the new vertices.
    pub new_positions: Vec<Vec3>,
    /// Faces, oriented like the mesh.
    pub faces: Vec<[usize; 3]>,
}

impl Patch {
    /// Position of patch vertex `p`: loop vertex `points[p]` or a new one.
    pub fn point(&self, points: &[Vec3], p: usize) -> Vec3 {
        let k = self.num_loop_vertices;
        if p < k {
            points[p]
        } else {
            self.new_positions[p - k]
        }
    }

    /// The smallest angle (degrees) of the patch's faces, the loop at `points`; `None`
    /// without faces.
    pub fn min_angle_deg(&self, points: &[Vec3]) -> Option<f64> {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|p| self.point(points, p));
                let t = crate::mesh::measures::triangle_angles(&a, &b, &c);
                t[0].min(t[1]).min(t[2]).to_degrees()
            })
            .reduce(f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refined disc (a wavy 24-gon fanned from one corner, Liepa-refined, relaxed) with
    /// some of its new vertices displaced within the plane by a seeded step.
    fn relaxed_disc_with_moves(seed: u64) -> (PatchMesh, Vec<usize>) {
        let points: Vec<Vec3> = (0..24)
            .map(|i| {
                let t = i as f64 / 24.0 * std::f64::consts::TAU;
                Vec3::new(t.cos(), t.sin(), 0.1 * (3.0 * t).sin())
            })
            .collect();
        let faces: Vec<[usize; 3]> = (1..23).map(|i| [0, i, i + 1]).collect();
        let mut pm = PatchMesh::new(&points, &[0.26; 24], &faces, LoopConstraints::none());
        pm.liepa_refine(std::f64::consts::SQRT_2, 1000);
        pm.relax();
        let mut rng = crate::util::SplitMix64::new(seed);
        let mut next = || 0.5 * rng.symmetric();
        let new: Vec<usize> = (24..pm.positions.len())
            .filter(|&v| pm.vertex_alive[v])
            .collect();
        assert!(new.len() > 20, "{}", new.len());
        let moved: Vec<usize> = new.iter().copied().step_by(7).collect();
        for &v in &moved {
            pm.positions[v] += Vec3::new(next(), next(), 0.0) * 0.15;
            pm.refresh_face_cos(v as u32);
        }
        (pm, moved)
    }

    fn face_set(pm: &PatchMesh) -> Vec<[u32; 3]> {
        let mut out: Vec<[u32; 3]> = (0..pm.faces.len())
            .filter(|&f| pm.alive[f])
            .map(|f| {
                let mut t = pm.faces[f];
                t.sort_unstable();
                t
            })
            .collect();
        out.sort_unstable();
        out
    }

    /// Flips seeded at the moved vertices' stars and links reach the same triangulation
    /// as flips over every edge, and at least one flip happens.
    #[test]
    fn flips_near_moved_vertices_equal_a_full_relax() {
        for seed in 1..6 {
            let (pm, moved) = relaxed_disc_with_moves(seed);
            let (mut full, mut near) = (pm.clone(), pm);
            let flips = full.relax();
            assert_eq!(near.relax_near(&moved), flips, "seed {seed}");
            assert!(flips > 0, "seed {seed}");
            assert_eq!(face_set(&full), face_set(&near), "seed {seed}");
        }
    }

    /// The quality key over the faces around the moved vertices orders a move as the key
    /// over the whole patch does.
    #[test]
    fn the_local_quality_key_orders_a_move_as_the_whole_key() {
        let mut decided = [0, 0];
        for seed in 1..40 {
            let (mut pm, moved) = relaxed_disc_with_moves(seed);
            let v = moved[0];
            let faces = pm.vertex_faces[v].clone();
            let (whole, local) = (pm.quality_key(), pm.faces_key(&faces));
            let saved = pm.positions[v];
            pm.positions[v] = pm.tangential_target(v, 1.0);
            pm.refresh_face_cos(v as u32);
            let better = k_better(&pm.quality_key(), &whole);
            assert_eq!(
                k_better(&pm.faces_key(&faces), &local),
                better,
                "seed {seed}"
            );
            decided[better as usize] += 1;
            pm.positions[v] = saved;
        }
        assert!(decided[0] > 0 && decided[1] > 0, "{decided:?}");
    }

    /// A square fanned around a new vertex pushed next to one side: the vertex search
    /// moves it back towards the middle (every angle of the fan above 40°), the square's
    /// corners untouched.
    #[test]
    fn a_new_vertex_next_to_a_loop_edge_is_moved_off_it() {
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let faces = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        let mut pm = PatchMesh::new(&points, &[1.0; 4], &[], LoopConstraints::none());
        let v = pm.add_vertex(Vec3::new(0.5, 0.03, 0.0), 1.0);
        for f in faces {
            pm.add_face(f.map(|x| if x == 4 { v } else { x as u32 }));
        }
        let before = pm.clone().to_patch().min_angle_deg(&points).unwrap();
        assert!(before < 5.0, "{before}");
        assert!(pm.optimise_sliver_vertices(8));
        let patch = pm.to_patch();
        let after = patch.min_angle_deg(&points).unwrap();
        assert!(after > 40.0, "{before} → {after}");
        assert_eq!(&pm.positions[..4], &points[..]);
    }

    /// A cap of three loop vertices on a nearly straight run (174° at the middle one) with
    /// no new vertex to move: the search splits its interior edge and places the new vertex
    /// off the run, every angle then above 20°; the loop's vertices untouched.
    #[test]
    fn a_cap_of_loop_vertices_is_split_and_its_new_vertex_placed() {
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.05, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, -1.5, 0.0),
        ];
        let mut pm = PatchMesh::new(&points, &[1.0; 4], &[], LoopConstraints::none());
        pm.add_face([0, 1, 2]);
        pm.add_face([0, 2, 3]);
        let before = pm.clone().to_patch().min_angle_deg(&points).unwrap();
        assert!(before < 3.0, "{before}");
        assert!(pm.optimise_sliver_vertices(8));
        let after = pm.to_patch().min_angle_deg(&points).unwrap();
        assert!(after > 20.0, "{before} → {after}");
        assert_eq!(&pm.positions[..4], &points[..]);
    }

    /// A thin quadrilateral (a dropout between two scan lines): the fan around one vertex,
    /// placed by the grid search, has a larger smallest angle than either diagonal and
    /// than the fan around the centroid; the best of a fine grid over the quadrilateral is
    /// 8.93° (the diagonals 8.03° and 8.13°, the centroid 7.73°).
    #[test]
    fn the_fan_centre_of_a_thin_quadrilateral_beats_its_diagonals() {
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(3.4, 0.6, 0.0),
            Vec3::new(0.5, 0.5, 0.0),
        ];
        let angle = |faces: &[[usize; 3]]| {
            let mut pm = PatchMesh::new(&points, &[1.0; 4], faces, LoopConstraints::none());
            pm.to_patch().min_angle_deg(&points).unwrap()
        };
        let diagonals = angle(&[[0, 1, 2], [0, 2, 3]]).max(angle(&[[0, 1, 3], [1, 2, 3]]));
        let centroid: Vec3 = points.iter().sum::<Vec3>() / 4.0;
        let fan = || {
            PatchMesh::fan(
                &points,
                &[1.0; 4],
                (centroid, 1.0),
                true,
                LoopConstraints::none(),
            )
        };
        let at_centroid = fan().to_patch().min_angle_deg(&points).unwrap();
        let mut placed = fan();
        assert!(placed.place_fan_centre());
        let placed = placed.to_patch();
        let best = placed.min_angle_deg(&points).unwrap();
        assert!(best > 8.8 && best < 8.94, "{best}");
        assert!(best > diagonals + 0.5, "{best} against {diagonals}");
        assert!(best > at_centroid + 1.0, "{best} against {at_centroid}");
        assert_eq!(placed.new_positions[0].z, 0.0);
    }

    /// A flat quadrilateral whose vertex positions leave one new vertex no good place (the
    /// best of a 60 × 60 grid of positions gives 19.9°, its better diagonal 44.6°): the
    /// search collapses the vertex into a corner, the two triangles take the better
    /// diagonal, the corners stay put. Lifted 0.3 target lengths off the plane the vertex
    /// carries shape, and no collapse is tried.
    #[test]
    fn a_vertex_no_position_helps_is_collapsed_where_it_carries_no_shape() {
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.510_785, 0.503_209, 0.0),
            Vec3::new(-0.432_009, 0.548_249, 0.0),
        ];
        let centre: Vec3 = points.iter().sum::<Vec3>() / 4.0;
        let fan = |lift: f64| {
            let mut pm = PatchMesh::new(&points, &[0.5; 4], &[], LoopConstraints::none());
            let v = pm.add_vertex(centre + Vec3::new(0.0, 0.0, lift), 0.5);
            for k in 0..4u32 {
                pm.add_face([k, (k + 1) % 4, v]);
            }
            pm
        };
        let mut flat = fan(0.0);
        let before = flat.clone().to_patch().min_angle_deg(&points).unwrap();
        assert!(before < 20.0, "{before}");
        assert!(flat.smooth_slivers(8));
        let patch = flat.to_patch();
        let after = patch.min_angle_deg(&points).unwrap();
        assert!(patch.new_positions.is_empty(), "{:?}", patch.new_positions);
        assert!((after - 44.57).abs() < 0.05, "{before} → {after}");
        assert_eq!(&flat.positions[..4], &points[..]);

        let mut lifted = fan(0.15);
        lifted.smooth_slivers(8);
        assert_eq!(lifted.to_patch().new_positions.len(), 1);
    }

    /// A quadrilateral loop whose fourth vertex lies next to the diagonal the patch must
    /// use (the mesh has the other one): the two-triangle patch holds a cap of about 1°,
    /// which no flip can remove; splitting its longest edge and smoothing the new vertex
    /// does, without moving a loop vertex.
    #[test]
    fn a_cap_no_flip_removes_is_split() {
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, 0.02, 0.0),
        ];
        let mut outer = LoopConstraints::none();
        for (a, b) in [(0, 1), (1, 2), (2, 3), (3, 0), (1, 3)] {
            outer.add_edge(a, b);
        }
        let faces = [[0, 1, 2], [0, 2, 3]];
        let mut pm = PatchMesh::new(&points, &[1.0; 4], &faces, outer);
        assert_eq!(pm.relax(), 0, "the other diagonal is taken");
        let before = pm.clone().to_patch().min_angle_deg(&points).unwrap();
        assert!(before < 2.0, "{before}");
        assert!(pm.smooth_slivers(8));
        let patch = pm.to_patch();
        let after = patch.min_angle_deg(&points).unwrap();
        assert!(after > 10.0, "{before} → {after}");
        assert_eq!(patch.new_positions.len(), 1);
        assert_eq!(patch.faces.len(), 4);
        assert_eq!(&pm.positions[..4], &points[..]);
    }
}
