//! Fairing of one hole's patch on a local submesh.
//!
//! The submesh is the patch plus the rings of held mesh faces its energy needs
//! ([`LocalSubmesh::build`]); only the new vertices are free, so the held neighbourhood
//! supplies the G¹ boundary condition. The result is read back from the submesh into the
//! patch: existing vertices of the mesh are never written.
//!
//! The fairings, chosen by [`HoleFairing`] and dispatched in one place,
//! [`fair_free_vertices`]:
//!
//! * [`HoleFairing::Triharmonic`], the default, and [`HoleFairing::Biharmonic`], the
//!   classical baseline (what CGAL, PMP and libigl do): the linear system
//!   `A_FF x_F = −A_FH x_H` on the free vertices F with the held ones H fixed,
//!   `A = S M⁻¹ S M⁻¹ S` (G², S and the lumped M of the intrinsic Delaunay triangulation,
//!   [`PolyharmonicOperator::ROBUST`]) or `S M⁻¹ S` (G¹, the cotan S and the lumped M),
//!   assembled once on the current patch ([`polyharmonic_fair`]).
//! * [`HoleFairing::Willmore`]: minimise the cotan Willmore energy
//!   `W_cot = ¼ Σ_i |(S X)_i|² / m_i` over the free vertices, starting from the
//!   polyharmonic solution of order [`PatchFlowOptions::start_order`], with the crate's
//!   implicit flow ([`crate::flow::fair`]) run to convergence on the free vertices;
//!   [`HoleFairing::WillmoreNormal`] moves them along their normals only
//!   ([`crate::flow::FlowOptions::normal_only`]).
//!
//! The energy reported before and after is `W_cot` summed over the vertices whose terms
//! depend on the free positions (the loop and the new vertices).

use super::dense::solve_positive_definite;
use super::links::HoleLinks;
use super::refine::{FastMap, Patch};
use crate::flow::solver::SparseCholesky;
use crate::flow::{Interrupt, StopReason};
use crate::mesh::Topology;
use crate::operators::{cotan_stiffness, intrinsic_delaunay_laplacian, lumped_mass, CsrMatrix};
use crate::{TriMesh, Vec3};
use rayon::prelude::*;
use std::time::Instant;

/// How a hole's patch is faired.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HoleFairing {
    /// The crate's implicit Willmore flow ([`crate::flow::fair`], issue 4) on the cotan
    /// Willmore energy, run to convergence with every existing vertex held, starting from
    /// the biharmonic solution (the most accurate on tori; on sphere caps the default
    /// triharmonic fill with its implicit continuation is as close).
    Willmore,
    /// The same flow restricted to normal motion ([`crate::flow::FlowOptions::normal_only`]):
    /// vertices move along their normals only, which keeps the
    /// remeshed triangles' shape on irregular holes (the free tangential motion of the
    /// discrete energy slides vertices and degenerates triangles on scans).
    WillmoreNormal,
    /// The linear bi-Laplacian fairing `(S M⁻¹ S) x = 0` on the new vertices (the classical
    /// baseline of CGAL, PMP and libigl; sags on curved holes).
    Biharmonic,
    /// The linear tri-Laplacian fairing `(S M⁻¹ S M⁻¹ S) x = 0` (G² continuation of the
    /// surrounding curvature; CGAL's `fairing_continuity(2)`) with S and the lumped M of the
    /// intrinsic Delaunay triangulation ([`PolyharmonicOperator::ROBUST`]), on three held
    /// rings: the default, the closest to the removed surface on real meshes, regular or
    /// decimated (docs/holes.md).
    #[default]
    Triharmonic,
    /// No fairing: the refined, piecewise flat triangulation.
    None,
}

impl HoleFairing {
    /// Rings of held mesh faces the fairing needs around the loop: the rows of its operator
    /// at the free vertices must be complete (3 for the triharmonic system or start).
    pub fn rings_needed(self, start_order: usize) -> usize {
        match self {
            HoleFairing::Triharmonic => 3,
            HoleFairing::Willmore | HoleFairing::WillmoreNormal => start_order.max(2),
            _ => 2,
        }
    }

    /// Order of the linear polyharmonic solution this fairing is or starts from (0 for no
    /// fairing).
    pub fn linear_order(self, start_order: usize) -> usize {
        match self {
            HoleFairing::Biharmonic => 2,
            HoleFairing::Triharmonic => 3,
            HoleFairing::Willmore | HoleFairing::WillmoreNormal => start_order,
            HoleFairing::None => 0,
        }
    }

    /// Name used in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            HoleFairing::Willmore => "willmore",
            HoleFairing::WillmoreNormal => "willmore-normal",
            HoleFairing::Biharmonic => "biharmonic",
            HoleFairing::Triharmonic => "triharmonic",
            HoleFairing::None => "none",
        }
    }
}

/// Stop rules of the Willmore flow on a patch ([`HoleFairing::Willmore`] and
/// [`HoleFairing::WillmoreNormal`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PatchFlowOptions {
    /// Maximum number of steps (accepted or not).
    pub max_steps: usize,
    /// Stop when an accepted step at a converged τ lowers the energy by less than this
    /// fraction.
    pub rel_tol: f64,
    /// First τ in units of ē⁴ (ē the mean edge length of the submesh).
    pub tau0: f64,
    /// Order of the linear polyharmonic solution the flow starts from: 2 biharmonic (G¹),
    /// 3 triharmonic (G², continues the surrounding curvature).
    pub start_order: usize,
    /// Stop at the last accepted step once this instant has passed.
    pub deadline: Option<Instant>,
    /// Stop at the last accepted step once a stop is requested.
    pub interrupt: Option<Interrupt>,
}

impl Default for PatchFlowOptions {
    fn default() -> Self {
        PatchFlowOptions {
            max_steps: 200,
            rel_tol: 1e-7,
            tau0: 100.0,
            start_order: 2,
            deadline: None,
            interrupt: None,
        }
    }
}

impl PatchFlowOptions {
    /// Why the flow must stop now, if it must: an interrupt or the deadline.
    pub fn halt(&self) -> Option<StopReason> {
        if self.interrupt.as_ref().is_some_and(|i| i.is_requested()) {
            Some(StopReason::Interrupted)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopReason::TimeLimit)
        } else {
            None
        }
    }
}

/// What a fairing did.
#[derive(Clone, Debug, PartialEq)]
pub struct FairingOutcome {
    /// `W_cot` over the energy vertices before.
    pub energy_before: f64,
    /// `W_cot` over the energy vertices after.
    pub energy_after: f64,
    /// Flow steps taken (0 for a linear solve).
    pub steps: usize,
    /// The fairing actually used (differs from the one asked for after a fallback).
    pub used: HoleFairing,
    /// Why the fairing fell back, if it did.
    pub note: Option<String>,
    /// Set when the flow stopped early (time limit or interrupt) at its last accepted step.
    pub stopped: Option<StopReason>,
}

/// One hole's local submesh: vertices `0..num_loop` are the loop's (in loop order),
/// `num_loop..num_existing` the other held mesh vertices, then the patch's new vertices.
#[derive(Clone, Debug)]
pub struct LocalSubmesh {
    /// The local mesh: held rings of mesh faces plus the patch faces.
    pub mesh: TriMesh,
    /// Global index of each existing local vertex (`0..num_existing`).
    pub global: Vec<usize>,
    /// Number of loop vertices.
    pub num_loop: usize,
    /// Number of existing (held) vertices.
    pub num_existing: usize,
}

impl LocalSubmesh {
    /// The patch of the loop `loop_vertices` (global indices) with `rings` rings of mesh
    /// faces around the loop. Only the loop's neighbourhood is visited, through the
    /// vertex–face lists of `links`.
    pub fn build(
        mesh: &TriMesh,
        links: &HoleLinks,
        loop_vertices: &[usize],
        patch: &Patch,
        rings: usize,
    ) -> LocalSubmesh {
        let mut local: FastMap<usize, usize> = FastMap::default();
        let mut global: Vec<usize> = Vec::new();
        for &v in loop_vertices {
            local.insert(v, global.len());
            global.push(v);
        }
        let num_loop = global.len();
        let mut face_seen: FastMap<usize, ()> = FastMap::default();
        let mut faces: Vec<[usize; 3]> = Vec::new();
        let mut frontier: Vec<usize> = loop_vertices.to_vec();
        for _ in 0..rings.max(1) {
            let mut next = Vec::new();
            for &v in &frontier {
                for f in links.faces_of(v) {
                    if face_seen.insert(f, ()).is_some() {
                        continue;
                    }
                    let face = mesh.faces[f];
                    let mapped = face.map(|w| {
                        *local.entry(w).or_insert_with(|| {
                            global.push(w);
                            next.push(w);
                            global.len() - 1
                        })
                    });
                    faces.push(mapped);
                }
            }
            frontier = next;
        }
        let num_existing = global.len();
        let k = patch.num_loop_vertices;
        let map = |p: usize| {
            if p < k {
                p
            } else {
                num_existing + (p - k)
            }
        };
        faces.extend(patch.faces.iter().map(|f| f.map(map)));
        let mut positions: Vec<Vec3> = global.iter().map(|&v| mesh.positions[v]).collect();
        positions.extend_from_slice(&patch.new_positions);
        LocalSubmesh {
            mesh: TriMesh::new(positions, faces),
            global,
            num_loop,
            num_existing,
        }
    }

    /// Free (new) vertex flags.
    pub fn free_mask(&self) -> Vec<bool> {
        (0..self.mesh.num_vertices())
            .map(|v| v >= self.num_existing)
            .collect()
    }

    /// Vertices whose `W_cot` term depends on the free positions: the loop and the new
    /// vertices.
    pub fn energy_vertices(&self) -> Vec<usize> {
        (0..self.num_loop)
            .chain(self.num_existing..self.mesh.num_vertices())
            .collect()
    }

    /// Positions of the new vertices, in patch order.
    pub fn new_positions(&self) -> &[Vec3] {
        &self.mesh.positions[self.num_existing..]
    }
}

/// The cotan Willmore energy `¼ Σ_{i∈E} |(S X)_i|² / m_i` over the vertices `E`.
pub fn cotan_willmore_energy(mesh: &TriMesh, vertices: &[usize]) -> f64 {
    let s = cotan_stiffness(mesh).matrix;
    let m = lumped_mass(mesh);
    let y = s.mul_vec3(&mesh.positions);
    vertices
        .iter()
        .filter(|&&i| m[i] > 0.0)
        .map(|&i| 0.25 * y[i].norm_squared() / m[i])
        .sum()
}

/// Fair the free vertices of `mesh` (flags `free`) with `method` (the triharmonic solve with
/// `operator`); `energy_vertices` are the vertices whose terms the energy sums. Held
/// vertices are never written. This is the one place where the fairing method is chosen.
pub fn fair_free_vertices(
    mesh: &mut TriMesh,
    free: &[bool],
    energy_vertices: &[usize],
    (method, operator): (HoleFairing, PolyharmonicOperator),
    flow: &PatchFlowOptions,
) -> std::result::Result<FairingOutcome, String> {
    let energy_before = cotan_willmore_energy(mesh, energy_vertices);
    let mut outcome =
        fair_free_vertices_unmeasured(mesh, free, energy_vertices, (method, operator), flow, None)?;
    outcome.energy_before = energy_before;
    outcome.energy_after = cotan_willmore_energy(mesh, energy_vertices);
    Ok(outcome)
}

/// [`fair_free_vertices`] without evaluating the energy before and after (both NaN in the
/// outcome): the hole filler reports the energies of its patch on a one-ring submesh.
///
/// `operator_positions`, when given, are the positions (one per submesh vertex) on which
/// the tri-Laplacian's S and M are assembled instead of the current ones
/// ([`polyharmonic_fair_on`]); the other fairings ignore them.
pub(crate) fn fair_free_vertices_unmeasured(
    mesh: &mut TriMesh,
    free: &[bool],
    energy_vertices: &[usize],
    (method, operator): (HoleFairing, PolyharmonicOperator),
    flow: &PatchFlowOptions,
    operator_positions: Option<&[Vec3]>,
) -> std::result::Result<FairingOutcome, String> {
    let mut steps = 0;
    let mut used = method;
    let mut note = None;
    let mut stopped = None;
    match method {
        HoleFairing::None => {}
        HoleFairing::Biharmonic => biharmonic_fair(mesh, free)?,
        HoleFairing::Triharmonic => {
            polyharmonic_fair_on(mesh, operator_positions, free, 3, operator)?
        }
        HoleFairing::Willmore => {
            flow_start(mesh, free, flow)?;
            let start = mesh.positions.clone();
            let before = min_free_angle_deg(mesh, free);
            (steps, stopped) = crate_flow_fair(mesh, free, energy_vertices, flow, false)?;
            let after = min_free_angle_deg(mesh, free);
            if after < before.min(MIN_ANGLE_GUARD_DEG) - 1.0 {
                // The free tangential motion degenerated triangles: redo it along normals.
                mesh.positions = start;
                (steps, stopped) = crate_flow_fair(mesh, free, energy_vertices, flow, true)?;
                used = HoleFairing::WillmoreNormal;
                note = Some(format!(
                    "the flow degenerated the patch's triangles to {after:.1}° (from \
                     {before:.1}°); re-faired with normal motion only"
                ));
            }
        }
        HoleFairing::WillmoreNormal => {
            flow_start(mesh, free, flow)?;
            (steps, stopped) = crate_flow_fair(mesh, free, energy_vertices, flow, true)?;
        }
    }
    Ok(FairingOutcome {
        energy_before: f64::NAN,
        energy_after: f64::NAN,
        steps,
        used,
        note,
        stopped,
    })
}

/// The linear start of the patch flow: the polyharmonic solution of order
/// [`PatchFlowOptions::start_order`] with the classical operator.
fn flow_start(
    mesh: &mut TriMesh,
    free: &[bool],
    flow: &PatchFlowOptions,
) -> std::result::Result<(), String> {
    polyharmonic_fair(
        mesh,
        free,
        flow.start_order,
        PolyharmonicOperator::CLASSICAL,
    )
}

/// [`HoleFairing::Willmore`] falls back to normal motion when the flow leaves a triangle
/// with a free vertex below this angle (degrees) and below the angle it started from.
pub const MIN_ANGLE_GUARD_DEG: f64 = 20.0;

/// Smallest angle (degrees) over the faces with a free vertex.
fn min_free_angle_deg(mesh: &TriMesh, free: &[bool]) -> f64 {
    mesh.faces
        .iter()
        .filter(|f| f.iter().any(|&v| free[v]))
        .map(|&[a, b, c]| {
            let t = crate::mesh::measures::triangle_angles(
                &mesh.positions[a],
                &mesh.positions[b],
                &mesh.positions[c],
            );
            t[0].min(t[1]).min(t[2]).to_degrees()
        })
        .fold(180.0, f64::min)
}

/// The crate's flow ([`crate::flow::fair`]) on the cotan Willmore energy of the energy
/// vertices, every non-free vertex held, run to convergence (or to the deadline or an
/// interrupt of `flow`), the free vertices moving along their normals only if
/// `normal_only`; returns the steps taken and the early stop, if any.
fn crate_flow_fair(
    mesh: &mut TriMesh,
    free: &[bool],
    energy_vertices: &[usize],
    flow: &PatchFlowOptions,
    normal_only: bool,
) -> std::result::Result<(usize, Option<StopReason>), String> {
    use crate::energy::cotan_willmore::CotanWillmore;
    use crate::flow::{fair, Constraints, Extent, FairingOptions, NoObserver};
    let n = mesh.num_vertices();
    let topology = Topology::build(mesh);
    let held: Vec<usize> = (0..n).filter(|&v| !free[v]).collect();
    let mut constraints = Constraints::new(mesh, &topology);
    constraints.hold(&held).map_err(|e| e.to_string())?;
    let mut enters = vec![false; n];
    for &v in energy_vertices {
        if v < n {
            enters[v] = true;
        }
    }
    let mut energy = CotanWillmore::with_vertices(mesh, enters).map_err(|e| e.to_string())?;
    let options = FairingOptions {
        extent: Extent::Converge,
        linear_step: false,
        max_steps: flow.max_steps,
        tau0: flow.tau0,
        rel_tol: flow.rel_tol,
        time_limit: flow
            .deadline
            .map(|d| d.saturating_duration_since(std::time::Instant::now())),
        interrupt: flow.interrupt.clone(),
        normal_only,
        ..FairingOptions::default()
    };
    let (report, _) = fair(
        mesh,
        &topology,
        &constraints,
        &mut energy,
        &options,
        None,
        &mut NoObserver,
    )
    .map_err(|e| e.to_string())?;
    let stopped = matches!(
        report.stop_reason,
        StopReason::TimeLimit | StopReason::Interrupted
    )
    .then_some(report.stop_reason);
    Ok((report.steps, stopped))
}

/// Linear bi-Laplacian fairing: solve `(S M⁻¹ S)_FF x_F = −(S M⁻¹ S)_FH x_H` for the free
/// vertices F with the held vertices H fixed; S and the lumped M on the current positions.
pub fn biharmonic_fair(mesh: &mut TriMesh, free: &[bool]) -> std::result::Result<(), String> {
    polyharmonic_fair(mesh, free, 2, PolyharmonicOperator::CLASSICAL)
}

/// The triangulation whose cotan stiffness S a polyharmonic fill uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PatchLaplacian {
    /// The submesh's own triangles (the cotan Laplacian).
    Cotan,
    /// The intrinsic Delaunay triangulation of the same surface
    /// ([`crate::operators::intrinsic_delaunay_laplacian`]): non-negative weights where
    /// the rings around the hole have slivers; the cotan Laplacian where they are
    /// Delaunay already.
    IntrinsicDelaunay,
}

/// The mass M between the Laplacians of a polyharmonic fill `S (M⁻¹ S)^{k−1}`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PatchMass {
    /// The lumped (barycentric) vertex areas: the discretisation of the polyharmonic
    /// energy. Where the rings around the hole are irregular (decimated meshes, slivers),
    /// the intermediate curvature field `M⁻¹ S x` of their small-area vertices is what the
    /// G² fill continues, and it overshoots.
    Lumped,
    /// A mass of ones (vertices without area keep 0): `S³` for the tri-Laplacian.
    Uniform,
}

/// The discrete operator `S (M⁻¹ S)^{k−1}` of a polyharmonic fill.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolyharmonicOperator {
    /// Where S comes from.
    pub laplacian: PatchLaplacian,
    /// M.
    pub mass: PatchMass,
}

impl PolyharmonicOperator {
    /// The cotan S and the lumped M of the submesh: the bi-Laplacian fills and the flow's
    /// start.
    pub const CLASSICAL: PolyharmonicOperator = PolyharmonicOperator {
        laplacian: PatchLaplacian::Cotan,
        mass: PatchMass::Lumped,
    };
    /// The intrinsic Delaunay S with its lumped M: the default of
    /// [`HoleFairing::Triharmonic`]. On 54 holes cut from decimated real meshes its RMS is
    /// 0.83× CGAL's where the classical operator's is 1.18×, and on 54 holes of the
    /// originals 0.856× against 0.855× (docs/holes.md, thirteenth round).
    pub const ROBUST: PolyharmonicOperator = PolyharmonicOperator {
        laplacian: PatchLaplacian::IntrinsicDelaunay,
        mass: PatchMass::Lumped,
    };
}

/// S and the lumped M of `laplacian` on `mesh`.
fn patch_operator(mesh: &TriMesh, laplacian: PatchLaplacian) -> (CsrMatrix, Vec<f64>) {
    match laplacian {
        PatchLaplacian::Cotan => (cotan_stiffness(mesh).matrix, lumped_mass(mesh)),
        PatchLaplacian::IntrinsicDelaunay => intrinsic_delaunay_laplacian(mesh),
    }
}

/// Free rows per parallel task of [`polyharmonic_system`]: below this many free vertices
/// the rows are computed on one thread (a task's scratch is of the submesh's size).
const ROWS_PER_TASK: usize = 512;

/// The lower triangle of a polyharmonic system's matrix as `(row, col, value)` triplets and
/// its right-hand side (one row each).
type PolyharmonicSystem = (Vec<(usize, usize, f64)>, Vec<Vec3>);

/// The lower triangle of `A_FF` as `(row, col, value)` in free indices, row by row, and the
/// right-hand side `−A_FH x_H`, for `A = S (M⁻¹ S)^{order−1}` (see [`polyharmonic_fair`]).
/// Rows are independent: blocks of [`ROWS_PER_TASK`] run in parallel and are joined in
/// order, so the system is the same bits on any number of threads.
fn polyharmonic_system(
    mesh: &TriMesh,
    free: &[bool],
    free_list: &[usize],
    free_index: &[usize],
    order: usize,
    s: &CsrMatrix,
    m: &[f64],
) -> PolyharmonicSystem {
    let n = mesh.num_vertices();
    let block = |scratch: &mut RowScratch, first: usize| {
        let rows = first..(first + ROWS_PER_TASK).min(free_list.len());
        let mut lower = Vec::new();
        let mut rhs = vec![Vec3::zeros(); rows.len()];
        for (fi, r) in rows.zip(rhs.iter_mut()) {
            scratch.polyharmonic_row(free_list[fi], order, s, m);
            for &(j, a) in &scratch.row {
                if free[j] {
                    if free_index[j] <= fi {
                        lower.push((fi, free_index[j], a));
                    }
                } else {
                    *r -= mesh.positions[j] * a;
                }
            }
        }
        (lower, rhs)
    };
    let firsts: Vec<usize> = (0..free_list.len()).step_by(ROWS_PER_TASK).collect();
    let blocks: Vec<PolyharmonicSystem> = firsts
        .into_par_iter()
        .map_init(
            || RowScratch::new(n),
            |scratch, first| block(scratch, first),
        )
        .collect();
    let mut lower = Vec::with_capacity(blocks.iter().map(|b| b.0.len()).sum());
    let mut rhs = Vec::with_capacity(free_list.len());
    for (l, r) in blocks {
        lower.extend_from_slice(&l);
        rhs.extend_from_slice(&r);
    }
    (lower, rhs)
}

/// Scratch for the rows of `S (M⁻¹ S)^k`: a dense accumulator and marks of the mesh's
/// size (all zero between rows), the columns a product touched, and two row buffers.
struct RowScratch {
    acc: Vec<f64>,
    mark: Vec<bool>,
    touched: Vec<usize>,
    row: Vec<(usize, f64)>,
    next: Vec<(usize, f64)>,
}

impl RowScratch {
    fn new(n: usize) -> Self {
        RowScratch {
            acc: vec![0.0; n],
            mark: vec![false; n],
            touched: Vec::new(),
            row: Vec::new(),
            next: Vec::new(),
        }
    }

    /// Row `i` of `S (M⁻¹ S)^(order−1)` into `self.row` (columns in order of first
    /// appearance: the caller's [`CsrMatrix::from_triplets`] sorts).
    fn polyharmonic_row(&mut self, i: usize, order: usize, s: &CsrMatrix, m: &[f64]) {
        let (cols, vals) = s.row(i);
        self.row.clear();
        self.row
            .extend(cols.iter().copied().zip(vals.iter().copied()));
        for _ in 1..order.max(1) {
            self.times_inverse_mass_stiffness(s, m);
        }
    }

    /// `self.row ← self.row · M⁻¹ S`; the accumulator and marks are left zeroed.
    fn times_inverse_mass_stiffness(&mut self, s: &CsrMatrix, m: &[f64]) {
        self.touched.clear();
        for &(k, v) in &self.row {
            if m[k] <= 0.0 {
                continue;
            }
            let (cols, vals) = s.row(k);
            for (&j, &s_kj) in cols.iter().zip(vals) {
                if !self.mark[j] {
                    self.mark[j] = true;
                    self.touched.push(j);
                }
                self.acc[j] += v * s_kj / m[k];
            }
        }
        self.next.clear();
        for &j in &self.touched {
            self.mark[j] = false;
            self.next.push((j, std::mem::take(&mut self.acc[j])));
        }
        std::mem::swap(&mut self.row, &mut self.next);
    }
}

/// Linear polyharmonic fairing of order `order` ≥ 1: solve `A_FF x_F = −A_FH x_H` with
/// `A = S (M⁻¹ S)^{order−1}` (symmetric positive definite on the free vertices F), the held
/// vertices H fixed; S and M of `operator` on the current positions. Order 2 is the
/// bi-Laplacian, 3 the tri-Laplacian (its rows reach three rings from a free vertex).
pub fn polyharmonic_fair(
    mesh: &mut TriMesh,
    free: &[bool],
    order: usize,
    operator: PolyharmonicOperator,
) -> std::result::Result<(), String> {
    polyharmonic_fair_on(mesh, None, free, order, operator)
}

/// [`polyharmonic_fair`] with S and M assembled on `operator_positions` (one per vertex of
/// `mesh`, same faces) instead of the current positions when given; the held positions
/// of the right-hand side are always the mesh's. The hole filler assembles its final
/// solve on the patch moved part of the way onto the loop's flat triangulation
/// ([`super::FillOptions::operator_flattening`]).
pub fn polyharmonic_fair_on(
    mesh: &mut TriMesh,
    operator_positions: Option<&[Vec3]>,
    free: &[bool],
    order: usize,
    operator: PolyharmonicOperator,
) -> std::result::Result<(), String> {
    let n = mesh.num_vertices();
    if operator_positions.is_some_and(|p| p.len() != n) {
        return Err("the operator positions do not match the submesh".into());
    }
    let mut free_index = vec![usize::MAX; n];
    let mut free_list = Vec::new();
    for v in 0..n {
        if free[v] {
            free_index[v] = free_list.len();
            free_list.push(v);
        }
    }
    if free_list.is_empty() {
        return Ok(());
    }
    let geometry = operator_positions.map(|p| TriMesh::new(p.to_vec(), mesh.faces.clone()));
    let (s, mut m) = patch_operator(geometry.as_ref().unwrap_or(mesh), operator.laplacian);
    if operator.mass == PatchMass::Uniform {
        m.iter_mut()
            .for_each(|a| *a = if *a > 0.0 { 1.0 } else { 0.0 });
    }
    let (lower, rhs) = polyharmonic_system(mesh, free, &free_list, &free_index, order, &s, &m);
    let x = solve_free_positions(free_list.len(), &lower, &rhs)?;
    if !x.iter().all(|p| p.iter().all(|c| c.is_finite())) {
        return Err("the fairing solve produced non-finite positions".into());
    }
    for (fi, &v) in free_list.iter().enumerate() {
        mesh.positions[v] = x[fi];
    }
    Ok(())
}

/// Most free vertices for which [`solve_free_positions`] factorises the system as a dense
/// matrix: a patch's rows reach three rings, so its small systems are nearly dense, and
/// below this size the dense factorisation costs less than the sparse one's ordering and
/// symbolic analysis. Measured (`RAYON_NUM_THREADS=1`, the benchmark's fills, warm, sparse
/// against dense): 69 free vertices 0.13 / 0.026 ms, 248 0.81 / 0.28 ms, 271 0.91 / 0.37,
/// 387 1.39 / 0.83, 388 0.81 / 0.91, 817 3.9 / 6.0, 1360 5.2 / 32 (docs/holes.md,
/// nineteenth round).
const DENSE_MAX_FREE: usize = 320;

/// The free vertices' positions solving the system of `lower` (the lower triangle of
/// `A_FF` as `(row, col, value)`, see [`polyharmonic_system`]) with right-hand sides
/// `rhs`: a dense Cholesky factorisation up to [`DENSE_MAX_FREE`] unknowns, the sparse
/// one of the flow's solver above.
fn solve_free_positions(
    nf: usize,
    lower: &[(usize, usize, f64)],
    rhs: &[Vec3],
) -> std::result::Result<Vec<Vec3>, String> {
    let not_spd =
        |e: &dyn std::fmt::Display| format!("the fairing system is not positive definite ({e})");
    if nf <= DENSE_MAX_FREE {
        let mut b = faer::Mat::<f64>::from_fn(nf, 3, |i, c| rhs[i][c]);
        let fill = |mut a: faer::MatMut<'_, f64>| {
            for &(i, j, v) in lower {
                a[(i, j)] += v;
            }
        };
        if !solve_positive_definite(nf, fill, b.as_mut()) {
            return Err(not_spd(&"dense Cholesky factorisation failed"));
        }
        return Ok((0..nf)
            .map(|i| Vec3::new(b[(i, 0)], b[(i, 1)], b[(i, 2)]))
            .collect());
    }
    // The lower triangle by rows is the upper triangle by columns (diagonal last), the
    // layout of the flow's solver.
    let a = CsrMatrix::from_triplets(nf, nf, lower);
    let mut solver =
        SparseCholesky::new(nf, a.row_offsets, a.col_indices, false).map_err(|e| not_spd(&e))?;
    solver.factorize(&a.values).map_err(|e| not_spd(&e))?;
    let mut b = vec![0.0; 3 * nf];
    for (i, r) in rhs.iter().enumerate() {
        for c in 0..3 {
            b[c * nf + i] = r[c];
        }
    }
    solver.solve_in_place(&mut b, 3).map_err(|e| not_spd(&e))?;
    Ok((0..nf)
        .map(|i| Vec3::new(b[i], b[nf + i], b[2 * nf + i]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Assembling on the current positions given explicitly is the same solve, bit for
    /// bit; positions of the wrong length are refused; other positions give other
    /// weights and so another (still finite) solution.
    #[test]
    fn operator_positions_default_to_the_current_ones() {
        let mesh = crate::scenes::icosphere(3);
        let free: Vec<bool> = mesh.positions.iter().map(|p| p.z > 0.6).collect();
        assert!(free.iter().any(|&f| f));
        let solve = |positions: Option<&[Vec3]>| {
            let mut m = mesh.clone();
            polyharmonic_fair_on(&mut m, positions, &free, 3, PolyharmonicOperator::ROBUST)
                .map(|()| m.positions)
        };
        let plain = solve(None).expect("solve");
        assert_eq!(solve(Some(&mesh.positions)).expect("solve"), plain);
        assert!(solve(Some(&mesh.positions[1..])).is_err());
        let flat: Vec<Vec3> = mesh
            .positions
            .iter()
            .zip(&free)
            .map(|(p, &f)| if f { Vec3::new(p.x, p.y, 0.6) } else { *p })
            .collect();
        let other = solve(Some(&flat)).expect("solve");
        assert_ne!(other, plain);
        assert!(other.iter().flatten().all(|c| c.is_finite()));
    }
}
