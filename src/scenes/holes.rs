use super::{icosphere, split_quad, torus, TorusParams};
use crate::util::SplitMix64;
use crate::{TriMesh, Vec3};

/// Unit icosphere of `level` with the cap `z > c` removed: every face with a vertex above
/// the plane goes, and so do the vertices left unused (the rest keep their order).
pub fn sphere_without_cap(level: u32, c: f64) -> TriMesh {
    let mut mesh = icosphere(level);
    let above: Vec<bool> = mesh.positions.iter().map(|p| p.z > c).collect();
    let faces = mesh.faces.clone();
    mesh.retain_faces(|f| !faces[f].iter().any(|&v| above[v]));
    mesh
}

/// Torus (see [`torus`]) with a roughly round hole of the given radius cut out around the
/// outermost point of the tube at u = 0.
pub fn torus_with_hole(params: &TorusParams, hole_radius: f64) -> TriMesh {
    let mut mesh = torus(params);
    let centre = Vec3::new(params.major_radius + params.minor_radius, 0.0, 0.0);
    let inside: Vec<bool> = mesh
        .positions
        .iter()
        .map(|p| (p - centre).norm() < hole_radius)
        .collect();
    let faces = mesh.faces.clone();
    mesh.retain_faces(|f| !faces[f].iter().any(|&v| inside[v]));
    mesh
}

/// Remove `count` caps of (chord) radius `radius` at seeded random, well separated places
/// on the vertices of `mesh`: every face with a vertex within `radius` of a cap centre goes,
/// then unused vertices. Centres are at least `3·radius` apart, so the holes stay
/// separate; fewer than `count` holes are cut if the surface has no room for them.
pub fn remove_caps(mesh: &mut TriMesh, count: usize, radius: f64, seed: u64) -> usize {
    let mut rng = SplitMix64::new(seed);
    let mut centres: Vec<Vec3> = Vec::with_capacity(count);
    let n = mesh.num_vertices();
    let mut tries = 0;
    while centres.len() < count && tries < 1000 * count.max(1) && n > 0 {
        tries += 1;
        let candidate = mesh.positions[(rng.next_u64() % n as u64) as usize];
        if centres
            .iter()
            .all(|c| (c - candidate).norm() > 3.0 * radius)
        {
            centres.push(candidate);
        }
    }
    // Bucket the centres on a grid of cell size `radius` so the test is local.
    let cell = radius.max(f64::MIN_POSITIVE);
    let key = |p: &Vec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<usize>> = Default::default();
    for (i, c) in centres.iter().enumerate() {
        grid.entry(key(c)).or_default().push(i);
    }
    let inside: Vec<bool> = mesh
        .positions
        .iter()
        .map(|p| {
            let (x, y, z) = key(p);
            (-1..=1).any(|dx| {
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dz| {
                        grid.get(&(x + dx, y + dy, z + dz)).is_some_and(|list| {
                            list.iter().any(|&i| (centres[i] - p).norm() < radius)
                        })
                    })
                })
            })
        })
        .collect();
    let faces = mesh.faces.clone();
    mesh.retain_faces(|f| !faces[f].iter().any(|&v| inside[v]));
    centres.len()
}

/// A random open mesh: an `nx × ny` grid in the plane z = 0, nodes jittered by ±0.3 of the
/// grid step, heights uniform in ±`height`, each quad split along a random diagonal
/// (seeded). A small irregular surface with a boundary, for gradient checks.
pub fn random_patch(nx: usize, ny: usize, height: f64, seed: u64) -> TriMesh {
    let (nx, ny) = (nx.max(2), ny.max(2));
    let mut rng = SplitMix64::new(seed);
    let mut positions = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            positions.push(Vec3::new(
                i as f64 + 0.3 * rng.symmetric(),
                j as f64 + 0.3 * rng.symmetric(),
                height * rng.symmetric(),
            ));
        }
    }
    let mut faces = Vec::with_capacity(2 * (nx - 1) * (ny - 1));
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let quad = [
                j * nx + i,
                j * nx + i + 1,
                (j + 1) * nx + i + 1,
                (j + 1) * nx + i,
            ];
            faces.extend(split_quad(quad, rng.uniform() < 0.5));
        }
    }
    TriMesh::new(positions, faces)
}
