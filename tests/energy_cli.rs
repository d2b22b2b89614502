//! `fair energy` through the binary: the JSON and CSV contracts, coloured output, the radius
//! flags and bad input (exit code 2).

use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::io::{read_mesh, write_mesh};
use fair::operators::{LaplacianKind, RadiusRule};
use fair::scenes::{icosphere, sphere_without_cap, torus, TorusParams};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fair(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fair"))
        .args(args)
        .output()
        .expect("run fair")
}

fn json_of(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn torus_file(dir: &Path) -> PathBuf {
    let path = dir.join("torus.obj");
    let mesh = torus(&TorusParams {
        nu: 48,
        nv: 24,
        jitter: 0.3,
        seed: 4,
        ..Default::default()
    });
    write_mesh(&path, &mesh).unwrap();
    path
}

#[test]
fn json_has_the_contracted_fields_and_the_library_value() {
    let dir = tempfile::tempdir().unwrap();
    let path = torus_file(dir.path());
    let mesh = read_mesh(&path).unwrap().mesh;
    for (flag, kind) in [
        ("hp", LaplacianKind::Hp),
        ("hp-sym", LaplacianKind::HpSym),
        ("cotan", LaplacianKind::Cotan),
        ("belkin", LaplacianKind::Belkin),
    ] {
        let v = json_of(&fair(&["energy", s(&path), "--json", "--laplacian", flag]));
        for key in [
            "willmore_energy",
            "mesh_size_h",
            "radius",
            "laplacian",
            "vertices",
            "vertices_used",
        ] {
            assert!(v.get(key).is_some(), "{flag}: missing {key} in {v}");
        }
        assert_eq!(v["laplacian"], flag);
        assert_eq!(v["vertices"], mesh.num_vertices());
        assert_eq!(v["vertices_used"], mesh.num_vertices());
        let lib = willmore_energy(&mesh, &WillmoreOptions::new(kind)).unwrap();
        let w = v["willmore_energy"].as_f64().unwrap();
        assert!(
            (w - lib.energy).abs() <= 1e-12 * lib.energy,
            "{flag}: {w} vs {}",
            lib.energy
        );
        assert!((v["mesh_size_h"].as_f64().unwrap() - lib.curvature.mesh_size_h).abs() < 1e-15);
    }
    // Default laplacian is hp; the paper's radius through the flags.
    let v = json_of(&fair(&[
        "energy",
        s(&path),
        "--json",
        "--reference-length",
        "1",
        "--radius-exponent",
        "0.5",
        "--radius-scale",
        "1.5",
    ]));
    assert_eq!(v["laplacian"], "hp");
    let rule = RadiusRule::Scaled {
        exponent: 0.5,
        scale: 1.5,
        reference_length: fair::operators::ReferenceLength::Fixed(1.0),
        mesh_size: fair::mesh::measures::MeshSize::EnclosingRadius,
    };
    let lib = willmore_energy(&mesh, &WillmoreOptions::default().with_radius(rule)).unwrap();
    assert!((v["radius"].as_f64().unwrap() - lib.curvature.radius.unwrap()).abs() < 1e-15);
    assert!((v["willmore_energy"].as_f64().unwrap() - lib.energy).abs() <= 1e-12 * lib.energy);
    let v = json_of(&fair(&["energy", s(&path), "--json", "--radius", "0.4"]));
    assert_eq!(v["radius"].as_f64().unwrap(), 0.4);
}

#[test]
fn open_mesh_reports_the_vertices_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cap.obj");
    write_mesh(&path, &sphere_without_cap(3, 0.5)).unwrap();
    let out = fair(&["energy", s(&path), "--json"]);
    let v = json_of(&out);
    let used = v["vertices_used"].as_u64().unwrap();
    let total = v["vertices"].as_u64().unwrap();
    assert!(used > 0 && used < total);
    assert_eq!(v["vertices_left_out"].as_u64().unwrap(), total - used);
    assert!(String::from_utf8_lossy(&out.stderr).contains("left out"));
    // Text mode says it too.
    let out = fair(&["energy", s(&path)]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("willmore energy") && text.contains("left out"));
}

#[test]
fn curvature_csv_and_coloured_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sphere.obj");
    let mesh = icosphere(3);
    write_mesh(&path, &mesh).unwrap();
    let csv = dir.path().join("h.csv");
    for out_name in ["colored.ply", "colored.glb", "colored.obj"] {
        let out_mesh = dir.path().join(out_name);
        let out = fair(&[
            "energy",
            s(&path),
            "--curvature-out",
            s(&csv),
            "--color-by",
            "curvature",
            "-o",
            s(&out_mesh),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let back = read_mesh(&out_mesh).unwrap().mesh;
        assert_eq!(back.num_vertices(), mesh.num_vertices());
        assert_eq!(back.faces, mesh.faces);
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("vertex,hx,hy,hz,mean_curvature"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), mesh.num_vertices());
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 5);
        assert_eq!(row[0] as usize, i);
        // Unit sphere, outward: 𝐇 ≈ −2x, H ≈ 1.
        let x = mesh.positions[i];
        assert!((row[1] + 2.0 * x.x).abs() < 0.1 && (row[3] + 2.0 * x.z).abs() < 0.1);
        assert!((row[4] - 1.0).abs() < 0.05, "H = {}", row[4]);
    }
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn bad_input_exits_with_code_two() {
    let dir = tempfile::tempdir().unwrap();
    let path = torus_file(dir.path());
    let missing = dir.path().join("missing.obj");
    let bad_obj = dir.path().join("bad.obj");
    std::fs::write(&bad_obj, "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n").unwrap();
    let out_stl = dir.path().join("out.stl");
    let out_ply = dir.path().join("out.ply");
    let cases: Vec<Vec<&str>> = vec![
        vec!["energy", s(&missing)],
        vec!["energy", s(&bad_obj)],
        vec!["energy", s(&path), "--radius", "-1"],
        vec!["energy", s(&path), "--radius", "nan"],
        vec!["energy", s(&path), "--radius-scale", "0"],
        vec!["energy", s(&path), "--reference-length", "-3"],
        vec!["energy", s(&path), "--laplacian", "nope"],
        vec![
            "energy",
            s(&path),
            "--radius",
            "0.3",
            "--radius-exponent",
            "0.5",
        ],
        vec!["energy", s(&path), "--color-by", "curvature"],
        vec!["energy", s(&path), "-o", s(&out_ply)],
        vec![
            "energy",
            s(&path),
            "--color-by",
            "curvature",
            "-o",
            s(&out_stl),
        ],
        vec!["energy", s(&path), "--laplacian", "belkin", "--heat-t", "0"],
        vec![
            "energy",
            s(&path),
            "--clip-percentile",
            "140",
            "--color-by",
            "curvature",
            "-o",
            s(&out_ply),
        ],
    ];
    for args in cases {
        let out = fair(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    }
    assert!(!out_stl.exists() && !out_ply.exists());
}
