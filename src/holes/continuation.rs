//! Implicit continuation of the surrounding surface into a hole (Carr et al. 2001,
//! "Reconstruction and representation of 3D objects with radial basis functions").
//!
//! A polyharmonic radial basis function of space with a quadratic part,
//!
//! `f(x) = Σ_j w_j |x − c_j|³ + q(x)`,
//!
//! is fitted to vanish at the loop's vertices and at up to three rings around them, and
//! to equal `ε` at those points moved `ε` along their vertex normals where the surface is
//! smooth (no face around the vertex turns more than [`SMOOTH_NORMAL_DEG`] from its
//! normal: at creases the averaged normal points off both sides and would bend the
//! function). Its zero set is a smooth surface through the known points that carries
//! their curvature across the hole, defined by where the surface is in space, not by the
//! unknown patch's own metric: the linear fill's intrinsic operator is assembled on the
//! patch it is solving for, so a first fill that bulges or sags keeps part of that in its
//! weights. The quadratic part reproduces any quadric exactly (spheres, cylinders). The
//! new vertices of the linear fill are projected onto `f = 0` by Newton steps along `∇f`
//! ([`Continuation::project_patch`]); the fill's connectivity stays, only its shape changes.
//!
//! On 144 cut holes of `examples/holes_real.rs` (seeds 1000–8000) the summed RMS distance
//! of the new vertices to the removed surface goes from 0.82× CGAL's to 0.68×
//! (docs/holes.md, eighteenth round).

use crate::holes::dense::solve_positive_definite;
use crate::holes::links::HoleLinks;
use crate::{TriMesh, Vec3};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::lblt;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::reborrow::ReborrowMut;
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par, Side};
use rayon::prelude::*;

/// Longest loop (vertices) that gets the implicit continuation: the fit is a dense
/// symmetric solve of about four unknowns per loop vertex, cubic in the loop length
/// (about 10 ms at this length on one core); longer loops (a scan's outer border) keep the
/// linear fill.
pub const CONTINUATION_MAX_LOOP: usize = 256;

/// Most rings of samples around the loop, and the most samples for a second or third
/// ring: a small hole is continued from three rings, a long loop from its first only (the
/// fit's dense solve is cubic in the samples). On the cut holes three rings gave 67.85
/// against one ring's 68.83 summed RMS, on spot's plane cut 0.726 against 0.932, at twice
/// the fill time; with this budget 67.99 and 0.726 (docs/holes.md, eighteenth round).
pub const MAX_RINGS: usize = 3;
/// See [`MAX_RINGS`].
pub const MAX_SAMPLES: usize = 320;

/// The off-surface offset ε, in mean loop edge lengths. The fit is not sensitive to it
/// (0.2–0.5 gave the same fills within 3 %).
pub const OFFSET: f64 = 0.3;

/// One in this many samples off the loop gets an off-surface point (every loop vertex
/// does): the offsets fix the sign and scale of `f`, which the loop's offsets already do
/// near the hole, so the rings need few. With one in three the fit has about a third
/// fewer unknowns (a quarter of the factorisation's time) for the same fills: summed RMS
/// 67.85 against 67.99 on the 144 cut holes, 36.66 against 37.34 on the plane cuts,
/// 20.46 and 14.26 against 20.46 and 14.18 on the decimated sets; offsets at the loop
/// alone gave 68.52 and 38.59 (docs/holes.md, nineteenth round).
pub const RING_OFFSET_STRIDE: usize = 3;

/// Largest angle (degrees) between a vertex's normal and the normal of a face around it
/// for the vertex to get an off-surface point.
pub const SMOOTH_NORMAL_DEG: f64 = 20.0;

/// Newton steps of the projection, and the residual (in offsets ε) it must reach.
pub const NEWTON_STEPS: usize = 12;
/// See [`NEWTON_STEPS`].
pub const NEWTON_TOLERANCE: f64 = 1e-6;

/// Largest move of a new vertex, as a fraction of the loop's radius (its perimeter over
/// 2π): a projection that moves further has found another sheet of the zero set. The
/// largest move measured on the benchmark's cut holes was 0.31.
pub const MAX_MOVE: f64 = 0.5;

/// The fitted function, in coordinates centred on the samples and scaled to unit size
/// (for the conditioning of the solve; the interpolant itself is invariant under both).
#[derive(Clone, Debug)]
pub struct ImplicitSurface {
    /// The centres' coordinates and weights, padded with zero weights to a multiple of
    /// [`LANES`] (the sum runs in lanes).
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
    weights: Vec<f64>,
    /// Coefficients of the quadratic part in the basis of [`polynomial_basis`].
    polynomial: [f64; POLYNOMIAL_TERMS],
    origin: Vec3,
    scale: f64,
    /// The residual at which [`ImplicitSurface::project`] stops, in the scaled
    /// coordinates ([`NEWTON_TOLERANCE`] offsets).
    tolerance: f64,
}

impl ImplicitSurface {
    /// Fit `f` to vanish at `points` and to equal `offset` at `point + offset · normal`
    /// for every point with a normal. `None` when the system is singular or its solution
    /// not finite (e.g. no off-surface point: then `f ≡ 0` fits).
    pub fn fit(points: &[Vec3], normals: &[Option<Vec3>], offset: f64) -> Option<Self> {
        let off: Vec<Vec3> = points
            .iter()
            .zip(normals)
            .filter_map(|(p, n)| n.map(|n| p + offset * n))
            .collect();
        if off.len() < 4 || offset.is_nan() || offset <= 0.0 {
            return None;
        }
        let origin = points.iter().sum::<Vec3>() / points.len() as f64;
        let scale = points
            .iter()
            .chain(&off)
            .map(|p| (p - origin).amax())
            .fold(0.0, f64::max);
        if scale.is_nan() || scale <= 0.0 {
            return None;
        }
        let centres: Vec<Vec3> = points
            .iter()
            .chain(&off)
            .map(|p| (p - origin) / scale)
            .collect();
        let values: Vec<f64> = (0..centres.len())
            .map(|i| {
                if i < points.len() {
                    0.0
                } else {
                    offset / scale
                }
            })
            .collect();
        let (mut weights, polynomial) = solve_interpolation(&centres, &values)?;
        let padded = centres.len().div_ceil(LANES) * LANES;
        let coordinate = |k: usize| -> Vec<f64> {
            let mut c: Vec<f64> = centres.iter().map(|p| p[k]).collect();
            c.resize(padded, 0.0);
            c
        };
        weights.resize(padded, 0.0);
        Some(ImplicitSurface {
            xs: coordinate(0),
            ys: coordinate(1),
            zs: coordinate(2),
            weights,
            polynomial,
            origin,
            scale,
            tolerance: NEWTON_TOLERANCE * offset / scale,
        })
    }

    /// `f` and `∇f` at `y`, in the scaled coordinates.
    fn value_gradient(&self, y: &Vec3) -> (f64, Vec3) {
        let (basis, basis_gradient) = polynomial_basis(y);
        let mut value = 0.0;
        let mut gradient = Vec3::zeros();
        for k in 0..POLYNOMIAL_TERMS {
            value += self.polynomial[k] * basis[k];
            gradient += self.polynomial[k] * basis_gradient[k];
        }
        // Independent sums per lane, so that the loop runs in vector registers.
        let mut sums = [[0.0; LANES]; 4];
        let lanes = self
            .xs
            .chunks_exact(LANES)
            .zip(self.ys.chunks_exact(LANES))
            .zip(self.zs.chunks_exact(LANES))
            .zip(self.weights.chunks_exact(LANES));
        for (((xs, ys), zs), ws) in lanes {
            for l in 0..LANES {
                let (dx, dy, dz) = (y.x - xs[l], y.y - ys[l], y.z - zs[l]);
                let r2 = dx * dx + dy * dy + dz * dz;
                let wr = ws[l] * r2.sqrt();
                sums[0][l] += wr * r2;
                sums[1][l] += wr * dx;
                sums[2][l] += wr * dy;
                sums[3][l] += wr * dz;
            }
        }
        let total = |k: usize| sums[k].iter().sum::<f64>();
        value += total(0);
        gradient += 3.0 * Vec3::new(total(1), total(2), total(3));
        (value, gradient)
    }

    /// The zero of `f` that Newton's method along `∇f` reaches from `x`, if it gets there
    /// (residual below [`NEWTON_TOLERANCE`] offsets) within [`NEWTON_STEPS`].
    pub fn project(&self, x: &Vec3) -> Option<Vec3> {
        let tolerance = self.tolerance;
        let mut y = (x - self.origin) / self.scale;
        for _ in 0..NEWTON_STEPS {
            let (value, gradient) = self.value_gradient(&y);
            if value.abs() <= tolerance {
                return Some(self.origin + self.scale * y);
            }
            let g2 = gradient.norm_squared();
            if g2.is_nan() || g2 <= 0.0 {
                return None;
            }
            y -= (value / g2) * gradient;
        }
        let (value, _) = self.value_gradient(&y);
        (value.abs() <= tolerance).then(|| self.origin + self.scale * y)
    }
}

/// Lanes of the sum in [`ImplicitSurface::value_gradient`].
const LANES: usize = 4;

/// Terms of the quadratic polynomial part: 1, x, y, z, x², y², z², xy, yz, zx.
const POLYNOMIAL_TERMS: usize = 10;

/// The penalty `μ` of [`solve_range_space`], for centres scaled into the unit box (where
/// the kernel's entries are at most `(2√3)³ ≈ 42`). The factorisation of `A + μ P Pᵀ`
/// failed on the same 3 of the benchmark's 48 fits for every `μ` from 10 to 10⁴ (nearly
/// singular systems, which the Bunch–Kaufman solve then takes), and on all of them at 1.
const RANGE_SPACE_PENALTY: f64 = 100.0;

/// The weights and the quadratic part of the cubic interpolant of `values` at `centres`:
/// the solution of the symmetric saddle-point system `[A P; Pᵀ 0] [w; c] = [values; 0]`
/// with `A_ij = |c_i − c_j|³` and `P_ik` the basis function k at `c_i`, by
/// [`solve_range_space`] or, when that fails, [`solve_saddle_point`]. The quadratic part
/// reproduces any quadric exactly: a sphere's samples and its offset points lie on one,
/// `(|x − m|² − ρ²) / (ρ(2 + ε/ρ))`, so the weights vanish and the continuation is the
/// sphere.
fn solve_interpolation(
    centres: &[Vec3],
    values: &[f64],
) -> Option<(Vec<f64>, [f64; POLYNOMIAL_TERMS])> {
    let bases: Vec<[f64; POLYNOMIAL_TERMS]> =
        centres.iter().map(|c| polynomial_basis(c).0).collect();
    let terms = determined_terms(&bases)?;
    let p = Mat::<f64>::from_fn(centres.len(), terms.len(), |i, m| bases[i][terms[m]]);
    let (weights, coefficients) = solve_range_space(centres, p.as_ref(), values)
        .or_else(|| solve_saddle_point(centres, p.as_ref(), values))?;
    if !weights.iter().chain(&coefficients).all(|v| v.is_finite()) {
        return None;
    }
    let mut polynomial = [0.0; POLYNOMIAL_TERMS];
    for (&k, &c) in terms.iter().zip(&coefficients) {
        polynomial[k] = c;
    }
    Some((weights, polynomial))
}

/// The lower triangle of the kernel matrix `A_ij = |c_i − c_j|³` into the square `a`.
fn kernel_lower_triangle(centres: &[Vec3], mut a: MatMut<'_, f64>) {
    let n = centres.len();
    let xs: Vec<f64> = centres.iter().map(|c| c.x).collect();
    let ys: Vec<f64> = centres.iter().map(|c| c.y).collect();
    let zs: Vec<f64> = centres.iter().map(|c| c.z).collect();
    for j in 0..n {
        let column = a.rb_mut().col_mut(j).subrows_mut(j, n - j);
        let (x, y, z) = (xs[j], ys[j], zs[j]);
        let rows = xs[j..].iter().zip(&ys[j..]).zip(&zs[j..]);
        for (out, ((&xi, &yi), &zi)) in column.iter_mut().zip(rows) {
            let r2 = (xi - x) * (xi - x) + (yi - y) * (yi - y) + (zi - z) * (zi - z);
            *out = r2 * r2.sqrt();
        }
    }
}

/// The saddle-point system of [`solve_interpolation`] by the range-space method: the
/// kernel `r³` is conditionally positive definite of order 2 (Wendland 2005, Thm. 8.16:
/// `wᵀ A w > 0` for every `w ≠ 0` with `Pᵀ w = 0` once `P` holds the linear terms), so
/// `M = A + μ P Pᵀ` is positive definite for `μ` large enough ([`RANGE_SPACE_PENALTY`]),
/// and since `Pᵀ w = 0`, `M w + P c = v`. With `X = M⁻¹ [v P]` by one Cholesky
/// factorisation: `(Pᵀ M⁻¹ P) c = Pᵀ M⁻¹ v` and `w = M⁻¹ v − M⁻¹ P c`. The Cholesky
/// factorisation is about 1.6–5× faster than Bunch–Kaufman's pivoted one on these sizes.
/// `None` when `M` is not numerically positive definite. Returns `(w, c)`.
fn solve_range_space(
    centres: &[Vec3],
    p: MatRef<'_, f64>,
    values: &[f64],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (n, terms) = p.shape();
    let mut x = Mat::<f64>::from_fn(n, terms + 1, |i, k| match k {
        0 => values[i],
        _ => p[(i, k - 1)],
    });
    let fill = |mut m: MatMut<'_, f64>| {
        kernel_lower_triangle(centres, m.rb_mut());
        triangular::matmul(
            m,
            BlockStructure::TriangularLower,
            Accum::Add,
            p,
            BlockStructure::Rectangular,
            p.transpose(),
            BlockStructure::Rectangular,
            RANGE_SPACE_PENALTY,
            Par::Seq,
        );
    };
    if !solve_positive_definite(n, fill, x.as_mut()) {
        return None;
    }
    let (mv, mp) = x.as_ref().split_at_col(1);
    let schur = p.transpose() * mp;
    let rhs = p.transpose() * mv;
    let c = faer::linalg::solvers::Solve::solve(&schur.llt(Side::Lower).ok()?, &rhs);
    let w = mv - mp * &c;
    Some((
        w.col(0).iter().copied().collect(),
        c.col(0).iter().copied().collect(),
    ))
}

/// The saddle-point system of [`solve_interpolation`] as it is, by a Bunch–Kaufman
/// factorisation (the lower triangle of `[A P; Pᵀ 0]`). Returns `(w, c)`.
fn solve_saddle_point(
    centres: &[Vec3],
    p: MatRef<'_, f64>,
    values: &[f64],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (n, terms) = p.shape();
    let size = n + terms;
    let mut system = Mat::<f64>::zeros(size, size);
    kernel_lower_triangle(centres, system.as_mut().submatrix_mut(0, 0, n, n));
    system
        .as_mut()
        .submatrix_mut(n, 0, terms, n)
        .copy_from(p.transpose());
    let mut rhs = Mat::<f64>::from_fn(size, 1, |i, _| if i < n { values[i] } else { 0.0 });
    solve_symmetric_indefinite(system, rhs.as_mut());
    let mut weights: Vec<f64> = rhs.col(0).iter().copied().collect();
    let coefficients = weights.split_off(n);
    Some((weights, coefficients))
}

/// The polynomial terms the samples determine (sorted): those a column-pivoted
/// Gram–Schmidt of the samples' basis values (each column orthogonalised twice) finds
/// above a relative tolerance, as a column-pivoted QR would. Samples on two parallel
/// planes (a flat surround with one-sided offsets) do not determine the square of the
/// normal coordinate, for one; a system with it would be singular. `None` when fewer
/// samples than terms.
fn determined_terms(bases: &[[f64; POLYNOMIAL_TERMS]]) -> Option<Vec<usize>> {
    if bases.len() < POLYNOMIAL_TERMS {
        return None;
    }
    let mut columns: Vec<Vec<f64>> = (0..POLYNOMIAL_TERMS)
        .map(|k| bases.iter().map(|b| b[k]).collect())
        .collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut remaining: Vec<usize> = (0..POLYNOMIAL_TERMS).collect();
    let mut terms = Vec::with_capacity(POLYNOMIAL_TERMS);
    let mut largest = None;
    while !remaining.is_empty() {
        let (slot, norm) = remaining
            .iter()
            .map(|&k| dot(&columns[k], &columns[k]).sqrt())
            .enumerate()
            .fold((0, -1.0), |best, c| if c.1 > best.1 { c } else { best });
        let largest = *largest.get_or_insert(norm);
        if norm <= DETERMINED_TOLERANCE * largest || norm.is_nan() {
            break;
        }
        let k = remaining.swap_remove(slot);
        let q: Vec<f64> = columns[k].iter().map(|v| v / norm).collect();
        for &other in &remaining {
            for _ in 0..2 {
                let d = dot(&q, &columns[other]);
                columns[other]
                    .iter_mut()
                    .zip(&q)
                    .for_each(|(v, qi)| *v -= d * qi);
            }
        }
        terms.push(k);
    }
    terms.sort_unstable();
    Some(terms)
}

/// Relative size, against the largest basis column, below which [`determined_terms`]
/// takes a polynomial term for undetermined.
const DETERMINED_TOLERANCE: f64 = 1e-9;

/// Solve `A x = rhs` in place for the symmetric indefinite `a` (its lower triangle) by a
/// Bunch–Kaufman factorisation in place, on the calling thread: the fills already run
/// one hole per thread, and these systems are small (at most about 650 unknowns).
fn solve_symmetric_indefinite(mut a: Mat<f64>, rhs: MatMut<'_, f64>) {
    let n = a.nrows();
    let par = Par::Seq;
    let mut subdiagonal = Diag::<f64>::zeros(n);
    let (mut forward, mut inverse) = (vec![0usize; n], vec![0usize; n]);
    let mut memory = MemBuffer::new(
        lblt::factor::cholesky_in_place_scratch::<usize, f64>(n, par, Default::default()).or(
            lblt::solve::solve_in_place_scratch::<usize, f64>(n, rhs.ncols(), par),
        ),
    );
    let stack = MemStack::new(&mut memory);
    let (_, perm) = lblt::factor::cholesky_in_place(
        a.as_mut(),
        subdiagonal.as_mut(),
        &mut forward,
        &mut inverse,
        par,
        stack,
        Default::default(),
    );
    let mut diagonal = Diag::<f64>::zeros(n);
    diagonal.copy_from(a.diagonal());
    a.diagonal_mut().fill(1.0);
    lblt::solve::solve_in_place_with_conj(
        a.as_ref(),
        diagonal.as_ref(),
        subdiagonal.as_ref(),
        Conj::No,
        perm,
        rhs,
        par,
        stack,
    );
}

/// The quadratic basis 1, x, y, z, x², y², z², xy, yz, zx at `y`, and the gradients.
fn polynomial_basis(y: &Vec3) -> ([f64; POLYNOMIAL_TERMS], [Vec3; POLYNOMIAL_TERMS]) {
    let (a, b, c) = (y.x, y.y, y.z);
    let values = [1.0, a, b, c, a * a, b * b, c * c, a * b, b * c, c * a];
    let gradients = [
        Vec3::zeros(),
        Vec3::x(),
        Vec3::y(),
        Vec3::z(),
        Vec3::new(2.0 * a, 0.0, 0.0),
        Vec3::new(0.0, 2.0 * b, 0.0),
        Vec3::new(0.0, 0.0, 2.0 * c),
        Vec3::new(b, a, 0.0),
        Vec3::new(0.0, c, b),
        Vec3::new(c, 0.0, a),
    ];
    (values, gradients)
}

/// The samples of the surface around loop `lp`, sorted by vertex index: the loop's
/// vertices and their first ring (every neighbour not on the loop), then the second and
/// third rings while the samples stay within [`MAX_SAMPLES`]. Each loop vertex, and every
/// [`RING_OFFSET_STRIDE`]-th sample off the loop, has its area-weighted normal when the
/// surface is smooth there ([`SMOOTH_NORMAL_DEG`]); the others have none.
pub fn loop_samples(
    mesh: &TriMesh,
    links: &HoleLinks,
    lp: &[usize],
) -> (Vec<Vec3>, Vec<Option<Vec3>>) {
    let mut on_loop: Vec<usize> = lp.to_vec();
    on_loop.sort_unstable();
    let mut vertices = on_loop.clone();
    let mut front = on_loop.clone();
    for ring in 0..MAX_RINGS {
        let mut next = Vec::new();
        for &a in &front {
            next.extend(links.neighbours(mesh, a));
        }
        next.sort_unstable();
        next.dedup();
        next.retain(|v| vertices.binary_search(v).is_err());
        if ring > 0 && vertices.len() + next.len() > MAX_SAMPLES {
            break;
        }
        vertices.extend(&next);
        vertices.sort_unstable();
        front = next;
    }
    let points = vertices.iter().map(|&v| mesh.positions[v]).collect();
    let normals = vertices
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let offset = on_loop.binary_search(&v).is_ok() || i % RING_OFFSET_STRIDE == 0;
            offset.then(|| smooth_normal(mesh, links, v)).flatten()
        })
        .collect();
    (points, normals)
}

/// The area-weighted normal of `v`, when every face around it is within
/// [`SMOOTH_NORMAL_DEG`] of it.
fn smooth_normal(mesh: &TriMesh, links: &HoleLinks, v: usize) -> Option<Vec3> {
    let area_vectors: Vec<Vec3> = links
        .faces_of(v)
        .map(|f| {
            let [p, q, r] = mesh.triangle(f);
            (q - p).cross(&(r - p))
        })
        .collect();
    let normal = area_vectors.iter().sum::<Vec3>().try_normalize(0.0)?;
    let limit = SMOOTH_NORMAL_DEG.to_radians().cos();
    area_vectors
        .iter()
        .all(|a| a.try_normalize(0.0).is_some_and(|n| n.dot(&normal) > limit))
        .then_some(normal)
}

/// The implicit continuation of the surface around a loop, with the largest move
/// ([`MAX_MOVE`] loop radii) its projection may make.
#[derive(Clone, Debug)]
pub struct Continuation {
    /// The fitted function.
    pub surface: ImplicitSurface,
    /// [`MAX_MOVE`] times the loop's radius (its perimeter over 2π).
    pub move_limit: f64,
}

/// The implicit continuation of the surface around loop `lp` (`None` for a loop longer
/// than [`CONTINUATION_MAX_LOOP`] or when the fit fails).
pub fn fit_around_loop(mesh: &TriMesh, links: &HoleLinks, lp: &[usize]) -> Option<Continuation> {
    if lp.len() < 3 || lp.len() > CONTINUATION_MAX_LOOP {
        return None;
    }
    let perimeter: f64 = (0..lp.len())
        .map(|i| (mesh.positions[lp[(i + 1) % lp.len()]] - mesh.positions[lp[i]]).norm())
        .sum();
    let offset = OFFSET * perimeter / lp.len() as f64;
    let (points, normals) = loop_samples(mesh, links, lp);
    let surface = ImplicitSurface::fit(&points, &normals, offset)?;
    Some(Continuation {
        surface,
        move_limit: MAX_MOVE * perimeter / std::f64::consts::TAU,
    })
}

impl Continuation {
    /// `new_positions` projected onto the surface ([`ImplicitSurface::project`]), then
    /// untangled ([`UNTANGLE_ROUNDS`]); `None` (keep them) when a projection fails, moves a
    /// vertex more than [`Continuation::move_limit`], or leaves a face of the patch
    /// (`faces` over the loop's `points` then the new vertices) turned against its normal
    /// before the projection.
    pub fn project_patch(
        &self,
        points: &[Vec3],
        faces: &[[usize; 3]],
        new_positions: &[Vec3],
    ) -> Option<Vec<Vec3>> {
        let onto = |from: &Vec3, start: &Vec3| {
            let y = self.surface.project(start)?;
            ((y - from).norm() <= self.move_limit).then_some(y)
        };
        let mut projected: Vec<Vec3> = new_positions
            .par_iter()
            .map(|x| onto(x, x))
            .collect::<Option<_>>()?;
        let patch = PatchView { points, faces };
        for _ in 0..UNTANGLE_ROUNDS {
            let folded = patch.folded_vertices(new_positions, &projected);
            if folded.is_empty() {
                return Some(projected);
            }
            for (v, centre) in patch.neighbour_centres(&projected, &folded) {
                projected[v] = onto(&new_positions[v], &centre)?;
            }
        }
        patch
            .folded_vertices(new_positions, &projected)
            .is_empty()
            .then_some(projected)
    }
}

/// Rounds of [`Continuation::project_patch`]'s untangling: the new vertices of folded faces move to the
/// centre of their neighbours, projected back onto the surface.
pub const UNTANGLE_ROUNDS: usize = 5;

/// A patch's faces over the loop's points (`p < k`) then its new vertices.
struct PatchView<'a> {
    points: &'a [Vec3],
    faces: &'a [[usize; 3]],
}

impl PatchView<'_> {
    fn at(&self, positions: &[Vec3], p: usize) -> Vec3 {
        let k = self.points.len();
        if p < k {
            self.points[p]
        } else {
            positions[p - k]
        }
    }

    fn area_vector(&self, positions: &[Vec3], f: &[usize; 3]) -> Vec3 {
        let [a, b, c] = f.map(|p| self.at(positions, p));
        (b - a).cross(&(c - a))
    }

    /// The new vertices (indices into the new positions) of the faces whose area vector
    /// at `after` does not point the way it does at `before`, sorted.
    fn folded_vertices(&self, before: &[Vec3], after: &[Vec3]) -> Vec<usize> {
        let k = self.points.len();
        let mut out: Vec<usize> = self
            .faces
            .iter()
            .filter(|f| self.area_vector(before, f).dot(&self.area_vector(after, f)) <= 0.0)
            .flat_map(|f| f.iter().filter(|&&p| p >= k).map(move |&p| p - k))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// For each new vertex of `vertices` (sorted), the mean of its neighbours in the patch.
    fn neighbour_centres(&self, positions: &[Vec3], vertices: &[usize]) -> Vec<(usize, Vec3)> {
        let k = self.points.len();
        let mut sums = vec![(Vec3::zeros(), 0usize); vertices.len()];
        for f in self.faces {
            for (m, &p) in f.iter().enumerate() {
                let Some(slot) = p
                    .checked_sub(k)
                    .and_then(|v| vertices.binary_search(&v).ok())
                else {
                    continue;
                };
                for &q in [f[(m + 1) % 3], f[(m + 2) % 3]].iter() {
                    sums[slot].0 += self.at(positions, q);
                    sums[slot].1 += 1;
                }
            }
        }
        vertices
            .iter()
            .zip(sums)
            .map(|(&v, (sum, count))| (v, sum / count.max(1) as f64))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the unit sphere's band between two latitudes, with their normals.
    fn sphere_band(rings: usize, per_ring: usize) -> (Vec<Vec3>, Vec<Option<Vec3>>) {
        let mut points = Vec::new();
        for r in 0..rings {
            let polar = 0.9 + 0.15 * r as f64;
            for s in 0..per_ring {
                let azimuth = std::f64::consts::TAU * s as f64 / per_ring as f64;
                points.push(Vec3::new(
                    polar.sin() * azimuth.cos(),
                    polar.sin() * azimuth.sin(),
                    polar.cos(),
                ));
            }
        }
        let normals = points.iter().map(|p| Some(*p)).collect();
        (points, normals)
    }

    #[test]
    fn the_fit_interpolates_its_samples() {
        let (points, normals) = sphere_band(2, 24);
        let surface = ImplicitSurface::fit(&points, &normals, 0.05).expect("fit");
        for (p, n) in points.iter().zip(&normals) {
            let y = (p - surface.origin) / surface.scale;
            assert!(surface.value_gradient(&y).0.abs() < 1e-9);
            let y = (p + 0.05 * n.unwrap() - surface.origin) / surface.scale;
            let v = surface.value_gradient(&y).0 * surface.scale;
            assert!((v - 0.05).abs() < 1e-9, "{v}");
        }
    }

    #[test]
    fn the_range_space_solve_agrees_with_the_saddle_point_solve() {
        // An irregular band of a torus (no quadric through it), with offsets.
        let (big, small) = (1.0, 0.35);
        let mut centres = Vec::new();
        let mut values = Vec::new();
        for i in 0..90 {
            let u = 0.05 * i as f64 + 0.01 * ((7 * i) % 5) as f64;
            let v = 0.6 * ((3 * i) % 11) as f64;
            let normal = Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            let point = Vec3::new(big * u.cos(), big * u.sin(), 0.0) + small * normal;
            centres.push(point);
            values.push(0.0);
            if i % 2 == 0 {
                centres.push(point + 0.05 * normal);
                values.push(0.05);
            }
        }
        let bases: Vec<_> = centres.iter().map(|c| polynomial_basis(c).0).collect();
        let terms = determined_terms(&bases).expect("terms");
        assert_eq!(terms.len(), POLYNOMIAL_TERMS);
        let p = Mat::<f64>::from_fn(centres.len(), terms.len(), |i, m| bases[i][terms[m]]);
        let (w1, c1) = solve_range_space(&centres, p.as_ref(), &values).expect("definite");
        let (w2, c2) = solve_saddle_point(&centres, p.as_ref(), &values).expect("solve");
        let size = w2.iter().chain(&c2).fold(0.0_f64, |m, v| m.max(v.abs()));
        for (a, b) in w1.iter().chain(&c1).zip(w2.iter().chain(&c2)) {
            assert!((a - b).abs() < 1e-7 * size, "{a} vs {b} (largest {size})");
        }
        // The weights are orthogonal to the polynomial part.
        for m in 0..terms.len() {
            let dot: f64 = (0..centres.len()).map(|i| w1[i] * p[(i, m)]).sum();
            assert!(dot.abs() < 1e-9 * size, "{dot}");
        }
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let (points, normals) = sphere_band(2, 16);
        let surface = ImplicitSurface::fit(&points, &normals, 0.05).expect("fit");
        let y = Vec3::new(0.1, -0.2, 0.3);
        let (_, g) = surface.value_gradient(&y);
        let h = 1e-6;
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = h;
            let fd = (surface.value_gradient(&(y + e)).0 - surface.value_gradient(&(y - e)).0)
                / (2.0 * h);
            assert!(
                (fd - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                "{fd} vs {}",
                g[k]
            );
        }
    }

    #[test]
    fn quadrics_are_reproduced_exactly() {
        // A cap of the unit sphere is missing above polar angle 0.9; the projection from
        // near its middle lands on the sphere: the quadratic part fits it exactly.
        let (points, normals) = sphere_band(2, 24);
        let surface = ImplicitSurface::fit(&points, &normals, 0.05).expect("fit");
        let y = surface
            .project(&Vec3::new(0.05, 0.02, 0.8))
            .expect("projects");
        // Newton stops within its tolerance of the zero set.
        assert!(
            (y.norm() - 1.0).abs() < 2.0 * NEWTON_TOLERANCE * 0.05,
            "{}",
            y.norm()
        );
        // A sphere of radius 3 centred elsewhere, and a plane.
        let centre = Vec3::new(1.0, -2.0, 0.5);
        let moved: Vec<Vec3> = points.iter().map(|p| centre + 3.0 * p).collect();
        let surface = ImplicitSurface::fit(&moved, &normals, 0.1).expect("fit");
        let y = surface
            .project(&(centre + Vec3::new(0.1, 0.0, 2.5)))
            .expect("projects");
        let radius = (y - centre).norm();
        assert!(
            (radius - 3.0).abs() < 2.0 * NEWTON_TOLERANCE * 0.1,
            "{radius}"
        );
        let flat: Vec<Vec3> = (0..40)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 20.0;
                let r = if i < 20 { 1.0 } else { 1.3 };
                Vec3::new(r * t.cos(), r * t.sin(), 0.2)
            })
            .collect();
        let up = vec![Some(Vec3::z()); flat.len()];
        let plane = ImplicitSurface::fit(&flat, &up, 0.1).expect("fit");
        let y = plane.project(&Vec3::new(0.1, 0.3, 0.7)).expect("projects");
        assert!((y.z - 0.2).abs() < 2.0 * NEWTON_TOLERANCE * 0.1, "{}", y.z);
    }

    #[test]
    fn a_torus_band_continues_close_to_the_torus() {
        // Not a quadric: the cubic part carries it. Samples on the torus (R = 1, r = 0.4)
        // around the hole at angles |u| < 0.5, |v| < 0.5; the middle projects within 1 %
        // of the tube radius.
        let (big, small) = (1.0, 0.4);
        let torus = |u: f64, v: f64| {
            let p = Vec3::new(
                (big + small * v.cos()) * u.cos(),
                (big + small * v.cos()) * u.sin(),
                small * v.sin(),
            );
            let n = Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            (p, n)
        };
        let mut points = Vec::new();
        let mut normals = Vec::new();
        for i in 0..48 {
            let t = std::f64::consts::TAU * i as f64 / 48.0;
            for radius in [0.5, 0.6] {
                let (p, n) = torus(radius * t.cos(), radius * t.sin());
                points.push(p);
                normals.push(Some(n));
            }
        }
        let surface = ImplicitSurface::fit(&points, &normals, 0.02).expect("fit");
        let y = surface
            .project(&Vec3::new(1.3, 0.05, 0.05))
            .expect("projects");
        let tube = (Vec3::new(y.x, y.y, 0.0).normalize() * big - y).norm();
        assert!((tube - small).abs() < 0.01 * small, "{tube}");
    }

    #[test]
    fn samples_on_two_parallel_planes_leave_one_quadratic_term_undetermined() {
        let bases: Vec<[f64; POLYNOMIAL_TERMS]> = (0..60)
            .map(|i| {
                let t = i as f64 * 0.37;
                let z = if i % 2 == 0 { 0.2 } else { 0.3 };
                polynomial_basis(&Vec3::new(t.cos() * (1.0 + 0.1 * t), t.sin(), z)).0
            })
            .collect();
        assert_eq!(
            determined_terms(&bases).expect("terms").len(),
            POLYNOMIAL_TERMS - 1
        );
        let curved: Vec<[f64; POLYNOMIAL_TERMS]> = (0..60)
            .map(|i| {
                let t = i as f64 * 0.37;
                polynomial_basis(&Vec3::new(t.cos(), t.sin(), 0.1 * (i % 3) as f64)).0
            })
            .collect();
        // Three levels of z on a circle: x² + y² = 1 ties x² and y² to 1.
        assert_eq!(
            determined_terms(&curved).expect("terms").len(),
            POLYNOMIAL_TERMS - 1
        );
    }

    #[test]
    fn no_off_surface_point_is_no_fit() {
        let (points, _) = sphere_band(2, 12);
        assert!(ImplicitSurface::fit(&points, &vec![None; points.len()], 0.05).is_none());
    }
}
