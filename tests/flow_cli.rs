//! `fair IN -o OUT` through the binary: the log, plot and JSON contracts, vertex order and
//! faces kept, held vertices bitwise unchanged, and bad input refused with exit code 2.

use fair::io::read_mesh;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fair(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fair"))
        .args(args)
        .output()
        .expect("run fair")
}

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn log_plot_and_json_follow_their_contracts() {
    // The default (the denoiser) and the Willmore flow write the same files and keys.
    check_log_plot_and_json(&[], "converged", "denoise");
    check_log_plot_and_json(&["--smoothing-length", "1.5"], "flow_time", "implicit");
}

fn check_log_plot_and_json(extra: &[&str], stop_reason: &str, method: &str) {
    let dir = tempfile::tempdir().unwrap();
    let input = scene("noisy-sphere-4.obj");
    let (out, log, plot) = (
        dir.path().join("out.obj"),
        dir.path().join("log.csv"),
        dir.path().join("energy.svg"),
    );
    let mut args = vec![
        s(&input),
        "-o",
        s(&out),
        "--log",
        s(&log),
        "--plot",
        s(&plot),
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = fair(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is one JSON object");
    for key in [
        "initial_energy",
        "final_energy",
        "initial_willmore_energy",
        "final_willmore_energy",
        "steps",
        "accepted_steps",
        "rejected_steps",
        "seconds",
        "stop_reason",
    ] {
        assert!(json.get(key).is_some(), "JSON lacks {key}: {json}");
    }
    assert!(json["final_energy"].as_f64().unwrap() < json["initial_energy"].as_f64().unwrap());
    assert_eq!(json["stop_reason"], stop_reason);
    assert_eq!(json["method"], method);
    // The monitored figure is the consistent W_h by default, with its radius reported.
    assert_eq!(json["laplacian"], "hp");
    assert!(json["radius"].as_f64().unwrap() > 0.0);
    assert_ne!(json["initial_willmore_energy"], json["initial_energy"]);
    // Where the time went: every phase non-negative; those inside the run (all but the
    // symbolic analysis, done when the flow is prepared) sum to at most its seconds.
    let timings = json["timings"].as_object().expect("timings");
    let phases = [
        "energy_and_gradient",
        "assembly",
        "numeric_factorization",
        "solve",
        "monitor",
    ];
    assert!(timings["symbolic_factorization"].as_f64().unwrap() >= 0.0);
    let total: f64 = phases
        .iter()
        .map(|k| {
            let t = timings[*k].as_f64().unwrap();
            assert!(t >= 0.0, "{k}: {t}");
            t
        })
        .sum();
    assert!(total <= json["seconds"].as_f64().unwrap() * (1.0 + 1e-9) + 1e-6);
    assert_eq!(json["abandoned_mid_step"], false);
    let steps = json["steps"].as_u64().unwrap() as usize;
    assert_eq!(
        steps,
        (json["accepted_steps"].as_u64().unwrap() + json["rejected_steps"].as_u64().unwrap())
            as usize
    );

    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "step,tau,step_size,energy,willmore_energy,grad_norm,max_displacement,accepted,seconds"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(
        rows.len(),
        steps + 1,
        "row 0 is the input, then one row per step"
    );
    let mut last = f64::INFINITY;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 9);
        assert_eq!(r[0].parse::<usize>().unwrap(), k);
        let energy: f64 = r[3].parse().unwrap();
        let _: f64 = r[4].parse().unwrap();
        if r[7] == "true" {
            assert!(energy <= last, "energy rose on accepted row {k}");
        } else {
            assert_eq!(r[7], "false");
        }
        last = energy;
    }
    let final_energy: f64 = rows.last().unwrap()[3].parse().unwrap();
    assert_eq!(final_energy, json["final_energy"].as_f64().unwrap());

    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("<svg") && svg.contains("</svg>"), "not an SVG");
    assert!(svg.contains("step"), "the x axis is the step");

    let a = read_mesh(&input).unwrap().mesh;
    let b = read_mesh(&out).unwrap().mesh;
    assert_eq!(a.faces, b.faces, "faces kept");
    assert_eq!(a.num_vertices(), b.num_vertices());
}

/// A small open mesh in OBJ text: a noisy grid with an unreferenced vertex in the middle of
/// the vertex list.
fn grid_obj(with_unreferenced: bool) -> String {
    let mut text = String::new();
    let n = 8;
    let mut index = vec![0usize; n * n];
    let mut count = 0;
    for j in 0..n {
        for i in 0..n {
            if with_unreferenced && j == 3 && i == 0 {
                text.push_str("v 9.5 -0.25 3.125\n");
                count += 1;
            }
            let z = 0.1 * (((i * 7 + j * 13) % 5) as f64 - 2.0) / 2.0;
            text.push_str(&format!("v {} {} {z}\n", i as f64, j as f64));
            count += 1;
            index[j * n + i] = count;
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let (a, b, c, d) = (
                index[j * n + i],
                index[j * n + i + 1],
                index[(j + 1) * n + i + 1],
                index[(j + 1) * n + i],
            );
            text.push_str(&format!("f {a} {b} {c}\nf {a} {c} {d}\n"));
        }
    }
    text
}

#[test]
fn output_keeps_vertex_order_and_held_vertices_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("grid.obj");
    std::fs::write(&input, grid_obj(true)).unwrap();
    let fix = dir.path().join("fix.txt");
    std::fs::write(&fix, "# hold two interior vertices\n20\n\n37 # another\n").unwrap();
    let out = dir.path().join("out.obj");
    let o = fair(&[s(&input), "-o", s(&out), "--fix", s(&fix), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        o.stdout.is_empty() && o.stderr.is_empty(),
        "--quiet prints nothing"
    );
    let a = read_mesh(&input).unwrap().mesh;
    let b = read_mesh(&out).unwrap().mesh;
    assert_eq!(a.faces, b.faces);
    assert_eq!(a.num_vertices(), b.num_vertices());
    let topology = fair::mesh::Topology::build(&a);
    let used = a.referenced_vertices();
    let mut moved = 0;
    for (v, &is_used) in used.iter().enumerate() {
        let held = v == 20 || v == 37 || topology.is_boundary_vertex[v] || !is_used;
        let same = a.positions[v].map(f64::to_bits) == b.positions[v].map(f64::to_bits);
        if held {
            assert!(same, "held vertex {v} moved");
        } else if !same {
            moved += 1;
        }
    }
    assert!(moved > 0, "the free vertices should move");
    // The unreferenced vertex stays where it was in the file.
    assert_eq!(b.positions[24].x, 9.5);
}

#[test]
fn bad_input_is_refused_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("grid.obj");
    std::fs::write(&input, grid_obj(false)).unwrap();
    let out = dir.path().join("out.obj");

    // A region file with an index out of range names the line.
    let region = dir.path().join("region.txt");
    std::fs::write(&region, "1\n# comment\n9999\n").unwrap();
    let o = fair(&[s(&input), "-o", s(&out), "--region", s(&region)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("region.txt:3") && err.contains("9999"),
        "{err}"
    );
    assert!(!out.exists(), "no output on failure");

    // Non-manifold input is refused by the flow, naming the edge; the default denoiser
    // holds the edge's vertices instead (here every vertex is on the boundary too).
    let nm = dir.path().join("nm.obj");
    std::fs::write(
        &nm,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
    )
    .unwrap();
    let o = fair(&[s(&nm), "-o", s(&out), "--smoothing-length", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("non-manifold edge") && err.contains("(0, 1)"),
        "{err}"
    );
    assert!(!out.exists(), "no output on failure");
    let o = fair(&[s(&nm), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("1 non-manifold edge(s), first (0, 1)"),
        "{err}"
    );
    std::fs::remove_file(&out).unwrap();

    // The input is not overwritten without --overwrite.
    let o = fair(&[s(&input), "-o", s(&input)]);
    assert_eq!(o.status.code(), Some(2));

    // Whole-mesh fairing options do not combine with hole filling.
    let o = fair(&[s(&input), "-o", s(&out), "--fill-holes", "--log", "x.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--log"));

    // The consistent flow energy needs a hat operator.
    let o = fair(&[
        s(&input),
        "-o",
        s(&out),
        "--energy",
        "hp",
        "--laplacian",
        "belkin",
    ]);
    assert_eq!(o.status.code(), Some(2));

    // Nonsense parameters.
    for args in [
        ["--tau", "0"],
        ["--smoothing-length", "-1"],
        ["--time-limit", "nan"],
        ["--plot", "x.png"],
    ] {
        let o = fair(&[s(&input), "-o", s(&out), args[0], args[1]]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert!(!out.exists());
}

#[test]
fn region_runs_to_convergence_and_lbfgs_reports_the_same_way() {
    let dir = tempfile::tempdir().unwrap();
    let input = scene("sphere-cap-4.obj");
    let mesh = read_mesh(&input).unwrap().mesh;
    // Free: vertices above z = 0.3.
    let region: String = (0..mesh.num_vertices())
        .filter(|&v| mesh.positions[v].z > 0.3)
        .map(|v| format!("{v}\n"))
        .collect();
    let region_path = dir.path().join("region.txt");
    std::fs::write(&region_path, region).unwrap();
    let out = dir.path().join("out.ply");
    for (method, laplacian) in [("implicit", "hp-sym"), ("lbfgs", "cotan")] {
        let o = fair(&[
            s(&input),
            "-o",
            s(&out),
            "--region",
            s(&region_path),
            "--json",
            "--method",
            method,
            "--steps",
            "400",
            "--laplacian",
            laplacian,
            "--radius",
            "0.3",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(json["bounded"], false, "a region runs to convergence");
        assert_eq!(json["stop_reason"], "converged", "{method}: {json}");
        assert_eq!(json["laplacian"], laplacian);
        assert!(json["final_energy"].as_f64().unwrap() <= json["initial_energy"].as_f64().unwrap());
    }
}
