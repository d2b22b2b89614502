//! Scale: the whole `fair` command on noisy icospheres of 164k, 655k (and 2.6M) vertices,
//! beside one classical implicit bi-Laplacian step by CHOLMOD on the same mesh, in the same
//! run.
//!
//!     cargo run --release --example scale_bench                   # levels 7 and 8
//!     cargo run --release --example scale_bench -- --levels 7,8,9 --runs 3
//!     cargo run --release --example scale_bench -- --flow          # also the bounded flow
//!
//! Each mesh is a unit icosphere with ±1 % radial noise (seed 1), written as OBJ. Every run
//! is a separate process, timed from start to exit (read to write), with its peak resident
//! set size (`wait4`); `fair`'s phases come from its `--json` (`phase_seconds`, `timings`).
//! The baseline is `../shared/peers/cholmod/classical_step.py` (CHOLMOD through
//! scikit-sparse: assembly, analysis, factorisation, solve of `M + τ·½SM⁻¹S` with
//! τ = (1.5ē)⁴, plus a numeric refactorisation), skipped with a note when scikit-sparse is
//! not installed. Runs alternate between the tools and the table shows medians, so a load
//! change on the shared machine hits both.
//!
//! Quality of the default run: the radial spread (standard deviation of |x|) after ÷
//! before, and the volume change.

use fair::io::{read_mesh, write_mesh};
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::TriMesh;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// One child process: wall seconds, peak RSS in MiB, stdout.
struct Measured {
    seconds: f64,
    peak_mib: f64,
    stdout: String,
}

/// Run `cmd` to its end and measure it; `None` (with the error printed) when it fails.
#[cfg(unix)]
fn measure(cmd: &mut Command) -> Option<Measured> {
    use std::io::Read;
    let start = Instant::now();
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .ok()?;
    let mut stdout = String::new();
    child.stdout.take()?.read_to_string(&mut stdout).ok()?;
    let mut stderr = String::new();
    child.stderr.take()?.read_to_string(&mut stderr).ok()?;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value; wait4 fills it for our own child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    // SAFETY: `pid` is our child, not yet reaped; the pointers are valid for the call.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    let seconds = start.elapsed().as_secs_f64();
    if r != pid || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        eprintln!("scale_bench: {cmd:?} failed:\n{stderr}");
        return None;
    }
    Some(Measured {
        seconds,
        peak_mib: usage.ru_maxrss as f64 / 1024.0,
        stdout,
    })
}

#[cfg(not(unix))]
fn measure(_cmd: &mut Command) -> Option<Measured> {
    eprintln!("scale_bench: measuring peak memory needs a Unix system");
    None
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// The `fair` binary beside this example (`target/release/examples/..`).
fn fair_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("the example's path");
    let dir = exe.parent().and_then(Path::parent).expect("target/release");
    dir.join(format!("fair{}", std::env::consts::EXE_SUFFIX))
}

fn radial_spread(mesh: &TriMesh) -> f64 {
    let r: Vec<f64> = mesh.positions.iter().map(|p| p.norm()).collect();
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt()
}

/// One `fair` run's figures.
struct FairRun {
    seconds: f64,
    peak_mib: f64,
    json: serde_json::Value,
}

fn run_fair(input: &Path, output: &Path, extra: &[&str]) -> Option<FairRun> {
    let mut cmd = Command::new(fair_binary());
    cmd.arg(input)
        .arg("-o")
        .arg(output)
        .args(["--overwrite", "--json", "-q"])
        .args(extra);
    let m = measure(&mut cmd)?;
    let json = serde_json::from_str(&m.stdout).ok()?;
    Some(FairRun {
        seconds: m.seconds,
        peak_mib: m.peak_mib,
        json,
    })
}

/// CHOLMOD's step and refactorisation seconds, and the process's wall time and peak.
struct CholmodRun {
    step: f64,
    refactor: f64,
    peak_mib: f64,
}

fn cholmod_available() -> Option<PathBuf> {
    let script = PathBuf::from("../shared/peers/cholmod/classical_step.py");
    let ok = Command::new("python3")
        .args(["-c", "import sksparse.cholmod, igl, trimesh"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    (ok && script.exists()).then_some(script)
}

fn run_cholmod(script: &Path, input: &Path) -> Option<CholmodRun> {
    let m = measure(Command::new("python3").arg(script).arg(input))?;
    let field = |key: &str| -> Option<f64> {
        let at = m.stdout.find(key)? + key.len();
        let rest = m.stdout[at..].trim_start();
        rest.split('s').next()?.trim().parse().ok()
    };
    Some(CholmodRun {
        step: field("step(assemble+factor+solve)")?,
        refactor: field("refactor")?,
        peak_mib: m.peak_mib,
    })
}

struct Args {
    levels: Vec<u32>,
    runs: usize,
    flow: bool,
}

fn parse_args() -> Args {
    let mut args = Args {
        levels: vec![7, 8],
        runs: 1,
        flow: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--levels" => {
                let v = it.next().expect("--levels 7,8,9");
                args.levels = v.split(',').map(|l| l.parse().expect("a level")).collect();
            }
            "--runs" => args.runs = it.next().and_then(|r| r.parse().ok()).expect("--runs N"),
            "--flow" => args.flow = true,
            other => panic!("unknown argument {other}"),
        }
    }
    args
}

fn phase(json: &serde_json::Value, key: &str) -> f64 {
    json["phase_seconds"][key].as_f64().unwrap_or(f64::NAN)
}

fn main() {
    let args = parse_args();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let cholmod = cholmod_available();
    if cholmod.is_none() {
        println!(
            "note: CHOLMOD baseline skipped (needs python3 with scikit-sparse, libigl, trimesh \
             and ../shared/peers/cholmod; see ../shared/peers/README.md)"
        );
    }
    println!(
        "| vertices | run | wall s (median of {}) | peak RSS MiB | read | prepare | energies | flow | write | monitor | factorisations | CHOLMOD step s | CHOLMOD refactor s | CHOLMOD peak MiB | fair ÷ CHOLMOD step | spread after/before | volume change |",
        args.runs
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for &level in &args.levels {
        let mut mesh = icosphere(level);
        add_noise(&mut mesh, 0.01, NoiseKind::Radial, 1);
        let input = dir.path().join(format!("ico{level}.obj"));
        write_mesh(&input, &mesh).expect("write the test mesh");
        let output = |k: usize| dir.path().join(format!("ico{level}-out{k}.obj"));
        let mut variants: Vec<(&str, Vec<&str>)> = vec![("default", vec![])];
        if args.flow {
            variants.push(("--smoothing-length 1.5", vec!["--smoothing-length", "1.5"]));
        }
        let (mut steps, mut refactors, mut chol_peak) = (vec![], vec![], 0.0f64);
        let mut fair_runs: Vec<Vec<FairRun>> = variants.iter().map(|_| Vec::new()).collect();
        for _ in 0..args.runs {
            for (k, (_, extra)) in variants.iter().enumerate() {
                if let Some(r) = run_fair(&input, &output(k), extra) {
                    fair_runs[k].push(r);
                }
            }
            if let Some(script) = &cholmod {
                if let Some(c) = run_cholmod(script, &input) {
                    steps.push(c.step);
                    refactors.push(c.refactor);
                    chol_peak = chol_peak.max(c.peak_mib);
                }
            }
        }
        let step = median(steps);
        let refactor = median(refactors);
        for (k, (name, _)) in variants.iter().enumerate() {
            let runs = &fair_runs[k];
            let Some(last) = runs.last() else { continue };
            let wall = median(runs.iter().map(|r| r.seconds).collect());
            let peak = runs.iter().map(|r| r.peak_mib).fold(0.0, f64::max);
            let j = &last.json;
            let quality = if k == 0 {
                let out = read_mesh(&output(k)).expect("read the output").mesh;
                format!(
                    "{:.3} | {:+.3} %",
                    radial_spread(&out) / radial_spread(&mesh),
                    100.0 * (out.signed_volume() / mesh.signed_volume() - 1.0)
                )
            } else {
                "– | –".into()
            };
            println!(
                "| {} | {name} | {wall:.2} | {peak:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {step:.2} | {refactor:.2} | {chol_peak:.0} | {:.2} | {quality} |",
                mesh.num_vertices(),
                phase(j, "read"),
                phase(j, "prepare"),
                phase(j, "energies"),
                phase(j, "flow"),
                phase(j, "write"),
                j["timings"]["monitor"].as_f64().unwrap_or(f64::NAN),
                j["numeric_factorizations"],
                wall / step,
            );
        }
    }
}
