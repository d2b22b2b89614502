//! The consistent Willmore energy W_h with its exact gradient (`ConsistentWillmore`): the
//! value against the library's assembled operators, the small-radius limit against W_cot,
//! the gradient against central finite differences on small random meshes (closed and open,
//! the boundary rule active, fixed and area-tied radius, hp and hp-sym), invariances, and the
//! flow energies built on it.
//!
//! Finite differences: step `h = 1e-6·diam`; the radius is put in the middle of a gap of the
//! sorted pair distances at least `40·h` wide, so no `d_ij` comes within 20 steps of `r` (the
//! hats' kink) and the set of used vertices cannot change during a difference.

#[path = "support/fd.rs"]
mod fd;

use fair::energy::cotan_willmore::CotanWillmore;
use fair::energy::willmore::{willmore_energy, MassKind, WillmoreOptions};
use fair::energy::willmore_gradient::{ConsistentWillmore, RadiusMode};
use fair::flow::consistent_energy::{flow_energy, mixed_energy, mixed_hat_options, FlowEnergyKind};
use fair::flow::FlowEnergy;
use fair::mesh::Topology;
use fair::operators::laplacian::LaplacianKind;
use fair::operators::radius::RadiusRule;
use fair::scenes::{icosphere, sphere_without_cap, torus, TorusParams};
use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};
use fd::{central_differences, perturb};

const KINDS: [LaplacianKind; 2] = [LaplacianKind::Hp, LaplacianKind::HpSym];
const MODES: [RadiusMode; 2] = [RadiusMode::Fixed, RadiusMode::TiedToArea];

/// A random open mesh (see `fair::scenes::random_patch`).
fn random_patch(nx: usize, ny: usize, seed: u64) -> TriMesh {
    fair::scenes::random_patch(nx, ny, 0.5, seed)
}

fn diameter(mesh: &TriMesh) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    (hi - lo).norm()
}

/// A radius near `target` in the middle of a gap of the sorted distances between vertex
/// pairs that is at least `2·margin` wide (so no distance is within `margin` of it).
fn radius_in_gap(mesh: &TriMesh, target: f64, margin: f64) -> f64 {
    let used = mesh.referenced_vertices();
    let p = &mesh.positions;
    let mut d: Vec<f64> = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if used[i] && used[j] {
                d.push((p[i] - p[j]).norm());
            }
        }
    }
    d.sort_by(f64::total_cmp);
    let best = d
        .windows(2)
        .filter(|w| w[1] - w[0] > 2.0 * margin)
        .map(|w| 0.5 * (w[0] + w[1]))
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .expect("a gap in the distances");
    let nearest = d
        .iter()
        .map(|x| (x - best).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest > margin,
        "radius {best} within {nearest} of a distance"
    );
    assert!((best - target).abs() < 0.1 * target, "no gap near {target}");
    best
}

fn norm(g: &[Vec3]) -> f64 {
    g.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt()
}

fn rel_diff(a: &[Vec3], b: &[Vec3]) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm_squared())
        .sum::<f64>()
        .sqrt();
    d / norm(b)
}

struct Check {
    error: f64,
    energy: f64,
    used: usize,
    left_out: usize,
    neighbours: f64,
    gradient: Vec<Vec3>,
}

/// The exact gradient against central differences; also checks that the energy did not
/// change its used set or radius regime between the evaluations.
fn check_gradient(mesh: &TriMesh, kind: LaplacianKind, r: f64, mode: RadiusMode) -> Check {
    let mut energy = ConsistentWillmore::new(mesh, kind, r, mode).unwrap();
    let x = mesh.positions.clone();
    let mut g = vec![Vec3::zeros(); x.len()];
    let e = energy.value_and_gradient(&x, &mut g);
    let info = *energy.last_evaluation();
    assert!(e.is_finite() && e > 0.0, "energy {e}");
    assert!(g.iter().all(|v| v.iter().all(|c| c.is_finite())));
    let h = 1e-6 * diameter(mesh);
    let fd = central_differences(|x| energy.value(x), &x, h);
    Check {
        error: rel_diff(&g, &fd),
        energy: e,
        used: info.vertices_used,
        left_out: info.vertices_left_out,
        neighbours: info.mean_neighbours,
        gradient: g,
    }
}

/// Runs the FD check for both operators and both radius modes; returns the errors.
fn check_all(name: &str, mesh: &TriMesh, target_radius: f64, open: bool) {
    let margin = 20.0 * 1e-6 * diameter(mesh);
    let r = radius_in_gap(mesh, target_radius, margin);
    for kind in KINDS {
        let mut grads = Vec::new();
        for mode in MODES {
            let c = check_gradient(mesh, kind, r, mode);
            println!(
                "{name} {kind} {}: r = {r:.4}, W_h = {:.6}, {} used, {} left out, {:.1} neighbours, \
                 gradient rel. error {:.2e}",
                mode.name(),
                c.energy,
                c.used,
                c.left_out,
                c.neighbours,
                c.error
            );
            assert!(c.error <= 1e-6, "relative gradient error {:.3e}", c.error);
            // The hats reach well beyond the one-ring, so Φ's derivatives are exercised.
            assert!(c.neighbours > 12.0, "only {:.1} neighbours", c.neighbours);
            if open {
                assert!(c.left_out > 0 && c.used >= 5, "boundary rule not active");
            } else {
                assert_eq!(c.left_out, 0);
            }
            grads.push(c.gradient);
        }
        // The radius's dependence on the area changes the gradient by far more than the
        // tolerance: the tied-radius check does test the r̄ → area path.
        let differ = rel_diff(&grads[1], &grads[0]);
        assert!(
            differ > 1e-3,
            "{name} {kind}: tied and fixed differ by {differ:.2e}"
        );
    }
}

#[test]
fn gradient_matches_finite_differences_on_closed_meshes() {
    for seed in 1..=2 {
        let mut mesh = icosphere(2);
        perturb(&mut mesh, 0.04, seed);
        check_all(&format!("icosphere L2 seed {seed}"), &mesh, 0.6, false);
    }
    let mut mesh = torus(&TorusParams {
        nu: 16,
        nv: 8,
        jitter: 0.4,
        ..TorusParams::default()
    });
    perturb(&mut mesh, 0.05, 9);
    check_all("jittered torus 16x8", &mesh, 1.6, false);
}

#[test]
fn gradient_matches_finite_differences_on_open_meshes() {
    for seed in 1..=2 {
        let mesh = random_patch(10, 9, seed);
        check_all(&format!("random patch 10x9 seed {seed}"), &mesh, 2.5, true);
    }
    let mut mesh = sphere_without_cap(2, 0.3);
    perturb(&mut mesh, 0.03, 4);
    check_all("sphere without cap L2", &mesh, 0.75, true);
}

#[test]
fn value_matches_the_library_energy() {
    let mut closed = icosphere(3);
    perturb(&mut closed, 0.01, 3);
    let mut open = sphere_without_cap(3, 0.2);
    perturb(&mut open, 0.01, 5);
    for (name, mesh) in [("closed", &closed), ("open", &open)] {
        for kind in KINDS {
            for r in [0.3, 0.7] {
                let lib = willmore_energy(
                    mesh,
                    &WillmoreOptions::new(kind).with_radius(RadiusRule::Absolute(r)),
                )
                .unwrap();
                let mut e = ConsistentWillmore::new(mesh, kind, r, RadiusMode::Fixed).unwrap();
                let w = e.value(&mesh.positions);
                let info = *e.last_evaluation();
                let rel = (w - lib.energy).abs() / lib.energy;
                println!(
                    "{name} {kind} r={r}: W_h {w:.12} library {:.12} ({rel:.1e}), {} used",
                    lib.energy, info.vertices_used
                );
                assert!(rel < 1e-11, "{w} vs {}", lib.energy);
                assert_eq!(info.vertices_used, lib.curvature.vertices_used);
                assert_eq!(info.vertices_left_out, lib.vertices_left_out());
                let (h, used) = e.last_mean_curvature();
                assert_eq!(used, lib.curvature.used);
                let dh = h
                    .iter()
                    .zip(&lib.curvature.vectors)
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max);
                assert!(dh < 1e-9, "𝐇 differs by {dh:.2e}");
                // The same value through the gradient path.
                let mut g = vec![Vec3::zeros(); mesh.num_vertices()];
                assert_eq!(e.value_and_gradient(&mesh.positions, &mut g), w);
            }
        }
    }
}

#[test]
fn small_radius_gives_the_cotan_energy_and_gradient() {
    // r below every edge: Φ = M⁻¹, W_h = W_cot, and the hats' derivatives vanish.
    let mut closed = icosphere(2);
    perturb(&mut closed, 0.03, 7);
    let mut open = random_patch(7, 6, 3);
    perturb(&mut open, 0.02, 8);
    for mesh in [&closed, &open] {
        let topology = Topology::build(mesh);
        let mut cot = CotanWillmore::new(mesh, &topology).unwrap();
        let mut gc = vec![Vec3::zeros(); mesh.num_vertices()];
        let wc = cot.value_and_gradient(&mesh.positions, &mut gc);
        let min_edge = topology
            .edges
            .iter()
            .map(|&[a, b]| (mesh.positions[a] - mesh.positions[b]).norm())
            .fold(f64::INFINITY, f64::min);
        for kind in KINDS {
            for mode in MODES {
                let mut e = ConsistentWillmore::new(mesh, kind, 0.5 * min_edge, mode).unwrap();
                let mut g = vec![Vec3::zeros(); mesh.num_vertices()];
                let w = e.value_and_gradient(&mesh.positions, &mut g);
                let (de, dg) = ((w - wc).abs() / wc, rel_diff(&g, &gc));
                println!(
                    "{kind} {}: W_h/W_cot − 1 = {de:.1e}, gradient {dg:.1e}",
                    mode.name()
                );
                assert!(de < 1e-12 && dg < 1e-10, "{de:.2e} {dg:.2e}");
            }
        }
    }
}

#[test]
fn invariances_of_value_and_gradient() {
    let mut mesh = icosphere(3);
    perturb(&mut mesh, 0.01, 11);
    let n = mesh.num_vertices();
    for kind in KINDS {
        for mode in MODES {
            let mut e = ConsistentWillmore::new(&mesh, kind, 0.45, mode).unwrap();
            let mut g = vec![Vec3::zeros(); n];
            let w = e.value_and_gradient(&mesh.positions, &mut g);
            let gn = norm(&g);
            let xn = norm(&mesh.positions);
            // Translation and rotation invariance: Σ g = 0, Σ x × g = 0.
            let force = g.iter().fold(Vec3::zeros(), |s, v| s + v).norm() / gn;
            let torque = mesh
                .positions
                .iter()
                .zip(&g)
                .fold(Vec3::zeros(), |s, (x, v)| s + x.cross(v))
                .norm()
                / (gn * xn);
            // Scaling: d/ds W(sX) at s = 1 is Σ x·g; zero exactly when r follows the size.
            let dilation = mesh
                .positions
                .iter()
                .zip(&g)
                .map(|(x, v)| x.dot(v))
                .sum::<f64>()
                / (gn * xn);
            let scaled: Vec<Vec3> = mesh.positions.iter().map(|p| p * 1.7).collect();
            let w_scaled = e.value(&scaled);
            println!(
                "{kind} {}: Σg {force:.1e}, Σx×g {torque:.1e}, Σx·g {dilation:.1e}, W(1.7X)/W(X) {:.8}",
                mode.name(),
                w_scaled / w
            );
            assert!(force < 1e-10 && torque < 1e-10, "{force:.2e} {torque:.2e}");
            match mode {
                RadiusMode::TiedToArea => {
                    assert!(dilation.abs() < 1e-10, "{dilation:.2e}");
                    assert!((w_scaled / w - 1.0).abs() < 1e-11);
                }
                RadiusMode::Fixed => {
                    assert!(dilation.abs() > 1e-3, "{dilation:.2e}");
                    assert!((w_scaled / w - 1.0).abs() > 1e-3);
                }
            }
        }
    }
}

#[test]
fn bad_input_and_degenerate_meshes() {
    let mesh = icosphere(2);
    assert!(ConsistentWillmore::new(&mesh, LaplacianKind::Cotan, 0.5, RadiusMode::Fixed).is_err());
    assert!(ConsistentWillmore::new(&mesh, LaplacianKind::Belkin, 0.5, RadiusMode::Fixed).is_err());
    assert!(ConsistentWillmore::new(&mesh, LaplacianKind::Hp, 0.0, RadiusMode::Fixed).is_err());
    assert!(
        ConsistentWillmore::new(&mesh, LaplacianKind::Hp, f64::NAN, RadiusMode::Fixed).is_err()
    );
    let consistent_mass = WillmoreOptions::new(LaplacianKind::Hp).with_mass(MassKind::Consistent);
    assert!(ConsistentWillmore::from_options(&mesh, &consistent_mass).is_err());
    let mut e =
        ConsistentWillmore::new(&mesh, LaplacianKind::Hp, 0.5, RadiusMode::TiedToArea).unwrap();
    let mut x = mesh.positions.clone();
    x[3].y = f64::NAN;
    let mut g = vec![Vec3::new(1.0, 1.0, 1.0); x.len()];
    assert!(e.value(&x).is_nan());
    assert!(e.value_and_gradient(&x, &mut g).is_nan());
    assert!(g.iter().all(|v| *v == Vec3::zeros()));
    // Collapse an edge geometrically: coincident vertices and zero-area faces stay finite.
    let mut x = mesh.positions.clone();
    let [a, b, _] = mesh.faces[0];
    x[a] = x[b];
    for kind in KINDS {
        let mut e = ConsistentWillmore::new(&mesh, kind, 0.5, RadiusMode::TiedToArea).unwrap();
        let mut g = vec![Vec3::zeros(); x.len()];
        let w = e.value_and_gradient(&x, &mut g);
        assert!(w.is_finite() && w > 0.0, "{w}");
        assert!(g.iter().all(|v| v.iter().all(|c| c.is_finite())));
    }
    // A whole collapse to a point has no area: a tied radius cannot be evaluated.
    let mut e =
        ConsistentWillmore::new(&mesh, LaplacianKind::Hp, 0.5, RadiusMode::TiedToArea).unwrap();
    assert!(e.value(&vec![Vec3::zeros(); mesh.num_vertices()]).is_nan());
}

#[test]
fn flow_energies_cotan_hp_and_mixed() {
    let mut mesh = icosphere(3);
    perturb(&mut mesh, 0.005, 2);
    let topology = Topology::build(&mesh);
    let n = mesh.num_vertices();
    let hat = mixed_hat_options(LaplacianKind::Hp);
    let mut parts: Vec<(f64, Vec<Vec3>)> = Vec::new();
    for kind in [
        FlowEnergyKind::Cotan,
        FlowEnergyKind::Hp,
        FlowEnergyKind::Mixed,
    ] {
        let mut e = flow_energy(&mesh, &topology, kind, &hat).unwrap();
        assert_eq!(e.num_vertices(), n);
        let mut g = vec![Vec3::zeros(); n];
        let w = e.value_and_gradient(&mesh.positions, &mut g);
        assert_eq!(e.value(&mesh.positions), w);
        println!("{kind} ({}): {w:.6}", e.name());
        parts.push((w, g));
    }
    assert_eq!(
        [
            FlowEnergyKind::Cotan,
            FlowEnergyKind::Hp,
            FlowEnergyKind::Mixed
        ]
        .map(|k| k.name()),
        ["cotan", "hp", "mixed"]
    );
    // mixed = W_cot + W_h, value and gradient.
    let sum = parts[0].0 + parts[1].0;
    assert!((parts[2].0 - sum).abs() < 1e-12 * sum);
    let g_sum: Vec<Vec3> = parts[0]
        .1
        .iter()
        .zip(&parts[1].1)
        .map(|(a, b)| a + b)
        .collect();
    assert!(rel_diff(&parts[2].1, &g_sum) < 1e-12);
    // The mixed default's W_h: α = ½ and tied to the area (so scale invariant).
    let hp = ConsistentWillmore::from_options(&mesh, &hat).unwrap();
    assert_eq!(hp.radius_mode(), RadiusMode::TiedToArea);
    let h = fair::mesh::measures::mesh_size(&mesh, fair::mesh::measures::MeshSize::EnclosingRadius);
    let l = (mesh.area() / (4.0 * std::f64::consts::PI)).sqrt();
    assert!((hp.initial_radius() - l * (h / l).sqrt()).abs() < 1e-12);
    let mut weighted = mixed_energy(&mesh, &topology, &hat, 2.0).unwrap();
    assert!((weighted.value(&mesh.positions) - (parts[0].0 + 2.0 * parts[1].0)).abs() < 1e-10);
    assert!(mixed_energy(&mesh, &topology, &hat, -1.0).is_err());
    assert!("hp".parse::<FlowEnergyKind>().is_ok() && "w".parse::<FlowEnergyKind>().is_err());
}

#[test]
fn a_short_mixed_flow_lowers_the_energy_and_keeps_a_sphere_round() {
    use fair::flow::{fair, Constraints, Extent, FairingOptions, NoObserver};
    let mut mesh = icosphere(3);
    let mut rng = SplitMix64::new(5);
    for p in &mut mesh.positions {
        *p *= 1.0 + 0.01 * rng.symmetric();
    }
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let mut energy = flow_energy(
        &mesh,
        &topology,
        FlowEnergyKind::Mixed,
        &mixed_hat_options(LaplacianKind::Hp),
    )
    .unwrap();
    let before = energy.value(&mesh.positions);
    let volume = mesh.signed_volume();
    let options = FairingOptions {
        extent: Extent::Bounded,
        linear_step: false,
        ..FairingOptions::default()
    };
    let (report, _) = fair(
        &mut mesh,
        &topology,
        &constraints,
        energy.as_mut(),
        &options,
        None,
        &mut NoObserver,
    )
    .unwrap();
    let after = energy.value(&mesh.positions);
    let dv = mesh.signed_volume() / volume - 1.0;
    println!(
        "mixed flow: {before:.4} → {after:.4} in {} steps, volume {dv:+.2e}",
        report.steps
    );
    assert!(report.accepted_steps > 0 && after < before);
    assert!(dv.abs() < 1e-2, "volume change {dv:.2e}");
}
