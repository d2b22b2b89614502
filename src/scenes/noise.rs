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
    /// Gaussian noise of standard deviation `a·ē` along the vertex normal plus Gaussian
    /// tangential jitter of standard deviation `a·ē` in each tangent direction (a scanner's
    /// depth noise and sampling jitter).
    Gaussian,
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
        NoiseKind::Normal | NoiseKind::Gaussian => {
            let normals = mesh.vertex_normals();
            let topology = crate::mesh::Topology::build(mesh);
            let a = amplitude * crate::mesh::measures::mean_edge_length(mesh, &topology);
            for (p, n) in mesh.positions.iter_mut().zip(&normals) {
                *p += if kind == NoiseKind::Normal {
                    n * (a * rng.symmetric())
                } else {
                    let g = crate::Vec3::new(rng.normal(), rng.normal(), rng.normal()) * a;
                    n * (a * rng.normal()) + (g - n * n.dot(&g))
                };
            }
        }
    }
}
