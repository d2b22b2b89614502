//! The connectivity hole filling needs, and nothing more: [`HoleLinks`].
//!
//! [`crate::mesh::Topology`] builds every relation of a mesh (edges, twins, one-rings,
//! fans of every vertex, components); on a 35k-vertex scan that took several times as long
//! as filling its holes. Hole filling needs the faces around each vertex, which half-edges
//! lie on the boundary, the edges that make the mesh unusable (more than two faces, or two
//! faces running the same way), and the fans of boundary vertices only. [`HoleLinks::build`]
//! gets all of it from one counting sort of the face corners and one pass over the corners
//! around each vertex; everything else is derived locally, around the loops, on demand.
//!
//! The results agree with [`crate::mesh::Topology`] on the meshes hole filling accepts
//! (edge-manifold, consistently oriented): the same boundary loops in the same order
//! ([`HoleLinks::boundary_loops`] walks like [`crate::mesh::Topology::boundary_loops`]),
//! the same pinched boundary vertices, the same problem edges in the same order.

use super::loops::SplitVertex;
use crate::mesh::union_find::UnionFind;
use crate::TriMesh;
use rayon::prelude::*;

/// Vertices per task of the parallel fan test in `HoleLinks::classify_edges`.
const CLASSIFY_BLOCK: usize = 4096;

/// Half-edge `h = 3f + k` of face `f` runs from corner `k` to corner `k + 1 (mod 3)`.
#[inline]
fn halfedge(f: usize, k: usize) -> usize {
    3 * f + k
}

/// The connectivity of a mesh that hole filling uses (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct HoleLinks {
    offsets: Vec<u32>,
    /// The corners around each vertex `v`, as half-edges `3f + k` leaving `v`.
    corners: Vec<u32>,
    /// For each corner of `corners`, the vertices after and before `v` in its face.
    rings: Vec<[u32; 2]>,
    boundary_halfedge: Vec<bool>,
    boundary_vertex: Vec<bool>,
    /// Edges `[a, b]` (a < b) with more than two faces, and their face counts, in
    /// lexicographic order.
    pub non_manifold_edges: Vec<([usize; 2], usize)>,
    /// Edges `[a, b]` (a < b) whose two faces traverse them in the same direction, in
    /// lexicographic order.
    pub inconsistent_edges: Vec<[usize; 2]>,
}

impl HoleLinks {
    /// Build from the faces (indices must be valid, as [`crate::mesh::validate::check`]
    /// ensures).
    pub fn build(mesh: &TriMesh) -> HoleLinks {
        let n = mesh.num_vertices();
        let faces = &mesh.faces;
        let mut offsets = vec![0u32; n + 1];
        for f in faces {
            for &v in f {
                offsets[v + 1] += 1;
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut corners = vec![0u32; offsets[n] as usize];
        let mut rings = vec![[0u32; 2]; offsets[n] as usize];
        for (fi, f) in faces.iter().enumerate() {
            for k in 0..3 {
                let slot = fill[f[k]] as usize;
                fill[f[k]] += 1;
                corners[slot] = halfedge(fi, k) as u32;
                rings[slot] = [f[(k + 1) % 3] as u32, f[(k + 2) % 3] as u32];
            }
        }
        let mut links = HoleLinks {
            offsets,
            corners,
            rings,
            boundary_halfedge: vec![false; 3 * faces.len()],
            boundary_vertex: vec![false; n],
            non_manifold_edges: Vec::new(),
            inconsistent_edges: Vec::new(),
        };
        links.classify_edges();
        links
    }

    /// The links of `mesh` after [`super::loops::split_pinched_boundary_vertices`] split
    /// the vertices `splits` of the mesh `self` was built from: equal to
    /// [`HoleLinks::build`] on the split mesh, but done in place, touching only the
    /// corners of the split vertices' faces (the runs of corners between them move down
    /// within the same arrays; fresh arrays for a 40k-vertex scan cost more in page faults
    /// than the whole update). Splitting a fan moves both faces of each of its interior
    /// edges and the one face of each boundary edge, so the boundary half-edges stay and
    /// no problem edge appears (hole filling never splits the ends of non-manifold edges).
    pub fn after_splits(mut self, mesh: &TriMesh, splits: &[SplitVertex]) -> HoleLinks {
        let old_n = self.offsets.len() - 1;
        let n = mesh.num_vertices();
        let mut originals: Vec<usize> = splits.iter().map(|s| s.original).collect();
        originals.sort_unstable();
        originals.dedup();
        let mut copies = splits.to_vec();
        copies.sort_unstable_by_key(|s| s.copy);
        // Copies are appended in order, one per new vertex.
        debug_assert!(copies.iter().enumerate().all(|(i, s)| s.copy == old_n + i));
        let corner_vertex = |h: u32| mesh.faces[h as usize / 3][h as usize % 3];
        let ring_of = |h: u32| {
            let (f, k) = (h as usize / 3, h as usize % 3);
            let face = mesh.faces[f];
            [face[(k + 1) % 3] as u32, face[(k + 2) % 3] as u32]
        };
        let keeps = |links: &HoleLinks, from: usize, v: usize| -> Vec<u32> {
            let corners = links.corners_of(from).iter().copied();
            corners.filter(|&h| corner_vertex(h) == v).collect()
        };
        let kept: Vec<Vec<u32>> = originals.iter().map(|&v| keeps(&self, v, v)).collect();
        let moved: Vec<Vec<u32>> = copies
            .iter()
            .map(|s| keeps(&self, s.original, s.copy))
            .collect();
        let mut new_offsets = Vec::with_capacity(n + 1);
        new_offsets.push(0u32);
        let mut next = originals.iter().zip(&kept).peekable();
        for v in 0..old_n {
            let count = match next.peek() {
                Some(&(&o, list)) if o == v => {
                    next.next();
                    list.len()
                }
                _ => self.valence(v),
            };
            new_offsets.push(new_offsets[v] + count as u32);
        }
        for list in &moved {
            new_offsets.push(new_offsets[new_offsets.len() - 1] + list.len() as u32);
        }
        // Move the runs between split vertices down, write the kept corners, then the
        // copies' corners in the space freed at the end (the total is unchanged).
        let (mut write, mut cursor) = (0usize, 0usize);
        for (&v, list) in originals.iter().zip(&kept) {
            let start = self.offsets[v] as usize;
            self.corners.copy_within(cursor..start, write);
            self.rings.copy_within(cursor..start, write);
            write += start - cursor;
            for &h in list {
                self.corners[write] = h;
                self.rings[write] = ring_of(h);
                write += 1;
            }
            cursor = self.offsets[v + 1] as usize;
        }
        let total = self.corners.len();
        self.corners.copy_within(cursor..total, write);
        self.rings.copy_within(cursor..total, write);
        write += total - cursor;
        for &h in moved.iter().flatten() {
            self.corners[write] = h;
            self.rings[write] = ring_of(h);
            write += 1;
        }
        debug_assert_eq!(write, total);
        self.offsets = new_offsets;
        // The other corners of the split vertices' faces name a copy now.
        for &h in kept.iter().chain(&moved).flatten() {
            let f = h as usize / 3;
            for k in 0..3 {
                let e = halfedge(f, k) as u32;
                let w = mesh.faces[f][k];
                let range = self.offsets[w] as usize..self.offsets[w + 1] as usize;
                if let Some(slot) = range.clone().find(|&i| self.corners[i] == e) {
                    self.rings[slot] = ring_of(e);
                }
            }
        }
        self.boundary_vertex.resize(n, false);
        for v in originals.iter().copied().chain(old_n..n) {
            self.boundary_vertex[v] = self.corners_of(v).iter().any(|&h| {
                let (f, k) = (h as usize / 3, h as usize % 3);
                self.boundary_halfedge[h as usize]
                    || self.boundary_halfedge[halfedge(f, (k + 2) % 3)]
            });
        }
        self
    }

    /// One pass over the corners around each vertex `a`: the half-edge `a → b` of a corner
    /// is on the boundary when it is the only one and no corner has `b → a`; the edges
    /// `(a, b)` with `b > a` whose faces are not one each way are recorded as problems.
    fn classify_edges(&mut self) {
        // Every edge (a, b) of a closed simple fan has one face each way: nothing to
        // record. The test is most of the work and independent per vertex; the rest, in
        // vertex order, runs on the few other vertices.
        let n = self.offsets.len() - 1;
        let ring_of =
            |a: usize| &self.rings[self.offsets[a] as usize..self.offsets[a + 1] as usize];
        let simple: Vec<bool> = (0..n)
            .into_par_iter()
            .with_min_len(CLASSIFY_BLOCK)
            .map(|a| closed_simple_fan(ring_of(a)))
            .collect();
        let mut problems: Vec<(usize, usize, usize)> = Vec::new();
        for a in (0..n).filter(|&a| !simple[a]) {
            let range = self.offsets[a] as usize..self.offsets[a + 1] as usize;
            let ring = &self.rings[range.clone()];
            let count = |b: u32, side: usize| ring.iter().filter(|r| r[side] == b).count();
            for (slot, r) in range.clone().zip(ring) {
                let b = r[0];
                let (outgoing, incoming) = (count(b, 0), count(b, 1));
                if outgoing == 1 && incoming == 0 {
                    self.boundary_halfedge[self.corners[slot] as usize] = true;
                    self.boundary_vertex[a] = true;
                    self.boundary_vertex[b as usize] = true;
                }
                if (b as usize) > a && (outgoing > 1 || outgoing + incoming > 2) {
                    problems.push((b as usize, outgoing, incoming));
                }
            }
            // An edge whose faces all run b → a is seen from its incoming side only.
            for r in ring {
                let b = r[1];
                if (b as usize) > a && count(b, 0) == 0 && count(b, 1) > 1 {
                    problems.push((b as usize, 0, count(b, 1)));
                }
            }
            if !problems.is_empty() {
                problems.sort_unstable();
                problems.dedup();
                for &(b, outgoing, incoming) in &problems {
                    match outgoing + incoming {
                        2 => self.inconsistent_edges.push([a, b]),
                        total => self.non_manifold_edges.push(([a, b], total)),
                    }
                }
                problems.clear();
            }
        }
    }

    /// The ends of the non-manifold edges, sorted and without repeats.
    pub fn non_manifold_vertices(&self) -> Vec<usize> {
        crate::mesh::topology::edge_ends(self.non_manifold_edges.iter().map(|&(edge, _)| edge))
    }

    /// Faces around vertex `v`.
    #[inline]
    pub fn faces_of(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        self.corners_of(v).iter().map(|&h| h as usize / 3)
    }

    /// Number of faces around vertex `v`.
    #[inline]
    pub fn valence(&self, v: usize) -> usize {
        (self.offsets[v + 1] - self.offsets[v]) as usize
    }

    /// The half-edges `3f + k` leaving `v`, one per face around it.
    #[inline]
    fn corners_of(&self, v: usize) -> &[u32] {
        &self.corners[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// True for a vertex on a boundary edge.
    #[inline]
    pub fn is_boundary_vertex(&self, v: usize) -> bool {
        self.boundary_vertex[v]
    }

    /// The distinct vertices sharing a face with `v` (its one-ring), unordered.
    pub fn neighbours(&self, mesh: &TriMesh, v: usize) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::with_capacity(8);
        for f in self.faces_of(v) {
            for &w in &mesh.faces[f] {
                if w != v && !out.contains(&w) {
                    out.push(w);
                }
            }
        }
        out
    }

    /// The face holding the boundary half-edge `a → b`, if there is one.
    pub fn boundary_face_of_edge(&self, mesh: &TriMesh, a: usize, b: usize) -> Option<usize> {
        self.corners_of(a)
            .iter()
            .map(|&h| h as usize)
            .find(|&h| self.boundary_halfedge[h] && mesh.faces[h / 3][(h % 3 + 1) % 3] == b)
            .map(|h| h / 3)
    }

    /// The half-edge that follows the boundary half-edge `h` along its loop: rotate around
    /// its end vertex through the faces of its fan to the next boundary half-edge.
    fn next_boundary_halfedge(&self, mesh: &TriMesh, h: usize) -> Option<usize> {
        let (f, k) = (h / 3, h % 3);
        let b = mesh.faces[f][(k + 1) % 3];
        let mut e = halfedge(f, (k + 1) % 3);
        for _ in 0..=self.valence(b) {
            if self.boundary_halfedge[e] {
                return Some(e);
            }
            // e = b → c; its twin c → b lies in the face around b whose corner before b is
            // c, and the half-edge after the twin leaves b again.
            let c = mesh.faces[e / 3][(e % 3 + 1) % 3];
            let range = self.offsets[b] as usize..self.offsets[b + 1] as usize;
            let slot = range.clone().find(|&s| self.rings[s][1] as usize == c)?;
            e = self.corners[slot] as usize;
        }
        None
    }

    /// Boundary loops as ordered vertex cycles, in the order of their first half-edge,
    /// each running in the direction of its half-edges (the mesh on its left); loops
    /// touching at a pinched vertex come out separately. The walk of
    /// [`crate::mesh::Topology::boundary_loops`].
    pub fn boundary_loops(&self, mesh: &TriMesh) -> Vec<Vec<usize>> {
        let mut visited = vec![false; self.boundary_halfedge.len()];
        let mut loops = Vec::new();
        for start in 0..self.boundary_halfedge.len() {
            if visited[start] || !self.boundary_halfedge[start] {
                continue;
            }
            let mut cycle = Vec::new();
            let mut h = start;
            loop {
                visited[h] = true;
                cycle.push(mesh.faces[h / 3][h % 3]);
                match self.next_boundary_halfedge(mesh, h) {
                    Some(e) if e != start && !visited[e] => h = e,
                    _ => break,
                }
            }
            loops.push(cycle);
        }
        loops
    }

    /// The faces around `v` grouped into fans (faces joined through an edge `(v, x)` that
    /// has exactly two faces): for each face of [`HoleLinks::faces_of`], its fan number
    /// (0, 1, …, in order of first appearance).
    pub fn fans_of(&self, mesh: &TriMesh, v: usize) -> Vec<usize> {
        let valence = self.valence(v);
        let mut sets = UnionFind::new(valence);
        let mut by_other: Vec<(usize, usize)> = Vec::with_capacity(2 * valence);
        for (slot, f) in self.faces_of(v).enumerate() {
            for &x in &mesh.faces[f] {
                if x != v {
                    by_other.push((x, slot));
                }
            }
        }
        by_other.sort_unstable();
        for group in by_other.chunk_by(|p, q| p.0 == q.0) {
            if let [(_, s), (_, t)] = group {
                sets.union(*s, *t);
            }
        }
        sets.numbered_sets(0..valence)
    }

    /// Boundary vertices whose faces form more than one fan, ascending. Most boundary
    /// vertices are one open fan, which `one_open_fan` sees from the vertex's ring without
    /// building the fans.
    pub fn pinched_boundary_vertices(&self, mesh: &TriMesh) -> Vec<usize> {
        (0..mesh.num_vertices())
            .filter(|&v| self.boundary_vertex[v])
            .filter(|&v| !one_open_fan(self.ring_of(v)))
            .filter(|&v| self.fans_of(mesh, v).iter().any(|&fan| fan > 0))
            .collect()
    }

    /// `[next, previous]` vertex of each face around `v`, in the order of
    /// [`HoleLinks::faces_of`].
    fn ring_of(&self, v: usize) -> &[[u32; 2]] {
        &self.rings[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// Connected component of each vertex (faces joined through shared vertices), as a
    /// representative vertex; only the grouping is meaningful.
    pub fn vertex_components(&self, mesh: &TriMesh) -> Vec<usize> {
        let mut sets = UnionFind::new(mesh.num_vertices());
        for f in &mesh.faces {
            sets.union(f[0], f[1]);
            sets.union(f[1], f[2]);
        }
        (0..mesh.num_vertices()).map(|v| sets.find(v)).collect()
    }
}

/// Up to this valence [`one_open_fan`] decides; above it the fans are built.
const OPEN_FAN_MAX_VALENCE: usize = 16;

/// True when the faces of a vertex (its `ring`: `[next, previous]` vertex of each face)
/// form one consistently oriented open fan: the next vertices are distinct, the previous
/// ones too, exactly one face's previous vertex is no face's next (the fan's first face),
/// and walking from it to the face whose previous vertex is the current one's next visits
/// every face. Each edge at the vertex then has at most two faces, so
/// [`HoleLinks::fans_of`] finds one fan. False (undecided) above
/// [`OPEN_FAN_MAX_VALENCE`] faces.
fn one_open_fan(ring: &[[u32; 2]]) -> bool {
    let n = ring.len();
    if n == 0 || n > OPEN_FAN_MAX_VALENCE {
        return false;
    }
    let distinct = |side: usize| (1..n).all(|i| (0..i).all(|j| ring[i][side] != ring[j][side]));
    if !distinct(0) || !distinct(1) {
        return false;
    }
    let is_next = |x: u32| ring.iter().any(|r| r[0] == x);
    let mut firsts = (0..n).filter(|&i| !is_next(ring[i][1]));
    let (Some(first), None) = (firsts.next(), firsts.next()) else {
        return false;
    };
    let mut current = first;
    for _ in 1..n {
        let next = ring[current][0];
        match ring.iter().position(|r| r[1] == next) {
            Some(j) => current = j,
            None => return false,
        }
    }
    // n faces visited: the walk cannot come back to a face (previous vertices are
    // distinct, and the first face's is no face's next), so it has seen them all.
    true
}

/// The fast path of [`HoleLinks::classify_edges`]: true when the vertices after `v` in its
/// faces (`ring[_][0]`) are distinct and each is exactly one of the vertices before it
/// (`ring[_][1]`), so that every edge at `v` has one face each way (an interior vertex of
/// a consistently oriented, edge-manifold mesh). Up to valence 8, O(valence²) comparisons
/// on fixed-size arrays, which vectorise (faster than sorting the two lists); above it the
/// two lists are sorted and compared (a high-valence pole stays O(valence log valence)).
fn closed_simple_fan(ring: &[[u32; 2]]) -> bool {
    const SMALL: usize = 8;
    if ring.len() > SMALL {
        let sorted = |side: usize| {
            let mut list: Vec<u32> = ring.iter().map(|r| r[side]).collect();
            list.sort_unstable();
            list
        };
        let after = sorted(0);
        return after == sorted(1) && after.windows(2).all(|w| w[0] < w[1]);
    }
    // Padding that matches no vertex index (nor each other).
    let (mut after, mut before) = ([u32::MAX - 1; SMALL], [u32::MAX; SMALL]);
    for (k, r) in ring.iter().enumerate() {
        after[k] = r[0];
        before[k] = r[1];
    }
    ring.iter().all(|r| {
        let count = |list: &[u32; SMALL]| list.iter().map(|&x| (x == r[0]) as u32).sum::<u32>();
        count(&after) == 1 && count(&before) == 1
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_open_fan_is_told_from_two_fans_a_closed_fan_and_a_fold() {
        // A ring lists [a, b] for each face (v, a, b). Faces (v,1,2), (v,2,3), (v,3,4): one
        // open fan, in any order.
        assert!(one_open_fan(&[[1, 2], [2, 3], [3, 4]]));
        assert!(one_open_fan(&[[3, 4], [1, 2], [2, 3]]));
        // Two open fans at a pinched vertex: (v,1,2), (v,2,3) and (v,5,6).
        assert!(!one_open_fan(&[[1, 2], [2, 3], [5, 6]]));
        // A closed fan (an interior vertex) has no first face.
        assert!(!one_open_fan(&[[1, 2], [2, 3], [3, 1]]));
        // An open fan and a closed one touching at v: one first face, but the walk from
        // it does not reach every face.
        assert!(!one_open_fan(&[[1, 2], [2, 3], [5, 6], [6, 7], [7, 5]]));
        // Two faces with the same next vertex (an inconsistently oriented edge).
        assert!(!one_open_fan(&[[1, 2], [1, 3]]));
    }

    #[test]
    fn the_fast_path_finds_the_same_pinched_vertices_as_the_fans() {
        // Two triangle strips sharing vertex 0 (a bow tie), and an open strip.
        let positions = (0..9)
            .map(|i| crate::Vec3::new(i as f64, (i * i % 5) as f64, (i % 3) as f64))
            .collect();
        let faces = vec![[0, 1, 2], [0, 2, 3], [0, 4, 5], [0, 5, 6], [6, 7, 8]];
        let mesh = TriMesh { positions, faces };
        let links = HoleLinks::build(&mesh);
        let by_fans: Vec<usize> = (0..mesh.num_vertices())
            .filter(|&v| links.boundary_vertex[v])
            .filter(|&v| links.fans_of(&mesh, v).iter().any(|&fan| fan > 0))
            .collect();
        assert_eq!(links.pinched_boundary_vertices(&mesh), by_fans);
        assert_eq!(by_fans, vec![0, 6]);
    }
}
