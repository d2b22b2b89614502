//! The flattened-cap test of DESIGN §4 (`tests/flow_measure.rs`, `examples/energy_choice.rs`):
//! a unit sphere mesh with the vertices above a height projected onto the plane at that
//! height; faired with only those vertices free, they should return to the sphere (the
//! Willmore minimiser is the sphere itself).
#![allow(dead_code)]

use fair::TriMesh;

/// `sphere` with its cap `z > height` flattened onto the plane `z = height`: the flattened
/// mesh and the cap's vertices.
pub fn flattened_cap(sphere: &TriMesh, height: f64) -> (TriMesh, Vec<usize>) {
    let cap: Vec<usize> = (0..sphere.num_vertices())
        .filter(|&v| sphere.positions[v].z > height)
        .collect();
    let mut flat = sphere.clone();
    for &v in &cap {
        flat.positions[v].z = height;
    }
    (flat, cap)
}

/// Largest distance of the `cap` vertices of `mesh` from the unit sphere.
pub fn cap_error(mesh: &TriMesh, cap: &[usize]) -> f64 {
    cap.iter()
        .map(|&v| (mesh.positions[v].norm() - 1.0).abs())
        .fold(0.0, f64::max)
}
