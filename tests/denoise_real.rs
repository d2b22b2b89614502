//! The default fairing (`fair IN -o OUT`, the denoiser) on real meshes with seeded noise,
//! against the truth and against Taubin's λ|μ smoothing (MeshLab's smoother, here with the
//! crate's own implementation and MeshLab's λ, μ and umbrella weights) at its best step
//! count. The full table with MeshLab itself is `cargo run --release --example
//! denoise_real`; this test keeps two cases cheap enough for CI.

mod flow_common;

use fair::denoise::taubin::taubin_smooth;
use fair::mesh::distance::PointToMesh;
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::scenes::{add_noise, NoiseKind};
use fair::{TriMesh, Vec3};
use std::process::Command;

fn rms_in_edges(surface: &PointToMesh, x: &[Vec3], edge: f64) -> f64 {
    let d = surface.distances(x);
    (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt() / edge
}

/// `fair IN -o OUT` (no options) on `mesh`; the output's positions.
fn fair_default(mesh: &TriMesh) -> Vec<Vec3> {
    let dir = tempfile::tempdir().unwrap();
    let (input, output) = (dir.path().join("in.obj"), dir.path().join("out.obj"));
    fair::io::write_mesh(&input, mesh).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_fair"))
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    fair::io::read_mesh(&output).unwrap().mesh.positions
}

fn best_taubin(mesh: &TriMesh, surface: &PointToMesh, edge: f64) -> f64 {
    let topology = Topology::build(mesh);
    let held = vec![false; mesh.num_vertices()];
    [10, 30, 100]
        .iter()
        .map(|&pairs| {
            let mut x = mesh.positions.clone();
            taubin_smooth(
                &mut x,
                &topology.vertex_neighbours,
                &held,
                pairs,
                &mut Vec::new(),
            );
            rms_in_edges(surface, &x, edge)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn default_fairing_beats_taubin_on_real_meshes_and_leaves_clean_ones_alone() {
    let Some(dir) = flow_common::test_meshes_dir("denoise_real") else {
        return;
    };
    // (mesh, noise in ē, required ratio to the best Taubin): measured 0.79 and 0.76
    // against MeshLab's in the benchmark (fandisk with the guided normal filter, bob with
    // 3 bilateral passes); the margin is for this implementation of Taubin against
    // MeshLab's.
    for (name, amplitude, ratio) in [("fandisk", 1.0, 0.85), ("bob_tri", 0.5, 0.9)] {
        let clean = fair::io::read_mesh(&dir.join(format!("{name}.obj")))
            .unwrap()
            .mesh;
        let edge = mean_edge_length(&clean, &Topology::build(&clean));
        let surface = PointToMesh::new(&clean.positions, &clean.faces);
        assert_eq!(
            fair_default(&clean),
            clean.positions,
            "{name}: clean mesh moved"
        );
        let mut noisy = clean.clone();
        add_noise(&mut noisy, amplitude, NoiseKind::Normal, 15);
        let ours = rms_in_edges(&surface, &fair_default(&noisy), edge);
        let input = rms_in_edges(&surface, &noisy.positions, edge);
        let taubin = best_taubin(&noisy, &surface, edge);
        assert!(
            ours < ratio * taubin,
            "{name} ±{amplitude} ē: fair {ours:.3} ē RMS, best Taubin {taubin:.3}, noisy {input:.3}"
        );
        let denoised = TriMesh::new(fair_default(&noisy), clean.faces.clone());
        let volume = denoised.signed_volume() / clean.signed_volume() - 1.0;
        assert!(volume.abs() < 5e-3, "{name}: volume changed by {volume:e}");
    }
}

/// `mesh` with a third of its faces made slivers on the same surface: edges (each face
/// touched at most once) split at 2–8 % of their length, the two faces on each side
/// becoming a thin and a full triangle. Seeded, so every run cuts the same slivers.
fn with_slivers(mesh: &TriMesh) -> TriMesh {
    let topology = Topology::build(mesh);
    let mut edge_faces = vec![Vec::new(); topology.edges.len()];
    for (h, &e) in topology.halfedge_edge.iter().enumerate() {
        edge_faces[e].push(h / 3);
    }
    let mut out = mesh.clone();
    let mut used = vec![false; mesh.num_faces()];
    let mut rng = fair::util::SplitMix64::new(7);
    let mut uniform = || rng.uniform();
    let target = mesh.num_faces() / 6;
    let mut split = 0;
    for (e, faces) in edge_faces.iter().enumerate() {
        if split == target || faces.len() != 2 || faces.iter().any(|&f| used[f]) || uniform() < 0.5
        {
            continue;
        }
        let [a, b] = topology.edges[e];
        let t = 0.02 + 0.06 * uniform();
        let p = out.positions.len();
        out.positions
            .push(mesh.positions[a] + (mesh.positions[b] - mesh.positions[a]) * t);
        for &f in faces {
            let face = out.faces[f];
            let k = (0..3)
                .find(|&k| {
                    let (x, y) = (face[k], face[(k + 1) % 3]);
                    (x == a && y == b) || (x == b && y == a)
                })
                .unwrap();
            let (x, y, z) = (face[k], face[(k + 1) % 3], face[(k + 2) % 3]);
            out.faces[f] = [x, p, z];
            out.faces.push([p, y, z]);
            used[f] = true;
        }
        split += 1;
    }
    assert!(split > target / 2, "{split} of {target} edges split");
    out
}

/// Slivers on the same surface cost the default nothing: with a third of fertility's faces
/// thin triangles and the same noise in absolute terms, its result is as close to the
/// clean surface as without (measured: ±0.3 ē 0.060 → 0.059, ±1 ē 0.124 → 0.122 RMS in ē of
/// the original mesh since the heavy-noise gauge, 0.125 → 0.125 before; the noisy input
/// 0.170 and 0.562).
#[test]
fn slivers_cost_the_default_fairing_nothing() {
    let Some(dir) = flow_common::test_meshes_dir("denoise_real") else {
        return;
    };
    let clean = fair::io::read_mesh(&dir.join("fertility.obj"))
        .unwrap()
        .mesh;
    let slivered = with_slivers(&clean);
    let edge = mean_edge_length(&clean, &Topology::build(&clean));
    let sliver_edge = mean_edge_length(&slivered, &Topology::build(&slivered));
    let surface = PointToMesh::new(&clean.positions, &clean.faces);
    for amplitude in [0.3, 1.0] {
        let mut noisy = clean.clone();
        add_noise(&mut noisy, amplitude, NoiseKind::Normal, 21);
        let mut noisy_slivers = slivered.clone();
        add_noise(
            &mut noisy_slivers,
            amplitude * edge / sliver_edge,
            NoiseKind::Normal,
            21,
        );
        let input = rms_in_edges(&surface, &noisy_slivers.positions, edge);
        let plain = rms_in_edges(&surface, &fair_default(&noisy), edge);
        let thin = rms_in_edges(&surface, &fair_default(&noisy_slivers), edge);
        assert!(
            thin < 1.1 * plain && thin < 0.4 * input,
            "±{amplitude} ē: with slivers {thin:.3} ē RMS, without {plain:.3}, noisy {input:.3}"
        );
    }
}

/// Noise on part of a real mesh is found and removed there (`fair IN -o OUT`): ±1 ē on the
/// 40 % of spot's vertices with the largest x, which the median gauge reads as clean
/// (measured: 0.362 → 0.110 ē RMS; it was left as it was before the local map), while the
/// far side keeps its positions bitwise.
#[test]
fn noise_on_part_of_a_real_mesh_is_removed_and_the_rest_kept() {
    let Some(dir) = flow_common::test_meshes_dir("denoise_real") else {
        return;
    };
    let clean = fair::io::read_mesh(&dir.join("spot.obj")).unwrap().mesh;
    let edge = mean_edge_length(&clean, &Topology::build(&clean));
    let mut xs: Vec<f64> = clean.positions.iter().map(|p| p.x).collect();
    xs.sort_by(f64::total_cmp);
    let quantile = |f: f64| xs[(f * (xs.len() - 1) as f64) as usize];
    let (noisy_from, kept_below) = (quantile(0.6), quantile(0.4));
    let mut noise = clean.clone();
    add_noise(&mut noise, 1.0, NoiseKind::Normal, 7);
    let mut mesh = clean.clone();
    for (v, p) in mesh.positions.iter_mut().enumerate() {
        if clean.positions[v].x >= noisy_from {
            *p = noise.positions[v];
        }
    }
    let surface = PointToMesh::new(&clean.positions, &clean.faces);
    let out = fair_default(&mesh);
    let (before, after) = (
        rms_in_edges(&surface, &mesh.positions, edge),
        rms_in_edges(&surface, &out, edge),
    );
    assert!(after < 0.45 * before, "RMS {before:.3} -> {after:.3} ē");
    for v in (0..clean.num_vertices()).filter(|&v| clean.positions[v].x < kept_below) {
        assert_eq!(
            out[v], mesh.positions[v],
            "vertex {v} of the clean side moved"
        );
    }
}
