//! Finite-difference gradient checks shared by `tests/flow_gradient.rs` (W_cot) and
//! `tests/energy_gradient.rs` (W_h): seeded perturbation of a mesh and central differences
//! of an energy.
#![allow(dead_code)]

use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};

/// Move every vertex by a random vector of length up to `amount` (seeded).
pub fn perturb(mesh: &mut TriMesh, amount: f64, seed: u64) {
    let mut rng = SplitMix64::new(seed);
    for p in &mut mesh.positions {
        *p += Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * amount;
    }
}

/// Central differences `(E(x + h·e) − E(x − h·e)) / 2h` of `energy` at `x`, all 3n
/// components.
pub fn central_differences(
    mut energy: impl FnMut(&[Vec3]) -> f64,
    x: &[Vec3],
    h: f64,
) -> Vec<Vec3> {
    let mut xp = x.to_vec();
    let mut g = vec![Vec3::zeros(); x.len()];
    for v in 0..x.len() {
        for c in 0..3 {
            xp[v][c] = x[v][c] + h;
            let ep = energy(&xp);
            xp[v][c] = x[v][c] - h;
            let em = energy(&xp);
            xp[v][c] = x[v][c];
            g[v][c] = (ep - em) / (2.0 * h);
        }
    }
    g
}
