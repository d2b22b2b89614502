//! Connectivity built once from the faces: undirected edges, half-edges with twins,
//! vertex one-rings and face stars, boundary loops, connected components, manifold and
//! orientation checks, Euler characteristic and genus.
//!
//! Half-edge `h = 3f + k` runs from corner `k` to corner `(k + 1) % 3` of face `f`; its
//! twin is the opposite half-edge of the neighbouring face, or [`NONE`] on a boundary, a
//! non-manifold or an inconsistently oriented edge.

use super::union_find::UnionFind;
use crate::{Error, Result, TriMesh};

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

    /// Build from `(list, item)` pairs given as a count pass and a fill pass.
    fn from_pairs(n: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) -> Self {
        let mut offsets = vec![0usize; n + 1];
        for (v, _) in pairs.clone() {
            offsets[v + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut items = vec![0usize; offsets[n]];
        for (v, x) in pairs {
            items[fill[v]] = x;
            fill[v] += 1;
        }
        Adjacency { offsets, items }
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
    let mut offsets = vec![0usize; n + 1];
    for f in faces {
        for &v in f {
            offsets[v + 1] += 1;
        }
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut corners = vec![0usize; 3 * faces.len()];
    for (f, face) in faces.iter().enumerate() {
        for (k, &v) in face.iter().enumerate() {
            corners[fill[v]] = 3 * f + k;
            fill[v] += 1;
        }
    }
    (offsets, corners)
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
    pub fn build(mesh: &TriMesh) -> Topology {
        let n = mesh.num_vertices();
        let faces = &mesh.faces;
        let nf = faces.len();
        let nh = 3 * nf;

        // Bucket half-edges by their smaller vertex, then group each bucket by the larger.
        let lo_hi = |h: usize| {
            let (a, b) = halfedge_vertices(faces, h);
            if a < b {
                (a, b)
            } else {
                (b, a)
            }
        };
        let buckets = Adjacency::from_pairs(n, (0..nh).map(|h| (lo_hi(h).0, h)));

        let mut edges = Vec::with_capacity(nh / 2 + 1);
        let mut edge_face_count = Vec::with_capacity(nh / 2 + 1);
        let mut halfedge_edge = vec![NONE; nh];
        let mut twin = vec![NONE; nh];
        let mut non_manifold_edges = Vec::new();
        let mut inconsistent_edges = Vec::new();
        let mut corner_sets = UnionFind::new(nh);
        let mut group: Vec<(usize, usize)> = Vec::with_capacity(16);
        for lo in 0..n {
            group.clear();
            group.extend(buckets.of(lo).iter().map(|&h| (lo_hi(h).1, h)));
            group.sort_unstable();
            let mut i = 0;
            while i < group.len() {
                let hi = group[i].0;
                let mut j = i;
                while j < group.len() && group[j].0 == hi {
                    j += 1;
                }
                let e = edges.len();
                edges.push([lo, hi]);
                edge_face_count.push((j - i) as u32);
                for &(_, h) in &group[i..j] {
                    halfedge_edge[h] = e;
                }
                if j - i == 2 {
                    let (h1, h2) = (group[i].1, group[i + 1].1);
                    let (a1, _) = halfedge_vertices(faces, h1);
                    let (a2, _) = halfedge_vertices(faces, h2);
                    if a1 != a2 {
                        twin[h1] = h2;
                        twin[h2] = h1;
                    } else {
                        inconsistent_edges.push(e);
                    }
                    // The corners at both ends of the shared edge belong to the same fan.
                    for v in [lo, hi] {
                        corner_sets.union(corner_of(faces, h1, v), corner_of(faces, h2, v));
                    }
                } else if j - i > 2 {
                    non_manifold_edges.push(e);
                }
                i = j;
            }
        }

        let vertex_faces = Adjacency::from_pairs(
            n,
            (0..nf).flat_map(|f| faces[f].iter().map(move |&v| (v, f))),
        );
        let mut vertex_neighbours = Adjacency::from_pairs(
            n,
            edges
                .iter()
                .flat_map(|&[a, b]| [(a, b), (b, a)].into_iter()),
        );
        for v in 0..n {
            let (s, t) = (
                vertex_neighbours.offsets[v],
                vertex_neighbours.offsets[v + 1],
            );
            vertex_neighbours.items[s..t].sort_unstable();
        }

        // Fans: count distinct corner sets around each vertex.
        let mut pinched_vertices = Vec::new();
        let mut roots: Vec<usize> = Vec::with_capacity(16);
        for v in 0..n {
            roots.clear();
            for &f in vertex_faces.of(v) {
                let k = faces[f].iter().position(|&w| w == v).unwrap_or(0);
                roots.push(corner_sets.find(3 * f + k));
            }
            roots.sort_unstable();
            roots.dedup();
            if roots.len() > 1 {
                pinched_vertices.push(v);
            }
        }

        // Components over referenced vertices.
        let mut vertex_sets = UnionFind::new(n);
        for &[a, b] in &edges {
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

        // Boundary: vertices on boundary edges, components of the boundary-edge graph.
        let mut is_boundary_vertex = vec![false; n];
        let mut boundary_sets = UnionFind::new(n);
        for (e, &[a, b]) in edges.iter().enumerate() {
            if edge_face_count[e] == 1 {
                is_boundary_vertex[a] = true;
                is_boundary_vertex[b] = true;
                boundary_sets.union(a, b);
            }
        }
        let mut length_of_root = vec![0usize; n];
        for (e, &[a, _]) in edges.iter().enumerate() {
            if edge_face_count[e] == 1 {
                length_of_root[boundary_sets.find(a)] += 1;
            }
        }
        let mut boundary_component_lengths: Vec<usize> =
            length_of_root.into_iter().filter(|&l| l > 0).collect();
        boundary_component_lengths.sort_unstable_by(|a, b| b.cmp(a));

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
        let mut problems = Vec::new();
        if let Some(&e) = self.non_manifold_edges.first() {
            let [a, b] = self.edges[e];
            problems.push(format!(
                "{} non-manifold edge(s), first ({a}, {b}) with {} faces",
                self.non_manifold_edges.len(),
                self.edge_face_count[e]
            ));
        }
        if let Some(&v) = self.pinched_vertices.first() {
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
            Err(Error::BadInput(format!(
                "{what} needs a manifold, consistently oriented mesh: {} (vertex indices 0-based)",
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

/// The corner of `v` in the face of half-edge `h`.
fn corner_of(faces: &[[usize; 3]], h: usize, v: usize) -> usize {
    let f = h / 3;
    let k = faces[f].iter().position(|&w| w == v).unwrap_or(h % 3);
    3 * f + k
}
