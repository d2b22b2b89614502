//! L-BFGS (argmin, More–Thuente) and the implicit flow minimise the same energy to
//! comparable values on a small problem, both reporting through the same observer.

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{
    fair, minimize_lbfgs, Constraints, Extent, FairingOptions, LbfgsOptions, Recorder, StepKind,
};
use fair::mesh::Topology;
use fair::scenes::icosphere;
use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};

/// Icosphere L3 whose cap z > 0.4 is free and noisy; the rest is held.
fn problem() -> (TriMesh, Vec<usize>) {
    let mut mesh = icosphere(3);
    let region: Vec<usize> = (0..mesh.num_vertices())
        .filter(|&v| mesh.positions[v].z > 0.4)
        .collect();
    let mut rng = SplitMix64::new(12);
    for &v in &region {
        mesh.positions[v] *= 1.0 + 0.03 * rng.symmetric();
    }
    (mesh, region)
}

#[test]
fn lbfgs_and_implicit_flow_reach_comparable_energies() {
    let (mesh, region) = problem();
    let topology = Topology::build(&mesh);
    let mut constraints = Constraints::new(&mesh, &topology);
    constraints.restrict_to_region(&region).unwrap();

    let mut implicit = mesh.clone();
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut rec_implicit = Recorder::new();
    let options = FairingOptions {
        extent: Extent::Converge,
        ..FairingOptions::default()
    };
    let (r_implicit, _) = fair(
        &mut implicit,
        &topology,
        &constraints,
        &mut energy,
        &options,
        None,
        &mut rec_implicit,
    )
    .unwrap();

    let mut lbfgs = mesh.clone();
    let mut monitor_energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut monitor = |x: &[Vec3]| monitor_energy.value(x);
    let mut rec_lbfgs = Recorder::new();
    let r_lbfgs = minimize_lbfgs(
        &mut lbfgs.positions,
        &mut energy,
        &constraints,
        &LbfgsOptions {
            max_steps: 3000,
            rel_tol: 1e-13,
            ..LbfgsOptions::default()
        },
        Some(&mut monitor),
        &mut rec_lbfgs,
    )
    .unwrap();
    println!(
        "implicit: {:.9} -> {:.9} in {} steps ({}); L-BFGS: {:.9} -> {:.9} in {} iterations ({})",
        r_implicit.initial_energy,
        r_implicit.final_energy,
        r_implicit.steps,
        r_implicit.stop_reason,
        r_lbfgs.initial_energy,
        r_lbfgs.final_energy,
        r_lbfgs.steps,
        r_lbfgs.stop_reason
    );
    // "Comparable": within 0.1%. The implicit flow converges in a few steps on the shape;
    // what L-BFGS gains beyond that (a few 1e-4) comes from sliding vertices tangentially,
    // a direction the bi-Laplacian preconditioner damps (measured: the flow then lowers the
    // energy by ~2e-9 relative per step).
    let rel = (r_implicit.final_energy - r_lbfgs.final_energy).abs() / r_implicit.final_energy;
    println!("relative difference of the final energies: {rel:.2e}");
    assert!(rel < 1e-3, "final energies differ by {rel:.2e}");
    assert!(r_lbfgs.final_energy < 0.7 * r_lbfgs.initial_energy);

    // Both report through the same observer: row 0 then one row per step, energies never
    // rising on accepted rows, the monitor evaluated on L-BFGS rows.
    assert_eq!(rec_lbfgs.records.len(), r_lbfgs.steps + 1);
    assert!(rec_lbfgs.records.iter().all(|r| r.kind == StepKind::Lbfgs));
    assert!(rec_lbfgs
        .records
        .iter()
        .all(|r| r.willmore_energy.is_some()));
    for w in rec_lbfgs.records.windows(2) {
        if w[1].accepted {
            assert!(w[1].energy <= w[0].energy);
        }
    }
    // Held vertices are bitwise unchanged by L-BFGS too.
    for v in 0..mesh.num_vertices() {
        if constraints.is_held(v) {
            assert_eq!(
                mesh.positions[v].map(f64::to_bits),
                lbfgs.positions[v].map(f64::to_bits)
            );
        }
    }
    // Both recover the sphere the held part lies on (the Willmore minimiser).
    let radial_error = |m: &TriMesh| {
        region
            .iter()
            .map(|&v| (m.positions[v].norm() - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let (ei, el) = (radial_error(&implicit), radial_error(&lbfgs));
    println!("largest radial error of the free cap: implicit {ei:.2e}, L-BFGS {el:.2e}");
    assert!(ei < 5e-3 && el < 1e-2, "radial errors {ei:.2e} / {el:.2e}");
}
