//! Helpers shared by the flow tests: irregular sphere meshes (the jittered icosphere is
//! `fair::scenes::jittered_icosphere`), noise, and the measures the
//! tests assert on (radial spread, volume, displacement).
#![allow(dead_code)]

use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};
use std::collections::HashMap;

/// Centroid of the vertices.
pub fn centroid(mesh: &TriMesh) -> Vec3 {
    mesh.positions.iter().fold(Vec3::zeros(), |s, p| s + p) / mesh.num_vertices() as f64
}

/// Standard deviation of the distances |x_i − c| to the vertex centroid c.
pub fn radial_spread(mesh: &TriMesh) -> f64 {
    let c = centroid(mesh);
    let r: Vec<f64> = mesh.positions.iter().map(|p| (p - c).norm()).collect();
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt()
}

/// Mean distance to the vertex centroid.
pub fn mean_radius(mesh: &TriMesh) -> f64 {
    let c = centroid(mesh);
    mesh.positions.iter().map(|p| (p - c).norm()).sum::<f64>() / mesh.num_vertices() as f64
}

/// Largest vertex displacement between two meshes with the same vertices.
pub fn max_displacement(a: &TriMesh, b: &TriMesh) -> f64 {
    a.positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

/// Smallest interior angle in degrees.
pub fn min_angle_deg(mesh: &TriMesh) -> f64 {
    (0..mesh.num_faces())
        .map(|f| {
            let [a, b, c] = mesh.triangle(f);
            let t = fair::mesh::measures::triangle_angles(&a, &b, &c);
            t[0].min(t[1]).min(t[2]).to_degrees()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Mean edge length.
pub fn edge_length(mesh: &TriMesh) -> f64 {
    mean_edge_length(mesh, &Topology::build(mesh))
}

/// Convex hull of `n` seeded random points on the unit sphere ("R" of DESIGN §4): a
/// sphere mesh with very irregular triangles (slivers below 1°). Incremental hull,
/// O(n²) — fine for the few thousand points the tests use.
pub fn random_hull_sphere(n: usize, seed: u64) -> TriMesh {
    let mut rng = SplitMix64::new(seed);
    let points: Vec<Vec3> = (0..n)
        .map(|_| loop {
            let v = Vec3::new(rng.normal(), rng.normal(), rng.normal());
            if v.norm() > 1e-6 {
                break v.normalize();
            }
        })
        .collect();
    convex_hull(&points)
}

/// Incremental convex hull of points in general position, faces oriented outward.
pub fn convex_hull(points: &[Vec3]) -> TriMesh {
    let n = points.len();
    assert!(n >= 4);
    // A non-degenerate initial tetrahedron.
    let (a, b) = (0, 1);
    let c = (2..n)
        .max_by(|&i, &j| {
            let ai = (points[b] - points[a])
                .cross(&(points[i] - points[a]))
                .norm();
            let aj = (points[b] - points[a])
                .cross(&(points[j] - points[a]))
                .norm();
            ai.total_cmp(&aj)
        })
        .unwrap();
    let normal = (points[b] - points[a]).cross(&(points[c] - points[a]));
    let d = (0..n)
        .filter(|&i| i != a && i != b && i != c)
        .max_by(|&i, &j| {
            let vi = normal.dot(&(points[i] - points[a])).abs();
            let vj = normal.dot(&(points[j] - points[a])).abs();
            vi.total_cmp(&vj)
        })
        .unwrap();
    let inside = (points[a] + points[b] + points[c] + points[d]) / 4.0;
    let mut faces: Vec<[usize; 3]> = Vec::new();
    let mut alive: Vec<bool> = Vec::new();
    let mut edge_face: HashMap<(usize, usize), usize> = HashMap::new();
    let add = |f: [usize; 3],
               faces: &mut Vec<[usize; 3]>,
               alive: &mut Vec<bool>,
               edge_face: &mut HashMap<(usize, usize), usize>| {
        let id = faces.len();
        faces.push(f);
        alive.push(true);
        for k in 0..3 {
            edge_face.insert((f[k], f[(k + 1) % 3]), id);
        }
    };
    for f in [[a, b, c], [a, b, d], [a, c, d], [b, c, d]] {
        let nrm = (points[f[1]] - points[f[0]]).cross(&(points[f[2]] - points[f[0]]));
        let f = if nrm.dot(&(points[f[0]] - inside)) > 0.0 {
            f
        } else {
            [f[0], f[2], f[1]]
        };
        add(f, &mut faces, &mut alive, &mut edge_face);
    }
    let mut visible = Vec::new();
    for p in 0..n {
        if [a, b, c, d].contains(&p) {
            continue;
        }
        visible.clear();
        for (id, f) in faces.iter().enumerate() {
            if !alive[id] {
                continue;
            }
            let nrm = (points[f[1]] - points[f[0]]).cross(&(points[f[2]] - points[f[0]]));
            if nrm.dot(&(points[p] - points[f[0]])) > 1e-14 * nrm.norm() {
                visible.push(id);
            }
        }
        if visible.is_empty() {
            continue;
        }
        for &id in &visible {
            alive[id] = false;
        }
        let mut horizon = Vec::new();
        for &id in &visible {
            let f = faces[id];
            for k in 0..3 {
                let (u, v) = (f[k], f[(k + 1) % 3]);
                let twin = edge_face.get(&(v, u)).copied();
                if twin.is_some_and(|t| alive[t]) {
                    horizon.push((u, v));
                }
            }
        }
        for &id in &visible {
            let f = faces[id];
            for k in 0..3 {
                let key = (f[k], f[(k + 1) % 3]);
                if edge_face.get(&key) == Some(&id) {
                    edge_face.remove(&key);
                }
            }
        }
        for (u, v) in horizon {
            add([u, v, p], &mut faces, &mut alive, &mut edge_face);
        }
    }
    let faces: Vec<[usize; 3]> = faces
        .into_iter()
        .zip(alive)
        .filter_map(|(f, a)| a.then_some(f))
        .collect();
    TriMesh::new(points.to_vec(), faces)
}

/// Real test meshes: the folder in `FAIR_TEST_MESHES`, or `None` (with a printed note).
pub fn test_meshes_dir(test: &str) -> Option<std::path::PathBuf> {
    match std::env::var_os("FAIR_TEST_MESHES") {
        Some(d) => Some(std::path::PathBuf::from(d)),
        None => {
            eprintln!("note: {test}: FAIR_TEST_MESHES is not set; skipping the real-mesh part");
            None
        }
    }
}

/// `sphere` and its mirror image across the plane through the middle of its edge `(a, b)`
/// facing +x, the two sharing that edge: it has four faces (non-manifold), and `a`, `b` are
/// where the sheets meet. The mirror's faces are reversed so that it faces outward too.
pub fn spheres_sharing_an_edge(sphere: &TriMesh) -> (TriMesh, [usize; 2]) {
    let n = sphere.num_vertices();
    let mid = |e: &[usize; 2]| sphere.positions[e[0]].x + sphere.positions[e[1]].x;
    let [a, b] = *Topology::build(sphere)
        .edges
        .iter()
        .max_by(|e, f| mid(e).total_cmp(&mid(f)))
        .unwrap();
    let mirror_x = mid(&[a, b]) / 2.0;
    let copy = |v: usize| if v == a || v == b { v } else { n + v };
    let mut mesh = sphere.clone();
    mesh.positions.extend(
        sphere
            .positions
            .iter()
            .map(|p| Vec3::new(2.0 * mirror_x - p.x, p.y, p.z)),
    );
    mesh.faces.extend(
        sphere
            .faces
            .iter()
            .map(|f| [copy(f[0]), copy(f[2]), copy(f[1])]),
    );
    (mesh, [a, b])
}
