//! Real-mesh fairing benchmark (issue 15): seeded noise on the closed real meshes of
//! `../shared/meshes`, then the distance of each method's result to the clean surface.
//!
//! ```text
//! cargo run --release --example denoise_real [-- --meshes spot,fandisk] [--cases clean,n0.3]
//!     [--workdir DIR]   # keep the noisy meshes (caseI.f64/u32), the clean ones (cleanI.*)
//!                       # and MeshLab's results (caseI.SMOOTHER.f64) in DIR
//! ```
//!
//! Cases: the clean mesh, uniform noise of ±0.3, ±0.5 and ±1.0 mean edge lengths ē along
//! the vertex normals, and Gaussian noise (σ = 0.3 ē along the normal and σ = 0.3 ē in the
//! tangent plane). Methods, on the same noisy mesh in the same run: `fair`'s default
//! (the denoiser of `fair IN -o OUT`), the classical implicit bi-Laplacian step
//! `(M + τ·½SM⁻¹S) x = M x₀` with τ = (1.5 ē)⁴ (the first step of the previous default), and
//! MeshLab's Taubin (10, 30, 100 steps) and HC Laplacian through pymeshlab
//! (`examples/peers/meshlab_smoothers.py`; skipped with a note when pymeshlab is missing,
//! `PYTHON` picks the interpreter). Distances are exact point–triangle distances to the
//! clean mesh, in ē; times are the smoothing alone (no I/O).

use fair::denoise::{denoise_mesh, DenoiseOptions};
use fair::flow::{Constraints, ImplicitFlow};
use fair::mesh::distance::PointToMesh;
use fair::mesh::measures::mean_edge_length;
use fair::mesh::Topology;
use fair::scenes::{add_noise as noise_along, NoiseKind};
use fair::{TriMesh, Vec3};
use std::path::{Path, PathBuf};
use std::time::Instant;

const MESHES: [&str; 6] = [
    "spot",
    "armadillo",
    "fertility",
    "rocker-arm",
    "bob_tri",
    "fandisk",
];
const CASES: [&str; 5] = ["clean", "n0.3", "n0.5", "n1.0", "g0.3"];
const SEED: u64 = 15;

/// One method's result on one case.
#[derive(Clone, Debug)]
struct Outcome {
    method: String,
    rms: f64,
    max: f64,
    volume_change: f64,
    seconds: f64,
}

struct Args {
    meshes: Vec<String>,
    cases: Vec<String>,
    folder: PathBuf,
    /// Keep the noisy meshes and MeshLab's results here instead of a temporary folder.
    workdir: Option<PathBuf>,
}

fn parse_args() -> Args {
    let mut args = Args {
        meshes: MESHES.iter().map(|s| s.to_string()).collect(),
        cases: CASES.iter().map(|s| s.to_string()).collect(),
        folder: std::env::var_os("FAIR_TEST_MESHES")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("../shared/meshes")),
        workdir: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let list = |v: Option<String>| -> Vec<String> {
            v.unwrap_or_default()
                .split(',')
                .map(str::to_string)
                .collect()
        };
        match a.as_str() {
            "--meshes" => args.meshes = list(it.next()),
            "--cases" => args.cases = list(it.next()),
            "--folder" => args.folder = PathBuf::from(it.next().unwrap_or_default()),
            "--workdir" => args.workdir = it.next().map(PathBuf::from),
            other => panic!("unknown argument {other}"),
        }
    }
    args
}

/// A seed per mesh and case (FNV-1a of the names), the same whichever cases are run.
fn seed_of(mesh: &str, case: &str) -> u64 {
    format!("{mesh}/{case}")
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325 ^ SEED, |h, b| {
            (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
        })
}

/// The noisy copy of `mesh` for `case` (`n0.3`: uniform ±0.3 ē along the normals,
/// `g0.3`: Gaussian, see [`NoiseKind::Gaussian`], `clean`: none).
fn add_noise(mesh: &TriMesh, case: &str, seed: u64) -> TriMesh {
    let mut out = mesh.clone();
    let (kind, amplitude) = case.split_at(1);
    let a: f64 = amplitude.parse().unwrap_or(0.0);
    match kind {
        "n" => noise_along(&mut out, a, NoiseKind::Normal, seed),
        "g" => noise_along(&mut out, a, NoiseKind::Gaussian, seed),
        _ => {}
    }
    out
}

fn measure(
    surface: &PointToMesh,
    clean: &TriMesh,
    edge: f64,
    method: &str,
    result: &[Vec3],
    seconds: f64,
) -> Outcome {
    let d = surface.distances(result);
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt() / edge;
    let max = d.iter().copied().fold(0.0, f64::max) / edge;
    let moved = TriMesh::new(result.to_vec(), clean.faces.clone());
    Outcome {
        method: method.to_string(),
        rms,
        max,
        volume_change: moved.signed_volume() / clean.signed_volume() - 1.0,
        seconds,
    }
}

/// `FAIR_DENOISE=key=value,…` overrides the schedule (keys: iterations, guide, normal,
/// sigma_r, vertex, filter = bilateral | guided,
/// update = faces | edges, noise = the gauge) to compare settings.
fn options_from_env() -> DenoiseOptions {
    let mut o = DenoiseOptions::default();
    for kv in std::env::var("FAIR_DENOISE").unwrap_or_default().split(',') {
        let Some((k, v)) = kv.split_once('=') else {
            continue;
        };
        match k {
            "iterations" => o.iterations = v.parse().ok(),
            "guide" => o.guide_passes = v.parse().ok(),
            "normal" => o.normal_passes = v.parse().ok(),
            "sigma_r" => o.sigma_r = v.parse().ok(),
            "vertex" => o.vertex_passes = v.parse().ok(),
            "filter" => o.normal_filter = v.parse().ok(),
            "update" => o.vertex_update = v.parse().ok(),
            "noise" => o.noise = v.parse().ok(),
            _ => panic!("unknown FAIR_DENOISE key {k}"),
        }
    }
    o
}

fn run_fair(noisy: &TriMesh) -> (Vec<Vec3>, f64, String) {
    let mut m = noisy.clone();
    let t = Instant::now();
    let (report, plan) = denoise_mesh(&mut m, &options_from_env()).expect("denoise");
    let s = t.elapsed().as_secs_f64();
    let note = format!(
        "gauge {:.3}, flatness {:.3}, creases {:.3}, {} it, guide {}, {} {:?} × σr {:.2}, {} vertex passes ({:?}), {} accepted",
        plan.noise_gauge,
        plan.guide_flatness,
        plan.guide_crease_fraction,
        plan.iterations,
        plan.guide_passes,
        plan.normal_passes,
        plan.normal_filter,
        plan.sigma_r,
        plan.vertex_passes,
        plan.vertex_update,
        report.accepted_steps
    );
    (m.positions, s, note)
}

fn run_classical(noisy: &TriMesh, edge: f64) -> (Vec<Vec3>, f64) {
    let t = Instant::now();
    let topology = Topology::build(noisy);
    let constraints = Constraints::new(noisy, &topology);
    let mut flow = ImplicitFlow::new(noisy, &topology, &constraints, false).expect("flow");
    let mut out = noisy.positions.clone();
    flow.linear_step(&noisy.positions, (1.5 * edge).powi(4), &mut out)
        .expect("linear step");
    (out, t.elapsed().as_secs_f64())
}

/// A noisy mesh handed to the MeshLab script: `PREFIX.f64` and `PREFIX.u32`.
struct Job {
    prefix: PathBuf,
}

/// One MeshLab smoother's result on one job.
struct PeerResult {
    smoother: String,
    positions: Vec<Vec3>,
    seconds: f64,
}

fn write_raw(path: &Path, mesh: &TriMesh) {
    let v: Vec<u8> = mesh
        .positions
        .iter()
        .flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes()))
        .collect();
    std::fs::write(path.with_extension("f64"), v).expect("write vertices");
    let f: Vec<u8> = mesh
        .faces
        .iter()
        .flat_map(|f| f.iter().flat_map(|&i| (i as u32).to_le_bytes()))
        .collect();
    std::fs::write(path.with_extension("u32"), f).expect("write faces");
}

fn read_raw(path: &Path) -> Option<Vec<Vec3>> {
    let bytes = std::fs::read(path).ok()?;
    let c: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    Some(
        c.chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect(),
    )
}

/// Run MeshLab's smoothers on every job; `None` (with a note) when pymeshlab is missing.
fn run_meshlab(dir: &Path, jobs: &[Job]) -> Option<Vec<Vec<PeerResult>>> {
    let list: Vec<serde_json::Value> = jobs
        .iter()
        .map(|j| {
            serde_json::json!({
                "vertices": j.prefix.with_extension("f64"),
                "faces": j.prefix.with_extension("u32"),
                "out": j.prefix,
            })
        })
        .collect();
    let jobs_file = dir.join("jobs.json");
    std::fs::write(&jobs_file, serde_json::to_vec(&list).ok()?).ok()?;
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/peers/meshlab_smoothers.py");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(&jobs_file)
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!(
            "note: MeshLab skipped: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return None;
    }
    let mut results: Vec<Vec<PeerResult>> = (0..jobs.len()).map(|_| Vec::new()).collect();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: serde_json::Value = serde_json::from_str(line).ok()?;
        let i = v["job"].as_u64()? as usize;
        let name = v["smoother"].as_str()?.to_string();
        let secs = v["seconds"].as_f64()?;
        let file = PathBuf::from(format!("{}.{name}.f64", jobs[i].prefix.display()));
        results[i].push(PeerResult {
            smoother: name,
            positions: read_raw(&file)?,
            seconds: secs,
        });
    }
    Some(results)
}

fn main() {
    let args = parse_args();
    let temporary = tempfile::tempdir().expect("temporary folder");
    let dir = args.workdir.as_deref().unwrap_or(temporary.path());
    std::fs::create_dir_all(dir).expect("work folder");
    let mut cases: Vec<(String, String, TriMesh, TriMesh, f64)> = Vec::new();
    for name in &args.meshes {
        let path = args.folder.join(format!("{name}.obj"));
        let Ok(read) = fair::io::read_mesh(&path) else {
            eprintln!("note: {} not readable; skipped", path.display());
            continue;
        };
        let clean = read.mesh;
        let edge = mean_edge_length(&clean, &Topology::build(&clean));
        for case in &args.cases {
            let noisy = add_noise(&clean, case, seed_of(name, case));
            cases.push((name.clone(), case.clone(), clean.clone(), noisy, edge));
        }
    }
    let jobs: Vec<Job> = cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let prefix = dir.join(format!("case{i}"));
            write_raw(&prefix, &c.3);
            write_raw(&dir.join(format!("clean{i}")), &c.2);
            Job { prefix }
        })
        .collect();
    let meshlab = run_meshlab(dir, &jobs);
    println!("| mesh | case | noisy RMS | fair RMS / max / time | best MeshLab RMS / max / time | classical RMS / max / time | fair ÷ best RMS | volume noisy / fair / MeshLab | fair setup |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (i, (name, case, clean, noisy, edge)) in cases.iter().enumerate() {
        let surface = PointToMesh::new(&clean.positions, &clean.faces);
        let noisy_o = measure(&surface, clean, *edge, "noisy", &noisy.positions, 0.0);
        let (xf, tf, note) = run_fair(noisy);
        let fair_o = measure(&surface, clean, *edge, "fair", &xf, tf);
        let (xc, tc) = run_classical(noisy, *edge);
        let classical = measure(&surface, clean, *edge, "classical", &xc, tc);
        let best = meshlab.as_ref().and_then(|m| {
            m[i].iter()
                .map(|r| measure(&surface, clean, *edge, &r.smoother, &r.positions, r.seconds))
                .min_by(|a, b| a.rms.total_cmp(&b.rms))
        });
        let cell = |o: &Outcome| format!("{:.3} / {:.2} / {:.3} s", o.rms, o.max, o.seconds);
        let best_cell = best
            .as_ref()
            .map(|b| format!("{} {}", b.method, cell(b)))
            .unwrap_or_else(|| "–".into());
        let ratio = best
            .as_ref()
            .map(|b| format!("{:.2}", fair_o.rms / b.rms))
            .unwrap_or_else(|| "–".into());
        let best_volume = best
            .as_ref()
            .map(|b| format!("{:+.2}%", 100.0 * b.volume_change))
            .unwrap_or_else(|| "–".into());
        println!(
            "| {name} | {case} | {:.3} | {} | {best_cell} | {} | {ratio} | {:+.2}% / {:+.2}% / {best_volume} | {note} |",
            noisy_o.rms,
            cell(&fair_o),
            cell(&classical),
            100.0 * noisy_o.volume_change,
            100.0 * fair_o.volume_change,
        );
    }
}
