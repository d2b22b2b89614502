use crate::util::SplitMix64;
use crate::TriMesh;

/// Direction of the seeded noise added by [`add_noise`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseKind {
    /// Scale each vertex about the centroid by `1 + a·u`, u uniform in [−1, 1]: relative
    /// radial noise (±a of the distance to the centroid).
    Radial,
    /// Move each vertex along its vertex normal by `a·ē·u`, u uniform in [−1, 1], with ē the
    /// mean edge length: noise in units of the mesh's own scale.
    Normal,
}

/// Add seeded noise of amplitude `amplitude` to every vertex (see [`NoiseKind`]).
pub fn add_noise(mesh: &mut TriMesh, amplitude: f64, kind: NoiseKind, seed: u64) {
    let mut rng = SplitMix64::new(seed);
    match kind {
        NoiseKind::Radial => {
            let n = mesh.num_vertices().max(1) as f64;
            let centroid = mesh
                .positions
                .iter()
                .fold(crate::Vec3::zeros(), |s, p| s + p)
                / n;
            for p in &mut mesh.positions {
                *p = centroid + (*p - centroid) * (1.0 + amplitude * rng.symmetric());
            }
        }
        NoiseKind::Normal => {
            let normals = mesh.vertex_normals();
            let topology = crate::mesh::Topology::build(mesh);
            let edge = crate::mesh::measures::mean_edge_length(mesh, &topology);
            for (p, n) in mesh.positions.iter_mut().zip(&normals) {
                *p += n * (amplitude * edge * rng.symmetric());
            }
        }
    }
}
