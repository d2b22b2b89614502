//! Noise and scale: the default fairing removes edge-scale noise without shrinking, leaves
//! a round sphere round, and beats a plain explicit Laplacian smoother by far on volume.

mod flow_common;

use fair::flow::fair_default;
use fair::operators::{cotan_stiffness, lumped_mass};
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::TriMesh;
use flow_common::*;

fn noisy_icosphere_l5() -> TriMesh {
    let mut mesh = icosphere(5);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 1);
    mesh
}

#[test]
fn default_fairing_removes_noise_without_shrinking() {
    let noisy = noisy_icosphere_l5();
    let mut faired = noisy.clone();
    let report = fair_default(&mut faired).unwrap();
    let (s0, s1) = (radial_spread(&noisy), radial_spread(&faired));
    let dv = faired.signed_volume() / noisy.signed_volume() - 1.0;
    println!(
        "noisy icosphere L5: spread {s0:.5} -> {s1:.5} ({:.1}x), volume change {:+.4}%, {} steps, stop {}, {:.2} s",
        s0 / s1,
        100.0 * dv,
        report.steps,
        report.stop_reason,
        report.seconds
    );
    assert!(s0 / s1 >= 5.0, "spread only dropped {:.2}x", s0 / s1);
    assert!(dv.abs() < 0.01, "volume changed by {:.3}%", 100.0 * dv);
    assert!(report.final_energy < report.initial_energy);
    // The result is a mesh of the same connectivity.
    assert_eq!(faired.faces, noisy.faces);
}

#[test]
fn round_sphere_stays_round() {
    let round = icosphere(5);
    let mut faired = round.clone();
    let report = fair_default(&mut faired).unwrap();
    let moved = max_displacement(&round, &faired);
    println!(
        "round icosphere L5: max displacement {moved:.2e} (radius 1), {} steps, stop {}",
        report.steps, report.stop_reason
    );
    assert!(moved < 1e-3, "a round sphere moved {moved:.3e}");
    assert!(report.accepted_steps >= 1 || report.steps >= 1);
}

/// One step of the plain explicit Laplacian smoother (explicit mean-curvature flow)
/// `x ← x − dt·M⁻¹S x`, S and M at the current positions, dt = ½·min_i m_i/S_ii (stable).
fn explicit_laplacian_step(mesh: &mut TriMesh) {
    let s = cotan_stiffness(mesh).matrix;
    let m = lumped_mass(mesh);
    let dt = 0.5
        * (0..mesh.num_vertices())
            .map(|i| m[i] / s.get(i, i))
            .fold(f64::INFINITY, f64::min);
    let y = s.mul_vec3(&mesh.positions);
    for (i, p) in mesh.positions.iter_mut().enumerate() {
        *p -= y[i] * (dt / m[i]);
    }
}

#[test]
fn explicit_laplacian_smoothing_to_the_same_noise_level_shrinks_far_more() {
    let noisy = noisy_icosphere_l5();
    let mut faired = noisy.clone();
    fair_default(&mut faired).unwrap();
    // Relative spread (spread / mean radius): the scale-free noise level, so that shrinking
    // does not count as denoising.
    let relative = |m: &TriMesh| radial_spread(m) / mean_radius(m);
    let target = relative(&faired);
    let fair_dv = (faired.signed_volume() / noisy.signed_volume() - 1.0).abs();

    let mut smoothed = noisy.clone();
    let mut iterations = 0;
    while relative(&smoothed) > target {
        explicit_laplacian_step(&mut smoothed);
        iterations += 1;
        assert!(
            iterations < 10_000,
            "explicit smoothing never reached the noise level"
        );
    }
    let explicit_dv = (smoothed.signed_volume() / noisy.signed_volume() - 1.0).abs();
    let radius_loss = 1.0 - mean_radius(&smoothed) / mean_radius(&noisy);
    println!(
        "to relative spread {target:.5}: explicit Laplacian {iterations} iterations, volume −{:.3}%, radius −{:.3}%; \
         default fairing volume change {:.4}%",
        100.0 * explicit_dv,
        100.0 * radius_loss,
        100.0 * fair_dv
    );
    assert!(
        explicit_dv > 10.0 * fair_dv.max(1e-4),
        "explicit smoothing lost {:.3}% volume, the fairing {:.3}%",
        100.0 * explicit_dv,
        100.0 * fair_dv
    );
}
