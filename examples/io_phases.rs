//! The phases outside the flow on a large mesh: reading, validation and welding, topology
//! and the fairing plan, and writing back through the document, for the OBJ and for the
//! same mesh as binary PLY.
//!
//! ```text
//! cargo run --release --example io_phases -- MESH.obj [--runs 3] [--baseline OLD_FAIR]
//! ```
//!
//! The library table times each step in this process (median of `--runs`): `read` is
//! `read_document` (file read, parse, weld decision, validation), `prepare` is
//! `FairJob::prepare` with the default settings (topology, manifold check, constraints,
//! plan), `write` is `Document::write` of the mesh with every vertex moved (as after a
//! fairing, so every `v` line is formatted anew).
//!
//! With `--baseline OLD_FAIR`, the whole command `fair MESH -o OUT --json --quiet` runs
//! alternately with the `fair` binary beside this example and with `OLD_FAIR`, `--runs`
//! times each, and a second table shows the medians of `phase_seconds` and their ratio
//! (new ÷ old): a load change on the shared machine hits both.

use fair::io::document::{read_document, ReadOptions};
use fair::pipeline::{FairJob, FairSettings};
use fair::{TriMesh, Vec3};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The `phase_seconds` keys outside the flow, and all five in order.
const OUTSIDE: [&str; 3] = ["read", "prepare", "write"];
const PHASES: [&str; 5] = ["read", "prepare", "energies", "flow", "write"];

struct Args {
    mesh: PathBuf,
    runs: usize,
    baseline: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut mesh = None;
    let mut runs = 3;
    let mut baseline = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => {
                runs = args
                    .next()
                    .and_then(|r| r.parse().ok())
                    .filter(|&r| r > 0)
                    .ok_or("--runs needs a positive count")?
            }
            "--baseline" => baseline = Some(PathBuf::from(args.next().ok_or("--baseline BIN")?)),
            _ if mesh.is_none() => mesh = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument '{a}'")),
        }
    }
    let mesh = mesh.ok_or("usage: io_phases MESH.obj [--runs N] [--baseline OLD_FAIR]")?;
    Ok(Args {
        mesh,
        runs,
        baseline,
    })
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

/// Every vertex moved by a tiny relative amount (what a fairing does to every `v` line).
fn moved(mesh: &TriMesh) -> TriMesh {
    let mut out = mesh.clone();
    for p in &mut out.positions {
        *p += Vec3::new(p.x, p.y, p.z) * 1e-7;
    }
    out
}

/// Median seconds of read, prepare and write of `path` through the library.
fn library_phases(path: &Path, runs: usize) -> Result<[f64; 3], Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("obj");
    let output = dir.path().join(format!("out.{ext}"));
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..runs {
        let t = Instant::now();
        let (document, _) = read_document(path, &ReadOptions::default())?;
        times[0].push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let job = FairJob::prepare(document.mesh.clone(), &FairSettings::default(), None)?;
        times[1].push(t.elapsed().as_secs_f64());
        let result = moved(job.mesh());
        drop(job);
        let t = Instant::now();
        document.write(&output, &result)?;
        times[2].push(t.elapsed().as_secs_f64());
    }
    Ok(times.map(median))
}

/// `phase_seconds` of one `fair MESH -o OUT --json --quiet` run of `binary`.
fn command_phases(binary: &Path, mesh: &Path, out: &Path) -> Result<Vec<f64>, String> {
    let output = Command::new(binary)
        .arg(mesh)
        .arg("-o")
        .arg(out)
        .args(["--json", "--quiet", "--overwrite"])
        .output()
        .map_err(|e| format!("{}: {e}", binary.display()))?;
    if !output.status.success() {
        return Err(format!(
            "{} failed: {}",
            binary.display(),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    let json: serde_json::Value =
        serde_json::from_slice(&output.stdout).map_err(|e| format!("bad --json: {e}"))?;
    PHASES
        .iter()
        .map(|k| {
            json["phase_seconds"][k]
                .as_f64()
                .ok_or(format!("no phase_seconds.{k}"))
        })
        .collect()
}

/// The `fair` binary built beside this example (target/release/fair).
fn this_fair() -> PathBuf {
    let exe = std::env::current_exe().expect("the example's own path");
    let release = exe.parent().and_then(Path::parent).expect("target/release");
    release.join("fair")
}

fn print_command_table(args: &Args, baseline: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("out.obj");
    let new_bin = this_fair();
    let (mut new, mut old) = (Vec::new(), Vec::new());
    for _ in 0..args.runs {
        old.push(command_phases(baseline, &args.mesh, &out)?);
        new.push(command_phases(&new_bin, &args.mesh, &out)?);
    }
    let med = |runs: &[Vec<f64>], k: usize| median(runs.iter().map(|r| r[k]).collect());
    println!(
        "\nwhole command `fair {} -o OUT --json --quiet`, {} alternating runs each, medians:\n",
        args.mesh.display(),
        args.runs
    );
    println!("| phase | baseline s | this build s | ratio |\n|---|---|---|---|");
    let (mut sum_old, mut sum_new) = (0.0, 0.0);
    for (k, name) in PHASES.iter().enumerate() {
        let (o, n) = (med(&old, k), med(&new, k));
        if OUTSIDE.contains(name) {
            sum_old += o;
            sum_new += n;
        }
        println!("| {name} | {o:.3} | {n:.3} | {:.2} |", n / o);
    }
    println!(
        "| outside the flow (read + prepare + write) | {sum_old:.3} | {sum_new:.3} | {:.2} |",
        sum_new / sum_old
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse_args()?;
    let (document, _) = read_document(&args.mesh, &ReadOptions::default())?;
    let ply = tempfile::Builder::new().suffix(".ply").tempfile()?;
    fair::io::write_mesh(ply.path(), &document.mesh)?;
    println!(
        "{}: {} vertices, {} faces; library phases, median of {}:\n",
        args.mesh.display(),
        document.mesh.num_vertices(),
        document.mesh.num_faces(),
        args.runs
    );
    drop(document);
    println!("| format | read s | prepare s | write s | sum s |\n|---|---|---|---|---|");
    for (name, path) in [("OBJ", args.mesh.as_path()), ("binary PLY", ply.path())] {
        let [r, p, w] = library_phases(path, args.runs)?;
        println!("| {name} | {r:.3} | {p:.3} | {w:.3} | {:.3} |", r + p + w);
    }
    if let Some(baseline) = &args.baseline {
        print_command_table(&args, baseline)?;
    }
    Ok(())
}
