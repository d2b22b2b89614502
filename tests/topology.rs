//! Topology on generated scenes and on small hand-made defects.

use fair::mesh::Topology;
use fair::scenes::{self, TorusParams};
use fair::{TriMesh, Vec3};

fn disjoint_union(a: &TriMesh, b: &TriMesh) -> TriMesh {
    let mut m = a.clone();
    let off = m.positions.len();
    m.positions
        .extend(b.positions.iter().map(|p| p + Vec3::new(5.0, 0.0, 0.0)));
    m.faces
        .extend(b.faces.iter().map(|f| [f[0] + off, f[1] + off, f[2] + off]));
    m
}

#[test]
fn icosphere_is_a_closed_genus_zero_manifold() {
    for level in 0..4 {
        let mesh = scenes::icosphere(level);
        assert_eq!(mesh.num_vertices(), 10 * 4usize.pow(level) + 2);
        let t = Topology::build(&mesh);
        assert_eq!(t.euler_characteristic(), 2);
        assert_eq!(t.genus(&mesh), Some(0));
        assert!(t.is_closed() && t.is_manifold() && t.is_consistently_oriented());
        assert_eq!(t.num_components, 1);
        assert!(mesh.signed_volume() > 0.0, "outward orientation");
    }
}

#[test]
fn uv_sphere_is_closed_genus_zero() {
    let mesh = scenes::uv_sphere(24, 12);
    let t = Topology::build(&mesh);
    assert_eq!(t.euler_characteristic(), 2);
    assert_eq!(t.genus(&mesh), Some(0));
    assert!(mesh.signed_volume() > 0.0);
}

#[test]
fn torus_has_genus_one() {
    for jitter in [0.0, 0.4] {
        let mesh = scenes::torus(&TorusParams {
            jitter,
            ..Default::default()
        });
        let t = Topology::build(&mesh);
        assert_eq!(t.euler_characteristic(), 0);
        assert_eq!(t.genus(&mesh), Some(1));
        assert!(t.is_manifold() && t.is_consistently_oriented());
        assert!(mesh.signed_volume() > 0.0, "outward orientation");
    }
}

#[test]
fn sphere_without_cap_is_a_disc() {
    let mesh = scenes::sphere_without_cap(4, 0.7);
    let t = Topology::build(&mesh);
    assert_eq!(t.euler_characteristic(), 1);
    assert_eq!(t.num_boundary_loops(), 1);
    assert_eq!(t.genus(&mesh), None, "open meshes have no genus figure");
    assert!(mesh.positions.iter().all(|p| p.z <= 0.7));
    // The ordered loop is a cycle along boundary edges with the mesh on its left.
    let loops = t.boundary_loops(&mesh);
    assert_eq!(loops.len(), 1);
    let cycle = &loops[0];
    assert_eq!(cycle.len(), t.num_boundary_edges());
    for k in 0..cycle.len() {
        let (a, b) = (cycle[k], cycle[(k + 1) % cycle.len()]);
        assert!(t.is_boundary_vertex[a]);
        // a→b must be a half-edge of some face (the face lies to the left of the loop).
        assert!(mesh
            .faces
            .iter()
            .any(|f| (0..3).any(|i| f[i] == a && f[(i + 1) % 3] == b)));
    }
}

#[test]
fn torus_with_hole_keeps_genus_in_euler_characteristic() {
    let mesh = scenes::torus_with_hole(&TorusParams::default(), 0.6);
    let t = Topology::build(&mesh);
    assert_eq!(t.num_boundary_loops(), 1);
    // χ = 2 − 2g − b = −1 for a torus with one hole.
    assert_eq!(t.euler_characteristic(), -1);
}

#[test]
fn scattered_caps_make_separate_loops() {
    let mut mesh = scenes::icosphere(4);
    let cut = scenes::remove_caps(&mut mesh, 6, 0.25, 7);
    assert_eq!(cut, 6);
    let t = Topology::build(&mesh);
    assert_eq!(t.num_boundary_loops(), 6);
    assert_eq!(t.boundary_loops(&mesh).len(), 6);
    assert_eq!(t.euler_characteristic(), 2 - 6);
}

#[test]
fn two_components_are_counted() {
    let a = scenes::icosphere(1);
    let b = scenes::torus(&TorusParams::default());
    let mesh = disjoint_union(&a, &b);
    let t = Topology::build(&mesh);
    assert_eq!(t.num_components, 2);
    assert_eq!(t.component_genera(&mesh), Some(vec![0, 1]));
    assert_eq!(t.genus(&mesh), Some(1));
}

#[test]
fn pinched_vertex_is_found() {
    // Two tetrahedra sharing vertex 0 only.
    let p = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    let positions = vec![
        p(0.0, 0.0, 0.0),
        p(1.0, 0.0, 0.0),
        p(0.0, 1.0, 0.0),
        p(0.0, 0.0, 1.0),
        p(-1.0, 0.0, 0.0),
        p(0.0, -1.0, 0.0),
        p(0.0, 0.0, -1.0),
    ];
    let tet = |a, b, c, d| vec![[a, c, b], [a, b, d], [a, d, c], [b, c, d]];
    let mut faces = tet(0, 1, 2, 3);
    faces.extend(tet(0, 4, 5, 6));
    let mesh = TriMesh::new(positions, faces);
    let t = Topology::build(&mesh);
    assert_eq!(t.pinched_vertices, vec![0]);
    assert!(!t.is_manifold());
    assert_eq!(t.non_manifold_edges.len(), 0);
    let err = t.require_manifold("fairing").unwrap_err().to_string();
    assert!(err.contains("pinched") && err.contains("vertex 0"), "{err}");
}

#[test]
fn non_manifold_edge_is_found() {
    let p = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    let positions = vec![
        p(0.0, 0.0, 0.0),
        p(1.0, 0.0, 0.0),
        p(0.5, 1.0, 0.0),
        p(0.5, -1.0, 0.0),
        p(0.5, 0.0, 1.0),
    ];
    let mesh = TriMesh::new(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
    let t = Topology::build(&mesh);
    assert_eq!(t.non_manifold_edges.len(), 1);
    assert_eq!(t.edges[t.non_manifold_edges[0]], [0, 1]);
    assert_eq!(t.edge_face_count[t.non_manifold_edges[0]], 3);
    let err = t.require_manifold("fairing").unwrap_err().to_string();
    assert!(err.contains("(0, 1)"), "{err}");
}

#[test]
fn flipped_face_breaks_orientation() {
    let mut mesh = scenes::icosphere(2);
    mesh.faces[10].swap(0, 1);
    let t = Topology::build(&mesh);
    assert_eq!(t.inconsistent_edges.len(), 3);
    assert!(!t.is_consistently_oriented());
    assert_eq!(t.genus(&mesh), None);
}

#[test]
fn unreferenced_vertices_do_not_count_as_components() {
    let mut mesh = scenes::icosphere(1);
    mesh.positions.push(Vec3::new(9.0, 9.0, 9.0));
    let t = Topology::build(&mesh);
    assert_eq!(t.num_components, 1);
    assert_eq!(t.num_referenced_vertices, mesh.num_vertices() - 1);
    assert_eq!(t.euler_characteristic(), 2);
}

/// The 32-bit stars the energies keep list, for every vertex, the corners `vertex_corners`
/// lists, in the same order, also for a vertex no face uses.
#[test]
fn vertex_stars_equal_the_corner_lists() {
    use fair::mesh::topology::{vertex_corners, VertexStars};
    let mut mesh = scenes::icosphere(2);
    mesh.positions.push(Vec3::new(5.0, 0.0, 0.0));
    let n = mesh.num_vertices();
    let (offsets, corners) = vertex_corners(n, &mesh.faces);
    let stars = VertexStars::build(n, &mesh.faces).unwrap();
    for v in 0..n {
        let expected: Vec<u32> = corners[offsets[v]..offsets[v + 1]]
            .iter()
            .map(|&c| c as u32)
            .collect();
        assert_eq!(stars.of(v), &expected[..], "vertex {v}");
        assert_eq!(stars.is_used(v), v + 1 < n, "vertex {v}");
    }
}
