//! The hole-filling pipeline: [`fill_holes`].

use super::continuation::{fit_around_loop, Continuation};
use super::fair_patch::{
    cotan_willmore_energy, fair_free_vertices_unmeasured, polyharmonic_fair, HoleFairing,
    LocalSubmesh, PatchFlowOptions, PolyharmonicOperator,
};
use super::links::HoleLinks;
use super::loops::{
    pinched_error, select_loops, split_pinched_boundary_vertices, LoopSelection, PinchedPolicy,
    SplitVertex,
};
use super::refine::{FastMap, Patch, PatchMesh, RefineOptions, LOOKAHEAD_MAX_FACES, SLIVER_DEG};
use super::triangulate::{
    encloses_no_area, triangulate_loop, LoopConstraints, LoopGeometry, TriangulationOptions,
};
use crate::flow::{Interrupt, StopReason};
use crate::mesh::distance::PointToMesh;
use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Options of [`fill_holes`].
#[derive(Clone, Debug, PartialEq)]
pub struct FillOptions {
    /// Fill only holes with at most this many boundary edges (`None`: all).
    pub max_hole_edges: Option<usize>,
    /// Leave the largest boundary loop of each connected component open.
    pub keep_largest_boundary: bool,
    /// Pinched boundary vertices: split (default) or refuse.
    pub pinched: PinchedPolicy,
    /// How the patch is faired (default: the linear triharmonic solve, the most accurate
    /// and fastest on the real-mesh benchmark `examples/holes_real.rs`; see docs/holes.md).
    pub fairing: HoleFairing,
    /// The operator of the triharmonic solve (default [`PolyharmonicOperator::ROBUST`]).
    pub triharmonic_operator: PolyharmonicOperator,
    /// Where the final triharmonic solve assembles its S and M: each new vertex of the
    /// refined, first-faired patch is moved this fraction of the way to its closest point
    /// on the loop's triangulation without new vertices (0: on the patch as it is; 1: on
    /// that flat triangulation, as CGAL's fairing of its flat refined patch does). The
    /// solve's weights then carry less of the first solve's bulge or sag. Default 0.5, the
    /// best of 0, 0.3, 0.5, 0.7 and 1 on 432 held-out cut holes (docs/holes.md, fifteenth
    /// round). Graded holes (the large ones, [`RefineOptions::grade_above_vertices`]) keep
    /// the patch's own geometry: their middle lies many edge lengths off the flat
    /// triangulation, and the level-7 sphere cap was 4.5e-2 off instead of 7.2e-3. In
    /// [0, 1]; [`fill_holes`] refuses other values.
    pub operator_flattening: f64,
    /// After the triharmonic solve, project the new vertices onto the implicit
    /// continuation of the surrounding surface ([`super::continuation`]: a cubic radial
    /// basis function with a quadratic part, fitted to up to three rings around the loop
    /// and their normals), for loops of at most
    /// [`super::continuation::CONTINUATION_MAX_LOOP`] vertices; a projection that fails,
    /// folds a face, raises the patch's energy or leaves a smaller angle below 20° than
    /// the linear fill leaves the linear fill. Default true: on
    /// 144 cut holes 0.67× CGAL's summed RMS distance against 0.82× without (docs/holes.md,
    /// eighteenth round), adding 0–48 % to the fill time (nineteenth round). Other
    /// fairings never get it (the Willmore flow's minimiser is the truth on spheres and
    /// tori).
    pub implicit_continuation: bool,
    /// Refine the patch to the surrounding edge length (default true); without it the
    /// patch is the bare triangulation of the loop.
    pub refine: bool,
    /// Refinement parameters.
    pub refine_options: RefineOptions,
    /// Triangulation parameters.
    pub triangulation: TriangulationOptions,
    /// Stop rules of the Willmore flow on the patch.
    pub flow: PatchFlowOptions,
    /// Rings of held mesh faces around the loop in the local submesh (at least 1: the
    /// cotan energy of a loop vertex needs its full one-ring; raised to what the fairing
    /// needs, [`HoleFairing::rings_needed`]).
    pub held_rings: usize,
    /// Angle-improving edge flips on the faired patch (vertices stay put).
    pub post_flips: bool,
    /// After the flips, tangential smoothing of the new vertices of triangles below 20°
    /// at a corner the loop does not force, kept when it raises the smallest angle
    /// ([`PatchMesh::smooth_slivers`]).
    pub smooth_slivers: bool,
    /// Fill holes in parallel (rayon).
    pub parallel: bool,
    /// Wall-clock limit from the start of [`fill_holes`]: holes not started by then are
    /// left open (skipped, with the reason), a patch being faired keeps its last accepted
    /// step.
    pub time_limit: Option<Duration>,
    /// A stop request from another thread (e.g. Ctrl-C), honoured like the time limit.
    pub interrupt: Option<Interrupt>,
}

impl Default for FillOptions {
    fn default() -> Self {
        FillOptions {
            max_hole_edges: None,
            keep_largest_boundary: false,
            pinched: PinchedPolicy::Split,
            fairing: HoleFairing::Triharmonic,
            triharmonic_operator: PolyharmonicOperator::ROBUST,
            operator_flattening: 0.5,
            implicit_continuation: true,
            refine: true,
            refine_options: RefineOptions::default(),
            triangulation: TriangulationOptions::default(),
            flow: PatchFlowOptions::default(),
            held_rings: 2,
            post_flips: true,
            smooth_slivers: true,
            parallel: true,
            time_limit: None,
            interrupt: None,
        }
    }
}

/// What happened to one hole.
#[derive(Clone, Debug, PartialEq)]
pub enum HoleStatus {
    /// Triangulated, refined and faired.
    Filled,
    /// Triangulated and refined, but the fairing failed; the patch was kept as it was
    /// before the failing step.
    FilledUnfaired(String),
    /// Left open on purpose (selection rules).
    Skipped(String),
    /// Could not be filled (no valid triangulation); the mesh is unchanged there.
    Failed(String),
}

impl HoleStatus {
    /// True when a patch was added.
    pub fn is_filled(&self) -> bool {
        matches!(self, HoleStatus::Filled | HoleStatus::FilledUnfaired(_))
    }

    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            HoleStatus::Filled => "filled",
            HoleStatus::FilledUnfaired(_) => "filled_unfaired",
            HoleStatus::Skipped(_) => "skipped",
            HoleStatus::Failed(_) => "failed",
        }
    }

    /// The reason, if any.
    pub fn reason(&self) -> Option<&str> {
        match self {
            HoleStatus::Filled => None,
            HoleStatus::FilledUnfaired(r) | HoleStatus::Skipped(r) | HoleStatus::Failed(r) => {
                Some(r)
            }
        }
    }
}

/// Report on one hole.
#[derive(Clone, Debug, PartialEq)]
pub struct HoleReport {
    /// Edges (= vertices) of the boundary loop.
    pub loop_length: usize,
    /// The loop's vertices (mesh indices, mesh on the left).
    pub loop_vertices: Vec<usize>,
    /// What happened.
    pub status: HoleStatus,
    /// Vertices added.
    pub new_vertices: usize,
    /// Faces added.
    pub new_faces: usize,
    /// Cotan Willmore energy (over the loop and new vertices) of the refined patch before
    /// fairing.
    pub energy_before: Option<f64>,
    /// The same energy after fairing.
    pub energy_after: Option<f64>,
    /// Steps of the Willmore flow (0 for the linear fairings).
    pub fairing_steps: usize,
    /// The fairing used for this hole (the one asked for, unless it fell back).
    pub fairing: HoleFairing,
    /// Why the fairing fell back, if it did.
    pub fairing_note: Option<String>,
    /// Smallest angle of the patch's triangles, degrees.
    pub min_angle_deg: Option<f64>,
    /// Wall-clock time spent on this hole.
    pub seconds: f64,
    /// Set when the time limit or an interrupt left this hole open (not started) or stopped
    /// its fairing at the last accepted step.
    pub stopped: Option<StopReason>,
}

/// Report of [`fill_holes`].
#[derive(Clone, Debug, PartialEq)]
pub struct FillReport {
    /// Boundary loops found (after splitting pinched vertices).
    pub holes_found: usize,
    /// Holes a patch was added to.
    pub holes_filled: usize,
    /// One entry per boundary loop, in the order found.
    pub holes: Vec<HoleReport>,
    /// Pinched boundary vertices split before filling (copies appended).
    pub split_vertices: Vec<SplitVertex>,
    /// The fairing used.
    pub fairing: HoleFairing,
    /// Total wall-clock time.
    pub seconds: f64,
    /// Set when the time limit or an interrupt cut the filling short (holes left open,
    /// or a patch whose fairing stopped at its last accepted step).
    pub stop_reason: Option<StopReason>,
}

impl FillReport {
    /// The report as JSON: `holes_found`, `holes_filled`, `fairing`, `split_vertices`,
    /// `seconds`, `stop_reason` (`null`, `time_limit` or `interrupted`), and `holes` with one object per loop (`loop_length`, `status`, `reason`,
    /// `new_vertices`, `new_faces`, `energy_before`, `energy_after`, `fairing_steps`,
    /// `fairing`, `fairing_note`, `min_angle_deg`, `seconds`, `stopped`).
    pub fn to_json(&self) -> serde_json::Value {
        let num = |x: Option<f64>| x.filter(|v| v.is_finite());
        serde_json::json!({
            "holes_found": self.holes_found,
            "holes_filled": self.holes_filled,
            "fairing": self.fairing.name(),
            "split_vertices": self.split_vertices.len(),
            "seconds": self.seconds,
            "stop_reason": self.stop_reason.map(|r| r.as_str()),
            "holes": self.holes.iter().map(|h| serde_json::json!({
                "loop_length": h.loop_length,
                "status": h.status.name(),
                "reason": h.status.reason(),
                "new_vertices": h.new_vertices,
                "new_faces": h.new_faces,
                "energy_before": num(h.energy_before),
                "energy_after": num(h.energy_after),
                "fairing_steps": h.fairing_steps,
                "fairing": h.fairing.name(),
                "fairing_note": h.fairing_note,
                "min_angle_deg": num(h.min_angle_deg),
                "seconds": h.seconds,
                "stopped": h.stopped.map(|r| r.as_str()),
            })).collect::<Vec<_>>(),
        })
    }
}

/// Why a hole whose loop encloses no area ([`encloses_no_area`]) is left open.
pub const ZERO_AREA_LOOP_REASON: &str = "the loop encloses no area (a slit whose two sides \
     coincide, or collinear vertices): there is no surface to fill; a slit closes by welding \
     its duplicate vertices (--repair)";

/// Fill the holes of `mesh` (see the [module documentation](super)).
///
/// The mesh must be consistently oriented (otherwise [`Error::BadInput`] names the
/// offending edges); loops through a vertex of a non-manifold edge are left open with the
/// reason ([`super::loops::SkipReason::NonManifoldEdge`]), the other holes are filled;
/// pinched boundary vertices are split or refused per [`FillOptions::pinched`]. Existing vertices keep their positions bitwise and
/// their order; new vertices (and copies of split vertices) are appended, new faces are
/// appended after the existing ones. A hole that cannot be filled is reported and left
/// open; the call fails only on unusable input.
pub fn fill_holes(mesh: &mut TriMesh, options: &FillOptions) -> Result<FillReport> {
    let start = Instant::now();
    if !(0.0..=1.0).contains(&options.operator_flattening) {
        return Err(Error::BadInput(format!(
            "hole filling: the operator flattening must be in [0, 1], not {}",
            options.operator_flattening
        )));
    }
    crate::mesh::validate::check(mesh, "hole filling")?;
    let mut links = HoleLinks::build(mesh);
    require_consistent_orientation(&links)?;
    // The ends of non-manifold edges are not split: their loops are left open
    // (`SkipReason::NonManifoldEdge`), and the split assumes manifold edges around it.
    let mut pinched = links.pinched_boundary_vertices(mesh);
    let non_manifold = links.non_manifold_vertices();
    pinched.retain(|v| non_manifold.binary_search(v).is_err());
    let mut split_vertices = Vec::new();
    if !pinched.is_empty() {
        match options.pinched {
            PinchedPolicy::Refuse => return Err(pinched_error(&pinched)),
            PinchedPolicy::Split => {
                split_vertices = split_pinched_boundary_vertices(mesh, &links);
                links = links.after_splits(mesh, &split_vertices);
            }
        }
    }
    let selection = LoopSelection {
        max_hole_edges: options.max_hole_edges,
        keep_largest_boundary: options.keep_largest_boundary,
    };
    let loops = select_loops(mesh, &links, &selection);
    let mut options = options.clone();
    options.flow.deadline = options.time_limit.and_then(|l| start.checked_add(l));
    options.flow.interrupt = options.interrupt.clone();
    let options = &options;
    let work = |l: &super::loops::BoundaryLoop| -> (HoleReport, Option<Patch>) {
        let t0 = Instant::now();
        let mut report = HoleReport {
            loop_length: l.vertices.len(),
            loop_vertices: l.vertices.clone(),
            status: HoleStatus::Filled,
            new_vertices: 0,
            new_faces: 0,
            energy_before: None,
            energy_after: None,
            fairing_steps: 0,
            fairing: options.fairing,
            fairing_note: None,
            min_angle_deg: None,
            seconds: 0.0,
            stopped: None,
        };
        if let Some(reason) = &l.skip {
            report.status = HoleStatus::Skipped(reason.to_string());
            return (report, None);
        }
        if let Some(stop) = options.flow.halt() {
            report.status = HoleStatus::Skipped(format!("{}: {}", stop_note(stop), NOT_STARTED));
            report.stopped = Some(stop);
            return (report, None);
        }
        let points: Vec<Vec3> = l.vertices.iter().map(|&v| mesh.positions[v]).collect();
        if encloses_no_area(&points) {
            report.status = HoleStatus::Skipped(ZERO_AREA_LOOP_REASON.to_string());
            report.seconds = t0.elapsed().as_secs_f64();
            return (report, None);
        }
        let patch = fill_one(mesh, &links, &l.vertices, options, &mut report);
        report.seconds = t0.elapsed().as_secs_f64();
        (report, patch)
    };
    let results: Vec<(HoleReport, Option<Patch>)> = if options.parallel {
        longest_first(&loops, work)
    } else {
        loops.iter().map(work).collect()
    };
    // Grow the mesh once to its final size rather than doubling per patch.
    let patches = results.iter().filter_map(|(_, p)| p.as_ref());
    let (new_vertices, new_faces) = patches.fold((0, 0), |(v, f), p| {
        (v + p.new_positions.len(), f + p.faces.len())
    });
    mesh.positions.reserve_exact(new_vertices);
    mesh.faces.reserve_exact(new_faces);
    let mut holes = Vec::with_capacity(results.len());
    for (report, patch) in results {
        if let Some(patch) = patch {
            append_patch(mesh, &report.loop_vertices, &patch);
        }
        holes.push(report);
    }
    // An interrupt outranks the time limit.
    let stop_reason = holes
        .iter()
        .filter_map(|h| h.stopped)
        .max_by_key(|r| *r == StopReason::Interrupted);
    Ok(FillReport {
        holes_found: holes.len(),
        holes_filled: holes.iter().filter(|h| h.status.is_filled()).count(),
        holes,
        split_vertices,
        fairing: options.fairing,
        seconds: start.elapsed().as_secs_f64(),
        stop_reason,
    })
}

/// The note a stop leaves on a hole (its reason, or its fairing note).
fn stop_note(reason: StopReason) -> &'static str {
    match reason {
        StopReason::Interrupted => "interrupted",
        _ => "time limit reached",
    }
}

/// Why a hole not started before the stop is open.
const NOT_STARTED: &str = "the hole was left open";

fn require_consistent_orientation(links: &HoleLinks) -> Result<()> {
    match links.inconsistent_edges.first() {
        None => Ok(()),
        Some(&[a, b]) => Err(Error::BadInput(format!(
            "hole filling needs a consistently oriented mesh: {} inconsistently oriented \
             edge(s), first ({a}, {b}) (`fair convert IN -o OUT --repair` reorients the \
             faces) (vertex indices 0-based)",
            links.inconsistent_edges.len()
        ))),
    }
}

/// Append one hole's patch: new vertices after the existing ones, faces mapped to mesh
/// indices.
fn append_patch(mesh: &mut TriMesh, loop_vertices: &[usize], patch: &Patch) {
    let base = mesh.positions.len();
    let k = patch.num_loop_vertices;
    mesh.positions.extend_from_slice(&patch.new_positions);
    mesh.faces.extend(patch.faces.iter().map(|f| {
        f.map(|p| {
            if p < k {
                loop_vertices[p]
            } else {
                base + p - k
            }
        })
    }));
}

/// Everything one hole needs from the mesh, gathered from the loop's neighbourhood.
struct LoopContext {
    points: Vec<Vec3>,
    edge_face_normals: Vec<Option<Vec3>>,
    vertex_normals: Vec<Vec3>,
    sizing: Vec<f64>,
    constraints: LoopConstraints,
}

fn loop_context(mesh: &TriMesh, links: &HoleLinks, lp: &[usize], size_factor: f64) -> LoopContext {
    let k = lp.len();
    let local: FastMap<usize, usize> = lp.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut constraints = LoopConstraints::none();
    let mut vertex_normals = Vec::with_capacity(k);
    let mut sizing = Vec::with_capacity(k);
    for (i, &a) in lp.iter().enumerate() {
        let nb = links.neighbours(mesh, a);
        for b in &nb {
            if let Some(&j) = local.get(b) {
                constraints.add_edge(i, j);
            }
        }
        let mut n = Vec3::zeros();
        for f in links.faces_of(a) {
            let face = mesh.faces[f];
            let [p, q, r] = mesh.triangle(f);
            n += (q - p).cross(&(r - p));
            if let (Some(&x), Some(&y), Some(&z)) = (
                local.get(&face[0]),
                local.get(&face[1]),
                local.get(&face[2]),
            ) {
                constraints.add_face(x, y, z);
            }
        }
        vertex_normals.push(n.try_normalize(0.0).unwrap_or(Vec3::zeros()));
        let mean = nb
            .iter()
            .map(|&b| (mesh.positions[b] - mesh.positions[a]).norm())
            .sum::<f64>()
            / nb.len().max(1) as f64;
        let (prev, next) = (lp[(i + k - 1) % k], lp[(i + 1) % k]);
        let (lp_len, ln_len) = (
            (mesh.positions[prev] - mesh.positions[a]).norm(),
            (mesh.positions[next] - mesh.positions[a]).norm(),
        );
        // Graded from the loop: a short loop edge gets small triangles next to it instead
        // of a sliver (docs/holes.md: the minimum of the two was too abrupt).
        sizing.push((size_factor * mean).min(0.5 * (lp_len + ln_len)));
    }
    let edge_face_normals = (0..k)
        .map(|i| {
            links
                .boundary_face_of_edge(mesh, lp[i], lp[(i + 1) % k])
                .map(|f| mesh.face_normal(f))
                .filter(|n| n.norm_squared() > 0.0)
        })
        .collect();
    LoopContext {
        points: lp.iter().map(|&v| mesh.positions[v]).collect(),
        edge_face_normals,
        vertex_normals,
        sizing,
        constraints,
    }
}

/// `W_cot = ¼ Σ |(S X)_i|² / m_i` over the loop and new vertices of `patch`, the same sum
/// as [`cotan_willmore_energy`] on a one-ring submesh, accumulated face by face: each loop
/// vertex takes the terms of its mesh faces, every patch face gives to its three corners
/// (no submesh, no matrix assembly).
fn patch_energy(mesh: &TriMesh, links: &HoleLinks, lp: &[usize], patch: &Patch) -> f64 {
    let k = patch.num_loop_vertices;
    let mut laplace = vec![Vec3::zeros(); k + patch.new_positions.len()];
    let mut mass = vec![0.0; laplace.len()];
    for (i, &a) in lp.iter().enumerate() {
        for f in links.faces_of(a) {
            let face = mesh.faces[f];
            let c = face.iter().position(|&v| v == a).unwrap_or(0);
            let corners = [face[c], face[(c + 1) % 3], face[(c + 2) % 3]];
            let [p, q, r] = corners.map(|v| mesh.positions[v]);
            add_corner_terms(&p, &q, &r, &mut laplace[i], &mut mass[i]);
        }
    }
    let pos = |v: usize| patch_point_of(mesh, lp, patch, v);
    for f in &patch.faces {
        for c in 0..3 {
            let corners = [f[c], f[(c + 1) % 3], f[(c + 2) % 3]];
            let [p, q, r] = corners.map(pos);
            add_corner_terms(&p, &q, &r, &mut laplace[f[c]], &mut mass[f[c]]);
        }
    }
    laplace
        .iter()
        .zip(&mass)
        .filter(|(_, &m)| m > 0.0)
        .map(|(y, &m)| 0.25 * y.norm_squared() / m)
        .sum()
}

/// Add the terms of triangle (p, q, r) at its corner p: `w_pq (p − q) + w_pr (p − r)` to
/// `laplace` (the half cotangents of the opposite angles, nothing for a zero-area
/// triangle, as [`crate::operators::cotan_stiffness`]) and a third of its area to `mass`.
fn add_corner_terms(p: &Vec3, q: &Vec3, r: &Vec3, laplace: &mut Vec3, mass: &mut f64) {
    let cross = (q - p).cross(&(r - p)).norm();
    *mass += 0.5 * cross / 3.0;
    let longest = (q - p)
        .norm_squared()
        .max((r - q).norm_squared())
        .max((p - r).norm_squared());
    if cross <= crate::mesh::validate::ZERO_AREA_RELATIVE * longest {
        return;
    }
    let w = crate::operators::cotan::half_cotangents(p, q, r);
    // w[2] (angle at r) belongs to edge (p, q), w[1] (angle at q) to edge (p, r).
    *laplace += (p - q) * w[2] + (p - r) * w[1];
}

/// Position of patch vertex `v` of the loop `lp`: a loop vertex (read from the mesh) or a
/// new one.
fn patch_point_of(mesh: &TriMesh, lp: &[usize], patch: &Patch, v: usize) -> Vec3 {
    let k = patch.num_loop_vertices;
    if v < k {
        mesh.positions[lp[v]]
    } else {
        patch.new_positions[v - k]
    }
}

/// Patch faces of zero area in the sense of [`crate::mesh::validate::is_zero_area`].
fn patch_zero_area_faces(points: &[Vec3], patch: &Patch) -> usize {
    let pos = |p: usize| patch.point(points, p);
    let positions: Vec<Vec3> = (0..patch.num_loop_vertices + patch.new_positions.len())
        .map(pos)
        .collect();
    let sub = TriMesh::new(positions, patch.faces.clone());
    (0..sub.num_faces())
        .filter(|&f| crate::mesh::validate::is_zero_area(&sub, f))
        .count()
}

/// Sweeps of [`PatchMesh::smooth_slivers`] after the post-fairing flips.
const SLIVER_SWEEPS: usize = 8;

/// Angle-improving flips on the faired patch, then (if `smooth_slivers`) tangential
/// smoothing of the vertices of triangles still below 20°, kept only when it raises the
/// smallest angle. The flips leave the vertices where the fairing put them; the smoothing
/// moves a few of them within their tangent planes (a refit of the flipped connectivity
/// was tried and brought slivers back).
fn flip_faired_patch(pm: &mut PatchMesh, patch: &Patch, smooth_slivers: bool) -> Patch {
    pm.set_new_positions(&patch.new_positions);
    let flipped = pm.relax() > 0;
    let smoothed = smooth_slivers && pm.smooth_slivers(SLIVER_SWEEPS);
    if !flipped && !smoothed {
        return patch.clone();
    }
    pm.to_patch()
}

/// `work` on every loop in parallel, the results in loop order. Each loop is its own task
/// and the longest start first (the loop length stands for the cost: the dynamic program
/// is cubic in it), so that the few large holes of a scan run on different threads from
/// the start instead of queueing in the same half of the list, and the small ones fill
/// the gaps (longest-processing-time-first scheduling).
fn longest_first<T, F>(loops: &[super::loops::BoundaryLoop], work: F) -> Vec<T>
where
    T: Send,
    F: Fn(&super::loops::BoundaryLoop) -> T + Sync,
{
    let mut order: Vec<usize> = (0..loops.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(loops[i].vertices.len()));
    let mut done: Vec<(usize, T)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&i| (i, work(&loops[i])))
        .collect();
    done.sort_unstable_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, t)| t).collect()
}

/// New vertices a uniform refinement of the triangulation `faces` of the loop `points` to
/// the loop's mean target size would add: its area over that of an equilateral triangle
/// of that size.
fn uniform_vertex_estimate(faces: &[[usize; 3]], points: &[Vec3], sizing: &[f64]) -> f64 {
    let area: f64 = faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| points[v]);
            0.5 * (b - a).cross(&(c - a)).norm()
        })
        .sum();
    let mean = sizing.iter().sum::<f64>() / sizing.len().max(1) as f64;
    if mean > 0.0 {
        area / (0.433 * mean * mean)
    } else {
        0.0
    }
}

/// Triangulate, refine and fair one hole; `None` when it cannot be filled (the report
/// says why).
fn fill_one(
    mesh: &TriMesh,
    links: &HoleLinks,
    lp: &[usize],
    options: &FillOptions,
    report: &mut HoleReport,
) -> Option<Patch> {
    let ctx = loop_context(mesh, links, lp, options.refine_options.size_factor);
    let geometry = LoopGeometry {
        points: &ctx.points,
        edge_face_normals: &ctx.edge_face_normals,
        vertex_normals: &ctx.vertex_normals,
    };
    let faces = match triangulate_loop(&geometry, &ctx.constraints, &options.triangulation) {
        Ok(f) => f,
        Err(e) => {
            report.status = HoleStatus::Failed(e);
            return None;
        }
    };
    let triangulation = PointToMesh::new(&ctx.points, &faces);
    let continuation = (options.implicit_continuation
        && options.fairing == HoleFairing::Triharmonic)
        .then(|| fit_around_loop(mesh, links, lp))
        .flatten();
    let hole = Hole {
        mesh,
        links,
        lp,
        points: &ctx.points,
        triangulation: &triangulation,
        continuation: continuation.as_ref(),
    };
    let mut pm = PatchMesh::new(&ctx.points, &ctx.sizing, &faces, ctx.constraints.clone());
    let rings = options
        .held_rings
        .max(1)
        .max(options.fairing.rings_needed(options.flow.start_order));
    let mut patch = refine_patch(&hole, options, &ctx, &faces, &mut pm, rings, report);
    fair_with_classical_fallback(&hole, options, &mut pm, &mut patch, rings, report);
    if fairing_broke_down(&ctx.points, &patch, report) {
        patch = triangulation_only(&ctx, &faces);
        report.energy_after = Some(patch_energy(mesh, links, lp, &patch));
        report.fairing_note = Some(ESCAPED_NOTE.to_string());
    }
    if options.smooth_slivers {
        if let Some(coarse) = coarse_if_better(&ctx, &faces, &triangulation, &patch) {
            patch = coarse;
            report.energy_after = Some(patch_energy(mesh, links, lp, &patch));
        }
        let fan = fan_if_better(&hole, options, &ctx, &faces, &patch, rings, report);
        if let Some((fan, fan_report)) = fan {
            (patch, *report) = (fan, fan_report);
        }
    }
    describe_patch(report, &ctx.points, &patch);
    Some(patch)
}

/// The report's note when [`fairing_broke_down`] replaced a patch by the loop's
/// triangulation.
const ESCAPED_NOTE: &str = "the fairing broke down (a nearly degenerate loop, such as a crack \
    far narrower than its edges): the loop's triangulation is kept";

/// How many times its energy before fairing a faired patch may reach, plus 4π (a round
/// sphere's Willmore energy, so that a flat hole's zero does not count), before
/// [`fairing_broke_down`] calls it broken. Fills of real holes stay near their energy before
/// (bunny-scan-bun000's 107-edge loop: 116 → 126); the fairing of a crack a ten-millionth of
/// its edges wide raises it 2,000 times.
const BREAKDOWN_ENERGY_FACTOR: f64 = 10.0;

/// Whether the fairing of `patch` broke down: a new vertex is not finite or far outside the
/// loop ([`escapes_the_loop`]), or the energy after fairing in `report` exceeds
/// [`BREAKDOWN_ENERGY_FACTOR`] times the energy before plus 4π.
fn fairing_broke_down(points: &[Vec3], patch: &Patch, report: &HoleReport) -> bool {
    let energy_exploded = match (report.energy_before, report.energy_after) {
        (Some(before), Some(after)) => {
            after > BREAKDOWN_ENERGY_FACTOR * before + 4.0 * std::f64::consts::PI
        }
        _ => false,
    };
    energy_exploded || escapes_the_loop(points, patch)
}

/// Whether a new vertex of `patch` is not finite, or lies farther from the bounding box of
/// the loop `points` than the box's diagonal. No fill of a loop rises that far (a
/// hemisphere on a round loop rises half the diagonal of its box), so the fairing broke
/// down: on a nearly degenerate loop, such as a crack a millionth of its edges wide, the
/// sliver triangles of its refinement give the operators meaningless weights, and on
/// coordinates near the floating-point range the solve overflows.
fn escapes_the_loop(points: &[Vec3], patch: &Patch) -> bool {
    let (lo, hi) = crate::mesh::bounding_box_of(points);
    let reach = (hi - lo).norm();
    patch.new_positions.iter().any(|p| {
        // `sup` is a maximum that skips NaN: test finiteness first.
        let outside = (lo - p).sup(&(p - hi)).sup(&Vec3::zeros());
        !p.iter().all(|c| c.is_finite()) || outside.norm() > reach
    })
}

/// The loop's triangulation `faces` without new vertices, flipped to better angles.
fn triangulation_only(ctx: &LoopContext, faces: &[[usize; 3]]) -> Patch {
    let mut pm = PatchMesh::new(&ctx.points, &ctx.sizing, faces, ctx.constraints.clone());
    pm.relax();
    pm.to_patch()
}

/// The loop's triangulation without new vertices (`faces`, flipped to better angles)
/// instead of the faired `patch`, when the patch keeps a triangle below [`SLIVER_DEG`],
/// every new vertex of the patch lies within [`COARSE_MAX_DEVIATION`] loop target lengths
/// of `faces`, and the flipped triangulation's smallest angle is larger: then the new
/// vertices carry no shape the triangulation lacks, only slivers (a small scan hole
/// between edges of unequal lengths, whose sizing asks for vertices the fairing cannot
/// place well). The distance test runs first: it rejects a hole with real shape at its
/// first new vertex off the triangulation, before any flip.
fn coarse_if_better(
    ctx: &LoopContext,
    faces: &[[usize; 3]],
    triangulation: &PointToMesh,
    patch: &Patch,
) -> Option<Patch> {
    let fine = patch.min_angle_deg(&ctx.points)?;
    if patch.new_positions.is_empty() || fine >= SLIVER_DEG {
        return None;
    }
    let mean = ctx.sizing.iter().sum::<f64>() / ctx.sizing.len() as f64;
    let tolerance = COARSE_MAX_DEVIATION * mean;
    if !patch
        .new_positions
        .iter()
        .all(|p| triangulation.distance(p) <= tolerance)
    {
        return None;
    }
    let coarse = triangulation_only(ctx, faces);
    (coarse.min_angle_deg(&ctx.points)? > fine).then_some(coarse)
}

/// The fan of the loop around one new vertex, with its report, instead of `patch` when
/// `patch` keeps a triangle below [`SLIVER_DEG`], the loop has 4 to [`FAN_MAX_LOOP`]
/// vertices and the fan's smallest angle is larger. The vertex is faired (its height),
/// placed in its plane by [`PatchMesh::place_fan_centre`], then flipped around and
/// repaired like any faired patch ([`flip_faired_patch`]). A scan's dropout between two
/// scan lines is a thin loop (two long edges beside two short ones): its triangulation
/// alone makes needles at a diagonal, and refining it to the mesh's edge length puts
/// vertices along its long edges, slivers the angle search does not repair; one vertex
/// near its middle does better (docs/holes.md, sixteenth round).
fn fan_if_better(
    hole: &Hole<'_>,
    options: &FillOptions,
    ctx: &LoopContext,
    faces: &[[usize; 3]],
    patch: &Patch,
    rings: usize,
    report: &HoleReport,
) -> Option<(Patch, HoleReport)> {
    let k = ctx.points.len();
    let current = patch.min_angle_deg(&ctx.points)?;
    if !(4..=FAN_MAX_LOOP).contains(&k) || current >= SLIVER_DEG {
        return None;
    }
    // The triangulation runs along the loop as the mesh does: any of its loop edges says
    // in which direction.
    let forward = faces
        .iter()
        .any(|f| (0..3).any(|m| (f[m] + 1) % k == f[(m + 1) % 3]));
    let centre = ctx.points.iter().sum::<Vec3>() / k as f64;
    let size = ctx.sizing.iter().sum::<f64>() / k as f64;
    let mut pm = PatchMesh::fan(
        &ctx.points,
        &ctx.sizing,
        (centre, size),
        forward,
        ctx.constraints.clone(),
    );
    let mut fan = pm.to_patch();
    // The report keeps the refined patch's energy before fairing; the rest is the fan's.
    let mut fan_report = HoleReport {
        status: HoleStatus::Filled,
        ..report.clone()
    };
    let unflipped = FillOptions {
        post_flips: false,
        ..options.clone()
    };
    fair_refined_patch(hole, &unflipped, &mut pm, &mut fan, rings, &mut fan_report);
    if fan_report.status != HoleStatus::Filled {
        return None;
    }
    pm.set_new_positions(&fan.new_positions);
    if !pm.place_fan_centre() {
        return None;
    }
    let placed = pm.to_patch();
    let fan = if options.post_flips {
        flip_faired_patch(&mut pm, &placed, true)
    } else {
        placed
    };
    if folds_against(&fan, &ctx.points, faces) {
        return None;
    }
    fan_report.energy_after = Some(patch_energy(hole.mesh, hole.links, hole.lp, &fan));
    (fan.min_angle_deg(&ctx.points)? > current).then_some((fan, fan_report))
}

/// Whether a face of `patch` turns against the loop's triangulation `faces` (their normal
/// and the triangulation's area vector have a non-positive dot product), or the
/// triangulation has no area vector: the smallest angle does not see a folded triangle.
fn folds_against(patch: &Patch, points: &[Vec3], faces: &[[usize; 3]]) -> bool {
    let cross = |[a, b, c]: [Vec3; 3]| (b - a).cross(&(c - a));
    let area_vector: Vec3 = faces.iter().map(|f| cross(f.map(|v| points[v]))).sum();
    area_vector.norm_squared() == 0.0
        || patch
            .faces
            .iter()
            .any(|f| cross(f.map(|v| patch.point(points, v))).dot(&area_vector) <= 0.0)
}

/// Longest loop (vertices) for which [`fan_if_better`] tries the fan around one vertex.
const FAN_MAX_LOOP: usize = 8;

/// Largest distance, in the loop's mean target lengths, of a faired patch's new vertex
/// from the triangulation without new vertices for [`coarse_if_better`] to prefer it.
const COARSE_MAX_DEVIATION: f64 = 0.1;

/// One hole: the mesh, its links, the loop's vertices and their positions, the loop's
/// triangulation without new vertices (for distances to it) and the implicit continuation
/// of the surface around it, when there is one.
struct Hole<'a> {
    mesh: &'a TriMesh,
    links: &'a HoleLinks,
    lp: &'a [usize],
    points: &'a [Vec3],
    triangulation: &'a PointToMesh,
    continuation: Option<&'a Continuation>,
}

/// Refine the loop's triangulation `faces` (in `pm`): Liepa's refinement within a budget,
/// the patch's energy before fairing into `report`, then (graded for large holes) the
/// isotropic remeshing on a first linear fairing of the patch.
fn refine_patch(
    hole: &Hole<'_>,
    options: &FillOptions,
    ctx: &LoopContext,
    faces: &[[usize; 3]],
    pm: &mut PatchMesh,
    rings: usize,
    report: &mut HoleReport,
) -> Patch {
    let ro = &options.refine_options;
    let expected = uniform_vertex_estimate(faces, &ctx.points, &ctx.sizing);
    // Refinement budget: a generous multiple of what the triangulation's area needs at the
    // loop's mean edge length (guards against runaway refinement of a bad triangulation).
    let max_new = {
        let budget = 8.0 * expected + 4.0 * hole.lp.len() as f64 + 100.0;
        (budget.min(ro.max_new_vertices as f64)) as usize
    };
    let graded = expected > ro.grade_above_vertices as f64;
    let remesh_iterations = if graded {
        pm.set_gradation(ro.gradation);
        ro.graded_remesh_iterations
    } else {
        ro.remesh_iterations
    };
    if options.refine {
        pm.liepa_refine(ro.density, max_new);
    }
    let mut patch = pm.to_patch();
    report.energy_before = Some(patch_energy(hole.mesh, hole.links, hole.lp, &patch));
    if options.refine && remesh_iterations > 0 {
        first_fairing(hole, options, &patch, pm, rings);
        pm.remesh(remesh_iterations, max_new, ro.remesh_settle);
        patch = pm.to_patch();
    }
    patch
}

/// A first linear fairing of the refined `patch` (in `pm`), so that remeshing works on the
/// smooth surface; its rows reach `order` rings, so more held rings would not change it.
fn first_fairing(
    hole: &Hole<'_>,
    options: &FillOptions,
    patch: &Patch,
    pm: &mut PatchMesh,
    rings: usize,
) {
    if options.fairing == HoleFairing::None {
        return;
    }
    let order = options
        .fairing
        .linear_order(options.flow.start_order)
        .min(options.refine_options.remesh_start_order.max(1));
    let sub_rings = order.max(1).min(rings);
    let mut sub = LocalSubmesh::build(hole.mesh, hole.links, hole.lp, patch, sub_rings);
    let free = sub.free_mask();
    if polyharmonic_fair(&mut sub.mesh, &free, order, PolyharmonicOperator::CLASSICAL).is_ok() {
        pm.set_new_positions(sub.new_positions());
    }
}

/// [`fair_refined_patch`] with the options' triharmonic operator and, when that is not the
/// classical one ([`PolyharmonicOperator::CLASSICAL`]), a second fill with the classical
/// operator in two cases:
///
/// * the first raised the patch's cotan Willmore energy above the unfaired patch's (the
///   report's `energy_before` → `energy_after`): the classical fill is kept when its energy
///   is lower. A fill reported as raising the energy it is measured by is not kept while
///   one that lowers it exists (the Stanford bunny's 22-edge hole: 2.192 → 2.393);
/// * the patch is small enough for the angle search's lookahead ([`LOOKAHEAD_MAX_FACES`]
///   triangles): the fill with the larger smallest angle is kept. The angle search is
///   local and its end depends on where the solve put the few new vertices; the operators
///   differ little on so few, but from one start it can stop below 20° where the other
///   gets above (bunny-scan-bun000's 8-edge hole: 19.2° against 20.5°).
fn fair_with_classical_fallback(
    hole: &Hole<'_>,
    options: &FillOptions,
    pm: &mut PatchMesh,
    patch: &mut Patch,
    rings: usize,
    report: &mut HoleReport,
) {
    let alternative = (options.fairing == HoleFairing::Triharmonic
        && options.triharmonic_operator != PolyharmonicOperator::CLASSICAL)
        .then(|| (pm.clone(), patch.clone(), report.clone()));
    fair_refined_patch(hole, options, pm, patch, rings, report);
    let Some((mut pm_b, mut patch_b, mut report_b)) = alternative else {
        return;
    };
    let raised = |r: &HoleReport| match (r.energy_before, r.energy_after) {
        (Some(before), Some(after)) => after > before,
        _ => false,
    };
    let small = patch.faces.len() <= LOOKAHEAD_MAX_FACES && options.post_flips;
    if !raised(report) && !small {
        return;
    }
    let classical = FillOptions {
        triharmonic_operator: PolyharmonicOperator::CLASSICAL,
        ..options.clone()
    };
    fair_refined_patch(
        hole,
        &classical,
        &mut pm_b,
        &mut patch_b,
        rings,
        &mut report_b,
    );
    let angle = |p: &Patch| p.min_angle_deg(hole.points).unwrap_or(0.0);
    let energy = |r: &HoleReport| r.energy_after.unwrap_or(f64::INFINITY);
    let take_classical = if raised(report) {
        energy(&report_b) < energy(report)
    } else {
        angle(&patch_b) > angle(patch)
    };
    if take_classical {
        (*pm, *patch, *report) = (pm_b, patch_b, report_b);
    }
}

/// Finish the faired `patch` ([`finish_patch`]) with its new vertices on the hole's implicit
/// continuation ([`continued_positions`]) when that projection succeeds and does not raise
/// the patch's energy above `energy_before` (its energy before fairing: on small scan
/// holes the continuation of a noisy surround can bend more than the fill), and, when it
/// leaves a triangle below [`SLIVER_DEG`], does not leave a smaller angle than the linear
/// fill; otherwise at the linear fill's positions `linear`. Returns the patch's energy.
fn finish_continued_or_linear(
    hole: &Hole<'_>,
    options: &FillOptions,
    pm: &mut PatchMesh,
    patch: &mut Patch,
    linear: Vec<Vec3>,
    energy_before: f64,
) -> f64 {
    let angle = |p: &Patch| p.min_angle_deg(hole.points).unwrap_or(0.0);
    let continued = continued_positions(hole, patch, &linear).and_then(|positions| {
        let mut trial = pm.clone();
        let (finished, energy) = finish_patch(hole, options, &mut trial, patch, positions);
        (energy <= energy_before).then_some((trial, finished, energy))
    });
    let (finished, energy) = match continued {
        Some((trial, finished, energy)) if angle(&finished) >= SLIVER_DEG => {
            *pm = trial;
            (finished, energy)
        }
        Some((trial, finished, energy)) => {
            // A sliver is left: keep the continuation only if the linear fill's repair
            // does no better.
            let (plain, plain_energy) = finish_patch(hole, options, pm, patch, linear);
            if angle(&finished) >= angle(&plain) {
                *pm = trial;
                (finished, energy)
            } else {
                (plain, plain_energy)
            }
        }
        None => finish_patch(hole, options, pm, patch, linear),
    };
    *patch = finished;
    energy
}

/// The new vertices `linear` of `patch` projected onto the hole's implicit continuation,
/// when it has one, the patch has new vertices and the projection succeeds
/// ([`Continuation::project_patch`]).
fn continued_positions(hole: &Hole<'_>, patch: &Patch, linear: &[Vec3]) -> Option<Vec<Vec3>> {
    let continuation = hole.continuation?;
    if linear.is_empty() {
        return None;
    }
    continuation.project_patch(hole.points, &patch.faces, linear)
}

/// `patch` with its new vertices at `positions`, flipped and repaired in `pm` when the
/// options ask for it ([`flip_faired_patch`]), and its energy.
fn finish_patch(
    hole: &Hole<'_>,
    options: &FillOptions,
    pm: &mut PatchMesh,
    patch: &Patch,
    positions: Vec<Vec3>,
) -> (Patch, f64) {
    let mut finished = Patch {
        new_positions: positions,
        ..patch.clone()
    };
    if options.post_flips {
        finished = flip_faired_patch(pm, &finished, options.smooth_slivers);
    }
    let energy = patch_energy(hole.mesh, hole.links, hole.lp, &finished);
    (finished, energy)
}

/// The submesh's positions with each free vertex moved the fraction `t` of the way to
/// its closest point on `triangulation` ([`FillOptions::operator_flattening`]).
fn flattened_positions(
    mesh: &TriMesh,
    free: &[bool],
    triangulation: &PointToMesh,
    t: f64,
) -> Vec<Vec3> {
    mesh.positions
        .iter()
        .zip(free)
        .map(
            |(p, &is_free)| match is_free.then(|| triangulation.closest_point(p)) {
                Some(Some(q)) => p + (q - p) * t,
                _ => *p,
            },
        )
        .collect()
}

/// Fair the new vertices of `patch` on a submesh of `rings` held rings around the hole,
/// then flip (and repair slivers) on the faired positions; the fairing's steps, note and
/// energy after go to `report`. A failed fairing leaves the refined positions (status
/// "filled, unfaired").
fn fair_refined_patch(
    hole: &Hole<'_>,
    options: &FillOptions,
    pm: &mut PatchMesh,
    patch: &mut Patch,
    rings: usize,
    report: &mut HoleReport,
) {
    let mut sub = LocalSubmesh::build(hole.mesh, hole.links, hole.lp, patch, rings);
    let free = sub.free_mask();
    let energy_vertices = sub.energy_vertices();
    let backup = sub.mesh.positions.clone();
    let operator_positions = (options.fairing == HoleFairing::Triharmonic
        && options.operator_flattening != 0.0
        && !pm.is_graded())
    .then(|| {
        flattened_positions(
            &sub.mesh,
            &free,
            hole.triangulation,
            options.operator_flattening,
        )
    });
    match fair_free_vertices_unmeasured(
        &mut sub.mesh,
        &free,
        &energy_vertices,
        (options.fairing, options.triharmonic_operator),
        &options.flow,
        operator_positions.as_deref(),
    ) {
        Ok(outcome) => {
            report.fairing_steps = outcome.steps;
            report.fairing = outcome.used;
            report.stopped = outcome.stopped;
            report.fairing_note = match outcome.stopped {
                Some(stop) => Some(format!(
                    "{}: the fairing stopped at its last accepted step ({} steps){}",
                    stop_note(stop),
                    outcome.steps,
                    outcome.note.map(|n| format!("; {n}")).unwrap_or_default()
                )),
                None => outcome.note,
            };
            let linear = sub.new_positions().to_vec();
            let energy_before = report.energy_before.unwrap_or(f64::INFINITY);
            let energy =
                finish_continued_or_linear(hole, options, pm, patch, linear, energy_before);
            report.energy_after = Some(energy);
        }
        Err(e) => {
            sub.mesh.positions = backup;
            report.energy_after = Some(cotan_willmore_energy(&sub.mesh, &energy_vertices));
            report.status = HoleStatus::FilledUnfaired(e);
        }
    }
}

/// The patch's counts and smallest angle into `report`, with a note for zero-area faces.
fn describe_patch(report: &mut HoleReport, points: &[Vec3], patch: &Patch) {
    report.new_vertices = patch.new_positions.len();
    report.new_faces = patch.faces.len();
    report.min_angle_deg = patch.min_angle_deg(points);
    let degenerate = patch_zero_area_faces(points, patch);
    if degenerate > 0 {
        let note = format!("{degenerate} zero-area patch face(s) (collinear loop vertices)");
        report.fairing_note = Some(match report.fairing_note.take() {
            Some(n) => format!("{n}; {note}"),
            None => note,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A crescent-shaped hexagon (both arcs bulging the same way): the fan around its
    /// centroid folds three triangles over, which the smallest angle does not see and
    /// `folds_against` does; the centre `place_fan_centre` finds (a small kernel near the
    /// arcs' middle vertices) folds none.
    #[test]
    fn a_folded_fan_is_told_apart_and_not_placed() {
        let deg = |a: f64| a.to_radians();
        let outer =
            [20.0, 90.0, 160.0].map(|a| Vec3::new(2.0 * deg(a).cos(), 2.0 * deg(a).sin(), 0.0));
        let inner = [150.0, 90.0, 30.0]
            .map(|a| Vec3::new(1.6 * deg(a).cos(), 1.6 * deg(a).sin() + 0.2, 0.0));
        let points: Vec<Vec3> = outer.iter().chain(&inner).copied().collect();
        let centroid = points.iter().sum::<Vec3>() / 6.0;
        let fan = || {
            PatchMesh::fan(
                &points,
                &[1.0; 6],
                (centroid, 1.0),
                true,
                LoopConstraints::none(),
            )
        };
        // Any fan of loop vertices has the loop's area vector.
        let triangulation: Vec<[usize; 3]> = (1..5).map(|i| [0, i, i + 1]).collect();
        let at_centroid = fan().to_patch();
        assert!(folds_against(&at_centroid, &points, &triangulation));
        let mut placed = fan();
        assert!(placed.place_fan_centre());
        let placed = placed.to_patch();
        assert!(!folds_against(&placed, &points, &triangulation));
        assert_eq!(placed.new_positions.len(), 1);
    }

    /// An operator flattening outside [0, 1] (or NaN) is refused as bad input, before any
    /// hole is touched.
    #[test]
    fn an_operator_flattening_outside_the_unit_interval_is_refused() {
        for t in [-0.1, 1.5, f64::NAN] {
            let mut mesh = crate::scenes::sphere_without_cap(2, 0.7);
            let before = mesh.clone();
            let options = FillOptions {
                operator_flattening: t,
                ..FillOptions::default()
            };
            let err = fill_holes(&mut mesh, &options).expect_err("refused");
            assert!(matches!(err, Error::BadInput(_)), "{t}: {err}");
            assert_eq!(mesh.positions, before.positions);
        }
    }

    /// The operator positions move each free vertex the given fraction of the way to the
    /// flat triangulation (here the plane z = 0) and leave the held ones where they are.
    #[test]
    fn flattened_positions_move_free_vertices_part_way_to_the_triangulation() {
        let corners = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        let triangulation = PointToMesh::new(&corners, &[[0, 1, 2], [0, 2, 3]]);
        let mut positions = corners.to_vec();
        positions[0].z = 0.4;
        positions.push(Vec3::new(1.0, 0.5, 0.8));
        positions.push(Vec3::new(0.5, 1.5, -0.2));
        let mesh = TriMesh::new(positions.clone(), vec![[0, 1, 4], [1, 2, 4], [2, 3, 5]]);
        let free = [false, false, false, false, true, true];
        for t in [0.0, 0.5, 1.0] {
            let moved = flattened_positions(&mesh, &free, &triangulation, t);
            assert_eq!(moved[..4], positions[..4]);
            for v in 4..6 {
                let p = positions[v];
                let expected = Vec3::new(p.x, p.y, (1.0 - t) * p.z);
                assert!((moved[v] - expected).norm() < 1e-15, "{t}: {}", moved[v]);
            }
        }
    }

    /// A flat quadrilateral hole filled around one new vertex (19.9° at best, see
    /// `holes::refine`'s collapse test) is replaced by its two triangles on the better
    /// diagonal (44.6°); not when the vertex stands 0.3 target lengths off them (it
    /// carries shape), nor when the patch has no sliver.
    #[test]
    fn a_sliver_patch_gives_way_to_the_loop_triangulation_only_where_flat() {
        let points = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.510_785, 0.503_209, 0.0),
            Vec3::new(-0.432_009, 0.548_249, 0.0),
        ];
        let ctx = LoopContext {
            points: points.clone(),
            edge_face_normals: vec![None; 4],
            vertex_normals: vec![Vec3::z(); 4],
            sizing: vec![0.5; 4],
            constraints: LoopConstraints::none(),
        };
        let centre: Vec3 = points.iter().sum::<Vec3>() / 4.0;
        let fan = |p: Vec3| Patch {
            num_loop_vertices: 4,
            new_positions: vec![p],
            faces: (0..4).map(|k| [k, (k + 1) % 4, 4]).collect(),
        };
        let worse_diagonal = [[0, 1, 3], [1, 2, 3]];
        let triangulation = PointToMesh::new(&points, &worse_diagonal);
        let flat = fan(centre);
        assert!(flat.min_angle_deg(&points).unwrap() < SLIVER_DEG);
        let coarse =
            coarse_if_better(&ctx, &worse_diagonal, &triangulation, &flat).expect("coarse");
        assert!(coarse.new_positions.is_empty());
        let angle = coarse.min_angle_deg(&points).unwrap();
        assert!((angle - 44.57).abs() < 0.05, "{angle}");
        let lifted = fan(centre + Vec3::new(0.0, 0.0, 0.15));
        assert!(coarse_if_better(&ctx, &worse_diagonal, &triangulation, &lifted).is_none());
        let good = Patch {
            num_loop_vertices: 4,
            new_positions: vec![],
            faces: vec![[0, 1, 2], [0, 2, 3]],
        };
        let with_vertex = Patch {
            new_positions: vec![centre],
            ..good.clone()
        };
        assert!(good.min_angle_deg(&points).unwrap() > SLIVER_DEG);
        assert!(coarse_if_better(&ctx, &worse_diagonal, &triangulation, &with_vertex).is_none());
    }

    /// The face-by-face energy of the report equals the matrix one on the one-ring
    /// submesh (a jittered sphere with a cap removed, closed by a fan around a new vertex
    /// off the sphere).
    #[test]
    fn patch_energy_matches_the_one_ring_submesh() {
        let mut mesh = crate::scenes::sphere_without_cap(3, 0.6);
        for (i, p) in mesh.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.01 * ((i * 7919) % 13) as f64 / 13.0;
        }
        let links = HoleLinks::build(&mesh);
        let lp = links.boundary_loops(&mesh).remove(0);
        let k = lp.len();
        let centre = lp.iter().map(|&v| mesh.positions[v]).sum::<Vec3>() / k as f64;
        let patch = Patch {
            num_loop_vertices: k,
            new_positions: vec![centre * 1.1],
            faces: (0..k).map(|i| [(i + 1) % k, i, k]).collect(),
        };
        let sub = LocalSubmesh::build(&mesh, &links, &lp, &patch, 1);
        let expected = cotan_willmore_energy(&sub.mesh, &sub.energy_vertices());
        let got = patch_energy(&mesh, &links, &lp, &patch);
        assert!(expected > 0.0);
        assert!(
            (got - expected).abs() <= 1e-12 * expected,
            "{got} vs {expected}"
        );
    }
}
