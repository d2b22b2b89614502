//! Stopping a flow from outside: the library's [`Interrupt`] (checked between the phases
//! of a step; the flow returns its last accepted state), and the command line's signals
//! (Ctrl-C leaves no file, `--save-on-interrupt` writes the last accepted state) and
//! wall-clock limit (counted from the start of the command, held within a step).

use fair::energy::cotan_willmore::CotanWillmore;
use fair::flow::{
    minimize_lbfgs, Constraints, FlowObserver, FlowOptions, FlowReport, ImplicitFlow, Interrupt,
    LbfgsOptions, StepRecord, StopReason,
};
use fair::io::{read_mesh, write_mesh};
use fair::mesh::Topology;
use fair::scenes::{add_noise, icosphere, NoiseKind};
use fair::{TriMesh, Vec3};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn noisy_sphere(level: u32) -> TriMesh {
    let mut mesh = icosphere(level);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 7);
    mesh
}

/// Keeps every record and every state handed to `accepted_positions`, and requests the
/// interrupt after `stop_after` records.
struct Watcher {
    interrupt: Interrupt,
    stop_after: usize,
    records: Vec<StepRecord>,
    states: Vec<Vec<Vec3>>,
}

impl FlowObserver for Watcher {
    fn observe(&mut self, r: &StepRecord) -> ControlFlow<()> {
        self.records.push(*r);
        if self.records.len() > self.stop_after {
            self.interrupt.request();
        }
        ControlFlow::Continue(())
    }
    fn accepted_positions(&mut self, positions: &[Vec3]) {
        self.states.push(positions.to_vec());
    }
}

/// The implicit W_cot flow on a noisy L3 sphere, with the interrupt requested before the run
/// (`stop_after = None`) or after that many records.
fn interrupted_flow(stop_after: Option<usize>) -> (TriMesh, Vec<Vec3>, FlowReport, Watcher) {
    let mesh = noisy_sphere(3);
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let interrupt = Interrupt::new();
    if stop_after.is_none() {
        interrupt.request();
    }
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut x = mesh.positions.clone();
    let mut flow = ImplicitFlow::new(&mesh, &topology, &constraints, false).unwrap();
    let mut watcher = Watcher {
        interrupt: interrupt.clone(),
        stop_after: stop_after.unwrap_or(usize::MAX),
        records: vec![],
        states: vec![],
    };
    let edge = fair::mesh::measures::mean_edge_length(&mesh, &topology);
    let mut options = FlowOptions::for_scale(edge, 1.0);
    options.max_steps = 50;
    options.rel_tol = 0.0;
    options.interrupt = Some(interrupt);
    let report = flow
        .run(&mut x, &mut energy, &options, None, &mut watcher)
        .unwrap();
    (mesh, x, report, watcher)
}

#[test]
fn an_interrupt_before_the_run_returns_the_input_untouched() {
    let (mesh, x, report, watcher) = interrupted_flow(None);
    assert_eq!(report.stop_reason, StopReason::Interrupted);
    assert_eq!((report.steps, report.accepted_steps), (0, 0));
    assert_eq!(x, mesh.positions, "no step taken, no vertex moved");
    assert_eq!(watcher.states.len(), 1, "row 0's state is reported");

    let topology = Topology::build(&mesh);
    let mut energy = CotanWillmore::new(&mesh, &topology).unwrap();
    let mut y = mesh.positions.clone();
    let lbfgs = LbfgsOptions {
        interrupt: Some(watcher.interrupt.clone()),
        ..LbfgsOptions::default()
    };
    let report = minimize_lbfgs(
        &mut y,
        &mut energy,
        &Constraints::new(&mesh, &topology),
        &lbfgs,
        None,
        &mut fair::flow::NoObserver,
    )
    .unwrap();
    assert_eq!(report.stop_reason, StopReason::Interrupted);
    assert_eq!(y, mesh.positions);
}

#[test]
fn an_interrupt_mid_run_returns_the_last_accepted_state() {
    // Row 0 and three steps, then the request: the flow stops at its next check.
    let (_, x, report, watcher) = interrupted_flow(Some(3));
    assert_eq!(report.stop_reason, StopReason::Interrupted);
    assert_eq!(report.steps, 3, "no step after the request");
    assert!(report.accepted_steps >= 1);
    // One state per accepted step plus row 0, the last one being what the flow returned.
    assert_eq!(watcher.states.len(), report.accepted_steps + 1);
    assert_eq!(&x, watcher.states.last().unwrap());
    let last = watcher.records.iter().rev().find(|r| r.accepted).unwrap();
    assert_eq!(report.final_energy, last.energy);
    assert!(report.final_energy < report.initial_energy);
}

// ---- the command line ----

fn fair_bin() -> &'static str {
    env!("CARGO_BIN_EXE_fair")
}

/// A folder with a noisy level-6 sphere (40,962 vertices): its converging mixed-energy flow
/// takes far longer than the few seconds these tests wait.
fn long_run_dir() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.obj");
    write_mesh(&input, &noisy_sphere(6)).unwrap();
    (dir, input)
}

/// `fair IN -o OUT --energy ENERGY --converge --tol 0 --json EXTRA…`.
fn spawn_flow(input: &Path, output: &Path, energy: &str, extra: &[&str]) -> Child {
    Command::new(fair_bin())
        .arg(input)
        .arg("-o")
        .arg(output)
        .args(["--energy", energy, "--converge", "--tol", "0"])
        .args(["--steps", "100000", "--json"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn spawn_long_flow(input: &Path, output: &Path, extra: &[&str]) -> Child {
    spawn_flow(input, output, "mixed", extra)
}

#[cfg(unix)]
fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Files in `dir` other than the input (temporary files start with a dot).
fn outputs(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "in.obj")
        .collect();
    names.sort();
    names
}

fn cotan_energy(mesh: &TriMesh) -> f64 {
    let topology = Topology::build(mesh);
    CotanWillmore::new(mesh, &topology)
        .unwrap()
        .value(&mesh.positions)
}

#[cfg(unix)]
#[test]
fn ctrl_c_without_save_writes_nothing() {
    for signal_name in ["INT", "TERM"] {
        let (dir, input) = long_run_dir();
        let output = dir.path().join("out.obj");
        let log = dir.path().join("out.csv");
        let child = spawn_long_flow(&input, &output, &["--log", log.to_str().unwrap()]);
        std::thread::sleep(Duration::from_millis(1500));
        signal(&child, signal_name);
        let run = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(130), "SIG{signal_name}: {stderr}");
        assert!(stderr.contains("interrupted"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(
            outputs(dir.path()).is_empty(),
            "SIG{signal_name} left {:?}",
            outputs(dir.path())
        );
    }
}

#[cfg(unix)]
#[test]
fn save_on_interrupt_writes_the_last_accepted_state() {
    let (dir, input) = long_run_dir();
    let output = dir.path().join("out.obj");
    let (log, plot) = (dir.path().join("out.csv"), dir.path().join("out.svg"));
    let (log, plot) = (log.to_str().unwrap(), plot.to_str().unwrap());
    // W_cot here: the saved state's energy can then be recomputed exactly (the OBJ keeps
    // every coordinate's shortest round-trip decimal).
    let child = spawn_flow(
        &input,
        &output,
        "cotan",
        &["--save-on-interrupt", "--log", log, "--plot", plot],
    );
    std::thread::sleep(Duration::from_millis(3000));
    signal(&child, "INT");
    let run = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("wrote the last accepted state"), "{stderr}");
    assert_eq!(outputs(dir.path()), ["out.csv", "out.obj", "out.svg"]);

    let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["stop_reason"], "interrupted", "{json}");
    let input_mesh = read_mesh(&input).unwrap().mesh;
    let saved = read_mesh(&output).unwrap().mesh;
    assert_eq!(saved.faces, input_mesh.faces);
    assert!(saved
        .positions
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
    // The saved state is the last accepted one: its energy is the reported final energy,
    // not above the input's.
    let (e_in, e_out) = (
        json["initial_energy"].as_f64().unwrap(),
        json["final_energy"].as_f64().unwrap(),
    );
    assert!((cotan_energy(&input_mesh) - e_in).abs() <= 1e-12 * e_in);
    assert!(
        (cotan_energy(&saved) - e_out).abs() <= 1e-12 * e_out,
        "saved W_cot {} vs reported {e_out}",
        cotan_energy(&saved)
    );
    assert!(e_out <= e_in);
    let log = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    assert_eq!(
        log.lines().count(),
        json["steps"].as_u64().unwrap() as usize + 2,
        "header, row 0 and one row per step"
    );
}

#[cfg(unix)]
#[test]
fn a_second_signal_quits_at_once_and_leaves_no_temporary_file() {
    let (dir, input) = long_run_dir();
    let output = dir.path().join("out.obj");
    let child = spawn_long_flow(&input, &output, &["--save-on-interrupt"]);
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "INT");
    signal(&child, "INT");
    let run = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(130), "{stderr}");
    let left = outputs(dir.path());
    assert!(
        left.iter().all(|n| n == "out.obj"),
        "only a complete output may be left: {left:?}"
    );
    if !left.is_empty() {
        let saved = read_mesh(&output).unwrap().mesh;
        assert_eq!(saved.num_vertices(), 40_962);
    }
}

#[test]
fn the_time_limit_holds_within_a_step() {
    let (dir, input) = long_run_dir();
    let output = dir.path().join("out.obj");
    let limit = 1.0;
    let started = Instant::now();
    let run = spawn_long_flow(&input, &output, &["--time-limit", &limit.to_string()])
        .wait_with_output()
        .unwrap();
    let wall = started.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["stop_reason"], "time_limit", "{json}");
    // The limit counts from the start of the command and a phase still running ¼ s after
    // it is abandoned: what is left is start-up and writing 40k vertices (well under a
    // second), against a run of minutes without the limit.
    assert!(
        wall < limit + 0.25 + 2.0,
        "a {limit} s limit took {wall:.2} s of wall-clock time"
    );
    let saved = read_mesh(&output).unwrap().mesh;
    assert!(saved
        .positions
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite())));
    let abandoned = json["abandoned_mid_step"].as_bool().unwrap();
    assert_eq!(json["numeric_factorizations"].is_null(), abandoned);
    if let Some(e) = json["final_energy"].as_f64() {
        assert!(e <= json["initial_energy"].as_f64().unwrap());
    }
}

#[test]
fn time_limits_beyond_any_run_are_no_limit_and_bad_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.obj");
    write_mesh(&input, &noisy_sphere(2)).unwrap();
    let output = dir.path().join("out.obj");
    let run = |limit: &str| {
        Command::new(fair_bin())
            .arg(&input)
            .arg("-o")
            .arg(&output)
            .args(["--json", "--smoothing-length", "1.5", "--time-limit", limit])
            .output()
            .unwrap()
    };
    for huge in ["1e300", "1e19"] {
        let r = run(huge);
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
        assert_eq!(json["stop_reason"], "flow_time", "{json}");
    }
    std::fs::remove_file(&output).unwrap();
    for bad in ["0", "inf", "nan", "-1e-3"] {
        let r = run(bad);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "--time-limit {bad}: {stderr}");
        assert!(!output.exists());
    }
}

// ---- hole filling ----

/// An L5 sphere with 12 caps removed.
fn sphere_with_holes() -> TriMesh {
    let mut mesh = icosphere(5);
    let removed = fair::scenes::remove_caps(&mut mesh, 12, 0.25, 3);
    assert_eq!(removed, 12);
    mesh
}

fn boundary_loops(mesh: &TriMesh) -> usize {
    Topology::build(mesh).boundary_loops(mesh).len()
}

#[test]
fn a_stopped_fill_leaves_the_remaining_holes_open_and_says_why() {
    use fair::holes::{fill_holes, FillOptions};
    let input = sphere_with_holes();
    let holes = boundary_loops(&input);
    assert_eq!(holes, 12);

    // Interrupted before the first hole: nothing filled, nothing moved.
    let interrupt = Interrupt::new();
    interrupt.request();
    let mut mesh = input.clone();
    let options = FillOptions {
        interrupt: Some(interrupt),
        ..FillOptions::default()
    };
    let report = fill_holes(&mut mesh, &options).unwrap();
    assert_eq!(report.stop_reason, Some(StopReason::Interrupted));
    assert_eq!((report.holes_found, report.holes_filled), (12, 0));
    assert!(report
        .holes
        .iter()
        .all(|h| h.stopped == Some(StopReason::Interrupted) && h.status.name() == "skipped"));
    assert_eq!(mesh, input);

    // A zero time limit: the same, as a time limit.
    let mut mesh = input.clone();
    let options = FillOptions {
        time_limit: Some(Duration::ZERO),
        ..FillOptions::default()
    };
    let report = fill_holes(&mut mesh, &options).unwrap();
    assert_eq!(report.stop_reason, Some(StopReason::TimeLimit));
    assert_eq!(report.holes_filled, 0);
    assert_eq!(mesh, input);

    // No limit: every hole filled, no stop reported.
    let mut mesh = input.clone();
    let report = fill_holes(&mut mesh, &FillOptions::default()).unwrap();
    assert_eq!(report.stop_reason, None);
    assert_eq!(report.holes_filled, 12);
    assert!(report.holes.iter().all(|h| h.stopped.is_none()));
    assert_eq!(boundary_loops(&mesh), 0);
}

#[test]
fn fill_holes_honours_the_time_limit_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.obj");
    write_mesh(&input, &sphere_with_holes()).unwrap();
    let output = dir.path().join("out.obj");
    // The smallest positive limit: it has passed before the first hole starts.
    let run = Command::new(fair_bin())
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .args(["--fill-holes", "--json", "--time-limit", "1e-9"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("left open"), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["stop_reason"], "time_limit", "{json}");
    assert_eq!(json["holes_filled"], 0);
    assert!(json["holes"]
        .as_array()
        .unwrap()
        .iter()
        .all(|h| h["stopped"] == "time_limit"));
    let written = read_mesh(&output).unwrap().mesh;
    assert_eq!(boundary_loops(&written), 12);
}
