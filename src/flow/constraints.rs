//! Held (fixed) vertices: which vertices a flow may move.
//!
//! Held vertices are eliminated from the linear system, so their update is exactly zero,
//! and the flows never write their positions at all: they stay bitwise unchanged (not even
//! `x + 0.0`, which would turn −0.0 into +0.0).
//!
//! Always held: boundary vertices of open meshes, vertices no face uses and pinched
//! (bow-tie) vertices, where surface sheets meet at one point: each sheet is faired up to
//! the vertex, which keeps its position (a raw scan has them where holes touch), and the
//! vertices of non-manifold edges (more than two faces; only the denoiser accepts such
//! meshes, the flows refuse them). On top of that
//! a caller may hold a list of vertices ([`Constraints::hold`]), restrict the free vertices
//! to a region ([`Constraints::restrict_to_region`]), or hold rings of vertices next to the
//! boundary ([`Constraints::hold_rings_near_boundary`]).

use crate::mesh::Topology;
use crate::{Error, Result, TriMesh};
use std::path::Path;

/// Which vertices are held, and why (counts for reports).
#[derive(Clone, Debug)]
pub struct Constraints {
    held: Vec<bool>,
    /// Vertices on a boundary edge (always held).
    pub boundary: usize,
    /// Vertices no face uses (always held).
    pub unreferenced: usize,
    /// Pinched vertices that are not on a boundary (always held; pinched boundary
    /// vertices count as boundary vertices).
    pub pinched: usize,
    /// Vertices of non-manifold edges that are neither boundary nor pinched vertices
    /// (always held).
    pub non_manifold: usize,
    /// True once a caller held vertices or chose a region ([`Constraints::hold`],
    /// [`Constraints::restrict_to_region`]): the fairing defaults then run to convergence.
    pub user_constraints: bool,
}

impl Constraints {
    /// The always-held vertices of `mesh`: boundary, unreferenced and pinched vertices and
    /// the vertices of non-manifold edges.
    pub fn new(mesh: &TriMesh, topology: &Topology) -> Self {
        let used = mesh.referenced_vertices();
        let n = mesh.num_vertices();
        let mut held = vec![false; n];
        let (mut boundary, mut unreferenced) = (0, 0);
        for v in 0..n {
            if !used[v] {
                held[v] = true;
                unreferenced += 1;
            } else if topology.is_boundary_vertex.get(v).copied().unwrap_or(false) {
                held[v] = true;
                boundary += 1;
            }
        }
        let mut pinched = 0;
        for &v in &topology.pinched_vertices {
            if v < n && !held[v] {
                held[v] = true;
                pinched += 1;
            }
        }
        let mut non_manifold = 0;
        for v in topology.non_manifold_edge_vertices() {
            if v < n && !held[v] {
                held[v] = true;
                non_manifold += 1;
            }
        }
        Constraints {
            held,
            boundary,
            unreferenced,
            pinched,
            non_manifold,
            user_constraints: false,
        }
    }

    /// No vertex held (for meshes without boundary and unreferenced vertices this equals
    /// [`Constraints::new`]); mostly for tests and for callers that manage holding
    /// themselves.
    pub fn none(num_vertices: usize) -> Self {
        Constraints {
            held: vec![false; num_vertices],
            boundary: 0,
            unreferenced: 0,
            pinched: 0,
            non_manifold: 0,
            user_constraints: false,
        }
    }

    /// Hold the listed vertices. Errors when an index is out of range.
    pub fn hold(&mut self, vertices: &[usize]) -> Result<()> {
        let n = self.held.len();
        if let Some(&v) = vertices.iter().find(|&&v| v >= n) {
            return Err(Error::BadInput(format!(
                "vertex index {v} out of range (the mesh has {n} vertices)"
            )));
        }
        for &v in vertices {
            self.held[v] = true;
        }
        self.user_constraints = true;
        Ok(())
    }

    /// Hold every vertex outside `region` (the region's vertices keep their state: its
    /// boundary vertices stay held). Errors when an index is out of range.
    pub fn restrict_to_region(&mut self, region: &[usize]) -> Result<()> {
        let n = self.held.len();
        if let Some(&v) = region.iter().find(|&&v| v >= n) {
            return Err(Error::BadInput(format!(
                "vertex index {v} out of range (the mesh has {n} vertices)"
            )));
        }
        let mut inside = vec![false; n];
        for &v in region {
            inside[v] = true;
        }
        for (h, &i) in self.held.iter_mut().zip(&inside) {
            if !i {
                *h = true;
            }
        }
        self.user_constraints = true;
        Ok(())
    }

    /// Hold the `rings` rings of vertices next to the boundary (ring 1: the neighbours of
    /// boundary vertices, ring 2 their neighbours, …). Returns how many vertices this newly
    /// held. No effect on closed meshes.
    pub fn hold_rings_near_boundary(&mut self, topology: &Topology, rings: usize) -> usize {
        let n = self.held.len().min(topology.num_vertices);
        let mut front: Vec<usize> = (0..n).filter(|&v| topology.is_boundary_vertex[v]).collect();
        let mut seen: Vec<bool> = (0..n).map(|v| topology.is_boundary_vertex[v]).collect();
        let mut newly = 0;
        for _ in 0..rings {
            let mut next = Vec::new();
            for &v in &front {
                for &w in topology.vertex_neighbours.of(v) {
                    if !seen[w] {
                        seen[w] = true;
                        next.push(w);
                        if !self.held[w] {
                            self.held[w] = true;
                            newly += 1;
                        }
                    }
                }
            }
            if next.is_empty() {
                break;
            }
            front = next;
        }
        newly
    }

    /// True when vertex `v` is held.
    #[inline]
    pub fn is_held(&self, v: usize) -> bool {
        self.held[v]
    }

    /// The held flags, one per vertex.
    pub fn held(&self) -> &[bool] {
        &self.held
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.held.len()
    }

    /// Number of free (movable) vertices.
    pub fn num_free(&self) -> usize {
        self.held.iter().filter(|&&h| !h).count()
    }

    /// Number of held vertices.
    pub fn num_held(&self) -> usize {
        self.held.len() - self.num_free()
    }
}

/// Parse a vertex-index list (DESIGN §6): one 0-based index per line, blank lines and `#`
/// comments (whole-line or trailing) allowed. `source` names the input in messages; an
/// index out of range or a malformed line is an error naming the line.
pub fn parse_vertex_list(text: &str, source: &str, num_vertices: usize) -> Result<Vec<usize>> {
    let mut list = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let v: usize = content.parse().map_err(|_| {
            Error::BadInput(format!(
                "{source}:{}: not a vertex index: {content:?} (expected one 0-based index per line)",
                k + 1
            ))
        })?;
        if v >= num_vertices {
            return Err(Error::BadInput(format!(
                "{source}:{}: vertex index {v} out of range (the mesh has {num_vertices} vertices, 0-based)",
                k + 1
            )));
        }
        list.push(v);
    }
    Ok(list)
}

/// Read and parse a vertex-index file (see [`parse_vertex_list`]).
pub fn read_vertex_list(path: &Path, num_vertices: usize) -> Result<Vec<usize>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(path, format!("cannot read vertex list: {e}")))?;
    parse_vertex_list(&text, &path.display().to_string(), num_vertices)
}
