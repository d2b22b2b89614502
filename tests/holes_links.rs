//! `fair::holes::links::HoleLinks` (the light connectivity hole filling builds instead of
//! the full `Topology`) against `Topology` on meshes with holes, pinched boundary vertices,
//! non-manifold and inconsistently oriented edges, and on the shared real meshes (with
//! `FAIR_TEST_MESHES`).

mod holes_support;

use fair::holes::links::HoleLinks;
use fair::mesh::topology::{halfedge_vertices, NONE};
use fair::mesh::Topology;
use fair::scenes::{self, TorusParams};
use fair::{TriMesh, Vec3};
use std::collections::BTreeSet;

/// Every relation `HoleLinks` offers agrees with `Topology`'s.
fn assert_agrees(mesh: &TriMesh, name: &str) {
    let t = Topology::build(mesh);
    let l = HoleLinks::build(mesh);
    let edge = |e: usize| t.edges[e];
    let non_manifold: Vec<([usize; 2], usize)> = t
        .non_manifold_edges
        .iter()
        .map(|&e| (edge(e), t.edge_face_count[e] as usize))
        .collect();
    assert_eq!(
        l.non_manifold_edges, non_manifold,
        "{name}: non-manifold edges"
    );
    let inconsistent: Vec<[usize; 2]> = t.inconsistent_edges.iter().map(|&e| edge(e)).collect();
    assert_eq!(
        l.inconsistent_edges, inconsistent,
        "{name}: inconsistent edges"
    );
    for v in 0..mesh.num_vertices() {
        let ours: BTreeSet<usize> = l.faces_of(v).collect();
        let theirs: BTreeSet<usize> = t.vertex_faces.of(v).iter().copied().collect();
        assert_eq!(ours, theirs, "{name}: faces of {v}");
        assert_eq!(
            l.valence(v),
            t.vertex_faces.of(v).len(),
            "{name}: valence {v}"
        );
        assert_eq!(
            l.is_boundary_vertex(v),
            t.is_boundary_vertex[v],
            "{name}: boundary {v}"
        );
        let mut ring = l.neighbours(mesh, v);
        ring.sort_unstable();
        assert_eq!(ring, t.vertex_neighbours.of(v), "{name}: one-ring of {v}");
    }
    if !(t.non_manifold_edges.is_empty() && t.inconsistent_edges.is_empty()) {
        return;
    }
    // On the meshes hole filling accepts: loops, pinched vertices, boundary faces.
    assert_eq!(
        l.boundary_loops(mesh),
        t.boundary_loops(mesh),
        "{name}: boundary loops"
    );
    let pinched: Vec<usize> = t
        .pinched_vertices
        .iter()
        .copied()
        .filter(|&v| t.is_boundary_vertex[v])
        .collect();
    assert_eq!(
        l.pinched_boundary_vertices(mesh),
        pinched,
        "{name}: pinched"
    );
    for h in 0..3 * mesh.num_faces() {
        let (a, b) = halfedge_vertices(&mesh.faces, h);
        let boundary = t.twin[h] == NONE;
        assert_eq!(
            l.boundary_face_of_edge(mesh, a, b),
            boundary.then_some(h / 3),
            "{name}: boundary face of {a} → {b}"
        );
    }
}

#[test]
fn links_agree_with_the_topology_on_meshes_with_holes() {
    assert_agrees(&scenes::icosphere(2), "closed sphere");
    assert_agrees(&scenes::sphere_without_cap(3, 0.6), "sphere cap");
    let params = TorusParams {
        nu: 48,
        nv: 24,
        ..Default::default()
    };
    assert_agrees(&scenes::torus_with_hole(&params, 0.8), "torus");
    let mut holes = scenes::icosphere(4);
    let removed = scenes::remove_caps(&mut holes, 5, 0.3, 7);
    assert!(removed > 0);
    assert_agrees(&holes, "five caps");
    assert_agrees(&scenes::random_patch(12, 9, 0.3, 3), "open patch");
    let (pinched, v) = holes_support::pinched_sphere();
    assert_eq!(
        HoleLinks::build(&pinched).pinched_boundary_vertices(&pinched),
        [v]
    );
    assert_agrees(&pinched, "pinched sphere");
}

#[test]
fn links_report_the_edges_hole_filling_refuses() {
    let apex = |z: f64| Vec3::new(0.5, 0.0, z);
    let positions = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.5, 1.0, 0.0),
        Vec3::new(0.5, -1.0, 0.0),
        apex(1.0),
        apex(-1.0),
    ];
    // Three and four faces on edge (0, 1), in both directions.
    for faces in [
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 0, 5]],
        vec![[1, 0, 2], [1, 0, 3], [1, 0, 4]],
    ] {
        let mesh = TriMesh::new(positions.clone(), faces.clone());
        let l = HoleLinks::build(&mesh);
        assert_eq!(l.non_manifold_edges, [([0, 1], faces.len())], "{faces:?}");
        assert_agrees(&mesh, "non-manifold fan");
    }
    // Two faces running the same way along (1, 2), from either side.
    for faces in [vec![[0, 1, 2], [1, 2, 3]], vec![[2, 1, 0], [3, 2, 1]]] {
        let square = TriMesh::new(positions[..4].to_vec(), faces.clone());
        assert_eq!(
            HoleLinks::build(&square).inconsistent_edges,
            [[1, 2]],
            "{faces:?}"
        );
        assert_agrees(&square, "inconsistent square");
    }
}

#[test]
fn links_agree_with_the_topology_on_the_shared_meshes() {
    let Ok(dir) = std::env::var("FAIR_TEST_MESHES") else {
        eprintln!("FAIR_TEST_MESHES not set: shared meshes skipped");
        return;
    };
    for name in ["bunny-scan-bun000", "stanford-bunny", "camelhead", "spot"] {
        let path = std::path::Path::new(&dir).join(format!("{name}.obj"));
        let mesh = fair::io::read_mesh(&path).unwrap().mesh;
        assert_agrees(&mesh, name);
    }
}

/// Patching the links around split pinched vertices gives what a fresh build of the split
/// mesh gives (two spheres touching at a vertex, and bunny-scan-bun000 with its pinched
/// border vertices when `FAIR_TEST_MESHES` is set).
#[test]
fn links_after_splits_equal_a_fresh_build() {
    let mut meshes = vec![(
        "spheres touching at a vertex".to_string(),
        holes_support::spheres_touching_at_a_vertex().0,
    )];
    match std::env::var("FAIR_TEST_MESHES") {
        Ok(dir) => {
            let path = std::path::Path::new(&dir).join("bunny-scan-bun000.obj");
            let mesh = fair::io::read_mesh(&path).expect("bun000").mesh;
            meshes.push(("bunny-scan-bun000".into(), mesh));
        }
        Err(_) => eprintln!("FAIR_TEST_MESHES unset: bunny-scan-bun000 skipped"),
    }
    for (name, mut mesh) in meshes {
        let links = HoleLinks::build(&mesh);
        let splits = fair::holes::loops::split_pinched_boundary_vertices(&mut mesh, &links);
        assert!(!splits.is_empty(), "{name}: something to split");
        assert_eq!(
            links.clone().after_splits(&mesh, &splits),
            HoleLinks::build(&mesh),
            "{name}"
        );
    }
}
