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

use crate::holes::links::HoleLinks;
use crate::{TriMesh, Vec3};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::lblt;
use faer::{Conj, Mat, MatMut, Par};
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

/// The weights and the quadratic part of the cubic interpolant of `values` at `centres`:
/// the symmetric saddle-point system `[A P; Pᵀ 0] [w; c] = [values; 0]` with
/// `A_ij = |c_i − c_j|³` and `P_ik` the basis function k at `c_i`, solved by a
/// Bunch–Kaufman factorisation. The quadratic part reproduces any quadric exactly: a
/// sphere's samples and its offset points lie on one, `(|x − m|² − ρ²) / (ρ(2 + ε/ρ))`,
/// so the weights vanish and the continuation is the sphere.
fn solve_interpolation(
    centres: &[Vec3],
    values: &[f64],
) -> Option<(Vec<f64>, [f64; POLYNOMIAL_TERMS])> {
    let n = centres.len();
    let bases: Vec<[f64; POLYNOMIAL_TERMS]> =
        centres.iter().map(|c| polynomial_basis(c).0).collect();
    let terms = determined_terms(&bases)?;
    let size = n + terms.len();
    // The factorisation reads the lower triangle only.
    let mut system = Mat::<f64>::zeros(size, size);
    for j in 0..n {
        for i in j..n {
            let r2 = (centres[i] - centres[j]).norm_squared();
            system[(i, j)] = r2 * r2.sqrt();
        }
        for (m, &k) in terms.iter().enumerate() {
            system[(n + m, j)] = bases[j][k];
        }
    }
    let mut rhs = Mat::<f64>::from_fn(size, 1, |i, _| if i < n { values[i] } else { 0.0 });
    solve_symmetric_indefinite(system, rhs.as_mut());
    let solution: Vec<f64> = (0..size).map(|i| rhs[(i, 0)]).collect();
    if !solution.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut polynomial = [0.0; POLYNOMIAL_TERMS];
    for (m, &k) in terms.iter().enumerate() {
        polynomial[k] = solution[n + m];
    }
    Some((solution[..n].to_vec(), polynomial))
}

/// The polynomial terms the samples determine (sorted): those of the column-pivoted QR of
/// the samples' basis values above a relative tolerance. Samples on two parallel planes
/// (a flat surround with one-sided offsets) do not determine the square of the normal
/// coordinate, for one; a system with it would be singular. `None` when fewer samples
/// than terms.
fn determined_terms(bases: &[[f64; POLYNOMIAL_TERMS]]) -> Option<Vec<usize>> {
    if bases.len() < POLYNOMIAL_TERMS {
        return None;
    }
    let values = Mat::<f64>::from_fn(bases.len(), POLYNOMIAL_TERMS, |i, k| bases[i][k]);
    let qr = values.col_piv_qr();
    let r = qr.R();
    let tolerance = 1e-9 * r[(0, 0)].abs();
    let rank = (0..POLYNOMIAL_TERMS)
        .take_while(|&k| r[(k, k)].abs() > tolerance)
        .count();
    let (forward, _) = qr.P().arrays();
    let mut terms: Vec<usize> = forward[..rank].to_vec();
    terms.sort_unstable();
    Some(terms)
}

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

/// The samples of the surface around loop `lp`: the loop's vertices and their first ring
/// (every neighbour not on the loop), then the second and third rings while the samples
/// stay within [`MAX_SAMPLES`], each with its area-weighted normal when it is smooth there
/// ([`SMOOTH_NORMAL_DEG`]).
pub fn loop_samples(
    mesh: &TriMesh,
    links: &HoleLinks,
    lp: &[usize],
) -> (Vec<Vec3>, Vec<Option<Vec3>>) {
    let mut vertices: Vec<usize> = lp.to_vec();
    vertices.sort_unstable();
    let mut front = vertices.clone();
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
        .map(|&v| smooth_normal(mesh, links, v))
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
