//! The step system and its solver: one symbolic Cholesky analysis per flow (counted), one
//! numeric factorisation per solve, and the assembled `M + τ·½ S W M⁻¹ S` against a dense
//! reference built from the library's operators.
#![allow(clippy::needless_range_loop)] // index loops over vertices read best here

mod flow_common;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::solver::symbolic_factorizations_on_this_thread;
use fair::flow::{
    Constraints, FlowOptions, ImplicitFlow, LinearSolver, NoObserver, Recorder, StopReason,
};
use fair::mesh::Topology;
use fair::operators::{cotan_stiffness, lumped_mass};
use fair::scenes::{add_noise, icosphere, sphere_without_cap, NoiseKind};
use fair::Vec3;

#[test]
fn symbolic_factorisation_happens_once_per_flow() {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 4);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let edge = flow_common::edge_length(&mesh);
    let mut options = FlowOptions::for_scale(edge, 1.0);
    options.linear_step_tau = Some(4.0 * edge.powi(4));
    options.max_steps = 25;
    options.rel_tol = 0.0; // run all 25 steps
    let before = symbolic_factorizations_on_this_thread();
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut x = mesh.positions.clone();
    let report = flow
        .run(&mut x, &mut energy, &options, None, &mut NoObserver)
        .unwrap();
    // A second run on the same prepared flow reuses the analysis too.
    let report2 = flow
        .run(&mut x, &mut energy, &options, None, &mut NoObserver)
        .unwrap();
    let after = symbolic_factorizations_on_this_thread();
    println!(
        "steps {} + {}, numeric factorisations {} + {}, symbolic {}",
        report.steps,
        report2.steps,
        report.numeric_factorizations,
        report2.numeric_factorizations,
        after - before
    );
    assert!(
        report.steps >= 10,
        "the run should take many steps ({:?})",
        report.stop_reason
    );
    assert_eq!(after - before, 1, "symbolic analyses during two flows");
    assert_eq!(report.symbolic_factorizations, 1);
    assert_eq!(flow.symbolic_factorizations(), 1);
    // One numeric factorisation per step (the linear step included).
    assert_eq!(report.numeric_factorizations, report.steps);
    assert_eq!(report.stop_reason, StopReason::MaxSteps);
    assert_eq!(
        flow.numeric_factorizations(),
        report.numeric_factorizations + report2.numeric_factorizations
    );
}

/// Dense `(M + τ·½ S W M⁻¹ S)` restricted to free rows and all columns, from the library's
/// cotan matrix and lumped masses.
#[test]
fn linear_step_solves_the_assembled_system() {
    let mut mesh = sphere_without_cap(2, 0.3);
    add_noise(&mut mesh, 0.03, NoiseKind::Radial, 6);
    let topology = Topology::build(&mesh);
    let n = mesh.num_vertices();
    let mut constraints = Constraints::new(&mesh, &topology);
    constraints.hold(&[0, 5]).unwrap();
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
    let tau = 0.37 * flow_common::edge_length(&mesh).powi(4) * 10.0;
    let mut out = vec![Vec3::zeros(); n];
    flow.linear_step(&mesh.positions, tau, &mut out).unwrap();

    let s = cotan_stiffness(&mesh).matrix.to_dense();
    let m = lumped_mass(&mesh);
    let w: Vec<f64> = (0..n)
        .map(|i| {
            if topology.is_boundary_vertex[i] {
                0.0
            } else {
                1.0 / m[i]
            }
        })
        .collect();
    // B = ½ S W M⁻¹ S (dense, small mesh).
    let mut b = vec![vec![0.0; n]; n];
    for i in 0..n {
        for k in 0..n {
            if s[i][k] == 0.0 || w[k] == 0.0 {
                continue;
            }
            for j in 0..n {
                b[i][j] += 0.5 * s[i][k] * w[k] * s[k][j];
            }
        }
    }
    // (M + τB) x' = M x on the free rows, x' = x on held ones.
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for i in 0..n {
        if constraints.is_held(i) {
            assert_eq!(out[i], mesh.positions[i]);
            continue;
        }
        for c in 0..3 {
            let mut lhs = m[i] * out[i][c];
            for j in 0..n {
                lhs += tau * b[i][j] * out[j][c];
            }
            let rhs = m[i] * mesh.positions[i][c];
            worst = worst.max((lhs - rhs).abs());
            scale = scale.max(rhs.abs());
        }
    }
    println!("linear step residual {:.2e} (scale {scale:.2e})", worst);
    assert!(worst <= 1e-10 * scale, "residual {worst:.3e}");
    // And it moved something.
    assert!((0..n).any(|i| out[i] != mesh.positions[i]));
}

/// A bounded run (finite flow time) on an open noisy mesh with `solver`: the positions,
/// the report, and the energies of every accepted step.
fn bounded_run(solver: LinearSolver) -> (Vec<Vec3>, fair::flow::FlowReport, Vec<f64>, f64) {
    let mut mesh = sphere_without_cap(4, 0.6);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 9);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let edge = flow_common::edge_length(&mesh);
    let mut options = FlowOptions::for_scale(edge, 1.0);
    options.linear_step_tau = Some((1.5 * edge).powi(4));
    options.max_flow_time = 4.0 * (1.5 * edge).powi(4);
    options.solver = solver;
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut x = mesh.positions.clone();
    let mut recorder = Recorder::new();
    let report = flow
        .run(&mut x, &mut energy, &options, None, &mut recorder)
        .unwrap();
    let energies = recorder
        .records
        .iter()
        .filter(|r| r.accepted)
        .map(|r| r.energy)
        .collect();
    (x, report, energies, edge)
}

#[test]
fn iterative_solves_match_the_direct_ones_without_a_factorisation() {
    let (direct, rd, ed, edge) = bounded_run(LinearSolver::Direct);
    let (iterative, ri, ei, _) = bounded_run(LinearSolver::Auto);
    assert_eq!(rd.linear_solver, "direct");
    assert_eq!(ri.linear_solver, "iterative");
    assert!(rd.numeric_factorizations >= 3, "{rd:?}");
    // No factorisation, no symbolic analysis: every step by Jacobi-PCG.
    assert_eq!(ri.numeric_factorizations, 0, "{ri:?}");
    assert_eq!(ri.symbolic_factorizations, 0);
    assert_eq!(ri.iterative_solves, ri.steps);
    assert!(ri.cg_iterations >= ri.steps, "{ri:?}");
    assert_eq!((rd.steps, rd.accepted_steps), (ri.steps, ri.accepted_steps));
    // The same trajectory to the solver's accuracy (relative residual 1e-10).
    let max_diff = direct
        .iter()
        .zip(&iterative)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(
        max_diff <= 1e-7 * edge,
        "max difference {max_diff:e} (ē = {edge})"
    );
    assert!(
        max_diff > 0.0,
        "the two methods should differ by rounding at least"
    );
    // Every accepted step lowers the energy.
    for e in [&ed, &ei] {
        assert!(e.windows(2).all(|w| w[1] < w[0]), "{e:?}");
    }
    assert!((ri.final_energy - rd.final_energy).abs() <= 1e-9 * rd.final_energy);
}

#[test]
fn jacobi_that_cannot_converge_falls_back_to_the_direct_solve() {
    // A run to convergence with the iterative method forced: τ grows to the object's scale,
    // where Jacobi-PCG does not reach 1e-10 in its iteration budget; the run switches to
    // the factorisation and ends as the direct run does.
    let mut mesh = icosphere(5);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 4);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let edge = flow_common::edge_length(&mesh);
    let run = |solver: LinearSolver| {
        let mut options = FlowOptions::for_scale(edge, 1.0);
        options.solver = solver;
        let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
        let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
        let mut x = mesh.positions.clone();
        let r = flow
            .run(&mut x, &mut energy, &options, None, &mut NoObserver)
            .unwrap();
        (x, r)
    };
    let (xd, rd) = run(LinearSolver::Direct);
    let (xi, ri) = run(LinearSolver::Iterative);
    assert_eq!(ri.linear_solver, "iterative");
    assert!(
        ri.iterative_solves >= 1 && ri.numeric_factorizations >= 1,
        "{ri:?}"
    );
    assert_eq!(ri.iterative_solves + ri.numeric_factorizations, ri.steps);
    assert_eq!(rd.stop_reason, ri.stop_reason);
    let scale = xd.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let diff = xd
        .iter()
        .zip(&xi)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(diff <= 1e-6 * scale, "{diff:e}");
}
