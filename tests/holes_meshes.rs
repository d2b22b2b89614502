//! Real meshes with holes from `FAIR_TEST_MESHES` (CI: ../shared/meshes): every hole
//! filled, the result closed and manifold, the input's vertices untouched.
//! Skipped, with a note, when the variable is not set.

mod holes_support;

use fair::holes::{fill_holes, FillOptions};
use fair::mesh::Topology;
use holes_support::*;

fn fill_file(name: &str, expected_holes: usize) {
    let Some(before) = read_test_mesh(name, "the real-mesh hole tests") else {
        return;
    };
    let t = Topology::build(&before);
    assert_eq!(t.num_boundary_loops(), expected_holes, "{name}");
    let mut mesh = before.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    for h in &report.holes {
        println!(
            "{name}: loop {} → {} new vertices, {} faces, energy {:.4?} → {:.4?}, min angle {:.1?}°, {:.3} s, {}",
            h.loop_length,
            h.new_vertices,
            h.new_faces,
            h.energy_before,
            h.energy_after,
            h.min_angle_deg,
            h.seconds,
            h.status.name()
        );
    }
    assert_eq!(report.holes_found, expected_holes);
    assert_eq!(report.holes_filled, expected_holes);
    assert_only_appended(&before, &mesh);
    let t = assert_closed_manifold(&mesh);
    // Closing a genus-0 disc-like surface keeps genus 0 (unreferenced vertices aside).
    assert_eq!(t.genus(&mesh), Some(0), "{name}");
    for h in &report.holes {
        assert!(
            h.energy_after.unwrap() <= h.energy_before.unwrap() * 1.0001,
            "{name}"
        );
        // The free tangential motion of the cotan flow slides vertices into slivers on
        // these holes (0.4° measured on the bunny); the fairing must not leave any.
        let angle = h.min_angle_deg.unwrap();
        assert!(angle >= 5.0, "{name}: patch triangle of {angle:.2}°");
    }
}

#[test]
fn stanford_bunny_five_holes() {
    fill_file("stanford-bunny.obj", 5);
}

#[test]
fn camelhead_neck() {
    fill_file("camelhead.obj", 1);
}

#[test]
fn raw_scan_with_pinched_vertices_keeps_its_outer_borders() {
    // A single range scan: bow-tie vertices where holes touch, and an outer border per
    // piece. Split the pinched vertices, keep each piece's largest boundary open, fill the
    // rest: manifold, and the only boundary left is one loop per component.
    let Some(mut mesh) = read_test_mesh("bunny-scan-bun000.obj", "the raw scan test") else {
        return;
    };
    let before = mesh.clone();
    let report = fill_holes(
        &mut mesh,
        &FillOptions {
            keep_largest_boundary: true,
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "scan: {} loops, {} filled, {} vertices split, {:.2} s",
        report.holes_found,
        report.holes_filled,
        report.split_vertices.len(),
        report.seconds
    );
    assert!(!report.split_vertices.is_empty());
    for (a, b) in before.positions.iter().zip(&mesh.positions) {
        assert_eq!(a, b);
    }
    let t = Topology::build(&mesh);
    assert!(t.is_manifold(), "{} pinched", t.pinched_vertices.len());
    assert!(t.is_consistently_oriented());
    let failed: Vec<_> = report
        .holes
        .iter()
        .filter(|h| h.status.name() == "failed")
        .collect();
    assert!(failed.is_empty(), "{failed:?}");
    assert_eq!(
        t.num_boundary_loops(),
        t.num_components,
        "one open border per piece"
    );
}
