//! Adversarial geometry (issue 6, part 2), one test per case, each through `fair info`,
//! `fair energy --json`, the flow (`fair M -o OUT --json`) and `fair M -o OUT --fill-holes
//! --json`. Every run: no panic, exit code 0, 1 or 2; a failure is one clear
//! `fair: error: …` line and leaves no file behind; a success writes only finite numbers
//! (the OBJ's `v` lines and the JSON) and says on stderr what it did about the problem.
//! Each case then checks a property of its own that could fail.

mod flow_common;

use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::{TriMesh, Vec3};
use serde_json::Value;
use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One run of the binary and what it left.
#[derive(Debug)]
struct Run {
    what: String,
    code: i32,
    stdout: String,
    stderr: String,
    /// The parsed stdout when `--json` was given and the run succeeded.
    json: Option<Value>,
    /// The mesh written to `-o`, when the run succeeded and wrote one.
    output: Option<TriMesh>,
}

impl Run {
    fn ok(&self) -> bool {
        self.code == 0
    }

    /// The `fair: error: …` line of a failed run.
    fn error_line(&self) -> &str {
        self.stderr
            .lines()
            .find(|l| l.starts_with("fair: error: "))
            .unwrap_or("")
    }
}

fn files_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// Parse the `v` lines of an OBJ file, asserting every coordinate is finite.
fn obj_vertices_finite(path: &Path, what: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut count = 0;
    for line in text.lines().filter(|l| l.starts_with("v ")) {
        for t in line.split_ascii_whitespace().skip(1) {
            let x: f64 = t
                .parse()
                .unwrap_or_else(|_| panic!("{what}: bad OBJ number '{t}' in '{line}'"));
            assert!(x.is_finite(), "{what}: non-finite coordinate in '{line}'");
        }
        count += 1;
    }
    assert!(count > 0, "{what}: no vertices written");
}

/// Keys whose JSON value may be null (not applicable), per command; any other null is a
/// number that was NaN or infinite (serde_json writes those as null).
const NULLABLE: &[&str] = &[
    "genus",
    "component_genera",
    "volume",
    "radius",
    "heat_t",
    "curvature_out",
    "output",
    "max_flow_time",
    "smoothing_length",
    // Fairing: the denoiser's plan, null when the flow ran.
    "denoise",
    "reason",
    "fairing_note",
    // Fill: null unless a time limit or an interrupt cut the filling short.
    "stop_reason",
    "stopped",
    "initial_willmore_energy",
    "final_willmore_energy",
    // Per hole, null unless the hole was filled (checked in `fill_report`).
    "energy_before",
    "energy_after",
    "min_angle_deg",
];

fn json_finite(v: &Value, key: &str, what: &str) {
    match v {
        Value::Null => assert!(
            NULLABLE.contains(&key),
            "{what}: JSON '{key}' is null (a NaN or infinity?)"
        ),
        Value::Number(n) => assert!(
            n.as_f64().is_some_and(f64::is_finite),
            "{what}: JSON '{key}' = {n}"
        ),
        Value::Array(a) => a.iter().for_each(|x| json_finite(x, key, what)),
        Value::Object(o) => o.iter().for_each(|(k, x)| json_finite(x, k, what)),
        _ => {}
    }
}

/// Run `fair ARGS` in `dir`; `output` is the `-o` file, if any. Checks what every run must
/// satisfy (see the module documentation).
fn run(dir: &Path, what: &str, args: &[&str], output: Option<&Path>) -> Run {
    let before = files_in(dir);
    let out = Command::new(env!("CARGO_BIN_EXE_fair"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    let code = out.status.code().unwrap_or(-1);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let what = format!("{what}: fair {}", args.join(" "));
    eprintln!("--- {what}\nexit {code}\nstderr:\n{stderr}");
    assert_ne!(code, 101, "{what}: panicked\n{stderr}");
    assert!(!stderr.contains("panicked"), "{what}: panicked\n{stderr}");
    assert!(
        [0, 1, 2].contains(&code),
        "{what}: exit code {code}\n{stderr}"
    );
    let after = files_in(dir);
    let mut run = Run {
        what: what.clone(),
        code,
        stdout,
        stderr,
        json: None,
        output: None,
    };
    if code != 0 {
        let errors: Vec<&str> = run
            .stderr
            .lines()
            .filter(|l| l.starts_with("fair: error: "))
            .collect();
        assert_eq!(errors.len(), 1, "{what}: one error line\n{}", run.stderr);
        assert!(
            errors[0].len() > "fair: error: ".len() + 10,
            "{what}: an error that says something"
        );
        assert!(run.stdout.trim().is_empty(), "{what}: stdout on failure");
        assert_eq!(before, after, "{what}: a failed run left files behind");
        return run;
    }
    // Rust prints non-finite floats as NaN, inf and -inf.
    let non_finite = run
        .stdout
        .split(|c: char| c.is_whitespace() || ",:;[](){}\"".contains(c))
        .find(|t| ["NaN", "inf", "-inf", "+inf"].contains(t));
    assert!(
        non_finite.is_none(),
        "{what}: non-finite number on stdout\n{}",
        run.stdout
    );
    if args.contains(&"--json") {
        let v: Value = serde_json::from_str(&run.stdout)
            .unwrap_or_else(|e| panic!("{what}: stdout is not one JSON object: {e}"));
        json_finite(&v, "", &what);
        run.json = Some(v);
    }
    let new: Vec<&String> = after.difference(&before).collect();
    match output {
        Some(path) => {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            assert!(
                new.iter().all(|f| **f == name),
                "{what}: stray files {new:?}"
            );
            assert!(path.exists(), "{what}: no output written");
            obj_vertices_finite(path, &what);
            run.output = Some(fair::io::read_mesh(path).unwrap().mesh);
        }
        None => assert!(new.is_empty(), "{what}: stray files {new:?}"),
    }
    run
}

/// The runs of a case.
struct Runs {
    info: Run,
    info_text: Run,
    energy: Run,
    /// The Willmore flow (`--smoothing-length 1.5`, the flow of the earlier default).
    flow: Run,
    /// The default command (the denoiser).
    denoise: Run,
    fill: Run,
}

/// Write `mesh` to `dir/NAME.obj` and run it every way (info as text and JSON, energy, the
/// flow, the default denoiser, hole filling).
fn four_ways(dir: &Path, name: &str, mesh: &TriMesh) -> (PathBuf, Runs) {
    let input = dir.join(format!("{name}.obj"));
    fair::io::write_mesh(&input, mesh).unwrap();
    let m = input.file_name().unwrap().to_str().unwrap().to_string();
    let faired = dir.join(format!("{name}-faired.obj"));
    let filled = dir.join(format!("{name}-filled.obj"));
    let denoised = dir.join(format!("{name}-denoised.obj"));
    let f = faired.file_name().unwrap().to_str().unwrap().to_string();
    let g = filled.file_name().unwrap().to_str().unwrap().to_string();
    let d = denoised.file_name().unwrap().to_str().unwrap().to_string();
    let runs = Runs {
        info: run(dir, name, &["info", &m, "--json"], None),
        info_text: run(dir, name, &["info", &m], None),
        energy: run(dir, name, &["energy", &m, "--json"], None),
        flow: run(
            dir,
            name,
            &[&m, "-o", &f, "--json", "--smoothing-length", "1.5"],
            Some(&faired),
        ),
        denoise: run(dir, name, &[&m, "-o", &d, "--json"], Some(&denoised)),
        fill: run(
            dir,
            name,
            &[&m, "-o", &g, "--fill-holes", "--json"],
            Some(&filled),
        ),
    };
    (input, runs)
}

fn noisy_sphere(level: u32, seed: u64) -> TriMesh {
    let mut m = icosphere(level);
    add_noise(&mut m, 0.01, NoiseKind::Radial, seed);
    m
}

/// The one-ring of `v` in fan order (counter-clockwise about the outward normal): `r[i+1]`
/// follows `r[i]` in the face `(v, r[i], r[i+1])`. `v` must be an interior manifold vertex.
fn ring(mesh: &TriMesh, t: &Topology, v: usize) -> Vec<usize> {
    let next: std::collections::HashMap<usize, usize> = t
        .vertex_faces
        .of(v)
        .iter()
        .map(|&f| {
            let face = mesh.faces[f];
            let k = face.iter().position(|&w| w == v).unwrap();
            (face[(k + 1) % 3], face[(k + 2) % 3])
        })
        .collect();
    let start = *next.keys().min().unwrap();
    let mut r = vec![start];
    while let Some(&n) = next.get(r.last().unwrap()) {
        if n == start {
            break;
        }
        r.push(n);
    }
    assert_eq!(
        r.len(),
        next.len(),
        "vertex {v} is not an interior manifold vertex"
    );
    r
}

/// The vertex nearest to `p`.
fn nearest(mesh: &TriMesh, p: Vec3) -> usize {
    (0..mesh.num_vertices())
        .min_by(|&a, &b| {
            (mesh.positions[a] - p)
                .norm()
                .total_cmp(&(mesh.positions[b] - p).norm())
        })
        .unwrap()
}

/// Cut `mesh` open along the edge path `path` (its end vertices stay shared): every interior
/// path vertex gets a copy (same position, appended) that takes over the faces on the
/// right of the path. The result has a slit: one boundary loop of `2·(len − 1)` edges
/// running out along the path and back along the copies, enclosing zero area.
fn cut_slit(mesh: &mut TriMesh, path: &[usize]) {
    let t = Topology::build(mesh);
    // Decide every reassignment on the uncut mesh, then apply them.
    let mut moves = Vec::new();
    for i in 1..path.len() - 1 {
        let (prev, v, next) = (path[i - 1], path[i], path[i + 1]);
        let r = ring(mesh, &t, v);
        let copy = mesh.num_vertices() + moves.len();
        let mut j = r.iter().position(|&w| w == prev).unwrap();
        let mut faces = Vec::new();
        // Faces (v, r[j], r[j+1]) from prev round to next.
        while r[j] != next {
            let (x, y) = (r[j], r[(j + 1) % r.len()]);
            faces.push(face_index(mesh, v, x, y));
            j = (j + 1) % r.len();
        }
        moves.push((v, copy, faces));
    }
    for (v, copy, faces) in moves {
        mesh.positions.push(mesh.positions[v]);
        for f in faces {
            for w in mesh.faces[f].iter_mut() {
                if *w == v {
                    *w = copy;
                }
            }
        }
    }
}

/// A path of `edges` edges from the vertex nearest `from`, each step to the neighbour
/// furthest along `direction`.
fn edge_path(mesh: &TriMesh, from: Vec3, direction: Vec3, edges: usize) -> Vec<usize> {
    let t = Topology::build(mesh);
    let mut path = vec![nearest(mesh, from)];
    for _ in 0..edges {
        let v = *path.last().unwrap();
        let next = t
            .vertex_neighbours
            .of(v)
            .iter()
            .copied()
            .filter(|w| !path.contains(w))
            .max_by(|&a, &b| {
                let da = (mesh.positions[a] - mesh.positions[v])
                    .normalize()
                    .dot(&direction);
                let db = (mesh.positions[b] - mesh.positions[v])
                    .normalize()
                    .dot(&direction);
                da.total_cmp(&db)
            })
            .unwrap();
        path.push(next);
    }
    path
}

/// Remove the faces `remove` (by index) and nothing else.
fn without_faces(mesh: &TriMesh, remove: &[usize]) -> TriMesh {
    let mut m = mesh.clone();
    let mut f = 0;
    m.faces.retain(|_| {
        f += 1;
        !remove.contains(&(f - 1))
    });
    m
}

/// The face `(a, b, c)` in some rotation.
fn face_index(mesh: &TriMesh, a: usize, b: usize, c: usize) -> usize {
    mesh.faces
        .iter()
        .position(|f| (0..3).any(|k| f[k] == a && f[(k + 1) % 3] == b && f[(k + 2) % 3] == c))
        .unwrap()
}

/// Two meshes in one (the second's indices shifted).
fn union(a: &TriMesh, b: &TriMesh) -> TriMesh {
    let n = a.num_vertices();
    let mut m = a.clone();
    m.positions.extend_from_slice(&b.positions);
    m.faces.extend(b.faces.iter().map(|f| f.map(|v| v + n)));
    m
}

fn scaled(mesh: &TriMesh, s: f64) -> TriMesh {
    let mut m = mesh.clone();
    m.positions.iter_mut().for_each(|p| *p *= s);
    m
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("'{key}' is not a number in {v}"))
}

fn count(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("'{key}' is not a count in {v}"))
}

/// Every filled hole of a `--fill-holes --json` report has finite energies and angles;
/// returns the holes.
fn fill_report(run: &Run) -> Vec<Value> {
    let v = run.json.as_ref().expect("a JSON report");
    let holes = v["holes"].as_array().unwrap().clone();
    for h in &holes {
        if h["status"] == "filled" || h["status"] == "filled_unfaired" {
            for key in ["energy_before", "energy_after", "min_angle_deg"] {
                assert!(num(h, key).is_finite(), "{}: {key} of {h}", run.what);
            }
        } else {
            assert!(h["reason"].is_string(), "{}: no reason in {h}", run.what);
        }
    }
    holes
}

fn assert_stderr(run: &Run, needle: &str) {
    assert!(
        run.stderr.contains(needle),
        "{}: stderr lacks '{needle}':\n{}",
        run.what,
        run.stderr
    );
}

/// The error line of a failed run names the problem.
fn assert_refused(run: &Run, code: i32, needles: &[&str]) {
    assert_eq!(run.code, code, "{}:\n{}", run.what, run.stderr);
    for n in needles {
        assert!(
            run.error_line().contains(n),
            "{}: error line lacks '{n}': {}",
            run.what,
            run.error_line()
        );
    }
}

/// Bitwise equality of positions.
fn same_positions(a: &TriMesh, b: &TriMesh) -> bool {
    a.positions.len() == b.positions.len()
        && a.positions
            .iter()
            .zip(&b.positions)
            .all(|(p, q)| (0..3).all(|c| p[c].to_bits() == q[c].to_bits()))
}

fn info_count(r: &Runs, key: &str) -> u64 {
    count(r.info.json.as_ref().unwrap(), key)
}

#[test]
fn zero_area_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let clean = noisy_sphere(3, 1);
    let mut mesh = clean.clone();
    let t = Topology::build(&mesh);
    // Collapse three edges geometrically (v moved onto its neighbour w): the two faces on
    // each edge get a zero-length edge and zero area; the connectivity stays a closed
    // manifold.
    for v in [10usize, 200, 400] {
        let w = t.vertex_neighbours.of(v)[0];
        mesh.positions[v] = mesh.positions[w];
    }
    let (_, r) = four_ways(dir.path(), "zero", &mesh);
    assert_eq!(info_count(&r, "zero_area_faces"), 6);
    assert_eq!(info_count(&r, "duplicate_vertices"), 3);
    assert!(r.info_text.stdout.contains("6 zero-area faces"));
    assert!(r.energy.ok());
    assert_stderr(
        &r.energy,
        "6 zero-area face(s) skipped in the cotan weights",
    );
    let e = r.energy.json.as_ref().unwrap();
    assert_eq!(count(e, "degenerate_faces"), 6);
    // Three of 642 vertices moved by one edge: W_h stays near the clean sphere's.
    let (_, clean_runs) = four_ways(dir.path(), "clean", &clean);
    let w0 = num(clean_runs.energy.json.as_ref().unwrap(), "willmore_energy");
    let w = num(e, "willmore_energy");
    assert!(
        (w - w0).abs() < 0.1 * w0,
        "W_h {w} against {w0} without the collapse"
    );
    // The flow works through them (warned) and lowers the energy; faces are kept.
    assert!(r.flow.ok());
    assert_stderr(&r.flow, "6 zero-area face(s)");
    let f = r.flow.json.as_ref().unwrap();
    assert!(num(f, "final_energy") < num(f, "initial_energy"), "{f}");
    assert_eq!(r.flow.output.as_ref().unwrap().faces, mesh.faces);
    // Closed: nothing to fill, the mesh comes back unchanged.
    assert!(r.fill.ok());
    assert_stderr(&r.fill, "6 zero-area face(s)");
    assert_eq!(count(r.fill.json.as_ref().unwrap(), "holes_found"), 0);
    assert!(same_positions(r.fill.output.as_ref().unwrap(), &mesh));
}

#[test]
fn collinear_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let mut mesh = noisy_sphere(3, 2);
    let clean_h =
        fair::mesh::measures::mesh_size(&mesh, fair::mesh::measures::MeshSize::Circumradius);
    // Split three faces (a, b, c) 1→3 at the midpoint d of their edge ab: (a, b, d) is a
    // collinear "cap" (angle 180° at d), (b, c, d) and (c, a, d) cover the old face.
    for f in [5usize, 300, 900] {
        let [a, b, c] = mesh.faces[f];
        let d = mesh.positions.len();
        mesh.positions
            .push((mesh.positions[a] + mesh.positions[b]) / 2.0);
        mesh.faces[f] = [a, b, d];
        mesh.faces.push([b, c, d]);
        mesh.faces.push([c, a, d]);
    }
    let (_, r) = four_ways(dir.path(), "collinear", &mesh);
    assert_eq!(info_count(&r, "zero_area_faces"), 3);
    // Regression: the collinear faces' rounding-error circumradii (~1e15) used to be the
    // mesh size h, so the hat radius spanned the mesh and W_h came out as 6.6e-10.
    let i = r.info.json.as_ref().unwrap();
    assert!(num(i, "mesh_size_h") <= clean_h * 1.000001, "{i}");
    assert_stderr(
        &r.energy,
        "3 zero-area face(s) skipped in the cotan weights",
    );
    let e = r.energy.json.as_ref().unwrap();
    let w = num(e, "willmore_energy") / (4.0 * std::f64::consts::PI);
    assert!((0.85..1.1).contains(&w), "W_h/4π = {w}");
    assert!(num(e, "radius") < 1.0, "{e}");
    assert!(r.flow.ok());
    assert_stderr(&r.flow, "3 zero-area face(s)");
    let f = r.flow.json.as_ref().unwrap();
    assert!(num(f, "final_energy") < num(f, "initial_energy"), "{f}");
    assert_eq!(r.flow.output.as_ref().unwrap().faces, mesh.faces);
    assert!(r.fill.ok());
    assert_eq!(count(r.fill.json.as_ref().unwrap(), "holes_found"), 0);
}

#[test]
fn slivers_below_one_degree() {
    let dir = tempfile::tempdir().unwrap();
    let mut mesh = noisy_sphere(3, 3);
    // Caps: faces (a, b, c) split 1→3 at d just off the midpoint of ab towards c, so
    // (a, b, d) has an angle of ~179.4° at d and ~0.3° at a and b (area far above the
    // zero-area threshold). Needles: the same split with d close to c.
    for (k, f) in [7usize, 150, 333, 512, 801, 1100, 20, 260, 640, 1000]
        .into_iter()
        .enumerate()
    {
        let [a, b, c] = mesh.faces[f];
        let (pa, pb, pc) = (mesh.positions[a], mesh.positions[b], mesh.positions[c]);
        let m = (pa + pb) / 2.0;
        let d = mesh.positions.len();
        mesh.positions.push(if k < 6 {
            m + (pc - m) * 0.003
        } else {
            pc + (m - pc) * 0.005
        });
        mesh.faces[f] = [a, b, d];
        mesh.faces.push([b, c, d]);
        mesh.faces.push([c, a, d]);
    }
    let (input, r) = four_ways(dir.path(), "slivers", &mesh);
    let i = r.info.json.as_ref().unwrap();
    assert!(num(i, "min_angle_deg") < 1.0, "{i}");
    assert_eq!(count(i, "zero_area_faces"), 0);
    // The caps' circumradii (~50 edge lengths) would be the paper's mesh size h: the rule
    // would turn them into hats spanning the sphere. The default h (largest enclosing
    // radius) gives each cap half its longest edge, so the default W_h is the sphere's,
    // with no warning ...
    assert!(r.energy.ok());
    assert!(!r.energy.stderr.contains("sliver"), "{}", r.energy.stderr);
    let sphere = |run: &Run| num(run.json.as_ref().unwrap(), "willmore_energy") / (4.0 * PI);
    assert!(
        (0.85..1.1).contains(&sphere(&r.energy)),
        "W_h/4π = {}",
        sphere(&r.energy)
    );
    // ... while the paper's h is warned about, with the ways out ...
    let paper = run(
        dir.path(),
        "slivers",
        &[
            "energy",
            input.to_str().unwrap(),
            "--json",
            "--mesh-size",
            "circumradius",
        ],
        None,
    );
    assert_stderr(&paper, "set by a flat sliver");
    assert_stderr(&paper, "--mesh-size enclosing-radius, --radius");
    assert!(
        sphere(&paper) < 0.5,
        "W_h/4π = {} under the paper's h",
        sphere(&paper)
    );
    // ... and with an explicit radius W_h is the sphere's again.
    let explicit = run(
        dir.path(),
        "slivers",
        &[
            "energy",
            input.to_str().unwrap(),
            "--json",
            "--radius",
            "0.3",
        ],
        None,
    );
    assert!(!explicit.stderr.contains("sliver"), "{}", explicit.stderr);
    let w = sphere(&explicit);
    assert!((0.85..1.1).contains(&w), "W_h/4π = {w} at r = 0.3");
    // The flow (W_cot, no radius) keeps the sphere round and lowers its energy.
    assert!(r.flow.ok());
    let out = r.flow.output.as_ref().unwrap();
    assert_eq!(out.faces, mesh.faces);
    let f = r.flow.json.as_ref().unwrap();
    assert!(num(f, "final_energy") < num(f, "initial_energy"), "{f}");
    let spread = flow_common::radial_spread(out);
    assert!(
        spread < 0.5 * flow_common::radial_spread(&mesh),
        "spread {spread}"
    );
    assert!((flow_common::mean_radius(out) - 1.0).abs() < 0.01);
    assert!(r.fill.ok());
    assert_eq!(count(r.fill.json.as_ref().unwrap(), "holes_found"), 0);
}

/// A noisy sphere with its cap z > 0.7 removed: open (the flow holds the boundary) with
/// one hole to fill.
fn noisy_cap(seed: u64) -> TriMesh {
    let mut m = fair::scenes::sphere_without_cap(3, 0.7);
    add_noise(&mut m, 0.01, NoiseKind::Radial, seed);
    m
}

/// Fairing and filling are scale-equivariant: at scale `s` every output equals the unit
/// run's times `s`.
fn scale_case(name: &str, s: f64) {
    let dir = tempfile::tempdir().unwrap();
    let mesh = noisy_cap(4);
    let (_, unit) = four_ways(dir.path(), "unit", &mesh);
    let (_, r) = four_ways(dir.path(), name, &scaled(&mesh, s));
    let (iu, is) = (unit.info.json.unwrap(), r.info.json.unwrap());
    // Sizes scale with s (up to rounding), angles do not.
    for (key, power) in [("area", 2), ("mesh_size_h", 1), ("mean_edge_length", 1)] {
        let (a, b) = (num(&iu, key) * s.powi(power), num(&is, key));
        assert!((a - b).abs() <= 1e-12 * a.abs(), "{key}: {b} against {a}");
    }
    assert!((num(&iu, "min_angle_deg") - num(&is, "min_angle_deg")).abs() < 1e-9);
    // W_h is scale invariant.
    let (eu, es) = (unit.energy.json.unwrap(), r.energy.json.unwrap());
    let (a, b) = (num(&eu, "willmore_energy"), num(&es, "willmore_energy"));
    assert!((a - b).abs() <= 1e-9 * a, "W_h {b} against {a}");
    // The flow and the fill do the same arithmetic in units of the mesh's own size (τ in
    // ē⁴, flow time (L·ē)⁴, relative stopping rules), so the scaled run differs from the
    // unit run only by the rounding of s (not a power of two): measured 3e-16 of the
    // radius. 1e-9 allows for that amplified through the solves, and catches any absolute
    // threshold (which would stop, skip or change a step: differences of 1e-3 or more).
    for (u, v, what) in [
        (&unit.flow, &r.flow, "flow"),
        (&unit.denoise, &r.denoise, "denoise"),
        (&unit.fill, &r.fill, "fill"),
    ] {
        assert!(u.ok() && v.ok(), "{what}");
        let (mu, mv) = (u.output.as_ref().unwrap(), v.output.as_ref().unwrap());
        assert_eq!(mu.faces, mv.faces, "{what}: faces");
        let worst = mu
            .positions
            .iter()
            .zip(&mv.positions)
            .map(|(p, q)| (q / s - p).norm())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "{what}: scaled result off by {worst} (unit radius)"
        );
    }
    let moved = flow_common::max_displacement(unit.flow.output.as_ref().unwrap(), &mesh);
    assert!(moved > 1e-4, "the unit flow moved the mesh by only {moved}");
    let (fu, fs) = (unit.flow.json.unwrap(), r.flow.json.unwrap());
    for key in ["final_energy", "steps"] {
        let (a, b) = (num(&fu, key), num(&fs, key));
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{key}: {b} against {a}");
    }
    let (hu, hs) = (fill_report(&unit.fill), fill_report(&r.fill));
    assert_eq!(hu.len(), 1);
    assert_eq!(hu[0]["status"], "filled");
    assert_eq!(hs[0]["status"], "filled");
    assert_eq!(hu[0]["new_vertices"], hs[0]["new_vertices"]);
}

#[test]
fn tiny_scale_1e_minus_8() {
    scale_case("tiny", 1e-8);
}

#[test]
fn huge_scale_1e_plus_8() {
    scale_case("huge", 1e8);
}

#[test]
fn duplicated_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = noisy_sphere(2, 5);
    // A triangle soup: every face has its own three vertices.
    let mut soup = TriMesh::default();
    for f in &mesh.faces {
        let n = soup.positions.len();
        soup.positions.extend(f.iter().map(|&v| mesh.positions[v]));
        soup.faces.push([n, n + 1, n + 2]);
    }
    let (input, r) = four_ways(dir.path(), "soup", &soup);
    let dups = soup.num_vertices() - mesh.num_vertices();
    assert_eq!(info_count(&r, "duplicate_vertices"), dups as u64);
    assert_eq!(info_count(&r, "components"), mesh.num_faces() as u64);
    let warning = format!("{dups} duplicate vertex(es)");
    for run in [&r.energy, &r.flow, &r.fill] {
        assert!(run.ok());
        assert_stderr(run, &warning);
    }
    // Every vertex is on the boundary: no energy, nothing to move, nothing fillable.
    assert_eq!(count(r.energy.json.as_ref().unwrap(), "vertices_used"), 0);
    assert_stderr(&r.flow, "every vertex is held; the output equals the input");
    assert!(same_positions(r.flow.output.as_ref().unwrap(), &soup));
    let holes = fill_report(&r.fill);
    assert_eq!(holes.len(), mesh.num_faces());
    assert!(holes.iter().all(|h| h["status"] == "failed"));
    assert!(same_positions(r.fill.output.as_ref().unwrap(), &soup));
    // What the warning offers: --repair welds the soup back into the closed sphere.
    let welded = dir.path().join("welded.obj");
    let c = run(
        dir.path(),
        "soup",
        &[
            "convert",
            input.to_str().unwrap(),
            "-o",
            "welded.obj",
            "--repair",
        ],
        Some(&welded),
    );
    assert_stderr(&c, &format!("removed {dups} duplicate vertex(es)"));
    let w = c.output.unwrap();
    assert_eq!(w.num_vertices(), mesh.num_vertices());
    let t = Topology::build(&w);
    assert!(t.is_closed() && t.is_manifold() && t.is_consistently_oriented());
    assert_eq!(t.num_components, 1);
    let faired = dir.path().join("welded-faired.obj");
    let f = run(
        dir.path(),
        "soup",
        &[
            "welded.obj",
            "-o",
            "welded-faired.obj",
            "--json",
            "--smoothing-length",
            "1.5",
        ],
        Some(&faired),
    );
    let j = f.json.unwrap();
    assert!(num(&j, "final_energy") < num(&j, "initial_energy"));
}

#[test]
fn pinched_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let a = noisy_sphere(2, 6);
    // A second sphere, the point reflection of the first through its vertex 0, glued there:
    // two closed sheets meeting at one vertex.
    let p = a.positions[0];
    let n = a.num_vertices();
    let mut m = a.clone();
    m.positions
        .extend(a.positions[1..].iter().map(|q| 2.0 * p - q));
    m.faces.extend(
        a.faces
            .iter()
            .map(|f| f.map(|v| if v == 0 { 0 } else { v + n - 1 })),
    );
    let (_, r) = four_ways(dir.path(), "pinched", &m);
    assert_eq!(info_count(&r, "pinched_vertices"), 1);
    assert_eq!(r.info.json.as_ref().unwrap()["manifold"], false);
    assert!(r.info_text.stdout.contains("1 pinched vertices"));
    assert!(r.energy.ok());
    assert_stderr(&r.energy, "1 pinched vertex(es), first 0");
    // Fairing and denoising hold the pinched vertex in place bitwise (with a warning) and
    // move the two sheets around it; the flow lowers its energy.
    for run in [&r.flow, &r.denoise] {
        assert!(run.ok(), "{}: {}", run.what, run.stderr);
        assert_stderr(run, "1 pinched vertex(es), first 0 (0-based)");
        let j = run.json.as_ref().unwrap();
        assert_eq!(count(j, "held_vertices"), 1, "{}", run.what);
        let out = run.output.as_ref().unwrap();
        assert_eq!(
            out.positions[0].map(f64::to_bits),
            m.positions[0].map(f64::to_bits)
        );
    }
    let flow = r.flow.json.as_ref().unwrap();
    assert!(num(flow, "final_energy") < num(flow, "initial_energy"));
    assert!(!same_positions(r.flow.output.as_ref().unwrap(), &m));
    // No boundary, so no hole: the pinch is not a hole's, and the mesh comes back as it was.
    assert!(r.fill.ok());
    assert_eq!(count(r.fill.json.as_ref().unwrap(), "holes_found"), 0);
    assert!(same_positions(r.fill.output.as_ref().unwrap(), &m));
}

#[test]
fn non_manifold_edge() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = icosphere(3);
    add_noise(&mut a, 0.5, NoiseKind::Normal, 8);
    // A second sphere, the mirror image of the first, sharing its edge (p, q) facing +x:
    // that edge has four faces.
    let (m, [p, q]) = flow_common::spheres_sharing_an_edge(&a);
    let (_, r) = four_ways(dir.path(), "non-manifold", &m);
    assert_eq!(info_count(&r, "non_manifold_edges"), 1);
    // The flow needs manifold edges; the default denoiser holds the edge's two vertices
    // (with a warning that names the edge) and denoises the rest.
    assert_refused(&r.flow, 2, &["non-manifold edge", "with 4 faces"]);
    assert!(r.denoise.ok(), "{}", r.denoise.stderr);
    let (lo, hi) = (p.min(q), p.max(q));
    assert_stderr(
        &r.denoise,
        &format!("1 non-manifold edge(s), first ({lo}, {hi}) with 4 faces (0-based): their 2 vertices are held"),
    );
    let out = r.denoise.output.as_ref().unwrap();
    for v in [p, q] {
        assert_eq!(
            out.positions[v].map(f64::to_bits),
            m.positions[v].map(f64::to_bits)
        );
    }
    assert!(
        !same_positions(out, &m),
        "the noisy spheres were not denoised"
    );
    let j = r.denoise.json.as_ref().unwrap();
    assert!(num(j, "final_energy") < num(j, "initial_energy"));
    assert!(count(j, "held_vertices") >= 2);
    // Hole filling: nothing to fill on the closed pair; a hole in the first sphere far
    // from the edge is filled with the edge's vertices kept; a hole through p is left open
    // with the reason.
    assert!(r.fill.ok(), "{}", r.fill.stderr);
    assert_eq!(count(r.fill.json.as_ref().unwrap(), "holes_found"), 0);
    let pole = Vec3::new(-1.0, 0.0, 0.0);
    let far: Vec<usize> = (0..a.num_faces())
        .filter(|&f| {
            let c = a.faces[f].iter().map(|&v| a.positions[v]).sum::<Vec3>() / 3.0;
            (c - pole).norm() < 0.35
        })
        .collect();
    assert!(!far.is_empty());
    let touching = (0..a.num_faces())
        .find(|&f| a.faces[f].contains(&p))
        .unwrap();
    let holed = without_faces(&m, &[far, vec![touching]].concat());
    let (_, h) = four_ways(dir.path(), "non-manifold-holes", &holed);
    assert!(h.fill.ok(), "{}", h.fill.stderr);
    let holes = fill_report(&h.fill);
    // The far hole is filled; the walk around the one through p breaks where the sheets
    // meet, and every piece of it is left open with its reason, one naming the edge.
    let filled: Vec<&Value> = holes.iter().filter(|h| h["status"] == "filled").collect();
    assert_eq!(filled.len(), 1, "{holes:?}");
    assert!(count(filled[0], "loop_length") > 10, "{holes:?}");
    let reasons: Vec<&str> = holes
        .iter()
        .filter(|h| h["status"] != "filled")
        .map(|h| h["reason"].as_str().unwrap())
        .collect();
    assert!(!reasons.is_empty());
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("vertex") && r.contains("of a non-manifold edge")),
        "{reasons:?}"
    );
    let out = h.fill.output.as_ref().unwrap();
    for v in [p, q] {
        assert_eq!(
            out.positions[v].map(f64::to_bits),
            holed.positions[v].map(f64::to_bits)
        );
    }
}

#[test]
fn flipped_faces() {
    let dir = tempfile::tempdir().unwrap();
    let clean = noisy_sphere(3, 7);
    let mut mesh = clean.clone();
    let flipped = [3usize, 100, 700];
    for &f in &flipped {
        mesh.faces[f].swap(1, 2);
    }
    let (input, r) = four_ways(dir.path(), "flipped", &mesh);
    let (_, c) = four_ways(dir.path(), "clean", &clean);
    assert_eq!(
        r.info.json.as_ref().unwrap()["consistently_oriented"],
        false
    );
    assert_eq!(info_count(&r, "inconsistent_edges"), 9);
    // W_h does not depend on the orientation (warned: the signed curvature does).
    assert_stderr(&r.energy, "9 inconsistently oriented edge(s)");
    let w = num(r.energy.json.as_ref().unwrap(), "willmore_energy");
    let w0 = num(c.energy.json.as_ref().unwrap(), "willmore_energy");
    assert!((w - w0).abs() <= 1e-12 * w0, "{w} against {w0}");
    // Fairing and filling refuse, naming an edge of a flipped face.
    let edge_of_flipped = |line: &str| {
        flipped.iter().any(|&f| {
            let [a, b, c] = mesh.faces[f];
            [(a, b), (b, c), (c, a)]
                .iter()
                .any(|&(x, y)| line.contains(&format!("({}, {})", x.min(y), x.max(y))))
        })
    };
    for run in [&r.flow, &r.fill] {
        assert_refused(
            run,
            2,
            &["9 inconsistently oriented edge(s), first (", "--repair"],
        );
        assert!(edge_of_flipped(run.error_line()), "{}", run.error_line());
    }
    // The way out the message names: --repair flips exactly the three faces back, and the
    // repaired mesh fairs like the clean one.
    let repaired = dir.path().join("repaired.obj");
    let fixed = run(
        dir.path(),
        "flipped",
        &[
            "convert",
            input.to_str().unwrap(),
            "-o",
            "repaired.obj",
            "--repair",
        ],
        Some(&repaired),
    );
    assert_stderr(&fixed, "reoriented 3 face(s)");
    assert_eq!(fixed.output.as_ref().unwrap().faces, clean.faces);
    let faired = run(
        dir.path(),
        "flipped",
        &[
            "repaired.obj",
            "-o",
            "repaired-faired.obj",
            "--json",
            "--smoothing-length",
            "1.5",
        ],
        Some(&dir.path().join("repaired-faired.obj")),
    );
    assert!(same_positions(
        faired.output.as_ref().unwrap(),
        c.flow.output.as_ref().unwrap()
    ));
}

#[test]
fn zero_area_hole() {
    let dir = tempfile::tempdir().unwrap();
    let mut mesh = fair::scenes::sphere_without_cap(3, 0.7);
    // A slit along the equator: 4 edges cut open, 3 vertices duplicated in place.
    let path = edge_path(
        &mesh,
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        4,
    );
    cut_slit(&mut mesh, &path);
    // A collinear triangle hole near the south pole: face (a, b, c) replaced by (b, c, d)
    // and (c, a, d) with d the midpoint of ab, leaving the hole a → d → b.
    let f = (0..mesh.num_faces())
        .find(|&f| mesh.faces[f].iter().all(|&v| mesh.positions[v].z < -0.8))
        .unwrap();
    let [a, b, c] = mesh.faces[f];
    let d = mesh.positions.len();
    mesh.positions
        .push((mesh.positions[a] + mesh.positions[b]) / 2.0);
    mesh.faces[f] = [b, c, d];
    mesh.faces.push([c, a, d]);
    let (input, r) = four_ways(dir.path(), "zerohole", &mesh);
    let i = r.info.json.as_ref().unwrap();
    assert_eq!(i["boundary_loop_lengths"], serde_json::json!([36, 8, 3]));
    assert_eq!(count(i, "duplicate_vertices"), 3);
    assert!(r.energy.ok());
    assert_stderr(&r.energy, "3 duplicate vertex(es)");
    // The flow holds every boundary vertex, slit included, bitwise.
    assert!(r.flow.ok());
    let out = r.flow.output.as_ref().unwrap();
    let t = Topology::build(&mesh);
    for v in (0..mesh.num_vertices()).filter(|&v| t.is_boundary_vertex[v]) {
        assert_eq!(
            out.positions[v], mesh.positions[v],
            "boundary vertex {v} moved"
        );
    }
    // The cap is filled; the slit and the collinear hole are skipped with the reason, and
    // no zero-area face is added.
    let holes = fill_report(&r.fill);
    let status: Vec<(u64, &str)> = holes
        .iter()
        .map(|h| (count(h, "loop_length"), h["status"].as_str().unwrap()))
        .collect();
    assert_eq!(status, vec![(36, "filled"), (3, "skipped"), (8, "skipped")]);
    for h in &holes[1..] {
        assert!(
            h["reason"].as_str().unwrap().contains("encloses no area"),
            "{h}"
        );
        assert_eq!(count(h, "new_faces"), 0);
    }
    let filled = r.fill.output.as_ref().unwrap();
    let w = fair::mesh::validate::count_warnings(filled);
    assert_eq!(w.zero_area_faces, 0, "zero-area faces added");
    let tf = Topology::build(filled);
    assert_eq!(tf.boundary_component_lengths, vec![8, 3]);
    // Without --json the skip is reported on stderr.
    let text = run(
        dir.path(),
        "zerohole",
        &[input.to_str().unwrap(), "-o", "text.obj", "--fill-holes"],
        Some(&dir.path().join("text.obj")),
    );
    assert_stderr(&text, "skipped: the loop encloses no area");
}

#[test]
fn self_touching_hole_loop() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = noisy_sphere(3, 8);
    let t = Topology::build(&mesh);
    let v = nearest(&mesh, Vec3::new(0.0, 0.0, 1.0));
    let r = ring(&mesh, &t, v);
    let k = r.len();
    // Two opposite faces of v's fan and the faces beyond their outer edges: two 4-edge
    // holes touching at v, whose boundary is one closed walk of 8 edges passing twice
    // through v (a pinched boundary vertex).
    let mut remove = Vec::new();
    for i in [0, k / 2] {
        let (x, y) = (r[i], r[(i + 1) % k]);
        remove.push(face_index(&mesh, v, x, y));
        remove.push(
            t.vertex_faces
                .of(x)
                .iter()
                .copied()
                .find(|&f| {
                    let fc = mesh.faces[f];
                    !fc.contains(&v) && (0..3).any(|j| fc[j] == y && fc[(j + 1) % 3] == x)
                })
                .unwrap(),
        );
    }
    let holed = without_faces(&mesh, &remove);
    let (input, r) = four_ways(dir.path(), "touching", &holed);
    let i = r.info.json.as_ref().unwrap();
    assert_eq!(i["boundary_loop_lengths"], serde_json::json!([8]));
    assert_eq!(count(i, "pinched_vertices"), 1);
    assert_stderr(&r.energy, &format!("1 pinched vertex(es), first {v}"));
    // The flow warns and holds the pinched vertex (a boundary vertex, held anyway).
    assert!(r.flow.ok(), "{}", r.flow.stderr);
    assert_stderr(
        &r.flow,
        &format!("1 pinched vertex(es), first {v} (0-based)"),
    );
    let faired = r.flow.output.as_ref().unwrap();
    assert_eq!(
        faired.positions[v].map(f64::to_bits),
        holed.positions[v].map(f64::to_bits)
    );
    // Default policy: the walk is cut at v into the two holes, each filled on its own
    // through v; nothing is split (both holes join v's two fans), and v ends up with one
    // closed fan. The result is closed, manifold and oriented, and no new vertex sits on v
    // (a copy of v there used to carry one patch across both holes).
    assert!(r.fill.ok());
    let j = r.fill.json.as_ref().unwrap();
    assert_eq!(count(j, "split_vertices"), 0);
    let holes = fill_report(&r.fill);
    assert_eq!(holes.len(), 2);
    for h in &holes {
        assert_eq!(h["status"], "filled");
        assert_eq!(count(h, "loop_length"), 4);
    }
    let filled = r.fill.output.as_ref().unwrap();
    assert!(filled.positions[holed.num_vertices()..]
        .iter()
        .all(|p| (p - holed.positions[v]).norm() > 1e-9));
    let tf = Topology::build(filled);
    assert!(tf.is_closed() && tf.is_manifold() && tf.is_consistently_oriented());
    assert!(tf.pinched_vertices.is_empty());
    let text = run(
        dir.path(),
        "touching",
        &[input.to_str().unwrap(), "-o", "text.obj", "--fill-holes"],
        Some(&dir.path().join("text.obj")),
    );
    assert!(!text.stderr.contains("split"), "{}", text.stderr);
    // --pinched refuse names the vertex and writes nothing.
    let refuse = run(
        dir.path(),
        "touching",
        &[
            input.to_str().unwrap(),
            "-o",
            "refused.obj",
            "--fill-holes",
            "--pinched",
            "refuse",
        ],
        None,
    );
    assert_refused(
        &refuse,
        2,
        &["1 pinched boundary vertex(es)", &format!("0-based: {v})")],
    );
}

/// Standard deviation.
fn spread(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// A noisy sphere of radius `radius` (icosphere L3, ē = 0.15·radius) and a noisy torus
/// R = 2, ρ = 1 (48 × 24, ē = 0.30) beside it in one file, run the four ways; checks that
/// both components are faired. Returns the runs.
fn components_case(dir: &Path, name: &str, radius: f64) -> Runs {
    let sphere = scaled(&noisy_sphere(3, 9), radius);
    let params = fair::scenes::TorusParams {
        nu: 48,
        nv: 24,
        ..Default::default()
    };
    let clean_torus = fair::scenes::torus(&params);
    let mut tor = clean_torus.clone();
    add_noise(&mut tor, 0.2, NoiseKind::Normal, 10);
    let c = Vec3::new(radius + 4.0, 0.0, 0.0);
    tor.positions.iter_mut().for_each(|p| *p += c);
    let m = union(&sphere, &tor);
    let ns = sphere.num_vertices();
    let (_, r) = four_ways(dir, name, &m);
    let i = r.info.json.as_ref().unwrap();
    assert_eq!(count(i, "components"), 2);
    assert_eq!(i["component_genera"], serde_json::json!([0, 1]));
    assert!(r.energy.ok());
    assert!(r.flow.ok());
    let out = r.flow.output.as_ref().unwrap();
    assert_eq!(out.faces, m.faces);
    assert_eq!(out.num_vertices(), m.num_vertices());
    // The sphere is faired as it is alone: its radial spread drops (alone: 0.0058 →
    // 0.0008) and it keeps its size (alone: −0.5%).
    let sphere_spread =
        |mesh: &TriMesh| spread(mesh.positions[..ns].iter().map(|p| p.norm() / radius));
    let (s0, s1) = (sphere_spread(&m), sphere_spread(out));
    let mean_radius = out.positions[..ns].iter().map(|p| p.norm()).sum::<f64>() / ns as f64;
    assert!(
        s1 < 0.25 * s0,
        "sphere spread {s0} -> {s1}, mean radius {mean_radius}"
    );
    assert!(
        (mean_radius / radius - 1.0).abs() < 0.01,
        "mean radius {mean_radius}"
    );
    // The torus is faired too: its cotan Willmore energy loses at least half of what the
    // noise added (the flow may also lower it below the clean torus's).
    let torus_energy = |positions: &[Vec3]| {
        let t = TriMesh::new(positions.to_vec(), clean_torus.faces.clone());
        fair::energy::cotan_willmore::cotan_willmore_energy(&t).unwrap()
    };
    let w_clean = torus_energy(&clean_torus.positions);
    let (w0, w1) = (
        torus_energy(&m.positions[ns..]),
        torus_energy(&out.positions[ns..]),
    );
    assert!(
        w1 - w_clean < 0.5 * (w0 - w_clean),
        "torus W_cot {w0} -> {w1} (clean {w_clean})"
    );
    r
}

#[test]
fn several_components() {
    let dir = tempfile::tempdir().unwrap();
    components_case(dir.path(), "components", 2.0);
    // Both components with a hole: both are filled, each closes with its genus.
    let params = fair::scenes::TorusParams {
        nu: 48,
        nv: 24,
        ..Default::default()
    };
    let mut cap = fair::scenes::sphere_without_cap(3, 0.7);
    add_noise(&mut cap, 0.005, NoiseKind::Radial, 11);
    let mut tor_hole = fair::scenes::torus_with_hole(&params, 0.6);
    tor_hole.positions.iter_mut().for_each(|p| p.x += 5.0);
    let holed = union(&cap, &tor_hole);
    let (_, h) = four_ways(dir.path(), "components-holes", &holed);
    let holes = fill_report(&h.fill);
    assert_eq!(holes.len(), 2);
    assert!(holes.iter().all(|x| x["status"] == "filled"), "{holes:?}");
    let filled = h.fill.output.as_ref().unwrap();
    let t = Topology::build(filled);
    assert!(t.is_closed() && t.is_manifold() && t.is_consistently_oriented());
    assert_eq!(t.component_genera(filled), Some(vec![0, 1]));
    assert_eq!(&filled.faces[..holed.num_faces()], &holed.faces[..]);
    // The flow on the open components holds their boundaries.
    assert!(h.flow.ok());
    let out = h.flow.output.as_ref().unwrap();
    let th = Topology::build(&holed);
    for v in (0..holed.num_vertices()).filter(|&v| th.is_boundary_vertex[v]) {
        assert_eq!(
            out.positions[v], holed.positions[v],
            "boundary vertex {v} moved"
        );
    }
}

/// Components of different resolution: the sphere's edges are half the torus's. With one
/// flow time (L·ē)⁴ from the mean edge length of the whole mesh the fine sphere got 16× its
/// own and its linear step shrank it by 3.7% (alone: 0.5%; measured); bounded fairing
/// now gives each connected component its own (L·ē_c)⁴ (`fair::flow::component_time_scale`).
#[test]
fn several_components_of_different_resolution() {
    let dir = tempfile::tempdir().unwrap();
    components_case(dir.path(), "components", 1.0);
}
