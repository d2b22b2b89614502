//! The energy never rises on an accepted step, and no step writes a non-finite position:
//! noisy sphere, noisy torus, and real meshes from `FAIR_TEST_MESHES`.
#![allow(clippy::needless_range_loop)] // index loops over vertices read best here

mod flow_common;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{
    fair, Constraints, Extent, FairingOptions, FlowOptions, FlowReport, ImplicitFlow, Recorder,
    StepKind, StepRecord,
};
use fair::io::read_mesh;
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, torus, NoiseKind, TorusParams};
use fair::{TriMesh, Vec3};
use flow_common::test_meshes_dir;

/// Run the flow with a monitor and a recorder; check the monotonicity contract on every
/// row and return the records.
fn run_and_check(
    name: &str,
    mesh: &mut TriMesh,
    options: &FairingOptions,
) -> (FlowReport, Vec<StepRecord>) {
    let input = mesh.clone();
    let topology = Topology::build(mesh);
    let constraints = Constraints::new(mesh, &topology);
    let mut energy = CotanWillmore::new(mesh, &topology).unwrap();
    let mut monitor_energy = CotanWillmore::new(mesh, &topology).unwrap();
    let mut monitor = |x: &[Vec3]| monitor_energy.value(x);
    let mut recorder = Recorder::new();
    let (report, _) = fair(
        mesh,
        &topology,
        &constraints,
        &mut energy,
        options,
        Some(&mut monitor),
        &mut recorder,
    )
    .unwrap();
    let records = recorder.records;
    check_records(name, &records, &report);
    assert!(mesh
        .positions
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
    // The final energy is the energy of the returned positions.
    let mut check = CotanWillmore::new(mesh, &topology).unwrap();
    let e = check.value(&mesh.positions);
    assert!(
        (e - report.final_energy).abs() <= 1e-12 * e.abs(),
        "{name}: {e} vs {}",
        report.final_energy
    );
    assert_eq!(mesh.faces, input.faces);
    println!(
        "{name}: {} vertices, energy {:.6} -> {:.6}, {} steps ({} rejected), stop {}, {:.2} s",
        mesh.num_vertices(),
        report.initial_energy,
        report.final_energy,
        report.steps,
        report.rejected_steps,
        report.stop_reason,
        report.seconds
    );
    (report, records)
}

/// The monotonicity contract on the records of one run.
fn check_records(name: &str, records: &[StepRecord], report: &FlowReport) {
    assert_eq!(records[0].kind, StepKind::Initial);
    assert_eq!(records.len(), report.steps + 1);
    let mut last = records[0].energy;
    for r in &records[1..] {
        assert!(
            r.energy.is_finite(),
            "{name}: step {} energy {}",
            r.step,
            r.energy
        );
        if r.accepted {
            assert!(
                r.energy <= last,
                "{name}: accepted step {} raised the energy {last} -> {}",
                r.step,
                r.energy
            );
        } else {
            assert_eq!(r.energy, last, "{name}: a rejected step changed the energy");
            assert_eq!(r.max_displacement, 0.0);
        }
        last = r.energy;
    }
    assert_eq!(report.final_energy, last);
}

/// Aggressive settings that provoke rejected steps: a huge initial τ growing ×4, a strict
/// Armijo constant (σ = 0.9: the decrease must be 90% of the linear prediction) and no
/// backtracking on s (every Armijo failure rejects the step).
fn run_aggressive(name: &str, mesh: &mut TriMesh) -> FlowReport {
    let topology = Topology::build(mesh);
    let constraints = Constraints::new(mesh, &topology);
    let edge = fair::mesh::measures::mean_edge_length(mesh, &topology);
    let mut options =
        FlowOptions::for_scale(edge, (mesh.area() / (4.0 * std::f64::consts::PI)).sqrt());
    options.tau0 = 1e4 * edge.powi(4);
    options.tau_growth = 4.0;
    options.max_backtracks = 0;
    options.armijo = 0.9;
    options.max_steps = 40;
    let mut energy = CotanWillmore::new(mesh, &topology).unwrap();
    let mut flow = ImplicitFlow::new(mesh, &topology, &constraints, false).unwrap();
    let mut recorder = Recorder::new();
    let report = flow
        .run(
            &mut mesh.positions,
            &mut energy,
            &options,
            None,
            &mut recorder,
        )
        .unwrap();
    check_records(name, &recorder.records, &report);
    assert!(mesh
        .positions
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
    println!(
        "{name}: energy {:.6} -> {:.6}, {} steps ({} rejected), stop {}",
        report.initial_energy,
        report.final_energy,
        report.steps,
        report.rejected_steps,
        report.stop_reason
    );
    report
}

/// The three runs of a scene (its name the prefix of their names): the defaults, to
/// convergence (up to 60 steps), and the aggressive settings, which must both reject and
/// take steps.
fn default_converge_and_aggressive(name: &str, mut mesh: TriMesh) {
    run_and_check(
        &format!("{name}, default"),
        &mut mesh.clone(),
        &FairingOptions::default(),
    );
    let converge = FairingOptions {
        extent: Extent::Converge,
        max_steps: 60,
        ..FairingOptions::default()
    };
    run_and_check(
        &format!("{name}, to convergence"),
        &mut mesh.clone(),
        &converge,
    );
    let report = run_aggressive(&format!("{name}, aggressive τ"), &mut mesh);
    assert!(
        report.rejected_steps > 0,
        "the aggressive run should exercise rejections"
    );
    assert!(
        report.accepted_steps > 0,
        "the aggressive run should take steps too"
    );
}

#[test]
fn noisy_sphere_energy_never_rises() {
    let mut mesh = icosphere(4);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 2);
    default_converge_and_aggressive("noisy sphere", mesh);
}

#[test]
fn noisy_torus_energy_never_rises() {
    let mut mesh = torus(&TorusParams {
        nu: 64,
        nv: 32,
        jitter: 0.4,
        seed: 2,
        ..TorusParams::default()
    });
    add_noise(&mut mesh, 0.15, NoiseKind::Normal, 2);
    default_converge_and_aggressive("noisy torus", mesh);
}

#[test]
fn real_meshes_energy_never_rises() {
    let Some(dir) = test_meshes_dir("real_meshes_energy_never_rises") else {
        return;
    };
    for (file, noise) in [
        ("spot.obj", 0.2),
        ("camelhead.obj", 0.0),
        ("stanford-bunny.obj", 0.0),
    ] {
        let path = dir.join(file);
        let mut mesh = read_mesh(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .mesh;
        if noise > 0.0 {
            add_noise(&mut mesh, noise, NoiseKind::Normal, 3);
        }
        let input = mesh.clone();
        run_and_check(
            &format!("{file}, default"),
            &mut mesh,
            &FairingOptions::default(),
        );
        // Boundary and unreferenced vertices are held: bitwise unchanged.
        let topology = Topology::build(&input);
        let used = input.referenced_vertices();
        for v in 0..input.num_vertices() {
            if topology.is_boundary_vertex[v] || !used[v] {
                assert_eq!(
                    input.positions[v].map(f64::to_bits),
                    mesh.positions[v].map(f64::to_bits),
                    "{file}: held vertex {v} moved"
                );
            }
        }
        if file == "spot.obj" {
            let converge = FairingOptions {
                extent: Extent::Converge,
                max_steps: 30,
                ..FairingOptions::default()
            };
            run_and_check(
                "spot.obj, 30 steps towards convergence",
                &mut input.clone(),
                &converge,
            );
        }
    }
}
