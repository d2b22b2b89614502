//! Connectivity built once from the faces: undirected edges, half-edges with twins,
//! vertex one-rings and face stars, boundary loops, connected components, manifold and
//! orientation checks, Euler characteristic and genus.
//!
//! Half-edge `h = 3f + k` runs from corner `k` to corner `(k + 1) % 3` of face `f`; its
//! twin is the opposite half-edge of the neighbouring face, or [`NONE`] on a boundary, a
//! non-manifold or an inconsistently oriented edge.

use super::concat;
use super::union_find::UnionFind;
use crate::{Error, Result, TriMesh};
use rayon::prelude::*;

/// Marks a missing half-edge, edge or component.
pub const NONE: usize = usize::MAX;

/// Compressed lists, one per vertex (offsets into one flat array).
#[derive(Clone, Debug, Default)]
pub struct Adjacency {
    offsets: Vec<usize>,
    items: Vec<usize>,
}

impl Adjacency {
    /// The list of vertex `v`.
    #[inline]
    pub fn of(&self, v: usize) -> &[usize] {
        &self.items[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Number of lists.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when there are no lists.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Next half-edge in the same face.
#[inline]
pub fn next_halfedge(h: usize) -> usize {
    3 * (h / 3) + (h % 3 + 1) % 3
}

/// Previous half-edge in the same face.
#[inline]
pub fn prev_halfedge(h: usize) -> usize {
    3 * (h / 3) + (h % 3 + 2) % 3
}

/// Corners `3f + k` around each vertex as CSR: corner list of vertex `v` is
/// `corners[offsets[v]..offsets[v + 1]]` (a counting sort, no topology needed).
pub fn vertex_corners(n: usize, faces: &[[usize; 3]]) -> (Vec<usize>, Vec<usize>) {
    corner_lists(n, faces)
}

/// The index types the vertex → corner lists are built with: `usize` for
/// [`vertex_corners`], `u32` for [`VertexStars`].
trait CornerIndex: Copy {
    /// `i` as this type (the caller checks that it fits).
    fn from_index(i: usize) -> Self;
    /// This index as a `usize`.
    fn index(self) -> usize;
}

impl CornerIndex for usize {
    #[inline]
    fn from_index(i: usize) -> Self {
        i
    }
    #[inline]
    fn index(self) -> usize {
        self
    }
}

impl CornerIndex for u32 {
    #[inline]
    fn from_index(i: usize) -> Self {
        i as u32
    }
    #[inline]
    fn index(self) -> usize {
        self as usize
    }
}

/// The counting sort behind [`vertex_corners`] and [`VertexStars`], with offsets and
/// corners of type `I` (every corner index `3f + k` must fit it).
fn corner_lists<I: CornerIndex>(n: usize, faces: &[[usize; 3]]) -> (Vec<I>, Vec<I>) {
    let zero = I::from_index(0);
    let mut offsets = vec![zero; n + 1];
    for f in faces {
        for &v in f {
            offsets[v + 1] = I::from_index(offsets[v + 1].index() + 1);
        }
    }
    for i in 0..n {
        offsets[i + 1] = I::from_index(offsets[i + 1].index() + offsets[i].index());
    }
    let mut fill = offsets.clone();
    let mut corners = vec![zero; 3 * faces.len()];
    for (f, face) in faces.iter().enumerate() {
        for (k, &v) in face.iter().enumerate() {
            let slot = fill[v].index();
            corners[slot] = I::from_index(3 * f + k);
            fill[v] = I::from_index(slot + 1);
        }
    }
    (offsets, corners)
}

/// The corners `3f + k` around each vertex, as [`vertex_corners`] gives them, with 32-bit
/// offsets and corners: 12 bytes a face and 4 a vertex instead of 24 and 8, for the
/// energies that keep them for a whole run (two of them at once in a default run: 2.6M
/// vertices, about 150 MB less at the peak).
#[derive(Clone, Debug, Default)]
pub struct VertexStars {
    offsets: Vec<u32>,
    corners: Vec<u32>,
}

impl VertexStars {
    /// The stars of vertices `0..n` of `faces` (every index below `n`). Errors when the
    /// corners do not fit 32 bits (1,431,655,765 faces or more).
    pub fn build(n: usize, faces: &[[usize; 3]]) -> Result<Self> {
        if u32::try_from(3 * faces.len()).is_err() {
            return Err(Error::BadInput(format!(
                "{} faces: more than the {} the energies index with 32 bits",
                faces.len(),
                u32::MAX / 3
            )));
        }
        let (offsets, corners) = corner_lists(n, faces);
        Ok(VertexStars { offsets, corners })
    }

    /// The corners around vertex `v`, in face order.
    #[inline]
    pub fn of(&self, v: usize) -> &[u32] {
        &self.corners[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// Whether vertex `v` is a corner of some face.
    #[inline]
    pub fn is_used(&self, v: usize) -> bool {
        self.offsets[v + 1] > self.offsets[v]
    }
}

/// `faces` with 32-bit vertex indices (12 bytes a face instead of 24), for the energies
/// that keep a copy of the connectivity for a whole run. Errors when an index does not fit.
pub fn compact_faces(faces: &[[usize; 3]]) -> Result<Vec<[u32; 3]>> {
    faces
        .iter()
        .map(|f| {
            let narrow = |v: usize| u32::try_from(v);
            match (narrow(f[0]), narrow(f[1]), narrow(f[2])) {
                (Ok(a), Ok(b), Ok(c)) => Ok([a, b, c]),
                _ => Err(Error::BadInput(format!(
                    "vertex index {} above the {} the energies index with 32 bits",
                    f.iter().max().copied().unwrap_or(0),
                    u32::MAX
                ))),
            }
        })
        .collect()
}

/// The vertices of `edges`, sorted and without repeats.
pub fn edge_ends(edges: impl Iterator<Item = [usize; 2]>) -> Vec<usize> {
    let mut ends: Vec<usize> = edges.flatten().collect();
    ends.sort_unstable();
    ends.dedup();
    ends
}

/// Start and end vertex of half-edge `h`.
#[inline]
pub fn halfedge_vertices(faces: &[[usize; 3]], h: usize) -> (usize, usize) {
    let f = faces[h / 3];
    (f[h % 3], f[(h % 3 + 1) % 3])
}

/// Connectivity of a triangle mesh. Built once by [`Topology::build`]; it does not depend
/// on the positions.
#[derive(Clone, Debug)]
pub struct Topology {
    /// Number of vertices of the mesh (unreferenced ones included).
    pub num_vertices: usize,
    /// Number of faces.
    pub num_faces: usize,
    /// Undirected edges `[a, b]` with `a < b`.
    pub edges: Vec<[usize; 2]>,
    /// Number of faces using each edge (1 = boundary, 2 = interior, more = non-manifold).
    pub edge_face_count: Vec<u32>,
    /// Edge of each half-edge.
    pub halfedge_edge: Vec<usize>,
    /// Twin of each half-edge, or [`NONE`].
    pub twin: Vec<usize>,
    /// Vertex neighbours of each vertex (its one-ring), sorted.
    pub vertex_neighbours: Adjacency,
    /// Faces around each vertex.
    pub vertex_faces: Adjacency,
    /// True for vertices on a boundary edge.
    pub is_boundary_vertex: Vec<bool>,
    /// Edges with more than two faces.
    pub non_manifold_edges: Vec<usize>,
    /// Interior edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: Vec<usize>,
    /// Vertices whose faces form more than one fan (bow-ties).
    pub pinched_vertices: Vec<usize>,
    /// Connected component of each vertex (faces joined through shared vertices), or
    /// [`NONE`] for a vertex no face uses.
    pub vertex_component: Vec<usize>,
    /// Number of connected components.
    pub num_components: usize,
    /// Number of vertices used by at least one face.
    pub num_referenced_vertices: usize,
    /// Edge count of each connected component of the boundary-edge graph, largest first.
    pub boundary_component_lengths: Vec<usize>,
}

impl Topology {
    /// Build the connectivity of `mesh`. Face indices must be in range (the readers and
    /// [`crate::mesh::validate::validate`] guarantee it).
    ///
    /// Each vertex's star (its corners) is scanned on its own, blocks of vertices on the
    /// rayon pool: the half-edges at a vertex grouped by their other end give its one-ring,
    /// the edges it is the smaller end of, and its fans; the edges come out in `(a, b)`
    /// order as a whole-mesh sort would give them.
    pub fn build(mesh: &TriMesh) -> Topology {
        let n = mesh.num_vertices();
        let faces = &mesh.faces;
        let nf = faces.len();
        let (corner_offsets, corners) = vertex_corners(n, faces);
        let blocks: Vec<StarBlock> = (0..n.div_ceil(STAR_BLOCK))
            .into_par_iter()
            .map(|b| {
                let vertices = b * STAR_BLOCK..((b + 1) * STAR_BLOCK).min(n);
                StarBlock::scan(faces, &corner_offsets, &corners, vertices)
            })
            .collect();
        let stars = StarBlock::join(blocks, n);
        let (halfedge_edge, twin) = halfedge_edges_and_twins(faces, &stars);
        let vertex_faces = Adjacency {
            items: corners.par_iter().map(|&c| c / 3).collect(),
            offsets: corner_offsets,
        };
        let StarsJoined {
            edges,
            edge_face_count,
            neighbours: vertex_neighbours,
            non_manifold_edges,
            inconsistent_edges,
            pinched_vertices,
            ..
        } = stars;
        let (vertex_component, num_components, num_referenced_vertices) =
            components(n, &edges, &vertex_faces);
        let (is_boundary_vertex, boundary_component_lengths) =
            boundary(n, &edges, &edge_face_count);
        Topology {
            num_vertices: n,
            num_faces: nf,
            edges,
            edge_face_count,
            halfedge_edge,
            twin,
            vertex_neighbours,
            vertex_faces,
            is_boundary_vertex,
            non_manifold_edges,
            inconsistent_edges,
            pinched_vertices,
            vertex_component,
            num_components,
            num_referenced_vertices,
            boundary_component_lengths,
        }
    }

    /// Number of boundary edges (edges with exactly one face).
    pub fn num_boundary_edges(&self) -> usize {
        self.edge_face_count.iter().filter(|&&c| c == 1).count()
    }

    /// Number of boundary loops: connected components of the boundary-edge graph (two holes
    /// touching at a pinched vertex count once; see [`Topology::boundary_loops`] for loops
    /// split at such vertices).
    pub fn num_boundary_loops(&self) -> usize {
        self.boundary_component_lengths.len()
    }

    /// True when no edge is a boundary edge.
    pub fn is_closed(&self) -> bool {
        self.edge_face_count.iter().all(|&c| c != 1)
    }

    /// True when every edge has at most two faces and every vertex a single fan.
    pub fn is_manifold(&self) -> bool {
        self.non_manifold_edges.is_empty() && self.pinched_vertices.is_empty()
    }

    /// True when every interior edge is traversed in opposite directions by its two faces.
    pub fn is_consistently_oriented(&self) -> bool {
        self.inconsistent_edges.is_empty()
    }

    /// Euler characteristic χ = V − E + F over referenced vertices.
    pub fn euler_characteristic(&self) -> i64 {
        self.num_referenced_vertices as i64 - self.edges.len() as i64 + self.num_faces as i64
    }

    /// Euler characteristic of each component.
    pub fn component_euler_characteristics(&self, mesh: &TriMesh) -> Vec<i64> {
        let mut chi = vec![0i64; self.num_components];
        for &c in &self.vertex_component {
            if c != NONE {
                chi[c] += 1;
            }
        }
        for &[a, _] in &self.edges {
            chi[self.vertex_component[a]] -= 1;
        }
        for f in &mesh.faces {
            chi[self.vertex_component[f[0]]] += 1;
        }
        chi
    }

    /// Genus of each component, for a closed, manifold, consistently oriented mesh
    /// (`None` otherwise): g = (2 − χ)/2.
    pub fn component_genera(&self, mesh: &TriMesh) -> Option<Vec<i64>> {
        if !(self.is_closed() && self.is_manifold() && self.is_consistently_oriented()) {
            return None;
        }
        Some(
            self.component_euler_characteristics(mesh)
                .into_iter()
                .map(|chi| (2 - chi) / 2)
                .collect(),
        )
    }

    /// Total genus (sum over components) of a closed, manifold, consistently oriented mesh.
    pub fn genus(&self, mesh: &TriMesh) -> Option<i64> {
        self.component_genera(mesh).map(|g| g.iter().sum())
    }

    /// An error naming the first offending elements unless the mesh is edge- and
    /// vertex-manifold and consistently oriented. `what` names the operation that needs it.
    pub fn require_manifold(&self, what: &str) -> Result<()> {
        self.require_manifold_checks(what, true, true)
    }

    /// [`Topology::require_manifold`] without the vertex condition: pinched vertices are
    /// allowed (the fairing and the denoiser hold them, [`crate::flow::Constraints::new`]),
    /// non-manifold edges and inconsistent orientation are not.
    pub fn require_manifold_edges(&self, what: &str) -> Result<()> {
        self.require_manifold_checks(what, true, false)
    }

    /// An error naming the first inconsistently oriented edge, if any: the one condition
    /// of the denoiser, which holds the vertices of non-manifold edges and pinched vertices
    /// ([`crate::flow::Constraints::new`]) but needs face normals that agree across edges.
    pub fn require_consistent_orientation(&self, what: &str) -> Result<()> {
        self.require_manifold_checks(what, false, false)
    }

    /// The vertices of the non-manifold edges (edges with more than two faces), sorted and
    /// without repeats.
    pub fn non_manifold_edge_vertices(&self) -> Vec<usize> {
        edge_ends(self.non_manifold_edges.iter().map(|&e| self.edges[e]))
    }

    fn require_manifold_checks(&self, what: &str, edges: bool, vertices: bool) -> Result<()> {
        let mut problems = Vec::new();
        if let Some(&e) = self.non_manifold_edges.first().filter(|_| edges) {
            let [a, b] = self.edges[e];
            problems.push(format!(
                "{} non-manifold edge(s), first ({a}, {b}) with {} faces",
                self.non_manifold_edges.len(),
                self.edge_face_count[e]
            ));
        }
        if let Some(&v) = self.pinched_vertices.first().filter(|_| vertices) {
            problems.push(format!(
                "{} pinched vertex(es), first vertex {v}",
                self.pinched_vertices.len()
            ));
        }
        if let Some(&e) = self.inconsistent_edges.first() {
            let [a, b] = self.edges[e];
            problems.push(format!(
                "{} inconsistently oriented edge(s), first ({a}, {b}) (`fair convert IN -o OUT \
                 --repair` reorients the faces)",
                self.inconsistent_edges.len()
            ));
        }
        if problems.is_empty() {
            Ok(())
        } else {
            let needs = if edges {
                "a manifold, consistently oriented mesh"
            } else {
                "a consistently oriented mesh"
            };
            Err(Error::BadInput(format!(
                "{what} needs {needs}: {} (vertex indices 0-based)",
                problems.join("; ")
            )))
        }
    }

    /// Boundary loops as ordered vertex cycles, walking each boundary half-edge to the next
    /// one in the same fan, so loops touching at a pinched vertex come out separately.
    /// Each loop runs in the direction of its half-edges (the mesh lies to its left).
    /// Meaningful for manifold-edge, consistently oriented meshes; on others the walk stops
    /// where a loop cannot be continued.
    pub fn boundary_loops(&self, mesh: &TriMesh) -> Vec<Vec<usize>> {
        let faces = &mesh.faces;
        let is_boundary_halfedge =
            |h: usize| self.twin[h] == NONE && self.edge_face_count[self.halfedge_edge[h]] == 1;
        let mut visited = vec![false; self.twin.len()];
        let mut loops = Vec::new();
        for start in 0..self.twin.len() {
            if visited[start] || !is_boundary_halfedge(start) {
                continue;
            }
            let mut cycle = Vec::new();
            let mut h = start;
            loop {
                visited[h] = true;
                cycle.push(halfedge_vertices(faces, h).0);
                // Rotate around the end vertex to the next boundary half-edge of this fan.
                let mut e = next_halfedge(h);
                let mut guard = 0;
                while self.twin[e] != NONE && guard <= self.twin.len() {
                    e = next_halfedge(self.twin[e]);
                    guard += 1;
                }
                if e == start || visited[e] || !is_boundary_halfedge(e) {
                    break;
                }
                h = e;
            }
            loops.push(cycle);
        }
        loops
    }
}

/// Vertices per block of [`StarBlock::scan`].
const STAR_BLOCK: usize = 1 << 12;

/// What the stars of a block of vertices give: their one-rings, the edges they are the
/// smaller end of (in `(a, b)` order), and their problems.
#[derive(Default)]
struct StarBlock {
    /// One-ring sizes and the rings (sorted), vertex after vertex.
    ring_sizes: Vec<usize>,
    rings: Vec<usize>,
    /// Edges starting at each vertex (those whose smaller end it is).
    edges_from: Vec<usize>,
    edges: Vec<[usize; 2]>,
    edge_face_count: Vec<u32>,
    /// Per edge: its two half-edges when it is interior and consistently oriented (twins),
    /// [`NONE`] otherwise.
    twins: Vec<[usize; 2]>,
    /// Edges (indices into this block's) with more than two faces, and interior edges
    /// traversed twice in the same direction.
    non_manifold: Vec<usize>,
    inconsistent: Vec<usize>,
    /// Vertices whose faces form more than one fan.
    pinched: Vec<usize>,
}

/// The blocks joined: per-edge data for the whole mesh.
struct StarsJoined {
    edges: Vec<[usize; 2]>,
    edge_face_count: Vec<u32>,
    twins: Vec<[usize; 2]>,
    /// `edge_start[a]..edge_start[a + 1]`: the edges whose smaller end is `a`.
    edge_start: Vec<usize>,
    neighbours: Adjacency,
    non_manifold_edges: Vec<usize>,
    inconsistent_edges: Vec<usize>,
    pinched_vertices: Vec<usize>,
}

impl StarBlock {
    /// Scan the stars of `vertices` (corners from [`vertex_corners`]).
    fn scan(
        faces: &[[usize; 3]],
        corner_offsets: &[usize],
        corners: &[usize],
        vertices: std::ops::Range<usize>,
    ) -> StarBlock {
        let mut block = StarBlock::default();
        // (other end, half-edge, corner of the vertex in the star): both half-edges of
        // each corner's face that touch the vertex.
        let mut incident: Vec<(usize, usize, usize)> = Vec::with_capacity(32);
        let mut fans = UnionFind::new(0);
        for v in vertices {
            let star = &corners[corner_offsets[v]..corner_offsets[v + 1]];
            incident.clear();
            for (local, &c) in star.iter().enumerate() {
                let (f, k) = (c / 3, c % 3);
                incident.push((faces[f][(k + 1) % 3], c, local));
                incident.push((faces[f][(k + 2) % 3], 3 * f + (k + 2) % 3, local));
            }
            incident.sort_unstable();
            fans.reset(star.len());
            block.scan_groups(faces, v, &incident, &mut fans);
            if fans.count_sets() > 1 {
                block.pinched.push(v);
            }
        }
        block
    }

    /// The edges of vertex `v` from its `incident` half-edges sorted by other end: one-ring,
    /// edges to larger vertices, and the unions of the fans (`fans`: a union–find over the
    /// star's corners) across edges with exactly two faces.
    fn scan_groups(
        &mut self,
        faces: &[[usize; 3]],
        v: usize,
        incident: &[(usize, usize, usize)],
        fans: &mut UnionFind,
    ) {
        let (ring_start, edges_start) = (self.rings.len(), self.edges.len());
        for group in incident.chunk_by(|a, b| a.0 == b.0) {
            let w = group[0].0;
            self.rings.push(w);
            if group.len() == 2 {
                fans.union(group[0].2, group[1].2);
            }
            if w < v {
                continue;
            }
            let e = self.edges.len();
            self.edges.push([v, w]);
            self.edge_face_count.push(group.len() as u32);
            let mut twins = [NONE; 2];
            if group.len() == 2 {
                let (h1, h2) = (group[0].1, group[1].1);
                if halfedge_vertices(faces, h1).0 != halfedge_vertices(faces, h2).0 {
                    twins = [h1, h2];
                } else {
                    self.inconsistent.push(e);
                }
            } else if group.len() > 2 {
                self.non_manifold.push(e);
            }
            self.twins.push(twins);
        }
        self.ring_sizes.push(self.rings.len() - ring_start);
        self.edges_from.push(self.edges.len() - edges_start);
    }

    /// Concatenate the blocks (in vertex order) of a mesh of `n` vertices; the large
    /// arrays are copied on the rayon pool.
    fn join(blocks: Vec<StarBlock>, n: usize) -> StarsJoined {
        let mut out = StarsJoined {
            edges: Vec::new(),
            edge_face_count: Vec::new(),
            twins: Vec::new(),
            edge_start: running_sum(n, blocks.iter().map(|b| &b.edges_from)),
            neighbours: Adjacency {
                offsets: running_sum(n, blocks.iter().map(|b| &b.ring_sizes)),
                items: Vec::new(),
            },
            non_manifold_edges: Vec::new(),
            inconsistent_edges: Vec::new(),
            pinched_vertices: Vec::new(),
        };
        let mut base = 0;
        for block in &blocks {
            out.non_manifold_edges
                .extend(block.non_manifold.iter().map(|e| e + base));
            out.inconsistent_edges
                .extend(block.inconsistent.iter().map(|e| e + base));
            out.pinched_vertices.extend(&block.pinched);
            base += block.edges.len();
        }
        let ((edges, edge_face_count), (twins, rings)) = rayon::join(
            || {
                rayon::join(
                    || concat(blocks.iter().map(|b| &b.edges[..])),
                    || concat(blocks.iter().map(|b| &b.edge_face_count[..])),
                )
            },
            || {
                rayon::join(
                    || concat(blocks.iter().map(|b| &b.twins[..])),
                    || concat(blocks.iter().map(|b| &b.rings[..])),
                )
            },
        );
        (out.edges, out.edge_face_count, out.twins) = (edges, edge_face_count, twins);
        out.neighbours.items = rings;
        out
    }
}

/// `0` and the running sums of `counts` (`n` in all).
fn running_sum<'a>(n: usize, counts: impl Iterator<Item = &'a Vec<usize>>) -> Vec<usize> {
    let mut out = Vec::with_capacity(n + 1);
    let mut sum = 0;
    out.push(0);
    for &c in counts.flatten() {
        sum += c;
        out.push(sum);
    }
    out
}

/// The edge of every half-edge (found among the edges of its smaller end) and its twin.
fn halfedge_edges_and_twins(faces: &[[usize; 3]], stars: &StarsJoined) -> (Vec<usize>, Vec<usize>) {
    (0..3 * faces.len())
        .into_par_iter()
        .map(|h| {
            let (a, b) = halfedge_vertices(faces, h);
            let (lo, hi) = (a.min(b), a.max(b));
            let from = stars.edge_start[lo];
            let own = &stars.edges[from..stars.edge_start[lo + 1]];
            let e = from + own.partition_point(|edge| edge[1] < hi);
            let [t1, t2] = stars.twins[e];
            let twin = match h {
                _ if h == t1 => t2,
                _ if h == t2 => t1,
                _ => NONE,
            };
            (e, twin)
        })
        .unzip()
}

/// Connected components over the referenced vertices (joined by edges), numbered in
/// vertex order: each vertex's component ([`NONE`] if unreferenced), their number, and the
/// number of referenced vertices.
fn components(
    n: usize,
    edges: &[[usize; 2]],
    vertex_faces: &Adjacency,
) -> (Vec<usize>, usize, usize) {
    let mut vertex_sets = UnionFind::new(n);
    for &[a, b] in edges {
        vertex_sets.union(a, b);
    }
    let mut vertex_component = vec![NONE; n];
    let mut component_of_root = vec![NONE; n];
    let mut num_components = 0;
    let mut num_referenced_vertices = 0;
    for (v, component) in vertex_component.iter_mut().enumerate() {
        if vertex_faces.of(v).is_empty() {
            continue;
        }
        num_referenced_vertices += 1;
        let r = vertex_sets.find(v);
        if component_of_root[r] == NONE {
            component_of_root[r] = num_components;
            num_components += 1;
        }
        *component = component_of_root[r];
    }
    (vertex_component, num_components, num_referenced_vertices)
}

/// Boundary vertices (on an edge with one face) and the edge counts of the components of
/// the boundary-edge graph, largest first.
fn boundary(n: usize, edges: &[[usize; 2]], edge_face_count: &[u32]) -> (Vec<bool>, Vec<usize>) {
    let mut is_boundary_vertex = vec![false; n];
    let mut boundary_sets = UnionFind::new(n);
    let mut boundary_edges = Vec::new();
    for (e, &[a, b]) in edges.iter().enumerate() {
        if edge_face_count[e] == 1 {
            is_boundary_vertex[a] = true;
            is_boundary_vertex[b] = true;
            boundary_sets.union(a, b);
            boundary_edges.push(a);
        }
    }
    let mut length_of_root = vec![0usize; n];
    for a in boundary_edges {
        length_of_root[boundary_sets.find(a)] += 1;
    }
    let mut lengths: Vec<usize> = length_of_root.into_iter().filter(|&l| l > 0).collect();
    lengths.sort_unstable_by(|a, b| b.cmp(a));
    (is_boundary_vertex, lengths)
}
