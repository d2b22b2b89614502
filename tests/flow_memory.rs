//! Memory of the flow: after the first step, no step allocates a per-vertex buffer.
//!
//! A counting global allocator (this test binary's own) is read by the flow's observer at
//! every record. Everything a step needs is owned and reused across steps and line-search
//! trials: S, M and the values of `M + τB` (`BendingSystem`), the Cholesky factor and its
//! scratch (`SparseCholesky`), the flow's vectors, W_cot's and W_h's per-face and per-slot
//! buffers, W_h's grid (rebuilt in place), kernel sums and boundary flags, and the
//! monitor's W_h evaluator. The first step may still size buffers (W_h's adjoint columns
//! on the first gradient, the factor's first numeric pass: faer's gemm takes a
//! thread-local packing buffer then), so steps from the second on are checked:
//!
//! * allocations of at least `8·n` bytes (one `f64` per vertex, far below any O(n·k)
//!   buffer): **none** — the fixed code allocates each O(n·k) buffer zero times per step,
//!   stronger than "at most once";
//! * bytes allocated per step: below `8·n`, i.e. less than one per-vertex column in total
//!   (what remains is rayon's per-job scratch for the query runs, 64 entries of 16 bytes
//!   per job). Before the monitor kept its evaluator a step allocated about 9× the mesh's
//!   own size (the cotan matrix, the hats' grid, kernel sums, normals) in ~26 allocations
//!   of at least `8·n` bytes, and each W_h evaluation rebuilt its grid and sums.
//!
//! Both bounds are far below 1.5× the step matrix (`16·nnz` bytes), the O(n·k) reference
//! of the issue; that figure is checked too, and printed.

use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::energy::willmore_gradient::{ConsistentWillmore, RadiusMode};
use fair::flow::consistent_energy::{flow_energy, mixed_hat_options, FlowEnergyKind};
use fair::flow::{
    fair as run_fairing, ConsistentMonitor, Constraints, Extent, FairingOptions, ImplicitFlow,
    MonitorEnergy, StepRecord,
};
use fair::mesh::Topology;
use fair::operators::grid::PointGrid;
use fair::operators::laplacian::LaplacianKind;
use fair::scenes::{add_noise, icosphere, sphere_without_cap, NoiseKind};
use fair::{TriMesh, Vec3};
use std::ops::ControlFlow;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::Mutex;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{LARGE, LARGEST, THRESHOLD, TOTAL};

/// The counters are global: the tests of this binary run one at a time (each holds the
/// lock throughout, so no other test allocates inside a measured window).
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Bytes, allocations of at least the threshold, and the largest allocation, per record.
#[derive(Clone, Copy, Debug)]
struct StepAlloc {
    step: usize,
    accepted: bool,
    bytes: usize,
    large: usize,
    largest: usize,
}

fn noisy_sphere(level: u32) -> TriMesh {
    let mut mesh = icosphere(level);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 11);
    mesh
}

/// Run the flow of `kind` (W_h with `hat`) with the consistent monitor of `monitor_kind`,
/// to convergence for at most `max_steps`, and return the allocations of every record.
fn measured_flow(
    mesh: &TriMesh,
    kind: FlowEnergyKind,
    hat: &WillmoreOptions,
    monitor_kind: LaplacianKind,
    max_steps: usize,
) -> Vec<StepAlloc> {
    let mut mesh = mesh.clone();
    let n = mesh.num_vertices();
    let topology = Topology::build(&mesh);
    let constraints = Constraints::new(&mesh, &topology);
    let mut energy = flow_energy(&mesh, &topology, kind, hat).unwrap();
    let mut monitor = ConsistentMonitor::new(&mesh, WillmoreOptions::new(monitor_kind)).unwrap();
    let options = FairingOptions {
        extent: Extent::Converge,
        max_steps,
        ..FairingOptions::default()
    };
    let mut rows = Vec::with_capacity(max_steps + 2);
    THRESHOLD.store(8 * n, Relaxed);
    let mut last = TOTAL.load(Relaxed);
    LARGE.store(0, Relaxed);
    LARGEST.store(0, Relaxed);
    let mut observer = |r: &StepRecord| {
        let total = TOTAL.load(Relaxed);
        rows.push(StepAlloc {
            step: r.step,
            accepted: r.accepted,
            bytes: total - last,
            large: LARGE.swap(0, Relaxed),
            largest: LARGEST.swap(0, Relaxed),
        });
        // The push above may allocate (capacity reserved, so it does not); start the next
        // window after it.
        last = TOTAL.load(Relaxed);
        ControlFlow::Continue(())
    };
    run_fairing(
        &mut mesh,
        &topology,
        &constraints,
        &mut energy,
        &options,
        Some(&mut monitor as &mut dyn MonitorEnergy),
        &mut observer,
    )
    .unwrap();
    THRESHOLD.store(usize::MAX, Relaxed);
    rows
}

/// The step matrix's size in bytes (an index and a value per stored entry).
fn step_matrix_bytes(mesh: &TriMesh) -> usize {
    let topology = Topology::build(mesh);
    let constraints = Constraints::new(mesh, &topology);
    16 * ImplicitFlow::new(mesh, &topology, &constraints, false)
        .unwrap()
        .matrix_nnz()
}

fn check(label: &str, mesh: &TriMesh, rows: &[StepAlloc]) {
    let n = mesh.num_vertices();
    let matrix = step_matrix_bytes(mesh);
    for r in rows {
        println!("{label}: {r:?}");
    }
    let later: Vec<&StepAlloc> = rows.iter().filter(|r| r.step >= 2).collect();
    assert!(
        later.iter().filter(|r| r.accepted).count() >= 3,
        "{label}: too few steps to measure: {rows:?}"
    );
    // The setup (row 0) does allocate O(n·k) buffers: the counter sees them.
    assert!(
        rows[0].large > 0 && rows[0].bytes > matrix,
        "{label}: {:?}",
        rows[0]
    );
    for r in later {
        assert_eq!(
            r.large, 0,
            "{label}: step {} allocated {} buffers of ≥ 8·n bytes (largest {} B)",
            r.step, r.large, r.largest
        );
        assert!(
            r.bytes < 8 * n,
            "{label}: step {} allocated {} B, 8·n = {} B",
            r.step,
            r.bytes,
            8 * n
        );
        assert!(2 * r.bytes <= 3 * matrix);
    }
}

#[test]
fn cotan_flow_with_the_monitor_allocates_nothing_per_step() {
    let _serial = serial();
    let mesh = noisy_sphere(5);
    let rows = measured_flow(
        &mesh,
        FlowEnergyKind::Cotan,
        &WillmoreOptions::new(LaplacianKind::Hp),
        LaplacianKind::Hp,
        8,
    );
    check("cotan + hp monitor", &mesh, &rows);
}

#[test]
fn mixed_flow_allocates_nothing_per_step() {
    let _serial = serial();
    let mesh = noisy_sphere(5);
    let rows = measured_flow(
        &mesh,
        FlowEnergyKind::Mixed,
        &mixed_hat_options(LaplacianKind::Hp),
        LaplacianKind::Hp,
        6,
    );
    check("mixed + hp monitor", &mesh, &rows);
}

#[test]
fn hp_sym_flow_on_an_open_mesh_allocates_nothing_per_step() {
    let _serial = serial();
    // hp-sym's extra columns and the boundary rule's flags on an open mesh.
    let mut mesh = sphere_without_cap(4, 0.5);
    add_noise(&mut mesh, 0.01, NoiseKind::Radial, 12);
    let rows = measured_flow(
        &mesh,
        FlowEnergyKind::Mixed,
        &mixed_hat_options(LaplacianKind::HpSym),
        LaplacianKind::HpSym,
        6,
    );
    check("mixed hp-sym + hp-sym monitor, open", &mesh, &rows);
}

/// The reused buffers do not change results: a grid rebuilt in place equals a fresh one,
/// and an energy evaluated again and again equals a fresh energy bitwise.
#[test]
fn reused_buffers_give_bitwise_the_same_results() {
    let _serial = serial();
    let mesh = noisy_sphere(4);
    let n = mesh.num_vertices();
    let moved: Vec<Vec3> = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| p * (1.0 + 0.3 * ((i % 7) as f64 / 7.0)))
        .collect();
    let include: Vec<bool> = (0..n).map(|v| v % 5 != 0).collect();
    let mut grid = PointGrid::build(&mesh.positions, None, 0.3).unwrap();
    for (x, inc, r) in [
        (&moved, Some(&include[..]), 0.2),
        (&mesh.positions, None, 0.05),
        (&moved, None, 0.7),
    ] {
        grid.rebuild(x, inc, r).unwrap();
        let fresh = PointGrid::build(x, inc, r).unwrap();
        assert_eq!(grid.order(), fresh.order());
        assert_eq!(grid.slot_of(), fresh.slot_of());
        assert_eq!(grid.cell_size(), fresh.cell_size());
        for s in 0..grid.len() {
            assert_eq!(grid.position(s), fresh.position(s));
        }
    }
    // A failed rebuild leaves the grid as it was.
    let mut bad = moved.clone();
    bad[3].x = f64::NAN;
    assert!(grid.rebuild(&bad, None, 0.2).is_err());
    assert_eq!(
        grid.order(),
        PointGrid::build(&moved, None, 0.7).unwrap().order()
    );

    for kind in [LaplacianKind::Hp, LaplacianKind::HpSym] {
        let options = WillmoreOptions::new(kind);
        let mut reused = ConsistentWillmore::from_options(&mesh, &options).unwrap();
        let mut g = vec![Vec3::zeros(); n];
        let mut g_fresh = vec![Vec3::zeros(); n];
        for x in [&mesh.positions, &moved, &mesh.positions] {
            let w = reused.value_and_gradient(x, &mut g);
            let mut fresh = ConsistentWillmore::from_options(&mesh, &options).unwrap();
            let w_fresh = fresh.value_and_gradient(x, &mut g_fresh);
            assert_eq!(w.to_bits(), w_fresh.to_bits(), "{kind}");
            assert_eq!(g, g_fresh, "{kind}");
            assert_eq!(reused.value(x).to_bits(), w.to_bits(), "{kind}");
        }
        // The explicit radius is the fixed-mode energy at that radius.
        let r = 0.3;
        let mut fixed = ConsistentWillmore::new(&mesh, kind, r, RadiusMode::Fixed).unwrap();
        assert_eq!(
            reused.value_at_radius(&moved, r).to_bits(),
            fixed.value(&moved).to_bits()
        );
        assert!(reused.value_at_radius(&moved, 0.0).is_nan());
    }

    // The monitor's reused evaluator agrees with W_h built afresh, to rounding, also after
    // the positions moved (the radius follows the area).
    let options = WillmoreOptions::new(LaplacianKind::Hp);
    let mut monitor = ConsistentMonitor::new(&mesh, options).unwrap();
    for x in [&moved, &mesh.positions] {
        let w = monitor.value(x);
        let direct = monitor.evaluate(x).unwrap().energy;
        assert!((w - direct).abs() <= 1e-12 * direct, "{w} vs {direct}");
    }
    let direct = willmore_energy(&mesh, &options).unwrap().energy;
    assert!((monitor.value(&mesh.positions) - direct).abs() <= 1e-12 * direct);
}
