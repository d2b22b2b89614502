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
