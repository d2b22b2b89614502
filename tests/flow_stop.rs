//! The stop rules of the implicit flow: step limit, flow time (landing exactly on it),
//! wall-clock limit, convergence, small gradient, and an observer asking to stop.

mod flow_common;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{Constraints, FlowOptions, FlowReport, ImplicitFlow, Recorder, StopReason};
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::{TriMesh, Vec3};
use std::ops::ControlFlow;
use std::time::Duration;

fn noisy() -> TriMesh {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 3);
    mesh
}

fn run(mesh: &TriMesh, edit: impl FnOnce(&mut FlowOptions)) -> (FlowReport, Vec<Vec3>) {
    let topology = Topology::build(mesh);
    let constraints = Constraints::new(mesh, &topology);
    let edge = flow_common::edge_length(mesh);
    let mut options = FlowOptions::for_scale(edge, 1.0);
    edit(&mut options);
    let mut flow = ImplicitFlow::new(mesh, &topology, &constraints, false).unwrap();
    let mut energy = CotanWillmore::new(mesh, &topology).unwrap();
    let mut x = mesh.positions.clone();
    let report = flow
        .run(&mut x, &mut energy, &options, None, &mut Recorder::new())
        .unwrap();
    (report, x)
}

#[test]
fn step_limit() {
    let (report, _) = run(&noisy(), |o| {
        o.max_steps = 4;
        o.rel_tol = 0.0;
    });
    assert_eq!(report.stop_reason, StopReason::MaxSteps);
    assert_eq!(report.steps, 4);
}

#[test]
fn flow_time_is_met_exactly() {
    let mesh = noisy();
    let edge = flow_common::edge_length(&mesh);
    let t = 10.0 * edge.powi(4);
    let (report, _) = run(&mesh, |o| {
        o.max_flow_time = t;
        o.linear_step_tau = Some(2.5 * edge.powi(4));
    });
    assert_eq!(report.stop_reason, StopReason::FlowTime);
    assert!(
        (report.flow_time - t).abs() <= 1e-12 * t,
        "{} vs {t}",
        report.flow_time
    );
}

#[test]
fn wall_clock_limit_keeps_the_input() {
    let mesh = noisy();
    let (report, x) = run(&mesh, |o| o.time_limit = Some(Duration::from_nanos(1)));
    assert_eq!(report.stop_reason, StopReason::TimeLimit);
    assert_eq!(report.steps, 0);
    assert_eq!(x, mesh.positions);
}

#[test]
fn convergence_and_small_gradient() {
    let mesh = noisy();
    let (report, _) = run(&mesh, |o| o.max_steps = 200);
    assert_eq!(report.stop_reason, StopReason::Converged, "{report:?}");
    assert!(report.steps < 200);
    let (report, _) = run(&mesh, |o| {
        o.rel_tol = 0.0;
        o.grad_tol = 0.5;
    });
    assert_eq!(report.stop_reason, StopReason::SmallGradient);
}

#[test]
fn observer_can_stop_the_flow() {
    let mesh = noisy();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let edge = flow_common::edge_length(&mesh);
    let options = FlowOptions::for_scale(edge, 1.0);
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut x = mesh.positions.clone();
    let mut seen = 0;
    let mut stop_after_two = |r: &fair::flow::StepRecord| {
        seen += 1;
        if r.step >= 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let report = flow
        .run(&mut x, &mut energy, &options, None, &mut stop_after_two)
        .unwrap();
    assert_eq!(report.stop_reason, StopReason::Observer);
    assert_eq!(report.steps, 2);
    assert_eq!(seen, 3);
}

#[test]
fn bad_options_and_lengths_are_errors_not_panics() {
    let mesh = noisy();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut options = FlowOptions::for_scale(0.1, 1.0);
    options.tau0 = f64::NAN;
    let mut x = mesh.positions.clone();
    assert!(flow
        .run(&mut x, &mut energy, &options, None, &mut Recorder::new())
        .is_err());
    let options = FlowOptions::for_scale(0.1, 1.0);
    let mut short = vec![Vec3::zeros(); 3];
    assert!(flow
        .run(
            &mut short,
            &mut energy,
            &options,
            None,
            &mut Recorder::new()
        )
        .is_err());
    let wrong = Constraints::none(5);
    assert!(ImplicitFlow::new(&mesh, &topology, &wrong, false).is_err());
    // A non-finite input energy is an error.
    let mut bad = mesh.positions.clone();
    bad[0].x = f64::INFINITY;
    assert!(flow
        .run(&mut bad, &mut energy, &options, None, &mut Recorder::new())
        .is_err());
}
