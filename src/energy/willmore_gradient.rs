//! The consistent Willmore energy `W_h` of Hildebrandt & Polthier with its exact gradient
//! `∂W_h/∂X` (DESIGN §3), for the flow to minimise.
//!
//! ```text
//! W_h(X) = ¼ Σ_{i∈U} m_i |𝐇_i|²,     𝐇 = −Φ Y  (hp)   or   𝐇 = −½(Φ + Φᵀ) Y  (hp-sym),
//! Y = S X,   Φ_ij = K_ij / Z_i,   K_ij = max(0, 1 − d_ij/r),   Z_i = Σ_k m_k K_ik,
//! ```
//!
//! with S the cotan stiffness matrix, m the lumped masses, d_ij = |x_j − x_i| and U the
//! vertices the boundary rule admits (no boundary vertex within r, `Z_i > 0`; DESIGN §2). The
//! value is that of [`crate::energy::willmore::willmore_energy`] with the lumped mass and the
//! same radius (checked in `tests/energy_gradient.rs`).
//!
//! # Radius
//!
//! [`RadiusMode::Fixed`] keeps r as given. [`RadiusMode::TiedToArea`] ties it to the current
//! size, `r(X) = r₀·√(A(X)/A₀)` with A the total area (A₀, r₀ at construction), and the
//! gradient goes through A: then `W_h(sX) = W_h(X)` exactly, as for the smooth W, and a flow
//! cannot lower the energy by shrinking the surface (DESIGN §4, lesson 2). This is what
//! [`crate::flow::ConsistentMonitor`] does with the default reference length.
//!
//! # Reverse mode
//!
//! With `P_i = Σ_j K_ij Y_j`, `𝐇_i = −P_i/Z_i` (hp), `G_i = ∂W/∂𝐇_i = ½ m_i 𝐇_i` (i ∈ U):
//!
//! ```text
//! P̄_i = −G_i/Z_i,   Z̄_i = G_i·P_i/Z_i²,   Ȳ_j = Σ_i K_ij P̄_i,   m̄_j = ¼|𝐇_j|²[j∈U] + Σ_i K_ij Z̄_i,
//! c_ij = P̄_i·Y_j + Z̄_i m_j          (the adjoint of K_ij through row i),
//! x̄_i += Σ_j (c_ij + c_ji) (x_j − x_i)/(r d_ij),    r̄ = Σ_{i≠j} c_ij d_ij / r²,
//! ```
//!
//! then `r̄ → Ā = r̄·r/(2A)` (tied radius only), and Ȳ, m̄, Ā back through the per-face half
//! cotangents and areas with [`face_cotangents_and_area_adjoint`](crate::energy::cotan_willmore::face_cotangents_and_area_adjoint) (the same per-face
//! adjoint as the cotan energy). For hp-sym, `𝐇_i = −½(P_i/Z_i + Q_i)` with
//! `Q_i = Σ_j K_ij V_j`, `V_j = Y_j/Z_j`; then `Q̄_i = −½G_i`, `V̄ = K Q̄`, which adds
//! `V̄_j/Z_j` to Ȳ_j, `−V̄_j·V_j/Z_j` to Z̄_j and `Q̄_i·V_j` to c_ij.
//!
//! K symmetric makes every backward sum a row gather: vertex i collects `K_ij P̄_j`,
//! `K_ij Z̄_j` and its own position adjoint from its neighbours' values, so the pass is
//! parallel over rows with no scatter, no atomics and no per-row allocation, and it is
//! deterministic. The energy is smooth except where some `d_ij = r` exactly (the hats'
//! kink; the set U changes there too) and where two vertices coincide.
//!
//! # Cost
//!
//! One evaluation rebuilds the uniform grid of the hats ([`PointGrid`]) for the current
//! positions (a counting sort, O(n)), then runs the hats' own kernel pass for `P` and `Z`
//! (two passes for hp-sym). The gradient adds one row-gather pass over the same
//! neighbourhoods (two for hp-sym: `V̄ = K Q̄` first) and O(faces) work; the measured cost
//! of value and gradient is reported by `examples/energy_choice.rs`.

use super::cotan_willmore::{
    corner_gradients_into, face_cotangents_and_areas, gather_corners, star_area_and_y,
};
use super::willmore::{MassKind, WillmoreOptions};
use crate::mesh::{
    all_finite,
    topology::{compact_faces, VertexStars},
};
use crate::operators::boundary::boundary_vertices;
use crate::operators::grid::{HatKernel, PointGrid, SimdLevel, SlotFlags, NOT_IN_GRID};
use crate::operators::laplacian::{check_mesh, LaplacianKind};
use crate::operators::radius::{RadiusRule, ReferenceLength};
use crate::{Error, Result, TriMesh, Vec3};
use rayon::prelude::*;

/// How the hat radius follows the positions during a flow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RadiusMode {
    /// r stays as given.
    #[default]
    Fixed,
    /// `r(X) = r₀·√(A(X)/A₀)`: scale invariant, differentiated through the area A.
    TiedToArea,
}

impl RadiusMode {
    /// `fixed` or `area-tied`.
    pub fn name(&self) -> &'static str {
        match self {
            RadiusMode::Fixed => "fixed",
            RadiusMode::TiedToArea => "area-tied",
        }
    }

    /// The mode [`crate::flow::ConsistentMonitor`] uses for a radius rule: tied to the area
    /// when the rule's reference length is the default `√(area/4π)`, fixed otherwise.
    pub fn for_rule(rule: &RadiusRule) -> RadiusMode {
        match rule {
            RadiusRule::Scaled {
                reference_length: ReferenceLength::SphereEquivalent,
                ..
            } => RadiusMode::TiedToArea,
            _ => RadiusMode::Fixed,
        }
    }
}

/// What the last evaluation saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HatEvaluation {
    /// The hat radius r used.
    pub radius: f64,
    /// Total area A (of the non-degenerate faces, the area the masses sum to).
    pub area: f64,
    /// Vertices in U (entering the energy).
    pub vertices_used: usize,
    /// Referenced vertices left out by the boundary rule.
    pub vertices_left_out: usize,
    /// Mean number of vertices within r (the vertex itself included).
    pub mean_neighbours: f64,
}

/// Per-slot values of the hats' passes, in the grid's slot order (separate columns so the
/// loops over neighbours read contiguous memory).
#[derive(Clone, Debug, Default)]
struct SlotColumns {
    x: [Vec<f64>; 3],
    y: [Vec<f64>; 3],
    m: Vec<f64>,
    /// `Y/Z` (hp-sym).
    v: [Vec<f64>; 3],
    /// Normaliser Z.
    z: Vec<f64>,
    /// `P = K Y`.
    p: [Vec<f64>; 3],
    /// `Q = K V` (hp-sym).
    q: [Vec<f64>; 3],
    /// 𝐇.
    h: Vec<Vec3>,
    used: Vec<bool>,
    p_bar: [Vec<f64>; 3],
    z_bar: Vec<f64>,
    q_bar: [Vec<f64>; 3],
    /// Row-gather results: Ȳ (3), Σ_j K_ij Z̄_j, x̄ (3), Σ_j c_ij d_ij.
    gathered: Vec<[f64; 8]>,
    /// Per slot: a referenced boundary vertex lies within r (the boundary rule).
    touches: SlotFlags,
    /// Kernel sums of the forward pass: `K Y` and `K m` (hp), then `K V` (hp-sym).
    sums4: Vec<([f64; 4], u32)>,
    /// Three-column kernel sums: `K V` (hp-sym forward) and `K Q̄` (hp-sym backward).
    sums3: Vec<([f64; 3], u32)>,
    /// hp-sym: `V̄/Z` per slot.
    v_bar_over_z: Vec<[f64; 3]>,
}

impl SlotColumns {
    /// Size the columns for `len` slots: those of the forward pass, the hp-sym ones only
    /// when `symmetric`, the adjoints only when `backward` (a value-only user such as the
    /// flow's monitor never allocates them). A no-op once sized.
    fn resize(&mut self, len: usize, symmetric: bool, backward: bool) {
        let forward = self
            .x
            .iter_mut()
            .chain(self.y.iter_mut())
            .chain(self.p.iter_mut())
            .chain([&mut self.m, &mut self.z]);
        for c in forward {
            c.resize(len, 0.0);
        }
        self.h.resize(len, Vec3::zeros());
        self.used.resize(len, false);
        if symmetric {
            for c in self.v.iter_mut().chain(self.q.iter_mut()) {
                c.resize(len, 0.0);
            }
        }
        if backward {
            for c in self.p_bar.iter_mut().chain([&mut self.z_bar]) {
                c.resize(len, 0.0);
            }
            if symmetric {
                for c in self.q_bar.iter_mut() {
                    c.resize(len, 0.0);
                }
            }
            self.gathered.resize(len, [0.0; 8]);
        }
    }
}

/// `W_h` (lumped mass, hp or hp-sym) of one connectivity with its evaluation buffers and
/// exact gradient. Build once, then evaluate at any positions with the same number of
/// vertices.
#[derive(Clone, Debug)]
pub struct ConsistentWillmore {
    kind: LaplacianKind,
    mode: RadiusMode,
    radius0: f64,
    area0: f64,
    faces: Vec<[u32; 3]>,
    /// Corners `3f + k` around each vertex.
    stars: VertexStars,
    referenced: Vec<bool>,
    num_referenced: usize,
    /// Referenced boundary vertices.
    boundary: Vec<usize>,
    face_cot: Vec<[f64; 3]>,
    face_area: Vec<f64>,
    corner_grad: Vec<[Vec3; 3]>,
    mass: Vec<f64>,
    y: Vec<Vec3>,
    centres: Vec<[f64; 3]>,
    slots: SlotColumns,
    grid: Option<PointGrid>,
    last: HatEvaluation,
}

impl ConsistentWillmore {
    /// The energy of `mesh`'s connectivity with operator `kind` (`Hp` or `HpSym`) and hat
    /// radius `radius` at the mesh's current positions; with [`RadiusMode::TiedToArea`] the
    /// radius then follows `√(area)` from there.
    ///
    /// Errors ([`Error::BadInput`]) for another operator kind, a radius that is not positive
    /// and finite, a mesh the operators refuse ([`check_mesh`]), or (tied radius) a mesh
    /// without area.
    pub fn new(mesh: &TriMesh, kind: LaplacianKind, radius: f64, mode: RadiusMode) -> Result<Self> {
        Self::with_boundary(mesh, kind, radius, mode, None)
    }

    /// As [`ConsistentWillmore::new`], with `is_boundary` the mesh's boundary vertices when
    /// the caller knows them already ([`crate::mesh::Topology::is_boundary_vertex`]: at
    /// 655k vertices recomputing them is an edge sort of a third of a second); `None`
    /// computes them.
    pub fn with_boundary(
        mesh: &TriMesh,
        kind: LaplacianKind,
        radius: f64,
        mode: RadiusMode,
        is_boundary: Option<&[bool]>,
    ) -> Result<Self> {
        if !kind.uses_hats() {
            return Err(Error::BadInput(format!(
                "the exact W_h gradient is implemented for hp and hp-sym, not {kind}"
            )));
        }
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(Error::BadInput(format!(
                "hat radius must be positive and finite, got {radius}"
            )));
        }
        check_mesh(mesh)?;
        let n = mesh.num_vertices();
        let stars = VertexStars::build(n, &mesh.faces)?;
        let referenced: Vec<bool> = (0..n).map(|v| stars.is_used(v)).collect();
        let num_referenced = referenced.iter().filter(|&&r| r).count();
        let computed;
        let is_boundary = match is_boundary.filter(|b| b.len() == n) {
            Some(known) => known,
            None => {
                computed = boundary_vertices(mesh);
                &computed[..]
            }
        };
        let boundary: Vec<usize> = (0..n)
            .filter(|&v| is_boundary[v] && referenced[v])
            .collect();
        let nf = mesh.num_faces();
        let mut energy = ConsistentWillmore {
            kind,
            mode,
            radius0: radius,
            area0: 0.0,
            faces: compact_faces(&mesh.faces)?,
            stars,
            referenced,
            num_referenced,
            boundary,
            face_cot: vec![[0.0; 3]; nf],
            face_area: vec![0.0; nf],
            // Sized by the first gradient evaluation.
            corner_grad: Vec::new(),
            mass: vec![0.0; n],
            y: vec![Vec3::zeros(); n],
            centres: Vec::new(),
            slots: SlotColumns::default(),
            grid: None,
            last: HatEvaluation::default(),
        };
        energy
            .slots
            .resize(num_referenced, kind == LaplacianKind::HpSym, false);
        energy.faces_and_vertices(&mesh.positions);
        let area0: f64 = energy.face_area.iter().sum();
        if mode == RadiusMode::TiedToArea && !(area0 > 0.0 && area0.is_finite()) {
            return Err(Error::BadInput(format!(
                "a hat radius tied to the area needs a mesh with area (got {area0})"
            )));
        }
        energy.area0 = area0;
        Ok(energy)
    }

    /// The energy with the operator and radius rule of `options` (lumped mass only): the rule
    /// is evaluated on `mesh` (its h and area, as [`crate::operators::Laplacian::new`] does)
    /// and the radius is tied to the area when the rule's reference length is the default
    /// `√(area/4π)` ([`RadiusMode::for_rule`]), exactly like the monitored figure of
    /// [`crate::flow::ConsistentMonitor`].
    pub fn from_options(mesh: &TriMesh, options: &WillmoreOptions) -> Result<Self> {
        if options.mass != MassKind::Lumped {
            return Err(Error::BadInput(
                "the exact W_h gradient is implemented for the lumped mass only".into(),
            ));
        }
        check_mesh(mesh)?;
        let rule = options.laplacian.radius;
        let radius = rule.try_radius(mesh)?;
        Self::new(
            mesh,
            options.laplacian.kind,
            radius,
            RadiusMode::for_rule(&rule),
        )
    }

    /// The operator (`Hp` or `HpSym`).
    pub fn kind(&self) -> LaplacianKind {
        self.kind
    }

    /// How the radius follows the positions.
    pub fn radius_mode(&self) -> RadiusMode {
        self.mode
    }

    /// The radius at construction, r₀.
    pub fn initial_radius(&self) -> f64 {
        self.radius0
    }

    /// The triangles (the connectivity the energy was built for), with the mesh's index
    /// type (a copy: the energy keeps them with 32-bit indices).
    pub fn faces(&self) -> Vec<[usize; 3]> {
        self.faces.iter().map(|f| f.map(|v| v as usize)).collect()
    }

    /// Number of vertices the energy is defined for.
    pub fn num_vertices(&self) -> usize {
        self.mass.len()
    }

    /// Radius, area, used vertices and neighbour count of the last evaluation.
    pub fn last_evaluation(&self) -> &HatEvaluation {
        &self.last
    }

    /// Free what only an evaluation in progress needs: the spatial grid and the kernel
    /// sums (about 90 bytes a vertex), rebuilt by the next evaluation. For a caller that
    /// evaluates once and then keeps the energy while other large work runs (the monitor
    /// between the input's value and the first step); [`ConsistentWillmore::last_evaluation`]
    /// is kept, [`ConsistentWillmore::last_mean_curvature`] then reads zeros.
    pub fn release_pass_buffers(&mut self) {
        self.grid = None;
        self.slots.sums4 = Vec::new();
        self.slots.sums3 = Vec::new();
    }

    /// Mean curvature vectors 𝐇 of the last evaluation, in vertex order (zero for
    /// unreferenced vertices), and which vertices entered the energy.
    pub fn last_mean_curvature(&self) -> (Vec<Vec3>, Vec<bool>) {
        let n = self.num_vertices();
        let mut h = vec![Vec3::zeros(); n];
        let mut used = vec![false; n];
        if let Some(grid) = &self.grid {
            for (s, &v) in grid.order().iter().enumerate() {
                h[v] = self.slots.h[s];
                used[v] = self.slots.used[s];
            }
        }
        (h, used)
    }

    /// `W_h` at positions `x`; NaN if a coordinate is not finite or the radius cannot be
    /// evaluated (a tied radius on a mesh that lost its area).
    ///
    /// # Panics
    /// If `x.len()` differs from the number of vertices.
    pub fn value(&mut self, x: &[Vec3]) -> f64 {
        assert_eq!(x.len(), self.num_vertices(), "one position per vertex");
        if !all_finite(x) {
            return f64::NAN;
        }
        self.forward(x)
    }

    /// `W_h` at positions `x`, and its gradient written to `gradient` (every entry
    /// overwritten; zero where the energy does not depend on a vertex). NaN (and a zero
    /// gradient) where [`ConsistentWillmore::value`] is NaN.
    ///
    /// # Panics
    /// If `x.len()` or `gradient.len()` differs from the number of vertices.
    pub fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64 {
        assert_eq!(x.len(), self.num_vertices(), "one position per vertex");
        assert_eq!(
            gradient.len(),
            self.num_vertices(),
            "one gradient per vertex"
        );
        let energy = if all_finite(x) {
            self.forward(x)
        } else {
            f64::NAN
        };
        if !energy.is_finite() {
            gradient.iter_mut().for_each(|g| *g = Vec3::zeros());
            return energy;
        }
        self.backward(x, gradient);
        energy
    }

    /// Per-face half cotangents and areas, per-vertex masses and `Y = S X`.
    fn faces_and_vertices(&mut self, x: &[Vec3]) {
        let faces = &self.faces;
        face_cotangents_and_areas(x, faces, &mut self.face_cot, &mut self.face_area);
        let (face_cot, face_area) = (&self.face_cot, &self.face_area);
        let stars = &self.stars;
        self.mass
            .par_iter_mut()
            .zip(self.y.par_iter_mut())
            .enumerate()
            .for_each(|(i, (mass, y))| {
                let (area, s) = star_area_and_y(x, faces, stars, face_cot, face_area, i);
                *mass = area / 3.0;
                *y = s;
            });
    }

    /// The radius at total area `area`.
    fn radius_at(&self, area: f64) -> f64 {
        match self.mode {
            RadiusMode::Fixed => self.radius0,
            RadiusMode::TiedToArea => self.radius0 * (area / self.area0).sqrt(),
        }
    }

    /// `W_h` at positions `x` with the hat radius `radius` given explicitly (whatever the
    /// [`RadiusMode`]; no gradient): what [`crate::flow::ConsistentMonitor`] evaluates at
    /// every step, with this energy's buffers reused (no allocation after the first call).
    /// NaN if a referenced vertex's coordinate is not finite or `radius` is not positive
    /// and finite (unreferenced vertices are ignored, as by
    /// [`crate::energy::willmore::willmore_energy`]).
    ///
    /// # Panics
    /// If `x.len()` differs from the number of vertices.
    pub fn value_at_radius(&mut self, x: &[Vec3], radius: f64) -> f64 {
        assert_eq!(x.len(), self.num_vertices(), "one position per vertex");
        let finite = x
            .par_iter()
            .zip(self.referenced.par_iter())
            .all(|(p, &r)| !r || p.iter().all(|c| c.is_finite()));
        if !(finite && radius > 0.0 && radius.is_finite()) {
            return f64::NAN;
        }
        self.forward_at(x, Some(radius))
    }

    /// Forward pass: everything the backward pass needs, and the energy.
    fn forward(&mut self, x: &[Vec3]) -> f64 {
        self.forward_at(x, None)
    }

    /// [`ConsistentWillmore::forward`] at the radius given, or (`None`) the mode's.
    // Columns are indexed by slot and coordinate side by side.
    #[allow(clippy::needless_range_loop)]
    fn forward_at(&mut self, x: &[Vec3], radius: Option<f64>) -> f64 {
        self.faces_and_vertices(x);
        let area: f64 = self.face_area.iter().sum();
        let r = radius.unwrap_or_else(|| self.radius_at(area));
        // The grid is rebuilt in its own buffers (no allocation once they are large enough).
        let built = match self.grid.as_mut() {
            Some(grid) => grid.rebuild(x, Some(&self.referenced), r),
            None => PointGrid::build(x, Some(&self.referenced), r).map(|g| {
                self.grid = Some(g);
            }),
        };
        let Some(grid) = self.grid.as_ref().filter(|_| built.is_ok()) else {
            self.grid = None;
            return f64::NAN;
        };
        debug_assert_eq!(grid.len(), self.num_referenced);
        let kernel = HatKernel::new(r);
        self.centres.clear();
        self.centres
            .extend(self.boundary.iter().map(|&v| [x[v].x, x[v].y, x[v].z]));
        let sl = &mut self.slots;
        grid.reached_by_into(&kernel, &self.centres, &mut sl.touches);

        let order = grid.order();
        for c in 0..3 {
            fill(&mut sl.x[c], order, |v| x[v][c]);
            fill(&mut sl.y[c], order, |v| self.y[v][c]);
        }
        fill(&mut sl.m, order, |v| self.mass[v]);
        let mut sums = std::mem::take(&mut sl.sums4);
        grid.kernel_sums_all_into(&kernel, &[&sl.y[0], &sl.y[1], &sl.y[2], &sl.m], &mut sums);
        let mut neighbours = 0u64;
        for (s, (k, count)) in sums.iter().enumerate() {
            for c in 0..3 {
                sl.p[c][s] = k[c];
            }
            sl.z[s] = k[3];
            neighbours += *count as u64;
        }
        sl.sums4 = sums;
        let symmetric = self.kind == LaplacianKind::HpSym;
        if symmetric {
            for c in 0..3 {
                let (v, y, z) = (&mut sl.v[c], &sl.y[c], &sl.z);
                v.par_iter_mut()
                    .zip(y.par_iter().zip(z.par_iter()))
                    .for_each(|(v, (&y, &z))| *v = if z > 0.0 { y / z } else { 0.0 });
            }
            let mut sums = std::mem::take(&mut sl.sums3);
            grid.kernel_sums_all_into(&kernel, &[&sl.v[0], &sl.v[1], &sl.v[2]], &mut sums);
            for (s, (k, _)) in sums.iter().enumerate() {
                for c in 0..3 {
                    sl.q[c][s] = k[c];
                }
            }
            sl.sums3 = sums;
        }
        let mut energy = 0.0;
        let mut used_count = 0;
        for s in 0..grid.len() {
            let z = sl.z[s];
            let used = !sl.touches.get(s) && z > 0.0;
            let h = if z > 0.0 {
                let p = Vec3::new(sl.p[0][s], sl.p[1][s], sl.p[2][s]);
                if symmetric {
                    let q = Vec3::new(sl.q[0][s], sl.q[1][s], sl.q[2][s]);
                    -0.5 * (p / z + q)
                } else {
                    -p / z
                }
            } else {
                Vec3::zeros()
            };
            sl.h[s] = h;
            sl.used[s] = used;
            if used {
                energy += 0.25 * sl.m[s] * h.norm_squared();
                used_count += 1;
            }
        }
        self.last = HatEvaluation {
            radius: r,
            area,
            vertices_used: used_count,
            vertices_left_out: self.num_referenced - used_count,
            mean_neighbours: if grid.is_empty() {
                0.0
            } else {
                neighbours as f64 / grid.len() as f64
            },
        };
        energy
    }

    /// Reverse pass after [`ConsistentWillmore::forward`].
    // Columns are indexed by slot and coordinate side by side.
    #[allow(clippy::needless_range_loop)]
    fn backward(&mut self, x: &[Vec3], gradient: &mut [Vec3]) {
        let Some(grid) = self.grid.as_ref() else {
            gradient.iter_mut().for_each(|g| *g = Vec3::zeros());
            return;
        };
        let r = self.last.radius;
        let symmetric = self.kind == LaplacianKind::HpSym;
        let sl = &mut self.slots;
        // Adjoints of P, Z (and Q) per row.
        let len = grid.len();
        sl.resize(len, symmetric, true);
        self.corner_grad
            .resize(self.faces.len(), [Vec3::zeros(); 3]);
        for s in 0..len {
            let (z, m) = (sl.z[s], sl.m[s]);
            let (mut pb, mut zb, mut qb) = (Vec3::zeros(), 0.0, Vec3::zeros());
            if sl.used[s] {
                let g = sl.h[s] * (0.5 * m);
                let p = Vec3::new(sl.p[0][s], sl.p[1][s], sl.p[2][s]);
                let f = if symmetric { 0.5 } else { 1.0 };
                pb = -g * (f / z);
                zb = f * g.dot(&p) / (z * z);
                if symmetric {
                    qb = -0.5 * g;
                }
            }
            for c in 0..3 {
                sl.p_bar[c][s] = pb[c];
                if symmetric {
                    sl.q_bar[c][s] = qb[c];
                }
            }
            sl.z_bar[s] = zb;
        }
        let kernel = HatKernel::new(r);
        // hp-sym: V̄ = K Q̄, then V = Y/Z passes it on to Y and Z.
        if symmetric {
            let mut sums = std::mem::take(&mut sl.sums3);
            grid.kernel_sums_all_into(
                &kernel,
                &[&sl.q_bar[0], &sl.q_bar[1], &sl.q_bar[2]],
                &mut sums,
            );
            let mut direct = std::mem::take(&mut sl.v_bar_over_z);
            direct.clear();
            direct.resize(len, [0.0; 3]);
            for (s, (vb, _)) in sums.iter().enumerate() {
                let z = sl.z[s];
                if z > 0.0 {
                    direct[s] = [vb[0] / z, vb[1] / z, vb[2] / z];
                    sl.z_bar[s] -=
                        (vb[0] * sl.v[0][s] + vb[1] * sl.v[1][s] + vb[2] * sl.v[2][s]) / z;
                }
            }
            sl.sums3 = sums;
            sl.v_bar_over_z = direct;
        }
        gather_all(grid, sl, r, symmetric);
        let r_bar: f64 = sl.gathered.iter().map(|g| g[7]).sum::<f64>() / (r * r);
        let area_bar = match self.mode {
            RadiusMode::Fixed => 0.0,
            RadiusMode::TiedToArea => r_bar * r / (2.0 * self.last.area),
        };
        // Vertex adjoints in slot order: Ȳ and m̄.
        for (s, g) in sl.gathered.iter_mut().enumerate() {
            if symmetric {
                for c in 0..3 {
                    g[c] += sl.v_bar_over_z[s][c];
                }
            }
            if sl.used[s] {
                g[3] += 0.25 * sl.h[s].norm_squared();
            }
        }
        // Per face: through Y = S X (cotangents, direct term) and the masses and area.
        let slot_of = grid.slot_of();
        let gathered = &sl.gathered;
        corner_gradients_into(
            x,
            &self.faces,
            &self.face_cot,
            &self.face_area,
            &mut self.corner_grad,
            |face| {
                let t = face.map(|v| &gathered[slot_of[v]]);
                let yb = |k: usize| Vec3::new(t[k][0], t[k][1], t[k][2]);
                let a_bar = area_bar + (t[0][3] + t[1][3] + t[2][3]) / 3.0;
                ([yb(0), yb(1), yb(2)], a_bar)
            },
        );
        let (stars, corner_grad) = (&self.stars, &self.corner_grad);
        gradient.par_iter_mut().enumerate().for_each(|(i, g)| {
            let mut s = gather_corners(stars, corner_grad, i);
            let slot = slot_of[i];
            if slot != NOT_IN_GRID {
                let t = &gathered[slot];
                s += Vec3::new(t[4], t[5], t[6]);
            }
            *g = s;
        });
    }
}

/// `col[s] = value(order[s])` in parallel.
fn fill(col: &mut [f64], order: &[usize], value: impl Fn(usize) -> f64 + Sync) {
    col.par_iter_mut()
        .zip(order.par_iter())
        .for_each(|(c, &v)| *c = value(v));
}

/// The backward row gather for every slot, in parallel chunks (see [`gather_rows`]).
fn gather_all(grid: &PointGrid, sl: &mut SlotColumns, r: f64, symmetric: bool) {
    let mut gathered = std::mem::take(&mut sl.gathered);
    let cols: &SlotColumns = sl;
    const ROWS: usize = 128;
    let avx2 = SimdLevel::detect() >= SimdLevel::Avx2;
    gathered
        .par_chunks_mut(ROWS)
        .enumerate()
        .for_each(|(c, out)| match (avx2, symmetric) {
            (true, false) => gather_rows::<false, true>(grid, cols, r, ROWS * c, out),
            (true, true) => gather_rows::<true, true>(grid, cols, r, ROWS * c, out),
            (false, false) => gather_rows::<false, false>(grid, cols, r, ROWS * c, out),
            (false, true) => gather_rows::<true, false>(grid, cols, r, ROWS * c, out),
        });
    sl.gathered = gathered;
}

/// Number of gather columns.
const NC: usize = 17;

/// The neighbour columns of the gather, in the order the loops read them: x (3), Y (3),
/// m, P̄ (3), Z̄, and for hp-sym V (3), Q̄ (3).
fn gather_columns(c: &SlotColumns) -> [&[f64]; NC] {
    [
        &c.x[0],
        &c.x[1],
        &c.x[2],
        &c.y[0],
        &c.y[1],
        &c.y[2],
        &c.m,
        &c.p_bar[0],
        &c.p_bar[1],
        &c.p_bar[2],
        &c.z_bar,
        &c.v[0],
        &c.v[1],
        &c.v[2],
        &c.q_bar[0],
        &c.q_bar[1],
        &c.q_bar[2],
    ]
}

/// For slots `first..first + out.len()`: `Σ_j K_ij P̄_j` (3), `Σ_j K_ij Z̄_j`, the hats'
/// position adjoint `Σ_j (c_ij + c_ji)(x_j − x_i)/(r d_ij)` (3) and `Σ_j c_ij d_ij`, with
/// `c_ij = P̄_i·Y_j + Z̄_i m_j (+ Q̄_i·V_j)`. `AVX2`: the runs go through
/// [`avx2::gather_run`] (the caller checked the CPU); otherwise [`gather_lane`] per slot.
fn gather_rows<const SYM: bool, const AVX2: bool>(
    grid: &PointGrid,
    c: &SlotColumns,
    r: f64,
    first: usize,
    out: &mut [[f64; 8]],
) {
    let cols = gather_columns(c);
    let ncols = if SYM { NC } else { 11 };
    let inv_r = 1.0 / r;
    let gather = |runs: &[(usize, usize)], own: &[f64; NC], acc: &mut [f64; 8]| {
        for &(a, b) in runs {
            #[cfg(target_arch = "x86_64")]
            if AVX2 {
                // SAFETY: `gather_all` chooses AVX2 only where `SimdLevel::detect` found AVX2
                // and FMA; a ≤ b ≤ the columns' length (slots of the grid).
                unsafe { avx2::gather_run::<SYM>(&cols, own, inv_r, a, b, acc) };
                continue;
            }
            for j in a..b {
                gather_lane::<SYM>(&cols, own, inv_r, j, acc);
            }
        }
    };
    // The query's runs are collected first (a query has at most (2·3 + 2)² = 64 of them:
    // cells r/3 wide or wider), in a stack buffer that is drained in order whenever it
    // fills, so nothing is allocated and the summation order is the runs' order.
    const RUNS: usize = 64;
    let mut runs = [(0usize, 0usize); RUNS];
    for (k, o) in out.iter_mut().enumerate() {
        let s = first + k;
        let own: [f64; NC] = std::array::from_fn(|q| if q < ncols { cols[q][s] } else { 0.0 });
        let mut acc = [0.0; 8];
        let mut len = 0;
        grid.for_each_run([own[0], own[1], own[2]], r, |a, b| {
            if len == RUNS {
                gather(&runs, &own, &mut acc);
                len = 0;
            }
            runs[len] = (a, b);
            len += 1;
        });
        gather(&runs[..len], &own, &mut acc);
        for e in &mut acc[4..7] {
            *e *= inv_r;
        }
        *o = acc;
    }
}

/// One neighbour j of the row with values `own`: adds `K_ij P̄_j` (3), `K_ij Z̄_j`,
/// `(c_ij + c_ji)(x_j − x_i)/d_ij` (3; times 1/r later) and `c_ij d_ij` to `acc`.
#[inline(always)]
fn gather_lane<const SYM: bool>(
    cols: &[&[f64]; NC],
    own: &[f64; NC],
    inv_r: f64,
    j: usize,
    acc: &mut [f64; 8],
) {
    let nb = |q: usize| cols[q][j];
    let dx = nb(0) - own[0];
    let dy = nb(1) - own[1];
    let dz = nb(2) - own[2];
    let d2 = dx * dx + dy * dy + dz * dz;
    let d = d2.sqrt();
    let w = (1.0 - d * inv_r).max(0.0);
    if w <= 0.0 {
        return;
    }
    let mut cij = own[7] * nb(3) + own[8] * nb(4) + own[9] * nb(5) + own[10] * nb(6);
    let mut cji = nb(7) * own[3] + nb(8) * own[4] + nb(9) * own[5] + nb(10) * own[6];
    if SYM {
        cij += own[14] * nb(11) + own[15] * nb(12) + own[16] * nb(13);
        cji += nb(14) * own[11] + nb(15) * own[12] + nb(16) * own[13];
    }
    acc[0] += w * nb(7);
    acc[1] += w * nb(8);
    acc[2] += w * nb(9);
    acc[3] += w * nb(10);
    if d2 > 0.0 {
        let f = (cij + cji) / d;
        acc[4] += f * dx;
        acc[5] += f * dy;
        acc[6] += f * dz;
        acc[7] += cij * d;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{gather_lane, NC};
    use std::arch::x86_64::*;

    /// [`gather_lane`] for the slots `a..b`, four at a time (the remainder one by one).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; `a ≤ b ≤` the length of every column read (the
    /// first 11, all 17 with `SYM`).
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn gather_run<const SYM: bool>(
        cols: &[&[f64]; NC],
        own: &[f64; NC],
        inv_r: f64,
        a: usize,
        b: usize,
        acc: &mut [f64; 8],
    ) {
        let ncols = if SYM { NC } else { 11 };
        assert!(a <= b && cols[..ncols].iter().all(|c| b <= c.len()));
        let p: [*const f64; NC] = std::array::from_fn(|q| cols[q].as_ptr());
        let o: [__m256d; NC] = std::array::from_fn(|q| _mm256_set1_pd(own[q]));
        let one = _mm256_set1_pd(1.0);
        let zero = _mm256_setzero_pd();
        let ir = _mm256_set1_pd(inv_r);
        let tiny = _mm256_set1_pd(f64::MIN_POSITIVE);
        let mut s = [zero; 8];
        let mut j = a;
        macro_rules! ld {
            ($q:expr) => {
                _mm256_loadu_pd(p[$q].add(j))
            };
        }
        while j + 4 <= b {
            let dx = _mm256_sub_pd(ld!(0), o[0]);
            let dy = _mm256_sub_pd(ld!(1), o[1]);
            let dz = _mm256_sub_pd(ld!(2), o[2]);
            let d2 = _mm256_fmadd_pd(dx, dx, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dz, dz)));
            let d = _mm256_sqrt_pd(d2);
            let w = _mm256_max_pd(_mm256_fnmadd_pd(d, ir, one), zero);
            let mask = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_GT_OQ>(w, zero),
                _mm256_cmp_pd::<_CMP_GT_OQ>(d2, zero),
            );
            let inv_d = _mm256_and_pd(mask, _mm256_div_pd(one, _mm256_max_pd(d, tiny)));
            let (pbx, pby, pbz, zb) = (ld!(7), ld!(8), ld!(9), ld!(10));
            let mut cij = _mm256_fmadd_pd(
                o[7],
                ld!(3),
                _mm256_fmadd_pd(
                    o[8],
                    ld!(4),
                    _mm256_fmadd_pd(o[9], ld!(5), _mm256_mul_pd(o[10], ld!(6))),
                ),
            );
            let mut cji = _mm256_fmadd_pd(
                pbx,
                o[3],
                _mm256_fmadd_pd(
                    pby,
                    o[4],
                    _mm256_fmadd_pd(pbz, o[5], _mm256_mul_pd(zb, o[6])),
                ),
            );
            if SYM {
                cij = _mm256_fmadd_pd(
                    o[14],
                    ld!(11),
                    _mm256_fmadd_pd(o[15], ld!(12), _mm256_fmadd_pd(o[16], ld!(13), cij)),
                );
                cji = _mm256_fmadd_pd(
                    ld!(14),
                    o[11],
                    _mm256_fmadd_pd(ld!(15), o[12], _mm256_fmadd_pd(ld!(16), o[13], cji)),
                );
            }
            let f = _mm256_mul_pd(_mm256_add_pd(cij, cji), inv_d);
            s[0] = _mm256_fmadd_pd(w, pbx, s[0]);
            s[1] = _mm256_fmadd_pd(w, pby, s[1]);
            s[2] = _mm256_fmadd_pd(w, pbz, s[2]);
            s[3] = _mm256_fmadd_pd(w, zb, s[3]);
            s[4] = _mm256_fmadd_pd(f, dx, s[4]);
            s[5] = _mm256_fmadd_pd(f, dy, s[5]);
            s[6] = _mm256_fmadd_pd(f, dz, s[6]);
            s[7] = _mm256_fmadd_pd(cij, _mm256_and_pd(mask, d), s[7]);
            j += 4;
        }
        let mut lanes = [0.0f64; 4];
        for q in 0..8 {
            _mm256_storeu_pd(lanes.as_mut_ptr(), s[q]);
            acc[q] += (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        }
        while j < b {
            gather_lane::<SYM>(cols, own, inv_r, j, acc);
            j += 1;
        }
    }
}
