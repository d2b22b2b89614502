use super::grid_faces;
use crate::util::SplitMix64;
use crate::{TriMesh, Vec3};
use std::f64::consts::TAU;

/// Parameters of a torus of revolution sampled on a (u, v) grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorusParams {
    /// Centre radius R (distance from the axis to the tube's centre circle).
    pub major_radius: f64,
    /// Tube radius ρ.
    pub minor_radius: f64,
    /// Grid points around the axis (u direction).
    pub nu: usize,
    /// Grid points around the tube (v direction).
    pub nv: usize,
    /// Random offset of each grid parameter, as a fraction of the grid step (0 = regular).
    pub jitter: f64,
    /// Seed of the jitter.
    pub seed: u64,
}

impl Default for TorusParams {
    fn default() -> Self {
        TorusParams {
            major_radius: 2.0,
            minor_radius: 1.0,
            nu: 64,
            nv: 32,
            jitter: 0.0,
            seed: 1,
        }
    }
}

/// The point of the torus at parameters (u, v): `((R + ρ cos v) cos u, (R + ρ cos v) sin u,
/// ρ sin v)`.
pub fn torus_point(major: f64, minor: f64, u: f64, v: f64) -> Vec3 {
    let w = major + minor * v.cos();
    Vec3::new(w * u.cos(), w * u.sin(), minor * v.sin())
}

/// Mean curvature vector 𝐇 = Δ_M x of the torus at the surface point `p`
/// (convention: 𝐇 = −2H·N with N the outward normal).
///
/// With v the tube angle, the principal curvatures (outward normal) are
/// `κ1 = 1/ρ` and `κ2 = cos v/(R + ρ cos v)`; H = (κ1 + κ2)/2.
pub fn torus_mean_curvature(major: f64, minor: f64, p: &Vec3) -> Vec3 {
    let radial = (p.x * p.x + p.y * p.y).sqrt();
    let centre = Vec3::new(p.x / radial * major, p.y / radial * major, 0.0);
    let normal = (p - centre).normalize();
    let cos_v = (radial - major) / minor;
    let h = 0.5 * (1.0 / minor + cos_v / (major + minor * cos_v));
    -2.0 * h * normal
}

/// Torus of revolution on an `nu × nv` grid, each quad split along alternating diagonals,
/// oriented outward. With `jitter > 0` the grid parameters are perturbed (seeded), which
/// gives an irregular mesh of the same surface.
pub fn torus(params: &TorusParams) -> TriMesh {
    let TorusParams {
        major_radius,
        minor_radius,
        nu,
        nv,
        jitter,
        seed,
    } = *params;
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut rng = SplitMix64::new(seed);
    let mut positions = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let u = TAU * (i as f64 + 0.5 * jitter * rng.symmetric()) / nu as f64;
            let v = TAU * (j as f64 + 0.5 * jitter * rng.symmetric()) / nv as f64;
            positions.push(torus_point(major_radius, minor_radius, u, v));
        }
    }
    let idx = |i: usize, j: usize| (i % nu) * nv + (j % nv);
    let faces = grid_faces(nu, nv, |i, j| {
        [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
    });
    TriMesh::new(positions, faces)
}
