//! Hole-filling benchmark: fill time, new-vertex counts, accuracy and minimum angle for
//! the sphere cap (icosphere minus z > 0.7) at levels 4–7 with the default (triharmonic),
//! Willmore and biharmonic fairings (levels 6 and 7 are graded holes), the Stanford
//! bunny (with `FAIR_TEST_MESHES` set), and a 2M-face torus with 80 scattered holes.
//!
//!     cargo run --release --example holes_bench [-- --quick] [--flattening T] [--no-delaunay]
//!         [--delaunay-max K] [--graded-remesh N]
//!
//! `--quick` stops after the sphere caps at levels 4–5; `--flattening T` sets
//! `FillOptions::operator_flattening`, `--no-delaunay` turns off
//! `TriangulationOptions::delaunay_search_space`, `--delaunay-max K` sets its
//! `delaunay_max_vertices`, `--graded-remesh N` the remeshing rounds of graded holes.

#[path = "support/args.rs"]
mod args;

use args::apply_triangulation_flags;
use fair::holes::{fill_holes, FillOptions, HoleFairing};
use fair::mesh::Topology;
use fair::scenes::{self, TorusParams};
use fair::TriMesh;
use std::time::Instant;

struct Row {
    scene: String,
    fairing: &'static str,
    holes: String,
    new_vertices: usize,
    max_err: Option<f64>,
    rms_err: Option<f64>,
    min_angle: f64,
    seconds: f64,
    cpu_seconds: f64,
    closed: bool,
}

/// CPU time (user + system) of this process so far, from /proc (0 where unavailable).
fn cpu_time() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

fn print_rows(rows: &[Row]) {
    println!(
        "| scene | fairing | holes filled | new vertices | max error | RMS error | min angle | fill time | CPU time | closed+manifold |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let f = |x: Option<f64>| x.map(|v| format!("{v:.2e}")).unwrap_or_else(|| "–".into());
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.1}° | {:.3} s | {:.2} s | {} |",
            r.scene,
            r.fairing,
            r.holes,
            r.new_vertices,
            f(r.max_err),
            f(r.rms_err),
            r.min_angle,
            r.seconds,
            r.cpu_seconds,
            if r.closed { "yes" } else { "no" }
        );
    }
}

/// Fill `mesh` and measure; `error` maps a new vertex to its distance from the true
/// surface.
fn run(
    scene: &str,
    input: TriMesh,
    fairing: HoleFairing,
    error: Option<&dyn Fn(&fair::Vec3) -> f64>,
    repeats: usize,
) -> Row {
    let before = input.num_vertices();
    let mut options = FillOptions {
        fairing,
        ..Default::default()
    };
    apply_triangulation_flags(&mut options);
    // Best of `repeats` runs (the machine is shared).
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut result = None;
    for _ in 0..repeats.max(1) {
        let mut mesh = input.clone();
        let (t, c) = (Instant::now(), cpu_time());
        let report = fill_holes(&mut mesh, &options).expect("fill");
        best = best.min(t.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_time() - c);
        result = Some((mesh, report));
    }
    let (mesh, report) = result.expect("one run");
    let seconds = best;
    let topo = Topology::build(&mesh);
    let errs: Vec<f64> = match error {
        Some(e) => mesh.positions[before..].iter().map(e).collect(),
        None => Vec::new(),
    };
    let max_err = errs.iter().copied().reduce(f64::max);
    let rms_err = (!errs.is_empty())
        .then(|| (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt());
    Row {
        scene: scene.into(),
        fairing: fairing.name(),
        holes: format!("{}/{}", report.holes_filled, report.holes_found),
        new_vertices: mesh.num_vertices() - before,
        max_err,
        rms_err,
        min_angle: report
            .holes
            .iter()
            .filter_map(|h| h.min_angle_deg)
            .fold(f64::INFINITY, f64::min),
        seconds,
        cpu_seconds: best_cpu,
        closed: topo.is_closed() && topo.is_manifold() && topo.is_consistently_oriented(),
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let mut rows = Vec::new();
    let sphere_err = |p: &fair::Vec3| (p.norm() - 1.0).abs();
    let levels = if quick { 4..=5 } else { 4..=7 };
    for level in levels {
        let fairings = [
            HoleFairing::Triharmonic,
            HoleFairing::Willmore,
            HoleFairing::Biharmonic,
        ];
        for fairing in fairings {
            let mesh = scenes::sphere_without_cap(level, 0.7);
            rows.push(run(
                &format!("sphere cap L{level}"),
                mesh,
                fairing,
                Some(&sphere_err),
                if level <= 6 { 3 } else { 1 },
            ));
        }
    }
    if !quick {
        match std::env::var("FAIR_TEST_MESHES") {
            Ok(dir) => {
                let path = std::path::Path::new(&dir).join("stanford-bunny.obj");
                match fair::io::read_mesh(&path) {
                    Ok(read) => {
                        for fairing in [HoleFairing::Willmore, HoleFairing::Biharmonic] {
                            rows.push(run("stanford bunny", read.mesh.clone(), fairing, None, 3));
                        }
                    }
                    Err(e) => eprintln!("bunny: {e}"),
                }
            }
            Err(_) => eprintln!("FAIR_TEST_MESHES not set: bunny skipped"),
        }
        let params = TorusParams {
            nu: 1414,
            nv: 707,
            ..Default::default()
        };
        let mut mesh = scenes::torus(&params);
        let cut = scenes::remove_caps(&mut mesh, 80, 0.05, 7);
        let faces = mesh.num_faces();
        let torus_err = |p: &fair::Vec3| {
            let rho = (p.x * p.x + p.y * p.y).sqrt() - 2.0;
            ((rho * rho + p.z * p.z).sqrt() - 1.0).abs()
        };
        rows.push(run(
            &format!("torus {faces} faces, {cut} holes"),
            mesh,
            HoleFairing::Willmore,
            Some(&torus_err),
            1,
        ));
    }
    print_rows(&rows);
    println!();
    println!(
        "Reference (issue 5, this machine, same sphere caps): CGAL 5.5 \
         triangulate_refine_and_fair_hole (biharmonic) max error 0.051 / 0.045 / 0.043 at \
         L4 / L5 / L6 (RMS ≈ 0.02), 7 / 30 / 142 ms, min angle 16° / 15° / 7°; libigl \
         biharmonic 0.036–0.046; MeshLab close holes 0.31 (flat)."
    );
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("Load average during the run: {}", load.trim());
    }
}
