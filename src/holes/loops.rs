//! Which holes to fill: boundary loops from the half-edge structure, the selection rules
//! (all, at most `max_hole_edges` edges, keep the largest boundary of each component), and
//! pinched boundary vertices (split or refused).

use super::links::HoleLinks;
use crate::{Error, TriMesh};
use std::collections::HashMap;

/// What to do with a pinched (bow-tie) vertex on a boundary, where two holes touch or one
/// hole touches itself. Filling such holes as they are would leave the vertex pinched
/// (two closed fans meeting at a point), so it has to be split first or refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PinchedPolicy {
    /// Split every pinched boundary vertex into one vertex per face fan: the first fan
    /// keeps the vertex, each further fan gets a copy (same position) appended to the
    /// vertex list, and that fan's faces are renumbered to it. Existing vertices keep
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
         (0-based: {}{}); filling them as they are would leave the mesh non-manifold. Split \
         them (the default policy) or repair the mesh",
        pinched.len(),
        shown.join(", "),
        if pinched.len() > shown.len() {
            ", …"
        } else {
            ""
        }
    ))
}

/// Split each pinched boundary vertex into one vertex per face fan (see
/// [`PinchedPolicy::Split`]). `links` must be the connectivity of `mesh`; it is stale
/// afterwards when anything was split. Returns the copies made.
pub fn split_pinched_boundary_vertices(mesh: &mut TriMesh, links: &HoleLinks) -> Vec<SplitVertex> {
    let mut splits = Vec::new();
    for v in links.pinched_boundary_vertices(mesh) {
        let fan = links.fans_of(mesh, v);
        let fans = fan.iter().max().map_or(0, |&m| m + 1);
        let mut copy_of_fan = vec![v; fans];
        for copy in copy_of_fan.iter_mut().skip(1) {
            mesh.positions.push(mesh.positions[v]);
            *copy = mesh.positions.len() - 1;
            splits.push(SplitVertex {
                original: v,
                copy: *copy,
            });
        }
        let faces: Vec<usize> = links.faces_of(v).collect();
        for (&f, &fan) in faces.iter().zip(&fan) {
            let target = copy_of_fan[fan];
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
        .into_iter()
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
