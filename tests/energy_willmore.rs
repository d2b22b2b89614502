//! The Willmore energy and mean curvature against the smooth values, measured on
//! refinement series (rates from the series, never assumed), the boundary rule, invariance,
//! mass options and bad data.

use fair::energy::mean_curvature::diverging_colors;
use fair::energy::willmore::{
    energy_of, mean_curvature_vectors, willmore_energy, MassKind, WillmoreOptions,
};
use fair::mesh::Topology;
use fair::operators::laplacian::{LaplacianKind, LaplacianOptions};
use fair::operators::{consistent_mass, HeatTime, RadiusRule};
use fair::scenes::{icosphere, sphere_without_cap, torus, torus_mean_curvature, TorusParams};
use fair::util::SplitMix64;
use fair::{Error, TriMesh, Vec3};
use nalgebra::{Rotation3, Unit};
use std::f64::consts::PI;

const TORUS_W: f64 = 22.792_875_056_1; // π²·4/√3

fn eoc(e0: f64, e1: f64, h0: f64, h1: f64) -> f64 {
    (e0 / e1).ln() / (h0 / h1).ln()
}

fn torus_mesh(nv: usize, jitter: f64, seed: u64) -> TriMesh {
    torus(&TorusParams {
        nu: 2 * nv,
        nv,
        jitter,
        seed,
        ..Default::default()
    })
}

fn paper(kind: LaplacianKind, alpha: f64) -> WillmoreOptions {
    WillmoreOptions::new(kind).with_radius(RadiusRule::paper(alpha))
}

/// Largest |𝐇_h − 𝐇| over the vertices of a torus (R = 2, ρ = 1).
fn torus_max_error(mesh: &TriMesh, h: &[Vec3]) -> f64 {
    h.iter()
        .zip(&mesh.positions)
        .map(|(hv, x)| (hv - torus_mean_curvature(2.0, 1.0, x)).norm())
        .fold(0.0, f64::max)
}

#[test]
fn icosphere_energy_approaches_four_pi_from_below() {
    let mut series = Vec::new();
    for level in 2..=5 {
        let w = willmore_energy(&icosphere(level), &WillmoreOptions::default()).unwrap();
        let err = 4.0 * PI - w.energy;
        assert!(err > 0.0, "level {level}: W_h = {} above 4π", w.energy);
        series.push((w.curvature.mesh_size_h, err));
    }
    eprintln!("icosphere (h, 4π − W_h): {series:?}");
    for k in 1..series.len() {
        let rate = eoc(series[k - 1].1, series[k].1, series[k - 1].0, series[k].0);
        assert!(rate >= 0.6, "eoc {rate:.3} at level {}", k + 2);
    }
    assert!(series[3].1 < 0.03 * 4.0 * PI);
}

#[test]
fn torus_energy_converges_and_matches_the_cross_check() {
    let mut series = Vec::new();
    for nv in [32, 64, 128] {
        let w = willmore_energy(
            &torus_mesh(nv, 0.0, 1),
            &paper(LaplacianKind::Hp, 1.0 / 3.0),
        )
        .unwrap();
        series.push((w.curvature.mesh_size_h, TORUS_W - w.energy, w.energy));
    }
    eprintln!("torus (h, W − W_h, W_h): {series:?}");
    for k in 1..3 {
        let rate = eoc(series[k - 1].1, series[k].1, series[k - 1].0, series[k].0);
        assert!(rate >= 0.65, "W_h eoc {rate:.3}");
    }
    // An independent implementation of the same definitions on the same 256 × 128 grid.
    assert!(
        (series[2].2 - 22.256174).abs() < 5e-7,
        "W_h = {:.7}",
        series[2].2
    );
    // Cotan does not converge on this grid: its error stays near −2.8.
    let cot = willmore_energy(
        &torus_mesh(128, 0.0, 1),
        &WillmoreOptions::new(LaplacianKind::Cotan),
    )
    .unwrap();
    assert!(TORUS_W - cot.energy < -2.5, "cotan W = {}", cot.energy);
}

#[test]
fn torus_pointwise_mean_curvature_converges() {
    let mut hp = Vec::new();
    let mut cot = Vec::new();
    for nv in [16, 32, 64, 128] {
        let mesh = torus_mesh(nv, 0.0, 1);
        let c = mean_curvature_vectors(&mesh, &paper(LaplacianKind::Hp, 1.0 / 3.0)).unwrap();
        hp.push((c.mesh_size_h, torus_max_error(&mesh, &c.vectors)));
        let c = mean_curvature_vectors(&mesh, &paper(LaplacianKind::Cotan, 1.0 / 3.0)).unwrap();
        cot.push(torus_max_error(&mesh, &c.vectors));
    }
    eprintln!("torus max |𝐇 − 𝐇_h|: hp {hp:?}, cotan {cot:?}");
    let overall = eoc(hp[1].1, hp[3].1, hp[1].0, hp[3].0);
    assert!(overall >= 0.5, "pointwise eoc {overall:.3}");
    for k in 2..4 {
        let rate = eoc(hp[k - 1].1, hp[k].1, hp[k - 1].0, hp[k].0);
        assert!(rate >= 0.5, "pointwise eoc {rate:.3}");
    }
    // Cotan: the largest error does not go down (≈ 0.66 on this grid).
    assert!(cot[3] > 0.6 && cot[3] >= 0.95 * cot[1], "cotan {cot:?}");
}

/// Unit icosphere with radial noise of amplitude h² (uniform), seeded.
fn noisy_sphere(level: u32, seed: u64) -> (TriMesh, f64) {
    let mut mesh = icosphere(level);
    let h = fair::mesh::measures::mesh_size(&mesh, fair::mesh::measures::MeshSize::Circumradius);
    let mut rng = SplitMix64::new(seed);
    for p in &mut mesh.positions {
        *p *= 1.0 + h * h * rng.symmetric();
    }
    (mesh, h)
}

/// Root-mean-square and largest error against 𝐇(π(x)) = −2x/|x| over the vertices.
fn sphere_errors(mesh: &TriMesh, h: &[Vec3]) -> (f64, f64) {
    let errs: Vec<f64> = h
        .iter()
        .zip(&mesh.positions)
        .map(|(hv, x)| (hv + 2.0 * x.normalize()).norm())
        .collect();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    (rms, errs.iter().copied().fold(0.0, f64::max))
}

#[test]
fn noisy_sphere_hat_radius_converges_radius_h_does_not() {
    let mut wide = Vec::new();
    let mut narrow = Vec::new();
    for level in [3, 4, 5, 6] {
        let (mesh, h) = noisy_sphere(level, 40 + level as u64);
        let c = mean_curvature_vectors(&mesh, &paper(LaplacianKind::Hp, 1.0 / 3.0)).unwrap();
        wide.push((h, sphere_errors(&mesh, &c.vectors)));
        let c = mean_curvature_vectors(
            &mesh,
            &WillmoreOptions::new(LaplacianKind::Hp).with_radius(RadiusRule::Absolute(h)),
        )
        .unwrap();
        narrow.push((h, sphere_errors(&mesh, &c.vectors)));
    }
    eprintln!("noisy sphere (h, (rms, max)): r = h^(1/3) {wide:?}; r = h {narrow:?}");
    let rate_rms = eoc(wide[1].1 .0, wide[3].1 .0, wide[1].0, wide[3].0);
    let rate_max = eoc(wide[1].1 .1, wide[3].1 .1, wide[1].0, wide[3].0);
    assert!(
        rate_rms >= 0.5 && rate_max >= 0.5,
        "r = h^(1/3): eoc {rate_rms:.3} (rms), {rate_max:.3} (max)"
    );
    // r = h: no convergence, the error stays of order one.
    for (h, (rms, max)) in &narrow {
        assert!(
            *rms > 0.2 && *max > 0.5,
            "r = h = {h}: rms {rms}, max {max}"
        );
    }
    let rate_narrow = eoc(narrow[1].1 .0, narrow[3].1 .0, narrow[1].0, narrow[3].0);
    assert!(rate_narrow.abs() < 0.2, "r = h: eoc {rate_narrow:.3}");
}

#[test]
fn jittered_torus_consistent_operator_converges_cotan_does_not() {
    let mut hp_w = Vec::new();
    let mut hp_p = Vec::new();
    let mut cot_w = Vec::new();
    let mut cot_p = Vec::new();
    for nv in [16, 32, 64, 128] {
        let mesh = torus_mesh(nv, 0.4, 100 + nv as u64);
        let w = willmore_energy(&mesh, &paper(LaplacianKind::Hp, 1.0 / 3.0)).unwrap();
        let h = w.curvature.mesh_size_h;
        hp_w.push((h, TORUS_W - w.energy));
        hp_p.push((h, torus_max_error(&mesh, &w.curvature.vectors)));
        let c = willmore_energy(&mesh, &WillmoreOptions::new(LaplacianKind::Cotan)).unwrap();
        cot_w.push(TORUS_W - c.energy);
        cot_p.push(torus_max_error(&mesh, &c.curvature.vectors));
    }
    eprintln!(
        "jittered torus: hp W {hp_w:?}, hp max {hp_p:?}; cotan W {cot_w:?}, cotan max {cot_p:?}"
    );
    for s in [&hp_w, &hp_p] {
        let rate = eoc(s[1].1, s[3].1, s[1].0, s[3].0);
        assert!(rate >= 0.5, "hp eoc {rate:.3} in {s:?}");
    }
    // Cotan: the energy error does not shrink and the pointwise error grows.
    assert!(
        cot_w[3].abs() >= 0.9 * cot_w[1].abs() && cot_w[3] < -2.0,
        "{cot_w:?}"
    );
    assert!(cot_p[3] > cot_p[1] && cot_p[3] > 1.0, "{cot_p:?}");
}

fn transformed(mesh: &TriMesh, scale: f64, rotate: bool, shift: Vec3) -> TriMesh {
    let rot = Rotation3::from_axis_angle(&Unit::new_normalize(Vec3::new(1.0, -2.0, 0.5)), 0.83);
    let mut m = mesh.clone();
    for p in &mut m.positions {
        let q = if rotate { rot * *p } else { *p };
        *p = q * scale + shift;
    }
    m
}

#[test]
fn energy_is_invariant_under_scaling_and_rigid_motions() {
    let meshes = [torus_mesh(24, 0.4, 9), sphere_without_cap(3, 0.4)];
    for mesh in &meshes {
        for kind in [
            LaplacianKind::Hp,
            LaplacianKind::HpSym,
            LaplacianKind::Cotan,
        ] {
            for mass in [MassKind::Lumped, MassKind::Consistent] {
                let opts = WillmoreOptions::new(kind).with_mass(mass);
                let w0 = willmore_energy(mesh, &opts).unwrap();
                for (scale, rotate, shift) in [
                    (3.7, false, Vec3::zeros()),
                    (0.01, false, Vec3::zeros()),
                    (1.0, true, Vec3::new(40.0, -13.0, 7.0)),
                    (250.0, true, Vec3::new(-3.0, 1.0, 2.0)),
                ] {
                    let m = transformed(mesh, scale, rotate, shift);
                    let w = willmore_energy(&m, &opts).unwrap();
                    let rel = (w.energy - w0.energy).abs() / w0.energy;
                    assert!(
                        rel <= 1e-10,
                        "{kind} {mass:?} scale {scale} rotate {rotate}: relative change {rel:e}"
                    );
                    assert_eq!(w.curvature.vertices_used, w0.curvature.vertices_used);
                }
            }
        }
    }
    // With a fixed reference length the energy is not scale invariant (the test can fail).
    let mesh = &meshes[0];
    let fixed = paper(LaplacianKind::Hp, 1.0 / 3.0);
    let a = willmore_energy(mesh, &fixed).unwrap().energy;
    let b = willmore_energy(&transformed(mesh, 3.7, false, Vec3::zeros()), &fixed)
        .unwrap()
        .energy;
    assert!((a - b).abs() / a > 1e-3);
}

#[test]
fn boundary_rule_leaves_out_hats_that_reach_the_boundary() {
    let mesh = sphere_without_cap(4, 0.6);
    let topo = Topology::build(&mesh);
    let opts = WillmoreOptions::default();
    let w = willmore_energy(&mesh, &opts).unwrap();
    let c = &w.curvature;
    let r = c.radius.unwrap();
    let boundary: Vec<usize> = (0..mesh.num_vertices())
        .filter(|&v| topo.is_boundary_vertex[v])
        .collect();
    assert!(!boundary.is_empty());
    for i in 0..mesh.num_vertices() {
        let reaches = boundary
            .iter()
            .any(|&b| (mesh.positions[b] - mesh.positions[i]).norm() < r);
        assert_eq!(c.used[i], !reaches, "vertex {i}");
    }
    assert!(c.vertices_used > 0 && c.vertices_used < c.referenced_vertices);
    assert_eq!(
        w.vertices_left_out(),
        c.referenced_vertices - c.vertices_used
    );
    // The energy is the sum over the used vertices only.
    let used_sum: f64 = (0..mesh.num_vertices())
        .filter(|&i| c.used[i])
        .map(|i| 0.25 * c.mass[i] * c.vectors[i].norm_squared())
        .sum();
    assert!((w.energy - used_sum).abs() <= 1e-12 * used_sum);
    // Cotan: every non-boundary vertex is used.
    let cw = willmore_energy(&mesh, &WillmoreOptions::new(LaplacianKind::Cotan)).unwrap();
    for i in 0..mesh.num_vertices() {
        assert_eq!(cw.curvature.used[i], !topo.is_boundary_vertex[i]);
    }
    // Closed mesh: all used.
    let closed = willmore_energy(&icosphere(3), &opts).unwrap();
    assert_eq!(closed.curvature.vertices_used, icosphere(3).num_vertices());
}

#[test]
fn consistent_mass_energy_is_the_galerkin_norm() {
    let mesh = torus_mesh(32, 0.4, 5);
    let lumped = willmore_energy(&mesh, &WillmoreOptions::default()).unwrap();
    let consistent = willmore_energy(
        &mesh,
        &WillmoreOptions::default().with_mass(MassKind::Consistent),
    )
    .unwrap();
    let h = &consistent.curvature.vectors;
    let mc = consistent_mass(&mesh);
    let mut brute = 0.0;
    for i in 0..mesh.num_vertices() {
        let (cols, vals) = mc.row(i);
        for (&j, &m) in cols.iter().zip(vals) {
            brute += 0.25 * m * h[i].dot(&h[j]);
        }
    }
    assert!((consistent.energy - brute).abs() <= 1e-12 * brute);
    let rel = (consistent.energy - lumped.energy).abs() / lumped.energy;
    assert!(rel > 0.0 && rel < 0.01, "lumped vs consistent: {rel}");
    let again = energy_of(
        &mesh,
        h,
        &consistent.curvature.used,
        &consistent.curvature.mass,
        MassKind::Lumped,
    );
    assert!((again - lumped.energy).abs() <= 1e-12 * lumped.energy);
}

#[test]
fn signed_mean_curvature_follows_the_orientation() {
    let mesh = icosphere(4);
    for kind in LaplacianKind::ALL {
        // At α = 1/3 (r ≈ 0.19 here): belkin's heat kernel matched to the default α = 1/2
        // hats (r ≈ 0.08, t = 0.075 r²) is too narrow on this level-4 sphere for a 5 %
        // pointwise 𝐇 (its tangential part reaches 0.17).
        let opts = WillmoreOptions {
            laplacian: LaplacianOptions::new(kind)
                .with_heat(HeatTime::MatchHat)
                .with_radius(RadiusRule::with_exponent(1.0 / 3.0)),
            ..Default::default()
        };
        let c = mean_curvature_vectors(&mesh, &opts).unwrap();
        // Cotan is off by up to 15% at the twelve valence-5 vertices.
        let tol = if kind == LaplacianKind::Cotan {
            0.2
        } else {
            0.05
        };
        for (i, &hh) in c.signed.iter().enumerate() {
            assert!((hh - 1.0).abs() < tol, "{kind}: H = {hh} at {i}");
            let off = (c.vectors[i] + 2.0 * hh * c.normals[i]).norm();
            assert!(off < 2.0 * tol, "{kind}: 𝐇 off −2HN by {off} at {i}");
        }
        let mut flipped = mesh.clone();
        for f in &mut flipped.faces {
            f.swap(1, 2);
        }
        let c = mean_curvature_vectors(&flipped, &opts).unwrap();
        assert!(
            c.signed.iter().all(|&hh| hh < -0.9),
            "{kind}: inward sphere"
        );
    }
    // The colour map is symmetric about zero.
    let colors = diverging_colors(&[-2.0, 0.0, 2.0, 0.5], None, 1.0);
    assert_eq!(colors.clip, 2.0);
    let [neg, mid, pos, _] = [0, 1, 2, 3].map(|i| colors.colors[i]);
    assert!(neg[2] > neg[0] && pos[0] > pos[2], "blue < 0 < red");
    assert_eq!(mid[0], mid[2]);
}

#[test]
fn degenerate_faces_are_counted_and_never_make_nan() {
    let mut mesh = icosphere(3);
    let (a, b) = (mesh.faces[0][0], mesh.faces[0][1]);
    let m = mesh.positions.len();
    mesh.positions
        .push(0.5 * (mesh.positions[a] + mesh.positions[b]));
    mesh.faces.push([a, b, m]);
    mesh.faces.push([b, a, a]); // repeated vertex: zero area too
    for kind in LaplacianKind::ALL {
        let opts = WillmoreOptions {
            laplacian: LaplacianOptions::new(kind).with_heat(HeatTime::MatchHat),
            ..Default::default()
        };
        let w = willmore_energy(&mesh, &opts).unwrap();
        assert_eq!(w.curvature.degenerate_faces, 2, "{kind}");
        assert!(w.energy.is_finite());
        assert!(w
            .curvature
            .vectors
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite())));
        assert!(w.curvature.signed.iter().all(|h| h.is_finite()));
    }
}

#[test]
fn bad_data_is_an_input_error() {
    let mesh = icosphere(2);
    let mut nan = mesh.clone();
    nan.positions[0].x = f64::INFINITY;
    assert!(matches!(
        willmore_energy(&nan, &WillmoreOptions::default()),
        Err(Error::BadInput(_))
    ));
    let no_faces = TriMesh::new(mesh.positions.clone(), vec![]);
    assert!(matches!(
        willmore_energy(&no_faces, &WillmoreOptions::default()),
        Err(Error::BadInput(_))
    ));
    let line = TriMesh::new(
        vec![
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ],
        vec![[0, 1, 2]],
    );
    assert!(matches!(
        willmore_energy(&line, &WillmoreOptions::default()),
        Err(Error::BadInput(_))
    ));
    // Cotan needs no radius: a degenerate-only mesh has energy 0, not an error or NaN.
    let w = willmore_energy(&line, &WillmoreOptions::new(LaplacianKind::Cotan)).unwrap();
    assert_eq!(w.energy, 0.0);
    assert_eq!(w.curvature.vertices_used, 0);
}

/// Split face `f` of `mesh` 1→3 at a point just inside its first edge: the face on that edge
/// becomes a flat sliver (an angle of nearly 180°), whose circumradius is ~1/`offset` times
/// the edge.
fn add_flat_sliver(mesh: &mut TriMesh, f: usize, offset: f64) {
    let [a, b, c] = mesh.faces[f];
    let mid = (mesh.positions[a] + mesh.positions[b]) / 2.0;
    let p = mid + (mesh.positions[c] - mid) * offset;
    let d = mesh.positions.len();
    mesh.positions.push(p);
    mesh.faces[f] = [a, b, d];
    mesh.faces.push([b, c, d]);
    mesh.faces.push([c, a, d]);
}

#[test]
fn one_sliver_cannot_set_the_default_radius() {
    // A 10k-vertex icosphere and the same sphere with one flat sliver (angle ≈ 179.99°).
    let clean = icosphere(5);
    let mut sliver = clean.clone();
    add_flat_sliver(&mut sliver, 4321, 1e-4);
    let paper = fair::mesh::measures::MeshSize::Circumradius;
    let h_paper = |m: &TriMesh| fair::mesh::measures::mesh_size(m, paper);
    // The paper's h jumps by two orders of magnitude: the failure the default avoids.
    assert!(h_paper(&sliver) > 50.0 * h_paper(&clean));
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    for rule in [RadiusRule::default(), RadiusRule::with_exponent(1.0 / 3.0)] {
        let w = |m: &TriMesh| {
            willmore_energy(
                m,
                &WillmoreOptions::new(LaplacianKind::Hp).with_radius(rule),
            )
            .unwrap()
        };
        let (e0, e1) = (w(&clean), w(&sliver));
        let (r0, r1) = (e0.curvature.radius.unwrap(), e1.curvature.radius.unwrap());
        assert!(rel(r1, r0) <= 0.2, "{rule:?}: r {r0} → {r1}");
        assert!(
            rel(e1.energy, e0.energy) <= 0.01,
            "{rule:?}: W_h {} → {}",
            e0.energy,
            e1.energy
        );
    }
    // Under the paper's definition the same sliver moves r far beyond 20 %.
    let paper_rule = RadiusRule::default().with_mesh_size(paper);
    let r = |m: &TriMesh| paper_rule.radius(m);
    assert!(
        rel(r(&sliver), r(&clean)) > 1.0,
        "{} {}",
        r(&clean),
        r(&sliver)
    );
}
