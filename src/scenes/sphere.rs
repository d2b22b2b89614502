use crate::{TriMesh, Vec3};
use std::collections::HashMap;

/// Unit icosphere: the icosahedron subdivided `level` times (each triangle into four), with
/// the new vertices projected to the unit sphere. It has `10·4^level + 2` vertices and
/// `20·4^level` faces, oriented outward.
pub fn icosphere(level: u32) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vec3::new(p[0], p[1], p[2]).normalize())
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoint: HashMap<(usize, usize), usize> = HashMap::with_capacity(faces.len() * 2);
        let mut mid = |a: usize, b: usize, positions: &mut Vec<Vec3>| {
            let key = (a.min(b), a.max(b));
            *midpoint.entry(key).or_insert_with(|| {
                positions.push(((positions[a] + positions[b]) * 0.5).normalize());
                positions.len() - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for &[a, b, c] in &faces {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    TriMesh::new(positions, faces)
}

/// The smallest icosphere level with at least `n` vertices.
pub fn icosphere_level_for_vertices(n: usize) -> u32 {
    let mut level = 0;
    while 10 * 4usize.pow(level) + 2 < n {
        level += 1;
    }
    level
}

/// Unit UV sphere with `segments` meridians (≥ 3) and `rings` latitude bands (≥ 2):
/// two poles plus `segments·(rings−1)` vertices, oriented outward.
pub fn uv_sphere(segments: usize, rings: usize) -> TriMesh {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let mut positions = vec![Vec3::new(0.0, 0.0, 1.0)];
    for i in 1..rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = std::f64::consts::TAU * j as f64 / segments as f64;
            positions.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ));
        }
    }
    positions.push(Vec3::new(0.0, 0.0, -1.0));
    let south = positions.len() - 1;
    let ring = |i: usize, j: usize| 1 + (i - 1) * segments + j % segments;
    let mut faces = Vec::new();
    for j in 0..segments {
        faces.push([0, ring(1, j), ring(1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i + 1, j),
                ring(i + 1, j + 1),
                ring(i, j + 1),
            );
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    for j in 0..segments {
        faces.push([south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
    }
    TriMesh::new(positions, faces)
}

/// Unit icosphere of `level` with each vertex moved tangentially by up to `amount` mean edge
/// lengths in a seeded random direction, then put back on the unit sphere: an irregular mesh
/// of the same surface (DESIGN §4's "J").
pub fn jittered_icosphere(level: u32, amount: f64, seed: u64) -> TriMesh {
    let mut mesh = icosphere(level);
    let topology = crate::mesh::Topology::build(&mesh);
    let e = crate::mesh::measures::mean_edge_length(&mesh, &topology);
    let mut rng = crate::util::SplitMix64::new(seed);
    for p in &mut mesh.positions {
        let n = p.normalize();
        let r = Vec3::new(rng.normal(), rng.normal(), rng.normal());
        let t = r - n * r.dot(&n);
        let len = t.norm();
        if len > 0.0 {
            *p = (*p + t / len * (amount * e * rng.uniform().sqrt())).normalize();
        }
    }
    mesh
}
