//! Real-mesh hole benchmark, side by side with CGAL 5.5 in the same run.
//!
//!     cargo run --release --example holes_real [-- --runs N --only spot,fandisk --no-cgal]
//!         [--fairing willmore|willmore-normal|biharmonic|triharmonic|none] [--rings R] [--start 2|3] [--remesh N] [--graded-remesh N] [--settle F] [--remesh-start 2|3] [--dp-max K] [--piece K] [--gradation G] [--grade-above N] [--size F] [--no-flips] [--no-sliver-smoothing] [--no-continuation] [--no-refine] [--no-delaunay] [--delaunay-max K] [--flattening T] [--laplacian cotan|intrinsic] [--mass lumped|uniform] [--seed S] [--plane-cuts F [--plane-axis x|y|z]]
//!
//! Cuts three seeded holes of about 1 %, 3 % and 8 % of the area (each a disc with a simple
//! boundary loop, the mesh staying one component, the holes apart) from the closed meshes
//! in `../shared/meshes` (or `$FAIR_TEST_MESHES`), keeps the removed faces as ground truth
//! and fills them with `fair` (default options) and with CGAL's
//! `triangulate_refine_and_fair_hole` (biharmonic, its default) through the driver
//! `$FAIR_CGAL_BENCH` (default `/tmp/peers/cgal_bench`; skipped with a note when missing).
//! The published holes of stanford-bunny, camelhead and bunny-scan-bun000 are filled too.
//! `--plane-cuts F` cuts each closed mesh below a plane instead (the lowest fraction F of
//! its vertices along `--plane-axis`, default its longest axis): long loops across the
//! model's features, whose truth is the whole removed part.
//!
//! Per hole: RMS and max distance of the new vertices to the removed surface (exact
//! point–triangle distance) in mean edge lengths of the mesh, the smallest angle of the new
//! faces and the smallest angle the loop forces (between two consecutive loop edges), and
//! the patch's cotan Willmore energy after fairing (`energy_after` of the report).
//! Times are medians of `--runs` fills of the whole mesh (default 3), for both tools.

#[path = "support/args.rs"]
mod args;
#[path = "support/cut_holes.rs"]
mod cut_holes;

use args::{apply_triangulation_flags, flag_value};

use cut_holes::{cut_below_plane, cut_holes, fan_forced_angle_deg, forced_angle_deg};
use fair::holes::{fill_holes, FillOptions, FillReport, HoleFairing, PatchLaplacian, PatchMass};
use fair::mesh::measures::{mean_edge_length, triangle_angles};
use fair::mesh::union_find::UnionFind;
use fair::mesh::{PointToMesh, Topology};
use fair::TriMesh;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Closed meshes that get cut holes.
const CLOSED: [&str; 6] = [
    "spot",
    "armadillo",
    "fertility",
    "rocker-arm",
    "bob_tri",
    "fandisk",
];
/// Meshes filled at their published holes.
const PUBLISHED: [&str; 3] = ["stanford-bunny", "camelhead", "bunny-scan-bun000"];
/// Cut hole areas, fractions of the mesh's area (cut largest first).
const FRACTIONS: [f64; 3] = [0.08, 0.03, 0.01];

/// Command-line settings of the benchmark.
struct Settings {
    runs: usize,
    only: Option<Vec<String>>,
    cgal: Option<PathBuf>,
    fairing: HoleFairing,
    held_rings: Option<usize>,
    start_order: Option<usize>,
    remesh: Option<usize>,
    dp_max: Option<usize>,
    gradation: Option<f64>,
    /// Base seed of the cut holes (mesh i gets `seed + i`; default 1000, the figures of
    /// docs/holes.md); other seeds cut other holes, a check against tuning to one set.
    seed: u64,
    /// `--plane-cuts F`: instead of the seeded discs, cut each closed mesh below a plane
    /// at the fraction F of its vertices along an axis (`cut_holes::cut_below_plane`).
    plane_cut: Option<f64>,
    /// `--plane-axis x|y|z` for `--plane-cuts` (default: the bounding box's longest).
    plane_axis: Option<usize>,
}

fn settings() -> Settings {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let cgal = std::env::var("FAIR_CGAL_BENCH").unwrap_or_else(|_| "/tmp/peers/cgal_bench".into());
    let cgal = PathBuf::from(cgal);
    let cgal = if args.iter().any(|a| a == "--no-cgal") {
        None
    } else if cgal.is_file() {
        Some(cgal)
    } else {
        println!(
            "note: CGAL driver {} not found (build it with ../shared/peers/cgal/build.sh, or set \
             FAIR_CGAL_BENCH): CGAL columns skipped",
            cgal.display()
        );
        None
    };
    let fairing = match value("--fairing").as_deref() {
        Some("willmore-normal") => HoleFairing::WillmoreNormal,
        Some("biharmonic") => HoleFairing::Biharmonic,
        Some("triharmonic") => HoleFairing::Triharmonic,
        Some("none") => HoleFairing::None,
        Some("willmore") => HoleFairing::Willmore,
        _ => FillOptions::default().fairing,
    };
    Settings {
        runs: value("--runs")
            .and_then(|r| r.parse().ok())
            .unwrap_or(3)
            .max(1),
        only: value("--only").map(|s| s.split(',').map(str::to_string).collect()),
        cgal,
        fairing,
        held_rings: value("--rings").and_then(|r| r.parse().ok()),
        start_order: value("--start").and_then(|r| r.parse().ok()),
        remesh: value("--remesh").and_then(|r| r.parse().ok()),
        dp_max: value("--dp-max").and_then(|r| r.parse().ok()),
        gradation: value("--gradation").and_then(|r| r.parse().ok()),
        seed: value("--seed").and_then(|r| r.parse().ok()).unwrap_or(1000),
        plane_cut: value("--plane-cuts").and_then(|r| r.parse().ok()),
        plane_axis: value("--plane-axis")
            .and_then(|a| ["x", "y", "z"].iter().position(|&x| x == a)),
    }
}

/// What one tool's fill gave on one hole.
#[derive(Clone, Copy, Default)]
struct HoleResult {
    new_vertices: usize,
    rms: Option<f64>,
    /// RMS weighted by each new vertex's share of the new faces' area (a check that a
    /// fill does not score by where it puts its vertices).
    area_rms: Option<f64>,
    max: Option<f64>,
    min_angle: Option<f64>,
}

/// Per-hole results of a filled mesh `out` (input `cut`, `n_in` vertices): new vertices and
/// faces are assigned to the hole whose loop their patch touches.
fn evaluate(
    cut: &TriMesh,
    out: &TriMesh,
    loops: &[Vec<usize>],
    truths: Option<&[&PointToMesh]>,
    edge: f64,
) -> Vec<HoleResult> {
    let n_in = cut.num_vertices();
    let n = out.num_vertices();
    let holes = loops.len();
    let mut hole_of_loop_vertex = HashMap::new();
    for (h, lp) in loops.iter().enumerate() {
        lp.iter().for_each(|&v| {
            hole_of_loop_vertex.insert(v, h);
        });
    }
    let old_faces: HashSet<[usize; 3]> = cut.faces.iter().map(sorted).collect();
    let new_faces: Vec<[usize; 3]> = out
        .faces
        .iter()
        .filter(|f| !old_faces.contains(&sorted(f)))
        .copied()
        .collect();
    let mut uf = UnionFind::new(n + holes);
    let node = |v: usize| {
        if v >= n_in {
            Some(v)
        } else {
            hole_of_loop_vertex.get(&v).map(|h| n + h)
        }
    };
    for f in &new_faces {
        let nodes: Vec<usize> = f.iter().filter_map(|&v| node(v)).collect();
        for w in nodes.windows(2) {
            uf.union(w[0], w[1]);
        }
    }
    let roots: Vec<usize> = (0..holes).map(|h| uf.find(n + h)).collect();
    let hole_of = |uf: &mut UnionFind, v: usize| {
        node(v).and_then(|x| roots.iter().position(|&r| r == uf.find(x)))
    };
    let mut results = vec![HoleResult::default(); holes];
    let mut errors: Vec<Vec<(f64, f64)>> = vec![Vec::new(); holes];
    let mut area = vec![0.0; n - n_in];
    for f in &new_faces {
        let [a, b, c] = f.map(|v| out.positions[v]);
        let third = (b - a).cross(&(c - a)).norm() / 6.0;
        for &v in f.iter().filter(|&&v| v >= n_in) {
            area[v - n_in] += third;
        }
    }
    for v in n_in..n {
        if let Some(h) = hole_of(&mut uf, v) {
            results[h].new_vertices += 1;
            if let Some(t) = truths {
                errors[h].push((t[h].distance(&out.positions[v]) / edge, area[v - n_in]));
            }
        }
    }
    for f in &new_faces {
        if let Some(h) = hole_of(&mut uf, f[0]) {
            let [a, b, c] = f.map(|v| out.positions[v]);
            let t = triangle_angles(&a, &b, &c);
            let m = t[0].min(t[1]).min(t[2]).to_degrees();
            results[h].min_angle = Some(results[h].min_angle.map_or(m, |x: f64| x.min(m)));
        }
    }
    for (r, e) in results.iter_mut().zip(&errors) {
        if !e.is_empty() {
            r.rms = Some((e.iter().map(|(x, _)| x * x).sum::<f64>() / e.len() as f64).sqrt());
            let weight: f64 = e.iter().map(|(_, w)| w).sum();
            r.area_rms = (weight > 0.0)
                .then(|| (e.iter().map(|(x, w)| w * x * x).sum::<f64>() / weight).sqrt());
            r.max = Some(e.iter().map(|(x, _)| *x).fold(0.0, f64::max));
        }
    }
    results
}

fn sorted(f: &[usize; 3]) -> [usize; 3] {
    let mut s = *f;
    s.sort_unstable();
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Fill with `fair` `runs` times; the last result and the median time.
fn fill_fair(input: &TriMesh, s: &Settings) -> (TriMesh, FillReport, f64) {
    let mut options = FillOptions {
        fairing: s.fairing,
        ..FillOptions::default()
    };
    if let Some(r) = s.held_rings {
        options.held_rings = r;
    }
    if std::env::args().any(|a| a == "--no-flips") {
        options.post_flips = false;
    }
    if std::env::args().any(|a| a == "--no-sliver-smoothing") {
        options.smooth_slivers = false;
    }
    if std::env::args().any(|a| a == "--no-continuation") {
        options.implicit_continuation = false;
    }
    apply_triangulation_flags(&mut options);
    if std::env::args().any(|a| a == "--no-refine") {
        options.refine = false;
    }
    if let Some(r) = s.remesh {
        options.refine_options.remesh_iterations = r;
    }
    if let Some(k) = flag_value::<usize>("--remesh-start") {
        options.refine_options.remesh_start_order = k;
    }
    if let Some(f) = flag_value("--settle") {
        options.refine_options.remesh_settle = f;
    }
    if let Some(g) = s.gradation {
        options.refine_options.gradation = g;
    }
    if let Some(n) = flag_value("--grade-above") {
        options.refine_options.grade_above_vertices = n;
    }
    if let Some(f) = flag_value("--size") {
        options.refine_options.size_factor = f;
    }
    if let Some(d) = s.dp_max {
        options.triangulation.dp_max_vertices = d;
    }
    if let Some(mass) = flag_value::<String>("--mass") {
        options.triharmonic_operator.mass = match mass.as_str() {
            "lumped" => PatchMass::Lumped,
            _ => PatchMass::Uniform,
        };
    }
    if let Some(laplacian) = flag_value::<String>("--laplacian") {
        options.triharmonic_operator.laplacian = match laplacian.as_str() {
            "cotan" => PatchLaplacian::Cotan,
            _ => PatchLaplacian::IntrinsicDelaunay,
        };
    }
    if let Some(k) = flag_value("--piece") {
        options.triangulation.long_loop_piece_vertices = k;
    }
    if let Some(o) = s.start_order {
        options.flow.start_order = o;
    }
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..s.runs {
        let mut mesh = input.clone();
        let t = Instant::now();
        let report = fill_holes(&mut mesh, &options).expect("fill_holes");
        times.push(t.elapsed().as_secs_f64());
        last = Some((mesh, report));
    }
    let (mesh, report) = last.expect("one run");
    (mesh, report, median(times))
}

/// What the CGAL driver gave.
struct CgalRun {
    mesh: TriMesh,
    seconds: f64,
    min_angle: Option<f64>,
}

/// Fill `input_path` with the CGAL driver; `None` with a note on failure.
fn fill_cgal(cgal: &Path, input_path: &Path, dir: &Path, runs: usize) -> Result<CgalRun, String> {
    let out_path = dir.join("cgal_out.obj");
    let output = Command::new(cgal)
        .arg("fill")
        .arg(input_path)
        .arg("1")
        .arg(&out_path)
        .arg(runs.to_string())
        .output()
        .map_err(|e| format!("cannot run {}: {e}", cgal.display()))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).map_err(|_| {
        format!(
            "CGAL failed ({}): {}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )
    })?;
    let mesh = fair::io::read_mesh(&out_path)
        .map_err(|e| e.to_string())?
        .mesh;
    Ok(CgalRun {
        mesh,
        seconds: json["time_median_s"].as_f64().unwrap_or(f64::NAN),
        min_angle: json["min_angle_deg"].as_f64(),
    })
}

/// Read a mesh through a file, so both tools see the same numbers.
fn write_and_reread(mesh: &TriMesh, path: &Path) -> TriMesh {
    fair::io::write_mesh(path, mesh).expect("write mesh");
    fair::io::read_mesh(path).expect("reread mesh").mesh
}

/// Whether CGAL's output keeps the input's vertices first, in order.
fn keeps_vertices(input: &TriMesh, out: &TriMesh) -> bool {
    out.num_vertices() >= input.num_vertices()
        && input
            .positions
            .iter()
            .zip(&out.positions)
            .all(|(a, b)| a == b)
}

fn fmt(x: Option<f64>, digits: usize) -> String {
    x.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "–".into())
}

/// One mesh's summary line.
struct Summary {
    mesh: String,
    holes: String,
    fair_time: f64,
    cgal_time: Option<f64>,
    fair_rms: Option<f64>,
    cgal_rms: Option<f64>,
    fair_angle: Option<f64>,
    cgal_angle: Option<f64>,
    forced: f64,
}

impl Summary {
    /// A mesh's line before its holes are added up.
    fn new(mesh: &str, report: &FillReport, fair_time: f64, cgal_time: Option<f64>) -> Self {
        Summary {
            mesh: mesh.into(),
            holes: format!("{}/{}", report.holes_filled, report.holes_found),
            fair_time,
            cgal_time,
            fair_rms: None,
            cgal_rms: None,
            fair_angle: None,
            cgal_angle: None,
            forced: 180.0,
        }
    }
}

fn min_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Totals over all cut holes.
#[derive(Default)]
struct Totals {
    fair_rms: f64,
    cgal_rms: f64,
    fair_area_rms: f64,
    cgal_area_rms: f64,
    holes: usize,
    worse: usize,
    slivers: usize,
}

/// Totals over the published holes.
#[derive(Default)]
struct PublishedTotals {
    holes: usize,
    slivers: usize,
    below_fan: usize,
    below_cgal: usize,
}

/// Per filled published hole of `mesh` (`filled` by fair, with its pinched vertices'
/// copies): loop edges, the angle its loop forces, the smallest new angle of fair and of
/// CGAL (CGAL's new faces assigned to the loop by [`evaluate`], the copies mapped back to
/// their originals); a hole below min(20°, forced) is marked and counted.
fn print_published_holes(
    name: &str,
    mesh: &TriMesh,
    filled: &TriMesh,
    report: &FillReport,
    cgal: Option<&CgalRun>,
    totals: &mut PublishedTotals,
) {
    let original: HashMap<usize, usize> = report
        .split_vertices
        .iter()
        .map(|s| (s.copy, s.original))
        .collect();
    let holes: Vec<_> = report
        .holes
        .iter()
        .filter(|h| h.status.is_filled())
        .collect();
    let loops: Vec<Vec<usize>> = holes
        .iter()
        .map(|h| {
            h.loop_vertices
                .iter()
                .map(|v| *original.get(v).unwrap_or(v))
                .collect()
        })
        .collect();
    let cgal_results = cgal.map(|c| evaluate(mesh, &c.mesh, &loops, None, 1.0));
    println!("\n### {name}: published holes\n");
    println!("| loop edges | forced angle | fan bound | new vertices fair / CGAL | min angle fair / CGAL | below min(20°, forced) | below min(20°, fan bound) |");
    println!("|---|---|---|---|---|---|---|");
    for (h, hole) in holes.iter().enumerate() {
        let forced = forced_angle_deg(filled, &hole.loop_vertices);
        let fan = fan_forced_angle_deg(filled, &hole.loop_vertices);
        let c = cgal_results.as_ref().map(|r| r[h]);
        let fair = hole.min_angle_deg;
        let sliver = fair.is_some_and(|a| a < 20.0_f64.min(forced) - 1e-9);
        let cgal_angle = c.and_then(|c| c.min_angle);
        totals.holes += 1;
        totals.slivers += sliver as usize;
        let below_fan = fair.is_some_and(|a| a < 20.0_f64.min(fan) - 1e-9);
        totals.below_fan += below_fan as usize;
        if let (Some(f), Some(c)) = (fair, cgal_angle) {
            totals.below_cgal += (f < c - 1e-9) as usize;
        }
        println!(
            "| {} | {forced:.1}° | {fan:.1}° | {} / {} | {}° / {}° | {} | {} |",
            hole.loop_length,
            hole.new_vertices,
            c.map_or("–".into(), |c| c.new_vertices.to_string()),
            fmt(fair, 1),
            fmt(cgal_angle, 1),
            if sliver { "**yes**" } else { "" },
            if below_fan { "**yes**" } else { "" },
        );
    }
}

/// The mesh at `path`, or `None` with a note.
fn load(path: &Path, name: &str) -> Option<TriMesh> {
    match fair::io::read_mesh(path) {
        Ok(r) => Some(r.mesh),
        Err(e) => {
            println!("{name}: skipped ({e})");
            None
        }
    }
}

fn run_cut_mesh(
    name: &str,
    dir: &Path,
    s: &Settings,
    seed: u64,
    totals: &mut Totals,
) -> Option<Summary> {
    let path = dir.join(format!("{name}.obj"));
    let mesh = load(&path, name)?;
    let edge = mean_edge_length(&mesh, &Topology::build(&mesh));
    let cut = match s.plane_cut {
        Some(fraction) => cut_below_plane(&mesh, fraction, s.plane_axis),
        None => cut_holes(&mesh, &FRACTIONS, seed),
    };
    let (cut, holes) = match cut {
        Ok(c) => c,
        Err(e) => {
            println!("{name}: skipped ({e})");
            return None;
        }
    };
    let tmp = tempfile::tempdir().expect("temp dir");
    let cut_path = tmp.path().join(format!("{name}-cut.obj"));
    let cut = write_and_reread(&cut, &cut_path);
    let loops: Vec<Vec<usize>> = holes.iter().map(|h| h.loop_vertices.clone()).collect();
    let truths: Vec<&PointToMesh> = holes.iter().map(|h| &h.truth).collect();
    let (filled, report, fair_time) = fill_fair(&cut, s);
    let fair_results = evaluate(&cut, &filled, &loops, Some(&truths), edge);
    if let Ok(keep) = std::env::var("HR_KEEP") {
        let keep = Path::new(&keep);
        let _ = std::fs::copy(&cut_path, keep.join(format!("{name}-cut.obj")));
        let _ = fair::io::write_mesh(&keep.join(format!("{name}-fair.obj")), &filled);
    }
    let cgal = s
        .cgal
        .as_ref()
        .map(|c| fill_cgal(c, &cut_path, tmp.path(), s.runs));
    let cgal = match cgal {
        Some(Ok(run)) if keeps_vertices(&cut, &run.mesh) => Some(run),
        Some(Ok(_)) => {
            println!("{name}: CGAL's output reorders the input vertices; CGAL skipped");
            None
        }
        Some(Err(e)) => {
            println!("{name}: {e}; CGAL skipped");
            None
        }
        None => None,
    };
    let cgal_results = cgal
        .as_ref()
        .map(|c| evaluate(&cut, &c.mesh, &loops, Some(&truths), edge));
    println!(
        "\n### {name} ({} vertices, mean edge {edge:.4})\n",
        mesh.num_vertices()
    );
    println!("| hole | loop edges | forced angle | new vertices fair / CGAL | RMS fair / CGAL | max fair / CGAL | min angle fair / CGAL | fair time | fair fairing | fair W_cot after |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut summary = Summary::new(name, &report, fair_time, cgal.as_ref().map(|c| c.seconds));
    for (h, hole) in holes.iter().enumerate() {
        let f = fair_results[h];
        let c = cgal_results.as_ref().map(|r| r[h]).unwrap_or_default();
        let forced = forced_angle_deg(&cut, &hole.loop_vertices);
        let fair_hole = report
            .holes
            .iter()
            .find(|r| r.loop_vertices.contains(&hole.loop_vertices[0]));
        println!(
            "| {:.0} % | {} | {forced:.1}° | {} / {} | {} / {} | {} / {} | {}° / {}° | {:.3} s | {} | {} |",
            100.0 * hole.fraction,
            hole.loop_vertices.len(),
            f.new_vertices,
            if cgal_results.is_some() { c.new_vertices.to_string() } else { "–".into() },
            fmt(f.rms, 3),
            fmt(c.rms, 3),
            fmt(f.max, 3),
            fmt(c.max, 3),
            fmt(f.min_angle, 1),
            fmt(c.min_angle, 1),
            fair_hole.map_or(0.0, |r| r.seconds),
            fair_hole.map_or("–".into(), |r| r.fairing.name().to_string()),
            fmt(fair_hole.and_then(|r| r.energy_after), 6),
        );
        summary.fair_rms = Some(summary.fair_rms.unwrap_or(0.0) + f.rms.unwrap_or(0.0));
        if cgal_results.is_some() {
            summary.cgal_rms = Some(summary.cgal_rms.unwrap_or(0.0) + c.rms.unwrap_or(0.0));
            totals.cgal_rms += c.rms.unwrap_or(0.0);
            totals.cgal_area_rms += c.area_rms.unwrap_or(0.0);
            if f.rms.unwrap_or(0.0) > c.rms.unwrap_or(0.0) {
                totals.worse += 1;
            }
        }
        totals.fair_rms += f.rms.unwrap_or(0.0);
        totals.fair_area_rms += f.area_rms.unwrap_or(0.0);
        totals.holes += 1;
        if f.min_angle.is_some_and(|a| a < 20.0_f64.min(forced) - 1e-9) {
            totals.slivers += 1;
        }
        summary.fair_angle = min_opt(summary.fair_angle, f.min_angle);
        summary.cgal_angle = min_opt(summary.cgal_angle, c.min_angle);
        summary.forced = summary.forced.min(forced);
    }
    Some(summary)
}

fn run_published(
    name: &str,
    dir: &Path,
    s: &Settings,
    totals: &mut PublishedTotals,
) -> Option<Summary> {
    let path = dir.join(format!("{name}.obj"));
    let mesh = load(&path, name)?;
    let topology = Topology::build(&mesh);
    let forced = topology
        .boundary_loops(&mesh)
        .iter()
        .map(|lp| forced_angle_deg(&mesh, lp))
        .fold(180.0, f64::min);
    let (filled, report, fair_time) = fill_fair(&mesh, s);
    let tmp = tempfile::tempdir().expect("temp dir");
    let cgal = match s
        .cgal
        .as_ref()
        .map(|c| fill_cgal(c, &path, tmp.path(), s.runs))
    {
        Some(Ok(run)) => Some(run),
        Some(Err(e)) => {
            println!("{name}: {e}; CGAL skipped");
            None
        }
        None => None,
    };
    print_published_holes(name, &mesh, &filled, &report, cgal.as_ref(), totals);
    let fair_angle = report
        .holes
        .iter()
        .filter_map(|h| h.min_angle_deg)
        .reduce(f64::min);
    let slowest = report
        .holes
        .iter()
        .max_by(|a, b| a.seconds.total_cmp(&b.seconds));
    if let Some(h) = slowest {
        println!(
            "{name}: slowest hole {} edges, {:.3} s, {} new vertices, fairing {}",
            h.loop_length,
            h.seconds,
            h.new_vertices,
            h.fairing.name()
        );
    }
    Some(Summary {
        fair_angle,
        cgal_angle: cgal.as_ref().and_then(|c| c.min_angle),
        forced,
        ..Summary::new(name, &report, fair_time, cgal.as_ref().map(|c| c.seconds))
    })
}

fn main() {
    let s = settings();
    let dir = PathBuf::from(
        std::env::var("FAIR_TEST_MESHES").unwrap_or_else(|_| "../shared/meshes".into()),
    );
    let wanted = |name: &str| s.only.as_ref().is_none_or(|o| o.iter().any(|x| x == name));
    println!(
        "# Real-mesh hole benchmark (fairing {}, {} runs per fill, median)",
        s.fairing.name(),
        s.runs
    );
    let mut summaries = Vec::new();
    let mut totals = Totals::default();
    let mut published = PublishedTotals::default();
    for (i, name) in CLOSED.iter().enumerate().filter(|(_, n)| wanted(n)) {
        summaries.extend(run_cut_mesh(name, &dir, &s, s.seed + i as u64, &mut totals));
    }
    for name in PUBLISHED.iter().filter(|n| wanted(n)) {
        summaries.extend(run_published(name, &dir, &s, &mut published));
    }
    println!("\n## Per mesh\n");
    println!("| mesh | holes | time fair / CGAL | ratio | RMS sum fair / CGAL | min angle fair / CGAL | forced |");
    println!("|---|---|---|---|---|---|---|");
    for m in &summaries {
        println!(
            "| {} | {} | {:.4} s / {} | {} | {} / {} | {}° / {}° | {:.1}° |",
            m.mesh,
            m.holes,
            m.fair_time,
            m.cgal_time.map_or("–".into(), |t| format!("{t:.4} s")),
            m.cgal_time
                .map_or("–".into(), |t| format!("{:.2}×", m.fair_time / t)),
            fmt(m.fair_rms, 3),
            fmt(m.cgal_rms, 3),
            fmt(m.fair_angle, 1),
            fmt(m.cgal_angle, 1),
            m.forced,
        );
    }
    println!(
        "\nCut holes: {}; RMS summed fair {:.3} / CGAL {:.3} (ratio {:.2}); holes worse than CGAL: {}; \
         holes with a new angle below min(20°, forced): {}",
        totals.holes,
        totals.fair_rms,
        totals.cgal_rms,
        totals.fair_rms / totals.cgal_rms,
        totals.worse,
        totals.slivers
    );
    if published.holes > 0 {
        println!(
            "Published holes: {}; with a new angle below min(20°, forced): {}; below min(20°, \
             fan bound): {}; below CGAL's smallest on the same hole: {}",
            published.holes, published.slivers, published.below_fan, published.below_cgal
        );
    }
    println!(
        "Area-weighted RMS summed fair {:.3} / CGAL {:.3} (ratio {:.2})",
        totals.fair_area_rms,
        totals.cgal_area_rms,
        totals.fair_area_rms / totals.cgal_area_rms
    );
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("Load average after the run: {}", load.trim());
    }
}
