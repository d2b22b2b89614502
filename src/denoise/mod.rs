//! Feature-preserving denoising: the default of `fair IN -o OUT`.
//!
//! Willmore flow and the linear bi-Laplacian step remove noise by lowering curvature
//! everywhere, real features included; on scans they move the surface farther from the
//! truth than the noise did (see `docs/fairing.md`). The default therefore separates
//! the two: it measures the noise, then removes that much and no more.
//!
//! 1. [`noise::noise_gauge`]: the noise level from the difference of the cotan and the
//!    consistent (Hildebrandt–Polthier) mean curvature vectors.
//! 2. [`plan_denoising`]: iterations and filter widths from the gauge (none on a clean
//!    mesh).
//! 3. Each iteration smooths a guide mesh ([`taubin`], Taubin 1995), filters the guide's
//!    face normals, bilaterally ([`normals`], Zheng et al. 2011) or, on a nearly flat guide
//!    with creases, with patch guidance ([`guided`], Zhang et al. 2015), and moves the vertices of
//!    the *input* to fit them ([`vertex_update`], Sun et al. 2007; at heavy noise after the
//!    bilateral filter its edge form, [`VertexUpdate::Edges`]): the guide's low-pass
//!    normals, sharpened at creases by the range weights, with the positions of the data
//!    (the guide's own positions shrink and are not kept).
//!
//! An iteration is kept only if it lowers the flow energy (the cotan Willmore energy by
//! default), so the energy reported at every step decreases, as in the flow; held
//! vertices (the boundary, unreferenced vertices) never move.

pub mod guided;
pub mod local;
pub mod noise;
pub mod normals;
pub mod taubin;
pub mod vertex_update;

use crate::flow::energy::{FlowEnergy, MonitorEnergy};
use crate::flow::interrupt::{halt_reason, Interrupt};
use crate::flow::monitor::{FlowObserver, StepKind, StepRecord};
use crate::flow::report::{FlowReport, PhaseTimings, StopReason};
use crate::mesh::measures::mean_edge_length;
use crate::mesh::Topology;
use crate::{Error, Result, TriMesh, Vec3};
use guided::{guided_filter, GuidedScratch, PatchEdges};
use noise::INFLATION_GUIDE_PASSES;
use normals::{bilateral_filter, mean_ring_distance, FaceGeometry, FaceRings, FilterWidths};
use serde::Serialize;
use std::time::{Duration, Instant};
use taubin::taubin_smooth;
use vertex_update::{update_vertices, update_vertices_along_edges, vertex_normals};

/// What the user can set; everything else follows from the noise gauge.
#[derive(Clone, Debug, Default)]
pub struct DenoiseOptions {
    /// The noise gauge in mean edge lengths, instead of measuring it.
    pub noise: Option<f64>,
    /// Number of iterations (filter + vertex update), instead of the schedule's.
    pub iterations: Option<usize>,
    /// Range width σ_r of the normal filter, instead of the schedule's.
    pub sigma_r: Option<f64>,
    /// Taubin pairs of the guide, instead of the schedule's.
    pub guide_passes: Option<usize>,
    /// Bilateral passes per iteration, instead of the schedule's.
    pub normal_passes: Option<usize>,
    /// Vertex-update passes per iteration, instead of the schedule's.
    pub vertex_passes: Option<usize>,
    /// The normal filter, instead of the one chosen from the guide's flatness.
    pub normal_filter: Option<NormalFilter>,
    /// The vertex update, instead of the one chosen with the normal filter.
    pub vertex_update: Option<VertexUpdate>,
    /// Wall-clock limit, checked between iterations.
    pub time_limit: Option<Duration>,
    /// A stop request from another thread.
    pub interrupt: Option<Interrupt>,
}

/// Which filter smooths the guide's face normals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalFilter {
    /// Bilateral filtering, range weights from the normals themselves ([`normals`]).
    Bilateral,
    /// Guided filtering, range weights from patch-consistent guidance normals ([`guided`]).
    Guided,
}

impl std::str::FromStr for NormalFilter {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "bilateral" => Ok(NormalFilter::Bilateral),
            "guided" => Ok(NormalFilter::Guided),
            other => Err(Error::BadInput(format!(
                "unknown normal filter {other:?} (bilateral or guided)"
            ))),
        }
    }
}

/// How the vertices are fitted to the filtered normals ([`vertex_update`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VertexUpdate {
    /// Every face towards the plane of its filtered normal ([`update_vertices`]).
    Faces,
    /// Every edge orthogonal to the mean of its ends' filtered vertex normals
    /// ([`update_vertices_along_edges`]).
    Edges,
}

impl std::str::FromStr for VertexUpdate {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "faces" => Ok(VertexUpdate::Faces),
            "edges" => Ok(VertexUpdate::Edges),
            other => Err(Error::BadInput(format!(
                "unknown vertex update {other:?} (faces or edges)"
            ))),
        }
    }
}

/// The parameters of one denoising run.
#[derive(Clone, Debug, Serialize)]
pub struct DenoisePlan {
    /// The noise gauge the schedule follows, in mean edge lengths: the measured (or given)
    /// gauge, raised to [`HEAVY_GAUGE`] × [`DenoisePlan::inflation_noise`] when the
    /// inflation noise is at least 1 ē and that is larger ([`plan_denoising`]).
    pub noise_gauge: f64,
    /// The gauge as measured ([`noise::noise_gauge`]) or given.
    pub measured_gauge: f64,
    /// The noise amplitude read from the edges' inflation ([`noise::inflation_noise`]), in
    /// mean edge lengths; 0 when not measured (a given gauge, or a clean mesh).
    pub inflation_noise: f64,
    /// The fraction of the vertices denoised as noisy: the noisy part's when only part of
    /// the mesh is ([`local::local_noise`]; then `local_weights` is set), 1 when the whole
    /// mesh is, 0 when it is clean.
    pub noisy_fraction: f64,
    /// Per vertex, the share of the denoised move it takes when only part of the mesh is
    /// noisy ([`local::LocalNoise::weights`]); `None`: every free vertex takes all of it.
    #[serde(skip)]
    pub local_weights: Option<Vec<f64>>,
    /// Iterations of guide + normal filter + vertex update (0: the mesh is left as it is).
    pub iterations: usize,
    /// Taubin λ|μ pairs of the guide of the first iteration.
    pub guide_passes: usize,
    /// Bilateral passes over the normals per iteration.
    pub normal_passes: usize,
    /// Range width σ_r of the normal filter (a distance between unit normals).
    pub sigma_r: f64,
    /// Vertex-update passes per iteration.
    pub vertex_passes: usize,
    /// Median distance between the normals of edge-adjacent faces of the guide
    /// ([`guide_flatness`]).
    pub guide_flatness: f64,
    /// Fraction of the guide's edges that are creases ([`GuideShape::crease_fraction`]).
    pub guide_crease_fraction: f64,
    /// The normal filter: guided on a flat creased guide, bilateral otherwise
    /// ([`plan_denoising`]).
    pub normal_filter: NormalFilter,
    /// The vertex update: along edges after the bilateral filter at heavy noise, by faces
    /// otherwise ([`plan_denoising`]).
    pub vertex_update: VertexUpdate,
    /// Mean edge length ē of the input.
    pub mean_edge_length: f64,
    /// The longest move of a vertex in one iteration, in mean edge lengths:
    /// [`MOVE_BOUND_FACTOR`] times the noise amplitude the plan reads ([`move_bound`]).
    /// Longer moves are shortened to it (a safeguard: faces far larger than ē turn the
    /// vertex update's planes into levers), which no benchmark case reaches.
    pub move_bound: f64,
    /// Wall-clock limit, checked between iterations.
    #[serde(skip)]
    pub time_limit: Option<Duration>,
    /// A stop request from another thread.
    #[serde(skip)]
    pub interrupt: Option<Interrupt>,
}

/// Below this gauge (in ē) the mesh is taken as clean and left as it is: the clean
/// benchmark meshes read 0.001–0.02, the armadillo scan 0.040 (its own fine detail); ±0.1 ē
/// of noise along the normals reads about 0.05, ±0.3 ē 0.10–0.12.
pub const CLEAN_GAUGE: f64 = 0.045;
/// The gauge of light noise (±0.3 ē along the normals).
pub const LIGHT_GAUGE: f64 = 0.11;
/// The gauge of heavy noise (±1 ē along the normals).
pub const HEAVY_GAUGE: f64 = 0.17;

/// A vertex moves at most this many times the noise amplitude the plan reads
/// ([`move_bound`]) in one iteration.
pub const MOVE_BOUND_FACTOR: f64 = 4.0;

/// The longest move of one iteration, in mean edge lengths, for the schedule's gauge `g`
/// and the inflation noise `inflation` (both in ē): [`MOVE_BOUND_FACTOR`] times the larger
/// of the two amplitude estimates. The gauge reads about 0.6× the standard deviation
/// a/√3 of uniform noise ±a up to ±0.5 ē (`docs/fairing.md`), so it stands for
/// a ≈ √3·g/0.6; beyond, where it saturates, the inflation noise reads a itself.
pub fn move_bound(g: f64, inflation: f64) -> f64 {
    MOVE_BOUND_FACTOR * (3f64.sqrt() * g / 0.6).max(inflation)
}

/// The largest factor by which heavy noise multiplies the heavy schedule's Taubin and
/// vertex passes (30): 180 passes, reached at about ±2.45 ē of inflation noise.
pub const MAX_HEAVY_SCALE: f64 = 6.0;

/// Below this [`guide_flatness`] the guide counts as flat at the mesh's resolution: its
/// faces are nearly coplanar with their neighbours, so averaging normals over a ring costs
/// little bias and the normal filter may run more passes ([`FLAT_BILATERAL_PASSES`]) or,
/// on a creased shape, use patch guidance. Measured on the benchmark's guides: 0.05–0.07 on
/// the CAD part (fandisk), 0.076–0.087 on the finely tessellated smooth bob, 0.094–0.126 on
/// the coarse or detailed meshes (spot, fertility, rocker-arm, armadillo), where a second or
/// third pass (and patch averages) flatten curvature.
pub const FLAT_GUIDE: f64 = 0.09;
/// An edge of the guide is a crease when its normal jump exceeds this multiple of the
/// median jump ([`GuideShape::crease_fraction`]).
pub const CREASE_JUMP: f64 = 6.0;
/// Above this [`GuideShape::crease_fraction`] a flat guide is creased (a CAD-like part) and
/// gets the guided filter. Measured on the benchmark's guides: 0.056–0.097 on fandisk,
/// at most 0.013 on the five smooth meshes (0.001–0.002 on bob).
pub const CREASED_GUIDE: f64 = 0.03;
/// Guided-filter passes per iteration (the bilateral schedule's count otherwise). Measured
/// on fandisk and bob (`docs/fairing.md`): 5 passes lower the RMS by a further 0.00–0.01 ē
/// but put the maximum distance above MeshLab's in 5 of the 8 noisy cases, 3 passes in 2.
pub const GUIDED_PASSES: usize = 3;
/// Bilateral passes per iteration on a flat guide without creases (bob): measured 0.75–0.79×
/// the best MeshLab smoother with 3 passes against 0.84–0.90× with the schedule's 1–2
/// (`docs/fairing.md`, third round); 4–6 passes lower the RMS by ≤ 0.02× more but raise
/// the maximum distance above MeshLab's.
pub const FLAT_BILATERAL_PASSES: usize = 3;

/// The schedule: from the noise gauge `g` (in ē) to the filter settings, piecewise linear
/// between the settings measured best on the benchmark (`docs/fairing.md`):
///
/// | gauge | Taubin pairs | normal passes | σ_r | vertex passes |
/// |---|---|---|---|---|
/// | < [`CLEAN_GAUGE`] | – (left as it is) | | | |
/// | [`CLEAN_GAUGE`] | 3 | 1 | 0.3 | 3 |
/// | [`LIGHT_GAUGE`] | 10 | 1 | 0.3 | 10 |
/// | ≥ [`HEAVY_GAUGE`] | 30 | 2 | 0.5 | 30 |
///
/// On a noisy mesh (gauge ≥ [`CLEAN_GAUGE`]) whose `inflation_noise` a
/// ([`noise::inflation_noise`], in ē; 0 when not measured) is at least 1, the gauge is
/// raised to `max(gauge, HEAVY_GAUGE · a)` and the Taubin and vertex passes are multiplied
/// by `min(a², MAX_HEAVY_SCALE)`: the gauge falls again beyond ±1 ē, the inflation does
/// not (`docs/fairing.md`, sixth round).
///
/// On a flat guide (`shape.flatness` below [`FLAT_GUIDE`]) the normal filter is the guided
/// one with [`GUIDED_PASSES`] passes when the guide is creased (`shape.crease_fraction`
/// above [`CREASED_GUIDE`]), else the bilateral one with [`FLAT_BILATERAL_PASSES`] passes.
///
/// The vertex update is the edge form ([`VertexUpdate::Edges`]) after the bilateral filter
/// from [`HEAVY_GAUGE`] on, the face form otherwise: measured on the benchmark
/// (`docs/fairing.md`, fourth round), the edge form at ±1 ē gives fertility 0.78× against
/// 0.83× and bob 0.69× against 0.74× (spot and armadillo within 0.01×), but below heavy
/// noise it is worse on spot and armadillo (±0.5 ē: 0.97× and 1.18× against 0.88× and
/// 1.09×), and on creased parts the mean of a crease vertex's normals rounds the crease
/// (fandisk 0.84–1.07×), so the guided filter keeps the face form.
pub fn plan_denoising(
    noise_gauge: f64,
    inflation_noise: f64,
    shape: GuideShape,
    mean_edge: f64,
    options: &DenoiseOptions,
) -> DenoisePlan {
    let measured = noise_gauge.max(0.0);
    let inflation = if inflation_noise.is_finite() && measured >= CLEAN_GAUGE {
        inflation_noise.max(0.0)
    } else {
        0.0
    };
    // Heavy noise, which the gauge under-reads: from ±1 ē of inflation noise on (the gauge
    // is monotone below; coarse clean meshes read up to 0.6 there, their guide's shrinking),
    // the gauge follows it, ±1 ē being the heavy gauge.
    let g = if inflation >= 1.0 {
        measured.max(HEAVY_GAUGE * inflation)
    } else {
        measured
    };
    let ramp = |lo: f64, hi: f64| ((g - lo) / (hi - lo)).clamp(0.0, 1.0);
    let (light, heavy) = (
        ramp(CLEAN_GAUGE, LIGHT_GAUGE),
        ramp(LIGHT_GAUGE, HEAVY_GAUGE),
    );
    // Passes: 3 → 10 up to light noise, 10 → 30 up to heavy noise, then growing with the
    // square of the inflation noise (the smoothing length of k passes grows like √k).
    let beyond = inflation.max(1.0).powi(2).min(MAX_HEAVY_SCALE);
    let passes = ((3.0 + 7.0 * light + 20.0 * heavy) * beyond).round() as usize;
    let flat = shape.flatness < FLAT_GUIDE;
    let normal_filter =
        options
            .normal_filter
            .unwrap_or(if flat && shape.crease_fraction > CREASED_GUIDE {
                NormalFilter::Guided
            } else {
                NormalFilter::Bilateral
            });
    let normal_passes = match normal_filter {
        NormalFilter::Guided => GUIDED_PASSES,
        NormalFilter::Bilateral if flat => FLAT_BILATERAL_PASSES,
        NormalFilter::Bilateral => (1.0 + heavy).round() as usize,
    };
    DenoisePlan {
        noise_gauge: g,
        measured_gauge: measured,
        inflation_noise: inflation,
        noisy_fraction: if g >= CLEAN_GAUGE { 1.0 } else { 0.0 },
        local_weights: None,
        iterations: options.iterations.unwrap_or(usize::from(g >= CLEAN_GAUGE)),
        guide_passes: options.guide_passes.unwrap_or(passes),
        normal_passes: options.normal_passes.unwrap_or(normal_passes),
        sigma_r: options.sigma_r.unwrap_or(0.3 + 0.2 * heavy),
        vertex_passes: options.vertex_passes.unwrap_or(passes),
        guide_flatness: shape.flatness,
        guide_crease_fraction: shape.crease_fraction,
        normal_filter,
        vertex_update: options.vertex_update.unwrap_or(
            if normal_filter == NormalFilter::Bilateral && g >= HEAVY_GAUGE {
                VertexUpdate::Edges
            } else {
                VertexUpdate::Faces
            },
        ),
        mean_edge_length: mean_edge,
        move_bound: move_bound(g, inflation),
        time_limit: options.time_limit,
        interrupt: options.interrupt.clone(),
    }
}

/// Measure the noise of `mesh` and plan the run ([`noise::noise_gauge`],
/// [`noise::inflation_noise`] on a noisy mesh, [`plan_denoising`]). A given gauge
/// (`options.noise`) is taken as it is, without the inflation. [`plan_with_guide`] with the
/// boundary vertices held.
pub fn plan(mesh: &TriMesh, topology: &Topology, options: &DenoiseOptions) -> Result<DenoisePlan> {
    plan_with_guide(mesh, topology, &topology.is_boundary_vertex, options).map(|(plan, _)| plan)
}

/// [`plan`] with the `held` vertices fixed in the Taubin guide, and that guide (the
/// positions after the plan's `guide_passes` pairs): the first iteration of
/// [`denoise_with_guide`] with the same `held` starts from it instead of smoothing again.
/// The guide's shape and the inflation are measured with `held` fixed (held rings, pinched
/// vertices), as the run smooths it.
pub fn plan_with_guide(
    mesh: &TriMesh,
    topology: &Topology,
    held: &[bool],
    options: &DenoiseOptions,
) -> Result<(DenoisePlan, Vec<Vec3>)> {
    check_options(options)?;
    if held.len() != mesh.num_vertices() {
        return Err(Error::BadInput(format!(
            "denoise: {} held flags, mesh has {} vertices",
            held.len(),
            mesh.num_vertices()
        )));
    }
    let edge = mean_edge_length(mesh, topology);
    if !(edge.is_finite() && edge > 0.0) {
        return Err(Error::BadInput(
            "denoising needs a mesh with edges of positive length".into(),
        ));
    }
    let (measured, local) = match options.noise {
        Some(g) => (g, None),
        None => {
            let estimates = noise::noise_estimates(mesh, edge)?;
            let g = noise::median_estimate(&estimates);
            let local = local::local_noise(&estimates, &topology.vertex_neighbours, g);
            (g, local)
        }
    };
    // Noise on part of the mesh: the schedule of the noisy part's gauge, blended in there.
    let gauge = local.as_ref().map_or(measured, |l| l.gauge);
    let smooth =
        |positions: Vec<Vec3>, passes: usize| taubin_guide(topology, held, positions, passes);
    let mut guide = None;
    let inflation = if options.noise.is_none() && gauge >= CLEAN_GAUGE {
        let g = guide.insert(smooth(mesh.positions.clone(), INFLATION_GUIDE_PASSES));
        noise::inflation_noise(mesh, topology, g, held)
    } else {
        0.0
    };
    // The guide's flatness needs the guide's passes, which follow from the gauges alone;
    // Taubin pairs compose, so the inflation's guide is continued when it has no more.
    let passes =
        plan_denoising(gauge, inflation, GuideShape::default(), edge, options).guide_passes;
    let guide = match guide {
        Some(g) if passes >= INFLATION_GUIDE_PASSES => smooth(g, passes - INFLATION_GUIDE_PASSES),
        _ => smooth(mesh.positions.clone(), passes),
    };
    let shape = shape_of_jumps(guide_jumps_at(mesh, topology, &guide));
    let mut plan = plan_denoising(gauge, inflation, shape, edge, options);
    if let Some(local) = local {
        plan.measured_gauge = measured;
        plan.noisy_fraction = local.fraction;
        plan.local_weights = Some(local.weights);
    }
    Ok((plan, guide))
}

/// `positions` after `passes` more Taubin λ|μ pairs on `topology`'s connectivity, the
/// `held` vertices fixed.
fn taubin_guide(
    topology: &Topology,
    held: &[bool],
    mut positions: Vec<Vec3>,
    passes: usize,
) -> Vec<Vec3> {
    taubin_smooth(
        &mut positions,
        &topology.vertex_neighbours,
        held,
        passes,
        &mut Vec::new(),
    );
    positions
}

/// Two statistics of the normal jumps `|n_f − n_g|` across the interior edges of the Taubin
/// guide ([`guide_shape`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuideShape {
    /// The median jump ([`guide_flatness`]): about the turning angle per edge of the
    /// low-passed surface, small on flat or finely tessellated shapes.
    pub flatness: f64,
    /// The fraction of edges whose jump exceeds [`CREASE_JUMP`] times the median: large on
    /// piecewise flat shapes with creases, small on smooth ones whatever their
    /// tessellation (a ratio of jumps, so independent of the resolution).
    pub crease_fraction: f64,
}

/// The [`GuideShape`] of the Taubin guide of `mesh` after `passes` λ|μ pairs (boundary
/// vertices held). A mesh without interior edges gives zeros.
pub fn guide_shape(mesh: &TriMesh, topology: &Topology, passes: usize) -> GuideShape {
    let guide = taubin_guide(
        topology,
        &topology.is_boundary_vertex,
        mesh.positions.clone(),
        passes,
    );
    shape_of_jumps(guide_jumps_at(mesh, topology, &guide))
}

/// The [`GuideShape`] of a guide's normal jumps (zeros without any).
fn shape_of_jumps(mut jumps: Vec<f64>) -> GuideShape {
    let Some(median) = crate::util::upper_median(&mut jumps) else {
        return GuideShape::default();
    };
    let creases = jumps.iter().filter(|&&j| j > CREASE_JUMP * median).count();
    GuideShape {
        flatness: median,
        crease_fraction: creases as f64 / jumps.len() as f64,
    }
}

/// The median distance between the unit normals of edge-adjacent faces of the Taubin guide
/// of `mesh` after `passes` λ|μ pairs: [`GuideShape::flatness`].
pub fn guide_flatness(mesh: &TriMesh, topology: &Topology, passes: usize) -> f64 {
    guide_shape(mesh, topology, passes).flatness
}

/// `|n_f − n_g|` across every interior edge of `mesh` with its vertices at `guide`.
fn guide_jumps_at(mesh: &TriMesh, topology: &Topology, guide: &[Vec3]) -> Vec<f64> {
    let mut geometry = FaceGeometry::default();
    geometry.update(guide, &mesh.faces);
    let n = &geometry.normals;
    (0..topology.twin.len())
        .filter(|&h| topology.twin[h] != crate::mesh::topology::NONE && topology.twin[h] > h)
        .map(|h| (n[h / 3] - n[topology.twin[h] / 3]).norm())
        .collect()
}

fn check_options(options: &DenoiseOptions) -> Result<()> {
    if let Some(g) = options.noise {
        if !(g.is_finite() && g >= 0.0) {
            return Err(Error::BadInput(format!(
                "the noise level must be non-negative (got {g})"
            )));
        }
    }
    if let Some(s) = options.sigma_r {
        if !(s.is_finite() && s > 0.0) {
            return Err(Error::BadInput(format!(
                "the normal filter's range width must be positive (got {s})"
            )));
        }
    }
    Ok(())
}

/// One denoising iteration's inputs and scratch buffers (allocated once per run).
struct Iteration<'a> {
    faces: &'a [[usize; 3]],
    topology: &'a Topology,
    held: &'a [bool],
    plan: &'a DenoisePlan,
    rings: FaceRings,
    geometry: FaceGeometry,
    guide: Vec<Vec3>,
    normals: Vec<Vec3>,
    scratch: Vec<Vec3>,
    guided: GuidedScratch,
    /// Built on the first guided pass only.
    patch_edges: Option<PatchEdges>,
    vertex_normals: Vec<Vec3>,
    next: Vec<Vec3>,
    /// The first iteration's guide, when the plan computed it ([`plan_with_guide`]).
    first_guide: Option<Vec<Vec3>>,
}

impl<'a> Iteration<'a> {
    fn new(
        faces: &'a [[usize; 3]],
        topology: &'a Topology,
        held: &'a [bool],
        plan: &'a DenoisePlan,
    ) -> Self {
        Iteration {
            faces,
            topology,
            held,
            plan,
            rings: FaceRings::new(faces, &topology.vertex_faces),
            geometry: FaceGeometry::default(),
            guide: Vec::new(),
            normals: Vec::new(),
            scratch: Vec::new(),
            guided: GuidedScratch::default(),
            patch_edges: None,
            vertex_normals: Vec::new(),
            next: Vec::new(),
            first_guide: None,
        }
    }

    /// One iteration on `x`: smooth a guide (Taubin, `first` iteration only, or take the
    /// plan's `first_guide`; later ones start from the previous result), filter the guide's face normals, then fit the
    /// vertices of `x` to them.
    fn apply(&mut self, x: &mut Vec<Vec3>, first: bool) {
        if let Some(guide) = self.first_guide.take().filter(|_| first) {
            self.guide = guide;
        } else if first {
            self.guide.clone_from(x);
            taubin_smooth(
                &mut self.guide,
                &self.topology.vertex_neighbours,
                self.held,
                self.plan.guide_passes,
                &mut self.next,
            );
        } else {
            self.guide.clone_from(x);
        }
        self.filtered_normals_of_guide();
        match self.plan.vertex_update {
            VertexUpdate::Faces => update_vertices(
                x,
                self.faces,
                &self.topology.vertex_faces,
                &self.normals,
                self.held,
                self.plan.vertex_passes,
                &mut self.geometry,
                &mut self.next,
            ),
            VertexUpdate::Edges => {
                vertex_normals(
                    &self.topology.vertex_faces,
                    &self.normals,
                    &self.geometry.areas,
                    &mut self.vertex_normals,
                );
                update_vertices_along_edges(
                    x,
                    &self.topology.vertex_neighbours,
                    &self.vertex_normals,
                    self.held,
                    self.plan.vertex_passes,
                    &mut self.next,
                );
            }
        }
    }

    /// The guide's face normals, filtered (bilateral or guided), into `self.normals`.
    fn filtered_normals_of_guide(&mut self) {
        self.geometry.update(&self.guide, self.faces);
        self.normals.clone_from(&self.geometry.normals);
        let sigma_s = mean_ring_distance(&self.rings, &self.geometry.centroids);
        if sigma_s.is_nan() || sigma_s <= 0.0 {
            return;
        }
        match self.plan.normal_filter {
            NormalFilter::Bilateral => bilateral_filter(
                &self.rings,
                &self.geometry,
                sigma_s,
                self.plan.sigma_r,
                self.plan.normal_passes,
                &mut self.normals,
                &mut self.scratch,
            ),
            NormalFilter::Guided => guided_filter(
                &self.rings,
                self.patch_edges
                    .get_or_insert_with(|| PatchEdges::new(&self.rings, &self.topology.twin)),
                &self.geometry,
                FilterWidths::new(sigma_s, self.plan.sigma_r),
                self.plan.normal_passes,
                &mut self.normals,
                &mut self.guided,
            ),
        }
    }
}

/// Denoise `mesh` in place as planned by [`plan`] (which also carries the time limit and
/// the interrupt): `held` vertices (and vertices without
/// faces) keep their positions bitwise. Every iteration is reported to `observer` as a
/// [`StepKind::Denoise`] record with the flow `energy` and the `monitor`ed energy; an
/// iteration that does not lower `energy` is rejected and ends the run.
pub fn denoise(
    mesh: &mut TriMesh,
    topology: &Topology,
    held: &[bool],
    energy: &mut dyn FlowEnergy,
    plan: &DenoisePlan,
    monitor: Option<&mut dyn MonitorEnergy>,
    observer: &mut dyn FlowObserver,
) -> Result<FlowReport> {
    let run = DenoiseRun {
        topology,
        held,
        plan,
        first_guide: None,
    };
    denoise_with_guide(mesh, run, energy, monitor, observer)
}

/// What [`denoise_with_guide`] runs: the connectivity, the held vertices, the plan, and the
/// first iteration's guide as [`plan_with_guide`] returned it for the same mesh, `held` and
/// plan (`None`: smoothed here). A guide from another mesh, other held vertices or a plan
/// whose `guide_passes` was changed afterwards gives another result, unchecked.
#[derive(Clone, Debug)]
pub struct DenoiseRun<'a> {
    /// The mesh's connectivity.
    pub topology: &'a Topology,
    /// Vertices that keep their positions bitwise.
    pub held: &'a [bool],
    /// The plan ([`plan`], [`plan_with_guide`]).
    pub plan: &'a DenoisePlan,
    /// The plan's Taubin guide of the input, if [`plan_with_guide`] computed it.
    pub first_guide: Option<Vec<Vec3>>,
}

/// [`denoise`], the first iteration starting from `run.first_guide` when given (the same
/// result, bitwise, without smoothing the guide a second time).
pub fn denoise_with_guide(
    mesh: &mut TriMesh,
    run: DenoiseRun<'_>,
    energy: &mut dyn FlowEnergy,
    mut monitor: Option<&mut dyn MonitorEnergy>,
    observer: &mut dyn FlowObserver,
) -> Result<FlowReport> {
    let DenoiseRun {
        topology,
        held,
        plan,
        first_guide,
    } = run;
    let n = mesh.num_vertices();
    if held.len() != n || energy.num_vertices() != n {
        return Err(Error::BadInput(format!(
            "denoise: {} held flags and an energy for {} vertices, mesh has {n}",
            held.len(),
            energy.num_vertices()
        )));
    }
    if plan.local_weights.as_ref().is_some_and(|w| w.len() != n) {
        return Err(Error::BadInput(format!(
            "denoise: local weights for {} vertices, mesh has {n}",
            plan.local_weights.as_ref().map_or(0, |w| w.len())
        )));
    }
    if first_guide.as_ref().is_some_and(|g| g.len() != n) {
        return Err(Error::BadInput(format!(
            "denoise: a guide of {} positions for a mesh of {n} vertices",
            first_guide.map_or(0, |g| g.len())
        )));
    }
    let start = Instant::now();
    let mut timings = PhaseTimings::default();
    let free = held.iter().filter(|&&h| !h).count();
    let mut x = mesh.positions.clone();
    let mut e = timed(&mut timings.energy_and_gradient, || energy.value(&x));
    if !e.is_finite() {
        return Err(Error::Compute(format!(
            "denoise: the {} energy of the input is not finite ({e})",
            energy.name()
        )));
    }
    let mut w = timings.monitor_value(monitor.as_deref_mut(), &x);
    let (e0, w0) = (e, w);
    let mut record = StepRecord::initial(e, w, 0.0, start.elapsed().as_secs_f64());
    observer.accepted_positions(&x);
    let mut stop = observer
        .observe(&record)
        .is_break()
        .then_some(StopReason::Observer);
    if free == 0 || plan.iterations == 0 {
        stop = stop.or(Some(StopReason::NothingToDo));
    }
    let mut iteration = Iteration::new(&mesh.faces, topology, held, plan);
    iteration.first_guide = first_guide;
    let mut iteration = Some(iteration);
    let (mut steps, mut accepted) = (0usize, 0usize);
    let mut trial = x.clone();
    while stop.is_none() {
        if let Some(reason) = halt_reason(plan.interrupt.as_ref(), plan.time_limit, &start) {
            stop = Some(reason);
            break;
        }
        if steps == plan.iterations {
            stop = Some(StopReason::Converged);
            break;
        }
        steps += 1;
        trial.copy_from_slice(&x);
        let buffers = iteration
            .as_mut()
            .expect("the iteration's buffers live until the last planned step");
        timed(&mut timings.assembly, || {
            buffers.apply(&mut trial, steps == 1)
        });
        if let Some(weights) = &plan.local_weights {
            blend_moves(&x, &mut trial, weights);
        }
        bound_moves(&x, &mut trial, plan.move_bound * plan.mean_edge_length);
        if steps == plan.iterations {
            // The last iteration's buffers (face rings, normals, guide) go before the
            // monitor's hat pass allocates its own: they would add to its peak.
            iteration = None;
        }
        let e_trial = timed(&mut timings.energy_and_gradient, || energy.value(&trial));
        let ok = e_trial.is_finite() && e_trial < e;
        record.step = steps;
        record.kind = StepKind::Denoise;
        record.accepted = ok;
        if ok {
            record.max_displacement = max_displacement(&x, &trial);
            std::mem::swap(&mut x, &mut trial);
            if iteration.is_none() {
                trial = Vec::new();
            }
            e = e_trial;
            w = timings.monitor_value(monitor.as_deref_mut(), &x);
            accepted += 1;
            record.energy = e;
            record.willmore_energy = w;
            observer.accepted_positions(&x);
        } else {
            record.max_displacement = 0.0;
            stop = Some(StopReason::Converged);
        }
        record.seconds = start.elapsed().as_secs_f64();
        if observer.observe(&record).is_break() {
            stop = stop.or(Some(StopReason::Observer));
        }
    }
    mesh.positions.copy_from_slice(&x);
    let counts = StepCounts {
        steps,
        accepted,
        free,
        held: n - free,
    };
    Ok(denoise_report(
        (e0, e),
        (w0, w),
        counts,
        &start,
        stop,
        timings,
    ))
}

/// Step and vertex counts of a denoising run.
struct StepCounts {
    steps: usize,
    accepted: usize,
    free: usize,
    held: usize,
}

/// The report of a denoising run: flow energies and monitored energies (initial, final),
/// its counts, stop reason (converged when none) and timings; no solver.
fn denoise_report(
    (e0, e): (f64, f64),
    (w0, w): (Option<f64>, Option<f64>),
    counts: StepCounts,
    start: &Instant,
    stop: Option<StopReason>,
    timings: PhaseTimings,
) -> FlowReport {
    FlowReport {
        initial_energy: e0,
        final_energy: e,
        initial_willmore_energy: w0,
        final_willmore_energy: w,
        steps: counts.steps,
        accepted_steps: counts.accepted,
        rejected_steps: counts.steps - counts.accepted,
        seconds: start.elapsed().as_secs_f64(),
        stop_reason: stop.unwrap_or(StopReason::Converged),
        flow_time: 0.0,
        free_vertices: counts.free,
        held_vertices: counts.held,
        symbolic_factorizations: 0,
        numeric_factorizations: 0,
        linear_solver: "none",
        iterative_solves: 0,
        cg_iterations: 0,
        timings,
    }
}

/// `moved[i] ← from[i] + wᵢ (moved[i] − from[i])`; a vertex of weight 0 keeps `from[i]`
/// bitwise.
fn blend_moves(from: &[Vec3], moved: &mut [Vec3], weights: &[f64]) {
    for ((m, &f), &w) in moved.iter_mut().zip(from).zip(weights) {
        *m = if w <= 0.0 {
            f
        } else if w >= 1.0 {
            *m
        } else {
            f + (*m - f) * w
        };
    }
}

/// Shorten every move from `from` to `moved` longer than `bound` to that length, along
/// its direction (a bound that is not positive and finite leaves the moves as they are).
/// Unmoved vertices stay bitwise.
fn bound_moves(from: &[Vec3], moved: &mut [Vec3], bound: f64) {
    if !(bound > 0.0 && bound.is_finite()) {
        return;
    }
    for (m, f) in moved.iter_mut().zip(from) {
        let d = *m - f;
        let length = d.norm();
        if length > bound {
            *m = f + d * (bound / length);
        }
    }
}

fn max_displacement(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

fn timed<T>(acc: &mut f64, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let r = f();
    *acc += t.elapsed().as_secs_f64();
    r
}

/// Denoise `mesh` with the defaults of `fair IN -o OUT`: boundary, unreferenced and pinched
/// vertices and the vertices of non-manifold edges held, the cotan Willmore energy as the
/// flow energy, no monitor. Meshes with inconsistent orientation are refused.
pub fn denoise_mesh(
    mesh: &mut TriMesh,
    options: &DenoiseOptions,
) -> Result<(FlowReport, DenoisePlan)> {
    let topology = Topology::build(mesh);
    topology.require_consistent_orientation("denoising")?;
    let constraints = crate::flow::Constraints::new(mesh, &topology);
    let mut energy = crate::energy::cotan_willmore::CotanWillmore::new(mesh, &topology)?;
    let (plan, guide) = plan_with_guide(mesh, &topology, constraints.held(), options)?;
    let run = DenoiseRun {
        topology: &topology,
        held: constraints.held(),
        plan: &plan,
        first_guide: Some(guide),
    };
    let report = denoise_with_guide(mesh, run, &mut energy, None, &mut crate::flow::NoObserver)?;
    Ok((report, plan))
}
