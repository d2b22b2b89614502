//! The energy monitor: the consistent W_h as the monitored figure (radius fixed on the
//! input, following the surface's size), records and their CSV form.

use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::flow::{ConsistentMonitor, MonitorEnergy, StepKind, StepRecord, CSV_HEADER};
use fair::operators::laplacian::LaplacianKind;
use fair::scenes::{add_noise, icosphere, NoiseKind};

#[test]
fn consistent_monitor_matches_w_h_and_is_scale_invariant() {
    let mut mesh = icosphere(3);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 2);
    let options = WillmoreOptions::new(LaplacianKind::Hp);
    let mut monitor = ConsistentMonitor::new(&mesh, options).unwrap();
    let reference = willmore_energy(&mesh, &options).unwrap();
    let direct = reference.energy;
    let w = monitor.value(&mesh.positions);
    assert!((w - direct).abs() <= 1e-12 * direct, "{w} vs {direct}");
    // The input's value and figures come from the monitor's own hat evaluator: the same
    // sums as `willmore_energy` in another order, the same radius, h and counts.
    let (initial, c) = (monitor.initial(), &reference.curvature);
    assert_eq!(initial.energy, w);
    assert_eq!(initial.curvature.radius, c.radius);
    assert_eq!(initial.curvature.mesh_size_h, c.mesh_size_h);
    assert_eq!(initial.curvature.vertices_used, c.vertices_used);
    assert_eq!(initial.curvature.referenced_vertices, c.referenced_vertices);
    assert_eq!(initial.curvature.degenerate_faces, c.degenerate_faces);
    assert_eq!(initial.curvature.mean_neighbours, c.mean_neighbours);
    // Scaled by 3: the radius follows √area, the energy stays.
    let scaled: Vec<_> = mesh.positions.iter().map(|p| p * 3.0).collect();
    let ws = monitor.value(&scaled);
    assert!((ws - w).abs() <= 1e-10 * w, "{ws} vs {w}");
    // A round sphere has W_h close to (and, with hats, a little below) 4π.
    let round = icosphere(4);
    let mut m = ConsistentMonitor::new(&round, options).unwrap();
    let ratio = m.value(&round.positions) / (4.0 * std::f64::consts::PI);
    println!("icosphere L4: W_h/4π = {ratio:.4}");
    assert!(ratio > 0.9 && ratio < 1.01, "{ratio}");
    // Wrong lengths and non-finite positions give NaN, not a panic.
    assert!(monitor.value(&mesh.positions[..5]).is_nan());
    let mut bad = mesh.positions.clone();
    bad[0].x = f64::NAN;
    assert!(monitor.value(&bad).is_nan());
}

#[test]
fn csv_rows_match_the_header() {
    assert_eq!(
        CSV_HEADER,
        "step,tau,step_size,energy,willmore_energy,grad_norm,max_displacement,accepted,seconds"
    );
    let r = StepRecord {
        step: 3,
        kind: StepKind::Implicit,
        tau: 0.25,
        step_size: 0.5,
        energy: 12.5,
        willmore_energy: Some(12.25),
        grad_norm: 1e-3,
        max_displacement: 2e-4,
        accepted: false,
        seconds: 1.5,
        flow_time: 0.75,
    };
    let row = r.csv_row();
    let cells: Vec<&str> = row.split(',').collect();
    assert_eq!(cells.len(), CSV_HEADER.split(',').count());
    assert_eq!(cells[0], "3");
    assert_eq!(cells[3].parse::<f64>().unwrap(), 12.5);
    assert_eq!(cells[4].parse::<f64>().unwrap(), 12.25);
    assert_eq!(cells[7], "false");
    let none = StepRecord {
        willmore_energy: None,
        ..r
    };
    assert_eq!(none.csv_row().split(',').nth(4), Some(""));
}
