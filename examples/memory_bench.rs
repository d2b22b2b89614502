//! Memory of the flow and the hole filling on about 160k vertices: a counting global
//! allocator read by a [`FlowObserver`] at every step.
//!
//!     cargo run --release --example memory_bench [-- --quick]
//!
//! Scenes (`--quick` or `FAIR_MEMORY_QUICK=1`: level 6, 40,962 vertices, instead of 7):
//!
//! * **default**: the library's default fairing (`fair::flow::fair`: W_cot flow energy, the
//!   consistent `W_h` (hp, α = 1/2) monitored at every accepted step, bounded fairing) on an
//!   icosphere of level 7 (163,842 vertices) with ±1% radial noise;
//! * **mixed**: the `mixed` energy `W_cot + W_h` (W_h at α = ½, as the CLI's `--energy
//!   mixed`) with the same monitor, at most 4 steps;
//! * **fill**: [`fill_holes`] with the defaults on the level-7 icosphere with 8 caps removed.
//!
//! Per step (between two observer calls; row 0 also holds the setup inside
//! `fair::flow::fair`: the symbolic factorisation, the initial energy and monitor): bytes
//! allocated, number of allocations, the largest single allocation, the number of
//! allocations of at least `8·n` bytes (one `f64` per vertex) and the peak of live heap
//! bytes, also as a ratio to the mesh's own size (positions + faces). A reallocation counts
//! as an allocation of its new size. At the end: each run's peak, the process's peak RSS
//! (VmHWM) and the reference O(n·k) sizes (the cotan matrix S, the step matrix and its
//! Cholesky factor, and what the hat operator would take if it were stored).

use fair::energy::cotan_willmore::CotanWillmore;
use fair::energy::willmore::WillmoreOptions;
use fair::flow::consistent_energy::{flow_energy, mixed_hat_options, FlowEnergyKind};
use fair::flow::{
    fair as run_fairing, ConsistentMonitor, Constraints, FairingOptions, FlowObserver,
    ImplicitFlow, MonitorEnergy, StepRecord,
};
use fair::holes::{fill_holes, FillOptions};
use fair::mesh::Topology;
use fair::operators::laplacian::LaplacianKind;
use fair::operators::RadiusRule;
use fair::scenes::{add_noise, icosphere, remove_caps, NoiseKind};
use fair::TriMesh;
use std::ops::ControlFlow;
use std::sync::atomic::Ordering::Relaxed;
use std::time::Instant;

#[path = "../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::*;

/// The counters of one window (since the previous [`Window::take`]).
#[derive(Clone, Copy, Debug, Default)]
struct Window {
    bytes: usize,
    count: usize,
    largest: usize,
    large: usize,
    peak: usize,
}

/// Reads and restarts the per-window counters.
struct Meter {
    total: usize,
    count: usize,
}

impl Meter {
    fn start(threshold: usize) -> Self {
        THRESHOLD.store(threshold, Relaxed);
        let m = Meter {
            total: TOTAL.load(Relaxed),
            count: COUNT.load(Relaxed),
        };
        LARGEST.store(0, Relaxed);
        LARGE.store(0, Relaxed);
        WINDOW_PEAK.store(CURRENT.load(Relaxed), Relaxed);
        m
    }

    fn take(&mut self) -> Window {
        let (total, count) = (TOTAL.load(Relaxed), COUNT.load(Relaxed));
        let w = Window {
            bytes: total - self.total,
            count: count - self.count,
            largest: LARGEST.swap(0, Relaxed),
            large: LARGE.swap(0, Relaxed),
            peak: WINDOW_PEAK.swap(CURRENT.load(Relaxed), Relaxed),
        };
        self.total = total;
        self.count = count;
        w
    }
}

fn mib(b: usize) -> String {
    format!("{:.1} MiB", b as f64 / (1024.0 * 1024.0))
}

/// The process's peak resident set (VmHWM) in bytes, 0 where /proc is unavailable.
fn peak_rss() -> usize {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<usize>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

fn mesh_bytes(mesh: &TriMesh) -> usize {
    mesh.num_vertices() * std::mem::size_of::<fair::Vec3>()
        + mesh.num_faces() * std::mem::size_of::<[usize; 3]>()
}

struct StepRow {
    record: StepRecord,
    window: Window,
}

struct Run {
    name: String,
    rows: Vec<StepRow>,
    /// Live heap bytes before the run and the peak during it.
    before: usize,
    peak: usize,
    seconds: f64,
}

/// One fairing with the observer reading the allocator after every record.
/// `rebuild_monitor`: monitor through [`ConsistentMonitor::evaluate`], which builds the
/// operator afresh at every step (what the monitor did before it kept an evaluator), for a
/// before/after comparison in one run.
fn fairing_run(
    name: &str,
    mesh: &TriMesh,
    kind: FlowEnergyKind,
    max_steps: usize,
    rebuild_monitor: bool,
) -> fair::Result<Run> {
    let mut mesh = mesh.clone();
    let n = mesh.num_vertices();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    // The window of row 0 starts here: it holds the energy's and the monitor's
    // construction, then everything `fair` does before its first record.
    let before = CURRENT.load(Relaxed);
    PEAK.store(before, Relaxed);
    let t = Instant::now();
    let mut meter = Meter::start(8 * n);
    let hat = match kind {
        FlowEnergyKind::Mixed => mixed_hat_options(LaplacianKind::Hp),
        _ => WillmoreOptions::new(LaplacianKind::Hp),
    };
    let mut energy = flow_energy(&mesh, &topology, kind, &hat)?;
    let mut monitor = ConsistentMonitor::new(&mesh, WillmoreOptions::new(LaplacianKind::Hp))?;
    let options = FairingOptions {
        max_steps,
        ..FairingOptions::default()
    };
    let mut rows = Vec::with_capacity(max_steps + 2);
    let mut observer = |r: &StepRecord| {
        let window = meter.take();
        rows.push(StepRow { record: *r, window });
        ControlFlow::Continue(())
    };
    let observer: &mut dyn FlowObserver = &mut observer;
    let mut rebuilding;
    let monitor: &mut dyn MonitorEnergy = if rebuild_monitor {
        rebuilding = |x: &[fair::Vec3]| monitor.evaluate(x).map_or(f64::NAN, |w| w.energy);
        &mut rebuilding
    } else {
        &mut monitor
    };
    run_fairing(
        &mut mesh,
        &topology,
        &constraints,
        &mut energy,
        &options,
        Some(monitor),
        observer,
    )?;
    let seconds = t.elapsed().as_secs_f64();
    Ok(Run {
        name: name.into(),
        rows,
        before,
        peak: PEAK.load(Relaxed),
        seconds,
    })
}

fn print_run(run: &Run, n: usize, mesh_b: usize) {
    println!(
        "#### {} ({n} vertices, mesh {}; {:.1} s)",
        run.name,
        mib(mesh_b),
        run.seconds
    );
    println!();
    println!("| step | kind | accepted | allocated | allocations | largest | ≥ 8·n B | peak live (÷ mesh) |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &run.rows {
        let w = r.window;
        println!(
            "| {} | {:?} | {} | {} ({:.2}× mesh) | {} | {} | {} | {} ({:.1}×) |",
            r.record.step,
            r.record.kind,
            r.record.accepted,
            mib(w.bytes),
            w.bytes as f64 / mesh_b as f64,
            w.count,
            mib(w.largest),
            w.large,
            mib(w.peak),
            w.peak as f64 / mesh_b as f64
        );
    }
    println!();
}

fn main() -> fair::Result<()> {
    let quick = std::env::args().any(|a| a == "--quick")
        || std::env::var("FAIR_MEMORY_QUICK").is_ok_and(|v| v == "1");
    if let Some(t) = std::env::var("FAIR_MEMORY_TRACE")
        .ok()
        .and_then(|t| t.parse().ok())
    {
        TRACE.store(t, Relaxed);
    }
    let level = if quick { 6 } else { 7 };
    let mut noisy = icosphere(level);
    add_noise(&mut noisy, 0.01, NoiseKind::Radial, 1);
    let n = noisy.num_vertices();
    let mesh_b = mesh_bytes(&noisy);
    println!(
        "memory_bench: icosphere level {level}, {n} vertices, {} faces, {} rayon threads",
        noisy.num_faces(),
        rayon::current_num_threads()
    );
    println!();

    // Reference O(n·k) sizes (outside any measured window).
    let topology = Topology::build(&noisy);
    let constraints = Constraints::new(&noisy, &topology);
    let mut flow = ImplicitFlow::new(&noisy, &topology, &constraints, false)?;
    let a_nnz = flow.matrix_nnz();
    // The first supernodal factorisation on a thread makes faer's gemm (private-gemm-x86)
    // allocate a thread-local packing buffer of twice the L3 size the CPU reports, kept for
    // the thread's life. Take it here, outside the measured windows, and report it.
    let mut out = noisy.positions.clone();
    let live = CURRENT.load(Relaxed);
    flow.linear_step(&noisy.positions, 1e-12, &mut out)?;
    // The factor exists once a step has needed it; what stays live after the solver and
    // its factor are dropped is the gemm buffer.
    let l_nnz = flow.factor_nnz();
    drop((flow, out));
    let gemm_buffer = CURRENT.load(Relaxed).saturating_sub(live);
    let s_nnz = fair::operators::cotan::cotan_stiffness(&noisy).matrix.nnz();
    let mut hat_neighbours = Vec::new();
    for (label, options) in [
        (
            "hp α=1/2 (the monitor's and the mixed energy's default)",
            mixed_hat_options(LaplacianKind::Hp),
        ),
        (
            "hp α=1/3 (`--radius-exponent 0.333`)",
            WillmoreOptions::new(LaplacianKind::Hp)
                .with_radius(RadiusRule::with_exponent(1.0 / 3.0)),
        ),
    ] {
        let mut e =
            fair::energy::willmore_gradient::ConsistentWillmore::from_options(&noisy, &options)?;
        e.value(&noisy.positions);
        hat_neighbours.push((label, e.last_evaluation().mean_neighbours));
    }
    let _ = CotanWillmore::new(&noisy, &topology)?;

    let default = fairing_run(
        "default fairing (W_cot, W_h monitor)",
        &noisy,
        FlowEnergyKind::Cotan,
        FairingOptions::default().max_steps,
        false,
    )?;
    print_run(&default, n, mesh_b);
    let rebuilt = fairing_run(
        "default fairing, monitor rebuilt per step (evaluate(): the previous path)",
        &noisy,
        FlowEnergyKind::Cotan,
        FairingOptions::default().max_steps,
        true,
    )?;
    print_run(&rebuilt, n, mesh_b);
    let mixed = fairing_run(
        "mixed energy (W_cot + W_h), 4 steps",
        &noisy,
        FlowEnergyKind::Mixed,
        4,
        false,
    )?;
    print_run(&mixed, n, mesh_b);

    // Hole filling.
    let mut holed = icosphere(level);
    let holes = remove_caps(&mut holed, 8, 0.15, 7);
    let fill_n = holed.num_vertices();
    let fill_b = mesh_bytes(&holed);
    let before = CURRENT.load(Relaxed);
    PEAK.store(before, Relaxed);
    let mut meter = Meter::start(8 * fill_n);
    let t = Instant::now();
    let report = fill_holes(&mut holed, &FillOptions::default())?;
    let fill_seconds = t.elapsed().as_secs_f64();
    let fw = meter.take();
    let fill_peak = PEAK.load(Relaxed);
    let new_vertices: usize = report.holes.iter().map(|h| h.new_vertices).sum();
    println!(
        "#### fill_holes ({fill_n} vertices, {holes} holes, {} filled, {new_vertices} new vertices, mesh {}; {fill_seconds:.1} s)",
        report.holes_filled,
        mib(fill_b)
    );
    println!();
    println!("| allocated | allocations | largest | ≥ 8·n B | peak live (÷ mesh) |");
    println!("|---|---|---|---|---|");
    println!(
        "| {} ({:.2}× mesh) | {} | {} | {} | {} ({:.1}×) |",
        mib(fw.bytes),
        fw.bytes as f64 / fill_b as f64,
        fw.count,
        mib(fw.largest),
        fw.large,
        mib(fw.peak),
        fw.peak as f64 / fill_b as f64
    );
    println!();

    println!("#### Summary");
    println!();
    println!(
        "Peak heap: the process's live heap bytes at their highest during the run; \"− gemm\": without faer's gemm packing buffer ({}, taken before the runs); \"run's own\": the peak minus the heap live when the run started (the input meshes and the previous runs' leftovers). Per step: steps ≥ 1.",
        mib(gemm_buffer)
    );
    println!();
    println!("| run | vertices | mesh bytes | peak heap | peak heap − gemm (÷ mesh) | run's own peak (÷ mesh) | max allocated per step (÷ mesh) | max allocations ≥ 8·n B per step |");
    println!("|---|---|---|---|---|---|---|---|");
    let row = |name: &str,
               n: usize,
               mesh_b: usize,
               before: usize,
               peak: usize,
               step: Option<(usize, usize)>| {
        let ratio = |b: usize| b as f64 / mesh_b as f64;
        let (bytes, large) = match step {
            Some((b, l)) => (format!("{} ({:.2}×)", mib(b), ratio(b)), l.to_string()),
            None => ("–".into(), "–".into()),
        };
        // A run on another thread than the one holding the gemm buffer can peak below it.
        let without_gemm = match peak.checked_sub(gemm_buffer) {
            Some(b) => format!("{} ({:.1}×)", mib(b), ratio(b)),
            None => "–".into(),
        };
        println!(
            "| {name} | {n} | {} | {} | {without_gemm} | {} ({:.1}×) | {bytes} | {large} |",
            mib(mesh_b),
            mib(peak),
            mib(peak - before),
            ratio(peak - before),
        );
    };
    for run in [&default, &rebuilt, &mixed] {
        let steps = || run.rows.iter().filter(|r| r.record.step > 0);
        let max_bytes = steps().map(|r| r.window.bytes).max().unwrap_or(0);
        let max_large = steps().map(|r| r.window.large).max().unwrap_or(0);
        row(
            &run.name,
            n,
            mesh_b,
            run.before,
            run.peak,
            Some((max_bytes, max_large)),
        );
    }
    row("fill_holes", fill_n, fill_b, before, fill_peak, None);
    println!();
    let rss = peak_rss();
    println!(
        "Process peak RSS (VmHWM): {} ({:.1}× the {n}-vertex mesh).",
        mib(rss),
        rss as f64 / mesh_b as f64
    );
    println!();
    println!(
        "faer's gemm packing buffer: {} per thread that runs a supernodal factorisation, kept for the thread's life (twice the L3 size the CPU reports; virtual, RSS grows only by what is touched).",
        mib(gemm_buffer)
    );
    println!();
    println!("Reference O(n·k) sizes (index + value per entry):");
    println!();
    println!(
        "* cotan matrix S: {s_nnz} entries, {} ({:.1}× mesh)",
        mib(16 * s_nnz),
        16.0 * s_nnz as f64 / mesh_b as f64
    );
    println!(
        "* step matrix M + τB (upper): {a_nnz} entries, {} ({:.1}× mesh)",
        mib(16 * a_nnz),
        16.0 * a_nnz as f64 / mesh_b as f64
    );
    println!(
        "* Cholesky factor L: {l_nnz} entries, {} of values ({:.1}× mesh)",
        mib(8 * l_nnz),
        8.0 * l_nnz as f64 / mesh_b as f64
    );
    for (label, k) in hat_neighbours {
        let bytes = 16.0 * k * n as f64;
        println!(
            "* hat operator Φ if stored, {label}: {k:.0} neighbours per row, {} ({:.0}× mesh; never formed)",
            mib(bytes as usize),
            bytes / mesh_b as f64
        );
    }
    Ok(())
}
