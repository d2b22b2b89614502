//! The sharpest test of hole filling (DESIGN §5): an icosphere with a cap cut out. The
//! Willmore minimiser meeting the sphere tangentially is the sphere itself, so the new
//! vertices must lie on it; the linear bi-Laplacian fairing of the same patch sags.

mod holes_support;

use fair::holes::{fill_holes, FillOptions, HoleFairing, HoleStatus};
use fair::scenes;
use holes_support::*;

fn fill(
    level: u32,
    fairing: HoleFairing,
) -> (fair::TriMesh, fair::TriMesh, fair::holes::FillReport) {
    let before = scenes::sphere_without_cap(level, 0.7);
    let mut mesh = before.clone();
    let report = fill_holes(
        &mut mesh,
        &FillOptions {
            fairing,
            ..Default::default()
        },
    )
    .expect("fill");
    (before, mesh, report)
}

#[test]
fn sphere_cap_level5_is_recovered_and_biharmonic_is_further_off() {
    let (before, mesh, report) = fill(5, HoleFairing::Willmore);
    assert_eq!(report.holes_found, 1);
    assert_eq!(report.holes_filled, 1);
    let hole = &report.holes[0];
    assert_eq!(hole.status, HoleStatus::Filled);
    assert_only_appended(&before, &mesh);
    let topo = assert_closed_manifold(&mesh);
    assert_eq!(topo.euler_characteristic(), 2);
    assert_eq!(topo.genus(&mesh), Some(0));
    assert!(mesh.signed_volume() > 0.0, "outward orientation");
    assert_eq!(
        hole.new_vertices,
        mesh.num_vertices() - before.num_vertices()
    );
    assert_eq!(hole.new_faces, mesh.num_faces() - before.num_faces());
    assert!(
        hole.new_vertices > 500,
        "refined to the surrounding density"
    );

    let radial = |p: &fair::Vec3| (p.norm() - 1.0).abs();
    let (max_w, rms_w) = errors(&mesh, before.num_vertices(), radial);
    println!(
        "willmore: max {max_w:.3e}, rms {rms_w:.3e}, min angle {:?}",
        hole.min_angle_deg
    );
    assert!(max_w <= 2e-3, "new vertices up to {max_w} off the sphere");
    let min_angle = hole.min_angle_deg.expect("angle");
    assert!(min_angle >= 20.0, "min angle {min_angle}°");
    let (e0, e1) = (hole.energy_before.unwrap(), hole.energy_after.unwrap());
    assert!(e1 < e0, "energy {e0} -> {e1}");

    // The same patch (same triangulation and refinement), faired linearly.
    let (before_b, mesh_b, report_b) = fill(5, HoleFairing::Biharmonic);
    assert_closed_manifold(&mesh_b);
    assert_eq!(report_b.holes[0].new_vertices, hole.new_vertices);
    assert_eq!(report_b.holes[0].new_faces, hole.new_faces);
    let (max_b, rms_b) = errors(&mesh_b, before_b.num_vertices(), radial);
    println!("biharmonic: max {max_b:.3e}, rms {rms_b:.3e}");
    assert!(max_b > 1e-2, "biharmonic unexpectedly accurate: {max_b}");
    assert!(
        max_b > 10.0 * max_w,
        "biharmonic {max_b} vs willmore {max_w}"
    );
    assert!(rms_b > 10.0 * rms_w);
    // It sags inward, as CGAL's does.
    let mean_signed: f64 = mesh_b.positions[before_b.num_vertices()..]
        .iter()
        .map(|p| p.norm() - 1.0)
        .sum::<f64>();
    assert!(mean_signed < 0.0);
}

#[test]
fn accuracy_improves_with_refinement() {
    let radial = |p: &fair::Vec3| (p.norm() - 1.0).abs();
    let (b4, m4, _) = fill(4, HoleFairing::Willmore);
    let (b5, m5, _) = fill(5, HoleFairing::Willmore);
    let (e4, _) = errors(&m4, b4.num_vertices(), radial);
    let (e5, _) = errors(&m5, b5.num_vertices(), radial);
    println!("max error L4 {e4:.3e}, L5 {e5:.3e}");
    assert!(e5 < e4, "L4 {e4} → L5 {e5}");
}

#[test]
fn no_fairing_leaves_a_flat_patch() {
    let (before, mesh, report) = fill(4, HoleFairing::None);
    assert_closed_manifold(&mesh);
    let hole = &report.holes[0];
    assert_eq!(hole.fairing_steps, 0);
    // The patch spans the plane z ≈ 0.7, far from the sphere's pole.
    let top = mesh.positions[before.num_vertices()..]
        .iter()
        .map(|p| p.z)
        .fold(f64::MIN, f64::max);
    assert!(top < 0.75, "unfaired patch reaches z = {top}");
}

#[test]
fn json_report_has_the_contract_keys() {
    let (_, _, report) = fill(3, HoleFairing::Willmore);
    let v = report.to_json();
    let h = assert_one_hole_filled_json(&v);
    assert!(h["energy_after"].as_f64().unwrap() < h["energy_before"].as_f64().unwrap());
}

/// A level-7 cap (a 520-edge loop) is graded: its uniform refinement would add about
/// 20,000 vertices. The default fill grades its sizes away from the loop and remeshes
/// twice: far fewer vertices, every angle above 20°, and 7.2e-3 off the sphere measured
/// (CGAL's fill of the level-6 cap is 0.043 off; without the remeshing this one was
/// 7.0e-2 off with 9.4° triangles).
#[test]
fn a_large_cap_is_graded_remeshed_and_stays_on_the_sphere() {
    let (before, mesh, report) = fill(7, HoleFairing::Triharmonic);
    let hole = &report.holes[0];
    assert_eq!(hole.status, HoleStatus::Filled);
    assert_eq!(hole.loop_length, 520);
    assert_only_appended(&before, &mesh);
    assert_closed_manifold(&mesh);
    assert!(
        hole.new_vertices < 2_000,
        "graded: {} new vertices",
        hole.new_vertices
    );
    let min_angle = hole.min_angle_deg.expect("angle");
    assert!(min_angle >= 20.0, "min angle {min_angle}°");
    let (max_err, rms_err) = errors(&mesh, before.num_vertices(), |p| (p.norm() - 1.0).abs());
    println!("graded cap L7: max {max_err:.3e}, rms {rms_err:.3e}, min angle {min_angle:.1}°");
    assert!(
        max_err <= 1e-2,
        "new vertices up to {max_err} off the sphere"
    );
}

/// The default fill continues the surrounding surface into the hole
/// (`FillOptions::implicit_continuation`): its quadratic part reproduces a sphere exactly,
/// so the level-5 cap's new vertices land on the sphere but for the sliver repair's small
/// tangential moves (measured 1.8e-4 against the linear triharmonic fill's 2.5e-3 and
/// CGAL's 4.6e-2).
#[test]
fn the_default_fill_continues_a_sphere_cap_onto_the_sphere() {
    let (before, continued, _) = fill(5, HoleFairing::Triharmonic);
    let mut linear = before.clone();
    fill_holes(
        &mut linear,
        &FillOptions {
            implicit_continuation: false,
            ..Default::default()
        },
    )
    .expect("fill");
    let radial = |p: &fair::Vec3| (p.norm() - 1.0).abs();
    let (max_c, _) = errors(&continued, before.num_vertices(), radial);
    let (max_l, _) = errors(&linear, before.num_vertices(), radial);
    println!("level-5 cap: continued {max_c:.2e}, linear {max_l:.2e}");
    assert_only_appended(&before, &continued);
    assert!(max_c <= 1e-3, "new vertices up to {max_c} off the sphere");
    assert!(max_c <= 0.2 * max_l, "continued {max_c} vs linear {max_l}");
}
