//! Hole filling against ground truth on a real mesh (from `FAIR_TEST_MESHES`; CI:
//! ../shared/meshes): two seeded holes (3 % and 1 % of the area) cut from bob_tri, filled
//! with the default pipeline. The new triangles must not be slivers (no angle below 20°
//! unless the loop forces it) and the new vertices must lie close to the removed surface;
//! and bunny-scan-bun000's jagged 1,406-edge border, filled with no angle below what its
//! loop forces; and sixty holes of one to eight faces cut from rocker-arm. Skipped, with a
//! note, when the variable is not set. The full comparison with CGAL is
//! `examples/holes_real.rs` (docs/holes.md).

#[path = "../examples/support/cut_holes.rs"]
mod cut_holes;
mod holes_support;

use cut_holes::{
    cut_below_plane, cut_holes, fan_bound_deg, fan_forced_angle_deg, forced_angle_deg, CutHole,
};
use fair::holes::{fill_holes, FillOptions, FillReport, HoleFairing, HoleReport};
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::TriMesh;
use holes_support::*;

/// The cut mesh and its holes, or `None` (with a note) without `FAIR_TEST_MESHES`.
fn cut_bob() -> Option<(TriMesh, Vec<CutHole>, f64)> {
    let mesh = read_test_mesh("bob_tri.obj", "the real-mesh accuracy test")?;
    let edge = mean_edge_length(&mesh, &Topology::build(&mesh));
    let (cut, holes) = cut_holes(&mesh, &[0.03, 0.01], 1004).expect("two disc holes");
    Some((cut, holes, edge))
}

/// `mesh` with about `fraction` of its interior edges flipped (seeded; no two flips share a
/// face, and only where both new triangles keep their orientation): a non-Delaunay
/// tessellation of nearly the same surface, with negative cotan weights across every flip.
fn with_flips(mesh: &TriMesh, fraction: f64, seed: u64) -> TriMesh {
    let topology = Topology::build(mesh);
    let mut rng = fair::util::SplitMix64::new(seed);
    let mut out = mesh.clone();
    let mut touched = vec![false; mesh.num_faces()];
    let normal = |m: &TriMesh, f: [usize; 3]| {
        let p = |i: usize| m.positions[f[i]];
        (p(1) - p(0)).cross(&(p(2) - p(0)))
    };
    for h in 0..topology.twin.len() {
        let t = topology.twin[h];
        if t == fair::mesh::topology::NONE || t < h || rng.uniform() >= fraction {
            continue;
        }
        let (f, g) = (h / 3, t / 3);
        if touched[f] || touched[g] {
            continue;
        }
        let (a, b) = (mesh.faces[f][h % 3], mesh.faces[f][(h % 3 + 1) % 3]);
        let c = mesh.faces[f][(h % 3 + 2) % 3];
        let d = mesh.faces[g][(t % 3 + 2) % 3];
        let (new_f, new_g) = ([a, d, c], [d, b, c]);
        let before = normal(mesh, mesh.faces[f]) + normal(mesh, mesh.faces[g]);
        if normal(mesh, new_f).dot(&before) <= 0.0 || normal(mesh, new_g).dot(&before) <= 0.0 {
            continue;
        }
        if topology.vertex_neighbours.of(c).contains(&d) {
            continue;
        }
        touched[f] = true;
        touched[g] = true;
        out.faces[f] = new_f;
        out.faces[g] = new_g;
    }
    out
}

/// The index among `holes` of the cut hole that report `h` filled.
fn cut_hole_of(holes: &[CutHole], h: &HoleReport) -> usize {
    holes
        .iter()
        .position(|c| h.loop_vertices.contains(&c.loop_vertices[0]))
        .expect("the report's loop is a cut hole")
}

/// RMS distance (mean edge lengths) of each hole's new vertices to its removed surface;
/// the new vertices are appended hole by hole in the report's order.
fn rms_per_hole(
    cut: &TriMesh,
    filled: &TriMesh,
    report: &FillReport,
    holes: &[CutHole],
    edge: f64,
) -> Vec<f64> {
    let mut next = cut.num_vertices();
    let mut rms = vec![f64::NAN; holes.len()];
    for h in &report.holes {
        let new = &filled.positions[next..next + h.new_vertices];
        next += h.new_vertices;
        let i = cut_hole_of(holes, h);
        let d = holes[i].truth.distances(new);
        rms[i] = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt() / edge;
    }
    rms
}

fn fill(cut: &TriMesh, fairing: HoleFairing) -> (TriMesh, FillReport) {
    let mut mesh = cut.clone();
    let options = FillOptions {
        fairing,
        ..FillOptions::default()
    };
    let report = fill_holes(&mut mesh, &options).expect("fill");
    (mesh, report)
}

#[test]
fn cut_holes_in_bob_are_filled_close_to_the_truth_without_slivers() {
    let Some((cut, holes, edge)) = cut_bob() else {
        return;
    };
    let (mesh, report) = fill(&cut, FillOptions::default().fairing);
    assert_eq!((report.holes_found, report.holes_filled), (2, 2));
    assert_only_appended(&cut, &mesh);
    let t = assert_closed_manifold(&mesh);
    assert_eq!(t.genus(&mesh), Some(1), "bob is a torus again");
    for h in &report.holes {
        let forced = forced_angle_deg(&cut, &h.loop_vertices);
        let angle = h.min_angle_deg.expect("angle");
        println!(
            "loop {}: min angle {angle:.1}° (forced {forced:.1}°)",
            h.loop_length
        );
        assert!(angle >= 20.0_f64.min(forced), "a {angle:.1}° sliver");
    }
    let rms = rms_per_hole(&cut, &mesh, &report, &holes, edge);
    let (mesh_b, report_b) = fill(&cut, HoleFairing::Biharmonic);
    let rms_b = rms_per_hole(&cut, &mesh_b, &report_b, &holes, edge);
    for (i, hole) in holes.iter().enumerate() {
        println!(
            "{:.0} % hole: RMS {:.3} (biharmonic {:.3}) mean edge lengths",
            100.0 * hole.fraction,
            rms[i],
            rms_b[i]
        );
        // Measured 0.173 and 0.008 (biharmonic 0.269 and 0.006).
        assert!(rms[i] < 0.25, "hole {i}: RMS {} mean edge lengths", rms[i]);
    }
    let (sum, sum_b): (f64, f64) = (rms.iter().sum(), rms_b.iter().sum());
    assert!(sum < 0.8 * sum_b, "triharmonic {sum} vs biharmonic {sum_b}");
}

/// A long loop across the model: spot cut below a plane through the lowest tenth of its
/// vertices along its longest axis (a 64-edge loop, 14 % of the area). Filled closed and
/// bitwise unchanged elsewhere, no sliver the loop does not force, and close to the removed
/// surface: measured 0.741 mean edge lengths RMS (CGAL 1.195 in `holes_real --plane-cuts
/// 0.1`).
#[test]
fn a_plane_cut_across_spot_is_filled_close_to_the_truth() {
    let Some(mesh) = read_test_mesh("spot.obj", "the plane-cut test") else {
        return;
    };
    let edge = mean_edge_length(&mesh, &Topology::build(&mesh));
    let (cut, holes) = cut_below_plane(&mesh, 0.1, None).expect("simple loops");
    assert_eq!(holes.len(), 1);
    assert!(
        (0.05..0.3).contains(&holes[0].fraction),
        "{}",
        holes[0].fraction
    );
    let (filled, report) = fill(&cut, FillOptions::default().fairing);
    assert_eq!((report.holes_found, report.holes_filled), (1, 1));
    assert_only_appended(&cut, &filled);
    assert_closed_manifold(&filled);
    let h = &report.holes[0];
    let forced = forced_angle_deg(&cut, &h.loop_vertices);
    let angle = h.min_angle_deg.expect("angle");
    assert!(angle >= 20.0_f64.min(forced), "a {angle:.1}° sliver");
    let rms = rms_per_hole(&cut, &filled, &report, &holes, edge)[0];
    println!(
        "plane cut: {} edges, RMS {rms:.3} mean edge lengths",
        h.loop_length
    );
    assert!(rms < 0.9, "RMS {rms} mean edge lengths");
}

/// The smallest angle of the flat fan triangle with spokes `l0`, `l1` around angle `phi`
/// (degrees).
fn fan_triangle_min_deg(l0: f64, l1: f64, phi: f64) -> f64 {
    let p = phi.to_radians();
    let c = (l0 * l0 + l1 * l1 - 2.0 * l0 * l1 * p.cos()).sqrt();
    let a = (l0.min(l1) * p.sin() / c).asin().to_degrees();
    phi.min(a).min(180.0 - phi - a)
}

/// The fan bound (equal shares of the corner's angle and of the spoke growth) against a
/// direct search over unequal two- and three-triangle fans: never below it by more than the
/// grid's resolution, and on the Stanford bunny's corner (55.1°, edges 8.8× apart) 15.75°.
/// A square's corner (90°, equal edges) gives 45°, below the "forced" 90°.
#[test]
fn the_fan_bound_is_the_best_flat_fan() {
    for (theta, ratio) in [(55.08, 8.82), (90.0, 1.0), (40.0, 3.0), (120.0, 6.0)] {
        let bound = fan_bound_deg(theta, ratio);
        let mut best: f64 = fan_triangle_min_deg(1.0, ratio, theta);
        let steps = 200;
        for i in 1..steps {
            let share = theta * i as f64 / steps as f64;
            for j in 0..=steps {
                // Spoke between the two edges, geometric in the ratio.
                let l = ratio.powf(j as f64 / steps as f64);
                let two = fan_triangle_min_deg(1.0, l, share).min(fan_triangle_min_deg(
                    l,
                    ratio,
                    theta - share,
                ));
                best = best.max(two);
            }
        }
        for i in 1..60 {
            for k in 1..60 - i {
                let (s1, s2) = (theta * i as f64 / 60.0, theta * k as f64 / 60.0);
                for j1 in 0..=30 {
                    for j2 in j1..=30 {
                        let (l1, l2) = (ratio.powf(j1 as f64 / 30.0), ratio.powf(j2 as f64 / 30.0));
                        let three = fan_triangle_min_deg(1.0, l1, s1)
                            .min(fan_triangle_min_deg(l1, l2, s2))
                            .min(fan_triangle_min_deg(l2, ratio, theta - s1 - s2));
                        best = best.max(three);
                    }
                }
            }
        }
        println!("corner {theta}°, ratio {ratio}: bound {bound:.3}°, search {best:.3}°");
        assert!(
            best <= bound + 0.2,
            "{theta}, {ratio}: search {best} above bound {bound}"
        );
    }
    assert!((fan_bound_deg(55.08, 8.82) - 15.75).abs() < 0.01);
    assert!((fan_bound_deg(90.0, 1.0) - 45.0).abs() < 1e-9);
    let square = TriMesh::new(
        vec![
            fair::Vec3::new(0.0, 0.0, 0.0),
            fair::Vec3::new(1.0, 0.0, 0.0),
            fair::Vec3::new(1.0, 1.0, 0.0),
            fair::Vec3::new(0.0, 1.0, 0.0),
        ],
        vec![],
    );
    let lp = [0, 1, 2, 3];
    assert!((forced_angle_deg(&square, &lp) - 90.0).abs() < 1e-9);
    assert!((fan_forced_angle_deg(&square, &lp) - 45.0).abs() < 1e-9);
}

/// bunny-scan-bun000's outer border (1,406 edges, a single-view scan's jagged rim): the
/// patch's smallest angle is at least what the loop forces (its smallest corner, 7.5°),
/// and the mesh's existing vertices keep their positions. The angle search needs one step per
/// sliver there: with a fixed 8 steps the patch kept a 3.7° cap.
/// bunny-scan-bun000 as read, then filled with the default options (`None` with a note
/// when `FAIR_TEST_MESHES` is not set): the input, the filled mesh and the report.
fn filled_scan(test: &str) -> Option<(TriMesh, TriMesh, FillReport)> {
    let input = read_test_mesh("bunny-scan-bun000.obj", test)?;
    let mut mesh = input.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).expect("fill");
    Some((input, mesh, report))
}

#[test]
fn a_scans_jagged_border_gets_no_angle_below_what_it_forces() {
    let Some((input, mesh, report)) = filled_scan("the scan border test") else {
        return;
    };
    // Its pinched border vertices are split (their faces renumbered), so only the
    // positions are a prefix.
    assert_eq!(
        &mesh.positions[..input.num_vertices()],
        &input.positions[..]
    );
    let border = report
        .holes
        .iter()
        .max_by_key(|h| h.loop_length)
        .expect("holes");
    assert!(border.loop_length > 1000, "{}", border.loop_length);
    let forced = forced_angle_deg(&mesh, &border.loop_vertices);
    let angle = border.min_angle_deg.expect("filled");
    println!(
        "border: {} edges, forced {forced:.1}°, smallest new angle {angle:.1}°",
        border.loop_length
    );
    assert!(
        angle >= forced.min(20.0) - 1e-9,
        "smallest angle {angle}° below the loop's forced {forced}°"
    );
}

/// bunny-scan-bun000's 8-edge hole whose smallest corner is 100.5°: one split or collapse
/// at a time never beats its first refinement (16.7°), two do (20.5°, three new vertices),
/// so the angle search tries pairs of edits on patches this small.
#[test]
fn a_small_scan_hole_gets_no_sliver_it_does_not_force() {
    let Some((_, mesh, report)) = filled_scan("the small scan hole test") else {
        return;
    };
    let hole = report
        .holes
        .iter()
        .find(|h| h.loop_length == 8 && forced_angle_deg(&mesh, &h.loop_vertices) > 90.0)
        .expect("the 8-edge hole with a 100° smallest corner");
    let angle = hole.min_angle_deg.expect("filled");
    assert!(angle >= 20.0, "smallest new angle {angle}°");
}

#[test]
fn a_non_delaunay_tessellation_around_the_holes_does_not_throw_the_fill_off() {
    for name in ["bob_tri", "spot"] {
        let test = "the non-Delaunay tessellation test";
        let Some(clean) = read_test_mesh(&format!("{name}.obj"), test) else {
            return;
        };
        // Nearly the same surface, with 30 % of its edges flipped: negative cotan weights
        // across every flip, as on a decimated or remeshed-by-hand scan.
        let mesh = with_flips(&clean, 0.3, 7);
        let edge = mean_edge_length(&mesh, &Topology::build(&mesh));
        // The operator's effect is measured on the linear fill alone: the implicit
        // continuation projects either fill onto the same surface where it applies.
        let linear = FillOptions {
            implicit_continuation: false,
            ..FillOptions::default()
        };
        let classical = FillOptions {
            triharmonic_operator: fair::holes::PolyharmonicOperator::CLASSICAL,
            ..linear.clone()
        };
        let (mut sum, mut sum_linear, mut sum_classical) = (0.0, 0.0, 0.0);
        for seed in [1004, 1005, 1006] {
            let (cut, holes) = cut_holes(&mesh, &[0.03, 0.01], seed).expect("two disc holes");
            let mut rms = Vec::new();
            for options in [FillOptions::default(), linear.clone(), classical.clone()] {
                let mut filled = cut.clone();
                let report = fill_holes(&mut filled, &options).expect("fill");
                assert_eq!(report.holes_filled, 2);
                rms.push(rms_per_hole(&cut, &filled, &report, &holes, edge));
            }
            println!(
                "{name} seed {seed}: RMS {:.3?}, linear {:.3?}, classical {:.3?}",
                rms[0], rms[1], rms[2]
            );
            for &r in rms[0].iter().chain(&rms[1]) {
                assert!(r < 0.4, "{name} seed {seed}: RMS {r} mean edge lengths");
            }
            sum += rms[0].iter().sum::<f64>();
            sum_linear += rms[1].iter().sum::<f64>();
            sum_classical += rms[2].iter().sum::<f64>();
        }
        println!("{name}: RMS sums {sum:.3}, linear {sum_linear:.3}, classical {sum_classical:.3}");
        // Measured bob 0.268 against 2.044, spot 0.327 against 2.302; with the continuation
        // 0.185 and 0.292.
        assert!(
            sum_linear < 0.5 * sum_classical,
            "{name}: {sum_linear} vs classical {sum_classical}"
        );
        assert!(sum <= sum_linear, "{name}: {sum} vs linear {sum_linear}");
    }
}

/// Sixty holes of one to eight faces cut from rocker-arm (seeded, each a disc, three rings
/// apart), the kind a genus-3 model with a hundred small defects has: every one is filled,
/// with no new angle below min(20°, the angle its loop forces) and its new vertices (where
/// it has any) within a fifth of a mean edge of the removed surface. The published holes
/// that miss the angle are scan loops with long edges beside short ones (docs/holes.md,
/// twentieth round); a regular triangulation's small holes must not.
#[test]
fn many_small_holes_in_a_regular_mesh_get_no_sliver_they_do_not_force() {
    let Some(mesh) = read_test_mesh("rocker-arm.obj", "the small-holes test") else {
        return;
    };
    let edge = mean_edge_length(&mesh, &Topology::build(&mesh));
    let face = 1.0 / mesh.num_faces() as f64;
    let fractions: Vec<f64> = (0..60).map(|i| (1 + i % 8) as f64 * face).collect();
    let (cut, holes) = cut_holes(&mesh, &fractions, 2026).expect("sixty small disc holes");
    let (filled, report) = fill(&cut, FillOptions::default().fairing);
    assert_eq!((report.holes_found, report.holes_filled), (60, 60));
    assert_only_appended(&cut, &filled);
    assert_closed_manifold(&filled);
    let rms = rms_per_hole(&cut, &filled, &report, &holes, edge);
    let mut slivers = Vec::new();
    for h in &report.holes {
        let hole = cut_hole_of(&holes, h);
        let forced = forced_angle_deg(&cut, &h.loop_vertices);
        let angle = h.min_angle_deg.expect("filled");
        if angle < forced.min(20.0) - 1e-9 {
            slivers.push((h.loop_length, forced, angle));
        }
        assert!(
            h.new_vertices == 0 || rms[hole] <= 0.2,
            "{}-edge hole: new vertices {:.3} mean edges off the removed surface",
            h.loop_length,
            rms[hole]
        );
    }
    let worst = report
        .holes
        .iter()
        .filter_map(|h| h.min_angle_deg)
        .fold(180.0, f64::min);
    let farthest = rms
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    println!("60 small holes: smallest new angle {worst:.1}°, largest RMS {farthest:.3} ē");
    assert!(
        slivers.is_empty(),
        "(loop edges, forced°, smallest°): {slivers:?}"
    );
}
