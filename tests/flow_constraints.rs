//! Held vertices: boundary, listed, outside a region, rings near the boundary — all
//! bitwise unchanged; a closed mesh needs no constraints; vertex-list files.
#![allow(clippy::needless_range_loop)] // index loops over vertices read best here

mod flow_common;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{
    fair, parse_vertex_list, read_vertex_list, Constraints, FairingOptions, NoObserver,
};
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, sphere_without_cap, NoiseKind};
use fair::{Error, TriMesh, Vec3};

fn bits(p: &Vec3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// Fair with the given constraints; return the result.
fn fair_with(mesh: &TriMesh, constraints: &Constraints) -> TriMesh {
    let topology = Topology::build(mesh);
    let mut out = mesh.clone();
    let mut energy = CotanWillmore::new(mesh, &topology).unwrap();
    let (report, _) = fair(
        &mut out,
        &topology,
        constraints,
        &mut energy,
        &FairingOptions::default(),
        None,
        &mut NoObserver,
    )
    .unwrap();
    assert!(report.accepted_steps > 0);
    assert!(report.final_energy < report.initial_energy);
    out
}

fn noisy_open_sphere() -> TriMesh {
    let mut mesh = sphere_without_cap(4, 0.5);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 5);
    // A −0.0 coordinate on a boundary vertex: `x + 0.0` would turn it into +0.0.
    let topology = Topology::build(&mesh);
    let b = (0..mesh.num_vertices())
        .find(|&v| topology.is_boundary_vertex[v])
        .unwrap();
    mesh.positions[b].x = -0.0;
    mesh
}

#[test]
fn boundary_vertices_are_bitwise_unchanged() {
    let mesh = noisy_open_sphere();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    assert!(constraints.boundary > 0);
    let out = fair_with(&mesh, &constraints);
    let mut moved = 0;
    for v in 0..mesh.num_vertices() {
        if topology.is_boundary_vertex[v] {
            assert_eq!(
                bits(&mesh.positions[v]),
                bits(&out.positions[v]),
                "boundary vertex {v} moved"
            );
        } else if mesh.positions[v] != out.positions[v] {
            moved += 1;
        }
    }
    assert!(moved > 0, "the interior should move");
}

#[test]
fn listed_region_and_ring_vertices_are_bitwise_unchanged() {
    let mesh = noisy_open_sphere();
    let topology = Topology::build(&mesh);
    let n = mesh.num_vertices();

    // --fix: every third vertex, one with a −0.0 coordinate.
    let mut fixed_mesh = mesh.clone();
    fixed_mesh.positions[3].y = -0.0;
    let list: Vec<usize> = (0..n).step_by(3).collect();
    let mut constraints = Constraints::new(&fixed_mesh, &topology);
    constraints.hold(&list).unwrap();
    let out = fair_with(&fixed_mesh, &constraints);
    for &v in &list {
        assert_eq!(
            bits(&fixed_mesh.positions[v]),
            bits(&out.positions[v]),
            "fixed vertex {v} moved"
        );
    }

    // --region: the lower half is free, everything else held.
    let region: Vec<usize> = (0..n).filter(|&v| mesh.positions[v].z < -0.2).collect();
    let mut constraints = Constraints::new(&mesh, &topology);
    constraints.restrict_to_region(&region).unwrap();
    let out = fair_with(&mesh, &constraints);
    let inside: Vec<bool> = (0..n).map(|v| region.contains(&v)).collect();
    for v in 0..n {
        if !inside[v] {
            assert_eq!(
                bits(&mesh.positions[v]),
                bits(&out.positions[v]),
                "vertex {v} outside the region moved"
            );
        }
    }
    assert!(region
        .iter()
        .any(|&v| mesh.positions[v] != out.positions[v]));

    // --fixed-rings 2: the boundary and the two rings next to it.
    let mut constraints = Constraints::new(&mesh, &topology);
    let newly = constraints.hold_rings_near_boundary(&topology, 2);
    assert!(newly > 0);
    let out = fair_with(&mesh, &constraints);
    let mut ring = vec![false; n];
    let mut front: Vec<usize> = (0..n).filter(|&v| topology.is_boundary_vertex[v]).collect();
    for &v in &front {
        ring[v] = true;
    }
    for _ in 0..2 {
        let mut next = Vec::new();
        for &v in &front {
            for &w in topology.vertex_neighbours.of(v) {
                if !ring[w] {
                    ring[w] = true;
                    next.push(w);
                }
            }
        }
        front = next;
    }
    assert_eq!(ring.iter().filter(|&&r| r).count(), constraints.num_held());
    for v in 0..n {
        if ring[v] {
            assert_eq!(
                bits(&mesh.positions[v]),
                bits(&out.positions[v]),
                "ring vertex {v} moved"
            );
        }
    }
}

#[test]
fn closed_mesh_needs_no_constraints() {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 0.02, NoiseKind::Radial, 8);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    assert_eq!(
        constraints.num_held(),
        0,
        "a closed mesh has nothing to hold"
    );
    let out = fair_with(&mesh, &constraints);
    assert!(out
        .positions
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
    // Without held vertices the system is still positive definite: M + τB with M > 0.
    let c0 = flow_common::centroid(&mesh);
    let c1 = flow_common::centroid(&out);
    assert!(
        (c0 - c1).norm() < 1e-3,
        "the mesh drifted by {:.2e}",
        (c0 - c1).norm()
    );
}

#[test]
fn unreferenced_vertices_are_held_and_kept() {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 0.02, NoiseKind::Radial, 9);
    mesh.positions.push(Vec3::new(5.0, -0.0, 7.0));
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    assert_eq!(constraints.unreferenced, 1);
    let out = fair_with(&mesh, &constraints);
    let last = mesh.num_vertices() - 1;
    assert_eq!(bits(&mesh.positions[last]), bits(&out.positions[last]));
    assert_eq!(out.num_vertices(), mesh.num_vertices());
}

#[test]
fn vertex_lists_parse_with_comments_and_name_bad_lines() {
    let text = "# held vertices\n0\n\n  7  \n3 # a trailing comment\n";
    assert_eq!(
        parse_vertex_list(text, "list.txt", 10).unwrap(),
        vec![0, 7, 3]
    );
    let err = parse_vertex_list("1\n2\n12\n", "list.txt", 10).unwrap_err();
    assert!(matches!(err, Error::BadInput(_)));
    let msg = err.to_string();
    assert!(msg.contains("list.txt:3") && msg.contains("12"), "{msg}");
    let msg = parse_vertex_list("1\n-4\n", "list.txt", 10)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("list.txt:2"), "{msg}");
    let msg = parse_vertex_list("1\nfoo\n", "list.txt", 10)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("list.txt:2") && msg.contains("foo"), "{msg}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("missing.txt");
    assert!(matches!(
        read_vertex_list(&path, 10),
        Err(Error::BadInput(_))
    ));
    let mut c = Constraints::none(5);
    assert!(c.hold(&[5]).is_err());
    assert!(c.restrict_to_region(&[9]).is_err());
}
