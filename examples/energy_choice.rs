//! Which energy should the flow minimise? `cotan` (W_cot), `hp` (W_h alone) or `mixed`
//! (W_cot + W_h(α = ½, radius tied to the area)), measured through the library's flow
//! ([`fair::flow::fair`] with [`FairingOptions`]); and what the exact W_h gradient costs.
//!
//!     cargo run --release --example energy_choice            # cost, then the table
//!     cargo run --release --example energy_choice -- cost    # cost only
//!     cargo run --release --example energy_choice -- table   # table only
//!
//! The table (DESIGN §4's tests):
//!
//! * (a) cap: icosphere L4/L5, the vertices with z > 0.7 projected to the plane z = 0.7 and
//!   freed, the rest held, run to convergence; max radial error of the free vertices (the
//!   Willmore minimiser is the sphere itself);
//! * (b) the same on a jittered icosphere (tangential jitter 0.3 mean edge lengths);
//! * (c) noisy icosphere L5 (±1% radial): the default bounded fairing; radial spread before
//!   and after, volume change;
//! * (d) the round icosphere L5 under the same default run: largest vertex move and volume
//!   change.
//!
//! The cost section times, on an icosphere with 40,962 vertices (L6; and 163,842, L7, for
//! the mixed energy's W_h), one evaluation of W_h through the library ([`willmore_energy`]),
//! `ConsistentWillmore::value`, and `ConsistentWillmore::value_and_gradient` (best of five
//! runs: the machine is shared).
//!
//! Measured (2 cores, load average 10–12; times are inflated, ratios are not):
//!
//! | test | cotan | hp α=⅓ | hp α=½ | mixed α=½ | mixed α=⅓ |
//! |---|---|---|---|---|---|
//! | (a) cap error I4 / I5 | 5.5e-4 / 1.7e-4 | 0.17 / 0.12 (200 steps, not converged) | 1.8e-2 / 1.5e-2 (200 steps) | 3.9e-4 / 1.3e-4 | 4.1e-4 / 1.4e-4 |
//! | (b) cap error J4 / J5 | 6.5e-4 / 2.5e-4 | 0.21 / 0.12, min angle 3° | 0.13 / 3.2e-2 | 5.9e-4 / 1.6e-4 | 5.9e-4 / 1.7e-4 |
//! | (c) noisy L5: spread ratio, volume | 7.2×, +1e-6 | 1.0×, −2e-5 | 1.0×, −1e-5 | 7.6×, +1e-6 | 7.2×, +1e-6 |
//! | (d) round L5: max move, volume | 1.3e-4, −6e-5 | 4.6e-6, 7e-11 | 1.6e-5, 4e-11 | 1.2e-4, −6e-5 | 1.3e-4, −6e-5 |
//!
//! W_h alone is no flow energy (spurious mesh-scale minima, no denoising: the default
//! linear step is rejected because it does not lower W_h); `mixed` with α = ½ matched or
//! beat `cotan` on every test (cap error 1.1–1.6× lower, the same denoising and roundness)
//! at 3–5× the wall time of the cap runs (0.5 s instead of 0.1 s at L5).

#[path = "../tests/support/flat_cap.rs"]
mod flat_cap;
#[path = "support/timing.rs"]
mod timing;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::energy::willmore_gradient::ConsistentWillmore;
use fair::flow::consistent_energy::{flow_energy, FlowEnergyKind};
use fair::flow::{
    fair as run_fairing, Constraints, Extent, FairingOptions, FlowEnergy, Recorder, StepKind,
};
use fair::mesh::measures::triangle_angles;
use fair::mesh::Topology;
use fair::operators::laplacian::LaplacianKind;
use fair::operators::radius::RadiusRule;
use fair::scenes::{add_noise, icosphere, jittered_icosphere, NoiseKind};
use fair::{TriMesh, Vec3};
use flat_cap::{cap_error, flattened_cap};
use std::time::Instant;
use timing::best_of;

/// Times on the icosphere of `level` for the operators `kinds` and exponents `alphas`.
fn cost(level: u32, kinds: &[LaplacianKind], alphas: &[f64]) {
    let mesh = icosphere(level);
    let n = mesh.num_vertices();
    let topology = Topology::build(&mesh);
    println!("## Cost of W_h and its exact gradient, icosphere L{level} ({n} vertices), best of 5");
    println!();
    println!("| operator | α | r | neighbours | library W_h | value | value + gradient | ratio to value | ratio to library | W_cot value + gradient |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut cot = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut g = vec![Vec3::zeros(); n];
    let t_cot = best_of(5, || {
        cot.value_and_gradient(&mesh.positions, &mut g);
    });
    for &kind in kinds {
        for &alpha in alphas {
            let options = WillmoreOptions::new(kind).with_radius(RadiusRule::with_exponent(alpha));
            let mut e = ConsistentWillmore::from_options(&mesh, &options).unwrap();
            let r = e.initial_radius();
            let lib_options = WillmoreOptions::new(kind).with_radius(RadiusRule::Absolute(r));
            let t_lib = best_of(5, || {
                willmore_energy(&mesh, &lib_options).unwrap();
            });
            let t_val = best_of(5, || {
                e.value(&mesh.positions);
            });
            let t_grad = best_of(5, || {
                e.value_and_gradient(&mesh.positions, &mut g);
            });
            let k = e.last_evaluation().mean_neighbours;
            println!(
                "| {kind} | {} | {r:.4} | {k:.0} | {:.1} ms | {:.1} ms | {:.1} ms | {:.2} | {:.2} | {:.1} ms |",
                if alpha < 0.4 { "⅓" } else { "½" },
                1e3 * t_lib,
                1e3 * t_val,
                1e3 * t_grad,
                t_grad / t_val,
                t_grad / t_lib,
                1e3 * t_cot
            );
        }
    }
    println!();
}

fn centroid(mesh: &TriMesh) -> Vec3 {
    mesh.positions.iter().fold(Vec3::zeros(), |s, p| s + p) / mesh.num_vertices() as f64
}

/// Standard deviation of the distances to the vertex centroid.
fn radial_spread(mesh: &TriMesh) -> f64 {
    let c = centroid(mesh);
    let r: Vec<f64> = mesh.positions.iter().map(|p| (p - c).norm()).collect();
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt()
}

fn min_angle_deg(mesh: &TriMesh) -> f64 {
    (0..mesh.num_faces())
        .map(|f| {
            let [a, b, c] = mesh.triangle(f);
            let t = triangle_angles(&a, &b, &c);
            t[0].min(t[1]).min(t[2]).to_degrees()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The flow energies compared: name, kind, the W_h options.
fn energies() -> Vec<(&'static str, FlowEnergyKind, WillmoreOptions)> {
    let hat = |alpha: f64| {
        WillmoreOptions::new(LaplacianKind::Hp).with_radius(RadiusRule::with_exponent(alpha))
    };
    vec![
        ("cotan", FlowEnergyKind::Cotan, hat(0.5)),
        ("hp α=⅓", FlowEnergyKind::Hp, hat(1.0 / 3.0)),
        ("hp α=½", FlowEnergyKind::Hp, hat(0.5)),
        ("mixed α=½", FlowEnergyKind::Mixed, hat(0.5)),
        ("mixed α=⅓", FlowEnergyKind::Mixed, hat(1.0 / 3.0)),
    ]
}

struct Run {
    steps: usize,
    rejected: usize,
    seconds: f64,
    stop: String,
    /// The linear bi-Laplacian step was taken and kept.
    linear_kept: bool,
    mesh: TriMesh,
}

fn fair_with(
    mesh: &TriMesh,
    kind: FlowEnergyKind,
    hat: &WillmoreOptions,
    region: Option<&[usize]>,
) -> Run {
    let mut out = mesh.clone();
    let topology = Topology::build(mesh);
    let mut constraints = Constraints::new(mesh, &topology);
    if let Some(region) = region {
        constraints.restrict_to_region(region).unwrap();
    }
    let mut energy: Box<dyn FlowEnergy> = flow_energy(mesh, &topology, kind, hat).unwrap();
    let options = FairingOptions {
        extent: Extent::Auto,
        ..FairingOptions::default()
    };
    let t = Instant::now();
    let mut recorder = Recorder::new();
    let (report, _) = run_fairing(
        &mut out,
        &topology,
        &constraints,
        energy.as_mut(),
        &options,
        None,
        &mut recorder,
    )
    .unwrap();
    Run {
        steps: report.steps,
        rejected: report.rejected_steps,
        seconds: t.elapsed().as_secs_f64(),
        stop: report.stop_reason.to_string(),
        linear_kept: recorder
            .records
            .iter()
            .any(|r| r.kind == StepKind::Linear && r.accepted),
        mesh: out,
    }
}

/// W_h (hp, default α = ⅓) of a mesh: the monitored figure.
fn w_h(mesh: &TriMesh) -> f64 {
    willmore_energy(mesh, &WillmoreOptions::new(LaplacianKind::Hp))
        .map(|w| w.energy)
        .unwrap_or(f64::NAN)
        / (4.0 * std::f64::consts::PI)
}

fn table() {
    println!("## Flow energy choice (fair::flow::fair, FairingOptions::default(), Extent::Auto)");
    println!();
    println!("(a, b) cap z > 0.7 flattened and freed, the rest held, to convergence: max radial error of the free vertices");
    println!();
    println!(
        "| mesh | free | energy | cap error | steps (rejected) | stop | s | min angle | W_h/4π |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (mesh_name, jitter) in [("I", false), ("J", true)] {
        for level in [4u32, 5] {
            let sphere = if jitter {
                jittered_icosphere(level, 0.3, 7)
            } else {
                icosphere(level)
            };
            let (flat, region) = flattened_cap(&sphere, 0.7);
            for (name, kind, hat) in energies() {
                let run = fair_with(&flat, kind, &hat, Some(&region));
                let err = cap_error(&run.mesh, &region);
                println!(
                    "| {mesh_name}{level} | {} | {name} | {err:.2e} | {} ({}) | {} | {:.1} | {:.1}° | {:.5} |",
                    region.len(),
                    run.steps,
                    run.rejected,
                    run.stop,
                    run.seconds,
                    min_angle_deg(&run.mesh),
                    w_h(&run.mesh)
                );
            }
        }
    }
    println!();
    println!("(c) noisy icosphere L5 (±1% radial), default bounded fairing; (d) round icosphere L5, same run");
    println!();
    println!("| energy | spread before → after | ratio | volume change | linear step kept | steps | s | round: max move | round: volume change | round: linear step kept |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let clean = icosphere(5);
    let mut noisy = clean.clone();
    add_noise(&mut noisy, 0.01, NoiseKind::Radial, 1);
    let s0 = radial_spread(&noisy);
    for (name, kind, hat) in energies() {
        let run = fair_with(&noisy, kind, &hat, None);
        let s1 = radial_spread(&run.mesh);
        let dv = run.mesh.signed_volume() / noisy.signed_volume() - 1.0;
        let round = fair_with(&clean, kind, &hat, None);
        let moved = round
            .mesh
            .positions
            .iter()
            .zip(&clean.positions)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        let dv_round = round.mesh.signed_volume() / clean.signed_volume() - 1.0;
        println!(
            "| {name} | {s0:.5} → {s1:.5} | {:.1}× | {:+.4}% | {} | {} | {:.1} | {moved:.1e} | {:+.1e} | {} |",
            s0 / s1,
            100.0 * dv,
            run.linear_kept,
            run.steps,
            run.seconds,
            dv_round,
            round.linear_kept
        );
    }
    println!();
}

fn main() {
    let what = std::env::args().nth(1).unwrap_or_default();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "threads: {}, load average: {}",
        rayon::current_num_threads(),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!();
    if what.is_empty() || what == "cost" {
        let both = [LaplacianKind::Hp, LaplacianKind::HpSym];
        cost(6, &both, &[1.0 / 3.0, 0.5]);
        // The flow benchmark's size: the mixed energy's W_h at every step.
        cost(7, &[LaplacianKind::Hp], &[0.5]);
    }
    if what.is_empty() || what == "table" {
        table();
    }
}
