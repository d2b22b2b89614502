//! The cotan Willmore energy W_cot and its exact gradient: the value against the library's
//! assembled operators, the gradient against central finite differences on small random
//! meshes (closed and open), and robustness on degenerate faces.

#[path = "support/fd.rs"]
mod fd;

use fair::energy::cotan_willmore::{cotan_willmore_energy, CotanWillmore};
use fair::mesh::Topology;
use fair::operators::{cotan_stiffness, lumped_mass};
use fair::scenes::{icosphere, sphere_without_cap, torus, torus_with_hole, TorusParams};
use fair::{TriMesh, Vec3};
use fd::{central_differences, perturb};

/// A random open mesh (see `fair::scenes::random_patch`).
fn random_patch(seed: u64) -> TriMesh {
    fair::scenes::random_patch(6, 5, 0.4, seed)
}

/// Relative error ‖g − g_fd‖ / ‖g‖ of the exact gradient against central differences.
fn gradient_error(mesh: &TriMesh) -> (f64, f64) {
    let topology = Topology::build(mesh);
    let mut energy = CotanWillmore::new(mesh, &topology).unwrap();
    let x = mesh.positions.clone();
    let mut g = vec![Vec3::zeros(); x.len()];
    let e = energy.value_and_gradient(&x, &mut g);
    assert!(e.is_finite() && e > 0.0);
    // Step relative to the mesh scale.
    let (lo, hi) = mesh.bounding_box();
    let h = 1e-5 * (hi - lo).norm();
    let fd = central_differences(|x| energy.value(x), &x, h);
    let (mut num, mut den) = (0.0, 0.0);
    for (f, gv) in fd.iter().zip(&g) {
        for c in 0..3 {
            num += (f[c] - gv[c]).powi(2);
            den += gv[c].powi(2);
        }
    }
    ((num / den).sqrt(), e)
}

#[test]
fn gradient_matches_finite_differences_on_random_closed_meshes() {
    for seed in 1..=3 {
        let mut mesh = icosphere(1);
        perturb(&mut mesh, 0.08, seed);
        let (err, e) = gradient_error(&mesh);
        println!("closed icosphere L1, seed {seed}: W_cot = {e:.6}, gradient rel. error {err:.2e}");
        assert!(err <= 1e-6, "relative gradient error {err:.3e} > 1e-6");
    }
    let mut mesh = torus(&TorusParams {
        nu: 8,
        nv: 6,
        jitter: 0.4,
        ..TorusParams::default()
    });
    perturb(&mut mesh, 0.05, 9);
    let (err, e) = gradient_error(&mesh);
    println!("closed jittered torus 8x6: W_cot = {e:.6}, gradient rel. error {err:.2e}");
    assert!(err <= 1e-6, "relative gradient error {err:.3e} > 1e-6");
}

#[test]
fn gradient_matches_finite_differences_on_random_open_meshes() {
    for seed in 1..=3 {
        let mesh = random_patch(seed);
        let (err, e) = gradient_error(&mesh);
        println!("random open patch, seed {seed}: W_cot = {e:.6}, gradient rel. error {err:.2e}");
        assert!(err <= 1e-6, "relative gradient error {err:.3e} > 1e-6");
    }
    let mut mesh = sphere_without_cap(2, 0.3);
    perturb(&mut mesh, 0.03, 4);
    let (err, e) = gradient_error(&mesh);
    println!("sphere without cap L2: W_cot = {e:.6}, gradient rel. error {err:.2e}");
    assert!(err <= 1e-6, "relative gradient error {err:.3e} > 1e-6");
    let mut mesh = torus_with_hole(
        &TorusParams {
            nu: 12,
            nv: 8,
            ..TorusParams::default()
        },
        1.0,
    );
    perturb(&mut mesh, 0.05, 5);
    let (err, e) = gradient_error(&mesh);
    println!("torus with hole 12x8: W_cot = {e:.6}, gradient rel. error {err:.2e}");
    assert!(err <= 1e-6, "relative gradient error {err:.3e} > 1e-6");
}

#[test]
fn value_matches_assembled_operators() {
    for mesh in [
        {
            let mut m = icosphere(2);
            perturb(&mut m, 0.02, 3);
            m
        },
        random_patch(7),
    ] {
        let topology = Topology::build(&mesh);
        let s = cotan_stiffness(&mesh).matrix;
        let m = lumped_mass(&mesh);
        let y = s.mul_vec3(&mesh.positions);
        let reference: f64 = (0..mesh.num_vertices())
            .filter(|&v| !topology.is_boundary_vertex[v])
            .map(|v| 0.25 * y[v].norm_squared() / m[v])
            .sum();
        let e = cotan_willmore_energy(&mesh).unwrap();
        let rel = (e - reference).abs() / reference;
        println!("W_cot = {e:.12}, reference ¼Σ|SX|²/m = {reference:.12}, rel {rel:.1e}");
        assert!(rel < 1e-12, "W_cot {e} vs assembled {reference}");
    }
}

#[test]
fn round_sphere_energy_is_close_to_4_pi() {
    let e = cotan_willmore_energy(&icosphere(4)).unwrap();
    let ratio = e / (4.0 * std::f64::consts::PI);
    println!("icosphere L4: W_cot / 4π = {ratio:.6}");
    assert!((ratio - 1.0).abs() < 0.01, "W_cot/4π = {ratio}");
}

#[test]
fn energy_is_scale_invariant() {
    let mut mesh = icosphere(2);
    perturb(&mut mesh, 0.05, 11);
    let e1 = cotan_willmore_energy(&mesh).unwrap();
    for p in &mut mesh.positions {
        *p *= 37.5;
    }
    let e2 = cotan_willmore_energy(&mesh).unwrap();
    assert!((e1 - e2).abs() < 1e-12 * e1, "{e1} vs {e2}");
}

#[test]
fn degenerate_faces_give_finite_values_and_gradients() {
    // A flat fan with one collapsed face (two coincident vertices) and one face whose
    // vertices are collinear.
    let mut mesh = icosphere(1);
    let (a, b) = (mesh.faces[0][0], mesh.faces[0][1]);
    mesh.positions[b] = mesh.positions[a];
    let f = mesh.faces[5];
    mesh.positions[f[2]] = (mesh.positions[f[0]] + mesh.positions[f[1]]) * 0.5;
    let topology = Topology::build(&mesh);
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut g = vec![Vec3::zeros(); mesh.num_vertices()];
    let e = energy.value_and_gradient(&mesh.positions, &mut g);
    assert!(e.is_finite(), "energy {e}");
    assert!(g.iter().all(|v| v.iter().all(|c| c.is_finite())));
    // Non-finite coordinates give NaN, not a bogus finite value.
    let mut x = mesh.positions.clone();
    x[3].x = f64::NAN;
    assert!(energy.value(&x).is_nan());
}

#[test]
fn evaluation_is_deterministic_across_thread_counts() {
    let mut mesh = icosphere(4);
    perturb(&mut mesh, 0.01, 5);
    let topology = Topology::build(&mesh);
    let eval = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
            let mut g = vec![Vec3::zeros(); mesh.num_vertices()];
            let e = energy.value_and_gradient(&mesh.positions, &mut g);
            (e, g)
        })
    };
    let (e1, g1) = eval(1);
    let (e2, g2) = eval(2);
    assert_eq!(e1.to_bits(), e2.to_bits());
    assert!(g1.iter().zip(&g2).all(|(a, b)| a == b));
}
