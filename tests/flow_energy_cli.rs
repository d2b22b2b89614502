//! `fair IN -o OUT --energy cotan|hp|mixed` through the binary.

use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fair"))
        .args(args)
        .output()
        .expect("run fair")
}

fn radial_spread(path: &std::path::Path) -> f64 {
    let mesh = fair::io::read_mesh(path).unwrap().mesh;
    let r: Vec<f64> = mesh.positions.iter().map(|p| p.norm()).collect();
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt()
}

#[test]
fn every_flow_energy_runs_and_never_rises() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("noisy.obj");
    let out = run(&[
        "scene",
        "icosphere",
        "--level",
        "3",
        "--noise",
        "0.01",
        "-o",
        input.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let before = radial_spread(&input);
    let mut spreads = Vec::new();
    for energy in ["cotan", "hp", "mixed"] {
        let output = dir.path().join(format!("{energy}.obj"));
        let log = dir.path().join(format!("{energy}.csv"));
        let out = run(&[
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "--energy",
            energy,
            "--json",
            "--quiet",
            "--log",
            log.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["energy"], energy);
        let (e0, e1) = (
            v["initial_energy"].as_f64().unwrap(),
            v["final_energy"].as_f64().unwrap(),
        );
        assert!(e1 < e0, "{energy}: {e0} -> {e1}");
        // The minimised energy never rises on an accepted row of the log.
        let text = std::fs::read_to_string(&log).unwrap();
        let mut last = f64::INFINITY;
        for row in text.lines().skip(1) {
            let cols: Vec<&str> = row.split(',').collect();
            if cols[7] == "true" {
                let e: f64 = cols[3].parse().unwrap();
                assert!(e <= last, "{energy}: energy rose on an accepted step");
                last = e;
            }
        }
        spreads.push(radial_spread(&output));
    }
    // DESIGN §4: W_h alone cannot see edge-scale noise; the energies with W_cot remove it.
    assert!(
        spreads[0] < before / 4.0,
        "cotan: {before} -> {}",
        spreads[0]
    );
    assert!(
        spreads[2] < before / 4.0,
        "mixed: {before} -> {}",
        spreads[2]
    );
    assert!(
        spreads[1] > before / 2.0,
        "hp alone barely denoises: {before} -> {}",
        spreads[1]
    );
}

#[test]
fn consistent_flow_energy_needs_a_hat_operator() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("s.obj");
    assert!(run(&[
        "scene",
        "icosphere",
        "--level",
        "2",
        "-o",
        input.to_str().unwrap()
    ])
    .status
    .success());
    let output = dir.path().join("o.obj");
    let out = run(&[
        input.to_str().unwrap(),
        "-o",
        output.to_str().unwrap(),
        "--energy",
        "hp",
        "--laplacian",
        "cotan",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--laplacian hp or hp-sym"));
    assert!(!output.exists());
}
