//! Hole filling on a torus, several holes at once, a very long hole, pinched boundaries,
//! selection rules and bad input.

mod holes_support;

use fair::holes::triangulate::{
    triangulate_loop, LoopConstraints, LoopGeometry, TriangulationOptions,
};
use fair::holes::{fill_holes, FillOptions, FillReport, HoleFairing, HoleStatus, PinchedPolicy};
use fair::mesh::Topology;
use fair::scenes::{self, TorusParams};
use fair::{Error, TriMesh, Vec3};
use holes_support::*;
use std::collections::HashMap;
use std::time::Instant;

fn torus_distance(p: &Vec3) -> f64 {
    let rho = (p.x * p.x + p.y * p.y).sqrt() - 2.0;
    ((rho * rho + p.z * p.z).sqrt() - 1.0).abs()
}

#[test]
fn torus_with_hole_becomes_closed_genus_one() {
    let params = TorusParams {
        nu: 128,
        nv: 64,
        ..Default::default()
    };
    let before = scenes::torus_with_hole(&params, 0.8);
    assert_eq!(Topology::build(&before).num_boundary_loops(), 1);
    let mut mesh = before.clone();
    // The Willmore flow (the default triharmonic fill is 2.7e-3 off here with its implicit
    // continuation, 1.4e-2 without; the Willmore fill 1.9e-3: docs/holes.md, eighteenth round).
    let willmore = FillOptions {
        fairing: HoleFairing::Willmore,
        ..Default::default()
    };
    let report = fill_holes(&mut mesh, &willmore).unwrap();
    assert_eq!((report.holes_found, report.holes_filled), (1, 1));
    assert_only_appended(&before, &mesh);
    let t = assert_closed_manifold(&mesh);
    assert_eq!(t.genus(&mesh), Some(1));
    let (max, rms) = errors(&mesh, before.num_vertices(), torus_distance);
    let (max_b, _) = {
        let mut m = before.clone();
        fill_holes(
            &mut m,
            &FillOptions {
                fairing: HoleFairing::Biharmonic,
                ..Default::default()
            },
        )
        .unwrap();
        errors(&m, before.num_vertices(), torus_distance)
    };
    println!(
        "torus: {} new vertices, max {max:.3e}, rms {rms:.3e} (biharmonic max {max_b:.3e}), min angle {:?}",
        report.holes[0].new_vertices, report.holes[0].min_angle_deg
    );
    assert!(max < 5e-3, "new vertices up to {max} off the torus");
    // Measured: 2.5e-3 vs 2.0e-2 here; the Willmore error shrinks under refinement
    // (1.3e-2, 4.6e-3, 2.5e-3, 1.6e-3 at 64, 96, 128, 192 segments), the biharmonic does not.
    assert!(5.0 * max < max_b, "willmore {max} vs biharmonic {max_b}");
}

#[test]
fn several_holes_in_one_mesh() {
    let mut before = scenes::icosphere(5);
    let cut = scenes::remove_caps(&mut before, 6, 0.3, 11);
    assert_eq!(cut, 6);
    let loops = Topology::build(&before).num_boundary_loops();
    assert_eq!(loops, 6);
    let mut mesh = before.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    assert_eq!((report.holes_found, report.holes_filled), (6, 6));
    assert!(report.holes.iter().all(|h| h.status == HoleStatus::Filled));
    assert_only_appended(&before, &mesh);
    let t = assert_closed_manifold(&mesh);
    assert_eq!(t.euler_characteristic(), 2);
    let (max, _) = errors(&mesh, before.num_vertices(), |p| (p.norm() - 1.0).abs());
    println!("six holes: max radial error {max:.3e}");
    assert!(max < 2e-3, "{max}");
    let total_new: usize = report.holes.iter().map(|h| h.new_vertices).sum();
    assert_eq!(total_new, mesh.num_vertices() - before.num_vertices());
    // Sequential and parallel runs give the same mesh (up to rounding).
    let mut serial = before.clone();
    fill_holes(
        &mut serial,
        &FillOptions {
            parallel: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(serial.faces, mesh.faces);
    let diff = serial
        .positions
        .iter()
        .zip(&mesh.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    // The crate flow's parallel sums round differently inside rayon workers (measured
    // 3e-16); the module's own fairings are bitwise reproducible.
    assert!(diff < 1e-12, "serial and parallel runs differ by {diff}");
}

/// Fill every hole but the largest boundary loop of each piece, which stays open.
fn fill_keeping_largest_boundary(mesh: &mut TriMesh) -> FillReport {
    let options = FillOptions {
        keep_largest_boundary: true,
        ..Default::default()
    };
    fill_holes(mesh, &options).unwrap()
}

/// A flat `n × n` grid of unit cells in z = 0, split along alternating diagonals.
fn grid(n: usize) -> TriMesh {
    let idx = |i: usize, j: usize| i * (n + 1) + j;
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            positions.push(Vec3::new(j as f64, i as f64, 0.0));
        }
    }
    let faces = scenes::grid_faces(n, n, |i, j| {
        [idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j)]
    });
    TriMesh::new(positions, faces)
}

#[test]
fn a_long_serpentine_hole_in_bounded_time() {
    // On an icosphere (level 6, edge ≈ 0.019) remove every face touching a serpentine of
    // nine latitude arcs (z = −0.8 … 0.8, longitudes 0…300°) joined alternately at their
    // ends by meridian arcs: one long, thin, winding hole.
    let mut mesh = scenes::icosphere(6);
    let (width, end) = (0.02, 300f64.to_radians());
    let lat: Vec<f64> = (0..9).map(|k| -0.8 + 0.2 * k as f64).collect();
    let on_path = |p: &Vec3| {
        let phi = p.y.atan2(p.x).rem_euclid(std::f64::consts::TAU);
        let r = (p.x * p.x + p.y * p.y).sqrt();
        let along_arc = lat.iter().any(|&z| (p.z - z).abs() < width && phi <= end);
        let connector = (0..8).any(|k| {
            let phi_c = if k % 2 == 0 { end } else { 0.0 };
            let d = (phi - phi_c)
                .abs()
                .min(std::f64::consts::TAU - (phi - phi_c).abs());
            p.z >= lat[k] && p.z <= lat[k + 1] && d * r < width
        });
        along_arc || connector
    };
    let inside: Vec<bool> = mesh.positions.iter().map(on_path).collect();
    let faces = mesh.faces.clone();
    mesh.retain_faces(|f| !faces[f].iter().any(|&v| inside[v]));
    let t = Topology::build(&mesh);
    assert_eq!(
        t.num_boundary_loops(),
        1,
        "{:?}",
        t.boundary_component_lengths
    );
    assert!(t.pinched_vertices.is_empty());
    let hole_edges = t.boundary_component_lengths[0];
    assert!(hole_edges >= 2000, "the hole has {hole_edges} edges");

    let before = mesh.clone();
    let start = Instant::now();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let hole = &report.holes[0];
    let (max, rms) = errors(&mesh, before.num_vertices(), |p| (p.norm() - 1.0).abs());
    println!(
        "serpentine hole of {hole_edges} edges: {seconds:.2} s, {} new vertices, max error \
         {max:.2e}, rms {rms:.2e}, min angle {:?}, {:?}",
        hole.new_vertices, hole.min_angle_deg, hole.status
    );
    assert!(seconds < 30.0, "took {seconds} s");
    assert_eq!(report.holes_filled, 1);
    assert_only_appended(&before, &mesh);
    let t = assert_closed_manifold(&mesh);
    assert_eq!(t.genus(&mesh), Some(0));
    assert!(max < 1e-2, "new vertices up to {max} off the sphere");
}

#[test]
fn a_hole_in_a_plane_stays_flat_and_the_border_stays_open() {
    let n = 40;
    let mut mesh = grid(n);
    let centre = Vec3::new(20.0, 20.0, 0.0);
    let inside: Vec<bool> = mesh
        .positions
        .iter()
        .map(|p| (p - centre).norm() < 6.0)
        .collect();
    let faces = mesh.faces.clone();
    mesh.retain_faces(|f| !faces[f].iter().any(|&v| inside[v]));
    let before = mesh.clone();
    let report = fill_keeping_largest_boundary(&mut mesh);
    assert_eq!((report.holes_found, report.holes_filled), (2, 1));
    assert_only_appended(&before, &mesh);
    let t = Topology::build(&mesh);
    assert!(t.is_manifold() && t.is_consistently_oriented());
    assert_eq!(
        t.boundary_component_lengths,
        vec![4 * n],
        "only the outer border is left"
    );
    assert_eq!(t.euler_characteristic(), 1, "a disc again");
    let (max_z, _) = errors(&mesh, before.num_vertices(), |p| p.z.abs());
    assert!(max_z < 1e-9, "patch leaves the plane by {max_z}");
    let angle = report
        .holes
        .iter()
        .filter_map(|h| h.min_angle_deg)
        .fold(90.0, f64::min);
    assert!(angle >= 20.0, "min angle {angle}");
}

#[test]
fn a_5000_edge_loop_triangulates_in_well_under_a_second() {
    let k = 5000;
    let points: Vec<Vec3> = (0..k)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / k as f64;
            Vec3::new(t.cos(), t.sin(), 0.1 * (5.0 * t).sin())
        })
        .collect();
    // Mesh faces outside the loop (the loop runs counter-clockwise seen from +z with the
    // mesh on its left, i.e. inside... so the mesh lies outside: normals point down).
    let normals = vec![Some(Vec3::new(0.0, 0.0, -1.0)); k];
    let vertex_normals = vec![Vec3::new(0.0, 0.0, -1.0); k];
    let geometry = LoopGeometry {
        points: &points,
        edge_face_normals: &normals,
        vertex_normals: &vertex_normals,
    };
    let start = Instant::now();
    let faces = triangulate_loop(
        &geometry,
        &LoopConstraints::none(),
        &TriangulationOptions::default(),
    )
    .unwrap();
    let seconds = start.elapsed().as_secs_f64();
    println!("5000-edge loop: {seconds:.3} s");
    assert!(seconds < 3.0, "{seconds} s");
    assert_eq!(faces.len(), k - 2);
    // Each loop edge is used once, reversed; each diagonal twice, once each way.
    let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
    for f in &faces {
        for e in 0..3 {
            *directed.entry((f[e], f[(e + 1) % 3])).or_default() += 1;
        }
    }
    assert!(
        directed.values().all(|&c| c == 1),
        "a directed edge repeats"
    );
    for i in 0..k {
        let j = (i + 1) % k;
        assert!(
            directed.contains_key(&(j, i)),
            "loop edge {i} missing or not reversed"
        );
        assert!(!directed.contains_key(&(i, j)));
    }
    for &(a, b) in directed.keys() {
        let consecutive = (a + 1) % k == b || (b + 1) % k == a;
        if !consecutive {
            assert!(
                directed.contains_key(&(b, a)),
                "diagonal ({a}, {b}) used once"
            );
        }
    }
}

#[test]
fn the_dynamic_program_avoids_existing_edges() {
    // A square loop 0-1-2-3 whose diagonal (0, 2) already exists in the mesh: the only
    // valid triangulation uses (1, 3).
    let points = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let normals = vec![None; 4];
    let vn = vec![Vec3::zeros(); 4];
    let geometry = LoopGeometry {
        points: &points,
        edge_face_normals: &normals,
        vertex_normals: &vn,
    };
    for (blocked, want) in [((0, 2), (1, 3)), ((1, 3), (0, 2))] {
        let mut c = LoopConstraints::none();
        c.add_edge(blocked.0, blocked.1);
        let faces = triangulate_loop(&geometry, &c, &TriangulationOptions::default()).unwrap();
        assert_eq!(faces.len(), 2);
        let uses = |a: usize, b: usize| faces.iter().all(|f| f.contains(&a) && f.contains(&b));
        assert!(
            uses(want.0, want.1),
            "{faces:?} should share diagonal {want:?}"
        );
        assert!(!uses(blocked.0, blocked.1));
    }
    let mut both = LoopConstraints::none();
    both.add_edge(0, 2);
    both.add_edge(1, 3);
    assert!(triangulate_loop(&geometry, &both, &TriangulationOptions::default()).is_err());
}

#[test]
fn holes_touching_at_a_vertex_are_filled_apart_or_refused() {
    let (before, v) = pinched_sphere();
    let t = Topology::build(&before);
    assert_eq!(t.pinched_vertices, vec![v]);

    let mut refused = before.clone();
    let err = fill_holes(
        &mut refused,
        &FillOptions {
            pinched: PinchedPolicy::Refuse,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, Error::BadInput(_)));
    let msg = err.to_string();
    assert!(
        msg.contains("pinched") && msg.contains(&v.to_string()),
        "{msg}"
    );
    assert_eq!(refused, before, "a refused mesh is unchanged");

    // Two holes of one surface touch at v: each is filled on its own through v, nothing is
    // split, and v ends up with one closed fan (it used to be split, and the two copies
    // spanned one patch across the surface: a fin of coincident triangles).
    let mut mesh = before.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    assert!(
        report.split_vertices.is_empty(),
        "{:?}",
        report.split_vertices
    );
    assert_eq!((report.holes_found, report.holes_filled), (2, 2));
    for hole in &report.holes {
        assert_eq!(hole.loop_length, 3);
        assert!(hole.loop_vertices.contains(&v));
    }
    assert_eq!(
        mesh.positions.len(),
        before.positions.len(),
        "no vertex added"
    );
    assert_eq!(mesh.positions, before.positions);
    let t = Topology::build(&mesh);
    assert!(t.is_closed() && t.is_manifold() && t.is_consistently_oriented());
    assert!(t.pinched_vertices.is_empty());
}

#[test]
fn separate_sheets_touching_at_a_vertex_get_a_copy_of_it() {
    let (before, v) = spheres_touching_at_a_vertex();
    let t = Topology::build(&before);
    assert_eq!(t.pinched_vertices, vec![v]);
    let mut mesh = before.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    // Each sphere's hole closes its own sheet: filled as they are, the two closed fans
    // would meet at v, so the second sheet gets a copy.
    assert_eq!((report.holes_found, report.holes_filled), (2, 2));
    assert_eq!(report.split_vertices.len(), 1);
    assert_eq!(report.split_vertices[0].original, v);
    for (a, b) in before.positions.iter().zip(&mesh.positions) {
        assert_eq!(a, b);
    }
    assert_eq!(
        mesh.positions[report.split_vertices[0].copy],
        before.positions[v]
    );
    let t = Topology::build(&mesh);
    assert!(t.is_closed() && t.is_manifold() && t.is_consistently_oriented());
    assert_eq!(t.num_components, 2);
}

#[test]
fn selection_rules_keep_the_largest_boundary_and_limit_hole_size() {
    // A sphere with a big cap removed and a few small holes.
    let before = (1..50)
        .map(|seed| {
            let mut m = scenes::sphere_without_cap(4, 0.6);
            scenes::remove_caps(&mut m, 5, 0.2, seed);
            m
        })
        .find(|m| Topology::build(m).num_boundary_loops() >= 4)
        .expect("a scene with four holes");
    let t = Topology::build(&before);
    let lengths = t.boundary_component_lengths.clone();
    let largest = lengths[0];

    let mut kept = before.clone();
    let report = fill_keeping_largest_boundary(&mut kept);
    assert_eq!(report.holes_filled, lengths.len() - 1);
    let after = Topology::build(&kept);
    assert_eq!(after.boundary_component_lengths, vec![largest]);

    let limit = lengths[1];
    let mut limited = before.clone();
    let report = fill_holes(
        &mut limited,
        &FillOptions {
            max_hole_edges: Some(limit),
            ..Default::default()
        },
    )
    .unwrap();
    let skipped: Vec<usize> = report
        .holes
        .iter()
        .filter(|h| !h.status.is_filled())
        .map(|h| h.loop_length)
        .collect();
    assert!(skipped.iter().all(|&l| l > limit));
    assert_eq!(
        Topology::build(&limited).boundary_component_lengths,
        vec![largest]
    );

    // An open disc with its only boundary kept: nothing changes.
    let disc = scenes::sphere_without_cap(3, 0.7);
    let mut same = disc.clone();
    let report = fill_keeping_largest_boundary(&mut same);
    assert_eq!((report.holes_found, report.holes_filled), (1, 0));
    assert_eq!(same, disc);
}

#[test]
fn closed_meshes_and_bad_input() {
    // Nothing to fill.
    let sphere = scenes::icosphere(2);
    let mut m = sphere.clone();
    let r = fill_holes(&mut m, &FillOptions::default()).unwrap();
    assert_eq!((r.holes_found, r.holes_filled), (0, 0));
    assert_eq!(m, sphere);

    // A non-manifold edge: three faces on edge (0, 1).
    let mut fan = TriMesh::new(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.5, 1.0, 0.0),
            Vec3::new(0.5, -1.0, 0.0),
            Vec3::new(0.5, 0.0, 1.0),
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    );
    // Every loop runs through the edge's ends: each is left open with its reason, and the
    // mesh comes back as it was.
    let before = fan.clone();
    let r = fill_holes(&mut fan, &FillOptions::default()).unwrap();
    assert!(r.holes_found > 0);
    assert_eq!(r.holes_filled, 0);
    let reasons: Vec<String> = r
        .holes
        .iter()
        .map(|h| match &h.status {
            HoleStatus::Skipped(reason) => reason.clone(),
            other => panic!("{other:?}"),
        })
        .collect();
    // Each reason names the non-manifold edge, whether the walk passed through its ends or
    // broke off at it.
    assert!(
        reasons.iter().all(|r| r.contains("non-manifold edge")),
        "{reasons:?}"
    );
    assert_eq!(fan, before);

    // Inconsistent orientation.
    let mut flipped = TriMesh::new(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2], [1, 2, 3]],
    );
    let e = fill_holes(&mut flipped, &FillOptions::default()).unwrap_err();
    assert!(e.to_string().contains("oriented"), "{e}");

    // Indices out of range and non-finite positions: errors, not panics.
    let mut bad = TriMesh::new(vec![Vec3::zeros(); 3], vec![[0, 1, 7]]);
    assert!(matches!(
        fill_holes(&mut bad, &FillOptions::default()),
        Err(Error::BadInput(_))
    ));
    let mut nan = TriMesh::new(
        vec![
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(f64::NAN, 1.0, 0.0),
        ],
        vec![[0, 1, 2]],
    );
    assert!(matches!(
        fill_holes(&mut nan, &FillOptions::default()),
        Err(Error::BadInput(_))
    ));
    let mut empty = TriMesh::default();
    assert!(fill_holes(&mut empty, &FillOptions::default()).is_err());

    // A single triangle: its loop bounds an existing face, so it cannot be closed
    // without duplicating it; reported, mesh unchanged.
    let tri = TriMesh::new(
        vec![
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2]],
    );
    let mut m = tri.clone();
    let r = fill_holes(&mut m, &FillOptions::default()).unwrap();
    assert_eq!((r.holes_found, r.holes_filled), (1, 0));
    assert!(matches!(r.holes[0].status, HoleStatus::Failed(_)));
    assert_eq!(m, tri);
}

/// A dangling triangle on an interior edge (a non-manifold fin) beside a hole elsewhere:
/// the hole is filled, the fin's boundary is left open with a reason that names the
/// non-manifold edge, and the mesh's own vertices are kept.
#[test]
fn a_dangling_triangle_is_left_open_and_the_other_hole_filled() {
    let sphere = scenes::icosphere(3);
    let mut mesh = sphere.clone();
    // A hole: the star of vertex 0 removed.
    mesh.faces.retain(|f| !f.contains(&0));
    // A fin on an interior edge of a face far from vertex 0.
    let far = (0..mesh.num_faces())
        .max_by(|&a, &b| {
            let d = |f: usize| (mesh.triangle(f)[0] - sphere.positions[0]).norm();
            d(a).total_cmp(&d(b))
        })
        .expect("faces");
    let [a, b, _] = mesh.faces[far];
    let tip = mesh.positions[a] * 1.5;
    mesh.positions.push(tip);
    mesh.faces.push([b, a, mesh.num_vertices() - 1]);
    let before = mesh.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    assert_eq!(report.holes_filled, 1);
    let skipped: Vec<&String> = report
        .holes
        .iter()
        .filter_map(|h| match &h.status {
            HoleStatus::Skipped(reason) => Some(reason),
            _ => None,
        })
        .collect();
    assert!(!skipped.is_empty());
    assert!(
        skipped.iter().all(|r| r.contains("non-manifold edge")),
        "{skipped:?}"
    );
    assert_eq!(
        &mesh.positions[..before.num_vertices()],
        &before.positions[..]
    );
}

/// A crack: the `n × n` grid with the vertices of row `n / 2` between columns 1 and n − 1
/// doubled, the copies `width` below their originals and used by the faces below the row.
/// The crack is one hole, a slit `width` wide with edges of length 1.
fn cracked_grid(n: usize, width: f64) -> TriMesh {
    let mut mesh = grid(n);
    let row = n / 2;
    let idx = |i: usize, j: usize| i * (n + 1) + j;
    let mut copy_of = HashMap::new();
    for j in 2..n - 1 {
        let p = mesh.positions[idx(row, j)] - Vec3::new(0.0, width, 0.0);
        mesh.positions.push(p);
        copy_of.insert(idx(row, j), mesh.positions.len() - 1);
    }
    for f in 0..mesh.faces.len() {
        let face = mesh.faces[f];
        let centroid_y = face.iter().map(|&v| mesh.positions[v].y).sum::<f64>() / 3.0;
        if centroid_y < row as f64 {
            mesh.faces[f] = face.map(|v| copy_of.get(&v).copied().unwrap_or(v));
        }
    }
    mesh
}

#[test]
fn a_crack_far_narrower_than_its_edges_is_closed_without_a_spike() {
    // Cracks 1e-5 … 1e-8 wide with unit edges (narrower ones are skipped as enclosing no
    // area): the refinement of such a slit is all
    // sliver triangles, whose operator weights once sent the fairing's new vertices
    // hundreds of edge lengths off the surface. Whatever the fill, every new vertex stays
    // within the crack's own reach, the result is closed where the crack was, and the
    // report says when the fairing was given up.
    for width in [1e-5, 1e-6, 1e-7, 1e-8] {
        let before = cracked_grid(12, width);
        let mut mesh = before.clone();
        let options = FillOptions {
            keep_largest_boundary: true,
            ..FillOptions::default()
        };
        let report = fill_holes(&mut mesh, &options).unwrap();
        let crack: Vec<_> = report
            .holes
            .iter()
            .filter(|h| h.status.is_filled())
            .collect();
        assert_eq!(crack.len(), 1, "width {width}: one crack filled");
        for p in &mesh.positions[before.positions.len()..] {
            assert!(
                p.z.abs() <= 1.0 && (1.0..=11.0).contains(&p.x) && (p.y - 6.0).abs() <= 1.0,
                "width {width}: new vertex {p:?} off the crack"
            );
        }
        let energy = crack[0].energy_after.unwrap();
        assert!(
            energy.is_finite() && energy < 4.0 * std::f64::consts::PI,
            "width {width}: {energy}"
        );
        let t = Topology::build(&mesh);
        assert_eq!(
            t.boundary_component_lengths,
            vec![48],
            "width {width}: only the border open"
        );
    }
}

#[test]
fn coordinates_near_the_floating_point_range_never_give_non_finite_vertices() {
    // At 1e80 the fairing's squared areas overflow and its solve fails; the fill falls back
    // to the loop's triangulation instead of appending NaN positions.
    let mut before = scenes::sphere_without_cap(3, 0.5);
    for p in &mut before.positions {
        *p *= 1e80;
    }
    let mut mesh = before.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    assert_eq!(report.holes_filled, 1);
    assert!(mesh
        .positions
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
    assert!(Topology::build(&mesh).is_closed());
}
