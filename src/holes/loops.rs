//! Which holes to fill: boundary loops from the half-edge structure, the selection rules
//! (all, at most `max_hole_edges` edges, keep the largest boundary of each component), and
//! pinched boundary vertices (split or refused).

use super::links::HoleLinks;
use crate::mesh::union_find::UnionFind;
use crate::{Error, TriMesh};
use std::collections::HashMap;

/// What to do with a pinched (bow-tie) vertex on a boundary, where two holes touch or one
/// hole touches itself: fill each hole on its own (splitting the vertex where separate
/// sheets of surface meet there, which filling would leave as two closed fans meeting at a
/// point), or refuse.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PinchedPolicy {
    /// Fill each hole through a pinched vertex on its own, and split the vertex where the
    /// filled holes would leave it pinched ([`split_pinched_boundary_vertices`]): where two
    /// holes of one surface touch at a vertex nothing is split, and the vertex becomes
    /// manifold once both are filled; where separate sheets touch at it, the first sheet
    /// keeps the vertex, each further sheet gets a copy (same position) appended to the
    /// vertex list, and that sheet's faces are renumbered to it. Existing vertices keep
    /// their positions and order.
    #[default]
    Split,
    /// Refuse the mesh with an error naming the pinched vertices.
    Refuse,
}

/// A vertex split by [`split_pinched_boundary_vertices`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitVertex {
    /// The pinched vertex (it keeps its first fan).
    pub original: usize,
    /// The appended copy that took over one further fan.
    pub copy: usize,
}

/// Why a boundary loop was left open.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SkipReason {
    /// More edges than `max_hole_edges`.
    TooLarge {
        /// The limit that was exceeded.
        max_hole_edges: usize,
    },
    /// The largest boundary of its component, kept open on request.
    LargestBoundaryKept,
    /// The walk along the boundary did not close (next to a non-manifold edge, where a
    /// loop's walk breaks into pieces; inconsistent orientation the pipeline refuses first).
    OpenWalk,
    /// The loop passes through a vertex of a non-manifold edge (more than two faces), where
    /// the sheets' fans, and so the patch's side, are ambiguous.
    NonManifoldEdge {
        /// The loop's first such vertex.
        vertex: usize,
    },
}

impl std::fmt::Display for SkipReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SkipReason::TooLarge { max_hole_edges } => {
                write!(f, "more than {max_hole_edges} edges (--max-hole-edges)")
            }
            SkipReason::LargestBoundaryKept => write!(
                f,
                "largest boundary of its component, kept open (--keep-largest-boundary)"
            ),
            SkipReason::OpenWalk => write!(
                f,
                "the boundary walk did not close (it runs into a non-manifold edge, such as a \
                 dangling triangle's)"
            ),
            SkipReason::NonManifoldEdge { vertex } => write!(
                f,
                "the loop passes through vertex {vertex} of a non-manifold edge (more than two \
                 faces), where the patch's side is ambiguous"
            ),
        }
    }
}

/// One boundary loop and whether it is to be filled.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundaryLoop {
    /// Vertices in the direction of the boundary half-edges: the mesh lies to the left,
    /// so the patch runs the other way.
    pub vertices: Vec<usize>,
    /// Connected component the loop belongs to (a representative vertex; `usize::MAX`
    /// unless [`LoopSelection::keep_largest_boundary`] asked for components).
    pub component: usize,
    /// `None` when the loop is to be filled, otherwise why not.
    pub skip: Option<SkipReason>,
}

/// Selection rules.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopSelection {
    /// Fill only loops with at most this many edges.
    pub max_hole_edges: Option<usize>,
    /// Leave the largest boundary loop of each connected component open (the outer border
    /// of a scanned disc). Ties go to the loop found first.
    pub keep_largest_boundary: bool,
}

/// A clear error for a mesh with pinched boundary vertices (the policy
/// [`PinchedPolicy::Refuse`]).
pub fn pinched_error(pinched: &[usize]) -> Error {
    let shown: Vec<String> = pinched.iter().take(8).map(|v| v.to_string()).collect();
    Error::BadInput(format!(
        "hole filling: {} pinched boundary vertex(es) where holes touch at a single vertex \
         (0-based: {}{}), refused on request. The default policy fills each hole on its own \
         and splits the vertex where separate sheets meet there",
        pinched.len(),
        shown.join(", "),
        if pinched.len() > shown.len() {
            ", …"
        } else {
            ""
        }
    ))
}

/// Split pinched boundary vertices where filling the holes would leave them pinched (see
/// [`PinchedPolicy::Split`]). `links` must be the connectivity of `mesh`; it is stale
/// afterwards when anything was split. Returns the copies made.
///
/// A pinched vertex's faces form several fans with gaps between them. Each hole through
/// the vertex ([`simple_cycles`] of the boundary walks) arrives along one fan's boundary
/// edge and leaves along another's, and its patch joins the two fans. The fans a
/// vertex's holes join form one disk once they are filled, and keep one vertex: where two
/// holes of one surface touch at a vertex, both holes join the vertex's two fans and
/// nothing is split. Fans no hole joins are separate sheets touching at the vertex (two
/// closed surfaces sharing it, each with its own hole there): each further sheet gets a
/// copy of the vertex.
pub fn split_pinched_boundary_vertices(mesh: &mut TriMesh, links: &HoleLinks) -> Vec<SplitVertex> {
    let pinched = links.pinched_boundary_vertices(mesh);
    if pinched.is_empty() {
        return Vec::new();
    }
    // Where the holes pass each pinched vertex: its neighbours before and after it.
    let slot: HashMap<usize, usize> = pinched.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut passes: Vec<Vec<(usize, usize)>> = vec![Vec::new(); pinched.len()];
    for hole in links
        .boundary_loops(mesh)
        .iter()
        .flat_map(|w| simple_cycles(w))
    {
        let k = hole.len();
        for (i, v) in hole.iter().enumerate() {
            if let Some(&p) = slot.get(v) {
                passes[p].push((hole[(i + k - 1) % k], hole[(i + 1) % k]));
            }
        }
    }
    // Every sheet of every vertex is found before any face is renumbered: the boundary
    // half-edges are looked up by their vertices.
    let sheets: Vec<(usize, Vec<usize>)> = pinched
        .iter()
        .zip(&passes)
        .map(|(&v, passes)| (v, sheets_at(mesh, links, v, passes)))
        .collect();
    let mut splits = Vec::new();
    for (v, sheet_of_face) in sheets {
        let sheets = sheet_of_face.iter().max().map_or(0, |&m| m + 1);
        let mut copy_of_sheet = vec![v; sheets];
        for copy in copy_of_sheet.iter_mut().skip(1) {
            mesh.positions.push(mesh.positions[v]);
            *copy = mesh.positions.len() - 1;
            splits.push(SplitVertex {
                original: v,
                copy: *copy,
            });
        }
        let faces: Vec<usize> = links.faces_of(v).collect();
        for (&f, &sheet) in faces.iter().zip(&sheet_of_face) {
            let target = copy_of_sheet[sheet];
            if target != v {
                for w in mesh.faces[f].iter_mut() {
                    if *w == v {
                        *w = target;
                    }
                }
            }
        }
    }
    splits
}

/// For each face of [`HoleLinks::faces_of`] `v`, its sheet (0, 1, …, in order of first
/// appearance): its fan ([`HoleLinks::fans_of`]) together with the fans the holes through
/// `v` join to it. `passes` are the (previous, next) vertices of the holes where they pass
/// `v`.
fn sheets_at(mesh: &TriMesh, links: &HoleLinks, v: usize, passes: &[(usize, usize)]) -> Vec<usize> {
    let fan = links.fans_of(mesh, v);
    let faces: Vec<usize> = links.faces_of(v).collect();
    let fans = fan.iter().max().map_or(0, |&m| m + 1);
    let fan_of_face = |f: usize| faces.iter().position(|&g| g == f).map(|i| fan[i]);
    let mut sets = UnionFind::new(fans);
    for &(prev, next) in passes {
        let arrives = links
            .boundary_face_of_edge(mesh, prev, v)
            .and_then(fan_of_face);
        let leaves = links
            .boundary_face_of_edge(mesh, v, next)
            .and_then(fan_of_face);
        if let (Some(a), Some(b)) = (arrives, leaves) {
            sets.union(a, b);
        }
    }
    sets.numbered_sets(fan.iter().copied())
}

/// A closed walk cut into simple cycles at the vertices it passes more than once: a
/// boundary walk through a pinched vertex where two holes touch passes it twice (the walk
/// keeps to one fan there), and each of its simple cycles is one of the holes. A walk
/// that passes no vertex twice comes back whole. Each cycle keeps the walk's order, and
/// consecutive vertices of a cycle (closing pair included) are consecutive in the walk.
pub fn simple_cycles(walk: &[usize]) -> Vec<Vec<usize>> {
    let mut cycles = Vec::new();
    let mut stack: Vec<usize> = Vec::with_capacity(walk.len());
    let mut position: HashMap<usize, usize> = HashMap::with_capacity(walk.len());
    for &v in walk {
        match position.get(&v) {
            Some(&i) => {
                // The walk is back at v: what it walked since is a cycle from v.
                let cycle: Vec<usize> = stack.drain(i..).collect();
                for w in &cycle[1..] {
                    position.remove(w);
                }
                cycles.push(cycle);
                stack.push(v);
            }
            None => {
                position.insert(v, stack.len());
                stack.push(v);
            }
        }
    }
    if !stack.is_empty() {
        cycles.push(stack);
    }
    cycles
}

/// True when the consecutive vertices of `cycle` (closing edge included) are boundary
/// half-edges of `mesh`.
fn loop_closes(mesh: &TriMesh, links: &HoleLinks, cycle: &[usize]) -> bool {
    if cycle.len() < 3 {
        return false;
    }
    let k = cycle.len();
    (0..k).all(|i| {
        links
            .boundary_face_of_edge(mesh, cycle[i], cycle[(i + 1) % k])
            .is_some()
    })
}

/// All boundary loops of `mesh` (see [`HoleLinks::boundary_loops`]) with the selection
/// applied: each comes back with `skip` set when it is to be left open.
pub fn select_loops(
    mesh: &TriMesh,
    links: &HoleLinks,
    selection: &LoopSelection,
) -> Vec<BoundaryLoop> {
    // Components are only needed to find each one's largest boundary.
    let components = selection
        .keep_largest_boundary
        .then(|| links.vertex_components(mesh));
    let non_manifold = links.non_manifold_vertices();
    let mut loops: Vec<BoundaryLoop> = links
        .boundary_loops(mesh)
        .iter()
        .flat_map(|walk| simple_cycles(walk))
        .map(|vertices| {
            let component = match (&components, vertices.first()) {
                (Some(c), Some(&v)) => c[v],
                _ => usize::MAX,
            };
            let on_non_manifold = vertices
                .iter()
                .find(|v| non_manifold.binary_search(v).is_ok());
            let skip = if let Some(&vertex) = on_non_manifold {
                Some(SkipReason::NonManifoldEdge { vertex })
            } else if loop_closes(mesh, links, &vertices) {
                None
            } else {
                Some(SkipReason::OpenWalk)
            };
            BoundaryLoop {
                vertices,
                component,
                skip,
            }
        })
        .collect();
    if selection.keep_largest_boundary {
        let mut largest: HashMap<usize, usize> = HashMap::new();
        for (i, l) in loops.iter().enumerate() {
            let best = largest.entry(l.component).or_insert(i);
            if l.vertices.len() > loops[*best].vertices.len() {
                *best = i;
            }
        }
        for &i in largest.values() {
            if loops[i].skip.is_none() {
                loops[i].skip = Some(SkipReason::LargestBoundaryKept);
            }
        }
    }
    if let Some(max) = selection.max_hole_edges {
        for l in &mut loops {
            if l.skip.is_none() && l.vertices.len() > max {
                l.skip = Some(SkipReason::TooLarge {
                    max_hole_edges: max,
                });
            }
        }
    }
    loops
}

#[cfg(test)]
mod tests {
    use super::simple_cycles;

    #[test]
    fn a_walk_is_cut_into_simple_cycles_at_repeated_vertices() {
        assert_eq!(simple_cycles(&[1, 2, 3, 4]), vec![vec![1, 2, 3, 4]]);
        // A figure eight through 0: two loops, each from 0.
        assert_eq!(
            simple_cycles(&[0, 1, 2, 0, 3, 4]),
            vec![vec![0, 1, 2], vec![0, 3, 4]]
        );
        // The repeated vertex need not be the first; a vertex the first cycle took (7) is
        // free again for the rest of the walk.
        assert_eq!(
            simple_cycles(&[5, 6, 7, 8, 6, 9, 7, 10]),
            vec![vec![6, 7, 8], vec![5, 6, 9, 7, 10]]
        );
        // Every edge of the walk (closing one included) is an edge of exactly one cycle.
        let walk = [5, 6, 7, 8, 6, 9, 7, 10];
        let edges = |c: &[usize]| -> Vec<(usize, usize)> {
            (0..c.len()).map(|i| (c[i], c[(i + 1) % c.len()])).collect()
        };
        let mut from_cycles: Vec<_> = simple_cycles(&walk).iter().flat_map(|c| edges(c)).collect();
        let mut from_walk = edges(&walk);
        from_cycles.sort_unstable();
        from_walk.sort_unstable();
        assert_eq!(from_cycles, from_walk);
    }
}
