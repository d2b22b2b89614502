//! Scene generators: geometry, noise and measures.

use fair::mesh::{measures, MeshMeasures, Topology};
use fair::scenes::{self, NoiseKind, TorusParams};

#[test]
fn icosphere_vertices_lie_on_the_unit_sphere_and_area_converges() {
    let mut last_error = f64::INFINITY;
    for level in 1..5 {
        let mesh = scenes::icosphere(level);
        assert!(mesh
            .positions
            .iter()
            .all(|p| (p.norm() - 1.0).abs() < 1e-14));
        let error = (mesh.area() - 4.0 * std::f64::consts::PI).abs();
        assert!(
            error < last_error / 3.0,
            "area error must fall ~4x per level"
        );
        last_error = error;
    }
}

#[test]
fn torus_points_lie_on_the_torus_and_curvature_is_analytic() {
    let params = TorusParams {
        jitter: 0.3,
        ..Default::default()
    };
    let mesh = scenes::torus(&params);
    for p in &mesh.positions {
        let radial = (p.x * p.x + p.y * p.y).sqrt();
        let tube = ((radial - 2.0).powi(2) + p.z * p.z).sqrt();
        assert!((tube - 1.0).abs() < 1e-12);
    }
    // Outer equator: H = (1/ρ + 1/(R+ρ))/2 = (1 + 1/3)/2, 𝐇 points inward (−x).
    let h = scenes::torus_mean_curvature(2.0, 1.0, &fair::Vec3::new(3.0, 0.0, 0.0));
    assert!((h.x + 2.0 * (1.0 + 1.0 / 3.0) / 2.0).abs() < 1e-12 && h.y.abs() < 1e-12);
    // Inner equator: κ2 = −1/(R−ρ) = −1, H = 0.
    let h = scenes::torus_mean_curvature(2.0, 1.0, &fair::Vec3::new(1.0, 0.0, 0.0));
    assert!(h.norm() < 1e-12);
}

#[test]
fn radial_noise_is_seeded_and_bounded() {
    let mut a = scenes::icosphere(3);
    let mut b = scenes::icosphere(3);
    scenes::add_noise(&mut a, 0.01, NoiseKind::Radial, 5);
    scenes::add_noise(&mut b, 0.01, NoiseKind::Radial, 5);
    assert_eq!(a, b, "same seed, same mesh");
    let radii: Vec<f64> = a.positions.iter().map(|p| p.norm()).collect();
    let max_dev = radii.iter().map(|r| (r - 1.0).abs()).fold(0.0, f64::max);
    assert!(
        max_dev <= 0.0101 && max_dev > 0.008,
        "max deviation {max_dev}"
    );
    let mut c = scenes::icosphere(3);
    scenes::add_noise(&mut c, 0.01, NoiseKind::Radial, 6);
    assert_ne!(a, c, "another seed, another mesh");
}

#[test]
fn normal_noise_scales_with_edge_length() {
    let mut mesh = scenes::icosphere(3);
    let topology = Topology::build(&mesh);
    let edge = measures::mean_edge_length(&mesh, &topology);
    scenes::add_noise(&mut mesh, 0.1, NoiseKind::Normal, 1);
    let max_dev = mesh
        .positions
        .iter()
        .map(|p| (p.norm() - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(max_dev <= 0.1 * edge * 1.001 && max_dev > 0.05 * edge);
}

#[test]
fn measures_of_an_icosphere() {
    let mesh = scenes::icosphere(3);
    let t = Topology::build(&mesh);
    let m = MeshMeasures::compute(&mesh, &t);
    // Circumradius of a face is at most its longest edge / √3 and at least the shortest / √3.
    assert!(m.mesh_size_h > 0.0 && m.mesh_size_h < 0.1);
    assert!(m.min_angle_deg > 50.0 && m.min_angle_deg < 60.0);
    assert!((m.signed_volume - mesh.signed_volume()).abs() < 1e-15);
    assert!((m.bbox_max.x - 1.0).abs() < 1e-12 && (m.bbox_min.z + 1.0).abs() < 1e-12);
    // Equilateral triangle: circumradius = side / √3.
    let [a, b, c] = [
        fair::Vec3::new(0.0, 0.0, 0.0),
        fair::Vec3::new(1.0, 0.0, 0.0),
        fair::Vec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
    ];
    assert!((measures::circumradius(&a, &b, &c) - 1.0 / 3f64.sqrt()).abs() < 1e-14);
}
