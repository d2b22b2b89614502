//! Measurements that decided the fairing defaults (ignored by default; they print tables):
//!
//!     FAIR_TEST_MESHES=../shared/meshes \
//!     cargo test --release --test flow_measure -- --ignored --nocapture --test-threads 1
//!
//! * `denoising_recipes`: on a regular (I), jittered (J) and random-hull (R) sphere with ±1%
//!   radial noise, radial spread and volume change for a linear bi-Laplacian step alone, the
//!   nonlinear W_cot flow alone, and the linear step followed by the flow, at several
//!   smoothing lengths; and how far each recipe moves the noise-free sphere;
//! * `longer_smoothing_lengths`: where the R mesh saturates, and what volume costs;
//! * `linear_step_size`: the size of the linear step against the flow time, on the spheres
//!   and on real meshes (with and without synthetic noise: how much real shape moves);
//! * `cap_recovery`: convergence mode on the flattened-cap test of DESIGN §4.

#[path = "support/flat_cap.rs"]
mod flat_cap;
mod flow_common;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{Constraints, FlowOptions, ImplicitFlow, NoObserver};
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, jittered_icosphere, NoiseKind};
use fair::TriMesh;
use flat_cap::{cap_error, flattened_cap};
use flow_common::*;

#[derive(Clone, Copy, Debug)]
enum Recipe {
    Linear,
    Flow,
    LinearThenFlow,
}

struct Outcome {
    spread: f64,
    volume_change: f64,
    steps: usize,
    seconds: f64,
    min_angle: f64,
}

fn run(
    mesh: &TriMesh,
    recipe: Recipe,
    smoothing_length: f64,
    flow_factor: f64,
) -> (TriMesh, Outcome) {
    flow_with(mesh, |options, e| {
        let t = (smoothing_length * e).powi(4);
        match recipe {
            Recipe::Linear => {
                options.linear_step_tau = Some(t);
                options.max_steps = 1;
            }
            Recipe::Flow => {
                options.max_flow_time = flow_factor * t;
            }
            Recipe::LinearThenFlow => {
                options.linear_step_tau = Some(t);
                options.max_flow_time = t + flow_factor * t;
            }
        }
    })
}

/// The implicit W_cot flow from `mesh` (default constraints) with `FlowOptions::for_scale`
/// as `set` adjusts them (given the mean edge length ē): the faired mesh and its outcome.
/// Serves both [`run`] and [`run2`].
fn flow_with(mesh: &TriMesh, set: impl FnOnce(&mut FlowOptions, f64)) -> (TriMesh, Outcome) {
    let topology = Topology::build(mesh);
    let constraints = Constraints::new(mesh, &topology);
    let e = edge_length(mesh);
    let length = (mesh.area() / (4.0 * std::f64::consts::PI)).sqrt();
    let mut options = FlowOptions::for_scale(e, length);
    set(&mut options, e);
    let mut out = mesh.clone();
    let mut energy = CotanWillmore::new(mesh, &topology).unwrap();
    let mut flow = ImplicitFlow::new(mesh, &topology, &constraints, false).unwrap();
    let report = flow
        .run(
            &mut out.positions,
            &mut energy,
            &options,
            None,
            &mut NoObserver,
        )
        .unwrap();
    let outcome = Outcome {
        spread: radial_spread(&out),
        volume_change: out.signed_volume() / mesh.signed_volume() - 1.0,
        steps: report.steps,
        seconds: report.seconds,
        min_angle: min_angle_deg(&out),
    };
    (out, outcome)
}

fn meshes() -> Vec<(&'static str, TriMesh)> {
    let level: u32 = std::env::var("FAIR_MEASURE_LEVEL")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let n = 10 * 4usize.pow(level) + 2;
    vec![
        ("I", icosphere(level)),
        ("J", jittered_icosphere(level, 0.3, 7)),
        ("R", random_hull_sphere(n, 3)),
    ]
}

/// `clean` with the tables' ±1% radial noise (seed 1), and its radial spread.
fn with_radial_noise(clean: &TriMesh) -> (TriMesh, f64) {
    let mut noisy = clean.clone();
    add_noise(&mut noisy, 0.01, NoiseKind::Radial, 1);
    let spread = radial_spread(&noisy);
    (noisy, spread)
}

#[test]
#[ignore = "measurement: prints the table that decided the defaults"]
fn denoising_recipes() {
    println!("| mesh | recipe | L | flow time | spread (from) | spread ratio | volume change | round sphere max move | steps | s | min angle |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, clean) in meshes() {
        let (noisy, s0) = with_radial_noise(&clean);
        for &(recipe, factor) in &[
            (Recipe::Linear, 0.0),
            (Recipe::Flow, 1.0),
            (Recipe::Flow, 2.0),
            (Recipe::LinearThenFlow, 1.0),
            (Recipe::LinearThenFlow, 10.0),
        ] {
            for &l in &[1.5, 2.0, 3.0] {
                let (_, o) = run(&noisy, recipe, l, factor);
                let (round, _) = run(&clean, recipe, l, factor);
                let moved = max_displacement(&round, &clean);
                // The default recipe meets the contract on the regular meshes.
                if matches!(recipe, Recipe::LinearThenFlow)
                    && factor == 1.0
                    && l == 1.5
                    && name != "R"
                {
                    assert!(s0 / o.spread >= 5.0 && o.volume_change.abs() < 0.01 && moved < 1e-3);
                }
                let time = match recipe {
                    Recipe::Linear => "τ_lin=(Lē)⁴".to_string(),
                    Recipe::Flow => format!("{factor}·(Lē)⁴"),
                    Recipe::LinearThenFlow => format!("τ_lin + {factor}·(Lē)⁴"),
                };
                println!(
                    "| {name} | {recipe:?} | {l} | {time} | {s0:.5} | {:.1}× | {:+.4}% | {moved:.1e} | {} | {:.2} | {:.2}° |",
                    s0 / o.spread,
                    100.0 * o.volume_change,
                    o.steps,
                    o.seconds,
                    o.min_angle,
                );
            }
        }
    }
}

#[test]
#[ignore = "measurement: longer smoothing lengths (where noise goes on R, what volume costs)"]
fn longer_smoothing_lengths() {
    for (name, clean) in meshes() {
        let (noisy, s0) = with_radial_noise(&clean);
        for l in [2.0, 4.0, 6.0] {
            for recipe in [Recipe::Linear, Recipe::LinearThenFlow] {
                let (_, o) = run(&noisy, recipe, l, 1.0);
                println!(
                    "{name} {recipe:?} L={l}: ratio {:.1} vol {:+.3}% steps {}",
                    s0 / o.spread,
                    100.0 * o.volume_change,
                    o.steps
                );
            }
        }
    }
}

#[test]
#[ignore = "measurement: convergence mode on the flattened-cap test"]
fn cap_recovery() {
    use fair::flow::{fair, Extent, FairingOptions};
    println!("| mesh | linear step | tol | cap error (max radial) | steps (rejected) | stop | s |");
    println!("|---|---|---|---|---|---|---|");
    for level in [4u32, 5] {
        for (name, sphere) in [
            ("I", icosphere(level)),
            ("J", jittered_icosphere(level, 0.3, 7)),
        ] {
            let (flat, region) = flattened_cap(&sphere, 0.7);
            for linear in [true, false] {
                for tol in [1e-6, 1e-8] {
                    let mut mesh = flat.clone();
                    let topology = Topology::build(&mesh);
                    let mut constraints = Constraints::new(&mesh, &topology);
                    constraints.restrict_to_region(&region).unwrap();
                    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
                    let options = FairingOptions {
                        extent: Extent::Auto,
                        linear_step: linear,
                        rel_tol: tol,
                        ..FairingOptions::default()
                    };
                    let (report, plan) = fair(
                        &mut mesh,
                        &topology,
                        &constraints,
                        &mut energy,
                        &options,
                        None,
                        &mut NoObserver,
                    )
                    .unwrap();
                    assert!(!plan.bounded);
                    let err = cap_error(&mesh, &region);
                    assert!(err < 1e-3, "cap error {err:.2e}");
                    println!(
                        "| {name}{level} ({} free) | {linear} | {tol:.0e} | {err:.2e} | {} ({}) | {} | {:.2} |",
                        region.len(),
                        report.steps,
                        report.rejected_steps,
                        report.stop_reason,
                        report.seconds
                    );
                }
            }
        }
    }
}

/// Linear step with τ = (l_lin·ē)⁴ (if any), then the flow for time (l_flow·ē)⁴ (if any).
fn run2(mesh: &TriMesh, l_lin: Option<f64>, l_flow: Option<f64>) -> (TriMesh, Outcome) {
    flow_with(mesh, |options, e| {
        let t_lin = l_lin.map(|l| (l * e).powi(4));
        options.linear_step_tau = t_lin;
        match l_flow {
            Some(l) => options.max_flow_time = t_lin.unwrap_or(0.0) + (l * e).powi(4),
            None => options.max_steps = 1,
        }
    })
}

#[test]
#[ignore = "measurement: size of the linear step vs the flow, spheres and real meshes"]
fn linear_step_size() {
    let variants: &[(Option<f64>, Option<f64>)] = &[
        (Some(2.0), Some(2.0)),
        (Some(1.5), Some(1.5)),
        (Some(1.0), Some(2.0)),
        (Some(1.0), Some(2.5)),
        (Some(1.25), Some(2.0)),
        (None, Some(2.0)),
        (Some(1.0), None),
    ];
    let name = |v: &(Option<f64>, Option<f64>)| {
        format!(
            "linear {} + flow {}",
            v.0.map_or("-".into(), |l| format!("({l}ē)⁴")),
            v.1.map_or("-".into(), |l| format!("({l}ē)⁴"))
        )
    };
    println!("| mesh | recipe | spread ratio | volume change | round sphere max move | steps |");
    println!("|---|---|---|---|---|---|");
    for (mname, clean) in meshes() {
        let (noisy, s0) = with_radial_noise(&clean);
        for v in variants {
            let (_, o) = run2(&noisy, v.0, v.1);
            let (round, _) = run2(&clean, v.0, v.1);
            println!(
                "| {mname} | {} | {:.1}× | {:+.4}% | {:.1e} | {} |",
                name(v),
                s0 / o.spread,
                100.0 * o.volume_change,
                max_displacement(&round, &clean),
                o.steps
            );
        }
    }
    let Some(dir) = test_meshes_dir("linear_step_size") else {
        return;
    };
    println!();
    println!("| mesh | recipe | noisy: error RMS / ē (from 0.17) | volume change | clean mesh: normal move RMS / ē | volume change |");
    println!("|---|---|---|---|---|---|");
    for file in ["spot.obj", "fandisk.obj", "armadillo.obj", "rocker-arm.obj"] {
        let clean = fair::io::read_mesh(&dir.join(file)).unwrap().mesh;
        let e = edge_length(&clean);
        let normals = clean.vertex_normals();
        let mut noisy = clean.clone();
        add_noise(&mut noisy, 0.3, NoiseKind::Normal, 4);
        let normal_rms = |a: &TriMesh| {
            (a.positions
                .iter()
                .zip(&clean.positions)
                .zip(&normals)
                .map(|((p, q), n)| (p - q).dot(n).powi(2))
                .sum::<f64>()
                / a.num_vertices() as f64)
                .sqrt()
                / e
        };
        for v in variants {
            let (faired, o) = run2(&noisy, v.0, v.1);
            let (moved, oc) = run2(&clean, v.0, v.1);
            println!(
                "| {file} | {} | {:.3} | {:+.3}% | {:.3} | {:+.3}% |",
                name(v),
                normal_rms(&faired),
                100.0 * o.volume_change,
                normal_rms(&moved),
                100.0 * oc.volume_change
            );
        }
    }
}
